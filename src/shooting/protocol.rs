//! The multi-start annealing protocol with a protocol-level checkpoint, so that a whole
//! protocol (not only one run) can be resumed.
//!
//! The runs and their seeds are exactly those of [`Annealer::multi_start`]: every initial
//! guess is annealed `runs_per_start` times ([`initial_run_seed`]), then the best point of
//! those runs starts `refine_runs` more runs ([`refine_run_seed`]). Each run is an
//! [`Annealer`] of its own, so its latest [`Checkpoint`] can be stored; the
//! [`ProtocolCheckpoint`] holds them all, with the problem's identity, the settings and the
//! initial guesses. Resuming continues every unfinished run from its checkpoint and starts
//! the runs that had not started; runs that had finished return their result without new
//! evaluations. The result is identical to an uninterrupted protocol with the same settings
//! (the annealer guarantees it per run, and the refine phase's start is recomputed from the
//! first phase's results — a refine run started from a different point, e.g. before a resume
//! with a larger budget changed the first phase, is restarted).
//!
//! Checkpoints are written with their wall-clock fields zeroed, so that the checkpoint file
//! of a run, like its other outputs, depends only on the seed and the settings. Wall-clock
//! times are reported separately ([`RunTiming`]); for a resumed protocol they cover the
//! resumed session only.

use crate::annealing::{
    AnnealError, AnnealResult, AnnealSettings, Annealer, Bounds, Checkpoint, MultiStart,
    MultiStartResult, RunPhase, RunSummary, initial_run_seed, refine_run_seed,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Version of the protocol checkpoint layout.
pub const PROTOCOL_FORMAT: u32 = 1;

/// Why a protocol cannot start, resume or store its checkpoint.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProtocolError {
    /// The checkpoint could not be serialised.
    #[error(transparent)]
    Serialise(serde_json::Error),
    #[error("cannot write checkpoint {}: {source}", .path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot read checkpoint {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A checkpoint file that is not a protocol checkpoint.
    #[error("checkpoint {}: {source}", .path.display())]
    Parse {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// A checkpoint file of another layout version.
    #[error("checkpoint {}: format {format} not supported (expected {PROTOCOL_FORMAT})", .path.display())]
    FileFormat { path: PathBuf, format: u32 },
    #[error("the protocol needs at least one initial guess")]
    NoStarts,
    #[error("runs_per_start must be at least 1")]
    NoRunsPerStart,
    /// A checkpoint (given to resume) of another layout version.
    #[error("checkpoint format {0} not supported (expected {PROTOCOL_FORMAT})")]
    CheckpointFormat(u32),
    #[error(
        "the checkpoint belongs to a different problem (model, criterion or shooting settings differ)"
    )]
    OtherProblem,
    #[error("the checkpoint was written with seed {found}, not {expected}")]
    OtherSeed { found: u64, expected: u64 },
    #[error("the checkpoint's multi-start protocol differs (runs_per_start, refine_runs)")]
    OtherMultiStart,
    #[error(
        "the checkpoint's initial guesses differ (give the same --start, --config and --seed as the interrupted run)"
    )]
    OtherStarts,
    /// The annealer refused the settings or the bounds.
    #[error(transparent)]
    Annealer(AnnealError),
    /// The protocol was interrupted (`ProtocolOptions::interrupt_after_checkpoints`).
    #[error("protocol interrupted")]
    Interrupted,
    /// A run failed.
    #[error("run {index}: {source}")]
    Run { index: usize, source: AnnealError },
}

/// One run of the protocol and its latest checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSlot {
    pub index: usize,
    pub phase: RunPhase,
    pub start_index: Option<usize>,
    pub refined_from: Option<usize>,
    pub repeat: usize,
    pub seed: u64,
    pub start: Vec<f64>,
    /// Latest checkpoint (wall-clock fields zeroed); `None` before the run's first one.
    pub checkpoint: Option<Checkpoint>,
}

