//! Dormand–Prince 5(4) with dense output and event location (what ode45 is).
//!
//! Method (Dormand & Prince 1980; Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4-II.6, code
//! `DOPRI5`): seven stages, the seventh evaluated at the new point, so it is the first stage of the
//! next step (FSAL, 6 right-hand-side evaluations per accepted step). The solution is advanced with
//! the 5th-order weights; the embedded 4th-order solution gives the error estimate
//!
//! `err = sqrt( (1/N) Σ_i ( e_i / (atol + rtol · max(|y_i|, |y_new,i|)) )² )`,
//!
//! and a step is accepted when `err ≤ 1`. The step size follows Hairer's PI controller
//! (`h_new = h · 0.9 · err^-(0.2 - 0.75β) · err_old^β`, β = 0.04, factor within [0.2, 10]; no growth
//! right after a rejection). The first step comes from Hairer's `HINIT` heuristic.
//!
//! Dense output: Hairer's continuous extension of order 4 (the `CONTD5` coefficients), a quartic
//! in `s = (t - t_old)/h` exact at both ends of the step. Events are located on it by
//! the private `locate` module; the state is then moved to the event time and the FSAL derivative dropped.
//!
//! `advance` never evaluates the right-hand side beyond `t_end`: the last step is shortened to end
//! on `t_end` and the state time is then set to `t_end` itself (bit-exact), not to `t + h`. The
//! end-point stages of that last step are evaluated one ulp before `t_end` (the left limit), so a
//! system with a breakpoint at `t_end` (a leg profile switching phase) is integrated with its
//! branch before the switch; the caller then changes branch and calls [`Dopri5::restart`].
//! `advance_past` is the same loop with two ends: it steps across its target with unshortened
//! steps (the dense output answers for the target) and shortens a step only to land on its limit.

use super::locate::{self, Path};
use super::{
    left_limit, scratch, Counters, EventFunctions, IntegrationError, OdeSystem, Stop, SMALL_EVENTS,
};
use nalgebra::SVector;

/// Tolerances and step limits.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct Dopri5Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step (s).
    pub h_max: f64,
    /// Smallest step before [`IntegrationError::StepUnderflow`] (s).
    pub h_min: f64,
    /// Maximum steps per `advance` call.
    pub max_steps: usize,
    /// Absolute time tolerance on located events (s).
    pub event_tol: f64,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-10,
            h_max: f64::INFINITY,
            h_min: 1e-14,
            max_steps: 1_000_000,
            event_tol: 1e-12,
        }
    }
}

impl Dopri5Options {
    /// Checks that the tolerances and limits make sense; the message names the field.
    pub fn validate(&self) -> Result<(), IntegrationError> {
        let bad = |what: &str| Err(IntegrationError::BadInput(what.to_string()));
        if !(self.rtol >= 0.0 && self.rtol.is_finite()) {
            return bad("rtol must be finite and >= 0");
        }
        if !(self.atol >= 0.0 && self.atol.is_finite()) {
            return bad("atol must be finite and >= 0");
        }
        if self.rtol == 0.0 && self.atol == 0.0 {
            return bad("rtol and atol cannot both be 0");
        }
        if self.rtol != 0.0 && self.rtol < MIN_RTOL {
            return bad("rtol below 10 machine epsilons (2.2e-15) cannot be met in f64");
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return bad("h_max must be > 0");
        }
        if !(self.h_min >= 0.0 && self.h_min < self.h_max) {
            return bad("h_min must be >= 0 and < h_max");
        }
        if self.max_steps == 0 {
            return bad("max_steps must be > 0");
        }
        if !(self.event_tol > 0.0 && self.event_tol.is_finite()) {
            return bad("event_tol must be finite and > 0");
        }
        Ok(())
    }
}

// Butcher tableau of Dormand–Prince 5(4).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error weights: 5th-order minus 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

