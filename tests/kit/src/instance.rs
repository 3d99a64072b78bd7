//! One instance of an FMU with a recording logger, and its functions called
//! through the C ABI with arrays and slots of the right lengths: what an
//! importer's code does. Bad arguments are passed through [`Instance::api`]
//! and [`Instance::c`] directly.
//!
//! [`Instance`] is generic over the FMI version: what both versions call
//! alike (the FMU states, the Model Exchange arrays, terminate, reset, free)
//! is written here once; this file adds FMI 2.0's own calls, and
//! [`crate::instance3`] FMI 3.0's.

use std::ffi::{CString, c_int};
use std::ptr::{null, null_mut};

use crate::c_api::{Handle, RealsGetter, Status, Version};
use crate::fmi2::*;
use crate::logger::{Log, Message, callbacks};
use crate::package::{Fmu, model, packaged};

/// One instance of the FMU, of FMI version `V` (FMI 2.0 unless said), with a
/// recording logger; freed on drop.
#[derive(Debug)]
pub struct Instance<V: Version = Api> {
    /// The FMU this is an instance of.
    pub fmu: &'static Fmu<V>,
    pub api: &'static V,
    pub c: Handle,
    pub log: Box<Log>,
}

// SAFETY: the FMU's instances may be used from any thread, one call at a time
// (FMI 2.0 and 3.0, and this FMU keeps no thread-local state); `Instance` is
// not `Sync`.
unsafe impl<V: Version> Send for Instance<V> {}

impl Instance {
    /// A Co-Simulation instance with the archive's GUID and logging on.
    pub fn new(name: &str) -> Instance {
        Instance::with(name, fmi2CoSimulation, &model().guid, true).expect("fmi2Instantiate")
    }

    /// A Model Exchange instance with the archive's GUID and logging on.
    pub fn new_model_exchange(name: &str) -> Instance {
        Instance::with(name, fmi2ModelExchange, &model().guid, true).expect("fmi2Instantiate")
    }

    /// `fmi2Instantiate` of the packaged FMU with a type and a GUID of the
    /// caller's choice; the log of the refusal if the FMU returned null.
    pub fn with(
        name: &str,
        fmu_type: c_int,
        guid: &str,
        logging: bool,
    ) -> Result<Instance, Vec<Message>> {
        Instance::of(packaged(), name, fmu_type, guid, logging)
    }

    /// `fmi2Instantiate` of `fmu`; the log of the refusal if it returned null.
    pub fn of(
        fmu: &'static Fmu,
        name: &str,
        fmu_type: c_int,
        guid: &str,
        logging: bool,
    ) -> Result<Instance, Vec<Message>> {
        let api = &fmu.api;
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let name = CString::new(name).expect("no NUL");
        let guid = CString::new(guid).expect("no NUL");
        let resources = CString::new(format!(
            "file://{}/resources",
            std::env::temp_dir().display()
        ))
        .expect("no NUL");
        // SAFETY: valid strings and callbacks; `log` outlives the instance.
        let c = unsafe {
            (api.fmi2Instantiate)(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                resources.as_ptr(),
                &functions,
                fmi2False,
                if logging { fmi2True } else { fmi2False },
            )
        };
        if c.is_null() {
            Err(log.messages())
        } else {
            Ok(Instance { fmu, api, c, log })
        }
    }

    /// Instantiated, with all categories logged, initialised with the
    /// default experiment (relative tolerance `tolerance` if given) and `start`
    /// values set in initialisation mode.
    pub fn initialized(name: &str, tolerance: Option<f64>, start: &[(&str, f64)]) -> Instance {
        Instance::new(name).initialize(tolerance, start)
    }

    /// A Model Exchange instance initialised like [`Instance::initialized`]:
    /// in event mode, right after `fmi2ExitInitializationMode`.
    pub fn initialized_model_exchange(
        name: &str,
        tolerance: Option<f64>,
        start: &[(&str, f64)],
    ) -> Instance {
        Instance::new_model_exchange(name).initialize(tolerance, start)
    }

