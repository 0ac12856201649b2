//! Hostile parameter values for every parameter of every model, through the FMI state
//! machine (`fmi2_export::instance::Instance`, the safe layer the C ABI hands every call
//! to; its messages are the ones the ABI logs):
//! - NaN, +-inf: refused when set, the message naming the parameter, nothing changed;
//! - negative values: refused (when set or at initialisation, naming the parameter) where
//!   the parameter cannot be negative; elsewhere the model runs sanely;
//! - huge values (beyond `jointdf_fmus::MAX_PARAMETER`) and zero where a positive value
//!   is needed: refused at set time or at initialisation, naming the parameter;
//! - the same for tunable parameters retuned while stepping (refused, old value kept);
//! - extreme but legal values (backlash h = 0, eps = 1, Km = 1e8, rtol = 1e-14, tiny
//!   h_max, a tiny step budget) run without hanging: every doStep returns within 10 s,
//!   and runaway work ends as fmi2Discard with a message.
//!
//! "Runs sanely": initialisation succeeds, 100 steps of 1 ms each end in OK, Discard or
//! Error with a message, every Real read is finite or refused, within 10 s.

use std::time::{Duration, Instant};

use fmi2_export::instance::{Instance, Status, Typed};
use fmi2_export::{Causality, Kind, Model, Value, Variability};
use jointdf_fmus::{MAX_PARAMETER, pid::PidFmu, robot2r::Robot2R, vsc::Vsc};

fn vr<M: Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap() as u32
}

/// Whether `message` names parameter `name` (not just contains its letters).
fn names(message: &str, name: &str) -> bool {
    message.contains(&format!("\"{name}\""))
        || message.contains(&format!(" {name} = "))
        || message.contains(&format!("parameter {name}:"))
}

fn set<M: Model>(i: &mut Instance<M>, name: &str, v: &Typed) -> Result<(), String> {
    i.set(
        "fmi2Set",
        &[vr::<M>(name)],
        std::slice::from_ref(v),
        Typed::clone,
    )
    .map_err(|e| e.message)
}

/// Inputs that make every model do something (torques, tracking errors).
fn drive<M: Model>(i: &mut Instance<M>) {
    for (name, v) in [
        ("tau1", 2.0),
        ("tau2", -1.5),
        ("q_ref", 0.3),
        ("dq_ref", 0.1),
        ("q", -0.05),
        ("ddq", 1.0),
    ] {
        if M::variables().iter().any(|x| x.name == name) {
            set(i, name, &Typed::Real(v)).unwrap();
        }
    }
}

#[derive(Debug)]
enum Outcome {
    SetRefused(String),
    InitRefused(String),
    /// Initialised and stepped: the statuses of the steps (with their messages).
    Ran(Vec<(Status, String)>),
}

/// Sets `assignments` on a fresh instance (joint models first, for Robot2R), initialises
/// and steps `steps` times by `h`; bounded to 10 s on its own thread.
fn attempt<M: Model + Send>(
    assignments: Vec<(&'static str, Typed)>,
    steps: usize,
    h: f64,
) -> Outcome {
    let what = format!("{} {assignments:?}", M::info().model_identifier);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut i = Instance::<M>::new("hostile", false);
        drive(&mut i);
        for (name, v) in &assignments {
            if let Err(m) = set(&mut i, name, v) {
                let _ = tx.send(Outcome::SetRefused(m));
                return;
            }
        }
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        if let Err(e) = i.exit_initialization_mode() {
            let _ = tx.send(Outcome::InitRefused(e.message));
            return;
        }
        let mut statuses = Vec::new();
        let reals: Vec<u32> = (0..M::variables().len() as u32)
            .filter(|&k| M::variables()[k as usize].value.kind() == Kind::Real)
            .collect();
        for _ in 0..steps {
            let started = Instant::now();
            let r = i.do_step(i.time(), h);
            assert!(
                started.elapsed() < Duration::from_secs(10),
                "one doStep took {:?}",
                started.elapsed()
            );
            let mut out = vec![0.0; reals.len()];
            if i.get_real("fmi2GetReal", &reals, &mut out).is_ok() {
                assert!(out.iter().all(|x| x.is_finite()), "{out:?}");
            }
            match r {
                Ok(s) => statuses.push((s, String::new())),
                Err(e) => {
                    assert!(!e.message.is_empty(), "a {:?} without a message", e.status);
                    statuses.push((e.status, e.message));
                    break;
                }
            }
        }
        let _ = tx.send(Outcome::Ran(statuses));
    });
    rx.recv_timeout(Duration::from_secs(10))
        .unwrap_or_else(|_| panic!("{what}: no result within 10 s"))
}

