//! The Newton–Euler equations of the spherical TRREx (dissertation eqs. 4.2-4.9): the 13-state
//! chassis model with prescribed leg motion, in its no-slip and slip forms.
//!
//! # State (13 + 2)
//!
//! `y = (r_B, v_B, q, ω, s, φ)`: the chassis centre B in the terrain frame O (m) and its
//! velocity (m/s, O coordinates), the unit quaternion `q = (q0, q1, q2, q3)` (scalar first)
//! turning chassis-frame vectors into O (`C(q)`), the chassis angular velocity ω in chassis
//! coordinates (rad/s) — the dissertation's 13 states — and two quadratures that do not feed
//! back into the dynamics: the distance travelled by B along the terrain `s` (m) and the
//! unwrapped azimuth φ of the contact point about a chosen chassis axis (rad, for the gaits).
//!
//! # Equations (all vectors in chassis coordinates unless marked)
//!
//! Kinematics: `ṙ_B = v_B`, `q̇ = ½ q ⊗ (0, ω)`. Leg kinematics from [`super::geometry`]:
//! `a_j = a_B + ω̇ × ρ_j + b_j` with `b_j = ω × (ω × ρ_j) + 2 ω × ρ̇_j + ρ̈_j` (a_B the inertial
//! acceleration of B).
//!
//! **Newton** for the nine bodies (eq. 4.7), `m_t = M + 8 mL`, `S = Σ ρ_j`:
//! `m_t a_B + mL ω̇ × S = m_t g + F_c + F_R − mL Σ b_j`                                   (L)
//!
//! **Moments about B** (eqs. 4.3-4.6; the chassis's own weight acts at B):
//! `mL S × a_B + I_sys ω̇ = r_P × F_c + mL S × g − ω × I_B ω − Σ_j [I_j(γ̈_j k_j + γ̇_j ω × k_j)
//!   + ω_j × I_j ω_j + mL ρ_j × b_j]`                                                      (A)
//!
//! with `I_sys = I_B + Σ_j (I_j + mL(|ρ_j|² 1 − ρ_j ρ_jᵀ))` and `ω_j = ω + γ̇_j k_j`.
//! `F_c` is the contact force at `r_P = −R n` (n the outward terrain normal), `F_N = n·F_c`;
//! `F_R = −Crr F_N ŝ` is the rolling resistance, acting through B (it enters (L) but not (A),
//! as in the cylinder model), with `ŝ = v_t tanh(|v_t|/v_trig)/|v_t|` the smoothed direction of
//! the chassis velocity along the terrain.
//!
//! **No slip** (eq. 4.9): `v_P = v_B + ω × r_P = 0`; on a plane (n fixed in O) its derivative is
//! `a_B = r_P × ω̇` (plus the stabilisation below). `F_c` is unknown: (L) gives it, its normal
//! part gives `F_N`, so `F_R` too, and (A) becomes a 3×3 linear system for ω̇. Its matrix without
//! rolling resistance is the system inertia about the contact point (symmetric, positive) —
//! checked in the tests. The friction `F_fr = F_c − F_N n` is checked against `mu_s F_N` by the
//! driver.
//!
//! **Slip**: `F_c = F_N (n − mu_k t̂)`, t̂ the unit direction of the contact point's velocity
//! along the terrain (at the onset, when that velocity is still zero, the direction the contact
//! starts to slide in: `t̂ = (v_Pt + ε t̂₀)/|…|` with ε = 1e-7 m/s and t̂₀ the onset direction).
//! The unknowns are `a_B`, ω̇ and `F_N` with `n·a_B = 0`; eliminating `a_B` with (L) and `F_N`
//! with the normal constraint again leaves a 3×3 system for ω̇.
//!
//! **Stabilisation** (Baumgarte, λ = [`STABILISATION`]): the velocity-level constraints drift by
//! integration error only, and are pulled back with `a_B = r_P × ω̇ − 2λ v_P − λ² d n` (no slip)
//! and `n·a_B = −2λ n·v_B − λ² d` (slip), d the gap between the sphere and the terrain. On an
//! exact solution `v_P = 0`, `d = 0` and these terms vanish.
//!
//! An independent formulation (absolute momenta about the terrain origin, complex-step time
//! derivatives, nothing of (L)/(A) reused) is in [`super::momentum`]; the tests hold the two
//! to 1e-10.

