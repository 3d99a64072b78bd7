//! The safety contract of a call on an instance, written once for every
//! face: the instance pointer is looked up among the live instances of the
//! face before it is read, the face's state machine is checked, panics are
//! caught, and the core's [`Success`] or [`Refusal`] becomes a [`Returned`]
//! that the face names in its status type, a refusal logged.

use std::ffi::{c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::hosted::Hosted;
use crate::live_instances;
use crate::logging::{Callback, Level, Logger};
use crate::pointers::texts;
use crate::{InterfaceKind, Log, Outcome, Phase, Refusal, Success};

/// `SetDebugLogging` of either version: `categories` holds `n` C strings,
/// and none means all categories.
///
/// # Safety
/// A non-null `categories` points to `n` pointers, each null or NUL-terminated.
pub unsafe fn set_debug_logging<I: Hosted>(
    instance: &mut I,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Outcome {
    // SAFETY: as this function's contract says.
    let names = unsafe { texts(categories, n, "categories") }?;
    let names: Vec<&str> = names.iter().map(|n| n.as_ref()).collect();
    instance.logger_mut().set_debug_logging(on, &names)?;
    Ok(Success::Ok)
}

/// An exported function on an instance, as its face's state machine knows it.
pub trait MachineCall: Copy {
    /// The exported function's name, for messages.
    fn name(self) -> String;

    /// The interface this function belongs to, `None` for the common ones.
    fn interface(self) -> Option<InterfaceKind>;

    /// Whether the standard allows the call in `phase` of an instance of `interface`.
    fn allows(self, interface: InterfaceKind, phase: Phase) -> bool;

    /// The standard's name of the state of an instance in `phase`.
    fn state_name(phase: Phase) -> &'static str;

    /// The states of `interface` in which the call is allowed, for messages.
    fn allowed_states(self, interface: InterfaceKind) -> String;

    /// Whether an instance of `interface` may make the call in `phase`: the
    /// check of every call, a few instructions once inlined for one
    /// function; [`MachineCall::check`] says why not.
    #[inline]
    fn permits(self, interface: InterfaceKind, phase: Phase) -> bool {
        self.interface().is_none_or(|own| own == interface) && self.allows(interface, phase)
    }

    /// `Ok` if an instance of `interface` may make the call in `phase`, else
    /// the message that says why not.
    fn check(self, interface: InterfaceKind, phase: Phase) -> Result<(), String> {
        if self.permits(interface, phase) {
            return Ok(());
        }
        if let Some(own) = self.interface()
            && own != interface
        {
            return Err(format!(
                "{} is a {own} function, and this instance was instantiated for {interface}",
                self.name()
            ));
        }
        Err(format!(
            "{} must not be called in the state {}; it is allowed in: {}",
            self.name(),
            Self::state_name(phase),
            self.allowed_states(interface)
        ))
    }
}

/// What a call came to, before the face names it in its status type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Returned {
    Ok,
    Warning,
    Discard,
    Error,
}

/// Runs `body` on the instance at `c` if `c` is a live instance of type `I`
/// (so of its face and FMU) and its state allows `call`. A call the state
/// forbids for which `changes_nothing` holds is accepted as a no-op instead
/// of refused.
///
/// # Safety
/// No other call on the same instance runs at the same time (an importer
/// calls one instance from one thread at a time: FMI 2.0, 2.1.4; FMI 3.0,
/// 2.2.3).
pub unsafe fn with_instance<I: Hosted, M: MachineCall>(
    c: *mut c_void,
    call: M,
    changes_nothing: impl FnOnce(&I) -> bool,
    body: impl FnOnce(&mut I) -> Outcome,
) -> Returned {
    // Not found: nothing to log to, since the logger belongs to the instance.
    if !live_instances::contains::<I>(c) {
        return Returned::Error;
    }
    // SAFETY: `c` is the address of a live Box<I> (found above among the
    // instances of type I), and the caller guarantees that nothing else uses
    // it now.
    let instance = unsafe { &mut *c.cast::<I>() };
    let (interface, phase) = (instance.interface(), instance.phase());
    if !call.permits(interface, phase) {
        let message = call.check(interface, phase).err().unwrap_or_default();
        let exempt = catch_unwind(AssertUnwindSafe(|| changes_nothing(instance)));
        if matches!(exempt, Ok(true)) {
            return Returned::Ok;
        }
        instance.logger().error(&message);
        return Returned::Error;
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *instance))) {
        Ok(Ok(Success::Ok)) => Returned::Ok,
        Ok(Ok(Success::Warning)) => Returned::Warning,
        Ok(Err(refusal)) => report(instance.logger(), call, &refusal),
        Err(_) => {
            instance.enter_error_phase();
            instance.logger().error(&format!(
                "{}: internal error (a bug in the FMU, please report it); the instance is now in the error state",
                call.name()
            ));
            Returned::Error
        }
    }
}

