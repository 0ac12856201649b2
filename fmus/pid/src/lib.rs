//! The PID FMU: the C ABI of `jointdf_fmus::pid::PidFmu`.

fmi2_export::export_fmu!(jointdf_fmus::pid::PidFmu);
