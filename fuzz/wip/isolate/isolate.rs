//! Fault tolerance of `trrex simulate` and `trrex run`: `--timeout SECONDS` and `--isolate`.
//!
//! # `--timeout`
//! The run's wall time, from the start of the command, is checked at every communication point
//! ([`Deadline`], a supervisor around the mission's): past the limit the run stops there, the
//! rows so far are flushed and `trrex` ends with `trrex: error: timeout: …` and exit code 1. A
//! call into an FMU that never returns cannot be ended from inside the process: that needs
//! `--isolate`.
//!
//! # `--isolate`
//! `trrex` starts itself again as a child process with the same arguments (less `--isolate`,
//! plus the hidden [`CHILD_FLAG`]) and waits for it. The child runs the whole simulation —
//! the FMU, the master and the mission — and, being isolated, writes every row to the CSV as
//! soon as the step that produced it is complete ([`FlushEveryRow`]), so a crash loses no
//! completed step. This process never loads an FMU binary (it reads only the model
//! description, for the CSV's default name), so nothing an FMU does can take it down:
//!
//! - the child ends normally (success, an error it reported, Ctrl-C): its exit code is passed
//!   on, its messages went straight to the terminal;
//! - the child dies of a signal (an FMU that segfaults or aborts): the CSV is cut after its
//!   last complete line, and `trrex` prints one line, `trrex: error: the isolated run died of
//!   signal 11 (SIGSEGV) … (results up to t = … s are in …)`, and exits with 1;
//! - the child is still running [`GRACE`] after `--timeout` (stuck inside an FMU call: at a
//!   communication point it would have stopped by itself): it is killed, the CSV cut the same
//!   way, one line `trrex: error: timeout: …`, exit code 1.
//!
//! The parent itself always exits with a code, never by a signal. Ctrl-C reaches the child
//! (same process group), which stops at its next communication point; the parent waits for it.

use std::cell::Cell;
use std::ffi::OsString;
use std::path::Path;
use std::process::Command;
use std::rc::Rc;
use std::time::{Duration, Instant};

use crate::error::MasterError;
use crate::master::{Control, SimAccess, Supervisor};
use crate::results::{Column, ResultSink};

/// The hidden flag that makes `trrex simulate`/`run` the isolated child of another `trrex`.
pub const CHILD_FLAG: &str = "--isolated-child";

/// How long after `--timeout` an isolated child that has not stopped by itself is killed.
pub const GRACE: Duration = Duration::from_secs(2);

/// A supervisor that stops the run at the first communication point past `limit` of wall
/// time (counted from `started`), then hands over to the mission's own supervisor, if any.
pub struct Deadline<'a> {
    inner: Option<&'a mut dyn Supervisor>,
    started: Instant,
    limit: Duration,
    fired: Rc<Cell<Option<f64>>>,
}

impl<'a> Deadline<'a> {
    /// Wraps `inner`.
    pub fn new(inner: Option<&'a mut dyn Supervisor>, started: Instant, limit: Duration) -> Self {
        Self {
            inner,
            started,
            limit,
            fired: Rc::default(),
        }
    }

    /// Where to read, after the run, the communication time at which the limit stopped it.
    pub fn fired(&self) -> Rc<Cell<Option<f64>>> {
        self.fired.clone()
    }

    fn check(&mut self, sim: &dyn SimAccess) -> Option<Control> {
        (self.started.elapsed() > self.limit).then(|| {
            self.fired.set(Some(sim.time()));
            Control::Stop {
                reason: "timeout".into(),
            }
        })
    }
}

impl Supervisor for Deadline<'_> {
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        if let Some(stop) = self.check(sim) {
            return Ok(stop);
        }
        match self.inner.as_deref_mut() {
            Some(s) => s.start(sim),
            None => Ok(Control::Continue),
        }
    }

    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        if let Some(stop) = self.check(sim) {
            return Ok(stop);
        }
        match self.inner.as_deref_mut() {
            Some(s) => s.step(sim),
            None => Ok(Control::Continue),
        }
    }

    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        match self.inner.as_deref_mut() {
            Some(s) => s.finish(sim),
            None => Ok(()),
        }
    }
}

/// The error of a run the deadline stopped at communication time `t`.
pub fn timeout_error(limit: Duration, t: f64) -> MasterError {
    MasterError::Config(format!(
        "timeout: the run took more than {} s of wall time (stopped at t = {t} s)",
        limit.as_secs_f64()
    ))
}

/// A sink that makes every row durable as soon as it is written (the isolated child's CSV).
pub struct FlushEveryRow<'a>(pub &'a mut dyn ResultSink);

