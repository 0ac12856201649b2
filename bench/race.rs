//! Variant (a) of bench/run.py, and the floors it is compared with: the benchmark
//! scenario run by the jointdf harness through the FMUs.
//!
//! ```text
//! cargo run --release --example bench_race -- [--variant harness|physics]
//!     [--fmu-dir DIR] [--traj FILE] [--loop none|resolve] [--profile]
//!     [--repeat N] [--stop 10] [--step 1e-3] [--q0 0.2,-0.3] [--rtol R --atol A]
//! ```
//!
//! The scenario: the coupled arm, flexible joints on both (Table IV), a first-order VSC
//! on each joint at the Fig. 5 gains (K = 10, tau_max = 10, c = 2.5), references 0, initial
//! displacement q1_0 = 0.2, q2_0 = -0.3 rad, 10 s at 1 ms (10 000 communication steps),
//! Gauss-Seidel, plain stepping (`loop = "none"`; the first-order VSC does not read `ddq`,
//! so `loop = "resolve"` gives the bit-identical trajectory for one more set/get round
//! per step: `--loop resolve` measures it).
//!
//! - `harness` (default): `jointdf::harness::run_with` on the FMUs of `--fmu-dir`
//!   (default `$JOINTDF_FMU_DIR` or target/fmu). Timed: loading the FMUs (unzip) and
//!   setting up (`setup_s`), the stepping loop (`loop_s`), everything in `main`
//!   (`total_s`); with `--profile` also the time inside the three FMUs' `fmi2DoStep`.
//! - `physics`: the same closed loop on `jointdf_physics` directly (no FMI, no
//!   recording but the trajectory): the floor the FMUs and the master are measured
//!   against.
//!
//! - `df`: not the closed loop but the DF engine's hot path, for profiling: the backlash
//!   plant of bench/df_map.rs (decoupled joint 2, L = 4, J_M = 5, h = 0.018, eps = 0.8,
//!   rel_tol 1e-4), `--grid n`: n x n points of its 64 x 64 grid (default 8), on one
//!   thread, over torque (`--coord torque`, the forced response to a torque amplitude)
//!   or amplitude (`--coord amplitude`: each point's torque searched, the steady-state
//!   search); prints the time and a checksum of the N_p bits (bit-identity checks).
//!
//! `--repeat N` runs the loop N times in this process (the FMUs loaded once) and reports
//! every loop time (`loops_s`); the first run's trajectory is written to `--traj` as
//! float64 rows `q1 q2 dq1 dq2 tau1 tau2`, one per communication point; the others must
//! be bit-identical to it (checked). Prints one JSON line.

use std::path::PathBuf;
use std::time::Instant;

use jointdf::harness::{self, Fmus, Joint, LoopMode, RunOptions, Scenario, Value};
use jointdf_physics::controllers::{ErrorSignals, VscParams};
use jointdf_physics::{JointModel, Robot, RobotParams};

struct Args {
    variant: String,
    fmu_dir: PathBuf,
    traj: Option<PathBuf>,
    algebraic_loop: LoopMode,
    profile: bool,
    repeat: usize,
    stop: f64,
    step: f64,
    q0: [f64; 2],
    tol: Option<(f64, f64)>,
    grid: usize,
    coord: String,
    /// Joint model code of both joints (3 flexible; 0 rigid, 1 friction, 2 backlash for
    /// profiling the other models).
    model: i32,
}

fn parse() -> Args {
    let mut a = Args {
        variant: "harness".into(),
        fmu_dir: harness::default_fmu_dir(),
        traj: None,
        algebraic_loop: LoopMode::None,
        profile: false,
        repeat: 1,
        stop: 10.0,
        step: 1e-3,
        q0: [0.2, -0.3],
        tol: None,
        grid: 8,
        coord: "torque".into(),
        model: 3,
    };
    let mut it = std::env::args().skip(1);
    let mut rtol = None;
    let mut atol = None;
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .unwrap_or_else(|| fail(&format!("{flag} needs a value")))
        };
        let num = |s: String| -> f64 {
            s.parse()
                .unwrap_or_else(|_| fail(&format!("not a number: {s}")))
        };
        match flag.as_str() {
            "--variant" => a.variant = value(),
            "--fmu-dir" => a.fmu_dir = value().into(),
            "--traj" => a.traj = Some(value().into()),
            "--loop" => {
                a.algebraic_loop = match value().as_str() {
                    "none" => LoopMode::None,
                    "resolve" => LoopMode::Resolve,
                    other => fail(&format!("--loop none|resolve, not {other}")),
                }
            }
            "--profile" => a.profile = true,
            "--repeat" => a.repeat = num(value()).max(1.0) as usize,
            "--stop" => a.stop = num(value()),
            "--step" => a.step = num(value()),
            "--q0" => {
                let v: Vec<f64> = value().split(',').map(|s| num(s.to_owned())).collect();
                if v.len() != 2 {
                    fail("--q0 q1,q2");
                }
                a.q0 = [v[0], v[1]];
            }
            "--grid" => a.grid = num(value()).clamp(1.0, 64.0) as usize,
            "--coord" => a.coord = value(),
            "--model" => a.model = num(value()).clamp(0.0, 3.0) as i32,
            "--rtol" => rtol = Some(num(value())),
            "--atol" => atol = Some(num(value())),
            // `cargo bench` style flags
            "--bench" => {}
            other => fail(&format!("unknown argument {other}")),
        }
    }
    if rtol.is_some() || atol.is_some() {
        let d = RobotParams::default().solver;
        a.tol = Some((rtol.unwrap_or(d.rtol), atol.unwrap_or(d.atol)));
    }
    a
}

