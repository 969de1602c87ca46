//! Integrating across communication points: [`LookAhead`], and the [`Stepper`] it drives.
//!
//! An importer asks an FMU for the state at closely spaced communication points (1 ms is
//! common) while the integrator would like much longer steps (tens of ms for the no-slip
//! cylinder). Landing exactly on every point costs one fresh, short step each — 20× the work of a
//! free run for the same trajectory. [`LookAhead`] instead lets the adaptive integrator take its
//! own steps *across* the points and answers each point from the dense output of the step that
//! covers it. It goes back (restarts from the answered point) only when the caller says the
//! system changed there: an input or parameter was set, or the caller handled an event.
//!
//! # Two times
//!
//! - The **public point** `(t, y)` ([`LookAhead::state`]): the last communication point, event or
//!   limit the caller was brought to. This is the state a driver reads its outputs from.
//! - The **integrator** ([`LookAhead::stepper`]) may be ahead of it, at the end of the step that
//!   covers `t`, or parked at an event it located beyond `t`. Nothing of the system happens
//!   there yet: an event beyond `t` is only reported (and handled by the caller) once a call
//!   reaches its time, so the caller's controller, monitors and inputs always describe the
//!   public point.
//!
//! # Contract for a driver
//!
//! 1. Keep the driver's integrator as a `LookAhead` (built from the [`Stepper`] the model wants)
//!    and everything else (model, actuators, controller, monitors) in other fields, so the ODE
//!    system and the event functions can borrow them while the integrator is borrowed mutably.
//! 2. To bring the system to `t_end`, loop on [`LookAhead::advance`], giving the ODE system, the
//!    event functions and a closure that returns the system's next **limit** after a time: the
//!    earliest time at which the system changes by itself in a way the integrator must not step
//!    across (a breakpoint of a prescribed motion where an acceleration jumps, a deadline after
//!    which an event function changes), `f64::INFINITY` for none. The closure is called only when
//!    the integrator has to step, so the cost of finding the limit is not paid at every point.
//! 3. Handle what it returns:
//!    - [`Reach::Target`]: the public point is at `t_end`; read outputs.
//!    - [`Reach::Limit`]: the public point is at the limit (≤ `t_end`): switch the branch
//!      (whatever the limit was for), call [`LookAhead::restart`], go on.
//!    - [`Reach::Event`]: the public point is at the event; handle it and call
//!      [`LookAhead::restart`], go on.
//! 4. Call [`LookAhead::restart`] after **every** change of the system at the public point —
//!    an input that changed value, a parameter, a mode switch, an event handled — and only then
//!    (an input set to the value it already has must not restart: that is what keeps the
//!    integrator's steps across communication points). `restart` discards whatever the
//!    integrator held ahead and continues from the public point.
//! 5. The whole `LookAhead` is `Clone + Serialize`: the integrator's look-ahead is part of a
//!    snapshot, so a restored snapshot (FMU get/set/serialize state) continues bit for bit.
//!
//! ```ignore
//! pub fn advance_to(&mut self, t_end: f64) -> Result<(), IntegrationError> {
//!     while self.integrator.state().0 < t_end {
//!         let mut sys = Driven { model: &self.model, legs: &self.legs };
//!         let events = Watch { model: &self.model, controller: &self.controller };
//!         let legs = &self.legs;
//!         let reach = self.integrator.advance(&mut sys, &events, t_end, |t| legs.next_breakpoint(t))?;
//!         match reach {
//!             Reach::Target => {}
//!             Reach::Limit => self.integrator.restart(),
//!             Reach::Event { index, t } => {
//!                 self.on_event(index, t); // may change commands...
//!                 self.integrator.restart();
//!             }
//!         }
//!     }
//!     Ok(())
//! }
//! ```
//! The cylinder driver (`cylinder::sim::Runner::advance_to`) is the worked example.
//!
//! # What the answers are
//!
//! - With [`Stepper::Adaptive`] the state at a point inside a step is Dopri5's 4th-order dense
//!   output: within the integrator's tolerance of a step that would have landed there. With no
//!   restart in between, the integrator's steps — and so the trajectory — do not depend on where
//!   the communication points are: the same run cut into 1 ms or 10 ms calls, or one call, gives
//!   the same steps, and bit-identical answers at common times.
//! - With [`Stepper::Fixed`] (RK4, no dense output) every call lands exactly on its target, as
//!   before: its step is set by stiffness, not by the communication step, so there is nothing to
//!   gain. [`LookAhead::set_enabled`]`(false)` gives the same exact landing for Dopri5 (every
//!   call's last step shortened to end on `t_end`, today's behaviour, for comparisons).
//! - The integrator evaluates the right-hand side up to one step beyond the last target, never
//!   beyond the limit.

