//! Parameter sets of the spherical TRREx: TOML tables (serde, `deny_unknown_fields`) with
//! validation that names the offending field, and built-in copies of `models/params/sphere/`.
//!
//! File layout (SI units, the dissertation's symbols; β in radians):
//! - `[chassis]`: `Ds h1 h2 M IxB IyB IzB` (Table 4.5; Table 4.1 is chassis B);
//! - `[legs]`: `lx ly mL IxC IyC IzC` (Table 4.6; Table 4.1 is leg design B2);
//! - `[terrain]`: `g Crr mu_s mu_k beta` (Table 4.7 and Tables 4.2-4.4; β > 0 rises toward +x).
//!
//! Built-in sets: chassis `A`, `B`, `C`; legs `A1` … `C3`; terrains `I` … `VI` (Table 4.7) and
//! `case1`, `case2`, `case3` (Tables 4.2-4.4). A design name such as `B2` is chassis `B` with legs
//! `B2` ([`SphereRover::design`]).

use crate::params::{check, ParamError, Rule};
use serde::{Deserialize, Serialize};

/// Chassis geometry and mass properties (Table 4.5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chassis {
    /// Outer diameter of the spherical shell Ds (m).
    #[serde(rename = "Ds")]
    pub ds: f64,
    /// Hinge location from the centre, radial component h1 (m).
    pub h1: f64,
    /// Hinge location from the centre, along the chassis normal h2 (m).
    pub h2: f64,
    /// Chassis mass M (kg).
    #[serde(rename = "M")]
    pub m: f64,
    /// Chassis principal inertia about x_B (kg m²).
    #[serde(rename = "IxB")]
    pub ixb: f64,
    /// Chassis principal inertia about y_B (kg m²).
    #[serde(rename = "IyB")]
    pub iyb: f64,
    /// Chassis principal inertia about z_B, the chassis normal (kg m²).
    #[serde(rename = "IzB")]
    pub izb: f64,
}

/// Leg geometry and mass properties, the same for all eight legs (Table 4.6).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Legs {
    /// Leg centre of mass from its hinge along the leg frame x axis (the chord to the tip) (m).
    pub lx: f64,
    /// Leg centre of mass from its hinge along the leg frame y axis (outward) (m).
    pub ly: f64,
    /// Mass of each leg mL (kg).
    #[serde(rename = "mL")]
    pub ml: f64,
    /// Leg principal inertia about x_C (kg m²).
    #[serde(rename = "IxC")]
    pub ixc: f64,
    /// Leg principal inertia about y_C (kg m²).
    #[serde(rename = "IyC")]
    pub iyc: f64,
    /// Leg principal inertia about z_C, the hinge axis (kg m²).
    #[serde(rename = "IzC")]
    pub izc: f64,
}

/// A whole rover: chassis plus legs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereRover {
    /// The chassis.
    pub chassis: Chassis,
    /// The legs.
    pub legs: Legs,
}

/// Gravity, surface and slope (the dissertation's "environmental parameters", Tables 4.2-4.4,
/// 4.7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Gravitational acceleration g (m/s²), > 0.
    pub g: f64,
    /// Rolling-resistance coefficient Crr (–), ≥ 0.
    #[serde(rename = "Crr")]
    pub crr: f64,
    /// Coefficient of static friction mu_s (–), > 0.
    pub mu_s: f64,
    /// Coefficient of kinetic friction mu_k (–), 0 ≤ mu_k ≤ mu_s.
    pub mu_k: f64,
    /// Slope β (rad): the terrain rises toward +x_O by β; |β| < 90°.
    pub beta: f64,
}

/// A check on principal inertias: each at most the sum of the other two (a rigid body's
/// principal moments satisfy the triangle inequality).
fn check_triangle(prefix: &str, names: [&str; 3], i: [f64; 3]) -> Result<(), ParamError> {
    for k in 0..3 {
        let (a, b) = (i[(k + 1) % 3], i[(k + 2) % 3]);
        if i[k] > (a + b) * (1.0 + 1e-9) {
            return Err(ParamError::Invalid {
                field: format!("{prefix}.{}", names[k]),
                reason: "a principal inertia cannot exceed the sum of the other two",
                value: i[k],
            });
        }
    }
    Ok(())
}

