//! The sweep directory, one job, the local pool of worker processes and each job's status
//! (layout and completeness rules: the module docs of [`crate::sweep`]).

use super::plan::{Job, Plan};
use super::{SWEEP_FORMAT_VERSION, SweepError, io_error};
use crate::io::result_dir::{ResultDir, write_file_atomic};
use crate::studies::report::{JobGuess, SolveJob};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `sweep.json`: what the sweep directory was planned from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    pub format_version: u32,
    /// The pedalopt that planned it.
    pub tool: String,
    pub plan: Plan,
    /// Hash of the base model file's text.
    pub base_model_hash: String,
    pub points: Vec<PointRecord>,
    pub jobs: Vec<Job>,
}

/// One grid point as planned.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    pub index: usize,
    pub id: String,
    /// Per axis: the value of the model field (factor × base for scale axes).
    pub values: Vec<f64>,
    /// Per axis: as given in the plan (the factor, for scale axes).
    pub given: Vec<f64>,
    /// The model file, relative to the sweep directory.
    pub model: String,
    pub model_hash: String,
}

/// `job.json`, written last into a job's directory: the job and a hash of every other file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    pub format_version: u32,
    pub plan_hash: String,
    pub job: Job,
    pub criterion: String,
    pub model_hash: String,
    /// `solved` (a solve ran to an Ipopt status; `summary.json` says which) or `failed`
    /// (it stopped with an error; `failure.json` says which).
    pub outcome: String,
    /// File name → [`crate::hash::hash_bytes`] of its contents.
    pub files: BTreeMap<String, String>,
}

/// `failure.json` of a job whose solve stopped with an error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobFailure {
    pub error: String,
}

/// A planned sweep directory.
#[derive(Debug, Clone)]
pub struct SweepDir {
    pub dir: PathBuf,
    pub record: SweepRecord,
}

/// The file that marks a sweep directory.
pub const SWEEP_FILE: &str = "sweep.json";
/// The file written last into a job's directory.
pub const JOB_FILE: &str = "job.json";
/// A job's error, when its solve stopped with one.
pub const FAILURE_FILE: &str = "failure.json";

impl SweepDir {
    /// The record `plan` gives: every point's model variant computed (but not written).
    fn plan_record(plan: &Plan) -> Result<(SweepRecord, Vec<String>), SweepError> {
        let base_text = std::fs::read_to_string(&plan.model).map_err(io_error(&plan.model))?;
        let base = super::variant::Base::new(plan, base_text)?;
        let mut points = Vec::new();
        let mut texts = Vec::new();
        for p in plan.points() {
            let v = super::variant::variant(plan, &base, &p)?;
            points.push(PointRecord {
                index: p.index,
                id: p.id.clone(),
                values: v.values,
                given: p.given.clone(),
                model: format!("points/{}.toml", p.id),
                model_hash: crate::hash::hash_bytes(v.text.as_bytes()),
            });
            texts.push(v.text);
        }
        let record = SweepRecord {
            format_version: SWEEP_FORMAT_VERSION,
            tool: crate::io::result_dir::tool_version(),
            plan: plan.clone(),
            base_model_hash: crate::hash::hash_bytes(base.text.as_bytes()),
            points,
            jobs: plan.jobs(),
        };
        Ok((record, texts))
    }

    /// Set up `dir` for `plan`, or reopen it when it already holds this plan's sweep (same
    /// plan text, same base model, same point models): a rerun resumes. Another plan's sweep
    /// there is refused unless `force` (which discards it).
    pub fn prepare(plan: &Plan, dir: &Path, force: bool) -> Result<SweepDir, SweepError> {
        let (record, texts) = Self::plan_record(plan)?;
        if dir.join(SWEEP_FILE).is_file() {
            let old = Self::open(dir)?;
            match old.differs_from(&record) {
                None => {
                    old.restore_points(&texts)?;
                    return Ok(old);
                }
                Some(why) if !force => {
                    return Err(SweepError::Directory {
                        dir: dir.to_path_buf(),
                        message: format!(
                            "holds a sweep of another plan ({why}); give another --out, or add --force to discard it and start afresh"
                        ),
                    });
                }
                Some(_) => {}
            }
        }
        let rd = ResultDir::prepare(dir, force, "--out")?;
        let root = rd.path().to_path_buf();
        for sub in ["points", "jobs"] {
            std::fs::create_dir_all(root.join(sub)).map_err(io_error(&root.join(sub)))?;
        }
        for (p, text) in record.points.iter().zip(&texts) {
            write_file_atomic(&root.join(&p.model), text.as_bytes())?;
        }
        let plan_text = std::fs::read(&plan.path).map_err(io_error(&plan.path))?;
        write_file_atomic(&root.join("plan.toml"), &plan_text)?;
        crate::io::json::write_json_pretty(root.join(SWEEP_FILE), &record)?;
        let dir = rd.commit()?;
        Ok(SweepDir { dir, record })
    }

