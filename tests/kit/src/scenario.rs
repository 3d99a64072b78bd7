//! What an importer does with every function of the FMU, one cycle at a time:
//! the scenario that `cargo xtask memcheck` repeats under valgrind (the kit's
//! `memcheck-loop` binary), so that memory the FMU allocates and never frees
//! adds up to a leak that valgrind reports, and any invalid access shows on
//! the way.
//!
//! One cycle:
//! - an `fmi2Instantiate` the FMU refuses (another FMU's GUID), which logs why;
//! - an instance with a logger and every log category on: a parameter set,
//!   `fmi2SetupExperiment`, `fmi2EnterInitializationMode`, a start value set,
//!   `fmi2ExitInitializationMode`, then [`STEPS`] communication steps, each
//!   with every input set before the `fmi2DoStep` and every output read after;
//!   an input out of its range (clamped, a warning logged);
//! - FMU states: `fmi2GetFMUstate` into a new and into an existing state,
//!   `fmi2SetFMUstate`, `fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`,
//!   `fmi2DeSerializeFMUstate` into a new and into an existing state, and
//!   `fmi2FreeFMUstate` of both;
//! - calls the FMU refuses with `fmi2Error` and a logged message (a step at
//!   the wrong time, an unknown value reference, NaN, a call in the wrong
//!   state, an unknown log category, corrupted and truncated serialized
//!   states, a serialization buffer too short, a null state), after which the
//!   instance is rolled back with `fmi2SetFMUstate` as FMI 2.0 prescribes;
//! - `fmi2GetDirectionalDerivative` of the outputs with respect to the Real
//!   inputs, and with respect to a state, which Co-Simulation refuses;
//! - `fmi2Terminate`, `fmi2Reset` and a second run; three FMU states are
//!   left for `fmi2FreeInstance` to free;
//! - an instance with logging off, freed in initialisation mode;
//! - a Model Exchange instance: initialised with the car braked at low speed
//!   (the initial unknowns and the event indicator read in initialisation
//!   mode), the event iteration, `fmi2GetDirectionalDerivative` of the
//!   derivatives and outputs with respect to the states and Real inputs, then
//!   explicit Euler steps over `fmi2SetTime`, `fmi2SetContinuousStates`,
//!   `fmi2GetDerivatives`, `fmi2GetEventIndicators` and
//!   `fmi2CompletedIntegratorStep` until the event indicator shows the stop,
//!   which `fmi2EnterEventMode`, `fmi2NewDiscreteStates` (the speed set back
//!   to 0) and `fmi2EnterContinuousTimeMode` handle; steps at rest; FMU states
//!   taken, restored, serialized and freed; calls Model Exchange refuses (a
//!   gear change between events, `fmi2DoStep`, wrong array lengths, NaN
//!   states, the gear as a known); the brake released, the gear changed at
//!   the event where the car pulls away, and steps rolling; `fmi2Terminate`,
//!   `fmi2Reset` and a second run, freed in continuous-time mode with an
//!   FMU state left.
//!
//! Every status is checked against what docs/fmu.md promises, and every refusal
//! must log a message, so that a cycle takes the paths it means to (an error
//! path not taken allocates no message); anything else ends the run with an
//! error that names the cycle and the call. The messages go to each
//! instance's recording logger, which reads every string to its end.

use std::ffi::c_int;
use std::ptr::null_mut;

use crate::c_api::{Handle, Status, Version};
use crate::fmi2::*;
use crate::instance::Instance;
use crate::logger::{FORMAT_VIOLATION, Message};
use crate::package::{Fmu, Fmu3};

mod fmi3;

/// Communication steps per run of an instance.
pub const STEPS: usize = 5;
/// The communication step size [s].
const STEP_SIZE: f64 = 0.01;
/// The explicit Euler step of the Model Exchange episode [s].
const EULER_STEP: f64 = 0.01;
/// Euler steps after which a braked car that has not stopped is an error.
const MAX_EULER_STEPS_TO_STOP: usize = 100;
/// The start speed of the Model Exchange episode [m/s]: below the blend
/// speed, so that the braked car stops after a few Euler steps.
const MODEL_EXCHANGE_START_SPEED: f64 = 0.5;
/// The brake force of the Model Exchange episode until the car pulls away [N].
const MODEL_EXCHANGE_BRAKE_FORCE: f64 = 10_000.0;
/// No variable of the FMU has this value reference.
const UNKNOWN_VALUE_REFERENCE: fmi2ValueReference = 999_999;
/// The log categories of the model description.
const CATEGORIES: [&str; 4] = ["logEvents", "logStatusWarning", "logStatusError", "logAll"];

/// What the scenario did, for the line the loop prints at the end.
#[derive(Debug, Default)]
pub struct Tally {
    pub cycles: u64,
    pub instances: u64,
    pub model_exchange_instances: u64,
    pub steps: u64,
    pub euler_steps: u64,
    pub events: u64,
    pub directional_derivatives: u64,
    pub states_created: u64,
    pub states_freed: u64,
    pub states_left_to_free_instance: u64,
    pub refused_calls: u64,
    pub messages: u64,
    pub message_bytes: u64,
    /// The FMI 3.0 instances, and the FMI 3.0 functions each cycle called.
    pub fmi3_instances: u64,
    pub fmi3_functions: usize,
}

