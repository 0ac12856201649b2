//! `fmi2_export::parameters` on the shipped models (VSC, PID, Robot2R): every refusal,
//! success, all or nothing, the parameter list, and that the helper and the C ABI (the
//! `extern "C"` functions of `abi`, as an importer calls them) accept and refuse the
//! same values.

use fmi2_export::parameters::{self, ParamValue as P};
use fmi2_export::{
    Causality, Kind, Model, ParameterError, ParameterErrorKind as E, Value, Variability, retune,
    with_parameters,
};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};

mod proptest_common;
use proptest_common::{Fmu, OK};

fn refused<M: Model + std::fmt::Debug>(values: &[(&str, P)]) -> ParameterError {
    let e = with_parameters::<M>(values).expect_err("accepted");
    assert_one_line(&e);
    e
}

fn refused_retune<M: Model + std::fmt::Debug>(
    model: &mut M,
    values: &[(&str, P)],
) -> ParameterError {
    let before = format!("{model:?}");
    let e = retune(model, values).expect_err("accepted");
    assert_eq!(format!("{model:?}"), before, "{e}: the model changed");
    assert_one_line(&e);
    e
}

/// The Display is one line naming the model, the variable and the value.
fn assert_one_line(e: &ParameterError) {
    let text = e.to_string();
    assert!(!text.contains('\n'), "{text}");
    assert!(text.starts_with(&format!("{}: ", e.model)), "{text}");
    if let (Some(name), Some(value)) = (&e.variable, &e.value) {
        assert!(text.contains(&format!("{name} = {value}")), "{text}");
    }
}

#[test]
fn an_unknown_name_suggests_the_closest_parameters() {
    let e = refused::<Vsc>(&[("tau_mx", P::Real(1.0))]);
    let E::UnknownName { closest } = &e.kind else {
        panic!("{e:?}")
    };
    assert_eq!(closest.first(), Some(&"tau_max"), "{e}");
    assert!(closest.len() <= 3);
    assert_eq!(e.variable.as_deref(), Some("tau_mx"));
    let text = e.to_string();
    assert!(
        text.contains("VSC") && text.contains("tau_mx = 1"),
        "{text}"
    );
    assert!(text.contains("tau_max"), "{text}");
    // Only parameter names are suggested (not the output "tau" nor the input "q_ref").
    let e = refused::<Robot2R>(&[("J1", P::Real(1.0))]);
    let E::UnknownName { closest } = &e.kind else {
        panic!("{e:?}")
    };
    assert!(closest.contains(&"J1m") && closest.contains(&"J1g"), "{e}");
    let e = refused::<Vsc>(&[("ta", P::Real(1.0))]);
    let E::UnknownName { closest } = &e.kind else {
        panic!("{e:?}")
    };
    assert!(!closest.contains(&"tau"), "{e}");
}

#[test]
fn inputs_and_outputs_are_not_parameters() {
    for (name, causality) in [("tau", Causality::Output), ("q", Causality::Input)] {
        let e = refused::<Vsc>(&[(name, P::Real(0.5))]);
        assert_eq!(e.kind, E::NotAParameter { causality }, "{e}");
        assert_eq!(e.variable.as_deref(), Some(name));
    }
    let e = refused::<Robot2R>(&[("impacts1", P::Integer(2))]);
    assert_eq!(
        e.kind,
        E::NotAParameter {
            causality: Causality::Output
        }
    );
}

#[test]
fn a_value_of_another_type_is_refused() {
    let cases: [(&str, P, Kind, Kind); 3] = [
        ("order", P::Real(1.5), Kind::Integer, Kind::Real),
        ("K", P::Boolean(true), Kind::Real, Kind::Boolean),
        ("tau_max", P::String("3".into()), Kind::Real, Kind::String),
    ];
    for (name, value, expected, got) in cases {
        let e = refused::<Vsc>(&[(name, value)]);
        assert_eq!(e.kind, E::WrongType { expected, got }, "{e}");
        assert!(e.to_string().contains(&format!("{name} = ")), "{e}");
    }
    let e = refused::<Robot2R>(&[("decoupled", P::Integer(1))]);
    assert_eq!(
        e.kind,
        E::WrongType {
            expected: Kind::Boolean,
            got: Kind::Integer
        }
    );
    // An Integer parameter does not take a Real, even an integral one.
    let e = refused::<Robot2R>(&[("max_steps", P::Real(10.0))]);
    assert!(matches!(e.kind, E::WrongType { .. }), "{e}");
}