// Step-size control (Hairer's defaults).
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
/// Smallest meaningful non-zero relative tolerance (Hairer's `10 · uround`).
const MIN_RTOL: f64 = 10.0 * f64::EPSILON;
/// Step shrink factor when a trial step produced non-finite values.
const NON_FINITE_SHRINK: f64 = 0.25;
/// Consecutive non-finite trial steps before giving up with [`IntegrationError::NonFinite`].
const NON_FINITE_TRIES: u32 = 12;

/// The dense-output polynomial of the last accepted step:
/// `y(t) = r0 + s (r1 + (1-s) (r2 + s (r3 + (1-s) r4)))`, `s = (t - t_old)/h`.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct Dense<const N: usize> {
    t_old: f64,
    t_new: f64,
    h: f64,
    r: [SVector<f64, N>; 5],
}

impl<const N: usize> Dense<N> {
    fn eval(&self, t: f64) -> SVector<f64, N> {
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let r = &self.r;
        r[0] + (r[1] + (r[2] + (r[3] + r[4] * s1) * s) * s1) * s
    }
}

impl<const N: usize> Path<N> for &Dense<N> {
    fn at(&mut self, t: f64) -> SVector<f64, N> {
        self.eval(t)
    }
}

/// The stages of one trial step.
struct Trial<const N: usize> {
    y_new: SVector<f64, N>,
    k7: SVector<f64, N>,
    err: f64,
    /// The highest dense-output coefficient, `h Σ d_i k_i`.
    d: SVector<f64, N>,
}

/// Adaptive Dormand–Prince 5(4) integrator with dense output and event location.
/// `Clone + Serialize` so a model's whole state (FMU get/set state) can be copied bit for bit.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Dopri5<const N: usize> {
    opts: Dopri5Options,
    t: f64,
    y: SVector<f64, N>,
    /// Derivative at `(t, y)` from the last step (FSAL); `None` after a reset.
    k1: Option<SVector<f64, N>>,
    /// Proposed next step (s); 0 until the first step size has been chosen.
    h: f64,
    /// Error of the last accepted step (PI controller memory).
    err_old: f64,
    /// The last trial step was rejected (no growth on the next step).
    rejected_last: bool,
    /// The current point is a fresh start (creation, reset, event): zeros of `g` here are ignored.
    fresh: bool,
    /// Sub-intervals per step checked for sign changes of the event functions.
    event_samples: usize,
    dense: Option<Dense<N>>,
    /// The event values at the current point, left by the last `advance_past` that reached its
    /// target (the next call continues from there with the same event functions; see
    /// [`Self::advance_past`]), when `g_here_valid`. The buffer keeps its capacity, so keeping
    /// them allocates nothing per call.
    g_here: Vec<f64>,
    g_here_valid: bool,
    counters: Counters,
}

impl<const N: usize> Dopri5<N> {
    /// A new integrator at `(t0, y0)`. Invalid options are reported by the first `advance`
    /// (see [`Dopri5Options::validate`]).
    pub fn new(opts: Dopri5Options, t0: f64, y0: SVector<f64, N>) -> Self {
        Self {
            opts,
            t: t0,
            y: y0,
            k1: None,
            h: 0.0,
            err_old: 1e-4,
            rejected_last: false,
            fresh: true,
            event_samples: 1,
            dense: None,
            g_here: Vec::new(),
            g_here_valid: false,
            counters: Counters::default(),
        }
    }

    /// Current time (s) and state.
    pub fn state(&self) -> (f64, &SVector<f64, N>) {
        (self.t, &self.y)
    }

    /// The options in use.
    pub fn options(&self) -> &Dopri5Options {
        &self.opts
    }

    /// Replaces the state (after an event reset or an external change) and drops the FSAL
    /// derivative and the dense-output polynomial.
    pub fn set_state(&mut self, t: f64, y: SVector<f64, N>) {
        self.t = t;
        self.y = y;
        self.restart();
    }

    /// Drops cached derivative information after the system itself changed (mode switch) while
    /// the state stays.
    pub fn restart(&mut self) {
        self.k1 = None;
        self.dense = None;
        self.g_here_valid = false;
        self.err_old = 1e-4;
        self.rejected_last = false;
        self.fresh = true;
    }

