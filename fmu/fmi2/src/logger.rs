//! Messages to the importer's logger: a COPY of the callbacks (never the importer's pointer),
//! log categories switched by `fmi2SetDebugLogging`, and user text always passed through a
//! `"%s"` format so a `%` in a message cannot be read as a printf directive.

use crate::types::{fmi2CallbackFunctions, Fmi2Status};
use std::ffi::{c_char, CString};

/// Log categories declared in `<LogCategories>`, in this order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// Mode changes, step outcomes, controller events.
    Events = 0,
    /// Calls answered with fmi2Warning.
    StatusWarning,
    /// Calls answered with fmi2Discard.
    StatusDiscard,
    /// Calls answered with fmi2Error.
    StatusError,
    /// Calls answered with fmi2Fatal.
    StatusFatal,
    /// A trace of every FMI call.
    All,
}

/// (name, description) of every category, indexed by `Category as usize`.
pub const CATEGORIES: [(&str, &str); 6] = [
    ("logEvents", "Mode changes, step outcomes and model events"),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    ("logStatusDiscard", "Calls that return fmi2Discard"),
    ("logStatusError", "Calls that return fmi2Error"),
    ("logStatusFatal", "Calls that return fmi2Fatal"),
    ("logAll", "Every FMI call (verbose trace)"),
];

impl Category {
    /// The category a message of this status belongs to.
    pub fn for_status(status: Fmi2Status) -> Self {
        match status {
            Fmi2Status::WARNING => Self::StatusWarning,
            Fmi2Status::DISCARD => Self::StatusDiscard,
            Fmi2Status::ERROR => Self::StatusError,
            Fmi2Status::FATAL => Self::StatusFatal,
            _ => Self::Events,
        }
    }
}

/// The logger of one instance.
#[derive(Debug)]
pub struct Logger {
    callbacks: fmi2CallbackFunctions,
    instance_name: CString,
    enabled: [bool; CATEGORIES.len()],
}

// SAFETY: the callbacks are plain C function pointers plus the importer's opaque environment
// pointer, which the FMI standard lets the FMU pass back from whichever thread calls it.
unsafe impl Send for Logger {}

impl Logger {
    /// A logger over a copy of `callbacks`. Problems (warning, discard, error, fatal) are
    /// always logged so a failed call says why even with logging off; `logEvents` and
    /// `logAll` follow `logging_on`.
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: &str, logging_on: bool) -> Self {
        let mut enabled = [true; CATEGORIES.len()];
        enabled[Category::Events as usize] = logging_on;
        enabled[Category::All as usize] = logging_on;
        Self {
            callbacks,
            instance_name: to_cstring(instance_name),
            enabled,
        }
    }

    /// The instance name given at instantiation.
    pub fn instance_name(&self) -> &str {
        self.instance_name.to_str().unwrap_or("?")
    }

    /// `fmi2SetDebugLogging`: no categories means all of them; an unknown name is an error
    /// (nothing is changed then).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), String> {
        if categories.is_empty() {
            self.enabled = [on; CATEGORIES.len()];
            return Ok(());
        }
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            let i = CATEGORIES
                .iter()
                .position(|(n, _)| n == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = CATEGORIES.iter().map(|(n, _)| *n).collect();
                    format!(
                        "unknown log category `{name}` (known: {})",
                        known.join(", ")
                    )
                })?;
            indices.push(i);
        }
        for i in indices {
            self.enabled[i] = on;
        }
        Ok(())
    }

    /// Whether messages of `category` reach the importer.
    pub fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize] && self.callbacks.logger.is_some()
    }

    /// Logs `message` under the category of `status`, if enabled.
    pub fn log(&self, status: Fmi2Status, message: &str) {
        self.log_in(Category::for_status(status), status, message);
    }

    /// Logs `message` under `category`, if enabled.
    pub fn log_in(&self, category: Category, status: Fmi2Status, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let Some(logger) = self.callbacks.logger else {
            return;
        };
        let category = to_cstring(CATEGORIES[category as usize].0);
        let message = to_cstring(message);
        // SAFETY: the importer's logger takes (env, name, status, category, format, ...);
        // every string is NUL-terminated and outlives the call, and the format "%s" consumes
        // exactly the one char* passed after it.
        unsafe {
            logger(
                self.callbacks.component_environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr() as *const c_char,
            );
        }
    }
}

/// A C string of `s`, with interior NULs (which C would truncate at) shown as `\0`.
pub fn to_cstring(s: &str) -> CString {
    CString::new(s.replace('\0', "\\0")).expect("NULs were replaced")
}
