//! A Robot2R state restored from bytes (fmi2DeSerializeFMUstate) is checked down to the
//! arm's hybrid state and its integrator's memory (`Robot::validate`): a blob that
//! decodes but holds what no run reaches is refused with the reason, and what a run
//! reaches is accepted. The corrupt arms are made by editing the arm's serde form.

use fmi2_export::instance::{Instance, Typed};
use fmi2_export::state;
use jointdf_fmus::robot2r::Robot2R;
use jointdf_physics::robot::Robot;

const GUID: &str = "restore-check";

/// Robot2R with a friction joint 1 and a backlash joint 2, stepped 50 times.
fn stepped() -> Instance<Robot2R> {
    let mut i = Instance::<Robot2R>::new("restore", false);
    let vr = |name: &str| {
        <Robot2R as fmi2_export::Model>::variables()
            .iter()
            .position(|v| v.name == name)
            .unwrap() as u32
    };
    i.set(
        "fmi2SetInteger",
        &[vr("model1"), vr("model2")],
        &[1, 2],
        |&v| Typed::Integer(v),
    )
    .unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.set_real("fmi2SetReal", &[vr("tau1"), vr("tau2")], &[2.0, -1.5])
        .unwrap();
    i.exit_initialization_mode().unwrap();
    for k in 0..50 {
        i.do_step(k as f64 * 1e-3, 1e-3).unwrap();
    }
    i
}

/// The blob of `i`'s state with its arm replaced by `edit` of the arm's JSON form.
fn blob_with(i: &Instance<Robot2R>, edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let mut snapshot = i.snapshot().unwrap();
    let robot = snapshot.model.robot.as_ref().unwrap();
    let mut json = serde_json::to_value(robot).unwrap();
    edit(&mut json);
    snapshot.model.robot = Some(serde_json::from_value::<Robot>(json).unwrap());
    state::encode(&snapshot, GUID).unwrap()
}

#[test]
fn restored_arms_are_checked() {
    let i = stepped();
    // unchanged: accepted, and the restored instance steps on like the original
    let ok = blob_with(&i, |_| {});
    let restored = state::decode::<Robot2R>(&ok, GUID).unwrap();
    let mut j = Instance::<Robot2R>::new("restored", false);
    j.restore(&restored).unwrap();
    let mut i = i;
    i.do_step(0.05, 1e-3).unwrap();
    j.do_step(0.05, 1e-3).unwrap();
    assert_eq!(
        serde_json::to_value(i.snapshot().unwrap().model.robot).unwrap(),
        serde_json::to_value(j.snapshot().unwrap().model.robot).unwrap()
    );

    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, Edit); 5] = [
        ("mode Stuck is impossible for a Backlash joint", |r| {
            r["hy"]["modes"][1] = "Stuck".into()
        }),
        ("event_samples 1000000000", |r| {
            r["solver"]["event_samples"] = 1_000_000_000.into()
        }),
        ("previous error", |r| r["solver"]["err_old"] = 7.0.into()),
        ("next step size", |r| r["solver"]["h_next"] = (-1.0).into()),
        ("step cap", |r| r["hy"]["cap"] = 0.0.into()),
    ];
    for (needle, edit) in cases {
        let e = state::decode::<Robot2R>(&blob_with(&i, edit), GUID)
            .map(|_| ())
            .unwrap_err();
        assert!(e.contains(needle), "{needle}: {e}");
    }
}
