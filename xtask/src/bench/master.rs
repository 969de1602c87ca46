//! Master benchmarks: the co-simulation master's own cost per communication step against
//! FMPy's on the same FMU, stop time and step, and the cost of a rhai `on_step` callback.
//!
//! # What is measured, and how the FMU's own time is taken out
//! The FMU is a trivial one (`runtime/tests/support/integrator.c`: y' = k·u, a few flops per
//! step), so nearly all the time is the tool's. Three loops run over the same N steps:
//!
//! 1. **baseline**: a C harness (`master_harness.c`) that dlopens the FMU's library and makes
//!    only the FMI calls a master must make per step (`fmi2DoStep`, then get every output);
//! 2. `trrex simulate` (writes every output to CSV at every step);
//! 3. `fmpy simulate` with `--output-interval` = step (records every output at every step).
//!
//! Each tool is also run for a single step; the difference of the two wall times divided by
//! N − 1 is its cost per step without process start-up (Python imports, FMU extraction). The
//! **overhead** of a tool is that per-step cost minus the baseline's: everything it does
//! besides calling the FMU. Targets: FMPy's overhead ≥ 50 × trrex's, and trrex's cost per step
//! ≤ 20 × the bare C loop's.
//!
//! The rhai callback cost is `trrex run` with a small `on_step` (one `sim.get`, one
//! `sim.set`) minus `trrex simulate` on the same FMU and steps (target < 1 µs per step), the
//! median over the rounds of the group (each round's value is the difference of that round's
//! two per-step costs).
//!
//! All numbers come from one `cargo xtask bench` run: the group's rounds interleave the
//! baseline and the tools, the table gives each tool's wall time as a ratio to the baseline's,
//! and the counters give the start-up-free costs per step and the two figures of merit
//! (computed from the same round's measurements).

use std::cell::{OnceCell, RefCell};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::rc::Rc;
use std::time::Instant;

use anyhow::{bail, Context};

use super::{Case, Extra, Group, Registry};
use crate::workspace;

/// The baseline harness, compiled with the system C compiler.
const HARNESS_C: &str = include_str!("master_harness.c");
/// Value references of the integrator FMU (see its modelDescription.xml).
const U_VR: &str = "1";
const REAL_OUTPUT_VRS: &str = "2";
const INT_OUTPUT_VRS: &str = "0";
const BOOL_OUTPUT_VRS: &str = "0";

/// The mission used to price a callback: read an output, write an input.
const CALLBACK_SCRIPT: &str = r#"
fn on_step(sim) {
    sim.set("u", 1.0 + 0.0 * sim.get("y"));
}
"#;

/// Communication steps of the long runs (1 ms steps: 100 s of simulated time).
const STEPS: u64 = 100_000;
/// Communication step, s.
const STEP_SIZE: f64 = 1e-3;

/// Adds the master benchmarks: one group, baseline the bare FMI loop.
pub fn register(reg: &mut Registry) {
    let shared = Rc::new(Shared::default());
    let case = |name: &str, tool: Tool| {
        let shared = shared.clone();
        Case::new(name, move || shared.measure(tool))
    };
    reg.add(
        Group::new(
            &format!("master: {STEPS} steps of {STEP_SIZE} s, trivial FMU"),
            case("baseline: bare FMI loop in C", Tool::Baseline),
        )
        .case(case("trrex simulate", Tool::TrrexSimulate))
        .case(case(
            "trrex run, rhai on_step (1 get, 1 set)",
            Tool::TrrexRun,
        ))
        .case(case("fmpy simulate", Tool::Fmpy)),
    );
}

/// The programs of one measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Tool {
    Baseline,
    TrrexSimulate,
    TrrexRun,
    Fmpy,
}

/// What the cases share: the built artefacts (made on first use, so registering costs
/// nothing when another group is selected) and the latest per-step costs of this round.
#[derive(Default)]
struct Shared {
    setup: OnceCell<Setup>,
    /// Latest cost per step of each tool, ns (start-up removed), by `Tool as usize`.
    per_step: RefCell<[f64; 4]>,
    /// rhai callback cost of every round so far, ns: the reported figure is their median
    /// (one round's difference of two noisy per-step costs swings by tens of percent).
    callbacks: RefCell<Vec<f64>>,
}

