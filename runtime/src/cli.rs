//! The `trrex` command line (clap derive), following FMPy's conventions where they exist:
//! `trrex info <fmu>`, `trrex simulate <fmu> …`, `trrex run <script.rhai> --fmu <fmu> …`,
//! `trrex tracked <vehicle.toml> [--csv]` (a tracked vehicle's driving theory, from tracked.fmu).
//!
//! Errors end the process with one line `trrex: error: …` and exit code 1 (2 for usage
//! errors, from clap); Ctrl-C stops the run at the next communication point, flushes the
//! results and exits with 130. A progress bar appears on stderr once a run has taken more
//! than a second, never when stderr is not a terminal or `CI` is set.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use clap::{Args, Parser, Subcommand};

use crate::error::MasterError;
use crate::fmi::archive::read_model_description;
use crate::fmi::instance::Fmu;
use crate::fmi::model_description::{ModelDescription, Variable};
use crate::inputs::{InputFeeder, InputTable};
use crate::isolate::{results_note, timeout_error, Deadline, KeptRows};
use crate::master::{Experiment, Master, MasterOptions, RunSummary, Supervisor};
use crate::plot::plot_svg;
use crate::results::{ClockThrottle, CsvWriter, Recording, ResultSink, Tee};

/// trrex: co-simulation of FMI 2.0 FMUs with rhai mission scripts.
#[derive(Parser, Debug)]
#[command(name = "trrex", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Show an FMU's model description: name, GUID, capabilities, default experiment, variables.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
    /// Simulate an FMU (and optionally more instances connected to it) and write a CSV.
    Simulate {
        /// The .fmu file.
        fmu: PathBuf,
        /// Run options.
        #[command(flatten)]
        run: RunArgs,
    },
    /// Run a rhai mission script supervising an FMU.
    Run {
        /// The mission script (.rhai).
        script: PathBuf,
        /// The .fmu file the mission drives.
        #[arg(long)]
        fmu: PathBuf,
        /// Run options.
        #[command(flatten)]
        run: RunArgs,
    },
    /// Lunar rover architecture trade (figures of merit, normalisation, AHP, ranking).
    Trade {
        /// The trade description, e.g. scripts/lunar/trade.toml.
        spec: PathBuf,
        /// Use the thesis's own raw tables instead of simulations.
        #[arg(long)]
        thesis_data: bool,
        /// Parent folder of the results (written to <OUT_DIR>/<name>/).
        #[arg(long, default_value = "target/trade")]
        out_dir: PathBuf,
        /// The lunar rover FMU the missions run through [default: target/fmu/lunar_rover.fmu].
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Coarse searches (speed steps of 0.3 m/s, four radii): a quick look, not the trade.
        #[arg(long)]
        quick: bool,
        /// Threads for the simulations [default: every core].
        #[arg(short, long)]
        jobs: Option<usize>,
    },
    /// Run a parameter study (grid, zip, CSV or random cases, searches) in parallel, as
    /// shards, or as a Slurm array job; `trrex sweep merge` joins shard files.
    Sweep(crate::sweep::cli::SweepArgs),
    /// Print a tracked vehicle's driving-theory table (limit angles, passability, Tables 1-3)
    /// computed by tracked.fmu from a vehicle file.
    Tracked {
        /// The vehicle file (TOML), e.g. models/params/tracked/support_equipment.toml.
        vehicle: PathBuf,
        /// Write `quantity,value,unit` CSV rows to stdout instead of the table.
        #[arg(long)]
        csv: bool,
        /// The tracked FMU [default: $TRREX_TRACKED_FMU, else target/fmu/tracked.fmu].
        #[arg(long)]
        fmu: Option<PathBuf>,
    },
}

