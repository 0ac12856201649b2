//! `jointdf study`: the paper reproduced. Every case is predicted by the describing
//! function engine (`jointdf-df`, decoupled joint) and co-simulated with the real FMUs
//! (`jointdf::harness`), and the two are compared; the paper's claims (MODEL.md sec. 5)
//! are decided from the cases. Writes `DIR/report.md`, `DIR/results.json` and SVG
//! figures.
//!
//! The cases are data ([`cases`]): each names the joint under test, its phenomenon and
//! parameters, the controller of that joint, and whether the arm is decoupled. The other
//! joint is rigid, regulated at 0 by the same kind of controller. Every run starts with
//! the joint under test displaced by [`Q0`] from its reference 0 (the paper's regulation
//! experiments), at rest.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use fmi2_export::{ParamValue, with_parameters};
use jointdf::classify::{self, Class};
use jointdf::harness::{self, Fmus, Joint, RunOptions, Scenario, Value};
use jointdf_df::plant::{link_inertia, motor_inertia};
use jointdf_df::{Bounds, ControllerDf, PlantDf, Prediction, SolveOptions};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use jointdf_physics::controllers::{PidParams, VscParams};
use jointdf_physics::robot::{JointModel, RobotParams};
use rayon::prelude::*;
use serde::Serialize;

use crate::Failure;

mod claims;
mod figures;
mod judge;
mod orbits;
mod report;

#[derive(clap::Args)]
pub struct Args {
    /// Output directory (report.md, results.json, figures)
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// A reduced study (fewer cases, shorter runs, coarser grids), for a quick check
    #[arg(long)]
    pub quick: bool,
    /// Directory of the FMUs (default: $JOINTDF_FMU_DIR or target/fmu)
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
}

/// Initial displacement of the joint under test from its reference [rad].
pub const Q0: f64 = 0.3;

/// The phenomenon at the joint under test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum Plant {
    Rigid,
    /// Coulomb + viscous friction (Table II); `fs > kc` is stiction.
    Friction {
        fs: f64,
    },
    /// Dynamic backlash (Table III) with restitution `eps`.
    Backlash {
        eps: f64,
    },
    /// Flexible transmission (Table IV).
    Flexible,
}

impl Plant {
    pub fn name(&self) -> &'static str {
        match self {
            Plant::Rigid => "rigid",
            Plant::Friction { .. } => "friction",
            Plant::Backlash { .. } => "backlash",
            Plant::Flexible => "flexible",
        }
    }
}

/// The controller of the joint under test.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum Controller {
    #[serde(rename = "VSC")]
    Vsc {
        order: i32,
        #[serde(rename = "K")]
        k: f64,
        tau_max: f64,
        c: f64,
        xi: f64,
        omega_n: f64,
    },
    #[serde(rename = "PID")]
    Pid {
        #[serde(rename = "Kp")]
        kp: f64,
        #[serde(rename = "Ki")]
        ki: f64,
        #[serde(rename = "Kd")]
        kd: f64,
        tau_max: f64,
    },
}

impl Controller {
    pub fn fom() -> Self {
        Self::vsc(1)
    }
    pub fn som() -> Self {
        Self::vsc(2)
    }
    pub fn vsc(order: i32) -> Self {
        let d = VscParams::default();
        Controller::Vsc {
            order,
            k: d.k,
            tau_max: d.tau_max,
            c: d.c,
            xi: d.xi,
            omega_n: d.omega_n,
        }
    }
    pub fn label(&self) -> String {
        match self {
            Controller::Vsc { order: 1, .. } => "FOM-VSC".into(),
            Controller::Vsc { .. } => "SOM-VSC".into(),
            Controller::Pid { .. } => "PID".into(),
        }
    }
    /// The controller's FMU parameters (VSC.fmu or PID.fmu names), the one description
    /// the prediction and the co-simulation both take.
    pub fn parameters(&self) -> Vec<(&'static str, ParamValue)> {
        match *self {
            Controller::Vsc {
                order,
                k,
                tau_max,
                c,
                xi,
                omega_n,
            } => vec![
                ("order", ParamValue::Integer(order)),
                ("K", ParamValue::Real(k)),
                ("tau_max", ParamValue::Real(tau_max)),
                ("c", ParamValue::Real(c)),
                ("xi", ParamValue::Real(xi)),
                ("omega_n", ParamValue::Real(omega_n)),
            ],
            Controller::Pid {
                kp,
                ki,
                kd,
                tau_max,
            } => vec![
                ("Kp", ParamValue::Real(kp)),
                ("Ki", ParamValue::Real(ki)),
                ("Kd", ParamValue::Real(kd)),
                ("tau_max", ParamValue::Real(tau_max)),
            ],
        }
    }

