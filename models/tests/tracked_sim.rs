//! The 3-D tracked vehicle (`tracked::sim`): static loads, holding on a slope, steady straight
//! driving against the driving theory (the Janosi slip), and mirror symmetry of skid steering.

use trrex_models::tracked::driving;
use trrex_models::tracked::report::design_resistances;
use trrex_models::tracked::sim::{Config, Simulation, TerrainKind, TerrainSpec};
use trrex_models::tracked::VehicleFile;

fn config(vehicle: VehicleFile, kind: TerrainKind, slope_deg: f64) -> Config {
    Config {
        terrain: TerrainSpec {
            kind,
            slope: slope_deg.to_radians(),
            bank: 0.0,
            feature_x: 3.0,
            feature_height: 0.3,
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
    }
}

/// Runs with sprocket speeds `w(t)` (left, right) at 10 ms steps for `span` s more.
fn run(sim: &mut Simulation, span: f64, w: impl Fn(f64) -> (f64, f64)) {
    let t0 = sim.time();
    let n = (span / 0.01).round() as usize;
    for k in 0..n {
        let (l, r) = w(t0 + k as f64 * 0.01);
        sim.set_inputs([l, r]);
        sim.advance_to(t0 + (k + 1) as f64 * 0.01).unwrap();
    }
}

#[test]
fn at_rest_the_tracks_carry_the_weight_split_by_the_eccentricity() {
    let f = VehicleFile::support_equipment();
    let (w, b, e) = (
        f.vehicle.weight(),
        f.vehicle.track_gauge,
        f.vehicle.cg_eccentricity,
    );
    let mut sim = Simulation::new(&config(f, TerrainKind::Plane, 0.0)).unwrap();
    run(&mut sim, 1.0, |_| (0.0, 0.0));
    let o = sim.outputs();
    let (l, r) = (o.tracks[0].normal_force, o.tracks[1].normal_force);
    assert!(((l + r) / w - 1.0).abs() < 1e-3, "{l} + {r} vs {w}");
    let want = (0.5 * b + e) / (0.5 * b - e);
    assert!(
        (r / l / want - 1.0).abs() < 0.01,
        "right/left {} vs {want}",
        r / l
    );
    // Sunk by the static deflection (2 mm), level, at rest.
    assert!(
        (o.position[2] - (0.205 - 0.002)).abs() < 5e-4,
        "z {}",
        o.position[2]
    );
    assert!(o.rpy[0].abs() < 0.005 && o.rpy[1].abs() < 0.005);
    assert!(o.velocity.iter().all(|v| v.abs() < 1e-4));
}

#[test]
fn held_sprockets_hold_the_vehicle_on_a_25_degree_slope() {
    let f = VehicleFile::support_equipment();
    let mut sim = Simulation::new(&config(f, TerrainKind::Plane, 25.0)).unwrap();
    run(&mut sim, 1.0, |_| (0.0, 0.0));
    let x1 = sim.outputs().position[0];
    run(&mut sim, 3.0, |_| (0.0, 0.0));
    let o = sim.outputs();
    // The shear displacement holds the weight component: no creep once settled.
    assert!(
        (o.position[0] - x1).abs() < 1e-3,
        "crept {} m",
        o.position[0] - x1
    );
    assert!(
        (o.rpy[1] + 25f64.to_radians()).abs() < 0.01,
        "pitch {}",
        o.rpy[1]
    );
    // The sprockets hold m g sin(25°) through the tracks: T = m g sin(a) r / 2 each on average.
    let want = 0.5 * 1300.0 * 9.8 * 25f64.to_radians().sin() * 0.099;
    let mean = 0.5 * (o.tracks[0].torque + o.tracks[1].torque);
    assert!(
        (mean / want - 1.0).abs() < 0.05,
        "holding torque {mean} vs {want}"
    );
}

#[test]
fn steady_straight_driving_matches_the_driving_theory() {
    let f = VehicleFile::support_equipment();
    let v = f.vehicle.clone();
    let mut sim = Simulation::new(&config(f, TerrainKind::Plane, 0.0)).unwrap();
    run(&mut sim, 8.0, |t| {
        let w = (10.1 * t / 3.0).min(10.1);
        (w, w)
    });
    let o = sim.outputs();
    let mean = 0.5 * (o.tracks[0].torque + o.tracks[1].torque);
    let want = driving::sprocket_torque(design_resistances(&v, 0.0).steady(), v.sprocket_radius);
    assert!((mean / want - 1.0).abs() < 0.03, "torque {mean} vs {want}");
    // Janosi: traction f = 0.15 needs only a small slip with K = 10 mm over L = 1 m.
    let slip = 1.0 - o.forward_speed / (10.1 * v.sprocket_radius);
    assert!(slip > 0.0 && slip < 0.01, "slip {slip}");
    // Equal speeds drive straight, the load split notwithstanding.
    assert!(
        o.rpy[2].abs() < 0.01 && o.position[1].abs() < 0.02,
        "{:?}",
        o.rpy
    );
    // Traction equals the rolling resistance it overcomes.
    let traction = o.tracks[0].traction + o.tracks[1].traction;
    assert!((traction / (v.rolling_resistance * v.weight()) - 1.0).abs() < 0.03);
}

#[test]
fn skid_steering_is_mirror_symmetric_for_a_centred_mass() {
    let mut f = VehicleFile::support_equipment();
    f.vehicle.cg_eccentricity = 0.0;
    let turn = |l: f64, r: f64| {
        let mut sim = Simulation::new(&config(f.clone(), TerrainKind::Plane, 0.0)).unwrap();
        run(&mut sim, 3.0, |t| {
            let u = (t / 0.5).min(1.0);
            (l * u, r * u)
        });
        sim.outputs()
    };
    let left = turn(4.0, 8.0);
    let right = turn(8.0, 4.0);
    assert!(
        left.omega[2] > 0.1,
        "faster right track turns left: {}",
        left.omega[2]
    );
    assert!((left.omega[2] + right.omega[2]).abs() < 1e-6 * left.omega[2].abs().max(1.0));
    assert!((left.position[1] + right.position[1]).abs() < 1e-6);
    assert!(
        (left.tracks[1].torque - right.tracks[0].torque).abs() < 1e-6 * left.tracks[1].torque.abs()
    );
    // Slower than the no-slip kinematics (paper eq. 24) but the same sign and order.
    let kinematic = (8.0 - 4.0) * 0.099 / 0.8;
    assert!(left.omega[2] < kinematic && left.omega[2] > 0.3 * kinematic);
}
