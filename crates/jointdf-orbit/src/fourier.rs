//! The fundamental of one state component over an orbit, to compare with the describing
//! function's amplitude `a` (`e = a cos wt`: the amplitude of the fundamental).

use crate::shoot::{Flow, FlowError};

/// Mean and first harmonic of one component over one period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fundamental {
    /// Mean over the period (the offset).
    pub mean: f64,
    /// Amplitude of the fundamental: `|c1|` with `x(t) ~ mean + Re(c1 e^{i w t})`, i.e.
    /// `2 |(1/T) int x e^{-i w t} dt|`.
    pub amplitude: f64,
    /// Phase of `c1` (rad).
    pub phase: f64,
    /// Half the peak-to-peak excursion of the samples (for comparison).
    pub half_range: f64,
}

/// Samples `component` of the flow from `x0` at `t0` at `samples` equally spaced times
/// over `period` (the flow advanced from sample to sample) and returns the mean and the
/// fundamental by the trapezoidal rule on the periodic samples (exact for trigonometric
/// polynomials of degree below `samples - 1`).
pub fn fundamental(
    flow: &dyn Flow,
    x0: &[f64],
    t0: f64,
    period: f64,
    component: usize,
    samples: usize,
) -> Result<Fundamental, FlowError> {
    let samples = samples.max(4);
    let dt = period / samples as f64;
    let mut x = x0.to_vec();
    let mut v = Vec::with_capacity(samples);
    for k in 0..samples {
        v.push(x[component]);
        if k + 1 < samples {
            x = flow.advance(&x, t0 + k as f64 * dt, dt)?;
        }
    }
    Ok(fundamental_of_samples(&v))
}

/// Mean and fundamental of `v`, equally spaced samples over exactly one period.
pub fn fundamental_of_samples(v: &[f64]) -> Fundamental {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, x) in v.iter().enumerate() {
        let th = 2.0 * std::f64::consts::PI * k as f64 / n;
        re += x * th.cos();
        im -= x * th.sin();
    }
    re *= 2.0 / n;
    im *= 2.0 / n;
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(*x), h.max(*x))
        });
    Fundamental {
        mean,
        amplitude: re.hypot(im),
        phase: im.atan2(re),
        half_range: 0.5 * (hi - lo),
    }
}
