//! The exported C functions, called directly from Rust as an importer would: the state
//! machine (legal and illegal sequences), value checks, steps, status queries, FMU states,
//! reset, threads, handles that are not (or no longer) live, and a logger that calls back.
//! The test model is in `common/mod.rs`.
//!
//! Every `unsafe` block calls the FMU's C functions under the FMI 2.0 contract: handles from
//! `fmi2Instantiate`/`fmi2GetFMUstate` (or deliberately bad ones, which the FMU must refuse),
//! pointers to locals that outlive the call, sizes that match.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use common::*;
use std::ffi::{c_char, CStr, CString};
use std::ptr::{null, null_mut};
use trrex_fmi2::types::*;

use trrex_fmi2::capture::LogCapture as Log;

fn guid() -> CString {
    CString::new(trrex_fmi2::xml::guid::<Lag>()).unwrap()
}

/// An instance in the Instantiated state, logging into `log`.
fn instantiate(log: &Log) -> fmi2Component {
    let cb = log.callbacks();
    // SAFETY: the FMI 2.0 contract (see the module docs).
    let c = unsafe {
        fmi2Instantiate(
            c"lag1".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid().as_ptr(),
            c"file:///tmp/resources/".as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    assert!(!c.is_null());
    c
}

/// An instance initialized at t = 0 with stop time `stop`.
fn initialized(log: &Log, stop: f64) -> fmi2Component {
    let c = instantiate(log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
    }
    c
}

fn get_real(c: fmi2Component, vr: u32) -> (Fmi2Status, f64) {
    let mut v = f64::NAN;
    // SAFETY: the FMI 2.0 contract (see the module docs).
    let s = unsafe { fmi2GetReal(c, &vr, 1, &mut v) };
    (s, v)
}

fn set_real(c: fmi2Component, vr: u32, v: f64) -> Fmi2Status {
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2SetReal(c, &vr, 1, &v) }
}

#[test]
fn table_and_description_are_consistent() {
    trrex_fmi2::variable::check_table(&VARIABLES).unwrap();
    let xml = trrex_fmi2::xml::model_description_xml::<Lag>();
    assert!(xml.contains(&format!("guid=\"{}\"", guid().to_str().unwrap())));
    // Outputs y (index 4) and steps (9); InitialUnknowns adds the calculated parameter rate (10).
    assert!(xml.contains("<Outputs>\n      <Unknown index=\"4\"/>\n      <Unknown index=\"9\"/>\n"));
    assert!(xml.contains(
        "<InitialUnknowns>\n      <Unknown index=\"4\"/>\n      <Unknown index=\"9\"/>\n      <Unknown index=\"10\"/>\n"
    ));
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(
            CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(),
            "default"
        );
    }
}

