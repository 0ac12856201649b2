//! `jointdf df`: describing functions on their own (docs/model.md sec. 4).
//!
//! ```text
//! jointdf df controller --type vsc --order 2 [--K 10 --tau_max 10 --xi 2.5 --omega_n 10]
//!     --a 0.01,0.1,1 --w 1:100:20log [--check] [--json] [--svg FILE]
//! jointdf df plant --joint 2 --model backlash [--eps 0.8 --h 0.018]
//!     (--a LIST | --torque LIST) --w LIST [--json] [--svg FILE]
//! ```
//!
//! Lists: comma-separated items, each a number or a range `LO:HI:N` (N linearly spaced
//! values) or `LO:HI:Nlog` (N log spaced), e.g. `--w 1,2,5:50:10log`.
//!
//! Parameter names are the FMUs' variable names (`K tau_max c xi omega_n`, `Kp Ki Kd`;
//! for the joint chosen by `--joint`: `Kc Bv Fs h eps Km Bm`; the arm: `m1 m2 r1 r2 J1m
//! J2m J1g J2g`); `--tau-max` and `--omega-n` are accepted too. Defaults are docs/model.md's.
//! This module also holds the parameter sets and the builders that `jointdf predict`
//! shares.

use std::path::PathBuf;

use fmu_model::{Model, ParamValue, ParameterError, ParameterInfo, with_parameters};
use jointdf::charts::{self, Family, fmt_num};
use jointdf_df::map::{PlantMap, controller_map, plant_map_torque, plant_map_warm};
use jointdf_df::plant::{link_inertia, motor_inertia};
use jointdf_df::{
    Complex, ControllerDf, Coordinate, CoupledPlant, Numerics, PlantDf, StaticNonlinearity,
    TransferFunction,
};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use jointdf_physics::controllers::SurfaceOrder;
use jointdf_physics::robot::{JointModel, RobotParams};
use serde::Serialize;

use crate::Failure;

mod lists;
mod params;

pub use lists::*;
pub use params::*;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand)]
pub enum What {
    /// Controller DF N_c(a, w) for the error e = a cos(w t) (closed forms)
    Controller(Box<ControllerCmd>),
    /// Plant DF N_p(a, w) of one decoupled joint, torque in, link position out (tables
    /// and charts show -1/N_p)
    Plant(Box<PlantCmd>),
}

#[derive(clap::Args)]
pub struct ControllerCmd {
    /// vsc, pid, or a static nonlinearity: saturation, relay, relay-hysteresis, dead-zone
    #[arg(long = "type", value_name = "TYPE", default_value = "vsc")]
    pub kind: String,
    #[command(flatten)]
    pub params: ControllerParams,
    /// Error amplitudes a [rad] (LIST)
    #[arg(long = "a", value_name = "LIST", allow_hyphen_values = true)]
    pub a: String,
    /// Frequencies w [rad/s] (LIST)
    #[arg(long = "w", value_name = "LIST", allow_hyphen_values = true)]
    pub w: String,
    /// Also compute N_c by numerical harmonic analysis of the controller's time-domain
    /// output (column/key nc_numerical)
    #[arg(long)]
    pub check: bool,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(clap::Args)]
pub struct PlantCmd {
    /// rigid, friction, friction-imposed (closed form under imposed motion), backlash,
    /// flexible, or tf (a linear G(s) given by --num and --den)
    #[arg(long, value_name = "MODEL")]
    pub model: String,
    #[command(flatten)]
    pub params: PlantParams,
    /// Position amplitudes a = |Q1| [rad] (LIST); numerical plants search the torque
    #[arg(long = "a", value_name = "LIST", allow_hyphen_values = true)]
    pub a: Option<String>,
    /// Torque amplitudes T [N m] of the sinusoidal input (LIST)
    #[arg(long, value_name = "LIST", allow_hyphen_values = true)]
    pub torque: Option<String>,
    /// Frequencies w [rad/s] (LIST)
    #[arg(long = "w", value_name = "LIST", allow_hyphen_values = true)]
    pub w: String,
    #[command(flatten)]
    pub out: OutputArgs,
}

#[derive(clap::Args)]
pub struct OutputArgs {
    /// Print JSON instead of the table
    #[arg(long)]
    pub json: bool,
    /// Write a chart of the DF in the complex plane (SVG)
    #[arg(long, value_name = "FILE.svg")]
    pub svg: Option<PathBuf>,
    /// Chart curves over w (one per amplitude) or over a (one per frequency); default
    /// w when several frequencies are given
    #[arg(long, value_name = "w|a")]
    pub curves_over: Option<String>,
}

// ---------------------------------------------------------------------------------
// The command.

pub fn run(args: Args) -> Result<(), Failure> {
    match args.what {
        What::Controller(c) => run_controller(*c),
        What::Plant(p) => run_plant(*p),
    }
}

