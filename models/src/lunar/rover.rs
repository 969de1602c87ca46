//! A lunar rover built from its [`Description`]: the tree, one [`WheelContact`] per wheel on a
//! terrain, the springs and hard stops, and the [`LunarController`] that drives every motor,
//! placed on the ground and ready to integrate ([`crate::integrate::dynamic::Rk4Dyn`] with
//! [`super::STEP`]).
//!
//! A new rover stands still ([`Drive::stop`]): traction motors brake, steering and pose motors
//! hold the rest angles (the legs level the core on the road once the pose laws see it).

use super::control::LunarController;
use super::description::{Description, DescriptionError};
use super::drive::Drive;
use crate::contact::NormalLaw;
use crate::multibody::elements::{HardStop, JointSpringDamper, WheelContact};
use crate::multibody::pose::{from_roll_pitch_yaw, roll_pitch_yaw_of};
use crate::multibody::system::Multibody;
use crate::terrain::Terrain;
use nalgebra::Vector3;
use std::sync::Arc;

/// The stiction load of every wheel as a multiple of its share of the weight on level ground
/// (see [`WheelContact::stiction_load`]).
pub const STICTION_LOAD_FACTOR: f64 = 1.5;

/// A rover ready to integrate.
#[derive(Clone)]
pub struct Rover {
    /// The description it was built from.
    pub description: Description,
    /// Tree + elements + controller.
    pub system: Multibody,
    /// Element index of each wheel contact, in description order.
    pub wheels: Vec<usize>,
}

impl Rover {
    /// Builds `description` on `terrain`.
    pub fn new(
        description: Description,
        terrain: Arc<dyn Terrain>,
    ) -> Result<Self, DescriptionError> {
        let tree = description.tree()?;
        let mut system = Multibody::new(tree);
        let mut wheels = Vec::new();
        let static_load =
            system.tree.mass() * description.rover.gravity / description.wheel.len().max(1) as f64;
        for (k, w) in description.wheel.iter().enumerate() {
            let body = description.body_index(&w.body, format!("wheel[{k}].body"))?;
            let mut c = WheelContact::new(
                body,
                Vector3::from(w.centre),
                Vector3::from(w.axle),
                *w.radius.get_ref(),
                w.width,
                w.slices,
                terrain.clone(),
            );
            c.stiction_load = STICTION_LOAD_FACTOR * static_load;
            wheels.push(system.add(Box::new(c)));
        }
        for (k, s) in description.spring.iter().enumerate() {
            let body = description.joint_body(&s.joint, format!("spring[{k}].joint"))?;
            let e = JointSpringDamper::new(&system.tree, body, s.stiffness, s.damping, s.rest);
            system.add(Box::new(e));
        }
        for (k, s) in description.stop.iter().enumerate() {
            let body = description.joint_body(&s.joint, format!("stop[{k}].joint"))?;
            let law = NormalLaw {
                stiffness: s.stiffness,
                exponent: s.exponent,
                damping: s.damping,
                damping_depth: s.depth,
            };
            system.add(Box::new(HardStop::new(
                &system.tree,
                body,
                s.lower,
                s.upper,
                law,
            )));
        }
        let controller = LunarController::new(&description, &system, &wheels)?;
        system.controller = Some(Box::new(controller));
        Ok(Self {
            description,
            system,
            wheels,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &LunarController {
        self.system
            .controller
            .as_ref()
            .and_then(|c| c.as_any().downcast_ref())
            .expect("a rover has its controller")
    }

    /// The controller, mutably.
    pub fn controller_mut(&mut self) -> &mut LunarController {
        self.system
            .controller
            .as_mut()
            .and_then(|c| c.as_any_mut().downcast_mut())
            .expect("a rover has its controller")
    }

    /// Applies a drive command (see [`super::drive`]).
    pub fn set_drive(&mut self, drive: &Drive) {
        self.controller_mut().set_drive(*drive);
    }

    /// Whether the rover has steering motors.
    pub fn steers(&self) -> bool {
        self.controller().steered
    }

    /// The state with the core at `(x, y)` heading `yaw` and turned by `roll`, `pitch` (rad),
    /// all joints at zero, lowered so that the lowest wheel just touches the terrain, at rest.
    pub fn state_on_ground(&mut self, x: f64, y: f64, roll: f64, pitch: f64, yaw: f64) -> Vec<f64> {
        let mut q = self.system.tree.zero_q();
        let r = from_roll_pitch_yaw(roll, pitch, yaw);
        q[3..7].copy_from_slice(&[r.w, r.i, r.j, r.k]);
        q[0] = x;
        q[1] = y;
        q[2] = self.description.rover.height + self.terrain().height(x, y);
        let v = vec![0.0; self.system.tree.nv()];
        // Clearance of each wheel: the terrain distance of its centre minus its radius.
        for _ in 0..3 {
            let y0 = self.system.state(&q, &v);
            self.system.evaluate(0.0, &y0);
            let mut gap = f64::INFINITY;
            for &w in &self.wheels {
                let c: &WheelContact = self.system.element(w).expect("wheel element");
                let centre = self
                    .system
                    .tree
                    .point_position(&self.system.ws, c.body, &c.centre);
                // The distance of the centre less the radius (the wheel's tilt in its plane is
                // ignored: the wheels stand near upright).
                let (d, _) = c.terrain().distance(&centre.into());
                gap = gap.min(d - c.radius);
            }
            q[2] -= gap;
        }
        self.system.state(&q, &v)
    }

    /// The terrain the wheels touch.
    pub fn terrain(&self) -> Arc<dyn Terrain> {
        let w = self.wheels[0];
        let c: &WheelContact = self.system.element(w).expect("wheel element");
        c.terrain().clone()
    }

    /// Normal load of each wheel at the last evaluation (N).
    pub fn wheel_loads(&self) -> Vec<f64> {
        self.wheels
            .iter()
            .map(|&w| {
                self.system
                    .element::<WheelContact>(w)
                    .expect("wheel element")
                    .load
            })
            .collect()
    }

    /// Electrical power of each motor at the last evaluation (W): `|τω| + R (τ/K_t)²`.
    pub fn motor_powers(&self) -> Vec<f64> {
        self.controller()
            .motors
            .iter()
            .map(|m| m.electrical_power())
            .collect()
    }

    /// Roll, pitch, yaw of the core (rad, REP-103) at the last evaluation.
    pub fn attitude(&self) -> (f64, f64, f64) {
        let (rot, _) = self.system.tree.body_pose(&self.system.ws, 0);
        roll_pitch_yaw_of(&rot)
    }

    /// Total weight (N).
    pub fn weight(&self) -> f64 {
        self.system.tree.mass() * self.description.rover.gravity
    }
}
