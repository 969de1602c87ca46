//! The `trrex` binary end to end on the C integrator FMU: info, simulate, run with a script,
//! one-line errors with exit codes, and Ctrl-C leaving a readable CSV.

mod support;

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use support::*;

fn trrex(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_trrex"))
        .args(args)
        .current_dir(cwd)
        .env("CI", "1")
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn info_summarises_the_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let out = trrex(&["info", fmu.to_str().unwrap()], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    for needle in [
        "Model name:        integrator",
        INTEGRATOR_GUID,
        "canGetAndSetFMUstate",
        "start 0 s, stop 2 s, step 0.1 s",
        "Variables (10):",
    ] {
        assert!(s.contains(needle), "missing {needle:?} in\n{s}");
    }
    let u = s
        .lines()
        .find(|l| l.trim_start().starts_with("u "))
        .unwrap();
    let cells: Vec<&str> = u.split_whitespace().collect();
    assert_eq!(
        cells,
        [
            "u",
            "input",
            "continuous",
            "Real",
            "m",
            "0",
            "rate",
            "input"
        ]
    );
    assert!(s.contains("rad (deg)"));
}

#[test]
fn info_does_not_need_a_loadable_binary_and_load_errors_say_why() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nobin.fmu");
    write_zip(
        &p,
        &[
            Entry::File(
                "modelDescription.xml".into(),
                INTEGRATOR_XML.as_bytes().to_vec(),
            ),
            Entry::File(
                "binaries/linux64/integrator.so".into(),
                b"not an ELF file".to_vec(),
            ),
        ],
    );
    let out = trrex(&["info", p.to_str().unwrap()], dir.path());
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains(INTEGRATOR_GUID));
    let out = trrex(&["simulate", p.to_str().unwrap()], dir.path());
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    // dlerror's own words follow libloading's "dlopen failed".
    assert!(
        err.contains("dlopen failed: ") && err.contains("integrator.so"),
        "{err}"
    );
}

#[test]
fn simulate_writes_csv_and_plot_with_defaults_from_the_default_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let out = trrex(
        &[
            "simulate",
            fmu.to_str().unwrap(),
            "--input",
            "u=0.5",
            "--param",
            "k=2",
            "--plot",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("integrator_out.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], r#""time","y","steps","positive""#);
    assert_eq!(lines.len(), 22, "DefaultExperiment: 2 s in steps of 0.1 s");
    assert_eq!(*lines.last().unwrap(), "2,2,20,1");
    let svg = std::fs::read_to_string(dir.path().join("integrator_out.svg")).unwrap();
    assert!(svg.contains("time [s]"));
    assert!(text(&out.stderr).contains("20 steps to t = 2 s"));
}

#[test]
fn states_are_saved_before_each_step_only_when_discarded_steps_are_retried() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let f = fmu.to_str().unwrap();
    let saves = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            f,
            "--stop-time",
            "1",
            "--step",
            "0.1",
            "--verbose",
        ];
        args.extend_from_slice(extra);
        let out = trrex(&args, dir.path());
        assert!(out.status.success(), "{}", text(&out.stderr));
        text(&out.stderr).matches("fmi2GetFMUstate").count()
    };
    assert_eq!(saves(&[]), 0, "a state saved though no retry was asked for");
    assert_eq!(
        saves(&["--retry-discarded"]),
        10,
        "one save before each step"
    );
    // And the retry itself, from the command line: 0.1 s steps redone as 0.05 s halves.
    let out = trrex(
        &[
            "simulate",
            f,
            "--stop-time",
            "1",
            "--step",
            "0.1",
            "--param",
            "max_step=0.06",
            "--retry-discarded",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("integrator_out.csv")).unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    assert_eq!((last[0], last[2]), ("1", "20"), "{csv}");
}

