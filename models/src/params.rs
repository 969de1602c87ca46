//! Parameter sets: TOML files (serde, `deny_unknown_fields`) with validation that names the
//! offending field, and built-in copies of the files in `models/params/` (`include_str!`).
//!
//! File layout: a rover file has one `[rover]` table with the fields `Rw h1 h2 lx ly M mL IzB
//! IzC` (SI units, the symbols of the paper's Table 1); a surface file has one `[surface]` table
//! with `g Crr mu_s beta` (β in radians, positive uphill toward +x).
//!
//! Built-in sets (paper Tables 1-4, dissertation Tables 3.1-3.5):
//! rovers `A`, `B`, `C` (prototype with leg designs A-C), `candidate1`, `candidate2`,
//! `candidate3`; surfaces `surface1` (terrazzo), `surface2` (carpet), `earth_easy`,
//! `earth_sand`, `earth_moderate_3deg`, `mars_sand`.

use crate::terrain::Surface;
use serde::{Deserialize, Serialize};

/// Geometry and mass properties of the cylindrical rover (paper Table 1 symbols).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rover {
    /// Outer (rolling) radius Rw (m).
    #[serde(rename = "Rw")]
    pub rw: f64,
    /// Hinge location from the chassis centre, first component (m).
    pub h1: f64,
    /// Hinge location from the chassis centre, second component (m).
    pub h2: f64,
    /// Leg CoM from its hinge along the leg frame x axis (m).
    pub lx: f64,
    /// Leg CoM from its hinge along the leg frame y axis, toward the centre (m).
    pub ly: f64,
    /// Chassis mass M (kg).
    #[serde(rename = "M")]
    pub m: f64,
    /// Mass of each leg mL (kg).
    #[serde(rename = "mL")]
    pub ml: f64,
    /// Chassis inertia about B, IzB (kg m²).
    #[serde(rename = "IzB")]
    pub izb: f64,
    /// Leg inertia about its own CoM, IzC (kg m²).
    #[serde(rename = "IzC")]
    pub izc: f64,
}

/// A parameter-set failure; the message names the file or field.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamError {
    /// The TOML text does not parse or does not match the schema (missing/unknown field).
    #[error("{what}: {message}")]
    Parse {
        /// Which file or set.
        what: String,
        /// The parser's message (names the field).
        message: String,
    },
    /// A field has an invalid value.
    #[error("{field}: {reason}, got {value}")]
    Invalid {
        /// Dotted field name, e.g. `rover.mL`.
        field: String,
        /// What is required.
        reason: &'static str,
        /// The offending value.
        value: f64,
    },
    /// No built-in set of that name.
    #[error("unknown built-in parameter set `{0}`")]
    UnknownSet(String),
}

/// Checks that `value` is finite (and positive / non-negative as asked), naming `field`.
pub fn check(field: &str, value: f64, rule: Rule) -> Result<(), ParamError> {
    let bad = |reason| {
        Err(ParamError::Invalid {
            field: field.to_string(),
            reason,
            value,
        })
    };
    if !value.is_finite() {
        return bad("must be finite");
    }
    match rule {
        Rule::Positive if value <= 0.0 => bad("must be positive"),
        Rule::NonNegative if value < 0.0 => bad("must be non-negative"),
        _ => Ok(()),
    }
}

/// Validation rule for [`check`].
#[derive(Clone, Copy, Debug)]
pub enum Rule {
    /// Any finite value.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
}

impl Rover {
    /// Validates every field; the error names it as `rover.<symbol>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        let fields = [
            ("rover.Rw", self.rw, Positive),
            ("rover.h1", self.h1, Finite),
            ("rover.h2", self.h2, Finite),
            ("rover.lx", self.lx, Finite),
            ("rover.ly", self.ly, Finite),
            ("rover.M", self.m, Positive),
            ("rover.mL", self.ml, Positive),
            ("rover.IzB", self.izb, Positive),
            ("rover.IzC", self.izc, Positive),
        ];
        for (name, v, rule) in fields {
            check(name, v, rule)?;
        }
        let h = self.h1.hypot(self.h2);
        if h <= 0.0 || h >= self.rw {
            return Err(ParamError::Invalid {
                field: "rover.h1".into(),
                reason: "hinge distance |(h1, h2)| must lie inside the rolling radius Rw",
                value: h,
            });
        }
        Ok(())
    }

    /// Parses and validates a rover file (`[rover]` table).
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            rover: Rover,
        }
        let f: File = parse(what, text)?;
        f.rover.validate()?;
        Ok(f.rover)
    }

    /// A built-in rover: `A`, `B`, `C`, `candidate1`, `candidate2`, `candidate3`.
    pub fn builtin(name: &str) -> Result<Self, ParamError> {
        let text = match name {
            "A" => include_str!("../params/prototype_a.toml"),
            "B" => include_str!("../params/prototype_b.toml"),
            "C" => include_str!("../params/prototype_c.toml"),
            "candidate1" => include_str!("../params/candidate1.toml"),
            "candidate2" => include_str!("../params/candidate2.toml"),
            "candidate3" => include_str!("../params/candidate3.toml"),
            _ => return Err(ParamError::UnknownSet(name.into())),
        };
        Self::from_toml(name, text)
    }
}

impl Surface {
    /// Validates every field; the error names it as `surface.<symbol>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("surface.g", self.g, Rule::Positive)?;
        check("surface.Crr", self.crr, Rule::NonNegative)?;
        check("surface.mu_s", self.mu_s, Rule::Positive)?;
        check("surface.beta", self.beta, Rule::Finite)?;
        if self.beta.abs() >= std::f64::consts::FRAC_PI_2 {
            return Err(ParamError::Invalid {
                field: "surface.beta".into(),
                reason: "slope must be below 90° (rad)",
                value: self.beta,
            });
        }
        Ok(())
    }

    /// Parses and validates a surface file (`[surface]` table).
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            surface: Surface,
        }
        let f: File = parse(what, text)?;
        f.surface.validate()?;
        Ok(f.surface)
    }

    /// A built-in surface: `surface1`, `surface2`, `earth_easy`, `earth_sand`,
    /// `earth_moderate_3deg`, `mars_sand`.
    pub fn builtin(name: &str) -> Result<Self, ParamError> {
        let text = match name {
            "surface1" => include_str!("../params/surface1.toml"),
            "surface2" => include_str!("../params/surface2.toml"),
            "earth_easy" => include_str!("../params/earth_easy.toml"),
            "earth_sand" => include_str!("../params/earth_sand.toml"),
            "earth_moderate_3deg" => include_str!("../params/earth_moderate_3deg.toml"),
            "mars_sand" => include_str!("../params/mars_sand.toml"),
            _ => return Err(ParamError::UnknownSet(name.into())),
        };
        Self::from_toml(name, text)
    }
}

fn parse<T: for<'de> Deserialize<'de>>(what: &str, text: &str) -> Result<T, ParamError> {
    toml::from_str(text).map_err(|e| ParamError::Parse {
        what: what.to_string(),
        message: e.message().to_string(),
    })
}
