//! The value cache: what was read from each FMU at the current communication point (one
//! batched FMI call per FMU and type for a result row), and writes, which invalidate the
//! written FMU's values.

use super::{Master, VarRef, VarType};
use crate::error::MasterError;
use crate::fmi::model_description::Value;
use crate::results::ResultSink;

impl Master {
    pub(super) fn clear_caches(&mut self) {
        for s in &mut self.slots {
            s.cache.iter_mut().for_each(|c| *c = None);
        }
    }

    /// Reads the recorded variables (one batched FMI call per FMU and type) and writes a row.
    pub(super) fn write_row(&mut self, sink: &mut dyn ResultSink) -> Result<(), MasterError> {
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

    pub(super) fn fill_cache_batched(&mut self) -> Result<(), MasterError> {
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
    pub(super) fn fetch(
        &mut self,
        fmu: usize,
        ty: VarType,
        vars: &[VarRef],
    ) -> Result<(), MasterError> {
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
    pub(super) fn read(&mut self, v: VarRef) -> Result<Value, MasterError> {
        if let Some(value) = &self.slots[v.fmu].cache[v.index] {
            return Ok(value.clone());
        }
        self.fetch(v.fmu, v.ty, &[v])?;
        Ok(self.slots[v.fmu].cache[v.index]
            .clone()
            .expect("just fetched"))
    }

    /// Writes one variable and drops its FMU's cached values (outputs may depend on it).
    pub(super) fn write(&mut self, v: VarRef, value: &Value) -> Result<(), MasterError> {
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
}
