//! Shared pieces of the study reports: running a set of collocation solves, Markdown tables,
//! timing and activation charts.

use crate::commands::solve::{SolveSummary, default_ipopt, write_outputs};
use crate::criteria::CriterionConfig;
use crate::io::plot::{Figure, Panel, Series, Style, write_svg};
use crate::solve::{GuessSource, SolveSettings};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One finished solve of a study.
pub struct StudyRun {
    pub label: String,
    pub summary: SolveSummary,
    /// Right-leg excitation/activation per muscle at the points (for charts).
    pub crank_deg: Vec<f64>,
    pub activation: Vec<Vec<f64>>,
    pub out_dir: std::path::PathBuf,
}

/// One collocation solve of a study: a preset criterion on a model, written into `dir`.
#[derive(Debug, Clone)]
pub struct SolveJob {
    pub label: String,
    pub model: PathBuf,
    /// Preset name and exponent (`CriterionConfig::preset`).
    pub criterion: String,
    pub exponent: Option<f64>,
    pub intervals: usize,
    pub dir: PathBuf,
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
    /// Solves in this process, one after the other.
    pub fn serial() -> Workers {
        Workers {
            program: None,
            jobs: 1,
        }
    }
}

/// Solve `job` in this process and write its outputs (what `pedalopt study-worker` runs).
pub fn solve_job(job: &SolveJob) -> Result<(), String> {
    let sys = crate::commands::load_system(&job.model)?;
    let reference = crate::reference_moments::reference_with_moments(&sys)?;
    let settings = SolveSettings {
        criterion: CriterionConfig::preset(&job.criterion, job.exponent)?,
        intervals: job.intervals,
        scheme: crate::transcription::Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: default_ipopt(crate::commands::solve::DEFAULT_TOL, 3000),
        mesh_sequence: crate::solve::default_mesh_sequence(job.intervals),
    };
    let outcome = crate::solve::solve(&sys, &settings, &reference, None)?;
    write_outputs(
        &job.dir,
        &sys,
        &job.model,
        &settings,
        &outcome,
        &reference,
        "collocation",
    )?;
    Ok(())
}

/// Run every job — in worker processes when `workers.program` is set, at most `workers.jobs`
/// at once — and read the results back in the jobs' order. Each solve is deterministic and
/// independent of the process it runs in (`crate::solver::process`), and the report reads
/// every run from its files either way, so a parallel study writes the same solutions and
/// reports as a serial one (`tests/study_parallel.rs`).
pub fn run_jobs(jobs: &[SolveJob], workers: &Workers) -> Result<Vec<StudyRun>, String> {
    match &workers.program {
        None => {
            for job in jobs {
                eprintln!("  solving {}", job.label);
                solve_job(job)?;
            }
        }
        Some(program) => run_in_processes(program, jobs, workers.jobs.max(1))?,
    }
    jobs.iter().map(|j| load_run(&j.dir, &j.label)).collect()
}

fn run_in_processes(program: &Path, jobs: &[SolveJob], at_once: usize) -> Result<(), String> {
    use std::process::{Child, Command, Stdio};
    let spawn = |job: &SolveJob| -> Result<Child, String> {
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
        cmd.stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("cannot start the study worker {}: {e}", program.display()))
    };
    let mut next = 0;
    let mut running: Vec<(usize, Child)> = Vec::new();
    let mut failure: Option<String> = None;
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
            .map_err(|e| format!("study worker for {}: {e}", jobs[k].label))?;
        if !out.status.success() && failure.is_none() {
            failure = Some(format!(
                "the solve of {} failed ({}):\n{}",
                jobs[k].label,
                out.status,
                String::from_utf8_lossy(&out.stderr).trim_end()
            ));
        }
    }
    match failure {
        Some(f) => Err(f),
        None => Ok(()),
    }
}

