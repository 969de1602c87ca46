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

#[test]
fn all_prototype_cases_run_stably_and_track_the_no_slip_formulation() {
    use trrex_models::cylinder::ControllerMode::{DynamicRanges, StaticRanges};
    // The five validation cases with the prototype controller as configured: every run must be
    // stable (no integration failure) and end near the no-slip chassis angle, with the same
    // ground-interference and stall verdicts.
    let cases = [
        ("A", "surface1", StaticRanges, 25.0),
        ("A", "surface2", StaticRanges, 25.0),
        ("B", "surface2", StaticRanges, 25.0),
        ("B", "surface1", StaticRanges, 25.0),
        ("B", "surface1", DynamicRanges, 25.0),
        ("C", "surface2", StaticRanges, 15.0),
    ];
    for (leg, surface, mode, off) in cases {
        let end = |formulation| {
            let mut cfg = CylinderConfig::prototype(leg, surface).unwrap();
            cfg.formulation = formulation;
            cfg.controller_mode = mode;
            let mut sim = Simulation::new(cfg).unwrap();
            sim.advance_to(5.0).unwrap();
            sim.set_actuate(true);
            sim.advance_to(off).unwrap();
            sim.set_actuate(false);
            sim.advance_to(off + 2.0).unwrap();
            sim.outputs()
        };
        let (ns, rx) = (end(Formulation::NoSlip), end(Formulation::Relaxed));
        println!(
            "{leg}/{surface} {mode:?}: theta {:.4} vs {:.4} rad, interference {} vs {}",
            ns.theta, rx.theta, ns.interference, rx.interference
        );
        assert!(rx.theta.is_finite() && rx.f_n > 0.0);
        let tol = 1e-3 + 2e-4 * ns.theta.abs();
        assert!(
            (ns.theta - rx.theta).abs() < tol,
            "{leg}/{surface}: {} vs {}",
            ns.theta,
            rx.theta
        );
        assert_eq!(ns.interference, rx.interference, "{leg}/{surface} {mode:?}");
        assert_eq!(ns.stalled, rx.stalled, "{leg}/{surface} {mode:?} stall");
    }
}
