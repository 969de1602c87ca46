//! Calling sequences (requirement 8): every function called in a state where the FMI 2.0
//! co-simulation state table (§4.2.4) forbids it must return `fmi2Error` and leave the instance
//! as it was — the run then continues and must match an undisturbed run bit for bit. A NULL
//! component gets `fmi2Error` from every function; `fmi2FreeInstance(NULL)` does nothing.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use anyhow::ensure;
use trrex_fmi2::types::{fmi2Component, fmi2FMUstate, Fmi2Status, Fmi2StatusKind};

use super::instance::{compare_runs, fresh_run, output_names, Instance, Scenario};
use super::model::VarType;
use super::{Fmu, Report};

/// The co-simulation states a synchronous slave can be driven into.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    /// After a step returned fmi2Discard.
    StepFailed,
    Terminated,
}
use State::*;

/// One function with dummy but valid arguments, and the states the standard allows it in.
struct Call {
    name: &'static str,
    allowed: &'static [State],
    call: Box<dyn Fn(fmi2Component, f64) -> Fmi2Status>,
}

const ALL: &[State] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
];
const GETTERS: &[State] = &[InitializationMode, StepComplete, StepFailed, Terminated];
const SETTERS: &[State] = &[Instantiated, InitializationMode, StepComplete];
const STATUS: &[State] = &[StepComplete, StepFailed, Terminated];

/// Value reference used with functions of type `ty`: an input if any, else any variable.
fn sample_vr(fmu: &Fmu, ty: VarType) -> u32 {
    let vars = || fmu.model.variables.iter().filter(move |v| v.ty == ty);
    vars()
        .find(|v| v.causality == "input")
        .or_else(|| vars().next())
        .map_or(0, |v| v.vr)
}