use super::geometry::{skew, Geometry, LegMotion, LegPose, LEGS, M3, V3};
use super::ground::ContactSite;
use nalgebra::{Quaternion, SVector, Vector4};
use serde::{Deserialize, Serialize};

/// State size: the 13 chassis states plus the distance and contact-azimuth quadratures.
pub const N: usize = 15;
/// Index of `r_B` (3).
pub const POS: usize = 0;
/// Index of `v_B` (3).
pub const VEL: usize = 3;
/// Index of `q` (4).
pub const QUAT: usize = 6;
/// Index of ω (3).
pub const OMEGA: usize = 10;
/// Index of the distance travelled.
pub const DIST: usize = 13;
/// Index of the contact azimuth about the gait axis.
pub const AZIM: usize = 14;

/// The state vector.
pub type State = SVector<f64, N>;

/// Baumgarte rate λ (1/s) pulling the contact constraints back after integration drift.
pub const STABILISATION: f64 = 5.0;
/// Speed below which the rolling-resistance direction is smoothed, `v_trig` (m/s). The
/// smoothing acts like a viscous damper of time constant `v_trig/(Crr g)` at rest (13 ms on
/// Crr 0.1 under Mars gravity), which sets the explicit integrator's step while the sphere
/// stands still; 5 mm/s keeps that step near 40 ms and is far below any rolling speed studied.
pub const V_TRIGGER: f64 = 5e-3;
/// Seed speed ε (m/s) of the slip direction at the onset of slip.
pub const SLIP_SEED: f64 = 1e-7;

/// Rotation matrix `C(q)` (chassis → terrain frame) of a quaternion `q = (q0, q1, q2, q3)`
/// (scalar first, normalised here).
pub fn rotation(q: &Vector4<f64>) -> M3 {
    crate::multibody::pose::normalise_quaternion(&quaternion(q))
        .to_rotation_matrix()
        .into_inner()
}

/// The state's quaternion `(q0, q1, q2, q3)` as a nalgebra quaternion.
pub fn quaternion(q: &Vector4<f64>) -> Quaternion<f64> {
    Quaternion::new(q[0], q[1], q[2], q[3])
}

/// `q̇ = ½ q ⊗ (0, ω) + λ (1 − |q|²) q` for body rates ω (rad/s), scalar first
/// ([`crate::multibody::pose::quaternion_rate`]).
pub fn quaternion_rate(q: &Vector4<f64>, w: &V3, lambda: f64) -> Vector4<f64> {
    let d = crate::multibody::pose::quaternion_rate(&quaternion(q), w, lambda);
    Vector4::new(d.w, d.i, d.j, d.k)
}

/// Which set of equations holds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ContactMode {
    /// Rolling without slip: the contact point is at rest.
    Stick,
    /// Slipping with kinetic friction; `seed` is the unit direction (terrain frame) in which
    /// the contact point started to slide.
    Slip {
        /// Onset slide direction (unit, terrain frame, along the terrain).
        seed: V3,
    },
}

/// The body-frame quantities of one state that both equation sets share.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// `C(q)`, chassis → terrain.
    pub c: M3,
    /// Outward terrain normal in chassis coordinates.
    pub n: V3,
    /// Contact point relative to B, `−R n` (m).
    pub r_p: V3,
    /// Chassis angular velocity (rad/s).
    pub w: V3,
    /// Velocity of B in chassis coordinates (m/s).
    pub v: V3,
    /// Velocity of the contact point of the shell in chassis coordinates (m/s).
    pub v_p: V3,
    /// Gap between shell and terrain (m).
    pub gap: f64,
}

impl Frame {
    /// The shared quantities at state `y` on `site`, for a sphere of radius `radius`.
    pub fn new(y: &State, site: &ContactSite, radius: f64) -> Self {
        let q: Vector4<f64> = y.fixed_rows::<4>(QUAT).into();
        let c = rotation(&(q / q.norm()));
        let n = c.transpose() * site.normal;
        let r_p = -n * radius;
        let w: V3 = y.fixed_rows::<3>(OMEGA).into();
        let v_o: V3 = y.fixed_rows::<3>(VEL).into();
        let r_o: V3 = y.fixed_rows::<3>(POS).into();
        let v = c.transpose() * v_o;
        Self {
            c,
            n,
            r_p,
            w,
            v,
            v_p: v + w.cross(&r_p),
            gap: site.normal.dot(&(r_o - site.point)) - radius,
        }
    }
}

