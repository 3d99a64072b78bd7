//! One FMU instance as any FMI version sees it: its interface, its phase, its
//! experiment, its simulation, and what each call does to them.
//!
//! The face has already checked the pointers and, in its own state machine,
//! that the call is allowed in the instance's phase when it calls in here. A
//! method returns a [`Success`] or a [`Refusal`] with its message; it logs
//! warnings and events itself, and leaves logging a refusal to the face.

use std::fmt::Display;

use fmu_boundary::step::{check_times, step_end};
use fmu_boundary::variable::{self, Stored};
use fmu_boundary::{Described, FmuStates};

use crate::core::{Function, InterfaceKind, Log, Outcome, Phase, Refusal, Success};
use crate::interface::{
    Causality, DEFAULT_EXPERIMENT, EVENT_INDICATOR_VARIABLES, GUID, Kind, Role,
    STEP_VALUE_POSITIONS, VARIABLES, ValueReference, Variability, Variable,
};
use crate::model::{Evaluation, Motion};
use crate::simulation::Simulation;

pub(super) const OK: Outcome = Ok(Success::Ok);

/// A refusal at the level of an error, as an [`Outcome`] of any type.
pub(super) fn refuse<T>(message: String) -> Outcome<T> {
    Err(Refusal::error(message))
}

/// The smallest relative tolerance the integrator is given: below it, `f64`
/// round-off dominates the error estimate.
pub const MIN_TOLERANCE: f64 = 1e-14;

/// The arguments of the experiment's setup, or the `<DefaultExperiment>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub tolerance: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
}

impl Default for Experiment {
    fn default() -> Self {
        Self {
            tolerance: DEFAULT_EXPERIMENT.tolerance,
            start_time: DEFAULT_EXPERIMENT.start_time,
            stop_time: None,
        }
    }
}

/// Everything an FMU state saves and restores: what instantiation or a reset
/// starts afresh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FmuState {
    pub phase: Phase,
    pub experiment: Experiment,
    pub simulation: Simulation,
    /// Per variable (index in `VARIABLES`): whether its clamping was logged,
    /// so that it is logged once per run, not at every step.
    pub clamp_logged: [bool; VARIABLES.len()],
}

impl Default for FmuState {
    fn default() -> Self {
        Self {
            phase: Phase::Instantiated,
            experiment: Experiment::default(),
            simulation: Simulation::default(),
            clamp_logged: [false; VARIABLES.len()],
        }
    }
}

/// One instance of the FMU, talking to the importer through the face's logger `L`.
#[derive(Debug)]
pub struct Instance<L> {
    /// What the instance was instantiated for; fixed for its life.
    pub(super) interface: InterfaceKind,
    pub(super) logger: L,
    pub(super) current: FmuState,
    /// The FMU states handed out to the importer and not yet freed.
    pub(super) states: FmuStates<FmuState>,
}

impl<L: Log> Instance<L> {
    /// An instance of `interface` for the FMU of `guid`.
    pub fn instantiate(
        interface: InterfaceKind,
        guid: &str,
        logger: L,
    ) -> Result<Self, (L, Refusal)> {
        if guid != GUID {
            let message = format!(
                "{} \"{guid}\" does not name this FMU, whose model description gives {GUID}; the model description and the binary do not belong together",
                logger.identity_argument()
            );
            return Err((logger, Refusal::error(message)));
        }
        let instance = Self {
            interface,
            logger,
            current: FmuState::default(),
            states: FmuStates::default(),
        };
        instance
            .logger
            .event(&format!("instantiated for {interface}"));
        Ok(instance)
    }

    /// The interface the instance was instantiated for.
    pub fn interface(&self) -> InterfaceKind {
        self.interface
    }

    /// The importer's logger.
    pub fn logger(&self) -> &L {
        &self.logger
    }

    /// The importer's logger, to change what it passes on.
    pub fn logger_mut(&mut self) -> &mut L {
        &mut self.logger
    }

    /// The simulation: variables, time, integrator.
    pub fn simulation(&self) -> &Simulation {
        &self.current.simulation
    }

