//! The FMU's parameter values and where they come from.
//!
//! # Precedence (lowest first)
//! 1. Built-in defaults: leg design A (`models/params/prototype_a.toml`) on Surface 1
//!    (`surface1.toml`), the physics crate's controller and actuator setting.
//! 2. The files named by the String parameter `parameterSet` (comma separated, read from the
//!    FMU's `resources/` folder, applied in order). A file holds a `[rover]` table
//!    (`Rw h1 h2 lx ly M mL IzB IzC`) and/or a `[surface]` table (`g Crr mu_s beta`), each
//!    complete, exactly as in `models/params/*.toml`; it is validated when `parameterSet` is set.
//! 3. Parameters set explicitly with `fmi2SetReal`/`fmi2SetInteger`, whenever they were set
//!    (before or after `parameterSet`): an explicit value always wins.
//!
//! The effective values are recomputed from the three layers on every change, so changing
//! `parameterSet` from one file to another never leaves values of the first behind.

use crate::variables::vr;
use serde::{Deserialize, Serialize};
use std::path::{Component, Path};
use trrex_models::params::Rover;
use trrex_models::terrain::Surface;

/// Effective parameter values (SI units; names as the FMU variables).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Rw, m.
    pub rw: f64,
    /// h1, m.
    pub h1: f64,
    /// h2, m.
    pub h2: f64,
    /// lx, m.
    pub lx: f64,
    /// ly, m.
    pub ly: f64,
    /// M, kg.
    pub m: f64,
    /// mL, kg.
    pub ml: f64,
    /// IzB, kg m².
    pub izb: f64,
    /// IzC, kg m².
    pub izc: f64,
    /// g, m/s².
    pub g: f64,
    /// Crr, –.
    pub crr: f64,
    /// mu_s, –.
    pub mu_s: f64,
    /// beta, rad.
    pub beta: f64,
    /// OmegaL, rad/s.
    pub omega_l: f64,
    /// open_angle, rad.
    pub open_angle: f64,
    /// range, rad.
    pub range: f64,
    /// opening_angle, rad.
    pub opening_angle: f64,
    /// actuation_time, s.
    pub actuation_time: f64,
    /// theta0, rad.
    pub theta0: f64,
    /// omega0, rad/s.
    pub omega0: f64,
    /// controller: 0 inputs, 1 static, 2 dynamic.
    pub controller: i32,
    /// formulation: 0 no-slip, 1 relaxed.
    pub formulation: i32,
    /// profile: 0 cubic, 1 piston.
    pub profile: i32,
    /// direction: ±1.
    pub direction: i32,
}

impl Params {
    /// Layer 1: the built-in defaults.
    pub fn defaults() -> Self {
        let rover = Rover::builtin("A").expect("built-in rover A parses");
        let surface = Surface::builtin("surface1").expect("built-in surface1 parses");
        let s = crate::physics::default_setting();
        let mut p = Self {
            rw: 0.0,
            h1: 0.0,
            h2: 0.0,
            lx: 0.0,
            ly: 0.0,
            m: 0.0,
            ml: 0.0,
            izb: 0.0,
            izc: 0.0,
            g: 0.0,
            crr: 0.0,
            mu_s: 0.0,
            beta: 0.0,
            omega_l: s.omega_l,
            open_angle: s.open_angle,
            range: s.range,
            opening_angle: s.opening_angle,
            actuation_time: s.actuation_time,
            theta0: 0.0,
            omega0: 0.0,
            controller: s.controller,
            formulation: 0,
            profile: s.profile,
            direction: s.direction,
        };
        p.apply_rover(&rover);
        p.apply_surface(&surface);
        p
    }

    fn apply_rover(&mut self, r: &Rover) {
        (self.rw, self.h1, self.h2, self.lx, self.ly) = (r.rw, r.h1, r.h2, r.lx, r.ly);
        (self.m, self.ml, self.izb, self.izc) = (r.m, r.ml, r.izb, r.izc);
    }

    fn apply_surface(&mut self, s: &Surface) {
        (self.g, self.crr, self.mu_s, self.beta) = (s.g, s.crr, s.mu_s, s.beta);
    }

    /// The rover part.
    pub fn rover(&self) -> Rover {
        Rover {
            rw: self.rw,
            h1: self.h1,
            h2: self.h2,
            lx: self.lx,
            ly: self.ly,
            m: self.m,
            ml: self.ml,
            izb: self.izb,
            izc: self.izc,
        }
    }

    /// The surface part.
    pub fn surface(&self) -> Surface {
        Surface {
            g: self.g,
            crr: self.crr,
            mu_s: self.mu_s,
            beta: self.beta,
        }
    }

