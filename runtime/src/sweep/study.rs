//! A study file, read and checked: everything that can be wrong with it is reported (file,
//! line, column and key) before the first case runs. See the module docs of
//! [`crate::sweep`] for the format.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Duration;

use toml::Spanned;

use super::cases::{self, in_file_order, RawCases, SpannedTable};
use super::expr::{Against, Evaluator, RunData};
use super::location::Source;
use super::value::{CaseValue, Fnv};
use crate::error::MasterError;
use crate::fmi::instance::Fmu;
use crate::fmi::model_description::{Causality, ModelDescription, VarType, Variability};
use crate::inputs::InputTable;
use crate::master::Experiment;
use crate::results::Column;

/// The reserved case column that picks a mission script per case (path relative to the
/// study file).
pub const SCRIPT_COLUMN: &str = "script";

/// Column names the result file uses itself.
pub const RESERVED_COLUMNS: [&str; 8] = [
    "case",
    "key",
    "stopped",
    "error",
    "search",
    "runs",
    "failed_at",
    "failure",
];

type ExprTable = BTreeMap<Spanned<String>, Spanned<String>>;

#[derive(serde::Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawFile {
    study: RawStudy,
    #[serde(default)]
    parameters: SpannedTable,
    #[serde(default)]
    cases: RawCases,
    #[serde(default)]
    derive: ExprTable,
    #[serde(default)]
    metrics: ExprTable,
    search: Option<RawSearch>,
    #[serde(default)]
    slurm: SlurmSettings,
    #[serde(default)]
    plot: PlotSettings,
}

#[derive(serde::Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawStudy {
    name: Option<Spanned<String>>,
    fmu: Spanned<String>,
    script: Option<Spanned<String>>,
    input_file: Option<Spanned<String>>,
    start_time: Option<Spanned<f64>>,
    stop_time: Option<Spanned<f64>>,
    step: Option<Spanned<f64>>,
    tolerance: Option<Spanned<f64>>,
    timeout: Option<Spanned<f64>>,
    isolate: Option<bool>,
    record: Option<Spanned<Vec<Spanned<String>>>>,
}

#[derive(serde::Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RawSearch {
    parameter: Spanned<String>,
    goal: Spanned<String>,
    start: Spanned<f64>,
    step: Spanned<f64>,
    limit: Spanned<f64>,
    resolution: Spanned<f64>,
    growth: Option<Spanned<f64>>,
    predicate: Spanned<String>,
    on_error: Option<Spanned<String>>,
    #[serde(default)]
    at_failure: ExprTable,
}

/// `[slurm]`: how `--slurm` writes the array job (not part of the study's hash).
#[derive(serde::Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SlurmSettings {
    /// Array tasks (shards) [default: min(cases, 8)].
    pub tasks: Option<usize>,
    /// CPUs per task (each task runs its cases on that many threads) [default: 1].
    pub cpus_per_task: Option<usize>,
    /// Wall-time limit per task, Slurm syntax (`"01:00:00"`).
    pub time: Option<String>,
    /// Partition.
    pub partition: Option<String>,
    /// Account.
    pub account: Option<String>,
    /// Memory per task, Slurm syntax (`"2G"`).
    pub mem: Option<String>,
    /// More `#SBATCH` options, verbatim (`["--qos=short"]`).
    #[serde(default)]
    pub options: Vec<String>,
}

/// `[plot]`: what `--plot` draws (not part of the study's hash).
#[derive(serde::Deserialize, Debug, Clone, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlotSettings {
    /// Column along the x axis [default: the first case column that varies].
    pub x: Option<String>,
    /// Result columns plotted, one panel each [default: every numeric result].
    pub y: Option<Vec<String>>,
}

/// A named rhai expression (`[derive]`, `[metrics]`, `[search.at_failure]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    /// The name: a variable (derive) or a result column (metrics).
    pub name: String,
    /// The rhai source.
    pub source: String,
}

/// Which end of the parameter the search looks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Goal {
    /// The largest value for which the predicate holds (searching upward from `start`).
    Max,
    /// The smallest value for which it holds (searching downward from `start`).
    Min,
}

impl Goal {
    /// `max` or `min`.
    pub fn name(self) -> &'static str {
        match self {
            Goal::Max => "max",
            Goal::Min => "min",
        }
    }
}

