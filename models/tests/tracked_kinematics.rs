//! Kinematics: the RPY matrix against nalgebra's Euler angles and its own inverse; planar
//! skid steering (straight, circle, turn on the spot) against closed forms.

use nalgebra::Rotation3;
use std::f64::consts::{FRAC_PI_2, PI};
use trrex_models::tracked::kinematics::{
    integrate_pose, rpy_angles, rpy_matrix, skid_steer_rates, turning_radius, Pose,
};

#[test]
fn rpy_is_a_rotation_equal_to_z_y_x_euler_angles() {
    for &(r, p, y) in &[(0.1, -0.3, 2.0), (-1.2, 0.7, -0.4), (0.0, 0.0, PI - 0.01)] {
        let m = rpy_matrix(r, p, y);
        let reference = Rotation3::from_euler_angles(r, p, y).into_inner();
        assert!((m - reference).abs().max() < 1e-15);
        assert!(
            (m.transpose() * m - nalgebra::Matrix3::identity())
                .abs()
                .max()
                < 1e-15
        );
        assert!((m.determinant() - 1.0).abs() < 1e-15);
        let (r2, p2, y2) = rpy_angles(&m);
        assert!((r2 - r).abs() < 1e-12 && (p2 - p).abs() < 1e-12 && (y2 - y).abs() < 1e-12);
    }
    // Pitching nose-up by 25 deg (negative rotation about y with z up, x forward) lifts the
    // nose: the body's x axis gets a positive z component.
    let nose = rpy_matrix(0.0, -25f64.to_radians(), 0.0) * nalgebra::Vector3::x();
    assert!((nose.z - 25f64.to_radians().sin()).abs() < 1e-15);
}

#[test]
fn straight_and_circular_paths() {
    let b = 0.8;
    let start = Pose {
        x: 0.0,
        y: 0.0,
        heading: 0.3,
    };
    // Equal speeds: a straight line along the heading.
    let p = integrate_pose(start, 10.0, 100, b, |_| (1.0, 1.0));
    assert!((p.x - 10.0 * 0.3f64.cos()).abs() < 1e-12 && (p.y - 10.0 * 0.3f64.sin()).abs() < 1e-12);
    assert_eq!(p.heading, 0.3);
    // v_R > v_L: a left (counter-clockwise) circle of radius B/2 (vR+vL)/(vR-vL).
    let (vl, vr) = (0.8, 1.2);
    let radius = turning_radius(vl, vr, b);
    assert!((radius - 2.0).abs() < 1e-12);
    let rate = (vr - vl) / b;
    let t = PI / rate; // half a circle
    let start = Pose {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
    };
    let p = integrate_pose(start, t, 2000, b, |_| (vl, vr));
    assert!((p.heading - PI).abs() < 1e-12);
    assert!(
        p.x.abs() < 1e-9 && (p.y - 2.0 * radius).abs() < 1e-9,
        "{p:?}"
    );
}

#[test]
fn counter_rotating_tracks_turn_on_the_spot() {
    let b = 0.8;
    let v = 2.5 / 3.6; // the paper's 2.5 km/h
    let start = Pose {
        x: 1.0,
        y: -2.0,
        heading: 0.0,
    };
    let rates = skid_steer_rates(&start, -v, v, b);
    assert_eq!((rates.x, rates.y), (0.0, 0.0));
    assert!((rates.z - 2.0 * v / b).abs() < 1e-15, "left turn at 2v/B");
    assert_eq!(turning_radius(-v, v, b), 0.0);
    // A quarter turn in place leaves the centre where it was; swapping the tracks turns right.
    let p = integrate_pose(start, FRAC_PI_2 / (2.0 * v / b), 100, b, |_| (-v, v));
    assert!((p.heading - FRAC_PI_2).abs() < 1e-12 && p.x == 1.0 && p.y == -2.0);
    let q = integrate_pose(start, 1.0, 10, b, |_| (v, -v));
    assert!(q.heading < 0.0);
    // Time-varying speeds: the heading is (1/B) times the integral of vR - vL.
    let q = integrate_pose(start, 2.0, 400, b, |t| (0.0, t));
    assert!((q.heading - 2.0 / b).abs() < 1e-12);
}
