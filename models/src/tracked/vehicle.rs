//! The vehicle file: a TOML description of a tracked vehicle (serde, `deny_unknown_fields`),
//! validated with errors that name the field (`vehicle.mass: must be positive, got -1`).
//!
//! Tables (SI units; angles in degrees only where the key ends in `_deg`):
//! - `[vehicle]` (required): the driving-theory inputs of [`Vehicle`].
//! - `[scenario.straight]`, `[scenario.climb]`, `[scenario.steer]` (optional): the inputs of the
//!   paper's Tables 1-3 ([`ScenarioInputs`]); a key left out takes the `[vehicle]` value.
//! - `[body]`, `[contact]` (optional): the 3-D rigid-body model of `tracked.fmu`
//!   ([`Body`], [`Contact`]); defaults derived from `[vehicle]` when left out.
//! - `[drivetrain]` (optional): the 14-DOF longitudinal model
//!   ([`crate::tracked::drivetrain::DrivetrainParams`]).
//!
//! The paper's machine ships as `models/params/tracked/support_equipment.toml`
//! ([`VehicleFile::support_equipment`]); each value there says where it comes from.

use crate::params::{check, ParamError, Rule};
use crate::tracked::drivetrain::DrivetrainParams;
use serde::{Deserialize, Serialize};

/// Driving-theory description of a tracked vehicle (paper §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Name printed on the report.
    #[serde(default)]
    pub name: String,
    /// Total mass m, kg.
    pub mass: f64,
    /// Gravitational acceleration g, m/s².
    pub g: f64,
    /// Height h of the centre of mass above the ground, m.
    pub cg_height: f64,
    /// L1: distance along the track from the centre of mass to the rear support-wheel contact
    /// (the pivot of rearward tip-over), m.
    pub cg_to_rear: f64,
    /// L: distance between the rear and front support-wheel contacts (track grounding
    /// length), m.
    pub support_length: f64,
    /// B: track gauge (centre to centre of the tracks), m.
    pub track_gauge: f64,
    /// e: lateral eccentricity of the centre of mass from the centre plane, toward the right
    /// track, m.
    pub cg_eccentricity: f64,
    /// r: drive wheel (sprocket) radius, m.
    pub sprocket_radius: f64,
    /// φ: adhesion coefficient between track and ground, –.
    pub adhesion: f64,
    /// f: rolling-resistance coefficient, –.
    pub rolling_resistance: f64,
    /// j: inertial-resistance coefficient (paper: 0.01-0.02), –.
    pub inertial_resistance: f64,
    /// Internal-resistance coefficient (paper: 0.03), –.
    pub internal_resistance: f64,
    /// μ: steering-resistance coefficient, –.
    pub steering_resistance: f64,
    /// P: power of each track's drive motor, W.
    pub motor_power: f64,
    /// η_t: transmission efficiency, –.
    pub transmission_efficiency: f64,
    /// η_Lv: driving efficiency of the track mechanism, –.
    pub track_efficiency: f64,
    /// v: design travel speed, m/s.
    pub speed: f64,
}

/// The inputs of one of the paper's Tables 1-3; `None` takes the [`Vehicle`] value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioInputs {
    /// Sprocket angular speed ω, rad/s (default: design speed / r).
    pub sprocket_speed: Option<f64>,
    /// Slope α, degrees (default 0; positive climbs).
    pub slope_deg: Option<f64>,
    /// Total mass m, kg.
    pub mass: Option<f64>,
    /// f, –.
    pub rolling_resistance: Option<f64>,
    /// j, –.
    pub inertial_resistance: Option<f64>,
    /// Internal-resistance coefficient, –.
    pub internal_resistance: Option<f64>,
    /// μ, –.
    pub steering_resistance: Option<f64>,
    /// Turning radius R, m (steering only; default B/2).
    pub turn_radius: Option<f64>,
}

/// The three scenarios of the paper's Tables 1-3.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenarios {
    /// Table 1: straight driving on level ground.
    #[serde(default)]
    pub straight: ScenarioInputs,
    /// Table 2: climbing.
    #[serde(default)]
    pub climb: ScenarioInputs,
    /// Table 3: steering.
    #[serde(default)]
    pub steer: ScenarioInputs,
}

/// Rigid-body geometry of the 3-D model (`tracked.fmu`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Principal inertia about the longitudinal (x, forward) axis through the centre of
    /// mass, kg m².
    pub ixx: f64,
    /// About the lateral (y, left) axis, kg m².
    pub iyy: f64,
    /// About the vertical (z, up) axis, kg m².
    pub izz: f64,
    /// Track shoe width, m.
    pub track_width: f64,
    /// Height of the front (guide) wheel centre above the ground line, m.
    pub front_wheel_height: f64,
    /// Distance of the front wheel centre ahead of the front support-wheel contact, m.
    pub front_wheel_overhang: f64,
    /// Height of the rear (drive) wheel centre above the ground line, m.
    pub rear_wheel_height: f64,
    /// Distance of the rear wheel centre behind the rear support-wheel contact, m.
    pub rear_wheel_overhang: f64,
}

