//! Static slope limits of the roving rover, computed as the tracked-vehicle paper does for its
//! machine (rigid vehicle, quasi-static): on a slope β the weight's component along the ground,
//! `m g sin β`, and its normal component, `m g cos β`, tip the rover over an edge of its support
//! polygon when the centre of mass's lever along the slope, `h tan β`, passes that edge, and slide
//! it when braked wheels need more than the static friction, `tan β > μ_s`:
//!
//! ```text
//! β_tip = atan(d / h),        β_slip = atan(μ_s)
//! ```
//!
//! with `h` the centre of mass's height above the ground and `d` the horizontal distance from its
//! foot to the support polygon's boundary in the downhill direction (the convex hull of the wheel
//! contact points): heading uphill the rover tips backward (d toward −x), heading downhill
//! forward (+x), across the slope sideways (the nearer of ±y). Leg compliance and the flexible
//! hip are ignored (they lower the tip angles a little).

use super::sim::Roving;
use crate::multibody::elements::WheelContact;
use nalgebra::Vector2;

/// The static limits (rad) and what they come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticLimits {
    /// Heading uphill, tipping backward.
    pub uphill_tip: f64,
    /// Heading downhill, tipping forward.
    pub downhill_tip: f64,
    /// Across the slope, tipping sideways.
    pub cross_slope_tip: f64,
    /// Braked wheels sliding, `atan(μ_s)`.
    pub slip: f64,
    /// Centre-of-mass height above the ground (m).
    pub com_height: f64,
}

impl StaticLimits {
    /// The smallest of the four: the steepest slope the rover stands on in every direction.
    pub fn governing(&self) -> f64 {
        self.uphill_tip
            .min(self.downhill_tip)
            .min(self.cross_slope_tip)
            .min(self.slip)
    }
}

/// The limits of `r` standing on level ground (it is evaluated at its present state: let it
/// settle first).
pub fn static_limits(r: &mut Roving) -> StaticLimits {
    let o = r.outputs();
    let points: Vec<nalgebra::Vector3<f64>> = r
        .multibody()
        .elements
        .iter()
        .filter_map(|e| e.as_any().downcast_ref::<WheelContact>())
        .flat_map(|w| w.contacts.iter().map(|c| c.point))
        .collect();
    let ground = points.iter().map(|p| p.z).sum::<f64>() / points.len().max(1) as f64;
    let h = o.position[2] - ground;
    let hull = convex_hull(points.iter().map(|p| Vector2::new(p.x, p.y)).collect());
    let c = Vector2::new(o.position[0], o.position[1]);
    let reach = |d: Vector2<f64>| ray_to_boundary(&hull, c, d);
    StaticLimits {
        uphill_tip: (reach(Vector2::new(-1.0, 0.0)) / h).atan(),
        downhill_tip: (reach(Vector2::new(1.0, 0.0)) / h).atan(),
        cross_slope_tip: (reach(Vector2::new(0.0, 1.0)).min(reach(Vector2::new(0.0, -1.0))) / h)
            .atan(),
        slip: r.config().env.mu_s.atan(),
        com_height: h,
    }
}

/// Counter-clockwise convex hull (Andrew's monotone chain).
fn convex_hull(mut p: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>| {
        (a - o).x * (b - o).y - (a - o).y * (b - o).x
    };
    let mut hull: Vec<Vector2<f64>> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// Distance from `c` (inside) along the unit `d` to the boundary of the convex polygon `hull`.
fn ray_to_boundary(hull: &[Vector2<f64>], c: Vector2<f64>, d: Vector2<f64>) -> f64 {
    let mut best = f64::INFINITY;
    for k in 0..hull.len() {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        let e = b - a;
        let den = d.x * e.y - d.y * e.x;
        if den.abs() < 1e-15 {
            continue;
        }
        let w = a - c;
        let t = (w.x * e.y - w.y * e.x) / den;
        let s = (w.x * d.y - w.y * d.x) / den;
        if t >= 0.0 && (-1e-12..=1.0 + 1e-12).contains(&s) {
            best = best.min(t);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ray_meets_the_square_where_it_should() {
        let hull = convex_hull(vec![
            Vector2::new(1.0, 1.0),
            Vector2::new(-1.0, 1.0),
            Vector2::new(0.0, 0.0),
            Vector2::new(-1.0, -1.0),
            Vector2::new(1.0, -1.0),
        ]);
        assert_eq!(hull.len(), 4, "the interior point is dropped");
        let c = Vector2::new(0.25, 0.0);
        assert!((ray_to_boundary(&hull, c, Vector2::new(1.0, 0.0)) - 0.75).abs() < 1e-12);
        assert!((ray_to_boundary(&hull, c, Vector2::new(-1.0, 0.0)) - 1.25).abs() < 1e-12);
        assert!((ray_to_boundary(&hull, c, Vector2::new(0.0, 1.0)) - 1.0).abs() < 1e-12);
    }
}
