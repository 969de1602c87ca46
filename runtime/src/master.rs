//! The co-simulation master: fixed communication step, Jacobi coupling of one or more FMUs,
//! Discard recovery by rollback, and the [`Supervisor`] hook for mission scripts.
//!
//! # Contract with supervisors (mission scripts)
//! A [`Supervisor`] is called once after initialization ([`Supervisor::start`], at the start
//! time), then at every communication point before the FMUs step ([`Supervisor::step`]: at
//! t0, t0 + h, … up to the last point before the stop time), and once at the end
//! ([`Supervisor::finish`], also after a stop or an interrupt, not after an FMU error). It sees the simulation through [`SimAccess`]: variables are
//! resolved once by name into a [`VarRef`], then read and written cheaply every step.
//! Reads are served from a per-communication-point cache (reading an output twice costs one FMI
//! call at most); writes go straight to the FMU and invalidate that FMU's cache.

use crate::error::MasterError;

/// FMI base type of a variable as the master handles it (Enumeration is an Integer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real` (f64)
    Real,
    /// `fmi2Integer` or Enumeration (i32)
    Integer,
    /// `fmi2Boolean` (bool)
    Boolean,
    /// `fmi2String`
    String,
}

impl VarType {
    /// Lower-case name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// Handle to a variable of an FMU in the master, resolved once by name (cheap to use every step).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VarRef {
    /// Index of the FMU instance in the master.
    pub fmu: usize,
    /// Value reference inside that FMU.
    pub vr: u32,
    /// Base type of the variable.
    pub ty: VarType,
    /// Index of the variable in its FMU's model description (ModelVariables order, 0-based).
    pub index: usize,
}

/// What a supervisor wants after looking at a communication point.
#[derive(Clone, Debug, PartialEq)]
pub enum Control {
    /// Keep simulating.
    Continue,
    /// End the run now (results so far are kept), with the reason shown to the user.
    Stop {
        /// Why the run ends.
        reason: String,
    },
}

/// The simulation as a supervisor sees it at a communication point.
pub trait SimAccess {
    /// Current communication time, s.
    fn time(&self) -> f64;
    /// Communication step size, s.
    fn step_size(&self) -> f64;
    /// Stop time of the run, s.
    fn stop_time(&self) -> f64;
    /// Resolves `"theta"` (unique among the FMUs) or `"fmu.theta"` (instance-qualified).
    fn resolve(&self, name: &str) -> Result<VarRef, MasterError>;
    /// Reads a Real variable.
    fn get_real(&mut self, v: VarRef) -> Result<f64, MasterError>;
    /// Writes a Real input or tunable parameter.
    fn set_real(&mut self, v: VarRef, x: f64) -> Result<(), MasterError>;
    /// Reads an Integer (or Enumeration) variable.
    fn get_integer(&mut self, v: VarRef) -> Result<i32, MasterError>;
    /// Writes an Integer input or tunable parameter.
    fn set_integer(&mut self, v: VarRef, x: i32) -> Result<(), MasterError>;
    /// Reads a Boolean variable.
    fn get_boolean(&mut self, v: VarRef) -> Result<bool, MasterError>;
    /// Writes a Boolean input or tunable parameter.
    fn set_boolean(&mut self, v: VarRef, x: bool) -> Result<(), MasterError>;
    /// Reads a String variable.
    fn get_string(&mut self, v: VarRef) -> Result<String, MasterError>;
    /// Writes a String input or tunable parameter.
    fn set_string(&mut self, v: VarRef, x: &str) -> Result<(), MasterError>;
    /// The variable's full name `fmu.var` (for messages).
    fn name_of(&self, v: VarRef) -> String;
    /// Logs a message of the supervisor (shown on stderr, prefixed with the time).
    fn log(&mut self, msg: &str);
}

/// Mission logic driving a simulation (e.g. a rhai script).
pub trait Supervisor {
    /// Called once after initialization, at the start time, before the first step.
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError>;
    /// Called at each communication point before stepping (not at the stop time).
    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError>;
    /// Called once at the end of the run (stop time reached, stopped, or interrupted).
    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError>;
}

