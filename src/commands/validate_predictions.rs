//! `pedalopt validate --predictions`: the part of the validation report that needs solves —
//! each model's optima of Study One's six criteria (TRACKING, STRESS10, ACT10, ENERGY,
//! SMOOTH-ENERGY, FDOT; ACT10 and STRESS10 are the seed's preferred ones) against Park &
//! Caldwell's measured pedaling: force effectiveness, the upstroke's tangential pedal force, the
//! tangential force profile and the RMSD per channel (Study One's RMSDs, the seed's Table 6.2).
//!
//! Each solve is `pedalopt solve <model> --criterion C --nodes N` with the default
//! settings (`studies::report::solve_job`, the studies' own solve), written into a temporary
//! directory that is removed afterwards; the numbers are read back from its `summary.json` and
//! `timeseries.csv` as every report does.
//!
//! Force effectiveness is the seed's index (eq. 7.5) `∫ F_tan dθ / ∫ |F| dθ` over one revolution
//! of the right leg; for the reference it is computed the same way from the mean profiles of
//! the measured forces (`pedal_force_x`, `pedal_force_y`, `tangential_force` at the 360 data
//! angles), which is the index of the mean pedaling, not the mean of the subjects' indices.

use crate::reference::{Channel, ReferenceSet};
use crate::studies::report::{SolveJob, load_run, solve_job};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The criteria solved, as (preset, exponent, label): Study One's six, in its order.
pub const PREDICTION_CRITERIA: [(&str, Option<f64>, &str); 6] = [
    ("TRACKING", None, "TRACKING"),
    ("STRESS", Some(10.0), "STRESS10"),
    ("ACT", Some(10.0), "ACT10"),
    ("ENERGY", None, "ENERGY"),
    ("SMOOTH-ENERGY", None, "SMOOTH-ENERGY"),
    ("FDOT", None, "FDOT"),
];

/// The RMSD channels of the report, as (summary key, column heading): the seed's Table 6.2
/// channels.
const RMSD_CHANNELS: [(&str, &str); 7] = [
    ("pedal_force_x", "force x"),
    ("pedal_force_y", "force y"),
    ("crank_torque", "crank torque"),
    ("pedal_angle_deg", "pedal angle"),
    ("hip_moment", "hip moment"),
    ("knee_moment", "knee moment"),
    ("ankle_moment", "ankle moment"),
];

/// Crank-angle step of the tangential-force profile table [deg].
const PROFILE_STEP_DEG: usize = 30;

/// One predictive solve's numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    pub label: String,
    pub status: String,
    pub converged: bool,
    pub objective: f64,
    pub metabolic_power_w: f64,
    /// Right leg.
    pub force_effectiveness: f64,
    /// Smallest tangential pedal force of the right leg [N] and the crank angle [deg].
    pub min_tangential: (f64, f64),
    /// Largest tangential pedal force of the right leg [N] and the crank angle [deg].
    pub max_tangential: (f64, f64),
    /// RMSD per channel in SD units (the channels of `RMSD_CHANNELS` the summary has) and
    /// average.
    pub rmsd: Vec<(String, f64)>,
    pub rmsd_average: f64,
    /// Right-leg tangential force at every `PROFILE_STEP_DEG` degrees of crank angle [N]
    /// (linear interpolation between the collocation points).
    pub profile: Vec<f64>,
}

/// The reference's numbers computed as a prediction's are.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceNumbers {
    pub force_effectiveness: f64,
    pub min_tangential: (f64, f64),
    pub max_tangential: (f64, f64),
    /// Mean and SD of the tangential force at every `PROFILE_STEP_DEG` degrees [N].
    pub profile: Vec<(f64, f64)>,
}

/// The reference's force effectiveness, tangential extremes and profile, from its mean curves
/// at the 360 whole-degree data angles.
pub fn reference_numbers(reference: &ReferenceSet) -> ReferenceNumbers {
    let tan = reference.channel(Channel::TangentialForce);
    let fx = reference.channel(Channel::PedalForceX);
    let fy = reference.channel(Channel::PedalForceY);
    let mut sum_tan = 0.0;
    let mut sum_abs = 0.0;
    let mut min = (f64::INFINITY, 0.0);
    let mut max = (f64::NEG_INFINITY, 0.0);
    for k in 0..360 {
        let theta = (k as f64).to_radians();
        let t = tan.mean(theta).value;
        sum_tan += t;
        sum_abs += fx.mean(theta).value.hypot(fy.mean(theta).value);
        if t < min.0 {
            min = (t, k as f64);
        }
        if t > max.0 {
            max = (t, k as f64);
        }
    }
    let profile = (0..360)
        .step_by(PROFILE_STEP_DEG)
        .map(|d| {
            let theta = (d as f64).to_radians();
            (tan.mean(theta).value, tan.sd(theta).value)
        })
        .collect();
    ReferenceNumbers {
        force_effectiveness: sum_tan / sum_abs,
        min_tangential: min,
        max_tangential: max,
        profile,
    }
}

