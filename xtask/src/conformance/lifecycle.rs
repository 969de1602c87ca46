//! Instantiation (requirements 2, 4-7): version strings, the cases where `fmi2Instantiate` must
//! return NULL after logging why, the resource-location forms, and the callbacks struct
//! (componentEnvironment NULL, NULL memory functions, copied not kept).

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use anyhow::{bail, ensure};
use trrex_fmi2::types::{self as t, fmi2Component, Fmi2Type, FMI2_TYPES_PLATFORM, FMI2_VERSION};

use super::instance::{
    callbacks, logged_error, messages, records, sink, LogRecord, Scenario, ALL_FORMATS,
};
use super::{file_uri, Fmu, Report};

/// Arguments of one raw `fmi2Instantiate` call.
struct Call<'s> {
    name: Option<&'s str>,
    ty: Fmi2Type,
    guid: Option<&'s str>,
    resources: Option<&'s str>,
}

/// Calls `fmi2Instantiate` with `cb`; returns the component (maybe NULL).
fn instantiate(fmu: &Fmu, call: &Call, cb: Option<&t::fmi2CallbackFunctions>) -> fmi2Component {
    let cs = |s: Option<&str>| s.map(|s| CString::new(s).expect("no NUL"));
    let (name, guid, res) = (cs(call.name), cs(call.guid), cs(call.resources));
    let p = |s: &Option<CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
    let cb = cb.map_or(null(), |c| c as *const _);
    // SAFETY: every pointer is NULL or valid for the call.
    unsafe { (fmu.api.instantiate)(p(&name), call.ty, p(&guid), p(&res), cb, 0, 0) }
}

fn free(fmu: &Fmu, c: fmi2Component) {
    // SAFETY: c came from this api's fmi2Instantiate (or is NULL, a no-op).
    unsafe { (fmu.api.free_instance)(c) }
}

/// Initializes `c` and takes a few steps: the instance works.
fn exercise(fmu: &Fmu, c: fmi2Component) -> anyhow::Result<()> {
    let s = unsafe { (fmu.api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0) };
    ensure!(s == t::Fmi2Status::OK, "fmi2SetupExperiment: {}", s.name());
    for (what, f) in [
        (
            "fmi2EnterInitializationMode",
            fmu.api.enter_initialization_mode,
        ),
        (
            "fmi2ExitInitializationMode",
            fmu.api.exit_initialization_mode,
        ),
    ] {
        let s = unsafe { f(c) };
        ensure!(s == t::Fmi2Status::OK, "{what}: {}", s.name());
    }
    let h = Scenario::DEFAULT.h;
    for k in 0..3 {
        let s = unsafe { (fmu.api.do_step)(c, k as f64 * h, h, 1) };
        ensure!(s == t::Fmi2Status::OK, "fmi2DoStep {k}: {}", s.name());
    }
    Ok(())
}

/// All instantiation checks.
pub fn checks(report: &mut Report, fmu: &Fmu) {
    report.check("api.version", || {
        let v = unsafe { CStr::from_ptr((fmu.api.get_version)()) }.to_str()?;
        let p = unsafe { CStr::from_ptr((fmu.api.get_types_platform)()) }.to_str()?;
        ensure!(v == FMI2_VERSION, "fmi2GetVersion is {v:?}");
        ensure!(p == FMI2_TYPES_PLATFORM, "fmi2GetTypesPlatform is {p:?}");
        Ok(format!("{v}, {p}"))
    });
    null_cases(report, fmu);
    resource_forms(report, fmu);
    callback_forms(report, fmu);
}

