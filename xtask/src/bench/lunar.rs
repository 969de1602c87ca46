//! Benchmarks of the lunar rover models: real-time factor of each architecture driving 10 s at
//! 1 m/s on the flat DRM3 platform, and the rocker-bogie on the DRM1 climb at 0.5 m/s
//! (fixed-step RK4 at [`trrex_models::lunar::STEP`] = 2.5 ms, the step the contact and friction
//! spectrum allows; `models/tests/lunar_step.rs`). Target: 50 × real time, i.e. 10 s simulated
//! in under 200 ms. The `rtf` column is simulated time over the wall time of that round;
//! `rtf_cpu` is simulated time over the CPU time of the benchmarking thread in that round
//! (`/proc/thread-self/schedstat`), the figure that does not depend on how many other
//! processes share the two cores; `us_per_rhs` is that CPU time per right-hand-side evaluation.

use super::{Case, Extra, Group, Registry};
use std::time::{Duration, Instant};
use trrex_models::integrate::dynamic::Rk4Dyn;
use trrex_models::lunar::drive::Drive;
use trrex_models::lunar::{builtin, drm, Rover};
use trrex_models::terrain::Terrain;

/// Simulated span of every case (s).
const SPAN: f64 = 10.0;

/// Adds the lunar rover benchmarks.
pub fn register(reg: &mut Registry) {
    let mut g = Group::new(
        "lunar rovers (10 s simulated, RK4 2.5 ms)",
        super::models::baseline(),
    );
    for name in ["RB", "2BG", "4WA", "HBD"] {
        g = g.case(
            Case::new(&format!("{name} DRM3 straight 1 m/s"), move || {
                drive(name, drm::drm3(), 0.0, 1.0)
            })
            .target(Duration::from_millis(200)),
        );
    }
    g = g.case(
        Case::new("RB DRM1 climb 0.5 m/s", || {
            drive("RB", drm::drm1(), drm::DRM1_RUN_UP - 2.0, 0.5)
        })
        .target(Duration::from_millis(200)),
    );
    reg.add(g);
}

fn drive(
    name: &str,
    terrain: std::sync::Arc<dyn Terrain>,
    x0: f64,
    speed: f64,
) -> anyhow::Result<Extra> {
    let description = builtin(name).ok_or_else(|| anyhow::anyhow!("no architecture {name}"))??;
    let mut rover = Rover::new(description, terrain)?;
    let y0 = rover.state_on_ground(x0, 0.0, 0.0, 0.0, 0.0);
    rover.set_drive(&Drive::straight(speed));
    let start = Instant::now();
    let cpu0 = thread_cpu_seconds();
    let mut rk = Rk4Dyn::new(trrex_models::lunar::STEP, 0.0, y0);
    rk.advance(&mut rover.system, SPAN)?;
    let wall = start.elapsed().as_secs_f64();
    let cpu = thread_cpu_seconds().map(|c| c - cpu0.unwrap_or(c));
    let x = rk.state().1[0];
    anyhow::ensure!(
        x - x0 > 0.5 * speed * SPAN,
        "{name} did not drive: x = {x} m"
    );
    let rhs = rk.counters().rhs_evals as f64;
    let mut extra = Extra::new()
        .with("rhs", rhs)
        .with("rtf", (SPAN / wall).round())
        .with("distance_m", ((x - x0) * 100.0).round() / 100.0);
    if let Some(cpu) = cpu.filter(|c| *c > 0.0) {
        extra = extra
            .with("rtf_cpu", (SPAN / cpu).round())
            .with("us_per_rhs", (cpu / rhs * 1e8).round() / 100.0);
    }
    Ok(extra)
}

/// CPU time consumed by the calling thread so far (s), from Linux's per-thread scheduler
/// statistics; `None` where that file does not exist.
pub fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}
