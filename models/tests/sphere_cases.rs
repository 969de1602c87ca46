//! Dissertation §4.3 case studies I and II with the one gait setting (`SPHERE_GAIT`), the
//! Table 4.1 rover and the prototype's leg actuator. Case III (steering around obstacles) is a
//! mission script: `tests/tests/sphere_missions.rs`.

use trrex_models::sphere::gait::GaitKind;
use trrex_models::sphere::{Outputs, Simulation, SphereConfig};

/// Runs `gait` on `env` with actuation on from 0 to `t_off` and off until `t_end`; returns the
/// outputs every 0.1 s.
fn run(env: &str, gait: GaitKind, t_off: f64, t_end: f64) -> Vec<Outputs> {
    let mut sim = Simulation::new(SphereConfig::case_study(env, gait).unwrap()).unwrap();
    sim.set_actuate(true);
    let mut out = vec![sim.outputs()];
    for k in 1..=(t_end * 10.0).round() as usize {
        let t = k as f64 * 0.1;
        if (t - t_off).abs() < 1e-9 {
            sim.advance_to(t).unwrap();
            sim.set_actuate(false);
        } else {
            sim.advance_to(t).unwrap();
        }
        out.push(sim.outputs());
    }
    out
}

fn mean_speed(o: &[Outputs], t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = o
        .iter()
        .filter(|o| o.t > t0 && o.t <= t1)
        .map(|o| o.speed)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// Case I (Table 4.2: Crr 0.05, mu_s 0.15): end-over-end with the pairs (1,5), (2,8), (3,7),
/// (4,6) builds up speed along a straight line.
#[test]
fn case_1_end_over_end_builds_speed_in_a_straight_line() {
    let o = run("case1", GaitKind::EndOverEnd, 20.0, 20.0);
    let last = o.last().unwrap();
    let (early, late) = (mean_speed(&o, 2.0, 8.0), mean_speed(&o, 14.0, 20.0));
    let lateral = o.iter().map(|o| o.position[1].abs()).fold(0.0, f64::max);
    eprintln!(
        "case I: {:.2} m in 20 s, mean speed {early:.3} m/s (2-8 s) → {late:.3} m/s (14-20 s), \
         lateral ≤ {lateral:.1e} m, {} slip phases",
        last.position[0], last.slip_phases
    );
    assert!(last.position[0] > 5.0);
    assert!(late > 1.2 * early, "speed builds up: {early} → {late}");
    assert!(lateral < 1e-9, "straight line: {lateral:e}");
    assert!(!last.interference && !last.stalled);
    // every pair took part
    for j in 0..8 {
        let max = o.iter().map(|o| o.gamma[j]).fold(0.0, f64::max);
        eprintln!("leg {} opened up to {max:.2} rad", j + 1);
        assert!(max > 1.0, "leg {} never opened", j + 1);
    }
}

/// Case II (Table 4.3: Crr 0.1): end-over-end stalls; rolling on the chassis reaches a steady
/// mean speed (dissertation: about 0.45 m/s) and halts soon after the legs stop.
#[test]
fn case_2_end_over_end_stalls_while_rolling_on_the_chassis_goes_on() {
    let eoe = run("case2", GaitKind::EndOverEnd, 20.0, 20.0);
    let last = eoe.last().unwrap();
    eprintln!(
        "case II end-over-end: stalled at {:?} s after {:.2} m",
        last.stall_time, last.position[0]
    );
    assert!(last.stalled && last.position[0] < 0.5);

    let oc = run("case2", GaitKind::OnChassis, 20.0, 23.0);
    let last = oc.last().unwrap();
    let (first, second) = (mean_speed(&oc, 5.0, 12.5), mean_speed(&oc, 12.5, 20.0));
    let mean = mean_speed(&oc, 5.0, 20.0);
    let stopped = oc
        .iter()
        .find(|o| o.t > 20.0 && o.speed < 0.01)
        .map(|o| o.t);
    let lateral = oc.iter().map(|o| o.position[1].abs()).fold(0.0, f64::max);
    eprintln!(
        "case II on the chassis: mean {mean:.3} m/s (5-12.5 s {first:.3}, 12.5-20 s \
         {second:.3}), {:.2} m, stopped below 1 cm/s at {stopped:?} s, lateral ≤ {lateral:.1e}, \
         {} slip phases",
        last.position[0], last.slip_phases
    );
    assert!((0.3..=0.6).contains(&mean), "mean speed {mean}");
    assert!(
        (first - second).abs() < 0.2 * mean,
        "steady: {first} vs {second}"
    );
    assert!(
        stopped.is_some_and(|t| t < 23.0),
        "halts quickly: {stopped:?}"
    );
    assert!(!last.interference && !last.stalled);
    assert!(lateral < 1e-9);
}