/// Requirement 4: NULL, after a logged reason, for each bad request.
fn null_cases(report: &mut Report, fmu: &Fmu) {
    let guid = fmu.model.guid.as_str();
    let res = fmu.resource_uri.as_str();
    let cs = Fmi2Type::CO_SIMULATION;
    let cases: Vec<(&str, Call)> = vec![
        (
            "wrong_guid",
            Call {
                name: Some("i"),
                ty: cs,
                guid: Some("{not-the-guid}"),
                resources: Some(res),
            },
        ),
        (
            "null_guid",
            Call {
                name: Some("i"),
                ty: cs,
                guid: None,
                resources: Some(res),
            },
        ),
        (
            "null_name",
            Call {
                name: None,
                ty: cs,
                guid: Some(guid),
                resources: Some(res),
            },
        ),
        (
            "empty_name",
            Call {
                name: Some(""),
                ty: cs,
                guid: Some(guid),
                resources: Some(res),
            },
        ),
        (
            "bad_type",
            Call {
                name: Some("i"),
                ty: Fmi2Type(7),
                guid: Some(guid),
                resources: Some(res),
            },
        ),
    ];
    let mut cases = cases;
    if !fmu.model.has_model_exchange {
        cases.push((
            "model_exchange",
            Call {
                name: Some("i"),
                ty: Fmi2Type::MODEL_EXCHANGE,
                guid: Some(guid),
                resources: Some(res),
            },
        ));
    }
    for (label, call) in &cases {
        report.check(&format!("instantiate.null.{label}"), || {
            let sink = sink();
            let cb = sink.callbacks();
            let c = instantiate(fmu, call, Some(&cb));
            if !c.is_null() {
                free(fmu, c);
                bail!("fmi2Instantiate returned an instance");
            }
            ensure!(
                logged_error(&sink),
                "returned NULL without logging an error"
            );
            Ok(messages(&sink))
        });
    }
    report.check("instantiate.null_functions_pointer", || {
        // The standard requires the struct; an FMU may refuse or treat NULL as no callbacks,
        // but must neither crash nor hand out an instance that does not work.
        let call = Call {
            name: Some("i"),
            ty: cs,
            guid: Some(guid),
            resources: Some(res),
        };
        let c = instantiate(fmu, &call, None);
        if c.is_null() {
            return Ok("refused".into());
        }
        let r = exercise(fmu, c);
        free(fmu, c);
        r.map(|_| "accepted as no callbacks; the instance works".into())
    });
}

/// Requirement 5: the accepted spellings of the resource location.
fn resource_forms(report: &mut Report, fmu: &Fmu) {
    let res = fmu.files.resources_dir();
    let Ok(odd_parent) = tempfile::Builder::new().prefix("trrex res %").tempdir() else {
        return report.fail("instantiate.resources", "cannot make a temporary directory");
    };
    let odd = odd_parent.path().join("un packed");
    let copied = copy_dir(&res, &odd);
    let path = res.to_string_lossy().into_owned();
    let mut forms: Vec<(&str, Option<String>)> = vec![
        ("file_triple_slash", Some(file_uri(&res))),
        ("trailing_slash", Some(format!("{}/", file_uri(&res)))),
        ("file_single_slash", Some(format!("file:{path}"))),
        ("file_localhost", Some(format!("file://localhost{path}"))),
        ("percent_encoded", Some(file_uri(&odd))),
        (
            "percent_encoded_trailing_slash",
            Some(format!("{}/", file_uri(&odd))),
        ),
    ];
    forms.push(("null", None));
    forms.push(("empty", Some(String::new())));
    for (label, uri) in &forms {
        report.check(&format!("instantiate.resources.{label}"), || {
            if label.starts_with("percent") {
                copied.as_ref().map_err(|e| anyhow::anyhow!("copy: {e}"))?;
            }
            let sink = sink();
            let cb = sink.callbacks();
            let call = Call {
                name: Some("res"),
                ty: Fmi2Type::CO_SIMULATION,
                guid: Some(&fmu.model.guid),
                resources: uri.as_deref(),
            };
            let c = instantiate(fmu, &call, Some(&cb));
            let optional = uri.as_deref().is_none_or(str::is_empty);
            if c.is_null() {
                // Without resources an FMU that needs them may refuse, but must say why.
                ensure!(optional, "refused {uri:?}: {}", messages(&sink));
                ensure!(logged_error(&sink), "refused a missing location silently");
                return Ok(format!("refused with a reason: {}", messages(&sink)));
            }
            let r = exercise(fmu, c);
            free(fmu, c);
            r.map(|_| uri.clone().unwrap_or_else(|| "NULL".into()))
        });
    }
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        let dest = to.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_dir(&e.path(), &dest)?;
        } else {
            std::fs::copy(e.path(), dest)?;
        }
    }
    Ok(())
}