    /// The controller's describing function, its parameters set through the FMU's
    /// variable table with the FMU's checks (an `order` other than 1 or 2, a negative gain:
    /// an error, as the FMU would refuse them).
    pub fn df(&self) -> Result<ControllerDf, String> {
        let p = self.parameters();
        match self {
            Controller::Vsc { .. } => {
                with_parameters::<Vsc>(&p).map(|m| ControllerDf::Vsc(m.params))
            }
            Controller::Pid { .. } => {
                with_parameters::<PidFmu>(&p).map(|m| ControllerDf::Pid(m.params))
            }
        }
        .map_err(|e| e.to_string())
    }
    /// The controller's joint of the scenario: its FMU and [`Controller::parameters`].
    fn joint(&self) -> Joint {
        let joint = match self {
            Controller::Vsc { order, .. } => Joint::vsc(*order),
            Controller::Pid { .. } => Joint::pid(),
        };
        self.parameters()
            .into_iter()
            .fold(joint, |j, (name, v)| j.with(name, scenario_value(v)))
    }
}

/// A parameter value of the FMUs as a scenario value (the study's FMUs have no String
/// parameter).
fn scenario_value(v: ParamValue) -> Value {
    match v {
        ParamValue::Integer(i) => Value::Integer(i64::from(i)),
        ParamValue::Boolean(b) => Value::Boolean(b),
        ParamValue::Real(x) => Value::Real(x),
        ParamValue::String(_) => unreachable!("the study's FMUs have no String parameter"),
    }
}

/// One case of the study.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    pub id: String,
    /// Which part of the study it belongs to.
    pub group: &'static str,
    /// Joint under test, 1 or 2.
    pub joint: usize,
    pub plant: Plant,
    pub controller: Controller,
    pub decoupled: bool,
    /// Simulated time [s] and communication step [s].
    pub stop_time: f64,
    pub step: f64,
}

impl Case {
    /// What the case sets on Robot2R (FMU names): the model of the joint under test and
    /// its phenomenon's parameter, its initial displacement, the coupling. Everything
    /// else keeps the FMU's start values (MODEL.md's tables).
    fn robot_table(&self) -> Vec<(String, ParamValue)> {
        let j = self.joint;
        let model = match self.plant {
            Plant::Rigid => JointModel::Rigid,
            Plant::Friction { .. } => JointModel::Friction,
            Plant::Backlash { .. } => JointModel::Backlash,
            Plant::Flexible => JointModel::Flexible,
        };
        let mut t = vec![(format!("model{j}"), ParamValue::Integer(model.code()))];
        match self.plant {
            Plant::Friction { fs } => t.push((format!("Fs{j}"), ParamValue::Real(fs))),
            Plant::Backlash { eps } => t.push((format!("eps{j}"), ParamValue::Real(eps))),
            Plant::Rigid | Plant::Flexible => {}
        }
        t.push((format!("q{j}_0"), ParamValue::Real(Q0)));
        t.push(("decoupled".into(), ParamValue::Boolean(self.decoupled)));
        t
    }

    /// The arm's parameters as Robot2R.fmu will have them: [`Case::robot_table`] set
    /// through its variable table with the FMU's checks.
    fn robot_params(&self) -> Result<RobotParams, String> {
        let t = self.robot_table();
        let given: Vec<(&str, ParamValue)> =
            t.iter().map(|(n, v)| (n.as_str(), v.clone())).collect();
        with_parameters::<Robot2R>(&given)
            .map(|m| m.params)
            .map_err(|e| format!("{}: {e}", self.id))
    }