#[test]
fn instantiate_refuses_bad_requests_with_a_reason() {
    let log = Log::default();
    let cb = log.callbacks();
    let g = guid();
    let cases: [(*const c_char, Fmi2Type, *const c_char, &str); 5] = [
        (
            c"x".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            c"{wrong}".as_ptr(),
            "GUID",
        ),
        (c"x".as_ptr(), Fmi2Type::CO_SIMULATION, null(), "GUID"),
        (null(), Fmi2Type::CO_SIMULATION, g.as_ptr(), "instance name"),
        (
            c"".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            g.as_ptr(),
            "instance name",
        ),
        (
            c"x".as_ptr(),
            Fmi2Type::MODEL_EXCHANGE,
            g.as_ptr(),
            "model exchange",
        ),
    ];
    for (name, ty, guid, why) in cases {
        // SAFETY: the FMI 2.0 contract (see the module docs).
        let c = unsafe { fmi2Instantiate(name, ty, guid, null(), &cb, 0, 0) };
        assert!(c.is_null(), "{why}");
        assert!(
            log.last_error().contains(why),
            "{why}: {}",
            log.last_error()
        );
    }
    // NULL callbacks struct and NULL resource location are accepted.
    // SAFETY: the FMI 2.0 contract (see the module docs).
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            g.as_ptr(),
            null(),
            null(),
            0,
            0,
        )
    };
    assert!(!c.is_null());
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn callbacks_are_copied_not_kept() {
    let (log, stale) = (Log::default(), Log::default());
    let mut cb = Box::new(log.callbacks());
    // SAFETY: the FMI 2.0 contract (see the module docs).
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid().as_ptr(),
            null(),
            &*cb,
            0,
            0,
        )
    };
    // The importer reuses its struct for another FMU (here: callbacks logging into `stale`),
    // then frees it. The calls that log happen while it holds the other callbacks, so a kept
    // pointer is seen for sure (a freed struct may still hold the old bytes, or have them
    // clobbered by the allocator: a crash at best). Volatile, so the store is not optimised
    // away.
    // SAFETY: `cb` is a live, aligned, exclusively owned box.
    unsafe { std::ptr::write_volatile(&mut *cb, stale.callbacks()) };
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(set_real(c, Y, 1.0), Fmi2Status::ERROR);
    }
    assert!(
        stale.entries().is_empty(),
        "the FMU used the importer's struct after fmi2Instantiate: {:?}",
        *stale.entries()
    );
    drop(cb);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        fmi2FreeInstance(c);
    }
    let errors = log
        .entries()
        .iter()
        .filter(|(s, _, _)| *s == Fmi2Status::ERROR)
        .count();
    assert_eq!(errors, 3, "each refused call logged to the callbacks given");
    assert!(log
        .last_error()
        .contains("not allowed in state Instantiated"));
}

#[test]
fn legal_sequence_integrates_exactly() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.3), Fmi2Status::OK);
        assert_eq!(set_real(c, TAU, 0.25), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(set_real(c, U, 1.5), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        let (mut t, h) = (0.0, 0.1);
        for _ in 0..3 {
            assert_eq!(fmi2DoStep(c, t, h, 1), Fmi2Status::OK);
            t += h; // ends at 0.30000000000000004: within the stop-time tolerance
        }
        let want = 3.0 * (1.0 - (-0.3f64 / 0.25).exp());
        let (s, y) = get_real(c, Y);
        assert_eq!(s, Fmi2Status::OK);
        assert!((y - want).abs() < 1e-12, "{y} vs {want}");
        let mut steps = 0;
        assert_eq!(fmi2GetInteger(c, &STEPS, 1, &mut steps), Fmi2Status::OK);
        assert_eq!(steps, 3);
        assert_eq!(fmi2Terminate(c), Fmi2Status::OK);
        assert_eq!(get_real(c, Y).0, Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
    assert!(log.entries().is_empty(), "{:?}", log.entries());
}

#[test]
fn calls_out_of_order_are_refused_without_harm() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(get_real(c, Y).0, Fmi2Status::ERROR);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::ERROR);
        assert_eq!(fmi2Terminate(c), Fmi2Status::ERROR);
        assert_eq!(fmi2CancelStep(c), Fmi2Status::ERROR);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            Fmi2Status::ERROR
        );
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::ERROR);
        // Still usable after all the refusals.
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::OK);
        assert_eq!(fmi2Terminate(c), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2Terminate(c), Fmi2Status::ERROR);
        assert_eq!(set_real(c, U, 1.0), Fmi2Status::ERROR);
        // NULL components.
        assert_eq!(fmi2DoStep(null_mut(), 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2Reset(null_mut()), Fmi2Status::ERROR);
        assert_eq!(get_real(null_mut(), Y).0, Fmi2Status::ERROR);
        fmi2FreeInstance(null_mut());
        fmi2FreeInstance(c);
    }
    assert!(log
        .last_error()
        .contains("fmi2SetReal: not allowed in state Terminated"));
}

