//! The tether between two point-mass halves, integrated with Dopri5: momentum and energy
//! conservation of the free line, the taut phase of an elastic bounce against its closed form,
//! the energy balance through the winch's drum, the clutch and the drum stops.

use nalgebra::{SVector, Vector3};
use trrex_models::contact::restitution_from_damping_ratio;
use trrex_models::integrate::{
    Direction, Dopri5, Dopri5Options, EventFunctions, NoEvents, OdeSystem, Stop,
};
use trrex_models::params::ParamError;
use trrex_models::tether::{Attachment, Tether, TetherParams, TetherState};

/// State: p1, v1, p2, v2 (terrain frame), free length L₀, drum work W_drum, dissipated work
/// W_diss (J).
const N: usize = 15;
type State = SVector<f64, N>;

/// Two point masses joined by the tether, under uniform gravity along −z. `m1 = None` anchors
/// half 1 (infinite mass: it does not move).
struct Halves {
    tether: Tether,
    m1: Option<f64>,
    m2: f64,
    g: f64,
    command: f64,
}

fn v3(y: &State, i: usize) -> Vector3<f64> {
    Vector3::new(y[i], y[i + 1], y[i + 2])
}

impl Halves {
    fn tether_state(&self, y: &State) -> TetherState {
        let first = Attachment {
            position: v3(y, 0),
            velocity: v3(y, 3),
        };
        let second = Attachment {
            position: v3(y, 6),
            velocity: v3(y, 9),
        };
        self.tether.evaluate(y[12], self.command, &first, &second)
    }

    /// Kinetic + gravitational energy of the halves plus the line's elastic energy (J).
    fn energy(&self, y: &State) -> f64 {
        let s = self.tether_state(y);
        let half = |m: f64, i: usize| 0.5 * m * v3(y, i + 3).norm_squared() + m * self.g * y[i + 2];
        let e1 = self.m1.map_or(0.0, |m| half(m, 0));
        e1 + half(self.m2, 6) + self.tether.elastic_energy(&s)
    }

    fn momentum(&self, y: &State) -> (Vector3<f64>, Vector3<f64>) {
        let m1 = self.m1.expect("free halves");
        let (p1, p2) = (v3(y, 0), v3(y, 6));
        let (q1, q2) = (v3(y, 3) * m1, v3(y, 9) * self.m2);
        (q1 + q2, p1.cross(&q1) + p2.cross(&q2))
    }
}

impl OdeSystem<N> for Halves {
    fn rhs(&mut self, _t: f64, y: &State, dy: &mut State) {
        let s = self.tether_state(y);
        let gravity = Vector3::new(0.0, 0.0, -self.g);
        let a1 = match self.m1 {
            Some(m) => s.force_on_first() / m + gravity,
            None => Vector3::zeros(),
        };
        let a2 = s.force_on_second() / self.m2 + gravity;
        for k in 0..3 {
            dy[k] = if self.m1.is_some() { y[3 + k] } else { 0.0 };
            dy[3 + k] = a1[k];
            dy[6 + k] = y[9 + k];
            dy[9 + k] = a2[k];
        }
        dy[12] = s.free_length_rate;
        dy[13] = self.tether.drum_power(&s);
        dy[14] = self.tether.dissipation(&s);
    }
}

/// Fires when the line goes slack (chord falls to the free length).
struct Slack;
impl EventFunctions<N> for Slack {
    fn count(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, y: &State, g: &mut [f64]) {
        g[0] = (v3(y, 6) - v3(y, 0)).norm() - y[12];
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Falling
    }
}

fn params() -> TetherParams {
    TetherParams::builtin("trrex").expect("built-in tether set")
}

/// The built-in line with the clutch out of play (it would slip above 200 N and take energy
/// out through the drum, which the bounce tests do not want).
fn locked() -> TetherParams {
    TetherParams {
        tension_max: 1e12,
        ..params()
    }
}

