//! Gaits: which legs the built-in controller opens and when (dissertation §4.3.1-4.3.2).
//!
//! Both built-in gaits are the cylinder's event-driven window controller
//! ([`crate::controller::Controller`]) run on the sphere: a gait chooses a chassis axis `a` it
//! rolls about (forward = a positive turn about `a`) and actuation **groups** (a mirror pair of
//! legs, or nothing) placed every 90° around `a`. The progress angle is `u = −φ`, φ the
//! unwrapped azimuth of the contact point about `a` (state [`super::dynamics::AZIM`]), which
//! decreases as the sphere rolls forward. Group g sits at azimuth `ψ_g = g·90°` in the plane
//! `(e1, e2)` of the gait (`e1 × e2 = a`); its angle ahead of the contact is `δ_g = φ − ψ_g`
//! (δ = 90°: the group's centre-of-mass shift points horizontally forward; δ = 180°: straight
//! up). A group opens when δ falls through the open angle δ_O and closes at `δ_O − R`; in the
//! controller's terms `u_O1 = −δ_O` and the groups are the controller's legs 1-4 in order, each
//! a quarter turn later than the one before (σ = 1, direction +1).
//!
//! **Dynamic ranges in 3-D**: the cylinder's rule moves a leg's close angle toward its open angle
//! linearly with the speed, updated at controller events. Here the same idea is applied
//! continuously: an open group is retracted as soon as the angle still to roll before its
//! static close angle is less than the angle the sphere rolls while a leg retracts,
//! `(u_C − u) − |u̇|·T_r ≤ 0` (one located event per group; T_r the actuator's time to close a
//! fully open leg), so its legs are closed by the time they come round to the ground whatever
//! the sphere did since the group opened. Whether they are is not assumed: the
//! ground-interference monitor checks every leg's outline against the terrain. And because the
//! angles assume the sphere upright on its rolling circle, a second rule watches the real
//! geometry while the gait steers or the sphere leans (its gait axis more than 0.5° out of the
//! terrain plane, as after a turn): a leg the gait holds open whose outline comes within a guard
//! distance of the terrain (the distance its tip moves while the leg folds in) retracts its
//! group at once — this is what keeps a sphere leaning in a turn from touching the ground with
//! a leg. (Straight gaits stay upright and keep their windows alone: the guard there would
//! close legs early and cost a quarter of case II's speed.)
//!
//! * **End-over-end** ([`GaitKind::EndOverEnd`]): `a = y_B`, `(e1, e2) = (z_B, x_B)`. The pair
//!   (1,5) shifts the centre of mass along `+x_B` (group 1, ψ = 90°) and (3,7) along `−x_B`
//!   (group 3, ψ = 270°); groups 0 and 2 (shifts along `±z_B`, which no mirror pair makes) are
//!   empty. The chassis tumbles over its diameter `x_B`, the contact running over legs 5, 1, 3, 7
//!   and across the band twice per turn. The pairs (2,8) and (4,6) shift along `±y_B` (the
//!   rolling axis) and stay closed: using them would push the sphere sideways.
//! * **On the chassis** ([`GaitKind::OnChassis`]): `a = z_B`, `(e1, e2) = (x_B, y_B)`; the four
//!   pairs (1,5), (2,8), (3,7), (4,6) at ψ = 0°, 90°, 180°, 270°, the two legs of a pair on either
//!   side of the chassis moving symmetrically. The contact stays on the chassis band, as in the
//!   cylinder's plane.
//! * **External** ([`GaitKind::External`]): no built-in gait; legs follow their commands.
//!
//! While a built-in gait runs, a leg's command input still opens it (steering by single legs
//! on top of the gait): the effective command is the larger of the two.

use super::geometry::{CHASSIS_PAIRS, PAIRS, V3};
use crate::controller::{Action, Controller, ControllerConfig};
use serde::{Deserialize, Serialize};

/// Azimuth of the first group in the gait plane (rad): the groups sit at 45°, 135°, 225°, 315°.
pub const GROUP0_AZIMUTH: f64 = std::f64::consts::FRAC_PI_4;

/// Which built-in gait runs while `actuate` is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum GaitKind {
    /// Legs follow their commands only (FMU `gait = 0`).
    #[default]
    External,
    /// End-over-end actuated rolling with the pairs (1,5) and (3,7) (`gait = 1`).
    EndOverEnd,
    /// Actuated rolling on the chassis with the four pairs (`gait = 2`).
    OnChassis,
}

impl GaitKind {
    /// The FMU code (0, 1, 2).
    pub fn code(self) -> i32 {
        match self {
            GaitKind::External => 0,
            GaitKind::EndOverEnd => 1,
            GaitKind::OnChassis => 2,
        }
    }

    /// From the FMU code.
    pub fn from_code(code: i32) -> Option<Self> {
        match code {
            0 => Some(GaitKind::External),
            1 => Some(GaitKind::EndOverEnd),
            2 => Some(GaitKind::OnChassis),
            _ => None,
        }
    }

