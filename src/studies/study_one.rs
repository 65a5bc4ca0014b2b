//! Study One (seed Ch. 6): every criterion on the standard model — the seed's and the user's
//! criterion files (`--criterion`) — each from one or several starts (`--starts`), the
//! annealing cross-check for ACT p = 10 and for each user criterion, and the report in the
//! seed's Table 6.2 form with its values side by side, plus a ranking of the seed's six
//! headline criteria and the user's.
//!
//! The study directory records what produced it in `study.json` ([`StudyManifest`]): the
//! model's hash and the settings every built-in result depends on. `--only` solves just the
//! user's criteria and copies the built-in results from a stored study whose manifest matches
//! this run's settings (refused, naming each difference, when it does not).

use super::report::{
    JobGuess, STUDY_MAX_ITER, SolveJob, StudyError, StudyRun, Workers, activation_chart,
    convergence_section, header, load_run, measured_metabolic_section, opt, row, run_jobs,
    timing_chart,
};
use super::starts::{StartPlan, StartsFile, folder_in, plan_starts};
use crate::commands::solve::SolveSummary;
use crate::criteria::CriterionConfig;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Options of `pedalopt study one`.
pub struct StudyOneOptions {
    pub model: PathBuf,
    pub out: PathBuf,
    pub nodes: usize,
    /// Replace an existing study directory `out`.
    pub force: bool,
    /// Annealing evaluations per run of the multi-start protocol (0 skips the cross-check).
    pub anneal_evaluations: u64,
    pub seed: u64,
    /// How the collocation solves run (serial in this process, or worker processes).
    pub workers: Workers,
    /// The user's criterion files, ranked beside the built-in criteria.
    pub criteria: Vec<PathBuf>,
    /// Solve only `criteria`; copy the built-in results from `reuse` (default `out`).
    pub only: bool,
    pub reuse: Option<PathBuf>,
    /// Starts per criterion (`studies::starts`).
    pub starts: usize,
    /// Ipopt's iteration limit of the user's criteria (the built-in ones use
    /// [`STUDY_MAX_ITER`]).
    pub criterion_max_iter: u32,
    /// Parameter scans of the user's criteria (`studies::scan`).
    pub scans: Vec<super::scan::ScanSpec>,
    /// Every solve with the solver settings of before 2026-12-15
    /// ([`crate::commands::solve::legacy_ipopt`], no mesh sequence).
    pub legacy_solver: bool,
}

/// RMSD channels of the seed's Table 6.2, in order.
pub const TABLE_CHANNELS: [(&str, &str); 5] = [
    ("crank_torque", "crank torque"),
    ("pedal_angle_deg", "pedal angle"),
    ("hip_moment", "hip"),
    ("knee_moment", "knee"),
    ("ankle_moment", "ankle"),
];

/// The seed's headline criteria, ranked with the user's (Table 6.2's rows).
pub const HEADLINE: [&str; 6] = [
    "TRACKING",
    "STRESS10",
    "ACT10",
    "SMOOTH-ENERGY",
    "ENERGY",
    "FDOT",
];

/// The built-in criteria of the study: preset name and exponent, in report order.
pub fn built_in_criteria() -> Vec<(&'static str, Option<f64>)> {
    let mut criteria: Vec<(&str, Option<f64>)> = vec![("TRACKING", None)];
    for name in ["STRESS", "ACT"] {
        for p in [2.0, 3.0, 10.0] {
            criteria.push((name, Some(p)));
        }
    }
    for name in ["ENERGY", "SMOOTH-ENERGY", "FDOT"] {
        criteria.push((name, None));
    }
    criteria
}

fn scotch() -> String {
    "scotch".to_string()
}

/// Name of the study manifest in the study directory.
pub const MANIFEST_FILE: &str = "study.json";

/// What the built-in criteria's results depend on: a stored study's built-in results are
/// reused by `--only` only when every field matches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudySettings {
    pub tool: String,
    /// `result_dir::hash_file` of the model file.
    pub model_hash: String,
    pub nodes: usize,
    pub scheme: String,
    pub tol: f64,
    pub max_iter: u32,
    pub mesh_sequence: Vec<usize>,
    /// MUMPS's ordering (`scotch`, or `amf` with `--legacy-solver`); studies written before
    /// this field existed used `scotch`.
    #[serde(default = "scotch")]
    pub ordering: String,
    pub starts: usize,
    pub seed: u64,
    pub perturbation_scale: f64,
    pub local_optima_rel_tol: f64,
    pub anneal_evaluations: u64,
}

/// `study.json`: how the study was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyManifest {
    pub format_version: u32,
    pub model_path: String,
    pub settings: StudySettings,
    /// `result_dir::hash_bytes` of `settings` as JSON.
    pub settings_hash: String,
    pub criteria: Vec<ManifestCriterion>,
}

/// One criterion of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestCriterion {
    pub label: String,
    /// The criterion file (absolute path) of a user criterion; `None` for a built-in one.
    pub file: Option<String>,
    pub file_hash: Option<String>,
    pub max_iter: u32,
    /// The study directory its results were copied from (`--only`), if any.
    pub reused_from: Option<String>,
}

impl StudySettings {
    fn hash(&self) -> String {
        crate::io::result_dir::hash_bytes(&serde_json::to_vec(self).unwrap_or_default())
    }

    /// The fields that differ, as `field: stored X, this run Y`.
    pub fn differences(&self, now: &StudySettings) -> Vec<String> {
        let (a, b) = (serde_json::json!(self), serde_json::json!(now));
        let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
            return Vec::new();
        };
        a.iter()
            .filter(|(k, v)| b.get(*k) != Some(v))
            .map(|(k, v)| {
                format!(
                    "{k}: stored {v}, this run {}",
                    b.get(k).cloned().unwrap_or_default()
                )
            })
            .collect()
    }
}

/// One criterion of this run.
struct Entry {
    label: String,
    /// Preset name and exponent of a built-in criterion.
    preset: Option<(&'static str, Option<f64>)>,
    /// The file of a user criterion.
    file: Option<PathBuf>,
    /// Copied from a stored study (`--only`), not solved here.
    reused: bool,
}

impl Entry {
    fn max_iter(&self, o: &StudyOneOptions) -> u32 {
        if self.file.is_some() {
            o.criterion_max_iter
        } else {
            STUDY_MAX_ITER
        }
    }

