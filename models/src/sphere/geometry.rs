//! Frames, leg layout and leg kinematics of the spherical TRREx (dissertation §4.2.1-4.2.2,
//! Tables 4.1, 4.5, 4.6; the reading is argued in the [module docs](super)).
//!
//! # Chassis frame B
//!
//! Origin at the chassis centre of mass B, which is also the centre of the sphere (radius
//! `R = Ds/2`); axes along the chassis principal axes, `z_B` the axis of the largest inertia
//! (`IzB`), normal to the chassis plane `x_B–y_B`. The chassis is the equatorial band
//! `|elevation| < ε` of the shell (ε = atan2(h2, h1), 15.2° for Ds = 1 m) and the frame inside
//! it; the rest of the shell is the eight legs.
//!
//! # Legs
//!
//! Each polar cap `|elevation| > ε` (above and below the band) is divided into four quarter
//! petals, azimuth `ψ ± 45°` with `ψ = 45°, 135°, 225°, 315°`, from the band edge to the pole.
//! The eight legs belong four to each half of the rover, the halves being split by the plane
//! `y_B = 0`: legs 1-4 on the half `y_B > 0`, legs 5-8 on `y_B < 0`, each half numbered the same
//! way seen from outside it (clockwise), so that leg j and its mirror image in `y_B = 0` are the
//! dissertation's pairs (1,5), (2,8), (3,7), (4,6):
//!
//! | leg | 1 | 2 | 3 | 4 | 5 | 6 | 7 | 8 |
//! |---|---|---|---|---|---|---|---|---|
//! | azimuth ψ | 45° | 135° | 135° | 45° | 315° | 315° | 225° | 225° |
//! | cap | +z | +z | −z | −z | +z | −z | −z | +z |
//!
//! so (1,5) is the front upper pair, (2,8) the back upper, (3,7) the back lower and (4,6) the
//! front lower one (front = +x_B, upper = +z_B). The mirror images in the chassis plane, the
//! pairs "on either side of the chassis", are (1,4), (2,3), (8,7), (5,6).
//!
//! * **Hinge** of leg j: at the band edge, `h_j = h1 r̂_j + s_j h2 ẑ_B` (`r̂_j = (cos ψ_j, sin ψ_j,
//!   0)`, `s_j = ±1` the hemisphere), 12.5 mm inside the shell for all three chassis of Table
//!   4.5 (`|(h1, h2)| = R − 0.0125 m`; h2 = 0.1275 m, the same for all three, is half the band).
//! * **Hinge axis** `k_j = s_j (ẑ_B × r̂_j)`: tangent to the band edge, so a leg swings in its own
//!   meridian plane; with this sign a positive turn `γ_j` about `k_j` swings the leg's free end
//!   (the pole) outward and down toward the band: **γ_j ≥ 0 is the opening angle**, 0 closed.
//!   The dissertation measures its leg angle from the chassis plane about the same axis
//!   (`k̂_Cj` in the chassis plane, §4.2.3); the two differ by the closed-leg angle.
//! * **Leg frame C_j** (principal axes, closed): `x_C` along the chord from the hinge to the
//!   pole, `z_C = k_j` (the hinge axis, as the dissertation's `ω_Cj/B = γ̇_j k̂_Cj`), `y_C = z_C ×
//!   x_C`, which points out of the sphere. The leg's centre of mass is at `(lx, ly)` from the hinge
//!   in this frame: the centre of mass of a curved shell segment lies between its chord and the
//!   shell, outside the chord. With the leg inertias `IxC < IzC < IyC` this is the frame of a thin
//!   curved plate: small inertia about its length (`x_C`), the largest about its normal (`y_C`).
//! * Consequences checked in the tests: every closed leg's centre of mass lies inside the sphere
//!   (0.463 m from B for leg B2 in the 0.5 m sphere, 0.34-0.59 m over the nine designs), and with
//!   all legs closed their centres of mass cancel in pairs, so the system centre of mass is B.
//!
//! # Kinematics (chassis frame)
//!
//! With `Q_j(γ) = Rot(k_j, γ)` (Rodrigues: `I + sin γ [k]× + (1 − cos γ)[k]×²`) and `a_j = Q_j d_j`
//! the turned hinge → CoM arm (`d_j` closed):
//!
//! * position `ρ_j = h_j + a_j`, relative velocity `ρ̇_j = γ̇ k_j × a_j`, relative acceleration
//!   `ρ̈_j = γ̈ k_j × a_j + γ̇² k_j × (k_j × a_j)`;
//! * leg orientation `Q_j C_j0`, inertia about its CoM `I_j = Q_j J_j Q_jᵀ` (`J_j` closed, in B),
//!   angular velocity relative to B `γ̇ k_j`, angular acceleration relative to B `γ̈ k_j`.
//!
//! Units: metres, radians, seconds, kilograms throughout.

