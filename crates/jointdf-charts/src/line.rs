//! Line charts: polylines and point markers on linear, log or symlog axes
//! ([`line_chart`]), alone or several side by side ([`line_chart_row`]).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::axis::{Axis, Scale, axis_for, scale_note};
use crate::colors::{Rgb, family_color, rgb};
use crate::legend::{LegendEntry, LegendSym, draw_legend, legend_width};
use crate::{ChartError, FONT, SIZE, err};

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
    /// Size in px (of the whole document; unused for a panel of a [`LineRow`]).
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

/// Font size (px) of a document's title.
const TITLE_PX: u32 = 20;
/// Font size (px) of a panel's title in a [`LineRow`].
const PANEL_TITLE_PX: u32 = 16;
/// Most major ticks along x of a chart (fewer on a narrow panel).
const X_LABELS: usize = 12;

/// Draws `title` (font size 20) and `subtitle` centred at the top of `root` and returns
/// the area below them.
pub(crate) fn title_block<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
) -> Result<DrawingArea<DB, Shift>, ChartError> {
    title_block_sized(root, title, subtitle, TITLE_PX)
}

/// [`title_block`] with the title's font size `px`: the title 8 px below the top, the
/// subtitle 5 px below the title, the area from 8 px below the last line.
fn title_block_sized<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
    px: u32,
) -> Result<DrawingArea<DB, Shift>, ChartError> {
    let (w, _) = root.dim_in_pixel();
    let center = (w / 2) as i32;
    let px = px as i32;
    let t = (FONT, px)
        .into_font()
        .color(&BLACK)
        .pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ));
    root.draw(&Text::new(title.to_string(), (center, 8), t))
        .map_err(err)?;
    let mut top = px + 16;
    if !subtitle.is_empty() {
        let s = (FONT, 13).into_font().color(&RGBColor(70, 70, 70)).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ),
        );
        root.draw(&Text::new(subtitle.to_string(), (center, px + 13), s))
            .map_err(err)?;
        top = px + 32;
    }
    Ok(root.margin(top, 0, 0, 0))
}

/// Draws a [`LinePlot`].
pub fn line_chart(plot: &LinePlot) -> Result<String, ChartError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, plot.size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw_plot(&root, plot, TITLE_PX, X_LABELS)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Line charts side by side under one title ([`line_chart_row`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LineRow {
    /// Title of the whole row.
    pub title: String,
    /// A second, smaller title line (empty: none).
    pub subtitle: String,
    /// The panels, left to right, each with its own title, axes and legend (their
    /// `size` is not used: the panels share the width evenly).
    pub panels: Vec<LinePlot>,
    /// Size of the document in px.
    pub size: (u32, u32),
}

impl LineRow {
    /// A row of `panels` of the default height, 550 px wide per panel.
    pub fn new(title: impl Into<String>, panels: Vec<LinePlot>) -> Self {
        let n = panels.len().max(1) as u32;
        LineRow {
            title: title.into(),
            subtitle: String::new(),
            panels,
            size: (550 * n, SIZE.1),
        }
    }
}

/// Draws a [`LineRow`]: the title, then the panels as [`line_chart`] draws them (with
/// smaller titles) in equal columns.
pub fn line_chart_row(row: &LineRow) -> Result<String, ChartError> {
    if row.panels.is_empty() {
        return Err(ChartError("a row of line charts without panels".into()));
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, row.size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let body = title_block(&root, &row.title, &row.subtitle)?;
        let areas = body.split_evenly((1, row.panels.len()));
        for (area, plot) in areas.iter().zip(&row.panels) {
            // Fewer x labels on a narrow panel, so that they do not touch.
            let x_labels = (area.dim_in_pixel().0 as usize / 80).clamp(3, X_LABELS);
            draw_plot(area, plot, PANEL_TITLE_PX, x_labels)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Draws `plot` (title with font size `title_px`, legend, axes with at most `x_labels`
/// major ticks along x, and lines) in `area`.
fn draw_plot<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &LinePlot,
    title_px: u32,
    x_labels: usize,
) -> Result<(), ChartError> {
    let body = title_block_sized(area, &plot.title, &plot.subtitle, title_px)?;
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
    draw_lines_on(&plot_area, plot, &colors, x_labels)?;
    Ok(())
}

fn draw_lines_on<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &LinePlot,
    colors: &[Rgb],
    x_labels: usize,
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
        .x_labels(x_labels)
        .y_labels(14)
        .x_desc(xdesc)
        .y_desc(ydesc)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .bold_line_style(RGBColor(200, 200, 200))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(err)?;
    draw_origin_axes(&mut chart)?;
    draw_series(&mut chart, plot, colors)?;
    draw_markers(&mut chart, plot)
}

/// The chart of a line plot: `Axis` coordinates on both sides.
type LineChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

/// The axes through the origin where they fall inside.
fn draw_origin_axes<DB: DrawingBackend>(chart: &mut LineChart<'_, DB>) -> Result<(), ChartError> {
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
    Ok(())
}

/// Each series in its colour (dashed or solid, broken at non-finite points), with a
/// circle at its start if asked.
fn draw_series<DB: DrawingBackend>(
    chart: &mut LineChart<'_, DB>,
    plot: &LinePlot,
    colors: &[Rgb],
) -> Result<(), ChartError> {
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
    Ok(())
}

/// The markers: black circles, filled or hollow (white inside).
fn draw_markers<DB: DrawingBackend>(
    chart: &mut LineChart<'_, DB>,
    plot: &LinePlot,
) -> Result<(), ChartError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_points_break_the_line() {
        let nan = f64::NAN;
        let segs = segments(&[
            (nan, 0.0),
            (0.0, 1.0),
            (1.0, 2.0),
            (2.0, f64::INFINITY),
            (3.0, 2.0),
            (nan, nan),
        ]);
        assert_eq!(segs, vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(3.0, 2.0)]]);
        assert!(segments(&[(nan, nan)]).is_empty());
    }

    #[test]
    fn line_charts_render() {
        let mut p = LinePlot::new("t", "x [s]", "y [rad]");
        p.series.push(Series::new(
            "a",
            vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)],
        ));
        let s = line_chart(&p).unwrap();
        assert!(s.starts_with("<svg") && s.contains("x [s]"));
        assert!(s.contains(r#"width="800" height="600""#));
        // An empty chart still has axes.
        assert!(line_chart(&LinePlot::new("empty", "x", "y")).is_ok());
    }

    #[test]
    fn a_row_draws_every_panel_side_by_side() {
        let panel = |j: usize| {
            let mut p = LinePlot::new(format!("joint {j}"), "e [rad]", "e' [rad/s]");
            p.include_origin = true;
            p.series.push(Series {
                mark_start: true,
                ..Series::new("", vec![(0.1, 0.0), (0.0, -0.2), (-0.05, 0.0)])
            });
            p
        };
        let row = LineRow {
            size: (1100, 520),
            ..LineRow::new("phase plane", vec![panel(1), panel(2)])
        };
        let s = line_chart_row(&row).unwrap();
        assert!(s.contains(r#"width="1100" height="520""#));
        for text in ["phase plane", "joint 1", "joint 2"] {
            assert_eq!(s.matches(text).count(), 1, "{text}");
        }
        assert_eq!(
            s.matches("e&apos; [rad/s]").count() + s.matches("e' [rad/s]").count(),
            2
        );
        assert_eq!(LineRow::new("x", vec![panel(1)]).size, (550, 600));
        assert!(line_chart_row(&LineRow::new("none", Vec::new())).is_err());
    }
}
