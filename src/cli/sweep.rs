//! `jointdf sweep SWEEP.toml`: a scenario run over the cartesian product of parameter
//! axes, every point in parallel on the local cores (rayon), each classified
//! ([`jointdf::classify`]) and, for the joint under test, predicted by the describing
//! function (`jointdf-df`, decoupled joint, the study's search box). Writes
//! `DIR/sweep.csv` (one row per point, in point order) and, for two axes, the heat maps
//! `DIR/heatmap.svg` (co-simulation) and `DIR/heatmap-df.svg` (prediction).
//!
//! # The sweep file
//!
//! ```toml
//! description = "flexible joint 2, SOM-VSC: K against Bm2"   # optional
//! scenario = "../scenarios/flexible_som_vsc.toml"   # a scenario file (relative to this
//!                                                   # file), or an inline [scenario] table
//! joint = 2                 # the joint under test: its e is classified and predicted
//! predict = true            # optional, default true: the DF prediction of every point
//!
//! [set]                     # optional: fixed changes to the scenario, by scenario key
//! stop_time = 4.0
//! "robot.decoupled" = true  # a dotted key; a table merges key by key, except a
//!                           # jointN.reference, which replaces the reference whole
//!
//! [[axis]]                  # the first axis: x of the heat map, slowest in point order
//! key = "joint2.parameters.K"
//! log = { from = 1.0, to = 100.0, count = 5 }     # 1, 3.16, 10, 31.6, 100
//!
//! [[axis]]                  # the second axis: y of the heat map
//! key = "robot.Bm2"
//! values = [50.0, 100.0]    # a list (numbers, booleans or strings), or
//! # linear = { from = 50.0, to = 150.0, count = 3 }  # count points, both ends included
//! ```
//!
//! Axis keys are scenario keys (`stop_time`, `robot.eps2`, `joint2.parameters.K`,
//! `joint2.reference.value`, `joint1.controller`, ...). Every point's scenario is checked
//! before anything runs: parameter names, types and declared ranges against the FMUs'
//! variable tables (with the closest names for a typo), the physics' validation, and the
//! scenario format itself; the first bad point is reported and nothing runs.
//!
//! Points are numbered `0..N` in row-major order of the axes (the last axis fastest).
//!
//! # Prediction
//!
//! The decoupled plant of the joint under test (`PlantDf::from_robot` on the point's
//! Robot2R parameters, read through the FMU's own variable table) and its controller
//! (idem, VSC or PID), solved with the study's search box and grid. The DF predicts the
//! regulation loop, so a point whose joint under test does not follow a constant
//! reference has no prediction (`prediction_error` says why). Points with the same plant
//! and controller share one prediction (computed once per run). `predicted_class` is
//! `limit_cycle` when a stable limit cycle is predicted, else `converged`;
//! `predicted_amplitude`/`predicted_frequency` are those of the smallest stable cycle
//! and `predicted_cycles` counts the stable ones.
//!
//! # Journal and resumption
//!
//! Every finished point is appended at once to `DIR/sweep.jsonl`, one JSON line (an
//! [`Entry`]: the sweep's hash, the point index, its results), written with one
//! `write` call (the journal survives a killed process; it is not fsynced, so not a power
//! cut). A rerun reads the journal, computes only the points that are not in it and
//! then writes the table from the journal in point order: the CSV is the same, byte for
//! byte, whether the sweep ran in one go, was interrupted any number of times, or ran
//! with any `--jobs`. A torn last line (a kill during the write) is dropped. The hash is
//! FNV-1a 64 of the resolved sweep (the scenario inlined with `[set]` applied, axes
//! expanded to their values, `fmu_dir` left out): a journal of a different sweep in
//! `DIR` is refused (`--restart` discards it). Each entry also records its build (the
//! jointdf version and FNV-1a 64 of the bytes of the `.fmu` files the sweep uses,
//! [`build_id`]): points of another build (FMUs rebuilt, another jointdf) are refused
//! too, rather than mixed with new ones. One process at a time per journal: it is locked
//! (an advisory lock) while a sweep runs, and a second one stops at once, saying so.
//!
//! # Other routes
//!
//! `--point K` (repeatable) computes those points only and prints their journal lines
//! (`--json`) or a summary line: this is what the Dask route (`python -m jointdf_dask`)
//! runs on its workers. `--plan --json` prints the sweep's hash, points, axes, the
//! resolved self-contained sweep (what the Dask route ships), the groups of points that
//! share a prediction and the points already in `DIR`'s journal.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use fmi2_export::{Causality, Model, Variable};
use jointdf::charts;
use jointdf::classify;
use jointdf::harness::{
    self, ControllerKind, Error, Fmus, Origin, Reference, RunOptions, Scenario, Value,
};
use jointdf_df::{ControllerDf, PlantDf, Prediction};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use jointdf_physics::robot::RobotParams;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Failure;

#[derive(clap::Args)]
pub struct Args {
    /// The sweep file (TOML: a scenario and parameter axes; see `jointdf sweep --help`
    /// and sweeps/)
    pub sweep: PathBuf,
    /// Output directory: sweep.jsonl (journal), sweep.csv, heatmap.svg, heatmap-df.svg
    /// (default out/sweep-<name of the sweep file>)
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Points computed at once (default: every core)
    #[arg(long, short, value_name = "N")]
    pub jobs: Option<usize>,
    /// Directory of Robot2R.fmu, VSC.fmu, PID.fmu (default: the scenario's fmu_dir,
    /// $JOINTDF_FMU_DIR, or target/fmu)
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Compute only point K (repeatable, or K1,K2,...), print its journal line(s) on
    /// stdout and write nothing
    #[arg(long, value_name = "K", value_delimiter = ',', conflicts_with = "plan")]
    pub point: Vec<usize>,
    /// Print the plan (hash, points, axes, resolved sweep, groups, points already done
    /// in DIR) and compute nothing
    #[arg(long)]
    pub plan: bool,
    /// Machine-readable output: JSON lines with --point, JSON with --plan, a JSON
    /// summary on stdout after a sweep
    #[arg(long)]
    pub json: bool,
    /// Discard DIR's journal (and table, heat maps) and start over
    #[arg(long)]
    pub restart: bool,
}

/// `jointdf sweep --help`.
pub const HELP: &str = "\
Runs a scenario over the cartesian product of parameter axes, every point in parallel \
on the local cores; classifies the joint under test's error (converged, limit_cycle, \
diverging, irregular) and predicts it with the describing function. Writes DIR/sweep.csv \
(one row per point, in point order) and, for two axes, DIR/heatmap.svg and \
DIR/heatmap-df.svg. Resumable: finished points are journaled in DIR/sweep.jsonl; a rerun \
computes only the missing ones and writes the same table.

