//! Physical invariants of the no-slip model through the whole driver: energy conservation,
//! constant coast-down deceleration, mirror symmetry, event location independent of the
//! communication step, bit-exact snapshots, slip detection.

use trrex_models::cylinder::geometry::Hand;
use trrex_models::cylinder::{ControllerMode, CylinderConfig, Formulation, Simulation};

fn inputs_config(leg: &str, surface: &str) -> CylinderConfig {
    let mut c = CylinderConfig::prototype(leg, surface).unwrap();
    c.controller_mode = ControllerMode::Inputs;
    c
}

#[test]
fn energy_is_conserved_with_legs_held_open_and_no_losses() {
    for leg in ["A", "C"] {
        let mut c = inputs_config(leg, "surface1");
        c.surface.crr = 0.0;
        c.omega0 = 2.5;
        let mut sim = Simulation::new(c).unwrap();
        sim.set_leg_command(0, 0.8).unwrap();
        sim.set_leg_command(2, 0.3).unwrap();
        sim.advance_to(1.0).unwrap(); // legs settled
        let e0 = sim.outputs().energy;
        let mut worst: f64 = 0.0;
        for k in 1..=100 {
            sim.advance_to(1.0 + 0.1 * k as f64).unwrap();
            worst = worst.max((sim.outputs().energy - e0).abs());
        }
        let ke = 0.5 * 30.0 * (2.5f64 * 0.39).powi(2); // scale of the kinetic energy
        eprintln!("leg {leg}: energy drift {worst:.1e} J of {e0:.0} J over 10 s");
        assert!(worst < 1e-7 * ke, "leg {leg}: energy drift {worst} J");
        // the open legs make the motion non-uniform: this is not a trivial constant-speed roll
        assert!(sim.outputs().omega != 2.5);
    }
}

#[test]
fn energy_changes_with_a_slope_only_by_the_work_of_gravity_kept_in_potential() {
    let mut c = inputs_config("B", "surface1");
    c.surface.crr = 0.0;
    c.surface.beta = 0.1;
    c.omega0 = 3.0;
    let mut sim = Simulation::new(c).unwrap();
    let e0 = sim.outputs().energy;
    sim.advance_to(2.0).unwrap();
    let o = sim.outputs();
    assert!((o.energy - e0).abs() < 1e-7 * e0.abs().max(1.0));
    // it climbs (+x is uphill) and slows down
    assert!(o.x > 0.0 && o.omega < 3.0);
}

#[test]
fn coast_down_deceleration_is_constant() {
    for (leg, surface) in [("A", "surface1"), ("C", "surface2")] {
        let mut c = inputs_config(leg, surface);
        let w0 = 3.0;
        c.omega0 = w0;
        let mut sim = Simulation::new(c.clone()).unwrap();
        sim.advance_to(0.5).unwrap();
        let alpha = (w0 - sim.outputs().omega) / 0.5;
        for t in [1.0, 2.0, 4.0] {
            sim.advance_to(t).unwrap();
            let w = sim.outputs().omega;
            if w > 0.05 {
                assert!(
                    (w - (w0 - alpha * t)).abs() < 1e-6,
                    "{leg}: omega {w} at {t}"
                );
            }
        }
        // a = Rw·α is Crr·g reduced by the rotational inertia: m Rw² / I_P of Crr·g
        let a = alpha * c.rover.rw;
        let ratio = a / (c.surface.crr * c.surface.g);
        assert!(ratio > 0.5 && ratio < 1.0, "{leg}: a/(Crr g) = {ratio}");
        // energy only decreases
        let e = sim.outputs().energy;
        sim.advance_to(5.0).unwrap();
        assert!(sim.outputs().energy <= e + 1e-9);
    }
}

#[test]
fn coasting_comes_to_rest_without_creeping_backward() {
    let mut c = inputs_config("A", "surface2");
    c.omega0 = 1.0;
    let mut sim = Simulation::new(c).unwrap();
    sim.advance_to(20.0).unwrap();
    let o = sim.outputs();
    assert!(o.omega.abs() < 1e-3, "still rolling at {}", o.omega);
    let x = o.x;
    sim.advance_to(30.0).unwrap();
    assert!((sim.outputs().x - x).abs() < 1e-3);
}

#[test]
fn mirror_image_rolling_the_other_way_mirrors_the_motion() {
    let right = CylinderConfig::prototype("B", "surface2").unwrap();
    let mut left = right.clone();
    left.hand = Hand::Left;
    left.controller.direction = -1.0;
    let (mut a, mut b) = (
        Simulation::new(right).unwrap(),
        Simulation::new(left).unwrap(),
    );
    a.set_actuate(true);
    b.set_actuate(true);
    for k in 1..=120 {
        let t = 0.1 * k as f64;
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        let (oa, ob) = (a.outputs(), b.outputs());
        assert!(
            (oa.theta + ob.theta).abs() < 1e-6,
            "t {t}: {} vs {}",
            oa.theta,
            ob.theta
        );
        assert!((oa.x + ob.x).abs() < 1e-6 && (oa.f_fr + ob.f_fr).abs() < 1e-3);
        assert!((oa.f_n - ob.f_n).abs() < 1e-3);
        for j in 0..4 {
            assert!((oa.gamma[j] - ob.gamma[j]).abs() < 1e-6);
        }
    }
    assert!(
        a.outputs().theta > 6.0,
        "it rolled: θ = {}",
        a.outputs().theta
    );
}

