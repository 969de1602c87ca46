//! The master over the C integrator FMU (y' = k·u): exact values, connections between two
//! instances, Discard recovery, termination, supervisors, CSV results of complete and
//! interrupted runs.

mod support;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use support::*;
use trrex::error::MasterError;
use trrex::fmi::instance::Fmu;
use trrex::master::{Control, Experiment, Master, MasterOptions, SimAccess, Supervisor};
use trrex::results::{CsvWriter, Recording, ResultSink, Tee};

fn experiment(stop: f64, step: f64) -> Experiment {
    Experiment {
        start_time: 0.0,
        stop_time: stop,
        step,
        tolerance: None,
    }
}

fn master(fmu: &Fmu, names: &[&str], stop: f64, step: f64) -> Master {
    let fmus = names.iter().map(|n| (n.to_string(), fmu.clone())).collect();
    Master::new(fmus, experiment(stop, step), MasterOptions::default()).unwrap()
}

fn column<'a>(rec: &'a Recording, name: &str) -> &'a [f64] {
    let j = rec
        .columns
        .iter()
        .position(|c| c.name == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &rec.values[j]
}

fn run(
    m: &mut Master,
    sup: Option<&mut dyn Supervisor>,
) -> (Result<trrex::master::RunSummary, MasterError>, Recording) {
    let mut rec = Recording::default();
    let r = m.run(sup, &mut rec, &mut |_| {});
    (r, rec)
}

struct Fixture {
    _dir: tempfile::TempDir,
    fmu: Fmu,
    path: PathBuf,
}

fn fixture() -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    let path = integrator_fmu(dir.path());
    Fixture {
        fmu: Fmu::open(&path).unwrap(),
        path,
        _dir: dir,
    }
}

fn fixture_without_state() -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let xml = INTEGRATOR_XML.replace(
        "canGetAndSetFMUstate=\"true\"",
        "canGetAndSetFMUstate=\"false\"",
    );
    let path = dir.path().join("nostate.fmu");
    write_zip(&path, &integrator_entries(&so, &xml));
    Fixture {
        fmu: Fmu::open(&path).unwrap(),
        path,
        _dir: dir,
    }
}

#[test]
fn single_fmu_integrates_exactly_and_hits_the_stop_time() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 1.0, 0.3);
    m.set_value("k", "2").unwrap();
    m.set_value("u", "1.5").unwrap();
    let (r, rec) = run(&mut m, None);
    let s = r.unwrap();
    assert_eq!(s.steps, 4);
    assert_eq!(s.stopped, None);
    assert_eq!(rec.time, vec![0.0, 0.3, 0.6, 3.0 * 0.3, 1.0]);
    let y = column(&rec, "y");
    for (t, y) in rec.time.iter().zip(y) {
        assert!((y - 3.0 * t).abs() < 1e-12, "y({t}) = {y}");
    }
    assert_eq!(column(&rec, "steps"), [0.0, 1.0, 2.0, 3.0, 4.0]);
    assert_eq!(column(&rec, "positive"), [0.0, 1.0, 1.0, 1.0, 1.0]);
    assert!(rec.columns[2].boolean);
    assert_eq!(rec.columns[0].unit.as_deref(), Some("m"));
}

#[test]
fn two_instances_connected_follow_the_jacobi_scheme() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a", "b"], 1.0, 0.1);
    m.set_value("a.u", "1").unwrap();
    m.connect("a.y -> b.u").unwrap();
    m.record(&["a.y".into(), "b.y".into()]).unwrap();
    let (r, rec) = run(&mut m, None);
    assert_eq!(r.unwrap().steps, 10);
    // a.y = t; b integrates a.y held over each step: b.y(t_n) = h² n(n-1)/2.
    let b = column(&rec, "b.y");
    for (n, by) in b.iter().enumerate() {
        let expect = 0.01 * (n * n.saturating_sub(1)) as f64 / 2.0;
        assert!(
            (by - expect).abs() < 1e-12,
            "b.y at n = {n}: {by} vs {expect}"
        );
    }
    assert!((column(&rec, "a.y")[10] - 1.0).abs() < 1e-12);
}