/// Options shared by `simulate` and `run`.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Start time, s [default: DefaultExperiment startTime, else 0].
    #[arg(long, allow_negative_numbers = true)]
    pub start_time: Option<f64>,
    /// Stop time, s [default: DefaultExperiment stopTime, else 1].
    #[arg(long, allow_negative_numbers = true)]
    pub stop_time: Option<f64>,
    /// Communication step, s [default: DefaultExperiment stepSize, else (stop-start)/500].
    #[arg(long, visible_alias = "output-interval")]
    pub step: Option<f64>,
    /// Result file (CSV) [default: <modelName>_out.csv].
    #[arg(long, visible_alias = "output-file")]
    pub out: Option<PathBuf>,
    /// Set a parameter or start value before initialization: name=value (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Set an input (held constant unless a script changes it): name=value (repeatable).
    #[arg(long = "input", value_name = "NAME=VALUE")]
    pub inputs: Vec<String>,
    /// Time-varying inputs: a CSV with a "time" column and one column per input (FMPy's
    /// format; Reals interpolated linearly, Integers/Booleans held; a repeated time is a jump).
    #[arg(long, value_name = "FILE.csv")]
    pub input_file: Option<PathBuf>,
    /// Variables to record, comma separated [default: all outputs].
    #[arg(long, value_delimiter = ',')]
    pub record: Vec<String>,
    /// Also plot the recorded variables to an SVG file [default name: the CSV's, .svg].
    #[arg(long, num_args = 0..=1, value_name = "FILE.svg")]
    pub plot: Option<Option<PathBuf>>,
    /// Name of the FMU's instance [default: its modelIdentifier].
    #[arg(long)]
    pub name: Option<String>,
    /// Another FMU instance: name=path.fmu (repeatable); refer to its variables as name.var.
    #[arg(long = "with", value_name = "NAME=FMU")]
    pub with: Vec<String>,
    /// Connect an output to an input: "a.y -> b.u" (repeatable).
    #[arg(long = "connect", value_name = "\"A.OUT -> B.IN\"")]
    pub connections: Vec<String>,
    /// Relative tolerance for the FMUs' solvers (fmi2SetupExperiment).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Print all FMU log messages and a trace of the FMI calls (and instantiate with
    /// loggingOn, every log category on).
    #[arg(long, visible_alias = "fmi-logging")]
    pub verbose: bool,
    /// Redo a step an FMU discards in halves, after rolling every FMU back (needs
    /// canGetAndSetFMUstate; every FMU's state is then saved before every step).
    #[arg(long)]
    pub retry_discarded: bool,
    /// Run the simulation in a child process: an FMU that crashes (or, with --timeout, hangs
    /// inside a call) ends the run with a one-line error, the CSV kept up to the last
    /// completed step (docs/RELIABILITY.md).
    #[arg(long)]
    pub isolate: bool,
    /// Wall-time limit of the run, s, checked at every communication point; with --isolate an
    /// FMU stuck inside a call is killed shortly after it.
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// This process is the child of an `--isolate` run (set by trrex itself).
    #[arg(long = "isolated-child", hide = true)]
    pub isolated_child: bool,
}

impl RunArgs {
    /// `--timeout` as a duration (positive and finite, or an error).
    pub fn timeout(&self) -> Result<Option<Duration>, MasterError> {
        match self.timeout {
            None => Ok(None),
            Some(s) if s > 0.0 && s.is_finite() => Ok(Some(Duration::from_secs_f64(s))),
            Some(s) => Err(MasterError::Config(format!(
                "--timeout {s} must be a positive number of seconds"
            ))),
        }
    }
}

/// Runs the CLI on the process arguments; returns the exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("trrex: error: {e}");
            1
        }
    }
}

fn dispatch(cli: Cli) -> Result<i32, MasterError> {
    match cli.command {
        Command::Info { fmu } => {
            // Like `fmpy info`: the binary is not loaded (not even inflated), so an FMU for
            // another platform or one whose library cannot load here can still be inspected.
            let md = ModelDescription::parse(&read_model_description(&fmu)?)?;
            print!("{}", describe(&md));
            Ok(0)
        }
        Command::Simulate { fmu, run } => simulate(&fmu, None, &run),
        Command::Run { script, fmu, run } => simulate(&fmu, Some(&script), &run),
        Command::Trade {
            spec,
            thesis_data,
            out_dir,
            fmu,
            quick,
            jobs,
        } => {
            let opts = crate::trade::TradeOptions {
                fmu,
                quick,
                jobs,
                progress: true,
                ..crate::trade::TradeOptions::new(spec, thesis_data, out_dir)
            };
            let dir = crate::trade::run(&opts).map_err(MasterError::Config)?;
            println!("trrex trade: wrote {}", dir.display());
            Ok(0)
        }
        Command::Sweep(args) => crate::sweep::cli::main(args),
        Command::Tracked { vehicle, csv, fmu } => {
            let fmu = fmu.unwrap_or_else(crate::tracked::default_fmu);
            let rows = crate::tracked::report(&fmu, &vehicle)?;
            if csv {
                print!("{}", crate::tracked::csv(&rows));
            } else {
                let title = format!("Driving theory of {}", vehicle.display());
                print!("{}", crate::tracked::table(&title, &rows));
            }
            Ok(0)
        }
    }
}

