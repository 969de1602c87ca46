//! Getters and setters (requirements 9, 12, 13): every variable read in every state that
//! allows it; every variable set in Instantiated, Initialization Mode and Step Complete with the
//! status the standard's rules demand, a refused set leaving the value untouched; unknown value
//! references, NaN and out-of-range values refused; strings stable.

use std::ffi::CStr;

use anyhow::ensure;
use trrex_fmi2::types::Fmi2Status;

use super::instance::{Instance, Scenario};
use super::model::{VarType, Variable};
use super::{Fmu, Report};

/// States in which variables can be set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
}

/// Whether FMI 2.0 (§2.2.7, state tables §4.2.4) lets `v` be set in `phase`.
fn settable(v: &Variable, phase: Phase) -> bool {
    if v.variability == "constant" {
        return false;
    }
    let input = v.causality == "input";
    match phase {
        Phase::Instantiated => input || v.initial == "exact" || v.initial == "approx",
        Phase::InitializationMode => input || v.initial == "exact",
        Phase::StepComplete => input || (v.causality == "parameter" && v.variability == "tunable"),
    }
}

/// A value different from `x` of the same type (to see whether a refused set changed it).
fn other_value(v: &Variable, x: f64) -> f64 {
    match v.ty {
        VarType::Boolean => 1.0 - x.clamp(0.0, 1.0),
        VarType::Integer => x + 1.0,
        _ => {
            let y = x + 1.0 + x.abs() * 0.5;
            match v.max {
                Some(m) if y > m => v.min.map_or(x - 1.0, |lo| 0.5 * (lo + x)),
                _ => y,
            }
        }
    }
}

/// Sets every variable in `phase`; returns the mismatches with the rules.
fn set_all(inst: &Instance, phase: Phase, readable: bool) -> Vec<String> {
    let mut bad = Vec::new();
    for v in inst
        .model
        .variables
        .iter()
        .filter(|v| v.ty != VarType::String)
    {
        let before = readable.then(|| inst.get_vr(v.ty, v.vr).1);
        let allowed = settable(v, phase);
        // An allowed set writes the current (or start) value back, changing nothing; a
        // forbidden one tries a different value and must leave the old one.
        let current = before.or(v.start_f64()).unwrap_or(0.0);
        let value = if allowed {
            current
        } else {
            other_value(v, current)
        };
        let s = inst.set_vr(v.ty, v.vr, value);
        let want = if allowed {
            Fmi2Status::OK
        } else {
            Fmi2Status::ERROR
        };
        if s != want {
            bad.push(format!(
                "{} ({}, {}, initial {:?}) -> {}, want {}",
                v.name,
                v.causality,
                v.variability,
                v.initial,
                s.name(),
                want.name()
            ));
        }
        if let (Some(b), false) = (before, allowed) {
            let after = inst.get_vr(v.ty, v.vr).1;
            if after.to_bits() != b.to_bits() {
                bad.push(format!(
                    "{}: a forbidden set changed it {b} -> {after}",
                    v.name
                ));
            }
        }
    }
    bad
}

/// Reads every variable; returns the failures.
fn get_all(inst: &Instance) -> Vec<String> {
    inst.model
        .variables
        .iter()
        .filter_map(|v| {
            let (s, _) = inst.get_vr(v.ty, v.vr);
            (s != Fmi2Status::OK).then(|| format!("{} -> {}", v.name, s.name()))
        })
        .collect()
}

fn verdict(bad: Vec<String>, what: &str) -> anyhow::Result<String> {
    ensure!(bad.is_empty(), "{}", bad.join("; "));
    Ok(what.to_string())
}

