//! The roving rover as a [`Multibody`]: the tree (half 1 floating, hip yaw, half 2 on hip
//! pitch, and on each half three chains adapter → leg → wheel), the wheel contacts on the
//! ground, and the joint actuators (see [`super`] for frames, signs and the choice of legs).

use super::hip::SeriesElasticJoint;
use super::motor::WheelMotor;
use super::params::RovingConfig;
use crate::contact::NormalLaw;
use crate::multibody::elements::{JointActuator, WheelContact};
use crate::multibody::inertia::Inertia;
use crate::multibody::system::Multibody;
use crate::multibody::tree::{JointKind, Tree, TreeBody};
use crate::multibody::Pose;
use crate::params::ParamError;
use crate::terrain::{Material, Terrain};
use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

/// Number of wheels.
pub const WHEELS: usize = 6;

/// Where each wheel is: `(half 0/1, role)`, in output order `wheel[1..6]`.
pub const WHEEL_LAYOUT: [(usize, Role); WHEELS] = [
    (0, Role::Left),
    (0, Role::Right),
    (0, Role::End),
    (1, Role::Left),
    (1, Role::Right),
    (1, Role::End),
];

/// The sphere leg (1-8) that carries each wheel (legs 4 and 8, the top legs of each half in the
/// roving pose, carry none: they close over the halves as the upper frame).
pub const SPHERE_LEG_OF_WHEEL: [usize; WHEELS] = [1, 2, 3, 5, 6, 7];

/// A wheeled leg's place on its half.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// On the left side (+y).
    Left,
    /// On the right side (−y).
    Right,
    /// On the half's axis at its far end: the nose of half 1, the tail of half 2.
    End,
}

/// Indices into the tree and the element list.
#[derive(Clone, Debug)]
pub struct Indices {
    /// Body of half 1 (the root), of the hip's yaw body, of half 2.
    pub half1: usize,
    /// The hip's intermediate body (joint: hip yaw).
    pub hip: usize,
    /// Half 2 (joint: hip pitch).
    pub half2: usize,
    /// Adapter, leg and wheel bodies of each wheel.
    pub adapter: [usize; WHEELS],
    /// Leg bodies.
    pub leg: [usize; WHEELS],
    /// Wheel bodies.
    pub wheel: [usize; WHEELS],
    /// Element indices: wheel contacts, leg actuators, steering actuators, wheel motors.
    pub contact: [usize; WHEELS],
    /// Leg actuators.
    pub leg_actuator: [usize; WHEELS],
    /// Adapter actuators.
    pub steer_actuator: [usize; WHEELS],
    /// Wheel motors ([`WheelMotor`]).
    pub motor: [usize; WHEELS],
    /// Hip yaw and pitch elements.
    pub hip_joint: [usize; 2],
    /// Adapter position of each wheel in its half's frame about the half's centre (m).
    pub adapter_at: [Vector3<f64>; WHEELS],
    /// Offset of each half's centre in its body frame (m): 0 for half 1, (−b, 0, 0) for half 2.
    pub centre: [Vector3<f64>; 2],
}

/// The unit outward direction of a leg in its half's frame.
pub fn outward(half: usize, role: Role) -> Vector3<f64> {
    match role {
        Role::Left => Vector3::y(),
        Role::Right => -Vector3::y(),
        Role::End => Vector3::x() * if half == 0 { 1.0 } else { -1.0 },
    }
}

/// The wheel material on the config's ground.
pub fn material(cfg: &RovingConfig) -> Material {
    let g = &cfg.set.ground;
    Material {
        name: "roving ground".into(),
        mu_s: cfg.env.mu_s,
        mu_d: cfg.env.mu_k,
        v_s: g.v_s,
        v_d: g.v_d,
        crr: g.crr,
        stiffness: g.stiffness,
        exponent: g.exponent,
        damping: g.damping,
        damping_depth: g.damping_depth,
    }
}

