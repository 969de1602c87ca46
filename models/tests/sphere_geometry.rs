//! The reconstructed leg layout of the spherical TRREx: closed legs on the shell inside the
//! radius, a balanced rover, mirror-image pairs, the hinge on the band edge.

use trrex_models::sphere::geometry::{
    mirror_y, mirror_z, Geometry, CHASSIS_PAIRS, LEGS, PAIRS, V3,
};
use trrex_models::sphere::params::{SphereRover, DESIGNS};

fn reflect_y(v: &V3) -> V3 {
    V3::new(v.x, -v.y, v.z)
}
fn reflect_z(v: &V3) -> V3 {
    V3::new(v.x, v.y, -v.z)
}

#[test]
fn closed_legs_lie_inside_the_shell_and_the_rover_is_balanced() {
    let mut range = (f64::INFINITY, 0.0f64);
    for d in DESIGNS {
        let g = Geometry::new(&SphereRover::design(d).unwrap());
        for j in 0..LEGS {
            let r = g.leg_com(j, 0.0).norm();
            assert!(
                r < g.radius,
                "{d} leg {}: CoM {r} m outside R = {}",
                j + 1,
                g.radius
            );
            range = (range.0.min(r), range.1.max(r));
            // the hinge sits 12.5 mm inside the shell on the band edge
            let h = g.legs[j].hinge.norm();
            assert!((g.radius - h - 0.0125).abs() < 2e-4, "{d}: hinge at {h}");
            // the closed outline lies on the shell
            for p in g.outline(j, 0.0) {
                assert!((p.norm() - g.radius).abs() < 1e-12);
            }
        }
        let com = g.com(&[0.0; LEGS]);
        assert!(com.norm() < 1e-15, "{d}: closed-leg CoM {com:?}");
    }
    assert!(range.0 > 0.33 && range.1 < 0.60, "{range:?}");
    let b2 = Geometry::new(&SphereRover::table_4_1());
    assert!((b2.leg_com(0, 0.0).norm() - 0.463).abs() < 1e-3);
}

#[test]
fn pairs_are_mirror_images_in_the_rolling_planes() {
    let g = Geometry::new(&SphereRover::table_4_1());
    for gamma in [0.0, 0.7, 2.0] {
        for (a, b) in PAIRS {
            assert_eq!(mirror_y(a), b);
            let (pa, pb) = (g.leg_com(a, gamma), g.leg_com(b, gamma));
            assert!((reflect_y(&pa) - pb).norm() < 1e-14, "{a} {b}");
        }
        for (a, b) in CHASSIS_PAIRS {
            assert_eq!(mirror_z(a), b);
            let (pa, pb) = (g.leg_com(a, gamma), g.leg_com(b, gamma));
            assert!((reflect_z(&pa) - pb).norm() < 1e-14, "{a} {b}");
        }
    }
    // the dissertation's pairs: (1,5) front upper, (2,8) back upper, (3,7) back lower, (4,6)
    let c = |j: usize| g.leg_com(j, 0.0);
    assert!(c(0).x > 0.0 && c(0).z > 0.0 && c(0).y > 0.0);
    assert!(c(1).x < 0.0 && c(1).z > 0.0 && c(1).y > 0.0);
    assert!(c(2).x < 0.0 && c(2).z < 0.0 && c(2).y > 0.0);
    assert!(c(3).x > 0.0 && c(3).z < 0.0 && c(3).y > 0.0);
}

#[test]
fn opening_turns_the_leg_outward_about_its_hinge() {
    let g = Geometry::new(&SphereRover::table_4_1());
    let l = SphereRover::table_4_1().legs;
    let arm = l.lx.hypot(l.ly);
    for j in 0..LEGS {
        let leg = &g.legs[j];
        // frame orthonormal and right-handed, z_C the hinge axis, y_C outward
        let f = leg.frame;
        assert!((f.transpose() * f - nalgebra::Matrix3::identity()).norm() < 1e-14);
        assert!((f.determinant() - 1.0).abs() < 1e-14);
        assert!((f.column(2) - leg.axis).norm() < 1e-15);
        assert!(leg.axis.z.abs() < 1e-15, "hinge axis in the chassis plane");
        assert!(
            f.column(1).dot(&leg.hinge) > 0.0,
            "y_C points out of the sphere"
        );
        for gamma in [0.3, 1.0, 2.0] {
            // the CoM moves along a chord of the circle about the hinge
            let d = (g.leg_com(j, gamma) - g.leg_com(j, 0.0)).norm();
            assert!((d - 2.0 * arm * (0.5 * gamma).sin()).abs() < 1e-14);
        }
        // the tip leaves the shell when the leg opens
        assert!(g.outline(j, 0.5)[0].norm() > g.radius + 0.05);
    }
}
