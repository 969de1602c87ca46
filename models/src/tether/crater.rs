//! The crater of the tethered descent, built from parameters: a level rim plateau, an inner
//! wall, a flat floor and the far wall, as a filleted [`Profile`] extruded along y.
//!
//! Terrain frame (z up, [`crate::terrain::ground`]): the plateau is level, `z = 0`, for
//! `x ≤ rim_x`, where the rim's fillet (radius `fillet`) begins; the wall falls at `wall_angle`
//! toward +x to the floor `z = −depth`, which runs `floor_width` between the walls' corner
//! vertices to the far wall, rising as steeply back to `z = 0`. Beyond the far rim the profile
//! continues level. Every corner carries a fillet of radius `fillet`: the rim's corner vertex
//! lies the fillet's tangent length `fillet·tan(wall_angle/2)` beyond `rim_x`, so that `rim_x`
//! is where the level ground really ends.

use crate::params::{check, ParamError, Rule};
use crate::terrain::profile::Profile;
use crate::terrain::Material;
use serde::{Deserialize, Serialize};

/// Crater geometry (m, rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CraterParams {
    /// x where the level rim plateau ends and the rim's fillet begins (m).
    pub rim_x: f64,
    /// Depth of the floor below the plateau (m), > 0.
    pub depth: f64,
    /// Slope of the inner walls (rad), in (0, 80°].
    pub wall_angle: f64,
    /// Width of the flat floor (m), > 0.
    pub floor_width: f64,
    /// Fillet radius at every corner (m), ≥ 0.
    pub fillet: f64,
}

impl CraterParams {
    /// Validates every field; the error names it as `crater.<field>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        check("crater.rim_x", self.rim_x, Finite)?;
        check("crater.depth", self.depth, Positive)?;
        check("crater.wall_angle", self.wall_angle, Positive)?;
        check("crater.floor_width", self.floor_width, Positive)?;
        check("crater.fillet", self.fillet, NonNegative)?;
        if self.wall_angle > 80f64.to_radians() {
            return Err(ParamError::Invalid {
                field: "crater.wall_angle".into(),
                reason: "must be at most 80 deg (1.396 rad): the terrain is a height field",
                value: self.wall_angle,
            });
        }
        Ok(())
    }

    /// Horizontal run of one wall (m).
    pub fn wall_run(&self) -> f64 {
        self.depth / self.wall_angle.tan()
    }

    /// x of the rim's corner vertex, where plateau and wall would meet unfilleted (m).
    pub fn rim_vertex(&self) -> f64 {
        self.rim_x + self.fillet * (0.5 * self.wall_angle).tan()
    }

    /// x of the corner vertex at the foot of the inner wall, where the floor begins (m).
    pub fn floor_start(&self) -> f64 {
        self.rim_vertex() + self.wall_run()
    }

    /// The vertices `(x, z)` of the profile (m).
    pub fn vertices(&self) -> Vec<(f64, f64)> {
        let run = self.wall_run();
        let x1 = self.rim_vertex();
        let x2 = x1 + run;
        let x3 = x2 + self.floor_width;
        let x4 = x3 + run;
        // The end vertices only set the level run-in and run-out (a profile extrapolates its
        // end segments); they sit far enough out for the fillets to fit.
        let pad = 1.0 + 2.0 * self.fillet;
        vec![
            (self.rim_x - pad, 0.0),
            (x1, 0.0),
            (x2, -self.depth),
            (x3, -self.depth),
            (x4, 0.0),
            (x4 + pad, 0.0),
        ]
    }

    /// The crater as a terrain of `material`; fails, naming the field, when the fillets do not
    /// fit the wall or the floor.
    pub fn terrain(&self, material: Material) -> Result<Profile, ParamError> {
        self.validate()?;
        Profile::new(&self.vertices(), self.fillet, material)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::Terrain;

    #[test]
    fn profile_has_the_plateau_wall_and_floor_it_was_built_from() {
        let c = CraterParams {
            rim_x: 2.0,
            depth: 5.0,
            wall_angle: 60f64.to_radians(),
            floor_width: 6.0,
            fillet: 0.5,
        };
        let t = c.terrain(Material::lunar_regolith()).unwrap();
        assert_eq!(t.height(-10.0, 0.0), 0.0);
        assert_eq!(t.height(c.rim_x, 3.0), 0.0);
        assert!(t.height(c.rim_x + 0.01, 3.0) < 0.0);
        let mid_wall = c.rim_vertex() + 0.5 * c.wall_run();
        assert!((t.height(mid_wall, 0.0) + 2.5).abs() < 1e-12);
        assert!((t.gradient(mid_wall, 0.0).0 + 3f64.sqrt()).abs() < 1e-12);
        let floor = c.floor_start() + 3.0;
        assert!((t.height(floor, 0.0) + 5.0).abs() < 1e-12);
        assert_eq!(t.height(100.0, 0.0), 0.0);
        let steep = CraterParams {
            wall_angle: 1.5,
            ..c
        };
        assert!(steep.terrain(Material::lunar_regolith()).is_err());
    }
}
