//! The master: setup, the Gauss-Seidel and Jacobi steps, the loop solver, recording.

use std::collections::{BTreeMap, HashMap};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError, TryLockError};
use std::time::{Duration, Instant};

use fmi::fmi2::schema::Causality;
use jointdf_util::closest;

use super::fmu::{Fmu, Slave, Var, VarType};
use super::{ControllerKind, Error, LoopMode, Master, Scenario, Value, fmulog};

/// The project's FMUs in one directory, each loaded (unzipped) on first use and then
/// shared: `Fmus` is `Send + Sync`, so one can serve parallel runs.
///
/// Each FMU has its own slot: the map of slots is locked only to find or insert one, and
/// a slot's own lock is held while its FMU loads. So threads asking for the same FMU at
/// once load it once and share one `Arc<Fmu>` (the later ones wait for the first), while
/// different FMUs load in parallel ([`Fmus::get_many`]). A failed load leaves the slot
/// empty: the next `get` tries again (and reports the error again).
#[derive(Debug)]
pub struct Fmus {
    dir: PathBuf,
    /// Where to unzip; `None`: [`super::fmu::unzip_roots`] at each load.
    unzip_roots: Option<Vec<PathBuf>>,
    slots: Mutex<HashMap<String, Slot>>,
}

/// One FMU of an [`Fmus`]: `None` until loaded.
type Slot = Arc<Mutex<Option<Arc<Fmu>>>>;