fn fail(msg: &str) -> ! {
    eprintln!("bench_race: {msg}");
    std::process::exit(2)
}

fn scenario(a: &Args) -> Scenario {
    let vsc = || {
        Joint::vsc(1)
            .with("K", 10.0)
            .with("tau_max", 10.0)
            .with("c", 2.5)
    };
    let mut s = Scenario {
        stop_time: a.stop,
        step: a.step,
        algebraic_loop: a.algebraic_loop,
        joints: [vsc(), vsc()],
        ..Scenario::default()
    };
    for (k, v) in [
        ("decoupled", Value::Boolean(false)),
        ("model1", Value::Integer(a.model.into())),
        ("model2", Value::Integer(a.model.into())),
        ("q1_0", Value::Real(a.q0[0])),
        ("q2_0", Value::Real(a.q0[1])),
    ] {
        s.robot.insert(k.into(), v);
    }
    if let Some((rtol, atol)) = a.tol {
        s.robot.insert("rtol".into(), Value::Real(rtol));
        s.robot.insert("atol".into(), Value::Real(atol));
    }
    s
}

/// Rows `q1 q2 dq1 dq2 tau1 tau2` as raw little-endian float64.
fn write_traj(path: &PathBuf, rows: &[[f64; 6]]) {
    let mut bytes = Vec::with_capacity(rows.len() * 48);
    for r in rows {
        for v in r {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes)
        .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", path.display())));
}

fn harness_variant(a: &Args, t_main: Instant) {
    let sc = scenario(a);
    let t0 = Instant::now();
    let fmus = Fmus::new(&a.fmu_dir);
    let opts = RunOptions {
        profile: a.profile,
        ..RunOptions::default()
    };
    let mut first: Option<harness::RunResult> = None;
    let mut loops = Vec::new();
    let mut setups = Vec::new();
    let mut do_steps = Vec::new();
    for _ in 0..a.repeat {
        let r = harness::run_with(&fmus, &sc, &opts).unwrap_or_else(|e| fail(&e.to_string()));
        loops.push(r.stats.wall_time.as_secs_f64());
        setups.push(r.stats.setup_time.as_secs_f64());
        if let Some(d) = r.stats.do_step_time {
            do_steps.push(d.as_secs_f64());
        }
        match &first {
            None => first = Some(r),
            Some(f) => {
                if f.joints != r.joints {
                    fail("two runs of the harness differ: not deterministic");
                }
            }
        }
    }
    let r = first.expect("one run");
    let rows: Vec<[f64; 6]> = (0..r.time.len())
        .map(|k| {
            let (j1, j2) = (&r.joints[0], &r.joints[1]);
            [j1.q[k], j2.q[k], j1.dq[k], j2.dq[k], j1.tau[k], j2.tau[k]]
        })
        .collect();
    let total = t_main.elapsed().as_secs_f64();
    if let Some(p) = &a.traj {
        write_traj(p, &rows);
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.9}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    println!(
        "{{\"variant\":\"harness\",\"setup_s\":{:.9},\"loop_s\":{:.9},\"total_s\":{total:.9},\
         \"steps\":{},\"loops_s\":[{}],\"do_step_s\":[{}],\"loop_evaluations\":{},\"load_and_all_s\":{:.9}}}",
        setups[0],
        loops[0],
        r.stats.steps,
        list(&loops),
        list(&do_steps),
        r.stats.loop_evaluations,
        t0.elapsed().as_secs_f64(),
    );
}

/// The same closed loop on the physics crate: no FMI, no master.
fn physics_variant(a: &Args, t_main: Instant) {
    let mut p = RobotParams::default();
    let model = JointModel::from_code(a.model).unwrap_or(JointModel::Flexible);
    p.joints[0].model = model;
    p.joints[1].model = model;
    p.q0 = a.q0;
    if let Some((rtol, atol)) = a.tol {
        p.solver.rtol = rtol;
        p.solver.atol = atol;
    }
    let vsc = VscParams::default(); // Fig. 5: order 1, K = 10, tau_max = 10, c = 2.5
    let n = (a.stop / a.step).round() as usize;
    let mut loops = Vec::new();
    let mut first: Option<Vec<[f64; 6]>> = None;
    let mut stats = Default::default();
    for _ in 0..a.repeat {
        let mut robot = Robot::new(p.clone()).unwrap_or_else(|e| fail(&e.to_string()));
        let mut rows = Vec::with_capacity(n + 1);
        let t0 = Instant::now();
        let mut out = robot.outputs([0.0; 2]);
        let mut inst_time = 0.0;
        for k in 0..=n {
            let tau = [0, 1].map(|j| {
                vsc.tau(ErrorSignals::new(
                    [0.0; 3],
                    [out.q[j], out.dq[j], out.ddq[j]],
                ))
            });
            rows.push([out.q[0], out.q[1], out.dq[0], out.dq[1], tau[0], tau[1]]);
            if k < n {
                // The times as the FMU path computes them: the master's point t_k = k h,
                // the instance's step to t_k + h, the robot's own clock advanced by it.
                let t_end = k as f64 * a.step + a.step;
                let h = t_end - inst_time;
                inst_time = t_end;
                robot
                    .advance(robot.time() + h, tau)
                    .unwrap_or_else(|e| fail(&e.to_string()));
                // The FMU recomputes the outputs for the new state and torques (q, dq
                // do not depend on the torque; ddq is not used by the FOM-VSC).
                out = robot.outputs(tau);
            }
        }
        loops.push(t0.elapsed().as_secs_f64());
        stats = robot.solver_stats();
        match &first {
            None => first = Some(rows),
            Some(f) => {
                if *f != rows {
                    fail("two physics runs differ");
                }
            }
        }
    }
    let rows = first.expect("one run");
    let total = t_main.elapsed().as_secs_f64();
    if let Some(path) = &a.traj {
        write_traj(path, &rows);
    }
    let stats: jointdf_physics::ode::Stats = stats;
    println!(
        "{{\"variant\":\"physics\",\"setup_s\":0,\"loop_s\":{:.9},\"total_s\":{total:.9},\"steps\":{n},\
         \"accepted\":{},\"rejected\":{},\"rhs_evals\":{},\"events\":{},\"loops_s\":[{}]}}",
        loops[0],
        stats.accepted,
        stats.rejected,
        stats.rhs_evals,
        stats.events,
        loops
            .iter()
            .map(|x| format!("{x:.9}"))
            .collect::<Vec<_>>()
            .join(",")
    );
}

/// The DF engine on a subset of the DF-map bench's grid, one thread.
fn df_variant(a: &Args, t_main: Instant) {
    use jointdf_df::map::logspace;
    use jointdf_df::{Numerics, PlantDf};
    let plant = PlantDf::Backlash {
        j_link: 4.0,
        j_motor: 5.0,
        h: 0.018,
        eps: 0.8,
        numerics: Numerics {
            rel_tol: 1e-4,
            ..Numerics::default()
        },
    };
    let (ws, xs) = match a.coord.as_str() {
        "torque" => (logspace(1.0, 100.0, 64), logspace(1.0, 1e5, 64)),
        "amplitude" => (logspace(1.0, 100.0, 64), logspace(1e-3, 1.0, 64)),
        other => fail(&format!("--coord torque|amplitude, not {other}")),
    };
    let n = a.grid;
    let idx: Vec<usize> = (0..n).map(|k| (2 * k + 1) * 64 / (2 * n)).collect();
    let mut loops = Vec::new();
    let mut sum = 0u64;
    let mut failed = 0;
    for rep in 0..a.repeat {
        let t0 = Instant::now();
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for &j in &idx {
            for &i in &idx {
                let r = if a.coord == "torque" {
                    plant.at_torque(xs[i], ws[j])
                } else {
                    plant.at_amplitude(xs[i], ws[j])
                };
                match r {
                    Ok(p) => {
                        for v in [p.np.re, p.np.im, p.torque] {
                            h = (h ^ v.to_bits()).wrapping_mul(0x100_0000_01b3);
                        }
                    }
                    Err(_) => failed += 1,
                }
            }
        }
        loops.push(t0.elapsed().as_secs_f64());
        if rep == 0 {
            sum = h;
        } else if h != sum {
            fail("two DF runs differ");
        }
    }
    println!(
        "{{\"variant\":\"df\",\"coord\":\"{}\",\"points\":{},\"failed\":{failed},\"checksum\":\"{sum:016x}\",\
         \"setup_s\":0,\"loop_s\":{:.9},\"total_s\":{:.9},\"steps\":{},\"loops_s\":[{}]}}",
        a.coord,
        n * n,
        loops[0],
        t_main.elapsed().as_secs_f64(),
        n * n,
        loops
            .iter()
            .map(|x| format!("{x:.9}"))
            .collect::<Vec<_>>()
            .join(",")
    );
}

fn main() {
    let t_main = Instant::now();
    let a = parse();
    match a.variant.as_str() {
        "harness" => harness_variant(&a, t_main),
        "physics" => physics_variant(&a, t_main),
        "df" => df_variant(&a, t_main),
        other => fail(&format!("--variant harness|physics|df, not {other}")),
    }
}
