//! Shared pieces of the study reports: running a set of collocation solves, Markdown tables,
//! timing and activation charts.

use crate::commands::solve::{SolveSummary, default_ipopt, legacy_ipopt, write_outputs};
use crate::criteria::CriterionConfig;
use crate::io::plot::{Figure, Panel, Series, Style, write_svg};
use crate::solve::{GuessSource, SolveSettings};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Why a study cannot run its solves or write its report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// An error of the command layer the studies still call into (the node-count check,
    /// writing a solve's outputs, `pedalopt anneal`): its message.
    #[error("{0}")]
    Command(String),
    #[error(transparent)]
    Model(#[from] crate::error::ModelError),
    #[error(transparent)]
    ReferenceMoments(#[from] crate::reference_moments::ReferenceMomentsError),
    #[error(transparent)]
    Criterion(#[from] crate::criteria::CriterionError),
    #[error(transparent)]
    Solve(#[from] crate::solve::SolveError),
    #[error(transparent)]
    ResultDir(#[from] crate::io::result_dir::ResultDirError),
    /// A result file of a solve that cannot be read, or a figure that cannot be written.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
    #[error("cannot start the study worker {}: {source}", .program.display())]
    WorkerStart {
        program: PathBuf,
        source: std::io::Error,
    },
    #[error("study worker for {label}: {source}")]
    WorkerWait {
        label: String,
        source: std::io::Error,
    },
    /// A worker process that ended unsuccessfully, with its standard error (trailing white
    /// space trimmed).
    #[error("the solve of {label} failed ({status}):\n{stderr}")]
    WorkerFailed {
        label: String,
        status: std::process::ExitStatus,
        stderr: String,
    },
    /// A `solution.json` without a variable the report needs.
    #[error("{}: no variable {name}", .path.display())]
    NoVariable { path: PathBuf, name: String },
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write report: {0}")]
    WriteReport(std::io::Error),
    /// The seed's numbers (`data/seed/results.toml`) cannot be read.
    #[error(transparent)]
    Seed(#[from] super::seed::SeedError),
    #[error(transparent)]
    Scan(#[from] super::scan::ScanError),
    #[error("--starts must be at least 1 (got {0})")]
    Starts(usize),
    /// `--only` without a criterion file to run.
    #[error("--only runs just the --criterion files: give at least one --criterion FILE")]
    OnlyWithoutCriterion,
    #[error("--reuse applies with --only (the built-in criteria's results to reuse)")]
    ReuseWithoutOnly,
    /// A criterion file whose `name` cannot label a row and a result folder of the study.
    #[error("criterion file {}: name {name:?} {reason}", .path.display())]
    CriterionName {
        path: PathBuf,
        name: String,
        reason: String,
    },
    /// A directory to reuse results from that has no study manifest.
    #[error(
        "{} has no study.json: --only reuses the built-in criteria's results of a Study One directory written with its study.json; run the study without --only first",
        .dir.display()
    )]
    NoManifest { dir: PathBuf },
    /// The stored study was made with other settings than this run's.
    #[error(
        "cannot reuse the built-in criteria's results in {}: {}; run the study without --only, or give the stored settings",
        .dir.display(),
        .differences.join("; ")
    )]
    ReuseMismatch {
        dir: PathBuf,
        differences: Vec<String>,
    },
    /// A criterion the stored study lists whose results are missing.
    #[error("{}: the stored study lists {label}, but {} is missing", .dir.display(), .missing.display())]
    StoredMissing {
        dir: PathBuf,
        label: String,
        missing: PathBuf,
    },
    /// An `--only` run in place that would drop the stored results of criteria not named
    /// again.
    #[error(
        "--out {} holds the results of the criteria {} from files not named in this --only run, which would drop them; name them again with --criterion, add --force to drop them, or write a new study with --out NEW --reuse {}",
        .out.display(),
        .labels.join(", "),
        .out.display()
    )]
    WouldDrop { out: PathBuf, labels: Vec<String> },
    #[error("cannot copy {} to {}: {source}", .from.display(), .to.display())]
    Copy {
        from: PathBuf,
        to: PathBuf,
        source: std::io::Error,
    },
}

