//! `jointdf predict --rattle` through the built binary: the periodic-impact orbits of a
//! backlash joint under a VSC against their closed forms (docs/model.md's joint, the Fig. 5
//! gains), the coupled-arm model's record, and bad input.

use serde_json::Value;

#[path = "common/cli.rs"]
mod cli;
use cli::{json, run};

/// `jointdf predict --rattle --json` of joint `joint`, backlash `eps`, VSC of `order`.
fn rattle(joint: &str, eps: &str, order: &str, extra: &[&str]) -> Value {
    let mut args = vec![
        "predict",
        "--joint",
        joint,
        "--plant",
        "backlash",
        "--eps",
        eps,
        "--controller",
        "vsc",
        "--order",
        order,
        "--rattle",
        "--json",
        // The DF's search (not the subject here) on the smallest grid.
        "--grid-a",
        "2",
        "--grid-w",
        "2",
    ];
    args.extend_from_slice(extra);
    json(&args)["rattle"].clone()
}

/// The saturated SOM rattle by hand (jointdf-orbit `rattle` derives the same): under the
/// constant torque `T = tau_max` the gap closes in `t` with `t^2 = 2 h J_M (1 - eps) /
/// (T (1 + eps))` (the half period), the link's peak is `h J_M / (2 (J_M + J_L))`, the
/// link's speed `2 peak / t`, and the torque stays saturated while the surface's velocity
/// term `2 xi w_n v` beats its position term `w_n^2 (|m| + A)` by `tau_max / K`.
#[test]
fn som_rattle_and_its_band_are_the_closed_forms() {
    let (jm, jl, h, tau_max, k, xi, wn) = (5.0, 4.0, 0.018, 10.0, 10.0, 2.5, 10.0);
    for eps in [0.5_f64, 0.8] {
        let r = rattle("2", &eps.to_string(), "2", &[]);
        assert_eq!(r["model"]["model"], "periodic_impact");
        let o = &r["cycles"][0];
        let t = (2.0 * h * jm * (1.0 - eps) / (tau_max * (1.0 + eps))).sqrt();
        let peak = h * jm / (2.0 * (jm + jl));
        let w = std::f64::consts::PI / t;
        let f = |key: &str| o[key].as_f64().unwrap();
        assert!((f("frequency") / w - 1.0).abs() < 1e-6, "{o}");
        assert!((f("peak") / peak - 1.0).abs() < 1e-6, "{o}");
        let v = 2.0 * peak / t;
        let edge = (2.0 * xi * wn * v - tau_max / k) / (wn * wn) - peak;
        let b = &o["band"];
        assert!(
            (b["half_width"].as_f64().unwrap() / edge - 1.0).abs() < 1e-6,
            "{b} vs {edge}"
        );
        assert_eq!(b["bounded"], true);
        assert_eq!(o["verdict"], "stable_band");
        assert_eq!(o["stable"], true);
        assert!((f("max_multiplier") - eps * eps).abs() < 1e-5, "{o}");
    }
}

/// eps = 0: every impact plastic; under the SOM-VSC the torque pulls the motor off the
/// wall at once, and the orbit is the eps -> 0 limit of the closed form, its transverse
/// multiplier 0.
#[test]
fn plastic_som_rattle_is_the_closed_form_at_eps_0() {
    let (jm, h, tau_max) = (5.0_f64, 0.018, 10.0);
    let o = &rattle("2", "0", "2", &[])["cycles"][0];
    let w = std::f64::consts::PI / (2.0 * h * jm / tau_max).sqrt();
    assert!(
        (o["frequency"].as_f64().unwrap() / w - 1.0).abs() < 1e-6,
        "{o}"
    );
    assert_eq!(o["max_multiplier"], 0.0);
    assert_eq!(o["verdict"], "stable_band");
}

#[test]
fn fom_rattle_is_asymptotically_stable_without_a_band() {
    let r = rattle("2", "0.8", "1", &[]);
    let o = &r["cycles"][0];
    assert_eq!(o["verdict"], "stable");
    assert_eq!(o["drift_neutral"], false);
    assert!(o["band"].is_null());
}

#[test]
fn coupled_rattle_records_its_arm() {
    let r = rattle("1", "0.8", "2", &["--coupled"]);
    let m = &r["model"];
    assert_eq!(m["model"], "periodic_impact_coupled_arm");
    assert_eq!(m["link_inertia_from"], "coupled_arm");
    assert!(m["mass_matrix"].is_array());
    let o = &r["cycles"][0];
    assert_eq!(o["verdict"], "stable_band");
    assert!(o["other_state"].is_array());
    // The free-link seed is kept next to it.
    assert!(!r["free_link_cycles"].as_array().unwrap().is_empty());
}

#[test]
fn rattle_refuses_what_the_model_is_not_for() {
    for (args, why) in [
        (vec!["--plant", "flexible"], "--plant backlash"),
        (vec!["--plant", "backlash", "--eps", "1"], "0 <= eps < 1"),
        (
            vec!["--plant", "backlash", "--eps", "0.5", "--controller", "pid"],
            "VSC",
        ),
    ] {
        let mut a = vec!["predict", "--rattle"];
        a.extend(args.iter());
        let out = run(&a);
        assert_eq!(out.status.code(), Some(2), "{a:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(why), "{a:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}
