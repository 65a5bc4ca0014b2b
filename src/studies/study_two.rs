//! Study Two (seed Ch. 7): the standard model and the three 10-muscle designs under ACT
//! (p = 10): metabolic cost, per-muscle energetics, CE work, energy transfer of the biarticular
//! muscles, matching-torque shares, force effectiveness, kinematics and kinetics, with the
//! seed's values side by side; and, before the designs' costs are compared, the realism gate
//! (`super::gate`: each model's TRACKING optimum, in `gate/<model>/`).

use super::report::{
    PanelMembers, SolveJob, StudyError, StudyRun, Workers, activation_chart_grouped,
    convergence_section, header, row, run_jobs, timing_chart_grouped,
};
use super::seed::StudyTwoSeed;
use super::seed::{Kind, MuscleSeed, Quantity};
use crate::io::plot::{Figure, Panel, Series, Style, write_svg};
use std::fmt::Write;
use std::path::{Path, PathBuf};

pub struct StudyTwoOptions {
    pub models: Vec<(String, PathBuf)>,
    pub out: PathBuf,
    pub nodes: usize,
    /// Replace an existing study directory `out`.
    pub force: bool,
    /// How the solves run (serial in this process, or worker processes).
    pub workers: Workers,
    /// ACT10 starts per model (`super::starts`; the others: the model's TRACKING optimum,
    /// then perturbed default guesses seeded by `seed`); the best is reported, the spread
    /// decides whether a difference is detectable.
    pub starts: usize,
    pub seed: u64,
    /// Criteria solved beside ACT10 on every model, from the same starts, for their metabolic
    /// comparison (preset, exponent, label; the seed's issue asks for STRESS10 and ENERGY).
    pub other_criteria: Vec<(String, Option<f64>, String)>,
    /// A finished Study Two (another base model's) whose ACT10 verdicts this report sets beside
    /// its own, design by design.
    pub compare_with: Option<PathBuf>,
    /// The annealing arm (the seed's method on every model with two seeds, the budget doubled
    /// until they agree); `None` skips it.
    pub anneal: Option<AnnealArm>,
}

/// The annealing arm of Study Two: block-excitation shooting + simulated annealing of ACT10
/// (`pedalopt anneal`, the seed's multi-start protocol) on every model with two seeds, from
/// `evaluations` per run, doubled while the two seeds do not agree ([`AnnealAttempt::agrees`]:
/// both meet the task, metabolic powers and objectives within [`ANNEAL_AGREEMENT`]) and the
/// budget stays within `max_evaluations`.
#[derive(Debug, Clone, PartialEq)]
pub struct AnnealArm {
    pub evaluations: u64,
    pub max_evaluations: u64,
    pub seeds: [u64; 2],
}

/// Two annealing seeds agree when their metabolic powers and their objectives each differ by
/// at most this fraction (the 1 %).
pub const ANNEAL_AGREEMENT: f64 = 0.01;

/// One annealing run of the arm, read from its files.
#[derive(Debug, Clone)]
struct AnnealRun {
    seed: u64,
    objective: f64,
    metabolic_w: f64,
    task_met: bool,
}

/// One budget of one model: both seeds' runs.
#[derive(Debug, Clone)]
struct AnnealAttempt {
    evaluations: u64,
    runs: [AnnealRun; 2],
}

impl AnnealAttempt {
    /// |P_a − P_b| / min(P_a, P_b).
    fn disagreement(&self) -> f64 {
        let (a, b) = (self.runs[0].metabolic_w, self.runs[1].metabolic_w);
        (a - b).abs() / a.min(b)
    }

    /// |J_a − J_b| / min(J_a, J_b) of the objectives.
    fn objective_disagreement(&self) -> f64 {
        let (a, b) = (self.runs[0].objective, self.runs[1].objective);
        (a - b).abs() / a.min(b)
    }

    /// Both seeds pedal the task (a run that misses it is no pedaling solution), and both their
    /// metabolic powers and their objectives agree within [`ANNEAL_AGREEMENT`]: metabolic power
    /// alone can agree by chance (measured: at 60 evaluations per run HAMS-10's two seeds were
    /// 0.09 % apart in metabolic power with objectives 0.356 and 1.224).
    fn agrees(&self) -> bool {
        self.runs.iter().all(|r| r.task_met)
            && self.disagreement() <= ANNEAL_AGREEMENT
            && self.objective_disagreement() <= ANNEAL_AGREEMENT
    }

    fn mean_w(&self) -> f64 {
        0.5 * (self.runs[0].metabolic_w + self.runs[1].metabolic_w)
    }

    fn spread_w(&self) -> f64 {
        (self.runs[0].metabolic_w - self.runs[1].metabolic_w).abs()
    }
}

/// Run the annealing arm for every model into `work/anneal/<model>/e<budget>-s<seed>/`.
fn annealing_arm(
    o: &StudyTwoOptions,
    arm: &AnnealArm,
    work: &Path,
) -> Result<Vec<Vec<AnnealAttempt>>, StudyError> {
    let mut out = Vec::new();
    for (label, path) in &o.models {
        let mut attempts = Vec::new();
        let mut budget = arm.evaluations.max(1);
        loop {
            let mut runs = Vec::new();
            for &seed in &arm.seeds {
                let dir = work
                    .join("anneal")
                    .join(label)
                    .join(format!("e{budget}-s{seed}"));
                eprintln!(
                    "study two: annealing {label}, seed {seed}, {budget} evaluations per run"
                );
                let args = crate::commands::anneal::AnnealArgs {
                    model: path.clone(),
                    criterion: "ACT".into(),
                    exponent: Some(10.0),
                    seed,
                    budget: Some(budget.to_string()),
                    config: None,
                    start: None,
                    resume: None,
                    out: dir.clone(),
                    reference: None,
                    threads: None,
                    quiet: true,
                    force: false,
                };
                crate::commands::anneal::run(&args).map_err(StudyError::Command)?;
                let s: crate::commands::solve::SolveSummary =
                    crate::io::json::read_json(dir.join("summary.json"))?;
                let a: serde_json::Value = crate::io::json::read_json(dir.join("anneal.json"))?;
                runs.push(AnnealRun {
                    seed,
                    objective: s.objective,
                    metabolic_w: s.metabolic_power_w,
                    task_met: a["task_met"].as_bool() == Some(true),
                });
            }
            let attempt = AnnealAttempt {
                evaluations: budget,
                runs: [runs[0].clone(), runs[1].clone()],
            };
            let done = attempt.agrees() || budget.saturating_mul(2) > arm.max_evaluations;
            attempts.push(attempt);
            if done {
                break;
            }
            budget *= 2;
        }
        out.push(attempts);
    }
    Ok(out)
}

/// The report section of the annealing arm.
fn annealing_section(
    o: &StudyTwoOptions,
    arm: &AnnealArm,
    attempts: &[Vec<AnnealAttempt>],
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Annealing arm: the seed's method with two seeds
"
    );
    let _ = writeln!(
        md,
        "ACT10 by forward shooting of block excitations and simulated annealing (`pedalopt anneal`, the seed's protocol: 4 guesses × 2 runs + 2 refinement runs per seed), seeds {} and {}, from {} evaluations per run, the budget doubled while the two seeds do not agree — both must meet the task (80 rpm ± 1 %, 200 W, the crank back at top dead centre), and their whole-body metabolic powers and their objectives must each differ by at most {:.0} % (metabolic power alone can agree by chance) — up to {} evaluations per run (`--anneal-evaluations`, `--anneal-max-evaluations`). Results in `anneal/<model>/e<evaluations>-s<seed>/`. Two seeds that agree have found the same block pattern, not necessarily the optimum: the collocation optima above are continuous excitations and reach lower criterion values.\n",
        arm.seeds[0],
        arm.seeds[1],
        arm.evaluations,
        100.0 * ANNEAL_AGREEMENT,
        arm.max_evaluations
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "evaluations per run",
            "seed A: (seed) objective / metabolic power [W] / task",
            "seed B: (seed) objective / metabolic power [W] / task",
            "metabolic difference",
            "objective difference",
            "agree (both within 1 %, both meet the task)"
        ])
    );
    let cell = |r: &AnnealRun| {
        format!(
            "({}) {:.4} / {:.1} / {}",
            r.seed,
            r.objective,
            r.metabolic_w,
            if r.task_met { "met" } else { "NOT met" }
        )
    };
    for ((label, _), model) in o.models.iter().zip(attempts) {
        for a in model {
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    label.clone(),
                    a.evaluations.to_string(),
                    cell(&a.runs[0]),
                    cell(&a.runs[1]),
                    format!("{:.2} %", 100.0 * a.disagreement()),
                    format!("{:.2} %", 100.0 * a.objective_disagreement()),
                    if a.agrees() { "yes" } else { "no" }.to_string(),
                ])
            );
        }
    }
    let last = |k: usize| attempts[k].last().expect("at least one attempt");
    let converged: Vec<bool> = (0..attempts.len()).map(|k| last(k).agrees()).collect();
    let _ = writeln!(md);
    for ((label, _), (k, ok)) in o.models.iter().zip(converged.iter().enumerate()) {
        let a = last(k);
        let _ = writeln!(
            md,
            "- {label}: {}",
            if *ok {
                format!(
                    "the seeds agree at {} evaluations per run ({:.2} % apart in metabolic power, {:.2} % in objective; mean {:.1} W)",
                    a.evaluations,
                    100.0 * a.disagreement(),
                    100.0 * a.objective_disagreement(),
                    a.mean_w()
                )
            } else {
                format!(
                    "the annealing arm could not converge: at {} evaluations per run, the largest budget allowed, the seeds differ by {:.2} % in metabolic power and {:.2} % in objective{}",
                    a.evaluations,
                    100.0 * a.disagreement(),
                    100.0 * a.objective_disagreement(),
                    if a.runs.iter().all(|r| r.task_met) {
                        ""
                    } else {
                        " and not both meet the task"
                    }
                )
            }
        );
    }
    let _ = writeln!(
        md,
        "\nDesigns against the standard model by annealing (mean of the two seeds; detectable beyond {DETECTABLE_FACTOR} × the two models' seed spreads, as for the collocation starts):\n"
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "mean metabolic power [W]",
            "Δ vs standard",
            "verdict"
        ])
    );
    let verdicts = anneal_verdicts(attempts);
    for (k, (label, _)) in o.models.iter().enumerate() {
        let a = last(k);
        let base = last(0);
        let delta = a.mean_w() - base.mean_w();
        let verdict = verdicts[k].clone();
        let _ = writeln!(
            md,
            "{}",
            row(&[
                label.clone(),
                format!("{:.1}", a.mean_w()),
                if k == 0 {
                    "–".into()
                } else {
                    format!("{:+.1} %", 100.0 * delta / base.mean_w())
                },
                verdict,
            ])
        );
    }
    let _ = writeln!(md);
    md
}