#[test]
fn nan_and_infinities_are_refused() {
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = refused::<Vsc>(&[("K", P::Real(x))]);
        assert_eq!(e.kind, E::NotFinite, "{e}");
        let e = refused::<Robot2R>(&[("g", P::Real(x))]);
        assert_eq!(e.kind, E::NotFinite, "{e}");
    }
    let e = refused::<PidFmu>(&[("Kp", P::Real(f64::NAN))]);
    assert!(e.to_string().contains("Kp = NaN"), "{e}");
}

#[test]
fn values_outside_the_declared_range_are_refused() {
    let range = |min: f64, max: Option<f64>| E::OutOfRange {
        min: Some(min),
        max,
    };
    // A negative inertia, a restitution coefficient outside [0, 1].
    let e = refused::<Robot2R>(&[("J1m", P::Real(-0.1))]);
    assert_eq!(e.kind, range(0.0, None), "{e}");
    let e = refused::<Robot2R>(&[("eps2", P::Real(1.5))]);
    assert_eq!(e.kind, range(0.0, Some(1.0)), "{e}");
    assert!(e.to_string().contains("eps2 = 1.5"), "{e}");
    let e = refused::<Robot2R>(&[("eps1", P::Integer(-1))]);
    assert_eq!(e.kind, range(0.0, Some(1.0)), "{e}");
    // The VSC's order is declared in [1, 2]: 3 never reaches initialize.
    let e = refused::<Vsc>(&[("order", P::Integer(3))]);
    assert_eq!(e.kind, range(1.0, Some(2.0)), "{e}");
    assert!(e.to_string().contains("order = 3"), "{e}");
    let e = refused::<Robot2R>(&[("max_steps", P::Integer(0))]);
    assert_eq!(e.kind, range(1.0, None), "{e}");
}

#[test]
fn values_the_model_rejects_at_initialization_are_named() {
    // In the declared range, refused by Model::initialize.
    let cases: [(&[(&str, P)], &str); 5] = [
        (&[("J1m", P::Real(0.0))], "J1m"),
        (&[("Kc1", P::Real(2.0)), ("Fs1", P::Real(1.0))], "Fs1"),
        (&[("rtol", P::Real(0.1))], "rtol"),
        (&[("m1", P::Real(1e16))], "m1"),
        (&[("r2", P::Integer(0))], "r2"),
    ];
    for (values, name) in cases {
        let e = refused::<Robot2R>(values);
        assert!(matches!(e.kind, E::Rejected { .. }), "{e}");
        assert_eq!(e.variable.as_deref(), Some(name), "{e}");
        let given = values.iter().find(|(n, _)| *n == name).unwrap();
        assert_eq!(e.value.as_ref(), Some(&given.1), "{e}");
    }
    let e = refused::<Vsc>(&[("tau_max", P::Integer(0))]);
    let E::Rejected { message } = &e.kind else {
        panic!("{e:?}")
    };
    assert!(message.contains("tau_max"), "{e}");
    assert_eq!(e.variable.as_deref(), Some("tau_max"));
    assert!(
        e.to_string().starts_with("VSC: tau_max = 0: rejected"),
        "{e}"
    );
    let e = refused::<PidFmu>(&[("Ki", P::Real(3.0)), ("tau_max", P::Real(0.0))]);
    assert_eq!(e.variable.as_deref(), Some("tau_max"), "{e}");
}

#[test]
fn fixed_parameters_are_refused_after_initialization() {
    let mut vsc = with_parameters::<Vsc>(&[]).unwrap();
    let e = refused_retune(&mut vsc, &[("order", P::Integer(2))]);
    assert_eq!(e.kind, E::FixedAfterInitialization, "{e}");
    assert!(e.to_string().contains("order = 2"), "{e}");
    let mut robot = with_parameters::<Robot2R>(&[]).unwrap();
    for name in ["m1", "eps1", "rtol"] {
        let e = refused_retune(&mut robot, &[(name, P::Real(0.01))]);
        assert_eq!(e.kind, E::FixedAfterInitialization, "{e}");
    }
}

