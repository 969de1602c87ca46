//! End to end with an FMU from another exporter: a first-order lag written in Python and
//! packaged by pythonfmu (from the project's venv), simulated by `trrex simulate` and by
//! `fmpy simulate` over the same stop time and step; the results must agree to 1e-12.
//!
//! pythonfmu's binary embeds Python but does not link libpython: it expects the host process
//! (FMPy is a Python program) to have loaded it with global symbols. `trrex` sees that in the
//! binary's dynamic section and loads the libpython of `TRREX_PYTHON` (here the venv's
//! interpreter) itself — no `LD_PRELOAD`. When no libpython can be loaded the FMU is refused
//! with an error naming what was tried, not a crash.

use std::path::{Path, PathBuf};
use std::process::Command;

use trrex_e2e::{output, root, scratch, target, text, trrex, Table};

const LAG_PY: &str = r#"
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Lag(Fmi2Slave):
    """First-order lag tau y' = u - y, integrated exactly over each step (u held)."""

    author = "trrex e2e tests"
    description = "first-order lag"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau = 0.5
        self.u = 1.0
        self.y = 0.0
        self.register_variable(Real("tau", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = self.u + (self.y - self.u) * math.exp(-step_size / self.tau)
        return True
"#;

/// The venv's `bin/`, created by `cargo xtask python` (nested, own target dir) if missing.
fn venv_bin() -> PathBuf {
    let bin = target().join("venv").join("bin");
    if !bin.join("pythonfmu").exists() || !bin.join("fmpy").exists() {
        let status = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
            .args(["run", "--release", "-p", "xtask", "--", "python"])
            .current_dir(root())
            .env("CARGO_TARGET_DIR", target().join("e2e-nested"))
            .status()
            .expect("cannot start cargo xtask python");
        assert!(status.success(), "cargo xtask python failed");
    }
    bin
}

/// Builds Lag.fmu in `dir`.
fn build_lag(bin: &Path, dir: &Path) -> PathBuf {
    build_model(bin, dir, LAG_PY)
}

/// Builds the pythonfmu model `source` (class `Lag`) into `dir`/Lag.fmu.
fn build_model(bin: &Path, dir: &Path, source: &str) -> PathBuf {
    let script = dir.join("lag.py");
    std::fs::write(&script, source).unwrap();
    let out = output(
        Command::new(bin.join("pythonfmu"))
            .args(["build", "-f"])
            .arg(&script)
            .arg("-d")
            .arg(dir),
    );
    assert!(out.status.success(), "pythonfmu build: {}", text(&out));
    let fmu = dir.join("Lag.fmu");
    assert!(fmu.exists(), "pythonfmu wrote no {}", fmu.display());
    fmu
}

#[test]
fn trrex_matches_fmpy_on_a_pythonfmu_fmu() {
    let bin = venv_bin();
    let dir = scratch("pythonfmu");
    let fmu = build_lag(&bin, &dir);
    let (stop, step) = ("3", "0.01");

    let fmpy_csv = dir.join("fmpy.csv");
    let out = output(
        Command::new(bin.join("fmpy"))
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop-time", stop, "--output-interval", step])
            .args(["--start-values", "tau", "0.3"])
            .arg("--output-file")
            .arg(&fmpy_csv),
    );
    assert!(out.status.success(), "fmpy: {}", text(&out));

    let trrex_csv = dir.join("trrex.csv");
    let out = output(
        trrex()
            .env_remove("LD_PRELOAD")
            .env_remove("TRREX_LIBPYTHON")
            .env("TRREX_PYTHON", bin.join("python"))
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop-time", stop, "--step", step, "--param", "tau=0.3"])
            .arg("--out")
            .arg(&trrex_csv),
    );
    assert!(out.status.success(), "trrex: {}", text(&out));

    let (a, b) = (
        Table::read(&trrex_csv).unwrap(),
        Table::read(&fmpy_csv).unwrap(),
    );
    assert_eq!(a.names, b.names, "same columns");
    assert_eq!(a.rows.len(), 301, "0 to 3 s in 0.01 s steps");
    assert_eq!(a.rows.len(), b.rows.len(), "same communication points");
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for (x, y) in ra.iter().zip(rb) {
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "trrex {ra:?} vs fmpy {rb:?}"
            );
        }
    }
    // And the physics: y(3 s) = 1 − exp(−3/0.3).
    let y_end = *a.col("y").last().unwrap();
    assert!(
        (y_end - (1.0 - (-10.0f64).exp())).abs() < 1e-9,
        "y(3) = {y_end}"
    );
}

/// The model's Python sees the packages of the venv `TRREX_PYTHON` belongs to (lark, pure
/// Python, which the base installation lacks) and the standard library of that installation, even when
/// the first `python3` on `PATH` is another Python.
#[test]
fn a_pythonfmu_model_imports_from_the_venv_of_trrex_python() {
    let bin = venv_bin();
    let dir = scratch("pythonfmu_venv_package");
    let source = LAG_PY
        .replace("import math\n", "import math\nimport lark\n")
        .replace("return True", "assert lark.Lark\n        return True");
    assert!(source.contains("lark.Lark"));
    let fmu = build_model(&bin, &dir, &source);
    let csv = dir.join("out.csv");
    let out = output(
        trrex()
            .env("PATH", "/usr/bin:/bin")
            .env_remove("PYTHONHOME")
            .env_remove("PYTHONPATH")
            .env_remove("TRREX_LIBPYTHON")
            .env("TRREX_PYTHON", bin.join("python"))
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop-time", "1", "--step", "0.01", "--param", "tau=0.5"])
            .arg("--out")
            .arg(&csv),
    );
    assert!(out.status.success(), "trrex: {}", text(&out));
    let y_end = *Table::read(&csv).unwrap().col("y").last().unwrap();
    assert!(
        (y_end - (1.0 - (-2.0f64).exp())).abs() < 1e-9,
        "y(1) = {y_end}"
    );
}

#[test]
fn pythonfmu_fmu_without_a_loadable_libpython_is_refused_cleanly() {
    let bin = venv_bin();
    let dir = scratch("pythonfmu_no_preload");
    let fmu = build_lag(&bin, &dir);
    let out = output(
        trrex()
            .env_remove("LD_PRELOAD")
            .env("TRREX_LIBPYTHON", "/nonexistent/libpython3.so")
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop-time", "0.1"])
            .arg("--out")
            .arg(dir.join("out.csv")),
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    for part in [
        "trrex: error:",
        "Lag.so",
        "Python C API",
        // What was tried, with the dlerror() text, and how to fix it.
        "tried /nonexistent/libpython3.so (dlopen failed",
        "No such file or directory",
        "TRREX_PYTHON",
    ] {
        assert!(err.contains(part), "missing '{part}' in: {err}");
    }
}
