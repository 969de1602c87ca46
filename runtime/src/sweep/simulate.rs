//! One simulation run of a case: a fresh master and FMU instance, the mission script (if
//! any) with the case's values, the study's input table, the values to set, and a guard that
//! ends the run on timeout or interrupt. Everything is recorded in memory for the metrics.
//!
//! Order of the values an FMU gets (later wins): the mission's `parameters()`, then the values
//! of the study and case in the order given, then the input table's start values (as
//! `trrex run` does).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::expr::RunData;
use super::study::{ScriptFile, Study};
use super::value::CaseValue;
use crate::error::MasterError;
use crate::inputs::InputFeeder;
use crate::master::{Control, Master, MasterOptions, RunSummary, SimAccess, Supervisor, VarRef};
use crate::results::Recording;
use crate::script::{Limits, Mission};

/// Why a run produced no results.
#[derive(Debug)]
pub enum RunFailure {
    /// The FMU, the master or the script failed (the message says which and where).
    Error(String),
    /// The run took longer than the study's timeout.
    Timeout(String),
    /// The sweep was interrupted (Ctrl-C): the case is not finished.
    Interrupted,
}

impl RunFailure {
    /// The text of the failure in a result row.
    pub fn message(&self) -> String {
        match self {
            RunFailure::Error(m) | RunFailure::Timeout(m) => m.clone(),
            RunFailure::Interrupted => "interrupted".into(),
        }
    }
}

impl From<MasterError> for RunFailure {
    fn from(e: MasterError) -> Self {
        RunFailure::Error(e.to_string())
    }
}

/// What one run needs besides the study.
pub struct RunRequest<'a> {
    /// The mission script, if the case runs one.
    pub script: Option<&'a ScriptFile>,
    /// Every value of the case (base, case, searched, derived), in the order to set them;
    /// names that are not FMU variables (factors) are only shown to the script.
    pub values: &'a [(String, CaseValue)],
    /// Set by Ctrl-C: the run stops at the next communication point.
    pub interrupt: &'a AtomicBool,
    /// Print the script's log messages (prefixed with this label) instead of dropping them.
    pub log_label: Option<&'a str>,
}

/// Runs one simulation of `study` with `req`'s values.
pub fn run(study: &Study, req: &RunRequest<'_>) -> Result<RunData, RunFailure> {
    let md = study.model_description();
    let instance = md.co_simulation.model_identifier.clone();
    let mut master = Master::new(
        vec![(instance, study.fmu.clone())],
        study.experiment,
        MasterOptions::default(),
    )?;
    let mut mission = match req.script {
        Some(s) => {
            let source = format!("{}\n{}", s.text, case_function(req.values));
            let mut m = Mission::from_source(&s.display, &source, Limits::default())?;
            m.set_variable_names(master.variable_names());
            for (n, v) in m.parameters()? {
                master.set_value(&n, &v)?;
            }
            Some(m)
        }
        None => None,
    };
    for (name, value) in req.values {
        if md.variable(name).is_some() {
            master.set_value(name, &value.to_fmi_text())?;
        }
    }
    if !study.record.is_empty() {
        master.record(&study.record)?;
    }
    let mut recording = Recording::default();
    let (result, ended) = match &study.inputs {
        Some(table) => {
            let feeder = InputFeeder::bind(table.clone(), &mut master)?;
            let mut feeder = feeder.with_inner(mission.as_mut().map(|m| m as &mut dyn Supervisor));
            drive(&mut master, Some(&mut feeder), study, req, &mut recording)
        }
        None => {
            let inner = mission.as_mut().map(|m| m as &mut dyn Supervisor);
            drive(&mut master, inner, study, req, &mut recording)
        }
    };
    let summary = result?;
    match ended {
        Some(Ending::Interrupted) => return Err(RunFailure::Interrupted),
        Some(Ending::Timeout(limit)) => {
            return Err(RunFailure::Timeout(format!(
                "timeout: the run took more than {} s of wall time (stopped at t = {} s)",
                limit.as_secs_f64(),
                summary.end_time
            )))
        }
        None => {}
    }
    Ok(RunData {
        recording,
        end_time: summary.end_time,
        stopped: summary.stopped,
        reported: mission.map(|m| m.state().clone()),
    })
}

/// Runs the master under a [`Guard`] around `inner`; also says why the guard ended it.
fn drive(
    master: &mut Master,
    inner: Option<&mut dyn Supervisor>,
    study: &Study,
    req: &RunRequest<'_>,
    recording: &mut Recording,
) -> (Result<RunSummary, MasterError>, Option<Ending>) {
    let mut guard = Guard {
        inner,
        started: Instant::now(),
        timeout: study.timeout,
        interrupt: req.interrupt,
        log_label: req.log_label,
        ended: None,
    };
    let result = master.run(Some(&mut guard), recording, &mut |_| {});
    (result, guard.ended)
}

