//! Leg actuation profiles: cubic and piston linkage.

use trrex_models::actuator::{ActuatorConfig, LegActuator, Linkage, Profile};

fn piston(opening: f64) -> ActuatorConfig {
    ActuatorConfig {
        profile: Profile::Piston(Linkage::prototype()),
        opening_angle: opening,
    }
}

fn cubic(t: f64, opening: f64) -> ActuatorConfig {
    ActuatorConfig {
        profile: Profile::Cubic { duration: t },
        opening_angle: opening,
    }
}

/// Checks γ̇ and γ̈ against central differences of γ and γ̇ on a grid.
fn check_derivatives(a: &LegActuator, t0: f64, t1: f64) {
    let h = 1e-6;
    let n = 400;
    for k in 1..n {
        let t = t0 + (t1 - t0) * k as f64 / n as f64;
        // skip points next to a phase switch (γ̈ jumps there)
        if a.next_breakpoint(t - 2.0 * h)
            .is_some_and(|b| b < t + 2.0 * h)
        {
            continue;
        }
        let (_, gd, gdd) = a.motion(t);
        let gd_fd = (a.motion(t + h).0 - a.motion(t - h).0) / (2.0 * h);
        let gdd_fd = (a.motion(t + h).1 - a.motion(t - h).1) / (2.0 * h);
        assert!(
            (gd - gd_fd).abs() < 1e-6 * (1.0 + gd.abs()),
            "γ̇ at {t}: {gd} vs {gd_fd}"
        );
        assert!(
            (gdd - gdd_fd).abs() < 1e-4 * (1.0 + gdd.abs()),
            "γ̈ at {t}: {gdd} vs {gdd_fd}"
        );
    }
}

#[test]
fn cubic_is_rest_to_rest_in_the_actuation_time() {
    let mut a = LegActuator::new(cubic(0.4, 1.2), 0.0, 0.0);
    a.set_command(1.0, 1.0);
    let (g0, gd0, gdd0) = a.motion(1.0);
    assert!(g0 == 0.0 && gd0 == 0.0 && (gdd0 - 6.0 * 1.2 / 0.16).abs() < 1e-12);
    let (g, gd, _) = a.motion(1.2);
    assert!((g - 0.6).abs() < 1e-14 && (gd - 1.5 * 1.2 / 0.4).abs() < 1e-12);
    assert_eq!(a.motion(1.41), (1.2, 0.0, 0.0));
    assert!(a.settled(1.4) && !a.settled(1.3));
    check_derivatives(&a, 1.0, 1.5);
}

#[test]
fn cubic_restarted_mid_motion_keeps_angle_and_rate() {
    let mut a = LegActuator::new(cubic(0.4, 1.0), 0.0, 0.0);
    a.set_command(0.0, 1.0);
    let before = a.motion(0.25);
    a.set_command(0.25, 0.0);
    let after = a.motion(0.25);
    assert!((before.0 - after.0).abs() < 1e-15 && (before.1 - after.1).abs() < 1e-12);
    assert_eq!(a.motion(0.65), (0.0, 0.0, 0.0));
    check_derivatives(&a, 0.25, 0.7);
}

#[test]
fn linkage_inverts_its_own_length() {
    let l = Linkage::prototype();
    for k in 0..=30 {
        let gamma = 1.4 * k as f64 / 30.0;
        let (g, _, _) = l.leg_motion(l.length(gamma), 0.0, 0.0);
        assert!((g - gamma).abs() < 1e-12);
    }
    // opening lengthens the piston
    assert!(l.length(1.0) > l.length(0.5) && l.length(0.5) > l.length(0.0));
}

#[test]
fn piston_reaches_the_target_within_its_speed_limit() {
    let cfg = piston(1.4);
    let l = Linkage::prototype();
    let mut a = LegActuator::new(cfg, 0.0, 0.0);
    a.set_command(0.0, 1.0);
    // piston speed never exceeds v_max: check through the linkage, ṗ = ab sinψ ψ̇ / p
    let mut t_done = None;
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        let (g, gd, _) = a.motion(t);
        let psi = l.psi_closed + g;
        let p = l.length(g);
        let pd = l.a * l.b * psi.sin() * gd / p;
        assert!(
            pd.abs() <= l.v_max * (1.0 + 1e-9),
            "piston speed {pd} at {t}"
        );
        if t_done.is_none() && a.settled(t) {
            t_done = Some(t);
        }
    }
    let stroke = l.length(1.4) - l.length(0.0);
    let t_min = stroke / l.v_max + l.v_max / l.accel; // trapezoid duration
    let t_done = t_done.unwrap();
    assert!(
        (t_done - t_min).abs() < 2e-3,
        "move took {t_done} s, expected {t_min} s"
    );
    let (g, gd, gdd) = a.motion(t_done + 0.01);
    assert!((g - 1.4).abs() < 1e-9 && gd == 0.0 && gdd == 0.0);
    check_derivatives(&a, 0.0, t_done);
}

#[test]
fn piston_reversed_mid_motion_brakes_continuously() {
    let l = Linkage::prototype();
    let mut a = LegActuator::new(piston(1.4), 0.0, 0.0);
    a.set_command(0.0, 1.0);
    let t_rev = 0.15; // cruising outward
    let before = a.motion(t_rev);
    a.set_command(t_rev, 0.0);
    let after = a.motion(t_rev);
    assert!((before.0 - after.0).abs() < 1e-12 && (before.1 - after.1).abs() < 1e-9);
    // it keeps opening while it brakes, then comes back closed and stops
    assert!(a.motion(t_rev + 0.02).0 > before.0);
    let mut t = t_rev;
    while !a.settled(t) {
        t += 1e-3;
        assert!(t < 2.0);
    }
    assert!(a.motion(t).0.abs() < 1e-9);
    // not faster than a stop plus a rest-to-rest return at the speed limit
    assert!(t - t_rev > l.v_max / l.accel);
    check_derivatives(&a, t_rev, t);
}

#[test]
fn bad_actuator_settings_are_rejected() {
    assert!(piston(2.6).validate().is_err()); // passes the linkage dead point
    assert!(cubic(0.0, 1.0)
        .validate()
        .unwrap_err()
        .to_string()
        .contains("duration"));
    assert!(cubic(0.5, f64::NAN)
        .validate()
        .unwrap_err()
        .to_string()
        .contains("opening_angle"));
}
