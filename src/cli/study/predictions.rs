//! Stage 2 of the study: the DF predictions of each case's decoupled joint, and of a
//! coupled case's joint on the coupled arm (issue 17); the periodic-impact (rattle)
//! orbits of a backlash joint under a VSC inside the play, which no DF represents.

use jointdf_df::rattle::{
    Rattle, RattleArm, RattleJoint, coupled_rattle, rattles_in_play, rattles_seen,
};
use jointdf_df::{
    Bounds, Complex, ControllerDf, CoupledPlant, PlantDf, Prediction, SolveOptions, logspace,
    predict_coupled_with,
};
use jointdf_physics::controllers::SurfaceOrder;
use serde::Serialize;

use super::cases::{Case, Plant};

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

/// The plant model of a coupled prediction, as results.json records it.
#[derive(Clone, Debug, Serialize)]
pub struct CoupledModel {
    /// Always "coupled": the arm linearized at the operating point, the other joint's
    /// loop closed by its controller (jointdf-df's `coupled` module).
    pub model: &'static str,
    /// The operating point (the references) [rad].
    pub operating_point: [f64; 2],
    /// The other joint's controller ("FOM-VSC", "PID"), rigid joint, its DF at the
    /// amplitude the coupling gives it.
    pub other_controller: String,
    /// Whether the co-simulation's zero-order hold of the torques is modelled.
    pub hold_modelled: bool,
    /// Its communication step [s] (0: continuous time).
    pub communication_step: f64,
}

/// A coupled case's prediction on the coupled arm (next to the decoupled `prediction`).
#[derive(Clone, Debug, Serialize)]
pub struct CoupledPrediction {
    pub model: CoupledModel,
    /// The predicted limit cycles (INTERFACE.md's keys `amplitude`, `frequency`, `stable`).
    pub cycles: Vec<Prediction>,
    pub error: Option<String>,
    /// `-1/N_p` of both plant models over the frequency, for the overlay figure (joints
    /// with a closed-form DF only: rigid, flexible).
    pub curves: Option<PlantCurves>,
}

/// `-1/N_p(w)` of the decoupled and the coupled plant at one link amplitude.
#[derive(Clone, Debug, Serialize)]
pub struct PlantCurves {
    /// The amplitude of the coupled curve (its other joint's saturation depends on it):
    /// the first stable coupled cycle's, else the first cycle's, else the box's smallest.
    pub amplitude: f64,
    pub frequency: Vec<f64>,
    pub decoupled: Vec<Complex>,
    pub coupled: Vec<Complex>,
}

fn plant_curves(
    plant: &CoupledPlant,
    decoupled: &PlantDf,
    cycles: &[Prediction],
    a_min: f64,
) -> Option<PlantCurves> {
    if decoupled.is_numerical() {
        return None;
    }
    let amplitude = cycles
        .iter()
        .find(|p| p.stable)
        .or(cycles.first())
        .map_or(a_min, |p| p.amplitude);
    let (lo, hi) = match decoupled {
        PlantDf::Flexible { .. } => (10.0, 1000.0),
        _ => (0.3, 100.0),
    };
    let mut frequency = logspace(lo, hi, 80);
    frequency.extend(cycles.iter().map(|p| p.frequency));
    frequency.sort_by(f64::total_cmp);
    let nan = Complex::new(f64::NAN, f64::NAN);
    let neg_inv = |g: Complex| -g.inv();
    Some(PlantCurves {
        amplitude,
        decoupled: frequency
            .iter()
            .map(|&w| {
                decoupled
                    .at_amplitude(amplitude, w)
                    .ok()
                    .and_then(|p| p.neg_inv)
                    .unwrap_or(nan)
            })
            .collect(),
        coupled: frequency
            .iter()
            .map(|&w| {
                plant
                    .plant_at(amplitude, w)
                    .map_or(nan, |(g, _)| neg_inv(g))
            })
            .collect(),
        frequency,
    })
}

/// The coupled prediction of a coupled case: the joint under test on the coupled arm at
/// the references 0, the other joint's controller as in the co-simulation, both torques
/// held over the case's communication step (the co-simulation's sampling is part of the
/// loop that is judged). `None` for a decoupled case.
pub(super) fn predict_coupled_case(case: &Case) -> Option<CoupledPrediction> {
    if case.decoupled {
        return None;
    }
    let other = case.other_controller();
    let model = CoupledModel {
        model: "coupled",
        operating_point: [0.0, 0.0],
        other_controller: other.label(),
        hold_modelled: case.step > 0.0,
        communication_step: case.step,
    };
    let run = || -> Result<(Vec<Prediction>, Option<PlantCurves>), String> {
        let p = case.robot_params()?;
        let plant = CoupledPlant::new(&p, case.joint - 1, model.operating_point, other.df()?)
            .map_err(|e| e.to_string())?
            .with_communication_step(case.step);
        let decoupled = plant.decoupled().map_err(|e| e.to_string())?;
        // The full seeding grid for closed-form plants even in the quick study: the
        // coupled flexible joint's cycle (small amplitude, near the coupled resonance) is
        // missed by the coarse grid's Newton seeds.
        let options = solve_options(decoupled.is_numerical());
        let bounds = bounds_for(&decoupled);
        let cycles = predict_coupled_with(&case.controller.df()?, &plant, bounds, &options)
            .map_err(|e| e.to_string())?;
        let curves = plant_curves(&plant, &decoupled, &cycles, bounds.a_min);
        Ok((cycles, curves))
    };
    let ((cycles, curves), error) = match run() {
        Ok(c) => (c, None),
        Err(e) => ((Vec::new(), None), Some(e)),
    };
    Some(CoupledPrediction {
        model,
        cycles,
        error,
        curves,
    })
}

