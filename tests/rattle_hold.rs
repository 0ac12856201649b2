//! The study's `j1-backlash-eps0.8-som-vsc-coupled` (joint 1 backlash eps 0.8 under the
//! Fig. 5 SOM-VSC, joint 2 rigid under the FOM-VSC, coupled arm) is co-simulated at 1 ms
//! from 0.3 rad with a fundamental amplitude about 30 % below its coupled-arm rattle
//! orbit (jointdf-orbit `rattle::coupled_rattle`), in frequency within 2 %. The orbit's
//! torque is continuous in time; the co-simulation holds it over each communication step.
//! At finer steps the co-simulated cycle is the orbit: within 10 % in amplitude and 3 % in
//! frequency at 0.25 ms and 0.1 ms, its mean error inside the orbit's band
//! (`rattle_band`). (At 1 ms the sampled loop also has a stable orbit at the predicted
//! amplitude, the study's `exact_orbits`: the 1 ms co-simulation settles on another
//! attractor.)

use jointdf::classify;
use jointdf::harness::{self, Fmus, Joint, RunOptions, Scenario, Value};
use jointdf_orbit::rattle::{RattleArm, RattleJoint, coupled_rattle, rattles_in_play};
use jointdf_physics::controllers::{SurfaceOrder, VscParams};
use jointdf_physics::robot::{JointModel, RobotParams};

mod common;
use common::{fmu_dir, tail_mean};

const EPS: f64 = 0.8;

/// The co-simulated `(amplitude, frequency, mean error)` of joint 1 at `step`.
fn cosim(fmus: &Fmus, step: f64) -> (f64, f64, f64) {
    let som = Joint::vsc(2)
        .with("K", 10.0)
        .with("tau_max", 10.0)
        .with("xi", 2.5)
        .with("omega_n", 10.0);
    let fom = Joint::vsc(1)
        .with("K", 10.0)
        .with("tau_max", 10.0)
        .with("c", 2.5);
    let mut s = Scenario {
        stop_time: 40.0,
        step,
        joints: [som, fom],
        ..Scenario::default()
    };
    for (name, v) in [
        ("decoupled", Value::Boolean(false)),
        ("model1", Value::Integer(2)),
        ("eps1", Value::Real(EPS)),
        ("q1_0", Value::Real(0.3)),
    ] {
        s.robot.insert(name.into(), v);
    }
    let r = harness::run_with(fmus, &s, &RunOptions::default()).unwrap();
    let settings = classify::StateSettings::default();
    let v = classify::classify_run(&r, 1, &settings);
    let mean = tail_mean(&r.joints[0].e, settings.window);
    (v.amplitude, v.frequency, mean)
}

#[test]
fn the_coupled_som_rattle_comes_to_its_orbit_as_the_hold_shortens() {
    let mut p = RobotParams::default();
    p.joints[0].model = JointModel::Backlash;
    p.joints[0].eps = EPS;
    let som = VscParams {
        order: SurfaceOrder::Second,
        ..VscParams::default()
    };
    let free = rattles_in_play(&RattleJoint::from_robot(&p, 0, EPS), &som);
    let arm = RattleArm::from_robot(&p, 0, EPS, VscParams::default());
    let orbit = coupled_rattle(&arm, &som, &free[0], 1e-5).expect("the coupled-arm orbit");
    let band = orbit.band.expect("a drift-neutral orbit").half_width;
    println!(
        "orbit: a {:.4e} w {:.3} band +-{band:.4}",
        orbit.amplitude, orbit.frequency
    );
    let fmus = Fmus::new(fmu_dir());
    let mut errors = Vec::new();
    for step in [1e-3, 2.5e-4, 1e-4] {
        let (a, w, mean) = cosim(&fmus, step);
        let (ea, ew) = (a / orbit.amplitude - 1.0, w / orbit.frequency - 1.0);
        println!(
            "step {step:e}: a {a:.4e} ({:+.1} %), w {w:.3} ({:+.1} %), mean error {mean:+.4}",
            100.0 * ea,
            100.0 * ew
        );
        assert!(ew.abs() < 0.03, "step {step}: frequency {w}");
        assert!(
            mean.abs() <= 1.1 * band,
            "step {step}: mean {mean} outside the band"
        );
        errors.push(ea);
    }
    assert!(errors[0] < -0.2, "at 1 ms: {:+.3}", errors[0]);
    for (k, e) in errors[1..].iter().enumerate() {
        assert!(e.abs() < 0.1, "finer step {k}: amplitude error {e:+.3}");
    }
}
