//! Samples of every chart, to look at (ignored: they write files).

use jointdf_charts::*;

/// `n` values from `a` to `b`, evenly spaced in log.
fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    let (la, lb) = (a.log10(), b.log10());
    (0..n)
        .map(|i| 10f64.powf(la + (lb - la) * i as f64 / (n - 1) as f64))
        .collect()
}

/// Writes one sample of each generic chart to `$JOINTDF_CHART_SAMPLES` (a
/// directory), to look at: `JOINTDF_CHART_SAMPLES=/tmp/c cargo test -p
/// jointdf-charts --test samples -- --ignored`.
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
    // The same phase plane twice, side by side.
    p.title = "joint 1".into();
    let mut q = p.clone();
    q.title = "joint 2".into();
    let row = LineRow {
        size: (1100, 520),
        ..LineRow::new("phase planes", vec![p, q])
    };
    write_svg(&dir.join("phase_row.svg"), &line_chart_row(&row).unwrap()).unwrap();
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
        &predicted_vs_simulated("limit-cycle amplitude", "amplitude [rad]", &groups, true).unwrap(),
    )
    .unwrap();
    // A stability map over two gains.
    let xs = logspace(1.0, 100.0, 24);
    let ys = logspace(0.1, 10.0, 18);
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