/// Track-ground contact of the 3-D model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Normal penalty stiffness of the whole vehicle (shared by all nodes), N/m.
    pub stiffness: f64,
    /// Normal damping of the whole vehicle (shared by all nodes), N s/m.
    pub damping: f64,
    /// Shear deformation modulus K of the Janosi-Hanamoto law, m.
    pub shear_modulus: f64,
    /// Contact nodes per track.
    pub nodes: usize,
}

/// A whole vehicle file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// `[vehicle]`.
    pub vehicle: Vehicle,
    /// `[scenario.*]`.
    #[serde(default)]
    pub scenario: Scenarios,
    /// `[body]`.
    pub body: Option<Body>,
    /// `[contact]`.
    pub contact: Option<Contact>,
    /// `[drivetrain]`.
    pub drivetrain: Option<DrivetrainParams>,
}

impl Vehicle {
    /// Validates every field; the error names it as `vehicle.<key>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        let fields = [
            ("vehicle.mass", self.mass, Positive),
            ("vehicle.g", self.g, Positive),
            ("vehicle.cg_height", self.cg_height, Positive),
            ("vehicle.cg_to_rear", self.cg_to_rear, Positive),
            ("vehicle.support_length", self.support_length, Positive),
            ("vehicle.track_gauge", self.track_gauge, Positive),
            ("vehicle.cg_eccentricity", self.cg_eccentricity, Finite),
            ("vehicle.sprocket_radius", self.sprocket_radius, Positive),
            ("vehicle.adhesion", self.adhesion, Positive),
            (
                "vehicle.rolling_resistance",
                self.rolling_resistance,
                NonNegative,
            ),
            (
                "vehicle.inertial_resistance",
                self.inertial_resistance,
                NonNegative,
            ),
            (
                "vehicle.internal_resistance",
                self.internal_resistance,
                NonNegative,
            ),
            (
                "vehicle.steering_resistance",
                self.steering_resistance,
                NonNegative,
            ),
            ("vehicle.motor_power", self.motor_power, Positive),
            (
                "vehicle.transmission_efficiency",
                self.transmission_efficiency,
                Positive,
            ),
            ("vehicle.track_efficiency", self.track_efficiency, Positive),
            ("vehicle.speed", self.speed, Positive),
        ];
        for (name, v, rule) in fields {
            check(name, v, rule)?;
        }
        let invalid = |field: &str, reason, value| {
            Err(ParamError::Invalid {
                field: field.into(),
                reason,
                value,
            })
        };
        if self.cg_to_rear >= self.support_length {
            return invalid(
                "vehicle.cg_to_rear",
                "the centre of mass must lie between the support-wheel contacts (< support_length)",
                self.cg_to_rear,
            );
        }
        if self.cg_eccentricity.abs() >= self.track_gauge / 2.0 {
            return invalid(
                "vehicle.cg_eccentricity",
                "the centre of mass must lie between the tracks (|e| < B/2)",
                self.cg_eccentricity,
            );
        }
        for (name, v) in [
            (
                "vehicle.transmission_efficiency",
                self.transmission_efficiency,
            ),
            ("vehicle.track_efficiency", self.track_efficiency),
        ] {
            if v > 1.0 {
                return invalid(name, "an efficiency must not exceed 1", v);
            }
        }
        Ok(())
    }

    /// Weight m g, N.
    pub fn weight(&self) -> f64 {
        self.mass * self.g
    }
}

impl ScenarioInputs {
    fn validate(&self, table: &str) -> Result<(), ParamError> {
        let opt = |key: &str, v: Option<f64>, rule| match v {
            Some(v) => check(&format!("scenario.{table}.{key}"), v, rule),
            None => Ok(()),
        };
        opt("sprocket_speed", self.sprocket_speed, Rule::Positive)?;
        opt("slope_deg", self.slope_deg, Rule::Finite)?;
        opt("mass", self.mass, Rule::Positive)?;
        opt(
            "rolling_resistance",
            self.rolling_resistance,
            Rule::NonNegative,
        )?;
        opt(
            "inertial_resistance",
            self.inertial_resistance,
            Rule::NonNegative,
        )?;
        opt(
            "internal_resistance",
            self.internal_resistance,
            Rule::NonNegative,
        )?;
        opt(
            "steering_resistance",
            self.steering_resistance,
            Rule::NonNegative,
        )?;
        opt("turn_radius", self.turn_radius, Rule::Positive)?;
        if let Some(a) = self.slope_deg {
            if a.abs() >= 90.0 {
                return Err(ParamError::Invalid {
                    field: format!("scenario.{table}.slope_deg"),
                    reason: "a slope must be below 90 degrees",
                    value: a,
                });
            }
        }
        Ok(())
    }
}

