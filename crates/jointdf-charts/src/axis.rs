//! Axes and scales: how data map to the page (linear, log, symmetric log), the range
//! for a set of values, and the ticks.

use std::ops::Range;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

use crate::format::fmt_tick;

/// How an axis maps data to the page.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// Linear when the data span less than two decades, otherwise symmetric log (see
    /// the crate docs).
    Auto,
    /// Linear.
    Linear,
    /// Logarithmic (positive data only; non-positive values are dropped).
    Log,
    /// Symmetric log with the given linear threshold (> 0).
    SymLog {
        /// Half width of the linear region around 0.
        linthresh: f64,
    },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Kind {
    Linear,
    Log,
    SymLog(f64),
}

/// A plotters coordinate in data units with linear, log or symlog mapping.
#[derive(Clone, Debug)]
pub(crate) struct Axis {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    pub(crate) kind: Kind,
}

impl Axis {
    fn t(&self, v: f64) -> f64 {
        match self.kind {
            Kind::Linear => v,
            Kind::Log => v.max(1e-300).log10(),
            Kind::SymLog(l) => symlog(v, l),
        }
    }

    fn inv(&self, u: f64) -> f64 {
        match self.kind {
            Kind::Linear => u,
            Kind::Log => 10f64.powf(u),
            Kind::SymLog(l) => {
                if u.abs() <= 1.0 {
                    u * l
                } else {
                    u.signum() * l * 10f64.powf(u.abs() - 1.0)
                }
            }
        }
    }

    /// The axis over the transformed range `[u0, u1]`.
    fn from_t(u0: f64, u1: f64, kind: Kind) -> Self {
        let mut a = Axis {
            lo: 0.0,
            hi: 0.0,
            kind,
        };
        a.lo = a.inv(u0);
        a.hi = a.inv(u1);
        a
    }

    pub(crate) fn major_ticks(&self, max: usize) -> Vec<f64> {
        let max = max.max(2);
        match self.kind {
            Kind::Linear => linear_ticks(self.lo, self.hi, max),
            Kind::Log => {
                let (k0, k1) = (
                    self.lo.log10().ceil() as i32,
                    self.hi.log10().floor() as i32,
                );
                if k1 - k0 < 1 {
                    // Less than two decades: 1-2-5 steps.
                    let mut v = Vec::new();
                    for k in (k0 - 1)..=(k1 + 1) {
                        for m in [1.0, 2.0, 5.0] {
                            let x = m * 10f64.powi(k);
                            if x >= self.lo * (1.0 - 1e-9) && x <= self.hi * (1.0 + 1e-9) {
                                v.push(x);
                            }
                        }
                    }
                    v
                } else {
                    let step = ((k1 - k0 + 1) as usize).div_ceil(max).max(1) as i32;
                    (k0..=k1)
                        .step_by(step as usize)
                        .map(|k| 10f64.powi(k))
                        .collect()
                }
            }
            Kind::SymLog(l) => {
                let mut pos = Vec::new();
                let amax = self.lo.abs().max(self.hi.abs());
                let mut k = 0;
                while l * 10f64.powi(k) <= amax * (1.0 + 1e-9) && k < 400 {
                    pos.push(k);
                    k += 1;
                }
                let in_range = |x: f64| x >= self.lo - 1e-12 * amax && x <= self.hi + 1e-12 * amax;
                let count = |step: usize| {
                    let mut n = usize::from(in_range(0.0));
                    for &k in pos.iter().step_by(step) {
                        let x = l * 10f64.powi(k);
                        n += usize::from(in_range(x)) + usize::from(in_range(-x));
                    }
                    n
                };
                let mut step = 1;
                while count(step) > max && step < 64 {
                    step += 1;
                }
                let mut v = Vec::new();
                if in_range(0.0) {
                    v.push(0.0);
                }
                for &k in pos.iter().step_by(step) {
                    let x = l * 10f64.powi(k);
                    if in_range(x) {
                        v.push(x);
                    }
                    if in_range(-x) {
                        v.push(-x);
                    }
                }
                v.sort_by(f64::total_cmp);
                v
            }
        }
    }

    /// Light grid lines: 2..9 times each decade on log and symlog axes.
    fn minor_ticks(&self) -> Vec<f64> {
        match self.kind {
            Kind::Linear => Vec::new(),
            Kind::Log | Kind::SymLog(_) => {
                let l = if let Kind::SymLog(l) = self.kind {
                    l
                } else {
                    0.0
                };
                let amax = self.lo.abs().max(self.hi.abs());
                let lo_dec = if l > 0.0 {
                    l.log10().round() as i32
                } else {
                    self.lo.log10().floor() as i32
                };
                let hi_dec = amax.log10().ceil() as i32;
                if hi_dec - lo_dec > 8 {
                    return Vec::new();
                }
                let mut v = Vec::new();
                for k in lo_dec..=hi_dec {
                    for m in 2..=9 {
                        let x = f64::from(m) * 10f64.powi(k);
                        for s in [1.0, -1.0] {
                            let y = s * x;
                            if y > self.lo && y < self.hi && (l == 0.0 || x > l) {
                                v.push(y);
                            }
                        }
                    }
                }
                v.sort_by(f64::total_cmp);
                v
            }
        }
    }
}

