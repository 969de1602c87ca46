//! The 15-DOF constraint-relaxation model of the cylindrical TRREx (dissertation §3.2.2).
//!
//! # Bodies and state
//!
//! Frames and signs are those of [`super::geometry`]: ground frame with `x` along the ground in
//! the direction of travel, `y` **into** the ground, `k = x × y`, planar rotations positive from
//! `x` toward `y`; gravity `g⃗ = g(−sin β, cos β)` ([`Surface::gravity`]).
//!
//! Five free planar bodies, each with 3 DOF: the chassis (index 0, CoM B, orientation θ) and the
//! legs j = 1..4 (index j, CoM C_j, orientation φ_j). The state is
//!
//! ```text
//! y = [x_B, y_B, θ, x_C1, y_C1, φ_1, …, x_C4, y_C4, φ_4,   (positions, 15)
//!      ẋ_B, ẏ_B, θ̇, ẋ_C1, ẏ_C1, φ̇_1, …, ẋ_C4, ẏ_C4, φ̇_4]  (velocities, 15)
//! ```
//!
//! in the ground frame. Each body obeys Newton–Euler about its own centre of mass,
//! `m a = Σ F`, `I α = Σ M` (eqs. 3.15-3.18; planar, so the inertias are frame-independent).
//!
//! # Hinges (relaxed constraints, [`crate::joint`])
//!
//! Chassis hinge point `H_Bj = r_B + R(θ) h_j`; leg hinge point `H_Cj = r_Cj − R(θ_j') d_j` with
//! `d_j` the closed-leg hinge→CoM arm of the geometry module and `θ_j' = φ_j − φ_j0` (a closed
//! leg at rest has `θ_j' = θ`, so `H_Cj = H_Bj`). The opening angle of the relaxed leg is
//! `γ_j = σ(φ_j − θ − φ_j0)` (σ = +1 for the prototype, [`Geometry::sigma`]: its legs open with a
//! positive turn; the mirror image has σ = −1), its rate
//! `γ̇_j = σ(φ̇_j − θ̇)`. Each hinge is a zero-length linear spring-damper between `H_Bj` and
//! `H_Cj` and a torsional spring-damper with the commanded angle as rest angle,
//! `τ_j = k_t(γ_cmd − γ_j) + c_t(γ̇_cmd − γ̇_j)`; the leg gets `+στ_j`, the chassis `−στ_j`.
//! The linear force `f_j = k d + c ḋ` (`d = H_Bj − H_Cj`) acts on the leg, `−f_j` on the chassis,
//! both at the midpoint of `H_Bj` and `H_Cj`: the pair then has no net moment (the damping part
//! is not along `d`), so internal forces conserve angular momentum exactly; the arms differ from
//! the hinge points by `|d|/2` (≤ 0.05 mm). The
//! commanded γ̇ in the damper makes a moving command track without lag; the commanded γ̈ is not
//! used (the legs' inertia is in the bodies).
//!
//! # Ground contact ([`crate::contact`])
//!
//! The contact surface is the rolling circle of radius `Rw` about B. The prototype rolls on disks
//! about B, and the closed legs are quarters of that circle, so the circle is the rolling surface
//! whatever the legs do; an open leg's rim is not a contact surface here (rolling over an open
//! leg is the ground-interference failure the monitor reports, as in the no-slip model). With the
//! ground `y = 0` (outward normal `n = −y`, tangent `t = +x`) the penetration is
//! `p = Rw + y_B` (B sits at `y_B = −(Rw − p)`), the contact point is `P = (x_B, 0)`, the lever
//! `r_P/B = (0, Rw − p)`, and the slip velocity `v_P,x = ẋ_B − (Rw − p) θ̇`. Forces on the
//! chassis: normal `F_N = max(0, k_c p + c_c ṗ)` along `−y` and friction
//! `F_fr = −μ_s F_N tanh(v_P,x / v_ε)` along `+x` (regularised Coulomb with μ = μ_s, since the
//! no-slip model's surfaces give only μ_s), both at P; rolling resistance
//! `−C_rr |F_N| tanh(ẋ_B / (Rw θ̇_trig))` along `+x` through B (the no-slip model's
//! `tanh(θ̇/θ̇_trig)` with `ẋ_B = Rw θ̇`). The moment of the ground on the chassis about B is
//! `r_P/B × F = −(Rw − p) F_fr`, the no-slip model's `−Rw F_fr` to first order in p.
//!
//! # Stiffness from displacement resolution
//!
//! The dissertation sizes each connection by `k = F_peak/ε` for a required resolution ε and the
//! peak force at the connection, dampers for critical damping, and the ground damping from a
//! coefficient of restitution ([`RelaxedSettings`], defaults in brackets; numbers for the
//! prototype with leg design B on Surface 2, total mass 29.70 kg, weight W = 291.3 N):
//!
//! * ground: the static sink under the weight is the resolution δ_c [10 µm], `k_c = W/δ_c`
//!   (2.91e7 N/m); restitution e [0.2, Chrono's rover-demo value] gives ζ = 0.731 for a contact
//!   that releases at zero force ([`crate::contact::damping_ratio_from_restitution`]) and
//!   `c_c = 2ζ√(k_c m_tot)` (4.30e4 N s/m); bounce mode `√(k_c/m_tot)` = 990 rad/s.
//! * hinge, linear: the peak hinge force is the leg's weight plus its centripetal load at the
//!   design speed Ω_d [4π rad/s, the controller's limiting speed], `F_peak = m_L(g + Ω_d² Rw)`
//!   (102.5 N); resolution ε [0.1 mm] gives `k` = 1.03e6 N/m; the separation mode's effective
//!   mass is the series combination of the two hinge points' effective masses (0.189 kg), so
//!   ω = 2330 rad/s.
//! * hinge, torsional: peak torque `F_peak |d|` (25.3 N m), resolution [0.3 mrad], `k_t` =
//!   8.44e4 N m/rad; the torsional pair turns each body about its own centre of mass fastest,
//!   inertia `IzC·IzB/(IzC + IzB)` (0.0136 kg m²), ω = 2495 rad/s.
//! * hinge damping: ζ [0.7] of both modes. Critical damping (the dissertation's choice) makes
//!   the coupled leg translation–rotation modes overdamped, with real eigenvalues near
//!   `c/m_eff + c_t/IzC` ≈ 1.1e4 1/s that would set the explicit step for no physical benefit;
//!   at 0.7 every hinge mode stays oscillatory and the step is set by the ground friction.
//! * friction: the regularisation makes a first-order mode of rate
//!   `λ_f ≈ μ F_N/(v_ε m_t)` (1/s), `m_t` the effective mass of the contact point
//!   (`1/m_t = 1/m_tot + Rw²/I_sys`). Under a friction demand `F < μF_N` the rim creeps at
//!   `v_ε atanh(F/μF_N)`, which turns the chassis by `∫ v_creep/Rw dt` more than the no-slip
//!   model: the θ difference over a 10 s actuated run scales with v_ε (measured: 6.1e-3 rad at
//!   v_ε = 0.02 m/s, 1.6e-3 at 5e-3, 7.2e-4 at 2e-3, 4.1e-4 at 1e-3). v_ε [1.5 mm/s] keeps
//!   that figure near 3e-4 rad. The law is [`FrictionLaw::LoadLimitedCoulomb`]: above the reference load
//!   `peak_load_factor·W` [1.25 W] the regularisation widens with F_N, so its slope (and λ_f)
//!   is capped and a load peak cannot destabilise the step.
//!
//! # Step
//!
//! Fixed-step RK4 ([`crate::integrate::FixedStep`]). The model is linearised at rest (central
//! differences, balanced, all 30 eigenvalues): each oscillatory mode gets `step_fraction` [0.2]
//! of its period, `h ≤ 0.2·2π/|λ|` (`h|λ|` = 1.26 inside RK4's imaginary-axis limit 2.83),
//! each real (decaying) mode `h ≤ 2.5/(|λ| peak_load_factor)` (real-axis limit 2.785; the
//! friction mode's rate grows with the load up to the reference load). For the prototype the
//! friction mode binds: h = 1.33e-4 s (leg A, Surface 1), 8.2e-5 s (leg B, Surface 2). Halving
//! the step changes θ after a 5 s actuated run by 3e-9 rad: the step is chosen for stability,
//! and accuracy is set by the resolutions. At five steps per period RK4 also damps the stiff
//! hinge and contact modes numerically (2 % amplitude per step at `hω` = 1.26), so start-up
//! ringing dies out within a fraction of a second even with undamped hinges.

