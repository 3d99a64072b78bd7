//! The recording logger: every message an instance logs, with its status,
//! category and text, for the tests to check what a refusal said. One [`Log`]
//! serves both versions: FMI 2.0's variadic logger ([`callbacks`]) and FMI
//! 3.0's `fmi3LogMessageCallback` ([`fmi3_logger`], with [`environment`]);
//! the statuses of both versions agree from OK (0) to Fatal (4).

use std::ffi::{CStr, c_char, c_void};
use std::sync::{Mutex, PoisonError};

use crate::fmi2::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2Error, fmi2Status, fmi2String, fmi2Warning,
};
use crate::fmi3::{fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status, fmi3String};

/// What the text of a message starts with when the FMU logged with a format
/// other than `"%s"` (docs/fmu.md: it never does); the variadic arguments of
/// another format are unknown, so they are not read.
pub const FORMAT_VIOLATION: &str = "FORMAT VIOLATION";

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

    /// How many messages were logged.
    pub fn len(&self) -> usize {
        self.0.lock().unwrap_or_else(PoisonError::into_inner).len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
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

    /// Whether a message with status `fmi2Error` was logged.
    pub fn has_error(&self) -> bool {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .iter()
            .any(|m| m.status == fmi2Error)
    }

    /// The messages logged with a format other than `"%s"`.
    pub fn format_violations(&self) -> Vec<Message> {
        self.messages()
            .into_iter()
            .filter(|m| m.text.starts_with(FORMAT_VIOLATION))
            .collect()
    }

    /// Records one message.
    fn push(&self, status: fmi2Status, category: *const c_char, text: String) {
        let category = self::text(category).unwrap_or_default();
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(Message {
                status,
                category,
                text,
            });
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
/// argument; anything else is recorded as a format violation. Every string is
/// read to its end, so that valgrind checks every byte of it.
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
        format!("{FORMAT_VIOLATION}: the format was {:?}", text(format))
    };
    log.push(status, category, formatted);
}

/// FMI 3.0's logger: the message is the text itself. Every string is read to
/// its end, so that valgrind checks every byte of it.
unsafe extern "C" fn record_fmi3(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the environment is the `Log` of the instance (see
    // `environment`), which outlives it.
    let log = unsafe { &*environment.cast::<Log>() };
    log.push(status, category, text(message).unwrap_or_default());
}

/// The FMI 3.0 logger that records into the `Log` given as the instance
/// environment ([`environment`]).
pub fn fmi3_logger() -> fmi3LogMessageCallback {
    record_fmi3
}

/// `log` as the instance environment of an FMI 3.0 instance whose logger is
/// [`fmi3_logger`]; `log` must outlive the instance.
pub fn environment(log: &Log) -> fmi3InstanceEnvironment {
    std::ptr::from_ref(log).cast_mut().cast::<c_void>()
}

/// Callbacks whose logger records into `log`, which must outlive the
/// instance they are given to.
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
        componentEnvironment: environment(log),
    }
}
