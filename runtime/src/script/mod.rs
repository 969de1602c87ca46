//! The rhai mission engine: a [`Mission`] is a script compiled once and called by the master
//! at every communication point (it implements [`Supervisor`]).
//!
//! # Script shape
//! ```rhai
//! fn init(sim) {            // optional: once, at the start time, before the first step
//!     this.laps = 0;        // `this` is the mission's persistent object map
//!     sim.set("controller", 0);
//! }
//! fn on_step(sim) {         // required: every communication point before the FMUs step
//!     if sim.rising("over_top", wrap_2pi(sim.get("theta")) > PI()) { this.laps += 1; }
//!     if sim.after(15.0) && sim.enter("COAST") { sim.log("coasting"); }
//!     if this.laps >= 3 { sim.stop("three laps done"); }
//! }
//! fn finish(sim) { sim.log(`laps: ${this.laps}`); }   // optional: once at the end
//! ```
//! Top-level statements run once before `init`; script functions do not see top-level
//! variables (rhai functions are pure), so keep settings in `this` or in small functions.
//!
//! # The API (see also `scripts/README.md`)
//! - clock: `sim.time`, `sim.dt`, `sim.stop_time` (s), `sim.after(t)` (mission time reached t)
//! - variables: `sim.get(name)`, `sim.set(name, value)`: typed by the FMU variable (Real accepts
//!   ints, Integer needs a whole number, Boolean a bool); names are resolved once and cached
//! - `sim.log(msg)` (and `print`), `sim.stop(reason)` (ends the run after this callback)
//! - edges: `sim.rising(key, bool)`, `sim.falling(key, bool)`; timers: `sim.timer_start(key)`,
//!   `sim.elapsed(key)` (s); modes: `sim.mode`, `sim.enter(mode)` (true if it changed),
//!   `sim.in_mode(mode)`, `sim.time_in_mode` (s); angles: `wrap_2pi`, `wrap_pi`, `deg`, `rad`
//!
//! # Errors
//! Every error names the script file, line and column, e.g.
//! `mission.rhai:12:5: unknown variable 'thetta'` (a compile error) or
//! `mission.rhai:7:13: unknown FMU variable 'thetta'; close matches: theta [on_step at t = 0 s]`.
//!
//! # Speed of a callback, and why it is not under 1 µs
//! A callback is a rhai `call_fn` of `on_step`: rhai walks the function's syntax tree, and
//! each `sim.get`/`sim.set` is a method call it dispatches at run time (arguments evaluated
//! into `Dynamic`s, the function resolved by hash, the native called through its boxed
//! wrapper). On this machine calling an empty `on_step` costs about 0.4 µs and each native
//! method call about 1 µs, so one get and one set cost 3-4 µs (target < 1 µs). Tried and not
//! kept (session 4, side by side in one process, load average 6):
//! - keeping rhai's evaluation state and function-resolution cache between callbacks (its
//!   `internals` API: the callback evaluated as the statement `this.on_step(sim)` with one kept
//!   `GlobalRuntimeState` and `Caches`). Natives are then found in the cache, but the method
//!   call's dispatch costs more than the resolution it saves: 0.92 × the speed of `call_fn`
//!   for one get and one set, 1.16 × for three gets, two sets and a branch, 0.47 × for an
//!   empty callback.
//! - The features that would cut the per-node cost give up what missions rely on:
//!   `no_position` the line and column of every error, `unchecked` the operation and
//!   call-depth limits. Optimisation level `Full` folds constants only, which a callback
//!   reading the simulation has few of.
//!
//! Under 1 µs would take another execution model than rhai's tree walker (the commonest
//! callback shapes compiled to native closures over the resolved handles, with their own
//! error positions and operation counts), not a setting of rhai.

mod api;
mod diagnostics;
mod helpers;
mod sandbox;

#[cfg(test)]
mod tests;

use std::path::Path;

