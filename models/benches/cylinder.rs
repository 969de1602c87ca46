//! `cargo bench -p trrex-models`: the integrator baseline and paper case 1 per formulation
//! (divan). The project's official numbers, as ratios to the baseline, come from
//! `cargo xtask bench`; this is the quick local view of the same workloads.

use divan::black_box;
use nalgebra::Vector2;
use trrex_models::cylinder::{CylinderConfig, Formulation, Simulation};
use trrex_models::integrate::{Dopri5, Dopri5Options, NoEvents, OdeSystem};

fn main() {
    divan::main();
}

/// `x'' = -x`.
struct Oscillator;
impl OdeSystem<2> for Oscillator {
    fn rhs(&mut self, _t: f64, y: &Vector2<f64>, dy: &mut Vector2<f64>) {
        dy[0] = y[1];
        dy[1] = -y[0];
    }
}

/// Baseline: Dopri5 on a harmonic oscillator over 30 s at rtol 1e-8.
#[divan::bench]
fn baseline_dopri5_oscillator_30s() -> f64 {
    let opts = Dopri5Options {
        rtol: 1e-8,
        atol: 1e-10,
        ..Default::default()
    };
    let mut ode = Dopri5::new(opts, 0.0, Vector2::new(1.0, 0.0));
    ode.advance(&mut Oscillator, &NoEvents, black_box(30.0))
        .expect("oscillator integrates");
    ode.state().1[0]
}

/// Case 1: leg A, Surface 1, actuation 5 s → 25 s, 30 s simulated.
fn case1(formulation: Formulation) -> f64 {
    let mut cfg = CylinderConfig::prototype("A", "surface1").expect("built-in parameters");
    cfg.formulation = formulation;
    let mut sim = Simulation::new(cfg).expect("valid configuration");
    sim.advance_to(5.0).expect("rest phase");
    sim.set_actuate(true);
    sim.advance_to(25.0).expect("actuated phase");
    sim.set_actuate(false);
    sim.advance_to(black_box(30.0)).expect("coast phase");
    sim.outputs().theta
}

#[divan::bench]
fn case1_noslip() -> f64 {
    case1(Formulation::NoSlip)
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn case1_relaxed() -> f64 {
    case1(Formulation::Relaxed)
}
