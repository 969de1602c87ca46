//! `trrex sweep --isolate` (or `[study] isolate = true`): each case runs in a child process,
//! `trrex sweep <study.toml> --isolated-case N --isolated-out FILE`, so an FMU that crashes
//! (or hangs inside a call past the study's timeout) ends that case only: its row holds the
//! error and the study goes on.
//!
//! The child loads the same study file, runs case N exactly as an in-process sweep would
//! ([`super::case::run_case`]: its search, metrics and errors are computed there) and writes
//! the result cells to FILE as one CSV record; its exit code says how it ended (0: cells
//! written, 130: interrupted, no row). Before each simulation run it prints [`HEARTBEAT`] on
//! its stdout: the parent gives every run the study's timeout plus
//! [`crate::isolate::GRACE`] from its heartbeat before it kills the child (a run stops by
//! itself at the first communication point past the timeout; one that does not is stuck in an
//! FMU call). Without a timeout a hanging FMU hangs its case, as in-process.
//!
//! Cost: a process per case, which loads the study and extracts the FMU again (tens of ms);
//! the rows are those of an in-process sweep, byte for byte, for every case that does not
//! crash.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use super::case::{error_row, result_width, run_case, CaseControl, CaseOutcome};
use super::study::Study;
use crate::error::MasterError;
use crate::isolate::{self, ChildEnd, GRACE};

/// The line an isolated case prints on its stdout before each simulation run.
pub const HEARTBEAT: &str = "\u{1e}trrex-sweep-isolated: run starts";

/// Set in the child: [`run_starts`] prints the heartbeat.
static CHILD: AtomicBool = AtomicBool::new(false);

/// Called before every simulation run of a case: in an isolated child, tells the parent.
pub fn run_starts() {
    if CHILD.load(Ordering::Relaxed) {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{HEARTBEAT}");
        let _ = out.flush();
    }
}

/// The child's side: runs case `index` of `study` and writes its cells to `out`; the exit code.
pub fn serve(
    mut study: Study,
    index: usize,
    out: &Path,
    ctl: &CaseControl<'_>,
) -> Result<i32, MasterError> {
    if index >= study.cases.len() {
        return Err(MasterError::Config(format!(
            "--isolated-case {index}: the study has {} cases",
            study.cases.len()
        )));
    }
    study.isolate = false;
    CHILD.store(true, Ordering::Relaxed);
    let cells = match run_case(&study, index, ctl) {
        CaseOutcome::Done(cells) => cells,
        CaseOutcome::Interrupted => return Ok(130),
    };
    let mut w = csv::Writer::from_path(out)
        .map_err(|e| MasterError::Results(format!("cannot create {}: {e}", out.display())))?;
    w.write_record(&cells)
        .and_then(|()| w.flush().map_err(csv::Error::from))
        .map_err(|e| MasterError::Results(format!("writing {}: {e}", out.display())))?;
    Ok(0)
}

/// The parent's side: case `index` run in a child process; a crash, a kill or a child that
/// could not run becomes the row's error.
pub fn run_isolated(study: &Study, index: usize, ctl: &CaseControl<'_>) -> CaseOutcome {
    match child_case(study, index, ctl) {
        Ok(outcome) => outcome,
        Err(e) => CaseOutcome::Done(error_row(study, &e.to_string())),
    }
}

fn child_case(
    study: &Study,
    index: usize,
    ctl: &CaseControl<'_>,
) -> Result<CaseOutcome, MasterError> {
    let path = study.path.as_ref().ok_or_else(|| {
        MasterError::Config("isolate: only a study read from a file can run isolated".into())
    })?;
    let dir = tempfile::tempdir()
        .map_err(|e| MasterError::Config(format!("isolate: no temporary folder: {e}")))?;
    let cells_file = dir.path().join("cells.csv");
    let mut cmd = Command::new(isolate::trrex_exe()?);
    cmd.arg("sweep")
        .arg(path)
        .arg("--isolated-case")
        .arg(index.to_string())
        .arg("--isolated-out")
        .arg(&cells_file)
        .stdin(Stdio::null())
        .stdout(Stdio::piped());
    if ctl.verbose {
        cmd.arg("--verbose");
    }
    let mut child = cmd
        .spawn()
        .map_err(|e| MasterError::Config(format!("isolate: cannot start trrex: {e}")))?;
    // The child's stdout: heartbeats to the channel, anything else (an FMU's printf) passed on.
    let (beat, beats) = mpsc::channel();
    let stdout = child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if line == HEARTBEAT {
                let _ = beat.send(Instant::now());
            } else {
                println!("{line}");
            }
        }
    });
    let timeout = study.timeout;
    let mut kill_at = timeout.map(|t| Instant::now() + t + GRACE);
    let end = isolate::wait_for(&mut child, || {
        if let (Some(t), Some(at)) = (timeout, beats.try_iter().last()) {
            kill_at = Some(at + t + GRACE);
        }
        kill_at
    });
    let _ = reader.join();
    let end = end?;
    let why = match end {
        ChildEnd::Exited(0) => return read_cells(study, &cells_file).map(CaseOutcome::Done),
        ChildEnd::Exited(130) => return Ok(CaseOutcome::Interrupted),
        ChildEnd::Exited(_) => format!("{} (its messages are on stderr)", end.describe()),
        ChildEnd::Signal(_) => end.describe(),
        ChildEnd::Killed => format!(
            "timeout: the run took more than {} s of wall time and did not stop at a \
             communication point (an FMU call that does not return?): {}",
            timeout.unwrap_or_default().as_secs_f64(),
            end.describe()
        ),
    };
    Ok(CaseOutcome::Done(error_row(study, &why)))
}

/// The cells the child wrote (as many as the header has result columns).
fn read_cells(study: &Study, path: &Path) -> Result<Vec<String>, MasterError> {
    let bad = |e: String| MasterError::Results(format!("isolate: the case's cells: {e}"));
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .map_err(|e| bad(e.to_string()))?;
    let record = r
        .records()
        .next()
        .ok_or_else(|| bad("none written".into()))?
        .map_err(|e| bad(e.to_string()))?;
    let cells: Vec<String> = record.iter().map(str::to_string).collect();
    if cells.len() != result_width(study) {
        return Err(bad(format!(
            "{} cells, the study has {} result columns",
            cells.len(),
            result_width(study)
        )));
    }
    Ok(cells)
}
