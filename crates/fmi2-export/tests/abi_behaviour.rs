//! The C ABI driven through its real `extern "C"` entry points with a test model: a
//! panic, a discarded step, feedthrough and tunable parameters, FMU state in memory and
//! serialized, event logging and messages with `%`.
#![allow(unsafe_code)]

mod abi_common;

use abi_common::*;
use fmi_sys::fmi2 as sys;
use fmi2_export::abi;

#[test]
fn a_panic_becomes_an_error_and_reset_recovers() {
    let f = Fmu::<M>::new("panicky");
    f.init();
    let on = 1;
    unsafe { assert_eq!(abi::set_boolean::<M>(f.c, &3, 1, &on), OK) };
    assert_error(
        &f,
        f.step(0.0, 0.1),
        "internal error (panic: injected panic at t = 0)",
    );
    // Error state: stepping is refused, reading is allowed, reset recovers.
    assert_error(&f, f.step(0.0, 0.1), "not allowed in state Error");
    assert!(f.get_real(5).is_ok());
    unsafe { assert_eq!(abi::reset::<M>(f.c), OK) };
    f.init();
    assert_eq!(f.set_real(0, 3.0), OK);
    assert_eq!(f.step(0.0, 1.0), OK);
    assert_eq!(f.get_real(5), Ok(3.0));
}

#[test]
fn discard_reports_the_last_successful_time() {
    let f = Fmu::<M>::new("discard");
    f.init();
    assert_eq!(f.set_real(0, 1e7), OK);
    assert_eq!(f.step(0.0, 0.2), DISCARD);
    assert!(f.logs().iter().any(|m| m.contains("too fast")));
    let mut t = f64::NAN;
    unsafe { assert_eq!(abi::get_real_status::<M>(f.c, 2, &mut t), OK) };
    assert_eq!(t, 0.1);
    assert_error(&f, f.step(0.1, 0.1), "not allowed in state StepFailed");
    unsafe { assert_eq!(abi::terminate::<M>(f.c), OK) };
}

#[test]
fn feedthrough_and_tunable_parameters() {
    let f = Fmu::<M>::new("feed");
    f.init();
    assert_eq!(f.set_real(0, 2.0), OK);
    assert_eq!(f.get_real(1), Ok(2.0));
    assert_eq!(f.step(0.0, 1.0), OK);
    assert_eq!(f.get_real(1), Ok(4.0)); // x = 2, y = x + u
    assert_eq!(f.set_real(0, 5.0), OK);
    assert_eq!(f.get_real(1), Ok(7.0)); // new input, same time
    assert_eq!(f.set_real(2, 3.0), OK);
    assert_eq!(f.get_real(1), Ok(11.0));
}

#[test]
fn fmu_state_round_trips_in_memory_and_serialized() {
    let f = Fmu::<M>::new("state");
    f.init();
    assert_eq!(f.set_real(0, 1.5), OK);
    assert_eq!(f.step(0.0, 0.25), OK);
    let mut st: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe { assert_eq!(abi::get_fmu_state::<M>(f.c, &mut st), OK) };
    assert_eq!(f.step(0.25, 0.25), OK);
    let x1 = f.get_real(5).unwrap();
    unsafe { assert_eq!(abi::set_fmu_state::<M>(f.c, st), OK) };
    assert_eq!(f.get_real(5), Ok(0.375));
    assert_eq!(f.step(0.25, 0.25), OK);
    assert_eq!(f.get_real(5).unwrap().to_bits(), x1.to_bits());

    let mut size = 0usize;
    unsafe { assert_eq!(abi::serialized_fmu_state_size::<M>(f.c, st, &mut size), OK) };
    let mut buf = vec![0i8; size];
    unsafe {
        assert_eq!(
            abi::serialize_fmu_state::<M>(f.c, st, buf.as_mut_ptr(), size),
            OK
        )
    };
    let g = Fmu::<M>::new("state2");
    let mut st2: sys::fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            abi::deserialize_fmu_state::<M>(g.c, buf.as_ptr(), size, &mut st2),
            OK,
            "{:?}",
            g.logs()
        );
        assert_eq!(abi::set_fmu_state::<M>(g.c, st2), OK);
    }
    assert_eq!(g.get_real(5), Ok(0.375));
    assert_eq!(g.step(0.25, 0.25), OK);
    assert_eq!(g.get_real(5).unwrap().to_bits(), x1.to_bits());

    // Every truncation and every single-byte corruption is refused.
    for n in 0..size {
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        let r = unsafe { abi::deserialize_fmu_state::<M>(g.c, buf.as_ptr(), n, &mut s) };
        assert_eq!(r, ERROR, "truncated to {n} bytes");
    }
    for i in 0..size {
        let mut bad = buf.clone();
        bad[i] ^= 0x10;
        let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
        let r = unsafe { abi::deserialize_fmu_state::<M>(g.c, bad.as_ptr(), size, &mut s) };
        assert_eq!(r, ERROR, "byte {i} flipped");
    }
    // A buffer too small for serialization is an error, not an overflow.
    let mut small = vec![0i8; size - 1];
    assert_error(
        &f,
        unsafe { abi::serialize_fmu_state::<M>(f.c, st, small.as_mut_ptr(), size - 1) },
        "too small",
    );
    // Another model's blob is refused.
    let o = Fmu::<OtherModel>::new("other");
    let mut s: sys::fmi2FMUstate = std::ptr::null_mut();
    let r = unsafe { abi::deserialize_fmu_state::<OtherModel>(o.c, buf.as_ptr(), size, &mut s) };
    assert_error(&o, r, "belongs to model \"TestModel\"");
    // Another model's in-memory state is refused.
    let r = unsafe { abi::set_fmu_state::<OtherModel>(o.c, st) };
    assert_error(&o, r, "not a state of this FMU");
    unsafe {
        assert_eq!(abi::free_fmu_state::<M>(f.c, &mut st), OK);
        assert!(st.is_null());
        assert_eq!(abi::free_fmu_state::<M>(g.c, &mut st2), OK);
    }
}

#[test]
fn event_logging_follows_set_debug_logging() {
    let f = Fmu::<M>::new("events");
    f.init();
    assert_eq!(f.step(0.0, 0.5), OK);
    assert!(!f.logs().iter().any(|m| m.contains("stepped")));
    let cat = c"logEvents".as_ptr();
    unsafe { assert_eq!(abi::set_debug_logging::<M>(f.c, 1, 1, &cat), OK) };
    assert_eq!(f.step(0.5, 0.5), OK);
    assert!(
        f.logs().iter().any(|m| m.contains("stepped to 1")),
        "{:?}",
        f.logs()
    );
}

#[test]
fn a_message_with_percent_signs_is_not_a_format_string() {
    let f = Fmu::<M>::new("pct%s%n");
    assert_error(&f, f.set_real(42, 0.0), "unknown value reference 42");
}