/// A lock that a panic elsewhere does not make unusable (the data is valid at every
/// point a panic could leave it).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Fmus {
    /// The FMUs of `dir` (nothing is read yet).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Fmus {
            dir: dir.into(),
            unzip_roots: None,
            slots: Mutex::new(HashMap::new()),
        }
    }

    /// The same, unzipping into the first of `roots` that works ([`Fmu::load_in`])
    /// instead of the default [`super::fmu::unzip_roots`].
    pub fn unzip_roots(mut self, roots: Vec<PathBuf>) -> Self {
        self.unzip_roots = Some(roots);
        self
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn slot(&self, model_identifier: &str) -> Slot {
        let mut slots = lock(&self.slots);
        if let Some(slot) = slots.get(model_identifier) {
            return slot.clone();
        }
        slots
            .entry(model_identifier.to_owned())
            .or_default()
            .clone()
    }

    /// The FMU if it is loaded (`None` too while another thread is loading it).
    fn loaded(&self, model_identifier: &str) -> Option<Arc<Fmu>> {
        let slot = lock(&self.slots).get(model_identifier)?.clone();
        let fmu = match slot.try_lock() {
            Ok(fmu) => fmu,
            Err(TryLockError::Poisoned(p)) => p.into_inner(),
            Err(TryLockError::WouldBlock) => return None,
        };
        fmu.clone()
    }

    /// `<dir>/<model_identifier>.fmu`, loaded once.
    pub fn get(&self, model_identifier: &str) -> Result<Arc<Fmu>, Error> {
        let slot = self.slot(model_identifier);
        let mut fmu = lock(&slot);
        if let Some(fmu) = fmu.as_ref() {
            return Ok(fmu.clone());
        }
        let path = self.dir.join(format!("{model_identifier}.fmu"));
        let loaded = Arc::new(match &self.unzip_roots {
            Some(roots) => Fmu::load_in(&path, roots)?,
            None => Fmu::load(&path)?,
        });
        *fmu = Some(loaded.clone());
        Ok(loaded)
    }

    /// Loads every one of `model_identifiers` (which may repeat) that is not loaded yet,
    /// the distinct ones in parallel (unzipping an .fmu takes milliseconds, and a run
    /// needs two or three). On failure, the error of the first identifier that fails, in
    /// the order given (as calling [`Fmus::get`] on each in turn would report); the
    /// others are loaded all the same.
    pub fn preload(&self, model_identifiers: &[&str]) -> Result<(), Error> {
        let mut missing: Vec<&str> = Vec::new();
        for (i, &id) in model_identifiers.iter().enumerate() {
            if !model_identifiers[..i].contains(&id) && self.loaded(id).is_none() {
                missing.push(id);
            }
        }
        let [first, rest @ ..] = missing.as_slice() else {
            return Ok(());
        };
        let mut done = Vec::with_capacity(missing.len());
        std::thread::scope(|s| {
            // the first here, every other on a thread of its own
            let threads: Vec<_> = rest
                .iter()
                .map(|&id| {
                    let thread = std::thread::Builder::new()
                        .name(format!("load {id}"))
                        .spawn_scoped(s, move || self.get(id));
                    (id, thread)
                })
                .collect();
            done.push(self.get(first));
            for (id, thread) in threads {
                let result = match thread {
                    Ok(thread) => thread
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                    // no thread to be had: load it here
                    Err(_) => self.get(id),
                };
                done.push(result);
            }
        });
        // `done` is in the order given
        match done.into_iter().find_map(Result::err) {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// [`Fmus::get`] of each of `model_identifiers`, loaded by [`Fmus::preload`].
    pub fn get_many<const N: usize>(
        &self,
        model_identifiers: [&str; N],
    ) -> Result<[Arc<Fmu>; N], Error> {
        self.preload(&model_identifiers)?;
        let mut fmus = Vec::with_capacity(N);
        for id in model_identifiers {
            fmus.push(self.get(id)?);
        }
        Ok(fmus
            .try_into()
            .unwrap_or_else(|_| unreachable!("one FMU per identifier")))
    }
}

/// How to run (not what: that is the [`Scenario`]).
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Show a progress bar on stderr once the run has taken a second (never when stderr
    /// is not a terminal).
    pub progress: bool,
    /// Time every `fmi2DoStep` ([`RunStats::do_step_time`]).
    pub profile: bool,
}

/// One joint's trajectory, one entry per communication point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointSeries {
    pub q_ref: Vec<f64>,
    pub dq_ref: Vec<f64>,
    pub ddq_ref: Vec<f64>,
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    pub ddq: Vec<f64>,
    pub qm: Vec<f64>,
    pub dqm: Vec<f64>,
    /// The torque applied over `[t_k, t_k+1]`.
    pub tau: Vec<f64>,
    /// VSC only.
    pub sigma: Option<Vec<f64>>,
    /// `q_ref - q`.
    pub e: Vec<f64>,
    /// `dq_ref - dq`.
    pub de: Vec<f64>,
    pub impacts: Vec<i32>,
}

/// Counters of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Communication steps done.
    pub steps: usize,
    /// Loading the FMUs (unzipping, on first use of an [`Fmus`]), instantiating and
    /// initializing them.
    pub setup_time: Duration,
    /// The stepping loop, from the first communication point to the last.
    pub wall_time: Duration,
    /// Time inside `fmi2DoStep` of all FMUs, with [`RunOptions::profile`].
    pub do_step_time: Option<Duration>,
    /// Joints whose controller output is on an algebraic loop (ModelStructure).
    pub loop_joints: Vec<usize>,
    /// Whether the master solved the loop (loop = resolve and a loop exists).
    pub loop_resolved: bool,
    /// Evaluations of `r(tau)` (one set/get round through the robot and controllers).
    pub loop_evaluations: u64,
    /// Communication points where Newton gave way to bisection.
    pub loop_bisections: u64,
    /// Largest `|r|` accepted at a communication point.
    pub loop_max_residual: f64,
}

/// The trajectory of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunResult {
    pub time: Vec<f64>,
    pub joints: [JointSeries; 2],
    pub energy: Vec<f64>,
    pub master: Master,
    pub algebraic_loop: LoopMode,
    pub stats: RunStats,
}

impl RunResult {
    /// Column names and values, in CSV order: `time` first.
    pub fn columns(&self) -> Vec<(String, Vec<f64>)> {
        let mut cols = vec![("time".to_owned(), self.time.clone())];
        type Column = fn(&JointSeries) -> Option<Vec<f64>>;
        let per_joint: [(&str, Column); 13] = [
            ("q_ref", |s| Some(s.q_ref.clone())),
            ("dq_ref", |s| Some(s.dq_ref.clone())),
            ("ddq_ref", |s| Some(s.ddq_ref.clone())),
            ("q", |s| Some(s.q.clone())),
            ("dq", |s| Some(s.dq.clone())),
            ("ddq", |s| Some(s.ddq.clone())),
            ("tau", |s| Some(s.tau.clone())),
            ("sigma", |s| s.sigma.clone()),
            ("e", |s| Some(s.e.clone())),
            ("de", |s| Some(s.de.clone())),
            ("qm", |s| Some(s.qm.clone())),
            ("dqm", |s| Some(s.dqm.clone())),
            ("impacts", |s| {
                Some(s.impacts.iter().map(|&i| f64::from(i)).collect())
            }),
        ];
        for (name, get) in per_joint {
            for (j, series) in self.joints.iter().enumerate() {
                if let Some(v) = get(series) {
                    cols.push((format!("{name}{}", j + 1), v));
                }
            }
        }
        cols.push(("energy".to_owned(), self.energy.clone()));
        cols
    }
}

