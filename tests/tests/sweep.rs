//! End to end: `trrex sweep` on the packaged cylinder FMU and the example studies of
//! `scripts/studies/`.
//!
//! - the peak-speed study (6 cases, a mission script per case) reproduces the prototype's
//!   peak speeds and gives the same file on 1 and 2 threads;
//! - the steepest-slope study (a search per design) gives the same file run locally, in two
//!   shards (one picked up from Slurm's array variables) merged, and interrupted by Ctrl-C
//!   then resumed;
//! - a Monte Carlo study killed with SIGKILL (and its last line cut, as a kill mid-write
//!   would) resumes to the file of an uninterrupted run;
//! - failing cases (a parameter out of range, a script that throws, a run past the per-case
//!   timeout) are rows with their message, the others run;
//! - progress: lines in a log, a bar on a terminal, with cases done, failures, time left;
//! - slope searches on the rover FMU (`trrex.fmu`) agree with single `trrex simulate` runs
//!   at the slope found and at the closest slope that failed;
//! - bad study files are refused, naming file, line and key, before anything runs;
//! - `--slurm` writes an array job and a dependent merge job, `--submit` submits them.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use trrex_e2e::{cylinder_fmu, output, root, rover_fmu, scratch, text, trrex};

fn studies() -> PathBuf {
    root().join("scripts/studies")
}

/// Runs `trrex sweep <args>` and returns stderr, asserting success.
fn sweep_ok(args: &[&std::ffi::OsStr]) -> String {
    let out = output(trrex().arg("sweep").args(args));
    assert!(out.status.success(), "{}", text(&out));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn os(p: &Path) -> &std::ffi::OsStr {
    p.as_os_str()
}

/// The rows of a result file as maps of column → cell.
fn rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            header
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &std::collections::HashMap<String, String>, col: &str) -> f64 {
    row[col]
        .parse()
        .unwrap_or_else(|_| panic!("{col} = '{}' in {row:?}", row[col]))
}

#[test]
fn peak_speed_study_reproduces_the_prototype_on_one_and_two_threads() {
    cylinder_fmu();
    let dir = scratch("sweep_peak");
    let study = studies().join("cylinder_peak_speed.toml");
    let (one, two) = (dir.join("one.csv"), dir.join("two.csv"));
    sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "1".as_ref(),
        "--out".as_ref(),
        os(&one),
    ]);
    let log = sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        os(&two),
        "--plot".as_ref(),
    ]);
    assert!(log.contains("6 run on 2 threads"), "{log}");
    let text1 = std::fs::read_to_string(&one).unwrap();
    assert_eq!(text1, std::fs::read_to_string(&two).unwrap());
    let r = rows(&one);
    assert_eq!(r.len(), 6);
    assert!(r.iter().all(|row| row["error"].is_empty()), "{r:?}");
    // Surface 2: the paper's prototype peaked at about 20 / 50 / 65 deg/s before the second
    // leg opened; this model gives 21.9 / 55.8 / 73.5 (README), A stalls at 12.1 s.
    let surface2: Vec<f64> = r
        .iter()
        .filter(|row| row["surface"] == "2")
        .map(|row| num(row, "peak_before_second_deg_s"))
        .collect();
    for (got, want) in surface2.iter().zip([21.9, 55.8, 73.5]) {
        assert!((got - want).abs() < 0.05, "{surface2:?}");
    }
    let a2 = r
        .iter()
        .find(|row| row["design"] == "A" && row["surface"] == "2")
        .unwrap();
    assert!((num(a2, "stall_s") - 12.1).abs() < 0.1, "{a2:?}");
    assert_eq!(a2["parameterSet"], "prototype_a.toml,surface2.toml");
    // Every design is faster on the terrazzo (Surface 1) than on the carpet.
    for d in ["A", "B", "C"] {
        let peak = |s: &str| {
            num(
                r.iter()
                    .find(|row| row["design"] == d && row["surface"] == s)
                    .unwrap(),
                "peak_deg_s",
            )
        };
        assert!(peak("1") > peak("2"), "design {d}");
    }
    let svg = std::fs::read_to_string(dir.join("two.svg")).unwrap();
    for needle in ["peak_before_second_deg_s", "design", "surface=2", "<rect"] {
        assert!(svg.contains(needle), "{needle} missing from the plot");
    }
}

