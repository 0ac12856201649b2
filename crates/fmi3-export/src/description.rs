//! The FMI 3.0 `modelDescription.xml` and its instantiation token, generated from the
//! same variable table as the FMI 2.0 one (`fmi2-export`'s description): the table's
//! variables as Float64, Int32 and Boolean with the same value references (their
//! positions), units, ranges and start values; then the independent variable `time`
//! (value reference = the number of variables) and one local Float64 per event indicator
//! (the following references), which the `<EventIndicator>`s of the ModelStructure name.
//! The token is derived like the GUID: FNV-1a 128 of the description rendered without it.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};

use crate::instance::values::type_name;
use fmu_model::layout::state_layout;
use fmu_model::model::{Causality, LOG_CATEGORIES, Model, Value, Variable};
use fmu_model::units::{base_unit, fmt_real, units_used};
use jointdf_util::fnv1a128;

/// Name and version written as `generationTool`.
pub const GENERATION_TOOL: &str = concat!("jointdf fmi3-export ", env!("CARGO_PKG_VERSION"));

/// The value reference of the independent variable `time`.
pub fn time_vr<M: Model>() -> u32 {
    M::variables().len() as u32
}

/// The number of event indicators (0 without Model Exchange).
pub fn indicator_count<M: Model>() -> usize {
    M::model_exchange().map_or(0, |i| i.number_of_event_indicators)
}

/// The value reference of event indicator `k` (0-based).
pub fn indicator_vr<M: Model>(k: usize) -> u32 {
    time_vr::<M>() + 1 + k as u32
}

type W = Writer<Vec<u8>>;

fn element(w: &mut W, name: &str, attrs: &[(&str, &str)], empty: bool) {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, *v));
    }
    let ev = if empty {
        Event::Empty(e)
    } else {
        Event::Start(e)
    };
    w.write_event(ev).expect("writing to a Vec cannot fail");
}

fn end(w: &mut W, name: &str) {
    w.write_event(Event::End(BytesEnd::new(name)))
        .expect("writing to a Vec cannot fail");
}

fn comment(w: &mut W, text: &str) {
    w.write_event(Event::Comment(BytesText::new(text)))
        .expect("writing to a Vec cannot fail");
}

fn bool_str(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

fn vr_of<M: Model>(name: &str) -> u32 {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| {
            panic!(
                "{}: dependency on unknown variable {name}",
                M::info().model_identifier
            )
        }) as u32
}

/// Space-separated value references, ascending, each once.
fn refs(vrs: impl IntoIterator<Item = u32>) -> String {
    let mut v: Vec<u32> = vrs.into_iter().collect();
    v.sort_unstable();
    v.dedup();
    v.iter().map(u32::to_string).collect::<Vec<_>>().join(" ")
}

/// The knowns of an output or derivative in continuous-time mode: its inputs and states.
fn knowns<M: Model>(var: &Variable<M>) -> String {
    refs(
        var.depends_on
            .iter()
            .chain(var.depends_on_states)
            .map(|n| vr_of::<M>(n)),
    )
}

fn start_value<M>(value: &Value<M>, model: &M) -> String {
    match value {
        Value::Real(a) => fmt_real((a.get)(model)),
        Value::Integer(a) => (a.get)(model).to_string(),
        Value::Boolean(a) => (a.get)(model).to_string(),
        Value::String(a) => (a.get)(model),
    }
}

/// `<ModelExchange>` and `<CoSimulation>`: one binary, one modelIdentifier.
fn interfaces<M: Model>(w: &mut W) {
    let info = M::info();
    let me = M::model_exchange();
    let state = bool_str(info.can_get_and_set_fmu_state);
    let directional = bool_str(me.is_some_and(|i| i.provides_directional_derivative));
    let common = [
        ("modelIdentifier", info.model_identifier),
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canGetAndSetFMUState", state),
        ("canSerializeFMUState", state),
        ("providesDirectionalDerivatives", directional),
        ("providesAdjointDerivatives", directional),
        ("providesPerElementDependencies", "false"),
    ];
    if let Some(me) = me {
        let mut attrs = common.to_vec();
        attrs.push((
            "needsCompletedIntegratorStep",
            bool_str(!me.completed_integrator_step_not_needed),
        ));
        attrs.push(("providesEvaluateDiscreteStates", "false"));
        element(w, "ModelExchange", &attrs, true);
    }
    let mut attrs = common.to_vec();
    attrs.extend_from_slice(&[
        ("canHandleVariableCommunicationStepSize", "true"),
        ("maxOutputDerivativeOrder", "0"),
        ("hasEventMode", "false"),
        ("providesIntermediateUpdate", "false"),
        ("mightReturnEarlyFromDoStep", "false"),
        ("canReturnEarlyAfterIntermediateUpdate", "false"),
    ]);
    element(w, "CoSimulation", &attrs, true);
}

