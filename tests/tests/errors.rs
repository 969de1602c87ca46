//! End to end: what a user sees when something is wrong. Every case must end with one clear
//! `trrex: error: …` line and exit code 1: no panic, no crash by a signal, and for failures
//! during the run, the CSV written so far readable.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Output;

use trrex_e2e::{cylinder_fmu, output, scratch, text, trrex, Table};

/// Asserts a clean failure whose message contains every one of `needles`.
fn assert_clean_failure(out: &Output, needles: &[&str]) {
    let all = text(out);
    assert_eq!(out.status.code(), Some(1), "expected exit code 1: {all}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("trrex: error:"), "{all}");
    assert!(!err.contains("panicked"), "{all}");
    for n in needles {
        assert!(err.contains(n), "missing '{n}' in: {all}");
    }
}

/// Runs `script` (text) on the cylinder FMU; returns the output and the CSV path.
fn run_script(name: &str, script: &str, stop: &str) -> (Output, PathBuf) {
    let dir = scratch(&format!("errors_{name}"));
    let path = dir.join(format!("{name}.rhai"));
    std::fs::write(&path, script).unwrap();
    let csv = dir.join("out.csv");
    let out = output(
        trrex()
            .arg("run")
            .arg(&path)
            .arg("--fmu")
            .arg(cylinder_fmu())
            .args(["--stop-time", stop, "--step", "0.01"])
            .arg("--out")
            .arg(&csv),
    );
    (out, csv)
}

#[test]
fn syntax_error_names_file_line_and_column() {
    let (out, _) = run_script("syntax", "fn on_step(sim) {\n    let a = (1 + ;\n}\n", "1");
    assert_clean_failure(&out, &["syntax.rhai:2:"]);
}

#[test]
fn misspelt_script_variable_is_a_compile_error_with_position() {
    let src =
        "fn on_step(sim) {\n    let theta = sim.get(\"theta\");\n    let a = thetta * 2.0;\n}\n";
    let (out, _) = run_script("unknown_var", src, "1");
    assert_clean_failure(&out, &["unknown_var.rhai:3:13: unknown variable 'thetta'"]);
}

#[test]
fn misspelt_fmu_variable_lists_close_matches() {
    let src = "fn on_step(sim) {\n    let a = sim.get(\"omegaa\");\n}\n";
    let (out, csv) = run_script("unknown_fmu_var", src, "1");
    assert_clean_failure(
        &out,
        &[
            "unknown_fmu_var.rhai:2:",
            "unknown FMU variable 'omegaa'",
            "omega",
        ],
    );
    assert!(Table::read(&csv).is_ok(), "CSV so far must stay readable");
}

#[test]
fn endless_loop_is_stopped_and_results_so_far_kept() {
    let src = "fn on_step(sim) {\n    if sim.after(1.0) {\n        let n = 0;\n        while true { n += 1; }\n    }\n}\n";
    let (out, csv) = run_script("endless", src, "5");
    assert_clean_failure(&out, &["endless.rhai:1:1:", "on_step at t = 1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("operation limit") || err.contains("wall-time limit"),
        "{err}"
    );
    let t = Table::read(&csv).expect("CSV written up to the failure is readable");
    let last = *t.col("time").last().unwrap();
    assert!(
        (0.99..1.001).contains(&last),
        "rows up to t = 1 s, last at {last}"
    );
}

#[test]
fn runtime_error_in_script_keeps_results() {
    let src =
        "fn on_step(sim) {\n    if sim.time > 0.5 {\n        throw \"abort mission\";\n    }\n}\n";
    let (out, csv) = run_script("throws", src, "2");
    assert_clean_failure(&out, &["throws.rhai:3:", "abort mission"]);
    let last = *Table::read(&csv).unwrap().col("time").last().unwrap();
    assert!((0.5..0.52).contains(&last), "last row at {last}");
}

/// The entries of the packaged cylinder FMU.
fn cylinder_entries() -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(cylinder_fmu()).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    (0..zip.len())
        .filter_map(|i| {
            let mut e = zip.by_index(i).unwrap();
            if e.is_dir() {
                return None;
            }
            let mut data = Vec::new();
            e.read_to_end(&mut data).unwrap();
            Some((e.name().unwrap().to_string(), data))
        })
        .collect()
}

fn write_fmu(path: &Path, entries: &[(String, Vec<u8>)]) {
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    // Stored, not deflated: compressing the 2 MB library in a debug build takes seconds.
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
}

/// `trrex simulate` on a broken copy of the cylinder FMU.
fn simulate_broken(name: &str, edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>)) -> Output {
    let dir = scratch(&format!("broken_{name}"));
    let mut entries = cylinder_entries();
    edit(&mut entries);
    let fmu = dir.join(format!("{name}.fmu"));
    write_fmu(&fmu, &entries);
    output(
        trrex()
            .arg("simulate")
            .arg(&fmu)
            .args(["--stop-time", "0.1"])
            .arg("--out")
            .arg(dir.join("out.csv")),
    )
}

