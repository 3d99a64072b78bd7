//! The checks of an experiment's start and stop time and of a Co-Simulation
//! step's arguments that every FMU makes the same way.

use crate::log::{Function, Log};
use crate::status::{Outcome, Refusal};

/// Whether `start_time` and `stop_time` can be an experiment's (FMI 2.0:
/// `fmi2SetupExperiment`, FMI 3.0: `fmi3EnterInitializationMode`): a finite
/// start, and a finite stop, if any, not before it.
pub fn check_times(start_time: f64, stop_time: Option<f64>) -> Outcome<()> {
    if !start_time.is_finite() {
        return Err(Refusal::error(format!(
            "startTime = {start_time} must be a finite number"
        )));
    }
    if let Some(stop) = stop_time
        && !(stop.is_finite() && stop >= start_time)
    {
        return Err(Refusal::error(format!(
            "stopTime = {stop} must be a finite number not before startTime = {start_time}"
        )));
    }
    Ok(())
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::RecordingLogger;

    #[test]
    fn a_step_starts_at_the_fmu_s_time_within_round_off_and_ends_by_the_stop_time() {
        let logger = RecordingLogger::default();
        // 0.1 added ten times is not 1.0, but within the tolerance of it.
        let summed = (0..10).fold(0.0, |t, _| t + 0.1);
        assert_ne!(summed, 1.0);
        assert_eq!(step_end(&logger, 1.0, None, summed, 0.5), Ok(summed + 0.5));
        assert!(step_end(&logger, 1.0, None, 1.001, 0.5).is_err());
        assert!(step_end(&logger, 0.0, None, 0.0, 0.0).is_err());
        assert!(step_end(&logger, 0.0, None, 0.0, f64::INFINITY).is_err());
        assert_eq!(
            step_end(&logger, 8.99, Some(9.0), 8.99, 0.01),
            Ok(8.99 + 0.01)
        );
        let refusal = step_end(&logger, 9.0, Some(9.0), 9.0, 0.01).unwrap_err();
        assert_eq!(
            refusal.message(),
            "the step would end at t = 9.01, after the stopTime 9 given to setup"
        );
    }

    #[test]
    fn an_experiment_starts_at_a_finite_time_and_stops_not_before_it() {
        assert_eq!(check_times(0.0, Some(9.0)), Ok(()));
        assert_eq!(check_times(0.0, None), Ok(()));
        assert!(check_times(f64::NAN, None).is_err());
        let refusal = check_times(1.0, Some(0.5)).unwrap_err();
        assert_eq!(
            refusal.message(),
            "stopTime = 0.5 must be a finite number not before startTime = 1"
        );
    }
}