use super::params::SphereRover;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// 3-vector (m, m/s, … depending on context).
pub type V3 = Vector3<f64>;
/// 3×3 matrix.
pub type M3 = Matrix3<f64>;

/// Number of legs.
pub const LEGS: usize = 8;

/// The pairs of mirror images in `y_B = 0` (0-based leg indices): (1,5), (2,8), (3,7), (4,6),
/// sitting at the directions (+x, +z), (−x, +z), (−x, −z), (+x, −z) of the chassis frame.
pub const PAIRS: [(usize, usize); 4] = [(0, 4), (1, 7), (2, 6), (3, 5)];

/// The pairs of mirror images in the chassis plane (0-based): (1,4), (2,3), (8,7), (5,6) at
/// azimuths 45°, 135°, 225°, 315°.
pub const CHASSIS_PAIRS: [(usize, usize); 4] = [(0, 3), (1, 2), (7, 6), (4, 5)];

const D45: f64 = FRAC_PI_4;
const D135: f64 = 3.0 * FRAC_PI_4;
const D225: f64 = 5.0 * FRAC_PI_4;
const D315: f64 = 7.0 * FRAC_PI_4;

/// Azimuth ψ_j of each leg's mid-meridian (rad), legs 1-8.
pub const AZIMUTH: [f64; LEGS] = [D45, D135, D135, D45, D315, D315, D225, D225];

/// Cap of each leg: +1 above the chassis plane, −1 below.
pub const CAP: [f64; LEGS] = [1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0];

/// The index of leg j's mirror image in `y_B = 0` (0-based): its partner in [`PAIRS`].
pub fn mirror_y(j: usize) -> usize {
    [4, 7, 6, 5, 0, 3, 2, 1][j]
}

/// The index of leg j's mirror image in the chassis plane `z_B = 0` (0-based).
pub fn mirror_z(j: usize) -> usize {
    [3, 2, 1, 0, 5, 4, 7, 6][j]
}

pub use crate::multibody::pose::skew;

/// Number of outline points per leg (the edge points checked for ground clearance).
pub const OUTLINE: usize = 11;

/// Precomputed layout and mass properties of one leg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Leg {
    /// Cap `s_j`: +1 for a leg above the chassis plane (`z_B > 0`), −1 below.
    pub hemisphere: f64,
    /// Azimuth ψ_j of the leg's mid-meridian (rad).
    pub azimuth: f64,
    /// Hinge position `h_j` (m, chassis frame).
    pub hinge: V3,
    /// Unit hinge axis `k_j`; opening is a positive turn about it.
    pub axis: V3,
    /// Closed-leg arm hinge → centre of mass `d_j` (m, chassis frame).
    pub arm: V3,
    /// Closed-leg principal axes (columns `x_C`, `y_C`, `z_C`) in the chassis frame.
    pub frame: M3,
    /// Closed-leg inertia about the leg's centre of mass, in the chassis frame (kg m²).
    pub inertia: M3,
    /// Points of the closed leg's edge relative to its hinge (m, chassis frame): the tip (pole),
    /// the band-edge corners and mid-point, and points along both side meridians.
    pub outline: [V3; OUTLINE],
}

