//! The `trrex sweep` command line:
//! `trrex sweep <study.toml> [--out F] [--jobs N] [--shard K/N] [--restart] [--retry-failed]
//! [--plot [F.svg]] [--slurm [--submit] [--shards N]]` and
//! `trrex sweep merge <study.toml> [--out F] [--shards N | FILES…]`.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use clap::{Args, Subcommand};

use super::output::{merge, shard_path};
use super::plot::plot_study;
use super::runner::{run, Shard, SweepOptions};
use super::slurm::{self, JobPaths};
use super::study::Study;
use crate::error::MasterError;

/// `trrex sweep`.
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// Join shard files (see `trrex sweep merge --help`).
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The study file (.toml; see runtime/src/sweep/mod.rs or scripts/studies/README.md).
    #[arg(required = true)]
    pub study: Option<PathBuf>,
    /// Result file [default: <study name>.csv; with --shard, <stem>.shard-K-of-N.csv beside it].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Threads [default: every core, or SLURM_CPUS_PER_TASK inside a Slurm job].
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Run only every N-th case, starting at case K (0-based) [default: from
    /// SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT inside a Slurm array job].
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Discard the rows already in the result file and run every case again.
    #[arg(long)]
    pub restart: bool,
    /// Run again the cases whose row in the result file has an error.
    #[arg(long)]
    pub retry_failed: bool,
    /// Draw the results to an SVG file [default name: the result file's, .svg].
    #[arg(long, num_args = 0..=1, value_name = "FILE.svg")]
    pub plot: Option<Option<PathBuf>>,
    /// Show the mission scripts' messages (labelled by case).
    #[arg(long)]
    pub verbose: bool,
    /// Without a terminal (a log file, a Slurm job): seconds between progress lines
    /// (cases done, failures, time left); 0: a line per finished case.
    #[arg(long, value_name = "SECONDS", default_value_t = 10.0)]
    pub progress_every: f64,
    /// Write a Slurm array job (one task per shard) and a dependent merge job, instead of
    /// running the study here.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: submit both jobs with sbatch.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// With --slurm: number of array tasks (shards) [default: [slurm] tasks, else
    /// min(cases, 8)].
    #[arg(long, requires = "slurm")]
    pub shards: Option<usize>,
    /// With --slurm: one more #SBATCH option for both jobs, e.g. --sbatch=--qos=short
    /// (repeatable).
    #[arg(
        long = "sbatch",
        value_name = "OPTION",
        requires = "slurm",
        allow_hyphen_values = true
    )]
    pub sbatch: Vec<String>,
    /// Run each case in a child process: a case whose FMU crashes (or, with the study's
    /// timeout, hangs inside a call) is a row with its error [default: [study] isolate].
    #[arg(long)]
    pub isolate: bool,
    /// Run only this case, as the isolated child of another `trrex sweep` (set by trrex).
    #[arg(long, hide = true, requires = "isolated_out")]
    pub isolated_case: Option<usize>,
    /// Where the isolated child writes its case's cells (set by trrex).
    #[arg(long, hide = true, requires = "isolated_case")]
    pub isolated_out: Option<PathBuf>,
}

/// Subcommands of `trrex sweep`.
#[derive(Subcommand, Debug)]
pub enum SweepAction {
    /// Join the shard files of a study into the result file a local run writes.
    Merge {
        /// The study file.
        study: PathBuf,
        /// The merged result file [default: <study name>.csv].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Number of shards: merge <out stem>.shard-K-of-N.csv for K = 0..N-1.
        #[arg(long, conflicts_with = "files")]
        shards: Option<usize>,
        /// The shard files (instead of --shards).
        files: Vec<PathBuf>,
    },
}

