//! STUB: the project's Python virtual environment (to be written).

use std::path::PathBuf;

/// Creates `target/venv` with the pinned requirements if needed; returns its `python` path.
pub fn ensure_venv() -> anyhow::Result<PathBuf> {
    anyhow::bail!("cargo xtask python is not written yet")
}