/// Leg contributions to (L) and (A), summed.
#[derive(Clone, Copy, Debug)]
pub struct LegSums {
    /// `S = Σ ρ_j` (m).
    pub s: V3,
    /// `I_sys` about B (kg m²).
    pub i_sys: M3,
    /// `Σ b_j` (m/s²).
    pub b: V3,
    /// `Σ [I_j(γ̈ k + γ̇ ω × k) + ω_j × I_j ω_j + mL ρ_j × b_j]` (N m).
    pub torque: V3,
}

/// Accelerations and forces at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// `v̇_B` (m/s², terrain frame).
    pub v_dot: V3,
    /// ω̇ (rad/s², chassis frame).
    pub w_dot: V3,
    /// Normal force F_N (N), positive pushing the sphere off the terrain.
    pub f_n: f64,
    /// Friction force along the terrain (N, terrain frame).
    pub f_fr: V3,
    /// Rolling-resistance force (N, terrain frame).
    pub f_rr: V3,
    /// Velocity of the contact point of the shell (m/s, terrain frame).
    pub v_contact: V3,
}

impl Geometry {
    /// The legs' contributions at chassis rate `w` for the poses and leg rates given.
    pub fn leg_sums(&self, w: &V3, poses: &[LegPose; LEGS], legs: &LegMotion) -> LegSums {
        let ml = self.ml;
        let mut s = V3::zeros();
        let mut b_sum = V3::zeros();
        let mut torque = V3::zeros();
        let mut i_sys = self.chassis_inertia;
        for (j, p) in poses.iter().enumerate() {
            let k = self.legs[j].axis;
            let (gd, gdd) = (legs.gamma_dot[j], legs.gamma_ddot[j]);
            let ka = k.cross(&p.arm);
            let rho_d = ka * gd;
            let rho_dd = ka * gdd + k.cross(&ka) * (gd * gd);
            let b = w.cross(&w.cross(&p.rho)) + w.cross(&rho_d) * 2.0 + rho_dd;
            let w_j = w + k * gd;
            s += p.rho;
            b_sum += b;
            i_sys += p.inertia_b;
            torque += p.inertia * (k * gdd + w.cross(&k) * gd)
                + w_j.cross(&(p.inertia * w_j))
                + p.rho.cross(&b) * ml;
        }
        LegSums {
            s,
            i_sys,
            b: b_sum,
            torque,
        }
    }

    /// Accelerations and contact forces at state `y` (frame `f`) with gravity `g_o` (terrain
    /// frame), the legs' poses and motion, under contact mode `mode`. `None` if the 3×3 system
    /// is singular (a degenerate parameter set; never for physical mass properties).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &self,
        f: &Frame,
        g_o: &V3,
        site: &ContactSite,
        poses: &[LegPose; LEGS],
        legs: &LegMotion,
        mode: ContactMode,
        lambda: f64,
    ) -> Option<Solution> {
        let ml = self.ml;
        let mt = self.total_mass();
        let sums = self.leg_sums(&f.w, poses, legs);
        let g = f.c.transpose() * g_o;
        let f_lin = g * mt - sums.b * ml;
        let f_ang = sums.s.cross(&g) * ml - f.w.cross(&(self.chassis_inertia * f.w)) - sums.torque;
        let n = f.n;
        let sx = skew(&sums.s);
        let rpx = skew(&f.r_p);
        let s_hat = rolling_direction(&(f.v - n * n.dot(&f.v)));
        let crr = site.material.crr;
        let (w_dot, a, f_n, f_c) = match mode {
            ContactMode::Stick => {
                let a_s = -f.v_p * (2.0 * lambda) - n * (lambda * lambda * f.gap);
                let k_mat = rpx * mt - sx * ml;
                let k_vec = k_mat.transpose() * n;
                let c = n.dot(&(a_s * mt - f_lin));
                let rps = rpx * s_hat;
                let lhs = sx * rpx * ml + sums.i_sys - rpx * k_mat - rps * k_vec.transpose() * crr;
                let rhs = f_ang - sx * a_s * ml + rpx * (a_s * mt - f_lin) + rps * (crr * c);
                let w_dot = lhs.lu().solve(&rhs)?;
                let a = rpx * w_dot + a_s;
                let f_n = k_vec.dot(&w_dot) + c;
                let f_c = k_mat * w_dot + a_s * mt - f_lin + s_hat * (crr * f_n);
                (w_dot, a, f_n, f_c)
            }
            ContactMode::Slip { seed } => {
                let a_n = -2.0 * lambda * n.dot(&f.v) - lambda * lambda * f.gap;
                let v_pt = f.v_p - n * n.dot(&f.v_p);
                let seed_b = f.c.transpose() * seed;
                let t_hat = (v_pt + seed_b * SLIP_SEED).normalize();
                let e = n - t_hat * site.material.mu_k;
                let e1 = e - s_hat * crr;
                let w_vec = sx.transpose() * n * ml;
                let c0 = mt * a_n - n.dot(&f_lin);
                let u = sx * e1 * (ml / mt) - rpx * e;
                let lhs = sums.i_sys + sx * sx * (ml * ml / mt) - u * w_vec.transpose();
                let rhs = f_ang - sx * f_lin * (ml / mt) - u * c0;
                let w_dot = lhs.lu().solve(&rhs)?;
                let f_n = c0 - w_vec.dot(&w_dot);
                let a = (f_lin + e1 * f_n + sx * w_dot * ml) / mt;
                (w_dot, a, f_n, e * f_n)
            }
        };
        let f_fr = f_c - n * n.dot(&f_c);
        let f_rr = -s_hat * (crr * f_n);
        Some(Solution {
            v_dot: f.c * a,
            w_dot,
            f_n,
            f_fr: f.c * f_fr,
            f_rr: f.c * f_rr,
            v_contact: f.c * f.v_p,
        })
    }
}