impl Body {
    /// A uniform box of the vehicle's mass, `length` × `width` × `height` m, with the shipped
    /// machine's track layout: the default when a file has no `[body]`.
    pub fn default_for(v: &Vehicle) -> Self {
        let (a, b, c) = (v.support_length * 1.2, v.track_gauge * 1.375, 0.5);
        Self {
            ixx: v.mass * (b * b + c * c) / 12.0,
            iyy: v.mass * (a * a + c * c) / 12.0,
            izz: v.mass * (a * a + b * b) / 12.0,
            track_width: 0.25,
            front_wheel_height: 2.5 * v.sprocket_radius,
            front_wheel_overhang: 0.1 * v.support_length,
            rear_wheel_height: 1.3 * v.sprocket_radius,
            rear_wheel_overhang: 0.15 * v.support_length,
        }
    }

    fn validate(&self, v: &Vehicle) -> Result<(), ParamError> {
        for (name, x) in [
            ("body.ixx", self.ixx),
            ("body.iyy", self.iyy),
            ("body.izz", self.izz),
            ("body.track_width", self.track_width),
            ("body.front_wheel_height", self.front_wheel_height),
            ("body.rear_wheel_height", self.rear_wheel_height),
        ] {
            check(name, x, Rule::Positive)?;
        }
        for (name, x) in [
            ("body.front_wheel_overhang", self.front_wheel_overhang),
            ("body.rear_wheel_overhang", self.rear_wheel_overhang),
        ] {
            check(name, x, Rule::NonNegative)?;
        }
        let (i1, i2, i3) = (self.ixx, self.iyy, self.izz);
        if i1 + i2 < i3 || i2 + i3 < i1 || i1 + i3 < i2 {
            return Err(ParamError::Invalid {
                field: "body.ixx".into(),
                reason: "principal inertias must satisfy the triangle inequality",
                value: i1,
            });
        }
        for (field, height) in [
            ("body.front_wheel_height", self.front_wheel_height),
            ("body.rear_wheel_height", self.rear_wheel_height),
        ] {
            if height <= v.sprocket_radius {
                return Err(ParamError::Invalid {
                    field: field.into(),
                    reason: "the end wheels must clear the ground (height > sprocket_radius)",
                    value: height,
                });
            }
        }
        Ok(())
    }
}

impl Contact {
    /// Contact that sinks the vehicle 2 mm statically with bounce damping ratio 0.5: the
    /// default when a file has no `[contact]`.
    pub fn default_for(v: &Vehicle) -> Self {
        let stiffness = v.weight() / 0.002;
        Self {
            stiffness,
            damping: (stiffness * v.mass).sqrt(),
            shear_modulus: 0.01,
            nodes: 24,
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        check("contact.stiffness", self.stiffness, Rule::Positive)?;
        check("contact.damping", self.damping, Rule::NonNegative)?;
        check("contact.shear_modulus", self.shear_modulus, Rule::Positive)?;
        if !(4..=200).contains(&self.nodes) {
            return Err(ParamError::Invalid {
                field: "contact.nodes".into(),
                reason: "between 4 and 200 nodes per track",
                value: self.nodes as f64,
            });
        }
        Ok(())
    }
}

impl VehicleFile {
    /// Parses and validates a vehicle file; `what` names it in errors.
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        let f: VehicleFile = toml::from_str(text).map_err(|e| ParamError::Parse {
            what: what.to_string(),
            message: e.message().to_string(),
        })?;
        f.validate()?;
        Ok(f)
    }

    /// Reads, parses and validates a vehicle file from disk.
    pub fn from_path(path: &std::path::Path) -> Result<Self, ParamError> {
        let what = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ParamError::Parse {
            what: what.clone(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_toml(&what, &text)
    }

    /// Validates every table.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.vehicle.validate()?;
        self.scenario.straight.validate("straight")?;
        self.scenario.climb.validate("climb")?;
        self.scenario.steer.validate("steer")?;
        if let Some(b) = &self.body {
            b.validate(&self.vehicle)?;
        }
        if let Some(c) = &self.contact {
            c.validate()?;
        }
        if let Some(d) = &self.drivetrain {
            d.validate()?;
        }
        Ok(())
    }

    /// The paper's machine (`models/params/tracked/support_equipment.toml`).
    pub fn support_equipment() -> Self {
        Self::from_toml(
            "support_equipment.toml",
            include_str!("../../params/tracked/support_equipment.toml"),
        )
        .expect("the shipped support_equipment.toml is valid")
    }

    /// `[body]`, or the default derived from `[vehicle]`.
    pub fn body(&self) -> Body {
        self.body
            .clone()
            .unwrap_or_else(|| Body::default_for(&self.vehicle))
    }

    /// `[contact]`, or the default derived from `[vehicle]`.
    pub fn contact(&self) -> Contact {
        self.contact
            .clone()
            .unwrap_or_else(|| Contact::default_for(&self.vehicle))
    }
}
