//! The C declarations of the FMI 2.0 headers `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h`,
//! in Rust: the primitive types, the enumerations, the callback struct, and one type alias per
//! function signature (all 34 functions of an FMI 2.0 co-simulation FMU).
//!
//! Pure declarations, no logic: an importer uses this module the way C code includes the
//! headers (resolve a symbol, `transmute` it to the matching alias), and the exporter
//! ([`crate::export_fmi2!`]) uses the same aliases so both sides agree by construction.
//!
//! ## Enumerations are transparent integers, not Rust `enum`s
//! The C enums `fmi2Status`, `fmi2Type` and `fmi2StatusKind` cross the ABI as `int`. A Rust
//! `enum` receiving a value outside its variants (a buggy FMU returning 7, an importer passing
//! a garbage kind) is undefined behaviour, so each is a `#[repr(transparent)]` newtype over
//! `c_int` with associated constants named after the C enumerators. They compare and match
//! like enum variants (`match s { Fmi2Status::OK => …, _ => … }`) and are ABI-identical to the
//! C declarations.

#![allow(non_camel_case_types)]

use std::ffi::{c_char, c_int, c_uint, c_void};

// ---------------------------------------------------------------------------------------------
// fmi2TypesPlatform.h ("default" platform)
// ---------------------------------------------------------------------------------------------

/// `fmi2TypesPlatform`: the value `fmi2GetTypesPlatform` returns for the default platform.
pub const FMI2_TYPES_PLATFORM: &str = "default";
/// `fmi2Version`: the value `fmi2GetVersion` returns.
pub const FMI2_VERSION: &str = "2.0";

/// `fmi2Component`: opaque pointer to one FMU instance.
pub type fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: opaque pointer owned by the importer, passed back to callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: opaque pointer to a saved internal FMU state.
pub type fmi2FMUstate = *mut c_void;
/// `fmi2ValueReference`: handle of a variable (`valueReference` in modelDescription.xml).
pub type fmi2ValueReference = c_uint;
/// `fmi2Real`.
pub type fmi2Real = f64;
/// `fmi2Integer`.
pub type fmi2Integer = c_int;
/// `fmi2Boolean`: `int`, [`FMI2_TRUE`] or [`FMI2_FALSE`].
pub type fmi2Boolean = c_int;
/// `fmi2Char`.
pub type fmi2Char = c_char;
/// `fmi2String`: NUL-terminated, may be NULL where the standard allows.
pub type fmi2String = *const fmi2Char;
/// `fmi2Byte`: element of a serialized FMU state.
pub type fmi2Byte = c_char;

/// The data type of a variable as the C API reads and writes it: which of `fmi2Get/SetReal`,
/// `…Integer`, `…Boolean`, `…String` serves it (the child element of `<ScalarVariable>`; an
/// `<Enumeration>` is accessed as an Integer). Shared by exporter and importer, as the types
/// above are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `<Real>`, `fmi2Real` (f64).
    Real,
    /// `<Integer>` or `<Enumeration>`, `fmi2Integer` (i32).
    Integer,
    /// `<Boolean>`, `fmi2Boolean`.
    Boolean,
    /// `<String>`, `fmi2String`.
    String,
}

impl VarType {
    /// The name used in modelDescription.xml and in messages (`"Real"`, …).
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// `fmi2True`.
pub const FMI2_TRUE: fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: fmi2Boolean = 0;

// ---------------------------------------------------------------------------------------------
// fmi2FunctionTypes.h: enumerations
// ---------------------------------------------------------------------------------------------

/// `fmi2Status`: result of every function that returns a status.
#[repr(transparent)]
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Fmi2Status(pub c_int);

impl Fmi2Status {
    /// `fmi2OK`: all well.
    pub const OK: Self = Self(0);
    /// `fmi2Warning`: things are not quite right, the computation may continue.
    pub const WARNING: Self = Self(1);
    /// `fmi2Discard`: the last call could not be carried out (e.g. a step rejected); the
    /// instance is still usable.
    pub const DISCARD: Self = Self(2);
    /// `fmi2Error`: the call failed; the instance may be in an unusable state.
    pub const ERROR: Self = Self(3);
    /// `fmi2Fatal`: the model computations are irreparably corrupted for all instances.
    pub const FATAL: Self = Self(4);
    /// `fmi2Pending`: an asynchronous `fmi2DoStep` is still running.
    pub const PENDING: Self = Self(5);

    /// The C enumerator's name (`"fmi2OK"` …), or `"fmi2Status(<n>)"` for a value outside it.
    pub fn name(self) -> std::borrow::Cow<'static, str> {
        match self.0 {
            0 => "fmi2OK".into(),
            1 => "fmi2Warning".into(),
            2 => "fmi2Discard".into(),
            3 => "fmi2Error".into(),
            4 => "fmi2Fatal".into(),
            5 => "fmi2Pending".into(),
            n => format!("fmi2Status({n})").into(),
        }
    }
}

/// `fmi2Type`: the interface type requested at `fmi2Instantiate`.
#[repr(transparent)]
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Fmi2Type(pub c_int);