    fn scenario(&self, fmu_dir: &Path) -> Scenario {
        let robot: BTreeMap<String, Value> = self
            .robot_table()
            .into_iter()
            .map(|(n, v)| (n, scenario_value(v)))
            .collect();
        let j = self.joint;
        let under_test = self.controller.joint();
        let other = match self.controller {
            Controller::Pid { .. } => Controller::Pid {
                kp: PidParams::default().kp,
                ki: PidParams::default().ki,
                kd: PidParams::default().kd,
                tau_max: PidParams::default().tau_max,
            }
            .joint(),
            _ => Controller::fom().joint(),
        };
        let joints = if j == 1 {
            [under_test, other]
        } else {
            [other, under_test]
        };
        Scenario {
            description: Some(self.id.clone()),
            fmu_dir: Some(fmu_dir.to_path_buf()),
            stop_time: self.stop_time,
            step: self.step,
            robot,
            joints,
            ..Scenario::default()
        }
    }
}

/// The simulated behaviour of the joint under test, from the whole state of both joints
/// ([`classify::classify_run`]).
#[derive(Clone, Debug, Serialize)]
pub struct Simulation {
    /// INTERFACE.md's class: "converged", "limit_cycle", "diverging" or "irregular" (a
    /// drifting or unresolved oscillation is "irregular" here; `regime` says which).
    #[serde(serialize_with = "interface_class")]
    pub class: Class,
    /// The classifier's own class: the four above, "drifting" (a sustained oscillation
    /// whose mean drifts, at `drift_rate`) or "unresolved" (faster than the samples
    /// resolve: `frequency` is then null).
    pub regime: Class,
    /// Fundamental of the detrended error [rad].
    pub amplitude: f64,
    /// [rad/s]; null when not resolved.
    pub frequency: f64,
    pub frequency_resolved: bool,
    /// The static error [rad] where the joint comes to rest; null otherwise.
    pub offset: f64,
    pub period_spread: f64,
    /// Drift of the mean of the error [rad/s].
    pub drift_rate: f64,
    /// Why: the deciding rule with its numbers, and the measurements.
    pub reason: String,
    pub evidence: classify::Evidence,
    /// Backlash impacts of the joint under test over the run.
    pub impacts: i32,
    /// `(e, e')` at every communication point, for the phase-plane figures.
    #[serde(skip)]
    pub phase: Vec<(f64, f64)>,
    /// The joint's last `[q, dq, qm, dqm]`: the seed of the exact-orbit search.
    #[serde(skip)]
    pub last_state: [f64; 4],
}

fn interface_class<S: serde::Serializer>(c: &Class, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.interface().as_str())
}

/// How prediction and simulation compare.
#[derive(Clone, Debug, Serialize)]
pub struct Agreement {
    /// The predicted class: a stable predicted limit cycle means "limit_cycle".
    pub predicted_class: &'static str,
    /// Whether the predicted and simulated classes agree (a diverging or irregular
    /// simulation agrees with no class).
    pub class_agrees: bool,
    /// For a simulated limit cycle matched by a stable prediction: relative errors.
    pub frequency_error: Option<f64>,
    pub amplitude_error: Option<f64>,
    /// Index of the matched prediction.
    pub matched: Option<usize>,
    /// Why the case is outside the 10 % frequency agreement, when it is.
    pub note: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    pub id: String,
    pub group: &'static str,
    pub joint: usize,
    /// "rigid", "friction", "backlash" or "flexible" (its parameters in `parameters`).
    #[serde(rename = "plant")]
    pub plant_name: &'static str,
    /// "FOM-VSC", "SOM-VSC" or "PID" (its gains in `parameters`).
    #[serde(rename = "controller")]
    pub controller_name: String,
    #[serde(skip)]
    pub plant: Plant,
    #[serde(skip)]
    pub controller: Controller,
    pub decoupled: bool,
    pub parameters: BTreeMap<String, f64>,
    pub prediction: Vec<Prediction>,
    pub prediction_error: Option<String>,
    pub simulation: Simulation,
    /// The periodic orbit of the continuous-time loop near the co-simulation's end
    /// (study/orbits.rs), or in `exact_orbit_note` why there is none.
    pub exact_orbit: Option<orbits::ExactOrbit>,
    pub exact_orbit_note: Option<String>,
    pub agreement: Agreement,
    pub seconds: f64,
}

