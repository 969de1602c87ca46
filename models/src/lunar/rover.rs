//! A lunar rover built from its [`Description`]: the tree, one [`WheelContact`] per wheel on a
//! terrain, the springs and hard stops, and one [`JointActuator`] per motor, placed on the
//! ground and ready to integrate ([`crate::integrate::dynamic::Rk4Dyn`]).
//!
//! Motors start in their holding laws: traction motors brake (`τ = −k_d ω`, the speed loop of
//! the traction law with a zero target), steering and pose motors hold their joint at zero with
//! a PD law. Electrical power per motor (thesis eq. 5.1): `P = |τ ω| + R (τ/K_t)²`.

use super::description::{Description, DescriptionError, MotorRole};
use crate::contact::NormalLaw;
use crate::multibody::elements::{HardStop, JointActuator, JointSpringDamper, WheelContact};
use crate::multibody::pose::from_roll_pitch_yaw;
use crate::multibody::system::Multibody;
use crate::terrain::Terrain;
use nalgebra::Vector3;
use std::sync::Arc;

/// Holding gains (ours; the thesis gives none): steering PD on a ≈ 0.4 kg m² bracket + wheel.
pub const STEER_KP: f64 = 200.0;
/// Steering derivative gain (N m s/rad).
pub const STEER_KD: f64 = 10.0;
/// Pose PD on suspension and leg joints (N m/rad).
pub const POSE_KP: f64 = 800.0;
/// Pose derivative gain (N m s/rad).
pub const POSE_KD: f64 = 40.0;
/// Wheel speed-loop gain of the traction motors (N m s/rad).
pub const TRACTION_KD: f64 = 20.0;

/// One motor of a built rover.
#[derive(Clone, Debug)]
pub struct Motor {
    /// Joint name.
    pub joint: String,
    /// The body the joint holds.
    pub body: usize,
    /// Role.
    pub role: MotorRole,
    /// Element index in the [`Multibody`].
    pub element: usize,
    /// Winding resistance (Ω).
    pub resistance: f64,
    /// Torque constant at the joint (N m/A).
    pub torque_constant: f64,
}

/// A rover ready to integrate.
pub struct Rover {
    /// The description it was built from.
    pub description: Description,
    /// Tree + elements.
    pub system: Multibody,
    /// Element index of each wheel contact, in description order.
    pub wheels: Vec<usize>,
    /// The motors.
    pub motors: Vec<Motor>,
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
        for (k, w) in description.wheel.iter().enumerate() {
            let body = description.body_index(&w.body, format!("wheel[{k}].body"))?;
            let c = WheelContact::new(
                body,
                Vector3::from(w.centre),
                Vector3::from(w.axle),
                *w.radius.get_ref(),
                w.width,
                w.slices,
                terrain.clone(),
            );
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
        let mut motors = Vec::new();
        for (k, m) in description.motor.iter().enumerate() {
            let body = description.joint_body(&m.joint, format!("motor[{k}].joint"))?;
            let mut a = JointActuator::new(&system.tree, body, m.max_torque);
            match m.role {
                MotorRole::Traction => a.kd = TRACTION_KD,
                MotorRole::Steer => (a.kp, a.kd) = (STEER_KP, STEER_KD),
                MotorRole::Pose => (a.kp, a.kd) = (POSE_KP, POSE_KD),
            }
            let element = system.add(Box::new(a));
            motors.push(Motor {
                joint: m.joint.get_ref().clone(),
                body,
                role: m.role,
                element,
                resistance: m.resistance,
                torque_constant: m.torque_constant,
            });
        }
        Ok(Self {
            description,
            system,
            wheels,
            motors,
        })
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
        self.motors
            .iter()
            .map(|m| {
                let a: &JointActuator = self.system.element(m.element).expect("motor element");
                let current = a.torque / m.torque_constant;
                (a.torque * a.rate).abs() + m.resistance * current * current
            })
            .collect()
    }

    /// Total weight (N).
    pub fn weight(&self) -> f64 {
        self.system.tree.mass() * self.description.rover.gravity
    }
}
