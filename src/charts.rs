//! SVG charts of describing functions and of the study's results (plotters, SVG backend).
//!
//! Every function takes plain data and returns the SVG document as a `String`
//! ([`write_svg`] saves one). Default size 800 x 600 px; the legend, when there is one,
//! sits in a panel right of the plot, so it never covers a curve.
//!
//! # Charts
//!
//! * [`neg_inv_np_chart`] (the paper's Fig. 3): `-1/N_p` of one plant in the complex
//!   plane, one labelled curve per amplitude (over frequency) or per frequency (over
//!   amplitude); [`plant_curves`] builds the curves from a [`PlantMap`].
//! * [`controller_df_chart`] (Fig. 5): `N_c(a, w)` of a controller, curves over `w` for
//!   several `a` ([`controller_curves`] from a [`ControllerMap`]).
//! * [`overlay_chart`]: `N_c` and `-1/N_p` on one chart (controller solid, blue shades;
//!   plant dashed, red shades) with the predicted intersections: a stable limit cycle
//!   as a filled black circle, an unstable one hollow ([`prediction_markers`]).
//! * [`predicted_vs_simulated`]: scatter of predicted (x) against simulated (y) values,
//!   the line `y = x` and a grey `+-10 %` band.
//! * [`heat_map`]: categorical cells over two parameters (stability maps over two gains).
//! * [`line_chart`]: any set of polylines (time series, phase planes); the other charts
//!   are built on it.
//!
//! # Scaling: symmetric log
//!
//! `-1/N_p` of a backlash joint spans several decades (`J w^2` grows as `w^2`, and near
//! the play `|N_p|` falls towards 0), and the flexible joint's `-1/N_p` changes sign in
//! both parts: neither a linear nor a log axis shows that. [`Scale::Auto`] (the default
//! of the complex-plane charts) keeps an axis linear when its data span less than two
//! decades, and otherwise uses a *symmetric log* axis: linear on `[-l, l]`, logarithmic
//! outside (`v -> sign(v) (1 + log10(|v| / l))`), with the threshold `l` the power of ten
//! at or below the 10th percentile of the nonzero `|v|` (at least `1e-7` of the largest),
//! so that zero, sign changes and every decade above `l` stay visible. The ticks are then
//! `0, +-l, +-10 l, ...`, labelled as powers of ten; the axis caption says "symlog". The
//! price is that the plane is not conformal: distances and angles are only meaningful
//! within a decade. Curves are drawn in data units and mapped by the axis, so markers
//! and intersections sit exactly on the curves.
#![forbid(unsafe_code)]

use std::ops::Range;
use std::path::Path;

use jointdf_df::map::{ControllerMap, PlantMap};
use jointdf_df::{Complex, Coordinate, Prediction};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::prelude::*;

/// Default chart size (px).
pub const SIZE: (u32, u32) = (800, 600);

const FONT: &str = "sans-serif";

/// An error while drawing a chart.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartError(pub String);

impl std::fmt::Display for ChartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "chart: {}", self.0)
    }
}

impl std::error::Error for ChartError {}

fn err<E: std::fmt::Debug>(e: E) -> ChartError {
    ChartError(format!("{e:?}"))
}

/// Writes an SVG document to `path`.
pub fn write_svg(path: &Path, svg: &str) -> Result<(), ChartError> {
    std::fs::write(path, svg)
        .map_err(|e| ChartError(format!("cannot write {}: {e}", path.display())))
}

/// How an axis maps data to the page.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// Linear when the data span less than two decades, otherwise symmetric log (see
    /// the module docs).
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

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// One polyline. Non-finite points break the line (a gap).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text (empty: not in the legend).
    pub label: String,
    /// Points in data units.
    pub points: Vec<(f64, f64)>,
    /// Colour (none: the next one of the categorical palette).
    pub color: Option<Rgb>,
    /// Dashed line.
    pub dashed: bool,
    /// A small open circle at the first point (marks where the parameter starts).
    pub mark_start: bool,
}

impl Series {
    /// A solid line in the palette's next colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            points,
            color: None,
            dashed: false,
            mark_start: false,
        }
    }
}

/// A point marker (a circle), listed in the legend when it has a label.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Position in data units.
    pub x: f64,
    /// Position in data units.
    pub y: f64,
    /// Filled (true) or hollow.
    pub filled: bool,
    /// Legend text (empty: not in the legend).
    pub label: String,
}