    /// Checks each step on `samples` equal sub-intervals for sign changes of the event functions
    /// (default 1: endpoints only, as ode45). More samples catch a function that crosses zero
    /// and comes back within one step, at the price of `samples - 1` dense evaluations per step.
    pub fn set_event_samples(&mut self, samples: usize) {
        self.event_samples = samples.max(1);
    }

    /// The proposed size of the next step (s), 0 before the first step.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Proposes the size of the next step (s), e.g. a known good step after a restart. It is
    /// still capped by `h_max` and adapted by the error control.
    pub fn set_step_size(&mut self, h: f64) {
        if h > 0.0 && h.is_finite() {
            self.h = h;
        }
    }

    /// The span `(t_old, t_new)` (s) of the last accepted step, on which [`Self::interpolate`]
    /// works; `None` after a reset. After an event it is the step the event was located in
    /// (the solution of the system before the event, valid up to the event time).
    pub fn dense_span(&self) -> Option<(f64, f64)> {
        self.dense.as_ref().map(|d| (d.t_old, d.t_new))
    }

    /// The solution at `t` on the dense output of the last accepted step, or `None` when `t` is
    /// outside that step or there is none (after a reset).
    pub fn interpolate(&self, t: f64) -> Option<SVector<f64, N>> {
        let d = self.dense.as_ref()?;
        (t >= d.t_old && t <= d.t_new).then(|| d.eval(t))
    }

