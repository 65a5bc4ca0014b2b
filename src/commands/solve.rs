//! `pedalopt solve <model> --criterion <name> …`: one collocation solve with its outputs.

use crate::criteria::CriterionConfig;
use crate::solve::{GuessSource, SolveSettings};
use crate::solver::{IpoptSettings, IterationInfo};
use crate::system::System;
use crate::transcription::Scheme;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A stored trajectory in point-variable form (`solution.json`), usable as a warm start and
/// by `verify`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SolutionFile {
    pub format_version: u32,
    /// `collocation`, `simulation` or `annealing`.
    pub kind: String,
    pub model: String,
    pub period_s: f64,
    pub scheme: Option<String>,
    pub intervals: Option<usize>,
    /// Local variable names of a point (see `crate::ocp`).
    pub variables: Vec<String>,
    pub times: Vec<f64>,
    pub points: Vec<Vec<f64>>,
    /// Collocation results: the criterion solved and whether Ipopt converged (a converged
    /// solution of the same criterion is warm-started, see [`guess_for_criterion`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub criterion: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub converged: Option<bool>,
    /// Collocation results: Ipopt's final multipliers in the transcription's row and column
    /// order (`crate::transcription` module docs) — constraints `g`, lower and upper variable
    /// bounds — for a warm start of the same mesh.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multipliers: Option<crate::solver::Multipliers>,
    /// Model (absolute path and content hash), criterion, settings and tool of the result;
    /// absent in files written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<crate::io::result_dir::Provenance>,
}

impl SolutionFile {
    /// A solution file from samples of one revolution (e.g. the last revolution of a forward
    /// simulation): times from the revolution's start, the crank angle shifted by a whole number
    /// of turns so that it starts in [0, 2π); the last sample (one period after the first) is
    /// dropped because the file is periodic. τ = the net joint moments (muscle + passive).
    pub fn from_samples(
        sys: &System,
        samples: &[crate::simulate::Sample],
        kind: &str,
        model: &str,
    ) -> SolutionFile {
        let layout = crate::point::PointLayout::new(2 * sys.n_muscles());
        let t0 = samples[0].time;
        let turns =
            (samples[0].q[0] / (2.0 * std::f64::consts::PI)).floor() * 2.0 * std::f64::consts::PI;
        let n = samples.len() - 1;
        let mut points = Vec::with_capacity(n);
        for s in &samples[..n] {
            let d = crate::analysis::derive(sys, s);
            let mut x = layout.pack(s, &d.net_moment);
            x[layout.q] -= turns;
            points.push(x);
        }
        let dae_names = crate::ocp::variable_names(sys);
        SolutionFile {
            format_version: 1,
            kind: kind.into(),
            model: model.into(),
            period_s: sys.model.task.period(),
            scheme: None,
            intervals: None,
            variables: dae_names,
            times: samples[..n].iter().map(|s| s.time - t0).collect(),
            points,
            criterion: None,
            converged: None,
            multipliers: None,
            provenance: None,
        }
    }

    /// The `solution.json` of a result directory, or the file itself.
    pub fn file_of(path: &Path) -> PathBuf {
        if path.is_dir() {
            path.join("solution.json")
        } else {
            path.to_path_buf()
        }
    }

    pub fn load(path: &Path) -> Result<SolutionFile, String> {
        let file = Self::file_of(path);
        let text = std::fs::read_to_string(&file)
            .map_err(|e| format!("cannot read solution file {}: {e}", file.display()))?;
        Self::from_json_str(&text, &file.display().to_string())
    }

    /// Parse and check the shape of a solution file's text; `origin` names it in errors.
    pub fn from_json_str(text: &str, origin: &str) -> Result<SolutionFile, String> {
        let s: SolutionFile =
            serde_json::from_str(text).map_err(|e| format!("{origin}: JSON: {e}"))?;
        if s.format_version != 1 {
            return Err(format!(
                "{origin}: format_version {} not supported",
                s.format_version
            ));
        }
        if s.times.len() != s.points.len() || s.points.iter().any(|p| p.len() != s.variables.len())
        {
            return Err(format!(
                "{origin}: times, points and variables do not match in size"
            ));
        }
        if s.points.len() < 2 {
            return Err(format!(
                "{origin}: {} points; a solution needs at least 2",
                s.points.len()
            ));
        }
        if !(s.period_s.is_finite() && s.period_s > 0.0) {
            return Err(format!(
                "{origin}: period_s must be positive and finite (got {})",
                s.period_s
            ));
        }
        if s.times[0] < 0.0
            || s.times
                .windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            || !s.times.iter().all(|t| t.is_finite() && *t < s.period_s)
        {
            return Err(format!(
                "{origin}: `times` must increase from 0 and stay below period_s = {}",
                s.period_s
            ));
        }
        Ok(s)
    }
}

