//! The sampled loop's cycle on the study's case (decoupled arm, joint 2 flexible with the
//! SOM-VSC from q2 = 0.3 rad, h = 1 ms): an invariant circle, its period checked against
//! the exact crossings of the held-torque flow (the Robot under each step's torque, a
//! second method), attracting, and slower than the continuous-time loop's orbit.

mod common;

use jointdf_orbit::arm::{ArmState, ContinuousJoint, Controller, JointOde, RobotFlow, SampledLoop};
use jointdf_orbit::{
    CycleSettings, CycleStop, OdeFlow, Problem, Section, Settings, Stop, next_crossing,
    sampled_cycle, shoot,
};
use jointdf_physics::RobotParams;

fn params() -> RobotParams {
    common::flexible_joint2(true)
}

use common::som;

fn sampled() -> SampledLoop {
    SampledLoop {
        arm: ArmState::new(params()).unwrap(),
        // joint 1 without torque stays at rest: the decoupled joint 2 alone
        controllers: [Controller::None, Controller::Vsc(som())],
        reference: [0.0; 2],
        h: 1e-3,
    }
}

#[test]
fn sampled_cycle_is_an_attracting_invariant_circle_with_the_exact_crossing_period() {
    let lp = sampled();
    let seed = lp
        .run(&[0.0, 0.0, 0.3, 0.0, 0.0, 0.0], 0.0, 30000, |_, _, _| {})
        .unwrap();
    let settings = CycleSettings {
        joint: 1,
        period_guess: 0.06,
        perturbed: vec![2, 3, 4, 5],
        ..CycleSettings::default()
    };
    let c = sampled_cycle(&lp, &seed, 30.0, &settings);
    println!("{c:?}");
    assert_eq!(c.stop, CycleStop::InvariantCircle);
    assert!((c.steps_per_period - c.steps_per_period.round()).abs() > 0.1);
    // the circle's own direction is neutral (up to the N-step map's O(T/h - N) error),
    // the transverse ones contract beyond that error
    let tangent = c.tangent.unwrap();
    assert!((tangent - 1.0).abs() < 0.05, "{tangent}");
    assert!(c.max_multiplier.unwrap() < 1.0, "{:?}", c.max_multiplier);
    assert_eq!(c.stable(), Some(true));
    assert!(c.drift.abs() < 1e-6, "{}", c.drift);

    // Second method: the exact crossing times of q2 = mean, each located inside its
    // step on the arm under that step's held torque (the Robot's own flow).
    let arm = ArmState::new(params()).unwrap();
    let t0 = 30.0 + settings.settle as f64 * lp.h;
    let x = lp.run(&seed, 30.0, settings.settle, |_, _, _| {}).unwrap();
    let mut states = Vec::new();
    lp.run_outputs(&x, t0, 1800, |t, y, tau| {
        states.push((
            t,
            vec![y.q[0], y.dq[0], y.q[1], y.dq[1], y.qm[1] - y.q[1], y.dqm[1]],
            tau,
        ));
    })
    .unwrap();
    let section = Section::coordinate(6, 2, c.mean, 1);
    let mut ups = Vec::new();
    for w in states.windows(2) {
        let (t, xs, tau) = &w[0];
        if xs[2] < c.mean && w[1].1[2] >= c.mean {
            let flow = RobotFlow {
                arm: arm.clone(),
                tau: *tau,
            };
            let (_, dt) = next_crossing(&flow, xs, *t, &section, 0.0, lp.h, lp.h)
                .unwrap()
                .expect("a crossing inside the step");
            ups.push(t + dt);
        }
    }
    let exact = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    println!(
        "period: cycle {} exact crossings {exact} ({} cycles)",
        c.period,
        ups.len() - 1
    );
    assert!(
        (c.period - exact).abs() < 1e-5 * exact,
        "{} vs {exact}",
        c.period
    );

    // The continuous-time loop's orbit is faster: the hold's lag.
    let cj = ContinuousJoint::of(&params(), 1, Controller::Vsc(som())).unwrap();
    let flow = OdeFlow::new(JointOde::<4>(cj), true);
    let xc = vec![c.end[2], c.end[3], c.end[4], c.end[5]];
    let sec = Section::coordinate(4, 0, 0.0, 1);
    let (start, _) = next_crossing(&flow, &xc, 0.0, &sec, 0.0, 0.2, 0.003)
        .unwrap()
        .unwrap();
    let orbit = shoot(
        &flow,
        &Problem::Return {
            section: sec,
            min_time: 0.006,
            max_time: 0.2,
            probe: 0.003,
        },
        &start,
        &Settings {
            fd_rel: 1e-7,
            ..Settings::default()
        },
    );
    assert_eq!(orbit.stop, Stop::Converged);
    println!("continuous period {} sampled {}", orbit.period, c.period);
    assert!(c.period > orbit.period * 1.01 && c.period < orbit.period * 1.05);
}
