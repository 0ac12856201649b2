//! The deterministic tests of tests/proptest_me_sequences.rs: the integrator move reaching
//! events, and what the random sequences found (a regression test, a known issue).

use super::harness::Harness;
use super::*;

/// The integrator move is what takes the random sequences through events: on the
/// backlash arm under a constant torque it reaches impacts (the state events the
/// indicators announce, handled by the event iteration), checked like every other call.
#[test]
fn the_integrator_move_reaches_backlash_impacts() {
    let mut h = Harness::<Robot2R>::new("impacts");
    let start = Pick { sel: 0, raw: 0.0 };
    let scenario = Pick { sel: 0, raw: 0.5 }; // both joints backlash, tau1 = 5
    let mut ops = vec![Op::Scenario(scenario), Op::Setup(start), Op::EnterInit];
    ops.extend([Op::ExitInit, Op::EnterContinuousTimeMode]);
    let h_pick = Pick { sel: 2, raw: 0.0 }; // h = 5e-3
    ops.extend((0..80).map(|_| Op::Integrate {
        steps: 5,
        h: h_pick,
    }));
    for op in &ops {
        h.apply(op).unwrap_or_else(|e| panic!("{op:?}: {e}"));
    }
    let impacts = h.impacts();
    assert!(h.events >= 2, "{} event iterations", h.events);
    assert!(impacts > 0, "no impact in 2 s: {impacts}");
}

/// Found by the sequences above: fmi2SetInteger, fmi2SetBoolean and fmi2SetString are not
/// callable in continuous-time mode (FMI 2.0 sec. 3.2.3: only fmi2SetReal, for continuous
/// inputs), but an empty call (nvr = 0) returned fmi2OK there: the state was checked
/// against the phases of fmi2SetReal. (A non-empty one was refused, by the variable.)
#[test]
fn regression_set_integer_boolean_string_are_refused_in_continuous_time_mode() {
    let mut h = Harness::<PidFmu>::new("regression");
    for op in [Op::EnterInit, Op::ExitInit] {
        h.apply(&op).unwrap();
    }
    for which in 0..3 {
        h.apply(&Op::SetEmpty(which)).unwrap(); // legal in event mode
    }
    h.apply(&Op::EnterContinuousTimeMode).unwrap();
    for which in 0..3 {
        h.apply(&Op::SetEmpty(which))
            .unwrap_or_else(|e| panic!("SetEmpty({which}): {e}"));
    }
}

/// Found by the sequences above: after fmi2SetContinuousStates(x1) and back to
/// fmi2SetContinuousStates(x0) at the same time, fmi2GetDerivatives differed from what it
/// gave at x0 before, in the last bits (der(dqrel1) of a flexible joint 1: 1 ulp). The ME
/// state carries the motor velocity relative to the link (`dqrel`), the arm the absolute
/// one, `dq + dqrel`, which rounds; the arm now keeps that sum in the form setting the
/// states leaves it (jointdf-physics `set_me_state`, the event update), so the derivatives
/// are a function of the states set. The random sequences ask for the bits too.
#[test]
fn regression_derivatives_after_going_back_within_a_step_are_bit_identical() {
    let mut h = Harness::<Robot2R>::new("going-back");
    let p = |sel, raw| Pick { sel, raw };
    // joint 1 flexible, joint 2 backlash, tau1 = 7, Euler steps, then a step gone back
    let mut ops = vec![
        Op::Scenario(p(16, 0.9986946425042194)),
        Op::Setup(p(0, 0.0)),
    ];
    ops.extend([Op::EnterInit, Op::ExitInit, Op::EnterContinuousTimeMode]);
    for (steps, sel) in [(10, 66), (3, 157), (7, 90), (7, 0), (3, 72)] {
        ops.push(Op::Integrate {
            steps,
            h: p(sel, 0.0),
        });
    }
    ops.push(Op::Integrate {
        steps: 2,
        h: p(106, 0.7242391359574899),
    });
    for op in &ops {
        h.apply(op).unwrap_or_else(|e| panic!("{op:?}: {e}"));
    }
}