/// Every function that takes a component, but `fmi2FreeInstance`.
fn calls(fmu: &Fmu) -> Vec<Call> {
    let a = &fmu.api;
    let h = Scenario::DEFAULT.h;
    let (vr_r, vr_i, vr_b, vr_s) = (
        sample_vr(fmu, VarType::Real),
        sample_vr(fmu, VarType::Integer),
        sample_vr(fmu, VarType::Boolean),
        sample_vr(fmu, VarType::String),
    );
    macro_rules! call {
        ($name:literal, $allowed:expr, |$c:ident, $t:ident| $body:expr) => {
            Call {
                name: $name,
                allowed: $allowed,
                call: Box::new(move |$c, $t| {
                    let _ = $t;
                    // SAFETY: every argument is a valid pointer or value for the function.
                    unsafe { $body }
                }),
            }
        };
    }
    let (gr, gi, gb, gs) = (a.get_real, a.get_integer, a.get_boolean, a.get_string);
    let (sr, si, sb, ss) = (a.set_real, a.set_integer, a.set_boolean, a.set_string);
    let (setup, enter, exit, term) = (
        a.setup_experiment,
        a.enter_initialization_mode,
        a.exit_initialization_mode,
        a.terminate,
    );
    let (step, cancel, dbg) = (a.do_step, a.cancel_step, a.set_debug_logging);
    let (st, rst, ist, bst, sst) = (
        a.get_status,
        a.get_real_status,
        a.get_integer_status,
        a.get_boolean_status,
        a.get_string_status,
    );
    let (dd, sid, god) = (
        a.get_directional_derivative,
        a.set_real_input_derivatives,
        a.get_real_output_derivatives,
    );
    let empty = CString::new("").expect("no NUL");
    vec![
        call!("fmi2SetDebugLogging", ALL, |c, t| dbg(c, 0, 0, null())),
        call!("fmi2SetupExperiment", &[Instantiated], |c, t| setup(
            c, 0, 0.0, 0.0, 0, 0.0
        )),
        call!(
            "fmi2EnterInitializationMode",
            &[Instantiated],
            |c, t| enter(c)
        ),
        call!(
            "fmi2ExitInitializationMode",
            &[InitializationMode],
            |c, t| exit(c)
        ),
        call!("fmi2Terminate", &[StepComplete, StepFailed], |c, t| term(c)),
        call!("fmi2DoStep", &[StepComplete], |c, t| step(c, t, h, 1)),
        call!("fmi2CancelStep", &[], |c, t| cancel(c)),
        call!("fmi2GetReal", GETTERS, |c, t| gr(
            c,
            [vr_r].as_ptr(),
            1,
            [0.0].as_mut_ptr()
        )),
        call!("fmi2GetInteger", GETTERS, |c, t| gi(
            c,
            [vr_i].as_ptr(),
            1,
            [0].as_mut_ptr()
        )),
        call!("fmi2GetBoolean", GETTERS, |c, t| gb(
            c,
            [vr_b].as_ptr(),
            1,
            [0].as_mut_ptr()
        )),
        call!("fmi2GetString", GETTERS, |c, t| gs(
            c,
            [vr_s].as_ptr(),
            1,
            [null()].as_mut_ptr()
        )),
        call!("fmi2SetReal", SETTERS, |c, t| sr(
            c,
            [vr_r].as_ptr(),
            1,
            [0.0].as_ptr()
        )),
        call!("fmi2SetInteger", SETTERS, |c, t| si(
            c,
            [vr_i].as_ptr(),
            1,
            [0].as_ptr()
        )),
        call!("fmi2SetBoolean", SETTERS, |c, t| sb(
            c,
            [vr_b].as_ptr(),
            1,
            [0].as_ptr()
        )),
        call!("fmi2SetString", SETTERS, |c, t| ss(
            c,
            [vr_s].as_ptr(),
            1,
            [empty.as_ptr()].as_ptr()
        )),
        call!("fmi2GetStatus", STATUS, |c, t| {
            let mut v = Fmi2Status::OK;
            st(c, Fmi2StatusKind::DO_STEP_STATUS, &mut v)
        }),
        call!("fmi2GetRealStatus", STATUS, |c, t| {
            rst(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut 0.0)
        }),
        call!("fmi2GetIntegerStatus", STATUS, |c, t| {
            ist(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut 0)
        }),
        call!("fmi2GetBooleanStatus", STATUS, |c, t| bst(
            c,
            Fmi2StatusKind::TERMINATED,
            &mut 0
        )),
        call!("fmi2GetStringStatus", STATUS, |c, t| {
            sst(c, Fmi2StatusKind::PENDING_STATUS, &mut null())
        }),
        call!("fmi2GetDirectionalDerivative", GETTERS, |c, t| {
            dd(
                c,
                [vr_r].as_ptr(),
                1,
                [vr_r].as_ptr(),
                1,
                [1.0].as_ptr(),
                [0.0].as_mut_ptr(),
            )
        }),
        call!("fmi2SetRealInputDerivatives", SETTERS, |c, t| {
            sid(c, [vr_r].as_ptr(), 1, [1].as_ptr(), [0.0].as_ptr())
        }),
        call!("fmi2GetRealOutputDerivatives", STATUS, |c, t| {
            god(c, [vr_r].as_ptr(), 1, [1].as_ptr(), [0.0].as_mut_ptr())
        }),
    ]
}

/// Calls every function not allowed in `state`; returns the ones that did not answer Error.
fn forbidden_calls(calls: &[Call], c: fmi2Component, state: State, t: f64) -> Vec<String> {
    calls
        .iter()
        .filter(|k| !k.allowed.contains(&state))
        .filter_map(|k| {
            let s = (k.call)(c, t);
            (s != Fmi2Status::ERROR).then(|| format!("{} -> {}", k.name, s.name()))
        })
        .collect()
}

/// For an instance in Step Failed (after a Discard at `t`): the functions that did not answer
/// fmi2Error although the state table forbids them there, and how many were tried.
pub fn forbidden_in_step_failed(fmu: &Fmu, c: fmi2Component, t: f64) -> (Vec<String>, usize) {
    let table = calls(fmu);
    let count = table
        .iter()
        .filter(|k| !k.allowed.contains(&StepFailed))
        .count();
    (forbidden_calls(&table, c, StepFailed, t), count)
}

