//! The one-DOF no-slip Newton–Euler model of the cylindrical TRREx (paper eqs. 1-10).
//!
//! # Derivation
//!
//! Frames and signs are those of [`super::geometry`]: ground frame with `x` along the ground
//! (direction of travel), `y` into the ground, rotations positive from `x` toward `y`. The
//! chassis angle θ is the only degree of freedom; the leg opening angles γ_j(t) are prescribed
//! with their rates and accelerations. Rolling without slip fixes B at `(x_B, −Rw)` with
//! `x_B = x_B0 + Rw θ`, so `a_B = (Rw θ̈, 0)`; leg CoM accelerations relative to B are affine in
//! θ̈: `a_j = a_j⁰ + θ̈ a_j¹` (geometry module).
//!
//! External forces: gravity `m g⃗` on each body, `g⃗ = g(−sin β, cos β)` (β > 0 uphill toward
//! +x); the ground reaction at the contact point P (`r_P/B = (0, Rw)`), split into normal
//! `(0, −F_N)` (F_N > 0 pushes the rover off the ground) and friction `(F_fr, 0)`; rolling
//! resistance `F_R = (−Crr·tanh(θ̇/θ̇_trig)·F_N, 0)` acting through B (paper §2.4; it enters the
//! force balance but has no moment about B).
//!
//! **Moment about B** (paper eq. 1-9). For any reference point B, moving or not,
//! `Σ M_B = Σ_i (r_i/B × m_i a_i + I_i α_i)` with absolute CoM accelerations `a_i` — this is the
//! paper's eq. 1 with `dh_B/dt` expanded (eq. 3-8): the correction terms `v_B × m_L Σ v_Cj` and
//! the transport terms of eq. 7 are exactly what turns `d/dt h_B` into the sum above when B is not
//! the system centre of mass. The chassis term vanishes (its CoM is B), leaving
//!
//! `−Rw F_fr + m_L Σ r_j × g⃗ = (IzB + 4 IzC) θ̈ + IzC σ Σ γ̈_j + m_L Σ r_j × (a_B + a_j)`   (9)
//!
//! using `r_P × (F_fr, −F_N) = −Rw F_fr`.
//!
//! **Newton for the whole system** (eq. 10): `F_c + F_R + m_tot g⃗ = m_tot a_B + m_L Σ a_j`.
//! Its `y` row gives the normal force first, `F_N = m_tot g_y − m_L Σ a_j,y`, then the `x` row
//! the friction `F_fr = m_tot Rw θ̈ + m_L Σ a_j,x − m_tot g_x + Crr s F_N` (`s = tanh(θ̇/θ̇_trig)`).
//! Both are affine in θ̈ (`F = F⁰ + θ̈ F¹`). Substituting into (9) gives `A θ̈ = b` with
//!
//! * `A = IzB + 4 IzC + Rw F_fr¹ + m_L Σ (r_j × a_j¹ − Rw r_j,y)`,
//! * `b = m_L Σ r_j × g⃗ − Rw F_fr⁰ − IzC σ Σ γ̈_j − m_L Σ r_j × a_j⁰`,
//!
//! where `r_j × a_B = −Rw θ̈ r_j,y`. For closed legs (balanced: `Σ r_j = 0`) this reduces to
//! `(IzB + 4(IzC + mL|r|²) + m_tot Rw²) θ̈ = −m_tot g Rw (sin β + Crr s cos β)`: the inertia about the
//! contact point and a constant coast-down deceleration (tests).
//!
//! `F_N` is used with its sign in `F_R`: while the model is valid `F_N > 0`; a non-positive
//! normal force means lift-off, which the slip monitor reports (ratio = ∞).
//!
//! An independent Lagrange check (generalised coordinates θ, γ_1..γ_4, mass matrix from
//! separately coded Jacobians, exact complex-step derivatives) lives in `tests/cylinder_noslip.rs`
//! and agrees to ~1e-15 (relative) on random states; the test asserts 1e-9.

