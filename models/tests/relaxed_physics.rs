//! Physics invariants of the constraint-relaxation model: static rest, momentum and energy
//! conservation, the sign of the slope response, and settings validation.

mod relaxed_common;

use relaxed_common::*;
use trrex_models::cylinder::geometry::{LegMotion, Vec2};
use trrex_models::cylinder::noslip::NoSlip;
use trrex_models::cylinder::relaxed::{Environment, Relaxed, RelaxedError, RelaxedSettings};
use trrex_models::cylinder::sim::{RoverModel, Stepper};
use trrex_models::integrate::FixedStep;

#[test]
fn settles_at_rest_on_its_weight_with_the_resolution_as_sink() {
    let m = relaxed("B", "surface2", RelaxedSettings::default());
    let legs = LegMotion::default();
    let mut y0 = m.initial_state(0.0, 0.0, 0.0, &legs);
    // Start just touching (no sink) so the contact has to settle by itself.
    let sink = m.settings.contact_resolution;
    for b in 0..5 {
        y0[3 * b + 1] -= sink;
    }
    assert!(m.ground(&y0).f_n.abs() < 1e-6);
    let mut st = m.stepper(0.0, y0);
    let mut sys = Driven {
        model: &m,
        legs: |_| legs,
    };
    advance(&mut st, &mut sys, 1.0);
    let y = state(&st);
    let weight = m.geom.total_mass() * m.surface.g;
    let g = m.ground(&y);
    println!(
        "rest: F_N/W - 1 = {:.2e}, sink = {:.4e} m, hinge gap = {:.2e} m",
        g.f_n / weight - 1.0,
        g.penetration,
        m.max_hinge_separation(&y)
    );
    assert!(
        (g.f_n / weight - 1.0).abs() < 1e-6,
        "F_N = {} N, W = {weight} N",
        g.f_n
    );
    assert!(
        (g.penetration / sink - 1.0).abs() < 1e-3,
        "sink {} m",
        g.penetration
    );
    assert!(
        y.rows(15, 15).amax() < 1e-6,
        "still moving: {}",
        y.rows(15, 15).amax()
    );
    assert!(g.f_fr.abs() < 1e-6 && y[2].abs() < 1e-9);
    // The hinges carry the legs' weight within their resolution.
    assert!(m.max_hinge_separation(&y) < m.settings.hinge_resolution);
}

/// A state in free flight: spinning, drifting, legs displaced from their commands.
fn tumbling(m: &Relaxed, legs: &LegMotion) -> trrex_models::cylinder::relaxed::State {
    let mut y = m.initial_state(0.3, 1.5, 0.0, legs);
    for b in 0..5 {
        y[15 + 3 * b] += 0.3;
        y[15 + 3 * b + 1] -= 0.2;
    }
    y[3] += 2e-5; // leg 1 off its hinge
    y[5] += 1e-3; // leg 1 turned off its command
    y[15 + 8] += 0.5; // leg 2 spinning relative to the chassis
    y
}

#[test]
fn free_flight_conserves_linear_and_angular_momentum() {
    let m = relaxed("B", "surface2", RelaxedSettings::default());
    let sched = Schedule {
        t_start: 0.1,
        period: 0.4,
        dur: 0.3,
        open: 1.0,
        t_stop: 10.0,
    };
    let y0 = tumbling(&m, &sched.at(0.0));
    let (p0, h0) = m.momentum(&y0);
    let mut st = Stepper::Fixed(FixedStep::new(m.step(), 0.0, y0));
    let mut sys = RelaxedIn {
        model: &m,
        legs: |t| sched.at(t),
        env: Environment::FREE,
    };
    advance(&mut st, &mut sys, 2.0);
    let y = state(&st);
    let (p, h) = m.momentum(&y);
    let (dp, dh) = ((p - p0).norm() / p0.norm(), (h - h0).abs() / h0.abs());
    println!("free flight: |dp|/|p| = {dp:.2e}, |dh|/|h| = {dh:.2e}");
    assert!(dp < 1e-12, "linear momentum drift {dp}");
    assert!(dh < 1e-7, "angular momentum drift {dh}");
    // The legs did move (internal actuation happened): leg angles follow the schedule.
    let gam = m.leg_motion(&y).0;
    let cmd = sched.at(2.0).gamma;
    for j in 0..4 {
        assert!(
            (gam[j] - cmd[j]).abs() < 2e-3,
            "leg {j}: {} vs {}",
            gam[j],
            cmd[j]
        );
    }
}

