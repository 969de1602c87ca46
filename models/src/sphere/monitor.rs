//! Failure monitors of the sphere: ground interference, stall, lift-off, slip. Each is a latched
//! flag with the time it first happened ([`Latch`], the cylinder's), located in time by event
//! functions of the driver, never by sampling.
//!
//! * **Ground interference** — a leg that is not closed (γ_j > `interference_tol`) touches the
//!   terrain: either the contact point lies on its closed patch ([`Geometry::patch_margin`] > 0:
//!   the sphere rolls onto, or tips onto, an open leg) or a point of its outline reaches the
//!   terrain plane (clearance `R + n·p ≤ 0`: an open leg swings into the ground).
//! * **Stall** — while a gait actuates, the progress angle `u` (contact azimuth turned, rad)
//!   must gain `stall_progress` within `stall_time` (the cylinder's creeping rule), and after
//!   some progress the sphere must not roll back by more than `stall_rollback` from where its
//!   rolling rate reversed (the cylinder latches at the reversal itself; the sphere's
//!   end-over-end gait rocks back by a few centimetres between two pairs and rolls on, which
//!   is not rolling stopped).
//! * **Lift-off** — the normal force falls to zero: the single-contact model no longer holds
//!   (the sphere would leave the ground). Reported; the driver keeps the contact constraint.
//! * **Slip** — the first time the no-slip friction reached `mu_s F_N` (the driver then switches
//!   to the slip equations; the flag says the run slipped at least once).

use crate::cylinder::monitor::Latch;
use serde::{Deserialize, Serialize};

/// Monitor thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonitorConfig {
    /// Opening angle above which a leg counts as not closed (rad).
    pub interference_tol: f64,
    /// Progress the rover must make within `stall_time` while actuating (rad).
    pub stall_progress: f64,
    /// Time allowed for that progress (s).
    pub stall_time: f64,
    /// Contact-point speed below which slipping ends (m/s).
    pub stick_speed: f64,
    /// Roll-back after a rate reversal that counts as a stall (rad).
    pub stall_rollback: f64,
}

impl Default for MonitorConfig {
    /// 1° leg tolerance; a quarter turn of progress in 10 s (the cylinder's stall rule);
    /// slipping ends below 1 mm/s; a roll-back of 0.1 rad (5 cm on the 1 m sphere) is a stall.
    fn default() -> Self {
        Self {
            interference_tol: 1f64.to_radians(),
            stall_progress: std::f64::consts::FRAC_PI_2,
            stall_time: 10.0,
            stick_speed: 1e-3,
            stall_rollback: 0.1,
        }
    }
}

impl MonitorConfig {
    /// Validates, naming the field `monitor.<name>`.
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        use crate::params::{check, Rule::Positive};
        check("monitor.interference_tol", self.interference_tol, Positive)?;
        check("monitor.stall_progress", self.stall_progress, Positive)?;
        check("monitor.stall_time", self.stall_time, Positive)?;
        check("monitor.stick_speed", self.stick_speed, Positive)?;
        check("monitor.stall_rollback", self.stall_rollback, Positive)
    }
}

/// Forward progress (rad) needed since actuation began before a rate reversal counts as a
/// stall (the cylinder's rule: a rover at rest or rocking back under the first leg has not
/// stalled).
pub const REVERSAL_MIN_PROGRESS: f64 = 1e-3;

/// The latched monitors and the stall watch.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Monitors {
    /// Ground interference latched (with the leg, 1-based).
    pub interference: Latch,
    /// The first leg that interfered (1-based).
    pub interference_leg: Option<usize>,
    /// Stall latched.
    pub stall: Latch,
    /// Lift-off latched.
    pub lift_off: Latch,
    /// Slip latched (first onset).
    pub slip: Latch,
    /// Number of slip phases begun.
    pub slip_phases: u32,
    /// Stall watch `(u_ref, t_ref)` while actuating.
    progress: Option<(f64, f64)>,
    /// Progress angle when the watch was armed (rad).
    armed_u: f64,
    /// Progress angle at which the rolling rate last reversed (rad), until progress resumes.
    reversed_at: Option<f64>,
}

impl Monitors {
    /// Arms (actuation started at progress `u`, time `t`) or disarms the stall watch.
    pub fn watch_progress(&mut self, armed: bool, u: f64, t: f64) {
        self.progress = armed.then_some((u, t));
        self.armed_u = u;
        self.reversed_at = None;
    }

    /// The stall event values: progress `u − (u_ref + Δu)` (rising), rate `u̇` (falling),
    /// roll-back `u_rev − Δ_back − u` (rising).
    pub fn stall_values(&self, cfg: &MonitorConfig, u: f64, du: f64) -> [f64; 3] {
        match self.progress {
            Some((u_ref, _)) => [
                u - (u_ref + cfg.stall_progress),
                du,
                self.reversed_at
                    .map_or(-1.0, |u_rev| u_rev - cfg.stall_rollback - u),
            ],
            None => [-1.0, 1.0, -1.0],
        }
    }

    /// The progress event fired: move the reference.
    pub fn on_progress(&mut self, u: f64, t: f64) {
        if self.progress.is_some() {
            self.progress = Some((u, t));
            self.reversed_at = None;
        }
    }

    /// The rolling rate reversed at progress `u` (after some progress: watch the roll-back).
    pub fn on_reversal(&mut self, u: f64) {
        if self.progress.is_some() && u > self.armed_u + REVERSAL_MIN_PROGRESS {
            self.reversed_at = Some(u);
        }
    }

    /// The rolling rate turned forward again at progress `u`: a reversal that did not roll back
    /// far enough is forgotten.
    pub fn on_forward(&mut self) {
        self.reversed_at = None;
    }

    /// Whether a reversal is pending (the roll-back watch runs).
    pub fn reversal_pending(&self) -> bool {
        self.reversed_at.is_some()
    }

    /// The sphere rolled back too far after a reversal.
    pub fn on_rollback(&mut self, t: f64) {
        if self.reversed_at.is_some() {
            self.stall.raise(t);
            self.reversed_at = None;
        }
    }

    /// Time by which progress must be made (s), if watching.
    pub fn stall_deadline(&self, cfg: &MonitorConfig) -> Option<f64> {
        self.progress.map(|(_, t_ref)| t_ref + cfg.stall_time)
    }

    /// Latches a stall if the deadline has passed at `t`.
    pub fn check_stall(&mut self, cfg: &MonitorConfig, t: f64) {
        if let Some(d) = self.stall_deadline(cfg) {
            if t >= d {
                self.stall.raise(t);
                if let Some((u, _)) = self.progress {
                    self.progress = Some((u, t));
                }
            }
        }
    }

    /// Leg j (0-based) touched the terrain at `t`.
    pub fn on_interference(&mut self, j: usize, t: f64) {
        if !self.interference.on() {
            self.interference_leg = Some(j + 1);
        }
        self.interference.raise(t);
    }
}
