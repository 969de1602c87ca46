//! The cylinder driver integrates across communication points (`integrate::LookAhead`): an
//! importer's 1 ms steps cost what a free run costs, answers agree with landing on every point,
//! and a snapshot taken while the integrator is ahead continues bit for bit.
//!
//! Paper case 1 (leg A, Surface 1, the built-in controller actuating from 5 s to 25 s, 30 s).
//! Communication steps are 1/1024 s so that 5 s and 25 s are communication points exactly.

use trrex_models::cylinder::{CylinderConfig, Outputs, Simulation};

const H: f64 = 1.0 / 1024.0;

/// Case 1, integrating across communication points (the default) or landing on each.
fn case1(look_ahead: bool) -> Simulation {
    let mut sim = Simulation::new(CylinderConfig::prototype("A", "surface1").unwrap()).unwrap();
    if !look_ahead {
        sim.set_look_ahead(false);
    }
    sim
}

/// Runs case 1 to `t_end` in communication steps of `H` as an importer does (the input set at
/// every point, to the value it has), calling `at` after each step.
fn stepped(sim: &mut Simulation, t_end: f64, mut at: impl FnMut(f64, &Simulation)) {
    let n = (t_end / H).round() as usize;
    let k0 = (sim.time() / H).round() as usize;
    for k in k0..n {
        let t = k as f64 * H;
        sim.set_actuate((5.0..25.0).contains(&t));
        sim.advance_to((k + 1) as f64 * H).unwrap();
        at((k + 1) as f64 * H, sim);
    }
}

/// Case 1 in three calls, switching the controller at 5 s and 25 s.
fn free_run() -> Simulation {
    let mut sim = case1(true);
    sim.advance_to(5.0).unwrap();
    sim.set_actuate(true);
    sim.advance_to(25.0).unwrap();
    sim.set_actuate(false);
    sim.advance_to(30.0).unwrap();
    sim
}

#[test]
fn one_ms_communication_steps_cost_what_a_free_run_costs() {
    let free = free_run();
    let mut sim = case1(true);
    stepped(&mut sim, 30.0, |_, _| {});
    let (a, b) = (sim.counters(), free.counters());
    assert_eq!(a, b, "same steps, events and right-hand-side evaluations");
    assert_eq!(
        sim.outputs(),
        free.outputs(),
        "the same trajectory, bit for bit"
    );
    assert!(a.events > 100, "the controller acted: {} events", a.events);
    // Landing on every point (the integrator's behaviour without the look-ahead) is the work
    // the look-ahead saves.
    let mut landing = case1(false);
    stepped(&mut landing, 30.0, |_, _| {});
    assert!(
        landing.counters().rhs_evals > 15 * a.rhs_evals,
        "{} evaluations landing on each point vs {}",
        landing.counters().rhs_evals,
        a.rhs_evals
    );
}

#[test]
fn answers_agree_with_landing_on_every_point() {
    let mut landing = case1(false);
    let mut expected: Vec<Outputs> = Vec::new();
    stepped(&mut landing, 30.0, |_, s| expected.push(s.outputs()));
    let mut sim = case1(true);
    let mut worst = [0.0f64; 3];
    let mut k = 0;
    stepped(&mut sim, 30.0, |t, s| {
        let (o, e) = (s.outputs(), &expected[k]);
        k += 1;
        worst[0] = worst[0].max((o.theta - e.theta).abs());
        worst[1] = worst[1].max((o.omega - e.omega).abs());
        worst[2] = worst[2].max((o.f_n - e.f_n).abs());
        assert_eq!(
            o.gamma_dot.map(f64::signum),
            e.gamma_dot.map(f64::signum),
            "t = {t}"
        );
    });
    assert!(worst[0] < 2e-6, "theta differs by {:e} rad", worst[0]);
    assert!(worst[1] < 1e-6, "omega differs by {:e} rad/s", worst[1]);
    assert!(worst[2] < 1e-4, "F_N differs by {:e} N", worst[2]);
    assert_eq!(sim.counters().events, landing.counters().events);
    assert!(
        sim.outputs().theta > 50.0,
        "it rolled: {}",
        sim.outputs().theta
    );
}

#[test]
fn a_snapshot_while_the_integrator_is_ahead_continues_bit_identically() {
    let mut sim = case1(true);
    stepped(&mut sim, 7.0 + 3.0 * H, |_, _| {});
    assert!(
        sim.ahead() > 0.0,
        "the snapshot is taken while the integrator is ahead"
    );
    let copy = sim.clone();
    let restored: Simulation = postcard::from_bytes(&postcard::to_stdvec(&sim).unwrap()).unwrap();
    let runs: Vec<Vec<u64>> = [sim, copy, restored]
        .into_iter()
        .map(|mut s| {
            let mut thetas = Vec::new();
            stepped(&mut s, 12.0, |_, s| {
                thetas.push(s.outputs().theta.to_bits())
            });
            thetas.push(s.counters().rhs_evals);
            thetas
        })
        .collect();
    assert_eq!(runs[0], runs[1], "clone");
    assert_eq!(runs[0], runs[2], "serialized and restored");
}

#[test]
fn an_input_set_to_the_value_it_has_does_not_restart_the_integrator() {
    // `stepped` sets `actuate` at every point; only its two changes restart.
    let mut with_sets = case1(true);
    stepped(&mut with_sets, 10.0, |_, _| {});
    let mut without = case1(true);
    without.advance_to(5.0).unwrap();
    without.set_actuate(true);
    without.advance_to(10.0).unwrap();
    assert_eq!(with_sets.counters(), without.counters());
    assert_eq!(with_sets.outputs(), without.outputs());
    // The same for leg commands in input mode: leg 1 opened once, or commanded open at every
    // point.
    let mut cfg = CylinderConfig::prototype("B", "surface1").unwrap();
    cfg.controller_mode = trrex_models::cylinder::ControllerMode::Inputs;
    let run = |every_point: bool| {
        let mut sim = Simulation::new(cfg.clone()).unwrap();
        sim.set_leg_command(0, 1.0).unwrap();
        for k in 1..=2048 {
            if every_point {
                sim.set_leg_command(0, 1.0).unwrap();
            }
            sim.advance_to(k as f64 * H).unwrap();
        }
        (sim.counters(), sim.outputs().theta.to_bits())
    };
    assert_eq!(run(true), run(false));
}
