//! The FMI 3.0 part of a cycle: every function of the FMI 3.0 headers at
//! least once, on the FMI 3.0 FMU (the same binary as FMI 2.0's, through its
//! `fmi3*` symbols).
//!
//! - instantiations the FMU refuses (another FMU's token, `eventModeUsed`,
//!   Scheduled Execution), each with a message;
//! - a Co-Simulation instance: start values and the tyre model set in
//!   initialisation mode, [`STEPS`](super::STEPS) steps with every input set
//!   and every output read, an empty request of every type the FMU has no
//!   variables of, both derivatives, FMU states taken, restored, serialized
//!   and deserialized, the calls the FMU refuses (a non-empty request of
//!   those types, the clocks and intervals, configuration mode, variable
//!   dependencies, output derivatives, a corrupted state), rolled back;
//!   `fmi3Terminate`, `fmi3Reset`, a second run, and states left to
//!   `fmi3FreeInstance`;
//! - a Model Exchange instance: the numbers of states and event indicators,
//!   the nominals, both derivatives, explicit Euler steps until the braked
//!   car stops, which `fmi3EnterEventMode` and `fmi3UpdateDiscreteStates`
//!   handle; an FMU state; freed in continuous-time mode.
//!
//! Which functions a cycle called is counted: a cycle that misses one of the
//! headers' functions is an error.

use std::collections::BTreeSet;
use std::ffi::CString;
use std::ptr::{null, null_mut};

use super::{CATEGORIES, EULER_STEP, MAX_EULER_STEPS_TO_STOP, STEP_SIZE, STEPS, Scenario};
use crate::fmi3::*;
use crate::instance3::Instance3;
use crate::logger::{Log, environment, fmi3_logger};
use crate::package::Fmu3;

/// The start speed and brake force of the Model Exchange episode, as FMI
/// 2.0's: the car stops after a few Euler steps.
const START_SPEED: f64 = 0.5;
const BRAKE_FORCE: f64 = 10_000.0;

/// The FMI 3.0 functions a cycle called.
type Called = BTreeSet<&'static str>;

impl Scenario {
    pub(super) fn fmi3_cycle(&mut self, fmu: &'static Fmu3) -> Result<(), String> {
        let mut called = Called::new();
        // SAFETY: fmi3GetVersion takes nothing and returns a static string.
        let version = crate::text(unsafe { (fmu.api.fmi3GetVersion)() });
        if version.as_deref() != Some("3.0") {
            return Err(self.at(&format!("fmi3GetVersion answered {version:?}")));
        }
        called.insert("fmi3GetVersion");
        self.fmi3_refused_instantiations(fmu, &mut called)?;
        self.fmi3_co_simulation(fmu, &mut called)?;
        self.fmi3_model_exchange(fmu, &mut called)?;
        let missing: Vec<&&str> = FUNCTIONS.iter().filter(|f| !called.contains(*f)).collect();
        if !missing.is_empty() {
            return Err(self.at(&format!("the FMI 3.0 cycle called no {missing:?}")));
        }
        self.tally.fmi3_functions = called.len();
        Ok(())
    }