/// Waits until `path` holds at least one result row (or `limit` passes).
fn wait_for_a_row(path: &Path, limit: Duration) -> bool {
    let t = Instant::now();
    while t.elapsed() < limit {
        let lines = std::fs::read_to_string(path).map_or(0, |s| s.lines().count());
        if lines >= 2 {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

#[test]
fn slope_search_is_the_same_local_sharded_and_resumed() {
    cylinder_fmu();
    let dir = scratch("sweep_slope");
    let study = studies().join("cylinder_max_slope.toml");
    let local = dir.join("local.csv");
    sweep_ok(&[os(&study), "--out".as_ref(), os(&local)]);
    let reference = std::fs::read_to_string(&local).unwrap();
    let r = rows(&local);
    assert_eq!(r.len(), 3);
    let slopes: Vec<f64> = r.iter().map(|row| num(row, "max_slope_deg")).collect();
    // More end mass climbs steeper (A < B < C); each search closed to within 0.1 deg.
    assert!(slopes[0] < slopes[1] && slopes[1] < slopes[2], "{slopes:?}");
    for row in &r {
        assert_eq!(row["search"], "bracketed", "{row:?}");
        let gap = num(row, "failed_at") - num(row, "max_slope_deg");
        assert!(gap > 0.0 && gap <= 0.1, "{row:?}");
        assert!(!row["failure_mode"].is_empty());
    }

    // Two shards: one by --shard, one as a Slurm array task would see it; then merged.
    let merged = dir.join("merged.csv");
    sweep_ok(&[
        os(&study),
        "--out".as_ref(),
        os(&merged),
        "--shard".as_ref(),
        "0/2".as_ref(),
    ]);
    let out = output(
        trrex()
            .args(["sweep".as_ref(), os(&study), "--out".as_ref(), os(&merged)])
            .env("SLURM_ARRAY_TASK_ID", "1")
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_COUNT", "2"),
    );
    assert!(out.status.success(), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("(shard 1/2)"));
    assert!(dir.join("merged.shard-1-of-2.csv").is_file());
    sweep_ok(&[
        "merge".as_ref(),
        os(&study),
        "--out".as_ref(),
        os(&merged),
        "--shards".as_ref(),
        "2".as_ref(),
    ]);
    assert_eq!(reference, std::fs::read_to_string(&merged).unwrap());

    // Ctrl-C after the first row: exit 130, the finished rows kept; the same command resumes.
    let resumed = dir.join("resumed.csv");
    let child = Command::new(trrex_e2e::trrex_bin())
        .current_dir(root())
        .args([
            "sweep".as_ref(),
            os(&study),
            "--jobs".as_ref(),
            "1".as_ref(),
            "--out".as_ref(),
            os(&resumed),
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    assert!(
        wait_for_a_row(&resumed, Duration::from_secs(60)),
        "no row appeared"
    );
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let done = child.wait_with_output().unwrap();
    let log = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{log}");
    assert!(log.contains("interrupted"), "{log}");
    let partial = rows(&resumed);
    assert!(
        !partial.is_empty() && partial.len() < 3,
        "{} rows",
        partial.len()
    );
    let log = sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "1".as_ref(),
        "--out".as_ref(),
        os(&resumed),
    ]);
    assert!(
        log.contains(&format!("{} from the result file", partial.len())),
        "{log}"
    );
    assert_eq!(reference, std::fs::read_to_string(&resumed).unwrap());
}

/// Twelve random cases of the relaxed (constraint-relaxation) cylinder, about 0.1 s of CPU
/// each: slow enough that a kill lands while most are still running.
const RELAXED_MONTE_CARLO: &str = r#"
stop_time = 5.0
[parameters]
formulation = 1
actuate = true
controller = 2
[cases.random]
samples = 12
seed = 3
design = { choice = ["a", "b", "c"] }
Crr = { uniform = [0.01, 0.04] }
[derive]
parameterSet = '`prototype_${design}.toml,surface1.toml`'
[metrics]
distance_m = 'final("x")'
peak_deg_s = 'deg(peak("omega"))'
"#;

#[test]
fn a_killed_sweep_resumes_to_the_same_file() {
    let dir = scratch("sweep_kill");
    let study = dir.join("mc.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nfmu = {:?}\nstep = 0.01\n{RELAXED_MONTE_CARLO}",
            cylinder_fmu().display().to_string()
        ),
    )
    .unwrap();
    let reference = dir.join("reference.csv");
    sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "1".as_ref(),
        "--out".as_ref(),
        os(&reference),
    ]);
    let reference = std::fs::read_to_string(&reference).unwrap();
    assert_eq!(reference.lines().count(), 13);

    // SIGKILL on 2 threads once a row is in: no handler runs, the file keeps the rows
    // streamed so far (in the order they finished).
    let killed = dir.join("killed.csv");
    let mut child = Command::new(trrex_e2e::trrex_bin())
        .current_dir(root())
        .args([
            "sweep".as_ref(),
            os(&study),
            "--jobs".as_ref(),
            "2".as_ref(),
            "--out".as_ref(),
            os(&killed),
        ])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    assert!(
        wait_for_a_row(&killed, Duration::from_secs(60)),
        "no row appeared"
    );
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&status),
        Some(9)
    );
    let partial = rows(&killed);
    assert!(
        !partial.is_empty() && partial.len() < 12,
        "{} rows",
        partial.len()
    );
    for row in &partial {
        let line = reference
            .lines()
            .find(|l| l.ends_with(&format!(",{}", row["key"])))
            .unwrap_or_else(|| panic!("{row:?} is not a row of the reference"));
        assert!(line.starts_with(&format!("{},", row["case"])), "{line}");
    }
    // A kill in the middle of a write would leave the last line cut short, here inside its
    // key: that row is dropped and its case runs again.
    let mut text = std::fs::read_to_string(&killed).unwrap();
    text.truncate(text.len() - 4);
    std::fs::write(&killed, &text).unwrap();
    let log = sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        os(&killed),
    ]);
    let kept = partial.len() - 1;
    if kept > 0 {
        assert!(
            log.contains(&format!("{kept} from the result file, {} run", 12 - kept)),
            "{log}"
        );
    } else {
        assert!(log.contains("12 run on 2 threads"), "{log}");
    }
    assert_eq!(reference, std::fs::read_to_string(&killed).unwrap());
}

