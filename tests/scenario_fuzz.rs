//! Fuzzing of the scenario reader `jointdf::harness::Scenario::from_toml` (a proptest
//! harness: `cargo fuzz` needs a nightly toolchain). Inputs: random TOML-ish text built
//! from the format's own keys, values of every TOML type (and of none), table headers
//! and stray characters; and the shipped `scenarios/*.toml` mutated line by line and
//! character by character. The reader must never panic; it returns either an error whose
//! message names the file, or a scenario that passes its own checks with finite times
//! and references.

use std::path::Path;

use jointdf::harness::Scenario;
use proptest::prelude::*;

const FILE: &str = "fuzz.toml";

/// The property: no panic (proptest reports one as a failure), and an error message of
/// one line naming the file, or a valid scenario whose references are finite over the run.
/// (Three findings of this fuzzing, fixed since, are the `finding_*` tests below.)
fn check(text: &str) -> Result<(), TestCaseError> {
    match Scenario::from_toml(text, Path::new(FILE)) {
        Err(e) => {
            let m = e.to_string();
            prop_assert!(
                m.starts_with(FILE),
                "the message does not name the file: {m}"
            );
            prop_assert!(m.len() > FILE.len() + 2, "an empty message: {m:?}");
            prop_assert!(!m.contains('\n'), "a message of several lines: {m:?}");
        }
        Ok(s) => {
            prop_assert!(s.check().is_ok(), "accepted but invalid: {:?}", s.check());
            let (t0, t1, h) = (s.start_time, s.stop_time, s.step);
            prop_assert!(t0.is_finite() && t1.is_finite() && h.is_finite() && h > 0.0 && t1 > t0);
            let n = s.steps();
            prop_assert!(n >= 1, "{} steps", n);
            prop_assert!(n as f64 <= 1e9, "{} steps", n);
            for joint in &s.joints {
                for k in [0, n / 2, n] {
                    let r = joint.reference.at(s.time(k));
                    prop_assert!(
                        r.iter().all(|v| v.is_finite()),
                        "reference {:?} at t = {} is {:?}",
                        joint.reference,
                        s.time(k),
                        r
                    );
                }
            }
        }
    }
    Ok(())
}

const KEYS: &[&str] = &[
    "description",
    "fmu_dir",
    "start_time",
    "stop_time",
    "step",
    "master",
    "loop",
    "robot",
    "joint1",
    "joint2",
    "controller",
    "parameters",
    "reference",
    "type",
    "value",
    "initial",
    "final",
    "time",
    "slope",
    "start",
    "stop",
    "offset",
    "amplitude",
    "frequency",
    "phase",
    "order",
    "K",
    "tau_max",
    "c",
    "xi",
    "omega_n",
    "Kp",
    "Ki",
    "Kd",
    "m1",
    "model2",
    "q2_0",
    "decoupled",
    "h_max",
    "max_steps",
    "unknown_key",
    "\"quoted key\"",
    "a.b",
    "é",
];

const VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "5.0",
    "1e-3",
    "0.001",
    "2.5",
    "-0.3",
    "1e308",
    "1e309",
    "-1e309",
    "nan",
    "+inf",
    "-inf",
    "inf",
    "0x10",
    "0o7",
    "0b1",
    "1_000",
    "99999999999999999999",
    "-9223372036854775808",
    "9223372036854775807",
    "1e-320",
    "5e-324",
    "true",
    "false",
    "\"VSC\"",
    "\"PID\"",
    "\"gauss_seidel\"",
    "\"jacobi\"",
    "\"resolve\"",
    "\"none\"",
    "\"constant\"",
    "\"step\"",
    "\"ramp\"",
    "\"sinusoid\"",
    "\"\"",
    "'literal'",
    "\"\"\"multi\nline\"\"\"",
    "\"\\u00e9\"",
    "\"\\uD800\"",
    "[]",
    "[1, 2]",
    "[[1], \"a\"]",
    "{}",
    "{ type = \"constant\", value = 1.0 }",
    "{ type = \"sinusoid\", amplitude = 1e300, frequency = 1e300 }",
    "{ type = \"ramp\", slope = 1e308, start = 0 }",
    "{ type = \"step\", final = 1, time = nan }",
    "{ order = 2, K = 1e400 }",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "1979-05-27",
];

const HEADERS: &[&str] = &[
    "[robot]",
    "[joint1]",
    "[joint2]",
    "[joint1.parameters]",
    "[joint2.reference]",
    "[[joint1]]",
    "[robot.sub]",
    "[]",
    "[joint1",
    "[ joint2 ]",
    "[\"joint1\"]",
];