fn symlog(v: f64, l: f64) -> f64 {
    let a = v.abs();
    if a <= l {
        v / l
    } else {
        v.signum() * (1.0 + (a / l).log10())
    }
}

fn linear_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / max as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= max as f64)
        .unwrap_or(10.0 * mag);
    let mut v = Vec::new();
    let mut x = (lo / step).ceil() * step;
    while x <= hi + 1e-9 * step {
        v.push(if x.abs() < 1e-9 * step { 0.0 } else { x });
        x += step;
    }
    v
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let (u0, u1) = (self.t(self.lo), self.t(self.hi));
        let r = ((self.t(*value) - u0) / (u1 - u0)).clamp(-4.0, 5.0);
        let r = if r.is_finite() { r } else { 0.0 };
        limit.0 + (r * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        let major = self.major_ticks(hint.bold_points());
        if hint.weight().allow_light_points() {
            let mut v = self.minor_ticks();
            if self.kind == Kind::Linear {
                // Halfway lines between the major ticks.
                for w in major.windows(2) {
                    v.push(0.5 * (w[0] + w[1]));
                }
            }
            v.extend(major);
            v
        } else {
            major
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(value: &f64) -> String {
        fmt_tick(*value)
    }
    fn format_ext(&self, value: &f64) -> String {
        fmt_tick(*value)
    }
}

fn resolve_kind(scale: Scale, vals: &[f64]) -> Kind {
    match scale {
        Scale::Linear => Kind::Linear,
        Scale::Log => Kind::Log,
        Scale::SymLog { linthresh } if linthresh > 0.0 && linthresh.is_finite() => {
            Kind::SymLog(linthresh)
        }
        Scale::SymLog { .. } | Scale::Auto => {
            let mut a: Vec<f64> = vals
                .iter()
                .filter(|v| v.is_finite() && **v != 0.0)
                .map(|v| v.abs())
                .collect();
            if a.is_empty() {
                return Kind::Linear;
            }
            a.sort_by(f64::total_cmp);
            let max = a[a.len() - 1];
            let p10 = a[a.len() / 10];
            if max / p10 < 100.0 && !matches!(scale, Scale::SymLog { .. }) {
                return Kind::Linear;
            }
            let l = p10.max(max * 1e-7);
            Kind::SymLog(10f64.powf(l.log10().floor()))
        }
    }
}

/// The axis for `vals` (finite ones), padded by 4 % in transformed units.
pub(crate) fn axis_for(scale: Scale, vals: &[f64], include_zero: bool) -> Axis {
    let kind0 = resolve_kind(scale, vals);
    let mut fin: Vec<f64> = vals.iter().copied().filter(|v| v.is_finite()).collect();
    if kind0 == Kind::Log {
        fin.retain(|v| *v > 0.0);
    } else if include_zero {
        fin.push(0.0);
    }
    let kind = kind0;
    let probe = Axis {
        lo: 0.0,
        hi: 1.0,
        kind,
    };
    let (mut u0, mut u1) = fin
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            let u = probe.t(v);
            (a.min(u), b.max(u))
        });
    if !u0.is_finite() || !u1.is_finite() {
        (u0, u1) = if kind == Kind::Log {
            (0.0, 1.0)
        } else {
            (-1.0, 1.0)
        };
    }
    if u1 - u0 <= 1e-12 * (u0.abs() + u1.abs()).max(1e-300) {
        let d = if kind == Kind::Linear {
            0.5 * u0.abs().max(1.0)
        } else {
            0.5
        };
        u0 -= d;
        u1 += d;
    }
    let pad = 0.04 * (u1 - u0);
    Axis::from_t(u0 - pad, u1 + pad, kind)
}