impl std::fmt::Display for Tally {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} cycles: {} instances ({} Model Exchange), {} communication steps, {} Euler \
             steps, {} events, {} directional derivatives, {} FMU states created \
             ({} freed by fmi2FreeFMUstate, {} left to fmi2FreeInstance), {} refused calls, \
             {} messages logged ({} bytes); {} FMI 3.0 instances, {} FMI 3.0 functions called \
             in each cycle",
            self.cycles,
            self.instances,
            self.model_exchange_instances,
            self.steps,
            self.euler_steps,
            self.events,
            self.directional_derivatives,
            self.states_created,
            self.states_freed,
            self.states_left_to_free_instance,
            self.refused_calls,
            self.messages,
            self.message_bytes,
            self.fmi3_instances,
            self.fmi3_functions
        )
    }
}

/// The value references the loop uses.
#[derive(Debug)]
struct References {
    delta: fmi2ValueReference,
    brake_force: fmi2ValueReference,
    throttle: fmi2ValueReference,
    wind: fmi2ValueReference,
    gear: fmi2ValueReference,
    speed: fmi2ValueReference,
    mass: fmi2ValueReference,
    outputs: Vec<fmi2ValueReference>,
    /// The Real inputs: the knowns of a Co-Simulation directional derivative.
    real_inputs: Vec<fmi2ValueReference>,
    /// The continuous states and their derivatives, in the order of
    /// `ModelStructure/Derivatives`.
    states: Vec<fmi2ValueReference>,
    derivatives: Vec<fmi2ValueReference>,
    /// Where `v` and `psi` are among the continuous states, and `der(psi)`
    /// among the derivatives.
    v_index: usize,
    psi_index: usize,
    yaw_rate: fmi2ValueReference,
    event_indicators: usize,
}

/// The scenario on one FMU, cycle after cycle, and what it did.
#[derive(Debug)]
pub struct Scenario {
    fmu: &'static Fmu,
    /// The FMI 3.0 FMU, whose cycle follows FMI 2.0's, if there is one.
    fmu3: Option<&'static Fmu3>,
    references: References,
    /// The parameter `m`'s start value, set in every cycle.
    mass: f64,
    cycle: u64,
    tally: Tally,
}

impl Scenario {
    /// The scenario on `fmu`, whose model description must have the
    /// variables it sets and reads.
    pub fn new(fmu: &'static Fmu) -> Result<Scenario, String> {
        let description = &fmu.model;
        let reference = |name: &str| {
            description
                .find(name)
                .map(|variable| variable.value_reference)
                .ok_or(format!("the model description has no variable {name}"))
        };
        let states = description.continuous_states();
        let state_index = |name: &str| {
            states
                .iter()
                .position(|state| state.name == name)
                .ok_or(format!(
                    "{name} is not a continuous state of the model description"
                ))
        };
        let real_with_causality = |causality: &str| -> Vec<fmi2ValueReference> {
            description
                .with_causality(causality)
                .filter(|variable| variable.kind == "Real")
                .map(|variable| variable.value_reference)
                .collect()
        };
        let references = References {
            delta: reference("delta")?,
            brake_force: reference("F_B")?,
            throttle: reference("phi")?,
            wind: reference("v_wind")?,
            gear: reference("gear")?,
            speed: reference("v")?,
            mass: reference("m")?,
            outputs: real_with_causality("output"),
            real_inputs: real_with_causality("input"),
            states: states.iter().map(|state| state.value_reference).collect(),
            derivatives: description
                .state_derivatives()
                .iter()
                .map(|derivative| derivative.value_reference)
                .collect(),
            v_index: state_index("v")?,
            psi_index: state_index("psi")?,
            yaw_rate: reference("w_z")?,
            event_indicators: description.number_of_event_indicators,
        };
        if references.event_indicators == 0 {
            return Err(
                "the scenario expects an event indicator where the car stops or pulls away \
                 (the first); the model description declares none"
                    .into(),
            );
        }
        let mass = description
            .find("m")
            .and_then(|variable| variable.start)
            .ok_or("the parameter m has no numeric start value")?;
        Ok(Scenario {
            fmu,
            fmu3: None,
            references,
            mass,
            cycle: 0,
            tally: Tally::default(),
        })
    }

    /// The scenario with the FMI 3.0 cycle of `fmu3` after FMI 2.0's; its
    /// model description must have the same variables.
    pub fn with_fmi3(mut self, fmu3: &'static Fmu3) -> Result<Scenario, String> {
        let names = |model: &crate::ModelDescription| -> Vec<(String, u32)> {
            model
                .variables
                .iter()
                .map(|v| (v.name.clone(), v.value_reference))
                .collect()
        };
        if names(&fmu3.model) != names(&self.fmu.model) {
            return Err("the FMI 3.0 and FMI 2.0 FMUs have different variables".into());
        }
        self.fmu3 = Some(fmu3);
        Ok(self)
    }