/// One model's ACT10 result in a Study Two directory: the best start's metabolic power, the
/// spread over its converged starts, how many converged, and the model's name.
#[derive(Clone)]
struct StoredModel {
    metabolic_w: f64,
    spread_w: f64,
    converged: usize,
    model_name: String,
}

/// Read `<dir>/<label>/starts.json` and its best start's `summary.json` of a finished study.
fn stored_model(dir: &Path, label: &str) -> Result<StoredModel, StudyError> {
    let folder = dir.join(label);
    let f: super::starts::StartsFile =
        crate::io::json::read_json(folder.join(super::starts::STARTS_FILE))?;
    let run = super::report::load_run(&f.best_dir(&folder), label)?;
    Ok(StoredModel {
        metabolic_w: run.summary.metabolic_power_w,
        spread_w: f
            .spread(|r| r.metabolic_power_w)
            .map_or(f64::NAN, |s| s.max - s.min),
        converged: f.converged(),
        model_name: run
            .summary
            .provenance
            .as_ref()
            .and_then(|p| {
                Path::new(&p.model_path)
                    .file_stem()
                    .map(|s| s.to_string_lossy().to_string())
            })
            .unwrap_or_else(|| run.summary.model.clone()),
    })
}

/// The first word of a verdict: `cheaper`, `costlier` or `no detectable difference`.
fn verdict_class(v: &str) -> &str {
    if v.starts_with("no detectable") {
        "no detectable difference"
    } else {
        v.split(' ').next().unwrap_or(v)
    }
}

/// This study's verdicts beside those of the finished study in `other_dir`, per criterion
/// and design: ACT10 (`<dir>/<model>/`) and each of this study's other criteria that the other
/// study solved too (`<dir>/<criterion>/<model>/`).
fn agreement_section(
    labels: &[&str],
    criteria: &[&str],
    work: &Path,
    other_dir: &Path,
) -> Result<String, StudyError> {
    let folder = |root: &Path, criterion: &str| {
        if criterion == "ACT10" {
            root.to_path_buf()
        } else {
            root.join(criterion)
        }
    };
    let load = |root: &Path| -> Result<Vec<StoredModel>, StudyError> {
        labels.iter().map(|l| stored_model(root, l)).collect()
    };
    let verdict = |m: &[StoredModel], k: usize| {
        detectable(
            m[k].metabolic_w - m[0].metabolic_w,
            m[0].spread_w,
            m[k].spread_w,
            m[0].converged > 1 && m[k].converged > 1,
        )
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Agreement with the study in `{}`\n",
        other_dir.display()
    );
    let this_act = load(work)?;
    let other_act = load(other_dir)?;
    let _ = writeln!(
        md,
        "Each design against its own base model (this study: `{}`; the other: `{}`), each verdict by this study's rule from that study's own starts; ACT10 and every other criterion both studies solved.\n",
        this_act[0].model_name, other_act[0].model_name
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "criterion",
            "design",
            "this study",
            "the other study",
            "same conclusion"
        ])
    );
    let mut agree = 0;
    let mut compared = 0;
    let mut missing = Vec::new();
    for criterion in criteria {
        let (this, other) = if *criterion == "ACT10" {
            (this_act.clone(), other_act.clone())
        } else {
            match load(&folder(other_dir, criterion)) {
                Ok(o) => (load(&folder(work, criterion))?, o),
                Err(_) => {
                    missing.push(criterion.to_string());
                    continue;
                }
            }
        };
        for k in 1..labels.len() {
            let cell = |m: &[StoredModel]| {
                format!(
                    "{:+.1} %, {}",
                    100.0 * (m[k].metabolic_w - m[0].metabolic_w) / m[0].metabolic_w,
                    verdict(m, k)
                )
            };
            let (a, b) = (verdict(&this, k), verdict(&other, k));
            let same = verdict_class(&a) == verdict_class(&b);
            agree += usize::from(same);
            compared += 1;
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    criterion.to_string(),
                    labels[k].to_string(),
                    cell(&this),
                    cell(&other),
                    if same { "yes".into() } else { "no".into() },
                ])
            );
        }
    }
    let _ = writeln!(
        md,
        "\nThe two studies reach the same conclusion for {agree} of {compared} comparisons ({} design{} × {} criteri{}).{}\n",
        labels.len() - 1,
        if labels.len() == 2 { "" } else { "s" },
        criteria.len() - missing.len(),
        if criteria.len() - missing.len() == 1 {
            "on"
        } else {
            "a"
        },
        if missing.is_empty() {
            String::new()
        } else {
            format!(" Not in the other study: {}.", missing.join(", "))
        }
    );
    Ok(md)
}

/// The criteria Study Two solves beside ACT10 by default: STRESS10 and ENERGY.
pub fn default_other_criteria() -> Vec<(String, Option<f64>, String)> {
    vec![
        ("STRESS".into(), Some(10.0), "STRESS10".into()),
        ("ENERGY".into(), None, "ENERGY".into()),
    ]
}

/// A criterion other than ACT10, solved on every model from the study's starts.
struct OtherCriterion {
    label: String,
    starts: Vec<super::starts::StartsFile>,
    /// Each model's best start, in the models' order.
    runs: Vec<StudyRun>,
    /// Each model's verdict against the first ([`verdicts`] of `runs` and `starts`), computed
    /// once for the conclusion and the criterion's table.
    verdicts: Vec<String>,
}

/// Default starts per model of Study Two.
pub const DEFAULT_STARTS: usize = 5;

/// A design's metabolic power differs detectably from the standard model's when the
/// difference exceeds this multiple of the two models' spreads over their starts (summed).
pub const DETECTABLE_FACTOR: f64 = 2.0;

/// The verdict on a design's metabolic difference `delta` [W] from the standard model, given
/// the two models' spreads (max − min over their converged starts) [W] and whether the
/// spreads come from more than one start each.
pub fn detectable(delta: f64, spread_standard: f64, spread_design: f64, several: bool) -> String {
    let combined = spread_standard + spread_design;
    let word = if delta > 0.0 { "costlier" } else { "cheaper" };
    if !several {
        format!("{word} (one start each: spread not measured)")
    } else if delta.abs() > DETECTABLE_FACTOR * combined {
        format!(
            "{word} ({:.1} W > {DETECTABLE_FACTOR} × spread {combined:.1} W)",
            delta.abs()
        )
    } else {
        format!(
            "no detectable difference ({:.1} W ≤ {DETECTABLE_FACTOR} × spread {combined:.1} W)",
            delta.abs()
        )
    }
}

/// Every model's verdict against the first (standard) model under one criterion, in the
/// models' order (`–` for the first): [`detectable`] on the best starts' metabolic powers and
/// the spreads over the converged starts, or "not compared" when a model has no converged
/// start.
fn verdicts(runs: &[StudyRun], starts: &[super::starts::StartsFile]) -> Vec<String> {
    let spread = |k: usize| {
        starts[k]
            .spread(|r| r.metabolic_power_w)
            .map_or(f64::NAN, |s| s.max - s.min)
    };
    let base = runs[0].summary.metabolic_power_w;
    (0..runs.len())
        .map(|k| {
            if k == 0 {
                "–".to_string()
            } else if !(starts[0].any_converged() && starts[k].any_converged()) {
                "not compared (no converged start)".to_string()
            } else {
                detectable(
                    runs[k].summary.metabolic_power_w - base,
                    spread(0),
                    spread(k),
                    starts[0].converged() > 1 && starts[k].converged() > 1,
                )
            }
        })
        .collect()
}

/// The designs' relative metabolic differences from the first model [%], in the models' order.
fn relative_differences(runs: &[StudyRun]) -> Vec<f64> {
    let base = runs[0].summary.metabolic_power_w;
    runs.iter()
        .map(|r| 100.0 * (r.summary.metabolic_power_w - base) / base)
        .collect()
}

/// The annealing arm's verdicts (index 0 `–`): the designs against the standard model by the
/// mean of the two seeds at the last budget, compared only where both models' seeds agree.
fn anneal_verdicts(attempts: &[Vec<AnnealAttempt>]) -> Vec<String> {
    let last = |k: usize| attempts[k].last().expect("at least one attempt");
    (0..attempts.len())
        .map(|k| {
            let (a, base) = (last(k), last(0));
            if k == 0 {
                "–".to_string()
            } else if !(base.agrees() && a.agrees()) {
                "not compared (annealing did not converge on both models)".to_string()
            } else {
                detectable(
                    a.mean_w() - base.mean_w(),
                    base.spread_w(),
                    a.spread_w(),
                    true,
                )
            }
        })
        .collect()
}