/// A chart of polylines and markers ([`line_chart`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot {
    /// Title.
    pub title: String,
    /// A second, smaller title line (empty: none).
    pub subtitle: String,
    /// X axis caption (with units).
    pub x_label: String,
    /// Y axis caption (with units).
    pub y_label: String,
    /// X axis scale.
    pub x_scale: Scale,
    /// Y axis scale.
    pub y_scale: Scale,
    /// Whether both ranges include 0 (the origin of a complex plane).
    pub include_origin: bool,
    /// The lines.
    pub series: Vec<Series>,
    /// The markers.
    pub markers: Vec<Marker>,
    /// Size in px.
    pub size: (u32, u32),
}

impl LinePlot {
    /// An empty chart with linear axes.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LinePlot {
            title: title.into(),
            subtitle: String::new(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            include_origin: false,
            series: Vec::new(),
            markers: Vec::new(),
            size: SIZE,
        }
    }
}

// ---------------------------------------------------------------------------------
// Palettes.

/// Categorical palette (Tableau 10).
pub const PALETTE: [Rgb; 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Colour `i` of `n` along a sequence from `dark` to `light` (ordered families of
/// curves: small amplitudes dark, large light).
fn shade(dark: Rgb, light: Rgb, i: usize, n: usize) -> Rgb {
    let t = if n <= 1 {
        0.0
    } else {
        i as f64 / (n - 1) as f64
    };
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * t).round() as u8;
    (
        mix(dark.0, light.0),
        mix(dark.1, light.1),
        mix(dark.2, light.2),
    )
}

const BLUE_DARK: Rgb = (8, 48, 107);
const BLUE_LIGHT: Rgb = (107, 174, 214);
const RED_DARK: Rgb = (103, 0, 13);
const RED_LIGHT: Rgb = (252, 146, 114);

/// A family of `n` curves: the categorical palette for up to 10, else a dark-to-light
/// sequence of blues.
fn family_color(i: usize, n: usize) -> Rgb {
    if n <= PALETTE.len() {
        PALETTE[i]
    } else {
        shade(BLUE_DARK, (120, 198, 121), i, n)
    }
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

// ---------------------------------------------------------------------------------
// Axes.

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Linear,
    Log,
    SymLog(f64),
}

/// A plotters coordinate in data units with linear, log or symlog mapping.
#[derive(Clone, Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    kind: Kind,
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

    fn major_ticks(&self, max: usize) -> Vec<f64> {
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

fn superscript(k: i32) -> String {
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// A tick label: `0`, plain decimals in `[1e-3, 1e4)`, powers of ten as `10ᵏ`, other
/// values as `m×10ᵏ`.
pub fn fmt_tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let a = v.abs();
    let sign = if v < 0.0 { "−" } else { "" };
    let k = a.log10().floor() as i32;
    let m = a / 10f64.powi(k);
    if (1e-3..1e4).contains(&a) {
        let s = format!("{:.4}", a);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return format!("{sign}{s}");
    }
    if (m - 1.0).abs() < 1e-6 {
        format!("{sign}10{}", superscript(k))
    } else if (m - 10.0).abs() < 1e-5 {
        format!("{sign}10{}", superscript(k + 1))
    } else {
        let ms = format!("{m:.2}");
        let ms = ms.trim_end_matches('0').trim_end_matches('.');
        format!("{sign}{ms}×10{}", superscript(k))
    }
}

/// A compact number for labels and tables (4 significant digits).
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        // 1.500e-4 -> 1.5e-4
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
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
fn axis_for(scale: Scale, vals: &[f64], include_zero: bool) -> Axis {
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

fn scale_note(kind: Kind) -> String {
    match kind {
        Kind::Linear => String::new(),
        Kind::Log => "  (log)".into(),
        Kind::SymLog(l) => format!("  (symlog, linear within ±{})", fmt_tick(l)),
    }
}

// ---------------------------------------------------------------------------------
// Legend.

#[derive(Clone, Debug)]
enum LegendSym {
    Line { color: Rgb, dashed: bool },
    Circle { color: Rgb, filled: bool },
    Shape { color: Rgb, shape: usize },
    Swatch(Rgb),
}

#[derive(Clone, Debug)]
struct LegendEntry {
    sym: LegendSym,
    text: String,
}

fn legend_width(entries: &[LegendEntry]) -> u32 {
    if entries.is_empty() {
        return 0;
    }
    let chars = entries
        .iter()
        .map(|e| e.text.chars().count())
        .max()
        .unwrap_or(0) as u32;
    (chars * 7 + 52).clamp(120, 300)
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    top: i32,
) -> Result<(), ChartError> {
    let (_, h) = area.dim_in_pixel();
    let row = 19;
    let max_rows = ((h as i32 - top - 20) / row).max(1) as usize;
    let font = (FONT, 13).into_font().color(&BLACK);
    let shown = if entries.len() > max_rows {
        max_rows - 1
    } else {
        entries.len()
    };
    for (i, e) in entries.iter().take(shown).enumerate() {
        let y = top + row * i as i32;
        let (x0, x1) = (6, 34);
        match e.sym {
            LegendSym::Line { color, dashed } => {
                let st = ShapeStyle::from(&rgb(color)).stroke_width(2);
                if dashed {
                    for s in [x0, x0 + 11, x0 + 22] {
                        area.draw(&PathElement::new(vec![(s, y), (s + 6, y)], st))
                            .map_err(err)?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(x0, y), (x1, y)], st))
                        .map_err(err)?;
                }
            }
            LegendSym::Circle { color, filled } => {
                let st = if filled {
                    ShapeStyle::from(&rgb(color)).filled()
                } else {
                    ShapeStyle::from(&rgb(color)).stroke_width(2)
                };
                area.draw(&Circle::new((20, y), 5, st)).map_err(err)?;
            }
            LegendSym::Shape { color, shape } => {
                draw_shape(area, (20, y), shape, rgb(color))?;
            }
            LegendSym::Swatch(c) => {
                area.draw(&Rectangle::new(
                    [(x0 + 4, y - 6), (x1 - 4, y + 6)],
                    rgb(c).filled(),
                ))
                .map_err(err)?;
                area.draw(&Rectangle::new(
                    [(x0 + 4, y - 6), (x1 - 4, y + 6)],
                    BLACK.mix(0.5),
                ))
                .map_err(err)?;
            }
        }
        area.draw(&Text::new(e.text.clone(), (x1 + 8, y - 7), font.clone()))
            .map_err(err)?;
    }
    if shown < entries.len() {
        let y = top + row * shown as i32;
        area.draw(&Text::new(
            format!("… and {} more", entries.len() - shown),
            (10, y - 7),
            font.clone(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Scatter marker shapes: circle, triangle, square, diamond, cross.
fn draw_shape<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    shape: usize,
    color: RGBColor,
) -> Result<(), ChartError> {
    let st = ShapeStyle::from(&color).stroke_width(2);
    let r = 5;
    match shape % 5 {
        0 => area.draw(&Circle::new((x, y), r, st)).map_err(err),
        1 => area
            .draw(&PathElement::new(
                vec![
                    (x, y - r - 1),
                    (x + r + 1, y + r),
                    (x - r - 1, y + r),
                    (x, y - r - 1),
                ],
                st,
            ))
            .map_err(err),
        2 => area
            .draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], st))
            .map_err(err),
        3 => area
            .draw(&PathElement::new(
                vec![
                    (x, y - r - 1),
                    (x + r + 1, y),
                    (x, y + r + 1),
                    (x - r - 1, y),
                    (x, y - r - 1),
                ],
                st,
            ))
            .map_err(err),
        _ => {
            area.draw(&PathElement::new(vec![(x - r, y - r), (x + r, y + r)], st))
                .map_err(err)?;
            area.draw(&PathElement::new(vec![(x - r, y + r), (x + r, y - r)], st))
                .map_err(err)
        }
    }
}

// ---------------------------------------------------------------------------------
// The line chart all others build on.

/// Splits a polyline at non-finite points.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn title_block<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
) -> Result<DrawingArea<DB, Shift>, ChartError> {
    let (w, _) = root.dim_in_pixel();
    let center = (w / 2) as i32;
    let t = (FONT, 20)
        .into_font()
        .color(&BLACK)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ));
    root.draw(&Text::new(title.to_string(), (center, 8), t))
        .map_err(err)?;
    let mut top = 36;
    if !subtitle.is_empty() {
        let s = (FONT, 13).into_font().color(&RGBColor(70, 70, 70)).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ),
        );
        root.draw(&Text::new(subtitle.to_string(), (center, 33), s))
            .map_err(err)?;
        top = 52;
    }
    Ok(root.margin(top, 0, 0, 0))
}