    fn fmi3_refused_instantiations(
        &mut self,
        fmu: &'static Fmu3,
        called: &mut Called,
    ) -> Result<(), String> {
        let token = &fmu.model.guid;
        let foreign = "{00000000-0000-0000-0000-000000000000}";
        for (what, refusal) in [
            (
                "fmi3InstantiateCoSimulation with another FMU's token",
                Instance3::instantiate_co_simulation(fmu, "refused", foreign, true, false, false),
            ),
            (
                "fmi3InstantiateCoSimulation with eventModeUsed",
                Instance3::instantiate_co_simulation(fmu, "refused", token, true, true, false),
            ),
        ] {
            match refusal {
                Ok(_) => return Err(self.at(&format!("{what} returned an instance"))),
                Err(messages) => {
                    self.count(&messages)?;
                    if !messages.iter().any(|m| m.status == fmi3Error) {
                        return Err(self.at(&format!("{what} was refused without a message")));
                    }
                    self.tally.refused_calls += 1;
                }
            }
        }
        called.insert("fmi3InstantiateCoSimulation");
        let log = Log::default();
        let [name, token] = ["scheduled", token].map(|s| CString::new(s).expect("no NUL"));
        // SAFETY: valid strings, and a logger whose environment `log`
        // outlives the call.
        let c = unsafe {
            (fmu.api.fmi3InstantiateScheduledExecution)(
                name.as_ptr(),
                token.as_ptr(),
                null(),
                false,
                true,
                environment(&log),
                Some(fmi3_logger()),
                None,
                None,
                None,
            )
        };
        called.insert("fmi3InstantiateScheduledExecution");
        if !c.is_null() || !log.has_error() {
            return Err(self.at("fmi3InstantiateScheduledExecution was not refused with a message"));
        }
        self.count(&log.messages())?;
        self.tally.refused_calls += 1;
        Ok(())
    }

    fn fmi3_instance(
        &mut self,
        fmu: &'static Fmu3,
        model_exchange: bool,
        called: &mut Called,
    ) -> Result<Instance3, String> {
        let token = &fmu.model.guid;
        let (instance, function) = if model_exchange {
            (
                Instance3::instantiate_model_exchange(fmu, "memcheck-fmi3-me", token, true),
                "fmi3InstantiateModelExchange",
            )
        } else {
            (
                Instance3::instantiate_co_simulation(
                    fmu,
                    "memcheck-fmi3",
                    token,
                    true,
                    false,
                    false,
                ),
                "fmi3InstantiateCoSimulation",
            )
        };
        let instance = instance.map_err(|_| self.at(&format!("{function} returned null")))?;
        called.insert(function);
        self.tally.instances += 1;
        self.tally.fmi3_instances += 1;
        self.ok(
            "fmi3SetDebugLogging",
            instance.set_debug_logging(true, &CATEGORIES),
        )?;
        called.insert("fmi3SetDebugLogging");
        Ok(instance)
    }

    /// Initialisation with the mass and the tyre model set and read, and the
    /// start speed `v`.
    fn fmi3_initialize(&self, fmu: &Instance3, v: f64, called: &mut Called) -> Result<(), String> {
        let r = &self.references;
        self.ok(
            "fmi3EnterInitializationMode",
            fmu.enter_initialization_mode(Some(1e-6), 0.0, Some(10.0)),
        )?;
        self.ok(
            "fmi3SetFloat64 of m",
            fmu.set_float64(&[r.mass], &[self.mass]),
        )?;
        self.ok(
            "fmi3SetFloat64 of the start v",
            fmu.set_float64(&[r.speed], &[v]),
        )?;
        let tyre = fmu.fmu.model.variable("tyreModel").value_reference;
        self.ok("fmi3SetInt64 of tyreModel", fmu.set_int64(&[tyre], &[2]))?;
        let (status, code) = fmu.get_int64(&[tyre]);
        self.ok("fmi3GetInt64 of tyreModel", status)?;
        if code != [2] {
            return Err(self.at(&format!("fmi3GetInt64 of tyreModel gave {code:?}, not [2]")));
        }
        self.ok("fmi3ExitInitializationMode", fmu.exit_initialization_mode())?;
        called.extend([
            "fmi3EnterInitializationMode",
            "fmi3SetFloat64",
            "fmi3SetInt64",
            "fmi3GetInt64",
            "fmi3ExitInitializationMode",
        ]);
        Ok(())
    }

