//! Where the files shipped with pedalopt live.
//!
//! Paths a user types are taken as given (relative to the working directory, as every
//! command-line tool does). The *defaults* — the shipped models, the via-point geometry — are
//! files of this repository, so they are resolved against the crate's own directory
//! (`CARGO_MANIFEST_DIR`, fixed at build time), never against the working directory: every
//! command works the same from any directory. A binary moved away from its checkout reports
//! which shipped file it cannot find and the option that names it instead.

use std::path::{Path, PathBuf};

/// The repository root of this build (`CARGO_MANIFEST_DIR`).
pub fn crate_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A shipped file that is not where this build expects it: its path relative to the
/// repository root, where it was looked for, and the command-line option that names the file
/// explicitly.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "the shipped file {relative} is not at {} (this binary was built from {}, which has \
     moved or lost it); name the file with {option}",
    .path.display(),
    crate_root().display()
)]
pub struct MissingShippedFile {
    pub relative: String,
    pub path: PathBuf,
    pub option: String,
}

/// A file shipped with the repository, by its path relative to the repository root.
///
/// Errors name the file, the directory it was looked for in, and `option`, the command-line
/// option that names the file explicitly.
pub fn shipped(relative: &str, option: &str) -> Result<PathBuf, MissingShippedFile> {
    let path = crate_root().join(relative);
    if path.exists() {
        Ok(path)
    } else {
        Err(MissingShippedFile {
            relative: relative.to_owned(),
            path,
            option: option.to_owned(),
        })
    }
}

/// `path` made absolute (against the working directory) and, where it exists, canonical.
pub fn absolute(path: &Path) -> PathBuf {
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    abs.canonicalize().unwrap_or(abs)
}

/// `path` relative to the repository root when it lies below it (so that text written into
/// shipped files carries no machine-specific prefix), else `path` unchanged.
pub fn display_relative_to_crate(path: &Path) -> PathBuf {
    let abs = absolute(path);
    let root = crate_root()
        .canonicalize()
        .unwrap_or_else(|_| crate_root().to_path_buf());
    abs.strip_prefix(&root)
        .map(Path::to_path_buf)
        .unwrap_or(abs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_files_are_found_and_missing_ones_named() {
        let p = shipped("models/standard.toml", "--model").unwrap();
        assert!(p.is_absolute() && p.is_file());
        let e = shipped("models/no-such.toml", "--model")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("models/no-such.toml") && e.contains("--model"),
            "{e}"
        );
    }

    #[test]
    fn relative_display_strips_the_crate_root_only() {
        let inside = crate_root().join("data/geometry/gait10dof18musc_paths.toml");
        assert_eq!(
            display_relative_to_crate(&inside),
            PathBuf::from("data/geometry/gait10dof18musc_paths.toml")
        );
        let outside = Path::new("/definitely/elsewhere/x.toml");
        assert_eq!(display_relative_to_crate(outside), outside);
    }
}