The sweep file (TOML):

  description = \"...\"                 # optional
  scenario = \"../scenarios/x.toml\"    # or an inline [scenario] table
  joint = 2                           # the joint under test
  predict = true                      # optional (default true)
  [set]                               # optional fixed changes, by scenario key
  stop_time = 4.0
  \"robot.decoupled\" = true
  [[axis]]                            # x of the heat map (slowest in point order)
  key = \"joint2.parameters.K\"
  log = { from = 1.0, to = 100.0, count = 5 }
  [[axis]]                            # y of the heat map
  key = \"robot.Bm2\"
  values = [50.0, 100.0]              # or linear = { from, to, count }

For clusters: python -m jointdf_dask SWEEP.toml --out DIR [--scheduler tcp://HOST:PORT] \
runs the same points on Dask workers (each runs `jointdf sweep SWEEP --point K --json`).";

/// Format version of the resolved sweep and the journal.
const FORMAT: i64 = 1;
/// At most this many points.
const MAX_POINTS: usize = 10_000_000;

// ------------------------------------------------------------------ definition

/// One axis: a scenario key and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub key: String,
    pub values: Vec<toml::Value>,
}

/// A sweep, resolved: the base scenario (as a TOML table, `[set]` applied) and the axes.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep file (messages).
    pub path: PathBuf,
    pub description: Option<String>,
    /// The joint under test, 1 or 2.
    pub joint: usize,
    pub predict: bool,
    pub scenario: toml::Table,
    /// The scenario's own fmu_dir, resolved against its file.
    pub scenario_fmu_dir: Option<PathBuf>,
    pub axes: Vec<Axis>,
    /// The self-contained sweep (TOML): what the hash is computed over.
    pub resolved: String,
    /// FNV-1a 64 of `resolved`, 16 hex digits.
    pub hash: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    #[serde(default)]
    format: Option<i64>,
    description: Option<String>,
    scenario: toml::Spanned<toml::Value>,
    joint: toml::Spanned<i64>,
    predict: Option<bool>,
    set: Option<toml::Spanned<toml::Table>>,
    #[serde(default)]
    axis: Vec<toml::Spanned<RawAxis>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    key: String,
    values: Option<Vec<toml::Value>>,
    linear: Option<RawRange>,
    log: Option<RawRange>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRange {
    from: f64,
    to: f64,
    count: usize,
}

fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// `count` values from `from` to `to`, both included: evenly spaced, or evenly spaced in
/// the logarithm (`log`).
pub fn range(from: f64, to: f64, count: usize, log: bool) -> Result<Vec<f64>, String> {
    if !(from.is_finite() && to.is_finite()) {
        return Err(format!("from = {from} and to = {to} must be finite"));
    }
    if count == 0 {
        return Err("count must be at least 1".into());
    }
    if log && !(from > 0.0 && to > 0.0) {
        return Err(format!(
            "a log range needs from > 0 and to > 0 (from = {from}, to = {to})"
        ));
    }
    if count == 1 {
        return Ok(vec![from]);
    }
    let n = (count - 1) as f64;
    Ok((0..count)
        .map(|i| {
            if i == 0 {
                from
            } else if i == count - 1 {
                to
            } else {
                // Multiplied before divided, so that steps that are decimal come out
                // exact (0.3, not 0.30000000000000004); log ranges in base 10, so that
                // decades do (1, 10, 100).
                let i = i as f64;
                if log {
                    let (a, b) = (from.log10(), to.log10());
                    10f64.powf(a + (b - a) * i / n)
                } else {
                    from + (to - from) * i / n
                }
            }
        })
        .collect())
}

/// Sets `key` (dotted) in `table` to `value`, creating the tables on the way.
fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.trim().is_empty()) {
        return Err(format!("`{key}` is not a scenario key"));
    }
    let (last, path) = parts.split_last().expect("split yields one part");
    let mut cur = table;
    for (i, p) in path.iter().enumerate() {
        let entry = cur
            .entry((*p).to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = match entry {
            toml::Value::Table(t) => t,
            other => {
                return Err(format!(
                    "`{key}`: `{}` is a {}, not a table",
                    parts[..=i].join("."),
                    other.type_str()
                ));
            }
        };
    }
    cur.insert((*last).to_owned(), value);
    Ok(())
}

fn get_path<'t>(table: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let mut parts = key.split('.');
    let mut v = table.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

/// `[set]` semantics: a table merges key by key into a table, except a reference, which
/// is replaced whole; anything else replaces.
fn merge(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let is_reference = key.rsplit('.').next() == Some("reference");
    match value {
        toml::Value::Table(t)
            if !is_reference && matches!(get_path(table, key), Some(toml::Value::Table(_))) =>
        {
            for (k, v) in t {
                merge(table, &format!("{key}.{k}"), v)?;
            }
            Ok(())
        }
        v => set_path(table, key, v),
    }
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_more(0xcbf2_9ce4_8422_2325, bytes)
}