/// The `[search]` block: per case, the largest (smallest) value of one parameter for which a
/// predicate over the run holds, by bracketing then bisection.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    /// The searched parameter (an FMU variable, or a factor a `[derive]` expression uses).
    pub parameter: String,
    /// Largest or smallest.
    pub goal: Goal,
    /// Where the search starts; the predicate is expected to hold there.
    pub start: f64,
    /// First bracketing step (positive), in the parameter's unit.
    pub step: f64,
    /// The search does not go beyond this value.
    pub limit: f64,
    /// Bisection stops when the bracket is this narrow.
    pub resolution: f64,
    /// Each bracketing step is `growth` times the previous (1: fixed increments).
    pub growth: f64,
    /// The rhai predicate over the run (true: the value works).
    pub predicate: String,
    /// A run that fails (FMU error, script error, timeout) counts as the predicate not
    /// holding (`true`), or fails the case (`false`, the default).
    pub errors_fail_predicate: bool,
    /// Metrics evaluated on the closest run where the predicate failed.
    pub at_failure: Vec<Expr>,
    /// The parameter is an Integer: probes are whole numbers.
    pub integer: bool,
}

impl Search {
    /// The parameter's value at `x` (an Integer parameter takes whole numbers).
    pub fn value_at(&self, x: f64) -> CaseValue {
        if self.integer {
            CaseValue::Integer(x.round() as i64)
        } else {
            CaseValue::Real(x)
        }
    }

    /// Name of the result column: `max_<parameter>` or `min_<parameter>`.
    pub fn column(&self) -> String {
        format!("{}_{}", self.goal.name(), self.parameter)
    }
}

/// A mission script of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptFile {
    /// The file.
    pub path: PathBuf,
    /// Its name in messages (relative to the study file, as written).
    pub display: String,
    /// Its text.
    pub text: String,
}

/// One case: its position in the study, its values (one per case column) and its key.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Position in the study's case order (0-based).
    pub index: usize,
    /// One value per [`Study::columns`] entry.
    pub values: Vec<CaseValue>,
    /// Hash of the study and these values: rows of a result file are matched by it.
    pub key: String,
}

/// A study, read and checked, with its FMU loaded (once for all cases).
pub struct Study {
    /// Name (`[study] name`, else the file stem).
    pub name: String,
    /// Folder relative paths are resolved against (the study file's).
    pub dir: PathBuf,
    /// The study file, when it came from one.
    pub path: Option<PathBuf>,
    /// The FMU file.
    pub fmu_path: PathBuf,
    /// The FMU, loaded once; every case instantiates it anew.
    pub fmu: Fmu,
    /// The mission script run with every case (unless a case names its own).
    pub script: Option<ScriptFile>,
    /// Scripts named by a `script` case column, by file name as written.
    pub case_scripts: BTreeMap<String, ScriptFile>,
    /// Time-varying inputs (FMPy-format table), applied in every run.
    pub inputs: Option<InputTable>,
    /// Time span and communication step of every run.
    pub experiment: Experiment,
    /// Wall-time limit of one simulation run.
    pub timeout: Option<Duration>,
    /// Run each case in a child process (`[study] isolate = true` or `trrex sweep --isolate`):
    /// a case whose FMU crashes, or hangs past the timeout, is a row with its error.
    pub isolate: bool,
    /// Recorded variables (what metrics and the predicate can read); empty: every output.
    pub record: Vec<String>,
    /// Recorded columns as the metrics see them.
    pub recorded: Vec<Column>,
    /// Values set in every case (`[parameters]`), before the case's own.
    pub base: Vec<(String, CaseValue)>,
    /// Names of the case columns.
    pub columns: Vec<String>,
    /// Every case, in order.
    pub cases: Vec<Case>,
    /// Values computed per case from its values, set after them.
    pub derive: Vec<Expr>,
    /// Result columns.
    pub metrics: Vec<Expr>,
    /// The search, if the study has one.
    pub search: Option<Search>,
    /// `[slurm]`.
    pub slurm: SlurmSettings,
    /// `[plot]`.
    pub plot: PlotSettings,
    /// Hash of everything that decides a case's result except its own values.
    pub hash: String,
}

impl std::fmt::Debug for Study {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Study")
            .field("name", &self.name)
            .field("cases", &self.cases.len())
            .field("hash", &self.hash)
            .finish_non_exhaustive()
    }
}

