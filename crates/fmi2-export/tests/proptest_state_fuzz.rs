//! Fuzzing of fmi2DeSerializeFMUstate on the three shipped models (a proptest harness:
//! `cargo fuzz` needs a nightly toolchain), through the generic C ABI functions.
//!
//! Inputs: random bytes; valid blobs (saved in every state an instance can be in, with
//! several joint models) mutated without fixing the checksum (truncations, bit flips,
//! changed length fields, appended bytes): all must be refused with a message; and valid
//! blobs whose payload is replaced or mutated with the payload length and the checksum
//! fixed up ("resealed"): those may be accepted or refused, but never panic, and an
//! accepted state must not give an instance that later panics, hangs, or returns a
//! non-finite value with fmi2OK. Every case runs on its own thread with a time bound.
#![allow(unsafe_code)]

mod proptest_common;

use fmi2_export::state::fnv1a64;
use fmi2_export::{Causality, Model, Value};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};
use proptest::prelude::*;
use proptest_common::{DISCARD, ERROR, Fmu, OK};

/// How to bring a model into interesting states.
trait Drive: Model + Send {
    /// Sets parameters and inputs of variant `k` (called before initialization).
    fn configure(f: &Fmu<Self>, k: usize);
    const VARIANTS: usize;
}

impl Drive for Vsc {
    fn configure(f: &Fmu<Self>, k: usize) {
        assert_eq!(f.set_integer("order", 1 + (k % 2) as i32), OK);
        assert_eq!(f.set_real("q_ref", 0.2), OK);
        assert_eq!(f.set_real("q", -0.1 * k as f64), OK);
        assert_eq!(f.set_real("ddq", 3.0), OK);
    }
    const VARIANTS: usize = 2;
}

impl Drive for PidFmu {
    fn configure(f: &Fmu<Self>, k: usize) {
        assert_eq!(f.set_real("q_ref", 0.3 + k as f64), OK);
        assert_eq!(f.set_real("dq", 0.5), OK);
    }
    const VARIANTS: usize = 2;
}

impl Drive for Robot2R {
    fn configure(f: &Fmu<Self>, k: usize) {
        // rigid/flexible, backlash/friction: every hybrid mode kind is in some blob
        let (m1, m2) = [(0, 3), (2, 1), (1, 2)][k % 3];
        assert_eq!(f.set_integer("model1", m1), OK);
        assert_eq!(f.set_integer("model2", m2), OK);
        assert_eq!(f.set_real("tau1", 3.0), OK);
        assert_eq!(f.set_real("tau2", -2.0), OK);
        assert_eq!(f.set_real("dq2_0", 0.5), OK);
    }
    const VARIANTS: usize = 3;
}

/// Valid blobs of model `M`: instantiated, in initialization mode, stepping (after a
/// few steps), terminated, and (Robot2R) after a discarded step.
fn valid_blobs<M: Drive>() -> Vec<Vec<u8>> {
    let mut blobs = Vec::new();
    for k in 0..M::VARIANTS {
        let f = Fmu::<M>::new("blobs");
        M::configure(&f, k);
        blobs.push(f.state_bytes());
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter_init(), OK);
        blobs.push(f.state_bytes());
        assert_eq!(f.exit_init(), OK, "{:?}", f.logs());
        for i in 0..30 {
            assert_eq!(f.step(i as f64 * 1e-2, 1e-2), OK, "{:?}", f.logs());
        }
        blobs.push(f.state_bytes());
        assert_eq!(f.terminate(), OK);
        blobs.push(f.state_bytes());
    }
    if M::info().model_identifier == "Robot2R" {
        let f = Fmu::<M>::new("blobs");
        M::configure(&f, 1);
        assert_eq!(f.set_integer("max_steps", 3), OK);
        assert_eq!(f.init(0.0), OK);
        assert_eq!(f.step(0.0, 1.0), DISCARD);
        blobs.push(f.state_bytes());
    }
    blobs
}

/// Offsets of the fields of a blob (see `fmi2_export::state`): the payload length field
/// and the payload.
fn layout(b: &[u8]) -> (usize, usize, usize) {
    let n = u16::from_le_bytes([b[12], b[13]]) as usize;
    let g = 14 + n;
    let m = u16::from_le_bytes([b[g], b[g + 1]]) as usize;
    let plen_at = g + 2 + m;
    let plen = u64::from_le_bytes(b[plen_at..plen_at + 8].try_into().unwrap()) as usize;
    (plen_at, plen_at + 8, plen)
}

/// A blob with `payload` in place of the original one, with length and checksum fixed.
fn reseal(b: &[u8], payload: &[u8]) -> Vec<u8> {
    let (plen_at, p0, _) = layout(b);
    let mut out = b[..plen_at].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    let _ = p0;
    out
}

