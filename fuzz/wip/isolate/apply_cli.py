p='runtime/src/cli.rs';s=open(p).read()
old='''    /// Print all FMU log messages and a trace of the FMI calls (and instantiate with
    /// loggingOn, every log category on).
    #[arg(long, visible_alias = "fmi-logging")]
    pub verbose: bool,
}'''
new='''    /// Print all FMU log messages and a trace of the FMI calls (and instantiate with
    /// loggingOn, every log category on).
    #[arg(long, visible_alias = "fmi-logging")]
    pub verbose: bool,
    /// Run the simulation in a child process: an FMU that crashes (or, with --timeout, hangs
    /// inside a call) ends the run with a one-line error, the CSV kept up to the last
    /// completed step (docs/RELIABILITY.md).
    #[arg(long)]
    pub isolate: bool,
    /// Wall-time limit of the run, s, checked at every communication point; with --isolate an
    /// FMU stuck inside a call is killed shortly after it.
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// This process is the child of an `--isolate` run (set by trrex itself).
    #[arg(long = "isolated-child", hide = true)]
    pub isolated_child: bool,
}

impl RunArgs {
    /// `--timeout` as a duration (positive and finite, or an error).
    pub fn timeout(&self) -> Result<Option<Duration>, MasterError> {
        match self.timeout {
            None => Ok(None),
            Some(s) if s > 0.0 && s.is_finite() => Ok(Some(Duration::from_secs_f64(s))),
            Some(s) => Err(MasterError::Config(format!(
                "--timeout {s} must be a positive number of seconds"
            ))),
        }
    }
}'''
assert old in s; s=s.replace(old,new)
old='''fn simulate(fmu_path: &Path, script: Option<&Path>, run: &RunArgs) -> Result<i32, MasterError> {
    let fmu = Fmu::open(fmu_path)?;'''
new='''fn simulate(fmu_path: &Path, script: Option<&Path>, run: &RunArgs) -> Result<i32, MasterError> {
    let started = Instant::now();
    let timeout = run.timeout()?;
    if run.isolate && !run.isolated_child {
        // This process loads no FMU binary: the model description only, for the CSV's name.
        let csv = run.out.clone().or_else(|| {
            let md = ModelDescription::parse(&read_model_description(fmu_path).ok()?).ok()?;
            Some(PathBuf::from(format!("{}_out.csv", md.model_name)))
        });
        return crate::isolate::supervise(csv.as_deref(), timeout);
    }
    let fmu = Fmu::open(fmu_path)?;'''
assert old in s; s=s.replace(old,new)
old='''    let sup = match feeder.as_mut() {
        Some(f) => Some(f as &mut dyn Supervisor),
        None => mission.as_mut().map(|m| m as &mut dyn Supervisor),
    };
    let mut progress = Progress::new(&exp);
    let result = if plot.is_some() {
        let mut tee = Tee {
            a: &mut csv,
            b: &mut rec,
        };
        master.run(sup, &mut tee, &mut |t| progress.update(t))
    } else {
        master.run(sup, &mut csv as &mut dyn ResultSink, &mut |t| {
            progress.update(t)
        })
    };
    progress.finish();'''
new='''    let sup = match feeder.as_mut() {
        Some(f) => Some(f as &mut dyn Supervisor),
        None => mission.as_mut().map(|m| m as &mut dyn Supervisor),
    };
    let mut deadline = None;
    let mut fired = None;
    let sup = match timeout {
        Some(limit) => {
            let d = deadline.insert(Deadline::new(sup, started, limit));
            fired = Some(d.fired());
            Some(d as &mut dyn Supervisor)
        }
        None => sup,
    };
    let mut progress = Progress::new(&exp);
    let mut tee;
    let sink: &mut dyn ResultSink = if plot.is_some() {
        tee = Tee {
            a: &mut csv,
            b: &mut rec,
        };
        &mut tee
    } else {
        &mut csv
    };
    // The isolated child makes every row durable at once: a crash loses no completed step.
    let mut durable;
    let sink: &mut dyn ResultSink = if run.isolated_child {
        durable = FlushEveryRow(sink);
        &mut durable
    } else {
        sink
    };
    let result = master.run(sup, sink, &mut |t| progress.update(t));
    progress.finish();
    let timed_out = fired.and_then(|f| f.get());'''
