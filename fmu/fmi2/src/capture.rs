//! A logger that captures an FMU's messages (feature `capture`), for Rust tests that call an
//! FMU's exported C functions as an importer would (this crate's own tests and those of each
//! FMU crate). It is the importer's real C-variadic logger ([`crate::importer`]), so the
//! messages travel exactly as they do into the `trrex` runtime or a C importer.

use crate::importer::{LogEnv, LogMessage, LogReceiver};
use crate::types::*;
use std::sync::{Mutex, MutexGuard};

/// One captured message: (status, category, text).
pub type Entry = (Fmi2Status, String, String);

/// The receiver behind a [`LogCapture`].
#[derive(Default)]
pub struct Recorder {
    entries: Mutex<Vec<Entry>>,
    /// Formats other than `"%s"` (the FMUs of this crate always log through `"%s"`).
    odd_formats: Mutex<Vec<String>>,
}

impl LogReceiver for Recorder {
    fn receive(&self, m: &LogMessage<'_>) {
        if m.format != "%s" {
            lock(&self.odd_formats).push(m.format.to_owned());
        }
        lock(&self.entries).push((m.status, m.category.to_owned(), m.text.to_owned()));
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Messages captured from the instances given [`LogCapture::callbacks`].
pub struct LogCapture(Box<LogEnv<Recorder>>);

impl Default for LogCapture {
    fn default() -> Self {
        Self(LogEnv::new(Recorder::default()))
    }
}

impl LogCapture {
    /// The callbacks struct to pass to `fmi2Instantiate`: the C logger, `calloc`/`free`,
    /// `componentEnvironment` = this capture (which must outlive the instance).
    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        self.0.callbacks()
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

    /// The captured messages. Panics if any came with a format other than `"%s"`.
    pub fn entries(&self) -> MutexGuard<'_, Vec<Entry>> {
        let odd = lock(&self.0.receiver().odd_formats);
        assert!(
            odd.is_empty(),
            "messages logged with formats other than \"%s\": {odd:?}"
        );
        lock(&self.0.receiver().entries)
    }
}