/// The search box of the DF predictions for a plant (the study's and `jointdf sweep`'s).
fn bounds_for(plant: &PlantDf) -> Bounds {
    match plant {
        PlantDf::Flexible { .. } => Bounds::new(1e-6, 10.0, 1.0, 2000.0),
        _ => Bounds::new(1e-4, 10.0, 0.05, 300.0),
    }
}

fn solve_options(quick: bool) -> SolveOptions {
    if quick {
        SolveOptions {
            grid_amplitude: 12,
            grid_frequency: 16,
            ..SolveOptions::default()
        }
    } else {
        SolveOptions::default()
    }
}

/// The cases of the study.
pub fn cases(quick: bool) -> Vec<Case> {
    let (stop, step) = if quick { (16.0, 1e-3) } else { (40.0, 1e-3) };
    let mut out = Vec::new();
    let mut add = |group, joint, plant: Plant, controller: Controller, decoupled: bool| {
        let coupling = if decoupled { "decoupled" } else { "coupled" };
        let extra = match plant {
            Plant::Backlash { eps } => format!("-eps{eps}"),
            Plant::Friction { fs } if fs > 5.0 => format!("-Fs{fs}"),
            _ => String::new(),
        };
        let ctrl = match &controller {
            Controller::Pid { kp, ki, kd, .. } => format!("pid-{kp}-{ki}-{kd}"),
            c => c.label().to_lowercase(),
        };
        out.push(Case {
            id: format!("j{joint}-{}{extra}-{ctrl}-{coupling}", plant.name()),
            group,
            joint,
            plant,
            controller,
            decoupled,
            stop_time: stop,
            step,
        });
    };
    let plants = [
        Plant::Rigid,
        Plant::Friction { fs: 5.0 },
        Plant::Backlash { eps: 0.8 },
        Plant::Flexible,
    ];
    let joints: &[usize] = if quick { &[2] } else { &[2, 1] };
    let couplings: &[bool] = if quick { &[true] } else { &[true, false] };
    for &joint in joints {
        for plant in plants {
            for ctrl in [Controller::fom(), Controller::som()] {
                for &d in couplings {
                    add("base", joint, plant, ctrl.clone(), d);
                }
            }
        }
    }
    // Friction with PID: a linearly stable and an unstable tuning (Ki J > (Kd + B) Kp,
    // J = 9 for joint 2), and the stable one with stiction.
    let stable = Controller::Pid {
        kp: 50.0,
        ki: 10.0,
        kd: 20.0,
        tau_max: 10.0,
    };
    let unstable = Controller::Pid {
        kp: 20.0,
        ki: 20.0,
        kd: 2.0,
        tau_max: 10.0,
    };
    for &d in couplings {
        add(
            "friction_pid",
            2,
            Plant::Friction { fs: 5.0 },
            stable.clone(),
            d,
        );
        add(
            "friction_pid",
            2,
            Plant::Friction { fs: 5.0 },
            unstable.clone(),
            d,
        );
        add(
            "friction_pid",
            2,
            Plant::Friction { fs: 8.0 },
            stable.clone(),
            d,
        );
    }
    // Backlash over eps, joint 2, decoupled.
    let eps: &[f64] = if quick {
        &[0.0, 1.0]
    } else {
        &[0.0, 0.2, 0.5, 0.8, 0.95, 1.0]
    };
    for &e in eps {
        for ctrl in [Controller::fom(), Controller::som()] {
            add("backlash_eps", 2, Plant::Backlash { eps: e }, ctrl, true);
        }
    }
    // PID + friction hunts by stick-slip with periods of several seconds that grow as
    // the error shrinks: those runs are longer, so that the window holds some periods.
    for c in out.iter_mut().filter(|c| c.group == "friction_pid") {
        c.stop_time = if quick { 60.0 } else { 160.0 };
    }
    out
}

