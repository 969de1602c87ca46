//! The event-driven leg controller of actuated rolling (paper §2.5, Fig. 7).
//!
//! # Ranges of operation
//!
//! The controller works in the *progress angle* `u = d·θ` (d = +1 rolling toward +x, −1
//! toward −x), so one setting serves both directions: for the mirror-image rover rolling the
//! other way it produces exactly the mirrored motion. Leg j opens when `u` rises through its open
//! angle `u_Oj` and closes when `u` rises through its close angle `u_Cj`; the open angles are
//! phased by a quarter turn, `u_Oj = u_O1 + (j − 1)·δ + 2πk`, with `δ = −σ·d·90°` so that the legs
//! take turns in the order in which they come round to the same place (4, 3, 2, 1 for the
//! prototype rolling toward +x: hinge j+1 sits 90° further round, so it gets there a quarter turn
//! earlier; σ is the leg-turn sign of the geometry, −1 for the mirror image whose hinges run the
//! other way). Each revolution moves the
//! window on by 2π.
//!
//! * Static ranges: `u_Cj = u_Oj + R` with a fixed range R.
//! * Dynamic ranges: `u_Cj = u_Oj + R·max(0, 1 − |θ̇|/Ω_L)`: the close angle moves linearly
//!   toward the open angle as the speed grows and reaches it at the limiting speed Ω_L (a leg
//!   with a zero range does not open). At every event the ranges of all legs except the one the
//!   event belonged to are recomputed from the current speed (this avoids jitter, paper §2.5); an
//!   open leg whose new close angle is already behind it closes at once.
//! * Rolling back (u falling) through the open angle of an open leg closes it: the leg is only
//!   ever open inside its window, as a position-based controller on the prototype would do.
//!
//! Events are located by the integrator: [`Controller::event_values`] gives `g = u − u_target`
//! for each leg's open and close angle and [`Controller::event_direction`] which sign change
//! counts; the driver calls [`Controller::on_event`] at the located time.

use crate::integrate::Direction;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, TAU};

/// Controller settings (one setting serves all prototype cases; see the tests).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Open angle of leg 1, u_O1 (rad of progress angle; later windows add 2π).
    pub open_angle: f64,
    /// Range of operation R = u_C − u_O at rest (rad), > 0.
    pub range: f64,
    /// Use dynamic ranges (else static).
    pub dynamic: bool,
    /// Limiting speed Ω_L of dynamic ranges (rad/s), > 0.
    pub omega_limit: f64,
    /// Rolling direction d: +1 toward +x, −1 toward −x.
    pub direction: f64,
}

impl ControllerConfig {
    /// Validates, naming the field `controller.<name>`.
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        use crate::params::{check, ParamError, Rule::*};
        check("controller.open_angle", self.open_angle, Finite)?;
        check("controller.range", self.range, Positive)?;
        check("controller.omega_limit", self.omega_limit, Positive)?;
        if self.direction != 1.0 && self.direction != -1.0 {
            return Err(ParamError::Invalid {
                field: "controller.direction".into(),
                reason: "must be +1 or -1",
                value: self.direction,
            });
        }
        Ok(())
    }
}

/// One leg's window of operation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Window {
    /// Open angle of the current window (rad of u).
    open: f64,
    /// Close angle of the current window (rad of u).
    close: f64,
    /// The leg is commanded open.
    is_open: bool,
}

/// What an event did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Action {
    /// Leg `j` (0-based) commanded open.
    Open(usize),
    /// Leg `j` commanded closed.
    Close(usize),
}

/// The running controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    cfg: ControllerConfig,
    sigma: f64,
    windows: [Window; 4],
    active: bool,
}

impl Controller {
    /// A controller (inactive) for a rover whose legs open with turn sign `sigma`.
    pub fn new(cfg: ControllerConfig, sigma: f64) -> Self {
        let w = Window {
            open: 0.0,
            close: 0.0,
            is_open: false,
        };
        Self {
            cfg,
            sigma,
            windows: [w; 4],
            active: false,
        }
    }

    /// Settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The controller is running.
    pub fn active(&self) -> bool {
        self.active
    }

    /// Progress angle u = d·θ (rad).
    pub fn progress(&self, theta: f64) -> f64 {
        self.cfg.direction * theta
    }

    fn range(&self, omega: f64) -> f64 {
        if self.cfg.dynamic {
            self.cfg.range * (1.0 - omega.abs() / self.cfg.omega_limit).max(0.0)
        } else {
            self.cfg.range
        }
    }

    /// Phase offset of leg j's open angle (rad of u).
    fn phase(&self, j: usize) -> f64 {
        -(j as f64) * self.sigma * self.cfg.direction * FRAC_PI_2
    }

