//! Opening an `.fmu` (a zip archive) safely and extracting it into a private temporary
//! directory that is removed on every exit path (the [`ExtractedFmu`] owns a
//! [`tempfile::TempDir`], removed in `Drop`, also when an error or a panic unwinds).
//!
//! An FMU is untrusted input. Entries are refused, with an error naming the entry, when their
//! name is not UTF-8, contains a backslash (FMI 2.0 §2.3 requires forward slashes; Windows
//! tools writing `binaries\linux64\x.so` produce FMUs other importers cannot read), is
//! absolute, contains a `..` component or escapes the root (`enclosed_name`), when they are
//! symbolic links, encrypted, compressed with a method other than store/deflate, or larger than
//! [`Limits::max_entry_bytes`]. The archive as a whole is refused beyond
//! [`Limits::max_entries`] entries or [`Limits::max_total_bytes`] of uncompressed data. Sizes
//! are enforced on the bytes actually inflated, not only on the sizes the archive declares, so
//! a zip bomb that lies about its sizes is stopped too.
//!
//! [`read_model_description`] is the other way in, for `trrex info`: it checks every entry's
//! name and kind from the central directory (nothing is inflated) and inflates only
//! `modelDescription.xml`, into memory. The binaries are never decompressed and nothing is
//! written to disk, so inspecting an FMU costs a few milliseconds whatever its size.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Component, Path, PathBuf};

use zip::CompressionMethod;

use crate::error::FmuError;

/// Resource limits applied while extracting an FMU.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Most entries (files and directories) accepted in one archive.
    pub max_entries: usize,
    /// Largest uncompressed size of one entry, bytes.
    pub max_entry_bytes: u64,
    /// Largest uncompressed size of all entries together, bytes.
    pub max_total_bytes: u64,
}

impl Default for Limits {
    /// 10 000 entries, 512 MiB per entry, 2 GiB in total: far above any real FMU (ours are a
    /// few MiB), far below what would fill a disk.
    fn default() -> Self {
        Self {
            max_entries: 10_000,
            max_entry_bytes: 512 << 20,
            max_total_bytes: 2 << 30,
        }
    }
}

/// An FMU extracted into a temporary directory, deleted when this value is dropped.
#[derive(Debug)]
pub struct ExtractedFmu {
    dir: tempfile::TempDir,
    archive: PathBuf,
}

impl ExtractedFmu {
    /// Extracts `archive` with the default [`Limits`].
    pub fn open(archive: &Path) -> Result<Self, FmuError> {
        Self::open_with_limits(archive, Limits::default())
    }

    /// Extracts `archive`, refusing anything unsafe or beyond `limits`.
    pub fn open_with_limits(archive: &Path, limits: Limits) -> Result<Self, FmuError> {
        let mut zip = open_zip(archive, &limits)?;
        let dir = tempfile::Builder::new()
            .prefix("trrex-fmu-")
            .tempdir()
            .map_err(|source| FmuError::Io {
                path: std::env::temp_dir(),
                source,
            })?;
        let mut total = 0u64;
        for i in 0..zip.len() {
            let entry = zip.by_index(i).map_err(|e| FmuError::Zip {
                path: archive.to_path_buf(),
                reason: format!("entry #{i}: {e}"),
            })?;
            total += extract_entry(entry, dir.path(), &limits, total)?;
        }
        Ok(Self {
            dir,
            archive: archive.to_path_buf(),
        })
    }

    /// The directory holding the extracted files.
    pub fn root(&self) -> &Path {
        self.dir.path()
    }

    /// The archive this was extracted from.
    pub fn archive(&self) -> &Path {
        &self.archive
    }

    /// `<root>/modelDescription.xml`.
    pub fn model_description_path(&self) -> PathBuf {
        self.root().join("modelDescription.xml")
    }

    /// `<root>/resources` (it may not exist: FMUs without resources are legal).
    pub fn resources_dir(&self) -> PathBuf {
        self.root().join("resources")
    }