/// Runs `scenario` with the FMUs of its `fmu_dir` (loaded for this run only).
pub fn run(scenario: &Scenario) -> Result<RunResult, Error> {
    run_with(
        &Fmus::new(scenario.fmu_dir()),
        scenario,
        &RunOptions::default(),
    )
}

/// Runs `scenario` with already loaded FMUs (its `fmu_dir` is not used).
pub fn run_with(fmus: &Fmus, scenario: &Scenario, opts: &RunOptions) -> Result<RunResult, Error> {
    match run_partial(fmus, scenario, opts) {
        (result, None) => Ok(result),
        (_, Some(e)) => Err(e),
    }
}

/// Like [`run_with`], but returns the trajectory up to a failure together with it (the
/// study classifies a run that an FMU stopped, e.g. a discarded step, from what it did).
pub fn run_partial(
    fmus: &Fmus,
    scenario: &Scenario,
    opts: &RunOptions,
) -> (RunResult, Option<Error>) {
    let mut result = RunResult {
        master: scenario.master,
        algebraic_loop: scenario.algebraic_loop,
        ..RunResult::default()
    };
    let error = simulate(fmus, scenario, opts, &mut result).err();
    (result, error)
}

// ------------------------------------------------------------------------ setup
/// Checks every parameter name and type of `table` against `fmu`.
pub(crate) fn check_parameters<'f>(
    fmu: &'f Fmu,
    scenario: &Scenario,
    table: &str,
    params: &BTreeMap<String, Value>,
    hint_inputs: &str,
) -> Result<Vec<(&'f Var, Value)>, Error> {
    let file = scenario
        .origin
        .as_ref()
        .map_or_else(|| PathBuf::from("<scenario>"), |o| o.file.clone());
    let mut out = Vec::new();
    for (name, value) in params {
        let err = |message: String| Error::Scenario {
            file: file.clone(),
            line: scenario.line_of(&format!("{table}.{name}")),
            message: format!("{table}: {message}"),
        };
        let model = &fmu.model_identifier;
        let parameters = fmu.parameter_names();
        let var = match fmu.var(name) {
            Some(v) if v.causality == Causality::Parameter => v,
            Some(v) => {
                let what = match v.causality {
                    Causality::Input => format!("an input ({hint_inputs})"),
                    Causality::Output => "an output".to_owned(),
                    ref c => format!("of causality {c}"),
                };
                return Err(err(format!(
                    "{model}'s \"{name}\" is {what}, not a parameter (parameters: {})",
                    parameters.join(", ")
                )));
            }
            None => {
                return Err(err(format!(
                    "{model} has no parameter \"{name}\" (closest: {})",
                    closest(name, &parameters).join(", ")
                )));
            }
        };
        let ok = matches!(
            (var.ty, value),
            (VarType::Real, Value::Real(_) | Value::Integer(_))
                | (VarType::Integer | VarType::Enumeration, Value::Integer(_))
                | (VarType::Boolean, Value::Boolean(_))
        );
        if !ok {
            return Err(err(format!(
                "{model}'s \"{name}\" is {} {}, not {}",
                if var.ty == VarType::Integer {
                    "an"
                } else {
                    "a"
                },
                var.ty.name(),
                value
            )));
        }
        if let (VarType::Integer, Value::Integer(v)) = (var.ty, value)
            && i32::try_from(*v).is_err()
        {
            return Err(err(format!(
                "{model}'s \"{name}\" = {v} is out of the range of an Integer"
            )));
        }
        out.push((var, *value));
    }
    Ok(out)
}

static RUN_ID: AtomicU64 = AtomicU64::new(0);

