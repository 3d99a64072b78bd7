//! The FMI 3.0 state machines of Model Exchange (FMI 3.0, 3.2) and
//! Co-Simulation (4.2), over the states they share (2.3): for each function,
//! the interface it belongs to and the states in which it may be called.
//!
//! The core's phases are FMI 3.0's states one for one, but for the error
//! phase: a function that returns `fmi3Error` puts the instance into
//! *Terminated* (2.3.1), where values and FMU states can still be read and
//! the instance reset. The workspace's FMUs have no structural parameters,
//! clocks or Scheduled Execution, and their Co-Simulation has no event mode,
//! so the configuration modes, *Clock Activation Mode*, *Intermediate Update
//! Mode* and Co-Simulation's *Event Mode* are never entered.

use crate::{InterfaceKind, MachineCall, Phase};

/// The standard's name of the state an instance in `phase` is in.
pub fn state_name(phase: Phase) -> &'static str {
    match phase {
        Phase::Instantiated => "Instantiated",
        Phase::InitializationMode => "Initialization Mode",
        Phase::StepMode => "Step Mode",
        Phase::EventMode => "Event Mode",
        Phase::ContinuousTimeMode => "Continuous-Time Mode",
        Phase::Terminated => "Terminated",
        Phase::Error => "Terminated (after an error)",
    }
}

/// A set of phases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Phases(u8);

impl Phases {
    const fn of(phases: &[Phase]) -> Phases {
        let mut bits = 0;
        let mut i = 0;
        while i < phases.len() {
            bits |= 1 << phases[i] as u8;
            i += 1;
        }
        Phases(bits)
    }

    /// Whether `phase` is in the set.
    #[inline]
    pub fn contains(self, phase: Phase) -> bool {
        self.0 & (1 << phase as u8) != 0
    }

    fn describe(self, interface: InterfaceKind) -> String {
        let names: Vec<&str> = Phase::ALL
            .into_iter()
            .filter(|&phase| self.contains(phase) && interface.has(phase))
            .map(state_name)
            .collect();
        if names.is_empty() {
            "no state of this FMU".into()
        } else {
            names.join(", ")
        }
    }
}

use Phase::*;

const ANY: Phases = Phases::of(&Phase::ALL);
const NEVER: Phases = Phases::of(&[]);
/// Variables with a start value before initialization; afterwards inputs
/// only, continuous ones in Continuous-Time Mode (checked per variable by
/// the instance).
const SETTABLE_FLOAT: Phases = Phases::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
]);
/// Discrete variables change in Event Mode and Step Mode, not between events.
const SETTABLE_DISCRETE: Phases =
    Phases::of(&[Instantiated, InitializationMode, EventMode, StepMode]);
/// Values are readable from instantiation (the start values) to termination.
const READABLE: Phases = ANY;
/// Initialization Mode and the *Initialized* super state, Terminated included.
const INITIALIZED: Phases = Phases::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    StepMode,
    Terminated,
    Error,
]);
/// The *Initialized* super state before termination.
const RUNNING: Phases = Phases::of(&[EventMode, ContinuousTimeMode, StepMode]);

