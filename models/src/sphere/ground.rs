//! The ground under the sphere, through one local query: where the sphere touches it, the
//! outward normal there and the surface material (friction, rolling resistance).
//!
//! The dynamics ([`super::dynamics`]) never see a terrain shape, only a [`ContactSite`], and
//! the site comes from the project's shared 3-D terrain contract ([`crate::terrain::Terrain`]:
//! height, normal, material at `(x, y)`), so a height field or blocks can replace the plane
//! without touching the equations ([`OnTerrain`]). The equations treat the ground as its
//! tangent plane at the contact: exact for a plane; on a curved terrain the no-slip
//! acceleration lacks the curvature term `R ω × ṅ` (the roving issue, which rolls the sphere on
//! height fields, adds it).
//!
//! Frame: the terrain frame O of the dissertation (§4.2.2): origin at the contact point at
//! t = 0, `z_O` normal to the terrain plane and pointing out of it, `x_O`–`y_O` in the plane.
//! On a slope the plane stays `z_O = 0` and gravity is turned instead
//! ([`super::params::Environment::gravity`]).

use super::geometry::V3;
use super::params::Environment;
use crate::terrain::{Material, PlaneTerrain, Terrain};
use serde::{Deserialize, Serialize};

/// Friction and rolling resistance of the surface at the contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceMaterial {
    /// Static friction coefficient mu_s (–).
    pub mu_s: f64,
    /// Kinetic friction coefficient mu_k (–).
    pub mu_k: f64,
    /// Rolling-resistance coefficient Crr (–).
    pub crr: f64,
}

/// The answer of a contact query (terrain frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSite {
    /// The terrain point under the sphere (m).
    pub point: V3,
    /// Outward unit normal of the terrain there.
    pub normal: V3,
    /// Material there.
    pub material: SurfaceMaterial,
}

/// A terrain the sphere can roll on.
pub trait Ground {
    /// The contact site for a sphere of radius `radius` (m) centred at `centre` (m).
    fn under(&self, centre: &V3, radius: f64) -> ContactSite;
    /// Gravity (m/s², terrain frame).
    fn gravity(&self) -> V3;
}

/// Any shared 3-D terrain ([`crate::terrain::Terrain`]: world frame, z up) under gravity
/// `(0, 0, −g)`. The contact point is the terrain point whose normal passes through the
/// sphere's centre, found by three fixed-point steps from the normal below the centre (exact
/// in one for a plane; on a smooth height field the error falls with the curvature times the
/// radius). Only `mu_s`, `mu_d` (kinetic friction) and `crr` of its [`Material`] are used: the
/// sphere's contact is rigid, the penalty-law fields belong to the wheeled models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OnTerrain<T> {
    /// The terrain.
    pub terrain: T,
    /// Gravitational acceleration (m/s²).
    pub g: f64,
}

impl<T: Terrain> Ground for OnTerrain<T> {
    fn under(&self, centre: &V3, radius: f64) -> ContactSite {
        let mut n = self.terrain.normal(centre.x, centre.y);
        for _ in 0..3 {
            let p = centre - n * radius;
            n = self.terrain.normal(p.x, p.y);
        }
        let p = centre - n * radius;
        let m = self.terrain.material(p.x, p.y);
        ContactSite {
            point: V3::new(p.x, p.y, self.terrain.height(p.x, p.y)),
            normal: n,
            material: SurfaceMaterial {
                mu_s: m.mu_s,
                mu_k: m.mu_d,
                crr: m.crr,
            },
        }
    }

    fn gravity(&self) -> V3 {
        V3::new(0.0, 0.0, -self.g)
    }
}

/// The dissertation's terrain (Tables 4.2-4.4, 4.7): a plane of any slope, in its own terrain
/// frame O — the shared flat [`PlaneTerrain`] `z_O = 0` with gravity turned by the slope
/// ([`Environment::gravity`]), so that positions and velocities come out along the slope as the
/// dissertation gives them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Gravity, surface and slope.
    pub env: Environment,
    terrain: OnTerrain<PlaneTerrain>,
}

impl Plane {
    /// The plane of `env`.
    pub fn new(env: Environment) -> Self {
        let material = Material {
            name: "dissertation terrain".into(),
            mu_s: env.mu_s,
            mu_d: env.mu_k,
            crr: env.crr,
            ..Material::lunar_regolith()
        };
        Self {
            env,
            terrain: OnTerrain {
                terrain: PlaneTerrain::flat(0.0, material),
                g: env.g,
            },
        }
    }
}

impl Ground for Plane {
    fn under(&self, centre: &V3, radius: f64) -> ContactSite {
        self.terrain.under(centre, radius)
    }

    fn gravity(&self) -> V3 {
        self.env.gravity()
    }
}
