//! A longitudinal terrain profile: `h(x, y) = z(x)`, a polyline through given vertices with a
//! circular fillet of one radius at every interior vertex, extruded along y (the DRM1 track:
//! flat run-up, climb, plateau, descent).
//!
//! # Geometry
//!
//! Segment i joins vertices `(x_i, z_i)` and `(x_{i+1}, z_{i+1})` at the angle
//! `a_i = atan2(z_{i+1} − z_i, x_{i+1} − x_i)`. At an interior vertex the direction turns by
//! `Δ = a_i − a_{i−1}`; the fillet of radius `r` is tangent to both segments at the distance
//! `T = r·tan(|Δ|/2)` from the vertex along each. Its centre lies `r` from the first tangent
//! point along the segment's normal `(−sin a, cos a)`: above the ground for a concave corner
//! (Δ > 0, foot of a climb), below it for a convex one (Δ < 0, crest). On the arc
//! `z = c_z ∓ √(r² − (x − c_x)²)` (− concave, + convex). The tangent lengths of neighbouring
//! fillets must fit in their segment. Before the first and after the last vertex the profile
//! continues with the slope of the end segment.
//!
//! Choosing `r` at least the wheel radius at concave corners keeps the contact of a wheel with
//! the profile a single point (a wheel in a sharper corner touches both faces), which is what
//! [`super::Terrain::has_edges_near`] = false promises.

use super::ground::{Material, Terrain};
use crate::params::ParamError;
use serde::{Deserialize, Serialize};

/// One piece of the filleted profile over `[x0, x1]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
enum Piece {
    /// `z = z0 + slope·(x − x0)`.
    Line {
        x0: f64,
        x1: f64,
        z0: f64,
        slope: f64,
    },
    /// Circle arc about `(cx, cz)` of radius `r`; `lower` = the lower half (concave corner).
    Arc {
        x0: f64,
        x1: f64,
        cx: f64,
        cz: f64,
        r: f64,
        lower: bool,
    },
}

impl Piece {
    fn x1(&self) -> f64 {
        match *self {
            Piece::Line { x1, .. } | Piece::Arc { x1, .. } => x1,
        }
    }

    /// Height (m) and slope dz/dx (-) at `x`.
    fn eval(&self, x: f64) -> (f64, f64) {
        match *self {
            Piece::Line { x0, z0, slope, .. } => (z0 + slope * (x - x0), slope),
            Piece::Arc {
                cx, cz, r, lower, ..
            } => {
                let u = x - cx;
                let s = (r * r - u * u).max(1e-300).sqrt();
                if lower {
                    (cz - s, u / s)
                } else {
                    (cz + s, -u / s)
                }
            }
        }
    }
}

/// A filleted longitudinal profile extruded along y (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    pieces: Vec<Piece>,
    /// The vertices it was built from (m).
    vertices: Vec<(f64, f64)>,
    /// Fillet radius (m).
    fillet: f64,
    material: Material,
}

impl Profile {
    /// The profile through `vertices` `(x, z)` (m, x strictly increasing, at least two) with
    /// fillet radius `fillet` (m, ≥ 0) at every interior vertex. Fails, naming the vertex, when x
    /// does not increase or two fillets overlap.
    pub fn new(
        vertices: &[(f64, f64)],
        fillet: f64,
        material: Material,
    ) -> Result<Self, ParamError> {
        let bad = |field: String, reason: &'static str, value: f64| {
            Err(ParamError::Invalid {
                field,
                reason,
                value,
            })
        };
        if vertices.len() < 2 {
            return bad(
                "profile.vertices".into(),
                "needs at least two vertices",
                vertices.len() as f64,
            );
        }
        if !(fillet >= 0.0 && fillet.is_finite()) {
            return bad("profile.fillet".into(), "must be finite and >= 0", fillet);
        }
        for (i, w) in vertices.windows(2).enumerate() {
            if w[1].0.is_nan() || w[1].0 <= w[0].0 || !w[1].1.is_finite() || !w[0].1.is_finite() {
                return bad(
                    format!("profile.vertices[{}].x", i + 1),
                    "x must increase strictly (finite)",
                    w[1].0,
                );
            }
        }
        let angle = |i: usize| {
            let (a, b) = (vertices[i], vertices[i + 1]);
            (b.1 - a.1).atan2(b.0 - a.0)
        };
        let seg_len = |i: usize| {
            let (a, b) = (vertices[i], vertices[i + 1]);
            (b.0 - a.0).hypot(b.1 - a.1)
        };
        // Tangent length at each vertex (0 at the ends).
        let n = vertices.len();
        let mut tan_len = vec![0.0; n];
        for (i, t) in tan_len.iter_mut().enumerate().take(n - 1).skip(1) {
            let turn = angle(i) - angle(i - 1);
            *t = fillet * (0.5 * turn.abs()).tan();
        }
        for i in 0..n - 1 {
            if tan_len[i] + tan_len[i + 1] > seg_len(i) * (1.0 + 1e-12) {
                return bad(
                    format!("profile.vertices[{}]", i + 1),
                    "fillets of neighbouring vertices overlap (segment too short for the radius)",
                    seg_len(i),
                );
            }
        }
        let mut pieces = Vec::new();
        // Start of the current straight part: the previous tangent point.
        let mut start = vertices[0];
        for i in 0..n - 1 {
            let a = angle(i);
            let (c, s) = (a.cos(), a.sin());
            let end_vertex = vertices[i + 1];
            let t = tan_len[i + 1];
            let tp1 = (end_vertex.0 - t * c, end_vertex.1 - t * s);
            if tp1.0 > start.0 {
                pieces.push(Piece::Line {
                    x0: start.0,
                    x1: tp1.0,
                    z0: start.1,
                    slope: s / c,
                });
            }
            if i + 1 < n - 1 && t > 0.0 {
                let a2 = angle(i + 1);
                let lower = a2 > a;
                let sign = if lower { 1.0 } else { -1.0 };
                let (cx, cz) = (tp1.0 - sign * fillet * s, tp1.1 + sign * fillet * c);
                let tp2 = (end_vertex.0 + t * a2.cos(), end_vertex.1 + t * a2.sin());
                pieces.push(Piece::Arc {
                    x0: tp1.0,
                    x1: tp2.0,
                    cx,
                    cz,
                    r: fillet,
                    lower,
                });
                start = tp2;
            } else {
                start = end_vertex;
            }
        }
        Ok(Self {
            pieces,
            vertices: vertices.to_vec(),
            fillet,
            material,
        })
    }

    /// The vertices `(x, z)` (m).
    pub fn vertices(&self) -> &[(f64, f64)] {
        &self.vertices
    }

    /// The fillet radius (m).
    pub fn fillet(&self) -> f64 {
        self.fillet
    }

    /// Height (m) and slope dz/dx (-) at `x`.
    pub fn eval(&self, x: f64) -> (f64, f64) {
        // Binary search on the pieces' right ends; beyond the ends the end pieces extrapolate
        // (they are lines: an end vertex has no fillet).
        let i = self.pieces.partition_point(|p| p.x1() < x);
        let piece = &self.pieces[i.min(self.pieces.len() - 1)];
        piece.eval(x)
    }
}

impl Terrain for Profile {
    fn height(&self, x: f64, _y: f64) -> f64 {
        self.eval(x).0
    }
    fn gradient(&self, x: f64, _y: f64) -> (f64, f64) {
        (self.eval(x).1, 0.0)
    }
    fn material(&self, _x: f64, _y: f64) -> &Material {
        &self.material
    }
}