#[test]
fn bad_values_are_rejected_and_name_the_variable() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(set_real(c, 999, 1.0), Fmi2Status::ERROR);
        assert!(log.last_error().contains("unknown value reference 999"));
        assert_eq!(set_real(c, TAU, f64::NAN), Fmi2Status::ERROR);
        assert!(log.last_error().contains("`tau` = NaN"));
        assert_eq!(set_real(c, U, f64::INFINITY), Fmi2Status::ERROR);
        assert!(log.last_error().contains("`u` = inf"));
        assert_eq!(set_real(c, U, 11.0), Fmi2Status::ERROR);
        assert!(log.last_error().contains("outside [-10, 10]"));
        assert_eq!(set_real(c, Y, 1.0), Fmi2Status::ERROR);
        assert_eq!(set_real(c, RATE, 1.0), Fmi2Status::ERROR);
        assert_eq!(set_real(c, MODE, 1.0), Fmi2Status::ERROR);
        assert!(log.last_error().contains("Integer variable, not Real"));
        let bad_mode = 3;
        assert_eq!(fmi2SetInteger(c, &MODE, 1, &bad_mode), Fmi2Status::ERROR);
        // A batch with one bad element writes nothing.
        let vrs = [U, TAU];
        let vals = [2.0, -1.0];
        assert_eq!(
            fmi2SetReal(c, vrs.as_ptr(), 2, vals.as_ptr()),
            Fmi2Status::ERROR
        );
        assert_eq!(fmi2SetReal(c, null(), 1, vals.as_ptr()), Fmi2Status::ERROR);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(get_real(c, U), (Fmi2Status::OK, 1.0));
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        // After initialization: inputs and tunable parameters only.
        assert_eq!(set_real(c, K, 3.0), Fmi2Status::OK);
        assert_eq!(set_real(c, U, 2.0), Fmi2Status::OK);
        assert_eq!(set_real(c, TAU, 1.0), Fmi2Status::ERROR);
        assert!(log.last_error().contains("`tau`"));
        let s = CString::new("late").unwrap();
        assert_eq!(fmi2SetString(c, &LABEL, 1, &s.as_ptr()), Fmi2Status::ERROR);
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(c, &999, 1, &mut v), Fmi2Status::ERROR);
        assert_eq!(fmi2GetReal(c, &Y, 1, null_mut()), Fmi2Status::ERROR);
        fmi2FreeInstance(c);
    }
}

#[test]
fn step_arguments_are_checked() {
    let log = Log::default();
    let c = initialized(&log, 1.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.0, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, -0.1, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, f64::NAN, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2DoStep(c, 0.5, 0.1, 1), Fmi2Status::ERROR);
        assert!(log.last_error().contains("not the current time"));
        assert_eq!(fmi2DoStep(c, 0.0, 1.5, 1), Fmi2Status::ERROR);
        assert!(log.last_error().contains("past the stop time"));
        // Within the relative tolerance the point is accepted.
        assert_eq!(fmi2DoStep(c, 1e-12, 0.5, 1), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.5 + 1e-12, 0.5, 1), Fmi2Status::OK);
        let mut t = 0.0;
        assert_eq!(
            fmi2GetRealStatus(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut t),
            Fmi2Status::OK
        );
        assert!((t - 1.0).abs() < 1e-11);
        fmi2FreeInstance(c);
    }
}

