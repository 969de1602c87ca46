//! `--realtime`: the timed rounds at real-time priority, so that other work on a shared machine
//! cannot take the cores from the benchmark.
//!
//! These machines are shared: builds and tests of others run beside a benchmark, and a 2-thread
//! measurement then sees one of its threads wait for a core. Under `SCHED_FIFO` the measuring
//! thread, the threads it starts (a sweep's pool) and the processes it spawns (the whole-process
//! benchmarks) run before any normal process; the kernel's real-time throttle
//! (`/proc/sys/kernel/sched_rt_runtime_us`, 95 % by default) still leaves the rest of the
//! machine a share, so a runaway benchmark cannot lock it up. Only the timed rounds run at this
//! priority: the warm-up (which may build and package FMUs) runs as a normal process.
//!
//! Needs root or `CAP_SYS_NICE`; without it the option fails before anything is measured
//! rather than measuring at normal priority under a label that says otherwise.

/// The real-time priority used (1-99; low, so that kernel threads at higher priority still run).
pub const PRIORITY: i32 = 10;

/// The calling thread at `SCHED_FIFO` while this lives; back to normal scheduling on drop.
pub struct Realtime(());

impl Realtime {
    /// Moves the calling thread to `SCHED_FIFO` at [`PRIORITY`].
    pub fn enter() -> anyhow::Result<Self> {
        set(libc::SCHED_FIFO, PRIORITY).map_err(|e| {
            anyhow::anyhow!(
                "--realtime: cannot run at SCHED_FIFO priority {PRIORITY} ({e}); it needs root \
                 or CAP_SYS_NICE"
            )
        })?;
        Ok(Self(()))
    }

    /// Whether the calling thread runs at `SCHED_FIFO` now.
    #[cfg(test)]
    pub fn active() -> bool {
        // SAFETY: sched_getscheduler only reads the calling thread's policy (pid 0).
        unsafe { libc::sched_getscheduler(0) == libc::SCHED_FIFO }
    }
}

impl Drop for Realtime {
    fn drop(&mut self) {
        // Back to the normal policy; failing to lower one's own priority cannot happen.
        let _ = set(libc::SCHED_OTHER, 0);
    }
}

/// `sched_setscheduler` on the calling thread (pid 0 is the calling thread on Linux).
fn set(policy: i32, priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param that lives across the call.
    let rc = unsafe { libc::sched_setscheduler(0, policy, &param) };
    if rc == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The guard changes the policy and restores it; where the priority is not allowed the error
    /// names the option and what it needs (both paths checked, whichever this machine takes).
    #[test]
    fn realtime_is_entered_and_left() {
        assert!(
            !Realtime::active(),
            "the test thread starts at normal priority"
        );
        match Realtime::enter() {
            Ok(guard) => {
                assert!(Realtime::active());
                let child = std::thread::spawn(Realtime::active).join().unwrap();
                assert!(child, "threads started inside inherit the policy");
                drop(guard);
                assert!(
                    !Realtime::active(),
                    "dropping the guard restores the policy"
                );
            }
            Err(e) => {
                let msg = format!("{e}");
                assert!(
                    msg.contains("--realtime") && msg.contains("CAP_SYS_NICE"),
                    "{msg}"
                );
                assert!(!Realtime::active());
            }
        }
    }
}