/// One finished solve of a study.
#[derive(Clone)]
pub struct StudyRun {
    pub label: String,
    pub summary: SolveSummary,
    /// Right-leg excitation/activation per muscle at the points (for charts).
    pub crank_deg: Vec<f64>,
    pub activation: Vec<Vec<f64>>,
    pub out_dir: std::path::PathBuf,
}

/// One collocation solve of a study: a preset criterion or a criterion file on a model, from
/// a starting point, written into `dir`.
#[derive(Debug, Clone)]
pub struct SolveJob {
    pub label: String,
    pub model: PathBuf,
    /// Preset name and exponent (`CriterionConfig::preset`); ignored when `criterion_file`
    /// is set.
    pub criterion: String,
    pub exponent: Option<f64>,
    /// A criterion TOML file (`CriterionConfig::load`) instead of the preset.
    pub criterion_file: Option<PathBuf>,
    pub intervals: usize,
    pub dir: PathBuf,
    /// Where the solve starts.
    pub guess: JobGuess,
    /// Ipopt's iteration limit (per stage of the mesh sequence).
    pub max_iter: u32,
    /// Solve with the solver settings of before 2026-12-15 (`legacy_ipopt`, one cold solve
    /// on the final mesh) instead of today's: for measuring the speed-up side by side.
    pub legacy_solver: bool,
}

/// Ipopt's iteration limit of the studies' solves (as `pedalopt solve`'s default).
pub const STUDY_MAX_ITER: u32 = 3000;

/// The starting point of a study's solve.
#[derive(Debug, Clone, PartialEq)]
pub enum JobGuess {
    /// The default guess (reference kinematics + static optimisation) through the default
    /// mesh sequence, as `pedalopt solve` without `--guess`.
    Default,
    /// The solution stored in a result directory (another criterion's optimum): one cold
    /// solve on the final mesh from its point, as `pedalopt solve --guess DIR`.
    Solution(PathBuf),
    /// The default guess with each muscle's activation and excitation scaled by its own
    /// random factor (`studies::starts::perturb`), one cold solve on the final mesh.
    Perturbed { seed: u64, scale: f64 },
}

impl SolveJob {
    /// A preset criterion from the default guess.
    pub fn preset(
        label: String,
        model: PathBuf,
        criterion: &str,
        exponent: Option<f64>,
        intervals: usize,
        dir: PathBuf,
    ) -> SolveJob {
        SolveJob {
            label,
            model,
            criterion: criterion.to_string(),
            exponent,
            criterion_file: None,
            intervals,
            dir,
            guess: JobGuess::Default,
            max_iter: STUDY_MAX_ITER,
            legacy_solver: false,
        }
    }

    /// The criterion this job solves.
    pub fn criterion_config(&self) -> Result<CriterionConfig, StudyError> {
        Ok(match &self.criterion_file {
            Some(f) => CriterionConfig::load(f)?,
            None => CriterionConfig::preset(&self.criterion, self.exponent)?,
        })
    }
}

/// How a study runs its independent solves.
#[derive(Debug, Clone, Default)]
pub struct Workers {
    /// The pedalopt executable that runs one solve per process (`pedalopt study-worker`);
    /// `None` solves in this process, one after the other.
    pub program: Option<PathBuf>,
    /// Processes at once (≥ 1).
    pub jobs: usize,
}

impl Workers {
    /// How many solves run at once.
    pub fn at_once(&self) -> usize {
        if self.program.is_some() {
            self.jobs.max(1)
        } else {
            1
        }
    }

    /// Solves in this process, one after the other.
    pub fn serial() -> Workers {
        Workers {
            program: None,
            jobs: 1,
        }
    }
}