/// The smoothed unit direction of a velocity along the terrain: `v tanh(|v|/v_trig)/|v|`,
/// which tends to `v/v_trig` at rest (no division by zero).
pub fn rolling_direction(v_t: &V3) -> V3 {
    let u = v_t.norm() / V_TRIGGER;
    let factor = if u < 1e-8 { 1.0 } else { u.tanh() / u };
    v_t * (factor / V_TRIGGER)
}

/// Rate of the unwrapped azimuth of the contact point about the unit chassis axis `axis`,
/// with `(e1, e2, axis)` right-handed: for `p = r_P/R` and `ṗ = p × ω`,
/// `φ̇ = −ω·a + (p·a)(p1 ω1 + p2 ω2)/(p1² + p2²)` (rad/s). Undefined with the contact on the
/// axis (p1 = p2 = 0); there it returns `−ω·a`.
pub fn azimuth_rate(p: &V3, w: &V3, axes: &[V3; 3]) -> f64 {
    let (e1, e2, a) = (&axes[0], &axes[1], &axes[2]);
    let (p1, p2, pa) = (p.dot(e1), p.dot(e2), p.dot(a));
    let (w1, w2, wa) = (w.dot(e1), w.dot(e2), w.dot(a));
    let h2 = p1 * p1 + p2 * p2;
    if h2 < 1e-12 {
        -wa
    } else {
        -wa + pa * (p1 * w1 + p2 * w2) / h2
    }
}

impl Geometry {
    /// Mechanical energy at state `y` (J): kinetic energy of the nine bodies plus the potential
    /// `−g·Σ m_i r_i` (gravity `g_o`, terrain frame).
    pub fn energy(&self, y: &State, g_o: &V3, legs: &LegMotion) -> f64 {
        let q: Vector4<f64> = y.fixed_rows::<4>(QUAT).into();
        let c = rotation(&(q / q.norm()));
        let r: V3 = y.fixed_rows::<3>(POS).into();
        let v = c.transpose() * V3::from(y.fixed_rows::<3>(VEL));
        let w: V3 = y.fixed_rows::<3>(OMEGA).into();
        let mut t = 0.5 * self.m * v.norm_squared() + 0.5 * w.dot(&(self.chassis_inertia * w));
        let mut s = V3::zeros();
        for j in 0..LEGS {
            let p = self.pose(j, legs.gamma[j]);
            let k = self.legs[j].axis;
            let gd = legs.gamma_dot[j];
            let vj = v + w.cross(&p.rho) + k.cross(&p.arm) * gd;
            let wj = w + k * gd;
            t += 0.5 * self.ml * vj.norm_squared() + 0.5 * wj.dot(&(p.inertia * wj));
            s += p.rho;
        }
        t - g_o.dot(&(r * self.total_mass() + c * s * self.ml))
    }
}