/// FNV-1a 64 of what `h` is the hash of, followed by `bytes`.
fn fnv1a64_more(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// What computes a sweep's points: the jointdf version and FNV-1a 64 of the `.fmu` files
/// of `ids` in `fmu_dir` (names and bytes). The journal's points of another build (a
/// rebuilt FMU, another jointdf) are not mixed with new ones.
pub fn build_id(fmu_dir: &Path, ids: &BTreeSet<&str>) -> Result<String, harness::Error> {
    let mut h = fnv1a64(b"");
    for id in ids {
        let path = fmu_dir.join(format!("{id}.fmu"));
        let bytes = std::fs::read(&path).map_err(|e| {
            if e.kind() == std::io::ErrorKind::NotFound {
                harness::Error::MissingFmu { path: path.clone() }
            } else {
                harness::Error::Io {
                    path: path.clone(),
                    message: e.to_string(),
                }
            }
        })?;
        h = fnv1a64_more(h, id.as_bytes());
        h = fnv1a64_more(h, &(bytes.len() as u64).to_le_bytes());
        h = fnv1a64_more(h, &bytes);
    }
    Ok(format!(
        "jointdf {} fmus {h:016x}",
        env!("CARGO_PKG_VERSION")
    ))
}

/// The FMUs the points use: Robot2R and their controllers.
fn fmu_ids(points: &[Point]) -> BTreeSet<&str> {
    let mut ids = BTreeSet::from(["Robot2R"]);
    for p in points {
        for j in &p.scenario.joints {
            ids.insert(j.controller.model_identifier());
        }
    }
    ids
}

/// A TOML scalar as a table cell: floats in Rust's shortest round-trip form.
fn cell_of(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => fmt_f64(*x),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn fmt_f64(x: f64) -> String {
    format!("{x:?}")
}

fn json_of(v: &toml::Value) -> serde_json::Value {
    match v {
        toml::Value::Float(x) => serde_json::Number::from_f64(*x)
            .map_or(serde_json::Value::Null, serde_json::Value::Number),
        toml::Value::Integer(i) => serde_json::Value::from(*i),
        toml::Value::Boolean(b) => serde_json::Value::Bool(*b),
        other => serde_json::Value::String(cell_of(other)),
    }
}

impl Sweep {
    /// Reads a sweep file; a scenario path in it is relative to its directory.
    pub fn from_file(path: &Path) -> Result<Sweep, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Sweep::from_toml(&text, path)
    }

    /// Parses a sweep; `path` names it in messages and anchors relative paths.
    pub fn from_toml(text: &str, path: &Path) -> Result<Sweep, String> {
        let file = path.display();
        let at = |offset: usize, m: String| format!("{file}:{}: {m}", line_of(text, offset));
        let raw: RawSweep = toml::from_str(text).map_err(|e| {
            let m = e.message().trim().replace('\n', " ");
            match e.span() {
                Some(s) if !(s.start == 0 && m.starts_with("missing field")) => at(s.start, m),
                _ => format!("{file}: {m}"),
            }
        })?;
        if let Some(f) = raw.format
            && f != FORMAT
        {
            return Err(format!(
                "{file}: format = {f}: this jointdf reads sweep format {FORMAT}"
            ));
        }
        let base_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let span = raw.scenario.span();
        let (mut scenario, scenario_dir) = match raw.scenario.into_inner() {
            toml::Value::String(p) => {
                let p = base_dir.join(p);
                let t = std::fs::read_to_string(&p).map_err(|e| {
                    at(
                        span.start,
                        format!("scenario: cannot read {}: {e}", p.display()),
                    )
                })?;
                let table: toml::Table = toml::from_str(&t).map_err(|e| {
                    format!("{}: {}", p.display(), e.message().trim().replace('\n', " "))
                })?;
                // A malformed scenario file is reported with its own lines.
                harness::Scenario::from_toml(&t, &p).map_err(|e| e.to_string())?;
                (table, p.parent().unwrap_or(Path::new("")).to_path_buf())
            }
            toml::Value::Table(t) => (t, base_dir.clone()),
            other => {
                return Err(at(
                    span.start,
                    format!(
                        "scenario: expected a path to a scenario file or a table, found {}",
                        other.type_str()
                    ),
                ));
            }
        };
        let scenario_fmu_dir = match scenario.remove("fmu_dir") {
            Some(toml::Value::String(d)) => Some(scenario_dir.join(d)),
            Some(other) => {
                return Err(format!(
                    "{file}: scenario fmu_dir: expected a string, found {}",
                    other.type_str()
                ));
            }
            None => None,
        };
        let joint = match *raw.joint.get_ref() {
            j @ (1 | 2) => j as usize,
            j => {
                return Err(at(
                    raw.joint.span().start,
                    format!("joint = {j}: the joint under test is 1 or 2"),
                ));
            }
        };
        if let Some(set) = raw.set {
            let line = line_of(text, set.span().start);
            for (k, v) in set.into_inner() {
                check_key(&k).map_err(|m| format!("{file}:{line}: [set] {m}"))?;
                merge(&mut scenario, &k, v).map_err(|m| format!("{file}:{line}: [set] {m}"))?;
            }
        }
        let mut axes = Vec::new();
        let mut seen = BTreeSet::new();
        for a in raw.axis {
            let start = a.span().start;
            let a = a.into_inner();
            let err = |m: String| at(start, format!("axis `{}`: {m}", a.key));
            check_key(&a.key).map_err(&err)?;
            if !seen.insert(a.key.clone()) {
                return Err(err("the key is swept twice".into()));
            }
            let values = match (a.values, a.linear, a.log) {
                (Some(v), None, None) => v,
                (None, Some(r), None) => range(r.from, r.to, r.count, false)
                    .map_err(&err)?
                    .into_iter()
                    .map(toml::Value::Float)
                    .collect(),
                (None, None, Some(r)) => range(r.from, r.to, r.count, true)
                    .map_err(&err)?
                    .into_iter()
                    .map(toml::Value::Float)
                    .collect(),
                _ => {
                    return Err(err(
                        "give exactly one of values = [...], linear = { from, to, count }, \
                         log = { from, to, count }"
                            .into(),
                    ));
                }
            };
            if values.is_empty() {
                return Err(err("no values".into()));
            }
            for v in &values {
                match v {
                    toml::Value::Float(x) if !x.is_finite() => {
                        return Err(err(format!("{x} is not a finite number")));
                    }
                    toml::Value::Float(_)
                    | toml::Value::Integer(_)
                    | toml::Value::Boolean(_)
                    | toml::Value::String(_) => {}
                    other => {
                        return Err(err(format!(
                            "values are numbers, booleans or strings, not {}",
                            other.type_str()
                        )));
                    }
                }
            }
            axes.push(Axis { key: a.key, values });
        }
        let mut n: usize = 1;
        for a in &axes {
            n = n
                .checked_mul(a.values.len())
                .filter(|&n| n <= MAX_POINTS)
                .ok_or_else(|| format!("{file}: more than {MAX_POINTS} points"))?;
        }
        let mut sweep = Sweep {
            path: path.to_path_buf(),
            description: raw.description,
            joint,
            predict: raw.predict.unwrap_or(true),
            scenario,
            scenario_fmu_dir,
            axes,
            resolved: String::new(),
            hash: String::new(),
        };
        sweep.resolved = sweep.resolve()?;
        sweep.hash = format!("{:016x}", fnv1a64(sweep.resolved.as_bytes()));
        Ok(sweep)
    }

    /// The self-contained form: scenario inline, axes as value lists, no fmu_dir.
    fn resolve(&self) -> Result<String, String> {
        let mut t = toml::Table::new();
        t.insert("format".into(), toml::Value::Integer(FORMAT));
        if let Some(d) = &self.description {
            t.insert("description".into(), toml::Value::String(d.clone()));
        }
        t.insert("joint".into(), toml::Value::Integer(self.joint as i64));
        t.insert("predict".into(), toml::Value::Boolean(self.predict));
        t.insert("scenario".into(), toml::Value::Table(self.scenario.clone()));
        let axes = self
            .axes
            .iter()
            .map(|a| {
                let mut at = toml::Table::new();
                at.insert("key".into(), toml::Value::String(a.key.clone()));
                at.insert("values".into(), toml::Value::Array(a.values.clone()));
                toml::Value::Table(at)
            })
            .collect();
        t.insert("axis".into(), toml::Value::Array(axes));
        toml::to_string(&t).map_err(|e| format!("cannot write the resolved sweep: {e}"))
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// The axis indices of point `k` (the last axis fastest).
    pub fn indices(&self, mut k: usize) -> Vec<usize> {
        let mut idx = vec![0; self.axes.len()];
        for (i, a) in self.axes.iter().enumerate().rev() {
            idx[i] = k % a.values.len();
            k /= a.values.len();
        }
        idx
    }

    /// The axis values of point `k`.
    pub fn values(&self, k: usize) -> Vec<&toml::Value> {
        self.indices(k)
            .into_iter()
            .zip(&self.axes)
            .map(|(i, a)| &a.values[i])
            .collect()
    }

    fn describe(&self, k: usize) -> String {
        let v: Vec<String> = self
            .axes
            .iter()
            .zip(self.values(k))
            .map(|(a, v)| format!("{} = {}", a.key, cell_of(v)))
            .collect();
        format!("point {k} ({})", v.join(", "))
    }

    /// The FMU directory: `--fmu-dir`, else the scenario's, else the default.
    pub fn fmu_dir(&self, arg: Option<&Path>) -> PathBuf {
        arg.map(Path::to_path_buf)
            .or_else(|| self.scenario_fmu_dir.clone())
            .unwrap_or_else(harness::default_fmu_dir)
    }

    /// Point `k`: its scenario, checked, and what its prediction needs.
    pub fn point(&self, k: usize) -> Result<Point, String> {
        let here = || format!("{}: {}", self.path.display(), self.describe(k));
        let mut table = self.scenario.clone();
        for (a, v) in self.axes.iter().zip(self.values(k)) {
            set_path(&mut table, &a.key, v.clone()).map_err(|m| format!("{}: {m}", here()))?;
        }
        let text = toml::to_string(&table).map_err(|e| format!("{}: {e}", here()))?;
        let mut scenario = Scenario::from_toml(&text, &self.path).map_err(|e| match e {
            Error::Scenario { message, .. } => format!("{}: {message}", here()),
            e => format!("{}: {e}", here()),
        })?;
        scenario.fmu_dir = None;
        scenario.origin = Some(Origin {
            file: self.path.clone(),
            lines: BTreeMap::new(),
        });
        let robot = robot_params(&scenario).map_err(|m| format!("{}: {m}", here()))?;
        let joint = &scenario.joints[self.joint - 1];
        let controller =
            controller_df(joint, self.joint).map_err(|m| format!("{}: {m}", here()))?;
        for (n, j) in scenario.joints.iter().enumerate() {
            if n + 1 != self.joint {
                controller_df(j, n + 1).map_err(|m| format!("{}: {m}", here()))?;
            }
        }
        let df = if !self.predict {
            None
        } else if !matches!(joint.reference, Reference::Constant { .. }) {
            Some(Err(format!(
                "no prediction: the DF predicts regulation, and joint{} follows a non-constant \
                 reference",
                self.joint
            )))
        } else {
            let mut p = robot;
            p.decoupled = true;
            Some(
                PlantDf::from_robot(&p, self.joint - 1)
                    .map(|plant| (plant, controller))
                    .map_err(|e| format!("no prediction: {e}")),
            )
        };
        Ok(Point {
            index: k,
            scenario,
            df,
        })
    }
}

/// The first segment of a key must be a scenario key.
fn check_key(key: &str) -> Result<(), String> {
    const TOP: [&str; 10] = [
        "description",
        "start_time",
        "stop_time",
        "step",
        "master",
        "loop",
        "robot",
        "joint1",
        "joint2",
        "fmu_dir",
    ];
    let first = key.split('.').next().unwrap_or("");
    if first == "fmu_dir" {
        return Err("fmu_dir is where the FMUs are, not a parameter: use --fmu-dir".into());
    }
    if TOP.contains(&first) {
        return Ok(());
    }
    let close = closest(first, &TOP);
    Err(format!(
        "`{key}` is not a scenario key (did you mean {}?)",
        close.join(", ")
    ))
}

fn closest<'a>(name: &str, candidates: &[&'a str]) -> Vec<&'a str> {
    let mut scored: Vec<(f64, &str)> = candidates
        .iter()
        .map(|c| {
            (
                strsim::jaro_winkler(&name.to_lowercase(), &c.to_lowercase()),
                *c,
            )
        })
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(b.1)));
    scored.into_iter().take(3).map(|(_, c)| c).collect()
}

