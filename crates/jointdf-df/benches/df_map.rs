//! Times a 64 x 64 backlash DF map (joint 2 defaults: L = 4, J_M = 5, h = 0.018,
//! eps = 0.8) at a relative accuracy of 1e-4 on the fundamental, on all cores.
//!
//! Two maps: over torque amplitudes x frequencies (the direct evaluation) and over
//! position amplitudes x frequencies (each point searched in torque). Prints the wall
//! times, the worst accuracy estimate over the periodic points and the number of
//! points whose forced response is not periodic (long-window averages).

use jointdf_df::map::{logspace, plant_map, plant_map_torque};
use jointdf_df::{Numerics, PlantDf};
use std::time::Instant;

fn main() {
    let numerics = Numerics {
        rel_tol: 1e-4,
        ..Numerics::default()
    };
    let plant = PlantDf::Backlash {
        j_link: 4.0,
        j_motor: 5.0,
        h: 0.018,
        eps: 0.8,
        numerics,
    };
    let ws = logspace(1.0, 100.0, 64);
    let threads = rayon::current_num_threads();

    let ts = logspace(1.0, 1e5, 64);
    let t0 = Instant::now();
    let m = plant_map_torque(&plant, &ts, &ws);
    let dt = t0.elapsed();
    let (worst, aperiodic) = m.accuracy();
    let moving = m
        .points
        .iter()
        .filter(|p| p.point.as_ref().is_some_and(|q| q.moving))
        .count();
    let failed = m.points.iter().filter(|p| p.point.is_none()).count();
    println!(
        "backlash DF map 64x64, torque [1, 1e5] N m x w [1, 100] rad/s, rel_tol 1e-4, {threads} threads: {:.3} s \
         ({moving} moving, {aperiodic} not periodic, {failed} failed, worst periodic accuracy estimate {worst:.1e})",
        dt.as_secs_f64()
    );

    let amps = logspace(1e-3, 1.0, 64);
    let t0 = Instant::now();
    let m = plant_map(&plant, &amps, &ws);
    let dt = t0.elapsed();
    let (worst, aperiodic) = m.accuracy();
    let failed = m.points.iter().filter(|p| p.point.is_none()).count();
    println!(
        "backlash DF map 64x64, amplitude [1e-3, 1] rad x w [1, 100] rad/s, rel_tol 1e-4, {threads} threads: {:.3} s \
         ({aperiodic} not periodic, {failed} failed, worst periodic accuracy estimate {worst:.1e})",
        dt.as_secs_f64()
    );
}
