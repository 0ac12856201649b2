//! Backlash loops under a VSC with more than one attractor, on the real FMUs (1 ms
//! steps, 40 s, classified from the whole state): from the study's start (0.3 rad off
//! the reference) the loop comes to rest or wanders, from 0.02 rad it settles on the
//! rattle the periodic-impact model predicts (jointdf-orbit `rattle`), which the study's
//! second start (`second_start` in results.json) then judges.
//! - decoupled joint 2, eps 0.2, SOM-VSC: rest from 0.3 rad; from 0.02 rad the free
//!   link's orbit (verdict `stable_band`), its mean error inside the band; the same at
//!   eps = 0 (plastic impacts, the model's two-unknown orbit);
//! - coupled arm, joint 2 eps 0.8 under the FOM-VSC (joint 1 rigid under the FOM-VSC):
//!   from 0.02 rad the coupled-arm orbit at about 7 rad/s, far from the free link's
//!   (24 rad/s with the inertia seen through the coupling, 15.7 decoupled).

use jointdf::classify::{self, Class};
use jointdf::harness::{self, Fmus, Joint, RunOptions, Scenario, Value};
use jointdf_orbit::rattle::{Rattle, RattleArm, RattleJoint, coupled_rattles, rattles_in_play};
use jointdf_physics::controllers::{SurfaceOrder, VscParams};
use jointdf_physics::robot::{JointModel, RobotParams};

mod common;
use common::{fmu_dir, tail_mean};

fn vsc(order: SurfaceOrder) -> VscParams {
    VscParams {
        order,
        ..VscParams::default()
    }
}

fn joint(order: SurfaceOrder) -> Joint {
    match order {
        SurfaceOrder::First => Joint::vsc(1)
            .with("K", 10.0)
            .with("tau_max", 10.0)
            .with("c", 2.5),
        SurfaceOrder::Second => Joint::vsc(2)
            .with("K", 10.0)
            .with("tau_max", 10.0)
            .with("xi", 2.5)
            .with("omega_n", 10.0),
    }
}

/// Joint 2 backlash `eps` under `order`, joint 1 rigid under the FOM-VSC, from `q0`:
/// the class, amplitude, frequency and mean error of joint 2.
fn cosim(
    fmus: &Fmus,
    eps: f64,
    order: SurfaceOrder,
    decoupled: bool,
    q0: f64,
) -> (Class, f64, f64, f64) {
    let mut s = Scenario {
        stop_time: 40.0,
        step: 1e-3,
        joints: [joint(SurfaceOrder::First), joint(order)],
        ..Scenario::default()
    };
    for (name, v) in [
        ("decoupled", Value::Boolean(decoupled)),
        ("model2", Value::Integer(2)),
        ("eps2", Value::Real(eps)),
        ("q2_0", Value::Real(q0)),
    ] {
        s.robot.insert(name.into(), v);
    }
    let r = harness::run_with(fmus, &s, &RunOptions::default()).unwrap();
    let settings = classify::StateSettings::default();
    let v = classify::classify_run(&r, 2, &settings);
    let mean = tail_mean(&r.joints[1].e, settings.window);
    (v.class, v.amplitude, v.frequency, mean)
}

fn arm(eps: f64, decoupled: bool) -> RobotParams {
    let mut p = RobotParams {
        decoupled,
        ..RobotParams::default()
    };
    p.joints[1].model = JointModel::Backlash;
    p.joints[1].eps = eps;
    p
}

fn assert_near(orbit: &Rattle, a: f64, w: f64, what: &str) {
    let (ea, ew) = (a / orbit.amplitude - 1.0, w / orbit.frequency - 1.0);
    println!(
        "{what}: a {a:.4e} ({:+.2} %), w {w:.3} ({:+.2} %)",
        100.0 * ea,
        100.0 * ew
    );
    assert!(
        ew.abs() < 0.02,
        "{what}: frequency {w} vs {}",
        orbit.frequency
    );
    assert!(
        ea.abs() < 0.02,
        "{what}: amplitude {a} vs {}",
        orbit.amplitude
    );
}

#[test]
fn som_eps02_rests_from_afar_and_rattles_from_near() {
    let fmus = Fmus::new(fmu_dir());
    let som = vsc(SurfaceOrder::Second);
    let orbit = rattles_in_play(&RattleJoint::from_robot(&arm(0.2, true), 1, 0.2), &som)[0];
    let band = orbit.band.expect("a band").half_width;
    let (far, ..) = cosim(&fmus, 0.2, SurfaceOrder::Second, true, 0.3);
    assert_eq!(far, Class::Converged, "from 0.3 rad");
    let (near, a, w, mean) = cosim(&fmus, 0.2, SurfaceOrder::Second, true, 0.02);
    assert_eq!(near, Class::LimitCycle, "from 0.02 rad");
    assert_near(&orbit, a, w, "eps 0.2 SOM from 0.02 rad");
    assert!(mean.abs() <= 1.1 * band, "mean error {mean}, band {band}");
}

/// eps = 0 (plastic impacts): rest from 0.3 rad; from 0.02 rad an oscillation (its mean
/// drifting inside the band) that is the plastic orbit of the model.
#[test]
fn plastic_som_rests_from_afar_and_rattles_from_near() {
    let fmus = Fmus::new(fmu_dir());
    let som = vsc(SurfaceOrder::Second);
    let orbit = rattles_in_play(&RattleJoint::from_robot(&arm(0.0, true), 1, 0.0), &som)[0];
    let band = orbit.band.expect("a band").half_width;
    let (far, ..) = cosim(&fmus, 0.0, SurfaceOrder::Second, true, 0.3);
    assert_eq!(far, Class::Converged, "from 0.3 rad");
    let (near, a, w, mean) = cosim(&fmus, 0.0, SurfaceOrder::Second, true, 0.02);
    assert!(
        matches!(near, Class::LimitCycle | Class::Drifting),
        "from 0.02 rad: {near:?}"
    );
    assert_near(&orbit, a, w, "eps 0 SOM from 0.02 rad");
    assert!(mean.abs() <= 1.1 * band, "mean error {mean}, band {band}");
}

#[test]
fn coupled_fom_rattle_is_the_coupled_arm_orbit() {
    let fmus = Fmus::new(fmu_dir());
    let fom = vsc(SurfaceOrder::First);
    let p = arm(0.8, false);
    let arm = RattleArm::from_robot(&p, 1, 0.8, VscParams::default());
    // Seeded from a heavy free link (the link the other loop makes it see at low
    // frequency); the study's fallback seeds include it.
    let seeds = rattles_in_play(
        &RattleJoint {
            jl: 12.0,
            ..RattleJoint::from_robot(&p, 1, 0.8)
        },
        &fom,
    );
    let orbit = coupled_rattles(&arm, &fom, &seeds, 1e-5)
        .into_iter()
        .next()
        .expect("the coupled-arm orbit");
    assert!(orbit.stable, "{orbit:?}");
    assert!(orbit.frequency < 10.0, "{}", orbit.frequency);
    let (near, a, w, _) = cosim(&fmus, 0.8, SurfaceOrder::First, false, 0.02);
    assert_eq!(near, Class::LimitCycle, "from 0.02 rad");
    assert_near(&orbit, a, w, "coupled FOM from 0.02 rad");
}