fn split_assignment(text: &str, what: &str) -> Result<(String, String), MasterError> {
    text.split_once('=')
        .map(|(n, v)| (n.trim().to_string(), v.to_string()))
        .filter(|(n, _)| !n.is_empty())
        .ok_or_else(|| MasterError::Config(format!("{what} '{text}' must read name=value")))
}

/// The experiment from the options, falling back on the model's DefaultExperiment.
pub fn experiment(md: &ModelDescription, run: &RunArgs) -> Experiment {
    let d = &md.default_experiment;
    let start_time = run.start_time.or(d.start_time).unwrap_or(0.0);
    let stop_time = run.stop_time.or(d.stop_time).unwrap_or(start_time + 1.0);
    let step = run
        .step
        .or(d.step_size)
        .unwrap_or((stop_time - start_time) / 500.0);
    Experiment {
        start_time,
        stop_time,
        step,
        tolerance: run.tolerance.or(d.tolerance),
    }
}

fn simulate(fmu_path: &Path, script: Option<&Path>, run: &RunArgs) -> Result<i32, MasterError> {
    let started = Instant::now();
    let timeout = run.timeout()?;
    if run.isolate && !run.isolated_child {
        // This process loads no FMU binary: the model description only, for the CSV's name.
        let csv = run.out.clone().or_else(|| {
            let md = ModelDescription::parse(&read_model_description(fmu_path).ok()?).ok()?;
            Some(PathBuf::from(format!("{}_out.csv", md.model_name)))
        });
        return crate::isolate::supervise(csv.as_deref(), timeout);
    }
    let fmu = Fmu::open(fmu_path)?;
    let md = fmu.model_description();
    let exp = experiment(md, run);
    let name = run
        .name
        .clone()
        .unwrap_or_else(|| md.co_simulation.model_identifier.clone());
    let mut fmus = vec![(name, fmu.clone())];
    for w in &run.with {
        let (n, p) = split_assignment(w, "--with")?;
        fmus.push((n, Fmu::open(Path::new(&p))?));
    }
    let options = MasterOptions {
        verbose: run.verbose,
        retry_discarded: run.retry_discarded,
        ..MasterOptions::default()
    };
    let mut master = Master::new(fmus, exp, options)?;
    for c in &run.connections {
        master.connect(c)?;
    }
    let mut mission = match script {
        Some(path) => {
            let mut m = crate::script::Mission::from_file(path)?;
            m.set_variable_names(master.variable_names());
            m.apply_parameters(|n, v| master.set_value(n, v))?;
            Some(m)
        }
        None => None,
    };
    for a in run.params.iter().chain(&run.inputs) {
        let (n, v) = split_assignment(a, "value")?;
        master.set_value(&n, &v)?;
    }
    let feeder =
        match &run.input_file {
            Some(path) => {
                let table = InputTable::from_path(path)?;
                Some(InputFeeder::bind(table, &mut master).map_err(|e| {
                    MasterError::Config(format!("input file {}: {e}", path.display()))
                })?)
            }
            None => None,
        };
    if !run.record.is_empty() {
        master.record(&run.record)?;
    }
    let out = run
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}_out.csv", md.model_name)));
    let plot = run
        .plot
        .as_ref()
        .map(|p| p.clone().unwrap_or_else(|| out.with_extension("svg")));
    let title = match script {
        Some(s) => format!("{} — {}", md.model_name, s.display()),
        None => md.model_name.clone(),
    };
    let interrupt = master.interrupt_flag();
    install_interrupt_handler(interrupt.clone());
    let mut csv = CsvWriter::create(&out)?;
    let mut rec = Recording::default();
    let inner = mission.as_mut().map(|m| m as &mut dyn Supervisor);
    let mut feeder = feeder.map(|f| f.with_inner(inner));
    let sup = match feeder.as_mut() {
        Some(f) => Some(f as &mut dyn Supervisor),
        None => mission.as_mut().map(|m| m as &mut dyn Supervisor),
    };
    let mut deadline = None;
    let mut fired = None;
    let sup = match timeout {
        Some(limit) => {
            let d = deadline.insert(Deadline::new(sup, started, limit));
            fired = Some(d.fired());
            Some(d as &mut dyn Supervisor)
        }
        None => sup,
    };
    let mut progress = Progress::new(&exp);
    let mut tee;
    let sink: &mut dyn ResultSink = if plot.is_some() {
        tee = Tee {
            a: &mut csv,
            b: &mut rec,
        };
        &mut tee
    } else {
        &mut csv
    };
    // The isolated child makes every row durable at once: a crash loses no completed step.
    let mut kept = KeptRows::new(sink, run.isolated_child);
    let result = master.run(sup, &mut kept, &mut |t| progress.update(t));
    let last_time = kept.last_time;
    progress.finish();
    let timed_out = fired.and_then(|f| f.get());
    drop(csv);
    let plotted = match &plot {
        Some(p) if !rec.time.is_empty() => plot_svg(&rec, p, &title).map(|()| Some(p.clone())),
        _ => Ok(None),
    };
    let note =
        |e: MasterError| MasterError::Config(format!("{e} {}", results_note(last_time, &out)));
    let summary = result.map_err(note)?;
    if let (Some(t), Some(limit)) = (timed_out, timeout) {
        return Err(note(timeout_error(limit, t)));
    }
    report(&summary, &out, plotted?.as_deref());
    Ok(if interrupt.load(Ordering::Relaxed) {
        130
    } else {
        0
    })
}