impl Fmi2Type {
    /// `fmi2ModelExchange`.
    pub const MODEL_EXCHANGE: Self = Self(0);
    /// `fmi2CoSimulation`.
    pub const CO_SIMULATION: Self = Self(1);
}

/// `fmi2StatusKind`: which status `fmi2Get*Status` is asked for.
#[repr(transparent)]
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub struct Fmi2StatusKind(pub c_int);

impl Fmi2StatusKind {
    /// `fmi2DoStepStatus` (fmi2GetStatus): status of an asynchronous step.
    pub const DO_STEP_STATUS: Self = Self(0);
    /// `fmi2PendingStatus` (fmi2GetStringStatus): description of a pending step.
    pub const PENDING_STATUS: Self = Self(1);
    /// `fmi2LastSuccessfulTime` (fmi2GetRealStatus): end time of the last good step, s.
    pub const LAST_SUCCESSFUL_TIME: Self = Self(2);
    /// `fmi2Terminated` (fmi2GetBooleanStatus): the slave wants to end the simulation.
    pub const TERMINATED: Self = Self(3);
}

// ---------------------------------------------------------------------------------------------
// fmi2FunctionTypes.h: callbacks
// ---------------------------------------------------------------------------------------------

/// `fmi2CallbackLogger`: `void logger(env, instanceName, status, category, message, ...)`.
/// `message` is a printf format; exporters must pass user text through `"%s"`.
pub type fmi2CallbackLogger = unsafe extern "C" fn(
    component_environment: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: Fmi2Status,
    category: fmi2String,
    message: fmi2String,
    ...
);

/// `fmi2CallbackAllocateMemory`: `void* allocateMemory(size_t nobj, size_t size)` (calloc-like).
pub type fmi2CallbackAllocateMemory = unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void;

/// `fmi2CallbackFreeMemory`: `void freeMemory(void* obj)`.
pub type fmi2CallbackFreeMemory = unsafe extern "C" fn(obj: *mut c_void);

/// `fmi2StepFinished`: `void stepFinished(env, status)` (asynchronous `fmi2DoStep` only).
pub type fmi2StepFinished =
    unsafe extern "C" fn(component_environment: fmi2ComponentEnvironment, status: Fmi2Status);

/// `fmi2CallbackFunctions`: the importer's callbacks, passed by pointer to `fmi2Instantiate`.
/// Every member may be NULL (`None`); an exporter copies the struct, it does not keep the pointer.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct fmi2CallbackFunctions {
    /// Logger, or NULL.
    pub logger: Option<fmi2CallbackLogger>,
    /// Memory allocation, or NULL.
    pub allocate_memory: Option<fmi2CallbackAllocateMemory>,
    /// Memory release, or NULL.
    pub free_memory: Option<fmi2CallbackFreeMemory>,
    /// Asynchronous step completion, or NULL.
    pub step_finished: Option<fmi2StepFinished>,
    /// Passed back as the first argument of `logger` and `step_finished`.
    pub component_environment: fmi2ComponentEnvironment,
}

/// `fmi2EventInfo` (model exchange only; declared for completeness of the header).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct fmi2EventInfo {
    /// `newDiscreteStatesNeeded`.
    pub new_discrete_states_needed: fmi2Boolean,
    /// `terminateSimulation`.
    pub terminate_simulation: fmi2Boolean,
    /// `nominalsOfContinuousStatesChanged`.
    pub nominals_of_continuous_states_changed: fmi2Boolean,
    /// `valuesOfContinuousStatesChanged`.
    pub values_of_continuous_states_changed: fmi2Boolean,
    /// `nextEventTimeDefined`.
    pub next_event_time_defined: fmi2Boolean,
    /// `nextEventTime`, s.
    pub next_event_time: fmi2Real,
}

// ---------------------------------------------------------------------------------------------
// fmi2FunctionTypes.h: the 34 function signatures of a co-simulation FMU
// ---------------------------------------------------------------------------------------------