#[derive(Clone, Debug)]
enum Corrupt {
    Truncate(usize),
    FlipBit(usize, u8),
    Append(Vec<u8>),
    /// Field 0: model identifier length, 1: GUID length, 2: payload length.
    Length(u8, u64),
    Overwrite(usize, Vec<u8>),
}

fn corrupt() -> impl Strategy<Value = Corrupt> {
    prop_oneof![
        any::<usize>().prop_map(Corrupt::Truncate),
        (any::<usize>(), 0u8..8).prop_map(|(p, b)| Corrupt::FlipBit(p, b)),
        prop::collection::vec(any::<u8>(), 1..16).prop_map(Corrupt::Append),
        (0u8..3, prop_oneof![any::<u64>(), 0u64..600]).prop_map(|(f, v)| Corrupt::Length(f, v)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..24))
            .prop_map(|(p, b)| Corrupt::Overwrite(p, b)),
    ]
}

/// Applies `c` to `b`; `None` if it happens to change nothing.
fn apply(b: &[u8], c: &Corrupt) -> Option<Vec<u8>> {
    let mut out = b.to_vec();
    match c {
        Corrupt::Truncate(n) => out.truncate(n % b.len()),
        Corrupt::FlipBit(p, bit) => out[p % b.len()] ^= 1 << bit,
        Corrupt::Append(x) => out.extend_from_slice(x),
        Corrupt::Length(field, v) => {
            let (plen_at, _, _) = layout(b);
            let g = 14 + u16::from_le_bytes([b[12], b[13]]) as usize;
            match field {
                0 => out[12..14].copy_from_slice(&(*v as u16).to_le_bytes()),
                1 => out[g..g + 2].copy_from_slice(&(*v as u16).to_le_bytes()),
                _ => out[plen_at..plen_at + 8].copy_from_slice(&v.to_le_bytes()),
            }
        }
        Corrupt::Overwrite(p, x) => {
            let p = p % b.len();
            for (i, &byte) in x.iter().enumerate() {
                if let Some(slot) = out.get_mut(p + i) {
                    *slot = byte;
                }
            }
        }
    }
    (out != b).then_some(out)
}

#[derive(Clone, Debug)]
enum Garble {
    /// Bit flips at (position, bit) in the payload.
    Flips(Vec<(usize, u8)>),
    /// Bytes overwritten from a position.
    Bytes(usize, Vec<u8>),
    /// A payload of random bytes.
    Random(Vec<u8>),
    /// The payload cut at, or extended by, some bytes.
    Resize(usize, Vec<u8>),
    /// The head of one blob's payload with the tail of another's.
    Splice(usize, usize, usize),
    /// One f64-sized window of the payload set to a special value.
    Special(usize, u8),
}

fn garble() -> impl Strategy<Value = Garble> {
    prop_oneof![
        3 => prop::collection::vec((any::<usize>(), 0u8..8), 1..6).prop_map(Garble::Flips),
        2 => (any::<usize>(), prop::collection::vec(any::<u8>(), 1..12)).prop_map(|(p, b)| Garble::Bytes(p, b)),
        1 => prop::collection::vec(any::<u8>(), 0..400).prop_map(Garble::Random),
        1 => (any::<usize>(), prop::collection::vec(any::<u8>(), 0..8)).prop_map(|(p, b)| Garble::Resize(p, b)),
        1 => (any::<usize>(), any::<usize>(), any::<usize>()).prop_map(|(a, b, c)| Garble::Splice(a, b, c)),
        3 => (any::<usize>(), any::<u8>()).prop_map(|(p, k)| Garble::Special(p, k)),
    ]
}

fn garbled(blobs: &[Vec<u8>], i: usize, g: &Garble) -> Vec<u8> {
    let b = &blobs[i % blobs.len()];
    let (_, p0, plen) = layout(b);
    let payload = &b[p0..p0 + plen];
    let mut p = payload.to_vec();
    match g {
        Garble::Flips(flips) => {
            for &(pos, bit) in flips {
                p[pos % plen] ^= 1 << bit;
            }
        }
        Garble::Bytes(pos, x) => {
            let pos = pos % plen;
            for (k, &byte) in x.iter().enumerate() {
                if let Some(s) = p.get_mut(pos + k) {
                    *s = byte;
                }
            }
        }
        Garble::Random(x) => p = x.clone(),
        Garble::Resize(n, extra) => {
            p.truncate(n % (plen + 1));
            p.extend_from_slice(extra);
        }
        Garble::Splice(j, cut1, cut2) => {
            let other = &blobs[j % blobs.len()];
            let (_, q0, qlen) = layout(other);
            let q = &other[q0..q0 + qlen];
            p.truncate(cut1 % (plen + 1));
            p.extend_from_slice(&q[cut2 % (qlen + 1)..]);
        }
        Garble::Special(pos, k) => {
            let v: f64 = [
                f64::NAN,
                f64::INFINITY,
                -1e300,
                1e300,
                -0.0,
                5e-324,
                -1.0,
                1e15,
            ][(*k % 8) as usize];
            let pos = pos % plen;
            for (j, byte) in v.to_le_bytes().iter().enumerate() {
                if let Some(s) = p.get_mut(pos + j) {
                    *s = *byte;
                }
            }
        }
    }
    reseal(b, &p)
}