fn report(summary: &RunSummary, out: &Path, plot: Option<&Path>) {
    let mut line = format!(
        "trrex: {} steps to t = {} s",
        summary.steps, summary.end_time
    );
    if summary.retried_steps > 0 {
        line += &format!(
            " ({} discarded steps redone with smaller steps)",
            summary.retried_steps
        );
    }
    if let Some(reason) = &summary.stopped {
        line += &format!("; stopped: {reason}");
    }
    line += &format!("; results: {}", out.display());
    if let Some(p) = plot {
        line += &format!("; plot: {}", p.display());
    }
    eprintln!("{line}");
}

pub(crate) fn install_interrupt_handler(flag: Arc<AtomicBool>) {
    // A second Ctrl-C while the first is being handled quits at once.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::Relaxed) {
            eprintln!("trrex: interrupted twice, quitting");
            std::process::exit(130);
        }
    });
}

/// A progress bar shown only for runs longer than a second, on a terminal, outside CI. It is
/// redrawn at most every [`Progress::REDRAW`]; the clock is read about once a millisecond
/// ([`ClockThrottle`]), not at every communication step.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    started: Instant,
    last_draw: Option<Instant>,
    clock: ClockThrottle,
    enabled: bool,
    exp: Experiment,
}

impl Progress {
    /// Shortest time between two redraws.
    const REDRAW: Duration = Duration::from_millis(100);

    fn new(exp: &Experiment) -> Self {
        let enabled = std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
        Self {
            bar: None,
            started: Instant::now(),
            last_draw: None,
            clock: ClockThrottle::new(),
            enabled,
            exp: *exp,
        }
    }