    /// Puts the instance into the error phase, after a failure that left it
    /// in an unknown state (a panic caught at the C ABI).
    pub fn enter_error_phase(&mut self) {
        self.current.phase = Phase::Error;
    }

    /// The state machine's phase.
    pub fn phase(&self) -> Phase {
        self.current.phase
    }

    /// Sets the tolerance, start and stop time (FMI 2.0: `fmi2SetupExperiment`).
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Outcome {
        check_times(start_time, stop_time)?;
        let mut status = Success::Ok;
        let tolerance = match tolerance {
            None => DEFAULT_EXPERIMENT.tolerance,
            Some(t) if !(t.is_finite() && t > 0.0) => {
                return refuse(format!(
                    "tolerance = {t} must be a positive number, such as 1e-6"
                ));
            }
            Some(t) if t < MIN_TOLERANCE => {
                self.logger.warning(&format!(
                    "{}: tolerance = {t:e} is below what double precision can meet; using {MIN_TOLERANCE:e}",
                    self.logger.function_name(Function::SetupExperiment)
                ));
                status = Success::Warning;
                MIN_TOLERANCE
            }
            Some(t) => t,
        };
        self.current.experiment = Experiment {
            tolerance,
            start_time,
            stop_time,
        };
        Ok(status)
    }

