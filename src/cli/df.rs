//! `jointdf df`: describing functions on their own (MODEL.md sec. 4).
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
//! J2m J1g J2g`); `--tau-max` and `--omega-n` are accepted too. Defaults are MODEL.md's.
//! This module also holds the parameter sets and the builders that `jointdf predict`
//! shares.

use std::path::PathBuf;

use jointdf::charts::{self, Family, fmt_num};
use jointdf_df::map::{controller_map, plant_map_torque, plant_map_warm};
use jointdf_df::plant::{link_inertia, motor_inertia};
use jointdf_df::{
    Complex, ControllerDf, Coordinate, Numerics, PlantDf, StaticNonlinearity, TransferFunction,
};
use jointdf_physics::controllers::{PidParams, SurfaceOrder, VscParams};
use jointdf_physics::robot::{JointModel, RobotParams};
use serde::Serialize;

use crate::Failure;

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

/// Controller parameters (FMU names); each applies to some controller types only.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct ControllerParams {
    /// VSC sliding surface: 1 (FOM, sigma = e' + c e) or 2 (SOM)
    #[arg(long, value_name = "1|2", allow_negative_numbers = true)]
    pub order: Option<i32>,
    /// VSC gain K [N m/(rad/s^order)] (default 10)
    #[arg(long = "K", value_name = "K", allow_negative_numbers = true)]
    pub k: Option<f64>,
    /// Saturation level of the VSC and the PID [N m] (default 10)
    #[arg(
        long = "tau_max",
        alias = "tau-max",
        value_name = "N_M",
        allow_negative_numbers = true
    )]
    pub tau_max: Option<f64>,
    /// FOM surface slope c [1/s] (default 2.5)
    #[arg(long = "c", value_name = "C", allow_negative_numbers = true)]
    pub c: Option<f64>,
    /// SOM damping xi (default 2.5)
    #[arg(long = "xi", value_name = "XI", allow_negative_numbers = true)]
    pub xi: Option<f64>,
    /// SOM natural frequency omega_n [rad/s] (default 10)
    #[arg(
        long = "omega_n",
        alias = "omega-n",
        value_name = "RAD_S",
        allow_negative_numbers = true
    )]
    pub omega_n: Option<f64>,
    /// PID proportional gain (default 50)
    #[arg(long = "Kp", value_name = "KP", allow_negative_numbers = true)]
    pub kp: Option<f64>,
    /// PID integral gain (default 10)
    #[arg(long = "Ki", value_name = "KI", allow_negative_numbers = true)]
    pub ki: Option<f64>,
    /// PID derivative gain (default 20)
    #[arg(long = "Kd", value_name = "KD", allow_negative_numbers = true)]
    pub kd: Option<f64>,
    /// Saturation / dead-zone slope (default 1)
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub slope: Option<f64>,
    /// Saturation output limit (default 1)
    #[arg(long, value_name = "L", allow_negative_numbers = true)]
    pub limit: Option<f64>,
    /// Relay output level M (default 1)
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub level: Option<f64>,
    /// Dead-zone half width / relay hysteresis half width (default 0.1)
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub width: Option<f64>,
}

