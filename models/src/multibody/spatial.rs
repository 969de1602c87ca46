//! Spatial (6-D) vector algebra in Featherstone's convention (*Rigid Body Dynamics
//! Algorithms*, 2008, ch. 2): a motion vector is `[ω; v_O]` (angular velocity, then the velocity
//! of the body point at the frame origin O), a force vector `[n_O; f]` (moment about O, then the
//! force), both in the axes of the frame they are expressed in.
//!
//! A [`Xform`] `X = B←A` has the rotation `E` (A axes into B axes) and the position `r` of B's
//! origin in A axes: `X·[ω; v] = [Eω; E(v − r × ω)]` and for forces
//! `X*·[n; f] = [E(n − r × f); E f]`. `X_{C←A} = X_{C←B}·X_{B←A}` ([`Xform::then`]).
//!
//! A rigid-body inertia is kept in the compact form [`RigidInertia`] `(m, h = m c, Ī)` (mass,
//! first moment, rotational inertia about the frame origin) rather than as a 6 × 6 matrix: its
//! product with a motion vector and its change of frame (RBDA §2.13, Table 2.8) cost a few 3 × 3
//! operations instead of 6 × 6 triple products — the composite-rigid-body algorithm does one such
//! change of frame per body per evaluation.

use super::pose::skew;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Spatial motion or force vector `[angular; linear]`.
pub type Sv = Vector6<f64>;

/// Angular (first three) part.
#[inline]
pub fn ang(v: &Sv) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Linear (last three) part.
#[inline]
pub fn lin(v: &Sv) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// `[a; b]`.
#[inline]
pub fn sv(a: &Vector3<f64>, b: &Vector3<f64>) -> Sv {
    Sv::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// Plücker transform B←A (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Xform {
    /// Rotation, A axes into B axes.
    pub e: Matrix3<f64>,
    /// Origin of B in A coordinates (m).
    pub r: Vector3<f64>,
}

impl Xform {
    /// The identity.
    #[inline]
    pub fn identity() -> Self {
        Self {
            e: Matrix3::identity(),
            r: Vector3::zeros(),
        }
    }

    /// The transform to a frame B whose origin is at `r` in A and whose axes are A's turned by
    /// `rot` (the columns of `rot` are B's axes in A): `E = rotᵀ`.
    #[inline]
    pub fn from_frame(rot: &Matrix3<f64>, r: &Vector3<f64>) -> Self {
        Self {
            e: rot.transpose(),
            r: *r,
        }
    }

    /// Applies to a motion vector.
    #[inline]
    pub fn motion(&self, m: &Sv) -> Sv {
        let w = ang(m);
        let v = lin(m) - self.r.cross(&w);
        sv(&(self.e * w), &(self.e * v))
    }

    /// Applies the force transform `X*` (A → B).
    #[inline]
    pub fn force(&self, f: &Sv) -> Sv {
        let fl = lin(f);
        let n = ang(f) - self.r.cross(&fl);
        sv(&(self.e * n), &(self.e * fl))
    }

    /// The inverse motion transform applied to a motion vector in B (B → A).
    #[inline]
    pub fn inv_motion(&self, m: &Sv) -> Sv {
        let et = self.e.transpose();
        let w = et * ang(m);
        let v = et * lin(m) + self.r.cross(&w);
        sv(&w, &v)
    }

    /// `Xᵀ` applied to a force in B, giving the force in A (B → A).
    #[inline]
    pub fn inv_force(&self, f: &Sv) -> Sv {
        let et = self.e.transpose();
        let fl = et * lin(f);
        let n = et * ang(f) + self.r.cross(&fl);
        sv(&n, &fl)
    }

    /// `X_{C←A} = inner_then_self`: `self` is C←B, `inner` is B←A.
    #[inline]
    pub fn then(&self, inner: &Xform) -> Xform {
        // r_{C in A} = r_{B in A} + E_{BA}ᵀ r_{C in B}
        Xform {
            e: self.e * inner.e,
            r: inner.r + inner.e.transpose() * self.r,
        }
    }

    /// The 6×6 motion matrix.
    #[inline]
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let erx = -self.e * skew(&self.r);
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&erx);
        x
    }
}

/// Motion cross product `v ×  m`.
#[inline]
pub fn cross_motion(v: &Sv, m: &Sv) -> Sv {
    let (w, vo) = (ang(v), lin(v));
    let (mw, mv) = (ang(m), lin(m));
    sv(&w.cross(&mw), &(w.cross(&mv) + vo.cross(&mw)))
}

