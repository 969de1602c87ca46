//! Drive commands: a target speed of the core along its heading and a path curvature, turned
//! into wheel speed targets (the traction law's ω*) and steering angles.
//!
//! Explicitly steered rovers (RB, HBD; thesis eq. 6.2-6.3 and Listing 6.1, double Ackermann):
//! for a turn of radius `R = 1/κ` about a centre on the left (κ > 0) every wheel turns about the
//! same instantaneous centre; a corner wheel at `(x_i, y_i)` (core frame) is steered by
//! `atan(x_i/(R − y_i))` and rolls at `Ω·√((R − y_i)² + x_i²)/r_w` with `Ω = v/R`; a middle
//! wheel (x_i = 0) at `Ω (R − y_i)/r_w`. Skid-steered rovers (2BG, 4WA; eq. 6.6-6.7): no
//! steering, each side at `Ω (R − y_i)/r_w` with the commanded radius shrunk by the over-steer
//! factor χ (`R = χ R_target`, thesis χ = 0.30).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A drive command.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Drive {
    /// Target speed of the core along its heading (m/s).
    pub speed: f64,
    /// Path curvature (1/m), positive to the left; 0 for straight.
    pub curvature: f64,
    /// Skid-steer over-steer factor χ (-), applied to the radius of skid-steered rovers.
    pub chi: f64,
    /// Commanded core height offset `var_h` of the pose laws (m, positive raises the core).
    pub height: f64,
    /// Whether the pose laws level the core (false: the legs hold their rest angles).
    pub pose: bool,
}

impl Drive {
    /// Standing still, legs levelling.
    pub fn stop() -> Self {
        Self::straight(0.0)
    }

    /// Straight at `speed` (m/s).
    pub fn straight(speed: f64) -> Self {
        Self {
            speed,
            curvature: 0.0,
            chi: 1.0,
            height: 0.0,
            pose: true,
        }
    }

    /// On a circle of `radius` (m, positive to the left) at `speed` (m/s), skid steering
    /// over-steered by `chi`.
    pub fn turn(speed: f64, radius: f64, chi: f64) -> Self {
        Self {
            curvature: 1.0 / radius,
            chi,
            ..Self::straight(speed)
        }
    }
}

/// Wheel-speed target (rad/s) and steering angle (rad) of each wheel, from its rest position in
/// the core frame and its radius (m). With `a = 1 − κ y_i`: a corner wheel of a steered rover
/// turns by `atan(κ x_i / a)` and rolls at `v √(a² + (κ x_i)²)/r_w`; any other wheel rolls at
/// `v a / r_w` (smooth through κ = 0).
pub fn wheel_targets(
    wheels: &[(Vector3<f64>, f64)],
    steered: bool,
    drive: &Drive,
) -> Vec<(f64, f64)> {
    let k = if steered {
        drive.curvature
    } else {
        drive.curvature / drive.chi.max(1e-6)
    };
    wheels
        .iter()
        .map(|(p, radius)| {
            let a = 1.0 - k * p.y;
            let (factor, steer) = if steered && p.x.abs() > 1e-6 {
                (
                    (a * a + (k * p.x).powi(2)).sqrt() * a.signum(),
                    (k * p.x / a).atan(),
                )
            } else {
                (a, 0.0)
            };
            (drive.speed * factor / radius, steer)
        })
        .collect()
}
