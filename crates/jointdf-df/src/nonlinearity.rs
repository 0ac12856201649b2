//! Static (memoryless, or hysteretic) nonlinearities and their describing functions, for
//! the generic loop "static nonlinearity + linear transfer function" (the textbook
//! setting, and python-control's).

use crate::complex::Complex;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Describing function of the unit saturation (slope 1, limit 1) for an input amplitude
/// `x`: 1 for `x <= 1`, else `(2/pi) (asin(1/x) + (1/x) sqrt(1 - 1/x^2))`.
pub fn n_sat(x: f64) -> f64 {
    let x = x.abs();
    if x <= 1.0 {
        1.0
    } else {
        let r = 1.0 / x;
        (2.0 / PI) * (r.asin() + r * (1.0 - r * r).sqrt())
    }
}

/// A static nonlinearity `y = f(x)` (the relay with hysteresis also depends on the
/// direction of `x`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum StaticNonlinearity {
    /// `y = clamp(slope x, -limit, limit)`.
    Saturation {
        /// Slope in the linear range.
        slope: f64,
        /// Output limit (> 0).
        limit: f64,
    },
    /// Ideal relay `y = level sgn(x)`: `N(a) = 4 level / (pi a)`.
    Relay {
        /// Output level `M`.
        level: f64,
    },
    /// Relay with hysteresis: switches to `+level` when `x` rises through `+width`, to
    /// `-level` when it falls through `-width`:
    /// `N(a) = (4 level / (pi a)) e^{-j asin(width / a)}` for `a > width`, 0 below.
    RelayHysteresis {
        /// Output level.
        level: f64,
        /// Half width of the hysteresis loop.
        width: f64,
    },
    /// Dead zone: `y = slope (x - width sgn x)` for `|x| > width`, 0 inside:
    /// `N(a) = slope (1 - n_sat(a / width))`.
    DeadZone {
        /// Slope outside the dead zone.
        slope: f64,
        /// Half width of the dead zone.
        width: f64,
    },
}

impl StaticNonlinearity {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        let ok = |v: f64, pos: bool| v.is_finite() && (!pos || v > 0.0);
        let good = match *self {
            StaticNonlinearity::Saturation { slope, limit } => ok(slope, false) && ok(limit, true),
            StaticNonlinearity::Relay { level } => ok(level, false),
            StaticNonlinearity::RelayHysteresis { level, width } => {
                ok(level, false) && ok(width, true)
            }
            StaticNonlinearity::DeadZone { slope, width } => ok(slope, false) && ok(width, true),
        };
        if good {
            Ok(())
        } else {
            Err(format!("invalid static nonlinearity {self:?}"))
        }
    }

    /// Describing function `N(a)` (closed form).
    pub fn df(&self, a: f64) -> Complex {
        let a = a.abs();
        match *self {
            StaticNonlinearity::Saturation { slope, limit } => {
                if slope == 0.0 {
                    Complex::ZERO
                } else {
                    Complex::real(slope * n_sat(slope.abs() * a / limit))
                }
            }
            StaticNonlinearity::Relay { level } => Complex::real(4.0 * level / (PI * a)),
            StaticNonlinearity::RelayHysteresis { level, width } => {
                if a <= width {
                    Complex::ZERO
                } else {
                    Complex::polar(4.0 * level / (PI * a), -(width / a).asin())
                }
            }
            StaticNonlinearity::DeadZone { slope, width } => {
                Complex::real(slope * (1.0 - n_sat(a / width)))
            }
        }
    }

    /// Output for the input `x` moving with velocity `dx` (the direction matters for the
    /// hysteresis only; on the descending branch `dx < 0`). For the relay with
    /// hysteresis this is the output on a symmetric oscillation of amplitude `> width`
    /// (below it the relay never switches and holds its output).
    pub fn output(&self, x: f64, dx: f64) -> f64 {
        match *self {
            StaticNonlinearity::Saturation { slope, limit } => (slope * x).clamp(-limit, limit),
            StaticNonlinearity::Relay { level } => {
                if x > 0.0 {
                    level
                } else if x < 0.0 {
                    -level
                } else {
                    0.0
                }
            }
            StaticNonlinearity::RelayHysteresis { level, width } => {
                // On a symmetric oscillation of amplitude > width: rising branch is -level
                // until x > width; falling branch +level until x < -width.
                if dx >= 0.0 {
                    if x > width { level } else { -level }
                } else if x < -width {
                    -level
                } else {
                    level
                }
            }
            StaticNonlinearity::DeadZone { slope, width } => {
                if x > width {
                    slope * (x - width)
                } else if x < -width {
                    slope * (x + width)
                } else {
                    0.0
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harmonic::fourier_coefficient;

    fn numerical(nl: &StaticNonlinearity, a: f64) -> Complex {
        let p = 2.0 * PI;
        fourier_coefficient(|t| nl.output(a * t.cos(), -a * t.sin()), p, 1, &[PI], 1e-12) / a
    }

    #[test]
    fn closed_forms_match_harmonic_analysis() {
        let cases = [
            StaticNonlinearity::Saturation {
                slope: 2.0,
                limit: 1.5,
            },
            StaticNonlinearity::Relay { level: 1.3 },
            StaticNonlinearity::RelayHysteresis {
                level: 1.0,
                width: 0.4,
            },
            StaticNonlinearity::DeadZone {
                slope: 1.5,
                width: 0.3,
            },
        ];
        for nl in &cases {
            for &a in &[0.2, 0.5, 0.75, 1.0, 2.0, 7.0] {
                if matches!(nl, StaticNonlinearity::RelayHysteresis { width, .. } if a <= *width) {
                    // No switching: constant output, N = 0 (the branch model below does not apply).
                    assert_eq!(nl.df(a), Complex::ZERO);
                    continue;
                }
                let exact = nl.df(a);
                let num = numerical(nl, a);
                let err = (exact - num).abs() / exact.abs().max(1e-3);
                assert!(
                    err < 1e-8,
                    "{nl:?} a = {a}: closed {exact:?} numerical {num:?}"
                );
            }
        }
    }
}