use super::geometry::{cross, perp, rot, Geometry, LegMotion, Vec2};
use super::sim::{RoverModel, Stepper};
use crate::contact::{
    circle_on_plane, ContactError, FrictionLaw, GroundContact, NormalLaw, Plane, RollingResistance,
};
use crate::integrate::FixedStep;
use crate::joint::{
    point_effective_mass, reduced, HingeKinematics, HingeSizing, JointCommand, JointError,
    PlanarHinge,
};
use crate::terrain::Surface;
use nalgebra::{Matrix2, SVector};
use serde::{Deserialize, Serialize};

/// Number of states: 5 bodies × 3 DOF × (position, velocity).
pub const STATES: usize = 30;

/// State vector of the relaxed model.
pub type State = SVector<f64, STATES>;

/// Largest `h |λ|` allowed for a real (decaying) mode such as friction (RK4's real-axis
/// stability limit is 2.785).
const REAL_MODE_STEP: f64 = 2.5;

/// Index of the first velocity in the state.
const VEL: usize = 15;

/// Default θ̇_trigger of the rolling-resistance sign smoothing (rad/s); same as the no-slip model.
pub const THETA_DOT_TRIGGER: f64 = super::noslip::THETA_DOT_TRIGGER;

/// Resolutions and laws from which the relaxed model's stiffness, damping and step are derived.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RelaxedSettings {
    /// Static sink of the rolling circle under the rover's weight (m).
    pub contact_resolution: f64,
    /// Coefficient of restitution of the ground contact (-), in (0, 1].
    pub restitution: f64,
    /// Allowed hinge-point separation at the peak hinge force (m).
    pub hinge_resolution: f64,
    /// Allowed leg-angle error at the peak hinge torque (rad).
    pub hinge_angle_resolution: f64,
    /// Damping ratio of the hinge modes (-), 1 = critical.
    pub hinge_zeta: f64,
    /// Design speed Ω_d fixing the peak hinge load (rad/s).
    pub design_speed: f64,
    /// Friction regularisation velocity v_ε (m/s).
    pub friction_velocity: f64,
    /// Reference normal load as a multiple of the weight (-): the friction-mode step limit is
    /// taken at this load, and above it the friction regularisation widens with the load.
    pub peak_load_factor: f64,
    /// θ̇_trigger of the rolling-resistance sign (rad/s).
    pub theta_dot_trigger: f64,
    /// Step as a fraction of the stiffest mode's period (-).
    pub step_fraction: f64,
}

