//! The result file of a study: one CSV row per case, in case order, written so that the same
//! study gives the same bytes however it ran (1 or many threads, shards, Slurm, resumed).
//!
//! # Columns
//! `case` (0-based position in the study), the case's own values, the `[derive]`d values, with
//! a search `max_<p>`/`min_<p>`, `search`, `runs`, `failed_at`, `failure` and the
//! `[search.at_failure]` metrics, then the `[metrics]`, `stopped` (why a run ended before the
//! stop time, e.g. the mission's `sim.stop`), `error` (empty when the case succeeded) and
//! `key` (hash of the study and the case's values).
//!
//! # Streaming and resuming
//! While a sweep runs, each finished row is appended and flushed, in the order cases finish;
//! when every case is done the file is rewritten in case order (through a temporary file and
//! a rename, so it is never half written). A sweep that finds its file already there keeps
//! the rows whose key belongs to the study and runs only the other cases; rows of another
//! version of the study (different columns or keys) stop it unless told to start afresh.

use std::collections::{HashMap, HashSet};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::case::SEARCH_COLUMNS;
use super::study::Study;
use crate::error::MasterError;

/// The header of a study's result file.
pub fn header(study: &Study) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(study.columns.iter().cloned());
    h.extend(study.derive.iter().map(|d| d.name.clone()));
    if let Some(s) = &study.search {
        h.push(s.column());
        h.extend(SEARCH_COLUMNS[1..].iter().map(|c| c.to_string()));
        h.extend(s.at_failure.iter().map(|m| m.name.clone()));
    }
    h.extend(study.metrics.iter().map(|m| m.name.clone()));
    h.extend(["stopped", "error", "key"].map(String::from));
    h
}

/// One row of a result file (all cells, `case` first and `key` last).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Row {
    /// The case's position in the study.
    pub case: usize,
    /// Every cell, as written.
    pub cells: Vec<String>,
}

impl Row {
    /// The row's key (last cell).
    pub fn key(&self) -> &str {
        self.cells.last().map_or("", String::as_str)
    }

    /// The error cell (empty when the case succeeded).
    pub fn error(&self) -> &str {
        &self.cells[self.cells.len() - 2]
    }
}

fn io(path: &Path, e: impl std::fmt::Display) -> MasterError {
    MasterError::Results(format!("{}: {e}", path.display()))
}

fn writer<W: Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .quote_style(csv::QuoteStyle::Necessary)
        .from_writer(w)
}

/// The folder of `path` (`.` for a bare file name).
fn folder(path: &Path) -> &Path {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    dir.unwrap_or(Path::new("."))
}

/// Name prefix of the temporary file a rewrite of `path` goes through: `.results.csv.`, so a
/// file left behind by a process killed mid-rewrite is recognisably ours (and hidden).
fn partial_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map_or("results".into(), |n| n.to_string_lossy());
    format!(".{name}.")
}

/// Suffix of those temporary files.
const PARTIAL_SUFFIX: &str = ".partial";

/// Writes `rows` (sorted by case) under `header` to `path`, atomically: through a temporary
/// file beside it (`.<name>.XXXXXX.partial`), renamed over `path` when complete.
pub fn write_sorted(path: &Path, header: &[String], rows: &mut [Row]) -> Result<(), MasterError> {
    rows.sort_by_key(|r| r.case);
    let tmp = tempfile::Builder::new()
        .prefix(&partial_prefix(path))
        .suffix(PARTIAL_SUFFIX)
        .tempfile_in(folder(path))
        .map_err(|e| io(path, e))?;
    {
        let mut w = writer(BufWriter::new(tmp.as_file()));
        w.write_record(header).map_err(|e| io(path, e))?;
        for r in rows.iter() {
            w.write_record(&r.cells).map_err(|e| io(path, e))?;
        }
        w.flush().map_err(|e| io(path, e))?;
    }
    tmp.persist(path).map_err(|e| io(path, e.error))?;
    Ok(())
}

/// Reads a result file: its header and rows. A last row cut short (the process was killed
/// while writing it: too few cells, or no line end after it, which would leave a key cut
/// short) is dropped; any other malformed row is an error.
pub fn read(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>), MasterError> {
    let bytes = std::fs::read(path).map_err(|e| io(path, e))?;
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(bytes.as_slice());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| io(path, e))?
        .iter()
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    let mut short = None;
    for (i, r) in reader.records().enumerate() {
        let r = r.map_err(|e| io(path, e))?;
        if let Some(line) = short {
            return Err(io(
                path,
                format!(
                    "row {line} has {} cells, the header {}",
                    r.len(),
                    header.len()
                ),
            ));
        }
        if r.len() != header.len() {
            short = Some(i + 2);
            continue;
        }
        rows.push(r.iter().map(String::from).collect());
    }
    // Every row this module writes ends with a line end.
    if short.is_none() && !rows.is_empty() && !bytes.ends_with(b"\n") {
        rows.pop();
    }
    Ok((header, rows))
}

