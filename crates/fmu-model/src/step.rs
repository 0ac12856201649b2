//! The checks of a Co-Simulation step's arguments, the same in every FMI version
//! (fmi2DoStep, fmi3DoStep): what the FMUs guarantee about the communication point and
//! the step size.

use crate::status::FmiError;

/// The end of the step from `t` by `h` of an instance at `time` with `stop_time`, or the
/// error `function` returns: `h` finite and > 0; `t` within `1e-9 (1 + |time|)` of the
/// instance's time; the end after the instance's time (a step below the resolution of
/// the time, or from a point accepted just before it, would not move it forward) and
/// not after stopTime (the same tolerance).
pub fn check_step(
    function: &str,
    t: f64,
    h: f64,
    time: f64,
    stop_time: Option<f64>,
) -> Result<f64, FmiError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(FmiError::error(format!(
            "{function}: communicationStepSize = {h} must be finite and > 0"
        )));
    }
    let tolerance = 1e-9 * (1.0 + time.abs());
    if !(t.is_finite() && (t - time).abs() <= tolerance) {
        return Err(FmiError::error(format!(
            "{function}: currentCommunicationPoint = {t} differs from the instance's time {time}"
        )));
    }
    let t_end = t + h;
    if t_end <= time {
        return Err(FmiError::error(format!(
            "{function}: the step from {t} by {h} ends at {t_end}, not after the instance's \
             time {time}: communicationStepSize is below the resolution of the time"
        )));
    }
    if let Some(stop) = stop_time
        && t_end > stop + 1e-9 * (1.0 + stop.abs())
    {
        return Err(FmiError::error(format!(
            "{function}: the step would end at {t_end}, after stopTime = {stop}"
        )));
    }
    Ok(t_end)
}