fn unit_definitions<M: Model>(w: &mut W) {
    // The table's units and `s`, the unit of `time`.
    let mut units = units_used::<M>();
    units.push("s");
    units.sort_unstable();
    units.dedup();
    element(w, "UnitDefinitions", &[], false);
    for unit in units {
        match base_unit(unit) {
            Some(exps) => {
                element(w, "Unit", &[("name", unit)], false);
                let attrs: Vec<(&str, &str)> = exps.iter().map(|(n, e)| (*n, e.as_str())).collect();
                element(w, "BaseUnit", &attrs, true);
                end(w, "Unit");
            }
            None => element(w, "Unit", &[("name", unit)], true),
        }
    }
    end(w, "UnitDefinitions");
}

fn model_variables<M: Model>(w: &mut W) {
    let layout =
        state_layout::<M>().unwrap_or_else(|m| panic!("{}: {m}", M::info().model_identifier));
    let defaults = M::new();
    element(w, "ModelVariables", &[], false);
    let time = time_vr::<M>().to_string();
    element(
        w,
        "Float64",
        &[
            ("name", "time"),
            ("valueReference", &time),
            ("description", "Simulation time"),
            ("causality", "independent"),
            ("variability", "continuous"),
            ("unit", "s"),
        ],
        true,
    );
    for (vr, var) in M::variables().iter().enumerate() {
        let kind = var.value.kind();
        assert!(
            kind != fmu_model::model::Kind::String,
            "{}: FMI 3.0 export of String variables is not supported",
            var.name
        );
        let vr_s = vr.to_string();
        let mut attrs: Vec<(&str, String)> = vec![
            ("name", var.name.to_owned()),
            ("valueReference", vr_s),
            ("description", var.description.to_owned()),
            ("causality", var.causality.as_str().to_owned()),
            ("variability", var.variability.as_str().to_owned()),
        ];
        if let Some(unit) = var.unit {
            attrs.push(("unit", unit.to_owned()));
        }
        if let Some(min) = var.min {
            attrs.push(("min", fmt_real(min)));
        }
        if let Some(max) = var.max {
            attrs.push(("max", fmt_real(max)));
        }
        if var.has_start() {
            attrs.push(("start", start_value(&var.value, &defaults)));
        }
        if let Some(&(s, _)) = layout.iter().find(|&&(_, d)| d as usize == vr) {
            attrs.push(("derivative", s.to_string()));
        }
        let borrowed: Vec<(&str, &str)> = attrs.iter().map(|(k, v)| (*k, v.as_str())).collect();
        element(w, type_name(kind), &borrowed, true);
    }
    for k in 0..indicator_count::<M>() {
        let name = format!("eventIndicator[{}]", k + 1);
        let vr = indicator_vr::<M>(k).to_string();
        element(
            w,
            "Float64",
            &[
                ("name", &name),
                ("valueReference", &vr),
                (
                    "description",
                    "Event indicator of Model Exchange (a sign change is a state event)",
                ),
                ("causality", "local"),
                ("variability", "continuous"),
            ],
            true,
        );
    }
    end(w, "ModelVariables");
}

