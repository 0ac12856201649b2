//! Describing functions and limit-cycle prediction for the jointdf robot joints
//! (docs/model.md sec. 4).
//!
//! * [`controller`]: controller DFs `N_c(a, w)` (VSC FOM/SOM and PID in closed form,
//!   checked against a numerical harmonic analysis of the physics' controllers; generic
//!   static nonlinearities from [`nonlinearity`]).
//! * [`plant`]: plant DFs `N_p(a, w)` of one decoupled joint: rigid, friction (imposed
//!   motion closed form; numerical with sticking), backlash (numerical), flexible, any
//!   linear transfer function ([`linear`]). Numerical DFs run the physics crate's
//!   [`jointdf_physics::Robot`] ([`forced`]).
//! * [`harmonic`]: fundamental, DC and distortion of sampled signals; Fourier
//!   coefficients by adaptive quadrature.
//! * [`map`]: DF maps over amplitude x frequency grids, in parallel (rayon),
//!   deterministic.
//! * [`mod@predict`]: the harmonic balance `N_c(a, w) = -1/N_p(a, w)` for the regulation
//!   loop `e = -q`: every solution in a box, with its stability (Loeb) and distortion.
//! * [`coupled`]: the coupled prediction: the joint under test on the linearized coupled
//!   arm, the other joint's loop closed (a frequency-dependent plant `G_c(jw)`), solved
//!   by the same harmonic balance.
//!
//! Pure: no I/O, no unsafe, deterministic (parallel results equal sequential ones).
#![forbid(unsafe_code)]

pub mod complex;
pub mod controller;
pub mod coupled;
pub mod forced;
pub mod harmonic;
pub mod linear;
pub mod map;
pub mod nonlinearity;
pub mod plant;
pub mod predict;

pub use complex::Complex;
pub use controller::ControllerDf;
pub use coupled::{CoupledPlant, OtherJoint, OtherLoop, predict_coupled, predict_coupled_with};
pub use forced::{DfError, ForcedResponse, Numerics};
pub use linear::TransferFunction;
pub use map::{
    ControllerMap, ControllerMapPoint, PlantMap, PlantMapPoint, controller_map, logspace,
    plant_map, plant_map_torque, plant_map_warm,
};
pub use nonlinearity::{StaticNonlinearity, n_sat};
pub use plant::{Coordinate, PlantDf, PlantPoint};
pub use predict::{
    Bounds, LoopPlant, Prediction, SolveOptions, predict, predict_loop, predict_with,
};