const JUNK: &[&str] = &[
    "=",
    "==",
    "#",
    "# comment",
    "\"",
    "'",
    "[",
    "]",
    "{",
    "}",
    ",",
    ".",
    "\\",
    "\t",
    " ",
    "\n",
    "\r\n",
    "\r",
    "\u{0}",
    "\u{feff}",
    "ü",
    "日本",
    "🦀",
    "\u{7f}",
    "\u{2028}",
];

fn pick(list: &'static [&'static str]) -> impl Strategy<Value = &'static str> {
    (0..list.len()).prop_map(move |i| list[i])
}

fn line() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (pick(KEYS), pick(VALUES)).prop_map(|(k, v)| format!("{k} = {v}")),
        2 => pick(HEADERS).prop_map(str::to_owned),
        1 => (pick(KEYS), pick(JUNK), pick(VALUES)).prop_map(|(k, j, v)| format!("{k}{j}{v}")),
        1 => prop::collection::vec(pick(JUNK), 1..6).prop_map(|j| j.concat()),
        1 => "\\PC{0,20}",
    ]
}

/// A mostly well-formed document: the required keys often present, then random lines.
fn tomlish() -> impl Strategy<Value = String> {
    (any::<bool>(), prop::collection::vec(line(), 0..25)).prop_map(|(skeleton, lines)| {
        let mut text = String::new();
        if skeleton {
            text.push_str(
                "stop_time = 1.0\nstep = 1e-3\n[joint1]\ncontroller = \"VSC\"\n\
                     [joint2]\ncontroller = \"PID\"\n",
            );
        }
        for l in lines {
            text.push_str(&l);
            text.push('\n');
        }
        text
    })
}

fn shipped() -> Vec<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut texts: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    texts.sort();
    assert!(!texts.is_empty(), "no scenarios in {}", dir.display());
    texts
}