/// `summary.json` of a solve.
#[derive(Debug, Clone, Serialize)]
pub struct SolveSummary {
    pub format_version: u32,
    pub tool: String,
    pub kind: String,
    pub model: String,
    pub status: String,
    pub converged: bool,
    pub criterion: String,
    pub criterion_terms: Vec<TermValue>,
    pub objective: f64,
    pub iterations: usize,
    pub solve_seconds: Option<f64>,
    pub evaluation_seconds: Option<f64>,
    pub evaluation_share: Option<f64>,
    pub cadence_rpm: f64,
    pub power_w: f64,
    pub metabolic_power_w: f64,
    pub rmsd_sd_units: BTreeMap<String, f64>,
    pub rmsd_average: f64,
    pub nodes: Option<usize>,
    pub scheme: Option<String>,
    pub variables: Option<usize>,
    pub constraints: Option<usize>,
    pub jacobian_nonzeros: Option<usize>,
    pub largest_violations: Vec<(String, f64)>,
    /// First stage of the exponent homotopy, when the default guess went through it (its
    /// iterations and seconds are included in `iterations` and `solve_seconds`).
    pub continuation: Option<crate::solve::Continuation>,
    /// Hessian used by Ipopt: `exact` or `limited-memory`.
    pub hessian: String,
    /// MUMPS's fill-reducing ordering (`mumps_pivot_order`: 0 AMD, 2 AMF, 3 SCOTCH), when set.
    pub mumps_pivot_order: Option<i32>,
    /// Every mesh solved, coarsest first (the last is this result's; one entry for a cold
    /// solve). `iterations` and `solve_seconds` above are their sums.
    pub mesh_stages: Vec<crate::solve::MeshStage>,
    /// Iterations (all stages) whose step needed an inertia correction.
    pub regularised_iterations: usize,
    pub revolution: crate::analysis::RevolutionSummary,
    /// Model (absolute path and content hash), criterion, settings and tool of the result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<crate::io::result_dir::Provenance>,
}

#[derive(Debug, Clone, Serialize)]
pub struct TermValue {
    pub term: String,
    pub weight: f64,
    pub value: f64,
    pub weighted: f64,
}

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct SolveArgs {
    pub model: PathBuf,
    /// TRACKING, STRESS, ACT, ENERGY, SMOOTH-ENERGY, FDOT, or a criterion TOML file.
    #[arg(long, long_help = criterion_long_help())]
    pub criterion: String,
    /// Exponent of STRESS / ACT (default 10).
    #[arg(long)]
    pub exponent: Option<f64>,
    /// Mesh intervals.
    #[arg(long, default_value_t = 100)]
    pub nodes: usize,
    #[arg(long, default_value = "hermite-simpson")]
    pub scheme: Scheme,
    /// Warm start: a result directory (or its solution.json).
    #[arg(long)]
    pub guess: Option<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
    /// Ipopt's convergence tolerance (see `DEFAULT_TOL` in the docs: 1e-6 leaves the
    /// optimum biased by the barrier).
    #[arg(long, default_value_t = DEFAULT_TOL)]
    pub tol: f64,
    #[arg(long, default_value_t = 3000)]
    pub max_iter: u32,
    /// Reference data CSV (default: the compiled-in Park & Caldwell data).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// MUMPS ordering: scotch (default: nested dissection, single-threaded, about 2x
    /// faster here), amf or amd (the older choices). All three are bit-reproducible.
    #[arg(long, default_value = "scotch")]
    pub ordering: Ordering,
    /// Coarser meshes solved first, each warm-starting the next, e.g. 25,50 before
    /// --nodes 100 (default: 13,50 for 100, 13,25 for 50, 16 for 31; none with --guess).
    // `None`: the default chain (`crate::solve::default_mesh_sequence`) from the default
    // guess, none from `--guess`.
    #[arg(long, value_delimiter = ',')]
    pub mesh_sequence: Option<Vec<usize>>,
    /// One cold solve on the final mesh (no mesh sequence).
    #[arg(long)]
    pub no_sequence: bool,
    #[arg(long)]
    pub quiet: bool,
    /// Replace an existing result directory --out.
    #[arg(long)]
    pub force: bool,
    /// Allow more than 2000 mesh intervals.
    // The limit is `MAX_NODES`.
    #[arg(long)]
    pub allow_large: bool,
}