impl Default for RelaxedSettings {
    fn default() -> Self {
        Self {
            contact_resolution: 1e-5,
            restitution: 0.2,
            hinge_resolution: 1e-4,
            hinge_angle_resolution: 3e-4,
            hinge_zeta: 0.7,
            design_speed: 4.0 * std::f64::consts::PI,
            friction_velocity: 1.5e-3,
            peak_load_factor: 1.25,
            theta_dot_trigger: THETA_DOT_TRIGGER,
            step_fraction: 0.2,
        }
    }
}

/// Why a relaxed model could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RelaxedError {
    /// A settings field is out of range.
    #[error("relaxed.{field} = {value} is invalid: {why}")]
    Setting {
        /// Field name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        why: &'static str,
    },
    /// The derived contact law is invalid.
    #[error(transparent)]
    Contact(#[from] ContactError),
    /// The derived hinge is invalid.
    #[error(transparent)]
    Joint(#[from] JointError),
    /// A rover or surface quantity the model needs is out of range.
    #[error("{field} = {value} is invalid for the relaxed model: {why}")]
    Model {
        /// Field name (`rover.IzB`, `surface.g`, …).
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        why: &'static str,
    },
}

/// Checks the rover and surface quantities the relaxed model divides by or sizes from.
fn check_model(geom: &Geometry, surface: &Surface) -> Result<(), RelaxedError> {
    let positive = [
        ("rover.Rw", geom.rw),
        ("rover.M", geom.m),
        ("rover.mL", geom.ml),
        ("rover.IzB", geom.izb),
        ("rover.IzC", geom.izc),
        ("surface.g", surface.g),
    ];
    for (field, value) in positive {
        if !(value.is_finite() && value > 0.0) {
            return Err(RelaxedError::Model {
                field,
                value,
                why: "must be finite and > 0",
            });
        }
    }
    let finite = [
        ("rover.h1", geom.hinge[0].x),
        ("rover.h2", geom.hinge[0].y),
        ("rover.lx", geom.arm[0].x),
        ("rover.ly", geom.arm[0].y),
        ("surface.beta", surface.beta),
    ];
    for (field, value) in finite {
        if !value.is_finite() {
            return Err(RelaxedError::Model {
                field,
                value,
                why: "must be finite",
            });
        }
    }
    Ok(())
}

impl RelaxedSettings {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), RelaxedError> {
        let positive = [
            ("contact_resolution", self.contact_resolution),
            ("hinge_resolution", self.hinge_resolution),
            ("hinge_angle_resolution", self.hinge_angle_resolution),
            ("design_speed", self.design_speed),
            ("friction_velocity", self.friction_velocity),
            ("peak_load_factor", self.peak_load_factor),
            ("theta_dot_trigger", self.theta_dot_trigger),
            ("step_fraction", self.step_fraction),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(RelaxedError::Setting {
                    field,
                    value,
                    why: "must be finite and > 0",
                });
            }
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return Err(RelaxedError::Setting {
                field: "restitution",
                value: self.restitution,
                why: "must be in (0, 1]",
            });
        }
        if !(self.hinge_zeta.is_finite() && self.hinge_zeta >= 0.0) {
            return Err(RelaxedError::Setting {
                field: "hinge_zeta",
                value: self.hinge_zeta,
                why: "must be finite and >= 0",
            });
        }
        Ok(())
    }
}

