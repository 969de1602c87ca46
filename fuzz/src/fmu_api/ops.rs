//! The calls a generated sequence makes, as data: every one of the 34 FMI 2.0 co-simulation
//! functions, with arguments described relative to what the executor knows at the time of the
//! call ("the current time", "the i-th Real variable", "the state saved second"), so a
//! sequence stays meaningful when the shrinker removes calls before it.
//!
//! Sequences are (de)serialised with serde as TOML: the crash corpus (`fuzz/corpus/fmu/`)
//! holds them as readable files.

use serde::{Deserialize, Serialize};

/// Instances a sequence can hold at once.
pub const SLOTS: u8 = 3;
/// Saved FMU states a sequence can refer to.
pub const STATE_SLOTS: u8 = 4;

/// The component argument of a call.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Comp {
    /// The instance in slot `n` (its last handle, live or freed).
    Slot(u8),
    /// NULL.
    Null,
    /// A value that never was a handle.
    Garbage(u64),
}

/// The instance name passed to `fmi2Instantiate`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Name {
    /// A normal name.
    Plain,
    /// NULL.
    Null,
    /// "".
    Empty,
    /// With `%s%n` in it (a logger that uses it as a format would crash).
    Percent,
    /// Invalid UTF-8.
    NotUtf8,
    /// 64 KiB of text.
    Long,
}

/// The GUID passed to `fmi2Instantiate`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Guid {
    /// The model description's.
    Right,
    /// Another one.
    Wrong,
    /// NULL.
    Null,
    /// The right one with a character changed at the end.
    Truncated,
}

/// The resource location passed to `fmi2Instantiate`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Resources {
    /// `file:///…/resources` (FMPy's form).
    Uri,
    /// The same with a trailing slash.
    UriSlash,
    /// `file://localhost/…`.
    Localhost,
    /// NULL.
    Null,
    /// "".
    Empty,
    /// `file:///nonexistent/…`.
    Missing,
    /// `http://example.invalid/r`.
    Http,
    /// Bad percent-encoding, `%zz%`.
    BadPercent,
    /// Not UTF-8.
    NotUtf8,
}

/// The callback functions passed to `fmi2Instantiate`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Callbacks {
    /// Logger, calloc/free, componentEnvironment set (what FMPy passes).
    Full,
    /// No allocate/free functions (allowed with canNotUseMemoryManagementFunctions).
    NoMemory,
    /// No logger at all.
    NoLogger,
    /// A NULL `functions` pointer.
    NullStruct,
}

/// A value reference argument, resolved against the model description.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Vr {
    /// The i-th variable (modulo the count) of the type the call uses.
    OfType(u16),
    /// The i-th variable of any type (often a type mismatch).
    Any(u16),
    /// A value reference no variable of that type has.
    Unknown(u32),
}

/// Base type of a get/set call.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Ty {
    /// `fmi2GetReal` / `fmi2SetReal`.
    Real,
    /// `fmi2GetInteger` / `fmi2SetInteger`.
    Integer,
    /// `fmi2GetBoolean` / `fmi2SetBoolean`.
    Boolean,
    /// `fmi2GetString` / `fmi2SetString`.
    String,
}

/// A value argument, resolved against the variable it is written to.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Val {
    /// The variable's start value (always acceptable where the variable may be set).
    Start,
    /// A point of [min, max] (or of a typical range), in thousandths.
    InRange(u16),
    /// Just below `min`.
    BelowMin,
    /// Just above `max`.
    AboveMax,
    /// NaN.
    Nan,
    /// +∞.
    Inf,
    /// −∞.
    NegInf,
    /// ±1e308.
    Huge(bool),
    /// 5e-324.
    Tiny,
    /// −0.0.
    NegZero,
    /// A raw integer (Integer: wrapped to i32; Boolean: the fmi2Boolean int as is; Real: as f64).
    Int(i64),
    /// A string argument.
    Text(Text),
}

/// String arguments.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Text {
    /// "".
    Empty,
    /// "mission".
    Word,
    /// 100 kB of text.
    Long,
    /// `%s%n%%`.
    Percent,
    /// Invalid UTF-8.
    NotUtf8,
    /// NULL.
    Null,
}

/// Which argument pointer of a get/set call is NULL (with a non-zero count).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum NullArg {
    /// Neither.
    None,
    /// The value-reference array.
    Vrs,
    /// The value array.
    Values,
}

/// The communication point of `fmi2DoStep`, relative to the instance's current time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum At {
    /// The current time.
    Now,
    /// The current time plus this many multiples of the relative tolerance 1e-9 (scaled by
    /// max(1, |t|)): within ±0.5 must be accepted, beyond ±2 refused.
    Tol(i8),
    /// The current time plus `dt` s.
    Offset(f64),
    /// A raw value (NaN, ±∞, huge).
    Raw(f64),
}

