//! `pedalopt anneal <model> --criterion <name> [--exponent P] --seed S [--budget …] --out <dir>`:
//! forward shooting + simulated annealing of block excitations (the cross-check of
//! collocation), with the same result files as `solve`.
//!
//! Files in `<dir>`:
//! - `summary.json` — the keys of `solve`'s summary ([`SolveSummary`]); `objective` and
//!   `criterion_terms` are the criterion (collocation form, without the shooting penalties) on
//!   the last simulated revolution, `iterations` the evaluations of all runs, `variables` the
//!   number of excitation parameters, `largest_violations` the task deviations; the wall-clock
//!   fields are `null`;
//! - `timeseries.csv`, `kinematics.svg`, `kinetics.svg`, `muscles.svg`, `energetics.svg` — the
//!   last revolution;
//! - `solution.json` — the last revolution in point-variable form (times from its start, θ
//!   shifted by whole turns to start in (−π, π]), usable as `solve --guess <dir>`;
//! - `excitation.toml` — the best block pattern, readable by `simulate --excitations`;
//! - `anneal.json` — settings, initial guesses, every run (counters, stages, improvement
//!   history), the best parameters and the final evaluation (J, criterion, penalties);
//! - `timing.json` — every wall-clock time (total, per run, time to the best value);
//! - `anneal.checkpoint.json` — the protocol checkpoint, for `--resume`.
//!
//! **Reproducibility**: with the same seed, settings and evaluation budget, every file except
//! `timing.json` is byte-identical between runs, whatever the number of threads, and a run
//! resumed from its checkpoint writes the same files as an uninterrupted one. A budget in
//! seconds stops at a machine-dependent point and is not reproducible.

use super::solve::{SolutionFile, SolveSummary, TermValue};
use crate::annealing::{AnnealSettings, RunSummary};
use crate::criteria::CriterionConfig;
use crate::shooting::{
    Evaluation, Outcome, ProtocolCheckpoint, ProtocolOptions, ProtocolOutcome, RunTiming,
    ShootingConfig, ShootingProblem, run_protocol,
};
use crate::simulate::IntegratorSettings;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Evaluations between the progress lines printed when stderr is not a terminal.
pub const PROGRESS_EVERY: u64 = 50;

/// Name of the protocol checkpoint file in the output directory.
pub const CHECKPOINT_FILE: &str = "anneal.checkpoint.json";

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct AnnealArgs {
    pub model: PathBuf,
    /// TRACKING, STRESS, ACT, ENERGY, SMOOTH-ENERGY, FDOT, or a criterion TOML file.
    #[arg(long)]
    pub criterion: String,
    /// Exponent of STRESS / ACT (default 10).
    #[arg(long)]
    pub exponent: Option<f64>,
    /// Seed of the random numbers (same seed + same evaluation budget = same files).
    #[arg(long)]
    pub seed: u64,
    /// Per run: evaluations (e.g. 500) or wall-clock time (90s, 5m, 1h; not reproducible).
    #[arg(long)]
    pub budget: Option<String>,
    /// Shooting configuration TOML (`[shooting]`: weights, annealing, multi-start).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Base pattern of the initial guesses (block excitation TOML; default: built-in).
    #[arg(long)]
    pub start: Option<PathBuf>,
    /// Continue from a protocol checkpoint (anneal.checkpoint.json); when it is the one in
    /// --out, that result is continued and replaced.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
    /// Reference data CSV (default: the compiled-in Park & Caldwell data).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    #[arg(long)]
    pub quiet: bool,
    /// Replace an existing result directory --out.
    // Without it an existing `out` is refused, unless `resume` is the checkpoint stored in
    // it: the run is continued and replaced.
    #[arg(long)]
    pub force: bool,
}

/// A budget per run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Budget {
    Evaluations(u64),
    Seconds(f64),
}