struct Setup {
    trrex: PathBuf,
    fmu: Integrator,
    harness: PathBuf,
    script: PathBuf,
    out: PathBuf,
}

impl Shared {
    fn setup(&self) -> anyhow::Result<&Setup> {
        if let Some(s) = self.setup.get() {
            return Ok(s);
        }
        let dir = workspace::target().join("bench").join("master");
        std::fs::create_dir_all(&dir)?;
        let python = crate::python::ensure_venv()?;
        let trrex = workspace::build_trrex()?;
        let fmu = Integrator::build(&dir, &python)?;
        let harness = compile(
            &dir.join("master_harness.c"),
            HARNESS_C,
            &dir.join("harness"),
            &[],
        )?;
        let script = dir.join("callback.rhai");
        std::fs::write(&script, CALLBACK_SCRIPT)?;
        let out = dir.join("out.csv");
        Ok(self.setup.get_or_init(|| Setup {
            trrex,
            fmu,
            harness,
            script,
            out,
        }))
    }

    /// One complete run of `tool` (N steps and, to remove start-up, 1 step); the counters
    /// give its cost per step, its overhead over the baseline of this round, and the derived
    /// figures of merit.
    fn measure(&self, tool: Tool) -> anyhow::Result<Extra> {
        let s = self.setup()?;
        let (n, h) = (STEPS, STEP_SIZE);
        let ns = match tool {
            Tool::Baseline => s.fmu.baseline(&s.harness, n, h)?,
            Tool::TrrexSimulate => {
                per_step(n, |k| trrex_simulate(&s.trrex, &s.fmu.path, k, h, &s.out))?
            }
            Tool::TrrexRun => per_step(n, |k| {
                trrex_run(&s.trrex, &s.script, &s.fmu.path, k, h, &s.out)
            })?,
            Tool::Fmpy => per_step(n, |k| fmpy_simulate(&s.fmu.path, k, h, &s.out))?,
        };
        let mut latest = self.per_step.borrow_mut();
        latest[tool as usize] = ns;
        let base = latest[Tool::Baseline as usize];
        let mut extra = Extra::new().with("ns/step", round1(ns));
        if tool != Tool::Baseline {
            extra = extra.with("overhead ns/step", round1(ns - base));
        }
        match tool {
            Tool::TrrexRun => {
                let mut rounds = self.callbacks.borrow_mut();
                rounds.push(ns - latest[Tool::TrrexSimulate as usize]);
                let callback = median(&rounds);
                extra = extra.with("rhai callback us (target < 1)", round3(callback / 1e3));
            }
            Tool::Fmpy => {
                let trrex = (latest[Tool::TrrexSimulate as usize] - base).max(1.0);
                let ratio = (ns - base) / trrex;
                extra = extra.with("overhead fmpy/trrex (target >= 50)", round1(ratio));
            }
            Tool::TrrexSimulate => {
                let ratio = ns / base.max(1e-3);
                extra = extra.with("per step trrex/bare C (target <= 20)", round1(ratio));
            }
            Tool::Baseline => {}
        }
        Ok(extra)
    }
}

/// Median of a non-empty sample.
fn median(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        (v[m - 1] + v[m]) / 2.0
    }
}

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// Cost per step of a tool without its start-up, ns: (T(n) − T(1)) / (n − 1).
fn per_step(n: u64, cmd: impl Fn(u64) -> Command) -> anyhow::Result<f64> {
    let long = wall(&mut cmd(n))?;
    let short = wall(&mut cmd(1))?;
    Ok((long - short).max(0.0) / (n - 1) as f64 * 1e9)
}