/// `<ModelStructure>`: Output, ContinuousStateDerivative, InitialUnknown (outputs,
/// states and derivatives: their inputs and every parameter, as in FMI 2.0),
/// EventIndicator (no dependencies given: on every known).
fn model_structure<M: Model>(w: &mut W) {
    let vars = M::variables();
    let layout =
        state_layout::<M>().unwrap_or_else(|m| panic!("{}: {m}", M::info().model_identifier));
    element(w, "ModelStructure", &[], false);
    let outputs: Vec<usize> = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Output)
        .collect();
    let unknown = |w: &mut W, tag: &str, vr: u32, deps: &str| {
        let vr = vr.to_string();
        element(
            w,
            tag,
            &[("valueReference", &vr), ("dependencies", deps)],
            true,
        );
    };
    for &i in &outputs {
        unknown(w, "Output", i as u32, &knowns(&vars[i]));
    }
    for &(_, d) in &layout {
        unknown(
            w,
            "ContinuousStateDerivative",
            d,
            &knowns(&vars[d as usize]),
        );
    }
    let parameters =
        (0..vars.len() as u32).filter(|&i| vars[i as usize].causality == Causality::Parameter);
    let mut initial: Vec<usize> = outputs.clone();
    initial.extend(layout.iter().flat_map(|&(s, d)| [s as usize, d as usize]));
    initial.sort_unstable();
    initial.dedup();
    for i in initial {
        let inputs = vars[i]
            .depends_on
            .iter()
            .map(|n| vr_of::<M>(n))
            .filter(|&k| vars[k as usize].causality == Causality::Input);
        let deps = refs(inputs.chain(parameters.clone()));
        unknown(w, "InitialUnknown", i as u32, &deps);
    }
    for k in 0..indicator_count::<M>() {
        let vr = indicator_vr::<M>(k).to_string();
        element(w, "EventIndicator", &[("valueReference", &vr)], true);
    }
    end(w, "ModelStructure");
}

fn render<M: Model>(token: &str) -> String {
    let info = M::info();
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("vec");
    element(
        &mut w,
        "fmiModelDescription",
        &[
            ("fmiVersion", "3.0"),
            ("modelName", info.model_name),
            ("instantiationToken", token),
            ("description", info.description),
            ("author", info.author),
            ("version", info.version),
            ("generationTool", GENERATION_TOOL),
            ("variableNamingConvention", "flat"),
        ],
        false,
    );
    interfaces::<M>(&mut w);
    unit_definitions::<M>(&mut w);
    element(&mut w, "LogCategories", &[], false);
    for (name, description) in LOG_CATEGORIES {
        element(
            &mut w,
            "Category",
            &[("name", name), ("description", description)],
            true,
        );
    }
    end(&mut w, "LogCategories");
    let (stop, step) = (
        fmt_real(info.default_stop_time),
        fmt_real(info.default_step_size),
    );
    element(
        &mut w,
        "DefaultExperiment",
        &[("startTime", "0"), ("stopTime", &stop), ("stepSize", &step)],
        true,
    );
    comment(
        &mut w,
        " value references: the variable table's positions, as in FMI 2.0 ",
    );
    model_variables::<M>(&mut w);
    model_structure::<M>(&mut w);
    end(&mut w, "fmiModelDescription");
    let mut xml = String::from_utf8(w.into_inner()).expect("the writer only writes UTF-8");
    xml.push('\n');
    xml
}

fn token_hash<M: Model>() -> u128 {
    fnv1a128(render::<M>("").as_bytes())
}

fn format_token(h: u128) -> String {
    let hex = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The instantiation token: FNV-1a 128 of the description rendered with an empty one,
/// 8-4-4-4-12 in braces (the GUID's form). Any change of the table, the defaults or the
/// metadata changes it; it differs from the FMI 2.0 GUID (another description).
pub fn instantiation_token<M: Model>() -> String {
    format_token(token_hash::<M>())
}

/// [`instantiation_token`], hashed once per model and process (no heap memory held).
pub fn cached_token<M: Model>() -> String {
    use std::sync::{Mutex, PoisonError};
    type Slot = Option<(&'static str, u128)>;
    static CACHE: Mutex<[Slot; 8]> = Mutex::new([None; 8]);
    let model = std::any::type_name::<M>();
    let mut cache = CACHE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((_, h)) = cache.iter().flatten().find(|(m, _)| *m == model) {
        return format_token(*h);
    }
    let h = token_hash::<M>();
    if let Some(free) = cache.iter_mut().find(|s| s.is_none()) {
        *free = Some((model, h));
    }
    format_token(h)
}

/// The complete FMI 3.0 `modelDescription.xml` of model `M`.
pub fn model_description<M: Model>() -> String {
    render::<M>(&instantiation_token::<M>())
}
