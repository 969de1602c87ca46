//! ODE integrators.
//!
//! The interface the models code against (change a signature only together with its users):
//!
//! - [`OdeSystem`]: `dy/dt = f(t, y)` on a fixed-size state `SVector<f64, N>`.
//! - [`EventFunctions`]: zero-crossing functions `g_i(t, y)` with a crossing direction each, as
//!   ode45's event functions.
//! - [`Dopri5`]: adaptive Dormand–Prince 5(4) with error control, FSAL, the 4th-order dense
//!   output, and event location by root finding on the dense output. `advance` integrates from the
//!   current state until `t_end` (hit exactly) or the first event, whichever comes first.
//! - After the caller changes the system at an event (new leg command, new mode), it must call
//!   [`Dopri5::restart`] so no stale derivative (FSAL) is reused.
//! - [`FixedStep`]: a fixed-step path for the stiff relaxed model (classical RK4 or a semi-implicit
//!   scheme), same `advance` semantics (events located inside a step by the step's interpolant).
//! - [`LookAhead`]: how every model driver integrates across communication points. It wraps the
//!   [`Stepper`] (Dopri5 or RK4) a model wants; `advance(sys, events, t_end, limit)` brings the
//!   *public point* to `t_end` (or the first event or system limit before it) while the
//!   integrator keeps its own adaptive steps, answering `t_end` from the dense output of the
//!   step that covers it; the driver calls `restart()` after every change of the system (input,
//!   parameter, handled event) and only then. The full driver contract, with the loop a driver
//!   writes, is in the [`lookahead`] module documentation; `cylinder::sim` is the worked example.
//!
//! Semantics common to both integrators (the event rules are in the private `locate` module):
//!
//! - An event of `Direction::Rising` fires when `g` goes from `< 0` to `>= 0` (`Falling`
//!   mirrored). The returned time is the bracket end on the *after* side, within `event_tol`, and
//!   the state is the solution there; the FSAL derivative is dropped.
//! - After creation, `set_state`, `restart` or an event the point is a fresh start: a zero (or a
//!   round-off sliver of the wrong sign) of `g` at that point never fires; `g` is read
//!   `event_tol` later, so a function that leaves zero and comes back within the first step still
//!   fires. Continuing after `Stop::Reached` is not a fresh start (nothing is ignored).
//! - The step that lands on `t_end` evaluates its end-point stages at the largest `f64` below
//!   `t_end`, so a system switching branch at `t_end` (actuator breakpoint) is integrated with the
//!   branch before the switch; the caller switches and calls `restart`.
//! - Invalid options or arguments (t_end before the state time or non-finite, bad tolerances or
//!   step) give [`IntegrationError::BadInput`]; nothing panics.
//!
//! # How to adopt the look-ahead in a model driver (sphere, rover, tracked, lunar, ...)
//!
//! What it buys: at an importer's 1 ms communication steps the cylinder went from 182 k to 9 k
//! right-hand-side evaluations for paper case 1 (the work of a free run), with the same
//! trajectory. Steps, in the order a driver is changed:
//!
//! 1. **Field.** Replace the driver's `Dopri5` (or `FixedStep`) by a
//!    `LookAhead<N>` built with `LookAhead::new(Stepper::Adaptive(dopri5))`. The current time
//!    and state are `integrator.state()` (the *public point*, the last communication point),
//!    never the stepper's, which may be up to one step ahead.
//! 2. **`advance_to(t_end)`.** Loop: `integrator.answer(t_end)?` first (a point inside the last
//!    step is answered without building the ODE system), else
//!    `integrator.advance(&mut sys, &events, t_end, |t| next_limit(t))?`; on
//!    [`Reach::Limit`] switch the branch and `restart()`, on [`Reach::Event`] handle it and
//!    `restart()`, on [`Reach::Target`] stop. The loop to copy is in the [`lookahead`] module
//!    documentation; `cylinder::sim::Runner::advance_to` is the worked example.
//! 3. **Limits.** Everything that changes by itself at a known time and must not be stepped
//!    across (a prescribed joint profile's breakpoints, a deadline, a scheduled mode change)
//!    is returned by the closure: the earliest such time after `t`, `f64::INFINITY` for none.
//! 4. **Inputs and parameters.** Every setter compares with the value it holds and returns if
//!    it is unchanged (importers set every input at every step); a real change is applied and
//!    followed by `integrator.restart()`. The same after a handled event, a limit, a mode
//!    switch. A setter that restarts unconditionally gives the old cost back silently: test it.
//! 5. **What the integrator may see ahead.** The ODE system and the event functions may depend
//!    only on what changes at restarts (inputs, modes, controller state), never on something
//!    updated per communication point: they are evaluated up to one step past the public point.
//! 6. **FMU state.** Keep the whole driver (with its `LookAhead`) in the FMU's state, `Clone +
//!    Serialize`: get/set/serialize state then continue bit for bit, look-ahead included.
//!    `fmi2DoStep` is `advance_to(t + h)`; outputs are read from the public point.
//! 7. **Tests to copy** (`models/tests/cylinder_lookahead.rs`, the cylinder FMU's `model.rs`):
//!    1 ms steps cost about a free run's rhs evaluations; answers agree with
//!    `set_enabled(false)` (landing on every point) within the tolerance; a snapshot taken
//!    while `ahead() > 0` continues bit-identically (clone and serde); an input set to the
//!    value it has does not restart.
//! 8. **Packaging.** Add `[profile.release.package.<fmu crate>] strip = "debuginfo"` to the
//!    workspace `Cargo.toml`: `cargo xtask fmu` refuses a binary that carries debug info.
//!
//! With [`Stepper::Fixed`] (stiff penalty models on RK4) every call still lands on its target
//! (no dense output), so there is no gain, but the driver keeps the same shape.