/// Value references of the robot.
struct RobotVrs {
    /// q1 q2 dq1 dq2 ddq1 ddq2
    measured: [u32; 6],
    tau: [u32; 2],
    /// ddq1 ddq2 qm1 qm2 dqm1 dqm2 energy
    after: [u32; 7],
    ddq: [u32; 2],
    impacts: [u32; 2],
}

/// One controller and its wiring.
struct Controller<'f> {
    slave: Slave<'f>,
    /// Inputs in order: q_ref dq_ref [ddq_ref] q dq [ddq].
    inputs: Vec<u32>,
    has_ddq: bool,
    /// Index of `ddq` in `inputs`.
    ddq_at: usize,
    /// tau [sigma]
    outputs: Vec<u32>,
    tau_max: f64,
}

impl Controller<'_> {
    /// Sets every input: references `r` and the measured `q, dq, ddq`.
    #[inline]
    fn set_inputs(&mut self, r: [f64; 3], y: [f64; 3], t: f64) -> Result<(), Error> {
        let mut v = [0.0; 6];
        let n = if self.has_ddq {
            v = [r[0], r[1], r[2], y[0], y[1], y[2]];
            6
        } else {
            v[..4].copy_from_slice(&[r[0], r[1], y[0], y[1]]);
            4
        };
        self.slave.set_real(&self.inputs, &v[..n], t)
    }

    #[inline]
    fn set_ddq(&mut self, ddq: f64, t: f64) -> Result<(), Error> {
        let vr = [self.inputs[self.ddq_at]];
        self.slave.set_real(&vr, &[ddq], t)
    }

    /// `(tau, sigma)`; sigma is NaN without one.
    #[inline]
    fn outputs(&mut self, t: f64) -> Result<(f64, f64), Error> {
        let mut v = [0.0, f64::NAN];
        let n = self.outputs.len();
        self.slave.get_real(&self.outputs, &mut v[..n], t)?;
        Ok((v[0], v[1]))
    }
}

struct Loop<'f> {
    robot: Slave<'f>,
    rv: RobotVrs,
    ctrl: [Controller<'f>; 2],
    /// Joints whose controller output is on an algebraic loop.
    tear: [bool; 2],
    evaluations: u64,
    profile: Option<Duration>,
    /// The Jacobian of `r` last computed (a Newton step from the previous point's
    /// Jacobian usually lands at once: `r` changes little between steps).
    jacobian: Option<[[f64; 2]; 2]>,
}

const TOL: f64 = 1e-12;

