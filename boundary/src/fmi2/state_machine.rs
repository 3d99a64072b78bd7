//! The FMI 2.0 state machines of Co-Simulation (FMI 2.0.4, 4.2.4) and Model
//! Exchange (3.2.3): the states of an instance and, for each function, the
//! interface it belongs to and the states in which it may be called.

use std::fmt;

use crate::{InterfaceKind, MachineCall, Phase};

/// The states an instance of `interface` can be in.
#[inline]
fn states_of(interface: InterfaceKind) -> MachineStates {
    match interface {
        InterfaceKind::ModelExchange => MODEL_EXCHANGE_STATES,
        InterfaceKind::CoSimulation => CO_SIMULATION_STATES,
    }
}

/// The state of an instance in the standard's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
}

impl MachineState {
    const ALL: [MachineState; 8] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepFailed,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::EventMode,
        MachineState::ContinuousTimeMode,
    ];

    /// [`MachineState::ALL`] in the order an instance passes through them, for messages.
    const IN_ORDER: [MachineState; 8] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::EventMode,
        MachineState::ContinuousTimeMode,
        MachineState::StepComplete,
        MachineState::StepFailed,
        MachineState::Terminated,
        MachineState::Error,
    ];

    const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The standard's state for the instance's phase. `StepFailed` is never
    /// one: `fmi2DoStep` of the workspace's FMUs never returns `fmi2Discard`.
    #[inline]
    pub fn of(phase: Phase) -> MachineState {
        match phase {
            Phase::Instantiated => Instantiated,
            Phase::InitializationMode => InitializationMode,
            Phase::StepMode => StepComplete,
            Phase::EventMode => EventMode,
            Phase::ContinuousTimeMode => ContinuousTimeMode,
            Phase::Terminated => Terminated,
            Phase::Error => Error,
        }
    }
}

impl MachineState {
    /// The state's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            MachineState::Instantiated => "instantiated",
            MachineState::InitializationMode => "initialization mode",
            MachineState::StepComplete => "step complete",
            MachineState::StepFailed => "step failed",
            MachineState::Terminated => "terminated",
            MachineState::Error => "error",
            MachineState::EventMode => "event mode",
            MachineState::ContinuousTimeMode => "continuous-time mode",
        }
    }
}

impl fmt::Display for MachineState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A set of states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MachineStates(u8);

impl MachineStates {
    const fn of(states: &[MachineState]) -> MachineStates {
        let mut bits = 0;
        let mut i = 0;
        while i < states.len() {
            bits |= states[i].bit();
            i += 1;
        }
        MachineStates(bits)
    }

    /// Whether `state` is in the set.
    #[inline]
    pub fn contains(self, state: MachineState) -> bool {
        self.0 & state.bit() != 0
    }

    const fn intersection(self, other: MachineStates) -> MachineStates {
        MachineStates(self.0 & other.0)
    }

    fn describe(self) -> String {
        let names: Vec<String> = MachineState::IN_ORDER
            .into_iter()
            .filter(|p| self.contains(*p))
            .map(|p| p.to_string())
            .collect();
        if names.is_empty() {
            "no state of this FMU".into()
        } else {
            names.join(", ")
        }
    }
}

use MachineState::*;

const CO_SIMULATION_STATES: MachineStates = MachineStates::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
const MODEL_EXCHANGE_STATES: MachineStates = MachineStates::of(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);

// The sets of both interfaces: each function's set below is the union of its
// Co-Simulation and its Model Exchange set, and an instance only ever is in
// the phases of its own interface.
const ANY: MachineStates = MachineStates::of(&MachineState::ALL);
const BEFORE_INITIALIZATION: MachineStates = MachineStates::of(&[Instantiated]);
const INITIALIZING: MachineStates = MachineStates::of(&[InitializationMode]);
const INITIALIZED: MachineStates = MachineStates::of(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
/// Any variable with a start value before initialization ends; afterwards
/// inputs only: any in step mode and event mode, continuous ones in
/// continuous-time mode (checked per variable by the instance).
const SETTABLE_REAL: MachineStates = MachineStates::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
]);
/// Integers, Booleans and Strings are discrete: Model Exchange changes them
/// in event mode only.
const SETTABLE_DISCRETE: MachineStates =
    MachineStates::of(&[Instantiated, InitializationMode, StepComplete, EventMode]);
