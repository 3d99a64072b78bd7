//! Messages to the importer: the `<LogCategories>` of the model description,
//! which both versions share, the filter that `SetDebugLogging` sets, and the
//! [`Logger`] of an instance, generic over its standard's [`Callback`].
//! Warnings and errors always reach the callback; other messages only while
//! debug logging is on for their category.

use std::ffi::{CStr, CString, c_void};

use crate::variable::Kind;
use crate::{Log, LogKind, Phase, Severity};

/// The `<LogCategories>` of the model description.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// Lifecycle of the instance.
    Events,
    /// Calls that returned a warning or discarded their work.
    StatusWarning,
    /// Calls that returned an error.
    StatusError,
    /// Everything else, such as solver statistics.
    All,
}

impl Category {
    const ALL: [Category; 4] = [
        Category::Events,
        Category::StatusWarning,
        Category::StatusError,
        Category::All,
    ];

    /// The category's name in the model description.
    pub fn name(self) -> &'static str {
        self.c_name().to_str().unwrap_or_default()
    }

    /// The category's name, for the importer's callback.
    pub fn c_name(self) -> &'static CStr {
        match self {
            Category::Events => c"logEvents",
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusError => c"logStatusError",
            Category::All => c"logAll",
        }
    }

    fn from_name(name: &str) -> Option<Category> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// How serious a message is: the status it is logged with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Ok,
    Warning,
    Discard,
    Error,
}

impl Level {
    /// The level and category of a message of the core's `kind`.
    pub fn of(kind: LogKind) -> (Level, Category) {
        match kind {
            LogKind::Event => (Level::Ok, Category::Events),
            LogKind::Detail => (Level::Ok, Category::All),
            LogKind::Warning => (Level::Warning, Category::StatusWarning),
            LogKind::Error => (Level::Error, Category::StatusError),
        }
    }

    /// The level and category of a refused call.
    pub fn of_refusal(severity: Severity) -> (Level, Category) {
        match severity {
            Severity::Error => (Level::Error, Category::StatusError),
            Severity::Discard => (Level::Discard, Category::StatusWarning),
        }
    }
}

/// Which messages the importer wants: warnings and errors always, the others
/// only while debug logging is on for their category.
#[derive(Clone, Copy, Debug)]
pub struct Filter {
    debug_logging: bool,
    enabled: [bool; 4],
}

impl Filter {
    /// The filter of `loggingOn` at instantiation: every category.
    pub fn new(debug_logging: bool) -> Self {
        Self {
            debug_logging,
            enabled: [true; 4],
        }
    }

    /// `SetDebugLogging`: `categories` empty means all of them.
    pub fn set(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        let mut enabled = [categories.is_empty(); 4];
        for name in categories {
            let category = Category::from_name(name).ok_or_else(|| {
                format!(
                    "unknown log category \"{name}\"; the categories are logEvents, \
                     logStatusWarning, logStatusError and logAll"
                )
            })?;
            enabled[category as usize] = true;
        }
        self.debug_logging = on;
        self.enabled = enabled;
        Ok(())
    }

    /// Whether a message of this level and category passes.
    pub fn passes(&self, level: Level, category: Category) -> bool {
        level >= Level::Warning || (self.debug_logging && self.enabled[category as usize])
    }
}

/// A C string of `text`, with any interior NUL replaced so nothing is lost silently.
pub fn to_c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "\\0")).unwrap_or_default()
}

/// The importer's pointer for its callback, which the FMU passes back and
/// never reads.
#[derive(Clone, Copy, Debug)]
pub struct Environment(pub *mut c_void);

/// The importer's logger callback of one FMI version, and the names its
/// standard gives what the messages speak of.
pub trait Callback {
    /// The prefix of the standard's function names (`fmi2`, `fmi3`).
    const PREFIX: &'static str;
    /// The standard's function, without the prefix, that sets the tolerance,
    /// start and stop time.
    const SETUP_FUNCTION: &'static str;
    /// The argument of instantiation that names the FMU.
    const IDENTITY_ARGUMENT: &'static str;

    /// Calls the importer with a message that passed the filter.
    fn call(&self, environment: Environment, level: Level, category: Category, message: &CStr);

    /// The standard's name of the state of an instance in `phase`.
    fn phase_name(phase: Phase) -> &'static str;

    /// The standard's name of a variable type.
    fn type_name(kind: Kind) -> &'static str;
}

/// An instance's logger: the importer's callback, its environment pointer,
/// and what it asked to hear.
#[derive(Debug)]
pub struct Logger<C> {
    callback: Option<C>,
    environment: Environment,
    filter: Filter,
}

impl<C: Callback> Logger<C> {
    /// A logger calling `callback` (if any) with `environment`.
    pub fn new(callback: Option<C>, environment: Environment, debug_logging: bool) -> Self {
        Self {
            callback,
            environment,
            filter: Filter::new(debug_logging),
        }
    }

    /// `SetDebugLogging`: `categories` empty means all of them.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        self.filter.set(on, categories)
    }

    /// Passes `message` to the importer's callback if it wants messages of
    /// this level and category.
    pub fn send(&self, level: Level, category: Category, message: &str) {
        if let Some(callback) = &self.callback
            && self.filter.passes(level, category)
        {
            callback.call(self.environment, level, category, &to_c_string(message));
        }
    }
}

/// The core's messages, in the categories of the model description, with
/// the names of the callback's standard.
impl<C: Callback> Log for Logger<C> {
    fn wants(&self, kind: LogKind) -> bool {
        let (level, category) = Level::of(kind);
        self.callback.is_some() && self.filter.passes(level, category)
    }

    fn log(&self, kind: LogKind, message: &str) {
        let (level, category) = Level::of(kind);
        self.send(level, category, message);
    }

    fn phase_name(&self, phase: Phase) -> &'static str {
        C::phase_name(phase)
    }

    fn prefix(&self) -> &'static str {
        C::PREFIX
    }

    fn setup_function(&self) -> &'static str {
        C::SETUP_FUNCTION
    }

    fn identity_argument(&self) -> &'static str {
        C::IDENTITY_ARGUMENT
    }

    fn type_name(&self, kind: Kind) -> &'static str {
        C::type_name(kind)
    }
}
