//! The `sim` object scripts see, and the functions registered on it.
//!
//! A script gets one [`SimHandle`] per callback. It points at the [`SimAccess`] of the running
//! master only while the callback runs ([`Binding`]); used at any other time (a handle kept in
//! `this`, say) it fails with a clear error instead of touching freed memory.
//!
//! Variable names are resolved once into handles. A name written as a literal in the script
//! (`sim.get("theta")`) reaches `get` as the same shared string at every call, so its handle is
//! found by the string's identity in a small table ([`Recent`]): a few pointer comparisons,
//! no hashing of the name, no map lookup. Names built at run time (`leg[${j}].cmd`)
//! are new strings each time and go through the name map, hashed with FNV-1a ([`NameHasher`]):
//! names are a few bytes, so SipHash's setup (and its resistance to crafted keys, pointless for
//! names from one's own script) would cost several times the lookup itself.

use std::cell::{RefCell, RefMut};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::rc::Rc;

use rhai::{Dynamic, Engine, EvalAltResult, ImmutableString, Position};

use super::diagnostics::close_matches;
use super::helpers::{self, MissionState};
use crate::error::MasterError;
use crate::master::{SimAccess, VarRef, VarType};

/// Result type of the registered functions.
type Rr<T> = Result<T, Box<EvalAltResult>>;

/// A runtime error raised from Rust; rhai fills in the script position of the call.
fn fail<T>(msg: impl Into<String>) -> Rr<T> {
    Err(EvalAltResult::ErrorRuntime(msg.into().into(), Position::NONE).into())
}

/// FNV-1a, 64 bit: a fast hash for short keys (variable names).
#[derive(Clone, Copy)]
pub struct NameHasher(u64);

impl Default for NameHasher {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Hasher for NameHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// Entries of [`Recent`].
const RECENT: usize = 32;

/// Handles by name-string identity: the last [`RECENT`] name strings seen, searched by address
/// (a few pointer comparisons), replaced in turn. Up to [`RECENT`] literal names in a script
/// are all found here after their first use, wherever the strings happen to be allocated. An
/// entry keeps its string alive, so an address in the table is never reused by another string
/// while it is there: equal identity means the same immutable text.
#[derive(Default)]
struct Recent {
    entries: [Option<(ImmutableString, VarRef)>; RECENT],
    /// The entry the next new name replaces.
    next: usize,
}

impl Recent {
    fn get(&self, name: &ImmutableString) -> Option<VarRef> {
        self.entries.iter().find_map(|e| match e {
            Some((known, v)) if known.ptr_eq(name) => Some(*v),
            _ => None,
        })
    }

