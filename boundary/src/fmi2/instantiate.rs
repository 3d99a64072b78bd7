//! `fmi2Instantiate`'s checks, which no FMU's model takes part in: the
//! callbacks, the instance name and GUID, and the interface asked for. The
//! FMU gives the function that makes its instance from what passed.

use std::panic::{AssertUnwindSafe, catch_unwind};

use super::logger::{Callback, Logger};
use super::types::{
    fmi2Boolean, fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2ModelExchange,
    fmi2String, fmi2Type,
};
use crate::hosted::Hosted;
use crate::logging::Environment;
use crate::pointers::text;
use crate::{InterfaceKind, Log, Refusal};

/// `fmi2Instantiate`: the instance that `make` makes of the arguments (the
/// interface, the GUID and the importer's logger; a refusal gives the logger
/// back),
/// adopted among the live instances, or null after a logged message when the
/// arguments describe none (a null or misaligned `functions`, a null name or
/// GUID, an empty name, an `fmuType` that is no FMI 2.0 interface, or what
/// `make` refuses). A panic becomes null.
///
/// # Safety
/// The strings are null or NUL-terminated; a non-null aligned `functions`
/// points to the importer's callback functions.
pub unsafe fn instantiate<I: Hosted<Callback = Callback>>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    functions: *const fmi2CallbackFunctions,
    logging_on: fmi2Boolean,
    make: impl FnOnce(InterfaceKind, &str, Logger) -> Result<I, (Logger, Refusal)>,
) -> fmi2Component {
    let instantiate = || {
        if functions.is_null() || !functions.is_aligned() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null and aligned; the importer passes its callback functions.
        let functions = unsafe { *functions };
        // SAFETY: the strings are null or NUL-terminated.
        let (name, guid) = unsafe { (text(instance_name), text(fmu_guid)) };
        let callback = functions
            .logger
            .map(|function| Callback::new(function, name.as_deref().unwrap_or("")));
        let logger = Logger::new(
            callback,
            Environment(functions.componentEnvironment),
            super::boolean(logging_on),
        );
        let (Some(name), Some(guid)) = (name, guid) else {
            logger.error("fmi2Instantiate: instanceName and fmuGUID must not be null");
            return std::ptr::null_mut();
        };
        if name.is_empty() {
            logger.error("fmi2Instantiate: instanceName must not be empty");
            return std::ptr::null_mut();
        }
        let interface = match fmu_type {
            t if t == fmi2ModelExchange => InterfaceKind::ModelExchange,
            t if t == fmi2CoSimulation => InterfaceKind::CoSimulation,
            other => {
                logger.error(&format!(
                    "fmi2Instantiate: fmuType = {other} is no FMI 2.0 interface; use fmi2ModelExchange ({fmi2ModelExchange}) or fmi2CoSimulation ({fmi2CoSimulation})"
                ));
                return std::ptr::null_mut();
            }
        };
        match make(interface, &guid, logger) {
            Ok(instance) => crate::adopt(instance),
            Err((logger, refusal)) => {
                logger.error(&format!("fmi2Instantiate: {refusal}"));
                std::ptr::null_mut()
            }
        }
    };
    // Nothing is left half made after a panic: the instance is adopted last.
    catch_unwind(AssertUnwindSafe(instantiate)).unwrap_or(std::ptr::null_mut())
}
