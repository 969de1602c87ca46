//! The value cache: what was read from each FMU at the current communication point, and the
//! plan of a result row (one batched FMI call per FMU and type), and writes, which invalidate
//! the written FMU's values.
//!
//! Nothing here allocates per communication step: the row plan and its buffers are built once
//! (at the first row), clearing the cache touches only the entries that were filled, and
//! reads and writes of single variables go through fixed-size arrays.

use super::{Master, VarRef, VarType};
use crate::error::MasterError;
use crate::fmi::model_description::Value;
use crate::results::ResultSink;

/// The values read from one FMU at the current communication point, by variable index.
#[derive(Debug)]
pub(super) struct ValueCache {
    values: Vec<Option<Value>>,
    /// Indices of the entries that hold a value (what `clear` must reset).
    filled: Vec<usize>,
}

impl ValueCache {
    /// An empty cache for `n` variables.
    pub(super) fn new(n: usize) -> Self {
        Self {
            values: vec![None; n],
            filled: Vec::with_capacity(n),
        }
    }

    fn get(&self, index: usize) -> Option<&Value> {
        self.values[index].as_ref()
    }

    fn set(&mut self, index: usize, value: Value) {
        if self.values[index].is_none() {
            self.filled.push(index);
        }
        self.values[index] = Some(value);
    }

    /// Forgets every value (cost: the number of values held, not of variables).
    fn clear(&mut self) {
        for &i in &self.filled {
            self.values[i] = None;
        }
        self.filled.clear();
    }
}

/// The recorded variables of one FMU and type: one FMI call per row.
#[derive(Debug)]
struct RowGroup {
    fmu: usize,
    ty: VarType,
    vrs: Vec<u32>,
    /// Variable index (cache entry) and row column of each value.
    targets: Vec<(usize, usize)>,
    reals: Vec<f64>,
    integers: Vec<i32>,
    booleans: Vec<bool>,
}

/// How a result row is read, and its buffer: built once from the recorded variables.
#[derive(Debug)]
pub(super) struct RowPlan {
    groups: Vec<RowGroup>,
    row: Vec<f64>,
}

impl RowPlan {
    fn new(recorded: &[VarRef], fmus: usize) -> Self {
        let mut groups = Vec::new();
        for fmu in 0..fmus {
            for ty in [VarType::Real, VarType::Integer, VarType::Boolean] {
                let members: Vec<(usize, &VarRef)> = recorded
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.fmu == fmu && v.ty == ty)
                    .collect();
                if members.is_empty() {
                    continue;
                }
                let n = members.len();
                groups.push(RowGroup {
                    fmu,
                    ty,
                    vrs: members.iter().map(|(_, v)| v.vr).collect(),
                    targets: members.iter().map(|(col, v)| (v.index, *col)).collect(),
                    reals: vec![0.0; if ty == VarType::Real { n } else { 0 }],
                    integers: vec![0; if ty == VarType::Integer { n } else { 0 }],
                    booleans: vec![false; if ty == VarType::Boolean { n } else { 0 }],
                });
            }
        }
        Self {
            groups,
            row: vec![0.0; recorded.len()],
        }
    }
}

impl Master {
    pub(super) fn clear_caches(&mut self) {
        for s in &mut self.slots {
            s.cache.clear();
        }
    }

    /// Reads the recorded variables (one batched FMI call per FMU and type, into the cache as
    /// well, where a supervisor's reads at this point find them) and writes a row.
    pub(super) fn write_row(&mut self, sink: &mut dyn ResultSink) -> Result<(), MasterError> {
        let mut plan = match self.row_plan.take() {
            Some(p) => p,
            None => RowPlan::new(&self.recorded, self.slots.len()),
        };
        let filled = self.fill_row(&mut plan);
        let written = filled.and_then(|()| sink.row(self.time, &plan.row));
        self.row_plan = Some(plan);
        written
    }

    fn fill_row(&mut self, plan: &mut RowPlan) -> Result<(), MasterError> {
        let row = &mut plan.row;
        for g in &mut plan.groups {
            let slot = &mut self.slots[g.fmu];
            match g.ty {
                VarType::Real => {
                    slot.instance.get_real(&g.vrs, &mut g.reals)?;
                    for (&(index, col), &x) in g.targets.iter().zip(&g.reals) {
                        slot.cache.set(index, Value::Real(x));
                        row[col] = x;
                    }
                }
                VarType::Integer => {
                    slot.instance.get_integer(&g.vrs, &mut g.integers)?;
                    for (&(index, col), &i) in g.targets.iter().zip(&g.integers) {
                        slot.cache.set(index, Value::Integer(i));
                        row[col] = f64::from(i);
                    }
                }
                VarType::Boolean => {
                    slot.instance.get_boolean(&g.vrs, &mut g.booleans)?;
                    for (&(index, col), &b) in g.targets.iter().zip(&g.booleans) {
                        slot.cache.set(index, Value::Boolean(b));
                        row[col] = f64::from(u8::from(b));
                    }
                }
                VarType::String => unreachable!("Strings are never recorded"),
            }
        }
        Ok(())
    }

    /// Reads one variable, from the cache when it was read at this point already.
    pub(super) fn read(&mut self, v: VarRef) -> Result<Value, MasterError> {
        let slot = &mut self.slots[v.fmu];
        if let Some(value) = slot.cache.get(v.index) {
            return Ok(value.clone());
        }
        let vrs = [v.vr];
        let value = match v.ty {
            VarType::Real => {
                let mut out = [0.0];
                slot.instance.get_real(&vrs, &mut out)?;
                Value::Real(out[0])
            }
            VarType::Integer => {
                let mut out = [0];
                slot.instance.get_integer(&vrs, &mut out)?;
                Value::Integer(out[0])
            }
            VarType::Boolean => {
                let mut out = [false];
                slot.instance.get_boolean(&vrs, &mut out)?;
                Value::Boolean(out[0])
            }
            VarType::String => {
                let mut texts = slot.instance.get_string(&vrs)?;
                Value::String(texts.pop().unwrap_or_default())
            }
        };
        slot.cache.set(v.index, value.clone());
        Ok(value)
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
        slot.cache.clear();
        Ok(())
    }
}