#[derive(Serialize)]
struct ControllerPointOut {
    amplitude: f64,
    frequency: f64,
    nc: Complex,
    distortion: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    nc_numerical: Option<Complex>,
}

#[derive(Serialize)]
struct ControllerOut<'a> {
    what: &'static str,
    #[serde(rename = "type")]
    kind: &'a str,
    controller: &'a ControllerDf,
    points: Vec<ControllerPointOut>,
}

fn run_controller(cmd: ControllerCmd) -> Result<(), Failure> {
    let c = build_controller(&cmd.kind, &cmd.params)?;
    let amps = parse_list(&cmd.a, "--a (amplitudes)")?;
    let ws = parse_list(&cmd.w, "--w (frequencies)")?;
    let fam = family(&cmd.out, ws.len())?;
    let map = controller_map(&c, &amps, &ws);
    let numerical: Option<Vec<Complex>> = cmd.check.then(|| {
        use rayon::prelude::*;
        map.points
            .par_iter()
            .map(|p| c.numerical_df(p.a, p.w))
            .collect()
    });
    if cmd.out.json {
        let out = ControllerOut {
            what: "controller",
            kind: &cmd.kind,
            controller: &c,
            points: map
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| ControllerPointOut {
                    amplitude: p.a,
                    frequency: p.w,
                    nc: p.nc,
                    distortion: p.distortion,
                    nc_numerical: numerical.as_ref().map(|n| n[i]),
                })
                .collect(),
        };
        print_json(&out)?;
    } else {
        println!("# N_c(a, w) of {}, e = a cos(w t)", describe_controller(&c));
        let mut head = format!(
            "{:>13}{:>13}{:>13}{:>13}{:>13}{:>13}{:>13}",
            "a [rad]", "w [rad/s]", "Re N_c", "Im N_c", "|N_c|", "arg [deg]", "distortion"
        );
        if numerical.is_some() {
            head.push_str(&format!("{:>13}{:>13}", "Re numer.", "Im numer."));
        }
        println!("{head}");
        for (i, p) in map.points.iter().enumerate() {
            let mut line = format!(
                "{}{}{}{}{}{}{}",
                cell(p.a),
                cell(p.w),
                cell(p.nc.re),
                cell(p.nc.im),
                cell(p.nc.abs()),
                cell(p.nc.arg().to_degrees()),
                cell(p.distortion)
            );
            if let Some(n) = &numerical {
                line.push_str(&format!("{}{}", cell(n[i].re), cell(n[i].im)));
            }
            println!("{line}");
        }
        println!(
            "# N_c in N m/rad; distortion: RMS of the output's harmonics >= 2 over the fundamental's"
        );
    }
    if let Some(path) = &cmd.out.svg {
        let curves = charts::controller_curves(&map, fam);
        let sub = match fam {
            Family::OverFrequency => range_note(&ws, "rad/s", "w"),
            Family::OverAmplitude => range_note(&amps, "rad", "a"),
        };
        write_or_fail(
            path,
            charts::controller_df_chart(
                &format!("N_c of the {}", describe_controller(&c)),
                &sub,
                &curves,
            ),
        )?;
    }
    Ok(())
}

#[derive(Serialize)]
struct PlantPointOut {
    /// Requested grid value (the position amplitude for --a, the torque for --torque).
    requested: f64,
    amplitude: Option<f64>,
    frequency: f64,
    torque: Option<f64>,
    np: Option<Complex>,
    neg_inv_np: Option<Complex>,
    distortion: Option<f64>,
    rel_error: Option<f64>,
    periodic: Option<bool>,
    moving: Option<bool>,
    impacts_per_period: Option<f64>,
    error: Option<String>,
}

#[derive(Serialize)]
struct PlantOut<'a> {
    what: &'static str,
    model: &'a str,
    joint: i64,
    plant: &'a PlantDf,
    /// "amplitude" (grid of position amplitudes) or "torque".
    axis: &'static str,
    points: Vec<PlantPointOut>,
}

/// The plant map's points as printed: the response where there is one, else the error.
fn plant_points(map: &PlantMap) -> Vec<PlantPointOut> {
    map.points
        .iter()
        .map(|mp| match &mp.point {
            Some(p) => PlantPointOut {
                requested: mp.x,
                amplitude: Some(p.amplitude),
                frequency: mp.w,
                torque: Some(p.torque),
                np: Some(p.np),
                neg_inv_np: p.neg_inv,
                distortion: Some(p.distortion),
                rel_error: Some(p.rel_error),
                periodic: Some(p.periodic),
                moving: Some(p.moving),
                impacts_per_period: p.response.map(|r| r.impacts_per_period),
                error: None,
            },
            None => PlantPointOut {
                requested: mp.x,
                amplitude: None,
                frequency: mp.w,
                torque: None,
                np: None,
                neg_inv_np: None,
                distortion: None,
                rel_error: None,
                periodic: None,
                moving: None,
                impacts_per_period: None,
                error: mp.error.clone(),
            },
        })
        .collect()
}

