//! Running: initialization, the supervisor's calls, the fixed-step Jacobi loop to the stop
//! time, and Discard recovery by rolling every FMU back and halving the step.

use std::sync::atomic::Ordering;

use super::{Control, Master, RunSummary, Stage, Supervisor};
use crate::error::MasterError;
use crate::fmi::instance::StepOutcome;
use crate::fmi::model_description::Causality;
use crate::results::ResultSink;

impl Master {
    /// Runs the simulation: initialization, the supervisor's `start`, the step loop to the
    /// stop time, the supervisor's `finish`, `fmi2Terminate`. Rows go to `sink` as they are
    /// computed; `progress` is told the time after each step. On an error the sink is
    /// flushed first, so the rows computed so far stay readable.
    pub fn run(
        &mut self,
        mut supervisor: Option<&mut dyn Supervisor>,
        sink: &mut dyn ResultSink,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunSummary, MasterError> {
        self.configuring("running")?;
        self.stage = Stage::Running;
        let result = self.run_inner(&mut supervisor, sink, progress);
        let finish = match supervisor {
            Some(s) if self.slots_usable() => s.finish(self),
            _ => Ok(()),
        };
        let flushed = sink.flush();
        self.stage = Stage::Finished;
        let terminated = if result.is_ok() {
            self.terminate_all()
        } else {
            Ok(())
        };
        let summary = result?;
        finish?;
        flushed?;
        terminated?;
        Ok(summary)
    }

    pub(super) fn slots_usable(&self) -> bool {
        use crate::fmi::instance::Phase;
        self.slots
            .iter()
            .all(|s| matches!(s.instance.phase(), Phase::StepMode))
    }

    pub(super) fn run_inner(
        &mut self,
        supervisor: &mut Option<&mut dyn Supervisor>,
        sink: &mut dyn ResultSink,
        progress: &mut dyn FnMut(f64),
    ) -> Result<RunSummary, MasterError> {
        self.initialize()?;
        sink.begin(&self.columns())?;
        self.write_row(sink)?;
        let mut stopped = match supervisor.as_deref_mut() {
            Some(s) => control_reason(s.start(self)?),
            None => None,
        };
        let n = self.experiment.step_count();
        let rollback = self.rollback();
        while stopped.is_none() && self.k < n {
            if self.interrupt.load(Ordering::Relaxed) {
                stopped = Some("interrupted".into());
                break;
            }
            if let Some(s) = supervisor.as_deref_mut() {
                stopped = control_reason(s.step(self)?);
                if stopped.is_some() {
                    break;
                }
            }
            self.propagate()?;
            let (t0, t1) = (
                self.experiment.point(self.k),
                self.experiment.point(self.k + 1),
            );
            if rollback {
                self.save_all()?;
            }
            stopped = self.advance(t0, t1, 0, rollback)?;
            self.clear_caches();
            if stopped.is_some() {
                // An FMU terminated inside the step: `advance` left the time at the start of
                // the sub-step that failed; record it only if sub-steps before it got there.
                if self.time > t0 {
                    self.write_row(sink)?;
                }
                break;
            }
            self.k += 1;
            self.time = t1;
            self.write_row(sink)?;
            progress(self.time);
        }
        Ok(RunSummary {
            end_time: self.time,
            steps: self.k,
            retried_steps: self.retried_steps,
            stopped,
        })
    }

    /// Start values before `fmi2EnterInitializationMode`, inputs again inside it (FMPy's
    /// order) and the connected inputs from their sources' outputs, then
    /// `fmi2ExitInitializationMode`.
    pub(super) fn initialize(&mut self) -> Result<(), MasterError> {
        let pending = std::mem::take(&mut self.pending);
        for (v, value) in &pending {
            self.write(*v, value)?;
        }
        for slot in &mut self.slots {
            slot.instance.enter_initialization_mode()?;
        }
        for (v, value) in &pending {
            if self.var(*v).causality == Causality::Input {
                self.write(*v, value)?;
            }
        }
        // Connected inputs from their sources' initial outputs, so initialization sees them.
        self.clear_caches();
        self.propagate()?;
        for slot in &mut self.slots {
            slot.instance.exit_initialization_mode()?;
        }
        self.pending = pending;
        self.clear_caches();
        Ok(())
    }

    pub(super) fn can_roll_back(&self) -> bool {
        self.slots
            .iter()
            .all(|s| s.instance.can_get_and_set_state())
    }

    /// Whether states are saved before each step, so a Discard can be rolled back: only when
    /// the run asked for retries and every FMU can get and set its state.
    pub(super) fn rollback(&self) -> bool {
        self.options.retry_discarded && self.can_roll_back()
    }

    pub(super) fn save_all(&mut self) -> Result<(), MasterError> {
        for s in &mut self.slots {
            s.instance.save_state()?;
        }
        Ok(())
    }

    pub(super) fn restore_all(&mut self) -> Result<(), MasterError> {
        for s in &mut self.slots {
            s.instance.restore_state()?;
        }
        Ok(())
    }

    /// Steps every FMU over [t0, t1] (states saved at t0 when `rollback`), halving on
    /// Discard. Returns a stop reason if an FMU asked to terminate.
    pub(super) fn advance(
        &mut self,
        t0: f64,
        t1: f64,
        depth: u32,
        rollback: bool,
    ) -> Result<Option<String>, MasterError> {
        let Some((idx, outcome)) = self.step_all(t0, t1 - t0, rollback)? else {
            return Ok(None);
        };
        let name = self.slots[idx].name.clone();
        let StepOutcome::Discarded {
            last_successful_time,
            terminated,
        } = outcome
        else {
            unreachable!("step_all reports only discards");
        };
        if terminated {
            self.time = t0;
            return Ok(Some(format!(
                "FMU '{name}' terminated the simulation at t = {} s",
                last_successful_time.unwrap_or(t0)
            )));
        }
        let log = self.slots[idx].instance.take_log();
        let detail = |why: String| {
            let log = if log.is_empty() {
                String::new()
            } else {
                format!(" (FMU log: {log})")
            };
            format!(": {why}{log}")
        };
        if !rollback {
            let why = if !self.can_roll_back() {
                "the step cannot be retried because not every FMU can get and set its state"
            } else {
                "steps are not retried unless asked for (--retry-discarded: states are then \
                 saved before every step, and a discarded step is redone in halves)"
            };
            return Err(MasterError::StepDiscarded {
                time: t0,
                instance: name,
                detail: detail(why.into()),
            });
        }
        if depth >= self.options.max_halvings {
            return Err(MasterError::StepDiscarded {
                time: t0,
                instance: name,
                detail: detail(format!(
                    "still discarded after halving the step {depth} times (h = {} s)",
                    t1 - t0
                )),
            });
        }
        self.retried_steps += 1;
        self.restore_all()?;
        let mid = t0 + 0.5 * (t1 - t0);
        if let Some(stop) = self.advance(t0, mid, depth + 1, rollback)? {
            return Ok(Some(stop));
        }
        self.save_all()?;
        self.advance(mid, t1, depth + 1, rollback)
    }

    /// `fmi2DoStep` on every FMU (`noSetFMUStatePriorToCurrentPoint` unless a state saved
    /// before may be restored); the first one that discarded, if any.
    pub(super) fn step_all(
        &mut self,
        t: f64,
        h: f64,
        rollback: bool,
    ) -> Result<Option<(usize, StepOutcome)>, MasterError> {
        let no_set_prior = !rollback;
        let mut discarded = None;
        for (i, s) in self.slots.iter_mut().enumerate() {
            let outcome = s.instance.do_step(t, h, no_set_prior)?;
            if outcome != StepOutcome::Done && discarded.is_none() {
                discarded = Some((i, outcome));
            }
        }
        Ok(discarded)
    }

    /// Copies each connected output to its input (values of the current point, held).
    /// Every output is read before any input is written (Jacobi), so with direct feedthrough
    /// the order of the connections does not matter.
    pub(super) fn propagate(&mut self) -> Result<(), MasterError> {
        if self.connections.is_empty() {
            return Ok(());
        }
        // The buffer is kept between steps: no allocation per step.
        let mut values = std::mem::take(&mut self.propagated);
        values.clear();
        let result = (|| {
            for i in 0..self.connections.len() {
                values.push(self.read(self.connections[i].0)?);
            }
            for (i, value) in values.iter().enumerate() {
                self.write(self.connections[i].1, value)?;
            }
            Ok(())
        })();
        self.propagated = values;
        result
    }

    pub(super) fn terminate_all(&mut self) -> Result<(), MasterError> {
        for s in &mut self.slots {
            s.instance.terminate()?;
        }
        Ok(())
    }
}

pub(super) fn control_reason(c: Control) -> Option<String> {
    match c {
        Control::Continue => None,
        Control::Stop { reason } => Some(reason),
    }
}
