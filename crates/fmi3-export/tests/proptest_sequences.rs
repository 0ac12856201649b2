//! Random FMI 3.0 call sequences, legal and illegal, on the three shipped models (VSC,
//! PID, Robot2R), in Co-Simulation and Model Exchange, through the generic `extern "C"`
//! functions of `abi` in-process (the code the `.so` exports), against a reference state
//! machine written from the FMI 3.0 standard (sec. 3.2 and 4.2: which function is
//! allowed in which state, and what it leads to), not from `instance.rs`:
//! - a call is refused (fmi3Error) exactly when the reference says it is illegal;
//! - a refused call changes nothing: the serialized FMU state is the same, byte for byte;
//! - a legal one moves the instance where the reference says (the time `time` reads,
//!   the state the next calls find).
#![allow(unsafe_code)]

use std::ffi::CString;

use fmi3_export::abi;
use fmi3_export::ctypes::{fmi3Error, fmi3FMUState, fmi3Instance, fmi3OK};
use fmu_model::{Causality, Model, Value, Variability};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use proptest::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    Initialization,
    Step,
    Event,
    Continuous,
    Terminated,
}
use S::*;

#[derive(Clone, Debug)]
enum Op {
    EnterInit,
    ExitInit,
    EnterEventMode,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime(f64),
    DoStep(f64),
    Terminate,
    Reset,
    GetTime,
    SetInput(f64),
    SetNan,
    SetUnknown,
    SetFixed,
    GetStates,
    SaveRestore,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => Just(Op::EnterInit),
        3 => Just(Op::ExitInit),
        2 => Just(Op::EnterEventMode),
        2 => Just(Op::UpdateDiscreteStates),
        2 => Just(Op::EnterContinuousTimeMode),
        2 => Just(Op::CompletedIntegratorStep),
        2 => (-2i32..=4).prop_map(|k| Op::SetTime(f64::from(k) * 1e-3)),
        4 => prop_oneof![Just(1e-3), Just(-1e-3), Just(0.0)].prop_map(Op::DoStep),
        1 => Just(Op::Terminate),
        1 => Just(Op::Reset),
        2 => Just(Op::GetTime),
        2 => (-1.0f64..1.0).prop_map(Op::SetInput),
        1 => Just(Op::SetNan),
        1 => Just(Op::SetUnknown),
        1 => Just(Op::SetFixed),
        1 => Just(Op::GetStates),
        1 => Just(Op::SaveRestore),
    ]
}

/// The reference: state, time, the earliest time fmi3SetTime accepts.
struct Reference {
    me: bool,
    /// The model has a fixed parameter (else [`Op::SetFixed`] sets a tunable one).
    fixed: bool,
    s: S,
    time: f64,
    floor: f64,
}

impl Reference {
    /// Whether `op` is legal now; on a legal one, the reference moves.
    fn apply(&mut self, op: &Op) -> bool {
        let me = self.me;
        let (legal, next) = match *op {
            Op::EnterInit => (self.s == Instantiated, Some(Initialization)),
            Op::ExitInit => (
                self.s == Initialization,
                Some(if me { Event } else { Step }),
            ),
            Op::EnterEventMode => (me && self.s == Continuous, Some(Event)),
            Op::UpdateDiscreteStates => (me && self.s == Event, None),
            Op::EnterContinuousTimeMode => (me && self.s == Event, Some(Continuous)),
            Op::CompletedIntegratorStep => (me && self.s == Continuous, None),
            Op::SetTime(dt) => {
                let t = self.time + dt;
                (
                    me && matches!(self.s, Event | Continuous) && t >= self.floor,
                    None,
                )
            }
            Op::DoStep(h) => (!me && self.s == Step && h > 0.0, None),
            Op::Terminate => (
                matches!(self.s, Step | Event | Continuous),
                Some(Terminated),
            ),
            Op::Reset => (true, Some(Instantiated)),
            Op::GetTime => (self.s != Instantiated, None),
            Op::SetInput(_) => (self.s != Terminated, None),
            Op::SetNan | Op::SetUnknown => (false, None),
            // A fixed parameter before the end of initialization; a tunable one also in
            // event and step mode (not in continuous-time mode).
            Op::SetFixed if self.fixed => (matches!(self.s, Instantiated | Initialization), None),
            Op::SetFixed => (
                matches!(self.s, Instantiated | Initialization | Event | Step),
                None,
            ),
            Op::GetStates => (
                me && matches!(self.s, Initialization | Event | Continuous | Terminated),
                None,
            ),
            Op::SaveRestore => (true, None),
        };
        if !legal {
            return false;
        }
        match *op {
            Op::EnterEventMode | Op::CompletedIntegratorStep => self.floor = self.time,
            Op::SetTime(dt) => self.time += dt,
            Op::DoStep(h) => self.time += h,
            Op::Reset => (self.time, self.floor) = (0.0, 0.0),
            _ => {}
        }
        if let Some(s) = next {
            self.s = s;
        }
        true
    }
}

