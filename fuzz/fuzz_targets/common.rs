//! What both fuzz targets share: an instance of the FMU, called through its
//! exported `extern "C"` functions in-process, with a logger that records
//! every message, and the invariants every call must keep.

use std::ffi::{CStr, c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock};

use singletrack::fmi2::exports::*;
use singletrack::fmi2::types::*;
use singletrack::interface::{GUID, Kind, VARIABLES};

use fmi2Status::{fmi2Error, fmi2OK};

/// Messages one instance logged: (status, text).
pub type Log = Mutex<Vec<(c_int, String)>>;

fn text(s: *const c_char) -> String {
    if s.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings that live during the call.
    unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
}

/// Records a message. The FMU calls the logger with the format `"%s"` and one
/// string argument; on the platforms below, variadic and fixed arguments of
/// pointer type are passed the same way, so the one argument can be read as a
/// fixed parameter, as a C logger's `va_arg` reads it.
extern "C" fn record(
    environment: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: c_int,
    _category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: the environment is the `Log` given to fmi2Instantiate, which
    // outlives the instance.
    let log = unsafe { &*environment.cast::<Log>() };
    assert_eq!(
        text(format),
        "%s",
        "a message must be the argument of \"%s\""
    );
    log.lock().unwrap().push((status, text(message)));
}

#[cfg(not(all(
    target_os = "linux",
    any(target_arch = "x86_64", target_arch = "aarch64")
)))]
compile_error!("the recording logger relies on the Linux x86-64/AArch64 calling convention");

/// Callbacks whose logger records into `log`.
pub fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Fixed = extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        c_int,
        fmi2String,
        fmi2String,
        fmi2String,
    );
    // SAFETY: see `record`: with one string argument after the format, the
    // variadic and the fixed signature pass their arguments identically here.
    let logger = unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(record) };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::from_ref(log).cast_mut().cast::<c_void>(),
    }
}

/// The value references of every Real variable.
pub fn real_vrs() -> &'static [u32] {
    static VRS: OnceLock<Vec<u32>> = OnceLock::new();
    VRS.get_or_init(|| {
        VARIABLES
            .iter()
            .filter(|v| v.kind == Kind::Real)
            .map(|v| v.value_reference)
            .collect()
    })
}

/// Panics unless `status` is one of the six values of `fmi2Status`. In
/// process the status is a Rust enum, so this holds by its type; the check
/// says what an importer relies on.
pub fn assert_valid(status: fmi2Status) {
    assert!((0..=5).contains(&(status as c_int)), "{status:?}");
}

/// One instance with a recording logger; freed on drop.
pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
}

impl Fmu {
    /// A Co-Simulation instance of this FMU's GUID.
    pub fn instantiate(logging_on: bool) -> Fmu {
        Fmu::instantiate_as(fmi2CoSimulation, logging_on)
    }

    /// An instance of this FMU's GUID for `fmu_type`, `fmi2ModelExchange` or
    /// `fmi2CoSimulation`.
    pub fn instantiate_as(fmu_type: fmi2Type, logging_on: bool) -> Fmu {
        let log = Box::new(Log::default());
        let functions = callbacks(&log);
        let guid = std::ffi::CString::new(GUID).unwrap();
        // SAFETY: valid strings and callbacks; `log` outlives the instance.
        let c = unsafe {
            fmi2Instantiate(
                c"fuzz".as_ptr(),
                fmu_type,
                guid.as_ptr(),
                null(),
                &functions,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate: {:?}", log.lock().unwrap());
        Fmu { c, log }
    }

    /// Instantiated and initialised with the default experiment, at t = 0.
    pub fn initialized() -> Fmu {
        let fmu = Fmu::instantiate(false);
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(
                fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                fmi2OK
            );
            assert_eq!(fmi2EnterInitializationMode(fmu.c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(fmu.c), fmi2OK);
        }
        fmu
    }

    pub fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }

    /// Panics unless `status` is valid and, if it is `fmi2Error`, a message
    /// with status `fmi2Error` was logged since the log was last cleared.
    pub fn check(&self, call: &dyn std::fmt::Debug, status: fmi2Status) {
        assert_valid(status);
        if status == fmi2Error {
            let log = self.log.lock().unwrap();
            assert!(
                log.iter().any(|(s, _)| *s == fmi2Error as c_int),
                "{call:?} returned fmi2Error without an fmi2Error message; log {log:?}"
            );
        }
    }

    /// `fmi2GetReal` of every Real; panics if it returns `fmi2OK` with a non-finite value.
    pub fn assert_reals_finite_if_ok(&self) -> fmi2Status {
        let vrs = real_vrs();
        let mut values = vec![f64::NAN; vrs.len()];
        self.clear_log();
        // SAFETY: arrays of `vrs.len()` elements.
        let status = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.check(&"fmi2GetReal of every Real", status);
        if status == fmi2OK {
            for (vr, value) in vrs.iter().zip(&values) {
                let name = VARIABLES
                    .iter()
                    .find(|v| v.value_reference == *vr)
                    .unwrap()
                    .name;
                assert!(
                    value.is_finite(),
                    "fmi2GetReal gave {name} = {value} with fmi2OK"
                );
            }
        }
        status
    }

    /// The FMU's time, if `fmi2GetRealStatus(fmi2LastSuccessfulTime)` tells it.
    pub fn time(&self) -> Option<f64> {
        let mut t = f64::NAN;
        // SAFETY: a live instance and a place for the time.
        let status = unsafe { fmi2GetRealStatus(self.c, fmi2LastSuccessfulTime, &mut t) };
        assert_valid(status);
        (status == fmi2OK).then(|| {
            assert!(t.is_finite(), "fmi2LastSuccessfulTime = {t}");
            t
        })
    }

    /// A new FMU state of this instance, serialized.
    pub fn serialized_state(&self) -> Vec<u8> {
        let mut state = null_mut();
        let mut size = 0;
        // SAFETY: a live instance, places for the state and the size, a
        // buffer of the size the FMU gives.
        unsafe {
            assert_eq!(fmi2GetFMUstate(self.c, &mut state), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(self.c, state, &mut size), fmi2OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(
                fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr().cast(), size),
                fmi2OK
            );
            assert_eq!(fmi2FreeFMUstate(self.c, &mut state), fmi2OK);
            bytes
        }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once.
        unsafe { fmi2FreeInstance(self.c) };
    }
}
