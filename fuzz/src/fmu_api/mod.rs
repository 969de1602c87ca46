//! Fuzzing an FMU through its C API, as an importer calls it.
//!
//! A case is a random sequence of up to 48 calls ([`ops::Op`], drawn by [`gen::sequence`])
//! over up to three instances and four saved states, sometimes repeated on 2-4 threads at
//! once. [`exec`] makes the calls and checks each answer against [`oracle`]; a failing
//! sequence is shrunk by proptest to a minimal one, printed as TOML — the format of the crash
//! corpus in `fuzz/corpus/fmu/`, replayed against every FMU before each run (so in every
//! `cargo xtask test`).

pub mod exec;
pub mod gen;
pub mod ops;
pub mod oracle;

use std::path::{Path, PathBuf};

use anyhow::Context;
use trrex::fmi::instance::Fmu;

use crate::cases::{self, Failure, Outcome, Plan};
pub use exec::{Stats, Target, Violation};
pub use ops::{Op, Sequence};

/// Wall time the valid steps of one sequence should cost at most, on average: the simulated
/// time a sequence may ask for is calibrated from it per FMU ([`Subject::calibrate`]). Valid
/// steps beyond are skipped, not called: they are work the FMU must do, and a fuzzer asking
/// a multibody model for a day of simulation would only time itself.
pub const STEP_WALL_BUDGET: std::time::Duration = std::time::Duration::from_millis(2);

/// An opened FMU ready to be fuzzed.
pub struct Subject {
    /// The `.fmu` file.
    pub path: PathBuf,
    /// Extracted and loaded by the `trrex` importer.
    pub fmu: Fmu,
}

impl Subject {
    /// Opens `path` (a packaged `.fmu`).
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let fmu = Fmu::open(path).with_context(|| format!("opening {}", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            fmu,
        })
    }

    /// Its model identifier.
    pub fn name(&self) -> String {
        self.fmu
            .model_description()
            .co_simulation
            .model_identifier
            .clone()
    }

    /// The executor's view of it, allowing `max_sim_time` simulated seconds per sequence.
    pub fn target(&self, max_sim_time: f64) -> Target<'_> {
        Target {
            api: self.fmu.api(),
            md: self.fmu.model_description(),
            resource_uri: self.fmu.resource_location(),
            max_sim_time,
        }
    }

    /// Simulated seconds whose stepping costs about [`STEP_WALL_BUDGET`] (default start
    /// values, steps of 10 ms), between 0.05 s and 20 s: measured once per run, printed with
    /// the summary and in failure notes (pass it back with `--sim-budget` to replay exactly).
    pub fn calibrate(&self) -> f64 {
        let target = self.target(f64::INFINITY);
        let h = 0.01;
        let mut ops = vec![
            Op::Instantiate {
                slot: 0,
                name: ops::Name::Plain,
                kind: 1,
                guid: ops::Guid::Right,
                resources: ops::Resources::Uri,
                callbacks: ops::Callbacks::Full,
                logging_on: false,
            },
            Op::Initialize {
                c: ops::Comp::Slot(0),
                stop: None,
            },
        ];
        ops.extend((0..50).map(|_| Op::DoStep {
            c: ops::Comp::Slot(0),
            at: ops::At::Now,
            h: ops::Step::Raw(h),
            no_set_prior: true,
        }));
        let start = std::time::Instant::now();
        let _ = check(&target, &ops);
        let per_sim_second = start.elapsed().as_secs_f64() / (50.0 * h);
        (STEP_WALL_BUDGET.as_secs_f64() / per_sim_second.max(1e-9)).clamp(0.05, 20.0)
    }
}

/// Runs one sequence; the counts, or what went wrong.
pub fn check(target: &Target<'_>, ops: &[Op]) -> Result<Stats, Violation> {
    exec::run(target, ops).map(|(_, stats)| stats)
}

/// The result of fuzzing one FMU.
pub struct Report {
    /// Cases and time.
    pub outcome: Outcome,
    /// Statuses per function.
    pub stats: Stats,
}

/// Fuzzes `subject` with the plan's cases; the first failure, shrunk.
pub fn fuzz(
    subject: &Subject,
    plan: &Plan,
    sim_budget: f64,
) -> Result<Report, Box<Failure<Vec<Op>>>> {
    let target = subject.target(sim_budget);
    let mut stats = Stats::default();
    let outcome = cases::run(&gen::sequence(), plan, |ops| {
        let s = check(&target, ops).map_err(|v| v.to_string())?;
        stats.merge(&s);
        Ok(())
    })?;
    Ok(Report { outcome, stats })
}

/// Simulated seconds a corpus sequence may ask for (fixed, so a replay is the same on any
/// machine).
pub const REPLAY_SIM_BUDGET: f64 = 5.0;

/// The corpus sequences in `dir` (`*.toml`), sorted by name.
pub fn corpus(dir: &Path) -> anyhow::Result<Vec<(PathBuf, Sequence)>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p)?;
            let seq = Sequence::from_toml(&text).with_context(|| format!("{}", p.display()))?;
            Ok((p, seq))
        })
        .collect()
}

/// Replays every corpus sequence against `subject`; the failures, with their file names.
pub fn replay_corpus(subject: &Subject, dir: &Path) -> anyhow::Result<Vec<String>> {
    let target = subject.target(REPLAY_SIM_BUDGET);
    let mut failures = Vec::new();
    for (path, seq) in corpus(dir)? {
        if let Err(v) = check(&target, &seq.ops) {
            failures.push(format!("{}: {v}", path.display()));
        }
    }
    Ok(failures)
}

/// The summary lines of a report.
pub fn summary(name: &str, r: &Report, sim_budget: f64) -> String {
    let mut s = format!(
        "fmu {name}: {} sequences, {} FMI calls in {:.1} s (simulated-time budget {sim_budget:.3} s \
         per sequence, {} steps beyond it skipped)\n",
        r.outcome.cases,
        r.stats.total(),
        r.outcome.elapsed.as_secs_f64(),
        r.stats.skipped_steps
    );
    for (f, c) in &r.stats.calls {
        s += &format!(
            "  {f:<30} OK {:>7}  Warning {:>5}  Discard {:>6}  Error {:>7}\n",
            c[0], c[1], c[2], c[3]
        );
    }
    s
}
