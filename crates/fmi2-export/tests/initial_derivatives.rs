//! fmi2GetDirectionalDerivative in Initialization Mode with parameters among the knowns,
//! as the `<InitialUnknowns>` list them and OMSimulator asks for them (the whole
//! dependency list, seed 0 on the columns it does not want): the shipped FMUs through the
//! C ABI, against the derivatives of their closed forms (docs/model.md sec. 1 and 3), written
//! here by hand. Real parameters are differentiated by central differences
//! (`CENTRAL_STEP`, an error of about 1e-10), one-sided at the end of a declared range.
#![allow(unsafe_code)]

mod abi_common;
mod me_common;

use abi_common::{Fmu, OK};
use fmi_sys::fmi2 as sys;
use fmi2_export::{Model, abi};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};

fn vr<T: Model>(name: &str) -> u32 {
    T::variables().iter().position(|v| v.name == name).unwrap() as u32
}

/// An instance of either interface in Initialization Mode with `values` set.
fn in_initialization<T: Model>(
    name: &str,
    fmu_type: sys::fmi2Type,
    values: &[(&str, f64)],
) -> Fmu<T> {
    let f = Fmu::<T>::new_as(name, fmu_type);
    unsafe {
        assert_eq!(abi::setup_experiment::<T>(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(abi::enter_initialization_mode::<T>(f.c), OK);
    }
    for &(n, x) in values {
        assert_eq!(f.set_real(vr::<T>(n), x), OK, "{n}: {:?}", f.logs());
    }
    f
}

/// d unknown / d knowns . seeds, asserting fmi2OK.
fn derivative<T: Model>(f: &Fmu<T>, unknown: &str, knowns: &[&str], seeds: &[f64]) -> f64 {
    let u = vr::<T>(unknown);
    let k: Vec<u32> = knowns.iter().map(|n| vr::<T>(n)).collect();
    let mut out = f64::NAN;
    let s = unsafe {
        abi::get_directional_derivative::<T>(
            f.c,
            &u,
            1,
            k.as_ptr(),
            k.len(),
            seeds.as_ptr(),
            &mut out,
        )
    };
    assert_eq!(s, OK, "{unknown} / {knowns:?}: {:?}", f.logs());
    out
}

fn assert_close(actual: f64, expected: f64, what: &str) {
    let tol = 1e-8 * expected.abs().max(1.0);
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual} against {expected}"
    );
}

const VSC_INPUTS: [(&str, f64); 5] = [
    ("q_ref", 0.01),
    ("dq_ref", 0.002),
    ("q", 0.0),
    ("dq", 0.001),
    ("K", 2.0),
];

#[test]
fn vsc_outputs_against_the_surface_and_the_gain() {
    for fmu_type in [sys::fmi2Type_fmi2CoSimulation, me_common::ME] {
        let f = in_initialization::<Vsc>("init-dd-vsc", fmu_type, &VSC_INPUTS);
        // FOM: sigma = e' + c e, tau = K sigma (linear range), e = 0.01, e' = 0.001.
        let (c, k, e, de) = (f.get_real(vr::<Vsc>("c")).unwrap(), 2.0, 0.01, 0.001);
        let sigma = de + c * e;
        assert_close(derivative(&f, "tau", &["K"], &[1.0]), sigma, "dtau/dK");
        assert_close(derivative(&f, "sigma", &["c"], &[1.0]), e, "dsigma/dc");
        assert_close(derivative(&f, "tau", &["c"], &[1.0]), k * e, "dtau/dc");
        assert_close(
            derivative(&f, "tau", &["tau_max"], &[1.0]),
            0.0,
            "dtau/dtau_max",
        );
        // OMSimulator's request: the whole dependency list, the Integer `order` with seed 0,
        // one column (an input) seeded, and a mix of an input and a parameter.
        let deps = [
            "q_ref", "dq_ref", "ddq_ref", "q", "dq", "ddq", "order", "K", "tau_max", "c", "xi",
            "omega_n",
        ];
        let mut seeds = [0.0; 12];
        seeds[3] = 1.0;
        assert_close(derivative(&f, "tau", &deps, &seeds), -k * c, "dtau/dq");
        seeds[7] = 0.5;
        assert_close(
            derivative(&f, "tau", &deps, &seeds),
            -k * c + 0.5 * sigma,
            "mixed",
        );
    }
}

