//! The forced damped oscillator `x'' + c x' + k x = F cos(w t)`: the period-T map's fixed
//! point is the closed-form steady state and its multipliers the eigenvalues of
//! `exp(A T)` (2x2 closed form).

#![allow(clippy::needless_range_loop)]

use jointdf_orbit::{OdeFlow, Problem, Settings, Stop, fundamental, shoot};
use jointdf_physics::ode::OdeSystem;
use std::f64::consts::PI;

struct Forced {
    c: f64,
    k: f64,
    f: f64,
    w: f64,
}

impl OdeSystem<2> for Forced {
    fn rhs(&self, t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        dx[0] = x[1];
        dx[1] = -self.c * x[1] - self.k * x[0] + self.f * (self.w * t).cos();
    }
}

#[test]
fn forced_oscillator_orbit_and_multipliers_are_exact() {
    let (c, k, f, w) = (0.4, 4.0, 1.5, 1.3);
    let flow = OdeFlow::new(Forced { c, k, f, w }, false);
    let t = 2.0 * PI / w;
    let orbit = shoot(
        &flow,
        &Problem::Period { period: t, t0: 0.0 },
        &[0.0, 0.0],
        &Settings::default(),
    );
    assert_eq!(orbit.stop, Stop::Converged);
    // steady state X = F / (k - w^2 + i c w), x = Re(X e^{iwt})
    let den_re = k - w * w;
    let den_im = c * w;
    let d2 = den_re * den_re + den_im * den_im;
    let (xr, xi) = (f * den_re / d2, -f * den_im / d2);
    let (x0, v0) = (xr, -w * xi);
    println!(
        "orbit {:?} exact ({x0}, {v0}), iterations {}, residual {:e}",
        orbit.x0, orbit.iterations, orbit.residual
    );
    assert!((orbit.x0[0] - x0).abs() < 1e-9 && (orbit.x0[1] - v0).abs() < 1e-9);
    // exp(A T), A = [[0, 1], [-k, -c]]: e^{-cT/2} (cos(wd T) I + sin(wd T)/wd (A + c/2 I))
    let wd = (k - 0.25 * c * c).sqrt();
    let (e, cs, sn) = ((-0.5 * c * t).exp(), (wd * t).cos(), (wd * t).sin() / wd);
    let exact = [
        [e * (cs + sn * 0.5 * c), e * sn],
        [-e * sn * k, e * (cs + sn * (-c + 0.5 * c))],
    ];
    for i in 0..2 {
        for j in 0..2 {
            assert!(
                (orbit.monodromy[(i, j)] - exact[i][j]).abs() < 1e-7,
                "M[{i}][{j}] {} vs {}",
                orbit.monodromy[(i, j)],
                exact[i][j]
            );
        }
    }
    let m = orbit.multipliers.as_ref().unwrap();
    assert!(m.trivial.is_none());
    let (re, im) = (e * (wd * t).cos(), e * (wd * t).sin());
    println!("multipliers {:?} exact {re} +- {im} i", m.nontrivial);
    for z in &m.nontrivial {
        assert!((z.re - re).abs() < 1e-7 && (z.im.abs() - im.abs()).abs() < 1e-7);
    }
    assert!((m.max_modulus - e).abs() < 1e-7 && orbit.stable());
    // the fundamental of x is |X|, its mean 0
    let fu = fundamental(&flow, &orbit.x0, 0.0, t, 0, 256).unwrap();
    assert!(
        (fu.amplitude - d2.sqrt().recip() * f).abs() < 1e-9,
        "{fu:?}"
    );
    assert!(fu.mean.abs() < 1e-9);
}
