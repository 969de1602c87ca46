//! Random sequences (proptest strategies), weighted so that most sequences get an instance
//! through initialization into stepping, where most of the state table lives, while every
//! function, every odd argument and every state is still reached often.

use proptest::prelude::*;
use proptest::sample::select;

use super::ops::*;

/// Step sizes tried: zero, negative, not finite, tiny, typical, large.
const STEPS: &[f64] = &[
    1e-3,
    1e-2,
    0.1,
    0.25,
    1e-6,
    0.0,
    -0.0,
    -1e-3,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    5e-324,
    1e-12,
    2.0,
    1e6,
    1e300,
    f64::MAX,
];

/// Start and stop times tried by `fmi2SetupExperiment`.
const TIMES: &[f64] = &[
    0.0,
    1.0,
    -5.0,
    0.3,
    1e9,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e300,
];

/// Communication points off the current time.
const RAW_POINTS: &[f64] = &[f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0, 1e300];

/// Tolerances.
const TOLERANCES: &[f64] = &[1e-6, 0.0, -1.0, f64::NAN, f64::INFINITY];

fn comp() -> impl Strategy<Value = Comp> {
    prop_oneof![
        20 => (0..SLOTS).prop_map(Comp::Slot),
        1 => Just(Comp::Null),
        1 => select(vec![0x1234u64, u64::MAX, 1, 0x7fff_0000_0001]).prop_map(Comp::Garbage),
    ]
}

/// Mostly slot 0: one instance goes deep, the others keep it company.
fn main_comp() -> impl Strategy<Value = Comp> {
    prop_oneof![6 => Just(Comp::Slot(0)), 1 => comp()]
}

fn state_ref() -> impl Strategy<Value = StateRef> {
    prop_oneof![
        12 => (0..STATE_SLOTS).prop_map(StateRef::Slot),
        1 => Just(StateRef::Null),
        1 => select(vec![0x55u64, u64::MAX]).prop_map(StateRef::Garbage),
    ]
}

fn instantiate(valid: bool) -> BoxedStrategy<Op> {
    if valid {
        return (0..SLOTS, any::<bool>())
            .prop_map(|(slot, logging_on)| Op::Instantiate {
                slot,
                name: Name::Plain,
                kind: 1,
                guid: Guid::Right,
                resources: Resources::Uri,
                callbacks: Callbacks::Full,
                logging_on,
            })
            .boxed();
    }
    (
        0..SLOTS,
        prop_oneof![
            12 => Just(Name::Plain),
            1 => select(vec![Name::Null, Name::Empty, Name::Percent, Name::NotUtf8, Name::Long]),
        ],
        prop_oneof![12 => Just(1), 1 => select(vec![0, 2, -1, 77])],
        prop_oneof![
            12 => Just(Guid::Right),
            1 => select(vec![Guid::Wrong, Guid::Null, Guid::Truncated]),
        ],
        prop_oneof![
            8 => Just(Resources::Uri),
            1 => select(vec![
                Resources::UriSlash,
                Resources::Localhost,
                Resources::Null,
                Resources::Empty,
                Resources::Missing,
                Resources::Http,
                Resources::BadPercent,
                Resources::NotUtf8,
            ]),
        ],
        prop_oneof![
            8 => Just(Callbacks::Full),
            1 => select(vec![Callbacks::NoMemory, Callbacks::NoLogger, Callbacks::NullStruct]),
        ],
        any::<bool>(),
    )
        .prop_map(
            |(slot, name, kind, guid, resources, callbacks, logging_on)| Op::Instantiate {
                slot,
                name,
                kind,
                guid,
                resources,
                callbacks,
                logging_on,
            },
        )
        .boxed()
}

fn vr() -> impl Strategy<Value = Vr> {
    prop_oneof![
        12 => any::<u16>().prop_map(Vr::OfType),
        2 => any::<u16>().prop_map(Vr::Any),
        1 => select(vec![u32::MAX, 100_000, 9999]).prop_map(Vr::Unknown),
    ]
}

fn ty() -> impl Strategy<Value = Ty> {
    prop_oneof![8 => Just(Ty::Real), 3 => Just(Ty::Integer), 3 => Just(Ty::Boolean), 1 => Just(Ty::String)]
}