use super::geometry::{cross, perp, rot, Geometry, LegMotion, Vec2};
use super::sim::{RoverModel, Stepper};
use crate::integrate::{Dopri5, Dopri5Options};
use crate::terrain::Surface;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::cell::Cell;

/// Default θ̇_trigger of the smoothed rolling-resistance sign (rad/s).
pub const THETA_DOT_TRIGGER: f64 = 1e-3;

/// The no-slip model: rover geometry, surface, and the offset of the travel coordinate.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NoSlip {
    /// Rover geometry and masses.
    pub geom: Geometry,
    /// Ground surface.
    pub surface: Surface,
    /// θ̇_trigger of the rolling-resistance sign smoothing (rad/s).
    pub theta_dot_trigger: f64,
    /// `x_B − Rw θ` (m); the driver sets it from the initial state.
    pub x_offset: f64,
    /// Integrator options.
    pub options: Dopri5Options,
    /// The legs' turned arms for the last opening angles seen (a pure memo: not state).
    #[serde(skip)]
    arms: Cell<ArmMemo>,
}

/// `R(σγ_j) d_j` for the last γ_j of each leg: most legs rest at a fixed angle through many
/// right-hand sides, and this saves their sine and cosine. Keyed by the exact angle, so a hit
/// returns exactly what recomputing would.
#[derive(Clone, Copy, Debug)]
struct ArmMemo {
    gamma: [f64; 4],
    arm: [Vec2; 4],
}

impl Default for ArmMemo {
    fn default() -> Self {
        Self {
            gamma: [f64::NAN; 4], // matches no angle
            arm: [Vec2::zeros(); 4],
        }
    }
}

/// Solution of the no-slip equations at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dynamics {
    /// Chassis angular acceleration θ̈ (rad/s²).
    pub theta_ddot: f64,
    /// Normal force F_N (N), positive pushing the rover off the ground.
    pub f_n: f64,
    /// Friction F_fr along +x (N).
    pub f_fr: f64,
    /// Rolling-resistance force along +x (N).
    pub f_rr: f64,
}

impl NoSlip {
    /// A model of `geom` on `surface` with default tolerances (rtol 1e-9, atol 1e-11).
    pub fn new(geom: Geometry, surface: Surface) -> Self {
        Self {
            geom,
            surface,
            theta_dot_trigger: THETA_DOT_TRIGGER,
            x_offset: 0.0,
            options: Dopri5Options {
                rtol: 1e-9,
                atol: 1e-11,
                h_max: 0.05,
                ..Dopri5Options::default()
            },
            arms: Cell::default(),
        }
    }

    /// Solves `A θ̈ = b`, then recovers F_N and F_fr (module docs).
    ///
    /// The leg sums are taken in the chassis frame ([`Geometry::leg_sums`]) and turned once:
    /// `Σ a_j = R(θ) Σα_j`, `Σ a_j¹ = R(θ) J Σρ_j`, `Σ r_j,y = (R(θ) Σρ_j)_y`,
    /// `Σ r_j × a_j¹ = Σ|ρ_j|²`, `Σ r_j × g⃗ = Σρ_j × R(θ)ᵀ g⃗`, `Σ r_j × a_j⁰ = Σ ρ_j × α_j`.
    pub fn dynamics(&self, theta: f64, omega: f64, legs: &LegMotion) -> Dynamics {
        let g = &self.geom;
        let grav = Vec2::from(self.surface.gravity());
        let (ml, m_tot, rw) = (g.ml, g.total_mass(), g.rw);
        let s = self.surface.crr * (omega / self.theta_dot_trigger).tanh();
        let sums = g.leg_sums_with_arms(omega, legs, &self.turned_arms(legs));
        let q = rot(theta);
        let sum_r = q * sums.rho;
        let sum_a0 = q * sums.a_free;
        let sum_a1 = perp(&sum_r);
        let grav_chassis = q.transpose() * grav;
        let n0 = m_tot * grav.y - ml * sum_a0.y;
        let n1 = -ml * sum_a1.y;
        let fr0 = ml * sum_a0.x - m_tot * grav.x + s * n0;
        let fr1 = m_tot * rw + ml * sum_a1.x + s * n1;
        let a = g.izb + 4.0 * g.izc + rw * fr1 + ml * (sums.rho_sq - rw * sum_r.y);
        let b = -rw * fr0 + ml * (cross(&sums.rho, &grav_chassis) - sums.rho_cross_a_free)
            - g.izc * g.sigma * sums.gamma_ddot;
        let theta_ddot = b / a;
        let f_n = n0 + n1 * theta_ddot;
        Dynamics {
            theta_ddot,
            f_n,
            f_fr: fr0 + fr1 * theta_ddot,
            f_rr: -s * f_n,
        }
    }

