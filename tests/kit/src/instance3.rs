//! FMI 3.0's own calls on an [`Instance`]: instantiation, initialisation,
//! the typed getters and setters, steps, event handling and both kinds of
//! derivatives. What both versions call alike is in [`crate::instance`].

use std::ffi::CString;
use std::ptr::{null, null_mut};

use crate::fmi3::*;
use crate::instance::{Categories, Instance};
use crate::logger::{Log, Message, environment, fmi3_logger};
use crate::package::{Fmu3, packaged3};

/// An instance of the FMI 3.0 FMU.
pub type Instance3 = Instance<Api>;

/// `fmi3GetDirectionalDerivative` and `fmi3GetAdjointDerivative`.
type DerivativeFunction = unsafe extern "C" fn(
    fmi3Instance,
    *const u32,
    usize,
    *const u32,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> fmi3Status;

/// What `fmi3DoStep` writes besides its status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepResult {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// What `fmi3UpdateDiscreteStates` writes besides its status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteStatesUpdate {
    pub discrete_states_need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time_defined: bool,
    pub next_event_time: f64,
}

/// `Instance3::$set` and `Instance3::$get`: the values of the variables
/// `vrs` set or read through `fmi3Set<Type>` and `fmi3Get<Type>`; what a
/// getter has not written is `$unset`.
macro_rules! typed {
    ($($set:ident, $get:ident: $setter:ident, $getter:ident, $type:ty, $unset:expr;)*) => {
        impl Instance3 {
            $(
                pub fn $set(&self, vrs: &[u32], values: &[$type]) -> fmi3Status {
                    // SAFETY: arrays of `vrs.len()` and `values.len()` elements.
                    unsafe {
                        (self.api.$setter)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
                    }
                }

                pub fn $get(&self, vrs: &[u32]) -> (fmi3Status, Vec<$type>) {
                    let mut values = vec![$unset; vrs.len()];
                    // SAFETY: arrays of `vrs.len()` elements.
                    let status = unsafe {
                        (self.api.$getter)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len())
                    };
                    (status, values)
                }
            )*
        }
    };
}

typed! {
    set_float64, get_float64: fmi3SetFloat64, fmi3GetFloat64, f64, f64::NAN;
    set_int32, get_int32: fmi3SetInt32, fmi3GetInt32, i32, i32::MIN;
    set_int64, get_int64: fmi3SetInt64, fmi3GetInt64, i64, i64::MIN;
}

/// The C strings of an instantiation: name, token, resource path.
fn instantiation_strings(name: &str, token: &str) -> [CString; 3] {
    let resources = format!("{}/resources/", std::env::temp_dir().display());
    [name, token, &resources].map(|s| CString::new(s).expect("no NUL"))
}

impl Instance3 {
    /// A Co-Simulation instance of the packaged FMI 3.0 FMU with its
    /// instantiation token and logging on.
    pub fn co_simulation(name: &str) -> Instance3 {
        let fmu = packaged3();
        Instance3::instantiate_co_simulation(fmu, name, &fmu.model.guid, true, false, false)
            .expect("fmi3InstantiateCoSimulation")
    }

    /// A Model Exchange instance of the packaged FMI 3.0 FMU with its
    /// instantiation token and logging on.
    pub fn model_exchange(name: &str) -> Instance3 {
        let fmu = packaged3();
        Instance3::instantiate_model_exchange(fmu, name, &fmu.model.guid, true)
            .expect("fmi3InstantiateModelExchange")
    }

    /// `fmi3InstantiateCoSimulation` of `fmu` with no intermediate update;
    /// the log of the refusal if it returned null.
    pub fn instantiate_co_simulation(
        fmu: &'static Fmu3,
        name: &str,
        token: &str,
        logging: bool,
        event_mode_used: bool,
        early_return_allowed: bool,
    ) -> Result<Instance3, Vec<Message>> {
        let log = Box::new(Log::default());
        let [name, token, resources] = instantiation_strings(name, token);
        // SAFETY: valid strings, no required intermediate variables, and a
        // logger whose environment `log` outlives the instance.
        let c = unsafe {
            (fmu.api.fmi3InstantiateCoSimulation)(
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                logging,
                event_mode_used,
                early_return_allowed,
                null(),
                0,
                environment(&log),
                Some(fmi3_logger()),
                None,
            )
        };
        Instance3::from_handle(fmu, c, log)
    }

