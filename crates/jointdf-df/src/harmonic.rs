//! Harmonic analysis: fundamental, DC and distortion of periodic signals.
//!
//! Convention (docs/model.md sec. 4): the first Fourier coefficient of a `T`-periodic signal
//! `y(t)`, `w = 2 pi / T`, is
//!
//! ```text
//! Y1 = (2 / T) * integral_0^T y(t) e^{-j w t} dt,      so that  y(t) ~ Re(Y1 e^{j w t})
//! ```
//!
//! (`y = a cos(w t)` has `Y1 = a`). Two tools:
//!
//! * [`analyse`]: uniformly sampled signals over an integer number of periods (the
//!   trapezoidal rule, i.e. one DFT bin, spectrally accurate for smooth periodic
//!   signals, `O(h^2)` where the signal has a kink and `O(h)` at a jump);
//! * [`fourier_coefficient`]: a function of time integrated by adaptive Gauss–Kronrod
//!   (7-15) between given breakpoints, used for the closed-form checks (a jump or a kink
//!   placed at a breakpoint costs no accuracy).
//!
//! The distortion figure is the RMS of everything that is neither DC nor the
//! fundamental, over the RMS of the fundamental:
//! `sqrt(sum_{k >= 2} |Y_k|^2) / |Y1|` for a periodic signal analysed over whole
//! periods. It is computed by Parseval (variance minus fundamental power), so for a
//! signal that is not exactly periodic it also counts sub-harmonic and aperiodic
//! content.

use crate::complex::Complex;
use std::f64::consts::PI;

/// Result of [`analyse`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonics {
    /// Mean value.
    pub dc: f64,
    /// First Fourier coefficient `Y1` (amplitude and phase of the fundamental).
    pub fundamental: Complex,
    /// RMS of the harmonics `>= 2` (and of any other non-fundamental content) over the
    /// RMS of the fundamental; `+inf` when the fundamental is zero and the signal is not
    /// constant, 0 for a constant signal.
    pub distortion: f64,
}

/// Analyses `samples`, taken uniformly over exactly `periods` periods of the
/// fundamental: `samples[k] = y(t0 + k T_total / n)`, `k = 0..n`, the end point
/// excluded. The phase reference is `t0` (the first sample).
///
/// With `detrend`, the caller passes one more sample (the end point, `n + 1` values) and
/// the straight line through the first and the last sample's difference is removed
/// first: a position whose motion drifts (a free inertia) is analysed as its periodic
/// part, exactly equivalent to analysing the velocity and dividing by `j w`.
pub fn analyse(samples: &[f64], periods: usize, detrend: bool) -> Harmonics {
    let (n, slope) = if detrend && samples.len() >= 2 {
        let n = samples.len() - 1;
        (n, (samples[n] - samples[0]) / n as f64)
    } else {
        (samples.len(), 0.0)
    };
    if n == 0 || periods == 0 {
        return Harmonics {
            dc: 0.0,
            fundamental: Complex::ZERO,
            distortion: 0.0,
        };
    }
    let periods = periods as f64;
    let mut sum = 0.0;
    for (k, &y) in samples[..n].iter().enumerate() {
        sum += y - slope * k as f64;
    }
    let dc = sum / n as f64;
    let mut var = 0.0;
    let mut acc = Complex::ZERO;
    // e^{-j 2 pi periods k / n} by recurrence, re-anchored every 64 samples.
    let dphi = -2.0 * PI * periods / n as f64;
    let step = Complex::cis(dphi);
    let mut rot = Complex::ONE;
    for (k, &y) in samples[..n].iter().enumerate() {
        if k % 64 == 0 {
            rot = Complex::cis(dphi * k as f64);
        }
        let v = y - slope * k as f64 - dc;
        var += v * v;
        acc += rot * v;
        rot *= step;
    }
    let fundamental = acc * (2.0 / n as f64);
    var /= n as f64;
    let p1 = 0.5 * fundamental.norm_sqr();
    let rest = (var - p1).max(0.0);
    let distortion = if p1 > 0.0 {
        (rest / p1).sqrt()
    } else if rest > 0.0 {
        f64::INFINITY
    } else {
        0.0
    };
    Harmonics {
        dc,
        fundamental,
        distortion,
    }
}