/// Every parameter of model `M` with its kind and whether it is tunable.
fn parameters<M: Model>() -> Vec<&'static fmi2_export::Variable<M>> {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .collect()
}

/// `v` refused when set or at initialisation, naming `name`.
fn refused_naming(outcome: &Outcome, name: &str) -> bool {
    match outcome {
        Outcome::SetRefused(m) | Outcome::InitRefused(m) => names(m, name),
        Outcome::Ran(_) => false,
    }
}

fn sane(outcome: &Outcome) -> bool {
    matches!(outcome, Outcome::Ran(s) if !s.is_empty())
}

/// Parameters of each model that must be > 0 (docs/model.md, docs/fmus.md): zero is refused.
fn must_be_positive(model: &str, name: &str) -> bool {
    match model {
        "VSC" | "PID" => name == "tau_max",
        _ => matches!(
            name,
            "m1" | "m2"
                | "r1"
                | "r2"
                | "J1m"
                | "J2m"
                | "J1g"
                | "J2g"
                | "Km1"
                | "Km2"
                | "rtol"
                | "atol"
                | "h_max"
        ),
    }
}

fn check_model<M: Model + Send>() {
    let id = M::info().model_identifier;
    let mut failures = Vec::new();
    for var in parameters::<M>() {
        let name = var.name;
        let real = matches!(var.value, Value::Real(_));
        let cases: Vec<(Typed, &str)> = if real {
            vec![
                (Typed::Real(f64::NAN), "refused"),
                (Typed::Real(f64::INFINITY), "refused"),
                (Typed::Real(f64::NEG_INFINITY), "refused"),
                (Typed::Real(1e300), "refused"),
                (Typed::Real(f64::MAX), "refused"),
                (Typed::Real(-1e300), "refused"),
                (Typed::Real(2.0 * MAX_PARAMETER), "refused"),
                (
                    Typed::Real(-1.0),
                    if var.min.is_some_and(|m| m >= 0.0) {
                        "refused"
                    } else {
                        "sane"
                    },
                ),
                (
                    Typed::Real(0.0),
                    if must_be_positive(id, name) {
                        "refused"
                    } else {
                        "either"
                    },
                ),
            ]
        } else if matches!(var.value, Value::Integer(_)) {
            vec![
                (Typed::Integer(i32::MIN), "refused"),
                (Typed::Integer(-1), "refused"),
                (
                    Typed::Integer(var.max.map_or(0, |m| m as i32 + 1)),
                    "refused",
                ),
            ]
        } else {
            continue; // a Boolean: no hostile value
        };
        for (value, want) in cases {
            let outcome = attempt::<M>(vec![(name, value.clone())], 100, 1e-3);
            let ok = match want {
                "refused" => refused_naming(&outcome, name),
                "sane" => sane(&outcome),
                _ => refused_naming(&outcome, name) || sane(&outcome),
            };
            if !ok {
                failures.push(format!(
                    "{id} {name} = {value:?}: want {want}, got {outcome:?}"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_vsc_parameter_refuses_hostile_values_by_name() {
    check_model::<Vsc>();
}

#[test]
fn every_pid_parameter_refuses_hostile_values_by_name() {
    check_model::<PidFmu>();
}

#[test]
fn every_robot2r_parameter_refuses_hostile_values_by_name() {
    check_model::<Robot2R>();
}

/// Tunable parameters retuned while stepping: a hostile value is refused by name, the old
/// value is kept, and the instance steps on.
fn check_retune<M: Model>() {
    let id = M::info().model_identifier;
    for var in parameters::<M>()
        .into_iter()
        .filter(|v| v.variability == Variability::Tunable)
    {
        for x in [f64::NAN, f64::INFINITY, -1e300, 1e300, 2.0 * MAX_PARAMETER] {
            let mut i = Instance::<M>::new("retune", false);
            drive(&mut i);
            i.setup_experiment(0.0, None).unwrap();
            i.enter_initialization_mode().unwrap();
            i.exit_initialization_mode().unwrap();
            i.do_step(0.0, 1e-3).unwrap();
            let before = i.model_value(var.name);
            let err = set(&mut i, var.name, &Typed::Real(x)).unwrap_err();
            assert!(names(&err, var.name), "{id} {} = {x}: {err}", var.name);
            assert_eq!(i.model_value(var.name).to_bits(), before.to_bits());
            assert_eq!(i.do_step(1e-3, 1e-3), Ok(Status::Ok), "{id} after retune");
        }
    }
}

trait Read {
    fn model_value(&mut self, name: &str) -> f64;
}

impl<M: Model> Read for Instance<M> {
    fn model_value(&mut self, name: &str) -> f64 {
        let mut out = [0.0];
        self.get_real("fmi2GetReal", &[vr::<M>(name)], &mut out)
            .unwrap();
        out[0]
    }
}

#[test]
fn hostile_retunes_are_refused_by_name_and_change_nothing() {
    check_retune::<Vsc>();
    check_retune::<PidFmu>();
}

// ------------------------------------------------------------ extreme but legal

fn robot(extra: &[(&'static str, Typed)], steps: usize, h: f64) -> Vec<(Status, String)> {
    match attempt::<Robot2R>(extra.to_vec(), steps, h) {
        Outcome::Ran(s) => s,
        other => panic!("{extra:?}: {other:?}"),
    }
}

fn all_ok(s: &[(Status, String)], n: usize) -> bool {
    s.len() == n && s.iter().all(|(st, _)| *st == Status::Ok)
}

#[test]
fn backlash_without_play_and_elastic_impacts_run() {
    use Typed::*;
    // h = 0: permanent contact; eps = 1: elastic impacts
    let s = robot(
        &[
            ("model1", Integer(2)),
            ("model2", Integer(2)),
            ("h1", Real(0.0)),
            ("h2", Real(0.0)),
        ],
        300,
        1e-3,
    );
    assert!(all_ok(&s, 300), "{s:?}");
    let s = robot(
        &[
            ("model1", Integer(2)),
            ("model2", Integer(2)),
            ("eps1", Real(1.0)),
            ("eps2", Real(1.0)),
        ],
        300,
        1e-3,
    );
    assert!(all_ok(&s, 300), "{s:?}");
}

#[test]
fn a_very_stiff_flexible_joint_runs_or_discards_within_the_budget() {
    use Typed::*;
    for km in [1e8, MAX_PARAMETER] {
        let s = robot(
            &[
                ("model1", Integer(3)),
                ("model2", Integer(3)),
                ("Km1", Real(km)),
                ("Km2", Real(km)),
            ],
            50,
            1e-3,
        );
        let last = s.last().unwrap();
        assert!(
            all_ok(&s, 50) || (last.0 == Status::Discard && last.1.contains("budget")),
            "Km = {km}: {s:?}"
        );
    }
}

#[test]
fn tight_tolerances_and_tiny_steps_end_in_discard_with_a_message() {
    use Typed::*;
    // a tolerance at the floating-point floor: OK, or a discard saying why
    let s = robot(&[("rtol", Real(1e-14)), ("atol", Real(1e-300))], 50, 1e-3);
    let last = s.last().unwrap();
    assert!(
        all_ok(&s, 50) || (last.0 == Status::Discard && last.1.contains("discarded")),
        "{s:?}"
    );
    // tiny h_max: a 1 ms step needs more internal steps than the default budget
    let s = robot(&[("h_max", Real(1e-10))], 5, 1e-3);
    assert_eq!(s.len(), 1, "{s:?}");
    assert_eq!(s[0].0, Status::Discard);
    assert!(
        s[0].1.contains("budget of 100000 steps ran out"),
        "{}",
        s[0].1
    );
    // h_max below the resolution of t: discarded at once
    let s = robot(&[("h_max", Real(5e-324))], 5, 1e-3);
    assert_eq!(s[0].0, Status::Discard, "{s:?}");
    // the smallest budget
    let s = robot(&[("max_steps", Integer(1))], 5, 1e-1);
    assert_eq!(s[0].0, Status::Discard, "{s:?}");
}

#[test]
fn extreme_but_legal_controller_gains_run() {
    use Typed::*;
    for assignments in [
        vec![("K", Real(MAX_PARAMETER)), ("tau_max", Real(1e-300))],
        vec![
            ("order", Integer(2)),
            ("omega_n", Real(MAX_PARAMETER)),
            ("xi", Real(MAX_PARAMETER)),
        ],
        vec![("c", Real(0.0)), ("K", Real(0.0))],
    ] {
        let o = attempt::<Vsc>(assignments.clone(), 100, 1e-3);
        assert!(sane(&o), "{assignments:?}: {o:?}");
    }
    let o = attempt::<PidFmu>(
        vec![("Ki", Real(MAX_PARAMETER)), ("Kp", Real(-MAX_PARAMETER))],
        100,
        1e-3,
    );
    assert!(sane(&o), "{o:?}");
}
