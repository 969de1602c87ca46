//! Event location of both integrators against switched systems with known solutions.

use nalgebra::{SVector, Vector2};
use trrex_models::integrate::{
    Direction, Dopri5, Dopri5Options, EventFunctions, FixedStep, IntegrationError, OdeSystem, Stop,
};

/// The common surface of the two integrators, so each scenario runs on both.
trait Integrator {
    fn advance_to<S: OdeSystem<2>, E: EventFunctions<2>>(
        &mut self,
        sys: &mut S,
        ev: &E,
        t_end: f64,
    ) -> Result<Stop, IntegrationError>;
    fn now(&self) -> (f64, Vector2<f64>);
    fn reset(&mut self, t: f64, y: Vector2<f64>);
    fn mode_changed(&mut self);
}

impl Integrator for Dopri5<2> {
    fn advance_to<S: OdeSystem<2>, E: EventFunctions<2>>(
        &mut self,
        sys: &mut S,
        ev: &E,
        t_end: f64,
    ) -> Result<Stop, IntegrationError> {
        self.advance(sys, ev, t_end)
    }
    fn now(&self) -> (f64, Vector2<f64>) {
        (self.state().0, *self.state().1)
    }
    fn reset(&mut self, t: f64, y: Vector2<f64>) {
        self.set_state(t, y)
    }
    fn mode_changed(&mut self) {
        self.restart()
    }
}

impl Integrator for FixedStep<2> {
    fn advance_to<S: OdeSystem<2>, E: EventFunctions<2>>(
        &mut self,
        sys: &mut S,
        ev: &E,
        t_end: f64,
    ) -> Result<Stop, IntegrationError> {
        self.advance(sys, ev, t_end)
    }
    fn now(&self) -> (f64, Vector2<f64>) {
        (self.state().0, *self.state().1)
    }
    fn reset(&mut self, t: f64, y: Vector2<f64>) {
        self.set_state(t, y)
    }
    fn mode_changed(&mut self) {
        self.restart()
    }
}

fn dopri(t0: f64, y0: Vector2<f64>) -> Dopri5<2> {
    let opts = Dopri5Options {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    Dopri5::new(opts, t0, y0)
}

fn rk4(t0: f64, y0: Vector2<f64>) -> FixedStep<2> {
    FixedStep::new(1e-3, t0, y0)
}

const G: f64 = 9.81;

/// Free fall `y'' = -g`, state (height m, velocity m/s).
struct FreeFall;
impl OdeSystem<2> for FreeFall {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -G;
    }
}

/// Event functions given as closures of `(t, y)` with directions.
struct Fns<F: Fn(f64, &Vector2<f64>) -> f64>(Vec<(F, Direction)>);
impl<F: Fn(f64, &Vector2<f64>) -> f64> EventFunctions<2> for Fns<F> {
    fn count(&self) -> usize {
        self.0.len()
    }
    fn eval(&self, t: f64, y: &SVector<f64, 2>, g: &mut [f64]) {
        for (gi, (f, _)) in g.iter_mut().zip(&self.0) {
            *gi = f(t, y);
        }
    }
    fn direction(&self, i: usize) -> Direction {
        self.0[i].1
    }
}

fn height() -> Fns<fn(f64, &Vector2<f64>) -> f64> {
    Fns(vec![(|_, y| y[0], Direction::Falling)])
}

/// Bouncing ball dropped from h0 with restitution e: impact k (k = 0, 1, ...) at
/// t_0 = sqrt(2 h0/g), t_{k+1} = t_k + 2 e^{k+1} v1/g with v1 = g t_0.
fn bouncing_ball<I: Integrator>(mut ode: I, tol: f64) {
    let (h0, e) = (1.0, 0.8);
    let t0 = (2.0 * h0 / G).sqrt();
    let v1 = G * t0;
    let mut exact = t0;
    let events = height();
    let mut count = 0;
    while count < 25 {
        match ode.advance_to(&mut FreeFall, &events, 10.0).unwrap() {
            Stop::Event { index: 0, t } => {
                assert!(
                    (t - exact).abs() < tol,
                    "impact {count}: {t} vs exact {exact} (error {:e})",
                    t - exact
                );
                let (te, y) = ode.now();
                assert_eq!(te, t);
                assert!(y[0] <= 0.0 && y[0] > -1e-9, "height at impact {}", y[0]);
                ode.reset(t, Vector2::new(y[0], -e * y[1]));
                count += 1;
                exact += 2.0 * e.powi(count) * v1 / G;
            }
            other => panic!("unexpected {other:?} after {count} impacts"),
        }
    }
}