/// Solve `job` in this process and write its outputs (what `pedalopt study-worker` runs).
pub fn solve_job(job: &SolveJob) -> Result<(), StudyError> {
    let sys = crate::system::System::new(crate::model::Model::load(&job.model)?);
    let reference = crate::reference_moments::reference_with_moments(&sys)?;
    let criterion = job.criterion_config()?;
    let mut settings = SolveSettings {
        criterion,
        intervals: job.intervals,
        scheme: crate::transcription::Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: if job.legacy_solver {
            legacy_ipopt(job.max_iter)
        } else {
            default_ipopt(crate::commands::solve::DEFAULT_TOL, job.max_iter)
        },
        mesh_sequence: if job.legacy_solver {
            Vec::new()
        } else {
            crate::solve::default_mesh_sequence(job.intervals)
        },
    };
    match &job.guess {
        JobGuess::Default => {}
        JobGuess::Solution(dir) => {
            settings.guess = crate::commands::solve::guess_for_criterion(
                Some(dir),
                &sys,
                Some(&job.model),
                &settings.criterion.name,
                &mut |_| {},
            )
            .map_err(StudyError::Command)?;
            settings.mesh_sequence = Vec::new();
        }
        JobGuess::Perturbed { seed, scale } => {
            settings.guess =
                super::starts::perturbed_guess(&sys, &settings, &reference, *seed, *scale)?;
            settings.mesh_sequence = Vec::new();
        }
    }
    let outcome = crate::solve::solve(&sys, &settings, &reference, None)?;
    write_outputs(
        &job.dir,
        &sys,
        &job.model,
        &settings,
        &outcome,
        &reference,
        "collocation",
    )
    .map_err(StudyError::Command)?;
    Ok(())
}

/// Run every job — in worker processes when `workers.program` is set, at most `workers.jobs`
/// at once — and read the results back in the jobs' order. Each solve is deterministic and
/// independent of the process it runs in (`crate::solver::process`), and the report reads
/// every run from its files either way, so a parallel study writes the same solutions and
/// reports as a serial one (`tests/study_parallel.rs`).
pub fn run_jobs(jobs: &[SolveJob], workers: &Workers) -> Result<Vec<StudyRun>, StudyError> {
    match &workers.program {
        None => {
            for job in jobs {
                eprintln!("  solving {}", job.label);
                solve_job(job)?;
            }
        }
        Some(program) => run_in_processes(program, jobs, workers.at_once())?,
    }
    jobs.iter().map(|j| load_run(&j.dir, &j.label)).collect()
}

fn run_in_processes(program: &Path, jobs: &[SolveJob], at_once: usize) -> Result<(), StudyError> {
    use std::process::{Child, Command, Stdio};
    let spawn = |job: &SolveJob| -> Result<Child, StudyError> {
        let mut cmd = Command::new(program);
        cmd.arg("study-worker")
            .arg("--model")
            .arg(&job.model)
            .arg("--criterion")
            .arg(&job.criterion)
            .arg("--nodes")
            .arg(job.intervals.to_string())
            .arg("--out")
            .arg(&job.dir);
        if let Some(p) = job.exponent {
            cmd.arg("--exponent").arg(format!("{p:?}"));
        }
        if let Some(f) = &job.criterion_file {
            cmd.arg("--criterion-file").arg(f);
        }
        cmd.arg("--max-iter").arg(job.max_iter.to_string());
        if job.legacy_solver {
            cmd.arg("--legacy-solver");
        }
        match &job.guess {
            JobGuess::Default => {}
            JobGuess::Solution(dir) => {
                cmd.arg("--guess").arg(dir);
            }
            JobGuess::Perturbed { seed, scale } => {
                cmd.arg("--perturb-seed")
                    .arg(seed.to_string())
                    .arg("--perturb-scale")
                    .arg(format!("{scale:?}"));
            }
        }
        cmd.stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| StudyError::WorkerStart {
                program: program.to_path_buf(),
                source,
            })
    };
    let mut next = 0;
    let mut running: Vec<(usize, Child)> = Vec::new();
    let mut failure: Option<StudyError> = None;
    while next < jobs.len() || !running.is_empty() {
        while failure.is_none() && next < jobs.len() && running.len() < at_once {
            eprintln!("  solving {} (worker process)", jobs[next].label);
            match spawn(&jobs[next]) {
                Ok(child) => running.push((next, child)),
                // The workers already running are waited for before the error is returned.
                Err(e) => failure = Some(e),
            }
            next += 1;
        }
        if running.is_empty() {
            break;
        }
        // Wait for the oldest running worker (jobs take similar times; order is irrelevant
        // to the results).
        let (k, child) = running.remove(0);
        let out = child
            .wait_with_output()
            .map_err(|source| StudyError::WorkerWait {
                label: jobs[k].label.clone(),
                source,
            })?;
        if !out.status.success() && failure.is_none() {
            failure = Some(StudyError::WorkerFailed {
                label: jobs[k].label.clone(),
                status: out.status,
                stderr: String::from_utf8_lossy(&out.stderr).trim_end().to_string(),
            });
        }
    }
    match failure {
        Some(f) => Err(f),
        None => Ok(()),
    }
}

