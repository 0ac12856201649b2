//! `jointdf study`: the paper reproduced. Every case is predicted by the describing
//! function engine (`jointdf-df`, decoupled joint) and co-simulated with the real FMUs
//! (`jointdf::harness`), and the two are compared; the paper's claims (docs/model.md sec. 5)
//! are decided from the cases. Writes `DIR/report.md`, `DIR/results.json` and SVG
//! figures.
//!
//! A pipeline, one stage a module: [`cases`] (the cases, as data) → [`predictions`]
//! (the DF, and the rattle orbits of the backlash joints inside the play) → [`cosim`] (the co-simulations, classified) → [`orbits`] (the exact
//! periodic orbits) → [`judge`] (prediction against simulation) and [`claims`] (the
//! paper's claims, pure functions) → `results.json`; [`figures`] and [`report`] read the
//! results only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use jointdf::harness::{self, Fmus};
use jointdf_df::Prediction;
use rayon::prelude::*;
use serde::Serialize;

use crate::Failure;

mod cases;
mod claims;
mod cosim;
mod figures;
mod findings;
mod judge;
mod orbits;
mod predictions;
mod report;
mod stages;

pub use cases::{Case, Controller, Plant, Q0, cases};
pub use cosim::Simulation;
pub(crate) use predictions::predict_plant;
use predictions::{predict, prediction_key};
use stages::Stage;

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
    /// Only write DIR/findings.md from this results.json (no study is run)
    #[arg(long, value_name = "RESULTS_JSON")]
    pub findings_from: Option<PathBuf>,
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
    /// A rattle matched by a band ([`jointdf_orbit::rattle::band`]): the co-simulated mean
    /// error over the band's half width (`|x| <= 1` inside), and whether it is inside
    /// (within the band's 10 % tolerance).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_position: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_in_band: Option<bool>,
}

#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    pub id: String,
    pub groups: Vec<&'static str>,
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
    /// Every loop's cycle found: the continuous-time orbit (as `exact_orbit`), then the
    /// sampled loop's (torques held over each communication step); in
    /// `sampled_orbit_note` why the sampled one is missing, in `sampling_gap` the
    /// sampled cycle's frequency and amplitude relative to the continuous orbit's.
    pub exact_orbits: Vec<orbits::ExactOrbit>,
    pub sampled_orbit_note: Option<String>,
    pub sampling_gap: Option<orbits::SamplingGap>,
    pub agreement: Agreement,
    /// A coupled case's prediction on the coupled arm (`None` for a decoupled case), and
    /// its agreement with the co-simulation.
    pub prediction_coupled: Option<predictions::CoupledPrediction>,
    pub agreement_coupled: Option<Agreement>,
    /// A backlash case's periodic-impact (rattle) orbits (0 <= eps < 1, a VSC), or in
    /// `prediction_rattle_note` why the model does not apply; their agreement with the
    /// co-simulation.
    pub prediction_rattle: Option<predictions::RattlePrediction>,
    pub prediction_rattle_note: Option<String>,
    pub agreement_rattle: Option<Agreement>,
    /// A friction case's stick-slip orbits under a PID
    /// ([`predictions::predict_stick_slip_case`]), or in `prediction_stick_slip_note` why
    /// the model does not apply; their agreement with the co-simulation.
    pub prediction_stick_slip: Option<predictions::StickSlipPrediction>,
    pub prediction_stick_slip_note: Option<String>,
    pub agreement_stick_slip: Option<Agreement>,
    /// Which prediction the case is judged on (the headline agreement, the case table,
    /// the matched-cycle figures; see [`CaseResult::judged`]): "stick_slip" for a friction
    /// case under a PID whose DF has no stable cycle or the wrong one
    /// ([`judge::judged_on_stick_slip`]); "rattle" for a backlash
    /// case whose DF has no stable cycle inside the play and that has a rattle orbit,
    /// else "coupled" for a coupled case (the physics of the arm and the co-simulation's
    /// sampling, the loop that is judged), "decoupled" otherwise; why, in
    /// `judged_on_reason`. The DF claims use the DF's (see [`CaseResult::judged_df`]).
    pub judged_on: &'static str,
    pub judged_on_reason: String,
    /// A backlash case under a VSC: the co-simulation from a start near the reference
    /// ([`cosim::SECOND_START`]), and its agreement with the prediction the case is judged
    /// on (the same rule as the first start's).
    pub second_start: Option<cosim::SecondStart>,
    pub agreement_second_start: Option<Agreement>,
    pub seconds: f64,
}