/// Wall time of a command, s (fails with its output if it fails).
fn wall(cmd: &mut Command) -> anyhow::Result<f64> {
    let start = Instant::now();
    let out = cmd
        .output()
        .with_context(|| format!("cannot start {cmd:?}"))?;
    let secs = start.elapsed().as_secs_f64();
    if !out.status.success() {
        bail!(
            "{cmd:?} failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    Ok(secs)
}

/// `cc -O2` of `source` (written to `src`) into `out`.
fn compile(src: &Path, source: &str, out: &Path, extra: &[&str]) -> anyhow::Result<PathBuf> {
    std::fs::write(src, source)?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    workspace::run(
        Command::new(cc)
            .args(["-O2", "-o"])
            .arg(out)
            .arg(src)
            .args(extra)
            .arg("-ldl"),
    )?;
    Ok(out.to_path_buf())
}

/// The trivial FMU: the runtime tests' integrator, packaged here.
struct Integrator {
    path: PathBuf,
    library: PathBuf,
    guid: String,
    resources: String,
}

impl Integrator {
    fn build(dir: &Path, python: &Path) -> anyhow::Result<Self> {
        let support = workspace::root().join("runtime/tests/support");
        let c = std::fs::read_to_string(support.join("integrator.c"))
            .context("the integrator test FMU source (runtime/tests/support/integrator.c)")?;
        let xml = std::fs::read_to_string(support.join("integrator.xml"))?;
        let guid = xml
            .split("guid=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .context("no guid in integrator.xml")?
            .to_owned();
        let stage = dir.join("integrator");
        let bin_dir = stage.join("binaries/linux64");
        std::fs::create_dir_all(&bin_dir)?;
        std::fs::create_dir_all(stage.join("resources"))?;
        std::fs::write(stage.join("modelDescription.xml"), &xml)?;
        let library = bin_dir.join("integrator.so");
        compile(
            &dir.join("integrator.c"),
            &c,
            &library,
            &["-shared", "-fPIC"],
        )?;
        let path = dir.join("integrator.fmu");
        // Zipped with Python's standard library (the venv is there anyway for FMPy).
        workspace::run(
            Command::new(python)
                .arg("-c")
                .arg(
                    "import os,sys,zipfile\n\
                     src,dst=sys.argv[1],sys.argv[2]\n\
                     with zipfile.ZipFile(dst,'w',zipfile.ZIP_DEFLATED) as z:\n\
                     \x20for r,_,fs in os.walk(src):\n\
                     \x20\x20for f in fs:\n\
                     \x20\x20\x20p=os.path.join(r,f); z.write(p,os.path.relpath(p,src))\n",
                )
                .arg(&stage)
                .arg(&path),
        )?;
        let resources = format!("file://{}", stage.join("resources").display());
        Ok(Self {
            path,
            library,
            guid,
            resources,
        })
    }

    /// ns per step of the bare FMI loop.
    fn baseline(&self, harness: &Path, steps: u64, h: f64) -> anyhow::Result<f64> {
        let out = Command::new(harness)
            .arg(&self.library)
            .arg(&self.guid)
            .arg(&self.resources)
            .arg(steps.to_string())
            .arg(h.to_string())
            .args([U_VR, REAL_OUTPUT_VRS, INT_OUTPUT_VRS, BOOL_OUTPUT_VRS])
            .output()
            .context("running the baseline harness")?;
        anyhow::ensure!(
            out.status.success(),
            "baseline harness failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Ok(String::from_utf8_lossy(&out.stdout).trim().parse()?)
    }
}

fn stop_time(steps: u64, h: f64) -> String {
    format!("{}", steps as f64 * h)
}

fn trrex_simulate(trrex: &Path, fmu: &Path, steps: u64, h: f64, out: &Path) -> Command {
    let mut c = Command::new(trrex);
    c.arg("simulate")
        .arg(fmu)
        .args([
            "--stop-time",
            &stop_time(steps, h),
            "--step",
            &h.to_string(),
        ])
        .args(["--param", "u=1"])
        .arg("--out")
        .arg(out);
    c
}

fn trrex_run(trrex: &Path, script: &Path, fmu: &Path, steps: u64, h: f64, out: &Path) -> Command {
    let mut c = Command::new(trrex);
    c.arg("run")
        .arg(script)
        .arg("--fmu")
        .arg(fmu)
        .args([
            "--stop-time",
            &stop_time(steps, h),
            "--step",
            &h.to_string(),
        ])
        .args(["--param", "u=1"])
        .arg("--out")
        .arg(out);
    c
}

fn fmpy_simulate(fmu: &Path, steps: u64, h: f64, out: &Path) -> Command {
    let mut c = Command::new(crate::python::venv_bin("fmpy"));
    c.arg("simulate")
        .arg(fmu)
        .args(["--stop-time", &stop_time(steps, h)])
        .args(["--step-size", &h.to_string()])
        .args(["--output-interval", &h.to_string()])
        .args(["--start-values", "u", "1"])
        .arg("--output-file")
        .arg(out);
    c
}
