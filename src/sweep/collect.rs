//! `pedalopt sweep collect DIR`: every job's status and outcomes in one tidy table
//! (`results.csv`, one row per job, in the plan's job order), a Markdown summary
//! (`summary.md`) and one figure per axis (`figures/<axis>.svg`: each outcome against the
//! axis, one line per criterion — and per value of the other axes — through the best
//! converged start at each point, with the range over the converged starts shaded).
//!
//! It reads only the sweep directory and may run while jobs are still being solved (locally
//! or on Slurm); the table then says which are pending, running or failed. The same finished
//! jobs give the same table whatever ran them, apart from the `seconds` column (measured
//! solve time).
//!
//! Columns: `job` (index), `id`, `point`, one column per axis (the model field's value),
//! `criterion`, `start`, `status` (`converged`, `unconverged`, `failed`, `running`,
//! `interrupted`, `invalid`, `pending`), `ipopt_status`, `objective`, `metabolic_power_w`
//! (whole body), `gross_efficiency`, `force_effectiveness_r`, `force_effectiveness_l`
//! (index of effectiveness, seed eq. 7.5), `ce_work_r_j`, `ce_work_l_j` (net CE work per leg
//! and revolution), `rmsd_<channel>` (SD units, per reference channel), `rmsd_average`,
//! `iterations`, `seconds`. Empty cells where a job has no value.

use super::SweepError;
use super::run::{FAILURE_FILE, JobFailure, JobStatus, SweepDir, status};
use crate::commands::solve::SolveSummary;
use crate::io::plot::{Band, Figure, Panel, Series, Style};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// One job as collected.
#[derive(Debug, Clone)]
pub struct Row {
    pub job: usize,
    pub id: String,
    pub point: usize,
    pub criterion: usize,
    pub start: usize,
    /// `converged`, `unconverged`, … (module docs).
    pub status: String,
    pub summary: Option<SolveSummary>,
    /// The error of a failed job, or why a directory is invalid.
    pub detail: Option<String>,
}

/// Counts of the rows' statuses, in a fixed order.
pub fn counts(rows: &[Row]) -> Vec<(&'static str, usize)> {
    [
        "converged",
        "unconverged",
        "failed",
        "running",
        "interrupted",
        "invalid",
        "pending",
    ]
    .iter()
    .map(|s| (*s, rows.iter().filter(|r| r.status == *s).count()))
    .collect()
}