/// Deserializes `bytes`; if accepted, sets it into a fresh instance and uses it: every
/// read that returns fmi2OK is finite, steps end in OK, Discard or Error, nothing panics,
/// and fmi2Reset recovers a working instance. Returns whether the blob was accepted.
fn exercise<M: Drive>(bytes: Vec<u8>) -> Result<bool, String> {
    let f = Fmu::<M>::new("fuzz");
    let s = f.load_bytes(&bytes);
    let logs = f.logs();
    if Fmu::<M>::panicked(&logs) {
        return Err(format!("deserialization panicked: {logs:?}"));
    }
    if s != OK {
        if s != ERROR || !logs.iter().any(|(l, _)| *l == log::Level::Error) {
            return Err(format!("refused with status {s} and logs {logs:?}"));
        }
        return Ok(false);
    }
    let vars = M::variables();
    let by_type = |t: &str| -> Vec<u32> {
        (0..vars.len() as u32)
            .filter(|&i| vars[i as usize].value.type_name() == t)
            .collect()
    };
    let (reals, ints, bools) = (by_type("Real"), by_type("Integer"), by_type("Boolean"));
    let read_all = |when: &str| -> Result<(), String> {
        let mut x = vec![0.0; reals.len()];
        if f.get_reals(&reals, &mut x) == OK
            && let Some(i) = x.iter().position(|v| !v.is_finite())
        {
            return Err(format!(
                "{when}: {} = {} returned with fmi2OK",
                vars[reals[i] as usize].name, x[i]
            ));
        }
        let mut n = vec![0; ints.len()];
        f.get_integers(&ints, &mut n);
        let mut b = vec![0; bools.len()];
        f.get_booleans(&bools, &mut b);
        if let Ok(t) = f.time()
            && !t.is_finite()
        {
            return Err(format!("{when}: lastSuccessfulTime = {t} with fmi2OK"));
        }
        Ok(())
    };
    read_all("after restoring")?;
    // set every input to a moderate value and step a few times from the state's time
    let inputs: Vec<u32> = (0..vars.len() as u32)
        .filter(|&i| {
            vars[i as usize].causality == Causality::Input
                && matches!(vars[i as usize].value, Value::Real(_))
        })
        .collect();
    f.set_reals(&inputs, &vec![0.1; inputs.len()]);
    for k in 0..5 {
        let Ok(t) = f.time() else { break };
        let s = f.step(t, 1e-3);
        if ![OK, DISCARD, ERROR].contains(&s) {
            return Err(format!("step {k}: status {s}"));
        }
        read_all(&format!("after step {k} (status {s})"))?;
        if s != OK {
            break;
        }
    }
    let logs = f.logs();
    if Fmu::<M>::panicked(&logs) {
        return Err(format!("a restored state panicked later: {logs:?}"));
    }
    // the instance recovers
    if f.reset() != OK || f.init(0.0) != OK || f.step(0.0, 1e-3) != OK {
        return Err(format!("no recovery by fmi2Reset: {:?}", f.logs()));
    }
    Ok(true)
}

/// `exercise` on its own thread, bounded in time.
fn bounded<M: Drive>(bytes: Vec<u8>) -> Result<bool, String> {
    proptest_common::within(20, "a deserialized state", move || exercise::<M>(bytes))
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1024),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

macro_rules! fuzz_model {
    ($m:ty, $random:ident, $corrupt:ident, $reseal:ident, $roundtrip:ident) => {
        proptest! {
            #![proptest_config(config())]

            #[test]
            fn $random(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
                prop_assert_eq!(bounded::<$m>(bytes), Ok(false));
            }

            #[test]
            fn $corrupt(i in any::<usize>(), c in corrupt()) {
                let blobs = valid_blobs::<$m>();
                if let Some(bad) = apply(&blobs[i % blobs.len()], &c) {
                    prop_assert_eq!(bounded::<$m>(bad), Ok(false), "{:?}", c);
                }
            }

            #[test]
            fn $reseal(i in any::<usize>(), g in garble()) {
                let blobs = valid_blobs::<$m>();
                let r = bounded::<$m>(garbled(&blobs, i, &g));
                prop_assert!(r.is_ok(), "{:?}: {:?}", g, r);
            }
        }

        #[test]
        fn $roundtrip() {
            // every valid blob is accepted and re-serializes to the same bytes
            for b in valid_blobs::<$m>() {
                let f = Fmu::<$m>::new("roundtrip");
                assert_eq!(f.load_bytes(&b), OK, "{:?}", f.logs());
                assert!(f.state_bytes() == b, "re-serialization differs");
                assert_eq!(bounded::<$m>(b), Ok(true));
            }
        }
    };
}

