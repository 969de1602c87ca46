//! `cargo xtask …` — the project's build, packaging, test and benchmark tasks.
//!
//! - `fmu` — build the FMU crates in release and package `target/fmu/<name>.fmu`.
//! - `conformance` — check the packaged FMUs as an importer would (and through FMPy).
//! - `python` — create the project's Python virtual environment (FMPy, pythonfmu) in `target/venv`.
//! - `bench` — benchmarks, reported as ratios against baselines measured in the same run.
//! - `demo` — the main job: package the FMU, run the demo mission, write CSV and a plot.
//! - `test` — every test: fmt, clippy, packaging, `cargo test`, conformance.
//! - `fuzz` — the fuzz harnesses (FMU C API, importer, scripts), longer than in `test`.
//! - `tracked` — the tracked vehicle's 14-DOF drivetrain: modes and a torque-step response.
//! - `slurm` — `trrex sweep` on a one-node Slurm cluster started here (installs Slurm if missing).
//! - `studies` — the spherical TRREx's parametric studies I and II through `trrex sweep`.

mod bench;
mod conformance;
mod demo;
mod fmu;
mod fuzz;
mod python;
mod slurm;
mod studies;
mod test;
mod tracked;
mod trade;
mod workspace;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "cargo xtask", about = "TRREx project tasks")]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Build and package FMUs into target/fmu/.
    Fmu(fmu::Args),
    /// Conformance-test the packaged FMUs (native importer checks and FMPy).
    Conformance(conformance::Args),
    /// Create or update the Python virtual environment in target/venv.
    Python,
    /// Run the benchmarks.
    Bench(bench::Args),
    /// Run the demo mission end to end (main job).
    Demo(demo::Args),
    /// Run every test (what CI runs).
    Test(test::Args),
    /// Fuzz the FMUs' C API, the importer and the script engine (longer than in `test`).
    Fuzz(fuzz::Args),
    /// Lunar rover trade on our own simulations (in process), written to target/trade/simulated/.
    Trade(trade::Args),
    /// Tracked vehicle drivetrain: modal analysis and torque-step response (target/tracked/).
    Tracked(tracked::Args),
    /// Run the example studies on a one-node Slurm cluster started here; compare with local runs.
    Slurm(slurm::Args),
    /// The sphere's parametric studies I and II via trrex sweep (target/studies/).
    Studies(studies::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.task {
        Task::Fmu(a) => fmu::run(&a).map(|_| ()),
        Task::Conformance(a) => conformance::run(&a),
        Task::Python => python::ensure_venv().map(|_| ()),
        Task::Bench(a) => bench::run(&a),
        Task::Demo(a) => demo::run(&a),
        Task::Test(a) => test::run(&a),
        Task::Fuzz(a) => fuzz::run(&a),
        Task::Trade(a) => trade::run(&a),
        Task::Tracked(a) => tracked::run(&a),
        Task::Slurm(a) => slurm::run(&a),
        Task::Studies(a) => studies::run(&a),
    };
    if let Err(e) = result {
        eprintln!("xtask: error: {e:#}");
        std::process::exit(1);
    }
}
