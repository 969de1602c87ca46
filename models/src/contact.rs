//! Penalty ground contact: a compliant normal law, a continuous friction law and rolling
//! resistance, for any rover body that touches a plane (cylinder rim, sphere shell, wheels).
//!
//! # Model
//!
//! Frames and signs. Everything is expressed in one planar frame with unit axes `x`, `y` and
//! `k = x × y` (right-handed); a rotation rate `ω` is about `+k`, so `ω × r = ω (−r_y, r_x)`.
//! The ground is a plane through a point `O_g` with outward unit normal `n` (pointing out of the
//! ground, into the half-space where the rover lives) and a unit tangent `t ⟂ n`, the direction
//! in which tangential forces and velocities are counted (the direction of travel). The
//! cylinder's ground frame has `y` into the ground, so there `n = −y`, `t = +x`
//! ([`Plane::ground_y_down`]).
//!
//! Penetration. For a circle of radius `R` about a centre `c` (a wheel, the rolling surface of
//! the cylindrical TRREx) the penetration is `p = R − n·(c − O_g)` (m), positive when the circle
//! is inside the ground, and its rate is `ṗ = −n·v_c`. The contact point `P` is the foot of the
//! centre on the ground surface, `P = c − (R − p) n`, so the lever arm from the centre is
//! `r_P/c = −(R − p) n` and the velocity of the body point at `P` is `v_P = v_c + ω × r_P/c`
//! (rolling without slip makes its tangential part zero).
//!
//! Normal force (dissertation §3.2.2: stiffness from a required displacement resolution, damping
//! from a coefficient of restitution):
//!
//! ```text
//! F_N = max(0, k p^n + c(p) ṗ)   for p > 0,   0 otherwise        (N, along +n)
//! ```
//!
//! with `n = 1` the linear Kelvin–Voigt law and `n > 1` a Hertz-like law (the lunar-rover thesis
//! uses `k = 500 N/mm`, `n = 1.2`). The clamp at zero keeps the ground from ever pulling. The
//! damping may be ramped in with depth, `c(p) = c_max·S(p/d)` with the smooth cubic step
//! `S(s) = 3s² − 2s³` on `[0, 1]`, so the force starts at zero at first touch (`d = 0` means
//! constant `c`).
//!
//! Stiffness from resolution: a body carrying the static load `W` (N) must sink no more than the
//! resolution `δ` (m), so `k = W/δ^n` (for `n = 1`, `k = W/δ`).
//!
//! Damping from restitution (linear law): a linear spring-dashpot contact of effective mass `m`
//! is a damped oscillator, `c = 2ζ√(k m)`. Unclamped, its half-period ends with
//! `e = exp(−ζπ/√(1−ζ²))`, i.e. `ζ = −ln e/√(π² + ln² e)`; but because the ground never pulls,
//! the body leaves when the force `k p + c ṗ` reaches zero, before the spring is unloaded, and
//! bounces back faster (e = 0.2 by the unclamped formula measures 0.32). So ζ is found from the
//! clamped contact's own restitution ([`restitution_from_damping_ratio`], closed form, inverted
//! by bisection): e = 0.2 needs ζ = 0.731 rather than 0.456; e = 1 gives `c = 0`. The tests drop a
//! mass on the law and measure e.
//!
//! Friction is a continuous law of the tangential slip velocity `v_t = t·v_P` (m/s): there is one
//! equation for rolling and sliding, `F_t = −μ(v_t) F_N` along `t`. Two laws:
//!
//! - [`FrictionLaw::RegularisedCoulomb`]: `μ(v) = μ tanh(v/v_ε)`. Under a tangential demand
//!   `F < μ F_N` the contact creeps at `v = v_ε atanh(F/(μ F_N))`; `v_ε` trades that creep
//!   against stiffness (the friction mode's rate is `μ F_N/(v_ε m)`, 1/s).
//! - [`FrictionLaw::LoadLimitedCoulomb`]: the same with `v_ε` widened in proportion to the load
//!   above a reference load, which caps the slope `|dF/dv|` and so the friction mode's rate: an
//!   explicit step sized for the reference load stays stable under any load peak.
//! - [`FrictionLaw::Stiction`]: static peak `μ_s` reached at the stiction velocity `v_s`, then a
//!   smooth fall to the dynamic `μ_d` at the transition velocity `v_d` (the Adams/Chrono-style
//!   "stiction transition" law used in the lunar-rover thesis).
//!
//! Rolling resistance (paper eq. 10): a force along the ground of magnitude `C_rr |F_N|`
//! opposing the travel, with its sign smoothed as `tanh(v/v_trigger)`; it is applied at the body
//! centre (through `B` for the cylinder), so it makes no moment about it.
//!
//! Assumptions: rigid flat ground; one contact point per circle; no tangential compliance (the
//! friction force depends on the slip velocity only, which keeps the state free of contact
//! history).

