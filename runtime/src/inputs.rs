//! Time-varying inputs from a CSV table (`trrex simulate --input-file`), as FMPy reads them.
//!
//! The file's first column is `time` (s, non-decreasing); every other column is an input
//! variable by name. Values at time t follow FMPy's `fmpy.simulation.Input`:
//! - before the first row / after the last: the first / last value is held;
//! - continuous Reals (variability `continuous`): linear interpolation between the rows
//!   around t; two rows with the same time are a discontinuity, and at that time the value
//!   *after* it (the last of the equal-time rows) is applied;
//! - Integers, Booleans and discrete Reals: piecewise constant, the value of the last row with
//!   time ≤ t (Booleans: non-zero or `true` is true).
//!
//! As in FMPy, the value at the start time is written in initialization mode without the
//! after-event rule (the left value of a discontinuity there), and at every communication
//! point before the step with it. Times are compared like FMPy's `math.isclose` (relative
//! 1e-9). Unlike FMPy, the communication points are not moved onto the table's event times
//! (the master keeps a fixed step): a discontinuity between two points takes effect at the
//! next one.

use std::path::Path;

use crate::error::MasterError;
use crate::master::{Control, Master, SimAccess, Supervisor, VarRef, VarType};

/// The time table read from the file: `time[i]` and one value row per column.
#[derive(Clone, Debug, PartialEq)]
pub struct InputTable {
    /// Row times, s, non-decreasing.
    pub time: Vec<f64>,
    /// Column names (the header without `time`).
    pub names: Vec<String>,
    /// `values[c][i]`: column c at row i.
    pub values: Vec<Vec<f64>>,
}

impl InputTable {
    /// Reads and checks a CSV file (see the module docs).
    pub fn from_path(path: &Path) -> Result<Self, MasterError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| MasterError::Config(format!("input file {}: {e}", path.display())))?;
        Self::parse(&text)
            .map_err(|e| MasterError::Config(format!("input file {}: {e}", path.display())))
    }

    /// Parses CSV text: a header `time,<name>,…` (quotes allowed) and numeric rows.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(true)
            .from_reader(text.as_bytes());
        let header = reader.headers().map_err(|e| e.to_string())?.clone();
        let mut cols = header.iter();
        match cols.next() {
            Some(first) if first.eq_ignore_ascii_case("time") => {}
            other => {
                return Err(format!(
                    "the first column must be 'time', not '{}'",
                    other.unwrap_or_default()
                ))
            }
        }
        let names: Vec<String> = cols.map(String::from).collect();
        if names.is_empty() {
            return Err("no input columns after 'time'".into());
        }
        let mut table = Self {
            time: Vec::new(),
            values: vec![Vec::new(); names.len()],
            names,
        };
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(|e| e.to_string())?;
            let line = i + 2;
            if record.len() != table.names.len() + 1 {
                return Err(format!(
                    "line {line} has {} fields, the header {}",
                    record.len(),
                    table.names.len() + 1
                ));
            }
            let mut fields = record
                .iter()
                .zip(std::iter::once("time").chain(table.names.iter().map(String::as_str)));
            let (t, _) = fields.next().unwrap_or(("", "time"));
            let t = number(t, "time", line)?;
            if let Some(&prev) = table.time.last() {
                if t < prev {
                    return Err(format!(
                        "line {line}: time {t} s is before the previous row's {prev} s \
                         (times must not decrease)"
                    ));
                }
            }
            table.time.push(t);
            for (c, (field, name)) in fields.enumerate() {
                table.values[c].push(number(field, name, line)?);
            }
        }
        if table.time.is_empty() {
            return Err("no data rows".into());
        }
        Ok(table)
    }

    /// The value of column `c` at time `t` (see the module docs for `discrete`, `after_event`).
    pub fn value(&self, c: usize, t: f64, discrete: bool, after_event: bool) -> f64 {
        interpolate(t, &self.time, &self.values[c], discrete, after_event)
    }
}

fn number(field: &str, name: &str, line: usize) -> Result<f64, String> {
    let x = match field {
        "true" => 1.0,
        "false" => 0.0,
        f => f
            .parse::<f64>()
            .map_err(|_| format!("line {line}, column '{name}': '{field}' is not a number"))?,
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!(
            "line {line}, column '{name}': {field} is not a finite number"
        ))
    }
}

