//! The jointdf models as FMUs: one variable table and one small adapter per model,
//! from the pure physics (`jointdf-physics`) to the FMI export layer (`fmi2-export`).
//! The `fmus/*` crates export them with `fmi2_export::export_fmu!` (FMI 2.0) and, in
//! `fmus/*-fmi3`, `fmi3_export::export_fmu3!` (FMI 3.0).
#![forbid(unsafe_code)]

pub mod pid;
pub mod robot2r;
pub mod vsc;

/// Largest magnitude of a Real parameter the FMUs accept at initialisation (and on a
/// retune). Beyond it the products in the equations (`m r^2`, `omega_n^2 e`, the kinetic
/// energy, ...) overflow to infinity or NaN, which the step would only report later as a
/// non-finite state without naming the parameter. Physical values in SI units are far
/// below it (`Km = 1e8` is a very stiff joint).
pub const MAX_PARAMETER: f64 = 1e15;

/// Refuses a Real parameter of model `M` whose magnitude exceeds [`MAX_PARAMETER`],
/// naming it.
pub(crate) fn check_magnitudes<M: fmu_model::Model>(model: &M) -> Result<(), String> {
    use fmu_model::{Causality, Value};
    for var in M::variables() {
        if let (Causality::Parameter, Value::Real(a)) = (var.causality, &var.value) {
            let x = (a.get)(model);
            if x.abs() > MAX_PARAMETER {
                let name = var.name;
                return Err(format!(
                    "invalid parameter {name}: {name} = {x:e} is too large: |{name}| must be \
                     <= {MAX_PARAMETER:e} (larger values overflow the equations)"
                ));
            }
        }
    }
    Ok(())
}

/// fmi2GetDirectionalDerivative from the partial derivatives of a model, by variable
/// name: `dv_unknown[i] = sum_j partial(unknown_i, known_j) dv_known[j]` (the export layer
/// has checked the references and the lengths).
pub(crate) fn directional_from_partials<M: fmu_model::Model>(
    unknowns: &[u32],
    knowns: &[u32],
    dv_known: &[f64],
    dv_unknown: &mut [f64],
    partial: impl Fn(&str, &str) -> f64,
) {
    let name = |vr: u32| M::variables()[vr as usize].name;
    for (out, &u) in dv_unknown.iter_mut().zip(unknowns) {
        *out = knowns
            .iter()
            .zip(dv_known)
            .map(|(&k, dv)| partial(name(u), name(k)) * dv)
            .sum();
    }
}

/// One FMU of the project, for the build tool and the modelDescription tests.
pub struct FmuSpec {
    pub model_identifier: &'static str,
    /// Name of the `cdylib` target (`lib<name>.so`) that exports it.
    pub lib_name: &'static str,
    pub model_description: fn() -> String,
    pub documentation: fn() -> String,
    /// Name of the `cdylib` target of the FMI 3.0 FMU (`fmus/<name>-fmi3`).
    pub fmi3_lib_name: &'static str,
    /// The FMI 3.0 modelDescription.xml, from the same variable table.
    pub fmi3_model_description: fn() -> String,
}

macro_rules! spec {
    ($model:ty, $lib:literal, $lib3:literal) => {
        FmuSpec {
            fmi3_lib_name: $lib3,
            fmi3_model_description: fmi3_export::description::model_description::<$model>,
            model_identifier: <$model as fmu_model::Model>::info().model_identifier,
            lib_name: $lib,
            model_description: fmi2_export::description::model_description::<$model>,
            documentation: fmi2_export::description::documentation_html::<$model>,
        }
    };
}

/// Every FMU the project ships.
pub fn all() -> Vec<FmuSpec> {
    vec![
        spec!(vsc::Vsc, "vsc", "vsc_fmi3"),
        spec!(pid::PidFmu, "pid", "pid_fmi3"),
        spec!(robot2r::Robot2R, "robot2r", "robot2r_fmi3"),
    ]
}