#[test]
fn retunes_are_checked_and_all_or_nothing() {
    let mut vsc = with_parameters::<Vsc>(&[]).unwrap();
    let e = refused_retune(&mut vsc, &[("K", P::Real(-1.0))]);
    assert!(matches!(e.kind, E::OutOfRange { .. }), "{e}");
    let e = refused_retune(&mut vsc, &[("K", P::Real(5.0)), ("c", P::Real(f64::NAN))]);
    assert_eq!(e.kind, E::NotFinite, "{e}");
    // Rejected by Model::retune: the old tau_max is kept, and K set with it too.
    let e = refused_retune(&mut vsc, &[("K", P::Real(5.0)), ("tau_max", P::Real(0.0))]);
    assert!(matches!(e.kind, E::Rejected { .. }), "{e}");
    assert_eq!(e.variable.as_deref(), Some("tau_max"), "{e}");
    let e = refused_retune(&mut vsc, &[("K", P::Real(5.0)), ("tau", P::Real(1.0))]);
    assert!(matches!(e.kind, E::NotAParameter { .. }), "{e}");
    let mut pid = with_parameters::<PidFmu>(&[]).unwrap();
    let e = refused_retune(&mut pid, &[("tau_max", P::Real(0.0))]);
    assert!(matches!(e.kind, E::Rejected { .. }), "{e}");
    let e = refused_retune(&mut pid, &[("Kq", P::Real(0.0))]);
    assert!(matches!(e.kind, E::UnknownName { .. }), "{e}");
}

#[test]
fn accepted_values_are_set_and_initialized() {
    let vsc = with_parameters::<Vsc>(&[
        ("order", P::Integer(2)),
        // An Integer for a Real, as `K = 10` in TOML.
        ("K", P::Integer(20)),
        ("tau_max", P::Real(3.5)),
        ("omega_n", 4.0.into()),
    ])
    .unwrap();
    assert_eq!(vsc.params.order.code(), 2);
    assert_eq!(
        (vsc.params.k, vsc.params.tau_max, vsc.params.omega_n),
        (20.0, 3.5, 4.0)
    );
    let robot = with_parameters::<Robot2R>(&[
        ("m1", P::Real(2.0)),
        ("model1", P::Integer(2)),
        ("decoupled", P::Boolean(true)),
        ("eps1", P::Real(1.0)),
        ("max_steps", P::Integer(500)),
    ])
    .unwrap();
    assert!(robot.robot.is_some(), "initialized: the arm exists");
    assert_eq!(robot.params.m1, 2.0);
    assert_eq!(robot.params.solver.max_steps, 500);
    // The same value twice: the last wins, as with fmi2SetReal.
    let pid = with_parameters::<PidFmu>(&[("Kp", P::Real(1.0)), ("Kp", P::Real(2.0))]).unwrap();
    assert_eq!(pid.params.kp, 2.0);

    let mut vsc = vsc;
    retune(&mut vsc, &[("K", P::Integer(7)), ("c", P::Real(-1.0))]).unwrap();
    assert_eq!((vsc.params.k, vsc.params.c), (7.0, -1.0));
    retune(&mut vsc, &[]).unwrap();
    let mut pid = pid;
    retune(&mut pid, &[("Kd", P::Real(0.25))]).unwrap();
    assert_eq!(pid.params.kd, 0.25);
}

#[test]
fn the_parameter_list_comes_from_the_table() {
    let list = parameters::list::<Vsc>();
    let names: Vec<&str> = list.iter().map(|p| p.name).collect();
    assert_eq!(names, ["order", "K", "tau_max", "c", "xi", "omega_n"]);
    let k = &list[1];
    assert_eq!((k.kind, k.start.clone()), (Kind::Real, P::Real(10.0)));
    assert_eq!(
        (k.min, k.max, k.unit),
        (Some(0.0), None, Some("N.m/(rad/s^order)"))
    );
    assert_eq!(k.variability, Variability::Tunable);
    assert_eq!(list[0].variability, Variability::Fixed);
    assert_eq!(list[0].start, P::Integer(1));
    let line = k.to_string();
    assert!(!line.contains('\n'), "{line}");
    assert!(
        line.starts_with("K: Real = 10 in [0, inf] N.m/(rad/s^order), tunable: "),
        "{line}"
    );
    for p in parameters::list::<Robot2R>() {
        let var = Robot2R::variables()
            .iter()
            .find(|v| v.name == p.name)
            .unwrap();
        assert_eq!(var.causality, Causality::Parameter);
        assert_eq!((p.kind, p.min, p.max), (var.value.kind(), var.min, var.max));
    }
    let n = Robot2R::variables()
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .count();
    assert_eq!(parameters::list::<Robot2R>().len(), n);
}

// --- the helper and the C ABI agree ------------------------------------------------------

