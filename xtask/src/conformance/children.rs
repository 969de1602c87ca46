//! Helper tasks run in a fresh process of this binary (`cargo xtask conformance --child …`):
//! what must be proved across a process boundary (a serialized state restored elsewhere) or
//! must not take the suite down if it crashes (unloading).

use std::path::Path;

use anyhow::{bail, Context};

use super::Fmu;

/// Runs helper `task` with its arguments.
pub fn run(task: &str, args: &[String]) -> anyhow::Result<()> {
    match (task, args) {
        ("restore-state", [fmu, state]) => {
            let fmu = Fmu::open(Path::new(fmu))?;
            let bytes = std::fs::read(state).context("reading the serialized state")?;
            for row in super::state::restore_and_run(&fmu, &bytes)? {
                let line: Vec<String> = row.iter().map(|b| format!("{b:x}")).collect();
                println!("{}", line.join(" "));
            }
            Ok(())
        }
        ("unload-loop", [fmu]) => super::threads::unload_loop(&Fmu::open(Path::new(fmu))?),
        _ => bail!("unknown helper task {task:?} with {} arguments", args.len()),
    }
}
