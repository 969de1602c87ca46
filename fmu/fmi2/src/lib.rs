//! # trrex-fmi2 — FMI 2.0 co-simulation export for Rust models
//!
//! The split of the Modelica Reference FMUs: a model implements [`FmuModel`] (its variable
//! table, values, initialization, `do_step`, snapshots — the `model.c` part), and
//! [`export_fmi2!`] generates the 34 C functions of the standard over it (the
//! `fmi2Functions.c` part), with the state machine and every check in [`instance`].
//!
//! - [`types`] — the C declarations of `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`; the
//!   importer side (`trrex` runtime) uses them like including the headers.
//! - [`variable`], [`units`] — the variable table and unit catalogue, the one source of truth.
//! - [`glue`] — variable-table builders and the built-simulation holder the model crates share.
//! - [`xml`] — modelDescription.xml and the GUID generated from them.
//! - [`model`] — the [`FmuModel`] trait.
//! - [`instance`] — one instance: state machine, argument checks, time, FMU states.
//! - [`lookup`] — value reference → variable, the index every get and set goes through.
//! - [`exports`] — pointer handling and `catch_unwind` around every call.
//! - [`handles`] — the table of live instances and FMU states behind the opaque handles.
//! - [`resources`], [`logger`] — resource location URIs, the importer's logger.
//!
//! Behind features, never in an FMU binary (the FMU crates enable them only as
//! dev-dependencies; `cargo xtask conformance` checks the packaged `.so` holds none of it):
//! - `importer` — module `importer`: the importer's half of the callbacks, the C-variadic logger
//!   written in C (stable Rust cannot define one), used by the `trrex` runtime;
//! - `capture` — module `capture`: a logger recording an FMU's messages, for Rust tests that call
//!   an FMU's exported functions as an importer would. An FMU crate's `Cargo.toml`:
//!
//!   ```toml
//!   [dependencies]
//!   trrex-fmi2.workspace = true
//!   [dev-dependencies]
//!   trrex-fmi2 = { workspace = true, features = ["capture"] }
//!   ```
//!
//! ## What the export guarantees (FMI2-CONFORMANCE items 4-18)
//! - `fmi2Instantiate` returns NULL, after a logged reason, for a NULL/empty instance name, a
//!   model-exchange request or a wrong GUID. The callbacks struct is copied.
//! - A call not allowed in the current state, an unknown value reference, a type mismatch,
//!   a NaN/inf or out-of-range value, setting a constant/calculated/output variable or a
//!   parameter after initialization, `h ≤ 0`, a communication point off the current time
//!   (relative tolerance [`instance::TIME_TOLERANCE`]), or a step past the stop time return
//!   `fmi2Error` with a message and change nothing.
//! - `fmi2GetReal` never hands out a NaN or an infinity: such a value gives `fmi2Error` naming
//!   the variable (the model was driven outside its valid range).
//! - A model failure inside a step gives `fmi2Discard` (with `fmi2LastSuccessfulTime`) or
//!   `fmi2Error` (the instance's Error state; `fmi2Reset` recovers). A panic gives `fmi2Error`.
//! - Handles, not pointers: `fmi2Component` and `fmi2FMUstate` name slots of a handle table
//!   ([`handles`]), so a freed, foreign or made-up handle gives `fmi2Error` without a read of
//!   freed memory. The table is the only state shared between instances; no thread-locals:
//!   instances are independent across threads. `fmi2FreeInstance` frees the FMU states the
//!   instance made (their handles die with it), as the standard's "frees all the allocated
//!   memory" asks: an importer cannot free a state once its instance is gone.
//! - The importer's logger is called after a call is done with the instance, so it may call
//!   back into the FMU. Logged: model events (`logEvents`) and every warning, discard and error
//!   with its reason (`logStatus…`); no trace of the calls themselves ([`logger`]).
//! - Crates exporting an FMU should link with `-z nodelete` (see the cylinder's build.rs) so
//!   `dlclose` never unmaps code the Rust runtime may still reference.
//!
//! ## Unsafe code
//! `unsafe_op_in_unsafe_fn` and `clippy::undocumented_unsafe_blocks` are denied: every unsafe
//! operation sits in its own block with a `// SAFETY:` line saying why it holds.

#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

#[cfg(feature = "capture")]
pub mod capture;
pub mod exports;
pub mod glue;
pub mod handles;
#[cfg(feature = "importer")]
pub mod importer;
pub mod instance;
pub mod logger;
pub mod lookup;
pub mod model;
pub mod resources;
#[cfg(feature = "capture")]
pub mod testing;
pub mod types;
pub mod units;
pub mod variable;
pub mod xml;

