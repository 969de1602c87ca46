//! Dissertation §3.3 design candidates on Earth and Mars terrains, all with the one candidate
//! setting ([`CylinderConfig::candidate`]: cubic profile, dynamic ranges). Actuation from rest
//! at t = 0 for 10 s (candidate 3: 15 s), as in the dissertation's simulations. The figures the
//! README gives are held at the precision it states them with ([`assert_stated`]).

mod stated;

use stated::assert_stated;
use trrex_models::cylinder::{CylinderConfig, Outputs, Simulation};

struct Run {
    theta_off: f64,
    mean_speed: f64,
    max_slip: f64,
    end: Outputs,
}

fn run(rover: &str, surface: &str, t_off: f64) -> Run {
    let mut sim = Simulation::new(CylinderConfig::candidate(rover, surface).unwrap()).unwrap();
    sim.set_actuate(true);
    let mut max_slip: f64 = 0.0;
    for k in 1..=(t_off * 100.0).round() as usize {
        sim.advance_to(k as f64 * 0.01).unwrap();
        max_slip = max_slip.max(sim.outputs().slip_ratio);
    }
    let o = sim.outputs();
    let r = Run {
        theta_off: o.theta,
        mean_speed: o.x / t_off,
        max_slip,
        end: o,
    };
    eprintln!(
        "{rover} on {surface}: θ(off) {:.2} rad, mean speed {:.3} m/s, max slip ratio {:.2}, \
         stall {:?}, slip {:?}, interference {:?}",
        r.theta_off, r.mean_speed, r.max_slip, o.stall_time, o.slip_time, o.interference_time
    );
    r
}

fn clean(r: &Run) -> bool {
    r.end.stall_time.is_none() && r.end.slip_time.is_none() && r.end.interference_time.is_none()
}

#[test]
fn candidate1_rolls_on_easy_terrain_and_stalls_on_sand() {
    let easy = run("candidate1", "earth_easy", 10.0);
    assert!(clean(&easy) && easy.theta_off > 3.0 * std::f64::consts::TAU);
    let sand = run("candidate1", "earth_sand", 10.0);
    assert!(sand.end.stall_time.is_some() && sand.theta_off < 1.0);
}

#[test]
fn candidate2_rolls_on_sand_and_climbs_three_degrees() {
    let sand = run("candidate2", "earth_sand", 10.0);
    assert!(clean(&sand) && sand.theta_off > std::f64::consts::TAU);
    let slope = run("candidate2", "earth_moderate_3deg", 10.0);
    assert!(
        clean(&slope) && slope.end.x > 1.5,
        "climbed {} m",
        slope.end.x
    );
}

#[test]
fn candidate2_cannot_keep_rolling_on_mars_sand() {
    // The dissertation reports a stall after about 6 s. Here candidate 2 reaches the friction
    // limit first (slip ratio ≥ 1 a few seconds in), so the no-slip solution is invalid from
    // then on: actuated rolling without slip cannot be kept up either way.
    let mars = run("candidate2", "mars_sand", 10.0);
    let t_fail = mars
        .end
        .stall_time
        .or(mars.end.slip_time)
        .expect("candidate 2 must fail on Mars");
    assert!(t_fail < 8.0, "failed only at {t_fail} s");
    let t_slip = mars.end.slip_time.expect("it reaches the friction limit");
    assert_stated(
        "candidate 2 on Mars sand: friction limit at, s",
        t_slip,
        4.7,
        1,
    );
}

#[test]
fn candidate3_keeps_rolling_on_mars_sand() {
    let mars = run("candidate3", "mars_sand", 15.0);
    assert!(clean(&mars), "slip ratio peaked at {}", mars.max_slip);
    assert!(
        (mars.mean_speed - 0.19).abs() < 0.04,
        "mean speed {} m/s",
        mars.mean_speed
    );
    assert_stated(
        "candidate 3 on Mars sand: mean speed, m/s",
        mars.mean_speed,
        0.195,
        3,
    );
}