#[test]
fn two_instances_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let f = fmu.to_str().unwrap();
    let with = format!("b={f}");
    let out = trrex(
        &[
            "simulate",
            f,
            "--name",
            "a",
            "--with",
            &with,
            "--connect",
            "a.y -> b.u",
            "--input",
            "a.u=1",
            "--record",
            "a.y,b.y",
            "--stop-time",
            "1",
            "--step",
            "0.1",
            "--out",
            "two.csv",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("two.csv")).unwrap();
    assert!(csv.starts_with(r#""time","a.y","b.y""#), "{csv}");
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(last[0], 1.0);
    assert!((last[2] - 0.45).abs() < 1e-12, "{last:?}");
}

#[test]
fn run_drives_the_fmu_with_a_mission_script() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let script = dir.path().join("mission.rhai");
    std::fs::write(
        &script,
        r#"
fn on_step(sim) {
    if sim.after(0.5) { sim.set("u", 2.0); }
    if sim.after(0.8) { sim.stop("far enough"); }
}
"#,
    )
    .unwrap();
    let out = trrex(
        &[
            "run",
            script.to_str().unwrap(),
            "--fmu",
            fmu.to_str().unwrap(),
            "--out",
            "m.csv",
            "--step",
            "0.1",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("far enough"),
        "{}",
        text(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!((last[0] - 0.8).abs() < 1e-9, "{csv}");
    assert!((last[1] - 0.6).abs() < 1e-9, "y = 2·(0.8 − 0.5): {csv}");
}

#[test]
fn errors_are_one_line_with_nonzero_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let f = fmu.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["info", "nope.fmu"], "nope.fmu"),
        (
            &["simulate", f, "--param", "nope=1"],
            "unknown variable 'nope'",
        ),
        (&["simulate", f, "--param", "k"], "must read name=value"),
        (&["simulate", f, "--param", "y=abc"], "'abc' is not a Real"),
        (
            &["simulate", f, "--stop-time", "-1"],
            "stop time -1 s must be after",
        ),
        (
            &["simulate", f, "--step", "0"],
            "step size 0 s must be positive",
        ),
        (
            &[
                "simulate",
                f,
                "--param",
                "max_step=1e-9",
                "--stop-time",
                "0.2",
            ],
            "discarded by 'integrator'",
        ),
    ];
    for (args, needle) in cases {
        let out = trrex(args, dir.path());
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = text(&out.stderr);
        let line = err
            .lines()
            .find(|l| l.starts_with("trrex: error: "))
            .unwrap_or_else(|| panic!("{args:?}: {err}"));
        assert!(line.contains(needle), "{args:?}: {line}");
    }
    let out = trrex(&["simulate"], dir.path());
    assert_eq!(out.status.code(), Some(2), "usage error");
    let out = trrex(&["simulate", "--help"], dir.path());
    assert!(out.status.success() && text(&out.stdout).contains("--stop-time"));
}

#[test]
fn ctrl_c_stops_the_run_and_keeps_a_readable_csv() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = integrator_fmu(dir.path());
    let csv = dir.path().join("long.csv");
    let child = Command::new(env!("CARGO_BIN_EXE_trrex"))
        .args([
            "simulate",
            fmu.to_str().unwrap(),
            "--input",
            "u=1",
            "--stop-time",
            "1e5",
        ])
        .args(["--step", "1e-3", "--out", csv.to_str().unwrap()])
        .env("CI", "1")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    // Wait until rows are on disk, then interrupt as a terminal's Ctrl-C would.
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 3 {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "no rows written"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("stopped: interrupted"),
        "{}",
        text(&out.stderr)
    );
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    assert_eq!(reader.headers().unwrap().get(0), Some("time"));
    let rows: Vec<Vec<f64>> = reader
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .map(|x| x.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    assert!(rows.len() >= 2);
    let last = rows.last().unwrap();
    assert!(last[0] < 1e5);
    assert!(
        (last[1] - last[0]).abs() < 1e-6 * last[0].max(1.0),
        "y = t: {last:?}"
    );
}
