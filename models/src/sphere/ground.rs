//! The ground under the sphere, through one local query: where the sphere touches it, the
//! outward normal there and the surface material (friction, rolling resistance).
//!
//! The dynamics ([`super::dynamics`]) never see a terrain shape, only a [`ContactSite`], so a
//! height-field terrain can replace the plane without touching the equations: it has to answer
//! [`Ground::under`] for the sphere's centre. The equations treat the ground as its tangent
//! plane at the contact (exact for a plane; on a curved terrain the no-slip acceleration lacks
//! the curvature term `R ω × ṅ`, which is why only [`Plane`] exists so far).
//!
//! Frame: the terrain frame O of the dissertation (§4.2.2): origin at the contact point at
//! t = 0, `z_O` normal to the terrain plane and pointing out of it, `x_O`–`y_O` in the plane.
//! On a slope the plane stays `z_O = 0` and gravity is turned instead
//! ([`super::params::Environment::gravity`]).

use super::geometry::V3;
use super::params::Environment;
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

/// A plane terrain `z_O = 0` of any slope: the dissertation's environment (Tables 4.2-4.4, 4.7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Gravity, surface and slope.
    pub env: Environment,
}

impl Ground for Plane {
    fn under(&self, centre: &V3, _radius: f64) -> ContactSite {
        ContactSite {
            point: V3::new(centre.x, centre.y, 0.0),
            normal: V3::z(),
            material: SurfaceMaterial {
                mu_s: self.env.mu_s,
                mu_k: self.env.mu_k,
                crr: self.env.crr,
            },
        }
    }

    fn gravity(&self) -> V3 {
        self.env.gravity()
    }
}
