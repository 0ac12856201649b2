//! Parameters of the 2R arm and their validation.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The phenomenon at one joint (docs/model.md sec. 2). The discriminants are the FMU's
/// Integer codes of `model1`, `model2`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointModel {
    /// Rigid transmission: motor and gear inertia add to the link's diagonal inertia.
    Rigid = 0,
    /// Rigid transmission with Coulomb + viscous friction and stiction.
    Friction = 1,
    /// Free play `h` between motor and link with impacts of restitution `eps`.
    Backlash = 2,
    /// Spring `Km` between motor and link, damper `Bm` on the motor velocity.
    Flexible = 3,
}

impl JointModel {
    /// The model for an FMU Integer code (0 rigid, 1 friction, 2 backlash, 3 flexible).
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(Self::Rigid),
            1 => Some(Self::Friction),
            2 => Some(Self::Backlash),
            3 => Some(Self::Flexible),
            _ => None,
        }
    }

    /// The FMU Integer code of this model.
    pub fn code(self) -> i32 {
        self as i32
    }

    /// Whether the motor is a separate body (backlash, flexible) rather than locked to
    /// the link (rigid, friction).
    pub fn has_separate_motor(self) -> bool {
        matches!(self, Self::Backlash | Self::Flexible)
    }
}

/// Parameters of one joint. All of them are always present (and validated); each model
/// uses its own subset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointParams {
    /// Phenomenon at this joint.
    pub model: JointModel,
    /// Coulomb friction level `K` (N m) (friction), FMU `Kc1`, `Kc2`.
    pub kc: f64,
    /// Viscous friction `B` (N m s/rad) (friction), FMU `Bv1`, `Bv2`.
    pub bv: f64,
    /// Static friction level `Fs >= K` (N m) (friction), FMU `Fs1`, `Fs2`.
    pub fs: f64,
    /// Total free play `h` (rad) (backlash), FMU `h1`, `h2`.
    pub h: f64,
    /// Restitution coefficient `eps` in `[0, 1]` (backlash), FMU `eps1`, `eps2`.
    pub eps: f64,
    /// Transmission stiffness `Km` (N m/rad) (flexible), FMU `Km1`, `Km2`.
    pub km: f64,
    /// Motor damping `Bm` (N m s/rad) on the motor velocity (flexible), FMU `Bm1`, `Bm2`.
    pub bm: f64,
}

impl Default for JointParams {
    /// Tables II-IV of the paper, `Fs = K`, model rigid.
    fn default() -> Self {
        JointParams {
            model: JointModel::Rigid,
            kc: 5.0,
            bv: 0.5,
            fs: 5.0,
            h: 0.018,
            eps: 0.8,
            km: 2e4,
            bm: 1e2,
        }
    }
}

/// Settings of the internal integrator (embedded Dormand–Prince 5(4)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverParams {
    /// Relative tolerance, in `(0, 0.1)`. FMU `rtol`.
    pub rtol: f64,
    /// Absolute tolerance, `> 0`. FMU `atol`.
    pub atol: f64,
    /// Largest internal step (s), `> 0`. FMU `h_max`.
    pub h_max: f64,
    /// Internal steps (trial steps and located events) allowed per
    /// [`Robot::advance`](super::Robot::advance) call, `>= 1`. FMU `max_steps`.
    pub max_steps: u32,
}

impl Default for SolverParams {
    /// `rtol = 1e-8`, `atol = 1e-10`, `h_max = 1e-2` s, `max_steps = 100_000`.
    fn default() -> Self {
        SolverParams {
            rtol: 1e-8,
            atol: 1e-10,
            h_max: 1e-2,
            max_steps: 100_000,
        }
    }
}

/// All parameters of the Robot2R model (docs/model.md sec. 1-2), on the joint side, SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotParams {
    /// Tip mass of link 1 (kg). FMU `m1`.
    pub m1: f64,
    /// Tip mass of link 2 (kg). FMU `m2`.
    pub m2: f64,
    /// Length of link 1 (m). FMU `r1`.
    pub r1: f64,
    /// Length of link 2 (m). FMU `r2`.
    pub r2: f64,
    /// Motor inertia of joint 1 (kg m^2). FMU `J1m`.
    pub j1m: f64,
    /// Motor inertia of joint 2 (kg m^2). FMU `J2m`.
    pub j2m: f64,
    /// Gear inertia of joint 1 (kg m^2). FMU `J1g`.
    pub j1g: f64,
    /// Gear inertia of joint 2 (kg m^2). FMU `J2g`.
    pub j2g: f64,
    /// Gravity (m/s^2) (0: horizontal plane). FMU `g`.
    pub g: f64,
    /// Joint 1 and joint 2.
    pub joints: [JointParams; 2],
    /// The describing function's decoupled plant: no `c`, no `g`, constant diagonal
    /// inertia. FMU `decoupled`.
    pub decoupled: bool,
    /// Initial link angles (rad). FMU `q1_0`, `q2_0`.
    pub q0: [f64; 2],
    /// Initial link velocities (rad/s). FMU `dq1_0`, `dq2_0`.
    pub dq0: [f64; 2],
    /// Internal solver settings.
    pub solver: SolverParams,
}

