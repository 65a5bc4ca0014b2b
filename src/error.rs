//! Error types at module boundaries. Solver outcomes (not converged, infeasible) are *not*
//! errors: they are statuses inside successful results.
//!
//! Each layer has its own error enum beside its code ([`ModelError`] here, and e.g.
//! `io::IoError`, `io::result_dir::ResultDirError`, `criteria::CriterionError`,
//! `solve::SolveError`, `transcription::TranscriptionError`); its `Display` is the message
//! the command line prints. The commands (`crate::commands`) report their errors as a
//! `String`: the conversions below let `?` turn a typed error into its message.

use thiserror::Error;

/// One problem found in a model file, named by its field path (e.g. `muscle[GMAX].path.hip`).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldProblem {
    pub field: String,
    pub message: String,
}

impl std::fmt::Display for FieldProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}` {}", self.field, self.message)
    }
}

/// Errors loading or validating a model file.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ModelError {
    #[error("cannot read model file {path}: {message}")]
    Io { path: String, message: String },
    #[error("model file {path} does not match the model schema: {message}")]
    Parse { path: String, message: String },
    #[error(
        "model file {path} has format_version {found}; this build reads format_version {expected}"
    )]
    Version {
        path: String,
        found: u32,
        expected: u32,
    },
    #[error("model file {path} is invalid:\n{}", .problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid {
        path: String,
        problems: Vec<FieldProblem>,
    },
}

impl ModelError {
    /// The field paths named by an `Invalid` error (empty otherwise).
    pub fn fields(&self) -> Vec<&str> {
        match self {
            ModelError::Invalid { problems, .. } => {
                problems.iter().map(|p| p.field.as_str()).collect()
            }
            _ => Vec::new(),
        }
    }
}

/// `?` from a typed error into a function whose error is a `String` (the commands): the
/// error's message, which is what the command line prints after `error: `.
macro_rules! message_of {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for String {
            fn from(e: $t) -> String {
                e.to_string()
            }
        })*
    };
}

message_of!(
    crate::io::result_dir::ResultDirError,
    crate::criteria::CriterionError,
    crate::reference::ReferenceError,
    crate::reference_moments::ReferenceMomentsError,
    crate::outputs::OutputError,
    crate::solve::SolveError,
    crate::simulate::ForwardError,
    crate::guess::GuessError,
    crate::transcription::ResampleError,
    crate::shooting::ProtocolError,
    crate::shooting::ShootingProblemError,
    crate::paths::MissingShippedFile,
    crate::split::UnknownPostureSet,
    crate::transcription::UnknownScheme,
    crate::validation::ValidationError,
    crate::studies::report::StudyError,
);
