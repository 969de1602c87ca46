//! Helpers for an FMU crate's tests that call its exported C functions as an importer would
//! (feature `capture`, so never in an FMU binary). The exported `fmi2*` functions belong to
//! each FMU crate (one [`crate::export_fmi2!`] per cdylib), so the helpers come as a macro,
//! [`crate::fmi2_test_helpers!`], expanded in the test file after `use <fmu crate>::*;`: the
//! unqualified `fmi2…` names inside resolve to that crate's exports.
//!
//! It defines `instantiate(log, resources)`, `real`, `int`, `boolean` (reads that must
//! succeed), `set_real`, `set_int`, `set_bool` (returning the status), `init(c, stop)`
//! (setup, enter and exit initialization; start time 0) and `step(c, t, h)`.

/// Expands the helpers described in [`crate::testing`] (see there). Needs the FMU crate's
/// exports and `guid()` in scope.
#[macro_export]
macro_rules! fmi2_test_helpers {
    () => {
        #[allow(dead_code)]
        fn instantiate(
            log: &$crate::capture::LogCapture,
            resources: ::std::option::Option<&::std::path::Path>,
        ) -> $crate::types::fmi2Component {
            let cb = log.callbacks();
            let guid = ::std::ffi::CString::new(guid()).unwrap();
            let uri = resources
                .map(|d| ::std::ffi::CString::new(format!("file://{}", d.display())).unwrap());
            // SAFETY: every pointer is valid for the call; the callbacks are copied.
            let c = unsafe {
                fmi2Instantiate(
                    c"test".as_ptr(),
                    $crate::types::Fmi2Type::CO_SIMULATION,
                    guid.as_ptr(),
                    uri.as_ref().map_or(::std::ptr::null(), |u| u.as_ptr()),
                    &cb,
                    $crate::types::FMI2_FALSE,
                    $crate::types::FMI2_FALSE,
                )
            };
            assert!(!c.is_null(), "{:?}", log.entries());
            c
        }

        #[allow(dead_code)]
        fn real(c: $crate::types::fmi2Component, r: u32) -> f64 {
            let mut v = f64::NAN;
            // SAFETY: one value reference, one out slot.
            let s = unsafe { fmi2GetReal(c, &r, 1, &mut v) };
            assert_eq!(s, $crate::types::Fmi2Status::OK, "fmi2GetReal({r})");
            v
        }

        #[allow(dead_code)]
        fn int(c: $crate::types::fmi2Component, r: u32) -> i32 {
            let mut v = -1;
            // SAFETY: one value reference, one out slot.
            let s = unsafe { fmi2GetInteger(c, &r, 1, &mut v) };
            assert_eq!(s, $crate::types::Fmi2Status::OK, "fmi2GetInteger({r})");
            v
        }

        #[allow(dead_code)]
        fn boolean(c: $crate::types::fmi2Component, r: u32) -> bool {
            let mut v = $crate::types::FMI2_FALSE;
            // SAFETY: one value reference, one out slot.
            let s = unsafe { fmi2GetBoolean(c, &r, 1, &mut v) };
            assert_eq!(s, $crate::types::Fmi2Status::OK, "fmi2GetBoolean({r})");
            v != $crate::types::FMI2_FALSE
        }

        #[allow(dead_code)]
        fn set_real(c: $crate::types::fmi2Component, r: u32, v: f64) -> $crate::types::Fmi2Status {
            // SAFETY: one value reference, one value.
            unsafe { fmi2SetReal(c, &r, 1, &v) }
        }

        #[allow(dead_code)]
        fn set_int(c: $crate::types::fmi2Component, r: u32, v: i32) -> $crate::types::Fmi2Status {
            // SAFETY: one value reference, one value.
            unsafe { fmi2SetInteger(c, &r, 1, &v) }
        }

        #[allow(dead_code)]
        fn set_bool(c: $crate::types::fmi2Component, r: u32, v: bool) -> $crate::types::Fmi2Status {
            let v = if v {
                $crate::types::FMI2_TRUE
            } else {
                $crate::types::FMI2_FALSE
            };
            // SAFETY: one value reference, one value.
            unsafe { fmi2SetBoolean(c, &r, 1, &v) }
        }

        #[allow(dead_code)]
        fn init(c: $crate::types::fmi2Component, stop: f64) {
            use $crate::types::Fmi2Status as S;
            // SAFETY: a live instance.
            unsafe {
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), S::OK);
                assert_eq!(fmi2EnterInitializationMode(c), S::OK);
                assert_eq!(fmi2ExitInitializationMode(c), S::OK);
            }
        }

        #[allow(dead_code)]
        fn step(c: $crate::types::fmi2Component, t: f64, h: f64) -> $crate::types::Fmi2Status {
            // SAFETY: a live instance.
            unsafe { fmi2DoStep(c, t, h, $crate::types::FMI2_TRUE) }
        }
    };
}
