//! The settled judgement (`jointdf::classify::run_settled`) on the study's cases whose
//! window-bound labels did not hold for their motion: each run continued, the FMUs going
//! on from where they stopped, until two successive windows agree. Each case is rebuilt
//! as `study::cases` and `Case::scenario` build it (the joint under test's model and its
//! parameter, `q_j_0 = 0.3`, the coupling on Robot2R, everything else the FMU's start
//! values; the other joint rigid under the FOM-VSC, or the default PID for a PID case;
//! references 0; 1 ms steps; the study's stop time, 40 s, 160 s for the PID cases, the
//! first look; the study's cap, 3000 s).

use std::collections::BTreeMap;

use jointdf::classify::{SettleSettings, SettledClass, SettledRun, run_settled, same_attractor};
use jointdf::harness::{Fmus, Joint, RunOptions, Scenario, Value};
use jointdf_orbit::stick_slip::StickSlipLoop;
use jointdf_orbit::stick_slip_orbit::{StickSlipSettings, predict};
use jointdf_physics::controllers::PidParams;
use jointdf_physics::robot::RobotParams;

mod common;
use common::fmu_dir;

const CAP: f64 = 3000.0;

fn vsc(order: i32) -> Joint {
    Joint::vsc(order)
        .with("K", 10.0)
        .with("tau_max", 10.0)
        .with("c", 2.5)
        .with("xi", 2.5)
        .with("omega_n", 10.0)
}

fn pid(p: &PidParams) -> Joint {
    Joint::pid()
        .with("Kp", p.kp)
        .with("Ki", p.ki)
        .with("Kd", p.kd)
        .with("tau_max", p.tau_max)
}

fn settle(
    name: &str,
    j: usize,
    robot: Vec<(String, Value)>,
    under: Joint,
    other: Joint,
    stop: f64,
) -> SettledRun {
    let dir = fmu_dir();
    let mut robot: BTreeMap<String, Value> = robot.into_iter().collect();
    robot.entry(format!("q{j}_0")).or_insert(Value::Real(0.3));
    let joints = if j == 1 {
        [under, other]
    } else {
        [other, under]
    };
    let scenario = Scenario {
        description: Some(name.into()),
        fmu_dir: Some(dir.clone()),
        stop_time: stop,
        step: 1e-3,
        robot,
        joints,
        ..Scenario::default()
    };
    let fmus = Fmus::new(&dir);
    let t0 = std::time::Instant::now();
    let r = run_settled(
        &fmus,
        &scenario,
        &RunOptions::default(),
        j,
        &SettleSettings::for_stop(stop, CAP),
    );
    assert!(r.error.is_none(), "{name}: {:?}", r.error);
    let s = &r.settlement;
    println!(
        "{name}: {} (settled {}) after {:.0} s, window {:.1} s, {:.2} s wall\n  {}\n  last {:?}\n  earlier {:?}\n  stick-slip {:?} decay {:?} chatter {:?} held {:?}",
        s.class.as_str(),
        s.settled,
        s.simulated,
        s.window,
        t0.elapsed().as_secs_f64(),
        s.why,
        s.last,
        s.earlier,
        s.stick_slip,
        s.decay_rate,
        s.chatter,
        s.reference_held
    );
    r
}

fn backlash(j: usize, eps: f64, order: i32, decoupled: bool) -> SettledRun {
    let c = if decoupled { "decoupled" } else { "coupled" };
    let o = if order == 1 { "fom" } else { "som" };
    settle(
        &format!("j{j}-backlash-eps{eps}-{o}-vsc-{c}"),
        j,
        vec![
            (format!("model{j}"), Value::Integer(2)),
            (format!("eps{j}"), Value::Real(eps)),
            ("decoupled".into(), Value::Boolean(decoupled)),
        ],
        vsc(order),
        vsc(1),
        40.0,
    )
}

fn friction_pid(fs: f64, p: PidParams, decoupled: bool) -> SettledRun {
    let c = if decoupled { "decoupled" } else { "coupled" };
    settle(
        &format!("j2-friction-Fs{fs}-pid-{}-{}-{}-{c}", p.kp, p.ki, p.kd),
        2,
        vec![
            ("model2".into(), Value::Integer(1)),
            ("Fs2".into(), Value::Real(fs)),
            ("decoupled".into(), Value::Boolean(decoupled)),
        ],
        pid(&p),
        pid(&PidParams::default()),
        160.0,
    )
}

fn gains(kp: f64, ki: f64, kd: f64) -> PidParams {
    PidParams {
        kp,
        ki,
        kd,
        tau_max: 10.0,
    }
}

#[test]
fn fom_coupled_backlash_settles_on_a_limit_cycle() {
    for j in [2, 1] {
        let r = backlash(j, 0.8, 1, false);
        assert!(r.settlement.settled);
        assert_eq!(r.settlement.class, SettledClass::LimitCycle, "joint {j}");
    }
}

#[test]
fn som_backlash_cases_settle() {
    let r = backlash(1, 0.8, 2, false);
    assert!(r.settlement.settled);
    assert_eq!(r.settlement.class, SettledClass::LimitCycle);
    let r = backlash(2, 0.95, 2, true);
    assert!(r.settlement.settled);
    assert_eq!(r.settlement.class, SettledClass::Drifting);
    assert_eq!(r.settlement.turns_back, Some(false));
}