    /// `fmi3InstantiateModelExchange` of `fmu`; the log of the refusal if it
    /// returned null.
    pub fn instantiate_model_exchange(
        fmu: &'static Fmu3,
        name: &str,
        token: &str,
        logging: bool,
    ) -> Result<Instance3, Vec<Message>> {
        let log = Box::new(Log::default());
        let [name, token, resources] = instantiation_strings(name, token);
        // SAFETY: valid strings and a logger whose environment `log`
        // outlives the instance.
        let c = unsafe {
            (fmu.api.fmi3InstantiateModelExchange)(
                name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                logging,
                environment(&log),
                Some(fmi3_logger()),
            )
        };
        Instance3::from_handle(fmu, c, log)
    }

    fn from_handle(
        fmu: &'static Fmu3,
        c: fmi3Instance,
        log: Box<Log>,
    ) -> Result<Instance3, Vec<Message>> {
        if c.is_null() {
            Err(log.messages())
        } else {
            Ok(Instance {
                fmu,
                api: &fmu.api,
                c,
                log,
            })
        }
    }

    /// A Co-Simulation instance initialised as [`Instance3::initialize`]
    /// says: in step mode.
    pub fn initialized_co_simulation(name: &str, start: &[(&str, f64)]) -> Instance3 {
        Instance3::co_simulation(name).initialize(None, start)
    }

    /// This fresh instance with all categories logged, initialised from time
    /// 0 (relative tolerance `tolerance` if given) with the `start` values set
    /// in initialisation mode.
    pub fn initialize(self, tolerance: Option<f64>, start: &[(&str, f64)]) -> Instance3 {
        let logged_and_entered = move |fmu: &Instance3| {
            let logged = fmu.set_debug_logging(true, &[]);
            [logged, fmu.enter_initialization_mode(tolerance, 0.0, None)]
        };
        self.initialize_with(logged_and_entered, Instance3::set_by_name, start)
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi3Status {
        let categories = Categories::new(categories);
        // SAFETY: a live instance and `categories.len()` valid strings.
        unsafe { (self.api.fmi3SetDebugLogging)(self.c, on, categories.len(), categories.array()) }
    }

    /// `fmi3EnterInitializationMode` with FMI 2.0's experiment arguments.
    pub fn enter_initialization_mode(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe {
            (self.api.fmi3EnterInitializationMode)(
                self.c,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_step_mode(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi3EnterStepMode)(self.c) }
    }

    pub fn enter_configuration_mode(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi3EnterConfigurationMode)(self.c) }
    }

