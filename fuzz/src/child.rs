//! Running one case in a child process, so a crash (a signal) or a hang (a timeout) of the
//! code under test is an outcome the parent can report and shrink, not the parent's death.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How a child run ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ChildOutcome {
    /// Exit code 0.
    Passed,
    /// Exit code 1: a rule was broken (the child's output says which).
    Failed(String),
    /// Ended by a signal (or another exit code).
    Crashed(String),
    /// Still running after the timeout (killed).
    Hung,
}

impl ChildOutcome {
    /// Whether the child died or hung.
    pub fn is_crash(&self) -> bool {
        matches!(self, Self::Crashed(_) | Self::Hung)
    }
}

/// The name of a signal number.
pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        4 => "SIGILL",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        15 => "SIGTERM",
        _ => "signal",
    }
}

/// Runs `cmd` (stdout and stderr captured), killing it after `timeout`.
pub fn run(mut cmd: Command, timeout: Duration) -> std::io::Result<ChildOutcome> {
    use std::os::unix::process::ExitStatusExt;
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()?;
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break Some(s);
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let out = child.wait_with_output()?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(match status {
        None => ChildOutcome::Hung,
        Some(s) if s.code() == Some(0) => ChildOutcome::Passed,
        Some(s) if s.code() == Some(1) => ChildOutcome::Failed(text),
        Some(s) => match s.signal() {
            Some(sig) => ChildOutcome::Crashed(format!("{} ({sig})", signal_name(sig))),
            None => ChildOutcome::Crashed(format!("exit code {:?}: {text}", s.code())),
        },
    })
}
