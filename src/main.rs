//! The `jointdf` command line (clap). Each subcommand is one module of `src/cli/` with
//! `run(Args) -> Result<(), Failure>`: `simulate`, `study`, `df`, `predict`, `sweep`.
//! A subcommand that is not built yet says so and exits with status 2.
//!
//! Exit status: 0 success, 1 a failed run (an FMU error, a missing FMU, a file that
//! cannot be written), 2 a usage error (bad arguments, a malformed scenario, a command
//! not implemented yet). Every error is one line on stderr.
#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

use cli::{df, predict, simulate, study, sweep};

/// Limit cycles of robots with nonlinear joints: FMI 2.0 FMUs, co-simulation and
/// describing functions. The FMUs are built by: cargo run --release -p fmu-build
#[derive(Parser)]
#[command(name = "jointdf", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The whole paper reproduced: DIR/report.md, DIR/results.json and the figures
    Study(study::Args),
    /// One closed-loop co-simulation of the FMUs from a scenario file
    Simulate(simulate::Args),
    /// Describing functions of a controller or a plant
    Df(df::Args),
    /// Limit-cycle predictions for one plant/controller pair
    Predict(predict::Args),
    /// A scenario over a grid of parameters, in parallel, resumable: DIR/sweep.csv
    #[command(long_about = sweep::HELP)]
    Sweep(sweep::Args),
}

/// A failed command: its one-line message and exit status.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// A failed run (exit status 1).
    pub fn run(message: impl std::fmt::Display) -> Self {
        Failure {
            code: 1,
            message: message.to_string(),
        }
    }

    /// A usage error (exit status 2).
    pub fn usage(message: impl std::fmt::Display) -> Self {
        Failure {
            code: 2,
            message: message.to_string(),
        }
    }

    /// A subcommand that is not built yet (exit status 2).
    pub fn not_implemented(command: &str) -> Self {
        Failure::usage(format!(
            "not implemented yet in this version (built so far: the FMUs, and \
             `jointdf simulate`); see `jointdf {command} --help`"
        ))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let (name, result) = match cli.command {
        Command::Study(args) => ("study", study::run(args)),
        Command::Simulate(args) => ("simulate", simulate::run(args)),
        Command::Df(args) => ("df", df::run(args)),
        Command::Predict(args) => ("predict", predict::run(args)),
        Command::Sweep(args) => ("sweep", sweep::run(args)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("jointdf {name}: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
