//! The sweep as a Slurm job array: one array task per job that is not done yet, each running
//! `pedalopt sweep run-one PLAN --job $SLURM_ARRAY_TASK_ID --out DIR` (the same function
//! the local pool's workers run, so the two write the same results).
//!
//! The script is `DIR/slurm/sweep.sbatch`; the tasks' standard output and error go to
//! `DIR/slurm/logs/<array job>_<task>.log`; each submission is appended to
//! `DIR/slurm/submissions.txt` (array job id and the array). Only the jobs that are not done
//! are in the array, so submitting again after some tasks failed resubmits those.

use super::SweepError;
use super::run::{JobStatus, SweepDir, status};
use std::path::{Path, PathBuf};

/// Options of the job array.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    /// `--partition` (the cluster's default when `None`).
    pub partition: Option<String>,
    /// `--time` limit per task, in Slurm's syntax (e.g. `00:30:00`).
    pub time: Option<String>,
    /// `--cpus-per-task` (a solve uses one core).
    pub cpus_per_task: u32,
}

/// `0-3,5,8-9` for the sorted indices.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    parts.join(",")
}

/// The script's text for the array `indices`.
pub fn script(
    sweep: &SweepDir,
    program: &Path,
    indices: &[usize],
    options: &SlurmOptions,
) -> String {
    let dir = &sweep.dir;
    let quote = |p: &Path| shell_quote(&p.display().to_string());
    let mut s = String::from("#!/bin/bash\n");
    s += &format!(
        "# Written by `pedalopt sweep --slurm` ({}) for the sweep {} (plan {}).\n",
        crate::io::result_dir::tool_version(),
        sweep.record.plan.name,
        sweep.record.plan.hash
    );
    s += &format!(
        "# {} of its {} jobs are in the array.\n",
        indices.len(),
        sweep.record.jobs.len()
    );
    s += &format!(
        "#SBATCH --job-name={}\n",
        shell_word(&format!("pedalopt-{}", sweep.record.plan.name))
    );
    s += &format!("#SBATCH --array={}\n", array_spec(indices));
    s += "#SBATCH --ntasks=1\n";
    s += &format!("#SBATCH --cpus-per-task={}\n", options.cpus_per_task.max(1));
    if let Some(p) = &options.partition {
        s += &format!("#SBATCH --partition={}\n", shell_word(p));
    }
    if let Some(t) = &options.time {
        s += &format!("#SBATCH --time={}\n", shell_word(t));
    }
    s += &format!("#SBATCH --output={}/slurm/logs/%A_%a.log\n", dir.display());
    s += &format!("#SBATCH --chdir={}\n", dir.display());
    s += "set -eu\n";
    s += &format!(
        "exec {} sweep run-one {} --job \"$SLURM_ARRAY_TASK_ID\" --out {}\n",
        quote(program),
        quote(&dir.join("plan.toml")),
        quote(dir)
    );
    s
}

fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// A value for an `#SBATCH` line: no white space or quotes (Slurm does not unquote them).
fn shell_word(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_whitespace() || "'\"".contains(c) {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// Indices of the jobs that are not done (pending, interrupted, invalid). A job that is
/// running is refused: it would be solved twice.
pub fn jobs_to_submit(sweep: &SweepDir) -> Result<Vec<usize>, SweepError> {
    let mut out = Vec::new();
    for job in &sweep.record.jobs {
        match status(sweep, job) {
            JobStatus::Done { .. } => {}
            JobStatus::Running { host, pid } => {
                return Err(SweepError::Directory {
                    dir: sweep.dir.clone(),
                    message: format!(
                        "job {} is being solved (process {pid} on {host}); submit again when it has finished",
                        job.id
                    ),
                });
            }
            _ => out.push(job.index),
        }
    }
    Ok(out)
}

/// Write the script (and the log directory); returns its path.
pub fn write_script(
    sweep: &SweepDir,
    program: &Path,
    indices: &[usize],
    options: &SlurmOptions,
) -> Result<PathBuf, SweepError> {
    let slurm = sweep.dir.join("slurm");
    let logs = slurm.join("logs");
    std::fs::create_dir_all(&logs).map_err(super::io_error(&logs))?;
    let path = slurm.join("sweep.sbatch");
    crate::io::result_dir::write_file_atomic(
        &path,
        script(sweep, program, indices, options).as_bytes(),
    )?;
    Ok(path)
}

/// Submit the script with `sbatch --parsable`; returns the array job's id.
pub fn submit(sweep: &SweepDir, script: &Path, indices: &[usize]) -> Result<String, SweepError> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(script)
        .output()
        .map_err(|source| SweepError::Process {
            what: "running sbatch (is Slurm installed and on PATH?)".into(),
            source,
        })?;
    if !out.status.success() {
        return Err(SweepError::Submit {
            status: out.status.to_string(),
            stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() {
        return Err(SweepError::Submit {
            status: out.status.to_string(),
            stderr: format!("sbatch printed no job id (stdout {text:?})"),
        });
    }
    let log = sweep.dir.join("slurm").join("submissions.txt");
    let mut old = std::fs::read_to_string(&log).unwrap_or_default();
    old += &format!("{id} --array={}\n", array_spec(indices));
    crate::io::result_dir::write_file_atomic(&log, old.as_bytes())?;
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_compress_runs() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 4, 7, 9, 10]), "0,2-4,7,9-10");
        assert_eq!(array_spec(&[5]), "5");
        assert_eq!(array_spec(&[]), "");
    }

    #[test]
    fn quoting() {
        assert_eq!(shell_quote("/a b/it's"), "'/a b/it'\\''s'");
        assert_eq!(shell_word("my sweep"), "my_sweep");
    }
}
