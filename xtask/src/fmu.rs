//! STUB: `cargo xtask fmu` (to be written).

/// Options of `cargo xtask fmu`.
#[derive(clap::Args, Default)]
pub struct Args {}

/// Runs `cargo xtask fmu`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("cargo xtask fmu is not written yet")
}