/// What the numbers say, in sentences: per design the ACT10 verdict (`act`, [`verdicts`] of
/// `runs`; with the realism gate's
/// outcome and the seed's change), the same under every other criterion, and the annealing
/// arm's outcome. Every clause restates a verdict of the tables below.
fn conclusion_section(
    model_name: &str,
    runs: &[StudyRun],
    act: &[String],
    gate: &[super::gate::GateResult],
    seed: &StudyTwoSeed,
    others: &[OtherCriterion],
    anneal: Option<(&AnnealArm, &[Vec<AnnealAttempt>])>,
) -> String {
    let mut md = String::from("## Conclusion\n\n");
    let designs = |runs: &[StudyRun], verdicts: &[String], deltas: &[f64], is_act10: bool| {
        (1..runs.len())
            .map(|k| {
                let label = &runs[k].label;
                let failed_gate = is_act10 && gate.iter().any(|g| &g.label == label && !g.passed());
                let mut clause = format!("{label} {:+.1} %, {}", deltas[k], verdicts[k]);
                if failed_gate {
                    clause.push_str(
                        ", but it failed the realism gate (not a like-for-like comparison)",
                    );
                }
                if let (true, (Some(d), _, _)) = (is_act10, seed_values(seed, label)) {
                    clause.push_str(&format!(" — the seed: {d:+.1} %"));
                }
                clause
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let count = |word: &str| {
        act.iter()
            .skip(1)
            .filter(|v| verdict_class(v) == word)
            .count()
    };
    let n = runs.len() - 1;
    let _ = writeln!(
        md,
        "On model `{model_name}` under ACT10 (the seed's criterion; collocation, the best of each model's starts), {} of {n} designs are cheaper, {} costlier and {} not detectably different from the model with the biarticular muscles: {}.\n",
        count("cheaper"),
        count("costlier"),
        count("no detectable difference"),
        designs(runs, act, &relative_differences(runs), true)
    );
    for c in others {
        let _ = writeln!(
            md,
            "Under {}: {}.\n",
            c.label,
            designs(&c.runs, &c.verdicts, &relative_differences(&c.runs), false)
        );
    }
    match anneal {
        None => {
            let _ = writeln!(
                md,
                "The seed's own method (block-excitation annealing) was not run (`--anneal-evaluations`).\n"
            );
        }
        Some((arm, attempts)) => {
            let last = |k: usize| attempts[k].last().expect("at least one attempt");
            let unconverged: Vec<&str> = (0..attempts.len())
                .filter(|&k| !last(k).agrees())
                .map(|k| runs[k].label.as_str())
                .collect();
            if unconverged.is_empty() {
                let v = anneal_verdicts(attempts);
                let clauses: Vec<String> = (1..runs.len())
                    .map(|k| format!("{} {}", runs[k].label, v[k]))
                    .collect();
                let _ = writeln!(
                    md,
                    "The seed's own method (block-excitation annealing, two seeds) converged on every model: {}.\n",
                    clauses.join("; ")
                );
            } else {
                let _ = writeln!(
                    md,
                    "The seed's own method (block-excitation annealing, two seeds) gives no verdict: its two seeds did not agree on {} within {} evaluations per run.\n",
                    unconverged.join(", "),
                    arm.max_evaluations
                );
            }
        }
    }
    md
}

/// The seed's Study Two values of a design (`data/seed/results.toml`): metabolic cost
/// difference from the standard model [%], index of force effectiveness [%], negative CE work
/// per leg [J].
fn seed_values(seed: &StudyTwoSeed, label: &str) -> (Option<f64>, Option<f64>, Option<f64>) {
    match seed.design(label) {
        Some(d) => (
            Some(d.metabolic_change_pct.value),
            Some(d.force_effectiveness_pct.value),
            d.negative_ce_work_per_leg_j.as_ref().map(|q| q.value),
        ),
        None => (None, None, None),
    }
}

fn size_class(pct: f64) -> &'static str {
    let a = pct.abs();
    if a < 5.0 {
        "small"
    } else if a <= 10.0 {
        "moderate"
    } else {
        "large"
    }
}

fn read_series(dir: &Path, column: &str) -> Result<(Vec<f64>, Vec<f64>), StudyError> {
    let t = crate::io::csv::read_csv(dir.join("timeseries.csv"))?;
    let x = t.column("crank_angle_deg")?.to_vec();
    let y = t.column(column)?.to_vec();
    Ok((x, y))
}

pub fn run(o: &StudyTwoOptions) -> Result<i32, StudyError> {
    let start = std::time::Instant::now();
    crate::commands::solve::check_nodes_capped(o.nodes).map_err(StudyError::Command)?;
    // The study directory is complete or absent: written into a temporary sibling, renamed
    // into place at the end; an existing one is replaced only with --force.
    // A study to compare with is read first, so that a wrong directory fails before any solve.
    if let Some(other) = &o.compare_with {
        for (label, _) in &o.models {
            stored_model(other, label).map_err(|e| {
                StudyError::Command(format!(
                    "--compare-with {}: not a finished Study Two with the model {label}: {e}",
                    other.display()
                ))
            })?;
        }
    }
    let result_dir = crate::io::result_dir::ResultDir::prepare(&o.out, o.force, "--out")?;
    let work = result_dir.path().to_path_buf();
    let mut muscle_lists: Vec<Vec<String>> = Vec::new();
    let mut systems = Vec::new();
    let mut jobs = Vec::new();
    for (label, path) in &o.models {
        // Each model is loaded here first, so a bad file fails before any solve starts.
        let sys = crate::system::System::new(crate::model::Model::load(path)?);
        muscle_lists.push(sys.model.muscles.iter().map(|m| m.name.clone()).collect());
        systems.push(sys);
        jobs.push(SolveJob::preset(
            label.clone(),
            path.clone(),
            "ACT",
            Some(10.0),
            o.nodes,
            work.join(label),
        ));
    }
    eprintln!(
        "study two: solving ACT10 on {} models (N = {})",
        jobs.len(),
        o.nodes
    );
    run_jobs(&jobs, &o.workers)?;
    // The realism gate (src/studies/gate.rs): every model's TRACKING optimum, and the mean
    // strength along the first (standard) model's.
    let gate_dir = work.join("gate");
    std::fs::create_dir_all(&gate_dir).map_err(|source| StudyError::Write {
        path: gate_dir.clone(),
        source,
    })?;
    let gate_jobs: Vec<SolveJob> = o
        .models
        .iter()
        .map(|(label, path)| {
            SolveJob::preset(
                format!("{label} TRACKING"),
                path.clone(),
                "TRACKING",
                None,
                o.nodes,
                gate_dir.join(label),
            )
        })
        .collect();
    eprintln!(
        "study two: solving TRACKING on {} models for the realism gate",
        gate_jobs.len()
    );
    let gate_runs: Vec<StudyRun> = run_jobs(&gate_jobs, &o.workers)?;
    // Starts 2…K of ACT10 per model: the model's TRACKING optimum, then perturbed default
    // guesses; the best start is the model's run in the report.
    if o.starts == 0 {
        return Err(StudyError::Starts(0));
    }
    let plans = start_plans(o, &gate_runs, &gate_dir);
    let mut more = Vec::new();
    for ((label, path), plan) in o.models.iter().zip(&plans) {
        for p in &plan[1..] {
            let mut job = SolveJob::preset(
                format!("{label} start {} ({})", p.index, p.description),
                path.clone(),
                "ACT",
                Some(10.0),
                o.nodes,
                super::starts::folder_in(&work.join(label), &p.folder),
            );
            job.guess = p.guess.clone();
            more.push(job);
        }
    }
    if !more.is_empty() {
        eprintln!(
            "study two: {} more ACT10 starts ({} per model)",
            more.len(),
            o.starts - 1
        );
        run_jobs(&more, &o.workers)?;
    }
    let (starts_files, runs) = best_of_starts(&o.models, &plans, &work)?;
    let anneal_attempts = match &o.anneal {
        Some(arm) => Some(annealing_arm(o, arm, &work)?),
        None => None,
    };
    let mut others = Vec::new();
    for (preset, exponent, label) in &o.other_criteria {
        others.push(solve_other_criterion(
            o, preset, *exponent, label, &work, &gate_runs, &gate_dir,
        )?);
    }
    let trajectory_dir = gate_dir.join(&o.models[0].0);
    let (crank, hip) = read_series(&trajectory_dir, "hip_angle_deg_r")?;
    let (_, knee) = read_series(&trajectory_dir, "knee_angle_deg_r")?;
    let (_, ankle) = read_series(&trajectory_dir, "ankle_angle_deg_r")?;
    // The solution's points, without the closing row of the periodic revolution (crank at
    // 360°, the first point again).
    let closing = crank.len() > 1 && crank[crank.len() - 1] - crank[0] >= 360.0 - 1e-6;
    let postures: Vec<[f64; 3]> = (0..hip.len() - usize::from(closing))
        .map(|i| [hip[i], knee[i], ankle[i]])
        .collect();
    let strengths: Vec<crate::strength::JointStrength> = systems
        .iter()
        .map(|sys| super::gate::mean_strength(sys, &postures))
        .collect();
    let gate: Vec<super::gate::GateResult> = (1..o.models.len())
        .map(|i| {
            super::gate::GateResult::new(
                &o.models[i].0,
                (&gate_runs[0].summary).into(),
                (&gate_runs[i].summary).into(),
                &strengths[0],
                &strengths[i],
            )
        })
        .collect();
    // The seed's numbers: data/seed/results.toml (src/studies/seed.rs).
    let seed = &super::seed::results()?.study_two;
    let base = runs[0].summary.metabolic_power_w;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Study Two: biarticular muscles and the energetics of pedaling (ACT, p = 10, 80 rpm, 200 W)\n"
    );
    let _ = writeln!(
        md,
        "Produced by `pedalopt study two --model {} --out {}` ({}), Hermite–Simpson collocation, N = {}. Wall time of the whole study: {:.0} s. The 10-muscle models come from `pedalopt split-model` (their fit reports are beside them).\n",
        crate::paths::display_relative_to_crate(&crate::paths::absolute(&o.models[0].1)).display(),
        o.out.display(),
        crate::commands::tool_version(),
        o.nodes,
        start.elapsed().as_secs_f64()
    );
    let files: Vec<String> = o
        .models
        .iter()
        .zip(&systems)
        .map(|((label, path), sys)| {
            format!(
                "{label} = `{}` (model `{}`)",
                crate::paths::display_relative_to_crate(&crate::paths::absolute(path)).display(),
                sys.model.name
            )
        })
        .collect();
    let _ = writeln!(md, "Models: {}.\n", files.join(", "));
    let act10_verdicts = verdicts(&runs, &starts_files);
    md.push_str(&conclusion_section(
        &systems[0].model.name,
        &runs,
        &act10_verdicts,
        &gate,
        seed,
        &others,
        match (&o.anneal, &anneal_attempts) {
            (Some(arm), Some(a)) => Some((arm, a.as_slice())),
            _ => None,
        },
    ));
    // Metabolic cost.
    let _ = writeln!(md, "## Metabolic cost\n");
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "whole-body metabolic power [W]",
            "muscles [W]",
            "Δ vs standard",
            "size",
            "seed Δ",
            "force effectiveness IE (right / left)",
            "seed IE",
            "gross efficiency",
            "realism gate",
            "verdict"
        ])
    );
    for (k, r) in runs.iter().enumerate() {
        let s = &r.summary;
        let d = 100.0 * (s.metabolic_power_w - base) / base;
        let (sd, sie, _) = seed_values(seed, &r.label);
        let _ = writeln!(
            md,
            "{}",
            row(&[
                r.label.clone(),
                format!("{:.1}", s.metabolic_power_w),
                format!("{:.1}", s.revolution.muscle_metabolic_power_w),
                format!("{d:+.1} %"),
                if r.label == runs[0].label {
                    "–".into()
                } else {
                    size_class(d).to_string()
                },
                sd.map(|x| format!("{x:+.1} %")).unwrap_or("–".into()),
                format!(
                    "{:.1} % / {:.1} %",
                    100.0 * s.revolution.force_effectiveness[0],
                    100.0 * s.revolution.force_effectiveness[1]
                ),
                sie.map(|x| format!("{x:.1} %")).unwrap_or("–".into()),
                format!("{:.1} %", 100.0 * s.revolution.gross_efficiency),
                gate.iter()
                    .find(|g| g.label == r.label)
                    .map_or("(reference)".to_string(), |g| g.verdict()),
                act10_verdicts[k].clone(),
            ])
        );
    }
    let _ = writeln!(
        md,
        "\nSize classes as the seed defines them: small < 5 %, moderate 5–10 %, large > 10 %.\n"
    );
    let ie = &seed.experimental_force_effectiveness_pct;
    let _ = writeln!(
        md,
        "Measured force effectiveness the seed compares with: {:.0} % ({}; {}).\n",
        ie.value,
        ie.location,
        ie.page()
    );
    md.push_str(&starts_section(&starts_files, o.starts, o.seed));
    match (&o.anneal, &anneal_attempts) {
        (Some(arm), Some(a)) => md.push_str(&annealing_section(o, arm, a)),
        _ => {
            let _ = writeln!(
                md,
                "## Annealing arm\n\nNot run (`--anneal-evaluations 0`, the default for Study Two: two seeds on four models at the seed's 2,000 evaluations per run take hours). `--anneal-evaluations N` runs it.\n"
            );
        }
    }
    if !others.is_empty() {
        md.push_str(&other_criteria_section(&others, o.starts));
    }
    if let Some(other_dir) = &o.compare_with {
        let labels: Vec<&str> = o.models.iter().map(|(l, _)| l.as_str()).collect();
        let mut criteria = vec!["ACT10"];
        criteria.extend(others.iter().map(|c| c.label.as_str()));
        md.push_str(&agreement_section(&labels, &criteria, &work, other_dir)?);
    }
    md.push_str(&super::gate::section(
        &runs[0].label,
        &gate_runs[0].summary,
        &strengths[0],
        postures.len(),
        &gate,
    ));
    // Work.
    let _ = writeln!(md, "## CE work and energy accounting (per revolution)\n");
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "net CE work per leg R / L [J]",
            "total positive CE work [J]",
            "total negative CE work [J]",
            "negative CE work per leg [J]",
            "seed negative per leg [J]",
            "MTU work [J]",
            "passive joint work [J]",
            "ergometer work [J]",
            "balance error"
        ])
    );
    for r in &runs {
        let v = &r.summary.revolution;
        let (_, _, sneg) = seed_values(seed, &r.label);
        let _ = writeln!(
            md,
            "{}",
            row(&[
                r.label.clone(),
                format!(
                    "{:.1} / {:.1}",
                    v.ce_work_per_leg_j[0], v.ce_work_per_leg_j[1]
                ),
                format!("{:.1}", v.total_positive_ce_work_j),
                format!("{:.1}", v.total_negative_ce_work_j),
                format!("{:.1}", v.total_negative_ce_work_j / 2.0),
                sneg.map(|x| format!("−{x:.1}")).unwrap_or("–".into()),
                format!("{:.2}", v.mtu_work_j),
                format!("{:.2}", v.passive_work_j),
                format!("{:.2}", v.ergometer_work_j),
                format!("{:+.3} %", 100.0 * v.energy_balance_error),
            ])
        );
    }
    let largest_passive = runs
        .iter()
        .map(|r| r.summary.revolution.passive_work_j.abs())
        .fold(0.0, f64::max);
    let _ = writeln!(
        md,
        "\nEnergy accounting: over the periodic revolution the MTU work plus the passive joint work equals the ergometer work (kinetic + potential energy return to their start values); the balance error is (MTU + passive − ergometer − ΔE) / ergometer. {}\n",
        passive_work_remark(largest_passive)
    );
    // The seed's 75 J of net CE work per leg, decomposed for each of our runs.
    let net = seed.net_ce_work_per_leg_j.value;
    let _ = writeln!(
        md,
        "The seed reports a net CE work of {net:.0} J per leg per revolution (200 W × 0.75 s / 2 legs; {}). Our mean net CE work per leg differs from it by (a) our ergometer work per leg minus {net:.0} J (mean power within the ±1 % tolerance), (b) minus the passive joint moments' net work per leg (what they supply the muscles need not), and (c) the remainder: net CE work minus net MTU work (tendon and parallel-element energy return to their start values over a periodic cycle, so this is the quadrature/discretisation residual) plus the balance error.\n",
        seed.net_ce_work_per_leg_j.page()
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "mean net CE work per leg [J]",
            "seed [J]",
            "difference [J]",
            &format!("(a) ergometer/2 − {net:.0} [J]"),
            "(b) −passive work/2 [J]",
            "(c) remainder [J]"
        ])
    );
    for r in &runs {
        let v = &r.summary.revolution;
        let mean_ce = 0.5 * (v.ce_work_per_leg_j[0] + v.ce_work_per_leg_j[1]);
        let diff = mean_ce - net;
        let a = 0.5 * v.ergometer_work_j - net;
        let b = -0.5 * v.passive_work_j;
        let _ = writeln!(
            md,
            "{}",
            row(&[
                r.label.clone(),
                format!("{mean_ce:.2}"),
                format!("{net:.0}"),
                format!("{diff:+.2}"),
                format!("{a:+.2}"),
                format!("{b:+.2}"),
                format!("{:+.2}", diff - a - b),
            ])
        );
    }
    let _ = writeln!(md);
    // Per-muscle energetics.
    let _ = writeln!(
        md,
        "## Per-muscle metabolic energy and CE work (right leg, per revolution)\n"
    );
    for (r, names) in runs.iter().zip(&muscle_lists) {
        let _ = writeln!(md, "### {}\n", r.label);
        let _ = writeln!(
            md,
            "{}",
            header(&[
                "muscle",
                "metabolic energy [J]",
                "CE work + [J]",
                "CE work − [J]",
                "CE work net [J]",
                "peak activation",
                "active intervals [deg]",
                "seed (text, one leg)"
            ])
        );
        for n in names {
            if let Some(m) = r.summary.revolution.muscles.get(&format!("{n}_r")) {
                let _ = writeln!(
                    md,
                    "{}",
                    row(&[
                        n.clone(),
                        format!("{:.1}", m.metabolic_energy_j),
                        format!("{:.2}", m.ce_work_j.positive),
                        format!("{:.2}", m.ce_work_j.negative),
                        format!("{:.2}", m.ce_work_j.net),
                        format!("{:.2}", m.peak_activation),
                        m.active_intervals_deg
                            .iter()
                            .map(|iv| format!("{:.0}–{:.0}", iv[0], iv[1]))
                            .collect::<Vec<_>>()
                            .join(", "),
                        seed_cell(seed, &r.label, n),
                    ])
                );
            }
        }
        let _ = writeln!(md);
    }
    per_muscle_comparison(&mut md, &runs, &muscle_lists);
    // The energy-transfer time courses of each run (right leg), read once: ACT10's serve the
    // side-by-side table and the energy-transfer section below.
    let transfers_of =
        |runs: &[StudyRun]| -> Result<Vec<super::energy_transfer::Transfer>, StudyError> {
            runs.iter()
                .zip(&systems)
                .map(|(r, sys)| {
                    super::energy_transfer::Transfer::from_run(sys, &r.label, &r.out_dir)
                })
                .collect()
        };
    let transfers = transfers_of(&runs)?;
    if !others.is_empty() {
        let other_transfers = others
            .iter()
            .map(|c| transfers_of(&c.runs))
            .collect::<Result<Vec<_>, _>>()?;
        let mut criteria: Vec<(&str, &[StudyRun], &[super::energy_transfer::Transfer])> =
            vec![("ACT10", &runs[..], &transfers[..])];
        criteria.extend(
            others
                .iter()
                .zip(&other_transfers)
                .map(|(c, t)| (c.label.as_str(), &c.runs[..], &t[..])),
        );
        md.push_str(&analyses_side_by_side(&criteria, &muscle_lists));
    }
    seed_muscle_section(&mut md, &runs, seed);
    rmsd_section(&mut md, &runs);
    // Biarticular muscles.
    let _ = writeln!(
        md,
        "## Biarticular muscles: energy transfer and matching torques (right leg)\n"
    );
    let _ = writeln!(
        md,
        "Energy at a joint = ∫ (muscle's moment at that joint × joint angular velocity) dt, split into generation (+) and absorption (−). Matching-torque share = fraction of the muscle's active time during which both net joint moments have the signs of the muscle's own moments (seed Fig. 7.5), with active time counted two ways: activation ≥ {thr}, and the seed's window — its excitation block plus the activation's decay after it (Fig. 7.5's red and orange bars), for continuous excitations every instant with excitation or activation ≥ {thr}. Matching net moments = fraction of the whole cycle in which both net joint moments have the muscle's directions, active or not (Fig. 7.5's blue bars; the seed: no more than {cycle:.0} % for each muscle, {}).\n",
        seed.matching_net_moments_cycle_max_pct.page(),
        thr = crate::analysis::ACTIVE_THRESHOLD,
        cycle = seed.matching_net_moments_cycle_max_pct.value
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "muscle",
            "joint",
            "+ [J]",
            "− [J]",
            "net [J]",
            "matching-torque share (activation)",
            "matching-torque share (seed's window)",
            "seed share",
            "matching net moments (share of the cycle)"
        ])
    );
    for r in &runs {
        for (name, m) in &r.summary.revolution.muscles {
            if !name.ends_with("_r") || m.joint_energy.is_empty() {
                continue;
            }
            let short = name.trim_end_matches("_r");
            let seed_share = seed
                .matching_torque
                .iter()
                .find(|m| m.muscle == short)
                .filter(|_| r.label == runs[0].label)
                .map(|m| format!("{:.1} %", m.share_pct.value));
            for (k, je) in m.joint_energy.iter().enumerate() {
                let _ = writeln!(
                    md,
                    "{}",
                    row(&[
                        r.label.clone(),
                        short.to_string(),
                        je.joint.clone(),
                        format!("{:.2}", je.positive),
                        format!("{:.2}", je.negative),
                        format!("{:.2}", je.net),
                        if k == 0 {
                            m.matching_torque_share
                                .map(|s| format!("{:.1} %", 100.0 * s))
                                .unwrap_or("–".into())
                        } else {
                            String::new()
                        },
                        if k == 0 {
                            m.matching_torque_share_excitation_window
                                .map(|s| format!("{:.1} %", 100.0 * s))
                                .unwrap_or("–".into())
                        } else {
                            String::new()
                        },
                        if k == 0 {
                            seed_share.clone().unwrap_or("–".into())
                        } else {
                            String::new()
                        },
                        if k == 0 {
                            m.matching_net_moments_cycle_share
                                .map(|s| format!("{:.1} %", 100.0 * s))
                                .unwrap_or("–".into())
                        } else {
                            String::new()
                        },
                    ])
                );
            }
        }
    }
    let _ = writeln!(md);
    md.push_str(&super::energy_transfer::section(&work, &transfers)?);
    let _ = writeln!(md, "## Convergence\n");
    convergence_section(&mut md, &runs);
    // Figures: joint angles, moments, pedal angle, crank torque (seed Figs. 7.1, 7.2) with the
    // reference's mean ± 1 SD where it has the channel (the standard model's inverse dynamics
    // of the reference for the joint moments).
    let reference = crate::reference_moments::reference_with_moments(&systems[0])?;
    let mut fig =
        Figure::new("Study Two: right-leg kinematics and kinetics, ACT10").with_columns(3);
    let cols = [
        ("hip_angle_deg_r", "hip flexion [deg]", None),
        ("knee_angle_deg_r", "knee flexion [deg]", None),
        ("ankle_angle_deg_r", "ankle dorsiflexion [deg]", None),
        (
            "hip_moment_nm_r",
            "net hip moment [N m]",
            Some("hip_moment"),
        ),
        (
            "knee_moment_nm_r",
            "net knee moment [N m]",
            Some("knee_moment"),
        ),
        (
            "ankle_moment_nm_r",
            "net ankle moment [N m]",
            Some("ankle_moment"),
        ),
        (
            "pedal_angle_deg_r",
            "pedal angle [deg]",
            Some("pedal_angle_deg"),
        ),
        (
            "crank_torque_nm_r",
            "crank torque, right leg [N m]",
            Some("crank_torque"),
        ),
        (
            "pedal_force_tangential_n_r",
            "tangential pedal force [N]",
            Some("tangential_force"),
        ),
    ];
    for (col, title, channel) in cols {
        let mut p = Panel::new(title, "");
        if let Some(band) =
            channel.and_then(|c| crate::outputs::reference_band(Some(&reference), c))
        {
            p = p.with_band(band);
        }
        for (k, r) in runs.iter().enumerate() {
            let (x, y) = read_series(&r.out_dir, col)?;
            p = p.with_series(
                Series::new(r.label.clone(), x, y)
                    .with_colour(k)
                    .with_style(if k == 0 { Style::Solid } else { Style::Dashed }),
            );
        }
        fig = fig.with_panel(p);
    }
    write_svg(work.join("kinematics_kinetics.svg"), &fig)?;
    // Pedal-force vectors along the pedal path (every 30°): each model alone, and each
    // 10-muscle design over the standard model (seed Fig. 7.9).
    let mut vectors = Vec::new();
    for r in &runs {
        vectors.push(force_vectors(&r.out_dir)?);
    }
    let mut fig =
        Figure::new("Study Two: right pedal force vectors (foot on pedal) around the crank circle")
            .with_columns(2);
    for (k, (r, (vx, vy))) in runs.iter().zip(&vectors).enumerate() {
        let p = pedal_path_panel(r.label.clone())
            .with_series(Series::new(FORCE_SCALE_LABEL, vx.clone(), vy.clone()).with_colour(k));
        fig = fig.with_panel(p);
    }
    write_svg(work.join("pedal_force_vectors.svg"), &fig)?;
    let mut fig = Figure::new(
        "Study Two: right pedal force vectors of each 10-muscle design over the standard model's (seed Fig. 7.9)",
    )
    .with_columns(3);
    for (k, (r, (vx, vy))) in runs.iter().zip(&vectors).enumerate().skip(1) {
        let (sx, sy) = &vectors[0];
        let p = pedal_path_panel(format!("{} over {}", r.label, runs[0].label))
            .with_series(
                Series::new(
                    format!("{} ({FORCE_SCALE_LABEL})", runs[0].label),
                    sx.clone(),
                    sy.clone(),
                )
                .with_colour(0),
            )
            .with_series(Series::new(r.label.clone(), vx.clone(), vy.clone()).with_colour(k));
        fig = fig.with_panel(p);
    }
    write_svg(work.join("pedal_force_vectors_overlaid.svg"), &fig)?;
    // On/off timing and activation magnitudes per model (seed Figs. 7.6, 7.7): one panel per
    // muscle of the standard model; a split muscle's two parts are drawn in its panel.
    let panels: Vec<(String, PanelMembers)> = muscle_lists[0]
        .iter()
        .map(|muscle| {
            let members = muscle_lists
                .iter()
                .map(|names| {
                    names
                        .iter()
                        .enumerate()
                        .filter(|(_, n)| *n == muscle || n.starts_with(&format!("{muscle}_")))
                        .map(|(i, n)| (i, n.clone()))
                        .collect()
                })
                .collect();
            (muscle.clone(), members)
        })
        .collect();
    timing_chart_grouped(
        &work.join("excitation_timing.svg"),
        "Study Two: activation on/off (right leg) per model (seed Fig. 7.6)",
        &panels,
        &runs,
    )?;
    activation_chart_grouped(
        &work.join("activations.svg"),
        "Study Two: right-leg activations per model (seed Fig. 7.7)",
        &panels,
        &runs,
    )?;
    activation_magnitudes(&mut md, &runs, &panels);
    let _ = writeln!(
        md,
        "\nFigures: `kinematics_kinetics.svg` (joint angles, net joint moments, pedal angle, crank torque and tangential force of the four models, seed Figs. 7.1 and 7.2, with the reference mean ± 1 SD where the reference has the channel: the pedal angle, crank torque and tangential force measured, the joint moments this repository's inverse dynamics of the measured data through the standard model), `pedal_force_vectors.svg` (each model), `pedal_force_vectors_overlaid.svg` (each 10-muscle design over the standard model, seed Fig. 7.9), `excitation_timing.svg` (activation ≥ {} per muscle and model, seed Fig. 7.6; a split muscle's parts in its panel, the distal one below), `activations.svg` (activation time courses, seed Fig. 7.7's magnitudes over the cycle), `energy_transfer.svg` (above); each model's full outputs in its folder.\n",
        crate::analysis::ACTIVE_THRESHOLD
    );
    let _ = writeln!(md, "## Differences from the seed, stated\n");
    for r in runs.iter().skip(1) {
        let (sd, sie, sneg) = seed_values(seed, &r.label);
        let s = &r.summary;
        let d = 100.0 * (s.metabolic_power_w - base) / base;
        if let Some(sd) = sd {
            let _ = writeln!(
                md,
                "- {}: metabolic power change {d:+.1} % ({}) against the seed's {sd:+.1} % ({}){}.",
                r.label,
                size_class(d),
                size_class(sd),
                if d.signum() != sd.signum() {
                    " — the opposite sign: the seed found the split design costlier"
                } else {
                    ""
                }
            );
        }
        if let Some(sie) = sie {
            let ie = 100.0 * s.revolution.force_effectiveness[0];
            let _ = writeln!(
                md,
                "  Force effectiveness {ie:.1} % against the seed's {sie:.1} % ({:+.1} points).",
                ie - sie
            );
        }
        if let Some(sneg) = sneg {
            let neg = s.revolution.total_negative_ce_work_j / 2.0;
            let _ = writeln!(
                md,
                "  Negative CE work per leg {neg:.1} J against the seed's −{sneg:.1} J ({:+.1} J).",
                neg + sneg
            );
        }
    }
    if let Some(st) = runs.first() {
        let (_, sie, _) = seed_values(seed, &st.label);
        if let Some(sie) = sie {
            let _ = writeln!(
                md,
                "- standard: force effectiveness {:.1} % against the seed's {sie:.1} %.",
                100.0 * st.summary.revolution.force_effectiveness[0]
            );
        }
        let seed_cycle_max = seed.matching_net_moments_cycle_max_pct.value;
        for m in &seed.matching_torque {
            let (name, seed) = (m.muscle.as_str(), m.share_pct.value);
            let muscle = st.summary.revolution.muscles.get(&format!("{name}_r"));
            if let Some((share, m)) = muscle.and_then(|m| m.matching_torque_share.map(|s| (s, m))) {
                let active: f64 = m
                    .active_intervals_deg
                    .iter()
                    .map(|[a, b]| (b - a).rem_euclid(360.0))
                    .sum();
                let window = m
                    .matching_torque_share_excitation_window
                    .map(|s| format!("{:.1} %", 100.0 * s))
                    .unwrap_or("–".into());
                let cycle = m
                    .matching_net_moments_cycle_share
                    .map(|s| format!("{:.1} %", 100.0 * s))
                    .unwrap_or("–".into());
                let _ = writeln!(
                    md,
                    "- standard {name}: matching-torque share {:.1} % of its active time (activation ≥ 0.05; {window} over the seed's window of excitation plus decay) against the seed's {seed:.1} %; its two net joint moments have its directions over {cycle} of the cycle against the seed's at most {:.0} %. This muscle is active over {active:.0}° of the revolution at a peak activation of {:.2}, which is the denominator of the share. Continuous excitations have no blocks, so the seed's window is our analogue of it, not the same thing.",
                    100.0 * share,
                    seed_cycle_max,
                    m.peak_activation
                );
            }
        }
    }
    let _ = writeln!(
        md,
        "- Our standard model and 10-muscle designs are rebuilt from public data (docs/MODEL.md); the 10-muscle designs' torque fits are worse than the seed's on the full posture grid because one-joint muscles cannot follow the standard model's two-joint dependence (see `models/*.fit.md`), and the fits shift the neighbouring muscles' parameters considerably — both affect the energetics."
    );
    let _ = writeln!(
        md,
        "- The seed optimised block excitations by simulated annealing; these are collocation optima of the same criterion with continuous excitations."
    );
    std::fs::write(work.join("report.md"), md).map_err(StudyError::WriteReport)?;
    result_dir.commit()?;
    println!(
        "study two finished in {:.0} s; report {}",
        start.elapsed().as_secs_f64(),
        o.out.join("report.md").display()
    );
    Ok(if runs.iter().all(|r| r.summary.converged) {
        0
    } else {
        1
    })
}

