//! Flexible joints: linear step response against the matrix exponential, dissipation.

use jointdf_physics::{JointModel, Robot, RobotParams};
use nalgebra::{SMatrix, SVector};

fn flexible_arm(decoupled: bool) -> RobotParams {
    let mut p = RobotParams {
        decoupled,
        ..RobotParams::default()
    };
    p.joints[0].model = JointModel::Flexible;
    p.joints[1].model = JointModel::Flexible;
    p
}

/// exp(M t) [x0; 1] for one decoupled joint, with the torque as a constant fifth state:
/// L q'' = Km (qm - q), JM qm'' = tau - Bm qm' - Km (qm - q).
fn linear_response(l: f64, jm: f64, km: f64, bm: f64, tau: f64, x0: [f64; 4], t: f64) -> [f64; 4] {
    #[rustfmt::skip]
    let m = SMatrix::<f64, 5, 5>::from_row_slice(&[
        0.0,      1.0, 0.0,       0.0,      0.0,
        -km / l,  0.0, km / l,    0.0,      0.0,
        0.0,      0.0, 0.0,       1.0,      0.0,
        km / jm,  0.0, -km / jm,  -bm / jm, tau / jm,
        0.0,      0.0, 0.0,       0.0,      0.0,
    ]);
    let e = (m * t).exp();
    let y = e * SVector::<f64, 5>::from_row_slice(&[x0[0], x0[1], x0[2], x0[3], 1.0]);
    [y[0], y[1], y[2], y[3]]
}

#[test]
fn decoupled_step_response_equals_matrix_exponential() {
    let mut p = flexible_arm(true);
    p.q0 = [0.1, -0.2];
    p.dq0 = [0.2, -0.1];
    let tau = [3.0, -8.0];
    let links = [10.75, 4.0];
    let (km, bm, jm) = (2e4, 1e2, 5.0);
    let mut robot = Robot::new(p.clone()).unwrap();
    let mut worst: f64 = 0.0;
    let mut deflection: f64 = 0.0;
    for k in 1..=1000 {
        let t = k as f64 * 1e-3;
        robot.advance(t, tau).unwrap();
        let o = robot.outputs(tau);
        for i in 0..2 {
            let x0 = [p.q0[i], p.dq0[i], p.q0[i], p.dq0[i]];
            let r = linear_response(links[i], jm, km, bm, tau[i], x0, t);
            let got = [o.q[i], o.dq[i], o.qm[i], o.dqm[i]];
            for n in 0..4 {
                worst = worst.max((got[n] - r[n]).abs());
            }
            deflection = deflection.max((o.qm[i] - o.q[i]).abs());
            // ddq = Km (qm - q) / L, independent of tau (no feedthrough to the link).
            let ddq = km * (o.qm[i] - o.q[i]) / links[i];
            assert!((o.ddq[i] - ddq).abs() < 1e-9 * (1.0 + ddq.abs()));
        }
    }
    println!(
        "flexible vs expm over 1 s: max error {worst:e}, max deflection {deflection:e} rad, {:?}",
        robot.solver_stats()
    );
    assert!(deflection > 1e-5, "the spring must actually deflect");
    assert!(worst < 1e-7, "{worst:e}");
}

#[test]
fn flexible_arm_with_motor_damping_never_gains_energy() {
    for (g, decoupled) in [(0.0, false), (9.81, false), (0.0, true)] {
        let mut p = flexible_arm(decoupled);
        p.g = g;
        p.q0 = [0.3, -0.4];
        p.dq0 = [1.0, -2.0];
        let mut robot = Robot::new(p).unwrap();
        let e0 = robot.outputs([0.0; 2]).energy;
        let mut e_prev = e0;
        let mut gain: f64 = 0.0;
        for k in 1..=5000 {
            robot.advance(k as f64 * 1e-3, [0.0; 2]).unwrap();
            let e = robot.outputs([0.0; 2]).energy;
            gain = gain.max(e - e_prev);
            e_prev = e;
        }
        println!(
            "flexible g = {g}, decoupled = {decoupled}: E0 = {e0}, E(5 s) = {e_prev}, max gain per 1 ms {gain:e}"
        );
        assert!(gain <= 1e-9 * e0.abs().max(1.0), "gain {gain:e}");
        assert!(e_prev < e0 - 1e-3 * e0.abs().max(1.0), "no dissipation?");
    }
}

#[test]
fn flexible_without_damping_conserves_energy() {
    let mut p = flexible_arm(false);
    p.joints[0].bm = 0.0;
    p.joints[1].bm = 0.0;
    p.g = 9.81;
    p.dq0 = [1.0, -2.0];
    let mut robot = Robot::new(p).unwrap();
    let e0 = robot.outputs([0.0; 2]).energy;
    let mut dev: f64 = 0.0;
    for k in 1..=2000 {
        robot.advance(k as f64 * 1e-3, [0.0; 2]).unwrap();
        dev = dev.max((robot.outputs([0.0; 2]).energy - e0).abs() / e0.abs());
    }
    println!("flexible, Bm = 0: max relative energy deviation over 2 s {dev:e}");
    assert!(dev < 1e-7, "{dev:e}");
}
