//! `fmi2DoStep` rules and the status functions (requirements 10, 11): h ≤ 0 or NaN, a
//! communication point other than the current time, a step past a defined stop time — each
//! `fmi2Error` without harm; accumulated rounding in communication points accepted; each step
//! ends exactly at tc + h; the status functions answer what they can and `fmi2Discard` the rest.

use anyhow::{ensure, Context};
use trrex_fmi2::types::{Fmi2Status, Fmi2StatusKind};

use super::instance::{compare_runs, fresh_run, output_names, Instance, Scenario};
use super::{Fmu, Report};

/// The stepping checks.
pub fn checks(report: &mut Report, fmu: &Fmu) {
    report.check("dostep.bad_arguments", || bad_steps(fmu));
    report.check("dostep.stop_time", || stop_time(fmu));
    report.check("dostep.lands_on_tc_plus_h", || lands_exactly(fmu));
    report.check("status.functions", || status_functions(fmu));
    if let Some(recipe) = discard_recipe(&fmu.model.model_identifier) {
        report.check("status.after_discard", || after_discard(fmu, recipe));
    }
}

/// Start values known to make an FMU's step fail with fmi2Discard, per model identifier.
/// The cylinder: the stiff constraint-relaxation formulation started at 10^6 rad/s leaves the
/// integrator's range within a third of a millisecond (non-finite state).
fn discard_recipe(model_identifier: &str) -> Option<&'static [(&'static str, f64)]> {
    match model_identifier {
        "trrex_cylinder" => Some(&[("formulation", 1.0), ("omega0", 1e6)]),
        _ => None,
    }
}

/// After a Discard (state Step Failed): the last successful time and `terminated` answer,
/// outputs can be read, fmi2DoStep is refused, fmi2Terminate and fmi2Reset work, and a run
/// after the reset equals a fresh one.
fn after_discard(fmu: &Fmu, recipe: &[(&str, f64)]) -> anyhow::Result<String> {
    let h = 0.01;
    let inst = Instance::new(fmu, "discard")?;
    inst.initialize(None, recipe)?;
    let s = inst.step(0.0, h);
    ensure!(
        s == Fmi2Status::DISCARD,
        "the provoking step returned {}",
        s.name()
    );
    let a = &fmu.api;
    let (mut last, mut term, mut st) = (f64::NAN, -1, Fmi2Status(-1));
    // SAFETY: valid component and out-pointers.
    let (s_last, s_term, s_st) = unsafe {
        (
            (a.get_real_status)(inst.c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut last),
            (a.get_boolean_status)(inst.c, Fmi2StatusKind::TERMINATED, &mut term),
            (a.get_status)(inst.c, Fmi2StatusKind::DO_STEP_STATUS, &mut st),
        )
    };
    inst.ok(
        "fmi2GetRealStatus(fmi2LastSuccessfulTime) after Discard",
        s_last,
    )?;
    inst.ok("fmi2GetBooleanStatus(fmi2Terminated) after Discard", s_term)?;
    ensure!(
        (0.0..h).contains(&last),
        "fmi2LastSuccessfulTime {last} outside [0, {h})"
    );
    ensure!(term == 0 || term == 1, "fmi2Terminated gave {term}");
    ensure!(
        s_st == Fmi2Status::OK || s_st == Fmi2Status::DISCARD,
        "fmi2GetStatus(fmi2DoStepStatus) returned {}",
        s_st.name()
    );
    inst.output_bits()
        .context("reading outputs in Step Failed")?;
    let (bad, refused) = super::sequence::forbidden_in_step_failed(fmu, inst.c, last);
    ensure!(
        bad.is_empty(),
        "in Step Failed, not refused: {}",
        bad.join(", ")
    );
    inst.ok("fmi2Terminate in Step Failed", inst.terminate())?;
    inst.ok("fmi2Reset", inst.reset())?;
    inst.initialize(None, &[])?;
    let sc = Scenario::DEFAULT;
    compare_runs(
        &fresh_run(fmu, sc, 10)?,
        &sc.run(&inst, 0, 10)?,
        &output_names(&fmu.model),
    )
    .context("run after the reset")?;
    Ok(format!(
        "Discard at t = {last:e} s; terminated = {term}; DoStepStatus {}; {refused} \
         functions refused in Step Failed",
        s_st.name()
    ))
}

/// Bad step arguments are refused, and the run afterwards equals an undisturbed one.
fn bad_steps(fmu: &Fmu) -> anyhow::Result<String> {
    let sc = Scenario::DEFAULT;
    let n = 20;
    let reference = fresh_run(fmu, sc, n)?;
    let inst = Instance::new(fmu, "bad-steps")?;
    inst.initialize(None, &[])?;
    let mut got = sc.run(&inst, 0, n / 2)?;
    let t = (n / 2) as f64 * sc.h;
    let cases = [
        ("h = 0", t, 0.0),
        ("h < 0", t, -sc.h),
        ("h = NaN", t, f64::NAN),
        ("h = inf", t, f64::INFINITY),
        ("tc ahead", t + sc.h, sc.h),
        ("tc behind", t - sc.h, sc.h),
        ("tc = NaN", f64::NAN, sc.h),
    ];
    let mut bad = Vec::new();
    for (what, tc, h) in cases {
        let s = inst.step(tc, h);
        if s != Fmi2Status::ERROR {
            bad.push(format!("{what}: {}", s.name()));
        }
    }
    ensure!(
        bad.is_empty(),
        "not refused with fmi2Error: {}",
        bad.join(", ")
    );
    got.extend(sc.run(&inst, n / 2, n - n / 2)?);
    compare_runs(&reference, &got, &output_names(&fmu.model))?;
    Ok(format!("{} bad steps refused without harm", cases.len()))
}

