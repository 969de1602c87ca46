//! The designer's table: every driving-theory quantity of a vehicle file, in a fixed order
//! with fixed names, so the same list can be exported (as calculated parameters of
//! `tracked.fmu`) and printed (`trrex tracked`, `quantity,value,unit`).
//!
//! A quantity has a base name and an SI unit; the report shows it in its report unit (degrees
//! for angles) under the name `<base>_<unit token>`, e.g. `uphill_tipover_deg`,
//! `max_obstacle_m`, `straight_torque_Nm` ([`Quantity::report_name`]).

use crate::tracked::driving::{self, Resistances};
use crate::tracked::stability;
use crate::tracked::vehicle::{ScenarioInputs, Vehicle, VehicleFile};

/// One row of the table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// Base name (`uphill_tipover`).
    pub name: &'static str,
    /// SI unit (`rad`).
    pub unit: &'static str,
    /// Unit shown in the report (`deg`); equal to `unit` unless angles.
    pub report_unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

impl Quantity {
    const fn si(name: &'static str, unit: &'static str, description: &'static str) -> Self {
        Self {
            name,
            unit,
            report_unit: unit,
            description,
        }
    }

    const fn angle(name: &'static str, description: &'static str) -> Self {
        Self {
            name,
            unit: "rad",
            report_unit: "deg",
            description,
        }
    }

    /// `<name>_<token>` where the token is the report unit without dots (`N.m` → `Nm`);
    /// dimensionless quantities keep the bare name.
    pub fn report_name(&self) -> String {
        report_name(self.name, self.report_unit)
    }

    /// Converts an SI value to the report unit.
    pub fn to_report(&self, si: f64) -> f64 {
        if self.report_unit == "deg" && self.unit == "rad" {
            si.to_degrees()
        } else {
            si
        }
    }
}

/// `<name>_<unit token>` (see [`Quantity::report_name`]).
pub fn report_name(name: &str, unit: &str) -> String {
    let token: String = unit.chars().filter(|c| *c != '.').collect();
    if token.is_empty() || token == "1" {
        name.to_string()
    } else {
        format!("{name}_{token}")
    }
}

/// Every quantity, in report order.
pub const QUANTITIES: &[Quantity] = &[
    Quantity::si("mass", "kg", "total mass m"),
    Quantity::si("weight", "N", "weight m g"),
    Quantity::si("rolling_resistance", "N", "F_f = m g f on level ground (eq. 1)"),
    Quantity::si("internal_resistance", "N", "F_n = 0.03 m g (eq. 4)"),
    Quantity::si("inertial_resistance", "N", "F_j = j m g (eq. 5)"),
    Quantity::si("level_resistance", "N", "F1 = F_f + F_j + F_n, level driving (eq. 6)"),
    Quantity::si("steering_resistance", "N", "F_z = mu m g L / (4 R) at R = B/2 (eq. 3)"),
    Quantity::si("steering_total_resistance", "N", "F2 = F1 + F_z, steering on level ground (eq. 7)"),
    Quantity::si("climbing_resistance", "N", "F3 = F_f + F_j + F_n + F_i at the climb scenario's slope (eq. 8)"),
    Quantity::si("traction_per_track", "N", "F_K1 = P eta_t eta_Lv / v (eq. 9)"),
    Quantity::si("traction", "N", "F_K = 2 F_K1"),
    Quantity::si("adhesion", "N", "F_phi = phi m g on level ground (eq. 10)"),
    Quantity::si("traction_condition", "1", "1 when F1 <= F_K <= F_phi (the travelling condition), else 0"),
    Quantity::angle("uphill_tipover", "uphill rearward tip-over limit atan(L1/h) (eq. 13)"),
    Quantity::angle("downhill_tipover", "downhill forward tip-over limit atan((L-L1)/h) (eq. 16)"),
    Quantity::angle("cross_slope_tipover", "cross-slope tip-over limit atan((B/2-e)/h) (eq. 19)"),
    Quantity::angle("slip_limit", "slip limit atan(phi) (eq. 20)"),
    Quantity::si("max_obstacle", "m", "largest step with the centre of mass reaching the edge, tilt up to the slip limit (eq. 21)"),
    Quantity::angle("max_obstacle_tilt", "tilt at which the largest step is reached"),
    Quantity::si("max_gully", "m", "widest gully bridged, min(L1, L-L1) (sec. 2.4.2)"),
    Quantity::si("straight_force", "N", "Table 1: total resistance F1 with the scenario's inputs"),
    Quantity::si("straight_torque", "N.m", "Table 1: T1 = F1 r / 2 per drive wheel"),
    Quantity::si("straight_power", "W", "Table 1: P1 = T1 omega"),
    Quantity::si("climb_force", "N", "Table 2: total resistance F3 with the scenario's inputs"),
    Quantity::si("climb_torque", "N.m", "Table 2: T3 = F3 r / 2 per drive wheel"),
    Quantity::si("climb_power", "W", "Table 2: P3 = T3 omega"),
    Quantity::si("steer_left_force", "N", "Table 3: inner (left) track force 1/2 m g f - mu m g L/(4B)"),
    Quantity::si("steer_right_force", "N", "Table 3: outer (right) track force 1/2 m g f + mu m g L/(4B)"),
    Quantity::si("steer_left_torque", "N.m", "Table 3: T_l = F_l r"),
    Quantity::si("steer_right_torque", "N.m", "Table 3: T_r = F_r r"),
    Quantity::si("steer_left_power", "W", "Table 3: P_l = T_l omega"),
    Quantity::si("steer_right_power", "W", "Table 3: P_r = T_r omega"),
    Quantity::si("steady_level_torque", "N.m", "steady level driving per drive wheel, no inertial allowance: (F_f + F_n) r / 2"),
    Quantity::si("steady_climb_torque", "N.m", "steady climbing at the climb scenario's slope with the [vehicle] coefficients, no inertial allowance"),
];