fn text() -> impl Strategy<Value = Text> {
    select(vec![
        Text::Empty,
        Text::Word,
        Text::Long,
        Text::Percent,
        Text::NotUtf8,
        Text::Null,
    ])
}

fn val() -> impl Strategy<Value = Val> {
    prop_oneof![
        8 => Just(Val::Start),
        8 => (0u16..=1000).prop_map(Val::InRange),
        1 => Just(Val::BelowMin),
        1 => Just(Val::AboveMax),
        1 => Just(Val::Nan),
        1 => Just(Val::Inf),
        1 => Just(Val::NegInf),
        1 => any::<bool>().prop_map(Val::Huge),
        1 => Just(Val::Tiny),
        1 => Just(Val::NegZero),
        2 => select(vec![0i64, 1, 2, -1, 3, i32::MAX as i64, i32::MIN as i64, 1 << 40])
            .prop_map(Val::Int),
        1 => text().prop_map(Val::Text),
    ]
}

fn null_arg() -> impl Strategy<Value = NullArg> {
    prop_oneof![20 => Just(NullArg::None), 1 => Just(NullArg::Vrs), 1 => Just(NullArg::Values)]
}

fn at() -> impl Strategy<Value = At> {
    prop_oneof![
        30 => Just(At::Now),
        2 => (-3i8..=3).prop_map(At::Tol),
        1 => select(vec![0.1, -0.1, 1e-6, -1e-6, 1.0]).prop_map(At::Offset),
        1 => select(RAW_POINTS.to_vec()).prop_map(At::Raw),
    ]
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        12 => select(STEPS[..4].to_vec()).prop_map(Step::Raw),
        3 => select(STEPS[4..].to_vec()).prop_map(Step::Raw),
        1 => Just(Step::ToStop),
        1 => (-3i8..=3).prop_map(Step::PastStop),
    ]
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        4 => Just(Damage::None),
        1 => (0u16..1000).prop_map(Damage::Truncate),
        2 => (any::<u32>(), 1u8..=255).prop_map(|(at, mask)| Damage::Flip(at, mask)),
        1 => (1u8..16).prop_map(Damage::Extend),
        2 => (
            any::<u32>(),
            select(vec![f64::NAN, f64::INFINITY, -1e300, 1e300, -1.0, 0.0])
        )
            .prop_map(|(at, x)| Damage::Float(at, x)),
    ]
}

fn opt_time() -> impl Strategy<Value = Option<f64>> {
    prop_oneof![
        3 => Just(None),
        3 => select(vec![1.0, 0.5, 10.0, 0.3]).prop_map(Some),
        1 => select(TIMES.to_vec()).prop_map(Some),
    ]
}