    /// What the cycles so far did.
    pub fn tally(&self) -> &Tally {
        &self.tally
    }

    /// One more cycle: an error names the cycle and the call that went wrong.
    pub fn run_cycle(&mut self) -> Result<(), String> {
        self.cycle += 1;
        self.one_cycle()?;
        self.tally.cycles = self.cycle;
        Ok(())
    }

    fn one_cycle(&mut self) -> Result<(), String> {
        self.refused_instantiation()?;
        self.instance_lifetime()?;
        self.instance_freed_while_initializing()?;
        self.model_exchange_lifetime()?;
        match self.fmu3 {
            Some(fmu3) => self.fmi3_cycle(fmu3),
            None => Ok(()),
        }
    }

    /// The GUID of another FMU: null, and a message that says why.
    fn refused_instantiation(&mut self) -> Result<(), String> {
        let what = "fmi2Instantiate with a foreign GUID";
        match self.instantiate(
            "refused",
            fmi2CoSimulation,
            "{00000000-0000-0000-0000-000000000000}",
            true,
        ) {
            Err(messages) => {
                self.tally.refused_calls += 1;
                self.count(&messages)?;
                if messages.iter().any(|message| message.status == fmi2Error) {
                    Ok(())
                } else {
                    Err(self.at(&format!("{what} was refused without an error message")))
                }
            }
            Ok(_) => Err(self.at(&format!("{what} returned an instance"))),
        }
    }

    fn instance_lifetime(&mut self) -> Result<(), String> {
        let fmu = self
            .instantiate("memcheck", fmi2CoSimulation, &self.fmu.model.guid, true)
            .map_err(|_| self.at("fmi2Instantiate returned null"))?;
        let delta = self.references.delta;
        self.ok(
            "fmi2SetDebugLogging",
            fmu.set_debug_logging(true, &CATEGORIES),
        )?;
        self.initialize(&fmu)?;
        let mut t = self.steps(&fmu, 0.0, STEPS)?;
        self.take_messages(&fmu)?;
        self.expect(
            "fmi2SetReal of delta out of its range",
            fmu.set_real(delta, 1.0),
            fmi2Warning,
        )?;
        if fmu.log.warnings().is_empty() {
            return Err(self.at("fmi2SetReal of delta out of its range logged no warning"));
        }

        // FMU states, taken, overwritten, restored and serialized.
        let (taken, taken_at, bytes, mut copy) =
            self.states_round(&fmu, t, |scenario, t| scenario.steps(&fmu, t, 1))?;
        t = taken_at;
        let mut taken = taken;
        let size = bytes.len();
        self.ok("fmi2SetFMUstate of the copy", fmu.set_state(copy))?;
        t = self.steps(&fmu, t, 1)?;

        // Calls the FMU refuses, each with a message.
        self.refuse(&fmu, "fmi2DoStep 1 s off the FMU's time", || {
            fmu.do_step(t + 1.0, STEP_SIZE)
        })?;
        self.refuse(&fmu, "fmi2GetReal of an unknown value reference", || {
            fmu.get_reals(&[UNKNOWN_VALUE_REFERENCE]).0
        })?;
        self.refuse(&fmu, "fmi2SetReal of NaN", || fmu.set_real(delta, f64::NAN))?;
        self.refuse(&fmu, "fmi2SetupExperiment after initialisation", || {
            fmu.setup_experiment(Some(1e-6), 0.0, Some(10.0))
        })?;
        self.refuse(&fmu, "fmi2SetDebugLogging of an unknown category", || {
            fmu.set_debug_logging(true, &["logNothingKnown"])
        })?;
        let mut corrupted = bytes.clone();
        corrupted[size / 2] ^= 0xff;
        self.refuse(&fmu, "fmi2DeSerializeFMUstate of corrupted bytes", || {
            fmu.deserialize_into(&corrupted, &mut null_mut())
        })?;
        self.refuse(&fmu, "fmi2DeSerializeFMUstate of truncated bytes", || {
            fmu.deserialize_into(&bytes[..size - 1], &mut null_mut())
        })?;
        self.refuse(
            &fmu,
            "fmi2SerializeFMUstate into a buffer one byte short",
            || fmu.serialize_into(taken, &mut corrupted[..size - 1]),
        )?;
        self.refuse(&fmu, "fmi2SetFMUstate of a null state", || {
            fmu.set_state(null_mut())
        })?;
        // After fmi2Error, FMI 2.0 continues from a state taken before it.
        self.ok("fmi2SetFMUstate after the refusals", fmu.set_state(copy))?;
        self.steps(&fmu, taken_at, 1)?;
        self.co_simulation_directional_derivatives(&fmu)?;

        self.ok("fmi2FreeFMUstate", fmu.free_state(&mut taken))?;
        self.ok("fmi2FreeFMUstate of the copy", fmu.free_state(&mut copy))?;
        if !taken.is_null() || !copy.is_null() {
            return Err(self.at("fmi2FreeFMUstate left the handle non-null"));
        }
        self.tally.states_freed += 2;

        // States left for fmi2FreeInstance.
        self.leave_state(&fmu, "fmi2GetFMUstate, left")?;
        let mut left = null_mut();
        self.ok(
            "fmi2DeSerializeFMUstate, left",
            fmu.deserialize_into(&bytes, &mut left),
        )?;
        self.created(left, "fmi2DeSerializeFMUstate")?;

        self.ok("fmi2Terminate", fmu.terminate())?;
        self.ok(
            "fmi2GetReal after fmi2Terminate",
            fmu.get_reals(&self.references.outputs).0,
        )?;

        // A second episode after fmi2Reset.
        self.ok("fmi2Reset", fmu.reset())?;
        self.initialize(&fmu)?;
        self.steps(&fmu, 0.0, 1)?;
        self.leave_state(&fmu, "fmi2GetFMUstate after fmi2Reset, left")?;
        // The deserialized one; leave_state counts its own.
        self.tally.states_left_to_free_instance += 1;
        self.take_messages(&fmu)?;
        drop(fmu);
        Ok(())
    }

