//! `modelDescription.xml`, the GUID and `documentation/index.html`, all generated from a
//! model's variable table.

use quick_xml::Writer;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};

use crate::instance::state_layout;
use crate::model::{Causality, LOG_CATEGORIES, Model, Value, Variable};
use jointdf_util::fnv1a128;

/// Name and version written as `generationTool`.
pub const GENERATION_TOOL: &str = concat!("jointdf fmi2-export ", env!("CARGO_PKG_VERSION"));

pub use fmu_model::units::fmt_real;
use fmu_model::units::{base_unit, units_used};

fn start_value<M>(value: &Value<M>, model: &M) -> String {
    match value {
        Value::Real(a) => fmt_real((a.get)(model)),
        Value::Integer(a) => (a.get)(model).to_string(),
        Value::Boolean(a) => (a.get)(model).to_string(),
        Value::String(a) => (a.get)(model),
    }
}

fn index_of<M: Model>(name: &str) -> usize {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| {
            panic!(
                "{}: dependency on unknown variable {name}",
                M::info().model_identifier
            )
        })
        + 1
}

/// The `dependencies` of `var` in `<Outputs>` and `<Derivatives>`: its inputs and its
/// continuous states (the Model Exchange knowns), as 1-based indices.
fn knowns<M: Model>(var: &Variable<M>) -> String {
    let names = var.depends_on.iter().chain(var.depends_on_states);
    indices(names.map(|n| index_of::<M>(n)))
}

type W = Writer<Vec<u8>>;

fn start(w: &mut W, name: &str, attrs: &[(&str, &str)], empty: bool) {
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

fn bool_str(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

/// Space-separated 1-based indices, ascending, each once.
fn indices(names: impl IntoIterator<Item = usize>) -> String {
    let mut deps: Vec<usize> = names.into_iter().collect();
    deps.sort_unstable();
    deps.dedup();
    deps.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

fn unknown(w: &mut W, index: usize, dependencies: &str) {
    let idx = index.to_string();
    start(
        w,
        "Unknown",
        &[("index", &idx), ("dependencies", dependencies)],
        true,
    );
}

fn render<M: Model>(guid: &str) -> String {
    let info = M::info();
    let me = M::model_exchange();
    // (state, derivative) value references; the table's checks panic here, in the
    // generator and its tests, never in an FMU (which refuses Model Exchange instead).
    let layout = state_layout::<M>().unwrap_or_else(|m| panic!("{}: {m}", info.model_identifier));
    let event_indicators = me.map_or(0, |i| i.number_of_event_indicators).to_string();
    let directional = bool_str(me.is_some_and(|i| i.provides_directional_derivative));
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))
        .expect("vec");
    start(
        &mut w,
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0"),
            ("modelName", info.model_name),
            ("guid", guid),
            ("description", info.description),
            ("author", info.author),
            ("version", info.version),
            ("generationTool", GENERATION_TOOL),
            ("variableNamingConvention", "flat"),
            ("numberOfEventIndicators", &event_indicators),
        ],
        false,
    );
    interfaces::<M>(&mut w, directional);
    units_categories_experiment::<M>(&mut w);
    model_variables::<M>(&mut w, &layout);
    model_structure::<M>(&mut w, &layout);
    end(&mut w, "ModelStructure");
    end(&mut w, "fmiModelDescription");
    let mut xml = String::from_utf8(w.into_inner()).expect("the writer only writes UTF-8");
    xml.push('\n');
    xml
}

/// `<ModelExchange>` and `<CoSimulation>`: one binary, one modelIdentifier. The
/// attributes of one interface, then those both share.
fn interfaces<M: Model>(w: &mut W, directional: &str) {
    let info = M::info();
    let me = M::model_exchange();
    let state = bool_str(info.can_get_and_set_fmu_state);
    let interface = |w: &mut W, name: &str, own: &[(&str, &str)]| {
        let mut attrs = vec![
            ("modelIdentifier", info.model_identifier),
            ("needsExecutionTool", "false"),
        ];
        attrs.extend_from_slice(own);
        attrs.extend_from_slice(&[
            ("canBeInstantiatedOnlyOncePerProcess", "false"),
            ("canNotUseMemoryManagementFunctions", "true"),
            ("canGetAndSetFMUstate", state),
            ("canSerializeFMUstate", state),
            ("providesDirectionalDerivative", directional),
        ]);
        start(w, name, &attrs, true);
    };
    if let Some(me) = me {
        let not_needed = bool_str(me.completed_integrator_step_not_needed);
        interface(
            w,
            "ModelExchange",
            &[("completedIntegratorStepNotNeeded", not_needed)],
        );
    }
    interface(
        w,
        "CoSimulation",
        &[
            ("canHandleVariableCommunicationStepSize", "true"),
            ("canInterpolateInputs", "false"),
            ("maxOutputDerivativeOrder", "0"),
            ("canRunAsynchronuously", "false"),
        ],
    );
}

