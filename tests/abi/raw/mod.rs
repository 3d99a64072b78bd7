//! A raw-ABI harness: the packaged `SingleTrack.fmu`'s binary loaded with
//! `libloading` and driven through its exported symbols, the way a C importer
//! calls it, with C types declared here from the FMI 2.0 headers and value
//! references read from the archive's own `modelDescription.xml`. Nothing
//! here uses the FMU crate's Rust types, so what these tests see is what any
//! importer sees.
//!
//! The FMU is taken from `$SINGLETRACK_FMU`, or else from
//! `target/fmu/SingleTrack.fmu`, which `cargo xtask fmu` builds. Its binary is
//! unpacked into Cargo's temporary directory for integration tests.

// Each test binary compiles this module and uses a different part of it.
#![allow(
    dead_code,
    non_camel_case_types,
    non_snake_case,
    non_upper_case_globals
)]

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock, PoisonError};

pub mod state_machine;

// --- The FMI 2.0 C types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) ----------

pub type fmi2Component = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = u32;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2String = *const c_char;
pub type fmi2Byte = c_char;
pub type fmi2Status = c_int;

pub const fmi2OK: fmi2Status = 0;
pub const fmi2Warning: fmi2Status = 1;
pub const fmi2Discard: fmi2Status = 2;
pub const fmi2Error: fmi2Status = 3;
pub const fmi2Fatal: fmi2Status = 4;
pub const fmi2Pending: fmi2Status = 5;

/// Every value an `fmi2Status` may take.
pub const STATUSES: [fmi2Status; 6] = [
    fmi2OK,
    fmi2Warning,
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2Pending,
];

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

/// `fmi2Type`.
pub const fmi2ModelExchange: c_int = 0;
pub const fmi2CoSimulation: c_int = 1;

/// `fmi2EventInfo`, which `fmi2NewDiscreteStates` fills in.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

/// `fmi2StatusKind`.
pub const fmi2DoStepStatus: c_int = 0;
pub const fmi2PendingStatus: c_int = 1;
pub const fmi2LastSuccessfulTime: c_int = 2;
pub const fmi2Terminated: c_int = 3;

/// The logger's real signature is variadic: `(env, instanceName, status,
/// category, message, ...)`. See [`callbacks`] for how it is called here.
pub type fmi2CallbackLogger =
    unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

#[repr(C)]
pub struct fmi2CallbackFunctions {
    pub logger: Option<fmi2CallbackLogger>,
    pub allocateMemory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub freeMemory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub stepFinished: Option<unsafe extern "C" fn(*mut c_void, fmi2Status)>,
    pub componentEnvironment: *mut c_void,
}

// --- The exported functions ------------------------------------------------------

macro_rules! api {
    ($($name:ident: fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// Every FMI 2.0 function of both interfaces, resolved from the binary.
        pub struct Api {
            $(pub $name: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
            _library: libloading::Library,
        }

        /// The names of the functions of [`Api`], as exported.
        pub const FUNCTIONS: &[&str] = &[$(stringify!($name)),*];

        impl Api {
            fn load(path: &Path) -> Api {
                // SAFETY: loading the FMU runs no initialisers beyond Rust's
                // own; each symbol is declared with the signature of the
                // FMI 2.0 headers, which the FMU implements.
                unsafe {
                    let library = libloading::Library::new(path)
                        .unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()));
                    Api {
                        $($name: *library
                            .get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                                concat!(stringify!($name), "\0").as_bytes(),
                            )
                            .unwrap_or_else(|e| panic!("{} is not exported: {e}", stringify!($name))),)*
                        _library: library,
                    }
                }
            }
        }
    };
}