/// Appends finished rows to the result file as cases finish, each one flushed.
pub struct Appender {
    path: PathBuf,
    out: csv::Writer<File>,
}

impl Appender {
    /// Appends one row and flushes it to the file.
    pub fn append(&mut self, row: &Row) -> Result<(), MasterError> {
        self.out
            .write_record(&row.cells)
            .and_then(|()| self.out.flush().map_err(Into::into))
            .map_err(|e| io(&self.path, e))
    }
}

/// The rows of `path` that belong to the study (by key, re-numbered in the study's order),
/// after checking the file was written by this version of the study.
pub fn rows_of_study(
    path: &Path,
    header: &[String],
    keys: &HashMap<&str, usize>,
) -> Result<Vec<Row>, MasterError> {
    let (found, rows) = read(path)?;
    let again = "delete it, choose another --out, or pass --restart to start afresh";
    if found != header {
        return Err(MasterError::Config(format!(
            "{} holds results of a different study or version of it (its columns are {}; \
             this study writes {}): {again}",
            path.display(),
            found.join(","),
            header.join(",")
        )));
    }
    let mut out = Vec::with_capacity(rows.len());
    let mut seen = HashSet::new();
    for mut cells in rows {
        let key = cells.last().cloned().unwrap_or_default();
        let Some(&case) = keys.get(key.as_str()) else {
            return Err(MasterError::Config(format!(
                "{} holds a row (case {}) that this version of the study does not produce \
                 (key {key}: the FMU, script, parameters, metrics or the case's values changed): \
                 {again}",
                path.display(),
                cells.first().map_or("?", String::as_str)
            )));
        };
        if !seen.insert(case) {
            continue;
        }
        cells[0] = case.to_string();
        out.push(Row { case, cells });
    }
    Ok(out)
}

/// Prepares the result file for a sweep: keeps the rows it already holds (see
/// [`rows_of_study`]) unless `restart`, rewrites it with only those, and opens it for
/// appending.
pub fn open(
    path: &Path,
    header: &[String],
    keys: &HashMap<&str, usize>,
    restart: bool,
) -> Result<(Vec<Row>, Appender), MasterError> {
    remove_partials(path);
    let mut kept = if path.exists() && !restart {
        rows_of_study(path, header, keys)?
    } else {
        Vec::new()
    };
    write_sorted(path, header, &mut kept)?;
    let file = OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| io(path, e))?;
    let out = csv::WriterBuilder::new()
        .quote_style(csv::QuoteStyle::Necessary)
        .has_headers(false)
        .from_writer(file);
    Ok((
        kept,
        Appender {
            path: path.to_path_buf(),
            out,
        },
    ))
}

/// Removes the temporary files of rewrites of `path` that a killed sweep left behind (a
/// SIGKILL skips the destructor that deletes them). Only files named by [`write_sorted`] are
/// touched; a file that cannot be removed stays, and nothing depends on its absence.
fn remove_partials(path: &Path) {
    let prefix = partial_prefix(path);
    let Ok(entries) = std::fs::read_dir(folder(path)) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with(&prefix) && name.ends_with(PARTIAL_SUFFIX) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The file of shard `k` of `n` beside the study's result file `out`:
/// `results.csv` → `results.shard-2-of-4.csv`.
pub fn shard_path(out: &Path, k: usize, n: usize) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("results".into(), |s| s.to_string_lossy().into_owned());
    let ext = out
        .extension()
        .map_or("csv".into(), |e| e.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}.shard-{k}-of-{n}.{ext}"))
}

