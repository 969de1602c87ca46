//! The bodies of the 34 exported functions, generic over the model; [`crate::export_fmi2!`]
//! wraps each in a `#[no_mangle] extern "C"` function of the right signature.
//!
//! Here, and only here, C pointers become Rust values: NULL checks, slices from
//! (pointer, length) pairs, C strings copied into Rust strings. Every body runs inside
//! `catch_unwind`: a panic becomes `fmi2Error` (and the instance's `Error` state), never an
//! unwind across the C ABI. Instances live in a `Box` whose raw pointer is the
//! `fmi2Component`; a magic number guards against pointers that are not (or no longer) ours.

use crate::instance::{Instance, SavedState};
use crate::logger::Logger;
use crate::model::FmuModel;
use crate::types::*;
use crate::variable::VarType;
use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};

const LIVE: u64 = 0x5452_5245_7846_4d55; // "TRRExFMU"
const FREED: u64 = 0xdead_dead_dead_dead;

/// What an `fmi2Component` points at.
pub struct Component<M: FmuModel> {
    magic: u64,
    instance: Instance<M>,
}

/// What an `fmi2FMUstate` points at.
struct StateBox<M: FmuModel> {
    magic: u64,
    saved: SavedState<M>,
}

/// The message of a caught panic.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` on the instance behind `c`: NULL or foreign pointers give `fmi2Error`, panics
/// give `fmi2Error` and the `Error` state.
///
/// # Safety
/// `c` is NULL or a pointer returned by [`instantiate`] for the same `M` and not yet freed.
unsafe fn with<M: FmuModel>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> Fmi2Status,
) -> Fmi2Status {
    let Some(component) = (c as *mut Component<M>).as_mut() else {
        return Fmi2Status::ERROR;
    };
    if component.magic != LIVE {
        return Fmi2Status::ERROR;
    }
    let instance = &mut component.instance;
    match catch_unwind(AssertUnwindSafe(|| f(instance))) {
        Ok(status) => status,
        Err(payload) => {
            let msg = format!("internal error (panic): {}", panic_message(&*payload));
            // Logging itself may panic (a misbehaving logger): swallow that too.
            let _ = catch_unwind(AssertUnwindSafe(|| {
                component.instance.enter_error(function, &msg)
            }));
            Fmi2Status::ERROR
        }
    }
}

/// A slice from a C (pointer, length) pair; `None` for NULL with a non-zero length.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts(p, n))
    }
}

/// A mutable slice from a C (pointer, length) pair.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(std::slice::from_raw_parts_mut(p, n))
    }
}

