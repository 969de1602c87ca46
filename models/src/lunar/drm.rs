//! The design reference missions' terrains (lunar rover thesis §5.1), in the world frame of
//! [`crate::terrain`] (x along the track, z up), all on the thesis's regolith
//! ([`Material::lunar_regolith`]) with wider stiction-transition speeds ([`regolith`]; why: the
//! [`super`] module docs).
//!
//! - DRM1, slope climbing: a flat run-up, a 30° climb, a 1 m plateau, a 35° descent, a flat
//!   run-out. The thesis's Figure 5.1 is not in the text: the plateau height (1.0 m), run-up and
//!   run-out lengths (6 m each) are ours; every corner is filleted with 0.5 m, more than the wheel
//!   radius, so a wheel touches the profile at one point (the thesis fillets every edge too).
//! - DRM2, obstacles: a 30 m × 3 m flat track with blocks of 100, 200, 300 and 400 mm under one
//!   side at a time (left, right, alternating), one every 3 m from x = 3 m. Block plan size
//!   (0.5 m along the track, 0.8 m across, centred under the wheel track y = ±0.625) and the
//!   20 mm edge fillet are ours.
//! - DRM3, steering: a flat 27 m × 25 m platform (flat ground: the platform's edges are not
//!   modelled; a run that leaves it is reported by its position).

use super::super::terrain::blocks::{Block, Blocks};
use super::super::terrain::profile::Profile;
use super::super::terrain::{Material, PlaneTerrain, Terrain};
use std::sync::Arc;

/// The regolith of every DRM terrain: the thesis's contact and friction coefficients with
/// v_s = [`STICTION_SPEED`] and v_d = [`TRANSITION_SPEED`] (why: the [`super`] module docs).
pub fn regolith() -> Material {
    Material {
        v_s: STICTION_SPEED,
        v_d: TRANSITION_SPEED,
        ..Material::lunar_regolith()
    }
}

/// Stiction velocity v_s of the DRM regolith (m/s), ours.
pub const STICTION_SPEED: f64 = 0.05;
/// Transition velocity v_d of the DRM regolith (m/s), ours.
pub const TRANSITION_SPEED: f64 = 0.15;

/// DRM1 plateau height (m).
pub const DRM1_HEIGHT: f64 = 1.0;
/// DRM1 run-up before the climb (m).
pub const DRM1_RUN_UP: f64 = 6.0;
/// DRM1 corner fillet radius (m).
pub const DRM1_FILLET: f64 = 0.5;

/// The DRM1 profile's vertices `(x, z)`: start of the climb at x = [`DRM1_RUN_UP`].
pub fn drm1_vertices() -> Vec<(f64, f64)> {
    let h = DRM1_HEIGHT;
    let x1 = DRM1_RUN_UP;
    let x2 = x1 + h / 30f64.to_radians().tan();
    let x3 = x2 + 1.0;
    let x4 = x3 + h / 35f64.to_radians().tan();
    vec![
        (-5.0, 0.0),
        (x1, 0.0),
        (x2, h),
        (x3, h),
        (x4, 0.0),
        (x4 + 6.0, 0.0),
    ]
}

/// DRM1: slope climbing.
pub fn drm1() -> Arc<dyn Terrain> {
    Arc::new(
        Profile::new(&drm1_vertices(), DRM1_FILLET, regolith()).expect("DRM1 profile is valid"),
    )
}

/// DRM2 block heights in order (m) and sides (+1 left, −1 right).
pub const DRM2_BLOCKS: [(f64, f64); 8] = [
    (0.1, 1.0),
    (0.1, -1.0),
    (0.2, 1.0),
    (0.2, -1.0),
    (0.3, 1.0),
    (0.3, -1.0),
    (0.4, 1.0),
    (0.4, -1.0),
];

/// DRM2: obstacles.
pub fn drm2() -> Arc<dyn Terrain> {
    let blocks = DRM2_BLOCKS
        .iter()
        .enumerate()
        .map(|(i, &(h, side))| Block {
            cx: 3.0 + 3.0 * i as f64,
            cy: 0.625 * side,
            length: 0.5,
            width: 0.8,
            top: h,
            depth: h + 0.2,
            yaw: 0.0,
            fillet: 0.02,
            material: 0,
        })
        .collect();
    Arc::new(
        Blocks::new(
            PlaneTerrain::flat(0.0, regolith()),
            blocks,
            vec![regolith()],
        )
        .expect("DRM2 blocks are valid"),
    )
}

/// DRM3: the flat steering platform.
pub fn drm3() -> Arc<dyn Terrain> {
    Arc::new(PlaneTerrain::flat(0.0, regolith()))
}