    /// `<root>/binaries/linux64/<model_identifier>.so`, the co-simulation binary for this
    /// platform.
    pub fn binary_path(&self, model_identifier: &str) -> PathBuf {
        self.root()
            .join("binaries")
            .join(platform_dir())
            .join(format!(
                "{model_identifier}.{}",
                std::env::consts::DLL_EXTENSION
            ))
    }
}

/// The name of the model description at the archive's root.
const MODEL_DESCRIPTION: &str = "modelDescription.xml";

/// The text of `modelDescription.xml`, read straight from `archive` with the default
/// [`Limits`]: nothing is extracted, no binary inflated (what `trrex info` needs).
pub fn read_model_description(archive: &Path) -> Result<String, FmuError> {
    read_model_description_with_limits(archive, Limits::default())
}

/// [`read_model_description`] with explicit limits. Every entry is checked as extraction would
/// check it, from the metadata alone (name, link, encryption, method, declared size); the
/// model description itself is inflated within [`Limits::max_entry_bytes`].
pub fn read_model_description_with_limits(
    archive: &Path,
    limits: Limits,
) -> Result<String, FmuError> {
    let mut zip = open_zip(archive, &limits)?;
    let mut declared = 0u64;
    let mut found = None;
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(|e| FmuError::Zip {
            path: archive.to_path_buf(),
            reason: format!("entry #{i}: {e}"),
        })?;
        let shown = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let relative = check_entry(&entry, &shown)?;
        if entry.is_dir() {
            continue;
        }
        let entry_limit = limits
            .max_entry_bytes
            .min(limits.max_total_bytes.saturating_sub(declared));
        if entry.size() > entry_limit {
            return Err(size_error(&shown, entry.size(), &limits, declared));
        }
        declared += entry.size();
        if relative == Path::new(MODEL_DESCRIPTION) {
            found = Some((i, entry_limit));
        }
    }
    let (index, limit) =
        found.ok_or_else(|| FmuError::ModelDescription("missing from the FMU archive".into()))?;
    let mut entry = zip.by_index(index).map_err(|e| FmuError::Zip {
        path: archive.to_path_buf(),
        reason: format!("{MODEL_DESCRIPTION}: {e}"),
    })?;
    let mut bytes = Vec::new();
    copy_limited(&mut entry, &mut bytes, limit).map_err(|e| {
        if e.kind() == io::ErrorKind::FileTooLarge {
            size_error(MODEL_DESCRIPTION, limit + 1, &limits, 0)
        } else {
            FmuError::Zip {
                path: archive.to_path_buf(),
                reason: format!("{MODEL_DESCRIPTION}: {e}"),
            }
        }
    })?;
    String::from_utf8(bytes).map_err(|_| FmuError::ModelDescription("not valid UTF-8".into()))
}

/// Opens the archive and checks the entry count.
fn open_zip(
    archive: &Path,
    limits: &Limits,
) -> Result<zip::ZipArchive<io::BufReader<File>>, FmuError> {
    let file = File::open(archive).map_err(|source| FmuError::Io {
        path: archive.to_path_buf(),
        source,
    })?;
    let zip = zip::ZipArchive::new(io::BufReader::new(file)).map_err(|e| FmuError::Zip {
        path: archive.to_path_buf(),
        reason: e.to_string(),
    })?;
    if zip.len() > limits.max_entries {
        return Err(FmuError::ArchiveLimit(format!(
            "{} entries, more than the limit of {}",
            zip.len(),
            limits.max_entries
        )));
    }
    Ok(zip)
}

/// The FMI 2.0 platform folder of this machine (`linux64` here).
pub fn platform_dir() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86") => "linux32",
        ("windows", "x86_64") => "win64",
        ("windows", _) => "win32",
        ("macos", _) => "darwin64",
        _ => "linux64",
    }
}