/// [`locked`] without damping.
fn elastic() -> TetherParams {
    TetherParams {
        retardation_time: 0.0,
        ..locked()
    }
}

fn tight() -> Dopri5Options {
    Dopri5Options {
        rtol: 1e-12,
        atol: 1e-13,
        h_max: 1e-3,
        ..Default::default()
    }
}

/// Initial state: half 1 at the origin, half 2 at `p2`, velocities, free length `l0`.
fn state(p2: Vector3<f64>, v1: Vector3<f64>, v2: Vector3<f64>, l0: f64) -> State {
    let mut y = State::zeros();
    for k in 0..3 {
        y[3 + k] = v1[k];
        y[6 + k] = p2[k];
        y[9 + k] = v2[k];
    }
    y[12] = l0;
    y
}

/// Integrates to `t_end` in `samples` pieces, calling `check` at each sample.
fn run(
    sys: &mut Halves,
    y0: State,
    t_end: f64,
    samples: usize,
    mut check: impl FnMut(&Halves, f64, &State),
) {
    let mut ode = Dopri5::new(tight(), 0.0, y0);
    for i in 1..=samples {
        let t = t_end * i as f64 / samples as f64;
        assert_eq!(ode.advance(sys, &NoEvents, t).unwrap(), Stop::Reached);
        let (t, y) = ode.state();
        check(sys, t, y);
    }
}

#[test]
fn free_halves_conserve_momentum_and_energy_through_taut_and_slack_phases() {
    // Tumbling apart with a sideways component, in free space: the line goes taut, throws them
    // back, goes slack, and again. Without damping and with the drum held, KE + U is constant.
    let mut sys = Halves {
        tether: Tether::new(&elastic()),
        m1: Some(12.0),
        m2: 8.0,
        g: 0.0,
        command: 0.0,
    };
    let y0 = state(
        Vector3::new(9.9, 0.5, 0.0),
        Vector3::new(-0.4, 0.1, 0.2),
        Vector3::new(0.9, 0.3, -0.1),
        10.0,
    );
    let (e0, (p0, h0)) = (sys.energy(&y0), sys.momentum(&y0));
    let mut max_tension: f64 = 0.0;
    let mut slack_seen = false;
    run(&mut sys, y0, 20.0, 4000, |sys, t, y| {
        let s = sys.tether_state(y);
        max_tension = max_tension.max(s.tension);
        slack_seen |= s.strain < 0.0 && max_tension > 0.0;
        let (p, h) = sys.momentum(y);
        assert!(
            (p - p0).norm() < 1e-11,
            "t = {t}: momentum drift {}",
            (p - p0).norm()
        );
        assert!(
            (h - h0).norm() < 1e-10,
            "t = {t}: angular momentum drift {}",
            (h - h0).norm()
        );
        let e = sys.energy(y);
        assert!(
            (e - e0).abs() < 1e-9 * e0,
            "t = {t}: energy {e} J vs {e0} J"
        );
    });
    assert!(
        max_tension > 100.0,
        "the line never went properly taut: {max_tension} N"
    );
    assert!(slack_seen, "the line never went slack again");
}

/// The radial bounce: half masses `M1`, `M2` (kg), free length `L0` (m), approaching
/// relative speed `V` (m/s) along x from just taut, with zero total momentum.
const M1: f64 = 12.0;
const M2: f64 = 8.0;
const L0: f64 = 10.0;
const V: f64 = 1.5;

/// The two halves of the radial bounce on a line with parameters `p`, in free space.
fn bounce(p: &TetherParams) -> (Halves, State) {
    let sys = Halves {
        tether: Tether::new(p),
        m1: Some(M1),
        m2: M2,
        g: 0.0,
        command: 0.0,
    };
    let y0 = state(
        Vector3::new(L0, 0.0, 0.0),
        Vector3::new(-V * M2 / (M1 + M2), 0.0, 0.0),
        Vector3::new(V * M1 / (M1 + M2), 0.0, 0.0),
        L0,
    );
    (sys, y0)
}

