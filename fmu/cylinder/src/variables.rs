//! The variable table of `trrex_cylinder.fmu` — names fixed by SPEC "Cylinder FMU interface"
//! plus the extras users need (controller and actuator settings, initial state, leg rates,
//! energy, a right-hand-side counter). modelDescription.xml is generated from this table and
//! every `fmi2Get*`/`fmi2Set*` is checked against it.
//!
//! Value references are grouped: 0-29 Real parameters, 30-39 Integer parameters, 40 the
//! parameter-set String, 100-104 inputs, 200-229 outputs. Start values of parameters are the
//! defaults of [`crate::params::Params::defaults`] (leg design A on Surface 1), so the XML can
//! never disagree with what an instance starts from.

use crate::params::Params;
use std::sync::OnceLock;
use trrex_fmi2::{Causality as C, Start, VarType as T, Variability as V, Variable};

/// Value references (one constant per variable).
pub mod vr {
    #![allow(missing_docs)]
    pub const RW: u32 = 0;
    pub const H1: u32 = 1;
    pub const H2: u32 = 2;
    pub const LX: u32 = 3;
    pub const LY: u32 = 4;
    pub const M: u32 = 5;
    pub const ML: u32 = 6;
    pub const IZB: u32 = 7;
    pub const IZC: u32 = 8;
    pub const G: u32 = 9;
    pub const CRR: u32 = 10;
    pub const MU_S: u32 = 11;
    pub const BETA: u32 = 12;
    pub const OMEGA_L: u32 = 13;
    pub const OPEN_ANGLE: u32 = 14;
    pub const RANGE: u32 = 15;
    pub const OPENING_ANGLE: u32 = 16;
    pub const ACTUATION_TIME: u32 = 17;
    pub const THETA0: u32 = 18;
    pub const OMEGA0: u32 = 19;
    pub const CONTROLLER: u32 = 30;
    pub const FORMULATION: u32 = 31;
    pub const PROFILE: u32 = 32;
    pub const DIRECTION: u32 = 33;
    pub const PARAMETER_SET: u32 = 40;
    /// `leg[j].cmd` is `LEG_CMD + j - 1`.
    pub const LEG_CMD: u32 = 100;
    pub const ACTUATE: u32 = 104;
    pub const THETA: u32 = 200;
    pub const OMEGA: u32 = 201;
    pub const X: u32 = 202;
    /// `leg[j].gamma` is `LEG_GAMMA + j - 1`.
    pub const LEG_GAMMA: u32 = 203;
    /// `leg[j].gamma_dot` is `LEG_GAMMA_DOT + j - 1`.
    pub const LEG_GAMMA_DOT: u32 = 207;
    pub const F_N: u32 = 211;
    pub const F_FR: u32 = 212;
    pub const SLIP_RATIO: u32 = 213;
    pub const ENERGY: u32 = 214;
    pub const SLIPPING: u32 = 220;
    pub const INTERFERENCE: u32 = 221;
    pub const STALLED: u32 = 222;
    pub const RHS_EVALUATIONS: u32 = 230;
}

/// The table (built once from the defaults; immutable afterwards).
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(|| build(&Params::defaults()))
}

/// A fixed Real parameter with unit, bounds and description.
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

