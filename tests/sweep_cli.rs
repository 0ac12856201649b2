//! `jointdf sweep` end to end (the real FMUs must be built): the table's columns and
//! order, predictions, `--plan`/`--point` (what the Dask route runs) agreeing with a full
//! run, a failing point recorded without stopping the sweep, and the errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::fmu_dir;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("jointdf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn jointdf(args: &[&str], extra: &[&Path]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_jointdf"));
    c.arg("sweep")
        .args(extra)
        .args(args)
        .arg("--fmu-dir")
        .arg(fmu_dir());
    c.output().expect("run jointdf")
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// 2 x 2 points, short runs, an example scenario file as the base.
fn small(dir: &Path) -> PathBuf {
    let scenario =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/flexible_som_vsc.toml");
    let text = format!(
        r#"
scenario = "{}"
joint = 2
[set]
stop_time = 2.0
"robot.decoupled" = true
"robot.q2_0" = 0.05
"joint2.reference" = {{ type = "constant", value = 0.0 }}
[[axis]]
key = "joint2.parameters.K"
values = [1.0, 50.0]
[[axis]]
key = "joint2.parameters.omega_n"
log = {{ from = 2.0, to = 200.0, count = 2 }}
"#,
        scenario.display()
    );
    let f = dir.join("small.toml");
    std::fs::write(&f, text).unwrap();
    f
}