// ---------------------------------------------------------------------------------------------
// The master
// ---------------------------------------------------------------------------------------------

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::fmi::instance::{Fmu, Instance, StepOutcome};
use crate::fmi::model_description::{Causality, ScalarType, Value, Variability, Variable};
use crate::results::{Column, ResultSink};

/// Time span and communication step of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    /// Start time, s.
    pub start_time: f64,
    /// Stop time, s (hit exactly by the last step).
    pub stop_time: f64,
    /// Communication step, s.
    pub step: f64,
    /// Relative tolerance passed to `fmi2SetupExperiment`, if any.
    pub tolerance: Option<f64>,
}

impl Experiment {
    /// Checks the times: finite, stop after start, step positive.
    pub fn validate(&self) -> Result<(), MasterError> {
        let Experiment {
            start_time: t0,
            stop_time: t1,
            step: h,
            ..
        } = *self;
        if !(t0.is_finite() && t1.is_finite() && h.is_finite()) {
            return Err(MasterError::Config(format!(
                "start time {t0}, stop time {t1} and step {h} must be finite numbers"
            )));
        }
        if t1 <= t0 {
            return Err(MasterError::Config(format!(
                "stop time {t1} s must be after the start time {t0} s"
            )));
        }
        if h <= 0.0 {
            return Err(MasterError::Config(format!(
                "step size {h} s must be positive"
            )));
        }
        if (t1 - t0) / h > 1e9 {
            return Err(MasterError::Config(format!(
                "step {h} s gives more than 1e9 steps over [{t0}, {t1}] s"
            )));
        }
        Ok(())
    }

    /// Number of communication steps: ⌈(stop − start)/h⌉, where a ratio within 1e-9 of an
    /// integer counts as that integer (so 0.3/0.1 is 3 steps, not 4).
    pub fn step_count(&self) -> u64 {
        let r = (self.stop_time - self.start_time) / self.step;
        let nearest = r.round();
        if (r - nearest).abs() <= 1e-9 * nearest.max(1.0) {
            nearest.max(1.0) as u64
        } else {
            r.ceil() as u64
        }
    }

    /// Communication point k: start + k·h (no accumulated rounding), the stop time at k = n.
    pub fn point(&self, k: u64) -> f64 {
        if k >= self.step_count() {
            self.stop_time
        } else {
            self.start_time + k as f64 * self.step
        }
    }
}

/// Options of the master algorithm.
#[derive(Clone, Copy, Debug)]
pub struct MasterOptions {
    /// How many times a discarded step may be halved before the run stops.
    pub max_halvings: u32,
    /// Print the FMUs' `fmi2OK` log messages too (and instantiate with `loggingOn`).
    pub verbose: bool,
}

impl Default for MasterOptions {
    fn default() -> Self {
        Self {
            max_halvings: 8,
            verbose: false,
        }
    }
}

/// How a run ended (when it did not fail).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSummary {
    /// Time reached, s.
    pub end_time: f64,
    /// Communication steps completed.
    pub steps: u64,
    /// Steps that were discarded and redone with a halved step.
    pub retried_steps: u64,
    /// Why it ended before the stop time (supervisor, FMU terminated, interrupt), if it did.
    pub stopped: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Configuring,
    Running,
    Finished,
}

/// One FMU instance in the master.
struct Slot {
    name: String,
    instance: Instance,
    fmu: Fmu,
    /// Values read at the current communication point, by variable index.
    cache: Vec<Option<Value>>,
}

impl Slot {
    fn variable(&self, index: usize) -> &Variable {
        &self.fmu.model_description().variables[index]
    }
}

/// A fixed-step Jacobi co-simulation master over one or more FMU instances.
///
/// Life cycle: [`Master::new`] instantiates every FMU and sets up the experiment; then
/// [`Master::connect`], [`Master::set_value`] and [`Master::record`] configure the run;
/// [`Master::run`] initializes, steps to the stop time and terminates.
///
/// # Algorithm
/// At communication point t_k = t0 + k·h (t_n = stop time exactly): the supervisor runs, the
/// connected outputs are copied to their inputs, then every FMU steps from t_k to t_{k+1} with
/// the inputs held (Jacobi: all FMUs see the outputs of t_k). If any FMU discards and all of
/// them can get and set their state, all are rolled back to t_k and the interval is redone as
/// two halves (inputs still held), recursively up to [`MasterOptions::max_halvings`] times;
/// otherwise the run stops with an error after the rows already written.
pub struct Master {
    slots: Vec<Slot>,
    connections: Vec<(VarRef, VarRef)>,
    pending: Vec<(VarRef, Value)>,
    recorded: Vec<VarRef>,
    experiment: Experiment,
    options: MasterOptions,
    k: u64,
    time: f64,
    stage: Stage,
    interrupt: Arc<AtomicBool>,
    retried_steps: u64,
}

