//! Paths of the workspace, independent of the current directory.

use std::path::PathBuf;

/// The workspace root (the folder holding the top-level `Cargo.toml`).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives one level below the workspace root")
        .to_path_buf()
}

/// `target/` of the workspace (always `<root>/target`, whatever CARGO_TARGET_DIR says, because
/// users' tools look for `target/fmu/`).
pub fn target() -> PathBuf {
    root().join("target")
}

/// Where packaged FMUs go: `target/fmu/`.
pub fn fmu_dir() -> PathBuf {
    target().join("fmu")
}

/// The project's Python virtual environment: `target/venv/`.
pub fn venv() -> PathBuf {
    target().join("venv")
}

/// Runs a command, failing with its command line if it exits non-zero.
pub fn run(cmd: &mut std::process::Command) -> anyhow::Result<()> {
    let status = cmd
        .status()
        .map_err(|e| anyhow::anyhow!("cannot start {cmd:?}: {e}"))?;
    anyhow::ensure!(status.success(), "{cmd:?} failed with {status}");
    Ok(())
}

/// `cargo`, as the one running this xtask.
pub fn cargo() -> std::process::Command {
    let mut c =
        std::process::Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    c.current_dir(root());
    c
}

/// `cargo build --release -p trrex --bin trrex` (the master, as users run it); returns the
/// binary's path (under CARGO_TARGET_DIR if set).
pub fn build_trrex() -> anyhow::Result<PathBuf> {
    run(cargo().args(["build", "--release", "-p", "trrex", "--bin", "trrex"]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(target);
    let bin = target.join("release").join("trrex");
    anyhow::ensure!(
        bin.exists(),
        "cargo built trrex but {} is missing",
        bin.display()
    );
    Ok(bin)
}