/// Natural frequencies and rates of the relaxed model's stiff modes, and the step they imply.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Modes {
    /// Ground bounce `√(k_c/m_tot)` (rad/s).
    pub contact: f64,
    /// Hinge separation `√(k/m_eff)` (rad/s).
    pub hinge_linear: f64,
    /// Hinge rotation `√(k_t/I_eff)` (rad/s).
    pub hinge_torsion: f64,
    /// Largest |λ| of the model linearised at rest (1/s).
    pub spectral_radius: f64,
    /// Friction-mode decay rate λ_f at the peak normal load (1/s).
    pub friction_rate: f64,
    /// The RK4 step (s).
    pub step: f64,
}

/// The constraint-relaxation model: geometry, surface, derived contact and hinge laws, step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Relaxed {
    /// Rover geometry and masses.
    pub geom: Geometry,
    /// Ground surface.
    pub surface: Surface,
    /// The settings the laws were derived from.
    pub settings: RelaxedSettings,
    /// Ground contact of the rolling circle.
    pub contact: GroundContact,
    /// The four (identical) hinges.
    pub hinge: PlanarHinge,
    /// Stiff modes and the step.
    pub modes: Modes,
    /// The ground plane in the ground frame.
    plane: Plane,
    /// Gravity in the ground frame (m/s²).
    gravity: Vec2,
}

/// Position and velocity of one body.
#[derive(Clone, Copy, Debug)]
struct Body {
    r: Vec2,
    phi: f64,
    v: Vec2,
    w: f64,
}

fn body(y: &State, b: usize) -> Body {
    let i = 3 * b;
    Body {
        r: Vec2::new(y[i], y[i + 1]),
        phi: y[i + 2],
        v: Vec2::new(y[VEL + i], y[VEL + i + 1]),
        w: y[VEL + i + 2],
    }
}

fn put_body(y: &mut State, b: usize, r: Vec2, phi: f64, v: Vec2, w: f64) {
    let i = 3 * b;
    y[i] = r.x;
    y[i + 1] = r.y;
    y[i + 2] = phi;
    y[VEL + i] = v.x;
    y[VEL + i + 1] = v.y;
    y[VEL + i + 2] = w;
}

