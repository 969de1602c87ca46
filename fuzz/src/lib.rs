//! # trrex-fuzz — the reliability harnesses
//!
//! - [`fmu_api`]: random call sequences across the 34 FMI 2.0 functions of every shipped FMU,
//!   checked against the standard's state table after every call, shrunk to a minimal
//!   sequence on failure.
//! - [`importer`]: malformed archives and model descriptions, binaries missing symbols, fed
//!   to the `trrex` importer: one clear error each, nothing written outside its temporary
//!   folder, no temporary folder left behind.
//! - [`scripts`]: random and mutated rhai missions against the mission API: a result or a
//!   positioned error, within the limits, never a crash.
//!
//! [`cases`] runs N deterministic cases (proptest strategies and shrinking, one seed per case)
//! and [`child`] runs one case in a child process, so crashes and hangs are reported and
//! shrunk too. `cargo xtask test` runs a fixed number of cases of each with fixed seeds;
//! `cargo xtask fuzz` runs longer. See docs/RELIABILITY.md.

pub mod cases;
pub mod child;
pub mod fmu_api;
pub mod importer;
pub mod scripts;

use std::path::PathBuf;

/// `fuzz/corpus/`: the crash corpus kept as regression tests.
pub fn corpus_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("corpus")
}

/// `target/fuzz/` of the workspace: failures found, the case being run.
pub fn work_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fuzz/ is in the workspace")
        .join("target/fuzz")
}
