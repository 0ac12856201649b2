//! The Robot2R FMU: the C ABI of `jointdf_fmus::robot2r::Robot2R`.

fmi2_export::export_fmu!(jointdf_fmus::robot2r::Robot2R);