/// Every job's row.
pub fn rows(sweep: &SweepDir) -> Vec<Row> {
    sweep
        .record
        .jobs
        .iter()
        .map(|job| {
            let st = status(sweep, job);
            let dir = sweep.job_dir(job);
            let (status, summary, detail) = match &st {
                JobStatus::Done { record } if record.outcome == "failed" => {
                    let f: Option<JobFailure> =
                        crate::io::json::read_json(dir.join(FAILURE_FILE)).ok();
                    ("failed".to_string(), None, f.map(|f| f.error))
                }
                JobStatus::Done { .. } => {
                    match crate::io::json::read_json::<SolveSummary>(dir.join("summary.json")) {
                        Ok(s) => (
                            if s.converged {
                                "converged"
                            } else {
                                "unconverged"
                            }
                            .to_string(),
                            Some(s),
                            None,
                        ),
                        Err(e) => ("invalid".to_string(), None, Some(e.to_string())),
                    }
                }
                JobStatus::Invalid(why) => ("invalid".to_string(), None, Some(why.clone())),
                other => (other.name().to_string(), None, None),
            };
            Row {
                job: job.index,
                id: job.id.clone(),
                point: job.point,
                criterion: job.criterion,
                start: job.start,
                status,
                summary,
                detail,
            }
        })
        .collect()
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The RMSD channels any finished job reports, sorted.
fn channels(rows: &[Row]) -> Vec<String> {
    let set: BTreeSet<String> = rows
        .iter()
        .filter_map(|r| r.summary.as_ref())
        .flat_map(|s| s.rmsd_sd_units.keys().cloned())
        .collect();
    set.into_iter().collect()
}

/// `results.csv`'s text.
pub fn table(sweep: &SweepDir, rows: &[Row]) -> String {
    let plan = &sweep.record.plan;
    let channels = channels(rows);
    let mut header: Vec<String> = vec!["job".into(), "id".into(), "point".into()];
    header.extend(plan.axes.iter().map(|a| a.field.clone()));
    header.extend(
        [
            "criterion",
            "start",
            "status",
            "ipopt_status",
            "objective",
            "metabolic_power_w",
            "gross_efficiency",
            "force_effectiveness_r",
            "force_effectiveness_l",
            "ce_work_r_j",
            "ce_work_l_j",
        ]
        .map(String::from),
    );
    header.extend(channels.iter().map(|c| format!("rmsd_{c}")));
    header.extend(["rmsd_average", "iterations", "seconds"].map(String::from));
    let mut out = format!(
        "{}\n",
        header
            .iter()
            .map(|h| csv_cell(h))
            .collect::<Vec<_>>()
            .join(",")
    );
    for r in rows {
        let mut cells = vec![r.job.to_string(), r.id.clone(), r.point.to_string()];
        cells.extend(sweep.record.points[r.point].values.iter().map(|v| num(*v)));
        cells.push(plan.criteria[r.criterion].label.clone());
        cells.push(r.start.to_string());
        cells.push(r.status.clone());
        match &r.summary {
            Some(s) => {
                let rev = &s.revolution;
                cells.push(s.status.clone());
                for x in [
                    s.objective,
                    s.metabolic_power_w,
                    rev.gross_efficiency,
                    rev.force_effectiveness[0],
                    rev.force_effectiveness[1],
                    rev.ce_work_per_leg_j[0],
                    rev.ce_work_per_leg_j[1],
                ] {
                    cells.push(num(x));
                }
                for c in &channels {
                    cells.push(s.rmsd_sd_units.get(c).map(|x| num(*x)).unwrap_or_default());
                }
                cells.push(num(s.rmsd_average));
                cells.push(s.iterations.to_string());
                cells.push(s.solve_seconds.map(num).unwrap_or_default());
            }
            None => cells.extend(std::iter::repeat_n(String::new(), 11 + channels.len())),
        }
        out += &cells
            .iter()
            .map(|c| csv_cell(c))
            .collect::<Vec<_>>()
            .join(",");
        out.push('\n');
    }
    out
}

/// The converged start with the lowest objective of each (point, criterion), and the range of
/// the converged starts' values of `f` there.
struct Best<'a> {
    best: &'a SolveSummary,
    range: (f64, f64),
    converged: usize,
}

fn best_of<'a>(
    rows: &'a [Row],
    point: usize,
    criterion: usize,
    f: &dyn Fn(&SolveSummary) -> f64,
) -> Option<Best<'a>> {
    let conv: Vec<&SolveSummary> = rows
        .iter()
        .filter(|r| r.point == point && r.criterion == criterion && r.status == "converged")
        .filter_map(|r| r.summary.as_ref())
        .collect();
    let best = *conv
        .iter()
        .min_by(|a, b| a.objective.total_cmp(&b.objective))?;
    let vals: Vec<f64> = conv.iter().map(|s| f(s)).collect();
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(Best {
        best,
        range: (lo, hi),
        converged: conv.len(),
    })
}

/// The outcomes drawn in the figures: title, axis label, value.
type Outcome = (&'static str, &'static str, fn(&SolveSummary) -> f64);

fn outcomes() -> Vec<Outcome> {
    vec![
        ("whole-body metabolic power", "power [W]", |s| {
            s.metabolic_power_w
        }),
        ("gross efficiency", "efficiency [%]", |s| {
            100.0 * s.revolution.gross_efficiency
        }),
        (
            "force effectiveness, mean of both legs",
            "effectiveness [%]",
            |s| 50.0 * (s.revolution.force_effectiveness[0] + s.revolution.force_effectiveness[1]),
        ),
        ("net CE work per leg, mean of both legs", "work [J]", |s| {
            0.5 * (s.revolution.ce_work_per_leg_j[0] + s.revolution.ce_work_per_leg_j[1])
        }),
        ("tracking RMSD, average of the channels", "RMSD [SD]", |s| {
            s.rmsd_average
        }),
    ]
}