/// `solve --help` for `--criterion`: the presets and the registered term kinds.
fn criterion_long_help() -> String {
    format!(
        "TRACKING, STRESS, ACT, ENERGY, SMOOTH-ENERGY, FDOT, or a criterion TOML file (docs/CRITERIA.md).\n\n{}",
        crate::criteria::registry::help()
    )
}

/// Largest `--nodes` accepted without `--allow-large`.
pub const MAX_NODES: usize = 2000;

/// Rough memory of a solve per mesh interval [bytes] (Hermite–Simpson, KKT factors included;
/// `solve --nodes 100000` was heading for about 7 GB).
pub const BYTES_PER_NODE: f64 = 7.0e4;

/// The `--nodes` limit of commands without `--allow-large` (studies, `compare --refine`).
pub fn check_nodes_capped(nodes: usize) -> Result<(), String> {
    nodes_within(
        nodes,
        false,
        " here",
        "only `solve --allow-large` goes beyond it",
    )
}

/// The `--nodes` limit: at least 2, at most [`MAX_NODES`] unless `allow_large`.
pub fn check_nodes(nodes: usize, allow_large: bool) -> Result<(), String> {
    nodes_within(nodes, allow_large, "", "add --allow-large to run it anyway")
}

fn nodes_within(nodes: usize, allow_large: bool, place: &str, remedy: &str) -> Result<(), String> {
    if nodes < 2 {
        return Err(format!("--nodes must be at least 2 (got {nodes})"));
    }
    if nodes > MAX_NODES && !allow_large {
        return Err(format!(
            "--nodes {nodes} exceeds the limit of {MAX_NODES}{place} (a solve would need roughly {:.1} GB of memory and hours); {remedy}",
            nodes as f64 * BYTES_PER_NODE / 1e9
        ));
    }
    Ok(())
}

/// Fill-reducing ordering MUMPS uses for the KKT factorisations (`mumps_pivot_order`).
///
/// `scotch` (nested dissection, the default) factorises the pedaling KKT systems about 2×
/// faster than `amf` (fewer flops and delayed pivots); it is bit-reproducible because SCOTCH
/// runs single-threaded ([`crate::solver::process`]). `amf` (the default before 2026-12-15)
/// and `amd` are reproducible too and kept for comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ordering {
    Amf,
    Amd,
    #[default]
    Scotch,
}

impl Ordering {
    /// The value of Ipopt's `mumps_pivot_order`.
    pub fn pivot_order(self) -> i32 {
        match self {
            Ordering::Amd => 0,
            Ordering::Amf => 2,
            Ordering::Scotch => 3,
        }
    }
}

impl std::str::FromStr for Ordering {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "amf" => Ok(Ordering::Amf),
            "amd" => Ok(Ordering::Amd),
            "scotch" => Ok(Ordering::Scotch),
            _ => Err(format!(
                "unknown ordering {s:?} (scotch: default, fastest; amf or amd: slower; all three reproducible)"
            )),
        }
    }
}

/// Criterion by preset name or TOML file.
pub fn criterion_from_arg(arg: &str, exponent: Option<f64>) -> Result<CriterionConfig, String> {
    let p = Path::new(arg);
    if arg.ends_with(".toml") || p.is_file() {
        if exponent.is_some() {
            return Err(
                "--exponent cannot be combined with a criterion file (set exponents in the file)"
                    .into(),
            );
        }
        CriterionConfig::load(p)
    } else {
        CriterionConfig::preset(arg, exponent)
    }
}

