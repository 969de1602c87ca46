//! Reset and FMU states (requirements 14, 16): `fmi2Reset` gives a bit-identical second run;
//! get → step → set → step reproduces the outputs bit for bit; `fmi2GetFMUstate` reuses a
//! non-NULL `*state`; `fmi2FreeFMUstate` of NULL is a no-op; serialized states hold no
//! pointers (identical bytes from two instances) and restore in a fresh instance and in a fresh
//! process.

use std::ffi::c_char;
use std::process::Command;
use std::ptr::null_mut;

use anyhow::{ensure, Context};
use trrex_fmi2::types::{fmi2FMUstate, Fmi2Status};

use super::instance::{compare_runs, fresh_run, output_names, Instance, Scenario};
use super::{Fmu, Report};

/// Steps before the state is taken, and steps compared after it.
const K0: usize = 30;
const N: usize = 30;

/// The reset and FMU-state checks.
pub fn checks(report: &mut Report, fmu: &Fmu) {
    report.check("reset.bit_identical", || reset_twice(fmu));
    if !fmu.model.can_get_set_state {
        report.check("fmu_state.refused_when_not_declared", || not_declared(fmu));
        return;
    }
    let reference = fresh_run(fmu, Scenario::DEFAULT, K0 + N);
    let reference = match reference {
        Ok(r) => r,
        Err(e) => return report.fail("fmu_state", &format!("reference run: {e:#}")),
    };
    let after = &reference[K0..];
    report.check("fmu_state.get_step_set_step", || get_set(fmu, after));
    report.check("fmu_state.reuse_and_free", || reuse_and_free(fmu));
    if !fmu.model.can_serialize_state {
        return;
    }
    let bytes = serialized_at_k0(fmu, "ser-a");
    report.check("fmu_state.serialized_without_pointers", || {
        let a = bytes.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let b = serialized_at_k0(fmu, "ser-b")?;
        ensure!(
            *a == b,
            "two instances in the same state serialize differently"
        );
        Ok(format!("{} bytes", a.len()))
    });
    report.check("fmu_state.deserialize_garbage", || {
        let bytes = bytes.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        garbage_refused(fmu, bytes)
    });
    report.check("fmu_state.deserialize_fresh_instance", || {
        let bytes = bytes.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let got = restore_and_run(fmu, bytes)?;
        compare_runs(after, &got, &output_names(&fmu.model))?;
        Ok(String::new())
    });
    report.check("fmu_state.deserialize_fresh_process", || {
        let bytes = bytes.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let got = restore_in_child(fmu, bytes)?;
        compare_runs(after, &got, &output_names(&fmu.model))?;
        Ok("restored by a new process of this binary".into())
    });
}

/// Two runs separated by fmi2Reset (once after Terminate, once straight from Step Complete)
/// equal a fresh instance's run.
fn reset_twice(fmu: &Fmu) -> anyhow::Result<String> {
    let sc = Scenario::DEFAULT;
    let n = 40;
    let names = output_names(&fmu.model);
    let reference = fresh_run(fmu, sc, n)?;
    let inst = Instance::new(fmu, "reset")?;
    // A changed parameter before the first run must not survive the reset.
    let changed = fmu
        .model
        .variables
        .iter()
        .find(|v| v.causality == "parameter" && v.ty == super::model::VarType::Real);
    inst.ok("fmi2SetupExperiment", inst.setup(0.0, None))?;
    if let Some(v) = changed {
        let x = v.start_f64().unwrap_or(1.0) * 1.01;
        inst.ok(&format!("set {}", v.name), inst.set_vr(v.ty, v.vr, x))?;
    }
    inst.ok("fmi2EnterInitializationMode", inst.enter_init())?;
    inst.ok("fmi2ExitInitializationMode", inst.exit_init())?;
    sc.run(&inst, 0, n)?;
    inst.ok("fmi2Terminate", inst.terminate())?;
    inst.ok("fmi2Reset after Terminate", inst.reset())?;
    inst.initialize(None, &[])?;
    compare_runs(&reference, &sc.run(&inst, 0, n)?, &names).context("after Terminate + Reset")?;
    inst.ok("fmi2Reset in Step Complete", inst.reset())?;
    inst.initialize(None, &[])?;
    compare_runs(&reference, &sc.run(&inst, 0, n)?, &names).context("after Reset")?;
    Ok(format!(
        "{n} steps x 3 runs identical{}",
        changed.map_or(String::new(), |v| format!(
            "; {} back to its default",
            v.name
        ))
    ))
}

