//! The packaged FMU's binary, unpacked from the archive and loaded, with the
//! signatures of the FMI 2.0 functions xtask calls.
//!
//! `cargo xtask fmu`'s demonstration ([`crate::demo`]), the native peer of
//! `cargo xtask bench` ([`crate::bench`]) and the loop that `cargo xtask
//! memcheck` runs under valgrind ([`crate::memcheck_loop`]) drive
//! the binary from the archive, the file an importer gets, not the one cargo
//! built.

use std::ffi::{CStr, CString, c_char};
use std::fs;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use crate::fmi2_types::*;
use libloading::Library;

use crate::model_description::ModelDescription;
use crate::package::read_entry;

// The FMI 2.0 functions (fmi2FunctionTypes.h) that xtask calls.
pub type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
pub type FreeInstance = unsafe extern "C" fn(fmi2Component);
pub type SetupExperiment =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
/// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`,
/// `fmi2Terminate` and `fmi2Reset`.
pub type Lifecycle = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
pub type GetReal =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut f64) -> fmi2Status;
pub type SetReal =
    unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const f64) -> fmi2Status;
pub type GetInteger = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *mut fmi2Integer,
) -> fmi2Status;
pub type SetInteger = unsafe extern "C" fn(
    fmi2Component,
    *const fmi2ValueReference,
    usize,
    *const fmi2Integer,
) -> fmi2Status;
pub type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;

/// The variable through which the test suites and `cargo xtask memcheck`
/// find the packaged FMU.
pub const FMU_VARIABLE: &str = "SINGLETRACK_FMU";
/// The variable through which the test suites find the packaged FMI 3.0 FMU.
pub const FMU3_VARIABLE: &str = "SINGLETRACK_FMU3";

/// A packaged FMU whose binary is loaded.
pub struct PackagedFmu {
    pub description: ModelDescription,
    pub model_identifier: String,
    library: Library,
}

impl PackagedFmu {
    /// Reads the model description of the FMU at `archive`, unpacks its
    /// `binaries/linux64/<modelIdentifier>.so` into the folder `unpack_to`,
    /// and loads it.
    pub fn load(archive: &Path, unpack_to: &Path) -> Result<Self, String> {
        let xml = read_entry(archive, "modelDescription.xml")?;
        let description = ModelDescription::parse(&String::from_utf8_lossy(&xml))?;
        let model_identifier = description
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone())
            .ok_or("the model description has no <CoSimulation>")?;
        let binary = unpack_to.join(format!("{model_identifier}.so"));
        let bytes = read_entry(archive, &format!("binaries/linux64/{model_identifier}.so"))?;
        replace_file(&binary, &bytes)?;
        // SAFETY: the library is the FMU's own binary, whose initialisers do
        // nothing but set up the Rust runtime.
        let library = unsafe { Library::new(&binary) }
            .map_err(|e| format!("cannot load {}: {e}", binary.display()))?;
        Ok(PackagedFmu {
            description,
            model_identifier,
            library,
        })
    }

    /// The exported function `name`.
    ///
    /// # Safety
    /// `F` is the function's signature in the FMI 2.0 headers (one of the
    /// types above), and the pointer is not called after `self` is dropped.
    pub unsafe fn function<F: Copy>(&self, name: &str) -> Result<F, String> {
        // SAFETY: the caller guarantees the type.
        let symbol = unsafe { self.library.get::<F>(name.as_bytes()) }
            .map_err(|e| format!("{}.so does not export {name}: {e}", self.model_identifier))?;
        Ok(*symbol)
    }

    /// A new Co-Simulation instance called `name`, without a logger and with
    /// logging off; the caller frees it with `fmi2FreeInstance` before `self`
    /// is dropped.
    pub fn instantiate_silently(&self, name: &CStr) -> Result<fmi2Component, String> {
        let guid = self.guid()?;
        let callbacks = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: null_mut(),
        };
        // SAFETY: fmi2Instantiate has this signature in the FMI 2.0 headers;
        // the strings are NUL-terminated and, like the callbacks, live for the
        // call, which copies what it keeps.
        let c = unsafe {
            let instantiate: Instantiate = self.function("fmi2Instantiate")?;
            instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                null::<c_char>(),
                &callbacks,
                fmi2False,
                fmi2False,
            )
        };
        if c.is_null() {
            return Err("fmi2Instantiate returned null".into());
        }
        Ok(c)
    }

    /// The value reference of the variable called `name`.
    pub fn value_reference(&self, name: &str) -> Result<fmi2ValueReference, String> {
        self.description
            .variables
            .iter()
            .find(|variable| variable.name == name)
            .map(|variable| variable.value_reference)
            .ok_or(format!("the model description has no variable {name}"))
    }

    /// The GUID to instantiate the FMU with.
    pub fn guid(&self) -> Result<CString, String> {
        CString::new(self.description.guid.clone())
            .map_err(|_| "the GUID holds a NUL byte".to_string())
    }

    /// The value of the `<DefaultExperiment>` attribute `key`, if it is a number.
    pub fn default_experiment(&self, key: &str) -> Option<f64> {
        self.description
            .default_experiment
            .as_ref()
            .and_then(|attributes| attributes.iter().find(|(k, _)| k == key))
            .and_then(|(_, text)| text.parse::<f64>().ok())
    }

    /// Drops everything but the library, which stays loaded until the process
    /// exits: unloading it would unmap its statics, so that whatever the
    /// FMU's copy of the Rust runtime keeps there would look lost to a leak
    /// checker, and valgrind would forget the FMU's symbols before it prints
    /// where leaked blocks were allocated.
    pub fn keep_loaded_until_exit(self) {
        let PackagedFmu { library, .. } = self;
        let _handle = libloading::os::unix::Library::from(library).into_raw();
    }
}

/// `Ok` if a call that must succeed returned `fmi2OK`; else what returned what.
pub fn check(status: fmi2Status, what: &str) -> Result<(), String> {
    if status == fmi2Status::fmi2OK {
        Ok(())
    } else {
        Err(format!("{what} returned {status:?}"))
    }
}

/// Writes `bytes` next to `path` and renames the file into place, so that a
/// process that still has the previous binary loaded keeps its own copy.
pub fn replace_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let folder = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let mut partial = PathBuf::from(path);
    partial
        .as_mut_os_string()
        .push(format!(".{}.partial", std::process::id()));
    fs::write(&partial, bytes).map_err(|e| format!("{}: {e}", partial.display()))?;
    fs::rename(&partial, path).map_err(|e| {
        let _ = fs::remove_file(&partial);
        format!(
            "could not move {} to {}: {e}",
            partial.display(),
            path.display()
        )
    })
}