pub(crate) fn scale_note(kind: Kind) -> String {
    match kind {
        Kind::Linear => String::new(),
        Kind::Log => "  (log)".into(),
        Kind::SymLog(l) => format!("  (symlog, linear within ±{})", fmt_tick(l)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs()))
    }

    #[test]
    fn symlog_axis_is_chosen_for_wide_ranges_and_is_monotone() {
        let vals: Vec<f64> = (0..50).map(|i| 10f64.powf(f64::from(i) / 10.0)).collect();
        let a = axis_for(Scale::Auto, &vals, true);
        assert!(matches!(a.kind, Kind::SymLog(_)), "{a:?}");
        let mut last = i32::MIN;
        for v in [-1e6, -10.0, -0.1, 0.0, 0.1, 10.0, 1e4] {
            let m = a.map(&v, (0, 1000));
            assert!(m >= last);
            last = m;
        }
        let ticks = a.major_ticks(10);
        assert!(ticks.contains(&0.0) && ticks.len() <= 10, "{ticks:?}");
        let narrow = axis_for(Scale::Auto, &[1.0, 2.0, 3.0], false);
        assert_eq!(narrow.kind, Kind::Linear);
    }

    #[test]
    fn symlog_is_linear_inside_the_threshold_and_a_decade_per_unit_outside() {
        let l = 0.01;
        assert_eq!(symlog(0.0, l), 0.0);
        assert_eq!(symlog(0.005, l), 0.5);
        assert_eq!(symlog(l, l), 1.0);
        assert!((symlog(0.1, l) - 2.0).abs() < 1e-12);
        assert!((symlog(-10.0, l) + 4.0).abs() < 1e-12);
        let a = Axis {
            lo: -1.0,
            hi: 1.0,
            kind: Kind::SymLog(l),
        };
        for v in [-123.0, -0.1, -0.003, 0.0, 0.007, 0.5, 1e5] {
            assert!((a.inv(a.t(v)) - v).abs() <= 1e-12 * (1.0 + v.abs()), "{v}");
        }
    }

    #[test]
    fn linear_ticks_use_1_2_2_5_5_steps() {
        assert!(close(
            &linear_ticks(0.0, 1.0, 5),
            &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
        ));
        assert!(close(&linear_ticks(-0.9, 0.9, 4), &[-0.5, 0.0, 0.5]));
        assert!(close(
            &linear_ticks(0.0, 10.0, 4),
            &[0.0, 2.5, 5.0, 7.5, 10.0]
        ));
        // A tick at zero is exactly zero, not a rounding residue of the steps.
        assert!(linear_ticks(-0.3, 0.3, 6).contains(&0.0));
        assert_eq!(linear_ticks(2.0, 2.0, 5), vec![2.0]);
    }

    #[test]
    fn log_ticks_are_decades_or_1_2_5_within_two_decades() {
        let a = Axis {
            lo: 1.0,
            hi: 1e4,
            kind: Kind::Log,
        };
        assert!(close(&a.major_ticks(10), &[1.0, 10.0, 100.0, 1e3, 1e4]));
        assert!(close(&a.major_ticks(3), &[1.0, 100.0, 1e4]));
        let b = Axis {
            lo: 1.5,
            hi: 60.0,
            kind: Kind::Log,
        };
        assert!(close(&b.major_ticks(10), &[2.0, 5.0, 10.0, 20.0, 50.0]));
        let minor = a.minor_ticks();
        assert!(minor.contains(&2.0) && minor.contains(&9000.0) && !minor.contains(&10.0));
    }

    #[test]
    fn symlog_ticks_are_zero_and_signed_decades_of_the_threshold() {
        let a = Axis {
            lo: -150.0,
            hi: 1500.0,
            kind: Kind::SymLog(1.0),
        };
        assert!(close(
            &a.major_ticks(20),
            &[-100.0, -10.0, -1.0, 0.0, 1.0, 10.0, 100.0, 1000.0]
        ));
    }

    #[test]
    fn ranges_are_padded_and_map_to_the_ends() {
        let a = axis_for(Scale::Linear, &[1.0, 3.0, f64::NAN], false);
        assert!(
            (a.lo - 0.92).abs() < 1e-12 && (a.hi - 3.08).abs() < 1e-12,
            "{a:?}"
        );
        assert_eq!(a.map(&a.lo, (10, 110)), 10);
        assert_eq!(a.map(&a.hi, (10, 110)), 110);
        assert_eq!(a.map(&2.0, (10, 110)), 60);
        let z = axis_for(Scale::Linear, &[1.0, 3.0], true);
        assert!(z.lo < 0.0);
        // Log drops non-positive values; a single value gets half a decade each side.
        let g = axis_for(Scale::Log, &[-1.0, 0.0, 100.0], true);
        assert_eq!(g.kind, Kind::Log);
        assert!((g.lo.log10() - 1.46).abs() < 1e-12 && (g.hi.log10() - 2.54).abs() < 1e-12);
        assert_eq!(scale_note(Kind::Log), "  (log)");
        assert_eq!(
            scale_note(Kind::SymLog(1e-3)),
            "  (symlog, linear within ±0.001)"
        );
    }

    #[test]
    fn auto_threshold_is_a_power_of_ten_below_the_10th_percentile() {
        let vals: Vec<f64> = (1..=100).map(|i| f64::from(i) * 37.0).collect();
        // 10th percentile 407, max 3700: within two decades, linear.
        assert_eq!(resolve_kind(Scale::Auto, &vals), Kind::Linear);
        let wide: Vec<f64> = (0..=40)
            .map(|i| -(10f64.powf(f64::from(i) / 10.0)))
            .collect();
        // 10th percentile 10^0.4 = 2.5: threshold 1.
        assert_eq!(resolve_kind(Scale::Auto, &wide), Kind::SymLog(1.0));
        assert_eq!(
            resolve_kind(Scale::SymLog { linthresh: 0.5 }, &wide),
            Kind::SymLog(0.5)
        );
        assert_eq!(resolve_kind(Scale::Auto, &[0.0, f64::NAN]), Kind::Linear);
    }
}