/// Ipopt's convergence tolerance (`tol`) of `pedalopt solve`, the studies and `compare
/// --refine`, since 2026-12-15 (before: 1e-6).
///
/// At 1e-6 the interior-point iterates stop while the barrier term still biases them: the
/// objectives of these problems are O(0.01–1) and thousands of variable bounds are nearly
/// active, so a final barrier parameter ≈ 1e-7 moves the optimum measurably. Measured at
/// N = 50 from the default guess (2026-12-15), STRESS10 cold: tol 1e-6 objective 0.0081784,
/// whole-body metabolic power 1168.9 W; tol 1e-8 0.0080604, 1112.1 W; tol 1e-9 0.0080576,
/// 1107.8 W — the metabolic power of the 1e-6 "optimum" was 5 % off. ACT10 with the mesh
/// sequence: tol 1e-8 0.0447729 / 1102.64 W against tol 1e-9 cold 0.0447721 / 1102.63 W.
/// The mesh sequence makes the tighter tolerance cheap (STRESS10 3.5 s CPU at 1e-8 against
/// 2.9 s at 1e-6; ACT10 4.2 s against 4.5 s).
pub const DEFAULT_TOL: f64 = 1e-8;

/// Default Ipopt settings of pedalopt (documented in README and `docs/CRITERIA.md`): tol
/// 1e-6, the exact Hessian of the Lagrangian when every criterion term provides second
/// derivatives (else limited-memory BFGS), the monotone (Fiacco–McCormick) barrier update,
/// MUMPS with the nested-dissection ordering SCOTCH, single-threaded (`mumps_pivot_order` 3,
/// see [`Ordering`] and [`crate::solver::process`]) and without its permuting
/// (maximum-transversal) scaling (`mumps_permuting_scaling` 0).
///
/// Measured at N = 50 Hermite–Simpson from the default guess on the 2-core development
/// machine (2026-12-13):
/// - permuting scaling 7 (MUMPS's automatic choice) → 0: ACT10 164 → 113 iterations,
///   48.7 → 13.0 s; TRACKING 134 → 72 iterations, 61.8 → 7.1 s; FDOT (exact Hessian) > 625
///   iterations with inertia correction at every step → Optimal in 268 iterations, 23 s;
///   same objectives to 5 digits where both converged.
/// - ordering: with scaling 0, MUMPS's automatic ordering (7) gave different iterates on
///   identical repeated solves (ACT10: 122 vs 115 iterations), as METIS (5) and SCOTCH (3)
///   always do; AMF (2) and AMD (0) gave bit-identical solutions (130/130 and 125/125
///   iterations), AMF the faster of the two.
/// - the adaptive barrier update with the automatic scaling took 608 (TRACKING) and 1524
///   (STRESS10) iterations; with scaling 0 it is on a par with monotone (ACT10 121,
///   TRACKING 82, STRESS10 108 vs 113, 72, 109 iterations).
pub fn default_ipopt(tol: f64, max_iter: u32) -> IpoptSettings {
    IpoptSettings {
        tol,
        max_iter,
        mu_strategy: crate::solver::MuStrategy::Monotone,
        ..IpoptSettings::default()
    }
    .with_int_option("mumps_pivot_order", Ordering::default().pivot_order())
    .with_int_option("mumps_permuting_scaling", 0)
}

