//! Dopri5: order of convergence, dense output, exact landing on t_end, snapshots, errors.

use nalgebra::{SVector, Vector1, Vector2};
use trrex_models::integrate::{
    Direction, Dopri5, Dopri5Options, EventFunctions, IntegrationError, NoEvents, OdeSystem, Stop,
};

mod integrate_common;
use integrate_common::{assert_observed_order, forced_exact, Forced};

/// Harmonic oscillator `x'' = -x`.
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

fn opts(rtol: f64, atol: f64) -> Dopri5Options {
    Dopri5Options {
        rtol,
        atol,
        ..Default::default()
    }
}

/// Options under which every step is accepted at exactly `h` (tolerances far above the error).
fn fixed_step_opts(h: f64) -> Dopri5Options {
    Dopri5Options {
        rtol: 1e3,
        atol: 1e3,
        h_max: h,
        h_min: 0.0,
        ..Default::default()
    }
}

#[test]
fn observed_order_at_fixed_steps_is_five() {
    // Largest error over a grid of output points, so that a zero crossing of the error at one
    // time cannot distort the ratio.
    let errors: Vec<f64> = [0.2, 0.1, 0.05]
        .iter()
        .map(|&h| {
            let mut ode = Dopri5::new(fixed_step_opts(h), 0.0, Vector1::new(1.0));
            ode.set_step_size(h);
            let mut worst: f64 = 0.0;
            for k in 1..=10 {
                let t = 0.4 * k as f64;
                let stop = ode.advance(&mut Forced::default(), &NoEvents, t);
                assert_eq!(stop, Ok(Stop::Reached));
                worst = worst.max((ode.state().1[0] - forced_exact(t)).abs());
            }
            assert_eq!(ode.counters().accepted, (4.0 / h).round() as u64);
            assert_eq!(ode.counters().rejected, 0);
            worst
        })
        .collect();
    assert_observed_order(&errors, 4.6..5.6);
}

#[test]
fn global_error_follows_the_tolerance() {
    // Tolerance proportionality and the cost growth of a 5th-order method: cutting the tolerance
    // by 1e4 costs about (1e4)^(1/5) = 6.3 times the evaluations.
    let mut evals = vec![];
    for rtol in [1e-6, 1e-8, 1e-10] {
        let mut ode = Dopri5::new(opts(rtol, rtol), 0.0, Vector2::new(1.0, 0.0));
        let t_end = 10.0;
        ode.advance(&mut Oscillator, &NoEvents, t_end).unwrap();
        let y = ode.state().1;
        let err = (y[0] - t_end.cos()).abs().max((y[1] + t_end.sin()).abs());
        assert!(err < 50.0 * rtol, "rtol {rtol}: error {err}");
        assert!(
            err > 0.01 * rtol,
            "rtol {rtol}: error {err} suspiciously small"
        );
        evals.push(ode.counters().rhs_evals as f64);
    }
    let order = (1e4f64).ln() / (evals[2] / evals[0]).ln();
    eprintln!("cost order {order:.3}, rhs evaluations {evals:?}");
    assert!(
        (4.0..6.5).contains(&order),
        "cost order {order}, evals {evals:?}"
    );
}

#[test]
fn dense_output_is_accurate_inside_steps() {
    let rtol = 1e-9;
    let mut ode = Dopri5::new(opts(rtol, 1e-12), 0.0, Vector1::new(1.0));
    let mut sys = Forced::default();
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for k in 1..=20 {
        let t_end = 0.5 * k as f64;
        ode.advance(&mut sys, &NoEvents, t_end).unwrap();
        // The last accepted step ends at t_end; probe its interior.
        let (t_old, t_new) = ode.dense_span().unwrap();
        assert_eq!(t_new, t_end);
        for j in 1..10 {
            let t = t_old + (t_new - t_old) * j as f64 / 10.0;
            if let Some(y) = ode.interpolate(t) {
                worst = worst.max((y[0] - forced_exact(t)).abs());
                checked += 1;
            }
        }
        assert!(ode.interpolate(t_end + 1e-3).is_none());
    }
    assert_eq!(checked, 20 * 9);
    assert!(worst < 20.0 * rtol, "dense output error {worst}");
}