#[test]
fn events_do_not_depend_on_the_communication_step() {
    let cfg = CylinderConfig::prototype("A", "surface1").unwrap();
    let (mut coarse, mut fine) = (
        Simulation::new(cfg.clone()).unwrap(),
        Simulation::new(cfg).unwrap(),
    );
    coarse.set_actuate(true);
    fine.set_actuate(true);
    coarse.advance_to(12.0).unwrap();
    for k in 1..=1200 {
        fine.advance_to(0.01 * k as f64).unwrap();
    }
    let (c, f) = (coarse.outputs(), fine.outputs());
    assert!(
        (c.theta - f.theta).abs() < 1e-5,
        "{} vs {}",
        c.theta,
        f.theta
    );
    assert!(coarse.counters().events == fine.counters().events);
    assert!(coarse.counters().events > 20);
}

#[test]
fn snapshots_continue_bit_identically() {
    let mut sim = Simulation::new(CylinderConfig::prototype("C", "surface2").unwrap()).unwrap();
    sim.set_actuate(true);
    sim.advance_to(3.3).unwrap();
    let copy = sim.clone();
    let bytes = postcard::to_allocvec(&sim).unwrap();
    let mut restored: Simulation = postcard::from_bytes(&bytes).unwrap();
    let mut copy = copy;
    for s in [&mut sim, &mut copy, &mut restored] {
        s.advance_to(7.0).unwrap();
    }
    let o = sim.outputs();
    assert_eq!(o.theta.to_bits(), copy.outputs().theta.to_bits());
    assert_eq!(o.theta.to_bits(), restored.outputs().theta.to_bits());
    assert_eq!(o, restored.outputs());
    assert_eq!(sim.counters(), restored.counters());
}

#[test]
fn slip_is_flagged_on_a_slippery_floor() {
    let mut c = CylinderConfig::prototype("C", "surface2").unwrap();
    c.surface.mu_s = 0.02;
    let mut sim = Simulation::new(c).unwrap();
    sim.set_actuate(true);
    sim.advance_to(5.0).unwrap();
    let o = sim.outputs();
    assert!(o.slipping && o.slip_time.is_some(), "{o:?}");
    // the same run on the real carpet does not slip
    let mut sim = Simulation::new(CylinderConfig::prototype("C", "surface2").unwrap()).unwrap();
    sim.set_actuate(true);
    sim.advance_to(5.0).unwrap();
    assert!(sim.outputs().slip_time.is_none());
}

#[test]
fn relaxed_formulation_runs_through_the_same_driver() {
    let mut c = CylinderConfig::prototype("B", "surface2").unwrap();
    let mut n = Simulation::new(c.clone()).unwrap();
    c.formulation = Formulation::Relaxed;
    let mut r = Simulation::new(c).unwrap();
    n.set_actuate(true);
    r.set_actuate(true);
    n.advance_to(2.0).unwrap();
    r.advance_to(2.0).unwrap();
    let (on, or) = (n.outputs(), r.outputs());
    assert!(
        (on.theta - or.theta).abs() < 1e-2,
        "{} vs {}",
        on.theta,
        or.theta
    );
    assert!((on.f_n - or.f_n).abs() < 0.05 * on.f_n);
}

#[test]
fn energy_lost_equals_the_work_of_rolling_resistance() {
    // Legs held open (so F_N varies along the roll): dE/dt = F_R·v_B = −Crr·tanh(θ̇/θ̇_t)·F_N·Rw·θ̇.
    let mut c = inputs_config("C", "surface2");
    c.omega0 = 3.0;
    let rw = c.rover.rw;
    let crr = c.surface.crr;
    let mut sim = Simulation::new(c).unwrap();
    sim.set_leg_command(1, 0.6).unwrap();
    sim.advance_to(1.0).unwrap();
    let power =
        |o: &trrex_models::cylinder::Outputs| -crr * (o.omega / 1e-3).tanh() * o.f_n * rw * o.omega;
    let o0 = sim.outputs();
    let (e0, mut p_prev, mut work) = (o0.energy, power(&o0), 0.0);
    let dt = 1e-3;
    for k in 1..=3000 {
        sim.advance_to(1.0 + k as f64 * dt).unwrap();
        let p = power(&sim.outputs());
        work += 0.5 * (p + p_prev) * dt;
        p_prev = p;
    }
    let de = sim.outputs().energy - e0;
    assert!(de < -1.0, "energy must drop: {de}");
    assert!(
        (de - work).abs() < 1e-5 * work.abs(),
        "ΔE {de} J vs work {work} J"
    );
}