use nalgebra::Vector2;

/// Invalid contact parameters (the message names the field).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ContactError {
    /// A parameter is out of its physical range.
    #[error("contact parameter `{field}` = {value} is invalid: {why}")]
    Invalid {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        why: &'static str,
    },
}

fn check(field: &'static str, value: f64, ok: bool, why: &'static str) -> Result<(), ContactError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ContactError::Invalid { field, value, why })
    }
}

/// Restitution (-) of a linear spring-dashpot contact with damping ratio `zeta` (0 ≤ ζ < 1)
/// that releases the body when the force `k p + c ṗ` reaches zero (the ground never pulls).
///
/// With `ω = 1`, `ω_d = √(1−ζ²)`, the penetration after touching down at speed `v` is
/// `p = (v/ω_d) e^(−ζt) sin(ω_d t)`; the force vanishes where `ṗ/p = −1/(2ζ)`, i.e.
/// `cot(ω_d t*) = (2ζ² − 1)/(2ζω_d)`, before `p` returns to zero, and
/// `e = −ṗ(t*)/v = −e^(−ζt*) (cos ω_d t* − (ζ/ω_d) sin ω_d t*)`.
pub fn restitution_from_damping_ratio(zeta: f64) -> f64 {
    if zeta <= 0.0 {
        return 1.0;
    }
    let wd = (1.0 - zeta * zeta).sqrt();
    let t_release = 1.0f64.atan2((2.0 * zeta * zeta - 1.0) / (2.0 * zeta * wd)) / wd;
    let (s, c) = (wd * t_release).sin_cos();
    -(-zeta * t_release).exp() * (c - zeta / wd * s)
}

/// Largest damping ratio used (-): strongly overdamped contacts are outside the model.
const ZETA_MAX: f64 = 0.99;