    /// Enters initialization mode at the start time.
    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.current.simulation.time = self.current.experiment.start_time;
        self.current.phase = Phase::InitializationMode;
        self.logger.event("entered initialization mode");
        OK
    }

    /// Leaves initialization mode: into step mode (Co-Simulation), or into
    /// event mode with the mode of the initial state (Model Exchange).
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        let time = self.current.simulation.time;
        match self.interface {
            InterfaceKind::CoSimulation => {
                self.current.phase = Phase::StepMode;
                self.logger.event(&format!(
                    "initialized at t = {time} s with relative tolerance {:e}",
                    self.current.experiment.tolerance
                ));
            }
            InterfaceKind::ModelExchange => {
                self.current.simulation.update_mode();
                self.current.phase = Phase::EventMode;
                self.logger.event(&format!(
                    "initialized at t = {time} s, {} (Model Exchange: the importer's solver integrates)",
                    match self.current.simulation.motion() {
                        Motion::Rolling => "rolling",
                        Motion::Stopped => "at rest",
                    }
                ));
            }
        }
        OK
    }

    /// Ends the simulation; values can still be read.
    pub fn terminate(&mut self) -> Outcome {
        self.current.phase = Phase::Terminated;
        self.logger.event(&format!(
            "terminated at t = {} s",
            self.current.simulation.time
        ));
        OK
    }

    /// Back to the start values, as after instantiation.
    pub fn reset(&mut self) -> Outcome {
        self.current = FmuState::default();
        self.logger.event("reset to the start values");
        OK
    }

    /// Reads Reals: stored variables as they are, outputs and state
    /// derivatives computed from them.
    pub fn get_real(&self, vrs: &[ValueReference], values: &mut [f64]) -> Outcome {
        // After a step the model at the current variables is at hand, and
        // every value is read in one pass; anything else (an event
        // indicator, a value reference of no Real, a value that is not
        // finite, no stored evaluation) takes the general way, which gives
        // the same values or the refusal.
        if let Some(evaluation) = self.current.simulation.stored_evaluation()
            && self.read_reals(evaluation, vrs, values)
        {
            return OK;
        }
        self.get_real_evaluating(vrs, values)
    }

    /// Reads every value of `vrs` from the variables and `evaluation`, the
    /// model at them, if each is a finite value of a Real variable there;
    /// whether it did. It stops at the first that is not, leaving the
    /// values after it as they were.
    #[inline]
    fn read_reals(
        &self,
        evaluation: &Evaluation,
        vrs: &[ValueReference],
        values: &mut [f64],
    ) -> bool {
        let step_values = self.current.simulation.variables.step_values(evaluation);
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            let position = usize::try_from(vr)
                .ok()
                .and_then(|vr| STEP_VALUE_POSITIONS.get(vr));
            match position.and_then(|&position| step_values.get(usize::from(position))) {
                Some(&found) if found.is_finite() => *value = found,
                _ => return false,
            }
        }
        true
    }

    /// [`Instance::get_real`] in general: every value reference checked
    /// before any value is read, the model evaluated once if a computed
    /// value is asked for, the refusal of a value that is not finite.
    fn get_real_evaluating(&self, vrs: &[ValueReference], values: &mut [f64]) -> Outcome {
        // The quick check of every call; the one that explains a refusal only
        // when it fails.
        let all_real = vrs
            .iter()
            .all(|&vr| Variable::find(vr).is_some_and(|v| v.kind == Kind::Real));
        if !all_real {
            variable::all_of_kind::<Variable>(&self.logger, vrs, Kind::Real)?;
        }
        let simulation = &self.current.simulation;
        let mut evaluation: Option<Evaluation> = None;
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            // The model is evaluated once per call, and only if a computed value is asked for.
            let found = match simulation.variables.real(vr) {
                Some(stored) => Some(stored),
                None => match EVENT_INDICATOR_VARIABLES.iter().position(|&i| i == vr) {
                    Some(i) => Some(simulation.event_indicators()[i]),
                    None => {
                        let e = evaluation.get_or_insert_with(|| simulation.evaluation());
                        simulation.variables.real_or_computed(e, vr)
                    }
                },
            };
            *value = found.ok_or_else(|| format!("value reference {vr} has no value"))?;
            if !value.is_finite() {
                let name = Variable::find(vr).map_or("?", |v| v.name);
                return refuse(format!(
                    "{name} = {value} is not finite: the state, inputs and parameters are \
                     beyond what f64 can evaluate the model at (a speed, force or coefficient \
                     many orders of magnitude above a car's); bring them back into a physical range"
                ));
            }
        }
        OK
    }

    /// Sets Reals: all values are checked before any is stored, so a refused
    /// call changes nothing.
    pub fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> Outcome {
        // One value is checked and stored in one pass; more are all checked first.
        if vrs.len() > 1 {
            for (&vr, &value) in vrs.iter().zip(values) {
                let variable = self.settable(vr, Kind::Real)?;
                self.admit_real(variable, value)?;
            }
        }
        let mut status = Success::Ok;
        for (&vr, &value) in vrs.iter().zip(values) {
            let variable = self.settable(vr, Kind::Real)?;
            let stored = match self.admit_real(variable, value)? {
                Stored::AsGiven => value,
                Stored::Clamped(clamped) => {
                    self.warn_clamped(variable, value, clamped);
                    status = Success::Warning;
                    clamped
                }
            };
            let simulation = &mut self.current.simulation;
            if let Some(slot) = simulation.variables.real_mut(vr) {
                *slot = stored;
            }
            if variable.role == Role::Parameter {
                simulation.forget_last_stage();
            }
        }
        Ok(status)
    }

    /// Reads Integers.
    pub fn get_integer(&self, vrs: &[ValueReference], values: &mut [i32]) -> Outcome {
        variable::all_of_kind::<Variable>(&self.logger, vrs, Kind::Integer)?;
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self
                .current
                .simulation
                .variables
                .integer(vr)
                .ok_or_else(|| format!("value reference {vr} has no value"))?;
        }
        OK
    }

    /// Sets Integers: inputs outside their range are clamped, parameters
    /// outside it (a `tyreModel` code other than 1 and 2) are refused.
    pub fn set_integer(&mut self, vrs: &[ValueReference], values: &[i32]) -> Outcome {
        for (&vr, &value) in vrs.iter().zip(values) {
            let variable = self.settable(vr, Kind::Integer)?;
            self.admit_integer(variable, value)?;
        }
        let mut status = Success::Ok;
        for (&vr, &value) in vrs.iter().zip(values) {
            let variable = self.settable(vr, Kind::Integer)?;
            let stored = self.admit_integer(variable, value)?;
            if stored != value {
                self.warn_clamped(variable, value, stored);
                status = Success::Warning;
            }
            let simulation = &mut self.current.simulation;
            simulation
                .variables
                .set_integer(vr, stored)
                .ok_or_else(|| format!("{} = {stored} cannot be stored", variable.name))?;
            if variable.role == Role::Parameter {
                simulation.forget_last_stage();
            }
        }
        Ok(status)
    }

    /// Whether setting these Integers in continuous-time mode changes nothing:
    /// every value is the one its discrete input already holds. The standard
    /// lets a discrete input change only in event mode, but importers that set
    /// every input at every solver call (fmpy's CVode does) set it to its
    /// unchanged value there too; a new value is still refused.
    pub fn holds_integer_inputs(&self, vrs: &[ValueReference], values: &[i32]) -> bool {
        self.current.phase == Phase::ContinuousTimeMode
            && !vrs.is_empty()
            && vrs.iter().zip(values).all(|(&vr, &value)| {
                Variable::find(vr).is_some_and(|v| v.causality == Causality::Input)
                    && self.current.simulation.variables.integer(vr) == Some(value)
            })
    }

    /// Reads or sets Booleans or Strings: this FMU has no such variables, so
    /// only an empty request succeeds.
    pub fn refuse_unknown_kind(&self, vrs: &[ValueReference], kind: Kind) -> Outcome {
        variable::all_of_kind::<Variable>(&self.logger, vrs, kind)
    }

    /// Reads or sets values of a type the face has and the model description
    /// gives no variable of (FMI 3.0's `Float32`, `Binary`, `Clock`, ...):
    /// only an empty request succeeds.
    pub fn refuse_type(&self, vrs: &[ValueReference], type_name: &str) -> Outcome {
        variable::refuse_type::<Variable>(&self.logger, vrs, type_name)
    }

    /// A Co-Simulation step: integrates from the FMU's time to
    /// `current_communication_point + communication_step_size`.
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Outcome {
        let time = self.current.simulation.time;
        let h = communication_step_size;
        let t_end = step_end(
            &self.logger,
            time,
            self.current.experiment.stop_time,
            current_communication_point,
            h,
        )?;
        let tolerance = self.current.experiment.tolerance;
        let logger = &self.logger;
        let advanced = self
            .current
            .simulation
            .advance_to(t_end, tolerance, |change| {
                logger.event_with(|| match change.motion {
                    Motion::Stopped => format!("the car came to rest at t = {} s", change.time),
                    Motion::Rolling => format!("the car pulled away at t = {} s", change.time),
                });
            });
        match advanced {
            Ok(stats) => {
                // Formatted only when asked for: a step allocates nothing.
                self.logger.detail_with(|| {
                    format!(
                        "step to t = {t_end} s: {} steps accepted, {} rejected, {} evaluations",
                        stats.accepted, stats.rejected, stats.evaluations
                    )
                });
                OK
            }
            Err(error) => {
                self.current.phase = Phase::Error;
                refuse(format!(
                    "the step from t = {time} s to {t_end} s failed: {error}; the instance stays at t = {time} s \
                     (restore an earlier FMU state or reset it to go on)"
                ))
            }
        }
    }

    /// The time of the last completed step (FMI 2.0: `fmi2LastSuccessfulTime`).
    pub fn last_successful_time(&self) -> f64 {
        self.current.simulation.time
    }

    /// The variable behind `vr` if the importer may set it now, as `kind`.
    #[inline]
    fn settable(&self, vr: ValueReference, kind: Kind) -> Outcome<&'static Variable> {
        // A continuous input may be set in every phase in which the face's
        // state machine lets the call through: what a master sets at every
        // step, decided without the general rules below.
        match Variable::find(vr) {
            Some(variable)
                if variable.kind == kind
                    && variable.role == Role::Input
                    && variable.variability == Variability::Continuous =>
            {
                Ok(variable)
            }
            _ => self.settable_in_general(vr, kind),
        }
    }

    /// [`Instance::settable`] for any variable, with the refusal that says
    /// why not.
    fn settable_in_general(&self, vr: ValueReference, kind: Kind) -> Outcome<&'static Variable> {
        let variable = variable::of_kind::<Variable>(&self.logger, vr, kind)?;
        let phase = self.current.phase;
        let name = variable.name;
        match variable.role {
            Role::Output => {
                return refuse(format!(
                    "{name} (value reference {vr}) is an output computed by the model; it cannot be set"
                ));
            }
            Role::Derivative => {
                return refuse(format!(
                    "{name} (value reference {vr}) is a state derivative computed by the model; it cannot be set"
                ));
            }
            Role::EventIndicator => {
                return refuse(format!(
                    "{name} (value reference {vr}) is an event indicator computed by the model; it cannot be set"
                ));
            }
            _ => {}
        }
        let initialized = matches!(
            phase,
            Phase::StepMode | Phase::EventMode | Phase::ContinuousTimeMode
        );
        if phase == Phase::ContinuousTimeMode
            && variable.causality == Causality::Input
            && variable.variability != Variability::Continuous
        {
            return refuse(format!(
                "{name} (value reference {vr}) is a discrete input; it can change only at an event: \
                 call {} first (setting it to its current value is accepted)",
                self.logger.function_name(Function::EnterEventMode)
            ));
        }
        if phase == Phase::ContinuousTimeMode && variable.role == Role::State {
            return refuse(format!(
                "{name} (value reference {vr}) is a continuous state; in continuous-time mode \
                 the solver sets it with {}",
                self.logger.function_name(Function::SetContinuousStates)
            ));
        }
        if initialized && variable.causality != Causality::Input {
            let what = if variable.role == Role::State {
                "the initial value of a state"
            } else {
                "a fixed parameter"
            };
            return refuse(format!(
                "{name} (value reference {vr}) is {what}; it can be set only before \
                 {}, and the instance is in the state {}",
                self.logger.function_name(Function::ExitInitializationMode),
                self.logger.phase_name(phase)
            ));
        }
        Ok(variable)
    }

    /// Whether `value` may be stored in `variable`, and how.
    #[inline]
    fn admit_real(&self, variable: &Variable, value: f64) -> Outcome<Stored> {
        // A finite value within the range is stored as given; the current
        // value is looked up only for the message of a refusal.
        if value.is_finite() && variable.contains(value) {
            return Ok(Stored::AsGiven);
        }
        let current = self
            .current
            .simulation
            .variables
            .real(variable.value_reference);
        variable::admit_real(variable, value, current.unwrap_or(f64::NAN))
    }

    /// The value to store for `value` in an Integer variable. A parameter's
    /// range is the set of its codes (the `interface` tests check that every
    /// value in it is stored), so refusing what lies outside it suffices.
    fn admit_integer(&self, variable: &Variable, value: i32) -> Outcome<i32> {
        let current = self
            .current
            .simulation
            .variables
            .integer(variable.value_reference);
        variable::admit_integer(variable, value, current)
    }

    /// Logs that an input was clamped, once per variable and run (until a reset or a restored FMU state).
    /// The values are formatted only for that one message, so that a clamped
    /// input costs no allocation at every step of a running simulation.
    fn warn_clamped(&mut self, variable: &Variable, given: impl Display, stored: impl Display) {
        let logged = &mut self.current.clamp_logged[variable.index()];
        if !*logged {
            *logged = true;
            self.logger
                .warning(&variable::clamped_warning(variable, given, stored));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::test_logger::test_instance;
    use crate::core::{LogKind, Severity};
    use crate::interface::vr;

    // Ranges from modelDescription.xml: delta in [-0.5, 0.5] rad, m >= 1 kg,
    // gear in 1..=5, tyreModel in 1..=2.

    fn real(instance: &Instance<impl Log>, vr: ValueReference) -> f64 {
        let mut value = [f64::NAN];
        instance.get_real(&[vr], &mut value).unwrap();
        value[0]
    }

    fn initialized(
        interface: InterfaceKind,
    ) -> Instance<crate::core::test_logger::RecordingLogger> {
        let mut instance = test_instance(interface);
        instance.enter_initialization_mode().unwrap();
        instance.exit_initialization_mode().unwrap();
        instance
    }

    #[test]
    fn a_co_simulation_instance_passes_through_its_phases_and_a_reset_starts_again() {
        let mut instance = test_instance(InterfaceKind::CoSimulation);
        assert_eq!(instance.phase(), Phase::Instantiated);
        assert_eq!(instance.setup_experiment(Some(1e-6), 2.0, None), OK);
        instance.enter_initialization_mode().unwrap();
        assert_eq!(instance.phase(), Phase::InitializationMode);
        instance.exit_initialization_mode().unwrap();
        assert_eq!(instance.phase(), Phase::StepMode);
        assert_eq!(instance.do_step(2.0, 0.25), OK);
        assert_eq!(instance.last_successful_time(), 2.25);
        instance.terminate().unwrap();
        assert_eq!(instance.phase(), Phase::Terminated);
        instance.reset().unwrap();
        assert_eq!(instance.phase(), Phase::Instantiated);
        assert_eq!(instance.simulation().time, DEFAULT_EXPERIMENT.start_time);
        let events = instance.logger().of(LogKind::Event);
        assert!(
            events[0].contains("instantiated for Co-Simulation"),
            "{events:?}"
        );
        assert!(
            events
                .iter()
                .any(|e| e.contains("terminated at t = 2.25 s")),
            "{events:?}"
        );
    }

    #[test]
    fn the_event_indicator_variables_read_the_event_indicators() {
        use crate::interface::vr;
        let mut instance = initialized(InterfaceKind::ModelExchange);
        instance.enter_continuous_time_mode().unwrap();
        let beta = 0.3;
        let mut x = [0.0; 6];
        instance.get_continuous_states(&mut x).unwrap();
        x[3] = beta;
        instance.set_continuous_states(&x).unwrap();
        let mut read = [0.0; 2];
        instance
            .get_real(&[vr::z_motion, vr::z_heading], &mut read)
            .unwrap();
        let mut indicators = [0.0; 2];
        instance.get_event_indicators(&mut indicators).unwrap();
        assert_eq!(read, indicators);
        // The heading indicator of docs/fmu.md: cos(beta).
        assert_eq!(read[1], libm::cos(beta));
    }

    #[test]
    fn a_model_exchange_instance_leaves_initialization_in_event_mode() {
        let instance = initialized(InterfaceKind::ModelExchange);
        assert_eq!(instance.phase(), Phase::EventMode);
    }

    #[test]
    fn a_foreign_guid_is_refused_and_the_logger_handed_back() {
        let refused = Instance::instantiate(
            InterfaceKind::CoSimulation,
            "{not-this-fmu}",
            crate::core::test_logger::RecordingLogger::default(),
        );
        let (_logger, refusal) = refused.expect_err("a foreign GUID is refused");
        assert_eq!(refusal.severity(), Severity::Error);
        assert!(refusal.message().contains("{not-this-fmu}"), "{refusal}");
    }

    #[test]
    fn an_output_is_refused_in_every_phase_that_sets_values() {
        let mut instance = test_instance(InterfaceKind::CoSimulation);
        let refusal = instance.set_real(&[vr::a_y], &[1.0]).unwrap_err();
        assert!(
            refusal
                .message()
                .contains("a_y (value reference 21) is an output"),
            "{refusal}"
        );
        instance.enter_initialization_mode().unwrap();
        assert!(instance.set_real(&[vr::a_y], &[1.0]).is_err());
        instance.exit_initialization_mode().unwrap();
        assert!(instance.set_real(&[vr::a_y], &[1.0]).is_err());
    }

    #[test]
    fn a_parameter_is_refused_after_initialization_naming_the_phase_in_the_faces_words() {
        let mut instance = initialized(InterfaceKind::CoSimulation);
        let mass = real(&instance, vr::m);
        let refusal = instance.set_real(&[vr::m], &[1500.0]).unwrap_err();
        assert_eq!(refusal.severity(), Severity::Error);
        assert!(refusal.message().contains("a fixed parameter"), "{refusal}");
        // The test logger calls the phase "step mode".
        assert!(
            refusal.message().ends_with("in the state step mode"),
            "{refusal}"
        );
        assert_eq!(real(&instance, vr::m), mass);
    }

    #[test]
    fn in_continuous_time_mode_states_and_new_discrete_inputs_are_refused() {
        let mut instance = initialized(InterfaceKind::ModelExchange);
        instance.enter_continuous_time_mode().unwrap();
        let refusal = instance.set_real(&[vr::v], &[5.0]).unwrap_err();
        assert!(
            refusal.message().contains("set-continuous-states"),
            "{refusal}"
        );
        let refusal = instance.set_integer(&[vr::gear], &[4]).unwrap_err();
        assert!(refusal.message().contains("discrete input"), "{refusal}");
        // Its current value (the start value 3) changes nothing and is let through.
        assert!(instance.holds_integer_inputs(&[vr::gear], &[3]));
        assert!(!instance.holds_integer_inputs(&[vr::gear], &[4]));
    }

    #[test]
    fn a_step_from_another_time_is_refused_and_changes_nothing() {
        let mut instance = initialized(InterfaceKind::CoSimulation);
        let refusal = instance.do_step(1.0, 0.1).unwrap_err();
        assert!(
            refusal.message().contains("is not the FMU's time 0"),
            "{refusal}"
        );
        assert_eq!(instance.phase(), Phase::StepMode);
        assert_eq!(instance.last_successful_time(), 0.0);
    }

    #[test]
    fn an_input_outside_its_range_is_clamped_with_a_warning_logged_once_per_run() {
        let mut instance = initialized(InterfaceKind::CoSimulation);
        assert_eq!(
            instance.set_real(&[vr::delta], &[0.7]),
            Ok(Success::Warning)
        );
        assert_eq!(real(&instance, vr::delta), 0.5);
        assert_eq!(
            instance.set_real(&[vr::delta], &[-2.0]),
            Ok(Success::Warning)
        );
        assert_eq!(real(&instance, vr::delta), -0.5);
        assert_eq!(
            instance.set_integer(&[vr::gear], &[9]),
            Ok(Success::Warning)
        );
        let mut gear = [0];
        instance.get_integer(&[vr::gear], &mut gear).unwrap();
        assert_eq!(gear, [5]);
        let warnings = instance.logger().of(LogKind::Warning);
        assert_eq!(warnings.len(), 2, "one per variable: {warnings:?}");
        assert!(
            warnings[0].starts_with("delta = 0.7 is outside its range"),
            "{warnings:?}"
        );
        instance.reset().unwrap();
        assert_eq!(
            instance.set_real(&[vr::delta], &[0.7]),
            Ok(Success::Warning)
        );
        assert_eq!(instance.logger().of(LogKind::Warning).len(), 3);
    }

    #[test]
    fn a_value_outside_a_parameters_range_is_refused_and_nothing_is_stored() {
        let mut instance = test_instance(InterfaceKind::CoSimulation);
        let (mass, delta) = (real(&instance, vr::m), real(&instance, vr::delta));
        // All or nothing: the admissible delta is not stored either.
        let refusal = instance
            .set_real(&[vr::delta, vr::m], &[0.1, 0.5])
            .unwrap_err();
        assert!(
            refusal
                .message()
                .starts_with("m = 0.5 is outside its range"),
            "{refusal}"
        );
        assert_eq!(
            (real(&instance, vr::m), real(&instance, vr::delta)),
            (mass, delta)
        );
        assert!(instance.set_integer(&[vr::tyreModel], &[3]).is_err());
        assert!(instance.set_real(&[vr::delta], &[f64::NAN]).is_err());
        assert_eq!(real(&instance, vr::delta), delta);
    }

    #[test]
    fn a_tolerance_below_double_precision_is_raised_with_a_warning() {
        let mut instance = test_instance(InterfaceKind::CoSimulation);
        assert_eq!(
            instance.setup_experiment(Some(1e-20), 0.0, None),
            Ok(Success::Warning)
        );
        assert_eq!(instance.current.experiment.tolerance, MIN_TOLERANCE);
        assert!(instance.setup_experiment(Some(-1.0), 0.0, None).is_err());
        assert!(instance.setup_experiment(None, 1.0, Some(0.5)).is_err());
    }

    #[test]
    fn a_real_of_another_type_is_refused_with_the_function_to_use() {
        let instance = test_instance(InterfaceKind::CoSimulation);
        let refusal = instance.get_real(&[vr::gear], &mut [0.0]).unwrap_err();
        assert!(
            refusal
                .message()
                .contains("gear (value reference 5) is an Int32, not a Float64; use GetInt32"),
            "{refusal}"
        );
        assert!(instance.get_real(&[999_999], &mut [0.0]).is_err());
    }
}