/// The state of a whole protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolCheckpoint {
    pub format: u32,
    /// Identity of the problem (model, criterion, shooting settings apart from budgets): a
    /// checkpoint resumes only the problem that wrote it.
    pub problem: serde_json::Value,
    pub settings: AnnealSettings,
    pub multi_start: MultiStart,
    pub starts: Vec<Vec<f64>>,
    pub runs: Vec<RunSlot>,
}

impl ProtocolCheckpoint {
    /// Write atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<(), ProtocolError> {
        let text = serde_json::to_string(self).map_err(ProtocolError::Serialise)?;
        let mut tmp = path.as_os_str().to_os_string();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        std::fs::write(&tmp, text + "\n").map_err(|source| ProtocolError::Write {
            path: tmp.clone(),
            source,
        })?;
        std::fs::rename(&tmp, path).map_err(|source| ProtocolError::Write {
            path: path.to_path_buf(),
            source,
        })
    }

    pub fn load(path: &Path) -> Result<ProtocolCheckpoint, ProtocolError> {
        let text = std::fs::read_to_string(path).map_err(|source| ProtocolError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let c: ProtocolCheckpoint =
            serde_json::from_str(&text).map_err(|source| ProtocolError::Parse {
                path: path.to_path_buf(),
                source,
            })?;
        if c.format != PROTOCOL_FORMAT {
            return Err(ProtocolError::FileFormat {
                path: path.to_path_buf(),
                format: c.format,
            });
        }
        Ok(c)
    }

    /// Evaluations done so far, summed over runs.
    pub fn evaluations(&self) -> u64 {
        self.runs
            .iter()
            .filter_map(|r| r.checkpoint.as_ref())
            .map(|c| c.state.evaluations())
            .sum()
    }
}

/// Wall-clock times of one run (not reproducible; written to `timing.json`, never to files
/// that must be identical between runs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunTiming {
    pub index: usize,
    /// When the run started, from the start of the protocol (session) [s].
    pub start_offset_seconds: f64,
    /// Time the run took in this session [s].
    pub elapsed_seconds: f64,
    /// When the run found its best value, from the start of the protocol [s] (for a run
    /// resumed from a checkpoint, improvements found before the resume count as 0).
    pub best_found_at_seconds: f64,
}

/// Options of [`run_protocol`].
#[derive(Default)]
pub struct ProtocolOptions {
    /// Where to keep the protocol checkpoint (rewritten at every run checkpoint).
    pub checkpoint_path: Option<PathBuf>,
    /// For tests of resuming: abort after this many run checkpoints have been written, as a
    /// crash would (the checkpoint file keeps the state of the last write).
    pub interrupt_after_checkpoints: Option<u64>,
}

/// What a protocol produced.
#[derive(Debug, Clone)]
pub struct ProtocolOutcome {
    /// The runs and the best of them (the same as [`Annealer::multi_start`] returns).
    pub result: MultiStartResult,
    pub timing: Vec<RunTiming>,
    /// Wall-clock time of the whole protocol (this session) [s].
    pub wall_seconds: f64,
    /// The final protocol checkpoint.
    pub checkpoint: ProtocolCheckpoint,
}

impl ProtocolOutcome {
    /// When the protocol's best value was first found, from the start [s].
    pub fn time_to_best(&self) -> f64 {
        self.timing[self.result.best_run].best_found_at_seconds
    }
}

struct Shared<'p> {
    state: Mutex<ProtocolCheckpoint>,
    path: Option<&'p Path>,
    writes: AtomicU64,
    interrupt_after: Option<u64>,
    interrupted: AtomicBool,
    clock: Instant,
}

/// A checkpoint with its wall-clock fields set to zero.
fn without_timing(c: &Checkpoint) -> Result<Checkpoint, AnnealError> {
    let mut v = serde_json::to_value(c)?;
    if let Some(t) = v.pointer_mut("/state/timing") {
        let n = t["history_seconds"].as_array().map_or(0, |a| a.len());
        t["elapsed_seconds"] = serde_json::json!(0.0);
        t["history_seconds"] = serde_json::json!(vec![0.0; n]);
    }
    Ok(serde_json::from_value(v)?)
}