/// Sets the parameters `values` on a fresh `M` through its variable table (the FMU's
/// names, types and declared ranges).
fn through_table<M: Model>(values: &BTreeMap<String, Value>, prefix: &str) -> Result<M, String> {
    let mut m = M::new();
    let vars: &[Variable<M>] = M::variables();
    let model = M::info().model_identifier;
    for (name, v) in values {
        let Some(var) = vars
            .iter()
            .find(|x| x.name == name && x.causality == Causality::Parameter)
        else {
            let names: Vec<&str> = vars
                .iter()
                .filter(|x| x.causality == Causality::Parameter)
                .map(|x| x.name)
                .collect();
            return Err(format!(
                "{prefix}.{name}: {model} has no parameter {name} (closest: {})",
                closest(name, &names).join(", ")
            ));
        };
        let x = match (&var.value, v) {
            (fmi2_export::Value::Real(_), Value::Real(x)) => *x,
            (fmi2_export::Value::Real(_), Value::Integer(i)) => *i as f64,
            (fmi2_export::Value::Integer(_), Value::Integer(i)) => *i as f64,
            (fmi2_export::Value::Boolean(_), Value::Boolean(b)) => f64::from(u8::from(*b)),
            (t, v) => {
                return Err(format!(
                    "{prefix}.{name} = {v}: {model}'s {name} is a {}",
                    t.type_name()
                ));
            }
        };
        if var.min.is_some_and(|lo| x < lo) || var.max.is_some_and(|hi| x > hi) {
            let lo = var.min.map_or_else(|| "-inf".to_owned(), |v| v.to_string());
            let hi = var.max.map_or_else(|| "inf".to_owned(), |v| v.to_string());
            return Err(format!(
                "{prefix}.{name} = {v} is outside {model}'s range [{lo}, {hi}]"
            ));
        }
        match (&var.value, v) {
            (fmi2_export::Value::Real(a), _) => {
                if let Some(set) = a.set {
                    set(&mut m, x);
                }
            }
            (fmi2_export::Value::Integer(a), Value::Integer(i)) => {
                let i = i32::try_from(*i)
                    .map_err(|_| format!("{prefix}.{name} = {i} does not fit an Integer"))?;
                if let Some(set) = a.set {
                    set(&mut m, i);
                }
            }
            (fmi2_export::Value::Boolean(a), Value::Boolean(b)) => {
                if let Some(set) = a.set {
                    set(&mut m, *b);
                }
            }
            _ => {}
        }
    }
    Ok(m)
}

/// The point's Robot2R parameters, as the FMU will have them, validated.
fn robot_params(scenario: &Scenario) -> Result<RobotParams, String> {
    let m: Robot2R = through_table(&scenario.robot, "robot")?;
    m.params.validate().map_err(|e| e.to_string())?;
    Ok(m.params)
}

/// A joint's controller, as its FMU will have it.
fn controller_df(joint: &harness::Joint, n: usize) -> Result<ControllerDf, String> {
    let prefix = format!("joint{n}.parameters");
    Ok(match joint.controller {
        ControllerKind::Vsc => {
            ControllerDf::Vsc(through_table::<Vsc>(&joint.parameters, &prefix)?.params)
        }
        ControllerKind::Pid => {
            ControllerDf::Pid(through_table::<PidFmu>(&joint.parameters, &prefix)?.params)
        }
    })
}