fn parameters(case: &Case) -> Result<BTreeMap<String, f64>, String> {
    let mut m = BTreeMap::new();
    let p = case.robot_params()?;
    let j = &p.joints[case.joint - 1];
    let n = case.joint;
    m.insert(format!("q{n}_0"), Q0);
    match case.plant {
        Plant::Rigid => {}
        Plant::Friction { .. } => {
            m.insert(format!("Kc{n}"), j.kc);
            m.insert(format!("Bv{n}"), j.bv);
            m.insert(format!("Fs{n}"), j.fs);
            // The decoupled inertia the friction DF and claim 2's criterion use.
            m.insert(
                "J_decoupled".into(),
                link_inertia(&p, n - 1) + motor_inertia(&p, n - 1),
            );
        }
        Plant::Backlash { .. } => {
            m.insert(format!("h{n}"), j.h);
            m.insert(format!("eps{n}"), j.eps);
        }
        Plant::Flexible => {
            m.insert(format!("Km{n}"), j.km);
            m.insert(format!("Bm{n}"), j.bm);
        }
    }
    match case.controller {
        Controller::Vsc {
            order,
            k,
            tau_max,
            c,
            xi,
            omega_n,
        } => {
            m.insert("order".into(), f64::from(order));
            m.insert("K".into(), k);
            m.insert("tau_max".into(), tau_max);
            if order == 1 {
                m.insert("c".into(), c);
            } else {
                m.insert("xi".into(), xi);
                m.insert("omega_n".into(), omega_n);
            }
        }
        Controller::Pid {
            kp,
            ki,
            kd,
            tau_max,
        } => {
            m.extend([
                ("Kp".into(), kp),
                ("Ki".into(), ki),
                ("Kd".into(), kd),
                ("tau_max".into(), tau_max),
            ]);
        }
    }
    m.insert("stop_time".into(), case.stop_time);
    m.insert("step".into(), case.step);
    Ok(m)
}

fn predict(case: &Case, quick: bool) -> Result<Vec<Prediction>, String> {
    let mut p = case.robot_params()?;
    p.decoupled = true;
    let plant = PlantDf::from_robot(&p, case.joint - 1).map_err(|e| e.to_string())?;
    predict_plant(&plant, &case.controller.df()?, quick)
}

/// The limit cycles predicted for a decoupled plant under a controller, with the study's
/// search box and seeding grid (also used by `jointdf sweep`).
pub(crate) fn predict_plant(
    plant: &PlantDf,
    controller: &ControllerDf,
    quick: bool,
) -> Result<Vec<Prediction>, String> {
    // Numerical plant DFs (friction, backlash) cost a forced response per point: a
    // coarser seeding grid there keeps the study fast; closed forms get the full grid.
    let options = solve_options(quick || plant.is_numerical());
    jointdf_df::predict_with(controller, plant, bounds_for(plant), &options)
        .map_err(|e| e.to_string())
}

/// What a prediction depends on: the decoupled plant of the joint under test and its
/// controller (not the coupling, not the run length).
fn prediction_key(case: &Case) -> String {
    format!("{}|{:?}|{:?}", case.joint, case.plant, case.controller)
}

fn simulate(fmus: &Fmus, case: &Case) -> Result<Simulation, String> {
    let scenario = case.scenario(fmus.dir());
    let run =
        harness::run_with(fmus, &scenario, &RunOptions::default()).map_err(|e| e.to_string())?;
    let s = &run.joints[case.joint - 1];
    let v = classify::classify_run(&run, case.joint, &classify::StateSettings::default());
    Ok(Simulation {
        class: v.class.interface(),
        regime: v.class,
        amplitude: v.amplitude,
        frequency: v.frequency,
        frequency_resolved: v.frequency_resolved,
        offset: v.offset,
        period_spread: v.period_spread,
        drift_rate: v.drift_rate,
        reason: v.reason,
        evidence: v.evidence,
        impacts: s.impacts.last().copied().unwrap_or(0),
        phase: s.e.iter().zip(&s.de).map(|(&e, &de)| (e, de)).collect(),
        last_state: [&s.q, &s.dq, &s.qm, &s.dqm].map(|v| v.last().copied().unwrap_or(0.0)),
    })
}