impl CaseResult {
    /// Whether the case belongs to part `group` of the study.
    pub fn in_group(&self, group: &str) -> bool {
        self.groups.contains(&group)
    }

    /// The DF prediction the paper's claims use, and its agreement: the coupled one for a
    /// coupled case that has it, else the decoupled (the paper's).
    pub fn judged_df(&self) -> (&[Prediction], &Agreement) {
        match (&self.prediction_coupled, &self.agreement_coupled) {
            (Some(p), Some(a)) => (&p.cycles, a),
            _ => (&self.prediction, &self.agreement),
        }
    }

    /// The prediction the case is judged on (`judged_on`): the rattle orbits, or the DF's
    /// ([`CaseResult::judged_df`]).
    pub fn judged(&self) -> Judged<'_> {
        if self.judged_on == "stick_slip"
            && let (Some(p), Some(a)) = (&self.prediction_stick_slip, &self.agreement_stick_slip)
        {
            return Judged {
                on: "stick_slip",
                cycles: p
                    .cycles
                    .iter()
                    .map(|c| (c.amplitude, c.frequency, c.stable))
                    .collect(),
                agreement: a,
            };
        }
        if self.judged_on == "rattle"
            && let (Some(r), Some(a)) = (&self.prediction_rattle, &self.agreement_rattle)
        {
            return Judged {
                on: "rattle",
                cycles: r
                    .cycles
                    .iter()
                    .map(|c| (c.amplitude, c.frequency, c.verdict.attracting()))
                    .collect(),
                agreement: a,
            };
        }
        let (p, a) = self.judged_df();
        Judged {
            on: self.judged_on,
            cycles: p
                .iter()
                .map(|c| (c.amplitude, c.frequency, c.stable))
                .collect(),
            agreement: a,
        }
    }
}