    /// Open an existing sweep directory.
    pub fn open(dir: &Path) -> Result<SweepDir, SweepError> {
        let file = dir.join(SWEEP_FILE);
        if !file.is_file() {
            return Err(SweepError::Directory {
                dir: dir.to_path_buf(),
                message: format!(
                    "no {SWEEP_FILE} here: not a sweep directory (made by `pedalopt sweep PLAN --out DIR`)"
                ),
            });
        }
        let record: SweepRecord = crate::io::json::read_json(&file)?;
        if record.format_version != SWEEP_FORMAT_VERSION {
            return Err(SweepError::Directory {
                dir: dir.to_path_buf(),
                message: format!(
                    "{SWEEP_FILE} has format version {}; this pedalopt reads {SWEEP_FORMAT_VERSION}",
                    record.format_version
                ),
            });
        }
        let dir = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
        Ok(SweepDir { dir, record })
    }

    /// Why `record` is not this sweep's plan, if it is not.
    fn differs_from(&self, record: &SweepRecord) -> Option<String> {
        let old = &self.record;
        if old.plan.hash != record.plan.hash {
            return Some(format!(
                "planned from a plan text with hash {}, this one has {}",
                old.plan.hash, record.plan.hash
            ));
        }
        if old.base_model_hash != record.base_model_hash {
            return Some(format!(
                "its base model had hash {}, {} now has {}",
                old.base_model_hash,
                record.plan.model.display(),
                record.base_model_hash
            ));
        }
        if old.points != record.points || old.jobs != record.jobs {
            return Some("its points or jobs differ (another pedalopt version planned it)".into());
        }
        None
    }

    /// Rewrite any point model file that is missing or altered.
    fn restore_points(&self, texts: &[String]) -> Result<(), SweepError> {
        for (p, text) in self.record.points.iter().zip(texts) {
            let path = self.dir.join(&p.model);
            let ok =
                std::fs::read(&path).is_ok_and(|b| crate::hash::hash_bytes(&b) == p.model_hash);
            if !ok {
                std::fs::create_dir_all(self.dir.join("points"))
                    .map_err(io_error(&self.dir.join("points")))?;
                write_file_atomic(&path, text.as_bytes())?;
            }
        }
        Ok(())
    }

    /// Refuse a plan file whose text is not the one this directory was planned from.
    pub fn check_plan_file(&self, path: &Path) -> Result<(), SweepError> {
        let text = std::fs::read(path).map_err(|source| SweepError::ReadPlan {
            path: path.to_path_buf(),
            source,
        })?;
        let hash = crate::hash::hash_bytes(&text);
        if hash != self.record.plan.hash {
            return Err(SweepError::Directory {
                dir: self.dir.clone(),
                message: format!(
                    "was planned from a plan with hash {}, but {} has hash {hash}; run-one takes the plan the sweep was made with (its copy is {})",
                    self.record.plan.hash,
                    path.display(),
                    self.dir.join("plan.toml").display()
                ),
            });
        }
        Ok(())
    }

    /// A job's result directory.
    pub fn job_dir(&self, job: &Job) -> PathBuf {
        self.dir.join("jobs").join(&job.id)
    }

    fn running_file(&self, job: &Job) -> PathBuf {
        self.dir.join("jobs").join(format!("{}.running", job.id))
    }

    /// The job's model file.
    pub fn model_of(&self, job: &Job) -> PathBuf {
        self.dir.join(&self.record.points[job.point].model)
    }

    /// The job at `index`.
    pub fn job(&self, index: usize) -> Result<&Job, SweepError> {
        self.record.jobs.get(index).ok_or(SweepError::NoSuchJob {
            index,
            count: self.record.jobs.len(),
        })
    }
}

