//! The settled judgement in `jointdf simulate` and `jointdf sweep`: the scenario's stop
//! time is the first look, the run goes on until its motion is settled (the cap a
//! setting); the sweep's classes and heat maps come from it.

use std::process::Command;

mod common;
use common::fmu_dir;

fn jointdf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_jointdf"))
}

#[test]
fn simulate_prints_the_settled_class() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = jointdf()
        .arg("simulate")
        .arg(format!("{root}/scenarios/friction_fom_vsc.toml"))
        .arg("--fmu-dir")
        .arg(fmu_dir())
        .output()
        .expect("run jointdf");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("joint 2: converged (at_rest), settled by t = "),
        "{text}"
    );
    // A cap at the stop time: the run as it is, judged on its two halves.
    let out = jointdf()
        .arg("simulate")
        .arg(format!("{root}/scenarios/backlash_som_vsc.toml"))
        .args(["--cap", "0", "--stop-time", "4"])
        .arg("--fmu-dir")
        .arg(fmu_dir())
        .output()
        .expect("run jointdf");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("t = 4 s on windows of 2 s"), "{text}");
}

/// `sweeps/flexible_som_gains.toml` stops at 10 s: judged there, 23 of its 90 cells were
/// "irregular" (K = 1, omega_n = 2 among them, amplitude 0). Settled, none is.
#[test]
fn the_flexible_som_sweep_has_no_irregular_cell_once_settled() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("jointdf-settled-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = jointdf()
        .arg("sweep")
        .arg(format!("{root}/sweeps/flexible_som_gains.toml"))
        .arg("--out")
        .arg(&dir)
        .arg("--fmu-dir")
        .arg(fmu_dir())
        .output()
        .expect("run jointdf");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let journal = std::fs::read_to_string(dir.join("sweep.jsonl")).expect("journal");
    let entries: Vec<serde_json::Value> = journal
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .filter(|e: &serde_json::Value| e.get("point").is_some())
        .collect();
    assert_eq!(entries.len(), 90);
    for e in &entries {
        assert_ne!(e["class"], "irregular", "{e}");
        assert!(e["settled"].is_string(), "{e}");
        assert!(e["window"].as_f64().unwrap() > 0.0, "{e}");
    }
    let first = entries
        .iter()
        .find(|e| e["values"][0] == 1.0 && e["values"][1] == 2.0)
        .expect("K = 1, omega_n = 2");
    assert_eq!(first["class"], "converged", "{first}");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).expect("sweep.csv");
    assert!(!csv.contains(",irregular,"));
    let _ = std::fs::remove_dir_all(&dir);
}