/// Runs `trrex sweep …`; returns the exit code.
pub fn main(args: SweepArgs) -> Result<i32, MasterError> {
    if let Some(SweepAction::Merge {
        study,
        out,
        shards,
        files,
    }) = args.action
    {
        let study = Study::from_path(&study)?;
        let out = out.unwrap_or_else(|| default_out(&study));
        let files = match shards {
            Some(n) => (0..n).map(|k| shard_path(&out, k, n)).collect(),
            None => files,
        };
        let n = merge(&study, &files, &out)?;
        eprintln!(
            "trrex sweep merge: {n} cases from {} shard files; results: {}",
            files.len(),
            out.display()
        );
        return Ok(0);
    }
    let path = args.study.clone().expect("clap requires the study");
    let mut study = Study::from_path(&path)?;
    if let (Some(case), Some(cells)) = (args.isolated_case, &args.isolated_out) {
        let interrupt = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        crate::cli::install_interrupt_handler(interrupt.clone());
        let ctl = super::case::CaseControl {
            interrupt: &interrupt,
            verbose: args.verbose,
        };
        return super::isolated::serve(study, case, cells, &ctl);
    }
    study.isolate |= args.isolate;
    let out = args.out.clone().unwrap_or_else(|| default_out(&study));
    if args.slurm {
        return slurm_job(&study, &path, &out, &args);
    }
    let shard = match &args.shard {
        Some(text) => Some(Shard::parse(text).map_err(MasterError::Config)?),
        None => Shard::from_slurm_env().map_err(MasterError::Config)?,
    };
    let file = match shard {
        Some(s) => shard_path(&out, s.index, s.count),
        None => out.clone(),
    };
    let jobs = args.jobs.or_else(|| {
        std::env::var("SLURM_CPUS_PER_TASK")
            .ok()
            .and_then(|v| v.parse().ok())
    });
    let opts = SweepOptions {
        jobs,
        shard,
        out: Some(file.clone()),
        restart: args.restart,
        retry_failed: args.retry_failed,
        progress: true,
        progress_interval: std::time::Duration::try_from_secs_f64(args.progress_every).map_err(
            |_| {
                MasterError::Config(format!(
                    "--progress-every {}: expected seconds ≥ 0",
                    args.progress_every
                ))
            },
        )?,
        verbose: args.verbose,
        ..SweepOptions::default()
    };
    crate::cli::install_interrupt_handler(opts.interrupt.clone());
    if study
        .model_description()
        .co_simulation
        .can_be_instantiated_only_once_per_process
    {
        eprintln!(
            "trrex sweep: {} can be instantiated only once per process: its cases run one \
             after another (use --shard in several processes, or --slurm, to run them side by side)",
            study.model_description().model_name
        );
    }
    let outcome = run(&study, &opts)?;
    let interrupted = outcome.interrupted || opts.interrupt.load(Ordering::Relaxed);
    let plotted = match &args.plot {
        Some(p) if !interrupted => {
            let p = p.clone().unwrap_or_else(|| file.with_extension("svg"));
            plot_study(&study, &outcome.header, &outcome.rows, &p)?;
            Some(p)
        }
        _ => None,
    };
    let mut line = format!("trrex sweep: {} cases", outcome.rows.len());
    if let Some(s) = shard {
        line += &format!(" (shard {}/{})", s.index, s.count);
    }
    if outcome.resumed > 0 {
        line += &format!(", {} from the result file", outcome.resumed);
    }
    line += &format!(
        ", {} run on {} thread{} in {:.1} s",
        outcome.ran,
        outcome.jobs,
        if outcome.jobs == 1 { "" } else { "s" },
        outcome.elapsed.as_secs_f64()
    );
    if outcome.failed > 0 {
        line += &format!("; {} failed (see their `error` cell)", outcome.failed);
    }
    line += &format!("; results: {}", file.display());
    if let Some(p) = plotted {
        line += &format!("; plot: {}", p.display());
    }
    eprintln!("{line}");
    if interrupted {
        eprintln!(
            "trrex sweep: interrupted; the finished rows are in {}: run the same command again \
             to resume",
            file.display()
        );
        return Ok(130);
    }
    Ok(0)
}

/// `<study name>.csv` in the current directory.
fn default_out(study: &Study) -> PathBuf {
    PathBuf::from(format!("{}.csv", study.name))
}

fn slurm_job(study: &Study, path: &Path, out: &Path, args: &SweepArgs) -> Result<i32, MasterError> {
    let trrex = std::env::current_exe()
        .map_err(|e| MasterError::Config(format!("cannot find the trrex binary: {e}")))?;
    let job = slurm::write_scripts(
        study,
        &JobPaths {
            trrex: &trrex,
            study: path,
            out,
        },
        args.shards,
        &args.sbatch,
    )?;
    eprintln!(
        "trrex sweep: wrote {} ({} array tasks) and {}",
        job.array.display(),
        job.tasks,
        job.merge.display()
    );
    if args.submit {
        let (array, merge) = slurm::submit(&job)?;
        eprintln!(
            "trrex sweep: submitted array job {array} and merge job {merge} (after every task \
             succeeds); results: {}",
            job.out.display()
        );
        println!("{array} {merge}");
    }
    Ok(0)
}