    fn update(&mut self, t: f64) {
        if !self.enabled || !self.clock.due() {
            return;
        }
        let now = Instant::now();
        if self.last_draw.is_some_and(|last| now - last < Self::REDRAW) {
            return;
        }
        self.last_draw = Some(now);
        let permille = |t: f64| {
            ((t - self.exp.start_time) / (self.exp.stop_time - self.exp.start_time) * 1000.0)
                .clamp(0.0, 1000.0) as u64
        };
        if self.bar.is_none() && self.started.elapsed() > Duration::from_secs(1) {
            let bar = indicatif::ProgressBar::new(1000);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% t = {msg} s, {elapsed} elapsed, ~{eta} left",
            ) {
                bar.set_style(style);
            }
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(permille(t));
            bar.set_message(format!("{t:.3}"));
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// The text of `trrex info`.
pub fn describe(md: &ModelDescription) -> String {
    let cs = &md.co_simulation;
    let flags = [
        (
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
        ),
        ("canGetAndSetFMUstate", cs.can_get_and_set_fmu_state),
        ("canSerializeFMUstate", cs.can_serialize_fmu_state),
        (
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
        ),
        ("canInterpolateInputs", cs.can_interpolate_inputs),
        ("canRunAsynchronuously", cs.can_run_asynchronuously),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
        ),
        (
            "canNotUseMemoryManagementFunctions",
            cs.can_not_use_memory_management_functions,
        ),
        ("needsExecutionTool", cs.needs_execution_tool),
    ];
    let on: Vec<&str> = flags.iter().filter(|f| f.1).map(|f| f.0).collect();
    let opt = |x: Option<f64>, unit: &str| x.map_or("-".to_string(), |v| format!("{v}{unit}"));
    let d = &md.default_experiment;
    let mut s = String::new();
    s += &format!("Model name:        {}\n", md.model_name);
    s += &format!(
        "FMI version:       {} (co-simulation{})\n",
        md.fmi_version,
        if md.has_model_exchange {
            ", model exchange"
        } else {
            ""
        }
    );
    s += &format!("GUID:              {}\n", md.guid);
    s += &format!("Model identifier:  {}\n", cs.model_identifier);
    if let Some(desc) = &md.description {
        s += &format!("Description:       {desc}\n");
    }
    if let Some(tool) = &md.generation_tool {
        s += &format!("Generation tool:   {tool}\n");
    }
    s += &format!(
        "Capabilities:      {}\n",
        if on.is_empty() {
            "-".into()
        } else {
            on.join(", ")
        }
    );
    s += &format!(
        "Default experiment: start {}, stop {}, step {}, tolerance {}\n",
        opt(d.start_time, " s"),
        opt(d.stop_time, " s"),
        opt(d.step_size, " s"),
        opt(d.tolerance, "")
    );
    if !md.log_categories.is_empty() {
        let cats: Vec<&str> = md.log_categories.iter().map(|c| c.name.as_str()).collect();
        s += &format!("Log categories:    {}\n", cats.join(", "));
    }
    s += &format!("\nVariables ({}):\n", md.variables.len());
    s += &variable_table(&md.variables);
    s
}

fn variable_table(vars: &[Variable]) -> String {
    let header = [
        "name",
        "causality",
        "variability",
        "type",
        "unit",
        "start",
        "description",
    ];
    let rows: Vec<[String; 7]> = vars
        .iter()
        .map(|v| {
            let unit = match (&v.unit, &v.display_unit) {
                (Some(u), Some(d)) if d != u => format!("{u} ({d})"),
                (Some(u), _) => u.clone(),
                _ => String::new(),
            };
            [
                v.name.clone(),
                camel(&format!("{:?}", v.causality)),
                camel(&format!("{:?}", v.variability)),
                v.type_name().to_string(),
                unit,
                v.start.as_ref().map_or(String::new(), |x| x.to_string()),
                v.description.clone().unwrap_or_default(),
            ]
        })
        .collect();
    let mut width = header.map(str::len);
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut l = String::from("  ");
        for (i, c) in cells.iter().enumerate() {
            if i + 1 == cells.len() {
                l += c;
            } else {
                l += &format!("{c:<w$}  ", w = width[i]);
            }
        }
        l.trim_end().to_string() + "\n"
    };
    let mut s = line(&header.map(String::from));
    for r in &rows {
        s += &line(r);
    }
    s
}

/// `CalculatedParameter` → `calculatedParameter` (the XML spelling).
fn camel(debug: &str) -> String {
    let mut c = debug.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