/// One point, ready to run.
pub struct Point {
    pub index: usize,
    pub scenario: Scenario,
    /// `None`: no prediction asked; `Some(Err)`: why there is none.
    pub df: Option<Result<(PlantDf, ControllerDf), String>>,
}

impl Point {
    /// Points with the same key share their prediction.
    fn prediction_key(&self) -> Option<String> {
        match &self.df {
            Some(Ok((p, c))) => Some(format!("{p:?}|{c:?}")),
            _ => None,
        }
    }
}

// ----------------------------------------------------------------------- results

/// One finished point: a line of the journal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// The sweep's hash.
    pub sweep: String,
    /// What computed it ([`build_id`]); `None` in journals written before it was recorded.
    #[serde(default)]
    pub build: Option<String>,
    pub point: usize,
    /// The axis values (for people; the table takes them from the definition).
    pub values: Vec<serde_json::Value>,
    /// `converged`, `limit_cycle`, `diverging`, `irregular`, or `failed` (an FMU error).
    pub class: String,
    pub amplitude: Option<f64>,
    pub frequency: Option<f64>,
    pub offset: Option<f64>,
    pub period_spread: Option<f64>,
    pub predicted_class: Option<String>,
    pub predicted_amplitude: Option<f64>,
    pub predicted_frequency: Option<f64>,
    pub predicted_cycles: Option<usize>,
    pub prediction_error: Option<String>,
    /// Why the co-simulation failed.
    pub error: Option<String>,
    /// Wall time of the point [s] (not in the table).
    pub seconds: f64,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn compute(
    sweep: &Sweep,
    build: &str,
    fmus: &Fmus,
    point: &Point,
    prediction: Option<&Result<Vec<Prediction>, String>>,
) -> Entry {
    let t0 = Instant::now();
    let mut e = Entry {
        sweep: sweep.hash.clone(),
        build: Some(build.to_owned()),
        point: point.index,
        values: sweep.values(point.index).into_iter().map(json_of).collect(),
        class: String::new(),
        amplitude: None,
        frequency: None,
        offset: None,
        period_spread: None,
        predicted_class: None,
        predicted_amplitude: None,
        predicted_frequency: None,
        predicted_cycles: None,
        prediction_error: None,
        error: None,
        seconds: 0.0,
    };
    match harness::run_with(fmus, &point.scenario, &RunOptions::default()) {
        Ok(run) => {
            let series = &run.joints[sweep.joint - 1];
            let b = classify::classify(
                &series.e,
                point.scenario.step,
                &classify::Settings::default(),
            );
            e.class = b.class.as_str().to_owned();
            e.amplitude = finite(b.amplitude);
            e.frequency = finite(b.frequency);
            e.offset = finite(b.offset);
            e.period_spread = finite(b.period_spread);
        }
        Err(err) => {
            e.class = "failed".into();
            e.error = Some(err.to_string().replace('\n', " "));
        }
    }
    match (&point.df, prediction) {
        (Some(Err(why)), _) => e.prediction_error = Some(why.clone()),
        (Some(Ok(_)), Some(Ok(p))) => {
            let stable: Vec<&Prediction> = p.iter().filter(|p| p.stable).collect();
            let smallest = stable
                .iter()
                .min_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
            e.predicted_class = Some(
                if stable.is_empty() {
                    "converged"
                } else {
                    "limit_cycle"
                }
                .into(),
            );
            e.predicted_amplitude = smallest.and_then(|p| finite(p.amplitude));
            e.predicted_frequency = smallest.and_then(|p| finite(p.frequency));
            e.predicted_cycles = Some(stable.len());
        }
        (Some(Ok(_)), Some(Err(why))) => e.prediction_error = Some(why.replace('\n', " ")),
        _ => {}
    }
    e.seconds = t0.elapsed().as_secs_f64();
    e
}

/// Runs `points` in parallel (the current rayon pool), one prediction per group of
/// points sharing plant and controller; `done` gets every entry as soon as it is ready.
fn run_points(
    sweep: &Sweep,
    build: &str,
    fmus: &Fmus,
    points: Vec<Point>,
    done: &(dyn Fn(Entry) -> Result<(), String> + Sync),
) -> Result<(), String> {
    let mut groups: BTreeMap<Option<String>, Vec<Point>> = BTreeMap::new();
    for p in points {
        groups.entry(p.prediction_key()).or_default().push(p);
    }
    let failed: Mutex<Option<String>> = Mutex::new(None);
    let stop = AtomicBool::new(false);
    groups.into_par_iter().for_each(|(key, points)| {
        if stop.load(Ordering::Relaxed) {
            return;
        }
        let prediction = key.and_then(|_| match &points[0].df {
            Some(Ok((plant, controller))) => {
                Some(crate::cli::study::predict_plant(plant, controller, false))
            }
            _ => None,
        });
        points.par_iter().for_each(|p| {
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let entry = compute(sweep, build, fmus, p, prediction.as_ref());
            if let Err(m) = done(entry) {
                stop.store(true, Ordering::Relaxed);
                failed
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .get_or_insert(m);
            }
        });
    });
    match failed.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(m) => Err(m),
        None => Ok(()),
    }
}

// ----------------------------------------------------------------------- journal

/// `DIR/sweep.jsonl`.
pub struct Journal {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

/// Reads the journal at `path`: the finished points of sweep `hash`. A torn last line is
/// ignored (and cut off when `repair`).
pub fn read_journal(
    path: &Path,
    sweep: &Sweep,
    build: &str,
    repair: bool,
) -> Result<BTreeMap<usize, Entry>, String> {
    let mut out = BTreeMap::new();
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if complete < bytes.len() && repair {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| format!("cannot repair {}: {e}", path.display()))?;
        f.set_len(complete as u64)
            .map_err(|e| format!("cannot repair {}: {e}", path.display()))?;
    }
    let text = String::from_utf8_lossy(&bytes[..complete]);
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let e: Entry = serde_json::from_str(line).map_err(|e| {
            format!(
                "{}:{}: not a sweep journal entry ({e}); --restart discards the journal",
                path.display(),
                i + 1
            )
        })?;
        if e.sweep != sweep.hash {
            return Err(format!(
                "{} holds points of another sweep (hash {}; this sweep is {}): use another \
                 --out, or --restart to discard them",
                path.display(),
                e.sweep,
                sweep.hash
            ));
        }
        if e.build.as_deref() != Some(build) {
            return Err(format!(
                "{}:{}: point {} was computed by another build ({}; now {build}): the FMUs \
                 were rebuilt or jointdf changed since; --restart recomputes every point",
                path.display(),
                i + 1,
                e.point,
                e.build.as_deref().unwrap_or("not recorded"),
            ));
        }
        if e.point >= sweep.len() {
            return Err(format!(
                "{}:{}: point {} is past the sweep's {} points",
                path.display(),
                i + 1,
                e.point,
                sweep.len()
            ));
        }
        out.entry(e.point).or_insert(e);
    }
    Ok(out)
}

