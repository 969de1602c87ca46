//! The rhai expressions of a study: `[derive]` values computed from a case's values, and the
//! `[metrics]` and search predicate computed from a finished run.
//!
//! # What an expression sees
//! - every value of the case (its own, the base `[parameters]` and, for metrics, the derived
//!   ones) as a variable under its name (`slope_deg`), and `param("leg[1].cmd")` for names
//!   that are not identifiers;
//! - after a run, the recorded variables through functions of their name:
//!   `final("x")`, `initial("x")`, `at("x", t)`, `max("x")`, `min("x")`, `mean("x")`,
//!   `rms("x")`, `peak("x")` (largest |x|) — these five also as `f("x", t0, t1)` over the
//!   communication points with t0 ≤ t ≤ t1 —, `rise("b")` (first time a Boolean is true,
//!   `()` if never; `rise("b", t0)` from t0 on), `fall("b")` (first true → false change),
//!   `reach("x", level)` (first time x ≥ level, interpolated between points), `series("x")`
//!   and `times()` (arrays);
//! - `script("key")`: a value the mission script left in its `this` map (`this.key = …`),
//!   `()` if it did not; `end_time()` (s) and `stopped()` (the reason the run stopped early,
//!   or `()`);
//! - `deg`, `rad`, `wrap_pi`, `wrap_2pi`, and rhai's arithmetic, logic, maths and strings.
//!
//! Means and RMS are time averages over the run (trapezoids between communication points;
//! piecewise constant for Booleans, Integers and discrete Reals). Booleans read as `true`/
//! `false` from `final`, `initial`, `at`, `max` (ever true) and `min` (always true); `mean` of
//! a Boolean is the fraction of time it was true.
//!
//! Each thread keeps one [`Evaluator`] (an engine costs ~0.3 ms to build; an expression a few
//! µs to compile and is compiled once per thread).

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use rhai::packages::{
    BasicArrayPackage, BasicMapPackage, BasicMathPackage, CorePackage, LogicPackage,
    MoreStringPackage, Package,
};
use rhai::{Array, Dynamic, Engine, EvalAltResult, Scope, AST};

use super::value::CaseValue;
use crate::results::{Column, Recording};

rhai::def_package! {
    /// What study expressions may use: arithmetic, logic, maths, strings, arrays and maps.
    StudyPackage(_lib):
        CorePackage, LogicPackage, BasicMathPackage, MoreStringPackage, BasicArrayPackage,
        BasicMapPackage
    {}
}

/// What a finished run left for the metrics.
pub struct RunData {
    /// The recorded variables at every communication point.
    pub recording: Recording,
    /// Time reached, s.
    pub end_time: f64,
    /// Why the run ended before the stop time, if it did.
    pub stopped: Option<String>,
    /// The mission script's `this` map at the end, if a script ran.
    pub reported: Option<Dynamic>,
}

impl RunData {
    /// A stand-in run for checking expressions before anything runs: every recorded column,
    /// zero at the start and stop times.
    pub fn placeholder(columns: &[Column], t0: f64, t1: f64) -> Self {
        let recording = Recording {
            columns: columns.to_vec(),
            time: vec![t0, t1],
            values: vec![vec![0.0, 0.0]; columns.len()],
        };
        Self {
            recording,
            end_time: t1,
            stopped: None,
            reported: None,
        }
    }
}

type Rr<T> = Result<T, Box<EvalAltResult>>;

/// The run and values the registered functions read while an expression is evaluated.
#[derive(Default)]
struct Ctx {
    run: Option<Rc<RunData>>,
    index: HashMap<String, usize>,
    values: Vec<(String, CaseValue)>,
    /// Checking mode: unknown names are collected instead of failing, `script()` is `()`.
    checking: bool,
    unknown: Vec<String>,
}

impl Ctx {
    fn run(&self) -> Rr<&RunData> {
        self.run
            .as_deref()
            .ok_or_else(|| "recorded values are only available to metrics and predicates".into())
    }