    /// Integrates until `t_end` (reached exactly) or the first event.
    pub fn advance<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        sys: &mut S,
        events: &E,
        t_end: f64,
    ) -> Result<Stop, IntegrationError> {
        self.run(sys, events, t_end, t_end, false)
    }

    /// Integrates with the method's own steps until the state time is at or past `target`, or
    /// until the first event: the last step is *not* shortened to land on `target` (the dense
    /// output, [`Self::interpolate`], answers for it); it is shortened only to land exactly on
    /// `limit` (≥ `target`), a time the system must not be integrated across (a breakpoint;
    /// `f64::INFINITY` for none), whose end-point stages are evaluated at its left limit as in
    /// [`Self::advance`]. [`Stop::Reached`] means the state time is at or past `target` and not
    /// past `limit`. With `limit == target` this is [`Self::advance`]; [`super::LookAhead`]
    /// builds communication-point answers on it.
    ///
    /// A call that continues where the previous `advance_past` reached its target reuses the
    /// event values that call left at this point instead of evaluating them again: the event
    /// functions must be the same ones (any change of the system or its events goes with
    /// [`Self::restart`], which drops them), as in one long call.
    pub fn advance_past<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        sys: &mut S,
        events: &E,
        target: f64,
        limit: f64,
    ) -> Result<Stop, IntegrationError> {
        if limit.is_nan() || limit < target {
            return Err(IntegrationError::BadInput(format!(
                "limit = {limit} s must not be before the target {target} s"
            )));
        }
        // An unbounded look-ahead still keeps the step arithmetic finite.
        self.run(sys, events, target, limit.min(f64::MAX), true)
    }

    /// The step loop of [`Self::advance`] and [`Self::advance_past`] (`limit ≥ target`);
    /// `continues`: the event values kept from the previous call may be used.
    fn run<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        sys: &mut S,
        events: &E,
        target: f64,
        limit: f64,
        continues: bool,
    ) -> Result<Stop, IntegrationError> {
        self.opts.validate()?;
        if !target.is_finite() || target < self.t {
            return Err(IntegrationError::BadInput(format!(
                "t_end = {target} s is not a finite time at or after the current t = {} s",
                self.t
            )));
        }
        if target == self.t {
            return Ok(Stop::Reached);
        }
        let mut k1 = match self.k1 {
            Some(k) => k,
            None => self.derivative(sys)?,
        };
        if self.h <= 0.0 {
            self.h = self.initial_step(sys, &k1, limit - self.t);
        }
        let m = events.count();
        let (mut stack_l, mut stack_r) = ([0.0; SMALL_EVENTS], [0.0; SMALL_EVENTS]);
        let (mut heap_l, mut heap_r) = (Vec::new(), Vec::new());
        let mut g_left = scratch(m, &mut stack_l, &mut heap_l);
        if continues && self.g_here_valid && self.g_here.len() == m {
            g_left.copy_from_slice(&self.g_here);
        } else {
            events.eval(self.t, &self.y, g_left);
        }
        self.g_here_valid = false;
        let mut g_right = scratch(m, &mut stack_r, &mut heap_r);
        g_right.copy_from_slice(g_left);
        let mut steps = 0usize;
        // Consecutive trial steps with non-finite values (an underflow after them is reported as
        // the non-finite value it is).
        let mut non_finite = 0u32;
        loop {
            if steps >= self.opts.max_steps {
                return Err(IntegrationError::TooManySteps { t: self.t, steps });
            }
            steps += 1;
            let remaining = limit - self.t;
            let mut h = self.h.min(self.opts.h_max);
            let last = self.t + 1.01 * h >= limit || h >= remaining;
            if last {
                h = remaining;
            } else if h < self.opts.h_min.max(16.0 * f64::EPSILON * self.t.abs()) {
                return Err(if non_finite > 0 {
                    IntegrationError::NonFinite { t: self.t }
                } else {
                    IntegrationError::StepUnderflow { t: self.t, h }
                });
            }
            let t_stage_end = if last { left_limit(limit) } else { self.t + h };
            let trial = self.trial(sys, &k1, h, t_stage_end);
            if !trial.err.is_finite() {
                non_finite += 1;
                self.counters.rejected += 1;
                if non_finite >= NON_FINITE_TRIES {
                    return Err(IntegrationError::NonFinite { t: self.t });
                }
                self.h = h * NON_FINITE_SHRINK;
                self.rejected_last = true;
                continue;
            }
            let fac11 = trial.err.powf(EXPO1);
            if trial.err > 1.0 {
                self.counters.rejected += 1;
                self.h = h / (1.0 / FAC_MIN).min(fac11 / SAFETY);
                self.rejected_last = true;
                continue;
            }
            // Accepted.
            non_finite = 0;
            self.counters.accepted += 1;
            let fac =
                (fac11 / self.err_old.powf(BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            let mut h_new = h / fac;
            if self.rejected_last {
                h_new = h_new.min(h);
            }
            if last {
                // A step cut short to land on the limit says nothing against the earlier proposal.
                h_new = h_new.max(self.h.min(self.opts.h_max));
            }
            self.h = h_new.min(self.opts.h_max);
            self.err_old = trial.err.max(1e-4);
            self.rejected_last = false;
            let t_new = if last { limit } else { self.t + h };
            let dense = self.dense_segment(&k1, &trial, t_new, h);
            let step = locate::Step {
                t_left: self.t,
                t_right: t_new,
                y_right: &trial.y_new,
                g_left,
                fresh: self.fresh,
                tol: self.opts.event_tol,
                samples: self.event_samples,
            };
            let found = locate::scan(events, &mut &dense, &step, g_right);
            self.dense = Some(dense);
            self.fresh = false;
            if let Some(ev) = found {
                self.t = ev.t;
                self.y = ev.y;
                self.k1 = None;
                self.fresh = true;
                self.counters.events += 1;
                return Ok(Stop::Event {
                    index: ev.index,
                    t: ev.t,
                });
            }
            self.t = t_new;
            self.y = trial.y_new;
            k1 = trial.k7;
            self.k1 = Some(k1);
            std::mem::swap(&mut g_left, &mut g_right);
            if last || t_new >= target {
                self.g_here.clear();
                self.g_here.extend_from_slice(g_left);
                self.g_here_valid = true;
                return Ok(Stop::Reached);
            }
        }
    }

    /// Work counters since creation.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// `f(t, y)` at the current point, checked for finiteness.
    fn derivative<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
    ) -> Result<SVector<f64, N>, IntegrationError> {
        let mut k = SVector::zeros();
        sys.rhs(self.t, &self.y, &mut k);
        self.counters.rhs_evals += 1;
        if k.iter().chain(self.y.iter()).all(|v| v.is_finite()) && self.t.is_finite() {
            Ok(k)
        } else {
            Err(IntegrationError::NonFinite { t: self.t })
        }
    }

    /// One trial step of size `h` from the current point, the end-point stages evaluated at
    /// `t_stage_end` (`t + h`, or the left limit of `t_end`); `err` is NaN if anything was
    /// non-finite.
    fn trial<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        k1: &SVector<f64, N>,
        h: f64,
        t_stage_end: f64,
    ) -> Trial<N> {
        let (t, y) = (self.t, self.y);
        let mut f = |tt: f64, yy: SVector<f64, N>| {
            let mut k = SVector::zeros();
            sys.rhs(tt, &yy, &mut k);
            k
        };
        let k2 = f(t + C2 * h, y + *k1 * (h * A21));
        let k3 = f(t + C3 * h, y + (*k1 * A31 + k2 * A32) * h);
        let k4 = f(t + C4 * h, y + (*k1 * A41 + k2 * A42 + k3 * A43) * h);
        let k5 = f(
            t + C5 * h,
            y + (*k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h,
        );
        let k6 = f(
            t_stage_end,
            y + (*k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h,
        );
        let y_new = y + (*k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        let k7 = f(t_stage_end, y_new);
        self.counters.rhs_evals += 6;
        let e = (*k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let err = self.error_norm(&e, &y, &y_new, &k7);
        let d = (*k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
        Trial { y_new, k7, err, d }
    }

    /// Hairer's RMS error norm, NaN when any value is non-finite.
    fn error_norm(
        &self,
        e: &SVector<f64, N>,
        y: &SVector<f64, N>,
        y_new: &SVector<f64, N>,
        k7: &SVector<f64, N>,
    ) -> f64 {
        if !(y_new.iter().chain(k7.iter()).all(|v| v.is_finite())) {
            return f64::NAN;
        }
        if N == 0 {
            return 0.0;
        }
        let mut sum = 0.0;
        for i in 0..N {
            let sk = self.opts.atol + self.opts.rtol * y[i].abs().max(y_new[i].abs());
            sum += (e[i] / sk).powi(2);
        }
        (sum / N as f64).sqrt()
    }

    /// The dense-output polynomial of an accepted step.
    fn dense_segment(
        &self,
        k1: &SVector<f64, N>,
        trial: &Trial<N>,
        t_new: f64,
        h: f64,
    ) -> Dense<N> {
        let y_diff = trial.y_new - self.y;
        let bspl = *k1 * h - y_diff;
        Dense {
            t_old: self.t,
            t_new,
            h,
            r: [self.y, y_diff, bspl, y_diff - trial.k7 * h - bspl, trial.d],
        }
    }

    /// Hairer's `HINIT`: a first step from the sizes of `y`, `f` and a finite-difference second
    /// derivative, capped by `h_max` and the span to integrate.
    fn initial_step<S: OdeSystem<N>>(
        &mut self,
        sys: &mut S,
        f0: &SVector<f64, N>,
        span: f64,
    ) -> f64 {
        let sk = |i: usize, y: &SVector<f64, N>| self.opts.atol + self.opts.rtol * y[i].abs();
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..N {
            dnf += (f0[i] / sk(i, &self.y)).powi(2);
            dny += (self.y[i] / sk(i, &self.y)).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(self.opts.h_max).min(span);
        let y1 = self.y + *f0 * h;
        let mut f1 = SVector::zeros();
        // Probe inside the span: at its end the system may already be on its next branch.
        let t_probe = if h >= span {
            left_limit(self.t + span)
        } else {
            self.t + h
        };
        sys.rhs(t_probe, &y1, &mut f1);
        self.counters.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..N {
            der2 += ((f1[i] - f0[i]) / sk(i, &self.y)).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12.is_nan() {
            h
        } else if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / 5.0)
        };
        (100.0 * h)
            .min(h1)
            .min(self.opts.h_max)
            .max(self.opts.h_min)
    }
}