api! {
    fmi2GetTypesPlatform: fn() -> *const c_char;
    fmi2GetVersion: fn() -> *const c_char;
    fmi2SetDebugLogging: fn(fmi2Component, fmi2Boolean, usize, *const fmi2String) -> fmi2Status;
    fmi2Instantiate: fn(fmi2String, c_int, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> fmi2Component;
    fmi2FreeInstance: fn(fmi2Component);
    fmi2SetupExperiment: fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status;
    fmi2EnterInitializationMode: fn(fmi2Component) -> fmi2Status;
    fmi2ExitInitializationMode: fn(fmi2Component) -> fmi2Status;
    fmi2Terminate: fn(fmi2Component) -> fmi2Status;
    fmi2Reset: fn(fmi2Component) -> fmi2Status;
    fmi2GetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status;
    fmi2GetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status;
    fmi2GetBoolean: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status;
    fmi2GetString: fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2String) -> fmi2Status;
    fmi2SetReal: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status;
    fmi2SetInteger: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status;
    fmi2SetBoolean: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status;
    fmi2SetString: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2String) -> fmi2Status;
    fmi2GetFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SetFMUstate: fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
    fmi2FreeFMUstate: fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
    fmi2SerializedFMUstateSize: fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
    fmi2SerializeFMUstate: fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
    fmi2DeSerializeFMUstate: fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
    fmi2GetDirectionalDerivative: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2ValueReference, usize, *const fmi2Real, *mut fmi2Real) -> fmi2Status;
    fmi2SetRealInputDerivatives: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *const fmi2Real) -> fmi2Status;
    fmi2GetRealOutputDerivatives: fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer, *mut fmi2Real) -> fmi2Status;
    fmi2DoStep: fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status;
    fmi2CancelStep: fn(fmi2Component) -> fmi2Status;
    fmi2GetStatus: fn(fmi2Component, c_int, *mut fmi2Status) -> fmi2Status;
    fmi2GetRealStatus: fn(fmi2Component, c_int, *mut fmi2Real) -> fmi2Status;
    fmi2GetIntegerStatus: fn(fmi2Component, c_int, *mut fmi2Integer) -> fmi2Status;
    fmi2GetBooleanStatus: fn(fmi2Component, c_int, *mut fmi2Boolean) -> fmi2Status;
    fmi2GetStringStatus: fn(fmi2Component, c_int, *mut fmi2String) -> fmi2Status;
    fmi2EnterEventMode: fn(fmi2Component) -> fmi2Status;
    fmi2NewDiscreteStates: fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status;
    fmi2EnterContinuousTimeMode: fn(fmi2Component) -> fmi2Status;
    fmi2CompletedIntegratorStep: fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status;
    fmi2SetTime: fn(fmi2Component, fmi2Real) -> fmi2Status;
    fmi2SetContinuousStates: fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status;
    fmi2GetDerivatives: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    fmi2GetEventIndicators: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    fmi2GetContinuousStates: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
    fmi2GetNominalsOfContinuousStates: fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;
}

/// The functions `fmi2Functions.h` declares for Co-Simulation only.
pub const CO_SIMULATION_FUNCTIONS: [&str; 9] = [
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The functions `fmi2Functions.h` declares for Model Exchange only.
pub const MODEL_EXCHANGE_FUNCTIONS: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

// --- The packaged FMU ----------------------------------------------------------

/// Where the packaged FMU is: `$SINGLETRACK_FMU`, else `target/fmu/SingleTrack.fmu`.
pub fn fmu_path() -> PathBuf {
    match std::env::var_os("SINGLETRACK_FMU") {
        Some(path) => PathBuf::from(path),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu/SingleTrack.fmu"),
    }
}

/// One file of the packaged FMU.
pub fn archive_file(name: &str) -> Vec<u8> {
    let path = fmu_path();
    let file = std::fs::File::open(&path).unwrap_or_else(|e| {
        panic!(
            "no FMU at {}: {e}; run `cargo xtask fmu` first (or set SINGLETRACK_FMU)",
            path.display()
        )
    });
    let mut archive = zip::ZipArchive::new(file).expect("the FMU is a zip archive");
    let mut entry = archive
        .by_name(name)
        .unwrap_or_else(|e| panic!("{name} is not in {}: {e}", path.display()));
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).expect("readable");
    bytes
}

/// The FMU's binary, loaded once per test process.
pub fn api() -> &'static Api {
    static API: OnceLock<Api> = OnceLock::new();
    API.get_or_init(|| {
        let binary = archive_file("binaries/linux64/SingleTrack.so");
        let directory = Path::new(env!("CARGO_TARGET_TMPDIR")).join("raw-abi");
        std::fs::create_dir_all(&directory).expect("a temporary directory");
        // One file per test binary and process: test binaries may run at once.
        let path = directory.join(format!(
            "SingleTrack-{}-{}.so",
            env!("CARGO_CRATE_NAME"),
            std::process::id()
        ));
        std::fs::write(&path, binary).expect("the binary unpacked");
        let api = Api::load(&path);
        // The loaded library stays mapped; the file is no longer needed.
        let _ = std::fs::remove_file(&path);
        api
    })
}

// --- The model description ---------------------------------------------------------

