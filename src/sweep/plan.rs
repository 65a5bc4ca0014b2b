//! The sweep plan file: its schema, the axes and their values, and the jobs it expands to.
//!
//! ```toml
//! format_version = 1
//! name = "cadence"                        # optional; default: the file's stem
//! description = "ACT10 and ENERGY from 50 to 110 rpm"
//! model = "standard"                    # a shipped model (models/standard.toml), or a
//!                                         # path to a model file relative to this plan
//! criteria = ["ACT10", "ENERGY"]          # preset labels, or criterion TOML files
//! nodes = 50                              # collocation intervals (default 50)
//! starts = 3                              # starts per point and criterion (default 1)
//! seed = 1                                # seed of the perturbed starts (default 1)
//! max_iter = 3000                         # Ipopt's limit per mesh stage (default 3000)
//!
//! [axes]
//! "task.cadence_rpm" = { from = 50, to = 110, step = 10 }
//! # "geometry.hip_to_crank_distance" = [0.70, 0.725, 0.75]
//! # "muscle.GAST.max_isometric_force" = { scale = [0.8, 1.0, 1.2] }
//! ```
//!
//! An axis names a numeric field of the model file by its TOML path (`muscle.<NAME>.<field>`
//! picks the `[[muscle]]` of that name; both legs share it). Its values are a list, a range
//! `{ from, to, step }` (both ends included; `to` must be reached in whole steps), or
//! `{ scale = [...] }` (multiples of the base model's value). Axes may be written as quoted
//! keys or as dotted keys; they keep the file's order.
//!
//! **Points** are the Cartesian product of the axes' values, the first axis varying slowest.
//! A plan without axes has one point, the base model. **Jobs** are point × criterion × start,
//! in that nesting: job `k` of the plan is always the same solve (the Slurm array index),
//! and its id `p<point>-<criterion>-s<start>` names its result directory.
//!
//! **Starts**: start 1 is the default guess through the default mesh sequence (as `pedalopt
//! solve`); start `s ≥ 2` is the default guess with each muscle's activation and excitation
//! scaled by its own random factor (`studies::starts::perturbed_guess`), seeded by the plan's
//! seed, the criterion and `s` (the same perturbation at every point), one cold solve on the
//! final mesh. Every job is independent of every other: no job starts from another's
//! optimum, so the local pool and a Slurm array run the same solves. (Starting a point from
//! its neighbour's optimum was measured against the default start and not adopted: see
//! `docs/SWEEPS.md`.)

use super::SweepError;
use crate::criteria::CriterionConfig;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The plan format this version reads.
pub const PLAN_FORMAT_VERSION: u32 = 1;

/// Upper bound on a plan's jobs (a typo such as `step = 0.0001` would otherwise plan
/// millions of solves).
pub const MAX_JOBS: usize = 100_000;

/// The plan file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanFile {
    format_version: u32,
    name: Option<String>,
    #[serde(default)]
    description: String,
    model: PathBuf,
    criteria: Vec<String>,
    nodes: Option<usize>,
    starts: Option<usize>,
    seed: Option<u64>,
    max_iter: Option<u32>,
    #[serde(default)]
    axes: toml::Table,
}

/// How an axis's values were given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisValues {
    /// The model field takes these values.
    Values(Vec<f64>),
    /// The model field takes the base value times each factor.
    Scale(Vec<f64>),
}

/// One axis: a model-file field and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// TOML path in the model file, e.g. `task.cadence_rpm`, `muscle.GAST.max_isometric_force`.
    pub field: String,
    pub values: AxisValues,
}

impl Axis {
    /// The column name of the axis in tables (its field path).
    pub fn label(&self) -> &str {
        &self.field
    }
}

/// One criterion of the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanCriterion {
    /// As written in the plan (`ACT10`, `ENERGY`, or a file path); in job ids, file names
    /// reduced to their stem.
    pub label: String,
    /// Preset name and exponent, or `None` for a criterion file.
    pub preset: Option<(String, Option<f64>)>,
    /// The criterion file (absolute), for a file criterion.
    pub file: Option<PathBuf>,
}

impl PlanCriterion {
    /// The label in job ids (letters, digits, `-`, `_`, `.` only).
    pub fn tag(&self) -> String {
        let base = match &self.file {
            Some(f) => f
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "criterion".into()),
            None => self.label.clone(),
        };
        base.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }

    /// The criterion this plan entry solves.
    pub fn config(&self) -> Result<CriterionConfig, String> {
        match (&self.preset, &self.file) {
            (Some((name, p)), _) => CriterionConfig::preset(name, *p).map_err(|e| e.to_string()),
            (None, Some(f)) => CriterionConfig::load(f).map_err(|e| e.to_string()),
            (None, None) => Err(format!("criterion {}: neither preset nor file", self.label)),
        }
    }
}