/// Integrates from `y0` until the line goes slack; the time (s) and state there.
fn until_slack(sys: &mut Halves, y0: State) -> (f64, State) {
    let mut ode = Dopri5::new(tight(), 0.0, y0);
    let stop = ode.advance(sys, &Slack, 10.0).unwrap();
    let Stop::Event { t, .. } = stop else {
        panic!("the line never went slack: {stop:?}")
    };
    (t, *ode.state().1)
}

#[test]
fn elastic_bounce_lasts_half_a_period_and_returns_the_speed() {
    // Radial approach along x from just taut: the taut phase is half a period of the
    // two-mass oscillator, ω = √(k/μ), k = EA/L₀, μ = m₁m₂/(m₁+m₂), and the halves separate
    // again with the relative speed reversed (no damping).
    let (m1, m2, l0, v) = (M1, M2, L0, V);
    let p = elastic();
    let (mut sys, y0) = bounce(&p);
    let (t, y) = until_slack(&mut sys, y0);
    let mu = m1 * m2 / (m1 + m2);
    let omega = (p.axial_stiffness / l0 / mu).sqrt();
    let half_period = std::f64::consts::PI / omega;
    assert!(
        (t - half_period).abs() < 1e-9,
        "taut for {t} s, closed form {half_period} s"
    );
    let relative = y[9] - y[3];
    assert!(
        (relative + v).abs() < 1e-7,
        "relative speed after {relative} m/s, expected -{v}"
    );
}

#[test]
fn damped_bounce_matches_the_clamped_oscillator_and_the_energy_balance_closes() {
    // With damping from the first touch (ε_d = 0) and L₀ fixed, the line is a linear
    // spring-dashpot k = EA/L₀, c = k·τ, damping ratio ζ = ωτ/2, that lets go when its force
    // reaches zero: the contact module's closed-form restitution of exactly that oscillator.
    let (m1, m2, l0, v) = (M1, M2, L0, V);
    let p = TetherParams {
        damping_strain: 0.0,
        ..locked()
    };
    let (mut sys, y0) = bounce(&p);
    let e0 = sys.energy(&y0);
    let (_, y) = until_slack(&mut sys, y0);
    let mu = m1 * m2 / (m1 + m2);
    let zeta = 0.5 * p.retardation_time * (p.axial_stiffness / l0 / mu).sqrt();
    let expected = restitution_from_damping_ratio(zeta);
    let restitution = -(y[9] - y[3]) / v;
    assert!(
        (restitution - expected).abs() < 1e-6,
        "restitution {restitution}, clamped oscillator with zeta = {zeta}: {expected}"
    );
    let lost = y[14];
    assert!(lost > 0.0, "nothing dissipated: {lost} J");
    let e = sys.energy(&y);
    assert!(
        (e + lost - e0).abs() < 1e-9 * e0,
        "KE + U = {e} J, dissipated {lost} J, initial {e0} J"
    );
}

#[test]
fn a_hard_bounce_slips_the_clutch_and_the_drum_takes_the_energy() {
    // The same bounce with the built-in 200 N clutch: the peak tension (~870 N elastic) slips
    // it, the free length grows, and KE + U + drum work + dissipation stays constant.
    let (mut sys, y0) = bounce(&params());
    let e0 = sys.energy(&y0);
    let (_, y) = until_slack(&mut sys, y0);
    assert!(
        y[12] > L0 + 1e-3,
        "the clutch paid out only {} m",
        y[12] - L0
    );
    assert!(y[13] > 0.0, "the drum absorbed {} J", y[13]);
    let balance = sys.energy(&y) + y[13] + y[14] - e0;
    assert!(balance.abs() < 1e-9 * e0, "balance {balance} J of {e0} J");
}

