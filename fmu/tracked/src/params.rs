//! The FMU's parameters and where they come from.
//!
//! # The vehicle
//! The String parameter `parameterSet` names one vehicle file (the TOML of
//! `trrex_models::tracked::vehicle`): a bare file name or a relative path without `..` is read
//! from the FMU's `resources/` folder (which holds `models/params/tracked/*.toml`, among them
//! the paper's `support_equipment.toml`); an absolute path is read as it is, so a tool can
//! point the FMU at a user's vehicle file. Empty (the default) is the built-in
//! `support_equipment.toml`. The file is read and validated when `parameterSet` is set; on any
//! error nothing changes and the error names the file and the field.
//!
//! # The terrain and the run
//! Real and Integer parameters ([`RunParams`]); `adhesion` and `rolling_resistance` (the
//! surface's φ and f) start from the vehicle file's values and an explicitly set value wins
//! over any file set before or after it.

use serde::{Deserialize, Serialize};
use std::path::{Component, Path};
use trrex_models::tracked::sim::{TerrainKind, TerrainSpec};
use trrex_models::tracked::VehicleFile;

/// The run's parameters (SI units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunParams {
    /// `terrain`: 0 plane, 1 ramp, 2 step, 3 gully.
    pub terrain: i32,
    /// `slope`, rad.
    pub slope: f64,
    /// `bank`, rad.
    pub bank: f64,
    /// `feature_x`, m.
    pub feature_x: f64,
    /// `feature_height`, m.
    pub feature_height: f64,
    /// `feature_width`, m.
    pub feature_width: f64,
    /// `feature_length`, m.
    pub feature_length: f64,
    /// `adhesion` set explicitly, –.
    pub adhesion: Option<f64>,
    /// `rolling_resistance` set explicitly, –.
    pub rolling_resistance: Option<f64>,
    /// `x0`, `y0`, m; `yaw0`, rad.
    pub start: (f64, f64, f64),
    /// `solver_step`, s.
    pub solver_step: f64,
    /// `sprocket_inertia`, kg m².
    pub sprocket_inertia: f64,
}

impl Default for RunParams {
    fn default() -> Self {
        Self {
            terrain: 0,
            slope: 0.0,
            bank: 0.0,
            feature_x: 3.0,
            feature_height: 0.3,
            feature_width: 0.3,
            feature_length: 6.0,
            adhesion: None,
            rolling_resistance: None,
            start: (0.0, 0.0, 0.0),
            solver_step: 0.002,
            sprocket_inertia: 0.7,
        }
    }
}

impl RunParams {
    /// The terrain for vehicle `file`.
    pub fn terrain_spec(&self, file: &VehicleFile) -> Result<TerrainSpec, String> {
        let kind = match self.terrain {
            0 => TerrainKind::Plane,
            1 => TerrainKind::Ramp,
            2 => TerrainKind::Step,
            3 => TerrainKind::Gully,
            k => return Err(format!("`terrain` must be 0-3, got {k}")),
        };
        Ok(TerrainSpec {
            kind,
            slope: self.slope,
            bank: self.bank,
            feature_x: self.feature_x,
            feature_height: self.feature_height,
            feature_width: self.feature_width,
            feature_length: self.feature_length,
            adhesion: self.adhesion.unwrap_or(file.vehicle.adhesion),
            rolling_resistance: self
                .rolling_resistance
                .unwrap_or(file.vehicle.rolling_resistance),
        })
    }
}

/// Reads the vehicle file `value` names (see the module docs).
pub fn read_vehicle(value: &str, resources: Option<&Path>) -> Result<VehicleFile, String> {
    let name = value.trim();
    if name.is_empty() {
        return Ok(VehicleFile::support_equipment());
    }
    let given = Path::new(name);
    let path = if given.is_absolute() {
        given.to_path_buf()
    } else {
        if !given
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(format!(
                "parameterSet `{name}`: a relative name must stay inside resources/ (no ..)"
            ));
        }
        let dir = resources.ok_or_else(|| {
            format!("parameterSet `{name}`: the FMU was instantiated without a usable resource location")
        })?;
        dir.join(given)
    };
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("parameterSet `{name}`: cannot read {}: {e}", path.display()))?;
    VehicleFile::from_toml(name, &text).map_err(|e| format!("parameterSet `{name}`: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/params/tracked")
    }

    #[test]
    fn names_resolve_in_resources_or_as_absolute_paths() {
        let d = dir();
        let a = read_vehicle("support_equipment.toml", Some(&d)).unwrap();
        assert_eq!(a, VehicleFile::support_equipment());
        let abs = d.join("support_equipment.toml").canonicalize().unwrap();
        assert_eq!(read_vehicle(abs.to_str().unwrap(), None).unwrap(), a);
        assert_eq!(read_vehicle("", None).unwrap(), a);
        for bad in ["../tracked/support_equipment.toml", "missing.toml"] {
            let e = read_vehicle(bad, Some(&d)).unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
        assert!(read_vehicle("support_equipment.toml", None).is_err());
    }

    #[test]
    fn explicit_surface_values_win() {
        let f = VehicleFile::support_equipment();
        let mut p = RunParams::default();
        assert_eq!(p.terrain_spec(&f).unwrap().adhesion, 0.9);
        p.adhesion = Some(0.5);
        p.rolling_resistance = Some(0.05);
        let t = p.terrain_spec(&f).unwrap();
        assert_eq!((t.adhesion, t.rolling_resistance), (0.5, 0.05));
        p.terrain = 7;
        assert!(p.terrain_spec(&f).unwrap_err().contains("terrain"));
    }
}
