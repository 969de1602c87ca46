//! [`SimAccess`] for [`Master`]: what a supervisor reads and writes, with the checks of a
//! write during the run (inputs and tunable parameters only, not connected, within bounds).

use super::config::{check_bounds, describe_unsettable, var_ref};
use super::{Master, SimAccess, VarRef, VarType};
use crate::error::MasterError;
use crate::fmi::model_description::Value;

impl Master {
    pub(super) fn typed(&self, v: VarRef, expected: VarType) -> Result<(), MasterError> {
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
    pub(super) fn supervised_write(&mut self, v: VarRef, value: Value) -> Result<(), MasterError> {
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
        check_bounds(|| self.name_of(v), var, &value)?;
        self.write(v, &value)
    }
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
