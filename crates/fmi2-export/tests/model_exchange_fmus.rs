//! The shipped VSC and PID as Model Exchange FMUs through the C ABI: PID's state and
//! derivative, and the directional derivatives of both against central finite
//! differences of fmi2GetReal / fmi2GetDerivatives (in the linear range and saturated).
#![allow(unsafe_code)]

mod abi_common;
mod me_common;

use abi_common::{Fmu, OK};
use fmi2_export::{Model, abi};
use jointdf_fmus::{pid::PidFmu, vsc::Vsc};

fn vr<T: Model>(name: &str) -> u32 {
    T::variables().iter().position(|v| v.name == name).unwrap() as u32
}

/// The value of `unknown` (an output through fmi2GetReal, a derivative through
/// fmi2GetDerivatives) with `known` (an input or a state) set to `x`.
fn value_at<T: Model>(f: &Fmu<T>, states: usize, unknown: &str, known: &str, x: f64) -> f64 {
    let k = vr::<T>(known);
    let is_state = T::variables()[k as usize].causality == fmi2_export::Causality::Local;
    if is_state {
        let mut s = f.states(states);
        let i = T::variables()
            .iter()
            .filter(|v| v.derivative_of.is_some())
            .position(|v| v.derivative_of == Some(known))
            .unwrap();
        s[i] = x;
        f.set_states(&s);
    } else {
        assert_eq!(f.set_real(k, x), OK);
    }
    let u = vr::<T>(unknown);
    if T::variables()[u as usize].derivative_of.is_some() {
        let i = T::variables()
            .iter()
            .filter(|v| v.derivative_of.is_some())
            .position(|v| v.name == unknown)
            .unwrap();
        f.derivatives(states)[i]
    } else {
        f.get_real(u).unwrap()
    }
}

/// Checks every (unknown, known) directional derivative against a central difference.
fn check_against_finite_differences<T: Model>(
    f: &Fmu<T>,
    states: usize,
    unknowns: &[&str],
    knowns: &[&str],
) -> Vec<f64> {
    let mut all = Vec::new();
    for known in knowns {
        let k = vr::<T>(known);
        let x0 = f.get_real(k).unwrap();
        for unknown in unknowns {
            let u = vr::<T>(unknown);
            let mut dd = f64::NAN;
            let s =
                unsafe { abi::get_directional_derivative::<T>(f.c, &u, 1, &k, 1, &1.0, &mut dd) };
            assert_eq!(s, OK, "{:?}", f.logs());
            let h = 1e-6 * (1.0 + x0.abs());
            let fd = (value_at(f, states, unknown, known, x0 + h)
                - value_at(f, states, unknown, known, x0 - h))
                / (2.0 * h);
            value_at(f, states, unknown, known, x0);
            assert!(
                (dd - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                "d {unknown} / d {known}: {dd} vs finite difference {fd}"
            );
            all.push(dd);
        }
    }
    all
}

#[test]
fn pid_integrates_the_error_and_its_directional_derivatives_match_finite_differences() {
    let f = Fmu::<PidFmu>::me("pid-me");
    for (name, x) in [
        ("q_ref", 0.003),
        ("dq_ref", 0.001),
        ("q", 0.001),
        ("dq", -0.002),
    ] {
        assert_eq!(f.set_real(vr::<PidFmu>(name), x), OK);
    }
    f.me_start();
    assert_eq!(f.states(1), vec![0.0]);
    assert_eq!(f.derivatives(1), vec![0.003 - 0.001]);
    f.set_time(0.5);
    f.set_states(&[0.0005]);
    assert_eq!(f.get_real(vr::<PidFmu>("integral")), Ok(0.0005));
    let tau = f.get_real(vr::<PidFmu>("tau")).unwrap();
    assert!(
        tau.abs() < f.get_real(vr::<PidFmu>("tau_max")).unwrap(),
        "linear: {tau}"
    );
    let knowns = ["q_ref", "dq_ref", "q", "dq", "integral"];
    let linear = check_against_finite_differences(&f, 1, &["tau", "der(integral)"], &knowns);
    assert!(
        linear.iter().filter(|d| **d != 0.0).count() >= 6,
        "{linear:?}"
    );
    // saturated: d tau / d anything = 0, d der(integral) / d q_ref still 1
    assert_eq!(f.set_real(vr::<PidFmu>("q_ref"), 100.0), OK);
    let saturated = check_against_finite_differences(&f, 1, &["tau"], &knowns);
    assert!(saturated.iter().all(|d| *d == 0.0), "{saturated:?}");
}

#[test]
fn vsc_directional_derivatives_match_finite_differences_for_both_surfaces() {
    let knowns = ["q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq"];
    for order in [1, 2] {
        let f = Fmu::<Vsc>::me(&format!("vsc-me-{order}"));
        let o = vr::<Vsc>("order");
        assert_eq!(unsafe { abi::set_integer::<Vsc>(f.c, &o, 1, &order) }, OK);
        for (name, x) in [
            ("q_ref", 0.01),
            ("dq_ref", 0.002),
            ("q", 0.0),
            ("dq", 0.001),
            ("K", 1.0),
        ] {
            assert_eq!(f.set_real(vr::<Vsc>(name), x), OK);
        }
        f.me_start();
        let tau = f.get_real(vr::<Vsc>("tau")).unwrap();
        let tau_max = f.get_real(vr::<Vsc>("tau_max")).unwrap();
        assert!(
            tau.abs() < tau_max,
            "order {order}: linear range, tau = {tau}"
        );
        let linear = check_against_finite_differences(&f, 0, &["tau", "sigma"], &knowns);
        assert!(linear.iter().any(|d| *d != 0.0));
        assert_eq!(f.set_real(vr::<Vsc>("q_ref"), 1e3), OK);
        let saturated = check_against_finite_differences(&f, 0, &["tau"], &knowns);
        assert!(saturated.iter().all(|d| *d == 0.0), "{saturated:?}");
    }
}

#[test]
fn directional_derivative_refuses_what_is_no_known_or_unknown() {
    let f = Fmu::<PidFmu>::me("pid-dd-refused");
    f.me_start();
    let (kp, tau, q) = (vr::<PidFmu>("Kp"), vr::<PidFmu>("tau"), vr::<PidFmu>("q"));
    let before = f.state_bytes();
    let s =
        unsafe { abi::get_directional_derivative::<PidFmu>(f.c, &tau, 1, &kp, 1, &1.0, &mut 0.0) };
    abi_common::assert_error(&f, s, "cannot be a known");
    let s = unsafe { abi::get_directional_derivative::<PidFmu>(f.c, &q, 1, &q, 1, &1.0, &mut 0.0) };
    abi_common::assert_error(&f, s, "cannot be an unknown");
    let s = unsafe {
        abi::get_directional_derivative::<PidFmu>(f.c, &tau, 1, &q, 1, &f64::NAN, &mut 0.0)
    };
    abi_common::assert_error(&f, s, "dvKnown[0] = NaN");
    let s = unsafe {
        abi::get_directional_derivative::<PidFmu>(f.c, &tau, 1, &q, 1, std::ptr::null(), &mut 0.0)
    };
    abi_common::assert_error(&f, s, "dvKnown is NULL");
    assert_eq!(f.state_bytes(), before);
}