/// Draws a [`LinePlot`].
pub fn line_chart(plot: &LinePlot) -> Result<String, ChartError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, plot.size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let body = title_block(&root, &plot.title, &plot.subtitle)?;
        // Legend entries.
        let n_series = plot.series.len();
        let mut palette_i = 0;
        let colors: Vec<Rgb> = plot
            .series
            .iter()
            .map(|s| {
                s.color.unwrap_or_else(|| {
                    let c = family_color(palette_i, n_series);
                    palette_i += 1;
                    c
                })
            })
            .collect();
        let mut legend: Vec<LegendEntry> = plot
            .series
            .iter()
            .zip(&colors)
            .filter(|(s, _)| !s.label.is_empty())
            .map(|(s, &c)| LegendEntry {
                sym: LegendSym::Line {
                    color: c,
                    dashed: s.dashed,
                },
                text: if s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()) {
                    s.label.clone()
                } else {
                    format!("{} (no points)", s.label)
                },
            })
            .collect();
        legend.extend(
            plot.markers
                .iter()
                .filter(|m| !m.label.is_empty())
                .map(|m| LegendEntry {
                    sym: LegendSym::Circle {
                        color: (0, 0, 0),
                        filled: m.filled,
                    },
                    text: m.label.clone(),
                }),
        );
        let lw = legend_width(&legend);
        let (w, _) = body.dim_in_pixel();
        let (plot_area, legend_area) = body.split_horizontally(w - lw);
        draw_legend(&legend_area, &legend, 30)?;
        draw_lines_on(&plot_area, plot, &colors)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

