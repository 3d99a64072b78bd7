//! What a call on the instance gives back: a success, or a refusal with its
//! message. They are different types, so a refusal cannot be returned as a
//! success; each FMI face maps them to its own status codes.

use std::fmt;

/// A call that went through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Success {
    Ok,
    /// It went through, but something was adjusted (a clamped input, a raised
    /// tolerance); the warning has been logged.
    Warning,
}

/// How serious a refusal is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The call did nothing, and the instance can go on (FMI's Discard).
    Discard,
    /// The call did nothing, or the instance is now in the error phase.
    Error,
}

/// A call that did not go through, and why; the face logs the message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Refusal {
    severity: Severity,
    message: String,
}

impl Refusal {
    /// A refusal at the level of an error.
    pub fn error(message: impl Into<String>) -> Refusal {
        Refusal {
            severity: Severity::Error,
            message: message.into(),
        }
    }

    /// A refusal that leaves the instance as it was and usable.
    pub fn discard(message: impl Into<String>) -> Refusal {
        Refusal {
            severity: Severity::Discard,
            message: message.into(),
        }
    }

    pub fn severity(&self) -> Severity {
        self.severity
    }

    pub fn message(&self) -> &str {
        &self.message
    }
}

/// A plain message is an error: the checks below the instance (value
/// references, array lengths, bytes of a state) only ever refuse.
impl From<String> for Refusal {
    fn from(message: String) -> Refusal {
        Refusal::error(message)
    }
}

impl From<&str> for Refusal {
    fn from(message: &str) -> Refusal {
        Refusal::error(message)
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// What a call on the instance returns.
pub type Outcome<T = Success> = Result<T, Refusal>;
