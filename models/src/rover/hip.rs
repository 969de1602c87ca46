//! The flexible hip's joint element: a series-elastic actuator on one hip axis. The actuator's
//! output angle `θ_a(t)` moves at a rate set at each control sample (rate- and torque-limited by
//! [`super::sim`]); a spring-damper joins it to the joint:
//!
//! ```text
//! τ = −k (θ − θ_a(t)) − c θ̇,      θ_a(t) = θ_a0 + θ̇_a (t − t0)
//! ```
//!
//! Energy: with `U = ½ k (θ − θ_a)²` stored in the spring, `d(T + V + U)/dt = −k (θ − θ_a) θ̇_a −
//! c θ̇² + …`, so the actuator's power in is `P_in = −k (θ − θ_a) θ̇_a` and the damper dissipates
//! `c θ̇²` — the model's energy balance closes with the hip moving.

use crate::multibody::elements::ForceElement;
use crate::multibody::tree::{Tree, Workspace};

/// A series-elastic actuator on one 1-DOF joint (see the module docs).
#[derive(Clone, Debug)]
pub struct SeriesElasticJoint {
    /// Position coordinate index of the joint.
    pub q: usize,
    /// Velocity coordinate index of the joint.
    pub v: usize,
    /// Spring k (N m/rad).
    pub stiffness: f64,
    /// Damper c (N m s/rad).
    pub damping: f64,
    /// Actuator angle at `t0` (rad).
    pub rest: f64,
    /// Actuator rate (rad/s) from `t0` on.
    pub rate: f64,
    /// Time the segment started (s).
    pub t0: f64,
    last_rest: f64,
    last_power: f64,
    last_diss: f64,
    /// Joint torque of the last evaluation (N m).
    pub torque: f64,
}

impl SeriesElasticJoint {
    /// On the joint of body `body`, the actuator at rest at angle 0.
    pub fn new(tree: &Tree, body: usize, stiffness: f64, damping: f64) -> Self {
        Self {
            q: tree.q_index(body),
            v: tree.v_index(body),
            stiffness,
            damping,
            rest: 0.0,
            rate: 0.0,
            t0: 0.0,
            last_rest: 0.0,
            last_power: 0.0,
            last_diss: 0.0,
            torque: 0.0,
        }
    }

    /// The actuator's angle at `t` (rad).
    pub fn actuator_angle(&self, t: f64) -> f64 {
        self.rest + self.rate * (t - self.t0)
    }
}

impl ForceElement for SeriesElasticJoint {
    fn apply(&mut self, t: f64, _tree: &Tree, q: &[f64], v: &[f64], ws: &mut Workspace) {
        let theta_a = self.actuator_angle(t);
        let (th, w) = (q[self.q], v[self.v]);
        let spring = -self.stiffness * (th - theta_a);
        self.torque = spring - self.damping * w;
        ws.tau[self.v] += self.torque;
        self.last_rest = theta_a;
        self.last_power = spring * self.rate;
        self.last_diss = self.damping * w * w;
    }
    fn potential(&self, _tree: &Tree, q: &[f64], _ws: &Workspace) -> f64 {
        0.5 * self.stiffness * (q[self.q] - self.last_rest).powi(2)
    }
    fn power_in(&self) -> f64 {
        self.last_power
    }
    fn dissipation(&self) -> f64 {
        self.last_diss
    }
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn box_clone(&self) -> Box<dyn ForceElement> {
        Box::new(self.clone())
    }
}