/// Both legs' metabolic energy and CE work per muscle of every model beside the standard
/// model's (the first run), with the difference; a muscle split into a uniarticular pair
/// (`RECT_HIP` + `RECT_KNEE`) gets the pair's sum in the biarticular muscle's row and a row
/// for each part (seed Table 7.2 and Fig. 7.3, which give these per muscle and per pair).
/// Solve `preset` (with `exponent`) on every model from the study's starts (the default
/// guess, the model's TRACKING optimum, perturbed default guesses), into `<work>/<label>/<model>`,
/// and keep each model's best converged start.
fn solve_other_criterion(
    o: &StudyTwoOptions,
    preset: &str,
    exponent: Option<f64>,
    label: &str,
    work: &Path,
    gate_runs: &[StudyRun],
    gate_dir: &Path,
) -> Result<OtherCriterion, StudyError> {
    let root = work.join(label);
    let plans = start_plans(o, gate_runs, gate_dir);
    let mut jobs = Vec::new();
    for ((model, path), plan) in o.models.iter().zip(&plans) {
        for p in plan {
            let mut job = SolveJob::preset(
                format!("{model} {label} start {} ({})", p.index, p.description),
                path.clone(),
                preset,
                exponent,
                o.nodes,
                super::starts::folder_in(&root.join(model), &p.folder),
            );
            job.guess = p.guess.clone();
            jobs.push(job);
        }
    }
    eprintln!(
        "study two: solving {label} on {} models ({} start{} each)",
        o.models.len(),
        o.starts,
        if o.starts == 1 { "" } else { "s" }
    );
    run_jobs(&jobs, &o.workers)?;
    let (starts, runs) = best_of_starts(&o.models, &plans, &root)?;
    let verdicts = verdicts(&runs, &starts);
    Ok(OtherCriterion {
        label: label.to_string(),
        starts,
        runs,
        verdicts,
    })
}

