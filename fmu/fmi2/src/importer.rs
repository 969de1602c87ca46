//! The importer's half of `fmi2CallbackFunctions` (feature `importer`): the C-variadic logger,
//! defined in C (`csrc/fmi2_callbacks.c`, since stable Rust cannot define a variadic
//! function), the C library's `calloc`/`free`, and a typed environment through which each
//! instance's messages reach a Rust [`LogReceiver`].
//!
//! The C logger formats the message with `vsnprintf`, as C importers do, and calls the
//! forwarding function stored at the start of the `componentEnvironment` — a [`LogEnv`],
//! `#[repr(C)]` with that function first. There is no global registration: two importers in
//! one process (the runtime and a test's capture) each get their own messages.
//!
//! Used by the `trrex` runtime and, through [`crate::capture`], by tests. Never part of an FMU
//! binary: an FMU crate enables this feature only for its tests.

use crate::types::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, Fmi2Status,
};
use std::ffi::{c_char, c_int, c_void, CStr};

/// The function a [`LogEnv`] starts with (the C shim's `trrex_log_forward_fn`).
type Forward = unsafe extern "C" fn(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
);

unsafe extern "C" {
    fn trrex_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance: *const c_char,
        status: Fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
    fn trrex_fmi2_calloc(nobj: usize, size: usize) -> *mut c_void;
    fn trrex_fmi2_free(obj: *mut c_void);
}

/// One message an FMU logged, formatted.
#[derive(Clone, Copy, Debug)]
pub struct LogMessage<'a> {
    /// The instance name the FMU passed.
    pub instance: &'a str,
    /// The status it passed.
    pub status: Fmi2Status,
    /// The category it passed.
    pub category: &'a str,
    /// The printf format it passed (a safe FMU passes `"%s"` or escapes every `%`).
    pub format: &'a str,
    /// The message, formatted.
    pub text: &'a str,
}

/// Where the messages of the instances given a [`LogEnv`] go. Called on the thread that
/// called the FMU, so it must be `Sync`; it must not panic (a panic is caught and the message
/// lost).
pub trait LogReceiver: Sync {
    /// Receives one message.
    fn receive(&self, message: &LogMessage<'_>);
}

/// A `componentEnvironment` for the C logger: the forwarding function (the header the shim
/// reads), then the receiver. Boxed so its address stays fixed while FMUs hold it.
#[repr(C)]
pub struct LogEnv<R: LogReceiver> {
    forward: Forward,
    receiver: R,
}

impl<R: LogReceiver> LogEnv<R> {
    /// An environment delivering to `receiver`.
    pub fn new(receiver: R) -> Box<Self> {
        Box::new(Self {
            forward: forward::<R>,
            receiver,
        })
    }

    /// The receiver.
    pub fn receiver(&self) -> &R {
        &self.receiver
    }

    /// The `componentEnvironment` pointer of this environment.
    pub fn env(&self) -> fmi2ComponentEnvironment {
        self as *const Self as *mut c_void
    }

    /// The callbacks FMPy passes (the C logger, `calloc`, `free`, no `stepFinished`), with this
    /// environment. The environment must outlive every instance given these callbacks.
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        callbacks(self.env())
    }
}

/// The callbacks FMPy passes with `env` as `componentEnvironment`: `env` must be NULL (the C
/// logger then prints to stderr) or a live [`LogEnv`]; [`LogEnv::callbacks`] is the usual way.
pub fn callbacks(env: fmi2ComponentEnvironment) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(logger()),
        allocate_memory: Some(trrex_fmi2_calloc),
        free_memory: Some(trrex_fmi2_free),
        step_finished: None,
        component_environment: env,
    }
}

/// The C-variadic logger (formats, then forwards to the environment's receiver).
pub fn logger() -> fmi2CallbackLogger {
    trrex_fmi2_logger
}

/// Called by the C logger with the formatted message.
unsafe extern "C" fn forward<R: LogReceiver>(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    // Never unwind into C.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the C logger calls this only with an environment whose header holds this
        // very function, i.e. a live `LogEnv<R>` (it outlives the instances using it).
        let env = unsafe { &*(env as *const LogEnv<R>) };
        // SAFETY: the shim passes NUL-terminated strings or NULL, valid during the call.
        let (instance, category, format, text) = unsafe {
            (
                text_of(instance),
                text_of(category),
                text_of(format),
                text_of(message),
            )
        };
        env.receiver.receive(&LogMessage {
            instance: &instance,
            status: Fmi2Status(status),
            category: &category,
            format: &format,
            text: &text,
        });
    });
}

/// A C string as text ("" for NULL, invalid UTF-8 replaced).
///
/// # Safety
/// `p` is NULL or NUL-terminated.
unsafe fn text_of(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: the caller's promise.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[derive(Default)]
    struct Lines(Mutex<Vec<String>>);

    impl LogReceiver for Lines {
        fn receive(&self, m: &LogMessage<'_>) {
            let line = format!(
                "{} {} {} {} {}",
                m.instance, m.status.0, m.category, m.format, m.text
            );
            self.0.lock().unwrap().push(line);
        }
    }

    #[test]
    fn the_c_logger_formats_and_reaches_the_environment_it_was_given() {
        let (a, b) = (LogEnv::new(Lines::default()), LogEnv::new(Lines::default()));
        let long = "x".repeat(3000);
        let long_c = std::ffi::CString::new(long.clone()).unwrap();
        let log = a.callbacks().logger.unwrap();
        // SAFETY: every string is NUL-terminated; the formats match their arguments.
        unsafe {
            log(
                a.env(),
                c"i".as_ptr(),
                Fmi2Status::ERROR,
                c"cat".as_ptr(),
                c"%d%%: %s".as_ptr(),
                7 as c_int,
                c"seven".as_ptr(),
            );
            log(
                b.env(),
                c"j".as_ptr(),
                Fmi2Status::OK,
                c"c2".as_ptr(),
                c"%s".as_ptr(),
                long_c.as_ptr(),
            );
        }
        assert_eq!(
            *a.receiver().0.lock().unwrap(),
            ["i 3 cat %d%%: %s 7%: seven"]
        );
        let got = b.receiver().0.lock().unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!(
            got[0],
            format!("j 0 c2 %s {long}"),
            "long messages are formatted whole"
        );
    }
}