impl Loop<'_> {
    /// One evaluation of the loop at `t`: robot torques `x`, then the controllers on the
    /// loop see the robot's `ddq` for them. Returns the controllers' `(tau, sigma)`;
    /// joints off the loop return `x` unchanged (and NaN sigma).
    fn eval(&mut self, x: [f64; 2], t: f64) -> Result<([f64; 2], [f64; 2]), Error> {
        self.evaluations += 1;
        self.robot.set_real(&self.rv.tau, &x, t)?;
        let mut ddq = [0.0; 2];
        self.robot.get_real(&self.rv.ddq, &mut ddq, t)?;
        let mut f = x;
        let mut sigma = [f64::NAN; 2];
        for j in 0..2 {
            if self.tear[j] {
                self.ctrl[j].set_ddq(ddq[j], t)?;
                (f[j], sigma[j]) = self.ctrl[j].outputs(t)?;
            }
        }
        Ok((f, sigma))
    }

    fn residual(&self, x: [f64; 2], f: [f64; 2]) -> [f64; 2] {
        let mut r = [0.0; 2];
        for j in 0..2 {
            if self.tear[j] {
                r[j] = x[j] - f[j];
            }
        }
        r
    }

    /// Solves `x = C(ddq(x))` at `t` from `x0`, whose evaluation `(f0, s0)` the caller has
    /// (the plain-stepping exchange). Leaves the FMUs' inputs at the returned point and
    /// returns `(tau, sigma, |r|, bisected)`: `tau` the controllers' outputs there.
    #[allow(clippy::type_complexity)]
    fn solve(
        &mut self,
        x0: [f64; 2],
        f0: [f64; 2],
        s0: [f64; 2],
        t: f64,
    ) -> Result<([f64; 2], [f64; 2], f64, bool), Error> {
        let norm = |r: [f64; 2]| r[0].abs().max(r[1].abs());
        let hi = [self.ctrl[0].tau_max, self.ctrl[1].tau_max];
        let clamp = |x: [f64; 2]| {
            let mut y = x;
            for j in 0..2 {
                y[j] = y[j].clamp(-hi[j], hi[j]);
            }
            y
        };
        let (mut x, mut f, mut s) = (x0, f0, s0);
        let mut r = self.residual(x, f);
        // the FMUs hold the inputs of the last evaluation: track where that was
        let mut at_x = true;
        let mut fresh = false;
        'newton: for _ in 0..30 {
            if norm(r) <= TOL {
                break;
            }
            let jac = match self.jacobian {
                Some(jac) if !fresh => jac,
                _ => {
                    // finite-difference Jacobian of r on the loop joints
                    let mut jac = [[1.0, 0.0], [0.0, 1.0]];
                    for j in 0..2 {
                        if !self.tear[j] {
                            continue;
                        }
                        let d = 1e-7 * (1.0 + hi[j]);
                        let mut xp = x;
                        xp[j] = if x[j] + d <= hi[j] {
                            x[j] + d
                        } else {
                            x[j] - d
                        };
                        let dd = xp[j] - x[j];
                        let (fp, _) = self.eval(xp, t)?;
                        at_x = false;
                        let rp = self.residual(xp, fp);
                        for i in 0..2 {
                            if self.tear[i] {
                                jac[i][j] = (rp[i] - r[i]) / dd;
                            }
                        }
                    }
                    self.jacobian = Some(jac);
                    fresh = true;
                    jac
                }
            };
            let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
            if !det.is_finite() || det.abs() < 1e-14 {
                if fresh {
                    break;
                }
                fresh = true;
                self.jacobian = None;
                continue;
            }
            let step = [
                -(jac[1][1] * r[0] - jac[0][1] * r[1]) / det,
                -(-jac[1][0] * r[0] + jac[0][0] * r[1]) / det,
            ];
            let mut lambda = 1.0;
            for _ in 0..12 {
                let xn = clamp([x[0] + lambda * step[0], x[1] + lambda * step[1]]);
                let (fnew, snew) = self.eval(xn, t)?;
                let rn = self.residual(xn, fnew);
                if norm(rn) < norm(r) {
                    // an old Jacobian that only creeps (the loop crossed a kink, e.g.
                    // into saturation) is recomputed at the new point
                    if !fresh && norm(rn) > 0.1 * norm(r) {
                        fresh = true;
                    }
                    (x, f, s, r) = (xn, fnew, snew, rn);
                    at_x = true;
                    continue 'newton;
                }
                at_x = false;
                if !fresh {
                    // an old Jacobian that does not help: recompute it here
                    break;
                }
                lambda *= 0.5;
            }
            if fresh {
                break;
            }
            fresh = true;
        }
        let mut bisected = false;
        if norm(r) > TOL {
            // Bisection, joint by joint (r_j rises with x_j), swept until nothing moves;
            // the best point seen (Newton's included) is kept.
            bisected = true;
            let mut best = (x, f, s, r);
            for _sweep in 0..50 {
                let before = x;
                for j in 0..2 {
                    if !self.tear[j] {
                        continue;
                    }
                    let (mut lo, mut up) = (-hi[j], hi[j]);
                    for _ in 0..80 {
                        let mid = 0.5 * (lo + up);
                        if mid <= lo || mid >= up {
                            break;
                        }
                        let mut xm = x;
                        xm[j] = mid;
                        let (fm, _) = self.eval(xm, t)?;
                        if xm[j] - fm[j] > 0.0 {
                            up = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    // the end of the bracket with the smaller residual
                    let mut xl = x;
                    xl[j] = lo;
                    let (fl, sl) = self.eval(xl, t)?;
                    let rl = self.residual(xl, fl);
                    let mut xu = x;
                    xu[j] = up;
                    let (fu, su) = self.eval(xu, t)?;
                    let ru = self.residual(xu, fu);
                    (x, f, s, r) = if norm(rl) < norm(ru) {
                        at_x = false;
                        (xl, fl, sl, rl)
                    } else {
                        at_x = true;
                        (xu, fu, su, ru)
                    };
                    if norm(r) < norm(best.3) {
                        best = (x, f, s, r);
                    }
                }
                if norm(r) <= TOL || before == x {
                    break;
                }
            }
            if norm(best.3) < norm(r) {
                (x, f, s, r) = best;
                at_x = false;
            }
        }
        if !at_x {
            let (fx, sx) = self.eval(x, t)?;
            f = fx;
            s = sx;
            r = self.residual(x, f);
        }
        Ok((f, s, norm(r), bisected))
    }

    #[inline]
    fn step_all(&mut self, t: f64, h: f64) -> Result<(), Error> {
        if let Some(acc) = self.profile.as_mut() {
            let t0 = Instant::now();
            self.robot.do_step(t, h)?;
            self.ctrl[0].slave.do_step(t, h)?;
            self.ctrl[1].slave.do_step(t, h)?;
            *acc += t0.elapsed();
            Ok(())
        } else {
            self.robot.do_step(t, h)?;
            self.ctrl[0].slave.do_step(t, h)?;
            self.ctrl[1].slave.do_step(t, h)
        }
    }
}