/// Plant parameters: the arm (Table I), the phenomenon of the joint `--joint`
/// (Tables II-IV), a transfer function, the numerical settings.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct PlantParams {
    /// Joint 1 or 2 (decoupled: its constant diagonal inertia)
    #[arg(
        long,
        value_name = "1|2",
        default_value_t = 2,
        allow_negative_numbers = true
    )]
    pub joint: i64,
    /// Coulomb friction level Kc [N m] (default 5)
    #[arg(long = "Kc", allow_negative_numbers = true)]
    pub kc: Option<f64>,
    /// Viscous friction Bv [N m s/rad] (default 0.5)
    #[arg(long = "Bv", allow_negative_numbers = true)]
    pub bv: Option<f64>,
    /// Static friction level Fs >= Kc [N m] (default Kc)
    #[arg(long = "Fs", allow_negative_numbers = true)]
    pub fs: Option<f64>,
    /// Backlash total free play h [rad] (default 0.018)
    #[arg(long = "h", allow_negative_numbers = true)]
    pub h: Option<f64>,
    /// Backlash restitution eps in [0, 1] (default 0.8)
    #[arg(long = "eps", allow_negative_numbers = true)]
    pub eps: Option<f64>,
    /// Flexible joint stiffness Km [N m/rad] (default 2e4)
    #[arg(long = "Km", allow_negative_numbers = true)]
    pub km: Option<f64>,
    /// Flexible joint motor damping Bm [N m s/rad] (default 1e2)
    #[arg(long = "Bm", allow_negative_numbers = true)]
    pub bm: Option<f64>,
    /// Tip mass of link 1 [kg] (default 0.5)
    #[arg(long = "m1", allow_negative_numbers = true)]
    pub m1: Option<f64>,
    /// Tip mass of link 2 [kg] (default 6.25)
    #[arg(long = "m2", allow_negative_numbers = true)]
    pub m2: Option<f64>,
    /// Length of link 1 [m] (default 1.0)
    #[arg(long = "r1", allow_negative_numbers = true)]
    pub r1: Option<f64>,
    /// Length of link 2 [m] (default 0.8)
    #[arg(long = "r2", allow_negative_numbers = true)]
    pub r2: Option<f64>,
    /// Motor inertia of joint 1 [kg m^2] (default 1)
    #[arg(long = "J1m", allow_negative_numbers = true)]
    pub j1m: Option<f64>,
    /// Motor inertia of joint 2 [kg m^2] (default 1)
    #[arg(long = "J2m", allow_negative_numbers = true)]
    pub j2m: Option<f64>,
    /// Gear inertia of joint 1 [kg m^2] (default 4)
    #[arg(long = "J1g", allow_negative_numbers = true)]
    pub j1g: Option<f64>,
    /// Gear inertia of joint 2 [kg m^2] (default 4)
    #[arg(long = "J2g", allow_negative_numbers = true)]
    pub j2g: Option<f64>,
    /// Numerator of G(s) of the tf plant, highest power first (e.g. 8)
    #[arg(long, value_name = "COEFFS", allow_hyphen_values = true)]
    pub num: Option<String>,
    /// Denominator of G(s) of the tf plant, highest power first (e.g. 1,2,2,1)
    #[arg(long, value_name = "COEFFS", allow_hyphen_values = true)]
    pub den: Option<String>,
    /// Numerical DFs (friction, backlash): relative tolerance on the fundamental
    /// (default 1e-5)
    #[arg(
        long = "rel-tol",
        alias = "rel_tol",
        value_name = "TOL",
        allow_negative_numbers = true
    )]
    pub rel_tol: Option<f64>,
    /// Numerical DFs: torque steps (and samples) per period (default 128)
    #[arg(long, value_name = "N")]
    pub steps_per_period: Option<u32>,
}

// ---------------------------------------------------------------------------------
// Lists.

/// Parses a LIST: comma-separated numbers and ranges `LO:HI:N` / `LO:HI:Nlog`; every
/// value must be finite and > 0.
pub fn parse_list(s: &str, what: &str) -> Result<Vec<f64>, Failure> {
    let mut out = Vec::new();
    for item in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        if item.contains(':') {
            let parts: Vec<&str> = item.split(':').collect();
            let bad = || {
                Failure::usage(format!(
                    "{what}: bad range '{item}' (expected LO:HI:N or LO:HI:Nlog, e.g. 1:100:20log)"
                ))
            };
            if parts.len() != 3 {
                return Err(bad());
            }
            let lo: f64 = parts[0].trim().parse().map_err(|_| bad())?;
            let hi: f64 = parts[1].trim().parse().map_err(|_| bad())?;
            let ns = parts[2].trim();
            let (ns, log) = match ns.strip_suffix("log") {
                Some(n) => (n, true),
                None => (ns, false),
            };
            let n: usize = ns.trim().parse().map_err(|_| bad())?;
            if n == 0 || n > 100_000 {
                return Err(Failure::usage(format!(
                    "{what}: range '{item}' needs 1 to 100000 values"
                )));
            }
            for v in [lo, hi] {
                check_positive(v, what)?;
            }
            if log {
                out.extend(jointdf_df::logspace(lo, hi, n));
            } else if n == 1 {
                out.push(lo);
            } else {
                out.extend((0..n).map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64));
            }
        } else {
            let v: f64 = item
                .parse()
                .map_err(|_| Failure::usage(format!("{what}: '{item}' is not a number")))?;
            check_positive(v, what)?;
            out.push(v);
        }
    }
    if out.is_empty() {
        return Err(Failure::usage(format!("{what}: empty list")));
    }
    if out.len() > 1_000_000 {
        return Err(Failure::usage(format!("{what}: more than 1e6 values")));
    }
    Ok(out)
}