/// A 10 kg half hanging on the line from an anchored drum, Mars gravity, released at rest at
/// the static stretch for free length `l0`.
fn hanging(command: f64, g: f64, m2: f64, l0: f64) -> (Halves, State) {
    let p = params();
    let sys = Halves {
        tether: Tether::new(&p),
        m1: None,
        m2,
        g,
        command,
    };
    let stretch = m2 * g / p.axial_stiffness;
    let y0 = state(
        Vector3::new(0.0, 0.0, -l0 * (1.0 + stretch)),
        Vector3::zeros(),
        Vector3::zeros(),
        l0,
    );
    (sys, y0)
}

#[test]
fn winch_hauls_a_hanging_half_and_the_drum_supplies_the_energy() {
    // Hauling in at 0.1 m/s (below the 0.2 m/s limit): the half rises at the drum's surface
    // speed, the tension settles at its weight, and the drum's work equals the rise in the
    // half's energy plus the line's, less what the damper took.
    let (m2, g) = (10.0, 3.711);
    let (mut sys, y0) = hanging(-0.1, g, m2, 8.0);
    let e0 = sys.energy(&y0);
    let mut last = y0;
    run(&mut sys, y0, 20.0, 200, |sys, t, y| {
        let s = sys.tether_state(y);
        assert!(s.tension >= 0.0);
        let balance = sys.energy(y) - e0 + y[13] + y[14];
        assert!(
            balance.abs() < 1e-7 * (1.0 + y[13].abs()),
            "t = {t}: balance {balance} J"
        );
        last = *y;
    });
    let s = sys.tether_state(&last);
    assert!(
        (last[12] - 6.0).abs() < 1e-9,
        "free length {} m after 20 s",
        last[12]
    );
    assert!(
        (s.tension - m2 * g).abs() < 0.05 * m2 * g,
        "tension {} N",
        s.tension
    );
    assert!((last[11] - 0.1).abs() < 2e-3, "rising at {} m/s", last[11]);
    assert!(
        last[13] < 0.0,
        "hauling in takes work from the drum: {} J",
        last[13]
    );
    // The work is close to lifting the weight by 2 m.
    assert!(
        (-last[13] - m2 * g * 2.0).abs() < 0.02 * m2 * g * 2.0,
        "drum work {} J",
        last[13]
    );
}

#[test]
fn paying_out_lowers_the_half_at_the_commanded_speed_and_the_drum_absorbs_energy() {
    let (m2, g) = (10.0, 3.711);
    let (mut sys, y0) = hanging(0.15, g, m2, 2.0);
    let e0 = sys.energy(&y0);
    // Sampled every 0.1 ms through the start-up, then every 0.1 s.
    let mut slipped = false;
    let mut ode = Dopri5::new(tight(), 0.0, y0);
    let times = (1..=5000)
        .map(|i| i as f64 * 1e-4)
        .chain((6..=200).map(|i| i as f64 * 0.1));
    for t in times {
        ode.advance(&mut sys, &NoEvents, t).unwrap();
        slipped |= sys.tether_state(ode.state().1).slipping;
    }
    let last = *ode.state().1;
    // Starting to pay out from rest drops the half into free fall for a moment; the line
    // catches it with a jerk above the clutch's 200 N, and the clutch pays out a little extra.
    assert!(slipped, "the start-up jerk never slipped the clutch");
    assert!(
        last[12] > 5.0 && last[12] < 5.001,
        "free length {} m",
        last[12]
    );
    assert!(
        (last[11] + 0.15).abs() < 2e-3,
        "descending at {} m/s",
        -last[11]
    );
    assert!(last[13] > 0.0, "the brake absorbs energy: {} J", last[13]);
    let balance = sys.energy(&last) - e0 + last[13] + last[14];
    assert!(balance.abs() < 1e-7 * last[13], "balance {balance} J");
}

