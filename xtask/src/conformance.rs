//! STUB: `cargo xtask conformance` (to be written).

/// Options of `cargo xtask conformance`.
#[derive(clap::Args, Default)]
pub struct Args {}

/// Runs `cargo xtask conformance`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("cargo xtask conformance is not written yet")
}
