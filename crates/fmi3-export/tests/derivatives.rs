//! fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative of the shipped models
//! through the C ABI, in continuous-time mode: every (unknown, known) partial of the
//! directional derivative against a central finite difference of fmi3GetFloat64 (VSC
//! and PID, in their linear range), and the adjoint the transpose of the directional
//! (all three models, a random-looking seed), with the lengths checked.
#![allow(unsafe_code)]

use std::ffi::CString;

use fmi3_export::abi;
use fmi3_export::ctypes::{fmi3Error, fmi3Instance, fmi3OK};
use fmu_model::layout::state_layout;
use fmu_model::{Causality, Model, Value};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};

fn vr<M: Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap() as u32
}

/// A Model Exchange instance with these inputs, in continuous-time mode.
unsafe fn me<M: Model>(inputs: &[(&str, f64)]) -> fmi3Instance {
    let token = CString::new(fmi3_export::description::instantiation_token::<M>()).unwrap();
    let null = std::ptr::null_mut();
    unsafe {
        let c = abi::instantiate_model_exchange::<M>(
            c"d".as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            false,
            false,
            null,
            None,
        );
        assert!(!c.is_null());
        for (name, x) in inputs {
            assert_eq!(abi::set_float64::<M>(c, &vr::<M>(name), 1, x, 1), fmi3OK);
        }
        assert_eq!(
            abi::enter_initialization_mode::<M>(c, false, 0.0, 0.0, false, 0.0),
            fmi3OK
        );
        assert_eq!(abi::exit_initialization_mode::<M>(c), fmi3OK);
        let mut b = [false; 5];
        let mut t = 0.0;
        let [a, bb, cc, d, e] = &mut b;
        assert_eq!(
            abi::update_discrete_states::<M>(c, a, bb, cc, d, e, &mut t),
            fmi3OK
        );
        assert_eq!(abi::enter_continuous_time_mode::<M>(c), fmi3OK);
        c
    }
}

/// Unknowns (Float64 outputs and derivatives) and knowns (states and Float64 inputs).
fn roles<M: Model>() -> (Vec<u32>, Vec<u32>) {
    let layout = state_layout::<M>().unwrap();
    let vars = M::variables();
    let real = |i: usize| matches!(vars[i].value, Value::Real(_));
    let unknowns = (0..vars.len())
        .filter(|&i| {
            real(i) && (vars[i].causality == Causality::Output || vars[i].derivative_of.is_some())
        })
        .map(|i| i as u32)
        .collect();
    let mut knowns: Vec<u32> = (0..vars.len())
        .filter(|&i| real(i) && vars[i].causality == Causality::Input)
        .map(|i| i as u32)
        .collect();
    knowns.extend(layout.iter().map(|&(s, _)| s));
    (unknowns, knowns)
}

/// The Jacobian d unknowns / d knowns, column by column (unit seeds).
unsafe fn jacobian<M: Model>(c: fmi3Instance, unknowns: &[u32], knowns: &[u32]) -> Vec<Vec<f64>> {
    let mut cols = Vec::new();
    for j in 0..knowns.len() {
        let mut seed = vec![0.0; knowns.len()];
        seed[j] = 1.0;
        let mut col = vec![f64::NAN; unknowns.len()];
        let s = unsafe {
            abi::derivative::<M>(
                c,
                false,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                col.as_mut_ptr(),
                col.len(),
            )
        };
        assert_eq!(s, fmi3OK);
        cols.push(col);
    }
    cols
}

/// Sets known `k` to `x` (a state through fmi3SetContinuousStates).
unsafe fn set_known<M: Model>(c: fmi3Instance, k: u32, x: f64) {
    let layout = state_layout::<M>().unwrap();
    unsafe {
        match layout.iter().position(|&(s, _)| s == k) {
            Some(i) => {
                let mut states = vec![0.0; layout.len()];
                assert_eq!(
                    abi::get_continuous_states::<M>(c, states.as_mut_ptr(), states.len()),
                    fmi3OK
                );
                states[i] = x;
                assert_eq!(
                    abi::set_continuous_states::<M>(c, states.as_ptr(), states.len()),
                    fmi3OK
                );
            }
            None => assert_eq!(abi::set_float64::<M>(c, &k, 1, &x, 1), fmi3OK),
        }
    }
}

unsafe fn values<M: Model>(c: fmi3Instance, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(
        unsafe { abi::get_float64::<M>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len()) },
        fmi3OK
    );
    out
}

