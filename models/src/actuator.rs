//! Leg actuation: how a commanded opening angle becomes γ(t), γ̇(t), γ̈(t).
//!
//! Two profiles (paper §2.5, dissertation §3.2):
//!
//! * [`Profile::Cubic`] — the rest-to-rest cubic in time over an actuation time T:
//!   `γ(t) = γ0 + Δ(3s² − 2s³)`, `s = (t − t0)/T`. A command arriving mid-motion starts a cubic
//!   Hermite segment from the current (γ, γ̇) to the new target at rest over the same T, so γ and
//!   γ̇ stay continuous (γ̈ jumps, as it does at the start of any rest-to-rest cubic).
//! * [`Profile::Piston`] — the prototype's linear motor: the piston length `p` between its
//!   attachment points follows a piecewise-constant acceleration (±`accel`, capped at the motor's
//!   top speed `v_max`: a time-optimal trapezoidal or triangular move), and the leg angle follows
//!   from the exact linkage geometry (see [`Linkage`]). A new command mid-motion starts a new
//!   time-optimal move from the current piston position and speed (braking first if the piston
//!   moves away from the new target or cannot stop in time), so p and ṗ are continuous.
//!
//! # Linkage geometry
//!
//! The motor is pinned to the chassis at distance `a` from the leg hinge and to the leg at
//! distance `b` from the hinge; `ψ` is the angle between the two hinge→pin lines, `ψ = ψc + γ`
//! (ψc when the leg is closed; opening widens the angle). The law of cosines gives the piston
//! length `p² = a² + b² − 2ab cos ψ`; inverting, `ψ = acos((a² + b² − p²)/(2ab))`, valid and
//! monotonic for ψ ∈ (0, π). Differentiating `p² = a² + b² − 2ab cos ψ` twice:
//! `ψ̇ = p ṗ /(ab sin ψ)` and `ψ̈ = (p p̈ + ṗ² − ab cos ψ ψ̇²)/(ab sin ψ)`; γ̇ = ψ̇, γ̈ = ψ̈.
//!
//! The dissertation's Appendix A (piston details) is not in the seed text, so the prototype
//! values are chosen here and documented in [`Linkage::prototype`]: a compact "high speed" 12 V
//! linear motor (the paper §3.1.2 names high-speed linear motors with potentiometer feedback).

use serde::{Deserialize, Serialize};

/// The linear-motor linkage driving one leg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Linkage {
    /// Hinge → chassis pin distance a (m).
    pub a: f64,
    /// Hinge → leg pin distance b (m).
    pub b: f64,
    /// Angle between the pin lines with the leg closed, ψc (rad).
    pub psi_closed: f64,
    /// Top piston speed (m/s): limits how fast a leg can retract.
    pub v_max: f64,
    /// Piston acceleration magnitude (m/s²) of the piecewise-constant profile.
    pub accel: f64,
}

impl Linkage {
    /// The values chosen for the prototype (documented reasoning):
    /// a = 0.12 m, b = 0.05 m fit the motor inside a 0.36 m hinge radius; ψc = 40° keeps the
    /// linkage well away from its dead points (ψ = 0, π) for openings up to ~120°; v_max =
    /// 0.2 m/s and 2.5 m/s² are typical of compact high-speed 12 V linear actuators. A 60°
    /// opening is then a 50 mm stroke taking about 0.33 s.
    pub fn prototype() -> Self {
        Self {
            a: 0.12,
            b: 0.05,
            psi_closed: 40f64.to_radians(),
            v_max: 0.2,
            accel: 2.5,
        }
    }

    /// Piston length for opening angle `gamma` (m).
    pub fn length(&self, gamma: f64) -> f64 {
        let (a, b) = (self.a, self.b);
        (a * a + b * b - 2.0 * a * b * (self.psi_closed + gamma).cos()).sqrt()
    }

    /// Leg angle, rate and acceleration from the piston's length `p`, speed and acceleration.
    pub fn leg_motion(&self, p: f64, pd: f64, pdd: f64) -> (f64, f64, f64) {
        let ab = self.a * self.b;
        let c = ((self.a * self.a + self.b * self.b - p * p) / (2.0 * ab)).clamp(-1.0, 1.0);
        let psi = c.acos();
        // sin ψ from cos ψ (ψ ∈ [0, π], so sin ψ ≥ 0): one transcendental call less per leg.
        let s = ((1.0 - c) * (1.0 + c)).sqrt().max(1e-9);
        let psi_d = p * pd / (ab * s);
        let psi_dd = (p * pdd + pd * pd - ab * c * psi_d * psi_d) / (ab * s);
        (psi - self.psi_closed, psi_d, psi_dd)
    }