fn check_positive(v: f64, what: &str) -> Result<(), Failure> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Failure::usage(format!(
            "{what}: {v} is not allowed (every value must be finite and > 0)"
        )))
    }
}

fn parse_coeffs(s: &str, what: &str) -> Result<Vec<f64>, Failure> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|t| t.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if !v.is_empty() && v.iter().all(|c| c.is_finite()) => Ok(v),
        _ => Err(Failure::usage(format!(
            "{what}: '{s}' is not a comma-separated list of finite coefficients"
        ))),
    }
}

/// Suggestion for a mistyped name.
fn unknown(kind: &str, given: &str, choices: &[&str]) -> Failure {
    let best = choices
        .iter()
        .map(|c| (strsim::jaro_winkler(given, c), *c))
        .max_by(|a, b| a.0.total_cmp(&b.0));
    let hint = match best {
        Some((score, c)) if score > 0.8 => format!(" (did you mean '{c}'?)"),
        _ => String::new(),
    };
    Failure::usage(format!(
        "unknown {kind} '{given}'{hint}; expected one of: {}",
        choices.join(", ")
    ))
}

// ---------------------------------------------------------------------------------
// Builders shared with `predict`.

pub const CONTROLLER_TYPES: [&str; 6] = [
    "vsc",
    "pid",
    "saturation",
    "relay",
    "relay-hysteresis",
    "dead-zone",
];
pub const PLANT_MODELS: [&str; 6] = [
    "rigid",
    "friction",
    "friction-imposed",
    "backlash",
    "flexible",
    "tf",
];

