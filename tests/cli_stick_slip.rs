//! `jointdf predict --stick-slip` through the built binary: the stick-slip orbits of the
//! study's friction cases against what the FMU co-simulations measure
//! (tests/stick_slip_cosim.rs: 2000 s at 1 ms), the no-orbit case, and bad input.

use serde_json::Value;

#[path = "common/cli.rs"]
mod cli;
use cli::{json, run};

fn stick_slip(fs: &str, gains: [&str; 3], extra: &[&str]) -> Value {
    let mut args = vec![
        "predict",
        "--joint",
        "2",
        "--plant",
        "friction",
        "--Fs",
        fs,
        "--controller",
        "pid",
        "--Kp",
        gains[0],
        "--Ki",
        gains[1],
        "--Kd",
        gains[2],
        "--stick-slip",
        "--json",
        // The DF's search (not the subject here) on the smallest grid.
        "--grid-a",
        "2",
        "--grid-w",
        "2",
    ];
    args.extend_from_slice(extra);
    json(&args)["stick_slip"].clone()
}

/// j2-friction-Fs8-pid-50-10-20: the co-simulations settle on period 70.78 s, amplitude
/// 0.04616 rad (decoupled) and 83.30 s, 0.04026 rad (coupled); the prediction has no
/// hold of the torque (0.05 % apart at 1 ms).
#[test]
fn fs8_hunting_is_the_co_simulated_cycle() {
    for (extra, model, period, amplitude) in [
        (&[][..], "stick_slip_map", 70.78, 0.04616),
        (
            &["--coupled"][..],
            "stick_slip_map_coupled_arm",
            83.30,
            0.04026,
        ),
    ] {
        let r = stick_slip("8", ["50", "10", "20"], extra);
        assert_eq!(r["model"], model, "{r}");
        assert!(r["no_orbit"].is_null(), "{r}");
        let o = &r["cycles"][0];
        let f = |key: &str| o[key].as_f64().unwrap();
        assert!((f("period") / period - 1.0).abs() < 5e-3, "{o}");
        assert!((f("amplitude") / amplitude - 1.0).abs() < 5e-3, "{o}");
        assert!(
            (f("period") - 2.0 * (f("dwell") + f("slip"))).abs() < 1e-9,
            "{o}"
        );
        assert_eq!(o["verdict"], "stable");
        assert!(
            f("max_multiplier") < 1.0 && f("max_multiplier") > 0.5,
            "{o}"
        );
    }
}

/// j2-friction-pid-20-20-2 (Fs = Kc): no orbit, the steps shrink by the ratio the
/// co-simulation measures (-0.7745 per stop, decoupled).
#[test]
fn pure_coulomb_has_no_orbit() {
    let r = stick_slip("5", ["20", "20", "2"], &[]);
    assert_eq!(r["cycles"].as_array().unwrap().len(), 0, "{r}");
    assert!(r["no_orbit"].as_str().unwrap().contains("shrink"), "{r}");
    let ratio = r["small_step_ratio"].as_f64().unwrap();
    assert!((ratio / -0.7745 - 1.0).abs() < 5e-3, "{r}");
}

#[test]
fn stick_slip_needs_friction_and_a_pid() {
    let out = run(&[
        "predict",
        "--joint",
        "2",
        "--plant",
        "rigid",
        "--controller",
        "pid",
        "--stick-slip",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--plant friction"));
    let out = run(&[
        "predict",
        "--joint",
        "2",
        "--plant",
        "friction",
        "--Fs",
        "8",
        "--controller",
        "vsc",
        "--order",
        "1",
        "--stick-slip",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a PID"));
}
