//! Fixed-step classical RK4 on a state whose size is known only at run time (a multibody model
//! whose bodies and joints come from a file): the same method, step rule and `advance` semantics
//! as [`super::FixedStep`] (equal steps no longer than `h`, landing on `t_end` exactly, the last
//! stage evaluated at `t_end`'s left limit), without events, plus a projection hook.
//!
//! [`DynSystem::project`] runs after every accepted step: a model whose state holds unit
//! quaternions renormalises them there, so the position coordinates stay on their manifold to
//! round-off instead of drifting at the truncation error. All buffers are allocated once, at
//! creation: a step allocates nothing.

use super::{left_limit, Counters, IntegrationError};

/// A first-order ODE system `dy/dt = f(t, y)` with a run-time state size.
pub trait DynSystem {
    /// Number of states.
    fn len(&self) -> usize;
    /// Whether the state is empty (never, for a real model).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Evaluates the right-hand side at `(t, y)` into `dy` (both of length [`DynSystem::len`]).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
    /// Maps a state back onto its manifold after a step (default: nothing).
    fn project(&self, _y: &mut [f64]) {}
}

/// Fixed-step RK4 for a [`DynSystem`] (see the module docs).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Rk4Dyn {
    h: f64,
    t: f64,
    y: Vec<f64>,
    #[serde(skip)]
    k: [Vec<f64>; 4],
    #[serde(skip)]
    tmp: Vec<f64>,
    counters: Counters,
}

impl Rk4Dyn {
    /// A new integrator with largest step `h` (s) at `(t0, y0)`; a step that is not finite and
    /// positive is reported by the first `advance`.
    pub fn new(h: f64, t0: f64, y0: Vec<f64>) -> Self {
        let n = y0.len();
        Self {
            h,
            t: t0,
            y: y0,
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            counters: Counters::default(),
        }
    }

    /// Current time (s) and state.
    pub fn state(&self) -> (f64, &[f64]) {
        (self.t, &self.y)
    }

    /// Replaces the state (same length as before).
    pub fn set_state(&mut self, t: f64, y: &[f64]) {
        self.t = t;
        self.y.clear();
        self.y.extend_from_slice(y);
        self.ensure_buffers();
    }

    /// The largest step (s).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Changes the largest step (s); checked by the next `advance`.
    pub fn set_step_size(&mut self, h: f64) {
        self.h = h;
    }

    /// Work counters since creation.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    fn ensure_buffers(&mut self) {
        let n = self.y.len();
        for k in &mut self.k {
            k.resize(n, 0.0);
        }
        self.tmp.resize(n, 0.0);
    }

    /// Integrates to `t_end` (reached exactly).
    pub fn advance<S: DynSystem>(
        &mut self,
        sys: &mut S,
        t_end: f64,
    ) -> Result<(), IntegrationError> {
        if !(self.h > 0.0 && self.h.is_finite()) {
            return Err(IntegrationError::BadInput(format!(
                "fixed step h = {} s must be finite and > 0",
                self.h
            )));
        }
        if !t_end.is_finite() || t_end < self.t {
            return Err(IntegrationError::BadInput(format!(
                "t_end = {t_end} s is not a finite time at or after the current t = {} s",
                self.t
            )));
        }
        if sys.len() != self.y.len() {
            return Err(IntegrationError::BadInput(format!(
                "system has {} states, integrator {}",
                sys.len(),
                self.y.len()
            )));
        }
        self.ensure_buffers();
        if t_end == self.t {
            return Ok(());
        }
        let (t0, span) = (self.t, t_end - self.t);
        let n = ((span / self.h) * (1.0 - 1e-9)).ceil().max(1.0);
        let h = span / n;
        let n = n as u64;
        for step in 1..=n {
            let t_right = if step == n {
                t_end
            } else {
                t0 + step as f64 * h
            };
            let t_k4 = if step == n {
                left_limit(t_end)
            } else {
                t_right
            };
            let hh = t_right - self.t;
            self.stage(sys, hh, t_k4)?;
            self.t = t_right;
        }
        Ok(())
    }

    /// One RK4 step of length `hh` from the current state; `k4` at `t_k4`.
    fn stage<S: DynSystem>(
        &mut self,
        sys: &mut S,
        hh: f64,
        t_k4: f64,
    ) -> Result<(), IntegrationError> {
        let t = self.t;
        let [k1, k2, k3, k4] = &mut self.k;
        let (y, tmp) = (&mut self.y, &mut self.tmp);
        sys.rhs(t, y, k1);
        axpy(tmp, y, k1, 0.5 * hh);
        sys.rhs(t + 0.5 * hh, tmp, k2);
        axpy(tmp, y, k2, 0.5 * hh);
        sys.rhs(t + 0.5 * hh, tmp, k3);
        axpy(tmp, y, k3, hh);
        sys.rhs(t_k4, tmp, k4);
        self.counters.rhs_evals += 4;
        let w = hh / 6.0;
        for i in 0..y.len() {
            y[i] += w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        if !y.iter().all(|v| v.is_finite()) {
            return Err(IntegrationError::NonFinite { t });
        }
        sys.project(y);
        self.counters.accepted += 1;
        Ok(())
    }
}

/// `out = y + s·k`.
fn axpy(out: &mut [f64], y: &[f64], k: &[f64], s: f64) {
    for ((o, a), b) in out.iter_mut().zip(y).zip(k) {
        *o = a + s * b;
    }
}