#[test]
fn discard_and_terminate_are_reported_through_status_functions() {
    let log = Log::default();
    let c = initialized(&log, 10.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), Fmi2Status::OK);
        let mut s = Fmi2Status::OK;
        assert_eq!(
            fmi2GetStatus(c, Fmi2StatusKind::DO_STEP_STATUS, &mut s),
            Fmi2Status::DISCARD
        );
        assert_eq!(fmi2SetBoolean(c, &DISCARD, 1, &FMI2_TRUE), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), Fmi2Status::DISCARD);
        let mut t = 0.0;
        assert_eq!(
            fmi2GetRealStatus(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut t),
            Fmi2Status::OK
        );
        assert_eq!(t, 0.5);
        let mut terminated = FMI2_TRUE;
        assert_eq!(
            fmi2GetBooleanStatus(c, Fmi2StatusKind::TERMINATED, &mut terminated),
            Fmi2Status::OK
        );
        assert_eq!(terminated, FMI2_FALSE);
        let mut n = 0;
        assert_eq!(
            fmi2GetIntegerStatus(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut n),
            Fmi2Status::DISCARD
        );
        let mut p: fmi2String = null();
        assert_eq!(
            fmi2GetStringStatus(c, Fmi2StatusKind::PENDING_STATUS, &mut p),
            Fmi2Status::DISCARD
        );
        // StepFailed: no more steps, but values, terminate and free work.
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), Fmi2Status::ERROR);
        assert_eq!(get_real(c, Y).0, Fmi2Status::OK);
        assert_eq!(fmi2Terminate(c), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
    // A model that asks to stop: Discard with fmi2Terminated true.
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(set_real(c, DONE, 0.2), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 1), Fmi2Status::DISCARD);
        let mut terminated = FMI2_FALSE;
        fmi2GetBooleanStatus(c, Fmi2StatusKind::TERMINATED, &mut terminated);
        assert_eq!(terminated, FMI2_TRUE);
        fmi2FreeInstance(c);
    }
}

#[test]
fn a_panic_becomes_an_error_and_reset_recovers() {
    let log = Log::default();
    let c = initialized(&log, 10.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2SetBoolean(c, &PANIC, 1, &FMI2_TRUE), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert!(log.last_error().contains("panic"), "{}", log.last_error());
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR); // Error state
        assert_eq!(get_real(c, Y).0, Fmi2Status::OK); // values still readable
        assert_eq!(fmi2Reset(c), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
}

/// y after `n` steps of `h` from an initialized instance, with a changing input.
fn run(c: fmi2Component, t0: f64, n: usize, h: f64) -> Vec<f64> {
    let mut t = t0;
    (0..n)
        .map(|i| {
            assert_eq!(set_real(c, U, (i as f64 * 0.37).sin()), Fmi2Status::OK);
            // SAFETY: the FMI 2.0 contract (see the module docs).
            assert_eq!(unsafe { fmi2DoStep(c, t, h, 0) }, Fmi2Status::OK);
            t += h;
            get_real(c, Y).1
        })
        .collect()
}

#[test]
fn fmu_state_round_trips_bit_for_bit() {
    let log = Log::default();
    let c = initialized(&log, 100.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        run(c, 0.0, 5, 0.1);
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), Fmi2Status::OK);
        let first = run(c, 0.5, 10, 0.1);
        assert_eq!(fmi2SetFMUstate(c, state), Fmi2Status::OK);
        let again = run(c, 0.5, 10, 0.1);
        assert_eq!(
            first.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            again.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // Reusing a non-NULL state overwrites it in place.
        let before = state;
        assert_eq!(fmi2GetFMUstate(c, &mut state), Fmi2Status::OK);
        assert_eq!(state, before);
        // Serialize, restore in a fresh instance, continue identically.
        let mut size = 0;
        assert_eq!(fmi2SetFMUstate(c, state), Fmi2Status::OK);
        let mut first_state: fmi2FMUstate = null_mut();
        fmi2GetFMUstate(c, &mut first_state);
        assert_eq!(
            fmi2SerializedFMUstateSize(c, first_state, &mut size),
            Fmi2Status::OK
        );
        let mut bytes = vec![0 as fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, first_state, bytes.as_mut_ptr(), size),
            Fmi2Status::OK
        );
        assert_eq!(
            fmi2SerializeFMUstate(c, first_state, bytes.as_mut_ptr(), size - 1),
            Fmi2Status::ERROR
        );
        let expected = run(c, 1.5, 10, 0.1);
        let fresh = instantiate(&log);
        let mut restored: fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut restored),
            Fmi2Status::OK
        );
        assert_eq!(fmi2SetFMUstate(fresh, restored), Fmi2Status::OK);
        let continued = run(fresh, 1.5, 10, 0.1);
        assert_eq!(
            expected.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            continued.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        // Corrupt or truncated bytes are refused.
        let mut other: fmi2FMUstate = null_mut();
        bytes[10] ^= 0x55;
        assert_eq!(
            fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut other),
            Fmi2Status::ERROR
        );
        assert_eq!(
            fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), 20, &mut other),
            Fmi2Status::ERROR
        );
        assert!(other.is_null());
        for s in [&mut state, &mut first_state, &mut restored] {
            assert_eq!(fmi2FreeFMUstate(c, s), Fmi2Status::OK);
            assert!(s.is_null());
        }
        assert_eq!(fmi2FreeFMUstate(c, &mut null_mut()), Fmi2Status::OK);
        assert_eq!(fmi2SetFMUstate(c, null_mut()), Fmi2Status::ERROR);
        fmi2FreeInstance(fresh);
        fmi2FreeInstance(c);
    }
}