impl Master {
    /// Instantiates each `(instance name, fmu)` and calls `fmi2SetupExperiment` on it.
    pub fn new(
        fmus: Vec<(String, Fmu)>,
        experiment: Experiment,
        options: MasterOptions,
    ) -> Result<Self, MasterError> {
        experiment.validate()?;
        if fmus.is_empty() {
            return Err(MasterError::Config("no FMU to simulate".into()));
        }
        let mut slots: Vec<Slot> = Vec::with_capacity(fmus.len());
        for (name, fmu) in fmus {
            if name.is_empty() || name.contains(['.', ' ']) {
                return Err(MasterError::Config(format!(
                    "instance name '{name}' must be non-empty, without dots or spaces"
                )));
            }
            if slots.iter().any(|s| s.name == name) {
                return Err(MasterError::Config(format!(
                    "two FMU instances are named '{name}'"
                )));
            }
            let mut instance = Instance::instantiate(&fmu, &name, options.verbose)?;
            instance.setup_experiment(
                experiment.tolerance,
                experiment.start_time,
                Some(experiment.stop_time),
            )?;
            let n = fmu.model_description().variables.len();
            slots.push(Slot {
                name,
                instance,
                fmu,
                cache: vec![None; n],
            });
        }
        check_fixed_step_fmus(&slots, &experiment)?;
        let recorded = default_recorded(&slots);
        Ok(Self {
            slots,
            connections: Vec::new(),
            pending: Vec::new(),
            recorded,
            experiment,
            options,
            k: 0,
            time: experiment.start_time,
            stage: Stage::Configuring,
            interrupt: Arc::new(AtomicBool::new(false)),
            retried_steps: 0,
        })
    }

    /// The experiment being run.
    pub fn experiment(&self) -> Experiment {
        self.experiment
    }

    /// A flag that, once set (e.g. by a SIGINT handler), makes the run stop at the next
    /// communication point, keeping the results written so far.
    pub fn interrupt_flag(&self) -> Arc<AtomicBool> {
        self.interrupt.clone()
    }

