//! Fixed-step integrator for stiff penalty models — STUB: signatures fixed by the lead.

use super::{Counters, EventFunctions, IntegrationError, OdeSystem, Stop};
use nalgebra::SVector;

/// Fixed-step integrator (step `h`, s) with the same `advance` semantics as [`super::Dopri5`]:
/// the last step is shortened to land on `t_end`; events are located inside a step.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FixedStep<const N: usize> {
    _todo: (),
    #[serde(skip)]
    _p: std::marker::PhantomData<[f64; N]>,
}

impl<const N: usize> FixedStep<N> {
    /// A new integrator with step `h` (s) at `(t0, y0)`.
    pub fn new(_h: f64, _t0: f64, _y0: SVector<f64, N>) -> Self {
        todo!()
    }
    /// Current time (s) and state.
    pub fn state(&self) -> (f64, &SVector<f64, N>) {
        todo!()
    }
    /// Replaces the state.
    pub fn set_state(&mut self, _t: f64, _y: SVector<f64, N>) {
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
