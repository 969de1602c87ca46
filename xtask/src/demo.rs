//! STUB: `cargo xtask demo` (to be written).

/// Options of `cargo xtask demo`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `cargo xtask demo`.
pub fn run(_args: &Args) -> anyhow::Result<()> {
    anyhow::bail!("cargo xtask demo is not written yet")
}
