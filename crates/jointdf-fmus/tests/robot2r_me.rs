//! Robot2R's Model Exchange methods through the `Model` trait: the state vector is the
//! table's (the states the derivative variables are derivatives of, in table order),
//! the derivatives are the derivative variables' values, slaved motor states are
//! ignored, and fmi2GetDirectionalDerivative agrees with central differences of the
//! derivatives and the Real outputs (not with itself).

use fmi2_export::{Events, Model, Value};
use jointdf_fmus::robot2r::Robot2R;

const STATES: [&str; 8] = [
    "q1", "q2", "dq1", "dq2", "qrel1", "qrel2", "dqrel1", "dqrel2",
];
const DERIVATIVES: [&str; 8] = [
    "dq1", "dq2", "ddq1", "ddq2", "dqrel1", "dqrel2", "ddqrel1", "ddqrel2",
];
const OUTPUTS: [&str; 11] = [
    "q1", "q2", "dq1", "dq2", "ddq1", "ddq2", "qm1", "qm2", "dqm1", "dqm2", "energy",
];

fn vr(name: &str) -> u32 {
    Robot2R::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}")) as u32
}

fn real(m: &Robot2R, name: &str) -> f64 {
    match &Robot2R::variables()[vr(name) as usize].value {
        Value::Real(a) => (a.get)(m),
        _ => panic!("{name} is no Real"),
    }
}

fn set_real(m: &mut Robot2R, name: &str, v: f64) {
    match &Robot2R::variables()[vr(name) as usize].value {
        Value::Real(a) => (a.set.expect("settable"))(m, v),
        _ => panic!("{name} is no Real"),
    }
}

/// An ME instance of joint models `models`, initialized, with torques `tau`, after
/// `steps` RK-free Euler-ish moves of the state (to leave the initial state).
fn instance(models: [i32; 2], tau: [f64; 2], g: f64) -> Robot2R {
    let mut m = Robot2R::new();
    for (j, code) in models.iter().enumerate() {
        match &Robot2R::variables()[vr(["model1", "model2"][j]) as usize].value {
            Value::Integer(a) => (a.set.expect("settable"))(&mut m, *code),
            _ => unreachable!(),
        }
    }
    set_real(&mut m, "g", g);
    set_real(&mut m, "q1_0", 0.3);
    set_real(&mut m, "q2_0", -0.7);
    set_real(&mut m, "dq1_0", 0.4);
    set_real(&mut m, "dq2_0", -0.2);
    set_real(&mut m, "tau1", tau[0]);
    set_real(&mut m, "tau2", tau[1]);
    m.initialize(0.0).unwrap();
    m.enter_model_exchange().unwrap();
    // Move the motors away from the links (separate motors only take it).
    let mut x = [0.0; 8];
    m.continuous_states(&mut x);
    x[4] += 0.004;
    x[5] -= 0.003;
    x[6] += 0.3;
    x[7] -= 0.2;
    m.set_continuous_states(&x).unwrap();
    m.update_outputs();
    m
}

#[test]
fn state_vector_is_the_tables_and_derivatives_are_its_derivative_variables() {
    let table: Vec<_> = Robot2R::variables()
        .iter()
        .filter_map(|v| v.derivative_of.map(|s| (v.name, s)))
        .collect();
    let want: Vec<_> = DERIVATIVES.iter().copied().zip(STATES).collect();
    assert_eq!(table, want);
    assert_eq!(
        Robot2R::model_exchange().unwrap().number_of_states,
        STATES.len()
    );
    for models in [[0, 0], [1, 2], [2, 3], [3, 1]] {
        let mut m = instance(models, [2.0, -1.0], 9.81);
        let (mut x, mut dx) = ([0.0; 8], [0.0; 8]);
        m.continuous_states(&mut x);
        m.derivatives(&mut dx).unwrap();
        for k in 0..8 {
            assert_eq!(
                x[k].to_bits(),
                real(&m, STATES[k]).to_bits(),
                "{models:?} {}",
                STATES[k]
            );
            assert_eq!(
                dx[k].to_bits(),
                real(&m, DERIVATIVES[k]).to_bits(),
                "{models:?} der {}",
                STATES[k]
            );
        }
        // Locked motors (rigid, friction) are slaved: their set values are ignored.
        // The motor outputs are the link's plus the relative states.
        for j in 0..2 {
            if models[j] <= 1 {
                assert_eq!(
                    (x[4 + j], x[6 + j]),
                    (0.0, 0.0),
                    "{models:?} joint {}",
                    j + 1
                );
            }
            let (qm, dqm) = (real(&m, ["qm1", "qm2"][j]), real(&m, ["dqm1", "dqm2"][j]));
            assert!((qm - (x[j] + x[4 + j])).abs() <= 1e-15 * (1.0 + qm.abs()));
            assert!((dqm - (x[2 + j] + x[6 + j])).abs() <= 1e-15 * (1.0 + dqm.abs()));
        }
        let mut z = [0.0; 4];
        m.event_indicators(&mut z).unwrap();
        assert!(z.iter().all(|&v| v >= 0.0), "{models:?}: settled, {z:?}");
        let up = m.event_update(&mut Events::default()).unwrap();
        assert!(!up.states_changed, "{models:?}: nothing to update");
    }
}

#[test]
fn directional_derivatives_match_central_differences() {
    let knowns: Vec<&str> = STATES.iter().copied().chain(["tau1", "tau2"]).collect();
    let unknowns: Vec<&str> = DERIVATIVES.iter().chain(&OUTPUTS).copied().collect();
    let mut worst: f64 = 0.0;
    for models in [[0, 0], [1, 1], [2, 2], [3, 3], [0, 3], [2, 1]] {
        for g in [0.0, 9.81] {
            let mut m = instance(models, [3.0, -2.0], g);
            let uvr: Vec<u32> = unknowns.iter().map(|n| vr(n)).collect();
            for &known in &knowns {
                let mut dd = vec![0.0; uvr.len()];
                m.directional_derivative(&uvr, &[vr(known)], &[1.0], &mut dd)
                    .unwrap();
                let h = 1e-6;
                let at = |v: f64| {
                    let mut w = m.clone();
                    if let Some(k) = STATES.iter().position(|&s| s == known) {
                        let mut x = [0.0; 8];
                        w.continuous_states(&mut x);
                        x[k] = v;
                        w.set_continuous_states(&x).unwrap();
                    } else {
                        set_real(&mut w, known, v);
                    }
                    w.update_outputs();
                    unknowns.iter().map(|n| real(&w, n)).collect::<Vec<_>>()
                };
                let x0 = real(&m, known);
                let (fp, fm) = (at(x0 + h), at(x0 - h));
                for (k, name) in unknowns.iter().enumerate() {
                    let fd = (fp[k] - fm[k]) / (2.0 * h);
                    let err = (fd - dd[k]).abs() / (1.0 + fd.abs());
                    worst = worst.max(err);
                    assert!(
                        err < 1e-6,
                        "{models:?} g {g}: d {name} / d {known} = {} vs {fd}",
                        dd[k]
                    );
                }
            }
        }
    }
    println!("worst relative deviation from central differences: {worst:e}");
}