/// The plant map as a table on stdout (one line a point, with notes).
fn print_plant_table(plant: &PlantDf, joint: i64, axis: Coordinate, points: &[PlantPointOut]) {
    println!(
        "# N_p(a, w) of the decoupled {}: torque T cos(w t) in, link position out",
        describe_plant(plant, joint)
    );
    println!(
        "{:>13}{:>13}{:>13}{:>13}{:>13}{:>13}{:>13}{:>13}{:>13}  notes",
        "a [rad]",
        "w [rad/s]",
        "T [N m]",
        "Re N_p",
        "Im N_p",
        "Re -1/N_p",
        "Im -1/N_p",
        "distortion",
        "rel. error"
    );
    for p in points {
        if let Some(e) = &p.error {
            println!(
                "{}{}{:>13}  failed: {e}",
                cell(if axis == Coordinate::Amplitude {
                    p.requested
                } else {
                    f64::NAN
                }),
                cell(p.frequency),
                if axis == Coordinate::Torque {
                    cell(p.requested)
                } else {
                    "-".into()
                }
            );
            continue;
        }
        let ni = p.neg_inv_np.unwrap_or(Complex::new(f64::NAN, f64::NAN));
        let np = p.np.unwrap_or(Complex::ZERO);
        let mut notes = Vec::new();
        if axis == Coordinate::Amplitude
            && let Some(a) = p.amplitude
            && (a / p.requested - 1.0).abs() > 0.01
        {
            notes.push(format!(
                "a = {} rad not reached: closest found",
                fmt_num(p.requested)
            ));
        }
        if p.moving == Some(false) {
            notes.push("link does not move (N_p = 0)".to_string());
        }
        if p.periodic == Some(false) {
            notes.push("not periodic: long-window average, rel. error = spread".to_string());
        }
        if let Some(k) = p.impacts_per_period
            && k > 0.0
        {
            notes.push(format!("{} impacts/period", fmt_num(k)));
        }
        println!(
            "{}{}{}{}{}{}{}{}{}  {}",
            cell(p.amplitude.unwrap_or(f64::NAN)),
            cell(p.frequency),
            cell(p.torque.unwrap_or(f64::NAN)),
            cell(np.re),
            cell(np.im),
            cell(ni.re),
            cell(ni.im),
            cell(p.distortion.unwrap_or(f64::NAN)),
            cell(p.rel_error.unwrap_or(f64::NAN)),
            notes.join("; ")
        );
    }
    println!("# N_p in rad/(N m), -1/N_p in N m/rad");
}

fn run_plant(cmd: PlantCmd) -> Result<(), Failure> {
    let plant = build_plant(&cmd.model, &cmd.params)?;
    let ws = parse_list(&cmd.w, "--w (frequencies)")?;
    let (xs, axis) = match (&cmd.a, &cmd.torque) {
        (Some(a), None) => (parse_list(a, "--a (amplitudes)")?, Coordinate::Amplitude),
        (None, Some(t)) => (
            parse_list(t, "--torque (torque amplitudes)")?,
            Coordinate::Torque,
        ),
        _ => {
            return Err(Failure::usage(
                "give the amplitudes with --a (position, rad) or --torque (N m), one of the two",
            ));
        }
    };
    let fam = family(&cmd.out, ws.len())?;
    let map = match axis {
        Coordinate::Amplitude => plant_map_warm(&plant, &xs, &ws),
        Coordinate::Torque => plant_map_torque(&plant, &xs, &ws),
    };
    let points = plant_points(&map);
    if cmd.out.json {
        print_json(&PlantOut {
            what: "plant",
            model: &cmd.model,
            joint: cmd.params.joint,
            plant: &plant,
            axis: match axis {
                Coordinate::Amplitude => "amplitude",
                Coordinate::Torque => "torque",
            },
            points,
        })?;
    } else {
        print_plant_table(&plant, cmd.params.joint, axis, &points);
    }
    if let Some(path) = &cmd.out.svg {
        let curves = charts::plant_curves(&map, fam);
        let (xn, xu) = match axis {
            Coordinate::Amplitude => ("a", "rad"),
            Coordinate::Torque => ("T", "N·m"),
        };
        let sub = match fam {
            Family::OverFrequency => range_note(&ws, "rad/s", "w"),
            Family::OverAmplitude => range_note(&xs, xu, xn),
        };
        write_or_fail(
            path,
            charts::neg_inv_np_chart(
                &format!("−1/N_p of {}", short_plant(&plant, cmd.params.joint)),
                &sub,
                &curves,
            ),
        )?;
    }
    Ok(())
}
