//! The FMI 3.0 functions whose body is the same for every FMU of the
//! workspace: [`fmi3_functions_of_every_fmu!`](crate::fmi3_functions_of_every_fmu).

/// Writes, in the invoking FMU's crate, the exported FMI 3.0 functions
/// whose body is the same for every FMU of the workspace:
///
/// ```text
/// fmu_boundary::fmi3_functions_of_every_fmu!(
///     instance_type: Instance<Logger>,
///     value_references: other_scalars,
/// );
/// ```
///
/// that is `fmi3GetVersion`, `fmi3FreeInstance`, `fmi3SetDebugLogging`,
/// `fmi3Enter/ExitInitializationMode`, `fmi3Terminate`, `fmi3Reset`, the get
/// and set functions of the types no FMU here has variables of (Float32,
/// Int8, UInt8, Int16, UInt16, UInt32, UInt64, Boolean, String, Binary,
/// Clock), the clock functions, the variable dependencies, the six FMU-state
/// functions, the configuration mode, `fmi3EvaluateDiscreteStates`,
/// `fmi3EnterStepMode`, `fmi3GetOutputDerivatives`, `fmi3DoStep` and
/// `fmi3ActivateModelPartition`: 52 functions. The FMU writes its three
/// instantiation functions, `fmi3EnterEventMode`, its Float64, Int32 and
/// Int64 functions, the derivatives, `fmi3UpdateDiscreteStates` and the
/// other Model Exchange functions.
///
/// `value_references` is the FMU's function that gives the value
/// references of a get or set call of a type it has no variables of,
/// `unsafe fn(*const fmi3ValueReference, usize, usize) -> Outcome<&[u32]>`
/// (the value references, their number and `nValues`), such as
/// [`crate::fmi3::scalars`]. The rows call the instance's inherent methods
/// by name, which every FMU's core has with the same signatures:
/// `setup_experiment(Option<f64>, f64, Option<f64>)`,
/// `enter_initialization_mode()`, `exit_initialization_mode()`,
/// `terminate()`, `reset()`, `refuse_type(&[u32], &str)`,
/// `set_fmu_state(Handle)`, `do_step(f64, f64)`, each returning an
/// `Outcome`, and `last_successful_time() -> f64`.
#[macro_export]
macro_rules! fmi3_functions_of_every_fmu {
    (instance_type: $instance_type:ty, value_references: $others:path $(,)?) => {
        /// `fmi3GetVersion`.
        #[unsafe(no_mangle)]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi3::types::VERSION.as_ptr()
        }

        /// `fmi3FreeInstance`, which also frees the FMU states the importer did not.
        /// A pointer that is no live FMI 3.0 instance is left alone.
        ///
        /// # Safety
        /// `instance` is any pointer; no other call on the same instance runs at the same time.
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn fmi3FreeInstance(instance: $crate::fmi3::types::fmi3Instance) {
            // SAFETY: as this function's contract says.
            unsafe { $crate::free::<$instance_type>(instance) }
        }

        $crate::fmi3_functions_of_every_fmu! {
            @no_variables_of $instance_type, $others;
            fmi3GetFloat32, fmi3SetFloat32: $crate::fmi3::types::fmi3Float32, "Float32";
            fmi3GetInt8, fmi3SetInt8: $crate::fmi3::types::fmi3Int8, "Int8";
            fmi3GetUInt8, fmi3SetUInt8: $crate::fmi3::types::fmi3UInt8, "UInt8";
            fmi3GetInt16, fmi3SetInt16: $crate::fmi3::types::fmi3Int16, "Int16";
            fmi3GetUInt16, fmi3SetUInt16: $crate::fmi3::types::fmi3UInt16, "UInt16";
            fmi3GetUInt32, fmi3SetUInt32: $crate::fmi3::types::fmi3UInt32, "UInt32";
            fmi3GetUInt64, fmi3SetUInt64: $crate::fmi3::types::fmi3UInt64, "UInt64";
            fmi3GetBoolean, fmi3SetBoolean: $crate::fmi3::types::fmi3Boolean, "Boolean";
            fmi3GetString, fmi3SetString: $crate::fmi3::types::fmi3String, "String";
        }

        $crate::fmi3_functions_of_every_fmu! {
            @no_clocks $instance_type;
            fmi3GetIntervalDecimal = "GetIntervalDecimal"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _intervals: *mut $crate::fmi3::types::fmi3Float64,
                _qualifiers: *mut $crate::fmi3::types::fmi3IntervalQualifier);
            fmi3GetIntervalFraction = "GetIntervalFraction"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _counters: *mut $crate::fmi3::types::fmi3UInt64,
                _resolutions: *mut $crate::fmi3::types::fmi3UInt64,
                _qualifiers: *mut $crate::fmi3::types::fmi3IntervalQualifier);
            fmi3GetShiftDecimal = "GetShiftDecimal"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _shifts: *mut $crate::fmi3::types::fmi3Float64);
            fmi3GetShiftFraction = "GetShiftFraction"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _counters: *mut $crate::fmi3::types::fmi3UInt64,
                _resolutions: *mut $crate::fmi3::types::fmi3UInt64);
            fmi3SetIntervalDecimal = "SetIntervalDecimal"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _intervals: *const $crate::fmi3::types::fmi3Float64);
            fmi3SetIntervalFraction = "SetIntervalFraction"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _counters: *const $crate::fmi3::types::fmi3UInt64,
                _resolutions: *const $crate::fmi3::types::fmi3UInt64);
            fmi3SetShiftDecimal = "SetShiftDecimal"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _shifts: *const $crate::fmi3::types::fmi3Float64);
            fmi3SetShiftFraction = "SetShiftFraction"(
                _vrs: *const $crate::fmi3::types::fmi3ValueReference, _n: usize,
                _counters: *const $crate::fmi3::types::fmi3UInt64,
                _resolutions: *const $crate::fmi3::types::fmi3UInt64);
        }

        $crate::instance_functions! {
            instance: $crate::fmi3::types::fmi3Instance,
            instance_type: $instance_type,
            status: $crate::fmi3::types::fmi3Status,
            call: $crate::fmi3::state_machine::Call;

            /// `fmi3SetDebugLogging`: `categories` holds `nCategories` C strings.
            fn fmi3SetDebugLogging(
                loggingOn: $crate::fmi3::types::fmi3Boolean,
                nCategories: usize,
                categories: *const $crate::fmi3::types::fmi3String,
            ) = SetDebugLogging
                => |instance| $crate::set_debug_logging(
                    instance, $crate::fmi3::boolean(loggingOn), nCategories, categories,
                );

            // Initialisation, termination, reset

            /// `fmi3EnterInitializationMode`, with the experiment's tolerance, start
            /// and stop time (FMI 2.0's `fmi2SetupExperiment`).
            fn fmi3EnterInitializationMode(
                toleranceDefined: $crate::fmi3::types::fmi3Boolean,
                tolerance: $crate::fmi3::types::fmi3Float64,
                startTime: $crate::fmi3::types::fmi3Float64,
                stopTimeDefined: $crate::fmi3::types::fmi3Boolean,
                stopTime: $crate::fmi3::types::fmi3Float64,
            ) = EnterInitializationMode => |instance| {
                let setup = instance.setup_experiment(
                    $crate::fmi3::boolean(toleranceDefined).then_some(tolerance),
                    startTime,
                    $crate::fmi3::boolean(stopTimeDefined).then_some(stopTime),
                )?;
                instance.enter_initialization_mode()?;
                Ok(setup)
            };

            /// `fmi3ExitInitializationMode`.
            fn fmi3ExitInitializationMode() = ExitInitializationMode
                => |instance| instance.exit_initialization_mode();

            /// `fmi3Terminate`.
            fn fmi3Terminate() = Terminate => |instance| instance.terminate();

            /// `fmi3Reset`.
            fn fmi3Reset() = Reset => |instance| instance.reset();

            /// `fmi3GetBinary`: this FMU has no Binary variables.
            fn fmi3GetBinary(
                valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                nValueReferences: usize,
                valueSizes: *mut usize,
                values: *mut $crate::fmi3::types::fmi3Binary,
                nValues: usize,
            ) = Get("Binary") => |instance| {
                $crate::pointers::slice_mut(valueSizes, nValues, "valueSizes")?;
                $crate::pointers::slice_mut(values, nValues, "values")?;
                instance.refuse_type($others(valueReferences, nValueReferences, nValues)?, "Binary")
            };

            /// `fmi3SetBinary`: this FMU has no Binary variables.
            fn fmi3SetBinary(
                valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                nValueReferences: usize,
                valueSizes: *const usize,
                values: *const $crate::fmi3::types::fmi3Binary,
                nValues: usize,
            ) = SetDiscrete("Binary") => |instance| {
                $crate::pointers::slice(valueSizes, nValues, "valueSizes")?;
                $crate::pointers::slice(values, nValues, "values")?;
                instance.refuse_type($others(valueReferences, nValueReferences, nValues)?, "Binary")
            };

            /// `fmi3GetClock`: this FMU has no clocks.
            fn fmi3GetClock(
                valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::types::fmi3Clock,
            ) = Get("Clock") => |instance| {
                $crate::pointers::slice_mut(values, nValueReferences, "values")?;
                instance.refuse_type(
                    $crate::pointers::slice(valueReferences, nValueReferences, "valueReferences")?,
                    "Clock",
                )
            };

            /// `fmi3SetClock`: this FMU has no clocks.
            fn fmi3SetClock(
                valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::types::fmi3Clock,
            ) = SetDiscrete("Clock") => |instance| {
                $crate::pointers::slice(values, nValueReferences, "values")?;
                instance.refuse_type(
                    $crate::pointers::slice(valueReferences, nValueReferences, "valueReferences")?,
                    "Clock",
                )
            };

            // Variable dependencies: the model description's ModelStructure gives them.

            /// `fmi3GetNumberOfVariableDependencies`: not provided
            /// (`providesPerElementDependencies="false"`).
            fn fmi3GetNumberOfVariableDependencies(
                _valueReference: $crate::fmi3::types::fmi3ValueReference,
                _nDependencies: *mut usize,
            ) = GetNumberOfVariableDependencies => |_instance| $crate::fmi3::not_provided(
                "gives its dependencies in the model description's <ModelStructure> only \
                 (providesPerElementDependencies=\"false\")",
            );

            /// `fmi3GetVariableDependencies`: not provided
            /// (`providesPerElementDependencies="false"`).
            fn fmi3GetVariableDependencies(
                _dependent: $crate::fmi3::types::fmi3ValueReference,
                _elementIndicesOfDependent: *mut usize,
                _independents: *mut $crate::fmi3::types::fmi3ValueReference,
                _elementIndicesOfIndependents: *mut usize,
                _dependencyKinds: *mut $crate::fmi3::types::fmi3DependencyKind,
                _nDependencies: usize,
            ) = GetVariableDependencies => |_instance| $crate::fmi3::not_provided(
                "gives its dependencies in the model description's <ModelStructure> only \
                 (providesPerElementDependencies=\"false\")",
            );

            // FMU states: a handle is looked up among the instance's own, not read.

            /// `fmi3GetFMUState`: copies the instance into `*FMUState`, reusing the
            /// state already there.
            fn fmi3GetFMUState(FMUState: *mut $crate::fmi3::types::fmi3FMUState) = GetFMUState
                => |instance| $crate::fmu_states::get(instance, FMUState);

            /// `fmi3SetFMUState`: restores the instance as it was when the state was got.
            fn fmi3SetFMUState(FMUState: $crate::fmi3::types::fmi3FMUState) = SetFMUState
                => |instance| instance.set_fmu_state(FMUState);

            /// `fmi3FreeFMUState`: frees `*FMUState` and sets it to null.
            fn fmi3FreeFMUState(FMUState: *mut $crate::fmi3::types::fmi3FMUState) = FreeFMUState
                => |instance| $crate::fmu_states::free(instance, FMUState);

            /// `fmi3SerializedFMUStateSize`.
            fn fmi3SerializedFMUStateSize(
                FMUState: $crate::fmi3::types::fmi3FMUState,
                size: *mut usize,
            ) = SerializedFMUStateSize
                => |instance| $crate::fmu_states::serialized_size(instance, FMUState, size);

            /// `fmi3SerializeFMUState`.
            fn fmi3SerializeFMUState(
                FMUState: $crate::fmi3::types::fmi3FMUState,
                serializedState: *mut $crate::fmi3::types::fmi3Byte,
                size: usize,
            ) = SerializeFMUState
                => |instance| $crate::fmu_states::serialize(instance, FMUState, serializedState.cast(), size);

            /// `fmi3DeserializeFMUState`: into the state at `*FMUState`, or a new one.
            fn fmi3DeserializeFMUState(
                serializedState: *const $crate::fmi3::types::fmi3Byte,
                size: usize,
                FMUState: *mut $crate::fmi3::types::fmi3FMUState,
            ) = DeserializeFMUState
                => |instance| $crate::fmu_states::deserialize(instance, serializedState.cast(), size, FMUState);

            // Configuration: no FMU here has structural parameters.

            /// `fmi3EnterConfigurationMode`: this FMU has no structural parameters.
            fn fmi3EnterConfigurationMode() = EnterConfigurationMode
                => |_instance| $crate::fmi3::not_provided("has no structural parameters");

            /// `fmi3ExitConfigurationMode`: this FMU has no structural parameters.
            fn fmi3ExitConfigurationMode() = ExitConfigurationMode
                => |_instance| $crate::fmi3::not_provided("has no structural parameters");

            // Event Mode

            /// `fmi3EvaluateDiscreteStates`: not provided
            /// (`providesEvaluateDiscreteStates="false"`).
            fn fmi3EvaluateDiscreteStates() = EvaluateDiscreteStates => |_instance| $crate::fmi3::not_provided(
                "evaluates its discrete states in fmi3UpdateDiscreteStates only \
                 (providesEvaluateDiscreteStates=\"false\")",
            );

            // Co-Simulation

            /// `fmi3EnterStepMode`: Co-Simulation's event mode is never entered.
            fn fmi3EnterStepMode() = EnterStepMode => |_instance| $crate::fmi3::not_provided(
                "has no event mode in Co-Simulation (hasEventMode=\"false\")",
            );

            /// `fmi3GetOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
            fn fmi3GetOutputDerivatives(
                _valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                _nValueReferences: usize,
                _orders: *const $crate::fmi3::types::fmi3Int32,
                _values: *mut $crate::fmi3::types::fmi3Float64,
                _nValues: usize,
            ) = GetOutputDerivatives => |_instance| $crate::fmi3::not_provided(
                "provides no output derivatives (maxOutputDerivativeOrder=\"0\")",
            );

            /// `fmi3DoStep`: to the end of the communication step, which it
            /// always reaches unless it fails; it never returns early and never
            /// asks for event handling or termination.
            fn fmi3DoStep(
                currentCommunicationPoint: $crate::fmi3::types::fmi3Float64,
                communicationStepSize: $crate::fmi3::types::fmi3Float64,
                _noSetFMUStatePriorToCurrentPoint: $crate::fmi3::types::fmi3Boolean,
                eventHandlingNeeded: *mut $crate::fmi3::types::fmi3Boolean,
                terminateSimulation: *mut $crate::fmi3::types::fmi3Boolean,
                earlyReturn: *mut $crate::fmi3::types::fmi3Boolean,
                lastSuccessfulTime: *mut $crate::fmi3::types::fmi3Float64,
            ) = DoStep => |instance| {
                use $crate::fmi3::types::fmi3False;
                use $crate::pointers::{check_pointer, write_out};
                // Checked before the step changes anything.
                check_pointer(eventHandlingNeeded, "eventHandlingNeeded", 1)?;
                check_pointer(terminateSimulation, "terminateSimulation", 1)?;
                check_pointer(earlyReturn, "earlyReturn", 1)?;
                check_pointer(lastSuccessfulTime, "lastSuccessfulTime", 1)?;
                let stepped = instance.do_step(currentCommunicationPoint, communicationStepSize);
                write_out(eventHandlingNeeded, fmi3False, "eventHandlingNeeded")?;
                write_out(terminateSimulation, fmi3False, "terminateSimulation")?;
                write_out(earlyReturn, fmi3False, "earlyReturn")?;
                write_out(lastSuccessfulTime, instance.last_successful_time(), "lastSuccessfulTime")?;
                stepped
            };

            // Scheduled Execution

            /// `fmi3ActivateModelPartition`: this FMU provides no Scheduled Execution.
            fn fmi3ActivateModelPartition(
                _clockReference: $crate::fmi3::types::fmi3ValueReference,
                _activationTime: $crate::fmi3::types::fmi3Float64,
            ) = ActivateModelPartition => |_instance| $crate::fmi3::not_provided(
                "provides no Scheduled Execution",
            );
        }
    };

    // The get and set functions of a type the FMU has no variables of.
    (@no_variables_of $instance_type:ty, $others:path; $($get:ident, $set:ident: $type:ty, $name:literal;)*) => {
        $crate::instance_functions! {
            instance: $crate::fmi3::types::fmi3Instance,
            instance_type: $instance_type,
            status: $crate::fmi3::types::fmi3Status,
            call: $crate::fmi3::state_machine::Call;
            $(
                #[doc = concat!("`fmi3Get", $name, "`: this FMU has no ", $name, " variables.")]
                fn $get(
                    valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                    nValueReferences: usize,
                    values: *mut $type,
                    nValues: usize,
                ) = Get($name) => |instance| {
                    $crate::pointers::slice_mut(values, nValues, "values")?;
                    instance.refuse_type($others(valueReferences, nValueReferences, nValues)?, $name)
                };

                #[doc = concat!("`fmi3Set", $name, "`: this FMU has no ", $name, " variables.")]
                fn $set(
                    valueReferences: *const $crate::fmi3::types::fmi3ValueReference,
                    nValueReferences: usize,
                    values: *const $type,
                    nValues: usize,
                ) = SetDiscrete($name) => |instance| {
                    $crate::pointers::slice(values, nValues, "values")?;
                    instance.refuse_type($others(valueReferences, nValueReferences, nValues)?, $name)
                };
            )*
        }
    };

    // The clock functions: no FMU here has clocks.
    (@no_clocks $instance_type:ty; $($name:ident = $call:literal ($($argument:ident: $type:ty),*);)*) => {
        $crate::instance_functions! {
            instance: $crate::fmi3::types::fmi3Instance,
            instance_type: $instance_type,
            status: $crate::fmi3::types::fmi3Status,
            call: $crate::fmi3::state_machine::Call;
            $(
                #[doc = concat!("`fmi3", $call, "`: this FMU has no clocks.")]
                fn $name($($argument: $type),*) = Clock($call)
                    => |_instance| $crate::fmi3::not_provided("has no clocks");
            )*
        }
    };
}