/// Where a job stands.
#[derive(Debug, Clone, PartialEq)]
pub enum JobStatus {
    /// Complete and verified; `failed` when its solve stopped with an error.
    Done { record: JobRecord },
    /// Being written by this process on this host.
    Running { host: String, pid: u32 },
    /// Its writer on this host is gone (killed): it will be redone.
    Interrupted,
    /// A directory that fails the check (why): it will be redone.
    Invalid(String),
    /// Not started.
    Pending,
}

impl JobStatus {
    /// `done`, `failed`, `running`, `interrupted`, `invalid` or `pending`.
    pub fn name(&self) -> &'static str {
        match self {
            JobStatus::Done { record } if record.outcome == "failed" => "failed",
            JobStatus::Done { .. } => "done",
            JobStatus::Running { .. } => "running",
            JobStatus::Interrupted => "interrupted",
            JobStatus::Invalid(_) => "invalid",
            JobStatus::Pending => "pending",
        }
    }
}

/// Check a job's directory against the plan: see the module docs of [`crate::sweep`].
pub fn verify_job(sweep: &SweepDir, job: &Job) -> Result<JobRecord, String> {
    let dir = sweep.job_dir(job);
    let record: JobRecord =
        crate::io::json::read_json(dir.join(JOB_FILE)).map_err(|e| format!("{JOB_FILE}: {e}"))?;
    if record.format_version != SWEEP_FORMAT_VERSION {
        return Err(format!(
            "{JOB_FILE} has format version {}",
            record.format_version
        ));
    }
    if record.plan_hash != sweep.record.plan.hash || record.job != *job {
        return Err(format!("{JOB_FILE} is of another plan or job"));
    }
    let model_hash = &sweep.record.points[job.point].model_hash;
    if &record.model_hash != model_hash {
        return Err(format!(
            "made with model {}, the point's model is {model_hash}",
            record.model_hash
        ));
    }
    if record.files.is_empty() {
        return Err(format!("{JOB_FILE} lists no files"));
    }
    for (name, hash) in &record.files {
        let bytes = std::fs::read(dir.join(name)).map_err(|e| format!("{name}: {e}"))?;
        if &crate::hash::hash_bytes(&bytes) != hash {
            return Err(format!("{name} has changed since the job wrote it"));
        }
    }
    Ok(record)
}

/// The status of a job (module docs of [`crate::sweep`]).
pub fn status(sweep: &SweepDir, job: &Job) -> JobStatus {
    let dir = sweep.job_dir(job);
    let running = read_running(&sweep.running_file(job));
    if let Some((host, pid)) = &running {
        let alive = host != &hostname() || Path::new(&format!("/proc/{pid}")).exists();
        if alive {
            return JobStatus::Running {
                host: host.clone(),
                pid: *pid,
            };
        }
    }
    if dir.exists() {
        return match verify_job(sweep, job) {
            Ok(record) => JobStatus::Done { record },
            Err(why) => JobStatus::Invalid(why),
        };
    }
    if running.is_some() {
        JobStatus::Interrupted
    } else {
        JobStatus::Pending
    }
}

fn read_running(path: &Path) -> Option<(String, u32)> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut it = text.split_whitespace();
    let host = it.next()?.to_string();
    let pid = it.next()?.parse().ok()?;
    Some((host, pid))
}

/// This machine's host name (Linux; `localhost` where it cannot be read).
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "localhost".into())
}

/// What [`run_one`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOne {
    /// The job was already done (verified).
    Skipped,
    /// Solved: whether Ipopt converged.
    Solved { converged: bool },
    /// The solve stopped with this error (recorded in `failure.json`).
    Failed(String),
}

/// Solve job `index` into its directory, unless it is already done. Writes into a temporary
/// sibling and renames it into place; a job directory that fails the check is replaced.
pub fn run_one(sweep: &SweepDir, index: usize) -> Result<RunOne, SweepError> {
    let job = sweep.job(index)?.clone();
    if verify_job(sweep, &job).is_ok() {
        return Ok(RunOne::Skipped);
    }
    let target = sweep.job_dir(&job);
    let running = sweep.running_file(&job);
    let rd = ResultDir::prepare(&target, true, "the job directory")?;
    write_file_atomic(
        &running,
        format!("{} {}\n", hostname(), std::process::id()).as_bytes(),
    )?;
    let result = solve_into(sweep, &job, rd.path());
    let outcome = match &result {
        Ok(converged) => RunOne::Solved {
            converged: *converged,
        },
        Err(e) => {
            crate::io::json::write_json_pretty(
                rd.path().join(FAILURE_FILE),
                &JobFailure { error: e.clone() },
            )?;
            RunOne::Failed(e.clone())
        }
    };
    let record = JobRecord {
        format_version: SWEEP_FORMAT_VERSION,
        plan_hash: sweep.record.plan.hash.clone(),
        job: job.clone(),
        criterion: sweep.record.plan.criteria[job.criterion].label.clone(),
        model_hash: sweep.record.points[job.point].model_hash.clone(),
        outcome: if result.is_ok() { "solved" } else { "failed" }.into(),
        files: hash_files(rd.path())?,
    };
    crate::io::json::write_json_pretty(rd.path().join(JOB_FILE), &record)?;
    rd.commit()?;
    let _ = std::fs::remove_file(&running);
    Ok(outcome)
}