/// Precomputed geometry and mass properties of one rover.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Sphere radius R = Ds/2 (m).
    pub radius: f64,
    /// Elevation of the band edge ε = atan2(h2, h1) (rad): the chassis band is `|el| < ε`.
    pub band: f64,
    /// Chassis mass M (kg).
    pub m: f64,
    /// Mass of each leg mL (kg).
    pub ml: f64,
    /// Chassis principal inertia `diag(IxB, IyB, IzB)` about B (kg m²).
    pub chassis_inertia: M3,
    /// The eight legs.
    pub legs: [Leg; LEGS],
}

/// Rotation by `angle` (rad) about the unit axis `k` (Rodrigues).
pub fn rotation(k: &V3, angle: f64) -> M3 {
    let kx = skew(k);
    let (s, c) = angle.sin_cos();
    M3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// Unit vector at azimuth `psi` and elevation `el` (rad) in the chassis frame.
pub fn direction(psi: f64, el: f64) -> V3 {
    let (sp, cp) = psi.sin_cos();
    let (se, ce) = el.sin_cos();
    V3::new(ce * cp, ce * sp, se)
}

impl Geometry {
    /// The geometry of `rover` (validated by the caller).
    pub fn new(rover: &SphereRover) -> Self {
        let c = &rover.chassis;
        let l = &rover.legs;
        let radius = 0.5 * c.ds;
        let band = c.h2.atan2(c.h1);
        let legs = std::array::from_fn(|j| {
            let s = CAP[j];
            let psi = AZIMUTH[j];
            let r_hat = direction(psi, 0.0);
            let z = V3::z();
            let hinge = r_hat * c.h1 + z * (s * c.h2);
            let axis = z.cross(&r_hat) * s;
            let x_c = (z * (s * radius) - hinge).normalize();
            let z_c = axis;
            let y_c = z_c.cross(&x_c);
            let frame = M3::from_columns(&[x_c, y_c, z_c]);
            let arm = x_c * l.lx + y_c * l.ly;
            let inertia =
                frame * M3::from_diagonal(&V3::new(l.ixc, l.iyc, l.izc)) * frame.transpose();
            let mut outline = [V3::zeros(); OUTLINE];
            let el_top = s * FRAC_PI_2;
            outline[0] = direction(psi, el_top) * radius - hinge;
            outline[1] = direction(psi, s * band) * radius - hinge;
            let mut k = 2;
            for side in [-1.0, 1.0] {
                for f in [0.0, 0.25, 0.5, 0.75] {
                    let el = s * (band + f * (FRAC_PI_2 - band));
                    outline[k] = direction(psi + side * FRAC_PI_4, el) * radius - hinge;
                    k += 1;
                }
            }
            outline[10] = direction(psi, s * 0.5 * (band + FRAC_PI_2)) * radius - hinge;
            Leg {
                hemisphere: s,
                azimuth: psi,
                hinge,
                axis,
                arm,
                frame,
                inertia,
                outline,
            }
        });
        Self {
            radius,
            band,
            m: c.m,
            ml: l.ml,
            chassis_inertia: M3::from_diagonal(&V3::new(c.ixb, c.iyb, c.izb)),
            legs,
        }
    }

    /// Total mass M + 8 mL (kg).
    pub fn total_mass(&self) -> f64 {
        self.m + LEGS as f64 * self.ml
    }

    /// Leg j's centre of mass relative to B at opening angle `gamma` (m, chassis frame).
    pub fn leg_com(&self, j: usize, gamma: f64) -> V3 {
        let leg = &self.legs[j];
        leg.hinge + rotation(&leg.axis, gamma) * leg.arm
    }

    /// System centre of mass relative to B for the leg angles `gamma` (m, chassis frame).
    pub fn com(&self, gamma: &[f64; LEGS]) -> V3 {
        let s: V3 = (0..LEGS).map(|j| self.leg_com(j, gamma[j])).sum();
        s * (self.ml / self.total_mass())
    }

    /// Points of leg j's edge at opening angle `gamma`, relative to B (m, chassis frame).
    pub fn outline(&self, j: usize, gamma: f64) -> [V3; OUTLINE] {
        let leg = &self.legs[j];
        let q = rotation(&leg.axis, gamma);
        leg.outline.map(|p| leg.hinge + q * p)
    }

    /// Whether the unit chassis-frame direction `u` (e.g. the contact point seen from B) lies
    /// on leg j's closed patch, and by how much: positive inside, negative outside (the smaller
    /// of the elevation margin `s·sin(el) − sin ε` and the azimuth margin `cos Δψ − cos 45°`).
    pub fn patch_margin(&self, j: usize, u: &V3) -> f64 {
        let leg = &self.legs[j];
        let el_margin = leg.hemisphere * u.z - self.band.sin();
        let h = u.x.hypot(u.y);
        let az_margin = if h < 1e-12 {
            1.0 - FRAC_PI_4.cos()
        } else {
            (u.x * leg.azimuth.cos() + u.y * leg.azimuth.sin()) / h - FRAC_PI_4.cos()
        };
        el_margin.min(az_margin)
    }
}

impl Geometry {
    /// How far leg j, open by `gamma`, is from touching a plane terrain below the sphere whose
    /// contact point lies in the unit chassis-frame direction `p` (m-like, positive: clear): the
    /// smaller of its outline's clearance `min_k (R − p·x_k)` and minus its patch margin (the
    /// contact on the closed patch of an open leg means the sphere rolls onto it).
    pub fn touch_margin(&self, j: usize, gamma: f64, p: &V3) -> f64 {
        let r = self.radius;
        let clearance = self
            .outline(j, gamma)
            .iter()
            .map(|x| r - p.dot(x))
            .fold(f64::INFINITY, f64::min);
        clearance.min(-self.patch_margin(j, p))
    }
}

/// Prescribed motion of the eight legs at one instant: opening angles γ_j (rad, 0 closed),
/// rates (rad/s) and accelerations (rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LegMotion {
    /// Opening angle γ_j (rad).
    pub gamma: [f64; LEGS],
    /// γ̇_j (rad/s).
    pub gamma_dot: [f64; LEGS],
    /// γ̈_j (rad/s²).
    pub gamma_ddot: [f64; LEGS],
}