    /// `n` communication steps from `t`, every input set before and every
    /// output read after each; the time reached.
    fn fmi3_steps(&mut self, fmu: &Instance3, mut t: f64, n: usize) -> Result<f64, String> {
        let r = &self.references;
        for _ in 0..n {
            let inputs = [r.delta, r.brake_force, r.throttle, r.wind];
            let values = [0.02 * t.sin(), 0.0, 0.3, 1.0];
            self.ok(
                "fmi3SetFloat64 of the inputs",
                fmu.set_float64(&inputs, &values),
            )?;
            self.ok("fmi3SetInt32 of gear", fmu.set_int32(&[r.gear], &[3]))?;
            let (status, step) = fmu.do_step(t, STEP_SIZE);
            self.ok("fmi3DoStep", status)?;
            if step.early_return || step.event_handling_needed || step.terminate_simulation {
                return Err(self.at(&format!("fmi3DoStep reported {step:?}")));
            }
            self.ok(
                "fmi3GetFloat64 of the outputs",
                fmu.get_float64(&r.outputs).0,
            )?;
            self.ok("fmi3GetInt32 of gear", fmu.get_int32(&[r.gear]).0)?;
            t += STEP_SIZE;
        }
        self.tally.steps += n as u64;
        Ok(t)
    }

    fn fmi3_co_simulation(
        &mut self,
        fmu3: &'static Fmu3,
        called: &mut Called,
    ) -> Result<(), String> {
        let fmu = self.fmi3_instance(fmu3, false, called)?;
        self.fmi3_initialize(&fmu, 15.0, called)?;
        let t = self.fmi3_steps(&fmu, 0.0, STEPS)?;
        called.extend([
            "fmi3SetInt32",
            "fmi3DoStep",
            "fmi3GetFloat64",
            "fmi3GetInt32",
        ]);
        self.fmi3_empty_requests(&fmu, called)?;
        self.fmi3_derivatives(
            &fmu,
            &self.references.outputs.clone(),
            &self.references.real_inputs.clone(),
            called,
        )?;

        // FMU states.
        let (mut taken, taken_at, bytes, mut copy) =
            self.states_round(&fmu, t, |scenario, t| scenario.fmi3_steps(&fmu, t, 1))?;
        called.extend([
            "fmi3GetFMUState",
            "fmi3SetFMUState",
            "fmi3SerializedFMUStateSize",
            "fmi3SerializeFMUState",
            "fmi3DeserializeFMUState",
        ]);

        self.fmi3_refusals(&fmu, &bytes, called)?;
        self.ok("fmi3SetFMUState after the refusals", fmu.set_state(copy))?;
        self.fmi3_steps(&fmu, taken_at, 1)?;
        self.ok("fmi3FreeFMUState", fmu.free_state(&mut taken))?;
        self.ok("fmi3FreeFMUState of the copy", fmu.free_state(&mut copy))?;
        called.insert("fmi3FreeFMUState");
        self.tally.states_freed += 2;

        self.leave_state(&fmu, "fmi3GetFMUState, left")?;
        self.ok("fmi3Terminate", fmu.terminate())?;
        self.ok(
            "fmi3GetFloat64 after fmi3Terminate",
            fmu.get_float64(&self.references.outputs).0,
        )?;
        self.ok("fmi3Reset", fmu.reset())?;
        called.extend(["fmi3Terminate", "fmi3Reset"]);
        self.fmi3_initialize(&fmu, 15.0, called)?;
        self.fmi3_steps(&fmu, 0.0, 1)?;
        self.leave_state(&fmu, "fmi3GetFMUState after fmi3Reset, left")?;
        self.take_messages(&fmu)?;
        drop(fmu);
        called.insert("fmi3FreeInstance");
        Ok(())
    }