/// Sets `values` one by one through the C ABI (fmi2SetReal for a Real variable, also for
/// an Integer value as the helper converts it; fmi2SetInteger/Boolean/String otherwise),
/// before initialization or, with `stepping`, after it; then exits initialization mode.
/// Whether every call returned fmi2OK.
fn abi_accepts<M: Model>(values: &[(&str, P)], stepping: bool) -> bool {
    let fmu = Fmu::<M>::new("params");
    assert_eq!(fmu.setup(0.0), OK);
    assert_eq!(fmu.enter_init(), OK);
    if stepping {
        assert_eq!(fmu.exit_init(), OK, "{:?}", fmu.logs());
    }
    let mut ok = true;
    for (name, value) in values {
        let var = M::variables().iter().find(|v| v.name == *name).unwrap();
        let status = match (value, &var.value) {
            (P::Real(x), _) => fmu.set_real(name, *x),
            (P::Integer(i), Value::Real(_)) => fmu.set_real(name, f64::from(*i)),
            (P::Integer(i), _) => fmu.set_integer(name, *i),
            (P::Boolean(b), _) => fmu.set_boolean(name, *b),
            (P::String(s), _) => fmu.set_string(name, s),
        };
        ok &= status == OK;
    }
    if !stepping {
        ok &= fmu.exit_init() == OK;
    }
    ok
}

fn same_verdicts<M: Model>(cases: &[Vec<(&str, P)>]) {
    for values in cases {
        let helper = with_parameters::<M>(values);
        assert_eq!(
            helper.is_ok(),
            abi_accepts::<M>(values, false),
            "{} before initialization {values:?}: helper {:?}",
            M::info().model_identifier,
            helper.err().map(|e| e.to_string())
        );
        let mut model = with_parameters::<M>(&[]).unwrap();
        let helper = retune(&mut model, values);
        assert_eq!(
            helper.is_ok(),
            abi_accepts::<M>(values, true),
            "{} while stepping {values:?}: helper {:?}",
            M::info().model_identifier,
            helper.err().map(|e| e.to_string())
        );
    }
}

#[test]
fn the_helper_and_the_c_abi_accept_and_refuse_the_same_values() {
    let one = |name, v: P| vec![(name, v)];
    let mut vsc = vec![
        vec![],
        one("order", P::Integer(2)),
        one("order", P::Integer(3)),
        one("order", P::Integer(0)),
        one("order", P::Real(2.0)),
        one("order", P::Boolean(true)),
        one("K", P::Integer(10)),
        one("K", P::Real(-1.0)),
        one("K", P::Real(1e16)),
        one("tau_max", P::Real(0.0)),
        one("tau_max", P::Real(f64::INFINITY)),
        one("c", P::Real(f64::NAN)),
        one("xi", P::String("1".into())),
        one("tau", P::Real(1.0)),
        vec![("K", P::Real(5.0)), ("tau_max", P::Real(0.0))],
        vec![("K", P::Real(5.0)), ("tau_max", P::Real(2.0))],
    ];
    for x in [-1e300, -1.0, 0.0, 0.5, 3.0, 1e15, 2e15] {
        vsc.push(one("omega_n", P::Real(x)));
        vsc.push(one("tau_max", P::Real(x)));
    }
    same_verdicts::<Vsc>(&vsc);
    same_verdicts::<PidFmu>(&[
        vec![],
        one("Kp", P::Real(3.0)),
        one("Ki", P::Real(f64::NAN)),
        one("tau_max", P::Real(0.0)),
        one("tau_max", P::Real(-2.0)),
        one("tau_max", P::Integer(4)),
        one("tau", P::Real(0.0)),
    ]);
    same_verdicts::<Robot2R>(&[
        vec![],
        one("J1m", P::Real(-0.1)),
        one("J1m", P::Real(0.0)),
        one("J1m", P::Real(0.02)),
        one("eps1", P::Real(1.5)),
        one("eps1", P::Real(1.0)),
        one("model2", P::Integer(3)),
        one("model2", P::Integer(4)),
        one("decoupled", P::Boolean(true)),
        one("decoupled", P::Integer(1)),
        one("max_steps", P::Integer(0)),
        one("rtol", P::Real(0.1)),
        one("m1", P::Real(1e16)),
        one("q1", P::Real(0.0)),
        vec![("Kc1", P::Real(2.0)), ("Fs1", P::Real(1.0))],
    ]);
}