    /// The column of a recorded variable, or an error listing close names.
    fn column(&mut self, name: &str) -> Rr<Option<usize>> {
        if let Some(&j) = self.index.get(name) {
            return Ok(Some(j));
        }
        if self.checking {
            self.unknown.push(name.to_string());
            return Ok(None);
        }
        Err(unknown_column(name, self.index.keys()).into())
    }
}

/// "'thetta' is not recorded (close: theta)".
fn unknown_column<'a>(name: &str, known: impl Iterator<Item = &'a String>) -> String {
    let mut close: Vec<(f64, &String)> = known
        .map(|k| (strsim::jaro_winkler(name, k), k))
        .filter(|(s, _)| *s > 0.8)
        .collect();
    close.sort_by(|a, b| b.0.total_cmp(&a.0));
    let hint = if close.is_empty() {
        " (add it to the study's `record` list if it is a variable of the FMU)".to_string()
    } else {
        let names: Vec<&str> = close.iter().take(3).map(|c| c.1.as_str()).collect();
        format!(" (did you mean {}?)", names.join(", "))
    };
    format!("'{name}' is not a recorded variable{hint}")
}

/// One rhai engine with the study functions, and the compiled expressions of this thread.
pub struct Evaluator {
    engine: Engine,
    ctx: Rc<RefCell<Ctx>>,
    compiled: HashMap<String, AST>,
}

thread_local! {
    static EVALUATOR: RefCell<Option<Evaluator>> = const { RefCell::new(None) };
}

