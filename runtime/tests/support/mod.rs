//! Test helpers: build small FMUs from C with gcc, zip arbitrary (also malicious) archives,
//! and find (or package, when stale) the project's cylinder FMU.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use zip::write::SimpleFileOptions;

pub const INTEGRATOR_C: &str = include_str!("integrator.c");
pub const INTEGRATOR_XML: &str = include_str!("integrator.xml");
pub const INTEGRATOR_GUID: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}";

/// One archive entry.
pub enum Entry {
    File(String, Vec<u8>),
    Dir(String),
    Symlink(String, String),
}

/// Writes a zip archive with exactly these entries (names unchecked: tests build bad ones).
pub fn write_zip(path: &Path, entries: &[Entry]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for e in entries {
        match e {
            Entry::File(name, data) => {
                zip.start_file(name.as_str(), opts).unwrap();
                zip.write_all(data).unwrap();
            }
            Entry::Dir(name) => zip.add_directory(name.as_str(), opts).unwrap(),
            Entry::Symlink(name, target) => zip
                .add_symlink(name.as_str(), target.as_str(), opts)
                .unwrap(),
        }
    }
    zip.finish().unwrap();
}

/// Compiles `integrator.c` into a shared library in `dir` (with extra `-D` defines).
pub fn build_integrator_so(dir: &Path, defines: &[&str]) -> PathBuf {
    let src = dir.join("integrator.c");
    std::fs::write(&src, INTEGRATOR_C).unwrap();
    let out = dir.join(format!("integrator{}.so", defines.join("_")));
    let status = Command::new("gcc")
        .args(["-shared", "-fPIC", "-O1", "-o"])
        .arg(&out)
        .arg(&src)
        .args(defines.iter().map(|d| format!("-D{d}")))
        .status()
        .expect("gcc must be installed to build the test FMU");
    assert!(status.success(), "gcc failed");
    out
}

/// The entries of a well-formed integrator FMU, with `xml` as its model description.
pub fn integrator_entries(so: &Path, xml: &str) -> Vec<Entry> {
    vec![
        Entry::File("modelDescription.xml".into(), xml.as_bytes().to_vec()),
        Entry::Dir("binaries/".into()),
        Entry::Dir("binaries/linux64/".into()),
        Entry::File(
            "binaries/linux64/integrator.so".into(),
            std::fs::read(so).unwrap(),
        ),
        Entry::File("resources/readme.txt".into(), b"test resources".to_vec()),
    ]
}

/// Builds `integrator.fmu` in `dir` and returns its path.
pub fn integrator_fmu(dir: &Path) -> PathBuf {
    let so = build_integrator_so(dir, &[]);
    let path = dir.join("integrator.fmu");
    write_zip(&path, &integrator_entries(&so, INTEGRATOR_XML));
    path
}

/// The workspace root (runtime/..).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// `target/fmu/trrex_cylinder.fmu`, packaged first when it is missing or older than its
/// sources; a packaging failure fails the test (the e2e crate's helper, shared).
pub fn cylinder_fmu() -> PathBuf {
    trrex_e2e::cylinder_fmu()
}
