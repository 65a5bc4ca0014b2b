//! The `[shooting]` configuration: penalty weights, simulation settings, annealing settings
//! and the multi-start protocol, with documented defaults.
//!
//! ```toml
//! format_version = 1
//! [shooting]
//! revolutions = 4                 # simulated from the start state; the last one is scored
//! left_leg = "half-cycle-shift"   # or "independent" (18 blocks instead of 9)
//! samples_per_revolution = 360    # output samples (trapezoid rule for the integrals)
//! rtol = 1e-6                     # integrator tolerance of annealing evaluations
//! failure_penalty = 1e4           # J of a simulation that fails, ×(2 − t_fail/t_total)
//! [shooting.weights]              # J = γ1·OC + γ2·pen_cadence + γ3·pen_power
//! criterion = 1.0                 #       + γ4·pen_final_crank_angle + γ5·pen_passive
//! cadence = 1000.0
//! power = 1.0
//! final_crank_angle = 10.0
//! passive_moments = 0.0           # only for criteria without their own passive term
//! [shooting.anneal]               # any `annealing::AnnealSettings` field
//! initial_temperature = 0.1
//! ns = 5
//! nt = 2
//! max_evaluations = 2000          # per run
//! [shooting.multi_start]          # `annealing::MultiStart`
//! runs_per_start = 2
//! refine_runs = 2
//! [shooting.starts]
//! count = 4                       # initial guesses: the default pattern + perturbations
//! timing_perturbation_deg = 20.0
//! magnitude_perturbation = 0.2
//! ```
//!
//! Every field may be left out; a partial `[shooting.anneal]` table overrides only the fields
//! it names, on top of the shooting defaults below (not of `AnnealSettings::default()`).

use crate::annealing::{AnnealSettings, MultiStart};
use serde::{Deserialize, Deserializer, Serialize};

/// Weights γ1…γ5 of the shooting objective (seed eq. 6.1).
///
/// The penalties are dimensionless (see [`crate::shooting::Penalties`]); with the defaults a
/// 1 % cadence error costs 0.1, a power error 0.3 % beyond the ±1 % band 0.1 (2 % off: 1),
/// and a 5.7° (0.1 rad) miss of top dead centre 0.1 — of the order of the preset criteria,
/// which are normalised to O(0.1–1) at pedaling solutions (ACT p = 10: ≈ 0.06 at the
/// collocation optimum, ≈ 0.4 for the default block pattern) — so that, as in the seed,
/// penalties are "as low as possible while still achieving the desired effect". The criteria
/// fall with power (ACT10 by ≈ 3 % per 1 % less power), so the best pattern sits at the lower
/// edge of the power band, a few thousandths of a per cent outside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PenaltyWeights {
    /// γ1, the criterion (OC, as configured — including its own passive-moment term).
    pub criterion: f64,
    /// γ2, on ((cadence − target)/target)².
    pub cadence: f64,
    /// γ3, on (max(|P − target|/target − tolerance, 0) / tolerance)².
    pub power: f64,
    /// γ4, on (crank angle at the end of the last revolution − TDC, wrapped, in rad)².
    pub final_crank_angle: f64,
    /// γ5, on the pen4 integral `(1/T) ∫ Σ (M_pass/10 N m)² dt` — added **only when the
    /// criterion has no `passive_moments` term** (the non-tracking presets carry pen4 with
    /// weight [`crate::criteria::config::PASSIVE_WEIGHT`] already; it is not counted twice).
    /// Default 0: TRACKING, like the seed's, has no pen4.
    pub passive_moments: f64,
}

impl Default for PenaltyWeights {
    fn default() -> Self {
        PenaltyWeights {
            criterion: 1.0,
            cadence: 1000.0,
            power: 1.0,
            final_crank_angle: 10.0,
            passive_moments: 0.0,
        }
    }
}

/// How the left leg's blocks are obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LegMode {
    /// Left = right shifted by half a cycle (3 parameters per muscle of one leg).
    HalfCycleShift,
    /// Both legs' blocks are parameters (3 per muscle of each leg).
    Independent,
}

