//! Controller describing functions `N_c(a, w)` (docs/model.md sec. 4).
//!
//! Input `e(t) = a cos(w t)`, `N_c = T1 / a` with `T1` the first Fourier coefficient of the
//! controller output (see [`crate::harmonic`]).
//!
//! # Closed forms
//!
//! Both VSCs and the PID are a linear filter followed by the saturation at `tau_max`:
//!
//! * VSC: `tau = sat(K sigma)`, `sigma = P(d/dt) e` with `P(s) = s + c` (FOM) or
//!   `s^2 + 2 xi w_n s + w_n^2` (SOM). For `e = a cos(w t)`, `K sigma` is the sinusoid
//!   `Re(K P(jw) a e^{jwt})` of amplitude `K |P(jw)| a`, and the saturation of a
//!   sinusoid of amplitude `X` (unit slope, limit `L`) has the fundamental
//!   `X n_sat(X / L)` in phase with it, so exactly
//!   `N_c = K P(jw) n_sat(K |P(jw)| a / tau_max)`.
//!   (The paper's printed 6b/7b are wrong and are not used.)
//! * PID: `tau = sat(Kp e + Ki int e + Kd e')`. In a symmetric oscillation the integral
//!   is `(a / w) sin(w t)` (no DC: the DF's assumption), and the physics' PID has no
//!   anti-windup, so the integral does not depend on the saturation and the same
//!   argument gives `N_c = C(jw) n_sat(|C(jw)| a / tau_max)`,
//!   `C(jw) = Kp + j (Kd w - Ki / w)`: `C(jw)` itself in the linear range
//!   `|C(jw)| a <= tau_max`.
//!
//! [`ControllerDf::numerical_df`] recomputes each of them from the physics crate's own
//! time-domain controller ([`VscParams::tau`], [`Pid::tau`]) by adaptive quadrature of
//! its output over one period (the kinks of the saturation placed at breakpoints): the
//! tests check one against the other, saturated and not.

use crate::complex::Complex;
use crate::nonlinearity::{StaticNonlinearity, n_sat};
use jointdf_physics::controllers::{ErrorSignals, Pid, PidParams, SurfaceOrder, VscParams};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A controller (or a generic static nonlinearity) whose describing function enters the
/// harmonic balance `N_c(a, w) = -1 / N_p(a, w)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ControllerDf {
    /// Variable structure controller, FOM or SOM (`order`).
    Vsc(VscParams),
    /// Saturated PID.
    Pid(PidParams),
    /// A static nonlinearity acting on `e` (the textbook loop: nonlinearity + linear
    /// plant given as [`crate::plant::PlantDf::Linear`]).
    Static(StaticNonlinearity),
}