/// Which controller outputs lie on a cycle of direct feedthrough through the wiring.
fn loop_joints(robot: &Fmu, ctrls: [&Fmu; 2], has_ddq: [bool; 2]) -> [bool; 2] {
    // nodes: robot tau_i (input), robot y (q/dq/ddq j output), controller j tau (output)
    // controller j tau -> robot tau_j -> (feedthrough) robot outputs -> controller inputs
    // -> (feedthrough) controller outputs.
    let mut on = [false; 2];
    for (j, on_j) in on.iter_mut().enumerate() {
        // Is there a path from controller j's tau back to itself? Depth 2 suffices for
        // this wiring: tau_j -> robot y_i -> controller i -> (tau_i -> robot ...).
        // Compute reachability over controller outputs.
        let reach = |from: usize| -> Vec<usize> {
            let input = format!("tau{}", from + 1);
            let mut next = Vec::new();
            for (i, ctrl) in ctrls.iter().enumerate() {
                let mut wired = vec![(format!("q{}", i + 1), "q"), (format!("dq{}", i + 1), "dq")];
                if has_ddq[i] {
                    wired.push((format!("ddq{}", i + 1), "ddq"));
                }
                if wired
                    .iter()
                    .any(|(y, u)| robot.depends(y, &input) && ctrl.depends("tau", u))
                {
                    next.push(i);
                }
            }
            next
        };
        let mut seen = [false; 2];
        let mut stack = reach(j);
        while let Some(i) = stack.pop() {
            if i == j {
                *on_j = true;
                break;
            }
            if !seen[i] {
                seen[i] = true;
                stack.extend(reach(i));
            }
        }
    }
    on
}

/// Controller `j`: instantiated, wired and parameterized (not yet initialized).
fn controller<'f>(
    f: &'f Fmu,
    sc: &Scenario,
    j: usize,
    params: &[(&Var, Value)],
    id: u64,
) -> Result<Controller<'f>, Error> {
    let has_ddq = sc.joints[j].controller == ControllerKind::Vsc;
    let mut inputs = vec![f.vr("q_ref")?, f.vr("dq_ref")?];
    if has_ddq {
        inputs.push(f.vr("ddq_ref")?);
    }
    inputs.extend([f.vr("q")?, f.vr("dq")?]);
    if has_ddq {
        inputs.push(f.vr("ddq")?);
    }
    let mut outputs = vec![f.vr("tau")?];
    if has_ddq {
        outputs.push(f.vr("sigma")?);
    }
    let mut slave = f.instantiate(format!("joint{}#{id}", j + 1))?;
    for (var, value) in params {
        slave.set_parameter(var, value)?;
    }
    Ok(Controller {
        slave,
        ddq_at: inputs.len() - 1,
        inputs,
        has_ddq,
        outputs,
        tau_max: f64::INFINITY,
    })
}