/// Ground forces on the chassis at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ground {
    /// Normal force F_N (N), positive pushing the rover off the ground.
    pub f_n: f64,
    /// Friction along +x (N), at the contact point.
    pub f_fr: f64,
    /// Rolling resistance along +x (N), through B.
    pub f_rr: f64,
    /// Penetration of the rolling circle (m), ≤ 0 out of contact.
    pub penetration: f64,
    /// Slip velocity of the rim point at the contact along +x (m/s).
    pub slip_velocity: f64,
}

impl Relaxed {
    /// The model of `geom` on `surface`, laws and step derived from `settings`.
    pub fn new(
        geom: Geometry,
        surface: Surface,
        settings: RelaxedSettings,
    ) -> Result<Self, RelaxedError> {
        settings.validate()?;
        check_model(&geom, &surface)?;
        let m_tot = geom.total_mass();
        let weight = m_tot * surface.g;
        let normal = NormalLaw::from_resolution(
            weight,
            settings.contact_resolution,
            settings.restitution,
            m_tot,
        )?;
        let contact = GroundContact {
            normal,
            friction: FrictionLaw::LoadLimitedCoulomb {
                mu: surface.mu_s,
                v_eps: settings.friction_velocity,
                f_ref: settings.peak_load_factor * weight,
            },
            rolling: RollingResistance {
                crr: surface.crr,
                v_trigger: geom.rw * settings.theta_dot_trigger,
            },
        };
        contact.validate()?;
        let arm = geom.arm[0];
        let (m_sep, i_rel) = hinge_mode_inertia(&geom);
        let peak_force = geom.ml * (surface.g + settings.design_speed.powi(2) * geom.rw);
        let hinge = PlanarHinge::from_sizing(&HingeSizing {
            peak_force,
            resolution: settings.hinge_resolution,
            peak_torque: peak_force * arm.norm(),
            angle_resolution: settings.hinge_angle_resolution,
            mass: m_sep,
            inertia: i_rel,
            zeta: settings.hinge_zeta,
        })?;
        let mut model = Self {
            geom,
            surface,
            settings,
            contact,
            hinge,
            modes: Modes::default(),
            plane: Plane::ground_y_down(),
            gravity: Vec2::from(surface.gravity()),
        };
        model.modes = modes(&model, weight)?;
        Ok(model)
    }

    /// The RK4 step (s).
    pub fn step(&self) -> f64 {
        self.modes.step
    }

    /// Relative kinematics of hinge j, with the hinge points' arms from the chassis CoM and the
    /// leg CoM (ground frame, m); `q_chassis` is `R(θ)`.
    fn hinge_kinematics(
        &self,
        j: usize,
        chassis: &Body,
        q_chassis: &Matrix2<f64>,
        leg: &Body,
    ) -> (HingeKinematics, Vec2, Vec2) {
        let g = &self.geom;
        let a_b = q_chassis * g.hinge[j];
        let a_c = -(rot(leg.phi - g.phi0[j]) * g.arm[j]);
        let kin = HingeKinematics {
            separation: (chassis.r + a_b) - (leg.r + a_c),
            separation_rate: (chassis.v + perp(&a_b) * chassis.w) - (leg.v + perp(&a_c) * leg.w),
            angle: g.sigma * (leg.phi - chassis.phi - g.phi0[j]),
            rate: g.sigma * (leg.w - chassis.w),
            sign: g.sigma,
        };
        (kin, a_b, a_c)
    }

    /// Kinematics of all four hinges in state `y`.
    fn hinges(&self, y: &State) -> [(HingeKinematics, Vec2, Vec2); 4] {
        let c = body(y, 0);
        let q = rot(c.phi);
        std::array::from_fn(|j| self.hinge_kinematics(j, &c, &q, &body(y, j + 1)))
    }

    /// Ground forces on the chassis for state `y`.
    pub fn ground(&self, y: &State) -> Ground {
        let c = body(y, 0);
        let kin = circle_on_plane(&self.plane, &c.r, &c.v, c.w, self.geom.rw);
        let f = self.contact.forces(&self.plane, kin.as_ref());
        Ground {
            f_n: f.normal,
            f_fr: f.friction,
            f_rr: f.rolling,
            penetration: self.geom.rw - self.plane.height(&c.r),
            slip_velocity: kin.map_or(0.0, |k| k.slip_velocity),
        }
    }

