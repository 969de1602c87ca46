//! Minimal regression tests for what the importer fuzzer (`trrex-fuzz importer`, see
//! docs/RELIABILITY.md) found, one per finding, on the small integrator FMU of `support/`.

mod support;

use support::*;
use trrex::fmi::instance::Fmu;

/// Found by the importer fuzzer: an FMU whose library was cut short (a damaged download, a
/// zip written by a tool that crashed) killed the process with SIGBUS when `dlopen` touched
/// the pages beyond the end of the file. It is refused before loading, naming the FMU.
#[test]
fn a_truncated_library_is_refused_not_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let bytes = std::fs::read(&so).unwrap();
    std::fs::write(&so, &bytes[..bytes.len() / 3]).unwrap();
    let fmu = dir.path().join("cut.fmu");
    write_zip(&fmu, &integrator_entries(&so, INTEGRATOR_XML));
    let e = Fmu::open(&fmu)
        .err()
        .expect("a truncated library must be refused");
    let text = e.to_string();
    assert!(text.contains("truncated"), "{text}");
    assert!(text.starts_with(&fmu.display().to_string()), "{text}");
    assert!(text.contains("binaries/linux64/integrator.so"), "{text}");
    assert!(
        !text.contains("trrex-fmu-"),
        "names the deleted temporary folder: {text}"
    );
}

/// Found by the importer fuzzer: refusals of an entry, of the model description or of a
/// symbol did not say which FMU they were about; every one now starts with the FMU's path.
#[test]
fn every_refusal_names_the_fmu_file() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let mut with_link = integrator_entries(&so, INTEGRATOR_XML);
    with_link.push(Entry::Symlink("resources/up".into(), "../..".into()));
    let bad_xml = integrator_entries(&so, &INTEGRATOR_XML.replace("fmiVersion=\"2.0\"", ""));
    let lacking = build_integrator_so(dir.path(), &["OMIT_DIRECTIONAL_DERIVATIVE"]);
    let cases = [
        ("link.fmu", with_link, "symbolic links"),
        ("xml.fmu", bad_xml, "modelDescription.xml"),
        (
            "symbol.fmu",
            integrator_entries(&lacking, INTEGRATOR_XML),
            "fmi2GetDirectionalDerivative",
        ),
    ];
    for (name, entries, what) in cases {
        let fmu = dir.path().join(name);
        write_zip(&fmu, &entries);
        let text = Fmu::open(&fmu).err().expect("refused").to_string();
        assert!(text.starts_with(&fmu.display().to_string()), "{text}");
        assert!(text.contains(what), "{text}");
    }
}

/// Found by the script fuzzer: a value from `fn parameters()` that the FMU refused (a
/// misspelt name, a value out of range) was reported with the variable but without the
/// script, so the user was not told where to look. It is now `file:line:col: parameters(): …`
/// at the script's `fn parameters()`.
#[test]
fn a_refused_parameter_is_reported_at_fn_parameters() {
    use trrex::error::MasterError;
    use trrex::script::{Limits, Mission};
    let src = "fn on_step(sim) {}\n\n  fn parameters() { #{ Crr: 0.0175, nope: 1 } }\n";
    let mut m = Mission::from_source("mission.rhai", src, Limits::default()).unwrap();
    let mut set = Vec::new();
    let e = m
        .apply_parameters(|n, v| {
            if n == "nope" {
                return Err(MasterError::Config(format!("no variable '{n}'")));
            }
            set.push((n.to_string(), v.to_string()));
            Ok(())
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("mission.rhai:3:3: parameters(): "), "{e}");
    assert!(e.contains("no variable 'nope'"), "{e}");
    assert_eq!(set, [("Crr".to_string(), "0.0175".to_string())]);
}
