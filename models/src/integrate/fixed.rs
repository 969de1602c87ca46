//! Fixed-step classical Runge–Kutta (RK4) for stiff penalty models.
//!
//! Method: `k1 = f(t, y)`, `k2 = f(t + h/2, y + h/2 k1)`, `k3 = f(t + h/2, y + h/2 k2)`,
//! `k4 = f(t + h, y + h k3)`, `y_new = y + h/6 (k1 + 2 k2 + 2 k3 + k4)`: 4th order, 4 right-hand-side
//! evaluations per step, no error control.
//!
//! Step choice for penalty contact: on `y' = λ y` RK4 is stable for `|h λ| ≲ 2.78` on the negative
//! real axis and `|h ω| < 2√2 ≈ 2.83` on the imaginary axis. A contact spring `k` on a mass `m`
//! oscillates at `ω = √(k/m)`; with k = 1e6-1e8 N/m and m ≈ 1 kg, ω ≈ 1e3-1e4 rad/s, so h must be
//! below ≈ 2.8e-3-2.8e-4 s for stability and, for accuracy of the contact transient (a few steps per
//! contact period), about `h ≈ 0.2 · 2π/ω`. The penalty modes are then resolved, not just damped,
//! which is what the contact forces reported to the FMU need; an L-stable implicit method would
//! allow larger steps only by smearing those modes out.
//!
//! `advance` divides `[t, t_end]` into `n = ⌈(t_end - t)/h⌉` equal steps (each ≤ `h`), so no tiny
//! last step appears and the state time lands on `t_end` exactly; the last `k4` is evaluated one
//! ulp before `t_end` (its left limit), as in [`super::Dopri5`], so a branch switch of the system at
//! `t_end` is not seen inside the step that ends there. Events are located by
//! *re-stepping*: the solution at `t_left + τ` is the RK4 step of length `τ` from the step's left
//! point (reusing `k1`), so a located event state is itself an RK4 solution and restarting from it
//! is consistent with the trajectory the integrator follows.

use super::locate::{self, Path};
use super::{
    left_limit, scratch, Counters, EventFunctions, IntegrationError, OdeSystem, Stop, SMALL_EVENTS,
};
use nalgebra::SVector;

/// Default absolute time tolerance on located events (s).
const DEFAULT_EVENT_TOL: f64 = 1e-12;

/// Fixed-step integrator (step `h`, s) with the same `advance` semantics as [`super::Dopri5`]:
/// the last step is shortened to land on `t_end`; events are located inside a step.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FixedStep<const N: usize> {
    /// Largest step (s).
    h: f64,
    t: f64,
    y: SVector<f64, N>,
    /// The current point is a fresh start (creation, reset, event): zeros of `g` here are ignored.
    fresh: bool,
    /// Absolute time tolerance on located events (s).
    event_tol: f64,
    counters: Counters,
}

/// One RK4 step of length `h` from `(t, y)` with `k1 = f(t, y)` given, `k4` evaluated at
/// `t_k4` (`t + h`, or the left limit of the advance's end); counts 3 evaluations.
fn rk4_step<const N: usize, S: OdeSystem<N>>(
    sys: &mut S,
    (t, y, k1): (f64, &SVector<f64, N>, &SVector<f64, N>),
    h: f64,
    t_k4: f64,
    rhs_evals: &mut u64,
) -> SVector<f64, N> {
    let mut k2 = SVector::zeros();
    let mut k3 = SVector::zeros();
    let mut k4 = SVector::zeros();
    let half = 0.5 * h;
    sys.rhs(t + half, &(y + k1 * half), &mut k2);
    sys.rhs(t + half, &(y + k2 * half), &mut k3);
    sys.rhs(t_k4, &(y + k3 * h), &mut k4);
    *rhs_evals += 3;
    y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// The solution inside one step by re-stepping from its left point.
struct ReStep<'a, const N: usize, S> {
    sys: &'a mut S,
    /// End of the current `advance` (s): a re-step ending there evaluates `k4` at its left limit.
    t_end: f64,
    t0: f64,
    y0: SVector<f64, N>,
    k1: SVector<f64, N>,
    rhs_evals: u64,
}

impl<const N: usize, S: OdeSystem<N>> Path<N> for ReStep<'_, N, S> {
    fn at(&mut self, t: f64) -> SVector<f64, N> {
        let tau = t - self.t0;
        let t_k4 = if t == self.t_end { left_limit(t) } else { t };
        let start = (self.t0, &self.y0, &self.k1);
        rk4_step(self.sys, start, tau, t_k4, &mut self.rhs_evals)
    }
}

