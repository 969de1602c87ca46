//! [`LookAhead`]: integrating across communication points, answering them from the dense output,
//! with events beyond a point held back until a call reaches them and limits never crossed.
//!
//! The scenario: a damped, driven oscillator `x'' = -x - 0.1 x' + a(t) sin(1.3 t)` whose drive
//! amplitude `a` drops from 1 to 0.5 at a breakpoint (`T_SWITCH`, the driver's limit), with a
//! "kick" event (x rising through 0.3 halves and reverses the velocity: the handler changes the
//! state). Communication points are binary fractions of a second so that the same times are
//! bit-identical however they are reached.

use nalgebra::Vector2;
use trrex_models::integrate::{
    Direction, Dopri5, Dopri5Options, EventFunctions, IntegrationError, LookAhead, OdeSystem,
    Reach, Stepper, Stop,
};

/// Time of the drive's amplitude switch (s): a breakpoint the integrator must not cross.
const T_SWITCH: f64 = 2.5;
/// End of every run (s).
const T_END: f64 = 8.0;

/// The oscillator; records the latest time its right-hand side was evaluated at.
#[derive(Default)]
struct Oscillator {
    t_max_eval: f64,
    evals: u64,
}

impl OdeSystem<2> for Oscillator {
    fn rhs(&mut self, t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        self.t_max_eval = self.t_max_eval.max(t);
        self.evals += 1;
        let amplitude = if t < T_SWITCH { 1.0 } else { 0.5 };
        dy[0] = y[1];
        dy[1] = -y[0] - 0.1 * y[1] + amplitude * (1.3 * t).sin();
    }
}

/// The kick: x rising through 0.3.
struct Kick;
impl EventFunctions<2> for Kick {
    fn count(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, y: &Vector2<f64>, g: &mut [f64]) {
        g[0] = y[0] - 0.3;
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Rising
    }
}

fn options() -> Dopri5Options {
    Dopri5Options {
        rtol: 1e-9,
        atol: 1e-11,
        h_max: 0.2,
        ..Default::default()
    }
}

fn look_ahead() -> LookAhead<2> {
    let y0 = Vector2::new(0.0, 0.8);
    LookAhead::new(Stepper::Adaptive(Dopri5::new(options(), 0.0, y0)))
}

fn limit(t: f64) -> f64 {
    if t < T_SWITCH {
        T_SWITCH
    } else {
        f64::INFINITY
    }
}

/// What a run saw: the answers at the recorded times, event times, limits reached.
#[derive(Debug, Default, PartialEq)]
struct Run {
    answers: Vec<(f64, [u64; 2])>,
    kicks: Vec<f64>,
    limits: Vec<f64>,
    rhs_evals: u64,
}

/// Drives `la` to `T_END` in calls of `h` (s), as a model driver does (handles kicks, restarts
/// at the limit), recording the answer every `record` (s).
fn drive(la: &mut LookAhead<2>, h: f64, record: f64) -> Run {
    let mut run = Run::default();
    let mut sys = Oscillator::default();
    let n = (T_END / h).round() as usize;
    for k in 1..=n {
        let t_end = k as f64 * h;
        loop {
            match la.advance(&mut sys, &Kick, t_end, limit).unwrap() {
                Reach::Target => break,
                Reach::Limit => {
                    run.limits.push(la.state().0);
                    la.restart();
                }
                Reach::Event { index: 0, t } => {
                    run.kicks.push(t);
                    let y = *la.state().1;
                    la.set_state(t, Vector2::new(y[0], -0.5 * y[1]));
                }
                other => panic!("unexpected {other:?}"),
            }
        }
        assert_eq!(la.state().0, t_end, "the public point is at the call's end");
        if (t_end / record).fract() == 0.0 {
            let y = la.state().1;
            run.answers.push((t_end, [y[0].to_bits(), y[1].to_bits()]));
        }
    }
    run.rhs_evals = la.counters().rhs_evals;
    assert_eq!(run.rhs_evals, sys.evals);
    run
}

