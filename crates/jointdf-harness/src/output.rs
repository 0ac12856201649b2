//! Writing a run: CSV (a header of variable names, `time` first) and the phase-plane
//! plot `e` vs `e'` of the paper's Fig. 6 and 7 (SVG, the line charts of jointdf-charts).

use std::fmt::Write as _;
use std::io::Write;
use std::path::Path;

use jointdf_charts::{LinePlot, LineRow, Series, line_chart_row};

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

/// The phase plane `e` vs `e'` of both joints, side by side, as SVG at `path`; each
/// curve starts at the small open circle.
pub fn write_phase_plot(result: &RunResult, title: &str, path: &Path) -> Result<(), Error> {
    let panels = result
        .joints
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let mut p = LinePlot::new(format!("joint {}", j + 1), "e [rad]", "e' [rad/s]");
            p.series.push(Series {
                mark_start: true,
                ..Series::new("", s.e.iter().copied().zip(s.de.iter().copied()).collect())
            });
            p
        })
        .collect();
    let row = LineRow {
        size: (1100, 520),
        ..LineRow::new(title, panels)
    };
    let svg = line_chart_row(&row).map_err(|e| Error::Io {
        path: path.to_owned(),
        message: format!("cannot draw the plot: {}", e.0),
    })?;
    std::fs::write(path, svg).map_err(|e| Error::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