#[test]
fn connections_and_values_are_checked() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a", "b"], 1.0, 0.1);
    let e = m.connect("a.y -> b.y").unwrap_err().to_string();
    assert!(e.contains("'b.y' is not an input"), "{e}");
    let e = m.connect("a.u -> b.u").unwrap_err().to_string();
    assert!(e.contains("'a.u' is not an output"), "{e}");
    let e = m.connect("a.positive -> b.u").unwrap_err().to_string();
    assert!(e.contains("Boolean") && e.contains("Real"), "{e}");
    let e = m.connect("a.y b.u").unwrap_err().to_string();
    assert!(e.contains("->"), "{e}");
    let e = m.connect("a.nope -> b.u").unwrap_err().to_string();
    assert!(e.contains("unknown variable 'a.nope'"), "{e}");
    m.connect("a.y -> b.u").unwrap();
    let e = m.connect("b.y -> b.u").unwrap_err().to_string();
    assert!(e.contains("connected twice"), "{e}");
    let e = m.set_value("b.u", "1").unwrap_err().to_string();
    assert!(e.contains("connected"), "{e}");
    let e = m.set_value("k", "1").unwrap_err().to_string();
    assert!(e.contains("ambiguous") && e.contains("a, b"), "{e}");
    let e = m.set_value("a.steps", "3").unwrap_err().to_string();
    assert!(
        e.contains("cannot set 'a.steps'") && e.contains("output"),
        "{e}"
    );
    let e = m.set_value("a.k", "two").unwrap_err().to_string();
    assert!(e.contains("'two' is not a Real"), "{e}");
    let e = m.set_value("a.k", "1000").unwrap_err().to_string();
    assert!(e.contains("outside its range [-100, 100]"), "{e}");
    let e = m.record(&["a.label".into()]).unwrap_err().to_string();
    assert!(e.contains("String"), "{e}");
    assert!(Master::new(
        vec![("x".into(), f.fmu.clone()), ("x".into(), f.fmu.clone())],
        experiment(1.0, 0.1),
        MasterOptions::default()
    )
    .is_err());
    assert!(Master::new(
        vec![("x".into(), f.fmu.clone())],
        experiment(1.0, 0.0),
        MasterOptions::default()
    )
    .is_err());
}

#[test]
fn discarded_steps_are_rolled_back_and_halved() {
    let f = fixture();
    let opts = MasterOptions {
        retry_discarded: true,
        ..MasterOptions::default()
    };
    let fmus = vec![("a".to_string(), f.fmu.clone())];
    let mut m = Master::new(fmus, experiment(1.0, 0.1), opts).unwrap();
    m.set_value("u", "1").unwrap();
    m.set_value("max_step", "0.03").unwrap();
    let (r, rec) = run(&mut m, None);
    let s = r.unwrap();
    assert_eq!(s.steps, 10);
    // 0.1 -> 0.05 -> 0.025 accepted: per macro step 1 + 2 halvings retried.
    assert_eq!(s.retried_steps, 30);
    assert_eq!(column(&rec, "steps")[10], 40.0);
    assert!((column(&rec, "y")[10] - 1.0).abs() < 1e-12);
    assert_eq!(*rec.time.last().unwrap(), 1.0);
}

#[test]
fn discard_beyond_the_halving_limit_stops_with_a_clear_error() {
    let f = fixture();
    let fmus = vec![("a".to_string(), f.fmu.clone())];
    let opts = MasterOptions {
        retry_discarded: true,
        max_halvings: 2,
        verbose: false,
    };
    let mut m = Master::new(fmus, experiment(1.0, 0.1), opts).unwrap();
    m.set_value("max_step", "0.001").unwrap();
    let (r, rec) = run(&mut m, None);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("discarded by 'a'") && e.contains("halving the step 2 times"),
        "{e}"
    );
    assert!(e.contains("step too large"), "FMU log missing: {e}");
    assert_eq!(rec.time, [0.0]);
}

#[test]
fn without_retries_a_discard_stops_the_run_and_says_how_to_retry() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 1.0, 0.1);
    m.set_value("u", "1").unwrap();
    m.set_value("max_step", "0.03").unwrap();
    let (r, rec) = run(&mut m, None);
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("discarded by 'a'") && e.contains("--retry-discarded"),
        "{e}"
    );
    assert_eq!(rec.time, [0.0], "no step was redone");
}

/// Sets max_step small at t = 0.5 on an FMU that cannot roll back.
struct ShrinkAt(f64);
impl Supervisor for ShrinkAt {
    fn start(&mut self, _: &mut dyn SimAccess) -> Result<Control, MasterError> {
        Ok(Control::Continue)
    }
    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        if sim.time() >= self.0 - 1e-9 {
            let v = sim.resolve("max_step")?;
            sim.set_real(v, 1e-6)?;
        }
        Ok(Control::Continue)
    }
    fn finish(&mut self, _: &mut dyn SimAccess) -> Result<(), MasterError> {
        Ok(())
    }
}

