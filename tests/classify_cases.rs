//! The whole-state classifier on the study's cases whose `e`-only labels were false
//! (`jointdf study`, full mode: 40 s at 1 ms). Each case is rebuilt as `study::cases`
//! and `Case::scenario` build it: the joint under test with the backlash model, its
//! `eps`, `q_j_0 = 0.3` and the coupling set on Robot2R (everything else the FMU's start
//! values), its VSC with the default gains, the other joint rigid under the first-order
//! VSC; both references 0. Through the harness and the built FMUs.

use std::collections::BTreeMap;

use jointdf::classify::{Class, StateSettings, Verdict, classify_run};
use jointdf::harness::{self, Fmus, Joint, RunOptions, RunResult, Scenario, Value};

mod common;
use common::fmu_dir;

/// A backlash case of the study: joint `j`, restitution `eps`, VSC `order`.
fn case(j: usize, eps: f64, order: i32, decoupled: bool) -> (RunResult, Verdict) {
    let dir = fmu_dir();
    let robot: BTreeMap<String, Value> = [
        (format!("model{j}"), Value::Integer(2)),
        (format!("eps{j}"), Value::Real(eps)),
        (format!("q{j}_0"), Value::Real(0.3)),
        ("decoupled".to_owned(), Value::Boolean(decoupled)),
    ]
    .into_iter()
    .collect();
    let vsc = |order: i32| {
        Joint::vsc(order)
            .with("K", 10.0)
            .with("tau_max", 10.0)
            .with("c", 2.5)
            .with("xi", 2.5)
            .with("omega_n", 10.0)
    };
    let joints = if j == 1 {
        [vsc(order), vsc(1)]
    } else {
        [vsc(1), vsc(order)]
    };
    let scenario = Scenario {
        description: Some(format!(
            "j{j} eps {eps} order {order} decoupled {decoupled}"
        )),
        fmu_dir: Some(dir.clone()),
        stop_time: 40.0,
        step: 1e-3,
        robot,
        joints,
        ..Scenario::default()
    };
    let fmus = Fmus::new(&dir);
    let run = harness::run_with(&fmus, &scenario, &RunOptions::default()).expect("run");
    let v = classify_run(&run, j, &StateSettings::default());
    println!(
        "{}: {:?} ({}), amplitude {:.4e} rad, frequency {:.3} rad/s, offset {:.4e}, drift {:.3e} rad/s\n  {:?}",
        scenario.description.as_deref().unwrap_or(""),
        v.class,
        v.reason,
        v.amplitude,
        v.frequency,
        v.offset,
        v.drift_rate,
        v.evidence
    );
    (run, v)
}

#[test]
fn j2_backlash_eps1_som_decoupled_is_not_converged_its_energy_grows() {
    let (run, v) = case(2, 1.0, 2, true);
    assert!(
        matches!(v.class, Class::Diverging | Class::Drifting),
        "{v:?}"
    );
    let ev = &v.evidence;
    // The rattle of link and motor at ~10 rad/s, hundreds of impacts per second, the
    // energy growing, the mean of e creeping.
    // Seen: 0.75 J at 1 s, ~349 J at 40 s and still rising: each quarter of the window
    // above the one before, to levels the run never had.
    let e_1s = run.energy[1000];
    let e_end = run.energy[run.energy.len() - 1];
    println!("energy {e_1s} J at 1 s, {e_end} J at 40 s");
    assert!(e_end > 100.0 * e_1s, "{e_1s} -> {e_end}");
    assert!(ev.energy_end > 1.1 * ev.energy_start, "{ev:?}");
    assert!(ev.energy_end > ev.energy_before, "{ev:?}");
    assert!(ev.energy_slope > 0.0, "{ev:?}");
    assert!(ev.velocity_rms[1] > 1.0, "{ev:?}");
    assert!(ev.impact_rate > 100.0, "{ev:?}");
    assert!(ev.drift_rate.abs() > 1e-3, "{ev:?}");
    assert!(v.offset.is_nan(), "no offset: not at rest");
}

#[test]
fn eps08_som_coupled_rattles_are_limit_cycles() {
    for (j, w) in [(2, 61.6), (1, 67.0)] {
        let (_, v) = case(j, 0.8, 2, false);
        assert_eq!(v.class, Class::LimitCycle, "joint {j}: {v:?}");
        assert!(
            (v.frequency - w).abs() / w < 0.03,
            "joint {j}: {} rad/s",
            v.frequency
        );
        assert!(v.evidence.impact_rate > 5.0, "joint {j}: {:?}", v.evidence);
        assert!(v.offset.is_nan());
    }
}

#[test]
fn j1_backlash_eps08_fom_coupled_is_irregular() {
    let (_, v) = case(1, 0.8, 1, false);
    assert_eq!(v.class, Class::Irregular, "{v:?}");
    assert!(!v.evidence.at_rest);
    assert!(v.evidence.period_spread > 0.05, "{:?}", v.evidence);
}

#[test]
fn a_backlash_som_joint_at_rest_counts_no_impacts_and_converges() {
    // Seen: impacts2 climbing by 500-1000 per second at rest (a resting contact
    // touching again at rounding level).
    for eps in [0.0, 0.2] {
        let (run, v) = case(2, eps, 2, true);
        let imp = &run.joints[1].impacts;
        let n = imp.len();
        assert_eq!(
            imp[n - 1],
            imp[n / 2],
            "eps {eps}: impacts in the second half"
        );
        assert_eq!(v.class, Class::Converged, "eps {eps}: {v:?}");
        assert!(v.evidence.at_rest, "eps {eps}: {:?}", v.evidence);
    }
}