/// The periodic-impact model of a backlash rattle, as results.json records it.
#[derive(Clone, Debug, Serialize)]
pub struct RattleModel {
    /// "periodic_impact" (decoupled): the link free between impacts, the VSC's torque
    /// exact along the free flight, the flow exact (jointdf-df's `rattle`);
    /// "periodic_impact_coupled_arm" (coupled): the link coupled to the other joint,
    /// rigid under its controller, the arm linearized at rest at the references, the
    /// flow by RK4 at `flow_step` (`coupled_rattle`). The symmetric orbit with one
    /// impact a half period in both; no hold of the torque.
    pub model: &'static str,
    /// Motor and gear inertia J_M [kg m^2].
    pub motor_inertia: f64,
    /// The link inertia an impact sees [kg m^2]: the decoupled link's, or on the coupled
    /// arm `1 / (M^-1)_tt`.
    pub link_inertia: f64,
    /// "decoupled" or "coupled_arm".
    pub link_inertia_from: &'static str,
    /// The total play h [rad] and the restitution.
    pub play: f64,
    pub eps: f64,
    /// Coupled: the links' mass matrix at the references `[m_tt, m_to, m_oo]` (the other
    /// joint's motor in `m_oo`) [kg m^2], the other joint's controller and the RK4 step
    /// [s].
    pub mass_matrix: Option<[f64; 3]>,
    pub other_controller: Option<String>,
    pub flow_step: Option<f64>,
}

/// A backlash case's rattle orbits (next to the DF predictions).
#[derive(Clone, Debug, Serialize)]
pub struct RattlePrediction {
    pub model: RattleModel,
    /// Every orbit found (jointdf-df's `Rattle`: `amplitude` of the fundamental,
    /// `frequency`, `stable` (asymptotically), `verdict`, `max_multiplier`,
    /// `multipliers`, `multiplier_error`, `drift_neutral`, ...).
    pub cycles: Vec<Rattle>,
    /// Coupled: the free-link orbits with the link inertia seen through the coupling at
    /// the orbit's frequency (the seeds of `cycles`, the approximation before the
    /// coupled-arm model); null for a decoupled case.
    pub free_link_cycles: Option<Vec<Rattle>>,
    /// The free-link inertia of `free_link_cycles` [kg m^2].
    pub free_link_inertia: Option<f64>,
}

/// The RK4 step of the coupled-arm rattle [s].
const COUPLED_FLOW_STEP: f64 = 1e-5;

/// The rattle orbits of a backlash case with 0 < eps < 1 under a VSC, or why the model
/// does not apply.
pub(super) fn predict_rattle_case(case: &Case) -> Result<RattlePrediction, String> {
    let Plant::Backlash { eps } = case.plant else {
        return Err("not a backlash joint".into());
    };
    if eps <= 0.0 {
        return Err(
            "eps = 0: every impact ends in contact, a phase the periodic-impact model does not have"
                .into(),
        );
    }
    if eps >= 1.0 {
        return Err("eps = 1: elastic impacts, the model is for 0 < eps < 1".into());
    }
    let ControllerDf::Vsc(vsc) = case.controller.df()? else {
        return Err("a PID: the model is for a VSC (its torque along a free flight)".into());
    };
    let p = case.robot_params()?;
    let k = case.joint - 1;
    let joint = RattleJoint::from_robot(&p, k, eps);
    let mut model = RattleModel {
        model: "periodic_impact",
        motor_inertia: joint.jm,
        link_inertia: joint.jl,
        link_inertia_from: "decoupled",
        play: joint.h,
        eps,
        mass_matrix: None,
        other_controller: None,
        flow_step: None,
    };
    if case.decoupled {
        return Ok(RattlePrediction {
            model,
            cycles: rattles_in_play(&joint, &vsc),
            free_link_cycles: None,
            free_link_inertia: None,
        });
    }
    let other = case.other_controller();
    let ControllerDf::Vsc(other_vsc) = other.df()? else {
        return Err("the other joint under a PID: the coupled-arm model is for a FOM-VSC".into());
    };
    if other_vsc.order != SurfaceOrder::First {
        return Err(
            "the other joint under a SOM-VSC: the coupled-arm model is for a FOM-VSC".into(),
        );
    }
    let plant = CoupledPlant::new(&p, k, [0.0, 0.0], other.df()?).map_err(|e| e.to_string())?;
    let (seen, free) = rattles_seen(&joint, &vsc, &|w| plant.link_inertia_seen(w), 60.0);
    let arm = RattleArm::from_robot(&p, k, eps, other_vsc);
    let cycles: Vec<Rattle> = free
        .iter()
        .filter_map(|r| coupled_rattle(&arm, &vsc, r, COUPLED_FLOW_STEP))
        .collect();
    model.model = "periodic_impact_coupled_arm";
    model.link_inertia = arm.impact_inertia();
    model.link_inertia_from = "coupled_arm";
    model.mass_matrix = Some([arm.m_tt, arm.m_to, arm.m_oo]);
    model.other_controller = Some(other.label());
    model.flow_step = Some(COUPLED_FLOW_STEP);
    Ok(RattlePrediction {
        model,
        cycles,
        free_link_cycles: Some(free),
        free_link_inertia: Some(seen),
    })
}
