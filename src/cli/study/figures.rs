//! Stability maps of the flexible joint over the controller gains, and the study's
//! figures.

use std::path::Path;

use jointdf::charts::{self, ComplexCurve, Family};
use jointdf::classify::{self, Class};
use jointdf::harness::{Fmus, RunOptions};
use jointdf_df::{PlantDf, controller_map, logspace, plant_map, plant_map_torque};
use rayon::prelude::*;
use serde::Serialize;

use super::{Case, CaseResult, Controller, Plant, Results};

/// One cell of a gain map.
#[derive(Clone, Debug, Serialize)]
pub struct GainCell {
    pub x: f64,
    pub y: f64,
    /// "limit_cycle" when a stable limit cycle is predicted, else "converged".
    pub predicted: &'static str,
    pub predicted_frequency: Option<f64>,
    pub simulated: Class,
    pub simulated_frequency: f64,
    /// The settled class ([`classify::run_settled`]) and the simulated time it took
    /// [s] (null: not settled by the cap, [`MAP_CAP`]).
    pub settled: classify::SettledClass,
    pub settled_by: Option<f64>,
}

/// The cap on a gain-map cell's simulated time [s].
pub const MAP_CAP: f64 = 200.0;

/// A stability map of the decoupled flexible joint 2 over two gains.
#[derive(Clone, Debug, Serialize)]
pub struct GainMap {
    pub title: String,
    pub x_name: &'static str,
    pub y_name: &'static str,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub cells: Vec<GainCell>,
}

fn cell(
    fmus: &Fmus,
    controller: Controller,
    x: f64,
    y: f64,
    quick: bool,
) -> Result<GainCell, String> {
    let case = Case {
        id: format!("map-{}-{x:.3}-{y:.3}", controller.label()),
        groups: vec!["gain_map"],
        joint: 2,
        plant: Plant::Flexible,
        controller,
        decoupled: true,
        stop_time: if quick { 4.0 } else { 10.0 },
        step: 1e-3,
        cap: MAP_CAP,
    };
    let prediction = super::predict(&case, quick).unwrap_or_default();
    let stable = prediction
        .iter()
        .filter(|p| p.stable)
        .min_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
    let scenario = case.scenario(fmus.dir());
    let settings = classify::SettleSettings::for_stop(case.stop_time, case.cap);
    let sr = classify::run_settled(fmus, &scenario, &RunOptions::default(), 2, &settings);
    if let Some(e) = sr.error {
        return Err(e.to_string());
    }
    let b = &sr.settlement;
    Ok(GainCell {
        x,
        y,
        predicted: if stable.is_some() {
            "limit_cycle"
        } else {
            "converged"
        },
        predicted_frequency: stable.map(|p| p.frequency),
        // The map's four classes (docs/fmus.md's).
        simulated: b.class.interface().interface(),
        simulated_frequency: b.last.frequency,
        settled: b.class,
        settled_by: b.settled.then_some(b.simulated),
    })
}

/// The side of each gain map (`n x n` points).
fn gain_map_side(quick: bool) -> usize {
    if quick { 3 } else { 9 }
}

/// The points of both gain maps together.
pub fn gain_map_points(quick: bool) -> usize {
    2 * gain_map_side(quick).pow(2)
}

