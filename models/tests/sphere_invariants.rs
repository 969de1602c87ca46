//! Invariants of the sphere model: unit quaternion, energy without losses (rolling and
//! frictionless slip), no-slip contact velocity, planar symmetry of both gaits, bit-exact
//! snapshots.

use trrex_models::sphere::dynamics::{QUAT, VEL};
use trrex_models::sphere::gait::GaitKind;
use trrex_models::sphere::params::Environment;
use trrex_models::sphere::{Simulation, SphereConfig};

fn lossless(mu_s: f64, mu_k: f64, beta: f64) -> SphereConfig {
    let mut cfg = SphereConfig::case_study("case1", GaitKind::External).unwrap();
    cfg.env = Environment {
        g: 3.711,
        crr: 0.0,
        mu_s,
        mu_k,
        beta,
    };
    // legs held open at different angles: an unbalanced, tumbling rover
    cfg.legs0 = [0.5, 0.0, 0.3, 0.0, 0.0, 0.8, 0.0, 0.0];
    cfg.omega0 = [0.6, -0.4, 1.1];
    cfg.integrator.rtol = 1e-10;
    cfg.integrator.atol = 1e-11;
    cfg
}

fn energy_drift(cfg: SphereConfig, t_end: f64) -> (f64, f64, Simulation) {
    let mut sim = Simulation::new(cfg).unwrap();
    let e0 = sim.outputs().energy;
    let mut worst: f64 = 0.0;
    for k in 1..=(t_end * 20.0) as usize {
        sim.advance_to(k as f64 * 0.05).unwrap();
        worst = worst.max((sim.outputs().energy - e0).abs());
    }
    (worst, e0, sim)
}

#[test]
fn energy_is_conserved_rolling_without_losses() {
    let (worst, e0, sim) = energy_drift(lossless(5.0, 4.0, 0.15), 10.0);
    let o = sim.outputs();
    assert!(
        !o.slipping && o.slip_time.is_none(),
        "must roll without slip"
    );
    assert!(o.distance > 1.0, "it moved {} m", o.distance);
    eprintln!("rolling: max |ΔE| = {worst:e} J of {e0} J");
    assert!(worst < 1e-6 * e0, "{worst:e} of {e0}");
}

#[test]
fn energy_is_conserved_sliding_without_friction() {
    let mut cfg = lossless(1e-9, 0.0, 0.15);
    cfg.slide0 = [0.3, -0.2];
    let (worst, e0, sim) = energy_drift(cfg, 5.0);
    let o = sim.outputs();
    assert!(o.slipping, "must slide");
    assert!(o.contact_speed > 0.1);
    eprintln!("sliding: max |ΔE| = {worst:e} J of {e0} J");
    assert!(worst < 1e-6 * e0, "{worst:e} of {e0}");
}

#[test]
fn quaternion_stays_unit_and_contact_stays_at_rest_without_slip() {
    let mut sim =
        Simulation::new(SphereConfig::case_study("case2", GaitKind::OnChassis).unwrap()).unwrap();
    sim.set_actuate(true);
    let (mut worst_q, mut worst_vp, mut rolled, mut slipped) = (0.0f64, 0.0f64, 0, 0);
    for k in 1..=15_000 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        let q = sim.state().fixed_rows::<4>(QUAT).norm();
        worst_q = worst_q.max((q - 1.0).abs());
        let o = sim.outputs();
        if o.slipping {
            slipped += 1;
        } else {
            rolled += 1;
            worst_vp = worst_vp.max(o.contact_speed);
        }
    }
    eprintln!("|q| − 1 ≤ {worst_q:e}; no-slip |v_P| ≤ {worst_vp:e}; {rolled} rolling, {slipped} slipping points");
    assert!(worst_q < 1e-12, "{worst_q:e}");
    assert!(worst_vp < 1e-6, "{worst_vp:e}");
    assert!(rolled > 7_500 && slipped > 0, "{rolled} {slipped}");
}

/// Both gaits move their legs symmetrically about a plane; without a lateral disturbance the
/// sphere never leaves it.
#[test]
fn symmetric_gaits_stay_in_their_plane() {
    for (env, gait, n_lat) in [
        ("case1", GaitKind::EndOverEnd, 1),
        ("case2", GaitKind::OnChassis, 1),
    ] {
        let mut sim = Simulation::new(SphereConfig::case_study(env, gait).unwrap()).unwrap();
        sim.set_actuate(true);
        let mut worst: f64 = 0.0;
        for k in 1..=200 {
            sim.advance_to(k as f64 * 0.1).unwrap();
            let o = sim.outputs();
            worst = worst
                .max(o.position[n_lat].abs())
                .max(o.velocity[n_lat].abs());
        }
        let o = sim.outputs();
        eprintln!(
            "{gait:?}: {} m travelled, lateral ≤ {worst:e}",
            o.position[0]
        );
        assert!(
            o.position[0] > 3.0,
            "{gait:?} did not roll: {}",
            o.position[0]
        );
        assert!(worst < 1e-9, "{gait:?}: lateral drift {worst:e}");
    }
}

#[test]
fn a_clone_continues_bit_for_bit() {
    let mut a =
        Simulation::new(SphereConfig::case_study("case1", GaitKind::EndOverEnd).unwrap()).unwrap();
    a.set_actuate(true);
    a.advance_to(3.3).unwrap();
    let mut b = a.clone();
    let bytes = postcard::to_stdvec(&a).unwrap();
    let mut c: Simulation = postcard::from_bytes(&bytes).unwrap();
    for s in [&mut a, &mut b, &mut c] {
        s.advance_to(6.0).unwrap();
    }
    let (ya, yb, yc) = (a.state(), b.state(), c.state());
    for i in 0..ya.len() {
        assert_eq!(ya[i].to_bits(), yb[i].to_bits(), "clone state {i}");
        assert_eq!(ya[i].to_bits(), yc[i].to_bits(), "deserialized state {i}");
    }
    assert_eq!(a.outputs(), c.outputs());
    let _ = VEL;
}
