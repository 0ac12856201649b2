//! The study's judgement stage: a case's prediction against its co-simulation (classes,
//! the matched cycle's frequency and amplitude errors, and why the DF misses where it
//! does).

use jointdf::classify::Class;
use jointdf_df::Prediction;

use super::{Agreement, Case, Simulation};

/// The decoupled prediction of a case against its co-simulation.
pub(super) fn compare(case: &Case, prediction: &[Prediction], sim: &Simulation) -> Agreement {
    agreement(prediction, sim, !case.decoupled)
}

/// A coupled case's coupled prediction against its co-simulation.
pub(super) fn compare_coupled(prediction: &[Prediction], sim: &Simulation) -> Agreement {
    agreement(prediction, sim, false)
}

/// `inertia_mismatch`: the prediction's plant uses the decoupled diagonal inertia on a
/// coupled arm (a cause to name when the frequency misses).
fn agreement(prediction: &[Prediction], sim: &Simulation, inertia_mismatch: bool) -> Agreement {
    let stable: Vec<(usize, &Prediction)> = prediction
        .iter()
        .enumerate()
        .filter(|(_, p)| p.stable)
        .collect();
    let predicted_class = if stable.is_empty() {
        "converged"
    } else {
        "limit_cycle"
    };
    let class_agrees = predicted_class == sim.class.as_str();
    let mut a = Agreement {
        predicted_class,
        class_agrees,
        frequency_error: None,
        amplitude_error: None,
        matched: None,
        note: None,
    };
    if sim.class == Class::LimitCycle
        && let Some((i, p)) = stable.iter().min_by(|x, y| {
            let d = |p: &Prediction| (p.frequency / sim.frequency).ln().abs();
            d(x.1).total_cmp(&d(y.1))
        })
    {
        let fe = (sim.frequency - p.frequency) / p.frequency;
        let ae = (sim.amplitude - p.amplitude) / p.amplitude;
        a.frequency_error = Some(fe);
        a.amplitude_error = Some(ae);
        a.matched = Some(*i);
        if fe.abs() > 0.1 {
            let mut why = Vec::new();
            if inertia_mismatch {
                why.push("coupled arm: the DF uses the decoupled diagonal inertia".to_owned());
            }
            if p.distortion > 0.1 {
                why.push(format!(
                    "harmonic distortion {:.0} % (the DF keeps the fundamental only)",
                    100.0 * p.distortion
                ));
            }
            if !p.plant_periodic {
                why.push(
                    "the forced backlash response is not periodic: its DF is a long-window average"
                        .into(),
                );
            }
            if sim.period_spread > 0.01 {
                why.push(format!(
                    "the simulated oscillation is not strictly periodic (period spread {:.1} %)",
                    100.0 * sim.period_spread
                ));
            }
            if why.is_empty() {
                why.push("no single cause found: the quasi-linear approximation of this loop is poor here".into());
            }
            a.note = Some(why.join("; "));
        }
    }
    a
}
