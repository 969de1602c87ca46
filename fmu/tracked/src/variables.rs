//! The variable table of `tracked.fmu`. modelDescription.xml is generated from it and every
//! `fmi2Get*`/`fmi2Set*` is checked against it.
//!
//! Value references: 0-19 Real parameters, 30-39 Integer parameters, 40 `parameterSet`,
//! 100-102 inputs, 200-249 outputs, 300-399 the calculated parameters `theory.<quantity>`
//! (one per row of `trrex_models::tracked::report::QUANTITIES`, in its order).

use std::sync::OnceLock;
use trrex_fmi2::{Causality as C, Start, VarType as T, Variability as V, Variable};
use trrex_models::tracked::report::QUANTITIES;

use crate::params::RunParams;

/// Value references.
pub mod vr {
    #![allow(missing_docs)]
    pub const SLOPE: u32 = 0;
    pub const BANK: u32 = 1;
    pub const FEATURE_X: u32 = 2;
    pub const FEATURE_HEIGHT: u32 = 3;
    pub const FEATURE_WIDTH: u32 = 4;
    pub const FEATURE_LENGTH: u32 = 5;
    pub const ADHESION: u32 = 6;
    pub const ROLLING_RESISTANCE: u32 = 7;
    pub const X0: u32 = 8;
    pub const Y0: u32 = 9;
    pub const YAW0: u32 = 10;
    pub const SOLVER_STEP: u32 = 11;
    pub const SPROCKET_INERTIA: u32 = 12;
    pub const TERRAIN: u32 = 30;
    pub const PARAMETER_SET: u32 = 40;
    pub const SPROCKET_LEFT: u32 = 100;
    pub const SPROCKET_RIGHT: u32 = 101;
    pub const SPEED_CONTROL: u32 = 102;
    pub const X: u32 = 200;
    pub const Y: u32 = 201;
    pub const Z: u32 = 202;
    pub const VX: u32 = 203;
    pub const VY: u32 = 204;
    pub const VZ: u32 = 205;
    pub const ROLL: u32 = 206;
    pub const PITCH: u32 = 207;
    pub const YAW: u32 = 208;
    pub const WX: u32 = 209;
    pub const WY: u32 = 210;
    pub const WZ: u32 = 211;
    pub const FORWARD_SPEED: u32 = 212;
    pub const TILT: u32 = 213;
    /// `left.<field>` is `LEFT + field`, `right.<field>` is `RIGHT + field`, field in
    /// [`super::TRACK_FIELDS`] order.
    pub const LEFT: u32 = 220;
    pub const RIGHT: u32 = 230;
    pub const TIPPED: u32 = 240;
    pub const RHS_EVALUATIONS: u32 = 241;
    /// `theory.<quantity i>` is `THEORY + i`.
    pub const THEORY: u32 = 300;
}

/// Per-track outputs: (name, unit, description).
pub const TRACK_FIELDS: [(&str, &str, &str); 6] = [
    ("speed", "rad/s", "sprocket angular speed, positive driving forward"),
    ("torque", "N.m", "sprocket (motor) torque, positive driving forward"),
    ("power", "W", "sprocket power, torque times speed"),
    ("normal_force", "N", "total normal ground force on the track"),
    ("traction", "N", "ground force on the track along its envelope (positive forward): the traction it transmits"),
    ("lateral_force", "N", "ground force on the track along the body's y axis (left)"),
];

/// The table (built once; immutable afterwards).
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(build)
}

#[allow(clippy::too_many_arguments)]
fn real_param(
    name: &'static str,
    vr: u32,
    start: f64,
    unit: &'static str,
    display: Option<&'static str>,
    min: Option<f64>,
    max: Option<f64>,
    description: &'static str,
) -> Variable {
    Variable {
        variability: V::Fixed,
        start: Start::Real(start),
        unit: Some(unit),
        display_unit: display,
        min,
        max,
        description,
        ..Variable::new(name, vr, T::Real, C::Parameter)
    }
}