/// The two maps of the study: K against c (FOM-VSC) and K against omega_n (SOM-VSC);
/// `done` is called once a point (from the rayon workers).
pub fn gain_maps(
    fmus: &Fmus,
    quick: bool,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<GainMap>, String> {
    let n = gain_map_side(quick);
    let ks = logspace(1.0, 1000.0, n);
    let cs = logspace(0.5, 50.0, n);
    let wns = logspace(2.0, 200.0, n);
    let mut maps = Vec::new();
    for (title, y_name, ys, order) in [
        (
            "FOM-VSC on the flexible joint 2: K against c",
            "c [1/s]",
            &cs,
            1,
        ),
        (
            "SOM-VSC on the flexible joint 2: K against omega_n",
            "omega_n [rad/s]",
            &wns,
            2,
        ),
    ] {
        let points: Vec<(f64, f64)> = ys
            .iter()
            .flat_map(|&y| ks.iter().map(move |&k| (k, y)))
            .collect();
        let cells = points
            .par_iter()
            .map(|&(k, y)| {
                let controller = match (order, Controller::vsc(order)) {
                    (
                        1,
                        Controller::Vsc {
                            order,
                            tau_max,
                            xi,
                            omega_n,
                            ..
                        },
                    ) => Controller::Vsc {
                        order,
                        k,
                        tau_max,
                        c: y,
                        xi,
                        omega_n,
                    },
                    (
                        _,
                        Controller::Vsc {
                            order,
                            tau_max,
                            c,
                            xi,
                            ..
                        },
                    ) => Controller::Vsc {
                        order,
                        k,
                        tau_max,
                        c,
                        xi,
                        omega_n: y,
                    },
                    (_, other) => other,
                };
                let r = cell(fmus, controller, k, y, quick);
                done();
                r
            })
            .collect::<Result<Vec<_>, _>>()?;
        maps.push(GainMap {
            title: title.into(),
            x_name: "K",
            y_name,
            xs: ks.clone(),
            ys: ys.clone(),
            cells,
        });
    }
    Ok(maps)
}

/// Figures written, as (title, relative path) pairs.
#[derive(Default)]
pub struct Figures {
    /// Shown right after the claims.
    pub overview: Vec<(String, String)>,
    /// Shown after the case table.
    pub details: Vec<(String, String)>,
}

struct Out<'a> {
    dir: &'a Path,
    figs: Figures,
}

impl Out<'_> {
    fn put(
        &mut self,
        overview: bool,
        name: &str,
        title: &str,
        svg: Result<String, charts::ChartError>,
    ) -> Result<(), String> {
        let svg = svg.map_err(|e| format!("figure {name}: {}", e.0))?;
        charts::write_svg(&self.dir.join(name), &svg)
            .map_err(|e| format!("figure {name}: {}", e.0))?;
        let entry = (title.to_owned(), name.to_owned());
        if overview {
            self.figs.overview.push(entry)
        } else {
            self.figs.details.push(entry)
        }
        Ok(())
    }
}

fn joint2(plant: Plant) -> Result<PlantDf, String> {
    let case = Case {
        id: String::new(),
        groups: Vec::new(),
        joint: 2,
        plant,
        controller: Controller::fom(),
        decoupled: true,
        stop_time: 0.0,
        step: 0.0,
        cap: 0.0,
    };
    PlantDf::from_robot(&case.robot_params()?, 1).map_err(|e| e.to_string())
}

fn plant_chart(plant: Plant, quick: bool) -> Result<(String, Vec<ComplexCurve>), String> {
    let n = if quick { 16 } else { 40 };
    let df = joint2(plant)?;
    let (ws, family) = match plant {
        Plant::Flexible => (logspace(10.0, 1000.0, n), Family::OverFrequency),
        _ => (logspace(0.3, 100.0, n), Family::OverFrequency),
    };
    let map = if df.is_numerical() {
        plant_map_torque(&df, &[6.0, 10.0, 20.0, 50.0], &ws)
    } else {
        plant_map(&df, &[0.01], &ws)
    };
    let mut curves = charts::plant_curves(&map, family);
    if !df.is_numerical() {
        curves[0].label = "amplitude independent".into();
    }
    Ok((format!("{} joint 2", plant.name()), curves))
}

fn vsc_curves(order: i32, quick: bool) -> Result<Vec<ComplexCurve>, String> {
    let n = if quick { 24 } else { 60 };
    let ws = logspace(0.1, 100.0, n);
    let amps = [0.01, 0.1, 0.5, 2.0];
    Ok(charts::controller_curves(
        &controller_map(&Controller::vsc(order).df()?, &amps, &ws),
        Family::OverFrequency,
    ))
}

fn class_index(c: &str) -> usize {
    ["converged", "limit_cycle", "diverging", "irregular"]
        .iter()
        .position(|k| *k == c)
        .unwrap_or(4)
}