    /// The Real parameter with value reference `r`.
    pub fn real_mut(&mut self, r: u32) -> Option<&mut f64> {
        Some(match r {
            vr::RW => &mut self.rw,
            vr::H1 => &mut self.h1,
            vr::H2 => &mut self.h2,
            vr::LX => &mut self.lx,
            vr::LY => &mut self.ly,
            vr::M => &mut self.m,
            vr::ML => &mut self.ml,
            vr::IZB => &mut self.izb,
            vr::IZC => &mut self.izc,
            vr::G => &mut self.g,
            vr::CRR => &mut self.crr,
            vr::MU_S => &mut self.mu_s,
            vr::BETA => &mut self.beta,
            vr::OMEGA_L => &mut self.omega_l,
            vr::OPEN_ANGLE => &mut self.open_angle,
            vr::RANGE => &mut self.range,
            vr::OPENING_ANGLE => &mut self.opening_angle,
            vr::ACTUATION_TIME => &mut self.actuation_time,
            vr::THETA0 => &mut self.theta0,
            vr::OMEGA0 => &mut self.omega0,
            _ => return None,
        })
    }

    /// The Real parameter with value reference `r` (read).
    pub fn real(&self, r: u32) -> Option<f64> {
        self.clone().real_mut(r).map(|v| *v)
    }

    /// The Integer parameter with value reference `r`.
    pub fn integer_mut(&mut self, r: u32) -> Option<&mut i32> {
        Some(match r {
            vr::CONTROLLER => &mut self.controller,
            vr::FORMULATION => &mut self.formulation,
            vr::PROFILE => &mut self.profile,
            vr::DIRECTION => &mut self.direction,
            _ => return None,
        })
    }
}

/// An explicitly set parameter value (layer 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Override {
    /// A Real parameter.
    Real(u32, f64),
    /// An Integer parameter.
    Integer(u32, i32),
}

/// One parameter-set file, parsed and validated (layer 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetFile {
    /// File name as given.
    pub name: String,
    /// Its `[rover]` table.
    pub rover: Option<Rover>,
    /// Its `[surface]` table.
    pub surface: Option<Surface>,
}

/// The three layers and their result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamLayers {
    /// `parameterSet` as given.
    pub parameter_set: String,
    files: Vec<SetFile>,
    overrides: Vec<Override>,
    effective: Params,
}

impl Default for ParamLayers {
    fn default() -> Self {
        Self {
            parameter_set: String::new(),
            files: Vec::new(),
            overrides: Vec::new(),
            effective: Params::defaults(),
        }
    }
}

impl ParamLayers {
    /// The effective values.
    pub fn effective(&self) -> &Params {
        &self.effective
    }

    /// Sets a parameter explicitly.
    pub fn set(&mut self, o: Override) -> Result<(), String> {
        let key = |o: &Override| match o {
            Override::Real(r, _) | Override::Integer(r, _) => *r,
        };
        let mut probe = self.effective.clone();
        match o {
            Override::Real(r, v) => *probe.real_mut(r).ok_or(format!("no Real parameter {r}"))? = v,
            Override::Integer(r, v) => {
                *probe
                    .integer_mut(r)
                    .ok_or(format!("no Integer parameter {r}"))? = v
            }
        }
        self.overrides.retain(|x| key(x) != key(&o));
        self.overrides.push(o);
        self.recompute();
        Ok(())
    }

    /// Sets `parameterSet`: reads and validates every named file from `resources`; on any
    /// error nothing changes.
    pub fn set_parameter_set(
        &mut self,
        value: &str,
        resources: Option<&Path>,
    ) -> Result<(), String> {
        let names: Vec<&str> = value
            .split(',')
            .map(str::trim)
            .filter(|n| !n.is_empty())
            .collect();
        let mut files = Vec::with_capacity(names.len());
        for name in names {
            files.push(read_set_file(name, resources)?);
        }
        self.parameter_set = value.to_owned();
        self.files = files;
        self.recompute();
        Ok(())
    }

    fn recompute(&mut self) {
        let mut p = Params::defaults();
        for f in &self.files {
            if let Some(r) = &f.rover {
                p.apply_rover(r);
            }
            if let Some(s) = &f.surface {
                p.apply_surface(s);
            }
        }
        for o in &self.overrides {
            match *o {
                Override::Real(r, v) => {
                    if let Some(slot) = p.real_mut(r) {
                        *slot = v;
                    }
                }
                Override::Integer(r, v) => {
                    if let Some(slot) = p.integer_mut(r) {
                        *slot = v;
                    }
                }
            }
        }
        self.effective = p;
    }
}