    /// Leg opening angles γ_j (rad) and rates γ̇_j (rad/s) of the relaxed legs.
    pub fn leg_motion(&self, y: &State) -> ([f64; 4], [f64; 4]) {
        let c = body(y, 0);
        let sigma = self.geom.sigma;
        let mut gamma = [0.0; 4];
        let mut rate = [0.0; 4];
        for j in 0..4 {
            let l = body(y, j + 1);
            gamma[j] = sigma * (l.phi - c.phi - self.geom.phi0[j]);
            rate[j] = sigma * (l.w - c.w);
        }
        (gamma, rate)
    }

    /// Largest hinge-point separation (m) in state `y`.
    pub fn max_hinge_separation(&self, y: &State) -> f64 {
        self.hinges(y)
            .iter()
            .map(|h| h.0.separation.norm())
            .fold(0.0, f64::max)
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self, y: &State) -> f64 {
        (0..5)
            .map(|b| {
                let s = body(y, b);
                let (m, i) = self.mass_inertia(b);
                0.5 * (m * s.v.norm_squared() + i * s.w * s.w)
            })
            .sum()
    }

    /// Gravitational potential energy (J), zero with every CoM at the ground origin (the no-slip
    /// model's reference).
    pub fn gravity_potential(&self, y: &State) -> f64 {
        let g = Vec2::from(self.surface.gravity());
        (0..5)
            .map(|b| -self.mass_inertia(b).0 * g.dot(&body(y, b).r))
            .sum()
    }

    /// Elastic energy in the ground contact and the hinges for the commanded leg angles (J).
    pub fn elastic_energy(&self, y: &State, legs: &LegMotion) -> f64 {
        let c = body(y, 0);
        let ground = self
            .contact
            .normal
            .potential(self.geom.rw - self.plane.height(&c.r));
        let hinges: f64 = self
            .hinges(y)
            .iter()
            .enumerate()
            .map(|(j, h)| self.hinge.potential(&h.0, &command(legs, j)))
            .sum();
        ground + hinges
    }

    /// Total linear momentum (kg m/s) and angular momentum about the ground origin (kg m²/s).
    pub fn momentum(&self, y: &State) -> (Vec2, f64) {
        (0..5).fold((Vec2::zeros(), 0.0), |(p, h), b| {
            let s = body(y, b);
            let (m, i) = self.mass_inertia(b);
            (p + s.v * m, h + m * cross(&s.r, &s.v) + i * s.w)
        })
    }

    fn mass_inertia(&self, b: usize) -> (f64, f64) {
        if b == 0 {
            (self.geom.m, self.geom.izb)
        } else {
            (self.geom.ml, self.geom.izc)
        }
    }

    /// Right-hand side with the ground and gravity optionally switched off (free-flight checks).
    pub fn rhs_with(&self, y: &State, legs: &LegMotion, env: Environment, dy: &mut State) {
        let mut force = [Vec2::zeros(); 5];
        let mut moment = [0.0; 5];
        if env.gravity {
            for (b, f) in force.iter_mut().enumerate() {
                *f = self.gravity * self.mass_inertia(b).0;
            }
        }
        let c = body(y, 0);
        for (j, (kin, a_b, a_c)) in self.hinges(y).iter().enumerate() {
            let leg = body(y, j + 1);
            let load = self.hinge.load(kin, &command(legs, j));
            // Both bodies take the force at the midpoint of their hinge points, so the pair has
            // no net moment and angular momentum is conserved exactly (the damping part of the
            // force is not along the separation).
            let mid = 0.5 * (c.r + a_b + leg.r + a_c);
            force[j + 1] += load.force;
            moment[j + 1] += cross(&(mid - leg.r), &load.force) + load.moment;
            force[0] -= load.force;
            moment[0] -= cross(&(mid - c.r), &load.force) + load.moment;
        }
        if env.ground {
            let kin = circle_on_plane(&self.plane, &c.r, &c.v, c.w, self.geom.rw);
            let f = self.contact.forces(&self.plane, kin.as_ref());
            force[0] += f.at_point + f.at_centre;
            moment[0] += f.moment;
        }
        for b in 0..5 {
            let i = 3 * b;
            let (m, inertia) = self.mass_inertia(b);
            dy[i] = y[VEL + i];
            dy[i + 1] = y[VEL + i + 1];
            dy[i + 2] = y[VEL + i + 2];
            dy[VEL + i] = force[b].x / m;
            dy[VEL + i + 1] = force[b].y / m;
            dy[VEL + i + 2] = moment[b] / inertia;
        }
    }
}