#[test]
fn discard_without_state_support_stops_and_keeps_the_csv_readable() {
    let f = fixture_without_state();
    let mut m = master(&f.fmu, &["a"], 1.0, 0.1);
    m.set_value("u", "2").unwrap();
    let out = f._dir.path().join("partial.csv");
    let mut csv = CsvWriter::create(&out).unwrap();
    let r = m.run(Some(&mut ShrinkAt(0.5)), &mut csv, &mut |_| {});
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("t = 0.5") && e.contains("cannot be retried"),
        "{e}"
    );
    drop(csv);
    let rows = read_csv(&out);
    assert_eq!(rows.0, ["time", "y", "steps", "positive"]);
    let times: Vec<f64> = rows.1.iter().map(|r| r[0]).collect();
    assert_eq!(times.len(), 6);
    assert!((times[5] - 0.5).abs() < 1e-12);
    assert!((rows.1[5][1] - 1.0).abs() < 1e-12);
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|x| x.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn csv_is_fmpy_formatted() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 0.3, 0.1);
    m.set_value("u", "1e-7").unwrap();
    let out = f._dir.path().join("r.csv");
    let mut csv = CsvWriter::create(&out).unwrap();
    m.run(None, &mut csv, &mut |_| {}).unwrap();
    drop(csv);
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], r#""time","y","steps","positive""#);
    assert_eq!(lines[1], "0,0,0,0");
    assert_eq!(lines[2], "0.1,1e-8,1,1");
    assert_eq!(lines.len(), 5);
    assert_eq!(lines[4], "0.3,3e-8,3,1");
}

#[test]
fn fmu_asking_to_terminate_ends_the_run_gracefully() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 1.0, 0.1);
    m.set_value("u", "1").unwrap();
    m.set_value("stop_at", "0.55").unwrap();
    let (r, rec) = run(&mut m, None);
    let s = r.unwrap();
    assert!(
        s.stopped
            .as_deref()
            .unwrap()
            .contains("terminated the simulation"),
        "{s:?}"
    );
    assert!((s.end_time - 0.6).abs() < 1e-12);
    assert_eq!(rec.time.len(), 7);
    assert!((rec.time[6] - 0.6).abs() < 1e-12);
}

/// Switches the input on at t = 0.5, stops at 0.8, and checks the access rules on the way.
#[derive(Default)]
struct Mission {
    started: bool,
    calls: usize,
    finished_at: Option<f64>,
}

impl Supervisor for Mission {
    fn start(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        self.started = true;
        assert_eq!(sim.time(), 0.0);
        assert_eq!(sim.step_size(), 0.1);
        assert_eq!(sim.stop_time(), 2.0);
        let y = sim.resolve("y")?;
        assert_eq!(sim.name_of(y), "rover.y");
        assert!(matches!(
            sim.set_real(y, 1.0),
            Err(MasterError::NotSettable { .. })
        ));
        let e = sim.get_boolean(y).unwrap_err().to_string();
        assert!(e.contains("'rover.y' is Real, not Boolean"), "{e}");
        let label = sim.resolve("rover.label")?;
        assert_eq!(sim.get_string(label)?, "none");
        let e = sim.set_string(label, "x").unwrap_err().to_string();
        assert!(e.contains("only inputs and tunable parameters"), "{e}");
        let k = sim.resolve("k")?;
        sim.set_real(k, 4.0)?; // tunable parameter: allowed during the run
        assert!(sim.resolve("nope").is_err());
        Ok(Control::Continue)
    }
    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        self.calls += 1;
        let u = sim.resolve("u")?;
        let steps = sim.resolve("steps")?;
        let n = sim.get_integer(steps)?;
        assert_eq!(
            n as usize,
            self.calls - 1,
            "step called once per communication point"
        );
        if sim.time() >= 0.5 - 1e-9 {
            sim.set_real(u, 0.25)?;
        }
        if sim.time() >= 0.8 - 1e-9 {
            sim.log("enough");
            return Ok(Control::Stop {
                reason: "mission complete".into(),
            });
        }
        Ok(Control::Continue)
    }
    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        self.finished_at = Some(sim.time());
        Ok(())
    }
}

#[test]
fn supervisor_reads_writes_and_stops() {
    let f = fixture();
    let mut m = master(&f.fmu, &["rover"], 2.0, 0.1);
    let mut mission = Mission::default();
    let (r, rec) = run(&mut m, Some(&mut mission));
    let s = r.unwrap();
    assert_eq!(s.stopped.as_deref(), Some("mission complete"));
    assert!(mission.started);
    assert_eq!(mission.calls, 9); // t = 0, 0.1, ..., 0.8
    assert!((mission.finished_at.unwrap() - 0.8).abs() < 1e-12);
    // y = k·u·(t − 0.5) from 0.5 to 0.8 with k = 4, u = 0.25.
    let y = column(&rec, "y");
    assert!((y.last().unwrap() - 0.3).abs() < 1e-12, "{y:?}");
    assert_eq!(rec.time.len(), 9);
}

