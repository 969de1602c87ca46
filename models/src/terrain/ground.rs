//! The 3-D terrain contract: height, outward normal and material at a point `(x, y)`, and the
//! signed distance of a 3-D point, for every rover model that touches the ground in 3-D.
//!
//! # Frame and signs
//!
//! One right-handed world frame for every 3-D model: `x` forward (the direction of travel of the
//! design reference missions), `y` to the left, `z` **up**, out of the ground; gravity is
//! `(0, 0, −g)`. A terrain is a surface `z = h(x, y)` (2.5-D: one height per `(x, y)`; overhangs
//! are outside the model) with
//!
//! - the height `h` (m);
//! - the outward unit normal `n = (−h_x, −h_y, 1)/√(1 + h_x² + h_y²)` (pointing out of the
//!   ground, into the half-space where the rover lives; `n_z > 0` always);
//! - the [`Material`] of the surface there (friction, rolling resistance, penalty contact law);
//! - the signed distance `d(p)` of a point `p` (m): positive above the surface, negative inside,
//!   with the unit normal at the nearest surface point. Penalty contact needs `d` only near the
//!   surface (penetrations of a fraction of a millimetre), where the default
//!   `d ≈ (p_z − h(p_x, p_y))·n_z` is exact for a plane and first-order accurate for a curved
//!   surface (error `½ κ d²`, κ the curvature). Shapes with vertical faces (the blocks of
//!   [`super::blocks`]) override it with their exact distance, so that a wheel meeting a face is
//!   pushed back horizontally rather than lifted onto the top.
//!
//! # Using it
//!
//! A model holds a `&dyn Terrain` (or a generic `T: Terrain`) and calls [`Terrain::sample`] for
//! height + normal + material at once (one lookup), or [`Terrain::distance`] for a contact query.
//! All terrains are `Send + Sync` so sweeps can share one terrain between threads.
//! Implementations here: [`PlaneTerrain`] (flat ground or a uniform slope),
//! [`super::profile::Profile`] (a filleted longitudinal profile, e.g. the DRM1 climb),
//! [`super::heightfield::HeightField`] (a regular grid), [`super::blocks::Blocks`] (rounded boxes
//! on any base terrain, e.g. the DRM2 obstacles).

use crate::contact::{ContactError, FrictionLaw, NormalLaw};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// What a surface is made of: friction, rolling resistance and the penalty contact law of a
/// body pressed into it (the MSC Adams IMPACT form `F = k·xᵉ` plus damping ramped to `c_max`
/// over the depth `d`, the law of [`crate::contact::NormalLaw`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name, for reports (e.g. `regolith`).
    pub name: String,
    /// Static friction coefficient μ_s (-).
    pub mu_s: f64,
    /// Dynamic (kinetic) friction coefficient μ_d (-), ≤ μ_s.
    pub mu_d: f64,
    /// Stiction velocity v_s at which μ_s is reached (m/s).
    pub v_s: f64,
    /// Transition velocity v_d at and beyond which μ = μ_d (m/s), > v_s.
    pub v_d: f64,
    /// Rolling-resistance coefficient C_rr (-), ≥ 0.
    pub crr: f64,
    /// Contact stiffness k (N/mᵉ).
    pub stiffness: f64,
    /// Force exponent e (-), ≥ 1.
    pub exponent: f64,
    /// Maximum contact damping c_max (N s/m).
    pub damping: f64,
    /// Penetration depth at which the damping reaches c_max (m).
    pub damping_depth: f64,
}

impl Material {
    /// The lunar-rover thesis ground (ch. 6.3.2, a compact regolith simulant): k = 500 N/mm with
    /// e = 1.2 and the force in newtons for a penetration in millimetres (so k = 500·1000^1.2
    /// N/m^1.2 in SI), c_max = 5 N s/mm reached at d = 0.1 mm, μ_s = 0.9572, μ_d = 0.7972.
    /// The thesis gives no transition speeds: v_s = 0.01 m/s and v_d = 0.05 m/s are ours (a
    /// wheel at 1 m/s is either rolling, with slip well below v_s, or clearly sliding), and no
    /// rolling resistance (rigid ground).
    pub fn lunar_regolith() -> Self {
        Self {
            name: "regolith".into(),
            mu_s: 0.9572,
            mu_d: 0.7972,
            v_s: 0.01,
            v_d: 0.05,
            crr: 0.0,
            stiffness: impact_stiffness_si(500.0, 1.2),
            exponent: 1.2,
            damping: 5000.0,
            damping_depth: 1e-4,
        }
    }

    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ContactError> {
        self.normal_law().validate()?;
        self.friction_law().validate()?;
        if self.mu_d.is_nan() || self.mu_d > self.mu_s {
            return Err(ContactError::Invalid {
                field: "mu_d",
                value: self.mu_d,
                why: "must not exceed mu_s",
            });
        }
        if !(self.crr >= 0.0 && self.crr.is_finite()) {
            return Err(ContactError::Invalid {
                field: "crr",
                value: self.crr,
                why: "must be finite and >= 0",
            });
        }
        Ok(())
    }

    /// The normal law `F = max(0, k pᵉ + c(p) ṗ)` of this material.
    pub fn normal_law(&self) -> NormalLaw {
        NormalLaw {
            stiffness: self.stiffness,
            exponent: self.exponent,
            damping: self.damping,
            damping_depth: self.damping_depth,
        }
    }

    /// The stiction-transition friction law of this material.
    pub fn friction_law(&self) -> FrictionLaw {
        FrictionLaw::Stiction {
            mu_s: self.mu_s,
            mu_d: self.mu_d,
            v_s: self.v_s,
            v_d: self.v_d,
        }
    }
}

