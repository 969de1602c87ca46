//! Configuring a run before it starts: instantiating the FMUs, resolving names (with
//! suggestions for a mistyped one), connections between FMUs, start values, recorded columns,
//! and the checks on each.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use super::cache::ValueCache;
use super::{Experiment, Master, MasterOptions, Slot, Stage, VarRef, VarType};
use crate::error::MasterError;
use crate::fmi::instance::{Fmu, Instance};
use crate::fmi::model_description::{Causality, Value, Variability, Variable};
use crate::master::SimAccess;
use crate::results::Column;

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
                cache: ValueCache::new(n),
            });
        }
        check_fixed_step_fmus(&slots, &experiment)?;
        let recorded = default_recorded(&slots);
        Ok(Self {
            slots,
            connections: Vec::new(),
            propagated: Vec::new(),
            pending: Vec::new(),
            recorded,
            row_plan: None,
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

    pub(super) fn configuring(&self, what: &str) -> Result<(), MasterError> {
        if self.stage == Stage::Configuring {
            Ok(())
        } else {
            Err(MasterError::Config(format!(
                "{what} is only possible before the run starts"
            )))
        }
    }

    /// [`SimAccess::resolve`] with close matches suggested for a mistyped name.
    pub(super) fn lookup(&self, name: &str) -> Result<VarRef, MasterError> {
        self.resolve(name)
            .map_err(|e| with_suggestions(e, &self.variable_names()))
    }

    pub(super) fn var(&self, v: VarRef) -> &Variable {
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
        check_bounds(|| full.clone(), var, &value)?;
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
        self.row_plan = None;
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

    pub(super) fn column_name(&self, v: VarRef) -> String {
        if self.slots.len() == 1 {
            self.var(v).name.clone()
        } else {
            self.name_of(v)
        }
    }
}

/// An FMU that cannot handle a variable communication step needs steps that divide the
/// interval: a shorter last step would be refused by it.
pub(super) fn check_fixed_step_fmus(slots: &[Slot], exp: &Experiment) -> Result<(), MasterError> {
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
pub(super) fn with_suggestions(err: MasterError, known: &[String]) -> MasterError {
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

pub(super) fn default_recorded(slots: &[Slot]) -> Vec<VarRef> {
    let mut out = Vec::new();
    for (fmu, s) in slots.iter().enumerate() {
        for (index, v) in s.fmu.model_description().variables.iter().enumerate() {
            if v.causality == Causality::Output && v.ty != VarType::String {
                out.push(var_ref(fmu, index, v));
            }
        }
    }
    out
}

pub(super) fn var_ref(fmu: usize, index: usize, v: &Variable) -> VarRef {
    VarRef {
        fmu,
        vr: v.vr,
        ty: v.ty,
        index,
    }
}

pub(super) fn describe_unsettable(var: &Variable) -> String {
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

/// Checks `value` against the variable's min/max; `name` (formatted only for the error: this runs
/// at every supervised write) names it in the message.
pub(super) fn check_bounds(
    name: impl FnOnce() -> String,
    var: &Variable,
    value: &Value,
) -> Result<(), MasterError> {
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
            name: name(),
            reason: format!("{x} is outside its range [{lo}, {hi}]"),
        });
    }
    Ok(())
}
