//! Real-time factor of the Robot2R physics: 10 s of the coupled arm under constant
//! torque, advanced in 1 ms communication steps at rtol = 1e-8, per joint model.
//!
//! `cargo bench -p jointdf-physics` (plain `main`, no harness).

use jointdf_physics::{JointModel, Robot, RobotParams};
use std::hint::black_box;
use std::time::Instant;

fn run(p: &RobotParams, torque: impl Fn(usize) -> [f64; 2], n: usize) -> (f64, Robot) {
    let mut robot = Robot::new(p.clone()).expect("valid parameters");
    let start = Instant::now();
    for k in 1..=n {
        robot
            .advance(k as f64 * 1e-3, torque(k))
            .expect("advance failed");
    }
    black_box(robot.outputs(torque(n)));
    (start.elapsed().as_secs_f64(), robot)
}

fn main() {
    let sim_time = 10.0;
    let n = 10_000;
    let cases = [
        ("rigid", JointModel::Rigid),
        ("friction", JointModel::Friction),
        ("backlash", JointModel::Backlash),
        ("flexible", JointModel::Flexible),
    ];
    println!("Robot2R physics, coupled arm, 10 s in 1 ms advance() calls, rtol 1e-8, atol 1e-10");
    println!(
        "{:<10} {:<13} {:>10} {:>12} {:>9} {:>9} {:>8}",
        "joints", "torque", "wall [ms]", "realtime x", "steps", "rejected", "events"
    );
    for (name, model) in cases {
        let mut p = RobotParams::default();
        p.joints[0].model = model;
        p.joints[1].model = model;
        p.q0 = [0.3, -0.5];
        let constant = |_k: usize| [6.0, 2.0];
        // A bang-bang torque reversing every 0.25 s (a saturated controller's worst case).
        let bang = |k: usize| {
            if (k / 250).is_multiple_of(2) {
                [10.0, -10.0]
            } else {
                [-10.0, 10.0]
            }
        };
        for (tname, tq) in [
            ("constant", &constant as &dyn Fn(usize) -> [f64; 2]),
            ("bang-bang 2Hz", &bang),
        ] {
            // Best of 5 runs against timer noise.
            let mut best = f64::INFINITY;
            let mut last = None;
            for _ in 0..5 {
                let (t, r) = run(&p, tq, n);
                best = best.min(t);
                last = Some(r);
            }
            let s = last.map(|r| r.solver_stats()).unwrap_or_default();
            println!(
                "{:<10} {:<13} {:>10.3} {:>12.0} {:>9} {:>9} {:>8}",
                name,
                tname,
                best * 1e3,
                sim_time / best,
                s.accepted,
                s.rejected,
                s.events
            );
        }
    }
}