/// FMPy's `math.isclose(a, b)` (relative tolerance 1e-9, no absolute tolerance).
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// FMPy's `Input.interpolate` for one column: `t` non-decreasing, `y` of the same length.
pub fn interpolate(time: f64, t: &[f64], y: &[f64], discrete: bool, after_event: bool) -> f64 {
    let n = t.len();
    if n < 2 {
        return y[0];
    }
    // numpy.searchsorted(t, time, side='left'): the first index with t[i] >= time.
    let i0 = t.partition_point(|&ti| ti < time);
    if i0 == 0 {
        return y[0];
    }
    if i0 == n {
        return y[n - 1];
    }
    if discrete {
        let mut i = i0 - 1;
        if after_event {
            while i + 1 < n && (t[i + 1] < time || close(time, t[i + 1])) {
                i += 1;
            }
        }
        return y[i];
    }
    let mut i = i0;
    if close(time, t[i]) && i < n - 1 && close(t[i], t[i + 1]) {
        // A discontinuity at `time`: the value after it, or the first of the equal rows.
        if after_event {
            while i < n - 1 && close(t[i], t[i + 1]) {
                i += 1;
            }
        }
        return y[i];
    }
    let (t0, t1) = (t[i - 1], t[i]);
    let w0 = (t1 - time) / (t1 - t0);
    w0 * y[i - 1] + (1.0 - w0) * y[i]
}

/// One table column bound to an FMU input.
#[derive(Clone, Copy, Debug)]
struct Binding {
    column: usize,
    var: VarRef,
    discrete: bool,
}

/// Applies an [`InputTable`] at every communication point, then hands over to an optional
/// inner supervisor (a mission script may still override an input afterwards).
pub struct InputFeeder<'a> {
    table: InputTable,
    bindings: Vec<Binding>,
    inner: Option<&'a mut dyn Supervisor>,
}

impl<'a> InputFeeder<'a> {
    /// Binds every column to an input of `master` (unknown names get close-match suggestions,
    /// non-inputs and connected inputs are refused) and sets the start-time values as start
    /// values for initialization.
    pub fn bind(table: InputTable, master: &mut Master) -> Result<Self, MasterError> {
        let mut bindings = Vec::with_capacity(table.names.len());
        for (column, name) in table.names.iter().enumerate() {
            let (var, discrete) = master.input_variable(name)?;
            let binding = Binding {
                column,
                var,
                discrete,
            };
            let x = table.value(column, master.experiment().start_time, discrete, false);
            master.set_value(name, &as_text(var.ty, x, name)?)?;
            bindings.push(binding);
        }
        Ok(Self {
            table,
            bindings,
            inner: None,
        })
    }

    /// Runs `inner` after the inputs are applied at each point.
    pub fn with_inner(mut self, inner: Option<&'a mut dyn Supervisor>) -> Self {
        self.inner = inner;
        self
    }

    fn apply(&self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        let t = sim.time();
        for b in &self.bindings {
            let x = self.table.value(b.column, t, b.discrete, true);
            match b.var.ty {
                VarType::Real => sim.set_real(b.var, x)?,
                VarType::Integer => sim.set_integer(b.var, x.round() as i32)?,
                VarType::Boolean => sim.set_boolean(b.var, x != 0.0)?,
                VarType::String => unreachable!("refused by Master::input_variable"),
            }
        }
        Ok(())
    }
}

/// A table value as `Master::set_value` text for the variable's type; Integers must be whole.
fn as_text(ty: VarType, x: f64, name: &str) -> Result<String, MasterError> {
    Ok(match ty {
        VarType::Real => format!("{x:?}"),
        VarType::Integer if x.fract() == 0.0 && x.abs() <= i32::MAX as f64 => {
            format!("{}", x as i32)
        }
        VarType::Integer => {
            return Err(MasterError::Config(format!(
                "input file: column '{name}' is an Integer input, {x} is not a whole number"
            )))
        }
        VarType::Boolean => (x != 0.0).to_string(),
        VarType::String => {
            return Err(MasterError::Config(format!(
                "input file: '{name}' is a String input, which a table cannot drive"
            )))
        }
    })
}

