//! `jointdf sweep` is resumable: a sweep killed (SIGKILL) halfway and rerun finishes with
//! the same table, byte for byte, as an uninterrupted run, and no finished point is
//! computed twice (the journal ends with exactly one entry per point, and the rerun
//! computes only the points that were missing). The real FMUs must be built
//! (`cargo run --release -p fmu-build`; scripts/test.sh does it first).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn fmu_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("jointdf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// 5 x 6 = 30 points of the decoupled flexible joint 2 under the SOM-VSC, 20 s each
/// (some tens of ms per point): long enough to kill the sweep halfway.
const SWEEP: &str = r#"
description = "resume test"
joint = 2
[scenario]
stop_time = 20.0
step = 1e-3
[scenario.robot]
decoupled = true
model2 = 3
[scenario.joint1]
controller = "VSC"
[scenario.joint2]
controller = "VSC"
parameters = { order = 2 }
[[axis]]
key = "joint2.parameters.K"
values = [2.0, 5.0, 10.0, 20.0, 40.0]
[[axis]]
key = "robot.q2_0"
linear = { from = 0.1, to = 0.6, count = 6 }
"#;
const POINTS: usize = 30;

fn sweep(file: &Path, out: &Path, jobs: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_jointdf"));
    c.arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(["--jobs", jobs, "--json", "--fmu-dir"])
        .arg(fmu_dir());
    c
}

fn summary(c: &mut Command) -> serde_json::Value {
    let o = c.output().expect("run jointdf sweep");
    assert!(
        o.status.success(),
        "jointdf sweep failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("JSON summary")
}

fn lines(path: &Path) -> usize {
    std::fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

#[test]
fn a_killed_sweep_resumes_to_the_same_table_computing_no_point_twice() {
    assert!(
        fmu_dir().join("Robot2R.fmu").exists(),
        "build the FMUs first with `cargo run --release -p fmu-build`"
    );
    let dir = tmp("sweep-resume");
    let file = dir.join("resume.toml");
    std::fs::write(&file, SWEEP).unwrap();

    // Uninterrupted, single-threaded: the reference table.
    let a = dir.join("a");
    let s = summary(&mut sweep(&file, &a, "1"));
    assert_eq!(s["computed"], POINTS);
    let csv_a = std::fs::read(a.join("sweep.csv")).unwrap();
    assert_eq!(lines(&a.join("sweep.csv")), POINTS + 1);

    // Killed halfway: once half the points are journaled.
    let b = dir.join("b");
    let journal = b.join("sweep.jsonl");
    let mut child = sweep(&file, &b, "2")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while lines(&journal) < POINTS / 2 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no journal entries after 60 s"
        );
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the sweep ended ({status}) before it could be killed");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let kept = lines(&journal);
    assert!(
        kept < POINTS,
        "the sweep finished ({kept} points) before the kill: make its points slower"
    );
    assert!(!b.join("sweep.csv").exists(), "a table before the end");
    eprintln!("killed after {kept} of {POINTS} points");
    // A torn last line, as a kill during a write would leave it.
    let mut torn = std::fs::read(&journal).unwrap();
    torn.extend_from_slice(b"{\"sweep\":\"0123");
    std::fs::write(&journal, torn).unwrap();

    // Rerun: only the missing points are computed.
    let s = summary(&mut sweep(&file, &b, "2"));
    assert_eq!(s["from_journal"], kept, "{s}");
    assert_eq!(s["computed"], POINTS - kept, "{s}");
    let text = std::fs::read_to_string(&journal).unwrap();
    let entries: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("every journal line is an entry"))
        .collect();
    assert_eq!(entries.len(), POINTS, "one journal entry per point");
    let points: BTreeSet<u64> = entries
        .iter()
        .map(|e| e["point"].as_u64().unwrap())
        .collect();
    assert_eq!(points, (0..POINTS as u64).collect(), "each point once");
    assert_eq!(
        std::fs::read(b.join("sweep.csv")).unwrap(),
        csv_a,
        "the resumed table differs from the uninterrupted one"
    );
    assert_eq!(
        std::fs::read(b.join("heatmap.svg")).unwrap(),
        std::fs::read(a.join("heatmap.svg")).unwrap()
    );

    // A rerun of a finished sweep computes nothing and rewrites the same table.
    let s = summary(&mut sweep(&file, &b, "2"));
    assert_eq!(s["computed"], 0);
    assert_eq!(lines(&journal), POINTS);
    assert_eq!(std::fs::read(b.join("sweep.csv")).unwrap(), csv_a);
    let _ = std::fs::remove_dir_all(&dir);
}