/// Reads `resources/<name>`: a relative path without `..`, holding `[rover]` and/or `[surface]`.
fn read_set_file(name: &str, resources: Option<&Path>) -> Result<SetFile, String> {
    let rel = Path::new(name);
    if !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        return Err(format!(
            "parameterSet `{name}`: must be a file name inside resources/ (no absolute path, no ..)"
        ));
    }
    let dir = resources.ok_or_else(|| {
        format!(
            "parameterSet `{name}`: the FMU was instantiated without a usable resource location"
        )
    })?;
    let path = dir.join(rel);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("parameterSet `{name}`: cannot read {}: {e}", path.display()))?;
    parse_set_file(name, &text)
}

/// Parses a parameter-set text; errors name the file and the field.
pub fn parse_set_file(name: &str, text: &str) -> Result<SetFile, String> {
    let table: toml::Table =
        toml::from_str(text).map_err(|e| format!("parameterSet `{name}`: {e}"))?;
    if let Some(other) = table.keys().find(|k| *k != "rover" && *k != "surface") {
        return Err(format!(
            "parameterSet `{name}`: unknown table `{other}` (expected [rover] and/or [surface])"
        ));
    }
    let section = |key: &str| -> Result<Option<String>, String> {
        table
            .get(key)
            .map(|v| {
                let mut one = toml::Table::new();
                one.insert(key.to_owned(), v.clone());
                toml::to_string(&one).map_err(|e| format!("parameterSet `{name}`: {e}"))
            })
            .transpose()
    };
    let rover = section("rover")?
        .map(|t| Rover::from_toml(name, &t).map_err(|e| format!("parameterSet `{name}`: {e}")))
        .transpose()?;
    let surface = section("surface")?
        .map(|t| Surface::from_toml(name, &t).map_err(|e| format!("parameterSet `{name}`: {e}")))
        .transpose()?;
    if rover.is_none() && surface.is_none() {
        return Err(format!(
            "parameterSet `{name}`: neither [rover] nor [surface] in the file"
        ));
    }
    Ok(SetFile {
        name: name.to_owned(),
        rover,
        surface,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params_dir() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/params")
    }

    #[test]
    fn defaults_are_leg_a_on_surface_1() {
        let p = Params::defaults();
        assert_eq!((p.rw, p.lx, p.ml, p.izc), (0.3937, 0.1967, 0.8720, 0.0082));
        assert_eq!((p.g, p.crr, p.mu_s, p.beta), (9.81, 0.0035, 0.5, 0.0));
    }

    #[test]
    fn explicit_values_win_over_the_parameter_set_in_any_order() {
        let dir = params_dir();
        let mut l = ParamLayers::default();
        l.set(Override::Real(vr::ML, 2.0)).unwrap();
        l.set_parameter_set("prototype_b.toml, surface2.toml", Some(&dir))
            .unwrap();
        let p = l.effective();
        assert_eq!(p.ml, 2.0, "explicit mL kept");
        assert_eq!(p.lx, 0.2419, "leg B from the file");
        assert_eq!(p.crr, 0.0175, "surface 2 from the file");
        l.set(Override::Real(vr::CRR, 0.01)).unwrap();
        assert_eq!(l.effective().crr, 0.01);
        // Switching files drops the first file's values.
        l.set_parameter_set("prototype_c.toml", Some(&dir)).unwrap();
        assert_eq!(l.effective().lx, 0.2624);
        assert_eq!(l.effective().mu_s, 0.5, "surface back to the default");
        assert_eq!(l.effective().crr, 0.01, "explicit Crr kept");
    }

    #[test]
    fn bad_parameter_sets_are_refused_and_change_nothing() {
        let dir = params_dir();
        let mut l = ParamLayers::default();
        let before = l.clone();
        for bad in ["../params/prototype_a.toml", "/etc/passwd", "missing.toml"] {
            let e = l.set_parameter_set(bad, Some(&dir)).unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
        assert!(l.set_parameter_set("prototype_a.toml", None).is_err());
        assert_eq!(l, before);
        let e = parse_set_file("x.toml", "[rover]\nRw = 0.3\n").unwrap_err();
        assert!(e.contains("x.toml"), "{e}");
        let e = parse_set_file(
            "neg.toml",
            "[surface]\ng = 9.81\nCrr = -1.0\nmu_s = 0.5\nbeta = 0.0\n",
        )
        .unwrap_err();
        assert!(e.contains("surface.Crr"), "{e}");
        assert!(parse_set_file("t.toml", "[wheels]\nn = 4\n")
            .unwrap_err()
            .contains("wheels"));
    }
}