/// The `k`-th Fourier coefficient `(2/T) int_0^T f(t) e^{-j k w t} dt` of a
/// `period`-periodic function (`k = 0` gives twice the mean), by adaptive
/// Gauss–Kronrod 7-15 on each interval between consecutive `breaks` (sorted, inside
/// `[0, period]`; the ends are added), to an absolute tolerance `tol` on the result.
pub fn fourier_coefficient<F: Fn(f64) -> f64>(
    f: F,
    period: f64,
    k: u32,
    breaks: &[f64],
    tol: f64,
) -> Complex {
    let w = 2.0 * PI / period * f64::from(k);
    let mut pts = Vec::with_capacity(breaks.len() + 2);
    pts.push(0.0);
    pts.extend(breaks.iter().copied().filter(|&b| b > 0.0 && b < period));
    pts.push(period);
    pts.sort_by(f64::total_cmp);
    let g = |t: f64| {
        let v = f(t);
        let (s, c) = (w * t).sin_cos();
        (v * c, -v * s)
    };
    let scale = 2.0 / period;
    let n_int = (pts.len() - 1) as f64;
    let mut re = 0.0;
    let mut im = 0.0;
    for p in pts.windows(2) {
        let (r, i) = adaptive_gk(&g, p[0], p[1], tol / (scale * n_int), 0);
        re += r;
        im += i;
    }
    Complex::new(re * scale, im * scale)
}

// Gauss–Kronrod 7-15 nodes and weights.
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

fn gk15<G: Fn(f64) -> (f64, f64)>(g: &G, a: f64, b: f64) -> ((f64, f64), f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let f0 = g(c);
    let mut k = (f0.0 * WGK[7], f0.1 * WGK[7]);
    let mut gs = (f0.0 * WG[3], f0.1 * WG[3]);
    for i in 0..7 {
        let x = h * XGK[i];
        let f1 = g(c - x);
        let f2 = g(c + x);
        k.0 += WGK[i] * (f1.0 + f2.0);
        k.1 += WGK[i] * (f1.1 + f2.1);
        if i % 2 == 1 {
            gs.0 += WG[i / 2] * (f1.0 + f2.0);
            gs.1 += WG[i / 2] * (f1.1 + f2.1);
        }
    }
    let err = ((k.0 - gs.0).abs() + (k.1 - gs.1).abs()) * h;
    ((k.0 * h, k.1 * h), err)
}

fn adaptive_gk<G: Fn(f64) -> (f64, f64)>(
    g: &G,
    a: f64,
    b: f64,
    tol: f64,
    depth: u32,
) -> (f64, f64) {
    let (v, err) = gk15(g, a, b);
    if err <= tol || depth >= 40 || (b - a) <= 1e-14 * a.abs().max(b.abs()).max(1e-300) {
        return v;
    }
    let m = 0.5 * (a + b);
    let l = adaptive_gk(g, a, m, 0.5 * tol, depth + 1);
    let r = adaptive_gk(g, m, b, 0.5 * tol, depth + 1);
    (l.0 + r.0, l.1 + r.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_sinusoid_with_harmonic() {
        let n = 256;
        let periods = 3;
        let s: Vec<f64> = (0..n)
            .map(|k| {
                let th = 2.0 * PI * periods as f64 * k as f64 / n as f64;
                0.7 + 2.0 * (th - 0.4).cos() + 0.2 * (3.0 * th + 1.0).sin()
            })
            .collect();
        let h = analyse(&s, periods, false);
        assert!((h.dc - 0.7).abs() < 1e-13);
        let expect = Complex::polar(2.0, -0.4);
        assert!(
            (h.fundamental - expect).abs() < 1e-13,
            "{:?}",
            h.fundamental
        );
        assert!((h.distortion - 0.1).abs() < 1e-13, "{}", h.distortion);
    }

    #[test]
    fn detrend_removes_a_drift() {
        let n = 200;
        let s: Vec<f64> = (0..=n)
            .map(|k| {
                let th = 2.0 * PI * k as f64 / n as f64;
                3.0 * k as f64 / n as f64 + th.cos()
            })
            .collect();
        let h = analyse(&s, 1, true);
        assert!((h.fundamental - Complex::ONE).abs() < 1e-13);
        assert!(h.distortion < 1e-12);
    }

    #[test]
    fn square_wave_by_quadrature() {
        // sgn(cos t): fundamental 4/pi, third harmonic -4/(3 pi), jumps at pi/2, 3pi/2.
        let p = 2.0 * PI;
        let f = |t: f64| t.cos().signum();
        let b = [0.5 * PI, 1.5 * PI];
        let c1 = fourier_coefficient(f, p, 1, &b, 1e-13);
        assert!((c1 - Complex::real(4.0 / PI)).abs() < 1e-12, "{c1:?}");
        let c3 = fourier_coefficient(f, p, 3, &b, 1e-13);
        assert!(
            (c3 - Complex::real(-4.0 / (3.0 * PI))).abs() < 1e-12,
            "{c3:?}"
        );
    }
}
