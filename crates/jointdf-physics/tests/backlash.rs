//! Backlash joints: impact law, accumulation into contact, momentum, energy, h = 0.

use jointdf_physics::robot::ACCUMULATION_TIME;
use jointdf_physics::{JointEventKind, JointMode, JointModel, Robot, RobotParams};

fn backlash_arm(decoupled: bool, eps: f64, h: f64) -> RobotParams {
    let mut p = RobotParams {
        decoupled,
        ..RobotParams::default()
    };
    for j in &mut p.joints {
        j.model = JointModel::Backlash;
        j.eps = eps;
        j.h = h;
    }
    p
}

/// Decoupled joint 2: link inertia 4.0, motor side 5.0.
const JL: f64 = 4.0;
const JM: f64 = 5.0;

#[test]
fn first_impact_follows_eq_4() {
    for eps in [0.0, 0.3, 0.8, 1.0] {
        let (tau, v0, h) = (3.0, 0.3, 0.018);
        let mut p = backlash_arm(true, eps, h);
        p.dq0 = [0.0, v0];
        let mut robot = Robot::new(p).unwrap();
        // The motor accelerates at tau / JM relative to the link (which coasts at v0)
        // and meets the wall after the half play h/2.
        let a = tau / JM;
        let t_imp = (h / a).sqrt();
        let vm = v0 + a * t_imp;
        let vl = v0;
        // Eq. (4a, 4b) with J_ii = link, J_im = motor, pre-impact velocities.
        let vl_after = (vl * (JL - eps * JM) + vm * JM * (1.0 + eps)) / (JL + JM);
        let vm_after = (vl * JL * (1.0 + eps) + vm * (JM - eps * JL)) / (JL + JM);
        let t_check = t_imp + 1e-3;
        let mut t = 0.0;
        while t < t_check - 1e-12 {
            t = (t + 1e-3).min(t_check);
            robot.advance(t, [0.0, tau]).unwrap();
        }
        let ev = robot.last_event().unwrap();
        let o = robot.outputs([0.0, tau]);
        assert_eq!(o.impacts, [0, 1], "eps = {eps}");
        // After the impact: the link coasts, the motor accelerates again (or, for
        // eps = 0 pushing, both move together in contact).
        let dt = t_check - t_imp;
        let (vl_now, vm_now) = if eps == 0.0 {
            assert_eq!(robot.modes()[1], JointMode::ContactPos);
            let v = vl_after + tau / (JL + JM) * dt;
            (v, v)
        } else {
            assert_eq!(ev.kind, JointEventKind::Impact);
            (vl_after, vm_after + a * dt)
        };
        let err_t = (ev.t - t_imp).abs();
        let err_v = (o.dq[1] - vl_now).abs().max((o.dqm[1] - vm_now).abs());
        println!("eps = {eps}: impact time err {err_t:e} s, post-impact velocity err {err_v:e}");
        assert!(err_t < 1e-12, "eps = {eps}: impact at {} vs {t_imp}", ev.t);
        assert!(
            err_v < 1e-9,
            "eps = {eps}: velocities {:?} {:?}",
            o.dq,
            o.dqm
        );
    }
}