/// `500` (evaluations per run), or `90s`, `5m`, `1h` (wall-clock time per run).
pub fn parse_budget(s: &str) -> Result<Budget, String> {
    let s = s.trim();
    let err = || {
        format!(
            "--budget {s:?}: give evaluations per run (e.g. 500) or a time per run (e.g. 90s, 5m, 1h)"
        )
    };
    if let Ok(n) = s.parse::<u64>() {
        return if n >= 1 {
            Ok(Budget::Evaluations(n))
        } else {
            Err(err())
        };
    }
    let (num, unit) = s.split_at(s.len().saturating_sub(1));
    let factor = match unit {
        "s" => 1.0,
        "m" => 60.0,
        "h" => 3600.0,
        _ => return Err(err()),
    };
    let v: f64 = num.parse().map_err(|_| err())?;
    if !(v.is_finite() && v > 0.0) {
        return Err(err());
    }
    Ok(Budget::Seconds(v * factor))
}

/// Apply a budget to annealing settings.
pub fn apply_budget(settings: &mut AnnealSettings, budget: Budget) {
    match budget {
        Budget::Evaluations(n) => {
            settings.max_evaluations = n;
            settings.max_wall_seconds = None;
        }
        Budget::Seconds(t) => {
            settings.max_evaluations = u64::MAX;
            settings.max_wall_seconds = Some(t);
        }
    }
}

/// What identifies a shooting problem in its checkpoint: everything but the budgets, the seed
/// and the parallelism switch (which may change on resume or do not affect results).
pub fn problem_identity(
    problem: &ShootingProblem,
    model: &str,
    reference: &str,
) -> serde_json::Value {
    let mut cfg = problem.config.clone();
    let d = AnnealSettings::default();
    cfg.anneal.max_evaluations = d.max_evaluations;
    cfg.anneal.max_wall_seconds = d.max_wall_seconds;
    cfg.anneal.checkpoint_interval = d.checkpoint_interval;
    cfg.anneal.batch_size = d.batch_size;
    cfg.anneal.seed = d.seed;
    cfg.multi_start.parallel_runs = true;
    serde_json::json!({
        "model": model,
        "model_name": problem.system.model.name,
        "reference": reference,
        "criterion": problem.criterion,
        "shooting": cfg,
        "parameters": problem.parameters.parameter_names(),
    })
}

/// The best pattern of a protocol re-evaluated with the simulator's default integrator
/// settings, with its simulation.
pub fn final_evaluation(
    problem: &ShootingProblem,
    x: &[f64],
) -> Result<(Evaluation, crate::simulate::SimulationResult), String> {
    let (eval, run) = problem.evaluate_with(x, IntegratorSettings::default());
    match (eval.outcome.clone(), run) {
        (Outcome::Scored(_), Some(run)) => Ok((eval, run)),
        (Outcome::Failed { time, message }, _) => Err(format!(
            "the best pattern does not simulate at the default tolerance (t = {time:.3} s): {message}"
        )),
        _ => Err("the best pattern has no simulation".into()),
    }
}

/// Whether a revolution meets the task: cadence within ±1 %, power within its tolerance band
/// widened by a tenth (the penalised optimum sits at the band's edge, a few thousandths of a
/// per cent outside it), and the revolution ends within 5° of top dead centre.
pub fn task_met(eval: &Evaluation) -> bool {
    match &eval.outcome {
        Outcome::Scored(s) => {
            s.penalties.power.sqrt() <= 0.1
                && s.penalties.cadence.sqrt() <= 0.01
                && s.final_crank_angle_deg.abs() <= 5.0
        }
        Outcome::Failed { .. } => false,
    }
}

