//! Error types of the runtime: one for importing and driving a single FMU ([`FmuError`]),
//! one for the co-simulation master and its supervisors ([`MasterError`]).
//!
//! Every message names the thing that went wrong (zip entry, XML attribute, symbol, variable,
//! FMU instance) so the one-line CLI error is enough to act on.

use std::path::PathBuf;

use trrex_fmi2::types::Fmi2Status;

/// Errors while opening, loading or calling one FMU.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// File-system problem, with the path involved.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not a readable zip archive.
    #[error("{path}: not a valid FMU archive: {reason}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// What the zip reader said.
        reason: String,
    },
    /// A zip entry was refused (unsafe name, link, too large, ...).
    #[error("unsafe FMU archive entry '{entry}': {reason}")]
    UnsafeEntry {
        /// The entry name as stored in the archive.
        entry: String,
        /// Why it was refused.
        reason: String,
    },
    /// The archive as a whole breaks a limit.
    #[error("FMU archive refused: {0}")]
    ArchiveLimit(String),
    /// `modelDescription.xml` is missing or cannot be parsed.
    #[error("modelDescription.xml: {0}")]
    ModelDescription(String),
    /// The shared library cannot be loaded.
    #[error("cannot load FMU binary {path}: {reason}")]
    Load {
        /// The library path.
        path: PathBuf,
        /// The loader's message.
        reason: String,
    },
    /// A required `fmi2*` symbol is not exported by the binary.
    #[error("FMU binary {path} does not export the required symbol '{symbol}'")]
    MissingSymbol {
        /// The library path.
        path: PathBuf,
        /// The missing function name.
        symbol: String,
    },
    /// `fmi2Instantiate` returned NULL.
    #[error("fmi2Instantiate of '{instance}' failed{}", log_suffix(.log))]
    Instantiate {
        /// Instance name.
        instance: String,
        /// Last messages the FMU logged, if any.
        log: String,
    },
    /// An FMI call returned a status that is not acceptable for it.
    #[error("{function} on '{instance}' returned {}{}", .status.name(), log_suffix(.log))]
    Call {
        /// The FMI function.
        function: &'static str,
        /// Instance name.
        instance: String,
        /// The status it returned.
        status: Fmi2Status,
        /// Last messages the FMU logged, if any.
        log: String,
    },
    /// Misuse detected by the importer before calling the FMU.
    #[error("{0}")]
    Usage(String),
    /// A problem inside an FMU file, with the file named (see [`FmuError::in_fmu`]).
    #[error("{fmu}: {source}")]
    InFmu {
        /// The `.fmu` file.
        fmu: PathBuf,
        /// What is wrong inside it.
        source: Box<FmuError>,
    },
}

impl FmuError {
    /// The error with the `.fmu` file named, as one line a user can act on (found by the
    /// importer fuzzer: a refused entry, a bad model description or a missing symbol did not
    /// say which FMU). Paths inside the temporary extraction `root` are shown relative to it
    /// (`binaries/linux64/x.so`): that folder is gone by the time the user reads them.
    pub fn in_fmu(self, fmu: &std::path::Path, root: Option<&std::path::Path>) -> Self {
        let rel = |p: PathBuf| match root.and_then(|r| p.strip_prefix(r).ok()) {
            Some(r) => r.to_path_buf(),
            None => p,
        };
        let inner = match self {
            // These name the archive already.
            FmuError::Io { ref path, .. } | FmuError::Zip { ref path, .. } if path == fmu => {
                return self
            }
            e @ FmuError::InFmu { .. } => return e,
            FmuError::Load { path, reason } => FmuError::Load {
                path: rel(path),
                reason,
            },
            FmuError::MissingSymbol { path, symbol } => FmuError::MissingSymbol {
                path: rel(path),
                symbol,
            },
            FmuError::Io { path, source } => FmuError::Io {
                path: rel(path),
                source,
            },
            other => other,
        };
        FmuError::InFmu {
            fmu: fmu.to_path_buf(),
            source: Box::new(inner),
        }
    }

    /// The error inside [`FmuError::InFmu`] (itself otherwise).
    pub fn into_inner(self) -> Self {
        match self {
            FmuError::InFmu { source, .. } => source.into_inner(),
            other => other,
        }
    }
}

fn log_suffix(log: &str) -> String {
    if log.is_empty() {
        String::new()
    } else {
        format!(" (FMU log: {log})")
    }
}

/// Errors of the co-simulation master, its configuration and its supervisors.
#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    /// A problem with one FMU.
    #[error(transparent)]
    Fmu(#[from] FmuError),
    /// A variable name that resolves to nothing (or to more than one FMU).
    #[error("unknown variable '{0}'")]
    UnknownVariable(String),
    /// A variable name that exists in several FMUs and needs the `fmu.` prefix.
    #[error("variable '{name}' is ambiguous: it exists in {fmus}; write it as <fmu>.{name}")]
    AmbiguousVariable {
        /// The name as given.
        name: String,
        /// The FMU instances that have it.
        fmus: String,
    },
    /// Access with the wrong type (e.g. `get_real` on a Boolean).
    #[error("variable '{name}' is {actual}, not {expected}")]
    WrongType {
        /// The variable.
        name: String,
        /// The type the access asked for.
        expected: &'static str,
        /// The variable's declared type.
        actual: &'static str,
    },
    /// A write the variable's causality/variability does not allow at this point.
    #[error("cannot set '{name}': {reason}")]
    NotSettable {
        /// The variable.
        name: String,
        /// Why not.
        reason: String,
    },
    /// Invalid master configuration (connections, step size, times, values).
    #[error("{0}")]
    Config(String),
    /// The FMUs kept discarding the step even after halving it.
    #[error("step from t = {time} s discarded by '{instance}'{detail}")]
    StepDiscarded {
        /// Communication time of the failed step, s.
        time: f64,
        /// Instance that discarded.
        instance: String,
        /// Why the step could not be recovered.
        detail: String,
    },
    /// A supervisor (mission script) failed.
    #[error("supervisor: {0}")]
    Supervisor(String),
    /// Writing results failed.
    #[error("results: {0}")]
    Results(String),
}
