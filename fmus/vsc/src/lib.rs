//! The VSC FMU: the C ABI of `jointdf_fmus::vsc::Vsc`.

fmi2_export::export_fmu!(jointdf_fmus::vsc::Vsc);