fn real_output(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    display: Option<&'static str>,
    description: &'static str,
) -> Variable {
    Variable {
        unit: Some(unit),
        display_unit: display,
        description,
        ..Variable::new(name, vr, T::Real, C::Output)
    }
}

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn build() -> Vec<Variable> {
    let d = RunParams::default();
    let v = trrex_models::tracked::VehicleFile::support_equipment().vehicle;
    let deg = Some("deg");
    let slope_lim = Some(1.4);
    let mut t = vec![
        real_param("slope", vr::SLOPE, d.slope, "rad", deg, Some(-1.4), slope_lim, "terrain slope rising toward +x (plane; ramp: negative descends)"),
        real_param("bank", vr::BANK, d.bank, "rad", deg, Some(-1.4), slope_lim, "plane slope rising toward +y (left): a cross slope"),
        real_param("feature_x", vr::FEATURE_X, d.feature_x, "m", None, None, None, "where the ramp, step or gully starts"),
        real_param("feature_height", vr::FEATURE_HEIGHT, d.feature_height, "m", Some("mm"), Some(0.001), Some(2.0), "step height or gully depth"),
        real_param("feature_width", vr::FEATURE_WIDTH, d.feature_width, "m", Some("mm"), Some(0.03), Some(5.0), "gully width"),
        real_param("feature_length", vr::FEATURE_LENGTH, d.feature_length, "m", None, Some(0.5), Some(500.0), "ramp length along the slope"),
        real_param("adhesion", vr::ADHESION, v.adhesion, "1", None, Some(1e-3), Some(3.0), "surface adhesion phi (default: the vehicle file's)"),
        real_param("rolling_resistance", vr::ROLLING_RESISTANCE, v.rolling_resistance, "1", None, Some(0.0), Some(1.0), "surface rolling-resistance coefficient f (default: the vehicle file's)"),
        real_param("x0", vr::X0, d.start.0, "m", None, None, None, "initial x of the centre of mass"),
        real_param("y0", vr::Y0, d.start.1, "m", None, None, None, "initial y of the centre of mass"),
        real_param("yaw0", vr::YAW0, d.start.2, "rad", deg, None, None, "initial heading"),
        real_param("solver_step", vr::SOLVER_STEP, d.solver_step, "s", None, Some(1e-5), Some(0.01), "fixed RK4 step"),
        real_param("sprocket_inertia", vr::SPROCKET_INERTIA, d.sprocket_inertia, "kg.m2", None, Some(1e-4), None, "sprocket plus track inertia about the sprocket axle"),
        Variable {
            variability: V::Fixed,
            start: Start::Integer(d.terrain),
            min: Some(0.0),
            max: Some(3.0),
            description: "0 plane (slope, bank), 1 flat-ramp-flat, 2 step, 3 gully",
            ..Variable::new("terrain", vr::TERRAIN, T::Integer, C::Parameter)
        },
        Variable {
            variability: V::Fixed,
            start: Start::String(""),
            description: "vehicle file: a name in resources/ (e.g. \"support_equipment.toml\") or an absolute path; empty: the built-in support equipment",
            ..Variable::new("parameterSet", vr::PARAMETER_SET, T::String, C::Parameter)
        },
        Variable {
            start: Start::Real(0.0),
            description: "left sprocket command: speed (rad/s) with speed_control, else torque (N m); positive drives forward",
            ..Variable::new("sprocket_left", vr::SPROCKET_LEFT, T::Real, C::Input)
        },
        Variable {
            start: Start::Real(0.0),
            description: "right sprocket command: speed (rad/s) with speed_control, else torque (N m); positive drives forward",
            ..Variable::new("sprocket_right", vr::SPROCKET_RIGHT, T::Real, C::Input)
        },
        Variable {
            start: Start::Boolean(true),
            description: "sprocket commands are speeds (a speed servo per motor) when true, torques when false",
            ..Variable::new("speed_control", vr::SPEED_CONTROL, T::Boolean, C::Input)
        },
    ];
    let outputs: [(
        &'static str,
        u32,
        &'static str,
        Option<&'static str>,
        &'static str,
    ); 14] = [
        (
            "x",
            vr::X,
            "m",
            None,
            "centre of mass, world x (forward at start)",
        ),
        ("y", vr::Y, "m", None, "centre of mass, world y (left)"),
        ("z", vr::Z, "m", None, "centre of mass, world z (up)"),
        (
            "vx",
            vr::VX,
            "m/s",
            Some("km/h"),
            "centre-of-mass velocity, world x",
        ),
        (
            "vy",
            vr::VY,
            "m/s",
            Some("km/h"),
            "centre-of-mass velocity, world y",
        ),
        (
            "vz",
            vr::VZ,
            "m/s",
            Some("km/h"),
            "centre-of-mass velocity, world z",
        ),
        (
            "roll",
            vr::ROLL,
            "rad",
            deg,
            "roll about x (Z-Y-X angles), positive left side up",
        ),
        (
            "pitch",
            vr::PITCH,
            "rad",
            deg,
            "pitch about y (Z-Y-X angles), positive nose down",
        ),
        (
            "yaw",
            vr::YAW,
            "rad",
            deg,
            "yaw about z (Z-Y-X angles), positive turning left",
        ),
        (
            "wx",
            vr::WX,
            "rad/s",
            Some("deg/s"),
            "angular velocity, body x",
        ),
        (
            "wy",
            vr::WY,
            "rad/s",
            Some("deg/s"),
            "angular velocity, body y",
        ),
        (
            "wz",
            vr::WZ,
            "rad/s",
            Some("deg/s"),
            "angular velocity, body z (yaw rate)",
        ),
        (
            "forward_speed",
            vr::FORWARD_SPEED,
            "m/s",
            Some("km/h"),
            "velocity along the body's x axis",
        ),
        (
            "tilt",
            vr::TILT,
            "rad",
            deg,
            "angle of the body's z axis from the vertical",
        ),
    ];
    for (name, r, unit, display, desc) in outputs {
        t.push(real_output(name, r, unit, display, desc));
    }
    for (side, base) in [("left", vr::LEFT), ("right", vr::RIGHT)] {
        for (i, (field, unit, desc)) in TRACK_FIELDS.iter().enumerate() {
            let display = (*unit == "rad/s").then_some("rpm");
            t.push(real_output(
                leak(format!("{side}.{field}")),
                base + i as u32,
                unit,
                display,
                desc,
            ));
        }
    }
    t.push(Variable {
        description: "the vehicle tipped over: body tilt beyond 80 degrees (latched)",
        ..Variable::new("tipped", vr::TIPPED, T::Boolean, C::Output)
    });
    t.push(Variable {
        description: "right-hand-side evaluations so far (cost counter; saturates at 2^31-1)",
        ..Variable::new(
            "rhs_evaluations",
            vr::RHS_EVALUATIONS,
            T::Integer,
            C::Output,
        )
    });
    for (i, q) in QUANTITIES.iter().enumerate() {
        t.push(Variable {
            variability: V::Fixed,
            unit: Some(q.unit),
            display_unit: (q.report_unit != q.unit).then_some(q.report_unit),
            description: q.description,
            ..Variable::new(
                leak(format!("theory.{}", q.name)),
                vr::THEORY + i as u32,
                T::Real,
                C::CalculatedParameter,
            )
        });
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_legal_and_has_the_issue_names() {
        trrex_fmi2::variable::check_table(table()).unwrap();
        let names: Vec<&str> = table().iter().map(|v| v.name).collect();
        for n in [
            "sprocket_left",
            "sprocket_right",
            "speed_control",
            "parameterSet",
            "x",
            "roll",
            "wz",
            "left.torque",
            "right.power",
            "left.traction",
            "theory.uphill_tipover",
            "theory.steer_right_torque",
        ] {
            assert!(names.contains(&n), "missing {n}");
        }
        let sc = table().iter().find(|v| v.name == "speed_control").unwrap();
        assert_eq!((sc.ty, sc.causality), (T::Boolean, C::Input));
        let up = table()
            .iter()
            .find(|v| v.name == "theory.uphill_tipover")
            .unwrap();
        assert_eq!((up.unit, up.display_unit), (Some("rad"), Some("deg")));
        assert_eq!(up.causality, C::CalculatedParameter);
    }
}