    fn job(&self, o: &StudyOneOptions, dir: PathBuf, guess: JobGuess) -> SolveJob {
        let (criterion, exponent) = self.preset.unwrap_or(("", None));
        SolveJob {
            label: self.label.clone(),
            model: o.model.clone(),
            criterion: if self.file.is_some() {
                self.label.clone()
            } else {
                criterion.to_string()
            },
            exponent,
            criterion_file: self.file.clone(),
            intervals: o.nodes,
            dir,
            guess,
            max_iter: self.max_iter(o),
            legacy_solver: o.legacy_solver,
        }
    }
}

/// Load and check the user's criterion files before any work: each must parse, build (its
/// tracked channels against the reference data too) and have a name that can label a row and
/// a folder, distinct from the built-in labels and from each other.
fn load_user_criteria(
    files: &[PathBuf],
    sys: &crate::system::System,
    built_in: &[String],
) -> Result<Vec<(PathBuf, CriterionConfig)>, StudyError> {
    let reference = crate::reference_moments::reference_with_moments(sys)?;
    let lookup = |name: &str| crate::criteria::tracked_channel(&reference, name);
    let mut out: Vec<(PathBuf, CriterionConfig)> = Vec::new();
    for f in files {
        let c = CriterionConfig::load(f)?;
        c.build(Some(&lookup))
            .map_err(|e| crate::criteria::CriterionError::InFile {
                origin: f.display().to_string(),
                source: Box::new(e),
            })?;
        let bad = |reason: String| StudyError::CriterionName {
            path: f.clone(),
            name: c.name.clone(),
            reason,
        };
        let allowed = |ch: char| ch.is_ascii_alphanumeric() || "-_.+".contains(ch);
        if c.name.is_empty() || c.name.starts_with('.') || !c.name.chars().all(allowed) {
            return Err(bad(
                "cannot name a result folder (use letters, digits and - _ . +, not starting with .)"
                    .into(),
            ));
        }
        if let Some(b) = built_in.iter().find(|b| b.eq_ignore_ascii_case(&c.name)) {
            return Err(bad(format!(
                "is the built-in criterion {b}'s label; give the file another name"
            )));
        }
        if let Some((g, _)) = out
            .iter()
            .find(|(_, d)| d.name.eq_ignore_ascii_case(&c.name))
        {
            return Err(bad(format!(
                "is also the name of {}; each criterion needs its own name",
                g.display()
            )));
        }
        out.push((f.clone(), c));
    }
    Ok(out)
}

/// Folder of the scan points' criterion files in the study directory.
pub const SCAN_DIR: &str = "scan";

/// The scans of the user's criteria, every point's criterion checked (it builds, against the
/// reference data too) and its label free, before any work.
fn plan_scans(
    o: &StudyOneOptions,
    sys: &crate::system::System,
    user: &[(PathBuf, CriterionConfig)],
    built_in: &[String],
) -> Result<Vec<super::scan::Scan>, StudyError> {
    if o.scans.is_empty() {
        return Ok(Vec::new());
    }
    if user.is_empty() {
        return Err(super::scan::ScanError::WithoutCriterion.into());
    }
    let criteria: Vec<&CriterionConfig> = user.iter().map(|(_, c)| c).collect();
    let scans = super::scan::plan_scans(&o.scans, &criteria)?;
    let reference = crate::reference_moments::reference_with_moments(sys)?;
    let lookup = |name: &str| crate::criteria::tracked_channel(&reference, name);
    let mut taken: Vec<String> = built_in.to_vec();
    taken.extend(user.iter().map(|(_, c)| c.name.clone()));
    for scan in &scans {
        for p in &scan.points {
            p.criterion.build(Some(&lookup)).map_err(|e| {
                crate::criteria::CriterionError::InFile {
                    origin: format!("--scan {} point {}", scan.spec.text, p.label),
                    source: Box::new(e),
                }
            })?;
            if taken.iter().any(|t| t.eq_ignore_ascii_case(&p.label)) {
                return Err(super::scan::ScanError::LabelTaken {
                    text: scan.spec.text.clone(),
                    label: p.label.clone(),
                }
                .into());
            }
            taken.push(p.label.clone());
        }
    }
    Ok(scans)
}

/// Solve the scans' points in `work`: point k from point k − 1's optimum (the last converged
/// point before it; the first point from its base criterion's best start), the k-th points of
/// all scans at once. Returns each point's start, for the report.
fn solve_scans(
    o: &StudyOneOptions,
    work: &Path,
    scans: &[super::scan::Scan],
    rows: &[Row],
) -> Result<Vec<Vec<String>>, StudyError> {
    let mut last: Vec<Option<(String, PathBuf)>> = scans
        .iter()
        .map(|s| {
            rows.iter()
                .find(|r| r.run.label == s.base && !r.failed())
                .map(|r| (s.base.clone(), r.starts.best_dir(&work.join(&s.base))))
        })
        .collect();
    let mut starts: Vec<Vec<String>> = vec![Vec::new(); scans.len()];
    let longest = scans.iter().map(|s| s.points.len()).max().unwrap_or(0);
    for k in 0..longest {
        let mut jobs = Vec::new();
        let mut which = Vec::new();
        for (i, scan) in scans.iter().enumerate() {
            let Some(point) = scan.points.get(k) else {
                continue;
            };
            let (guess, from) = match &last[i] {
                Some((label, dir)) => (JobGuess::Solution(dir.clone()), label.clone()),
                None => (JobGuess::Default, "default guess".to_string()),
            };
            starts[i].push(from);
            jobs.push(SolveJob {
                label: point.label.clone(),
                model: o.model.clone(),
                criterion: point.label.clone(),
                exponent: None,
                criterion_file: Some(work.join(SCAN_DIR).join(format!("{}.toml", point.label))),
                intervals: o.nodes,
                dir: work.join(&point.label),
                guess,
                max_iter: o.criterion_max_iter,
                legacy_solver: o.legacy_solver,
            });
            which.push(i);
        }
        eprintln!(
            "study one: parameter scans, point {} of {longest} ({} solve{})",
            k + 1,
            jobs.len(),
            if jobs.len() == 1 { "" } else { "s" }
        );
        run_jobs(&jobs, &o.workers)?;
        for (job, i) in jobs.iter().zip(which) {
            let summary: SolveSummary = crate::io::json::read_json(job.dir.join("summary.json"))?;
            if summary.converged {
                last[i] = Some((job.label.clone(), job.dir.clone()));
            }
        }
    }
    Ok(starts)
}

/// Copy a directory tree.
fn copy_dir(from: &Path, to: &Path) -> Result<(), StudyError> {
    let err = |source| StudyError::Copy {
        from: from.to_path_buf(),
        to: to.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(to).map_err(err)?;
    for entry in std::fs::read_dir(from).map_err(err)? {
        let entry = entry.map_err(err)?;
        let target = to.join(entry.file_name());
        if entry.file_type().map_err(err)?.is_dir() {
            copy_dir(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), &target).map_err(|source| StudyError::Copy {
                from: entry.path(),
                to: target.clone(),
                source,
            })?;
        }
    }
    Ok(())
}

/// Average RMSD of the Table 6.2 channels [SD].
pub fn table_average(s: &SolveSummary) -> f64 {
    let vals: Vec<f64> = TABLE_CHANNELS
        .iter()
        .map(|(k, _)| s.rmsd_sd_units.get(*k).copied().unwrap_or(f64::NAN))
        .collect();
    vals.iter().sum::<f64>() / vals.len() as f64
}

/// A criterion of the report: its best start's run and its starts.
struct Row {
    run: StudyRun,
    starts: StartsFile,
    file: Option<PathBuf>,
}

impl Row {
    fn failed(&self) -> bool {
        !self.starts.any_converged()
    }
}

pub fn run(o: &StudyOneOptions) -> Result<i32, StudyError> {
    let start = std::time::Instant::now();
    crate::commands::solve::check_nodes_capped(o.nodes).map_err(StudyError::Command)?;
    if o.starts == 0 {
        return Err(StudyError::Starts(o.starts));
    }
    if o.only && o.criteria.is_empty() {
        return Err(StudyError::OnlyWithoutCriterion);
    }
    if o.reuse.is_some() && !o.only {
        return Err(StudyError::ReuseWithoutOnly);
    }
    let sys = crate::system::System::new(crate::model::Model::load(&o.model)?);
    let mut built_in = Vec::new();
    for (name, p) in built_in_criteria() {
        built_in.push((CriterionConfig::preset(name, p)?.name, name, p));
    }
    let built_in_labels: Vec<String> = built_in.iter().map(|b| b.0.clone()).collect();
    // Every criterion file is checked before anything is written or solved.
    let user = load_user_criteria(&o.criteria, &sys, &built_in_labels)?;
    let scans = plan_scans(o, &sys, &user, &built_in_labels)?;
    let settings = StudySettings {
        tool: crate::commands::tool_version(),
        model_hash: crate::io::result_dir::hash_file(&o.model)?,
        nodes: o.nodes,
        scheme: crate::transcription::Scheme::HermiteSimpson
            .name()
            .to_string(),
        tol: if o.legacy_solver {
            crate::commands::solve::LEGACY_TOL
        } else {
            crate::commands::solve::DEFAULT_TOL
        },
        max_iter: STUDY_MAX_ITER,
        mesh_sequence: if o.legacy_solver {
            Vec::new()
        } else {
            crate::solve::default_mesh_sequence(o.nodes)
        },
        ordering: if o.legacy_solver { "amf" } else { "scotch" }.to_string(),
        starts: o.starts,
        seed: o.seed,
        perturbation_scale: super::starts::PERTURBATION_SCALE,
        local_optima_rel_tol: super::starts::LOCAL_OPTIMA_REL_TOL,
        anneal_evaluations: o.anneal_evaluations,
    };
    // --only: the stored study to copy the built-in results from, checked before any work.
    let source = if o.only {
        let dir = o.reuse.clone().unwrap_or_else(|| o.out.clone());
        let manifest_path = dir.join(MANIFEST_FILE);
        if !manifest_path.is_file() {
            return Err(StudyError::NoManifest { dir });
        }
        let stored: StudyManifest = crate::io::json::read_json(&manifest_path)?;
        let differences = stored.settings.differences(&settings);
        if !differences.is_empty() {
            return Err(StudyError::ReuseMismatch { dir, differences });
        }
        for label in &built_in_labels {
            for file in ["summary.json", "solution.json", super::starts::STARTS_FILE] {
                let missing = dir.join(label).join(file);
                if !missing.is_file() {
                    return Err(StudyError::StoredMissing {
                        dir: dir.clone(),
                        label: label.clone(),
                        missing,
                    });
                }
            }
        }
        let in_place = crate::io::result_dir::canonical_target(&dir)
            == crate::io::result_dir::canonical_target(&o.out);
        if in_place && !o.force {
            let named: Vec<&str> = user.iter().map(|(_, c)| c.name.as_str()).collect();
            let dropped: Vec<String> = stored
                .criteria
                .iter()
                .filter(|c| c.file.is_some() && !named.contains(&c.label.as_str()))
                .map(|c| c.label.clone())
                .collect();
            if !dropped.is_empty() {
                return Err(StudyError::WouldDrop {
                    out: o.out.clone(),
                    labels: dropped,
                });
            }
        }
        Some((dir, stored, in_place))
    } else {
        None
    };
    // The study directory is complete or absent: written into a temporary sibling, renamed
    // into place at the end; an existing one is replaced only with --force, or by an --only
    // run that updates the study stored in it.
    let in_place = source.as_ref().is_some_and(|s| s.2);
    let result_dir =
        crate::io::result_dir::ResultDir::prepare(&o.out, o.force || in_place, "--out")?;
    let work = result_dir.path().to_path_buf();
    for point in scans.iter().flat_map(|s| &s.points) {
        let dir = work.join(SCAN_DIR);
        std::fs::create_dir_all(&dir).map_err(|source| StudyError::Write {
            path: dir.clone(),
            source,
        })?;
        let path = dir.join(format!("{}.toml", point.label));
        let text = toml::to_string(&point.criterion)
            .map_err(|e| StudyError::Command(format!("{}: {e}", path.display())))?;
        std::fs::write(&path, text).map_err(|source| StudyError::Write { path, source })?;
    }
    let mut entries: Vec<Entry> = built_in
        .iter()
        .map(|(label, name, p)| Entry {
            label: label.clone(),
            preset: Some((name, *p)),
            file: None,
            reused: source.is_some(),
        })
        .collect();
    entries.extend(user.iter().map(|(f, c)| Entry {
        label: c.name.clone(),
        preset: None,
        file: Some(f.clone()),
        reused: false,
    }));
    if let Some((dir, _, _)) = &source {
        eprintln!(
            "study one: reusing the built-in criteria's results from {} (settings hash {})",
            dir.display(),
            settings.hash()
        );
        for e in entries.iter().filter(|e| e.reused) {
            copy_dir(&dir.join(&e.label), &work.join(&e.label))?;
        }
        let act = dir.join("anneal_ACT10");
        if act.is_dir() {
            copy_dir(&act, &work.join("anneal_ACT10"))?;
        }
        let md = dir.join("compare.md");
        if let Ok(text) = std::fs::read_to_string(&md) {
            let fixed = text.replace(&dir.display().to_string(), &o.out.display().to_string());
            let to = work.join("compare.md");
            std::fs::write(&to, fixed).map_err(|source| StudyError::Write { path: to, source })?;
        }
    }
    // Start 1 of every criterion solved here: the default guess.
    let first: Vec<SolveJob> = entries
        .iter()
        .filter(|e| !e.reused)
        .map(|e| e.job(o, work.join(&e.label), JobGuess::Default))
        .collect();
    eprintln!(
        "study one: solving {} criteri{} (N = {}, {} start{} each, {} at a time)",
        first.len(),
        if first.len() == 1 { "on" } else { "a" },
        o.nodes,
        o.starts,
        if o.starts == 1 { "" } else { "s" },
        o.workers.at_once()
    );
    let first_runs = run_jobs(&first, &o.workers)?;
    let converged_first: Vec<(String, PathBuf, bool)> = entries
        .iter()
        .map(|e| {
            let dir = work.join(&e.label);
            let converged = first_runs
                .iter()
                .find(|r| r.label == e.label)
                .map(|r| r.summary.converged)
                .unwrap_or_else(|| {
                    crate::io::json::read_json::<SolveSummary>(dir.join("summary.json"))
                        .map(|s| s.converged)
                        .unwrap_or(false)
                });
            (e.label.clone(), dir, converged)
        })
        .collect();
    // Starts 2…K: the built-in criteria start from other built-in criteria's optima only (so
    // that their results do not depend on the user's criteria and can be reused), the user's
    // from any other criterion's.
    let mut plans: BTreeMap<String, Vec<StartPlan>> = BTreeMap::new();
    let mut more = Vec::new();
    for e in entries.iter().filter(|e| !e.reused) {
        let others: Vec<(String, PathBuf)> = converged_first
            .iter()
            .filter(|(l, _, c)| {
                *c && *l != e.label && (e.file.is_some() || built_in_labels.contains(l))
            })
            .map(|(l, d, _)| (l.clone(), d.clone()))
            .collect();
        let plan = plan_starts(&e.label, &others, o.starts, o.seed);
        for p in &plan[1..] {
            let mut job = e.job(
                o,
                folder_in(&work.join(&e.label), &p.folder),
                p.guess.clone(),
            );
            job.label = format!("{} start {} ({})", e.label, p.index, p.description);
            more.push(job);
        }
        plans.insert(e.label.clone(), plan);
    }
    if !more.is_empty() {
        eprintln!(
            "study one: {} more starts ({} at a time)",
            more.len(),
            o.workers.at_once()
        );
        run_jobs(&more, &o.workers)?;
    }
    // Every criterion's starts, its best start's run for the report.
    let mut rows: Vec<Row> = Vec::new();
    for e in &entries {
        let dir = work.join(&e.label);
        let starts_path = dir.join(super::starts::STARTS_FILE);
        let starts: StartsFile = if e.reused {
            crate::io::json::read_json(&starts_path)?
        } else {
            let plan = &plans[&e.label];
            let runs = plan
                .iter()
                .map(|p| load_run(&folder_in(&dir, &p.folder), &e.label))
                .collect::<Result<Vec<_>, _>>()?;
            let f = StartsFile::of(&e.label, plan, &runs, |r| table_average(&r.summary));
            crate::io::json::write_json_pretty(&starts_path, &f)?;
            f
        };
        let run = load_run(&starts.best_dir(&dir), &e.label)?;
        rows.push(Row {
            run,
            starts,
            file: e.file.clone(),
        });
    }
    // Parameter scans: point k starts from point k − 1's optimum (the first from its base
    // criterion's best start), the k-th points of all scans at once.
    let scan_starts = solve_scans(o, &work, &scans, &rows)?;
    // Annealing cross-checks: ACT10 (unless copied from the stored study) and each user
    // criterion.
    let mut cross = Vec::new();
    if o.anneal_evaluations > 0 {
        for (row, e) in rows.iter().zip(&entries) {
            let (criterion, compare_name) = match (&e.file, e.label.as_str()) {
                (Some(f), _) => (f.display().to_string(), format!("compare_{}.md", e.label)),
                (None, "ACT10") => ("ACT".to_string(), "compare.md".to_string()),
                _ => continue,
            };
            let dir = work.join(format!("anneal_{}", e.label));
            if !e.reused {
                eprintln!(
                    "study one: annealing cross-check for {} ({} evaluations per run)",
                    e.label, o.anneal_evaluations
                );
                anneal_and_compare(o, &work, &dir, &criterion, &row.run, &compare_name)?;
            }
            cross.push(cross_check(o, &dir, &e.label, &row.run, &compare_name)?);
        }
    }
    let runs: Vec<StudyRun> = rows.iter().map(|r| r.run.clone()).collect();
    // Report.
    let names: Vec<String> = sys.model.muscles.iter().map(|m| m.name.clone()).collect();
    timing_chart(
        &work.join("excitation_timing.svg"),
        "Study One: activation on/off (right leg) per criterion",
        &names,
        &runs,
    )?;
    activation_chart(
        &work.join("activations.svg"),
        "Study One: right-leg activations per criterion",
        &names,
        &runs,
    )?;
    // The ranked criteria in one set of figures against the reference band (`pedalopt plot`).
    let ranked: Vec<(String, PathBuf)> = rows
        .iter()
        .filter(|r| !r.failed() && (r.file.is_some() || HEADLINE.contains(&r.run.label.as_str())))
        .take(crate::commands::plot::MAX_RESULTS)
        .map(|r| (r.run.label.clone(), r.run.out_dir.clone()))
        .collect();
    let overlay_note = if ranked.is_empty() {
        "No criterion converged, so there are no overlay figures.\n".to_string()
    } else {
        crate::commands::plot::draw_overlay(&ranked, &o.model, &work, "overlay_")
            .map_err(StudyError::Command)?;
        format!(
            "`overlay_kinematics.svg`, `overlay_kinetics.svg` and `overlay_activations.svg` draw the ranked criteria ({}) in one set of figures (right leg) against the reference mean ± SD, one colour and line style each, as `pedalopt plot` does.\n",
            ranked
                .iter()
                .map(|(l, _)| l.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    let mut md = report(
        o,
        &sys.model,
        &settings,
        source.as_ref().map(|s| &s.0),
        &rows,
        &runs,
        &cross,
        &names,
        start.elapsed().as_secs_f64(),
    )?;
    md.push_str("\n## Overlay figures\n\n");
    md.push_str(&overlay_note);
    if !scans.is_empty() {
        md.push_str("\n## Criterion parameter scans\n\n");
        for (scan, starts) in scans.iter().zip(&scan_starts) {
            let summaries = scan
                .points
                .iter()
                .map(|p| {
                    crate::io::json::read_json::<SolveSummary>(
                        work.join(&p.label).join("summary.json"),
                    )
                })
                .collect::<Result<Vec<_>, _>>()?;
            let points: Vec<super::scan::ScannedPoint<'_>> = scan
                .points
                .iter()
                .zip(&summaries)
                .zip(starts)
                .map(|((p, summary), start)| super::scan::ScannedPoint {
                    value: p.value,
                    label: &p.label,
                    summary,
                    start: start.clone(),
                })
                .collect();
            let chart = format!("scan_{}_{}.svg", scan.base, scan.spec.parameter.name());
            super::scan::chart(&work.join(&chart), scan, &points)?;
            md.push_str(&super::scan::section(scan, &points, &chart));
        }
    }
    std::fs::write(work.join("report.md"), md).map_err(StudyError::WriteReport)?;
    let manifest = StudyManifest {
        format_version: 1,
        model_path: crate::io::result_dir::absolute(&o.model)
            .display()
            .to_string(),
        settings_hash: settings.hash(),
        settings,
        criteria: entries
            .iter()
            .map(|e| {
                Ok(ManifestCriterion {
                    label: e.label.clone(),
                    file: e
                        .file
                        .as_ref()
                        .map(|f| crate::io::result_dir::absolute(f).display().to_string()),
                    file_hash: e
                        .file
                        .as_ref()
                        .map(|f| crate::io::result_dir::hash_file(f))
                        .transpose()?,
                    max_iter: e.max_iter(o),
                    reused_from: source
                        .as_ref()
                        .filter(|_| e.reused)
                        .map(|s| crate::io::result_dir::absolute(&s.0).display().to_string()),
                })
            })
            .chain(scans.iter().flat_map(|s| &s.points).map(|p| {
                let file = work.join(SCAN_DIR).join(format!("{}.toml", p.label));
                Ok(ManifestCriterion {
                    label: p.label.clone(),
                    file: Some(
                        crate::io::result_dir::absolute(&o.out)
                            .join(SCAN_DIR)
                            .join(format!("{}.toml", p.label))
                            .display()
                            .to_string(),
                    ),
                    file_hash: Some(crate::io::result_dir::hash_file(&file)?),
                    max_iter: o.criterion_max_iter,
                    reused_from: None,
                })
            }))
            .collect::<Result<Vec<_>, StudyError>>()?,
    };
    crate::io::json::write_json_pretty(work.join(MANIFEST_FILE), &manifest)?;
    result_dir.commit()?;
    println!(
        "study one finished in {:.0} s; report {}",
        start.elapsed().as_secs_f64(),
        o.out.join("report.md").display()
    );
    Ok(if rows.iter().all(|r| r.run.summary.converged) {
        0
    } else {
        1
    })
}

/// Anneal `criterion` into `dir` and compare its optimum with the collocation optimum `run`
/// (re-simulated by `pedalopt compare`, into `work/compare_name`).
fn anneal_and_compare(
    o: &StudyOneOptions,
    work: &Path,
    dir: &Path,
    criterion: &str,
    run: &StudyRun,
    compare_name: &str,
) -> Result<(), StudyError> {
    let args = crate::commands::anneal::AnnealArgs {
        model: o.model.clone(),
        criterion: criterion.to_string(),
        exponent: None,
        seed: o.seed,
        budget: Some(o.anneal_evaluations.to_string()),
        config: None,
        start: None,
        resume: None,
        out: dir.to_path_buf(),
        reference: None,
        threads: None,
        quiet: true,
        force: false,
    };
    crate::commands::anneal::run(&args).map_err(StudyError::Command)?;
    let md = work.join(compare_name);
    let cargs = crate::commands::compare::CompareArgs {
        a: run.out_dir.clone(),
        b: dir.to_path_buf(),
        criterion: Some(criterion.to_string()),
        exponent: None,
        model: Some(o.model.clone()),
        out: Some(md.clone()),
        refine: false,
        nodes: o.nodes,
        reference: None,
        force: false,
    };
    if let Err(e) = crate::commands::compare::run(&cargs) {
        let text = format!("# compare failed\n\n{e}\n");
        std::fs::write(&md, text).map_err(|source| StudyError::Write {
            path: md.clone(),
            source,
        })?;
    }
    // compare.md names the directories as they were while the study was written; name
    // them where they will be.
    if let Ok(text) = std::fs::read_to_string(&md) {
        let fixed = text.replace(&work.display().to_string(), &o.out.display().to_string());
        std::fs::write(&md, fixed).map_err(|source| StudyError::Write {
            path: md.clone(),
            source,
        })?;
    }
    Ok(())
}

/// The annealing cross-check of one criterion, read from its files.
struct CrossCheck {
    label: String,
    note: String,
    cells: Vec<String>,
}

fn cross_check(
    o: &StudyOneOptions,
    dir: &Path,
    label: &str,
    run: &StudyRun,
    compare_name: &str,
) -> Result<CrossCheck, StudyError> {
    let a: SolveSummary = crate::io::json::read_json(dir.join("summary.json"))?;
    let t: serde_json::Value = crate::io::json::read_json(dir.join("timing.json"))?;
    let r: serde_json::Value = crate::io::json::read_json(dir.join("anneal.json"))?;
    let met = r["task_met"].as_bool() == Some(true);
    let c = &run.summary;
    let mut note = String::new();
    let _ = writeln!(
        note,
        "{label}: annealing (forward shooting of block excitations, seed protocol: 4 guesses × 2 runs + 2 refinement runs, {} evaluations per run, seed {}) reached {label} = {:.5e} in {:.0} s ({}); collocation reached {:.5e} in {:.1} s ({} iterations, {}). Collocation's value is {} annealing's. `{compare_name}` re-simulates both with the same forward simulator and metrics; the annealing result is in `anneal_{label}/`.\n",
        o.anneal_evaluations,
        o.seed,
        a.objective,
        t["protocol_seconds"].as_f64().unwrap_or(f64::NAN),
        if met {
            "task met"
        } else {
            "task NOT met, see its anneal.json"
        },
        c.objective,
        c.solve_seconds.unwrap_or(f64::NAN),
        c.iterations,
        c.status,
        if c.objective <= a.objective {
            "at or below"
        } else {
            "ABOVE"
        }
    );
    let ch = |s: &SolveSummary, k: &str| opt(s.rmsd_sd_units.get(k).copied(), 2);
    let cells = vec![
        label.to_string(),
        if c.converged {
            format!("{:.5e}", c.objective)
        } else {
            format!("{:.5e} (**NOT CONVERGED**: {})", c.objective, c.status)
        },
        format!("{:.5e}", a.objective),
        if met { "yes".into() } else { "**no**".into() },
        format!("{} / {}", ch(c, "crank_torque"), ch(&a, "crank_torque")),
        format!(
            "{} / {}",
            ch(c, "pedal_angle_deg"),
            ch(&a, "pedal_angle_deg")
        ),
        format!("{:.1} / {:.1}", c.metabolic_power_w, a.metabolic_power_w),
        format!("`{compare_name}`"),
    ];
    Ok(CrossCheck {
        label: label.to_string(),
        note,
        cells,
    })
}

/// The command line that made the study (for the report).
fn command_line(o: &StudyOneOptions) -> String {
    let mut c = format!("pedalopt study one --out {}", o.out.display());
    // Options at their command-line defaults (N = 50, 150 annealing evaluations, seed 1) are
    // left out.
    if o.nodes != 50 {
        let _ = write!(c, " --nodes {}", o.nodes);
    }
    if o.anneal_evaluations != 150 {
        let _ = write!(c, " --anneal-evaluations {}", o.anneal_evaluations);
    }
    if o.seed != 1 {
        let _ = write!(c, " --seed {}", o.seed);
    }
    if o.legacy_solver {
        c.push_str(" --legacy-solver");
    }
    for f in &o.criteria {
        let _ = write!(c, " --criterion {}", f.display());
    }
    if o.starts != 1 {
        let _ = write!(c, " --starts {}", o.starts);
    }
    if o.only {
        c.push_str(" --only");
    }
    if let Some(r) = &o.reuse {
        let _ = write!(c, " --reuse {}", r.display());
    }
    if o.criterion_max_iter != STUDY_MAX_ITER {
        let _ = write!(c, " --criterion-max-iter {}", o.criterion_max_iter);
    }
    for s in &o.scans {
        let _ = write!(c, " --scan {}", s.text);
    }
    c
}

/// A criterion's cell: its label, and the file of a user criterion.
fn label_cell(r: &Row) -> String {
    match &r.file {
        Some(f) => format!("{} (file {})", r.run.label, f.display()),
        None => r.run.label.clone(),
    }
}

/// Why a criterion failed: the statuses of its starts.
fn failure(r: &Row) -> String {
    let mut statuses: Vec<&str> = Vec::new();
    for s in &r.starts.starts {
        if !statuses.contains(&s.status.as_str()) {
            statuses.push(&s.status);
        }
    }
    format!(
        "**FAILED**: no start converged (Ipopt: {})",
        statuses.join(", ")
    )
}

/// The folder of a criterion's best start, relative to the study directory.
fn best_folder(r: &Row) -> String {
    let f = &r.starts.best_start().folder;
    if f == "." {
        format!("{}/", r.run.label)
    } else {
        format!("{}/{f}/", r.run.label)
    }
}

fn spread_cell(s: Option<super::starts::Spread>, digits: usize, exp: bool) -> String {
    match s {
        None => "–".into(),
        Some(s) if exp => format!("{:.5e} – {:.5e}", s.min, s.max),
        Some(s) => format!("{:.digits$} – {:.digits$}", s.min, s.max),
    }
}

#[allow(clippy::too_many_arguments)]
fn report(
    o: &StudyOneOptions,
    model: &crate::model::Model,
    settings: &StudySettings,
    source: Option<&PathBuf>,
    rows: &[Row],
    runs: &[StudyRun],
    cross: &[CrossCheck],
    names: &[String],
    elapsed: f64,
) -> Result<String, StudyError> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Study One: criteria for submaximal pedaling (model `{}`, {} rpm, {} W)\n",
        model.name, model.task.cadence_rpm, model.task.power_w
    );
    let _ = writeln!(
        md,
        "Produced by `{}` ({}), Hermite–Simpson collocation with N = {} mesh intervals, Ipopt tol {:e}, {} start{} per criterion (seed {}). Wall time of the whole study: {:.0} s.\n",
        command_line(o),
        crate::commands::tool_version(),
        o.nodes,
        settings.tol,
        o.starts,
        if o.starts == 1 { "" } else { "s" },
        o.seed,
        elapsed
    );
    if let Some(dir) = source {
        let _ = writeln!(
            md,
            "The built-in criteria's results (their folders, `anneal_ACT10/` and `compare.md`) are copied unchanged from the study in {}, made with the same model, mesh and settings (`study.json`, settings hash {}); only the user's criteria were solved in this run.\n",
            dir.display(),
            settings.hash()
        );
    }
    if !o.criteria.is_empty() && o.criterion_max_iter != STUDY_MAX_ITER {
        let _ = writeln!(
            md,
            "The user's criteria were solved with an Ipopt iteration limit of {} (the built-in criteria's: {STUDY_MAX_ITER}).\n",
            o.criterion_max_iter
        );
    }
    let _ = writeln!(
        md,
        "Reference: Park & Caldwell pedal forces and pedal angle (15 recreational cyclists; the seed used Marsh, Martin & Sanderson 2000, which is not available) — crank torque derived from the forces, joint moments derived by inverse dynamics through this model (see `reference_channels.md` from `pedalopt reference`). RMSD is in units of the between-subject SD at each crank angle, both legs at their own crank angles.\n"
    );
    // The seed's values and its acceptance rule: data/seed/results.toml (src/studies/seed.rs).
    let seed_file = super::seed::results()?;
    let acceptance_sd = seed_file.study_one.acceptance_sd.value;
    let seed_by: BTreeMap<&str, &super::seed::CriterionSeed> = seed_file
        .study_one
        .criteria
        .iter()
        .map(|r| (r.criterion.as_str(), r))
        .collect();
    // Ranking.
    let _ = writeln!(
        md,
        "## Ranking: the seed's six headline criteria{}\n",
        if o.criteria.is_empty() {
            ""
        } else {
            " and the user's"
        }
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "rank",
            "criterion",
            "average RMSD [SD]",
            "accepted (average ≤ 2 SD)",
            "metabolic power [W]",
            "starts converged",
            "objective over the converged starts",
            "average RMSD over the converged starts",
            "several local optima",
            "result"
        ])
    );
    let mut ranked: Vec<&Row> = rows
        .iter()
        .filter(|r| r.file.is_some() || HEADLINE.contains(&r.run.label.as_str()))
        .collect();
    ranked.sort_by(|a, b| {
        a.failed()
            .cmp(&b.failed())
            .then(table_average(&a.run.summary).total_cmp(&table_average(&b.run.summary)))
    });
    for (k, r) in ranked.iter().enumerate() {
        let s = &r.run.summary;
        let avg = table_average(s);
        let optima = if r.starts.other_optima.is_empty() {
            if r.starts.converged() > 1 {
                "no".to_string()
            } else {
                "– (one converged start)".to_string()
            }
        } else {
            format!(
                "**yes**: best start {}, other optima at start{} {}",
                r.starts.best,
                if r.starts.other_optima.len() == 1 {
                    ""
                } else {
                    "s"
                },
                r.starts
                    .other_optima
                    .iter()
                    .map(|i| i.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let cells = if r.failed() {
            vec![
                "–".into(),
                label_cell(r),
                failure(r),
                "–".into(),
                "–".into(),
                format!("0 of {}", r.starts.starts.len()),
                "–".into(),
                "–".into(),
                "–".into(),
                best_folder(r),
            ]
        } else {
            vec![
                (k + 1).to_string(),
                label_cell(r),
                format!("{avg:.3}"),
                if avg <= acceptance_sd { "yes" } else { "no" }.into(),
                format!("{:.1}", s.metabolic_power_w),
                format!("{} of {}", r.starts.converged(), r.starts.starts.len()),
                spread_cell(r.starts.spread(|s| s.objective), 0, true),
                spread_cell(r.starts.spread(|s| s.average_rmsd), 3, false),
                optima,
                best_folder(r),
            ]
        };
        let _ = writeln!(md, "{}", row(&cells));
    }
    let _ = writeln!(
        md,
        "\nRanked by the average RMSD of the five channels of the table below (crank torque, pedal angle, hip, knee, ankle), criteria with no converged start last. Each criterion's row is its best start: the lowest objective among its converged starts (`starts.json` in its folder lists every start). Two converged starts whose objectives differ by more than {:e} of the best objective found different local optima (Ipopt stops at tol {:e}, so runs to the same optimum agree far more closely). Start 1 is the default guess through the mesh sequence {}; further starts alternate between another criterion's optimum (the built-in criteria start only from other built-in criteria's optima, the user's from any) and the default guess with each muscle's activation and excitation scaled by its own random factor in [{:.2}, {:.2}] (seeded), each one cold solve on the final mesh.\n",
        settings.local_optima_rel_tol,
        settings.tol,
        if settings.mesh_sequence.is_empty() {
            format!("(none at N = {})", settings.nodes)
        } else {
            format!("{:?}", settings.mesh_sequence)
        },
        (-settings.perturbation_scale).exp(),
        settings.perturbation_scale.exp()
    );
    if o.legacy_solver {
        let _ = writeln!(
            md,
            "Solved with the solver settings of pedalopt before 2026-12-15 (`--legacy-solver`: tolerance {:e}, MUMPS AMF ordering, one cold solve per criterion on the final mesh), for measuring today's speed-up side by side.\n",
            settings.tol
        );
    }
    let _ = writeln!(
        md,
        "## RMSD against the reference and metabolic power (seed Table 6.2 form)\n"
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "criterion",
            "crank torque",
            "pedal angle",
            "hip",
            "knee",
            "ankle",
            "average RMSD",
            &format!(
                "accepted (seed's rule: average ≤ {acceptance_sd} SD); channels > {acceptance_sd} SD"
            ),
            "metabolic power [W]",
            "seed average RMSD",
            "seed metabolic [W]",
            "Δ average (ours − seed)"
        ])
    );
    for r in rows {
        let s = &r.run.summary;
        if r.failed() {
            let mut cells = vec![label_cell(r), failure(r)];
            cells.extend((0..10).map(|_| "–".to_string()));
            let _ = writeln!(md, "{}", row(&cells));
            continue;
        }
        let vals: Vec<f64> = TABLE_CHANNELS
            .iter()
            .map(|(k, _)| s.rmsd_sd_units.get(*k).copied().unwrap_or(f64::NAN))
            .collect();
        let avg = table_average(s);
        let seed = seed_by.get(r.run.label.as_str());
        let mut cells = vec![label_cell(r)];
        for (i, v) in vals.iter().enumerate() {
            let sv = seed.and_then(|sr| sr.channels()[i]).map(|q| q.value);
            cells.push(match sv {
                Some(x) => format!("{v:.2} (seed {x:.2})"),
                None => format!("{v:.2}"),
            });
        }
        cells.push(format!("{avg:.3}"));
        let above: Vec<&str> = TABLE_CHANNELS
            .iter()
            .zip(&vals)
            .filter(|(_, v)| **v > acceptance_sd)
            .map(|((_, name), _)| *name)
            .collect();
        cells.push(format!(
            "{}; {}",
            if avg <= acceptance_sd { "yes" } else { "no" },
            if above.is_empty() {
                "none".to_string()
            } else {
                above.join(", ")
            }
        ));
        cells.push(format!("{:.1}", s.metabolic_power_w));
        cells.push(
            seed.map(|sr| format!("{:.3}", sr.average_rmsd.value))
                .unwrap_or("–".into()),
        );
        cells.push(opt(
            seed.and_then(|sr| sr.metabolic_power_w.as_ref().map(|q| q.value)),
            1,
        ));
        cells.push(
            seed.map(|sr| format!("{:+.3}", avg - sr.average_rmsd.value))
                .unwrap_or("–".into()),
        );
        let _ = writeln!(md, "{}", row(&cells));
    }
    let _ = writeln!(
        md,
        "\nThe seed reports STRESS and ACT with p = 10 as its headline rows (p = 2, 3 were also tried); SMOOTH ENERGY and ENERGY per-channel values are not in the text we have. Acceptance as in the seed (Ch. 6, Methods): a criterion is acceptable if its average RMSD is within {acceptance_sd} SD of the experimental data; the channels above {acceptance_sd} SD are listed beside it.\n"
    );
    let _ = writeln!(md, "## Spread over starts\n");
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "criterion",
            "start",
            "from",
            "status",
            "objective",
            "above the best (relative)",
            "average RMSD [SD]",
            "metabolic power [W]",
            "iterations",
            "result"
        ])
    );
    for r in rows {
        let best = r.starts.best_start().objective;
        for s in &r.starts.starts {
            let verdict = if s.index == r.starts.best && s.converged {
                " (best)".to_string()
            } else if r.starts.other_optima.contains(&s.index) {
                " (another local optimum)".to_string()
            } else {
                String::new()
            };
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    r.run.label.clone(),
                    format!("{}{verdict}", s.index),
                    s.start.clone(),
                    if s.converged {
                        s.status.clone()
                    } else {
                        format!("**NOT CONVERGED: {}**", s.status)
                    },
                    format!("{:.5e}", s.objective),
                    if s.converged {
                        format!("{:.2e}", (s.objective - best) / best.abs().max(1e-12))
                    } else {
                        "–".into()
                    },
                    format!("{:.3}", s.average_rmsd),
                    format!("{:.1}", s.metabolic_power_w),
                    s.iterations.to_string(),
                    if s.folder == "." {
                        format!("{}/", r.run.label)
                    } else {
                        format!("{}/{}/", r.run.label, s.folder)
                    },
                ])
            );
        }
    }
    measured_metabolic_section(&mut md, runs, seed_file);
    let _ = writeln!(md, "\n## Convergence (each criterion's best start)\n");
    convergence_section(&mut md, runs);
    let _ = writeln!(
        md,
        "\n## Activation magnitudes (peak activation per muscle, right leg)\n"
    );
    let mut cells = vec!["criterion".to_string()];
    cells.extend(names.iter().cloned());
    let hdr: Vec<&str> = cells.iter().map(String::as_str).collect();
    let _ = writeln!(md, "{}", header(&hdr));
    for r in runs {
        let mut c = vec![r.label.clone()];
        for n in names {
            let m = r.summary.revolution.muscles.get(&format!("{n}_r"));
            c.push(
                m.map(|m| format!("{:.2}", m.peak_activation))
                    .unwrap_or("–".into()),
            );
        }
        let _ = writeln!(md, "{}", row(&c));
    }
    let _ = writeln!(
        md,
        "\nOn/off timing (activation ≥ {}): `excitation_timing.svg`; activation time courses: `activations.svg`; each criterion's full outputs in its folder.\n",
        crate::analysis::ACTIVE_THRESHOLD
    );
    let _ = writeln!(
        md,
        "## Annealing cross-check (ACT, p = 10{})\n",
        if o.criteria.is_empty() {
            ""
        } else {
            ", and the user's criteria"
        }
    );
    if cross.is_empty() {
        let _ = writeln!(md, "Skipped (`--anneal-evaluations 0`).");
    } else {
        let _ = writeln!(
            md,
            "{}",
            header(&[
                "criterion",
                "collocation objective",
                "annealing objective",
                "annealing meets the task",
                "crank torque RMSD (collocation / annealing)",
                "pedal angle RMSD (collocation / annealing)",
                "metabolic power [W] (collocation / annealing)",
                "both re-simulated"
            ])
        );
        for c in cross {
            let _ = writeln!(md, "{}", row(&c.cells));
        }
        md.push('\n');
        for c in cross {
            let _ = c.label.len();
            md.push_str(&c.note);
        }
    }
    let _ = writeln!(md, "\n## Differences from the seed, stated\n");
    let _ = writeln!(
        md,
        "- The model (`{}`: {}) is rebuilt from public sources, not the seed's missing Appendix A: its muscle parameters, paths (fitted polynomials), segment data, passive moments and the ergometer differ from the seed's. Every parameter's source is in the model file, the equations and deviations in docs/MODEL.md.",
        model.name, model.description
    );
    let _ = writeln!(
        md,
        "- The reference data differ (Park & Caldwell instead of Marsh et al. 2000); the joint-moment channels are our own inverse dynamics of those data, with SDs propagated under an independence assumption, so the hip/knee/ankle RMSDs are not measured quantities in the seed's sense."
    );
    let _ = writeln!(
        md,
        "- The seed's TRACKING also tracked joint moments; ours tracks pedal forces, pedal angle and crank torque (the moments are derived from the same data)."
    );
    let _ = writeln!(
        md,
        "- The seed optimised block excitations by simulated annealing; collocation optimises continuous excitations, which can reach lower criterion values."
    );
    Ok(md)
}

/// Output folder of a criterion's run.
pub fn run_dir(out: &Path, label: &str) -> PathBuf {
    out.join(label)
}