impl ResultSink for FlushEveryRow<'_> {
    fn begin(&mut self, columns: &[Column]) -> Result<(), MasterError> {
        self.0.begin(columns)?;
        self.0.flush()
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), MasterError> {
        self.0.row(time, values)?;
        self.0.flush()
    }

    fn flush(&mut self) -> Result<(), MasterError> {
        self.0.flush()
    }
}

/// Runs this `trrex` command again in a child process (see the module documentation) and
/// supervises it; `csv` is the result file the child writes, `timeout` the run's limit.
/// Returns the exit code for this process, or the one-line error of a child that died.
pub fn supervise(csv: Option<&Path>, timeout: Option<Duration>) -> Result<i32, MasterError> {
    let started = Instant::now();
    let exe = std::env::current_exe()
        .map_err(|e| MasterError::Config(format!("--isolate: cannot find the trrex binary: {e}")))?;
    let mut args: Vec<OsString> = std::env::args_os()
        .skip(1)
        .filter(|a| a != "--isolate")
        .collect();
    // After the subcommand (`simulate` or `run`), before any argument the user gave.
    args.insert(1.min(args.len()), CHILD_FLAG.into());
    // Ctrl-C goes to the whole process group: the child stops at its next communication point
    // and flushes; this process only waits for it.
    let _ = ctrlc::set_handler(|| {});
    let mut child = Command::new(&exe)
        .args(&args)
        .spawn()
        .map_err(|e| MasterError::Config(format!("--isolate: cannot start {}: {e}", exe.display())))?;
    let kill_at = timeout.map(|t| started + t + GRACE);
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Some(status),
            Ok(None) => {}
            Err(e) => {
                return Err(MasterError::Config(format!(
                    "--isolate: waiting for the isolated run: {e}"
                )))
            }
        }
        if kill_at.is_some_and(|k| Instant::now() >= k) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let what = match status {
        Some(status) => {
            if let Some(code) = status.code() {
                return Ok(code);
            }
            use std::os::unix::process::ExitStatusExt;
            let sig = status.signal().unwrap_or(0);
            format!(
                "the isolated run died of signal {sig} ({}), most likely in an FMU call",
                signal_name(sig)
            )
        }
        None => format!(
            "timeout: the run took more than {} s of wall time and did not stop at a \
             communication point (an FMU call that does not return?): the isolated run was \
             killed",
            timeout.unwrap_or_default().as_secs_f64()
        ),
    };
    let kept = match csv {
        Some(path) => match keep_complete_rows(path) {
            Ok(Some(t)) => format!(" (results up to t = {t} s are in {})", path.display()),
            Ok(None) => format!(" (no results: {} holds no completed step)", path.display()),
            Err(e) => format!(" ({e})"),
        },
        None => String::new(),
    };
    Err(MasterError::Config(format!("{what}{kept}")))
}

/// Cuts the CSV at `path` after its last complete line (a row the child was writing when it
/// died is dropped); the time of the last row kept, `None` when there is none (no file, or
/// the header only).
pub fn keep_complete_rows(path: &Path) -> Result<Option<f64>, String> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let end = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if end < bytes.len() {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|f| f.set_len(end as u64));
        file.map_err(|e| format!("cannot cut {} after its last row: {e}", path.display()))?;
    }
    // The header's first field is `"time"`, quoted: it reads as no row.
    let text = String::from_utf8_lossy(&bytes[..end]);
    Ok(text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .and_then(|l| l.split(',').next())
        .and_then(|t| t.trim().parse::<f64>().ok()))
}

/// The usual name of signal `sig` on Linux.
fn signal_name(sig: i32) -> &'static str {
    match sig {
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        15 => "SIGTERM",
        _ => "a signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_cut_short_is_dropped_and_the_last_time_read() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.csv");
        std::fs::write(&p, "\"time\",\"y\"\n0,0\n0.1,0.1\n0.2,0.").unwrap();
        assert_eq!(keep_complete_rows(&p).unwrap(), Some(0.1));
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "\"time\",\"y\"\n0,0\n0.1,0.1\n");
        std::fs::write(&p, "\"time\",\"y\"\n").unwrap();
        assert_eq!(keep_complete_rows(&p).unwrap(), None, "the header alone");
        std::fs::write(&p, "\"time\",\"y\"\n0,1\n").unwrap();
        assert_eq!(keep_complete_rows(&p).unwrap(), Some(0.0));
        assert_eq!(keep_complete_rows(&dir.path().join("none.csv")).unwrap(), None);
    }
}