#[test]
fn fmu_without_model_description_is_refused() {
    let out = simulate_broken("no_xml", |e| e.retain(|(n, _)| n != "modelDescription.xml"));
    assert_clean_failure(&out, &["modelDescription.xml"]);
}

#[test]
fn fmu_with_wrong_guid_is_refused_by_the_binary() {
    let out = simulate_broken("wrong_guid", |entries| {
        let (_, xml) = entries
            .iter_mut()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap();
        let text = String::from_utf8(xml.clone()).unwrap();
        let start = text.find("guid=\"").unwrap() + 6;
        let end = start + text[start..].find('"').unwrap();
        let forged = format!(
            "{}{{00000000-0000-0000-0000-000000000000}}{}",
            &text[..start],
            &text[end..]
        );
        *xml = forged.into_bytes();
    });
    assert_clean_failure(&out, &["fmi2Instantiate"]);
}

#[test]
fn fmu_entry_escaping_the_extraction_folder_is_refused() {
    let dir = scratch("broken_escape_probe");
    let victim = dir.join("escaped.txt");
    let out = simulate_broken("escape", |e| {
        e.push(("../../escaped.txt".into(), b"outside".to_vec()));
        e.push((
            format!("../../../{}", victim.display()),
            b"outside".to_vec(),
        ));
    });
    assert_clean_failure(&out, &["escaped.txt"]);
    assert!(
        !victim.exists(),
        "an entry was written outside the FMU folder"
    );
}

#[test]
fn fmu_binary_without_the_fmi_functions_is_refused() {
    let dir = scratch("broken_symbols_build");
    let src = dir.join("empty.c");
    std::fs::write(&src, "int trrex_not_an_fmu = 1;\n").unwrap();
    let so = dir.join("empty.so");
    let status = std::process::Command::new("cc")
        .args(["-shared", "-fPIC", "-o"])
        .arg(&so)
        .arg(&src)
        .status()
        .expect("a C compiler (cc) is needed for this test");
    assert!(status.success());
    let lib = std::fs::read(&so).unwrap();
    let out = simulate_broken("no_symbols", |e| {
        for (name, data) in e.iter_mut() {
            if name.ends_with(".so") {
                *data = lib.clone();
            }
        }
    });
    assert_clean_failure(&out, &["does not export", "fmi2"]);
}

#[test]
fn a_file_that_is_not_an_fmu_is_refused() {
    let dir = scratch("broken_not_zip");
    let fake = dir.join("fake.fmu");
    std::fs::write(&fake, "this is not a zip archive").unwrap();
    let out = output(
        trrex()
            .arg("simulate")
            .arg(&fake)
            .arg("--out")
            .arg(dir.join("o.csv")),
    );
    assert_clean_failure(&out, &["fake.fmu"]);
}
