//! The C-API crash corpus (`fuzz/corpus/fmu/*.toml`, each a shrunk sequence the fuzzer once
//! failed on) replayed against every shipped FMU, packaged fresh: what `cargo xtask fuzz` and
//! the CI fuzz stage replay before fuzzing, as a plain `cargo test`.

use trrex_fuzz::fmu_api::{self, Subject};

/// (modelIdentifier, crate folder) of every FMU `cargo xtask fmu` packages.
const FMUS: [(&str, &str); 3] = [
    ("trrex_cylinder", "fmu/cylinder"),
    ("trrex", "fmu/trrex"),
    ("tracked", "fmu/tracked"),
];

#[test]
fn the_crash_corpus_passes_on_every_shipped_fmu() {
    let dir = trrex_fuzz::corpus_dir().join("fmu");
    let corpus = fmu_api::corpus(&dir).unwrap();
    assert!(
        corpus.len() >= 5,
        "the corpus in {} is there",
        dir.display()
    );
    let mut failures = Vec::new();
    for (id, crate_dir) in FMUS {
        let subject = Subject::open(&trrex_e2e::packaged_fmu(id, crate_dir)).unwrap();
        for f in fmu_api::replay_corpus(&subject, &dir).unwrap() {
            failures.push(format!("{id}: {f}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_read_refused_in_silence_is_asked_why() {
    // trrex.fmu, logging off, a geometry fmi2ExitInitializationMode refuses: fmi2GetReal(x) is
    // refused without a message. The harness asks again with logStatusError on and accepts the
    // refusal for the reason logged then (the oracle once failed this sequence).
    let subject = Subject::open(&trrex_e2e::packaged_fmu("trrex", "fmu/trrex")).unwrap();
    let path = trrex_fuzz::corpus_dir().join("fmu/silent-refusal-asked-why.toml");
    let seq = fmu_api::Sequence::from_toml(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let target = subject.target(fmu_api::REPLAY_SIM_BUDGET);
    let stats = fmu_api::check(&target, &seq.ops).unwrap_or_else(|v| panic!("{v}"));
    let get = stats
        .calls
        .get("fmi2GetReal")
        .expect("fmi2GetReal was called");
    assert_eq!(get[3], 1, "the one read was refused (statuses {get:?})");
    assert_eq!(
        stats.calls.get("fmi2ExitInitializationMode").map(|c| c[3]),
        Some(1),
        "fmi2ExitInitializationMode refused the geometry"
    );
}
