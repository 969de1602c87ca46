//! Running a study's cases in parallel: a rayon pool of `jobs` threads, each case in its own
//! master and FMU instance (the FMU's library is loaded once per process and shared), rows
//! streamed to the result file as cases finish, a progress report, shards, resume, interrupt.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::case::{error_row, run_case, CaseControl, CaseOutcome};
use super::output::{self, Row};
use super::study::Study;
use super::value::CaseValue;
use crate::error::MasterError;

/// Shard `index` of `count`: the cases whose position modulo `count` is `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard number.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `K/N` (0 ≤ K < N).
    pub fn parse(text: &str) -> Result<Self, String> {
        let (k, n) = text
            .split_once('/')
            .ok_or_else(|| format!("shard '{text}' must read K/N, e.g. 0/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("shard '{text}': K is not a number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("shard '{text}': N is not a number"))?;
        if n == 0 || k >= n {
            return Err(format!("shard '{text}': need 0 ≤ K < N"));
        }
        Ok(Self { index: k, count: n })
    }

    /// The shard of a Slurm array task (`SLURM_ARRAY_TASK_ID` minus `SLURM_ARRAY_TASK_MIN`,
    /// of `SLURM_ARRAY_TASK_COUNT`), if this process is one.
    pub fn from_slurm_env() -> Result<Option<Self>, String> {
        let var = |n: &str| std::env::var(n).ok();
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT"))
        else {
            return Ok(None);
        };
        let num = |n: &str, v: &str| {
            v.trim()
                .parse::<usize>()
                .map_err(|_| format!("{n}='{v}' is not a number"))
        };
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(m) => num("SLURM_ARRAY_TASK_MIN", &m)?,
            None => 0,
        };
        let count = num("SLURM_ARRAY_TASK_COUNT", &count)?;
        let index = id.checked_sub(min).filter(|&k| k < count).ok_or_else(|| {
            format!(
                "Slurm array task {id} (min {min}, count {count}) is not a shard: use --array=0-{}",
                count.saturating_sub(1)
            )
        })?;
        Ok(Some(Self { index, count }))
    }

    /// Does case `i` belong to this shard?
    pub fn holds(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// How a sweep runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Threads [default: every core; one if the FMU can be instantiated only once per process].
    pub jobs: Option<usize>,
    /// Run only this shard's cases.
    pub shard: Option<Shard>,
    /// The result file (a shard's file for a shard); `None`: results only in memory.
    pub out: Option<PathBuf>,
    /// Ignore (and overwrite) rows already in the result file.
    pub restart: bool,
    /// Run again the cases whose row in the file has an error.
    pub retry_failed: bool,
    /// Show progress on stderr (a bar on a terminal, a line now and then otherwise).
    pub progress: bool,
    /// Without a terminal (a log file, a Slurm job): at most one progress line per this
    /// interval [default: 10 s; zero: a line per finished case].
    pub progress_interval: Duration,
    /// Print the mission scripts' messages, labelled by case.
    pub verbose: bool,
    /// Set it (e.g. on Ctrl-C) to stop: running cases stop at their next communication point
    /// and leave no row; finished rows stay in the file.
    pub interrupt: Arc<AtomicBool>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            jobs: None,
            shard: None,
            out: None,
            restart: false,
            retry_failed: false,
            progress: false,
            progress_interval: Duration::from_secs(10),
            verbose: false,
            interrupt: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// What a sweep did.
#[derive(Clone, Debug)]
pub struct SweepOutcome {
    /// The result file's header.
    pub header: Vec<String>,
    /// The rows of the cases run (this shard's), in case order, including those found in the
    /// file from an earlier run.
    pub rows: Vec<Row>,
    /// Rows taken from the result file instead of being run again.
    pub resumed: usize,
    /// Cases run now.
    pub ran: usize,
    /// Rows with an error.
    pub failed: usize,
    /// The sweep was interrupted: some cases have no row yet.
    pub interrupted: bool,
    /// Threads used.
    pub jobs: usize,
    /// Wall time of the cases run now.
    pub elapsed: Duration,
}

impl SweepOutcome {
    /// The cell of `column` in the row of case `case`, if both exist.
    pub fn cell(&self, case: usize, column: &str) -> Option<&str> {
        let j = self.header.iter().position(|h| h == column)?;
        let row = self.rows.iter().find(|r| r.case == case)?;
        row.cells.get(j).map(String::as_str)
    }

    /// The cell as a number (`None` when empty or not a number).
    pub fn number(&self, case: usize, column: &str) -> Option<f64> {
        self.cell(case, column)?.parse().ok()
    }
}

/// Runs `study` (or its shard) with `opts`; see [`crate::sweep`].
pub fn run(study: &Study, opts: &SweepOptions) -> Result<SweepOutcome, MasterError> {
    let header = output::header(study);
    let keys: HashMap<&str, usize> = study
        .cases
        .iter()
        .map(|c| (c.key.as_str(), c.index))
        .collect();
    let mine = |i: usize| opts.shard.is_none_or(|s| s.holds(i));
    let (mut kept, appender) = match &opts.out {
        Some(path) => {
            let (kept, app) = output::open(path, &header, &keys, opts.restart)?;
            (kept, Some(app))
        }
        None => (Vec::new(), None),
    };
    if opts.retry_failed {
        kept.retain(|r| r.error().is_empty());
        if let Some(path) = &opts.out {
            output::write_sorted(path, &header, &mut kept)?;
        }
    }
    let done: std::collections::HashSet<usize> = kept.iter().map(|r| r.case).collect();
    let todo: Vec<usize> = (0..study.cases.len())
        .filter(|&i| mine(i) && !done.contains(&i))
        .collect();
    let jobs = jobs(study, opts);
    let progress = Progress::new(
        todo.len(),
        kept.len(),
        opts.progress.then_some(opts.progress_interval),
    );
    let appender = Mutex::new(appender);
    let fresh = Mutex::new(Vec::with_capacity(todo.len()));
    let write_error = Mutex::new(None);
    let ctl = CaseControl {
        interrupt: &opts.interrupt,
        verbose: opts.verbose,
    };
    let started = Instant::now();
    let work = |&i: &usize| {
        if opts.interrupt.load(Ordering::Relaxed) {
            return;
        }
        let Some(row) = case_row(study, i, &ctl) else {
            return;
        };
        let failed = !row.error().is_empty();
        if let Some(app) = lock(&appender).as_mut() {
            if let Err(e) = app.append(&row) {
                lock(&write_error).get_or_insert(e);
                opts.interrupt.store(true, Ordering::Relaxed);
            }
        }
        lock(&fresh).push(row);
        progress.done(failed);
    };
    if jobs == 1 {
        // On the caller's thread: no pool to start, and its expression engine is kept
        // between sweeps (a library caller running many small studies).
        todo.iter().for_each(work);
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .thread_name(|i| format!("sweep-{i}"))
            .build()
            .map_err(|e| MasterError::Config(format!("cannot start {jobs} threads: {e}")))?;
        pool.install(|| todo.par_iter().with_max_len(1).for_each(work));
    }
    progress.finish();
    if let Some(e) = lock(&write_error).take() {
        return Err(e);
    }
    let fresh = fresh.into_inner().unwrap_or_else(|p| p.into_inner());
    let ran = fresh.len();
    let interrupted = ran < todo.len();
    let mut all = kept.clone();
    all.extend(fresh);
    if let (Some(path), false) = (&opts.out, interrupted) {
        output::write_sorted(path, &header, &mut all)?;
    }
    let mut rows: Vec<Row> = all.into_iter().filter(|r| mine(r.case)).collect();
    rows.sort_by_key(|r| r.case);
    let failed = rows.iter().filter(|r| !r.error().is_empty()).count();
    Ok(SweepOutcome {
        header,
        resumed: kept.iter().filter(|r| mine(r.case)).count(),
        rows,
        ran,
        failed,
        interrupted,
        jobs,
        elapsed: started.elapsed(),
    })
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Threads for the sweep: as asked (at most one per case), else every core; one when the FMU
/// declares `canBeInstantiatedOnlyOncePerProcess` (it runs its cases one after another in
/// this process: use shards in separate processes to run them side by side).
fn jobs(study: &Study, opts: &SweepOptions) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let asked = opts.jobs.unwrap_or(cores).max(1);
    if study
        .model_description()
        .co_simulation
        .can_be_instantiated_only_once_per_process
    {
        return 1;
    }
    asked.min(study.cases.len().max(1))
}

/// The full row of case `i`, or `None` if it was interrupted. A panic inside the case (a bug,
/// not an FMU error: those are results) becomes the row's error.
fn case_row(study: &Study, i: usize, ctl: &CaseControl<'_>) -> Option<Row> {
    let outcome =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_case(study, i, ctl)));
    let results = match outcome {
        Ok(CaseOutcome::Done(cells)) => cells,
        Ok(CaseOutcome::Interrupted) => return None,
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            error_row(study, &format!("internal error (please report): {what}"))
        }
    };
    let case = &study.cases[i];
    let mut cells = Vec::with_capacity(2 + case.values.len() + results.len());
    cells.push(i.to_string());
    cells.extend(case.values.iter().map(CaseValue::to_cell));
    cells.extend(results);
    cells.push(case.key.clone());
    Some(Row { case: i, cells })
}

