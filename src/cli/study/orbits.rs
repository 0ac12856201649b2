//! The study's exact-orbit stage: for a case whose co-simulation ends oscillating, the
//! periodic orbit of the **continuous-time loop** (the controller inside the integration,
//! the SOM-VSC's acceleration feedback solved exactly: the loop the paper and the DF
//! describe), found by shooting on a Poincaré section (jointdf-orbit), seeded from the
//! co-simulation's last state. Its period, fundamental amplitude and offset, and its
//! stability from the Floquet multipliers, are the truth the DF prediction is judged
//! against; the gap to the co-simulated cycle is what the 1 ms sampled loop adds.
//!
//! Reach: jointdf-orbit's continuous loop covers the decoupled rigid and flexible joints
//! (`ContinuousJoint`); friction and backlash joints (stick/slip, impacts) and the
//! coupled arm are not covered, and such cases get no orbit, with the reason.

use jointdf::classify::Class;
use jointdf_df::ControllerDf;
use jointdf_orbit::arm::{ContinuousJoint, Controller as OrbitController, JointOde};
use jointdf_orbit::{
    Flow, OdeFlow, Problem, Section, Settings, Stop, fundamental, next_crossing, shoot,
};
use jointdf_physics::robot::{JointModel, RobotParams};
use serde::Serialize;

use super::{Case, Simulation};

/// An exact periodic orbit of the continuous-time loop.
#[derive(Clone, Debug, Serialize)]
pub struct ExactOrbit {
    /// Which loop: "continuous".
    pub r#loop: &'static str,
    /// Why the search stopped (`converged` when an orbit was found).
    pub stop: String,
    pub period: f64,
    /// rad/s.
    pub frequency: f64,
    /// The fundamental of `e = -q` (the DF's `a`) [rad], and the mean of `e`.
    pub amplitude: f64,
    pub offset: f64,
    /// The largest modulus of the nontrivial Floquet multipliers.
    pub max_multiplier: f64,
    pub stable: bool,
    pub iterations: usize,
}

/// The exact-orbit stage for one case: an orbit when the co-simulation ends oscillating
/// and the continuous loop covers the case, else the reason (`None, None` for a case that
/// does not oscillate).
pub fn for_case(case: &Case, sim: &Simulation) -> (Option<ExactOrbit>, Option<String>) {
    if !matches!(
        sim.regime,
        Class::LimitCycle | Class::Drifting | Class::Irregular
    ) {
        return (None, None);
    }
    let found = case.robot_params().and_then(|p| {
        let ctrl = case.controller.df()?;
        let period = if sim.frequency.is_finite() && sim.frequency > 0.0 {
            std::f64::consts::TAU / sim.frequency
        } else {
            f64::NAN
        };
        continuous_orbit(&p, case.joint - 1, &ctrl, sim.last_state, period)
    });
    match found {
        Ok(o) => (Some(o), None),
        Err(e) => (None, Some(e)),
    }
}

/// The continuous-time orbit near the co-simulation's end, or why there is none.
///
/// `params`: the arm as the FMU has it; `joint` 0 or 1 (decoupled); `seed`: the
/// co-simulation's last `[q, dq, qm, dqm]` of that joint; `period`: the co-simulated
/// period [s], the first guess of the return time.
pub fn continuous_orbit(
    params: &RobotParams,
    joint: usize,
    controller: &ControllerDf,
    seed: [f64; 4],
    period: f64,
) -> Result<ExactOrbit, String> {
    if !params.decoupled {
        return Err("coupled arm: no continuous-loop orbit (decoupled joints only)".into());
    }
    if params.joints[joint].model != JointModel::Flexible {
        return Err(format!(
            "{:?} joint: the continuous loop covers rigid and flexible joints only",
            params.joints[joint].model
        ));
    }
    if !(period.is_finite() && period > 0.0) {
        return Err("no simulated period to seed the return time".into());
    }
    let ctrl = match controller {
        ControllerDf::Vsc(v) => OrbitController::Vsc(v.clone()),
        ControllerDf::Pid(_) => {
            return Err("PID: its integral state is not in the co-simulation's outputs".into());
        }
        _ => return Err("not a VSC or PID loop".into()),
    };
    let cj = ContinuousJoint::of(params, joint, ctrl).map_err(|e| e.0)?;
    let flow = OdeFlow::new(JointOde::<4>(cj), true);
    let [q, dq, qm, dqm] = seed;
    let mut x = vec![q, dq, qm - q, dqm];
    // Settle on the continuous loop's own cycle (the sampled loop's is close), then sample
    // one more stretch for the mean of q, where the section is put.
    let dt = period / 20.0;
    let settle = (20.0 * period).max(0.5);
    let mut t = 0.0;
    while t < settle {
        x = flow.advance(&x, t, dt).map_err(|e| e.0)?;
        t += dt;
    }
    let mut sum = 0.0;
    let n = 200;
    for _ in 0..n {
        x = flow.advance(&x, t, period / 20.0).map_err(|e| e.0)?;
        t += period / 20.0;
        sum += x[0];
    }
    let mean = sum / f64::from(n);
    let section = Section::coordinate(4, 0, mean, 1);
    let Some((start, _)) =
        next_crossing(&flow, &x, t, &section, 0.0, 4.0 * period, 0.05 * period).map_err(|e| e.0)?
    else {
        return Err("the continuous loop does not cross the mean of q: no oscillation".into());
    };
    let orbit = shoot(
        &flow,
        &Problem::Return {
            section,
            min_time: 0.1 * period,
            max_time: 3.0 * period,
            probe: 0.05 * period,
        },
        &start,
        &Settings {
            fd_rel: 1e-7,
            ..Settings::default()
        },
    );
    let stop = format!("{:?}", orbit.stop).to_lowercase();
    if orbit.stop != Stop::Converged {
        return Err(format!(
            "shooting stopped: {stop} after {} iterations",
            orbit.iterations
        ));
    }
    let m = orbit
        .multipliers
        .as_ref()
        .ok_or("no Floquet multipliers for the orbit")?;
    let fu = fundamental(&flow, &orbit.x0, 0.0, orbit.period, 0, 512).map_err(|e| e.0)?;
    Ok(ExactOrbit {
        r#loop: "continuous",
        stop,
        period: orbit.period,
        frequency: std::f64::consts::TAU / orbit.period,
        amplitude: fu.amplitude,
        // e = reference (0) - q
        offset: -fu.mean,
        max_multiplier: m.max_modulus,
        stable: m.stable,
        iterations: orbit.iterations,
    })
}