fn interrupted_error(path: Option<&Path>) -> AnnealError {
    AnnealError::CheckpointIo {
        path: path.map(Path::to_path_buf).unwrap_or_default(),
        source: std::io::Error::other("protocol interrupted"),
    }
}

impl Shared<'_> {
    fn store(&self, index: usize, c: &Checkpoint) -> Result<(), AnnealError> {
        if self.interrupted.load(Ordering::SeqCst) {
            return Err(interrupted_error(self.path));
        }
        let clean = without_timing(c)?;
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        st.runs[index].checkpoint = Some(clean);
        if let Some(p) = self.path {
            st.save(p).map_err(|m| AnnealError::CheckpointIo {
                path: p.to_path_buf(),
                source: std::io::Error::other(m),
            })?;
        }
        let n = self.writes.fetch_add(1, Ordering::SeqCst) + 1;
        if self.interrupt_after.is_some_and(|k| n >= k) {
            self.interrupted.store(true, Ordering::SeqCst);
            return Err(interrupted_error(self.path));
        }
        Ok(())
    }
}

fn best_of(results: &[&AnnealResult]) -> usize {
    let mut best = 0;
    for (i, r) in results.iter().enumerate() {
        if r.best_value < results[best].best_value {
            best = i;
        }
    }
    best
}

/// Run (or resume) the multi-start protocol.
///
/// `problem` identifies the objective (any JSON; compared on resume). `settings.seed` is the
/// protocol's seed; the budget fields of `settings` (`max_evaluations`, `max_wall_seconds`,
/// `checkpoint_interval`, `batch_size`) apply per run and may differ from the checkpoint's.
#[allow(clippy::too_many_arguments)]
pub fn run_protocol<F>(
    objective: &F,
    bounds: &Bounds,
    settings: &AnnealSettings,
    multi_start: &MultiStart,
    starts: &[Vec<f64>],
    problem: serde_json::Value,
    resume: Option<ProtocolCheckpoint>,
    options: &ProtocolOptions,
) -> Result<ProtocolOutcome, ProtocolError>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    if starts.is_empty() {
        return Err(ProtocolError::NoStarts);
    }
    if multi_start.runs_per_start == 0 {
        return Err(ProtocolError::NoRunsPerStart);
    }
    let mut slots = Vec::new();
    for (s, x) in starts.iter().enumerate() {
        for r in 0..multi_start.runs_per_start {
            slots.push(RunSlot {
                index: slots.len(),
                phase: RunPhase::Initial,
                start_index: Some(s),
                refined_from: None,
                repeat: r,
                seed: initial_run_seed(settings.seed, s, r),
                start: x.clone(),
                checkpoint: None,
            });
        }
    }
    let n_initial = slots.len();
    for r in 0..multi_start.refine_runs {
        slots.push(RunSlot {
            index: slots.len(),
            phase: RunPhase::Refine,
            start_index: None,
            refined_from: None,
            repeat: r,
            seed: refine_run_seed(settings.seed, r),
            start: Vec::new(),
            checkpoint: None,
        });
    }
    if let Some(old) = &resume {
        if old.format != PROTOCOL_FORMAT {
            return Err(ProtocolError::CheckpointFormat(old.format));
        }
        if old.problem != problem {
            return Err(ProtocolError::OtherProblem);
        }
        if old.settings.seed != settings.seed {
            return Err(ProtocolError::OtherSeed {
                found: old.settings.seed,
                expected: settings.seed,
            });
        }
        if old.multi_start.runs_per_start != multi_start.runs_per_start
            || old.multi_start.refine_runs != multi_start.refine_runs
        {
            return Err(ProtocolError::OtherMultiStart);
        }
        if old.starts != starts {
            return Err(ProtocolError::OtherStarts);
        }
        for (slot, o) in slots.iter_mut().zip(&old.runs) {
            if o.index == slot.index && o.seed == slot.seed {
                slot.start.clone_from(&o.start);
                slot.checkpoint.clone_from(&o.checkpoint);
            }
        }
    }
    let shared = Shared {
        state: Mutex::new(ProtocolCheckpoint {
            format: PROTOCOL_FORMAT,
            problem,
            settings: settings.clone(),
            multi_start: multi_start.clone(),
            starts: starts.to_vec(),
            runs: slots.clone(),
        }),
        path: options.checkpoint_path.as_deref(),
        writes: AtomicU64::new(0),
        interrupt_after: options.interrupt_after_checkpoints,
        interrupted: AtomicBool::new(false),
        clock: Instant::now(),
    };
    if let Some(p) = shared.path {
        shared.state.lock().unwrap().save(p)?;
    }
    let phase1 = run_slots(
        objective,
        bounds,
        settings,
        &slots[..n_initial],
        &shared,
        multi_start.parallel_runs,
    )?;
    let mut done = phase1;
    if multi_start.refine_runs > 0 {
        let results: Vec<&AnnealResult> = done.iter().map(|(r, _)| r).collect();
        let from = best_of(&results);
        let start = done[from].0.best_point.clone();
        let mut refine: Vec<RunSlot> = slots[n_initial..].to_vec();
        {
            let mut st = shared.state.lock().unwrap();
            for slot in &mut refine {
                if slot.start != start {
                    slot.checkpoint = None;
                }
                slot.start.clone_from(&start);
                slot.refined_from = Some(from);
                st.runs[slot.index] = slot.clone();
            }
        }
        done.extend(run_slots(
            objective,
            bounds,
            settings,
            &refine,
            &shared,
            multi_start.parallel_runs,
        )?);
        slots.splice(n_initial.., refine);
    }
    let final_state = shared.state.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = &options.checkpoint_path {
        final_state.save(p)?;
    }
    let results: Vec<&AnnealResult> = done.iter().map(|(r, _)| r).collect();
    let best_run = best_of(&results);
    let runs: Vec<RunSummary> = slots
        .iter()
        .zip(&done)
        .map(|(s, (r, _))| RunSummary {
            index: s.index,
            phase: s.phase,
            start_index: s.start_index,
            refined_from: s.refined_from,
            repeat: s.repeat,
            seed: s.seed,
            start: s.start.clone(),
            result: r.clone(),
        })
        .collect();
    let timing = done.iter().map(|(_, t)| t.clone()).collect();
    Ok(ProtocolOutcome {
        result: MultiStartResult {
            best_run,
            best_point: runs[best_run].result.best_point.clone(),
            best_value: runs[best_run].result.best_value,
            runs,
        },
        timing,
        wall_seconds: shared.clock.elapsed().as_secs_f64(),
        checkpoint: final_state,
    })
}

