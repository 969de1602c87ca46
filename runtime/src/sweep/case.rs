//! Running one case: its derived values, one simulation (or, with a `[search]`, the runs of
//! the search), its metrics, as the cells of its result row.
//!
//! # The search
//! For `goal = "max"` (mirrored for `"min"`): the predicate is evaluated on a run at `start`;
//! if it fails there the case has no value (`search = "fails at start"`). Otherwise the value
//! is raised by `step` (growing by `growth` each time) until the predicate fails or `limit` is
//! reached (`"at limit"`); the bracket [last value that works, first that fails] is then halved
//! until it is no wider than `resolution` (`"bracketed"`). The result is the last value that
//! worked; `failed_at` is the closest value that did not, and `failure` says why (the
//! predicate was false, or the run's error when `on_error = "false"`). Metrics describe the
//! run at the result, `[search.at_failure]` metrics the run at `failed_at`.

use std::rc::Rc;
use std::sync::atomic::AtomicBool;

use super::expr::{Against, Evaluator, RunData};
use super::simulate::{self, RunFailure, RunRequest};
use super::study::{study_values, Expr, Goal, Search, Study};
use super::value::{dynamic_cell, one_line, real_cell, CaseValue};

/// What running a case gave.
#[derive(Debug)]
pub enum CaseOutcome {
    /// The result cells after the case's own values, in the header's order (derived values,
    /// search columns, metrics, `stopped`, `error`).
    Done(Vec<String>),
    /// Interrupted before it finished: no row.
    Interrupted,
}

/// How cases run (shared by every case of a sweep).
pub struct CaseControl<'a> {
    /// Set by Ctrl-C.
    pub interrupt: &'a AtomicBool,
    /// Print script messages, labelled with the case.
    pub verbose: bool,
}

/// The result cells of case `index` (see [`CaseOutcome::Done`]).
pub fn run_case(study: &Study, index: usize, ctl: &CaseControl<'_>) -> CaseOutcome {
    if study.isolate {
        return super::isolated::run_isolated(study, index, ctl);
    }
    let label = format!("case {index}");
    let runner = Runner {
        study,
        index,
        ctl,
        label: ctl.verbose.then_some(label.as_str()),
    };
    let result = match &study.search {
        None => runner.plain(),
        Some(s) => runner.search(s),
    };
    match result {
        Ok(cells) => CaseOutcome::Done(cells),
        Err(RunFailure::Interrupted) => CaseOutcome::Interrupted,
        Err(e) => CaseOutcome::Done(error_row(study, &e.message())),
    }
}

/// Number of result cells after the case's own values.
pub fn result_width(study: &Study) -> usize {
    let search = study
        .search
        .as_ref()
        .map_or(0, |s| SEARCH_COLUMNS.len() + s.at_failure.len());
    study.derive.len() + search + study.metrics.len() + 2
}

/// Columns a search adds after its result column.
pub const SEARCH_COLUMNS: [&str; 5] = ["", "search", "runs", "failed_at", "failure"];

/// A row with nothing but its error.
pub fn error_row(study: &Study, message: &str) -> Vec<String> {
    let mut cells = vec![String::new(); result_width(study)];
    *cells.last_mut().expect("error column") = one_line(message);
    cells
}

/// The outcome of one run of a search.
enum Verdict {
    Holds(Rc<RunData>, Vec<(String, CaseValue)>),
    Fails {
        run: Option<Rc<RunData>>,
        why: String,
    },
}

struct Runner<'a> {
    study: &'a Study,
    index: usize,
    ctl: &'a CaseControl<'a>,
    label: Option<&'a str>,
}

