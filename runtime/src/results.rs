//! Recording results: the [`ResultSink`] the master writes rows to, a CSV writer in FMPy's
//! format ([`CsvWriter`]), an in-memory [`Recording`] (for plots) and [`Tee`] to do both.
//!
//! # CSV format (as `fmpy simulate` writes it)
//! Comma separated; one header line with every name in double quotes, `"time"` first; one row
//! per communication point. Reals are written with the shortest text that reads back to the
//! same f64 (scientific notation below 1e-5 or from 1e16 up), Integers as integers, Booleans
//! as 0/1. Rows are flushed at least every [`CsvWriter::FLUSH_INTERVAL`], and on
//! [`ResultSink::flush`], so an interrupted or failed run leaves a readable file holding
//! every row computed up to (nearly) the end.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::error::MasterError;

/// One recorded column.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Variable name (instance-qualified when several FMUs run).
    pub name: String,
    /// Unit, if declared.
    pub unit: Option<String>,
    /// Boolean (written as 0/1).
    pub boolean: bool,
    /// Piecewise constant between communication points (Integer, Boolean or discrete Real):
    /// plotted as steps.
    pub discrete: bool,
    /// Display unit for plots: (name, factor, offset) with display = factor·value + offset.
    /// The CSV keeps SI values, as FMPy does.
    pub display: Option<(String, f64, f64)>,
}

/// Receives the rows of a run.
pub trait ResultSink {
    /// Called once with the columns (time not included), before the first row.
    fn begin(&mut self, columns: &[Column]) -> Result<(), MasterError>;
    /// One row: time, s, and one value per column (Booleans as 0.0/1.0).
    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), MasterError>;
    /// Makes everything written so far durable.
    fn flush(&mut self) -> Result<(), MasterError>;
}

/// Writes rows to a CSV file in FMPy's format.
pub struct CsvWriter {
    path: PathBuf,
    out: Option<csv::Writer<BufWriter<File>>>,
    booleans: Vec<bool>,
    last_flush: Instant,
    record: csv::StringRecord,
}

impl CsvWriter {
    /// Longest time rows stay in memory before they are flushed to the file.
    pub const FLUSH_INTERVAL: Duration = Duration::from_millis(250);

    /// Creates (truncates) the file at `path`.
    pub fn create(path: &Path) -> Result<Self, MasterError> {
        let file = File::create(path)
            .map_err(|e| MasterError::Results(format!("cannot create {}: {e}", path.display())))?;
        let out = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Never)
            .from_writer(BufWriter::new(file));
        Ok(Self {
            path: path.to_path_buf(),
            out: Some(out),
            booleans: Vec::new(),
            last_flush: Instant::now(),
            record: csv::StringRecord::new(),
        })
    }

    fn io_error(&self, e: impl std::fmt::Display) -> MasterError {
        MasterError::Results(format!("writing {}: {e}", self.path.display()))
    }
}

/// Formats a Real so it reads back bit-identical, in the `%g` spirit of FMPy's `%.16g`.
pub fn format_real(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl ResultSink for CsvWriter {
    fn begin(&mut self, columns: &[Column]) -> Result<(), MasterError> {
        self.booleans = columns.iter().map(|c| c.boolean).collect();
        let out = self.out.take().expect("writer present");
        let file = out.into_inner().map_err(|e| self.io_error(e.error()))?;
        // The header is quoted, the numbers are not: two writers over one buffered file.
        let mut header = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Always)
            .from_writer(file);
        header
            .write_record(std::iter::once("time").chain(columns.iter().map(|c| c.name.as_str())))
            .map_err(|e| self.io_error(e))?;
        let file = header.into_inner().map_err(|e| self.io_error(e.error()))?;
        self.out = Some(
            csv::WriterBuilder::new()
                .quote_style(csv::QuoteStyle::Never)
                .from_writer(file),
        );
        self.flush()
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), MasterError> {
        self.record.clear();
        self.record.push_field(&format_real(time));
        for (i, &v) in values.iter().enumerate() {
            if self.booleans.get(i).copied().unwrap_or(false) {
                self.record.push_field(if v != 0.0 { "1" } else { "0" });
            } else {
                self.record.push_field(&format_real(v));
            }
        }
        let out = self.out.as_mut().expect("writer present");
        if let Err(e) = out.write_record(&self.record) {
            return Err(self.io_error(e));
        }
        if self.last_flush.elapsed() >= Self::FLUSH_INTERVAL {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), MasterError> {
        self.last_flush = Instant::now();
        let out = self.out.as_mut().expect("writer present");
        if let Err(e) = out.flush() {
            return Err(self.io_error(e));
        }
        Ok(())
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        if let Some(out) = self.out.as_mut() {
            let _ = out.flush();
        }
    }
}

/// Rows kept in memory (for plots and tests).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// The columns (time not included).
    pub columns: Vec<Column>,
    /// Times, s.
    pub time: Vec<f64>,
    /// `values[j][i]`: column j at time i.
    pub values: Vec<Vec<f64>>,
}

impl ResultSink for Recording {
    fn begin(&mut self, columns: &[Column]) -> Result<(), MasterError> {
        self.columns = columns.to_vec();
        self.time.clear();
        self.values = vec![Vec::new(); columns.len()];
        Ok(())
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), MasterError> {
        self.time.push(time);
        for (col, &v) in self.values.iter_mut().zip(values) {
            col.push(v);
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), MasterError> {
        Ok(())
    }
}

/// Sends every row to two sinks.
pub struct Tee<'a> {
    /// First sink.
    pub a: &'a mut dyn ResultSink,
    /// Second sink.
    pub b: &'a mut dyn ResultSink,
}

impl ResultSink for Tee<'_> {
    fn begin(&mut self, columns: &[Column]) -> Result<(), MasterError> {
        self.a.begin(columns)?;
        self.b.begin(columns)
    }

    fn row(&mut self, time: f64, values: &[f64]) -> Result<(), MasterError> {
        self.a.row(time, values)?;
        self.b.row(time, values)
    }

    fn flush(&mut self) -> Result<(), MasterError> {
        let a = self.a.flush();
        let b = self.b.flush();
        a.and(b)
    }
}