/// Checks and writes one entry; returns the number of bytes written.
fn extract_entry<R: Read>(
    mut entry: zip::read::ZipFile<'_, R>,
    root: &Path,
    limits: &Limits,
    total_so_far: u64,
) -> Result<u64, FmuError> {
    let shown = String::from_utf8_lossy(entry.name_raw()).into_owned();
    let refuse = |reason: &str| FmuError::UnsafeEntry {
        entry: shown.clone(),
        reason: reason.to_string(),
    };
    let relative = check_entry(&entry, &shown)?;
    let target = root.join(&relative);
    if entry.is_dir() {
        fs::create_dir_all(&target).map_err(|source| FmuError::Io {
            path: target.clone(),
            source,
        })?;
        return Ok(0);
    }
    let entry_limit = limits
        .max_entry_bytes
        .min(limits.max_total_bytes.saturating_sub(total_so_far));
    if entry.size() > entry_limit {
        return Err(size_error(&shown, entry.size(), limits, total_so_far));
    }
    if let Some(parent) = target.parent() {
        fs::create_dir_all(parent).map_err(|source| FmuError::Io {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    // create_new: a duplicate entry name cannot silently overwrite an earlier file.
    let mut out = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&target)
        .map_err(|source| FmuError::Io {
            path: target.clone(),
            source,
        })?;
    let written = copy_limited(&mut entry, &mut out, entry_limit).map_err(|e| {
        if e.kind() == io::ErrorKind::FileTooLarge {
            size_error(&shown, entry_limit + 1, limits, total_so_far)
        } else {
            refuse(&format!("cannot extract: {e}"))
        }
    })?;
    Ok(written)
}

/// The checks every entry gets from its metadata (name, link, encryption, method); returns
/// its safe relative path.
fn check_entry<R: Read>(
    entry: &zip::read::ZipFile<'_, R>,
    shown: &str,
) -> Result<PathBuf, FmuError> {
    let refuse = |reason: &str| FmuError::UnsafeEntry {
        entry: shown.to_string(),
        reason: reason.to_string(),
    };
    let relative = safe_relative_path(entry).map_err(|r| refuse(&r))?;
    if entry.is_symlink() {
        return Err(refuse("symbolic links are not allowed in an FMU"));
    }
    if entry.encrypted() {
        return Err(refuse("encrypted entries are not supported"));
    }
    if !matches!(
        entry.compression(),
        CompressionMethod::Stored | CompressionMethod::Deflated
    ) {
        return Err(refuse(&format!(
            "compression method {:?}: FMI allows only store and deflate",
            entry.compression()
        )));
    }
    Ok(relative)
}

fn size_error(entry: &str, size: u64, limits: &Limits, total_so_far: u64) -> FmuError {
    if size > limits.max_entry_bytes {
        FmuError::UnsafeEntry {
            entry: entry.to_string(),
            reason: format!(
                "{size} bytes uncompressed, more than the limit of {} bytes per entry",
                limits.max_entry_bytes
            ),
        }
    } else {
        FmuError::ArchiveLimit(format!(
            "entry '{entry}' brings the uncompressed total past {} bytes ({total_so_far} before it)",
            limits.max_total_bytes
        ))
    }
}

/// Copies at most `limit` bytes; one byte more is an `ErrorKind::FileTooLarge` error.
fn copy_limited(reader: &mut impl Read, out: &mut impl Write, limit: u64) -> io::Result<u64> {
    let copied = io::copy(&mut reader.take(limit + 1), out)?;
    if copied > limit {
        return Err(io::Error::from(io::ErrorKind::FileTooLarge));
    }
    out.flush()?;
    Ok(copied)
}

/// The entry's name as a safe relative path, or the reason it is refused.
fn safe_relative_path<R: Read>(entry: &zip::read::ZipFile<'_, R>) -> Result<PathBuf, String> {
    let raw = entry.name_raw();
    if raw.contains(&b'\\') {
        return Err("backslash in entry name (FMI requires forward slashes)".into());
    }
    if raw.contains(&0) {
        return Err("NUL byte in entry name".into());
    }
    let name = std::str::from_utf8(raw).map_err(|_| "entry name is not UTF-8".to_string())?;
    if name.starts_with('/') {
        return Err("absolute path".into());
    }
    let path = Path::new(name);
    if path.components().any(|c| c == Component::ParentDir) {
        return Err("'..' component escapes the FMU directory".into());
    }
    let enclosed = entry
        .enclosed_name()
        .ok_or_else(|| "path escapes the FMU directory".to_string())?;
    if enclosed.as_os_str().is_empty() {
        return Err("empty entry name".into());
    }
    Ok(enclosed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Seek, SeekFrom};
    use zip::write::SimpleFileOptions;

    const XML: &str = "<?xml version=\"1.0\"?>\n<fmiModelDescription fmiVersion=\"2.0\"/>\n";
    const BINARY: &str = "binaries/linux64/m.so";

    /// An archive of `entries` (name, bytes), deflated.
    fn archive(dir: &Path, entries: &[(&str, Vec<u8>)]) -> PathBuf {
        let path = dir.join("m.fmu");
        let mut zip = zip::ZipWriter::new(File::create(&path).unwrap());
        let opts = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
        for (name, bytes) in entries {
            zip.start_file(*name, opts).unwrap();
            zip.write_all(bytes).unwrap();
        }
        zip.finish().unwrap();
        path
    }

    /// Pseudo-random bytes (they do not compress, like machine code).
    fn noise(n: usize) -> Vec<u8> {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect()
    }

    #[test]
    fn the_model_description_is_read_without_inflating_the_binary() {
        let dir = tempfile::tempdir().unwrap();
        let path = archive(
            dir.path(),
            &[
                ("modelDescription.xml", XML.as_bytes().to_vec()),
                (BINARY, noise(200_000)),
            ],
        );
        // Corrupt the binary's compressed data: extraction inflates it and fails on it, the
        // model description alone never touches it.
        let start = {
            let mut zip = zip::ZipArchive::new(File::open(&path).unwrap()).unwrap();
            let entry = zip.by_name(BINARY).unwrap();
            entry.data_start().unwrap()
        };
        let mut f = OpenOptions::new().write(true).open(&path).unwrap();
        f.seek(SeekFrom::Start(start + 1000)).unwrap();
        f.write_all(&[0xff; 4096]).unwrap();
        drop(f);
        assert!(
            ExtractedFmu::open(&path).is_err(),
            "extraction inflates the binary"
        );
        assert_eq!(read_model_description(&path).unwrap(), XML);
    }

    #[test]
    fn entries_are_checked_as_extraction_checks_them() {
        let dir = tempfile::tempdir().unwrap();
        for bad in ["../evil.so", "/abs.so", "binaries\\linux64\\m.so"] {
            let path = archive(
                dir.path(),
                &[
                    ("modelDescription.xml", XML.as_bytes().to_vec()),
                    (bad, vec![1, 2, 3]),
                ],
            );
            let err = read_model_description(&path).unwrap_err();
            assert!(matches!(err, FmuError::UnsafeEntry { .. }), "{bad}: {err}");
        }
        let path = archive(dir.path(), &[(BINARY, vec![0; 10])]);
        let err = read_model_description(&path).unwrap_err().to_string();
        assert!(err.contains("missing"), "{err}");
        // Declared sizes count against the limits, without inflating anything.
        let path = archive(
            dir.path(),
            &[
                ("modelDescription.xml", XML.as_bytes().to_vec()),
                (BINARY, vec![0; 5000]),
            ],
        );
        let tight = Limits {
            max_entry_bytes: 4000,
            ..Limits::default()
        };
        assert!(read_model_description_with_limits(&path, tight).is_err());
        let tiny = Limits {
            max_entry_bytes: 10,
            ..Limits::default()
        };
        let only_xml = archive(
            dir.path(),
            &[("modelDescription.xml", XML.as_bytes().to_vec())],
        );
        assert!(read_model_description_with_limits(&only_xml, tiny).is_err());
    }
}