/// Damping ratio ζ (-) that gives restitution `e` (0 < e ≤ 1) for the clamped linear contact
/// ([`restitution_from_damping_ratio`], inverted by bisection; it decreases monotonically in
/// ζ). Below the restitution reached at ζ = 0.99 (0.137) the result is 0.99.
pub fn damping_ratio_from_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, ZETA_MAX);
    if restitution_from_damping_ratio(hi) >= e {
        return hi;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution_from_damping_ratio(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Smooth cubic step `3s² − 2s³`, 0 below 0 and 1 above 1.
fn smooth_step(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * (3.0 - 2.0 * s)
}

/// Compliant normal law `F_N = max(0, k pⁿ + c(p) ṗ)`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormalLaw {
    /// Stiffness `k` (N/mⁿ).
    pub stiffness: f64,
    /// Exponent `n` (-), 1 for a linear spring.
    pub exponent: f64,
    /// Full damping `c_max` (N s/m).
    pub damping: f64,
    /// Depth over which the damping ramps in (m); 0 for constant damping.
    pub damping_depth: f64,
}

impl NormalLaw {
    /// Linear Kelvin–Voigt law with stiffness `k` (N/m) and damping `c` (N s/m).
    pub fn linear(stiffness: f64, damping: f64) -> Result<Self, ContactError> {
        let law = Self {
            stiffness,
            exponent: 1.0,
            damping,
            damping_depth: 0.0,
        };
        law.validate()?;
        Ok(law)
    }

    /// Linear law sized by the dissertation's rule: the static `load` (N) sinks by the
    /// `resolution` δ (m), `k = load/δ`; the damping gives restitution `e` for a body of
    /// effective `mass` (kg) on the contact, `c = 2ζ(e)√(k m)`.
    pub fn from_resolution(
        load: f64,
        resolution: f64,
        restitution: f64,
        mass: f64,
    ) -> Result<Self, ContactError> {
        check("load", load, load > 0.0, "must be > 0 N")?;
        check("resolution", resolution, resolution > 0.0, "must be > 0 m")?;
        check(
            "restitution",
            restitution,
            restitution > 0.0 && restitution <= 1.0,
            "must be in (0, 1]",
        )?;
        check("mass", mass, mass > 0.0, "must be > 0 kg")?;
        let k = load / resolution;
        let c = 2.0 * damping_ratio_from_restitution(restitution) * (k * mass).sqrt();
        Self::linear(k, c)
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), ContactError> {
        check(
            "stiffness",
            self.stiffness,
            self.stiffness > 0.0,
            "must be > 0",
        )?;
        check(
            "exponent",
            self.exponent,
            self.exponent >= 1.0,
            "must be >= 1",
        )?;
        check("damping", self.damping, self.damping >= 0.0, "must be >= 0")?;
        check(
            "damping_depth",
            self.damping_depth,
            self.damping_depth >= 0.0,
            "must be >= 0 m",
        )
    }

    /// Normal force (N, ≥ 0) at penetration `p` (m) and penetration rate `p_dot` (m/s).
    pub fn force(&self, p: f64, p_dot: f64) -> f64 {
        if p <= 0.0 {
            return 0.0;
        }
        let spring = if self.exponent == 1.0 {
            self.stiffness * p
        } else {
            self.stiffness * p.powf(self.exponent)
        };
        let ramp = if self.damping_depth > 0.0 {
            smooth_step(p / self.damping_depth)
        } else {
            1.0
        };
        (spring + self.damping * ramp * p_dot).max(0.0)
    }

    /// The normal force (N, ≥ 0) at penetration `p` (m) and rate `p_dot` (m/s), and its elastic
    /// part `k pⁿ` alone (N), from one power evaluation (a contact's dissipation is
    /// `(F − k pⁿ) ṗ`).
    pub fn force_and_elastic(&self, p: f64, p_dot: f64) -> (f64, f64) {
        if p <= 0.0 {
            return (0.0, 0.0);
        }
        let spring = if self.exponent == 1.0 {
            self.stiffness * p
        } else {
            self.stiffness * p.powf(self.exponent)
        };
        let ramp = if self.damping_depth > 0.0 {
            smooth_step(p / self.damping_depth)
        } else {
            1.0
        };
        ((spring + self.damping * ramp * p_dot).max(0.0), spring)
    }

    /// Elastic energy stored at penetration `p` (J): `k p^(n+1)/(n+1)`.
    pub fn potential(&self, p: f64) -> f64 {
        if p <= 0.0 {
            return 0.0;
        }
        self.stiffness * p.powf(self.exponent + 1.0) / (self.exponent + 1.0)
    }

    /// Static penetration (m) under a steady `load` (N): `(load/k)^(1/n)`.
    pub fn static_penetration(&self, load: f64) -> f64 {
        (load.max(0.0) / self.stiffness).powf(1.0 / self.exponent)
    }

    /// Angular frequency (rad/s) of small oscillations of a `mass` (kg) about the static
    /// penetration under `load` (N): `√(k'/m)` with the tangent stiffness `k' = n k pⁿ⁻¹`.
    pub fn natural_frequency(&self, load: f64, mass: f64) -> f64 {
        let p = self.static_penetration(load);
        let k_tangent = self.exponent * self.stiffness * p.powf(self.exponent - 1.0);
        (k_tangent / mass).sqrt()
    }
}

/// Continuous friction law `F_t = −μ(v_t) F_N`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum FrictionLaw {
    /// `μ(v) = mu tanh(v/v_eps)`.
    RegularisedCoulomb {
        /// Friction coefficient (-).
        mu: f64,
        /// Regularisation velocity (m/s).
        v_eps: f64,
    },
    /// `μ(v) = mu tanh(v/(v_eps max(1, F_N/f_ref)))`: the regularised law whose slope
    /// `|dF/dv| ≤ mu f_ref/v_eps` is bounded whatever the normal load, so an explicit step
    /// sized for `f_ref` stays stable under load peaks (above `f_ref` the creep grows instead).
    LoadLimitedCoulomb {
        /// Friction coefficient (-).
        mu: f64,
        /// Regularisation velocity at loads up to `f_ref` (m/s).
        v_eps: f64,
        /// Normal load above which the regularisation widens (N).
        f_ref: f64,
    },
    /// Static peak `mu_s` at `v_s`, smooth fall to `mu_d` at `v_d` and beyond.
    Stiction {
        /// Static coefficient (-).
        mu_s: f64,
        /// Dynamic coefficient (-).
        mu_d: f64,
        /// Stiction velocity, where `mu_s` is reached (m/s).
        v_s: f64,
        /// Transition velocity, where `mu_d` is reached (m/s), > `v_s`.
        v_d: f64,
    },
}

