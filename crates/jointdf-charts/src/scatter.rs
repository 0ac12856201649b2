//! Scatter of predicted against simulated values, with `y = x` and a `+-10 %` band.

use plotters::prelude::*;

use crate::axis::{Axis, Scale, axis_for, scale_note};
use crate::colors::{PALETTE, rgb};
use crate::legend::{LegendEntry, LegendSym, draw_legend, draw_shape, legend_width};
use crate::line::title_block;
use crate::{ChartError, FONT, SIZE, err};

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
        let legend = scatter_legend(groups);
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
        draw_band_and_points(&mut chart, groups, (lo, hi), ok)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The legend: one shape per group (with its count), `y = x` and the band.
fn scatter_legend(groups: &[ScatterGroup]) -> Vec<LegendEntry> {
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
    legend
}

/// The grey +-10 % band and `y = x` over `[lo, hi]`, then each group's points.
fn draw_band_and_points<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<Axis, Axis>>,
    groups: &[ScatterGroup],
    (lo, hi): (f64, f64),
    ok: impl Fn(f64) -> bool,
) -> Result<(), ChartError> {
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
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scatter_renders_one_shape_per_group() {
        let g = ScatterGroup {
            label: "g".into(),
            points: vec![(1.0, 1.05), (2.0, 1.5)],
        };
        assert!(
            predicted_vs_simulated("s", "frequency [rad/s]", std::slice::from_ref(&g), true)
                .is_ok()
        );
        let s = predicted_vs_simulated("s", "amplitude [rad]", &[g], false).unwrap();
        assert!(s.contains("predicted amplitude [rad]") && s.contains("g (2)"));
        // Log axes leave out what they cannot show.
        let bad = ScatterGroup {
            label: "b".into(),
            points: vec![(-1.0, 1.0), (0.0, 2.0), (f64::NAN, 1.0)],
        };
        assert!(predicted_vs_simulated("s", "a", &[bad], true).is_ok());
    }
}