/// Getter and setter checks.
pub fn checks(report: &mut Report, fmu: &Fmu) {
    let n = fmu.model.variables.len();
    let inst = match Instance::new(fmu, "variables") {
        Ok(i) => i,
        Err(e) => return report.fail("variables", &format!("{e:#}")),
    };
    report.check("set.per_state.Instantiated", || {
        verdict(
            set_all(&inst, Phase::Instantiated, false),
            &format!("{n} variables"),
        )
    });
    let init = inst.setup(0.0, None) == Fmi2Status::OK && inst.enter_init() == Fmi2Status::OK;
    report.check("get.InitializationMode", || {
        ensure!(
            init,
            "could not enter Initialization Mode: {}",
            inst.log_text()
        );
        verdict(get_all(&inst), &format!("{n} variables"))
    });
    report.check("set.per_state.InitializationMode", || {
        verdict(
            set_all(&inst, Phase::InitializationMode, true),
            &format!("{n} variables"),
        )
    });
    let stepping =
        init && inst.exit_init() == Fmi2Status::OK && inst.step(0.0, 0.01) == Fmi2Status::OK;
    report.check("get.StepComplete", || {
        ensure!(stepping, "could not step: {}", inst.log_text());
        verdict(get_all(&inst), &format!("{n} variables"))
    });
    report.check("set.per_state.StepComplete", || {
        verdict(
            set_all(&inst, Phase::StepComplete, true),
            &format!("{n} variables"),
        )
    });
    report.check("vr.unknown", || unknown_references(&inst));
    report.check("set.nan_and_out_of_range", || bad_values(fmu));
    report.check("strings", || strings(&inst));
    report.check("strings.set_copies", || set_string_copies(fmu));
    report.check("get.Terminated", || {
        inst.ok("fmi2Terminate", inst.terminate())?;
        verdict(get_all(&inst), &format!("{n} variables"))
    });
}

/// Unknown value references, alone and mixed with a valid one, for every type.
fn unknown_references(inst: &Instance) -> anyhow::Result<String> {
    let mut bad = Vec::new();
    for ty in [
        VarType::Real,
        VarType::Integer,
        VarType::Boolean,
        VarType::String,
    ] {
        let unused = inst.model.unused_vr(ty);
        let (g, _) = inst.get_vr(ty, unused);
        let s = inst.set_vr(ty, unused, 0.0);
        for (what, st) in [("get", g), ("set", s)] {
            if st != Fmi2Status::ERROR {
                bad.push(format!("{what} {ty:?} vr {unused} -> {}", st.name()));
            }
        }
        if let Some(v) = inst
            .model
            .variables
            .iter()
            .find(|v| v.ty == ty && ty == VarType::Real)
        {
            let mut out = [0.0; 2];
            // SAFETY: two-element arrays.
            let s = unsafe {
                (inst.api.get_real)(inst.c, [v.vr, unused].as_ptr(), 2, out.as_mut_ptr())
            };
            if s != Fmi2Status::ERROR {
                bad.push(format!("get [valid, unknown] -> {}", s.name()));
            }
        }
    }
    ensure!(bad.is_empty(), "{}", bad.join("; "));
    Ok("refused for Real, Integer, Boolean, String".into())
}

/// NaN, infinities and values outside [min, max] for every settable Real, in every state that
/// lets it be set: refused (Error or Discard) and the value unchanged.
fn bad_values(fmu: &Fmu) -> anyhow::Result<String> {
    let inst = Instance::new(fmu, "bad-values")?;
    inst.ok("fmi2SetupExperiment", inst.setup(0.0, None))?;
    inst.ok("fmi2EnterInitializationMode", inst.enter_init())?;
    let mut bad = Vec::new();
    let mut tried = 0;
    for round in [Phase::InitializationMode, Phase::StepComplete] {
        if round == Phase::StepComplete {
            inst.ok("fmi2ExitInitializationMode", inst.exit_init())?;
            Scenario::DEFAULT.run(&inst, 0, 1)?;
        }
        for v in fmu.model.variables.iter().filter(|v| v.ty == VarType::Real) {
            if !settable(v, round) {
                continue;
            }
            let mut values = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            values.extend(v.max.map(|m| m + 1.0 + m.abs()));
            values.extend(v.min.map(|m| m - 1.0 - m.abs()));
            for x in values {
                let before = inst.get_vr(v.ty, v.vr).1;
                let s = inst.set_vr(v.ty, v.vr, x);
                let after = inst.get_vr(v.ty, v.vr).1;
                tried += 1;
                if s != Fmi2Status::ERROR && s != Fmi2Status::DISCARD {
                    bad.push(format!("{round:?}: {} = {x} -> {}", v.name, s.name()));
                } else if after.to_bits() != before.to_bits() {
                    bad.push(format!(
                        "{round:?}: refused {} = {x} still changed it",
                        v.name
                    ));
                }
            }
        }
    }
    ensure!(bad.is_empty(), "{}", bad.join("; "));
    Ok(format!("{tried} bad values refused"))
}

