//! The checks of FMI 3.0's instantiation functions, which no FMU's model
//! takes part in: the instance name and instantiation token, and what the
//! function's own arguments ask for. The FMU gives the function that makes
//! its instance from what passed.

use std::panic::{AssertUnwindSafe, catch_unwind};

use super::logger::{Callback, Logger};
use super::types::{
    fmi3Boolean, fmi3Instance, fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3String,
};
use crate::hosted::Hosted;
use crate::logging::Environment;
use crate::pointers::text;
use crate::{InterfaceKind, Log, Refusal};

/// Which instantiation function was called, and whether its own arguments
/// already ask for what the FMU does not provide.
#[derive(Clone, Copy, Debug)]
pub struct Request {
    /// The function's name, for messages.
    pub function: &'static str,
    /// The interface it instantiates.
    pub interface: InterfaceKind,
    /// Why the arguments cannot be met, if they cannot.
    pub refusal: Option<&'static str>,
}

/// Why `fmi3InstantiateCoSimulation`'s arguments cannot be met by an FMU
/// whose Co-Simulation has no event mode and no intermediate update, if
/// they cannot.
pub fn co_simulation_refusal(
    event_mode_used: fmi3Boolean,
    n_required_intermediate_variables: usize,
) -> Option<&'static str> {
    if super::boolean(event_mode_used) {
        Some(
            "eventModeUsed = true, but this FMU's Co-Simulation has no event mode \
             (hasEventMode=\"false\"): its mode switches are handled inside fmi3DoStep; \
             instantiate with eventModeUsed = false",
        )
    } else if n_required_intermediate_variables > 0 {
        Some(
            "intermediate variables were required, but this FMU provides no intermediate \
             update (providesIntermediateUpdate=\"false\"); pass none",
        )
    } else {
        None
    }
}

/// The instance of the request's interface that `make` makes of the
/// arguments (the interface, the instantiation token and the importer's
/// logger; a refusal gives the logger back), adopted among the live
/// instances, or null after a logged message when they describe none (a
/// null name or token, an empty name, the request's refusal, or what `make`
/// refuses). A panic becomes null.
///
/// # Safety
/// The strings are null or NUL-terminated.
pub unsafe fn instantiate<I: Hosted<Callback = Callback>>(
    Request {
        function,
        interface,
        refusal,
    }: Request,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    logging_on: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    make: impl FnOnce(InterfaceKind, &str, Logger) -> Result<I, (Logger, Refusal)>,
) -> fmi3Instance {
    let instantiate = || {
        let logger = Logger::new(
            log_message.map(Callback),
            Environment(environment),
            super::boolean(logging_on),
        );
        // SAFETY: the strings are null or NUL-terminated, as this function's contract says.
        let (name, token) = unsafe { (text(instance_name), text(instantiation_token)) };
        let (Some(name), Some(token)) = (name, token) else {
            logger.error(&format!(
                "{function}: instanceName and instantiationToken must not be null"
            ));
            return std::ptr::null_mut();
        };
        if name.is_empty() {
            logger.error(&format!("{function}: instanceName must not be empty"));
            return std::ptr::null_mut();
        }
        if let Some(refusal) = refusal {
            logger.error(&format!("{function}: {refusal}"));
            return std::ptr::null_mut();
        }
        match make(interface, &token, logger) {
            Ok(instance) => crate::adopt(instance),
            Err((logger, refusal)) => {
                logger.error(&format!("{function}: {refusal}"));
                std::ptr::null_mut()
            }
        }
    };
    // Nothing is left half made after a panic: the instance is adopted last.
    catch_unwind(AssertUnwindSafe(instantiate)).unwrap_or(std::ptr::null_mut())
}