    /// An empty request of every type this FMU has no variables of: answered.
    fn fmi3_empty_requests(&self, fmu: &Instance3, called: &mut Called) -> Result<(), String> {
        let (api, c) = (fmu.api, fmu.c);
        macro_rules! empty {
            ($($function:ident($($argument:expr),*);)*) => {$(
                // SAFETY: a live instance and no elements.
                let status = unsafe { (api.$function)(c, null(), 0, $($argument),*) };
                self.ok(concat!("an empty ", stringify!($function)), status)?;
                called.insert(stringify!($function));
            )*};
        }
        empty! {
            fmi3GetFloat32(null_mut(), 0);
            fmi3GetInt8(null_mut(), 0);
            fmi3GetUInt8(null_mut(), 0);
            fmi3GetInt16(null_mut(), 0);
            fmi3GetUInt16(null_mut(), 0);
            fmi3GetUInt32(null_mut(), 0);
            fmi3GetUInt64(null_mut(), 0);
            fmi3GetBoolean(null_mut(), 0);
            fmi3GetString(null_mut(), 0);
            fmi3GetBinary(null_mut(), null_mut(), 0);
            fmi3GetClock(null_mut());
            fmi3SetFloat32(null(), 0);
            fmi3SetInt8(null(), 0);
            fmi3SetUInt8(null(), 0);
            fmi3SetInt16(null(), 0);
            fmi3SetUInt16(null(), 0);
            fmi3SetUInt32(null(), 0);
            fmi3SetUInt64(null(), 0);
            fmi3SetBoolean(null(), 0);
            fmi3SetString(null(), 0);
            fmi3SetBinary(null(), null(), 0);
            fmi3SetClock(null());
        }
        Ok(())
    }

    /// Both derivatives of `unknowns` by `knowns`, which must be finite, and
    /// agree: `vᵀ(J u)` is `(Jᵀ v)ᵀ u` for the seeds of ones.
    fn fmi3_derivatives(
        &mut self,
        fmu: &Instance3,
        unknowns: &[u32],
        knowns: &[u32],
        called: &mut Called,
    ) -> Result<(), String> {
        let (status, ju) = fmu.directional_derivative(unknowns, knowns, &vec![1.0; knowns.len()]);
        self.ok("fmi3GetDirectionalDerivative", status)?;
        let (status, jtv) = fmu.adjoint_derivative(unknowns, knowns, &vec![1.0; unknowns.len()]);
        self.ok("fmi3GetAdjointDerivative", status)?;
        self.all_finite("the directional derivatives", &ju)?;
        self.all_finite("the adjoint derivatives", &jtv)?;
        let (forward, reverse): (f64, f64) = (ju.iter().sum(), jtv.iter().sum());
        let scale = ju.iter().chain(&jtv).map(|d| d.abs()).sum::<f64>().max(1.0);
        if (forward - reverse).abs() > 1e-9 * scale {
            return Err(self.at(&format!(
                "the sum of the directional derivatives is {forward}, of the adjoint ones {reverse}"
            )));
        }
        called.extend(["fmi3GetDirectionalDerivative", "fmi3GetAdjointDerivative"]);
        self.tally.directional_derivatives += 2;
        Ok(())
    }

