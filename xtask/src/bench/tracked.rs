//! Benchmarks of the tracked vehicle (`trrex_models::tracked::sim`): each scenario of
//! `scripts/tracked/` run natively with the scripts' sprocket commands over its simulated span,
//! at 10 ms communication steps as `trrex` drives the FMU. Each case reports its real-time
//! factor (simulated ÷ wall time) and has the target of 50× (wall time ≤ span / 50).
//!
//! Baseline: the 14-DOF drivetrain's torque-step response (1 s, Dopri5 at tight tolerances),
//! a fixed linear workload measured in the same run.

use super::{Case, Extra, Group, Registry};
use std::time::{Duration, Instant};
use trrex_models::tracked::sim::{Config, Simulation, TerrainKind, TerrainSpec};
use trrex_models::tracked::{response, VehicleFile};

/// Communication step, s.
const STEP: f64 = 0.01;
/// Real-time factor every scenario must reach.
const TARGET_RTF: f64 = 50.0;

struct Scenario {
    name: &'static str,
    span: f64,
    kind: TerrainKind,
    slope_deg: f64,
    bank_deg: f64,
    height: f64,
    /// Sprocket speeds (left, right) at full command, rad/s.
    omega: (f64, f64),
    /// Time to reach them, s.
    ramp: f64,
}

const SCENARIOS: &[Scenario] = &[
    Scenario {
        name: "straight 3.6 km/h, 15 s",
        span: 15.0,
        kind: TerrainKind::Plane,
        slope_deg: 0.0,
        bank_deg: 0.0,
        height: 0.3,
        omega: (10.1, 10.1),
        ramp: 5.1,
    },
    Scenario {
        name: "climb 25 deg, 16 s",
        span: 16.0,
        kind: TerrainKind::Ramp,
        slope_deg: 25.0,
        bank_deg: 0.0,
        height: 0.3,
        omega: (7.0, 7.0),
        ramp: 1.0,
    },
    Scenario {
        name: "descend 25 deg, 16 s",
        span: 16.0,
        kind: TerrainKind::Ramp,
        slope_deg: -25.0,
        bank_deg: 0.0,
        height: 0.3,
        omega: (7.0, 7.0),
        ramp: 1.0,
    },
    Scenario {
        name: "cross slope 25 deg, 10 s",
        span: 10.0,
        kind: TerrainKind::Plane,
        slope_deg: 0.0,
        bank_deg: 25.0,
        height: 0.3,
        omega: (7.0, 7.0),
        ramp: 1.0,
    },
    Scenario {
        name: "turn in place, 6 s",
        span: 6.0,
        kind: TerrainKind::Plane,
        slope_deg: 0.0,
        bank_deg: 0.0,
        height: 0.3,
        omega: (-7.0, 7.0),
        ramp: 0.5,
    },
    Scenario {
        name: "300 mm step, 15 s",
        span: 15.0,
        kind: TerrainKind::Step,
        slope_deg: 0.0,
        bank_deg: 0.0,
        height: 0.3,
        omega: (7.0, 7.0),
        ramp: 1.0,
    },
    Scenario {
        name: "300 mm gully, 15 s",
        span: 15.0,
        kind: TerrainKind::Gully,
        slope_deg: 0.0,
        bank_deg: 0.0,
        height: 0.5,
        omega: (6.45, 6.45),
        ramp: 1.0,
    },
];

/// Adds the tracked-vehicle benchmarks.
pub fn register(reg: &mut Registry) {
    let mut group = Group::new(
        "tracked vehicle scenarios (10 ms communication steps)",
        Case::new("baseline: 14-DOF drivetrain step response, 1 s", drivetrain),
    );
    for s in SCENARIOS {
        let target = Duration::from_secs_f64(s.span / TARGET_RTF);
        group = group.case(Case::new(s.name, move || run(s)).target(target));
    }
    reg.add(group);
}

fn drivetrain() -> anyhow::Result<Extra> {
    let f = VehicleFile::support_equipment();
    let p = f
        .drivetrain
        .expect("support_equipment.toml has a [drivetrain]");
    let r = response::torque_step(&p, 9.8, 0.4, 300.0, 1.0, 0.01)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(Extra::new().with("samples", r.samples.len() as f64))
}

fn run(s: &Scenario) -> anyhow::Result<Extra> {
    let vehicle = VehicleFile::support_equipment();
    let cfg = Config {
        terrain: TerrainSpec {
            kind: s.kind,
            slope: s.slope_deg.to_radians(),
            bank: s.bank_deg.to_radians(),
            feature_x: if s.kind == TerrainKind::Ramp {
                3.0
            } else {
                2.0
            },
            feature_height: s.height,
            feature_width: 0.3,
            feature_length: 6.0,
            adhesion: vehicle.vehicle.adhesion,
            rolling_resistance: vehicle.vehicle.rolling_resistance,
        },
        vehicle,
        speed_control: true,
        start: (0.0, 0.0, 0.0),
        solver_step: 0.002,
        sprocket_inertia: 0.7,
    };
    let start = Instant::now();
    let mut sim = Simulation::new(&cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
    let n = (s.span / STEP).round() as usize;
    for k in 0..n {
        let t = k as f64 * STEP;
        let u = (t / s.ramp).min(1.0);
        sim.set_inputs([s.omega.0 * u, s.omega.1 * u]);
        sim.advance_to((k + 1) as f64 * STEP)?;
    }
    let o = sim.outputs();
    anyhow::ensure!(!o.tipped, "{}: tipped over", s.name);
    let wall = start.elapsed().as_secs_f64();
    Ok(Extra::new()
        .with("real_time_factor", s.span / wall)
        .with("rhs_evaluations", sim.rhs_evaluations() as f64))
}