#[test]
fn bouncing_ball_impact_times_dopri5() {
    bouncing_ball(dopri(0.0, Vector2::new(1.0, 0.0)), 1e-9);
}

#[test]
fn bouncing_ball_impact_times_rk4() {
    bouncing_ball(rk4(0.0, Vector2::new(1.0, 0.0)), 1e-9);
}

/// Relay oscillator `x'' = -sign(x)` with the sign held as a mode that switches at the events
/// `x = 0`: from (1, 0) the zeros are at sqrt(2) (2k + 1), and the peaks stay at ±1.
struct Relay {
    sign: f64,
}
impl OdeSystem<2> for Relay {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -self.sign;
    }
}

fn relay<I: Integrator>(mut ode: I, tol: f64) {
    let mut sys = Relay { sign: 1.0 };
    let events = Fns(vec![(|_: f64, y: &Vector2<f64>| y[0], Direction::Either)]);
    let s2 = 2f64.sqrt();
    for k in 0..30 {
        let Stop::Event { index: 0, t } = ode.advance_to(&mut sys, &events, 200.0).unwrap() else {
            panic!("missed zero {k}");
        };
        let exact = s2 * (2 * k + 1) as f64;
        assert!((t - exact).abs() < tol, "zero {k}: {t} vs {exact}");
        sys.sign = -sys.sign;
        ode.mode_changed();
    }
    // Energy of the relay: |x| + v²/2 = 1 at all times.
    let (_, y) = ode.now();
    assert!((y[0].abs() + 0.5 * y[1] * y[1] - 1.0).abs() < 1e-9);
}

#[test]
fn relay_oscillator_switch_times_dopri5() {
    relay(dopri(0.0, Vector2::new(1.0, 0.0)), 1e-9);
}

#[test]
fn relay_oscillator_switch_times_rk4() {
    relay(rk4(0.0, Vector2::new(1.0, 0.0)), 1e-9);
}

/// Without `restart()` after the mode switch, Dopri5 would reuse a derivative of the old mode:
/// this shows the relay test above really depends on it (the integrator drops FSAL at events
/// itself, so here the mode is switched by hand between two advances instead).
#[test]
fn restart_is_what_keeps_a_mode_switch_clean() {
    let s2 = 2f64.sqrt();
    let run = |restart: bool| {
        let mut sys = Relay { sign: 1.0 };
        let mut ode = dopri(0.0, Vector2::new(1.0, 0.0));
        let none = Fns::<fn(f64, &Vector2<f64>) -> f64>(vec![]);
        ode.advance(&mut sys, &none, s2).unwrap();
        sys.sign = -1.0;
        if restart {
            ode.restart();
        }
        ode.advance(&mut sys, &none, 3.0 * s2).unwrap();
        let y = *ode.state().1;
        (y[0] - 0.0).abs().max((y[1] - s2).abs())
    };
    assert!(run(true) < 1e-9, "with restart: {}", run(true));
    assert!(run(false) > 1e-8, "without restart: {}", run(false));
}

/// Harmonic oscillator x'' = -x from (1, 0): zeros of x at π/2 + kπ.
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

fn oscillator_zeros<I: Integrator>(mut ode: I, tol: f64) {
    let events = Fns(vec![(|_: f64, y: &Vector2<f64>| y[0], Direction::Either)]);
    for k in 0..20 {
        // Continue straight through each event without touching anything.
        let Stop::Event { t, .. } = ode.advance_to(&mut Oscillator, &events, 100.0).unwrap() else {
            panic!("missed zero {k}");
        };
        let exact = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI;
        assert!((t - exact).abs() < tol, "zero {k}: {t} vs {exact}");
    }
}

#[test]
fn oscillator_zero_times_dopri5() {
    oscillator_zeros(dopri(0.0, Vector2::new(1.0, 0.0)), 1e-9);
}

#[test]
fn oscillator_zero_times_rk4() {
    // RK4 at h = 1e-3: global error ~ h^4 t / 120 ≈ 1e-12 · 60.
    oscillator_zeros(rk4(0.0, Vector2::new(1.0, 0.0)), 1e-9);
}

fn time_events() -> Fns<fn(f64, &Vector2<f64>) -> f64> {
    Fns(vec![
        (|t, _| t - 0.3, Direction::Rising),
        (|t, _| t - 0.2, Direction::Rising),
        (|t, _| 0.25 - t, Direction::Rising), // falls: never fires
    ])
}