fn simulate(
    fmus: &Fmus,
    sc: &Scenario,
    opts: &RunOptions,
    out: &mut RunResult,
) -> Result<(), Error> {
    let wall = Instant::now();
    sc.check()?;
    fmulog::install();
    let [robot_fmu, ctrl1, ctrl2] = fmus.get_many([
        "Robot2R",
        sc.joints[0].controller.model_identifier(),
        sc.joints[1].controller.model_identifier(),
    ])?;
    let ctrl_fmus = [ctrl1, ctrl2];
    let robot_params = check_parameters(&robot_fmu, sc, "robot", &sc.robot, "set by the master")?;
    let mut ctrl_params = Vec::new();
    for (j, joint) in sc.joints.iter().enumerate() {
        ctrl_params.push(check_parameters(
            &ctrl_fmus[j],
            sc,
            &format!("joint{}.parameters", j + 1),
            &joint.parameters,
            &format!(
                "the master sets it from joint{}.reference and the robot",
                j + 1
            ),
        )?);
    }

    let id = RUN_ID.fetch_add(1, Ordering::Relaxed);
    let t0 = sc.start_time;
    let rf = &robot_fmu;
    let rv = RobotVrs {
        measured: [
            rf.vr("q1")?,
            rf.vr("q2")?,
            rf.vr("dq1")?,
            rf.vr("dq2")?,
            rf.vr("ddq1")?,
            rf.vr("ddq2")?,
        ],
        tau: [rf.vr("tau1")?, rf.vr("tau2")?],
        after: [
            rf.vr("ddq1")?,
            rf.vr("ddq2")?,
            rf.vr("qm1")?,
            rf.vr("qm2")?,
            rf.vr("dqm1")?,
            rf.vr("dqm2")?,
            rf.vr("energy")?,
        ],
        ddq: [rf.vr("ddq1")?, rf.vr("ddq2")?],
        impacts: [rf.vr("impacts1")?, rf.vr("impacts2")?],
    };
    let mut robot = robot_fmu.instantiate(format!("robot#{id}"))?;
    for (var, value) in &robot_params {
        robot.set_parameter(var, value)?;
    }
    // instantiate and parameterize both controllers, then initialize robot first
    let mut c1 = controller(&ctrl_fmus[0], sc, 0, &ctrl_params[0], id)?;
    let mut c2 = controller(&ctrl_fmus[1], sc, 1, &ctrl_params[1], id)?;
    robot.enter_initialization_mode(t0)?;
    robot.exit_initialization_mode(t0)?;
    for c in [&mut c1, &mut c2] {
        c.slave.enter_initialization_mode(t0)?;
        c.slave.exit_initialization_mode(t0)?;
        let mut tau_max = [0.0];
        let vr = [c.slave.fmu.vr("tau_max")?];
        c.slave.get_real(&vr, &mut tau_max, t0)?;
        c.tau_max = tau_max[0];
    }
    let has_ddq = [c1.has_ddq, c2.has_ddq];
    let on_loop = loop_joints(&robot_fmu, [&ctrl_fmus[0], &ctrl_fmus[1]], has_ddq);
    let resolve = sc.algebraic_loop == LoopMode::Resolve
        && sc.master == Master::GaussSeidel
        && (on_loop[0] || on_loop[1]);
    out.stats.loop_joints = (0..2).filter(|&j| on_loop[j]).map(|j| j + 1).collect();
    out.stats.loop_resolved = resolve;

    let mut lp = Loop {
        robot,
        rv,
        ctrl: [c1, c2],
        tear: on_loop,
        evaluations: 0,
        profile: opts.profile.then_some(Duration::ZERO),
        jacobian: None,
    };

    // recording
    let n = sc.steps();
    let h = sc.step;
    out.time.reserve(n + 1);
    for (j, series) in out.joints.iter_mut().enumerate() {
        if has_ddq[j] {
            series.sigma = Some(Vec::with_capacity(n + 1));
        }
        for v in [
            &mut series.q_ref,
            &mut series.dq_ref,
            &mut series.ddq_ref,
            &mut series.q,
            &mut series.dq,
            &mut series.ddq,
            &mut series.qm,
            &mut series.dqm,
            &mut series.tau,
            &mut series.e,
            &mut series.de,
        ] {
            v.reserve(n + 1);
        }
        series.impacts.reserve(n + 1);
    }
    out.energy.reserve(n + 1);

    // The robot's torque inputs as they are (their start values).
    let mut applied = [0.0; 2];
    lp.robot.get_real(&lp.rv.tau, &mut applied, t0)?;

    // Initial exchange: the controllers see the initial state and references.
    let mut y = [0.0; 6];
    lp.robot.get_real(&lp.rv.measured, &mut y, t0)?;
    for j in 0..2 {
        let r = sc.joints[j].reference.at(t0);
        lp.ctrl[j].set_inputs(r, [y[j], y[2 + j], y[4 + j]], t0)?;
    }

    out.stats.setup_time = wall.elapsed();
    let wall = Instant::now();
    let progress = Progress::new(opts.progress, sc.stop_time - t0);
    let mut bisections = 0;
    let mut max_residual: f64 = 0.0;
    let result = (|| -> Result<(), Error> {
        for k in 0..=n {
            let t = sc.time(k);
            let refs = [sc.joints[0].reference.at(t), sc.joints[1].reference.at(t)];
            lp.robot.get_real(&lp.rv.measured, &mut y, t)?;
            let mut tau = [0.0; 2];
            let mut sigma = [f64::NAN; 2];
            match sc.master {
                Master::GaussSeidel => {
                    for j in 0..2 {
                        lp.ctrl[j].set_inputs(refs[j], [y[j], y[2 + j], y[4 + j]], t)?;
                        (tau[j], sigma[j]) = lp.ctrl[j].outputs(t)?;
                    }
                    if resolve {
                        let (tr, sr, res, bis) = lp.solve(applied, tau, sigma, t)?;
                        for j in 0..2 {
                            if lp.tear[j] {
                                tau[j] = tr[j];
                                sigma[j] = sr[j];
                            }
                        }
                        max_residual = max_residual.max(res);
                        bisections += u64::from(bis);
                    }
                }
                Master::Jacobi => {
                    for (tj, c) in tau.iter_mut().zip(lp.ctrl.iter_mut()) {
                        (*tj, _) = c.outputs(t)?;
                    }
                    for j in 0..2 {
                        lp.ctrl[j].set_inputs(refs[j], [y[j], y[2 + j], y[4 + j]], t)?;
                        if has_ddq[j] {
                            (_, sigma[j]) = lp.ctrl[j].outputs(t)?;
                        }
                    }
                }
            }
            lp.robot.set_real(&lp.rv.tau, &tau, t)?;
            applied = tau;
            let mut after = [0.0; 7];
            lp.robot.get_real(&lp.rv.after, &mut after, t)?;
            let mut impacts = [0; 2];
            lp.robot.get_integer(&lp.rv.impacts, &mut impacts, t)?;

            out.time.push(t);
            for j in 0..2 {
                let s = &mut out.joints[j];
                s.q_ref.push(refs[j][0]);
                s.dq_ref.push(refs[j][1]);
                s.ddq_ref.push(refs[j][2]);
                s.q.push(y[j]);
                s.dq.push(y[2 + j]);
                s.ddq.push(after[j]);
                s.qm.push(after[2 + j]);
                s.dqm.push(after[4 + j]);
                s.tau.push(tau[j]);
                if let Some(sg) = s.sigma.as_mut() {
                    sg.push(sigma[j]);
                }
                s.e.push(refs[j][0] - y[j]);
                s.de.push(refs[j][1] - y[2 + j]);
                s.impacts.push(impacts[j]);
            }
            out.energy.push(after[6]);

            if k < n {
                lp.step_all(t, h)?;
                out.stats.steps = k + 1;
                if k % 256 == 0 {
                    progress.update(t - t0);
                }
            }
        }
        Ok(())
    })();
    progress.finish();
    out.stats.loop_evaluations = lp.evaluations;
    out.stats.loop_bisections = bisections;
    out.stats.loop_max_residual = max_residual;
    out.stats.do_step_time = lp.profile;
    out.stats.wall_time = wall.elapsed();
    result?;
    let t_end = sc.time(n);
    lp.robot.terminate(t_end)?;
    for c in lp.ctrl.iter_mut() {
        c.slave.terminate(t_end)?;
    }
    Ok(())
}

/// A progress bar that appears once a run has taken a second, on a terminal only.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: Instant,
    span: f64,
}

impl Progress {
    fn new(enabled: bool, span: f64) -> Self {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::hidden();
            bar.set_length(1000);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{spinner} simulating [{bar:40}] {percent:>3}% {elapsed} (eta {eta})",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar
        });
        Progress {
            bar,
            start: Instant::now(),
            span,
        }
    }

    fn update(&self, done: f64) {
        if let Some(bar) = &self.bar {
            if bar.is_hidden() && self.start.elapsed() > Duration::from_secs(1) {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
            bar.set_position((1000.0 * done / self.span) as u64);
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
