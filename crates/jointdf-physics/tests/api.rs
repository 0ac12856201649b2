//! Parameter validation, errors, budget, determinism and serde.

use jointdf_physics::{AdvanceError, JointModel, ParamError, Robot, RobotParams};

fn set(p: &mut RobotParams, name: &str, v: f64) {
    match name {
        "m1" => p.m1 = v,
        "m2" => p.m2 = v,
        "r1" => p.r1 = v,
        "r2" => p.r2 = v,
        "J1m" => p.j1m = v,
        "J2m" => p.j2m = v,
        "J1g" => p.j1g = v,
        "J2g" => p.j2g = v,
        "g" => p.g = v,
        "Kc1" => p.joints[0].kc = v,
        "Kc2" => p.joints[1].kc = v,
        "Bv1" => p.joints[0].bv = v,
        "Bv2" => p.joints[1].bv = v,
        "Fs1" => p.joints[0].fs = v,
        "Fs2" => p.joints[1].fs = v,
        "h1" => p.joints[0].h = v,
        "h2" => p.joints[1].h = v,
        "eps1" => p.joints[0].eps = v,
        "eps2" => p.joints[1].eps = v,
        "Km1" => p.joints[0].km = v,
        "Km2" => p.joints[1].km = v,
        "Bm1" => p.joints[0].bm = v,
        "Bm2" => p.joints[1].bm = v,
        "q1_0" => p.q0[0] = v,
        "q2_0" => p.q0[1] = v,
        "dq1_0" => p.dq0[0] = v,
        "dq2_0" => p.dq0[1] = v,
        "rtol" => p.solver.rtol = v,
        "atol" => p.solver.atol = v,
        "h_max" => p.solver.h_max = v,
        _ => panic!("unknown {name}"),
    }
}

const ALL: [&str; 30] = [
    "m1", "m2", "r1", "r2", "J1m", "J2m", "J1g", "J2g", "g", "Kc1", "Kc2", "Bv1", "Bv2", "Fs1",
    "Fs2", "h1", "h2", "eps1", "eps2", "Km1", "Km2", "Bm1", "Bm2", "q1_0", "q2_0", "dq1_0",
    "dq2_0", "rtol", "atol", "h_max",
];

fn check(name: &str, v: f64) -> ParamError {
    let mut p = RobotParams::default();
    set(&mut p, name, v);
    let e = p.validate().expect_err(&format!("{name} = {v} accepted"));
    assert_eq!(e.name, name, "{name} = {v}: {e}");
    assert!(e.message.contains(name), "{}", e.message);
    let e2 = Robot::new(p).expect_err("Robot::new accepted it");
    assert_eq!(e2.name, name);
    e
}

#[test]
fn defaults_are_valid_and_match_the_tables() {
    let p = RobotParams::default();
    assert!(p.validate().is_ok());
    assert_eq!((p.m1, p.m2, p.r1, p.r2), (0.5, 6.25, 1.0, 0.8));
    assert_eq!((p.j1m, p.j2m, p.j1g, p.j2g, p.g), (1.0, 1.0, 4.0, 4.0, 0.0));
    for j in &p.joints {
        assert_eq!(j.model, JointModel::Rigid);
        assert_eq!(
            (j.kc, j.bv, j.fs, j.h, j.eps, j.km, j.bm),
            (5.0, 0.5, 5.0, 0.018, 0.8, 2e4, 1e2)
        );
    }
    assert_eq!((p.q0, p.dq0, p.decoupled), ([0.0; 2], [0.0; 2], false));
    assert_eq!(
        (p.solver.rtol, p.solver.atol, p.solver.max_steps),
        (1e-8, 1e-10, 100_000)
    );
}

#[test]
fn every_non_finite_parameter_is_rejected_by_name() {
    for name in ALL {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            check(name, v);
        }
    }
}

#[test]
fn out_of_range_parameters_are_rejected_by_name() {
    for name in [
        "m1", "m2", "r1", "r2", "J1m", "J2m", "J1g", "J2g", "Km1", "Km2", "atol", "h_max",
    ] {
        check(name, 0.0);
        check(name, -1.0);
    }
    for name in ["Kc1", "Kc2", "Bv1", "Bv2", "h1", "h2", "Bm1", "Bm2"] {
        check(name, -1e-3);
    }
    let e = check("eps2", 1.5);
    assert_eq!(e.message, "eps2 = 1.5 is outside [0, 1]");
    check("eps1", -0.1);
    check("Fs1", 4.0); // below Kc1 = 5
    check("Fs2", -1.0);
    check("rtol", 0.0);
    check("rtol", 0.1);
    check("rtol", -1e-6);
    let mut p = RobotParams::default();
    p.solver.max_steps = 0;
    assert_eq!(p.validate().unwrap_err().name, "max_steps");
    // Edge values that are allowed.
    let mut p = RobotParams::default();
    for j in &mut p.joints {
        j.eps = 0.0;
        j.h = 0.0;
        j.kc = 0.0;
        j.fs = 0.0;
        j.bv = 0.0;
        j.bm = 0.0;
    }
    p.g = -9.81;
    p.q0 = [-3.0, 7.0];
    assert!(p.validate().is_ok());
    p.joints[1].eps = 1.0;
    assert!(p.validate().is_ok());
    // Display is one readable sentence.
    let e = check("m2", -2.0);
    assert_eq!(e.to_string(), "invalid parameter m2: m2 = -2 must be > 0");
}