const STEPPED: MachineStates = MachineStates::of(&[StepComplete, StepFailed, Terminated, Error]);
const STEPPING: MachineStates = MachineStates::of(&[StepComplete]);
const RUNNING: MachineStates =
    MachineStates::of(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
const STATUS: MachineStates = MachineStates::of(&[StepComplete, StepFailed, Terminated]);
const NEVER: MachineStates = MachineStates::of(&[]);

const EVENT_MODE: MachineStates = MachineStates::of(&[EventMode]);
const CONTINUOUS_TIME_MODE: MachineStates = MachineStates::of(&[ContinuousTimeMode]);
const EVENT_OR_CONTINUOUS: MachineStates = MachineStates::of(&[EventMode, ContinuousTimeMode]);
const STATES_READABLE: MachineStates = MachineStates::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const DERIVATIVES_READABLE: MachineStates =
    MachineStates::of(&[EventMode, ContinuousTimeMode, Terminated, Error]);
const NOMINALS_READABLE: MachineStates = MachineStates::of(&[
    Instantiated,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);

/// An exported function that operates on an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

impl Call {
    /// The phases in which the standard allows this call, for either interface.
    #[inline]
    pub fn allowed(self) -> MachineStates {
        use Call::*;
        match self {
            SetDebugLogging | Reset => ANY,
            GetFMUstate | SetFMUstate | FreeFMUstate => ANY,
            SerializedFMUstateSize | SerializeFMUstate | DeSerializeFMUstate => ANY,
            SetupExperiment | EnterInitializationMode => BEFORE_INITIALIZATION,
            ExitInitializationMode => INITIALIZING,
            Terminate => RUNNING,
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => INITIALIZED,
            SetReal => SETTABLE_REAL,
            SetInteger | SetBoolean | SetString => SETTABLE_DISCRETE,
            SetRealInputDerivatives => {
                MachineStates::of(&[Instantiated, InitializationMode, StepComplete])
            }
            GetRealOutputDerivatives => STEPPED,
            DoStep => STEPPING,
            // No step is ever pending: fmi2DoStep always completes before it returns.
            CancelStep => NEVER,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                STATUS
            }
            EnterEventMode | SetTime => EVENT_OR_CONTINUOUS,
            NewDiscreteStates | EnterContinuousTimeMode => EVENT_MODE,
            CompletedIntegratorStep | SetContinuousStates => CONTINUOUS_TIME_MODE,
            GetEventIndicators | GetContinuousStates => STATES_READABLE,
            GetDerivatives => DERIVATIVES_READABLE,
            GetNominalsOfContinuousStates => NOMINALS_READABLE,
        }
    }
}

impl MachineCall for Call {
    /// The exported function's name.
    fn name(self) -> String {
        format!("fmi2{self:?}")
    }

    /// The interface this function belongs to, `None` for the common ones.
    #[inline]
    fn interface(self) -> Option<InterfaceKind> {
        use Call::*;
        match self {
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus => Some(InterfaceKind::CoSimulation),
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => Some(InterfaceKind::ModelExchange),
            _ => None,
        }
    }

    #[inline]
    fn allows(self, interface: InterfaceKind, phase: Phase) -> bool {
        self.allowed()
            .intersection(states_of(interface))
            .contains(MachineState::of(phase))
    }

    fn state_name(phase: Phase) -> &'static str {
        MachineState::of(phase).name()
    }

    fn allowed_states(self, interface: InterfaceKind) -> String {
        self.allowed().intersection(states_of(interface)).describe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stepping_is_only_allowed_after_initialization() {
        let cs = InterfaceKind::CoSimulation;
        assert!(Call::DoStep.check(cs, Phase::StepMode).is_ok());
        let message = Call::DoStep.check(cs, Phase::Instantiated).unwrap_err();
        assert!(
            message.contains("fmi2DoStep must not be called in the state instantiated"),
            "{message}"
        );
        assert!(message.ends_with("allowed in: step complete"), "{message}");
    }

    #[test]
    fn values_can_be_read_for_debugging_in_the_error_state_but_not_set() {
        for interface in [InterfaceKind::CoSimulation, InterfaceKind::ModelExchange] {
            assert!(Call::GetReal.check(interface, Phase::Error).is_ok());
            assert!(Call::SetReal.check(interface, Phase::Error).is_err());
            assert!(Call::GetReal.check(interface, Phase::Instantiated).is_err());
        }
    }

    #[test]
    fn each_interface_refuses_the_functions_of_the_other() {
        let message = Call::DoStep
            .check(InterfaceKind::ModelExchange, Phase::EventMode)
            .unwrap_err();
        assert!(
            message.contains("fmi2DoStep is a Co-Simulation function"),
            "{message}"
        );
        let message = Call::GetEventIndicators
            .check(InterfaceKind::CoSimulation, Phase::InitializationMode)
            .unwrap_err();
        assert!(message.contains("Model Exchange function"), "{message}");
        assert!(
            Call::GetEventIndicators
                .check(InterfaceKind::ModelExchange, Phase::InitializationMode)
                .is_ok()
        );
    }

    #[test]
    fn a_refusal_names_only_the_phases_of_the_instances_interface() {
        let message = Call::Terminate
            .check(InterfaceKind::ModelExchange, Phase::Instantiated)
            .unwrap_err();
        assert!(
            message.ends_with("allowed in: event mode, continuous-time mode"),
            "{message}"
        );
        let message = Call::SetInteger
            .check(InterfaceKind::ModelExchange, Phase::ContinuousTimeMode)
            .unwrap_err();
        assert!(!message.contains("step complete"), "{message}");
    }

    #[test]
    fn every_phase_of_the_core_is_a_state_of_its_interface() {
        for interface in [InterfaceKind::CoSimulation, InterfaceKind::ModelExchange] {
            for phase in Phase::ALL {
                assert_eq!(
                    states_of(interface).contains(MachineState::of(phase)),
                    interface.has(phase),
                    "{phase:?} of {interface}"
                );
            }
        }
    }
}