/// `anneal.json`.
#[derive(Debug, Clone, Serialize)]
pub struct AnnealReport {
    pub format_version: u32,
    pub tool: String,
    pub model: String,
    pub criterion: CriterionConfig,
    pub shooting: ShootingConfig,
    pub seed: u64,
    pub parameter_names: Vec<String>,
    pub lower_bounds: Vec<f64>,
    pub upper_bounds: Vec<f64>,
    pub starts: Vec<Vec<f64>>,
    /// Serial evaluations of all runs (start points included) and objective calls.
    pub evaluations: u64,
    pub objective_calls: u64,
    pub best_run: usize,
    /// Best J found by the annealer (annealing integrator settings).
    pub best_value: f64,
    /// Best parameters, by name.
    pub best_parameters: BTreeMap<String, f64>,
    pub best_point: Vec<f64>,
    /// The best pattern re-evaluated with the default integrator settings.
    pub final_evaluation: Evaluation,
    pub task_met: bool,
    /// Every run (without wall-clock times; those are in `timing.json`).
    pub runs: Vec<RunSummary>,
    /// Model (absolute path and content hash), criterion, settings and tool.
    pub provenance: Option<crate::io::result_dir::Provenance>,
}

/// `timing.json`: every wall-clock time of an anneal.
#[derive(Debug, Clone, Serialize)]
pub struct AnnealTiming {
    pub format_version: u32,
    pub threads: usize,
    /// Whole protocol, this session [s].
    pub protocol_seconds: f64,
    /// When the best value was first found, from the protocol's start [s].
    pub time_to_best_seconds: f64,
    pub evaluations: u64,
    /// Σ run times / evaluations: the cost of one evaluation on one thread [s].
    pub seconds_per_evaluation: f64,
    pub final_evaluation_seconds: f64,
    pub output_seconds: f64,
    pub resumed: bool,
    pub runs: Vec<RunTiming>,
}