/// The warm-start source for a solve of `criterion`, validated as in [`guess_from_model`]. A
/// collocation solution (its scheme and mesh recorded) becomes a [`GuessSource::Mesh`]:
/// copied onto the same mesh, resampled consistently with its scheme onto another. It is
/// warm-started (barrier near the solution, and on the same mesh its stored multipliers)
/// when it converged and solved the criterion `criterion`; any other result (a simulation,
/// an annealing result, another criterion's optimum) is a primal guess with a cold barrier.
/// `note` receives one line saying which it is.
pub fn guess_for_criterion(
    path: Option<&Path>,
    sys: &System,
    model: Option<&Path>,
    criterion: &str,
    note: &mut dyn FnMut(String),
) -> Result<GuessSource, String> {
    let Some(p) = path else {
        return Ok(GuessSource::Default);
    };
    let s = load_guess(p, sys, model)?;
    let (Some(scheme), Some(intervals)) = (s.scheme.as_deref(), s.intervals) else {
        note(format!(
            "guess {}: a {} result, interpolated linearly in time (cold start)",
            p.display(),
            s.kind
        ));
        return Ok(GuessSource::Points {
            times: s.times,
            values: s.points,
        });
    };
    let scheme: Scheme = scheme
        .parse()
        .map_err(|e| format!("guess {}: {e}", p.display()))?;
    let same_criterion = s.criterion.as_deref() == Some(criterion);
    let converged = s.converged == Some(true);
    let warm = same_criterion && converged;
    note(format!(
        "guess {}: {} optimum on {} {} intervals{}",
        p.display(),
        s.criterion.as_deref().unwrap_or("collocation"),
        intervals,
        scheme.name(),
        if warm {
            " (same criterion, converged: warm start)"
        } else if !converged {
            " (did not converge: cold start from its point)"
        } else {
            " (another criterion: cold start from its point)"
        }
    ));
    Ok(GuessSource::Mesh(crate::solve::MeshGuess {
        scheme,
        intervals,
        points: s.points,
        multipliers: s.multipliers,
        warm,
    }))
}

/// Largest magnitude of any value accepted in a warm start (angles, speeds, forces, moments,
/// lengths of a pedaling revolution are far below it; 1e300 is a broken file).
pub const GUESS_MAX_ABS: f64 = 1e6;

/// Build the warm-start source from a file or directory (without a model hash check; see
/// [`guess_from_model`]).
pub fn guess_from(path: Option<&Path>, sys: &System) -> Result<GuessSource, String> {
    guess_from_model(path, sys, None)
}

/// Build the warm-start source from a result directory (or its `solution.json`), validated:
/// a directory must be complete (`summary.json` beside `solution.json`), the variables must be
/// this model's by name and number, every value finite and below [`GUESS_MAX_ABS`] in
/// magnitude, the revolution as long as this task's; with `model`, the result's recorded model
/// hash must match that file's. Prints what it used (and "guess from an unconverged solve"
/// when the source did not converge).
pub fn guess_from_model(
    path: Option<&Path>,
    sys: &System,
    model: Option<&Path>,
) -> Result<GuessSource, String> {
    let Some(p) = path else {
        return Ok(GuessSource::Default);
    };
    let s = load_guess(p, sys, model)?;
    Ok(GuessSource::Points {
        times: s.times,
        values: s.points,
    })
}