fn run_slots<F>(
    objective: &F,
    bounds: &Bounds,
    settings: &AnnealSettings,
    slots: &[RunSlot],
    shared: &Shared,
    parallel: bool,
) -> Result<Vec<(AnnealResult, RunTiming)>, ProtocolError>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    let one = |slot: &RunSlot| -> Result<(AnnealResult, RunTiming), ProtocolError> {
        let offset = shared.clock.elapsed().as_secs_f64();
        let run_settings = AnnealSettings {
            seed: slot.seed,
            ..settings.clone()
        };
        let index = slot.index;
        let mut annealer = Annealer::new(objective, bounds.clone(), run_settings)
            .map_err(ProtocolError::Annealer)?
            .on_checkpoint(move |c| shared.store(index, c));
        let run = match &slot.checkpoint {
            Some(c) => annealer.resume(c.clone()),
            None => annealer.run(&slot.start),
        }
        .map_err(|source| {
            if shared.interrupted.load(Ordering::SeqCst) {
                ProtocolError::Interrupted
            } else {
                ProtocolError::Run { index, source }
            }
        })?;
        let r = run.result;
        let best_at = r.timing.history_seconds.last().copied().unwrap_or(0.0);
        let timing = RunTiming {
            index,
            start_offset_seconds: offset,
            elapsed_seconds: r.timing.elapsed_seconds,
            best_found_at_seconds: offset + best_at,
        };
        Ok((r, timing))
    };
    if parallel {
        slots.par_iter().map(one).collect()
    } else {
        slots.iter().map(one).collect()
    }
}