/// Writes every figure of the study into `dir`.
pub fn write_all(dir: &Path, results: &Results, quick: bool) -> Result<Figures, String> {
    let mut out = Out {
        dir,
        figs: Figures::default(),
    };
    let fig3 = [
        Plant::Rigid,
        Plant::Friction { fs: 5.0 },
        Plant::Backlash { eps: 0.8 },
        Plant::Flexible,
    ];
    let overlays: Vec<&CaseResult> = results
        .cases
        .iter()
        .filter(|c| c.decoupled && c.joint == 2 && matches!(c.controller, Controller::Vsc { .. }))
        .filter(|c| c.in_group("backlash_eps") || c.plant == Plant::Flexible)
        .take(if quick { 2 } else { 8 })
        .collect();
    // Every plant chart at once: the numerical maps are slow at a few points each, so
    // they run side by side rather than one after the other.
    let mut plants: Vec<Plant> = fig3.to_vec();
    for c in &overlays {
        if !plants.contains(&c.plant) {
            plants.push(c.plant);
        }
    }
    let computed: Vec<(String, Vec<ComplexCurve>)> = plants
        .par_iter()
        .map(|&p| plant_chart(p, quick))
        .collect::<Result<_, _>>()?;
    let chart_of = |p: Plant| plants.iter().position(|q| *q == p).map(|i| &computed[i]);
    // Fig. 3: -1/N_p of each phenomenon at joint 2.
    for plant in fig3 {
        let (title, curves) = chart_of(plant).ok_or("missing plant chart")?;
        let sub = if matches!(plant, Plant::Friction { .. } | Plant::Backlash { .. }) {
            "numerical, from the periodic steady state under a torque T cos(w t); w from 0.3 to 100 rad/s"
        } else {
            "closed form"
        };
        let name = format!("fig3-{}.svg", plant.name());
        out.put(
            true,
            &name,
            &format!("Fig. 3: -1/N_p of the {title}"),
            charts::neg_inv_np_chart(&format!("-1/N_p, {title}"), sub, curves),
        )?;
    }
    // Fig. 5: N_c of both VSCs.
    for (order, label) in [(1, "FOM-VSC"), (2, "SOM-VSC")] {
        let name = format!("fig5-{}.svg", label.to_lowercase());
        out.put(
            true,
            &name,
            &format!("Fig. 5: N_c of the {label} (K = 10, tau_max = 10)"),
            charts::controller_df_chart(
                &format!("N_c(a, w), {label}"),
                "w from 0.1 to 100 rad/s",
                &vsc_curves(order, quick)?,
            ),
        )?;
    }
    // Overlays with the predicted intersections: the backlash eps sweep and the flexible joint.
    for c in overlays {
        let Controller::Vsc { order, .. } = c.controller else {
            continue;
        };
        let (_, np) = chart_of(c.plant).ok_or("missing plant chart")?;
        let markers = charts::prediction_markers(&c.prediction);
        let name = format!("overlay-{}.svg", c.id);
        let sub = format!(
            "-1/N_p per torque amplitude T; predicted: {}; simulated: {}",
            if c.prediction.is_empty() {
                "no intersection".into()
            } else {
                format!("{} intersection(s)", c.prediction.len())
            },
            c.simulation.class.as_str()
        );
        out.put(
            false,
            &name,
            &format!("N_c and -1/N_p, {}", c.id),
            charts::overlay_chart(&c.id, &sub, &vsc_curves(order, quick)?, np, &markers),
        )?;
    }
    coupled_overlays(&mut out, results)?;
    // Predicted against simulated amplitude and frequency, each cycle against the
    // prediction its case is judged on (a DF or a rattle orbit).
    let matched: Vec<_> = results
        .cases
        .iter()
        .filter_map(|c| {
            let j = c.judged();
            j.agreement.matched.map(|i| (c, j.on, j.cycles[i]))
        })
        .collect();
    type Get = fn(&CaseResult, (f64, f64, bool)) -> (f64, f64);
    let by_frequency: Get = |c, p| (p.1, c.simulation.frequency);
    let by_amplitude: Get = |c, p| (p.0, c.simulation.amplitude);
    for (quantity, unit, get) in [
        ("frequency", "[rad/s]", by_frequency),
        ("amplitude", "[rad]", by_amplitude),
    ] {
        let mut groups: Vec<charts::ScatterGroup> = Vec::new();
        for (plant, rattle, label) in [
            ("rigid", false, "rigid"),
            ("friction", false, "friction"),
            ("backlash", false, "backlash (DF)"),
            ("backlash", true, "backlash (rattle orbit)"),
            ("flexible", false, "flexible"),
        ] {
            let points: Vec<(f64, f64)> = matched
                .iter()
                .filter(|(c, on, _)| c.plant.name() == plant && (*on == "rattle") == rattle)
                .map(|(c, _, p)| get(c, *p))
                .collect();
            if !points.is_empty() {
                groups.push(charts::ScatterGroup {
                    label: label.into(),
                    points,
                });
            }
        }
        let name = format!("predicted-vs-simulated-{quantity}.svg");
        out.put(
            true,
            &name,
            &format!("Predicted against simulated {quantity}"),
            charts::predicted_vs_simulated(
                &format!("Limit cycles: predicted against simulated {quantity}"),
                &format!("{quantity} {unit}"),
                &groups,
                true,
            ),
        )?;
    }
    // Phase planes (Fig. 6 and 7): e against e' of the oscillating cases.
    let mut plot = charts::LinePlot::new(
        "Phase plane of the joint under test (last half of each run)",
        "e [rad]",
        "de/dt [rad/s]",
    );
    for c in results
        .cases
        .iter()
        .filter(|c| c.simulation.class == Class::LimitCycle && c.decoupled)
        .take(6)
    {
        let ph = &c.simulation.phase;
        let tail: Vec<(f64, f64)> = ph[ph.len() / 2..].iter().step_by(2).copied().collect();
        plot.series.push(charts::Series::new(c.id.clone(), tail));
    }
    if !plot.series.is_empty() {
        out.put(
            true,
            "phase-plane-limit-cycles.svg",
            "Phase planes of the simulated limit cycles (Fig. 6, 7)",
            charts::line_chart(&plot),
        )?;
    }
    let mut plot = charts::LinePlot::new(
        "Phase plane: friction and rigid joints under the VSCs (whole run)",
        "e [rad]",
        "de/dt [rad/s]",
    );
    for c in results.cases.iter().filter(|c| {
        c.in_group("base")
            && c.decoupled
            && c.joint == 2
            && matches!(c.plant, Plant::Rigid | Plant::Friction { .. })
    }) {
        let pts: Vec<(f64, f64)> = c.simulation.phase.iter().step_by(5).copied().collect();
        plot.series.push(charts::Series::new(c.id.clone(), pts));
    }
    out.put(
        true,
        "phase-plane-converging.svg",
        "Phase planes of converging cases (Fig. 6)",
        charts::line_chart(&plot),
    )?;
    exact_orbit_planes(&mut out, results)?;
    // Gain maps: DF prediction and simulation side by side.
    for (k, m) in results.gain_maps.iter().enumerate() {
        for (which, cells) in [
            (
                "DF prediction",
                m.cells
                    .iter()
                    .map(|c| class_index(c.predicted))
                    .collect::<Vec<_>>(),
            ),
            (
                "co-simulation",
                m.cells
                    .iter()
                    .map(|c| class_index(c.simulated.as_str()))
                    .collect(),
            ),
        ] {
            let h = charts::HeatMap {
                title: format!("{}: {which}", m.title),
                x_label: m.x_name.to_owned(),
                y_label: m.y_name.to_owned(),
                xs: m.xs.clone(),
                ys: m.ys.clone(),
                cells,
                categories: vec![
                    "converged".into(),
                    "limit cycle".into(),
                    "diverging".into(),
                    "irregular".into(),
                ],
                colors: Some(vec![
                    (120, 190, 120),
                    (230, 160, 60),
                    (210, 70, 70),
                    (150, 120, 200),
                ]),
            };
            let name = format!(
                "gain-map-{}-{}.svg",
                k + 1,
                if which.starts_with("DF") { "df" } else { "sim" }
            );
            out.put(false, &name, &h.title.clone(), charts::heat_map(&h))?;
        }
    }
    Ok(out.figs)
}

