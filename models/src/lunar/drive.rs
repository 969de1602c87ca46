//! Drive commands: a target speed of the core along its heading and a path curvature, turned
//! into wheel speed targets (the traction motors' speed loop) and steering angles.
//!
//! Explicitly steered rovers (RB, HBD; thesis eq. 6.2-6.3 and Listing 6.1, double Ackermann):
//! for a turn of radius `R = 1/κ` about a centre on the left (κ > 0) every wheel turns about the
//! same instantaneous centre; a corner wheel at `(x_i, y_i)` (core frame) is steered by
//! `atan(x_i/(R − y_i))` and rolls at `Ω·√((R − y_i)² + x_i²)/r_w` with `Ω = v/R`; a middle
//! wheel (x_i = 0) at `Ω (R − y_i)/r_w`. Skid-steered rovers (2BG, 4WA; eq. 6.6-6.7): no
//! steering, each side at `Ω (R − y_i)/r_w` with the commanded radius shrunk by the over-steer
//! factor χ (`R = χ R_target`, thesis χ = 0.30).

use super::description::MotorRole;
use super::rover::Rover;
use crate::multibody::elements::{JointActuator, WheelContact};

/// A drive command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// Target speed of the core along its heading (m/s).
    pub speed: f64,
    /// Path curvature (1/m), positive to the left; 0 for straight.
    pub curvature: f64,
    /// Skid-steer over-steer factor χ (-), applied to the radius of skid-steered rovers.
    pub chi: f64,
}

impl Drive {
    /// Straight at `speed` (m/s).
    pub fn straight(speed: f64) -> Self {
        Self {
            speed,
            curvature: 0.0,
            chi: 1.0,
        }
    }
}

impl Rover {
    /// Whether the rover has steering motors.
    pub fn steers(&self) -> bool {
        self.motors.iter().any(|m| m.role == MotorRole::Steer)
    }

    /// Applies `drive`: traction targets and steering angles for every wheel. With
    /// `a = 1 − κ y_i`: a corner wheel of a steered rover turns by `atan(κ x_i / a)` and rolls
    /// at `v √(a² + (κ x_i)²)/r_w`; any other wheel rolls at `v a / r_w` (smooth through κ = 0).
    pub fn set_drive(&mut self, drive: &Drive) {
        let steered = self.steers();
        let k = if steered {
            drive.curvature
        } else {
            drive.curvature / drive.chi.max(1e-6)
        };
        // Wheel centres in the core frame: the zero pose with the core at the origin.
        let q = self.system.tree.zero_q();
        let y0 = self.system.state(&q, &vec![0.0; self.system.tree.nv()]);
        self.system.evaluate(0.0, &y0);
        // (wheel body, its parent, wheel rate target, steering angle)
        let mut targets = Vec::new();
        for &w in &self.wheels {
            let c: &WheelContact = self.system.element(w).expect("wheel element");
            let p = self
                .system
                .tree
                .point_position(&self.system.ws, c.body, &c.centre);
            let a = 1.0 - k * p.y;
            let (factor, steer) = if steered && p.x.abs() > 1e-6 {
                (
                    (a * a + (k * p.x).powi(2)).sqrt() * a.signum(),
                    (k * p.x / a).atan(),
                )
            } else {
                (a, 0.0)
            };
            let parent = self.system.tree.bodies()[c.body].parent;
            targets.push((c.body, parent, drive.speed * factor / c.radius, steer));
        }
        for m in &self.motors {
            let a: &mut JointActuator = self.system.element_mut(m.element).expect("motor element");
            match m.role {
                MotorRole::Traction => {
                    if let Some(t) = targets.iter().find(|t| t.0 == m.body) {
                        a.target_rate = t.2;
                    }
                }
                MotorRole::Steer => {
                    if let Some(t) = targets.iter().find(|t| t.1 == Some(m.body)) {
                        a.target = t.3;
                    }
                }
                MotorRole::Pose => {}
            }
        }
    }
}
