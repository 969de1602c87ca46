//! The archive and the binary (requirements 1, 2, 20): zip layout and entry rules, the
//! exported dynamic symbols of the `.so`, and the glibc version it needs.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::Path;

use anyhow::{bail, ensure, Context};
use object::{Object, ObjectSection, ObjectSymbol};
use trrex_fmi2::types::FMI2_CS_SYMBOLS;

use super::{model::Model, Fmu, Report};

/// One archive entry as the checks see it.
struct Entry {
    name: String,
    method: zip::CompressionMethod,
    mode: Option<u32>,
    is_dir: bool,
}

/// Reads the entries and the model description straight from the archive.
fn read_archive(path: &Path) -> anyhow::Result<(Vec<Entry>, Option<Model>)> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(path)?).context("not a zip archive")?;
    let mut entries = Vec::new();
    for i in 0..zip.len() {
        let f = zip.by_index_raw(i)?;
        entries.push(Entry {
            name: f.name()?.to_string(),
            method: f.compression(),
            mode: f.unix_mode(),
            is_dir: f.is_dir(),
        });
    }
    let model = match zip.by_name("modelDescription.xml") {
        Ok(mut f) => {
            let mut xml = String::new();
            f.read_to_string(&mut xml)?;
            Some(Model::parse(&xml)?)
        }
        Err(_) => None,
    };
    Ok((entries, model))
}

/// Archive checks (requirement 1).
pub fn checks(report: &mut Report, path: &Path) {
    let (entries, model) = match read_archive(path) {
        Ok(x) => x,
        Err(e) => return report.fail("zip.read", &format!("{e:#}")),
    };
    let names: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
    report.check("zip.model_description_at_root", || {
        ensure!(
            names.contains(&"modelDescription.xml"),
            "no modelDescription.xml at the root (entries: {names:?})"
        );
        ensure!(model.is_some(), "modelDescription.xml unreadable");
        Ok(String::new())
    });
    report.check("zip.binary", || {
        let m = model.as_ref().context("no model description")?;
        let want = format!("binaries/linux64/{}.so", m.model_identifier);
        ensure!(names.contains(&want.as_str()), "no {want}");
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        ensure!(
            stem.as_deref() == Some(m.model_identifier.as_str()),
            "file name {} differs from modelIdentifier {}",
            path.display(),
            m.model_identifier
        );
        Ok(want)
    });
    report.check("zip.resources", || {
        ensure!(
            names.iter().any(|n| n.starts_with("resources/")),
            "no resources/ folder"
        );
        Ok(format!(
            "{} entries",
            names.iter().filter(|n| n.starts_with("resources/")).count()
        ))
    });
    report.check("zip.compression", || {
        use zip::CompressionMethod::{Deflated, Stored};
        let bad: Vec<_> = entries
            .iter()
            .filter(|e| !matches!(e.method, Stored | Deflated))
            .map(|e| format!("{} ({:?})", e.name, e.method))
            .collect();
        ensure!(
            bad.is_empty(),
            "entries neither stored nor deflated: {bad:?}"
        );
        Ok(String::new())
    });
    report.check("zip.paths", || {
        let bad: Vec<_> = names.iter().filter(|n| !safe_entry_name(n)).collect();
        ensure!(
            bad.is_empty(),
            "backslash, absolute or `..` entries: {bad:?}"
        );
        Ok(String::new())
    });
    report.check("zip.no_links", || {
        const S_IFMT: u32 = 0o170_000;
        const S_IFLNK: u32 = 0o120_000;
        let links: Vec<_> = entries
            .iter()
            .filter(|e| e.mode.is_some_and(|m| m & S_IFMT == S_IFLNK))
            .map(|e| &e.name)
            .collect();
        ensure!(links.is_empty(), "symbolic links: {links:?}");
        let odd: Vec<_> = entries
            .iter()
            .filter(|e| e.is_dir != e.name.ends_with('/'))
            .map(|e| &e.name)
            .collect();
        ensure!(odd.is_empty(), "directory flags inconsistent: {odd:?}");
        Ok(String::new())
    });
}

/// Forward slashes only, relative, no `..` component, no drive letter.
fn safe_entry_name(n: &str) -> bool {
    !n.contains('\\')
        && !n.starts_with('/')
        && !n.split('/').any(|c| c == "..")
        && n.chars().nth(1).is_none_or(|c| c != ':')
}

/// Dynamic symbols the ELF linker itself may export from any shared object.
const LINKER_SYMBOLS: [&str; 2] = ["_init", "_fini"];

/// Name fragments of code that must never ship in an FMU binary: the importer-side C logger
/// shim of `trrex-fmi2` (feature `importer`) and its test logger (feature `capture`), which an
/// FMU crate enables only for its tests. Rust symbols carry their module path length-prefixed
/// (legacy and v0 mangling alike: `10trrex_fmi27capture`).
const TEST_ONLY_SYMBOLS: [&str; 3] = [
    "trrex_fmi2_",
    "10trrex_fmi27capture",
    "10trrex_fmi28importer",
];