/// Every model's starts (`super::starts::plan_starts`): the default guess, the model's TRACKING
/// optimum from the realism gate when it converged, then perturbed default guesses.
fn start_plans(
    o: &StudyTwoOptions,
    gate_runs: &[StudyRun],
    gate_dir: &Path,
) -> Vec<Vec<super::starts::StartPlan>> {
    o.models
        .iter()
        .zip(gate_runs)
        .map(|((label, _), gate)| {
            let others: Vec<(String, PathBuf)> = if gate.summary.converged {
                vec![("TRACKING".to_string(), gate_dir.join(label))]
            } else {
                Vec::new()
            };
            super::starts::plan_starts(label, &others, o.starts, o.seed)
        })
        .collect()
}

/// Every model's solved starts under `<root>/<model>/`: its `starts.json` written, and its best
/// converged start loaded (in the models' order).
fn best_of_starts(
    models: &[(String, PathBuf)],
    plans: &[Vec<super::starts::StartPlan>],
    root: &Path,
) -> Result<(Vec<super::starts::StartsFile>, Vec<StudyRun>), StudyError> {
    let mut files = Vec::new();
    let mut best = Vec::new();
    for ((label, _), plan) in models.iter().zip(plans) {
        let dir = root.join(label);
        let start_runs = plan
            .iter()
            .map(|p| super::report::load_run(&super::starts::folder_in(&dir, &p.folder), label))
            .collect::<Result<Vec<_>, _>>()?;
        let f = super::starts::StartsFile::of(label, plan, &start_runs, |r| {
            super::study_one::table_average(&r.summary)
        });
        crate::io::json::write_json_pretty(dir.join(super::starts::STARTS_FILE), &f)?;
        best.push(super::report::load_run(&f.best_dir(&dir), label)?);
        files.push(f);
    }
    Ok((files, best))
}

