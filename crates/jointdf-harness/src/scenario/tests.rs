//! Scenario files: parsing, errors, the key list.

use super::*;

const GOOD: &str = r#"
stop_time = 2
step = 0.001
[robot]
decoupled = true
model2 = 1
q2_0 = 0.5
[joint1]
controller = "VSC"
[joint2]
controller = "PID"
parameters = { Kp = 40, tau_max = 10.0 }
reference = { type = "sinusoid", amplitude = 0.1, frequency = 2.0 }
"#;

#[test]
fn reads_a_scenario_with_lines() {
    let s = Scenario::from_toml(GOOD, Path::new("x.toml")).unwrap();
    assert_eq!(s.steps(), 2000);
    assert_eq!(s.robot["model2"], Value::Integer(1));
    assert_eq!(s.robot["decoupled"], Value::Boolean(true));
    assert_eq!(s.joints[1].parameters["Kp"], Value::Integer(40));
    assert_eq!(s.line_of("robot.q2_0"), Some(7));
    assert_eq!(s.line_of("joint2.parameters.Kp"), Some(12));
    assert_eq!(s.master, Master::GaussSeidel);
    assert_eq!(s.algebraic_loop, LoopMode::Resolve);
    assert_eq!(s.joints[0].reference, Reference::Constant { value: 0.0 });
}

#[test]
fn malformed_names_line_and_field() {
    let bad = GOOD.replace("step = 0.001", "step = 0.001\nstepp = 2");
    let e = Scenario::from_toml(&bad, Path::new("x.toml")).unwrap_err();
    let m = e.to_string();
    assert!(m.starts_with("x.toml:4:"), "{m}");
    assert!(m.contains("stepp"), "{m}");
    let bad = GOOD.replace("type = \"sinusoid\"", "type = \"sine\"");
    let m = Scenario::from_toml(&bad, Path::new("x.toml"))
        .unwrap_err()
        .to_string();
    assert!(m.starts_with("x.toml:13:"), "{m}");
    assert!(m.contains("sine"), "{m}");
}

#[test]
fn references_have_exact_derivatives() {
    let s = Reference::Sinusoid {
        offset: 0.1,
        amplitude: 0.2,
        frequency: 3.0,
        phase: 0.5,
    };
    let h = 1e-5;
    for t in [0.0, 0.3, 1.7] {
        let [q, dq, ddq] = s.at(t);
        let (qp, qm) = (s.at(t + h), s.at(t - h));
        assert!(((qp[0] - qm[0]) / (2.0 * h) - dq).abs() < 1e-8);
        assert!(((qp[1] - qm[1]) / (2.0 * h) - ddq).abs() < 1e-7);
        assert!((q - (0.1 + 0.2 * (3.0 * t + 0.5).sin())).abs() < 1e-15);
    }
    let r = Reference::Ramp {
        initial: 1.0,
        slope: 2.0,
        start: 1.0,
        stop: Some(2.0),
    };
    assert_eq!(r.at(0.5), [1.0, 0.0, 0.0]);
    assert_eq!(r.at(1.5), [2.0, 2.0, 0.0]);
    assert_eq!(r.at(3.0), [3.0, 0.0, 0.0]);
    let st = Reference::Step {
        initial: 0.0,
        final_value: 0.3,
        time: 0.1,
    };
    assert_eq!(st.at(0.05)[0], 0.0);
    assert_eq!(st.at(0.1)[0], 0.3);
}

#[test]
fn jacobi_defaults_to_plain_stepping_and_refuses_resolve() {
    let j = GOOD.replace("step = 0.001", "step = 0.001\nmaster = \"jacobi\"");
    let s = Scenario::from_toml(&j, Path::new("x.toml")).unwrap();
    assert_eq!(s.algebraic_loop, LoopMode::None);
    let j = j.replace(
        "master = \"jacobi\"",
        "master = \"jacobi\"\nloop = \"resolve\"",
    );
    assert!(Scenario::from_toml(&j, Path::new("x.toml")).is_err());
}

#[test]
fn stop_time_must_be_a_multiple_of_the_step() {
    let bad = GOOD.replace("stop_time = 2", "stop_time = 2.0005");
    let m = Scenario::from_toml(&bad, Path::new("x.toml"))
        .unwrap_err()
        .to_string();
    assert!(m.contains("not a multiple of step"), "{m}");
}

mod key_list_tests {
    use super::*;

    /// serde's refusal of an unknown key lists the fields of `RawScenario`: they are
    /// exactly `SCENARIO_KEYS`.
    #[test]
    fn scenario_keys_are_the_fields_of_the_scenario_file() {
        let e = toml::from_str::<RawScenario>("no_such_key = 1")
            .err()
            .unwrap();
        let msg = e.to_string();
        let listed: Vec<&str> = msg.split('`').skip(3).step_by(2).collect();
        let mut want = SCENARIO_KEYS.to_vec();
        let mut got = listed.clone();
        want.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, want, "{msg}");
    }
}
