//! One free rigid body: its 13-number state and the Newton–Euler equations (the single-body
//! case of the multibody core; the rolling sphere and the tracked vehicle are such bodies).
//!
//! # State
//!
//! `[x, y, z, q0, q1, q2, q3, vx, vy, vz, ωx, ωy, ωz]`: the centre of mass C in the world frame
//! (m), the body orientation (unit quaternion, `q0` the scalar part, body axes into world axes),
//! the velocity of C in world axes (m/s) and the angular velocity in **body** axes (rad/s).
//! Body axes are those in which the tensor `I_C` about C is given (constant there).
//!
//! # Equations
//!
//! ```text
//! ṙ = v,   q̇ = ½ q ⊗ (0, ω) + λ(1 − |q|²) q,   m v̇ = F,   I_C ω̇ = τ_C − ω × (I_C ω)
//! ```
//!
//! with F the resultant force (world axes, N) and τ_C the resultant moment about C (body axes,
//! N m); a force `f` (world) applied at the world point `p` adds `f` to F and `Rᵀ((p − r) × f)`
//! to τ_C ([`Wrench::add_force_at`]). Without forces the kinetic energy
//! `½ m v² + ½ ωᵀ I_C ω` and the world angular momentum `m r × v + R I_C ω` are constants
//! (checked in `models/tests/multibody_body.rs`).

use super::pose::{normalise_quaternion, quaternion_rate, Pose};
use nalgebra::{Matrix3, Quaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Number of numbers in a [`BodyState`] as a flat array.
pub const BODY_STATES: usize = 13;

/// Norm-stabilisation rate of the quaternion in [`FreeBody::derivative`] (1/s).
pub const QUATERNION_LAMBDA: f64 = 10.0;

/// Position, orientation and velocities of one rigid body (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyState {
    /// Placement of the body (centre-of-mass) frame in the world.
    pub pose: Pose,
    /// Velocity of the centre of mass, world axes (m/s).
    pub velocity: Vector3<f64>,
    /// Angular velocity, body axes (rad/s).
    pub omega: Vector3<f64>,
}

impl BodyState {
    /// At rest at `pose`.
    pub fn at_rest(pose: Pose) -> Self {
        Self {
            pose,
            velocity: Vector3::zeros(),
            omega: Vector3::zeros(),
        }
    }

    /// The flat 13-number layout.
    pub fn to_array(&self) -> [f64; BODY_STATES] {
        let p = self.pose.position;
        let q = self.pose.orientation.quaternion();
        let (v, w) = (self.velocity, self.omega);
        [
            p.x, p.y, p.z, q.w, q.i, q.j, q.k, v.x, v.y, v.z, w.x, w.y, w.z,
        ]
    }

    /// From the flat layout (the quaternion is normalised).
    pub fn from_slice(s: &[f64]) -> Self {
        let q = Quaternion::new(s[3], s[4], s[5], s[6]);
        Self {
            pose: Pose::new(Vector3::new(s[0], s[1], s[2]), normalise_quaternion(&q)),
            velocity: Vector3::new(s[7], s[8], s[9]),
            omega: Vector3::new(s[10], s[11], s[12]),
        }
    }

    /// Angular velocity in world axes (rad/s).
    pub fn omega_world(&self) -> Vector3<f64> {
        self.pose.orientation * self.omega
    }

    /// World velocity of the material point now at the world position `p` (m/s).
    pub fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.velocity + self.omega_world().cross(&(p - self.pose.position))
    }
}

/// Resultant force (world axes, N) and moment about the centre of mass (world axes, N m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Resultant force (N, world).
    pub force: Vector3<f64>,
    /// Resultant moment about the centre of mass (N m, world).
    pub moment: Vector3<f64>,
}

impl Wrench {
    /// Adds the force `f` (N, world) applied at the world point `p` of a body whose centre of
    /// mass is at `com` (m).
    pub fn add_force_at(&mut self, f: &Vector3<f64>, p: &Vector3<f64>, com: &Vector3<f64>) {
        self.force += f;
        self.moment += (p - com).cross(f);
    }
}

/// A free rigid body: mass and inertia about its centre of mass, in body axes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FreeBody {
    /// Mass (kg).
    pub mass: f64,
    /// Inertia tensor about the centre of mass, body axes (kg m²).
    pub tensor: Matrix3<f64>,
    /// Its inverse (kg⁻¹ m⁻²).
    tensor_inv: Matrix3<f64>,
}

impl FreeBody {
    /// A body of `mass` (kg) and centroidal `tensor` (kg m², must be invertible; validate user
    /// data with [`super::Inertia::validate`] first). `None` if the tensor is singular.
    pub fn new(mass: f64, tensor: Matrix3<f64>) -> Option<Self> {
        Some(Self {
            mass,
            tensor,
            tensor_inv: tensor.try_inverse()?,
        })
    }

    /// Linear acceleration of C (world, m/s²) and angular acceleration (body axes, rad/s²)
    /// under the `wrench` (world axes, moment about C).
    pub fn accelerations(&self, s: &BodyState, wrench: &Wrench) -> (Vector3<f64>, Vector3<f64>) {
        let tau_body = s.pose.orientation.inverse() * wrench.moment;
        let iw = self.tensor * s.omega;
        let alpha = self.tensor_inv * (tau_body - s.omega.cross(&iw));
        (wrench.force / self.mass, alpha)
    }

    /// Time derivative of the flat state `y` (13 numbers) under `wrench` into `dy`.
    pub fn derivative(&self, y: &[f64], wrench: &Wrench, dy: &mut [f64]) {
        let s = BodyState::from_slice(y);
        let q = Quaternion::new(y[3], y[4], y[5], y[6]);
        let q_dot = quaternion_rate(&q, &s.omega, QUATERNION_LAMBDA);
        let (a, alpha) = self.accelerations(&s, wrench);
        dy[0..3].copy_from_slice(s.velocity.as_slice());
        dy[3..7].copy_from_slice(&[q_dot.w, q_dot.i, q_dot.j, q_dot.k]);
        dy[7..10].copy_from_slice(a.as_slice());
        dy[10..13].copy_from_slice(alpha.as_slice());
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self, s: &BodyState) -> f64 {
        0.5 * self.mass * s.velocity.norm_squared() + 0.5 * s.omega.dot(&(self.tensor * s.omega))
    }

    /// Linear momentum (kg m/s, world).
    pub fn momentum(&self, s: &BodyState) -> Vector3<f64> {
        s.velocity * self.mass
    }

    /// Angular momentum about the world origin (kg m²/s, world axes).
    pub fn angular_momentum(&self, s: &BodyState) -> Vector3<f64> {
        let spin = s.pose.orientation * (self.tensor * s.omega);
        s.pose.position.cross(&(s.velocity * self.mass)) + spin
    }
}
