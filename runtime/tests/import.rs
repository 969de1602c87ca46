//! Malformed and hostile FMUs: each gets a clear error naming the problem, and nothing crashes.

mod support;

use std::path::Path;

use support::*;
use trrex::error::FmuError;
use trrex::fmi::archive::{ExtractedFmu, Limits};
use trrex::fmi::instance::{Fmu, Instance};
use trrex::fmi::model_description::{Causality, ModelDescription, Value, VarType, Variability};

fn open_err(path: &Path) -> String {
    match Fmu::open(path) {
        Ok(_) => panic!("{} opened although it is broken", path.display()),
        Err(e) => e.to_string(),
    }
}

fn fmu_with(dir: &Path, name: &str, entries: &[Entry]) -> std::path::PathBuf {
    let p = dir.join(name);
    write_zip(&p, entries);
    p
}

#[test]
fn good_fmu_opens_and_its_description_is_typed() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = Fmu::open(&integrator_fmu(dir.path())).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.model_name, "integrator");
    assert_eq!(md.guid, INTEGRATOR_GUID);
    assert_eq!(md.co_simulation.model_identifier, "integrator");
    assert!(md.co_simulation.can_get_and_set_fmu_state);
    assert!(md.co_simulation.can_handle_variable_communication_step_size);
    assert!(!md.co_simulation.can_serialize_fmu_state);
    assert_eq!(md.default_experiment.stop_time, Some(2.0));
    assert_eq!(md.default_experiment.step_size, Some(0.1));
    assert_eq!(md.variables.len(), 10);
    let k = md.variable("k").unwrap();
    assert_eq!(
        (k.causality, k.variability),
        (Causality::Parameter, Variability::Tunable)
    );
    assert_eq!(
        (k.start.clone(), k.min, k.max),
        (Some(Value::Real(1.0)), Some(-100.0), Some(100.0))
    );
    let label = md.variable("label").unwrap();
    assert_eq!(label.ty, VarType::String);
    assert_eq!(label.start, Some(Value::String("none".into())));
    // Unit inherited from the declared type.
    let angle = md.variable("angle").unwrap();
    assert_eq!(angle.unit.as_deref(), Some("rad"));
    assert_eq!(angle.display_unit.as_deref(), Some("deg"));
    assert_eq!(md.unit("rad").unwrap().display_units[0].name, "deg");
    assert_eq!(md.log_categories[0].name, "logAll");
    assert_eq!(
        md.outputs().map(|v| v.name.as_str()).collect::<Vec<_>>(),
        ["y", "steps", "positive"]
    );
    assert_eq!(md.model_structure.outputs[0].dependencies, Some(vec![]));
    assert_eq!(md.model_structure.outputs[1].dependencies, None);
    assert_eq!(fmu.api().version(), "2.0");
    assert_eq!(fmu.api().types_platform(), "default");
    assert!(fmu.resource_location().starts_with("file:///"));
    assert!(!fmu.resource_location().ends_with('/'));
}

#[test]
fn extraction_directory_is_removed_on_drop() {
    let dir = tempfile::tempdir().unwrap();
    let path = integrator_fmu(dir.path());
    let root = {
        let fmu = Fmu::open(&path).unwrap();
        let root = fmu.files().root().to_path_buf();
        assert!(root.join("resources/readme.txt").is_file());
        let _inst = Instance::instantiate(&fmu, "a", false).unwrap();
        root
    };
    assert!(!root.exists(), "{} left behind", root.display());
}

#[test]
fn not_a_zip() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("junk.fmu");
    std::fs::write(&p, b"this is not a zip file at all").unwrap();
    let e = open_err(&p);
    assert!(e.contains("not a valid FMU archive"), "{e}");
    let e = open_err(&dir.path().join("missing.fmu"));
    assert!(e.contains("missing.fmu"), "{e}");
}

#[test]
fn missing_model_description() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let mut entries = integrator_entries(&so, INTEGRATOR_XML);
    entries.remove(0);
    let e = open_err(&fmu_with(dir.path(), "noxml.fmu", &entries));
    assert!(
        e.contains("modelDescription.xml") && e.contains("missing"),
        "{e}"
    );
}