impl Chassis {
    /// Validates every field; the error names it as `chassis.<symbol>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        for (name, v, rule) in [
            ("chassis.Ds", self.ds, Positive),
            ("chassis.h1", self.h1, Positive),
            ("chassis.h2", self.h2, Positive),
            ("chassis.M", self.m, Positive),
            ("chassis.IxB", self.ixb, Positive),
            ("chassis.IyB", self.iyb, Positive),
            ("chassis.IzB", self.izb, Positive),
        ] {
            check(name, v, rule)?;
        }
        let h = self.h1.hypot(self.h2);
        if h >= 0.5 * self.ds {
            return Err(ParamError::Invalid {
                field: "chassis.h1".into(),
                reason: "hinge distance |(h1, h2)| must lie inside the sphere (Ds/2)",
                value: h,
            });
        }
        check_triangle(
            "chassis",
            ["IxB", "IyB", "IzB"],
            [self.ixb, self.iyb, self.izb],
        )
    }
}

impl Legs {
    /// Validates every field; the error names it as `legs.<symbol>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        for (name, v, rule) in [
            ("legs.lx", self.lx, Finite),
            ("legs.ly", self.ly, Finite),
            ("legs.mL", self.ml, Positive),
            ("legs.IxC", self.ixc, Positive),
            ("legs.IyC", self.iyc, Positive),
            ("legs.IzC", self.izc, Positive),
        ] {
            check(name, v, rule)?;
        }
        check_triangle(
            "legs",
            ["IxC", "IyC", "IzC"],
            [self.ixc, self.iyc, self.izc],
        )
    }
}

impl SphereRover {
    /// Validates both parts, naming the field.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.chassis.validate()?;
        self.legs.validate()?;
        let reach = self.legs.lx.hypot(self.legs.ly);
        if reach >= self.chassis.ds {
            return Err(ParamError::Invalid {
                field: "legs.lx".into(),
                reason: "leg centre of mass |(lx, ly)| must lie within one diameter of its hinge",
                value: reach,
            });
        }
        Ok(())
    }

    /// The case-study rover of Table 4.1 (chassis B, legs B2).
    pub fn table_4_1() -> Self {
        Self::design("B2").expect("built-in design")
    }

    /// A design of Tables 4.5/4.6: `A1` … `C3` (chassis letter, leg design).
    pub fn design(name: &str) -> Result<Self, ParamError> {
        let chassis = name
            .get(..1)
            .ok_or_else(|| ParamError::UnknownSet(name.into()))?;
        Ok(Self {
            chassis: Chassis::builtin(chassis)?,
            legs: Legs::builtin(name)?,
        })
    }

    /// Parses and validates a file holding both `[chassis]` and `[legs]`.
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        let r: SphereRover = parse(what, text)?;
        r.validate()?;
        Ok(r)
    }
}

/// The nine design names of Tables 4.5/4.6, in table order.
pub const DESIGNS: [&str; 9] = ["A1", "A2", "A3", "B1", "B2", "B3", "C1", "C2", "C3"];

/// The six terrain names of Table 4.7, in order.
pub const TERRAINS: [&str; 6] = ["I", "II", "III", "IV", "V", "VI"];

macro_rules! table_file {
    ($key:literal, $ty:ty) => {
        /// Parses and validates a file with one table of this kind.
        pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
            #[derive(Deserialize)]
            #[serde(deny_unknown_fields)]
            struct File {
                #[serde(rename = $key)]
                table: $ty,
            }
            let f: File = parse(what, text)?;
            f.table.validate()?;
            Ok(f.table)
        }
    };
}

impl Chassis {
    table_file!("chassis", Chassis);