#[test]
fn an_overload_slips_the_clutch_instead_of_the_line() {
    // 300 N on a clutch set to 200 N: hauling in at 0.1 m/s, the clutch pays out
    // (300 − 200)/2000 = 0.05 m/s, so the half still rises, at 0.05 m/s.
    let p = params();
    let g = 3.711;
    let m2 = 300.0 / g;
    let (mut sys, y0) = hanging(-0.1, g, m2, 8.0);
    let mut last = y0;
    run(&mut sys, y0, 20.0, 20, |_, _, y| last = *y);
    let s = sys.tether_state(&last);
    assert!(s.slipping, "the clutch does not slip at {} N", s.tension);
    let expected = -0.1 + (300.0 - p.tension_max) / p.clutch_damping;
    assert!(
        (s.free_length_rate - expected).abs() < 1e-3,
        "reel rate {} m/s, expected {expected}",
        s.free_length_rate
    );
    assert!((s.tension - 300.0).abs() < 3.0, "tension {} N", s.tension);
}

#[test]
fn hauling_in_stops_at_the_full_drum() {
    let p = params();
    let (mut sys, y0) = hanging(-0.2, 3.711, 10.0, 1.0);
    let mut last = y0;
    run(&mut sys, y0, 10.0, 100, |_, t, y| {
        assert!(
            y[12] >= p.length_min - 1e-6,
            "t = {t}: free length {} m",
            y[12]
        );
        last = *y;
    });
    let s = sys.tether_state(&last);
    assert!(s.at_stop && s.free_length_rate == 0.0);
    assert!((last[12] - p.length_min).abs() < 1e-6);
}

#[test]
fn the_line_never_pushes_over_a_grid_of_states() {
    let tether = Tether::new(&params());
    let mut worst: f64 = 0.0;
    for d in [0.0, 4.0, 9.999, 10.0, 10.0005, 10.01, 11.0] {
        for rate in [-50.0, -1.0, -0.01, 0.0, 0.01, 1.0, 50.0] {
            for command in [-1.0, -0.1, 0.0, 0.1, 1.0, f64::NAN] {
                let first = Attachment {
                    position: Vector3::zeros(),
                    velocity: Vector3::zeros(),
                };
                let second = Attachment {
                    position: Vector3::new(d, 0.0, 0.0),
                    velocity: Vector3::new(rate, 0.0, 0.0),
                };
                let s = tether.evaluate(10.0, command, &first, &second);
                assert!(s.tension >= 0.0 && s.tension.is_finite(), "{s:?}");
                if s.strain <= 0.0 {
                    assert_eq!(s.tension, 0.0, "slack line pulls: {s:?}");
                }
                assert!(
                    tether.dissipation(&s) >= -1e-9,
                    "negative dissipation: {s:?}"
                );
                worst = worst.max(s.tension);
            }
        }
    }
    assert!(worst > 0.0);
}

#[test]
fn parameter_files_are_validated_by_field() {
    let p = params();
    assert_eq!(p.axial_stiffness, 7.0e5);
    let bad = TetherParams {
        axial_stiffness: -1.0,
        ..p
    };
    match bad.validate() {
        Err(ParamError::Invalid { field, .. }) => assert_eq!(field, "tether.axial_stiffness"),
        other => panic!("{other:?}"),
    }
    let inverted = TetherParams {
        length_max: 0.1,
        ..p
    };
    assert!(
        matches!(inverted.validate(), Err(ParamError::Invalid { field, .. }) if field == "tether.length_max")
    );
    let text = "[tether]\naxial_stiffness = 1.0\nstiffnes = 2.0\n";
    let err = TetherParams::from_toml("my.toml", text)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("my.toml") && err.contains("stiffnes") && err.contains("line 3"),
        "{err}"
    );
    assert!(matches!(
        TetherParams::builtin("nylon"),
        Err(ParamError::UnknownSet(_))
    ));
}