impl Runner<'_> {
    /// The values of a run: base, case, searched value, then the derived ones.
    fn values(&self, searched: Option<CaseValue>) -> Result<Vec<(String, CaseValue)>, RunFailure> {
        let mut values = study_values(self.study, self.index, searched);
        let md = self.study.model_description();
        let mut derived = Vec::with_capacity(self.study.derive.len());
        for d in &self.study.derive {
            let (v, _) = Evaluator::with(|e| e.eval(&d.source, &values, Against::Values))
                .map_err(|e| RunFailure::Error(format!("derive `{}`: {e}", d.name)))?;
            let ty = md.variable(&d.name).expect("checked when loading").ty;
            let v = CaseValue::from_dynamic(&v)
                .and_then(|v| v.coerce(ty))
                .map_err(|e| RunFailure::Error(format!("derive `{}`: {e}", d.name)))?;
            derived.push((d.name.clone(), v));
        }
        values.extend(derived);
        Ok(values)
    }

    fn simulate(&self, values: &[(String, CaseValue)]) -> Result<RunData, RunFailure> {
        super::isolated::run_starts();
        simulate::run(
            self.study,
            &RunRequest {
                script: self.study.script_of(self.index),
                values,
                interrupt: self.ctl.interrupt,
                log_label: self.label,
            },
        )
    }

    fn plain(&self) -> Result<Vec<String>, RunFailure> {
        let values = self.values(None)?;
        let run = Rc::new(self.simulate(&values)?);
        let mut cells = self.derived_cells(&values);
        let mut errors = Vec::new();
        cells.extend(metric_cells(
            &self.study.metrics,
            Some(&run),
            &values,
            &mut errors,
        ));
        cells.push(run.stopped.as_deref().map(one_line).unwrap_or_default());
        cells.push(errors.join("; "));
        Ok(cells)
    }

    fn derived_cells(&self, values: &[(String, CaseValue)]) -> Vec<String> {
        let n = self.study.derive.len();
        values[values.len() - n..]
            .iter()
            .map(|(_, v)| one_line(&v.to_cell()))
            .collect()
    }

    /// One run of the search at `x`.
    fn probe(&self, s: &Search, x: f64) -> Result<Verdict, RunFailure> {
        let value = s.value_at(x);
        let at = || format!("at {} = {}", s.parameter, value.to_cell());
        let values = self.values(Some(value.clone()))?;
        let run = match self.simulate(&values) {
            Ok(run) => Rc::new(run),
            Err(RunFailure::Interrupted) => return Err(RunFailure::Interrupted),
            Err(e) if s.errors_fail_predicate => {
                return Ok(Verdict::Fails {
                    run: None,
                    why: e.message(),
                })
            }
            Err(e) => return Err(RunFailure::Error(format!("{}: {}", at(), e.message()))),
        };
        let (v, _) = Evaluator::with(|e| e.eval(&s.predicate, &values, Against::Run(&run)))
            .map_err(|e| RunFailure::Error(format!("predicate {}: {e}", at())))?;
        match v.as_bool() {
            Ok(true) => Ok(Verdict::Holds(run, values)),
            Ok(false) => Ok(Verdict::Fails {
                run: Some(run),
                why: "predicate false".into(),
            }),
            Err(t) => Err(RunFailure::Error(format!(
                "predicate {}: gave {t}, not true or false",
                at()
            ))),
        }
    }

    fn search(&self, s: &Search) -> Result<Vec<String>, RunFailure> {
        let dir = match s.goal {
            Goal::Max => 1.0,
            Goal::Min => -1.0,
        };
        let snap = |x: f64| if s.integer { x.round() } else { x };
        let start = snap(s.start);
        let mut runs = 1u32;
        let (mut hold, mut fail) = match self.probe(s, start)? {
            Verdict::Holds(run, values) => ((start, run, values), None),
            Verdict::Fails { run, why } => {
                return self.search_cells(s, None, Some((start, run, why)), runs, "fails at start")
            }
        };
        let mut step = s.step;
        let mut status = "bracketed";
        while fail.is_none() {
            let mut x = snap(hold.0 + dir * step);
            if dir * (x - s.limit) >= 0.0 {
                x = s.limit;
            }
            if x == hold.0 {
                status = "at limit";
                break;
            }
            runs += 1;
            match self.probe(s, x)? {
                Verdict::Holds(run, values) => {
                    hold = (x, run, values);
                    if x == s.limit {
                        status = "at limit";
                        break;
                    }
                    step *= s.growth;
                }
                Verdict::Fails { run, why } => fail = Some((x, run, why)),
            }
        }
        if let Some(f) = fail.as_mut() {
            while (f.0 - hold.0).abs() > s.resolution {
                let mid = snap(0.5 * (hold.0 + f.0));
                if mid == hold.0 || mid == f.0 {
                    break;
                }
                runs += 1;
                match self.probe(s, mid)? {
                    Verdict::Holds(run, values) => hold = (mid, run, values),
                    Verdict::Fails { run, why } => *f = (mid, run, why),
                }
            }
        }
        self.search_cells(s, Some(hold), fail, runs, status)
    }

    #[allow(clippy::type_complexity)]
    fn search_cells(
        &self,
        s: &Search,
        hold: Option<(f64, Rc<RunData>, Vec<(String, CaseValue)>)>,
        fail: Option<(f64, Option<Rc<RunData>>, String)>,
        runs: u32,
        status: &str,
    ) -> Result<Vec<String>, RunFailure> {
        let number = |x: f64| {
            if s.integer {
                format!("{}", x as i64)
            } else {
                real_cell(x)
            }
        };
        let values = match &hold {
            Some((_, _, v)) => v.clone(),
            None => self.values(Some(s.value_at(s.start)))?,
        };
        let mut cells = self.derived_cells(&values);
        cells.push(hold.as_ref().map_or(String::new(), |h| number(h.0)));
        cells.push(status.into());
        cells.push(runs.to_string());
        cells.push(fail.as_ref().map_or(String::new(), |f| number(f.0)));
        cells.push(fail.as_ref().map_or(String::new(), |f| one_line(&f.2)));
        let mut errors = Vec::new();
        let fail_run = fail.as_ref().and_then(|f| f.1.as_ref());
        cells.extend(metric_cells(&s.at_failure, fail_run, &values, &mut errors));
        let hold_run = hold.as_ref().map(|h| &h.1);
        cells.extend(metric_cells(
            &self.study.metrics,
            hold_run,
            &values,
            &mut errors,
        ));
        cells.push(
            hold_run
                .and_then(|r| r.stopped.as_deref())
                .map(one_line)
                .unwrap_or_default(),
        );
        cells.push(errors.join("; "));
        Ok(cells)
    }
}

/// The cells of `metrics` on `run` (empty cells without a run); errors are collected.
fn metric_cells(
    metrics: &[Expr],
    run: Option<&Rc<RunData>>,
    values: &[(String, CaseValue)],
    errors: &mut Vec<String>,
) -> Vec<String> {
    let Some(run) = run else {
        return vec![String::new(); metrics.len()];
    };
    metrics
        .iter()
        .map(|m| {
            let v = Evaluator::with(|e| e.eval(&m.source, values, Against::Run(run)));
            match v.and_then(|(v, _)| dynamic_cell(&v)) {
                Ok(cell) => cell,
                Err(e) => {
                    errors.push(format!("metric `{}`: {}", m.name, one_line(&e)));
                    String::new()
                }
            }
        })
        .collect()
}
