//! `jointdf predict --coupled` through the built binary: the `model` field, the study's
//! coupled flexible SOM cases (joint 2 and joint 1), and `-1/N_p` at a predicted cycle of the rigid joint 2
//! against the coupled plant written out here (the 2x2 mass matrix of docs/model.md at
//! q2 = 0, the other joint's saturated PID at its own amplitude), and bad input.

use serde_json::Value;

#[path = "common/cli.rs"]
mod cli;
use cli::{json, run};

fn cycles(v: &Value) -> Vec<(f64, f64, bool)> {
    v["prediction"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["frequency"].as_f64().unwrap(),
                p["amplitude"].as_f64().unwrap(),
                p["stable"].as_bool().unwrap(),
            )
        })
        .collect()
}

/// `jointdf predict` of the flexible joint under the SOM-VSC in the study's box, JSON.
fn flexible_som<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "predict",
        "--plant",
        "flexible",
        "--controller",
        "vsc",
        "--order",
        "2",
        "--a-min",
        "1e-6",
        "--a-max",
        "10",
        "--w-min",
        "1",
        "--w-max",
        "2000",
        "--json",
    ];
    v.extend_from_slice(extra);
    v
}

#[test]
fn coupled_flexible_som_case_and_the_model_field() {
    let base = flexible_som(&["--joint", "2"]);
    let dec = json(&base);
    assert_eq!(dec["model"], "decoupled");
    assert!(
        cycles(&dec)
            .iter()
            .any(|c| (c.0 - 107.8).abs() < 1.0 && c.2)
    );
    let mut args = base.clone();
    args.extend(["--coupled", "--comm-step", "1e-3"]);
    let cpl = json(&args);
    assert_eq!(cpl["model"], "coupled");
    assert_eq!(cpl["comm_step"].as_f64(), Some(1e-3));
    // The study's other joint: the FOM-VSC at the Fig. 5 gains (not the SOM under test).
    assert_eq!(cpl["other_controller"]["Vsc"]["order"], "First");
    assert_eq!(cpl["controller"]["Vsc"]["order"], "Second");
    // The co-simulation's 173.1 rad/s and 7.4e-4 rad, within 10 % and 30 %.
    assert!(
        cycles(&cpl)
            .iter()
            .any(|c| c.2 && (c.0 / 173.1 - 1.0).abs() < 0.1 && (c.1 / 7.4e-4 - 1.0).abs() < 0.3),
        "{:?}",
        cycles(&cpl)
    );
    // With the SOM-VSC on the other joint as well, the coupled loop is stable: no cycle.
    let mut args = base.clone();
    args.extend(["--coupled", "--other-same"]);
    assert!(cycles(&json(&args)).is_empty());
}

#[test]
fn coupled_flexible_som_joint1_keeps_its_cycle() {
    // The study's j1-flexible-som-vsc-coupled, co-simulated at 89.6 rad/s, 1.86e-4 rad.
    let v = json(&flexible_som(&[
        "--joint",
        "1",
        "--coupled",
        "--comm-step",
        "1e-3",
    ]));
    assert!(
        cycles(&v)
            .iter()
            .any(|c| c.2 && (c.0 / 89.6 - 1.0).abs() < 0.1 && (c.1 / 1.86e-4 - 1.0).abs() < 0.3),
        "{:?}",
        cycles(&v)
    );
}

#[test]
fn coupled_rigid_pid_cycle_is_on_the_coupled_plant() {
    let (kp, ki, kd, tau_max): (f64, f64, f64, f64) = (50.0, 10.0, 2.0, 10.0);
    let v = json(&[
        "predict",
        "--joint",
        "2",
        "--plant",
        "rigid",
        "--controller",
        "pid",
        "--Kp",
        "50",
        "--Ki",
        "10",
        "--Kd",
        "2",
        "--coupled",
        "--other-same",
        "--json",
    ]);
    let preds = v["prediction"].as_array().unwrap();
    assert!(!preds.is_empty());
    // docs/model.md at q2 = 0: H11 = 25.75, H12 = 9, H22 = 9.
    let (h11, h12, h22) = (25.75, 9.0, 9.0);
    let n_sat = |x: f64| {
        if x <= 1.0 {
            1.0
        } else {
            let y = 1.0 / x;
            2.0 / std::f64::consts::PI * (y.asin() + y * (1.0 - y * y).sqrt())
        }
    };
    for p in preds {
        let (a, w) = (
            p["amplitude"].as_f64().unwrap(),
            p["frequency"].as_f64().unwrap(),
        );
        // The other joint's PID C(jw) = Kp + j (Kd w - Ki / w), saturated at its
        // amplitude |r| a, r = q1 / q2 = w^2 H12 / (N_o - w^2 H11): a fixed point.
        let (cr, ci) = (kp, kd * w - ki / w);
        let c_abs = cr.hypot(ci);
        let ratio = |k: f64| {
            let (dr, di) = (cr * k - w * w * h11, ci * k);
            w * w * h12 / dr.hypot(di)
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        if n_sat(c_abs * ratio(1.0) * a / tau_max) < 1.0 {
            for _ in 0..200 {
                let k = 0.5 * (lo + hi);
                if n_sat(c_abs * ratio(k) * a / tau_max) > k {
                    lo = k;
                } else {
                    hi = k;
                }
            }
        } else {
            lo = 1.0;
            hi = 1.0;
        }
        let k = 0.5 * (lo + hi);
        // 1 / G_c = det(D) / D11, D = -w^2 H + diag(N_o, 0).
        let (d11r, d11i) = (cr * k - w * w * h11, ci * k);
        let d22 = -w * w * h22;
        let d12 = -w * w * h12;
        let (detr, deti) = (d11r * d22 - d12 * d12, d11i * d22);
        let m = d11r * d11r + d11i * d11i;
        let inv_g = (
            (detr * d11r + deti * d11i) / m,
            (deti * d11r - detr * d11i) / m,
        );
        let neg = (-inv_g.0, -inv_g.1);
        let got = (
            p["neg_inv_np"]["re"].as_f64().unwrap(),
            p["neg_inv_np"]["im"].as_f64().unwrap(),
        );
        let err = (got.0 - neg.0).hypot(got.1 - neg.1) / neg.0.hypot(neg.1);
        assert!(err < 1e-8, "a {a} w {w}: {got:?} vs {neg:?}");
    }
}

#[test]
fn coupled_refusals() {
    for args in [
        &[
            "predict",
            "--plant",
            "tf",
            "--num",
            "1",
            "--den",
            "1,1",
            "--coupled",
        ][..],
        &[
            "predict",
            "--plant",
            "flexible",
            "--coupled",
            "--svg",
            "/tmp/x.svg",
        ][..],
        &["predict", "--plant", "flexible", "--comm-step", "1e-3"][..],
        &["predict", "--plant", "flexible", "--other-same"][..],
        &[
            "predict",
            "--plant",
            "flexible",
            "--coupled",
            "--comm-step",
            "-1",
        ][..],
        &[
            "predict",
            "--plant",
            "rigid",
            "--controller",
            "relay",
            "--coupled",
        ][..],
    ] {
        let out = run(args);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!out.stderr.is_empty());
    }
}