/// A slender rod of mass `m` from the origin to `l·d` (d unit), with a 2 cm radius.
fn rod(m: f64, l: f64, d: Vector3<f64>) -> Inertia {
    let axial = 0.5 * m * 0.02 * 0.02;
    let transverse = m * l * l / 12.0 + 0.25 * m * 0.02 * 0.02;
    let dd = d * d.transpose();
    let t = Matrix3::identity() * transverse + dd * (axial - transverse);
    Inertia::new(m, d * (0.5 * l), t)
}

/// Half `h`'s own mass properties about its body origin shifted by `centre`: half the chassis
/// (its normal z_B along the rover's x, so `I_xx = IzB/2`, `I_yy = I_zz = IxB/2`, centre of mass
/// 0.1 m toward the half's dome) and the unwheeled top leg folded on it (a point 0.35 m up with
/// the leg's own principal inertias).
fn half_inertia(cfg: &RovingConfig, h: usize, centre: Vector3<f64>) -> Inertia {
    let c = &cfg.rover.chassis;
    let l = &cfg.rover.legs;
    let sign = if h == 0 { 1.0 } else { -1.0 };
    let m = 0.5 * (c.m - cfg.set.geometry.hip_mass);
    let shell = Inertia::new(
        m,
        centre + Vector3::new(0.1 * sign, 0.0, 0.0),
        Matrix3::from_diagonal(&Vector3::new(0.5 * c.izb, 0.5 * c.ixb, 0.5 * c.iyb)),
    );
    let top = Inertia::new(
        l.ml,
        centre + Vector3::new(0.1 * sign, 0.0, 0.35),
        Matrix3::from_diagonal(&Vector3::new(l.ixc, l.iyc, l.izc)),
    );
    shell.combine(&top)
}