/// A parsed and checked plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub name: String,
    pub description: String,
    /// The plan file (absolute).
    pub path: PathBuf,
    /// [`crate::hash::hash_bytes`] of the plan file's text.
    pub hash: String,
    /// The base model file (absolute).
    pub model: PathBuf,
    pub criteria: Vec<PlanCriterion>,
    pub nodes: usize,
    pub starts: usize,
    pub seed: u64,
    pub max_iter: u32,
    pub axes: Vec<Axis>,
}

/// One point of the grid: a value per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// 0-based, in the plan's order.
    pub index: usize,
    /// `p000`, `p001`, …
    pub id: String,
    /// Per axis: the factor (scale axes) or the value given (value axes).
    pub given: Vec<f64>,
}

/// One solve of the plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// 0-based position in the plan (the Slurm array index).
    pub index: usize,
    /// `p003-ACT10-s1`: its result directory under `jobs/`.
    pub id: String,
    pub point: usize,
    pub criterion: usize,
    /// 1-based.
    pub start: usize,
}

impl Plan {
    /// Read and check a plan file.
    pub fn load(path: &Path) -> Result<Plan, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::ReadPlan {
            path: path.to_path_buf(),
            source,
        })?;
        let abs = crate::paths::absolute(path);
        Self::from_str(&text, &abs)
    }

    /// Parse and check plan text; `path` is the plan file (relative paths in it are taken
    /// from its directory).
    pub fn from_str(text: &str, path: &Path) -> Result<Plan, SweepError> {
        let bad = |message: String| SweepError::Plan {
            path: path.to_path_buf(),
            message,
        };
        let file: PlanFile = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        if file.format_version != PLAN_FORMAT_VERSION {
            return Err(bad(format!(
                "format_version = {}: this pedalopt reads plan format {PLAN_FORMAT_VERSION}",
                file.format_version
            )));
        }
        let dir = path.parent().unwrap_or(Path::new("."));
        // Relative paths are the plan's directory's; `crate::paths::absolute` makes an
        // existing file's path canonical (no `..` in reports).
        let resolve = |p: &Path| -> PathBuf { crate::paths::absolute(&dir.join(p)) };
        let model = match shipped_model_name(&file.model) {
            Some(name) => crate::paths::shipped(&format!("models/{name}.toml"), "model")
                .map_err(|e| {
                    bad(format!(
                        "model = {name:?} names a shipped model (models/{name}.toml of this pedalopt): {e}"
                    ))
                })?,
            None => resolve(&file.model),
        };
        if !model.is_file() {
            return Err(bad(format!(
                "model = {:?}: no such file ({})",
                file.model.display().to_string(),
                model.display()
            )));
        }
        if file.criteria.is_empty() {
            return Err(bad(
                "criteria is empty: name at least one (e.g. [\"ACT10\"])".into(),
            ));
        }
        let mut criteria: Vec<PlanCriterion> = Vec::new();
        for label in &file.criteria {
            let c = if label.ends_with(".toml") {
                let f = resolve(Path::new(label));
                let c = PlanCriterion {
                    label: label.clone(),
                    preset: None,
                    file: Some(f),
                };
                c.config()
                    .map_err(|e| bad(format!("criteria: {label:?}: {e}")))?;
                c
            } else {
                let preset = crate::commands::compare::preset_from_label(label).ok_or_else(|| {
                    bad(format!(
                        "criteria: {label:?} is neither a preset (TRACKING, STRESS10, ACT10, ENERGY, SMOOTH-ENERGY, FDOT; STRESS and ACT with any exponent) nor a criterion file (*.toml)"
                    ))
                })?;
                let c = PlanCriterion {
                    label: label.clone(),
                    preset: Some(preset),
                    file: None,
                };
                c.config()
                    .map_err(|e| bad(format!("criteria: {label:?}: {e}")))?;
                c
            };
            if criteria.iter().any(|o| o.tag() == c.tag()) {
                return Err(bad(format!(
                    "criteria: {label:?} is given twice (or two files share the stem {:?})",
                    c.tag()
                )));
            }
            criteria.push(c);
        }
        let nodes = file.nodes.unwrap_or(50);
        crate::commands::solve::check_nodes(nodes, false)
            .map_err(|e| bad(format!("nodes: {e}")))?;
        let starts = file.starts.unwrap_or(1);
        if starts == 0 {
            return Err(bad("starts = 0: give at least 1".into()));
        }
        let max_iter = file
            .max_iter
            .unwrap_or(crate::studies::report::STUDY_MAX_ITER);
        if max_iter == 0 {
            return Err(bad("max_iter = 0: give at least 1".into()));
        }
        let axes = parse_axes(text, &file.axes).map_err(bad)?;
        let name = file.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into())
        });
        let plan = Plan {
            name,
            description: file.description.clone(),
            path: path.to_path_buf(),
            hash: crate::hash::hash_bytes(text.as_bytes()),
            model,
            criteria,
            nodes,
            starts,
            seed: file.seed.unwrap_or(1),
            max_iter,
            axes,
        };
        let jobs = plan.point_count() * plan.criteria.len() * plan.starts;
        if jobs > MAX_JOBS {
            return Err(bad(format!(
                "{jobs} jobs ({} points × {} criteria × {} starts): more than {MAX_JOBS}; check the axes' steps",
                plan.point_count(),
                plan.criteria.len(),
                plan.starts
            )));
        }
        Ok(plan)
    }

    /// Number of grid points (1 without axes).
    pub fn point_count(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Every point, the first axis varying slowest.
    pub fn points(&self) -> Vec<Point> {
        let n = self.point_count();
        (0..n)
            .map(|index| {
                let mut rest = index;
                let mut given = vec![0.0; self.axes.len()];
                for (k, axis) in self.axes.iter().enumerate().rev() {
                    let len = axis.values.len();
                    given[k] = axis.values.list()[rest % len];
                    rest /= len;
                }
                Point {
                    index,
                    id: format!("p{index:03}"),
                    given,
                }
            })
            .collect()
    }

    /// Every job: point × criterion × start, in that nesting.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for p in 0..self.point_count() {
            for (c, crit) in self.criteria.iter().enumerate() {
                for s in 1..=self.starts {
                    jobs.push(Job {
                        index: jobs.len(),
                        id: format!("p{p:03}-{}-s{s}", crit.tag()),
                        point: p,
                        criterion: c,
                        start: s,
                    });
                }
            }
        }
        jobs
    }
}