/// `target/fmu/trrex.fmu`, fresh.
/// The final x (m) of a single `trrex simulate` run of the rover, and whether it stalled.
fn rover_run(dir: &Path, name: &str, parameter_set: &str, beta: &str) -> (f64, bool) {
    let csv = dir.join(format!("{name}.csv"));
    let o = output(trrex().args([
        "simulate".as_ref(),
        os(&rover_fmu()),
        "--stop-time".as_ref(),
        "20".as_ref(),
        "--step".as_ref(),
        "0.01".as_ref(),
        "--param".as_ref(),
        format!("parameterSet={parameter_set}").as_ref(),
        "--param".as_ref(),
        "actuate=true".as_ref(),
        "--param".as_ref(),
        format!("beta={beta}").as_ref(),
        "--out".as_ref(),
        os(&csv),
    ]));
    assert!(o.status.success(), "{}", text(&o));
    let t = trrex_e2e::Table::read(&csv).unwrap();
    let x = *t.col("x").last().unwrap();
    (x, t.col("stalled").iter().any(|&s| s > 0.5))
}

#[test]
fn rover_slope_searches_agree_with_single_runs() {
    // The shape of the sphere's parametric study I (steepest slope per design and terrain)
    // on trrex.fmu: designs A1 and C1 on terrains I and III, end-over-end gait.
    let dir = scratch("sweep_rover");
    let study = dir.join("slope.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nfmu = {:?}\nstop_time = 20.0\nstep = 0.01\n{}",
            rover_fmu().display().to_string(),
            r#"
[parameters]
actuate = true
[cases]
grid = { design = ["a", "c"], terrain = ["I", "III"] }
[derive]
parameterSet = '`chassis_${design}.toml,legs_${design}1.toml,terrain_${terrain}.toml`'
beta = 'rad(slope_deg)'
[search]
parameter = "slope_deg"
goal = "max"
start = 0.0
step = 2.0
limit = 40.0
resolution = 0.25
predicate = 'final("x") > 1.0 && rise("stalled") == ()'
[metrics]
x_m = 'final("x")'
"#
        ),
    )
    .unwrap();
    let out = dir.join("r.csv");
    sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        os(&out),
    ]);
    let r = rows(&out);
    assert_eq!(r.len(), 4);
    let mut bracketed = 0;
    for (i, row) in r.iter().enumerate() {
        assert!(row["error"].is_empty(), "{row:?}");
        let failed_at = num(row, "failed_at");
        // The closest slope that failed does fail on its own.
        let (x, stalled) = rover_run(
            &dir,
            &format!("fail{i}"),
            &row["parameterSet"],
            &failed_at.to_radians().to_string(),
        );
        assert!(x <= 1.0 || stalled, "{row:?}: climbs at {failed_at} deg");
        if row["search"] == "fails at start" {
            assert!(
                row["max_slope_deg"].is_empty() && failed_at == 0.0,
                "{row:?}"
            );
            continue;
        }
        assert_eq!(row["search"], "bracketed", "{row:?}");
        bracketed += 1;
        let found = num(row, "max_slope_deg");
        assert!(failed_at > found && failed_at - found <= 0.25, "{row:?}");
        // The slope found climbs on its own, to the same final x as the sweep's metric.
        let (x, stalled) = rover_run(&dir, &format!("ok{i}"), &row["parameterSet"], &row["beta"]);
        assert!(x > 1.0 && !stalled, "{row:?}");
        assert_eq!(x, num(row, "x_m"), "{row:?}");
    }
    assert!(bracketed > 0, "no search was bracketed: {r:?}");
}

