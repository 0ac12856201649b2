//! `jointdf df` and `jointdf predict` through the built binary, checked against
//! independent truth: the closed forms of docs/model.md sec. 4 written out here (VSC and PID
//! `N_c`, rigid `J w^2`, flexible `-D(jw)/K_m`, imposed-motion friction), the textbook
//! limit cycles (saturation and relay loops), and bad input giving one line on stderr
//! with a non-zero exit status.

use std::f64::consts::PI;

use serde_json::Value;

#[path = "common/cli.rs"]
mod cli;
use cli::{json, run};

/// `(re, im)` of a `{ "re": .., "im": .. }` object.
fn cx(v: &Value) -> (f64, f64) {
    (v["re"].as_f64().unwrap(), v["im"].as_f64().unwrap())
}

fn rel(a: (f64, f64), b: (f64, f64)) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1) / b.0.hypot(b.1)
}

/// The unit saturation's DF, docs/model.md sec. 4.
fn n_sat(x: f64) -> f64 {
    if x <= 1.0 {
        1.0
    } else {
        (2.0 / PI) * ((1.0 / x).asin() + (1.0 / x) * (1.0 - 1.0 / (x * x)).sqrt())
    }
}

fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

/// Exactly one line on stderr, nothing on stdout, a non-zero exit status, no panic.
fn assert_one_line_error(args: &[&str], must_contain: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert_ne!(out.status.code(), Some(101), "{args:?} panicked: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(
        err.contains(must_contain),
        "{args:?}: '{err}' does not mention '{must_contain}'"
    );
    assert!(out.stdout.is_empty(), "{args:?} printed on stdout");
}

#[test]
fn vsc_nc_matches_the_closed_form_fom_and_som() {
    let (k, tau_max, c, xi, wn) = (7.0, 5.0, 3.0, 0.7, 12.0);
    for order in [1, 2] {
        let v = json(&[
            "df",
            "controller",
            "--type",
            "vsc",
            "--order",
            &order.to_string(),
            "--K",
            "7",
            "--tau_max",
            "5",
            "--c",
            "3",
            "--xi",
            "0.7",
            "--omega_n",
            "12",
            "--a",
            "1e-3,0.01,0.1,1",
            "--w",
            "0.3,3:30:4log,200",
            "--json",
            "--check",
        ]);
        let pts = v["points"].as_array().unwrap();
        assert_eq!(pts.len(), 4 * 6);
        let mut saturated = 0;
        for p in pts {
            let (a, w) = (
                p["amplitude"].as_f64().unwrap(),
                p["frequency"].as_f64().unwrap(),
            );
            // P(jw): s + c, or s^2 + 2 xi wn s + wn^2.
            let pj = if order == 1 {
                (c, w)
            } else {
                (wn * wn - w * w, 2.0 * xi * wn * w)
            };
            let x = k * pj.0.hypot(pj.1) * a / tau_max;
            saturated += usize::from(x > 1.0);
            let n = n_sat(x);
            let exact = (k * pj.0 * n, k * pj.1 * n);
            let got = cx(&p["nc"]);
            assert!(
                rel(got, exact) < 1e-12,
                "order {order} a {a} w {w}: {got:?} vs {exact:?}"
            );
            // The numerical harmonic analysis of the physics' controller.
            let num = cx(&p["nc_numerical"]);
            assert!(rel(num, exact) < 1e-8, "numerical: {num:?} vs {exact:?}");
        }
        assert!(
            saturated > 4 && saturated < pts.len(),
            "both regimes covered"
        );
    }
}

#[test]
fn pid_nc_in_its_linear_range() {
    let v = json(&[
        "df",
        "controller",
        "--type",
        "pid",
        "--Kp",
        "50",
        "--Ki",
        "10",
        "--Kd",
        "20",
        "--tau_max",
        "1e6",
        "--a",
        "0.01,0.1",
        "--w",
        "0.5,2,8",
        "--json",
    ]);
    for p in v["points"].as_array().unwrap() {
        let w = p["frequency"].as_f64().unwrap();
        let exact = (50.0, 20.0 * w - 10.0 / w);
        assert!(rel(cx(&p["nc"]), exact) < 1e-12, "{p}");
    }
}

