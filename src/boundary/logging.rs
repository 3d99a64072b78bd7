//! What the importer asked to hear: the `<LogCategories>` of the model
//! description, which both versions share, and the filter that
//! `SetDebugLogging` sets. Each face calls its own standard's callback.

use std::ffi::{CStr, CString};

use crate::core::{LogKind, Severity};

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