/// The metabolic comparison under the other criteria: per model its best start's metabolic
/// power, the difference from the standard model (the first), the spread over its starts and
/// the verdict by the study's detectability rule, force effectiveness and RMSD.
fn other_criteria_section(others: &[OtherCriterion], starts: usize) -> String {
    let mut md = String::new();
    let labels: Vec<&str> = others.iter().map(|c| c.label.as_str()).collect();
    let _ = writeln!(
        md,
        "## The designs under other criteria: {}\n",
        labels.join(", ")
    );
    let _ = writeln!(
        md,
        "The seed compared the designs under ACT10 only. Here every model is also solved under {} from the same {starts} start{} as ACT10 (`<criterion>/<model>/`, `starts.json` in each); the best converged start is the row, and the verdict follows the same rule (a difference beyond {DETECTABLE_FACTOR} × the two models' summed spreads of metabolic power). The realism gate and the detailed analyses below are ACT10's; the section \"The seed's analyses … side by side\" sets every criterion's next to each other.\n",
        labels.join(" and "),
        if starts == 1 { "" } else { "s" }
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "criterion",
            "model",
            "status",
            "whole-body metabolic power [W]",
            "Δ vs standard",
            "spread over starts [W]",
            "verdict",
            "force effectiveness (right)",
            "RMSD average [SD]"
        ])
    );
    for c in others {
        let spread = |k: usize| {
            c.starts[k]
                .spread(|r| r.metabolic_power_w)
                .map_or(f64::NAN, |s| s.max - s.min)
        };
        let base = c.runs[0].summary.metabolic_power_w;
        for (k, r) in c.runs.iter().enumerate() {
            let s = &r.summary;
            let delta = s.metabolic_power_w - base;
            let verdict = c.verdicts[k].clone();
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    c.label.clone(),
                    r.label.clone(),
                    if s.converged {
                        "optimal".to_string()
                    } else {
                        s.status.clone()
                    },
                    format!("{:.1}", s.metabolic_power_w),
                    format!("{:+.1} %", 100.0 * delta / base),
                    format!(
                        "{:.1} ({} of {} converged)",
                        spread(k),
                        c.starts[k].converged(),
                        starts
                    ),
                    verdict,
                    format!("{:.1} %", 100.0 * s.revolution.force_effectiveness[0]),
                    format!("{:.3}", super::study_one::table_average(s)),
                ])
            );
        }
    }
    let _ = writeln!(md);
    md
}

/// The starts of every model: what each started from and reached, and the spread.
fn starts_section(files: &[super::starts::StartsFile], starts: usize, seed: u64) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Starts
"
    );
    let _ = writeln!(
        md,
        "Each model's ACT10 is solved from {starts} start{} (the default guess through the mesh sequence, the model's TRACKING optimum, then default guesses with every muscle's activation and excitation scaled by a random factor in 0.5–2, seed {seed}; `src/studies/starts.rs`); the best converged start is the model's result in this report. A design is called costlier or cheaper than the standard model only where its metabolic difference exceeds {DETECTABLE_FACTOR} × the sum of the two models' spreads of metabolic power over their converged starts; otherwise there is no detectable difference.\n",
        if starts == 1 { "" } else { "s" }
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "start",
            "from",
            "status",
            "objective",
            "metabolic [W]",
            "iterations",
            "best"
        ])
    );
    for f in files {
        for r in &f.starts {
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    f.criterion.clone(),
                    r.index.to_string(),
                    r.start.clone(),
                    r.status.clone(),
                    format!("{:.6e}", r.objective),
                    format!("{:.1}", r.metabolic_power_w),
                    r.iterations.to_string(),
                    if r.index == f.best {
                        "yes".into()
                    } else {
                        String::new()
                    },
                ])
            );
        }
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "converged starts",
            "objective range",
            "metabolic power range [W]",
            "spread [W]"
        ])
    );
    for f in files {
        let obj = f.spread(|r| r.objective);
        let met = f.spread(|r| r.metabolic_power_w);
        let _ = writeln!(
            md,
            "{}",
            row(&[
                f.criterion.clone(),
                format!("{} of {}", f.converged(), f.starts.len()),
                obj.map_or("–".into(), |s| format!("{:.6e} – {:.6e}", s.min, s.max)),
                met.map_or("–".into(), |s| format!("{:.1} – {:.1}", s.min, s.max)),
                met.map_or("–".into(), |s| format!("{:.1}", s.max - s.min)),
            ])
        );
    }
    let _ = writeln!(md);
    md
}