/// One `ScalarVariable` of the archive's model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: String,
    pub variability: String,
    /// `Real`, `Integer`, `Boolean` or `String`.
    pub kind: String,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub nominal: Option<f64>,
    /// For a state derivative: the index (from 1) of the state it is the derivative of.
    pub derivative: Option<usize>,
}

/// What the archive's `modelDescription.xml` says, as the numbers and
/// names these tests look up.
pub struct ModelDescription {
    /// The whole description, as the workspace's reader gives it.
    pub read: model_description::ModelDescription,
    pub guid: String,
    pub variables: Vec<Variable>,
    pub number_of_event_indicators: usize,
    /// `ModelStructure/Derivatives`: the indices (from 1) of the state
    /// derivatives, in the order of the continuous state vector.
    pub derivatives: Vec<usize>,
}

impl ModelDescription {
    pub fn variable(&self, name: &str) -> &Variable {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("the model description has no variable {name:?}"))
    }

    /// The variable with this index (from 1), as `ModelStructure` counts.
    pub fn by_index(&self, index: usize) -> &Variable {
        &self.variables[index - 1]
    }

    /// The state derivatives, in the order of the continuous state vector.
    pub fn state_derivatives(&self) -> Vec<&Variable> {
        self.derivatives.iter().map(|&i| self.by_index(i)).collect()
    }

    /// The continuous states, in the order of the state vector of
    /// `fmi2GetContinuousStates`: each derivative's `derivative` attribute.
    pub fn continuous_states(&self) -> Vec<&Variable> {
        self.state_derivatives()
            .into_iter()
            .map(|d| self.by_index(d.derivative.expect("a state derivative names its state")))
            .collect()
    }

    /// The variables with this causality, in the order of the description.
    pub fn with_causality<'a>(&'a self, causality: &'a str) -> impl Iterator<Item = &'a Variable> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }
}

/// The model description of the packaged FMU, read once.
pub fn model() -> &'static ModelDescription {
    static MODEL: OnceLock<ModelDescription> = OnceLock::new();
    MODEL.get_or_init(|| {
        let xml = String::from_utf8(archive_file("modelDescription.xml")).expect("UTF-8");
        parse_model_description(&xml)
    })
}

/// The value reference of the variable called `name`.
pub fn vr(name: &str) -> u32 {
    model().variable(name).value_reference
}

/// Reads the archive's description with the workspace's reader, the one
/// the build script generates the FMU's tables with.
fn parse_model_description(xml: &str) -> ModelDescription {
    let read = model_description::ModelDescription::parse(xml)
        .unwrap_or_else(|error| panic!("the archive's modelDescription.xml: {error}"));
    let variables = read
        .variables
        .iter()
        .map(|variable| {
            let attributes = read.effective_attributes(variable);
            Variable {
                name: variable.name.clone(),
                value_reference: variable.value_reference,
                causality: variable.causality.clone(),
                variability: variable.variability.clone(),
                kind: variable.kind.clone(),
                start: variable.start_number(),
                min: attributes.min_number(),
                max: attributes.max_number(),
                nominal: attributes.nominal_number(),
                derivative: variable.derivative,
            }
        })
        .collect();
    ModelDescription {
        guid: read.guid.clone(),
        variables,
        number_of_event_indicators: read.number_of_event_indicators,
        derivatives: read
            .derivatives
            .iter()
            .map(|unknown| unknown.index)
            .collect(),
        read,
    }
}

// --- The log -------------------------------------------------------------------

/// One message the FMU logged: status, category and the formatted text.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub status: fmi2Status,
    pub category: String,
    pub text: String,
}

/// What one instance logged.
#[derive(Debug, Default)]
pub struct Log(Mutex<Vec<Message>>);

