//! `cargo run --release -p fmu-build`: builds every FMU of the workspace and packs it as
//! `target/fmu/<modelIdentifier>.fmu`:
//!
//! ```text
//! modelDescription.xml                 generated from the model's variable table
//! binaries/linux64/<id>.so             the cdylib of fmus/<name>
//! documentation/index.html             equations, variables and defaults
//! ```
//! and the FMI 3.0 FMU of the same model beside it, `target/fmu/fmi3/<id>.fmu`:
//! ```text
//! modelDescription.xml                 the FMI 3.0 one, from the same variable table
//! binaries/x86_64-linux/<id>.so        the cdylib of fmus/<name>-fmi3
//! ```
//! It runs one cargo command (the FMU crates and the `fmu-md` generator, profile
//! `fmu-release`: release without debug info, stripped), then zips. Options: `--debug`
//! builds the dev profile instead. The archive format is in `pack.rs` (every entry
//! deflate, as FMI 2.0 requires, in stored blocks: extraction is a copy).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod pack;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu-build lives in the workspace")
        .to_path_buf()
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from)
}

fn cargo(root: &Path, args: &[&str]) -> Result<String, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(&cargo)
        .args(args)
        .current_dir(root)
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot run {cargo}: {e}"))?;
    if !out.status.success() {
        return Err(format!("`cargo {}` failed", args.join(" ")));
    }
    String::from_utf8(out.stdout).map_err(|e| e.to_string())
}

fn run() -> Result<(), String> {
    let debug = std::env::args().any(|a| a == "--debug");
    let root = workspace_root();
    let target = target_dir(&root);
    // The FMUs ship without debug info and symbols beyond the fmi2* exports (profile
    // fmu-release in the workspace Cargo.toml); --debug builds the dev profile.
    let (profile, dir) = if debug {
        ("dev", "debug")
    } else {
        ("fmu-release", "fmu-release")
    };
    let mut build = vec![
        "build",
        "--lib",
        "--bin",
        "fmu-md",
        "-p",
        "jointdf-fmus",
        "--profile",
        profile,
    ];
    let members: Vec<String> = std::fs::read_dir(root.join("fmus"))
        .map_err(|e| format!("cannot list fmus/: {e}"))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("Cargo.toml").exists())
        .map(|e| format!("fmu-{}", e.file_name().to_string_lossy()))
        .collect();
    for m in &members {
        build.extend(["-p", m.as_str()]);
    }
    // cargo's own progress and messages go to stderr (a fresh build takes a minute or more).
    eprintln!("fmu-build: building the FMUs (cargo profile {profile})");
    cargo(&root, &build)?;
    let staging = target.join("fmu/staging");
    let _ = std::fs::remove_dir_all(&staging);
    let md = target.join(dir).join("fmu-md");
    let out = Command::new(&md)
        .arg(&staging)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", md.display()))?;
    if !out.status.success() {
        return Err(format!(
            "fmu-md failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let [id, lib, lib3] = line.split_whitespace().collect::<Vec<_>>()[..] else {
            continue;
        };
        let so = |lib: &str| target.join(dir).join(format!("lib{lib}.so"));
        let md = staging.join(id);
        let fmi2 = vec![
            (
                "modelDescription.xml".to_owned(),
                md.join("modelDescription.xml"),
            ),
            (format!("binaries/linux64/{id}.so"), so(lib)),
            (
                "documentation/index.html".to_owned(),
                md.join("documentation/index.html"),
            ),
        ];
        pack_fmu(&target.join("fmu").join(format!("{id}.fmu")), fmi2)?;
        let md3 = staging.join("fmi3").join(id);
        let fmi3 = vec![
            (
                "modelDescription.xml".to_owned(),
                md3.join("modelDescription.xml"),
            ),
            (format!("binaries/x86_64-linux/{id}.so"), so(lib3)),
        ];
        pack_fmu(&target.join("fmu/fmi3").join(format!("{id}.fmu")), fmi3)?;
    }
    let _ = std::fs::remove_dir_all(&staging);
    Ok(())
}

/// Packs `files` (archive name, file on disk) as the FMU `fmu`.
fn pack_fmu(fmu: &Path, files: Vec<(String, PathBuf)>) -> Result<(), String> {
    let entries = files
        .into_iter()
        .map(|(name, path)| {
            std::fs::read(&path)
                .map(|data| pack::Entry { name, data })
                .map_err(|e| format!("cannot read {}: {e}", path.display()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(parent) = fmu.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
    }
    pack::write(fmu, &entries)?;
    println!("fmu-build: wrote {}", fmu.display());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: {e}");
            ExitCode::FAILURE
        }
    }
}