#[test]
fn rigid_plant_is_j_w2_on_both_joints() {
    // Decoupled inertias (docs/model.md sec. 1): joint 1 (m1+m2) r1^2 + m2 r2^2 + J1m + J1g,
    // joint 2 m2 r2^2 + J2m + J2g; overridden arm parameters change them.
    let cases: [(&[&str], f64); 3] = [
        (&["--joint", "1"], 15.75),
        (&["--joint", "2"], 9.0),
        (
            &["--joint", "2", "--m2", "2", "--r2", "0.5", "--J2m", "0.5"],
            2.0 * 0.25 + 0.5 + 4.0,
        ),
    ];
    for (extra, j) in cases {
        let mut args = vec![
            "df",
            "plant",
            "--model",
            "rigid",
            "--a",
            "0.01,1",
            "--w",
            "0.1:100:5log",
            "--json",
        ];
        args.extend_from_slice(extra);
        let v = json(&args);
        let pts = v["points"].as_array().unwrap();
        assert_eq!(pts.len(), 10);
        for p in pts {
            let w = p["frequency"].as_f64().unwrap();
            let a = p["amplitude"].as_f64().unwrap();
            let got = cx(&p["neg_inv_np"]);
            assert!(
                rel(got, (j * w * w, 0.0)) < 1e-12,
                "{extra:?}: {got:?} vs J w^2 = {}",
                j * w * w
            );
            // T = a |-1/N_p|.
            assert!((p["torque"].as_f64().unwrap() / (a * j * w * w) - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn flexible_plant_is_minus_d_over_km() {
    for (extra, l, jm, km, bm) in [
        (vec!["--joint", "2"], 4.0, 5.0, 2e4, 1e2),
        (
            vec!["--joint", "1", "--Km", "5000", "--Bm", "30"],
            10.75,
            5.0,
            5000.0,
            30.0,
        ),
    ] {
        let mut args = vec![
            "df",
            "plant",
            "--model",
            "flexible",
            "--a",
            "0.1",
            "--w",
            "1:1000:25log",
            "--json",
        ];
        args.extend_from_slice(&extra);
        let v = json(&args);
        for p in v["points"].as_array().unwrap() {
            let w = p["frequency"].as_f64().unwrap();
            // D(jw) = (J_M s^2 + B_m s + K_m)(L s^2 + K_m) - K_m^2 at s = jw.
            let d = cmul((km - jm * w * w, bm * w), (km - l * w * w, 0.0));
            let exact = (-(d.0 - km * km) / km, -d.1 / km);
            let got = cx(&p["neg_inv_np"]);
            assert!(
                rel(got, exact) < 1e-10,
                "{extra:?} w {w}: {got:?} vs {exact:?}"
            );
        }
    }
}

#[test]
fn imposed_motion_friction_closed_form() {
    let v = json(&[
        "df",
        "plant",
        "--model",
        "friction-imposed",
        "--Kc",
        "3",
        "--Bv",
        "0.2",
        "--a",
        "0.01,0.1,1",
        "--w",
        "0.5,5,50",
        "--json",
    ]);
    for p in v["points"].as_array().unwrap() {
        let (a, w) = (
            p["amplitude"].as_f64().unwrap(),
            p["frequency"].as_f64().unwrap(),
        );
        let exact = (9.0 * w * w, -(0.2 * w + 4.0 * 3.0 / (PI * a)));
        assert!(rel(cx(&p["neg_inv_np"]), exact) < 1e-12, "{p}");
    }
}

#[test]
fn backlash_plant_tends_to_the_rigid_inertia_and_loses_energy() {
    // Large torques: the play is a small part of the motion, -1/N_p -> (L + J_M) w^2 with
    // Im > 0 (energy lost at the impacts, eps < 1).
    let v = json(&[
        "df", "plant", "--model", "backlash", "--eps", "0.5", "--torque", "1000", "--w", "2,5",
        "--json",
    ]);
    for p in v["points"].as_array().unwrap() {
        let w = p["frequency"].as_f64().unwrap();
        let (re, im) = cx(&p["neg_inv_np"]);
        assert!((re / (9.0 * w * w) - 1.0).abs() < 0.02, "{p}");
        assert!(im > 0.0 && im < 0.05 * re, "{p}");
        assert_eq!(p["moving"], Value::Bool(true));
    }
    // Below the torque that makes the motor cross the play the link does not move.
    let v = json(&[
        "df", "plant", "--model", "backlash", "--torque", "1e-3", "--w", "10", "--json",
    ]);
    let p = &v["points"][0];
    assert_eq!(p["moving"], Value::Bool(false), "{p}");
    assert!(p["neg_inv_np"].is_null());
}

#[test]
fn tables_and_charts() {
    let dir = std::env::temp_dir().join(format!("jointdf-cli-df-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("nc.svg");
    let out = run(&[
        "df",
        "controller",
        "--type",
        "vsc",
        "--order",
        "2",
        "--a",
        "0.01,0.1,1",
        "--w",
        "1:100:20log",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("Re N_c") && table.lines().count() >= 3 * 20 + 2,
        "{table}"
    );
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.contains("Re [N·m/rad]") && s.contains("a = 0.1 rad"));

    let svg = dir.join("np.svg");
    let out = run(&[
        "df",
        "plant",
        "--model",
        "rigid",
        "--a",
        "0.1",
        "--w",
        "1:10:5log",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") && s.contains("Im [N·m/rad]"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_gives_one_line_and_a_non_zero_exit() {
    let w = ["--w", "1,10"];
    let plant = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut v = vec!["df", "plant"];
        v.extend_from_slice(extra);
        v
    };
    assert_one_line_error(
        &[
            plant(&["--model", "backlash", "--eps", "1.5", "--a", "0.1"]),
            w.to_vec(),
        ]
        .concat(),
        "eps",
    );
    assert_one_line_error(
        &[
            plant(&["--model", "backlash", "--eps", "-0.1", "--a", "0.1"]),
            w.to_vec(),
        ]
        .concat(),
        "eps",
    );
    assert_one_line_error(
        &[plant(&["--model", "rigid", "--a", "-0.1"]), w.to_vec()].concat(),
        "-0.1",
    );
    assert_one_line_error(
        &[
            plant(&["--model", "rigid", "--a", "0.1"]),
            vec!["--w", "1:x:3"],
        ]
        .concat(),
        "range",
    );
    assert_one_line_error(
        &[plant(&["--model", "backlsh", "--a", "0.1"]), w.to_vec()].concat(),
        "unknown plant model",
    );
    assert_one_line_error(
        &[plant(&["--model", "rigid"]), w.to_vec()].concat(),
        "--torque",
    );
    assert_one_line_error(
        &[
            plant(&["--model", "rigid", "--eps", "0.5", "--a", "1"]),
            w.to_vec(),
        ]
        .concat(),
        "--eps",
    );
    assert_one_line_error(
        &[
            plant(&["--model", "rigid", "--joint", "3", "--a", "1"]),
            w.to_vec(),
        ]
        .concat(),
        "joint",
    );
    assert_one_line_error(
        &[
            plant(&["--model", "tf", "--num", "1", "--a", "1"]),
            w.to_vec(),
        ]
        .concat(),
        "--den",
    );
    assert_one_line_error(
        &[
            "df",
            "controller",
            "--type",
            "vsc",
            "--order",
            "3",
            "--a",
            "1",
            "--w",
            "1",
        ],
        "order",
    );
    assert_one_line_error(
        &[
            "df",
            "controller",
            "--type",
            "vsc",
            "--tau_max",
            "-1",
            "--a",
            "1",
            "--w",
            "1",
        ],
        "tau_max",
    );
    assert_one_line_error(
        &[
            "df",
            "controller",
            "--type",
            "fuzzy",
            "--a",
            "1",
            "--w",
            "1",
        ],
        "unknown controller type",
    );
    assert_one_line_error(
        &[
            "df",
            "controller",
            "--type",
            "pid",
            "--K",
            "3",
            "--a",
            "1",
            "--w",
            "1",
        ],
        "--K",
    );
    assert_one_line_error(
        &[
            "predict", "--plant", "rigid", "--a-min", "1", "--a-max", "0.1",
        ],
        "a-min",
    );
}

/// `a` with `n_sat(a) = n` (n in (0, 1)), by bisection on the decreasing closed form.
fn n_sat_inverse(n: f64) -> f64 {
    let (mut lo, mut hi) = (1.0, 1e6);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if n_sat(mid) > n { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn predict_textbook_limit_cycles() {
    // Saturation(1) + 8/(s^3 + 2 s^2 + 2 s + 1): -1/G real at w = sqrt 2, where
    // G = 8/(-3), so n_sat(a) = 3/8 (a = 3.34), stable.
    let v = json(&[
        "predict",
        "--plant",
        "tf",
        "--num",
        "8",
        "--den",
        "1,2,2,1",
        "--controller",
        "saturation",
        "--a-min",
        "0.01",
        "--a-max",
        "100",
        "--w-min",
        "0.01",
        "--w-max",
        "100",
        "--json",
    ]);
    let p = v["prediction"].as_array().unwrap();
    assert_eq!(p.len(), 1, "{v}");
    let a = n_sat_inverse(3.0 / 8.0);
    assert!((a - 3.34).abs() < 0.01);
    assert!(
        (p[0]["amplitude"].as_f64().unwrap() / a - 1.0).abs() < 1e-6,
        "{}",
        p[0]
    );
    assert!((p[0]["frequency"].as_f64().unwrap() / 2f64.sqrt() - 1.0).abs() < 1e-6);
    assert_eq!(p[0]["stable"], Value::Bool(true));

    // Ideal relay (M = 1) + 10/(s (s+1)(s+2)): a = 4 M 10 / (6 pi) = 2.122, w = sqrt 2.
    let v = json(&[
        "predict",
        "--plant",
        "tf",
        "--num",
        "10",
        "--den",
        "1,3,2,0",
        "--controller",
        "relay",
        "--level",
        "1",
        "--json",
    ]);
    let p = v["prediction"].as_array().unwrap();
    assert_eq!(p.len(), 1, "{v}");
    let a = 40.0 / (6.0 * PI);
    assert!(
        (p[0]["amplitude"].as_f64().unwrap() / a - 1.0).abs() < 1e-6,
        "{}",
        p[0]
    );
    assert!((p[0]["frequency"].as_f64().unwrap() / 2f64.sqrt() - 1.0).abs() < 1e-6);
    assert_eq!(p[0]["stable"], Value::Bool(true));
    for key in ["amplitude", "frequency", "stable", "distortion", "residual"] {
        assert!(p[0].get(key).is_some(), "key {key} missing: {}", p[0]);
    }
}

#[test]
fn predict_prints_no_limit_cycle_for_a_rigid_joint_under_fom_vsc() {
    // N_c = K (c + jw) n_sat has Im > 0, -1/N_p = J w^2 is real: no intersection.
    let out = run(&[
        "predict",
        "--plant",
        "rigid",
        "--controller",
        "vsc",
        "--order",
        "1",
    ]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("no limit cycle predicted in the box"), "{s}");
    let v = json(&[
        "predict",
        "--plant",
        "rigid",
        "--controller",
        "vsc",
        "--json",
    ]);
    assert_eq!(v["prediction"].as_array().unwrap().len(), 0);
}

#[test]
fn predict_vsc_and_flexible_joint_with_an_overlay_chart() {
    // The FOM-VSC and the flexible joint 2 (Fig. 5 gains): the prediction is consistent
    // (residual small, N_c = -1/N_p at the solution by the closed forms above).
    let dir = std::env::temp_dir().join(format!("jointdf-cli-predict-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("overlay.svg");
    for order in ["1", "2"] {
        let v = json(&[
            "predict",
            "--plant",
            "flexible",
            "--controller",
            "vsc",
            "--order",
            order,
            "--a-min",
            "1e-4",
            "--a-max",
            "10",
            "--w-min",
            "0.5",
            "--w-max",
            "1000",
            "--json",
            "--svg",
            svg.to_str().unwrap(),
        ]);
        for p in v["prediction"].as_array().unwrap() {
            let (a, w) = (
                p["amplitude"].as_f64().unwrap(),
                p["frequency"].as_f64().unwrap(),
            );
            let (l, jm, km, bm, k, tau_max) = (4.0, 5.0, 2e4, 1e2, 10.0, 10.0);
            let pj = if order == "1" {
                (2.5, w)
            } else {
                (100.0 - w * w, 50.0 * w)
            };
            let n = n_sat(k * pj.0.hypot(pj.1) * a / tau_max);
            let nc = (k * pj.0 * n, k * pj.1 * n);
            let d = cmul((km - jm * w * w, bm * w), (km - l * w * w, 0.0));
            let neg_inv = (-(d.0 - km * km) / km, -d.1 / km);
            assert!(rel(nc, neg_inv) < 1e-6, "order {order}: {p}");
        }
        let s = std::fs::read_to_string(&svg).unwrap();
        assert!(
            s.starts_with("<svg") && s.contains("N_c, a ="),
            "order {order}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
