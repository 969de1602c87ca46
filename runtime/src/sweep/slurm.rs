//! `trrex sweep <study> --slurm [--submit]`: the study as a Slurm array job (one shard per
//! task, each task running `trrex sweep --shard "$SLURM_ARRAY_TASK_ID/N"` on its CPUs, so a
//! single task can be re-run with `sbatch --array=K`) plus a merge job that runs when every task has succeeded
//! (`--dependency=afterok`) and writes the same result file a local run writes.
//!
//! The scripts call this `trrex` binary and the study by absolute paths, so on a real cluster
//! both (and the FMU, the scripts and the output folder) must be on a file system the compute
//! nodes share. Cluster-specific settings (partition, account, time, memory, more `#SBATCH`
//! lines) come from the study's `[slurm]` table or the command line.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::output::shard_path;
use super::study::{SlurmSettings, Study};
use crate::error::MasterError;

/// The job scripts written for a study.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmJob {
    /// Folder of the scripts and logs.
    pub dir: PathBuf,
    /// The array job script.
    pub array: PathBuf,
    /// The merge job script.
    pub merge: PathBuf,
    /// Array tasks (shards).
    pub tasks: usize,
    /// The merged result file.
    pub out: PathBuf,
}

/// What the scripts run: absolute paths of the binary, study and result file.
pub struct JobPaths<'a> {
    /// The `trrex` binary.
    pub trrex: &'a Path,
    /// The study file.
    pub study: &'a Path,
    /// The merged result file.
    pub out: &'a Path,
}

/// Quotes a word for bash (single quotes; a quote inside becomes `'\''`).
fn sh(word: &str) -> String {
    format!("'{}'", word.replace('\'', r"'\''"))
}

fn absolute(p: &Path) -> Result<PathBuf, MasterError> {
    std::path::absolute(p)
        .map_err(|e| MasterError::Config(format!("cannot make {} absolute: {e}", p.display())))
}

/// Writes `<out>.slurm/array.sbatch` and `merge.sbatch` for the study. `tasks` overrides
/// `[slurm] tasks` [default: min(cases, 8)]; `extra` lines are added to both scripts.
pub fn write_scripts(
    study: &Study,
    paths: &JobPaths<'_>,
    tasks: Option<usize>,
    extra: &[String],
) -> Result<SlurmJob, MasterError> {
    let s: &SlurmSettings = &study.slurm;
    let n = study.cases.len();
    let tasks = tasks.or(s.tasks).unwrap_or(n.min(8)).clamp(1, n.max(1));
    let cpus = s.cpus_per_task.unwrap_or(1).max(1);
    let (trrex, study_file, out) = (
        absolute(paths.trrex)?,
        absolute(paths.study)?,
        absolute(paths.out)?,
    );
    let dir = out.with_extension("slurm");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs)
        .map_err(|e| MasterError::Results(format!("cannot create {}: {e}", logs.display())))?;
    let cwd = absolute(Path::new("."))?;
    let mut common = vec![format!("--chdir={}", cwd.display())];
    let optional = [
        ("--time", &s.time),
        ("--partition", &s.partition),
        ("--account", &s.account),
        ("--mem", &s.mem),
    ];
    for (flag, v) in optional {
        if let Some(v) = v {
            common.push(format!("{flag}={v}"));
        }
    }
    common.extend(s.options.iter().cloned());
    common.extend(extra.iter().cloned());
    let directives = |own: &[String]| {
        own.iter()
            .chain(&common)
            .map(|o| format!("#SBATCH {o}\n"))
            .collect::<String>()
    };
    let header = |what: &str| {
        format!(
            "# Written by `trrex sweep {} --slurm`: {what}.\n# Submit with `trrex sweep ... --slurm --submit`, or sbatch array.sbatch, then\n# sbatch --dependency=afterok:<array job id> merge.sbatch\nset -euo pipefail\n",
            study_file.display()
        )
    };
    let array = format!(
        "#!/bin/bash\n{}{}exec {} sweep {} --out {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{tasks}\" \\\n    --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\"{}\n",
        directives(&[
            format!("--job-name=trrex-{}", study.name),
            format!("--array=0-{}", tasks - 1),
            format!("--cpus-per-task={cpus}"),
            format!("--output={}/%x-%A_%a.out", logs.display()),
        ]),
        header(&format!(
            "{n} cases of study '{}' in {tasks} shards, one per array task; task K writes {} \
             (re-run one task with sbatch --array=K)",
            study.name,
            shard_path(&out, 0, tasks).display()
        ))
        .replace(".shard-0-of-", ".shard-K-of-"),
        sh(&trrex.to_string_lossy()),
        sh(&study_file.to_string_lossy()),
        sh(&out.to_string_lossy()),
        // `--isolate` on the submitting command line (or `[study] isolate`) reaches the tasks.
        if study.isolate { " --isolate" } else { "" },
    );
    let merge = format!(
        "#!/bin/bash\n{}{}exec {} sweep merge {} --out {} --shards {tasks}\n",
        directives(&[
            format!("--job-name=trrex-{}-merge", study.name),
            "--cpus-per-task=1".into(),
            format!("--output={}/%x-%j.out", logs.display()),
        ]),
        header(&format!(
            "joins the {tasks} shard files into {}",
            out.display()
        )),
        sh(&trrex.to_string_lossy()),
        sh(&study_file.to_string_lossy()),
        sh(&out.to_string_lossy()),
    );
    let write = |name: &str, text: &str| -> Result<PathBuf, MasterError> {
        let p = dir.join(name);
        std::fs::write(&p, text)
            .map_err(|e| MasterError::Results(format!("cannot write {}: {e}", p.display())))?;
        Ok(p)
    };
    Ok(SlurmJob {
        array: write("array.sbatch", &array)?,
        merge: write("merge.sbatch", &merge)?,
        dir,
        tasks,
        out,
    })
}

/// `sbatch --parsable` of a script (with more arguments): the job id.
fn sbatch(args: &[String], script: &Path) -> Result<String, MasterError> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| {
            MasterError::Config(format!(
                "cannot run sbatch ({e}): is Slurm installed and on PATH here?"
            ))
        })?;
    if !output.status.success() {
        return Err(MasterError::Config(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    // `--parsable` prints "<id>" or "<id>;<cluster>".
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(MasterError::Config(format!(
            "sbatch printed no job id: '{}'",
            text.trim()
        )));
    }
    Ok(id)
}

/// Submits the array job, then the merge job depending on it; returns both job ids.
pub fn submit(job: &SlurmJob) -> Result<(String, String), MasterError> {
    let array = sbatch(&[], &job.array)?;
    let merge = sbatch(&[format!("--dependency=afterok:{array}")], &job.merge)?;
    Ok((array, merge))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_quoted_for_bash() {
        assert_eq!(sh("a b"), "'a b'");
        assert_eq!(sh("it's"), r"'it'\''s'");
    }
}