impl Journal {
    /// Opens the journal for appending, locked against other `jointdf sweep` processes
    /// (an advisory lock, released when the journal is dropped or the process ends).
    fn open(path: &Path) -> Result<Journal, String> {
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| format!("cannot open {}: {e}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(format!(
                    "{} is in use by another jointdf sweep: wait for it, or give this one \
                     another --out",
                    path.display()
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(format!("cannot lock {}: {e}", path.display()));
            }
        }
        Ok(Journal {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// Empties the journal and deletes the table and heat maps made from it.
    fn clear(&self) -> Result<(), String> {
        let f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.set_len(0)
            .map_err(|e| format!("cannot empty {}: {e}", self.path.display()))?;
        let dir = self.path.parent().unwrap_or(Path::new("."));
        for name in ["sweep.csv", "heatmap.svg", "heatmap-df.svg"] {
            match std::fs::remove_file(dir.join(name)) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(format!("cannot remove {}: {e}", dir.join(name).display())),
            }
        }
        Ok(())
    }

    /// Appends one entry, in one write.
    fn append(&self, e: &Entry) -> Result<(), String> {
        let mut line = serde_json::to_string(e).map_err(|e| e.to_string())?;
        line.push('\n');
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(line.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }
}

// ------------------------------------------------------------------------ output

const COLUMNS: [&str; 11] = [
    "class",
    "amplitude",
    "frequency",
    "offset",
    "period_spread",
    "predicted_class",
    "predicted_amplitude",
    "predicted_frequency",
    "predicted_cycles",
    "prediction_error",
    "error",
];

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// The table: a header, then one row per point in point order.
pub fn csv(sweep: &Sweep, entries: &BTreeMap<usize, Entry>) -> String {
    let mut out = String::new();
    let mut header = vec!["point".to_owned()];
    header.extend(sweep.axes.iter().map(|a| csv_field(&a.key)));
    header.extend(COLUMNS.iter().map(|c| (*c).to_owned()));
    out.push_str(&header.join(","));
    out.push('\n');
    let num = |x: Option<f64>| x.map_or_else(String::new, fmt_f64);
    let text = |x: &Option<String>| x.as_deref().map_or_else(String::new, csv_field);
    for (k, e) in entries {
        let mut row = vec![k.to_string()];
        row.extend(sweep.values(*k).into_iter().map(|v| csv_field(&cell_of(v))));
        row.extend([
            csv_field(&e.class),
            num(e.amplitude),
            num(e.frequency),
            num(e.offset),
            num(e.period_spread),
            text(&e.predicted_class),
            num(e.predicted_amplitude),
            num(e.predicted_frequency),
            e.predicted_cycles
                .map_or_else(String::new, |c| c.to_string()),
            text(&e.prediction_error),
            text(&e.error),
        ]);
        let _ = writeln!(out, "{}", row.join(","));
    }
    out
}

const CATEGORIES: [&str; 5] = [
    "converged",
    "limit_cycle",
    "diverging",
    "irregular",
    "failed",
];

fn category(c: Option<&str>) -> usize {
    c.and_then(|c| CATEGORIES.iter().position(|k| *k == c))
        .unwrap_or(CATEGORIES.len())
}

/// The heat maps of a 2-D sweep: co-simulation classes and, when there are predictions,
/// predicted classes. x is the first axis, y the second.
fn heat_maps(
    sweep: &Sweep,
    entries: &BTreeMap<usize, Entry>,
) -> Result<Vec<(&'static str, String)>, String> {
    if sweep.axes.len() != 2 {
        return Ok(Vec::new());
    }
    let (ax, ay) = (&sweep.axes[0], &sweep.axes[1]);
    let coord = |a: &Axis| -> Vec<f64> {
        let nums: Option<Vec<f64>> = a
            .values
            .iter()
            .map(|v| match v {
                toml::Value::Float(x) => Some(*x),
                toml::Value::Integer(i) => Some(*i as f64),
                _ => None,
            })
            .collect();
        nums.unwrap_or_else(|| (0..a.values.len()).map(|i| i as f64).collect())
    };
    let (nx, ny) = (ax.values.len(), ay.values.len());
    let cells = |f: &dyn Fn(&Entry) -> Option<&str>| -> Vec<usize> {
        let mut c = vec![CATEGORIES.len(); nx * ny];
        for (k, e) in entries {
            let (ix, iy) = (k / ny, k % ny);
            c[iy * nx + ix] = category(f(e));
        }
        c
    };
    let name = sweep.description.clone().unwrap_or_else(|| {
        sweep
            .path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
    });
    // The DF predicts two classes; a point without a prediction stays white.
    let map = |what: &str, cells: Vec<usize>, n: usize| -> Result<String, String> {
        let h = charts::HeatMap {
            title: format!("{name}: {what}, joint {}", sweep.joint),
            x_label: ax.key.clone(),
            y_label: ay.key.clone(),
            xs: coord(ax),
            ys: coord(ay),
            cells: cells
                .into_iter()
                .map(|c| if c < n { c } else { CATEGORIES.len() })
                .collect(),
            categories: [
                "converged",
                "limit cycle",
                "diverging",
                "irregular",
                "failed",
            ][..n]
                .iter()
                .map(|c| (*c).to_owned())
                .collect(),
            colors: Some(
                [
                    (120, 190, 120),
                    (230, 160, 60),
                    (210, 70, 70),
                    (150, 120, 200),
                    (90, 90, 90),
                ][..n]
                    .to_vec(),
            ),
        };
        charts::heat_map(&h).map_err(|e| e.to_string())
    };
    let mut out = vec![(
        "heatmap.svg",
        map("co-simulation", cells(&|e| Some(e.class.as_str())), 5)?,
    )];
    if entries.values().any(|e| e.predicted_class.is_some()) {
        out.push((
            "heatmap-df.svg",
            map("DF prediction", cells(&|e| e.predicted_class.as_deref()), 2)?,
        ));
    }
    Ok(out)
}

/// Writes `text` to `path` through a temporary file and a rename.
fn write_atomic(path: &Path, text: &str) -> Result<(), Failure> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| Failure::run(format!("cannot write {}: {e}", path.display())))
}

// ----------------------------------------------------------------------- command

fn pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, Failure> {
    let n = match jobs {
        Some(0) => return Err(Failure::usage("--jobs must be at least 1")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| Failure::run(format!("cannot start {n} threads: {e}")))
}

/// Builds points `ks`, in parallel; the first bad one fails.
fn build_points(sweep: &Sweep, ks: &[usize]) -> Result<Vec<Point>, Failure> {
    // Collected in order, so that the reported bad point is the first one.
    let built: Vec<Result<Point, String>> = ks.par_iter().map(|&k| sweep.point(k)).collect();
    built
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::usage)
}

