//! Shared helpers of the relaxed-model tests: prescribed leg schedules and a driver that runs a
//! [`RoverModel`] on its own integrator with the legs given as a function of time.

#![allow(dead_code)]

use nalgebra::SVector;
use trrex_models::cylinder::geometry::{Geometry, Hand, LegMotion};
use trrex_models::cylinder::relaxed::{Environment, Relaxed, RelaxedSettings, State};
use trrex_models::cylinder::sim::{RoverModel, Stepper};
use trrex_models::integrate::{NoEvents, OdeSystem, Stop};
use trrex_models::params::Rover;
use trrex_models::terrain::Surface;

/// Rest-to-rest cubic move of one leg from `from` to `to` (rad) over `[t0, t0 + dur]` (s):
/// `(γ, γ̇, γ̈)`.
pub fn cubic(t: f64, t0: f64, dur: f64, from: f64, to: f64) -> (f64, f64, f64) {
    let s = ((t - t0) / dur).clamp(0.0, 1.0);
    let inside = t > t0 && t < t0 + dur;
    let d = to - from;
    let g = from + d * s * s * (3.0 - 2.0 * s);
    if !inside {
        return (g, 0.0, 0.0);
    }
    (
        g,
        d * 6.0 * s * (1.0 - s) / dur,
        d * (6.0 - 12.0 * s) / (dur * dur),
    )
}

/// A time-scheduled actuation: leg j (cycling 1, 2, 3, 4) opens to `open` (rad) over `dur`
/// starting at `t_start + k·period`, holds, and closes over `dur` before its next turn.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    pub t_start: f64,
    pub period: f64,
    pub dur: f64,
    pub open: f64,
    pub t_stop: f64,
}

impl Schedule {
    pub fn at(&self, t: f64) -> LegMotion {
        let mut m = LegMotion::default();
        if t < self.t_start {
            return m;
        }
        let k_now = ((t - self.t_start) / self.period).floor() as i64;
        // Only the current and the previous actuation can be non-zero.
        for k in (k_now - 1).max(0)..=k_now {
            let t0 = self.t_start + k as f64 * self.period;
            if t0 >= self.t_stop {
                continue;
            }
            let j = (k % 4) as usize;
            let (g1, d1, a1) = cubic(t, t0, self.dur, 0.0, self.open);
            let (g2, d2, a2) = cubic(t, t0 + self.period, self.dur, 0.0, -self.open);
            m.gamma[j] += g1 + g2;
            m.gamma_dot[j] += d1 + d2;
            m.gamma_ddot[j] += a1 + a2;
        }
        m
    }
}

/// A model with the legs' motion prescribed as a function of time.
pub struct Driven<'a, M, F> {
    pub model: &'a M,
    pub legs: F,
}

impl<const N: usize, M: RoverModel<N>, F: Fn(f64) -> LegMotion> OdeSystem<N> for Driven<'_, M, F> {
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.model.rhs(t, y, &(self.legs)(t), dy);
    }
}

/// The relaxed model with gravity and ground switched as `env`.
pub struct RelaxedIn<'a, F> {
    pub model: &'a Relaxed,
    pub legs: F,
    pub env: Environment,
}

impl<F: Fn(f64) -> LegMotion> OdeSystem<30> for RelaxedIn<'_, F> {
    fn rhs(&mut self, t: f64, y: &State, dy: &mut State) {
        self.model.rhs_with(y, &(self.legs)(t), self.env, dy);
    }
}

/// Advances `stepper` over `sys` to `t`.
pub fn advance<const N: usize, S: OdeSystem<N>>(stepper: &mut Stepper<N>, sys: &mut S, t: f64) {
    let stop = match stepper {
        Stepper::Adaptive(d) => d.advance(sys, &NoEvents, t),
        Stepper::Fixed(f) => f.advance(sys, &NoEvents, t),
    }
    .expect("integration failed");
    assert_eq!(stop, Stop::Reached);
}

/// Current state of `stepper`.
pub fn state<const N: usize>(stepper: &Stepper<N>) -> SVector<f64, N> {
    match stepper {
        Stepper::Adaptive(d) => *d.state().1,
        Stepper::Fixed(f) => *f.state().1,
    }
}

/// Geometry of a built-in prototype leg design and surface.
pub fn rover(design: &str, surface: &str) -> (Geometry, Surface) {
    let r = Rover::builtin(design).unwrap();
    (
        Geometry::new(&r, Hand::Right),
        Surface::builtin(surface).unwrap(),
    )
}

/// The relaxed model of `design` on `surface` with `settings`.
pub fn relaxed(design: &str, surface: &str, settings: RelaxedSettings) -> Relaxed {
    let (g, s) = rover(design, surface);
    Relaxed::new(g, s, settings).unwrap()
}

/// Leg moves recorded as `(leg, start time (s), change of γ (rad))`, each a rest-to-rest cubic
/// of duration `dur` (s).
#[derive(Clone, Debug, Default)]
pub struct Moves {
    pub dur: f64,
    pub list: Vec<(usize, f64, f64)>,
}

impl Moves {
    pub fn at(&self, t: f64) -> LegMotion {
        let mut m = LegMotion::default();
        for &(j, t0, delta) in &self.list {
            if t0 >= t {
                continue;
            }
            let (g, gd, gdd) = cubic(t, t0, self.dur, 0.0, delta);
            m.gamma[j] += g;
            m.gamma_dot[j] += gd;
            m.gamma_ddot[j] += gdd;
        }
        m
    }
}

/// Records an actuated-rolling leg schedule on the no-slip model with the paper's rule: leg j
/// opens by `open` (rad) when the chassis angle passes its open angle θ_Oj and closes at
/// θ_Cj = θ_Oj + `range` (rad); the open angles are phased 90° and leg j's is
/// `theta_o1 − (j−1)·90°` (mod 360°). Actuation runs until `t_stop` (s); the run lasts `t_end`.
pub fn record_moves(
    ns: &trrex_models::cylinder::noslip::NoSlip,
    theta_o1: f64,
    range: f64,
    open: f64,
    dur: f64,
    t_stop: f64,
    t_end: f64,
) -> Moves {
    use std::cell::RefCell;
    use std::f64::consts::{FRAC_PI_2, TAU};
    let moves = RefCell::new(Moves { dur, list: vec![] });
    let legs = |t| moves.borrow().at(t);
    let mut st = ns.stepper(0.0, ns.initial_state(0.0, 0.0, 0.0, &LegMotion::default()));
    let mut sys = Driven { model: ns, legs };
    let mut open_now = [false; 4];
    let dt = 1e-3;
    let n = (t_end / dt).round() as usize;
    for k in 1..=n {
        let t = k as f64 * dt;
        advance(&mut st, &mut sys, t);
        if t >= t_stop {
            continue;
        }
        let theta = state(&st)[0];
        for (j, is_open) in open_now.iter_mut().enumerate() {
            let phase = (theta - (theta_o1 - j as f64 * FRAC_PI_2)).rem_euclid(TAU);
            let inside = phase < range;
            if inside != *is_open {
                *is_open = inside;
                let delta = if inside { open } else { -open };
                moves.borrow_mut().list.push((j, t, delta));
            }
        }
    }
    moves.into_inner()
}
