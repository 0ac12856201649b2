//! The SOM-VSC rattle of a backlash joint is a family of cycles neutral in its mean
//! position (the rattle model's verdict `stable_band`, jointdf-orbit `rattle/mod.rs` and
//! `rattle_band.rs`): with the torque saturated over every half period the loop does not
//! see where the cycle sits inside the band of mean offsets `|m| <= m_e`. Shown on the
//! real FMUs (decoupled joint 2, backlash eps 0.5, the Fig. 5 SOM gains, 1 ms steps): the
//! loop settles into its rattle at a mean error at the band's edge, the `m_e` the rattle
//! model predicts within 5 % (where the surface's position term `omega_n^2 e` cancels
//! its velocity term for part of a half period); a reference step
//! that moves the error into the family (+0.01, +0.03, +0.06 rad) leaves the whole
//! trajectory unchanged, bit for bit (the loop is blind to the reference there), while
//! a step that moves it outside (-0.03 rad) is followed: the cycle re-settles at an edge
//! (here the opposite one: the step leaves the mean a common velocity that carries it
//! across the band)
//! on the new reference.

use jointdf::harness::{self, Fmus, Joint, Reference, RunOptions, RunResult, Scenario, Value};
use jointdf_orbit::rattle::{RattleJoint, rattles_in_play};
use jointdf_physics::controllers::{SurfaceOrder, VscParams};
use jointdf_physics::robot::{JointModel, RobotParams};

mod common;
use common::fmu_dir;

const STEP_AT: f64 = 20.0;
const STOP: f64 = 40.0;

fn run(fmus: &Fmus, step: f64) -> RunResult {
    let mut som = Joint::vsc(2)
        .with("K", 10.0)
        .with("tau_max", 10.0)
        .with("xi", 2.5)
        .with("omega_n", 10.0);
    som.reference = Reference::Step {
        initial: 0.0,
        final_value: step,
        time: STEP_AT,
    };
    let fom = Joint::vsc(1)
        .with("K", 10.0)
        .with("tau_max", 10.0)
        .with("c", 2.5);
    let mut s = Scenario {
        stop_time: STOP,
        step: 1e-3,
        joints: [fom, som],
        ..Scenario::default()
    };
    for (name, v) in [
        ("decoupled", Value::Boolean(true)),
        ("model2", Value::Integer(2)),
        ("eps2", Value::Real(0.5)),
        ("q2_0", Value::Real(0.3)),
    ] {
        s.robot.insert(name.into(), v);
    }
    harness::run_with(fmus, &s, &RunOptions::default()).unwrap()
}

/// The band's half width `m_e` of the rattle model's orbit for this joint.
fn band_edge() -> f64 {
    let mut p = RobotParams::default();
    p.joints[1].model = JointModel::Backlash;
    p.joints[1].eps = 0.5;
    let som = VscParams {
        order: SurfaceOrder::Second,
        ..VscParams::default()
    };
    let r = rattles_in_play(&RattleJoint::from_robot(&p, 1, 0.5), &som);
    let b = r[0].band.expect("a drift-neutral orbit");
    assert!(b.bounded);
    b.half_width
}

/// Mean and half the peak-to-peak of joint 2's error over `[t0, t1)`, and the fraction
/// of samples with an unsaturated torque.
fn window(r: &RunResult, t0: f64, t1: f64) -> (f64, f64, f64) {
    let j = &r.joints[1];
    let idx: Vec<usize> = (0..r.time.len())
        .filter(|&k| r.time[k] >= t0 && r.time[k] < t1)
        .collect();
    let e: Vec<f64> = idx.iter().map(|&k| j.e[k]).collect();
    let mean = e.iter().sum::<f64>() / e.len() as f64;
    let (lo, hi) = e
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    let unsat = idx.iter().filter(|&&k| j.tau[k].abs() < 10.0).count() as f64 / e.len() as f64;
    (mean, 0.5 * (hi - lo), unsat)
}

#[test]
fn som_rattle_does_not_see_a_reference_step_inside_its_family() {
    let fmus = Fmus::new(fmu_dir());
    let base = run(&fmus, 0.0);
    // Settled before the step: a rattle inside the play (h/2 = 9e-3 rad), about 0.05 rad
    // off its reference, impacts going on.
    let (mean, half_pp, _) = window(&base, 10.0, STEP_AT);
    let edge = band_edge();
    println!(
        "settled: mean error {mean:+.5} rad (band edge {edge:.5}), half peak-to-peak {half_pp:.3e} rad"
    );
    assert!(
        (mean.abs() / edge - 1.0).abs() < 0.05,
        "mean error {mean}, band edge {edge}"
    );
    assert!(half_pp > 1e-3 && half_pp < 9e-3, "{half_pp}");
    let k20 = base.time.iter().position(|&t| t >= STEP_AT).unwrap();
    let imp = &base.joints[1].impacts;
    assert!(
        imp[imp.len() - 1] - imp[k20] > 100,
        "no rattle after the step time"
    );
    // The error of the settled cycle has the sign that makes a positive reference step
    // move it into the family (towards 0 and beyond): the study's start is 0.3 rad.
    let inward = -mean.signum();
    let mut runs = Vec::new();
    for step in [0.01, 0.03, 0.06] {
        let r = run(&fmus, inward * step);
        let (_, _, unsat) = window(&r, STEP_AT, STOP);
        assert_eq!(unsat, 0.0, "step {step}: the torque left saturation");
        runs.push((step, r));
    }
    for (step, r) in &runs[1..] {
        let (a, b) = (&runs[0].1.joints[1], &r.joints[1]);
        for (name, x, y) in [
            ("q", &a.q, &b.q),
            ("qm", &a.qm, &b.qm),
            ("tau", &a.tau, &b.tau),
        ] {
            assert!(
                x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits()),
                "a reference step of {step} changed {name} (against one of 0.01)"
            );
        }
    }
    // A step that moves the error outside the family is followed.
    let step_out = -inward * 0.03;
    let out = run(&fmus, step_out);
    let (mean_after, half_after, _) = window(&out, 35.0, STOP);
    // e = q_ref - q: the link's mean before (q_ref = 0) and after the step.
    let (q_before, q_after) = (-mean, step_out - mean_after);
    println!(
        "step outward: mean error {mean_after:+.5} rad, half peak-to-peak {half_after:.3e}; link \
         mean {q_before:+.5} -> {q_after:+.5} rad"
    );
    assert!(
        (mean_after.abs() - mean.abs()).abs() < 0.01,
        "re-settled at {mean_after}, not at the edge {mean}"
    );
    assert!(
        (q_after - q_before).abs() > 0.02,
        "the link did not follow the step"
    );
}