#[test]
fn lands_on_t_end_exactly_and_never_evaluates_past_it() {
    let mut ode = Dopri5::new(opts(1e-8, 1e-10), 0.0, Vector1::new(1.0));
    let mut sys = Forced::default();
    let mut t_end = 0.0;
    for _ in 0..37 {
        t_end += 0.1; // accumulated: not a multiple of anything nice
        assert_eq!(ode.advance(&mut sys, &NoEvents, t_end), Ok(Stop::Reached));
        assert_eq!(ode.state().0.to_bits(), t_end.to_bits());
        assert!(sys.t_max_eval <= t_end, "{} > {t_end}", sys.t_max_eval);
    }
    // A zero-length advance does nothing.
    let evals = ode.counters().rhs_evals;
    assert_eq!(ode.advance(&mut sys, &NoEvents, t_end), Ok(Stop::Reached));
    assert_eq!(ode.counters().rhs_evals, evals);
    assert!((ode.state().1[0] - forced_exact(t_end)).abs() < 1e-7);
}

#[test]
fn tiny_communication_steps_do_not_shrink_the_step_size() {
    // After many short advances (co-simulation), a long one still takes large steps.
    let mut ode = Dopri5::new(opts(1e-8, 1e-10), 0.0, Vector2::new(1.0, 0.0));
    for k in 1..=100 {
        ode.advance(&mut Oscillator, &NoEvents, k as f64 * 1e-4)
            .unwrap();
    }
    let before = ode.counters().accepted;
    ode.advance(&mut Oscillator, &NoEvents, 10.0).unwrap();
    let steps = ode.counters().accepted - before;
    let mut fresh = Dopri5::new(opts(1e-8, 1e-10), 0.0, Vector2::new(1.0, 0.0));
    fresh.advance(&mut Oscillator, &NoEvents, 10.0).unwrap();
    assert!(steps <= fresh.counters().accepted + 10, "{steps} steps");
}

/// A clone, and a postcard round trip, continue bit for bit like the original.
#[test]
fn snapshot_continues_bit_identically() {
    let mut ode = Dopri5::new(opts(1e-9, 1e-12), 0.0, Vector2::new(1.0, 0.0));
    ode.advance(&mut Oscillator, &NoEvents, 1.2345).unwrap();
    let mut copy = ode.clone();
    let bytes = postcard::to_stdvec(&ode).unwrap();
    let mut restored: Dopri5<2> = postcard::from_bytes(&bytes).unwrap();
    for k in 1..=5 {
        let t = 1.2345 + 0.7 * k as f64;
        for o in [&mut ode, &mut copy, &mut restored] {
            o.advance(&mut Oscillator, &NoEvents, t).unwrap();
        }
        let bits = |o: &Dopri5<2>| {
            let (t, y) = o.state();
            (
                t.to_bits(),
                y[0].to_bits(),
                y[1].to_bits(),
                o.step_size().to_bits(),
            )
        };
        assert_eq!(bits(&ode), bits(&copy));
        assert_eq!(bits(&ode), bits(&restored));
        assert_eq!(ode.counters(), restored.counters());
    }
}

/// Blows up (NaN) from `t_bad` on.
struct NanAfter {
    t_bad: f64,
}
impl OdeSystem<1> for NanAfter {
    fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = if t >= self.t_bad { f64::NAN } else { -y[0] };
    }
}

#[test]
fn non_finite_rhs_is_reported_near_where_it_starts() {
    let mut ode = Dopri5::new(opts(1e-8, 1e-10), 0.0, Vector1::new(1.0));
    match ode.advance(&mut NanAfter { t_bad: 1.0 }, &NoEvents, 5.0) {
        Err(IntegrationError::NonFinite { t }) => assert!((0.5..1.0).contains(&t), "t = {t}"),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    // The state is still the last good one.
    assert!(ode.state().1[0].is_finite());
    let mut at_start = Dopri5::new(opts(1e-8, 1e-10), 0.0, Vector1::new(1.0));
    assert_eq!(
        at_start.advance(&mut NanAfter { t_bad: -1.0 }, &NoEvents, 1.0),
        Err(IntegrationError::NonFinite { t: 0.0 })
    );
}

/// `y' = -λ (y - cos t)`: stiff for large λ.
struct Stiff(f64);
impl OdeSystem<1> for Stiff {
    fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -self.0 * (y[0] - t.cos());
    }
}

#[test]
fn stiff_problem_stops_with_too_many_steps() {
    let o = Dopri5Options {
        max_steps: 20_000,
        ..opts(1e-6, 1e-9)
    };
    let mut ode = Dopri5::new(o, 0.0, Vector1::new(0.0));
    match ode.advance(&mut Stiff(1e7), &NoEvents, 1.0) {
        Err(IntegrationError::TooManySteps { steps, t }) => {
            assert_eq!(steps, 20_000);
            assert!(t > 0.0 && t < 1.0);
        }
        other => panic!("expected TooManySteps, got {other:?}"),
    }
}

/// `y' = -sign(y)`: reaches 0 at t = 1 and then chatters (a sliding mode without an event).
struct Chatter;
impl OdeSystem<1> for Chatter {
    fn rhs(&mut self, _t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = -y[0].signum();
    }
}