#[test]
fn answers_do_not_depend_on_where_the_communication_points_are() {
    let record = 0.25;
    let runs: Vec<Run> = [1.0 / 1024.0, 1.0 / 128.0, 1.0 / 16.0, record]
        .iter()
        .map(|&h| drive(&mut look_ahead(), h, record))
        .collect();
    let reference = &runs[3];
    assert!(reference.kicks.len() >= 3, "kicks: {:?}", reference.kicks);
    assert_eq!(reference.limits, vec![T_SWITCH]);
    for (run, h) in runs.iter().zip(["1/1024", "1/128", "1/16"]) {
        assert_eq!(
            run, reference,
            "calls of {h} s: same steps, same answers, same work as calls of {record} s"
        );
    }
}

#[test]
fn answers_agree_with_landing_on_every_point_at_a_fraction_of_the_work() {
    let h = 1.0 / 1024.0;
    let mut exact = look_ahead();
    exact.set_enabled(false);
    let (across, landing) = (drive(&mut look_ahead(), h, h), drive(&mut exact, h, h));
    assert_eq!(across.answers.len(), landing.answers.len());
    let worst = across
        .answers
        .iter()
        .zip(&landing.answers)
        .flat_map(|((_, a), (_, b))| {
            (0..2).map(|i| (f64::from_bits(a[i]) - f64::from_bits(b[i])).abs())
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-7, "largest difference {worst:e}");
    for (a, b) in across.kicks.iter().zip(&landing.kicks) {
        assert!((a - b).abs() < 1e-8, "kick at {a} vs {b}");
    }
    assert_eq!(across.kicks.len(), landing.kicks.len());
    assert!(
        across.rhs_evals * 10 < landing.rhs_evals,
        "{} evaluations across the points vs {} landing on each",
        across.rhs_evals,
        landing.rhs_evals
    );
}

#[test]
fn disabled_it_is_dopri5_advance_call_by_call() {
    let mut la = look_ahead();
    la.set_enabled(false);
    let mut plain = Dopri5::new(options(), 0.0, Vector2::new(0.0, 0.8));
    let (mut s1, mut s2) = (Oscillator::default(), Oscillator::default());
    for k in 1..=350 {
        let t = k as f64 * 1e-3; // before the first kick (0.38 s) and the switch
        assert_eq!(la.advance(&mut s1, &Kick, t, limit).unwrap(), Reach::Target);
        assert_eq!(plain.advance(&mut s2, &Kick, t).unwrap(), Stop::Reached);
        assert_eq!(la.state().1, plain.state().1, "t = {t}");
        assert_eq!(la.ahead(), 0.0);
    }
    assert_eq!(la.counters(), plain.counters());
}

/// The first kick of the one-call run and the point it is held back from.
fn first_kick() -> f64 {
    drive(&mut look_ahead(), 0.25, 0.25).kicks[0]
}

#[test]
fn an_event_beyond_the_point_waits_for_a_call_that_reaches_it() {
    let t_kick = first_kick();
    let mut la = look_ahead();
    let mut sys = Oscillator::default();
    // Walk up to the kick in small calls until the integrator has located it ahead.
    let h = 1.0 / 1024.0;
    let mut t = 0.0;
    while t + h < t_kick {
        t += h;
        assert_eq!(
            la.advance(&mut sys, &Kick, t, limit).unwrap(),
            Reach::Target
        );
        assert!(
            la.state().1[0] < 0.3,
            "the state at the point is before the kick"
        );
        if la.stepper().state().0 == t_kick {
            break;
        }
    }
    assert_eq!(
        la.stepper().state().0,
        t_kick,
        "the integrator stopped at the event ahead of the public point"
    );
    assert!(la.ahead() > 0.0);
    // A call beyond the kick reports it at its time, with the state there.
    let reach = la.advance(&mut sys, &Kick, t_kick + 0.1, limit).unwrap();
    assert_eq!(
        reach,
        Reach::Event {
            index: 0,
            t: t_kick
        }
    );
    assert_eq!(la.state().0, t_kick);
    assert!((la.state().1[0] - 0.3).abs() < 1e-9);
}

#[test]
fn restart_continues_from_the_answered_point() {
    let mut la = look_ahead();
    let mut sys = Oscillator::default();
    let t1 = 0.3;
    la.advance(&mut sys, &Kick, t1, limit).unwrap();
    assert!(
        la.ahead() > 0.0,
        "the last step covers t1 and ends beyond it"
    );
    let y1 = *la.state().1;
    la.restart();
    assert_eq!(la.ahead(), 0.0);
    assert_eq!(la.stepper().state().1, &y1);
    // From here it is an integrator started fresh at (t1, y1) with the step it proposed (a
    // restart keeps the proposed step; a new integrator would choose one).
    let h = match la.stepper() {
        Stepper::Adaptive(d) => d.step_size(),
        Stepper::Fixed(_) => unreachable!(),
    };
    let mut d = Dopri5::new(options(), t1, y1);
    d.set_step_size(h);
    let mut fresh = LookAhead::new(Stepper::Adaptive(d));
    let mut other = Oscillator::default();
    for k in 1..=100 {
        let t = t1 + k as f64 * 0.01;
        let (a, b) = (
            la.advance(&mut sys, &Kick, t, limit).unwrap(),
            fresh.advance(&mut other, &Kick, t, limit).unwrap(),
        );
        assert_eq!(a, b);
        if let Reach::Event { t, .. } = a {
            let y = *la.state().1;
            la.set_state(t, Vector2::new(y[0], -0.5 * y[1]));
            fresh.set_state(t, Vector2::new(y[0], -0.5 * y[1]));
            continue;
        }
        assert_eq!(la.state(), fresh.state(), "t = {t}");
    }
}

#[test]
fn the_integrator_never_crosses_a_limit_and_runs_at_most_one_step_ahead() {
    let mut la = look_ahead();
    let mut sys = Oscillator::default();
    let h = 1.0 / 1024.0;
    let mut t = 0.0;
    let mut limits = 0;
    while t < T_END {
        t += h;
        loop {
            match la.advance(&mut sys, &Kick, t, limit).unwrap() {
                Reach::Target => break,
                Reach::Limit => {
                    assert_eq!(la.state().0, T_SWITCH);
                    limits += 1;
                    la.restart();
                }
                Reach::Event { t, .. } => {
                    let y = *la.state().1;
                    la.set_state(t, Vector2::new(y[0], -0.5 * y[1]));
                }
            }
        }
        if t <= T_SWITCH {
            assert!(
                sys.t_max_eval <= T_SWITCH,
                "evaluated at {} s",
                sys.t_max_eval
            );
        }
        assert!(
            sys.t_max_eval <= t + options().h_max,
            "evaluated at {} s, more than h_max beyond the point {t} s",
            sys.t_max_eval
        );
    }
    assert_eq!(limits, 1);
}

#[test]
fn a_snapshot_taken_ahead_continues_bit_identically() {
    let mut la = look_ahead();
    let mut sys = Oscillator::default();
    la.advance(&mut sys, &Kick, 0.3, limit).unwrap();
    assert!(la.ahead() > 0.0);
    let copy = la.clone();
    let bytes = postcard::to_stdvec(&la).unwrap();
    let restored: LookAhead<2> = postcard::from_bytes(&bytes).unwrap();
    let mut continued = Vec::new();
    for mut x in [la, copy, restored] {
        let mut s = Oscillator::default();
        let mut seen = Vec::new();
        for k in 1..=500 {
            let t = 0.3 + k as f64 / 64.0;
            match x.advance(&mut s, &Kick, t, limit).unwrap() {
                Reach::Target => {}
                Reach::Limit => x.restart(),
                Reach::Event { t, .. } => {
                    let y = *x.state().1;
                    x.set_state(t, Vector2::new(y[0], -0.5 * y[1]));
                }
            }
            seen.push((x.state().0.to_bits(), x.state().1[0].to_bits()));
        }
        continued.push((seen, x.counters()));
    }
    assert_eq!(continued[0], continued[1], "clone");
    assert_eq!(continued[0], continued[2], "serialized and restored");
}

#[test]
fn bad_times_are_errors_and_lose_nothing() {
    let mut la = look_ahead();
    let mut sys = Oscillator::default();
    la.advance(&mut sys, &Kick, 0.3, limit).unwrap();
    let before = la.clone();
    for t in [f64::NAN, f64::INFINITY, 0.2] {
        assert!(matches!(
            la.advance(&mut sys, &Kick, t, limit),
            Err(IntegrationError::BadInput(_))
        ));
    }
    assert_eq!(la.state(), before.state());
    // After a restart the limit is asked for again: one that is not after the point is refused.
    la.restart();
    for bad in [f64::NAN, 0.3, 0.1] {
        assert!(matches!(
            la.advance(&mut sys, &Kick, 0.4, |_| bad),
            Err(IntegrationError::BadInput(_))
        ));
        assert_eq!(la.state(), before.state());
    }
}