    /// This fresh instance with all categories logged, initialised as
    /// [`Instance::initialized`] says.
    pub fn initialize(self, tolerance: Option<f64>, start: &[(&str, f64)]) -> Instance {
        self.initialize_with(
            |fmu| {
                [
                    fmu.set_debug_logging(true, &[]),
                    fmu.setup_experiment(tolerance, 0.0, None),
                    fmu.enter_initialization_mode(),
                ]
            },
            |fmu: &Instance, name: &str, value: f64| fmu.set_by_name(name, value),
            start,
        )
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let categories = Categories::new(categories);
        // SAFETY: a live instance and `categories.len()` valid strings.
        unsafe {
            (self.api.fmi2SetDebugLogging)(
                self.c,
                if on { fmi2True } else { fmi2False },
                categories.len(),
                categories.array(),
            )
        }
    }

    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe {
            (self.api.fmi2SetupExperiment)(
                self.c,
                tolerance.is_some().into(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some().into(),
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization_mode(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2EnterInitializationMode)(self.c) }
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2DoStep)(self.c, t, h, fmi2True) }
    }

    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of `vrs.len()` elements.
        unsafe { (self.api.fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of `vrs.len()` elements.
        let status =
            unsafe { (self.api.fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (status, values)
    }

    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of `vrs.len()` elements.
        unsafe { (self.api.fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_integers(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut values = vec![i32::MIN; vrs.len()];
        // SAFETY: arrays of `vrs.len()` elements.
        let status = unsafe {
            (self.api.fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        (status, values)
    }

    /// `fmi2SetReal` of one variable.
    pub fn set_real(&self, vr: fmi2ValueReference, value: f64) -> fmi2Status {
        self.set_reals(&[vr], &[value])
    }

    /// `fmi2SetInteger` of one variable.
    pub fn set_integer(&self, vr: fmi2ValueReference, value: i32) -> fmi2Status {
        self.set_integers(&[vr], &[value])
    }

    /// Sets the variable `name` through the setter of its type.
    pub fn set_by_name(&self, name: &str, value: f64) -> fmi2Status {
        let variable = self.fmu.model.variable(name);
        match variable.kind.as_str() {
            "Real" => self.set_reals(&[variable.value_reference], &[value]),
            "Integer" => self.set_integers(&[variable.value_reference], &[value as i32]),
            other => panic!("{name} is a {other}"),
        }
    }

    /// The Real variable `name`, which must be readable now.
    pub fn real(&self, name: &str) -> f64 {
        let (status, values) = self.get_reals(&[self.fmu.model.variable(name).value_reference]);
        assert_eq!(status, fmi2OK, "fmi2GetReal({name})");
        values[0]
    }

    /// Every Real variable of the description, by value reference.
    pub fn all_reals(&self) -> (fmi2Status, Vec<f64>) {
        let vrs: Vec<u32> = self
            .fmu
            .model
            .variables
            .iter()
            .filter(|v| v.kind == "Real")
            .map(|v| v.value_reference)
            .collect();
        self.get_reals(&vrs)
    }
}

/// Log categories as `SetDebugLogging` takes them: C strings and an array
/// of pointers to them, null when there are none (as both versions require).
pub(crate) struct Categories {
    _owned: Vec<CString>,
    pointers: Vec<*const std::ffi::c_char>,
}

impl Categories {
    pub(crate) fn new(categories: &[&str]) -> Categories {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).expect("no NUL"))
            .collect();
        let pointers = owned.iter().map(|c| c.as_ptr()).collect();
        Categories {
            _owned: owned,
            pointers,
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.pointers.len()
    }

    /// The array, valid while `self` is.
    pub(crate) fn array(&self) -> *const *const std::ffi::c_char {
        if self.pointers.is_empty() {
            null()
        } else {
            self.pointers.as_ptr()
        }
    }
}

/// FMI 2.0's own Model Exchange calls.
impl Instance {
    /// `fmi2NewDiscreteStates`: the status and the event info it wrote.
    pub fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        // Flags the FMU must overwrite: 2 is neither fmi2True nor fmi2False.
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 2,
            terminateSimulation: 2,
            nominalsOfContinuousStatesChanged: 2,
            valuesOfContinuousStatesChanged: 2,
            nextEventTimeDefined: 2,
            nextEventTime: f64::NAN,
        };
        // SAFETY: a live instance and a place for the event info.
        let status = unsafe { (self.api.fmi2NewDiscreteStates)(self.c, &mut info) };
        (status, info)
    }

    /// `fmi2CompletedIntegratorStep`: the status, `enterEventMode` and
    /// `terminateSimulation`.
    pub fn completed_integrator_step(&self) -> (fmi2Status, fmi2Boolean, fmi2Boolean) {
        let (mut enter_event_mode, mut terminate) = (2, 2);
        // SAFETY: a live instance and places for both flags.
        let status = unsafe {
            (self.api.fmi2CompletedIntegratorStep)(
                self.c,
                fmi2True,
                &mut enter_event_mode,
                &mut terminate,
            )
        };
        (status, enter_event_mode, terminate)
    }
}

/// What both versions call alike: the same C signatures, reached through
/// [`Version::shared`].
impl<V: Version> Instance<V> {
    /// An initialisation as both versions make it: `begin`, the version's
    /// calls from logging on into initialisation mode, each of which must
    /// answer OK; the `start` values set by `set`; `ExitInitializationMode`.
    pub(crate) fn initialize_with<const N: usize>(
        self,
        begin: impl FnOnce(&Self) -> [Status; N],
        set: impl Fn(&Self, &str, f64) -> Status,
        start: &[(&str, f64)],
    ) -> Self {
        let begun = begin(&self);
        assert_eq!(begun, [0; N], "{}: into initialisation mode", V::NAME);
        for (name, value) in start {
            let status = set(&self, name, *value);
            assert!(
                status == 0,
                "{}: setting {name} = {value}: {status}",
                V::NAME
            );
        }
        assert_eq!(
            self.exit_initialization_mode(),
            0,
            "{}: ExitInitializationMode",
            V::NAME
        );
        self
    }

    pub fn exit_initialization_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.api.shared().exit_initialization_mode)(self.c) }
    }

    pub fn terminate(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.api.shared().terminate)(self.c) }
    }

    pub fn reset(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.api.shared().reset)(self.c) }
    }

    /// `GetFMUstate` into a new state.
    pub fn get_state(&self) -> (Status, Handle) {
        let mut state = null_mut();
        let status = self.get_state_into(&mut state);
        (status, state)
    }

    /// `GetFMUstate` into the slot `state`: a new state if it is null, else
    /// the state it holds overwritten.
    pub fn get_state_into(&self, state: &mut Handle) -> Status {
        // SAFETY: a live instance and a writable slot; the FMU checks its content.
        unsafe { (self.api.shared().get_state)(self.c, state) }
    }

    pub fn set_state(&self, state: Handle) -> Status {
        // SAFETY: a live instance; the FMU checks the state.
        unsafe { (self.api.shared().set_state)(self.c, state) }
    }

    pub fn free_state(&self, state: &mut Handle) -> Status {
        // SAFETY: a live instance; the FMU checks the state.
        unsafe { (self.api.shared().free_state)(self.c, state) }
    }

    /// `SerializedFMUstateSize` of `state`.
    pub fn serialized_size(&self, state: Handle) -> (Status, usize) {
        let mut size = 0usize;
        // SAFETY: a live instance and a place for the size; the FMU checks the state.
        let status = unsafe { (self.api.shared().serialized_size)(self.c, state, &mut size) };
        (status, size)
    }

    /// `SerializedFMUstateSize` and `SerializeFMUstate` of `state`.
    pub fn serialize(&self, state: Handle) -> (Status, Vec<u8>) {
        let (status, size) = self.serialized_size(state);
        if status != fmi2OK {
            return (status, Vec::new());
        }
        let mut bytes = vec![0u8; size];
        let status = self.serialize_into(state, &mut bytes);
        (status, bytes)
    }

    /// `SerializeFMUstate` of `state` into `bytes`, whose length is the size
    /// announced.
    pub fn serialize_into(&self, state: Handle, bytes: &mut [u8]) -> Status {
        self.api.serialize_into(self.c, state, bytes)
    }

    /// `DeSerializeFMUstate` of `bytes` into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (Status, Handle) {
        let mut state = null_mut();
        let status = self.deserialize_into(bytes, &mut state);
        (status, state)
    }

    /// `DeSerializeFMUstate` of `bytes` into the slot `state`.
    pub fn deserialize_into(&self, bytes: &[u8], state: &mut Handle) -> Status {
        self.api.deserialize_into(self.c, bytes, state)
    }

    pub fn enter_event_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.api.shared().enter_event_mode)(self.c) }
    }

    pub fn enter_continuous_time_mode(&self) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.api.shared().enter_continuous_time_mode)(self.c) }
    }

    pub fn set_time(&self, time: f64) -> Status {
        // SAFETY: a live instance.
        unsafe { (self.api.shared().set_time)(self.c, time) }
    }

    pub fn set_continuous_states(&self, x: &[f64]) -> Status {
        // SAFETY: an array of `x.len()` elements.
        unsafe { (self.api.shared().set_continuous_states)(self.c, x.as_ptr(), x.len()) }
    }

    /// `GetContinuousStates` into `n` elements.
    pub fn get_continuous_states(&self, n: usize) -> (Status, Vec<f64>) {
        self.get_reals_into(self.api.shared().get_continuous_states, n)
    }

    /// `GetDerivatives` (FMI 3.0: `GetContinuousStateDerivatives`) into `n`
    /// elements.
    pub fn get_derivatives(&self, n: usize) -> (Status, Vec<f64>) {
        self.get_reals_into(self.api.shared().get_derivatives, n)
    }

    /// `GetEventIndicators` into `n` elements.
    pub fn get_event_indicators(&self, n: usize) -> (Status, Vec<f64>) {
        self.get_reals_into(self.api.shared().get_event_indicators, n)
    }

    /// `GetNominalsOfContinuousStates` into `n` elements.
    pub fn get_nominals_of_continuous_states(&self, n: usize) -> (Status, Vec<f64>) {
        self.get_reals_into(self.api.shared().get_nominals_of_continuous_states, n)
    }

    /// `getter`, one of the functions above, into `n` elements that are NaN
    /// until it writes them.
    fn get_reals_into(&self, getter: RealsGetter, n: usize) -> (Status, Vec<f64>) {
        let mut values = vec![f64::NAN; n];
        // SAFETY: an array of `n` elements.
        let status = unsafe { getter(self.c, values.as_mut_ptr(), n) };
        (status, values)
    }
}