impl ControllerDf {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            ControllerDf::Vsc(p) => p.validate().map_err(|e| e.to_string()),
            ControllerDf::Pid(p) => p.validate().map_err(|e| e.to_string()),
            ControllerDf::Static(nl) => nl.validate(),
        }
    }

    /// The linear part `C(jw)` before the saturation (VSC: `K P(jw)`, PID:
    /// `Kp + j (Kd w - Ki / w)`; static: the small-signal slope, 0 for relays).
    pub fn linear_gain(&self, w: f64) -> Complex {
        match self {
            ControllerDf::Vsc(p) => {
                let s = Complex::new(0.0, w);
                let poly = match p.order {
                    SurfaceOrder::First => s + p.c,
                    SurfaceOrder::Second => {
                        s * s + s * (2.0 * p.xi * p.omega_n) + p.omega_n * p.omega_n
                    }
                };
                poly * p.k
            }
            ControllerDf::Pid(p) => Complex::new(p.kp, p.kd * w - p.ki / w),
            ControllerDf::Static(nl) => match *nl {
                StaticNonlinearity::Saturation { slope, .. } => Complex::real(slope),
                StaticNonlinearity::DeadZone { .. } => Complex::ZERO,
                _ => Complex::ZERO,
            },
        }
    }

    /// The describing function `N_c(a, w)` in closed form.
    pub fn df(&self, a: f64, w: f64) -> Complex {
        match self {
            ControllerDf::Vsc(p) => {
                let c = self.linear_gain(w);
                c * n_sat(c.abs() * a / p.tau_max)
            }
            ControllerDf::Pid(p) => {
                let c = self.linear_gain(w);
                c * n_sat(c.abs() * a / p.tau_max)
            }
            ControllerDf::Static(nl) => nl.df(a),
        }
    }

    /// Controller output at time `t` for the input `e = a cos(w t)` (with `e'`, `e''`
    /// and, for the PID, the integral `(a / w) sin(w t)` of a symmetric oscillation),
    /// computed by the physics crate's controller code.
    pub fn output(&self, a: f64, w: f64, t: f64) -> f64 {
        let (s, c) = (w * t).sin_cos();
        let err = ErrorSignals {
            e: a * c,
            de: -a * w * s,
            dde: -a * w * w * c,
        };
        match self {
            ControllerDf::Vsc(p) => p.tau(err),
            ControllerDf::Pid(p) => Pid {
                integral: a / w * s,
            }
            .tau(p, err),
            ControllerDf::Static(nl) => nl.output(err.e, err.de),
        }
    }

    /// Times in `[0, 2 pi / w)` where the output has a kink or a jump (saturation
    /// entered or left, relay switch), used as quadrature breakpoints.
    fn breakpoints(&self, a: f64, w: f64) -> Vec<f64> {
        let period = 2.0 * PI / w;
        let wrap = |th: f64| (th / w).rem_euclid(period);
        // Linear output u = A cos(w t + phi) crossing +-L.
        let crossings = |amp: f64, phi: f64, level: f64| -> Vec<f64> {
            if amp <= level || amp == 0.0 {
                return Vec::new();
            }
            let th0 = (level / amp).acos();
            [th0, -th0, PI - th0, PI + th0]
                .iter()
                .map(|&th| wrap(th - phi))
                .collect()
        };
        match self {
            ControllerDf::Vsc(p) => {
                let c = self.linear_gain(w);
                crossings(c.abs() * a, c.arg(), p.tau_max)
            }
            ControllerDf::Pid(p) => {
                let c = self.linear_gain(w);
                crossings(c.abs() * a, c.arg(), p.tau_max)
            }
            ControllerDf::Static(nl) => match *nl {
                StaticNonlinearity::Saturation { slope, limit } => {
                    crossings(slope.abs() * a, 0.0, limit)
                }
                StaticNonlinearity::DeadZone { width, .. } => crossings(a, 0.0, width),
                StaticNonlinearity::RelayHysteresis { width, .. } => {
                    let mut v = crossings(a, 0.0, width);
                    v.push(0.0);
                    v.push(0.5 * period);
                    v
                }
                StaticNonlinearity::Relay { .. } => vec![0.25 * period, 0.75 * period],
            },
        }
    }

    /// `N_c(a, w)` from a numerical harmonic analysis of [`output`](Self::output) over
    /// one period (adaptive Gauss–Kronrod, absolute tolerance `1e-12` relative to the
    /// output scale).
    pub fn numerical_df(&self, a: f64, w: f64) -> Complex {
        let period = 2.0 * PI / w;
        let scale = self.output_scale(a, w);
        let br = self.breakpoints(a, w);
        crate::harmonic::fourier_coefficient(
            |t| self.output(a, w, t),
            period,
            1,
            &br,
            1e-12 * scale,
        ) / a
    }

    fn output_scale(&self, a: f64, w: f64) -> f64 {
        let lin = self.linear_gain(w).abs() * a;
        let s = match self {
            ControllerDf::Vsc(p) => lin.min(p.tau_max),
            ControllerDf::Pid(p) => lin.min(p.tau_max),
            ControllerDf::Static(nl) => nl.df(a).abs() * a,
        };
        if s > 0.0 { s } else { 1.0 }
    }

    /// Fourier coefficients `T_k`, `k = 1..=kmax`, of the output for `e = a cos(w t)`,
    /// from `samples` uniform samples over one period.
    pub fn output_harmonics(&self, a: f64, w: f64, kmax: usize, samples: usize) -> Vec<Complex> {
        let period = 2.0 * PI / w;
        let n = samples.max(2 * kmax + 2);
        let y: Vec<f64> = (0..n)
            .map(|i| self.output(a, w, period * (i as f64 + 0.5) / n as f64))
            .collect();
        (1..=kmax)
            .map(|k| {
                let mut acc = Complex::ZERO;
                for (i, &v) in y.iter().enumerate() {
                    acc += Complex::cis(-2.0 * PI * k as f64 * (i as f64 + 0.5) / n as f64) * v;
                }
                acc * (2.0 / n as f64)
            })
            .collect()
    }

    /// Harmonic distortion of the controller output for `e = a cos(w t)`.
    pub fn distortion(&self, a: f64, w: f64) -> f64 {
        let period = 2.0 * PI / w;
        let n = 2048;
        let y: Vec<f64> = (0..n)
            .map(|i| self.output(a, w, period * i as f64 / n as f64))
            .collect();
        crate::harmonic::analyse(&y, 1, false).distortion
    }
}