/// The validated solution file behind a `--guess` (see [`guess_from_model`]).
fn load_guess(p: &Path, sys: &System, model: Option<&Path>) -> Result<SolutionFile, String> {
    let file = SolutionFile::file_of(p);
    let summary_path = file
        .parent()
        .map(|d| d.join("summary.json"))
        .unwrap_or_else(|| PathBuf::from("summary.json"));
    if p.is_dir() && !summary_path.is_file() {
        return Err(format!(
            "guess {} has no summary.json: not a complete result directory (an interrupted run?); give {} itself to use it anyway",
            p.display(),
            file.display()
        ));
    }
    let s = SolutionFile::load(p)?;
    if let Some(m) = model {
        crate::io::result_dir::check_model(&file, s.provenance.as_ref(), m)?;
    }
    let expected = crate::ocp::variable_names(sys);
    if s.variables.len() != expected.len() {
        return Err(format!(
            "guess {} has {} variables per point; this model needs {}",
            p.display(),
            s.variables.len(),
            expected.len()
        ));
    }
    if let Some(j) = (0..expected.len()).find(|&j| s.variables[j] != expected[j]) {
        return Err(format!(
            "guess {}: variable {j} is `{}`, this model's is `{}` (a renamed variable, or a result of another model)",
            file.display(),
            s.variables[j],
            expected[j]
        ));
    }
    if (s.period_s - sys.model.task.period()).abs() > 1e-9 {
        return Err(format!(
            "guess {} covers {} s; this task's revolution lasts {} s",
            p.display(),
            s.period_s,
            sys.model.task.period()
        ));
    }
    for (k, point) in s.points.iter().enumerate() {
        if let Some(j) = point
            .iter()
            .position(|v| !(v.is_finite() && v.abs() <= GUESS_MAX_ABS))
        {
            return Err(format!(
                "guess {}: point {k}, variable `{}` = {:e} is not a plausible value (|value| ≤ {:e} expected)",
                file.display(),
                s.variables[j],
                point[j],
                GUESS_MAX_ABS
            ));
        }
    }
    let summary: Option<serde_json::Value> = std::fs::read_to_string(&summary_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    match &summary {
        None => eprintln!(
            "note: guess {} has no readable summary.json beside it; whether its solve converged is unknown",
            file.display()
        ),
        Some(v) if v["kind"] == "collocation" && v["converged"] == false => eprintln!(
            "note: guess from an unconverged solve ({}: status {})",
            summary_path.display(),
            v["status"].as_str().unwrap_or("?")
        ),
        Some(_) => {}
    }
    eprintln!(
        "guess: {} points of a {} result from {}",
        s.points.len(),
        s.kind,
        file.display()
    );
    Ok(s)
}

/// Write every output of a solve into `out`; returns the summary.
pub fn write_outputs(
    out: &Path,
    sys: &System,
    model_path: &Path,
    settings: &SolveSettings,
    outcome: &crate::solve::SolveOutcome,
    reference: &crate::reference::ReferenceSet,
    kind: &str,
) -> Result<SolveSummary, String> {
    super::create_dir(out)?;
    let provenance = crate::io::result_dir::Provenance::new(
        model_path,
        Some(&settings.criterion.name),
        serde_json::json!({
            "kind": kind,
            "criterion": settings.criterion,
            "scheme": settings.scheme.name(),
            "intervals": settings.intervals,
            "tol": settings.ipopt.tol,
            "max_iter": settings.ipopt.max_iter,
        }),
    )?;
    let model_abs = provenance.model_path.clone();
    let title = format!(
        "{} ({}, N = {})",
        settings.criterion.name,
        settings.scheme.name(),
        settings.intervals
    );
    let (rev, rmsd) = crate::outputs::write_revolution(
        out,
        &title,
        sys,
        &outcome.samples,
        Some(reference),
        &[
            super::tool_version(),
            format!("criterion {}", settings.criterion.name),
        ],
    )?;
    let t = &outcome.nlp.transcription;
    let names: Vec<String> = (0..t.n_vars)
        .map(|j| crate::transcription::Dae::variable_name(&t.dae, j))
        .collect();
    let times = t.point_times();
    let points = t.point_vectors(&outcome.report.x);
    let sol = SolutionFile {
        format_version: 1,
        kind: kind.into(),
        model: model_abs.clone(),
        period_s: sys.model.task.period(),
        scheme: Some(settings.scheme.name().into()),
        intervals: Some(settings.intervals),
        variables: names,
        times,
        points,
        criterion: Some(settings.criterion.name.clone()),
        converged: Some(outcome.report.is_success()),
        multipliers: Some(outcome.report.multipliers()),
        provenance: Some(provenance.clone()),
    };
    crate::io::json::write_json_pretty(out.join("solution.json"), &sol)
        .map_err(|e| e.to_string())?;
    let rm: BTreeMap<String, f64> = rmsd.iter().cloned().collect();
    let tracked: Vec<f64> = crate::outputs::default_tracked_names()
        .iter()
        .filter_map(|k| rm.get(*k).copied())
        .collect();
    let summary = SolveSummary {
        format_version: crate::outputs::SUMMARY_FORMAT_VERSION,
        tool: super::tool_version(),
        kind: kind.into(),
        model: model_abs,
        status: outcome.report.status.to_string(),
        converged: outcome.report.status.is_success(),
        criterion: settings.criterion.name.clone(),
        criterion_terms: outcome
            .term_values
            .iter()
            .zip(&settings.criterion.terms)
            .map(|((n, v, w), tc)| TermValue {
                term: n.clone(),
                weight: tc.weight,
                value: *v,
                weighted: *w,
            })
            .collect(),
        objective: outcome.objective,
        iterations: outcome.report.iterations,
        solve_seconds: Some(outcome.report.wall_seconds),
        evaluation_seconds: Some(outcome.report.evaluation_seconds.total()),
        evaluation_share: Some(outcome.report.evaluation_share()),
        cadence_rpm: rev.cadence_rpm,
        power_w: rev.power_w,
        metabolic_power_w: rev.metabolic_power_w,
        rmsd_average: tracked.iter().sum::<f64>() / tracked.len().max(1) as f64,
        rmsd_sd_units: rm,
        nodes: Some(settings.intervals),
        scheme: Some(settings.scheme.name().into()),
        variables: Some(t.n_x()),
        constraints: Some(t.n_g()),
        jacobian_nonzeros: Some(t.jacobian_nnz()),
        largest_violations: outcome.largest_violations.clone(),
        continuation: outcome.continuation.clone(),
        hessian: if t.has_hessian() && !settings.effective_ipopt().limited_memory {
            "exact".into()
        } else {
            "limited-memory".into()
        },
        mumps_pivot_order: settings
            .ipopt
            .extra_options
            .iter()
            .rev()
            .find(|(name, _)| name == "mumps_pivot_order")
            .and_then(|(_, v)| match v {
                crate::solver::IpoptOption::Int(i) => Some(*i),
                _ => None,
            }),
        mesh_stages: outcome.stages.clone(),
        regularised_iterations: outcome.report.regularised_iterations,
        revolution: rev,
        provenance: Some(provenance),
    };
    crate::io::json::write_json_pretty(out.join("summary.json"), &summary)
        .map_err(|e| e.to_string())?;
    Ok(summary)
}

/// Iterations between the progress lines printed when stderr is not a terminal.
pub const PROGRESS_EVERY: usize = 10;

/// A progress display of Ipopt iterations on stderr.
pub fn progress_bar(quiet: bool) -> Option<indicatif::ProgressBar> {
    if quiet {
        return None;
    }
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}").unwrap(),
    );
    Some(pb)
}

