//! Rigid coupled arm: trajectory against an independent integration, energy.

use jointdf_physics::{JointModel, Robot, RobotParams};

/// docs/model.md sec. 1, written out independently of the crate: `[q1, q2, dq1, dq2]'`.
fn reference_rhs(p: &RobotParams, tau: [f64; 2], x: [f64; 4]) -> [f64; 4] {
    let (m1, m2, r1, r2, g) = (p.m1, p.m2, p.r1, p.r2, p.g);
    let (c1, c2, s2) = (x[0].cos(), x[1].cos(), x[1].sin());
    let c12 = (x[0] + x[1]).cos();
    let h11 = (m1 + m2) * r1 * r1 + m2 * r2 * r2 + 2.0 * m2 * r1 * r2 * c2 + p.j1m + p.j1g;
    let h12 = m2 * r2 * r2 + m2 * r1 * r2 * c2;
    let h22 = m2 * r2 * r2 + p.j2m + p.j2g;
    let cc1 = -m2 * r1 * r2 * s2 * (x[3] * x[3] + 2.0 * x[2] * x[3]);
    let cc2 = m2 * r1 * r2 * s2 * x[2] * x[2];
    let g1 = g * ((m1 + m2) * r1 * c1 + m2 * r2 * c12);
    let g2 = g * m2 * r2 * c12;
    let b1 = tau[0] - cc1 - g1;
    let b2 = tau[1] - cc2 - g2;
    let det = h11 * h22 - h12 * h12;
    [
        x[2],
        x[3],
        (h22 * b1 - h12 * b2) / det,
        (h11 * b2 - h12 * b1) / det,
    ]
}

