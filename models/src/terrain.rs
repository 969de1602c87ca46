//! Ground surfaces: the planar [`Surface`] of the cylinder (gravity, rolling resistance, static
//! friction and slope) and the 3-D terrains of the wheeled, tracked and rolling models.
//!
//! 3-D terrains (z up, see [`ground`] for frame, signs and the contract): the [`Terrain`] trait
//! (height, normal and material at `(x, y)`, signed distance of a point), [`PlaneTerrain`] (flat
//! or a uniform slope), [`profile::Profile`] (a filleted longitudinal profile),
//! [`heightfield::HeightField`] (a regular grid) and [`blocks::Blocks`] (boxes with filleted
//! edges on any base).
//!
//! The planar surface:
//!
//! A [`Surface`] is one row of the paper's Tables 2-3 or the dissertation's Tables 3.2-3.5. The
//! slope β is measured in the direction of travel +x: β > 0 means the rover climbs when it rolls
//! toward +x (gravity then has a component along −x in the ground frame).

use serde::{Deserialize, Serialize};

pub mod blocks;
pub mod ground;
pub mod heightfield;
pub mod profile;

pub use ground::{impact_stiffness_si, GroundPoint, Material, PlaneTerrain, Terrain};

/// A flat (possibly inclined) ground surface.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// Gravitational acceleration g (m/s²), > 0.
    pub g: f64,
    /// Rolling-resistance coefficient Crr (–), ≥ 0.
    #[serde(rename = "Crr")]
    pub crr: f64,
    /// Coefficient of static friction mu_s (–), > 0.
    pub mu_s: f64,
    /// Slope β (rad), positive uphill toward +x; |β| < π/2.
    pub beta: f64,
}

impl Surface {
    /// Gravity vector in the ground frame (x along the ground toward +x, y into the ground), m/s².
    pub fn gravity(&self) -> [f64; 2] {
        [-self.g * self.beta.sin(), self.g * self.beta.cos()]
    }
}