    /// With logging off, freed in the middle of initialisation.
    fn instance_freed_while_initializing(&mut self) -> Result<(), String> {
        let fmu = self
            .instantiate("quiet", fmi2CoSimulation, &self.fmu.model.guid, false)
            .map_err(|_| self.at("fmi2Instantiate with logging off returned null"))?;
        self.ok(
            "fmi2SetupExperiment",
            fmu.setup_experiment(Some(1e-6), 0.0, Some(10.0)),
        )?;
        self.ok(
            "fmi2EnterInitializationMode",
            fmu.enter_initialization_mode(),
        )?;
        self.take_messages(&fmu)?;
        drop(fmu);
        Ok(())
    }

    /// Co-Simulation's directional derivatives: the outputs with respect to
    /// the Real inputs at the current communication point, and a state as a
    /// known, which this interface refuses.
    fn co_simulation_directional_derivatives(&mut self, fmu: &Instance) -> Result<(), String> {
        let r = &self.references;
        let seed = vec![1.0; r.real_inputs.len()];
        let mut derivatives = vec![f64::NAN; r.outputs.len()];
        self.ok(
            "fmi2GetDirectionalDerivative of the outputs by the inputs",
            fmu.get_directional_derivative(&r.outputs, &r.real_inputs, &seed, &mut derivatives),
        )?;
        self.all_finite("the directional derivatives of the outputs", &derivatives)?;
        let speed = self.references.speed;
        self.refuse(
            fmu,
            "fmi2GetDirectionalDerivative by a state in Co-Simulation",
            || fmu.get_directional_derivative(&[speed], &[speed], &[1.0], &mut [f64::NAN]),
        )?;
        self.tally.directional_derivatives += 1;
        Ok(())
    }

    /// A Model Exchange instance through two episodes: braked to a stop by an
    /// explicit Euler integration, held at rest, then pulling away; after
    /// `fmi2Reset`, one step and freed in continuous-time mode.
    fn model_exchange_lifetime(&mut self) -> Result<(), String> {
        let fmu = self
            .instantiate("memcheck-me", fmi2ModelExchange, &self.fmu.model.guid, true)
            .map_err(|_| self.at("fmi2Instantiate for Model Exchange returned null"))?;
        self.tally.model_exchange_instances += 1;
        self.ok(
            "fmi2SetDebugLogging",
            fmu.set_debug_logging(true, &CATEGORIES),
        )?;
        self.initialize_model_exchange(&fmu)?;
        let (status, nominals) =
            fmu.get_nominals_of_continuous_states(self.references.states.len());
        self.ok("fmi2GetNominalsOfContinuousStates", status)?;
        self.all_finite("the nominals of the continuous states", &nominals)?;
        self.model_exchange_directional_derivatives(&fmu)?;
        let (mut t, mut x) = self.brake_to_a_stop(&fmu)?;
        self.model_exchange_fmu_states(&fmu, t, &mut x)?;
        self.pull_away(&fmu, &mut t, &mut x)?;

        self.ok("fmi2Terminate", fmu.terminate())?;
        self.ok(
            "fmi2GetReal after fmi2Terminate",
            fmu.get_reals(&self.references.outputs).0,
        )?;
        self.ok(
            "fmi2GetDerivatives after fmi2Terminate",
            fmu.get_derivatives(x.len()).0,
        )?;

        self.ok("fmi2Reset", fmu.reset())?;
        self.initialize_model_exchange(&fmu)?;
        let mut x = self.continuous_states(&fmu)?;
        self.euler_step(&fmu, &mut 0.0, &mut x)?;
        self.leave_state(&fmu, "fmi2GetFMUstate after fmi2Reset, left")?;
        self.take_messages(&fmu)?;
        drop(fmu);
        Ok(())
    }