/// What an expression is evaluated against.
pub enum Against<'a> {
    /// A case's values only (`[derive]`).
    Values,
    /// A finished run (metrics, predicates).
    Run(&'a Rc<RunData>),
    /// A placeholder run, collecting unknown variable names (checks before running).
    Check(&'a Rc<RunData>),
}

impl Evaluator {
    /// Runs `f` with this thread's evaluator (built on first use).
    pub fn with<T>(f: impl FnOnce(&mut Evaluator) -> T) -> T {
        EVALUATOR.with(|cell| {
            let mut slot = cell.borrow_mut();
            f(slot.get_or_insert_with(Evaluator::new))
        })
    }

    fn new() -> Self {
        let ctx = Rc::new(RefCell::new(Ctx::default()));
        let mut engine = Engine::new_raw();
        engine.register_global_module(StudyPackage::new().as_shared_module());
        engine
            .set_strict_variables(true)
            .set_max_modules(0)
            .set_max_operations(10_000_000)
            .set_max_call_levels(32)
            .set_max_string_size(64 * 1024)
            .set_max_array_size(0)
            .set_max_map_size(10_000);
        engine.disable_symbol("eval");
        register(&mut engine, &ctx);
        Self {
            engine,
            ctx,
            compiled: HashMap::new(),
        }
    }

    /// Evaluates `source` with `values` as constants. Checking mode returns the names of
    /// recorded variables the expression asked for that do not exist, besides the value.
    pub fn eval(
        &mut self,
        source: &str,
        values: &[(String, CaseValue)],
        against: Against<'_>,
    ) -> Result<(Dynamic, Vec<String>), String> {
        // Variables, not constants: the optimizer would fold constants into the compiled
        // expression, which is reused for every case of this thread.
        let mut scope = Scope::new();
        for (name, v) in values {
            scope.push_dynamic(name.clone(), v.to_dynamic());
        }
        let ast = match self.compiled.get(source) {
            Some(ast) => ast.clone(),
            None => {
                let ast = self
                    .engine
                    .compile_with_scope(&scope, source)
                    .map_err(|e| e.to_string())?;
                self.compiled.insert(source.to_string(), ast.clone());
                ast
            }
        };
        {
            let mut ctx = self.ctx.borrow_mut();
            ctx.values = values.to_vec();
            ctx.unknown.clear();
            let (run, checking) = match against {
                Against::Values => (None, false),
                Against::Run(r) => (Some(r.clone()), false),
                Against::Check(r) => (Some(r.clone()), true),
            };
            ctx.checking = checking;
            ctx.index = run
                .as_ref()
                .map(|r| {
                    r.recording
                        .columns
                        .iter()
                        .enumerate()
                        .map(|(j, c)| (c.name.clone(), j))
                        .collect()
                })
                .unwrap_or_default();
            ctx.run = run;
        }
        let result = self.engine.eval_ast_with_scope::<Dynamic>(&mut scope, &ast);
        let mut ctx = self.ctx.borrow_mut();
        ctx.run = None;
        let unknown = std::mem::take(&mut ctx.unknown);
        match result {
            Ok(v) => Ok((v, unknown)),
            // A placeholder run of zeros may make a sound expression fail (0/0 compared, a
            // script value missing): only names and syntax are checked then.
            Err(_) if ctx.checking => Ok((Dynamic::UNIT, unknown)),
            Err(e) => Err(e.to_string()),
        }
    }
}

/// A number argument (rhai ints or floats).
fn num(d: &Dynamic, what: &str) -> Rr<f64> {
    if let Ok(x) = d.as_float() {
        Ok(x)
    } else if let Ok(i) = d.as_int() {
        Ok(i as f64)
    } else {
        Err(format!("{what} must be a number, not {}", d.type_name()).into())
    }
}

/// The samples of one column within [t0, t1] (indices into the recording).
fn window(rec: &Recording, t0: f64, t1: f64) -> std::ops::Range<usize> {
    let lo = rec.time.partition_point(|&t| t < t0);
    let hi = rec.time.partition_point(|&t| t <= t1);
    lo..hi.max(lo)
}

/// Time average of `f(value)` over the samples `r` of column `j`: trapezoids for continuous
/// columns, values held between points for discrete ones; a single point is its own mean.
fn time_mean(rec: &Recording, j: usize, r: std::ops::Range<usize>, f: fn(f64) -> f64) -> f64 {
    let (t, v) = (&rec.time[r.clone()], &rec.values[j][r]);
    let span = t[t.len() - 1] - t[0];
    if span <= 0.0 {
        return f(v[0]);
    }
    let discrete = rec.columns[j].discrete;
    let mut sum = 0.0;
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        sum += if discrete {
            h * f(v[i - 1])
        } else {
            0.5 * h * (f(v[i - 1]) + f(v[i]))
        };
    }
    sum / span
}

#[derive(Clone, Copy)]
enum Reduce {
    Max,
    Min,
    Mean,
    Rms,
    Peak,
}

fn reduce(ctx: &mut Ctx, name: &str, t0: f64, t1: f64, how: Reduce) -> Rr<Dynamic> {
    let Some(j) = ctx.column(name)? else {
        return Ok(Dynamic::from_float(0.0));
    };
    let rec = &ctx.run()?.recording;
    let r = window(rec, t0, t1);
    if r.is_empty() {
        return Ok(Dynamic::UNIT);
    }
    let v = &rec.values[j][r.clone()];
    let boolean = rec.columns[j].boolean;
    let x = match how {
        Reduce::Max => v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        Reduce::Min => v.iter().copied().fold(f64::INFINITY, f64::min),
        Reduce::Peak => v.iter().map(|x| x.abs()).fold(0.0, f64::max),
        Reduce::Mean => time_mean(rec, j, r, |x| x),
        Reduce::Rms => time_mean(rec, j, r, |x| x * x).sqrt(),
    };
    Ok(match how {
        Reduce::Max | Reduce::Min if boolean => Dynamic::from_bool(x != 0.0),
        _ => Dynamic::from_float(x),
    })
}

/// The value of column `j` at sample `i` as rhai sees it.
fn sample(rec: &Recording, j: usize, i: usize) -> Dynamic {
    let x = rec.values[j][i];
    if rec.columns[j].boolean {
        Dynamic::from_bool(x != 0.0)
    } else {
        Dynamic::from_float(x)
    }
}