/// Solve the criteria of `PREDICTION_CRITERIA` on `model` at `intervals` mesh intervals and
/// read their numbers.
pub fn predict(model: &Path, intervals: usize) -> Result<Vec<Prediction>, String> {
    let scratch = scratch_dir()?;
    let result = PREDICTION_CRITERIA
        .iter()
        .map(|&(preset, exponent, label)| {
            let dir = scratch.join(label);
            let job = SolveJob::preset(
                label.to_string(),
                model.to_path_buf(),
                preset,
                exponent,
                intervals,
                dir.clone(),
            );
            solve_job(&job).map_err(|e| format!("{label} on {}: {e}", model.display()))?;
            read_prediction(&dir, label)
        })
        .collect();
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

fn scratch_dir() -> Result<PathBuf, String> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "pedalopt_validate_{}_{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir)
        .map_err(|e| format!("cannot create scratch directory {}: {e}", dir.display()))?;
    Ok(dir)
}

/// A prediction's numbers from its result directory.
pub fn read_prediction(dir: &Path, label: &str) -> Result<Prediction, String> {
    let run = load_run(dir, label).map_err(|e| e.to_string())?;
    let s = &run.summary;
    let table = crate::io::csv::read_csv(dir.join("timeseries.csv")).map_err(|e| e.to_string())?;
    let crank = table.column("crank_angle_deg").map_err(|e| e.to_string())?;
    let tan = table
        .column("pedal_force_tangential_n_r")
        .map_err(|e| e.to_string())?;
    let extreme = |better: fn(f64, f64) -> bool| {
        let mut best = (tan[0], crank[0]);
        for (&t, &c) in tan.iter().zip(crank) {
            if better(t, best.0) {
                best = (t, c);
            }
        }
        best
    };
    let rmsd = RMSD_CHANNELS
        .iter()
        .filter_map(|(c, _)| s.rmsd_sd_units.get(*c).map(|v| (c.to_string(), *v)))
        .collect();
    let profile = (0..360)
        .step_by(PROFILE_STEP_DEG)
        .map(|d| periodic_interpolate(crank, tan, d as f64))
        .collect();
    Ok(Prediction {
        label: label.to_string(),
        status: s.status.clone(),
        converged: s.converged,
        objective: s.objective,
        metabolic_power_w: s.metabolic_power_w,
        force_effectiveness: s.revolution.force_effectiveness[0],
        min_tangential: extreme(|a, b| a < b),
        max_tangential: extreme(|a, b| a > b),
        rmsd,
        rmsd_average: s.rmsd_average,
        profile,
    })
}

/// Linear interpolation of `y(x)` at `at` degrees, `x` increasing crank angles [deg] of one
/// revolution (wrapped: the last point joins the first 360° later).
fn periodic_interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len();
    let start = x[0];
    let t = start + (at - start).rem_euclid(360.0);
    for i in 0..n {
        let (x0, y0) = (x[i], y[i]);
        let (x1, y1) = if i + 1 < n {
            (x[i + 1], y[i + 1])
        } else {
            (x[0] + 360.0, y[0])
        };
        if t >= x0 && t <= x1 {
            let w = if x1 > x0 { (t - x0) / (x1 - x0) } else { 0.0 };
            return y0 + w * (y1 - y0);
        }
    }
    y[n - 1]
}