    /// Euler steps from the initial state until the event indicator falls
    /// through 0, the stop event, and two steps at rest; returns the time and
    /// the states reached.
    fn brake_to_a_stop(&mut self, fmu: &Instance) -> Result<(f64, Vec<f64>), String> {
        let v = self.references.v_index;
        let (mut t, mut x) = (0.0, self.continuous_states(fmu)?);
        let mut z = self.event_indicator(fmu)?;
        let mut steps = 0;
        while z > 0.0 {
            if steps == MAX_EULER_STEPS_TO_STOP {
                return Err(self.at(&format!(
                    "the braked car did not stop in {steps} Euler steps of {EULER_STEP} s"
                )));
            }
            z = self.euler_step(fmu, &mut t, &mut x)?;
            steps += 1;
        }
        // The step past the stop leaves a speed below 0, which the event sets to 0.
        let overshot = x[v] < 0.0;
        self.event(fmu, "the stop", overshot)?;
        x = self.continuous_states(fmu)?;
        if x[v] != 0.0 || self.event_indicator(fmu)? > 0.0 {
            return Err(self.at("after the stop event the car is not at rest"));
        }
        for _ in 0..2 {
            self.euler_step(fmu, &mut t, &mut x)?;
        }
        if x[v] != 0.0 {
            return Err(self.at("the braked car moved while stopped"));
        }
        Ok((t, x))
    }

    /// FMU states in continuous-time mode: taken, restored (which must give
    /// back the states `x` at `t`), serialized and deserialized, and freed,
    /// with the refusals of Model Exchange in between.
    fn model_exchange_fmu_states(
        &mut self,
        fmu: &Instance,
        t: f64,
        x: &mut [f64],
    ) -> Result<(), String> {
        let mut taken = null_mut();
        self.ok(
            "fmi2GetFMUstate in continuous-time mode",
            fmu.get_state_into(&mut taken),
        )?;
        self.created(taken, "fmi2GetFMUstate")?;
        let taken_x = x.to_vec();
        // A step beyond the state taken, which fmi2SetFMUstate undoes.
        let mut beyond = t;
        self.euler_step(fmu, &mut beyond, x)?;
        self.ok("fmi2SetFMUstate", fmu.set_state(taken))?;
        if self.continuous_states(fmu)? != taken_x {
            return Err(self.at("fmi2SetFMUstate did not restore the continuous states"));
        }
        x.copy_from_slice(&taken_x);
        let (_, mut copy) = self.serialized_copy(fmu, taken)?;

        self.model_exchange_refusals(fmu)?;
        self.ok("fmi2SetFMUstate after the refusals", fmu.set_state(copy))?;
        self.ok("fmi2FreeFMUstate", fmu.free_state(&mut taken))?;
        self.ok("fmi2FreeFMUstate of the copy", fmu.free_state(&mut copy))?;
        self.tally.states_freed += 2;
        Ok(())
    }

    /// The brake released and the throttle pressed between events, which
    /// turns the event indicator positive; at that event the gear changes,
    /// and the car rolls for three steps.
    fn pull_away(&mut self, fmu: &Instance, t: &mut f64, x: &mut [f64]) -> Result<(), String> {
        let r = &self.references;
        self.ok("fmi2SetReal of F_B", fmu.set_real(r.brake_force, 0.0))?;
        self.ok("fmi2SetReal of phi", fmu.set_real(r.throttle, 0.5))?;
        if self.event_indicator(fmu)? <= 0.0 {
            return Err(self.at("releasing the brake did not turn the event indicator positive"));
        }
        self.ok("fmi2EnterEventMode", fmu.enter_event_mode())?;
        self.ok(
            "fmi2SetInteger of gear in event mode",
            fmu.set_integer(self.references.gear, 1),
        )?;
        self.event_iteration(fmu, "pulling away", false)?;
        self.tally.events += 1;
        for _ in 0..3 {
            self.euler_step(fmu, t, x)?;
        }
        if x[self.references.v_index] <= 0.0 {
            return Err(self.at("the car did not pull away"));
        }
        Ok(())
    }

    /// A parameter set before, and the start speed, the brake force, the
    /// initial unknowns and the event indicator during initialisation; then
    /// the event iteration into continuous-time mode.
    fn initialize_model_exchange(&mut self, fmu: &Instance) -> Result<(), String> {
        let r = &self.references;
        self.ok("fmi2SetReal of m", fmu.set_real(r.mass, self.mass))?;
        self.ok(
            "fmi2SetupExperiment",
            fmu.setup_experiment(Some(1e-6), 0.0, Some(10.0)),
        )?;
        self.ok(
            "fmi2EnterInitializationMode",
            fmu.enter_initialization_mode(),
        )?;
        self.ok(
            "fmi2SetReal of the start v",
            fmu.set_real(r.speed, MODEL_EXCHANGE_START_SPEED),
        )?;
        self.ok(
            "fmi2SetReal of F_B",
            fmu.set_real(r.brake_force, MODEL_EXCHANGE_BRAKE_FORCE),
        )?;
        self.ok("fmi2SetReal of phi", fmu.set_real(r.throttle, 0.0))?;
        self.ok(
            "fmi2GetReal of the derivatives in initialisation mode",
            fmu.get_reals(&r.derivatives).0,
        )?;
        self.event_indicator(fmu)?;
        self.ok("fmi2ExitInitializationMode", fmu.exit_initialization_mode())?;
        self.event_iteration(fmu, "after initialisation", false)
    }