/// Requirements 6 and 7: callbacks variants.
fn callback_forms(report: &mut Report, fmu: &Fmu) {
    let call = Call {
        name: Some("cb"),
        ty: Fmi2Type::CO_SIMULATION,
        guid: Some(&fmu.model.guid),
        resources: Some(&fmu.resource_uri),
    };
    report.check("callbacks.memory_flag", || {
        ensure!(
            fmu.model.cannot_use_memory_functions,
            "canNotUseMemoryManagementFunctions is not \"true\""
        );
        Ok(String::new())
    });
    report.check("callbacks.env_null", || {
        let cb = callbacks(null_mut());
        let c = instantiate(fmu, &call, Some(&cb));
        ensure!(!c.is_null(), "NULL with componentEnvironment NULL");
        // Provoke an error message: it reaches the logger with env NULL.
        let s = unsafe { (fmu.api.exit_initialization_mode)(c) };
        let r = exercise(fmu, c);
        free(fmu, c);
        ensure!(
            s == t::Fmi2Status::ERROR,
            "illegal call returned {}",
            s.name()
        );
        r.map(|_| String::new())
    });
    report.check("callbacks.null_memory_functions", || {
        let mut cb = callbacks(null_mut());
        cb.allocate_memory = None;
        cb.free_memory = None;
        let c = instantiate(fmu, &call, Some(&cb));
        ensure!(!c.is_null(), "NULL with allocateMemory/freeMemory NULL");
        let r = exercise(fmu, c);
        free(fmu, c);
        r.map(|_| String::new())
    });
    report.check("callbacks.all_null", || {
        let cb = t::fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: null_mut(),
        };
        let c = instantiate(fmu, &call, Some(&cb));
        ensure!(!c.is_null(), "NULL with every callback NULL");
        let s = unsafe { (fmu.api.exit_initialization_mode)(c) }; // logs to no logger
        let r = exercise(fmu, c);
        free(fmu, c);
        ensure!(
            s == t::Fmi2Status::ERROR,
            "illegal call returned {}",
            s.name()
        );
        r.map(|_| String::new())
    });
    report.check("callbacks.copied", || {
        let (sink, stale) = (sink(), sink());
        let mut cb = Box::new(sink.callbacks());
        let c = instantiate(fmu, &call, Some(&cb));
        ensure!(!c.is_null(), "instantiate failed: {}", messages(&sink));
        // Overwrite the caller's struct: a copy is unaffected.
        cb.component_environment = stale.env();
        let s = unsafe { (fmu.api.exit_initialization_mode)(c) };
        free(fmu, c);
        drop(cb);
        ensure!(
            s == t::Fmi2Status::ERROR,
            "illegal call returned {}",
            s.name()
        );
        ensure!(
            logged_error(&sink),
            "the error was not logged through the original callbacks"
        );
        ensure!(
            records(&stale).is_empty(),
            "the FMU read the caller's callbacks struct after fmi2Instantiate"
        );
        Ok(String::new())
    });
    report.check("logging.categories", || categories(fmu));
    report.check("logging.no_call_trace", || no_call_trace(fmu));
    report.check("logging.quiet_when_off", || {
        let sink = sink();
        let cb = sink.callbacks();
        let c = instantiate(fmu, &call, Some(&cb));
        ensure!(!c.is_null(), "instantiate failed");
        let r = exercise(fmu, c);
        free(fmu, c);
        r?;
        let v = records(&sink);
        let chatty: Vec<_> = v.iter().filter(|r| r.status == t::Fmi2Status::OK).collect();
        ensure!(
            chatty.is_empty(),
            "logged {} fmi2OK messages with loggingOn = false, e.g. {:?}",
            chatty.len(),
            chatty[0].text
        );
        Ok(String::new())
    });
}

/// Requirement 7: debug logging per declared category; unknown categories refused; every
/// message carries a declared category, problems the one the standard names for their status
/// when it is declared; switching logging off silences fmi2OK messages.
fn categories(fmu: &Fmu) -> anyhow::Result<String> {
    let declared = &fmu.model.log_categories;
    ensure!(!declared.is_empty(), "no LogCategories declared");
    let inst = super::instance::Instance::new(fmu, "categories")?;
    let names: Vec<CString> = declared
        .iter()
        .map(|c| CString::new(c.as_str()))
        .collect::<Result<_, _>>()?;
    let ptrs: Vec<t::fmi2String> = names.iter().map(|c| c.as_ptr()).collect();
    let dbg = fmu.api.set_debug_logging;
    // SAFETY: valid component and arrays of `len` strings.
    inst.ok("fmi2SetDebugLogging(all declared)", unsafe {
        dbg(inst.c, 1, ptrs.len(), ptrs.as_ptr())
    })?;
    let unknown = CString::new("noSuchCategory")?;
    let s = unsafe { dbg(inst.c, 1, 1, [unknown.as_ptr()].as_ptr()) };
    ensure!(
        s == t::Fmi2Status::ERROR,
        "an undeclared category gave {}",
        s.name()
    );
    let _ = unsafe { (fmu.api.exit_initialization_mode)(inst.c) }; // an error to log
    inst.initialize(None, &[])?;
    Scenario::DEFAULT.run(&inst, 0, 3)?;
    let logged = records(&inst.sink);
    let stray: Vec<_> = logged
        .iter()
        .filter(|r| !declared.contains(&r.category))
        .collect();
    ensure!(
        stray.is_empty(),
        "messages with undeclared categories: {:?}",
        stray.iter().map(|r| &r.category).collect::<Vec<_>>()
    );
    let misfiled: Vec<_> = logged
        .iter()
        .filter(|r| {
            let want = status_category(r.status);
            want.is_some_and(|w| declared.iter().any(|d| d == w) && r.category != w)
        })
        .collect();
    ensure!(
        misfiled.is_empty(),
        "problems not under the declared logStatus… category of their status: {}",
        describe(&misfiled)
    );
    ensure!(
        logged.iter().any(|r| r.status == t::Fmi2Status::ERROR),
        "the refused fmi2ExitInitializationMode logged no error"
    );
    inst.ok("fmi2SetDebugLogging(off)", unsafe {
        dbg(inst.c, 0, 0, null())
    })?;
    // What the switching call itself logged is fair; from the next call on, silence.
    let before = records(&inst.sink).len();
    Scenario::DEFAULT.run(&inst, 3, 3)?;
    let after = records(&inst.sink)[before..].to_vec();
    let chatty: Vec<_> = after
        .iter()
        .filter(|r| r.status == t::Fmi2Status::OK)
        .collect();
    ensure!(
        chatty.is_empty(),
        "{} fmi2OK messages after logging was switched off, e.g. [{}] {}",
        chatty.len(),
        chatty[0].category,
        chatty[0].text
    );
    Ok(format!(
        "{} categories, {before} messages while on",
        declared.len()
    ))
}

