//! The `jointdf` command line. The subcommands of INTERFACE.md are reserved; those not yet
//! built say so and exit with status 2 instead of pretending.

use std::process::ExitCode;

const USAGE: &str = "\
jointdf: limit cycles of robots with nonlinear joints, FMI 2.0 FMUs and describing functions

usage: jointdf <command> [options]

commands:
  study      the whole paper reproduced (report.md, results.json, figures)
  simulate   one closed-loop co-simulation of the FMUs from a scenario file
  df         describing functions of a controller or a plant
  predict    limit-cycle predictions for one plant/controller pair

The FMUs themselves are built by: cargo run --release -p fmu-build";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("-h" | "--help" | "help") => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some("-V" | "--version") => {
            println!("jointdf {}", env!("CARGO_PKG_VERSION"));
            ExitCode::SUCCESS
        }
        Some(cmd @ ("study" | "simulate" | "df" | "predict")) => {
            eprintln!(
                "jointdf {cmd}: not implemented yet in this version (only the FMUs are: \
                 cargo run --release -p fmu-build writes target/fmu/VSC.fmu and PID.fmu)"
            );
            ExitCode::from(2)
        }
        Some(other) => {
            eprintln!("jointdf: unknown command \"{other}\"\n\n{USAGE}");
            ExitCode::from(2)
        }
    }
}
