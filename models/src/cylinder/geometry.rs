//! Frames and kinematics of the cylindrical TRREx (paper §2.2, SPEC §1).
//!
//! # Frames (the reading used throughout the crate)
//!
//! The figure that fixes the frames is missing from the paper; this is the reconstruction.
//!
//! * Ground frame O: origin at the contact point at t = 0; `x` along the ground in the direction
//!   of travel, `y` **into** the ground (normal to it), `k = x × y` into the page. It is
//!   right-handed and planar rotations are positive when they turn `x` toward `y` (clockwise
//!   as drawn with `x` to the right). On a slope the frame is the inclined one; gravity is turned
//!   instead (see [`crate::terrain::Surface::gravity`]).
//! * Chassis frame B: origin at the chassis centre of mass B, which is also the centre of the
//!   rolling circle of radius `Rw`. It is turned by the chassis angle θ from O. B sits at
//!   `(x_B, −Rw)`, the contact point P at `r_P/B = (0, Rw)` (straight down). With ω = θ̇ about
//!   `k`, `v_P = v_B + ω k × r_P/B = v_B − (Rw θ̇, 0)`, so rolling without slip is
//!   `x_B = x_B0 + Rw θ`: θ > 0 rolls toward +x.
//! * Hinges: hinge j sits at `R((j−1)·90°)·(h1, h2)` in the chassis frame (`R(a)` the planar
//!   rotation by `a`). `|h| = 0.359 m` for the prototype, inside the 0.394 m rim.
//! * Leg frame C_j (closed): its `x` axis is the rim tangent at the hinge, `t_j = R(−90°)·ĥ_j`,
//!   pointing back along the rim from the hinge (toward smaller chassis angles); its `y` axis
//!   points from the hinge toward the centre, `−ĥ_j`. The leg's centre of mass is at `(lx, ly)` in
//!   this frame, i.e. at `h_j + lx·t_j − ly·ĥ_j`, a distance `sqrt((|h|−ly)² + lx²)` from B: 0.378
//!   m for leg design A and 0.392 m for B, inside the 0.3937 m circle, as a quarter of the rim
//!   must be. (With `y` toward the centre this frame is left-handed in the ground axes; only its
//!   orientation angle, that of `x`, enters the dynamics.) Leg design C (lead weights at the leg
//!   tips, 0.403 m) and the dissertation's design candidates (lx chosen as a design variable:
//!   0.385 m and 0.447 m against Rw = 0.375 m) put the centre of mass slightly outside the rim in
//!   this reading; the prototype rolls on disks about B (paper §3.1.1), so tip masses beyond the
//!   rim are physical, and nothing in the model needs the centre of mass inside. The alternative
//!   reading (leg `x` along the chord between hinges) puts leg A's centre of mass 0.22 m from B,
//!   far inside a thin quarter shell whose centroid is at 0.9·|h| = 0.32 m, so the tangent reading
//!   is kept. A closed leg spans the rim from its hinge (chassis angle ≈ 20.5° for leg 1) back to
//!   the previous hinge (≈ −69.5°). With all four legs closed their centres of mass are the same
//!   vector turned by 0°, 90°, 180°, 270°, so they sum to zero: the system centre of mass is at B
//!   (the prototype was balanced so; checked in the tests).
//! * Which way the legs point along the rim is the one thing the text cannot fix (a tangent
//!   either way puts the centre of mass inside). It was decided by the dynamics: with the legs
//!   pointing back from their hinges (this reading), a leg opening in the upper half of the rover
//!   throws its centre of mass toward +x while it is still well off the ground, so actuated
//!   rolling goes toward +x with the hinge end of each leg leading — θ̈ ≈ 0.47 rad/s² from a leg
//!   fully off the ground (leg B, γ = 1 rad), against at most 0.41 rad/s² just before the leg
//!   touches down in the other reading (which then rolls best toward −x). The two are mirror
//!   images of one rover; [`Hand::Left`] is the other one.
//! * Leg angle γ_j: **γ ≥ 0 is the opening angle**. A positive (right-handed: `x` toward `y`)
//!   turn of the leg about its hinge moves its free end, which lies at `−90°` along the rim,
//!   outward: opening is a positive turn, and the leg frame is at `φ_j = φ_j0 + γ_j` in the
//!   chassis frame, `φ_j0 = angle(ĥ_j) − 90°`. The sign is kept in [`Geometry::sigma`] (+1); the
//!   mirror image (`Hand::Left`: hinges and centres of mass reflected in the chassis y axis,
//!   legs pointing forward from their hinges and opening with a negative turn) has `sigma = −1`,
//!   which the mirror-symmetry test uses.
//! * Whatever the hinge position, opening a leg by γ moves its centre of mass by
//!   `|(lx, ly)|·2·sin(γ/2)` (a chord of the circle about the hinge), so the drive torque an open
//!   leg produces scales with `mL·|(lx, ly)|·2 sin(γ/2)`.
//!
//! # Kinematics
//!
//! With `ρ_j(γ) = h_j + R(σγ)·d_j` (d_j the closed hinge→CoM arm) in the chassis frame and
//! `J = R(90°)` (the `k ×` operator):
//!
//! * chassis frame: `ρ̇ = σγ̇ J R(σγ) d`, `ρ̈ = σγ̈ J R(σγ) d − γ̇² R(σγ) d`;
//! * ground frame, relative to B: `r = R(θ) ρ`, `v = R(θ)(ρ̇ + θ̇ Jρ)`,
//!   `a = R(θ)(ρ̈ + 2θ̇ Jρ̇ − θ̇² ρ) + θ̈ R(θ) Jρ` — affine in θ̈, returned as the pair
//!   ([`LegState::a_free`], [`LegState::a_per_thddot`]) so the no-slip model can solve for θ̈;
//! * leg body orientation `θ + φ_j0 + σγ_j`, angular velocity `θ̇ + σγ̇_j`, acceleration
//!   `θ̈ + σγ̈_j`.
//!
//! Units: metres, radians, seconds, kilograms throughout.