/// An exported function that operates on an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    EnterInitializationMode,
    ExitInitializationMode,
    EnterEventMode,
    Terminate,
    Reset,
    /// `fmi3Get{Type}` for any type.
    Get(&'static str),
    /// `fmi3SetFloat64`.
    SetFloat64,
    /// `fmi3Set{Type}` for a discrete type.
    SetDiscrete(&'static str),
    GetNumberOfVariableDependencies,
    GetVariableDependencies,
    GetFMUState,
    SetFMUState,
    FreeFMUState,
    SerializedFMUStateSize,
    SerializeFMUState,
    DeserializeFMUState,
    GetDirectionalDerivative,
    GetAdjointDerivative,
    EnterConfigurationMode,
    ExitConfigurationMode,
    /// The clock functions: `fmi3GetIntervalDecimal` and the like.
    Clock(&'static str),
    EvaluateDiscreteStates,
    UpdateDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStateDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
    GetNumberOfEventIndicators,
    GetNumberOfContinuousStates,
    EnterStepMode,
    GetOutputDerivatives,
    DoStep,
    ActivateModelPartition,
}

impl Call {
    /// The states in which the standard allows this call, for either interface.
    #[inline]
    pub fn allowed(self) -> Phases {
        use Call::*;
        match self {
            SetDebugLogging | Reset => ANY,
            GetFMUState | SetFMUState | FreeFMUState => ANY,
            SerializedFMUStateSize | SerializeFMUState | DeserializeFMUState => ANY,
            EnterInitializationMode => Phases::of(&[Instantiated]),
            ExitInitializationMode => Phases::of(&[InitializationMode]),
            Terminate => RUNNING,
            Get(_) => READABLE,
            SetFloat64 => SETTABLE_FLOAT,
            SetDiscrete(_) => SETTABLE_DISCRETE,
            GetNumberOfVariableDependencies | GetVariableDependencies => INITIALIZED,
            GetDirectionalDerivative | GetAdjointDerivative => INITIALIZED,
            // Only for FMUs with structural parameters (2.3.2), which this one has not.
            EnterConfigurationMode | ExitConfigurationMode => NEVER,
            // Only for FMUs with clocks, which this one has not.
            Clock(_) => NEVER,
            // Event Mode of Model Exchange; Co-Simulation has none here.
            EnterEventMode => Phases::of(&[ContinuousTimeMode]),
            EvaluateDiscreteStates | UpdateDiscreteStates | EnterContinuousTimeMode => {
                Phases::of(&[EventMode])
            }
            CompletedIntegratorStep | SetTime | SetContinuousStates => {
                Phases::of(&[ContinuousTimeMode])
            }
            GetContinuousStateDerivatives | GetEventIndicators | GetContinuousStates => {
                Phases::of(&[
                    InitializationMode,
                    EventMode,
                    ContinuousTimeMode,
                    Terminated,
                    Error,
                ])
            }
            GetNominalsOfContinuousStates => INITIALIZED,
            GetNumberOfEventIndicators | GetNumberOfContinuousStates => ANY,
            // From Co-Simulation's Event Mode, which these FMUs do not enter.
            EnterStepMode => NEVER,
            GetOutputDerivatives => Phases::of(&[StepMode, Terminated, Error]),
            DoStep => Phases::of(&[StepMode]),
            // Scheduled Execution only, which these FMUs do not provide.
            ActivateModelPartition => NEVER,
        }
    }
}

impl MachineCall for Call {
    fn name(self) -> String {
        match self {
            Call::Get(type_name) => format!("fmi3Get{type_name}"),
            Call::SetFloat64 => "fmi3SetFloat64".to_owned(),
            Call::SetDiscrete(type_name) => format!("fmi3Set{type_name}"),
            Call::Clock(name) => format!("fmi3{name}"),
            other => format!("fmi3{other:?}"),
        }
    }

    /// The interface this function belongs to, `None` for the common ones.
    #[inline]
    fn interface(self) -> Option<InterfaceKind> {
        use Call::*;
        match self {
            EnterStepMode | GetOutputDerivatives | DoStep => Some(InterfaceKind::CoSimulation),
            EnterEventMode
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfEventIndicators
            | GetNumberOfContinuousStates
            | UpdateDiscreteStates
            | EvaluateDiscreteStates => Some(InterfaceKind::ModelExchange),
            _ => None,
        }
    }

    #[inline]
    fn allows(self, _interface: InterfaceKind, phase: Phase) -> bool {
        self.allowed().contains(phase)
    }

    fn state_name(phase: Phase) -> &'static str {
        state_name(phase)
    }

    fn allowed_states(self, interface: InterfaceKind) -> String {
        self.allowed().describe(interface)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use InterfaceKind::{CoSimulation, ModelExchange};

    #[test]
    fn stepping_is_only_allowed_in_step_mode() {
        assert!(Call::DoStep.check(CoSimulation, Phase::StepMode).is_ok());
        let message = Call::DoStep
            .check(CoSimulation, Phase::Instantiated)
            .unwrap_err();
        assert_eq!(
            message,
            "fmi3DoStep must not be called in the state Instantiated; it is allowed in: Step Mode"
        );
    }

    #[test]
    fn each_interface_refuses_the_functions_of_the_other() {
        let message = Call::DoStep
            .check(ModelExchange, Phase::EventMode)
            .unwrap_err();
        assert!(
            message.contains("fmi3DoStep is a Co-Simulation function"),
            "{message}"
        );
        let message = Call::UpdateDiscreteStates
            .check(CoSimulation, Phase::StepMode)
            .unwrap_err();
        assert!(message.contains("Model Exchange function"), "{message}");
    }

    #[test]
    fn after_an_error_values_and_states_are_readable_as_in_terminated() {
        for interface in [CoSimulation, ModelExchange] {
            for call in [Call::Get("Float64"), Call::GetFMUState, Call::Reset] {
                assert!(call.check(interface, Phase::Error).is_ok(), "{call:?}");
            }
            for call in [Call::SetFloat64, Call::Terminate] {
                assert!(call.check(interface, Phase::Error).is_err(), "{call:?}");
            }
        }
    }

    #[test]
    fn functions_this_fmu_has_no_use_for_are_never_allowed() {
        for call in [
            Call::EnterConfigurationMode,
            Call::Clock("GetIntervalDecimal"),
            Call::EnterStepMode,
            Call::ActivateModelPartition,
        ] {
            for phase in Phase::ALL {
                assert!(call.check(CoSimulation, phase).is_err());
            }
        }
        let message = Call::Clock("SetShiftFraction")
            .check(ModelExchange, Phase::EventMode)
            .unwrap_err();
        assert!(
            message.starts_with("fmi3SetShiftFraction must not"),
            "{message}"
        );
        assert!(message.ends_with("no state of this FMU"), "{message}");
    }
}