/// Builds the rover of `cfg` on `terrain`.
pub fn build(
    cfg: &RovingConfig,
    terrain: Arc<dyn Terrain>,
) -> Result<(Multibody, Indices), ParamError> {
    cfg.validate()?;
    let s = &cfg.set;
    let g = &s.geometry;
    let b = g.hip_offset;
    let centre = [Vector3::zeros(), Vector3::new(-b, 0.0, 0.0)];
    let mut bodies = vec![
        TreeBody {
            name: "half1".into(),
            parent: None,
            joint: JointKind::Free,
            joint_name: "base".into(),
            placement: Pose::identity(),
            inertia: half_inertia(cfg, 0, centre[0]),
        },
        TreeBody {
            name: "hip".into(),
            parent: Some(0),
            // −z: a positive hip yaw turns half 1 left of half 2, so driving forward turns left.
            joint: JointKind::Revolute {
                axis: -Vector3::z(),
            },
            joint_name: "hip_yaw".into(),
            placement: Pose::translation(Vector3::new(-b, 0.0, 0.0)),
            inertia: Inertia::solid_box(g.hip_mass, Vector3::zeros(), [0.1, 0.1, 0.1]),
        },
        TreeBody {
            name: "half2".into(),
            parent: Some(1),
            joint: JointKind::Revolute { axis: Vector3::y() },
            joint_name: "hip_pitch".into(),
            placement: Pose::identity(),
            inertia: half_inertia(cfg, 1, centre[1]),
        },
    ];
    let leg_mass = cfg.rover.legs.ml - g.adapter_mass - s.wheel.mass;
    let (d0_vertical, d0_out) = (-g.splay.cos(), g.splay.sin());
    let mut adapter_at = [Vector3::zeros(); WHEELS];
    let (mut adapter, mut leg, mut wheel) = ([0; WHEELS], [0; WHEELS], [0; WHEELS]);
    for (k, &(h, role)) in WHEEL_LAYOUT.iter().enumerate() {
        let sign = if h == 0 { 1.0 } else { -1.0 };
        let at = match role {
            Role::Left => Vector3::new(sign * g.side_x, g.side_y, g.side_z),
            Role::Right => Vector3::new(sign * g.side_x, -g.side_y, g.side_z),
            Role::End => Vector3::new(sign * g.end_x, 0.0, g.end_z),
        };
        adapter_at[k] = at;
        let u = outward(h, role);
        let d0 = u * d0_out + Vector3::z() * d0_vertical;
        let half_body = if h == 0 { 0 } else { 2 };
        let n = k + 1;
        adapter[k] = bodies.len();
        bodies.push(TreeBody {
            name: format!("adapter{n}"),
            parent: Some(half_body),
            joint: JointKind::Revolute { axis: Vector3::z() },
            joint_name: format!("steer{n}"),
            placement: Pose::translation(centre[h] + at),
            inertia: Inertia::solid_cylinder(g.adapter_mass, Vector3::zeros(), 0.03, 0.06, 2),
        });
        leg[k] = bodies.len();
        bodies.push(TreeBody {
            name: format!("leg{n}"),
            parent: Some(adapter[k]),
            joint: JointKind::Revolute {
                axis: Vector3::z().cross(&u),
            },
            joint_name: format!("leg{n}"),
            placement: Pose::identity(),
            inertia: rod(leg_mass, g.leg_length, d0),
        });
        wheel[k] = bodies.len();
        bodies.push(TreeBody {
            name: format!("wheel{n}"),
            parent: Some(leg[k]),
            joint: JointKind::Revolute { axis: Vector3::y() },
            joint_name: format!("spin{n}"),
            placement: Pose::translation(d0 * g.leg_length),
            inertia: Inertia::solid_cylinder(
                s.wheel.mass,
                Vector3::zeros(),
                s.wheel.radius,
                s.wheel.width,
                1,
            ),
        });
    }
    let tree = Tree::new(bodies, Vector3::new(0.0, 0.0, -cfg.env.g), Vec::new())?;
    let mut mb = Multibody::new(tree);
    let static_load = cfg.mass() * cfg.env.g / WHEELS as f64;
    let mut contact = [0; WHEELS];
    for k in 0..WHEELS {
        let mut c = WheelContact::new(
            wheel[k],
            Vector3::zeros(),
            Vector3::y(),
            s.wheel.radius,
            s.wheel.width,
            s.wheel.slices,
            terrain.clone(),
        );
        c.stiction_load = 1.5 * static_load;
        contact[k] = mb.add(Box::new(c));
    }
    let mut leg_actuator = [0; WHEELS];
    let mut steer_actuator = [0; WHEELS];
    let mut motor = [0; WHEELS];
    for k in 0..WHEELS {
        let mut a = JointActuator::new(&mb.tree, leg[k], s.leg.max_torque);
        (a.kp, a.kd) = (s.leg.kp, s.leg.kd);
        leg_actuator[k] = mb.add(Box::new(a));
        let mut a = JointActuator::new(&mb.tree, adapter[k], s.leg.steer_max_torque);
        (a.kp, a.kd) = (s.leg.steer_kp, s.leg.steer_kd);
        steer_actuator[k] = mb.add(Box::new(a));
        motor[k] = mb.add(Box::new(WheelMotor::new(
            &mb.tree,
            wheel[k],
            s.wheel.angle_gain,
            s.wheel.speed_gain,
            s.wheel.max_torque,
        )));
    }
    let hip_joint = [1, 2].map(|body| {
        mb.add(Box::new(SeriesElasticJoint::new(
            &mb.tree,
            body,
            s.hip.stiffness,
            s.hip.damping,
        )))
    });
    let indices = Indices {
        half1: 0,
        hip: 1,
        half2: 2,
        adapter,
        leg,
        wheel,
        contact,
        leg_actuator,
        steer_actuator,
        motor,
        hip_joint,
        adapter_at,
        centre,
    };
    Ok((mb, indices))
}

/// The normal law of the wheels (for reports).
pub fn normal_law(cfg: &RovingConfig) -> NormalLaw {
    material(cfg).normal_law()
}
