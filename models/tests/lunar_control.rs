//! The control laws of the lunar rovers (thesis §6.2; `trrex_models::lunar::control`): the
//! active architectures level their core on a slope where the passive ones follow the ground
//! (eq. 6.8-6.14), the hybrid's ankles keep its steering axes upright (eq. 6.15), and the
//! traction law's gravity term holds the commanded speed on a climb (eq. 6.5).

use std::sync::Arc;
use trrex_models::integrate::dynamic::Rk4Dyn;
use trrex_models::lunar::description::MotorRole;
use trrex_models::lunar::drive::Drive;
use trrex_models::lunar::{builtin, drm, Rover, STEP};
use trrex_models::multibody::tree::JointKind;
use trrex_models::terrain::PlaneTerrain;

/// `name` standing on a plane of `grade` and `bank` (rad) for `seconds` with the pose laws on.
fn stand(name: &str, grade: f64, bank: f64, seconds: f64) -> Rover {
    let terrain = Arc::new(PlaneTerrain::slope(0.0, grade, bank, drm::regolith()));
    let mut r = Rover::new(builtin(name).unwrap().unwrap(), terrain).unwrap();
    let y0 = r.state_on_ground(0.0, 0.0, bank, -grade, 0.0);
    r.set_drive(&Drive::stop());
    let mut rk = Rk4Dyn::new(STEP, 0.0, y0);
    rk.advance(&mut r.system, seconds).unwrap();
    let y = rk.state().1.to_vec();
    r.system.evaluate(seconds, &y);
    r
}

#[test]
fn active_rovers_level_the_core_where_passive_ones_follow_the_ground() {
    let (grade, bank) = (12f64.to_radians(), 8f64.to_radians());
    for name in ["RB", "2BG", "4WA", "HBD"] {
        let r = stand(name, grade, bank, 4.0);
        let (roll, pitch, _) = r.attitude();
        let (roll, pitch) = (roll.to_degrees(), pitch.to_degrees());
        eprintln!("{name} on a 12° grade, 8° bank: roll {roll:.2}°, pitch {pitch:.2}°");
        let active = name == "4WA" || name == "HBD";
        if active {
            assert!(
                roll.abs() < 1.5 && pitch.abs() < 1.5,
                "{name} does not level: roll {roll}°, pitch {pitch}°"
            );
        } else {
            // A passive suspension averages the ground under it: the core takes the plane's
            // attitude (REP-103: a rise toward +x is a negative pitch, toward +y a positive roll).
            assert!(
                (roll - 8.0).abs() < 2.0 && (pitch + 12.0).abs() < 2.0,
                "{name} should follow the plane: roll {roll}°, pitch {pitch}°"
            );
        }
    }
}

#[test]
fn the_hybrid_ankles_keep_the_steering_axes_upright_in_the_core_frame() {
    let r = stand("HBD", 15f64.to_radians(), 0.0, 4.0);
    let tree = &r.system.tree;
    let (core, _) = tree.body_pose(&r.system.ws, 0);
    for leg in ["fl", "fr", "bl", "br"] {
        let steer = tree.body_index(&format!("steer_{leg}")).unwrap();
        let JointKind::Revolute { axis } = tree.bodies()[steer].joint else {
            panic!("steer_{leg} is not revolute");
        };
        let (rot, _) = tree.body_pose(&r.system.ws, steer);
        let in_core = core.transpose() * rot * axis;
        let tilt = in_core.z.abs().min(1.0).acos().to_degrees();
        eprintln!("HBD {leg}: steering axis {tilt:.2}° from the core's z axis");
        // Observed 1.5° on 15°: the ankle PD (200 N m/rad) leaves a steady-state error under load.
        assert!(tilt < 3.0, "steering axis of {leg} tilted by {tilt}°");
    }
    // The legs did move to level the core (else the ankles had nothing to cancel).
    let moved = r
        .controller()
        .motors
        .iter()
        .filter(|m| m.role == MotorRole::Pose)
        .map(|m| m.angle.abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.05, "largest leg joint angle {moved} rad");
}

#[test]
fn the_traction_laws_gravity_term_holds_speed_on_a_climb() {
    // RB's core follows the slope; 4WA levels its core, so its gravity term must take the
    // slope from the road plane, not from the core's pitch.
    let grade = 20f64.to_radians();
    for name in ["RB", "4WA"] {
        let terrain = Arc::new(PlaneTerrain::slope(0.0, grade, 0.0, drm::regolith()));
        let mut r = Rover::new(builtin(name).unwrap().unwrap(), terrain).unwrap();
        let y0 = r.state_on_ground(0.0, 0.0, 0.0, -grade, 0.0);
        let mut rk = Rk4Dyn::new(STEP, 0.0, y0);
        rk.advance(&mut r.system, 1.0).unwrap();
        r.set_drive(&Drive::straight(0.5));
        rk.advance(&mut r.system, 5.0).unwrap();
        let x1 = rk.state().1[0];
        rk.advance(&mut r.system, 8.0).unwrap();
        let x2 = rk.state().1[0];
        // Speed along the slope from the horizontal travel.
        let speed = (x2 - x1) / grade.cos() / 3.0;
        eprintln!("{name} on a 20° climb commanded 0.5 m/s: {speed:.3} m/s");
        assert!(
            (speed - 0.5).abs() < 0.05,
            "{name}: speed on the climb {speed} m/s"
        );
    }
}