unsafe fn check_finite_differences<M: Model>(inputs: &[(&str, f64)]) {
    unsafe {
        let c = me::<M>(inputs);
        let (unknowns, knowns) = roles::<M>();
        let jac = jacobian::<M>(c, &unknowns, &knowns);
        for (j, &k) in knowns.iter().enumerate() {
            let x0 = values::<M>(c, &[k])[0];
            let h = 1e-6 * (1.0 + x0.abs());
            set_known::<M>(c, k, x0 + h);
            let up = values::<M>(c, &unknowns);
            set_known::<M>(c, k, x0 - h);
            let down = values::<M>(c, &unknowns);
            set_known::<M>(c, k, x0);
            for (i, &u) in unknowns.iter().enumerate() {
                let fd = (up[i] - down[i]) / (2.0 * h);
                let (un, kn) = (
                    M::variables()[u as usize].name,
                    M::variables()[k as usize].name,
                );
                assert!(
                    (jac[j][i] - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                    "d {un} / d {kn}: {} vs finite difference {fd}",
                    jac[j][i]
                );
            }
        }
        assert!(jac.iter().flatten().any(|d| *d != 0.0));
        abi::free_instance::<M>(c);
    }
}

#[test]
fn pid_and_vsc_directional_derivatives_match_finite_differences() {
    let pid = [
        ("q_ref", 0.003),
        ("dq_ref", 0.001),
        ("q", 0.001),
        ("dq", -0.002),
    ];
    unsafe { check_finite_differences::<PidFmu>(&pid) };
    let vsc = [("q_ref", 0.01), ("q", 0.005), ("dq", 0.001)];
    unsafe { check_finite_differences::<Vsc>(&vsc) };
}

unsafe fn check_adjoint<M: Model>(inputs: &[(&str, f64)]) {
    unsafe {
        let c = me::<M>(inputs);
        let (unknowns, knowns) = roles::<M>();
        let jac = jacobian::<M>(c, &unknowns, &knowns);
        let seed: Vec<f64> = (0..unknowns.len()).map(|i| 0.5 + 0.37 * i as f64).collect();
        let mut sens = vec![f64::NAN; knowns.len()];
        let call = |sens: &mut [f64], n_sens: usize| {
            abi::derivative::<M>(
                c,
                true,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sens.as_mut_ptr(),
                n_sens,
            )
        };
        assert_eq!(call(&mut sens, knowns.len()), fmi3OK);
        for (j, s) in sens.iter().enumerate() {
            let expected: f64 = jac[j].iter().zip(&seed).map(|(d, w)| d * w).sum();
            assert!(
                (s - expected).abs() <= 1e-12 * (1.0 + expected.abs()),
                "{s} vs {expected}"
            );
        }
        // The lengths: nSeed = nUnknowns, nSensitivity = nKnowns.
        let mut longer = vec![0.0; knowns.len() + 1];
        assert_eq!(call(&mut longer, knowns.len() + 1), fmi3Error);
        abi::free_instance::<M>(c);
    }
}

#[test]
fn the_adjoint_is_the_transposed_directional_derivative() {
    unsafe {
        check_adjoint::<PidFmu>(&[("q_ref", 0.003)]);
        check_adjoint::<Vsc>(&[("q_ref", 0.01)]);
        check_adjoint::<Robot2R>(&[("tau1", 1.0), ("tau2", -0.5)]);
    }
}

/// The instance in initialization mode (Co-Simulation: the derivatives are offered in
/// both interfaces) with these inputs.
unsafe fn in_initialization<M: Model>(inputs: &[(&str, f64)]) -> fmi3Instance {
    let token = CString::new(fmi3_export::description::instantiation_token::<M>()).unwrap();
    let null = std::ptr::null_mut();
    unsafe {
        let c = abi::instantiate_co_simulation::<M>(
            c"i".as_ptr(),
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
        );
        for (name, x) in inputs {
            assert_eq!(abi::set_float64::<M>(c, &vr::<M>(name), 1, x, 1), fmi3OK);
        }
        assert_eq!(
            abi::enter_initialization_mode::<M>(c, false, 0.0, 0.0, false, 0.0),
            fmi3OK
        );
        c
    }
}

#[test]
fn in_initialization_mode_the_parameters_are_knowns() {
    unsafe {
        let c = in_initialization::<PidFmu>(&[("q_ref", 0.003), ("q", 0.001)]);
        let (tau, kp) = (vr::<PidFmu>("tau"), vr::<PidFmu>("Kp"));
        let mut d = f64::NAN;
        let call = |known: u32, seed: f64, d: &mut f64| {
            abi::derivative::<PidFmu>(c, false, &tau, 1, &known, 1, &seed, 1, d, 1)
        };
        assert_eq!(call(kp, 1.0, &mut d), fmi3OK);
        let p = values::<PidFmu>(c, &[kp])[0];
        let h = 1e-6 * (1.0 + p.abs());
        let at = |x: f64| {
            assert_eq!(abi::set_float64::<PidFmu>(c, &kp, 1, &x, 1), fmi3OK);
            values::<PidFmu>(c, &[tau])[0]
        };
        let fd = (at(p + h) - at(p - h)) / (2.0 * h);
        at(p);
        assert!((d - fd).abs() <= 1e-6 * (1.0 + fd.abs()), "{d} vs {fd}");
        assert!(d != 0.0);
        // The adjoint of the same column, with a seed of 2.
        let mut a = f64::NAN;
        let s = abi::derivative::<PidFmu>(c, true, &tau, 1, &kp, 1, &2.0, 1, &mut a, 1);
        assert_eq!(s, fmi3OK);
        assert!(
            (a - 2.0 * d).abs() <= 1e-12 * (1.0 + a.abs()),
            "{a} vs 2 {d}"
        );
        // After initialization a parameter is no known (unless its seed is 0).
        assert_eq!(abi::exit_initialization_mode::<PidFmu>(c), fmi3OK);
        assert_eq!(call(kp, 1.0, &mut d), fmi3Error);
        assert_eq!(call(kp, 0.0, &mut d), fmi3OK);
        assert_eq!(d, 0.0);
        abi::free_instance::<PidFmu>(c);
    }
}