use crate::params::Rover;
use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};

/// Planar vector (m, m/s, m/s² depending on context).
pub type Vec2 = Vector2<f64>;

/// Rotation matrix `R(a)` turning `x` toward `y` by `a` (rad).
pub fn rot(a: f64) -> Matrix2<f64> {
    let (s, c) = a.sin_cos();
    Matrix2::new(c, -s, s, c)
}

/// `k × v` for `k` normal to the plane (into the page): `(−v_y, v_x)`.
pub fn perp(v: &Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// Planar cross product `a × b` (its `k` component).
pub fn cross(a: &Vec2, b: &Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Prescribed motion of the four legs at one instant: opening angles γ_j (rad, 0 closed, ≥ 0
/// open), rates (rad/s) and accelerations (rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegMotion {
    /// Opening angle γ_j (rad).
    pub gamma: [f64; 4],
    /// γ̇_j (rad/s).
    pub gamma_dot: [f64; 4],
    /// γ̈_j (rad/s²).
    pub gamma_ddot: [f64; 4],
}

impl LegMotion {
    /// All legs held at fixed angles `gamma` (rad).
    pub fn fixed(gamma: [f64; 4]) -> Self {
        Self {
            gamma,
            ..Self::default()
        }
    }
}

/// Which way the legs are built (the rover and its mirror image).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Hand {
    /// The prototype as read here: legs extend from their hinge back along the rim (toward
    /// smaller chassis angles) and open with a positive turn (σ = +1).
    #[default]
    Right,
    /// Mirror image in the chassis y axis (σ = −1).
    Left,
}

/// Kinematic state of one leg's centre of mass relative to B, in the ground frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegState {
    /// Position `r_Cj/B` (m).
    pub r: Vec2,
    /// Velocity of C_j relative to B, `d/dt r_Cj/B` in the ground frame (m/s).
    pub v: Vec2,
    /// Acceleration relative to B at θ̈ = 0 (m/s²).
    pub a_free: Vec2,
    /// Part of the relative acceleration per unit θ̈, `R(θ) J ρ` (m per rad).
    pub a_per_thddot: Vec2,
    /// Leg body orientation in the ground frame (rad).
    pub phi: f64,
    /// Leg angular velocity (rad/s) minus θ̇, i.e. `σγ̇` (rad/s).
    pub omega_rel: f64,
    /// Leg angular acceleration minus θ̈, `σγ̈` (rad/s²).
    pub alpha_rel: f64,
}

impl LegState {
    /// Relative acceleration for a given θ̈ (m/s²).
    pub fn accel(&self, theta_ddot: f64) -> Vec2 {
        self.a_free + self.a_per_thddot * theta_ddot
    }
}

/// Sums over the four legs of their CoM kinematics relative to B in the **chassis** frame
/// ([`Geometry::leg_sums`]); with `ρ_j` the CoM position and `α_j` its acceleration at θ̈ = 0
/// (`ρ̈ + 2θ̇ Jρ̇ − θ̇² ρ`). The part per unit θ̈ is `J ρ_j`, so its sum is `J Σρ` and
/// `ρ × Jρ = |ρ|²`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegSums {
    /// `Σ ρ_j` (m).
    pub rho: Vec2,
    /// `Σ α_j` (m/s²).
    pub a_free: Vec2,
    /// `Σ |ρ_j|²` (m²).
    pub rho_sq: f64,
    /// `Σ ρ_j × α_j` (m²/s²).
    pub rho_cross_a_free: f64,
    /// `Σ γ̈_j` (rad/s²).
    pub gamma_ddot: f64,
}

