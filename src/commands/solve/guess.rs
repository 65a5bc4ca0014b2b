//! The warm start of a solve: a stored solution validated against the model and criterion.

use super::*;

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
pub(super) fn load_guess(
    p: &Path,
    sys: &System,
    model: Option<&Path>,
) -> Result<SolutionFile, String> {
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
