//! The co-simulation master: fixed communication step, Jacobi coupling of one or more FMUs,
//! Discard recovery by rollback, and the [`Supervisor`] hook for mission scripts.
//!
//! # Contract with supervisors (mission scripts)
//! A [`Supervisor`] is called once after initialization ([`Supervisor::start`], at the start
//! time), then at every communication point before the FMUs step ([`Supervisor::step`]: at
//! t0, t0 + h, … up to the last point before the stop time), and once at the end
//! ([`Supervisor::finish`], also after a stop or an interrupt, not after an FMU error). It sees
//! the simulation through [`SimAccess`]: variables are resolved once by name into a
//! [`VarRef`], then read and written cheaply every step. Reads are served from a
//! per-communication-point cache (reading an output twice costs one FMI call at most); writes
//! go straight to the FMU and invalidate that FMU's cache.
//!
//! # Where what is
//! - the contract with supervisors: [`VarRef`], [`Control`], [`SimAccess`], [`Supervisor`]
//!   (`supervisor.rs`);
//! - the time grid: [`Experiment`] (`time.rs`);
//! - configuration and connections: [`Master::new`], [`Master::connect`],
//!   [`Master::set_value`], [`Master::record`] and their checks (`config.rs`);
//! - stepping and rollback: [`Master::run`], initialization, the step loop, Discard recovery
//!   (`stepping.rs`);
//! - the value cache: batched reads per communication point, writes (`cache.rs`);
//! - the [`SimAccess`] implementation of [`Master`] (`access.rs`).
//!
//! Variable types are the one [`VarType`] of the FMI C API (Enumeration is an Integer).

mod access;
mod cache;
mod config;
mod stepping;
mod supervisor;
mod time;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use crate::fmi::instance::{Fmu, Instance};
use crate::fmi::model_description::{Value, Variable};

pub use crate::fmi::model_description::VarType;
pub use supervisor::{Control, SimAccess, Supervisor, VarRef};
pub use time::Experiment;

/// Options of the master algorithm.
#[derive(Clone, Copy, Debug)]
pub struct MasterOptions {
    /// Roll every FMU back and redo a discarded step in halves. Off by default: it needs every
    /// FMU's state saved (`fmi2GetFMUstate`) before every step, which for an FMU holding a
    /// whole model costs a copy of it per step, whether or not a step is ever discarded. With
    /// it off, a Discard stops the run with an error that says how to turn it on, and the
    /// FMUs are told with `noSetFMUStatePriorToCurrentPoint` that no earlier state will be
    /// asked back.
    pub retry_discarded: bool,
    /// How many times a discarded step may be halved before the run stops (with
    /// [`MasterOptions::retry_discarded`]).
    pub max_halvings: u32,
    /// Print the FMUs' `fmi2OK` log messages and a trace of the FMI calls too (and
    /// instantiate with `loggingOn`).
    pub verbose: bool,
}

impl Default for MasterOptions {
    fn default() -> Self {
        Self {
            retry_discarded: false,
            max_halvings: 8,
            verbose: false,
        }
    }
}

/// How a run ended (when it did not fail).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Time reached, s.
    pub end_time: f64,
    /// Communication steps completed.
    pub steps: u64,
    /// Steps that were discarded and redone with a halved step.
    pub retried_steps: u64,
    /// Why it ended before the stop time (supervisor, FMU terminated, interrupt), if it did.
    pub stopped: Option<String>,
}

/// Where a master is in its life cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    /// Before [`Master::run`]: connections, start values and columns may change.
    Configuring,
    /// Inside [`Master::run`].
    Running,
    /// After [`Master::run`] returned.
    Finished,
}

/// One FMU instance in the master.
struct Slot {
    name: String,
    instance: Instance,
    fmu: Fmu,
    /// Values read at the current communication point, by variable index.
    cache: cache::ValueCache,
}

impl Slot {
    fn variable(&self, index: usize) -> &Variable {
        &self.fmu.model_description().variables[index]
    }
}

/// A fixed-step Jacobi co-simulation master over one or more FMU instances.
///
/// Life cycle: [`Master::new`] instantiates every FMU and sets up the experiment; then
/// [`Master::connect`], [`Master::set_value`] and [`Master::record`] configure the run;
/// [`Master::run`] initializes, steps to the stop time and terminates.
///
/// # Algorithm
/// At communication point t_k = t0 + k·h (t_n = stop time exactly): the supervisor runs, the
/// connected outputs are copied to their inputs, then every FMU steps from t_k to t_{k+1} with
/// the inputs held (Jacobi: all FMUs see the outputs of t_k). If any FMU discards, the run
/// asked for retries ([`MasterOptions::retry_discarded`]) and all FMUs can get and set their
/// state, all are rolled back to t_k and the interval is redone as two halves (inputs still
/// held), recursively up to [`MasterOptions::max_halvings`] times; otherwise the run stops
/// with an error after the rows already written.
///
/// States are saved before a step only when a Discard can then be retried: saving costs a
/// copy of each FMU's state at every step (for an FMU written in Rust, a clone of its whole
/// model), paid whether or not a step is ever discarded.
pub struct Master {
    /// The FMU instances, in the order given to [`Master::new`].
    slots: Vec<Slot>,
    /// (output, input) pairs, copied at every communication point.
    connections: Vec<(VarRef, VarRef)>,
    /// The values being copied along the connections (kept to reuse its allocation).
    propagated: Vec<Value>,
    /// Start values given before the run, written during initialization.
    pending: Vec<(VarRef, Value)>,
    /// The result columns.
    recorded: Vec<VarRef>,
    /// How a row of them is read (built at the first row; its buffers are reused).
    row_plan: Option<cache::RowPlan>,
    /// Time span and step.
    experiment: Experiment,
    /// Algorithm options.
    options: MasterOptions,
    /// Index of the current communication point.
    k: u64,
    /// Current time, s.
    time: f64,
    /// Life-cycle stage.
    stage: Stage,
    /// Set from outside (Ctrl-C) to stop at the next communication point.
    interrupt: Arc<AtomicBool>,
    /// Steps redone after a Discard.
    retried_steps: u64,
}