/// Value at time t: linear between points (held for discrete columns), ends held.
fn value_at(rec: &Recording, j: usize, t: f64) -> Dynamic {
    let times = &rec.time;
    let i = times.partition_point(|&s| s <= t);
    if i == 0 {
        return sample(rec, j, 0);
    }
    if i == times.len() || rec.columns[j].discrete || times[i - 1] == t {
        return sample(rec, j, i - 1);
    }
    let (ta, tb) = (times[i - 1], times[i]);
    let (a, b) = (rec.values[j][i - 1], rec.values[j][i]);
    Dynamic::from_float(a + (b - a) * (t - ta) / (tb - ta))
}

/// First time at or after `after` at which column j is nonzero (true).
fn first_rise(rec: &Recording, j: usize, after: f64) -> Dynamic {
    let start = rec.time.partition_point(|&t| t < after);
    (start..rec.time.len())
        .find(|&i| rec.values[j][i] != 0.0)
        .map_or(Dynamic::UNIT, |i| Dynamic::from_float(rec.time[i]))
}

/// First time at or after `after` at which column j goes from nonzero to zero.
fn first_fall(rec: &Recording, j: usize, after: f64) -> Dynamic {
    let start = rec.time.partition_point(|&t| t < after).max(1);
    (start..rec.time.len())
        .find(|&i| rec.values[j][i] == 0.0 && rec.values[j][i - 1] != 0.0)
        .map_or(Dynamic::UNIT, |i| Dynamic::from_float(rec.time[i]))
}

/// First time column j reaches `level` (≥), linearly interpolated between points for
/// continuous columns; `()` if it never does.
fn first_reach(rec: &Recording, j: usize, level: f64) -> Dynamic {
    let v = &rec.values[j];
    let Some(i) = v.iter().position(|&x| x >= level) else {
        return Dynamic::UNIT;
    };
    if i == 0 || rec.columns[j].discrete {
        return Dynamic::from_float(rec.time[i]);
    }
    let (ta, tb, a, b) = (rec.time[i - 1], rec.time[i], v[i - 1], v[i]);
    Dynamic::from_float(ta + (tb - ta) * (level - a) / (b - a))
}