pub fn run(args: &SolveArgs) -> Result<i32, String> {
    check_nodes(args.nodes, args.allow_large)?;
    if !(args.tol.is_finite() && args.tol > 0.0) {
        return Err(format!("--tol must be positive (got {})", args.tol));
    }
    if args.max_iter == 0 {
        return Err("--max-iter must be at least 1".into());
    }
    let sys = super::load_system(&args.model)?;
    let reference =
        crate::outputs::load_reference(args.reference.as_deref(), sys.model.crank_length)?;
    let criterion = criterion_from_arg(&args.criterion, args.exponent)?;
    let guess = guess_for_criterion(
        args.guess.as_deref(),
        &sys,
        Some(&args.model),
        &criterion.name,
        &mut |line| {
            if !args.quiet {
                eprintln!("{line}")
            }
        },
    )?;
    if args.no_sequence && args.mesh_sequence.is_some() {
        return Err("--no-sequence and --mesh-sequence exclude each other".into());
    }
    let mesh_sequence = match (&args.mesh_sequence, args.no_sequence, &guess) {
        (Some(seq), _, _) => {
            crate::solve::check_mesh_sequence(seq, args.nodes)
                .map_err(|e| format!("--mesh-sequence: {e}"))?;
            seq.clone()
        }
        (None, true, _) | (None, false, GuessSource::Points { .. } | GuessSource::Mesh(_)) => {
            Vec::new()
        }
        (None, false, GuessSource::Default) => crate::solve::default_mesh_sequence(args.nodes),
    };
    // The output location is checked (and a temporary sibling created) before the solve.
    let result_dir = crate::io::result_dir::ResultDir::prepare(&args.out, args.force, "--out")?;
    let settings = SolveSettings {
        criterion,
        intervals: args.nodes,
        scheme: args.scheme,
        guess,
        ipopt: default_ipopt(args.tol, args.max_iter)
            .with_int_option("mumps_pivot_order", args.ordering.pivot_order()),
        mesh_sequence,
    };
    let pb = progress_bar(args.quiet);
    // Without a terminal (batch jobs, logs) the spinner is hidden: print a plain line every
    // PROGRESS_EVERY iterations instead.
    let plain = !args.quiet && !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    let mut cb = |it: &IterationInfo| {
        let line = || {
            format!(
                "iteration {:>4}  objective {:.6e}  infeasibility {:.2e}  dual {:.2e}{}",
                it.iteration,
                it.objective,
                it.primal_infeasibility,
                it.dual_infeasibility,
                if matches!(it.mode, crate::solver::AlgorithmMode::Restoration) {
                    "  (restoration)"
                } else {
                    ""
                }
            )
        };
        if plain && it.iteration.is_multiple_of(PROGRESS_EVERY) {
            eprintln!("[{:.0} s] {}", started.elapsed().as_secs_f64(), line());
        } else if let Some(pb) = &pb {
            pb.set_message(line());
            pb.tick();
        }
        true
    };
    let outcome = crate::solve::solve(&sys, &settings, &reference, Some(&mut cb))?;
    if let Some(pb) = &pb {
        pb.finish_and_clear();
    }
    let summary = write_outputs(
        result_dir.path(),
        &sys,
        &args.model,
        &settings,
        &outcome,
        &reference,
        "collocation",
    )?;
    result_dir.commit()?;
    print_summary(&summary);
    if !summary.converged {
        eprintln!(
            "solve did NOT converge: {}; largest constraint violations:",
            summary.status
        );
        for (name, v) in &summary.largest_violations {
            eprintln!("  {v:.3e}  {name}");
        }
        return Ok(1);
    }
    Ok(0)
}

