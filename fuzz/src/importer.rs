//! Fuzzing the `trrex` importer with malformed FMUs: every case is a well-formed FMU (the
//! packaged cylinder's files) damaged in one to three ways — in the archive (truncated, bytes
//! flipped, duplicate, odd, absolute, `..` and backslash entry names, links, lying size fields,
//! other compression methods, a zip bomb, too many entries), in `modelDescription.xml`
//! (attributes removed or changed, variables duplicated or retyped, value references missing
//! or shared, deep nesting, huge strings, other encodings, truncation) or in the binary (not an
//! ELF file, a library missing one of the 34 symbols).
//!
//! For each case, [`check`] opens the FMU as `trrex simulate` does and requires: no panic; a
//! refusal is one line that names the `.fmu` file; nothing is written outside the importer's
//! temporary folder, and no temporary folder is left behind (the process's TMPDIR is a fresh
//! folder that must be empty afterwards).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use anyhow::Context;
use proptest::prelude::*;
use proptest::sample::select;
use zip::write::SimpleFileOptions;

/// The FMI symbols a binary must export (the export layer's own list).
pub use trrex_fmi2::types::FMI2_CS_SYMBOLS as SYMBOLS;

/// One entry of the archive being built.
#[derive(Clone, Debug)]
enum Entry {
    File(String, Vec<u8>),
    Dir(String),
    Link(String, String),
}

