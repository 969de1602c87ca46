//! Rectangular blocks with filleted edges standing on a base terrain (the DRM2 obstacles).
//!
//! # Geometry
//!
//! A [`Block`] is a box of plan size `length × width` (along its own u, v axes; u is turned by
//! `yaw` from world x), centred in plan on `(cx, cy)`, whose top face is at the height `top`
//! and which reaches down into the base ground (its bottom is buried at `top − depth`). Every
//! edge is rounded with the fillet radius `r` (≤ half the smallest side): in plan its outline is
//! a rounded rectangle, the top edges are quarter-circles. With the inner rectangle (the plan
//! shrunk by `r`) and `d` the plan distance of a point from it, the block's surface height is
//!
//! ```text
//! h_b = top                          d ≤ 0    (top face)
//! h_b = top − r + √(r² − d²)          0 < d < r (top fillet)
//! ```
//!
//! and below the fillet its faces are vertical. The terrain is the union of the base and the
//! blocks: `h = max(h_base, h_b)`. Its signed distance is `min(d_base, d_block)` with the exact
//! distance of the rounded box (`q = |p_local| − (b − r)`, `d = |max(q, 0)| + min(max q_i, 0) −
//! r`), so a wheel pressed against a face is pushed back along the face normal. The material at
//! a point is the block's where a block is the top surface there.

use super::ground::{Material, Terrain};
use crate::params::ParamError;
use nalgebra::{Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// One block with filleted edges (see the module docs); lengths in m, angles in rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Plan centre x (m).
    pub cx: f64,
    /// Plan centre y (m).
    pub cy: f64,
    /// Size along the block's u axis (m).
    pub length: f64,
    /// Size along the block's v axis (m).
    pub width: f64,
    /// Height of the top face (m, world z).
    pub top: f64,
    /// How far the block reaches below its top (m); must reach below the base ground.
    pub depth: f64,
    /// Turn of the u axis from world x about z (rad).
    #[serde(default)]
    pub yaw: f64,
    /// Edge fillet radius (m).
    pub fillet: f64,
    /// Index into the terrain's block materials (0 = the first).
    #[serde(default)]
    pub material: usize,
}

impl Block {
    /// Plan coordinates (u, v) of world `(x, y)`.
    fn local(&self, x: f64, y: f64) -> Vector2<f64> {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.cx, y - self.cy);
        Vector2::new(c * dx + s * dy, -s * dx + c * dy)
    }

    /// World direction of a plan vector (u, v).
    fn world(&self, w: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.yaw.sin_cos();
        Vector2::new(c * w.x - s * w.y, s * w.x + c * w.y)
    }

    /// Plan distance from the inner (shrunk) rectangle (m, ≤ 0 inside it) and its outward plan
    /// direction in world axes.
    fn plan_distance(&self, x: f64, y: f64) -> (f64, Vector2<f64>) {
        let p = self.local(x, y);
        let half = Vector2::new(
            0.5 * self.length - self.fillet,
            0.5 * self.width - self.fillet,
        );
        let q = Vector2::new(p.x.abs() - half.x, p.y.abs() - half.y);
        let outside = Vector2::new(q.x.max(0.0), q.y.max(0.0));
        let d_out = outside.norm();
        if d_out > 0.0 {
            let dir = Vector2::new(outside.x * p.x.signum(), outside.y * p.y.signum()) / d_out;
            (d_out, self.world(dir))
        } else {
            (q.x.max(q.y), Vector2::zeros())
        }
    }

    /// Block surface height (m) and gradient where the block is (None outside its outline).
    fn height(&self, x: f64, y: f64) -> Option<(f64, Vector2<f64>)> {
        let (d, dir) = self.plan_distance(x, y);
        if d <= 0.0 {
            return Some((self.top, Vector2::zeros()));
        }
        let r = self.fillet;
        if d >= r {
            return None;
        }
        let s = (r * r - d * d).max(1e-300).sqrt();
        Some((self.top - r + s, dir * (-d / s)))
    }

    /// Exact signed distance (m) of `p` to the rounded box and the outward unit normal.
    fn distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let pl = self.local(p.x, p.y);
        let r = self.fillet;
        let half_h = 0.5 * self.depth;
        let pz = p.z - (self.top - half_h);
        let local = Vector3::new(pl.x, pl.y, pz);
        let b = Vector3::new(0.5 * self.length - r, 0.5 * self.width - r, half_h - r);
        let q = local.abs() - b;
        let outside = q.map(|v| v.max(0.0));
        let out_norm = outside.norm();
        let (d, n_local) = if out_norm > 0.0 {
            let n =
                outside.component_mul(&local.map(|v| if v < 0.0 { -1.0 } else { 1.0 })) / out_norm;
            (out_norm - r, n)
        } else {
            // Inside the inner box: the nearest face is along the axis of largest q.
            let k = if q.x >= q.y && q.x >= q.z {
                0
            } else if q.y >= q.z {
                1
            } else {
                2
            };
            let mut n = Vector3::zeros();
            n[k] = if local[k] < 0.0 { -1.0 } else { 1.0 };
            (q[k] - r, n)
        };
        let plan = self.world(Vector2::new(n_local.x, n_local.y));
        (d, Vector3::new(plan.x, plan.y, n_local.z))
    }

    fn validate(&self, i: usize, materials: usize) -> Result<(), ParamError> {
        let bad = |field: &str, reason, value| {
            Err(ParamError::Invalid {
                field: format!("blocks[{i}].{field}"),
                reason,
                value,
            })
        };
        for (name, v) in [
            ("cx", self.cx),
            ("cy", self.cy),
            ("top", self.top),
            ("yaw", self.yaw),
        ] {
            if !v.is_finite() {
                return bad(name, "must be finite", v);
            }
        }
        for (name, v) in [
            ("length", self.length),
            ("width", self.width),
            ("depth", self.depth),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return bad(name, "must be finite and > 0", v);
            }
        }
        let max_r = 0.5 * self.length.min(self.width).min(self.depth);
        if !(self.fillet >= 0.0 && self.fillet <= max_r) {
            return bad(
                "fillet",
                "must be >= 0 and at most half the smallest side",
                self.fillet,
            );
        }
        if self.material >= materials {
            return bad("material", "names no block material", self.material as f64);
        }
        Ok(())
    }

    /// Largest plan distance of the block's outline from its centre (m).
    fn plan_radius(&self) -> f64 {
        0.5 * self.length.hypot(self.width)
    }
}

