//! FMPy as an external tool (requirement 3 and the cross-check of results): the XML against
//! FMPy's bundled FMI 2.0 XSD, `fmpy validate` with zero problems, a 30 s `fmpy simulate`
//! without warnings, and cylinder case 1 (leg design A, Surface 1, built-in static-range
//! controller, actuate from 5 s to 25 s, steps of 1 ms) run by FMPy's `FMU2Slave` and through
//! the C API from Rust, the chassis angles agreeing to 1e-9 rad at every communication point.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use anyhow::{ensure, Context};

use super::instance::Instance;
use super::{Fmu, Report};

/// Case 1 of the cylinder prototype: leg design A on Surface 1 (SPEC §1, paper Tables 1-4),
/// the built-in controller with static ranges.
const CASE1: [(&str, f64); 9] = [
    ("lx", 0.1967),
    ("ly", 0.0364),
    ("mL", 0.8720),
    ("IzC", 0.0082),
    ("g", 9.81),
    ("Crr", 0.0035),
    ("mu_s", 0.5),
    ("beta", 0.0),
    ("controller", 1.0),
];
const CASE1_STEP: f64 = 1e-3;
const CASE1_STOP: f64 = 30.0;
const CASE1_ON: (f64, f64) = (5.0, 25.0);
/// Largest accepted |theta_FMPy − theta_Rust|, rad.
const CASE1_TOLERANCE: f64 = 1e-9;

/// A helper script shipped next to this module.
fn script(name: &str) -> PathBuf {
    crate::workspace::root()
        .join("xtask/src/conformance")
        .join(name)
}

fn run(cmd: &mut Command) -> anyhow::Result<(Output, String)> {
    let out = cmd.output().with_context(|| format!("starting {cmd:?}"))?;
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Ok((out, text.trim().to_string()))
}

/// No line mentioning a warning.
fn no_warnings(text: &str) -> anyhow::Result<()> {
    let w: Vec<_> = text
        .lines()
        .filter(|l| l.to_lowercase().contains("warning"))
        .collect();
    ensure!(w.is_empty(), "warnings: {}", w.join(" | "));
    Ok(())
}

/// Checks of the archive that need no binary.
pub fn validation_checks(report: &mut Report, path: &Path, python: &Path) {
    report.check("fmpy.xsd", || {
        let (out, text) = run(Command::new(python)
            .arg(script("xsd_validate.py"))
            .arg(path))?;
        ensure!(out.status.success(), "schema errors: {text}");
        Ok(String::new())
    });
    report.check("fmpy.validate", || {
        let fmpy = crate::python::venv_bin("fmpy");
        let (out, text) = run(Command::new(fmpy).arg("validate").arg(path))?;
        ensure!(
            out.status.success() && text.contains("No problems found"),
            "{text}"
        );
        no_warnings(&text)?;
        Ok("no problems".into())
    });
}

/// Checks that run the binary through FMPy.
pub fn simulation_checks(report: &mut Report, fmu: &Fmu, python: &Path) {
    report.check("fmpy.simulate_30s", || {
        let csv = tempfile::Builder::new().suffix(".csv").tempfile()?;
        let fmpy = crate::python::venv_bin("fmpy");
        let (out, text) = run(Command::new(fmpy)
            .args(["simulate", "--stop-time", "30", "--output-file"])
            .arg(csv.path())
            .arg(&fmu.path))?;
        ensure!(out.status.success(), "fmpy simulate failed: {text}");
        no_warnings(&text)?;
        let rows = std::fs::read_to_string(csv.path())?;
        let last = rows.lines().last().unwrap_or_default();
        let t_end: f64 = last
            .split(',')
            .next()
            .unwrap_or("")
            .trim()
            .parse()
            .unwrap_or(f64::NAN);
        ensure!(
            (t_end - 30.0).abs() < 1e-6,
            "result ends at t = {t_end}, not 30 s"
        );
        Ok(format!(
            "{} result rows",
            rows.lines().count().saturating_sub(1)
        ))
    });
    let is_cylinder = ["theta", "actuate"]
        .iter()
        .chain(CASE1.iter().map(|(n, _)| n))
        .all(|n| fmu.model.var(n).is_ok());
    if is_cylinder {
        report.check("fmpy.case1_matches_rust", || case1(fmu, python));
    }
}

/// Case 1 through FMPy and through the C API; the largest difference of theta.
fn case1(fmu: &Fmu, python: &Path) -> anyhow::Result<String> {
    let out = tempfile::NamedTempFile::new()?;
    let pairs: Vec<String> = CASE1
        .iter()
        .map(|(n, v)| match fmu.model.var(n).map(|v| v.ty) {
            Ok(super::model::VarType::Integer) => format!("{n}={}", *v as i64),
            _ => format!("{n}={v:?}"),
        })
        .collect();
    let (status, text) = run(Command::new(python)
        .arg(script("fmpy_case1.py"))
        .arg(&fmu.path)
        .arg(out.path())
        .args([CASE1_STEP, CASE1_STOP, CASE1_ON.0, CASE1_ON.1].map(|x| format!("{x:?}")))
        .args(&pairs))?;
    ensure!(status.status.success(), "FMPy run failed: {text}");
    no_warnings(&text)?;
    let raw = std::fs::read(out.path())?;
    let from_fmpy: Vec<f64> = raw
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect();
    let from_rust = case1_rust(fmu)?;
    ensure!(
        from_fmpy.len() == from_rust.len(),
        "FMPy gave {} points, Rust {}",
        from_fmpy.len(),
        from_rust.len()
    );
    let (k, worst) = from_fmpy
        .iter()
        .zip(&from_rust)
        .map(|(a, b)| (a - b).abs())
        .enumerate()
        .fold(
            (0, 0.0f64),
            |m, (k, d)| if d > m.1 || d.is_nan() { (k, d) } else { m },
        );
    ensure!(
        worst <= CASE1_TOLERANCE,
        "theta differs by {worst:e} rad at t = {} s (tolerance {CASE1_TOLERANCE:e})",
        k as f64 * CASE1_STEP
    );
    let end = from_rust.last().copied().unwrap_or(f64::NAN);
    ensure!(
        end.abs() > 1.0,
        "theta(30 s) = {end} rad: the rover did not roll in case 1"
    );
    Ok(format!(
        "{} points, max |dtheta| = {worst:e} rad, theta(30 s) = {end:.6} rad",
        from_rust.len()
    ))
}

/// The same sequence as `fmpy_case1.py`, through the C API.
fn case1_rust(fmu: &Fmu) -> anyhow::Result<Vec<f64>> {
    let inst = Instance::new(fmu, "rust_case1")?;
    inst.initialize(Some(CASE1_STOP), &CASE1)?;
    let n = (CASE1_STOP / CASE1_STEP).round() as usize;
    let mut theta = Vec::with_capacity(n + 1);
    theta.push(inst.get("theta")?);
    for k in 0..n {
        let t = k as f64 * CASE1_STEP;
        let on = (CASE1_ON.0..CASE1_ON.1).contains(&t);
        inst.ok("set actuate", inst.set("actuate", f64::from(u8::from(on)))?)?;
        inst.ok("fmi2DoStep", inst.step(t, CASE1_STEP))?;
        theta.push(inst.get("theta")?);
    }
    inst.ok("fmi2Terminate", inst.terminate())?;
    Ok(theta)
}