#[test]
fn joint_model_codes_round_trip() {
    for m in [
        JointModel::Rigid,
        JointModel::Friction,
        JointModel::Backlash,
        JointModel::Flexible,
    ] {
        assert_eq!(JointModel::from_code(m.code()), Some(m));
    }
    assert_eq!(JointModel::Backlash.code(), 2);
    assert_eq!(JointModel::from_code(4), None);
    assert_eq!(JointModel::from_code(-1), None);
}

fn busy_arm() -> RobotParams {
    let mut p = RobotParams {
        g: 9.81,
        q0: [0.3, -0.2],
        dq0: [0.5, 1.0],
        ..RobotParams::default()
    };
    p.joints[0].model = JointModel::Friction;
    p.joints[0].fs = 6.0;
    p.joints[1].model = JointModel::Backlash;
    p
}

#[test]
fn budget_exhaustion_leaves_a_consistent_state() {
    let mut p = busy_arm();
    p.solver.max_steps = 3;
    p.solver.h_max = 1e-3;
    let mut robot = Robot::new(p).unwrap();
    let err = robot.advance(1.0, [1.0, 2.0]).unwrap_err();
    match err {
        AdvanceError::Budget { t_reached, steps } => {
            assert_eq!(steps, 3);
            assert!(t_reached > 0.0 && t_reached < 1.0, "{t_reached}");
            assert_eq!(robot.time(), t_reached);
        }
        e => panic!("{e:?}"),
    }
    assert!(err.to_string().contains("budget"));
    let o = robot.outputs([1.0, 2.0]);
    let all = [o.q, o.dq, o.ddq, o.qm, o.dqm].concat();
    assert!(all.iter().all(|v| v.is_finite()) && o.energy.is_finite());
    // It can go on from there, call after call.
    let t0 = robot.time();
    let _ = robot.advance(1.0, [1.0, 2.0]);
    assert!(robot.time() > t0);
}

#[test]
fn non_finite_inputs_are_errors_not_nan_states() {
    let mut robot = Robot::new(busy_arm()).unwrap();
    robot.advance(0.1, [1.0, 2.0]).unwrap();
    let before = robot.clone();
    for (t, tau) in [
        (0.2, [f64::NAN, 0.0]),
        (0.2, [0.0, f64::INFINITY]),
        (f64::NAN, [0.0, 0.0]),
    ] {
        let e = robot.advance(t, tau).unwrap_err();
        assert_eq!(e, AdvanceError::NonFinite { t: 0.1 });
        assert_eq!(robot, before);
    }
    // t_end in the past: nothing happens.
    robot.advance(0.05, [1.0, 2.0]).unwrap();
    assert_eq!(robot, before);
    // An absurd torque blows the state up: the call fails, the state stays finite.
    let p = RobotParams {
        dq0: [1.0, 1.0],
        ..RobotParams::default()
    };
    let mut robot = Robot::new(p).unwrap();
    let r = robot.advance(1.0, [1e300, -1e300]);
    assert!(r.is_err(), "{r:?}");
    let o = robot.outputs([0.0; 2]);
    assert!(o.q.iter().chain(&o.dq).all(|v| v.is_finite()), "{o:?}");
    assert!(robot.time() < 1.0);
}

#[test]
fn clones_and_serde_round_trips_are_bit_identical() {
    let mut a = Robot::new(busy_arm()).unwrap();
    let torque = |k: usize| {
        [
            8.0 * (k as f64 * 0.01).sin(),
            10.0 * (k as f64 * 0.003).cos(),
        ]
    };
    for k in 1..=500 {
        a.advance(k as f64 * 1e-3, torque(k)).unwrap();
    }
    let mut b = a.clone();
    let bytes = postcard::to_allocvec(&a).unwrap();
    let mut c: Robot = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(c, a);
    for k in 501..=3000 {
        a.advance(k as f64 * 1e-3, torque(k)).unwrap();
        b.advance(k as f64 * 1e-3, torque(k)).unwrap();
        c.advance(k as f64 * 1e-3, torque(k)).unwrap();
        let (oa, ob, oc) = (
            a.outputs(torque(k)),
            b.outputs(torque(k)),
            c.outputs(torque(k)),
        );
        let bits = |o: &jointdf_physics::Outputs| {
            [o.q, o.dq, o.ddq, o.qm, o.dqm, [o.energy, 0.0]]
                .concat()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&oa), bits(&ob));
        assert_eq!(bits(&oa), bits(&oc));
        assert_eq!(oa.impacts, oc.impacts);
    }
    assert!(
        a.outputs([0.0; 2]).impacts[1] > 0,
        "the run should exercise the backlash"
    );
    assert_eq!(a, c);
}