/// Loads the FMUs the points need, so that a missing one fails before anything runs.
fn load_fmus(fmu_dir: &Path, points: &[Point]) -> Result<Fmus, Failure> {
    let fmus = Fmus::new(fmu_dir);
    // in parallel; a missing one is reported in this (sorted) order, as before
    let ids: Vec<&str> = fmu_ids(points).into_iter().collect();
    fmus.preload(&ids).map_err(Failure::run)?;
    Ok(fmus)
}

#[derive(Serialize)]
struct PlanAxis<'a> {
    key: &'a str,
    values: Vec<serde_json::Value>,
}

#[derive(Serialize)]
struct Plan<'a> {
    sweep: &'a str,
    /// What computes the points ([`build_id`]): the entries of the workers must carry it.
    build: &'a str,
    points: usize,
    joint: usize,
    axes: Vec<PlanAxis<'a>>,
    fmu_dir: PathBuf,
    out: PathBuf,
    journal: PathBuf,
    done: Vec<usize>,
    /// Points that share a prediction (in point order; points with none: one group).
    groups: Vec<Vec<usize>>,
    resolved: &'a str,
}

#[derive(Serialize)]
struct Summary<'a> {
    sweep: &'a str,
    points: usize,
    from_journal: usize,
    computed: usize,
    failed: usize,
    jobs: usize,
    seconds: f64,
    points_per_second: f64,
    csv: PathBuf,
    heat_maps: Vec<PathBuf>,
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

pub fn run(args: Args) -> Result<(), Failure> {
    let t0 = Instant::now();
    let sweep = Sweep::from_file(&args.sweep).map_err(|m| {
        if m.starts_with("cannot read") {
            Failure::run(m)
        } else {
            Failure::usage(m)
        }
    })?;
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .sweep
            .file_stem()
            .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from("out").join(format!("sweep-{stem}"))
    });
    let journal_path = out.join("sweep.jsonl");
    let fmu_dir = sweep.fmu_dir(args.fmu_dir.as_deref());
    let pool = pool(args.jobs)?;
    let jobs = pool.current_num_threads();
    harness::fmulog::install();

    if !args.point.is_empty() {
        return pool.install(|| run_single(&sweep, &fmu_dir, &args));
    }
    if args.restart && args.plan && journal_path.exists() {
        // not while another sweep writes it
        Journal::open(&journal_path)
            .and_then(|j| j.clear())
            .map_err(Failure::run)?;
    }
    let all: Vec<usize> = (0..sweep.len()).collect();
    let points = pool.install(|| build_points(&sweep, &all))?;
    let build = build_id(&fmu_dir, &fmu_ids(&points)).map_err(Failure::run)?;
    if args.plan {
        let done = read_journal(&journal_path, &sweep, &build, false).map_err(Failure::usage)?;
        let mut groups: BTreeMap<Option<String>, Vec<usize>> = BTreeMap::new();
        for p in &points {
            groups.entry(p.prediction_key()).or_default().push(p.index);
        }
        let mut groups: Vec<Vec<usize>> = groups.into_values().collect();
        groups.sort();
        let plan = Plan {
            sweep: &sweep.hash,
            build: &build,
            points: sweep.len(),
            joint: sweep.joint,
            axes: sweep
                .axes
                .iter()
                .map(|a| PlanAxis {
                    key: &a.key,
                    values: a.values.iter().map(json_of).collect(),
                })
                .collect(),
            fmu_dir: absolute(&fmu_dir),
            out: absolute(&out),
            journal: absolute(&journal_path),
            done: done.keys().copied().collect(),
            groups,
            resolved: &sweep.resolved,
        };
        if args.json {
            let s = serde_json::to_string(&plan).map_err(|e| Failure::run(e.to_string()))?;
            println!("{s}");
        } else {
            println!(
                "{}: sweep {}, {} points over {}; {} done in {}, {} to compute",
                args.sweep.display(),
                sweep.hash,
                sweep.len(),
                sweep
                    .axes
                    .iter()
                    .map(|a| format!("{} ({} values)", a.key, a.values.len()))
                    .collect::<Vec<_>>()
                    .join(" x "),
                plan.done.len(),
                journal_path.display(),
                sweep.len() - plan.done.len()
            );
        }
        return Ok(());
    }

    std::fs::create_dir_all(&out)
        .map_err(|e| Failure::run(format!("cannot create {}: {e}", out.display())))?;
    // one process at a time per journal: held until the sweep's table is written
    let journal = Journal::open(&journal_path).map_err(Failure::run)?;
    if args.restart {
        journal.clear().map_err(Failure::run)?;
    }
    let before = read_journal(&journal_path, &sweep, &build, true).map_err(Failure::usage)?;
    let missing: Vec<Point> = points
        .into_iter()
        .filter(|p| !before.contains_key(&p.index))
        .collect();
    let from_journal = before.len();
    let computed = AtomicUsize::new(0);
    let t_compute = Instant::now();
    if !missing.is_empty() {
        let points = missing;
        let fmus = load_fmus(&fmu_dir, &points)?;
        let bar = crate::cli::study::progress(sweep.len(), "points");
        bar.set_position(from_journal as u64);
        let done = |e: Entry| -> Result<(), String> {
            journal.append(&e)?;
            computed.fetch_add(1, Ordering::Relaxed);
            bar.inc(1);
            Ok(())
        };
        pool.install(|| run_points(&sweep, &build, &fmus, points, &done))
            .map_err(Failure::run)?;
        bar.finish_and_clear();
    }
    let compute_seconds = t_compute.elapsed().as_secs_f64();
    let computed = computed.into_inner();
    let entries = read_journal(&journal_path, &sweep, &build, false).map_err(Failure::run)?;
    if entries.len() != sweep.len() {
        return Err(Failure::run(format!(
            "{} has {} of {} points after the run",
            journal_path.display(),
            entries.len(),
            sweep.len()
        )));
    }
    let csv_path = out.join("sweep.csv");
    write_atomic(&csv_path, &csv(&sweep, &entries))?;
    let mut maps = Vec::new();
    for (name, svg) in heat_maps(&sweep, &entries).map_err(Failure::run)? {
        let p = out.join(name);
        write_atomic(&p, &svg)?;
        maps.push(p);
    }
    let failed = entries.values().filter(|e| e.class == "failed").count();
    let summary = Summary {
        sweep: &sweep.hash,
        points: sweep.len(),
        from_journal,
        computed,
        failed,
        jobs,
        seconds: t0.elapsed().as_secs_f64(),
        points_per_second: if computed > 0 {
            computed as f64 / compute_seconds
        } else {
            0.0
        },
        csv: csv_path.clone(),
        heat_maps: maps,
    };
    if args.json {
        let s = serde_json::to_string(&summary).map_err(|e| Failure::run(e.to_string()))?;
        println!("{s}");
    }
    eprintln!(
        "jointdf sweep: {} points ({} from the journal, {} computed on {} threads{}) in {:.1} s; \
         wrote {}",
        summary.points,
        from_journal,
        computed,
        jobs,
        if failed > 0 {
            format!(", {failed} failed")
        } else {
            String::new()
        },
        summary.seconds,
        csv_path.display()
    );
    Ok(())
}