impl AxisValues {
    fn list(&self) -> &[f64] {
        match self {
            AxisValues::Values(v) | AxisValues::Scale(v) => v,
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.list().len()
    }

    /// Whether there are none (never, for a checked plan).
    pub fn is_empty(&self) -> bool {
        self.list().is_empty()
    }
}

/// A plan's `model` that is a bare name (no directory, no extension), e.g. `standard`: a model
/// shipped with pedalopt, `models/<name>.toml` of its repository (`crate::paths::shipped`), so
/// that a plan works wherever it is copied to.
fn shipped_model_name(model: &Path) -> Option<String> {
    let s = model.to_str()?;
    (!s.is_empty() && model.extension().is_none() && model.components().count() == 1)
        .then(|| s.to_string())
}

/// The axes in the file's order: the leaves of the `[axes]` table (a list, or a table with
/// `from`/`to`/`step`, `values` or `scale`), their paths joined with dots.
fn parse_axes(text: &str, axes: &toml::Table) -> Result<Vec<Axis>, String> {
    let mut leaves = Vec::new();
    collect_leaves(axes, String::new(), &mut leaves)?;
    // The file's order, from toml_edit (the serde table may be sorted).
    let order = document_order(text);
    leaves.sort_by_key(|(field, _)| order.iter().position(|o| o == field).unwrap_or(usize::MAX));
    let mut out = Vec::new();
    for (field, value) in leaves {
        let values = axis_values(&field, &value)?;
        out.push(Axis { field, values });
    }
    Ok(out)
}

fn is_leaf(v: &toml::Value) -> bool {
    match v {
        toml::Value::Array(_) => true,
        toml::Value::Table(t) => ["from", "to", "step", "scale", "values"]
            .iter()
            .any(|k| t.contains_key(*k)),
        _ => true,
    }
}

fn collect_leaves(
    t: &toml::Table,
    prefix: String,
    out: &mut Vec<(String, toml::Value)>,
) -> Result<(), String> {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) if !is_leaf(v) => collect_leaves(inner, path, out)?,
            _ => out.push((path, v.clone())),
        }
    }
    Ok(())
}

/// Dotted paths of the `[axes]` leaves in the order they are written.
fn document_order(text: &str) -> Vec<String> {
    let Ok(doc) = text.parse::<toml_edit::DocumentMut>() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if let Some(axes) = doc.get("axes").and_then(|i| i.as_table_like()) {
        walk_order(axes, String::new(), &mut out);
    }
    out
}