impl FrictionLaw {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), ContactError> {
        match *self {
            FrictionLaw::RegularisedCoulomb { mu, v_eps } => {
                check("mu", mu, mu >= 0.0, "must be >= 0")?;
                check("v_eps", v_eps, v_eps > 0.0, "must be > 0 m/s")
            }
            FrictionLaw::LoadLimitedCoulomb { mu, v_eps, f_ref } => {
                check("mu", mu, mu >= 0.0, "must be >= 0")?;
                check("v_eps", v_eps, v_eps > 0.0, "must be > 0 m/s")?;
                check("f_ref", f_ref, f_ref > 0.0, "must be > 0 N")
            }
            FrictionLaw::Stiction {
                mu_s,
                mu_d,
                v_s,
                v_d,
            } => {
                check("mu_s", mu_s, mu_s >= 0.0, "must be >= 0")?;
                check("mu_d", mu_d, mu_d >= 0.0, "must be >= 0")?;
                check("v_s", v_s, v_s > 0.0, "must be > 0 m/s")?;
                check("v_d", v_d, v_d > v_s, "must be > v_s")
            }
        }
    }

    /// Signed friction coefficient at slip velocity `v` (m/s) under normal load `f_n` (N): odd
    /// in `v`, |μ| ≤ the largest coefficient.
    pub fn coefficient_at(&self, f_n: f64, v: f64) -> f64 {
        match *self {
            FrictionLaw::LoadLimitedCoulomb { mu, v_eps, f_ref } => {
                mu * (v / (v_eps * (f_n.abs() / f_ref).max(1.0))).tanh()
            }
            _ => self.coefficient(v),
        }
    }

    /// Signed friction coefficient at slip velocity `v` (m/s) at a load within the law's
    /// reference range: odd in `v`, |μ| ≤ the largest coefficient.
    pub fn coefficient(&self, v: f64) -> f64 {
        match *self {
            FrictionLaw::RegularisedCoulomb { mu, v_eps }
            | FrictionLaw::LoadLimitedCoulomb { mu, v_eps, .. } => mu * (v / v_eps).tanh(),
            FrictionLaw::Stiction {
                mu_s,
                mu_d,
                v_s,
                v_d,
            } => {
                let a = v.abs();
                let mag = if a <= v_s {
                    // Rises smoothly (zero slope at the peak) from 0 to mu_s.
                    mu_s * (2.0 * smooth_step(0.5 + 0.5 * a / v_s) - 1.0)
                } else {
                    mu_s + (mu_d - mu_s) * smooth_step((a - v_s) / (v_d - v_s))
                };
                mag * v.signum()
            }
        }
    }

    /// Friction force (N) along the slip direction's axis for normal force `f_n` (N) and slip
    /// velocity `v` (m/s); it opposes `v`.
    pub fn force(&self, f_n: f64, v: f64) -> f64 {
        -self.coefficient_at(f_n, v) * f_n.abs()
    }

    /// Largest |dF/dv| per newton of normal load (s/m): the friction mode's damping per unit
    /// load, used to size a stable explicit step.
    pub fn max_slope(&self) -> f64 {
        match *self {
            FrictionLaw::RegularisedCoulomb { mu, v_eps }
            | FrictionLaw::LoadLimitedCoulomb { mu, v_eps, .. } => mu / v_eps,
            // d/dv of mu_s(2S(0.5+0.5v/v_s)−1) at v = 0 is mu_s·1.5/v_s.
            FrictionLaw::Stiction { mu_s, v_s, .. } => 1.5 * mu_s / v_s,
        }
    }
}