/// A finished solve read back from its result directory: `summary.json` and, for the
/// charts, the crank angle and right-leg activations at the points of `solution.json`.
pub fn load_run(dir: &Path, label: &str) -> Result<StudyRun, StudyError> {
    let summary: SolveSummary = crate::io::json::read_json(dir.join("summary.json"))?;
    let solution: crate::commands::solve::SolutionFile =
        crate::io::json::read_json(dir.join("solution.json"))?;
    let column = |name: &str| {
        solution
            .variables
            .iter()
            .position(|v| v == name)
            .ok_or_else(|| StudyError::NoVariable {
                path: dir.join("solution.json"),
                name: name.to_string(),
            })
    };
    let theta = column("q[theta]")?;
    let crank_deg = solution
        .points
        .iter()
        .map(|p| p[theta].to_degrees())
        .collect();
    // Activations are stored per global muscle, the right leg's first.
    let activations: Vec<usize> = solution
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.starts_with("activation["))
        .map(|(i, _)| i)
        .collect();
    let activation = activations[..activations.len() / 2]
        .iter()
        .map(|&i| solution.points.iter().map(|p| p[i]).collect())
        .collect();
    Ok(StudyRun {
        label: label.to_string(),
        summary,
        crank_deg,
        activation,
        out_dir: dir.to_path_buf(),
    })
}

/// `| a | b |` row.
pub fn row(cells: &[String]) -> String {
    format!("| {} |", cells.join(" | "))
}

pub fn header(cells: &[&str]) -> String {
    format!(
        "{}\n|{}",
        row(&cells.iter().map(|s| s.to_string()).collect::<Vec<_>>()),
        cells.iter().map(|_| "---|").collect::<String>()
    )
}

/// Format an optional number.
pub fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}"))
        .unwrap_or_else(|| "–".into())
}

/// A figure of one panel per muscle in three columns, `panel(m, name)` drawing muscle `m`,
/// written to `path` as SVG.
fn per_muscle_chart(
    path: &Path,
    title: &str,
    muscle_names: &[String],
    panel: impl Fn(usize, &str) -> Panel,
) -> Result<(), StudyError> {
    let fig = muscle_names.iter().enumerate().fold(
        Figure::new(title.to_string()).with_columns(3),
        |fig, (m, name)| fig.with_panel(panel(m, name)),
    );
    Ok(write_svg(path, &fig)?)
}

/// What a chart's panel draws for each run: the run's muscles in it (index into the run's
/// `activation` rows, and the name), `[run][member]`. One member for a plain muscle; two for a
/// biarticular muscle replaced by a uniarticular pair, proximal first.
pub type PanelMembers = Vec<Vec<(usize, String)>>;

/// Every run has muscle `m` of `muscle_names` at index `m`.
fn same_muscles(muscle_names: &[String], runs: &[StudyRun]) -> Vec<(String, PanelMembers)> {
    muscle_names
        .iter()
        .enumerate()
        .map(|(m, name)| {
            (
                name.clone(),
                runs.iter().map(|_| vec![(m, name.clone())]).collect(),
            )
        })
        .collect()
}

/// A series's legend: the run, and the member's name where the panel holds several.
fn member_label(run: &StudyRun, members: &[(usize, String)], name: &str) -> String {
    if members.len() > 1 {
        format!("{} {name}", run.label)
    } else {
        run.label.clone()
    }
}

/// Excitation on/off chart: one panel per muscle, a horizontal bar per run where activation
/// is at or above the analysis threshold (`analysis::ACTIVE_THRESHOLD`).
pub fn timing_chart(
    path: &Path,
    title: &str,
    muscle_names: &[String],
    runs: &[StudyRun],
) -> Result<(), StudyError> {
    timing_chart_grouped(path, title, &same_muscles(muscle_names, runs), runs)
}