    /// The calls a Co-Simulation instance in step mode refuses, each with a
    /// message.
    fn fmi3_refusals(
        &mut self,
        fmu: &Instance3,
        bytes: &[u8],
        called: &mut Called,
    ) -> Result<(), String> {
        let (api, c) = (fmu.api, fmu.c);
        let vrs = [self.references.delta];
        let (mut f64s, mut u64s, mut qualifiers, mut kinds) = ([0.0], [0u64], [0], [0]);
        let (mut sizes, mut vrs_out, mut n) = ([0usize], [0u32], 0usize);
        let mut f32s = [0.0f32];
        macro_rules! refused {
            ($($function:ident($($argument:expr),*);)*) => {$(
                // SAFETY: a live instance and arrays of the lengths passed.
                self.refuse(fmu, stringify!($function), || unsafe { (api.$function)(c, $($argument),*) })?;
                called.insert(stringify!($function));
            )*};
        }
        refused! {
            fmi3GetFloat32(vrs.as_ptr(), 1, f32s.as_mut_ptr(), 1);
            fmi3EnterConfigurationMode();
            fmi3ExitConfigurationMode();
            fmi3GetNumberOfVariableDependencies(vrs[0], &mut n);
            fmi3GetVariableDependencies(vrs[0], sizes.as_mut_ptr(), vrs_out.as_mut_ptr(), sizes.as_mut_ptr(), kinds.as_mut_ptr(), 1);
            fmi3GetOutputDerivatives(vrs.as_ptr(), 1, [1].as_ptr(), f64s.as_mut_ptr(), 1);
            fmi3EnterStepMode();
            fmi3EvaluateDiscreteStates();
            fmi3ActivateModelPartition(vrs[0], 0.0);
            fmi3GetIntervalDecimal(vrs.as_ptr(), 1, f64s.as_mut_ptr(), qualifiers.as_mut_ptr());
            fmi3GetIntervalFraction(vrs.as_ptr(), 1, u64s.as_mut_ptr(), u64s.as_mut_ptr(), qualifiers.as_mut_ptr());
            fmi3GetShiftDecimal(vrs.as_ptr(), 1, f64s.as_mut_ptr());
            fmi3GetShiftFraction(vrs.as_ptr(), 1, u64s.as_mut_ptr(), u64s.as_mut_ptr());
            fmi3SetIntervalDecimal(vrs.as_ptr(), 1, [1.0].as_ptr());
            fmi3SetIntervalFraction(vrs.as_ptr(), 1, [1u64].as_ptr(), [1u64].as_ptr());
            fmi3SetShiftDecimal(vrs.as_ptr(), 1, [1.0].as_ptr());
            fmi3SetShiftFraction(vrs.as_ptr(), 1, [1u64].as_ptr(), [1u64].as_ptr());
            fmi3UpdateDiscreteStates(&mut false, &mut false, &mut false, &mut false, &mut false, &mut 0.0);
            fmi3EnterContinuousTimeMode();
        }
        self.refuse(fmu, "fmi3GetFloat64 of an unknown value reference", || {
            fmu.get_float64(&[999_999]).0
        })?;
        let mut corrupted = bytes.to_vec();
        corrupted[bytes.len() / 2] ^= 0xff;
        self.refuse(fmu, "fmi3DeserializeFMUState of corrupted bytes", || {
            fmu.deserialize_into(&corrupted, &mut null_mut())
        })?;
        self.refuse(fmu, "fmi3SetFMUState of a null state", || {
            fmu.set_state(null_mut())
        })?;
        Ok(())
    }

    fn fmi3_model_exchange(
        &mut self,
        fmu3: &'static Fmu3,
        called: &mut Called,
    ) -> Result<(), String> {
        let fmu = self.fmi3_instance(fmu3, true, called)?;
        self.tally.model_exchange_instances += 1;
        let r = &self.references;
        let (nx, ni) = (r.states.len(), r.event_indicators);
        self.ok(
            "fmi3EnterInitializationMode",
            fmu.enter_initialization_mode(Some(1e-6), 0.0, Some(10.0)),
        )?;
        let start = [r.speed, r.brake_force, r.throttle];
        self.ok(
            "fmi3SetFloat64 of v, F_B and phi",
            fmu.set_float64(&start, &[START_SPEED, BRAKE_FORCE, 0.0]),
        )?;
        self.ok("fmi3ExitInitializationMode", fmu.exit_initialization_mode())?;
        self.fmi3_event_iteration(&fmu, "after initialisation")?;
        let numbers = fmu.numbers();
        if numbers != (fmi3OK, nx, ni) {
            return Err(self.at(&format!(
                "fmi3GetNumberOfContinuousStates and fmi3GetNumberOfEventIndicators answered \
                 {numbers:?}, not ({nx}, {ni})"
            )));
        }
        let (status, nominals) = fmu.get_nominals_of_continuous_states(nx);
        self.ok("fmi3GetNominalsOfContinuousStates", status)?;
        self.all_finite("the nominals", &nominals)?;
        let (derivatives, states) = (
            self.references.derivatives.clone(),
            self.references.states.clone(),
        );
        self.fmi3_derivatives(&fmu, &derivatives, &states, called)?;
        called.extend([
            "fmi3UpdateDiscreteStates",
            "fmi3EnterContinuousTimeMode",
            "fmi3GetNumberOfContinuousStates",
            "fmi3GetNumberOfEventIndicators",
            "fmi3GetNominalsOfContinuousStates",
        ]);

        // Euler steps until the braked car stops: the event.
        let (status, mut x) = fmu.get_continuous_states(nx);
        self.ok("fmi3GetContinuousStates", status)?;
        let mut t = 0.0;
        let mut steps = 0;
        while self.fmi3_euler_step(&fmu, &mut t, &mut x)? > 0.0 {
            steps += 1;
            if steps == MAX_EULER_STEPS_TO_STOP {
                return Err(self.at("the braked car did not stop (FMI 3.0)"));
            }
        }
        self.ok("fmi3EnterEventMode", fmu.enter_event_mode())?;
        self.fmi3_event_iteration(&fmu, "at the stop")?;
        self.tally.events += 1;
        called.extend([
            "fmi3GetContinuousStates",
            "fmi3SetTime",
            "fmi3SetContinuousStates",
            "fmi3GetContinuousStateDerivatives",
            "fmi3GetEventIndicators",
            "fmi3CompletedIntegratorStep",
            "fmi3EnterEventMode",
        ]);
        let (status, x) = fmu.get_continuous_states(nx);
        self.ok("fmi3GetContinuousStates after the stop", status)?;
        if x[self.references.v_index] != 0.0 {
            return Err(self.at("after the stop event (FMI 3.0) the car is not at rest"));
        }
        self.leave_state(&fmu, "fmi3GetFMUState in continuous-time mode, left")?;
        self.take_messages(&fmu)?;
        drop(fmu);
        Ok(())
    }