/// Rolling resistance `−C_rr |F_N| tanh(v/v_trigger)` along the ground.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RollingResistance {
    /// Coefficient of rolling resistance `C_rr` (-).
    pub crr: f64,
    /// Velocity below which the sign is smoothed (m/s).
    pub v_trigger: f64,
}

impl RollingResistance {
    /// Force (N) along the ground tangent for normal force `f_n` (N) and travel velocity `v`
    /// (m/s); it opposes `v`.
    pub fn force(&self, f_n: f64, v: f64) -> f64 {
        -self.crr * f_n.abs() * (v / self.v_trigger).tanh()
    }
}

/// A ground plane through `point` with unit outward `normal` and unit `tangent` (the direction
/// in which friction, rolling resistance and travel are counted positive).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// A point on the surface (m).
    pub point: Vector2<f64>,
    /// Unit normal out of the ground (-).
    pub normal: Vector2<f64>,
    /// Unit tangent, orthogonal to the normal (-).
    pub tangent: Vector2<f64>,
}

impl Plane {
    /// The plane through `point` with outward `normal`; the tangent is the normal turned by a
    /// quarter turn so that `tangent × normal` has the sign `handedness` (±1). Both are
    /// normalised; a zero normal is an error.
    pub fn new(
        point: Vector2<f64>,
        normal: Vector2<f64>,
        handedness: f64,
    ) -> Result<Self, ContactError> {
        let len = normal.norm();
        check("normal", len, len > 0.0, "must be a non-zero vector")?;
        let n = normal / len;
        // t × n = t_x n_y − t_y n_x; t = s (n_y, −n_x) gives s (n_y² + n_x²) = s.
        let s = if handedness >= 0.0 { 1.0 } else { -1.0 };
        Ok(Self {
            point,
            normal: n,
            tangent: Vector2::new(n.y, -n.x) * s,
        })
    }

    /// The ground `y = 0` of a frame whose `y` axis points **into** the ground (the cylinder's
    /// ground frame, see `cylinder::geometry`): normal `−y`, tangent `+x`.
    pub fn ground_y_down() -> Self {
        Self {
            point: Vector2::zeros(),
            normal: -Vector2::y(),
            tangent: Vector2::x(),
        }
    }

    /// The ground `y = 0` of a frame whose `y` axis points up out of the ground: normal `+y`,
    /// tangent `+x`.
    pub fn ground_y_up() -> Self {
        Self {
            point: Vector2::zeros(),
            normal: Vector2::y(),
            tangent: Vector2::x(),
        }
    }