#[test]
fn impacts_accumulate_into_contact_under_constant_torque() {
    for eps in [0.3, 0.8, 0.95] {
        let tau = 2.0;
        let mut p = backlash_arm(true, eps, 0.018);
        p.dq0 = [0.0, 0.0];
        let mut robot = Robot::new(p).unwrap();
        let mut contact_at = None;
        // Relative motion in free play: acceleration a = tau / JM (the link is free);
        // first impact at sqrt(h / a) with relative speed v = a t; the rebounds of
        // speed eps^n v return after 2 eps^n v / a (the Zeno limit at
        // t_imp + 2 eps v / (a (1 - eps))); the sequence is merged into contact at the
        // first impact whose rebound would return within ACCUMULATION_TIME.
        let a = tau / JM;
        let t_imp = (0.018 / a).sqrt();
        let v = a * t_imp;
        let mut t_acc = t_imp;
        let mut rebound = eps * v;
        while 2.0 * rebound / a > ACCUMULATION_TIME {
            t_acc += 2.0 * rebound / a;
            rebound *= eps;
        }
        let zeno = t_imp + 2.0 * eps * v / (a * (1.0 - eps));
        assert!(t_acc < zeno && zeno - t_acc < ACCUMULATION_TIME / (1.0 - eps));
        for k in 1..=12_000 {
            robot.advance(k as f64 * 1e-3, [0.0, tau]).unwrap();
            if contact_at.is_none() && robot.modes()[1] == JointMode::ContactPos {
                contact_at = Some(k as f64 * 1e-3);
            }
            // Momentum of the decoupled joint: JM dqm + JL dq = tau t (impulses are
            // internal), in free play and contact alike.
            let o = robot.outputs([0.0, tau]);
            let mom = JM * o.dqm[1] + JL * o.dq[1];
            let t = k as f64 * 1e-3;
            assert!(
                (mom - tau * t).abs() < 1e-9 * (1.0 + tau * t),
                "eps = {eps}, t = {t}: {mom}"
            );
        }
        let o = robot.outputs([0.0, tau]);
        let stats = robot.solver_stats();
        println!(
            "eps = {eps}: contact from t = {contact_at:?} after {} impacts, {stats:?}",
            o.impacts[1]
        );
        assert_eq!(robot.modes()[1], JointMode::ContactPos);
        let contact_at = contact_at.unwrap();
        println!("  predicted accumulation at {t_acc} s, contact mode seen at {contact_at} s");
        assert!(contact_at >= t_acc - 1e-9 && contact_at <= t_acc + 1.01e-3);
        assert!(o.impacts[1] >= 2);
        assert_eq!(o.dq[1], o.dqm[1]);
        // qm = q + h/2 up to the rounding of the sum.
        assert!((o.qm[1] - o.q[1] - 0.009).abs() <= 4.0 * f64::EPSILON * o.q[1].abs());
        // Bounded work: a few internal steps per impact plus one per call.
        assert!(
            stats.accepted + stats.rejected < 12_000 + 10 * o.impacts[1] as u64,
            "{stats:?}"
        );
        // In contact the pair moves as one body: ddq = tau / (JL + JM).
        assert!((o.ddq[1] - tau / (JL + JM)).abs() < 1e-14);
    }
}

#[test]
fn accumulation_inside_one_long_call_is_cheap() {
    let mut p = backlash_arm(true, 0.8, 0.018);
    p.solver.h_max = 1.0;
    let mut robot = Robot::new(p).unwrap();
    robot.advance(5.0, [0.0, 2.0]).unwrap();
    let s = robot.solver_stats();
    let n = robot.outputs([0.0; 2]).impacts[1] as u64;
    println!("one 5 s call: {n} impacts, {s:?}");
    assert_eq!(robot.modes()[1], JointMode::ContactPos);
    assert!(s.accepted + s.rejected < 10 * n + 100, "{s:?}");
}

fn energy_track(p: RobotParams, t_end: f64) -> (f64, f64, f64, [i32; 2]) {
    energy_track_after_pulse(p, [0.0; 2], 0, t_end)
}

/// Applies `pulse` for the first `n_pulse` 1 ms calls, then zero torque until `t_end`.
/// Returns (E after the pulse, max relative deviation from it, largest increase over one
/// call relative to it, impacts).
fn energy_track_after_pulse(
    p: RobotParams,
    pulse: [f64; 2],
    n_pulse: usize,
    t_end: f64,
) -> (f64, f64, f64, [i32; 2]) {
    let mut robot = Robot::new(p).unwrap();
    for k in 1..=n_pulse {
        robot.advance(k as f64 * 1e-3, pulse).unwrap();
    }
    let e0 = robot.outputs([0.0; 2]).energy;
    let (mut e_prev, mut dev, mut gain): (f64, f64, f64) = (e0, 0.0, 0.0);
    let n = (t_end / 1e-3).round() as usize;
    for k in n_pulse + 1..=n {
        robot.advance(k as f64 * 1e-3, [0.0; 2]).unwrap();
        let e = robot.outputs([0.0; 2]).energy;
        dev = dev.max((e - e0).abs() / e0);
        gain = gain.max((e - e_prev) / e0);
        e_prev = e;
    }
    (e0, dev, gain, robot.outputs([0.0; 2]).impacts)
}

