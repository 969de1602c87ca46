//! Minimal regression tests for what the FMU C-API fuzzer (`trrex-fuzz fmu`, see
//! docs/RELIABILITY.md) found in the export layer, one test per finding, on the test model of
//! `common/mod.rs`. The shrunk sequences themselves are in `fuzz/corpus/fmu/` and are replayed
//! against every shipped FMU.

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use common::*;
use std::ffi::CString;
use std::ptr::null_mut;
use trrex_fmi2::capture::LogCapture as Log;
use trrex_fmi2::types::*;

fn instantiate(log: &Log) -> fmi2Component {
    let cb = log.callbacks();
    let guid = CString::new(trrex_fmi2::xml::guid::<Lag>()).unwrap();
    // SAFETY: valid strings and callbacks for the call (the FMU copies the struct).
    let c = unsafe {
        fmi2Instantiate(
            c"lag".as_ptr(),
            Fmi2Type::CO_SIMULATION,
            guid.as_ptr(),
            c"file:///tmp/resources".as_ptr(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    assert!(!c.is_null());
    c
}

/// Found as `fuzz/corpus/fmu/state-dies-with-its-instance.toml`: an FMU state outlived the
/// instance that made it, so an importer freeing the instance first (as the standard lets
/// it) leaked the state for the life of the process — and the handle stayed usable.
#[test]
fn fmu_states_are_freed_with_their_instance() {
    let log = Log::default();
    let a = instantiate(&log);
    let b = instantiate(&log);
    let (mut kept, mut freed): (fmi2FMUstate, fmi2FMUstate) = (null_mut(), null_mut());
    // SAFETY: live handles from fmi2Instantiate/fmi2GetFMUstate, or ones freed on purpose
    // (the handle table refuses those); out-pointers to locals.
    unsafe {
        assert_eq!(fmi2GetFMUstate(a, &mut kept), Fmi2Status::OK);
        assert_eq!(fmi2GetFMUstate(a, &mut freed), Fmi2Status::OK);
        assert_eq!(fmi2FreeFMUstate(a, &mut freed), Fmi2Status::OK);
        fmi2FreeInstance(a);
        let mut size = 0;
        assert_eq!(
            fmi2SerializedFMUstateSize(b, kept, &mut size),
            Fmi2Status::ERROR,
            "the state of a freed instance is still alive"
        );
        assert_eq!(fmi2SetFMUstate(b, kept), Fmi2Status::ERROR);
        // States of a live instance stay usable.
        let mut own: fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(b, &mut own), Fmi2Status::OK);
        assert_eq!(fmi2SetFMUstate(b, own), Fmi2Status::OK);
        fmi2FreeInstance(b);
        let c = instantiate(&log);
        assert_eq!(fmi2SetFMUstate(c, own), Fmi2Status::ERROR);
        fmi2FreeInstance(c);
    }
}

/// Found as `fuzz/corpus/fmu/outputs-are-finite.toml`: the cylinder started at an absurd
/// `omega0` (2^31 rad/s) lifted off and `fmi2GetReal` returned `slip_ratio` = inf with
/// `fmi2OK`. Here the lag's gain makes its output overflow: the value is refused, named.
#[test]
fn a_value_that_is_not_finite_is_refused_with_its_name() {
    let log = Log::default();
    let c = instantiate(&log);
    let (k, u, y) = (K, U, Y);
    let mut out = [0.0];
    // SAFETY: a live handle; one-element arrays.
    unsafe {
        assert_eq!(fmi2SetReal(c, &k, 1, &1e308), Fmi2Status::OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2SetReal(c, &u, 1, &10.0), Fmi2Status::OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, FMI2_TRUE), Fmi2Status::OK);
        assert_eq!(fmi2GetReal(c, &y, 1, out.as_mut_ptr()), Fmi2Status::ERROR);
        let text = log.last_error();
        assert!(text.contains("`y` is NaN, not a finite number"), "{text}");
        // Other values are still handed out.
        assert_eq!(fmi2GetReal(c, &k, 1, out.as_mut_ptr()), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
}

/// Found as `fuzz/corpus/fmu/step-ends-after-now.toml`: a communication point 1e-9 s before
/// the current time (inside the tolerance) with h = 5e-324 asked the model to integrate to a
/// time before its own; the cylinder failed into the Error state. Such a step is refused and
/// changes nothing.
#[test]
fn a_step_ending_before_the_current_time_is_refused_without_harm() {
    let log = Log::default();
    let c = instantiate(&log);
    let y = Y;
    let mut out = [0.0];
    // SAFETY: a live handle; one-element arrays.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 1.0, 0, 0.0), Fmi2Status::OK);
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(fmi2ExitInitializationMode(c), Fmi2Status::OK);
        assert_eq!(
            fmi2DoStep(c, 1.0 - 5e-10, 1e-12, FMI2_TRUE),
            Fmi2Status::ERROR
        );
        assert!(
            log.last_error().contains("not after the current time"),
            "{}",
            log.last_error()
        );
        assert_eq!(fmi2DoStep(c, 1.0, 5e-324, FMI2_TRUE), Fmi2Status::ERROR);
        // Still stepping from where it was.
        assert_eq!(fmi2DoStep(c, 1.0, 0.1, FMI2_TRUE), Fmi2Status::OK);
        assert_eq!(fmi2GetReal(c, &y, 1, out.as_mut_ptr()), Fmi2Status::OK);
        fmi2FreeInstance(c);
    }
}

/// Found as `fuzz/corpus/fmu/refused-set-writes-nothing.toml`: `fmi2SetInteger(controller = 2,
/// direction = 0)` on the cylinder was refused (the model rejects direction 0) but had already
/// written controller = 2. Here the lag's model refuses a gain of 0 after `u` was written in
/// the same call: the call returns `fmi2Error` and `u` keeps its value.
#[test]
fn a_set_the_model_refuses_writes_nothing() {
    let log = Log::default();
    let c = instantiate(&log);
    let vrs = [U, K];
    let mut out = [0.0; 2];
    // SAFETY: a live handle; arrays of the lengths passed.
    unsafe {
        assert_eq!(
            fmi2SetReal(c, vrs.as_ptr(), 2, [3.0, 0.0].as_ptr()),
            Fmi2Status::ERROR
        );
        assert!(
            log.last_error().contains("a gain of 0 is refused"),
            "{}",
            log.last_error()
        );
        assert_eq!(fmi2EnterInitializationMode(c), Fmi2Status::OK);
        assert_eq!(
            fmi2GetReal(c, vrs.as_ptr(), 2, out.as_mut_ptr()),
            Fmi2Status::OK
        );
        assert_eq!(out, [1.0, 2.0], "u was written by a refused call");
        // A call the model accepts still writes every value.
        assert_eq!(
            fmi2SetReal(c, vrs.as_ptr(), 2, [3.0, 4.0].as_ptr()),
            Fmi2Status::OK
        );
        assert_eq!(
            fmi2GetReal(c, vrs.as_ptr(), 2, out.as_mut_ptr()),
            Fmi2Status::OK
        );
        assert_eq!(out, [3.0, 4.0]);
        fmi2FreeInstance(c);
    }
}
