//! Stage 2 of the study: the DF predictions of each case's decoupled joint.

use jointdf_df::{Bounds, ControllerDf, PlantDf, Prediction, SolveOptions};

use super::cases::Case;

/// The search box of the DF predictions for a plant (the study's and `jointdf sweep`'s).
pub(crate) fn bounds_for(plant: &PlantDf) -> Bounds {
    match plant {
        PlantDf::Flexible { .. } => Bounds::new(1e-6, 10.0, 1.0, 2000.0),
        _ => Bounds::new(1e-4, 10.0, 0.05, 300.0),
    }
}

fn solve_options(quick: bool) -> SolveOptions {
    if quick {
        SolveOptions {
            grid_amplitude: 12,
            grid_frequency: 16,
            ..SolveOptions::default()
        }
    } else {
        SolveOptions::default()
    }
}

pub(super) fn predict(case: &Case, quick: bool) -> Result<Vec<Prediction>, String> {
    let mut p = case.robot_params()?;
    p.decoupled = true;
    let plant = PlantDf::from_robot(&p, case.joint - 1).map_err(|e| e.to_string())?;
    predict_plant(&plant, &case.controller.df()?, quick)
}

/// The limit cycles predicted for a decoupled plant under a controller, with the study's
/// search box and seeding grid (also used by `jointdf sweep`).
pub(crate) fn predict_plant(
    plant: &PlantDf,
    controller: &ControllerDf,
    quick: bool,
) -> Result<Vec<Prediction>, String> {
    // Numerical plant DFs (friction, backlash) cost a forced response per point: a
    // coarser seeding grid there keeps the study fast; closed forms get the full grid.
    let options = solve_options(quick || plant.is_numerical());
    jointdf_df::predict_with(controller, plant, bounds_for(plant), &options)
        .map_err(|e| e.to_string())
}

/// What a prediction depends on: the decoupled plant of the joint under test and its
/// controller (not the coupling, not the run length).
pub(super) fn prediction_key(case: &Case) -> String {
    format!("{}|{:?}|{:?}", case.joint, case.plant, case.controller)
}