    /// Signed height of `q` above the surface (m).
    pub fn height(&self, q: &Vector2<f64>) -> f64 {
        self.normal.dot(&(q - self.point))
    }
}

/// Kinematics of a circle touching a plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircleContact {
    /// Penetration `p` (m), > 0 in contact.
    pub penetration: f64,
    /// Penetration rate `ṗ` (m/s).
    pub penetration_rate: f64,
    /// Contact point `P` on the ground surface (m).
    pub point: Vector2<f64>,
    /// Lever arm `r_P/c` from the circle centre to `P` (m).
    pub lever: Vector2<f64>,
    /// Tangential slip velocity `t·v_P` of the body point at `P` (m/s).
    pub slip_velocity: f64,
    /// Travel velocity of the centre along the tangent, `t·v_c` (m/s).
    pub travel_velocity: f64,
}

/// Kinematics of a circle (centre `c`, velocity `v`, rate `omega` about `+k`, `radius`) against
/// `plane`; `None` when the circle does not touch the ground.
pub fn circle_on_plane(
    plane: &Plane,
    centre: &Vector2<f64>,
    velocity: &Vector2<f64>,
    omega: f64,
    radius: f64,
) -> Option<CircleContact> {
    let penetration = radius - plane.height(centre);
    if penetration <= 0.0 {
        return None;
    }
    let n = plane.normal;
    let t = plane.tangent;
    let lever = -(radius - penetration) * n;
    let v_p = velocity + omega * Vector2::new(-lever.y, lever.x);
    Some(CircleContact {
        penetration,
        penetration_rate: -n.dot(velocity),
        point: centre + lever,
        lever,
        slip_velocity: t.dot(&v_p),
        travel_velocity: t.dot(velocity),
    })
}

/// Forces the ground puts on a body at one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForces {
    /// Normal force `F_N` (N, ≥ 0, along the plane normal).
    pub normal: f64,
    /// Friction `F_t` (N, along the plane tangent), applied at the contact point.
    pub friction: f64,
    /// Rolling resistance (N, along the plane tangent), applied at the body centre.
    pub rolling: f64,
    /// Force applied at the contact point, normal + friction (N).
    pub at_point: Vector2<f64>,
    /// Force applied at the body centre, rolling resistance (N).
    pub at_centre: Vector2<f64>,
    /// Moment about the body centre (N m, about `+k`).
    pub moment: f64,
}

/// A penalty ground contact: normal law, friction law and rolling resistance.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GroundContact {
    /// Normal force law.
    pub normal: NormalLaw,
    /// Friction law.
    pub friction: FrictionLaw,
    /// Rolling resistance.
    pub rolling: RollingResistance,
}

impl GroundContact {
    /// Checks every part.
    pub fn validate(&self) -> Result<(), ContactError> {
        self.normal.validate()?;
        self.friction.validate()?;
        check(
            "crr",
            self.rolling.crr,
            self.rolling.crr >= 0.0,
            "must be >= 0",
        )?;
        check(
            "v_trigger",
            self.rolling.v_trigger,
            self.rolling.v_trigger > 0.0,
            "must be > 0 m/s",
        )
    }

