//! Fault tolerance of the master (docs/RELIABILITY.md): `--isolate` and `--timeout` of
//! `trrex simulate` and `trrex run` against the integrator FMU of `support/` built to segfault,
//! hang, or return fmi2Discard / fmi2Error / fmi2Fatal inside `fmi2DoStep` at its fifth step
//! (t = 0.4 s), `trrex sweep --isolate` with cases that crash and hang, and connected inputs
//! set during initialization mode.

mod support;

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use support::*;
use trrex::fmi::instance::Fmu;
use trrex::master::{Experiment, Master, MasterOptions};
use trrex::results::Recording;

/// The integrator FMU built with `define` (`CRASH_AT_STEP=4`, `HANG_AT_STEP=4`) in `dir`.
fn faulty_fmu(dir: &Path, define: &str) -> PathBuf {
    faulty_fmu_with(dir, &[define])
}

/// The integrator FMU built with these `-D` defines in `dir`.
fn faulty_fmu_with(dir: &Path, defines: &[&str]) -> PathBuf {
    let so = build_integrator_so(dir, defines);
    let path = dir.join(format!("{}.fmu", defines.join("_").replace('=', "")));
    write_zip(&path, &integrator_entries(&so, INTEGRATOR_XML));
    path
}

fn trrex(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_trrex"))
        .args(args)
        .current_dir(cwd)
        .env("CI", "1")
        .output()
        .unwrap()
}

/// Exit code 1 (not a signal) and the last line on stderr, the only `trrex: error: …` one
/// (FMU log messages may come before it); that line.
fn error_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        (out.status.code(), out.status.signal()),
        (Some(1), None),
        "trrex exits normally with code 1: {err}"
    );
    let last = err.lines().last().unwrap_or_default();
    assert!(last.starts_with("trrex: error: "), "{err}");
    let errors = err.lines().filter(|l| l.contains("trrex: error")).count();
    assert_eq!(errors, 1, "one error line: {err}");
    last.to_string()
}

/// [`error_line`], and nothing else on stderr.
fn one_line_error(out: &Output) -> String {
    let line = error_line(out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "one line on stderr: {err}");
    line
}

/// The CSV's (time, y) rows, parsed by the csv crate (readable: every row complete).
fn rows(csv: &Path) -> Vec<(f64, f64)> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let header = r.headers().unwrap().clone();
    assert_eq!(&header[0], "time");
    let y = header.iter().position(|h| h == "y").expect("a y column");
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            assert_eq!(rec.len(), header.len(), "a complete row: {rec:?}");
            (rec[0].parse().unwrap(), rec[y].parse().unwrap())
        })
        .collect()
}

/// t = 0, 0.1, …, 0.4 with y = t (u = 1): the rows before the fifth step.
fn assert_rows_up_to_the_fault(csv: &Path) {
    let got = rows(csv);
    assert_eq!(got.len(), 5, "the start and four completed steps: {got:?}");
    for (n, (t, y)) in got.iter().enumerate() {
        let want = 0.1 * n as f64;
        assert!(
            (t - want).abs() < 1e-12 && (y - want).abs() < 1e-12,
            "{got:?}"
        );
    }
}

const RUN: [&str; 8] = [
    "--input",
    "u=1",
    "--stop-time",
    "2",
    "--step",
    "0.1",
    "--out",
    "out.csv",
];

#[test]
fn a_segfaulting_fmu_run_isolated_ends_with_one_line_and_the_rows_before_the_fault() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(dir.path(), "CRASH_AT_STEP=4");
    let f = fmu.to_str().unwrap();
    let mut args = vec!["simulate", f, "--isolate"];
    args.extend(RUN);
    let out = trrex(&args, dir.path());
    let line = one_line_error(&out);
    assert!(line.contains("signal 11 (SIGSEGV)"), "{line}");
    assert!(
        line.contains("results up to t = 0.4 s are in out.csv"),
        "{line}"
    );
    assert_rows_up_to_the_fault(&dir.path().join("out.csv"));

    // Without --isolate the documented behaviour: the FMU takes trrex down with it.
    let mut args = vec!["simulate", f];
    args.extend(RUN);
    let out = trrex(&args, dir.path());
    assert_eq!(out.status.signal(), Some(11), "{:?}", out.status);
}

#[test]
fn a_hanging_fmu_run_isolated_is_killed_at_the_timeout() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(dir.path(), "HANG_AT_STEP=4");
    let script = dir.path().join("mission.rhai");
    std::fs::write(&script, "fn on_step(sim) { }\n").unwrap();
    for verb in ["simulate", "run"] {
        let f = fmu.to_str().unwrap();
        let s = script.to_str().unwrap();
        let mut args = match verb {
            "simulate" => vec!["simulate", f],
            _ => vec!["run", s, "--fmu", f],
        };
        args.extend(["--isolate", "--timeout", "1"]);
        args.extend(RUN);
        let started = Instant::now();
        let out = trrex(&args, dir.path());
        let took = started.elapsed();
        let line = one_line_error(&out);
        assert!(
            line.starts_with("trrex: error: timeout: "),
            "{verb}: {line}"
        );
        assert!(line.contains("was killed"), "{verb}: {line}");
        assert!(line.contains("results up to t = 0.4 s"), "{verb}: {line}");
        assert!(
            took >= Duration::from_secs(1) && took < Duration::from_secs(30),
            "{verb}: ended after {took:?}"
        );
        assert_rows_up_to_the_fault(&dir.path().join("out.csv"));
    }
}