    /// Validates, naming the field `actuator.linkage.<name>`, for openings up to `max_open`.
    pub fn validate(&self, max_open: f64) -> Result<(), crate::params::ParamError> {
        use crate::params::{check, Rule::Positive};
        check("actuator.linkage.a", self.a, Positive)?;
        check("actuator.linkage.b", self.b, Positive)?;
        check("actuator.linkage.psi_closed", self.psi_closed, Positive)?;
        check("actuator.linkage.v_max", self.v_max, Positive)?;
        check("actuator.linkage.accel", self.accel, Positive)?;
        if self.psi_closed + max_open >= std::f64::consts::PI - 1e-3 {
            return Err(crate::params::ParamError::Invalid {
                field: "actuator.opening_angle".into(),
                reason: "linkage passes its dead point (psi_closed + opening must stay below π)",
                value: max_open,
            });
        }
        Ok(())
    }
}

/// Which time profile the legs follow.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Profile {
    /// Rest-to-rest cubic over `duration` (s).
    Cubic {
        /// Actuation time T (s).
        duration: f64,
    },
    /// Linear-motor piston with piecewise-constant acceleration through a linkage.
    Piston(Linkage),
}

/// Actuator settings shared by the four legs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorConfig {
    /// Time profile.
    pub profile: Profile,
    /// Full opening angle (rad) reached at command 1.
    pub opening_angle: f64,
}

impl ActuatorConfig {
    /// Validates, naming the field.
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        use crate::params::{check, Rule::Positive};
        check("actuator.opening_angle", self.opening_angle, Positive)?;
        match &self.profile {
            Profile::Cubic { duration } => check("actuator.profile.duration", *duration, Positive),
            Profile::Piston(l) => l.validate(self.opening_angle),
        }
    }
}

/// One constant-acceleration phase of a piston move, starting at `t` with `(p, v)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Phase {
    t: f64,
    p: f64,
    v: f64,
    a: f64,
}

/// The active motion segment of one leg.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Segment {
    /// Cubic Hermite from (g0, gd0) at t0 to (g1, 0) at t0 + T, then held.
    Cubic {
        t0: f64,
        t_len: f64,
        g0: f64,
        gd0: f64,
        g1: f64,
    },
    /// Piston phases; after the last phase the piston rests at `p_end`, the leg at `g_end`
    /// (the linkage inverted once here: a resting leg is asked for its angle at every
    /// right-hand-side evaluation).
    Piston {
        phases: Vec<Phase>,
        t_end: f64,
        p_end: f64,
        g_end: f64,
    },
}

/// The actuator of one leg: follows commands, returns (γ, γ̇, γ̈) at any time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegActuator {
    config: ActuatorConfig,
    segment: Segment,
    /// The command (0 closed … 1 open) currently being followed.
    command: f64,
}

impl LegActuator {
    /// An actuator at rest with the leg at command `cmd0` ∈ [0, 1] at time `t0`.
    pub fn new(config: ActuatorConfig, t0: f64, cmd0: f64) -> Self {
        let g = cmd0 * config.opening_angle;
        let segment = match config.profile {
            Profile::Cubic { duration } => Segment::Cubic {
                t0,
                t_len: duration,
                g0: g,
                gd0: 0.0,
                g1: g,
            },
            Profile::Piston(l) => {
                let p_end = l.length(g);
                Segment::Piston {
                    phases: vec![],
                    t_end: t0,
                    p_end,
                    g_end: l.leg_motion(p_end, 0.0, 0.0).0,
                }
            }
        };
        Self {
            config,
            segment,
            command: cmd0,
        }
    }

    /// The command being followed (0 closed … 1 open).
    pub fn command(&self) -> f64 {
        self.command
    }

    /// Starts a move toward `cmd` ∈ [0, 1] (clamped) at time `t` from the current motion.
    pub fn set_command(&mut self, t: f64, cmd: f64) {
        let cmd = cmd.clamp(0.0, 1.0);
        if cmd == self.command {
            return;
        }
        self.command = cmd;
        let target = cmd * self.config.opening_angle;
        self.segment = match self.config.profile {
            Profile::Cubic { duration } => {
                let (g0, gd0, _) = self.motion(t);
                Segment::Cubic {
                    t0: t,
                    t_len: duration,
                    g0,
                    gd0,
                    g1: target,
                }
            }
            Profile::Piston(l) => {
                let (p0, v0, _) = self.piston(t);
                let phases = time_optimal_move(t, p0, v0, l.length(target), l.v_max, l.accel);
                let last = phases.last().copied();
                let (t_end, p_end) = match last {
                    Some(ph) => {
                        let dt = ph.v.abs() / l.accel;
                        (ph.t + dt, ph.p + ph.v * dt + 0.5 * ph.a * dt * dt)
                    }
                    None => (t, p0),
                };
                Segment::Piston {
                    phases,
                    t_end,
                    p_end,
                    g_end: l.leg_motion(p_end, 0.0, 0.0).0,
                }
            }
        };
    }

    /// Piston length, speed, acceleration at `t` (piston profile only; zero otherwise).
    fn piston(&self, t: f64) -> (f64, f64, f64) {
        match &self.segment {
            Segment::Piston {
                phases,
                t_end,
                p_end,
                ..
            } => {
                if t >= *t_end {
                    return (*p_end, 0.0, 0.0);
                }
                match phases.iter().rev().find(|ph| ph.t <= t).or(phases.first()) {
                    Some(ph) => {
                        let dt = t - ph.t;
                        (
                            ph.p + ph.v * dt + 0.5 * ph.a * dt * dt,
                            ph.v + ph.a * dt,
                            ph.a,
                        )
                    }
                    None => (*p_end, 0.0, 0.0),
                }
            }
            Segment::Cubic { .. } => (0.0, 0.0, 0.0),
        }
    }