/// Run the annealing protocol of a problem (the library form of the command, also used by the
/// benchmark). `starts` are the initial guesses; `progress` is ticked once per evaluation.
pub fn anneal(
    problem: &ShootingProblem,
    settings: &AnnealSettings,
    starts: &[Vec<f64>],
    identity: serde_json::Value,
    resume: Option<ProtocolCheckpoint>,
    options: &ProtocolOptions,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<ProtocolOutcome, String> {
    let best = Mutex::new(f64::INFINITY);
    let count = AtomicU64::new(0);
    // Without a terminal the bar is hidden: a plain line every PROGRESS_EVERY evaluations.
    let plain = progress.is_some() && !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    let objective = |x: &[f64]| {
        let v = problem.objective(x);
        let k = count.fetch_add(1, Ordering::Relaxed) + 1;
        if plain && k.is_multiple_of(PROGRESS_EVERY) {
            let b = best.lock().unwrap_or_else(|e| e.into_inner());
            eprintln!(
                "[{:.0} s] evaluations {k} (this session), best J {:.5}",
                started.elapsed().as_secs_f64(),
                b.min(v)
            );
        }
        if let Some(pb) = progress {
            let mut b = best.lock().unwrap_or_else(|e| e.into_inner());
            if v < *b {
                *b = v;
            }
            pb.inc(1);
            pb.set_message(format!("evaluations {k}, best J {:.5}", *b));
        }
        v
    };
    Ok(run_protocol(
        &objective,
        &problem.bounds(),
        settings,
        &problem.config.multi_start,
        starts,
        identity,
        resume,
        options,
    )?)
}

/// Shift θ of a solution file by whole turns so that it starts in (−π, π] (the collocation
/// guess anchors θ(0) = 0).
fn centre_crank_angle(sol: &mut SolutionFile) {
    let two_pi = 2.0 * std::f64::consts::PI;
    let shift = two_pi * (sol.points[0][0] / two_pi).round();
    for p in &mut sol.points {
        p[0] -= shift;
    }
}

/// Write every output of an anneal into `out`; returns the summary.
#[allow(clippy::too_many_arguments)]
pub fn write_outputs(
    out: &Path,
    problem: &ShootingProblem,
    model_path: &Path,
    reference: &crate::reference::ReferenceSet,
    outcome: &ProtocolOutcome,
    final_eval: &Evaluation,
    run: &crate::simulate::SimulationResult,
    seed: u64,
) -> Result<(SolveSummary, AnnealReport), String> {
    super::create_dir(out)?;
    let sys = &problem.system;
    let provenance = crate::io::result_dir::Provenance::new(
        model_path,
        sys.model.source_hash.as_deref(),
        Some(&problem.criterion.name),
        serde_json::json!({
            "kind": "annealing",
            "seed": seed,
            "criterion": problem.criterion,
            "shooting": problem.config,
        }),
    )?;
    let model = provenance.model_path.clone();
    let last = problem.last_revolution(run);
    let title = format!(
        "{} by simulated annealing, {} model",
        crate::outputs::criterion_in_words(&problem.criterion.name),
        sys.model.name
    );
    let caption = format!(
        "block excitations, forward shooting, annealing seed {seed}; last of {} revolutions",
        problem.config.revolutions
    );
    let (rev, rmsd) = crate::outputs::write_revolution(
        out,
        &title,
        &caption,
        sys,
        last,
        Some(reference),
        &[
            super::tool_version(),
            format!(
                "criterion {}; annealing seed {seed}",
                problem.criterion.name
            ),
        ],
    )?;
    let mut sol = SolutionFile::from_samples(sys, last, "annealing", &model);
    sol.provenance = Some(provenance.clone());
    centre_crank_angle(&mut sol);
    crate::io::json::write_json_pretty(out.join("solution.json"), &sol)
        .map_err(|e| e.to_string())?;
    let best = &outcome.result.best_point;
    let block_file = problem.parameters.block_file(best);
    let text = toml::to_string(&block_file).map_err(|e| e.to_string())?;
    let header = format!(
        "# Best block excitation pattern of `pedalopt anneal` ({}, seed {seed}); angles in degrees of the revolution,\n# 0 = right pedal at top dead centre. Read by `pedalopt simulate --excitations`.\n",
        problem.criterion.name
    );
    std::fs::write(out.join("excitation.toml"), header + &text)
        .map_err(|e| format!("cannot write excitation.toml: {e}"))?;
    let Outcome::Scored(score) = &final_eval.outcome else {
        return Err("the final evaluation failed".into());
    };
    let rm: BTreeMap<String, f64> = rmsd.iter().cloned().collect();
    let tracked: Vec<f64> = crate::outputs::default_tracked_names()
        .iter()
        .filter_map(|k| rm.get(*k).copied())
        .collect();
    let best_result = &outcome.result.runs[outcome.result.best_run].result;
    let evaluations: u64 = outcome
        .result
        .runs
        .iter()
        .map(|r| r.result.counters.evaluations)
        .sum();
    let task = &sys.model.task;
    let met = task_met(final_eval);
    let summary = SolveSummary {
        format_version: crate::outputs::SUMMARY_FORMAT_VERSION,
        tool: super::tool_version(),
        kind: "annealing".into(),
        model: model.clone(),
        status: serde_json::to_value(best_result.termination)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default(),
        converged: best_result.termination == crate::annealing::Termination::Converged,
        criterion: problem.criterion.name.clone(),
        criterion_terms: score
            .terms
            .iter()
            .map(|t| TermValue {
                term: t.term.clone(),
                weight: t.weight,
                value: t.value,
                weighted: t.weighted,
            })
            .collect(),
        objective: score.criterion,
        iterations: evaluations as usize,
        solve_seconds: None,
        evaluation_seconds: None,
        evaluation_share: None,
        cadence_rpm: rev.cadence_rpm,
        power_w: rev.power_w,
        metabolic_power_w: rev.metabolic_power_w,
        rmsd_average: tracked.iter().sum::<f64>() / tracked.len().max(1) as f64,
        rmsd_sd_units: rm,
        nodes: None,
        scheme: None,
        variables: Some(problem.parameters.dim()),
        constraints: None,
        jacobian_nonzeros: None,
        continuation: None,
        hessian: "none (forward shooting + simulated annealing)".into(),
        mumps_pivot_order: None,
        mesh_stages: Vec::new(),
        regularised_iterations: 0,
        largest_violations: vec![
            (
                "cadence - target [rpm]".into(),
                score.cadence_rpm - task.cadence_rpm,
            ),
            ("power - target [W]".into(), score.power_w - task.power_w),
            (
                "final crank angle - TDC [deg]".into(),
                score.final_crank_angle_deg,
            ),
        ],
        revolution: rev,
        provenance: Some(provenance.clone()),
    };
    crate::io::json::write_json_pretty(out.join("summary.json"), &summary)
        .map_err(|e| e.to_string())?;
    let bounds = problem.bounds();
    let mut runs = outcome.result.runs.clone();
    for r in &mut runs {
        r.result.timing = Default::default();
    }
    let report = AnnealReport {
        format_version: 1,
        tool: super::tool_version(),
        model,
        criterion: problem.criterion.clone(),
        shooting: problem.config.clone(),
        seed,
        parameter_names: problem.parameters.parameter_names(),
        lower_bounds: bounds.lower().to_vec(),
        upper_bounds: bounds.upper().to_vec(),
        starts: outcome.checkpoint.starts.clone(),
        evaluations,
        objective_calls: outcome
            .result
            .runs
            .iter()
            .map(|r| r.result.counters.objective_calls)
            .sum(),
        best_run: outcome.result.best_run,
        best_value: outcome.result.best_value,
        best_parameters: problem
            .parameters
            .parameter_names()
            .into_iter()
            .zip(best.iter().copied())
            .collect(),
        best_point: best.clone(),
        final_evaluation: final_eval.clone(),
        task_met: met,
        runs,
        provenance: Some(provenance),
    };
    crate::io::json::write_json_pretty(out.join("anneal.json"), &report)
        .map_err(|e| e.to_string())?;
    Ok((summary, report))
}

/// Build the problem of the command's arguments.
pub fn problem_from_args(
    sys: crate::system::System,
    criterion: &str,
    exponent: Option<f64>,
    config: Option<&Path>,
    reference: &crate::reference::ReferenceSet,
) -> Result<ShootingProblem, String> {
    let criterion = super::solve::criterion_from_arg(criterion, exponent)?;
    let config = match config {
        Some(p) => ShootingConfig::load(p).map_err(|e| e.to_string())?,
        None => ShootingConfig::default(),
    };
    Ok(ShootingProblem::new(sys, criterion, reference, config)?)
}

/// The initial guesses: the base pattern (`start` file, or the default pattern) and its
/// seeded perturbations.
pub fn initial_guesses(
    problem: &ShootingProblem,
    start: Option<&Path>,
    seed: u64,
) -> Result<Vec<Vec<f64>>, String> {
    let base = match start {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("cannot read start pattern {}: {e}", p.display()))?;
            let file: crate::simulate::excitation::BlockFile =
                toml::from_str(&text).map_err(|e| format!("start pattern {}: {e}", p.display()))?;
            problem
                .parameters
                .from_block_file(&file)
                .map_err(|e| format!("start pattern {}: {e}", p.display()))?
        }
        None => problem.parameters.default_pattern(),
    };
    let s = &problem.config.starts;
    Ok(problem.parameters.starts(
        &base,
        s.count,
        s.timing_perturbation_deg,
        s.magnitude_perturbation,
        seed,
    ))
}