/// Print the headline numbers of a solve.
pub fn print_summary(s: &SolveSummary) {
    println!(
        "{}: {} after {} iterations in {:.2} s (functions and Jacobians {:.1} % of it)",
        s.criterion,
        s.status,
        s.iterations,
        s.solve_seconds.unwrap_or(f64::NAN),
        100.0 * s.evaluation_share.unwrap_or(f64::NAN)
    );
    if s.mesh_stages.len() > 1 {
        println!(
            "  mesh sequence: {}",
            s.mesh_stages
                .iter()
                .map(|m| format!(
                    "N = {} ({}, {} it, {:.2} s, objective {:.6e})",
                    m.intervals,
                    if m.status.starts_with("Solve_Succeeded") {
                        "optimal".to_string()
                    } else {
                        m.status.clone()
                    },
                    m.iterations,
                    m.seconds,
                    m.objective
                ))
                .collect::<Vec<_>>()
                .join(" -> ")
        );
    }
    println!(
        "  objective {:.6e} ({} terms: {})",
        s.objective,
        s.criterion_terms.len(),
        s.criterion_terms
            .iter()
            .map(|t| format!("{} = {:.4e} x {:.3e}", t.term, t.value, t.weight))
            .collect::<Vec<_>>()
            .join("; ")
    );
    println!(
        "  cadence {:.3} rpm, power {:.2} W, whole-body metabolic power {:.1} W, force effectiveness {:.1} %",
        s.cadence_rpm,
        s.power_w,
        s.metabolic_power_w,
        100.0 * s.revolution.force_effectiveness[0]
    );
    print_rmsd(s);
    print_operating_ranges(s);
}

/// The fibre operating-length line of a result summary: the muscles whose normalised fibre
/// length leaves [`crate::validation::OPERATING_RANGE`] over the revolution, named with their
/// ranges.
pub fn print_operating_ranges(s: &SolveSummary) {
    let [lo, hi] = crate::validation::OPERATING_RANGE;
    let outside: Vec<String> = s
        .revolution
        .muscles
        .iter()
        .filter(|(_, m)| m.fibre_length_range[0] < lo || m.fibre_length_range[1] > hi)
        .map(|(name, m)| {
            format!(
                "{name} {:.2}..{:.2}",
                m.fibre_length_range[0], m.fibre_length_range[1]
            )
        })
        .collect();
    if outside.is_empty() {
        println!("  fibre lengths within {lo}..{hi} L_opt for every muscle");
    } else {
        println!(
            "  fibre lengths outside {lo}..{hi} L_opt: {}",
            outside.join(", ")
        );
    }
}

/// The RMSD line of a result summary (shared by `solve` and `anneal`).
pub fn print_rmsd(s: &SolveSummary) {
    println!(
        "  RMSD vs reference (SD units): {} (average of tracked channels {:.3})",
        s.rmsd_sd_units
            .iter()
            .map(|(k, v)| format!("{k} {v:.2}"))
            .collect::<Vec<_>>()
            .join(", "),
        s.rmsd_average
    );
}