    fn put(&mut self, name: &ImmutableString, v: VarRef) {
        self.entries[self.next] = Some((name.clone(), v));
        self.next = (self.next + 1) % RECENT;
    }
}

/// Raw pointer to the master's `SimAccess`, valid only while a [`Binding`] lives.
struct SimPtr(*mut (dyn SimAccess + 'static));

/// Everything the script-side functions share with the [`super::Mission`].
pub struct Ctx {
    sim: Option<SimPtr>,
    pub(super) vars: HashMap<String, VarRef, BuildHasherDefault<NameHasher>>,
    /// Handles of the name strings seen last, by string identity.
    recent: Recent,
    /// Lookups in `vars` so far (the slow path: a name not seen as this very string).
    pub(super) name_lookups: u64,
    /// Variable names offered as close matches when a name does not resolve.
    pub known_names: Vec<String>,
    /// Communication time of the current callback, s.
    pub time: f64,
    /// Communication step size, s.
    pub dt: f64,
    /// Stop time of the run, s.
    pub stop_time: f64,
    /// Edges, timers, mode.
    pub state: MissionState,
    /// Set by `sim.stop(reason)`.
    pub stop: Option<String>,
}

impl Ctx {
    pub(super) fn sim(&mut self) -> Rr<&mut dyn SimAccess> {
        match &self.sim {
            // SAFETY: see `SimPtr`; `Binding` clears the pointer before the borrow ends.
            Some(p) => Ok(unsafe { &mut *p.0 }),
            None => fail("'sim' used outside a mission callback (do not keep it in 'this')"),
        }
    }

    /// The handle of `name`: by the string's identity when this very string was seen, else
    /// [`Ctx::var`].
    fn handle(&mut self, name: &ImmutableString) -> Rr<VarRef> {
        if let Some(v) = self.recent.get(name) {
            return Ok(v);
        }
        let v = self.var(name)?;
        self.recent.put(name, v);
        Ok(v)
    }

    /// The cached handle of `name`, resolving it on first use.
    fn var(&mut self, name: &str) -> Rr<VarRef> {
        self.name_lookups += 1;
        if let Some(v) = self.vars.get(name) {
            return Ok(*v);
        }
        let resolved = self.sim()?.resolve(name);
        match resolved {
            Ok(v) => {
                self.vars.insert(name.to_owned(), v);
                Ok(v)
            }
            Err(e) => fail(self.unknown_variable(name, e)),
        }
    }

    fn unknown_variable(&self, name: &str, err: MasterError) -> String {
        let MasterError::UnknownVariable(_) = err else {
            return err.to_string();
        };
        let near = close_matches(name, self.known_names.iter().map(String::as_str), 4);
        match (near.is_empty(), self.known_names.is_empty()) {
            (false, _) => format!(
                "unknown FMU variable '{name}'; close matches: {}",
                near.join(", ")
            ),
            (true, false) => format!(
                "unknown FMU variable '{name}' (no similar name among the {} variables)",
                self.known_names.len()
            ),
            (true, true) => format!("unknown FMU variable '{name}' ({err})"),
        }
    }

    fn get(&mut self, name: &ImmutableString) -> Rr<Dynamic> {
        let v = self.handle(name)?;
        let sim = self.sim()?;
        let value = match v.ty {
            VarType::Real => sim.get_real(v).map(Dynamic::from_float),
            VarType::Integer => sim.get_integer(v).map(|i| Dynamic::from_int(i.into())),
            VarType::Boolean => sim.get_boolean(v).map(Dynamic::from_bool),
            VarType::String => sim.get_string(v).map(Dynamic::from),
        };
        value.or_else(|e| fail(format!("reading '{name}': {e}")))
    }

    fn set(&mut self, name: &ImmutableString, value: Dynamic) -> Rr<()> {
        let v = self.handle(name)?;
        let sim = self.sim()?;
        let written = match v.ty {
            VarType::Real => sim.set_real(v, to_real(name, &value)?),
            VarType::Integer => sim.set_integer(v, to_integer(name, &value)?),
            VarType::Boolean => sim.set_boolean(v, to_boolean(name, &value)?),
            VarType::String => sim.set_string(v, &to_text(name, &value)?),
        };
        written.or_else(|e| fail(format!("writing '{name}': {e}")))
    }

    /// Logs through the master when bound, else to stderr.
    pub fn log(&mut self, msg: &str) {
        if let Ok(sim) = self.sim() {
            sim.log(msg);
        } else {
            eprintln!("script: {msg}");
        }
    }
}

fn wrong_value<T>(name: &str, ty: &str, value: &Dynamic, hint: &str) -> Rr<T> {
    fail(format!(
        "'{name}' is {ty}: cannot set it to {} {value}{hint}",
        value.type_name()
    ))
}

fn to_real(name: &str, value: &Dynamic) -> Rr<f64> {
    if let Ok(x) = value.as_float() {
        Ok(x)
    } else if let Ok(i) = value.as_int() {
        Ok(i as f64)
    } else {
        wrong_value(name, "Real", value, "")
    }
}

fn to_integer(name: &str, value: &Dynamic) -> Rr<i32> {
    let wide = match (value.as_int(), value.as_float()) {
        (Ok(i), _) => i,
        (_, Ok(x)) if x.fract() == 0.0 && x.abs() <= i32::MAX as f64 => x as i64,
        _ => return wrong_value(name, "Integer", value, " (give a whole number)"),
    };
    i32::try_from(wide)
        .or_else(|_| wrong_value(name, "Integer", value, " (outside the 32-bit range)"))
}

fn to_boolean(name: &str, value: &Dynamic) -> Rr<bool> {
    value
        .as_bool()
        .or_else(|_| wrong_value(name, "Boolean", value, " (give true or false)"))
}

fn to_text(name: &str, value: &Dynamic) -> Rr<String> {
    match value.clone().into_immutable_string() {
        Ok(s) => Ok(s.to_string()),
        Err(_) => wrong_value(name, "String", value, " (give a string)"),
    }
}

/// The `sim` object of the scripts: a shared handle on the mission's [`Ctx`].
///
/// `Rc<RefCell>`, not `Arc<Mutex>`: a mission runs on one thread (rhai is built without
/// `sync`), and every registered function borrows the context, so a lock would be paid at
/// every `sim.…` call.
#[derive(Clone)]
pub struct SimHandle(pub Rc<RefCell<Ctx>>);

impl SimHandle {
    /// A fresh context with nothing bound.
    pub fn new() -> Self {
        Self(Rc::new(RefCell::new(Ctx {
            sim: None,
            vars: HashMap::default(),
            recent: Recent::default(),
            name_lookups: 0,
            known_names: Vec::new(),
            time: 0.0,
            dt: 0.0,
            stop_time: 0.0,
            state: MissionState::default(),
            stop: None,
        })))
    }

    /// Borrows the context. Borrows never nest: each registered function takes one for its
    /// own duration and calls nothing that could re-enter the script.
    pub fn lock(&self) -> RefMut<'_, Ctx> {
        self.0.borrow_mut()
    }
}

/// Points the handle at `sim` for the duration of one callback; unbinds on drop (also when
/// the callback fails).
pub struct Binding<'a> {
    handle: &'a SimHandle,
}

impl<'a> Binding<'a> {
    /// Binds `sim` and refreshes the clock values the script reads.
    pub fn new(handle: &'a SimHandle, sim: &mut dyn SimAccess) -> Self {
        let ptr: *mut (dyn SimAccess + '_) = sim;
        // SAFETY: only the lifetime bound of the trait object is erased; the pointer is removed
        // in `drop`, before the `&mut` it came from can expire.
        let ptr: *mut (dyn SimAccess + 'static) = unsafe { std::mem::transmute(ptr) };
        let mut ctx = handle.lock();
        ctx.time = sim.time();
        ctx.dt = sim.step_size();
        ctx.stop_time = sim.stop_time();
        ctx.sim = Some(SimPtr(ptr));
        drop(ctx);
        Self { handle }
    }
}

impl Drop for Binding<'_> {
    fn drop(&mut self) {
        self.handle.lock().sim = None;
    }
}

/// Registers the `Sim` type, its properties and methods, and the global angle helpers.
pub fn register(engine: &mut Engine) {
    engine.register_type_with_name::<SimHandle>("Sim");
    register_clock(engine);
    register_io(engine);
    register_helpers(engine);
    register_angles(engine);
}

fn register_clock(engine: &mut Engine) {
    engine
        .register_get("time", |s: &mut SimHandle| s.lock().time)
        .register_get("dt", |s: &mut SimHandle| s.lock().dt)
        .register_get("stop_time", |s: &mut SimHandle| s.lock().stop_time)
        .register_fn("after", |s: &mut SimHandle, t: f64| {
            let c = s.lock();
            helpers::reached(c.time, t, c.dt)
        })
        .register_fn("after", |s: &mut SimHandle, t: i64| {
            let c = s.lock();
            helpers::reached(c.time, t as f64, c.dt)
        });
}

fn register_io(engine: &mut Engine) {
    engine
        .register_fn("get", |s: &mut SimHandle, name: ImmutableString| {
            s.lock().get(&name)
        })
        // One overload per value type a script writes: rhai finds an exact signature with a
        // single lookup, while a `Dynamic` parameter costs it extra lookups at every call
        // (the resolution cache does not survive between callbacks). The `Dynamic` version
        // stays for the other types, so they get the typed error message.
        .register_fn("set", |s: &mut SimHandle, name: ImmutableString, x: f64| {
            s.lock().set(&name, Dynamic::from_float(x))
        })
        .register_fn("set", |s: &mut SimHandle, name: ImmutableString, i: i64| {
            s.lock().set(&name, Dynamic::from_int(i))
        })
        .register_fn(
            "set",
            |s: &mut SimHandle, name: ImmutableString, b: bool| {
                s.lock().set(&name, Dynamic::from_bool(b))
            },
        )
        .register_fn(
            "set",
            |s: &mut SimHandle, name: ImmutableString, value: Dynamic| s.lock().set(&name, value),
        )
        .register_fn("log", |s: &mut SimHandle, msg: &str| s.lock().log(msg))
        .register_fn("log", |s: &mut SimHandle, msg: Dynamic| {
            s.lock().log(&msg.to_string())
        })
        .register_fn("stop", |s: &mut SimHandle, reason: &str| {
            s.lock().stop = Some(reason.to_owned());
        });
}

fn register_helpers(engine: &mut Engine) {
    engine
        .register_fn("rising", |s: &mut SimHandle, key: &str, v: bool| {
            s.lock().state.rising(key, v)
        })
        .register_fn("falling", |s: &mut SimHandle, key: &str, v: bool| {
            s.lock().state.falling(key, v)
        })
        .register_fn("timer_start", |s: &mut SimHandle, key: &str| {
            let mut c = s.lock();
            let now = c.time;
            c.state.timer_start(key, now);
        })
        .register_fn("elapsed", |s: &mut SimHandle, key: &str| -> Rr<f64> {
            let c = s.lock();
            match c.state.elapsed(key, c.time) {
                Some(e) => Ok(e),
                None => fail(format!(
                    "timer '{key}' was never started (call sim.timer_start(\"{key}\") first)"
                )),
            }
        })
        .register_get("mode", |s: &mut SimHandle| -> ImmutableString {
            s.lock().state.mode().into()
        })
        .register_get("time_in_mode", |s: &mut SimHandle| {
            let c = s.lock();
            c.state.time_in_mode(c.time)
        })
        .register_fn("in_mode", |s: &mut SimHandle, mode: &str| {
            s.lock().state.mode() == mode
        })
        .register_fn("enter", |s: &mut SimHandle, mode: &str| {
            let mut c = s.lock();
            let now = c.time;
            let from = c.state.mode().to_owned();
            let changed = c.state.enter(mode, now);
            if changed {
                c.log(&format!("mode {from} -> {mode}"));
            }
            changed
        });
}

fn register_angles(engine: &mut Engine) {
    engine
        .register_fn("wrap_2pi", helpers::wrap_2pi)
        .register_fn("wrap_pi", helpers::wrap_pi)
        .register_fn("deg", helpers::deg)
        .register_fn("rad", helpers::rad)
        .register_fn("wrap_2pi", |a: i64| helpers::wrap_2pi(a as f64))
        .register_fn("wrap_pi", |a: i64| helpers::wrap_pi(a as f64))
        .register_fn("deg", |r: i64| helpers::deg(r as f64))
        .register_fn("rad", |d: i64| helpers::rad(d as f64));
}