/// Raises the interrupt flag (as the SIGINT handler does) at t = 0.3.
struct Interrupter(std::sync::Arc<std::sync::atomic::AtomicBool>);
impl Supervisor for Interrupter {
    fn start(&mut self, _: &mut dyn SimAccess) -> Result<Control, MasterError> {
        Ok(Control::Continue)
    }
    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        if sim.time() >= 0.3 - 1e-9 {
            self.0.store(true, Ordering::Relaxed);
        }
        Ok(Control::Continue)
    }
    fn finish(&mut self, _: &mut dyn SimAccess) -> Result<(), MasterError> {
        Ok(())
    }
}

#[test]
fn interrupted_run_flushes_what_it_computed() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 100.0, 0.1);
    m.set_value("u", "1").unwrap();
    let out = f._dir.path().join("int.csv");
    let mut csv = CsvWriter::create(&out).unwrap();
    let mut rec = Recording::default();
    let mut sup = Interrupter(m.interrupt_flag());
    let s = m
        .run(
            Some(&mut sup),
            &mut Tee {
                a: &mut csv,
                b: &mut rec,
            },
            &mut |_| {},
        )
        .unwrap();
    assert_eq!(s.stopped.as_deref(), Some("interrupted"));
    // Readable before the writer is dropped: the master flushed it.
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), rec.time.len());
    assert_eq!(rows.len(), 5);
    assert!((rows[4][0] - 0.4).abs() < 1e-12);
    let _ = &f.path;
    csv.flush().unwrap();
}

/// Reads y and u twice at every point and counts the FMU's fmi2GetReal calls.
#[derive(Default)]
struct Reader {
    calls_at_finish: Option<i32>,
    points: i32,
}

impl Supervisor for Reader {
    fn start(&mut self, _: &mut dyn SimAccess) -> Result<Control, MasterError> {
        Ok(Control::Continue)
    }
    fn step(&mut self, sim: &mut dyn SimAccess) -> Result<Control, MasterError> {
        self.points += 1;
        let (y, u) = (sim.resolve("y")?, sim.resolve("u")?);
        let first = (sim.get_real(y)?, sim.get_real(u)?);
        assert_eq!(first, (sim.get_real(y)?, sim.get_real(u)?));
        Ok(Control::Continue)
    }
    fn finish(&mut self, sim: &mut dyn SimAccess) -> Result<(), MasterError> {
        let calls = sim.resolve("get_calls")?;
        self.calls_at_finish = Some(sim.get_integer(calls)?);
        Ok(())
    }
}

#[test]
fn values_are_read_once_per_point_and_batched() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 1.0, 0.1);
    m.set_value("u", "1").unwrap();
    let mut reader = Reader::default();
    let (r, rec) = run(&mut m, Some(&mut reader));
    r.unwrap();
    assert_eq!(reader.points, 10);
    // One batched call per recorded row (y is recorded, so the supervisor's reads of y hit
    // the cache) plus one per point for u (not recorded; its second read is cached).
    assert_eq!(rec.time.len(), 11);
    assert_eq!(reader.calls_at_finish, Some(11 + 10));
}

#[test]
fn mistyped_names_get_suggestions() {
    let f = fixture();
    let mut m = master(&f.fmu, &["a"], 1.0, 0.1);
    let e = m.set_value("max_stp", "1").unwrap_err().to_string();
    assert!(
        e.contains("unknown variable 'max_stp' (did you mean max_step"),
        "{e}"
    );
    let e = m.record(&["postive".into()]).unwrap_err().to_string();
    assert!(e.contains("did you mean positive"), "{e}");
}

#[test]
fn fixed_step_fmus_need_a_step_that_divides_the_interval() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let xml = INTEGRATOR_XML.replace(
        "canHandleVariableCommunicationStepSize=\"true\"",
        "canHandleVariableCommunicationStepSize=\"false\"",
    );
    let path = dir.path().join("fixed.fmu");
    write_zip(&path, &integrator_entries(&so, &xml));
    let fmu = Fmu::open(&path).unwrap();
    let new = |h| {
        Master::new(
            vec![("a".into(), fmu.clone())],
            experiment(1.0, h),
            MasterOptions::default(),
        )
    };
    let e = new(0.3).err().unwrap().to_string();
    assert!(
        e.contains("cannot handle a variable communication step"),
        "{e}"
    );
    assert!(new(0.1).is_ok());
    assert!(new(0.25).is_ok());
}
