//! The constraint-relaxation model against the no-slip Newton–Euler model on the same inputs
//! (dissertation §3.2.4: both formulations agree).

mod relaxed_common;

use relaxed_common::*;
use trrex_models::cylinder::geometry::LegMotion;
use trrex_models::cylinder::noslip::NoSlip;
use trrex_models::cylinder::relaxed::RelaxedSettings;
use trrex_models::cylinder::sim::{RoverModel, Stepper};
use trrex_models::integrate::FixedStep;

/// Runs both models under `legs` from `(θ0, ω0)` to `t_end`, comparing every `dt`; returns the
/// largest |Δθ| (rad), |Δω| (rad/s) and |ΔF_N| (N), and the final θ.
fn compare(
    design: &str,
    surface: &str,
    settings: RelaxedSettings,
    omega0: f64,
    t_end: f64,
    legs: &dyn Fn(f64) -> LegMotion,
) -> (f64, f64, f64, f64) {
    let (g, s) = rover(design, surface);
    let ns = NoSlip::new(g, s);
    let rx = relaxed(design, surface, settings);
    let mut st_ns = ns.stepper(0.0, ns.initial_state(0.0, omega0, 0.0, &legs(0.0)));
    let mut st_rx = rx.stepper(0.0, rx.initial_state(0.0, omega0, 0.0, &legs(0.0)));
    let mut sys_ns = Driven { model: &ns, legs };
    let mut sys_rx = Driven { model: &rx, legs };
    let (mut d_th, mut d_om, mut d_fn, mut th) = (0.0f64, 0.0f64, 0.0f64, 0.0);
    let n = (t_end / 0.05).round() as usize;
    for k in 1..=n {
        let t = t_end * k as f64 / n as f64;
        advance(&mut st_ns, &mut sys_ns, t);
        advance(&mut st_rx, &mut sys_rx, t);
        let (y_ns, y_rx) = (state(&st_ns), state(&st_rx));
        let (th_ns, om_ns, _) = ns.theta_omega_x(&y_ns);
        let (th_rx, om_rx, _) = rx.theta_omega_x(&y_rx);
        let fn_ns = ns.ground_forces(t, &y_ns, &legs(t)).0;
        let fn_rx = rx.ground_forces(t, &y_rx, &legs(t)).0;
        d_th = d_th.max((th_ns - th_rx).abs());
        d_om = d_om.max((om_ns - om_rx).abs());
        d_fn = d_fn.max((fn_ns - fn_rx).abs());
        th = th_ns;
    }
    (d_th, d_om, d_fn, th)
}

#[test]
fn actuated_run_agrees_with_the_no_slip_model() {
    // Leg design B on Surface 2 (carpet); a leg schedule recorded on the no-slip model with the
    // paper's open/close-angle rule, then replayed open-loop to both models: 8 s of actuation,
    // then coasting to 10 s.
    let (g, s) = rover("B", "surface2");
    let ns = NoSlip::new(g, s);
    // Leg 1 opens at θ = −100° and closes 80° later (legs phased 90°), 1.2 rad in 0.4 s.
    let moves = record_moves(
        &ns,
        (-100f64).to_radians(),
        80f64.to_radians(),
        1.2,
        0.4,
        8.0,
        10.0,
    );
    let settings = RelaxedSettings::default();
    let legs = |t| moves.at(t);
    let (d_th, d_om, d_fn, th) = compare("B", "surface2", settings, 0.0, 10.0, &legs);
    println!(
        "actuated B/surface2 10 s ({} leg moves): theta end {th:.4} rad, max |dtheta| {d_th:.2e} rad, \
         max |domega| {d_om:.2e} rad/s, max |dF_N| {d_fn:.3} N",
        moves.list.len()
    );
    assert!(th.abs() > 1.0, "the run must actually roll (θ = {th})");
    // The README states "within 3e-4 rad" (2.6e-4 observed). The relaxed contact is compliant
    // (δ_c = 10 µm under the weight) and its friction creeps (tanh), so the speeds differ by a
    // few mrad/s and the normal force carries the penalty contact's ringing at each leg
    // actuation: bounded by 5 % of the weight.
    assert!(d_th < 3e-4, "chassis angle differs by {d_th} rad");
    assert!(d_om < 2.5e-3, "chassis rate differs by {d_om} rad/s");
    let (g, s) = rover("B", "surface2");
    let weight = g.total_mass() * s.g;
    assert!(
        d_fn < 0.05 * weight,
        "normal force differs by {d_fn} N of {weight} N"
    );
}

#[test]
fn coasting_with_closed_legs_agrees() {
    let legs = |_| LegMotion::default();
    let (d_th, d_om, _, th) = compare("A", "surface1", RelaxedSettings::default(), 3.0, 3.0, &legs);
    println!(
        "coast A/surface1 3 s: theta end {th:.4}, max |dtheta| {d_th:.2e}, |domega| {d_om:.2e}"
    );
    assert!(th > 5.0);
    assert!(d_th < 1e-4 && d_om < 5e-5, "dθ {d_th}, dω {d_om}");
}

#[test]
fn both_models_count_energy_from_the_same_reference() {
    // At rest on the ground with a leg open the energies differ only by the sink of the contact
    // (W δ ≈ 3 mJ lower) and the elastic energy stored in it (W δ/2).
    let (g, s) = rover("B", "surface2");
    let ns = NoSlip::new(g, s);
    let rx = relaxed("B", "surface2", RelaxedSettings::default());
    let legs = LegMotion::fixed([0.9, 0.0, 0.0, 0.0]);
    let e_ns = ns.energy(&ns.initial_state(0.4, 1.0, 0.0, &legs), &legs);
    let e_rx = rx.energy(&rx.initial_state(0.4, 1.0, 0.0, &legs), &legs);
    let w_delta = g.total_mass() * s.g * rx.settings.contact_resolution;
    println!("energy: no-slip {e_ns:.6} J, relaxed {e_rx:.6} J, W·δ = {w_delta:.2e} J");
    assert!((e_rx - e_ns).abs() < 2.0 * w_delta, "{e_rx} vs {e_ns}");
}

#[test]
fn the_chosen_step_is_converged() {
    // Same actuated run with the model's step and half of it: the difference must be far below
    // the agreement with the no-slip model (the step is not what limits the accuracy).
    let (g, s) = rover("B", "surface2");
    let ns = NoSlip::new(g, s);
    let moves = record_moves(
        &ns,
        (-100f64).to_radians(),
        80f64.to_radians(),
        1.2,
        0.4,
        5.0,
        5.0,
    );
    let rx = relaxed("B", "surface2", RelaxedSettings::default());
    let legs = |t| moves.at(t);
    let y0 = rx.initial_state(0.0, 0.0, 0.0, &legs(0.0));
    let run = |h: f64| {
        let mut st = Stepper::Fixed(FixedStep::new(h, 0.0, y0));
        let mut sys = Driven { model: &rx, legs };
        advance(&mut st, &mut sys, 5.0);
        state(&st)
    };
    let (full, half) = (run(rx.step()), run(0.5 * rx.step()));
    let d_th = (full[2] - half[2]).abs();
    let d_x = (full[0] - half[0]).abs();
    println!(
        "step {:.3e} s vs half: |dtheta| {d_th:.2e} rad, |dx| {d_x:.2e} m at theta {:.3} rad",
        rx.step(),
        full[2]
    );
    assert!(full[2].abs() > 1.0);
    assert!(d_th < 1e-5 && d_x < 1e-5, "dθ {d_th}, dx {d_x}");
}
