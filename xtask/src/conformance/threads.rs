//! Instances share nothing (requirement 15) and unloading is safe (requirement 18): two
//! instances on two threads give identical results, equal to a run alone; an instance doing
//! something else meanwhile does not disturb them; `dlclose` right after `fmi2FreeInstance`,
//! in a loop and from threads that then exit, does not crash (run in a child process so a
//! crash is reported, not fatal to the suite).

use std::process::Command;

use anyhow::{ensure, Context};

use super::instance::{compare_runs, fresh_run, output_names, Instance, Scenario};
use super::model::VarType;
use super::{api, Fmu, Report};

/// Steps of the threaded runs.
const N: usize = 60;
/// Load/instantiate/step/free/unload cycles of the unload check.
pub const UNLOAD_CYCLES: usize = 20;

/// The thread and unload checks.
pub fn checks(report: &mut Report, fmu: &Fmu) {
    report.check("threads.parallel_identical_independent", || parallel(fmu));
    report.check("unload.dlclose_after_free", || unload_in_child(fmu));
}

fn parallel(fmu: &Fmu) -> anyhow::Result<String> {
    let names = output_names(&fmu.model);
    let sc = Scenario::DEFAULT;
    let alone = fresh_run(fmu, sc, N)?;
    // A third instance, driven differently (Booleans never on, numbers away from their start
    // values), steps at the same time.
    let quiet = Scenario {
        t_on: f64::INFINITY,
        moved: true,
        ..sc
    };
    let (a, b, q) = std::thread::scope(|s| {
        let a = s.spawn(|| fresh_run(fmu, sc, N));
        let b = s.spawn(|| fresh_run(fmu, sc, N));
        let q = s.spawn(|| fresh_run(fmu, quiet, N));
        let join = |h: std::thread::ScopedJoinHandle<'_, anyhow::Result<_>>| {
            h.join().map_err(|_| anyhow::anyhow!("a thread panicked"))?
        };
        (join(a), join(b), join(q))
    });
    let (a, b, q) = (a?, b?, q?);
    compare_runs(&a, &b, &names).context("thread A vs thread B")?;
    compare_runs(&alone, &a, &names).context("threads vs a run alone")?;
    // The third instance must show it was driven differently: outputs that ignore the inputs
    // would make the independence above prove nothing (the same numbers from shared state).
    let inputs = fmu
        .model
        .variables
        .iter()
        .filter(|v| v.causality == "input");
    if inputs.clone().all(|v| v.ty == VarType::String) {
        return Ok(format!(
            "3 threads x {N} steps; no Real, Integer or Boolean input to drive a third instance differently"
        ));
    }
    ensure!(
        q != a,
        "an instance driven differently (Booleans off, numbers moved) gave the same outputs as \
         two driven alike over {N} steps: the inputs have no effect, or the instances share state"
    );
    Ok(format!(
        "3 threads x {N} steps; the differently driven instance differed, as it should"
    ))
}

fn unload_in_child(fmu: &Fmu) -> anyhow::Result<String> {
    let out = Command::new(std::env::current_exe()?)
        .args(["conformance", "--child", "unload-loop", "--child-arg"])
        .arg(&fmu.path)
        .output()
        .context("starting the child process")?;
    ensure!(
        out.status.success(),
        "child process {} (a crash here means code ran after dlclose): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr).trim()
    );
    Ok(format!(
        "{UNLOAD_CYCLES} cycles on the main thread and {UNLOAD_CYCLES} on exiting threads"
    ))
}

/// Child side: load a private copy of the binary (so `dlclose` really unloads it), use it,
/// free, unload; on this thread and on short-lived threads.
pub fn unload_loop(fmu: &Fmu) -> anyhow::Result<()> {
    let copy = fmu.files.root().join("unload-copy.so");
    std::fs::copy(&fmu.so, &copy)?;
    let cycle = || -> anyhow::Result<()> {
        let lib = api::load(&copy)?;
        {
            let inst = Instance::with_api(&lib, fmu, "unload")?;
            inst.initialize(None, &[])?;
            Scenario::DEFAULT.run(&inst, 0, 3)?;
        } // fmi2FreeInstance
        drop(lib); // dlclose right after
        Ok(())
    };
    for _ in 0..UNLOAD_CYCLES {
        cycle()?;
    }
    for _ in 0..UNLOAD_CYCLES {
        std::thread::scope(|s| s.spawn(cycle).join())
            .map_err(|_| anyhow::anyhow!("thread panicked"))??;
    }
    Ok(())
}
