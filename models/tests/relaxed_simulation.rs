//! The relaxed formulation inside the simulation driver on the prototype's validation case 1
//! (leg A, Surface 1, piston actuators, built-in controller with static ranges, actuation
//! 5 s → 25 s, then coasting to 30 s): closed loop, it must tell the same story as the no-slip
//! formulation.

use trrex_models::cylinder::{CylinderConfig, Formulation, Outputs, Simulation};

/// Runs case `leg`/`surface` with `formulation` to `t_end`, sampling every 0.1 s; returns θ(t).
fn run(leg: &str, surface: &str, formulation: Formulation, t_end: f64) -> (Vec<f64>, Outputs) {
    let mut cfg = CylinderConfig::prototype(leg, surface).unwrap();
    cfg.formulation = formulation;
    // A controller setting that rolls case 1 continuously (fixed here so the comparison does not
    // depend on the prototype setting being tuned elsewhere).
    cfg.controller.open_angle = -2.0;
    cfg.controller.range = 1.2;
    cfg.actuator.opening_angle = 1.0;
    let mut sim = Simulation::new(cfg).unwrap();
    let mut theta = vec![];
    for k in 0..=(t_end * 10.0).round() as usize {
        let t = k as f64 * 0.1;
        sim.advance_to(t).unwrap();
        if k == 50 {
            sim.set_actuate(true);
        }
        if k == 250 {
            sim.set_actuate(false);
        }
        theta.push(sim.outputs().theta);
    }
    (theta, sim.outputs())
}

#[test]
fn case_1_through_the_driver_matches_the_no_slip_formulation() {
    let (th_ns, out_ns) = run("A", "surface1", Formulation::NoSlip, 30.0);
    let (th_rx, out_rx) = run("A", "surface1", Formulation::Relaxed, 30.0);
    let worst = th_ns
        .iter()
        .zip(&th_rx)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let worst_10 = th_ns[..=100]
        .iter()
        .zip(&th_rx[..=100])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "case 1, 30 s: theta end no-slip {:.4} rad, relaxed {:.4} rad; max |dtheta| {worst:.2e} rad \
         (first 10 s {worst_10:.2e}); F_N end {:.2} vs {:.2} N",
        out_ns.theta, out_rx.theta, out_ns.f_n, out_rx.f_n
    );
    // It rolls (several revolutions) in both, and the relaxed angle tracks the no-slip one.
    assert!(out_ns.theta > 10.0, "no-slip θ = {}", out_ns.theta);
    assert!(worst_10 < 1e-3, "first 10 s: {worst_10} rad");
    // Over 30 s (≈ 5 revolutions) the friction creep adds up to a few mrad: 1e-4 relative.
    assert!(worst < 2e-4 * out_ns.theta, "30 s: {worst} rad");
    assert_eq!(out_ns.interference, out_rx.interference);
    assert_eq!(out_ns.stalled, out_rx.stalled);
}