#[test]
fn reset_gives_a_bit_identical_second_run() {
    let log = Log::default();
    let c = initialized(&log, 100.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        let first = run(c, 0.0, 20, 0.05);
        assert_eq!(fmi2Reset(c), Fmi2Status::OK);
        assert_eq!(get_real(c, Y).0, Fmi2Status::ERROR); // Instantiated again
        assert_eq!(
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 100.0),
            Fmi2Status::OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        let second = run(c, 0.0, 20, 0.05);
        assert_eq!(
            first.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            second.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        fmi2FreeInstance(c);
    }
}

#[test]
fn instances_on_two_threads_are_independent() {
    let results: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    let log = Log::default();
                    let c = initialized(&log, 100.0);
                    let y = run(c, 0.0, 200, 0.01);
                    // SAFETY: the FMI 2.0 contract (see the module docs).
                    unsafe { fmi2FreeInstance(c) };
                    y.iter().map(|v| v.to_bits()).collect()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(results[0], results[1]);
}

#[test]
fn strings_are_copied_in_and_stay_valid_until_the_next_call() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        let mut text = b"rover 100%s\0".to_vec();
        assert_eq!(
            fmi2SetString(c, &LABEL, 1, &(text.as_ptr() as fmi2String)),
            Fmi2Status::OK
        );
        // The importer reuses its buffer (volatile stores, not optimised away) and frees it
        // only after the FMU's copy is read: a kept pointer reads the overwritten bytes for
        // sure (a freed buffer may still hold the old ones, or allocator bookkeeping).
        let n = text.len() - 1;
        for b in &mut text[..n] {
            std::ptr::write_volatile(b, b'#');
        }
        assert_eq!(fmi2SetString(c, &LABEL, 1, &null()), Fmi2Status::ERROR);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        let mut out: fmi2String = null();
        assert_eq!(fmi2GetString(c, &LABEL, 1, &mut out), Fmi2Status::OK);
        let mut y = 0.0;
        fmi2GetReal(c, &Y, 1, &mut y); // another call that is not a string get
        assert_eq!(CStr::from_ptr(out).to_str().unwrap(), "rover 100%s");
        drop(text);
        fmi2FreeInstance(c);
    }
}

#[test]
fn logging_respects_categories() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        // logEvents is off with loggingOn = false: initialization is silent.
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert!(log.entries().is_empty());
        let cats = [c"logEvents".as_ptr(), c"logNoSuchThing".as_ptr()];
        assert_eq!(
            fmi2SetDebugLogging(c, 1, 2, cats.as_ptr()),
            Fmi2Status::ERROR
        );
        assert!(log
            .last_error()
            .contains("unknown log category `logNoSuchThing`"));
        // Errors can be switched off too.
        let errors = [c"logStatusError".as_ptr()];
        assert_eq!(
            fmi2SetDebugLogging(c, 0, 1, errors.as_ptr()),
            Fmi2Status::OK
        );
        let n = log.entries().len();
        assert_eq!(fmi2DoStep(c, 0.0, -1.0, 1), Fmi2Status::ERROR);
        assert_eq!(log.entries().len(), n);
        fmi2FreeInstance(c);
    }
}