fn walk_order(t: &dyn toml_edit::TableLike, prefix: String, out: &mut Vec<String>) {
    for (k, item) in t.iter() {
        let path = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        let leaf = match item.as_table_like() {
            Some(inner) => ["from", "to", "step", "scale", "values"]
                .iter()
                .any(|key| inner.contains_key(key)),
            None => true,
        };
        match item.as_table_like() {
            Some(inner) if !leaf => walk_order(inner, path, out),
            _ => out.push(path),
        }
    }
}

fn number(field: &str, what: &str, v: &toml::Value) -> Result<f64, String> {
    let x = match v {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        other => {
            return Err(format!(
                "axes.{field}: {what} must be a number, not {}",
                other.type_str()
            ));
        }
    };
    if !x.is_finite() {
        return Err(format!("axes.{field}: {what} must be finite, not {x}"));
    }
    Ok(x)
}

fn numbers(field: &str, what: &str, v: &toml::Value) -> Result<Vec<f64>, String> {
    let toml::Value::Array(a) = v else {
        return Err(format!(
            "axes.{field}: {what} must be a list of numbers, not {}",
            v.type_str()
        ));
    };
    if a.is_empty() {
        return Err(format!("axes.{field}: {what} is empty"));
    }
    let xs = a
        .iter()
        .enumerate()
        .map(|(i, x)| number(field, &format!("{what}[{i}]"), x))
        .collect::<Result<Vec<_>, _>>()?;
    for (i, x) in xs.iter().enumerate() {
        if xs[..i].contains(x) {
            return Err(format!("axes.{field}: {what} holds {x} twice"));
        }
    }
    Ok(xs)
}

fn axis_values(field: &str, v: &toml::Value) -> Result<AxisValues, String> {
    match v {
        toml::Value::Array(_) => Ok(AxisValues::Values(numbers(field, "the values", v)?)),
        toml::Value::Table(t) => {
            let keys: Vec<&str> = t.keys().map(|k| k.as_str()).collect();
            let allowed: &[&str] = if t.contains_key("scale") {
                &["scale"]
            } else if t.contains_key("values") {
                &["values"]
            } else {
                &["from", "to", "step"]
            };
            if let Some(k) = keys.iter().find(|k| !allowed.contains(k)) {
                return Err(format!(
                    "axes.{field}: unknown key {k:?} here (give a list, {{ from, to, step }}, {{ values = [...] }} or {{ scale = [...] }})"
                ));
            }
            if let Some(s) = t.get("scale") {
                let f = numbers(field, "scale", s)?;
                if let Some(bad) = f.iter().find(|x| **x <= 0.0) {
                    return Err(format!("axes.{field}: scale factor {bad} must be positive"));
                }
                return Ok(AxisValues::Scale(f));
            }
            if let Some(s) = t.get("values") {
                return Ok(AxisValues::Values(numbers(field, "values", s)?));
            }
            let get = |k: &str| {
                t.get(k)
                    .ok_or_else(|| format!("axes.{field}: a range needs `{k}` (from, to, step)"))
                    .and_then(|x| number(field, k, x))
            };
            let (from, to, step) = (get("from")?, get("to")?, get("step")?);
            range(field, from, to, step).map(AxisValues::Values)
        }
        other => Err(format!(
            "axes.{field}: give a list, {{ from, to, step }}, {{ values = [...] }} or {{ scale = [...] }}, not a {}",
            other.type_str()
        )),
    }
}

/// `from, from + step, …, to`, each rounded to 12 significant digits (so 0.7 + 0.025 is
/// written 0.725, not 0.7249999999999999).
fn range(field: &str, from: f64, to: f64, step: f64) -> Result<Vec<f64>, String> {
    if step <= 0.0 {
        return Err(format!("axes.{field}: step = {step} must be positive"));
    }
    if to < from {
        return Err(format!("axes.{field}: to = {to} is below from = {from}"));
    }
    let n = ((to - from) / step).round();
    if n > MAX_JOBS as f64 {
        return Err(format!(
            "axes.{field}: {n} steps from {from} to {to}: more than {MAX_JOBS}"
        ));
    }
    if (from + n * step - to).abs() > 1e-9 * step.abs().max(to.abs()) {
        return Err(format!(
            "axes.{field}: to = {to} is not reached from {from} in whole steps of {step}"
        ));
    }
    Ok((0..=n as usize)
        .map(|i| round_sig(from + i as f64 * step, 12))
        .collect())
}