impl<V: Version> Drop for Instance<V> {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { (self.api.shared().free_instance)(self.c) };
    }
}

/// The calls the scenario and the fuzz targets make with buffers and slots
/// of their own.
impl Instance {
    /// `fmi2GetDirectionalDerivative` of `unknowns` along the seed `seed` of
    /// `knowns`, into `derivatives`.
    pub fn get_directional_derivative(
        &self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        seed: &[f64],
        derivatives: &mut [f64],
    ) -> fmi2Status {
        assert_eq!(knowns.len(), seed.len(), "a seed per known");
        assert_eq!(unknowns.len(), derivatives.len(), "a place per unknown");
        // SAFETY: two arrays of `unknowns.len()` and two of `knowns.len()` elements.
        unsafe {
            (self.api.fmi2GetDirectionalDerivative)(
                self.c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                seed.as_ptr(),
                derivatives.as_mut_ptr(),
            )
        }
    }

    /// `fmi2DoStep` with `noSetFMUStatePriorToCurrentPoint` of the caller's choice.
    pub fn do_step_with(&self, t: f64, h: f64, no_set_prior: bool) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2DoStep)(self.c, t, h, no_set_prior.into()) }
    }

    /// The time `fmi2GetRealStatus(fmi2LastSuccessfulTime)` gives, if it gives one.
    pub fn last_successful_time(&self) -> (fmi2Status, f64) {
        let mut t = f64::NAN;
        // SAFETY: a live instance and a place for the time.
        let status =
            unsafe { (self.api.fmi2GetRealStatus)(self.c, fmi2LastSuccessfulTime, &mut t) };
        (status, t)
    }
}
