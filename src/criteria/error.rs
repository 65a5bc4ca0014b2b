//! The errors of criterion presets, criterion files and their terms. Each names the field the
//! way a criterion file spells it (`term[1].exponent`), the option (`--exponent`) or the file.

use super::config::{MAX_EXPONENT, PRESET_NAMES};
use std::path::PathBuf;

/// A tracked channel that cannot be supplied ([`super::config::ChannelLookup`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChannelError {
    /// The name is not a trackable channel.
    #[error(
        "unknown tracking channel {name:?} (pedal_force_x, pedal_force_y, pedal_angle_deg, crank_torque, hip_moment, knee_moment, ankle_moment)"
    )]
    Unknown { name: String },
    /// The reference data do not have the channel.
    #[error("the reference data have no channel {name:?}")]
    NotInReference { name: String },
}

/// Errors building a criterion: a preset asked for wrongly, a criterion file that cannot be
/// read or parsed, a term with a bad field.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CriterionError {
    /// `--exponent` given for a preset without power terms.
    #[error("--exponent applies to STRESS and ACT only (criterion {criterion})")]
    ExponentNotApplicable { criterion: String },
    /// A preset name that is not one of [`PRESET_NAMES`].
    #[error(
        "unknown criterion {name:?} (built-in: {}; or give a criterion file)",
        PRESET_NAMES.join(", ")
    )]
    UnknownPreset { name: String },
    /// An exponent below 1 (or not finite); `field` is `exponent` for a preset's.
    #[error("{field} must be ≥ 1 (got {exponent})")]
    ExponentBelowOne { field: String, exponent: f64 },
    /// An exponent above [`MAX_EXPONENT`].
    #[error(
        "{field} = {exponent} exceeds {}: activations and stresses below 1 raised to it underflow to 0, so the criterion and its derivatives vanish (the seed uses 2, 3 and 10)",
        MAX_EXPONENT
    )]
    ExponentTooLarge { field: String, exponent: f64 },
    /// A criterion file could not be read.
    #[error("cannot read criterion file {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A criterion file is not TOML of the criterion schema.
    #[error("criterion file {origin}: {source}")]
    Parse {
        origin: String,
        #[source]
        source: toml::de::Error,
    },
    /// A criterion file of another format version.
    #[error("criterion file {origin}: format_version {found} not supported (expected 1)")]
    Version { origin: String, found: u32 },
    /// A criterion file whose terms do not build.
    #[error("criterion file {origin}: {source}")]
    InFile {
        origin: String,
        #[source]
        source: Box<CriterionError>,
    },
    /// A criterion without terms.
    #[error("criterion {name:?} has no terms")]
    NoTerms { name: String },
    /// A negative or non-finite weight.
    #[error("{field} must be a finite non-negative number (got {weight})")]
    Weight { field: String, weight: f64 },
    /// A `kind` that is not registered.
    #[error("{field} {kind:?} is not a built-in term ({known})")]
    UnknownKind {
        field: String,
        kind: String,
        /// The registered kinds, comma-separated.
        known: String,
    },
    /// An optional field set on a kind that does not take it.
    #[error(
        "{field} is set, but kind {kind:?} does not take it (only {} do)",
        .takers.join(", ")
    )]
    FieldNotTaken {
        field: String,
        kind: String,
        /// The kinds that take the field.
        takers: Vec<String>,
    },
    /// A power term without its exponent.
    #[error("{field} is required for kind {kind:?}")]
    MissingExponent { field: String, kind: String },
    /// A reference moment that is not positive.
    #[error("{field} must be positive (got {value})")]
    ReferenceMoment { field: String, value: f64 },
    /// A tracking term without `channels`.
    #[error("{field} is required for tracking")]
    MissingChannels { field: String },
    /// A tracking term with an empty `channels` list.
    #[error("{field} must name at least one channel")]
    NoChannels { field: String },
    /// A tracking term built without reference data.
    #[error("tracking needs reference data")]
    NoReference,
    /// A tracked channel that cannot be supplied.
    #[error("{field}: {source}")]
    Channel {
        field: String,
        #[source]
        source: ChannelError,
    },
}