pub fn run(args: &AnnealArgs) -> Result<i32, String> {
    if let Some(t) = args.threads {
        if t == 0 {
            return Err("--threads must be at least 1 (omit it to use all cores)".into());
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .map_err(|e| format!("--threads: {e}"))?;
    }
    let sys = super::load_system(&args.model)?;
    let reference =
        crate::outputs::load_reference(args.reference.as_deref(), sys.model.crank_length)?;
    let reference_name = args
        .reference
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| crate::outputs::REFERENCE_PATH.to_string());
    let mut problem = problem_from_args(
        sys,
        &args.criterion,
        args.exponent,
        args.config.as_deref(),
        &reference,
    )?;
    problem.config.anneal.seed = args.seed;
    if let Some(b) = &args.budget {
        apply_budget(&mut problem.config.anneal, parse_budget(b)?);
    }
    let settings = problem.config.anneal.clone();
    settings.validate().map_err(|e| e.to_string())?;
    problem.config.validate().map_err(|e| e.to_string())?;
    if let Some(note) = crate::shooting::config::temperature_note(settings.temperature_reduction) {
        eprintln!("{note}");
    }
    let starts = initial_guesses(&problem, args.start.as_deref(), args.seed)?;
    let resume = args
        .resume
        .as_deref()
        .map(ProtocolCheckpoint::load)
        .transpose()?;
    let resumed = resume.is_some();
    let done_before = resume.as_ref().map_or(0, |c| c.evaluations());
    // The output location is checked before any annealing: an existing result is replaced
    // only with --force, or when --resume continues the run stored in it.
    let resumes_out = args.resume.as_deref().is_some_and(|r| {
        let r = crate::io::result_dir::canonical_target(r);
        r.parent() == Some(crate::io::result_dir::canonical_target(&args.out).as_path())
    });
    if args.out.exists() && !(args.force || resumes_out) {
        return Err(format!(
            "--out {} exists; refusing to replace an earlier result (add --resume {} to continue it, --force to replace it, or choose another directory)",
            args.out.display(),
            args.out.join(CHECKPOINT_FILE).display()
        ));
    }
    let mut result_dir = crate::io::result_dir::ResultDir::prepare(&args.out, true, "--out")?;
    // An interrupted or failed anneal leaves its temporary directory with the checkpoint.
    result_dir.keep_on_failure();
    let model_hash = match problem.system.model.source_hash.clone() {
        Some(h) => h,
        None => crate::io::result_dir::hash_file(&args.model)?,
    };
    let identity = problem_identity(&problem, &model_hash, &reference_name);
    let checkpoint_path = result_dir.path().join(CHECKPOINT_FILE);
    let options = ProtocolOptions {
        checkpoint_path: Some(checkpoint_path.clone()),
        interrupt_after_checkpoints: None,
    };
    let ms = &problem.config.multi_start;
    let n_runs = starts.len() * ms.runs_per_start + ms.refine_runs;
    let pb = if args.quiet {
        None
    } else {
        let pb = if settings.max_wall_seconds.is_none() {
            indicatif::ProgressBar::new(n_runs as u64 * settings.max_evaluations)
        } else {
            indicatif::ProgressBar::new_spinner()
        };
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {elapsed_precise} [{bar:30}] {pos}/{len} ({eta} left) {msg}",
            )
            .unwrap()
            .progress_chars("=> "),
        );
        pb.set_position(done_before);
        Some(pb)
    };
    let threads = rayon::current_num_threads();
    eprintln!(
        "annealing {} parameters ({} criterion), {} initial guesses × {} runs + {} refine runs = {n_runs} runs, budget {} PER RUN, seed {}, {threads} threads",
        problem.parameters.dim(),
        problem.criterion.name,
        starts.len(),
        ms.runs_per_start,
        ms.refine_runs,
        match settings.max_wall_seconds {
            Some(t) => format!("{t} s"),
            None => format!("{} evaluations", settings.max_evaluations),
        },
        args.seed,
    );
    if !args.quiet {
        // One timed evaluation of the first start for the estimate (not part of the protocol).
        let t = std::time::Instant::now();
        let _ = problem.objective(&starts[0]);
        let per_eval = t.elapsed().as_secs_f64();
        match settings.max_wall_seconds {
            None => {
                let total = n_runs as u64 * settings.max_evaluations;
                let left = total.saturating_sub(done_before);
                eprintln!(
                    "  in total {total} evaluations ({left} still to do); estimated time {:.0} s ({per_eval:.3} s per evaluation, {threads} threads)",
                    left as f64 * per_eval / (threads.min(n_runs).max(1)) as f64
                );
            }
            Some(t) => eprintln!(
                "  in total about {:.0} s of wall-clock time for {n_runs} runs (runs share {threads} threads)",
                t * n_runs as f64 / (threads.min(n_runs).max(1)) as f64
            ),
        }
        eprintln!(
            "  checkpoints: {} (if interrupted, continue with --resume that file)",
            checkpoint_path.display()
        );
    }
    let outcome = anneal(
        &problem,
        &settings,
        &starts,
        identity,
        resume,
        &options,
        pb.as_ref(),
    )?;
    if let Some(pb) = &pb {
        pb.finish_and_clear();
    }
    let t0 = std::time::Instant::now();
    let (final_eval, sim) = final_evaluation(&problem, &outcome.result.best_point)?;
    let final_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let (summary, report) = write_outputs(
        result_dir.path(),
        &problem,
        &args.model,
        &reference,
        &outcome,
        &final_eval,
        &sim,
        args.seed,
    )?;
    let output_seconds = t1.elapsed().as_secs_f64();
    let run_seconds: f64 = outcome.timing.iter().map(|t| t.elapsed_seconds).sum();
    let timing = AnnealTiming {
        format_version: 1,
        threads,
        protocol_seconds: outcome.wall_seconds,
        time_to_best_seconds: outcome.time_to_best(),
        evaluations: report.evaluations,
        seconds_per_evaluation: run_seconds / report.evaluations.max(1) as f64,
        final_evaluation_seconds: final_seconds,
        output_seconds,
        resumed,
        runs: outcome.timing.clone(),
    };
    crate::io::json::write_json_pretty(result_dir.path().join("timing.json"), &timing)
        .map_err(|e| e.to_string())?;
    result_dir.commit()?;
    // A run resumed from the checkpoint of an interrupted one: its temporary directory is done.
    if let Some(dir) = args.resume.as_deref().and_then(Path::parent) {
        let prefix = format!(
            "{}.partial-",
            args.out.file_name().unwrap_or_default().to_string_lossy()
        );
        if dir
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(&prefix))
        {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
    print_report(&summary, &report, &timing);
    println!("outputs in {}", args.out.display());
    if !report.task_met {
        eprintln!(
            "the best pattern misses the task (80 rpm ± 1 %, 200 W ± 1.1 %, end within 5° of TDC); a larger --budget may help"
        );
        return Ok(1);
    }
    Ok(0)
}

