//! The algebraic loop of the second-order VSC (docs/model.md sec. 3) through the harness and
//! the real FMUs: rigid joint 2 of the decoupled plant (J = 9) under the SOM-VSC with the
//! Fig. 5 gains (K = 10 > J), 1 ms steps. Plain stepping chatters between +tau_max and
//! -tau_max; the resolved loop converges and matches a monolithic reference: the same
//! sampled-data loop computed without FMI, with the loop solved exactly.
//!
//! The FMUs are built by `cargo run --release -p fmu-build` (scripts/test.sh does it
//! first) into `$CARGO_TARGET_DIR/fmu` or `target/fmu`; `JOINTDF_FMU_DIR` overrides.

use jointdf::harness::{self, Fmus, Joint, LoopMode, RunOptions, Scenario, Value};

mod common;
use common::fmu_dir;

const K: f64 = 10.0;
const TAU_MAX: f64 = 10.0;
const XI: f64 = 2.5;
const WN: f64 = 10.0;
const J2: f64 = 9.0; // m2 r2^2 + J2m + J2g = 4 + 1 + 4
const Q0: f64 = 0.5;
const H: f64 = 1e-3;
const STOP: f64 = 5.0;

fn scenario(mode: LoopMode) -> Scenario {
    let som = Joint::vsc(2)
        .with("K", K)
        .with("tau_max", TAU_MAX)
        .with("xi", XI)
        .with("omega_n", WN);
    let mut s = Scenario {
        stop_time: STOP,
        step: H,
        algebraic_loop: mode,
        joints: [som.clone(), som],
        ..Scenario::default()
    };
    s.robot.insert("decoupled".into(), Value::Boolean(true));
    s.robot.insert("model2".into(), Value::Integer(0));
    s.robot.insert("q2_0".into(), Value::Real(Q0));
    s
}

/// Monolithic reference: tau held over each step, exact integration within a step, and
/// at each sample the loop tau = sat(K (s0 - tau/J)) solved exactly:
/// tau (1 + K/J) = K s0 in the linear range, with s0 = ddq_ref + 2 xi wn e' + wn^2 e;
/// a saturated solution is consistent exactly when the linear one exceeds tau_max, so
/// tau = sat(K s0 / (1 + K/J), tau_max).
fn monolithic(steps: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (mut q, mut dq) = (Q0, 0.0);
    let (mut qs, mut dqs, mut taus) = (vec![], vec![], vec![]);
    for _ in 0..=steps {
        let (e, de) = (-q, -dq);
        let s0 = 2.0 * XI * WN * de + WN * WN * e;
        let tau = (K * s0 / (1.0 + K / J2)).clamp(-TAU_MAX, TAU_MAX);
        qs.push(q);
        dqs.push(dq);
        taus.push(tau);
        q += dq * H + tau * H * H / (2.0 * J2);
        dq += tau * H / J2;
    }
    (qs, dqs, taus)
}

#[test]
fn som_vsc_on_rigid_joint_2_chatters_plainly_and_converges_resolved() {
    let fmus = Fmus::new(fmu_dir());
    let opts = RunOptions::default();
    let plain = harness::run_with(&fmus, &scenario(LoopMode::None), &opts).unwrap();
    let resolved = harness::run_with(&fmus, &scenario(LoopMode::Resolve), &opts).unwrap();
    assert_eq!(resolved.stats.loop_joints, vec![1, 2]);
    assert!(resolved.stats.loop_resolved && !plain.stats.loop_resolved);

    // plain stepping: in the last second tau2 switches sign at every step, by ~2 tau_max
    let n = plain.time.len();
    let last = n - 1000..n;
    let tau = &plain.joints[1].tau[last.clone()];
    let switches = tau.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    let mut jumps: Vec<f64> = tau.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    jumps.sort_by(f64::total_cmp);
    let median_jump = jumps[jumps.len() / 2];
    println!(
        "plain: {switches}/999 sign switches in the last second, median |delta tau| = \
         {median_jump}, min {}",
        jumps[0]
    );
    assert!(switches >= 990, "{switches} switches");
    assert!(
        median_jump > 1.99 * TAU_MAX,
        "median |delta tau| {median_jump}"
    );
    assert!(jumps[0] > 1.9 * TAU_MAX, "min |delta tau| {}", jumps[0]);

    // resolved: converges and matches the monolithic reference
    let (q, dq, taus) = monolithic(resolved.time.len() - 1);
    let dev = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let s = &resolved.joints[1];
    let (dq_err, dtau_err, q_err) = (dev(&s.dq, &dq), dev(&s.tau, &taus), dev(&s.q, &q));
    println!(
        "resolved vs monolithic: max |delta q| {q_err:e} rad, |delta dq| {dq_err:e} rad/s, |delta tau| \
         {dtau_err:e} N.m; final e2 = {:e}; loop evaluations {} ({:.2} per step), max residual \
         {:e}, bisections {}",
        s.e.last().unwrap(),
        resolved.stats.loop_evaluations,
        resolved.stats.loop_evaluations as f64 / resolved.stats.steps as f64,
        resolved.stats.loop_max_residual,
        resolved.stats.loop_bisections,
    );
    assert!(q_err < 1e-6, "q deviates by {q_err}");
    assert!(dq_err < 1e-6, "dq deviates by {dq_err}");
    assert!(dtau_err < 1e-6, "tau deviates by {dtau_err}");
    assert!(resolved.stats.loop_max_residual < 1e-12);
    // it converges: the last second stays within 1e-3 rad of the target, torque small
    let e_tail = s.e[n - 1000..].iter().map(|e| e.abs()).fold(0.0, f64::max);
    let tau_tail = s.tau[n - 1000..]
        .iter()
        .map(|t| t.abs())
        .fold(0.0, f64::max);
    assert!(e_tail < 1e-3, "|e2| in the last second up to {e_tail}");
    assert!(
        tau_tail < 0.1 * TAU_MAX,
        "|tau2| in the last second up to {tau_tail}"
    );
    // the resolved torque is consistent with the acceleration the robot reports for it
    for k in (0..n).step_by(97) {
        let sigma = -s.ddq[k] + 2.0 * XI * WN * s.de[k] + WN * WN * s.e[k];
        let c = (K * sigma).clamp(-TAU_MAX, TAU_MAX);
        assert!(
            (c - s.tau[k]).abs() < 1e-9,
            "t = {}: {c} vs {}",
            s.q[k],
            s.tau[k]
        );
    }
    // joint 1 starts at its reference and stays there
    assert!(resolved.joints[0].q.iter().all(|&q| q == 0.0));
}

