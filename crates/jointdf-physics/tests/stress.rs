//! Every joint-model combination in closed loop with a saturated sliding-mode
//! controller (the project's use): no call fails, nothing crawls, nothing goes NaN.

use jointdf_physics::{JointModel, Robot, RobotParams};

const MODELS: [JointModel; 4] = [
    JointModel::Rigid,
    JointModel::Friction,
    JointModel::Backlash,
    JointModel::Flexible,
];

/// FOM-VSC of docs/model.md sec. 3 (K = 10, c = 2.5, tau_max = 10), written here so that
/// the test does not depend on the controllers module.
fn vsc(q_ref: f64, q: f64, dq: f64) -> f64 {
    let e = q_ref - q;
    (10.0 * (-dq + 2.5 * e)).clamp(-10.0, 10.0)
}

#[test]
fn closed_loop_all_model_pairs() {
    let mut worst_steps_per_call = 0u64;
    let mut worst_case = String::new();
    for &m1 in &MODELS {
        for &m2 in &MODELS {
            for (decoupled, g) in [(true, 0.0), (false, 0.0), (false, 3.0)] {
                let mut p = RobotParams {
                    decoupled,
                    g,
                    q0: [0.1, -0.2],
                    ..RobotParams::default()
                };
                p.joints[0].model = m1;
                p.joints[1].model = m2;
                p.joints[0].fs = 6.0;
                let mut robot = Robot::new(p).unwrap();
                let q_ref = [0.8, -0.6];
                let mut before = robot.solver_stats();
                for k in 1..=3000 {
                    let o = robot.outputs([0.0; 2]);
                    let tau = [
                        vsc(q_ref[0], o.q[0], o.dq[0]),
                        vsc(q_ref[1], o.q[1], o.dq[1]),
                    ];
                    if let Err(e) = robot.advance(k as f64 * 1e-3, tau) {
                        panic!("{m1:?}/{m2:?} decoupled = {decoupled} g = {g}: {e}");
                    }
                    let s = robot.solver_stats();
                    let n = (s.accepted + s.rejected + s.events)
                        - (before.accepted + before.rejected + before.events);
                    if n > worst_steps_per_call {
                        worst_steps_per_call = n;
                        worst_case = format!(
                            "{m1:?}/{m2:?} decoupled = {decoupled} g = {g} t = {}",
                            k as f64 * 1e-3
                        );
                    }
                    before = s;
                    let o = robot.outputs(tau);
                    let v = [o.q, o.dq, o.ddq, o.qm, o.dqm].concat();
                    assert!(v.iter().all(|x| x.is_finite()) && o.energy.is_finite());
                }
                let o = robot.outputs([0.0; 2]);
                // The loop does something sensible: it moved towards the reference.
                assert!(
                    (o.q[0] - 0.1).abs() > 0.05,
                    "{m1:?}/{m2:?}: joint 1 did not move"
                );
            }
        }
    }
    println!("worst internal work per 1 ms call: {worst_steps_per_call} ({worst_case})");
    assert!(worst_steps_per_call < 2000);
}