    /// `fmi2NewDiscreteStates` in event mode, which must settle the mode at
    /// once and change the states only if `states_change`, then
    /// `fmi2EnterContinuousTimeMode`.
    fn event_iteration(
        &mut self,
        fmu: &Instance,
        what: &str,
        states_change: bool,
    ) -> Result<(), String> {
        let (status, info) = fmu.new_discrete_states();
        self.ok(&format!("fmi2NewDiscreteStates {what}"), status)?;
        let expected = (
            fmi2False,
            fmi2False,
            fmi2False,
            states_change.into(),
            fmi2False,
        );
        let reported = (
            info.newDiscreteStatesNeeded,
            info.terminateSimulation,
            info.nominalsOfContinuousStatesChanged,
            info.valuesOfContinuousStatesChanged,
            info.nextEventTimeDefined,
        );
        if reported != expected {
            return Err(self.at(&format!(
                "fmi2NewDiscreteStates {what} reported (newDiscreteStatesNeeded, \
                 terminateSimulation, nominalsOfContinuousStatesChanged, \
                 valuesOfContinuousStatesChanged, nextEventTimeDefined) = {reported:?}, \
                 expected {expected:?}"
            )));
        }
        self.ok(
            "fmi2EnterContinuousTimeMode",
            fmu.enter_continuous_time_mode(),
        )
    }

    /// A state event: `fmi2EnterEventMode` and the event iteration.
    fn event(&mut self, fmu: &Instance, what: &str, states_change: bool) -> Result<(), String> {
        self.ok("fmi2EnterEventMode", fmu.enter_event_mode())?;
        self.event_iteration(fmu, &format!("at {what}"), states_change)?;
        self.tally.events += 1;
        Ok(())
    }

    /// One explicit Euler step of [`EULER_STEP`] from `t` and `x`, with the
    /// steering set at its start, as a solver makes it; returns the event
    /// indicator at its end.
    fn euler_step(&mut self, fmu: &Instance, t: &mut f64, x: &mut [f64]) -> Result<f64, String> {
        let r = &self.references;
        self.ok("fmi2SetTime", fmu.set_time(*t))?;
        self.ok("fmi2SetContinuousStates", fmu.set_continuous_states(x))?;
        self.ok(
            "fmi2SetReal of delta in continuous-time mode",
            fmu.set_real(r.delta, 0.02 * t.sin()),
        )?;
        let (status, dx) = fmu.get_derivatives(x.len());
        self.ok("fmi2GetDerivatives", status)?;
        for (state, derivative) in x.iter_mut().zip(&dx) {
            *state += EULER_STEP * derivative;
        }
        *t += EULER_STEP;
        self.ok("fmi2SetTime", fmu.set_time(*t))?;
        self.ok("fmi2SetContinuousStates", fmu.set_continuous_states(x))?;
        let z = self.event_indicator(fmu)?;
        let (status, enter_event_mode, terminate) = fmu.completed_integrator_step();
        let flags = (enter_event_mode, terminate);
        self.ok("fmi2CompletedIntegratorStep", status)?;
        if flags != (fmi2False, fmi2False) {
            return Err(self.at(&format!(
                "fmi2CompletedIntegratorStep asked for (enterEventMode, terminateSimulation) \
                 = {flags:?}"
            )));
        }
        self.ok("fmi2GetReal of the outputs", fmu.get_reals(&r.outputs).0)?;
        self.tally.euler_steps += 1;
        Ok(z)
    }

    fn event_indicator(&self, fmu: &Instance) -> Result<f64, String> {
        let (status, z) = fmu.get_event_indicators(self.references.event_indicators);
        self.ok("fmi2GetEventIndicators", status)?;
        self.all_finite("the event indicators", &z)?;
        // The first is the one of the mode: where the car stops or pulls away.
        Ok(z[0])
    }

    fn continuous_states(&self, fmu: &Instance) -> Result<Vec<f64>, String> {
        let (status, x) = fmu.get_continuous_states(self.references.states.len());
        self.ok("fmi2GetContinuousStates", status)?;
        self.all_finite("the continuous states", &x)?;
        Ok(x)
    }

    /// Model Exchange's directional derivatives: of the derivatives and the
    /// outputs along every state and Real input at once, and one column of
    /// the Jacobian, in which `der(psi)` by `w_z` is 1 (`psi' = w_z`).
    fn model_exchange_directional_derivatives(&mut self, fmu: &Instance) -> Result<(), String> {
        let r = &self.references;
        let knowns: Vec<fmi2ValueReference> =
            r.states.iter().chain(&r.real_inputs).copied().collect();
        let unknowns: Vec<fmi2ValueReference> =
            r.derivatives.iter().chain(&r.outputs).copied().collect();
        let seed = vec![1.0; knowns.len()];
        let mut derivatives = vec![f64::NAN; unknowns.len()];
        self.ok(
            "fmi2GetDirectionalDerivative along every known",
            fmu.get_directional_derivative(&unknowns, &knowns, &seed, &mut derivatives),
        )?;
        self.all_finite("the directional derivatives", &derivatives)?;
        let mut column = vec![f64::NAN; r.derivatives.len()];
        self.ok(
            "fmi2GetDirectionalDerivative by w_z",
            fmu.get_directional_derivative(&r.derivatives, &[r.yaw_rate], &[1.0], &mut column),
        )?;
        if column[r.psi_index] != 1.0 {
            return Err(self.at(&format!(
                "the directional derivative of der(psi) by w_z is {}, not 1",
                column[r.psi_index]
            )));
        }
        self.tally.directional_derivatives += 2;
        Ok(())
    }

