//! Kinematics (paper §3): the RPY attitude and planar skid-steer kinematics.
//!
//! Frames: the ground frame O has x forward (initial heading), y to the left, z up; the body
//! frame O1 sits at the vehicle's centre of symmetry with the same axes in the vehicle. The
//! attitude is roll θ about x, pitch ω about y, yaw β about z, applied in that order:
//! R = Rot(z, β) Rot(y, ω) Rot(x, θ) (paper eq. 22), so a body vector v_b is v = R v_b in the
//! ground frame. (The paper's prose swaps which axis is "vertical"; the product is the one it
//! prints.)
//!
//! Planar skid steering (eq. 24): with track speeds v_L, v_R (m/s, positive forward) and gauge
//! B (m), the centre moves at v_c = (v_R + v_L)/2 along the heading β and turns at
//! β̇ = (v_R − v_L)/B. With y to the left, a faster right track turns the vehicle to the left
//! (β increases, counter-clockwise seen from above); the paper's "to the right" reads its
//! figure's y axis the other way. v_R = −v_L turns on the spot. Assumptions as the paper's:
//! no lateral sliding, no track slip.

use nalgebra::{Matrix3, Vector3};

/// R = Rot(z, yaw) Rot(y, pitch) Rot(x, roll), angles in rad.
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// (roll, pitch, yaw) in rad of a rotation matrix, pitch in [−π/2, π/2] (the inverse of
/// [`rpy_matrix`] away from pitch = ±90°).
pub fn rpy_angles(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    (roll, pitch, yaw)
}

/// A planar pose: centre position (m) and heading β (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Heading β, rad.
    pub heading: f64,
}

/// (ẋ, ẏ, β̇) of eq. 24 for track speeds `v_left`, `v_right` (m/s) and gauge (m).
pub fn skid_steer_rates(pose: &Pose, v_left: f64, v_right: f64, gauge: f64) -> Vector3<f64> {
    let vc = 0.5 * (v_right + v_left);
    Vector3::new(
        vc * pose.heading.cos(),
        vc * pose.heading.sin(),
        (v_right - v_left) / gauge,
    )
}

/// Turning radius of the centre, m: v_c / β̇ (infinite when driving straight, 0 on the
/// spot), positive for a left turn.
pub fn turning_radius(v_left: f64, v_right: f64, gauge: f64) -> f64 {
    0.5 * gauge * (v_right + v_left) / (v_right - v_left)
}

/// Integrates eq. 25 from `pose` over `duration` s with track speeds given as functions of
/// time (m/s), by classical RK4 with `steps` steps.
pub fn integrate_pose(
    pose: Pose,
    duration: f64,
    steps: usize,
    gauge: f64,
    speeds: impl Fn(f64) -> (f64, f64),
) -> Pose {
    let f = |t: f64, p: &Pose| {
        let (l, r) = speeds(t);
        skid_steer_rates(p, l, r, gauge)
    };
    let add = |p: &Pose, d: &Vector3<f64>, s: f64| Pose {
        x: p.x + s * d.x,
        y: p.y + s * d.y,
        heading: p.heading + s * d.z,
    };
    let h = duration / steps as f64;
    let mut p = pose;
    for i in 0..steps {
        let t = i as f64 * h;
        let k1 = f(t, &p);
        let k2 = f(t + h / 2.0, &add(&p, &k1, h / 2.0));
        let k3 = f(t + h / 2.0, &add(&p, &k2, h / 2.0));
        let k4 = f(t + h, &add(&p, &k3, h));
        let d = (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0;
        p = add(&p, &d, h);
    }
    p
}