impl Log {
    pub fn messages(&self) -> Vec<Message> {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    pub fn clear(&self) {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clear();
    }

    /// The messages with status `fmi2Error`.
    pub fn errors(&self) -> Vec<String> {
        self.with_status(fmi2Error)
    }

    /// The messages with status `fmi2Warning`.
    pub fn warnings(&self) -> Vec<String> {
        self.with_status(fmi2Warning)
    }

    fn with_status(&self, status: fmi2Status) -> Vec<String> {
        self.messages()
            .into_iter()
            .filter(|m| m.status == status)
            .map(|m| m.text)
            .collect()
    }
}

/// A text of the FMU: a C string, or `None` for null.
pub fn text(s: *const c_char) -> Option<String> {
    // SAFETY: the FMU passes null or a NUL-terminated string valid for the call.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

/// The logger as the FMU sees it. The FMU always logs with the format `"%s"`
/// and the message as its one variadic argument, so the formatted text is that
/// argument; anything else is recorded as a format violation.
unsafe extern "C" fn record(
    environment: *mut c_void,
    _instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: the environment is the `Log` of the instance (see `callbacks`),
    // which outlives it.
    let log = unsafe { &*environment.cast::<Log>() };
    let formatted = if text(format).as_deref() == Some("%s") {
        text(message).unwrap_or_default()
    } else {
        format!("FORMAT VIOLATION: the format was {:?}", text(format))
    };
    log.0
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push(Message {
            status,
            category: text(category).unwrap_or_default(),
            text: formatted,
        });
}

/// Callbacks whose logger records into `log`.
///
/// The logger is variadic in C. Rust cannot define a variadic function on
/// stable, so `record` takes the one argument the FMU passes after the format
/// as a fixed parameter. On the System V x86-64 and AArch64 Linux ABIs, which
/// are the platforms this FMU ships for, a variadic callee reads its first
/// variadic pointer argument from the same register a fixed sixth argument
/// occupies, so the two signatures are interchangeable for this call.
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Fixed = unsafe extern "C" fn(
        *mut c_void,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        fmi2String,
    );
    #[cfg(not(all(
        target_os = "linux",
        any(target_arch = "x86_64", target_arch = "aarch64")
    )))]
    compile_error!("the recording logger relies on the Linux x86-64 or AArch64 calling convention");
    // SAFETY: see above; the FMU passes exactly one string after the format.
    let logger = unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(record) };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::from_ref(log).cast_mut().cast::<c_void>(),
    }
}

// --- An instance -------------------------------------------------------------------

/// One instance of the FMU with a recording logger; freed on drop.
pub struct Instance {
    pub api: &'static Api,
    pub c: fmi2Component,
    pub log: Box<Log>,
}

// SAFETY: the FMU's instances may be used from any thread, one call at a time
// (FMI 2.0, and this FMU keeps no thread-local state); `Instance` is not `Sync`.
unsafe impl Send for Instance {}

impl Instance {
    /// A Co-Simulation instance with the archive's GUID and logging on.
    pub fn new(name: &str) -> Instance {
        Instance::with(name, fmi2CoSimulation, &model().guid, true).expect("fmi2Instantiate")
    }

    /// A Model Exchange instance with the archive's GUID and logging on.
    pub fn new_model_exchange(name: &str) -> Instance {
        Instance::with(name, fmi2ModelExchange, &model().guid, true).expect("fmi2Instantiate")
    }