    /// Calls Model Exchange refuses in continuous-time mode, each with a
    /// message; the instance is rolled back afterwards.
    fn model_exchange_refusals(&mut self, fmu: &Instance) -> Result<(), String> {
        let r = &self.references;
        let (gear, speed) = (r.gear, r.speed);
        let nx = r.states.len();
        let ni = r.event_indicators;
        let derivative = r.derivatives[0];
        self.refuse(
            fmu,
            "fmi2SetInteger of gear in continuous-time mode",
            || fmu.set_integer(gear, 2),
        )?;
        self.refuse(fmu, "fmi2DoStep on a Model Exchange instance", || {
            fmu.do_step(0.0, STEP_SIZE)
        })?;
        self.refuse(fmu, "fmi2NewDiscreteStates in continuous-time mode", || {
            fmu.new_discrete_states().0
        })?;
        self.refuse(fmu, "fmi2SetContinuousStates with a NaN", || {
            let mut x = vec![0.0; nx];
            x[nx - 1] = f64::NAN;
            fmu.set_continuous_states(&x)
        })?;
        self.refuse(fmu, "fmi2GetDerivatives with nx one short", || {
            fmu.get_derivatives(nx - 1).0
        })?;
        self.refuse(fmu, "fmi2GetEventIndicators with ni one too many", || {
            fmu.get_event_indicators(ni + 1).0
        })?;
        self.refuse(fmu, "fmi2GetDirectionalDerivative by the gear", || {
            fmu.get_directional_derivative(&[derivative], &[gear], &[1.0], &mut [f64::NAN])
        })?;
        self.refuse(
            fmu,
            "fmi2SetReal of a state in continuous-time mode",
            || fmu.set_real(speed, 1.0),
        )?;
        Ok(())
    }

    fn all_finite(&self, what: &str, values: &[f64]) -> Result<(), String> {
        match values.iter().find(|value| !value.is_finite()) {
            None => Ok(()),
            Some(value) => Err(self.at(&format!("{what} hold {value}"))),
        }
    }

    /// A parameter set before, and a start value during, initialisation.
    fn initialize(&self, fmu: &Instance) -> Result<(), String> {
        let r = &self.references;
        self.ok("fmi2SetReal of m", fmu.set_real(r.mass, self.mass))?;
        self.ok(
            "fmi2SetupExperiment",
            fmu.setup_experiment(Some(1e-6), 0.0, Some(10.0)),
        )?;
        self.ok(
            "fmi2EnterInitializationMode",
            fmu.enter_initialization_mode(),
        )?;
        self.ok("fmi2SetReal of the start v", fmu.set_real(r.speed, 15.0))?;
        self.ok("fmi2ExitInitializationMode", fmu.exit_initialization_mode())
    }

    /// `n` communication steps from `t`, each with every input set before and
    /// every output read after it; returns the time reached.
    fn steps(&mut self, fmu: &Instance, mut t: f64, n: usize) -> Result<f64, String> {
        let r = &self.references;
        for _ in 0..n {
            self.ok(
                "fmi2SetReal of delta",
                fmu.set_real(r.delta, 0.02 * t.sin()),
            )?;
            self.ok("fmi2SetReal of F_B", fmu.set_real(r.brake_force, 0.0))?;
            self.ok("fmi2SetReal of phi", fmu.set_real(r.throttle, 0.3))?;
            self.ok("fmi2SetReal of v_wind", fmu.set_real(r.wind, 1.0))?;
            self.ok("fmi2SetInteger of gear", fmu.set_integer(r.gear, 3))?;
            self.ok("fmi2DoStep", fmu.do_step(t, STEP_SIZE))?;
            self.ok("fmi2GetReal of the outputs", fmu.get_reals(&r.outputs).0)?;
            t += STEP_SIZE;
        }
        self.tally.steps += n as u64;
        Ok(t)
    }

    fn instantiate(
        &mut self,
        name: &str,
        interface: c_int,
        guid: &str,
        logging: bool,
    ) -> Result<Instance, Vec<Message>> {
        let instance = Instance::of(self.fmu, name, interface, guid, logging)?;
        self.tally.instances += 1;
        Ok(instance)
    }

    fn ok(&self, what: &str, status: fmi2Status) -> Result<(), String> {
        self.expect(what, status, fmi2OK)
    }