use super::{Counters, Dopri5, EventFunctions, FixedStep, IntegrationError, OdeSystem, Stop};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// The integrator a model runs on.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Stepper<const N: usize> {
    /// Adaptive Dormand–Prince 5(4).
    Adaptive(Dopri5<N>),
    /// Fixed-step path (stiff penalty models).
    Fixed(FixedStep<N>),
}

impl<const N: usize> Stepper<N> {
    /// Current time (s) and state of the integrator.
    pub fn state(&self) -> (f64, &SVector<f64, N>) {
        match self {
            Stepper::Adaptive(s) => s.state(),
            Stepper::Fixed(s) => s.state(),
        }
    }

    /// Drops cached derivatives after the system changed.
    pub fn restart(&mut self) {
        match self {
            Stepper::Adaptive(s) => s.restart(),
            Stepper::Fixed(s) => s.restart(),
        }
    }

    /// Replaces the state (a fresh start there).
    pub fn set_state(&mut self, t: f64, y: SVector<f64, N>) {
        match self {
            Stepper::Adaptive(s) => s.set_state(t, y),
            Stepper::Fixed(s) => s.set_state(t, y),
        }
    }

    /// Integrates to `t_end` (exactly) or the first event.
    pub fn advance<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        sys: &mut S,
        events: &E,
        t_end: f64,
    ) -> Result<Stop, IntegrationError> {
        match self {
            Stepper::Adaptive(s) => s.advance(sys, events, t_end),
            Stepper::Fixed(s) => s.advance(sys, events, t_end),
        }
    }

    /// Integrates at least to `target` without crossing `limit` ([`Dopri5::advance_past`]); the
    /// fixed-step path lands on `target` exactly.
    pub fn advance_past<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        sys: &mut S,
        events: &E,
        target: f64,
        limit: f64,
    ) -> Result<Stop, IntegrationError> {
        match self {
            Stepper::Adaptive(s) => s.advance_past(sys, events, target, limit),
            Stepper::Fixed(s) => s.advance(sys, events, target),
        }
    }

    /// The solution at `t` inside the last accepted step, when the method has a dense output.
    pub fn interpolate(&self, t: f64) -> Option<SVector<f64, N>> {
        match self {
            Stepper::Adaptive(s) => s.interpolate(t),
            Stepper::Fixed(_) => None,
        }
    }

    /// Work counters.
    pub fn counters(&self) -> Counters {
        match self {
            Stepper::Adaptive(s) => s.counters(),
            Stepper::Fixed(s) => s.counters(),
        }
    }
}

/// Where [`LookAhead::advance`] brought the public point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reach {
    /// At the requested `t_end`.
    Target,
    /// At the system's limit (≤ `t_end`), which the caller's closure returned: switch the branch
    /// and [`LookAhead::restart`].
    Limit,
    /// At event `index`, time `t` (s) (≤ `t_end`, the earliest): handle it and
    /// [`LookAhead::restart`].
    Event {
        /// Index of the event function.
        index: usize,
        /// Event time (s).
        t: f64,
    },
}

/// An integrator that steps across communication points and answers them from its dense output
/// (see the module documentation for the contract).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LookAhead<const N: usize> {
    stepper: Stepper<N>,
    /// The public point: time (s) and state.
    t: f64,
    y: SVector<f64, N>,
    /// An event the integrator located beyond the public point and stopped at: `(index, t)`.
    pending: Option<(usize, f64)>,
    /// The limit the integrator was last run against (s); `None` after a restart (the caller's
    /// system may have changed, so its limit is asked for again) or once reported.
    limit: Option<f64>,
    /// Steps cross communication points (true) or land on each one (false).
    enabled: bool,
}

impl<const N: usize> LookAhead<N> {
    /// Drives `stepper` from its current state, look-ahead enabled.
    pub fn new(stepper: Stepper<N>) -> Self {
        let (t, y) = stepper.state();
        let y = *y;
        Self {
            stepper,
            t,
            y,
            pending: None,
            limit: None,
            enabled: true,
        }
    }

    /// The public point: time (s) and state.
    pub fn state(&self) -> (f64, &SVector<f64, N>) {
        (self.t, &self.y)
    }

    /// The integrator (its time may be ahead of the public point).
    pub fn stepper(&self) -> &Stepper<N> {
        &self.stepper
    }

    /// Steps across communication points (true, the default) or lands on each (false).
    /// Switching discards what the integrator holds ahead, like [`Self::restart`].
    pub fn set_enabled(&mut self, on: bool) {
        if on != self.enabled {
            self.enabled = on;
            self.restart();
        }
    }