#[test]
fn elastic_backlash_conserves_energy() {
    // Coupled arm, zero torque, nonzero initial velocities: the coupling makes links
    // and motors drift apart, so real impacts happen.
    let mut p = backlash_arm(false, 1.0, 0.018);
    p.g = 9.81;
    p.q0 = [0.2, 0.5];
    p.dq0 = [1.0, -1.5];
    let (e0, dev, _, impacts) = energy_track(p, 10.0);
    println!("eps = 1, coupled: E0 = {e0}, max |dE|/E0 = {dev:e}, impacts {impacts:?}");
    assert!(dev < 1e-7, "{dev:e}");
    assert!(impacts[0] > 10 && impacts[1] > 10, "{impacts:?}");
    // Decoupled joints (aligned at start, so nothing would happen without input): a
    // 0.2 s torque pulse sets the motors bouncing in the play, then 9.8 s unforced.
    let mut p = backlash_arm(true, 1.0, 0.018);
    p.dq0 = [0.3, -0.2];
    let (e0, dev, _, impacts) = energy_track_after_pulse(p, [8.0, -5.0], 200, 10.0);
    println!("eps = 1, decoupled: E0 = {e0}, max |dE|/E0 = {dev:e}, impacts {impacts:?}");
    assert!(dev < 1e-7, "{dev:e}");
    assert!(impacts[0] > 10 && impacts[1] > 10, "{impacts:?}");
}

#[test]
fn inelastic_backlash_never_gains_energy() {
    for eps in [0.0, 0.5, 0.8] {
        let mut p = backlash_arm(false, eps, 0.018);
        p.g = 9.81;
        p.q0 = [0.2, 0.5];
        p.dq0 = [1.0, -1.5];
        let (e0, dev, gain, impacts) = energy_track(p, 10.0);
        println!(
            "eps = {eps}: E0 = {e0}, max |dE|/E0 = {dev:e}, max gain/E0 = {gain:e}, impacts {impacts:?}"
        );
        assert!(gain < 1e-9, "eps = {eps}: gain {gain:e}");
        assert!(dev > 1e-3, "eps = {eps}: no dissipation at all?");
    }
}

#[test]
fn zero_play_is_permanent_contact_and_matches_rigid_arm() {
    // h = 0: the backlash joint behaves as a rigid one, also when the torque reverses.
    let mut pb = backlash_arm(false, 0.8, 0.0);
    pb.joints[0].model = JointModel::Rigid;
    pb.q0 = [0.1, 0.2];
    pb.dq0 = [0.3, -0.4];
    let mut pr = pb.clone();
    pr.joints[1].model = JointModel::Rigid;
    let mut b = Robot::new(pb).unwrap();
    let mut r = Robot::new(pr).unwrap();
    let mut worst: f64 = 0.0;
    let mut sides = [false; 2];
    for k in 1..=3000 {
        let t = k as f64 * 1e-3;
        let tau = [3.0 * (2.0 * t).sin(), 4.0 * (5.0 * t).cos()];
        b.advance(t, tau).unwrap();
        r.advance(t, tau).unwrap();
        let (ob, or) = (b.outputs(tau), r.outputs(tau));
        for i in 0..2 {
            worst = worst
                .max((ob.q[i] - or.q[i]).abs())
                .max((ob.dq[i] - or.dq[i]).abs());
        }
        worst = worst.max((ob.qm[1] - ob.q[1]).abs());
        match b.modes()[1] {
            JointMode::ContactPos => sides[0] = true,
            JointMode::ContactNeg => sides[1] = true,
            m => panic!("mode {m:?} at t = {t}"),
        }
    }
    let ob = b.outputs([0.0; 2]);
    println!(
        "h = 0 vs rigid: max state difference {worst:e}, impacts {:?}, {:?}",
        ob.impacts,
        b.solver_stats()
    );
    assert!(worst < 1e-7, "{worst:e}");
    assert!(
        sides[0] && sides[1],
        "the contact side should change with the torque"
    );
    assert_eq!(ob.impacts, [0, 0]);
}