/// One figure per axis (module docs): `(file name, figure)`.
pub fn figures(sweep: &SweepDir, rows: &[Row]) -> Vec<(String, Figure)> {
    let plan = &sweep.record.plan;
    let points = &sweep.record.points;
    let mut out = Vec::new();
    for (a, axis) in plan.axes.iter().enumerate() {
        // Lines: criterion × the values of the other axes.
        let mut lines: BTreeMap<(usize, Vec<u64>), Vec<usize>> = BTreeMap::new();
        for p in points {
            let others: Vec<u64> = p
                .values
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != a)
                .map(|(_, v)| v.to_bits())
                .collect();
            for c in 0..plan.criteria.len() {
                lines.entry((c, others.clone())).or_default().push(p.index);
            }
        }
        let model_stem = plan
            .model
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut figure = Figure::new(format!(
            "Sweep {}: outcomes against {}",
            plan.name,
            axis_label(&axis.field)
        ))
        .with_caption(format!(
            "{model_stem} model, Hermite–Simpson collocation on {} intervals, best of {} start{} per point (model field {})",
            plan.nodes,
            plan.starts,
            if plan.starts == 1 { "" } else { "s" },
            axis.field
        ))
        .with_columns(2);
        for (title, unit, f) in outcomes() {
            let mut panel =
                Panel::new(title, unit).with_x_axis(axis_label(&axis.field), None, None);
            for (line, ((c, _), pts)) in lines.iter().enumerate() {
                let mut x = Vec::new();
                let mut y = Vec::new();
                let mut lo = Vec::new();
                let mut hi = Vec::new();
                for &p in pts {
                    if let Some(b) = best_of(rows, p, *c, &f) {
                        x.push(points[p].values[a]);
                        y.push(f(b.best));
                        lo.push(b.range.0);
                        hi.push(b.range.1);
                    }
                }
                if x.is_empty() {
                    continue;
                }
                let others: Vec<String> = plan
                    .axes
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| *k != a)
                    .map(|(k, ax)| format!("{} = {}", ax.field, points[pts[0]].values[k]))
                    .collect();
                let name = if others.is_empty() {
                    plan.criteria[*c].label.clone()
                } else {
                    format!("{} ({})", plan.criteria[*c].label, others.join(", "))
                };
                let style = [
                    Style::Solid,
                    Style::Dashed,
                    Style::Dotted,
                    Style::LongDashed,
                ][line % 4];
                if plan.starts > 1 {
                    panel = panel.with_band(Band::new("", x.clone(), lo, hi).with_colour(line));
                }
                panel = panel
                    .with_series(
                        Series::new(name, x.clone(), y.clone())
                            .with_style(style)
                            .with_colour(line),
                    )
                    .with_series(
                        Series::new("", x, y)
                            .with_style(Style::Points)
                            .with_colour(line),
                    );
            }
            figure = figure.with_panel(panel);
        }
        out.push((format!("{}.svg", file_stem(&axis.field)), figure));
    }
    out
}

/// An axis's label in a reader's words: the fields the shipped plans sweep spelled out with
/// their unit, any other field as its path.
pub fn axis_label(field: &str) -> String {
    let known = match field {
        "task.cadence_rpm" => Some("cadence [rpm]"),
        "task.power_w" => Some("power [W]"),
        "geometry.hip_to_crank_distance" => Some("hip-to-crank distance (seat height) [m]"),
        "geometry.crank_length" => Some("crank length [m]"),
        "geometry.seat_tube_angle_deg" => Some("seat-tube angle [deg]"),
        _ => None,
    };
    if let Some(k) = known {
        return k.to_string();
    }
    let parts: Vec<&str> = field.split('.').collect();
    match parts.as_slice() {
        ["muscle", name, "max_isometric_force"] => format!("{name} maximum isometric force [N]"),
        ["muscle", name, "optimal_fibre_length"] => format!("{name} optimal fibre length [m]"),
        ["muscle", name, "tendon_slack_length"] => format!("{name} tendon slack length [m]"),
        _ => field.to_string(),
    }
}