impl Default for RobotParams {
    /// docs/model.md defaults: Table I (m1 = 0.5, m2 = 6.25 kg, r1 = 1.0, r2 = 0.8 m,
    /// Jim = 1.0, Jig = 4.0 kg m^2), Tables II-IV for the joints, g = 0, both joints
    /// rigid, coupled, at rest at q = 0; solver `rtol = 1e-8`, `atol = 1e-10`,
    /// `h_max = 1e-2`, `max_steps = 100_000`.
    fn default() -> Self {
        RobotParams {
            m1: 0.5,
            m2: 6.25,
            r1: 1.0,
            r2: 0.8,
            j1m: 1.0,
            j2m: 1.0,
            j1g: 4.0,
            j2g: 4.0,
            g: 0.0,
            joints: [JointParams::default(), JointParams::default()],
            decoupled: false,
            q0: [0.0; 2],
            dq0: [0.0; 2],
            solver: SolverParams::default(),
        }
    }
}

/// A parameter that fails validation.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The docs/fmus.md variable name, e.g. `"eps2"`, `"m1"`, `"Fs1"`, `"rtol"`.
    pub name: &'static str,
    /// What is wrong, e.g. `"eps2 = 1.5 is outside [0, 1]"`.
    pub message: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid parameter {}: {}", self.name, self.message)
    }
}

impl std::error::Error for ParamError {}

fn err(name: &'static str, message: String) -> ParamError {
    ParamError { name, message }
}

fn finite(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(err(name, format!("{name} = {v} is not finite")))
    }
}

fn positive(name: &'static str, v: f64) -> Result<(), ParamError> {
    finite(name, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(err(name, format!("{name} = {v} must be > 0")))
    }
}

fn non_negative(name: &'static str, v: f64) -> Result<(), ParamError> {
    finite(name, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(err(name, format!("{name} = {v} must be >= 0")))
    }
}

const JOINT_NAMES: [[&str; 2]; 7] = [
    ["Kc1", "Kc2"],
    ["Bv1", "Bv2"],
    ["Fs1", "Fs2"],
    ["h1", "h2"],
    ["eps1", "eps2"],
    ["Km1", "Km2"],
    ["Bm1", "Bm2"],
];

impl JointParams {
    /// Validates joint `index` (0 or 1; names end in `index + 1`).
    fn validate(&self, index: usize) -> Result<(), ParamError> {
        let i = index.min(1);
        let [kc, bv, fs, h, eps, km, bm] = JOINT_NAMES.map(|n| n[i]);
        non_negative(kc, self.kc)?;
        non_negative(bv, self.bv)?;
        non_negative(fs, self.fs)?;
        if self.fs < self.kc {
            return Err(err(
                fs,
                format!(
                    "{fs} = {} is below {kc} = {} (the static level must be >= the Coulomb level)",
                    self.fs, self.kc
                ),
            ));
        }
        non_negative(h, self.h)?;
        finite(eps, self.eps)?;
        if !(0.0..=1.0).contains(&self.eps) {
            return Err(err(eps, format!("{eps} = {} is outside [0, 1]", self.eps)));
        }
        positive(km, self.km)?;
        non_negative(bm, self.bm)?;
        Ok(())
    }
}

impl RobotParams {
    /// Checks every parameter: every float finite; masses, lengths and inertias `> 0`;
    /// `0 <= eps <= 1`, `h >= 0`, `Kc >= 0`, `Bv >= 0`, `Fs >= Kc`, `Km > 0`, `Bm >= 0`
    /// (for both joints whatever their model); `rtol` in `(0, 0.1)`, `atol > 0`,
    /// `h_max > 0`, `max_steps >= 1`; `g`, `q0`, `dq0` finite (any sign). The first
    /// failure is returned, named as in docs/fmus.md.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("m1", self.m1)?;
        positive("m2", self.m2)?;
        positive("r1", self.r1)?;
        positive("r2", self.r2)?;
        positive("J1m", self.j1m)?;
        positive("J2m", self.j2m)?;
        positive("J1g", self.j1g)?;
        positive("J2g", self.j2g)?;
        finite("g", self.g)?;
        for (i, j) in self.joints.iter().enumerate() {
            j.validate(i)?;
        }
        finite("q1_0", self.q0[0])?;
        finite("q2_0", self.q0[1])?;
        finite("dq1_0", self.dq0[0])?;
        finite("dq2_0", self.dq0[1])?;
        let s = &self.solver;
        finite("rtol", s.rtol)?;
        if !(s.rtol > 0.0 && s.rtol < 0.1) {
            return Err(err(
                "rtol",
                format!("rtol = {} is outside (0, 0.1)", s.rtol),
            ));
        }
        positive("atol", s.atol)?;
        positive("h_max", s.h_max)?;
        if s.max_steps < 1 {
            return Err(err(
                "max_steps",
                format!("max_steps = {} must be >= 1", s.max_steps),
            ));
        }
        Ok(())
    }
}