    fn expect(&self, what: &str, status: fmi2Status, expected: fmi2Status) -> Result<(), String> {
        if status == expected {
            Ok(())
        } else {
            Err(self.at(&format!(
                "{what} returned {status:?}, expected {expected:?}"
            )))
        }
    }

    /// A call that must return `fmi2Error` (`fmi3Error`) and log why.
    fn refuse<V: Version>(
        &mut self,
        fmu: &Instance<V>,
        what: &str,
        call: impl FnOnce() -> Status,
    ) -> Result<(), String> {
        self.take_messages(fmu)?;
        let status = call();
        self.expect(what, status, fmi2Error)?;
        if fmu.log.errors().is_empty() {
            return Err(self.at(&format!("{what} was refused without an error message")));
        }
        self.tally.refused_calls += 1;
        Ok(())
    }

    /// Counts what `fmu` logged so far into the tally and empties its log.
    fn take_messages<V: Version>(&mut self, fmu: &Instance<V>) -> Result<(), String> {
        self.count(&fmu.log.messages())?;
        fmu.log.clear();
        Ok(())
    }

    /// Counts `messages` into the tally; fails on a format other than `"%s"`.
    fn count(&mut self, messages: &[Message]) -> Result<(), String> {
        if let Some(violation) = messages
            .iter()
            .find(|message| message.text.starts_with(FORMAT_VIOLATION))
        {
            return Err(self.at(&violation.text));
        }
        self.tally.messages += messages.len() as u64;
        self.tally.message_bytes += messages
            .iter()
            .map(|message| (message.category.len() + message.text.len()) as u64)
            .sum::<u64>();
        Ok(())
    }

    /// A new FMU state of `fmu`, left for `FreeInstance` to free.
    fn leave_state<V: Version>(&mut self, fmu: &Instance<V>, what: &str) -> Result<(), String> {
        let mut left = null_mut();
        self.ok(what, fmu.get_state_into(&mut left))?;
        self.created(left, what)?;
        self.tally.states_left_to_free_instance += 1;
        Ok(())
    }

    /// FMU states at `t`: `GetFMUState` into a new state, a `step`,
    /// `GetFMUState` into that state, another step, `SetFMUState` back,
    /// serialized and deserialized into a new state and into that copy again.
    /// The state, its time, its bytes and the copy.
    fn states_round<V: Version>(
        &mut self,
        fmu: &Instance<V>,
        t: f64,
        mut step: impl FnMut(&mut Scenario, f64) -> Result<f64, String>,
    ) -> Result<(Handle, f64, Vec<u8>, Handle), String> {
        let mut taken = null_mut();
        self.ok(
            "GetFMUState into a new state",
            fmu.get_state_into(&mut taken),
        )?;
        self.created(taken, "GetFMUState")?;
        let t = step(self, t)?;
        self.ok(
            "GetFMUState into an existing state",
            fmu.get_state_into(&mut taken),
        )?;
        step(self, t)?;
        self.ok("SetFMUState", fmu.set_state(taken))?;
        let (bytes, mut copy) = self.serialized_copy(fmu, taken)?;
        self.ok(
            "DeserializeFMUState into an existing state",
            fmu.deserialize_into(&bytes, &mut copy),
        )?;
        Ok((taken, t, bytes, copy))
    }

    /// `taken` serialized and deserialized into a new state: the bytes and the copy.
    fn serialized_copy<V: Version>(
        &mut self,
        fmu: &Instance<V>,
        taken: Handle,
    ) -> Result<(Vec<u8>, Handle), String> {
        let (status, size) = fmu.serialized_size(taken);
        self.ok("SerializedFMUStateSize", status)?;
        let mut bytes = vec![0_u8; size];
        self.ok("SerializeFMUState", fmu.serialize_into(taken, &mut bytes))?;
        let mut copy = null_mut();
        self.ok(
            "DeserializeFMUState into a new state",
            fmu.deserialize_into(&bytes, &mut copy),
        )?;
        self.created(copy, "DeserializeFMUState")?;
        Ok((bytes, copy))
    }

    fn created(&mut self, state: Handle, what: &str) -> Result<(), String> {
        if state.is_null() {
            return Err(self.at(&format!("{what} returned OK but no state")));
        }
        self.tally.states_created += 1;
        Ok(())
    }

    fn at(&self, message: &str) -> String {
        format!("cycle {}: {message}", self.cycle)
    }
}

/// Runs `cycles` cycles of the scenario on `fmu`.
pub fn run(fmu: &'static Fmu, cycles: u64) -> Result<Tally, String> {
    run_on(Scenario::new(fmu)?, cycles)
}

/// Runs `cycles` cycles of the scenario on `fmu`, each followed by the FMI
/// 3.0 cycle on `fmu3`.
pub fn run_both(fmu: &'static Fmu, fmu3: &'static Fmu3, cycles: u64) -> Result<Tally, String> {
    run_on(Scenario::new(fmu)?.with_fmi3(fmu3)?, cycles)
}

fn run_on(mut scenario: Scenario, cycles: u64) -> Result<Tally, String> {
    for _ in 0..cycles {
        scenario.run_cycle()?;
    }
    Ok(scenario.tally)
}
