//! `cargo xtask test` — every test, in the order a failure is cheapest to see: formatting,
//! lints, the Python environment, packaging the FMUs, the workspace tests, conformance, then
//! the fuzz harnesses with fixed seeds (docs/RELIABILITY.md).

use crate::workspace::{cargo, run as run_cmd};

/// Options of `cargo xtask test`.
#[derive(clap::Args)]
pub struct Args {
    /// Skip `cargo fmt --check` and clippy (quicker local loops).
    #[arg(long)]
    pub no_lint: bool,
    /// Also run `cargo xtask slurm` (installs Slurm with apt if missing: needs root; not in CI).
    #[arg(long)]
    pub slurm: bool,
}

/// Runs every test; fails on the first failing stage.
fn run_all(args: &Args) -> anyhow::Result<()> {
    if !args.no_lint {
        stage("format", || {
            run_cmd(cargo().args(["fmt", "--all", "--check"]))
        })?;
        stage("clippy", || {
            run_cmd(cargo().args([
                "clippy",
                "--workspace",
                "--all-targets",
                "--",
                "-D",
                "warnings",
            ]))
        })?;
    }
    stage("python venv", || crate::python::ensure_venv().map(|_| ()))?;
    stage("package FMUs", || {
        crate::fmu::run(&Default::default()).map(|_| ())
    })?;
    stage("cargo test", || {
        run_cmd(cargo().args(["test", "--workspace", "--release"]))
    })?;
    stage("conformance", || {
        crate::conformance::run(&Default::default())
    })?;
    stage("fuzz", crate::fuzz::ci)?;
    if args.slurm {
        stage("slurm", || crate::slurm::run(&Default::default()))?;
    }
    println!("xtask test: all stages passed");
    Ok(())
}

/// Alias kept for `main`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    run_all(args)
}

fn stage(name: &str, f: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<()> {
    eprintln!("== xtask test: {name}");
    let t = std::time::Instant::now();
    f().map_err(|e| e.context(format!("stage `{name}` failed")))?;
    eprintln!(
        "== xtask test: {name} ok ({:.1} s)",
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
