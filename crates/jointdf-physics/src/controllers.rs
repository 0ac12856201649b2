//! The joint controllers of the paper (sec. 3, Fig. 4) and a PID for comparison.
//!
//! Error convention (docs/model.md sec. 3): `e = q_ref - q`, `e' = dq_ref - dq`,
//! `e'' = ddq_ref - ddq`. Every controller output is saturated at `tau_max`.

use serde::{Deserialize, Serialize};

/// Symmetric saturation `clamp(x, -limit, limit)`; NaN stays NaN.
pub fn sat(x: f64, limit: f64) -> f64 {
    if x > limit {
        limit
    } else if x < -limit {
        -limit
    } else {
        x
    }
}

/// Order of the VSC sliding surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SurfaceOrder {
    /// FOM, eq. (5a): `sigma = e' + c e`.
    First,
    /// SOM, eq. (5b): `sigma = e'' + 2 xi w_n e' + w_n^2 e`.
    Second,
}

impl SurfaceOrder {
    /// From the FMU's Integer parameter `order` (1 or 2).
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            1 => Some(Self::First),
            2 => Some(Self::Second),
            _ => None,
        }
    }

    /// The FMU's Integer code of this order.
    pub fn code(self) -> i32 {
        match self {
            Self::First => 1,
            Self::Second => 2,
        }
    }
}

/// Variable structure controller parameters (defaults: Fig. 5 of the paper).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VscParams {
    pub order: SurfaceOrder,
    pub k: f64,
    pub tau_max: f64,
    pub c: f64,
    pub xi: f64,
    pub omega_n: f64,
}

impl Default for VscParams {
    fn default() -> Self {
        Self {
            order: SurfaceOrder::First,
            k: 10.0,
            tau_max: 10.0,
            c: 2.5,
            xi: 2.5,
            omega_n: 10.0,
        }
    }
}

/// The tracking error and its first two derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorSignals {
    pub e: f64,
    pub de: f64,
    pub dde: f64,
}

impl ErrorSignals {
    /// `e = q_ref - q` and its derivatives.
    pub fn new(reference: [f64; 3], measured: [f64; 3]) -> Self {
        Self {
            e: reference[0] - measured[0],
            de: reference[1] - measured[1],
            dde: reference[2] - measured[2],
        }
    }
}

/// A parameter that fails validation, named as in the FMU's variable table.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    pub name: &'static str,
    pub message: String,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ParamError {}

fn check(name: &'static str, value: f64, ok: bool, rule: &str) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError {
            name,
            message: format!("{name} = {value} is invalid: it must be {rule}"),
        })
    }
}

impl VscParams {
    /// Rejects non-finite or physically meaningless gains.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("K", self.k, self.k >= 0.0, "finite and >= 0")?;
        check(
            "tau_max",
            self.tau_max,
            self.tau_max > 0.0,
            "finite and > 0",
        )?;
        check("c", self.c, true, "finite")?;
        check("xi", self.xi, true, "finite")?;
        check("omega_n", self.omega_n, true, "finite")
    }

    /// Sliding surface value, eq. (5a) or (5b).
    pub fn sigma(&self, err: ErrorSignals) -> f64 {
        match self.order {
            SurfaceOrder::First => err.de + self.c * err.e,
            SurfaceOrder::Second => {
                err.dde
                    + 2.0 * self.xi * self.omega_n * err.de
                    + self.omega_n * self.omega_n * err.e
            }
        }
    }

    /// Control torque `sat(K sigma, tau_max)`.
    pub fn tau(&self, err: ErrorSignals) -> f64 {
        sat(self.k * self.sigma(err), self.tau_max)
    }
}

/// PID parameters (defaults: a linearly stable tuning for the decoupled joint 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PidParams {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub tau_max: f64,
}

impl Default for PidParams {
    fn default() -> Self {
        Self {
            kp: 50.0,
            ki: 10.0,
            kd: 20.0,
            tau_max: 10.0,
        }
    }
}

impl PidParams {
    /// Rejects non-finite gains and a non-positive saturation level.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("Kp", self.kp, true, "finite")?;
        check("Ki", self.ki, true, "finite")?;
        check("Kd", self.kd, true, "finite")?;
        check(
            "tau_max",
            self.tau_max,
            self.tau_max > 0.0,
            "finite and > 0",
        )
    }
}

/// PID with its integral state. The error is held constant over a communication step
/// (zero-order hold), so the integral advances exactly by `e h`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pid {
    pub integral: f64,
}

impl Pid {
    /// `sat(Kp e + Ki int(e) + Kd e', tau_max)`.
    pub fn tau(&self, p: &PidParams, err: ErrorSignals) -> f64 {
        sat(
            p.kp * err.e + p.ki * self.integral + p.kd * err.de,
            p.tau_max,
        )
    }

    /// Advance the integral over a step of length `h` with `e` held.
    pub fn advance(&mut self, e: f64, h: f64) {
        self.integral += e * h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_is_symmetric_and_exact_inside() {
        assert_eq!(sat(3.0, 10.0), 3.0);
        assert_eq!(sat(30.0, 10.0), 10.0);
        assert_eq!(sat(-30.0, 10.0), -10.0);
        assert!(sat(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn surfaces_follow_eq_5() {
        let err = ErrorSignals {
            e: 0.1,
            de: -0.2,
            dde: 0.3,
        };
        let fom = VscParams::default();
        assert!((fom.sigma(err) - (-0.2 + 2.5 * 0.1)).abs() < 1e-15);
        let som = VscParams {
            order: SurfaceOrder::Second,
            ..VscParams::default()
        };
        assert!((som.sigma(err) - (0.3 + 2.0 * 2.5 * 10.0 * -0.2 + 100.0 * 0.1)).abs() < 1e-12);
        assert!((som.tau(err) - 10.0 * som.sigma(err)).abs() < 1e-15);
        let far = ErrorSignals { e: 1.0, ..err };
        assert_eq!(som.tau(far), 10.0);
    }

    #[test]
    fn validation_names_the_parameter() {
        let bad = VscParams {
            tau_max: -1.0,
            ..VscParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().name, "tau_max");
        let bad = PidParams {
            kd: f64::NAN,
            ..PidParams::default()
        };
        assert_eq!(bad.validate().unwrap_err().name, "Kd");
    }
}
