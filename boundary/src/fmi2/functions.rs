//! The FMI 2.0 functions whose body is the same for every FMU of the
//! workspace: [`fmi2_functions_of_every_fmu!`](crate::fmi2_functions_of_every_fmu).

/// Writes, in the invoking FMU's crate, the exported FMI 2.0 functions
/// whose body is the same for every FMU of the workspace:
///
/// ```text
/// fmu_boundary::fmi2_functions_of_every_fmu!(instance_type: Instance<Logger>);
/// ```
///
/// that is `fmi2GetTypesPlatform`, `fmi2GetVersion`, `fmi2Instantiate`,
/// `fmi2FreeInstance`, `fmi2SetDebugLogging`, `fmi2SetupExperiment`,
/// `fmi2Enter/ExitInitializationMode`, `fmi2Terminate`, `fmi2Reset`,
/// `fmi2GetReal`, `fmi2GetInteger`, `fmi2SetReal`, the Boolean and String
/// functions (no FMU here has such variables), the six FMU-state functions,
/// `fmi2SetRealInputDerivatives` and `fmi2GetRealOutputDerivatives` (none
/// interpolates inputs or gives output derivatives), `fmi2DoStep`,
/// `fmi2CancelStep` and the five status functions: 32 functions. The FMU
/// writes `fmi2SetInteger`, `fmi2GetDirectionalDerivative` and, if it has
/// Model Exchange, its functions.
///
/// The rows call the instance's inherent methods by name, which every
/// FMU's core has with the same signatures: `instantiate(InterfaceKind,
/// &str, Logger) -> Result<Self, (Logger, Refusal)>`,
/// `setup_experiment(Option<f64>, f64, Option<f64>)`,
/// `enter_initialization_mode()`, `exit_initialization_mode()`,
/// `terminate()`, `reset()`, `get_real(&[u32], &mut [f64])`,
/// `get_integer(&[u32], &mut [i32])`, `set_real(&[u32], &[f64])`,
/// `refuse_unknown_kind(&[u32], Kind)`, `set_fmu_state(Handle)`,
/// `do_step(f64, f64)`, each returning an `Outcome`, and
/// `last_successful_time() -> f64`.
#[macro_export]
macro_rules! fmi2_functions_of_every_fmu {
    (instance_type: $instance_type:ty) => {
        /// `fmi2GetTypesPlatform`.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::fmi2::types::TYPES_PLATFORM.as_ptr()
        }

        /// `fmi2GetVersion`.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi2::types::VERSION.as_ptr()
        }

        /// `fmi2Instantiate`: null when the arguments do not describe an instance of this FMU.
        ///
        /// # Safety
        /// Every pointer is null or valid as the standard describes.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instanceName: $crate::fmi2::types::fmi2String,
            fmuType: $crate::fmi2::types::fmi2Type,
            fmuGUID: $crate::fmi2::types::fmi2String,
            _fmuResourceLocation: $crate::fmi2::types::fmi2String,
            functions: *const $crate::fmi2::types::fmi2CallbackFunctions,
            _visible: $crate::fmi2::types::fmi2Boolean,
            loggingOn: $crate::fmi2::types::fmi2Boolean,
        ) -> $crate::fmi2::types::fmi2Component {
            // SAFETY: the pointers are null or valid, as this function's contract says.
            unsafe {
                $crate::fmi2::instantiate::instantiate(
                    instanceName,
                    fmuType,
                    fmuGUID,
                    functions,
                    loggingOn,
                    <$instance_type>::instantiate,
                )
            }
        }

        /// `fmi2FreeInstance`, which also frees the FMU states the importer did not.
        /// A pointer that is no live instance is left alone.
        ///
        /// # Safety
        /// `c` is any pointer; no other call on the same instance runs at the same time.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::fmi2::types::fmi2Component) {
            // SAFETY: as this function's contract says.
            unsafe { $crate::free::<$instance_type>(c) }
        }

        $crate::instance_functions! {
            instance: $crate::fmi2::types::fmi2Component,
            instance_type: $instance_type,
            status: $crate::fmi2::types::fmi2Status,
            call: $crate::fmi2::state_machine::Call;

            /// `fmi2SetDebugLogging`: `categories` holds `nCategories` C strings.
            fn fmi2SetDebugLogging(
                loggingOn: $crate::fmi2::types::fmi2Boolean,
                nCategories: usize,
                categories: *const $crate::fmi2::types::fmi2String,
            ) = SetDebugLogging
                => |instance| $crate::set_debug_logging(
                    instance, $crate::fmi2::boolean(loggingOn), nCategories, categories,
                );

            // Initialisation, termination, reset

            /// `fmi2SetupExperiment`.
            fn fmi2SetupExperiment(
                toleranceDefined: $crate::fmi2::types::fmi2Boolean,
                tolerance: $crate::fmi2::types::fmi2Real,
                startTime: $crate::fmi2::types::fmi2Real,
                stopTimeDefined: $crate::fmi2::types::fmi2Boolean,
                stopTime: $crate::fmi2::types::fmi2Real,
            ) = SetupExperiment => |instance| instance.setup_experiment(
                $crate::fmi2::boolean(toleranceDefined).then_some(tolerance),
                startTime,
                $crate::fmi2::boolean(stopTimeDefined).then_some(stopTime),
            );

            /// `fmi2EnterInitializationMode`.
            fn fmi2EnterInitializationMode() = EnterInitializationMode
                => |instance| instance.enter_initialization_mode();

            /// `fmi2ExitInitializationMode`.
            fn fmi2ExitInitializationMode() = ExitInitializationMode
                => |instance| instance.exit_initialization_mode();

            /// `fmi2Terminate`.
            fn fmi2Terminate() = Terminate => |instance| instance.terminate();

            /// `fmi2Reset`.
            fn fmi2Reset() = Reset => |instance| instance.reset();

            // Getting and setting variable values

            /// `fmi2GetReal`.
            fn fmi2GetReal(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::types::fmi2Real,
            ) = GetReal => |instance| instance.get_real(
                $crate::pointers::slice(vr, nvr, "vr")?,
                $crate::pointers::slice_mut(value, nvr, "value")?,
            );

            /// `fmi2GetInteger`.
            fn fmi2GetInteger(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::types::fmi2Integer,
            ) = GetInteger => |instance| instance.get_integer(
                $crate::pointers::slice(vr, nvr, "vr")?,
                $crate::pointers::slice_mut(value, nvr, "value")?,
            );

            /// `fmi2GetBoolean`: this FMU has no Boolean variables.
            fn fmi2GetBoolean(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::types::fmi2Boolean,
            ) = GetBoolean => |instance| {
                $crate::pointers::slice_mut(value, nvr, "value")?;
                instance.refuse_unknown_kind($crate::pointers::slice(vr, nvr, "vr")?, $crate::Kind::Boolean)
            };

            /// `fmi2GetString`: this FMU has no String variables.
            fn fmi2GetString(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::types::fmi2String,
            ) = GetString => |instance| {
                $crate::pointers::slice_mut(value, nvr, "value")?;
                instance.refuse_unknown_kind($crate::pointers::slice(vr, nvr, "vr")?, $crate::Kind::String)
            };

            /// `fmi2SetReal`.
            fn fmi2SetReal(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::types::fmi2Real,
            ) = SetReal => |instance| instance.set_real(
                $crate::pointers::slice(vr, nvr, "vr")?,
                $crate::pointers::slice(value, nvr, "value")?,
            );

            /// `fmi2SetBoolean`: this FMU has no Boolean variables.
            fn fmi2SetBoolean(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::types::fmi2Boolean,
            ) = SetBoolean => |instance| {
                $crate::pointers::slice(value, nvr, "value")?;
                instance.refuse_unknown_kind($crate::pointers::slice(vr, nvr, "vr")?, $crate::Kind::Boolean)
            };

            /// `fmi2SetString`: this FMU has no String variables.
            fn fmi2SetString(
                vr: *const $crate::fmi2::types::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::types::fmi2String,
            ) = SetString => |instance| {
                $crate::pointers::slice(value, nvr, "value")?;
                instance.refuse_unknown_kind($crate::pointers::slice(vr, nvr, "vr")?, $crate::Kind::String)
            };

            // FMU states: a handle is looked up among the instance's own, not read.

            /// `fmi2GetFMUstate`: copies the instance into `*FMUstate`, reusing the
            /// state already there.
            fn fmi2GetFMUstate(FMUstate: *mut $crate::fmi2::types::fmi2FMUstate) = GetFMUstate
                => |instance| $crate::fmu_states::get(instance, FMUstate);

            /// `fmi2SetFMUstate`: restores the instance as it was when the state was got.
            fn fmi2SetFMUstate(FMUstate: $crate::fmi2::types::fmi2FMUstate) = SetFMUstate
                => |instance| instance.set_fmu_state(FMUstate);

            /// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to null.
            fn fmi2FreeFMUstate(FMUstate: *mut $crate::fmi2::types::fmi2FMUstate) = FreeFMUstate
                => |instance| $crate::fmu_states::free(instance, FMUstate);

            /// `fmi2SerializedFMUstateSize`.
            fn fmi2SerializedFMUstateSize(
                FMUstate: $crate::fmi2::types::fmi2FMUstate,
                size: *mut usize,
            ) = SerializedFMUstateSize
                => |instance| $crate::fmu_states::serialized_size(instance, FMUstate, size);

            /// `fmi2SerializeFMUstate`.
            fn fmi2SerializeFMUstate(
                FMUstate: $crate::fmi2::types::fmi2FMUstate,
                serializedState: *mut $crate::fmi2::types::fmi2Byte,
                size: usize,
            ) = SerializeFMUstate
                => |instance| $crate::fmu_states::serialize(instance, FMUstate, serializedState.cast(), size);

            /// `fmi2DeSerializeFMUstate`: into the state at `*FMUstate`, or a new one.
            fn fmi2DeSerializeFMUstate(
                serializedState: *const $crate::fmi2::types::fmi2Byte,
                size: usize,
                FMUstate: *mut $crate::fmi2::types::fmi2FMUstate,
            ) = DeSerializeFMUstate
                => |instance| $crate::fmu_states::deserialize(instance, serializedState.cast(), size, FMUstate);

            // Co-Simulation: inputs and outputs over a step

            /// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
            fn fmi2SetRealInputDerivatives(
                _vr: *const $crate::fmi2::types::fmi2ValueReference,
                _nvr: usize,
                _order: *const $crate::fmi2::types::fmi2Integer,
                _value: *const $crate::fmi2::types::fmi2Real,
            ) = SetRealInputDerivatives => |_instance| Err($crate::Refusal::error(
                "this FMU holds inputs constant over a step and cannot interpolate them \
                 (canInterpolateInputs=\"false\")",
            ));

            /// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder="0"`).
            fn fmi2GetRealOutputDerivatives(
                _vr: *const $crate::fmi2::types::fmi2ValueReference,
                _nvr: usize,
                _order: *const $crate::fmi2::types::fmi2Integer,
                _value: *mut $crate::fmi2::types::fmi2Real,
            ) = GetRealOutputDerivatives => |_instance| Err($crate::Refusal::error(
                "this FMU provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
            ));

            // Co-Simulation: stepping and status

            /// `fmi2DoStep`.
            fn fmi2DoStep(
                currentCommunicationPoint: $crate::fmi2::types::fmi2Real,
                communicationStepSize: $crate::fmi2::types::fmi2Real,
                _noSetFMUStatePriorToCurrentPoint: $crate::fmi2::types::fmi2Boolean,
            ) = DoStep => |instance| instance.do_step(currentCommunicationPoint, communicationStepSize);

            /// `fmi2CancelStep`: there is never a pending step to cancel.
            fn fmi2CancelStep() = CancelStep => |_instance| Ok($crate::Success::Ok);

            /// `fmi2GetStatus`: no step is ever pending, so no status kind applies.
            fn fmi2GetStatus(
                s: $crate::fmi2::types::fmi2StatusKind,
                _value: *mut $crate::fmi2::types::fmi2Status,
            ) = GetStatus => |_instance| $crate::fmi2::not_available(s);

            /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime` is the FMU's time.
            fn fmi2GetRealStatus(
                s: $crate::fmi2::types::fmi2StatusKind,
                value: *mut $crate::fmi2::types::fmi2Real,
            ) = GetRealStatus => |instance| {
                if s == $crate::fmi2::types::fmi2LastSuccessfulTime {
                    $crate::pointers::write_out(value, instance.last_successful_time(), "value")?;
                    Ok($crate::Success::Ok)
                } else {
                    $crate::fmi2::not_available(s)
                }
            };

            /// `fmi2GetIntegerStatus`: no integer status kind exists.
            fn fmi2GetIntegerStatus(
                s: $crate::fmi2::types::fmi2StatusKind,
                _value: *mut $crate::fmi2::types::fmi2Integer,
            ) = GetIntegerStatus => |_instance| $crate::fmi2::not_available(s);

            /// `fmi2GetBooleanStatus`: `fmi2Terminated` is always false (the model
            /// never asks to stop).
            fn fmi2GetBooleanStatus(
                s: $crate::fmi2::types::fmi2StatusKind,
                value: *mut $crate::fmi2::types::fmi2Boolean,
            ) = GetBooleanStatus => |_instance| {
                if s == $crate::fmi2::types::fmi2Terminated {
                    $crate::pointers::write_out(value, $crate::fmi2::types::fmi2False, "value")?;
                    Ok($crate::Success::Ok)
                } else {
                    $crate::fmi2::not_available(s)
                }
            };

            /// `fmi2GetStringStatus`: `fmi2PendingStatus` applies only to pending steps.
            fn fmi2GetStringStatus(
                s: $crate::fmi2::types::fmi2StatusKind,
                _value: *mut $crate::fmi2::types::fmi2String,
            ) = GetStringStatus => |_instance| $crate::fmi2::not_available(s);
        }
    };
}