/// The category FMI 2.0 §2.2.4 recommends for messages of a problem status.
fn status_category(status: t::Fmi2Status) -> Option<&'static str> {
    match status {
        t::Fmi2Status::WARNING => Some("logStatusWarning"),
        t::Fmi2Status::DISCARD => Some("logStatusDiscard"),
        t::Fmi2Status::ERROR => Some("logStatusError"),
        t::Fmi2Status::FATAL => Some("logStatusFatal"),
        t::Fmi2Status::PENDING => Some("logStatusPending"),
        _ => None,
    }
}

fn describe(records: &[&LogRecord]) -> String {
    records
        .iter()
        .take(3)
        .map(|r| format!("[{} {}] {}", r.status.name(), r.category, r.text))
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Steps of the all-categories run of [`no_call_trace`].
const TRACE_STEPS: usize = 200;

/// Events and problems, not a trace of the calls: with every category on (`nCategories = 0`,
/// as FMPy's `--fmi-logging` does) and the default scenario, legal calls log next to nothing.
/// A call trace (`fmi2DoStep called` for each of several calls per step) floods an importer
/// that turns logging on and slows every call.
fn no_call_trace(fmu: &Fmu) -> anyhow::Result<String> {
    let inst = super::instance::Instance::new(fmu, "trace")?;
    // SAFETY: valid component; no category array.
    inst.ok("fmi2SetDebugLogging(all)", unsafe {
        (fmu.api.set_debug_logging)(inst.c, 1, 0, null())
    })?;
    inst.initialize(None, &[])?;
    let before = records(&inst.sink).len();
    Scenario::DEFAULT.run(&inst, 0, TRACE_STEPS)?;
    let during = records(&inst.sink)[before..].to_vec();
    let calls = during.iter().filter(|r| r.text.contains("fmi2")).count();
    let ok: Vec<&LogRecord> = during
        .iter()
        .filter(|r| r.status == t::Fmi2Status::OK)
        .collect();
    ensure!(
        calls == 0,
        "{calls} messages name an FMI function during {TRACE_STEPS} legal steps (a call trace?): {}",
        describe(&ok)
    );
    // Leg actuations of the cylinder are a few per second: far fewer than one per step.
    ensure!(
        ok.len() * 4 <= TRACE_STEPS,
        "{} fmi2OK messages in {TRACE_STEPS} steps (a call trace?): {}",
        ok.len(),
        describe(&ok)
    );
    Ok(format!(
        "{} messages in {TRACE_STEPS} steps with every category on",
        during.len()
    ))
}

/// Requirement 7: every format string the FMU passed (anywhere in this run) is `"%s"` or has
/// every `%` doubled, so a C logger's printf cannot read missing arguments.
pub fn formats_escaped() -> anyhow::Result<String> {
    let formats = ALL_FORMATS.lock().map(|v| v.clone()).unwrap_or_default();
    let bad: Vec<_> = formats
        .iter()
        .filter(|f| f.as_str() != "%s" && f.replace("%%", "").contains('%'))
        .collect();
    ensure!(bad.is_empty(), "unescaped % in logger formats: {bad:?}");
    Ok(format!("{} messages", formats.len()))
}