/// Symbols (static and dynamic tables) whose names contain a [`TEST_ONLY_SYMBOLS`] fragment,
/// and whether the binary has a static symbol table at all.
fn test_only_symbols(so: &Path) -> anyhow::Result<(Vec<String>, bool)> {
    let data = std::fs::read(so)?;
    let file = object::File::parse(&*data).context("not an object file")?;
    let mut found: Vec<String> = file
        .symbols()
        .chain(file.dynamic_symbols())
        .filter_map(|s| s.name().ok().map(str::to_string))
        .filter(|n| TEST_ONLY_SYMBOLS.iter().any(|f| n.contains(f)))
        .collect();
    found.sort();
    found.dedup();
    Ok((found, file.symbols().next().is_some()))
}

/// A glibc symbol version, (major, minor).
type GlibcVersion = (u32, u32);

/// The defined, exported dynamic symbols of a shared object, and its needed glibc versions.
fn exported_symbols(so: &Path) -> anyhow::Result<(BTreeSet<String>, Vec<GlibcVersion>)> {
    let data = std::fs::read(so)?;
    let file = object::File::parse(&*data).context("not an object file")?;
    ensure!(
        file.format() == object::BinaryFormat::Elf
            && file.architecture() == object::Architecture::X86_64,
        "binaries/linux64 holds a {:?} {:?} object, not x86-64 ELF",
        file.format(),
        file.architecture()
    );
    let names = file
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .filter_map(|s| s.name().ok().map(str::to_string))
        .collect();
    let mut glibc = Vec::new();
    if let Some(dynstr) = file.section_by_name(".dynstr") {
        for s in dynstr.data()?.split(|&b| b == 0) {
            if let Some(v) = std::str::from_utf8(s).ok().and_then(glibc_version) {
                glibc.push(v);
            }
        }
    }
    glibc.sort();
    glibc.dedup();
    Ok((names, glibc))
}

/// `GLIBC_2.34` → (2, 34).
fn glibc_version(s: &str) -> Option<GlibcVersion> {
    let v = s.strip_prefix("GLIBC_")?;
    let mut it = v.split('.');
    Some((it.next()?.parse().ok()?, it.next()?.parse().ok()?))
}

/// Binary checks (requirements 2 and 20).
pub fn symbol_checks(report: &mut Report, fmu: &Fmu) {
    let syms = exported_symbols(&fmu.so);
    report.check("binary.symbols", || {
        let (names, _) = syms.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let want: BTreeSet<String> = FMI2_CS_SYMBOLS.iter().map(|s| s.to_string()).collect();
        let missing: Vec<_> = want.difference(names).collect();
        let extra: Vec<_> = names
            .difference(&want)
            .filter(|n| !LINKER_SYMBOLS.contains(&n.as_str()))
            .collect();
        ensure!(missing.is_empty(), "missing exports: {missing:?}");
        ensure!(
            extra.is_empty(),
            "exports beyond the 34 FMI functions (may clash in the importer's process): {extra:?}"
        );
        Ok("exactly the 34 fmi2 functions".into())
    });
    report.check("binary.no_test_code", || {
        let (found, has_symtab) = test_only_symbols(&fmu.so)?;
        ensure!(
            found.is_empty(),
            "the binary holds importer/test code of trrex-fmi2 (a `capture` or `importer` \
             feature in the FMU crate's [dependencies]?): {:?}",
            &found[..found.len().min(5)]
        );
        Ok(if has_symtab {
            "no capture/importer symbols in .symtab or .dynsym".into()
        } else {
            "stripped; no capture/importer symbols in .dynsym".into()
        })
    });
    report.check("binary.glibc_in_readme", || {
        let (_, glibc) = syms.as_ref().map_err(|e| anyhow::anyhow!("{e:#}"))?;
        let Some(&(major, minor)) = glibc.last() else {
            return Ok("needs no versioned glibc symbol".into());
        };
        let needed = format!("{major}.{minor}");
        let readmes = readme_files();
        let stated = readmes.iter().find(|p| {
            std::fs::read_to_string(p).is_ok_and(|text| {
                text.lines()
                    .any(|l| l.to_lowercase().contains("glibc") && l.contains(&needed))
            })
        });
        let Some(readme) = stated else {
            bail!(
                "the .so needs GLIBC_{needed}; no README (README.md, fmu/**/README.md) states \
                 `glibc {needed}`"
            );
        };
        let readme = readme
            .strip_prefix(crate::workspace::root())
            .unwrap_or(readme)
            .to_path_buf();
        Ok(format!(
            "needs glibc {needed}, stated in {}",
            readme.display()
        ))
    });
}

/// The READMEs users read: the workspace's and those of the FMU crates.
fn readme_files() -> Vec<std::path::PathBuf> {
    let root = crate::workspace::root();
    let mut v = vec![root.join("README.md")];
    if let Ok(dirs) = std::fs::read_dir(root.join("fmu")) {
        v.extend(
            dirs.filter_map(|d| d.ok())
                .map(|d| d.path().join("README.md")),
        );
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_names() {
        assert!(safe_entry_name("binaries/linux64/a.so"));
        assert!(!safe_entry_name("binaries\\linux64\\a.so"));
        assert!(!safe_entry_name("/etc/passwd"));
        assert!(!safe_entry_name("resources/../../x"));
        assert!(!safe_entry_name("C:/x"));
    }

    #[test]
    fn glibc_versions_parse() {
        assert_eq!(glibc_version("GLIBC_2.34"), Some((2, 34)));
        assert_eq!(glibc_version("GLIBC_2.2.5"), Some((2, 2)));
        assert_eq!(glibc_version("GLIBC_PRIVATE"), None);
    }
}
