//! Geometry checks: the frame reading, balance, CoM shift of an opening leg, and kinematic
//! derivatives against finite differences of positions.

use trrex_models::cylinder::geometry::{Geometry, Hand, LegMotion};
use trrex_models::params::Rover;

fn geom(name: &str, hand: Hand) -> Geometry {
    Geometry::new(&Rover::builtin(name).unwrap(), hand)
}

#[test]
fn closed_legs_lie_inside_the_rim_and_balance_at_b() {
    for name in ["A", "B", "C", "candidate1", "candidate2", "candidate3"] {
        for hand in [Hand::Right, Hand::Left] {
            let g = geom(name, hand);
            if name == "A" || name == "B" {
                for j in 0..4 {
                    let r = g.leg_com_chassis(j, 0.0).norm();
                    assert!(
                        r < g.rw,
                        "{name} leg {j}: |r_C| = {r} outside Rw = {}",
                        g.rw
                    );
                }
            }
            let com = g.com_chassis(&[0.0; 4]);
            assert!(com.norm() < 1e-15, "{name}: closed CoM offset {com}");
        }
    }
    let r_a = geom("A", Hand::Right).leg_com_chassis(0, 0.0).norm();
    assert!((r_a - 0.378).abs() < 1e-3, "leg A |r_C| = {r_a}");
}

#[test]
fn opening_moves_the_leg_outward_by_the_chord() {
    let g = geom("B", Hand::Right);
    let arm = (0.2419f64).hypot(0.05);
    for j in 0..4 {
        for gamma in [0.1, 0.5, 1.0] {
            let shift = g.leg_com_chassis(j, gamma) - g.leg_com_chassis(j, 0.0);
            let chord = arm * 2.0 * (gamma / 2.0).sin();
            assert!((shift.norm() - chord).abs() < 1e-14);
            // Opening swings the free end beyond the rim: the CoM moves away from B.
            assert!(g.leg_com_chassis(j, gamma).norm() > g.leg_com_chassis(j, 0.0).norm());
        }
    }
}

#[test]
fn mirror_image_reflects_every_leg() {
    let (r, l) = (geom("C", Hand::Right), geom("C", Hand::Left));
    for j in 0..4 {
        for gamma in [0.0, 0.3, 0.9] {
            let (a, b) = (r.leg_com_chassis(j, gamma), l.leg_com_chassis(j, gamma));
            assert!((a.x + b.x).abs() < 1e-15 && (a.y - b.y).abs() < 1e-15);
        }
    }
}

#[test]
fn velocities_and_accelerations_match_finite_differences() {
    let g = geom("C", Hand::Right);
    // A smooth trajectory θ(t), γ_j(t) with analytic rates.
    let th = |t: f64| (0.3 + 1.1 * t + 0.4 * t * t, 1.1 + 0.8 * t, 0.8);
    let ga = |j: usize, t: f64| {
        let w = 1.0 + j as f64;
        (
            0.5 + 0.4 * (w * t).sin(),
            0.4 * w * (w * t).cos(),
            -0.4 * w * w * (w * t).sin(),
        )
    };
    let motion = |t: f64| {
        let mut m = LegMotion::default();
        for j in 0..4 {
            (m.gamma[j], m.gamma_dot[j], m.gamma_ddot[j]) = ga(j, t);
        }
        m
    };
    let t0 = 0.37;
    let h = 1e-4;
    let (theta, omega, alpha) = th(t0);
    for j in 0..4 {
        let s = g.leg_state(j, theta, omega, &motion(t0));
        let pos = |t: f64| g.leg_state(j, th(t).0, th(t).1, &motion(t)).r;
        let vel = |t: f64| g.leg_state(j, th(t).0, th(t).1, &motion(t)).v;
        let v_fd = (pos(t0 + h) - pos(t0 - h)) / (2.0 * h);
        let a_fd = (vel(t0 + h) - vel(t0 - h)) / (2.0 * h);
        assert!((s.v - v_fd).norm() < 1e-7, "leg {j} v {} vs {}", s.v, v_fd);
        assert!((s.accel(alpha) - a_fd).norm() < 1e-6, "leg {j} a");
        let phi = |t: f64| g.leg_state(j, th(t).0, th(t).1, &motion(t)).phi;
        let w_fd = (phi(t0 + h) - phi(t0 - h)) / (2.0 * h);
        assert!((omega + s.omega_rel - w_fd).abs() < 1e-7);
    }
}
