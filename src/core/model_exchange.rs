//! What the Model Exchange functions do to an instance: the importer's solver
//! sets the time and the continuous states and reads the derivatives and the
//! event indicator; at an event, the event iteration settles the mode.
//!
//! The continuous states are `x, y, v, beta, psi, w_z`, in the order of
//! `ModelStructure/Derivatives` ([`CONTINUOUS_STATES`]). The discrete states
//! are the longitudinal mode, rolling or stopped ([`crate::model::Motion`]),
//! and the heading, forwards or tail first ([`crate::model::Heading`]): they
//! change only in event mode, so that between events the solver integrates
//! one smooth right-hand side, and the two event indicators
//! ([`crate::simulation::Simulation::event_indicators`]) tell the solver
//! where the car comes to rest or pulls away, and where a spinning car turns
//! tail first or forwards again.

use crate::core::instance::{Instance, OK, refuse};
use crate::core::{Log, Outcome, Phase};
use crate::interface::{
    CONTINUOUS_STATES, NUMBER_OF_EVENT_INDICATORS, STATE_DERIVATIVES, ValueReference, Variable,
};
use crate::model::{Heading, Motion, State, StateVector};
use crate::simulation::{ModeChange, STATE_NOMINALS};

/// What the event iteration reports (`fmi2EventInfo` in FMI 2.0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    /// This model has no time events.
    pub next_event_time: Option<f64>,
}

impl<L: Log> Instance<L> {
    /// Enters event mode.
    pub fn enter_event_mode(&mut self) -> Outcome {
        self.current.phase = Phase::EventMode;
        OK
    }

    /// The event iteration: one iteration settles the mode, so it never
    /// asks for another.
    pub fn new_discrete_states(&mut self) -> Outcome<EventInfo> {
        let update = self.current.simulation.update_mode();
        if let Some(change) = update.change {
            self.log_mode_change(change);
        }
        if let Some((time, heading)) = update.heading_change {
            self.logger.event_with(|| match heading {
                Heading::TailFirst => format!("the car turned tail first at t = {time} s"),
                Heading::Forwards => format!("the car faces forwards again at t = {time} s"),
            });
        }
        Ok(EventInfo {
            new_discrete_states_needed: false,
            terminate_simulation: false,
            nominals_of_continuous_states_changed: false,
            values_of_continuous_states_changed: update.state_changed,
            next_event_time: None,
        })
    }

    fn log_mode_change(&self, change: ModeChange) {
        self.logger.event_with(|| match change.motion {
            Motion::Stopped => format!("the car came to rest at t = {} s", change.time),
            Motion::Rolling => format!("the car pulled away at t = {} s", change.time),
        });
    }

    /// Enters continuous-time mode.
    pub fn enter_continuous_time_mode(&mut self) -> Outcome {
        self.current.phase = Phase::ContinuousTimeMode;
        OK
    }

    /// The solver completed a step: the model has no step events
    /// (`completedIntegratorStepNotNeeded="true"`), so it never asks for an
    /// event and never to terminate.
    pub fn completed_integrator_step(&mut self) -> Outcome<(bool, bool)> {
        Ok((false, false))
    }

    /// Sets the time. The model is autonomous: the time only counts, for
    /// messages and FMU states.
    pub fn set_time(&mut self, time: f64) -> Outcome {
        if !time.is_finite() {
            return refuse(format!("time = {time} must be a finite number"));
        }
        self.current.simulation.time = time;
        OK
    }

    /// Sets the continuous states: all or nothing.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Outcome {
        let x = state_vector(x, "nx")?;
        if let Some(i) = x.iter().position(|value| !value.is_finite()) {
            return refuse(format!(
                "x[{i}] = {}, the state {}, is not a finite number; the states stay as they were",
                x[i],
                name_of(CONTINUOUS_STATES[i])
            ));
        }
        self.current.simulation.variables.state = State::from_vector(&x);
        OK
    }

    /// Reads the continuous states.
    pub fn get_continuous_states(&self, x: &mut [f64]) -> Outcome {
        check_length(x.len(), "nx")?;
        x.copy_from_slice(
            self.current
                .simulation
                .variables
                .state
                .to_vector()
                .as_slice(),
        );
        OK
    }

    /// The state derivatives, in the current mode.
    pub fn get_derivatives(&self, derivatives: &mut [f64]) -> Outcome {
        check_length(derivatives.len(), "nx")?;
        let d = self.current.simulation.evaluation().derivatives.to_vector();
        if let Some(i) = d.iter().position(|value| !value.is_finite()) {
            return refuse(format!(
                "{} = {}: the state, inputs and parameters are beyond what f64 can evaluate \
                 the model at; bring them back into a physical range",
                name_of(STATE_DERIVATIVES[i]),
                d[i]
            ));
        }
        derivatives.copy_from_slice(d.as_slice());
        OK
    }

    /// The event indicators.
    pub fn get_event_indicators(&self, indicators: &mut [f64]) -> Outcome {
        if indicators.len() != NUMBER_OF_EVENT_INDICATORS {
            return refuse(format!(
                "ni = {} but this FMU has {NUMBER_OF_EVENT_INDICATORS} event indicators \
                 (numberOfEventIndicators in the model description)",
                indicators.len()
            ));
        }
        let z = self.current.simulation.event_indicators();
        if let Some(i) = z.iter().position(|value| !value.is_finite()) {
            return refuse(format!(
                "event indicator {i} is {}: the state, inputs and parameters are beyond what \
                 f64 can evaluate the model at",
                z[i]
            ));
        }
        indicators.copy_from_slice(&z);
        OK
    }

    /// The nominals of the continuous states: their `nominal` attributes.
    pub fn get_nominals_of_continuous_states(&self, nominals: &mut [f64]) -> Outcome {
        check_length(nominals.len(), "nx")?;
        nominals.copy_from_slice(STATE_NOMINALS.as_slice());
        OK
    }
}

/// The name of the variable `vr`, for messages.
fn name_of(vr: ValueReference) -> &'static str {
    Variable::find(vr).map_or("?", |v| v.name)
}

/// Refuses an array length that is not the number of continuous states.
fn check_length(n: usize, name: &str) -> Outcome<()> {
    if n == CONTINUOUS_STATES.len() {
        Ok(())
    } else {
        refuse(format!(
            "{name} = {n} but this FMU has {} continuous states (x, y, v, beta, psi, w_z)",
            CONTINUOUS_STATES.len()
        ))
    }
}

fn state_vector(x: &[f64], name: &str) -> Outcome<StateVector> {
    check_length(x.len(), name)?;
    Ok(StateVector::from_column_slice(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::InterfaceKind;
    use crate::core::test_logger::test_instance;

    #[test]
    fn a_non_finite_state_is_refused_by_name_and_changes_nothing() {
        let mut instance = test_instance(InterfaceKind::ModelExchange);
        let before = instance.simulation().variables.state;
        let refusal = instance
            .set_continuous_states(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0])
            .unwrap_err();
        assert!(refusal.message().contains("the state v,"), "{refusal}");
        assert_eq!(instance.simulation().variables.state, before);
    }

    #[test]
    fn continuous_states_are_the_state_vector_in_the_order_of_the_derivatives() {
        use crate::interface::vr;
        assert_eq!(
            CONTINUOUS_STATES,
            [vr::x, vr::y, vr::v, vr::beta, vr::psi, vr::w_z]
        );
        assert_eq!(
            STATE_DERIVATIVES,
            [
                vr::der_x,
                vr::der_y,
                vr::der_v,
                vr::der_beta,
                vr::der_psi,
                vr::der_w_z
            ]
        );
    }
}