    /// `fmi2Instantiate` with a type and a GUID of the caller's choice; the
    /// log of the refusal if the FMU returned null.
    pub fn with(
        name: &str,
        fmu_type: c_int,
        guid: &str,
        logging: bool,
    ) -> Result<Instance, Vec<Message>> {
        let api = api();
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let name = CString::new(name).expect("no NUL");
        let guid = CString::new(guid).expect("no NUL");
        let resources = CString::new(format!("file://{}/resources", env!("CARGO_TARGET_TMPDIR")))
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
            Ok(Instance { api, c, log })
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
    fn initialize(self, tolerance: Option<f64>, start: &[(&str, f64)]) -> Instance {
        assert_eq!(self.set_debug_logging(true, &[]), fmi2OK);
        assert_eq!(self.setup_experiment(tolerance, 0.0, None), fmi2OK);
        assert_eq!(self.enter_initialization_mode(), fmi2OK);
        for (name, value) in start {
            let status = self.set_by_name(name, *value);
            assert!(status == fmi2OK, "setting {name} = {value}: {status}");
        }
        assert_eq!(self.exit_initialization_mode(), fmi2OK);
        self
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let pointers: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: a live instance and `pointers.len()` valid strings.
        unsafe {
            (self.api.fmi2SetDebugLogging)(
                self.c,
                if on { fmi2True } else { fmi2False },
                pointers.len(),
                if pointers.is_empty() {
                    null()
                } else {
                    pointers.as_ptr()
                },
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

    pub fn exit_initialization_mode(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2ExitInitializationMode)(self.c) }
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2Terminate)(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2Reset)(self.c) }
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

    /// Sets the variable `name` through the setter of its type.
    pub fn set_by_name(&self, name: &str, value: f64) -> fmi2Status {
        let variable = model().variable(name);
        match variable.kind.as_str() {
            "Real" => self.set_reals(&[variable.value_reference], &[value]),
            "Integer" => self.set_integers(&[variable.value_reference], &[value as i32]),
            other => panic!("{name} is a {other}"),
        }
    }

    /// The Real variable `name`, which must be readable now.
    pub fn real(&self, name: &str) -> f64 {
        let (status, values) = self.get_reals(&[vr(name)]);
        assert_eq!(status, fmi2OK, "fmi2GetReal({name})");
        values[0]
    }

    /// Every Real variable of the description, by value reference.
    pub fn all_reals(&self) -> (fmi2Status, Vec<f64>) {
        let vrs: Vec<u32> = model()
            .variables
            .iter()
            .filter(|v| v.kind == "Real")
            .map(|v| v.value_reference)
            .collect();
        self.get_reals(&vrs)
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_state(&self) -> (fmi2Status, fmi2FMUstate) {
        let mut state = null_mut();
        // SAFETY: a live instance and a place for the state.
        let status = unsafe { (self.api.fmi2GetFMUstate)(self.c, &mut state) };
        (status, state)
    }

    pub fn set_state(&self, state: fmi2FMUstate) -> fmi2Status {
        // SAFETY: a live instance; the FMU checks the state.
        unsafe { (self.api.fmi2SetFMUstate)(self.c, state) }
    }

    pub fn free_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: a live instance; the FMU checks the state.
        unsafe { (self.api.fmi2FreeFMUstate)(self.c, state) }
    }

    /// `fmi2SerializedFMUstateSize` and `fmi2SerializeFMUstate` of `state`.
    pub fn serialize(&self, state: fmi2FMUstate) -> (fmi2Status, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: a live instance and a place for the size.
        let status = unsafe { (self.api.fmi2SerializedFMUstateSize)(self.c, state, &mut size) };
        if status != fmi2OK {
            return (status, Vec::new());
        }
        let mut bytes = vec![0u8; size];
        // SAFETY: a buffer of `size` bytes.
        let status = unsafe {
            (self.api.fmi2SerializeFMUstate)(self.c, state, bytes.as_mut_ptr().cast(), size)
        };
        (status, bytes)
    }

    /// `fmi2DeSerializeFMUstate` of `bytes` into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut state = null_mut();
        // SAFETY: `bytes.len()` readable bytes and a place for the state.
        let status = unsafe {
            (self.api.fmi2DeSerializeFMUstate)(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state,
            )
        };
        (status, state)
    }
}

/// The number of continuous states, `nx`, of the model description.
pub fn nx() -> usize {
    model().derivatives.len()
}

/// The number of event indicators, `ni`, of the model description.
pub fn ni() -> usize {
    model().number_of_event_indicators
}

/// The Model Exchange functions, each called with arrays of the lengths given.
impl Instance {
    pub fn enter_event_mode(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2EnterEventMode)(self.c) }
    }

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

    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2EnterContinuousTimeMode)(self.c) }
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

    pub fn set_time(&self, time: f64) -> fmi2Status {
        // SAFETY: a live instance.
        unsafe { (self.api.fmi2SetTime)(self.c, time) }
    }

    pub fn set_continuous_states(&self, x: &[f64]) -> fmi2Status {
        // SAFETY: an array of `x.len()` elements.
        unsafe { (self.api.fmi2SetContinuousStates)(self.c, x.as_ptr(), x.len()) }
    }

    /// `fmi2GetContinuousStates` into `n` elements.
    pub fn get_continuous_states(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.get_reals_into(self.api.fmi2GetContinuousStates, n)
    }

    /// `fmi2GetDerivatives` into `n` elements.
    pub fn get_derivatives(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.get_reals_into(self.api.fmi2GetDerivatives, n)
    }

    /// `fmi2GetEventIndicators` into `n` elements.
    pub fn get_event_indicators(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.get_reals_into(self.api.fmi2GetEventIndicators, n)
    }

    /// `fmi2GetNominalsOfContinuousStates` into `n` elements.
    pub fn get_nominals_of_continuous_states(&self, n: usize) -> (fmi2Status, Vec<f64>) {
        self.get_reals_into(self.api.fmi2GetNominalsOfContinuousStates, n)
    }

    /// `getter`, one of the functions above, into `n` elements that are NaN
    /// until it writes them.
    fn get_reals_into(&self, getter: RealsGetter, n: usize) -> (fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; n];
        // SAFETY: an array of `n` elements.
        let status = unsafe { getter(self.c, values.as_mut_ptr(), n) };
        (status, values)
    }
}

/// The Model Exchange functions that fill an array of Reals of a given length.
type RealsGetter = unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { (self.api.fmi2FreeInstance)(self.c) };
    }
}