use nalgebra::SVector;

pub mod dopri5;
pub mod dynamic;
pub mod fixed;
mod locate;
pub mod lookahead;

pub use dopri5::{Dopri5, Dopri5Options};
pub use fixed::FixedStep;
pub use lookahead::{LookAhead, Reach, Stepper};

/// A first-order ODE system `dy/dt = f(t, y)`; `t` in seconds.
pub trait OdeSystem<const N: usize> {
    /// Evaluates the right-hand side into `dy`.
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>);
}

/// Which sign change of an event function counts as an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Direction {
    /// `g` goes from negative to non-negative.
    Rising,
    /// `g` goes from positive to non-positive.
    Falling,
    /// Either.
    Either,
}

/// Event (zero-crossing) functions watched during integration.
pub trait EventFunctions<const N: usize> {
    /// Number of event functions.
    fn count(&self) -> usize;
    /// Evaluates all event functions at `(t, y)` into `g` (length `count()`).
    fn eval(&self, t: f64, y: &SVector<f64, N>, g: &mut [f64]);
    /// Event function `i` alone at `(t, y)`: root finding needs only the function it locates.
    /// Must equal `g[i]` from [`EventFunctions::eval`] bit for bit; the default evaluates all.
    fn eval_one(&self, t: f64, y: &SVector<f64, N>, i: usize) -> f64 {
        let mut stack = [0.0; SMALL_EVENTS];
        let mut heap = Vec::new();
        let g = scratch(self.count(), &mut stack, &mut heap);
        self.eval(t, y, g);
        g[i]
    }
    /// The crossing direction that triggers event `i`.
    fn direction(&self, i: usize) -> Direction;
}

/// Event counts up to this use stack buffers (no allocation per step or root-finding iteration).
pub(crate) const SMALL_EVENTS: usize = 32;

/// A zeroed buffer of `m` values: on the stack when `m` ≤ [`SMALL_EVENTS`], else in `heap`.
pub(crate) fn scratch<'a>(
    m: usize,
    stack: &'a mut [f64; SMALL_EVENTS],
    heap: &'a mut Vec<f64>,
) -> &'a mut [f64] {
    if m <= SMALL_EVENTS {
        &mut stack[..m]
    } else {
        heap.resize(m, 0.0);
        heap.as_mut_slice()
    }
}

/// No events.
pub struct NoEvents;
impl<const N: usize> EventFunctions<N> for NoEvents {
    fn count(&self) -> usize {
        0
    }
    fn eval(&self, _t: f64, _y: &SVector<f64, N>, _g: &mut [f64]) {}
    fn direction(&self, _i: usize) -> Direction {
        Direction::Either
    }
}

/// Why [`Dopri5::advance`] / [`FixedStep::advance`] returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// The state is at `t_end` exactly.
    Reached,
    /// Event `index` occurred at time `t`; the integrator state has been moved to that time
    /// (`state()` returns the located event point). If several fire in one step, the earliest.
    Event { index: usize, t: f64 },
}

/// Integration failures.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum IntegrationError {
    /// The step size fell below the minimum at time `t` (s).
    #[error("step size underflow at t = {t} s (h = {h} s)")]
    StepUnderflow { t: f64, h: f64 },
    /// The right-hand side produced a non-finite value at time `t` (s).
    #[error("non-finite state or derivative at t = {t} s")]
    NonFinite { t: f64 },
    /// More than the allowed number of steps in one `advance` call.
    #[error("too many steps ({steps}) before t = {t} s")]
    TooManySteps { t: f64, steps: usize },
    /// Invalid options or arguments (the message names the offending one).
    #[error("invalid integrator input: {0}")]
    BadInput(String),
}

/// The largest `f64` below `t`: the time at which a step that ends on `t_end` evaluates its
/// end-point stages. A system that switches branch at `t_end` (a breakpoint written the usual
/// right-continuous way, `if t >= t_b`) is then integrated up to `t_end` with the branch that
/// holds before it (its left limit), instead of seeing the next branch at the last stage, which
/// would make the error estimate reject the step again and again while creeping up to `t_end`.
/// For a system that is continuous at `t_end` the difference is one ulp of time.
pub(crate) fn left_limit(t: f64) -> f64 {
    if t > 0.0 {
        f64::from_bits(t.to_bits() - 1)
    } else if t < 0.0 {
        f64::from_bits(t.to_bits() + 1)
    } else {
        -f64::from_bits(1)
    }
}

/// Work counters, for benchmarks and diagnostics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Counters {
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Events located.
    pub events: u64,
}
