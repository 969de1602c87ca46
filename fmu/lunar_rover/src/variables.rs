//! The variable table of `lunar_rover.fmu`. modelDescription.xml is generated from it and every
//! `fmi2Get*`/`fmi2Set*` is checked against it.
//!
//! The table is the same for every architecture, so the per-wheel, per-motor and per-joint
//! outputs come in fixed-size arrays as long as the largest architecture needs
//! ([`WHEELS`], [`MOTORS`], [`JOINTS`]); the Integer outputs `wheels`, `motors` and `joints`
//! say how many the chosen architecture fills (the rest read 0). Order: the description file's
//! (`models/params/lunar/<architecture>.toml`): wheels and motors as listed, joints as the
//! bodies that carry a one-degree-of-freedom joint, parents first.
//!
//! Value references: 0-9 Real parameters, 10-19 Integer parameters, 100-109 inputs,
//! 200-299 body outputs, 300+ wheel, motor and joint arrays (`WHEEL_LOAD + i` and so on).

use std::sync::OnceLock;
use trrex_fmi2::glue::{
    bool_output, int_output, int_param, leak, real_input, real_output, real_param,
};
use trrex_fmi2::{Causality as C, Start, VarType as T, Variable};

/// Largest wheel count of the architectures (RB).
pub const WHEELS: usize = 6;
/// Largest motor count of the architectures (HBD: shoulder, knee, ankle, steering and traction
/// on each of four legs).
pub const MOTORS: usize = 20;
/// Largest count of one-degree-of-freedom joints of the architectures (HBD).
pub const JOINTS: usize = 24;

/// Value references.
pub mod vr {
    #![allow(missing_docs)]
    pub const X0: u32 = 0;
    pub const Y0: u32 = 1;
    pub const YAW0: u32 = 2;
    pub const ARCHITECTURE: u32 = 10;
    pub const TERRAIN: u32 = 11;
    pub const SPEED: u32 = 100;
    pub const CURVATURE: u32 = 101;
    pub const CHI: u32 = 102;
    pub const HEIGHT: u32 = 103;
    pub const POSE: u32 = 104;
    pub const X: u32 = 200;
    pub const Y: u32 = 201;
    pub const Z: u32 = 202;
    pub const ROLL: u32 = 203;
    pub const PITCH: u32 = 204;
    pub const YAW: u32 = 205;
    pub const VX: u32 = 206;
    pub const VY: u32 = 207;
    pub const VZ: u32 = 208;
    pub const WX: u32 = 209;
    pub const WY: u32 = 210;
    pub const WZ: u32 = 211;
    pub const FORWARD_SPEED: u32 = 212;
    pub const MARKER_ACCELERATION: u32 = 213;
    pub const POWER: u32 = 214;
    pub const MOTOR_WORK: u32 = 215;
    pub const DISSIPATED: u32 = 216;
    pub const ENERGY: u32 = 217;
    pub const MIN_WHEEL_LOAD: u32 = 218;
    pub const MASS: u32 = 219;
    pub const WHEELS: u32 = 230;
    pub const MOTORS: u32 = 231;
    pub const JOINTS: u32 = 232;
    pub const RHS_EVALUATIONS: u32 = 233;
    pub const TIPPED: u32 = 240;
    pub const STEERED: u32 = 241;
    /// `wheel[i+1].load` is `WHEEL_LOAD + i`.
    pub const WHEEL_LOAD: u32 = 300;
    /// `motor[i+1].torque` is `MOTOR_TORQUE + i`.
    pub const MOTOR_TORQUE: u32 = 400;
    /// `motor[i+1].power` is `MOTOR_POWER + i`.
    pub const MOTOR_POWER: u32 = 500;
    /// `joint[i+1].angle` is `JOINT_ANGLE + i`.
    pub const JOINT_ANGLE: u32 = 600;
}

/// Index `i` of `r` in the array of `len` starting at `base`.
pub fn index(r: u32, base: u32, len: usize) -> Option<usize> {
    (base..base + len as u32)
        .contains(&r)
        .then(|| (r - base) as usize)
}

/// The table (built once; immutable afterwards).
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build)
}