/// Without `canGetAndSetFMUstate` the state functions must refuse.
fn not_declared(fmu: &Fmu) -> anyhow::Result<String> {
    let inst = Instance::new(fmu, "no-state")?;
    inst.initialize(None, &[])?;
    let mut s: fmi2FMUstate = null_mut();
    // SAFETY: valid component and pointer.
    let st = unsafe { (fmu.api.get_fmu_state)(inst.c, &mut s) };
    ensure!(
        st == Fmi2Status::ERROR,
        "fmi2GetFMUstate returned {}",
        st.name()
    );
    Ok(String::new())
}

fn get_state(inst: &Instance, s: &mut fmi2FMUstate) -> anyhow::Result<()> {
    // SAFETY: valid component; *s is NULL or a state of this instance.
    inst.ok("fmi2GetFMUstate", unsafe {
        (inst.api.get_fmu_state)(inst.c, s)
    })?;
    ensure!(!s.is_null(), "fmi2GetFMUstate gave a NULL state");
    Ok(())
}

fn set_state(inst: &Instance, s: fmi2FMUstate) -> anyhow::Result<()> {
    // SAFETY: s came from this FMU's fmi2GetFMUstate/fmi2DeSerializeFMUstate.
    inst.ok("fmi2SetFMUstate", unsafe {
        (inst.api.set_fmu_state)(inst.c, s)
    })
}

fn free_state(inst: &Instance, s: &mut fmi2FMUstate) -> anyhow::Result<()> {
    // SAFETY: as above; the FMU sets *s to NULL.
    inst.ok("fmi2FreeFMUstate", unsafe {
        (inst.api.free_fmu_state)(inst.c, s)
    })
}

/// An instance stepped to point K0 of the default scenario.
fn at_k0<'a>(fmu: &'a Fmu, name: &str) -> anyhow::Result<Instance<'a>> {
    let inst = Instance::new(fmu, name)?;
    inst.initialize(None, &[])?;
    Scenario::DEFAULT.run(&inst, 0, K0)?;
    Ok(inst)
}

/// get at K0 → N steps → set → N steps: both equal the reference.
fn get_set(fmu: &Fmu, after: &[Vec<u64>]) -> anyhow::Result<String> {
    let names = output_names(&fmu.model);
    let sc = Scenario::DEFAULT;
    let inst = at_k0(fmu, "get-set")?;
    let mut s = null_mut();
    get_state(&inst, &mut s)?;
    let first = sc.run(&inst, K0, N)?;
    set_state(&inst, s)?;
    let second = sc.run(&inst, K0, N)?;
    free_state(&inst, &mut s)?;
    compare_runs(after, &first, &names).context("first pass against a fresh run")?;
    compare_runs(&first, &second, &names).context("after fmi2SetFMUstate")?;
    Ok(format!("{N} steps replayed bit for bit"))
}

/// A second fmi2GetFMUstate into the same pointer overwrites that state in place;
/// fmi2FreeFMUstate(NULL) is a no-op and freeing clears the pointer.
fn reuse_and_free(fmu: &Fmu) -> anyhow::Result<String> {
    let names = output_names(&fmu.model);
    let sc = Scenario::DEFAULT;
    let inst = at_k0(fmu, "reuse")?;
    let mut s = null_mut();
    get_state(&inst, &mut s)?;
    let first_ptr = s;
    sc.run(&inst, K0, 5)?;
    get_state(&inst, &mut s)?; // now the state at K0 + 5
    ensure!(
        s == first_ptr,
        "fmi2GetFMUstate allocated a new state instead of reusing *state"
    );
    let ahead = sc.run(&inst, K0 + 5, 5)?;
    set_state(&inst, s)?;
    compare_runs(&ahead, &sc.run(&inst, K0 + 5, 5)?, &names).context("reused state")?;
    let mut none: fmi2FMUstate = null_mut();
    free_state(&inst, &mut none).context("fmi2FreeFMUstate(NULL state)")?;
    free_state(&inst, &mut s)?;
    ensure!(s.is_null(), "fmi2FreeFMUstate left *state non-NULL");
    Ok(String::new())
}

