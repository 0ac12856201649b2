//! Stage 3 of the study: the co-simulation of each case with the real FMUs, and the
//! classification of its whole state.

use jointdf::classify::{self, Class};
use jointdf::harness::{self, Fmus, RunOptions};
use serde::Serialize;

use super::cases::Case;

/// The simulated behaviour of the joint under test, from the whole state of both joints
/// ([`classify::classify_run`]).
#[derive(Clone, Debug, Serialize)]
pub struct Simulation {
    /// INTERFACE.md's class: "converged", "limit_cycle", "diverging" or "irregular" (a
    /// drifting or unresolved oscillation is "irregular" here; `regime` says which).
    #[serde(serialize_with = "interface_class")]
    pub class: Class,
    /// The classifier's own class: the four above, "drifting" (a sustained oscillation
    /// whose mean drifts, at `drift_rate`) or "unresolved" (faster than the samples
    /// resolve: `frequency` is then null).
    pub regime: Class,
    /// Fundamental of the detrended error [rad].
    pub amplitude: f64,
    /// [rad/s]; null when not resolved.
    pub frequency: f64,
    pub frequency_resolved: bool,
    /// The static error [rad] where the joint comes to rest; null otherwise.
    pub offset: f64,
    pub period_spread: f64,
    /// Drift of the mean of the error [rad/s].
    pub drift_rate: f64,
    /// Why: the deciding rule with its numbers, and the measurements.
    pub reason: String,
    pub evidence: classify::Evidence,
    /// Backlash impacts of the joint under test over the run.
    pub impacts: i32,
    /// `(e, e')` at every communication point, for the phase-plane figures.
    #[serde(skip)]
    pub phase: Vec<(f64, f64)>,
    /// The joint's last `[q, dq, qm, dqm]`: the seed of the exact-orbit search.
    #[serde(skip)]
    pub last_state: [f64; 4],
    /// Both joints' last `[q, dq, qm, dqm]` (joint 1 first): the seed of the coupled
    /// arm's and the sampled loop's orbits.
    #[serde(skip)]
    pub last_arm: [[f64; 4]; 2],
}

fn interface_class<S: serde::Serializer>(c: &Class, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.interface().as_str())
}

pub(super) fn simulate(fmus: &Fmus, case: &Case) -> Result<Simulation, String> {
    let scenario = case.scenario(fmus.dir());
    let run =
        harness::run_with(fmus, &scenario, &RunOptions::default()).map_err(|e| e.to_string())?;
    let s = &run.joints[case.joint - 1];
    let v = classify::classify_run(&run, case.joint, &classify::StateSettings::default());
    Ok(Simulation {
        class: v.class.interface(),
        regime: v.class,
        amplitude: v.amplitude,
        frequency: v.frequency,
        frequency_resolved: v.frequency_resolved,
        offset: v.offset,
        period_spread: v.period_spread,
        drift_rate: v.drift_rate,
        reason: v.reason,
        evidence: v.evidence,
        impacts: s.impacts.last().copied().unwrap_or(0),
        phase: s.e.iter().zip(&s.de).map(|(&e, &de)| (e, de)).collect(),
        last_state: last(s),
        last_arm: [last(&run.joints[0]), last(&run.joints[1])],
    })
}

fn last(s: &harness::JointSeries) -> [f64; 4] {
    [&s.q, &s.dq, &s.qm, &s.dqm].map(|v| v.last().copied().unwrap_or(0.0))
}