/// One call (no `Threads` when `nested`).
fn op(nested: bool) -> BoxedStrategy<Op> {
    let mut arms: Vec<(u32, BoxedStrategy<Op>)> = vec![
        (1, Just(Op::Version).boxed()),
        (3, instantiate(false)),
        (2, comp().prop_map(|c| Op::Free { c }).boxed()),
        (
            1,
            (
                main_comp(),
                any::<bool>(),
                proptest::collection::vec(0u8..8, 0..3),
                proptest::bool::weighted(0.1),
            )
                .prop_map(|(c, on, categories, null_array)| Op::DebugLogging {
                    c,
                    on,
                    categories,
                    null_array,
                })
                .boxed(),
        ),
        (
            3,
            (
                main_comp(),
                prop_oneof![4 => Just(None), 1 => select(TOLERANCES.to_vec()).prop_map(Some)],
                prop_oneof![6 => Just(0.0), 1 => select(TIMES.to_vec())],
                opt_time(),
            )
                .prop_map(|(c, tolerance, start, stop)| Op::Setup {
                    c,
                    tolerance,
                    start,
                    stop,
                })
                .boxed(),
        ),
        (3, main_comp().prop_map(|c| Op::Enter { c }).boxed()),
        (3, main_comp().prop_map(|c| Op::Exit { c }).boxed()),
        (2, main_comp().prop_map(|c| Op::Terminate { c }).boxed()),
        (2, main_comp().prop_map(|c| Op::Reset { c }).boxed()),
        (
            12,
            (
                main_comp(),
                ty(),
                proptest::collection::vec(vr(), 0..5),
                null_arg(),
            )
                .prop_map(|(c, ty, vrs, null)| Op::Get { c, ty, vrs, null })
                .boxed(),
        ),
        (
            12,
            (
                main_comp(),
                ty(),
                proptest::collection::vec((vr(), val()), 0..4),
                null_arg(),
            )
                .prop_map(|(c, ty, values, null)| Op::Set {
                    c,
                    ty,
                    values,
                    null,
                })
                .boxed(),
        ),
        (
            4,
            (main_comp(), 0..STATE_SLOTS, proptest::bool::weighted(0.05))
                .prop_map(|(c, slot, null_pointer)| Op::GetState {
                    c,
                    slot,
                    null_pointer,
                })
                .boxed(),
        ),
        (
            4,
            (main_comp(), state_ref())
                .prop_map(|(c, state)| Op::SetState { c, state })
                .boxed(),
        ),
        (
            2,
            (main_comp(), 0..STATE_SLOTS, proptest::bool::weighted(0.1))
                .prop_map(|(c, slot, null_pointer)| Op::FreeState {
                    c,
                    slot,
                    null_pointer,
                })
                .boxed(),
        ),
        (
            2,
            (
                main_comp(),
                state_ref(),
                prop_oneof![6 => Just(0i8), 1 => select(vec![-1i8, 1, -100, 100])],
                proptest::bool::weighted(0.05),
            )
                .prop_map(|(c, state, size_error, null_pointer)| Op::Serialize {
                    c,
                    state,
                    size_error,
                    null_pointer,
                })
                .boxed(),
        ),
        (
            2,
            (comp(), damage(), 0..STATE_SLOTS)
                .prop_map(|(c, damage, slot)| Op::Deserialize { c, damage, slot })
                .boxed(),
        ),
        (
            1,
            (main_comp(), 0u8..3)
                .prop_map(|(c, which)| Op::Derivatives { c, which })
                .boxed(),
        ),
        (
            24,
            (main_comp(), at(), step(), proptest::bool::weighted(0.8))
                .prop_map(|(c, at, h, no_set_prior)| Op::DoStep {
                    c,
                    at,
                    h,
                    no_set_prior,
                })
                .boxed(),
        ),
        (1, main_comp().prop_map(|c| Op::Cancel { c }).boxed()),
        (
            3,
            (
                main_comp(),
                select(vec![
                    StatusFn::Status,
                    StatusFn::Real,
                    StatusFn::Integer,
                    StatusFn::Boolean,
                    StatusFn::String,
                ]),
                prop_oneof![8 => 0i32..4, 1 => select(vec![-1, 4, 1000])],
                proptest::bool::weighted(0.05),
            )
                .prop_map(|(c, which, kind, null_out)| Op::Status {
                    c,
                    which,
                    kind,
                    null_out,
                })
                .boxed(),
        ),
        (
            5,
            (main_comp(), opt_time())
                .prop_map(|(c, stop)| Op::Initialize { c, stop })
                .boxed(),
        ),
    ];
    if !nested {
        arms.push((
            1,
            (2u8..=4, sequence_body(true, 12))
                .prop_map(|(threads, ops)| Op::Threads { threads, ops })
                .boxed(),
        ));
    }
    proptest::strategy::Union::new_weighted(arms).boxed()
}

/// A valid instantiation of slot 0 (nine times in ten), then up to `len` calls.
fn sequence_body(nested: bool, len: usize) -> BoxedStrategy<Vec<Op>> {
    (
        proptest::bool::weighted(0.9),
        instantiate(true),
        proptest::collection::vec(op(nested), 0..len),
    )
        .prop_map(|(lead, first, mut rest)| {
            if lead {
                let first = match first {
                    Op::Instantiate { logging_on, .. } => Op::Instantiate {
                        slot: 0,
                        name: Name::Plain,
                        kind: 1,
                        guid: Guid::Right,
                        resources: Resources::Uri,
                        callbacks: Callbacks::Full,
                        logging_on,
                    },
                    other => other,
                };
                rest.insert(0, first);
            }
            rest
        })
        .boxed()
}

/// The strategy of whole sequences: up to 48 calls.
pub fn sequence() -> BoxedStrategy<Vec<Op>> {
    sequence_body(false, 48)
}