fn per_muscle_comparison(md: &mut String, runs: &[StudyRun], muscle_lists: &[Vec<String>]) {
    let (Some(base), Some(base_names)) = (runs.first(), muscle_lists.first()) else {
        return;
    };
    let both_legs = both_legs_energetics;
    let members = split_members;
    let _ = writeln!(
        md,
        "## Per-muscle metabolic energy and CE work against the standard model (both legs, J per revolution)\n"
    );
    let _ = writeln!(
        md,
        "Each cell: the model's value and, in brackets, its difference from the standard model. A biarticular muscle replaced by a uniarticular pair shows the pair's sum in its row and each new muscle below it (seed Table 7.2, Fig. 7.3).\n"
    );
    let mut cols = vec!["muscle".to_string()];
    cols.extend(runs.iter().map(|r| r.label.clone()));
    for (title, pick) in [
        ("Metabolic energy [J]", 0usize),
        ("CE work + [J]", 1),
        ("CE work − [J]", 2),
        ("CE work net [J]", 3),
    ] {
        let _ = writeln!(md, "### {title}\n");
        let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
        let _ = writeln!(md, "{}", header(&refs));
        for muscle in base_names {
            let base_value = both_legs(base, std::slice::from_ref(muscle)).map(|v| v[pick]);
            let mut cells = vec![muscle.clone()];
            let mut parts: Vec<(String, Vec<String>)> = Vec::new();
            for (k, (r, names)) in runs.iter().zip(muscle_lists).enumerate() {
                let group = members(names, muscle);
                let value = both_legs(r, &group).map(|v| v[pick]);
                cells.push(match (value, base_value) {
                    (Some(v), Some(b)) if k > 0 => format!("{v:.2} ({:+.2})", v - b),
                    (Some(v), _) => format!("{v:.2}"),
                    (None, _) => "–".into(),
                });
                if group.len() > 1 {
                    for g in &group {
                        let v = both_legs(r, std::slice::from_ref(g)).map(|v| v[pick]);
                        let mut row_cells = vec!["".to_string(); runs.len()];
                        row_cells[k] = v.map_or("–".into(), |v| format!("{v:.2}"));
                        parts.push((format!("  {g}"), row_cells));
                    }
                }
            }
            let _ = writeln!(md, "{}", row(&cells));
            for (name, rest) in parts {
                let mut c = vec![name];
                c.extend(rest);
                let _ = writeln!(md, "{}", row(&c));
            }
        }
        let _ = writeln!(md);
    }
}

/// Both legs' (metabolic energy, CE work +, −, net) [J per revolution] summed over the named
/// muscles; `None` when the run's model has none of them.
fn both_legs_energetics(r: &StudyRun, names: &[String]) -> Option<[f64; 4]> {
    let mut out = [0.0; 4];
    let mut found = false;
    for n in names {
        for leg in ["_r", "_l"] {
            if let Some(m) = r.summary.revolution.muscles.get(&format!("{n}{leg}")) {
                found = true;
                out[0] += m.metabolic_energy_j;
                out[1] += m.ce_work_j.positive;
                out[2] += m.ce_work_j.negative;
                out[3] += m.ce_work_j.net;
            }
        }
    }
    found.then_some(out)
}

/// The muscles of `names` that stand for the standard model's `muscle`: itself, or the pair a
/// split made of it (`RECT_HIP`, `RECT_KNEE` for `RECT`).
fn split_members(names: &[String], muscle: &str) -> Vec<String> {
    names
        .iter()
        .filter(|n| *n == muscle || n.starts_with(&format!("{muscle}_")))
        .cloned()
        .collect()
}

/// The seed's analyses under every criterion of the study, side by side (issue: ACT10, the
/// seed's, with STRESS10 and ENERGY): per criterion and model the metabolic difference, force
/// effectiveness, negative CE work, the joint-level energy transfer
/// ([`super::energy_transfer::Transfer`]) and the standard model's biarticular muscles'
/// matching-torque shares; then where each design's metabolic difference sits, muscle by
/// muscle (both legs), and the two muscles that account for most of it.
fn analyses_side_by_side(
    criteria: &[(&str, &[StudyRun], &[super::energy_transfer::Transfer])],
    muscle_lists: &[Vec<String>],
) -> String {
    let mut md = String::new();
    let labels: Vec<&str> = criteria.iter().map(|(l, _, _)| *l).collect();
    let _ = writeln!(
        md,
        "## The seed's analyses under {}, side by side
",
        labels.join(", ")
    );
    let _ = writeln!(
        md,
        "Each criterion's best start per model (the rows of the metabolic tables above). Transferred energy at a joint: the muscles' power at the joint minus their summed MTU power, integrated over the revolution (right leg; the definition of the energy-transfer section below). Matching shares are the standard model's biarticular muscles' (right leg): of their active time over the seed's window, and of the whole cycle with matching net moments.\n"
    );
    let biarticular: Vec<String> = ["RECT", "HAMS", "GAST"]
        .iter()
        .filter(|m| {
            muscle_lists
                .first()
                .is_some_and(|l| l.iter().any(|n| n == *m))
        })
        .map(|m| m.to_string())
        .collect();
    let mut cols: Vec<String> = [
        "criterion",
        "model",
        "metabolic power [W]",
        "Δ vs standard",
        "force effectiveness R / L",
        "negative CE work per leg [J]",
        "transferred hip / knee / ankle [J]",
    ]
    .map(String::from)
    .to_vec();
    for m in &biarticular {
        cols.push(format!("{m} matching: active / cycle"));
    }
    let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let _ = writeln!(md, "{}", header(&refs));
    for (label, runs, transfers) in criteria {
        let Some(base) = runs.first() else { continue };
        for (r, t) in runs.iter().zip(transfers.iter()) {
            let s = &r.summary;
            let v = &s.revolution;
            let tr: Vec<String> = ["hip", "knee", "ankle"]
                .iter()
                .map(|j| format!("{:+.1}", t.integral(&format!("{j}_transferred_power_w")).2))
                .collect();
            let mut cells = vec![
                label.to_string(),
                r.label.clone(),
                format!("{:.1}", s.metabolic_power_w),
                if r.label == base.label {
                    "–".to_string()
                } else {
                    format!(
                        "{:+.1} %",
                        100.0 * (s.metabolic_power_w - base.summary.metabolic_power_w)
                            / base.summary.metabolic_power_w
                    )
                },
                format!(
                    "{:.1} / {:.1} %",
                    100.0 * v.force_effectiveness[0],
                    100.0 * v.force_effectiveness[1]
                ),
                format!("{:.1}", v.total_negative_ce_work_j / 2.0),
                tr.join(" / "),
            ];
            for m in &biarticular {
                cells.push(match v.muscles.get(&format!("{m}_r")) {
                    Some(ms) => format!(
                        "{} / {}",
                        ms.matching_torque_share_excitation_window
                            .map_or("–".into(), |x| format!("{:.0} %", 100.0 * x)),
                        ms.matching_net_moments_cycle_share
                            .map_or("–".into(), |x| format!("{:.0} %", 100.0 * x))
                    ),
                    None => "(split)".to_string(),
                });
            }
            let _ = writeln!(md, "{}", row(&cells));
        }
    }
    let _ = writeln!(md);
    // Where the metabolic difference sits.
    let Some(base_names) = muscle_lists.first() else {
        return md;
    };
    let energy = |r: &StudyRun, names: &[String]| both_legs_energetics(r, names).map(|v| v[0]);
    let members = split_members;
    let _ = writeln!(
        md,
        "### Where the metabolic difference sits (both legs, J per revolution)
"
    );
    let _ = writeln!(
        md,
        "Each cell: the design's muscle metabolic energy minus the standard model's under the same criterion (a split muscle's pair summed in its row). The last rows: the total (net) muscle difference, the sum of the absolute differences (how much the design redistributes between muscles; far above the net total, the muscles' changes largely cancel), and the two muscles with the largest differences.\n"
    );
    let mut cols = vec!["muscle".to_string()];
    for (label, runs, _) in criteria {
        for r in runs.iter().skip(1) {
            cols.push(format!("{} {label}", r.label));
        }
    }
    let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let _ = writeln!(md, "{}", header(&refs));
    let mut per_column: Vec<Vec<(String, f64)>> = Vec::new();
    for (_, runs, _) in criteria {
        let Some(base) = runs.first() else { continue };
        for (r, names) in runs.iter().zip(muscle_lists).skip(1) {
            per_column.push(
                base_names
                    .iter()
                    .filter_map(|m| {
                        let d =
                            energy(r, &members(names, m))? - energy(base, std::slice::from_ref(m))?;
                        Some((m.clone(), d))
                    })
                    .collect(),
            );
        }
    }
    for m in base_names {
        let mut cells = vec![m.clone()];
        for col in &per_column {
            cells.push(
                col.iter()
                    .find(|(n, _)| n == m)
                    .map_or("–".into(), |(_, d)| format!("{d:+.1}")),
            );
        }
        let _ = writeln!(md, "{}", row(&cells));
    }
    let mut total = vec!["**total**".to_string()];
    let mut gross = vec!["Σ of the absolute differences".to_string()];
    let mut top = vec!["largest two".to_string()];
    for col in &per_column {
        let sum: f64 = col.iter().map(|(_, d)| d).sum();
        total.push(format!("**{sum:+.1}**"));
        gross.push(format!(
            "{:.1}",
            col.iter().map(|(_, d)| d.abs()).sum::<f64>()
        ));
        let mut sorted = col.clone();
        sorted.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        top.push(
            sorted
                .iter()
                .take(2)
                .map(|(n, d)| format!("{n} {d:+.1}"))
                .collect::<Vec<_>>()
                .join(", "),
        );
    }
    let _ = writeln!(md, "{}", row(&total));
    let _ = writeln!(md, "{}", row(&gross));
    let _ = writeln!(md, "{}", row(&top));
    let _ = writeln!(md);
    md
}

/// Each model's RMSD against the tracking reference (between-subject SD units), channel by
/// channel, as in the solve summary: how far each design's predicted pedaling is from the
/// measured one.
fn rmsd_section(md: &mut String, runs: &[StudyRun]) {
    let Some(first) = runs.first() else {
        return;
    };
    let channels: Vec<&String> = first.summary.rmsd_sd_units.keys().collect();
    let _ = writeln!(
        md,
        "## RMSD against the reference (SD units; the channels of the solve summary)\n"
    );
    let mut cols: Vec<&str> = vec!["model"];
    cols.extend(channels.iter().map(|c| c.as_str()));
    cols.push("average of tracked channels");
    let _ = writeln!(md, "{}", header(&cols));
    for r in runs {
        let mut cells = vec![r.label.clone()];
        for c in &channels {
            cells.push(
                r.summary
                    .rmsd_sd_units
                    .get(*c)
                    .map_or("–".into(), |v| format!("{v:.2}")),
            );
        }
        cells.push(format!("{:.3}", r.summary.rmsd_average));
        let _ = writeln!(md, "{}", row(&cells));
    }
    let _ = writeln!(md);
}

/// The legend of the force vectors: their scale.
const FORCE_SCALE_LABEL: &str = "force (400 N = 0.25 m)";