/// A damage to the model description.
#[derive(Clone, Debug)]
pub enum XmlDamage {
    /// Remove the n-th attribute of the document.
    DropAttribute(u16),
    /// Set the n-th attribute's value.
    SetAttribute(u16, &'static str),
    /// Duplicate the n-th ScalarVariable (same name, same value reference).
    DuplicateVariable(u16),
    /// Give the n-th variable the value reference of the m-th.
    ShareValueReference(u16, u16),
    /// Replace the type element of the n-th variable.
    Retype(u16, &'static str),
    /// Remove a whole element.
    DropElement(&'static str),
    /// Nest this many elements inside an annotation.
    Nest(u32),
    /// A description attribute of this many bytes.
    HugeString(u32),
    /// Re-encode: UTF-16 with BOM, Latin-1 bytes, a wrong declared encoding, NUL bytes.
    Encoding(u8),
    /// Cut at this fraction (thousandths).
    Truncate(u16),
    /// Flip a byte.
    Flip(u32, u8),
    /// An XML entity bomb in a DOCTYPE.
    Entities,
}

/// A damage to the archive or its binary.
#[derive(Clone, Debug)]
pub enum ArchiveDamage {
    /// Cut the zip at this fraction (thousandths).
    Truncate(u16),
    /// Flip a byte of the zip.
    Flip(u32, u8),
    /// Add an entry of this odd name.
    OddName(&'static str),
    /// Add modelDescription.xml a second time.
    DuplicateEntry,
    /// Add a symbolic link.
    Link(&'static str, &'static str),
    /// Lie about sizes in the n-th entry's headers.
    LyingSize(u16, u32),
    /// Change the n-th entry's compression method.
    Method(u16, u16),
    /// Add a zip bomb entry (1 GiB of zeros, 1 MiB compressed).
    Bomb,
    /// Add this many empty entries.
    ManyEntries(u32),
    /// Leave out modelDescription.xml / the binary / resources.
    Omit(u8),
    /// Replace the binary by bytes that are not a library.
    NotElf(u8),
    /// Replace the binary by a library that lacks this symbol.
    MissingSymbol(u8),
    /// Store every entry uncompressed.
    Stored,
}

/// A malformed-FMU case.
#[derive(Clone, Debug)]
pub struct Case {
    /// Damages to the XML.
    pub xml: Vec<XmlDamage>,
    /// Damages to the archive.
    pub archive: Vec<ArchiveDamage>,
    /// Ship the real binary (else a small library exporting the 34 symbols as stubs: the
    /// importer only loads it, and a case costs a millisecond instead of inflating megabytes).
    pub real_binary: bool,
}

const ODD_NAMES: &[&str] = &[
    "../escape.txt",
    "/etc/trrex-escape",
    "binaries\\linux64\\x.so",
    "resources/../../escape.txt",
    "",
    "./modelDescription.xml",
    "resources/\u{202e}txt.exe",
    "resources/a:b",
    "modelDescription.xml/",
    "C:/windows/escape.txt",
];

const ATTR_VALUES: &[&str] = &[
    "",
    "-1",
    "4294967296",
    "1e999",
    "nan",
    "0x10",
    "true",
    "input",
    "sideways",
    "3.0",
    "\u{fffd}",
];

fn xml_damage() -> impl Strategy<Value = XmlDamage> {
    prop_oneof![
        4 => any::<u16>().prop_map(XmlDamage::DropAttribute),
        4 => (any::<u16>(), select(ATTR_VALUES.to_vec())).prop_map(|(i, v)| XmlDamage::SetAttribute(i, v)),
        2 => any::<u16>().prop_map(XmlDamage::DuplicateVariable),
        2 => (any::<u16>(), any::<u16>()).prop_map(|(a, b)| XmlDamage::ShareValueReference(a, b)),
        2 => (any::<u16>(), select(vec!["<Real/>", "<Integer start=\"0.5\"/>", "<Boolean start=\"2\"/>", "<String/>", "<Enumeration/>", "<Real/><Integer/>", ""]))
            .prop_map(|(i, t)| XmlDamage::Retype(i, t)),
        2 => select(vec!["ModelVariables", "CoSimulation", "ModelStructure", "UnitDefinitions", "LogCategories", "DefaultExperiment"]).prop_map(XmlDamage::DropElement),
        1 => select(vec![100u32, 10_000, 200_000]).prop_map(XmlDamage::Nest),
        1 => select(vec![10_000u32, 5_000_000]).prop_map(XmlDamage::HugeString),
        1 => (0u8..4).prop_map(XmlDamage::Encoding),
        1 => (0u16..1000).prop_map(XmlDamage::Truncate),
        2 => (any::<u32>(), 1u8..=255).prop_map(|(a, m)| XmlDamage::Flip(a, m)),
        1 => Just(XmlDamage::Entities),
    ]
}

fn archive_damage() -> impl Strategy<Value = ArchiveDamage> {
    prop_oneof![
        2 => (0u16..1000).prop_map(ArchiveDamage::Truncate),
        2 => (any::<u32>(), 1u8..=255).prop_map(|(a, m)| ArchiveDamage::Flip(a, m)),
        3 => select(ODD_NAMES.to_vec()).prop_map(ArchiveDamage::OddName),
        1 => Just(ArchiveDamage::DuplicateEntry),
        2 => select(vec![("resources/link", "/etc/passwd"), ("binaries/linux64/trrex_cylinder.so", "/bin/sh"), ("resources/up", "../..")])
            .prop_map(|(a, b)| ArchiveDamage::Link(a, b)),
        2 => (any::<u16>(), select(vec![0u32, 1, 0xffff_ffff, 0x7fff_ffff])).prop_map(|(i, n)| ArchiveDamage::LyingSize(i, n)),
        1 => (any::<u16>(), select(vec![1u16, 12, 14, 93, 99])).prop_map(|(i, m)| ArchiveDamage::Method(i, m)),
        1 => Just(ArchiveDamage::Bomb),
        1 => select(vec![10u32, 10_001]).prop_map(ArchiveDamage::ManyEntries),
        2 => (0u8..3).prop_map(ArchiveDamage::Omit),
        1 => any::<u8>().prop_map(ArchiveDamage::NotElf),
        2 => (0u8..34).prop_map(ArchiveDamage::MissingSymbol),
        1 => Just(ArchiveDamage::Stored),
    ]
}

/// The strategy of cases: mostly one damage, sometimes up to three, of either kind.
pub fn cases() -> impl Strategy<Value = Case> {
    (
        proptest::collection::vec(xml_damage(), 0..3),
        proptest::collection::vec(archive_damage(), 0..3),
        proptest::bool::weighted(0.05),
    )
        .prop_filter("at least one damage", |(x, a, _)| {
            !x.is_empty() || !a.is_empty()
        })
        .prop_map(|(xml, archive, real_binary)| Case {
            xml,
            archive,
            real_binary,
        })
}

/// The well-formed FMU cases start from.
pub struct Base {
    xml: String,
    binary: Vec<u8>,
    model_identifier: String,
    resources: Vec<(String, Vec<u8>)>,
    /// Where stub libraries are built (one per missing symbol, built when first needed).
    stubs: PathBuf,
}

impl Base {
    /// The files of a packaged FMU (`target/fmu/trrex_cylinder.fmu`).
    pub fn from_fmu(path: &Path, stubs: &Path) -> anyhow::Result<Self> {
        let file =
            std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
        let mut zip = zip::ZipArchive::new(file)?;
        let mut xml = String::new();
        let mut binary = Vec::new();
        let mut resources = Vec::new();
        let mut model_identifier = String::new();
        for i in 0..zip.len() {
            let mut e = zip.by_index(i)?;
            let name = String::from_utf8_lossy(e.name_raw()).into_owned();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut e, &mut bytes)?;
            if name == "modelDescription.xml" {
                xml = String::from_utf8(bytes)?;
            } else if let Some(so) = name.strip_prefix("binaries/linux64/") {
                model_identifier = so.trim_end_matches(".so").to_string();
                binary = bytes;
            } else if name.starts_with("resources/") && !name.ends_with('/') {
                resources.push((name, bytes));
            }
        }
        anyhow::ensure!(
            !xml.is_empty() && !binary.is_empty(),
            "{} is not a whole FMU",
            path.display()
        );
        std::fs::create_dir_all(stubs)?;
        Ok(Self {
            xml,
            binary,
            model_identifier,
            resources,
            stubs: stubs.to_path_buf(),
        })
    }

    /// A library exporting every FMI symbol but `missing` (stubs returning fmi2Error; every
    /// one when `missing` is out of range), built with the C compiler once per symbol; `None`
    /// without a compiler.
    fn stub_without(&self, missing: usize) -> Option<Vec<u8>> {
        static NO_CC: OnceLock<bool> = OnceLock::new();
        let so = self.stubs.join(format!("stub-{missing}.so"));
        if !so.is_file() {
            if *NO_CC.get().unwrap_or(&false) {
                return None;
            }
            let src = self.stubs.join(format!("stub-{missing}.c"));
            let mut c = String::from("int fmi2_stub(void) { return 3; }\n");
            for (i, s) in SYMBOLS.iter().enumerate() {
                if i != missing {
                    c += &format!("int {s}(void) {{ return 3; }}\n");
                }
            }
            std::fs::write(&src, c).ok()?;
            let ok = Command::new("cc")
                .args(["-shared", "-fPIC", "-o"])
                .arg(&so)
                .arg(&src)
                .status()
                .is_ok_and(|s| s.success());
            if !ok {
                let _ = NO_CC.set(true);
                eprintln!("importer fuzz: no C compiler: cases with a binary missing a symbol are not run");
                return None;
            }
        }
        std::fs::read(so).ok()
    }
}

/// The n-th attribute span (start of value, end of value) in `xml`.
fn attributes(xml: &str) -> Vec<(usize, usize, usize)> {
    // (start of the name, start of the value, end of the value) for every `name="value"`.
    let b = xml.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(off) = xml[i..].find("=\"") {
        let eq = i + off;
        let mut name = eq;
        while name > 0 && (b[name - 1].is_ascii_alphanumeric() || b[name - 1] == b':') {
            name -= 1;
        }
        let vstart = eq + 2;
        let Some(len) = xml[vstart..].find('"') else {
            break;
        };
        if name < eq && b[name.saturating_sub(1)] == b' ' || b[name.saturating_sub(1)] == b'\n' {
            out.push((name, vstart, vstart + len));
        }
        i = vstart + len + 1;
    }
    out
}

/// The spans of `<ScalarVariable …>…</ScalarVariable>`.
fn variables(xml: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(s) = xml[i..].find("<ScalarVariable") {
        let start = i + s;
        let Some(e) = xml[start..].find("</ScalarVariable>") else {
            break;
        };
        let end = start + e + "</ScalarVariable>".len();
        out.push((start, end));
        i = end;
    }
    out
}

fn damage_xml(xml: &str, d: &XmlDamage) -> Vec<u8> {
    let mut x = xml.to_string();
    match d {
        XmlDamage::DropAttribute(n) => {
            let a = attributes(&x);
            if !a.is_empty() {
                let (s, _, e) = a[*n as usize % a.len()];
                x.replace_range(s..=e, "");
            }
        }
        XmlDamage::SetAttribute(n, v) => {
            let a = attributes(&x);
            if !a.is_empty() {
                let (_, s, e) = a[*n as usize % a.len()];
                x.replace_range(s..e, v);
            }
        }
        XmlDamage::DuplicateVariable(n) => {
            let v = variables(&x);
            if !v.is_empty() {
                let (s, e) = v[*n as usize % v.len()];
                let copy = x[s..e].to_string();
                x.insert_str(e, &copy);
            }
        }
        XmlDamage::ShareValueReference(a, b) => {
            let v = variables(&x);
            if v.len() > 1 {
                let (sa, ea) = v[*a as usize % v.len()];
                let (sb, eb) = v[*b as usize % v.len()];
                let vr = |t: &str| {
                    let i = t.find("valueReference=\"")? + 16;
                    let j = t[i..].find('"')? + i;
                    Some((i, j))
                };
                if let (Some((ia, ja)), Some((ib, jb))) = (vr(&x[sa..ea]), vr(&x[sb..eb])) {
                    let value = x[sb + ib..sb + jb].to_string();
                    x.replace_range(sa + ia..sa + ja, &value);
                }
            }
        }
        XmlDamage::Retype(n, t) => {
            let v = variables(&x);
            if !v.is_empty() {
                let (s, e) = v[*n as usize % v.len()];
                let body = &x[s..e];
                if let (Some(open), Some(close)) = (body.find('>'), body.rfind("</ScalarVariable>"))
                {
                    x.replace_range(s + open + 1..s + close, t);
                }
            }
        }
        XmlDamage::DropElement(name) => {
            let open = format!("<{name}");
            let close = format!("</{name}>");
            if let Some(s) = x.find(&open) {
                let end = x[s..]
                    .find(&close)
                    .map(|e| s + e + close.len())
                    .or_else(|| x[s..].find("/>").map(|e| s + e + 2));
                if let Some(e) = end {
                    x.replace_range(s..e, "");
                }
            }
        }
        XmlDamage::Nest(depth) => {
            let nest = format!(
                "{}{}",
                "<a>".repeat(*depth as usize),
                "</a>".repeat(*depth as usize)
            );
            if let Some(i) = x.find("<ModelVariables>") {
                x.insert_str(
                    i,
                    &format!(
                        "<VendorAnnotations><Tool name=\"t\">{nest}</Tool></VendorAnnotations>"
                    ),
                );
            }
        }
        XmlDamage::HugeString(n) => {
            if let Some(i) = x.find("guid=") {
                x.insert_str(i, &format!("description=\"{}\" ", "d".repeat(*n as usize)));
            }
        }
        XmlDamage::Encoding(k) => {
            return match k {
                0 => {
                    let mut out = vec![0xff, 0xfe];
                    for u in x.encode_utf16() {
                        out.extend(u.to_le_bytes());
                    }
                    out
                }
                1 => {
                    // Latin-1 "é" (0xE9): not UTF-8.
                    let mut b = x.into_bytes();
                    if let Some(i) = b.windows(11).position(|w| w == b"modelName=\"") {
                        b.insert(i + 11, 0xe9);
                    }
                    b
                }
                2 => x
                    .replacen("encoding=\"UTF-8\"", "encoding=\"ISO-8859-1\"", 1)
                    .into_bytes(),
                _ => {
                    let mut b = x.into_bytes();
                    let at = b.len() / 2;
                    b.insert(at, 0);
                    b
                }
            };
        }
        XmlDamage::Truncate(f) => {
            let mut b = x.into_bytes();
            b.truncate(b.len() * *f as usize / 1000);
            return b;
        }
        XmlDamage::Flip(at, mask) => {
            let mut b = x.into_bytes();
            let i = *at as usize % b.len();
            b[i] ^= mask;
            return b;
        }
        XmlDamage::Entities => {
            let mut doctype =
                String::from("<!DOCTYPE fmiModelDescription [<!ENTITY a \"aaaaaaaaaa\">");
            for i in 1..10 {
                let p = if i == 1 {
                    "a".to_string()
                } else {
                    format!("a{}", i - 1)
                };
                doctype += &format!(
                    "<!ENTITY a{i} \"&{p};&{p};&{p};&{p};&{p};&{p};&{p};&{p};&{p};&{p};\">"
                );
            }
            doctype += "]>";
            if let Some(i) = x.find("<fmiModelDescription") {
                x.insert_str(i, &doctype);
                x = x.replacen("modelName=\"", "modelName=\"&a9;", 1);
            }
        }
    }
    x.into_bytes()
}

/// Writes the archive of `case` to `path`.
pub fn write_case(base: &Base, case: &Case, path: &Path) -> anyhow::Result<()> {
    let mut xml = base.xml.as_bytes().to_vec();
    for d in &case.xml {
        let text = String::from_utf8_lossy(&xml).into_owned();
        xml = damage_xml(&text, d);
    }
    let so_name = format!("binaries/linux64/{}.so", base.model_identifier);
    let mut binary = if case.real_binary {
        base.binary.clone()
    } else {
        base.stub_without(usize::MAX)
            .unwrap_or_else(|| base.binary.clone())
    };
    let mut entries = vec![
        Entry::File("modelDescription.xml".into(), xml.clone()),
        Entry::Dir("binaries/".into()),
        Entry::Dir("binaries/linux64/".into()),
    ];
    let mut with_binary = true;
    let mut with_xml = true;
    let mut with_resources = true;
    let mut stored = false;
    let mut extra: Vec<Entry> = Vec::new();
    for d in &case.archive {
        match d {
            ArchiveDamage::OddName(n) => extra.push(Entry::File(n.to_string(), b"odd".to_vec())),
            ArchiveDamage::DuplicateEntry => {
                extra.push(Entry::File("modelDescription.xml".into(), xml.clone()))
            }
            ArchiveDamage::Link(a, b) => extra.push(Entry::Link(a.to_string(), b.to_string())),
            ArchiveDamage::Bomb => extra.push(Entry::File("resources/bomb.bin".into(), Vec::new())),
            ArchiveDamage::ManyEntries(n) => {
                for i in 0..*n {
                    extra.push(Entry::File(format!("resources/many/{i}"), Vec::new()));
                }
            }
            ArchiveDamage::Omit(0) => with_xml = false,
            ArchiveDamage::Omit(1) => with_binary = false,
            ArchiveDamage::Omit(_) => with_resources = false,
            ArchiveDamage::NotElf(k) => {
                binary = match k % 3 {
                    0 => Vec::new(),
                    1 => b"#!/bin/sh\necho not a library\n".to_vec(),
                    _ => binary[..binary.len() / 3].to_vec(),
                }
            }
            ArchiveDamage::MissingSymbol(k) => {
                if let Some(stub) = base.stub_without(*k as usize % SYMBOLS.len()) {
                    binary = stub;
                }
            }
            ArchiveDamage::Stored => stored = true,
            _ => {}
        }
    }
    if !with_xml {
        entries.remove(0);
    }
    if with_binary {
        entries.push(Entry::File(so_name, binary));
    }
    if with_resources {
        for (n, b) in &base.resources {
            entries.push(Entry::File(n.clone(), b.clone()));
        }
    }
    entries.extend(extra);
    let mut bytes = zip_bytes(&entries, stored)?;
    for d in &case.archive {
        match d {
            ArchiveDamage::Truncate(f) => bytes.truncate(bytes.len() * *f as usize / 1000),
            ArchiveDamage::Flip(at, mask) if !bytes.is_empty() => {
                let i = *at as usize % bytes.len();
                bytes[i] ^= mask;
            }
            ArchiveDamage::LyingSize(n, size) => patch_headers(&mut bytes, *n, |h, local| {
                // compressed size at 18 (local) / 20 (central), uncompressed at 22 / 24
                let off = if local { 22 } else { 24 };
                h[off..off + 4].copy_from_slice(&size.to_le_bytes());
            }),
            ArchiveDamage::Method(n, m) => patch_headers(&mut bytes, *n, |h, local| {
                let off = if local { 8 } else { 10 };
                h[off..off + 2].copy_from_slice(&m.to_le_bytes());
            }),
            _ => {}
        }
    }
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Calls `f` on the n-th local header and central-directory record (both found by signature).
fn patch_headers(bytes: &mut [u8], n: u16, f: impl Fn(&mut [u8], bool)) {
    for (sig, local, len) in [(*b"PK\x03\x04", true, 30usize), (*b"PK\x01\x02", false, 46)] {
        let hits: Vec<usize> = bytes
            .windows(4)
            .enumerate()
            .filter(|(_, w)| *w == sig)
            .map(|(i, _)| i)
            .collect();
        if hits.is_empty() {
            continue;
        }
        let at = hits[n as usize % hits.len()];
        if at + len <= bytes.len() {
            f(&mut bytes[at..at + len], local);
        }
    }
}

/// A 1 GiB stream of zeros, deflated once (about 1 MiB).
fn bomb() -> &'static [u8] {
    static BOMB: OnceLock<Vec<u8>> = OnceLock::new();
    BOMB.get_or_init(|| {
        let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        let opts = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(true);
        w.start_file("resources/bomb.bin", opts).expect("in memory");
        let zeros = vec![0u8; 1 << 20];
        for _ in 0..1024 {
            w.write_all(&zeros).expect("in memory");
        }
        w.finish().expect("in memory").into_inner()
    })
}

fn zip_bytes(entries: &[Entry], stored: bool) -> anyhow::Result<Vec<u8>> {
    let method = if stored {
        zip::CompressionMethod::Stored
    } else {
        zip::CompressionMethod::Deflated
    };
    let opts = SimpleFileOptions::default().compression_method(method);
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for e in entries {
        // The zip writer refuses some names itself; those entries are left out.
        let _ = match e {
            Entry::File(n, _) if n == "resources/bomb.bin" => {
                let src = zip::ZipArchive::new(std::io::Cursor::new(bomb()))?;
                let mut src = src;
                let f = src.by_index_raw(0)?;
                w.raw_copy_file(f).map_err(anyhow::Error::from)
            }
            Entry::File(n, b) => w
                .start_file(n.as_str(), opts)
                .map_err(anyhow::Error::from)
                .and_then(|()| w.write_all(b).map_err(anyhow::Error::from)),
            Entry::Dir(n) => w
                .add_directory(n.as_str(), opts)
                .map_err(anyhow::Error::from),
            Entry::Link(n, t) => w
                .add_symlink(n.as_str(), t.as_str(), opts)
                .map_err(anyhow::Error::from),
        };
    }
    Ok(w.finish()?.into_inner())
}

/// Everything below `dir` (relative paths), sorted.
fn tree(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            out.push(p.strip_prefix(dir).unwrap_or(&p).display().to_string());
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Opens the case's FMU with the importer and checks the rules (see the module docs).
/// `root` holds `in/case.fmu` and `tmp/` (the process's TMPDIR).
pub fn check(root: &Path) -> Result<bool, String> {
    let fmu = root.join("in").join("case.fmu");
    let tmp = root.join("tmp");
    let result = std::panic::catch_unwind(|| trrex::fmi::instance::Fmu::open(&fmu).map(drop));
    let leftovers = tree(&tmp);
    let outside: Vec<String> = tree(root)
        .into_iter()
        .filter(|p| p != "in" && p != "tmp" && p != "in/case.fmu" && !p.starts_with("tmp/"))
        .collect();
    if !outside.is_empty() {
        return Err(format!(
            "files written outside the temporary folder: {outside:?}"
        ));
    }
    if !leftovers.is_empty() {
        return Err(format!("left in the temporary folder: {leftovers:?}"));
    }
    match result {
        Err(p) => Err(format!(
            "the importer panicked: {}",
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        )),
        Ok(Ok(())) => Ok(true),
        Ok(Err(e)) => {
            let text = e.to_string();
            if text.contains('\n') {
                return Err(format!("the error is more than one line: {text:?}"));
            }
            if !text.contains(&fmu.display().to_string()) {
                return Err(format!("the error does not name the FMU file: {text:?}"));
            }
            if text.len() > 2000 {
                return Err(format!("the error is {} bytes long", text.len()));
            }
            Ok(false)
        }
    }
}

/// Counts of what the cases gave.
#[derive(Debug, Default)]
pub struct Tally {
    /// Opened without error (a harmless damage).
    pub opened: u64,
    /// Refused with a clear error.
    pub refused: u64,
}

/// Runs the plan's cases from `base`; the first failure, shrunk.
pub fn fuzz(
    base: &Base,
    plan: &crate::cases::Plan,
    root: &Path,
) -> Result<(crate::cases::Outcome, Tally), Box<crate::cases::Failure<Case>>> {
    let mut tally = Tally::default();
    let outcome = crate::cases::run(&cases(), plan, |case| {
        let _ = std::fs::remove_dir_all(root.join("in"));
        std::fs::create_dir_all(root.join("in")).map_err(|e| e.to_string())?;
        write_case(base, case, &root.join("in").join("case.fmu"))
            .map_err(|e| format!("building the case: {e:#}"))?;
        if check(root)? {
            tally.opened += 1;
        } else {
            tally.refused += 1;
        }
        Ok(())
    })?;
    Ok((outcome, tally))
}
