//! Shared pieces of the study reports: running a set of collocation solves, Markdown tables,
//! timing and activation charts.

use crate::commands::solve::{SolveSummary, default_ipopt, write_outputs};
use crate::criteria::CriterionConfig;
use crate::io::plot::{Figure, Panel, Series, Style, write_svg};
use crate::reference::ReferenceSet;
use crate::solve::{GuessSource, SolveSettings};
use crate::system::System;
use std::fmt::Write;
use std::path::Path;

/// One finished solve of a study.
pub struct StudyRun {
    pub label: String,
    pub summary: SolveSummary,
    /// Right-leg excitation/activation per muscle at the points (for charts).
    pub crank_deg: Vec<f64>,
    pub activation: Vec<Vec<f64>>,
    pub out_dir: std::path::PathBuf,
}

/// Solve one criterion on one model and write its outputs into `dir`.
pub fn run_solve(
    sys: &System,
    model_path: &Path,
    criterion: CriterionConfig,
    intervals: usize,
    reference: &ReferenceSet,
    dir: &Path,
    label: &str,
) -> Result<StudyRun, String> {
    let settings = SolveSettings {
        criterion,
        intervals,
        scheme: crate::transcription::Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: default_ipopt(crate::commands::solve::DEFAULT_TOL, 3000),
        mesh_sequence: crate::solve::default_mesh_sequence(intervals),
    };
    let outcome = crate::solve::solve(sys, &settings, reference, None)?;
    let summary = write_outputs(
        dir,
        sys,
        model_path,
        &settings,
        &outcome,
        reference,
        "collocation",
    )?;
    let n = sys.n_muscles();
    let crank_deg = outcome
        .samples
        .iter()
        .map(|s| s.q[0].to_degrees())
        .collect();
    let activation = (0..n)
        .map(|m| outcome.samples.iter().map(|s| s.activation[m]).collect())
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
