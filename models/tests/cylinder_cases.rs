//! SPEC §1 validation cases 1-5 with ONE controller setting ([`PROTOTYPE_CONTROLLER`], piston
//! actuators opening [`PROTOTYPE_OPENING`]), and the dissertation §3.3 design candidates with
//! their own setting (cubic profile, see `candidate_config`).
//!
//! The setting was chosen once by a sweep of open angle × range × opening angle over all five
//! cases together (a wide region passes; the middle of it was taken); no physical parameter was
//! tuned.
//!
//! The figures of the README's table are held at the precision it states them with
//! ([`assert_stated`]).

mod stated;

use stated::assert_stated;
use trrex_models::cylinder::{
    ControllerMode, CylinderConfig, Outputs, Simulation, PROTOTYPE_CONTROLLER, PROTOTYPE_OPENING,
};

/// What a run showed.
#[derive(Debug, Default)]
struct Summary {
    /// Peak |θ̇| before the second leg opens (°/s).
    peak_before_second: f64,
    /// Peak |θ̇| during the run (°/s).
    peak: f64,
    /// θ at the end of actuation and at the end (rad).
    theta_off: f64,
    theta_end: f64,
    /// |θ̇| at the end (rad/s).
    omega_end: f64,
    /// Average speed of B during actuation (m/s).
    avg_speed: f64,
    /// Largest slip ratio seen.
    max_slip: f64,
    end: Outputs,
}

fn run(cfg: CylinderConfig, t_on: f64, t_off: f64, t_end: f64) -> Summary {
    let mut sim = Simulation::new(cfg).unwrap();
    let dt = 0.01;
    let mut s = Summary::default();
    let mut opened = [false; 4];
    let mut n_opened = 0;
    let mut x_on = 0.0;
    let mut k = 0;
    loop {
        let t = k as f64 * dt;
        if t > t_end + 1e-9 {
            break;
        }
        sim.advance_to(t).unwrap();
        if (t - t_on).abs() < 1e-9 {
            sim.set_actuate(true);
            x_on = sim.outputs().x;
        }
        if (t - t_off).abs() < 1e-9 {
            sim.set_actuate(false);
            s.theta_off = sim.outputs().theta;
            s.avg_speed = (sim.outputs().x - x_on) / (t_off - t_on);
        }
        let o = sim.outputs();
        for (op, gd) in opened.iter_mut().zip(o.gamma_dot) {
            if gd > 0.0 && !*op {
                *op = true;
                n_opened += 1;
            }
        }
        let w = o.omega.abs().to_degrees();
        if n_opened < 2 {
            s.peak_before_second = s.peak_before_second.max(w);
        }
        s.peak = s.peak.max(w);
        s.max_slip = s.max_slip.max(o.slip_ratio);
        k += 1;
    }
    s.end = sim.outputs();
    s.theta_end = s.end.theta;
    s.omega_end = s.end.omega.abs();
    s
}

fn prototype(leg: &str, surface: &str, mode: ControllerMode) -> CylinderConfig {
    let mut c = CylinderConfig::prototype(leg, surface).unwrap();
    c.controller_mode = mode;
    c
}

fn prototype_case(leg: &str, surface: &str, mode: ControllerMode, off: f64, end: f64) -> Summary {
    let c = prototype(leg, surface, mode);
    assert_eq!(c.controller, PROTOTYPE_CONTROLLER);
    assert_eq!(c.actuator.opening_angle, PROTOTYPE_OPENING);
    run(c, 5.0, off, end)
}

fn no_failure(s: &Summary) -> bool {
    s.end.interference_time.is_none() && s.end.stall_time.is_none() && s.end.slip_time.is_none()
}

fn report(name: &str, s: &Summary) {
    eprintln!(
        "{name}: peak before 2nd actuation {:.1} °/s, peak {:.1} °/s, θ(off) {:.2} rad, \
         mean speed {:.3} m/s, max slip ratio {:.2}, stall {:?}, interference {:?}",
        s.peak_before_second,
        s.peak,
        s.theta_off,
        s.avg_speed,
        s.max_slip,
        s.end.stall_time,
        s.end.interference_time
    );
}

