//! The continuous-time loop of the coupled arm ([`ContinuousArm`]): its accelerations are
//! the physics crate's Robot's (a second implementation of docs/model.md sec. 1-2), its
//! trajectory is the limit of the sampled loop as the step goes to 0, and the orbit of
//! the study's coupled case (joint 2 flexible, SOM-VSC; joint 1 rigid, FOM-VSC) has the
//! period of a sampled loop with a fine step (h = 20 us).

mod common;

use jointdf_orbit::arm::{ArmState, Controller, SampledLoop};
use jointdf_orbit::continuous_arm::{ArmOde, ContinuousArm};
use jointdf_orbit::{
    CycleSettings, CycleStop, Flow, Problem, Section, Settings, Stop, next_crossing, sampled_cycle,
    shoot,
};
use jointdf_physics::RobotParams;
use jointdf_physics::controllers::VscParams;
use jointdf_physics::ode::OdeSystem;

fn params(decoupled: bool) -> RobotParams {
    RobotParams {
        g: 9.81,
        ..common::flexible_joint2(decoupled)
    }
}

fn fom() -> Controller {
    Controller::Vsc(VscParams::default())
}

fn som() -> Controller {
    Controller::Vsc(common::som())
}

#[test]
fn accelerations_are_the_robots() {
    for decoupled in [false, true] {
        let p = params(decoupled);
        let arm = ArmState::new(p.clone()).unwrap();
        // free coordinates (q1, q1', q2, q2', qm2 - q2, qm2')
        let x = [0.4, -1.3, 0.9, 2.1, 1e-3, 0.7];
        let robot = arm.robot(&x, 0.0).unwrap();
        let y = robot.outputs([0.0; 2]);
        let ode = ArmOde {
            params: p,
            controllers: [Controller::None, Controller::None],
            reference: [0.0; 2],
        };
        let full = [x[0], x[2], x[1], x[3], 0.0, x[4], 0.0, x[5]];
        let mut dx = [0.0; 8];
        ode.rhs(0.0, &full, &mut dx);
        println!(
            "decoupled {decoupled}: own {:?} robot {:?}",
            &dx[2..4],
            y.ddq
        );
        for j in 0..2 {
            assert!((dx[2 + j] - y.ddq[j]).abs() < 1e-12 * (1.0 + y.ddq[j].abs()));
        }
    }
}

fn coupled_loops(h: f64) -> (ContinuousArm, SampledLoop) {
    let mut p = params(false);
    p.g = 0.0;
    let ca = ContinuousArm::new(&p, [fom(), som()], [0.0; 2]).unwrap();
    let lp = SampledLoop {
        arm: ArmState::new(p).unwrap(),
        controllers: [fom(), som()],
        reference: [0.0; 2],
        h,
    };
    (ca, lp)
}

#[test]
fn the_sampled_loop_tends_to_the_continuous_one_as_the_step_shrinks() {
    let x0 = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0];
    let (ca, _) = coupled_loops(1.0);
    let xc = ca.advance(&x0, 0.0, 0.2).unwrap();
    let mut errs = Vec::new();
    for h in [1e-4, 5e-5] {
        let (_, lp) = coupled_loops(h);
        let xs = lp
            .run(&x0, 0.0, (0.2 / h).round() as usize, |_, _, _| {})
            .unwrap();
        let e = (xs[2] - xc[2]).abs();
        println!("h {h}: q2 {} continuous {} error {e:e}", xs[2], xc[2]);
        errs.push(e);
    }
    // first order in h: halving the step halves the error
    assert!(
        errs[1] < 0.7 * errs[0] && errs[1] > 0.3 * errs[0],
        "{errs:?}"
    );
}

#[test]
fn coupled_orbit_has_the_period_of_the_finely_sampled_loop() {
    let (ca, lp) = coupled_loops(2e-5);
    let x0 = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0];
    // the slow sliding motion of both joints settles over ~20 s; the fast cycle rides on
    // it: the section at the mean of q2 over a stretch
    let mut x = ca.advance(&x0, 0.0, 30.0).unwrap();
    let mut mean = 0.0;
    for k in 0..200 {
        x = ca.advance(&x, 30.0 + k as f64 * 1e-3, 1e-3).unwrap();
        mean += x[2] / 200.0;
    }
    let section = Section::coordinate(6, 2, mean, 1);
    let probe = 0.002;
    let (start, _) = next_crossing(&ca, &x, 0.0, &section, 0.0, 0.5, probe)
        .unwrap()
        .expect("an oscillation");
    let orbit = shoot(
        &ca,
        &Problem::Return {
            section,
            min_time: 2.0 * probe,
            max_time: 0.3,
            probe,
        },
        &start,
        &Settings {
            fd_rel: 1e-7,
            ..Settings::default()
        },
    );
    println!(
        "coupled continuous orbit: {:?} period {} (w {}) it {} multipliers {:?}",
        orbit.stop,
        orbit.period,
        std::f64::consts::TAU / orbit.period,
        orbit.iterations,
        orbit.multipliers.as_ref().map(|m| m.max_modulus)
    );
    assert_eq!(orbit.stop, Stop::Converged);
    let c = sampled_cycle(
        &lp,
        &orbit.x0,
        0.0,
        &CycleSettings {
            joint: 1,
            settle: 5000,
            periods: 10,
            period_guess: orbit.period,
            stability: false,
            ..CycleSettings::default()
        },
    );
    println!("finely sampled: {:?} period {}", c.stop, c.period);
    assert!(matches!(
        c.stop,
        CycleStop::InvariantCircle | CycleStop::Locked(_)
    ));
    assert!((c.period - orbit.period).abs() < 2e-3 * orbit.period);
}