impl<const N: usize> FixedStep<N> {
    /// A new integrator with step `h` (s) at `(t0, y0)`. A step that is not finite and positive is
    /// reported by the first `advance`.
    pub fn new(h: f64, t0: f64, y0: SVector<f64, N>) -> Self {
        Self {
            h,
            t: t0,
            y: y0,
            fresh: true,
            event_tol: DEFAULT_EVENT_TOL,
            counters: Counters::default(),
        }
    }

    /// Current time (s) and state.
    pub fn state(&self) -> (f64, &SVector<f64, N>) {
        (self.t, &self.y)
    }

    /// Replaces the state.
    pub fn set_state(&mut self, t: f64, y: SVector<f64, N>) {
        self.t = t;
        self.y = y;
        self.fresh = true;
    }

    /// Marks the current point as a fresh start after the system changed (mode switch). RK4 keeps
    /// no derivative between steps, so nothing stale can be reused; this only makes a zero of an
    /// event function at the current point not count, as after [`Self::set_state`].
    pub fn restart(&mut self) {
        self.fresh = true;
    }

    /// The largest step (s).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Changes the largest step (s); checked by the next `advance`.
    pub fn set_step_size(&mut self, h: f64) {
        self.h = h;
    }

    /// Sets the absolute time tolerance on located events (s), default 1e-12; checked by the next
    /// `advance`.
    pub fn set_event_tol(&mut self, tol: f64) {
        self.event_tol = tol;
    }

    /// Integrates until `t_end` (reached exactly) or the first event.
    pub fn advance<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        sys: &mut S,
        events: &E,
        t_end: f64,
    ) -> Result<Stop, IntegrationError> {
        self.validate(t_end)?;
        if t_end == self.t {
            return Ok(Stop::Reached);
        }
        let (t0, span) = (self.t, t_end - self.t);
        // (1 - 1e-9): a span that is a whole number of steps up to round-off takes that number.
        let n = ((span / self.h) * (1.0 - 1e-9)).ceil().max(1.0);
        let h = span / n;
        let n = n as u64;
        let m = events.count();
        let (mut stack_l, mut stack_r) = ([0.0; SMALL_EVENTS], [0.0; SMALL_EVENTS]);
        let (mut heap_l, mut heap_r) = (Vec::new(), Vec::new());
        let mut g_left = scratch(m, &mut stack_l, &mut heap_l);
        events.eval(self.t, &self.y, g_left);
        let mut g_right = scratch(m, &mut stack_r, &mut heap_r);
        g_right.copy_from_slice(g_left);
        for k in 1..=n {
            let t_right = if k == n { t_end } else { t0 + k as f64 * h };
            let mut k1 = SVector::zeros();
            sys.rhs(self.t, &self.y, &mut k1);
            self.counters.rhs_evals += 1;
            let mut path = ReStep {
                sys: &mut *sys,
                t_end,
                t0: self.t,
                y0: self.y,
                k1,
                rhs_evals: 0,
            };
            let y_new = path.at(t_right);
            if !all_finite(&y_new) || !all_finite(&k1) {
                self.counters.rhs_evals += path.rhs_evals;
                return Err(IntegrationError::NonFinite { t: self.t });
            }
            let step = locate::Step {
                t_left: self.t,
                t_right,
                y_right: &y_new,
                g_left,
                fresh: self.fresh,
                tol: self.event_tol,
                samples: 1,
            };
            let found = locate::scan(events, &mut path, &step, g_right);
            self.counters.rhs_evals += path.rhs_evals;
            self.counters.accepted += 1;
            self.fresh = false;
            if let Some(ev) = found {
                self.t = ev.t;
                self.y = ev.y;
                self.fresh = true;
                self.counters.events += 1;
                return Ok(Stop::Event {
                    index: ev.index,
                    t: ev.t,
                });
            }
            self.t = t_right;
            self.y = y_new;
            std::mem::swap(&mut g_left, &mut g_right);
        }
        Ok(Stop::Reached)
    }

    /// Work counters since creation.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    fn validate(&self, t_end: f64) -> Result<(), IntegrationError> {
        if !(self.h > 0.0 && self.h.is_finite()) {
            return Err(IntegrationError::BadInput(format!(
                "fixed step h = {} s must be finite and > 0",
                self.h
            )));
        }
        if !(self.event_tol > 0.0 && self.event_tol.is_finite()) {
            return Err(IntegrationError::BadInput(format!(
                "event_tol = {} s must be finite and > 0",
                self.event_tol
            )));
        }
        if !t_end.is_finite() || t_end < self.t {
            return Err(IntegrationError::BadInput(format!(
                "t_end = {t_end} s is not a finite time at or after the current t = {} s",
                self.t
            )));
        }
        if !(self.t.is_finite() && self.y.iter().all(|v| v.is_finite())) {
            return Err(IntegrationError::NonFinite { t: self.t });
        }
        Ok(())
    }
}

/// Every component is finite (a plain slice loop: this runs once per step).
fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.as_slice().iter().all(|x| x.is_finite())
}
