//! Golden trajectories: `jointdf simulate SCENARIO --csv -` on every example scenario
//! (`scenarios/*.toml`), through the built FMUs, compared with the committed
//! `scenarios/golden/NAME.csv`, number for number and bit for bit (see
//! scenarios/golden/README.md for why exact equality holds and what to do when it does
//! not).
//!
//! The committed files hold the CSV's header and every `STRIDE`-th row (rows 0, STRIDE,
//! 2 STRIDE, ... and always the last one), as the CLI wrote them; a change of the
//! trajectory anywhere propagates to the rows kept.
//!
//! Regenerate them after an intended change of the results:
//!
//! ```text
//! JOINTDF_BLESS=1 cargo test --release --test golden
//! ```

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::fmu_dir;

/// Every STRIDE-th row of the CLI's CSV is kept (plus the last one).
const STRIDE: usize = 10;

const BLESS: &str = "JOINTDF_BLESS=1 cargo test --release --test golden";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn golden_dir() -> PathBuf {
    root().join("scenarios/golden")
}

/// The names (file stems) of the files of `dir` ending in `.ext`, sorted.
fn stems(dir: &Path, ext: &str) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == ext))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect()
}

/// The CSV of `jointdf simulate` on the scenario, reduced to the rows that are kept.
fn simulate(scenario: &Path, fmus: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_jointdf"))
        .arg("simulate")
        .arg(scenario)
        .arg("--fmu-dir")
        .arg(fmus)
        .args(["--csv", "-", "--quiet"])
        .output()
        .expect("run jointdf simulate");
    assert!(
        out.status.success(),
        "jointdf simulate {} failed: {}",
        scenario.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("the CSV is UTF-8");
    reduce(&text)
}

/// The header and rows 0, STRIDE, 2 STRIDE, ... and the last row of a CSV text.
fn reduce(csv: &str) -> String {
    let mut lines = csv.lines();
    let mut s = String::with_capacity(csv.len() / STRIDE + 4096);
    s.push_str(lines.next().expect("a header line"));
    s.push('\n');
    let rows: Vec<&str> = lines.collect();
    for (k, row) in rows.iter().enumerate() {
        if k % STRIDE == 0 || k + 1 == rows.len() {
            s.push_str(row);
            s.push('\n');
        }
    }
    s
}

/// Parses one CSV row into numbers (`line` is its line number in the file, for messages).
fn numbers(row: &str, file: &str, line: usize) -> Result<Vec<f64>, String> {
    row.split(',')
        .map(|f| {
            f.parse::<f64>()
                .map_err(|e| format!("{file}:{line}: `{f}` is not a number ({e})"))
        })
        .collect()
}

/// None when `got` equals the golden text number for number (bit-identical f64s and the
/// same header); otherwise what differs, for the failure message.
fn compare(name: &str, golden: &str, got: &str) -> Option<String> {
    let file = format!("scenarios/golden/{name}.csv");
    let mut g = golden.lines();
    let mut n = got.lines();
    let (gh, nh) = (g.next().unwrap_or(""), n.next().unwrap_or(""));
    if gh != nh {
        return Some(format!(
            "{name}: the CSV header differs\n  golden: {gh}\n  now:    {nh}"
        ));
    }
    let cols: Vec<&str> = gh.split(',').collect();
    let (grows, nrows): (Vec<&str>, Vec<&str>) = (g.collect(), n.collect());
    let mut msg = String::new();
    if grows.len() != nrows.len() {
        let _ = writeln!(
            msg,
            "{name}: {} rows now, {} in {file}",
            nrows.len(),
            grows.len()
        );
    }
    let mut first: Option<String> = None;
    let mut max_diff = vec![0.0f64; cols.len()];
    let mut differing = vec![0usize; cols.len()];
    for (k, (gr, nr)) in grows.iter().zip(&nrows).enumerate() {
        if gr == nr {
            continue;
        }
        let line = k + 2;
        let gv = match numbers(gr, &file, line) {
            Ok(v) => v,
            Err(e) => return Some(format!("{name}: {e}")),
        };
        let nv = match numbers(nr, "the CSV of jointdf simulate", line) {
            Ok(v) => v,
            Err(e) => return Some(format!("{name}: {e}")),
        };
        if gv.len() != cols.len() || nv.len() != cols.len() {
            return Some(format!(
                "{name}: row {line} has {} fields in {file} and {} now, the header {}",
                gv.len(),
                nv.len(),
                cols.len()
            ));
        }
        for (c, (a, b)) in gv.iter().zip(&nv).enumerate() {
            if a.to_bits() == b.to_bits() {
                continue;
            }
            differing[c] += 1;
            let d = (a - b).abs();
            // NaN against a number: an infinite difference
            max_diff[c] = max_diff[c].max(if d.is_nan() { f64::INFINITY } else { d });
            if first.is_none() {
                first = Some(format!(
                    "first difference at line {line} of {file} (time = {}), column `{}`: \
                     golden {a:?}, now {b:?} (|diff| = {d:e})",
                    gv[0], cols[c]
                ));
            }
        }
    }
    if let Some(f) = &first {
        let _ = writeln!(msg, "{name}: {f}");
        let _ = writeln!(
            msg,
            "  max |difference| per column (over the {} rows compared):",
            grows.len().min(nrows.len())
        );
        for (c, col) in cols.iter().enumerate() {
            if differing[c] > 0 {
                let _ = writeln!(
                    msg,
                    "    {col:<10} {:e} ({} rows differ)",
                    max_diff[c], differing[c]
                );
            }
        }
    }
    (!msg.is_empty()).then_some(msg)
}

#[test]
fn every_scenario_matches_its_golden_trajectory() {
    let fmus = fmu_dir();
    let scen_dir = root().join("scenarios");
    let dir = golden_dir();
    let scenarios = stems(&scen_dir, "toml");
    assert!(
        !scenarios.is_empty(),
        "no scenarios in {}",
        scen_dir.display()
    );
    let bless = std::env::var_os("JOINTDF_BLESS").is_some_and(|v| !v.is_empty() && v != "0");
    if bless {
        std::fs::create_dir_all(&dir).unwrap();
        for stale in stems(&dir, "csv").difference(&scenarios) {
            std::fs::remove_file(dir.join(format!("{stale}.csv"))).unwrap();
            eprintln!("removed scenarios/golden/{stale}.csv (no scenario of that name)");
        }
    }

    let mut failures = Vec::new();
    for name in &scenarios {
        let got = simulate(&scen_dir.join(format!("{name}.toml")), &fmus);
        let path = dir.join(format!("{name}.csv"));
        if bless {
            std::fs::write(&path, &got).unwrap();
            eprintln!(
                "wrote scenarios/golden/{name}.csv ({} rows)",
                got.lines().count() - 1
            );
            continue;
        }
        match std::fs::read_to_string(&path) {
            Err(e) => failures.push(format!(
                "{name}: no golden trajectory scenarios/golden/{name}.csv ({e})"
            )),
            Ok(golden) => failures.extend(compare(name, &golden, &got)),
        }
    }
    if !bless {
        for orphan in stems(&dir, "csv").difference(&scenarios) {
            failures.push(format!(
                "scenarios/golden/{orphan}.csv has no scenario scenarios/{orphan}.toml"
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "golden trajectories: {} of {} scenarios differ or are missing:\n\n{}\n\
         If the change is intended (and checked), regenerate them with\n    {BLESS}\n\
         and commit scenarios/golden/.",
        failures.len(),
        scenarios.len(),
        failures.join("\n")
    );
}

#[test]
fn reduce_keeps_the_header_every_stride_th_row_and_the_last() {
    let csv: String = std::iter::once("time,x\n".to_string())
        .chain((0..=2 * STRIDE + 1).map(|k| format!("{k},{}\n", 2 * k)))
        .collect();
    let kept: Vec<String> = reduce(&csv).lines().map(str::to_owned).collect();
    let want = [
        "time,x".to_string(),
        "0,0".to_string(),
        format!("{STRIDE},{}", 2 * STRIDE),
        format!("{},{}", 2 * STRIDE, 4 * STRIDE),
        format!("{},{}", 2 * STRIDE + 1, 4 * STRIDE + 2),
    ];
    assert_eq!(kept, want);
}

#[test]
fn compare_names_the_row_the_column_and_both_values() {
    let golden = "time,q1,q2\n0,1,2\n0.01,1.5,2.5\n0.02,3,4\n";
    assert_eq!(compare("x", golden, golden), None);
    // the same numbers written differently are equal
    assert_eq!(
        compare("x", golden, "time,q1,q2\n0,1,2\n1e-2,1.50,2.5\n0.02,3,4\n"),
        None
    );
    let now = "time,q1,q2\n0,1,2\n0.01,1.5,2.75\n0.02,3.5,4.5\n";
    let msg = compare("x", golden, now).unwrap();
    assert!(msg.contains("line 3 of scenarios/golden/x.csv"), "{msg}");
    assert!(msg.contains("time = 0.01"), "{msg}");
    assert!(msg.contains("column `q2`: golden 2.5, now 2.75"), "{msg}");
    assert!(msg.contains("q1         5e-1 (1 rows differ)"), "{msg}");
    assert!(msg.contains("q2         5e-1 (2 rows differ)"), "{msg}");
    assert!(
        compare("x", golden, "time,q1,q3\n0,1,2\n")
            .unwrap()
            .contains("header differs")
    );
    assert!(
        compare("x", golden, "time,q1,q2\n0,1,2\n")
            .unwrap()
            .contains("1 rows now, 3 in")
    );
}