/// Print the headline numbers of an anneal.
pub fn print_report(s: &SolveSummary, r: &AnnealReport, t: &AnnealTiming) {
    println!(
        "{}: {} runs, {} evaluations in {:.1} s ({:.3} s per evaluation per thread, {} threads); best J {:.6} (run {}, {}), found after {:.1} s",
        s.criterion,
        r.runs.len(),
        r.evaluations,
        t.protocol_seconds,
        t.seconds_per_evaluation,
        t.threads,
        r.best_value,
        r.best_run,
        s.status,
        t.time_to_best_seconds
    );
    if let Outcome::Scored(sc) = &r.final_evaluation.outcome {
        println!(
            "  criterion {:.6e} ({}); penalties: cadence {:.2e}, power {:.2e}, final angle {:.2e}, passive {:.3e}{}",
            sc.criterion,
            sc.terms
                .iter()
                .map(|t| format!("{} = {:.4e} x {:.3e}", t.term, t.value, t.weight))
                .collect::<Vec<_>>()
                .join("; "),
            sc.penalties.cadence,
            sc.penalties.power,
            sc.penalties.final_crank_angle,
            sc.penalties.passive_moments,
            if sc.passive_in_criterion {
                " (in the criterion)"
            } else {
                ""
            }
        );
        println!(
            "  cadence {:.3} rpm, power {:.2} W, final crank angle {:+.2} deg from TDC, whole-body metabolic power {:.1} W, force effectiveness {:.1} %",
            sc.cadence_rpm,
            sc.power_w,
            sc.final_crank_angle_deg,
            s.metabolic_power_w,
            100.0 * s.revolution.force_effectiveness[0]
        );
    }
    super::solve::print_rmsd(s);
    super::solve::print_operating_ranges(s);
}