#[test]
fn free_flight_with_undamped_hinges_conserves_energy() {
    // Spinning and drifting with legs held open: the hinges carry the centripetal loads.
    // (A hinge set ringing at its own frequency would lose that energy to RK4's numerical
    // damping at five steps per period, by design: the stiff modes are not the physics.)
    let settings = RelaxedSettings {
        hinge_zeta: 0.0,
        ..RelaxedSettings::default()
    };
    let m = relaxed("B", "surface2", settings);
    let legs = LegMotion::fixed([0.8, 0.0, 0.4, 0.0]);
    let mut y0 = m.initial_state(0.3, 3.0, 0.0, &legs);
    for b in 0..5 {
        y0[15 + 3 * b] += 0.3;
        y0[15 + 3 * b + 1] -= 0.2;
    }
    let mut st = Stepper::Fixed(FixedStep::new(m.step(), 0.0, y0));
    let mut sys = RelaxedIn {
        model: &m,
        legs: |_| legs,
        env: Environment::FREE,
    };
    // Gravity is off: the energy is kinetic + elastic.
    let energy = |y: &trrex_models::cylinder::relaxed::State| {
        m.kinetic_energy(y) + m.elastic_energy(y, &legs)
    };
    // The bodies start on the constraints, not on the springs' centripetal stretch: that
    // start-up ringing (≈ 1e-3 J) is lost to RK4's damping of the stiff modes within 0.1 s.
    let e0 = energy(&y0);
    advance(&mut st, &mut sys, 0.1);
    let e1 = energy(&state(&st));
    let mut worst = 0.0f64;
    for k in 2..=20 {
        advance(&mut st, &mut sys, 0.1 * k as f64);
        let y = state(&st);
        worst = worst.max((energy(&y) - e1).abs());
    }
    let y = state(&st);
    println!(
        "free flight: energy {e0:.3} J, start-up loss {:.2e} J, drift after {worst:.2e} J, \
         elastic now {:.2e} J",
        e0 - e1,
        m.elastic_energy(&y, &legs)
    );
    assert!(m.elastic_energy(&y, &legs) > 0.0 && y[17].abs() > 2.0);
    assert!((e0 - e1).abs() < 1e-4 * e0, "start-up loss {} J", e0 - e1);
    assert!(worst < 1e-6 * e0, "energy drift {worst} J");
}