/// Which external effects act (both on in normal use).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Environment {
    /// Gravity acts on every body.
    pub gravity: bool,
    /// The ground contact acts on the rolling circle.
    pub ground: bool,
}

impl Environment {
    /// Gravity and ground.
    pub const FULL: Self = Self {
        gravity: true,
        ground: true,
    };
    /// Neither: free flight in empty space.
    pub const FREE: Self = Self {
        gravity: false,
        ground: false,
    };
}

fn command(legs: &LegMotion, j: usize) -> JointCommand {
    JointCommand {
        angle: legs.gamma[j],
        rate: legs.gamma_dot[j],
    }
}

/// Effective mass of the hinge separation mode (kg) and the inertia the torsional damper sees
/// at high frequency (kg m²), for closed legs (module docs).
fn hinge_mode_inertia(geom: &Geometry) -> (f64, f64) {
    let arm = geom.arm[0];
    let m_leg_point = point_effective_mass(geom.ml, geom.izc, &arm);
    let m_chassis_point = point_effective_mass(geom.m, geom.izb, &geom.hinge[0]);
    (
        reduced(m_leg_point, m_chassis_point),
        reduced(geom.izc, geom.izb),
    )
}

/// Eigenvalues `(re, im)` (1/s) of the Jacobian of `model`'s right-hand side at state `y` with
/// the legs held at `legs`: its modes, whose sizes fix the RK4 step.
///
/// The Jacobian is taken by central differences; it is balanced before the eigenvalue solve by
/// scaling each coordinate with `√m` (mass-normalised) and positions further by a reference
/// frequency, so the position→velocity block (ones) and the velocity→acceleration block (`k/m`,
/// up to 1e7) are of one size.
fn spectrum(model: &Relaxed, y: &State, legs: &LegMotion) -> Vec<(f64, f64)> {
    let mass: [f64; 15] = std::array::from_fn(|i| {
        let (m, inertia) = model.mass_inertia(i / 3);
        if i % 3 == 2 {
            inertia
        } else {
            m
        }
    });
    let mut jac = nalgebra::DMatrix::<f64>::zeros(30, 30);
    let (mut f_plus, mut f_minus) = (State::zeros(), State::zeros());
    for col in 0..30 {
        let eps = if col < VEL { 1e-9 } else { 1e-7 };
        let (mut y_plus, mut y_minus) = (*y, *y);
        y_plus[col] += eps;
        y_minus[col] -= eps;
        model.rhs_with(&y_plus, legs, Environment::FULL, &mut f_plus);
        model.rhs_with(&y_minus, legs, Environment::FULL, &mut f_minus);
        for row in 0..30 {
            jac[(row, col)] = (f_plus[row] - f_minus[row]) / (2.0 * eps);
        }
    }
    // Similarity transform z = S y, S = diag(w √m, √m): J' = S J S⁻¹.
    let w_ref = model.modes.contact.max(1.0);
    let scale = |i: usize| {
        let m = mass[i % VEL].sqrt();
        if i < VEL {
            w_ref * m
        } else {
            m
        }
    };
    for row in 0..30 {
        for col in 0..30 {
            jac[(row, col)] *= scale(row) / scale(col);
        }
    }
    if !jac.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    jac.complex_eigenvalues()
        .iter()
        .map(|l| (l.re, l.im))
        .collect()
}

