//! Running the `jointdf` binary from the CLI tests (`tests/cli_df.rs`, `tests/cli_coupled.rs`).

use std::process::{Command, Output};

use serde_json::Value;

/// `jointdf ARGS`, its output.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jointdf"))
        .args(args)
        .output()
        .expect("run jointdf")
}

/// `jointdf ARGS` that must succeed, its stdout parsed as JSON.
pub fn json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "jointdf {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON on stdout")
}