/// Precomputed geometry and mass properties of one rover.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Rolling radius Rw (m).
    pub rw: f64,
    /// Hinge positions in the chassis frame (m).
    pub hinge: [Vec2; 4],
    /// Closed-leg arm hinge → leg CoM in the chassis frame (m).
    pub arm: [Vec2; 4],
    /// Closed-leg frame orientation φ_j0 in the chassis frame (rad).
    pub phi0: [f64; 4],
    /// Turn of a leg relative to the chassis per unit opening angle: +1 (right hand) or −1.
    pub sigma: f64,
    /// Chassis mass M (kg).
    pub m: f64,
    /// Leg mass mL (kg).
    pub ml: f64,
    /// Chassis inertia about B (kg m²).
    pub izb: f64,
    /// Leg inertia about its CoM (kg m²).
    pub izc: f64,
}

impl Geometry {
    /// Geometry of `rover` built with the given hand.
    pub fn new(rover: &Rover, hand: Hand) -> Self {
        let h = Vec2::new(rover.h1, rover.h2);
        let h_hat = h / h.norm();
        let t = -perp(&h_hat);
        let arm0 = t * rover.lx - h_hat * rover.ly;
        let phi00 = h.y.atan2(h.x) - std::f64::consts::FRAC_PI_2;
        let mut hinge = [Vec2::zeros(); 4];
        let mut arm = [Vec2::zeros(); 4];
        let mut phi0 = [0.0; 4];
        let mirror = Matrix2::new(-1.0, 0.0, 0.0, 1.0);
        for j in 0..4 {
            let q = rot(j as f64 * std::f64::consts::FRAC_PI_2);
            let (hj, aj, pj) = (
                q * h,
                q * arm0,
                phi00 + j as f64 * std::f64::consts::FRAC_PI_2,
            );
            match hand {
                Hand::Right => (hinge[j], arm[j], phi0[j]) = (hj, aj, pj),
                // Reflection x → −x maps a frame angle φ to π − φ; leg j of the mirror image is
                // the reflection of leg j, so its phasing runs the other way (−90° per leg).
                Hand::Left => {
                    (hinge[j], arm[j], phi0[j]) =
                        (mirror * hj, mirror * aj, std::f64::consts::PI - pj)
                }
            }
        }
        let sigma = match hand {
            Hand::Right => 1.0,
            Hand::Left => -1.0,
        };
        Self {
            rw: rover.rw,
            hinge,
            arm,
            phi0,
            sigma,
            m: rover.m,
            ml: rover.ml,
            izb: rover.izb,
            izc: rover.izc,
        }
    }

    /// Total mass M + 4 mL (kg).
    pub fn total_mass(&self) -> f64 {
        self.m + 4.0 * self.ml
    }

    /// Leg j CoM relative to B in the chassis frame for opening angle `gamma` (m).
    pub fn leg_com_chassis(&self, j: usize, gamma: f64) -> Vec2 {
        self.hinge[j] + rot(self.sigma * gamma) * self.arm[j]
    }

    /// Leg j CoM velocity and acceleration relative to B in the chassis frame (m/s, m/s²).
    pub fn leg_com_chassis_rates(&self, j: usize, g: f64, gd: f64, gdd: f64) -> (Vec2, Vec2) {
        let d = rot(self.sigma * g) * self.arm[j];
        let jd = perp(&d);
        (
            jd * (self.sigma * gd),
            jd * (self.sigma * gdd) - d * (gd * gd),
        )
    }

    /// Kinematic state of leg j relative to B in the ground frame for chassis angle `theta`
    /// (rad), rate `omega` (rad/s) and the legs' prescribed motion.
    pub fn leg_state(&self, j: usize, theta: f64, omega: f64, legs: &LegMotion) -> LegState {
        self.leg_state_in(j, &rot(theta), theta, omega, legs)
    }

