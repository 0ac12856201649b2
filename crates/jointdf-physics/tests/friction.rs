//! Friction joints: coast-down, sticking, breakaway, dissipation.

use jointdf_physics::{JointEventKind, JointMode, JointModel, Robot, RobotParams};

fn friction_arm(decoupled: bool) -> RobotParams {
    let mut p = RobotParams {
        decoupled,
        ..RobotParams::default()
    };
    p.joints[0].model = JointModel::Friction;
    p.joints[1].model = JointModel::Friction;
    p
}

#[test]
fn coast_down_stops_at_the_analytic_time_and_position() {
    // Decoupled joint 1: J v' = -Kc - B v, J = 10.75 + 5 = 15.75.
    let (j, kc, b, v0, q0): (f64, f64, f64, f64, f64) = (15.75, 5.0, 0.5, 2.0, 0.1);
    let t_stop = j / b * (1.0 + b * v0 / kc).ln();
    let q_stop = q0 + j * v0 / b - kc / b * t_stop;
    let mut p = friction_arm(true);
    p.q0 = [q0, 0.0];
    p.dq0 = [v0, 0.0];
    let mut robot = Robot::new(p).unwrap();
    let mut worst_v: f64 = 0.0;
    for k in 1..=8000 {
        let t = k as f64 * 1e-3;
        robot.advance(t, [0.0; 2]).unwrap();
        let o = robot.outputs([0.0; 2]);
        if t < t_stop {
            let v = (v0 + kc / b) * (-b * t / j).exp() - kc / b;
            worst_v = worst_v.max((o.dq[0] - v).abs());
        }
    }
    let ev = robot.last_event().unwrap();
    assert_eq!((ev.joint, ev.kind), (0, JointEventKind::Stop));
    let o = robot.outputs([0.0; 2]);
    println!(
        "coast-down: stop time err {:e} s, position err {:e} rad, velocity err before the stop {worst_v:e}",
        ev.t - t_stop,
        o.q[0] - q_stop
    );
    assert!((ev.t - t_stop).abs() < 1e-6, "stop at {} vs {t_stop}", ev.t);
    assert!((o.q[0] - q_stop).abs() < 1e-6, "q {} vs {q_stop}", o.q[0]);
    assert!(worst_v < 1e-6);
    assert_eq!(o.dq[0], 0.0);
    assert_eq!(robot.modes()[0], JointMode::Stuck);
    // Joint 2 never moved.
    assert_eq!((o.q[1], o.dq[1]), (0.0, 0.0));
}

#[test]
fn joint_at_rest_below_static_level_stays_exactly_at_rest() {
    for decoupled in [true, false] {
        let mut p = friction_arm(decoupled);
        p.joints[0].fs = 8.0;
        p.joints[1].fs = 8.0;
        p.q0 = [0.4, -0.7];
        let q0 = p.q0;
        let mut robot = Robot::new(p).unwrap();
        for k in 1..=2000 {
            // Torques below Fs but above Kc, changing every step.
            let tau = [
                7.9 * (k as f64 * 0.01).sin(),
                -7.9 * (k as f64 * 0.013).cos(),
            ];
            robot.advance(k as f64 * 1e-3, tau).unwrap();
            let o = robot.outputs(tau);
            assert_eq!(o.q, q0, "decoupled = {decoupled}");
            assert_eq!(o.dq, [0.0; 2]);
            assert_eq!(o.ddq, [0.0; 2]);
        }
        assert_eq!(robot.modes(), [JointMode::Stuck; 2]);
    }
}

#[test]
fn breakaway_above_static_level() {
    // Decoupled joint 2 (J = 9): stuck at 7.99 < Fs = 8, moves at 8.01 with
    // J v' = tau - Kc - B v.
    let mut p = friction_arm(true);
    p.joints[1].fs = 8.0;
    let mut robot = Robot::new(p).unwrap();
    robot.advance(0.5, [0.0, 7.99]).unwrap();
    assert_eq!(robot.outputs([0.0, 7.99]).dq[1], 0.0);
    // Direct feedthrough: outputs() already sees the breakaway for 8.01.
    let o = robot.outputs([0.0, 8.01]);
    assert!(
        (o.ddq[1] - (8.01 - 5.0) / 9.0).abs() < 1e-14,
        "{}",
        o.ddq[1]
    );
    assert_eq!(robot.outputs([0.0, 7.99]).ddq[1], 0.0);
    let tau = 8.01;
    for k in 1..=1000 {
        robot.advance(0.5 + k as f64 * 1e-3, [0.0, tau]).unwrap();
    }
    let t = 1.0;
    let v = (tau - 5.0) / 0.5 * (1.0 - (-0.5 * t / 9.0_f64).exp());
    let o = robot.outputs([0.0, tau]);
    println!("breakaway: velocity err {:e}", o.dq[1] - v);
    assert!((o.dq[1] - v).abs() < 1e-9);
    assert_eq!(robot.modes()[1], JointMode::SlidingPos);
    // Negative direction likewise.
    let mut p = friction_arm(true);
    p.joints[0].fs = 6.0;
    let mut robot = Robot::new(p).unwrap();
    robot.advance(0.1, [-6.0, 0.0]).unwrap();
    assert_eq!(robot.modes()[0], JointMode::Stuck);
    robot.advance(0.2, [-6.01, 0.0]).unwrap();
    assert_eq!(robot.modes()[0], JointMode::SlidingNeg);
    assert!(robot.outputs([0.0; 2]).dq[0] < 0.0);
}

