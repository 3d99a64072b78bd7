//! The interface an instance was made for and the phase of its life: what
//! every FMI version's state machine has in common. Each face keeps its own
//! table of which call is allowed in which phase.

use std::fmt;

/// The interface an instance was instantiated for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InterfaceKind {
    /// The importer's solver integrates; the instance gives derivatives.
    ModelExchange,
    /// The instance integrates itself from one communication point to the next.
    CoSimulation,
}

impl InterfaceKind {
    /// Whether an instance of this interface can be in `phase`.
    pub fn has(self, phase: Phase) -> bool {
        match phase {
            Phase::StepMode => self == InterfaceKind::CoSimulation,
            Phase::EventMode | Phase::ContinuousTimeMode => self == InterfaceKind::ModelExchange,
            Phase::Instantiated | Phase::InitializationMode | Phase::Terminated | Phase::Error => {
                true
            }
        }
    }
}

impl fmt::Display for InterfaceKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            InterfaceKind::ModelExchange => "Model Exchange",
            InterfaceKind::CoSimulation => "Co-Simulation",
        })
    }
}

/// The phase of an instance's life.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    /// Co-Simulation, initialized: between communication steps.
    StepMode,
    /// Model Exchange, at an event.
    EventMode,
    /// Model Exchange, between events.
    ContinuousTimeMode,
    Terminated,
    /// After a failed step or an internal error: only reading values, FMU
    /// states, reset and free remain.
    Error,
}

impl Phase {
    pub const ALL: [Phase; 7] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepMode,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
        Phase::Terminated,
        Phase::Error,
    ];

    /// The phase as one byte, for serialized FMU states.
    pub fn to_byte(self) -> u8 {
        match self {
            Phase::Instantiated => 0,
            Phase::InitializationMode => 1,
            Phase::StepMode => 2,
            Phase::EventMode => 3,
            Phase::ContinuousTimeMode => 4,
            Phase::Terminated => 5,
            Phase::Error => 6,
        }
    }

    /// The phase from [`Phase::to_byte`].
    pub fn from_byte(byte: u8) -> Option<Phase> {
        Self::ALL.into_iter().find(|phase| phase.to_byte() == byte)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_survive_a_byte_round_trip_and_unknown_bytes_are_refused() {
        for phase in Phase::ALL {
            assert_eq!(Phase::from_byte(phase.to_byte()), Some(phase));
        }
        assert_eq!(Phase::from_byte(7), None);
        assert_eq!(Phase::from_byte(255), None);
    }

    #[test]
    fn each_interface_has_its_own_running_phases_and_shares_the_others() {
        use InterfaceKind::*;
        assert!(CoSimulation.has(Phase::StepMode) && !ModelExchange.has(Phase::StepMode));
        for phase in [Phase::EventMode, Phase::ContinuousTimeMode] {
            assert!(ModelExchange.has(phase) && !CoSimulation.has(phase));
        }
        for phase in [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::Terminated,
            Phase::Error,
        ] {
            assert!(ModelExchange.has(phase) && CoSimulation.has(phase));
        }
    }
}
