//! `Fmus`: one loaded FMU shared by every thread that asks for it, the FMUs of a run
//! loaded in parallel, and the errors of loading them one after another.
//!
//! The FMUs are built by `cargo run --release -p fmu-build` (scripts/test.sh does it
//! first) into `$CARGO_TARGET_DIR/fmu` or `target/fmu`; `JOINTDF_FMU_DIR` overrides.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Barrier};

use jointdf::harness::{self, Error, Fmu, Fmus, Joint, RunOptions, Scenario};

mod common;
use common::fmu_dir;

const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Fmus>();
};

/// A fresh directory holding copies of the FMUs `names`.
fn dir_with(test: &str, names: &[&str]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("jointdf-fmus-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for name in names {
        let file = format!("{name}.fmu");
        std::fs::copy(fmu_dir().join(&file), dir.join(&file)).unwrap();
    }
    dir
}

fn missing(dir: &Path, name: &str) -> Error {
    Error::MissingFmu {
        path: dir.join(format!("{name}.fmu")),
    }
}

#[test]
fn threads_asking_for_one_fmu_at_once_share_one() {
    let fmus = Fmus::new(fmu_dir());
    let threads = 6;
    let start = Barrier::new(threads);
    let got: Vec<Arc<Fmu>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|i| {
                let (fmus, start) = (&fmus, &start);
                s.spawn(move || {
                    start.wait();
                    if i % 2 == 0 {
                        fmus.get("VSC").unwrap()
                    } else {
                        let [a, b] = fmus.get_many(["VSC", "Robot2R"]).unwrap();
                        assert_eq!(b.model_identifier, "Robot2R");
                        a
                    }
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for fmu in &got {
        assert!(Arc::ptr_eq(fmu, &got[0]), "one Fmu, shared");
    }
    assert!(Arc::ptr_eq(&fmus.get("VSC").unwrap(), &got[0]));
    assert_eq!(got[0].model_identifier, "VSC");
}

#[test]
fn get_many_gives_what_get_gives_in_the_order_asked() {
    let fmus = Fmus::new(fmu_dir());
    let [robot, pid, vsc, pid_again] = fmus.get_many(["Robot2R", "PID", "VSC", "PID"]).unwrap();
    let ids = [&robot, &pid, &vsc, &pid_again].map(|f| f.model_identifier.as_str());
    assert_eq!(ids, ["Robot2R", "PID", "VSC", "PID"]);
    assert!(Arc::ptr_eq(&pid, &pid_again));
    for (id, fmu) in [("Robot2R", &robot), ("PID", &pid), ("VSC", &vsc)] {
        assert!(Arc::ptr_eq(&fmus.get(id).unwrap(), fmu));
    }
    // all loaded: the same again
    let [vsc_again, robot_again] = fmus.get_many(["VSC", "Robot2R"]).unwrap();
    assert!(Arc::ptr_eq(&vsc, &vsc_again) && Arc::ptr_eq(&robot, &robot_again));
}

#[test]
fn an_fmu_outlives_its_fmus() {
    let [robot, vsc] = Fmus::new(fmu_dir()).get_many(["Robot2R", "VSC"]).unwrap();
    // the Fmus is gone: the FMUs it gave out still instantiate
    let mut slave = robot.instantiate("robot#outlives".into()).unwrap();
    slave.enter_initialization_mode(0.0).unwrap();
    slave.exit_initialization_mode(0.0).unwrap();
    vsc.instantiate("joint1#outlives".into()).unwrap();
}

#[test]
fn a_missing_fmu_is_reported_in_the_order_robot_joint1_joint2() {
    let sc = |j1: Joint, j2: Joint| Scenario {
        joints: [j1, j2],
        ..Scenario::default()
    };
    let run = |dir: &Path, sc: &Scenario| {
        harness::run_with(&Fmus::new(dir), sc, &RunOptions::default()).unwrap_err()
    };

    // no PID: joint2's controller
    let dir = dir_with("no-pid", &["Robot2R", "VSC"]);
    let e = run(&dir, &sc(Joint::vsc(1), Joint::pid()));
    assert_eq!(e, missing(&dir, "PID"));
    assert_eq!(
        e.to_string(),
        format!(
            "FMU not found: {} (build the FMUs with: cargo run --release -p fmu-build)",
            dir.join("PID.fmu").display()
        )
    );
    // no PID and no VSC: joint1's first
    let dir = dir_with("robot-only", &["Robot2R"]);
    assert_eq!(
        run(&dir, &sc(Joint::vsc(1), Joint::pid())),
        missing(&dir, "VSC")
    );
    assert_eq!(
        run(&dir, &sc(Joint::pid(), Joint::vsc(1))),
        missing(&dir, "PID")
    );
    let fmus = Fmus::new(&dir);
    assert_eq!(
        fmus.preload(&["VSC", "Robot2R", "PID", "VSC"]).unwrap_err(),
        missing(&dir, "VSC")
    );
    // no robot: the robot first, whatever else is missing
    let dir = dir_with("no-robot", &["VSC"]);
    assert_eq!(
        run(&dir, &sc(Joint::pid(), Joint::vsc(1))),
        missing(&dir, "Robot2R")
    );
    let fmus = Fmus::new(&dir);
    assert_eq!(
        fmus.get_many(["Robot2R", "PID", "VSC"]).unwrap_err(),
        missing(&dir, "Robot2R")
    );
    // a failed load is not remembered: once the file is there, it loads
    std::fs::copy(fmu_dir().join("Robot2R.fmu"), dir.join("Robot2R.fmu")).unwrap();
    let [robot, vsc] = fmus.get_many(["Robot2R", "VSC"]).unwrap();
    assert_eq!(
        (
            robot.model_identifier.as_str(),
            vsc.model_identifier.as_str()
        ),
        ("Robot2R", "VSC")
    );
    assert_eq!(fmus.get("PID").unwrap_err(), missing(&dir, "PID"));
    for test in ["no-pid", "robot-only", "no-robot"] {
        let _ = std::fs::remove_dir_all(
            std::env::temp_dir().join(format!("jointdf-fmus-{}-{test}", std::process::id())),
        );
    }
}

/// The roots given, one that does not exist first: the archive is unzipped into the
/// next, and its files are deleted when the FMU is dropped.
#[test]
fn unzips_into_the_first_root_that_takes_the_archive() {
    let base = std::env::temp_dir().join(format!("jointdf-roots-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(base.join("b")).unwrap();
    let roots = vec![base.join("a (missing)"), base.join("b")];
    let fmu = Fmu::load_in(&fmu_dir().join("VSC.fmu"), &roots).unwrap();
    let unzipped = fmu.unzipped_dir().to_owned();
    assert_eq!(unzipped.parent(), Some(roots[1].as_path()));
    assert!(unzipped.join("binaries").is_dir());
    assert!(unzipped.join("modelDescription.xml").is_file());
    // usable: an instance from there runs
    let mut slave = fmu.instantiate("from root b".into()).unwrap();
    slave.enter_initialization_mode(0.0).unwrap();
    slave.exit_initialization_mode(0.0).unwrap();
    slave.do_step(0.0, 1e-3).unwrap();
    drop(slave);
    drop(fmu);
    assert!(!unzipped.exists(), "{} left behind", unzipped.display());
    // no root takes it: one line saying where it tried last
    let err = Fmu::load_in(&fmu_dir().join("VSC.fmu"), &roots[..1])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("unzipping into") && err.contains("a (missing)"),
        "{err}"
    );
    assert!(!err.contains('\n'), "{err}");
    std::fs::remove_dir_all(&base).unwrap();
}

/// The default roots: RAM-backed first where there is one, and whatever the root, a run
/// from there gives the same trajectory as from the system's temporary directory.
#[test]
fn default_roots_give_the_same_run_as_the_temporary_directory() {
    let roots = jointdf::harness::fmu::unzip_roots();
    assert_eq!(roots.last(), Some(&std::env::temp_dir()));
    if std::env::var_os("TMPDIR").is_none() && Path::new("/dev/shm").is_dir() {
        assert!(roots.contains(&PathBuf::from("/dev/shm")), "{roots:?}");
    }
    let sc = Scenario {
        stop_time: 0.05,
        step: 1e-3,
        joints: [Joint::vsc(1), Joint::vsc(2)],
        ..Scenario::default()
    };
    let ram = Fmus::new(fmu_dir());
    let disk = Fmus::new(fmu_dir()).unzip_roots(vec![std::env::temp_dir()]);
    let a = harness::run_with(&ram, &sc, &RunOptions::default()).unwrap();
    let b = harness::run_with(&disk, &sc, &RunOptions::default()).unwrap();
    assert_eq!(a.joints, b.joints);
    assert_eq!(
        disk.get("VSC").unwrap().unzipped_dir().parent(),
        Some(std::env::temp_dir().as_path())
    );
    assert_eq!(
        ram.get("VSC").unwrap().unzipped_dir().parent(),
        Some(roots[0].as_path())
    );
}

/// Writes to `path` a copy of VSC.fmu with one more (deflated) entry `name`, its
/// contents written by `fill`.
fn vsc_with_entry(path: &Path, name: &str, fill: impl FnOnce(&mut zip::ZipWriter<std::fs::File>)) {
    let mut src =
        zip::ZipArchive::new(std::fs::File::open(fmu_dir().join("VSC.fmu")).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for i in 0..src.len() {
        out.raw_copy_file(src.by_index(i).unwrap()).unwrap();
    }
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .large_file(false);
    out.start_file(name, opts).unwrap();
    fill(&mut out);
    out.finish().unwrap();
}

/// An archive too large for RAM (over RAM_UNZIP_LIMIT unzipped) skips /dev/shm.
#[test]
fn large_archives_are_not_unzipped_into_ram() {
    let shm = PathBuf::from("/dev/shm");
    if !shm.is_dir() {
        eprintln!("no /dev/shm: nothing to check");
        return;
    }
    let dir = dir_with("large", &[]);
    let big = dir.join("VSC.fmu");
    // VSC.fmu plus a resource of RAM_UNZIP_LIMIT + 1 zero bytes (deflated: small)
    vsc_with_entry(&big, "resources/zeros.bin", |out| {
        let chunk = vec![0u8; 1 << 20];
        let limit = jointdf::harness::fmu::RAM_UNZIP_LIMIT as usize;
        for _ in 0..limit / chunk.len() {
            out.write_all(&chunk).unwrap();
        }
        out.write_all(&[0]).unwrap();
    });
    let tmp = dir.join("disk");
    std::fs::create_dir_all(&tmp).unwrap();
    let fmu = Fmu::load_in(&big, &[shm.clone(), tmp.clone()]).unwrap();
    assert_eq!(fmu.unzipped_dir().parent(), Some(tmp.as_path()));
    drop(fmu);
    // the original (small) one goes to /dev/shm
    let small = Fmu::load_in(&fmu_dir().join("VSC.fmu"), &[shm.clone(), tmp]).unwrap();
    assert_eq!(small.unzipped_dir().parent(), Some(shm.as_path()));
    drop(small);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An entry whose name leaves the unzip directory (`../`) is refused, and nothing is
/// written outside it.
#[test]
fn entries_outside_the_unzip_directory_are_refused() {
    let dir = dir_with("slip", &[]);
    let evil = dir.join("Evil.fmu");
    vsc_with_entry(&evil, "../escaped.txt", |out| {
        out.write_all(b"outside").unwrap()
    });
    let root = dir.join("root");
    std::fs::create_dir_all(&root).unwrap();
    let err = Fmu::load_in(&evil, std::slice::from_ref(&root))
        .unwrap_err()
        .to_string();
    assert!(err.contains("../escaped.txt"), "{err}");
    assert!(!dir.join("escaped.txt").exists() && !root.join("escaped.txt").exists());
    // and the half-unzipped directory is gone
    assert_eq!(std::fs::read_dir(&root).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
