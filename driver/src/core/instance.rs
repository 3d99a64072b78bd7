//! One driver instance as any FMI version sees it: its phase, its
//! experiment, its variables, its course and controller, and what each call
//! does to them.
//!
//! The face has already checked the pointers and, in its own state machine,
//! that the call is allowed in the instance's phase when it calls in here. A
//! method returns a [`Success`] or a [`Refusal`] with its message; it logs
//! warnings and events itself, and leaves logging a refusal to the face.

use std::fmt::Display;

use crate::controller::{self, Shift};
use crate::core::snapshot::FmuStates;
use crate::core::{Function, InterfaceKind, Log, Outcome, Phase, Refusal, Success};
use crate::course::{Course, DS};
use crate::interface::{
    Causality, DEFAULT_EXPERIMENT, GUID, Kind, Outputs, Parameters, VARIABLES, ValueReference,
    Variable, Variables,
};

pub(super) const OK: Outcome = Ok(Success::Ok);

/// A refusal at the level of an error, as an [`Outcome`] of any type.
pub(super) fn refuse<T>(message: String) -> Outcome<T> {
    Err(Refusal::error(message))
}

/// The start and stop time of the experiment's setup, or the
/// `<DefaultExperiment>`'s start. The driver has no integrator, so it has
/// no use for a tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub start_time: f64,
    pub stop_time: Option<f64>,
}

impl Default for Experiment {
    fn default() -> Self {
        Self {
            start_time: DEFAULT_EXPERIMENT.start_time,
            stop_time: None,
        }
    }
}

/// Everything an FMU state saves and restores: what instantiation or a reset
/// starts afresh. The course is not part of it: it follows from the
/// parameters, and the instance builds it again when a restored state's
/// parameters differ from those it was built for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FmuState {
    pub phase: Phase,
    pub experiment: Experiment,
    /// The time of the last communication point.
    pub time: f64,
    pub variables: Variables,
    pub controller: controller::State,
    /// The outputs of the last step (before the first: of
    /// `ExitInitializationMode`).
    pub outputs: Outputs,
    /// Per variable (index in `VARIABLES`): whether its clamping was logged,
    /// so that it is logged once per run, not at every step.
    pub clamp_logged: [bool; VARIABLES.len()],
}

/// The outputs until `ExitInitializationMode` computes them: no steering,
/// pedal or brake, `gear_start`, and 0 for what the driver sees of a course
/// it has not yet built.
pub fn outputs_before_initialization(parameters: &Parameters) -> Outputs {
    Outputs {
        delta: 0.0,
        phi: 0.0,
        F_B: 0.0,
        gear: parameters.gear_start,
        s: 0.0,
        e_lat: 0.0,
        e_psi: 0.0,
        v_target: 0.0,
    }
}

impl Default for FmuState {
    fn default() -> Self {
        let variables = Variables::default();
        Self {
            phase: Phase::Instantiated,
            experiment: Experiment::default(),
            time: DEFAULT_EXPERIMENT.start_time,
            variables,
            controller: controller::State {
                delta: 0.0,
                integral: 0.0,
                gear: variables.parameters.gear_start,
                tau: 0.0,
                laps: 0,
                s_within: 0.0,
            },
            outputs: outputs_before_initialization(&variables.parameters),
            clamp_logged: [false; VARIABLES.len()],
        }
    }
}

/// One instance of the driver, talking to the importer through the face's logger `L`.
#[derive(Debug)]
pub struct Instance<L> {
    /// What the instance was instantiated for; fixed for its life.
    pub(super) interface: InterfaceKind,
    pub(super) logger: L,
    pub(super) current: FmuState,
    /// The course of the current parameters, built at
    /// `ExitInitializationMode`; empty before.
    pub(super) course: Course,
    /// The parameters `course` was built from.
    pub(super) course_parameters: Option<Parameters>,
    /// The FMU states handed out to the importer and not yet freed.
    pub(super) states: FmuStates,
}

