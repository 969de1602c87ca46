//! Driving theory (paper §2.1-2.2, §5): driving resistances, traction, adhesion, and the
//! sprocket torque and power they ask for.
//!
//! Signs: forces are magnitudes (N) opposing the motion; a slope α (rad) is positive uphill.
//! Each track carries half the total resistance, so the torque on one drive wheel of radius r
//! is T = ½ F r (N m) and its power P = T ω (W) at the sprocket speed ω (rad/s).
//!
//! The paper prints the climbing resistance (its eq. 2) as `m g f sin α`; every number it
//! derives from it (Table 2) uses the weight component `m g sin α`, which is what
//! [`grade`] returns.

use crate::tracked::vehicle::Vehicle;

/// Rolling resistance F_f = m g f cos α (paper eq. 1), N; `mass` kg, `g` m/s², `f` –, `slope`
/// rad.
pub fn rolling(mass: f64, g: f64, f: f64, slope: f64) -> f64 {
    mass * g * f * slope.cos()
}

/// Grade (climbing) resistance F_i = m g sin α, N; positive uphill.
pub fn grade(mass: f64, g: f64, slope: f64) -> f64 {
    mass * g * slope.sin()
}

/// Steering resistance F_z = μ m g L / (4 R) (paper eq. 3), N: the turning-resistance moment
/// μ m g L / 4 (N m) of two tracks with uniform ground pressure over the grounding length L (m)
/// divided by the turning radius R (m).
pub fn steering(mass: f64, g: f64, mu: f64, grounding_length: f64, turn_radius: f64) -> f64 {
    turning_moment(mass, g, mu, grounding_length) / turn_radius
}

/// Turning-resistance moment M_r = μ m g L / 4, N m: lateral resistance μ × ground pressure
/// integrated over both tracks, each loaded uniformly over the grounding length L.
pub fn turning_moment(mass: f64, g: f64, mu: f64, grounding_length: f64) -> f64 {
    mu * mass * g * grounding_length / 4.0
}

/// Internal resistance F_n = c_n m g (paper eq. 4, c_n = 0.03), N: sprocket meshing, journal,
/// track-pin and roller friction.
pub fn internal(mass: f64, g: f64, coefficient: f64) -> f64 {
    coefficient * mass * g
}

/// Inertial resistance F_j = j m g (paper eq. 5, j = 0.01-0.02), N: the allowance for
/// accelerating the vehicle at j g.
pub fn inertial(mass: f64, g: f64, j: f64) -> f64 {
    j * mass * g
}

/// Unilateral track traction F_K1 = P η_t η_Lv / v (paper eq. 9 per track), N; `power` W per
/// drive motor, `speed` m/s.
pub fn traction_per_track(power: f64, eta_t: f64, eta_lv: f64, speed: f64) -> f64 {
    power * eta_t * eta_lv / speed
}

/// Adhesion limit F_φ = φ m g cos α (paper eq. 10), N.
pub fn adhesion(phi: f64, mass: f64, g: f64, slope: f64) -> f64 {
    phi * mass * g * slope.cos()
}

/// Torque on one drive wheel for a total resistance `force` (N) shared by two tracks,
/// T = ½ F r, N m.
pub fn sprocket_torque(force: f64, radius: f64) -> f64 {
    0.5 * force * radius
}

/// The resistance coefficients of one driving case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resistances {
    /// Total mass m, kg.
    pub mass: f64,
    /// g, m/s².
    pub g: f64,
    /// f, –.
    pub rolling: f64,
    /// j, –.
    pub inertial: f64,
    /// Internal-resistance coefficient, –.
    pub internal: f64,
    /// Slope α, rad.
    pub slope: f64,
}

impl Resistances {
    /// F_f + F_j + F_n + F_i, N: level driving (F1, paper eq. 6) at α = 0, climbing (F3, eq. 8)
    /// otherwise.
    pub fn total(&self) -> f64 {
        let Self {
            mass: m,
            g,
            rolling: f,
            inertial: j,
            internal: n,
            slope: a,
        } = *self;
        rolling(m, g, f, a) + inertial(m, g, j) + internal(m, g, n) + grade(m, g, a)
    }

    /// The same case without the inertial allowance (steady driving, no acceleration), N.
    pub fn steady(&self) -> f64 {
        Self {
            inertial: 0.0,
            ..*self
        }
        .total()
    }
}

/// Track forces while steering, paper §5.3: the inner track F_in = ½ m g f − μ m g L/(4B) and
/// the outer F_out = ½ m g f + μ m g L/(4B), N (B the gauge, m): half the rolling resistance
/// each, and the turning moment μ m g L/4 as a couple of arm B.
pub fn steering_track_forces(
    mass: f64,
    g: f64,
    f: f64,
    mu: f64,
    grounding_length: f64,
    gauge: f64,
) -> (f64, f64) {
    let half = 0.5 * rolling(mass, g, f, 0.0);
    let couple = turning_moment(mass, g, mu, grounding_length) / gauge;
    (half - couple, half + couple)
}

/// Sprocket torques (right, left), N m, for turning vehicle `v` in place to the left (right
/// track forward, left backward at equal speed) on level ground with lateral resistance
/// coefficient `mu`. The centre of mass is `e` toward the right track, which so carries
/// W_r = m g (B/2 + e)/B; from the force and yaw-moment balances T_r = r (f W_r + M_r/B) and
/// T_l = −r (f W_l + M_r/B), M_r = μ m g L/4. Positive drives a track forward. Unlike the
/// paper's §5.3 formula this keeps the sign of each track's motion and the load split.
pub fn in_place_turn_torques(v: &Vehicle, mu: f64) -> (f64, f64) {
    let (w, b) = (v.weight(), v.track_gauge);
    let w_right = w * (0.5 * b + v.cg_eccentricity) / b;
    let w_left = w - w_right;
    let couple = turning_moment(v.mass, v.g, mu, v.support_length) / b;
    let (f, r) = (v.rolling_resistance, v.sprocket_radius);
    (r * (f * w_right + couple), -r * (f * w_left + couple))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resistances_add_up() {
        let r = Resistances {
            mass: 1000.0,
            g: 10.0,
            rolling: 0.1,
            inertial: 0.02,
            internal: 0.03,
            slope: 0.0,
        };
        assert!((r.total() - 1500.0).abs() < 1e-9);
        assert!((r.steady() - 1300.0).abs() < 1e-9);
        let climb = Resistances {
            slope: std::f64::consts::FRAC_PI_6,
            ..r
        };
        let expect = 1000.0 * 10.0 * 0.1 * (3f64.sqrt() / 2.0) + 200.0 + 300.0 + 5000.0;
        assert!((climb.total() - expect).abs() < 1e-9);
    }
}