impl LegMotion {
    /// All legs held at fixed angles `gamma` (rad).
    pub fn fixed(gamma: [f64; LEGS]) -> Self {
        Self {
            gamma,
            ..Self::default()
        }
    }
}

/// One leg's configuration at a given opening angle (what a resting leg keeps between
/// right-hand sides): the turned arm and the turned inertia, both in the chassis frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegPose {
    /// Opening angle it was computed for (rad).
    pub gamma: f64,
    /// Centre of mass relative to B, `ρ_j = h_j + Q_j d_j` (m).
    pub rho: V3,
    /// Turned arm `a_j = Q_j d_j` (m).
    pub arm: V3,
    /// Inertia about the leg's centre of mass `Q_j J_j Q_jᵀ` (kg m²).
    pub inertia: M3,
    /// The same about B: `inertia + mL (|ρ|² 1 − ρ ρᵀ)` (kg m²).
    pub inertia_b: M3,
}

impl Geometry {
    /// Leg j's pose at opening angle `gamma` (rad).
    pub fn pose(&self, j: usize, gamma: f64) -> LegPose {
        let leg = &self.legs[j];
        let q = rotation(&leg.axis, gamma);
        let arm = q * leg.arm;
        let rho = leg.hinge + arm;
        let inertia = q * leg.inertia * q.transpose();
        LegPose {
            gamma,
            rho,
            arm,
            inertia,
            inertia_b: inertia
                + (M3::identity() * rho.norm_squared() - rho * rho.transpose()) * self.ml,
        }
    }
}
