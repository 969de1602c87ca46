//! Planar hinge as a relaxed constraint: a linear spring-damper of zero rest length between the
//! two bodies' hinge points and a torsional spring-damper whose rest angle is the commanded
//! joint angle (dissertation §3.2.2, "treatment of connections").
//!
//! # Model
//!
//! Two planar bodies, the parent `A` (the chassis) and the child `C` (a leg), each carry a hinge
//! point, `H_A` and `H_C` (m, in one common frame with `k = x × y`). The separation
//! `d = r_HA − r_HC` and its rate `ḋ = v_HA − v_HC` drive the linear spring-damper; its force on
//! the child, applied at `H_C`, is
//!
//! ```text
//! f_C = k d + c ḋ,        f_A = −f_C (applied at H_A)
//! ```
//!
//! so it pulls `H_C` onto `H_A` (zero rest length, no preferred direction).
//!
//! The joint angle `q` is whatever relative angle the caller defines (for the cylinder the
//! opening angle γ, with the leg turned by `σγ` relative to the chassis); `dq/dφ_C = s` is the
//! sign with which the child's absolute angle `φ_C` enters `q` (the parent's enters with `−s`).
//! The torsional spring-damper pulls `q` toward the commanded `q_cmd(t)` and includes the
//! commanded rate in the damper, so a moving command is tracked without lag:
//!
//! ```text
//! τ = k_t (q_cmd − q) + c_t (q̇_cmd − q̇),   moment on the child s τ, on the parent −s τ.
//! ```
//!
//! (the moment is generalised along `q`: it does work `τ dq`).
//!
//! Sizing (dissertation: `k = F_peak/ε` for a peak connection force `F_peak` and a required
//! resolution `ε`): `k = F_peak/ε` (N/m), `k_t = τ_peak/ε_angle` (N m/rad). The dampers are set
//! to a damping ratio ζ of the mode they damp (the dissertation uses critical damping, ζ = 1):
//! `c = 2ζ√(k m_eff)`, `c_t = 2ζ√(k_t I_eff)`, where `m_eff` is the effective mass of the two
//! hinge points moving apart ([`point_effective_mass`]) and `I_eff` the inertia the torsional
//! damper acts on. Take `I_eff` as the series combination of the two bodies' *central* inertias:
//! the relative rotation that the torsional pair excites fastest is each body turning about its
//! own centre of mass (the linear spring is then the softer path); sizing it with the leg's
//! larger inertia about the hinge overdamps that fast mode and puts a large real eigenvalue
//! `≈ c_t/I_C` in the system, which an explicit integrator cannot step over.

use nalgebra::Vector2;

/// Invalid hinge parameters (the message names the field).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum JointError {
    /// A parameter is out of its physical range.
    #[error("hinge parameter `{field}` = {value} is invalid: {why}")]
    Invalid {
        /// Name of the offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it should be.
        why: &'static str,
    },
}

fn positive(field: &'static str, value: f64) -> Result<(), JointError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(JointError::Invalid {
            field,
            value,
            why: "must be finite and > 0",
        })
    }
}

fn non_negative(field: &'static str, value: f64) -> Result<(), JointError> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(JointError::Invalid {
            field,
            value,
            why: "must be finite and >= 0",
        })
    }
}

/// Effective mass (kg) of a point at lever `r` (m) from the centre of mass of a body of `mass`
/// (kg) and central inertia `inertia` (kg m²), pushed in its softest direction (perpendicular
/// to `r`): `1/m_eff = 1/m + |r|²/I`.
pub fn point_effective_mass(mass: f64, inertia: f64, r: &Vector2<f64>) -> f64 {
    1.0 / (1.0 / mass + r.norm_squared() / inertia)
}

/// Series combination `a b/(a + b)` of two effective masses or inertias.
pub fn reduced(a: f64, b: f64) -> f64 {
    a * b / (a + b)
}

/// Stiffness and damping of one relaxed planar hinge.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlanarHinge {
    /// Linear stiffness `k` (N/m).
    pub k_lin: f64,
    /// Linear damping `c` (N s/m).
    pub c_lin: f64,
    /// Torsional stiffness `k_t` (N m/rad).
    pub k_rot: f64,
    /// Torsional damping `c_t` (N m s/rad).
    pub c_rot: f64,
}

/// Peak loads, resolutions and mode properties from which a [`PlanarHinge`] is sized.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HingeSizing {
    /// Peak force expected through the hinge (N).
    pub peak_force: f64,
    /// Allowed hinge-point separation at that force (m).
    pub resolution: f64,
    /// Peak joint torque expected (N m).
    pub peak_torque: f64,
    /// Allowed joint-angle error at that torque (rad).
    pub angle_resolution: f64,
    /// Effective mass of the separation mode (kg).
    pub mass: f64,
    /// Inertia the torsional damper acts on (kg m²): at high frequency the stiff linear spring
    /// does not hold the leg about its hinge, so this is the series combination of the two
    /// bodies' central inertias, not the leg's inertia about the hinge.
    pub inertia: f64,
    /// Damping ratio of both modes (-), 1 for critical damping.
    pub zeta: f64,
}

/// Load a hinge puts on its child body (the parent gets the opposite force at its own hinge
/// point and the opposite moment).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HingeLoad {
    /// Force on the child at its hinge point (N).
    pub force: Vector2<f64>,
    /// Pure moment on the child about `+k` (N m).
    pub moment: f64,
}

/// Relative kinematics of the two hinge points and the joint angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HingeKinematics {
    /// `r_HA − r_HC` (m).
    pub separation: Vector2<f64>,
    /// `v_HA − v_HC` (m/s).
    pub separation_rate: Vector2<f64>,
    /// Joint angle `q` (rad).
    pub angle: f64,
    /// `q̇` (rad/s).
    pub rate: f64,
    /// `∂q/∂φ_C`, ±1: the child's absolute angle enters `q` with this sign.
    pub sign: f64,
}