/// The Markdown section of one model's predictions (`path` as written in the document).
pub fn section(
    path: &str,
    intervals: usize,
    reference: &ReferenceNumbers,
    runs: &[Prediction],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<!-- predictions: {path} -->");
    let _ = writeln!(s, "### Predictive solutions against measured pedaling\n");
    let _ = writeln!(
        s,
        "Study One's six criteria (ACT10 and STRESS10 are the seed's preferred ones), each as \
         `pedalopt solve {path} --criterion C --nodes {intervals}` with the default settings \
         (`--exponent 10` for STRESS and ACT); right leg. The reference is Park & Caldwell's \
         mean pedaling (force effectiveness `∫ F_tan dθ / ∫ |F| dθ`, seed eq. 7.5, computed \
         from the mean force profiles). RMSD in between-subject SD units, per channel of the \
         seed's Table 6.2, and their average over the criterion's channels as `pedalopt solve` \
         reports it (`src/commands/validate_predictions.rs`).\n"
    );
    let channel_heads: Vec<&str> = RMSD_CHANNELS.iter().map(|(_, h)| *h).collect();
    let _ = writeln!(
        s,
        "| | status | force effectiveness | minimum tangential force [N] (at) | maximum tangential force [N] (at) | RMSD {} [SD] | RMSD average [SD] | metabolic power [W] |",
        channel_heads.join(" / ")
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let _ = writeln!(
        s,
        "| reference data | – | {:.1} % | {:.1} ({:.0}°) | {:.1} ({:.0}°) | – | – | – |",
        100.0 * reference.force_effectiveness,
        reference.min_tangential.0,
        reference.min_tangential.1,
        reference.max_tangential.0,
        reference.max_tangential.1
    );
    for r in runs {
        let channels: Vec<String> = RMSD_CHANNELS
            .iter()
            .map(|(c, _)| match r.rmsd.iter().find(|(k, _)| k == c) {
                Some((_, v)) => format!("{v:.2}"),
                None => "–".to_string(),
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} % | {:.1} ({:.0}°) | {:.1} ({:.0}°) | {} | {:.3} | {:.1} |",
            r.label,
            if r.converged {
                "optimal"
            } else {
                r.status.as_str()
            },
            100.0 * r.force_effectiveness,
            r.min_tangential.0,
            r.min_tangential.1,
            r.max_tangential.0,
            r.max_tangential.1,
            channels.join(" / "),
            r.rmsd_average,
            r.metabolic_power_w
        );
    }
    let _ = writeln!(
        s,
        "\nTangential pedal force of the right leg [N] every {PROFILE_STEP_DEG}° of crank angle \
         (0° = top dead centre; the upstroke is 180–360°); the predictions linearly interpolated \
         between their collocation points:\n"
    );
    let mut head = vec!["crank [deg]".to_string(), "reference mean ± SD".to_string()];
    head.extend(runs.iter().map(|r| r.label.clone()));
    let _ = writeln!(s, "| {} |", head.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(head.len()));
    for (k, (mean, sd)) in reference.profile.iter().enumerate() {
        let mut cells = vec![
            format!("{}", k * PROFILE_STEP_DEG),
            format!("{mean:.1} ± {sd:.1}"),
        ];
        cells.extend(runs.iter().map(|r| format!("{:.1}", r.profile[k])));
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    let _ = writeln!(s, "<!-- end predictions: {path} -->");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periodic_interpolation_wraps_past_the_last_point() {
        let x = [0.0, 90.0, 180.0, 270.0];
        let y = [0.0, 10.0, 20.0, 30.0];
        assert_eq!(periodic_interpolate(&x, &y, 45.0), 5.0);
        assert_eq!(periodic_interpolate(&x, &y, 270.0), 30.0);
        // Between 270° and 360° ≡ 0°: back towards the first value.
        assert_eq!(periodic_interpolate(&x, &y, 315.0), 15.0);
        assert_eq!(periodic_interpolate(&x, &y, 360.0), 0.0);
    }

    /// The reference's force effectiveness is between 0 and 1 and its tangential force is
    /// negative somewhere in the upstroke and positive in the downstroke (measured pedaling).
    #[test]
    fn reference_numbers_have_the_shape_of_measured_pedaling() {
        let sys =
            crate::commands::load_system(&crate::paths::crate_root().join("models/standard.toml"))
                .unwrap();
        let reference = crate::outputs::load_reference(None, sys.model.crank_length).unwrap();
        let r = reference_numbers(&reference);
        assert!(
            r.force_effectiveness > 0.2 && r.force_effectiveness < 0.9,
            "{r:?}"
        );
        assert!(
            r.min_tangential.0 < 0.0 && r.min_tangential.1 > 180.0,
            "{r:?}"
        );
        assert!(
            r.max_tangential.0 > 100.0 && r.max_tangential.1 < 180.0,
            "{r:?}"
        );
        assert_eq!(r.profile.len(), 12);
        assert!(r.profile.iter().all(|&(_, sd)| sd > 0.0));
    }
}