pub use model::{DefaultExperiment, FmuModel, ModelInfo, StepOutcome};
pub use variable::{Causality, Initial, Start, VarType, Variability, Variable};

/// Generates the 34 `#[no_mangle] extern "C"` functions of an FMI 2.0 co-simulation FMU for
/// the model type given (which implements [`FmuModel`]). Use it once per cdylib.
///
/// Each function's type is checked at compile time against the alias in [`types`], so the
/// exports match the standard's headers by construction.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        #[deny(unsafe_op_in_unsafe_fn)]
        mod __trrex_fmi2_exports {
            use super::*;
            use $crate::exports as e;
            use $crate::types::*;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String {
                e::get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> fmi2String {
                e::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: Fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe {
                    e::instantiate::<M>(name, ty, guid, resources, functions, visible, logging_on)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::enter_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::exit_initialization_mode::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::terminate::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::reset::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_string::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _unknown: *const fmi2ValueReference,
                _n_unknown: usize,
                _known: *const fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const fmi2Real,
                _dv_unknown: *mut fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_directional_derivative::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::set_real_input_derivatives::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_real_output_derivatives::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_set_prior: fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::do_step::<M>(c, t, h, no_set_prior) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::cancel_step::<M>(c) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                k: Fmi2StatusKind,
                v: *mut Fmi2Status,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                k: Fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_real_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                k: Fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_integer_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                k: Fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_boolean_status::<M>(c, k, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                k: Fmi2StatusKind,
                v: *mut fmi2String,
            ) -> Fmi2Status {
                // SAFETY: the importer keeps the FMI 2.0 calling contract.
                unsafe { e::get_string_status::<M>(c, k, v) }
            }

            // Every export has exactly the header's signature.
            const _: Fmi2GetTypesPlatform = fmi2GetTypesPlatform;
            const _: Fmi2GetVersion = fmi2GetVersion;
            const _: Fmi2SetDebugLogging = fmi2SetDebugLogging;
            const _: Fmi2Instantiate = fmi2Instantiate;
            const _: Fmi2FreeInstance = fmi2FreeInstance;
            const _: Fmi2SetupExperiment = fmi2SetupExperiment;
            const _: Fmi2EnterInitializationMode = fmi2EnterInitializationMode;
            const _: Fmi2ExitInitializationMode = fmi2ExitInitializationMode;
            const _: Fmi2Terminate = fmi2Terminate;
            const _: Fmi2Reset = fmi2Reset;
            const _: Fmi2GetReal = fmi2GetReal;
            const _: Fmi2GetInteger = fmi2GetInteger;
            const _: Fmi2GetBoolean = fmi2GetBoolean;
            const _: Fmi2GetString = fmi2GetString;
            const _: Fmi2SetReal = fmi2SetReal;
            const _: Fmi2SetInteger = fmi2SetInteger;
            const _: Fmi2SetBoolean = fmi2SetBoolean;
            const _: Fmi2SetString = fmi2SetString;
            const _: Fmi2GetFMUstate = fmi2GetFMUstate;
            const _: Fmi2SetFMUstate = fmi2SetFMUstate;
            const _: Fmi2FreeFMUstate = fmi2FreeFMUstate;
            const _: Fmi2SerializedFMUstateSize = fmi2SerializedFMUstateSize;
            const _: Fmi2SerializeFMUstate = fmi2SerializeFMUstate;
            const _: Fmi2DeSerializeFMUstate = fmi2DeSerializeFMUstate;
            const _: Fmi2GetDirectionalDerivative = fmi2GetDirectionalDerivative;
            const _: Fmi2SetRealInputDerivatives = fmi2SetRealInputDerivatives;
            const _: Fmi2GetRealOutputDerivatives = fmi2GetRealOutputDerivatives;
            const _: Fmi2DoStep = fmi2DoStep;
            const _: Fmi2CancelStep = fmi2CancelStep;
            const _: Fmi2GetStatus = fmi2GetStatus;
            const _: Fmi2GetRealStatus = fmi2GetRealStatus;
            const _: Fmi2GetIntegerStatus = fmi2GetIntegerStatus;
            const _: Fmi2GetBooleanStatus = fmi2GetBooleanStatus;
            const _: Fmi2GetStringStatus = fmi2GetStringStatus;
        }
        pub use __trrex_fmi2_exports::*;
    };
}