/// The rhai function a study adds to a mission script: `case_values()` returns the case's values
/// as a map (`case_values().slope_deg`, `case_values()["leg[1].cmd"]`).
fn case_function(values: &[(String, CaseValue)]) -> String {
    let entries: Vec<String> = values
        .iter()
        .map(|(n, v)| format!("{n:?}: {}", v.to_rhai_literal()))
        .collect();
    format!(
        "// added by trrex sweep: the values of this case\nfn case_values() {{ #{{ {} }} }}\n",
        entries.join(", ")
    )
}

/// Why the guard ended a run.
enum Ending {
    Interrupted,
    Timeout(Duration),
}

/// The supervisor every sweep run has: checks the timeout and the interrupt flag at each
/// communication point, then hands over to the case's own supervisor (input table, mission
/// script) through a [`Quiet`] view that keeps script messages out of the terminal.
struct Guard<'a, 'b> {
    inner: Option<&'a mut dyn Supervisor>,
    started: Instant,
    timeout: Option<Duration>,
    interrupt: &'b AtomicBool,
    log_label: Option<&'b str>,
    ended: Option<Ending>,
}

impl Guard<'_, '_> {
    fn check(&mut self) -> Option<Control> {
        if self.interrupt.load(Ordering::Relaxed) {
            self.ended = Some(Ending::Interrupted);
            return Some(Control::Stop {
                reason: "interrupted".into(),
            });
        }
        match self.timeout {
            Some(limit) if self.started.elapsed() > limit => {
                self.ended = Some(Ending::Timeout(limit));
                Some(Control::Stop {
                    reason: "timeout".into(),
                })
            }
            _ => None,
        }
    }
}

impl Supervisor for Guard<'_, '_> {
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        match self.inner.as_deref_mut() {
            Some(s) => s.start(&mut Quiet {
                sim,
                label: self.log_label,
            }),
            None => Ok(Control::Continue),
        }
    }

    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        if let Some(stop) = self.check() {
            return Ok(stop);
        }
        match self.inner.as_deref_mut() {
            Some(s) => s.step(&mut Quiet {
                sim,
                label: self.log_label,
            }),
            None => Ok(Control::Continue),
        }
    }

    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        match self.inner.as_deref_mut() {
            Some(s) => s.finish(&mut Quiet {
                sim,
                label: self.log_label,
            }),
            None => Ok(()),
        }
    }
}

/// The simulation as a case's supervisor sees it: everything passes through, except log
/// messages, which are dropped (dozens of parallel cases would bury the progress bar) or
/// printed with the case's label.
struct Quiet<'a> {
    sim: &'a mut dyn SimAccess,
    label: Option<&'a str>,
}

impl SimAccess for Quiet<'_> {
    fn time(&self) -> f64 {
        self.sim.time()
    }
    fn step_size(&self) -> f64 {
        self.sim.step_size()
    }
    fn stop_time(&self) -> f64 {
        self.sim.stop_time()
    }
    fn resolve(&self, name: &str) -> Result<VarRef, MasterError> {
        self.sim.resolve(name)
    }
    fn get_real(&mut self, v: VarRef) -> Result<f64, MasterError> {
        self.sim.get_real(v)
    }
    fn set_real(&mut self, v: VarRef, x: f64) -> Result<(), MasterError> {
        self.sim.set_real(v, x)
    }
    fn get_integer(&mut self, v: VarRef) -> Result<i32, MasterError> {
        self.sim.get_integer(v)
    }
    fn set_integer(&mut self, v: VarRef, x: i32) -> Result<(), MasterError> {
        self.sim.set_integer(v, x)
    }
    fn get_boolean(&mut self, v: VarRef) -> Result<bool, MasterError> {
        self.sim.get_boolean(v)
    }
    fn set_boolean(&mut self, v: VarRef, x: bool) -> Result<(), MasterError> {
        self.sim.set_boolean(v, x)
    }
    fn get_string(&mut self, v: VarRef) -> Result<String, MasterError> {
        self.sim.get_string(v)
    }
    fn set_string(&mut self, v: VarRef, x: &str) -> Result<(), MasterError> {
        self.sim.set_string(v, x)
    }
    fn name_of(&self, v: VarRef) -> String {
        self.sim.name_of(v)
    }
    fn log(&mut self, msg: &str) {
        if let Some(label) = self.label {
            eprintln!("[{label}, t = {:.6} s] {msg}", self.sim.time());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_case_function_is_valid_rhai_returning_the_values() {
        let values = vec![
            ("slope_deg".to_string(), CaseValue::Real(2.0)),
            ("leg[1].cmd".to_string(), CaseValue::Real(1e-7)),
            ("design".to_string(), CaseValue::String("B \"x\"".into())),
            ("controller".to_string(), CaseValue::Integer(2)),
            ("actuate".to_string(), CaseValue::Boolean(true)),
        ];
        let src = format!(
            "fn on_step(sim) {{}}\n{}\nfn check() {{ let c = case_values(); \
             c.slope_deg == 2.0 && c[\"leg[1].cmd\"] == 1e-7 && c.design == \"B \\\"x\\\"\" \
             && c.controller == 2 && c.actuate }}",
            case_function(&values)
        );
        let engine = rhai::Engine::new();
        let ok: bool = engine.eval(&format!("{src}\ncheck()")).unwrap();
        assert!(ok);
    }
}