/// Results of the whole study.
#[derive(Serialize)]
pub struct Results {
    pub quick: bool,
    pub cases: Vec<CaseResult>,
    pub gain_maps: Vec<figures::GainMap>,
    pub claims: Vec<report::Claim>,
    pub seconds: f64,
}

pub(crate) fn progress(total: usize, label: &str) -> indicatif::ProgressBar {
    let bar = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:30}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_owned());
    bar
}

fn run_case(
    fmus: &Fmus,
    case: &Case,
    predicted: &BTreeMap<String, Result<Vec<Prediction>, String>>,
) -> Result<CaseResult, String> {
    let t0 = Instant::now();
    let (prediction, prediction_error) = match &predicted[&prediction_key(case)] {
        Ok(p) => (p.clone(), None),
        Err(e) => (Vec::new(), Some(e.clone())),
    };
    let simulation = simulate(fmus, case).map_err(|e| format!("case {}: {e}", case.id))?;
    let agreement = judge::compare(case, &prediction, &simulation);
    let (exact_orbit, exact_orbit_note) = orbits::for_case(case, &simulation);
    Ok(CaseResult {
        id: case.id.clone(),
        group: case.group,
        joint: case.joint,
        plant_name: case.plant.name(),
        controller_name: case.controller.label(),
        plant: case.plant,
        controller: case.controller.clone(),
        decoupled: case.decoupled,
        parameters: parameters(case)?,
        prediction,
        prediction_error,
        simulation,
        exact_orbit,
        exact_orbit_note,
        agreement,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

pub fn run(args: Args) -> Result<(), Failure> {
    let t0 = Instant::now();
    let fmu_dir = args
        .fmu_dir
        .clone()
        .unwrap_or_else(harness::default_fmu_dir);
    for id in ["Robot2R", "VSC", "PID"] {
        let f = fmu_dir.join(format!("{id}.fmu"));
        if !f.exists() {
            return Err(Failure::run(format!(
                "{} is missing: build the FMUs with `cargo run --release -p fmu-build` (or run bash scripts/study.sh)",
                f.display()
            )));
        }
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::run(format!("cannot create {}: {e}", args.out.display())))?;
    harness::fmulog::install();
    let fmus = Fmus::new(&fmu_dir);
    let list = cases(args.quick);
    // Predictions first, once per distinct (plant, controller): the decoupled and the
    // coupled case of a pair share theirs.
    let mut distinct: BTreeMap<String, &Case> = BTreeMap::new();
    for c in &list {
        distinct.entry(prediction_key(c)).or_insert(c);
    }
    let bar = progress(distinct.len(), "predictions");
    let predicted: BTreeMap<String, Result<Vec<Prediction>, String>> = distinct
        .into_par_iter()
        .map(|(key, c)| {
            let p = predict(c, args.quick);
            bar.inc(1);
            (key, p)
        })
        .collect();
    bar.finish_and_clear();
    let bar = progress(list.len(), "simulations");
    let results: Vec<Result<CaseResult, String>> = list
        .par_iter()
        .map(|c| {
            let r = run_case(&fmus, c, &predicted);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let cases = results
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::run)?;
    let gain_maps = figures::gain_maps(&fmus, args.quick).map_err(Failure::run)?;
    let claims = report::claims(&cases, &gain_maps);
    let results = Results {
        quick: args.quick,
        cases,
        gain_maps,
        claims,
        seconds: 0.0,
    };
    let figs = figures::write_all(&args.out, &results, args.quick).map_err(Failure::run)?;
    let results = Results {
        seconds: t0.elapsed().as_secs_f64(),
        ..results
    };
    let json = serde_json::to_string_pretty(&results).map_err(|e| Failure::run(e.to_string()))?;
    write(&args.out.join("results.json"), &json)?;
    write(
        &args.out.join("report.md"),
        &report::markdown(&results, &figs),
    )?;
    eprintln!(
        "jointdf study: {} cases, {} gain-map points in {:.1} s; wrote {}",
        results.cases.len(),
        results
            .gain_maps
            .iter()
            .map(|m| m.cells.len())
            .sum::<usize>(),
        results.seconds,
        args.out.join("report.md").display()
    );
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text)
        .map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))
}