/// [`timing_chart`] for runs of different models: panel `p` draws `panels[p].1[k]` of run
/// `k`, a second member 0.3 below the first.
pub fn timing_chart_grouped(
    path: &Path,
    title: &str,
    panels: &[(String, PanelMembers)],
    runs: &[StudyRun],
) -> Result<(), StudyError> {
    let threshold = crate::analysis::ACTIVE_THRESHOLD;
    let names: Vec<String> = panels.iter().map(|(n, _)| n.clone()).collect();
    per_muscle_chart(path, title, &names, |p_index, name| {
        let mut p = Panel::new(format!("{name} active (activation ≥ {threshold})"), "run");
        p.y_range = Some((-0.5, runs.len() as f64 - 0.5));
        for (k, r) in runs.iter().enumerate() {
            let members = &panels[p_index].1[k];
            for (j, (m, member)) in members.iter().enumerate() {
                let y = (runs.len() - 1 - k) as f64 - 0.3 * j as f64;
                // Points where active, as a step series broken by NaN when inactive.
                let (xs, ys) = crate::outputs::cycle_series(&r.crank_deg, |i| {
                    (r.activation[*m][i] >= threshold).then_some(y)
                });
                p = p.with_series(
                    Series::new(member_label(r, members, member), xs, ys).with_colour(k % 8),
                );
            }
        }
        p
    })
}

/// Activation of each muscle over the cycle for every run (one panel per muscle).
pub fn activation_chart(
    path: &Path,
    title: &str,
    muscle_names: &[String],
    runs: &[StudyRun],
) -> Result<(), StudyError> {
    activation_chart_grouped(path, title, &same_muscles(muscle_names, runs), runs)
}

/// [`activation_chart`] for runs of different models, as [`timing_chart_grouped`]; a second
/// member is drawn as points.
pub fn activation_chart_grouped(
    path: &Path,
    title: &str,
    panels: &[(String, PanelMembers)],
    runs: &[StudyRun],
) -> Result<(), StudyError> {
    let names: Vec<String> = panels.iter().map(|(n, _)| n.clone()).collect();
    per_muscle_chart(path, title, &names, |p_index, name| {
        let mut p = Panel::new(format!("{name} activation"), "activation [-]");
        p.y_range = Some((0.0, 1.0));
        for (k, r) in runs.iter().enumerate() {
            let members = &panels[p_index].1[k];
            for (j, (m, member)) in members.iter().enumerate() {
                let (xs, ys) =
                    crate::outputs::cycle_series(&r.crank_deg, |i| Some(r.activation[*m][i]));
                let style = if j > 0 {
                    Style::Points
                } else if k % 2 == 0 {
                    Style::Solid
                } else {
                    Style::Dashed
                };
                p = p.with_series(
                    Series::new(member_label(r, members, member), xs, ys)
                        .with_colour(k % 8)
                        .with_style(style),
                );
            }
        }
        p
    })
}

