//! `cargo xtask conformance`: every packaged FMU in `target/fmu/` checked as an importer would
//! use it — the archive, the exported symbols, the XML (FMPy's XSD and `fmpy validate`), and
//! the C API: instantiation, calling sequences, getters and setters, stepping rules, reset, FMU
//! states (also restored in a fresh process), threads and unloading — then FMPy as an external
//! tool reproducing a Rust run of cylinder case 1.
//!
//! Each check prints `PASS name` or `FAIL name: reason`; the last line is `N passed, N failed`
//! and any failure makes the task fail. The requirements come from
//! `shared/FMI2-CONFORMANCE.md` (numbers in the check docs refer to its list).

mod api;
mod children;
mod fmpy;
mod instance;
mod lifecycle;
mod model;
mod package;
mod sequence;
mod state;
mod stepping;
mod structure;
mod threads;
mod variables;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::workspace;

/// Options of `cargo xtask conformance`.
#[derive(clap::Args, Default)]
pub struct Args {
    /// FMU files to check (default: every `target/fmu/*.fmu`).
    #[arg(long = "fmu")]
    pub fmus: Vec<PathBuf>,
    /// Skip the checks that need the Python venv (FMPy).
    #[arg(long)]
    pub no_python: bool,
    /// Internal: run a helper task in this fresh process (see `children.rs`).
    #[arg(long, hide = true)]
    pub child: Option<String>,
    /// Internal: arguments of the helper task.
    #[arg(long, hide = true)]
    pub child_arg: Vec<String>,
}

/// Runs `cargo xtask conformance`.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(task) = &args.child {
        return children::run(task, &args.child_arg);
    }
    let fmus = if args.fmus.is_empty() {
        packaged_fmus()?
    } else {
        args.fmus.clone()
    };
    anyhow::ensure!(
        !fmus.is_empty(),
        "no FMU in {} (run `cargo xtask fmu` first)",
        workspace::fmu_dir().display()
    );
    if let Some(missing) = fmus.iter().find(|p| !p.is_file()) {
        anyhow::bail!("no FMU file {}", missing.display());
    }
    let python = if args.no_python {
        None
    } else {
        Some(crate::python::ensure_venv()?)
    };
    let mut report = Report::default();
    for path in &fmus {
        check_fmu(&mut report, path, python.as_deref());
        report.prefix.clear();
    }
    report.check("logging.escaped", lifecycle::formats_escaped);
    println!("{} passed, {} failed", report.passed, report.failed);
    anyhow::ensure!(
        report.failed == 0,
        "{} conformance checks failed",
        report.failed
    );
    Ok(())
}

/// Every `*.fmu` in `target/fmu/`, sorted.
fn packaged_fmus() -> anyhow::Result<Vec<PathBuf>> {
    let dir = workspace::fmu_dir();
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {} (run `cargo xtask fmu` first)", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "fmu"))
        .collect();
    v.sort();
    Ok(v)
}

/// All checks of one FMU; a failure to open it skips the checks that need it.
fn check_fmu(report: &mut Report, path: &Path, python: Option<&Path>) {
    let stem = path
        .file_stem()
        .map_or("fmu".into(), |s| s.to_string_lossy());
    report.prefix = format!("{stem}/");
    package::checks(report, path);
    if let Some(py) = python {
        fmpy::validation_checks(report, path, py);
    }
    let fmu = match Fmu::open(path) {
        Ok(f) => f,
        Err(e) => {
            report.fail("open", &format!("{e:#}"));
            return;
        }
    };
    package::symbol_checks(report, &fmu);
    structure::checks(report, &fmu.model);
    lifecycle::checks(report, &fmu);
    sequence::checks(report, &fmu);
    variables::checks(report, &fmu);
    stepping::checks(report, &fmu);
    state::checks(report, &fmu);
    threads::checks(report, &fmu);
    if let Some(py) = python {
        fmpy::simulation_checks(report, &fmu, py);
    }
}

/// A packaged FMU, extracted and loaded once for the checks that share it.
pub struct Fmu {
    /// The `.fmu` file.
    pub path: PathBuf,
    /// Its model description.
    pub model: model::Model,
    /// `binaries/linux64/<modelIdentifier>.so` in the extraction.
    pub so: PathBuf,
    /// `file:///…/resources` of the extraction (FMPy's form, no trailing slash).
    pub resource_uri: String,
    /// The extraction (removed on drop).
    pub files: trrex::fmi::archive::ExtractedFmu,
    /// The binary, opened.
    pub api: api::Api,
}

impl Fmu {
    /// Extracts `path` with the `trrex` importer, reads its XML and opens its binary.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let files = trrex::fmi::archive::ExtractedFmu::open(path)
            .map_err(|e| anyhow::anyhow!("extracting {}: {e}", path.display()))?;
        let xml = std::fs::read_to_string(files.model_description_path())?;
        let model = model::Model::parse(&xml)?;
        let so = files.binary_path(&model.model_identifier);
        let api = api::load(&so)?;
        let resource_uri = file_uri(&files.resources_dir());
        Ok(Self {
            path: path.to_path_buf(),
            model,
            so,
            resource_uri,
            files,
            api,
        })
    }
}

/// `file:///` URI of an absolute path, percent-encoding everything but unreserved characters
/// and `/` (RFC 3986), as Python's `pathlib.Path.as_uri` does.
pub fn file_uri(path: &Path) -> String {
    let mut s = String::from("file://");
    for b in path.to_string_lossy().bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                s.push(b as char)
            }
            _ => s.push_str(&format!("%{b:02X}")),
        }
    }
    s
}

/// Counts and prints check outcomes.
#[derive(Default)]
pub struct Report {
    passed: usize,
    failed: usize,
    prefix: String,
}

impl Report {
    /// Runs one named check; `Ok(detail)` passes, `Err` or a panic fails.
    pub fn check(&mut self, name: &str, f: impl FnOnce() -> anyhow::Result<String>) {
        match catch_unwind(AssertUnwindSafe(f)) {
            Ok(Ok(detail)) => self.pass(name, &detail),
            Ok(Err(e)) => self.fail(name, &format!("{e:#}")),
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "panic".into());
                self.fail(name, &format!("the check panicked: {msg}"));
            }
        }
    }

    fn pass(&mut self, name: &str, detail: &str) {
        self.passed += 1;
        if detail.is_empty() {
            println!("PASS {}{name}", self.prefix);
        } else {
            println!("PASS {}{name} ({detail})", self.prefix);
        }
    }

    fn fail(&mut self, name: &str, reason: &str) {
        self.failed += 1;
        let reason: Vec<&str> = reason
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        println!("FAIL {}{name}: {}", self.prefix, reason.join(" | "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_percent_encodes_like_pathlib() {
        assert_eq!(file_uri(Path::new("/a b/c%/r")), "file:///a%20b/c%25/r");
        assert_eq!(file_uri(Path::new("/tmp/x_1.y~")), "file:///tmp/x_1.y~");
    }

    #[test]
    fn report_counts_failures_and_panics() {
        let mut r = Report::default();
        r.check("ok", || Ok(String::new()));
        r.check("err", || anyhow::bail!("no"));
        r.check("panic", || panic!("boom"));
        assert_eq!((r.passed, r.failed), (1, 2));
    }
}
