//! The checks of a Co-Simulation step's arguments that every FMU makes the
//! same way.

use crate::log::{Function, Log};
use crate::status::{Outcome, Refusal};

/// The end of the step from `current_communication_point` over
/// `communication_step_size`, if the step is one the instance at `time` may
/// take: a positive finite size, a start at the FMU's time (within the
/// round-off importers accumulate when they add up step sizes), and an end
/// not after the `stop_time` of the experiment's setup.
pub fn step_end(
    logger: &impl Log,
    time: f64,
    stop_time: Option<f64>,
    current_communication_point: f64,
    communication_step_size: f64,
) -> Outcome<f64> {
    let (t, h) = (current_communication_point, communication_step_size);
    if !(h.is_finite() && h > 0.0) {
        return Err(Refusal::error(format!(
            "communicationStepSize = {h} must be a positive finite number"
        )));
    }
    if !t.is_finite() || (t - time).abs() > communication_point_tolerance(time, h) {
        return Err(Refusal::error(format!(
            "currentCommunicationPoint = {t} is not the FMU's time {time}; \
             each step must start where the previous one ended"
        )));
    }
    let t_end = t + h;
    if let Some(stop) = stop_time
        && t_end > stop + communication_point_tolerance(stop, h)
    {
        return Err(Refusal::error(format!(
            "the step would end at t = {t_end}, after the stopTime {stop} given to {}",
            logger.function_name(Function::SetupExperiment)
        )));
    }
    Ok(t_end)
}

/// How far a communication point may lie from the FMU's time and still be the
/// same point: importers accumulate round-off when they add up step sizes.
fn communication_point_tolerance(time: f64, step: f64) -> f64 {
    1e-6 * step + 64.0 * f64::EPSILON * time.abs().max(1.0)
}