unsafe fn instantiate<M: Model>(me: bool) -> fmi3Instance {
    let token = CString::new(fmi3_export::description::instantiation_token::<M>()).unwrap();
    let (name, null) = (c"p".as_ptr(), std::ptr::null_mut());
    unsafe {
        if me {
            abi::instantiate_model_exchange::<M>(
                name,
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                null,
                None,
            )
        } else {
            abi::instantiate_co_simulation::<M>(
                name,
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                null,
                None,
                None,
            )
        }
    }
}

/// The serialized FMU state of `c` (what must not change on a refused call).
unsafe fn bytes<M: Model>(c: fmi3Instance) -> Vec<u8> {
    let mut s: fmi3FMUState = std::ptr::null_mut();
    unsafe {
        assert_eq!(abi::get_fmu_state::<M>(c, &mut s), fmi3OK);
        let mut n = 0;
        assert_eq!(abi::serialized_fmu_state_size::<M>(c, s, &mut n), fmi3OK);
        let mut b = vec![0u8; n];
        assert_eq!(
            abi::serialize_fmu_state::<M>(c, s, b.as_mut_ptr(), n),
            fmi3OK
        );
        assert_eq!(abi::free_fmu_state::<M>(c, &mut s), fmi3OK);
        b
    }
}

/// The first Real input of `M`.
fn input<M: Model>() -> u32 {
    M::variables()
        .iter()
        .position(|v| v.causality == Causality::Input && matches!(v.value, Value::Real(_)))
        .expect("the models have a Real input") as u32
}

/// The parameter [`Op::SetFixed`] sets: the first fixed one, else the first Real one;
/// whether it is fixed.
fn parameter<M: Model>() -> (u32, bool) {
    let vars = M::variables();
    let fixed = vars
        .iter()
        .position(|v| v.causality == Causality::Parameter && v.variability == Variability::Fixed);
    match fixed {
        Some(i) => (i as u32, true),
        None => {
            let i = vars
                .iter()
                .position(|v| {
                    v.causality == Causality::Parameter && matches!(v.value, Value::Real(_))
                })
                .expect("the models have parameters");
            (i as u32, false)
        }
    }
}