#[derive(Clone, Debug)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    /// The value after the `=` of a line replaced.
    Value(usize, &'static str),
    InsertLine(usize, String),
    /// Truncated at a character.
    Truncate(usize),
    /// One character replaced.
    Char(usize, char),
    /// A key with one character dropped (a typo).
    Typo(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let n = any::<usize>();
    prop_oneof![
        1 => n.prop_map(Mutation::DeleteLine),
        1 => n.prop_map(Mutation::DuplicateLine),
        1 => (n, n).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        4 => (n, pick(VALUES)).prop_map(|(i, v)| Mutation::Value(i, v)),
        2 => (n, line()).prop_map(|(i, l)| Mutation::InsertLine(i, l)),
        1 => n.prop_map(Mutation::Truncate),
        1 => (n, any::<char>()).prop_map(|(i, c)| Mutation::Char(i, c)),
        1 => n.prop_map(Mutation::Typo),
    ]
}

fn mutate(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let n = lines.len().max(1);
    match m {
        Mutation::DeleteLine(i) => {
            if !lines.is_empty() {
                lines.remove(i % n);
            }
        }
        Mutation::DuplicateLine(i) => {
            if let Some(l) = lines.get(i % n).cloned() {
                lines.insert(i % n, l);
            }
        }
        Mutation::SwapLines(a, b) => {
            if !lines.is_empty() {
                lines.swap(a % n, b % n);
            }
        }
        Mutation::Value(i, v) => {
            let with_value: Vec<usize> = (0..lines.len())
                .filter(|&k| lines[k].contains('='))
                .collect();
            if !with_value.is_empty() {
                let k = with_value[i % with_value.len()];
                let key = lines[k].split('=').next().unwrap_or("").to_owned();
                lines[k] = format!("{key}= {v}");
            }
        }
        Mutation::InsertLine(i, l) => lines.insert(i % (lines.len() + 1), l.clone()),
        Mutation::Truncate(i) => {
            let chars: Vec<char> = text.chars().collect();
            return chars[..i % (chars.len() + 1)].iter().collect();
        }
        Mutation::Char(i, c) => {
            let mut chars: Vec<char> = text.chars().collect();
            if !chars.is_empty() {
                let k = i % chars.len();
                chars[k] = *c;
            }
            return chars.into_iter().collect();
        }
        Mutation::Typo(i) => {
            if let Some(l) = lines.get_mut(i % n)
                && let Some(eq) = l.chars().position(|c| c == '=')
                && eq > 1
            {
                *l = l
                    .chars()
                    .enumerate()
                    .filter(|&(k, _)| k != eq / 2)
                    .map(|(_, c)| c)
                    .collect();
            }
        }
    }
    lines.join("\n") + "\n"
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(10000),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_tomlish_text_gives_an_error_or_a_valid_scenario(text in tomlish()) {
        check(&text)?;
    }

    #[test]
    fn arbitrary_text_gives_an_error(text in "\\PC{0,200}") {
        check(&text)?;
    }

    #[test]
    fn mutated_scenarios_give_an_error_or_a_valid_scenario(
        i in any::<usize>(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let texts = shipped();
        let mut text = texts[i % texts.len()].clone();
        for m in &ms {
            text = mutate(&text, m);
        }
        check(&text)?;
    }
}

#[test]
fn every_shipped_scenario_is_valid() {
    for text in shipped() {
        let s = Scenario::from_toml(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
        assert!(s.check().is_ok());
    }
}

// ------------------------------------------------- findings in the scenario reader
// Found by the properties above, each the minimal case proptest shrank to; fixed in
// src/harness/scenario.rs (the one-line Display of harness::Error, the step check, the
// reference check over the run).

const BASE: &str = "stop_time = 1.0\nstep = 1e-3\n[joint1]\ncontroller = \"VSC\"\n\
                    [joint2]\ncontroller = \"VSC\"\n";

#[test]
fn finding_1_an_error_message_is_one_line() {
    let text = format!("{BASE}[robot]\ndecoupled = \"\"\"multi\nline\"\"\"\n");
    let m = Scenario::from_toml(&text, Path::new(FILE))
        .unwrap_err()
        .to_string();
    assert!(
        !m.contains('\n'),
        "harness::Error's Display is documented as one line: {m:?}"
    );
}

#[test]
fn finding_2_a_step_longer_than_the_run_is_refused() {
    for step in ["9223372036854775807", "2.0", "1.5"] {
        let text = BASE.replace("step = 1e-3", &format!("step = {step}"));
        let m = Scenario::from_toml(&text, Path::new(FILE))
            .map(|s| s.steps())
            .unwrap_err()
            .to_string();
        assert!(m.contains("is longer than the run"), "{m}");
    }
    // a single step of the whole run is a run
    let text = BASE.replace("step = 1e-3", "step = 1.0");
    assert_eq!(
        Scenario::from_toml(&text, Path::new(FILE)).unwrap().steps(),
        1
    );
}

#[test]
fn finding_3_a_reference_that_overflows_is_refused() {
    // dq_ref = amplitude * frequency = inf, ddq_ref = NaN: the run would fail at the first
    // fmi2SetReal of the VSC instead of here, with the line of the reference
    for (reference, what) in [
        (
            "{ type = \"sinusoid\", amplitude = 1e300, frequency = 1e300 }",
            "dq_ref's amplitude",
        ),
        (
            "{ type = \"sinusoid\", amplitude = 1e200, frequency = 1e60 }",
            "ddq_ref's amplitude",
        ),
        (
            "{ type = \"sinusoid\", offset = 1.7e308, amplitude = 1.7e308, frequency = 1 }",
            "|offset| + |amplitude|",
        ),
        (
            "{ type = \"ramp\", slope = 1e308, start = -1.0 }",
            "the ramp's value at t = 1",
        ),
    ] {
        let text = format!("{BASE}reference = {reference}\n");
        let m = Scenario::from_toml(&text, Path::new(FILE))
            .map(|s| s.joints[1].reference.at(0.0))
            .unwrap_err()
            .to_string();
        assert!(
            m.starts_with("fuzz.toml:7: joint2.reference: ") && m.contains(what),
            "{m}"
        );
    }
    // large but finite over the run: accepted (a ramp that stops, a ramp that starts late)
    for reference in [
        "{ type = \"ramp\", slope = 1e308, start = 0.5, stop = 0.6 }",
        "{ type = \"ramp\", slope = 1e308, start = 2.0 }",
        "{ type = \"sinusoid\", amplitude = 1e100, frequency = 1e100 }",
    ] {
        let text = format!("{BASE}reference = {reference}\n");
        let s = Scenario::from_toml(&text, Path::new(FILE)).unwrap_or_else(|e| panic!("{e}"));
        for k in [0, s.steps() / 2, s.steps()] {
            let r = s.joints[1].reference.at(s.time(k));
            assert!(r.iter().all(|v| v.is_finite()), "{reference}: {r:?}");
        }
    }
}
