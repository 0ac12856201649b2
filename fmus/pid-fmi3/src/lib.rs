//! The PID FMU in FMI 3.0: the C ABI of `jointdf_fmus::pid::PidFmu`.

fmi3_export::export_fmu3!(jointdf_fmus::pid::PidFmu);