/// The prediction a case is judged on: its cycles `(amplitude, frequency, attracting)`
/// and their agreement with the co-simulation.
pub struct Judged<'a> {
    pub on: &'static str,
    pub cycles: Vec<(f64, f64, bool)>,
    pub agreement: &'a Agreement,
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
    let simulation = cosim::simulate(fmus, case).map_err(|e| format!("case {}: {e}", case.id))?;
    let agreement = judge::compare(case, &prediction, &simulation);
    let prediction_coupled = predictions::predict_coupled_case(case);
    let agreement_coupled = prediction_coupled
        .as_ref()
        .map(|p| judge::compare_coupled(&p.cycles, &simulation));
    let orbits = orbits::for_case(case, &simulation);
    let (prediction_rattle, prediction_rattle_note) = match predictions::predict_rattle_case(case) {
        Ok(r) => (Some(r), None),
        Err(e) => (None, Some(e)),
    };
    let agreement_rattle = prediction_rattle.as_ref().map(|r| {
        let mut a = judge::compare_rattle(&r.cycles, &simulation, !case.decoupled);
        judge::note_sampled_orbit(&mut a, &r.cycles, orbits.sampled.as_ref());
        a
    });
    let (df, df_kind) = match &prediction_coupled {
        Some(p) => (&p.cycles[..], "coupled"),
        None => (&prediction[..], "decoupled"),
    };
    let (mut judged_on, mut judged_on_reason) = judge::judged_on(
        case,
        df,
        df_kind,
        prediction_rattle.as_ref(),
        prediction_rattle_note.as_deref(),
    );
    let (prediction_stick_slip, prediction_stick_slip_note) =
        match predictions::predict_stick_slip_case(case) {
            Ok(r) => (Some(r), None),
            Err(e) => (None, Some(e)),
        };
    let agreement_stick_slip = prediction_stick_slip
        .as_ref()
        .map(|p| judge::compare_stick_slip(p, &simulation));
    let df_agreement = agreement_coupled.as_ref().unwrap_or(&agreement);
    if let Some((on, why)) =
        judge::judged_on_stick_slip(case, df, df_agreement, prediction_stick_slip.as_ref())
    {
        (judged_on, judged_on_reason) = (on, why);
    }
    let second_start = if cosim::has_second_start(case) {
        let start = cosim::SECOND_START;
        let s2 = cosim::simulate_from(fmus, case, Some(start))
            .map_err(|e| format!("case {} (second start): {e}", case.id))?;
        Some(cosim::SecondStart {
            start,
            same_attractor: jointdf::classify::same_attractor(&simulation.settled, &s2.settled),
            simulation: s2,
        })
    } else {
        None
    };
    let agreement_second_start = second_start.as_ref().map(|s2| {
        let sim = &s2.simulation;
        match (judged_on, &prediction_rattle, &prediction_coupled) {
            ("rattle", Some(r), _) => judge::compare_rattle(&r.cycles, sim, !case.decoupled),
            ("coupled", _, Some(p)) => judge::compare_coupled(&p.cycles, sim),
            ("stick_slip", _, _) => match &prediction_stick_slip {
                Some(p) => judge::compare_stick_slip(p, sim),
                None => judge::compare(case, &prediction, sim),
            },
            _ => judge::compare(case, &prediction, sim),
        }
    });
    Ok(CaseResult {
        id: case.id.clone(),
        groups: case.groups.clone(),
        joint: case.joint,
        plant_name: case.plant.name(),
        controller_name: case.controller.label(),
        plant: case.plant,
        controller: case.controller.clone(),
        decoupled: case.decoupled,
        parameters: cases::parameters(case)?,
        prediction,
        prediction_error,
        simulation,
        exact_orbits: orbits.all(),
        sampling_gap: orbits.gap(),
        exact_orbit: orbits.continuous,
        exact_orbit_note: orbits.continuous_note,
        sampled_orbit_note: orbits.sampled_note,
        agreement,
        judged_on,
        judged_on_reason,
        prediction_rattle,
        prediction_rattle_note,
        agreement_rattle,
        prediction_coupled,
        agreement_coupled,
        prediction_stick_slip,
        prediction_stick_slip_note,
        agreement_stick_slip,
        second_start,
        agreement_second_start,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `DIR/findings.md` from the text of a results.json (the page depends on nothing else).
fn write_findings(dir: &Path, json: &str) -> Result<(), Failure> {
    let value: serde_json::Value =
        serde_json::from_str(json).map_err(|e| Failure::run(format!("results.json: {e}")))?;
    write(&dir.join("findings.md"), &findings::markdown(&value))
}

/// The stages over the cases: the predictions (once per plant/controller pair), then
/// every case (co-simulations, exact orbits, judgement).
fn run_cases(fmus: &Fmus, quick: bool, t0: Instant) -> Result<Vec<CaseResult>, Failure> {
    let list = cases(quick);
    // Predictions first, once per distinct (plant, controller): the decoupled and the
    // coupled case of a pair share theirs.
    let mut distinct: BTreeMap<String, &Case> = BTreeMap::new();
    for c in &list {
        distinct.entry(prediction_key(c)).or_insert(c);
    }
    let stage = Stage::start("predictions", "plant/controller pairs", distinct.len(), t0);
    let predicted: BTreeMap<String, Result<Vec<Prediction>, String>> = distinct
        .into_par_iter()
        .map(|(key, c)| {
            let p = predict(c, quick);
            stage.inc();
            (key, p)
        })
        .collect();
    stage.finish();
    let stage = Stage::start("cases", "cases", list.len(), t0);
    let results: Vec<Result<CaseResult, String>> = list
        .par_iter()
        .map(|c| {
            let r = run_case(fmus, c, &predicted);
            stage.inc();
            r
        })
        .collect();
    stage.finish();
    results
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::run)
}

pub fn run(args: Args) -> Result<(), Failure> {
    let t0 = Instant::now();
    if let Some(from) = &args.findings_from {
        let json = std::fs::read_to_string(from)
            .map_err(|e| Failure::run(format!("cannot read {}: {e}", from.display())))?;
        std::fs::create_dir_all(&args.out)
            .map_err(|e| Failure::run(format!("cannot create {}: {e}", args.out.display())))?;
        return write_findings(&args.out, &json);
    }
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
    let cases = run_cases(&fmus, args.quick, t0)?;
    let stage = Stage::start(
        "gain maps",
        "points",
        figures::gain_map_points(args.quick),
        t0,
    );
    let gain_maps = figures::gain_maps(&fmus, args.quick, &|| stage.inc()).map_err(Failure::run)?;
    stage.finish();
    let claims = report::claims(&cases, &gain_maps);
    let results = Results {
        quick: args.quick,
        cases,
        gain_maps,
        claims,
        seconds: 0.0,
    };
    let mut stage = Stage::start("figures", "figures", 0, t0);
    let figs = figures::write_all(&args.out, &results, args.quick).map_err(Failure::run)?;
    stage.set_done(figs.overview.len() + figs.details.len());
    stage.finish();
    let results = Results {
        seconds: t0.elapsed().as_secs_f64(),
        ..results
    };
    let json = serde_json::to_string_pretty(&results).map_err(|e| Failure::run(e.to_string()))?;
    write(&args.out.join("results.json"), &json)?;
    write_findings(&args.out, &json)?;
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
