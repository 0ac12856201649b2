//! Model Exchange through the C ABI: a bouncing ball integrated by a small master (RK4,
//! state events located by bisection on the event indicator) against the closed form of
//! its bounce times; the misuse table of the Model Exchange calls.
#![allow(unsafe_code)]

mod abi_common;
mod me_common;

use abi_common::{ERROR, Fmu, OK, TestModel, assert_error};
use fmi_sys::fmi2 as sys;
use fmi2_export::abi;
use me_common::{Ball, ME};

/// Integrates the ball from t = 0 to `t_end` with RK4 steps of `dt` (exact for h'' = -g,
/// a polynomial solution), locating each zero of the event indicator by bisection to
/// 1e-13 s; returns the event times.
fn bounce_times(f: &Fmu<Ball>, t_end: f64, dt: f64) -> Vec<f64> {
    f.me_start();
    let (mut t, mut x) = (0.0, f.states(2));
    let mut z = f.indicators(1)[0];
    let mut events = Vec::new();
    while t < t_end {
        let x1 = f.rk4(t, &x, dt);
        f.set_states(&x1);
        let z1 = f.indicators(1)[0];
        let h = if z > 0.0 && z1 <= 0.0 {
            let (mut lo, mut hi) = (0.0, dt);
            while hi - lo > 1e-13 {
                let mid = 0.5 * (lo + hi);
                let xm = f.rk4(t, &x, mid);
                f.set_states(&xm);
                if f.indicators(1)[0] > 0.0 {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            hi
        } else {
            dt
        };
        let x_new = f.rk4(t, &x, h);
        t += h;
        f.set_time(t);
        f.set_states(&x_new);
        assert!(!f.completed_step());
        if h < dt {
            events.push(t);
            assert_eq!(unsafe { abi::enter_event_mode::<Ball>(f.c) }, OK);
            f.event_iteration();
            assert_eq!(unsafe { abi::enter_continuous_time_mode::<Ball>(f.c) }, OK);
        }
        x = f.states(2);
        z = f.indicators(1)[0];
    }
    events
}

#[test]
fn bouncing_ball_bounces_at_the_closed_form_times() {
    let f = Fmu::<Ball>::me("ball");
    let (g, e, h0) = (9.81_f64, 0.7_f64, 1.0_f64);
    let events = bounce_times(&f, 2.5, 0.01);
    // t1 = sqrt(2 h0 / g); each bounce k >= 1 leaves at e^k v1 and flies 2 e^k v1 / g.
    let t1 = (2.0 * h0 / g).sqrt();
    let v1 = g * t1;
    let mut expected = vec![t1];
    while expected.len() < events.len().max(4) {
        let k = expected.len() as i32;
        expected.push(expected[expected.len() - 1] + 2.0 * e.powi(k) * v1 / g);
    }
    assert!(events.len() >= 4, "{events:?}");
    for (k, (t, te)) in events.iter().zip(&expected).enumerate() {
        assert!((t - te).abs() < 1e-9, "bounce {k}: {t} vs {te}");
    }
    let mut n = 0;
    assert_eq!(unsafe { abi::get_integer::<Ball>(f.c, &6, 1, &mut n) }, OK);
    assert_eq!(n as usize, events.len());
}

#[test]
fn the_states_are_the_variables_and_the_description_declares_them() {
    let f = Fmu::<Ball>::me("ball-vars");
    f.me_start();
    f.set_states(&[0.5, -1.5]);
    assert_eq!(f.get_real(0), Ok(0.5));
    assert_eq!(f.get_real(2), Ok(-1.5));
    assert_eq!(f.derivatives(2), vec![-1.5, -9.81]);
    let xml = fmi2_export::description::model_description::<Ball>();
    for needle in [
        r#"<ModelExchange modelIdentifier="Ball""#,
        r#"completedIntegratorStepNotNeeded="false""#,
        r#"numberOfEventIndicators="1""#,
        r#"<Real derivative="1" unit="m/s"/>"#,
        r#"<Real derivative="3" unit="m/s2"/>"#,
        "<Derivatives>\n      <Unknown index=\"2\" dependencies=\"3\"/>\n      <Unknown index=\"4\" dependencies=\"\"/>",
        // An output that is a state depends on that state (a Model Exchange known); the
        // event counter on nothing continuous.
        "<Outputs>\n      <Unknown index=\"1\" dependencies=\"1\"/>\n      <Unknown index=\"3\" dependencies=\"3\"/>\n      <Unknown index=\"7\" dependencies=\"\"/>",
        // In initialization the states are calculated: unknowns, not knowns.
        "<InitialUnknowns>\n      <Unknown index=\"1\" dependencies=\"5 6\"/>\n      <Unknown index=\"2\" dependencies=\"5 6\"/>",
    ] {
        assert!(xml.contains(needle), "{needle} not in\n{xml}");
    }
    // The order of the schema: Outputs, Derivatives, InitialUnknowns; ModelExchange first.
    let at = |s: &str| xml.find(s).unwrap();
    assert!(at("<Outputs>") < at("<Derivatives>") && at("<Derivatives>") < at("<InitialUnknowns>"));
    assert!(at("<ModelExchange") < at("<CoSimulation"));
}

type Act = fn(&Fmu<Ball>) -> u32;
type Case = (&'static str, Act, &'static str);
type Setup = (&'static str, &'static [Case], fn(&Fmu<Ball>));

/// setupExperiment (stop time 10) and initialization mode.
fn to_initialization_mode(f: &Fmu<Ball>) {
    unsafe { assert_eq!(abi::setup_experiment::<Ball>(f.c, 0, 0.0, 0.0, 1, 10.0), OK) };
    unsafe { assert_eq!(abi::enter_initialization_mode::<Ball>(f.c), OK) };
}

fn to_event_mode(f: &Fmu<Ball>) {
    to_initialization_mode(f);
    unsafe { assert_eq!(abi::exit_initialization_mode::<Ball>(f.c), OK) };
}

const NAN: f64 = f64::NAN;

/// Calls refused in every phase where they come out of sequence, and on the other
/// interface: fmi2Error, the message, nothing changed (the serialized state, which holds
/// the phase, the time and the model, and every Real), no panic.
#[test]
fn misuse_table() {
    const INSTANTIATED: &[Case] = &[
        (
            "enter event mode",
            |f| unsafe { abi::enter_event_mode::<Ball>(f.c) },
            "fmi2EnterEventMode is not allowed in state Instantiated",
        ),
        (
            "new discrete states",
            |f| unsafe { abi::new_discrete_states::<Ball>(f.c, &mut Default::default()) },
            "not allowed in state Instantiated",
        ),
        (
            "enter continuous time",
            |f| unsafe { abi::enter_continuous_time_mode::<Ball>(f.c) },
            "not allowed",
        ),
        (
            "completed step",
            |f| unsafe { abi::completed_integrator_step::<Ball>(f.c, 1, &mut 0, &mut 0) },
            "not allowed",
        ),
        (
            "set time",
            |f| unsafe { abi::set_time::<Ball>(f.c, 0.0) },
            "fmi2SetTime is not allowed",
        ),
        (
            "set states",
            |f| unsafe { abi::set_continuous_states::<Ball>(f.c, [1.0, 0.0].as_ptr(), 2) },
            "not allowed",
        ),
        (
            "derivatives",
            |f| unsafe { abi::get_derivatives::<Ball>(f.c, [0.0; 2].as_mut_ptr(), 2) },
            "not allowed",
        ),
        (
            "indicators",
            |f| unsafe { abi::get_event_indicators::<Ball>(f.c, [0.0].as_mut_ptr(), 1) },
            "not allowed",
        ),
        (
            "states",
            |f| unsafe { abi::get_continuous_states::<Ball>(f.c, [0.0; 2].as_mut_ptr(), 2) },
            "not allowed",
        ),
    ];
    const INIT: &[Case] = &[
        (
            "derivatives in init",
            |f| unsafe { abi::get_derivatives::<Ball>(f.c, [0.0; 2].as_mut_ptr(), 2) },
            "not allowed in state InitializationMode",
        ),
        (
            "set states in init",
            |f| unsafe { abi::set_continuous_states::<Ball>(f.c, [1.0, 0.0].as_ptr(), 2) },
            "not allowed",
        ),
        (
            "set time in init",
            |f| unsafe { abi::set_time::<Ball>(f.c, 0.0) },
            "not allowed",
        ),
        (
            "indicators, wrong size",
            |f| unsafe { abi::get_event_indicators::<Ball>(f.c, [0.0; 3].as_mut_ptr(), 3) },
            "has 3 elements, this FMU has 1",
        ),
    ];
    const EVENT: &[Case] = &[
        (
            "set states in event mode",
            |f| unsafe { abi::set_continuous_states::<Ball>(f.c, [1.0, 0.0].as_ptr(), 2) },
            "not allowed in state EventMode",
        ),
        (
            "completed step in event mode",
            |f| unsafe { abi::completed_integrator_step::<Ball>(f.c, 1, &mut 0, &mut 0) },
            "not allowed",
        ),
        (
            "derivatives, wrong size",
            |f| unsafe { abi::get_derivatives::<Ball>(f.c, [0.0].as_mut_ptr(), 1) },
            "has 1 elements, this FMU has 2",
        ),
        (
            "states, wrong size",
            |f| unsafe { abi::get_continuous_states::<Ball>(f.c, [0.0; 3].as_mut_ptr(), 3) },
            "has 3 elements",
        ),
        (
            "nominals, wrong size",
            |f| unsafe {
                abi::get_nominals_of_continuous_states::<Ball>(f.c, [0.0].as_mut_ptr(), 1)
            },
            "has 1 elements",
        ),
        (
            "NaN time",
            |f| unsafe { abi::set_time::<Ball>(f.c, NAN) },
            "must be finite",
        ),
        (
            "null event info",
            |f| unsafe { abi::new_discrete_states::<Ball>(f.c, std::ptr::null_mut()) },
            "fmi2eventInfo is NULL",
        ),
        (
            "null derivatives",
            |f| unsafe { abi::get_derivatives::<Ball>(f.c, std::ptr::null_mut(), 2) },
            "derivatives is NULL",
        ),
        (
            "doStep on ME",
            |f| unsafe { abi::do_step::<Ball>(f.c, 0.0, 0.1, 1) },
            "fmi2DoStep is a Co-Simulation function: this instance was instantiated for Model Exchange",
        ),
        (
            "real status on ME",
            |f| unsafe { abi::get_real_status::<Ball>(f.c, 2, &mut 0.0) },
            "is a Co-Simulation function",
        ),
        (
            "cancel step on ME",
            |f| unsafe { abi::cancel_step::<Ball>(f.c) },
            "is a Co-Simulation function",
        ),
        (
            "input derivatives on ME",
            |f| unsafe { abi::set_real_input_derivatives::<Ball>(f.c, &0, 1, &1, &0.0) },
            "is a Co-Simulation function",
        ),
        (
            "fixed parameter after init",
            |f| f.set_real(4, 1.0),
            "fixed parameter",
        ),
        (
            "directional derivative not provided",
            |f| unsafe {
                abi::get_directional_derivative::<Ball>(f.c, &1, 1, &0, 1, &1.0, &mut 0.0)
            },
            "providesDirectionalDerivative is false",
        ),
    ];
    const CONTINUOUS: &[Case] = &[
        (
            "new discrete states in CT",
            |f| unsafe { abi::new_discrete_states::<Ball>(f.c, &mut Default::default()) },
            "not allowed in state ContinuousTimeMode",
        ),
        (
            "enter CT in CT",
            |f| unsafe { abi::enter_continuous_time_mode::<Ball>(f.c) },
            "not allowed",
        ),
        (
            "NaN state",
            |f| unsafe { abi::set_continuous_states::<Ball>(f.c, [NAN, 0.0].as_ptr(), 2) },
            "x[0] = NaN rejected",
        ),
        (
            "infinite state",
            |f| unsafe {
                abi::set_continuous_states::<Ball>(f.c, [0.0, f64::INFINITY].as_ptr(), 2)
            },
            "x[1] = inf rejected",
        ),
        (
            "too few states",
            |f| unsafe { abi::set_continuous_states::<Ball>(f.c, [0.0].as_ptr(), 1) },
            "has 1 elements, this FMU has 2",
        ),
        (
            "null states",
            |f| unsafe { abi::set_continuous_states::<Ball>(f.c, std::ptr::null(), 2) },
            "x is NULL",
        ),
        (
            "time backwards",
            |f| unsafe { abi::set_time::<Ball>(f.c, 0.05) },
            "not before 0.1",
        ),
        (
            "infinite time",
            |f| unsafe { abi::set_time::<Ball>(f.c, f64::INFINITY) },
            "must be finite",
        ),
        (
            "tunable parameter in CT",
            |f| f.set_real(5, 0.5),
            "in continuous-time mode it cannot be set",
        ),
        (
            "null enterEventMode",
            |f| unsafe {
                abi::completed_integrator_step::<Ball>(f.c, 1, std::ptr::null_mut(), &mut 0)
            },
            "is NULL",
        ),
        (
            "doStep in CT",
            |f| unsafe { abi::do_step::<Ball>(f.c, 0.1, 0.1, 1) },
            "is a Co-Simulation function",
        ),
    ];
    const TERMINATED: &[Case] = &[
        (
            "set time after terminate",
            |f| unsafe { abi::set_time::<Ball>(f.c, 1.0) },
            "not allowed in state Terminated",
        ),
        (
            "event mode after terminate",
            |f| unsafe { abi::enter_event_mode::<Ball>(f.c) },
            "not allowed",
        ),
    ];
    let setups: [Setup; 5] = [
        ("instantiated", INSTANTIATED, |_| {}),
        ("init", INIT, to_initialization_mode),
        ("event", EVENT, to_event_mode),
        ("continuous", CONTINUOUS, |f| {
            to_event_mode(f);
            f.event_iteration();
            unsafe { assert_eq!(abi::enter_continuous_time_mode::<Ball>(f.c), OK) };
            f.set_time(0.1);
            f.set_states(&[0.9, -1.0]);
            assert!(!f.completed_step());
        }),
        ("terminated", TERMINATED, |f| {
            f.me_start();
            unsafe { assert_eq!(abi::terminate::<Ball>(f.c), OK) };
        }),
    ];
    for (phase, cases, setup) in setups {
        for (i, (case, act, needle)) in cases.iter().enumerate() {
            let f = Fmu::<Ball>::me(&format!("me-{phase}-{i}"));
            setup(&f);
            let (state, reals) = (f.state_bytes(), f.all_reals());
            assert_error(&f, act(&f), needle);
            assert_eq!(f.state_bytes(), state, "{phase}/{case}: the state changed");
            assert_eq!(f.all_reals(), reals, "{phase}/{case}: a variable changed");
        }
    }
}

#[test]
fn model_exchange_calls_on_a_co_simulation_instance_are_errors() {
    let cases: &[(&str, Act)] = &[
        ("fmi2EnterEventMode", |f| unsafe {
            abi::enter_event_mode::<Ball>(f.c)
        }),
        ("fmi2NewDiscreteStates", |f| unsafe {
            abi::new_discrete_states::<Ball>(f.c, &mut Default::default())
        }),
        ("fmi2EnterContinuousTimeMode", |f| unsafe {
            abi::enter_continuous_time_mode::<Ball>(f.c)
        }),
        ("fmi2CompletedIntegratorStep", |f| unsafe {
            abi::completed_integrator_step::<Ball>(f.c, 1, &mut 0, &mut 0)
        }),
        ("fmi2SetTime", |f| unsafe {
            abi::set_time::<Ball>(f.c, 0.0)
        }),
        ("fmi2SetContinuousStates", |f| unsafe {
            abi::set_continuous_states::<Ball>(f.c, [1.0, 0.0].as_ptr(), 2)
        }),
        ("fmi2GetDerivatives", |f| unsafe {
            abi::get_derivatives::<Ball>(f.c, [0.0; 2].as_mut_ptr(), 2)
        }),
        ("fmi2GetEventIndicators", |f| unsafe {
            abi::get_event_indicators::<Ball>(f.c, [0.0].as_mut_ptr(), 1)
        }),
        ("fmi2GetContinuousStates", |f| unsafe {
            abi::get_continuous_states::<Ball>(f.c, [0.0; 2].as_mut_ptr(), 2)
        }),
        ("fmi2GetNominalsOfContinuousStates", |f| unsafe {
            abi::get_nominals_of_continuous_states::<Ball>(f.c, [0.0; 2].as_mut_ptr(), 2)
        }),
    ];
    for (i, (function, act)) in cases.iter().enumerate() {
        let f = Fmu::<Ball>::new(&format!("cs-{i}"));
        f.init();
        let (state, reals) = (f.state_bytes(), f.all_reals());
        let needle = format!(
            "{function} is a Model Exchange function: this instance was instantiated for Co-Simulation"
        );
        assert_error(&f, act(&f), &needle);
        assert_eq!(f.state_bytes(), state, "{function}");
        assert_eq!(f.all_reals(), reals, "{function}");
    }
}

#[test]
fn instantiation_refuses_model_exchange_without_it_and_unknown_types() {
    let cb = Box::new(abi_common::callbacks());
    let guid = std::ffi::CString::new(fmi2_export::description::guid::<TestModel>()).unwrap();
    for (name, fmu_type, needle) in [
        (
            c"cs-only",
            ME,
            "fmuType fmi2ModelExchange is not supported: this FMU provides Co-Simulation only",
        ),
        (c"type-7", 7, "fmuType 7 is neither"),
    ] {
        let c = unsafe {
            abi::instantiate::<TestModel>(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                0,
            )
        };
        assert!(c.is_null());
        let logs = abi_common::messages(name.to_str().unwrap());
        assert!(logs.iter().any(|m| m.contains(needle)), "{logs:?}");
    }
}

#[test]
fn a_model_exchange_state_restores_into_model_exchange_only() {
    let me = Fmu::<Ball>::me("me-state");
    me.me_start();
    me.set_time(0.2);
    me.set_states(&[0.3, -2.0]);
    let bytes = me.state_bytes();
    // restored in another ME instance: the phase, time and states come back
    let other = Fmu::<Ball>::me("me-state-2");
    let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            abi::deserialize_fmu_state::<Ball>(
                other.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut st
            ),
            OK
        );
        assert_eq!(abi::set_fmu_state::<Ball>(other.c, st), OK);
        assert_eq!(abi::free_fmu_state::<Ball>(other.c, &mut st), OK);
    }
    assert_eq!(other.states(2), vec![0.3, -2.0]);
    assert!(!other.completed_step(), "still in continuous-time mode");
    // refused by a CS instance, which stays as it was
    let cs = Fmu::<Ball>::new("cs-state");
    let before = cs.state_bytes();
    let s = unsafe {
        abi::deserialize_fmu_state::<Ball>(cs.c, bytes.as_ptr().cast(), bytes.len(), &mut st)
    };
    assert_error(
        &cs,
        s,
        "saved by a Model Exchange instance, this one is Co-Simulation",
    );
    assert!(st.is_null());
    assert_eq!(cs.state_bytes(), before);
    assert_eq!(ERROR, s);
}
