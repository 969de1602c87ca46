//! FixedStep (RK4): order of convergence, exact landing, snapshots, errors, a stiff contact.

use nalgebra::{Vector1, Vector2};
use trrex_models::integrate::{FixedStep, IntegrationError, NoEvents, OdeSystem, Stop};

mod integrate_common;
use integrate_common::{assert_observed_order, forced_exact, Forced};

#[test]
fn observed_order_is_four() {
    // Largest error over a grid of output points, so that a zero crossing of the error at one
    // time cannot distort the ratio.
    let errors: Vec<f64> = [0.1, 0.05, 0.025]
        .iter()
        .map(|&h| {
            let mut ode = FixedStep::new(h, 0.0, Vector1::new(1.0));
            let mut worst: f64 = 0.0;
            for k in 1..=10 {
                let t = 0.4 * k as f64;
                ode.advance(&mut Forced::default(), &NoEvents, t).unwrap();
                worst = worst.max((ode.state().1[0] - forced_exact(t)).abs());
            }
            let c = ode.counters();
            assert_eq!(c.accepted, (4.0 / h).round() as u64);
            assert_eq!(c.rhs_evals, 4 * c.accepted);
            worst
        })
        .collect();
    assert_observed_order(&errors, 3.7..4.3);
}

#[test]
fn lands_on_t_end_exactly_with_equal_steps() {
    let mut ode = FixedStep::new(0.03, 0.0, Vector1::new(1.0));
    let mut sys = Forced::default();
    let mut t_end = 0.0;
    for _ in 0..25 {
        t_end += 0.1;
        assert_eq!(ode.advance(&mut sys, &NoEvents, t_end), Ok(Stop::Reached));
        assert_eq!(ode.state().0.to_bits(), t_end.to_bits());
        assert!(sys.t_max_eval <= t_end);
    }
    // 0.1 s at h ≤ 0.03 s: 4 equal steps each call.
    assert_eq!(ode.counters().accepted, 25 * 4);
    assert!((ode.state().1[0] - forced_exact(t_end)).abs() < 1e-7);
}

/// Oscillator `x'' = -x`.
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

#[test]
fn snapshot_continues_bit_identically() {
    let mut ode = FixedStep::new(1e-3, 0.0, Vector2::new(1.0, 0.0));
    ode.advance(&mut Oscillator, &NoEvents, 0.4321).unwrap();
    let mut copy = ode.clone();
    let mut restored: FixedStep<2> =
        postcard::from_bytes(&postcard::to_stdvec(&ode).unwrap()).unwrap();
    for k in 1..=3 {
        let t = 0.4321 + 0.25 * k as f64;
        for o in [&mut ode, &mut copy, &mut restored] {
            o.advance(&mut Oscillator, &NoEvents, t).unwrap();
        }
        let bits = |o: &FixedStep<2>| {
            let (t, y) = o.state();
            (t.to_bits(), y[0].to_bits(), y[1].to_bits())
        };
        assert_eq!(bits(&ode), bits(&copy));
        assert_eq!(bits(&ode), bits(&restored));
    }
}

struct NanAfter(f64);
impl OdeSystem<1> for NanAfter {
    fn rhs(&mut self, t: f64, y: &Vector1<f64>, dy: &mut Vector1<f64>) {
        dy[0] = if t >= self.0 { f64::NAN } else { -y[0] };
    }
}

#[test]
fn non_finite_is_reported_at_the_step_that_meets_it() {
    let mut ode = FixedStep::new(0.01, 0.0, Vector1::new(1.0));
    match ode.advance(&mut NanAfter(0.5), &NoEvents, 1.0) {
        Err(IntegrationError::NonFinite { t }) => assert!((0.49..0.5).contains(&t), "t = {t}"),
        other => panic!("expected NonFinite, got {other:?}"),
    }
    assert!(ode.state().1[0].is_finite());
}

#[test]
fn bad_inputs_are_errors() {
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let mut ode = FixedStep::new(h, 0.0, Vector1::new(1.0));
        assert!(matches!(
            ode.advance(&mut Forced::default(), &NoEvents, 1.0),
            Err(IntegrationError::BadInput(_))
        ));
    }
    let mut ode = FixedStep::new(1e-3, 1.0, Vector1::new(1.0));
    assert!(matches!(
        ode.advance(&mut Forced::default(), &NoEvents, 0.5),
        Err(IntegrationError::BadInput(_))
    ));
}

/// A 1 kg mass on a stiff penalty spring (k = 1e6 N/m): RK4 is stable below h ω ≈ 2.8 and
/// accurate at h = 0.2 · 2π/ω / 10; above the limit it blows up.
struct Spring {
    omega2: f64,
}
impl OdeSystem<2> for Spring {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -self.omega2 * y[0];
    }
}

#[test]
fn stiff_spring_stability_limit() {
    let omega: f64 = 1e3;
    let energy = |y: &Vector2<f64>| 0.5 * (y[1] * y[1] + omega * omega * y[0] * y[0]);
    let run = |h_omega: f64| {
        let mut ode = FixedStep::new(h_omega / omega, 0.0, Vector2::new(1e-3, 0.0));
        ode.advance(
            &mut Spring {
                omega2: omega * omega,
            },
            &NoEvents,
            0.5,
        )
        .unwrap();
        energy(ode.state().1) / energy(&Vector2::new(1e-3, 0.0))
    };
    let resolved = run(0.2 * std::f64::consts::TAU / 10.0);
    assert!((resolved - 1.0).abs() < 1e-3, "energy ratio {resolved}");
    let marginal = run(2.7);
    assert!(
        marginal < 1.0,
        "just inside the limit RK4 damps: {marginal}"
    );
    let unstable = run(2.9);
    assert!(unstable > 1e3, "beyond the limit it grows: {unstable}");
}