    /// Starts the controller at `(θ, θ̇)`; returns the commanded open state of each leg (a leg
    /// already inside its window opens at once).
    pub fn start(&mut self, theta: f64, omega: f64) -> [bool; 4] {
        let u = self.progress(theta);
        let r = self.range(omega);
        for j in 0..4 {
            let base = self.cfg.open_angle + self.phase(j);
            // The window whose close angle is the first one ahead of u.
            let k = ((u - base - r) / TAU).floor() + 1.0;
            let open = base + k * TAU;
            let close = open + r;
            let is_open = u >= open && u < close && r > 0.0;
            self.windows[j] = Window {
                open,
                close,
                is_open,
            };
        }
        self.active = true;
        self.commands()
    }

    /// Stops the controller; all legs are commanded closed.
    pub fn stop(&mut self) {
        self.active = false;
        for w in &mut self.windows {
            w.is_open = false;
        }
    }

    /// The commanded open state of each leg.
    pub fn commands(&self) -> [bool; 4] {
        std::array::from_fn(|j| self.active && self.windows[j].is_open)
    }

    /// Number of event functions (open and close angle per leg).
    pub const EVENTS: usize = 8;

    /// Event values `g` at chassis angle `theta`: index 2j is `u − u_Oj`, 2j+1 is `u − u_Cj`
    /// (a constant 1 when the controller is inactive or the leg is closed).
    pub fn event_values(&self, theta: f64, g: &mut [f64]) {
        let u = self.progress(theta);
        for (j, w) in self.windows.iter().enumerate() {
            let live = self.active;
            g[2 * j] = if live { u - w.open } else { 1.0 };
            g[2 * j + 1] = if live && w.is_open { u - w.close } else { 1.0 };
        }
    }

    /// Which sign change of event `i` counts: an open angle rising for a closed leg, falling
    /// (rolling back) for an open one; a close angle rising.
    pub fn event_direction(&self, i: usize) -> Direction {
        let w = &self.windows[i / 2];
        match (i % 2, w.is_open) {
            (0, false) => Direction::Rising,
            (0, true) => Direction::Falling,
            _ => Direction::Rising,
        }
    }

    /// Handles event `i` at `(θ, θ̇)`; returns what changed (possibly several legs).
    pub fn on_event(&mut self, i: usize, theta: f64, omega: f64) -> Vec<Action> {
        let u = self.progress(theta);
        let mut actions = Vec::new();
        if !self.active {
            return actions;
        }
        let j = i / 2;
        let r_now = self.range(omega);
        let w = &mut self.windows[j];
        match (i % 2, w.is_open) {
            (0, false) => {
                w.close = w.open + r_now;
                if r_now > 0.0 {
                    w.is_open = true;
                    actions.push(Action::Open(j));
                } else {
                    // zero range: skip this window
                    w.open += TAU;
                    w.close = w.open + r_now;
                }
            }
            (0, true) => {
                w.is_open = false;
                actions.push(Action::Close(j));
            }
            _ => {
                w.is_open = false;
                w.open += TAU;
                w.close = w.open + r_now;
                actions.push(Action::Close(j));
            }
        }
        // Update all other legs' ranges from the current speed.
        for k in (0..4).filter(|&k| k != j) {
            let w = &mut self.windows[k];
            w.close = w.open + r_now;
            if w.is_open && u >= w.close {
                w.is_open = false;
                w.open += TAU;
                w.close = w.open + r_now;
                actions.push(Action::Close(k));
            }
        }
        actions
    }

    /// Applies thresholds already reached at `(θ, θ̇)` (events that coincide with the one just
    /// handled: the integrator reports only the earliest of simultaneous crossings).
    pub fn catch_up(&mut self, theta: f64, omega: f64) -> Vec<Action> {
        let mut actions = Vec::new();
        if !self.active {
            return actions;
        }
        let u = self.progress(theta);
        for j in 0..4 {
            let w = self.windows[j];
            if w.is_open && u >= w.close {
                actions.extend(self.on_event(2 * j + 1, theta, omega));
            } else if !w.is_open && u >= w.open && u < w.open + self.range(omega) {
                actions.extend(self.on_event(2 * j, theta, omega));
            }
        }
        actions
    }

    /// Close angle of leg j's current window in chassis angle θ (rad), for diagnostics.
    pub fn close_angle(&self, j: usize) -> f64 {
        self.cfg.direction * self.windows[j].close
    }

    /// Open angle of leg j's current window in chassis angle θ (rad), for diagnostics.
    pub fn open_angle(&self, j: usize) -> f64 {
        self.cfg.direction * self.windows[j].open
    }
}