/// The initial guesses of the multi-start protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartSettings {
    /// Number of initial guesses (the seed: 4). Guess 0 is the base pattern (the default
    /// EMG-like pattern, or `--start`); guesses 1… perturb it with seeded random numbers.
    pub count: usize,
    /// Onsets and offsets move by a uniform amount in ±this [deg].
    pub timing_perturbation_deg: f64,
    /// Magnitudes are multiplied by a uniform factor in 1 ± this (then kept within bounds).
    pub magnitude_perturbation: f64,
}

impl Default for StartSettings {
    fn default() -> Self {
        StartSettings {
            count: 4,
            timing_perturbation_deg: 20.0,
            magnitude_perturbation: 0.2,
        }
    }
}

/// The shooting configuration (the `[shooting]` table of a config file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShootingConfig {
    /// Revolutions simulated from the start state (the seed: 4); the last one is scored.
    pub revolutions: usize,
    pub left_leg: LegMode,
    /// Output samples per revolution; criterion integrals use the trapezoid rule over them.
    pub samples_per_revolution: usize,
    /// Relative tolerance of the integrator in annealing evaluations (absolute = rtol/100).
    /// Default 1e-6 = the simulator's default: measured on the standard model, looser
    /// tolerances do not make a 4-revolution simulation faster (the explicit integrator's
    /// step is limited by stability, ≈ 0.6 ms, not accuracy), so nothing is gained by them.
    /// If set otherwise, the reported best pattern is re-evaluated at the default tolerance.
    pub rtol: f64,
    /// Objective value of a simulation that fails (a leg out of reach, an integrator failure):
    /// `failure_penalty · (2 − t_fail / t_total)` — finite, above any simulation that runs,
    /// and lower the later the failure, so the annealer is led towards patterns that run.
    pub failure_penalty: f64,
    pub weights: PenaltyWeights,
    /// Annealing settings (see [`shooting_anneal_defaults`] for the defaults).
    #[serde(deserialize_with = "anneal_over_defaults")]
    pub anneal: AnnealSettings,
    /// The multi-start protocol (default: the seed's 2 runs per guess, then 2 runs from the
    /// best point).
    pub multi_start: MultiStart,
    pub starts: StartSettings,
}

impl Default for ShootingConfig {
    fn default() -> Self {
        ShootingConfig {
            revolutions: 4,
            left_leg: LegMode::HalfCycleShift,
            samples_per_revolution: 360,
            rtol: 1e-6,
            failure_penalty: 1e4,
            weights: PenaltyWeights::default(),
            anneal: shooting_anneal_defaults(),
            multi_start: MultiStart::default(),
            starts: StartSettings::default(),
        }
    }
}

/// Annealing defaults for shooting. One evaluation (4 revolutions of the standard model) takes
/// about 0.3 s on one core, so Corana's ns = 20, nt = max(100, 5n) — 73 000 evaluations
/// (6 hours) before the first temperature reduction with n = 27 — is replaced by ns = 5,
/// nt = 2 (step adjustment every 5n = 135, temperature reduction every 270 evaluations).
/// T0 = 0.1 is of the order of the objective's variation near pedaling patterns (J ≈ 0.1–1),
/// following Goffe's advice that T0 match the objective's scale. Budget 2000 evaluations per
/// run (about 10 minutes on one core); checkpoints every 50 evaluations.
pub fn shooting_anneal_defaults() -> AnnealSettings {
    AnnealSettings {
        initial_temperature: 0.1,
        temperature_reduction: 0.85,
        ns: 5,
        nt: Some(2),
        max_evaluations: 2000,
        checkpoint_interval: Some(50),
        ..AnnealSettings::default()
    }
}