/// fmi2Error and fmi2Fatal at step 4 end the run with one line naming the FMU's status, the
/// rows before the fault kept, with and without --isolate (the child's own error, passed on);
/// a single fmi2Discard is an error unless --retry-discarded redoes the step in halves.
#[test]
fn error_fatal_and_discard_mid_run_with_and_without_isolation() {
    let dir = tempfile::tempdir().unwrap();
    for (define, status) in [
        ("ERROR_AT_STEP=4", "returned fmi2Error"),
        ("FATAL_AT_STEP=4", "returned fmi2Fatal"),
        ("DISCARD_AT_STEP=4", "discarded by 'integrator'"),
    ] {
        let fmu = faulty_fmu(dir.path(), define);
        let f = fmu.to_str().unwrap();
        let mut lines = Vec::new();
        for isolate in [false, true] {
            let mut args = vec!["simulate", f];
            if isolate {
                args.push("--isolate");
            }
            args.extend(RUN);
            let out = trrex(&args, dir.path());
            let line = error_line(&out);
            assert!(line.contains(status), "{define}, isolate {isolate}: {line}");
            assert!(
                line.ends_with("(results up to t = 0.4 s are in out.csv)"),
                "{define}, isolate {isolate}: {line}"
            );
            assert_rows_up_to_the_fault(&dir.path().join("out.csv"));
            lines.push(line);
        }
        assert_eq!(
            lines[0], lines[1],
            "{define}: the same error isolated or not"
        );
    }
    // The discarded step redone in halves: the run completes, isolated or not.
    let fmu = faulty_fmu(dir.path(), "DISCARD_AT_STEP=4");
    for isolate in [false, true] {
        let mut args = vec!["simulate", fmu.to_str().unwrap(), "--retry-discarded"];
        if isolate {
            args.push("--isolate");
        }
        args.extend(RUN);
        let out = trrex(&args, dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "isolate {isolate}: {err}");
        assert!(
            err.contains("20 steps to t = 2 s (1 discarded steps redone"),
            "{err}"
        );
        let got = rows(&dir.path().join("out.csv"));
        assert_eq!(got.len(), 21, "every row: {got:?}");
        assert!((got[20].1 - 2.0).abs() < 1e-12, "y(2) = 2: {got:?}");
    }
}

#[test]
fn a_timeout_stops_a_slow_run_at_a_communication_point() {
    // Not isolated: 10^4 steps of 1 ms each (10 s) are far longer than 0.3 s; the run stops at
    // the first communication point after the limit, its rows flushed and complete.
    let dir = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu(dir.path(), "SLOW_STEP_US=1000");
    let out = trrex(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--timeout",
            "0.3",
            "--input",
            "u=1",
            "--stop-time",
            "1e4",
            "--step",
            "1",
            "--out",
            "slow.csv",
        ],
        dir.path(),
    );
    let line = one_line_error(&out);
    assert!(
        line.contains("timeout: the run took more than 0.3 s of wall time (stopped at t = "),
        "{line}"
    );
    let got = rows(&dir.path().join("slow.csv"));
    let (t_last, y_last) = *got.last().unwrap();
    assert!(got.len() > 1 && t_last < 1e4, "{} rows", got.len());
    assert_eq!(y_last, t_last, "y = t in the last row kept");
    assert!(
        line.contains(&format!("stopped at t = {t_last} s")),
        "{line}"
    );
}

#[test]
fn an_isolated_run_that_succeeds_is_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let f = fmu.to_str().unwrap();
    let plain = trrex(
        &["simulate", f, "--input", "u=1", "--out", "a.csv"],
        dir.path(),
    );
    let isolated = trrex(
        &[
            "simulate",
            f,
            "--isolate",
            "--input",
            "u=1",
            "--out",
            "b.csv",
        ],
        dir.path(),
    );
    assert_eq!(plain.status.code(), Some(0));
    assert_eq!(isolated.status.code(), Some(0), "{isolated:?}");
    let read = |n: &str| std::fs::read(dir.path().join(n)).unwrap();
    assert_eq!(read("a.csv"), read("b.csv"));
    assert_eq!(
        String::from_utf8_lossy(&plain.stderr).replace("a.csv", "b.csv"),
        String::from_utf8_lossy(&isolated.stderr)
    );
}

