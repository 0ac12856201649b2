//! The committed modelDescription copies are current, and the generated XML parses
//! back (with an independent parser, `fmi-schema`) to exactly the variable table.

use std::path::PathBuf;

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription, ScalarVariableElement};
use fmi_schema::traits::FmiModelDescription;
use fmi2_export::{Model, Value};
use jointdf_fmus::{pid::PidFmu, robot2r::Robot2R, vsc::Vsc};

fn committed(id: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../modelDescription/{id}.xml"))
}

#[test]
fn committed_model_descriptions_are_current() {
    let mut stale = Vec::new();
    for fmu in jointdf_fmus::all() {
        let path = committed(fmu.model_identifier);
        let generated = (fmu.model_description)();
        if std::fs::read_to_string(&path).ok().as_deref() != Some(generated.as_str()) {
            stale.push(path.display().to_string());
        }
    }
    assert!(
        stale.is_empty(),
        "stale committed modelDescription(s): {stale:?}\n\
         regenerate with: cargo run -p jointdf-fmus --bin fmu-md -- --committed"
    );
}

#[test]
fn committed_fmi3_model_descriptions_are_current() {
    let mut stale = Vec::new();
    for fmu in jointdf_fmus::all() {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!(
            "../../modelDescription/fmi3/{}.xml",
            fmu.model_identifier
        ));
        let generated = (fmu.fmi3_model_description)();
        if std::fs::read_to_string(&path).ok().as_deref() != Some(generated.as_str()) {
            stale.push(path.display().to_string());
        }
    }
    assert!(
        stale.is_empty(),
        "stale committed FMI 3.0 modelDescription(s): {stale:?}\n\
         regenerate with: cargo run -p jointdf-fmus --bin fmu-md -- --committed"
    );
}

fn round_trip<M: Model>() {
    let xml = fmi2_export::description::model_description::<M>();
    let md = Fmi2ModelDescription::deserialize(&xml).expect("generated XML parses");
    let info = M::info();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.guid, fmi2_export::description::guid::<M>());
    assert_eq!(
        md.co_simulation
            .as_ref()
            .map(|c| c.model_identifier.as_str()),
        Some(info.model_identifier)
    );
    let table = M::variables();
    let parsed: Vec<_> = md.get_model_variables().collect();
    assert_eq!(parsed.len(), table.len());
    let defaults = M::new();
    for (vr, (var, sv)) in table.iter().zip(&parsed).enumerate() {
        assert_eq!(sv.name, var.name);
        assert_eq!(sv.value_reference as usize, vr);
        let causality = match var.causality {
            fmi2_export::Causality::Parameter => Causality::Parameter,
            fmi2_export::Causality::Input => Causality::Input,
            fmi2_export::Causality::Output => Causality::Output,
            fmi2_export::Causality::Local => Causality::Local,
        };
        assert_eq!(sv.causality, causality, "{}", var.name);
        match (&var.value, &sv.elem) {
            (Value::Real(a), ScalarVariableElement::Real(r)) => {
                if var.has_start() {
                    assert_eq!(r.start, Some((a.get)(&defaults)), "start of {}", var.name);
                } else {
                    assert_eq!(r.start, None, "{} has no start", var.name);
                }
            }
            (Value::Integer(_), ScalarVariableElement::Integer(_)) => {}
            (Value::Boolean(_), ScalarVariableElement::Boolean(_)) => {}
            (v, e) => panic!("{}: table type {} but XML {e:?}", var.name, v.type_name()),
        }
    }
    // Outputs list exactly the table's outputs, and Derivatives the derivatives, each with
    // its direct dependencies on inputs and states, ascending; InitialUnknowns the input
    // part only, and every parameter.
    let index = |n: &str| table.iter().position(|w| w.name == n).unwrap() as u32 + 1;
    let knowns = |v: &fmi2_export::Variable<M>, states: bool| {
        let mut deps: Vec<u32> = v.depends_on.iter().map(|n| index(n)).collect();
        if states {
            deps.extend(v.depends_on_states.iter().map(|n| index(n)));
        }
        deps.sort_unstable();
        deps
    };
    let listed = |list: &[fmi_schema::fmi2::Fmi2VariableDependency]| -> Vec<(u32, Vec<u32>)> {
        list.iter()
            .map(|u| (u.index, u.dependencies.clone()))
            .collect()
    };
    let expected: Vec<(u32, Vec<u32>)> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == fmi2_export::Causality::Output)
        .map(|(i, v)| (i as u32 + 1, knowns(v, true)))
        .collect();
    assert_eq!(listed(&md.model_structure.outputs.unknowns), expected);
    let derivatives: Vec<(u32, Vec<u32>)> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.derivative_of.is_some())
        .map(|(i, v)| (i as u32 + 1, knowns(v, true)))
        .collect();
    assert_eq!(
        listed(&md.model_structure.derivatives.unknowns),
        derivatives
    );
    let parameters: Vec<u32> = (0..table.len())
        .filter(|&i| table[i].causality == fmi2_export::Causality::Parameter)
        .map(|i| i as u32 + 1)
        .collect();
    for (i, deps) in listed(&md.model_structure.initial_unknowns.unknowns) {
        let mut want = knowns(&table[i as usize - 1], false);
        want.extend(&parameters);
        want.sort_unstable();
        assert_eq!(
            deps,
            want,
            "InitialUnknowns of {}",
            table[i as usize - 1].name
        );
    }
}

