//! Failure monitors: slip, ground interference, stall. Each is a latched flag with the time it
//! first happened; all three are located in time by event functions, never by sampling.
//!
//! * **Slip** — the no-slip model is valid while `|F_fr| < mu_s·F_N`. The ratio
//!   `|F_fr|/(mu_s |F_N|)` is reported continuously (∞ if `F_N ≤ 0`, lift-off); the event
//!   `g = |F_fr| − mu_s·F_N` rising through 0 latches the flag.
//! * **Ground interference** — leg j's closed rim spans a chassis-angle interval
//!   ([`Geometry::leg_span_chassis`]); the contact point is at chassis angle `π/2 − θ`. Rolling
//!   onto that span while the leg is not closed (γ_j > `interference_tol`) means rolling over an
//!   open leg. Events at `θ = π/2 − s (mod 2π)` for each span boundary s (`g = sin((θ − θ_s)/2)`,
//!   zero once per revolution; one per hinge, as neighbouring spans share it) check the leg on entry; the driver also checks when a leg is
//!   commanded open while the contact is on its span.
//! * **Stall** — while the controller actuates, the rover must keep rolling in its direction d.
//!   Two events detect that it does not: (1) after some forward progress, the speed in the
//!   rolling direction `d·θ̇` falls to [`REST_SPEED`] — rolling stopped (the rover comes to rest,
//!   or starts to roll back or rock) because the next leg cannot contribute (a rover that rolls
//!   on never comes to rest). The threshold is a speed, not zero, because a rover coming to rest
//!   under the smoothed rolling resistance approaches θ̇ = 0 exponentially: whether θ̇ then dips
//!   through zero is integrator round-off (±1e-12 rad/s), which would make the verdict depend
//!   on the step sizes; (2) creeping: the progress
//!   angle `u = d·θ` must gain `stall_progress` within `stall_time` (an event
//!   `g = u − (u_ref + stall_progress)` moves the reference; the driver stops at the deadline
//!   `t_ref + stall_time`).

use super::geometry::Geometry;
use crate::integrate::Direction;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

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
}

impl Default for MonitorConfig {
    /// 1° leg tolerance; creeping: less than a quarter turn (the next leg's turn) of progress
    /// in 10 s of actuation, far slower than any rolling the prototype showed.
    fn default() -> Self {
        Self {
            interference_tol: 1f64.to_radians(),
            stall_progress: FRAC_PI_2,
            stall_time: 10.0,
        }
    }
}

impl MonitorConfig {
    /// Validates, naming the field `monitor.<name>`.
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        use crate::params::{check, Rule::Positive};
        check("monitor.interference_tol", self.interference_tol, Positive)?;
        check("monitor.stall_progress", self.stall_progress, Positive)?;
        check("monitor.stall_time", self.stall_time, Positive)
    }
}

/// A flag that latches, with the time it was first raised (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Latch {
    /// Time of the first occurrence, if any (s).
    pub first: Option<f64>,
}

impl Latch {
    /// Raises the flag at `t` (keeps the first time).
    pub fn raise(&mut self, t: f64) {
        self.first.get_or_insert(t);
    }
    /// The flag is raised.
    pub fn on(&self) -> bool {
        self.first.is_some()
    }
}

/// The three monitors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Monitors {
    cfg: MonitorConfig,
    /// `(sin, cos)` of half of each chassis angle θ_s at which the contact passes a hinge, i.e.
    /// a span boundary, so the boundary events need one `sin_cos` of θ/2 per evaluation instead
    /// of four sines.
    half_boundaries: [(f64, f64); 4],
    /// Spans (chassis angle) of the legs.
    spans: [(f64, f64); 4],
    /// Slip latched.
    pub slip: Latch,
    /// Ground interference latched.
    pub interference: Latch,
    /// Stall latched.
    pub stall: Latch,
    /// Stall watch: `Some((u_ref, t_ref))` while actuating.
    progress: Option<(f64, f64)>,
    /// Progress angle when the stall watch was armed (rad).
    armed_u: f64,
}

/// Forward progress (rad) the rover must have made since actuation started before a speed
/// reversal counts as a stall. A rover at rest jitters around θ̇ = 0 (by ~1e-13 rad/s in the
/// penalty-contact model), and the first leg's reaction may rock it back slightly; neither is
/// "rolling stopped", which needs rolling first.
const REVERSAL_MIN_PROGRESS: f64 = 1e-3;

/// Index of the first monitor event after the controller's.
pub const SLIP_EVENT: usize = 8;
/// Speed in the rolling direction below which rolling has stopped (rad/s): far above the
/// integrators' round-off at rest (~1e-12 rad/s, 1e-13 in the penalty-contact model), far below
/// any rolling (1 µm/s at the rim of a 0.4 m wheel is 2.5e-6 rad/s).
pub const REST_SPEED: f64 = 1e-6;

/// Index of the stall-progress event.
pub const PROGRESS_EVENT: usize = 9;
/// Index of the stall-reversal event (speed in the rolling direction falls to [`REST_SPEED`]).
pub const REVERSAL_EVENT: usize = 10;
/// Index of the first interference-boundary event (one per hinge: every span boundary is a
/// hinge, shared by two legs, so one event per hinge keeps coincident events apart).
pub const SPAN_EVENTS: usize = 11;
/// Number of monitor events.
pub const COUNT: usize = 7;