assert old in s; s=s.replace(old,new)
old='''    let summary = result.map_err(|e| with_results_note(e, &out))?;
    report(&summary, &out, plotted?.as_deref());'''
new='''    let summary = result.map_err(|e| with_results_note(e, &out))?;
    if let (Some(t), Some(limit)) = (timed_out, timeout) {
        return Err(with_results_note(timeout_error(limit, t), &out));
    }
    report(&summary, &out, plotted?.as_deref());'''
assert old in s; s=s.replace(old,new)
old='''use crate::inputs::{InputFeeder, InputTable};'''
new='''use crate::inputs::{InputFeeder, InputTable};
use crate::isolate::{timeout_error, Deadline, FlushEveryRow};'''
assert old in s; s=s.replace(old,new)
open(p,'w').write(s)

p='runtime/src/lib.rs';s=open(p).read()
s=s.replace('pub mod inputs;\n','pub mod inputs;\npub mod isolate;\n'); open(p,'w').write(s)

p='runtime/src/master/stepping.rs';s=open(p).read()
old='''        for (v, value) in &pending {
            if self.var(*v).causality == Causality::Input {
                self.write(*v, value)?;
            }
        }
        for slot in &mut self.slots {
            slot.instance.exit_initialization_mode()?;
        }'''
new='''        for (v, value) in &pending {
            if self.var(*v).causality == Causality::Input {
                self.write(*v, value)?;
            }
        }
        // Connected inputs from their sources' initial outputs, so initialization sees them.
        self.clear_caches();
        self.propagate()?;
        for slot in &mut self.slots {
            slot.instance.exit_initialization_mode()?;
        }'''
assert old in s; s=s.replace(old,new)
s=s.replace('''    /// Start values before `fmi2EnterInitializationMode`, inputs again inside it (FMPy's
    /// order), then `fmi2ExitInitializationMode` and the first propagation of connections.''','''    /// Start values before `fmi2EnterInitializationMode`, inputs again inside it (FMPy's
    /// order) and the connected inputs from their sources' outputs, then
    /// `fmi2ExitInitializationMode`.''')
open(p,'w').write(s)

p='runtime/tests/support/integrator.c';s=open(p).read()
old=''' * Compile with -DOMIT_DIRECTIONAL_DERIVATIVE to leave one of the 34 symbols out.
 */'''
new=''' * Compile with -DOMIT_DIRECTIONAL_DERIVATIVE to leave one of the 34 symbols out, with
 * -DCRASH_AT_STEP=n to make fmi2DoStep write through a NULL pointer (a segfault) at its step n
 * (0-based), with -DHANG_AT_STEP=n to make it never return from step n.
 */'''
assert old in s; s=s.replace(old,new)
s=s.replace('#include <stdio.h>\n','#include <stdio.h>\n#include <stdint.h>\n#include <unistd.h>\n',1)
old='''    if (h > i->m.max_step) { say(i, fmi2Warning, "step too large", h); return fmi2Discard; }
    i->m.y += i->m.k * i->m.u * h;'''
new='''    if (h > i->m.max_step) { say(i, fmi2Warning, "step too large", h); return fmi2Discard; }
#ifdef CRASH_AT_STEP
    if (i->m.steps == CRASH_AT_STEP) { volatile uintptr_t zero = 0; *(volatile int *)zero = 1; }
#endif
#ifdef HANG_AT_STEP
    if (i->m.steps == HANG_AT_STEP) for (;;) pause();
#endif
    i->m.y += i->m.k * i->m.u * h;'''
assert old in s; s=s.replace(old,new)
open(p,'w').write(s)