/// Rejects parameters given for a controller type they do not apply to.
fn reject_unused(kind: &str, given: &[(&str, bool)], allowed: &[&str]) -> Result<(), Failure> {
    for (name, set) in given {
        if *set && !allowed.contains(name) {
            return Err(Failure::usage(format!(
                "--{name} does not apply to a {kind} (its parameters: {})",
                allowed
                    .iter()
                    .map(|a| format!("--{a}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            )));
        }
    }
    Ok(())
}

/// The controller DF of type `kind` with the given parameters (defaults: MODEL.md).
pub fn build_controller(kind: &str, p: &ControllerParams) -> Result<ControllerDf, Failure> {
    let given = [
        ("order", p.order.is_some()),
        ("K", p.k.is_some()),
        ("tau_max", p.tau_max.is_some()),
        ("c", p.c.is_some()),
        ("xi", p.xi.is_some()),
        ("omega_n", p.omega_n.is_some()),
        ("Kp", p.kp.is_some()),
        ("Ki", p.ki.is_some()),
        ("Kd", p.kd.is_some()),
        ("slope", p.slope.is_some()),
        ("limit", p.limit.is_some()),
        ("level", p.level.is_some()),
        ("width", p.width.is_some()),
    ];
    let c = match kind {
        "vsc" => {
            reject_unused(
                "VSC",
                &given,
                &["order", "K", "tau_max", "c", "xi", "omega_n"],
            )?;
            let d = VscParams::default();
            let order = match p.order.unwrap_or(1) {
                1 => SurfaceOrder::First,
                2 => SurfaceOrder::Second,
                o => {
                    return Err(Failure::usage(format!(
                        "--order {o}: the sliding surface order is 1 (FOM) or 2 (SOM)"
                    )));
                }
            };
            ControllerDf::Vsc(VscParams {
                order,
                k: p.k.unwrap_or(d.k),
                tau_max: p.tau_max.unwrap_or(d.tau_max),
                c: p.c.unwrap_or(d.c),
                xi: p.xi.unwrap_or(d.xi),
                omega_n: p.omega_n.unwrap_or(d.omega_n),
            })
        }
        "pid" => {
            reject_unused("PID", &given, &["Kp", "Ki", "Kd", "tau_max"])?;
            let d = PidParams::default();
            ControllerDf::Pid(PidParams {
                kp: p.kp.unwrap_or(d.kp),
                ki: p.ki.unwrap_or(d.ki),
                kd: p.kd.unwrap_or(d.kd),
                tau_max: p.tau_max.unwrap_or(d.tau_max),
            })
        }
        "saturation" => {
            reject_unused("saturation", &given, &["slope", "limit"])?;
            ControllerDf::Static(StaticNonlinearity::Saturation {
                slope: p.slope.unwrap_or(1.0),
                limit: p.limit.unwrap_or(1.0),
            })
        }
        "relay" => {
            reject_unused("relay", &given, &["level"])?;
            ControllerDf::Static(StaticNonlinearity::Relay {
                level: p.level.unwrap_or(1.0),
            })
        }
        "relay-hysteresis" => {
            reject_unused("relay with hysteresis", &given, &["level", "width"])?;
            ControllerDf::Static(StaticNonlinearity::RelayHysteresis {
                level: p.level.unwrap_or(1.0),
                width: p.width.unwrap_or(0.1),
            })
        }
        "dead-zone" => {
            reject_unused("dead zone", &given, &["slope", "width"])?;
            ControllerDf::Static(StaticNonlinearity::DeadZone {
                slope: p.slope.unwrap_or(1.0),
                width: p.width.unwrap_or(0.1),
            })
        }
        other => return Err(unknown("controller type", other, &CONTROLLER_TYPES)),
    };
    c.validate()
        .map_err(|e| Failure::usage(format!("invalid controller parameter: {e}")))?;
    Ok(c)
}

/// The plant DF of model `model` at joint `p.joint` (defaults: MODEL.md).
pub fn build_plant(model: &str, p: &PlantParams) -> Result<PlantDf, Failure> {
    if !PLANT_MODELS.contains(&model) {
        return Err(unknown("plant model", model, &PLANT_MODELS));
    }
    let phen = [
        ("Kc", p.kc.is_some()),
        ("Bv", p.bv.is_some()),
        ("Fs", p.fs.is_some()),
        ("h", p.h.is_some()),
        ("eps", p.eps.is_some()),
        ("Km", p.km.is_some()),
        ("Bm", p.bm.is_some()),
        ("num", p.num.is_some()),
        ("den", p.den.is_some()),
    ];
    let allowed: &[&str] = match model {
        "rigid" => &[],
        "friction" => &["Kc", "Bv", "Fs"],
        "friction-imposed" => &["Kc", "Bv"],
        "backlash" => &["h", "eps"],
        "flexible" => &["Km", "Bm"],
        _ => &["num", "den"],
    };
    reject_unused(&format!("{model} plant"), &phen, allowed)?;
    if model == "tf" {
        let (Some(num), Some(den)) = (&p.num, &p.den) else {
            return Err(Failure::usage(
                "--model tf needs --num and --den (coefficients, highest power first)",
            ));
        };
        let g = TransferFunction::new(parse_coeffs(num, "--num")?, parse_coeffs(den, "--den")?);
        g.validate()
            .map_err(|e| Failure::usage(format!("invalid parameter: {e}")))?;
        return Ok(PlantDf::Linear(g));
    }
    let joint = match p.joint {
        1 | 2 => (p.joint - 1) as usize,
        j => {
            return Err(Failure::usage(format!(
                "--joint {j}: the arm has joints 1 and 2"
            )));
        }
    };
    let mut r = RobotParams::default();
    let set = |dst: &mut f64, v: Option<f64>| {
        if let Some(v) = v {
            *dst = v;
        }
    };
    set(&mut r.m1, p.m1);
    set(&mut r.m2, p.m2);
    set(&mut r.r1, p.r1);
    set(&mut r.r2, p.r2);
    set(&mut r.j1m, p.j1m);
    set(&mut r.j2m, p.j2m);
    set(&mut r.j1g, p.j1g);
    set(&mut r.j2g, p.j2g);
    r.decoupled = true;
    let jp = &mut r.joints[joint];
    jp.model = match model {
        "rigid" => JointModel::Rigid,
        "friction" | "friction-imposed" => JointModel::Friction,
        "backlash" => JointModel::Backlash,
        _ => JointModel::Flexible,
    };
    set(&mut jp.kc, p.kc);
    set(&mut jp.bv, p.bv);
    // Fs defaults to Kc (the paper's pure Coulomb case).
    jp.fs = p.fs.unwrap_or(jp.kc);
    set(&mut jp.h, p.h);
    set(&mut jp.eps, p.eps);
    set(&mut jp.km, p.km);
    set(&mut jp.bm, p.bm);
    r.validate().map_err(|e| Failure::usage(e.to_string()))?;
    let d = Numerics::default();
    let numerics = Numerics {
        rel_tol: p.rel_tol.unwrap_or(d.rel_tol),
        steps_per_period: p.steps_per_period.unwrap_or(d.steps_per_period),
        ..d
    };
    if !(numerics.rel_tol.is_finite() && numerics.rel_tol >= 1e-12 && numerics.rel_tol <= 0.1) {
        return Err(Failure::usage(format!(
            "--rel-tol {}: must be in [1e-12, 0.1]",
            numerics.rel_tol
        )));
    }
    if !(8..=65536).contains(&numerics.steps_per_period) {
        return Err(Failure::usage(format!(
            "--steps-per-period {}: must be in [8, 65536]",
            numerics.steps_per_period
        )));
    }
    if model == "friction-imposed" {
        let jp = &r.joints[joint];
        return Ok(PlantDf::FrictionImposed {
            j: link_inertia(&r, joint) + motor_inertia(&r, joint),
            kc: jp.kc,
            bv: jp.bv,
        });
    }
    PlantDf::from_robot_with(&r, joint, numerics).map_err(|e| Failure::usage(e.to_string()))
}

/// One-line description of a controller.
pub fn describe_controller(c: &ControllerDf) -> String {
    match c {
        ControllerDf::Vsc(v) => match v.order {
            SurfaceOrder::First => format!(
                "FOM-VSC (K = {}, tau_max = {} N m, c = {} 1/s)",
                fmt_num(v.k),
                fmt_num(v.tau_max),
                fmt_num(v.c)
            ),
            SurfaceOrder::Second => format!(
                "SOM-VSC (K = {}, tau_max = {} N m, xi = {}, omega_n = {} rad/s)",
                fmt_num(v.k),
                fmt_num(v.tau_max),
                fmt_num(v.xi),
                fmt_num(v.omega_n)
            ),
        },
        ControllerDf::Pid(p) => format!(
            "PID (Kp = {}, Ki = {}, Kd = {}, tau_max = {} N m)",
            fmt_num(p.kp),
            fmt_num(p.ki),
            fmt_num(p.kd),
            fmt_num(p.tau_max)
        ),
        ControllerDf::Static(nl) => match *nl {
            StaticNonlinearity::Saturation { slope, limit } => format!(
                "saturation (slope {}, limit {})",
                fmt_num(slope),
                fmt_num(limit)
            ),
            StaticNonlinearity::Relay { level } => format!("ideal relay (M = {})", fmt_num(level)),
            StaticNonlinearity::RelayHysteresis { level, width } => format!(
                "relay with hysteresis (M = {}, width {})",
                fmt_num(level),
                fmt_num(width)
            ),
            StaticNonlinearity::DeadZone { slope, width } => format!(
                "dead zone (slope {}, half width {})",
                fmt_num(slope),
                fmt_num(width)
            ),
        },
    }
}

/// One-line description of a plant.
pub fn describe_plant(p: &PlantDf, joint: i64) -> String {
    match p {
        PlantDf::Rigid { j } => format!("joint {joint} rigid (J = {} kg m^2)", fmt_num(*j)),
        PlantDf::FrictionImposed { j, kc, bv } => format!(
            "joint {joint} friction under imposed motion (J = {} kg m^2, Kc = {} N m, Bv = {} N m s/rad)",
            fmt_num(*j),
            fmt_num(*kc),
            fmt_num(*bv)
        ),
        PlantDf::Friction { j, kc, bv, fs, .. } => format!(
            "joint {joint} friction (J = {} kg m^2, Kc = {} N m, Bv = {} N m s/rad, Fs = {} N m)",
            fmt_num(*j),
            fmt_num(*kc),
            fmt_num(*bv),
            fmt_num(*fs)
        ),
        PlantDf::Backlash {
            j_link,
            j_motor,
            h,
            eps,
            ..
        } => format!(
            "joint {joint} backlash (L = {} kg m^2, J_M = {} kg m^2, h = {} rad, eps = {})",
            fmt_num(*j_link),
            fmt_num(*j_motor),
            fmt_num(*h),
            fmt_num(*eps)
        ),
        PlantDf::Flexible {
            j_motor,
            j_link,
            km,
            bm,
        } => format!(
            "joint {joint} flexible (L = {} kg m^2, J_M = {} kg m^2, Km = {} N m/rad, Bm = {} N m s/rad)",
            fmt_num(*j_link),
            fmt_num(*j_motor),
            fmt_num(*km),
            fmt_num(*bm)
        ),
        PlantDf::Linear(g) => format!(
            "linear plant G(s) = [{}] / [{}]",
            join(&g.num),
            join(&g.den)
        ),
    }
}

/// A short description of a plant, for chart titles.
pub fn short_plant(p: &PlantDf, joint: i64) -> String {
    match p {
        PlantDf::Rigid { j } => format!("joint {joint} rigid (J = {} kg m²)", fmt_num(*j)),
        PlantDf::FrictionImposed { kc, bv, .. } => format!(
            "joint {joint} friction, imposed motion (Kc = {}, Bv = {})",
            fmt_num(*kc),
            fmt_num(*bv)
        ),
        PlantDf::Friction { kc, bv, fs, .. } => format!(
            "joint {joint} friction (Kc = {}, Bv = {}, Fs = {})",
            fmt_num(*kc),
            fmt_num(*bv),
            fmt_num(*fs)
        ),
        PlantDf::Backlash { h, eps, .. } => format!(
            "joint {joint} backlash (h = {} rad, eps = {})",
            fmt_num(*h),
            fmt_num(*eps)
        ),
        PlantDf::Flexible { km, bm, .. } => format!(
            "joint {joint} flexible (Km = {}, Bm = {})",
            fmt_num(*km),
            fmt_num(*bm)
        ),
        PlantDf::Linear(g) => format!("G(s) = [{}] / [{}]", join(&g.num), join(&g.den)),
    }
}

fn join(v: &[f64]) -> String {
    v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
}

/// Table cell: 6 significant digits, right-aligned in 13 characters.
pub fn cell(v: f64) -> String {
    if v.is_nan() {
        return format!("{:>13}", "-");
    }
    let a = v.abs();
    let s = if v == 0.0 {
        "0".to_string()
    } else if (1e-3..1e6).contains(&a) {
        let digits = (5 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.5e}")
    };
    format!("{s:>13}")
}

pub fn write_or_fail(
    path: &std::path::Path,
    svg: Result<String, charts::ChartError>,
) -> Result<(), Failure> {
    let svg = svg.map_err(Failure::run)?;
    charts::write_svg(path, &svg).map_err(Failure::run)
}

pub fn print_json<T: Serialize>(v: &T) -> Result<(), Failure> {
    let s = serde_json::to_string_pretty(v).map_err(Failure::run)?;
    println!("{s}");
    Ok(())
}

fn family(out: &OutputArgs, n_w: usize) -> Result<Family, Failure> {
    match out.curves_over.as_deref() {
        None => Ok(if n_w > 1 {
            Family::OverFrequency
        } else {
            Family::OverAmplitude
        }),
        Some("w") => Ok(Family::OverFrequency),
        Some("a") => Ok(Family::OverAmplitude),
        Some(o) => Err(Failure::usage(format!(
            "--curves-over {o}: expected w (one curve per amplitude) or a (one per frequency)"
        ))),
    }
}

fn range_note(v: &[f64], unit: &str, name: &str) -> String {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!(
        "curves over {name} = {}…{} {unit}; ○ marks the {name} = {} end",
        fmt_num(lo),
        fmt_num(hi),
        fmt_num(lo)
    )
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
    let points: Vec<PlantPointOut> = map
        .points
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
        .collect();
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
        println!(
            "# N_p(a, w) of the decoupled {}: torque T cos(w t) in, link position out",
            describe_plant(&plant, cmd.params.joint)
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
        for p in &points {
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