/// `--point K...`: those points only, printed, nothing written.
fn run_single(sweep: &Sweep, fmu_dir: &Path, args: &Args) -> Result<(), Failure> {
    let n = sweep.len();
    if let Some(k) = args.point.iter().find(|&&k| k >= n) {
        return Err(Failure::usage(format!(
            "--point {k}: the sweep has {n} points (0..{})",
            n - 1
        )));
    }
    let points = build_points(sweep, &args.point)?;
    let fmus = load_fmus(fmu_dir, &points)?;
    let results: Mutex<BTreeMap<usize, Entry>> = Mutex::new(BTreeMap::new());
    let done = |e: Entry| -> Result<(), String> {
        results
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(e.point, e);
        Ok(())
    };
    let build = build_id(fmu_dir, &fmu_ids(&points)).map_err(Failure::run)?;
    run_points(sweep, &build, &fmus, points, &done).map_err(Failure::run)?;
    let results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    let mut stdout = std::io::stdout().lock();
    let mut printed = BTreeSet::new();
    for k in &args.point {
        if !printed.insert(*k) {
            continue;
        }
        let e = &results[k];
        let line = if args.json {
            serde_json::to_string(e).map_err(|e| Failure::run(e.to_string()))?
        } else {
            let num = |x: Option<f64>| x.map_or_else(|| "-".to_owned(), |v| format!("{v:.6e}"));
            format!(
                "{}: {} (amplitude {}, frequency {}); predicted {} (amplitude {}, frequency {}){}",
                sweep.describe(*k),
                e.class,
                num(e.amplitude),
                num(e.frequency),
                e.predicted_class.as_deref().unwrap_or("-"),
                num(e.predicted_amplitude),
                num(e.predicted_frequency),
                e.error
                    .as_deref()
                    .or(e.prediction_error.as_deref())
                    .map_or_else(String::new, |m| format!("; {m}"))
            )
        };
        writeln!(stdout, "{line}").map_err(|e| Failure::run(format!("stdout: {e}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SWEEP: &str = r#"
joint = 2
[scenario]
stop_time = 1.0
step = 1e-3
[scenario.robot]
decoupled = true
model2 = 3
q2_0 = 0.3
[scenario.joint1]
controller = "VSC"
[scenario.joint2]
controller = "VSC"
parameters = { order = 2 }
[set]
stop_time = 2.0
robot.Bm2 = 80.0
[[axis]]
key = "joint2.parameters.K"
log = { from = 1.0, to = 100.0, count = 3 }
[[axis]]
key = "robot.Km2"
linear = { from = 1e4, to = 3e4, count = 2 }
"#;

    #[test]
    fn ranges_include_both_ends() {
        assert_eq!(range(1.0, 100.0, 3, true).unwrap(), vec![1.0, 10.0, 100.0]);
        assert_eq!(
            range(0.0, 1.0, 5, false).unwrap(),
            vec![0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert_eq!(range(2.0, 3.0, 1, false).unwrap(), vec![2.0]);
        let tenths = range(0.0, 1.0, 11, false).unwrap();
        assert_eq!(tenths[3], 0.3);
        assert_eq!(tenths[7], 0.7);
        assert_eq!(
            range(1.0, 1000.0, 4, true).unwrap(),
            vec![1.0, 10.0, 100.0, 1000.0]
        );
        assert!(range(0.0, 1.0, 3, true).is_err());
        assert!(range(0.0, 1.0, 0, false).is_err());
    }

    #[test]
    fn points_are_row_major_and_the_set_table_merges() {
        let s = Sweep::from_toml(SWEEP, Path::new("x.toml")).unwrap();
        assert_eq!(s.len(), 6);
        assert_eq!(s.indices(0), vec![0, 0]);
        assert_eq!(s.indices(1), vec![0, 1]);
        assert_eq!(s.indices(5), vec![2, 1]);
        let p = s.point(3).unwrap();
        assert_eq!(p.scenario.stop_time, 2.0);
        assert_eq!(p.scenario.robot["Bm2"], Value::Real(80.0));
        assert_eq!(p.scenario.robot["Km2"], Value::Real(3e4));
        assert_eq!(p.scenario.robot["decoupled"], Value::Boolean(true));
        assert_eq!(p.scenario.joints[1].parameters["K"], Value::Real(10.0));
        match &p.df {
            Some(Ok((PlantDf::Flexible { .. }, ControllerDf::Vsc(v)))) => {
                assert_eq!(v.k, 10.0);
            }
            _ => panic!("expected a flexible plant under a VSC"),
        }
    }

    #[test]
    fn the_resolved_sweep_has_the_same_hash() {
        let s = Sweep::from_toml(SWEEP, Path::new("x.toml")).unwrap();
        let r = Sweep::from_toml(&s.resolved, Path::new("elsewhere/y.toml")).unwrap();
        assert_eq!(s.hash, r.hash);
        assert_eq!(s.resolved, r.resolved);
        let other = SWEEP.replace("count = 2", "count = 3");
        let o = Sweep::from_toml(&other, Path::new("x.toml")).unwrap();
        assert_ne!(s.hash, o.hash);
    }

    #[test]
    fn bad_points_and_keys_are_reported_with_names() {
        let bad = SWEEP.replace("robot.Km2", "robot.Km3");
        let s = Sweep::from_toml(&bad, Path::new("x.toml")).unwrap();
        let m = s.point(0).err().unwrap();
        assert!(m.contains("Robot2R has no parameter Km3"), "{m}");
        assert!(m.contains("Km2"), "{m}");
        let bad = SWEEP.replace("key = \"robot.Km2\"", "key = \"robt.Km2\"");
        let m = Sweep::from_toml(&bad, Path::new("x.toml")).unwrap_err();
        assert!(m.starts_with("x.toml:21:") && m.contains("robot"), "{m}");
        let bad = SWEEP.replace("from = 1e4", "from = -1e4");
        let s = Sweep::from_toml(&bad, Path::new("x.toml")).unwrap();
        let m = s.point(0).err().unwrap();
        assert!(m.contains("point 0") && m.contains("Km2"), "{m}");
        let bad = SWEEP.replace("log = {", "values = [1.0]\nlog = {");
        assert!(Sweep::from_toml(&bad, Path::new("x.toml")).is_err());
    }

    #[test]
    fn journal_floats_read_back_exactly() {
        // The table is written from the journal: its numbers must parse back to the
        // same f64s (serde_json's float_roundtrip).
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if !v.is_finite() {
                continue;
            }
            let back: f64 = serde_json::from_str(&serde_json::to_string(&v).unwrap()).unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e}");
        }
    }

    #[test]
    fn csv_quotes_and_formats() {
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(fmt_f64(1e-5), "1e-5");
        assert_eq!(fmt_f64(100.0), "100.0");
    }
}