/// The serialized state at K0 of a fresh instance.
fn serialized_at_k0(fmu: &Fmu, name: &str) -> anyhow::Result<Vec<u8>> {
    let inst = at_k0(fmu, name)?;
    let mut s = null_mut();
    get_state(&inst, &mut s)?;
    let mut size = 0usize;
    // SAFETY: valid component, state and out-pointers; the buffer has `size` bytes.
    inst.ok("fmi2SerializedFMUstateSize", unsafe {
        (fmu.api.serialized_fmu_state_size)(inst.c, s, &mut size)
    })?;
    let mut buf = vec![0u8; size];
    inst.ok("fmi2SerializeFMUstate", unsafe {
        (fmu.api.serialize_fmu_state)(inst.c, s, buf.as_mut_ptr() as *mut c_char, size)
    })?;
    free_state(&inst, &mut s)?;
    Ok(buf)
}

/// A fresh instance, initialized, given the deserialized state, stepped N times.
pub fn restore_and_run(fmu: &Fmu, bytes: &[u8]) -> anyhow::Result<Vec<Vec<u64>>> {
    let inst = Instance::new(fmu, "restored")?;
    inst.initialize(None, &[])?;
    let mut s = null_mut();
    // SAFETY: the buffer holds `bytes.len()` bytes.
    inst.ok("fmi2DeSerializeFMUstate", unsafe {
        (fmu.api.de_serialize_fmu_state)(
            inst.c,
            bytes.as_ptr() as *const c_char,
            bytes.len(),
            &mut s,
        )
    })?;
    set_state(&inst, s)?;
    free_state(&inst, &mut s)?;
    Scenario::DEFAULT.run(&inst, K0, N)
}

/// Truncated, bit-flipped, empty and foreign bytes, and a NULL state to fmi2SetFMUstate: each
/// refused with fmi2Error (no crash, no state handed out), the instance still stepping after.
fn garbage_refused(fmu: &Fmu, good: &[u8]) -> anyhow::Result<String> {
    let inst = at_k0(fmu, "garbage")?;
    let mut flipped = good.to_vec();
    for b in flipped.iter_mut().step_by(7) {
        *b ^= 0xA5;
    }
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", Vec::new()),
        ("truncated", good[..good.len() / 2].to_vec()),
        (
            "one byte short",
            good[..good.len().saturating_sub(1)].to_vec(),
        ),
        ("bit-flipped", flipped),
        ("text", b"not an FMU state at all".to_vec()),
    ];
    let mut bad = Vec::new();
    for (what, bytes) in &cases {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: the buffer holds `bytes.len()` bytes (a dangling but unread pointer if empty).
        let st = unsafe {
            (fmu.api.de_serialize_fmu_state)(
                inst.c,
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut s,
            )
        };
        if st == Fmi2Status::OK {
            // Bit-flipped bytes may still decode to some valid state (a format without a
            // checksum); that is tolerated. Any other malformed input must be refused.
            if *what != "bit-flipped" {
                bad.push(format!("{what}: accepted"));
            }
            free_state(&inst, &mut s)?;
        } else if st != Fmi2Status::ERROR {
            bad.push(format!("{what}: {}", st.name()));
        }
    }
    // SAFETY: NULL is an invalid state the FMU must refuse.
    let st = unsafe { (fmu.api.set_fmu_state)(inst.c, null_mut()) };
    if st != Fmi2Status::ERROR {
        bad.push(format!("fmi2SetFMUstate(NULL): {}", st.name()));
    }
    ensure!(bad.is_empty(), "{}", bad.join("; "));
    Scenario::DEFAULT
        .run(&inst, K0, 3)
        .context("stepping after the refusals")?;
    Ok(format!("{} malformed inputs refused", cases.len() + 1))
}

/// Same in a new process of this binary (`--child restore-state`), which prints one line of
/// hexadecimal output bits per step.
fn restore_in_child(fmu: &Fmu, bytes: &[u8]) -> anyhow::Result<Vec<Vec<u64>>> {
    let file = tempfile::NamedTempFile::new()?;
    std::fs::write(file.path(), bytes)?;
    let out = Command::new(std::env::current_exe()?)
        .args(["conformance", "--child", "restore-state", "--child-arg"])
        .arg(&fmu.path)
        .arg("--child-arg")
        .arg(file.path())
        .output()
        .context("starting the child process")?;
    ensure!(
        out.status.success(),
        "child failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)?
        .lines()
        .map(|l| {
            l.split_whitespace()
                .map(|w| u64::from_str_radix(w, 16).map_err(Into::into))
                .collect()
        })
        .collect()
}
