//! A wheel motor: a servo on the wheel's spin angle that follows a reference turning at the
//! commanded rate, `θ_ref(t) = θ_0 + ω* (t − t_0)`:
//!
//! ```text
//! τ = clamp(K_θ (θ_ref(t) − θ) + K_ω (ω* − ω), ±τ_max)
//! ```
//!
//! The angle term makes a commanded stop a holding brake (a wheel on a slope turns by
//! `τ/K_θ`, not at `τ/K_ω` for ever), and driving it removes the speed loop's steady error.
//! At each control sample the reference is kept within `τ_max/K_θ` of the wheel's angle, so a
//! wheel that slips or stalls at the torque limit does not wind the reference up.
//! Power in: `τ ω`.

use crate::multibody::elements::ForceElement;
use crate::multibody::tree::{Tree, Workspace};

/// The wheel servo (see the module docs).
#[derive(Clone, Debug)]
pub struct WheelMotor {
    /// Position coordinate index of the wheel's joint.
    pub q: usize,
    /// Velocity coordinate index.
    pub v: usize,
    /// Angle gain K_θ (N m/rad).
    pub angle_gain: f64,
    /// Speed gain K_ω (N m s/rad).
    pub speed_gain: f64,
    /// Torque limit (N m).
    pub max_torque: f64,
    /// Reference angle at `t0` (rad).
    pub reference: f64,
    /// Commanded rate ω* (rad/s).
    pub rate: f64,
    /// Start of the segment (s).
    pub t0: f64,
    /// Torque of the last evaluation (N m).
    pub torque: f64,
    last_rate: f64,
}

impl WheelMotor {
    /// On the wheel joint of body `body`, holding angle 0.
    pub fn new(
        tree: &Tree,
        body: usize,
        angle_gain: f64,
        speed_gain: f64,
        max_torque: f64,
    ) -> Self {
        Self {
            q: tree.q_index(body),
            v: tree.v_index(body),
            angle_gain,
            speed_gain,
            max_torque,
            reference: 0.0,
            rate: 0.0,
            t0: 0.0,
            torque: 0.0,
            last_rate: 0.0,
        }
    }

    /// The reference angle at `t` (rad).
    pub fn reference_at(&self, t: f64) -> f64 {
        self.reference + self.rate * (t - self.t0)
    }
}

impl ForceElement for WheelMotor {
    fn apply(&mut self, t: f64, _tree: &Tree, q: &[f64], v: &[f64], ws: &mut Workspace) {
        let (th, w) = (q[self.q], v[self.v]);
        let raw = self.angle_gain * (self.reference_at(t) - th) + self.speed_gain * (self.rate - w);
        self.torque = raw.clamp(-self.max_torque, self.max_torque);
        self.last_rate = w;
        ws.tau[self.v] += self.torque;
    }
    fn power_in(&self) -> f64 {
        self.torque * self.last_rate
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