#[test]
fn coupled_friction_arm_dissipates_and_sticks() {
    // Coupled arm, both joints with friction (Fs > Kc at joint 2), zero torque: the
    // energy never increases and the arm comes to rest; one joint may stick while the
    // other still moves (constraint torque from the constrained dynamics).
    let mut p = friction_arm(false);
    p.joints[1].fs = 7.0;
    p.dq0 = [2.0, -3.0];
    let mut robot = Robot::new(p).unwrap();
    let mut e_prev = robot.outputs([0.0; 2]).energy;
    let e0 = e_prev;
    let mut max_gain: f64 = 0.0;
    let mut one_stuck_other_moving = false;
    for k in 1..=20_000 {
        robot.advance(k as f64 * 1e-3, [0.0; 2]).unwrap();
        let o = robot.outputs([0.0; 2]);
        max_gain = max_gain.max(o.energy - e_prev);
        e_prev = o.energy;
        let m = robot.modes();
        if (m[0] == JointMode::Stuck) != (m[1] == JointMode::Stuck) {
            one_stuck_other_moving = true;
        }
    }
    let o = robot.outputs([0.0; 2]);
    println!(
        "coupled friction: E0 = {e0}, E(20 s) = {}, max gain per 1 ms {max_gain:e}, stats {:?}",
        o.energy,
        robot.solver_stats()
    );
    assert!(max_gain <= 1e-9 * e0, "energy gained {max_gain:e}");
    assert_eq!(o.dq, [0.0; 2]);
    assert_eq!(robot.modes(), [JointMode::Stuck; 2]);
    assert!(one_stuck_other_moving);
}

#[test]
fn coupled_stuck_joint_breaks_away_when_the_reaction_torque_reaches_fs() {
    // Joint 1 friction (Fs = Kc = 5), joint 2 rigid driven by tau2 = 4, tau1 = 0.
    // While joint 1 sticks, H22 q2'' = tau2 (c2 = 0 since q1' = 0), so q2 = a t^2 / 2,
    // a = 4 / 9, and the friction torque holding joint 1 is
    // F1 = tau1 - c1 - H12 q2'' = m2 r1 r2 S2 q2'^2 - (m2 r2^2 + m2 r1 r2 C2) a.
    let mut p = RobotParams::default();
    p.joints[0].model = JointModel::Friction;
    let (m2, r1, r2) = (p.m2, p.r1, p.r2);
    let a = 4.0 / (m2 * r2 * r2 + 5.0);
    let f1 = |t: f64| {
        let (q2, v2) = (0.5 * a * t * t, a * t);
        m2 * r1 * r2 * q2.sin() * v2 * v2 - (m2 * r2 * r2 + m2 * r1 * r2 * q2.cos()) * a
    };
    assert!(f1(0.0).abs() < 5.0);
    // First time |F1| = 5, by bisection on a fine scan.
    let mut t0 = 0.0;
    while f1(t0 + 1e-3).abs() < 5.0 {
        t0 += 1e-3;
    }
    let (mut lo, mut hi) = (t0, t0 + 1e-3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f1(mid).abs() < 5.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let t_break = hi;
    let mut robot = Robot::new(p).unwrap();
    let mut k = 0;
    while robot.modes()[0] == JointMode::Stuck {
        k += 1;
        robot.advance(k as f64 * 1e-3, [0.0, 4.0]).unwrap();
        let o = robot.outputs([0.0, 4.0]);
        if robot.modes()[0] == JointMode::Stuck {
            assert_eq!((o.q[0], o.dq[0], o.ddq[0]), (0.0, 0.0, 0.0));
            let t = robot.time();
            assert!(
                (o.q[1] - 0.5 * a * t * t).abs() < 1e-9,
                "joint 2 at t = {t}"
            );
        }
        assert!(k < 10_000, "never broke away");
    }
    let ev = robot.last_event().unwrap();
    println!(
        "coupled breakaway at {} s, analytic {t_break} s, err {:e}",
        ev.t,
        ev.t - t_break
    );
    assert_eq!((ev.joint, ev.kind), (0, JointEventKind::Breakaway));
    assert!((ev.t - t_break).abs() < 1e-9);
}