/// Force cross product `v ×* f`.
#[inline]
pub fn cross_force(v: &Sv, f: &Sv) -> Sv {
    let (w, vo) = (ang(v), lin(v));
    let (n, fl) = (ang(f), lin(f));
    sv(&(w.cross(&n) + vo.cross(&fl)), &w.cross(&fl))
}

/// Spatial inertia about a frame origin of a body with `mass`, centre `c` and centroidal
/// tensor `ic` (all in that frame): `[I_c + m c×c×ᵀ, m c×; m c×ᵀ, m 1]`.
#[inline]
pub fn spatial_inertia(mass: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut i = Matrix6::zeros();
    i.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + cx * cx.transpose() * mass));
    i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * mass));
    i.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(cx.transpose() * mass));
    i.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * mass));
    i
}

/// A rigid-body (or composite) spatial inertia about a frame origin O: mass `m`, first moment
/// `h = m c` (c the centre of mass) and rotational inertia `Ī = I_c + m (|c|² 1 − c cᵀ)` about O,
/// all in that frame's axes. As a matrix it is `[Ī, h×; h×ᵀ, m 1]` ([`RigidInertia::matrix`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment `m c` (kg m).
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin (kg m²).
    pub i: Matrix3<f64>,
}

impl RigidInertia {
    /// The inertia of a body of `mass` with centre `c` and centroidal tensor `ic`.
    #[inline]
    pub fn new(mass: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Self {
        let cx = skew(c);
        Self {
            mass,
            h: c * mass,
            i: ic + cx * cx.transpose() * mass,
        }
    }

    /// No mass.
    #[inline]
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            i: Matrix3::zeros(),
        }
    }

    /// The momentum `I·v` of the motion `v = [ω; v_O]`: `[Ī ω + h × v_O; m v_O − h × ω]`.
    #[inline]
    pub fn apply(&self, v: &Sv) -> Sv {
        let (w, vo) = (ang(v), lin(v));
        sv(
            &(self.i * w + self.h.cross(&vo)),
            &(vo * self.mass - self.h.cross(&w)),
        )
    }

    /// The same inertia expressed in A, `Xᵀ I X`, when `self` is in B and `x` is B←A: with
    /// `y = Eᵀ h`, `h_A = y + m r` and `Ī_A = Eᵀ Ī E − r× y× − h_A× r×`.
    #[inline]
    pub fn to_parent(&self, x: &Xform) -> Self {
        let et = x.e.transpose();
        let y = et * self.h;
        let h_a = y + x.r * self.mass;
        let rx = skew(&x.r);
        let i = et * self.i * x.e - rx * skew(&y) - skew(&h_a) * rx;
        Self {
            mass: self.mass,
            h: h_a,
            // Symmetrise against round-off (the exact result is symmetric).
            i: (i + i.transpose()) * 0.5,
        }
    }

    /// The 6 × 6 matrix `[Ī, h×; h×ᵀ, m 1]`.
    #[inline]
    pub fn matrix(&self) -> Matrix6<f64> {
        let hx = skew(&self.h);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.mass));
        m
    }
}

impl std::ops::AddAssign for RigidInertia {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        self.mass += o.mass;
        self.h += o.h;
        self.i += o.i;
    }
}

/// `Xᵀ I X` for a spatial inertia `i` in B: the same inertia in A.
#[inline]
pub fn inertia_to_parent(x: &Xform, i: &Matrix6<f64>) -> Matrix6<f64> {
    let m = x.matrix();
    m.transpose() * i * m
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// The compact change of frame equals the 6 × 6 triple product `Xᵀ I X`, and `apply` the
    /// matrix product.
    #[test]
    fn compact_inertia_matches_the_matrix_form() {
        let ic = Matrix3::new(0.4, 0.02, -0.01, 0.02, 0.6, 0.03, -0.01, 0.03, 0.5);
        let i = RigidInertia::new(3.0, &Vector3::new(0.1, -0.2, 0.05), &ic);
        let rot = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1)
            .to_rotation_matrix()
            .into_inner();
        let x = Xform::from_frame(&rot, &Vector3::new(0.4, 0.1, -0.3));
        let m = x.matrix();
        let expected = m.transpose() * i.matrix() * m;
        assert!((i.to_parent(&x).matrix() - expected).norm() < 1e-12);
        assert!((inertia_to_parent(&x, &i.matrix()) - expected).norm() < 1e-12);
        let v = Sv::new(0.3, -1.0, 0.2, 0.5, 0.7, -0.4);
        assert!((i.apply(&v) - i.matrix() * v).norm() < 1e-12);
    }
}