#[test]
fn case1_leg_a_surface1_rolls_continuously() {
    let s = prototype_case("A", "surface1", ControllerMode::StaticRanges, 25.0, 27.0);
    report("case 1", &s);
    assert!(no_failure(&s), "{s:?}");
    assert!(
        s.theta_off > 4.0 * std::f64::consts::TAU,
        "only {} rad",
        s.theta_off
    );
    assert_stated("case 1: θ at 25 s, rad", s.theta_off, 40.0, 0);
}

#[test]
fn case2_leg_a_surface2_starts_then_stalls() {
    let s = prototype_case("A", "surface2", ControllerMode::StaticRanges, 25.0, 25.0);
    report("case 2", &s);
    let t_stall = s.end.stall_time.expect("case 2 must stall");
    assert!(s.peak > 1.0, "it starts to roll");
    assert!(t_stall > 5.0 && t_stall < 15.0, "stall at {t_stall}");
    assert!(s.end.interference_time.is_none() && s.end.slip_time.is_none());
    assert!(
        s.theta_off < std::f64::consts::PI,
        "it never gets going: θ = {}",
        s.theta_off
    );
    assert_stated("case 2: stall latched at, s", t_stall, 12.1, 1);
    assert_stated("case 2: θ reached, rad", s.theta_off, 1.0, 1);
}

#[test]
fn case3_leg_b_surface2_rolls_continuously() {
    let s = prototype_case("B", "surface2", ControllerMode::StaticRanges, 25.0, 27.0);
    report("case 3", &s);
    assert!(no_failure(&s), "{s:?}");
    assert!(
        s.theta_off > 4.0 * std::f64::consts::TAU,
        "only {} rad",
        s.theta_off
    );
    assert_stated("case 3: θ at 25 s, rad", s.theta_off, 37.0, 0);
}

#[test]
fn case4_leg_b_surface1_static_ranges_interfere_dynamic_ranges_do_not() {
    let st = prototype_case("B", "surface1", ControllerMode::StaticRanges, 25.0, 25.0);
    report("case 4 static", &st);
    let t_int = st
        .end
        .interference_time
        .expect("static ranges must interfere");
    assert!(
        t_int > 10.0,
        "interference once the speed has built up, at {t_int} s"
    );
    assert_stated("case 4: static ranges interfere at, s", t_int, 18.1, 1);
    let dy = prototype_case("B", "surface1", ControllerMode::DynamicRanges, 25.0, 28.0);
    report("case 4 dynamic", &dy);
    assert!(no_failure(&dy), "{dy:?}");
    assert!(
        dy.omega_end > 0.5,
        "it coasts on after actuation: {} rad/s",
        dy.omega_end
    );
}

#[test]
fn case5_leg_c_surface2_rolls_then_coasts_to_a_halt() {
    let s = prototype_case("C", "surface2", ControllerMode::StaticRanges, 15.0, 30.0);
    report("case 5", &s);
    assert!(no_failure(&s), "{s:?}");
    assert!(s.theta_off > std::f64::consts::TAU);
    assert!(s.omega_end < 1e-3, "halted: {} rad/s", s.omega_end);
    assert_stated("case 5: θ at 15 s, rad", s.theta_off, 18.0, 0);
}

#[test]
fn peak_speed_before_the_second_actuation_grows_a_b_c() {
    let peaks: Vec<f64> = ["A", "B", "C"]
        .iter()
        .map(|leg| {
            let s = prototype_case(leg, "surface2", ControllerMode::StaticRanges, 15.0, 12.0);
            s.peak_before_second
        })
        .collect();
    eprintln!("peak speed before the 2nd actuation on Surface 2 (°/s): A {:.1}, B {:.1}, C {:.1} (paper ~20, 50, 65)", peaks[0], peaks[1], peaks[2]);
    assert!(peaks[0] < peaks[1] && peaks[1] < peaks[2], "{peaks:?}");
    for (leg, (peak, stated)) in ["A", "B", "C"]
        .iter()
        .zip(peaks.iter().zip([21.9, 55.8, 73.5]))
    {
        assert_stated(&format!("peak speed of leg {leg}, °/s"), *peak, stated, 1);
    }
}