/// The overlays of the coupled cases that carry both plants' `-1/N_p` in results.json
/// (`prediction_coupled.curves`: rigid and flexible joints under a VSC): `N_c`, the
/// decoupled and the coupled `-1/N_p`, and both predictions' intersections.
fn coupled_overlays(out: &mut Out<'_>, results: &Results) -> Result<(), String> {
    for c in results.cases.iter().filter(|c| c.plant == Plant::Flexible) {
        let (Controller::Vsc { .. }, Some(pc)) = (&c.controller, &c.prediction_coupled) else {
            continue;
        };
        let Some(curves) = &pc.curves else {
            continue;
        };
        let np = [
            ComplexCurve {
                label: "−1/N_p, decoupled joint".into(),
                points: curves.decoupled.clone(),
            },
            ComplexCurve {
                label: format!(
                    "−1/N_p, coupled arm (other loop closed, hold {} s), a = {:.3e} rad",
                    pc.model.communication_step, curves.amplitude
                ),
                points: curves.coupled.clone(),
            },
        ];
        // N_c over the same frequencies, at the predicted amplitudes (both models).
        let mut amps: Vec<f64> = c
            .prediction
            .iter()
            .chain(&pc.cycles)
            .map(|p| p.amplitude)
            .collect();
        if amps.is_empty() {
            amps.push(curves.amplitude);
        }
        amps.sort_by(f64::total_cmp);
        amps.dedup_by(|a, b| (*a / *b).ln().abs() < 0.05);
        let nc = charts::controller_curves(
            &controller_map(&c.controller.df()?, &amps, &curves.frequency),
            Family::OverFrequency,
        );
        let mut markers = Vec::new();
        for (which, preds) in [("decoupled", &c.prediction), ("coupled", &pc.cycles)] {
            markers.extend(charts::prediction_markers(preds).into_iter().map(|mut m| {
                m.label = format!("{which}, {}", m.label);
                m
            }));
        }
        let sub = format!(
            "w from {:.0} to {:.0} rad/s; predicted: {} decoupled, {} coupled; simulated: {}",
            curves.frequency.first().copied().unwrap_or(f64::NAN),
            curves.frequency.last().copied().unwrap_or(f64::NAN),
            c.prediction.len(),
            pc.cycles.len(),
            c.simulation.class.as_str()
        );
        out.put(
            false,
            &format!("overlay-{}.svg", c.id),
            &format!("N_c and -1/N_p of both plant models, {}", c.id),
            charts::overlay_chart(&c.id, &sub, &nc, &np, &markers),
        )?;
    }
    Ok(())
}

