//! One FMU instance driven through the C API, with the importer's side of the contract: a
//! logger that records what the FMU says, `calloc`/`free` memory callbacks, and typed getters
//! and setters by name or value reference.
//!
//! ## The logger
//! The importer's C-variadic logger of `trrex_fmi2::importer` (the one `trrex` uses): it
//! formats with `vsnprintf`, as C importers and FMPy do, and hands the text and the format to
//! the instance's [`LogSink`]. The formats are kept for `logging.escaped`: an FMU must pass
//! `"%s"` or escape every `%` of its text.

use std::ffi::{c_void, CStr, CString};
use std::sync::Mutex;

use anyhow::{bail, ensure, Context};
use trrex_fmi2::importer::{LogEnv, LogMessage, LogReceiver};
use trrex_fmi2::types::{self as t, fmi2Component, Fmi2Status, Fmi2Type};

use super::api::Api;
use super::model::{Model, VarType};
use super::Fmu;

/// One message the FMU logged.
#[derive(Clone, Debug)]
pub struct LogRecord {
    /// Status passed with the message.
    pub status: Fmi2Status,
    /// Category.
    pub category: String,
    /// Text (format applied when it was `"%s"`).
    pub text: String,
}

/// What the logger records for one instance (the receiver of its [`Sink`]).
#[derive(Default)]
pub struct LogSink(pub Mutex<Vec<LogRecord>>);

/// The `componentEnvironment` of an instance: the C logger's header, then the [`LogSink`].
pub type Sink = LogEnv<LogSink>;

/// Formats seen by any logger in this process (for the `%`-escaping check).
pub static ALL_FORMATS: Mutex<Vec<String>> = Mutex::new(Vec::new());

impl LogReceiver for LogSink {
    fn receive(&self, m: &LogMessage<'_>) {
        if let Ok(mut v) = self.0.lock() {
            v.push(LogRecord {
                status: m.status,
                category: m.category.to_owned(),
                text: m.text.to_owned(),
            });
        }
        if let Ok(mut v) = ALL_FORMATS.lock() {
            v.push(m.format.to_owned());
        }
    }
}

/// A fresh, empty sink.
pub fn sink() -> Box<Sink> {
    LogEnv::new(LogSink::default())
}

/// The records of a sink so far.
pub fn records(sink: &Sink) -> Vec<LogRecord> {
    sink.receiver()
        .0
        .lock()
        .map(|v| v.clone())
        .unwrap_or_default()
}

/// Callbacks as FMPy passes them (logger, calloc, free, no stepFinished), with `env`: NULL or
/// a live [`Sink`].
pub fn callbacks(env: *mut c_void) -> t::fmi2CallbackFunctions {
    trrex_fmi2::importer::callbacks(env)
}

/// A live instance; freed on drop.
pub struct Instance<'a> {
    /// The functions.
    pub api: &'a Api,
    /// The model description.
    pub model: &'a Model,
    /// The component pointer (never NULL).
    pub c: fmi2Component,
    /// Messages logged by this instance.
    pub sink: Box<Sink>,
}

// SAFETY: an FMI instance may be used from any one thread at a time (the standard requires
// only that calls on one instance are not concurrent); `Instance` is not `Sync`.
unsafe impl Send for Instance<'_> {}

impl<'a> Instance<'a> {
    /// Instantiates as FMPy does (co-simulation, file:///…/resources, logging off).
    pub fn new(fmu: &'a Fmu, name: &str) -> anyhow::Result<Self> {
        Self::with_api(&fmu.api, fmu, name)
    }

    /// Same, through another opened copy of the binary.
    pub fn with_api(api: &'a Api, fmu: &'a Fmu, name: &str) -> anyhow::Result<Self> {
        let sink = sink();
        let cb = sink.callbacks();
        let name = CString::new(name)?;
        let guid = CString::new(fmu.model.guid.as_str())?;
        let res = CString::new(fmu.resource_uri.as_str())?;
        // SAFETY: all pointers valid for the call; the FMU copies what it keeps.
        let c = unsafe {
            (api.instantiate)(
                name.as_ptr(),
                Fmi2Type::CO_SIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
                &cb,
                0,
                0,
            )
        };
        if c.is_null() {
            bail!("fmi2Instantiate returned NULL: {}", messages(&sink));
        }
        Ok(Self {
            api,
            model: &fmu.model,
            c,
            sink,
        })
    }

    /// Everything logged so far, one line.
    pub fn log_text(&self) -> String {
        messages(&self.sink)
    }

    /// Fails with the log when `s` is not OK.
    pub fn ok(&self, what: &str, s: Fmi2Status) -> anyhow::Result<()> {
        ensure!(
            s == Fmi2Status::OK,
            "{what} returned {} (log: {})",
            s.name(),
            self.log_text()
        );
        Ok(())
    }