/// The stiff modes and the RK4 step they allow (module docs).
fn modes(model: &Relaxed, weight: f64) -> Result<Modes, RelaxedError> {
    let (geom, settings) = (&model.geom, &model.settings);
    let m_tot = geom.total_mass();
    let (m_sep, i_rel) = hinge_mode_inertia(geom);
    let (hinge_linear, hinge_torsion) = model.hinge.frequencies(m_sep, i_rel);
    let contact_w = model.contact.normal.natural_frequency(weight, m_tot);
    let rho = geom.leg_com_chassis(0, 0.0);
    let i_sys = geom.izb + 4.0 * (geom.izc + geom.ml * rho.norm_squared());
    let m_t = 1.0 / (1.0 / m_tot + geom.rw * geom.rw / i_sys);
    let friction_rate =
        model.contact.friction.max_slope() * settings.peak_load_factor * weight / m_t;
    let mut m = Modes {
        contact: contact_w,
        hinge_linear,
        hinge_torsion,
        friction_rate,
        ..Modes::default()
    };
    let probe = Relaxed {
        modes: m,
        ..model.clone()
    };
    let legs = LegMotion::default();
    let rest = probe.initial_state(0.0, 0.0, 0.0, &legs);
    let modes = spectrum(&probe, &rest, &legs);
    m.spectral_radius = modes.iter().map(|l| l.0.hypot(l.1)).fold(0.0, f64::max);
    // Oscillatory modes: `step_fraction` of a period. Real (decaying) modes: within RK4's
    // real-axis stability limit, with their rate scaled to the peak load (the friction mode's
    // rate grows with F_N up to the load-limited law's reference load).
    let mut step = f64::INFINITY;
    for &(re, im) in &modes {
        let size = re.hypot(im);
        let limit = if im.abs() > 1e-3 * size {
            settings.step_fraction * std::f64::consts::TAU / size
        } else {
            REAL_MODE_STEP / (size * settings.peak_load_factor)
        };
        step = step.min(limit);
    }
    m.step = step.min(REAL_MODE_STEP / friction_rate);
    if modes.is_empty() || !(m.step.is_finite() && m.step > 0.0) {
        return Err(RelaxedError::Model {
            field: "step",
            value: m.step,
            why: "the linearised model is not finite (check the rover and surface parameters)",
        });
    }
    Ok(m)
}

impl RoverModel<STATES> for Relaxed {
    /// Bodies placed on the constraints: the circle sunk by its static sink under the normal
    /// load, rolling without slip at `omega`, legs at the commanded angles and rates.
    fn initial_state(&self, theta: f64, omega: f64, x: f64, legs: &LegMotion) -> State {
        let g = &self.geom;
        let load = g.total_mass() * self.surface.gravity()[1];
        let sink = self.contact.normal.static_penetration(load);
        let r_b = Vec2::new(x, -(g.rw - sink));
        let v_b = Vec2::new((g.rw - sink) * omega, 0.0);
        let mut y = State::zeros();
        put_body(&mut y, 0, r_b, theta, v_b, omega);
        let q = rot(theta);
        for j in 0..4 {
            let (gam, gam_d) = (legs.gamma[j], legs.gamma_dot[j]);
            let rho = g.leg_com_chassis(j, gam);
            let (rho_d, _) = g.leg_com_chassis_rates(j, gam, gam_d, 0.0);
            let r = r_b + q * rho;
            let v = v_b + q * (rho_d + perp(&rho) * omega);
            put_body(
                &mut y,
                j + 1,
                r,
                theta + g.phi0[j] + g.sigma * gam,
                v,
                omega + g.sigma * gam_d,
            );
        }
        y
    }

    fn rhs(&self, _t: f64, y: &State, legs: &LegMotion, dy: &mut State) {
        self.rhs_with(y, legs, Environment::FULL, dy);
    }

    fn theta_omega_x(&self, y: &State) -> (f64, f64, f64) {
        (y[2], y[VEL + 2], y[0])
    }

    fn ground_forces(&self, _t: f64, y: &State, _legs: &LegMotion) -> (f64, f64) {
        let g = self.ground(y);
        (g.f_n, g.f_fr)
    }

    /// Kinetic + gravitational + elastic (ground and hinge springs) energy (J).
    fn energy(&self, y: &State, legs: &LegMotion) -> f64 {
        self.kinetic_energy(y) + self.gravity_potential(y) + self.elastic_energy(y, legs)
    }

    fn leg_angles(&self, y: &State, _legs: &LegMotion) -> [f64; 4] {
        self.leg_motion(y).0
    }

    fn stepper(&self, t0: f64, y0: State) -> Stepper<STATES> {
        Stepper::Fixed(FixedStep::new(self.modes.step, t0, y0))
    }
}
