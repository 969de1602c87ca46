//! The project's Python virtual environment, `target/venv`: FMPy (to validate and simulate our
//! FMUs as an external tool would) and pythonfmu, at the exact versions pinned in
//! `xtask/python-requirements.txt`.
//!
//! Idempotent and quick: after a successful install a stamp file inside the venv records the
//! requirements text and the interpreter version; while both are unchanged and the venv's
//! `python` still runs, nothing is done. Any change (a new pin, another Python) reinstalls.
//! Needs only `python3` with its `venv` module and network access to the package index.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context;

use crate::workspace;

/// Name of the stamp file inside the venv.
const STAMP: &str = "trrex-requirements.stamp";

/// The pinned requirements file (source of truth for the venv's contents).
pub fn requirements_file() -> PathBuf {
    workspace::root().join("xtask/python-requirements.txt")
}

/// The interpreter inside the venv.
pub fn venv_python() -> PathBuf {
    workspace::venv().join("bin/python")
}

/// An executable installed into the venv's `bin/` (e.g. `fmpy`).
pub fn venv_bin(name: &str) -> PathBuf {
    workspace::venv().join("bin").join(name)
}

/// Creates `target/venv` with the pinned requirements if needed; returns its `python` path.
///
/// The base interpreter is `$TRREX_PYTHON` if set, else `python3` from `PATH`.
pub fn ensure_venv() -> anyhow::Result<PathBuf> {
    let venv = workspace::venv();
    let python = venv_python();
    let requirements = std::fs::read_to_string(requirements_file())
        .with_context(|| format!("reading {}", requirements_file().display()))?;
    let wanted = stamp_text(&requirements, &base_python());
    if python.exists() && read_stamp(&venv).as_deref() == Some(wanted.as_str()) {
        eprintln!("xtask python: {} is up to date", venv.display());
        return Ok(python);
    }
    if !python.exists() || !runs(&python) {
        create_venv(&venv)?;
    }
    install(&python)?;
    std::fs::write(venv.join(STAMP), &wanted).context("writing the venv stamp")?;
    eprintln!("xtask python: {} ready", venv.display());
    Ok(python)
}

/// The interpreter that creates the venv.
fn base_python() -> String {
    std::env::var("TRREX_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// What the stamp must hold: the exact requirements and the base interpreter's version, so
/// editing a pin or switching Python triggers a reinstall.
fn stamp_text(requirements: &str, base: &str) -> String {
    let version = Command::new(base)
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|_| "unknown".into());
    format!("{version}\n{requirements}")
}

fn read_stamp(venv: &Path) -> Option<String> {
    std::fs::read_to_string(venv.join(STAMP)).ok()
}

/// Whether an interpreter starts (a venv copied or moved from elsewhere may not).
fn runs(python: &Path) -> bool {
    Command::new(python)
        .args(["-c", "import sys"])
        .status()
        .is_ok_and(|s| s.success())
}

fn create_venv(venv: &Path) -> anyhow::Result<()> {
    let base = base_python();
    eprintln!("xtask python: creating {} with {base}", venv.display());
    std::fs::create_dir_all(workspace::target())?;
    workspace::run(
        Command::new(&base)
            .args(["-m", "venv", "--clear"])
            .arg(venv),
    )
    .with_context(|| format!("`{base} -m venv` failed (is the venv module installed?)"))
}

fn install(python: &Path) -> anyhow::Result<()> {
    eprintln!("xtask python: installing {}", requirements_file().display());
    let pip = |args: &[&str]| {
        let mut c = Command::new(python);
        c.args(["-m", "pip", "--disable-pip-version-check", "--no-input"])
            .args(args);
        c
    };
    workspace::run(pip(&["install", "--quiet", "-r"]).arg(requirements_file()))
        .context("pip install of the pinned requirements failed")?;
    // A broken dependency set is an error now, not a confusing import failure later.
    workspace::run(&mut pip(&["check"])).context("pip check found inconsistent packages")?;
    workspace::run(Command::new(python).args(["-c", "import fmpy, lxml, pythonfmu"]))
        .context("the venv cannot import fmpy, lxml and pythonfmu")
}