/// The joint command: rest angle and its rate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointCommand {
    /// Commanded angle `q_cmd` (rad).
    pub angle: f64,
    /// Commanded rate `q̇_cmd` (rad/s).
    pub rate: f64,
}

impl PlanarHinge {
    /// Sized from peak loads and resolutions (see the module docs).
    pub fn from_sizing(s: &HingeSizing) -> Result<Self, JointError> {
        positive("peak_force", s.peak_force)?;
        positive("resolution", s.resolution)?;
        positive("peak_torque", s.peak_torque)?;
        positive("angle_resolution", s.angle_resolution)?;
        positive("mass", s.mass)?;
        positive("inertia", s.inertia)?;
        non_negative("zeta", s.zeta)?;
        let k_lin = s.peak_force / s.resolution;
        let k_rot = s.peak_torque / s.angle_resolution;
        let hinge = Self {
            k_lin,
            c_lin: 2.0 * s.zeta * (k_lin * s.mass).sqrt(),
            k_rot,
            c_rot: 2.0 * s.zeta * (k_rot * s.inertia).sqrt(),
        };
        Ok(hinge)
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), JointError> {
        positive("k_lin", self.k_lin)?;
        non_negative("c_lin", self.c_lin)?;
        positive("k_rot", self.k_rot)?;
        non_negative("c_rot", self.c_rot)
    }

    /// Load on the child for kinematics `kin` and command `cmd`.
    pub fn load(&self, kin: &HingeKinematics, cmd: &JointCommand) -> HingeLoad {
        let force = kin.separation * self.k_lin + kin.separation_rate * self.c_lin;
        let tau = self.k_rot * (cmd.angle - kin.angle) + self.c_rot * (cmd.rate - kin.rate);
        HingeLoad {
            force,
            moment: kin.sign * tau,
        }
    }

    /// Elastic energy stored in both springs (J).
    pub fn potential(&self, kin: &HingeKinematics, cmd: &JointCommand) -> f64 {
        let dq = cmd.angle - kin.angle;
        0.5 * self.k_lin * kin.separation.norm_squared() + 0.5 * self.k_rot * dq * dq
    }

    /// Undamped angular frequencies (rad/s) of the separation mode with effective `mass` (kg)
    /// and of the rotation mode with reduced `inertia` (kg m²).
    pub fn frequencies(&self, mass: f64, inertia: f64) -> (f64, f64) {
        ((self.k_lin / mass).sqrt(), (self.k_rot / inertia).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hinge() -> PlanarHinge {
        PlanarHinge::from_sizing(&HingeSizing {
            peak_force: 100.0,
            resolution: 1e-4,
            peak_torque: 10.0,
            angle_resolution: 1e-4,
            mass: 0.2,
            inertia: 0.1,
            zeta: 1.0,
        })
        .unwrap()
    }

    #[test]
    fn sizing_follows_the_resolution_rule() {
        let h = hinge();
        assert_eq!(h.k_lin, 1e6);
        assert!((h.k_rot - 1e5).abs() < 1e-6);
        // Critical damping: c = 2√(k m).
        assert!((h.c_lin - 2.0 * (1e6f64 * 0.2).sqrt()).abs() < 1e-9);
        let (w_lin, w_rot) = h.frequencies(0.2, 0.1);
        assert!((w_lin - (5e6f64).sqrt()).abs() < 1e-9 && (w_rot - 1e3).abs() < 1e-9);
        let bad = PlanarHinge::from_sizing(&HingeSizing {
            resolution: -1.0,
            ..HingeSizing {
                peak_force: 1.0,
                resolution: 1.0,
                peak_torque: 1.0,
                angle_resolution: 1.0,
                mass: 1.0,
                inertia: 1.0,
                zeta: 1.0,
            }
        });
        assert!(bad.unwrap_err().to_string().contains("resolution"));
    }

    #[test]
    fn spring_pulls_child_point_onto_parent_point_and_torque_restores_the_command() {
        let h = hinge();
        let kin = HingeKinematics {
            separation: Vector2::new(1e-4, -2e-4),
            separation_rate: Vector2::zeros(),
            angle: 0.3,
            rate: 0.0,
            sign: -1.0,
        };
        let cmd = JointCommand {
            angle: 0.31,
            rate: 0.0,
        };
        let load = h.load(&kin, &cmd);
        // Force on the child along d = H_A − H_C: toward the parent's point.
        assert!(load.force.dot(&kin.separation) > 0.0);
        // q below the command: τ > 0 along q; the child angle enters q with −1, so the moment on
        // the child is negative (turning it by −Δφ raises q).
        assert!(load.moment < 0.0);
        assert!((load.moment + 1e5 * 0.01).abs() < 1e-9);
        // No lag: q̇ = q̇_cmd and q = q_cmd give no moment.
        let moving = HingeKinematics {
            angle: 0.31,
            rate: 2.0,
            ..kin
        };
        let load = h.load(
            &moving,
            &JointCommand {
                angle: 0.31,
                rate: 2.0,
            },
        );
        assert_eq!(load.moment, 0.0);
    }

    #[test]
    fn effective_mass_of_an_off_centre_point_is_smaller() {
        let r = Vector2::new(0.2419, 0.05);
        let m = point_effective_mass(1.424, 0.0137, &r);
        assert!(m < 1.424 && m > 0.0);
        assert!((1.0 / m - (1.0 / 1.424 + r.norm_squared() / 0.0137)).abs() < 1e-9);
        assert!((reduced(2.0, 2.0) - 1.0).abs() < 1e-15);
    }
}