/// How a value given for a variable will be stored.
enum Stored {
    AsGiven,
    Clamped(f64),
}

impl<L: Log> Instance<L> {
    /// A Co-Simulation instance for the FMU of `guid`; the driver has no
    /// Model Exchange.
    pub fn instantiate(
        interface: InterfaceKind,
        guid: &str,
        logger: L,
    ) -> Result<Self, (L, Refusal)> {
        if guid != GUID {
            let message = format!(
                "{} \"{guid}\" does not name this FMU, whose model description gives {GUID}; \
                 the model description and the binary do not belong together",
                logger.identity_argument()
            );
            return Err((logger, Refusal::error(message)));
        }
        if interface != InterfaceKind::CoSimulation {
            let message = format!(
                "the driver implements Co-Simulation only, not {interface}: it is a sampled \
                 controller with no derivatives; instantiate it for Co-Simulation"
            );
            return Err((logger, Refusal::error(message)));
        }
        let instance = Self {
            interface,
            logger,
            current: FmuState::default(),
            course: Course::default(),
            course_parameters: None,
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

    /// Puts the instance into the error phase, after a failure that left it
    /// in an unknown state (a panic caught at the C ABI).
    pub fn enter_error_phase(&mut self) {
        self.current.phase = Phase::Error;
    }

    /// The state machine's phase.
    pub fn phase(&self) -> Phase {
        self.current.phase
    }

    /// The time of the last communication point: FMI 3.0's independent variable.
    pub fn time(&self) -> f64 {
        self.current.time
    }

    /// The stored variables: parameters and inputs.
    pub fn variables(&self) -> &Variables {
        &self.current.variables
    }

    /// The course, once `ExitInitializationMode` has built it.
    pub fn course(&self) -> &Course {
        &self.course
    }

    /// Sets the start and stop time (FMI 2.0: `fmi2SetupExperiment`). A
    /// tolerance, if given, must be a positive number, though the driver
    /// has no integrator to give it to.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Outcome {
        if !start_time.is_finite() {
            return refuse(format!("startTime = {start_time} must be a finite number"));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return refuse(format!(
                "stopTime = {stop} must be a finite number not before startTime = {start_time}"
            ));
        }
        if let Some(t) = tolerance
            && !(t.is_finite() && t > 0.0)
        {
            return refuse(format!(
                "tolerance = {t} must be a positive number, such as 1e-6 (the driver, a sampled \
                 controller, does not use it)"
            ));
        }
        self.current.experiment = Experiment {
            start_time,
            stop_time,
        };
        OK
    }

    /// Enters initialization mode at the start time.
    pub fn enter_initialization_mode(&mut self) -> Outcome {
        self.current.time = self.current.experiment.start_time;
        self.current.phase = Phase::InitializationMode;
        self.logger.event("entered initialization mode");
        OK
    }

    /// Leaves initialization mode into step mode: samples the course of the
    /// parameters (refused, staying in initialization mode, if the closed
    /// track's radii do not fit its straights) and computes the outputs
    /// before the first step from the inputs.
    pub fn exit_initialization_mode(&mut self) -> Outcome {
        let parameters = self.current.variables.parameters;
        self.build_course(&parameters).map_err(|message| {
            Refusal::error(format!(
                "{}: {message}",
                self.logger.function_name(Function::ExitInitializationMode)
            ))
        })?;
        let (state, outputs) =
            controller::initial(&parameters, &self.course, &self.current.variables.inputs);
        self.current.controller = state;
        self.current.outputs = outputs;
        self.current.phase = Phase::StepMode;
        let course = &self.course;
        self.logger.event(&format!(
            "initialized at t = {} s on {}: {:.2} m sampled every {DS} m in {} samples",
            self.current.time,
            if course.is_closed() {
                "the closed track"
            } else {
                "the double lane change"
            },
            course.length(),
            course.samples().len()
        ));
        OK
    }

    /// Samples the course of `parameters`, unless it is the one already built.
    pub(super) fn build_course(&mut self, parameters: &Parameters) -> Result<(), String> {
        if self.course_parameters.as_ref() != Some(parameters) {
            self.course = Course::of(parameters)?;
            self.course_parameters = Some(*parameters);
        }
        Ok(())
    }

    /// Ends the simulation; values can still be read.
    pub fn terminate(&mut self) -> Outcome {
        self.current.phase = Phase::Terminated;
        self.logger
            .event(&format!("terminated at t = {} s", self.current.time));
        OK
    }

    /// Back to the start values, as after instantiation. The course is
    /// kept for the parameters it was built from, which may come back.
    pub fn reset(&mut self) -> Outcome {
        self.current = FmuState::default();
        self.logger.event("reset to the start values");
        OK
    }

    /// Reads Reals: parameters and inputs as stored, outputs as the last
    /// step gave them.
    pub fn get_real(&self, vrs: &[ValueReference], values: &mut [f64]) -> Outcome {
        for &vr in vrs {
            self.variable_of_kind(vr, Kind::Real)?;
        }
        let outputs = &self.current.outputs;
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self
                .current
                .variables
                .real(vr)
                .or_else(|| outputs.real(vr))
                .ok_or_else(|| format!("value reference {vr} has no value"))?;
        }
        OK
    }