/// The perturbed start's seed: the plan's seed, the criterion and the start (the same at every
/// point).
pub fn start_seed(plan: &Plan, job: &Job) -> u64 {
    let tag = crate::hash::fnv1a64(plan.criteria[job.criterion].tag().as_bytes());
    crate::annealing::derive_seed(plan.seed, &[tag, job.start as u64])
}

/// Solve `job` and write its outputs into `out`; `Ok(converged)` or the error's message.
fn solve_into(sweep: &SweepDir, job: &Job, out: &Path) -> Result<bool, String> {
    let plan = &sweep.record.plan;
    let crit = &plan.criteria[job.criterion];
    let (criterion, exponent) = match &crit.preset {
        Some((name, p)) => (name.clone(), *p),
        None => (crit.label.clone(), None),
    };
    let solve = SolveJob {
        label: job.id.clone(),
        model: sweep.model_of(job),
        criterion,
        exponent,
        criterion_file: crit.file.clone(),
        intervals: plan.nodes,
        dir: out.to_path_buf(),
        guess: if job.start == 1 {
            JobGuess::Default
        } else {
            JobGuess::Perturbed {
                seed: start_seed(plan, job),
                scale: crate::studies::starts::PERTURBATION_SCALE,
            }
        },
        max_iter: plan.max_iter,
        legacy_solver: false,
    };
    crate::studies::report::solve_job(&solve).map_err(|e| e.to_string())?;
    let summary: crate::commands::solve::SolveSummary =
        crate::io::json::read_json(out.join("summary.json")).map_err(|e| e.to_string())?;
    Ok(summary.converged)
}

/// Hashes of the files of a finished job directory (top level and below).
fn hash_files(dir: &Path) -> Result<BTreeMap<String, String>, SweepError> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).map_err(io_error(&d))? {
            let path = entry.map_err(io_error(&d))?.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).map_err(io_error(&path))?;
                let name = path
                    .strip_prefix(dir)
                    .unwrap_or(&path)
                    .to_string_lossy()
                    .into_owned();
                out.insert(name, crate::hash::hash_bytes(&bytes));
            }
        }
    }
    Ok(out)
}

/// Remove what killed runs on this host left behind: temporary job directories
/// (`<id>.partial-<pid>`) and `.running` markers whose process is gone.
pub fn clean_stale(sweep: &SweepDir) -> Result<usize, SweepError> {
    let jobs = sweep.dir.join("jobs");
    let host = hostname();
    let mut removed = 0;
    let Ok(entries) = std::fs::read_dir(&jobs) else {
        return Ok(0);
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        let pid_gone = |pid: &str| {
            pid.parse::<u32>()
                .is_ok_and(|p| !Path::new(&format!("/proc/{p}")).exists())
        };
        if let Some((_, pid)) = name.rsplit_once(".partial-") {
            // Partial directories carry their writer's pid but not its host: only ones whose
            // job has no live writer (per its `.running` marker) on this host are stale.
            let id = name.split(".partial-").next().unwrap_or("");
            let marker = read_running(&jobs.join(format!("{id}.running")));
            let other_host = marker.as_ref().is_some_and(|(h, _)| h != &host);
            if !other_host && pid_gone(pid) {
                std::fs::remove_dir_all(&path).map_err(io_error(&path))?;
                removed += 1;
            }
        } else if name.ends_with(".running")
            && let Some((h, pid)) = read_running(&path)
            && h == host
            && pid_gone(&pid.to_string())
        {
            std::fs::remove_file(&path).map_err(io_error(&path))?;
        }
    }
    Ok(removed)
}

/// How a local run ended.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LocalTally {
    pub skipped: usize,
    pub converged: usize,
    pub unconverged: usize,
    pub failed: usize,
}