/// Deserialise a partial `[shooting.anneal]` table (TOML, or the JSON echo in `anneal.json`,
/// where unset options are `null`) over [`shooting_anneal_defaults`].
fn anneal_over_defaults<'de, D: Deserializer<'de>>(d: D) -> Result<AnnealSettings, D::Error> {
    use serde::de::Error;
    let user = serde_json::Map::<String, serde_json::Value>::deserialize(d)?;
    let serde_json::Value::Object(mut base) =
        serde_json::to_value(shooting_anneal_defaults()).map_err(D::Error::custom)?
    else {
        return Err(D::Error::custom("annealing settings are not a table"));
    };
    for (alias, canonical) in [
        ("t0", "initial_temperature"),
        ("rt", "temperature_reduction"),
        ("c", "step_adjustment"),
        ("vm", "initial_step"),
    ] {
        if user.contains_key(alias) {
            base.remove(canonical);
        }
    }
    for (k, v) in user {
        base.insert(k, v);
    }
    serde_json::from_value(serde_json::Value::Object(base)).map_err(D::Error::custom)
}

/// Largest `shooting.revolutions` (simulated at every evaluation).
pub const MAX_REVOLUTIONS: usize = 50;
/// Largest `shooting.samples_per_revolution`.
pub const MAX_SAMPLES_PER_REVOLUTION: usize = 10_000;
/// Largest `shooting.anneal.temperature_reduction`. Values ≥ 1 (a rising temperature) make
/// sense only for Goffe's temperature-finding trial runs (see
/// [`crate::annealing::AnnealSettings::temperature_reduction`]); `anneal` prints a note for
/// them, and the run ends only on its budget.
pub const MAX_TEMPERATURE_REDUCTION: f64 = 2.0;

/// A note for a temperature reduction that does not reduce (≥ 1), else `None`.
pub fn temperature_note(rt: f64) -> Option<String> {
    (rt >= 1.0).then(|| {
        format!(
            "note: shooting.anneal.temperature_reduction = {rt} ≥ 1: the temperature does not fall; this is a temperature-finding trial run (Goffe), which ends only on its budget, not an optimisation"
        )
    })
}

/// A shooting config file: `format_version` and the `[shooting]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConfigFile {
    format_version: u32,
    #[serde(default)]
    shooting: ShootingConfig,
}