use rhai::{CallFnOptions, Dynamic, Engine, Map, Scope, AST};

use crate::error::MasterError;
use crate::master::{Control, SimAccess, Supervisor};
pub use helpers::{deg, rad, wrap_2pi, wrap_pi, INITIAL_MODE};
pub use sandbox::Limits;

use api::{Binding, SimHandle};
use sandbox::Watchdog;

/// The required per-step function.
const ON_STEP: &str = "on_step";
/// The optional start and end functions.
const INIT: &str = "init";
const FINISH: &str = "finish";
/// The optional parameter list (no argument, returns a map).
const PARAMETERS: &str = "parameters";

/// A compiled mission script, ready to supervise a run.
pub struct Mission {
    file: String,
    source: String,
    engine: Engine,
    ast: AST,
    scope: Scope<'static>,
    /// The script's `this`: an object map kept between callbacks.
    state: Dynamic,
    handle: SimHandle,
    watchdog: Watchdog,
    has_init: bool,
    has_finish: bool,
}

impl Mission {
    /// Reads and compiles the script at `path` with the default [`Limits`].
    pub fn from_file(path: &Path) -> Result<Self, MasterError> {
        let source = std::fs::read_to_string(path).map_err(|e| {
            MasterError::Supervisor(format!("cannot read script {}: {e}", path.display()))
        })?;
        Self::from_source(&path.display().to_string(), &source, Limits::default())
    }

    /// Compiles `source`; `file` names it in every message.
    pub fn from_source(file: &str, source: &str, limits: Limits) -> Result<Self, MasterError> {
        let handle = SimHandle::new();
        let (engine, watchdog) = sandbox::engine(&limits, &handle);
        let mut ast = engine
            .compile(source)
            .map_err(|e| MasterError::Supervisor(diagnostics::parse_error(file, &e)))?;
        ast.set_source(file);
        let arity = |name: &str| {
            ast.iter_functions()
                .filter(|f| f.name == name)
                .map(|f| f.params.len())
                .collect::<Vec<_>>()
        };
        let check = |name: &str, required: bool| -> Result<bool, MasterError> {
            match arity(name).as_slice() {
                [] if required => Err(MasterError::Supervisor(format!(
                    "{file}: the script defines no 'fn {name}(sim)'; a mission needs one"
                ))),
                [] => Ok(false),
                a if a.contains(&1) => Ok(true),
                _ => Err(MasterError::Supervisor(format!(
                    "{file}: 'fn {name}' must take exactly one parameter (sim)"
                ))),
            }
        };
        let has_init = check(INIT, false)?;
        let has_finish = check(FINISH, false)?;
        check(ON_STEP, true)?;
        Ok(Self {
            file: file.to_owned(),
            source: source.to_owned(),
            engine,
            ast,
            scope: Scope::new(),
            state: Dynamic::from_map(Map::new()),
            handle,
            watchdog,
            has_init,
            has_finish,
        })
    }

    /// Names offered as close matches when the script asks for a variable that does not exist
    /// (the master's resolver only says that it does not).
    pub fn set_variable_names(&mut self, names: impl IntoIterator<Item = String>) {
        self.handle.lock().known_names = names.into_iter().collect();
    }