impl Study {
    /// Reads, checks and prepares the study file at `path` (loads its FMU).
    pub fn from_path(path: &Path) -> Result<Self, MasterError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            MasterError::Config(format!("cannot read study {}: {e}", path.display()))
        })?;
        let dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "study".into());
        let mut study = Self::from_toml(&path.display().to_string(), &text, &dir, &stem)?;
        study.path = Some(path.to_path_buf());
        Ok(study)
    }

    /// Reads a study from TOML text; `file` names it in messages, relative paths are resolved
    /// against `dir`, and `default_name` is its name unless it sets one. (For programs such
    /// as `trrex trade` that write their studies.)
    pub fn from_toml(
        file: &str,
        text: &str,
        dir: &Path,
        default_name: &str,
    ) -> Result<Self, MasterError> {
        let src = Source {
            name: file.to_string(),
            text: text.to_string(),
        };
        let raw: RawFile = toml::from_str(text).map_err(|e| src.toml_error(&e))?;
        Loader { src, dir }.load(raw, default_name)
    }

    /// The FMU's model description.
    pub fn model_description(&self) -> &ModelDescription {
        self.fmu.model_description()
    }

    /// The values of case `i` with their names.
    pub fn case_values(&self, i: usize) -> Vec<(String, CaseValue)> {
        self.columns
            .iter()
            .cloned()
            .zip(self.cases[i].values.iter().cloned())
            .collect()
    }

    /// The mission script of case `i` (its own `script` column, else the study's).
    pub fn script_of(&self, i: usize) -> Option<&ScriptFile> {
        let col = self.columns.iter().position(|c| c == SCRIPT_COLUMN);
        match col.map(|j| &self.cases[i].values[j]) {
            Some(CaseValue::String(name)) => self.case_scripts.get(name),
            _ => self.script.as_ref(),
        }
    }
}

/// Does the rhai source use the identifier `name` (a whole word outside string quotes is
/// enough for this check)?
fn mentions(source: &str, name: &str) -> bool {
    let bytes = source.as_bytes();
    source.match_indices(name).any(|(i, _)| {
        let before = i.checked_sub(1).map(|j| bytes[j]);
        let after = bytes.get(i + name.len()).copied();
        let word = |b: Option<u8>| b.is_some_and(|b| b.is_ascii_alphanumeric() || b == b'_');
        !word(before) && !word(after)
    })
}

struct Loader<'a> {
    src: Source,
    dir: &'a Path,
}