/// A shooting config file that cannot be used; the messages name the field at fault.
#[derive(Debug, thiserror::Error)]
pub enum ShootingConfigError {
    #[error("cannot read shooting config {path}: {message}")]
    Read { path: String, message: String },
    /// An error in the file at `path` (its message prefixed with the path).
    #[error("shooting config {path}: {source}")]
    InFile {
        path: String,
        source: Box<ShootingConfigError>,
    },
    /// The TOML does not parse or does not match the schema (unknown fields included).
    #[error("{0}")]
    Parse(String),
    #[error("format_version {0} not supported (expected 1)")]
    FormatVersion(u32),
    #[error("shooting.revolutions must be at least 1")]
    NoRevolutions,
    #[error(
        "shooting.revolutions = {0} exceeds {max} (every evaluation simulates them all)",
        max = MAX_REVOLUTIONS
    )]
    TooManyRevolutions(usize),
    #[error("shooting.samples_per_revolution must be at least 4")]
    TooFewSamples,
    #[error(
        "shooting.samples_per_revolution = {0} exceeds {max}",
        max = MAX_SAMPLES_PER_REVOLUTION
    )]
    TooManySamples(usize),
    #[error(
        "shooting.anneal.temperature_reduction = {0} exceeds {max}: the temperature must fall (values in (0, 1), default 0.85); values in [1, {max}] are accepted only for temperature-finding trial runs, with a printed note",
        max = MAX_TEMPERATURE_REDUCTION
    )]
    TemperatureReduction(f64),
    #[error("shooting.rtol must lie in (0, 0.1) (got {0})")]
    Rtol(f64),
    #[error("shooting.failure_penalty must be positive (got {0})")]
    FailurePenalty(f64),
    #[error("shooting.weights.{name} must be a finite number ≥ 0 (got {value})")]
    Weight { name: &'static str, value: f64 },
    #[error("shooting.starts.count must be at least 1")]
    NoStarts,
    #[error("shooting.starts.timing_perturbation_deg must be ≥ 0")]
    TimingPerturbation,
    #[error("shooting.starts.magnitude_perturbation must lie in [0, 1)")]
    MagnitudePerturbation,
    #[error("shooting.multi_start.runs_per_start must be at least 1")]
    NoRunsPerStart,
    #[error("shooting.anneal: {0}")]
    Anneal(#[from] crate::annealing::AnnealError),
}

impl ShootingConfig {
    /// Parse a config file's text.
    pub fn from_toml_str(text: &str) -> Result<ShootingConfig, ShootingConfigError> {
        let f: ConfigFile =
            toml::from_str(text).map_err(|e| ShootingConfigError::Parse(e.to_string()))?;
        if f.format_version != 1 {
            return Err(ShootingConfigError::FormatVersion(f.format_version));
        }
        f.shooting.validate()?;
        Ok(f.shooting)
    }

    /// Read a config file.
    pub fn load(path: &std::path::Path) -> Result<ShootingConfig, ShootingConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| ShootingConfigError::Read {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| ShootingConfigError::InFile {
            path: path.display().to_string(),
            source: Box::new(e),
        })
    }

    /// Check the fields (the annealing settings are checked by the annealer).
    pub fn validate(&self) -> Result<(), ShootingConfigError> {
        use ShootingConfigError as E;
        if self.revolutions == 0 {
            return Err(E::NoRevolutions);
        }
        if self.revolutions > MAX_REVOLUTIONS {
            return Err(E::TooManyRevolutions(self.revolutions));
        }
        if self.samples_per_revolution < 4 {
            return Err(E::TooFewSamples);
        }
        if self.samples_per_revolution > MAX_SAMPLES_PER_REVOLUTION {
            return Err(E::TooManySamples(self.samples_per_revolution));
        }
        let rt = self.anneal.temperature_reduction;
        if rt.is_finite() && rt > MAX_TEMPERATURE_REDUCTION {
            return Err(E::TemperatureReduction(rt));
        }
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 0.1) {
            return Err(E::Rtol(self.rtol));
        }
        if !(self.failure_penalty.is_finite() && self.failure_penalty > 0.0) {
            return Err(E::FailurePenalty(self.failure_penalty));
        }
        let w = &self.weights;
        for (name, v) in [
            ("criterion", w.criterion),
            ("cadence", w.cadence),
            ("power", w.power),
            ("final_crank_angle", w.final_crank_angle),
            ("passive_moments", w.passive_moments),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(E::Weight { name, value: v });
            }
        }
        if self.starts.count == 0 {
            return Err(E::NoStarts);
        }
        if !(self.starts.timing_perturbation_deg.is_finite()
            && self.starts.timing_perturbation_deg >= 0.0)
        {
            return Err(E::TimingPerturbation);
        }
        if !(self.starts.magnitude_perturbation.is_finite()
            && (0.0..1.0).contains(&self.starts.magnitude_perturbation))
        {
            return Err(E::MagnitudePerturbation);
        }
        if self.multi_start.runs_per_start == 0 {
            return Err(E::NoRunsPerStart);
        }
        Ok(self.anneal.validate()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partial_tables_override_shooting_defaults() {
        let c = ShootingConfig::from_toml_str("format_version = 1\n[shooting.anneal]\nns = 7\nt0 = 0.5\n[shooting.weights]\ncadence = 5.0\n").unwrap();
        assert_eq!(c.anneal.ns, 7);
        assert_eq!(c.anneal.initial_temperature, 0.5);
        assert_eq!(c.anneal.nt, Some(2), "shooting default kept");
        assert_eq!(c.anneal.max_evaluations, 2000);
        assert_eq!(c.weights.cadence, 5.0);
        assert_eq!(c.weights.power, 1.0);
        assert_eq!(c.revolutions, 4);
        let d = ShootingConfig::from_toml_str("format_version = 1\n").unwrap();
        assert_eq!(d, ShootingConfig::default());
        assert!(
            ShootingConfig::from_toml_str("format_version = 1\n[shooting]\nrevolution = 4\n")
                .is_err(),
            "typos are rejected"
        );
        assert!(
            ShootingConfig::from_toml_str("format_version = 1\n[shooting.anneal]\nnss = 4\n")
                .is_err()
        );
        // The JSON echo (anneal.json) reads back.
        let back: ShootingConfig =
            serde_json::from_value(serde_json::to_value(&c).unwrap()).unwrap();
        assert_eq!(back, c);
    }
}
