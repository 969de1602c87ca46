//! Slip/no-slip switching located as events, checked against closed-form results, and the
//! failure flags (lift-off, ground interference) raised without NaN.

use trrex_models::sphere::dynamics::OMEGA;
use trrex_models::sphere::gait::GaitKind;
use trrex_models::sphere::geometry::{Geometry, LegMotion, LEGS, V3};
use trrex_models::sphere::params::Environment;
use trrex_models::sphere::{Simulation, SphereConfig};

fn closed_rover(env: Environment) -> SphereConfig {
    let mut cfg = SphereConfig::case_study("case1", GaitKind::External).unwrap();
    cfg.env = env;
    cfg.integrator.rtol = 1e-10;
    cfg.integrator.atol = 1e-11;
    cfg
}

/// System inertia about the y axis through B with all legs closed (principal: the closed rover
/// is mirror-symmetric in all three chassis planes).
fn inertia_y(cfg: &SphereConfig) -> f64 {
    let g = Geometry::new(&cfg.rover);
    let poses = std::array::from_fn(|j| g.pose(j, 0.0));
    g.leg_sums(&V3::zeros(), &poses, &LegMotion::default())
        .i_sys[(1, 1)]
}

/// A sphere thrown along the ground without spin (the bowling-ball problem): kinetic friction
/// slows it and spins it up until the contact point comes to rest, then it rolls. Angular
/// momentum about the contact line is conserved throughout (friction acts at the contact, no
/// rolling resistance), so the rolling speed is `m R² v0 / (I + m R²)`, reached at
/// `t* = (v0 − v_f)/(mu_k g)`.
#[test]
fn a_sliding_sphere_starts_rolling_where_theory_says() {
    let env = Environment {
        g: 3.711,
        crr: 0.0,
        mu_s: 0.15,
        mu_k: 0.12,
        beta: 0.0,
    };
    let mut cfg = closed_rover(env);
    let v0 = 1.0;
    cfg.slide0 = [v0, 0.0];
    let (i, m, r) = (inertia_y(&cfg), Geometry::new(&cfg.rover).total_mass(), 0.5);
    let v_f = m * r * r * v0 / (i + m * r * r);
    let t_star = (v0 - v_f) / (env.mu_k * env.g);
    let mut sim = Simulation::new(cfg).unwrap();
    assert!(sim.outputs().slipping, "starts sliding");
    sim.advance_to(0.5 * t_star).unwrap();
    let o = sim.outputs();
    assert!(o.slipping);
    assert!((o.velocity[0] - (v0 - env.mu_k * env.g * 0.5 * t_star)).abs() < 1e-8);
    assert!(
        (o.f_fr - env.mu_k * o.f_n).abs() < 1e-8,
        "kinetic friction mu_k F_N"
    );
    sim.advance_to(2.0 * t_star).unwrap();
    let o = sim.outputs();
    assert!(!o.slipping, "rolls again");
    assert!(
        o.contact_speed < 1e-9,
        "contact at rest: {}",
        o.contact_speed
    );
    assert!(
        (o.velocity[0] - v_f).abs() < 1e-7,
        "v {} vs {v_f}",
        o.velocity[0]
    );
    let w_y = sim.state()[OMEGA + 1];
    assert!((w_y * r - v_f).abs() < 1e-7);
    // the switch was located where the contact speed fell through the tolerance (1 mm/s)
    let t_switch = t_star - 1e-3 / (env.mu_k * env.g * (1.0 + m * r * r / i));
    assert!(sim.counters().events >= 1);
    eprintln!("v_f = {v_f} m/s, t* = {t_star} s, switch expected at {t_switch} s");
}