/// Cases done, failures and the time left, on stderr: an indicatif bar on a terminal (not in
/// CI), else a line at most once per interval (log files, Slurm jobs).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    /// Without a terminal: the interval between lines.
    lines: Option<Duration>,
    total: usize,
    done: AtomicUsize,
    failed: AtomicUsize,
    started: Instant,
    last_line: Mutex<Instant>,
}

impl Progress {
    /// Progress over `total` cases to run; `interval`: shown (lines at most this often
    /// without a terminal), `None`: silent.
    fn new(total: usize, resumed: usize, interval: Option<Duration>) -> Self {
        let enabled = interval.is_some();
        let terminal = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
        let bar = (enabled && terminal && total > 0).then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases, {msg}, {elapsed} elapsed, ~{eta} left",
            ) {
                bar.set_style(style);
            }
            bar.set_message("0 failed");
            bar
        });
        if enabled && resumed > 0 {
            eprintln!("trrex sweep: {resumed} cases already in the result file, {total} to run");
        }
        Self {
            bar,
            lines: interval.filter(|_| !terminal),
            total,
            done: AtomicUsize::new(0),
            failed: AtomicUsize::new(0),
            started: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        }
    }

    fn done(&self, failed: bool) {
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        let f = self.failed.fetch_add(failed as usize, Ordering::Relaxed) + failed as usize;
        if let Some(bar) = &self.bar {
            bar.set_message(format!("{f} failed"));
            bar.inc(1);
        }
        if let Some(interval) = self.lines {
            let mut last = lock(&self.last_line);
            if n < self.total && last.elapsed() >= interval {
                *last = Instant::now();
                let t = self.started.elapsed().as_secs_f64();
                let left = t / n as f64 * (self.total - n) as f64;
                eprintln!(
                    "trrex sweep: {n}/{} cases, {f} failed, {t:.0} s elapsed, ~{left:.0} s left",
                    self.total
                );
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_cases() {
        let s = Shard::parse("1/3").unwrap();
        assert_eq!((0..7).filter(|&i| s.holds(i)).collect::<Vec<_>>(), [1, 4]);
        assert!(Shard::parse("3/3").is_err());
        assert!(Shard::parse("1").is_err());
        assert!(Shard::parse("a/2").is_err());
    }
}