impl Loader<'_> {
    fn path(&self, p: &str) -> PathBuf {
        self.dir.join(p)
    }

    fn load(self, raw: RawFile, default_name: &str) -> Result<Study, MasterError> {
        let src = &self.src;
        let s = &raw.study;
        let name = s
            .name
            .as_ref()
            .map_or(default_name.to_string(), |n| n.get_ref().clone());
        if name.is_empty() || name.contains(['/', '\\']) {
            let span = s.name.as_ref().map_or(0..0, Spanned::span);
            return Err(src.key_error(span, "study.name", "must be a plain file name"));
        }
        let fmu_path = self.path(s.fmu.get_ref());
        let fmu = Fmu::open(&fmu_path).map_err(|e| {
            src.key_error(
                s.fmu.span(),
                "study.fmu",
                format!("cannot load {}: {e}", fmu_path.display()),
            )
        })?;
        let md = fmu.model_description();
        let script = match &s.script {
            Some(p) => Some(self.script(p.get_ref(), p.span(), "study.script")?),
            None => None,
        };
        let inputs = match &s.input_file {
            Some(p) => Some(
                InputTable::from_path(&self.path(p.get_ref()))
                    .map_err(|e| src.key_error(p.span(), "study.input_file", e))?,
            ),
            None => None,
        };
        let experiment = self.experiment(s, md)?;
        let timeout = match &s.timeout {
            Some(t) if !(t.get_ref().is_finite() && *t.get_ref() > 0.0) => {
                return Err(src.key_error(
                    t.span(),
                    "study.timeout",
                    "must be a positive number of seconds",
                ))
            }
            Some(t) => Some(Duration::from_secs_f64(*t.get_ref())),
            None => None,
        };
        let (record, recorded) = self.recorded(s, md)?;

        let derive = self.expressions(&raw.derive, "derive")?;
        let metrics = self.expressions(&raw.metrics, "metrics")?;
        let search = raw
            .search
            .as_ref()
            .map(|r| self.search(r, md))
            .transpose()?;
        let uses = |n: &str| {
            script.is_some()
                || derive.iter().any(|d| mentions(&d.source, n))
                || metrics.iter().any(|m| mentions(&m.source, n))
                || search.as_ref().is_some_and(|s| {
                    mentions(&s.predicate, n) || s.at_failure.iter().any(|m| mentions(&m.source, n))
                })
        };

        let mut base = Vec::new();
        for (key, value) in in_file_order(&raw.parameters) {
            let dotted = format!("parameters.{}", key.get_ref());
            let v = CaseValue::from_toml(value.get_ref())
                .map_err(|e| src.key_error(value.span(), &dotted, e))?;
            let v = self.typed(md, key.get_ref(), v, key.span(), &dotted, &uses)?;
            base.push((key.get_ref().clone(), v));
        }

        let table = cases::generate(&raw.cases, src, self.dir)?;
        let mut case_scripts = BTreeMap::new();
        let mut rows = table.rows;
        for (j, name) in table.names.iter().enumerate() {
            let (span, dotted) = &table.origins[j];
            if base.iter().any(|(b, _)| b == name) {
                return Err(src.key_error(
                    span.clone(),
                    dotted,
                    format!("'{name}' is also set in [parameters]: set it in one place"),
                ));
            }
            if RESERVED_COLUMNS.contains(&name.as_str()) {
                return Err(src.key_error(
                    span.clone(),
                    dotted,
                    format!("'{name}' is a column of the result file; rename the factor"),
                ));
            }
            if name == SCRIPT_COLUMN && md.variable(name).is_none() {
                for row in &rows {
                    let CaseValue::String(file) = &row[j] else {
                        return Err(src.key_error(
                            span.clone(),
                            dotted,
                            "a `script` column holds mission script file names",
                        ));
                    };
                    if !case_scripts.contains_key(file) {
                        let sf = self.script(file, span.clone(), dotted)?;
                        case_scripts.insert(file.clone(), sf);
                    }
                }
                continue;
            }
            for (i, row) in rows.iter_mut().enumerate() {
                let v = std::mem::replace(&mut row[j], CaseValue::Integer(0));
                row[j] = self
                    .typed(md, name, v, span.clone(), dotted, &uses)
                    .map_err(|e| MasterError::Config(format!("{e} (case {i})")))?;
            }
        }
        let columns = table.names;

        for d in &derive {
            let span = self.expr_span(&raw.derive, &d.name);
            let dotted = format!("derive.{}", d.name);
            let Some(var) = md.variable(&d.name) else {
                return Err(src.key_error(
                    span,
                    &dotted,
                    format!(
                        "'{}' is not a variable of {}: [derive] computes FMU values",
                        d.name, md.model_name
                    ),
                ));
            };
            if !var.settable_before_init() {
                return Err(src.key_error(span, &dotted, format!("'{}' cannot be set", d.name)));
            }
            if columns.contains(&d.name) || base.iter().any(|(b, _)| *b == d.name) {
                return Err(src.key_error(
                    span,
                    &dotted,
                    format!(
                        "'{}' is also given a value directly: set it in one place",
                        d.name
                    ),
                ));
            }
        }
        for m in metrics
            .iter()
            .chain(search.iter().flat_map(|s| &s.at_failure))
        {
            if columns.contains(&m.name)
                || derive.iter().any(|d| d.name == m.name)
                || RESERVED_COLUMNS.contains(&m.name.as_str())
                || search.as_ref().is_some_and(|s| s.column() == m.name)
            {
                let (table, dotted) = if metrics.contains(m) {
                    (&raw.metrics, format!("metrics.{}", m.name))
                } else {
                    let s = raw.search.as_ref().expect("at_failure of a search");
                    (&s.at_failure, format!("search.at_failure.{}", m.name))
                };
                return Err(src.key_error(
                    self.expr_span(table, &m.name),
                    &dotted,
                    "this name is already a column of the result file",
                ));
            }
        }
        if let Some(search) = &search {
            let span = raw.search.as_ref().expect("search").parameter.span();
            if columns.contains(&search.parameter)
                || base.iter().any(|(b, _)| *b == search.parameter)
            {
                return Err(src.key_error(
                    span,
                    "search.parameter",
                    format!(
                        "'{}' is also given values by the study: the search sets it",
                        search.parameter
                    ),
                ));
            }
            if md.variable(&search.parameter).is_none() && !uses(&search.parameter) {
                return Err(src.key_error(
                    span,
                    "search.parameter",
                    self.not_a_variable(md, &search.parameter),
                ));
            }
        }

        let hash = study_hash(
            &fmu_path,
            script.as_ref(),
            &case_scripts,
            inputs.as_ref(),
            &experiment,
            timeout,
            &record,
            &base,
            &derive,
            &metrics,
            search.as_ref(),
        )
        .map_err(|e| src.key_error(s.fmu.span(), "study.fmu", e))?;
        let cases = rows
            .into_iter()
            .enumerate()
            .map(|(index, values)| {
                let key = case_key(&hash, &columns, &values);
                Case { index, values, key }
            })
            .collect();
        let study = Study {
            name,
            dir: self.dir.to_path_buf(),
            path: None,
            fmu_path,
            fmu,
            script,
            case_scripts,
            inputs,
            experiment,
            timeout,
            isolate: s.isolate.unwrap_or(false),
            record,
            recorded,
            base,
            columns,
            cases,
            derive,
            metrics,
            search,
            slurm: raw.slurm.clone(),
            plot: raw.plot.clone(),
            hash,
        };
        self.check_expressions(&study, &raw)?;
        Ok(study)
    }

    fn script(&self, file: &str, span: Range<usize>, key: &str) -> Result<ScriptFile, MasterError> {
        let path = self.path(file);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            self.src.key_error(
                span.clone(),
                key,
                format!("cannot read {}: {e}", path.display()),
            )
        })?;
        // Compiled now so a syntax error stops the study before it starts.
        crate::script::Mission::from_source(file, &text, crate::script::Limits::default())
            .map_err(|e| self.src.key_error(span, key, e))?;
        Ok(ScriptFile {
            path,
            display: file.to_string(),
            text,
        })
    }

    fn experiment(&self, s: &RawStudy, md: &ModelDescription) -> Result<Experiment, MasterError> {
        let d = &md.default_experiment;
        let get = |v: &Option<Spanned<f64>>| v.as_ref().map(|x| *x.get_ref());
        let start_time = get(&s.start_time).or(d.start_time).unwrap_or(0.0);
        let stop_time = get(&s.stop_time)
            .or(d.stop_time)
            .unwrap_or(start_time + 1.0);
        let step = get(&s.step)
            .or(d.step_size)
            .unwrap_or((stop_time - start_time) / 500.0);
        let exp = Experiment {
            start_time,
            stop_time,
            step,
            tolerance: get(&s.tolerance).or(d.tolerance),
        };
        exp.validate().map_err(|e| {
            let span = [&s.step, &s.stop_time, &s.start_time]
                .iter()
                .find_map(|v| v.as_ref().map(Spanned::span))
                .unwrap_or(0..0);
            self.src.key_error(span, "study", e)
        })?;
        Ok(exp)
    }

    fn recorded(
        &self,
        s: &RawStudy,
        md: &ModelDescription,
    ) -> Result<(Vec<String>, Vec<Column>), MasterError> {
        let column = |v: &crate::fmi::model_description::Variable| Column {
            name: v.name.clone(),
            unit: v.unit.clone(),
            boolean: v.ty == VarType::Boolean,
            discrete: v.ty != VarType::Real || v.variability != Variability::Continuous,
            display: None,
        };
        let Some(list) = &s.record else {
            let cols = md
                .outputs()
                .filter(|v| v.ty != VarType::String)
                .map(column)
                .collect();
            return Ok((Vec::new(), cols));
        };
        let mut names = Vec::new();
        let mut cols = Vec::new();
        for n in list.get_ref() {
            let Some(v) = md.variable(n.get_ref()) else {
                return Err(self.src.key_error(
                    n.span(),
                    "study.record",
                    self.not_a_variable(md, n.get_ref()),
                ));
            };
            if v.ty == VarType::String {
                return Err(self.src.key_error(
                    n.span(),
                    "study.record",
                    format!(
                        "'{}' is a String: only numbers and Booleans are recorded",
                        v.name
                    ),
                ));
            }
            names.push(v.name.clone());
            cols.push(column(v));
        }
        Ok((names, cols))
    }

    fn not_a_variable(&self, md: &ModelDescription, name: &str) -> String {
        let mut close: Vec<(f64, &str)> = md
            .variables
            .iter()
            .map(|v| (strsim::jaro_winkler(name, &v.name), v.name.as_str()))
            .filter(|(s, _)| *s > 0.8)
            .collect();
        close.sort_by(|a, b| b.0.total_cmp(&a.0));
        let hint = match close.first() {
            Some((_, n)) => format!(" (did you mean {n}?)"),
            None => String::new(),
        };
        format!(
            "'{name}' is not a variable of {}{hint}, and no [derive] expression, metric or \
             mission script uses it",
            md.model_name
        )
    }

    /// A value for `name`: typed like the FMU variable, or kept as a factor when the name is
    /// not a variable but an expression or the mission script uses it.
    fn typed(
        &self,
        md: &ModelDescription,
        name: &str,
        v: CaseValue,
        span: Range<usize>,
        dotted: &str,
        uses: &dyn Fn(&str) -> bool,
    ) -> Result<CaseValue, MasterError> {
        let Some(var) = md.variable(name) else {
            if uses(name) {
                return Ok(v);
            }
            return Err(self
                .src
                .key_error(span, dotted, self.not_a_variable(md, name)));
        };
        if !var.settable_before_init() {
            let why = match (var.causality, var.variability) {
                (_, Variability::Constant) => "it is a constant".to_string(),
                (Causality::Output, _) => "it is an output".to_string(),
                (c, _) => format!("its causality is {c:?}"),
            };
            return Err(self
                .src
                .key_error(span, dotted, format!("'{name}' cannot be set: {why}")));
        }
        v.coerce(var.ty)
            .map_err(|e| self.src.key_error(span, dotted, format!("'{name}': {e}")))
    }

    fn expressions(&self, table: &ExprTable, what: &str) -> Result<Vec<Expr>, MasterError> {
        let mut out = Vec::new();
        for (key, value) in in_file_order(table) {
            if key.get_ref().is_empty() {
                return Err(self.src.key_error(key.span(), what, "empty name"));
            }
            if value.get_ref().trim().is_empty() {
                return Err(self.src.key_error(
                    value.span(),
                    &format!("{what}.{}", key.get_ref()),
                    "empty expression",
                ));
            }
            out.push(Expr {
                name: key.get_ref().clone(),
                source: value.get_ref().clone(),
            });
        }
        Ok(out)
    }

    fn expr_span(&self, table: &ExprTable, name: &str) -> Range<usize> {
        table
            .iter()
            .find(|(k, _)| k.get_ref() == name)
            .map_or(0..0, |(_, v)| v.span())
    }

    fn search(&self, r: &RawSearch, md: &ModelDescription) -> Result<Search, MasterError> {
        let src = &self.src;
        let goal = match r.goal.get_ref().as_str() {
            "max" => Goal::Max,
            "min" => Goal::Min,
            other => {
                return Err(src.key_error(
                    r.goal.span(),
                    "search.goal",
                    format!("'{other}': use \"max\" (largest value that works) or \"min\""),
                ))
            }
        };
        let finite = |v: &Spanned<f64>, key: &str, positive: bool| {
            let x = *v.get_ref();
            if !x.is_finite() || (positive && x <= 0.0) {
                let what = if positive {
                    "a positive number"
                } else {
                    "a finite number"
                };
                return Err(src.key_error(v.span(), key, format!("must be {what}")));
            }
            Ok(x)
        };
        let start = finite(&r.start, "search.start", false)?;
        let step = finite(&r.step, "search.step", true)?;
        let limit = finite(&r.limit, "search.limit", false)?;
        let resolution = finite(&r.resolution, "search.resolution", true)?;
        let growth = match &r.growth {
            Some(g) if !(g.get_ref().is_finite() && *g.get_ref() >= 1.0) => {
                return Err(src.key_error(g.span(), "search.growth", "must be at least 1"))
            }
            Some(g) => *g.get_ref(),
            None => 1.0,
        };
        let wrong_side = match goal {
            Goal::Max => limit <= start,
            Goal::Min => limit >= start,
        };
        if wrong_side {
            return Err(src.key_error(
                r.limit.span(),
                "search.limit",
                format!(
                    "a search for the {} value goes {} from start = {start}: limit {limit} \
                     is on the other side",
                    if goal == Goal::Max {
                        "largest"
                    } else {
                        "smallest"
                    },
                    if goal == Goal::Max { "up" } else { "down" },
                ),
            ));
        }
        let errors_fail_predicate = match r.on_error.as_ref().map(|s| s.get_ref().as_str()) {
            None | Some("fail") => false,
            Some("false") => true,
            Some(other) => {
                let span = r.on_error.as_ref().map_or(0..0, Spanned::span);
                return Err(src.key_error(
                    span,
                    "search.on_error",
                    format!("'{other}': use \"fail\" (the case fails) or \"false\" (the value does not work)"),
                ));
            }
        };
        let integer = match md.variable(r.parameter.get_ref()) {
            Some(v) => match v.ty {
                VarType::Real => false,
                VarType::Integer => true,
                _ => {
                    return Err(src.key_error(
                        r.parameter.span(),
                        "search.parameter",
                        format!("'{}' is {}: a search needs a number", v.name, v.ty.name()),
                    ))
                }
            },
            None => false,
        };
        if integer && resolution < 1.0 {
            return Err(src.key_error(
                r.resolution.span(),
                "search.resolution",
                "the parameter is an Integer: the resolution must be at least 1",
            ));
        }
        Ok(Search {
            parameter: r.parameter.get_ref().clone(),
            goal,
            start,
            step,
            limit,
            resolution,
            growth,
            predicate: r.predicate.get_ref().clone(),
            errors_fail_predicate,
            at_failure: self.expressions(&r.at_failure, "search.at_failure")?,
            integer,
        })
    }

    /// Evaluates every expression once before anything runs: `[derive]` on every case (its
    /// values must suit their variables), metrics and the predicate on a placeholder run
    /// (syntax, names of constants and recorded variables).
    fn check_expressions(&self, study: &Study, raw: &RawFile) -> Result<(), MasterError> {
        let src = &self.src;
        let md = study.model_description();
        let start = study.search.as_ref().map(|s| s.value_at(s.start));
        for case in &study.cases {
            let values = study_values(study, case.index, start.clone());
            for d in &study.derive {
                let span = self.expr_span(&raw.derive, &d.name);
                let dotted = format!("derive.{}", d.name);
                let fail = |e: String| {
                    let which = if study.cases.len() > 1 {
                        format!(" (case {})", case.index)
                    } else {
                        String::new()
                    };
                    src.key_error(span.clone(), &dotted, format!("{e}{which}"))
                };
                let (v, _) = Evaluator::with(|e| e.eval(&d.source, &values, Against::Values))
                    .map_err(fail)?;
                let ty = md.variable(&d.name).expect("checked").ty;
                CaseValue::from_dynamic(&v)
                    .and_then(|v| v.coerce(ty))
                    .map_err(fail)?;
            }
        }
        let Some(first) = study.cases.first() else {
            return Ok(());
        };
        let mut values = study_values(study, first.index, start);
        for d in &study.derive {
            let (v, _) = Evaluator::with(|e| e.eval(&d.source, &values, Against::Values))
                .map_err(MasterError::Config)?;
            values.push((
                d.name.clone(),
                CaseValue::from_dynamic(&v).map_err(MasterError::Config)?,
            ));
        }
        let exp = &study.experiment;
        let placeholder = Rc::new(RunData::placeholder(
            &study.recorded,
            exp.start_time,
            exp.stop_time,
        ));
        // (dotted key, span, source, is the predicate)
        let mut checks: Vec<(String, Range<usize>, &str, bool)> = study
            .metrics
            .iter()
            .map(|m| {
                let span = self.expr_span(&raw.metrics, &m.name);
                (
                    format!("metrics.{}", m.name),
                    span,
                    m.source.as_str(),
                    false,
                )
            })
            .collect();
        if let (Some(search), Some(rs)) = (&study.search, &raw.search) {
            checks.push((
                "search.predicate".into(),
                rs.predicate.span(),
                &search.predicate,
                true,
            ));
            for m in &search.at_failure {
                let span = self.expr_span(&rs.at_failure, &m.name);
                checks.push((
                    format!("search.at_failure.{}", m.name),
                    span,
                    &m.source,
                    false,
                ));
            }
        }
        for (dotted, span, source, predicate) in checks {
            let (v, unknown) =
                Evaluator::with(|e| e.eval(source, &values, Against::Check(&placeholder)))
                    .map_err(|e| src.key_error(span.clone(), &dotted, e))?;
            if let Some(n) = unknown.first() {
                let known: Vec<&str> = study.recorded.iter().map(|c| c.name.as_str()).collect();
                let hint = known
                    .iter()
                    .map(|k| (strsim::jaro_winkler(n, k), *k))
                    .filter(|(s, _)| *s > 0.8)
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or(String::new(), |(_, k)| format!(" (did you mean {k}?)"));
                return Err(src.key_error(
                    span,
                    &dotted,
                    format!(
                        "'{n}' is not a recorded variable{hint}; recorded: {}",
                        known.join(", ")
                    ),
                ));
            }
            if predicate && !(v.is_bool() || v.is_unit()) {
                return Err(src.key_error(
                    span,
                    &dotted,
                    format!(
                        "the predicate must give true or false, not {}",
                        v.type_name()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The values of case `i` an expression or run sees: `[parameters]`, then the case's own,
/// then (during a search) the searched parameter.
pub fn study_values(
    study: &Study,
    i: usize,
    searched: Option<CaseValue>,
) -> Vec<(String, CaseValue)> {
    let mut values = study.base.clone();
    values.extend(study.case_values(i));
    if let (Some(s), Some(v)) = (&study.search, searched) {
        values.push((s.parameter.clone(), v));
    }
    values
}

/// The row key of a case: the study hash and the case's values.
pub fn case_key(study_hash: &str, columns: &[String], values: &[CaseValue]) -> String {
    let mut h = Fnv::default();
    h.field(study_hash);
    for (n, v) in columns.iter().zip(values) {
        h.field(n).field(&v.to_fmi_text()).field(v.kind());
    }
    h.hex()
}

/// Hash of everything that decides a case's result besides its own values: the FMU's bytes,
/// scripts and input table, the experiment, timeout, recorded variables, base values, derive
/// expressions, metrics and search. Not the case list (extending a grid keeps the rows done),
/// nor the study's name, `[slurm]` or `[plot]`.
#[allow(clippy::too_many_arguments)]
fn study_hash(
    fmu: &Path,
    script: Option<&ScriptFile>,
    case_scripts: &BTreeMap<String, ScriptFile>,
    inputs: Option<&InputTable>,
    exp: &Experiment,
    timeout: Option<Duration>,
    record: &[String],
    base: &[(String, CaseValue)],
    derive: &[Expr],
    metrics: &[Expr],
    search: Option<&Search>,
) -> Result<String, String> {
    let bytes = std::fs::read(fmu).map_err(|e| format!("cannot read {}: {e}", fmu.display()))?;
    let mut h = Fnv::default();
    h.field("trrex sweep study v1");
    h.field(&Fnv::default().write(&bytes).hex());
    if let Some(s) = script {
        h.field("script").field(&s.text);
    }
    for (name, s) in case_scripts {
        h.field("case script").field(name).field(&s.text);
    }
    if let Some(t) = inputs {
        h.field("inputs").field(&format!("{t:?}"));
    }
    h.field(&format!(
        "{:?} {:?} {:?} {:?} {:?}",
        exp.start_time, exp.stop_time, exp.step, exp.tolerance, timeout
    ));
    for r in record {
        h.field("record").field(r);
    }
    for (n, v) in base {
        h.field("base")
            .field(n)
            .field(&v.to_fmi_text())
            .field(v.kind());
    }
    for (what, list) in [("derive", derive), ("metric", metrics)] {
        for e in list {
            h.field(what).field(&e.name).field(&e.source);
        }
    }
    if let Some(s) = search {
        h.field("search").field(&format!("{s:?}"));
    }
    Ok(h.hex())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mentions_are_whole_words() {
        assert!(mentions("rad(slope_deg)", "slope_deg"));
        assert!(!mentions("rad(slope_degrees)", "slope_deg"));
        assert!(!mentions("xslope_deg", "slope_deg"));
    }
}