    /// The FMU parameters the script asks for: its optional `fn parameters()` returns an object
    /// map `#{ name: value }`, applied by the caller before the FMU initializes (parameters
    /// cannot change once the run has started). Values come back as text for
    /// `Master::set_value`, floats in shortest round-trip form.
    pub fn parameters(&mut self) -> Result<Vec<(String, String)>, MasterError> {
        if !self
            .ast
            .iter_functions()
            .any(|f| f.name == PARAMETERS && f.params.is_empty())
        {
            return Ok(Vec::new());
        }
        self.watchdog.arm();
        let map = self
            .engine
            .call_fn_with_options::<Map>(
                CallFnOptions::new().eval_ast(false),
                &mut Scope::new(),
                &self.ast,
                PARAMETERS,
                (),
            )
            .map_err(|e| {
                let here = diagnostics::fn_definition(&self.source, PARAMETERS);
                let msg = diagnostics::eval_error(&self.file, "parameters()", &e, here);
                MasterError::Supervisor(msg)
            })?;
        map.into_iter()
            .map(|(name, value)| {
                let text = if let Ok(x) = value.as_float() {
                    format!("{x:?}")
                } else if value.is_int() || value.is_bool() || value.is_string() {
                    value.to_string()
                } else {
                    return Err(MasterError::Supervisor(format!(
                        "{}: parameters(): '{name}' must be a number, bool or string, not {}",
                        self.file,
                        value.type_name()
                    )));
                };
                Ok((name.to_string(), text))
            })
            .collect()
    }

    /// Applies [`Mission::parameters`] through `set` (`Master::set_value`); a value the master
    /// or the FMU refuses is reported at the script's `fn parameters()`, as
    /// `file:line:col: parameters(): …` (found by the script fuzzer: the error named the
    /// variable but neither the script nor the line to edit).
    pub fn apply_parameters(
        &mut self,
        mut set: impl FnMut(&str, &str) -> Result<(), MasterError>,
    ) -> Result<(), MasterError> {
        for (name, value) in self.parameters()? {
            set(&name, &value).map_err(|e| {
                let here = diagnostics::fn_definition(&self.source, PARAMETERS);
                MasterError::Supervisor(format!(
                    "{}: parameters(): {e}",
                    diagnostics::locate(&self.file, here)
                ))
            })?;
        }
        Ok(())
    }

    /// The script's persistent `this` map (for inspection after a run).
    pub fn state(&self) -> &Dynamic {
        &self.state
    }

    /// The mode the mission's state machine is in.
    pub fn mode(&self) -> String {
        self.handle.lock().state.mode().to_owned()
    }

    /// Calls the script function `name(sim)` with `this` bound; `first` also runs the
    /// top-level statements (once, at start).
    fn call(
        &mut self,
        sim: &mut dyn SimAccess,
        name: &str,
        first: bool,
    ) -> Result<(), MasterError> {
        let _bound = Binding::new(&self.handle, sim);
        self.watchdog.arm();
        let options = CallFnOptions::new()
            .eval_ast(first)
            .rewind_scope(false)
            .bind_this_ptr(&mut self.state);
        let arg = self.handle.clone();
        self.engine
            .call_fn_with_options::<Dynamic>(options, &mut self.scope, &self.ast, name, (arg,))
            .map(drop)
            .map_err(|e| {
                let phase = format!("{name} at t = {} s", self.handle.lock().time);
                let here = diagnostics::fn_definition(&self.source, name);
                MasterError::Supervisor(diagnostics::eval_error(&self.file, &phase, &e, here))
            })
    }

    fn control(&self) -> Control {
        match self.handle.lock().stop.take() {
            Some(reason) => Control::Stop { reason },
            None => Control::Continue,
        }
    }

    /// Runs the top-level statements once when the script has no `init`.
    fn run_top_level(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        let _bound = Binding::new(&self.handle, sim);
        self.watchdog.arm();
        self.engine
            .run_ast_with_scope(&mut self.scope, &self.ast)
            .map_err(|e| {
                let top = rhai::Position::new(1, 1);
                MasterError::Supervisor(diagnostics::eval_error(&self.file, "top level", &e, top))
            })
    }
}

impl Supervisor for Mission {
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        self.handle.lock().state.reset_clock(sim.time());
        if self.has_init {
            self.call(sim, INIT, true)?;
        } else {
            self.run_top_level(sim)?;
        }
        Ok(self.control())
    }

    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        self.call(sim, ON_STEP, false)?;
        Ok(self.control())
    }

    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        if self.has_finish {
            self.call(sim, FINISH, false)?;
        }
        Ok(())
    }
}