#[test]
fn pid_output_against_its_gains() {
    let inputs = [("q_ref", 0.02), ("dq_ref", 0.0), ("q", 0.0), ("dq", 0.003)];
    let f = in_initialization::<PidFmu>("init-dd-pid", me_common::ME, &inputs);
    // tau = Kp e + Ki I + Kd e', I(start) = 0; e = 0.02, e' = -0.003.
    assert_close(derivative(&f, "tau", &["Kp"], &[1.0]), 0.02, "dtau/dKp");
    assert_close(derivative(&f, "tau", &["Kd"], &[1.0]), -0.003, "dtau/dKd");
    assert_close(derivative(&f, "tau", &["Ki"], &[1.0]), 0.0, "dtau/dKi");
    // The state is an initial unknown: I(start) = 0 whatever the gains.
    assert_close(derivative(&f, "integral", &["Ki"], &[1.0]), 0.0, "dI/dKi");
}

#[test]
fn robot2r_initial_unknowns_against_the_decoupled_plant() {
    // Decoupled rigid joint 2: ddq2 = tau2 / (m2 r2^2 + J2m + J2g) = tau2 / 9.
    let f = in_initialization::<Robot2R>("init-dd-robot", me_common::ME, &[("tau2", 3.0)]);
    let b = vr::<Robot2R>("decoupled");
    assert_eq!(unsafe { abi::set_boolean::<Robot2R>(f.c, &b, 1, &1) }, OK);
    let j = 9.0;
    assert_close(
        derivative(&f, "ddq2", &["J2m"], &[1.0]),
        -3.0 / (j * j),
        "dddq2/dJ2m",
    );
    assert_close(
        derivative(&f, "ddq2", &["m2"], &[1.0]),
        -3.0 * 0.64 / (j * j),
        "dddq2/dm2",
    );
    assert_close(
        derivative(&f, "ddq2", &["tau2"], &[1.0]),
        1.0 / j,
        "dddq2/dtau2",
    );
    // The initial state from its start values: dq1/dq1_0 = 1, and nothing else moves it.
    assert_close(derivative(&f, "q1", &["q1_0"], &[1.0]), 1.0, "dq1/dq1_0");
    assert_close(
        derivative(&f, "q1", &["J1m", "q2_0"], &[1.0, 1.0]),
        0.0,
        "dq1/d(J1m, q2_0)",
    );
    // eps2 = 1 is the end of its range: a one-sided difference (the outputs at the start
    // do not depend on the restitution).
    assert_eq!(f.set_real(vr::<Robot2R>("eps2"), 1.0), OK);
    assert_close(
        derivative(&f, "ddq2", &["eps2"], &[1.0]),
        0.0,
        "dddq2/deps2",
    );
}

#[test]
fn refused_requests_change_nothing() {
    let f = in_initialization::<Vsc>("init-dd-refused", me_common::ME, &VSC_INPUTS);
    let (tau, order, k) = (vr::<Vsc>("tau"), vr::<Vsc>("order"), vr::<Vsc>("K"));
    let before = f.state_bytes();
    // A non-Real known with a non-zero seed: FMI 2.0 defines derivatives for Reals only.
    let s =
        unsafe { abi::get_directional_derivative::<Vsc>(f.c, &tau, 1, &order, 1, &1.0, &mut 0.0) };
    abi_common::assert_error(&f, s, "cannot be a known with a non-zero seed");
    assert_eq!(f.state_bytes(), before);
    // After initialization the parameters are no knowns (FMI 2.0 sec. 2.1.9).
    unsafe { assert_eq!(abi::exit_initialization_mode::<Vsc>(f.c), OK) };
    let s = unsafe { abi::get_directional_derivative::<Vsc>(f.c, &tau, 1, &k, 1, &1.0, &mut 0.0) };
    abi_common::assert_error(&f, s, "cannot be a known");
    let mut out = f64::NAN;
    let s = unsafe { abi::get_directional_derivative::<Vsc>(f.c, &tau, 1, &k, 1, &0.0, &mut out) };
    assert_eq!(
        s,
        OK,
        "a parameter with seed 0 contributes nothing: {:?}",
        f.logs()
    );
    assert_eq!(out, 0.0);
}
