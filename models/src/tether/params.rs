//! The tether's parameter set (TOML, `[tether]` table), validated field by field.
//!
//! The seed documents give no figures for the tether; the built-in set `trrex`
//! (`models/params/tether/trrex.toml`) holds representative values whose reasoning is in that
//! file's comments.

use crate::params::{check, ParamError, Rule};
use serde::{Deserialize, Serialize};

/// Line and winch parameters (SI units).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetherParams {
    /// Axial stiffness `EA` of the line (N): tension per unit strain.
    pub axial_stiffness: f64,
    /// Kelvin–Voigt retardation time `τ` (s): damping tension per unit strain rate over `EA`.
    pub retardation_time: f64,
    /// Strain `ε_d` over which the damping ramps in after the line goes taut (-); 0 for none.
    pub damping_strain: f64,
    /// Reel-speed limit `v_max` of the winch (m/s).
    pub reel_speed_max: f64,
    /// Tension above which the winch's slip clutch pays out, `T_max` (N).
    pub tension_max: f64,
    /// Viscous coefficient `b` of the slipping clutch (N s/m).
    pub clutch_damping: f64,
    /// Free length with the drum full, `L_min` (m).
    pub length_min: f64,
    /// Free length with the drum empty, `L_max` (m).
    pub length_max: f64,
}

impl TetherParams {
    /// Validates every field; the error names it as `tether.<field>`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use Rule::*;
        let fields = [
            ("tether.axial_stiffness", self.axial_stiffness, Positive),
            (
                "tether.retardation_time",
                self.retardation_time,
                NonNegative,
            ),
            ("tether.damping_strain", self.damping_strain, NonNegative),
            ("tether.reel_speed_max", self.reel_speed_max, Positive),
            ("tether.tension_max", self.tension_max, Positive),
            ("tether.clutch_damping", self.clutch_damping, Positive),
            ("tether.length_min", self.length_min, Positive),
            ("tether.length_max", self.length_max, Positive),
        ];
        for (name, v, rule) in fields {
            check(name, v, rule)?;
        }
        if self.length_max <= self.length_min {
            return Err(ParamError::Invalid {
                field: "tether.length_max".into(),
                reason: "must exceed tether.length_min",
                value: self.length_max,
            });
        }
        Ok(())
    }

    /// Parses and validates a tether file (`[tether]` table); `what` names it in errors.
    pub fn from_toml(what: &str, text: &str) -> Result<Self, ParamError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            tether: TetherParams,
        }
        let f: File = toml::from_str(text).map_err(|e| ParamError::Parse {
            what: what.to_string(),
            message: e.to_string(),
        })?;
        f.tether.validate()?;
        Ok(f.tether)
    }

    /// A built-in set by name: `trrex`.
    pub fn builtin(name: &str) -> Result<Self, ParamError> {
        match name {
            "trrex" => Self::from_toml("tether/trrex.toml", TRREX),
            _ => Err(ParamError::UnknownSet(name.to_string())),
        }
    }
}

const TRREX: &str = include_str!("../../params/tether/trrex.toml");
