//! Runs a sequence of [`Op`]s against an FMU binary through its C API, as an importer calls
//! it, and checks after every call what the standard and the project's guarantees require:
//!
//! - the status is the one the state table and the argument rules give ([`super::oracle`]);
//!   a refused call changes nothing (values read back are unchanged; the run goes on);
//! - no call returns `fmi2Fatal`; an instance that returned `fmi2Error` still accepts
//!   `fmi2FreeInstance` (every sequence ends by freeing what it made);
//! - values returned with `fmi2OK` are finite (Reals), 0/1 (Booleans), non-NULL (Strings),
//!   unless the instance is in its Error state; after every completed step every Real is read;
//! - a value set is read back unchanged; a restored FMU state gives back every value bit for
//!   bit; an FMU state dies with its instance (`fmi2FreeInstance` frees "all the allocated
//!   memory", FMI 2.0 §2.1.5);
//! - every problem status comes with a message in its enabled `logStatus…` category, every
//!   message in a declared, enabled category, passed through a `%`-safe format, under the
//!   instance's name; nothing is logged for a call on a dead handle.
//!
//! A crash or a hang kills the process running this: see [`crate::child`].

use std::collections::BTreeMap;
use std::ffi::{c_char, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

use trrex::fmi::binding::Fmi2Api;
use trrex::fmi::model_description::{ModelDescription, Value, Variable};
use trrex_fmi2::importer::{LogEnv, LogMessage, LogReceiver};
use trrex_fmi2::types::*;

use super::ops::*;
use super::oracle::{self, allowed, Func, St};

/// The FMU under test.
pub struct Target<'a> {
    /// Its 34 functions.
    pub api: &'a Fmi2Api,
    /// Its model description (as the `trrex` importer reads it).
    pub md: &'a ModelDescription,
    /// `file:///…/resources` of its extraction.
    pub resource_uri: String,
    /// Simulated seconds one sequence may ask for in total (steps beyond are skipped, not
    /// called: a valid step is work the FMU must do, however large).
    pub max_sim_time: f64,
}

/// What went wrong, at which call.
#[derive(Clone, Debug)]
pub struct Violation {
    /// Index of the op in the sequence.
    pub op: usize,
    /// The FMI call, with its arguments.
    pub call: String,
    /// What the rule says and what happened.
    pub what: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "op {}: {}: {}", self.op, self.call, self.what)
    }
}

type R<T = ()> = Result<T, Violation>;

/// Statuses returned, per function (for the summary: a distribution that is all `fmi2Error`
/// for a function would show a fuzzer that never gets past the argument checks).
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Function name → count per status code (OK, Warning, Discard, Error, Fatal, other).
    pub calls: BTreeMap<&'static str, [u64; 6]>,
    /// Steps not called because the sequence's simulated-time budget was spent.
    pub skipped_steps: u64,
    /// Calls not made because they would use a state with another instance.
    pub skipped_foreign: u64,
}

impl Stats {
    fn count(&mut self, f: &'static str, s: Fmi2Status) {
        let i = (s.0.clamp(0, 5)) as usize;
        self.calls.entry(f).or_default()[i] += 1;
    }

    /// Adds another run's counts.
    pub fn merge(&mut self, o: &Stats) {
        for (k, v) in &o.calls {
            let e = self.calls.entry(k).or_default();
            for i in 0..6 {
                e[i] += v[i];
            }
        }
        self.skipped_steps += o.skipped_steps;
        self.skipped_foreign += o.skipped_foreign;
    }

    /// Total calls made.
    pub fn total(&self) -> u64 {
        self.calls.values().map(|c| c.iter().sum::<u64>()).sum()
    }
}

/// One logged message.
#[derive(Clone, Debug)]
struct Msg {
    instance: String,
    text: String,
    status: Fmi2Status,
    category: String,
    format: String,
}

/// Receives an instance's messages.
#[derive(Default)]
struct Rec(Mutex<Vec<Msg>>);

impl LogReceiver for Rec {
    fn receive(&self, m: &LogMessage<'_>) {
        if let Ok(mut v) = self.0.lock() {
            v.push(Msg {
                instance: m.instance.to_owned(),
                text: m.text.to_owned(),
                status: m.status,
                category: m.category.to_owned(),
                format: m.format.to_owned(),
            });
        }
    }
}

impl Rec {
    fn take(&self) -> Vec<Msg> {
        self.0
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default()
    }
}

/// What the oracle knows of an instance's clock (what an FMU state restores).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Clock {
    st: St,
    /// Current time; `None` when only the FMU knows (after a discard).
    now: Option<f64>,
    stop: Option<f64>,
    terminated: Option<bool>,
    /// Restored from a damaged state the FMU accepted: only "no crash, no Fatal" is checked.
    lenient: bool,
}

impl Clock {
    fn fresh() -> Self {
        Self {
            st: St::Instantiated,
            now: Some(0.0),
            stop: None,
            terminated: Some(false),
            lenient: false,
        }
    }
}

/// An instance slot.
struct Inst {
    handle: fmi2Component,
    live: bool,
    id: u64,
    name: String,
    env: Option<Box<LogEnv<Rec>>>,
    clock: Clock,
    /// Log categories enabled, in LogCategories order.
    enabled: Vec<bool>,
}

impl Inst {
    fn empty() -> Self {
        Self {
            handle: null_mut(),
            live: false,
            id: 0,
            name: String::new(),
            env: None,
            clock: Clock::fresh(),
            enabled: Vec::new(),
        }
    }
}

/// The clock and every value (bits) when a state was saved; values `None`: not readable then.
type Snapshot = (Clock, Option<Vec<u64>>);

/// A saved-state slot.
#[derive(Clone)]
struct Saved {
    handle: fmi2FMUstate,
    live: bool,
    owner: u64,
    /// The clock and every value at the time it was saved; `None`: untrusted.
    snapshot: Option<Snapshot>,
}

impl Saved {
    fn empty() -> Self {
        Self {
            handle: null_mut(),
            live: false,
            owner: 0,
            snapshot: None,
        }
    }
}

/// Runs sequences against one target; reusable across sequences only through [`run`].
pub struct Exec<'a> {
    t: &'a Target<'a>,
    insts: Vec<Inst>,
    states: Vec<Saved>,
    serial: Option<(Vec<u8>, Option<Snapshot>)>,
    next_id: u64,
    op: usize,
    /// The slot of the call being made (whose log a violation quotes).
    current: Option<usize>,
    sim_time: f64,
    /// Statuses and values every call gave, in order (for comparing runs on threads).
    pub trace: Vec<u64>,
    /// Counts.
    pub stats: Stats,
}

// SAFETY: the raw handles are opaque values the FMU checks; an `Exec` is used by one thread
// at a time (moved into a scoped thread for `Op::Threads`).
unsafe impl Send for Exec<'_> {}

/// Runs `ops` on fresh instances, then frees everything; the trace and counts on success.
pub fn run(t: &Target<'_>, ops: &[Op]) -> Result<(Vec<u64>, Stats), Violation> {
    let mut e = Exec::new(t);
    let result = e.run_ops(ops);
    let cleanup = e.cleanup();
    result.and(cleanup)?;
    Ok((e.trace, e.stats))
}

/// What a call on a component argument reaches.
struct Target2 {
    handle: fmi2Component,
    slot: Option<usize>,
}

/// A `%`-safe format: `"%s"` (the text as its argument), or one whose every `%` is `%%`.
fn cat_ok(format: &str) -> bool {
    if format == "%s" {
        return true;
    }
    let mut chars = format.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '%' && chars.next() != Some('%') {
            return false;
        }
    }
    true
}

impl<'a> Exec<'a> {
    fn new(t: &'a Target<'a>) -> Self {
        Self {
            t,
            insts: (0..SLOTS).map(|_| Inst::empty()).collect(),
            states: (0..STATE_SLOTS).map(|_| Saved::empty()).collect(),
            serial: None,
            next_id: 1,
            op: 0,
            current: None,
            sim_time: 0.0,
            trace: Vec::new(),
            stats: Stats::default(),
        }
    }