fn draw_lines_on<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &LinePlot,
    colors: &[Rgb],
) -> Result<(), ChartError> {
    let xs: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(plot.markers.iter().map(|m| m.x))
        .collect();
    let ys: Vec<f64> = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(plot.markers.iter().map(|m| m.y))
        .collect();
    let ax = axis_for(plot.x_scale, &xs, plot.include_origin);
    let ay = axis_for(plot.y_scale, &ys, plot.include_origin);
    let (kx, ky) = (ax.kind, ay.kind);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(ax, ay)
        .map_err(err)?;
    let xdesc = format!("{}{}", plot.x_label, scale_note(kx));
    let ydesc = format!("{}{}", plot.y_label, scale_note(ky));
    chart
        .configure_mesh()
        .x_labels(12)
        .y_labels(14)
        .x_desc(xdesc)
        .y_desc(ydesc)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .bold_line_style(RGBColor(200, 200, 200))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(err)?;
    // Axes through the origin where they fall inside.
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let axis_style = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(1);
    if xr.start < 0.0 && xr.end > 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, yr.start), (0.0, yr.end)],
                axis_style,
            )))
            .map_err(err)?;
    }
    if yr.start < 0.0 && yr.end > 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(xr.start, 0.0), (xr.end, 0.0)],
                axis_style,
            )))
            .map_err(err)?;
    }
    for (s, &c) in plot.series.iter().zip(colors) {
        let st = ShapeStyle::from(&rgb(c)).stroke_width(2);
        for seg in segments(&s.points) {
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(seg, 7, 5, st))
                    .map_err(err)?;
            } else {
                chart.draw_series(LineSeries::new(seg, st)).map_err(err)?;
            }
        }
        if s.mark_start
            && let Some(&(x, y)) = s.points.iter().find(|p| p.0.is_finite() && p.1.is_finite())
        {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (x, y),
                    4,
                    ShapeStyle::from(&rgb(c)).stroke_width(2),
                )))
                .map_err(err)?;
        }
    }
    for m in &plot.markers {
        if !(m.x.is_finite() && m.y.is_finite()) {
            continue;
        }
        let st = if m.filled {
            BLACK.filled()
        } else {
            ShapeStyle::from(&BLACK).stroke_width(2)
        };
        if !m.filled {
            chart
                .draw_series(std::iter::once(Circle::new((m.x, m.y), 6, WHITE.filled())))
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(Circle::new((m.x, m.y), 6, st)))
            .map_err(err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------
// Complex-plane charts.

/// One curve in the complex plane.
#[derive(Clone, Debug, PartialEq)]
pub struct ComplexCurve {
    /// Legend text.
    pub label: String,
    /// Points (non-finite ones break the curve).
    pub points: Vec<Complex>,
}

/// Which parameter runs along each curve of a DF family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// One curve per amplitude, over the frequencies.
    OverFrequency,
    /// One curve per frequency, over the amplitudes.
    OverAmplitude,
}

const UNIT: &str = "N·m/rad";

fn to_xy(c: &[Complex]) -> Vec<(f64, f64)> {
    c.iter().map(|z| (z.re, z.im)).collect()
}

fn complex_plot(title: &str, subtitle: &str) -> LinePlot {
    LinePlot {
        x_scale: Scale::Auto,
        y_scale: Scale::Auto,
        include_origin: true,
        subtitle: subtitle.to_string(),
        ..LinePlot::new(title, format!("Re [{UNIT}]"), format!("Im [{UNIT}]"))
    }
}

/// Fig. 3: `-1/N_p` curves of one plant (`curves` from [`plant_curves`]). Each curve's
/// first point (smallest parameter) is marked by a small open circle.
pub fn neg_inv_np_chart(
    title: &str,
    subtitle: &str,
    curves: &[ComplexCurve],
) -> Result<String, ChartError> {
    let mut p = complex_plot(title, subtitle);
    p.series = curves
        .iter()
        .map(|c| Series {
            mark_start: true,
            ..Series::new(c.label.clone(), to_xy(&c.points))
        })
        .collect();
    line_chart(&p)
}

/// Fig. 5: `N_c(a, w)` of one or more controllers (`curves` from [`controller_curves`]).
pub fn controller_df_chart(
    title: &str,
    subtitle: &str,
    curves: &[ComplexCurve],
) -> Result<String, ChartError> {
    neg_inv_np_chart(title, subtitle, curves)
}

/// A predicted limit cycle on an overlay chart.
#[derive(Clone, Debug, PartialEq)]
pub struct OverlayMarker {
    /// The intersection `N_c = -1/N_p`.
    pub point: Complex,
    /// Stable (filled) or unstable (hollow).
    pub stable: bool,
    /// Legend text.
    pub label: String,
}

/// `N_c` (solid, blues) and `-1/N_p` (dashed, reds) curves with the intersections.
pub fn overlay_chart(
    title: &str,
    subtitle: &str,
    nc: &[ComplexCurve],
    np: &[ComplexCurve],
    intersections: &[OverlayMarker],
) -> Result<String, ChartError> {
    let mut p = complex_plot(title, subtitle);
    for (i, c) in nc.iter().enumerate() {
        p.series.push(Series {
            color: Some(shade(BLUE_DARK, BLUE_LIGHT, i, nc.len())),
            mark_start: true,
            ..Series::new(c.label.clone(), to_xy(&c.points))
        });
    }
    for (i, c) in np.iter().enumerate() {
        p.series.push(Series {
            color: Some(shade(RED_DARK, RED_LIGHT, i, np.len())),
            dashed: true,
            mark_start: true,
            ..Series::new(c.label.clone(), to_xy(&c.points))
        });
    }
    p.markers = intersections
        .iter()
        .map(|m| Marker {
            x: m.point.re,
            y: m.point.im,
            filled: m.stable,
            label: m.label.clone(),
        })
        .collect();
    line_chart(&p)
}

/// Markers for predictions: at `N_c(a, w)` (= `-1/N_p` at a solution), labelled with
/// amplitude, frequency and stability.
pub fn prediction_markers(preds: &[Prediction]) -> Vec<OverlayMarker> {
    preds
        .iter()
        .map(|p| OverlayMarker {
            point: p.nc,
            stable: p.stable,
            label: format!(
                "{}: a = {} rad, w = {} rad/s",
                if p.stable { "stable" } else { "unstable" },
                fmt_num(p.amplitude),
                fmt_num(p.frequency)
            ),
        })
        .collect()
}

/// Curves of `-1/N_p` from a plant map (points where the link does not move, the
/// evaluation failed, or the amplitude searched for was not reached within 2 % are
/// gaps). Labels give the fixed parameter with its unit (the map's
/// axis: position amplitude `a` [rad] or torque amplitude `T` [N·m]).
pub fn plant_curves(map: &PlantMap, family: Family) -> Vec<ComplexCurve> {
    let nx = map.xs.len();
    let nan = Complex::new(f64::NAN, f64::NAN);
    // On a position-amplitude map, a point whose amplitude misses the requested one by
    // more than 2 % (the search returned the closest reachable amplitude: below the
    // play, say) does not belong to that curve: a gap.
    let value = |i_x: usize, i_w: usize| -> Complex {
        let mp = map.get(i_x, i_w);
        mp.point
            .as_ref()
            .filter(|p| map.axis == Coordinate::Torque || (p.amplitude / mp.x - 1.0).abs() <= 0.02)
            .and_then(|p| p.neg_inv)
            .unwrap_or(nan)
    };
    let xname = |x: f64| match map.axis {
        Coordinate::Amplitude => format!("a = {} rad", fmt_num(x)),
        Coordinate::Torque => format!("T = {} N·m", fmt_num(x)),
    };
    match family {
        Family::OverFrequency => (0..nx)
            .map(|i| ComplexCurve {
                label: xname(map.xs[i]),
                points: (0..map.ws.len()).map(|j| value(i, j)).collect(),
            })
            .collect(),
        Family::OverAmplitude => (0..map.ws.len())
            .map(|j| ComplexCurve {
                label: format!("w = {} rad/s", fmt_num(map.ws[j])),
                points: (0..nx).map(|i| value(i, j)).collect(),
            })
            .collect(),
    }
}

/// Curves of `N_c` from a controller map.
pub fn controller_curves(map: &ControllerMap, family: Family) -> Vec<ComplexCurve> {
    let na = map.amplitudes.len();
    let at = |i: usize, j: usize| map.points[j * na + i].nc;
    match family {
        Family::OverFrequency => (0..na)
            .map(|i| ComplexCurve {
                label: format!("a = {} rad", fmt_num(map.amplitudes[i])),
                points: (0..map.ws.len()).map(|j| at(i, j)).collect(),
            })
            .collect(),
        Family::OverAmplitude => (0..map.ws.len())
            .map(|j| ComplexCurve {
                label: format!("w = {} rad/s", fmt_num(map.ws[j])),
                points: (0..na).map(|i| at(i, j)).collect(),
            })
            .collect(),
    }
}

// ---------------------------------------------------------------------------------
// Scatter: predicted against simulated.

/// A group of points of one kind (e.g. one phenomenon) in [`predicted_vs_simulated`].
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterGroup {
    /// Legend text.
    pub label: String,
    /// `(predicted, simulated)` pairs.
    pub points: Vec<(f64, f64)>,
}

/// Predicted (x) against simulated (y) values of `quantity` (e.g. `"amplitude [rad]"`),
/// one colour and shape per group, with `y = x` and a grey `+-10 %` band. `log`: log
/// axes (for amplitudes over decades; non-positive values are left out).
pub fn predicted_vs_simulated(
    title: &str,
    quantity: &str,
    groups: &[ScatterGroup],
    log: bool,
) -> Result<String, ChartError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let body = title_block(&root, title, "")?;
        let mut legend: Vec<LegendEntry> = groups
            .iter()
            .enumerate()
            .map(|(i, g)| LegendEntry {
                sym: LegendSym::Shape {
                    color: PALETTE[i % PALETTE.len()],
                    shape: i,
                },
                text: format!("{} ({})", g.label, g.points.len()),
            })
            .collect();
        legend.push(LegendEntry {
            sym: LegendSym::Line {
                color: (0, 0, 0),
                dashed: false,
            },
            text: "y = x".into(),
        });
        legend.push(LegendEntry {
            sym: LegendSym::Swatch((200, 200, 200)),
            text: "±10 %".into(),
        });
        let lw = legend_width(&legend);
        let (w, _) = body.dim_in_pixel();
        let (area, legend_area) = body.split_horizontally(w - lw);
        draw_legend(&legend_area, &legend, 30)?;
        let ok = |v: f64| v.is_finite() && (!log || v > 0.0);
        let all: Vec<f64> = groups
            .iter()
            .flat_map(|g| g.points.iter())
            .filter(|p| ok(p.0) && ok(p.1))
            .flat_map(|p| [p.0, p.1])
            .collect();
        let scale = if log { Scale::Log } else { Scale::Linear };
        let ax = axis_for(scale, &all, false);
        let ay = ax.clone();
        let (lo, hi) = (ax.lo, ax.hi);
        let kind = ax.kind;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(ax, ay)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_labels(10)
            .y_labels(10)
            .x_desc(format!("predicted {quantity}{}", scale_note(kind)))
            .y_desc(format!("simulated {quantity}{}", scale_note(kind)))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .bold_line_style(RGBColor(200, 200, 200))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(err)?;
        // The band as a polygon: straight in linear and in log-log axes.
        let band = vec![
            (lo, 0.9 * lo),
            (hi, 0.9 * hi),
            (hi, 1.1 * hi),
            (lo, 1.1 * lo),
        ];
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                RGBColor(200, 200, 200).filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                vec![(lo, lo), (hi, hi)],
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        for (i, g) in groups.iter().enumerate() {
            let color = rgb(PALETTE[i % PALETTE.len()]);
            let plotting = chart.plotting_area();
            for &(x, y) in g.points.iter().filter(|p| ok(p.0) && ok(p.1)) {
                let px = plotting.map_coordinate(&(x, y));
                let (ox, oy) = plotting.get_base_pixel();
                let abs = plotting.strip_coord_spec();
                draw_shape(&abs, (px.0 - ox, px.1 - oy), i, color)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

// ---------------------------------------------------------------------------------
// Heat map.

/// Categorical cells over two parameters ([`heat_map`]).
#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// X axis caption (with units).
    pub x_label: String,
    /// Y axis caption (with units).
    pub y_label: String,
    /// Cell values along x (one per column, e.g. a gain).
    pub xs: Vec<f64>,
    /// Cell values along y (one per row).
    pub ys: Vec<f64>,
    /// Category index of each cell, `cells[i_y * xs.len() + i_x]`; an index past
    /// `categories` draws a white cell.
    pub cells: Vec<usize>,
    /// Category names (legend), e.g. `["converged", "limit cycle", "diverging"]`.
    pub categories: Vec<String>,
    /// Category colours (none: the categorical palette).
    pub colors: Option<Vec<Rgb>>,
}

/// Cell-index axis labelled with the cell values.
#[derive(Clone, Debug)]
struct CellAxis {
    n: usize,
}

impl Ranged for CellAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let r = value / self.n as f64;
        limit.0 + (r * f64::from(limit.1 - limit.0)).round() as i32
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        let max = hint.bold_points().max(1);
        let step = self.n.div_ceil(max).max(1);
        (0..self.n).step_by(step).map(|i| i as f64 + 0.5).collect()
    }
    fn range(&self) -> Range<f64> {
        0.0..self.n as f64
    }
}