/// The right pedal-force vectors of a run every 30° of crank angle, drawn from the pedal on
/// its path (crank 0.17 m) at 400 N ↔ 0.25 m, as one series broken by NaN between vectors.
fn force_vectors(dir: &Path) -> Result<(Vec<f64>, Vec<f64>), StudyError> {
    let (x, fx) = read_series(dir, "pedal_force_x_n_r")?;
    let (_, fy) = read_series(dir, "pedal_force_y_n_r")?;
    let scale = 0.25 / 400.0;
    let (mut vx, mut vy) = (Vec::new(), Vec::new());
    for target in (0..360).step_by(30) {
        if let Some(i) = x.iter().position(|&a| a.rem_euclid(360.0) >= target as f64) {
            let th = x[i].to_radians();
            let (px, py) = (0.17 * th.sin(), 0.17 * th.cos());
            vx.extend([px, px + scale * fx[i], f64::NAN]);
            vy.extend([py, py + scale * fy[i], f64::NAN]);
        }
    }
    Ok((vx, vy))
}

/// A panel with the pedal path (crank circle) on equal axes, for force vectors.
fn pedal_path_panel(title: String) -> Panel {
    let mut p = Panel::new(title, "y [m]").with_x_axis("x [m]", Some((-0.45, 0.45)), None);
    p.y_range = Some((-0.45, 0.35));
    let circle_x: Vec<f64> = (0..=72)
        .map(|i| 0.17 * (i as f64 * 5f64.to_radians()).sin())
        .collect();
    let circle_y: Vec<f64> = (0..=72)
        .map(|i| 0.17 * (i as f64 * 5f64.to_radians()).cos())
        .collect();
    p.equal_aspect = true;
    p.with_series(Series::new("pedal path", circle_x, circle_y).with_colour(6))
}

/// A quantity of one muscle's revolution summary.
fn quantity_of(m: &crate::analysis::MuscleSummary, q: Quantity) -> f64 {
    match q {
        Quantity::MetabolicEnergyJ => m.metabolic_energy_j,
        Quantity::CeWorkPositiveJ => m.ce_work_j.positive,
        Quantity::CeWorkNegativeJ => m.ce_work_j.negative,
        Quantity::CeWorkNetJ => m.ce_work_j.net,
    }
}

/// One leg's (`"_r"` or `"_l"`) sum of a quantity over the named muscles; `None` if the run
/// lacks one of them.
fn leg_sum(r: &StudyRun, muscles: &[String], leg: &str, q: Quantity) -> Option<f64> {
    muscles
        .iter()
        .map(|n| {
            r.summary
                .revolution
                .muscles
                .get(&format!("{n}{leg}"))
                .map(|m| quantity_of(m, q))
        })
        .sum()
}

/// Our counterpart of a seed number for one leg: the group's value, its difference from the
/// standard model's group, or that difference in % of the standard's value.
fn ours(entry: &MuscleSeed, run: &StudyRun, standard: &StudyRun, leg: &str) -> Option<f64> {
    let v = leg_sum(run, &entry.muscles, leg, entry.quantity)?;
    if entry.kind == Kind::Value {
        return Some(v);
    }
    let b = leg_sum(standard, entry.standard_muscles(), leg, entry.quantity)?;
    Some(match entry.kind {
        Kind::Difference => v - b,
        _ => 100.0 * (v - b) / b.abs(),
    })
}

/// A seed number as the text gives it (no digits added).
fn format_seed(kind: Kind, v: f64) -> String {
    match kind {
        Kind::Value => format!("{v}"),
        Kind::Difference => format!("{v:+}"),
        Kind::PercentDifference => format!("{v:+} %"),
    }
}

fn format_kind(kind: Kind, v: f64) -> String {
    match kind {
        Kind::Value => format!("{v:.2}"),
        Kind::Difference => format!("{v:+.2}"),
        Kind::PercentDifference => format!("{v:+.1} %"),
    }
}

/// What a seed entry states, in words: "CE work net [J]", "Δ metabolic energy [J] vs
/// standard RECT".
fn describe(entry: &MuscleSeed) -> String {
    let q = entry.quantity.label();
    match entry.kind {
        Kind::Value => q.to_string(),
        Kind::Difference => format!("Δ {q} vs standard {}", entry.standard_muscles().join("+")),
        Kind::PercentDifference => format!(
            "Δ {} [%] vs standard {}",
            q.trim_end_matches(" [J]"),
            entry.standard_muscles().join("+")
        ),
    }
}

/// The seed's single-muscle numbers for one muscle of one model, for the per-model tables.
fn seed_cell(seed: &StudyTwoSeed, model: &str, muscle: &str) -> String {
    let cells: Vec<String> = seed
        .muscles
        .iter()
        .filter(|e| e.model == model && e.muscles.len() == 1 && e.muscles[0] == muscle)
        .map(|e| {
            format!(
                "{} {} (PDF p. {})",
                describe(e),
                format_seed(e.kind, e.seed.value),
                e.seed.pdf_page
            )
        })
        .collect();
    if cells.is_empty() {
        "–".into()
    } else {
        cells.join("; ")
    }
}

/// Every per-muscle and per-group number of the seed's Ch. 7 text (Table 7.2, Fig. 7.3)
/// beside ours computed the same way, for each leg.
fn seed_muscle_section(md: &mut String, runs: &[StudyRun], seed: &StudyTwoSeed) {
    let Some(standard) = runs.iter().find(|r| r.label == "standard").or(runs.first()) else {
        return;
    };
    let _ = writeln!(
        md,
        "## The seed's per-muscle and per-group numbers beside ours (seed Table 7.2, Fig. 7.3; J per revolution, one leg)\n"
    );
    let _ = writeln!(
        md,
        "Every number the seed's Chapter 7 text gives for a muscle or a group of muscles (its Table 7.2 and Fig. 7.3 themselves are not in the text we have), beside ours computed the same way for each leg: the group's sum, or its difference from the standard model's group. As we read the seed these are one leg's values (its 75 J of net CE work is \"in a single limb\"). Source, page and our reading of each: `data/seed/results.toml`.\n"
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "muscles",
            "quantity",
            "seed",
            "ours, right leg",
            "ours, left leg",
            "seed page",
            "seed source; our reading"
        ])
    );
    for e in &seed.muscles {
        let Some(run) = runs.iter().find(|r| r.label == e.model) else {
            continue;
        };
        let ours_leg = |leg: &str| {
            ours(e, run, standard, leg).map_or("–".into(), |v| format_kind(e.kind, v))
        };
        let _ = writeln!(
            md,
            "{}",
            row(&[
                e.model.clone(),
                e.muscles.join(" + "),
                describe(e),
                format_seed(e.kind, e.seed.value),
                ours_leg("_r"),
                ours_leg("_l"),
                e.seed.page(),
                match &e.seed.note {
                    Some(n) => format!("{}; {n}", e.seed.location),
                    None => e.seed.location.clone(),
                },
            ])
        );
    }
    let _ = writeln!(md);
}

/// Peak activation per muscle and model (seed Fig. 7.7), a split muscle's parts in its row.
fn activation_magnitudes(md: &mut String, runs: &[StudyRun], panels: &[(String, PanelMembers)]) {
    let _ = writeln!(
        md,
        "## Activation magnitudes (peak activation per muscle, right leg; seed Fig. 7.7)\n"
    );
    let mut cols = vec!["muscle".to_string()];
    cols.extend(runs.iter().map(|r| r.label.clone()));
    let refs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let _ = writeln!(md, "{}", header(&refs));
    for (muscle, members) in panels {
        let mut cells = vec![muscle.clone()];
        for (r, group) in runs.iter().zip(members) {
            let peaks: Vec<String> = group
                .iter()
                .filter_map(|(_, n)| {
                    let m = r.summary.revolution.muscles.get(&format!("{n}_r"))?;
                    Some(if group.len() > 1 {
                        format!("{n} {:.2}", m.peak_activation)
                    } else {
                        format!("{:.2}", m.peak_activation)
                    })
                })
                .collect();
            cells.push(if peaks.is_empty() {
                "–".into()
            } else {
                peaks.join(", ")
            });
        }
        let _ = writeln!(md, "{}", row(&cells));
    }
    let _ = writeln!(md);
}

/// The Energy-accounting sentence on the passive joint work, from the largest |work| of the
/// runs: a conservative joint term (each moment a function of its own joint angle, the
/// gradient of an elastic potential) does none over a periodic revolution; a term that couples
/// the joints (∂M_j/∂β_k ≠ ∂M_k/∂β_j, e.g. Riener & Edrich's whole-joint fits) can.
fn passive_work_remark(largest_abs_j: f64) -> String {
    if largest_abs_j <= PASSIVE_WORK_ZERO_J {
        format!(
            "The passive joint work is zero to within {largest_abs_j:.1e} J in every model: the joint term holds ligament moments that each depend on their own joint's angle only, the gradient of an elastic potential, so it does no net work over a closed cycle."
        )
    } else {
        format!(
            "The passive joint work is not zero over the closed cycle (up to {largest_abs_j:.2} J): the models' passive joint moments depend on the neighbouring joints' angles with ∂M_j/∂β_k ≠ ∂M_k/∂β_j, so they are not a conservative (potential) field and can supply or absorb net energy per cycle."
        )
    }
}

/// Passive joint work per revolution below which it is reported as zero [J] (the credibility
/// bound on net passive work, docs/MODEL.md).
const PASSIVE_WORK_ZERO_J: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::{detectable, passive_work_remark};

    #[test]
    fn the_passive_work_remark_follows_the_measured_work() {
        let zero = passive_work_remark(7.7e-5);
        assert!(
            zero.starts_with("The passive joint work is zero to within 7.7e-5 J"),
            "{zero}"
        );
        let coupled = passive_work_remark(1.98);
        assert!(
            coupled.contains("not zero") && coupled.contains("up to 1.98 J"),
            "{coupled}"
        );
    }

    #[test]
    fn a_difference_is_detectable_only_beyond_twice_the_spreads() {
        assert_eq!(
            detectable(-19.2, 0.3, 0.4, true),
            "cheaper (19.2 W > 2 × spread 0.7 W)"
        );
        assert_eq!(
            detectable(1.2, 0.3, 0.4, true),
            "no detectable difference (1.2 W ≤ 2 × spread 0.7 W)"
        );
        assert_eq!(
            detectable(5.0, 0.0, 0.0, false),
            "costlier (one start each: spread not measured)"
        );
    }
}
