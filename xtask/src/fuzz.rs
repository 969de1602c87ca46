//! `cargo xtask fuzz` — the fuzz harnesses of `trrex-fuzz` (docs/RELIABILITY.md), each run in
//! a child process so a crash or a hang of the code under test is reported, with the case that
//! caused it, instead of taking this process down.
//!
//! `cargo xtask test` runs [`ci`]: fixed seeds and counts (10 000 call sequences per shipped
//! FMU, 2 000 importer inputs, 2 000 scripts). `cargo xtask fuzz` runs more, from another seed
//! or for a wall time, and on a crash or hang shrinks the case in child processes.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context};

use crate::workspace::{self, cargo};

/// Options of `cargo xtask fuzz`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Cases per harness (per FMU for the C-API fuzzer).
    #[arg(long, default_value_t = 100_000)]
    pub cases: u64,
    /// Seed (CI uses 1).
    #[arg(long, default_value_t = 2)]
    pub seed: u64,
    /// Stop each harness after this many minutes.
    #[arg(long)]
    pub minutes: Option<f64>,
    /// Only these harnesses: fmu, importer, scripts (all when empty).
    #[arg(long = "only")]
    pub only: Vec<String>,
}

/// Cases of each harness in CI.
pub const CI_FMU_SEQUENCES: u64 = 10_000;
/// Malformed archives and model descriptions in CI.
pub const CI_IMPORTER_CASES: u64 = 2_000;
/// Scripts in CI.
pub const CI_SCRIPTS: u64 = 2_000;

/// The CI run: fixed seed 1 and the counts above.
pub fn ci() -> anyhow::Result<()> {
    run(&Args {
        cases: 0,
        seed: 1,
        minutes: None,
        only: Vec::new(),
    })
}

/// Runs the selected harnesses.
pub fn run(args: &Args) -> anyhow::Result<()> {
    for o in &args.only {
        anyhow::ensure!(
            ["fmu", "importer", "scripts"].contains(&o.as_str()),
            "unknown harness `{o}` (fmu, importer, scripts)"
        );
    }
    let wanted = |h: &str| args.only.is_empty() || args.only.iter().any(|o| o == h);
    let ci = args.cases == 0;
    let count = |ci_count: u64| if ci { ci_count } else { args.cases };
    let bin = build()?;
    let mut failed = Vec::new();
    if wanted("fmu") {
        let fmus: Vec<PathBuf> = crate::fmu::FMUS
            .iter()
            .map(|s| workspace::fmu_dir().join(format!("{}.fmu", s.model_identifier)))
            .collect();
        if let Some(missing) = fmus.iter().find(|p| !p.is_file()) {
            bail!("{} is missing (run `cargo xtask fmu`)", missing.display());
        }
        for fmu in &fmus {
            let mut cmd = Command::new(&bin);
            cmd.arg("fmu").arg(fmu);
            if !harness(cmd, "fmu", count(CI_FMU_SEQUENCES), args, Some(fmu))? {
                failed.push(format!("fmu {}", fmu.display()));
            }
        }
    }
    for (name, ci_count) in [("importer", CI_IMPORTER_CASES), ("scripts", CI_SCRIPTS)] {
        if wanted(name) {
            let mut cmd = Command::new(&bin);
            cmd.arg(name);
            if name == "scripts" {
                let fmu = workspace::fmu_dir().join("trrex_cylinder.fmu");
                cmd.arg("--fmu").arg(fmu);
            }
            if !harness(cmd, name, count(ci_count), args, None)? {
                failed.push(name.to_string());
            }
        }
    }
    anyhow::ensure!(failed.is_empty(), "fuzzing failed: {}", failed.join(", "));
    Ok(())
}

/// `cargo build --release -p trrex-fuzz`; the binary's path.
fn build() -> anyhow::Result<PathBuf> {
    workspace::run(cargo().args([
        "build",
        "--release",
        "-p",
        "trrex-fuzz",
        "--bin",
        "trrex-fuzz",
    ]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| {
            if p.is_absolute() {
                p
            } else {
                workspace::root().join(p)
            }
        })
        .unwrap_or_else(workspace::target);
    Ok(target.join("release").join("trrex-fuzz"))
}

/// Runs one harness; `false` when it reported a failure, crashed or hung.
fn harness(
    mut cmd: Command,
    name: &str,
    cases: u64,
    args: &Args,
    fmu: Option<&PathBuf>,
) -> anyhow::Result<bool> {
    cmd.args([
        "--cases",
        &cases.to_string(),
        "--seed",
        &args.seed.to_string(),
    ]);
    if let Some(m) = args.minutes {
        cmd.args(["--minutes", &m.to_string()]);
    }
    let started = Instant::now();
    let status = cmd
        .current_dir(workspace::root())
        .status()
        .with_context(|| format!("starting {cmd:?}"))?;
    eprintln!(
        "xtask fuzz: {name}: {:.1} s",
        started.elapsed().as_secs_f64()
    );
    if status.success() {
        return Ok(true);
    }
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        // A crash or a hang (the harness aborts itself on a hang): which case?
        // The harness rewrites `<fmu stem | harness>.current` with "seed case" before each case.
        let stem = fmu
            .and_then(|f| f.file_stem())
            .map_or(name.to_string(), |s| s.to_string_lossy().into_owned());
        let current = std::fs::read_to_string(
            workspace::target()
                .join("fuzz")
                .join(format!("{stem}.current")),
        )
        .ok();
        eprintln!("xtask fuzz: {name} died by signal {sig} (seed and case: {current:?})");
        if let (Some(fmu), Some(text)) = (fmu, current) {
            let mut it = text.split_whitespace();
            if let (Some(seed), Some(case)) = (it.next(), it.next()) {
                eprintln!("xtask fuzz: shrinking the crash in child processes");
                let _ = Command::new(cmd.get_program())
                    .args([
                        "shrink-crash",
                        &fmu.to_string_lossy(),
                        "--seed",
                        seed,
                        "--case",
                        case,
                    ])
                    .current_dir(workspace::root())
                    .status();
            }
        }
    }
    Ok(false)
}