    /// Sets Reals: all values are checked before any is stored, so a refused
    /// call changes nothing. An input outside its range is clamped with a
    /// warning, a parameter outside it refused.
    pub fn set_real(&mut self, vrs: &[ValueReference], values: &[f64]) -> Outcome {
        for (&vr, &value) in vrs.iter().zip(values) {
            let variable = self.settable(vr, Kind::Real)?;
            self.admit_real(variable, value)?;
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
            if let Some(slot) = self.current.variables.real_mut(vr) {
                *slot = stored;
            }
        }
        Ok(status)
    }

    /// Reads Integers.
    pub fn get_integer(&self, vrs: &[ValueReference], values: &mut [i32]) -> Outcome {
        for &vr in vrs {
            self.variable_of_kind(vr, Kind::Integer)?;
        }
        let outputs = &self.current.outputs;
        for (&vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self
                .current
                .variables
                .integer(vr)
                .or_else(|| outputs.integer(vr))
                .ok_or_else(|| format!("value reference {vr} has no value"))?;
        }
        OK
    }

    /// Sets Integers: the driver's are parameters (`course`, `gear_start`),
    /// and a value outside the range is refused.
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
            if let Some(slot) = self.current.variables.integer_mut(vr) {
                *slot = stored;
            }
        }
        if matches!(
            self.current.phase,
            Phase::Instantiated | Phase::InitializationMode
        ) {
            // Until initialization the gear is gear_start.
            self.current.outputs =
                outputs_before_initialization(&self.current.variables.parameters);
        }
        Ok(status)
    }

    /// Reads or sets Booleans or Strings: the driver has no such variables,
    /// so only an empty request succeeds.
    pub fn refuse_unknown_kind(&self, vrs: &[ValueReference], kind: Kind) -> Outcome {
        for &vr in vrs {
            self.variable_of_kind(vr, kind)?;
        }
        OK
    }

    /// Reads or sets values of a type the face has and the model description
    /// gives no variable of (FMI 3.0's `Float32`, `Binary`, `Clock`, ...):
    /// only an empty request succeeds.
    pub fn refuse_type(&self, vrs: &[ValueReference], type_name: &str) -> Outcome {
        match vrs.first() {
            None => OK,
            Some(&vr) => {
                let variable = Variable::find(vr)
                    .ok_or_else(|| format!("value reference {vr} is not a variable of this FMU"))?;
                refuse(format!(
                    "{} (value reference {vr}) is {}, not {}; this FMU has no {type_name} \
                     variables; use {}/{}",
                    variable.name,
                    with_article(self.logger.type_name(variable.kind)),
                    with_article(type_name),
                    self.logger.function_name(Function::Get(variable.kind)),
                    self.logger.function_name(Function::Set(variable.kind))
                ))
            }
        }
    }

    /// A Co-Simulation step from `current_communication_point` over
    /// `communication_step_size` (docs/driver.md, "Timing"): reads the
    /// inputs the importer has set, advances the controller over the step
    /// and gives the outputs for its end.
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Outcome {
        let (t, h) = (current_communication_point, communication_step_size);
        if !(h.is_finite() && h > 0.0) {
            return refuse(format!(
                "communicationStepSize = {h} must be a positive finite number"
            ));
        }
        let time = self.current.time;
        if !t.is_finite() || (t - time).abs() > communication_point_tolerance(time, h) {
            return refuse(format!(
                "currentCommunicationPoint = {t} is not the FMU's time {time}; \
                 each step must start where the previous one ended"
            ));
        }
        let t_end = t + h;
        if let Some(stop) = self.current.experiment.stop_time
            && t_end > stop + communication_point_tolerance(stop, h)
        {
            return refuse(format!(
                "the step would end at t = {t_end}, after the stopTime {stop} given to {}",
                self.logger.function_name(Function::SetupExperiment)
            ));
        }
        if self.course.is_empty() {
            return refuse(
                "the course has not been built: leave initialization mode before the first step"
                    .to_owned(),
            );
        }
        let mut controller = self.current.controller;
        let variables = &self.current.variables;
        let (outputs, shift) = controller::step(
            &variables.parameters,
            &self.course,
            &mut controller,
            &variables.inputs,
            h,
        );
        let finite = [
            outputs.delta,
            outputs.phi,
            outputs.F_B,
            outputs.s,
            outputs.e_lat,
            outputs.e_psi,
            outputs.v_target,
            controller.integral,
        ];
        if finite.iter().any(|value| !value.is_finite()) {
            self.current.phase = Phase::Error;
            let inputs = &variables.inputs;
            return refuse(format!(
                "the step from t = {time} s to {t_end} s gave outputs that are not finite from \
                 the car at x = {}, y = {}, psi = {}, v = {}: bring the inputs back into a \
                 physical range (restore an earlier FMU state or reset the instance to go on)",
                inputs.x, inputs.y, inputs.psi, inputs.v
            ));
        }
        self.current.controller = controller;
        self.current.outputs = outputs;
        self.current.time = t_end;
        if let Some(Shift { from, to }) = shift {
            self.logger.event_with(|| {
                format!(
                    "shifted {} from gear {from} to {to} at t = {t_end} s (w_mot = {} rad/s)",
                    if to > from { "up" } else { "down" },
                    self.current.variables.inputs.w_mot
                )
            });
        }
        // Formatted only when asked for: a step allocates nothing.
        self.logger.detail_with(|| {
            format!(
                "step to t = {t_end} s: s = {} m, e_lat = {} m, e_psi = {} rad, v_target = {} m/s; \
                 delta = {} rad, phi = {}, F_B = {} N, gear {}",
                outputs.s,
                outputs.e_lat,
                outputs.e_psi,
                outputs.v_target,
                outputs.delta,
                outputs.phi,
                outputs.F_B,
                outputs.gear
            )
        });
        OK
    }

    /// The time of the last completed step (FMI 2.0: `fmi2LastSuccessfulTime`).
    pub fn last_successful_time(&self) -> f64 {
        self.current.time
    }

    /// The variable behind `vr` if the importer may set it now, as `kind`:
    /// an input always, a (fixed) parameter until `ExitInitializationMode`.
    fn settable(&self, vr: ValueReference, kind: Kind) -> Outcome<&'static Variable> {
        let variable = self.variable_of_kind(vr, kind)?;
        let phase = self.current.phase;
        let name = variable.name;
        match variable.causality {
            Causality::Output => refuse(format!(
                "{name} (value reference {vr}) is an output computed by the driver; it cannot be set"
            )),
            Causality::Parameter
                if !matches!(phase, Phase::Instantiated | Phase::InitializationMode) =>
            {
                refuse(format!(
                    "{name} (value reference {vr}) is a fixed parameter; it can be set only before \
                     {}, and the instance is in the state {}",
                    self.logger.function_name(Function::ExitInitializationMode),
                    self.logger.phase_name(phase)
                ))
            }
            _ => Ok(variable),
        }
    }

    /// The variable behind `vr`, if it is of the FMI type `kind`.
    fn variable_of_kind(&self, vr: ValueReference, kind: Kind) -> Outcome<&'static Variable> {
        let variable = Variable::find(vr)
            .ok_or_else(|| format!("value reference {vr} is not a variable of this FMU"))?;
        if variable.kind != kind {
            let name = |kind| self.logger.type_name(kind);
            return refuse(format!(
                "{} (value reference {vr}) is {}, not {}; use {}/{}",
                variable.name,
                with_article(name(variable.kind)),
                with_article(name(kind)),
                self.logger.function_name(Function::Get(variable.kind)),
                self.logger.function_name(Function::Set(variable.kind))
            ));
        }
        Ok(variable)
    }

    /// Whether `value` may be stored in `variable`, and how.
    fn admit_real(&self, variable: &Variable, value: f64) -> Outcome<Stored> {
        let current = self
            .current
            .variables
            .real(variable.value_reference)
            .unwrap_or(f64::NAN);
        if !value.is_finite() {
            return refuse(format!(
                "{} = {value} is not a finite number; the value stays {current}",
                variable.name
            ));
        }
        if variable.contains(value) {
            Ok(Stored::AsGiven)
        } else if variable.causality == Causality::Input {
            Ok(Stored::Clamped(variable.clamp(value)))
        } else {
            refuse(format!(
                "{} = {value} is outside its range {}; the value stays {current}",
                variable.name,
                variable.range_text()
            ))
        }
    }

    /// The value to store for `value` in an Integer variable: within the
    /// range as given; outside it clamped for an input, refused for a
    /// parameter (a `course` other than 1 and 2, a `gear_start` other than
    /// 1 to 5).
    fn admit_integer(&self, variable: &Variable, value: i32) -> Outcome<i32> {
        let value_f64 = f64::from(value);
        if variable.contains(value_f64) {
            Ok(value)
        } else if variable.causality == Causality::Input {
            // The range of an Integer is made of integers, so the clamped value is one.
            Ok(variable.clamp(value_f64) as i32)
        } else {
            let current = self
                .current
                .variables
                .integer(variable.value_reference)
                .map_or("unset".to_owned(), |current| current.to_string());
            refuse(format!(
                "{} = {value} is outside its range {}; the value stays {current}",
                variable.name,
                variable.range_text()
            ))
        }
    }

    /// Logs that an input was clamped, once per variable and run (until a
    /// reset or a restored FMU state). The values are formatted only for
    /// that one message, so that a clamped input costs no allocation at
    /// every step.
    fn warn_clamped(&mut self, variable: &Variable, given: impl Display, stored: impl Display) {
        let logged = &mut self.current.clamp_logged[variable.index()];
        if !*logged {
            *logged = true;
            self.logger.warning(&format!(
                "{} = {given} is outside its range {}; using {stored} (further clamping of {} is \
                 not logged again)",
                variable.name,
                variable.range_text(),
                variable.name
            ));
        }
    }
}

fn with_article(word: &str) -> String {
    let article = if word.starts_with(['A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {word}")
}

/// How far a communication point may lie from the FMU's time and still be the
/// same point: importers accumulate round-off when they add up step sizes.
fn communication_point_tolerance(time: f64, step: f64) -> f64 {
    1e-6 * step + 64.0 * f64::EPSILON * time.abs().max(1.0)
}
