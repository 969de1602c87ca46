//! Mission helpers a rover engineer reaches for in every script: edge detection, timers, a
//! small mode state machine and angle arithmetic.
//!
//! The stateful helpers live on the Rust side ([`MissionState`]) so they cost one hash lookup
//! per call and survive between communication steps without the script keeping book.
//! All times are mission times in seconds (the master's communication time).

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// Name of the mode a mission is in before its first `enter(...)`.
pub const INITIAL_MODE: &str = "START";

/// Per-mission memory of the helpers: last values for edges, timer starts, the current mode.
#[derive(Debug)]
pub struct MissionState {
    rises: HashMap<String, bool>,
    falls: HashMap<String, bool>,
    timers: HashMap<String, f64>,
    mode: String,
    mode_since: f64,
}

impl Default for MissionState {
    fn default() -> Self {
        Self {
            rises: HashMap::new(),
            falls: HashMap::new(),
            timers: HashMap::new(),
            mode: INITIAL_MODE.to_owned(),
            mode_since: 0.0,
        }
    }
}

impl MissionState {
    /// `true` when `value` is true now and was false at the previous call with the same `key`.
    /// The first sample of a key never counts as an edge (nothing to compare with).
    pub fn rising(&mut self, key: &str, value: bool) -> bool {
        matches!(swap_edge(&mut self.rises, key, value), Some(false)) && value
    }

    /// `true` when `value` is false now and was true at the previous call with the same `key`.
    pub fn falling(&mut self, key: &str, value: bool) -> bool {
        matches!(swap_edge(&mut self.falls, key, value), Some(true)) && !value
    }

    /// (Re)starts the named timer at mission time `now` (s).
    pub fn timer_start(&mut self, key: &str, now: f64) {
        match self.timers.get_mut(key) {
            Some(t0) => *t0 = now,
            None => {
                self.timers.insert(key.to_owned(), now);
            }
        }
    }

    /// Seconds since the named timer was started, or `None` if it never was.
    pub fn elapsed(&self, key: &str, now: f64) -> Option<f64> {
        self.timers.get(key).map(|t0| now - t0)
    }

    /// The current mode's name.
    pub fn mode(&self) -> &str {
        &self.mode
    }

    /// Switches to `mode` at time `now`; returns `true` if that changed the mode (re-entering
    /// the current mode is a no-op and keeps its time).
    pub fn enter(&mut self, mode: &str, now: f64) -> bool {
        if self.mode == mode {
            return false;
        }
        self.mode.clear();
        self.mode.push_str(mode);
        self.mode_since = now;
        true
    }

    /// Seconds spent in the current mode at time `now`.
    pub fn time_in_mode(&self, now: f64) -> f64 {
        now - self.mode_since
    }

    /// Sets the reference time of the initial mode (the mission's start time), s.
    pub fn reset_clock(&mut self, start: f64) {
        self.mode_since = start;
    }
}

/// Stores the new sample of `key`, returns the previous one (allocates only for a new key).
/// Rising and falling edges keep separate memories so one key can be watched both ways.
fn swap_edge(memory: &mut HashMap<String, bool>, key: &str, value: bool) -> Option<bool> {
    match memory.get_mut(key) {
        Some(prev) => Some(std::mem::replace(prev, value)),
        None => {
            memory.insert(key.to_owned(), value);
            None
        }
    }
}

/// `true` once mission time `now` has reached `t` (s). Communication times are sums of steps and
/// carry rounding (0.1 + 0.2 ≠ 0.3): a time within a millionth of a step of `t` counts as reached.
pub fn reached(now: f64, t: f64, dt: f64) -> bool {
    now >= t - 1e-6 * dt.abs().max(f64::EPSILON * t.abs())
}

/// Wraps an angle (rad) into [0, 2π).
pub fn wrap_2pi(a: f64) -> f64 {
    let w = a.rem_euclid(TAU);
    // rem_euclid can return exactly TAU for tiny negative inputs through rounding.
    if w >= TAU {
        0.0
    } else {
        w
    }
}

/// Wraps an angle (rad) into [-π, π).
pub fn wrap_pi(a: f64) -> f64 {
    wrap_2pi(a + PI) - PI
}

/// Radians to degrees.
pub fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Degrees to radians.
pub fn rad(deg: f64) -> f64 {
    deg.to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_fire_once_per_transition_and_not_on_first_sample() {
        let mut s = MissionState::default();
        assert!(!s.rising("a", true), "first sample is no edge");
        assert!(!s.rising("a", true));
        assert!(!s.rising("a", false));
        assert!(s.rising("a", true));
        assert!(!s.rising("a", true));
        assert!(!s.falling("b", false));
        assert!(!s.falling("b", true));
        assert!(s.falling("b", false));
        assert!(!s.falling("b", false));
    }

    #[test]
    fn timers_and_modes_measure_from_their_start() {
        let mut s = MissionState::default();
        assert_eq!(s.elapsed("t", 1.0), None);
        s.timer_start("t", 2.0);
        assert_eq!(s.elapsed("t", 5.5), Some(3.5));
        s.timer_start("t", 5.0);
        assert_eq!(s.elapsed("t", 5.5), Some(0.5));

        s.reset_clock(0.0);
        assert_eq!(s.mode(), INITIAL_MODE);
        assert!(s.enter("ROLLING", 3.0));
        assert!(
            !s.enter("ROLLING", 4.0),
            "re-entering keeps the mode's time"
        );
        assert_eq!(s.time_in_mode(4.5), 1.5);
        assert!(s.enter("COAST", 5.0));
        assert_eq!(s.mode(), "COAST");
    }

    #[test]
    fn reached_tolerates_accumulated_step_rounding() {
        let dt = 0.1;
        let mut t = 0.0;
        for _ in 0..3 {
            t += dt;
        }
        assert_ne!(t, 0.3, "this test needs an inexact sum");
        assert!(reached(t, 0.3, dt));
        assert!(!reached(0.2, 0.3, dt));
    }

    #[test]
    fn angles_wrap_into_their_intervals() {
        for &a in &[-7.0, -PI, -1e-18, 0.0, 1.0, PI, TAU, 13.0] {
            let w = wrap_2pi(a);
            assert!((0.0..TAU).contains(&w), "{a} -> {w}");
            assert!(((a - w) / TAU - ((a - w) / TAU).round()).abs() < 1e-12);
            let p = wrap_pi(a);
            assert!((-PI..PI).contains(&p), "{a} -> {p}");
        }
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((deg(PI) - 180.0).abs() < 1e-12);
        assert!((rad(90.0) - PI / 2.0).abs() < 1e-15);
    }
}
