//! Benchmarks of the cylinder FMU: the physics work it does at an importer's 1 ms communication
//! steps against a free run, and the FMI export's own cost.
//!
//! # Physics work at 1 ms communication steps (group "FMU physics work")
//! Baseline: paper case 1 run free (`Simulation::advance_to` 5 s, 25 s, 30 s, the controller
//! switched at 5 s and 25 s) — the integrator's own steps. Cases, all on the same run cut into
//! 30 000 communication steps of 1 ms:
//! - the simulation stepped by 1 ms calls reading θ at each, as the FMU's `fmi2DoStep` drives it
//!   (the look-ahead: the integrator keeps its own steps and answers from its dense output);
//! - the FMU through its C API, as an importer recording θ drives it (`fmi2SetBoolean` of
//!   `actuate` at every step, `fmi2DoStep`, `fmi2GetReal` θ): its rhs evaluations come from the
//!   FMU's own counter, its time includes the FMI layer;
//! - for comparison, the simulation landing on every point (`set_look_ahead(false)`, what the
//!   FMU did before the look-ahead: one fresh Dopri5 step per communication step).
//!
//! The counter `rhs/free` is each case's right-hand-side evaluations ÷ the free run's (target
//! ≤ 1.5, with the wall-time ratio).
//!
//! # FMI export overhead (group "fmu overhead")
//! The FMI export's own cost: `trrex_cylinder` driven through its `fmi2*`
//! functions at a 1 ms communication step, against the physics alone
//! (`Simulation::advance_to` + `outputs()` at the same points, same inputs).
//!
//! Run: paper case 1 (leg A, Surface 1, defaults of the FMU), at rest until 5 s, the built-in
//! controller actuating from 5 s to 25 s, 30 s simulated = 30 000 communication steps. At each
//! step the FMU case does what a master does: set the input `actuate`, `fmi2DoStep`, read 10
//! Real and 3 Boolean outputs. The functions are the crate's exports called in-process (the same
//! code the packaged `.so` runs, without the dynamic-call indirection of an importer).
//!
//! Cases:
//! - baseline — physics alone.
//! - FMU — the same run through the C API; the ratio minus 1 is the export's overhead.
//! - FMI get/set only — the per-step get/set calls without `fmi2DoStep`, to separate the
//!   variable access cost from the step's checks and bookkeeping.

use super::{Case, Extra, Group, Registry};
use std::ffi::CString;
use std::ptr::null;
use trrex_cylinder::variables::vr;
use trrex_cylinder::*;
use trrex_fmi2::types::*;

/// Communication step (s).
const H: f64 = 1e-3;
/// Steps in 30 s.
const STEPS: usize = 30_000;
/// Actuation window (s).
const ACTUATION: (f64, f64) = (5.0, 25.0);

const REALS: [u32; 10] = [
    vr::THETA,
    vr::OMEGA,
    vr::X,
    vr::LEG_GAMMA,
    vr::LEG_GAMMA + 1,
    vr::LEG_GAMMA + 2,
    vr::LEG_GAMMA + 3,
    vr::F_N,
    vr::F_FR,
    vr::SLIP_RATIO,
];
const BOOLS: [u32; 3] = [vr::SLIPPING, vr::INTERFERENCE, vr::STALLED];

/// Adds the FMU benchmark groups.
pub fn register(reg: &mut Registry) {
    reg.add(
        Group::new(
            "FMU physics work: cylinder case 1, 1 ms communication steps vs free-running",
            Case::new(
                "baseline: free run (3 calls of Simulation::advance_to)",
                free_run,
            ),
        )
        .case(Case::new(
            "Simulation stepped in 1 ms calls, theta read (look-ahead)",
            || stepped(true),
        ))
        .case(Case::new(
            "FMU C API: fmi2SetBoolean + fmi2DoStep + fmi2GetReal(theta)",
            fmu_theta_only,
        ))
        .case(Case::new(
            "Simulation landing on every 1 ms point (no look-ahead, for comparison)",
            || stepped(false),
        )),
    );
    reg.add(
        Group::new(
            "fmu overhead (cylinder case 1, 1 ms communication steps, 30 s)",
            Case::new(
                "physics alone: Simulation::advance_to + outputs",
                physics_alone,
            ),
        )
        .case(Case::new(
            "FMU: fmi2SetBoolean + fmi2DoStep + fmi2GetReal/Boolean",
            via_fmu,
        ))
        .case(Case::new("FMI get/set only (no fmi2DoStep)", get_set_only)),
    );
}