#[test]
fn every_category_on_logs_events_and_problems_but_no_call_trace() {
    // As an importer honouring `nCategories = 0` (all categories) does: many legal calls,
    // three steps with a model event, one refused call, one discard.
    let log = Log::default();
    let c = initialized(&log, 10.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        assert_eq!(fmi2SetDebugLogging(c, 1, 0, null()), Fmi2Status::OK);
        let mut t = 0.0;
        for _ in 0..4 {
            assert_eq!(set_real(c, U, 0.5), Fmi2Status::OK);
            assert_eq!(fmi2DoStep(c, t, 0.1, 1), Fmi2Status::OK);
            assert_eq!(get_real(c, Y).0, Fmi2Status::OK);
            t += 0.1;
        }
        assert_eq!(set_real(c, Y, 1.0), Fmi2Status::ERROR);
        assert_eq!(fmi2SetBoolean(c, &DISCARD, 1, &FMI2_TRUE), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, t, 0.1, 1), Fmi2Status::DISCARD);
        fmi2FreeInstance(c);
    }
    let entries = log.entries();
    let summary: Vec<(i32, &str)> = entries.iter().map(|(s, c, _)| (s.0, c.as_str())).collect();
    assert_eq!(
        summary,
        [
            (Fmi2Status::OK.0, "logEvents"),
            (Fmi2Status::ERROR.0, "logStatusError"),
            (Fmi2Status::DISCARD.0, "logStatusDiscard"),
        ],
        "one event, one error, one discard, nothing else: {entries:?}"
    );
    assert!(entries[0].2.contains("third step"), "{entries:?}");
}

#[test]
fn freed_foreign_and_mistyped_handles_are_refused() {
    let log = Log::default();
    let c = initialized(&log, 10.0);
    // SAFETY: the FMI 2.0 contract (see the module docs); the bad handles are the point.
    unsafe {
        let mut state: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), Fmi2Status::OK);
        // A state is not an instance, an instance is not a state.
        assert_eq!(fmi2DoStep(state, 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(fmi2SetFMUstate(c, c), Fmi2Status::ERROR);
        let mut wrong = c;
        assert_eq!(fmi2FreeFMUstate(c, &mut wrong), Fmi2Status::ERROR);
        // An address that never was a handle.
        let mut local = 0u64;
        let bogus = &mut local as *mut u64 as fmi2Component;
        assert_eq!(fmi2DoStep(bogus, 0.0, 0.1, 1), Fmi2Status::ERROR);
        fmi2FreeInstance(bogus);
        // A freed state, then a freed instance: refused, even once their slots are reused.
        let stale_state = state;
        assert_eq!(fmi2FreeFMUstate(c, &mut state), Fmi2Status::OK);
        assert_eq!(fmi2SetFMUstate(c, stale_state), Fmi2Status::ERROR);
        fmi2FreeInstance(c);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        assert_eq!(get_real(c, Y).0, Fmi2Status::ERROR);
        fmi2FreeInstance(c); // a second free does nothing
        let d = initialized(&log, 10.0);
        assert_ne!(d, c, "a new instance gets a new handle");
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), Fmi2Status::ERROR);
        let mut again: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(d, &mut again), Fmi2Status::OK);
        assert_ne!(again, stale_state);
        assert_eq!(fmi2SetFMUstate(d, stale_state), Fmi2Status::ERROR);
        assert_eq!(fmi2DoStep(d, 0.0, 0.1, 1), Fmi2Status::OK);
        assert_eq!(fmi2FreeFMUstate(d, &mut again), Fmi2Status::OK);
        fmi2FreeInstance(d);
    }
}