impl ValueFormatter<f64> for CellAxis {
    fn format(value: &f64) -> String {
        format!("{value}")
    }
}

/// Draws a [`HeatMap`].
pub fn heat_map(h: &HeatMap) -> Result<String, ChartError> {
    let (nx, ny) = (h.xs.len(), h.ys.len());
    if nx == 0 || ny == 0 || h.cells.len() != nx * ny {
        return Err(ChartError(format!(
            "heat map: {} cells for {nx} x {ny}",
            h.cells.len()
        )));
    }
    let color_of = |k: usize| -> Option<Rgb> {
        if k >= h.categories.len() {
            return None;
        }
        Some(match &h.colors {
            Some(c) if k < c.len() => c[k],
            _ => PALETTE[k % PALETTE.len()],
        })
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let body = title_block(&root, &h.title, "")?;
        let legend: Vec<LegendEntry> = h
            .categories
            .iter()
            .enumerate()
            .map(|(k, name)| LegendEntry {
                sym: LegendSym::Swatch(color_of(k).unwrap_or((255, 255, 255))),
                text: format!("{name} ({})", h.cells.iter().filter(|&&c| c == k).count()),
            })
            .collect();
        let lw = legend_width(&legend);
        let (w, _) = body.dim_in_pixel();
        let (area, legend_area) = body.split_horizontally(w - lw);
        draw_legend(&legend_area, &legend, 30)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(CellAxis { n: nx }, CellAxis { n: ny })
            .map_err(err)?;
        let xs = h.xs.clone();
        let ys = h.ys.clone();
        let fx = move |v: &f64| fmt_num(xs[(*v as usize).min(nx - 1)]);
        let fy = move |v: &f64| fmt_num(ys[(*v as usize).min(ny - 1)]);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(10)
            .y_labels(12)
            .x_desc(h.x_label.clone())
            .y_desc(h.y_label.clone())
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .draw()
            .map_err(err)?;
        chart
            .draw_series((0..nx * ny).filter_map(|k| {
                let (i, j) = (k % nx, k / nx);
                color_of(h.cells[k]).map(|c| {
                    Rectangle::new(
                        [(i as f64, j as f64), (i as f64 + 1.0, j as f64 + 1.0)],
                        rgb(c).filled(),
                    )
                })
            }))
            .map_err(err)?;
        // Thin cell borders when the cells are large enough to see them.
        if nx <= 40 && ny <= 40 {
            chart
                .draw_series((0..nx * ny).map(|k| {
                    let (i, j) = (k % nx, k / nx);
                    Rectangle::new(
                        [(i as f64, j as f64), (i as f64 + 1.0, j as f64 + 1.0)],
                        WHITE.mix(0.8).stroke_width(1),
                    )
                }))
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels() {
        assert_eq!(fmt_tick(0.0), "0");
        assert_eq!(fmt_tick(100.0), "100");
        assert_eq!(fmt_tick(1e5), "10⁵");
        assert_eq!(fmt_tick(-1e-4), "−10⁻⁴");
        assert_eq!(fmt_tick(2e5), "2×10⁵");
        assert_eq!(fmt_tick(0.25), "0.25");
        assert_eq!(fmt_num(1.23456), "1.235");
        assert_eq!(fmt_num(1234.6), "1235");
        assert_eq!(fmt_num(1e-4), "1e-4");
        assert_eq!(fmt_num(-2.5e7), "-2.5e7");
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

    /// Writes one sample of each generic chart to `$JOINTDF_CHART_SAMPLES` (a
    /// directory), to look at: `JOINTDF_CHART_SAMPLES=/tmp/c cargo test -p jointdf --lib
    /// chart_samples -- --ignored`.
    #[test]
    #[ignore]
    fn chart_samples() {
        let Some(dir) = std::env::var_os("JOINTDF_CHART_SAMPLES") else {
            return;
        };
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        // Time series and phase plane of a decaying oscillation.
        let t: Vec<f64> = (0..2000).map(|i| f64::from(i) * 0.005).collect();
        let e: Vec<f64> = t
            .iter()
            .map(|t| 0.1 * (-0.3 * t).exp() * (4.0 * t).cos())
            .collect();
        let de: Vec<f64> = t
            .iter()
            .map(|t| 0.1 * (-0.3 * t).exp() * (-0.3 * (4.0 * t).cos() - 4.0 * (4.0 * t).sin()))
            .collect();
        let mut p = LinePlot::new("joint 2 error", "t [s]", "e [rad]");
        p.series.push(Series::new(
            "e",
            t.iter().copied().zip(e.iter().copied()).collect(),
        ));
        p.series.push(Series {
            dashed: true,
            ..Series::new(
                "envelope",
                t.iter().map(|&t| (t, 0.1 * (-0.3 * t).exp())).collect(),
            )
        });
        write_svg(&dir.join("time_series.svg"), &line_chart(&p).unwrap()).unwrap();
        let mut p = LinePlot::new("phase plane", "e [rad]", "e' [rad/s]");
        p.include_origin = true;
        p.series.push(Series {
            mark_start: true,
            ..Series::new(
                "joint 2",
                e.iter().copied().zip(de.iter().copied()).collect(),
            )
        });
        write_svg(&dir.join("phase_plane.svg"), &line_chart(&p).unwrap()).unwrap();
        // Predicted against simulated.
        let groups = vec![
            ScatterGroup {
                label: "backlash".into(),
                points: vec![(0.01, 0.011), (0.02, 0.017), (0.05, 0.052), (0.2, 0.26)],
            },
            ScatterGroup {
                label: "flexible".into(),
                points: vec![(0.003, 0.0031), (0.3, 0.29)],
            },
            ScatterGroup {
                label: "friction + PID".into(),
                points: vec![(0.1, 0.12), (1.0, 0.8)],
            },
        ];
        write_svg(
            &dir.join("scatter.svg"),
            &predicted_vs_simulated("limit-cycle amplitude", "amplitude [rad]", &groups, true)
                .unwrap(),
        )
        .unwrap();
        // A stability map over two gains.
        let xs = jointdf_df::logspace(1.0, 100.0, 24);
        let ys = jointdf_df::logspace(0.1, 10.0, 18);
        let cells = (0..xs.len() * ys.len())
            .map(|k| {
                let (x, y) = (xs[k % xs.len()], ys[k / xs.len()]);
                if x * y < 20.0 {
                    0
                } else if x < 3.0 * y * y {
                    1
                } else {
                    2
                }
            })
            .collect();
        let h = HeatMap {
            title: "FOM-VSC + flexible joint 2: simulated class".into(),
            x_label: "K [N·m·s/rad]".into(),
            y_label: "c [1/s]".into(),
            xs,
            ys,
            cells,
            categories: vec!["converged".into(), "limit cycle".into(), "diverging".into()],
            colors: Some(vec![(44, 160, 44), (255, 127, 14), (214, 39, 40)]),
        };
        write_svg(&dir.join("heat_map.svg"), &heat_map(&h).unwrap()).unwrap();
    }

    #[test]
    fn charts_render() {
        let mut p = LinePlot::new("t", "x [s]", "y [rad]");
        p.series.push(Series::new(
            "a",
            vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)],
        ));
        let s = line_chart(&p).unwrap();
        assert!(s.starts_with("<svg") && s.contains("x [s]"));
        let h = HeatMap {
            title: "h".into(),
            x_label: "K".into(),
            y_label: "c".into(),
            xs: vec![1.0, 2.0],
            ys: vec![1.0, 2.0, 3.0],
            cells: vec![0, 1, 1, 0, 2, 9],
            categories: vec!["a".into(), "b".into(), "c".into()],
            colors: None,
        };
        assert!(heat_map(&h).unwrap().contains("<rect"));
        let g = ScatterGroup {
            label: "g".into(),
            points: vec![(1.0, 1.05), (2.0, 1.5)],
        };
        assert!(predicted_vs_simulated("s", "frequency [rad/s]", &[g], true).is_ok());
    }
}