#[test]
fn zero_play_contact_side_changes_inside_a_call() {
    // No torque at joint 2, so its contact torque comes from the coupling alone and
    // changes sign between communication points; long calls (50 ms).
    let mut pb = backlash_arm(false, 0.5, 0.0);
    pb.joints[0].model = JointModel::Rigid;
    pb.dq0 = [1.0, -0.5];
    let mut pr = pb.clone();
    pr.joints[1].model = JointModel::Rigid;
    let mut b = Robot::new(pb).unwrap();
    let mut r = Robot::new(pr).unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=100 {
        let t = k as f64 * 0.05;
        let tau = [2.0 * (1.3 * t).sin(), 0.0];
        b.advance(t, tau).unwrap();
        r.advance(t, tau).unwrap();
        let (ob, or) = (b.outputs(tau), r.outputs(tau));
        for i in 0..2 {
            worst = worst
                .max((ob.q[i] - or.q[i]).abs())
                .max((ob.dq[i] - or.dq[i]).abs());
        }
        assert!(b.modes()[1] != JointMode::Free || b.outputs(tau).dq[1] == b.outputs(tau).dqm[1]);
    }
    let st = b.solver_stats();
    println!("h = 0, side changes inside calls: max difference {worst:e}, {st:?}");
    assert!(
        st.events >= 2,
        "the contact side never changed inside a call: {st:?}"
    );
    assert_eq!(b.outputs([0.0; 2]).impacts, [0, 0]);
    assert!(worst < 1e-7, "{worst:e}");
}

#[test]
fn switching_torque_with_backlash_does_not_crawl() {
    // A bang-bang torque (like a saturated VSC) reversing every 150 ms on a coupled arm
    // with backlash at both joints: every reversal sends the motors across the play
    // (about 0.13 s at 2 rad/s^2) and starts a new impact sequence.
    let mut p = backlash_arm(false, 0.8, 0.018);
    p.dq0 = [0.2, -0.1];
    let mut robot = Robot::new(p).unwrap();
    let start = std::time::Instant::now();
    for k in 1..=5000 {
        let s = if (k / 150_usize).is_multiple_of(2) {
            1.0
        } else {
            -1.0
        };
        let tau = [10.0 * s, -10.0 * s];
        robot.advance(k as f64 * 1e-3, tau).unwrap();
    }
    let o = robot.outputs([0.0; 2]);
    let st = robot.solver_stats();
    println!(
        "bang-bang 5 s: impacts {:?}, {st:?}, wall time {:?}",
        o.impacts,
        start.elapsed()
    );
    assert!(o.impacts[0] > 50 && o.impacts[1] > 50, "{:?}", o.impacts);
    assert!(start.elapsed().as_secs_f64() < 5.0);
    assert!(st.accepted + st.rejected < 100_000, "{st:?}");
}

#[test]
fn both_joints_in_contact_on_the_coupled_arm_obey_the_work_balance() {
    // Constant torques push both motors into their walls; the two impact sequences
    // accumulate (solved jointly) and both joints end in contact. In contact no energy is
    // lost, so the energy gain equals the work of the constant torques, tau . delta qm.
    let mut p = backlash_arm(false, 0.8, 0.018);
    p.q0 = [0.3, -0.5];
    let tau = [6.0, 2.0];
    let mut robot = Robot::new(p).unwrap();
    for k in 1..=1000 {
        robot.advance(k as f64 * 1e-3, tau).unwrap();
    }
    assert_eq!(
        robot.modes(),
        [JointMode::ContactPos, JointMode::ContactPos]
    );
    let o1 = robot.outputs(tau);
    for k in 1001..=2000 {
        robot.advance(k as f64 * 1e-3, tau).unwrap();
    }
    let o2 = robot.outputs(tau);
    assert_eq!(
        robot.modes(),
        [JointMode::ContactPos, JointMode::ContactPos]
    );
    assert_eq!(o1.impacts, o2.impacts);
    let work = tau[0] * (o2.qm[0] - o1.qm[0]) + tau[1] * (o2.qm[1] - o1.qm[1]);
    let de = o2.energy - o1.energy;
    println!(
        "two contacts: impacts {:?}, dE = {de}, work = {work}, err {:e}",
        o2.impacts,
        de - work
    );
    assert!(work > 1.0);
    assert!((de - work).abs() < 1e-8 * work, "{de} vs {work}");
}

