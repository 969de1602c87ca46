//! The sandboxed rhai engine mission scripts run in.
//!
//! Built from `Engine::new_raw()` with only the packages a mission needs (arithmetic, logic,
//! maths, strings, arrays, maps, iteration). rhai itself has no file or process access; module
//! imports are switched off (`set_max_modules(0)`) and `eval` is disabled, so a script can only
//! reach the simulation through `sim`. Every callback is bounded in operations, call depth,
//! expression depth, data sizes and wall time, so a runaway script ends with an error instead
//! of hanging the run.

use std::cell::{Cell, RefCell};
use std::rc::Rc;
use std::time::{Duration, Instant};

use rhai::packages::{
    BasicArrayPackage, BasicMapPackage, BasicMathPackage, CorePackage, LogicPackage,
    MoreStringPackage, Package,
};

rhai::def_package! {
    /// What a mission script may use: arithmetic, logic, maths, strings, arrays, maps and
    /// iteration, merged into one module (each registered module is one more hash lookup
    /// per function call, and rhai resolves functions afresh at every callback).
    MissionPackage(_lib):
        CorePackage, LogicPackage, BasicMathPackage, MoreStringPackage, BasicArrayPackage,
        BasicMapPackage
    {}
}
use rhai::{Dynamic, Engine, OptimizationLevel};

use super::api::{self, SimHandle};
use crate::results::ClockThrottle;

/// Resource limits of one script callback (`init`, `on_step` or `finish`).
#[derive(Clone, Debug)]
pub struct Limits {
    /// rhai operations per callback (a loop iteration is a few).
    pub max_operations: u64,
    /// Wall time per callback.
    pub max_wall_time: Duration,
    /// Nesting of function calls.
    pub max_call_levels: usize,
    /// Expression nesting at global level and inside functions.
    pub max_expr_depth: (usize, usize),
    /// Bytes in one string.
    pub max_string_size: usize,
    /// Elements in one array.
    pub max_array_size: usize,
    /// Properties in one object map.
    pub max_map_size: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_operations: 5_000_000,
            max_wall_time: Duration::from_secs(2),
            max_call_levels: 32,
            max_expr_depth: (64, 64),
            max_string_size: 64 * 1024,
            max_array_size: 100_000,
            max_map_size: 10_000,
        }
    }
}

/// How often (in operations) the wall clock is read: reading it every operation would cost
/// more than the operation itself.
const CLOCK_EVERY: u64 = 1024;

/// Deadline of the running callback, shared with the engine's progress hook.
#[derive(Clone)]
pub struct Watchdog {
    epoch: Instant,
    /// Nanoseconds since `epoch` when the running callback must end (`u64::MAX`: none).
    deadline_ns: Rc<Cell<u64>>,
    limit: Duration,
    /// When arming reads the clock (see [`Watchdog::arm`]).
    clock: Rc<RefCell<ClockThrottle>>,
    /// Callbacks armed so far, and the one whose arming (or first check) set the deadline.
    armed: Rc<Cell<u64>>,
    deadline_of: Rc<Cell<u64>>,
}

impl Watchdog {
    fn new(limit: Duration) -> Self {
        Self {
            epoch: Instant::now(),
            deadline_ns: Rc::new(Cell::new(u64::MAX)),
            limit,
            clock: Rc::new(RefCell::new(ClockThrottle::new())),
            armed: Rc::new(Cell::new(0)),
            deadline_of: Rc::new(Cell::new(0)),
        }
    }

    /// Starts the clock for one callback. Reading the clock costs about a fifth of a small
    /// callback, so when callbacks come fast the clock is read only about once a millisecond
    /// ([`ClockThrottle`]). A callback is stopped only by a deadline set for itself: a callback armed without a clock
    /// read gets its own full budget at its first check, [`Watchdog::expired`] (so its budget is
    /// never short; it may be long by the time to that check, 1024 operations).
    pub fn arm(&self) {
        self.armed.set(self.armed.get().wrapping_add(1));
        if !self.clock.borrow_mut().due() {
            return;
        }
        self.set_deadline(self.epoch.elapsed());
    }

    fn set_deadline(&self, now: Duration) {
        let end = now + self.limit;
        self.deadline_ns
            .set(end.as_nanos().min(u64::MAX as u128) as u64);
        self.deadline_of.set(self.armed.get());
    }

    /// The running callback is past its deadline (read every [`CLOCK_EVERY`] operations). A
    /// callback armed without a clock read takes its own full budget at its first check.
    fn expired(&self) -> bool {
        let now = self.epoch.elapsed();
        if self.deadline_of.get() != self.armed.get() {
            self.set_deadline(now);
            return false;
        }
        now.as_nanos() as u64 > self.deadline_ns.get()
    }
}

/// A sandboxed engine wired to `handle` (for `print`/`debug`) and its watchdog.
pub fn engine(limits: &Limits, handle: &SimHandle) -> (Engine, Watchdog) {
    let mut engine = Engine::new_raw();
    engine.register_global_module(MissionPackage::new().as_shared_module());
    engine
        .set_optimization_level(OptimizationLevel::Simple)
        .set_strict_variables(true)
        .set_fail_on_invalid_map_property(true)
        .set_max_modules(0)
        .set_max_operations(limits.max_operations)
        .set_max_call_levels(limits.max_call_levels)
        .set_max_expr_depths(limits.max_expr_depth.0, limits.max_expr_depth.1)
        .set_max_string_size(limits.max_string_size)
        .set_max_array_size(limits.max_array_size)
        .set_max_map_size(limits.max_map_size);
    engine.disable_symbol("eval");

    let watchdog = Watchdog::new(limits.max_wall_time);
    let dog = watchdog.clone();
    engine.on_progress(move |ops| {
        (ops % CLOCK_EVERY == 0 && dog.expired()).then(|| {
            Dynamic::from(format!(
                "wall-time limit of {:?} per callback exceeded (endless loop?)",
                dog.limit
            ))
        })
    });
    let out = handle.clone();
    engine.on_print(move |s| out.lock().log(s));
    let out = handle.clone();
    engine.on_debug(move |s, _src, pos| out.lock().log(&format!("[{pos}] {s}")));

    api::register(&mut engine);
    (engine, watchdog)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deadline_left_by_an_earlier_callback_never_stops_the_running_one() {
        let limit = Duration::from_millis(100);
        let dog = Watchdog::new(limit);
        // Fast callbacks: arming reads the clock ever more rarely.
        for _ in 0..5000 {
            dog.arm();
            assert!(!dog.expired());
        }
        // Callbacks of 60 ms each, within the limit, armed without a clock read: the deadline
        // they inherit passes during the second one, which must not be stopped.
        for k in 0..4 {
            dog.arm();
            std::thread::sleep(Duration::from_millis(60));
            assert!(
                !dog.expired(),
                "callback {k} of 60 ms stopped by a 100 ms limit"
            );
        }
        // A callback running past a budget of its own is stopped.
        dog.arm();
        std::thread::sleep(Duration::from_millis(60));
        dog.expired();
        std::thread::sleep(limit + Duration::from_millis(10));
        assert!(dog.expired(), "a callback past its own deadline runs on");
    }
}