fn rk4(p: &RobotParams, tau: [f64; 2], mut x: [f64; 4], t_end: f64, n: usize) -> [f64; 4] {
    let h = t_end / n as f64;
    let add = |a: [f64; 4], b: [f64; 4], s: f64| [0, 1, 2, 3].map(|i| a[i] + s * b[i]);
    for _ in 0..n {
        let k1 = reference_rhs(p, tau, x);
        let k2 = reference_rhs(p, tau, add(x, k1, h / 2.0));
        let k3 = reference_rhs(p, tau, add(x, k2, h / 2.0));
        let k4 = reference_rhs(p, tau, add(x, k3, h));
        x = [0, 1, 2, 3].map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    x
}

fn arm(g: f64) -> RobotParams {
    RobotParams {
        g,
        q0: [0.3, -0.5],
        dq0: [0.5, -0.2],
        ..RobotParams::default()
    }
}

#[test]
fn coupled_rigid_arm_with_gravity_matches_rk4_reference() {
    let p = arm(9.81);
    let tau = [20.0, -5.0];
    let x0 = [p.q0[0], p.q0[1], p.dq0[0], p.dq0[1]];
    // Reference: RK4 with 60000 steps; its own error is checked by halving the step.
    let r_fine = rk4(&p, tau, x0, 3.0, 60_000);
    let r_coarse = rk4(&p, tau, x0, 3.0, 30_000);
    let ref_err = (0..4)
        .map(|i| (r_fine[i] - r_coarse[i]).abs())
        .fold(0.0, f64::max);
    assert!(ref_err < 1e-9, "reference not converged: {ref_err:e}");

    // One call over 3 s: the step-size controller alone meets rtol = 1e-8.
    // h_max = 1 s so that the controller, not h_max, chooses the steps.
    let mut loose = p.clone();
    loose.solver.h_max = 1.0;
    let mut one = Robot::new(loose).unwrap();
    one.advance(3.0, tau).unwrap();
    let o1 = one.outputs(tau);
    let err_one = (o1.q[0] - r_fine[0]).abs().max((o1.q[1] - r_fine[1]).abs());
    println!(
        "rigid+gravity vs RK4, one 3 s call: |q| err {err_one:e} rad, {:?}",
        one.solver_stats()
    );
    assert!(err_one < 1e-6, "q error {err_one:e}");

    let mut robot = Robot::new(p.clone()).unwrap();
    for k in 1..=3000 {
        robot.advance(k as f64 * 1e-3, tau).unwrap();
    }
    let o = robot.outputs(tau);
    let err_q = (o.q[0] - r_fine[0]).abs().max((o.q[1] - r_fine[1]).abs());
    let err_dq = (o.dq[0] - r_fine[2]).abs().max((o.dq[1] - r_fine[3]).abs());
    println!(
        "rigid+gravity vs RK4 at 3 s, 1 ms calls: |q| err {err_q:e} rad, |dq'| err {err_dq:e} rad/s"
    );
    // The arm really moves (several rad), so the check is not vacuous.
    assert!((o.q[0] - p.q0[0]).abs() > 0.5);
    assert!(err_q < 1e-6, "q error {err_q:e}");
    assert!(err_dq < 1e-6, "dq error {err_dq:e}");
    // Direct feedthrough: ddq = H^-1 (tau - c - g).
    let f = reference_rhs(&p, tau, [o.q[0], o.q[1], o.dq[0], o.dq[1]]);
    assert!((o.ddq[0] - f[2]).abs() < 1e-12 && (o.ddq[1] - f[3]).abs() < 1e-12);
    assert_eq!(o.qm, o.q);
    assert_eq!(o.dqm, o.dq);
    let tau2 = [0.0, 3.0];
    let f2 = reference_rhs(&p, tau2, [o.q[0], o.q[1], o.dq[0], o.dq[1]]);
    let o2 = robot.outputs(tau2);
    assert!((o2.ddq[0] - f2[2]).abs() < 1e-12 && (o2.ddq[1] - f2[3]).abs() < 1e-12);
}

fn energy_drift(p: RobotParams, t_end: f64) -> f64 {
    let mut robot = Robot::new(p).unwrap();
    let e0 = robot.outputs([0.0; 2]).energy;
    let mut worst: f64 = 0.0;
    let n = (t_end / 1e-3).round() as usize;
    for k in 1..=n {
        robot.advance(k as f64 * 1e-3, [0.0; 2]).unwrap();
        let e = robot.outputs([0.0; 2]).energy;
        worst = worst.max(((e - e0) / e0).abs());
    }
    worst
}

#[test]
fn frictionless_rigid_arm_conserves_energy() {
    for g in [0.0, 9.81] {
        let mut p = arm(g);
        p.dq0 = [1.5, -2.0];
        let drift = energy_drift(p, 10.0);
        println!("rigid arm g = {g}: max relative energy drift over 10 s {drift:e}");
        assert!(drift < 1e-7, "g = {g}: drift {drift:e}");
    }
    // Decoupled plant: kinetic energy with the constant diagonal inertia.
    let mut p = arm(0.0);
    p.decoupled = true;
    p.dq0 = [1.0, -1.0];
    let r = Robot::new(p).unwrap();
    let e = r.outputs([0.0; 2]).energy;
    assert!((e - 0.5 * (15.75 + 9.0)).abs() < 1e-12, "{e}");
    // Flexible and backlash joints are not rigid: make sure the model switch is real.
    let mut p = arm(0.0);
    p.joints[1].model = JointModel::Flexible;
    assert!(Robot::new(p).is_ok());
}

#[test]
fn work_of_constant_torques_equals_energy_gain() {
    // Independent of the trajectory: E(t) - E(0) = tau . (q(t) - q(0)) for constant tau.
    let p = arm(9.81);
    let tau = [20.0, -5.0];
    let mut robot = Robot::new(p.clone()).unwrap();
    let e0 = robot.outputs(tau).energy;
    let mut worst: f64 = 0.0;
    for k in 1..=5000 {
        robot.advance(k as f64 * 1e-3, tau).unwrap();
        let o = robot.outputs(tau);
        let work = tau[0] * (o.q[0] - p.q0[0]) + tau[1] * (o.q[1] - p.q0[1]);
        worst = worst.max((o.energy - e0 - work).abs());
    }
    println!("rigid work balance over 5 s: max |dE - W| = {worst:e}");
    assert!(worst < 1e-7, "{worst:e}");
}
