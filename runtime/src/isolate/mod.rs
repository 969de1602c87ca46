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
//! `trrex` starts itself again as a child process with the same arguments plus the hidden
//! [`CHILD_FLAG`] and waits for it. The child runs the whole simulation —
//! the FMU, the master and the mission — and, being isolated, writes every row to the CSV as
//! soon as the step that produced it is complete ([`KeptRows`]), so a crash loses no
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
use std::process::{Child, Command};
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

/// A sink around the result file that remembers the time of the last row written (the last
/// time kept, for the error of a run that fails) and, in an isolated child, makes every row
/// durable as soon as it is written (a crash then loses no completed step).
pub struct KeptRows<'a> {
    inner: &'a mut dyn ResultSink,
    flush_every_row: bool,
    /// Time of the last row written, s.
    pub last_time: Option<f64>,
}

impl<'a> KeptRows<'a> {
    /// Wraps `inner`; `flush_every_row` for the isolated child.
    pub fn new(inner: &'a mut dyn ResultSink, flush_every_row: bool) -> Self {
        Self {
            inner,
            flush_every_row,
            last_time: None,
        }
    }
}

impl ResultSink for KeptRows<'_> {
    fn begin(&mut self, columns: &[Column]) -> Result<(), MasterError> {
        self.inner.begin(columns)?;
        self.inner.flush()
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), MasterError> {
        self.inner.row(time, values)?;
        self.last_time = Some(time);
        if self.flush_every_row {
            self.inner.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), MasterError> {
        self.inner.flush()
    }
}

/// The note after the error of a failed run whose rows went to `out`: what is kept.
pub fn results_note(last_time: Option<f64>, out: &Path) -> String {
    match last_time {
        Some(t) => format!("(results up to t = {t} s are in {})", out.display()),
        None => format!("(no results: {} holds no row)", out.display()),
    }
}

/// How an isolated child process ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChildEnd {
    /// It exited by itself with this code.
    Exited(i32),
    /// A signal ended it (an FMU that segfaulted or aborted), with this number.
    Signal(i32),
    /// It was still running at its deadline and was killed.
    Killed,
}

impl ChildEnd {
    /// How the child ended, as the start of a sentence (for `Exited`, its exit code).
    pub fn describe(self) -> String {
        match self {
            ChildEnd::Exited(code) => format!("the isolated run exited with code {code}"),
            ChildEnd::Signal(sig) => format!(
                "the isolated run died of signal {sig} ({}), most likely in an FMU call",
                signal_name(sig)
            ),
            ChildEnd::Killed => "the isolated run was killed".into(),
        }
    }
}

/// The `trrex` executable to start as the isolated child: `$TRREX_EXE` if set (a program that
/// uses the library, not the `trrex` binary), else this process's own executable.
pub fn trrex_exe() -> Result<std::path::PathBuf, MasterError> {
    if let Some(exe) = std::env::var_os("TRREX_EXE") {
        return Ok(exe.into());
    }
    std::env::current_exe()
        .map_err(|e| MasterError::Config(format!("--isolate: cannot find the trrex binary: {e}")))
}

/// Starts `cmd` and [`wait_for`]s it.
pub fn wait_child(
    cmd: &mut Command,
    deadline: impl FnMut() -> Option<Instant>,
) -> Result<ChildEnd, MasterError> {
    let mut child = cmd.spawn().map_err(|e| {
        MasterError::Config(format!(
            "--isolate: cannot start {}: {e}",
            cmd.get_program().to_string_lossy()
        ))
    })?;
    wait_for(&mut child, deadline)
}

/// Waits for `child`, polling; kills it once `deadline()` (asked again at every poll, so a
/// caller can move it) lies in the past.
pub fn wait_for(
    child: &mut Child,
    mut deadline: impl FnMut() -> Option<Instant>,
) -> Result<ChildEnd, MasterError> {
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Ok(end_of(status)),
            Ok(None) => {}
            Err(e) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(MasterError::Config(format!(
                    "--isolate: waiting for the isolated run: {e}"
                )));
            }
        }
        if deadline().is_some_and(|k| Instant::now() >= k) {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(ChildEnd::Killed);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[cfg(unix)]
fn end_of(status: std::process::ExitStatus) -> ChildEnd {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => ChildEnd::Exited(code),
        (None, Some(sig)) => ChildEnd::Signal(sig),
        (None, None) => ChildEnd::Exited(1),
    }
}

#[cfg(not(unix))]
fn end_of(status: std::process::ExitStatus) -> ChildEnd {
    ChildEnd::Exited(status.code().unwrap_or(1))
}

/// Runs this `trrex simulate`/`run` command again in a child process (see the module
/// documentation) and supervises it; `csv` is the result file the child writes, `timeout`
/// the run's limit. Returns the exit code for this process, or the one-line error of a child
/// that died or was killed.
pub fn supervise(csv: Option<&Path>, timeout: Option<Duration>) -> Result<i32, MasterError> {
    let started = Instant::now();
    let exe = trrex_exe()?;
    let mut args: Vec<OsString> = std::env::args_os().skip(1).collect();
    // After the subcommand (`simulate` or `run`): the child runs the same command.
    args.insert(1.min(args.len()), CHILD_FLAG.into());
    // Ctrl-C goes to the whole process group: the child stops at its next communication point
    // and flushes; this process only waits for it.
    let _ = ctrlc::set_handler(|| {});
    let before = csv.map(file_stamp);
    let kill_at = timeout.map(|t| started + t + GRACE);
    let end = wait_child(Command::new(&exe).args(&args), || kill_at)?;
    let what = match end {
        ChildEnd::Exited(code) => return Ok(code),
        ChildEnd::Signal(_) => end.describe(),
        ChildEnd::Killed => format!(
            "timeout: the run took more than {} s of wall time and did not stop at a \
             communication point (an FMU call that does not return?): {}",
            timeout.unwrap_or_default().as_secs_f64(),
            end.describe()
        ),
    };
    let kept = match csv {
        // The child never got to create the file: what is there is an older run's.
        Some(path) if before == Some(file_stamp(path)) => {
            format!(" (no results: {} was not written)", path.display())
        }
        Some(path) => match keep_complete_rows(path) {
            Ok(t) => format!(" {}", results_note(t, path)),
            Err(e) => format!(" ({e})"),
        },
        None => String::new(),
    };
    Err(MasterError::Config(format!("{what}{kept}")))
}

/// Length and modification time of a file (`None` if it does not exist): whether the child
/// (re)created it.
fn file_stamp(path: &Path) -> Option<(u64, Option<std::time::SystemTime>)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.len(), m.modified().ok()))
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
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "\"time\",\"y\"\n0,0\n0.1,0.1\n"
        );
        std::fs::write(&p, "\"time\",\"y\"\n").unwrap();
        assert_eq!(keep_complete_rows(&p).unwrap(), None, "the header alone");
        std::fs::write(&p, "\"time\",\"y\"\n0,1\n").unwrap();
        assert_eq!(keep_complete_rows(&p).unwrap(), Some(0.0));
        assert_eq!(
            keep_complete_rows(&dir.path().join("none.csv")).unwrap(),
            None
        );
    }
}