#[test]
fn rocking_on_the_ground_without_losses_keeps_its_energy() {
    // e = 1 (no contact damping), no rolling resistance, small friction creep (v_eps 1 mm/s).
    let settings = RelaxedSettings {
        restitution: 1.0,
        friction_velocity: 1e-3,
        ..RelaxedSettings::default()
    };
    let (g, mut s) = rover("B", "surface2");
    s.crr = 0.0;
    let m = Relaxed::new(g, s, settings).unwrap();
    let legs = LegMotion::fixed([1.2, 0.0, 0.0, 0.0]);
    let y0 = m.initial_state(0.0, 0.0, 0.0, &legs);
    let e0 = m.energy(&y0, &legs);
    let mut st = m.stepper(0.0, y0);
    let mut sys = Driven {
        model: &m,
        legs: |_| legs,
    };
    let (mut worst, mut ke_max, mut th_min, mut th_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 1..=40 {
        advance(&mut st, &mut sys, 0.1 * k as f64);
        let y = state(&st);
        worst = worst.max((m.energy(&y, &legs) - e0).abs());
        ke_max = ke_max.max(m.kinetic_energy(&y));
        (th_min, th_max) = (th_min.min(y[2]), th_max.max(y[2]));
    }
    println!(
        "rocking: theta in [{th_min:.3}, {th_max:.3}] rad, KE max {ke_max:.3} J, \
         energy drift {worst:.2e} J"
    );
    assert!(th_max - th_min > 0.5, "it must rock");
    assert!(
        worst < 2e-3 * ke_max,
        "energy drift {worst} J vs swing {ke_max} J"
    );
}

#[test]
fn on_an_uphill_slope_it_rolls_back_as_the_no_slip_model_says() {
    let (g, mut s) = rover("B", "surface2");
    s.beta = 5f64.to_radians();
    s.crr = 0.0;
    let m = Relaxed::new(g, s, RelaxedSettings::default()).unwrap();
    let ns = NoSlip::new(g, s);
    let legs = LegMotion::default();
    let y0 = m.initial_state(0.0, 0.0, 0.0, &legs);
    let mut st = m.stepper(0.0, y0);
    let mut sys = Driven {
        model: &m,
        legs: |_| legs,
    };
    advance(&mut st, &mut sys, 1.0);
    let y = state(&st);
    let d = ns.dynamics(0.0, 0.0, &legs);
    // Uniform angular acceleration from rest: θ(1 s) = θ̈/2 (θ̈ < 0: back down the slope).
    assert!(d.theta_ddot < 0.0);
    println!(
        "slope: theta(1 s) relaxed {:.6} vs no-slip {:.6}",
        y[2],
        0.5 * d.theta_ddot
    );
    assert!((y[2] - 0.5 * d.theta_ddot).abs() < 1e-3 * (0.5 * d.theta_ddot).abs());
    assert!(y[0] < 0.0 && y[15] < 0.0, "B must move toward −x");
    let gr = m.ground(&y);
    // Friction holds the rover up the slope (+x) and matches the no-slip reaction.
    assert!(gr.f_fr > 0.0);
    assert!(
        (gr.f_fr / d.f_fr - 1.0).abs() < 1e-2,
        "{} vs {}",
        gr.f_fr,
        d.f_fr
    );
    assert!(
        (gr.f_n / d.f_n - 1.0).abs() < 1e-4,
        "{} vs {}",
        gr.f_n,
        d.f_n
    );
}

#[test]
fn bad_settings_are_rejected_by_name() {
    let (g, s) = rover("B", "surface2");
    let bad = RelaxedSettings {
        restitution: 0.0,
        ..RelaxedSettings::default()
    };
    let err = Relaxed::new(g, s, bad).unwrap_err();
    assert!(
        matches!(
            err,
            RelaxedError::Setting {
                field: "restitution",
                ..
            }
        ),
        "{err}"
    );
    let mut g_bad = g;
    g_bad.izc = f64::NAN;
    let err = Relaxed::new(g_bad, s, RelaxedSettings::default()).unwrap_err();
    assert!(err.to_string().contains("rover.IzC"), "{err}");
    let bad = RelaxedSettings {
        contact_resolution: f64::NAN,
        ..RelaxedSettings::default()
    };
    assert!(Relaxed::new(g, s, bad)
        .unwrap_err()
        .to_string()
        .contains("contact_resolution"));
}

#[test]
fn step_comes_from_the_stiffest_mode() {
    let m = relaxed("B", "surface2", RelaxedSettings::default());
    let md = m.modes;
    println!(
        "{md:?}, k_c {:.3e} N/m, hinge {:?}",
        m.contact.normal.stiffness, m.hinge
    );
    let w_max = md.contact.max(md.hinge_linear).max(md.hinge_torsion);
    // The linearised spectrum contains at least the modes estimated one by one.
    assert!(md.spectral_radius >= 0.9 * w_max, "{md:?}");
    // Every mode is inside RK4's stability region (|hλ| < 2.78 on both axes) with margin.
    assert!(m.step() * md.spectral_radius <= 2.5 + 1e-12);
    assert!(m.step() * md.friction_rate <= 2.5 + 1e-12);
    // An initial state sits on the constraints: no hinge gap, commanded leg angles.
    let legs = LegMotion::fixed([0.5, 0.0, 0.0, 0.2]);
    let y = m.initial_state(0.7, 1.0, 0.3, &legs);
    assert!(m.max_hinge_separation(&y) < 1e-12);
    let gam = m.leg_motion(&y).0;
    assert!((gam[0] - 0.5).abs() < 1e-12 && (gam[3] - 0.2).abs() < 1e-12);
    let g = m.ground(&y);
    assert!(g.slip_velocity.abs() < 1e-12);
    let _ = Vec2::zeros();
}

#[test]
fn the_mirror_image_rover_rolls_the_other_way() {
    // Legs built the other way round (σ = +1, hinges mirrored in the chassis y axis) under the
    // same leg commands: the motion is the mirror image, θ → −θ, x → −x. A wrong sign of the
    // hinge torque or of a hinge arm breaks it.
    use trrex_models::cylinder::geometry::{Geometry, Hand};
    use trrex_models::params::Rover;
    let (g, s) = rover("B", "surface2");
    let ns = NoSlip::new(g, s);
    let moves = record_moves(
        &ns,
        (-100f64).to_radians(),
        80f64.to_radians(),
        1.2,
        0.4,
        3.0,
        3.0,
    );
    let left = Geometry::new(&Rover::builtin("B").unwrap(), Hand::Left);
    let run = |geom| {
        let m = Relaxed::new(geom, s, RelaxedSettings::default()).unwrap();
        let legs = |t| moves.at(t);
        let mut st = m.stepper(0.0, m.initial_state(0.0, 0.0, 0.0, &legs(0.0)));
        let mut sys = Driven { model: &m, legs };
        advance(&mut st, &mut sys, 3.0);
        let y = state(&st);
        (y[2], y[0], m.leg_motion(&y).0)
    };
    let (th_r, x_r, gam_r) = run(g);
    let (th_l, x_l, gam_l) = run(left);
    println!("mirror: theta {th_r:.6} / {th_l:.6}, x {x_r:.6} / {x_l:.6}");
    assert!(th_r.abs() > 0.5);
    assert!((th_r + th_l).abs() < 1e-6 * th_r.abs(), "{th_r} vs {th_l}");
    assert!((x_r + x_l).abs() < 1e-6 * x_r.abs(), "{x_r} vs {x_l}");
    for j in 0..4 {
        assert!((gam_r[j] - gam_l[j]).abs() < 1e-6, "leg {j}");
    }
}