/// A logger that, for every message, calls back into the instance it logs for.
#[derive(Default)]
struct CallsBack {
    component: std::sync::atomic::AtomicPtr<std::ffi::c_void>,
    /// (category, fmi2LastSuccessfulTime and y read from inside the logger).
    seen: std::sync::Mutex<Vec<(String, f64, f64)>>,
}

impl trrex_fmi2::importer::LogReceiver for CallsBack {
    fn receive(&self, m: &trrex_fmi2::importer::LogMessage<'_>) {
        let c = self.component.load(std::sync::atomic::Ordering::SeqCst);
        let mut t = f64::NAN;
        // SAFETY: the FMI 2.0 contract; `c` is the live instance that is logging.
        let s = unsafe { fmi2GetRealStatus(c, Fmi2StatusKind::LAST_SUCCESSFUL_TIME, &mut t) };
        assert_eq!(s, Fmi2Status::OK);
        let y = get_real(c, Y).1;
        self.seen
            .lock()
            .unwrap()
            .push((m.category.to_owned(), t, y));
    }
}

#[test]
fn the_logger_is_called_after_the_call_is_done_with_the_instance() {
    // The importer's logger may call the FMU back, here the very instance that logs. It is
    // called once the call is complete: it sees the state after the step that logged.
    let env = trrex_fmi2::importer::LogEnv::new(CallsBack::default());
    let cb = env.callbacks();
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        let c = fmi2Instantiate(
            c"back".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid().as_ptr(),
            null(),
            &cb,
            FMI2_FALSE,
            FMI2_TRUE,
        );
        assert!(!c.is_null());
        env.receiver()
            .component
            .store(c, std::sync::atomic::Ordering::SeqCst);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1.0), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        let mut t = 0.0;
        for _ in 0..3 {
            assert_eq!(fmi2DoStep(c, t, 0.1, 1), Fmi2Status::OK);
            t += 0.1;
        }
        let y3 = get_real(c, Y).1;
        fmi2FreeInstance(c);
        let seen = env.receiver().seen.lock().unwrap();
        let events: Vec<_> = seen
            .iter()
            .filter(|(cat, _, _)| cat == "logEvents")
            .collect();
        // "initialized", then "third step" at the end of the third step.
        assert_eq!(events.len(), 2, "{seen:?}");
        let (_, t_seen, y_seen) = events[1];
        assert!(
            (t_seen - 0.3).abs() < 1e-12,
            "the logger saw t = {t_seen}, not the step's end"
        );
        assert_eq!(*y_seen, y3, "the logger saw y before the step completed");
    }
}

#[test]
fn a_rejected_initialization_can_be_corrected() {
    let log = Log::default();
    let c = instantiate(&log);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        let reject = CString::new("reject").unwrap();
        assert_eq!(
            fmi2SetString(c, &LABEL, 1, &reject.as_ptr()),
            Fmi2Status::OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::ERROR);
        assert!(log.last_error().contains("rejected"));
        let ok = CString::new("fine").unwrap();
        assert_eq!(fmi2SetString(c, &LABEL, 1, &ok.as_ptr()), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn unsupported_functions_return_error() {
    let log = Log::default();
    let c = initialized(&log, 1.0);
    // SAFETY: the FMI 2.0 contract (see the module docs).
    unsafe {
        let mut dv = 0.0;
        assert_eq!(
            fmi2GetDirectionalDerivative(c, &Y, 1, &U, 1, &1.0, &mut dv),
            Fmi2Status::ERROR
        );
        assert!(log.last_error().contains("providesDirectionalDerivative"));
        assert_eq!(
            fmi2SetRealInputDerivatives(c, &U, 1, &1, &1.0),
            Fmi2Status::ERROR
        );
        assert_eq!(
            fmi2GetRealOutputDerivatives(c, &Y, 1, &1, &mut dv),
            Fmi2Status::ERROR
        );
        fmi2FreeInstance(c);
    }
}
