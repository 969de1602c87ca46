//! `trrex sweep`: parameter studies of an FMU (optionally driven by a mission script), run in
//! parallel on one machine or as shards of a Slurm array job.
//!
//! # The study file (TOML)
//! ```toml
//! [study]
//! name = "cylinder_peak_speed"                  # default: the file's stem
//! fmu = "../../target/fmu/trrex_cylinder.fmu"   # paths are relative to this file
//! script = "peak_speed.rhai"                    # optional: a mission script runs every case
//! input_file = "actuate.csv"                    # optional: FMPy-format time table of inputs
//! start_time = 0.0                              # default: DefaultExperiment, else 0
//! stop_time = 15.0                              # default: DefaultExperiment, else start + 1
//! step = 0.01                                   # communication step, s
//! timeout = 60                                  # optional: wall-time limit of one run, s
//! record = ["omega", "x", "stalled"]            # what metrics read [default: every output]
//!
//! [parameters]            # values for every case: FMU parameters/inputs of any type, or factors
//! controller = 2
//! actuate = true
//!
//! [cases]                 # blocks combine as a product: csv × zip × grid × random
//! grid = { design = ["A", "B", "C"], surface = [1, 2] }   # first key varies slowest
//! zip = { lx = [0.19, 0.24], ly = [0.036, 0.050] }        # element by element
//! csv = "cases.csv"                                        # header = names, a case per row
//! [cases.random]                                           # Monte Carlo, reproducible
//! samples = 100
//! seed = 7
//! Crr = { uniform = [0.01, 0.05] }   # also normal, lognormal, triangular, integer, choice
//!
//! [derive]                # FMU values computed per case from its values (rhai)
//! parameterSet = '`prototype_${design.to_lower()}.toml,surface${surface}.toml`'
//! beta = 'rad(slope_deg)'
//!
//! [metrics]               # result columns: rhai over the run's recorded values
//! peak_deg_s = 'deg(peak("omega"))'
//! distance_m = 'final("x")'
//! stall_s = 'rise("stalled")'        # first time the Boolean is true; empty if never
//! laps = 'script("laps")'            # what the mission left in `this.laps`
//!
//! [search]                # optional: per case, the largest/smallest value that works
//! parameter = "slope_deg"
//! goal = "max"            # or "min"
//! start = 0.0             # where it should work
//! step = 1.0              # bracketing step (× growth each time, growth = 1 by default)
//! limit = 10.0
//! resolution = 0.1
//! predicate = 'final("x") > 2.0 && rise("stalled") == ()'
//! on_error = "fail"       # or "false": a failing run counts as "does not work"
//! [search.at_failure]     # metrics of the closest run that did not work
//! why = 'if rise("stalled") != () { "stall" } else { "slip" }'
//! ```
//! A name in `[parameters]` or `[cases]` is an FMU variable (typed by it: Real, Integer,
//! Boolean, String; a wrong type is an error before anything runs) or a *factor*: a study
//! value that only expressions and the mission script see (`case_values()` in the script returns the
//! case's values as a map). A case column named `script` picks the mission script per case.
//! The expression functions are listed in [`expr`]; the result file's columns in [`output`].
//!
//! # Parallel, safe, resumable
//! Cases run on a rayon pool ([`SweepOptions::jobs`]), each in a fresh master and FMU instance
//! (the FMU is extracted and its library loaded once per process). A case whose FMU, script or
//! metric fails, or whose run exceeds the timeout, is a row with its `error`; the others go on.
//! With `isolate = true` in `[study]` (or `trrex sweep --isolate`) each case runs in a child
//! process, so an FMU that crashes, or hangs inside a call past the timeout, is such a row too
//! (see `isolated.rs`).
//! Rows are appended as cases finish and the file is rewritten in case order at the end; running
//! the study again skips the rows already there (matched by `key`: the study's hash and the
//! case's values), so an interrupted sweep resumes where it stopped. The result is the same
//! file, byte for byte, on 1 or N threads, in shards, on Slurm, or resumed.
//!
//! # Library use
//! ```no_run
//! use trrex::sweep::{Study, SweepOptions};
//! let study = Study::from_path("scripts/studies/cylinder_peak_speed.toml".as_ref())?;
//! let outcome = trrex::sweep::run(&study, &SweepOptions::default())?;
//! let peak_b2 = outcome.number(3, "peak_deg_s");
//! # Ok::<(), trrex::error::MasterError>(())
//! ```

mod case;
mod cases;
pub mod cli;
pub mod expr;
mod isolated;
mod location;
pub mod output;
pub mod plot;
mod runner;
mod simulate;
pub mod slurm;
mod study;
mod value;

pub use output::{merge, shard_path, Row};
pub use runner::{run, Shard, SweepOptions, SweepOutcome};
pub use study::{
    Case, Expr, Goal, PlotSettings, ScriptFile, Search, SlurmSettings, Study, SCRIPT_COLUMN,
};
pub use value::CaseValue;
