//! The roving rover's parameters: the sphere's masses and shell (Table 4.1, [`SphereRover`]) and
//! the terrain's gravity and friction ([`Environment`]), plus the built-in set of what the
//! dissertation does not give (`models/params/rover/roving.toml`: geometry of the legs and hip,
//! wheels and motors, actuators, suspension gain, ground law, step), each value's reason in the
//! file.

use crate::params::ParamError;
use crate::sphere::params::{Environment, SphereRover};
use serde::{Deserialize, Serialize};

/// Where the legs and the hip are (m, rad; frames in the module docs of [`super`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct Geometry {
    /// Half centre to hip point (m).
    pub hip_offset: f64,
    pub side_x: f64,
    pub side_y: f64,
    pub side_z: f64,
    pub end_x: f64,
    pub end_z: f64,
    /// Hinge to wheel axle (m).
    pub leg_length: f64,
    /// Leg angle from the vertical at zero leg angle, outward (rad).
    pub splay: f64,
    /// Adapter mass (kg), part of mL.
    pub adapter_mass: f64,
    /// Hip body mass (kg), part of M.
    pub hip_mass: f64,
}

/// Wheels and their motors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelParams {
    /// Radius (m).
    pub radius: f64,
    /// Width (m).
    pub width: f64,
    /// Mass (kg), part of mL.
    pub mass: f64,
    /// Contact discs across the width.
    pub slices: usize,
    /// Motor torque limit (N m).
    pub max_torque: f64,
    /// Motor speed limit (rad/s).
    pub max_speed: f64,
    /// Servo angle gain (N m/rad).
    pub angle_gain: f64,
    /// Servo speed gain (N m s/rad).
    pub speed_gain: f64,
}

/// Leg and adapter actuators.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct LegParams {
    /// Leg PD gains (N m/rad, N m s/rad).
    pub kp: f64,
    pub kd: f64,
    /// Leg torque limit (N m).
    pub max_torque: f64,
    /// Rate limit of the leg target (rad/s).
    pub max_rate: f64,
    /// Travel of the leg target either way (rad).
    pub travel: f64,
    pub steer_kp: f64,
    pub steer_kd: f64,
    pub steer_max_torque: f64,
    pub steer_max_rate: f64,
}

/// The series-elastic hip (both axes alike).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HipParams {
    /// Spring (N m/rad).
    pub stiffness: f64,
    /// Damper (N m s/rad).
    pub damping: f64,
    /// Actuator torque limit (N m).
    pub max_torque: f64,
    /// Actuator rate limit (rad/s).
    pub max_rate: f64,
    /// Command range either way (rad).
    pub range: f64,
}

/// The load-equalising suspension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuspensionParams {
    /// Integral gain (rad/(N s)).
    pub gain: f64,
}

/// Wheel–ground law (friction coefficients come from the [`Environment`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct GroundParams {
    /// N/mᵉ.
    pub stiffness: f64,
    pub exponent: f64,
    /// N s/m.
    pub damping: f64,
    /// m.
    pub damping_depth: f64,
    /// Stiction and transition speeds (m/s).
    pub v_s: f64,
    pub v_d: f64,
    /// Wheel rolling resistance (-).
    pub crr: f64,
}

/// Fixed-step integration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Integration {
    /// RK4 step (s).
    pub step: f64,
}

/// The built-in roving set (`models/params/rover/roving.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct RovingSet {
    pub geometry: Geometry,
    pub wheel: WheelParams,
    pub leg: LegParams,
    pub hip: HipParams,
    pub suspension: SuspensionParams,
    pub ground: GroundParams,
    pub integration: Integration,
}

impl RovingSet {
    /// The shipped set.
    pub fn builtin() -> Self {
        Self::from_toml(
            "models/params/rover/roving.toml",
            include_str!("../../params/rover/roving.toml"),
        )
        .expect("the shipped roving set is valid")
    }

