//! SVG charts (plotters, SVG backend): generic, knowing nothing of describing functions.
//!
//! Every function takes plain data and returns the SVG document as a `String`
//! ([`write_svg`] saves one). Default size [`SIZE`], 800 x 600 px; the legend, when
//! there is one, sits in a panel right of the plot, so it never covers a curve.
//!
//! # Charts
//!
//! * [`line_chart`]: any set of polylines and point markers ([`LinePlot`], [`Series`],
//!   [`Marker`]): time series, phase planes, curves in the complex plane.
//!   [`line_chart_row`] draws several of them side by side under one title
//!   ([`LineRow`]). This is the one way the project draws a line chart.
//! * [`predicted_vs_simulated`]: scatter of predicted (x) against simulated (y) values
//!   ([`ScatterGroup`]), the line `y = x` and a grey `+-10 %` band.
//! * [`heat_map`]: categorical cells over two parameters ([`HeatMap`]; stability maps
//!   over two gains).
//!
//! # Modules by concern
//!
//! * `axis`: [`Scale`] and the coordinate the charts draw in (linear, log, symlog),
//!   its ticks; `format`: the tick and label numbers ([`fmt_tick`], [`fmt_num`]).
//! * `legend`: the legend panel and the scatter marker shapes.
//! * `line`, `scatter`, `heat`: the charts; `colors`: the palettes.
//!
//! # Scaling: symmetric log
//!
//! Some data span several decades and change sign (the `-1/N_p` of a backlash joint
//! grows as `w^2` and falls towards 0 near the play; a flexible joint's changes sign in
//! both parts): neither a linear nor a log axis shows that. [`Scale::Auto`] keeps an
//! axis linear when its data span less than two decades, and otherwise uses a
//! *symmetric log* axis: linear on `[-l, l]`, logarithmic outside
//! (`v -> sign(v) (1 + log10(|v| / l))`), with the threshold `l` the power of ten at or
//! below the 10th percentile of the nonzero `|v|` (at least `1e-7` of the largest), so
//! that zero, sign changes and every decade above `l` stay visible. The ticks are then
//! `0, +-l, +-10 l, ...`, labelled as powers of ten; the axis caption says "symlog". The
//! price is that the plane is not conformal: distances and angles are only meaningful
//! within a decade. Curves are drawn in data units and mapped by the axis, so markers
//! and intersections sit exactly on the curves.
#![forbid(unsafe_code)]

use std::path::Path;

mod axis;
mod colors;
mod format;
mod heat;
mod legend;
mod line;
mod scatter;

pub use axis::Scale;
pub use colors::{BLUE_DARK, BLUE_LIGHT, PALETTE, RED_DARK, RED_LIGHT, Rgb, shade};
pub use format::{fmt_num, fmt_tick};
pub use heat::{HeatMap, heat_map};
pub use line::{LinePlot, LineRow, Marker, Series, line_chart, line_chart_row};
pub use scatter::{ScatterGroup, predicted_vs_simulated};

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