/// Right-hand-side evaluations of the free run (deterministic: computed once).
fn free_rhs() -> anyhow::Result<f64> {
    thread_local!(static RHS: std::cell::OnceCell<f64> = const { std::cell::OnceCell::new() });
    if let Some(v) = RHS.with(|c| c.get().copied()) {
        return Ok(v);
    }
    let v = run_free()?.counters().rhs_evals as f64;
    RHS.with(|c| {
        c.get_or_init(|| v);
    });
    Ok(v)
}

/// Case 1 in three calls.
fn run_free() -> anyhow::Result<trrex_models::cylinder::Simulation> {
    let p = params::Params::defaults();
    let mut sim = physics::build(&p, [0.0; 4], false).map_err(anyhow::Error::msg)?;
    sim.advance_to(ACTUATION.0)?;
    sim.set_actuate(true);
    sim.advance_to(ACTUATION.1)?;
    sim.set_actuate(false);
    sim.advance_to(STEPS as f64 * H)?;
    Ok(sim)
}

fn work(rhs: f64, theta_end: f64) -> anyhow::Result<Extra> {
    Ok(Extra::new()
        .with("rhs", rhs)
        .with(
            "rhs/free (target <= 1.5)",
            (rhs / free_rhs()? * 1e3).round() / 1e3,
        )
        .with("theta_end", (theta_end * 1e6).round() / 1e6))
}

fn free_run() -> anyhow::Result<Extra> {
    let sim = run_free()?;
    work(sim.counters().rhs_evals as f64, sim.outputs().theta)
}

/// Case 1 in 1 ms calls, `actuate` set at every step (to the value it has, but at 5 s and 25 s),
/// θ read after each.
fn stepped(look_ahead: bool) -> anyhow::Result<Extra> {
    let p = params::Params::defaults();
    let mut sim = physics::build(&p, [0.0; 4], false).map_err(anyhow::Error::msg)?;
    sim.set_look_ahead(look_ahead);
    let mut o = trrex_models::cylinder::Outputs::default();
    let mut t = 0.0;
    let mut sum = 0.0;
    for _ in 0..STEPS {
        physics::set_actuate(&mut sim, actuating(t));
        sim.advance_to(t + H)?;
        t += H;
        physics::fill_outputs(&sim, trrex_models::cylinder::Parts::MOTION, &mut o);
        sum += std::hint::black_box(o.theta);
    }
    std::hint::black_box(sum);
    work(sim.counters().rhs_evals as f64, o.theta)
}

/// The FMU through its C API, recording θ only.
fn fmu_theta_only() -> anyhow::Result<Extra> {
    let c = instance()?;
    let mut theta = 0.0;
    let mut t = 0.0;
    let mut result = Ok(());
    for _ in 0..STEPS {
        let act = if actuating(t) { FMI2_TRUE } else { FMI2_FALSE };
        // SAFETY: `c` is live until freed below; the pointers are to locals.
        let ok = unsafe {
            fmi2SetBoolean(c, &vr::ACTUATE, 1, &act) == Fmi2Status::OK
                && fmi2DoStep(c, t, H, FMI2_TRUE) == Fmi2Status::OK
                && fmi2GetReal(c, &vr::THETA, 1, &mut theta) == Fmi2Status::OK
        };
        if !ok {
            result = Err(anyhow::anyhow!("an FMI call failed at t = {t} s"));
            break;
        }
        t += H;
        std::hint::black_box(theta);
    }
    let mut evals = 0;
    // SAFETY: `c` is live; freed exactly once.
    unsafe {
        fmi2GetInteger(c, &vr::RHS_EVALUATIONS, 1, &mut evals);
        fmi2FreeInstance(c);
    }
    result?;
    work(f64::from(evals), theta)
}