/// Blocks standing on a base terrain (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Blocks<B> {
    base: B,
    blocks: Vec<Block>,
    materials: Vec<Material>,
}

impl<B: Terrain> Blocks<B> {
    /// `blocks` on `base`, each naming one of `materials` (at least one). Fails naming the block
    /// and field.
    pub fn new(base: B, blocks: Vec<Block>, materials: Vec<Material>) -> Result<Self, ParamError> {
        if materials.is_empty() {
            return Err(ParamError::Invalid {
                field: "blocks.materials".into(),
                reason: "needs at least one block material",
                value: 0.0,
            });
        }
        for (i, b) in blocks.iter().enumerate() {
            b.validate(i, materials.len())?;
            let ground = base.height(b.cx, b.cy);
            if b.top - b.depth > ground {
                return Err(ParamError::Invalid {
                    field: format!("blocks[{i}].depth"),
                    reason: "the block must reach down into the base ground",
                    value: b.depth,
                });
            }
        }
        Ok(Self {
            base,
            blocks,
            materials,
        })
    }

    /// The base terrain.
    pub fn base(&self) -> &B {
        &self.base
    }

    /// The blocks.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// The highest block surface at `(x, y)` if it is above the base: (height, gradient, block).
    fn top_block(&self, x: f64, y: f64) -> Option<(f64, Vector2<f64>, &Block)> {
        let base = self.base.height(x, y);
        let mut best: Option<(f64, Vector2<f64>, &Block)> = None;
        for b in &self.blocks {
            if let Some((h, g)) = b.height(x, y) {
                if h > base && best.as_ref().is_none_or(|(hb, _, _)| h > *hb) {
                    best = Some((h, g, b));
                }
            }
        }
        best
    }
}

impl<B: Terrain> Terrain for Blocks<B> {
    fn height(&self, x: f64, y: f64) -> f64 {
        match self.top_block(x, y) {
            Some((h, _, _)) => h,
            None => self.base.height(x, y),
        }
    }
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        match self.top_block(x, y) {
            Some((_, g, _)) => (g.x, g.y),
            None => self.base.gradient(x, y),
        }
    }
    fn material(&self, x: f64, y: f64) -> &Material {
        match self.top_block(x, y) {
            Some((_, _, b)) => &self.materials[b.material],
            None => self.base.material(x, y),
        }
    }
    fn distance(&self, p: &Point3<f64>) -> (f64, Vector3<f64>) {
        let mut best = self.base.distance(p);
        for b in &self.blocks {
            let d = b.distance(p);
            if d.0 < best.0 {
                best = d;
            }
        }
        best
    }
    fn has_edges_near(&self, x: f64, y: f64, radius: f64) -> bool {
        self.blocks
            .iter()
            .any(|b| (x - b.cx).hypot(y - b.cy) < radius + b.plan_radius())
            || self.base.has_edges_near(x, y, radius)
    }
}