    /// The right-handed chassis axes `(e1, e2, a)`: the sphere rolls about `a`, and the contact
    /// azimuth is measured in the `(e1, e2)` plane.
    pub fn axes(self) -> [V3; 3] {
        match self {
            GaitKind::EndOverEnd => [V3::z(), V3::x(), V3::y()],
            GaitKind::OnChassis | GaitKind::External => [V3::x(), V3::y(), V3::z()],
        }
    }

    /// The legs (0-based) of the groups at azimuths 45°, 135°, 225°, 315° of the gait plane.
    pub fn groups(self) -> [Option<(usize, usize)>; 4] {
        match self {
            // (e1, e2) = (z_B, x_B): (1,5) at (+x, +z) is 45°, (4,6) at (+x, −z) 135°, …
            GaitKind::EndOverEnd => [PAIRS[0], PAIRS[3], PAIRS[2], PAIRS[1]].map(Some),
            GaitKind::OnChassis => CHASSIS_PAIRS.map(Some),
            GaitKind::External => [None; 4],
        }
    }
}

/// One window: a group opens when it is `open` ahead of the contact and closes at `close`
/// (at rest; with dynamic ranges the close angle moves toward `open` with the rolling rate).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Open angle δ_O (rad).
    pub open: f64,
    /// Close angle at rest δ_C (rad), below `open`.
    pub close: f64,
}

impl Window {
    fn validate(&self, name: &str) -> Result<(), crate::params::ParamError> {
        use crate::params::{check, ParamError, Rule::*};
        check(&format!("gait.{name}.open"), self.open, Finite)?;
        check(&format!("gait.{name}.close"), self.close, Finite)?;
        if self.close >= self.open {
            return Err(ParamError::Invalid {
                field: format!("gait.{name}.close"),
                reason: "must be below the open angle",
                value: self.close,
            });
        }
        Ok(())
    }

    fn controller(&self) -> ControllerConfig {
        ControllerConfig {
            open_angle: -(self.open + GROUP0_AZIMUTH),
            range: self.open - self.close,
            // the sphere's dynamic rule is continuous (retract events), the windows static
            dynamic: false,
            omega_limit: 1.0,
            direction: 1.0,
        }
    }
}

/// Window settings of the built-in gaits (angles of a group ahead of the contact, rad).
///
/// End-over-end has two kinds of groups: the **lead** pairs (1,5) and (3,7), whose shift has a
/// large component along the rolling direction whenever the chassis plane is near horizontal,
/// and the **follow** pairs (4,6) and (2,8), which help only just before the lead pair of their
/// side has rolled over them; each kind has its own window. On the chassis all four pairs use
/// the `chassis` window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaitSetting {
    /// End-over-end, pairs (1,5) and (3,7).
    pub lead: Window,
    /// End-over-end, pairs (4,6) and (2,8).
    pub follow: Window,
    /// On the chassis, all four pairs.
    pub chassis: Window,
    /// On the chassis while steering: a pair in this window (behind the top, reaching into its
    /// `chassis` window, so the steering leg stays open until its pair closes) opens its leg on
    /// the side to turn toward. Far from the ground: no retract rule.
    pub steer: Window,
    /// Dynamic ranges: an open group retracts early enough to be closed at its close angle
    /// (the angle rolled during one retraction ahead of it).
    pub dynamic: bool,
}

impl GaitSetting {
    /// Validates, naming the field `gait.<name>`.
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        self.lead.validate("lead")?;
        self.follow.validate("follow")?;
        self.steer.validate("steer")?;
        self.chassis.validate("chassis")
    }
}

/// A running built-in gait: one or two window controllers, each over four group slots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gait {
    kind: GaitKind,
    controllers: [Controller; 2],
    slots: [[Option<(usize, usize)>; 4]; 2],
    /// The controller opens legs only while steering (on the chassis: the steer window).
    steer_only: [bool; 2],
    /// Retraction time T_r (s); 0 without dynamic ranges.
    retract_time: f64,
}

/// Gait events per controller: its window events, then one retract event per group.
const PER: usize = Controller::EVENTS + 4;

/// Number of gait event functions.
pub const EVENTS: usize = 2 * PER;

impl Gait {
    /// A gait of `kind` with `setting`; legs retract in `retract_time` s (inactive until
    /// started).
    pub fn new(kind: GaitKind, setting: &GaitSetting, retract_time: f64) -> Self {
        let groups = kind.groups();
        let (windows, slots) = match kind {
            GaitKind::EndOverEnd => (
                [setting.lead, setting.follow],
                [
                    [groups[0], None, groups[2], None],
                    [None, groups[1], None, groups[3]],
                ],
            ),
            GaitKind::OnChassis => ([setting.chassis, setting.steer], [groups, groups]),
            GaitKind::External => ([setting.chassis, setting.chassis], [[None; 4]; 2]),
        };
        Self {
            kind,
            controllers: windows.map(|w| Controller::new(w.controller(), 1.0)),
            slots,
            steer_only: [false, kind == GaitKind::OnChassis],
            retract_time: if setting.dynamic {
                retract_time.max(0.0)
            } else {
                0.0
            },
        }
    }

    /// Which gait.
    pub fn kind(&self) -> GaitKind {
        self.kind
    }