/// `y' = 0`: steps grow quickly, so several events fall in one step.
struct Still;
impl OdeSystem<2> for Still {
    fn rhs(&mut self, _t: f64, _y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy.fill(0.0);
    }
}

fn earliest_and_directions<I: Integrator>(mut ode: I) {
    let ev = time_events();
    let expect = [(1, 0.2), (0, 0.3)];
    for (index, te) in expect {
        match ode.advance_to(&mut Still, &ev, 1.0).unwrap() {
            Stop::Event { index: i, t } => {
                assert_eq!(i, index);
                assert!((t - te).abs() < 1e-11, "{t} vs {te}");
            }
            other => panic!("expected event {index}, got {other:?}"),
        }
    }
    assert_eq!(ode.advance_to(&mut Still, &ev, 1.0).unwrap(), Stop::Reached);
}

#[test]
fn earliest_event_first_and_directions_respected_dopri5() {
    let mut ode = dopri(0.0, Vector2::zeros());
    ode.set_step_size(0.9); // one step holds every event
    earliest_and_directions(ode);
}

#[test]
fn earliest_event_first_and_directions_respected_rk4() {
    earliest_and_directions(FixedStep::new(0.9, 0.0, Vector2::zeros()));
}

fn zero_at_start_does_not_fire<I: Integrator>(mut ode: I) {
    // The ball starts on the ground moving up: g = 0 at t0 is not an impact; the next one is
    // at 2 v0/g.
    let events = height();
    let v0 = 3.0;
    match ode.advance_to(&mut FreeFall, &events, 5.0).unwrap() {
        Stop::Event { t, .. } => assert!((t - 2.0 * v0 / G).abs() < 1e-9, "t = {t}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn zero_at_the_initial_point_is_ignored_dopri5() {
    zero_at_start_does_not_fire(dopri(0.0, Vector2::new(0.0, 3.0)));
}

#[test]
fn zero_at_the_initial_point_is_ignored_rk4() {
    zero_at_start_does_not_fire(rk4(0.0, Vector2::new(0.0, 3.0)));
}

fn event_then_continue_does_not_refire<I: Integrator>(mut ode: I) {
    // Falling through g = y - 0.5 (Either) once; continuing without any change must not report
    // the same crossing again, and must reach t_end.
    let events = Fns(vec![(
        |_: f64, y: &Vector2<f64>| y[0] - 0.5,
        Direction::Either,
    )]);
    let Stop::Event { t, .. } = ode.advance_to(&mut FreeFall, &events, 1.0).unwrap() else {
        panic!("no event");
    };
    assert!((t - (1.0 / G).sqrt()).abs() < 1e-9);
    assert_eq!(
        ode.advance_to(&mut FreeFall, &events, 1.0).unwrap(),
        Stop::Reached
    );
    assert_eq!(ode.now().0, 1.0);
}

#[test]
fn continuing_after_an_event_does_not_refire_dopri5() {
    event_then_continue_does_not_refire(dopri(0.0, Vector2::new(1.0, 0.0)));
}

#[test]
fn continuing_after_an_event_does_not_refire_rk4() {
    event_then_continue_does_not_refire(rk4(0.0, Vector2::new(1.0, 0.0)));
}

fn event_exactly_at_t_end<I: Integrator>(mut ode: I) {
    let events = Fns(vec![(
        |t: f64, _: &Vector2<f64>| t - 0.5,
        Direction::Rising,
    )]);
    match ode.advance_to(&mut Still, &events, 0.5).unwrap() {
        Stop::Event { t, .. } => assert_eq!(t, 0.5),
        other => panic!("{other:?}"),
    }
    assert_eq!(ode.now().0, 0.5);
    assert_eq!(
        ode.advance_to(&mut Still, &events, 0.5).unwrap(),
        Stop::Reached
    );
    assert_eq!(
        ode.advance_to(&mut Still, &events, 0.7).unwrap(),
        Stop::Reached
    );
}

#[test]
fn event_exactly_at_t_end_dopri5() {
    event_exactly_at_t_end(dopri(0.0, Vector2::zeros()));
}

#[test]
fn event_exactly_at_t_end_rk4() {
    event_exactly_at_t_end(FixedStep::new(0.1, 0.0, Vector2::zeros()));
}

/// A ball bouncing off a short flight inside one step is still caught when several samples per
/// step are checked.
#[test]
fn event_samples_catch_two_crossings_in_one_step() {
    // g = y - 0.9 with the ball thrown up from 0.85 at 2 m/s: above 0.9 from ≈0.027 to ≈0.38 s.
    let events = Fns(vec![(
        |_: f64, y: &Vector2<f64>| y[0] - 0.9,
        Direction::Rising,
    )]);
    let run = |samples: usize| {
        let mut ode = dopri(0.0, Vector2::new(0.85, 2.0));
        ode.set_step_size(0.5);
        ode.set_event_samples(samples);
        ode.advance(&mut FreeFall, &events, 0.5).unwrap()
    };
    assert_eq!(run(1), Stop::Reached); // both crossings inside the one step: invisible
    let Stop::Event { t, .. } = run(8) else {
        panic!("not caught with 8 samples")
    };
    // 0.85 + 2 t - g t²/2 = 0.9
    let exact = (2.0 - (4.0 - 2.0 * G * 0.05f64).sqrt()) / G;
    assert!((t - exact).abs() < 1e-9, "{t} vs {exact}");
}

/// `x' = 0` before `t_b`, `x' = 1` from `t_b` on (written right-continuously, as actuator phase
/// tables are): a breakpoint the caller stops at.
struct Switch {
    t_b: f64,
}
impl OdeSystem<2> for Switch {
    fn rhs(&mut self, t: f64, _y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = if t >= self.t_b { 1.0 } else { 0.0 };
        dy[1] = 0.0;
    }
}

fn breakpoint_at_t_end_is_integrated_with_its_left_branch<I: Integrator>(mut ode: I) {
    let none = Fns::<fn(f64, &Vector2<f64>) -> f64>(vec![]);
    let mut sys = Switch { t_b: 1.3 };
    ode.advance_to(&mut sys, &none, 1.3).unwrap();
    assert_eq!(
        ode.now().1[0],
        0.0,
        "the step ending on the breakpoint saw the next branch"
    );
    ode.mode_changed();
    ode.advance_to(&mut sys, &none, 2.0).unwrap();
    assert!((ode.now().1[0] - 0.7).abs() < 1e-12, "{}", ode.now().1[0]);
}

#[test]
fn breakpoint_at_t_end_dopri5() {
    let mut ode = dopri(0.0, Vector2::zeros());
    ode.set_step_size(0.5);
    breakpoint_at_t_end_is_integrated_with_its_left_branch(ode.clone());
    // And without creeping up to the breakpoint through rejected steps.
    let none = Fns::<fn(f64, &Vector2<f64>) -> f64>(vec![]);
    ode.advance(&mut Switch { t_b: 1.3 }, &none, 1.3).unwrap();
    assert_eq!(ode.counters().rejected, 0);
}

#[test]
fn breakpoint_at_t_end_rk4() {
    breakpoint_at_t_end_is_integrated_with_its_left_branch(FixedStep::new(
        0.1,
        0.0,
        Vector2::zeros(),
    ));
}

/// A snapshot taken right at an event (fresh start pending) continues bit for bit, events
/// included, for both a clone and a postcard round trip.
#[test]
fn snapshot_at_an_event_continues_bit_identically() {
    let events = height();
    let mut ode = dopri(0.0, Vector2::new(1.0, 0.0));
    let Stop::Event { t, .. } = ode.advance(&mut FreeFall, &events, 10.0).unwrap() else {
        panic!("no impact");
    };
    let y = *ode.state().1;
    ode.set_state(t, Vector2::new(y[0], -0.8 * y[1]));
    let mut copy = ode.clone();
    let mut restored: Dopri5<2> =
        postcard::from_bytes(&postcard::to_stdvec(&ode).unwrap()).unwrap();
    for _ in 0..5 {
        let mut stops = vec![];
        for o in [&mut ode, &mut copy, &mut restored] {
            let stop = o.advance(&mut FreeFall, &events, 10.0).unwrap();
            let (t, y) = (o.state().0, *o.state().1);
            o.set_state(t, Vector2::new(y[0], -0.8 * y[1]));
            stops.push((
                format!("{stop:?}"),
                t.to_bits(),
                y[0].to_bits(),
                y[1].to_bits(),
            ));
        }
        assert_eq!(stops[0], stops[1]);
        assert_eq!(stops[0], stops[2]);
    }
    assert_eq!(ode.counters(), restored.counters());
}