    /// The legs' turned arms at their current opening angles, from the memo where it holds.
    fn turned_arms(&self, legs: &LegMotion) -> [Vec2; 4] {
        let mut memo = self.arms.get();
        for j in 0..4 {
            let gamma = legs.gamma[j];
            if memo.gamma[j].to_bits() != gamma.to_bits() {
                memo.gamma[j] = gamma;
                memo.arm[j] = self.geom.turned_arm(j, gamma);
            }
        }
        self.arms.set(memo);
        memo.arm
    }

    /// Kinetic energy (J) at `(θ, θ̇)` with the legs' motion.
    pub fn kinetic_energy(&self, theta: f64, omega: f64, legs: &LegMotion) -> f64 {
        let g = &self.geom;
        let v_b = Vec2::new(g.rw * omega, 0.0);
        let mut t = 0.5 * (g.m * v_b.norm_squared() + g.izb * omega * omega);
        for l in g.leg_states(theta, omega, legs) {
            let w = omega + l.omega_rel;
            t += 0.5 * (g.ml * (v_b + l.v).norm_squared() + g.izc * w * w);
        }
        t
    }

    /// Gravitational potential energy (J), zero with B at the ground origin height.
    pub fn potential_energy(&self, theta: f64, legs: &LegMotion) -> f64 {
        let g = &self.geom;
        let grav = Vec2::from(self.surface.gravity());
        let p_b = g.b_position(self.x_offset, theta);
        let sum_r: Vec2 = (0..4).map(|j| g.leg_state(j, theta, 0.0, legs).r).sum();
        -g.total_mass() * grav.dot(&p_b) - g.ml * grav.dot(&sum_r)
    }
}

impl RoverModel<2> for NoSlip {
    fn initial_state(&self, theta: f64, omega: f64, _x: f64, _legs: &LegMotion) -> SVector<f64, 2> {
        SVector::<f64, 2>::new(theta, omega)
    }

    fn rhs(&self, _t: f64, y: &SVector<f64, 2>, legs: &LegMotion, dy: &mut SVector<f64, 2>) {
        dy[0] = y[1];
        dy[1] = self.dynamics(y[0], y[1], legs).theta_ddot;
    }

    fn rhs_with_forces(
        &self,
        _t: f64,
        y: &SVector<f64, 2>,
        legs: &LegMotion,
        dy: &mut SVector<f64, 2>,
    ) -> Option<(f64, f64)> {
        let d = self.dynamics(y[0], y[1], legs);
        dy[0] = y[1];
        dy[1] = d.theta_ddot;
        Some((d.f_n, d.f_fr))
    }

    fn theta_omega_x(&self, y: &SVector<f64, 2>) -> (f64, f64, f64) {
        (y[0], y[1], self.x_offset + self.geom.rw * y[0])
    }

    fn ground_forces(&self, _t: f64, y: &SVector<f64, 2>, legs: &LegMotion) -> (f64, f64) {
        let d = self.dynamics(y[0], y[1], legs);
        (d.f_n, d.f_fr)
    }

    fn energy(&self, y: &SVector<f64, 2>, legs: &LegMotion) -> f64 {
        self.kinetic_energy(y[0], y[1], legs) + self.potential_energy(y[0], legs)
    }

    fn stepper(&self, t0: f64, y0: SVector<f64, 2>) -> Stepper<2> {
        Stepper::Adaptive(Dopri5::new(self.options, t0, y0))
    }
}