/// Consistency rules of a variable table that the type system does not enforce.
fn table_rules<M: Model>() {
    let table = M::variables();
    if M::model_exchange().is_some() {
        // The declared number of states is that of the table's derivatives.
        fmi2_export::instance::check_model_exchange::<M>().unwrap();
    }
    let defaults = M::new();
    for (i, v) in table.iter().enumerate() {
        assert!(
            table[..i].iter().all(|w| w.name != v.name),
            "duplicate name {}",
            v.name
        );
        let settable = matches!(
            v.causality,
            fmi2_export::Causality::Parameter | fmi2_export::Causality::Input
        );
        assert_eq!(
            v.value.settable(),
            settable,
            "{}: setter iff parameter or input",
            v.name
        );
        if let Value::Real(_) = v.value {
            assert!(v.unit.is_some(), "{} has no unit", v.name);
        }
        // `depends_on` names inputs, `depends_on_states` continuous states (of a Model
        // Exchange table), each once; only outputs and derivatives have dependencies.
        let is_state = |name: &str| table.iter().any(|w| w.derivative_of == Some(name));
        for dep in v.depends_on {
            let d = table
                .iter()
                .find(|w| w.name == *dep)
                .unwrap_or_else(|| panic!("{} depends on {dep}, unknown", v.name));
            assert!(
                d.causality == fmi2_export::Causality::Input,
                "{} depends on {dep}, not an input (states go to depends_on_states)",
                v.name
            );
        }
        for dep in v.depends_on_states {
            assert!(
                table.iter().any(|w| w.name == *dep),
                "{} depends on state {dep}, unknown",
                v.name
            );
            assert!(
                M::model_exchange().is_some() && is_state(dep),
                "{} depends on {dep}, not a continuous state",
                v.name
            );
        }
        for deps in [v.depends_on, v.depends_on_states] {
            for (k, dep) in deps.iter().enumerate() {
                assert!(!deps[..k].contains(dep), "{} lists {dep} twice", v.name);
            }
        }
        if !v.depends_on.is_empty() || !v.depends_on_states.is_empty() {
            assert!(
                v.causality == fmi2_export::Causality::Output || v.derivative_of.is_some(),
                "{} has dependencies but is neither an output nor a derivative",
                v.name
            );
        }
        if let Value::Real(a) = &v.value {
            let x = (a.get)(&defaults);
            assert!(
                v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m),
                "{} start outside range",
                v.name
            );
        }
    }
}

#[test]
fn vsc_round_trip_and_rules() {
    round_trip::<Vsc>();
    table_rules::<Vsc>();
}

#[test]
fn pid_round_trip_and_rules() {
    round_trip::<PidFmu>();
    table_rules::<PidFmu>();
}

#[test]
fn robot2r_round_trip_and_rules() {
    round_trip::<Robot2R>();
    table_rules::<Robot2R>();
}

#[test]
fn guid_changes_with_the_table() {
    assert_ne!(
        fmi2_export::description::guid::<Vsc>(),
        fmi2_export::description::guid::<PidFmu>()
    );
}

/// The GUID is FNV-1a 128 of the description rendered with an empty `guid` attribute, all
/// 128 bits in the 8-4-4-4-12 groups; the cached one (fmi2Instantiate's) is the same.
fn guid_is_the_128_bit_hash_of_the_description<M: fmi2_export::Model>() {
    use fmi2_export::description::{cached_guid, guid, model_description};
    let g = guid::<M>();
    let xml = model_description::<M>();
    let without = xml.replacen(&format!("guid=\"{g}\""), "guid=\"\"", 1);
    assert_ne!(without, xml);
    let hex = format!("{:032x}", jointdf_util::fnv1a128(without.as_bytes()));
    let expected = format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..]
    );
    assert_eq!(g, expected);
    assert_eq!(cached_guid::<M>(), g);
    assert_eq!(cached_guid::<M>(), g);
}

#[test]
fn guids_are_128_bit_hashes_of_the_descriptions() {
    guid_is_the_128_bit_hash_of_the_description::<Vsc>();
    guid_is_the_128_bit_hash_of_the_description::<PidFmu>();
    guid_is_the_128_bit_hash_of_the_description::<Robot2R>();
}