/// Study One's whole-body metabolic power against a measured range for the task (gross
/// efficiency of cycling at 80 rpm from the literature, `data/seed/results.toml`
/// `[literature]`), with the seed's values, its TRACKING oxygen uptake converted to watts.
pub fn measured_metabolic_section(
    md: &mut String,
    runs: &[StudyRun],
    seed: &super::seed::SeedResults,
) {
    use super::seed::EnergyEquivalent;
    let ge = &seed.literature.gross_efficiency;
    let eq = &seed.literature.energy_equivalent;
    let (mean, low, high) = (
        ge.metabolic_power_w(0.0),
        ge.metabolic_power_w(2.0),
        ge.metabolic_power_w(-2.0),
    );
    let _ = writeln!(
        md,
        "## Whole-body metabolic power against measured values ({:.0} W, {:.0} rpm)\n",
        ge.evaluated_at_w, ge.cadence_rpm
    );
    let _ = writeln!(
        md,
        "Measured: {} ({}; {}). {} subjects at {:.0} rpm, gross efficiency {:.1} ± {:.1} % (mean ± SD); {}. At {:.0} W that is a whole-body metabolic power of {mean:.0} W, and {low:.0}–{high:.0} W for a gross efficiency within 2 SD of the mean (our arithmetic: power / gross efficiency).\n",
        ge.citation,
        ge.url,
        ge.access,
        ge.subjects,
        ge.cadence_rpm,
        ge.mean_pct,
        ge.sd_pct,
        ge.note,
        ge.evaluated_at_w
    );
    let tracking = seed
        .study_one
        .criteria
        .iter()
        .find(|c| c.criterion == "TRACKING")
        .and_then(|c| c.oxygen_uptake_l_min.as_ref());
    let converted = tracking.map(|o| {
        (
            EnergyEquivalent::watts(o.value, eq.kj_per_litre()),
            EnergyEquivalent::watts(o.value, eq.single_value_kj_per_litre),
        )
    });
    if let (Some(o), Some((w, w_single))) = (tracking, converted) {
        let _ = writeln!(
            md,
            "The seed's TRACKING oxygen uptake, {:.2} L/min ({}, {}), is {w:.0} W at {:.2} kJ per litre of O2 ({} {}; RER {:.2}: {}), and {w_single:.0} W at the common single value {:.1} kJ/L ({} {}). The seed's own range (the box in its Fig. 6.1, from seven studies) has no bounds in the text we have.\n",
            o.value,
            o.page(),
            o.location,
            eq.kj_per_litre(),
            eq.citation,
            eq.url,
            eq.rer,
            eq.rer_note,
            eq.single_value_kj_per_litre,
            eq.single_value_citation,
            eq.single_value_url
        );
    }
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "criterion",
            "metabolic power [W]",
            "within the measured range",
            "seed [W]"
        ])
    );
    for r in runs {
        let p = r.summary.metabolic_power_w;
        let criterion = seed
            .study_one
            .criteria
            .iter()
            .find(|c| c.criterion == r.label);
        let seed_cell = match (
            criterion.and_then(|c| c.metabolic_power_w.as_ref()),
            r.label.as_str(),
            converted,
        ) {
            (Some(q), _, _) => format!("{:.1} ({})", q.value, q.page()),
            (None, "TRACKING", Some((w, _))) => {
                format!("≈ {w:.0} (its oxygen uptake, converted above)")
            }
            _ => "–".into(),
        };
        let within = if p < low {
            format!("below ({:+.0} W)", p - low)
        } else if p > high {
            format!("above ({:+.0} W)", p - high)
        } else {
            "yes".into()
        };
        let _ = writeln!(
            md,
            "{}",
            row(&[r.label.clone(), format!("{p:.1}"), within, seed_cell])
        );
    }
    let _ = writeln!(md);
}

/// Append a Markdown section on convergence of every run.
pub fn convergence_section(md: &mut String, runs: &[StudyRun]) {
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "run",
            "status",
            "iterations",
            "solve time [s]",
            "objective",
            "cadence [rpm]",
            "power [W]"
        ])
    );
    for r in runs {
        let s = &r.summary;
        let _ = writeln!(
            md,
            "{}",
            row(&[
                r.label.clone(),
                if s.converged {
                    s.status.clone()
                } else {
                    format!("**NOT CONVERGED: {}**", s.status)
                },
                s.iterations.to_string(),
                opt(s.solve_seconds, 2),
                format!("{:.5e}", s.objective),
                format!("{:.3}", s.cadence_rpm),
                format!("{:.2}", s.power_w),
            ])
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(dir: &Path) -> SolveJob {
        SolveJob::preset(
            "ACT10".into(),
            PathBuf::from("models/standard.toml"),
            "ACT",
            Some(10.0),
            10,
            dir.to_path_buf(),
        )
    }

    /// A worker that cannot start, or that fails, is reported by name (nothing else guards
    /// these); a run with no result files names the file.
    #[test]
    fn worker_failures_are_named() {
        let dir = crate::test_scratch::Scratch::absent("study-workers");
        let missing = Path::new("/nonexistent/pedalopt");
        let workers = |program: &Path| Workers {
            program: Some(program.to_path_buf()),
            jobs: 1,
        };
        let e = run_jobs(&[job(&dir)], &workers(missing)).err().unwrap();
        assert!(matches!(e, StudyError::WorkerStart { .. }), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("cannot start the study worker /nonexistent/pedalopt: "),
            "{e}"
        );
        let e = run_jobs(&[job(&dir)], &workers(Path::new("false")))
            .err()
            .unwrap();
        assert!(matches!(e, StudyError::WorkerFailed { .. }), "{e:?}");
        assert!(
            e.to_string()
                .starts_with("the solve of ACT10 failed (exit status: 1):"),
            "{e}"
        );
        let e = load_run(&dir, "ACT10").err().unwrap();
        assert!(matches!(e, StudyError::Io(_)), "{e:?}");
        assert!(e.to_string().contains("summary.json"), "{e}");
    }
}