/// The exact orbits over the simulated trajectories: one panel per case with an exact
/// orbit (at most four, those with both loops' first), the co-simulation's last cycles, the continuous-time orbit and
/// the sampled loop's cycle, each closed (results.json's `exact_orbits[].points`).
fn exact_orbit_planes(out: &mut Out, results: &Results) -> Result<(), String> {
    let mut panels = Vec::new();
    // the cases with both loops' cycles first
    let mut with: Vec<&CaseResult> = results
        .cases
        .iter()
        .filter(|c| !c.exact_orbits.is_empty())
        .collect();
    with.sort_by_key(|c| std::cmp::Reverse(c.exact_orbits.len()));
    for c in with.into_iter().take(4) {
        let mut plot = charts::LinePlot::new(c.id.clone(), "e [rad]", "de/dt [rad/s]");
        let ph = &c.simulation.phase;
        let w = c.exact_orbits[0].frequency;
        // the last three periods of the 1 ms samples
        let n = ((3.0 * std::f64::consts::TAU / w / 1e-3) as usize).clamp(10, ph.len());
        plot.series.push(charts::Series::new(
            "co-simulation",
            ph[ph.len() - n..].to_vec(),
        ));
        for o in &c.exact_orbits {
            let mut pts: Vec<(f64, f64)> = o.points.iter().map(|p| (p[0], p[1])).collect();
            if let Some(&first) = pts.first() {
                pts.push(first);
            }
            let mut s = charts::Series::new(format!("{} loop, exact", o.r#loop), pts);
            s.dashed = true;
            plot.series.push(s);
        }
        panels.push(plot);
    }
    if panels.is_empty() {
        return Ok(());
    }
    let row = charts::LineRow::new(
        "Exact cycles over the co-simulated trajectories (continuous-time orbit, sampled loop's cycle)",
        panels,
    );
    out.put(
        true,
        "phase-plane-exact-orbits.svg",
        "Phase planes: the exact cycles over the co-simulations",
        charts::line_chart_row(&row),
    )
}
