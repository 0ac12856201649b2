//! The jointdf models as FMUs: one variable table and one small adapter per model,
//! from the pure physics (`jointdf-physics`) to the FMI export layer (`fmi2-export`).
//! The `fmus/*` crates export them with `fmi2_export::export_fmu!`.
#![forbid(unsafe_code)]

pub mod pid;
pub mod robot2r;
pub mod vsc;

/// One FMU of the project, for the build tool and the modelDescription tests.
pub struct FmuSpec {
    pub model_identifier: &'static str,
    /// Name of the `cdylib` target (`lib<name>.so`) that exports it.
    pub lib_name: &'static str,
    pub model_description: fn() -> String,
    pub documentation: fn() -> String,
}

macro_rules! spec {
    ($model:ty, $lib:literal) => {
        FmuSpec {
            model_identifier: <$model as fmi2_export::Model>::info().model_identifier,
            lib_name: $lib,
            model_description: fmi2_export::description::model_description::<$model>,
            documentation: fmi2_export::description::documentation_html::<$model>,
        }
    };
}

/// Every FMU the project ships.
pub fn all() -> Vec<FmuSpec> {
    vec![
        spec!(vsc::Vsc, "vsc"),
        spec!(pid::PidFmu, "pid"),
        spec!(robot2r::Robot2R, "robot2r"),
    ]
}