/// A C string as `&str`: `Ok(None)` for NULL, an error for invalid UTF-8.
unsafe fn opt_str<'a>(s: fmi2String) -> Result<Option<&'a str>, String> {
    if s.is_null() {
        return Ok(None);
    }
    CStr::from_ptr(s)
        .to_str()
        .map(Some)
        .map_err(|_| "a string argument is not valid UTF-8".to_string())
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`.
///
/// # Safety
/// FMI 2.0 caller contract: string arguments NULL or NUL-terminated, `functions` NULL or valid.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: Fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // Copied: the importer may free or reuse its struct after this call.
        let callbacks = functions
            .as_ref()
            .copied()
            .unwrap_or(fmi2CallbackFunctions {
                logger: None,
                allocate_memory: None,
                free_memory: None,
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            });
        let strings = (|| {
            Ok::<_, String>((
                opt_str(instance_name)?,
                opt_str(guid)?,
                opt_str(resource_location)?,
            ))
        })();
        let (name, guid, location) = match strings {
            Ok(s) => s,
            Err(e) => {
                Logger::new(callbacks, "", true)
                    .log(Fmi2Status::ERROR, &format!("fmi2Instantiate: {e}"));
                return std::ptr::null_mut();
            }
        };
        match Instance::<M>::new(
            name,
            fmu_type == Fmi2Type::CO_SIMULATION,
            guid,
            location,
            callbacks,
            logging_on != FMI2_FALSE,
        ) {
            Ok(instance) => Box::into_raw(Box::new(Component {
                magic: LIVE,
                instance,
            })) as fmi2Component,
            Err(_) => std::ptr::null_mut(),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL does nothing.
///
/// # Safety
/// `c` is NULL or a live pointer from [`instantiate`].
pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    let p = c as *mut Component<M>;
    if p.is_null() || (*p).magic != LIVE {
        return;
    }
    (*p).magic = FREED;
    let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(p))));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> Fmi2Status {
    with::<M>(c, "fmi2SetDebugLogging", |inst| {
        const F: &str = "fmi2SetDebugLogging";
        let Some(ptrs) = slice(categories, n) else {
            return inst.fail(Fmi2Status::ERROR, F, "categories is NULL");
        };
        let mut names = Vec::with_capacity(n);
        for &p in ptrs {
            match opt_str(p) {
                Ok(Some(s)) => names.push(s),
                Ok(None) => return inst.fail(Fmi2Status::ERROR, F, "a category is NULL"),
                Err(e) => return inst.fail(Fmi2Status::ERROR, F, &e),
            }
        }
        inst.set_debug_logging(logging_on != FMI2_FALSE, &names)
    })
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> Fmi2Status {
    with::<M>(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            start_time,
            (stop_time_defined != FMI2_FALSE).then_some(stop_time),
        )
    })
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    with::<M>(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    with::<M>(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

/// `fmi2Terminate`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn terminate<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    with::<M>(c, "fmi2Terminate", |i| i.terminate())
}

/// `fmi2Reset`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn reset<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    with::<M>(c, "fmi2Reset", |i| i.reset())
}

/// Shared body of `fmi2Get{Real,Integer,Boolean}`.
#[allow(clippy::too_many_arguments)]
unsafe fn get_values<M: FmuModel, T, C>(
    c: fmi2Component,
    function: &'static str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut C,
    read: impl Fn(&M, &crate::variable::Variable) -> Result<T, String>,
    to_c: impl Fn(T) -> C,
) -> Fmi2Status {
    with::<M>(c, function, |inst| {
        let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
            return inst.fail(Fmi2Status::ERROR, function, "vr or value is NULL");
        };
        inst.get(function, ty, vrs, read, |k, v| out[k] = to_c(v))
    })
}

/// `fmi2GetReal`.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> Fmi2Status {
    get_values::<M, _, _>(
        c,
        "fmi2GetReal",
        VarType::Real,
        vr,
        nvr,
        value,
        M::get_real,
        |x| x,
    )
}

/// `fmi2GetInteger`.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> Fmi2Status {
    get_values::<M, _, _>(
        c,
        "fmi2GetInteger",
        VarType::Integer,
        vr,
        nvr,
        value,
        M::get_integer,
        |x| x,
    )
}

/// `fmi2GetBoolean`.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> Fmi2Status {
    get_values::<M, _, _>(
        c,
        "fmi2GetBoolean",
        VarType::Boolean,
        vr,
        nvr,
        value,
        M::get_boolean,
        |b| if b { FMI2_TRUE } else { FMI2_FALSE },
    )
}

/// `fmi2GetString`: pointers valid until the next `fmi2GetString` on this instance.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn get_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> Fmi2Status {
    const F: &str = "fmi2GetString";
    with::<M>(c, F, |inst| {
        let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
            return inst.fail(Fmi2Status::ERROR, F, "vr or value is NULL");
        };
        match inst.get_strings(vrs) {
            Ok(strings) => {
                for (slot, s) in out.iter_mut().zip(strings) {
                    *slot = s.as_ptr();
                }
                Fmi2Status::OK
            }
            Err(s) => s,
        }
    })
}

/// Shared body of `fmi2Set{Real,Integer,Boolean}`.
#[allow(clippy::too_many_arguments)]
unsafe fn set_values<M: FmuModel, C: Copy, T: Copy>(
    c: fmi2Component,
    function: &'static str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const C,
    from_c: impl Fn(C) -> T,
    numeric: impl Fn(&T) -> Option<f64>,
    write: impl Fn(&mut M, &crate::variable::Variable, T) -> Result<(), String>,
) -> Fmi2Status {
    with::<M>(c, function, |inst| {
        let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, nvr)) else {
            return inst.fail(Fmi2Status::ERROR, function, "vr or value is NULL");
        };
        inst.set(
            function,
            ty,
            vrs,
            values,
            |c| numeric(&from_c(*c)),
            |m, var, c| write(m, var, from_c(c)),
        )
    })
}

/// `fmi2SetReal`.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> Fmi2Status {
    set_values::<M, _, _>(
        c,
        "fmi2SetReal",
        VarType::Real,
        vr,
        nvr,
        value,
        |x| x,
        |x| Some(*x),
        M::set_real,
    )
}

/// `fmi2SetInteger`.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_integer<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> Fmi2Status {
    set_values::<M, _, _>(
        c,
        "fmi2SetInteger",
        VarType::Integer,
        vr,
        nvr,
        value,
        |x| x,
        |x| Some(f64::from(*x)),
        M::set_integer,
    )
}

/// `fmi2SetBoolean` (any non-zero value is true).
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_boolean<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> Fmi2Status {
    set_values::<M, _, _>(
        c,
        "fmi2SetBoolean",
        VarType::Boolean,
        vr,
        nvr,
        value,
        |b| b != FMI2_FALSE,
        |_| None,
        M::set_boolean,
    )
}

/// `fmi2SetString`: the strings are copied.
///
/// # Safety
/// FMI 2.0 caller contract: `vr` and `value` hold `nvr` elements.
pub unsafe fn set_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> Fmi2Status {
    const F: &str = "fmi2SetString";
    with::<M>(c, F, |inst| {
        let (Some(vrs), Some(ptrs)) = (slice(vr, nvr), slice(value, nvr)) else {
            return inst.fail(Fmi2Status::ERROR, F, "vr or value is NULL");
        };
        let mut values = Vec::with_capacity(nvr);
        for (&p, vr) in ptrs.iter().zip(vrs) {
            match opt_str(p) {
                Ok(Some(s)) => values.push(s.to_owned()),
                Ok(None) => {
                    return inst.fail(Fmi2Status::ERROR, F, &format!("value for vr {vr} is NULL"))
                }
                Err(e) => return inst.fail(Fmi2Status::ERROR, F, &format!("vr {vr}: {e}")),
            }
        }
        inst.set_strings(vrs, &values)
    })
}

/// The saved state behind an `fmi2FMUstate`, if it is one of ours.
unsafe fn state_ref<'a, M: FmuModel>(s: fmi2FMUstate) -> Option<&'a mut StateBox<M>> {
    (s as *mut StateBox<M>).as_mut().filter(|b| b.magic == LIVE)
}

/// Puts `saved` into `*slot`: a new state if `*slot` is NULL, else reusing the caller's state
/// (the standard lets an importer hand the same state back to be overwritten).
///
/// # Safety
/// `*slot` is NULL or a state from this FMU.
unsafe fn store_state<M: FmuModel>(
    inst: &Instance<M>,
    function: &str,
    slot: &mut fmi2FMUstate,
    saved: SavedState<M>,
) -> Fmi2Status {
    if slot.is_null() {
        *slot = Box::into_raw(Box::new(StateBox { magic: LIVE, saved })) as fmi2FMUstate;
    } else if let Some(existing) = state_ref::<M>(*slot) {
        existing.saved = saved;
    } else {
        return inst.fail(
            Fmi2Status::ERROR,
            function,
            "*FMUstate is not a state of this FMU",
        );
    }
    Fmi2Status::OK
}

/// `fmi2GetFMUstate`: reuses a non-NULL `*state`.
///
/// # Safety
/// `state` points at NULL or at a state from this FMU.
pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> Fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    with::<M>(c, F, |inst| {
        let Some(slot) = state.as_mut() else {
            return inst.fail(Fmi2Status::ERROR, F, "FMUstate is NULL");
        };
        let saved = match inst.save() {
            Ok(s) => s,
            Err(s) => return s,
        };
        store_state(inst, F, slot, saved)
    })
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `state` is NULL or a state from this FMU.
pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> Fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    with::<M>(c, F, |inst| match state_ref::<M>(state) {
        Some(b) => inst.restore(&b.saved),
        None => inst.fail(
            Fmi2Status::ERROR,
            F,
            "FMUstate is NULL or not a state of this FMU",
        ),
    })
}

/// `fmi2FreeFMUstate`: a NULL `*state` does nothing; sets `*state` to NULL.
///
/// # Safety
/// `state` is NULL or points at NULL or at a state from this FMU.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> Fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    with::<M>(c, F, |inst| {
        if let Err(s) = inst.allowed_state_function(F) {
            return s;
        }
        let Some(slot) = state.as_mut() else {
            return Fmi2Status::OK;
        };
        if slot.is_null() {
            return Fmi2Status::OK;
        }
        let Some(b) = state_ref::<M>(*slot) else {
            return inst.fail(Fmi2Status::ERROR, F, "*FMUstate is not a state of this FMU");
        };
        b.magic = FREED;
        drop(Box::from_raw(b as *mut StateBox<M>));
        *slot = std::ptr::null_mut();
        Fmi2Status::OK
    })
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `state` is a state from this FMU; `size` is valid.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> Fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    with::<M>(c, F, |inst| {
        if let Err(s) = inst.allowed_state_function(F) {
            return s;
        }
        let (Some(b), Some(size)) = (state_ref::<M>(state), size.as_mut()) else {
            return inst.fail(Fmi2Status::ERROR, F, "FMUstate or size is NULL or foreign");
        };
        match inst.serialize(&b.saved) {
            Ok(bytes) => {
                *size = bytes.len();
                Fmi2Status::OK
            }
            Err(s) => s,
        }
    })
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `serialized` holds `size` bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized: *mut fmi2Byte,
    size: usize,
) -> Fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    with::<M>(c, F, |inst| {
        if let Err(s) = inst.allowed_state_function(F) {
            return s;
        }
        let (Some(b), Some(out)) = (
            state_ref::<M>(state),
            slice_mut(serialized as *mut u8, size),
        ) else {
            return inst.fail(
                Fmi2Status::ERROR,
                F,
                "FMUstate or buffer is NULL or foreign",
            );
        };
        match inst.serialize(&b.saved) {
            Ok(bytes) if bytes.len() == size => {
                out.copy_from_slice(&bytes);
                Fmi2Status::OK
            }
            Ok(bytes) => inst.fail(
                Fmi2Status::ERROR,
                F,
                &format!("buffer holds {size} bytes, the state needs {}", bytes.len()),
            ),
            Err(s) => s,
        }
    })
}

/// `fmi2DeSerializeFMUstate`: reuses a non-NULL `*state`.
///
/// # Safety
/// `serialized` holds `size` bytes; `state` points at NULL or at a state from this FMU.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    serialized: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> Fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    with::<M>(c, F, |inst| {
        if let Err(s) = inst.allowed_state_function(F) {
            return s;
        }
        let (Some(bytes), Some(slot)) = (slice(serialized as *const u8, size), state.as_mut())
        else {
            return inst.fail(Fmi2Status::ERROR, F, "buffer or FMUstate is NULL");
        };
        let saved = match inst.deserialize(bytes) {
            Ok(s) => s,
            Err(s) => return s,
        };
        store_state(inst, F, slot, saved)
    })
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_directional_derivative<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    unsupported::<M>(
        c,
        "fmi2GetDirectionalDerivative",
        crate::instance::mask::GET,
        "directional derivatives are not provided (providesDirectionalDerivative=\"false\")",
    )
}

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    unsupported::<M>(
        c,
        "fmi2SetRealInputDerivatives",
        crate::instance::mask::SET_INPUT_DERIVATIVES,
        "input derivatives are not supported (canInterpolateInputs=\"false\")",
    )
}

/// `fmi2GetRealOutputDerivatives`: not supported (`maxOutputDerivativeOrder` 0).
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    unsupported::<M>(
        c,
        "fmi2GetRealOutputDerivatives",
        crate::instance::mask::GET_OUTPUT_DERIVATIVES,
        "output derivatives are not provided (maxOutputDerivativeOrder=0)",
    )
}

unsafe fn unsupported<M: FmuModel>(
    c: fmi2Component,
    function: &'static str,
    mask: u16,
    why: &'static str,
) -> Fmi2Status {
    with::<M>(c, function, |inst| match inst.allowed(function, mask) {
        Ok(()) => inst.fail(Fmi2Status::ERROR, function, why),
        Err(s) => s,
    })
}

/// `fmi2DoStep`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> Fmi2Status {
    with::<M>(c, "fmi2DoStep", |inst| {
        inst.do_step(current_communication_point, communication_step_size)
    })
}

/// `fmi2CancelStep`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> Fmi2Status {
    with::<M>(c, "fmi2CancelStep", |inst| inst.cancel_step())
}

/// Writes a status answer through `value` (NULL → fmi2Error).
unsafe fn answer<M: FmuModel, T>(
    c: fmi2Component,
    function: &'static str,
    value: *mut T,
    query: impl FnOnce(&Instance<M>) -> Result<T, Fmi2Status>,
) -> Fmi2Status {
    with::<M>(c, function, |inst| {
        let Some(out) = value.as_mut() else {
            return inst.fail(Fmi2Status::ERROR, function, "value is NULL");
        };
        match query(inst) {
            Ok(v) => {
                *out = v;
                Fmi2Status::OK
            }
            Err(s) => s,
        }
    })
}

/// `fmi2GetStatus`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_status<M: FmuModel>(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Status,
) -> Fmi2Status {
    answer::<M, _>(c, "fmi2GetStatus", value, |i| i.status(kind))
}

/// `fmi2GetRealStatus`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_real_status<M: FmuModel>(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2Real,
) -> Fmi2Status {
    answer::<M, _>(c, "fmi2GetRealStatus", value, |i| i.real_status(kind))
}

/// `fmi2GetIntegerStatus`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2Integer,
) -> Fmi2Status {
    answer::<M, _>(c, "fmi2GetIntegerStatus", value, |i| i.integer_status(kind))
}

/// `fmi2GetBooleanStatus`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> Fmi2Status {
    answer::<M, _>(c, "fmi2GetBooleanStatus", value, |i| {
        i.boolean_status(kind)
            .map(|b| if b { FMI2_TRUE } else { FMI2_FALSE })
    })
}

/// `fmi2GetStringStatus`.
///
/// # Safety
/// FMI 2.0 caller contract.
pub unsafe fn get_string_status<M: FmuModel>(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2String,
) -> Fmi2Status {
    answer::<M, _>(c, "fmi2GetStringStatus", value, |i| {
        i.string_status(kind).map(|()| std::ptr::null())
    })
}