/// Impacts of joint 2 and its contact mode after `n` 1 ms calls of `tau(k)`.
fn count_impacts(robot: &mut Robot, from: usize, to: usize, tau: impl Fn(usize) -> f64) -> i32 {
    for k in from + 1..=to {
        robot.advance(k as f64 * 1e-3, [0.0, tau(k)]).unwrap();
        // The harness reads the outputs at every communication point.
        let _ = robot.outputs([0.0, tau(k)]);
    }
    robot.outputs([0.0, tau(to)]).impacts[1]
}

#[test]
fn a_resting_contact_is_not_counted_as_impacts() {
    for eps in [0.0, 0.5, 0.8] {
        // Pushed against one side under a constant torque: the impacts accumulate into
        // contact within the first second, then the pair moves as one body and the count
        // stays.
        let mut robot = Robot::new(backlash_arm(true, eps, 0.018)).unwrap();
        let n1 = count_impacts(&mut robot, 0, 3000, |_| 2.0);
        assert_eq!(robot.modes()[1], JointMode::ContactPos, "eps = {eps}");
        let n2 = count_impacts(&mut robot, 3000, 6000, |_| 2.0);
        println!("eps = {eps}: {n1} impacts into contact, {n2} after 3 s more in contact");
        assert!(n1 >= 1, "eps = {eps}");
        assert_eq!(n2, n1, "eps = {eps}: a resting contact counted as impacts");
        // At rest against the side with a torque that chatters in sign at rounding level
        // from step to step (a regulated joint at rest): the sides touch and part with
        // relative velocities of ~1e-16 rad/s, no velocity jump: no impact either.
        let n3 = count_impacts(&mut robot, 6000, 9000, |k| {
            if k % 2 == 0 { 1e-14 } else { -1e-14 }
        });
        println!(
            "eps = {eps}: {} more impacts under a chattering rest torque",
            n3 - n2
        );
        assert_eq!(n3, n2, "eps = {eps}: contact re-entries counted as impacts");
    }
}

#[test]
fn an_elastic_free_rattle_counts_every_impact() {
    // A torque pulse shorter than the time to the wall gives the motor a relative
    // velocity v inside the play; then, free of torque and with eps = 1, the relative
    // motion bounces between the sides at |v|: the first impact after
    // (h/2 - d0)/v, then one every h/v (period 2h/v).
    let (h, tau, t_pulse) = (0.018, 8.0, 0.05);
    let mut p = backlash_arm(true, 1.0, h);
    p.joints[0].model = JointModel::Rigid;
    let mut robot = Robot::new(p).unwrap();
    let n_pulse = (t_pulse / 1e-3_f64).round() as usize;
    count_impacts(&mut robot, 0, n_pulse, |_| tau);
    let o = robot.outputs([0.0; 2]);
    assert_eq!(o.impacts[1], 0);
    let v = o.dqm[1] - o.dq[1];
    let d0 = o.qm[1] - o.q[1];
    assert!(v > 0.0 && d0 < h / 2.0);
    let t1 = t_pulse + (h / 2.0 - d0) / v;
    let mut done = n_pulse;
    for t_end in [1.0, 3.0, 10.0] {
        let n = (t_end / 1e-3_f64).round() as usize;
        let counted = count_impacts(&mut robot, done, n, |_| 0.0);
        done = n;
        let expected = ((t_end - t1) / (h / v)).floor() as i32 + 1;
        println!("v_rel = {v} rad/s: {counted} impacts by t = {t_end} s, expected {expected}");
        assert_eq!(counted, expected, "t = {t_end}");
        let o = robot.outputs([0.0; 2]);
        assert!(((o.dqm[1] - o.dq[1]).abs() - v).abs() < 1e-9 * v);
    }
}
