//! The committed findings against the study of today: `jointdf study` (the full study,
//! ~1 minute on 2 cores; the FMUs must be built) writes the `results.json` committed in
//! `docs/`, the same `findings.md` and the same figures. Ignored by default (it is the
//! whole study); `scripts/test.sh` runs it:
//! `cargo test --release --test docs_study -- --ignored`.
//!
//! The study is deterministic but for its timings: the keys `seconds` (of every case and of
//! the whole study) are left out of the comparison; everything else must be identical.
//! When it fails, rewrite the committed files with `bash scripts/update_findings.sh`.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

mod common;
use common::fmu_dir;

/// `v` without its timings: every `seconds` key, at any depth.
fn without_timings(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.remove("seconds");
            m.values_mut().for_each(without_timings);
        }
        Value::Array(a) => a.iter_mut().for_each(without_timings),
        _ => {}
    }
}

/// The first path where `a` and `b` differ, for the failure message.
fn first_difference(a: &Value, b: &Value, at: &str) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(p), Some(q)) => first_difference(p, q, &format!("{at}.{k}")),
                _ => Some(format!("{at}.{k}: present on one side only")),
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}[{i}]"))),
        _ if a == b => None,
        _ => Some(format!("{at}: committed {a}, study {b}")),
    }
}

#[test]
#[ignore = "the whole study (~1 minute): scripts/test.sh runs it"]
fn committed_results_are_what_the_study_writes_today() {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let out = std::env::temp_dir().join(format!("jointdf-docs-study-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_jointdf"))
        .args(["study", "--out"])
        .arg(&out)
        .arg("--fmu-dir")
        .arg(fmu_dir())
        .status()
        .expect("run jointdf study");
    assert!(status.success(), "jointdf study failed");
    let read =
        |p: &Path| std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut committed: Value = serde_json::from_str(&read(&docs.join("results.json"))).unwrap();
    let mut today: Value = serde_json::from_str(&read(&out.join("results.json"))).unwrap();
    without_timings(&mut committed);
    without_timings(&mut today);
    let fix = "rewrite them with `bash scripts/update_findings.sh`";
    if let Some(d) = first_difference(&committed, &today, "results") {
        panic!("docs/results.json is not what `jointdf study` writes today ({d}): {fix}");
    }
    let page = read(&out.join("findings.md"));
    assert!(
        page == read(&docs.join("findings.md")),
        "docs/findings.md is stale: {fix}"
    );
    // The figures the page shows.
    for fig in page
        .split(['(', ')'])
        .filter(|s| s.ends_with(".svg") && !s.contains('/'))
    {
        let (a, b) = (std::fs::read(docs.join(fig)), std::fs::read(out.join(fig)));
        assert!(
            matches!((&a, &b), (Ok(x), Ok(y)) if x == y),
            "docs/{fig} is not the figure the study writes today: {fix}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