    /// Parses and validates `text` (`what` names it in errors).
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        let s: Self = toml::from_str(text).map_err(|e| ParamError::Parse {
            what: what.into(),
            message: e.to_string(),
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        let g = &self.geometry;
        let w = &self.wheel;
        let l = &self.leg;
        let h = &self.hip;
        let gr = &self.ground;
        let positive = [
            ("geometry.hip_offset", g.hip_offset),
            ("geometry.side_y", g.side_y),
            ("geometry.leg_length", g.leg_length),
            ("geometry.adapter_mass", g.adapter_mass),
            ("geometry.hip_mass", g.hip_mass),
            ("wheel.radius", w.radius),
            ("wheel.width", w.width),
            ("wheel.mass", w.mass),
            ("wheel.max_torque", w.max_torque),
            ("wheel.max_speed", w.max_speed),
            ("wheel.speed_gain", w.speed_gain),
            ("leg.kp", l.kp),
            ("leg.max_torque", l.max_torque),
            ("leg.max_rate", l.max_rate),
            ("leg.travel", l.travel),
            ("leg.steer_kp", l.steer_kp),
            ("leg.steer_max_torque", l.steer_max_torque),
            ("leg.steer_max_rate", l.steer_max_rate),
            ("hip.stiffness", h.stiffness),
            ("hip.max_torque", h.max_torque),
            ("hip.max_rate", h.max_rate),
            ("hip.range", h.range),
            ("ground.stiffness", gr.stiffness),
            ("ground.v_s", gr.v_s),
            ("integration.step", self.integration.step),
        ];
        for (field, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(invalid(field, "must be finite and > 0", v));
            }
        }
        let non_negative = [
            ("wheel.angle_gain", w.angle_gain),
            ("leg.kd", l.kd),
            ("leg.steer_kd", l.steer_kd),
            ("hip.damping", h.damping),
            ("ground.damping", gr.damping),
            ("ground.damping_depth", gr.damping_depth),
            ("ground.crr", gr.crr),
            ("suspension.gain", self.suspension.gain),
        ];
        for (field, v) in non_negative {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(invalid(field, "must be finite and >= 0", v));
            }
        }
        if g.splay.is_nan() || g.splay.abs() >= 1.4 {
            return Err(invalid(
                "geometry.splay",
                "must be within +-80 deg",
                g.splay,
            ));
        }
        if gr.exponent.is_nan() || gr.exponent < 1.0 {
            return Err(invalid("ground.exponent", "must be >= 1", gr.exponent));
        }
        if gr.v_d.is_nan() || gr.v_d <= gr.v_s {
            return Err(invalid("ground.v_d", "must exceed ground.v_s", gr.v_d));
        }
        if w.slices == 0 {
            return Err(invalid("wheel.slices", "must be >= 1", 0.0));
        }
        if !(l.travel < g.splay + 1.0 && g.splay - l.travel > -1.4) {
            return Err(invalid(
                "leg.travel",
                "moves the leg past horizontal",
                l.travel,
            ));
        }
        Ok(())
    }
}

fn invalid(field: &str, reason: &'static str, value: f64) -> ParamError {
    ParamError::Invalid {
        field: field.into(),
        reason,
        value,
    }
}

/// Everything a roving rover is built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RovingConfig {
    /// The sphere's masses and shell (Table 4.1 by default).
    pub rover: SphereRover,
    /// Gravity and friction (the terrain's `g`, `mu_s`, `mu_k`; `beta` is unused here: the
    /// ground's shape is [`RovingConfig::ground`]).
    pub env: Environment,
    /// The roving set.
    pub set: RovingSet,
    /// The ground's shape.
    pub ground: super::terrain::GroundShape,
}

impl RovingConfig {
    /// Table 4.1 on `env`, the built-in set, on `ground`.
    pub fn new(env: Environment, ground: super::terrain::GroundShape) -> Self {
        Self {
            rover: SphereRover::table_4_1(),
            env,
            set: RovingSet::builtin(),
            ground,
        }
    }

    /// Checks everything; the error names the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.rover.validate()?;
        self.env.validate()?;
        self.set.validate()?;
        self.ground.validate()?;
        let s = &self.set;
        let leg_rest = self.rover.legs.ml - s.geometry.adapter_mass - s.wheel.mass;
        if leg_rest.is_nan() || leg_rest <= 0.0 {
            return Err(invalid(
                "legs.mL",
                "must exceed geometry.adapter_mass + wheel.mass (the wheeled leg's parts)",
                self.rover.legs.ml,
            ));
        }
        if self.rover.chassis.m <= s.geometry.hip_mass {
            return Err(invalid(
                "chassis.M",
                "must exceed geometry.hip_mass",
                self.rover.chassis.m,
            ));
        }
        Ok(())
    }

    /// Total mass (kg): the sphere's, `M + 8 mL`.
    pub fn mass(&self) -> f64 {
        self.rover.chassis.m + 8.0 * self.rover.legs.ml
    }
}
