//! The files a solve writes and reads back: `solution.json` ([`SolutionFile`]) and
//! `summary.json` ([`SolveSummary`]).

use super::*;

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
#[derive(Debug, Clone, Serialize, Deserialize)]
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

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TermValue {
    pub term: String,
    pub weight: f64,
    pub value: f64,
    pub weighted: f64,
}