impl Supervisor for InputFeeder<'_> {
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        match self.inner.as_deref_mut() {
            Some(s) => s.start(sim),
            None => Ok(Control::Continue),
        }
    }

    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        self.apply(sim)?;
        match self.inner.as_deref_mut() {
            Some(s) => s.step(sim),
            None => Ok(Control::Continue),
        }
    }

    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        match self.inner.as_deref_mut() {
            Some(s) => s.finish(sim),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // FMPy's own test table (tests/test_input.py): two continuous signals.
    const T: [f64; 4] = [0.0, 1.0, 2.0, 3.0];
    const Y1: [f64; 4] = [0.0, 0.0, 3.0, 3.0];
    const Y2: [f64; 4] = [-1.0, 0.0, 1.0, 2.0];

    #[test]
    fn continuous_interpolation_holds_outside_and_is_linear_inside() {
        let f = |t, y: &[f64]| interpolate(t, &T, y, false, true);
        assert_eq!((f(-1.0, &Y1), f(-1.0, &Y2)), (0.0, -1.0), "hold first");
        assert_eq!((f(1.0, &Y1), f(1.0, &Y2)), (0.0, 0.0), "on a sample");
        assert_eq!((f(1.5, &Y1), f(1.5, &Y2)), (1.5, 0.5), "linear");
        assert_eq!((f(4.0, &Y1), f(4.0, &Y2)), (3.0, 2.0), "hold last");
    }

    #[test]
    fn a_repeated_time_is_a_discontinuity_applied_after_the_event() {
        // u = 0 until 1 s, jumps to 2, ramps to 4 at 2 s.
        let t = [0.0, 1.0, 1.0, 2.0];
        let y = [0.0, 0.0, 2.0, 4.0];
        assert_eq!(interpolate(1.0, &t, &y, false, true), 2.0, "right limit");
        assert_eq!(interpolate(1.0, &t, &y, false, false), 0.0, "left limit");
        assert_eq!(
            interpolate(1.0 - 1e-12, &t, &y, false, true),
            2.0,
            "isclose"
        );
        assert_eq!(interpolate(0.5, &t, &y, false, true), 0.0);
        assert_eq!(interpolate(1.5, &t, &y, false, true), 3.0);
    }

    #[test]
    fn discrete_values_are_held_from_the_last_row_at_or_before_t() {
        let t = [0.0, 5.0, 25.0];
        let y = [0.0, 1.0, 0.0];
        let d = |time| interpolate(time, &t, &y, true, true);
        assert_eq!(d(0.0), 0.0);
        assert_eq!(d(4.99), 0.0);
        assert_eq!(d(5.0), 1.0, "a row's value from its own time on");
        assert_eq!(d(24.99), 1.0, "not interpolated");
        assert_eq!(d(25.0), 0.0);
        assert_eq!(d(100.0), 0.0);
        // Without the after-event rule (initialization) the previous row holds at 5 s.
        assert_eq!(interpolate(5.0, &t, &y, true, false), 0.0);
        assert_eq!(interpolate(3.0, &[1.0], &[7.0], true, true), 7.0, "one row");
    }

    #[test]
    fn parse_reads_fmpy_csv_and_refuses_bad_tables() {
        let table = InputTable::parse("\"time\",\"actuate\",u\n0,false,1.5\n5,true,2\n").unwrap();
        assert_eq!(table.names, ["actuate", "u"]);
        assert_eq!(table.time, [0.0, 5.0]);
        assert_eq!(table.values, [vec![0.0, 1.0], vec![1.5, 2.0]]);
        for (text, why) in [
            ("t,u\n0,1\n", "first column must be 'time'"),
            ("time\n0\n", "no input columns"),
            ("time,u\n", "no data rows"),
            ("time,u\n1,0\n0,1\n", "line 3: time 0 s is before"),
            (
                "time,u\n0,NaN\n",
                "line 2, column 'u': NaN is not a finite number",
            ),
            ("time,u\n0,x\n", "'x' is not a number"),
            ("time,u\n0,1,2\n", "line 2 has 3 fields"),
        ] {
            let err = InputTable::parse(text).unwrap_err();
            assert!(err.contains(why), "{text:?}: {err}");
            assert!(!err.contains('\n'), "one line: {err}");
        }
    }
}
