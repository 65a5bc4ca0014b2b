//! Parameter sweeps: a plan of criterion × model-variant × start solves, run by a pool of
//! worker processes on this machine or as a Slurm job array, resumable, and collected into one
//! tidy table with figures.
//!
//! - [`plan`]: the plan file (axes over model-file fields, criteria, starts) and the jobs it
//!   expands to, each with a stable index and id.
//! - [`variant`]: the model file of each grid point (the base model's text with the swept
//!   fields set, derived quantities following them, provenance extended).
//! - [`run`]: the sweep directory (set up once, checked on every later run), one job
//!   (`pedalopt sweep run-one`), the local pool, and every job's status.
//! - [`slurm`]: the job-array script and its submission.
//! - [`collect`]: the table (`results.csv`), the Markdown summary and the figures.
//!
//! # The sweep directory
//!
//! ```text
//! DIR/sweep.json              format version, the resolved plan, its hash, the base model's
//!                             hash, every point (axis values, model file hash) and job
//! DIR/plan.toml               the plan's text as it was planned
//! DIR/points/p000.toml …      each point's model file
//! DIR/jobs/p000-ACT10-s1/     one job's result: what `pedalopt solve` writes, plus
//!                             job.json (the job, its model hash, a hash of every file);
//!                             or failure.json when the solve stopped with an error
//! DIR/jobs/<id>.partial-<pid> a job being written (renamed into place when complete)
//! DIR/jobs/<id>.running       who is writing it (host and process), while it runs
//! DIR/slurm/                  the job-array script, submissions, the jobs' logs
//! DIR/results.csv, summary.md, figures/   `pedalopt sweep collect`
//! ```
//!
//! A job's directory is complete or absent ([`crate::io::result_dir::ResultDir`]). A job is
//! done when its directory exists and [`run::verify_job`] accepts it: `job.json` names this
//! plan's job and the point's model hash, and every file it lists has the recorded hash. Any
//! other state (absent, half-written by a killed run, or a directory that fails the check) is
//! redone; nothing else is. Each solve is deterministic and depends only on its job (no job
//! starts from another's result), so a local run, a resumed run and a Slurm array write the
//! same `solution.json` for the same job, whichever order or machine they ran in.

pub mod collect;
pub mod plan;
pub mod run;
pub mod slurm;
pub mod variant;

use std::path::PathBuf;

/// Format version of `sweep.json` and `job.json`.
pub const SWEEP_FORMAT_VERSION: u32 = 1;

/// Why a sweep cannot be planned, run or collected. Each names the file or field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    #[error("cannot read the sweep plan {}: {source}", .path.display())]
    ReadPlan {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A plan that does not parse or fails a check: the message names the field.
    #[error("sweep plan {}: {message}", .path.display())]
    Plan { path: PathBuf, message: String },
    /// A point's model file that the model loader refuses.
    #[error("sweep point {point}: the model variant is not a valid model: {message}")]
    Variant { point: String, message: String },
    /// The sweep directory holds another plan's sweep, or is not a sweep directory.
    #[error("{}: {message}", .dir.display())]
    Directory { dir: PathBuf, message: String },
    /// `--job K` beyond the plan's jobs.
    #[error("--job {index}: the plan has {count} jobs (0 to {})", .count.saturating_sub(1))]
    NoSuchJob { index: usize, count: usize },
    #[error("{}: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    ResultDir(#[from] crate::io::result_dir::ResultDirError),
    #[error(transparent)]
    Json(#[from] crate::io::IoError),
    /// Starting or waiting for a worker process or `sbatch`.
    #[error("{what}: {source}")]
    Process {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// `sbatch` refused the script.
    #[error("sbatch failed ({status}): {stderr}")]
    Submit { status: String, stderr: String },
    /// A figure or the report could not be written.
    #[error("{0}")]
    Report(String),
}

pub(crate) fn io_error(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    }
}