/// The step size of `fmi2DoStep`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Step {
    /// A raw value: 0, negative, NaN, ±∞, tiny, typical, large.
    Raw(f64),
    /// Exactly what is left to the stop time (when one is defined, else 1 ms).
    ToStop,
    /// What is left to the stop time plus this many tolerances (see [`At::Tol`]).
    PastStop(i8),
}

/// A saved-state argument.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StateRef {
    /// The state in slot `n` (its last handle, live, freed or never set: then NULL).
    Slot(u8),
    /// NULL.
    Null,
    /// A value that never was a state.
    Garbage(u64),
}

/// How a serialised state is damaged before `fmi2DeSerializeFMUstate`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Damage {
    /// Left as it is.
    None,
    /// Cut to this fraction (thousandths) of its length.
    Truncate(u16),
    /// XOR the byte at this position (modulo the length) with a mask.
    Flip(u32, u8),
    /// Bytes appended.
    Extend(u8),
    /// Overwrite 8 bytes at this position with an f64 (NaN, ∞, huge: the clock fields).
    Float(u32, f64),
}

/// Which of the five `fmi2Get*Status` functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StatusFn {
    /// `fmi2GetStatus`.
    Status,
    /// `fmi2GetRealStatus`.
    Real,
    /// `fmi2GetIntegerStatus`.
    Integer,
    /// `fmi2GetBooleanStatus`.
    Boolean,
    /// `fmi2GetStringStatus`.
    String,
}

/// One step of a sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Op {
    /// `fmi2GetTypesPlatform` and `fmi2GetVersion`.
    Version,
    /// `fmi2Instantiate` into a slot (an instance already there is freed first).
    Instantiate {
        /// Slot.
        slot: u8,
        /// Instance name.
        name: Name,
        /// fmi2Type (1: co-simulation, 0: model exchange, else garbage).
        kind: i32,
        /// GUID.
        guid: Guid,
        /// Resource location.
        resources: Resources,
        /// Callbacks.
        callbacks: Callbacks,
        /// loggingOn.
        logging_on: bool,
    },
    /// `fmi2FreeInstance`.
    Free {
        /// Component.
        c: Comp,
    },
    /// `fmi2SetDebugLogging(c, on, categories)`: category indices into LogCategories (beyond
    /// the count: an unknown name); `null_array` passes NULL for a non-empty list.
    DebugLogging {
        /// Component.
        c: Comp,
        /// loggingOn.
        on: bool,
        /// Categories.
        categories: Vec<u8>,
        /// NULL array.
        null_array: bool,
    },
    /// `fmi2SetupExperiment`.
    Setup {
        /// Component.
        c: Comp,
        /// Tolerance, if defined.
        tolerance: Option<f64>,
        /// Start time, s.
        start: f64,
        /// Stop time, s, if defined.
        stop: Option<f64>,
    },
    /// `fmi2EnterInitializationMode`.
    Enter {
        /// Component.
        c: Comp,
    },
    /// `fmi2ExitInitializationMode`.
    Exit {
        /// Component.
        c: Comp,
    },
    /// `fmi2Terminate`.
    Terminate {
        /// Component.
        c: Comp,
    },
    /// `fmi2Reset`.
    Reset {
        /// Component.
        c: Comp,
    },
    /// `fmi2Get{Real,Integer,Boolean,String}`.
    Get {
        /// Component.
        c: Comp,
        /// Type.
        ty: Ty,
        /// Value references (empty: a zero-length call).
        vrs: Vec<Vr>,
        /// A NULL argument.
        null: NullArg,
    },
    /// `fmi2Set{Real,Integer,Boolean,String}`.
    Set {
        /// Component.
        c: Comp,
        /// Type.
        ty: Ty,
        /// Value references with their values.
        values: Vec<(Vr, Val)>,
        /// A NULL argument.
        null: NullArg,
    },
    /// `fmi2GetFMUstate(c, &state[slot])`; `null_pointer` passes NULL for the slot's address.
    GetState {
        /// Component.
        c: Comp,
        /// State slot (reused when it holds a state).
        slot: u8,
        /// Pass NULL instead of the slot's address.
        null_pointer: bool,
    },
    /// `fmi2SetFMUstate`.
    SetState {
        /// Component.
        c: Comp,
        /// State.
        state: StateRef,
    },
    /// `fmi2FreeFMUstate(c, &state[slot])`; `null_pointer` passes NULL.
    FreeState {
        /// Component.
        c: Comp,
        /// State slot.
        slot: u8,
        /// Pass NULL instead of the slot's address.
        null_pointer: bool,
    },
    /// `fmi2SerializedFMUstateSize` then `fmi2SerializeFMUstate` with a buffer `size_error`
    /// bytes off the size the FMU asked for (0: right); the bytes are kept for a deserialize.
    Serialize {
        /// Component.
        c: Comp,
        /// State.
        state: StateRef,
        /// Buffer size error, bytes.
        size_error: i8,
        /// Pass NULL for the size / buffer pointer.
        null_pointer: bool,
    },
    /// `fmi2DeSerializeFMUstate` of the bytes serialised last (damaged), into a state slot.
    Deserialize {
        /// Component.
        c: Comp,
        /// Damage done to the bytes first.
        damage: Damage,
        /// State slot to store into (reused when it holds a state).
        slot: u8,
    },
    /// `fmi2GetDirectionalDerivative`, `fmi2SetRealInputDerivatives` or
    /// `fmi2GetRealOutputDerivatives` (which: 0, 1, 2), with valid-looking arguments.
    Derivatives {
        /// Component.
        c: Comp,
        /// Which function.
        which: u8,
    },
    /// `fmi2DoStep`.
    DoStep {
        /// Component.
        c: Comp,
        /// Communication point.
        at: At,
        /// Step size.
        h: Step,
        /// noSetFMUStatePriorToCurrentPoint.
        no_set_prior: bool,
    },
    /// `fmi2CancelStep`.
    Cancel {
        /// Component.
        c: Comp,
    },
    /// One of `fmi2Get*Status` with a status kind (0-3 defined, others garbage).
    Status {
        /// Component.
        c: Comp,
        /// Function.
        which: StatusFn,
        /// fmi2StatusKind.
        kind: i32,
        /// Pass NULL for the value pointer.
        null_out: bool,
    },
    /// Setup (stop time if given), enter and exit initialization: a valid shortcut into
    /// stepping, each call checked.
    Initialize {
        /// Component.
        c: Comp,
        /// Stop time, s.
        stop: Option<f64>,
    },
    /// The same sub-sequence on fresh instances in `threads` threads at once, and once alone:
    /// the statuses and values every call returned must agree bit for bit.
    Threads {
        /// Number of threads (2-4).
        threads: u8,
        /// What each thread runs (slots are per thread).
        ops: Vec<Op>,
    },
}

