//! The cylinder simulation driver: formulation + leg actuators + controller + monitors.
//!
//! # How a formulation plugs in
//!
//! A formulation (equations of motion on a state `SVector<f64, N>`) implements
//! [`RoverModel<N>`]. The driver owns everything else:
//!
//! 1. At `t` it asks the leg actuators for the prescribed [`LegMotion`] (γ, γ̇, γ̈ of the four
//!    legs; for the relaxed model these are the commanded hinge rest angles and rates) and calls
//!    [`RoverModel::rhs`] with it — the model never sees commands, controllers or events.
//! 2. It reads the chassis angle, rate and travel back through [`RoverModel::theta_omega_x`] to
//!    evaluate the controller's event functions `g_i = θ − θ_target,i` (located in time by the
//!    integrator on its dense output, never by sampling).
//! 3. After each accepted integration segment it calls [`RoverModel::ground_forces`] and
//!    [`RoverModel::energy`] for the outputs and monitors.
//! 4. The model chooses its integrator through [`RoverModel::stepper`] (Dopri5 for the no-slip
//!    model; fixed-step RK4 with a step chosen from the stiffness for a penalty model).
//!
//! The whole `Simulation` (model, integrator with its dense-output state, actuators, controller,
//! monitors, counters) is `Clone + Serialize + Deserialize`, so a clone is a bit-exact snapshot.

use super::geometry::LegMotion;
use crate::integrate::{Dopri5, FixedStep};
use nalgebra::SVector;

/// A formulation of the cylinder's equations of motion on an `N`-dimensional state.
pub trait RoverModel<const N: usize> {
    /// State for chassis angle `theta` (rad), rate `omega` (rad/s), centre travel `x` (m) and the
    /// legs' current motion (the model puts its bodies consistently with the constraints).
    fn initial_state(&self, theta: f64, omega: f64, x: f64, legs: &LegMotion) -> SVector<f64, N>;
    /// `dy/dt` at `(t, y)` for the legs' prescribed motion at `t`.
    fn rhs(&self, t: f64, y: &SVector<f64, N>, legs: &LegMotion, dy: &mut SVector<f64, N>);
    /// Chassis angle θ (rad), rate θ̇ (rad/s) and travel of B along the ground x (m).
    fn theta_omega_x(&self, y: &SVector<f64, N>) -> (f64, f64, f64);
    /// Ground forces `(F_N, F_fr)` (N): normal (positive pushing the rover off the ground) and
    /// tangential friction along +x, at `(t, y)` for the legs' motion.
    fn ground_forces(&self, t: f64, y: &SVector<f64, N>, legs: &LegMotion) -> (f64, f64);
    /// Mechanical energy, kinetic + gravitational potential (J).
    fn energy(&self, y: &SVector<f64, N>, legs: &LegMotion) -> f64;
    /// The leg opening angles actually reached (rad); a rigid model returns the prescribed ones.
    fn leg_angles(&self, _y: &SVector<f64, N>, legs: &LegMotion) -> [f64; 4] {
        legs.gamma
    }
    /// The integrator this formulation wants, started at `(t0, y0)`.
    fn stepper(&self, t0: f64, y0: SVector<f64, N>) -> Stepper<N>;
}

/// The integrator a formulation runs on.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum Stepper<const N: usize> {
    /// Adaptive Dormand–Prince 5(4).
    Adaptive(Dopri5<N>),
    /// Fixed-step path (stiff penalty models).
    Fixed(FixedStep<N>),
}