    pub fn exit_configuration_mode(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi3ExitConfigurationMode)(self.c) }
    }

    /// `fmi3DoStep` from `t` by `h`, `noSetFMUStatePriorToCurrentPoint` true.
    pub fn do_step(&self, t: f64, h: f64) -> (fmi3Status, StepResult) {
        // Flags the FMU must overwrite, and a time it must write.
        let mut result = StepResult {
            event_handling_needed: true,
            terminate_simulation: true,
            early_return: true,
            last_successful_time: f64::NAN,
        };
        // SAFETY: a live instance and a place for each result.
        let status = unsafe {
            (self.api.fmi3DoStep)(
                self.c,
                t,
                h,
                true,
                &mut result.event_handling_needed,
                &mut result.terminate_simulation,
                &mut result.early_return,
                &mut result.last_successful_time,
            )
        };
        (status, result)
    }

    /// Sets the variable `name` through the setter of its FMI 3.0 type.
    pub fn set_by_name(&self, name: &str, value: f64) -> fmi3Status {
        let variable = self.fmu.model.variable(name);
        let vr = [variable.value_reference];
        match fmi3_type(variable) {
            "Float64" => self.set_float64(&vr, &[value]),
            "Int32" => self.set_int32(&vr, &[value as i32]),
            "Enumeration" => self.set_int64(&vr, &[value as i64]),
            other => panic!("{name} is a {other}"),
        }
    }

    /// The Float64 variable `name`, which must be readable now.
    pub fn real(&self, name: &str) -> f64 {
        let (status, values) = self.get_float64(&[self.fmu.model.variable(name).value_reference]);
        assert_eq!(status, fmi3OK, "fmi3GetFloat64({name})");
        values[0]
    }

    /// The value references of every Float64 variable, in the order of the
    /// description.
    pub fn float64_vrs(&self) -> Vec<u32> {
        self.fmu
            .model
            .variables
            .iter()
            .filter(|v| fmi3_type(v) == "Float64")
            .map(|v| v.value_reference)
            .collect()
    }

    /// Every Float64 variable of the description, by value reference.
    pub fn all_reals(&self) -> (fmi3Status, Vec<f64>) {
        self.get_float64(&self.float64_vrs())
    }

    /// `fmi3UpdateDiscreteStates`: the status and what it wrote.
    pub fn update_discrete_states(&self) -> (fmi3Status, DiscreteStatesUpdate) {
        // Flags and a time the FMU must overwrite.
        let mut u = DiscreteStatesUpdate {
            discrete_states_need_update: true,
            terminate_simulation: true,
            nominals_of_continuous_states_changed: true,
            values_of_continuous_states_changed: true,
            next_event_time_defined: true,
            next_event_time: f64::NAN,
        };
        // SAFETY: a live instance and a place for each result.
        let status = unsafe {
            (self.api.fmi3UpdateDiscreteStates)(
                self.c,
                &mut u.discrete_states_need_update,
                &mut u.terminate_simulation,
                &mut u.nominals_of_continuous_states_changed,
                &mut u.values_of_continuous_states_changed,
                &mut u.next_event_time_defined,
                &mut u.next_event_time,
            )
        };
        (status, u)
    }

    /// `fmi3CompletedIntegratorStep`: the status, `enterEventMode` and
    /// `terminateSimulation`.
    pub fn completed_integrator_step(&self) -> (fmi3Status, bool, bool) {
        let (mut enter_event_mode, mut terminate) = (true, true);
        // SAFETY: a live instance and places for both flags.
        let status = unsafe {
            (self.api.fmi3CompletedIntegratorStep)(
                self.c,
                true,
                &mut enter_event_mode,
                &mut terminate,
            )
        };
        (status, enter_event_mode, terminate)
    }

    /// `fmi3GetNumberOfContinuousStates` and `fmi3GetNumberOfEventIndicators`.
    pub fn numbers(&self) -> (fmi3Status, usize, usize) {
        let (mut nx, mut ni) = (usize::MAX, usize::MAX);
        // SAFETY: a live instance and a place for each number.
        let statuses = unsafe {
            [
                (self.api.fmi3GetNumberOfContinuousStates)(self.c, &mut nx),
                (self.api.fmi3GetNumberOfEventIndicators)(self.c, &mut ni),
            ]
        };
        (statuses.into_iter().max().unwrap_or(fmi3OK), nx, ni)
    }

    /// `fmi3GetDirectionalDerivative`: the derivatives of `unknowns` along
    /// `seed`, a direction in the space of `knowns`.
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> (fmi3Status, Vec<f64>) {
        self.derivative(
            self.api.fmi3GetDirectionalDerivative,
            unknowns,
            knowns,
            seed,
            unknowns.len(),
        )
    }

    /// `fmi3GetAdjointDerivative`: `seedᵀ J`, where `seed` weighs the
    /// `unknowns` and `J` is their Jacobian with respect to the `knowns`.
    pub fn adjoint_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
    ) -> (fmi3Status, Vec<f64>) {
        self.derivative(
            self.api.fmi3GetAdjointDerivative,
            unknowns,
            knowns,
            seed,
            knowns.len(),
        )
    }

    /// One of the two derivative functions, whose C signatures agree, with
    /// `n` places for the sensitivities.
    fn derivative(
        &self,
        function: DerivativeFunction,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        n: usize,
    ) -> (fmi3Status, Vec<f64>) {
        let mut sensitivity = vec![f64::NAN; n];
        // SAFETY: arrays of the lengths passed.
        let status = unsafe {
            function(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                seed.len(),
                sensitivity.as_mut_ptr(),
                sensitivity.len(),
            )
        };
        (status, sensitivity)
    }

    /// `fmi3GetOutputDerivatives` of `vrs` of the given `orders`.
    pub fn output_derivatives(&self, vrs: &[u32], orders: &[i32]) -> (fmi3Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of `vrs.len()` elements.
        let status = unsafe {
            (self.api.fmi3GetOutputDerivatives)(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                orders.as_ptr(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        (status, values)
    }

    /// A null FMU-state slot, for the state functions.
    pub fn no_state() -> fmi3FMUState {
        null_mut()
    }
}