    /// A built-in chassis: `A`, `B`, `C` (Table 4.5).
    pub fn builtin(name: &str) -> Result<Self, ParamError> {
        let text = match name {
            "A" => include_str!("../../params/sphere/chassis_a.toml"),
            "B" => include_str!("../../params/sphere/chassis_b.toml"),
            "C" => include_str!("../../params/sphere/chassis_c.toml"),
            _ => return Err(ParamError::UnknownSet(name.into())),
        };
        Self::from_toml(name, text)
    }
}

impl Legs {
    table_file!("legs", Legs);

    /// A built-in leg design: `A1` … `C3` (Table 4.6).
    pub fn builtin(name: &str) -> Result<Self, ParamError> {
        let text = match name {
            "A1" => include_str!("../../params/sphere/legs_a1.toml"),
            "A2" => include_str!("../../params/sphere/legs_a2.toml"),
            "A3" => include_str!("../../params/sphere/legs_a3.toml"),
            "B1" => include_str!("../../params/sphere/legs_b1.toml"),
            "B2" => include_str!("../../params/sphere/legs_b2.toml"),
            "B3" => include_str!("../../params/sphere/legs_b3.toml"),
            "C1" => include_str!("../../params/sphere/legs_c1.toml"),
            "C2" => include_str!("../../params/sphere/legs_c2.toml"),
            "C3" => include_str!("../../params/sphere/legs_c3.toml"),
            _ => return Err(ParamError::UnknownSet(name.into())),
        };
        Self::from_toml(name, text)
    }
}

impl Environment {
    table_file!("terrain", Environment);

    /// Validates every field; the error names it as `terrain.<symbol>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("terrain.g", self.g, Rule::Positive)?;
        check("terrain.Crr", self.crr, Rule::NonNegative)?;
        check("terrain.mu_s", self.mu_s, Rule::Positive)?;
        check("terrain.mu_k", self.mu_k, Rule::NonNegative)?;
        check("terrain.beta", self.beta, Rule::Finite)?;
        if self.mu_k > self.mu_s {
            return Err(ParamError::Invalid {
                field: "terrain.mu_k".into(),
                reason: "kinetic friction cannot exceed static friction mu_s",
                value: self.mu_k,
            });
        }
        if self.beta.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(ParamError::Invalid {
                field: "terrain.beta".into(),
                reason: "slope must be below 90° (rad)",
                value: self.beta,
            });
        }
        Ok(())
    }

    /// A built-in environment: `I` … `VI` (Table 4.7), `case1`, `case2`, `case3` (Tables
    /// 4.2-4.4).
    pub fn builtin(name: &str) -> Result<Self, ParamError> {
        let text = match name {
            "I" => include_str!("../../params/sphere/terrain_I.toml"),
            "II" => include_str!("../../params/sphere/terrain_II.toml"),
            "III" => include_str!("../../params/sphere/terrain_III.toml"),
            "IV" => include_str!("../../params/sphere/terrain_IV.toml"),
            "V" => include_str!("../../params/sphere/terrain_V.toml"),
            "VI" => include_str!("../../params/sphere/terrain_VI.toml"),
            "case1" => include_str!("../../params/sphere/case1.toml"),
            "case2" => include_str!("../../params/sphere/case2.toml"),
            "case3" => include_str!("../../params/sphere/case3.toml"),
            _ => return Err(ParamError::UnknownSet(name.into())),
        };
        Self::from_toml(name, text)
    }

    /// This environment on a slope of `beta` rad.
    pub fn with_slope(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }

    /// Gravity in the terrain frame O (`z_O` the outward normal, the terrain rising toward
    /// +x_O by β): `g (−sin β, 0, −cos β)` (m/s²).
    pub fn gravity(&self) -> nalgebra::Vector3<f64> {
        let (s, c) = self.beta.sin_cos();
        nalgebra::Vector3::new(-self.g * s, 0.0, -self.g * c)
    }
}

fn parse<T: for<'de> Deserialize<'de>>(what: &str, text: &str) -> Result<T, ParamError> {
    toml::from_str(text).map_err(|e| ParamError::Parse {
        what: what.to_string(),
        message: e.message().to_string(),
    })
}