    /// Whether steps cross communication points.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// How far the integrator is ahead of the public point (s); 0 when it is there.
    pub fn ahead(&self) -> f64 {
        self.stepper.state().0 - self.t
    }

    /// The system changed at the public point: continue from there with no cached derivative,
    /// discarding what the integrator held ahead (and an event it had located there).
    pub fn restart(&mut self) {
        self.pending = None;
        self.limit = None;
        if self.stepper.state().0 == self.t {
            self.stepper.restart();
        } else {
            self.stepper.set_state(self.t, self.y);
        }
    }

    /// Replaces the public point (a fresh start there).
    pub fn set_state(&mut self, t: f64, y: SVector<f64, N>) {
        self.t = t;
        self.y = y;
        self.pending = None;
        self.limit = None;
        self.stepper.set_state(t, y);
    }

    /// Brings the public point to `t_end`, to the first event before it, or to the system's
    /// limit before it, whichever is first; `limit(t)` gives the earliest time after `t` at
    /// which the system changes by itself (`f64::INFINITY` for none). On an integration
    /// failure the public point is the integrator's last good point.
    pub fn advance<S, E, L>(
        &mut self,
        sys: &mut S,
        events: &E,
        t_end: f64,
        limit: L,
    ) -> Result<Reach, IntegrationError>
    where
        S: OdeSystem<N>,
        E: EventFunctions<N>,
        L: FnOnce(f64) -> f64,
    {
        let mut limit = Some(limit);
        loop {
            if let Some(reach) = self.answer(t_end)? {
                return Ok(reach);
            }
            // The integrator is at the public point or behind t_end: it has to step.
            let (ta, _) = self.stepper.state();
            let lim = match self.limit {
                Some(l) if l > ta => l,
                _ => {
                    let query = limit.take().ok_or_else(|| {
                        IntegrationError::BadInput("look-ahead: limit asked for twice".into())
                    })?;
                    query(ta)
                }
            };
            if lim.is_nan() || lim <= ta {
                return Err(IntegrationError::BadInput(format!(
                    "limit = {lim} s is not after the integrator's time {ta} s"
                )));
            }
            self.limit = Some(lim);
            let target = t_end.min(lim);
            let stop_at = if self.enabled { lim } else { target };
            match self.stepper.advance_past(sys, events, target, stop_at) {
                Ok(Stop::Reached) => {}
                Ok(Stop::Event { index, t }) => self.pending = Some((index, t)),
                Err(e) => {
                    let (t, y) = self.stepper.state();
                    (self.t, self.y) = (t, *y);
                    self.pending = None;
                    return Err(e);
                }
            }
        }
    }

    /// [`Self::advance`] when it needs no integration step (the integrator already holds the
    /// answer: `t_end` lies inside its last step, or it located an event or reached its limit
    /// before `t_end`); `None` when it has to step. A driver may call this first to skip
    /// building its ODE system and event functions at communication points inside a step.
    pub fn answer(&mut self, t_end: f64) -> Result<Option<Reach>, IntegrationError> {
        if !(t_end.is_finite() && t_end >= self.t) {
            return Err(IntegrationError::BadInput(format!(
                "t_end = {t_end} s is not a finite time at or after the current t = {} s",
                self.t
            )));
        }
        if t_end == self.t {
            return Ok(Some(Reach::Target));
        }
        let (ta, ya) = self.stepper.state();
        if ta > t_end && self.pending.is_none() {
            // The common case: a communication point inside the integrator's last step.
            return self.move_inside_step(t_end).map(Some);
        }
        if let Some((index, te)) = self.pending {
            if te <= t_end {
                (self.t, self.y) = (te, *ya);
                self.pending = None;
                return Ok(Some(Reach::Event { index, t: te }));
            }
            return self.move_inside_step(t_end).map(Some);
        }
        if self.limit == Some(ta) && ta <= t_end {
            (self.t, self.y) = (ta, *ya);
            self.limit = None; // reported once; the caller restarts
            return Ok(Some(Reach::Limit));
        }
        if ta == t_end {
            (self.t, self.y) = (ta, *ya);
            return Ok(Some(Reach::Target));
        }
        Ok(None)
    }

    /// The public point moved to `t` inside the integrator's last step.
    fn move_inside_step(&mut self, t: f64) -> Result<Reach, IntegrationError> {
        let y = self.stepper.interpolate(t).ok_or_else(|| {
            IntegrationError::BadInput(format!("look-ahead: no dense output covers t = {t} s"))
        })?;
        (self.t, self.y) = (t, y);
        Ok(Reach::Target)
    }

    /// Work counters of the integrator.
    pub fn counters(&self) -> Counters {
        self.stepper.counters()
    }
}