    /// The window controllers.
    pub fn controllers(&self) -> &[Controller; 2] {
        &self.controllers
    }

    /// The gait is actuating.
    pub fn active(&self) -> bool {
        self.controllers[0].active()
    }

    fn used(&self, c: usize) -> bool {
        self.slots[c].iter().any(Option::is_some)
    }

    /// Starts at contact azimuth `phi` (rad) and rolling rate `rate` (rad/s).
    pub fn start(&mut self, phi: f64, rate: f64) {
        for c in 0..2 {
            if self.used(c) {
                self.controllers[c].start(-phi, rate);
            }
        }
        self.retract_late(-phi, rate);
    }

    /// Stops; every group is commanded closed.
    pub fn stop(&mut self) {
        for c in &mut self.controllers {
            c.stop();
        }
    }

    /// Which legs the gait holds open now, steering toward `steer` (+1 the left of the
    /// direction of travel, −1 the right, 0 straight). A steering leg is the leg of a pair whose
    /// opening moves the centre of mass toward that side (by the sign of its lateral shift
    /// `lateral[j]`, m along the gait axis, which points left); the sphere leans and turns that
    /// way like a wheel. On the chassis the steering legs open in the `steer` window, behind the
    /// top, where they also slow the sphere (a slower sphere turns faster for the same lean),
    /// and the pairs go on driving in theirs; end-over-end, each pair opens only its steering
    /// leg.
    pub fn leg_commands(&self, steer: i32, lateral: &[f64; 8]) -> [bool; 8] {
        let mut open = [false; 8];
        let side = |j: usize| lateral[j] * f64::from(steer) > 0.0;
        for (c, ctrl) in self.controllers.iter().enumerate() {
            for (g, on) in ctrl.commands().iter().enumerate() {
                let (true, Some((a, b))) = (*on, self.slots[c][g]) else {
                    continue;
                };
                let single = steer != 0 && (side(a) || side(b));
                if self.steer_only[c] || single {
                    if single {
                        open[if side(a) { a } else { b }] = true;
                    }
                } else {
                    open[a] = true;
                    open[b] = true;
                }
            }
        }
        open
    }

    /// Event values at contact azimuth `phi` and rolling rate `rate` into `g` (length
    /// [`EVENTS`]).
    pub fn event_values(&self, phi: f64, rate: f64, g: &mut [f64]) {
        let n = Controller::EVENTS;
        let u = -phi;
        for (c, ctrl) in self.controllers.iter().enumerate() {
            let gc = &mut g[c * PER..(c + 1) * PER];
            ctrl.event_values(u, &mut gc[..n]);
            let open = ctrl.commands();
            for k in 0..4 {
                gc[n + k] = if open[k] && self.retract_time > 0.0 && !self.steer_only[c] {
                    (ctrl.close_angle(k) - u) - rate.abs() * self.retract_time
                } else {
                    1.0
                };
            }
        }
    }

    /// Direction of event `i`.
    pub fn event_direction(&self, i: usize) -> crate::integrate::Direction {
        let (c, k) = (i / PER, i % PER);
        if k < Controller::EVENTS {
            self.controllers[c].event_direction(k)
        } else {
            crate::integrate::Direction::Falling
        }
    }

    /// Handles event `i` at `(φ, rate)`, then any thresholds reached at the same time.
    pub fn on_event(&mut self, i: usize, phi: f64, rate: f64) {
        let (c, k) = (i / PER, i % PER);
        let u = -phi;
        let ctrl = &mut self.controllers[c];
        // a retract event closes the group as its close angle would
        let index = if k < Controller::EVENTS {
            k
        } else {
            2 * (k - Controller::EVENTS) + 1
        };
        let mut actions: Vec<Action> = ctrl.on_event(index, u, rate);
        actions.extend(ctrl.catch_up(u, rate));
        self.retract_late(u, rate);
    }

    /// Retracts the open group (of any controller) that holds leg `j` (0-based): its outline
    /// came within the guard distance of the terrain.
    pub fn retract_leg(&mut self, j: usize, phi: f64, rate: f64) {
        let u = -phi;
        for (c, ctrl) in self.controllers.iter_mut().enumerate() {
            for (k, slot) in self.slots[c].iter().enumerate() {
                let holds = slot.is_some_and(|(a, b)| a == j || b == j);
                if holds && ctrl.commands()[k] {
                    ctrl.on_event(2 * k + 1, u, rate);
                }
            }
        }
    }

    /// Closes every open group that can no longer retract in time (its retract event can only
    /// fire on a crossing, so a group opened when it is already too late is closed here, and
    /// one that has only just opened never moves out).
    fn retract_late(&mut self, u: f64, rate: f64) {
        if self.retract_time <= 0.0 {
            return;
        }
        for (ctrl, _) in self
            .controllers
            .iter_mut()
            .zip(self.steer_only)
            .filter(|(_, steer)| !steer)
        {
            for k in 0..4 {
                let late = (ctrl.close_angle(k) - u) - rate.abs() * self.retract_time <= 0.0;
                if ctrl.commands()[k] && late {
                    ctrl.on_event(2 * k + 1, u, rate);
                }
            }
        }
    }
}