/// Run every job that is not done in worker processes (`program sweep run-one`), at most
/// `at_once` at a time, each writing its standard error to `DIR/logs/<id>.log`. Prints one
/// line per finished job unless `quiet`.
pub fn run_local(
    sweep: &SweepDir,
    program: &Path,
    at_once: usize,
    quiet: bool,
) -> Result<LocalTally, SweepError> {
    use std::process::{Child, Command, Stdio};
    let removed = clean_stale(sweep)?;
    if removed > 0 && !quiet {
        eprintln!("removed {removed} job directories left half-written by an interrupted run");
    }
    let mut tally = LocalTally::default();
    let mut todo = Vec::new();
    for job in &sweep.record.jobs {
        match status(sweep, job) {
            JobStatus::Done { .. } => tally.skipped += 1,
            JobStatus::Running { host, pid } => {
                return Err(SweepError::Directory {
                    dir: sweep.dir.clone(),
                    message: format!(
                        "job {} is being solved by process {pid} on {host}; wait for it (pedalopt sweep collect shows progress) or stop it first",
                        job.id
                    ),
                });
            }
            _ => todo.push(job.clone()),
        }
    }
    let total = sweep.record.jobs.len();
    if !quiet {
        eprintln!(
            "sweep {}: {total} jobs, {} done already, {} to solve, {} at once",
            sweep.record.plan.name,
            tally.skipped,
            todo.len(),
            at_once
        );
    }
    let logs = sweep.dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(io_error(&logs))?;
    let plan_file = sweep.dir.join("plan.toml");
    let spawn = |job: &Job| -> Result<Child, SweepError> {
        let log_path = logs.join(format!("{}.log", job.id));
        let log = std::fs::File::create(&log_path).map_err(io_error(&log_path))?;
        Command::new(program)
            .arg("sweep")
            .arg("run-one")
            .arg(&plan_file)
            .arg("--job")
            .arg(job.index.to_string())
            .arg("--out")
            .arg(&sweep.dir)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .map_err(|source| SweepError::Process {
                what: format!("starting {} for job {}", program.display(), job.id),
                source,
            })
    };
    let mut next = 0;
    let mut finished = tally.skipped;
    let mut running: Vec<(Job, Child)> = Vec::new();
    while next < todo.len() || !running.is_empty() {
        while next < todo.len() && running.len() < at_once.max(1) {
            running.push((todo[next].clone(), spawn(&todo[next])?));
            next += 1;
        }
        let mut k = 0;
        let mut any = false;
        while k < running.len() {
            let done = running[k]
                .1
                .try_wait()
                .map_err(|source| SweepError::Process {
                    what: format!("waiting for job {}", running[k].0.id),
                    source,
                })?;
            if done.is_none() {
                k += 1;
                continue;
            }
            any = true;
            let (job, _) = running.remove(k);
            finished += 1;
            let line = match status(sweep, &job) {
                JobStatus::Done { record } if record.outcome == "failed" => {
                    tally.failed += 1;
                    let why: Option<JobFailure> =
                        crate::io::json::read_json(sweep.job_dir(&job).join(FAILURE_FILE)).ok();
                    format!("FAILED: {}", why.map(|w| w.error).unwrap_or_default())
                }
                JobStatus::Done { .. } => {
                    let s: Option<crate::commands::solve::SolveSummary> =
                        crate::io::json::read_json(sweep.job_dir(&job).join("summary.json")).ok();
                    match s {
                        Some(s) if s.converged => {
                            tally.converged += 1;
                            format!(
                                "{}, objective {:.6e}, {} iterations, {:.1} s",
                                s.status,
                                s.objective,
                                s.iterations,
                                s.solve_seconds.unwrap_or(f64::NAN)
                            )
                        }
                        Some(s) => {
                            tally.unconverged += 1;
                            format!("did not converge: {}", s.status)
                        }
                        None => {
                            tally.failed += 1;
                            "no summary.json".into()
                        }
                    }
                }
                other => {
                    tally.failed += 1;
                    let log = logs.join(format!("{}.log", job.id));
                    let tail = std::fs::read_to_string(&log).unwrap_or_default();
                    format!(
                        "the worker ended without a result ({}): {}",
                        other.name(),
                        tail.trim_end()
                    )
                }
            };
            if !quiet {
                eprintln!("[{finished}/{total}] {}: {line}", job.id);
            }
        }
        if !any {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }
    Ok(tally)
}
