//! Spatial (6-D) vector algebra in Featherstone's convention (*Rigid Body Dynamics
//! Algorithms*, 2008, ch. 2): a motion vector is `[ω; v_O]` (angular velocity, then the velocity
//! of the body point at the frame origin O), a force vector `[n_O; f]` (moment about O, then the
//! force), both in the axes of the frame they are expressed in.
//!
//! A [`Xform`] `X = B←A` has the rotation `E` (A axes into B axes) and the position `r` of B's
//! origin in A axes: `X·[ω; v] = [Eω; E(v − r × ω)]` and for forces
//! `X*·[n; f] = [E(n − r × f); E f]`. `X_{C←A} = X_{C←B}·X_{B←A}` ([`Xform::then`]).

use super::pose::skew;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Spatial motion or force vector `[angular; linear]`.
pub type Sv = Vector6<f64>;

/// Angular (first three) part.
pub fn ang(v: &Sv) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// Linear (last three) part.
pub fn lin(v: &Sv) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

/// `[a; b]`.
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
    pub fn identity() -> Self {
        Self {
            e: Matrix3::identity(),
            r: Vector3::zeros(),
        }
    }

    /// The transform to a frame B whose origin is at `r` in A and whose axes are A's turned by
    /// `rot` (the columns of `rot` are B's axes in A): `E = rotᵀ`.
    pub fn from_frame(rot: &Matrix3<f64>, r: &Vector3<f64>) -> Self {
        Self {
            e: rot.transpose(),
            r: *r,
        }
    }

    /// Applies to a motion vector.
    pub fn motion(&self, m: &Sv) -> Sv {
        let w = ang(m);
        let v = lin(m) - self.r.cross(&w);
        sv(&(self.e * w), &(self.e * v))
    }

    /// Applies the force transform `X*` (A → B).
    pub fn force(&self, f: &Sv) -> Sv {
        let fl = lin(f);
        let n = ang(f) - self.r.cross(&fl);
        sv(&(self.e * n), &(self.e * fl))
    }

    /// The inverse motion transform applied to a motion vector in B (B → A).
    pub fn inv_motion(&self, m: &Sv) -> Sv {
        let et = self.e.transpose();
        let w = et * ang(m);
        let v = et * lin(m) + self.r.cross(&w);
        sv(&w, &v)
    }

    /// `Xᵀ` applied to a force in B, giving the force in A (B → A).
    pub fn inv_force(&self, f: &Sv) -> Sv {
        let et = self.e.transpose();
        let fl = et * lin(f);
        let n = et * ang(f) + self.r.cross(&fl);
        sv(&n, &fl)
    }

    /// `X_{C←A} = inner_then_self`: `self` is C←B, `inner` is B←A.
    pub fn then(&self, inner: &Xform) -> Xform {
        // r_{C in A} = r_{B in A} + E_{BA}ᵀ r_{C in B}
        Xform {
            e: self.e * inner.e,
            r: inner.r + inner.e.transpose() * self.r,
        }
    }

    /// The 6×6 motion matrix.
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
pub fn cross_motion(v: &Sv, m: &Sv) -> Sv {
    let (w, vo) = (ang(v), lin(v));
    let (mw, mv) = (ang(m), lin(m));
    sv(&w.cross(&mw), &(w.cross(&mv) + vo.cross(&mw)))
}

/// Force cross product `v ×* f`.
pub fn cross_force(v: &Sv, f: &Sv) -> Sv {
    let (w, vo) = (ang(v), lin(v));
    let (n, fl) = (ang(f), lin(f));
    sv(&(w.cross(&n) + vo.cross(&fl)), &w.cross(&fl))
}

/// Spatial inertia about a frame origin of a body with `mass`, centre `c` and centroidal
/// tensor `ic` (all in that frame): `[I_c + m c×c×ᵀ, m c×; m c×ᵀ, m 1]`.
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

/// `Xᵀ I X` for a spatial inertia `i` in B: the same inertia in A.
pub fn inertia_to_parent(x: &Xform, i: &Matrix6<f64>) -> Matrix6<f64> {
    let m = x.matrix();
    m.transpose() * i * m
}