/// Released on a slope steeper than the no-slip limit `tan β = mu_s (1 + m R²/I)`, the sphere
/// slides from the first instant and B accelerates at `g (sin β − mu_k cos β)`; below it, it
/// rolls with `g sin β m R²/(I + m R²)`.
#[test]
fn slope_slip_onset_follows_the_friction_limit() {
    let base = Environment {
        g: 3.711,
        crr: 0.0,
        mu_s: 0.15,
        mu_k: 0.12,
        beta: 0.0,
    };
    let cfg = closed_rover(base);
    let (i, m, r) = (inertia_y(&cfg), Geometry::new(&cfg.rover).total_mass(), 0.5);
    let limit = (base.mu_s * (1.0 + m * r * r / i)).atan();
    for (beta, slips) in [(limit * 1.02, true), (limit * 0.98, false)] {
        let mut cfg = closed_rover(base.with_slope(beta));
        cfg.pose.yaw = 0.0;
        let mut sim = Simulation::new(cfg).unwrap();
        sim.advance_to(1.0).unwrap();
        let o = sim.outputs();
        assert_eq!(o.slipping, slips, "beta {beta}");
        let a = if slips {
            base.g * (beta.sin() - base.mu_k * beta.cos())
        } else {
            base.g * beta.sin() * m * r * r / (i + m * r * r)
        };
        // the terrain rises toward +x: the sphere moves toward −x
        assert!(
            (o.velocity[0] + a).abs() < 1e-8,
            "{} vs {}",
            o.velocity[0],
            -a
        );
    }
}

/// The single-contact model cannot leave the ground: when F_N reaches zero it says so and goes
/// on without NaN.
#[test]
fn lift_off_is_flagged_and_stays_finite() {
    let mut cfg = closed_rover(Environment {
        g: 3.711,
        crr: 0.0,
        mu_s: 5.0,
        mu_k: 4.0,
        beta: 0.0,
    });
    cfg.legs0 = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]; // one side open: CoM off centre
    cfg.pose.roll = -std::f64::consts::FRAC_PI_2;
    cfg.omega0 = [0.0, 0.0, 12.0]; // rolling fast on the chassis
    let mut sim = Simulation::new(cfg).unwrap();
    sim.advance_to(2.0).unwrap();
    let o = sim.outputs();
    assert!(o.lifted && o.lift_time.is_some(), "lift-off flagged");
    assert!(sim.state().iter().all(|v| v.is_finite()));
    assert!(o.f_n.is_finite());
}

/// Opening a leg whose tip rests on the ground (the sphere stands on the tips of legs 3, 4, 6,
/// 7 at the start) swings it into the terrain: interference, naming the leg.
#[test]
fn opening_a_leg_into_the_ground_is_interference() {
    let mut sim =
        Simulation::new(SphereConfig::case_study("case1", GaitKind::External).unwrap()).unwrap();
    sim.set_leg_command(3, 1.0).unwrap();
    sim.advance_to(1.0).unwrap();
    let o = sim.outputs();
    assert!(o.interference, "interference flagged");
    assert_eq!(o.interference_leg, Some(4));
    assert!(o.interference_time.unwrap() < 0.2);
    // an upper leg opens freely
    let mut sim =
        Simulation::new(SphereConfig::case_study("case1", GaitKind::External).unwrap()).unwrap();
    sim.set_leg_command(0, 1.0).unwrap();
    sim.advance_to(1.0).unwrap();
    assert!(!sim.outputs().interference);
    assert!(sim.outputs().gamma[0] > 1.9);
}

#[test]
fn bad_inputs_are_refused_and_change_nothing() {
    let mut sim =
        Simulation::new(SphereConfig::case_study("case1", GaitKind::External).unwrap()).unwrap();
    sim.advance_to(0.5).unwrap();
    let before = sim.state().clone_owned();
    assert!(sim.set_leg_command(0, f64::NAN).is_err());
    assert!(sim.set_leg_command(LEGS, 1.0).is_err());
    assert!(sim.advance_to(0.2).is_err());
    assert!(sim.advance_to(f64::INFINITY).is_err());
    assert_eq!(*sim.state(), before);
}