#[test]
fn eps1_backlash_is_a_bounded_chatter_that_lost_its_reference() {
    for order in [1, 2] {
        let r = backlash(2, 1.0, order, true);
        let s = &r.settlement;
        assert!(s.settled, "order {order}");
        assert_eq!(s.class, SettledClass::Bounded, "order {order}");
        assert_eq!(s.chatter, Some(true), "order {order}");
        assert_eq!(s.reference_held, Some(false), "order {order}");
    }
}

#[test]
fn stiction_hunting_settles_on_its_stick_slip_cycle() {
    for decoupled in [true, false] {
        let p = gains(50.0, 10.0, 20.0);
        let mut arm = RobotParams::default();
        arm.joints[1].fs = 8.0;
        let lp = if decoupled {
            StickSlipLoop::decoupled(&arm, 1, p.clone())
        } else {
            StickSlipLoop::coupled(&arm, 1, p.clone(), PidParams::default(), 0.0)
        };
        let pr = predict(&lp, &StickSlipSettings::default());
        let o = &pr.orbits[0];
        let r = friction_pid(8.0, p, decoupled);
        let s = &r.settlement;
        assert!(s.settled);
        assert_eq!(s.class, SettledClass::LimitCycle);
        assert!(s.last.timed_on_stops);
        let t = std::f64::consts::TAU / s.last.frequency;
        println!(
            "period {t} vs {}, amplitude {} vs {}",
            o.period, s.last.amplitude, o.amplitude
        );
        assert!(
            (t / o.period - 1.0).abs() < 5e-3,
            "period {t} vs {}",
            o.period
        );
        assert!(
            (s.last.amplitude / o.amplitude - 1.0).abs() < 5e-3,
            "amplitude {} vs {}",
            s.last.amplitude,
            o.amplitude
        );
    }
}

#[test]
fn pure_coulomb_pid_converges_by_shrinking_steps() {
    for decoupled in [true, false] {
        let r = friction_pid(5.0, gains(20.0, 20.0, 2.0), decoupled);
        let s = &r.settlement;
        assert!(s.settled);
        assert!(
            matches!(s.class, SettledClass::Converging | SettledClass::AtRest),
            "{s:?}"
        );
    }
}

/// The SOM rattle of the decoupled joint 2 at eps = 0.8: its mean wanders inside the
/// band the rattle model predicts, turning back (seen: -7.3e-4 rad/s at 220 s, +3.2e-4
/// at 600 s), where at eps = 0.95 it drifts one way through the band and beyond.
#[test]
fn som_rattle_mean_wanders_and_turns_back() {
    let r = backlash(2, 0.8, 2, true);
    let s = &r.settlement;
    assert!(s.settled);
    assert_eq!(s.class, SettledClass::Drifting);
    assert_eq!(s.turns_back, Some(true));
    assert!(s.last.mean.abs() < 0.1, "{}", s.last.mean);
}

/// Cases the study's 40 s window called converged while they still moved (tail
/// velocities up to 5e-4 rad/s): run on, they come to rest.
#[test]
fn slow_convergences_come_to_rest() {
    for (model, plant, order) in [(0, "rigid", 1), (1, "friction", 2), (3, "flexible", 1)] {
        let o = if order == 1 { "fom" } else { "som" };
        let r = settle(
            &format!("j2-{plant}-{o}-vsc-coupled"),
            2,
            vec![
                ("model2".into(), Value::Integer(model)),
                ("decoupled".into(), Value::Boolean(false)),
            ],
            vsc(order),
            vsc(1),
            40.0,
        );
        let s = &r.settlement;
        assert!(s.settled, "{plant}");
        assert_eq!(s.class, SettledClass::AtRest, "{plant}");
        assert!(s.simulated > 40.0, "{plant}: {}", s.simulated);
        assert!(
            s.last.peak_velocity < 1e-3,
            "{plant}: {}",
            s.last.peak_velocity
        );
    }
}

/// The study's second start (0.02 rad off the reference): these loops were reported with
/// more than one attractor from their window-bound labels; both starts settle on the
/// same one.
#[test]
fn both_starts_settle_on_the_same_attractor() {
    for (j, eps, order, decoupled) in [
        (2, 0.8, 1, false),
        (1, 0.8, 1, false),
        (1, 0.8, 2, false),
        (2, 0.95, 2, true),
    ] {
        let first = backlash(j, eps, order, decoupled);
        let c = if decoupled { "decoupled" } else { "coupled" };
        let second = settle(
            &format!("j{j}-backlash-eps{eps}-order{order}-{c} from 0.02 rad"),
            j,
            vec![
                (format!("model{j}"), Value::Integer(2)),
                (format!("eps{j}"), Value::Real(eps)),
                ("decoupled".into(), Value::Boolean(decoupled)),
                (format!("q{j}_0"), Value::Real(0.02)),
            ],
            vsc(order),
            vsc(1),
            40.0,
        );
        assert!(
            same_attractor(&first.settlement, &second.settlement),
            "j{j} eps {eps} order {order} {c}"
        );
    }
}