    /// `fmi2SetupExperiment(no tolerance, start, stop defined)`.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> Fmi2Status {
        let (def, stop) = stop.map_or((0, 0.0), |s| (1, s));
        // SAFETY: valid component.
        unsafe { (self.api.setup_experiment)(self.c, 0, 0.0, start, def, stop) }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_init(&self) -> Fmi2Status {
        unsafe { (self.api.enter_initialization_mode)(self.c) }
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_init(&self) -> Fmi2Status {
        unsafe { (self.api.exit_initialization_mode)(self.c) }
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    pub fn step(&self, t: f64, h: f64) -> Fmi2Status {
        unsafe { (self.api.do_step)(self.c, t, h, 1) }
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> Fmi2Status {
        unsafe { (self.api.terminate)(self.c) }
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> Fmi2Status {
        unsafe { (self.api.reset)(self.c) }
    }

    /// Setup, enter and exit initialization with start values `params` (name, value).
    pub fn initialize(&self, stop: Option<f64>, params: &[(&str, f64)]) -> anyhow::Result<()> {
        self.ok("fmi2SetupExperiment", self.setup(0.0, stop))?;
        for (name, v) in params {
            self.ok(&format!("set {name}"), self.set(name, *v)?)?;
        }
        self.ok("fmi2EnterInitializationMode", self.enter_init())?;
        self.ok("fmi2ExitInitializationMode", self.exit_init())
    }

    /// Sets one variable by name from an f64 (Integer rounded, Boolean `!= 0`).
    pub fn set(&self, name: &str, v: f64) -> anyhow::Result<Fmi2Status> {
        let var = self.model.var(name)?;
        Ok(self.set_vr(var.ty, var.vr, v))
    }

    /// Sets one value reference of base type `ty` from an f64.
    pub fn set_vr(&self, ty: VarType, vr: u32, v: f64) -> Fmi2Status {
        let vrs = [vr];
        // SAFETY: one-element arrays, valid component.
        unsafe {
            match ty {
                VarType::Real => (self.api.set_real)(self.c, vrs.as_ptr(), 1, [v].as_ptr()),
                VarType::Integer => {
                    (self.api.set_integer)(self.c, vrs.as_ptr(), 1, [v as i32].as_ptr())
                }
                VarType::Boolean => {
                    (self.api.set_boolean)(self.c, vrs.as_ptr(), 1, [(v != 0.0) as i32].as_ptr())
                }
                VarType::String => {
                    let s = CString::new(format!("{v}")).expect("no NUL in a number");
                    (self.api.set_string)(self.c, vrs.as_ptr(), 1, [s.as_ptr()].as_ptr())
                }
            }
        }
    }

    /// Reads one value reference of type `ty` as f64 (Strings: their length).
    pub fn get_vr(&self, ty: VarType, vr: u32) -> (Fmi2Status, f64) {
        let vrs = [vr];
        // SAFETY: one-element arrays, valid component.
        unsafe {
            match ty {
                VarType::Real => {
                    let mut v = [f64::NAN];
                    let s = (self.api.get_real)(self.c, vrs.as_ptr(), 1, v.as_mut_ptr());
                    (s, v[0])
                }
                VarType::Integer => {
                    let mut v = [i32::MIN];
                    let s = (self.api.get_integer)(self.c, vrs.as_ptr(), 1, v.as_mut_ptr());
                    (s, v[0] as f64)
                }
                VarType::Boolean => {
                    let mut v = [-1];
                    let s = (self.api.get_boolean)(self.c, vrs.as_ptr(), 1, v.as_mut_ptr());
                    (s, v[0] as f64)
                }
                VarType::String => {
                    let mut v = [std::ptr::null()];
                    let s = (self.api.get_string)(self.c, vrs.as_ptr(), 1, v.as_mut_ptr());
                    let len = if v[0].is_null() {
                        -1.0
                    } else {
                        CStr::from_ptr(v[0]).to_bytes().len() as f64
                    };
                    (s, len)
                }
            }
        }
    }

    /// Reads a variable by name.
    pub fn get(&self, name: &str) -> anyhow::Result<f64> {
        let var = self.model.var(name)?;
        let (s, v) = self.get_vr(var.ty, var.vr);
        self.ok(&format!("get {name}"), s)?;
        Ok(v)
    }

    /// All output variables (ModelVariables order), as f64 bit patterns.
    pub fn output_bits(&self) -> anyhow::Result<Vec<u64>> {
        let mut out = Vec::new();
        for v in self
            .model
            .variables
            .iter()
            .filter(|v| v.causality == "output")
        {
            let (s, x) = self.get_vr(v.ty, v.vr);
            self.ok(&format!("get {}", v.name), s)?;
            out.push(x.to_bits());
        }
        Ok(out)
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: c came from fmi2Instantiate of this api and is freed once.
        unsafe { (self.api.free_instance)(self.c) }
    }
}

/// The log of a sink as one line.
pub fn messages(sink: &Sink) -> String {
    let v = records(sink);
    if v.is_empty() {
        return "nothing logged".into();
    }
    v.iter()
        .map(|r| format!("[{} {}] {}", r.status.name(), r.category, r.text))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Whether the sink holds at least one message of status Error or worse.
pub fn logged_error(sink: &Sink) -> bool {
    records(sink)
        .iter()
        .any(|r| r.status.0 >= Fmi2Status::ERROR.0)
}

/// The stepping scenario every run-based check shares: defaults, then from `t_on` on every
/// Boolean input true, Real and Integer inputs at their start value (or, `moved`, at another
/// legal value). For the cylinder: the built-in controller actuating the legs from `t_on`.
#[derive(Clone, Copy, Debug)]
pub struct Scenario {
    /// Communication step, s.
    pub h: f64,
    /// Time Boolean inputs switch on, s.
    pub t_on: f64,
    /// Real and Integer inputs away from their start values ([`moved_value`]).
    pub moved: bool,
}

impl Scenario {
    /// The default scenario: h = 10 ms, inputs on at 0.2 s.
    pub const DEFAULT: Self = Self {
        h: 0.01,
        t_on: 0.2,
        moved: false,
    };

    /// Sets the inputs for communication point `k` (t = k·h).
    pub fn apply_inputs(&self, inst: &Instance, k: usize) -> anyhow::Result<()> {
        let t = k as f64 * self.h;
        for v in inst
            .model
            .variables
            .iter()
            .filter(|v| v.causality == "input")
        {
            let value = match v.ty {
                VarType::Boolean => f64::from(u8::from(t >= self.t_on)),
                VarType::String => continue,
                _ if self.moved => moved_value(v),
                _ => v.start_f64().unwrap_or(0.0),
            };
            inst.ok(
                &format!("set input {}", v.name),
                inst.set_vr(v.ty, v.vr, value),
            )?;
        }
        Ok(())
    }

    /// Steps from point `k0` for `n` steps, returning the outputs after each step.
    pub fn run(&self, inst: &Instance, k0: usize, n: usize) -> anyhow::Result<Vec<Vec<u64>>> {
        let mut out = Vec::with_capacity(n);
        for k in k0..k0 + n {
            self.apply_inputs(inst, k)?;
            let t = k as f64 * self.h;
            inst.ok(&format!("fmi2DoStep at t = {t}"), inst.step(t, self.h))?;
            out.push(inst.output_bits()?);
        }
        Ok(out)
    }
}

/// A legal value of a Real or Integer input other than its start value: half way to its max
/// (or min), else one more.
pub fn moved_value(v: &super::model::Variable) -> f64 {
    let start = v.start_f64().unwrap_or(0.0);
    let step = match (v.max, v.min) {
        (Some(max), _) if max > start => 0.5 * (max - start),
        (_, Some(min)) if min < start => -0.5 * (start - min),
        _ => 1.0,
    };
    let x = start + step;
    if v.ty == VarType::Integer {
        // Round away from the start so the value moves, and stay within the bounds.
        let n = if step > 0.0 { x.ceil() } else { x.floor() };
        n.clamp(v.min.unwrap_or(f64::MIN), v.max.unwrap_or(f64::MAX))
    } else {
        x
    }
}

/// First difference between two runs, as a readable reason.
pub fn compare_runs(a: &[Vec<u64>], b: &[Vec<u64>], names: &[String]) -> anyhow::Result<()> {
    ensure!(
        a.len() == b.len(),
        "runs of {} and {} steps",
        a.len(),
        b.len()
    );
    for (k, (ra, rb)) in a.iter().zip(b).enumerate() {
        if let Some(i) = (0..ra.len()).find(|&i| ra[i] != rb[i]) {
            bail!(
                "step {k}: {} differs ({} vs {})",
                names.get(i).map_or("?", |s| s.as_str()),
                f64::from_bits(ra[i]),
                f64::from_bits(rb[i])
            );
        }
    }
    Ok(())
}

/// Names of the outputs in the order of [`Instance::output_bits`].
pub fn output_names(model: &Model) -> Vec<String> {
    model
        .variables
        .iter()
        .filter(|v| v.causality == "output")
        .map(|v| v.name.clone())
        .collect()
}

/// Runs `n` steps of the scenario in a fresh instance.
pub fn fresh_run(fmu: &Fmu, sc: Scenario, n: usize) -> anyhow::Result<Vec<Vec<u64>>> {
    let inst = Instance::new(fmu, "reference").context("reference run")?;
    inst.initialize(None, &[])?;
    sc.run(&inst, 0, n)
}