#[test]
fn zip_entry_escaping_with_dotdot() {
    let dir = tempfile::tempdir().unwrap();
    let inner = dir.path().join("inner");
    std::fs::create_dir(&inner).unwrap();
    let p = fmu_with(
        &inner,
        "evil.fmu",
        &[Entry::File("../evil".into(), b"x".to_vec())],
    );
    let e = ExtractedFmu::open(&p).unwrap_err().to_string();
    assert!(e.contains("'../evil'") && e.contains(".."), "{e}");
    assert!(!dir.path().join("evil").exists());
    let p = fmu_with(
        &inner,
        "evil2.fmu",
        &[Entry::File("resources/../../evil".into(), b"x".to_vec())],
    );
    let e = ExtractedFmu::open(&p).unwrap_err().to_string();
    assert!(e.contains("resources/../../evil"), "{e}");
}

#[test]
fn absolute_path_entry() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("abs-target");
    let name = target.to_string_lossy().into_owned();
    let p = fmu_with(
        dir.path(),
        "abs.fmu",
        &[Entry::File(name.clone(), b"x".to_vec())],
    );
    let e = ExtractedFmu::open(&p).unwrap_err().to_string();
    assert!(e.contains(&name) && e.contains("absolute"), "{e}");
    assert!(!target.exists());
}

#[test]
fn symlink_entry() {
    let dir = tempfile::tempdir().unwrap();
    let p = fmu_with(
        dir.path(),
        "link.fmu",
        &[
            Entry::File(
                "modelDescription.xml".into(),
                INTEGRATOR_XML.as_bytes().to_vec(),
            ),
            Entry::Symlink("resources/passwd".into(), "/etc/passwd".into()),
        ],
    );
    let e = ExtractedFmu::open(&p).unwrap_err().to_string();
    assert!(
        e.contains("resources/passwd") && e.contains("symbolic link"),
        "{e}"
    );
}

#[test]
fn backslash_entry() {
    let dir = tempfile::tempdir().unwrap();
    let p = fmu_with(
        dir.path(),
        "bs.fmu",
        &[Entry::File("binaries\\linux64\\x.so".into(), b"x".to_vec())],
    );
    let e = ExtractedFmu::open(&p).unwrap_err().to_string();
    assert!(e.contains("backslash"), "{e}");
}

#[test]
fn oversized_entry_and_total_and_count() {
    let dir = tempfile::tempdir().unwrap();
    let p = fmu_with(
        dir.path(),
        "big.fmu",
        &[
            Entry::File("resources/a.bin".into(), vec![0u8; 6000]),
            Entry::File("resources/b.bin".into(), vec![0u8; 6000]),
        ],
    );
    let small = Limits {
        max_entries: 10,
        max_entry_bytes: 5000,
        max_total_bytes: 1 << 20,
    };
    let e = ExtractedFmu::open_with_limits(&p, small)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("resources/a.bin") && e.contains("5000 bytes per entry"),
        "{e}"
    );
    let total = Limits {
        max_entries: 10,
        max_entry_bytes: 10_000,
        max_total_bytes: 10_000,
    };
    let e = ExtractedFmu::open_with_limits(&p, total)
        .unwrap_err()
        .to_string();
    assert!(e.contains("resources/b.bin") && e.contains("10000"), "{e}");
    let few = Limits {
        max_entries: 1,
        max_entry_bytes: 10_000,
        max_total_bytes: 1 << 20,
    };
    let e = ExtractedFmu::open_with_limits(&p, few)
        .unwrap_err()
        .to_string();
    assert!(e.contains("2 entries"), "{e}");
    assert!(ExtractedFmu::open_with_limits(&p, Limits::default()).is_ok());
}

#[test]
fn duplicate_entry_cannot_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let mut entries = vec![Entry::File("resources/a.txt".into(), b"1".to_vec())];
    entries.push(Entry::File("resources/./a.txt".into(), b"2".to_vec()));
    let p = fmu_with(dir.path(), "dup.fmu", &entries);
    assert!(ExtractedFmu::open(&p).is_err());
}

