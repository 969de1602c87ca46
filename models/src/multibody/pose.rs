//! Poses and quaternion kinematics.
//!
//! A [`Pose`] places a body frame B in a reference frame A: a point with B coordinates `p_B` is
//! at `p_A = R·p_B + r` (R from the unit quaternion `q`, r the origin of B in A). Composition:
//! `(A←B)∘(B←C) = (A←C)`.
//!
//! Quaternion kinematics (Hamilton convention, `q = (w, x, y, z)`, `R(q)` rotates B vectors into
//! A): with the angular velocity `ω_B` in body axes, `q̇ = ½ q ⊗ (0, ω_B)`; with it in the
//! reference axes, `q̇ = ½ (0, ω_A) ⊗ q`. The rate keeps `|q|` constant only to first order; an
//! integrator drifts off the unit sphere at its truncation error, so states holding a quaternion
//! are renormalised ([`normalise_quaternion`]) when read and at each communication point, and
//! [`quaternion_rate`] adds the stabilising term `λ (1 − |q|²) q` that pulls the norm back
//! (λ in 1/s; the exact solution, on the sphere, is unaffected).
//!
//! Euler angles for output: Z-Y-X (yaw ψ about z, then pitch θ about the new y, then roll φ
//! about the new x), `R = R_z(ψ) R_y(θ) R_x(φ)`, the x-forward, y-left, z-up convention of
//! ROS REP-103: positive pitch is nose **down**, positive roll lifts the left side.

use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A rigid placement: rotation then translation (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Origin of the body frame in the reference frame (m).
    pub position: Vector3<f64>,
    /// Orientation of the body frame (unit quaternion).
    pub orientation: UnitQuaternion<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::identity()
    }
}

impl Pose {
    /// The identity placement.
    pub fn identity() -> Self {
        Self {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        }
    }

    /// A placement from its parts.
    pub fn new(position: Vector3<f64>, orientation: UnitQuaternion<f64>) -> Self {
        Self {
            position,
            orientation,
        }
    }

    /// A pure translation (m).
    pub fn translation(position: Vector3<f64>) -> Self {
        Self::new(position, UnitQuaternion::identity())
    }

    /// The rotation matrix R (body axes into reference axes).
    pub fn rotation(&self) -> Matrix3<f64> {
        self.orientation.to_rotation_matrix().into_inner()
    }

    /// Reference coordinates of a body point (m).
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.orientation * p + self.position
    }

    /// Reference components of a body vector.
    pub fn transform_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.orientation * v
    }

    /// This placement followed by `inner` (`self ∘ inner`: A←B then B←C gives A←C).
    pub fn compose(&self, inner: &Pose) -> Pose {
        Pose::new(
            self.orientation * inner.position + self.position,
            self.orientation * inner.orientation,
        )
    }

    /// The inverse placement (B←A).
    pub fn inverse(&self) -> Pose {
        let qi = self.orientation.inverse();
        Pose::new(-(qi * self.position), qi)
    }

    /// As an nalgebra isometry.
    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.position), self.orientation)
    }

    /// A point of the body frame as a `Point3` in the reference frame (m).
    pub fn point(&self, p: &Vector3<f64>) -> Point3<f64> {
        Point3::from(self.transform_point(p))
    }
}

/// `q̇ = ½ q ⊗ (0, ω_B) + λ (1 − |q|²) q` for the body-axes angular velocity `omega_body`
/// (rad/s) and stabilisation rate `lambda` (1/s, 0 for none).
pub fn quaternion_rate(
    q: &Quaternion<f64>,
    omega_body: &Vector3<f64>,
    lambda: f64,
) -> Quaternion<f64> {
    let w = Quaternion::from_parts(0.0, *omega_body);
    q * w * 0.5 + q * (lambda * (1.0 - q.norm_squared()))
}

/// `q̇ = ½ (0, ω_A) ⊗ q` for the reference-axes angular velocity `omega_ref` (rad/s).
pub fn quaternion_rate_reference(q: &Quaternion<f64>, omega_ref: &Vector3<f64>) -> Quaternion<f64> {
    Quaternion::from_parts(0.0, *omega_ref) * q * 0.5
}

/// The unit quaternion nearest to `q` (its normalisation); the identity for a zero or
/// non-finite `q`.
pub fn normalise_quaternion(q: &Quaternion<f64>) -> UnitQuaternion<f64> {
    let n = q.norm();
    if n > 0.0 && n.is_finite() {
        UnitQuaternion::new_unchecked(q / n)
    } else {
        UnitQuaternion::identity()
    }
}

/// Exact rotation over a step `dt` (s) at a constant body-axes rate `omega_body` (rad/s):
/// `q(t + dt) = q ⊗ exp(½ ω dt)`.
pub fn rotate_by_body_rate(
    q: &UnitQuaternion<f64>,
    omega_body: &Vector3<f64>,
    dt: f64,
) -> UnitQuaternion<f64> {
    q * UnitQuaternion::from_scaled_axis(omega_body * dt)
}

/// Z-Y-X Euler angles `(roll φ, pitch θ, yaw ψ)` (rad) of an orientation (see the module docs).
pub fn roll_pitch_yaw(q: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    q.euler_angles()
}

/// Z-Y-X Euler angles `(roll, pitch, yaw)` (rad) of a rotation matrix (body axes into world),
/// read straight from its entries (no conversion to a quaternion).
pub fn roll_pitch_yaw_of(rot: &Matrix3<f64>) -> (f64, f64, f64) {
    nalgebra::Rotation3::from_matrix_unchecked(*rot).euler_angles()
}

/// The orientation with Z-Y-X Euler angles `(roll, pitch, yaw)` (rad).
pub fn from_roll_pitch_yaw(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(roll, pitch, yaw)
}

/// Skew-symmetric cross-product matrix `[v]×` with `[v]× u = v × u`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