fn round_sig(x: f64, digits: usize) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    format!("{x:.*e}", digits - 1).parse().unwrap_or(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Result<Plan, SweepError> {
        let dir = crate::paths::crate_root();
        let header = format!(
            "format_version = 1\nmodel = \"{}\"\ncriteria = [\"ACT10\", \"ENERGY\"]\nstarts = 2\n",
            dir.join("models/standard.toml").display()
        );
        Plan::from_str(&format!("{header}{text}"), &dir.join("plan.toml"))
    }

    #[test]
    fn axes_in_file_order_and_jobs_nested() {
        let p = plan(
            "[axes]\n\"task.cadence_rpm\" = { from = 60, to = 80, step = 10 }\ngeometry.hip_to_crank_distance = [0.70, 0.725]\n",
        )
        .unwrap();
        assert_eq!(p.axes[0].field, "task.cadence_rpm");
        assert_eq!(p.axes[1].field, "geometry.hip_to_crank_distance");
        assert_eq!(p.axes[0].values, AxisValues::Values(vec![60.0, 70.0, 80.0]));
        let points = p.points();
        assert_eq!(points.len(), 6);
        assert_eq!(points[1].given, vec![60.0, 0.725]);
        assert_eq!(points[2].given, vec![70.0, 0.70]);
        let jobs = p.jobs();
        assert_eq!(jobs.len(), 6 * 2 * 2);
        assert_eq!(jobs[5].id, "p001-ACT10-s2");
        assert_eq!((jobs[5].point, jobs[5].criterion, jobs[5].start), (1, 0, 2));
        assert!(jobs.iter().enumerate().all(|(i, j)| j.index == i));
    }

    #[test]
    fn shipped_model_names_resolve_to_the_repository() {
        let dir = crate::paths::crate_root();
        let text = "format_version = 1\nmodel = \"park2022\"\ncriteria = [\"ACT10\"]\n";
        let p = Plan::from_str(text, &std::env::temp_dir().join("plan.toml")).unwrap();
        assert_eq!(
            p.model,
            crate::paths::absolute(&dir.join("models/park2022.toml"))
        );
        let e = Plan::from_str(
            &text.replace("park2022", "nosuchmodel"),
            &dir.join("plan.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("\"nosuchmodel\" names a shipped model"), "{e}");
        assert_eq!(shipped_model_name(Path::new("models/standard.toml")), None);
        assert_eq!(shipped_model_name(Path::new("standard.toml")), None);
    }

    #[test]
    fn ranges_round_and_must_close() {
        assert_eq!(
            range("x", 0.7, 0.75, 0.025).unwrap(),
            vec![0.7, 0.725, 0.75]
        );
        let e = range("x", 50.0, 105.0, 10.0).unwrap_err();
        assert!(e.contains("whole steps"), "{e}");
        assert!(range("x", 1.0, 0.0, 1.0).unwrap_err().contains("below"));
        assert!(range("x", 0.0, 1.0, 0.0).unwrap_err().contains("positive"));
    }

    #[test]
    fn bad_plans_name_the_field() {
        let e = plan("[axes]\n\"task.cadence_rpm\" = { from = 60, to = 80 }\n").unwrap_err();
        assert!(
            e.to_string().contains("axes.task.cadence_rpm") && e.to_string().contains("step"),
            "{e}"
        );
        let e = plan("[axes]\n\"muscle.GAST.max_isometric_force\" = { scale = [0.8, -1] }\n")
            .unwrap_err();
        assert!(e.to_string().contains("positive"), "{e}");
        let e = plan("[axes]\n\"task.cadence_rpm\" = [60, 60]\n").unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
        let e = plan("[axes]\n\"task.cadence_rpm\" = \"fast\"\n").unwrap_err();
        assert!(e.to_string().contains("not a string"), "{e}");
        let e = plan("nodez = 3\n").unwrap_err();
        assert!(e.to_string().contains("nodez"), "{e}");
        let e =
            plan("[axes]\n\"task.cadence_rpm\" = { from = 1, to = 1e9, step = 1 }\n").unwrap_err();
        assert!(e.to_string().contains("more than"), "{e}");
    }

    #[test]
    fn criteria_are_checked() {
        let dir = crate::paths::crate_root();
        let text = format!(
            "format_version = 1\nmodel = \"{}\"\ncriteria = [\"FAST\"]\n",
            dir.join("models/standard.toml").display()
        );
        let e = Plan::from_str(&text, &dir.join("plan.toml")).unwrap_err();
        assert!(e.to_string().contains("\"FAST\""), "{e}");
        let text = text.replace("[\"FAST\"]", "[\"ACT10\", \"ACT10\"]");
        let e = Plan::from_str(&text, &dir.join("plan.toml")).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
    }
}