fn xml_err(xml: &str) -> String {
    match ModelDescription::parse(xml) {
        Ok(_) => panic!("accepted broken XML"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn wrong_fmi_version_and_missing_cosimulation() {
    let e = xml_err(&INTEGRATOR_XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\""));
    assert!(e.contains("fmiVersion is '3.0'"), "{e}");
    let start = INTEGRATOR_XML.find("<CoSimulation").unwrap();
    let end = INTEGRATOR_XML[start..].find("/>").unwrap() + start + 2;
    let no_cs = format!("{}{}", &INTEGRATOR_XML[..start], &INTEGRATOR_XML[end..]);
    let e = xml_err(&no_cs);
    assert!(e.contains("no <CoSimulation>"), "{e}");
}

#[test]
fn broken_xml_gets_a_clear_error() {
    assert!(xml_err("<notAnFmu/>").contains("fmiModelDescription"));
    assert!(xml_err("<fmiModelDescription fmiVersion=\"2.0\"").contains("invalid XML"));
    let e = xml_err(&INTEGRATOR_XML.replace("<Real start=\"1\" min", "<Real start=\"one\" min"));
    assert!(e.contains("variable 'k'") && e.contains("'one'"), "{e}");
    let e = xml_err(&INTEGRATOR_XML.replace("name=\"max_step\"", "name=\"k\""));
    assert!(e.contains("'k' is used twice"), "{e}");
    let e = xml_err(&INTEGRATOR_XML.replace(
        "<Unknown index=\"7\"/></Outputs>",
        "<Unknown index=\"70\"/></Outputs>",
    ));
    assert!(e.contains("index 70"), "{e}");
    let e = xml_err(&INTEGRATOR_XML.replace("<Integer/>", ""));
    assert!(e.contains("'steps' has no type element"), "{e}");
}

#[test]
fn wrong_guid_is_refused_by_the_fmu_with_its_log() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let xml = INTEGRATOR_XML.replace(INTEGRATOR_GUID, "{00000000-0000-0000-0000-000000000000}");
    let p = fmu_with(dir.path(), "guid.fmu", &integrator_entries(&so, &xml));
    let fmu = Fmu::open(&p).unwrap();
    let e = Instance::instantiate(&fmu, "inst", false)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("fmi2Instantiate of 'inst' failed") && e.contains("wrong GUID"),
        "{e}"
    );
}

#[test]
fn missing_symbol_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &["OMIT_DIRECTIONAL_DERIVATIVE"]);
    let p = fmu_with(
        dir.path(),
        "sym.fmu",
        &integrator_entries(&so, INTEGRATOR_XML),
    );
    let e = open_err(&p);
    assert!(e.contains("'fmi2GetDirectionalDerivative'"), "{e}");
    assert!(matches!(
        Fmu::open(&p).map_err(FmuError::into_inner),
        Err(FmuError::MissingSymbol { .. })
    ));
}

#[test]
fn missing_or_bad_binary() {
    let dir = tempfile::tempdir().unwrap();
    let p = fmu_with(
        dir.path(),
        "nobin.fmu",
        &[Entry::File(
            "modelDescription.xml".into(),
            INTEGRATOR_XML.as_bytes().to_vec(),
        )],
    );
    let e = open_err(&p);
    assert!(e.contains("binaries/linux64/integrator.so"), "{e}");
    let p = fmu_with(
        dir.path(),
        "badbin.fmu",
        &[
            Entry::File(
                "modelDescription.xml".into(),
                INTEGRATOR_XML.as_bytes().to_vec(),
            ),
            Entry::File(
                "binaries/linux64/integrator.so".into(),
                b"\x7fELF garbage".to_vec(),
            ),
        ],
    );
    let e = open_err(&p);
    assert!(e.contains("cannot load FMU binary"), "{e}");
}

#[test]
fn an_fmu_instantiable_once_per_process_gets_one_instance_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let so = build_integrator_so(dir.path(), &[]);
    let xml = INTEGRATOR_XML.replace(
        "<CoSimulation modelIdentifier=\"integrator\"",
        "<CoSimulation modelIdentifier=\"integrator\" canBeInstantiatedOnlyOncePerProcess=\"true\"",
    );
    let path = fmu_with(dir.path(), "once.fmu", &integrator_entries(&so, &xml));
    let fmu = Fmu::open(&path).unwrap();
    assert!(
        fmu.model_description()
            .co_simulation
            .can_be_instantiated_only_once_per_process
    );
    let first = Instance::instantiate(&fmu, "first", false).unwrap();
    // A second extraction of the same FMU is the same FMU (same GUID).
    let again = Fmu::open(&path).unwrap();
    for f in [&fmu, &again] {
        let e = Instance::instantiate(f, "second", false)
            .err()
            .expect("a second instance in the same process");
        let e = e.to_string();
        assert!(
            e.contains("canBeInstantiatedOnlyOncePerProcess") && e.contains("'first'"),
            "{e}"
        );
    }
    drop(first);
    let second = Instance::instantiate(&again, "second", false).expect("the first is gone");
    drop(second);
    // Without the flag, any number of instances.
    let plain = Fmu::open(&integrator_fmu(dir.path())).unwrap();
    let (a, b) = (
        Instance::instantiate(&plain, "a", false).unwrap(),
        Instance::instantiate(&plain, "b", false).unwrap(),
    );
    drop((a, b));
}