#[test]
fn the_first_order_vsc_gives_the_same_trajectory_resolved_or_not() {
    // FOM-VSC declares tau dependent on ddq (one ModelStructure for both orders): the
    // loop is "solved" in one evaluation and changes nothing.
    let fmus = Fmus::new(fmu_dir());
    let mut s = scenario(LoopMode::None);
    s.joints = [Joint::vsc(1), Joint::vsc(1)];
    s.stop_time = 1.0;
    let plain = harness::run_with(&fmus, &s, &RunOptions::default()).unwrap();
    s.algebraic_loop = LoopMode::Resolve;
    let resolved = harness::run_with(&fmus, &s, &RunOptions::default()).unwrap();
    assert_eq!(plain.joints, resolved.joints);
}

#[test]
fn a_pid_joint_is_off_the_loop() {
    let fmus = Fmus::new(fmu_dir());
    let mut s = scenario(LoopMode::Resolve);
    s.joints[0] = Joint::pid();
    s.stop_time = 0.5;
    let r = harness::run_with(&fmus, &s, &RunOptions::default()).unwrap();
    assert_eq!(r.stats.loop_joints, vec![2]);
    s.joints[1] = Joint::pid();
    let r = harness::run_with(&fmus, &s, &RunOptions::default()).unwrap();
    assert!(r.stats.loop_joints.is_empty() && !r.stats.loop_resolved);
    assert!(r.joints[1].sigma.is_none());
}

#[test]
fn coupled_arm_loop_is_solved_on_both_joints() {
    // The coupled inertia matrix couples the two loops: Newton on the 2-vector.
    let fmus = Fmus::new(fmu_dir());
    let mut s = scenario(LoopMode::Resolve);
    s.robot.insert("decoupled".into(), Value::Boolean(false));
    s.robot.insert("q1_0".into(), Value::Real(-0.3));
    s.stop_time = 2.0;
    let r = harness::run_with(&fmus, &s, &RunOptions::default()).unwrap();
    assert!(
        r.stats.loop_max_residual < 1e-12,
        "{}",
        r.stats.loop_max_residual
    );
    for j in 0..2 {
        let sj = &r.joints[j];
        for k in (0..r.time.len()).step_by(101) {
            let sigma = -sj.ddq[k] + 2.0 * XI * WN * sj.de[k] + WN * WN * sj.e[k];
            let c = (K * sigma).clamp(-TAU_MAX, TAU_MAX);
            assert!(
                (c - sj.tau[k]).abs() < 1e-9,
                "joint {}: {c} vs {}",
                j + 1,
                sj.tau[k]
            );
        }
    }
    println!(
        "coupled: {:.2} evaluations per step, {} bisections",
        r.stats.loop_evaluations as f64 / r.stats.steps as f64,
        r.stats.loop_bisections
    );
}

#[test]
fn parallel_runs_share_the_loaded_fmus() {
    // One `Fmus` (each .fmu unzipped once) serves runs on several threads, each with its
    // own instances; the results are those of sequential runs.
    let fmus = Fmus::new(fmu_dir());
    let scenarios: Vec<Scenario> = (0..6)
        .map(|i| {
            let mut s = scenario(if i % 2 == 0 {
                LoopMode::Resolve
            } else {
                LoopMode::None
            });
            s.stop_time = 0.5;
            s.robot
                .insert("q2_0".into(), Value::Real(0.1 * f64::from(i + 1)));
            s
        })
        .collect();
    let opts = RunOptions::default();
    let sequential: Vec<_> = scenarios
        .iter()
        .map(|s| harness::run_with(&fmus, s, &opts).unwrap())
        .collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = scenarios
            .iter()
            .map(|s| scope.spawn(|| harness::run_with(&fmus, s, &opts).unwrap()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (a, b) in sequential.iter().zip(&parallel) {
        assert_eq!(a.joints, b.joints);
        assert_eq!(a.time, b.time);
    }
}