impl Monitors {
    /// Monitors for the rover `geom`.
    pub fn new(cfg: MonitorConfig, geom: &Geometry) -> Self {
        let spans: [(f64, f64); 4] = std::array::from_fn(|j| geom.leg_span_chassis(j));
        let boundaries: [f64; 4] =
            std::array::from_fn(|j| FRAC_PI_2 - geom.hinge[j].y.atan2(geom.hinge[j].x));
        Self {
            cfg,
            half_boundaries: boundaries.map(|b| (0.5 * b).sin_cos()),
            spans,
            slip: Latch::default(),
            interference: Latch::default(),
            stall: Latch::default(),
            progress: None,
            armed_u: 0.0,
        }
    }

    /// Thresholds.
    pub fn config(&self) -> &MonitorConfig {
        &self.cfg
    }

    /// The contact point lies on leg j's span at chassis angle θ.
    pub fn contact_on_leg(&self, j: usize, theta: f64) -> bool {
        let (s0, s1) = self.spans[j];
        let psi = (FRAC_PI_2 - theta - s0).rem_euclid(std::f64::consts::TAU);
        psi <= s1 - s0
    }

    /// Slip ratio `|F_fr|/(mu_s |F_N|)` (∞ on lift-off).
    pub fn slip_ratio(f_n: f64, f_fr: f64, mu_s: f64) -> f64 {
        if f_n <= 0.0 {
            f64::INFINITY
        } else {
            f_fr.abs() / (mu_s * f_n)
        }
    }

    /// Monitor event values into `g` (length [`COUNT`]), indices relative to [`SLIP_EVENT`].
    /// `u` is the progress angle and `du` = d·θ̇ the speed in the rolling direction.
    #[allow(clippy::too_many_arguments)]
    pub fn event_values(
        &self,
        u: f64,
        du: f64,
        theta: f64,
        f_n: f64,
        f_fr: f64,
        mu_s: f64,
        g: &mut [f64],
    ) {
        g[0] = f_fr.abs() - mu_s * f_n;
        (g[1], g[2]) = match self.progress {
            Some((u_ref, _)) => (u - (u_ref + self.cfg.stall_progress), du - REST_SPEED),
            None => (-1.0, 1.0),
        };
        // sin((θ − θ_s)/2) = sin(θ/2) cos(θ_s/2) − cos(θ/2) sin(θ_s/2)
        let (s, c) = (0.5 * theta).sin_cos();
        for (k, (sb, cb)) in self.half_boundaries.iter().enumerate() {
            g[3 + k] = s * cb - c * sb;
        }
    }

    /// Direction of monitor event `i` (relative index).
    pub fn event_direction(i: usize) -> Direction {
        match i {
            0 | 1 => Direction::Rising,
            2 => Direction::Falling,
            _ => Direction::Either,
        }
    }

    /// Handles monitor event `i` (relative index) at time `t`, chassis angle θ, rate θ̇, progress
    /// u and the current leg angles.
    pub fn on_event(&mut self, i: usize, t: f64, theta: f64, omega: f64, u: f64, gamma: &[f64; 4]) {
        match i {
            0 => self.slip.raise(t),
            1 => {
                if self.progress.is_some() {
                    self.progress = Some((u, t));
                }
            }
            2 => {
                if self.progress.is_some() && u > self.armed_u + REVERSAL_MIN_PROGRESS {
                    self.stall.raise(t);
                }
            }
            _ => {
                // A hinge passes the contact: check the leg whose span the contact enters (a
                // little further along the motion).
                let ahead = theta + 1e-9 * omega.signum();
                self.check_now(t, ahead, gamma);
            }
        }
    }

    /// A leg was commanded open at `t`: if the contact is on its span it will dig in.
    pub fn on_leg_opened(&mut self, j: usize, t: f64, theta: f64) {
        if self.contact_on_leg(j, theta) {
            self.interference.raise(t);
        }
    }

    /// Checks every leg now (e.g. at the start of a run).
    pub fn check_now(&mut self, t: f64, theta: f64, gamma: &[f64; 4]) {
        for (j, &g) in gamma.iter().enumerate() {
            if g > self.cfg.interference_tol && self.contact_on_leg(j, theta) {
                self.interference.raise(t);
            }
        }
    }

    /// Arms (actuation started at progress `u`, time `t`) or disarms the stall watch.
    pub fn watch_progress(&mut self, armed: bool, u: f64, t: f64) {
        self.progress = armed.then_some((u, t));
        self.armed_u = u;
    }

    /// Time by which progress must be made (s), if watching.
    pub fn stall_deadline(&self) -> Option<f64> {
        self.progress.map(|(_, t_ref)| t_ref + self.cfg.stall_time)
    }

    /// Latches a stall if the deadline has passed at `t`.
    pub fn check_stall(&mut self, t: f64) {
        if let Some(d) = self.stall_deadline() {
            if t >= d {
                self.stall.raise(t);
                // keep watching from here so the flag reflects the first time only
                if let Some((u, _)) = self.progress {
                    self.progress = Some((u, t));
                }
            }
        }
    }
}
