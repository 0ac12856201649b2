//! DF maps over amplitude x frequency grids, computed in parallel with rayon.
//!
//! Every grid point is computed independently of the others (a cold start for numerical
//! plants), so the result does not depend on the number of threads or on the order of
//! evaluation: a parallel map is bit-identical to a sequential one.

use crate::complex::Complex;
use crate::controller::ControllerDf;
use crate::plant::{Coordinate, PlantDf, PlantPoint};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One point of a [`PlantMap`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantMapPoint {
    /// Grid amplitude (position amplitude `a` or torque amplitude `T`, see
    /// [`PlantMap::axis`]).
    pub x: f64,
    /// Grid frequency (rad/s).
    pub w: f64,
    /// The evaluation, or none if it failed.
    pub point: Option<PlantPoint>,
    /// Why it failed.
    pub error: Option<String>,
}

/// A plant DF over a grid; `points[i_w * xs.len() + i_x]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantMap {
    /// What the first grid axis is: position (`Amplitude`) or torque amplitudes.
    pub axis: Coordinate,
    /// First grid axis.
    pub xs: Vec<f64>,
    /// Frequencies (rad/s).
    pub ws: Vec<f64>,
    /// Row-major in frequency.
    pub points: Vec<PlantMapPoint>,
}

impl PlantMap {
    /// The point at `(i_x, i_w)`.
    pub fn get(&self, i_x: usize, i_w: usize) -> &PlantMapPoint {
        &self.points[i_w * self.xs.len() + i_x]
    }

    /// Largest relative accuracy estimate over the points that were found periodic, and
    /// the number of points that were not periodic (long-window averages).
    pub fn accuracy(&self) -> (f64, usize) {
        let mut worst: f64 = 0.0;
        let mut aperiodic = 0;
        for p in self.points.iter().filter_map(|p| p.point.as_ref()) {
            if p.periodic {
                worst = worst.max(p.rel_error);
            } else {
                aperiodic += 1;
            }
        }
        (worst, aperiodic)
    }
}

/// Plant DF map over position amplitudes `amplitudes` x frequencies `ws` (numerical
/// plants: the torque is searched at each point, [`PlantDf::torque_for_amplitude`]).
pub fn plant_map(plant: &PlantDf, amplitudes: &[f64], ws: &[f64]) -> PlantMap {
    build(plant, amplitudes, ws, Coordinate::Amplitude)
}

/// Plant DF map over torque amplitudes `torques` x frequencies `ws` (the direct
/// evaluation of numerical plants).
pub fn plant_map_torque(plant: &PlantDf, torques: &[f64], ws: &[f64]) -> PlantMap {
    build(plant, torques, ws, Coordinate::Torque)
}

fn build(plant: &PlantDf, xs: &[f64], ws: &[f64], axis: Coordinate) -> PlantMap {
    let nx = xs.len();
    let points = (0..nx * ws.len())
        .into_par_iter()
        .map(|k| {
            let (x, w) = (xs[k % nx], ws[k / nx]);
            let r = match axis {
                Coordinate::Amplitude => plant.at_amplitude(x, w),
                Coordinate::Torque => plant.at_torque(x, w),
            };
            match r {
                Ok(p) => PlantMapPoint {
                    x,
                    w,
                    point: Some(p),
                    error: None,
                },
                Err(e) => PlantMapPoint {
                    x,
                    w,
                    point: None,
                    error: Some(e.to_string()),
                },
            }
        })
        .collect();
    PlantMap {
        axis,
        xs: xs.to_vec(),
        ws: ws.to_vec(),
        points,
    }
}

/// One point of a [`ControllerMap`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerMapPoint {
    /// Error amplitude (rad).
    pub a: f64,
    /// Frequency (rad/s).
    pub w: f64,
    /// `N_c(a, w)`.
    pub nc: Complex,
    /// Harmonic distortion of the controller output.
    pub distortion: f64,
}

/// A controller DF over a grid; `points[i_w * amplitudes.len() + i_a]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerMap {
    /// Amplitudes.
    pub amplitudes: Vec<f64>,
    /// Frequencies.
    pub ws: Vec<f64>,
    /// Row-major in frequency.
    pub points: Vec<ControllerMapPoint>,
}

/// Controller DF map (closed forms) with the output distortion at each point.
pub fn controller_map(c: &ControllerDf, amplitudes: &[f64], ws: &[f64]) -> ControllerMap {
    let na = amplitudes.len();
    let points = (0..na * ws.len())
        .into_par_iter()
        .map(|k| {
            let (a, w) = (amplitudes[k % na], ws[k / na]);
            ControllerMapPoint {
                a,
                w,
                nc: c.df(a, w),
                distortion: c.distortion(a, w),
            }
        })
        .collect();
    ControllerMap {
        amplitudes: amplitudes.to_vec(),
        ws: ws.to_vec(),
        points,
    }
}

/// `n` logarithmically spaced values from `lo` to `hi` (both included).
pub fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![lo],
        _ => (0..n)
            .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp())
            .collect(),
    }
}