#[test]
fn chattering_discontinuity_stops_with_step_underflow() {
    let o = Dopri5Options {
        h_min: 1e-8,
        ..opts(1e-10, 1e-12)
    };
    let mut ode = Dopri5::new(o, 0.0, Vector1::new(1.0));
    match ode.advance(&mut Chatter, &NoEvents, 2.0) {
        Err(IntegrationError::StepUnderflow { h, t }) => {
            assert!(h < 1e-8);
            assert!((t - 1.0).abs() < 1e-6, "t = {t}");
        }
        other => panic!("expected StepUnderflow, got {other:?}"),
    }
}

#[test]
fn tolerance_below_round_off_is_refused() {
    let mut ode = Dopri5::new(opts(1e-19, 1e-30), 0.0, Vector1::new(1.0));
    assert!(matches!(
        ode.advance(&mut Stiff(1.0), &NoEvents, 1.0),
        Err(IntegrationError::BadInput(msg)) if msg.contains("rtol")
    ));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mut ode = Dopri5::new(opts(1e-8, 1e-10), 1.0, Vector1::new(1.0));
    for t_end in [0.5, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            ode.advance(&mut Forced::default(), &NoEvents, t_end),
            Err(IntegrationError::BadInput(_))
        ));
    }
    for o in [opts(-1.0, 1e-10), opts(0.0, 0.0), opts(f64::NAN, 1e-10)] {
        let mut ode = Dopri5::new(o, 0.0, Vector1::new(1.0));
        assert!(matches!(
            ode.advance(&mut Forced::default(), &NoEvents, 1.0),
            Err(IntegrationError::BadInput(_))
        ));
    }
    let mut nan_state = Dopri5::new(opts(1e-8, 1e-10), 0.0, Vector1::new(f64::NAN));
    assert_eq!(
        nan_state.advance(&mut Forced::default(), &NoEvents, 1.0),
        Err(IntegrationError::NonFinite { t: 0.0 })
    );
}

/// `g = y - level` for a 1-state system, in a chosen direction.
struct Level(f64, Direction);
impl EventFunctions<1> for Level {
    fn count(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, y: &SVector<f64, 1>, g: &mut [f64]) {
        g[0] = y[0] - self.0;
    }
    fn direction(&self, _i: usize) -> Direction {
        self.1
    }
}

#[test]
fn event_on_the_forced_solution_matches_the_exact_crossing() {
    // y = 1.5 e^-t + (sin t - cos t)/2 falls through 0.8 once in (0, 2) (near 0.28 s).
    let mut ode = Dopri5::new(opts(1e-11, 1e-13), 0.0, Vector1::new(1.0));
    let stop = ode
        .advance(&mut Forced::default(), &Level(0.8, Direction::Falling), 2.0)
        .unwrap();
    let Stop::Event { index: 0, t } = stop else {
        panic!("no event: {stop:?}")
    };
    // Newton on the exact solution for the reference time.
    let mut r = t;
    for _ in 0..20 {
        let f = forced_exact(r) - 0.8;
        let df = -1.5 * (-r).exp() + 0.5 * (r.cos() + r.sin());
        r -= f / df;
    }
    assert!((t - r).abs() < 1e-10, "event at {t}, exact {r}");
    assert_eq!(ode.state().0, t);
    assert!(ode.state().1[0] <= 0.8, "state not on the after side");
    assert_eq!(ode.counters().events, 1);
}

/// `g = y - 0.8` counting its evaluations.
struct CountingLevel(std::cell::Cell<u32>);
impl EventFunctions<1> for CountingLevel {
    fn count(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, y: &SVector<f64, 1>, g: &mut [f64]) {
        self.0.set(self.0.get() + 1);
        g[0] = y[0] - 0.8;
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Falling
    }
}

#[test]
fn event_root_is_found_in_few_evaluations() {
    // Plain regula falsi creeps from one side; the Anderson–Björck variant with the tolerance
    // push closes a 1e-12 s bracket in a handful of evaluations.
    let mut ode = Dopri5::new(opts(1e-10, 1e-12), 0.0, Vector1::new(1.0));
    let ev = CountingLevel(std::cell::Cell::new(0));
    let stop = ode.advance(&mut Forced::default(), &ev, 2.0).unwrap();
    assert!(matches!(stop, Stop::Event { .. }));
    let per_step = ode.counters().accepted as u32 + 1; // g at each step end and at the start
    let root_evals = ev.0.get() - per_step;
    eprintln!("{root_evals} evaluations to locate the root");
    assert!(
        (1..=12).contains(&root_evals),
        "{root_evals} evaluations to locate one root"
    );
}
