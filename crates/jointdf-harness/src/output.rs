//! Writing a run: CSV (a header of variable names, `time` first) and the phase-plane
//! plot `e` vs `e'` of the paper's Fig. 6 and 7 (SVG, plotters).

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use plotters::prelude::*;

use super::{Error, RunResult};

/// A number in the shortest form that reads back to the same `f64`.
pub fn fmt_f64(v: f64, s: &mut String) {
    let a = v.abs();
    if v == 0.0 || (1e-5..1e16).contains(&a) || !v.is_finite() {
        let _ = write!(s, "{v}");
    } else {
        let _ = write!(s, "{v:e}");
    }
}

/// The CSV text of `result`.
pub fn csv(result: &RunResult) -> String {
    let cols = result.columns();
    let rows = result.time.len();
    let mut s = String::with_capacity((rows + 1) * cols.len() * 22);
    let names: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
    s.push_str(&names.join(","));
    s.push('\n');
    for k in 0..rows {
        for (i, (_, v)) in cols.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            fmt_f64(v[k], &mut s);
        }
        s.push('\n');
    }
    s
}

/// Writes the CSV of `result` to `path`.
pub fn write_csv(result: &RunResult, path: &Path) -> Result<(), Error> {
    let io = |e: std::io::Error| Error::Io {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
    f.write_all(csv(result).as_bytes()).map_err(io)?;
    f.flush().map_err(io)
}

fn range(v: &[f64]) -> (f64, f64) {
    let (lo, hi) = v
        .iter()
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * (1.0 + hi.abs().max(lo.abs())));
    (lo - pad, hi + pad)
}

/// A tick label: 4 significant digits, no `-0`.
fn tick(v: &f64) -> String {
    if v.abs() < 1e-12 {
        return "0".to_owned();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

/// The phase plane `e` vs `e'` of both joints, side by side, as SVG at `path`.
pub fn write_phase_plot(result: &RunResult, title: &str, path: &Path) -> Result<(), Error> {
    let err = |e: String| Error::Io {
        path: path.to_owned(),
        message: format!("cannot draw the plot: {e}"),
    };
    let root = SVGBackend::new(path, (1100, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((1, 2));
    for (j, area) in panels.iter().enumerate() {
        let s = &result.joints[j];
        let (x0, x1) = range(&s.e);
        let (y0, y1) = range(&s.de);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("joint {}", j + 1), ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .x_desc("e [rad]")
            .y_desc("e' [rad/s]")
            .draw()
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(LineSeries::new(
                s.e.iter().zip(&s.de).map(|(&x, &y)| (x, y)),
                &BLUE,
            ))
            .map_err(|e| err(e.to_string()))?;
        if let (Some(&x), Some(&y)) = (s.e.first(), s.de.first()) {
            chart
                .draw_series(std::iter::once(Circle::new((x, y), 4, RED.filled())))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick(&-0.0), "0");
        assert_eq!(tick(&-1e-17), "0");
        assert_eq!(tick(&0.05), "0.05");
        assert_eq!(tick(&-0.25), "-0.25");
        assert_eq!(tick(&1234.6), "1235");
        assert_eq!(tick(&0.000123456), "0.0001235");
    }

    #[test]
    fn numbers_read_back_exactly() {
        for v in [0.0, 0.5, -1.25e-7, 1e300, 3.0e-310, 12345.678, -0.1, 1e16] {
            let mut s = String::new();
            fmt_f64(v, &mut s);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
            assert!(s.len() < 26, "{s}");
        }
    }
}
