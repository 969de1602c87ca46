//! The contract between a model and the FMI layer (the role of `model.c` next to
//! `fmi2Functions.c` in the Modelica Reference FMUs).
//!
//! The layer ([`crate::instance`]) owns the FMI state machine, time, stop time, value-reference
//! lookup, type/causality/variability/range checks, logging and FMU-state bookkeeping. A model
//! only stores values, computes, and says what went wrong in plain words. Calls reach a model
//! only after the layer has checked them: a `set_real` sees a known Real variable that may be
//! set now, with a finite value inside its min/max.

use crate::variable::Variable;
use std::path::Path;

/// `<DefaultExperiment>` of modelDescription.xml.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// `startTime`, s.
    pub start_time: f64,
    /// `stopTime`, s.
    pub stop_time: f64,
    /// `stepSize` (suggested communication step), s.
    pub step_size: f64,
    /// `tolerance` (relative), if the model has one to suggest.
    pub tolerance: Option<f64>,
}

/// What describes a model in modelDescription.xml besides its variables.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the shared library's file stem and the zip's binary name.
    pub model_identifier: &'static str,
    /// `description`.
    pub description: &'static str,
    /// `version` of the model; part of the GUID.
    pub version: &'static str,
    /// `author`.
    pub author: &'static str,
    /// `license`.
    pub license: &'static str,
    /// `<DefaultExperiment>`.
    pub default_experiment: DefaultExperiment,
}

/// Result of [`FmuModel::do_step`].
#[derive(Clone, Debug, PartialEq)]
pub enum StepOutcome {
    /// The model reached the end of the step.
    Complete,
    /// The model could not complete the step; it stopped at `last_successful_time` (s) and
    /// cannot go on from there (`fmi2Discard`, `fmi2LastSuccessfulTime` answers).
    Discard {
        /// Time the model's state belongs to, s.
        last_successful_time: f64,
        /// Why, for the logger.
        message: String,
    },
    /// The model reached the end of the step and asks the importer to stop
    /// (`fmi2Discard` with `fmi2Terminated` = true).
    Terminate {
        /// Why, for the logger.
        message: String,
    },
    /// The model failed in a way that leaves it unusable (`fmi2Error`).
    Error(String),
}

/// A model exported as an FMI 2.0 co-simulation FMU by [`crate::export_fmi2!`].
///
/// `Clone` is the FMU state (`fmi2GetFMUstate`): a clone must continue bit for bit like the
/// original. Instances share nothing: no globals with mutable state.
pub trait FmuModel: Clone + Send + Sized + 'static {
    /// Model metadata.
    const INFO: ModelInfo;

    /// The variable table; checked by [`crate::variable::check_table`] in the model's tests.
    fn variables() -> &'static [Variable];

    /// A model holding the default (start) values of every variable. `resources` is the
    /// unpacked `resources/` folder when the importer gave a usable location.
    fn instantiate(resources: Option<&Path>) -> Result<Self, String>;

    /// Reads a Real variable (the layer has checked `var` is Real).
    fn get_real(&self, var: &Variable) -> Result<f64, String>;
    /// Writes a Real variable (checked: settable now, finite, within min/max).
    fn set_real(&mut self, var: &Variable, value: f64) -> Result<(), String>;

    /// Reads an Integer variable.
    fn get_integer(&self, var: &Variable) -> Result<i32, String> {
        Err(format!("`{}` is not an Integer of this model", var.name))
    }
    /// Writes an Integer variable (checked: settable now, within min/max).
    fn set_integer(&mut self, var: &Variable, _value: i32) -> Result<(), String> {
        Err(format!("`{}` is not an Integer of this model", var.name))
    }
    /// Reads a Boolean variable.
    fn get_boolean(&self, var: &Variable) -> Result<bool, String> {
        Err(format!("`{}` is not a Boolean of this model", var.name))
    }
    /// Writes a Boolean variable (checked: settable now).
    fn set_boolean(&mut self, var: &Variable, _value: bool) -> Result<(), String> {
        Err(format!("`{}` is not a Boolean of this model", var.name))
    }
    /// Reads a String variable.
    fn get_string(&self, var: &Variable) -> Result<String, String> {
        Err(format!("`{}` is not a String of this model", var.name))
    }
    /// Writes a String variable (checked: settable now).
    fn set_string(&mut self, var: &Variable, _value: &str) -> Result<(), String> {
        Err(format!("`{}` is not a String of this model", var.name))
    }

    /// `fmi2EnterInitializationMode`: parameters set so far are final unless exact ones are
    /// set again; `start_time` s is the experiment's start.
    fn enter_initialization(&mut self, _start_time: f64) -> Result<(), String> {
        Ok(())
    }
    /// `fmi2ExitInitializationMode`: build the simulation from the parameters.
    fn exit_initialization(&mut self) -> Result<(), String>;

    /// Integrates from `t` (s, the current communication point) exactly to `t + h`.
    fn do_step(&mut self, t: f64, h: f64) -> StepOutcome;

    /// Model events worth telling the user since the last call (e.g. a monitor that latched),
    /// logged under `logEvents`. Called after a step only while that category is enabled, so
    /// a model should derive them from its state rather than queue them.
    fn take_events(&mut self) -> Vec<String> {
        Vec::new()
    }

    /// Serializes the model (an FMU state) into bytes that hold no pointers.
    fn serialize(&self) -> Result<Vec<u8>, String>;
    /// The inverse of [`FmuModel::serialize`], in the instance whose resources folder is
    /// `resources` (a state may come from another process, where the FMU was unpacked
    /// elsewhere).
    fn deserialize(bytes: &[u8], resources: Option<&Path>) -> Result<Self, String>;
}