    /// [`Geometry::leg_state`] with the chassis rotation `q = R(θ)` already computed: the
    /// right-hand side needs all four legs at one θ, so `R(θ)` is built once, and `R(σγ)` once
    /// per leg (the same arithmetic as separate calls, so bit-identical results).
    fn leg_state_in(
        &self,
        j: usize,
        q: &Matrix2<f64>,
        theta: f64,
        omega: f64,
        legs: &LegMotion,
    ) -> LegState {
        let (g, gd, gdd) = (legs.gamma[j], legs.gamma_dot[j], legs.gamma_ddot[j]);
        let d = rot(self.sigma * g) * self.arm[j];
        let rho = self.hinge[j] + d;
        let jd = perp(&d);
        let rho_d = jd * (self.sigma * gd);
        let rho_dd = jd * (self.sigma * gdd) - d * (gd * gd);
        let j_rho = perp(&rho);
        LegState {
            r: q * rho,
            v: q * (rho_d + j_rho * omega),
            a_free: q * (rho_dd + perp(&rho_d) * (2.0 * omega) - rho * (omega * omega)),
            a_per_thddot: q * j_rho,
            phi: theta + self.phi0[j] + self.sigma * g,
            omega_rel: self.sigma * gd,
            alpha_rel: self.sigma * gdd,
        }
    }

    /// All four leg states (see [`Geometry::leg_state`]).
    pub fn leg_states(&self, theta: f64, omega: f64, legs: &LegMotion) -> [LegState; 4] {
        let q = rot(theta);
        std::array::from_fn(|j| self.leg_state_in(j, &q, theta, omega, legs))
    }

    /// The four legs' contributions to the no-slip equations, summed in the chassis frame for
    /// rate `omega` (rad/s) and the legs' prescribed motion (see [`LegSums`]). They do not
    /// depend on θ: the ground-frame sums are these turned by `R(θ)`, and the cross products
    /// are the same in either frame, so the right-hand side needs one rotation instead of one
    /// per leg and vector.
    pub fn leg_sums(&self, omega: f64, legs: &LegMotion) -> LegSums {
        let arms = std::array::from_fn(|j| self.turned_arm(j, legs.gamma[j]));
        self.leg_sums_with_arms(omega, legs, &arms)
    }

    /// Leg j's hinge → CoM arm in the chassis frame at opening angle `gamma`, `R(σγ) d_j` (m).
    pub fn turned_arm(&self, j: usize, gamma: f64) -> Vec2 {
        rot(self.sigma * gamma) * self.arm[j]
    }

    /// [`Geometry::leg_sums`] with the turned arms `arms[j] = turned_arm(j, γ_j)` given (a
    /// caller that sees the same γ_j again, a leg at rest, keeps them and saves the sine and
    /// cosine).
    pub fn leg_sums_with_arms(&self, omega: f64, legs: &LegMotion, arms: &[Vec2; 4]) -> LegSums {
        let mut sums = LegSums::default();
        for (j, &d) in arms.iter().enumerate() {
            let (gd, gdd) = (legs.gamma_dot[j], legs.gamma_ddot[j]);
            let rho = self.hinge[j] + d;
            let jd = perp(&d);
            let rho_d = jd * (self.sigma * gd);
            let rho_dd = jd * (self.sigma * gdd) - d * (gd * gd);
            let a_free = rho_dd + perp(&rho_d) * (2.0 * omega) - rho * (omega * omega);
            sums.rho += rho;
            sums.a_free += a_free;
            sums.rho_sq += rho.norm_squared();
            sums.rho_cross_a_free += cross(&rho, &a_free);
            sums.gamma_ddot += gdd;
        }
        sums
    }

    /// Hinge j relative to B in the ground frame (m).
    pub fn hinge_ground(&self, j: usize, theta: f64) -> Vec2 {
        rot(theta) * self.hinge[j]
    }

    /// System centre of mass relative to B in the chassis frame (m).
    pub fn com_chassis(&self, gamma: &[f64; 4]) -> Vec2 {
        let sum: Vec2 = (0..4).map(|j| self.leg_com_chassis(j, gamma[j])).sum();
        sum * (self.ml / self.total_mass())
    }

    /// Chassis-frame polar angle span `[start, end]` (rad) of leg j's rim when closed: from its
    /// hinge to the neighbouring hinge in the direction the leg extends (ground interference).
    pub fn leg_span_chassis(&self, j: usize) -> (f64, f64) {
        let a = self.hinge[j].y.atan2(self.hinge[j].x);
        let quarter = -self.sigma * std::f64::consts::FRAC_PI_2;
        if quarter > 0.0 {
            (a, a + quarter)
        } else {
            (a + quarter, a)
        }
    }

    /// Position of B in the ground frame for no-slip rolling from `(x_b0, θ=0)` (m).
    pub fn b_position(&self, x_b0: f64, theta: f64) -> Vec2 {
        Vec2::new(x_b0 + self.rw * theta, -self.rw)
    }
}
