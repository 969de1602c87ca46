//! `trrex tracked <vehicle.toml> [--csv]`: the tracked vehicle's driving-theory table.
//!
//! The runtime knows no physics: it loads `tracked.fmu` through the FMI C API like any
//! importer, points its `parameterSet` at the vehicle file (an absolute path), enters
//! Initialization Mode and reads every calculated parameter `theory.<quantity>`. Each is
//! printed in its display unit where the model description declares one (degrees for angles)
//! under the name `<quantity>_<unit>` (`uphill_tipover_deg`, `max_obstacle_m`,
//! `straight_torque_Nm`; the unit's dots dropped, none for dimensionless values). So the
//! numbers are exactly those an FMI tool sees, computed by the same code that drives the
//! vehicle in simulation.
//!
//! Which FMU: `--fmu`, else `$TRREX_TRACKED_FMU`, else `target/fmu/tracked.fmu` next to the
//! `trrex` binary's `target/` folder, else `target/fmu/tracked.fmu` under the current
//! directory.

use std::path::{Path, PathBuf};

use crate::error::MasterError;
use crate::fmi::instance::{Fmu, Instance};
use crate::fmi::model_description::{Causality, ModelDescription};
use trrex_fmi2::types::VarType;

/// Prefix of the report's calculated parameters.
pub const PREFIX: &str = "theory.";

/// One row of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// `<quantity>_<unit>`.
    pub quantity: String,
    /// Value in `unit`.
    pub value: f64,
    /// Unit as declared (display unit where one is declared).
    pub unit: String,
    /// The variable's description.
    pub description: String,
}

/// Where to look for `tracked.fmu` when `--fmu` is not given.
pub fn default_fmu() -> PathBuf {
    if let Some(p) = std::env::var_os("TRREX_TRACKED_FMU") {
        return PathBuf::from(p);
    }
    let beside_binary = std::env::current_exe().ok().and_then(|exe| {
        // target/<profile>/trrex -> target/fmu/tracked.fmu
        let target = exe.parent()?.parent()?;
        Some(target.join("fmu").join("tracked.fmu"))
    });
    match beside_binary {
        Some(p) if p.is_file() => p,
        _ => PathBuf::from("target/fmu/tracked.fmu"),
    }
}

/// `<name>_<unit token>` as in `trrex_models::tracked::report` (the unit's dots dropped;
/// dimensionless: the bare name).
pub fn quantity_name(name: &str, unit: &str) -> String {
    let token: String = unit.chars().filter(|c| *c != '.').collect();
    if token.is_empty() || token == "1" {
        name.to_string()
    } else {
        format!("{name}_{token}")
    }
}

/// The unit shown and the factor and offset from the SI value.
fn display(md: &ModelDescription, unit: Option<&str>, display: Option<&str>) -> (String, f64, f64) {
    let Some(unit) = unit else {
        return (String::new(), 1.0, 0.0);
    };
    if let Some(d) = display.and_then(|d| {
        md.unit(unit)
            .and_then(|u| u.display_units.iter().find(|x| x.name == d))
    }) {
        return (d.name.clone(), d.factor, d.offset);
    }
    (unit.to_string(), 1.0, 0.0)
}

/// Computes the report of `vehicle` with the FMU at `fmu`.
pub fn report(fmu: &Path, vehicle: &Path) -> Result<Vec<Row>, MasterError> {
    if !fmu.is_file() {
        return Err(MasterError::Config(format!(
            "no tracked FMU at {} (build it with `cargo xtask fmu`, or pass --fmu)",
            fmu.display()
        )));
    }
    let vehicle = vehicle
        .canonicalize()
        .map_err(|e| MasterError::Config(format!("vehicle file {}: {e}", vehicle.display())))?;
    let vehicle = vehicle
        .to_str()
        .ok_or_else(|| MasterError::Config("the vehicle file's path is not UTF-8".into()))?;
    let fmu = Fmu::open(fmu)?;
    let md = fmu.model_description().clone();
    let set = md.variable("parameterSet").ok_or_else(|| {
        MasterError::Config(format!(
            "{} has no `parameterSet` parameter: not a tracked-vehicle FMU",
            md.model_name
        ))
    })?;
    let vars: Vec<_> = md
        .variables
        .iter()
        .filter(|v| {
            v.name.starts_with(PREFIX)
                && v.causality == Causality::CalculatedParameter
                && v.ty == VarType::Real
        })
        .collect();
    if vars.is_empty() {
        return Err(MasterError::Config(format!(
            "{} has no `{PREFIX}*` calculated parameters: not a tracked-vehicle FMU",
            md.model_name
        )));
    }
    let mut inst = Instance::instantiate(&fmu, "tracked_report", false)?;
    inst.setup_experiment(None, 0.0, None)?;
    inst.set_string(&[set.vr], &[vehicle])?;
    inst.enter_initialization_mode()?;
    let vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
    let mut values = vec![0.0; vrs.len()];
    inst.get_real(&vrs, &mut values)?;
    inst.exit_initialization_mode()?;
    inst.terminate()?;
    Ok(vars
        .iter()
        .zip(values)
        .map(|(v, si)| {
            let (unit, factor, offset) = display(&md, v.unit.as_deref(), v.display_unit.as_deref());
            Row {
                quantity: quantity_name(&v.name[PREFIX.len()..], &unit),
                value: factor * si + offset,
                unit,
                description: v.description.clone().unwrap_or_default(),
            }
        })
        .collect())
}

/// The report as `quantity,value,unit` CSV (values in shortest round-trip form).
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from("quantity,value,unit\n");
    for r in rows {
        s.push_str(&format!("{},{},{}\n", r.quantity, r.value, r.unit));
    }
    s
}

/// The report as an aligned table for a terminal.
pub fn table(title: &str, rows: &[Row]) -> String {
    let w = rows
        .iter()
        .map(|r| r.quantity.len())
        .max()
        .unwrap_or(8)
        .max(8);
    let mut s = format!(
        "{title}\n\n{:<w$}  {:>14}  {:<5}  what\n",
        "quantity", "value", "unit"
    );
    for r in rows {
        let v = if r.value.abs() >= 1e5 || (r.value != 0.0 && r.value.abs() < 1e-3) {
            format!("{:.4e}", r.value)
        } else {
            format!("{:.4}", r.value)
        };
        s.push_str(&format!(
            "{:<w$}  {:>14}  {:<5}  {}\n",
            r.quantity, v, r.unit, r.description
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantity_names_follow_the_models_rule() {
        assert_eq!(quantity_name("uphill_tipover", "deg"), "uphill_tipover_deg");
        assert_eq!(
            quantity_name("straight_torque", "N.m"),
            "straight_torque_Nm"
        );
        assert_eq!(
            quantity_name("traction_condition", "1"),
            "traction_condition"
        );
        assert_eq!(quantity_name("x", ""), "x");
    }
}