/// SI stiffness (N/mᵉ) of an IMPACT law given as `k_mm` newtons per millimetreᵉ: with the
/// penetration x in mm, `F = k_mm·x_mmᵉ = k_mm·(1000 x_m)ᵉ`.
pub fn impact_stiffness_si(k_mm: f64, exponent: f64) -> f64 {
    k_mm * 1000f64.powf(exponent)
}

/// Height, outward normal and material at one `(x, y)`.
#[derive(Clone, Copy, Debug)]
pub struct GroundPoint<'a> {
    /// Surface height h (m).
    pub height: f64,
    /// Outward unit normal (-), `n_z > 0`.
    pub normal: Vector3<f64>,
    /// The surface material there.
    pub material: &'a Material,
}

/// A 2.5-D terrain surface `z = h(x, y)` in the world frame (z up); see the module docs.
pub trait Terrain: Send + Sync {
    /// Surface height h at `(x, y)` (m).
    fn height(&self, x: f64, y: f64) -> f64;

    /// Gradient `(∂h/∂x, ∂h/∂y)` at `(x, y)` (-). Where the surface has a kink (an unfilleted
    /// edge) either one-sided value may be returned.
    fn gradient(&self, x: f64, y: f64) -> (f64, f64);

    /// The material at `(x, y)`.
    fn material(&self, x: f64, y: f64) -> &Material;

    /// Outward unit normal at `(x, y)` (-), from the gradient.
    fn normal(&self, x: f64, y: f64) -> Vector3<f64> {
        let (hx, hy) = self.gradient(x, y);
        Vector3::new(-hx, -hy, 1.0).normalize()
    }

    /// Height, normal and material at once.
    fn sample(&self, x: f64, y: f64) -> GroundPoint<'_> {
        GroundPoint {
            height: self.height(x, y),
            normal: self.normal(x, y),
            material: self.material(x, y),
        }
    }

    /// Signed distance of `p` to the surface (m, positive above) and the outward unit normal
    /// there. Default: `(p_z − h)·n_z` with the normal below `p` (see the module docs).
    fn distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let n = self.normal(p.x, p.y);
        ((p.z - self.height(p.x, p.y)) * n.z, n)
    }

    /// Whether the surface within `radius` (m) of `(x, y)` may hold features a single
    /// deepest-point contact search cannot resolve (edges, faces, several contact points). A
    /// contact search may take one deepest point when this is false. Default: false (smooth
    /// terrain whose curvature radius is larger than the bodies rolling on it).
    fn has_edges_near(&self, _x: f64, _y: f64, _radius: f64) -> bool {
        false
    }
}

/// A plane: flat ground (`flat`) or a uniform slope, `h = z0 + x·tan(grade) + y·tan(bank)`:
/// `grade` > 0 rises toward +x (a rover heading +x climbs), `bank` > 0 rises toward +y (a rover
/// heading +x stands with its left side high, a positive roll in the right-handed x-forward,
/// z-up convention of [`crate::multibody`]). The slopes and the normal are computed once, at
/// construction (a contact search asks for them several times per wheel and evaluation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "PlaneSpec", into = "PlaneSpec")]
pub struct PlaneTerrain {
    spec: PlaneSpec,
    /// `(tan grade, tan bank)`.
    slopes: (f64, f64),
    normal: Vector3<f64>,
}

/// The serialised form of a [`PlaneTerrain`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Height at the origin (m).
    pub z0: f64,
    /// Slope rising toward +x (rad), |grade| < 90°.
    pub grade: f64,
    /// Slope rising toward +y (rad), |bank| < 90°.
    pub bank: f64,
    /// Surface material.
    pub material: Material,
}

impl From<PlaneSpec> for PlaneTerrain {
    fn from(spec: PlaneSpec) -> Self {
        let slopes = (spec.grade.tan(), spec.bank.tan());
        let normal = Vector3::new(-slopes.0, -slopes.1, 1.0).normalize();
        Self {
            spec,
            slopes,
            normal,
        }
    }
}

impl From<PlaneTerrain> for PlaneSpec {
    fn from(p: PlaneTerrain) -> Self {
        p.spec
    }
}

impl PlaneTerrain {
    /// Flat ground at height `z0` (m).
    pub fn flat(z0: f64, material: Material) -> Self {
        Self::slope(z0, 0.0, 0.0, material)
    }

    /// A uniform slope through `(0, 0, z0)` rising by `grade` toward +x and `bank` toward +y
    /// (rad).
    pub fn slope(z0: f64, grade: f64, bank: f64, material: Material) -> Self {
        PlaneSpec {
            z0,
            grade,
            bank,
            material,
        }
        .into()
    }

    /// Height at the origin (m).
    pub fn z0(&self) -> f64 {
        self.spec.z0
    }

    /// Slope rising toward +x (rad).
    pub fn grade(&self) -> f64 {
        self.spec.grade
    }

    /// Slope rising toward +y (rad).
    pub fn bank(&self) -> f64 {
        self.spec.bank
    }
}

impl Terrain for PlaneTerrain {
    fn height(&self, x: f64, y: f64) -> f64 {
        let (sx, sy) = self.slopes;
        self.spec.z0 + sx * x + sy * y
    }
    fn gradient(&self, _x: f64, _y: f64) -> (f64, f64) {
        self.slopes
    }
    fn material(&self, _x: f64, _y: f64) -> &Material {
        &self.spec.material
    }
    fn normal(&self, _x: f64, _y: f64) -> Vector3<f64> {
        self.normal
    }
    fn distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        // Exact for a plane: n·(p − p0) = (p_z − h(p_x, p_y))·n_z.
        let n = self.normal;
        ((p.z - self.height(p.x, p.y)) * n.z, n)
    }
}
