//! The FMI 2.0 state machines of Co-Simulation (FMI 2.0.4, 4.2.4) and Model
//! Exchange (3.2.3): the phases of an instance and, for each function, the
//! interface it belongs to and the phases in which it may be called.

use std::fmt;

/// The interface an instance was instantiated for (`fmi2Type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

impl Interface {
    /// The phases an instance of this interface can be in.
    pub fn phases(self) -> Phases {
        match self {
            Interface::ModelExchange => MODEL_EXCHANGE_PHASES,
            Interface::CoSimulation => CO_SIMULATION_PHASES,
        }
    }
}

impl fmt::Display for Interface {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        })
    }
}

/// The state of an instance in the standard's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    EventMode,
    ContinuousTimeMode,
}

impl Phase {
    const ALL: [Phase; 8] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepFailed,
        Phase::Terminated,
        Phase::Error,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
    ];

    /// [`Phase::ALL`] in the order an instance passes through them, for messages.
    const IN_ORDER: [Phase; 8] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
        Phase::StepComplete,
        Phase::StepFailed,
        Phase::Terminated,
        Phase::Error,
    ];

    const fn bit(self) -> u8 {
        1 << self as u8
    }

    /// The phase as one byte, for serialized FMU states.
    pub fn to_byte(self) -> u8 {
        self as u8
    }

    /// The phase from [`Phase::to_byte`].
    pub fn from_byte(byte: u8) -> Option<Phase> {
        Self::ALL.get(usize::from(byte)).copied()
    }
}

impl fmt::Display for Phase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepFailed => "step failed",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
            Phase::EventMode => "event mode",
            Phase::ContinuousTimeMode => "continuous-time mode",
        })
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
            bits |= phases[i].bit();
            i += 1;
        }
        Phases(bits)
    }

    /// Whether `phase` is in the set.
    pub fn contains(self, phase: Phase) -> bool {
        self.0 & phase.bit() != 0
    }

    const fn intersection(self, other: Phases) -> Phases {
        Phases(self.0 & other.0)
    }

    fn describe(self) -> String {
        let names: Vec<String> = Phase::IN_ORDER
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

use Phase::*;

const CO_SIMULATION_PHASES: Phases = Phases::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
]);
const MODEL_EXCHANGE_PHASES: Phases = Phases::of(&[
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
const ANY: Phases = Phases::of(&Phase::ALL);
const BEFORE_INITIALIZATION: Phases = Phases::of(&[Instantiated]);
const INITIALIZING: Phases = Phases::of(&[InitializationMode]);
const INITIALIZED: Phases = Phases::of(&[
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
const SETTABLE_REAL: Phases = Phases::of(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
]);
/// Integers, Booleans and Strings are discrete: Model Exchange changes them
/// in event mode only.
const SETTABLE_DISCRETE: Phases =
    Phases::of(&[Instantiated, InitializationMode, StepComplete, EventMode]);
const STEPPED: Phases = Phases::of(&[StepComplete, StepFailed, Terminated, Error]);
const STEPPING: Phases = Phases::of(&[StepComplete]);
const RUNNING: Phases = Phases::of(&[StepComplete, StepFailed, EventMode, ContinuousTimeMode]);
const STATUS: Phases = Phases::of(&[StepComplete, StepFailed, Terminated]);
const NEVER: Phases = Phases::of(&[]);

const EVENT_MODE: Phases = Phases::of(&[EventMode]);
const CONTINUOUS_TIME_MODE: Phases = Phases::of(&[ContinuousTimeMode]);
const EVENT_OR_CONTINUOUS: Phases = Phases::of(&[EventMode, ContinuousTimeMode]);
const STATES_READABLE: Phases = Phases::of(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
const DERIVATIVES_READABLE: Phases =
    Phases::of(&[EventMode, ContinuousTimeMode, Terminated, Error]);
const NOMINALS_READABLE: Phases = Phases::of(&[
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
    pub fn allowed(self) -> Phases {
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
                Phases::of(&[Instantiated, InitializationMode, StepComplete])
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

    /// The interface this function belongs to, `None` for the common ones.
    pub fn interface(self) -> Option<Interface> {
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
            | GetStringStatus => Some(Interface::CoSimulation),
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => Some(Interface::ModelExchange),
            _ => None,
        }
    }

    /// The exported function's name.
    pub fn name(self) -> String {
        format!("fmi2{self:?}")
    }

    /// `Ok` if an instance of `interface` may make the call in `phase`, else
    /// the message that says why not.
    pub fn check(self, interface: Interface, phase: Phase) -> Result<(), String> {
        if let Some(own) = self.interface()
            && own != interface
        {
            return Err(format!(
                "{} is a {own} function, and this instance was instantiated for {interface}",
                self.name()
            ));
        }
        let allowed = self.allowed().intersection(interface.phases());
        if allowed.contains(phase) {
            Ok(())
        } else {
            Err(format!(
                "{} must not be called in the state {phase}; it is allowed in: {}",
                self.name(),
                allowed.describe()
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stepping_is_only_allowed_after_initialization() {
        let cs = Interface::CoSimulation;
        assert!(Call::DoStep.check(cs, StepComplete).is_ok());
        let message = Call::DoStep.check(cs, Instantiated).unwrap_err();
        assert!(
            message.contains("fmi2DoStep must not be called in the state instantiated"),
            "{message}"
        );
        assert!(message.ends_with("allowed in: step complete"), "{message}");
    }

    #[test]
    fn values_can_be_read_for_debugging_in_the_error_state_but_not_set() {
        for interface in [Interface::CoSimulation, Interface::ModelExchange] {
            assert!(Call::GetReal.check(interface, Error).is_ok());
            assert!(Call::SetReal.check(interface, Error).is_err());
            assert!(Call::GetReal.check(interface, Instantiated).is_err());
        }
    }

    #[test]
    fn each_interface_refuses_the_functions_of_the_other() {
        let message = Call::DoStep
            .check(Interface::ModelExchange, EventMode)
            .unwrap_err();
        assert!(
            message.contains("fmi2DoStep is a Co-Simulation function"),
            "{message}"
        );
        let message = Call::GetEventIndicators
            .check(Interface::CoSimulation, InitializationMode)
            .unwrap_err();
        assert!(message.contains("Model Exchange function"), "{message}");
        assert!(
            Call::GetEventIndicators
                .check(Interface::ModelExchange, InitializationMode)
                .is_ok()
        );
    }

    #[test]
    fn a_refusal_names_only_the_phases_of_the_instances_interface() {
        let message = Call::Terminate
            .check(Interface::ModelExchange, Instantiated)
            .unwrap_err();
        assert!(
            message.ends_with("allowed in: event mode, continuous-time mode"),
            "{message}"
        );
        let message = Call::SetInteger
            .check(Interface::ModelExchange, ContinuousTimeMode)
            .unwrap_err();
        assert!(!message.contains("step complete"), "{message}");
    }

    #[test]
    fn phases_survive_a_byte_round_trip_and_unknown_bytes_are_refused() {
        for phase in Phase::ALL {
            assert_eq!(Phase::from_byte(phase.to_byte()), Some(phase));
        }
        assert_eq!(Phase::from_byte(8), None);
    }
}
