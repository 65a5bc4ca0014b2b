//! Muscle path fitting (`pedalopt fit-paths`, SPEC §3 "Muscle–tendon length and moment arms").
//!
//! 1. [`geometry`]: load a via-point geometry (`data/geometry/gait10dof18musc_paths.toml`,
//!    `data/geometry/park2022_paths.toml`) and compute the exact MTU length of each path
//!    (straight segments between active points, conditional and moving points, knee
//!    translation splines, wrap cylinders; [`spline`] is OpenSim's `SimmSpline`, [`wrap`] its
//!    `WrapCylinder` in closed form).
//! 2. [`fit`]: least-squares fit of the separable 4th-order polynomial
//!    `L = A0 + Σ B_k θ_P^k + Σ C_k θ_D^k` to lengths and moment arms over the model file's
//!    `[path_fit]` ranges.
//! 3. [`report`]: RMS and max errors per muscle; [`model_file`]: write the coefficients into the
//!    model file's `[muscle.path]` tables.
//!
//! Angles are pedalopt's (docs/CONVENTIONS.md): hip flexion, knee flexion, ankle dorsiflexion,
//! radians; moment arm = `−∂L/∂θ`.

pub mod fit;
pub mod geometry;
pub mod model_file;
pub mod report;
pub mod spline;
pub mod wrap;

pub use fit::{
    FitOptions, JointRanges, MomentArmFit, MuscleFit, PathPolynomial, SwitchInRange, fit_muscle,
};
pub use geometry::{Geometry, Joint, JointAngles, MusclePath, WrapObject, WrappedPath};
pub use model_file::{read_model_inputs, write_paths_into_model};
pub use report::FitReport;
pub use spline::{SimmSpline, SplineError};
pub use wrap::{CylinderPath, Quadrant, WrapCylinder, WrapOutcome};

use std::path::{Path, PathBuf};

/// Errors of the path-fitting tool; each names the file (and field) concerned.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PathFitError {
    /// A file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A file is not valid TOML or does not follow the schema (serde's message names the key
    /// and line).
    #[error("{}: {message}", path.display())]
    Toml {
        /// File.
        path: PathBuf,
        /// Parser message.
        message: String,
    },
    /// A field has a bad or missing value.
    #[error("{}: `{field}`: {message}", path.display())]
    Field {
        /// File.
        path: PathBuf,
        /// Field path, e.g. `muscle[3] (iliopsoas_r).point[2] (psoas_r-P3).range`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A path point or joint names a body that does not exist.
    #[error("{}: `{field}`: unknown body `{body}`", path.display())]
    UnknownBody {
        /// File.
        path: PathBuf,
        /// Field path.
        field: String,
        /// The body named.
        body: String,
    },
    /// A spline's knots are malformed.
    #[error("{}: `{field}`: malformed spline: {source}", path.display())]
    MalformedSpline {
        /// File.
        path: PathBuf,
        /// Field path.
        field: String,
        /// What is wrong with the knots.
        source: SplineError,
    },
    /// A model muscle has no path in the geometry file.
    #[error(
        "{}: muscle `{name}` has opensim_name `{muscle}`, which has no path in {}",
        model.display(),
        geometry.display()
    )]
    MissingMuscle {
        /// Model file.
        model: PathBuf,
        /// Geometry file.
        geometry: PathBuf,
        /// pedalopt name.
        name: String,
        /// OpenSim name looked for.
        muscle: String,
    },
    /// A model muscle is not in the geometry's `[muscle_map]`.
    #[error(
        "{}: muscle `{name}` is not in the [muscle_map] of {}",
        model.display(),
        geometry.display()
    )]
    NotInMuscleMap {
        /// Model file.
        model: PathBuf,
        /// Geometry file.
        geometry: PathBuf,
        /// pedalopt name.
        name: String,
    },
    /// A fit is for a muscle the model file does not have.
    #[error("{}: no [[muscle]] has opensim_name `{muscle}`", path.display())]
    MuscleNotInModel {
        /// Model file.
        path: PathBuf,
        /// OpenSim name.
        muscle: String,
    },
    /// The least-squares problem could not be solved.
    #[error("least-squares fit of `{muscle}`: {message}")]
    Fit {
        /// OpenSim name.
        muscle: String,
        /// What went wrong.
        message: String,
    },
}

/// Fit the MTU-length polynomial of every `[[muscle]]` of `model_path` (matched by the
/// geometry's `[muscle_map]` of pedalopt names if it has one, else by `opensim_name`) to the
/// via-point geometry in `geometry_path`, over the model's `[path_fit]`
/// ranges with default [`FitOptions`]. With `write`, the `[muscle.path]` tables of the model
/// file are replaced (see [`write_paths_into_model`]).
pub fn run_fit_paths(
    model_path: &Path,
    geometry_path: &Path,
    write: bool,
) -> Result<FitReport, PathFitError> {
    let (ranges, muscles) = read_model_inputs(model_path)?;
    let geometry = Geometry::load(geometry_path)?;
    let options = FitOptions::new(ranges);
    let mut fits = Vec::with_capacity(muscles.len());
    for m in &muscles {
        if !geometry.muscle_map().is_empty()
            && !geometry.muscle_map().iter().any(|(n, _)| n == &m.name)
        {
            return Err(PathFitError::NotInMuscleMap {
                model: model_path.to_path_buf(),
                geometry: geometry_path.to_path_buf(),
                name: m.name.clone(),
            });
        }
        let path = geometry
            .muscle_for(&m.name, &m.opensim_name)
            .ok_or_else(|| PathFitError::MissingMuscle {
                model: model_path.to_path_buf(),
                geometry: geometry_path.to_path_buf(),
                name: m.name.clone(),
                muscle: m.opensim_name.clone(),
            })?;
        fits.push(fit_muscle(&geometry, path, &m.name, &options)?);
    }
    let mut report = FitReport {
        model_path: model_path.to_path_buf(),
        geometry_path: geometry_path.to_path_buf(),
        options,
        fits,
        written: false,
        geometry_label: geometry.label().map(str::to_string),
        wrapped: geometry.muscles().iter().any(|m| m.has_wraps()),
    };
    if write {
        write_paths_into_model(model_path, &report)?;
        report.written = true;
    }
    Ok(report)
}