#[test]
fn connected_inputs_are_set_during_initialization_mode() {
    // b.u is connected to a.y, whose start value is 2: b.u must be 2 in the first row already
    // (before, connections were copied from the first step on and b.u read 0 at t0).
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&integrator_fmu(dir.path())).unwrap();
    let fmus = vec![("a".to_string(), fmu.clone()), ("b".to_string(), fmu)];
    let exp = Experiment {
        start_time: 0.0,
        stop_time: 0.2,
        step: 0.1,
        tolerance: None,
    };
    let mut m = Master::new(fmus, exp, MasterOptions::default()).unwrap();
    m.set_value("a.y", "2").unwrap();
    m.connect("a.y -> b.u").unwrap();
    m.record(&["a.y".into(), "b.u".into(), "b.y".into()])
        .unwrap();
    let mut rec = Recording::default();
    m.run(None, &mut rec, &mut |_| {}).unwrap();
    let col = |name: &str| {
        let j = rec.columns.iter().position(|c| c.name == name).unwrap();
        rec.values[j].clone()
    };
    assert_eq!(col("b.u")[0], 2.0, "b.u at t0: {:?}", col("b.u"));
    // The Jacobi scheme is unchanged: b integrates a.y = 2 (a.u = 0) over both steps.
    assert_eq!(col("b.y"), vec![0.0, 0.2, 0.4]);
}

#[test]
fn an_isolated_sweep_makes_a_crashing_and_a_hanging_case_rows_and_goes_on() {
    // Cases k = 1, 2, 3, 4 (u = 1, so y(2 s) = 2k): the FMU segfaults in its fifth step when
    // k = 2 and hangs there when k = 3; the study's 1 s timeout ends the hanging case.
    let dir = tempfile::tempdir().unwrap();
    let fmu = faulty_fmu_with(
        dir.path(),
        &[
            "CRASH_AT_STEP=4",
            "CRASH_IF_K=2",
            "HANG_AT_STEP=4",
            "HANG_IF_K=3",
        ],
    );
    let study = dir.path().join("study.toml");
    let text = format!(
        "[study]\nfmu = {:?}\nstop_time = 2.0\nstep = 0.1\ntimeout = 1\n\
         [parameters]\nu = 1.0\n[cases]\ngrid = {{ k = [1.0, 2.0, 3.0, 4.0] }}\n\
         [metrics]\ny_end = 'final(\"y\")'\n",
        fmu.display().to_string()
    );
    std::fs::write(&study, text).unwrap();
    let s = study.to_str().unwrap();
    let out = trrex(&["sweep", s, "--isolate", "--out", "iso.csv"], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("4 cases") && err.contains("2 failed"), "{err}");
    let mut r = csv::Reader::from_path(dir.path().join("iso.csv")).unwrap();
    let header = r.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4, "{rows:?}");
    let (y, e) = (col("y_end"), col("error"));
    for (row, want) in rows.iter().zip(["2", "", "", "8"]) {
        assert_eq!(&row[y], want, "{row:?}");
    }
    assert_eq!(&rows[0][e], "");
    assert!(
        rows[1][e].contains("died of signal 11 (SIGSEGV)"),
        "{rows:?}"
    );
    assert!(
        rows[2][e].starts_with("timeout: the run took more than 1 s")
            && rows[2][e].contains("was killed"),
        "{rows:?}"
    );
    assert_eq!(&rows[3][e], "");

    // Without isolation the documented behaviour: the crash takes the sweep down (one thread:
    // case 0 is done and its row is in the file, case 1 crashes).
    let out = trrex(
        &["sweep", s, "--jobs", "1", "--out", "plain.csv"],
        dir.path(),
    );
    assert_eq!(out.status.signal(), Some(11), "{:?}", out.status);
    let plain = std::fs::read_to_string(dir.path().join("plain.csv")).unwrap();
    assert_eq!(plain.lines().count(), 2, "the header and case 0: {plain}");
}

#[test]
fn an_isolated_sweep_writes_the_file_of_an_in_process_one() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let study = dir.path().join("study.toml");
    let text = format!(
        "[study]\nfmu = {:?}\nstop_time = 1.0\nstep = 0.1\n[cases]\n\
         grid = {{ k = [1.0, -2.0], u = [0.5, 3.0] }}\n\
         [metrics]\ny_end = 'final(\"y\")'\nsteps = 'final(\"steps\")'\n",
        fmu.display().to_string()
    );
    std::fs::write(&study, text).unwrap();
    let s = study.to_str().unwrap();
    let plain = trrex(&["sweep", s, "--out", "a.csv"], dir.path());
    let isolated = trrex(&["sweep", s, "--isolate", "--out", "b.csv"], dir.path());
    assert_eq!(plain.status.code(), Some(0), "{plain:?}");
    assert_eq!(isolated.status.code(), Some(0), "{isolated:?}");
    let read = |n: &str| std::fs::read_to_string(dir.path().join(n)).unwrap();
    assert_eq!(read("a.csv").lines().count(), 5, "{}", read("a.csv"));
    assert_eq!(read("a.csv"), read("b.csv"));
}