fn actuating(t: f64) -> bool {
    t >= ACTUATION.0 - 1e-9 && t < ACTUATION.1 - 1e-9
}

fn physics_alone() -> anyhow::Result<Extra> {
    let p = params::Params::defaults();
    let mut sim = physics::build(&p, [0.0; 4], false).map_err(anyhow::Error::msg)?;
    let mut sum = 0.0;
    let mut on = false;
    let mut t = 0.0;
    for _ in 0..STEPS {
        // Same time arithmetic as the FMU case (t += H), so both take identical steps.
        if actuating(t) != on {
            on = !on;
            sim.set_actuate(on);
        }
        sim.advance_to(t + H)?;
        t += H;
        let o = std::hint::black_box(sim.outputs());
        sum += o.theta + o.f_n;
    }
    Ok(Extra::new()
        .with("steps", STEPS as f64)
        .with("rhs", sim.counters().rhs_evals as f64)
        .with("theta_end", sim.outputs().theta + 0.0 * sum))
}

/// An initialized instance (no logger: the benchmark measures the quiet path).
fn instance() -> anyhow::Result<fmi2Component> {
    let guid = CString::new(guid())?;
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    // SAFETY: valid strings and callbacks; the FMU copies what it keeps.
    let c = unsafe {
        fmi2Instantiate(
            c"bench".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid.as_ptr(),
            null(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    anyhow::ensure!(!c.is_null(), "fmi2Instantiate failed");
    // SAFETY: `c` is a live instance.
    unsafe {
        let ok = fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, STEPS as f64 * H) == Fmi2Status::OK
            && fmi2EnterInitializationMode(c) == Fmi2Status::OK
            && fmi2ExitInitializationMode(c) == Fmi2Status::OK;
        if !ok {
            fmi2FreeInstance(c);
            anyhow::bail!("initialization failed");
        }
    }
    Ok(c)
}

/// Sets `actuate`, optionally steps, reads the outputs; one communication point.
///
/// # Safety
/// `c` is a live, initialized instance.
unsafe fn communication_point(
    c: fmi2Component,
    t: f64,
    step: bool,
    reals: &mut [f64; 10],
    bools: &mut [fmi2Boolean; 3],
) -> anyhow::Result<()> {
    let act = if actuating(t) { FMI2_TRUE } else { FMI2_FALSE };
    let ok = fmi2SetBoolean(c, &vr::ACTUATE, 1, &act) == Fmi2Status::OK
        && (!step || fmi2DoStep(c, t, H, FMI2_TRUE) == Fmi2Status::OK)
        && fmi2GetReal(c, REALS.as_ptr(), REALS.len(), reals.as_mut_ptr()) == Fmi2Status::OK
        && fmi2GetBoolean(c, BOOLS.as_ptr(), BOOLS.len(), bools.as_mut_ptr()) == Fmi2Status::OK;
    anyhow::ensure!(ok, "an FMI call failed at t = {t} s");
    Ok(())
}

fn via_fmu() -> anyhow::Result<Extra> {
    run_fmu(true)
}

fn get_set_only() -> anyhow::Result<Extra> {
    run_fmu(false)
}

fn run_fmu(step: bool) -> anyhow::Result<Extra> {
    let c = instance()?;
    let mut reals = [0.0; 10];
    let mut bools = [FMI2_FALSE; 3];
    let mut t = 0.0;
    let mut result = Ok(());
    for _ in 0..STEPS {
        // SAFETY: `c` is live until freed below.
        result = unsafe { communication_point(c, t, step, &mut reals, &mut bools) };
        if result.is_err() {
            break;
        }
        t += H;
        std::hint::black_box(&reals);
    }
    let mut evals = 0;
    // SAFETY: `c` is live; freed exactly once.
    unsafe {
        fmi2GetInteger(c, &vr::RHS_EVALUATIONS, 1, &mut evals);
        fmi2FreeInstance(c);
    }
    result?;
    Ok(Extra::new()
        .with("steps", STEPS as f64)
        .with("rhs", f64::from(evals))
        .with("theta_end", reals[0]))
}