fn int_param(
    name: &'static str,
    vr: u32,
    start: i32,
    min: i32,
    max: i32,
    description: &'static str,
) -> Variable {
    Variable {
        variability: V::Fixed,
        start: Start::Integer(start),
        min: Some(f64::from(min)),
        max: Some(f64::from(max)),
        description,
        ..Variable::new(name, vr, T::Integer, C::Parameter)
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

fn bool_output(name: &'static str, vr: u32, description: &'static str) -> Variable {
    Variable {
        description,
        ..Variable::new(name, vr, T::Boolean, C::Output)
    }
}

const LEG_CMD_NAMES: [&str; 4] = ["leg[1].cmd", "leg[2].cmd", "leg[3].cmd", "leg[4].cmd"];
const LEG_GAMMA_NAMES: [&str; 4] = [
    "leg[1].gamma",
    "leg[2].gamma",
    "leg[3].gamma",
    "leg[4].gamma",
];
const LEG_GAMMA_DOT_NAMES: [&str; 4] = [
    "leg[1].gamma_dot",
    "leg[2].gamma_dot",
    "leg[3].gamma_dot",
    "leg[4].gamma_dot",
];

/// Builds the table with parameter start values from `d`.
fn build(d: &Params) -> Vec<Variable> {
    let pos = Some(0.0);
    let mut t = vec![
        real_param("Rw", vr::RW, d.rw, "m", Some("mm"), Some(1e-3), None, "outer (rolling) radius"),
        real_param("h1", vr::H1, d.h1, "m", Some("mm"), None, None, "hinge location from the chassis centre, first component"),
        real_param("h2", vr::H2, d.h2, "m", Some("mm"), None, None, "hinge location from the chassis centre, second component"),
        real_param("lx", vr::LX, d.lx, "m", Some("mm"), None, None, "leg centre of mass from its hinge, along the leg frame x axis"),
        real_param("ly", vr::LY, d.ly, "m", Some("mm"), None, None, "leg centre of mass from its hinge, along the leg frame y axis (toward the centre)"),
        real_param("M", vr::M, d.m, "kg", None, Some(1e-6), None, "chassis mass"),
        real_param("mL", vr::ML, d.ml, "kg", None, Some(1e-6), None, "mass of each leg"),
        real_param("IzB", vr::IZB, d.izb, "kg.m2", None, Some(1e-9), None, "chassis inertia about its centre B"),
        real_param("IzC", vr::IZC, d.izc, "kg.m2", None, Some(1e-9), None, "leg inertia about its own centre of mass"),
        real_param("g", vr::G, d.g, "m/s2", None, Some(1e-6), None, "gravitational acceleration"),
        real_param("Crr", vr::CRR, d.crr, "1", None, pos, None, "rolling-resistance coefficient"),
        real_param("mu_s", vr::MU_S, d.mu_s, "1", None, Some(1e-6), None, "static friction coefficient (slip monitor)"),
        real_param("beta", vr::BETA, d.beta, "rad", Some("deg"), Some(-1.5), Some(1.5), "ground slope, positive uphill toward +x"),
        real_param("OmegaL", vr::OMEGA_L, d.omega_l, "rad/s", Some("deg/s"), Some(1e-6), None, "limiting speed of dynamic ranges (controller = 2)"),
        real_param("open_angle", vr::OPEN_ANGLE, d.open_angle, "rad", Some("deg"), None, None, "controller: open angle of leg 1 in the progress angle (later windows add 2 pi)"),
        real_param("range", vr::RANGE, d.range, "rad", Some("deg"), Some(1e-6), None, "controller: range of operation (close minus open angle) at rest"),
        real_param("opening_angle", vr::OPENING_ANGLE, d.opening_angle, "rad", Some("deg"), Some(1e-6), Some(3.0), "leg opening angle reached at command 1"),
        real_param("actuation_time", vr::ACTUATION_TIME, d.actuation_time, "s", None, Some(1e-6), None, "duration of one rest-to-rest cubic leg motion (profile = 0)"),
        real_param("theta0", vr::THETA0, d.theta0, "rad", Some("deg"), None, None, "initial chassis angle"),
        real_param("omega0", vr::OMEGA0, d.omega0, "rad/s", Some("deg/s"), None, None, "initial chassis angular speed"),
        int_param("controller", vr::CONTROLLER, d.controller, 0, 2, "0 leg commands from the inputs, 1 static ranges, 2 dynamic ranges"),
        int_param("formulation", vr::FORMULATION, d.formulation, 0, 1, "0 no-slip Newton-Euler, 1 constraint relaxation"),
        int_param("profile", vr::PROFILE, d.profile, 0, 1, "leg actuation profile: 0 rest-to-rest cubic, 1 linear-motor piston"),
        int_param("direction", vr::DIRECTION, d.direction, -1, 1, "controller rolling direction: +1 toward +x, -1 toward -x (0 is rejected)"),
        Variable {
            variability: V::Fixed,
            start: Start::String(""),
            description: "parameter-set files in resources/, comma separated (e.g. \"prototype_b.toml,surface2.toml\"); explicitly set parameters override them",
            ..Variable::new("parameterSet", vr::PARAMETER_SET, T::String, C::Parameter)
        },
    ];
    for (j, name) in LEG_CMD_NAMES.iter().enumerate() {
        t.push(Variable {
            start: Start::Real(0.0),
            min: Some(0.0),
            max: Some(1.0),
            unit: Some("1"),
            description: "leg command (controller = 0): 0 closed ... 1 fully open",
            ..Variable::new(name, vr::LEG_CMD + j as u32, T::Real, C::Input)
        });
    }
    t.push(Variable {
        start: Start::Boolean(false),
        description: "the built-in controller runs while true (controller = 1 or 2)",
        ..Variable::new("actuate", vr::ACTUATE, T::Boolean, C::Input)
    });
    t.push(real_output(
        "theta",
        vr::THETA,
        "rad",
        Some("deg"),
        "chassis angle, positive rolling toward +x",
    ));
    t.push(real_output(
        "omega",
        vr::OMEGA,
        "rad/s",
        Some("deg/s"),
        "chassis angular speed",
    ));
    t.push(real_output(
        "x",
        vr::X,
        "m",
        None,
        "travel of the chassis centre along the ground",
    ));
    for (j, name) in LEG_GAMMA_NAMES.iter().enumerate() {
        t.push(real_output(
            name,
            vr::LEG_GAMMA + j as u32,
            "rad",
            Some("deg"),
            "leg opening angle, 0 closed",
        ));
    }
    t.push(real_output(
        "F_N",
        vr::F_N,
        "N",
        None,
        "normal ground force, positive pushing the rover off the ground",
    ));
    t.push(real_output(
        "F_fr",
        vr::F_FR,
        "N",
        None,
        "tangential ground force (friction) along +x",
    ));
    t.push(real_output(
        "slip_ratio",
        vr::SLIP_RATIO,
        "1",
        None,
        "|F_fr| / (mu_s |F_N|); 1 or more means the no-slip model is invalid",
    ));
    t.push(bool_output(
        "slipping",
        vr::SLIPPING,
        "the no-slip condition is violated now",
    ));
    t.push(bool_output(
        "interference",
        vr::INTERFERENCE,
        "the rover rolled over a leg that was not closed (latched)",
    ));
    t.push(bool_output(
        "stalled",
        vr::STALLED,
        "rolling stopped while actuating (latched)",
    ));
    for (j, name) in LEG_GAMMA_DOT_NAMES.iter().enumerate() {
        t.push(real_output(
            name,
            vr::LEG_GAMMA_DOT + j as u32,
            "rad/s",
            Some("deg/s"),
            "leg opening rate",
        ));
    }
    t.push(real_output(
        "energy",
        vr::ENERGY,
        "J",
        None,
        "mechanical energy, kinetic plus gravitational potential",
    ));
    t.push(Variable {
        description: "right-hand-side evaluations so far (cost counter; saturates at 2^31-1)",
        ..Variable::new(
            "rhs_evaluations",
            vr::RHS_EVALUATIONS,
            T::Integer,
            C::Output,
        )
    });
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_legal_and_has_the_spec_names() {
        trrex_fmi2::variable::check_table(table()).unwrap();
        let names: Vec<&str> = table().iter().map(|v| v.name).collect();
        for spec in [
            "Rw",
            "h1",
            "h2",
            "lx",
            "ly",
            "M",
            "mL",
            "IzB",
            "IzC",
            "g",
            "Crr",
            "mu_s",
            "beta",
            "controller",
            "OmegaL",
            "formulation",
            "leg[1].cmd",
            "leg[2].cmd",
            "leg[3].cmd",
            "leg[4].cmd",
            "actuate",
            "theta",
            "omega",
            "x",
            "leg[1].gamma",
            "leg[2].gamma",
            "leg[3].gamma",
            "leg[4].gamma",
            "F_N",
            "F_fr",
            "slip_ratio",
            "slipping",
            "interference",
            "stalled",
        ] {
            assert!(names.contains(&spec), "missing {spec}");
        }
        let kind = |n: &str| {
            let v = table().iter().find(|v| v.name == n).unwrap();
            (v.ty, v.causality)
        };
        assert_eq!(kind("controller"), (T::Integer, C::Parameter));
        assert_eq!(kind("formulation"), (T::Integer, C::Parameter));
        assert_eq!(kind("actuate"), (T::Boolean, C::Input));
        assert_eq!(kind("leg[3].cmd"), (T::Real, C::Input));
        assert_eq!(kind("stalled"), (T::Boolean, C::Output));
        assert_eq!(kind("beta"), (T::Real, C::Parameter));
        let beta = table().iter().find(|v| v.name == "beta").unwrap();
        assert_eq!((beta.unit, beta.display_unit), (Some("rad"), Some("deg")));
    }
}