/// `<UnitDefinitions>`, `<LogCategories>` and `<DefaultExperiment>`.
fn units_categories_experiment<M: Model>(w: &mut W) {
    let info = M::info();
    start(w, "UnitDefinitions", &[], false);
    for unit in units_used::<M>() {
        match base_unit(unit) {
            Some(exps) => {
                start(w, "Unit", &[("name", unit)], false);
                let attrs: Vec<(&str, &str)> = exps.iter().map(|(n, e)| (*n, e.as_str())).collect();
                start(w, "BaseUnit", &attrs, true);
                end(w, "Unit");
            }
            None => start(w, "Unit", &[("name", unit)], true),
        }
    }
    end(w, "UnitDefinitions");
    start(w, "LogCategories", &[], false);
    for (name, description) in LOG_CATEGORIES {
        start(
            w,
            "Category",
            &[("name", name), ("description", description)],
            true,
        );
    }
    end(w, "LogCategories");
    let (stop, step) = (
        fmt_real(info.default_stop_time),
        fmt_real(info.default_step_size),
    );
    start(
        w,
        "DefaultExperiment",
        &[("startTime", "0"), ("stopTime", &stop), ("stepSize", &step)],
        true,
    );
}

/// `<ModelVariables>`: each variable of the table, its index in a comment.
fn model_variables<M: Model>(w: &mut W, layout: &[(u32, u32)]) {
    let defaults = M::new();
    start(w, "ModelVariables", &[], false);
    for (index, var) in M::variables().iter().enumerate() {
        let vr = index;
        w.write_event(Event::Comment(BytesText::new(&format!(
            " index {} ",
            vr + 1
        ))))
        .expect("vec");
        let vr = vr.to_string();
        start(
            w,
            "ScalarVariable",
            &[
                ("name", var.name),
                ("valueReference", &vr),
                ("description", var.description),
                ("causality", var.causality.as_str()),
                ("variability", var.variability.as_str()),
            ],
            false,
        );
        let mut attrs: Vec<(&str, String)> = Vec::new();
        if let Some(&(s, _)) = layout.iter().find(|&&(_, d)| d as usize == index) {
            attrs.push(("derivative", (s + 1).to_string()));
        }
        if var.has_start() {
            attrs.push(("start", start_value(&var.value, &defaults)));
        }
        if let Some(unit) = var.unit {
            attrs.push(("unit", unit.to_owned()));
        }
        if let Some(min) = var.min {
            attrs.push(("min", fmt_real(min)));
        }
        if let Some(max) = var.max {
            attrs.push(("max", fmt_real(max)));
        }
        let borrowed: Vec<(&str, &str)> = attrs.iter().map(|(k, v)| (*k, v.as_str())).collect();
        start(w, var.value.type_name(), &borrowed, true);
        end(w, "ScalarVariable");
    }
    end(w, "ModelVariables");
}

/// `<ModelStructure>`: outputs, derivatives and initial unknowns with their dependencies.
fn model_structure<M: Model>(w: &mut W, layout: &[(u32, u32)]) {
    start(w, "ModelStructure", &[], false);
    let outputs: Vec<(usize, &Variable<M>)> = M::variables()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .collect();
    start(w, "Outputs", &[], false);
    for (i, var) in &outputs {
        unknown(w, i + 1, &knowns(var));
    }
    end(w, "Outputs");
    if !layout.is_empty() {
        start(w, "Derivatives", &[], false);
        for &(_, d) in layout {
            unknown(w, d as usize + 1, &knowns(&M::variables()[d as usize]));
        }
        end(w, "Derivatives");
    }
    // FMI 2.0 sec. 2.2.8: the outputs, and the states and derivatives with initial =
    // "approx" or "calculated" (all of ours), in index order; each depends on the inputs
    // it depends on and on every parameter. Not on the states of `depends_on_states`:
    // in initialization they are calculated (unknowns here themselves), not knowns.
    start(w, "InitialUnknowns", &[], false);
    let vars = M::variables();
    let parameters = (0..vars.len()).filter(|&i| vars[i].causality == Causality::Parameter);
    let mut initial: Vec<usize> = outputs.iter().map(|(i, _)| *i).collect();
    initial.extend(layout.iter().flat_map(|&(s, d)| [s as usize, d as usize]));
    initial.sort_unstable();
    initial.dedup();
    for i in initial {
        let inputs = vars[i]
            .depends_on
            .iter()
            .map(|n| index_of::<M>(n))
            .filter(|&k| vars[k - 1].causality == Causality::Input);
        let deps = indices(inputs.chain(parameters.clone().map(|p| p + 1)));
        unknown(w, i + 1, &deps);
    }
    end(w, "InitialUnknowns");
}