    /// Forces for the contact kinematics `kin` on `plane` (zero when not in contact).
    pub fn forces(&self, plane: &Plane, kin: Option<&CircleContact>) -> ContactForces {
        let Some(kin) = kin else {
            return ContactForces::default();
        };
        let f_n = self.normal.force(kin.penetration, kin.penetration_rate);
        let friction = self.friction.force(f_n, kin.slip_velocity);
        let rolling = self.rolling.force(f_n, kin.travel_velocity);
        let (n, t) = (plane.normal, plane.tangent);
        let at_point = f_n * n + friction * t;
        ContactForces {
            normal: f_n,
            friction,
            rolling,
            at_point,
            at_centre: rolling * t,
            moment: kin.lever.x * at_point.y - kin.lever.y * at_point.x,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_and_damping_ratio_are_inverse() {
        for e in [0.15, 0.2, 0.5, 0.9, 1.0] {
            let z = damping_ratio_from_restitution(e);
            assert!(
                (restitution_from_damping_ratio(z) - e).abs() < 1e-12,
                "e = {e}"
            );
        }
        assert_eq!(damping_ratio_from_restitution(1.0), 0.0);
    }

    #[test]
    fn ground_never_pulls_and_is_zero_out_of_contact() {
        let law = NormalLaw::linear(1e5, 1e3).unwrap();
        assert_eq!(law.force(-1e-3, -10.0), 0.0);
        assert_eq!(law.force(1e-4, -100.0), 0.0); // leaving fast: damping would pull
        assert!((law.force(1e-4, 0.0) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn resolution_sizing_gives_the_static_sink() {
        let law = NormalLaw::from_resolution(300.0, 1e-5, 0.5, 30.0).unwrap();
        assert!((law.stiffness - 3e7).abs() < 1e-6);
        assert!((law.static_penetration(300.0) - 1e-5).abs() < 1e-15);
        let err = NormalLaw::from_resolution(300.0, 0.0, 0.5, 30.0).unwrap_err();
        assert!(err.to_string().contains("resolution"));
    }

    #[test]
    fn friction_opposes_slip_and_is_bounded() {
        let laws = [
            FrictionLaw::RegularisedCoulomb {
                mu: 0.5,
                v_eps: 1e-3,
            },
            FrictionLaw::Stiction {
                mu_s: 0.9572,
                mu_d: 0.7972,
                v_s: 1e-3,
                v_d: 1e-2,
            },
        ];
        for law in laws {
            law.validate().unwrap();
            let mut prev = 0.0;
            for i in 1..200 {
                let v = 1e-5 * 1.1f64.powi(i);
                let f = law.force(100.0, v);
                assert!(f < 0.0 && f > -100.0, "{law:?} v = {v}: {f}");
                assert_eq!(law.force(100.0, -v), -f);
                prev = f;
            }
            assert!(law.force(100.0, 0.0) == 0.0 && prev < 0.0);
        }
        // The stiction law peaks at mu_s and settles on mu_d.
        let s = laws[1];
        assert!((s.coefficient(1e-3) - 0.9572).abs() < 1e-12);
        assert!((s.coefficient(1.0) - 0.7972).abs() < 1e-12);
    }

    /// Drops a mass on the law at `v_in` (m/s) and returns the outgoing/incoming speed ratio.
    fn measured_restitution(law: &NormalLaw, mass: f64, v_in: f64) -> f64 {
        // State (p, ṗ): penetration grows while the mass moves into the ground.
        let f = |p: f64, pd: f64| -law.force(p, pd) / mass;
        let (mut p, mut pd) = (0.0, v_in);
        let h = 1e-3 / law.natural_frequency(mass * 9.81, mass).max(1.0);
        while p >= 0.0 {
            let (k1p, k1v) = (pd, f(p, pd));
            let (k2p, k2v) = (pd + 0.5 * h * k1v, f(p + 0.5 * h * k1p, pd + 0.5 * h * k1v));
            let (k3p, k3v) = (pd + 0.5 * h * k2v, f(p + 0.5 * h * k2p, pd + 0.5 * h * k2v));
            let (k4p, k4v) = (pd + h * k3v, f(p + h * k3p, pd + h * k3v));
            p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
            pd += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        -pd / v_in
    }

    #[test]
    fn restitution_of_a_drop_matches_the_target() {
        // The clamp (the ground releases at zero force) is in the damping formula.
        for e in [1.0, 0.9, 0.5, 0.2] {
            let law = NormalLaw::from_resolution(300.0, 1e-5, e, 30.0).unwrap();
            let got = measured_restitution(&law, 30.0, 0.5);
            println!(
                "target e {e}: ζ {:.4}, measured {got:.5}",
                damping_ratio_from_restitution(e)
            );
            assert!((got - e).abs() < 1e-3, "e {e}: measured {got}");
        }
    }

    #[test]
    fn power_law_with_damping_ramp_starts_at_zero_and_stores_its_work() {
        // The lunar-rover thesis contact: k = 500 N/mm, n = 1.2, damping 5 N s/mm reached at
        // 0.1 mm penetration (SI: k in N/m^1.2).
        let law = NormalLaw {
            stiffness: 500e3 * 1e-3f64.powf(-0.2),
            exponent: 1.2,
            damping: 5e3,
            damping_depth: 1e-4,
        };
        law.validate().unwrap();
        // No force jump at first touch even when arriving fast; full damping past the ramp.
        assert!(law.force(1e-9, 1.0) < 1e-3);
        let p: f64 = 2e-3;
        let spring = law.stiffness * p.powf(1.2);
        assert!((law.force(p, 0.1) - (spring + 5e3 * 0.1)).abs() < 1e-9 * spring);
        // 500 N/mm at 1 mm: the spring gives 500 N there.
        assert!((law.force(1e-3, 0.0) - 500.0).abs() < 1e-9);
        // dU/dp equals the elastic force.
        let dp = 1e-9;
        let du = (law.potential(p + dp) - law.potential(p - dp)) / (2.0 * dp);
        assert!((du / spring - 1.0).abs() < 1e-6);
        assert!((law.static_penetration(spring) / p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn load_limited_friction_caps_its_slope() {
        let law = FrictionLaw::LoadLimitedCoulomb {
            mu: 0.5,
            v_eps: 1e-3,
            f_ref: 100.0,
        };
        law.validate().unwrap();
        let slope = |f_n: f64| (law.force(f_n, 1e-9) - law.force(f_n, -1e-9)).abs() / 2e-9;
        assert!((slope(100.0) - 0.5 * 100.0 / 1e-3).abs() < 1e-3 * slope(100.0));
        // Ten times the load: the same slope, the full Coulomb force once sliding.
        assert!((slope(1000.0) / slope(100.0) - 1.0).abs() < 1e-6);
        assert!((law.force(1000.0, 1.0) + 500.0).abs() < 1e-6);
        assert!((slope(50.0) / slope(100.0) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn rolling_circle_has_no_slip_velocity_and_friction_moment_has_the_right_sign() {
        let plane = Plane::ground_y_up();
        let r = 0.4;
        let c = Vector2::new(0.0, r - 1e-4);
        // Rolling toward +x on a +y normal needs ω < 0 (about +k): v = −ω R.
        let omega = -2.0;
        let v = Vector2::new(-omega * (r - 1e-4), 0.0);
        let kin = circle_on_plane(&plane, &c, &v, omega, r).unwrap();
        assert!(kin.slip_velocity.abs() < 1e-12);
        assert!((kin.penetration - 1e-4).abs() < 1e-15);
        // Spinning in place backwards (ω > 0): the contact point slides toward +x... the
        // friction pushes −x at the bottom and its moment about the centre is negative (it
        // resists ω > 0).
        let contact = GroundContact {
            normal: NormalLaw::linear(1e6, 0.0).unwrap(),
            friction: FrictionLaw::RegularisedCoulomb {
                mu: 0.5,
                v_eps: 1e-3,
            },
            rolling: RollingResistance {
                crr: 0.0,
                v_trigger: 1e-3,
            },
        };
        let kin = circle_on_plane(&plane, &c, &Vector2::zeros(), 1.0, r).unwrap();
        assert!(kin.slip_velocity > 0.0);
        let f = contact.forces(&plane, Some(&kin));
        assert!(f.friction < 0.0 && f.moment < 0.0);
        assert!((f.normal - 100.0).abs() < 1e-9);
    }
}