/// Runs `op` on `c`; its status.
unsafe fn run<M: Model>(c: fmi3Instance, op: &Op, r: &Reference) -> u32 {
    let time_vr = M::variables().len() as u32;
    let (input, (parameter, _)) = (input::<M>(), parameter::<M>());
    let mut b = [false; 6];
    let mut t = 0.0;
    unsafe {
        match *op {
            Op::EnterInit => abi::enter_initialization_mode::<M>(c, false, 0.0, 0.0, false, 0.0),
            Op::ExitInit => abi::exit_initialization_mode::<M>(c),
            Op::EnterEventMode => abi::enter_event_mode::<M>(c),
            Op::UpdateDiscreteStates => {
                let [a, bb, cc, d, e, _] = &mut b;
                abi::update_discrete_states::<M>(c, a, bb, cc, d, e, &mut t)
            }
            Op::EnterContinuousTimeMode => abi::enter_continuous_time_mode::<M>(c),
            Op::CompletedIntegratorStep => {
                let [a, bb, ..] = &mut b;
                abi::completed_integrator_step::<M>(c, true, a, bb)
            }
            Op::SetTime(dt) => abi::set_time::<M>(c, r.time + dt),
            Op::DoStep(h) => {
                let [a, bb, cc, ..] = &mut b;
                abi::do_step::<M>(c, r.time, h, true, a, bb, cc, &mut t)
            }
            Op::Terminate => abi::terminate::<M>(c),
            Op::Reset => abi::reset::<M>(c),
            Op::GetTime => {
                let s = abi::get_float64::<M>(c, &time_vr, 1, &mut t, 1);
                if s == fmi3OK {
                    assert_eq!(t, r.time, "time");
                }
                s
            }
            Op::SetInput(x) => abi::set_float64::<M>(c, &input, 1, &x, 1),
            Op::SetNan => abi::set_float64::<M>(c, &input, 1, &f64::NAN, 1),
            Op::SetUnknown => abi::set_float64::<M>(c, &(time_vr + 1000), 1, &0.0, 1),
            // Its start value (in range, accepted by the model).
            Op::SetFixed => match &M::variables()[parameter as usize].value {
                Value::Real(a) => abi::set_float64::<M>(c, &parameter, 1, &(a.get)(&M::new()), 1),
                Value::Integer(a) => abi::set_int32::<M>(c, &parameter, 1, &(a.get)(&M::new()), 1),
                Value::Boolean(a) => {
                    abi::set_boolean::<M>(c, &parameter, 1, &(a.get)(&M::new()), 1)
                }
                Value::String(_) => unreachable!("no String variables"),
            },
            Op::GetStates => {
                let n = M::model_exchange().map_or(0, |i| i.number_of_states);
                let mut x = vec![0.0; n];
                abi::get_continuous_states::<M>(c, x.as_mut_ptr(), n)
            }
            Op::SaveRestore => {
                let mut s: fmi3FMUState = std::ptr::null_mut();
                assert_eq!(abi::get_fmu_state::<M>(c, &mut s), fmi3OK);
                let status = abi::set_fmu_state::<M>(c, s);
                assert_eq!(abi::free_fmu_state::<M>(c, &mut s), fmi3OK);
                status
            }
        }
    }
}

fn check<M: Model>(me: bool, ops: &[Op]) -> Result<(), TestCaseError> {
    let fixed = parameter::<M>().1;
    let mut r = Reference {
        me,
        fixed,
        s: Instantiated,
        time: 0.0,
        floor: 0.0,
    };
    unsafe {
        let c = instantiate::<M>(me);
        prop_assert!(!c.is_null());
        for (i, op) in ops.iter().enumerate() {
            let before = bytes::<M>(c);
            let state = r.s;
            let legal = r.apply(op);
            let status = run::<M>(c, op, &r_before(&r, op, legal));
            let expected = if legal { fmi3OK } else { fmi3Error };
            prop_assert_eq!(
                status,
                expected,
                "call {} {:?} in {:?} (ME {})",
                i,
                op,
                state,
                me
            );
            if !legal {
                prop_assert!(
                    bytes::<M>(c) == before,
                    "refused {:?} changed the state",
                    op
                );
            }
        }
        abi::free_instance::<M>(c);
    }
    Ok(())
}

/// The reference as it was before `op` (`run` needs the time the call starts from).
fn r_before(r: &Reference, op: &Op, legal: bool) -> Reference {
    let mut time = r.time;
    if legal {
        match *op {
            Op::SetTime(dt) => time -= dt,
            Op::DoStep(h) => time -= h,
            _ => {}
        }
    }
    Reference {
        me: r.me,
        fixed: r.fixed,
        s: r.s,
        time,
        floor: r.floor,
    }
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn vsc_sequences(me in any::<bool>(), ops in prop::collection::vec(op(), 1..60)) {
        check::<Vsc>(me, &ops)?;
    }

    #[test]
    fn pid_sequences(me in any::<bool>(), ops in prop::collection::vec(op(), 1..60)) {
        check::<PidFmu>(me, &ops)?;
    }

    #[test]
    fn robot2r_sequences(me in any::<bool>(), ops in prop::collection::vec(op(), 1..60)) {
        check::<Robot2R>(me, &ops)?;
    }
}