/// The GUID: FNV-1a 128 ([`jointdf_util::fnv1a128`]) of the model description rendered
/// without it (an empty `guid` attribute), as 32 hex digits grouped 8-4-4-4-12 in braces.
/// Any change of the variable table, the defaults or the metadata changes it. A
/// non-cryptographic hash: it tells builds apart, it does not authenticate them.
pub fn guid<M: Model>() -> String {
    format_guid(guid_hash::<M>())
}

fn guid_hash<M: Model>() -> u128 {
    fnv1a128(render::<M>("").as_bytes())
}

fn format_guid(h: u128) -> String {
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

/// [`guid`], with the description rendered and hashed once per model and process:
/// that takes ~0.15 ms (Robot2R), and every fmi2Instantiate checks the importer's GUID.
/// The cache holds no heap memory (the library may be unloaded with it: nothing leaks):
/// a fixed array of (type name, hash) slots; past 8 models the GUID is computed each time.
pub fn cached_guid<M: Model>() -> String {
    use std::sync::{Mutex, PoisonError};
    type Slot = Option<(&'static str, u128)>;
    static CACHE: Mutex<[Slot; 8]> = Mutex::new([None; 8]);
    let model = std::any::type_name::<M>();
    let mut cache = CACHE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((_, h)) = cache.iter().flatten().find(|(m, _)| *m == model) {
        return format_guid(*h);
    }
    let h = guid_hash::<M>();
    if let Some(free) = cache.iter_mut().find(|s| s.is_none()) {
        *free = Some((model, h));
    }
    format_guid(h)
}

/// The complete `modelDescription.xml` of model `M`.
pub fn model_description<M: Model>() -> String {
    render::<M>(&guid::<M>())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html`: the model's equations followed by its variable table.
pub fn documentation_html<M: Model>() -> String {
    let info = M::info();
    let defaults = M::new();
    let mut rows = String::new();
    for (vr, v) in M::variables().iter().enumerate() {
        let start = if v.has_start() {
            start_value(&v.value, &defaults)
        } else {
            String::new()
        };
        let range = match (v.min, v.max) {
            (None, None) => String::new(),
            (min, max) => format!(
                "[{}, {}]",
                min.map_or("-&infin;".into(), fmt_real),
                max.map_or("&infin;".into(), fmt_real)
            ),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.value.type_name(),
            v.causality.as_str(),
            v.variability.as_str(),
            v.unit.map(html_escape).unwrap_or_default(),
            start,
            range,
            html_escape(v.description)
        ));
    }
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{id}</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}\
         table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;text-align:left}}\
         pre{{background:#f6f6f6;padding:.5em}}</style>\n</head>\n<body>\n<h1>{id}</h1>\n<p>{desc}</p>\n\
         {doc}\n<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>value reference</th><th>type</th>\
         <th>causality</th><th>variability</th><th>unit</th><th>start</th><th>range</th><th>description</th></tr>\n\
         {rows}</table>\n<p>FMI 2.0 Co-Simulation, GUID <code>{guid}</code>, generated by {tool}.</p>\n</body>\n</html>\n",
        id = info.model_identifier,
        desc = html_escape(info.description),
        doc = info.documentation_html,
        guid = guid::<M>(),
        tool = GENERATION_TOOL,
    )
}

#[cfg(test)]
mod tests {
    use super::format_guid;

    #[test]
    fn the_guid_shows_all_128_bits_grouped_8_4_4_4_12() {
        let h = 0x0123_4567_89ab_cdef_fedc_ba98_7654_3210_u128;
        assert_eq!(format_guid(h), "{01234567-89ab-cdef-fedc-ba9876543210}");
        assert_eq!(format_guid(1), "{00000000-0000-0000-0000-000000000001}");
    }
}