/// Joins shard files into the study's result file, checking that together they hold every
/// case of the study exactly once. Returns the number of rows written.
pub fn merge(study: &Study, shards: &[PathBuf], out: &Path) -> Result<usize, MasterError> {
    if shards.is_empty() {
        return Err(MasterError::Config("no shard files to merge".into()));
    }
    let header = header(study);
    let keys: HashMap<&str, usize> = study
        .cases
        .iter()
        .map(|c| (c.key.as_str(), c.index))
        .collect();
    let mut rows: HashMap<usize, Row> = HashMap::new();
    for path in shards {
        for row in rows_of_study(path, &header, &keys)? {
            rows.entry(row.case).or_insert(row);
        }
    }
    let missing: Vec<usize> = (0..study.cases.len())
        .filter(|i| !rows.contains_key(i))
        .collect();
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().take(10).map(usize::to_string).collect();
        let more = if missing.len() > 10 { ", …" } else { "" };
        return Err(MasterError::Config(format!(
            "the shard files lack {} of the study's {} cases ({}{more}): a shard has not \
             finished or failed; re-run it (it resumes) and merge again",
            missing.len(),
            study.cases.len(),
            list.join(", ")
        )));
    }
    let mut rows: Vec<Row> = rows.into_values().collect();
    write_sorted(out, &header, &mut rows)?;
    Ok(rows.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(case: usize, key: &str) -> Row {
        Row {
            case,
            cells: vec![
                case.to_string(),
                "x, \"q\"".into(),
                String::new(),
                key.into(),
            ],
        }
    }

    #[test]
    fn files_are_rewritten_sorted_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        let header: Vec<String> = ["case", "v", "error", "key"].map(String::from).to_vec();
        let mut rows = vec![row(2, "k2"), row(0, "k0")];
        write_sorted(&path, &header, &mut rows).unwrap();
        let (h, back) = read(&path).unwrap();
        assert_eq!(h, header);
        assert_eq!(back[0], row(0, "k0").cells);
        assert_eq!(back[1][1], "x, \"q\"");
        // Resuming keeps the study's rows, renumbered; a row of another study is refused.
        let keys: HashMap<&str, usize> = [("k0", 5), ("k2", 1)].into_iter().collect();
        let (kept, mut app) = open(&path, &header, &keys, false).unwrap();
        assert_eq!(kept.iter().map(|r| r.case).collect::<Vec<_>>(), [1, 5]);
        app.append(&row(7, "k7")).unwrap();
        let e = rows_of_study(&path, &header, &keys)
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not produce") && e.contains("k7"), "{e}");
        let other: Vec<String> = ["case", "w", "error", "key"].map(String::from).to_vec();
        let e = rows_of_study(&path, &other, &keys).unwrap_err().to_string();
        assert!(e.contains("different study"), "{e}");
        // Starting afresh empties it.
        let (kept, _) = open(&path, &header, &keys, true).unwrap();
        assert!(kept.is_empty());
        assert_eq!(read(&path).unwrap().1.len(), 0);
    }

    #[test]
    fn a_rewrite_left_behind_by_a_kill_is_removed_by_the_next_run() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        let header: Vec<String> = ["case", "v", "error", "key"].map(String::from).to_vec();
        write_sorted(&path, &header, &mut [row(0, "k0")]).unwrap();
        // What a SIGKILL during the rewrite leaves, and files that are not ours.
        let left = dir.path().join(".r.csv.a1B2c3.partial");
        let others = [".s.csv.x.partial", "r.csv.partial", ".r.csv.notes"];
        std::fs::write(&left, "case,v\n0,").unwrap();
        for o in others {
            std::fs::write(dir.path().join(o), "").unwrap();
        }
        let keys: HashMap<&str, usize> = [("k0", 0)].into_iter().collect();
        let (kept, _) = open(&path, &header, &keys, false).unwrap();
        assert_eq!(kept.len(), 1);
        assert!(!left.exists(), "the partial rewrite of r.csv was left");
        for o in others {
            assert!(dir.path().join(o).exists(), "{o} is not ours, yet removed");
        }
        // The rewrite itself leaves only the result file (and the others).
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(PARTIAL_SUFFIX) && n.starts_with(".r.csv."))
            .collect();
        assert!(names.is_empty(), "{names:?}");
    }

    #[test]
    fn a_row_cut_short_at_the_end_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.csv");
        std::fs::write(&path, "case,v,key\n0,1,a\n1,2").unwrap();
        let (_, rows) = read(&path).unwrap();
        assert_eq!(rows.len(), 1);
        // Cut inside the key: as many cells as the header, but no line end.
        std::fs::write(&path, "case,v,key\n0,1,a\n1,2,b7f").unwrap();
        let (_, rows) = read(&path).unwrap();
        assert_eq!(rows, [["0", "1", "a"]]);
        std::fs::write(&path, "case,v,key\n0,1,a\n1,2,b7f\n").unwrap();
        assert_eq!(read(&path).unwrap().1.len(), 2);
        std::fs::write(&path, "case,v,key\n0,1\n1,2,b\n").unwrap();
        assert!(
            read(&path).is_err(),
            "a short row in the middle is corruption"
        );
    }

    #[test]
    fn shard_files_sit_beside_the_result_file() {
        assert_eq!(
            shard_path(Path::new("out/peak.csv"), 1, 4),
            Path::new("out/peak.shard-1-of-4.csv")
        );
    }
}