    fn api(&self) -> &'a Fmi2Api {
        self.t.api
    }

    fn fail<T>(&self, call: &str, what: impl Into<String>) -> R<T> {
        Err(Violation {
            op: self.op,
            call: call.to_string(),
            what: what.into(),
        })
    }

    fn run_ops(&mut self, ops: &[Op]) -> R {
        for (i, op) in ops.iter().enumerate() {
            self.op = i;
            self.apply(op)?;
        }
        Ok(())
    }

    fn resolve(&self, c: Comp) -> Target2 {
        match c {
            Comp::Slot(i) => {
                let i = (i % SLOTS) as usize;
                let inst = &self.insts[i];
                Target2 {
                    handle: inst.handle,
                    slot: inst.live.then_some(i),
                }
            }
            Comp::Null => Target2 {
                handle: null_mut(),
                slot: None,
            },
            Comp::Garbage(x) => Target2 {
                handle: x as usize as fmi2Component,
                slot: None,
            },
        }
    }

    /// Records a status and checks it is one of `want` (an empty `want`: any but Fatal).
    fn status(
        &mut self,
        func: &'static str,
        call: &str,
        got: Fmi2Status,
        want: &[Fmi2Status],
    ) -> R {
        self.stats.count(func, got);
        self.trace.push(got.0 as u64);
        if got == Fmi2Status::FATAL {
            return self.fail(call, "returned fmi2Fatal (the FMUs document they never do)");
        }
        if !want.is_empty() && !want.contains(&got) {
            let names: Vec<String> = want.iter().map(|s| s.name().into_owned()).collect();
            let log = self.peek_log(self.current);
            return self.fail(
                call,
                format!(
                    "returned {}, the rules require {} (FMU log: {log:?})",
                    got.name(),
                    names.join(" or ")
                ),
            );
        }
        Ok(())
    }

    /// The log checks for a call on `slot` that returned `got`.
    fn check_log(&mut self, slot: Option<usize>, call: &str, got: Fmi2Status) -> R {
        let Some(i) = slot else {
            return Ok(());
        };
        let cats: Vec<String> = self
            .t
            .md
            .log_categories
            .iter()
            .map(|c| c.name.clone())
            .collect();
        let inst = &self.insts[i];
        let Some(env) = &inst.env else {
            return Ok(());
        };
        let msgs = env.receiver().take();
        let enabled = inst.enabled.clone();
        let name = inst.name.clone();
        let lenient = inst.clock.lenient;
        for m in &msgs {
            if m.instance != name {
                return self.fail(
                    call,
                    format!("logged under instance name {:?}, not {name:?}", m.instance),
                );
            }
            if !cat_ok(&m.format) {
                return self.fail(call, format!("logged with format {:?}", m.format));
            }
            match cats.iter().position(|c| *c == m.category) {
                None => {
                    return self.fail(
                        call,
                        format!("logged in undeclared category {:?}", m.category),
                    )
                }
                Some(k) if !enabled[k] => {
                    return self.fail(
                        call,
                        format!("logged in category {:?}, which is switched off", m.category),
                    )
                }
                _ => {}
            }
        }
        if got != Fmi2Status::OK && !lenient {
            let cat = match got {
                Fmi2Status::WARNING => "logStatusWarning",
                Fmi2Status::DISCARD => "logStatusDiscard",
                Fmi2Status::ERROR => "logStatusError",
                _ => "logStatusFatal",
            };
            let on = cats
                .iter()
                .position(|c| c == cat)
                .is_some_and(|k| enabled[k]);
            if on && !msgs.iter().any(|m| m.status == got) {
                return self.fail(call, format!("returned {} without logging why", got.name()));
            }
        }
        Ok(())
    }

    /// The text of the messages logged so far in this call (left for [`Self::check_log`]).
    fn peek_log(&self, slot: Option<usize>) -> String {
        slot.and_then(|i| self.insts[i].env.as_ref())
            .map(|e| {
                e.receiver()
                    .0
                    .lock()
                    .map(|v| {
                        v.iter()
                            .map(|m| m.text.clone())
                            .collect::<Vec<_>>()
                            .join("; ")
                    })
                    .unwrap_or_default()
            })
            .unwrap_or_default()
    }

    /// Clears the messages of `slot` before a call.
    fn clear_log(&mut self, slot: Option<usize>) {
        self.current = slot;
        if let Some(env) = slot.and_then(|i| self.insts[i].env.as_ref()) {
            env.receiver().take();
        }
    }

    fn clock(&self, slot: Option<usize>) -> Option<Clock> {
        slot.map(|i| self.insts[i].clock)
    }

    /// `want` for a call whose permission is `func`: Error when refused by state or no live
    /// instance, else `ok`; any status when the instance is lenient.
    fn want(&self, slot: Option<usize>, func: Func, ok: &[Fmi2Status]) -> Vec<Fmi2Status> {
        match self.clock(slot) {
            None => vec![Fmi2Status::ERROR],
            Some(c) if c.lenient => vec![],
            Some(c) if !allowed(func, c.st) => vec![Fmi2Status::ERROR],
            Some(_) => ok.to_vec(),
        }
    }

    fn apply(&mut self, op: &Op) -> R {
        match op {
            Op::Version => self.version(),
            Op::Instantiate {
                slot,
                name,
                kind,
                guid,
                resources,
                callbacks,
                logging_on,
            } => self.instantiate(
                (*slot % SLOTS) as usize,
                *name,
                *kind,
                *guid,
                *resources,
                *callbacks,
                *logging_on,
            ),
            Op::Free { c } => self.free(*c),
            Op::DebugLogging {
                c,
                on,
                categories,
                null_array,
            } => self.debug_logging(*c, *on, categories, *null_array),
            Op::Setup {
                c,
                tolerance,
                start,
                stop,
            } => self.setup(*c, *tolerance, *start, *stop),
            Op::Enter { c } => self.enter(*c),
            Op::Exit { c } => self.exit(*c),
            Op::Terminate { c } => self.terminate(*c),
            Op::Reset { c } => self.reset(*c),
            Op::Get { c, ty, vrs, null } => self.get(*c, *ty, vrs, *null).map(drop),
            Op::Set {
                c,
                ty,
                values,
                null,
            } => self.set(*c, *ty, values, *null),
            Op::GetState {
                c,
                slot,
                null_pointer,
            } => self.get_state(*c, (*slot % STATE_SLOTS) as usize, *null_pointer),
            Op::SetState { c, state } => self.set_state(*c, *state),
            Op::FreeState {
                c,
                slot,
                null_pointer,
            } => self.free_state(*c, (*slot % STATE_SLOTS) as usize, *null_pointer),
            Op::Serialize {
                c,
                state,
                size_error,
                null_pointer,
            } => self.serialize(*c, *state, *size_error, *null_pointer),
            Op::Deserialize { c, damage, slot } => {
                self.deserialize(*c, *damage, (*slot % STATE_SLOTS) as usize)
            }
            Op::Derivatives { c, which } => self.derivatives(*c, *which),
            Op::DoStep {
                c,
                at,
                h,
                no_set_prior,
            } => self.do_step(*c, *at, *h, *no_set_prior),
            Op::Cancel { c } => {
                let tg = self.resolve(*c);
                self.clear_log(tg.slot);
                // SAFETY: any handle value is checked by the FMU (documented); no pointers.
                let s = unsafe { (self.api().cancel_step)(tg.handle) };
                let want = self.want(tg.slot, Func::CancelStep, &[]);
                self.status("fmi2CancelStep", "fmi2CancelStep", s, &want)?;
                self.check_log(tg.slot, "fmi2CancelStep", s)
            }
            Op::Status {
                c,
                which,
                kind,
                null_out,
            } => self.status_query(*c, *which, *kind, *null_out),
            Op::Initialize { c, stop } => {
                self.setup(*c, None, 0.0, *stop)?;
                self.enter(*c)?;
                self.exit(*c)
            }
            Op::Threads { threads, ops } => self.threads(*threads, ops),
        }
    }

    fn version(&mut self) -> R {
        // SAFETY: no arguments; static strings.
        let (v, p) = unsafe {
            (
                (self.api().get_version)(),
                (self.api().get_types_platform)(),
            )
        };
        // SAFETY: NULL-checked; the FMU returns static NUL-terminated strings.
        let text = |p: *const c_char| (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) });
        if text(v).map(|s| s.to_bytes()) != Some(b"2.0") {
            return self.fail("fmi2GetVersion", "is not \"2.0\"");
        }
        if text(p).map(|s| s.to_bytes()) != Some(b"default") {
            return self.fail("fmi2GetTypesPlatform", "is not \"default\"");
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn instantiate(
        &mut self,
        slot: usize,
        name: Name,
        kind: i32,
        guid: Guid,
        resources: Resources,
        callbacks: Callbacks,
        logging_on: bool,
    ) -> R {
        if self.insts[slot].live {
            self.free(Comp::Slot(slot as u8))?;
        }
        let bytes = |s: &str| s.as_bytes().to_vec();
        let name_bytes: Option<Vec<u8>> = match name {
            Name::Plain => Some(bytes(&format!("fuzz{slot}"))),
            Name::Null => None,
            Name::Empty => Some(Vec::new()),
            Name::Percent => Some(bytes("in%s%n%%stance")),
            Name::NotUtf8 => Some(vec![b'x', 0xff, 0xfe]),
            Name::Long => Some(vec![b'n'; 64 * 1024]),
        };
        let right = self.t.md.guid.clone();
        let guid_bytes = match guid {
            Guid::Right => Some(bytes(&right)),
            Guid::Wrong => Some(bytes("{00000000-0000-0000-0000-000000000000}")),
            Guid::Null => None,
            Guid::Truncated => Some(bytes(&right[..right.len().saturating_sub(1)])),
        };
        let uri = self.t.resource_uri.clone();
        let res_bytes = match resources {
            Resources::Uri => Some(bytes(&uri)),
            Resources::UriSlash => Some(bytes(&format!("{uri}/"))),
            Resources::Localhost => Some(bytes(&uri.replacen("file://", "file://localhost", 1))),
            Resources::Null => None,
            Resources::Empty => Some(Vec::new()),
            Resources::Missing => Some(bytes("file:///nonexistent/trrex-fuzz/resources")),
            Resources::Http => Some(bytes("http://example.invalid/resources")),
            Resources::BadPercent => Some(bytes(&format!("{uri}%zz%"))),
            Resources::NotUtf8 => Some(vec![b'f', b'i', b'l', b'e', b':', 0xff]),
        };
        let c = |b: &Option<Vec<u8>>| b.as_ref().map(|b| CString::new(b.clone()).expect("no NUL"));
        let (name_c, guid_c, res_c) = (c(&name_bytes), c(&guid_bytes), c(&res_bytes));
        let ptr = |s: &Option<CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
        let env = match callbacks {
            Callbacks::Full | Callbacks::NoMemory => Some(LogEnv::new(Rec::default())),
            Callbacks::NoLogger | Callbacks::NullStruct => None,
        };
        let mut cb = match &env {
            Some(e) => e.callbacks(),
            None => trrex_fmi2::importer::callbacks(null_mut()),
        };
        match callbacks {
            Callbacks::NoMemory => {
                cb.allocate_memory = None;
                cb.free_memory = None;
            }
            Callbacks::NoLogger => cb.logger = None,
            _ => {}
        }
        let cb_ptr: *const fmi2CallbackFunctions = if callbacks == Callbacks::NullStruct {
            null()
        } else {
            &cb
        };
        // SAFETY: every pointer is NULL or valid for the call; the environment outlives the
        // instance (kept in its slot); the callbacks struct is a local the FMU must copy.
        let handle = unsafe {
            (self.api().instantiate)(
                ptr(&name_c),
                Fmi2Type(kind),
                ptr(&guid_c),
                ptr(&res_c),
                cb_ptr,
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        // Overwrite the struct: an FMU that kept the pointer would now call garbage.
        cb = trrex_fmi2::importer::callbacks(0xdead as *mut _);
        cb.logger = None;
        let _ = cb;
        let call = format!("fmi2Instantiate(name {name:?}, type {kind}, guid {guid:?}, resources {resources:?}, callbacks {callbacks:?})");
        let name_ok = matches!(name, Name::Plain | Name::Percent | Name::Long);
        let valid = name_ok && kind == 1 && guid == Guid::Right;
        let good_resources = matches!(
            resources,
            Resources::Uri | Resources::UriSlash | Resources::Localhost
        );
        let msgs = env
            .as_ref()
            .map(|e| e.receiver().take())
            .unwrap_or_default();
        self.stats.count(
            "fmi2Instantiate",
            if handle.is_null() {
                Fmi2Status::ERROR
            } else {
                Fmi2Status::OK
            },
        );
        self.trace.push(handle.is_null() as u64);
        if let Some(m) = msgs.iter().find(|m| !cat_ok(&m.format)) {
            return self.fail(&call, format!("logged with format {:?}", m.format));
        }
        if handle.is_null() {
            if valid && good_resources {
                return self.fail(&call, "returned NULL for valid arguments");
            }
            if env.is_some() && !msgs.iter().any(|m| m.status == Fmi2Status::ERROR) {
                return self.fail(&call, "returned NULL without logging why");
            }
            return Ok(());
        }
        if !valid {
            let inst = Inst {
                handle,
                live: true,
                ..Inst::empty()
            };
            self.insts[slot] = inst;
            return self.fail(&call, "accepted arguments the standard says it must refuse");
        }
        let n_cats = self.t.md.log_categories.len();
        let mut enabled = vec![true; n_cats];
        for (k, c) in self.t.md.log_categories.iter().enumerate() {
            if !c.name.starts_with("logStatus") {
                enabled[k] = logging_on;
            }
        }
        let id = self.next_id;
        self.next_id += 1;
        self.insts[slot] = Inst {
            handle,
            live: true,
            id,
            name: String::from_utf8_lossy(name_bytes.as_deref().unwrap_or_default()).into_owned(),
            env,
            clock: Clock::fresh(),
            enabled,
        };
        // Messages logged while instantiating (a bad resource location) are checked too.
        if let Some(m) = msgs.iter().find(|m| {
            !self
                .t
                .md
                .log_categories
                .iter()
                .any(|c| c.name == m.category)
        }) {
            return self.fail(
                &call,
                format!("logged in undeclared category {:?}", m.category),
            );
        }
        Ok(())
    }

    fn free(&mut self, c: Comp) -> R {
        let tg = self.resolve(c);
        // SAFETY: any handle value is checked by the FMU (documented: NULL, freed and
        // made-up handles are ignored); the log environment is still alive.
        unsafe { (self.api().free_instance)(tg.handle) };
        self.stats.count("fmi2FreeInstance", Fmi2Status::OK);
        if let Some(i) = tg.slot {
            let id = self.insts[i].id;
            for s in &mut self.states {
                if s.live && s.owner == id {
                    // Freed with its instance: its handle must be dead from now on.
                    s.live = false;
                }
            }
            let inst = &mut self.insts[i];
            inst.live = false;
            if let Some(env) = &inst.env {
                let msgs = env.receiver().take();
                if let Some(m) = msgs.iter().find(|m| !cat_ok(&m.format)) {
                    let f = m.format.clone();
                    return self.fail("fmi2FreeInstance", format!("logged with format {f:?}"));
                }
            }
        }
        Ok(())
    }

    fn debug_logging(&mut self, c: Comp, on: bool, cats: &[u8], null_array: bool) -> R {
        let tg = self.resolve(c);
        let declared: Vec<String> = self
            .t
            .md
            .log_categories
            .iter()
            .map(|c| c.name.clone())
            .collect();
        let names: Vec<CString> = cats
            .iter()
            .map(|&k| {
                let n = declared
                    .get(k as usize)
                    .cloned()
                    .unwrap_or_else(|| format!("noSuchCategory{k}"));
                CString::new(n).expect("no NUL")
            })
            .collect();
        let ptrs: Vec<*const c_char> = names.iter().map(|n| n.as_ptr()).collect();
        let arr = if null_array { null() } else { ptrs.as_ptr() };
        self.clear_log(tg.slot);
        // SAFETY: `arr` holds `ptrs.len()` strings or is NULL (refused when the count is not
        // zero, documented).
        let s = unsafe { (self.api().set_debug_logging)(tg.handle, on as i32, ptrs.len(), arr) };
        let known = cats.iter().all(|&k| (k as usize) < declared.len());
        let ok = if null_array && !cats.is_empty() || !known {
            Fmi2Status::ERROR
        } else {
            Fmi2Status::OK
        };
        let call = format!("fmi2SetDebugLogging(on {on}, categories {cats:?}, null {null_array})");
        let want = self.want(tg.slot, Func::SetDebugLogging, &[ok]);
        // The refusal is logged before the change: check with the old switches.
        self.status("fmi2SetDebugLogging", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if let (Some(i), Fmi2Status::OK) = (tg.slot, s) {
            let enabled = &mut self.insts[i].enabled;
            if cats.is_empty() {
                enabled.iter_mut().for_each(|e| *e = on);
            } else {
                for &k in cats {
                    enabled[k as usize] = on;
                }
            }
        }
        Ok(())
    }

    fn setup(&mut self, c: Comp, tol: Option<f64>, start: f64, stop: Option<f64>) -> R {
        let tg = self.resolve(c);
        self.clear_log(tg.slot);
        // SAFETY: plain values; the handle is checked by the FMU.
        let s = unsafe {
            (self.api().setup_experiment)(
                tg.handle,
                tol.is_some() as i32,
                tol.unwrap_or(0.0),
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        };
        let valid = start.is_finite() && stop.is_none_or(|t| !t.is_nan() && t >= start);
        let odd_tol = tol.is_some_and(|t| !(t.is_finite() && t > 0.0));
        let ok: &[Fmi2Status] = match (valid, odd_tol) {
            (false, _) => &[Fmi2Status::ERROR],
            (true, false) => &[Fmi2Status::OK],
            (true, true) => &[Fmi2Status::OK, Fmi2Status::ERROR],
        };
        let call = format!("fmi2SetupExperiment(tol {tol:?}, start {start}, stop {stop:?})");
        let want = self.want(tg.slot, Func::SetupExperiment, ok);
        self.status("fmi2SetupExperiment", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if let (Some(i), Fmi2Status::OK) = (tg.slot, s) {
            let clock = &mut self.insts[i].clock;
            if !clock.lenient {
                clock.now = Some(start);
                clock.stop = stop;
            }
        }
        Ok(())
    }

    /// A lifecycle call moving `from` → `to` on OK; `may_fail`: a model may refuse (Error,
    /// state unchanged, reason logged).
    fn transition(
        &mut self,
        c: Comp,
        func: Func,
        name: &'static str,
        f: Fmi2EnterInitializationMode,
        to: St,
        may_fail: bool,
    ) -> R {
        let tg = self.resolve(c);
        self.clear_log(tg.slot);
        // SAFETY: the handle is checked by the FMU.
        let s = unsafe { f(tg.handle) };
        let ok: &[Fmi2Status] = if may_fail {
            &[Fmi2Status::OK, Fmi2Status::ERROR]
        } else {
            &[Fmi2Status::OK]
        };
        let want = self.want(tg.slot, func, ok);
        self.status(name, name, s, &want)?;
        self.check_log(tg.slot, name, s)?;
        if let (Some(i), Fmi2Status::OK | Fmi2Status::WARNING) = (tg.slot, s) {
            let clock = &mut self.insts[i].clock;
            if clock.lenient {
                if func == Func::Reset {
                    *clock = Clock::fresh();
                }
            } else if func == Func::Reset {
                *clock = Clock::fresh();
            } else {
                clock.st = to;
            }
        }
        Ok(())
    }

    fn enter(&mut self, c: Comp) -> R {
        let f = self.api().enter_initialization_mode;
        self.transition(
            c,
            Func::EnterInit,
            "fmi2EnterInitializationMode",
            f,
            St::Init,
            true,
        )
    }

    fn exit(&mut self, c: Comp) -> R {
        let f = self.api().exit_initialization_mode;
        self.transition(
            c,
            Func::ExitInit,
            "fmi2ExitInitializationMode",
            f,
            St::StepComplete,
            true,
        )
    }

    fn terminate(&mut self, c: Comp) -> R {
        let f = self.api().terminate;
        self.transition(
            c,
            Func::Terminate,
            "fmi2Terminate",
            f,
            St::Terminated,
            false,
        )
    }

    fn reset(&mut self, c: Comp) -> R {
        let f = self.api().reset;
        self.transition(c, Func::Reset, "fmi2Reset", f, St::Instantiated, false)
    }

    /// The variables of access type `ty`.
    fn vars_of(&self, ty: Ty) -> Vec<&'a Variable> {
        self.t
            .md
            .variables
            .iter()
            .filter(|v| oracle::access_type(v) == ty)
            .collect()
    }

    /// (value reference, the variable if it is one of type `ty`).
    fn resolve_vr(&self, ty: Ty, vr: Vr) -> (u32, Option<&'a Variable>) {
        let all = &self.t.md.variables;
        match vr {
            Vr::OfType(i) => {
                let of = self.vars_of(ty);
                if of.is_empty() {
                    (u32::MAX - 7, None)
                } else {
                    let v = of[i as usize % of.len()];
                    (v.vr, Some(v))
                }
            }
            Vr::Any(i) if !all.is_empty() => {
                let v = &all[i as usize % all.len()];
                let same = self.vars_of(ty).into_iter().find(|w| w.vr == v.vr);
                (v.vr, same)
            }
            Vr::Any(_) => (u32::MAX - 7, None),
            Vr::Unknown(x) => {
                let hit = self.vars_of(ty).into_iter().find(|w| w.vr == x);
                (x, hit)
            }
        }
    }

    /// Reads values; returns the status and the values as bit patterns (strings: their bytes
    /// hashed) when OK.
    fn raw_get(
        &self,
        ty: Ty,
        h: fmi2Component,
        vrs: &[u32],
        nulls: NullArg,
    ) -> (Fmi2Status, Vec<u64>, bool) {
        let n = vrs.len();
        let vr_ptr = if nulls == NullArg::Vrs {
            null()
        } else {
            vrs.as_ptr()
        };
        let a = self.api();
        let mut good = true;
        // SAFETY: the arrays hold `n` elements (or are NULL with n > 0, refused by the FMU as
        // documented); the handle is checked by the FMU.
        unsafe {
            match ty {
                Ty::Real => {
                    let mut v = vec![f64::from_bits(0x7ff8_dead_beef_0001); n];
                    let p = if nulls == NullArg::Values {
                        null_mut()
                    } else {
                        v.as_mut_ptr()
                    };
                    let s = (a.get_real)(h, vr_ptr, n, p);
                    (s, v.iter().map(|x| x.to_bits()).collect(), good)
                }
                Ty::Integer => {
                    let mut v = vec![i32::MIN + 7; n];
                    let p = if nulls == NullArg::Values {
                        null_mut()
                    } else {
                        v.as_mut_ptr()
                    };
                    let s = (a.get_integer)(h, vr_ptr, n, p);
                    (s, v.iter().map(|&x| x as u32 as u64).collect(), good)
                }
                Ty::Boolean => {
                    let mut v = vec![-77; n];
                    let p = if nulls == NullArg::Values {
                        null_mut()
                    } else {
                        v.as_mut_ptr()
                    };
                    let s = (a.get_boolean)(h, vr_ptr, n, p);
                    if s == Fmi2Status::OK {
                        good = v.iter().all(|&b| b == FMI2_TRUE || b == FMI2_FALSE);
                    }
                    (s, v.iter().map(|&x| x as u32 as u64).collect(), good)
                }
                Ty::String => {
                    let mut v: Vec<fmi2String> = vec![null(); n];
                    let p = if nulls == NullArg::Values {
                        null_mut()
                    } else {
                        v.as_mut_ptr()
                    };
                    let s = (a.get_string)(h, vr_ptr, n, p);
                    let mut out = Vec::with_capacity(n);
                    if s == Fmi2Status::OK {
                        for &q in &v {
                            if q.is_null() {
                                good = false;
                                out.push(0);
                            } else {
                                let bytes = CStr::from_ptr(q).to_bytes();
                                out.push(fnv(bytes));
                            }
                        }
                    }
                    (s, out, good)
                }
            }
        }
    }

    /// Every Real, Integer and Boolean value of the instance, as bits (`None`: reading failed).
    fn fingerprint(&self, h: fmi2Component) -> Option<Vec<u64>> {
        let mut out = Vec::new();
        for ty in [Ty::Real, Ty::Integer, Ty::Boolean] {
            let vrs: Vec<u32> = self.vars_of(ty).iter().map(|v| v.vr).collect();
            let (s, vals, _) = self.raw_get(ty, h, &vrs, NullArg::None);
            if s != Fmi2Status::OK {
                return None;
            }
            out.extend(vals);
        }
        Some(out)
    }

    fn get(&mut self, c: Comp, ty: Ty, vrs: &[Vr], null: NullArg) -> R<Option<Vec<u64>>> {
        let tg = self.resolve(c);
        let resolved: Vec<(u32, Option<&Variable>)> =
            vrs.iter().map(|&v| self.resolve_vr(ty, v)).collect();
        let raw: Vec<u32> = resolved.iter().map(|r| r.0).collect();
        self.clear_log(tg.slot);
        let (s, vals, good) = self.raw_get(ty, tg.handle, &raw, null);
        let all_known = resolved.iter().all(|r| r.1.is_some());
        let nulls = null != NullArg::None && !raw.is_empty();
        let ok = if all_known && !nulls {
            Fmi2Status::OK
        } else {
            Fmi2Status::ERROR
        };
        let call = format!("fmi2Get{ty:?}(vrs {raw:?}, null {null:?})");
        let func = ty_name(ty, "fmi2Get");
        // A Real the model computed as NaN or ±∞ is refused (documented), with a reason.
        let refusable = ty == Ty::Real && ok == Fmi2Status::OK;
        let mut log = self.peek_log(tg.slot);
        if ok == Fmi2Status::OK && s == Fmi2Status::ERROR && log.is_empty() {
            // A refusal with logStatusError switched off says nothing: ask the FMU why.
            if let Some((again, why)) = self.why_refused(&call, tg.slot, ty, &raw)? {
                if again != s {
                    return self.fail(
                        &call,
                        format!(
                            "returned {} with logStatusError off, {} when asked again with it on",
                            s.name(),
                            again.name()
                        ),
                    );
                }
                log = why;
            }
        }
        let not_finite = refusable && s == Fmi2Status::ERROR && log.contains("not a finite number");
        // In initialization mode a value the model cannot compute yet (its parameters were
        // refused by fmi2ExitInitializationMode) may be refused, with a reason.
        let not_yet = self.clock(tg.slot).is_some_and(|c| c.st == St::Init)
            && ok == Fmi2Status::OK
            && s == Fmi2Status::ERROR
            && !log.is_empty();
        let want = if not_finite || not_yet {
            vec![Fmi2Status::ERROR]
        } else {
            self.want(tg.slot, Func::Get, &[ok])
        };
        self.status(func, &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if s != Fmi2Status::OK {
            return Ok(None);
        }
        self.trace.extend(&vals);
        let clock = self.clock(tg.slot);
        let trusted = clock.is_some_and(|c| !c.lenient && c.st != St::Error);
        if !good {
            return self.fail(&call, "returned a Boolean other than 0/1 or a NULL String");
        }
        if ty == Ty::Real && trusted {
            if let Some(k) = vals.iter().position(|b| !f64::from_bits(*b).is_finite()) {
                let name = resolved[k].1.map_or("?".into(), |v| v.name.clone());
                return self.fail(
                    &call,
                    format!(
                        "`{name}` = {} returned with fmi2OK",
                        f64::from_bits(vals[k])
                    ),
                );
            }
        }
        Ok(Some(vals))
    }

    /// For a read refused while the instance's `logStatusError` category is switched off: the
    /// same read made again with the category on (switched off again after), giving its status
    /// and the reason logged. `None` when there is nothing to ask (no live instance, no such
    /// category, or it is on). The FMU must answer the same with logging on and off, and a
    /// refusal must have a reason, so the oracle needs not take a silent refusal on trust.
    fn why_refused(
        &mut self,
        call: &str,
        slot: Option<usize>,
        ty: Ty,
        vrs: &[u32],
    ) -> R<Option<(Fmi2Status, String)>> {
        let Some(i) = slot else { return Ok(None) };
        let Some(k) = self
            .t
            .md
            .log_categories
            .iter()
            .position(|c| c.name == "logStatusError")
        else {
            return Ok(None);
        };
        if self.insts[i].enabled[k] || self.insts[i].env.is_none() {
            return Ok(None);
        }
        let h = self.insts[i].handle;
        let cat = c"logStatusError".as_ptr();
        let switch = |on: i32| {
            // SAFETY: a live handle and one NUL-terminated category name.
            unsafe { (self.api().set_debug_logging)(h, on, 1, &cat) }
        };
        let on = switch(FMI2_TRUE);
        let (again, _, _) = self.raw_get(ty, h, vrs, NullArg::None);
        let off = switch(FMI2_FALSE);
        let why = self.insts[i]
            .env
            .as_ref()
            .map(|env| env.receiver().take())
            .unwrap_or_default()
            .iter()
            .map(|m| m.text.clone())
            .collect::<Vec<_>>()
            .join("; ");
        if on != Fmi2Status::OK || off != Fmi2Status::OK {
            return self.fail(
                call,
                format!(
                    "asking why: fmi2SetDebugLogging(on/off, [logStatusError]) returned {} / {}",
                    on.name(),
                    off.name()
                ),
            );
        }
        Ok(Some((again, why)))
    }

    /// The value `val` stands for, for variable `v` (or a raw one when the vr is unknown).
    fn value(&self, ty: Ty, v: Option<&Variable>, val: Val) -> (Arg, Validity) {
        use Validity::*;
        let (min, max) = v.map_or((None, None), |v| (v.min, v.max));
        match ty {
            Ty::Real => {
                let start = match v.and_then(|v| v.start.as_ref()) {
                    Some(Value::Real(x)) => *x,
                    _ => 0.0,
                };
                let x = match val {
                    Val::Start => start,
                    Val::InRange(k) => {
                        let f = k as f64 / 1000.0;
                        match (min, max) {
                            (Some(a), Some(b)) => a + f * (b - a),
                            (Some(a), None) => a + f * (start - a).abs().max(1.0) * 2.0,
                            (None, Some(b)) => b - f * (b - start).abs().max(1.0) * 2.0,
                            (None, None) => start + (f - 0.5) * 2.0 * start.abs().max(1.0),
                        }
                    }
                    Val::BelowMin => min.map_or(-1e300, |m| m - 1e-6 * m.abs().max(1.0)),
                    Val::AboveMax => max.map_or(1e300, |m| m + 1e-6 * m.abs().max(1.0)),
                    Val::Nan => f64::NAN,
                    Val::Inf => f64::INFINITY,
                    Val::NegInf => f64::NEG_INFINITY,
                    Val::Huge(neg) => {
                        if neg {
                            -1e308
                        } else {
                            1e308
                        }
                    }
                    Val::Tiny => 5e-324,
                    Val::NegZero => -0.0,
                    Val::Int(i) => i as f64,
                    Val::Text(_) => start,
                };
                let inside = min.is_none_or(|m| x >= m) && max.is_none_or(|m| x <= m);
                let validity = if !x.is_finite() || !inside {
                    Invalid
                } else if val == Val::Start {
                    Valid
                } else {
                    ModelMayRefuse
                };
                (Arg::Real(x), validity)
            }
            Ty::Integer => {
                let start = match v.and_then(|v| v.start.as_ref()) {
                    Some(Value::Integer(x)) => *x,
                    _ => 0,
                };
                let lo = min.map_or(start as f64 - 10.0, |m| m);
                let hi = max.map_or(start as f64 + 10.0, |m| m);
                let x: i64 = match val {
                    Val::Start => start as i64,
                    Val::InRange(k) => (lo + (k as f64 / 1000.0) * (hi - lo)).round() as i64,
                    Val::BelowMin => min.map_or(i32::MIN as i64, |m| m as i64 - 1),
                    Val::AboveMax => max.map_or(i32::MAX as i64, |m| m as i64 + 1),
                    Val::Int(i) => i,
                    Val::Huge(true) | Val::NegInf => i32::MIN as i64,
                    Val::Huge(false) | Val::Inf => i32::MAX as i64,
                    _ => 0,
                };
                let x = x as i32;
                let inside = min.is_none_or(|m| x as f64 >= m) && max.is_none_or(|m| x as f64 <= m);
                let validity = match (inside, val == Val::Start) {
                    (false, _) => Invalid,
                    (true, true) => Valid,
                    (true, false) => ModelMayRefuse,
                };
                (Arg::Integer(x), validity)
            }
            Ty::Boolean => {
                let start = matches!(v.and_then(|v| v.start.as_ref()), Some(Value::Boolean(true)));
                let x: i32 = match val {
                    Val::Start => start as i32,
                    Val::InRange(k) => (k % 2) as i32,
                    Val::Int(i) => i as i32,
                    Val::Inf => 1,
                    _ => 0,
                };
                let validity = match (x == 0 || x == 1, val == Val::Start) {
                    (true, true) => Valid,
                    (true, false) => ModelMayRefuse,
                    (false, _) => Either,
                };
                (Arg::Boolean(x), validity)
            }
            Ty::String => {
                let start = match v.and_then(|v| v.start.as_ref()) {
                    Some(Value::String(s)) => s.clone(),
                    _ => String::new(),
                };
                let text = match val {
                    Val::Start => Some(start.into_bytes()),
                    Val::Text(Text::Empty) => Some(Vec::new()),
                    Val::Text(Text::Word) => Some(b"mission".to_vec()),
                    Val::Text(Text::Long) => Some(vec![b'w'; 100_000]),
                    Val::Text(Text::Percent) => Some(b"%s%n%%".to_vec()),
                    Val::Text(Text::NotUtf8) => Some(vec![0xff, 0xfe, b'a']),
                    Val::Text(Text::Null) => None,
                    _ => Some(b"x".to_vec()),
                };
                let validity = match &text {
                    None => Invalid,
                    Some(b) if std::str::from_utf8(b).is_err() => Invalid,
                    Some(_) if val == Val::Start => Valid,
                    Some(_) => ModelMayRefuse,
                };
                (Arg::String(text), validity)
            }
        }
    }

    fn set(&mut self, c: Comp, ty: Ty, values: &[(Vr, Val)], null: NullArg) -> R {
        let tg = self.resolve(c);
        let clock = self.clock(tg.slot);
        let st = clock.map(|c| c.st);
        let mut vrs = Vec::with_capacity(values.len());
        let mut args = Vec::with_capacity(values.len());
        let mut worst = Validity::Valid;
        let mut targets: Vec<(u32, Option<&Variable>)> = Vec::new();
        for &(vr, val) in values {
            let (raw, var) = self.resolve_vr(ty, vr);
            let (arg, mut validity) = self.value(ty, var, val);
            match (var, st) {
                (None, _) => validity = Validity::Invalid,
                (Some(v), Some(st)) if !oracle::settable(v, st) => validity = Validity::Invalid,
                _ => {}
            }
            worst = worst.max(validity);
            vrs.push(raw);
            args.push(arg);
            targets.push((raw, var));
        }
        if null != NullArg::None && !vrs.is_empty() {
            worst = Validity::Invalid;
        }
        // Values before, to check that a refused call wrote nothing.
        let readable = clock.is_some_and(|c| allowed(Func::Get, c.st) && !c.lenient);
        let get_ty_vrs: Vec<u32> = targets
            .iter()
            .filter(|t| t.1.is_some())
            .map(|t| t.0)
            .collect();
        let before = if readable && ty != Ty::String {
            Some(self.raw_get(ty, tg.handle, &get_ty_vrs, NullArg::None))
        } else {
            None
        };
        self.clear_log(tg.slot);
        let s = self.raw_set(ty, tg.handle, &vrs, &args, null);
        let ok: &[Fmi2Status] = match worst {
            Validity::Valid => &[Fmi2Status::OK],
            Validity::ModelMayRefuse | Validity::Either => &[Fmi2Status::OK, Fmi2Status::ERROR],
            Validity::Invalid => &[Fmi2Status::ERROR],
        };
        let call = format!("fmi2Set{ty:?}(vrs {vrs:?}, values {args:?}, null {null:?})");
        let func = ty_name(ty, "fmi2Set");
        let want = self.want(tg.slot, Func::Set, ok);
        self.status(func, &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if !readable {
            return Ok(());
        }
        if s == Fmi2Status::OK {
            // Read back: the last value written to each vr.
            for (k, (raw, var)) in targets.iter().enumerate() {
                if var.is_none() || targets[k + 1..].iter().any(|t| t.0 == *raw) {
                    continue;
                }
                let (gs, got, _) = self.raw_get(ty, tg.handle, &[*raw], NullArg::None);
                if gs != Fmi2Status::OK {
                    return self.fail(
                        &call,
                        format!("reading vr {raw} back returned {}", gs.name()),
                    );
                }
                if !args[k].same_as(got[0]) {
                    return self.fail(
                        &call,
                        format!(
                            "vr {raw} reads back as {:?} after setting {:?}",
                            got[0], args[k]
                        ),
                    );
                }
            }
        } else if let Some((bs, before, _)) = before {
            let (as_, after, _) = self.raw_get(ty, tg.handle, &get_ty_vrs, NullArg::None);
            if bs == Fmi2Status::OK && as_ == Fmi2Status::OK && before != after {
                return self.fail(&call, "was refused but changed values");
            }
        }
        Ok(())
    }

    fn raw_set(
        &self,
        ty: Ty,
        h: fmi2Component,
        vrs: &[u32],
        args: &[Arg],
        nulls: NullArg,
    ) -> Fmi2Status {
        let n = vrs.len();
        let vr_ptr = if nulls == NullArg::Vrs {
            null()
        } else {
            vrs.as_ptr()
        };
        let a = self.api();
        // SAFETY: the arrays hold `n` elements (or are NULL with n > 0, refused as documented);
        // strings are NUL-terminated and live during the call.
        unsafe {
            match ty {
                Ty::Real => {
                    let v: Vec<f64> = args.iter().map(Arg::real).collect();
                    let p = if nulls == NullArg::Values {
                        null()
                    } else {
                        v.as_ptr()
                    };
                    (a.set_real)(h, vr_ptr, n, p)
                }
                Ty::Integer | Ty::Boolean => {
                    let v: Vec<i32> = args.iter().map(Arg::int).collect();
                    let p = if nulls == NullArg::Values {
                        null()
                    } else {
                        v.as_ptr()
                    };
                    if ty == Ty::Integer {
                        (a.set_integer)(h, vr_ptr, n, p)
                    } else {
                        (a.set_boolean)(h, vr_ptr, n, p)
                    }
                }
                Ty::String => {
                    let owned: Vec<Option<CString>> = args
                        .iter()
                        .map(|a| match a {
                            Arg::String(Some(b)) => Some(CString::new(b.clone()).expect("no NUL")),
                            _ => None,
                        })
                        .collect();
                    let v: Vec<fmi2String> = owned
                        .iter()
                        .map(|o| o.as_ref().map_or(null(), |c| c.as_ptr()))
                        .collect();
                    let p = if nulls == NullArg::Values {
                        null()
                    } else {
                        v.as_ptr()
                    };
                    (a.set_string)(h, vr_ptr, n, p)
                }
            }
        }
    }

    /// The state slot's handle for a call by instance `id`: `Err(())` when it belongs to a
    /// live other instance (the call is skipped: states are not shared between instances).
    fn state_for(&self, id: Option<u64>, k: usize) -> Result<&Saved, ()> {
        let s = &self.states[k];
        match id {
            Some(id) if s.live && s.owner != id => Err(()),
            _ => Ok(s),
        }
    }

    fn snapshot(&self, slot: usize) -> (Clock, Option<Vec<u64>>) {
        let inst = &self.insts[slot];
        let values = (allowed(Func::Get, inst.clock.st) && !inst.clock.lenient)
            .then(|| self.fingerprint(inst.handle))
            .flatten();
        (inst.clock, values)
    }

    fn get_state(&mut self, c: Comp, k: usize, null_pointer: bool) -> R {
        let tg = self.resolve(c);
        let id = tg.slot.map(|i| self.insts[i].id);
        let Ok(saved) = self.state_for(id, k) else {
            self.stats.skipped_foreign += 1;
            return Ok(());
        };
        let (live, mut handle) = (saved.live, saved.handle);
        let reuse_dead = !live && !handle.is_null();
        let slot_ptr: *mut fmi2FMUstate = if null_pointer {
            null_mut()
        } else {
            &mut handle
        };
        self.clear_log(tg.slot);
        // SAFETY: `slot_ptr` is NULL or points at a local; handles are checked by the FMU.
        let s = unsafe { (self.api().get_fmu_state)(tg.handle, slot_ptr) };
        let ok = if null_pointer || reuse_dead {
            Fmi2Status::ERROR
        } else {
            Fmi2Status::OK
        };
        let call = format!("fmi2GetFMUstate(state slot {k}, reuse {live}, stale {reuse_dead}, null {null_pointer})");
        let want = self.want(tg.slot, Func::FmuState, &[ok]);
        self.status("fmi2GetFMUstate", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if let (Some(i), Fmi2Status::OK, false) = (tg.slot, s, null_pointer) {
            if handle.is_null() {
                return self.fail(&call, "returned fmi2OK and a NULL state");
            }
            if live && handle != self.states[k].handle {
                return self.fail(&call, "did not reuse the non-NULL state it was given");
            }
            let snap = self.snapshot(i);
            let trusted = !snap.0.lenient;
            self.states[k] = Saved {
                handle,
                live: true,
                owner: self.insts[i].id,
                snapshot: trusted.then_some(snap),
            };
        }
        Ok(())
    }

    fn state_handle(&self, r: StateRef) -> (fmi2FMUstate, Option<usize>) {
        match r {
            StateRef::Slot(k) => {
                let k = (k % STATE_SLOTS) as usize;
                (self.states[k].handle, Some(k))
            }
            StateRef::Null => (null_mut(), None),
            StateRef::Garbage(x) => (x as usize as fmi2FMUstate, None),
        }
    }

    fn set_state(&mut self, c: Comp, r: StateRef) -> R {
        let tg = self.resolve(c);
        let id = tg.slot.map(|i| self.insts[i].id);
        let (h, k) = self.state_handle(r);
        if let Some(k) = k {
            if self.state_for(id, k).is_err() {
                self.stats.skipped_foreign += 1;
                return Ok(());
            }
        }
        let live = k.is_some_and(|k| self.states[k].live);
        self.clear_log(tg.slot);
        // SAFETY: handles are checked by the FMU.
        let s = unsafe { (self.api().set_fmu_state)(tg.handle, h) };
        let ok = if live {
            Fmi2Status::OK
        } else {
            Fmi2Status::ERROR
        };
        let orphan = k.is_some_and(|k| !self.states[k].live && !self.states[k].handle.is_null());
        let call = format!("fmi2SetFMUstate({r:?}, live {live}, freed or orphaned {orphan})");
        let want = self.want(tg.slot, Func::FmuState, &[ok]);
        if orphan && s == Fmi2Status::OK && tg.slot.is_some() {
            return self.fail(
                &call,
                "accepted an FMU state that was freed, or whose instance was freed \
                 (fmi2FreeInstance must free its states)",
            );
        }
        self.status("fmi2SetFMUstate", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        let (Some(i), Fmi2Status::OK, Some(k)) = (tg.slot, s, k) else {
            return Ok(());
        };
        match self.states[k].snapshot.clone() {
            Some((clock, values)) => {
                self.insts[i].clock = clock;
                if let Some(before) = values {
                    let after = self.fingerprint(self.insts[i].handle);
                    if after.as_ref() != Some(&before) {
                        return self.fail(&call, "values after restoring differ from those saved");
                    }
                }
            }
            None => self.insts[i].clock.lenient = true,
        }
        Ok(())
    }

    fn free_state(&mut self, c: Comp, k: usize, null_pointer: bool) -> R {
        let tg = self.resolve(c);
        let id = tg.slot.map(|i| self.insts[i].id);
        let Ok(saved) = self.state_for(id, k) else {
            self.stats.skipped_foreign += 1;
            return Ok(());
        };
        let (live, mut handle) = (saved.live, saved.handle);
        let ptr: *mut fmi2FMUstate = if null_pointer {
            null_mut()
        } else {
            &mut handle
        };
        self.clear_log(tg.slot);
        // SAFETY: NULL or a local; handles are checked by the FMU.
        let s = unsafe { (self.api().free_fmu_state)(tg.handle, ptr) };
        let ok = if null_pointer || live || handle.is_null() {
            Fmi2Status::OK
        } else {
            Fmi2Status::ERROR
        };
        let call = format!("fmi2FreeFMUstate(state slot {k}, live {live}, null {null_pointer})");
        let want = self.want(tg.slot, Func::FmuState, &[ok]);
        self.status("fmi2FreeFMUstate", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if s == Fmi2Status::OK && !null_pointer && tg.slot.is_some() {
            if !handle.is_null() {
                return self.fail(&call, "returned fmi2OK without setting *FMUstate to NULL");
            }
            if live {
                self.states[k].live = false;
            }
            self.states[k].handle = null_mut();
        }
        Ok(())
    }

    fn serialize(&mut self, c: Comp, r: StateRef, size_error: i8, null_pointer: bool) -> R {
        let tg = self.resolve(c);
        let id = tg.slot.map(|i| self.insts[i].id);
        let (h, k) = self.state_handle(r);
        if let Some(k) = k {
            if self.state_for(id, k).is_err() {
                self.stats.skipped_foreign += 1;
                return Ok(());
            }
        }
        let live = k.is_some_and(|k| self.states[k].live);
        let mut size = 0usize;
        let size_ptr: *mut usize = if null_pointer { null_mut() } else { &mut size };
        self.clear_log(tg.slot);
        // SAFETY: `size_ptr` is NULL or a local; handles are checked by the FMU.
        let s = unsafe { (self.api().serialized_fmu_state_size)(tg.handle, h, size_ptr) };
        let ok = if live && !null_pointer {
            Fmi2Status::OK
        } else {
            Fmi2Status::ERROR
        };
        let call = format!("fmi2SerializedFMUstateSize({r:?}, live {live}, null {null_pointer})");
        let want = self.want(tg.slot, Func::FmuState, &[ok]);
        self.status("fmi2SerializedFMUstateSize", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if s != Fmi2Status::OK || null_pointer {
            return Ok(());
        }
        if size == 0 || size > 256 << 20 {
            return self.fail(&call, format!("gave a size of {size} bytes"));
        }
        let len = (size as i64 + size_error as i64).max(0) as usize;
        let mut buf = vec![0u8; len];
        self.clear_log(tg.slot);
        // SAFETY: `buf` holds `len` bytes.
        let s = unsafe {
            (self.api().serialize_fmu_state)(tg.handle, h, buf.as_mut_ptr() as *mut fmi2Byte, len)
        };
        let ok = if len == size {
            Fmi2Status::OK
        } else {
            Fmi2Status::ERROR
        };
        let call = format!("fmi2SerializeFMUstate({r:?}, buffer {len} of {size} bytes)");
        let want = self.want(tg.slot, Func::FmuState, &[ok]);
        self.status("fmi2SerializeFMUstate", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if s == Fmi2Status::OK {
            let snap = k.and_then(|k| self.states[k].snapshot.clone());
            self.serial = Some((buf, snap));
        }
        Ok(())
    }

    fn deserialize(&mut self, c: Comp, damage: Damage, k: usize) -> R {
        let tg = self.resolve(c);
        let id = tg.slot.map(|i| self.insts[i].id);
        let Ok(saved) = self.state_for(id, k) else {
            self.stats.skipped_foreign += 1;
            return Ok(());
        };
        let (live, mut handle) = (saved.live, saved.handle);
        let reuse_dead = !live && !handle.is_null();
        let (mut bytes, snap) = self.serial.clone().unwrap_or((Vec::new(), None));
        let original = !bytes.is_empty();
        let damaged = match damage {
            Damage::None => false,
            Damage::Truncate(f) => {
                let n = bytes.len() * f as usize / 1000;
                bytes.truncate(n);
                true
            }
            Damage::Flip(at, mask) if !bytes.is_empty() => {
                let i = at as usize % bytes.len();
                bytes[i] ^= mask;
                true
            }
            Damage::Flip(..) => false,
            Damage::Extend(n) => {
                bytes.extend(std::iter::repeat_n(0xa5, n as usize));
                true
            }
            Damage::Float(at, x) if bytes.len() >= 8 => {
                let i = at as usize % (bytes.len() - 7);
                bytes[i..i + 8].copy_from_slice(&x.to_le_bytes());
                true
            }
            Damage::Float(..) => false,
        };
        self.clear_log(tg.slot);
        // SAFETY: `bytes` holds its length; `handle` is a local; handles are checked.
        let s = unsafe {
            (self.api().de_serialize_fmu_state)(
                tg.handle,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut handle,
            )
        };
        let ok: &[Fmi2Status] = if reuse_dead || !original {
            &[Fmi2Status::ERROR]
        } else if damaged {
            &[Fmi2Status::OK, Fmi2Status::ERROR]
        } else {
            &[Fmi2Status::OK]
        };
        let call = format!(
            "fmi2DeSerializeFMUstate({} bytes, damage {damage:?}, into slot {k})",
            bytes.len()
        );
        let want = self.want(tg.slot, Func::FmuState, ok);
        self.status("fmi2DeSerializeFMUstate", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        if let (Some(i), Fmi2Status::OK) = (tg.slot, s) {
            if handle.is_null() {
                return self.fail(&call, "returned fmi2OK and a NULL state");
            }
            self.states[k] = Saved {
                handle,
                live: true,
                owner: self.insts[i].id,
                snapshot: if damaged { None } else { snap },
            };
        }
        Ok(())
    }

    fn derivatives(&mut self, c: Comp, which: u8) -> R {
        let tg = self.resolve(c);
        let a = self.api();
        let vr = self.vars_of(Ty::Real).first().map_or(0, |v| v.vr);
        let (vrs, order, dv) = ([vr], [1 as fmi2Integer], [1.0f64]);
        let mut out = [0.0f64];
        self.clear_log(tg.slot);
        let cs = &self.t.md.co_simulation;
        // SAFETY: one-element arrays; the handle is checked by the FMU.
        let (s, name, func, provided) = unsafe {
            match which % 3 {
                0 => (
                    (a.get_directional_derivative)(
                        tg.handle,
                        vrs.as_ptr(),
                        1,
                        vrs.as_ptr(),
                        1,
                        dv.as_ptr(),
                        out.as_mut_ptr(),
                    ),
                    "fmi2GetDirectionalDerivative",
                    Func::DirectionalDerivative,
                    cs.provides_directional_derivative,
                ),
                1 => (
                    (a.set_real_input_derivatives)(
                        tg.handle,
                        vrs.as_ptr(),
                        1,
                        order.as_ptr(),
                        dv.as_ptr(),
                    ),
                    "fmi2SetRealInputDerivatives",
                    Func::SetInputDerivatives,
                    cs.can_interpolate_inputs,
                ),
                _ => (
                    (a.get_real_output_derivatives)(
                        tg.handle,
                        vrs.as_ptr(),
                        1,
                        order.as_ptr(),
                        out.as_mut_ptr(),
                    ),
                    "fmi2GetRealOutputDerivatives",
                    Func::GetOutputDerivatives,
                    cs.max_output_derivative_order > 0,
                ),
            }
        };
        // Not provided (the capability flag says so): refused even where allowed.
        let ok: &[Fmi2Status] = if provided {
            &[Fmi2Status::OK, Fmi2Status::ERROR]
        } else {
            &[Fmi2Status::ERROR]
        };
        let want = self.want(tg.slot, func, ok);
        self.status(name, name, s, &want)?;
        self.check_log(tg.slot, name, s)
    }

    fn do_step(&mut self, c: Comp, at: At, step: Step, no_set_prior: bool) -> R {
        let tg = self.resolve(c);
        let clock = self.clock(tg.slot);
        let now = clock.and_then(|c| c.now).unwrap_or(0.0);
        let stop = clock.and_then(|c| c.stop);
        let scale = |t: f64| oracle::TIME_TOLERANCE * t.abs().max(1.0);
        let t = match at {
            At::Now => now,
            At::Tol(k) => now + k as f64 * scale(now),
            At::Offset(d) => now + d,
            At::Raw(x) => x,
        };
        let h = match (step, stop) {
            (Step::Raw(x), _) => x,
            (Step::ToStop, Some(stop)) => stop - now,
            (Step::PastStop(k), Some(stop)) => stop - now + k as f64 * scale(stop),
            (_, None) => 1e-3,
        };
        let h_ok = h > 0.0 && h.is_finite();
        let at_ok = if clock.is_some_and(|c| c.now.is_some()) {
            oracle::same_time(t, now)
        } else {
            Some(false)
        };
        let stop_ok = oracle::within_stop(t + h, stop);
        // A step must end after the current time (a point just before it plus a tiny h).
        let ends_later = !matches!(
            (t + h).partial_cmp(&now),
            Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
        );
        let verdict = match (h_ok && ends_later, at_ok, stop_ok) {
            (false, ..) | (_, Some(false), _) | (.., Some(false)) => Some(false),
            (true, Some(true), Some(true)) => Some(true),
            _ => None,
        };
        let stepping = clock.is_some_and(|c| c.st == St::StepComplete && !c.lenient);
        if stepping && verdict != Some(false) && self.sim_time + h > self.t.max_sim_time {
            self.stats.skipped_steps += 1;
            self.trace.push(u64::MAX);
            return Ok(());
        }
        self.clear_log(tg.slot);
        // SAFETY: plain values; the handle is checked by the FMU.
        let s = unsafe { (self.api().do_step)(tg.handle, t, h, no_set_prior as i32) };
        let ok: &[Fmi2Status] = match verdict {
            Some(false) => &[Fmi2Status::ERROR],
            None => &[Fmi2Status::OK, Fmi2Status::ERROR],
            Some(true) => &[
                Fmi2Status::OK,
                Fmi2Status::WARNING,
                Fmi2Status::DISCARD,
                Fmi2Status::ERROR,
            ],
        };
        let call = format!("fmi2DoStep(t {t:e}, h {h:e}; now {now:e}, stop {stop:?})");
        let want = self.want(tg.slot, Func::DoStep, ok);
        self.status("fmi2DoStep", &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        let Some(i) = tg.slot else {
            return Ok(());
        };
        if self.insts[i].clock.lenient {
            return Ok(());
        }
        let accepted = verdict == Some(true) || (verdict.is_none() && s == Fmi2Status::OK);
        if !accepted || !stepping {
            return Ok(());
        }
        match s {
            Fmi2Status::OK | Fmi2Status::WARNING => {
                self.sim_time += h;
                self.insts[i].clock.now = Some(t + h);
                // Outputs are finite after a completed step.
                let vrs: Vec<Vr> = (0..self.vars_of(Ty::Real).len() as u16)
                    .map(Vr::OfType)
                    .collect();
                self.get(Comp::Slot(i as u8), Ty::Real, &vrs, NullArg::None)
                    .map_err(|mut v| {
                        v.what = format!("after a completed step: {}", v.what);
                        v
                    })?;
            }
            Fmi2Status::DISCARD => {
                self.insts[i].clock.st = St::StepFailed;
                self.insts[i].clock.now = None;
                // What FMPy asks after a discard.
                self.discard_details(i, now, t + h)?;
            }
            _ => self.insts[i].clock.st = St::Error,
        }
        Ok(())
    }

    fn discard_details(&mut self, i: usize, from: f64, to: f64) -> R {
        let h = self.insts[i].handle;
        let (mut last, mut term) = (f64::NAN, -1);
        self.clear_log(Some(i));
        // SAFETY: out-pointers to locals; a live handle.
        let (sl, st) = unsafe {
            (
                (self.api().get_real_status)(h, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut last),
                (self.api().get_boolean_status)(h, Fmi2StatusKind::TERMINATED, &mut term),
            )
        };
        let call = "fmi2GetRealStatus/fmi2GetBooleanStatus after a discard";
        self.status("fmi2GetRealStatus", call, sl, &[Fmi2Status::OK])?;
        self.status("fmi2GetBooleanStatus", call, st, &[Fmi2Status::OK])?;
        self.check_log(Some(i), call, Fmi2Status::OK)?;
        if !(last.is_finite()
            && last >= from - 1e-9 * from.abs().max(1.0)
            && last <= to + 1e-9 * to.abs().max(1.0))
        {
            return self.fail(
                call,
                format!("fmi2LastSuccessfulTime {last} is outside the step [{from}, {to}]"),
            );
        }
        if term != FMI2_TRUE && term != FMI2_FALSE {
            return self.fail(call, format!("fmi2Terminated is {term}"));
        }
        self.insts[i].clock.terminated = Some(term == FMI2_TRUE);
        Ok(())
    }

    fn status_query(&mut self, c: Comp, which: StatusFn, kind: i32, null_out: bool) -> R {
        let tg = self.resolve(c);
        let a = self.api();
        let k = Fmi2StatusKind(kind);
        let (mut sv, mut rv, mut iv, mut bv, mut strv) =
            (Fmi2Status(-9), f64::NAN, -9, -9, 0x1 as fmi2String);
        self.clear_log(tg.slot);
        // SAFETY: out-pointers to locals or NULL (refused, documented); checked handles.
        let s = unsafe {
            match (which, null_out) {
                (StatusFn::Status, false) => (a.get_status)(tg.handle, k, &mut sv),
                (StatusFn::Status, true) => (a.get_status)(tg.handle, k, null_mut()),
                (StatusFn::Real, false) => (a.get_real_status)(tg.handle, k, &mut rv),
                (StatusFn::Real, true) => (a.get_real_status)(tg.handle, k, null_mut()),
                (StatusFn::Integer, false) => (a.get_integer_status)(tg.handle, k, &mut iv),
                (StatusFn::Integer, true) => (a.get_integer_status)(tg.handle, k, null_mut()),
                (StatusFn::Boolean, false) => (a.get_boolean_status)(tg.handle, k, &mut bv),
                (StatusFn::Boolean, true) => (a.get_boolean_status)(tg.handle, k, null_mut()),
                (StatusFn::String, false) => (a.get_string_status)(tg.handle, k, &mut strv),
                (StatusFn::String, true) => (a.get_string_status)(tg.handle, k, null_mut()),
            }
        };
        let answerable = matches!(
            (which, k),
            (StatusFn::Real, Fmi2StatusKind::LAST_SUCCESSFUL_TIME)
                | (StatusFn::Boolean, Fmi2StatusKind::TERMINATED)
        );
        let ok: &[Fmi2Status] = if null_out {
            &[Fmi2Status::ERROR]
        } else if answerable {
            &[Fmi2Status::OK]
        } else if (0..=3).contains(&kind) {
            &[Fmi2Status::DISCARD]
        } else {
            &[Fmi2Status::DISCARD, Fmi2Status::ERROR]
        };
        let call = format!("fmi2Get{which:?}Status(kind {kind}, null {null_out})");
        let name = match which {
            StatusFn::Status => "fmi2GetStatus",
            StatusFn::Real => "fmi2GetRealStatus",
            StatusFn::Integer => "fmi2GetIntegerStatus",
            StatusFn::Boolean => "fmi2GetBooleanStatus",
            StatusFn::String => "fmi2GetStringStatus",
        };
        let want = self.want(tg.slot, Func::Status, ok);
        self.status(name, &call, s, &want)?;
        self.check_log(tg.slot, &call, s)?;
        let Some(clock) = self.clock(tg.slot) else {
            return Ok(());
        };
        if s != Fmi2Status::OK || clock.lenient {
            return Ok(());
        }
        match which {
            StatusFn::Real => {
                self.trace.push(rv.to_bits());
                if !rv.is_finite() {
                    return self.fail(&call, format!("fmi2LastSuccessfulTime is {rv}"));
                }
                if let (St::StepComplete, Some(now)) = (clock.st, clock.now) {
                    if rv != now {
                        return self.fail(
                            &call,
                            format!("fmi2LastSuccessfulTime {rv} is not the current time {now}"),
                        );
                    }
                }
            }
            StatusFn::Boolean => {
                self.trace.push(bv as u64);
                if bv != FMI2_TRUE && bv != FMI2_FALSE {
                    return self.fail(&call, format!("fmi2Terminated is {bv}"));
                }
                if let Some(t) = clock.terminated {
                    if (bv == FMI2_TRUE) != t {
                        return self.fail(&call, format!("fmi2Terminated is {bv}, expected {t}"));
                    }
                }
            }
            _ => {}
        }
        let _ = (sv, iv, strv);
        Ok(())
    }

    fn threads(&mut self, n: u8, ops: &[Op]) -> R {
        let n = n.clamp(2, 4) as usize;
        let solo = run(self.t, ops).map_err(|v| Violation {
            op: self.op,
            call: "Threads (the sub-sequence alone)".into(),
            what: v.to_string(),
        })?;
        let t = self.t;
        let results: Vec<Result<(Vec<u64>, Stats), Violation>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..n).map(|_| s.spawn(|| run(t, ops))).collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(Violation {
                            op: 0,
                            call: "thread".into(),
                            what: "the harness panicked".into(),
                        })
                    })
                })
                .collect()
        });
        self.stats.merge(&solo.1);
        for (k, r) in results.into_iter().enumerate() {
            let (trace, stats) = r.map_err(|v| Violation {
                op: self.op,
                call: format!("Threads (thread {k} of {n})"),
                what: v.to_string(),
            })?;
            self.stats.merge(&stats);
            if trace != solo.0 {
                let at = trace.iter().zip(&solo.0).position(|(a, b)| a != b);
                return self.fail(
                    &format!("Threads ({n} at once)"),
                    format!(
                        "thread {k} saw other statuses or values than the same calls made alone \
                         (first difference at trace entry {at:?}): instances are not independent"
                    ),
                );
            }
        }
        self.trace.extend(solo.0);
        Ok(())
    }

    /// Frees every state with its instance, then every instance (each must accept it).
    fn cleanup(&mut self) -> R {
        self.op = usize::MAX;
        for k in 0..self.states.len() {
            let owner = self.states[k].owner;
            if !self.states[k].live {
                continue;
            }
            if let Some(i) = self.insts.iter().position(|x| x.live && x.id == owner) {
                self.free_state(Comp::Slot(i as u8), k, false)?;
            }
        }
        for i in 0..self.insts.len() {
            if self.insts[i].live {
                self.free(Comp::Slot(i as u8))?;
            }
        }
        Ok(())
    }
}

/// How acceptable a value is for its variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Validity {
    /// Must be accepted.
    Valid,
    /// Within every declared rule; the model may still refuse it (with a reason).
    ModelMayRefuse,
    /// Outside the standard's values but harmless (a Boolean of 2): either answer.
    Either,
    /// Must be refused.
    Invalid,
}

/// A value ready to pass.
#[derive(Clone, Debug)]
enum Arg {
    Real(f64),
    Integer(i32),
    Boolean(i32),
    String(Option<Vec<u8>>),
}

impl Arg {
    fn real(&self) -> f64 {
        match self {
            Arg::Real(x) => *x,
            _ => 0.0,
        }
    }

    fn int(&self) -> i32 {
        match self {
            Arg::Integer(x) | Arg::Boolean(x) => *x,
            _ => 0,
        }
    }

    /// Whether the value read back (as [`Exec::raw_get`] encodes it) is this one.
    fn same_as(&self, got: u64) -> bool {
        match self {
            Arg::Real(x) => x.to_bits() == got,
            Arg::Integer(x) => *x as u32 as u64 == got,
            Arg::Boolean(x) => (*x != 0) == (got as u32 as i32 != 0),
            Arg::String(Some(b)) => fnv(b) == got,
            Arg::String(None) => false,
        }
    }
}

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn ty_name(ty: Ty, prefix: &str) -> &'static str {
    match (prefix, ty) {
        ("fmi2Get", Ty::Real) => "fmi2GetReal",
        ("fmi2Get", Ty::Integer) => "fmi2GetInteger",
        ("fmi2Get", Ty::Boolean) => "fmi2GetBoolean",
        ("fmi2Get", Ty::String) => "fmi2GetString",
        (_, Ty::Real) => "fmi2SetReal",
        (_, Ty::Integer) => "fmi2SetInteger",
        (_, Ty::Boolean) => "fmi2SetBoolean",
        (_, Ty::String) => "fmi2SetString",
    }
}
