//! The event-driven leg controller on its own: windows, phasing, dynamic ranges, and the events
//! as the driver locates them.

use std::f64::consts::{FRAC_PI_2, TAU};
use trrex_models::controller::{Action, Controller, ControllerConfig};
use trrex_models::cylinder::{CylinderConfig, Simulation};
use trrex_models::integrate::Direction;

fn cfg(dynamic: bool) -> ControllerConfig {
    ControllerConfig {
        open_angle: -2.0,
        range: 1.25,
        dynamic,
        omega_limit: 4.0 * std::f64::consts::PI,
        direction: 1.0,
    }
}

#[test]
fn legs_take_turns_a_quarter_turn_apart_in_order_4_3_2_1() {
    let mut c = Controller::new(cfg(false), 1.0);
    let open = c.start(0.0, 0.0);
    assert_eq!(
        open,
        [false, false, false, true],
        "leg 4's window contains θ = 0"
    );
    let opens: Vec<f64> = (0..4).map(|j| c.open_angle(j).rem_euclid(TAU)).collect();
    for (j, next) in [(3, 2), (2, 1), (1, 0)] {
        let gap = (opens[next] - opens[j]).rem_euclid(TAU);
        assert!(
            (gap - FRAC_PI_2).abs() < 1e-12,
            "leg {} follows leg {} by {gap}",
            next + 1,
            j + 1
        );
    }
    for j in 0..4 {
        assert!((c.close_angle(j) - c.open_angle(j) - 1.25).abs() < 1e-12);
    }
}

#[test]
fn events_open_and_close_legs_and_move_the_window_on() {
    let mut c = Controller::new(cfg(false), 1.0);
    c.start(0.0, 0.0);
    let close4 = c.close_angle(3);
    let mut g = [0.0; Controller::EVENTS];
    c.event_values(close4, &mut g);
    assert!(g[7].abs() < 1e-15);
    assert_eq!(c.event_direction(7), Direction::Rising);
    assert_eq!(c.on_event(7, close4, 1.0), vec![Action::Close(3)]);
    assert!((c.open_angle(3) - (-2.0 - 3.0 * FRAC_PI_2 + 2.0 * TAU)).abs() < 1e-12);
    // leg 3 opens a quarter turn after leg 4 did
    let open3 = c.open_angle(2);
    assert_eq!(c.event_direction(4), Direction::Rising);
    assert_eq!(c.on_event(4, open3, 1.0), vec![Action::Open(2)]);
    // rolling back through its open angle closes it again
    assert_eq!(c.event_direction(4), Direction::Falling);
    assert_eq!(c.on_event(4, open3, -0.2), vec![Action::Close(2)]);
    c.stop();
    assert_eq!(c.commands(), [false; 4]);
}

#[test]
fn dynamic_ranges_shrink_linearly_and_vanish_at_the_limiting_speed() {
    let omega_l = 4.0 * std::f64::consts::PI;
    for frac in [0.0, 0.25, 0.5, 0.9] {
        let mut c = Controller::new(cfg(true), 1.0);
        c.start(0.0, frac * omega_l);
        let expect = 1.25 * (1.0 - frac);
        assert!((c.close_angle(0) - c.open_angle(0) - expect).abs() < 1e-12);
    }
    // at Ω_L a leg does not open at all
    let mut c = Controller::new(cfg(true), 1.0);
    c.start(0.0, omega_l);
    assert_eq!(c.commands(), [false; 4]);
    let open3 = c.open_angle(2);
    assert!(c.on_event(4, open3, omega_l).is_empty());
    assert!(c.open_angle(2) > open3 + 6.0, "window skipped");
}

#[test]
fn other_legs_ranges_follow_the_speed_at_each_event_and_close_if_overtaken() {
    let mut c = Controller::new(cfg(true), 1.0);
    c.start(0.0, 0.0);
    assert!(c.commands()[3]);
    // leg 3 opening at high speed: leg 4 (still open) gets a short range already passed
    let open3 = c.open_angle(2);
    let fast = 0.9 * 4.0 * std::f64::consts::PI;
    let actions = c.on_event(4, open3, fast);
    assert!(actions.contains(&Action::Open(2)) && actions.contains(&Action::Close(3)));
}

#[test]
fn mirrored_direction_uses_mirrored_angles() {
    let mut right = Controller::new(cfg(false), 1.0);
    let mut left_cfg = cfg(false);
    left_cfg.direction = -1.0;
    let mut left = Controller::new(left_cfg, -1.0);
    assert_eq!(right.start(0.3, 0.0), left.start(-0.3, 0.0));
    for j in 0..4 {
        assert!((right.open_angle(j) + left.open_angle(j)).abs() < 1e-12);
    }
}

#[test]
fn the_driver_switches_legs_exactly_at_their_angles() {
    let mut sim = Simulation::new(CylinderConfig::prototype("B", "surface2").unwrap()).unwrap();
    sim.set_actuate(true);
    // follow leg 3: it must start opening exactly when θ reaches its open angle
    let theta_o3 = sim.controller().open_angle(2);
    let mut t = 0.0;
    let mut last_closed = None;
    while t < 10.0 {
        t += 1e-3;
        sim.advance_to(t).unwrap();
        let o = sim.outputs();
        if o.gamma[2] < 1e-12 {
            last_closed = Some(o.theta);
        } else {
            break;
        }
    }
    let th = last_closed.unwrap();
    assert!(
        th <= theta_o3 + 1e-9 && theta_o3 - th < 2e-3,
        "θ {th} vs θ_O3 {theta_o3}"
    );
}