/// Logs a refusal under the function's name and gives what it came to.
fn report<C: Callback>(logger: &Logger<C>, call: impl MachineCall, refusal: &Refusal) -> Returned {
    let (level, category) = Level::of_refusal(refusal.severity());
    logger.send(
        level,
        category,
        &format!("{}: {}", call.name(), refusal.message()),
    );
    match level {
        Level::Discard => Returned::Discard,
        _ => Returned::Error,
    }
}

/// Hands a new instance to the importer: its address, recorded among the
/// live instances of its type.
pub fn adopt<I: Hosted>(instance: I) -> *mut c_void {
    let address: *mut c_void = Box::into_raw(Box::new(instance)).cast();
    live_instances::insert::<I>(address);
    address
}

/// Frees the instance at `c`, with the FMU states the importer did not. A
/// pointer that is no live instance of type `I` is left alone.
///
/// # Safety
/// No other call on the same instance runs at the same time.
pub unsafe fn free<I: Hosted>(c: *mut c_void) {
    if !live_instances::remove::<I>(c) {
        return;
    }
    // SAFETY: `c` was a live instance of type I, a Box<I> leaked by `adopt`,
    // and is one no more: it is freed once.
    let instance = unsafe { Box::from_raw(c.cast::<I>()) };
    // A panicking logger must not unwind into the importer.
    let _ = catch_unwind(AssertUnwindSafe(|| instance.logger().event("freed")));
}

/// The exported functions on an instance of a face, one row each:
///
/// ```text
/// /// doc
/// fn fmiXName(arguments after the instance) = Call[(its arguments)] [unless |instance| no-op test] => |instance| body;
/// ```
///
/// after a header that names the face's instance pointer, the [`Hosted`]
/// type it points to, the status and the state machine's call type:
///
/// ```text
/// instance: fmi2Component, instance_type: Instance<Logger>, status: fmi2Status, call: Call;
/// ```
///
/// The body converts the C arguments with the checked helpers of
/// [`crate::pointers`] and makes one call into the FMU's core; it returns an
/// [`Outcome`]. The functions are exported by the crate that invokes the
/// macro, never by this one.
#[macro_export]
macro_rules! instance_functions {
    // The test for a call that changes nothing: none unless the row has one.
    (@changes_nothing $instance_type:ty) => { |_: &$instance_type| false };
    (@changes_nothing $instance_type:ty, |$instance:ident| $exempt:expr) => {
        |$instance: &$instance_type| {
            // SAFETY: the pointers are as this function's contract says;
            // the helpers check null and alignment before they read.
            unsafe { $exempt }
        }
    };
    (
        instance: $pointer:ty, instance_type: $instance_type:ty, status: $status:ty, call: $call:ty;
        $(
            $(#[$attribute:meta])*
            fn $name:ident($($argument:ident: $type:ty),* $(,)?) = $variant:ident $(($($call_argument:tt)*))?
                $(unless |$exempt_instance:ident| $exempt:expr)?
                => |$instance:ident| $body:expr;
        )*
    ) => {$(
        $(#[$attribute])*
        ///
        /// # Safety
        /// The instance is any pointer: it is looked up among the live
        /// instances before it is read. Every other pointer is null or points
        /// to what the standard says this function reads or writes, arrays of
        /// the length passed. No other call on the same instance runs at the
        /// same time.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(instance: $pointer, $($argument: $type),*) -> $status {
            let changes_nothing = $crate::instance_functions!(
                @changes_nothing $instance_type $(, |$exempt_instance| $exempt)?
            );
            #[allow(unused_unsafe)]
            let body = |$instance: &mut $instance_type| -> $crate::Outcome {
                // SAFETY: the pointers are as this function's contract says;
                // the helpers check null and alignment before they read or write.
                unsafe { $body }
            };
            // SAFETY: the importer calls one instance from one thread at a
            // time, as this function's contract says.
            let returned = unsafe {
                $crate::with_instance::<$instance_type, _>(
                    instance,
                    <$call>::$variant $(($($call_argument)*))?,
                    changes_nothing,
                    body,
                )
            };
            <$status>::from(returned)
        }
    )*};
}