fn build() -> Vec<Variable> {
    let deg = Some("deg");
    let mut t = vec![
        real_param("x0", vr::X0, 0.0, "m", None, None, None, "start position of the core, x (world; the DRM1 and DRM2 terrains run along +x from 0)"),
        real_param("y0", vr::Y0, 0.0, "m", None, None, None, "start position of the core, y (world)"),
        real_param("yaw0", vr::YAW0, 0.0, "rad", deg, None, None, "start heading of the core (0: along +x)"),
        int_param("architecture", vr::ARCHITECTURE, 1, 1, 4, "1 rocker-bogie (RB), 2 double-bogie (2BG), 3 four-wheel active (4WA), 4 hybrid (HBD)"),
        int_param("terrain", vr::TERRAIN, 3, 1, 3, "design reference mission terrain: 1 DRM1 slopes (30 deg climb, 1 m plateau, 35 deg descent from x = 6 m), 2 DRM2 blocks (30 m track), 3 DRM3 flat platform"),
        real_input("speed", vr::SPEED, 0.0, "m/s", None, Some(-3.0), Some(3.0), "commanded speed of the core along its heading (traction law target)"),
        real_input("curvature", vr::CURVATURE, 0.0, "1/m", None, Some(-10.0), Some(10.0), "commanded path curvature, positive to the left (0 straight): double Ackermann for RB and HBD, skid steering for 2BG and 4WA"),
        real_input("chi", vr::CHI, 0.3, "1", None, Some(0.05), Some(1.0), "skid-steer over-steer factor (the commanded radius of 2BG and 4WA is shrunk by it; thesis eq. 6.7: 0.30)"),
        real_input("height", vr::HEIGHT, 0.0, "m", None, Some(-0.3), Some(0.3), "commanded core height offset of the pose laws (4WA, HBD), positive raises the core"),
        Variable {
            start: Start::Boolean(true),
            description: "the pose laws level the core (false: the legs hold their rest angles)",
            ..Variable::new("pose", vr::POSE, T::Boolean, C::Input)
        },
        real_output("x", vr::X, "m", None, "core position x (world)"),
        real_output("y", vr::Y, "m", None, "core position y (world)"),
        real_output("z", vr::Z, "m", None, "core position z (world, up)"),
        real_output("roll", vr::ROLL, "rad", deg, "core roll (REP-103)"),
        real_output("pitch", vr::PITCH, "rad", deg, "core pitch (REP-103: negative nose up)"),
        real_output("yaw", vr::YAW, "rad", deg, "core heading (REP-103)"),
        real_output("vx", vr::VX, "m/s", None, "core velocity x (world)"),
        real_output("vy", vr::VY, "m/s", None, "core velocity y (world)"),
        real_output("vz", vr::VZ, "m/s", None, "core velocity z (world)"),
        real_output("wx", vr::WX, "rad/s", Some("deg/s"), "core angular velocity x (world)"),
        real_output("wy", vr::WY, "rad/s", Some("deg/s"), "core angular velocity y (world)"),
        real_output("wz", vr::WZ, "rad/s", Some("deg/s"), "core angular velocity z (world)"),
        real_output("forward_speed", vr::FORWARD_SPEED, "m/s", None, "core velocity along its heading, in the horizontal plane"),
        real_output("marker_acceleration", vr::MARKER_ACCELERATION, "m/s2", None, "magnitude of the kinematic acceleration (gravity not included) of the marker 0.5 m above the core's centre of mass (thesis ch. 5)"),
        real_output("power", vr::POWER, "W", None, "electrical power of all motors, sum of |tau omega| + R (tau/K_t)^2 (thesis eq. 5.1)"),
        real_output("motor_work", vr::MOTOR_WORK, "J", None, "mechanical work of all motors since initialization (integral of tau omega)"),
        real_output("dissipated", vr::DISSIPATED, "J", None, "energy dissipated by contact, friction, dampers and stops since initialization"),
        real_output("energy", vr::ENERGY, "J", None, "kinetic + gravitational + stored elastic energy (motor_work - dissipated - energy is constant up to the integration error)"),
        real_output("min_wheel_load", vr::MIN_WHEEL_LOAD, "N", None, "smallest normal load of the wheels"),
        real_output("mass", vr::MASS, "kg", None, "total mass of the chosen architecture (every body of its description; the trade's mass criterion)"),
        int_output("wheels", vr::WHEELS, "wheels of the chosen architecture (entries of wheel[]; the rest read 0)"),
        int_output("motors", vr::MOTORS, "motors of the chosen architecture (entries of motor[]; the rest read 0)"),
        int_output("joints", vr::JOINTS, "one-degree-of-freedom joints of the chosen architecture (entries of joint[]; the rest read 0)"),
        int_output("rhs_evaluations", vr::RHS_EVALUATIONS, "right-hand-side evaluations of the RK4 integrator so far (saturates at the Integer range)"),
        bool_output("tipped", vr::TIPPED, "the core's roll or pitch is beyond 60 deg (the DRM failure criterion)"),
        bool_output("steered", vr::STEERED, "the architecture steers its wheels (double Ackermann: RB, HBD; chi unused) rather than skidding (2BG, 4WA)"),
    ];
    for i in 0..WHEELS {
        t.push(real_output(
            leak(format!("wheel[{}].load", i + 1)),
            vr::WHEEL_LOAD + i as u32,
            "N",
            None,
            "normal load of the wheel (description order)",
        ));
    }
    for i in 0..MOTORS {
        t.push(real_output(
            leak(format!("motor[{}].torque", i + 1)),
            vr::MOTOR_TORQUE + i as u32,
            "N.m",
            None,
            "torque of the motor on its joint (description order)",
        ));
    }
    for i in 0..MOTORS {
        t.push(real_output(
            leak(format!("motor[{}].power", i + 1)),
            vr::MOTOR_POWER + i as u32,
            "W",
            None,
            "electrical power of the motor, |tau omega| + R (tau/K_t)^2",
        ));
    }
    for i in 0..JOINTS {
        t.push(real_output(leak(format!("joint[{}].angle", i + 1)), vr::JOINT_ANGLE + i as u32, "rad", deg, "angle of the one-degree-of-freedom joint (bodies in description order; wheel spin angles grow without bound)"));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_valid_and_names_what_the_issue_asks() {
        trrex_fmi2::variable::check_table(table()).unwrap();
        let kind = |n: &str| {
            let v = table()
                .iter()
                .find(|v| v.name == n)
                .unwrap_or_else(|| panic!("{n}"));
            (v.ty, v.causality)
        };
        assert_eq!(kind("architecture"), (T::Integer, C::Parameter));
        assert_eq!(kind("speed"), (T::Real, C::Input));
        assert_eq!(kind("curvature"), (T::Real, C::Input));
        assert_eq!(kind("marker_acceleration"), (T::Real, C::Output));
        assert_eq!(kind("wheel[6].load"), (T::Real, C::Output));
        assert_eq!(kind("motor[20].power"), (T::Real, C::Output));
        assert_eq!(kind("joint[24].angle"), (T::Real, C::Output));
        assert_eq!(
            index(vr::MOTOR_POWER + 19, vr::MOTOR_POWER, MOTORS),
            Some(19)
        );
        assert_eq!(index(vr::MOTOR_POWER + 20, vr::MOTOR_POWER, MOTORS), None);
    }
}