/// `const char* fmi2GetTypesPlatform(void)`.
pub type Fmi2GetTypesPlatform = unsafe extern "C" fn() -> fmi2String;
/// `const char* fmi2GetVersion(void)`.
pub type Fmi2GetVersion = unsafe extern "C" fn() -> fmi2String;
/// `fmi2SetDebugLogging(c, loggingOn, nCategories, categories[])`.
pub type Fmi2SetDebugLogging = unsafe extern "C" fn(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> Fmi2Status;
/// `fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible,
/// loggingOn)`: NULL on failure.
pub type Fmi2Instantiate = unsafe extern "C" fn(
    instance_name: fmi2String,
    fmu_type: Fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component;
/// `void fmi2FreeInstance(c)`.
pub type Fmi2FreeInstance = unsafe extern "C" fn(c: fmi2Component);
/// `fmi2SetupExperiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime)`.
pub type Fmi2SetupExperiment = unsafe extern "C" fn(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> Fmi2Status;
/// `fmi2EnterInitializationMode(c)`.
pub type Fmi2EnterInitializationMode = unsafe extern "C" fn(c: fmi2Component) -> Fmi2Status;
/// `fmi2ExitInitializationMode(c)`.
pub type Fmi2ExitInitializationMode = unsafe extern "C" fn(c: fmi2Component) -> Fmi2Status;
/// `fmi2Terminate(c)`.
pub type Fmi2Terminate = unsafe extern "C" fn(c: fmi2Component) -> Fmi2Status;
/// `fmi2Reset(c)`.
pub type Fmi2Reset = unsafe extern "C" fn(c: fmi2Component) -> Fmi2Status;

/// `fmi2GetReal(c, vr[], nvr, value[])`.
pub type Fmi2GetReal = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> Fmi2Status;
/// `fmi2GetInteger(c, vr[], nvr, value[])`.
pub type Fmi2GetInteger = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> Fmi2Status;
/// `fmi2GetBoolean(c, vr[], nvr, value[])`.
pub type Fmi2GetBoolean = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> Fmi2Status;
/// `fmi2GetString(c, vr[], nvr, value[])`: the strings stay valid until the next call on `c`.
pub type Fmi2GetString = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> Fmi2Status;
/// `fmi2SetReal(c, vr[], nvr, value[])`.
pub type Fmi2SetReal = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> Fmi2Status;
/// `fmi2SetInteger(c, vr[], nvr, value[])`.
pub type Fmi2SetInteger = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> Fmi2Status;
/// `fmi2SetBoolean(c, vr[], nvr, value[])`.
pub type Fmi2SetBoolean = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> Fmi2Status;
/// `fmi2SetString(c, vr[], nvr, value[])`: the FMU copies the strings.
pub type Fmi2SetString = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> Fmi2Status;

/// `fmi2GetFMUstate(c, *state)`: allocates a new state if `*state` is NULL, else overwrites it.
pub type Fmi2GetFMUstate =
    unsafe extern "C" fn(c: fmi2Component, state: *mut fmi2FMUstate) -> Fmi2Status;
/// `fmi2SetFMUstate(c, state)`.
pub type Fmi2SetFMUstate =
    unsafe extern "C" fn(c: fmi2Component, state: fmi2FMUstate) -> Fmi2Status;
/// `fmi2FreeFMUstate(c, *state)`: frees and sets `*state` to NULL.
pub type Fmi2FreeFMUstate =
    unsafe extern "C" fn(c: fmi2Component, state: *mut fmi2FMUstate) -> Fmi2Status;
/// `fmi2SerializedFMUstateSize(c, state, *size)`.
pub type Fmi2SerializedFMUstateSize =
    unsafe extern "C" fn(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> Fmi2Status;
/// `fmi2SerializeFMUstate(c, state, serializedState[], size)`.
pub type Fmi2SerializeFMUstate = unsafe extern "C" fn(
    c: fmi2Component,
    state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> Fmi2Status;
/// `fmi2DeSerializeFMUstate(c, serializedState[], size, *state)`.
pub type Fmi2DeSerializeFMUstate = unsafe extern "C" fn(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> Fmi2Status;

/// `fmi2GetDirectionalDerivative(c, vUnknown_ref[], nUnknown, vKnown_ref[], nKnown,
/// dvKnown[], dvUnknown[])`.
pub type Fmi2GetDirectionalDerivative = unsafe extern "C" fn(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> Fmi2Status;

/// `fmi2SetRealInputDerivatives(c, vr[], nvr, order[], value[])`.
pub type Fmi2SetRealInputDerivatives = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> Fmi2Status;
/// `fmi2GetRealOutputDerivatives(c, vr[], nvr, order[], value[])`.
pub type Fmi2GetRealOutputDerivatives = unsafe extern "C" fn(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> Fmi2Status;
/// `fmi2DoStep(c, currentCommunicationPoint, communicationStepSize,
/// noSetFMUStatePriorToCurrentPoint)`.
pub type Fmi2DoStep = unsafe extern "C" fn(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> Fmi2Status;
/// `fmi2CancelStep(c)`.
pub type Fmi2CancelStep = unsafe extern "C" fn(c: fmi2Component) -> Fmi2Status;
/// `fmi2GetStatus(c, kind, *value)`.
pub type Fmi2GetStatus = unsafe extern "C" fn(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Status,
) -> Fmi2Status;
/// `fmi2GetRealStatus(c, kind, *value)`.
pub type Fmi2GetRealStatus = unsafe extern "C" fn(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2Real,
) -> Fmi2Status;
/// `fmi2GetIntegerStatus(c, kind, *value)`.
pub type Fmi2GetIntegerStatus = unsafe extern "C" fn(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2Integer,
) -> Fmi2Status;
/// `fmi2GetBooleanStatus(c, kind, *value)`.
pub type Fmi2GetBooleanStatus = unsafe extern "C" fn(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> Fmi2Status;
/// `fmi2GetStringStatus(c, kind, *value)`.
pub type Fmi2GetStringStatus = unsafe extern "C" fn(
    c: fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut fmi2String,
) -> Fmi2Status;

/// The exported symbol names of the 34 functions, in the order of the standard's header
/// (common functions, then co-simulation functions). An importer resolves each; an FMU must
/// export every one, whatever its capability flags say.
pub const FMI2_CS_SYMBOLS: [&str; 34] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];