/// Requirement 13: the version strings are static; strings from fmi2GetString stay valid
/// until the next call; fmi2SetString copies.
fn strings(inst: &Instance) -> anyhow::Result<String> {
    let strings: Vec<_> = inst
        .model
        .variables
        .iter()
        .filter(|v| v.ty == VarType::String)
        .collect();
    // SAFETY: the version functions return static strings.
    let (v1, v2) = unsafe { ((inst.api.get_version)(), (inst.api.get_version)()) };
    let text = unsafe { CStr::from_ptr(v1) }.to_owned();
    ensure!(
        unsafe { CStr::from_ptr(v2) } == text.as_c_str(),
        "fmi2GetVersion changed"
    );
    if strings.is_empty() {
        return Ok("no String variables; version strings stable".into());
    }
    let mut bad = Vec::new();
    for v in strings {
        let mut p = [std::ptr::null()];
        // SAFETY: one-element arrays; the returned string is read before the next call.
        let s = unsafe { (inst.api.get_string)(inst.c, [v.vr].as_ptr(), 1, p.as_mut_ptr()) };
        if s != Fmi2Status::OK || p[0].is_null() {
            bad.push(format!("{}: {} {:?}", v.name, s.name(), p[0]));
            continue;
        }
        let first = unsafe { CStr::from_ptr(p[0]) }.to_owned();
        let _ = unsafe { (inst.api.get_version)() }; // not a call on the instance
        let again = unsafe { CStr::from_ptr(p[0]) };
        if again != first.as_c_str() {
            bad.push(format!("{}: string changed before the next call", v.name));
        }
    }
    ensure!(bad.is_empty(), "{}", bad.join("; "));
    Ok("String variables stable".into())
}

/// fmi2SetString copies: overwriting the caller's buffer after the call changes nothing.
fn set_string_copies(fmu: &Fmu) -> anyhow::Result<String> {
    let Some(v) = fmu
        .model
        .variables
        .iter()
        .find(|v| v.ty == VarType::String && settable(v, Phase::Instantiated))
    else {
        return Ok("no settable String variable".into());
    };
    let inst = Instance::new(fmu, "set-string")?;
    let value = v.start.clone().unwrap_or_default();
    let mut buf = value.clone().into_bytes();
    buf.push(0);
    // SAFETY: a NUL-terminated buffer alive during the call.
    let s = unsafe {
        (inst.api.set_string)(
            inst.c,
            [v.vr].as_ptr(),
            1,
            [buf.as_ptr() as *const std::ffi::c_char].as_ptr(),
        )
    };
    inst.ok(&format!("fmi2SetString {}", v.name), s)?;
    let n = buf.len() - 1;
    buf[..n].fill(b'X');
    inst.ok("fmi2SetupExperiment", inst.setup(0.0, None))?;
    inst.ok("fmi2EnterInitializationMode", inst.enter_init())?;
    let mut p = [std::ptr::null()];
    let s = unsafe { (inst.api.get_string)(inst.c, [v.vr].as_ptr(), 1, p.as_mut_ptr()) };
    inst.ok(&format!("fmi2GetString {}", v.name), s)?;
    ensure!(!p[0].is_null(), "fmi2GetString gave NULL");
    let got = unsafe { CStr::from_ptr(p[0]) }
        .to_string_lossy()
        .into_owned();
    ensure!(
        got == value,
        "{} reads {got:?} after the caller's buffer changed, want {value:?}",
        v.name
    );
    Ok(format!("{} = {value:?} kept", v.name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conformance::model::test_real as var;

    #[test]
    fn setting_rules_follow_the_state_table() {
        let fixed = var("parameter", "fixed", "exact");
        let tunable = var("parameter", "tunable", "exact");
        let input = var("input", "continuous", "");
        let output = var("output", "continuous", "calculated");
        let approx = var("local", "continuous", "approx");
        let constant = var("output", "constant", "exact");
        use Phase::*;
        assert!(settable(&fixed, Instantiated) && settable(&fixed, InitializationMode));
        assert!(!settable(&fixed, StepComplete) && settable(&tunable, StepComplete));
        assert!(settable(&input, StepComplete) && settable(&input, Instantiated));
        assert!(!settable(&output, Instantiated) && !settable(&output, StepComplete));
        assert!(settable(&approx, Instantiated) && !settable(&approx, InitializationMode));
        assert!(!settable(&constant, Instantiated));
    }
}
