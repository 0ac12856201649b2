//! The Model Exchange view of the arm driven as an importer drives it: a fixed-step
//! classical Runge-Kutta 4 on `me_derivatives`, state events located by bisection on
//! `me_event_indicators` (the far side of the root taken), `me_event_update` there and
//! at torque changes, against the arm's own Co-Simulation `Robot::advance` at a tight
//! tolerance, for every joint model; and the rigid free swing against energy
//! conservation.

use jointdf_physics::{JointEvent, JointModel, Robot, RobotParams};

/// One step of the classical RK4 of size `h` from the state of `r` (time, modes held)
/// for the torques `tau`, evaluated on the scratch arm `w`.
fn rk4(r: &Robot, w: &mut Robot, tau: [f64; 2], h: f64) -> [f64; 8] {
    let s0 = r.me_state();
    let eval = |w: &mut Robot, s: &[f64; 8]| {
        w.set_me_state(s).unwrap();
        w.me_derivatives(tau)
    };
    let add = |a: &[f64; 8], k: &[f64; 8], f: f64| std::array::from_fn(|i| a[i] + f * k[i]);
    let k1 = eval(w, &s0);
    let k2 = eval(w, &add(&s0, &k1, 0.5 * h));
    let k3 = eval(w, &add(&s0, &k2, 0.5 * h));
    let k4 = eval(w, &add(&s0, &k3, h));
    std::array::from_fn(|i| s0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Whether some indicator is below 0 at state `s` (modes of `w` held).
fn crossed(w: &mut Robot, s: &[f64; 8], tau: [f64; 2]) -> bool {
    w.set_me_state(s).unwrap();
    w.me_event_indicators(tau).iter().any(|&z| z < 0.0)
}

/// Integrates `r` to `t_end` with RK4 steps of at most `h`, locating state events by
/// bisection and updating there; returns the number of state events.
fn me_advance(r: &mut Robot, t_end: f64, tau: [f64; 2], h: f64) -> usize {
    let mut events = 0;
    while r.time() < t_end {
        let t = r.time();
        let dt = h.min(t_end - t);
        let mut w = r.clone();
        let s1 = rk4(r, &mut w, tau, dt);
        if !crossed(&mut w, &s1, tau) {
            r.set_me_state(&s1).unwrap();
            r.set_time(if dt < h { t_end } else { t + dt }).unwrap();
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        let mut s_hi = s1;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let s = rk4(r, &mut w, tau, mid * dt);
            if crossed(&mut w, &s, tau) {
                (hi, s_hi) = (mid, s);
            } else {
                lo = mid;
            }
        }
        r.set_me_state(&s_hi).unwrap();
        r.set_time(t + hi * dt).unwrap();
        r.me_event_update(tau).unwrap();
        events += 1;
        assert!(events < 100_000, "no progress at t = {}", r.time());
    }
    events
}

/// What both runs record at each communication point.
#[derive(Debug)]
struct Trace {
    states: Vec<[f64; 8]>,
    impacts: Vec<[i32; 2]>,
    /// The distinct last events seen at the communication points.
    events: Vec<JointEvent>,
}

fn record(trace: &mut Trace, r: &Robot, tau: [f64; 2]) {
    trace.states.push(r.me_state());
    trace.impacts.push(r.me_outputs(tau).impacts);
    if let Some(e) = r.last_event()
        && trace.events.last() != Some(&e)
    {
        trace.events.push(e);
    }
}

const COMM: f64 = 1e-3;

/// Both runs over the piecewise constant torques `schedule` (from time, torques).
fn both(p: &RobotParams, schedule: &[(f64, [f64; 2])], t_end: f64) -> (Trace, Trace, usize) {
    let tau_at = |t: f64| {
        schedule
            .iter()
            .rev()
            .find(|(ts, _)| *ts <= t + 1e-12)
            .map_or([0.0; 2], |s| s.1)
    };
    let new = || Trace {
        states: vec![],
        impacts: vec![],
        events: vec![],
    };
    let (mut me, mut cs) = (new(), new());
    let mut pc = p.clone();
    pc.solver.rtol = 1e-12;
    pc.solver.atol = 1e-14;
    pc.solver.h_max = 1e-3;
    let mut c = Robot::new(pc).unwrap();
    let mut m = Robot::new(p.clone()).unwrap();
    m.me_settle(tau_at(0.0)).unwrap();
    let n = (t_end / COMM).round() as usize;
    let mut state_events = 0;
    for k in 0..n {
        let t0 = k as f64 * COMM;
        let tau = tau_at(t0);
        if k > 0 && tau != tau_at(t0 - COMM) {
            m.me_event_update(tau).unwrap();
        }
        let t1 = (k + 1) as f64 * COMM;
        c.advance(t1, tau).unwrap();
        state_events += me_advance(&mut m, t1, tau, 1e-4);
        record(&mut cs, &c, tau);
        record(&mut me, &m, tau);
    }
    (me, cs, state_events)
}

fn params(model: JointModel, eps: f64) -> RobotParams {
    let mut p = RobotParams::default();
    for j in &mut p.joints {
        j.model = model;
        j.eps = eps;
    }
    p
}

/// Compares the traces; returns the largest angle and velocity deviations.
fn compare(name: &str, me: &Trace, cs: &Trace) -> (f64, f64) {
    let (mut dang, mut dvel): (f64, f64) = (0.0, 0.0);
    for (a, b) in me.states.iter().zip(&cs.states) {
        for i in 0..8 {
            let d = (a[i] - b[i]).abs();
            if i % 2 == 0 {
                dang = dang.max(d);
            } else {
                dvel = dvel.max(d);
            }
        }
    }
    assert_eq!(me.impacts, cs.impacts, "{name}: impact counts");
    assert_eq!(
        me.events.len(),
        cs.events.len(),
        "{name}: {:?} vs {:?}",
        me.events,
        cs.events
    );
    let mut dt: f64 = 0.0;
    for (a, b) in me.events.iter().zip(&cs.events) {
        assert_eq!((a.joint, a.kind), (b.joint, b.kind), "{name}");
        dt = dt.max((a.t - b.t).abs());
    }
    println!(
        "{name}: max |d angle| {dang:.2e} rad, |d velocity| {dvel:.2e} rad/s, {} events seen, \
         event times within {dt:.2e} s, impacts {:?}",
        me.events.len(),
        me.impacts.last().unwrap()
    );
    assert!(dang < 1e-7, "{name}: angles differ by {dang:e}");
    assert!(dvel < 1e-6, "{name}: velocities differ by {dvel:e}");
    assert!(dt < 1e-7, "{name}: event times differ by {dt:e}");
    (dang, dvel)
}

#[test]
fn rigid_and_flexible_me_runs_match_co_simulation() {
    let schedule = [(0.0, [5.0, -3.0]), (0.3, [-2.0, 4.0])];
    for model in [JointModel::Rigid, JointModel::Flexible] {
        let (me, cs, events) = both(&params(model, 0.8), &schedule, 0.6);
        assert_eq!(events, 0);
        compare(&format!("{model:?}"), &me, &cs);
    }
}

#[test]
fn friction_me_run_sticks_and_slips_as_co_simulation() {
    let mut p = params(JointModel::Friction, 0.8);
    p.dq0 = [0.1, 0.0];
    // Joint 1 coasts to a stop, joint 2 is held below Fs, then both break away and one
    // is stopped again.
    let schedule = [(0.0, [0.0, 3.0]), (0.3, [9.0, -8.0]), (0.5, [-1.0, 0.0])];
    let (me, cs, events) = both(&p, &schedule, 1.0);
    let kinds: Vec<_> = me.events.iter().map(|e| e.kind).collect();
    println!("friction events {kinds:?}, {events} state events");
    assert!(events >= 2);
    use jointdf_physics::JointEventKind::*;
    assert!(kinds.contains(&Stop) && kinds.contains(&Breakaway));
    compare("friction", &me, &cs);
}

#[test]
fn backlash_me_runs_impact_as_co_simulation() {
    // The motors cross the play, hit (eps 0: contact at once; 0.8: an accumulating
    // sequence; 1: elastic rebounds), then the torques reverse.
    let schedule = [(0.0, [3.0, -2.0]), (0.4, [-3.0, 2.5])];
    for eps in [0.0, 0.8, 1.0] {
        let (me, cs, events) = both(&params(JointModel::Backlash, eps), &schedule, 0.8);
        let impacts = me.impacts.last().unwrap();
        println!("backlash eps {eps}: {events} state events");
        assert!(impacts[0] >= 2 && impacts[1] >= 2, "eps {eps}: {impacts:?}");
        compare(&format!("backlash eps {eps}"), &me, &cs);
    }
}

/// The frictionless rigid arm swinging under gravity conserves its energy; the ME run
/// keeps it to the accuracy of RK4 (independent of the Co-Simulation integrator).
#[test]
fn rigid_free_swing_conserves_energy() {
    let mut p = RobotParams {
        g: 9.81,
        q0: [0.3, 0.5],
        ..RobotParams::default()
    };
    p.dq0 = [0.0, 0.0];
    let mut r = Robot::new(p).unwrap();
    r.me_settle([0.0; 2]).unwrap();
    let e0 = r.me_outputs([0.0; 2]).energy;
    let mut worst: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for k in 1..=2000 {
        me_advance(&mut r, k as f64 * 1e-3, [0.0; 2], 1e-4);
        let o = r.me_outputs([0.0; 2]);
        worst = worst.max((o.energy - e0).abs());
        moved = moved.max((o.q[0] - 0.3).abs());
    }
    println!("free swing: energy {e0} J, drift {worst:e} J over 2 s, swing {moved} rad");
    assert!(moved > 0.5, "the arm swings");
    assert!(worst < 1e-8 * e0.abs().max(1.0), "energy drift {worst:e}");
}

/// Integrates `r` to `t_end` as fmpy's CVode drives it: a root is a sign change of an
/// indicator from `> 0` (as the importer last saw it) to `<= 0` over a step; it is
/// located by bisection and the event update is called on its **near** side (the
/// indicator still `> 0` by rounding, as CVode's interpolated state may be). When the
/// update reports no change the importer keeps its far-side view of the indicators (the
/// root counts as passed, CVode is not restarted), otherwise it restarts from the new
/// indicators. Returns the number of events and the largest excursion of a motor beyond
/// its play, `max |qrel| - h/2`.
fn me_advance_near_side(r: &mut Robot, t_end: f64, tau: [f64; 2], h: f64) -> (usize, f64) {
    let hh = [0.5 * r.params().joints[0].h, 0.5 * r.params().joints[1].h];
    let out = |s: &[f64; 8]| {
        (0..2)
            .map(|i| s[4 * i + 2].abs() - hh[i])
            .fold(f64::MIN, f64::max)
    };
    let mut seen = r.me_event_indicators(tau);
    let (mut events, mut worst) = (0, out(&r.me_state()));
    let at = |w: &mut Robot, s: &[f64; 8]| {
        w.set_me_state(s).unwrap();
        w.me_event_indicators(tau)
    };
    while r.time() < t_end {
        let t = r.time();
        let dt = h.min(t_end - t);
        let mut w = r.clone();
        let s1 = rk4(r, &mut w, tau, dt);
        let root = |z: &[f64; 4]| (0..4).any(|k| seen[k] > 0.0 && z[k] <= 0.0);
        let z1 = at(&mut w, &s1);
        if !root(&z1) {
            seen = z1;
            worst = worst.max(out(&s1));
            r.set_me_state(&s1).unwrap();
            r.set_time(if dt < h { t_end } else { t + dt }).unwrap();
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        let (mut s_lo, mut z_hi) = (r.me_state(), z1);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let s = rk4(r, &mut w, tau, mid * dt);
            let z = at(&mut w, &s);
            if root(&z) {
                (hi, z_hi) = (mid, z);
            } else {
                (lo, s_lo) = (mid, s);
            }
        }
        worst = worst.max(out(&s_lo));
        r.set_me_state(&s_lo).unwrap();
        r.set_time(t + lo * dt).unwrap();
        let u = r.me_event_update(tau).unwrap();
        seen = if u.states_changed || u.modes_changed || u.indicators_switched {
            r.me_event_indicators(tau)
        } else {
            z_hi
        };
        worst = worst.max(out(&r.me_state()));
        events += 1;
        assert!(events < 100_000, "no progress at t = {}", r.time());
    }
    (events, worst)
}

/// The coupled arm, both joints backlash at eps 0.8 under constant torques (the fmpy
/// CVode run in which the motor passed through the wall at t = 0.63 s): an importer
/// that stands on the near side of each root gets every impact and apex all the same,
/// the motors never leave the play, the events stay bounded, and the run agrees with
/// the far-side driver's before the accumulating sequence.
#[test]
fn near_side_event_updates_never_leave_the_play() {
    let p = params(JointModel::Backlash, 0.8);
    let tau = [3.0, -2.0];
    let mut near = Robot::new(p.clone()).unwrap();
    let mut far = Robot::new(p).unwrap();
    near.me_settle(tau).unwrap();
    far.me_settle(tau).unwrap();
    let (mut events, mut worst, mut dev): (usize, f64, f64) = (0, 0.0, 0.0);
    for k in 1..=1000 {
        let t1 = k as f64 * COMM;
        let (e, w) = me_advance_near_side(&mut near, t1, tau, 1e-4);
        me_advance(&mut far, t1, tau, 1e-4);
        (events, worst) = (events + e, worst.max(w));
        if t1 <= 0.6 {
            let (a, b) = (near.me_state(), far.me_state());
            dev = dev.max((0..8).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max));
        }
    }
    let impacts = near.me_outputs(tau).impacts;
    let n = (impacts[0] + impacts[1]) as usize;
    println!(
        "near side: {events} events, {impacts:?} impacts, out of the play by {worst:e} rad, {dev:e} from the far-side run before 0.6 s"
    );
    assert!(n > 20, "no accumulating sequence: {impacts:?}");
    assert!(worst < 1e-12, "a motor left its play by {worst:e} rad");
    assert!(events <= 2 * n + 10, "{events} events for {n} impacts");
    assert!(
        dev < 1e-9,
        "near and far side runs differ by {dev:e} before 0.6 s"
    );
}