fuzz_model!(
    Vsc,
    vsc_random_bytes,
    vsc_corrupt_blobs,
    vsc_resealed_garbage,
    vsc_valid_blobs_round_trip
);
fuzz_model!(
    PidFmu,
    pid_random_bytes,
    pid_corrupt_blobs,
    pid_resealed_garbage,
    pid_valid_blobs_round_trip
);
fuzz_model!(
    Robot2R,
    robot2r_random_bytes,
    robot2r_corrupt_blobs,
    robot2r_resealed_garbage,
    robot2r_valid_blobs_round_trip
);

// ----------------------------------------------------------- regression tests
// Blobs with a valid checksum whose payload decodes to a state no instance can be in.
// Before the fix they were accepted, and the instance then returned NaN with fmi2OK
// (found by the `*_resealed_garbage` properties).

use fmi2_export::instance::{Interface, Phase, Snapshot};

fn sealed<M: Model>(snapshot: &Snapshot<M>) -> Vec<u8> {
    fmi2_export::state::encode(snapshot, &fmi2_export::description::guid::<M>()).unwrap()
}

fn stepping<M: Model>(model: M) -> Snapshot<M> {
    Snapshot {
        interface: Interface::CoSimulation,
        phase: Phase::StepComplete,
        time: 1.0,
        start_time: 0.0,
        stop_time: None,
        last_successful_time: 1.0,
        model,
    }
}

/// Deserializing `blob` is refused with a message containing `why`.
fn refused<M: Model>(blob: &[u8], why: &str) {
    let f = Fmu::<M>::new("regression");
    assert_eq!(f.load_bytes(blob), ERROR);
    let logs = f.logs();
    assert!(logs.iter().any(|(_, m)| m.contains(why)), "{why}: {logs:?}");
}

#[test]
fn regression_a_sealed_state_with_nan_parameters_or_times_is_refused() {
    let mut vsc = Vsc::new();
    vsc.params.tau_max = f64::NAN;
    refused::<Vsc>(&sealed(&stepping(vsc)), "\"tau_max\" = NaN");
    let mut vsc = Vsc::new();
    vsc.reference[0] = f64::INFINITY;
    refused::<Vsc>(&sealed(&stepping(vsc)), "\"q_ref\" = inf");
    let mut s = stepping(Vsc::new());
    s.time = f64::NAN;
    refused::<Vsc>(&sealed(&s), "must be finite");
    let mut s = stepping(Vsc::new());
    s.last_successful_time = 2.0; // after the time
    refused::<Vsc>(&sealed(&s), "before");
    // a parameter initialisation refuses (tau_max = 0) in a stepping state
    let mut vsc = Vsc::new();
    vsc.params.tau_max = 0.0;
    refused::<Vsc>(&sealed(&stepping(vsc)), "tau_max");
    // ... but the same before initialisation is a state an instance can be in
    let mut vsc = Vsc::new();
    vsc.params.tau_max = 0.0;
    let mut s = stepping(vsc);
    (s.phase, s.time, s.last_successful_time) = (Phase::Instantiated, 0.0, 0.0);
    assert_eq!(Fmu::<Vsc>::new("regression").load_bytes(&sealed(&s)), OK);
    // a phase of Model Exchange in a Co-Simulation state
    let mut s = stepping(Vsc::new());
    s.phase = Phase::EventMode;
    refused::<Vsc>(&sealed(&s), "does not exist in Co-Simulation");
}

#[test]
fn regression_a_sealed_pid_state_with_a_non_finite_integral_is_refused() {
    let mut pid = PidFmu::new();
    pid.pid.integral = f64::INFINITY;
    refused::<PidFmu>(&sealed(&stepping(pid)), "integral");
}

#[test]
fn regression_a_sealed_robot_state_must_hold_a_consistent_arm() {
    // stepping without the arm (before: accepted, every doStep then failed)
    refused::<Robot2R>(&sealed(&stepping(Robot2R::new())), "without the arm");
    // an arm built from other parameters than the FMU's
    let f = Fmu::<Robot2R>::new("regression");
    assert_eq!(f.init(0.0), OK);
    let good = f.state_bytes();
    let (_, p0, plen) = layout(&good);
    let snapshot: Snapshot<Robot2R> = postcard::from_bytes(&good[p0..p0 + plen]).unwrap();
    let mut other = snapshot;
    other.model.params.m1 = 2.0;
    refused::<Robot2R>(&sealed(&other), "differ");
}
