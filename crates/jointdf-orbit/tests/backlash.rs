//! The free elastic backlash joint of the physics crate (decoupled joint 2, `eps = 1`,
//! zero torque): motor and link move freely in the play `h` and reverse their relative
//! velocity at each impact; with zero total momentum the motion is periodic with period
//! `2 h / |v_rel|`. The return map on `qm - q = 0` goes through the Robot's own impact
//! events.

use jointdf_orbit::arm::{ArmState, RobotFlow};
use jointdf_orbit::{Flow, Problem, Section, Settings, Stop, shoot};
use jointdf_physics::{JointModel, Robot, RobotParams};

#[test]
fn free_elastic_backlash_period_is_2h_over_vrel() {
    let mut p = RobotParams {
        decoupled: true,
        ..RobotParams::default()
    };
    p.joints[1].model = JointModel::Backlash;
    p.joints[1].eps = 1.0;
    p.solver.rtol = 1e-11;
    p.solver.atol = 1e-13;
    let h = p.joints[1].h;
    let (l, j) = (p.m2 * p.r2 * p.r2, p.j2m + p.j2g);
    let flow = RobotFlow {
        arm: ArmState::new(p).unwrap(),
        tau: [0.0; 2],
    };
    assert_eq!(flow.dim(), 6);
    // [q1, dq1, q2, dq2, qm2 - q2, dqm2], zero momentum l dq2 + j dqm2 = 0
    let v = 0.05;
    let seed = [0.0, 0.0, 0.1, -j * v / (l + j), 0.0, l * v / (l + j)];
    let period = 2.0 * h / v;
    let section = Section::coordinate(6, 4, 0.0, 1);
    let orbit = shoot(
        &flow,
        &Problem::Return {
            section,
            min_time: 0.05 * period,
            max_time: 3.0 * period,
            probe: 0.05 * period,
        },
        &seed,
        &Settings::default(),
    );
    println!(
        "{:?} {:?} {} {}",
        orbit.stop, orbit.x0, orbit.period, orbit.residual
    );
    let m = orbit.multipliers.as_ref().unwrap();
    println!(
        "period {} (2h/v = {period}), it {}, residual {:e}, multipliers {:?}",
        orbit.period, orbit.iterations, orbit.residual, m.all
    );
    assert_eq!(orbit.stop, Stop::Converged);
    assert!((orbit.period - period).abs() < 1e-9 * period);
    // conservative family: every multiplier on the unit circle (Jordan blocks of the
    // drift directions make the finite-difference eigenvalues accurate to sqrt(noise))
    assert!(
        m.all.iter().all(|z| (z.norm() - 1.0).abs() < 1e-3),
        "{:?}",
        m.all
    );
    // two impacts per period in the Robot itself
    let mut r = flow.arm.robot(&seed, 0.0).unwrap();
    r.advance(orbit.period, [0.0; 2]).unwrap();
    assert_eq!(r.outputs([0.0; 2]).impacts, [0, 2]);
    let _: &Robot = &r;
}