/// A study file in `dir` over the cylinder FMU, with `body` after its `[study]` table.
fn cylinder_study(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("study.toml");
    let text = format!(
        "[study]\nfmu = {:?}\nstop_time = 2.0\nstep = 0.01\n{body}",
        cylinder_fmu().display().to_string()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// A study of four cases, three failing in different ways: a parameter out of range (a slope
/// of 100 deg), a mission script that throws in `init`, and a run past the study's per-case
/// wall-time limit (the script burns about 5 ms of rhai per step for 200 steps, against a
/// 0.3 s timeout; the good case takes a few ms even on a loaded machine).
fn failing_study(dir: &Path) -> PathBuf {
    std::fs::write(
        dir.join("boom.rhai"),
        "fn init(sim) {\n    if case_values().boom { throw \"boom at start\"; }\n}\n\
         fn on_step(sim) {\n    if case_values().slow { let i = 0; while i < 50000 { i += 1; } }\n}\n",
    )
    .unwrap();
    cylinder_study(
        dir,
        "script = \"boom.rhai\"\ntimeout = 0.3\n[cases]\n\
         zip = { slope_deg = [0.0, 100.0, 0.0, 0.0], boom = [false, false, true, false], \
         slow = [false, false, false, true] }\n\
         [derive]\nbeta = 'rad(slope_deg)'\n[metrics]\nx_end = 'final(\"x\")'\n",
    )
}

#[test]
fn failing_cases_are_rows_with_their_message() {
    let dir = scratch("sweep_failures");
    let study = failing_study(&dir);
    let out = dir.join("r.csv");
    let log = sweep_ok(&[os(&study), "--out".as_ref(), os(&out)]);
    assert!(log.contains("3 failed"), "{log}");
    let r = rows(&out);
    assert_eq!(r.len(), 4);
    assert!(
        r[0]["error"].is_empty() && !r[0]["x_end"].is_empty(),
        "{:?}",
        r[0]
    );
    assert!(
        r[1]["error"].contains("cannot set 'trrex_cylinder.beta'")
            && r[1]["error"].contains("outside its range"),
        "{:?}",
        r[1]
    );
    assert!(
        r[2]["error"].contains("boom.rhai:2:") && r[2]["error"].contains("boom at start"),
        "{:?}",
        r[2]
    );
    assert!(
        r[3]["error"].starts_with("timeout: the run took more than 0.3 s of wall time"),
        "{:?}",
        r[3]
    );
    for row in &r[1..] {
        assert!(row["x_end"].is_empty(), "{row:?}");
    }
}

#[test]
fn progress_shows_cases_failures_and_time_left() {
    let dir = scratch("sweep_progress");
    let study = failing_study(&dir);
    // Without a terminal (a log, a Slurm job): lines, here one per finished case but the last.
    let out = dir.join("lines.csv");
    let log = sweep_ok(&[
        os(&study),
        "--jobs".as_ref(),
        "1".as_ref(),
        "--progress-every".as_ref(),
        "0".as_ref(),
        "--out".as_ref(),
        os(&out),
    ]);
    let lines: Vec<&str> = log.lines().filter(|l| l.contains("/4 cases")).collect();
    assert_eq!(lines.len(), 3, "{log}");
    for (k, (line, failed)) in lines.iter().zip([0, 1, 2]).enumerate() {
        let want = format!("trrex sweep: {}/4 cases, {failed} failed, ", k + 1);
        assert!(
            line.starts_with(&want) && line.ends_with(" s left"),
            "{line}"
        );
    }
    // On a terminal: the bar, redrawn as cases finish (run under a pseudo-terminal by
    // util-linux `script`, with CI unset since CI logs get no bar).
    let out = dir.join("bar.csv");
    let cmd = format!(
        "'{}' sweep '{}' --jobs 1 --out '{}'",
        trrex_e2e::trrex_bin().display(),
        study.display(),
        out.display()
    );
    let o = output(
        Command::new("script")
            .args(["-qec", &cmd, "/dev/null"])
            .env_remove("CI")
            .current_dir(root()),
    );
    let screen = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", text(&o));
    for needle in [
        "0/4 cases, 0 failed",
        "4/4 cases, 3 failed",
        " left",
        "\u{1b}[",
    ] {
        assert!(
            screen.contains(needle),
            "{needle:?} missing from {screen:?}"
        );
    }
    assert_eq!(rows(&out).len(), 4);
}

#[test]
fn bad_study_files_are_refused_before_anything_runs() {
    let dir = scratch("sweep_bad");
    let cases: [(&str, &str); 16] = [
        ("[cases]\ngrid = { Crr = \"low\" }\n", "study.toml:6:16: key `cases.grid.Crr`: expected a list"),
        ("[parameters]\nCrr = \"low\"\n", "study.toml:6:1: key `parameters.Crr`: 'Crr': the variable is Real, and low is a string"),
        ("[parameters]\ncontroller = 1.5\n", "study.toml:6:1: key `parameters.controller`: 'controller': the variable is Integer"),
        ("[cases]\ngrid = { Cr = [0.1] }\n", "study.toml:6:10: key `cases.grid.Cr`: 'Cr' is not a variable of trrex_cylinder (did you mean Crr?)"),
        ("[metrics]\nv = 'final(\"omgea\")'\n", "study.toml:6:5: key `metrics.v`: 'omgea' is not a recorded variable (did you mean omega?)"),
        ("[metrics]\nv = 'final(\"x\") +'\n", "study.toml:6:5: key `metrics.v`:"),
        ("[search]\nparameter = \"beta\"\ngoal = \"max\"\nstart = 0.1\nstep = 0.1\nlimit = 0.0\nresolution = 0.01\npredicate = 'true'\n", "study.toml:10:9: key `search.limit`"),
        ("[search]\nparameter = \"beta\"\ngoal = \"max\"\nstart = 0.0\nstep = 0.1\nlimit = 1.0\nresolution = 0.01\npredicate = 'final(\"x\")'\n", "study.toml:12:13: key `search.predicate`: the predicate must give true or false"),
        ("[metric]\nv = '1'\n", "study.toml:5:2: key `metric`: unknown field `metric`"),
        ("stop_tme = 1.0\n", "study.toml:5:1: key `study.stop_tme`: unknown field `stop_tme`, expected one of"),
        ("timeout = \"60\"\n", "study.toml:5:11: key `study.timeout`: invalid type: string \"60\", expected"),
        ("script = \"nope.rhai\"\n", "study.toml:5:10: key `study.script`: cannot read"),
        ("[cases.random]\nsamples = 3\nseed = 1\nCrr = { gauss = [0.1, 0.01] }\n", "study.toml:8:7: key `cases.random.Crr`: unknown distribution `gauss`: use uniform"),
        ("[cases.random]\nsamples = 3\nseed = 1\nCrr = { normal = [0.1, -0.01] }\n", "study.toml:8:7: key `cases.random.Crr`: `normal` needs sd > 0, got -0.01"),
        ("[cases.random]\nsamples = 3\nCrr = { uniform = [0.01, 0.05] }\n", "study.toml:6:1: key `cases.random`: `seed` is required"),
        ("fmu = \"no/such.fmu\"\n", "study.toml:5:1: key `study.fmu`: duplicate key"),
    ];
    let missing_fmu = dir.join("missing_fmu.toml");
    std::fs::write(
        &missing_fmu,
        "[study]\nfmu = \"no/such.fmu\"\nstop_time = 1.0\n",
    )
    .unwrap();
    let o = output(trrex().args(["sweep".as_ref(), os(&missing_fmu)]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("missing_fmu.toml:2:7: key `study.fmu`: cannot load ")
            && err.contains("no/such.fmu: No such file"),
        "{err}"
    );
    for (body, expected) in cases {
        let study = cylinder_study(&dir, body);
        let out = dir.join("never.csv");
        let o = output(trrex().args(["sweep".as_ref(), os(&study), "--out".as_ref(), os(&out)]));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{body}: {err}");
        assert!(
            err.contains(expected),
            "{body}\nexpected: {expected}\ngot: {err}"
        );
        assert!(!out.exists(), "nothing may run for a bad study");
    }
}

#[test]
fn slurm_jobs_are_written_and_submitted_with_a_dependency() {
    let dir = scratch("sweep_slurm");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    // A stand-in sbatch: records its arguments and answers with a job id (100, 101, ...).
    let fake = bin.join("sbatch");
    std::fs::write(
        &fake,
        "#!/bin/sh\necho \"$@\" >> \"$(dirname \"$0\")/calls.log\"\nn=$(wc -l < \"$(dirname \"$0\")/calls.log\")\necho \"$((99 + n))\"\n",
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
    let study = cylinder_study(&dir, "[cases]\ngrid = { Crr = [0.01, 0.02, 0.03] }\n[slurm]\ncpus_per_task = 2\ntime = \"00:10:00\"\n");
    let out = dir.join("res.csv");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let o = output(
        trrex()
            .args(["sweep".as_ref(), os(&study), "--out".as_ref(), os(&out)])
            .args([
                "--slurm",
                "--submit",
                "--shards",
                "2",
                "--sbatch=--qos=short",
            ])
            .env("PATH", path),
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "100 101");
    let array = std::fs::read_to_string(dir.join("res.slurm/array.sbatch")).unwrap();
    for needle in [
        "#SBATCH --array=0-1\n",
        "#SBATCH --cpus-per-task=2\n",
        "#SBATCH --time=00:10:00\n",
        "#SBATCH --qos=short\n",
        "sweep '",
        "--shard \"${SLURM_ARRAY_TASK_ID}/2\"",
        "--jobs \"${SLURM_CPUS_PER_TASK:-1}\"",
    ] {
        assert!(array.contains(needle), "{needle} missing:\n{array}");
    }
    let merge = std::fs::read_to_string(dir.join("res.slurm/merge.sbatch")).unwrap();
    assert!(
        merge.contains("sweep merge '") && merge.contains("--shards 2"),
        "{merge}"
    );
    let calls = std::fs::read_to_string(bin.join("calls.log")).unwrap();
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert!(calls[0].starts_with("--parsable ") && calls[0].ends_with("array.sbatch"));
    assert!(calls[1].contains("--dependency=afterok:100") && calls[1].ends_with("merge.sbatch"));
    assert!(!out.exists(), "--slurm does not run the study here");
    assert!(!array.contains("--isolate"), "{array}");
    // `--isolate` given to the submitting command reaches the array tasks.
    let o = output(
        trrex()
            .args(["sweep".as_ref(), os(&study), "--out".as_ref(), os(&out)])
            .args(["--slurm", "--shards", "2", "--isolate"]),
    );
    assert!(o.status.success(), "{}", text(&o));
    let array = std::fs::read_to_string(dir.join("res.slurm/array.sbatch")).unwrap();
    assert!(
        array.contains("--jobs \"${SLURM_CPUS_PER_TASK:-1}\" --isolate\n"),
        "{array}"
    );
}