/// The calling-sequence checks.
pub fn checks(report: &mut Report, fmu: &Fmu) {
    let sc = Scenario::DEFAULT;
    let n = 40;
    let reference = fresh_run(fmu, sc, n);
    let table = calls(fmu);
    let names = output_names(&fmu.model);
    let mut seen: Vec<(State, Vec<String>)> = Vec::new();
    let mut run = || -> anyhow::Result<()> {
        let reference = reference.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let inst = Instance::new(fmu, "sequence")?;
        let c = inst.c;
        seen.push((Instantiated, forbidden_calls(&table, c, Instantiated, 0.0)));
        inst.ok("fmi2SetupExperiment", inst.setup(0.0, None))?;
        inst.ok("fmi2EnterInitializationMode", inst.enter_init())?;
        seen.push((
            InitializationMode,
            forbidden_calls(&table, c, InitializationMode, 0.0),
        ));
        inst.ok("fmi2ExitInitializationMode", inst.exit_init())?;
        let mut got = sc.run(&inst, 0, n / 2)?;
        let t_mid = (n / 2) as f64 * sc.h;
        seen.push((
            StepComplete,
            forbidden_calls(&table, c, StepComplete, t_mid),
        ));
        got.extend(sc.run(&inst, n / 2, n - n / 2)?);
        compare_runs(reference, &got, &names)?;
        inst.ok("fmi2Terminate", inst.terminate())?;
        let t_end = n as f64 * sc.h;
        seen.push((Terminated, forbidden_calls(&table, c, Terminated, t_end)));
        inst.ok("fmi2Reset after the forbidden calls", inst.reset())?;
        inst.initialize(None, &[])?;
        compare_runs(reference, &sc.run(&inst, 0, n)?, &names)
    };
    let flow = run();
    for (state, bad) in &seen {
        report.check(&format!("sequence.forbidden_in.{state:?}"), || {
            ensure!(
                bad.is_empty(),
                "did not return fmi2Error: {}",
                bad.join(", ")
            );
            let count = table.iter().filter(|k| !k.allowed.contains(state)).count();
            Ok(format!("{count} functions refused"))
        });
    }
    report.check("sequence.no_harm", || {
        flow.map(|_| "run after forbidden calls and after reset equals an undisturbed run".into())
    });
    report.check("sequence.null_component", || {
        let bad: Vec<_> = table
            .iter()
            .filter_map(|k| {
                let s = (k.call)(null_mut(), 0.0);
                (s != Fmi2Status::ERROR).then(|| format!("{} -> {}", k.name, s.name()))
            })
            .chain(null_state_calls(fmu))
            .collect();
        ensure!(bad.is_empty(), "with a NULL component: {}", bad.join(", "));
        // SAFETY: the standard makes fmi2FreeInstance(NULL) a no-op.
        unsafe { (fmu.api.free_instance)(null_mut()) };
        Ok("every function returned fmi2Error; fmi2FreeInstance(NULL) did nothing".into())
    });
}

/// The FMU-state and reset functions with a NULL component.
fn null_state_calls(fmu: &Fmu) -> Vec<String> {
    let a = &fmu.api;
    let mut state: fmi2FMUstate = null_mut();
    let mut size = 0usize;
    let buf = [0 as std::ffi::c_char; 8];
    // SAFETY: NULL component, otherwise valid arguments.
    let results = unsafe {
        [
            ("fmi2Reset", (a.reset)(null_mut())),
            ("fmi2GetFMUstate", (a.get_fmu_state)(null_mut(), &mut state)),
            ("fmi2SetFMUstate", (a.set_fmu_state)(null_mut(), null_mut())),
            (
                "fmi2FreeFMUstate",
                (a.free_fmu_state)(null_mut(), &mut state),
            ),
            (
                "fmi2SerializedFMUstateSize",
                (a.serialized_fmu_state_size)(null_mut(), null_mut(), &mut size),
            ),
            (
                "fmi2DeSerializeFMUstate",
                (a.de_serialize_fmu_state)(null_mut(), buf.as_ptr(), buf.len(), &mut state),
            ),
        ]
    };
    results
        .iter()
        .filter(|(_, s)| *s != Fmi2Status::ERROR)
        .map(|(n, s)| format!("{n} -> {}", s.name()))
        .collect()
}