    /// Every variable name a supervisor can resolve: `fmu.var` always, plain `var` too when
    /// only one FMU runs.
    pub fn variable_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        for s in &self.slots {
            for v in &s.fmu.model_description().variables {
                if self.slots.len() == 1 {
                    out.push(v.name.clone());
                }
                out.push(format!("{}.{}", s.name, v.name));
            }
        }
        out
    }

    /// Instance names, in the order given to [`Master::new`].
    pub fn instance_names(&self) -> Vec<&str> {
        self.slots.iter().map(|s| s.name.as_str()).collect()
    }

    fn configuring(&self, what: &str) -> Result<(), MasterError> {
        if self.stage == Stage::Configuring {
            Ok(())
        } else {
            Err(MasterError::Config(format!(
                "{what} is only possible before the run starts"
            )))
        }
    }

    /// [`SimAccess::resolve`] with close matches suggested for a mistyped name.
    fn lookup(&self, name: &str) -> Result<VarRef, MasterError> {
        self.resolve(name)
            .map_err(|e| with_suggestions(e, &self.variable_names()))
    }

    fn var(&self, v: VarRef) -> &Variable {
        self.slots[v.fmu].variable(v.index)
    }

    /// Connects an output to an input: `"fmuA.y -> fmuB.u"`. Both must exist, the source be
    /// an output, the target an input not connected yet, and their types match.
    pub fn connect(&mut self, spec: &str) -> Result<(), MasterError> {
        self.configuring("connecting variables")?;
        let (from, to) = spec.split_once("->").ok_or_else(|| {
            MasterError::Config(format!(
                "connection '{spec}' must read 'fmuA.out -> fmuB.in'"
            ))
        })?;
        let (from, to) = (self.lookup(from.trim())?, self.lookup(to.trim())?);
        let (fv, tv) = (self.var(from), self.var(to));
        let (fname, tname) = (self.name_of(from), self.name_of(to));
        if fv.causality != Causality::Output {
            return Err(MasterError::Config(format!(
                "connection source '{fname}' is not an output (causality {:?})",
                fv.causality
            )));
        }
        if tv.causality != Causality::Input {
            return Err(MasterError::Config(format!(
                "connection target '{tname}' is not an input (causality {:?})",
                tv.causality
            )));
        }
        if from.ty != to.ty {
            return Err(MasterError::Config(format!(
                "cannot connect '{fname}' ({}) to '{tname}' ({})",
                fv.ty.name(),
                tv.ty.name()
            )));
        }
        if self.connections.iter().any(|&(_, t)| t == to) {
            return Err(MasterError::Config(format!(
                "input '{tname}' is connected twice"
            )));
        }
        self.connections.push((from, to));
        Ok(())
    }

    /// Resolves an input for a time table (`--input-file`): unknown names get close-match
    /// suggestions; non-inputs, Strings and inputs connected to an output are refused.
    /// Returns the handle and whether the input is discrete (held piecewise constant: every
    /// Integer and Boolean, and Reals of variability other than continuous).
    pub fn input_variable(&self, name: &str) -> Result<(VarRef, bool), MasterError> {
        let v = self.lookup(name)?;
        let var = self.var(v);
        let full = self.name_of(v);
        if var.causality != Causality::Input {
            return Err(MasterError::NotSettable {
                name: full,
                reason: format!(
                    "it is not an input (causality {:?}); an input file drives inputs only",
                    var.causality
                ),
            });
        }
        if v.ty == VarType::String {
            return Err(MasterError::NotSettable {
                name: full,
                reason: "it is a String input, which a time table cannot drive".into(),
            });
        }
        if self.connections.iter().any(|&(_, t)| t == v) {
            return Err(MasterError::NotSettable {
                name: full,
                reason: "it is connected to an output".into(),
            });
        }
        let discrete = v.ty != VarType::Real || var.variability != Variability::Continuous;
        Ok((v, discrete))
    }

    /// Gives a parameter or input a value before initialization, from text parsed as the
    /// variable's type (`Crr=0.0175`, `actuate=true`).
    pub fn set_value(&mut self, name: &str, text: &str) -> Result<(), MasterError> {
        self.configuring("setting start values")?;
        let v = self.lookup(name)?;
        let var = self.var(v);
        let full = self.name_of(v);
        let value = Value::parse(var.ty, text).map_err(|e| MasterError::NotSettable {
            name: full.clone(),
            reason: e,
        })?;
        if !var.settable_before_init() {
            return Err(MasterError::NotSettable {
                name: full,
                reason: describe_unsettable(var),
            });
        }
        check_bounds(&full, var, &value)?;
        if self.connections.iter().any(|&(_, t)| t == v) {
            return Err(MasterError::NotSettable {
                name: full,
                reason: "it is connected to an output".into(),
            });
        }
        self.pending.retain(|(p, _)| *p != v);
        self.pending.push((v, value));
        Ok(())
    }

    /// Chooses the recorded variables (default: every output of every FMU). Strings cannot
    /// be recorded.
    pub fn record(&mut self, names: &[String]) -> Result<(), MasterError> {
        self.configuring("choosing recorded variables")?;
        let mut refs = Vec::with_capacity(names.len());
        for n in names {
            let v = self.lookup(n)?;
            if v.ty == VarType::String {
                return Err(MasterError::Config(format!(
                    "'{n}' is a String: only numbers and Booleans can be recorded"
                )));
            }
            refs.push(v);
        }
        self.recorded = refs;
        Ok(())
    }

    /// The recorded columns: names (instance-qualified when there are several FMUs), units.
    pub fn columns(&self) -> Vec<Column> {
        self.recorded
            .iter()
            .map(|&v| {
                let var = self.var(v);
                let md = self.slots[v.fmu].fmu.model_description();
                let display = var.display_unit.as_ref().and_then(|d| {
                    let unit = md.unit(var.unit.as_deref()?)?;
                    let du = unit.display_units.iter().find(|u| &u.name == d)?;
                    Some((du.name.clone(), du.factor, du.offset))
                });
                Column {
                    name: self.column_name(v),
                    unit: var.unit.clone(),
                    boolean: v.ty == VarType::Boolean,
                    discrete: v.ty != VarType::Real || var.variability != Variability::Continuous,
                    display,
                }
            })
            .collect()
    }

    fn column_name(&self, v: VarRef) -> String {
        if self.slots.len() == 1 {
            self.var(v).name.clone()
        } else {
            self.name_of(v)
        }
    }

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

    fn slots_usable(&self) -> bool {
        use crate::fmi::instance::Phase;
        self.slots
            .iter()
            .all(|s| matches!(s.instance.phase(), Phase::StepMode))
    }

    fn run_inner(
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
        let rollback = self.can_roll_back();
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
    /// order), then `fmi2ExitInitializationMode` and the first propagation of connections.
    fn initialize(&mut self) -> Result<(), MasterError> {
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
        for slot in &mut self.slots {
            slot.instance.exit_initialization_mode()?;
        }
        self.pending = pending;
        self.clear_caches();
        Ok(())
    }

    fn can_roll_back(&self) -> bool {
        self.slots
            .iter()
            .all(|s| s.instance.can_get_and_set_state())
    }

    fn save_all(&mut self) -> Result<(), MasterError> {
        for s in &mut self.slots {
            s.instance.save_state()?;
        }
        Ok(())
    }

    fn restore_all(&mut self) -> Result<(), MasterError> {
        for s in &mut self.slots {
            s.instance.restore_state()?;
        }
        Ok(())
    }

    /// Steps every FMU over [t0, t1] (states saved at t0 when `rollback`), halving on
    /// Discard. Returns a stop reason if an FMU asked to terminate.
    fn advance(
        &mut self,
        t0: f64,
        t1: f64,
        depth: u32,
        rollback: bool,
    ) -> Result<Option<String>, MasterError> {
        let Some((idx, outcome)) = self.step_all(t0, t1 - t0)? else {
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
            return Err(MasterError::StepDiscarded {
                time: t0,
                instance: name,
                detail: detail(
                    "the step cannot be retried because not every FMU can get and set its state"
                        .into(),
                ),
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

    /// `fmi2DoStep` on every FMU; the first one that discarded, if any.
    fn step_all(&mut self, t: f64, h: f64) -> Result<Option<(usize, StepOutcome)>, MasterError> {
        let no_set_prior = !self.can_roll_back();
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
    fn propagate(&mut self) -> Result<(), MasterError> {
        let mut values = Vec::with_capacity(self.connections.len());
        for i in 0..self.connections.len() {
            values.push(self.read(self.connections[i].0)?);
        }
        for (i, value) in values.iter().enumerate() {
            self.write(self.connections[i].1, value)?;
        }
        Ok(())
    }

    fn clear_caches(&mut self) {
        for s in &mut self.slots {
            s.cache.iter_mut().for_each(|c| *c = None);
        }
    }

    /// Reads the recorded variables (one batched FMI call per FMU and type) and writes a row.
    fn write_row(&mut self, sink: &mut dyn ResultSink) -> Result<(), MasterError> {
        self.fill_cache_batched()?;
        let mut row = Vec::with_capacity(self.recorded.len());
        for i in 0..self.recorded.len() {
            let v = self.recorded[i];
            row.push(match self.read(v)? {
                Value::Real(x) => x,
                Value::Integer(i) => i as f64,
                Value::Boolean(b) => b as u8 as f64,
                Value::String(_) => f64::NAN,
            });
        }
        sink.row(self.time, &row)
    }

    fn fill_cache_batched(&mut self) -> Result<(), MasterError> {
        for fmu in 0..self.slots.len() {
            for ty in [VarType::Real, VarType::Integer, VarType::Boolean] {
                let missing: Vec<VarRef> = self
                    .recorded
                    .iter()
                    .copied()
                    .filter(|v| v.fmu == fmu && v.ty == ty)
                    .filter(|v| self.slots[fmu].cache[v.index].is_none())
                    .collect();
                if !missing.is_empty() {
                    self.fetch(fmu, ty, &missing)?;
                }
            }
        }
        Ok(())
    }

    /// One FMI get call for several variables of one FMU and type, into the cache.
    fn fetch(&mut self, fmu: usize, ty: VarType, vars: &[VarRef]) -> Result<(), MasterError> {
        let vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
        let slot = &mut self.slots[fmu];
        let values: Vec<Value> = match ty {
            VarType::Real => {
                let mut out = vec![0.0; vrs.len()];
                slot.instance.get_real(&vrs, &mut out)?;
                out.into_iter().map(Value::Real).collect()
            }
            VarType::Integer => {
                let mut out = vec![0; vrs.len()];
                slot.instance.get_integer(&vrs, &mut out)?;
                out.into_iter().map(Value::Integer).collect()
            }
            VarType::Boolean => {
                let mut out = vec![false; vrs.len()];
                slot.instance.get_boolean(&vrs, &mut out)?;
                out.into_iter().map(Value::Boolean).collect()
            }
            VarType::String => slot
                .instance
                .get_string(&vrs)?
                .into_iter()
                .map(Value::String)
                .collect(),
        };
        for (v, value) in vars.iter().zip(values) {
            slot.cache[v.index] = Some(value);
        }
        Ok(())
    }

    /// Reads one variable, from the cache when it was read at this point already.
    fn read(&mut self, v: VarRef) -> Result<Value, MasterError> {
        if let Some(value) = &self.slots[v.fmu].cache[v.index] {
            return Ok(value.clone());
        }
        self.fetch(v.fmu, v.ty, &[v])?;
        Ok(self.slots[v.fmu].cache[v.index]
            .clone()
            .expect("just fetched"))
    }

    /// Writes one variable and drops its FMU's cached values (outputs may depend on it).
    fn write(&mut self, v: VarRef, value: &Value) -> Result<(), MasterError> {
        let slot = &mut self.slots[v.fmu];
        let vrs = [v.vr];
        match value {
            Value::Real(x) => slot.instance.set_real(&vrs, &[*x])?,
            Value::Integer(i) => slot.instance.set_integer(&vrs, &[*i])?,
            Value::Boolean(b) => slot.instance.set_boolean(&vrs, &[*b])?,
            Value::String(s) => slot.instance.set_string(&vrs, &[s.as_str()])?,
        }
        slot.cache.iter_mut().for_each(|c| *c = None);
        Ok(())
    }

    fn terminate_all(&mut self) -> Result<(), MasterError> {
        for s in &mut self.slots {
            s.instance.terminate()?;
        }
        Ok(())
    }

    fn typed(&self, v: VarRef, expected: VarType) -> Result<(), MasterError> {
        if v.ty == expected {
            Ok(())
        } else {
            Err(MasterError::WrongType {
                name: self.name_of(v),
                expected: expected.name(),
                actual: v.ty.name(),
            })
        }
    }

    /// Checks that a supervisor may write `v` now, and writes it.
    fn supervised_write(&mut self, v: VarRef, value: Value) -> Result<(), MasterError> {
        let var = self.var(v);
        if !var.settable_in_step_mode() {
            return Err(MasterError::NotSettable {
                name: self.name_of(v),
                reason: format!(
                    "{}; during the run only inputs and tunable parameters can be set",
                    describe_unsettable(var)
                ),
            });
        }
        if self.connections.iter().any(|&(_, t)| t == v) {
            return Err(MasterError::NotSettable {
                name: self.name_of(v),
                reason: "it is connected to an output".into(),
            });
        }
        check_bounds(&self.name_of(v), var, &value)?;
        self.write(v, &value)
    }
}

/// An FMU that cannot handle a variable communication step needs steps that divide the
/// interval: a shorter last step would be refused by it.
fn check_fixed_step_fmus(slots: &[Slot], exp: &Experiment) -> Result<(), MasterError> {
    let n = exp.step_count() as f64;
    let even = ((exp.stop_time - exp.start_time) - n * exp.step).abs()
        <= 1e-9 * (exp.stop_time - exp.start_time).abs().max(exp.step);
    let fixed = slots.iter().find(|s| {
        !s.fmu
            .model_description()
            .co_simulation
            .can_handle_variable_communication_step_size
    });
    match fixed {
        Some(s) if !even => Err(MasterError::Config(format!(
            "FMU '{}' cannot handle a variable communication step, and a step of {} s does not \
             divide [{}, {}] s: choose a step that does",
            s.name, exp.step, exp.start_time, exp.stop_time
        ))),
        _ => Ok(()),
    }
}

/// Adds close matches to an unknown-variable error (for names typed on the command line).
fn with_suggestions(err: MasterError, known: &[String]) -> MasterError {
    let MasterError::UnknownVariable(name) = &err else {
        return err;
    };
    let mut close: Vec<(f64, &String)> = known
        .iter()
        .map(|k| (strsim::jaro_winkler(name, k), k))
        .filter(|(score, _)| *score > 0.8)
        .collect();
    close.sort_by(|a, b| b.0.total_cmp(&a.0));
    if close.is_empty() {
        return err;
    }
    let names: Vec<&str> = close.iter().take(3).map(|(_, k)| k.as_str()).collect();
    MasterError::Config(format!(
        "unknown variable '{name}' (did you mean {}?)",
        names.join(", ")
    ))
}

fn control_reason(c: Control) -> Option<String> {
    match c {
        Control::Continue => None,
        Control::Stop { reason } => Some(reason),
    }
}

fn default_recorded(slots: &[Slot]) -> Vec<VarRef> {
    let mut out = Vec::new();
    for (fmu, s) in slots.iter().enumerate() {
        for (index, v) in s.fmu.model_description().variables.iter().enumerate() {
            if v.causality == Causality::Output && v.ty != ScalarType::String {
                out.push(var_ref(fmu, index, v));
            }
        }
    }
    out
}

fn var_ref(fmu: usize, index: usize, v: &Variable) -> VarRef {
    VarRef {
        fmu,
        vr: v.vr,
        ty: match v.ty {
            ScalarType::Real => VarType::Real,
            ScalarType::Integer | ScalarType::Enumeration => VarType::Integer,
            ScalarType::Boolean => VarType::Boolean,
            ScalarType::String => VarType::String,
        },
        index,
    }
}

fn describe_unsettable(var: &Variable) -> String {
    match (var.causality, var.variability) {
        (_, Variability::Constant) => "it is a constant".into(),
        (Causality::Output, _) => "it is an output".into(),
        (Causality::CalculatedParameter, _) => "it is a calculated parameter".into(),
        (Causality::Independent, _) => "it is the independent variable".into(),
        (Causality::Parameter, v) => format!("it is a parameter with variability {v:?}"),
        (Causality::Local, _) => "it is a local variable".into(),
        (c, v) => format!("causality {c:?}, variability {v:?}"),
    }
}

fn check_bounds(name: &str, var: &Variable, value: &Value) -> Result<(), MasterError> {
    let x = match value {
        Value::Real(x) => *x,
        Value::Integer(i) => *i as f64,
        _ => return Ok(()),
    };
    let below = var.min.is_some_and(|m| x < m);
    let above = var.max.is_some_and(|m| x > m);
    if below || above || x.is_nan() {
        let lo = var.min.map_or("-inf".into(), |m| m.to_string());
        let hi = var.max.map_or("inf".into(), |m| m.to_string());
        return Err(MasterError::NotSettable {
            name: name.to_string(),
            reason: format!("{x} is outside its range [{lo}, {hi}]"),
        });
    }
    Ok(())
}

impl SimAccess for Master {
    fn time(&self) -> f64 {
        self.time
    }

    fn step_size(&self) -> f64 {
        self.experiment.step
    }

    fn stop_time(&self) -> f64 {
        self.experiment.stop_time
    }

    fn resolve(&self, name: &str) -> Result<VarRef, MasterError> {
        if let Some((prefix, rest)) = name.split_once('.') {
            if let Some(fmu) = self.slots.iter().position(|s| s.name == prefix) {
                let md = self.slots[fmu].fmu.model_description();
                if let Some(index) = md.variable_index(rest) {
                    return Ok(var_ref(fmu, index, &md.variables[index]));
                }
            }
        }
        let hits: Vec<(usize, usize)> = self
            .slots
            .iter()
            .enumerate()
            .filter_map(|(f, s)| {
                s.fmu
                    .model_description()
                    .variable_index(name)
                    .map(|i| (f, i))
            })
            .collect();
        match hits.as_slice() {
            [] => Err(MasterError::UnknownVariable(name.to_string())),
            [(fmu, index)] => Ok(var_ref(
                *fmu,
                *index,
                &self.slots[*fmu].fmu.model_description().variables[*index],
            )),
            many => Err(MasterError::AmbiguousVariable {
                name: name.to_string(),
                fmus: many
                    .iter()
                    .map(|(f, _)| self.slots[*f].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }

    fn get_real(&mut self, v: VarRef) -> Result<f64, MasterError> {
        self.typed(v, VarType::Real)?;
        match self.read(v)? {
            Value::Real(x) => Ok(x),
            _ => unreachable!("typed"),
        }
    }

    fn set_real(&mut self, v: VarRef, x: f64) -> Result<(), MasterError> {
        self.typed(v, VarType::Real)?;
        self.supervised_write(v, Value::Real(x))
    }

    fn get_integer(&mut self, v: VarRef) -> Result<i32, MasterError> {
        self.typed(v, VarType::Integer)?;
        match self.read(v)? {
            Value::Integer(i) => Ok(i),
            _ => unreachable!("typed"),
        }
    }

    fn set_integer(&mut self, v: VarRef, x: i32) -> Result<(), MasterError> {
        self.typed(v, VarType::Integer)?;
        self.supervised_write(v, Value::Integer(x))
    }

    fn get_boolean(&mut self, v: VarRef) -> Result<bool, MasterError> {
        self.typed(v, VarType::Boolean)?;
        match self.read(v)? {
            Value::Boolean(b) => Ok(b),
            _ => unreachable!("typed"),
        }
    }

    fn set_boolean(&mut self, v: VarRef, x: bool) -> Result<(), MasterError> {
        self.typed(v, VarType::Boolean)?;
        self.supervised_write(v, Value::Boolean(x))
    }

    fn get_string(&mut self, v: VarRef) -> Result<String, MasterError> {
        self.typed(v, VarType::String)?;
        match self.read(v)? {
            Value::String(s) => Ok(s),
            _ => unreachable!("typed"),
        }
    }

    fn set_string(&mut self, v: VarRef, x: &str) -> Result<(), MasterError> {
        self.typed(v, VarType::String)?;
        self.supervised_write(v, Value::String(x.to_string()))
    }

    fn name_of(&self, v: VarRef) -> String {
        format!("{}.{}", self.slots[v.fmu].name, self.var(v).name)
    }

    fn log(&mut self, msg: &str) {
        eprintln!("[t = {:.6} s] {msg}", self.time);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exp(t0: f64, t1: f64, h: f64) -> Experiment {
        Experiment {
            start_time: t0,
            stop_time: t1,
            step: h,
            tolerance: None,
        }
    }

    #[test]
    fn step_count_treats_near_integer_ratios_as_integers() {
        assert_eq!(exp(0.0, 0.3, 0.1).step_count(), 3);
        assert_eq!(exp(0.0, 1.0, 0.3).step_count(), 4);
        assert_eq!(exp(0.0, 1.0, 2.0).step_count(), 1);
        assert_eq!(exp(0.0, 10.0, 1e-3).step_count(), 10_000);
    }

    #[test]
    fn points_do_not_accumulate_rounding_and_end_exactly_at_stop() {
        let e = exp(0.0, 0.3, 0.1);
        assert_eq!(e.point(3), 0.3);
        let e = exp(0.0, 1.0, 0.3);
        assert_eq!(e.point(4), 1.0);
        assert_eq!(e.point(3), 3.0 * 0.3);
        let e = exp(0.0, 100.0, 0.01);
        // Summing 0.01 ten thousand times drifts; k·h does not.
        let summed: f64 = (0..7777).map(|_| 0.01).sum();
        assert_ne!(summed, 77.77);
        assert!((e.point(7777) - 77.77).abs() < 1e-12);
        assert_eq!(e.point(10_000), 100.0);
    }

    #[test]
    fn bad_experiments_are_refused() {
        assert!(exp(1.0, 1.0, 0.1).validate().is_err());
        assert!(exp(0.0, 1.0, 0.0).validate().is_err());
        assert!(exp(0.0, 1.0, -0.1).validate().is_err());
        assert!(exp(0.0, f64::NAN, 0.1).validate().is_err());
        assert!(exp(0.0, 1.0, 0.1).validate().is_ok());
    }
}
