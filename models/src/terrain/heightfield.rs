//! A height field: heights on a regular grid, bilinear between the nodes (the terrain of the
//! tracked vehicle and of any measured or generated ground).
//!
//! Grid node `(i, j)` (i along x, j along y) sits at `(x0 + i·dx, y0 + j·dy)` with height
//! `z[j·nx + i]`. Inside a cell with local coordinates `s, t ∈ [0, 1]` the surface is the
//! bilinear patch `h = (1−s)(1−t) z00 + s(1−t) z10 + (1−s)t z01 + st z11`, continuous across
//! cells; its gradient is the patch's (continuous along a cell edge in the direction of that
//! edge, possibly not across it: the normal is piecewise smooth). Outside the grid the height of
//! the nearest edge node row is continued flat (gradient 0 across the border).

use super::ground::{Material, Terrain};
use crate::params::ParamError;
use serde::{Deserialize, Serialize};

/// A regular-grid height field (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeightField {
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
    nx: usize,
    ny: usize,
    z: Vec<f64>,
    material: Material,
}

impl HeightField {
    /// A grid of `nx × ny` nodes (each ≥ 2) from `(x0, y0)` with spacings `dx`, `dy` (m, > 0) and
    /// heights `z` (m, row-major in y: `z[j·nx + i]`, all finite).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        (x0, y0): (f64, f64),
        (dx, dy): (f64, f64),
        (nx, ny): (usize, usize),
        z: Vec<f64>,
        material: Material,
    ) -> Result<Self, ParamError> {
        let bad = |field: &str, reason, value| {
            Err(ParamError::Invalid {
                field: format!("heightfield.{field}"),
                reason,
                value,
            })
        };
        if !(dx > 0.0 && dx.is_finite()) {
            return bad("dx", "must be finite and > 0", dx);
        }
        if !(dy > 0.0 && dy.is_finite()) {
            return bad("dy", "must be finite and > 0", dy);
        }
        if nx < 2 || ny < 2 {
            return bad("nx", "a grid needs at least 2 x 2 nodes", nx.min(ny) as f64);
        }
        if z.len() != nx * ny {
            return bad("z", "must hold nx*ny heights", z.len() as f64);
        }
        if let Some(k) = z.iter().position(|v| !v.is_finite()) {
            return bad(&format!("z[{k}]"), "must be finite", z[k]);
        }
        if !(x0.is_finite() && y0.is_finite()) {
            return bad("x0", "origin must be finite", x0);
        }
        Ok(Self {
            x0,
            y0,
            dx,
            dy,
            nx,
            ny,
            z,
            material,
        })
    }

    /// A grid sampling `f(x, y)` (m) at its nodes.
    pub fn from_fn(
        origin: (f64, f64),
        spacing: (f64, f64),
        (nx, ny): (usize, usize),
        material: Material,
        f: impl Fn(f64, f64) -> f64,
    ) -> Result<Self, ParamError> {
        let mut z = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                z.push(f(
                    origin.0 + i as f64 * spacing.0,
                    origin.1 + j as f64 * spacing.1,
                ));
            }
        }
        Self::new(origin, spacing, (nx, ny), z, material)
    }

    /// Cell index and local coordinate along one axis; `inside` is false beyond the grid.
    fn locate(v: f64, v0: f64, d: f64, n: usize) -> (usize, f64, bool) {
        let u = (v - v0) / d;
        if u <= 0.0 {
            (0, 0.0, u >= 0.0)
        } else if u >= (n - 1) as f64 {
            (n - 2, 1.0, u <= (n - 1) as f64)
        } else {
            let i = u.floor() as usize;
            (i, u - i as f64, true)
        }
    }

    /// Height (m) and gradient at `(x, y)`.
    fn eval(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let (i, s, in_x) = Self::locate(x, self.x0, self.dx, self.nx);
        let (j, t, in_y) = Self::locate(y, self.y0, self.dy, self.ny);
        let z = |i: usize, j: usize| self.z[j * self.nx + i];
        let (z00, z10, z01, z11) = (z(i, j), z(i + 1, j), z(i, j + 1), z(i + 1, j + 1));
        let h =
            (1.0 - s) * (1.0 - t) * z00 + s * (1.0 - t) * z10 + (1.0 - s) * t * z01 + s * t * z11;
        let hx = if in_x {
            ((1.0 - t) * (z10 - z00) + t * (z11 - z01)) / self.dx
        } else {
            0.0
        };
        let hy = if in_y {
            ((1.0 - s) * (z01 - z00) + s * (z11 - z10)) / self.dy
        } else {
            0.0
        };
        (h, hx, hy)
    }
}

impl Terrain for HeightField {
    fn height(&self, x: f64, y: f64) -> f64 {
        self.eval(x, y).0
    }
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (_, hx, hy) = self.eval(x, y);
        (hx, hy)
    }
    fn material(&self, _x: f64, _y: f64) -> &Material {
        &self.material
    }
}