impl Op {
    /// The component argument, if the call has one.
    pub fn comp(&self) -> Option<Comp> {
        use Op::*;
        match self {
            Free { c }
            | DebugLogging { c, .. }
            | Setup { c, .. }
            | Enter { c }
            | Exit { c }
            | Terminate { c }
            | Reset { c }
            | Get { c, .. }
            | Set { c, .. }
            | GetState { c, .. }
            | SetState { c, .. }
            | FreeState { c, .. }
            | Serialize { c, .. }
            | Deserialize { c, .. }
            | Derivatives { c, .. }
            | DoStep { c, .. }
            | Cancel { c }
            | Status { c, .. }
            | Initialize { c, .. } => Some(*c),
            Version | Instantiate { .. } | Threads { .. } => None,
        }
    }
}

/// A sequence as stored in the corpus.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    /// What the sequence showed (for the reader of the corpus file).
    #[serde(default)]
    pub note: String,
    /// The calls.
    pub ops: Vec<Op>,
}

impl Sequence {
    /// TOML text of the sequence.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot serialise: {e}\n"))
    }

    /// Parses a corpus file.
    pub fn from_toml(text: &str) -> anyhow::Result<Self> {
        Ok(toml::from_str(text)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequences_round_trip_through_toml_with_special_floats() {
        let s = Sequence {
            note: "n".into(),
            ops: vec![
                Op::Initialize {
                    c: Comp::Slot(0),
                    stop: Some(f64::INFINITY),
                },
                Op::DoStep {
                    c: Comp::Slot(0),
                    at: At::Raw(f64::NEG_INFINITY),
                    h: Step::Raw(5e-324),
                    no_set_prior: true,
                },
                Op::Set {
                    c: Comp::Null,
                    ty: Ty::Real,
                    values: vec![(Vr::OfType(2), Val::Huge(false))],
                    null: NullArg::None,
                },
                Op::Threads {
                    threads: 2,
                    ops: vec![Op::Version],
                },
            ],
        };
        let text = s.to_toml();
        let back = Sequence::from_toml(&text).unwrap();
        assert_eq!(format!("{back:?}"), format!("{s:?}"), "{text}");
        let nan = Sequence {
            note: String::new(),
            ops: vec![Op::Setup {
                c: Comp::Slot(1),
                tolerance: None,
                start: f64::NAN,
                stop: None,
            }],
        };
        let back = Sequence::from_toml(&nan.to_toml()).unwrap();
        assert!(matches!(back.ops[0], Op::Setup { start, .. } if start.is_nan()));
    }
}