/// A finished solve read back from its result directory: `summary.json` and, for the
/// charts, the crank angle and right-leg activations at the points of `solution.json`.
pub fn load_run(dir: &Path, label: &str) -> Result<StudyRun, String> {
    let summary: SolveSummary =
        crate::io::json::read_json(dir.join("summary.json")).map_err(|e| e.to_string())?;
    let solution: crate::commands::solve::SolutionFile =
        crate::io::json::read_json(dir.join("solution.json")).map_err(|e| e.to_string())?;
    let column = |name: &str| {
        solution
            .variables
            .iter()
            .position(|v| v == name)
            .ok_or_else(|| {
                format!(
                    "{}: no variable {name}",
                    dir.join("solution.json").display()
                )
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

/// Excitation on/off chart: one panel per muscle, a horizontal bar per run where activation
/// is at or above the analysis threshold (`analysis::ACTIVE_THRESHOLD`).
pub fn timing_chart(
    path: &Path,
    title: &str,
    muscle_names: &[String],
    runs: &[StudyRun],
) -> Result<(), String> {
    let mut fig = Figure::new(title.to_string()).with_columns(3);
    for (m, name) in muscle_names.iter().enumerate() {
        let mut p = Panel::new(
            format!(
                "{name} active (activation ≥ {})",
                crate::analysis::ACTIVE_THRESHOLD
            ),
            "run",
        );
        p.y_range = Some((-0.5, runs.len() as f64 - 0.5));
        for (k, r) in runs.iter().enumerate() {
            let y = (runs.len() - 1 - k) as f64;
            // Points where active, as a step series broken by NaN when inactive.
            let (mut xs, mut ys) = (Vec::new(), Vec::new());
            for (i, &d) in r.crank_deg.iter().enumerate() {
                let w = d.rem_euclid(360.0);
                let on = r.activation[m][i] >= crate::analysis::ACTIVE_THRESHOLD;
                if on {
                    if let Some(&last) = xs.last()
                        && w < last
                    {
                        xs.push(f64::NAN);
                        ys.push(f64::NAN);
                    }
                    xs.push(if i + 1 == r.crank_deg.len() && w < 1e-9 {
                        360.0
                    } else {
                        w
                    });
                    ys.push(y);
                } else {
                    xs.push(f64::NAN);
                    ys.push(f64::NAN);
                }
            }
            p = p.with_series(Series::new(r.label.clone(), xs, ys).with_colour(k % 8));
        }
        fig = fig.with_panel(p);
    }
    write_svg(path, &fig).map_err(|e| e.to_string())
}

/// Activation of each muscle over the cycle for every run (one panel per muscle).
pub fn activation_chart(
    path: &Path,
    title: &str,
    muscle_names: &[String],
    runs: &[StudyRun],
) -> Result<(), String> {
    let mut fig = Figure::new(title.to_string()).with_columns(3);
    for (m, name) in muscle_names.iter().enumerate() {
        let mut p = Panel::new(format!("{name} activation"), "activation [-]");
        p.y_range = Some((0.0, 1.0));
        for (k, r) in runs.iter().enumerate() {
            let xs: Vec<f64> = r.crank_deg.iter().map(|d| d.rem_euclid(360.0)).collect();
            let mut x2 = Vec::new();
            let mut y2 = Vec::new();
            for (i, &x) in xs.iter().enumerate() {
                if i > 0 && x < xs[i - 1] {
                    x2.push(f64::NAN);
                    y2.push(f64::NAN);
                }
                x2.push(if i + 1 == xs.len() && x < 1e-9 {
                    360.0
                } else {
                    x
                });
                y2.push(r.activation[m][i]);
            }
            let style = if k % 2 == 0 {
                Style::Solid
            } else {
                Style::Dashed
            };
            p = p.with_series(
                Series::new(r.label.clone(), x2, y2)
                    .with_colour(k % 8)
                    .with_style(style),
            );
        }
        fig = fig.with_panel(p);
    }
    write_svg(path, &fig).map_err(|e| e.to_string())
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