fn file_stem(field: &str) -> String {
    field
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// `summary.md`'s text.
pub fn summary(sweep: &SweepDir, rows: &[Row], figures: &[String]) -> String {
    let plan = &sweep.record.plan;
    let mut md = format!("# Sweep {}\n\n", plan.name);
    if !plan.description.is_empty() {
        md += &format!("{}\n\n", plan.description);
    }
    md += &format!(
        "Plan `{}` ({}), base model `{}` ({}), {} intervals (Hermite–Simpson), {} start{} per point and criterion, planned by {}.\n\n",
        plan.path.display(),
        plan.hash,
        plan.model.display(),
        sweep.record.base_model_hash,
        plan.nodes,
        plan.starts,
        if plan.starts == 1 { "" } else { "s" },
        sweep.record.tool
    );
    let c = counts(rows);
    md += &format!(
        "**{} jobs**: {}.\n\n",
        rows.len(),
        c.iter()
            .filter(|(_, n)| *n > 0)
            .map(|(s, n)| format!("{n} {s}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    md += "Best converged start per point (lowest objective); the spread is the range of the converged starts' objectives relative to the best.\n\n";
    let mut head: Vec<String> = plan.axes.iter().map(|a| format!("`{}`", a.field)).collect();
    head.extend(
        [
            "criterion",
            "converged starts",
            "objective",
            "spread",
            "metabolic power [W]",
            "force effectiveness R / L [%]",
            "RMSD average [SD]",
        ]
        .map(String::from),
    );
    md += &format!("| {} |\n", head.join(" | "));
    md += &format!("|{}\n", "---|".repeat(head.len()));
    for p in &sweep.record.points {
        for (ci, crit) in plan.criteria.iter().enumerate() {
            let mut cells: Vec<String> = p.values.iter().map(|v| format!("{v}")).collect();
            cells.push(crit.label.clone());
            match best_of(rows, p.index, ci, &|s| s.objective) {
                Some(b) => {
                    let s = b.best;
                    cells.push(format!("{} of {}", b.converged, plan.starts));
                    cells.push(format!("{:.6e}", s.objective));
                    cells.push(if b.converged > 1 {
                        format!("{:.2} %", 100.0 * (b.range.1 - b.range.0) / b.range.0.abs())
                    } else {
                        "–".into()
                    });
                    cells.push(format!("{:.1}", s.metabolic_power_w));
                    cells.push(format!(
                        "{:.1} / {:.1}",
                        100.0 * s.revolution.force_effectiveness[0],
                        100.0 * s.revolution.force_effectiveness[1]
                    ));
                    cells.push(format!("{:.3}", s.rmsd_average));
                }
                None => {
                    cells.push(format!("0 of {}", plan.starts));
                    cells.extend(std::iter::repeat_n("–".to_string(), 5));
                }
            }
            md += &format!("| {} |\n", cells.join(" | "));
        }
    }
    let problems: Vec<&Row> = rows
        .iter()
        .filter(|r| r.status != "converged" && r.status != "pending" && r.status != "running")
        .collect();
    if !problems.is_empty() {
        md += "\n## Jobs that did not converge\n\n| job | status | detail |\n|---|---|---|\n";
        for r in problems {
            let detail = r
                .detail
                .clone()
                .or_else(|| r.summary.as_ref().map(|s| s.status.clone()))
                .unwrap_or_default()
                .replace('\n', " ")
                .replace('|', "\\|");
            md += &format!("| {} | {} | {} |\n", r.id, r.status, detail);
        }
    }
    if !figures.is_empty() {
        md += "\n## Figures\n\nEach outcome against the axis, one line per criterion (and per value of the other axes) through the best converged start; the shading is the range over the converged starts.\n\n";
        for f in figures {
            md += &format!("![{f}](figures/{f})\n\n");
        }
    }
    md += "\nThe full table is `results.csv` (one row per job).\n";
    md
}

/// What [`collect`] wrote.
#[derive(Debug, Clone)]
pub struct Collected {
    pub rows: Vec<Row>,
    pub files: Vec<PathBuf>,
}

/// Write `results.csv`, `summary.md` and the figures into the sweep directory.
pub fn collect(sweep: &SweepDir) -> Result<Collected, SweepError> {
    let rows = rows(sweep);
    let mut files = Vec::new();
    let csv = sweep.dir.join("results.csv");
    crate::io::result_dir::write_file_atomic(&csv, table(sweep, &rows).as_bytes())?;
    files.push(csv);
    let figs = figures(sweep, &rows);
    let mut names = Vec::new();
    if !figs.is_empty() {
        let dir = sweep.dir.join("figures");
        std::fs::create_dir_all(&dir).map_err(super::io_error(&dir))?;
        for (name, figure) in &figs {
            let svg = crate::io::plot::render_svg(figure)
                .map_err(|e| SweepError::Report(format!("figure {name}: {e}")))?;
            let path = dir.join(name);
            crate::io::result_dir::write_file_atomic(&path, svg.as_bytes())?;
            files.push(path);
            names.push(name.clone());
        }
    }
    let md = sweep.dir.join("summary.md");
    crate::io::result_dir::write_file_atomic(&md, summary(sweep, &rows, &names).as_bytes())?;
    files.push(md);
    Ok(Collected { rows, files })
}
