//! The Robot2R FMU in FMI 3.0: the C ABI of `jointdf_fmus::robot2r::Robot2R`.

fmi3_export::export_fmu3!(jointdf_fmus::robot2r::Robot2R);