    /// `fmi3UpdateDiscreteStates`, which must settle at once, then
    /// `fmi3EnterContinuousTimeMode`.
    fn fmi3_event_iteration(&self, fmu: &Instance3, what: &str) -> Result<(), String> {
        let (status, update) = fmu.update_discrete_states();
        self.ok(&format!("fmi3UpdateDiscreteStates {what}"), status)?;
        if update.discrete_states_need_update
            || update.terminate_simulation
            || update.nominals_of_continuous_states_changed
            || update.next_event_time_defined
        {
            return Err(self.at(&format!(
                "fmi3UpdateDiscreteStates {what} reported {update:?}"
            )));
        }
        self.ok(
            "fmi3EnterContinuousTimeMode",
            fmu.enter_continuous_time_mode(),
        )
    }

    /// One explicit Euler step of [`EULER_STEP`] from `t` and `x`; the first
    /// event indicator at its end.
    fn fmi3_euler_step(
        &mut self,
        fmu: &Instance3,
        t: &mut f64,
        x: &mut [f64],
    ) -> Result<f64, String> {
        self.ok("fmi3SetTime", fmu.set_time(*t))?;
        self.ok("fmi3SetContinuousStates", fmu.set_continuous_states(x))?;
        let (status, dx) = fmu.get_derivatives(x.len());
        self.ok("fmi3GetContinuousStateDerivatives", status)?;
        for (state, derivative) in x.iter_mut().zip(&dx) {
            *state += EULER_STEP * derivative;
        }
        *t += EULER_STEP;
        self.ok("fmi3SetTime", fmu.set_time(*t))?;
        self.ok("fmi3SetContinuousStates", fmu.set_continuous_states(x))?;
        let (status, z) = fmu.get_event_indicators(self.references.event_indicators);
        self.ok("fmi3GetEventIndicators", status)?;
        self.all_finite("the event indicators", &z)?;
        let (status, enter_event_mode, terminate) = fmu.completed_integrator_step();
        self.ok("fmi3CompletedIntegratorStep", status)?;
        if enter_event_mode || terminate {
            return Err(self.at("fmi3CompletedIntegratorStep asked for an event or the end"));
        }
        self.tally.euler_steps += 1;
        Ok(z[0])
    }
}
