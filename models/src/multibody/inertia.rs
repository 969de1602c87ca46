//! Mass properties of a rigid body: mass, centre of mass and the full inertia tensor.
//!
//! The tensor `I_C` is about the centre of mass C, in the body frame, symmetric, with the
//! products of inertia as its off-diagonal entries (`I = ∫ (|r|² 1 − r rᵀ) dm`, so
//! `I_xy = −∫ x y dm`). A physical tensor is positive definite and its principal moments obey
//! the triangle inequality `λ_i + λ_j ≥ λ_k` (equality for a flat plate); [`Inertia::validate`]
//! refuses anything else, naming the field. About another point O of the body (`c = C − O`)
//! the parallel-axis theorem gives `I_O = I_C + m (|c|² 1 − c cᵀ)` ([`Inertia::about`]).

use crate::params::ParamError;
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

/// Mass (kg), centre of mass in the body frame (m) and inertia tensor about it (kg m²).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    /// Mass m (kg), > 0.
    pub mass: f64,
    /// Centre of mass C in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia tensor about C in body axes (kg m²), symmetric positive definite.
    pub tensor: Matrix3<f64>,
}

/// Relative tolerance of the symmetry and triangle-inequality checks.
const TOL: f64 = 1e-9;

impl Inertia {
    /// Mass `mass` at `com` with the tensor `tensor` about it. Not validated: call
    /// [`Inertia::validate`] on data that comes from a user.
    pub fn new(mass: f64, com: Vector3<f64>, tensor: Matrix3<f64>) -> Self {
        Self { mass, com, tensor }
    }

    /// The tensor from its six entries `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` (kg m²).
    pub fn tensor_from([ixx, iyy, izz, ixy, ixz, iyz]: [f64; 6]) -> Matrix3<f64> {
        Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
    }

    /// A solid box of sides `a × b × c` (m, along x, y, z) centred on `com`.
    pub fn solid_box(mass: f64, com: Vector3<f64>, [a, b, c]: [f64; 3]) -> Self {
        let k = mass / 12.0;
        let t = Matrix3::from_diagonal(&Vector3::new(
            k * (b * b + c * c),
            k * (a * a + c * c),
            k * (a * a + b * b),
        ));
        Self::new(mass, com, t)
    }

    /// A solid cylinder of `radius` and `length` (m) with its axis along the body `axis` (0 = x,
    /// 1 = y, 2 = z), centred on `com`.
    pub fn solid_cylinder(
        mass: f64,
        com: Vector3<f64>,
        radius: f64,
        length: f64,
        axis: usize,
    ) -> Self {
        let axial = 0.5 * mass * radius * radius;
        let transverse = mass * (3.0 * radius * radius + length * length) / 12.0;
        let mut d = Vector3::repeat(transverse);
        d[axis] = axial;
        Self::new(mass, com, Matrix3::from_diagonal(&d))
    }

    /// A point mass at `com` (its tensor is zero: only valid inside a composite).
    pub fn point(mass: f64, com: Vector3<f64>) -> Self {
        Self::new(mass, com, Matrix3::zeros())
    }

    /// The principal moments (kg m², ascending).
    pub fn principal_moments(&self) -> Vector3<f64> {
        let mut e = SymmetricEigen::new(self.tensor).eigenvalues;
        e.as_mut_slice().sort_by(f64::total_cmp);
        e
    }

    /// Checks mass, centre and tensor; errors are named `<what>.mass`, `<what>.com`,
    /// `<what>.inertia`.
    pub fn validate(&self, what: &str) -> Result<(), ParamError> {
        let bad = |field: &str, reason: &'static str, value: f64| {
            Err(ParamError::Invalid {
                field: format!("{what}.{field}"),
                reason,
                value,
            })
        };
        if !(self.mass > 0.0 && self.mass.is_finite()) {
            return bad("mass", "must be finite and > 0 kg", self.mass);
        }
        if let Some(v) = self.com.iter().find(|v| !v.is_finite()) {
            return bad("com", "must be finite", *v);
        }
        if let Some(v) = self.tensor.iter().find(|v| !v.is_finite()) {
            return bad("inertia", "must be finite", *v);
        }
        let scale = self.tensor.abs().max().max(f64::MIN_POSITIVE);
        let asym = (self.tensor - self.tensor.transpose()).abs().max();
        if asym > TOL * scale {
            return bad("inertia", "tensor must be symmetric", asym);
        }
        let l = self.principal_moments();
        if l[0].is_nan() || l[0] <= 0.0 {
            return bad(
                "inertia",
                "tensor must be positive definite (smallest principal moment)",
                l[0],
            );
        }
        if l[0] + l[1] < l[2] * (1.0 - TOL) {
            return bad(
                "inertia",
                "principal moments violate the triangle inequality (no body has them): largest",
                l[2],
            );
        }
        Ok(())
    }

    /// Inertia tensor about the body-frame point `o` (kg m², parallel-axis theorem).
    pub fn about(&self, o: &Vector3<f64>) -> Matrix3<f64> {
        let c = self.com - o;
        self.tensor + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * self.mass
    }

    /// The same body seen in a frame turned by `rot` and shifted by `shift`: a body-frame point
    /// `p` is at `rot·p + shift` in the new frame.
    pub fn transformed(&self, rot: &Matrix3<f64>, shift: &Vector3<f64>) -> Self {
        Self::new(
            self.mass,
            rot * self.com + shift,
            rot * self.tensor * rot.transpose(),
        )
    }

    /// Two bodies rigidly joined (both in the same frame): mass, centre and tensor about the
    /// joint centre.
    pub fn combine(&self, other: &Inertia) -> Self {
        let m = self.mass + other.mass;
        let com = (self.com * self.mass + other.com * other.mass) / m;
        Self::new(m, com, self.about(&com) + other.about(&com))
    }
}