#[test]
fn table_plan_and_single_points_agree() {
    let dir = tmp("sweep-cli");
    let f = small(&dir);
    let out = dir.join("out");
    ok(&jointdf(&["--jobs", "2"], &[&f, Path::new("--out"), &out]));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(
        rows[0],
        "point,joint2.parameters.K,joint2.parameters.omega_n,class,amplitude,frequency,offset,\
         period_spread,predicted_class,predicted_amplitude,predicted_frequency,predicted_cycles,\
         prediction_error,error"
    );
    assert_eq!(rows.len(), 5);
    // Row-major, the last axis fastest.
    assert!(rows[1].starts_with("0,1.0,2.0,"), "{}", rows[1]);
    assert!(rows[2].starts_with("1,1.0,200.0,"), "{}", rows[2]);
    assert!(rows[3].starts_with("2,50.0,2.0,"), "{}", rows[3]);
    // Large K and omega_n: the flexible joint's chattering limit cycle, predicted too.
    let last: Vec<&str> = rows[4].split(',').collect();
    assert_eq!(last[3], "limit_cycle", "{}", rows[4]);
    assert_eq!(last[8], "limit_cycle", "{}", rows[4]);
    let (sim_w, df_w): (f64, f64) = (last[5].parse().unwrap(), last[10].parse().unwrap());
    assert!((sim_w / df_w - 1.0).abs() < 0.25, "{sim_w} vs {df_w}");
    assert!(out.join("heatmap.svg").exists() && out.join("heatmap-df.svg").exists());

    // The plan, and the resolved sweep it carries: same hash, same points.
    let plan: serde_json::Value = serde_json::from_str(&ok(&jointdf(
        &["--plan", "--json"],
        &[&f, Path::new("--out"), &out],
    )))
    .unwrap();
    assert_eq!(plan["points"], 4);
    assert_eq!(plan["done"].as_array().unwrap().len(), 4);
    let resolved = dir.join("elsewhere.toml");
    std::fs::write(&resolved, plan["resolved"].as_str().unwrap()).unwrap();
    let line = ok(&jointdf(&["--point", "3", "--json"], &[&resolved]));
    let single: serde_json::Value = serde_json::from_str(line.trim()).unwrap();
    assert_eq!(single["sweep"], plan["sweep"]);
    let journal = std::fs::read_to_string(out.join("sweep.jsonl")).unwrap();
    let mut full: serde_json::Value = journal
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .find(|e| e["point"] == 3)
        .unwrap();
    let mut single = single;
    full["seconds"] = 0.into();
    single["seconds"] = 0.into();
    assert_eq!(full, single, "--point differs from the full run");

    // The human form of --point.
    let text = ok(&jointdf(&["--point", "0"], &[&f]));
    assert!(
        text.starts_with("point 0 (joint2.parameters.K = 1.0"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn failing_points_and_missing_predictions_are_rows_too() {
    let dir = tmp("sweep-fail");
    let f = dir.join("fail.toml");
    // max_steps = 1: the Robot2R's internal solver gives up at once (a discarded step);
    // a sinusoidal reference: the regulation DF does not apply.
    std::fs::write(
        &f,
        r#"
joint = 2
[scenario]
stop_time = 0.5
step = 1e-3
robot = { decoupled = true, model2 = 3 }
joint1 = { controller = "VSC" }
joint2 = { controller = "PID", reference = { type = "sinusoid", amplitude = 0.1, frequency = 2.0 } }
[[axis]]
key = "robot.max_steps"
values = [1, 100000]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    ok(&jointdf(&[], &[&f, Path::new("--out"), &out]));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[1].starts_with("0,1,failed,"), "{}", rows[1]);
    assert!(rows[1].contains("Robot2R"), "{}", rows[1]);
    assert!(!rows[2].contains("failed"), "{}", rows[2]);
    assert!(rows[2].contains("non-constant"), "{}", rows[2]);
    assert!(
        !out.join("heatmap.svg").exists(),
        "a heat map of a 1-D sweep"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_name_the_problem() {
    let dir = tmp("sweep-errors");
    let f = small(&dir);
    let text = std::fs::read_to_string(&f).unwrap();
    // A misspelt parameter: usage error, the closest names, nothing run.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text.replace("parameters.omega_n", "parameters.omega")).unwrap();
    let o = jointdf(&[], &[&bad, Path::new("--out"), &dir.join("bad")]);
    assert_eq!(o.status.code(), Some(2));
    let m = stderr(&o);
    assert!(
        m.contains("VSC: omega = 2: no such parameter") && m.contains("omega_n"),
        "{m}"
    );
    assert!(!dir.join("bad/sweep.jsonl").exists());
    // Out of a declared range.
    std::fs::write(
        &bad,
        text.replace("values = [1.0, 50.0]", "values = [1.0, -50.0]"),
    )
    .unwrap();
    let m = stderr(&jointdf(&[], &[&bad]));
    assert!(
        m.contains("point 2") && m.contains("VSC: K = -50: outside the declared range"),
        "{m}"
    );
    // An unknown key of the sweep file, with its line.
    std::fs::write(&bad, text.replace("joint = 2", "joint = 2\njoints = 1")).unwrap();
    let m = stderr(&jointdf(&[], &[&bad]));
    assert!(m.contains("bad.toml:4:") && m.contains("joints"), "{m}");
    // A journal of another sweep is refused; --restart discards it.
    let out = dir.join("out");
    ok(&jointdf(&[], &[&f, Path::new("--out"), &out]));
    let other = dir.join("other.toml");
    std::fs::write(&other, text.replace("stop_time = 2.0", "stop_time = 1.0")).unwrap();
    let o = jointdf(&[], &[&other, Path::new("--out"), &out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another sweep"), "{}", stderr(&o));
    ok(&jointdf(
        &["--restart"],
        &[&other, Path::new("--out"), &out],
    ));
    // --point past the end.
    let o = jointdf(&["--point", "4"], &[&f]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("4 points"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `jointdf sweep SWEEP --plan --json --out OUT` with the FMUs of `fmus`.
fn plan_from(fmus: &Path, sweep: &Path, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jointdf"))
        .args(["sweep", "--plan", "--json", "--fmu-dir"])
        .arg(fmus)
        .arg(sweep)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// The journal records what computed each point: a point of another build (an FMU
/// rebuilt, another jointdf) is not mixed with new ones; `--restart` recomputes; the
/// plan carries the build, and `--point` entries have it.
#[test]
fn a_journal_of_another_build_is_refused() {
    let dir = tmp("sweep-build");
    let f = small(&dir);
    let out = dir.join("out");
    ok(&jointdf(&[], &[&f, Path::new("--out"), &out]));
    let journal = out.join("sweep.jsonl");
    let text = std::fs::read_to_string(&journal).unwrap();
    let first: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    let build = first["build"].as_str().unwrap().to_owned();
    assert!(
        build.starts_with("jointdf ") && build.contains(" fmus "),
        "{build}"
    );
    let plan: serde_json::Value = serde_json::from_str(&ok(&jointdf(
        &["--plan", "--json"],
        &[&f, Path::new("--out"), &out],
    )))
    .unwrap();
    assert_eq!(plan["build"], build.as_str());
    let single: serde_json::Value =
        serde_json::from_str(ok(&jointdf(&["--point", "1", "--json"], &[&f])).trim()).unwrap();
    assert_eq!(single["build"], build.as_str());

    // the same FMUs copied elsewhere: the same build (bytes, not paths)
    let copy = dir.join("fmus");
    std::fs::create_dir_all(&copy).unwrap();
    for m in ["Robot2R", "VSC"] {
        std::fs::copy(
            fmu_dir().join(format!("{m}.fmu")),
            copy.join(format!("{m}.fmu")),
        )
        .unwrap();
    }
    let o = plan_from(&copy, &f, &out);
    let p: serde_json::Value = serde_json::from_str(&ok(&o)).unwrap();
    assert_eq!(p["build"], build.as_str());
    assert_eq!(p["done"].as_array().unwrap().len(), 4);

    // one point of another build (as if VSC.fmu had been rebuilt since): refused, naming
    // the line and what to do
    let other = text.replacen(&build, "jointdf 0.0.9 fmus 0123456789abcdef", 1);
    std::fs::write(&journal, &other).unwrap();
    let o = jointdf(&[], &[&f, Path::new("--out"), &out]);
    assert!(!o.status.success());
    let m = stderr(&o);
    assert!(
        m.contains("sweep.jsonl:1:") && m.contains("another build") && m.contains("--restart"),
        "{m}"
    );
    // a journal of before the build was recorded: the same
    let old: String = text
        .lines()
        .map(|l| {
            let mut e: serde_json::Value = serde_json::from_str(l).unwrap();
            e.as_object_mut().unwrap().remove("build");
            format!("{e}\n")
        })
        .collect();
    std::fs::write(&journal, &old).unwrap();
    let m = stderr(&jointdf(&[], &[&f, Path::new("--out"), &out]));
    assert!(m.contains("not recorded"), "{m}");
    // --restart recomputes every point
    ok(&jointdf(&["--restart"], &[&f, Path::new("--out"), &out]));
    let again = std::fs::read_to_string(&journal).unwrap();
    assert_eq!(again.lines().count(), 4);
    assert!(again.lines().all(|l| l.contains(&build)), "{again}");
    // a rebuilt FMU is another build
    std::fs::write(copy.join("VSC.fmu"), b"not the same bytes").unwrap();
    let o = plan_from(&copy, &f, &out);
    assert!(stderr(&o).contains("another build"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One process at a time per journal: a second sweep on a journal that is locked stops
/// at once, saying so, and leaves the journal as it was.
#[test]
fn a_journal_in_use_is_refused() {
    let dir = tmp("sweep-lock");
    let f = small(&dir);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let journal = out.join("sweep.jsonl");
    let held = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&journal)
        .unwrap();
    held.lock().unwrap();
    for extra in [&[][..], &["--restart"][..]] {
        let o = jointdf(extra, &[&f, Path::new("--out"), &out]);
        assert!(!o.status.success());
        let m = stderr(&o);
        assert!(m.contains("in use by another jointdf sweep"), "{m}");
        assert_eq!(std::fs::read(&journal).unwrap().len(), 0);
    }
    held.unlock().unwrap();
    ok(&jointdf(&[], &[&f, Path::new("--out"), &out]));
    assert_eq!(
        std::fs::read_to_string(&journal).unwrap().lines().count(),
        4
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