/// Inputs of one table scenario after defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scenario {
    /// The resistance case.
    pub resistances: Resistances,
    /// Sprocket speed ω, rad/s.
    pub sprocket_speed: f64,
    /// μ, –.
    pub steering: f64,
    /// R, m.
    pub turn_radius: f64,
}

/// The scenario `s` with every missing input taken from `v`.
pub fn scenario(v: &Vehicle, s: &ScenarioInputs) -> Scenario {
    Scenario {
        resistances: Resistances {
            mass: s.mass.unwrap_or(v.mass),
            g: v.g,
            rolling: s.rolling_resistance.unwrap_or(v.rolling_resistance),
            inertial: s.inertial_resistance.unwrap_or(v.inertial_resistance),
            internal: s.internal_resistance.unwrap_or(v.internal_resistance),
            slope: s.slope_deg.unwrap_or(0.0).to_radians(),
        },
        sprocket_speed: s.sprocket_speed.unwrap_or(v.speed / v.sprocket_radius),
        steering: s.steering_resistance.unwrap_or(v.steering_resistance),
        turn_radius: s.turn_radius.unwrap_or(0.5 * v.track_gauge),
    }
}

/// The level-driving resistances of `v` itself.
pub fn design_resistances(v: &Vehicle, slope: f64) -> Resistances {
    Resistances {
        mass: v.mass,
        g: v.g,
        rolling: v.rolling_resistance,
        inertial: v.inertial_resistance,
        internal: v.internal_resistance,
        slope,
    }
}

/// Every quantity of [`QUANTITIES`] for `file`, in SI units, same order.
pub fn compute(file: &VehicleFile) -> Vec<f64> {
    let v = &file.vehicle;
    let (m, g) = (v.mass, v.g);
    let r = v.sprocket_radius;
    let straight = scenario(v, &file.scenario.straight);
    let climb = scenario(v, &file.scenario.climb);
    let steer = scenario(v, &file.scenario.steer);

    let level = design_resistances(v, 0.0);
    let f1 = level.total();
    let fz = driving::steering(
        m,
        g,
        v.steering_resistance,
        v.support_length,
        0.5 * v.track_gauge,
    );
    let f3 = design_resistances(v, climb.resistances.slope).total();
    let fk1 = driving::traction_per_track(
        v.motor_power,
        v.transmission_efficiency,
        v.track_efficiency,
        v.speed,
    );
    let fk = 2.0 * fk1;
    let f_phi = driving::adhesion(v.adhesion, m, g, 0.0);
    let slip = stability::slip_limit(v.adhesion);
    let (h_max, tilt) = stability::max_step_height(v.cg_to_rear, v.cg_height, slip);

    let t1_force = straight.resistances.total();
    let t1 = driving::sprocket_torque(t1_force, r);
    let t2_force = climb.resistances.total();
    let t2 = driving::sprocket_torque(t2_force, r);
    let sr = steer.resistances;
    let (fl, fr) = driving::steering_track_forces(
        sr.mass,
        sr.g,
        sr.rolling,
        steer.steering,
        v.support_length,
        v.track_gauge,
    );

    let values = vec![
        m,
        m * g,
        driving::rolling(m, g, v.rolling_resistance, 0.0),
        driving::internal(m, g, v.internal_resistance),
        driving::inertial(m, g, v.inertial_resistance),
        f1,
        fz,
        f1 + fz,
        f3,
        fk1,
        fk,
        f_phi,
        if f1 <= fk && fk <= f_phi { 1.0 } else { 0.0 },
        stability::uphill_tipover(v.cg_to_rear, v.cg_height),
        stability::downhill_tipover(v.support_length, v.cg_to_rear, v.cg_height),
        stability::cross_slope_tipover(v.track_gauge, v.cg_eccentricity, v.cg_height),
        slip,
        h_max,
        tilt,
        stability::max_gully_width(v.support_length, v.cg_to_rear),
        t1_force,
        t1,
        t1 * straight.sprocket_speed,
        t2_force,
        t2,
        t2 * climb.sprocket_speed,
        fl,
        fr,
        fl * r,
        fr * r,
        fl * r * steer.sprocket_speed,
        fr * r * steer.sprocket_speed,
        driving::sprocket_torque(level.steady(), r),
        driving::sprocket_torque(design_resistances(v, climb.resistances.slope).steady(), r),
    ];
    debug_assert_eq!(values.len(), QUANTITIES.len());
    values
}

/// One printed row: `(report name, value in the report unit, report unit)`.
pub fn rows(file: &VehicleFile) -> Vec<(String, f64, &'static str)> {
    QUANTITIES
        .iter()
        .zip(compute(file))
        .map(|(q, v)| (q.report_name(), q.to_report(v), q.report_unit))
        .collect()
}