/// A stop time of 0.3 s reached in steps of 0.1 s (the last point 0.30000000000000004 by
/// accumulation, as FMPy computes it) is accepted; a step beyond it is refused.
fn stop_time(fmu: &Fmu) -> anyhow::Result<String> {
    let inst = Instance::new(fmu, "stop-time")?;
    inst.initialize(Some(0.3), &[])?;
    let (mut t, h) = (0.0, 0.1);
    for _ in 0..3 {
        inst.ok(
            &format!("fmi2DoStep({t}, {h}) up to the stop time"),
            inst.step(t, h),
        )?;
        t += h;
    }
    let s = inst.step(t, h);
    ensure!(
        s == Fmi2Status::ERROR,
        "a step to {} past stop 0.3 returned {}",
        t + h,
        s.name()
    );
    let s = inst.step(t, 1e-3);
    ensure!(
        s == Fmi2Status::ERROR,
        "a step of 1 ms past the stop time returned {}",
        s.name()
    );
    Ok(format!("last point {t:?} accepted, beyond refused"))
}

/// After each step, fmi2LastSuccessfulTime is exactly tc + h (variable steps when allowed).
fn lands_exactly(fmu: &Fmu) -> anyhow::Result<String> {
    let inst = Instance::new(fmu, "exact")?;
    inst.initialize(None, &[])?;
    let steps: &[f64] = if fmu.model.variable_step {
        &[0.1, 1e-3, 0.037, 0.25, 1e-6, 0.1]
    } else {
        &[0.01; 6]
    };
    let mut t = 0.0;
    for &h in steps {
        inst.ok(&format!("fmi2DoStep({t}, {h})"), inst.step(t, h))?;
        let mut last = f64::NAN;
        // SAFETY: valid component and pointer.
        let s = unsafe {
            (fmu.api.get_real_status)(inst.c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut last)
        };
        inst.ok("fmi2GetRealStatus(fmi2LastSuccessfulTime)", s)?;
        ensure!(
            last.to_bits() == (t + h).to_bits(),
            "after a step {t} + {h}: {last:?}"
        );
        t += h;
    }
    Ok(format!("{} steps, ended at {t:?}", steps.len()))
}

/// Status queries after a successful step: the last successful time and `terminated` answer;
/// kinds that have no meaning for a synchronous slave give fmi2Discard; wrong kinds are refused.
fn status_functions(fmu: &Fmu) -> anyhow::Result<String> {
    let inst = Instance::new(fmu, "status")?;
    inst.initialize(None, &[])?;
    inst.ok("fmi2DoStep", inst.step(0.0, 0.01))?;
    let a = &fmu.api;
    let c = inst.c;
    let mut b = -1;
    let mut st = Fmi2Status(-1);
    let mut i = 0;
    let mut s_ptr = std::ptr::null();
    let mut r = 0.0;
    // SAFETY: valid component and out-pointers.
    let (term, dostep, pending, integer, wrong_real) = unsafe {
        (
            (a.get_boolean_status)(c, Fmi2StatusKind::TERMINATED, &mut b),
            (a.get_status)(c, Fmi2StatusKind::DO_STEP_STATUS, &mut st),
            (a.get_string_status)(c, Fmi2StatusKind::PENDING_STATUS, &mut s_ptr),
            (a.get_integer_status)(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut i),
            (a.get_real_status)(c, Fmi2StatusKind::TERMINATED, &mut r),
        )
    };
    inst.ok("fmi2GetBooleanStatus(fmi2Terminated)", term)?;
    ensure!(b == 0, "fmi2Terminated is {b} after a good step");
    let mut bad = Vec::new();
    for (what, s, also_error) in [
        (
            "fmi2GetStatus(fmi2DoStepStatus) without a pending step",
            dostep,
            false,
        ),
        (
            "fmi2GetStringStatus(fmi2PendingStatus) without a pending step",
            pending,
            false,
        ),
        (
            "fmi2GetIntegerStatus (no integer status exists)",
            integer,
            true,
        ),
        (
            "fmi2GetRealStatus(fmi2Terminated), a wrong kind",
            wrong_real,
            true,
        ),
    ] {
        let refused = s == Fmi2Status::DISCARD || (also_error && s == Fmi2Status::ERROR);
        if !refused {
            bad.push(format!("{what} -> {}", s.name()));
        }
    }
    ensure!(bad.is_empty(), "{}", bad.join("; "));
    Ok(format!(
        "terminated = {b}; DoStepStatus {}, PendingStatus {}, Integer {}",
        dostep.name(),
        pending.name(),
        integer.name()
    ))
}