    /// Leg opening angle γ (rad), γ̇ (rad/s), γ̈ (rad/s²) at time `t`.
    pub fn motion(&self, t: f64) -> (f64, f64, f64) {
        match (&self.segment, &self.config.profile) {
            (
                Segment::Cubic {
                    t0,
                    t_len,
                    g0,
                    gd0,
                    g1,
                },
                _,
            ) => cubic(t - t0, *t_len, *g0, *gd0, *g1),
            (Segment::Piston { t_end, g_end, .. }, _) if t >= *t_end => (*g_end, 0.0, 0.0),
            (Segment::Piston { .. }, Profile::Piston(l)) => {
                let (p, pd, pdd) = self.piston(t);
                l.leg_motion(p, pd, pdd)
            }
            _ => unreachable!("segment kind always matches the profile"),
        }
    }

    /// Times after `t` where γ̈ jumps (phase switches), so an integrator can stop there.
    pub fn next_breakpoint(&self, t: f64) -> Option<f64> {
        match &self.segment {
            Segment::Cubic { t0, t_len, .. } => Some(t0 + t_len).filter(|&b| b > t),
            Segment::Piston { phases, t_end, .. } => phases
                .iter()
                .map(|ph| ph.t)
                .chain(std::iter::once(*t_end))
                .find(|&b| b > t),
        }
    }

    /// The leg has reached its commanded angle and is at rest at `t`.
    pub fn settled(&self, t: f64) -> bool {
        self.next_breakpoint(t).is_none()
    }
}

/// Cubic Hermite from (g0, gd0) to (g1, 0) over `len`, held after; `tau` time since start.
fn cubic(tau: f64, len: f64, g0: f64, gd0: f64, g1: f64) -> (f64, f64, f64) {
    if tau >= len {
        return (g1, 0.0, 0.0);
    }
    let s = tau.max(0.0) / len;
    let m0 = gd0 * len; // initial slope in s
    let d = g1 - g0;
    // h(s) = g0 + m0 s + (3d − 2m0) s² + (m0 − 2d) s³
    let (c2, c3) = (3.0 * d - 2.0 * m0, m0 - 2.0 * d);
    let g = g0 + m0 * s + c2 * s * s + c3 * s * s * s;
    let gd = (m0 + 2.0 * c2 * s + 3.0 * c3 * s * s) / len;
    let gdd = (2.0 * c2 + 6.0 * c3 * s) / (len * len);
    (g, gd, gdd)
}

/// Time-optimal move of a double integrator from (p0, v0) at `t0` to rest at `p1`, with
/// |v| ≤ v_max and |a| = `acc`: brake first if needed, then accelerate, cruise, decelerate.
fn time_optimal_move(t0: f64, p0: f64, v0: f64, p1: f64, v_max: f64, acc: f64) -> Vec<Phase> {
    let mut phases = Vec::new();
    let (mut t, mut p, mut v) = (t0, p0, v0);
    let d = p1 - p;
    let stop_dist = v * v.abs() / (2.0 * acc); // signed distance to stop from v
    let overshoots = (d >= 0.0 && stop_dist > d) || (d < 0.0 && stop_dist < d);
    if v != 0.0 && (v * d < 0.0 || overshoots) {
        // Brake to rest first, then do a rest-to-rest move from where the piston stops.
        let a = -v.signum() * acc;
        let dt = v.abs() / acc;
        phases.push(Phase { t, p, v, a });
        p += v * dt + 0.5 * a * dt * dt;
        t += dt;
        v = 0.0;
    }
    let d = p1 - p;
    if d == 0.0 {
        return phases;
    }
    let s = d.signum();
    let u0 = (s * v).min(v_max);
    // peak speed of a triangular move: u² = acc·|d| + u0²/2
    let u_peak = (acc * d.abs() + 0.5 * u0 * u0).sqrt();
    let u_top = u_peak.min(v_max);
    let t_acc = (u_top - u0) / acc;
    let d_acc = (u_top * u_top - u0 * u0) / (2.0 * acc);
    let d_dec = u_top * u_top / (2.0 * acc);
    let d_cruise = (d.abs() - d_acc - d_dec).max(0.0);
    phases.push(Phase {
        t,
        p,
        v: s * u0,
        a: s * acc,
    });
    t += t_acc;
    p += s * d_acc;
    if d_cruise > 0.0 {
        phases.push(Phase {
            t,
            p,
            v: s * u_top,
            a: 0.0,
        });
        t += d_cruise / u_top;
        p += s * d_cruise;
    }
    phases.push(Phase {
        t,
        p,
        v: s * u_top,
        a: -s * acc,
    });
    phases
}
