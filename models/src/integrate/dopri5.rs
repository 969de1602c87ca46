//! Dormand–Prince 5(4) — STUB: signatures fixed by the lead, bodies to be written.

use super::{Counters, EventFunctions, IntegrationError, OdeSystem, Stop};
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

/// Adaptive Dormand–Prince 5(4) integrator with dense output and event location.
/// `Clone + Serialize` so a model's whole state (FMU get/set state) can be copied bit for bit.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Dopri5<const N: usize> {
    _todo: (),
    #[serde(skip)]
    _p: std::marker::PhantomData<[f64; N]>,
}

impl<const N: usize> Dopri5<N> {
    /// A new integrator at `(t0, y0)`.
    pub fn new(_opts: Dopri5Options, _t0: f64, _y0: SVector<f64, N>) -> Self {
        todo!()
    }
    /// Current time (s) and state.
    pub fn state(&self) -> (f64, &SVector<f64, N>) {
        todo!()
    }
    /// Replaces the state (after an event reset or an external change) and drops the FSAL
    /// derivative and the dense-output polynomial.
    pub fn set_state(&mut self, _t: f64, _y: SVector<f64, N>) {
        todo!()
    }
    /// Drops cached derivative information after the system itself changed (mode switch) while
    /// the state stays.
    pub fn restart(&mut self) {
        todo!()
    }
    /// Integrates until `t_end` (reached exactly) or the first event.
    pub fn advance<S: OdeSystem<N>, E: EventFunctions<N>>(
        &mut self,
        _sys: &mut S,
        _events: &E,
        _t_end: f64,
    ) -> Result<Stop, IntegrationError> {
        todo!()
    }
    /// Work counters since creation.
    pub fn counters(&self) -> Counters {
        todo!()
    }
}
