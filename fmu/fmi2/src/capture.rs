//! A logger that captures an FMU's messages, for Rust tests that call an FMU's exported C
//! functions as an importer would (this crate's own tests and those of each FMU crate).
//!
//! Stable Rust cannot define a C-variadic function. On the x86-64 and AArch64 Linux ABIs a
//! variadic call passing one pointer after the format reaches a function that declares that
//! pointer as a sixth parameter in the same register — which is what the FMUs of this crate do:
//! they always log with the format `"%s"` and the message as its one argument. The capture
//! checks that format.

use crate::types::*;
use std::ffi::{c_char, CStr};
use std::sync::Mutex;

/// Messages captured from an instance: (status, category, message).
#[derive(Debug, Default)]
pub struct LogCapture(pub Mutex<Vec<(Fmi2Status, String, String)>>);

impl LogCapture {
    /// The callbacks struct to pass to `fmi2Instantiate`: the capturing logger, no memory
    /// functions, `componentEnvironment` = this capture (which must outlive the instance).
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        type Plain = unsafe extern "C" fn(
            fmi2ComponentEnvironment,
            fmi2String,
            Fmi2Status,
            fmi2String,
            fmi2String,
            *const c_char,
        );
        fmi2CallbackFunctions {
            // SAFETY: see the module docs.
            logger: Some(unsafe { std::mem::transmute::<Plain, fmi2CallbackLogger>(capture) }),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: self as *const Self as *mut _,
        }
    }

    /// The last message logged with status `fmi2Error` ("" if none).
    pub fn last_error(&self) -> String {
        self.entries()
            .iter()
            .rev()
            .find(|(s, _, _)| *s == Fmi2Status::ERROR)
            .map(|(_, _, m)| m.clone())
            .unwrap_or_default()
    }

    /// The captured messages.
    pub fn entries(&self) -> std::sync::MutexGuard<'_, Vec<(Fmi2Status, String, String)>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The capturing logger (declared with the one `"%s"` argument as a sixth parameter).
unsafe extern "C" fn capture(
    env: fmi2ComponentEnvironment,
    _name: fmi2String,
    status: Fmi2Status,
    category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    // SAFETY: `env` is the `LogCapture` whose `callbacks()` the instance was given; the FMU
    // passes NUL-terminated strings.
    let log = &*(env as *const LogCapture);
    assert_eq!(CStr::from_ptr(format).to_str().unwrap(), "%s");
    let cat = CStr::from_ptr(category).to_string_lossy().into_owned();
    let msg = CStr::from_ptr(arg).to_string_lossy().into_owned();
    log.entries().push((status, cat, msg));
}