fn register(engine: &mut Engine, ctx: &Rc<RefCell<Ctx>>) {
    type Pick = fn(&Recording, usize) -> Dynamic;
    let points: [(&str, Pick); 2] = [
        ("final", |rec, j| sample(rec, j, rec.time.len() - 1)),
        ("initial", |rec, j| sample(rec, j, 0)),
    ];
    for (name, pick) in points {
        let c = ctx.clone();
        engine.register_fn(name, move |var: &str| -> Rr<Dynamic> {
            let mut ctx = c.borrow_mut();
            let Some(j) = ctx.column(var)? else {
                return Ok(Dynamic::from_float(0.0));
            };
            Ok(pick(&ctx.run()?.recording, j))
        });
    }
    let c = ctx.clone();
    engine.register_fn("at", move |var: &str, t: Dynamic| -> Rr<Dynamic> {
        let t = num(&t, "at(name, t): t")?;
        let mut ctx = c.borrow_mut();
        let Some(j) = ctx.column(var)? else {
            return Ok(Dynamic::from_float(0.0));
        };
        Ok(value_at(&ctx.run()?.recording, j, t))
    });
    let reductions = [
        ("max", Reduce::Max),
        ("min", Reduce::Min),
        ("mean", Reduce::Mean),
        ("rms", Reduce::Rms),
        ("peak", Reduce::Peak),
    ];
    for (name, how) in reductions {
        let c = ctx.clone();
        engine.register_fn(name, move |var: &str| -> Rr<Dynamic> {
            reduce(
                &mut c.borrow_mut(),
                var,
                f64::NEG_INFINITY,
                f64::INFINITY,
                how,
            )
        });
        let c = ctx.clone();
        engine.register_fn(
            name,
            move |var: &str, t0: Dynamic, t1: Dynamic| -> Rr<Dynamic> {
                let (t0, t1) = (num(&t0, "t0")?, num(&t1, "t1")?);
                reduce(&mut c.borrow_mut(), var, t0, t1, how)
            },
        );
    }
    type Event = fn(&Recording, usize, f64) -> Dynamic;
    let events: [(&str, Event); 3] = [
        ("rise", first_rise),
        ("fall", first_fall),
        ("reach", first_reach),
    ];
    for (name, event) in events {
        let c = ctx.clone();
        engine.register_fn(name, move |var: &str, x: Dynamic| -> Rr<Dynamic> {
            let x = num(&x, "the second argument")?;
            let mut ctx = c.borrow_mut();
            let Some(j) = ctx.column(var)? else {
                return Ok(Dynamic::UNIT);
            };
            Ok(event(&ctx.run()?.recording, j, x))
        });
        if name != "reach" {
            let c = ctx.clone();
            engine.register_fn(name, move |var: &str| -> Rr<Dynamic> {
                let mut ctx = c.borrow_mut();
                let Some(j) = ctx.column(var)? else {
                    return Ok(Dynamic::UNIT);
                };
                Ok(event(&ctx.run()?.recording, j, f64::NEG_INFINITY))
            });
        }
    }
    let c = ctx.clone();
    engine.register_fn("series", move |var: &str| -> Rr<Array> {
        let mut ctx = c.borrow_mut();
        let Some(j) = ctx.column(var)? else {
            return Ok(Array::new());
        };
        let rec = &ctx.run()?.recording;
        Ok((0..rec.time.len()).map(|i| sample(rec, j, i)).collect())
    });
    let c = ctx.clone();
    engine.register_fn("times", move || -> Rr<Array> {
        let ctx = c.borrow();
        Ok(ctx
            .run()?
            .recording
            .time
            .iter()
            .map(|&t| Dynamic::from_float(t))
            .collect())
    });
    let c = ctx.clone();
    engine.register_fn("script", move |key: &str| -> Rr<Dynamic> {
        let ctx = c.borrow();
        if ctx.checking {
            return Ok(Dynamic::UNIT);
        }
        let run = ctx.run()?;
        let Some(state) = &run.reported else {
            return Err("script(): the study runs no mission script".into());
        };
        Ok(state
            .read_lock::<rhai::Map>()
            .and_then(|m| m.get(key).cloned())
            .unwrap_or(Dynamic::UNIT))
    });
    let c = ctx.clone();
    engine.register_fn("end_time", move || -> Rr<f64> {
        Ok(c.borrow().run()?.end_time)
    });
    let c = ctx.clone();
    engine.register_fn("stopped", move || -> Rr<Dynamic> {
        Ok(c.borrow()
            .run()?
            .stopped
            .clone()
            .map_or(Dynamic::UNIT, Dynamic::from))
    });
    let c = ctx.clone();
    engine.register_fn("param", move |name: &str| -> Rr<Dynamic> {
        let ctx = c.borrow();
        ctx.values
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.to_dynamic())
            .ok_or_else(|| format!("param(): the case has no value '{name}'").into())
    });
    use crate::script::{deg, rad, wrap_2pi, wrap_pi};
    engine
        .register_fn("deg", deg)
        .register_fn("rad", rad)
        .register_fn("wrap_pi", wrap_pi)
        .register_fn("wrap_2pi", wrap_2pi)
        .register_fn("deg", |x: i64| deg(x as f64))
        .register_fn("rad", |x: i64| rad(x as f64));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn col(name: &str, boolean: bool) -> Column {
        Column {
            name: name.into(),
            unit: None,
            boolean,
            discrete: boolean,
            display: None,
        }
    }

    /// x = t on [0, 4] (step 1), flag true from t = 2 to 3.
    fn run() -> Rc<RunData> {
        Rc::new(RunData {
            recording: Recording {
                columns: vec![col("x", false), col("flag", true)],
                time: vec![0.0, 1.0, 2.0, 3.0, 4.0],
                values: vec![vec![0.0, 1.0, 2.0, 3.0, 4.0], vec![0.0, 0.0, 1.0, 1.0, 0.0]],
            },
            end_time: 4.0,
            stopped: Some("done".into()),
            reported: Some(Dynamic::from_map(
                [("laps".into(), Dynamic::from_int(3))]
                    .into_iter()
                    .collect(),
            )),
        })
    }

    fn eval(src: &str) -> Result<Dynamic, String> {
        let values = vec![("k".to_string(), CaseValue::Real(2.0))];
        Evaluator::with(|e| e.eval(src, &values, Against::Run(&run()))).map(|r| r.0)
    }

    fn f(src: &str) -> f64 {
        eval(src).unwrap().as_float().unwrap()
    }

    #[test]
    fn reductions_over_the_run_and_windows() {
        assert_eq!(f(r#"final("x")"#), 4.0);
        assert_eq!(f(r#"initial("x")"#), 0.0);
        assert_eq!(f(r#"max("x", 1, 2.5)"#), 2.0);
        assert_eq!(f(r#"mean("x")"#), 2.0);
        // Trapezoids of x² = t² over [0, 4]: (0 + 1)/2 + (1 + 4)/2 + (4 + 9)/2 + (9 + 16)/2.
        assert!((f(r#"rms("x")"#) - (22.0f64 / 4.0).sqrt()).abs() < 1e-12);
        assert_eq!(f(r#"at("x", 2.5)"#), 2.5);
        assert_eq!(f(r#"peak("x") * k"#), 8.0);
        // The flag is held between points: true over [2, 4) of [0, 4].
        assert_eq!(f(r#"mean("flag")"#), 0.5);
        assert!(eval(r#"max("flag")"#).unwrap().as_bool().unwrap());
        assert!(!eval(r#"min("flag")"#).unwrap().as_bool().unwrap());
        assert!(eval(r#"max("x", 10, 20)"#).unwrap().is_unit());
    }

    #[test]
    fn events_and_reported_values() {
        assert_eq!(f(r#"rise("flag")"#), 2.0);
        assert_eq!(f(r#"fall("flag")"#), 4.0);
        assert!(eval(r#"rise("flag", 3.5)"#).unwrap().is_unit());
        assert_eq!(f(r#"reach("x", 2.5)"#), 2.5);
        assert!(eval(r#"reach("x", 9)"#).unwrap().is_unit());
        assert_eq!(eval(r#"script("laps")"#).unwrap().as_int().unwrap(), 3);
        assert!(eval(r#"script("nothing")"#).unwrap().is_unit());
        assert_eq!(eval("stopped()").unwrap().to_string(), "done");
        assert_eq!(f("end_time()"), 4.0);
        assert_eq!(
            eval(r#"series("flag").len()"#).unwrap().as_int().unwrap(),
            5
        );
        assert!((f("deg(rad(30.0))") - 30.0).abs() < 1e-12);
        assert_eq!(f(r#"param("k")"#), 2.0);
    }

    #[test]
    fn unknown_names_fail_or_are_collected_when_checking() {
        let e = eval(r#"final("thetta")"#).unwrap_err();
        assert!(e.contains("'thetta' is not a recorded variable"), "{e}");
        let e = eval("k + slope").unwrap_err();
        assert!(e.contains("slope"), "{e}");
        let placeholder = Rc::new(RunData::placeholder(&[col("x", false)], 0.0, 1.0));
        let (_, unknown) = Evaluator::with(|e| {
            e.eval(
                r#"final("x") + final("y") / script("z")"#,
                &[],
                Against::Check(&placeholder),
            )
        })
        .unwrap();
        assert_eq!(unknown, ["y"]);
    }
}
