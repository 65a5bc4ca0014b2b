//! Result directories that are complete or absent, and the provenance of results.
//!
//! - [`ResultDir`]: every command that writes a result directory checks the output location
//!   *before* any work ([`ResultDir::prepare`]: the parent is created, a temporary sibling
//!   `<out>.partial-<pid>` is created in it — which proves it writable — and an existing
//!   `<out>` is refused unless `--force`), writes into the temporary sibling
//!   ([`ResultDir::path`]) and renames it into place at the end ([`ResultDir::commit`]). A
//!   failure before the commit removes the temporary directory (when the value is dropped), so
//!   `<out>` is never half-written and an earlier result is never mixed with a new one.
//! - [`write_file_atomic`]: a single output file (model, report, `compare.md`, `verify.json`)
//!   written to a temporary sibling and renamed into place.
//! - [`Provenance`]: what every result records about how it was made — the model by absolute
//!   path and by a content hash ([`hash_file`], FNV-1a 64 of the file's bytes), the criterion,
//!   the settings and the tool version ([`tool_version`]).
//! - [`check_model`]: what every command that reads a result does before using it with a
//!   model: compare the model file's hash with the recorded one and refuse a mismatch, naming
//!   both files. Results written before hashes were recorded (no `provenance`) are accepted
//!   with a printed warning (they cannot be checked).

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The errors of result directories, output files and provenance checks. Each names the file
/// (and the command-line option, where there is one) it is about.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ResultDirError {
    /// A file to hash could not be read.
    #[error("cannot read {} to hash it: {source}", .path.display())]
    Hash {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The model file's contents differ from those the result was made with.
    #[error(
        "{} was made with model {recorded_path} ({recorded_hash}), but {} has different contents ({hash}); refusing to use a result with another model (give the model it was made with, e.g. --model {recorded_path})",
        .result.display(),
        .model.display()
    )]
    ModelMismatch {
        result: PathBuf,
        recorded_path: String,
        recorded_hash: String,
        model: PathBuf,
        hash: String,
    },
    /// The model file a result names is gone.
    #[error(
        "{} was made with model {}, which is not there any more; give the model with --model",
        .result.display(),
        .model.display()
    )]
    ModelMissing { result: PathBuf, model: PathBuf },
    /// An output path is the input file.
    #[error(
        "{what} {} is the input file {}; refusing to overwrite the input (choose another output path)",
        .out.display(),
        .input.display()
    )]
    OverwritesInput {
        what: String,
        out: PathBuf,
        input: PathBuf,
    },
    /// An output file path names a directory.
    #[error("{option} {} is a directory; give a file path", .out.display())]
    OutputIsDirectory { option: String, out: PathBuf },
    /// An output file exists and `--force` is not given.
    #[error(
        "{option} {} exists; refusing to replace it (add --force to replace it)",
        .out.display()
    )]
    OutputExists { option: String, out: PathBuf },
    /// The directory of an output file could not be created.
    #[error("cannot create the directory of {option} {}: {source}", .out.display())]
    OutputDirectory {
        option: String,
        out: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written (to its temporary sibling).
    #[error("cannot write {}: {source}", .path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A written file could not be renamed into place.
    #[error("cannot move {} into place: {source}", .path.display())]
    MoveFile {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A result directory path that does not name a directory (empty, `.`, `..`, `/`).
    #[error(
        "{option} {:?} does not name a directory to create (give e.g. out/run1)",
        .target.display().to_string()
    )]
    NotADirectoryName { option: String, target: PathBuf },
    /// A result directory path names an existing file.
    #[error(
        "{option} {} exists and is not a directory; refusing to replace it",
        .target.display()
    )]
    NotADirectory { option: String, target: PathBuf },
    /// A result directory exists and replacing it is not allowed.
    #[error(
        "{option} {} exists; refusing to replace an earlier result (add --force to replace it, or choose another directory)",
        .target.display()
    )]
    Exists { option: String, target: PathBuf },
    /// A directory to replace is not a pedalopt result (none of [`RESULT_MARKERS`] in it).
    #[error(
        "{option} {} exists and is not a pedalopt result directory (none of {} in it); refusing to delete it, even with --force",
        .target.display(),
        RESULT_MARKERS.join(", ")
    )]
    NotAResultDir { option: String, target: PathBuf },
    /// The parent of a result directory could not be created.
    #[error(
        "{option} {}: cannot create its parent directory {}: {source}",
        .target.display(),
        .parent.display()
    )]
    CreateParent {
        option: String,
        target: PathBuf,
        parent: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A temporary directory left by an earlier run could not be removed.
    #[error("cannot remove the stale temporary {}: {source}", .partial.display())]
    RemoveStale {
        partial: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The temporary directory could not be created (the location is not writable).
    #[error(
        "{option} {}: cannot write there (creating {} failed: {source})",
        .target.display(),
        .partial.display()
    )]
    NotWritable {
        option: String,
        target: PathBuf,
        partial: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The target appeared while the result was written (and replacing it is not allowed).
    #[error(
        "{} appeared while this result was written; the result stays in {}",
        .target.display(),
        .partial.display()
    )]
    AppearedMeanwhile { target: PathBuf, partial: PathBuf },
    /// The earlier result could not be moved aside.
    #[error("cannot move the earlier {} aside: {source}", .target.display())]
    MoveAside {
        target: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The finished directory could not be renamed into place.
    #[error(
        "cannot move {} into place as {}: {source}",
        .partial.display(),
        .target.display()
    )]
    Commit {
        partial: PathBuf,
        target: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

pub use crate::hash::hash_bytes;

/// [`hash_bytes`] of a file's contents.
pub fn hash_file(path: &Path) -> Result<String, ResultDirError> {
    let bytes = std::fs::read(path).map_err(|source| ResultDirError::Hash {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(hash_bytes(&bytes))
}

pub use crate::paths::absolute;

/// Canonical form of a path that may not exist yet: its parent canonicalised, plus its name.
pub fn canonical_target(path: &Path) -> PathBuf {
    let abs = absolute(path);
    if abs.exists() {
        return abs;
    }
    match (abs.parent(), abs.file_name()) {
        (Some(p), Some(n)) => absolute(p).join(n),
        _ => abs,
    }
}

/// Name and version of this build, recorded in every summary ([`Provenance::tool`]) and in
/// the files and reports the commands write.
pub fn tool_version() -> String {
    format!("pedalopt {}", env!("CARGO_PKG_VERSION"))
}

/// How a result was made, recorded in its `solution.json` and `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The model file by absolute path.
    pub model_path: String,
    /// [`hash_bytes`] of the model file's contents as the run loaded them
    /// ([`crate::model::Model::source_hash`]).
    pub model_hash: String,
    /// The criterion's name (`ACT10`, …), where the result has one.
    #[serde(default)]
    pub criterion: Option<String>,
    /// Settings of the run (command-specific).
    #[serde(default)]
    pub settings: serde_json::Value,
    /// Name and version of the tool that wrote the result.
    pub tool: String,
}

impl Provenance {
    /// The provenance of a result made from the model file `model`. `loaded_hash` is the hash
    /// of the bytes the run parsed ([`crate::model::Model::source_hash`]), so that a file
    /// edited during the run is not recorded with its new contents; without it (a model not
    /// read from text) the file is hashed now.
    pub fn new(
        model: &Path,
        loaded_hash: Option<&str>,
        criterion: Option<&str>,
        settings: serde_json::Value,
    ) -> Result<Provenance, ResultDirError> {
        let model_hash = match loaded_hash {
            Some(h) => h.to_string(),
            None => hash_file(model)?,
        };
        Ok(Provenance {
            model_path: absolute(model).display().to_string(),
            model_hash,
            criterion: criterion.map(String::from),
            settings,
            tool: tool_version(),
        })
    }
}

/// Check that `model` is the model a result was made with. `result` names the result file
/// (for messages), `recorded` is its provenance (`None` for files written before hashes were
/// recorded: accepted with a warning on stderr).
pub fn check_model(
    result: &Path,
    recorded: Option<&Provenance>,
    model: &Path,
) -> Result<(), ResultDirError> {
    let Some(p) = recorded else {
        eprintln!(
            "warning: {} records no model hash (written by an older pedalopt); cannot check that it was made with {}",
            result.display(),
            model.display()
        );
        return Ok(());
    };
    let hash = hash_file(model)?;
    if hash != p.model_hash {
        return Err(ResultDirError::ModelMismatch {
            result: result.to_path_buf(),
            recorded_path: p.model_path.clone(),
            recorded_hash: p.model_hash.clone(),
            model: model.to_path_buf(),
            hash,
        });
    }
    Ok(())
}

/// The model file a result names: its recorded absolute path (or, for older files, the path as
/// recorded), which must exist.
pub fn recorded_model(
    result: &Path,
    recorded: Option<&Provenance>,
    legacy: &str,
) -> Result<PathBuf, ResultDirError> {
    let path = PathBuf::from(recorded.map(|p| p.model_path.as_str()).unwrap_or(legacy));
    if !path.is_file() {
        return Err(ResultDirError::ModelMissing {
            result: result.to_path_buf(),
            model: path,
        });
    }
    Ok(path)
}

/// Refuse to write `out` over the input file `input` (compared as canonical paths).
pub fn refuse_overwrite_of_input(
    out: &Path,
    input: &Path,
    what: &str,
) -> Result<(), ResultDirError> {
    if canonical_target(out) == canonical_target(input) {
        return Err(ResultDirError::OverwritesInput {
            what: what.to_string(),
            out: out.to_path_buf(),
            input: input.to_path_buf(),
        });
    }
    Ok(())
}

/// Refuse an existing output file unless `force`; create its parent directory.
pub fn check_output_file(out: &Path, force: bool, option: &str) -> Result<(), ResultDirError> {
    if out.is_dir() {
        return Err(ResultDirError::OutputIsDirectory {
            option: option.to_string(),
            out: out.to_path_buf(),
        });
    }
    if out.exists() && !force {
        return Err(ResultDirError::OutputExists {
            option: option.to_string(),
            out: out.to_path_buf(),
        });
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| ResultDirError::OutputDirectory {
            option: option.to_string(),
            out: out.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// Write `contents` to `path` through a temporary sibling renamed into place.
pub fn write_file_atomic(path: &Path, contents: &[u8]) -> Result<(), ResultDirError> {
    let tmp = sibling(path, "partial");
    std::fs::write(&tmp, contents).map_err(|source| ResultDirError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        ResultDirError::MoveFile {
            path: path.to_path_buf(),
            source,
        }
    })
}

fn sibling(path: &Path, tag: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!("{name}.{tag}-{}", std::process::id()))
}

/// Files of which one marks a directory as a pedalopt result (`summary.json` of solve,
/// simulate, anneal, torque-angle; `report.md` of the studies; `reference_channels.csv` of
/// reference; `sweep.json` of a sweep and `job.json` of one of its jobs).
pub const RESULT_MARKERS: [&str; 5] = [
    "summary.json",
    "report.md",
    "reference_channels.csv",
    "sweep.json",
    "job.json",
];

/// Whether `dir` is a pedalopt result directory (or empty): only such a directory is replaced
/// by `--force`, so that a mistyped `--out models --force` cannot delete other files.
pub fn is_result_dir(dir: &Path) -> bool {
    RESULT_MARKERS.iter().any(|m| dir.join(m).is_file())
        || std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none())
}

/// A result directory being written: see the module documentation.
#[derive(Debug)]
pub struct ResultDir {
    target: PathBuf,
    partial: PathBuf,
    replace: bool,
    keep_on_drop: bool,
    committed: bool,
}

impl ResultDir {
    /// Check the output location and create the temporary directory. `option` names the
    /// command-line option (for messages); `replace` allows replacing an existing `target`
    /// (`--force`, or `--resume` of the run stored there).
    pub fn prepare(
        target: &Path,
        replace: bool,
        option: &str,
    ) -> Result<ResultDir, ResultDirError> {
        let option_and_target = || (option.to_string(), target.to_path_buf());
        if target.as_os_str().is_empty() || target.file_name().is_none() {
            let (option, target) = option_and_target();
            return Err(ResultDirError::NotADirectoryName { option, target });
        }
        if target.exists() {
            if !target.is_dir() {
                let (option, target) = option_and_target();
                return Err(ResultDirError::NotADirectory { option, target });
            }
            if !replace {
                let (option, target) = option_and_target();
                return Err(ResultDirError::Exists { option, target });
            }
            if !is_result_dir(target) {
                let (option, target) = option_and_target();
                return Err(ResultDirError::NotAResultDir { option, target });
            }
        }
        if let Some(parent) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|source| {
                let (option, target) = option_and_target();
                ResultDirError::CreateParent {
                    option,
                    target,
                    parent: parent.to_path_buf(),
                    source,
                }
            })?;
        }
        let partial = sibling(target, "partial");
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(|source| ResultDirError::RemoveStale {
                partial: partial.clone(),
                source,
            })?;
        }
        std::fs::create_dir(&partial).map_err(|source| {
            let (option, target) = option_and_target();
            ResultDirError::NotWritable {
                option,
                target,
                partial: partial.clone(),
                source,
            }
        })?;
        Ok(ResultDir {
            target: target.to_path_buf(),
            partial,
            replace,
            keep_on_drop: false,
            committed: false,
        })
    }

    /// The temporary directory to write into.
    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// The final location.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Keep the temporary directory when the result is not committed (e.g. it holds an
    /// annealing checkpoint worth resuming from).
    pub fn keep_on_failure(&mut self) {
        self.keep_on_drop = true;
    }

    /// Move the finished directory into place (replacing an earlier one if allowed).
    pub fn commit(mut self) -> Result<PathBuf, ResultDirError> {
        let mut old = None;
        if self.target.exists() {
            if !self.replace {
                return Err(ResultDirError::AppearedMeanwhile {
                    target: self.target.clone(),
                    partial: self.partial.clone(),
                });
            }
            let o = sibling(&self.target, "old");
            std::fs::rename(&self.target, &o).map_err(|source| ResultDirError::MoveAside {
                target: self.target.clone(),
                source,
            })?;
            old = Some(o);
        }
        std::fs::rename(&self.partial, &self.target).map_err(|source| {
            if let Some(o) = &old {
                let _ = std::fs::rename(o, &self.target);
            }
            ResultDirError::Commit {
                partial: self.partial.clone(),
                target: self.target.clone(),
                source,
            }
        })?;
        if let Some(o) = old {
            let _ = std::fs::remove_dir_all(o);
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for ResultDir {
    fn drop(&mut self) {
        if !self.committed && !self.keep_on_drop {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A result records the hash of the model text the run parsed, not of the file as it is
    /// when the result is written: a model file edited during a run does not lend the result
    /// its new hash.
    #[test]
    fn provenance_records_the_loaded_model_not_the_file_now() {
        let dir = crate::test_scratch::Scratch::new("provenance");
        let path = dir.join("model.toml");
        let standard =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/standard.toml");
        let text = std::fs::read_to_string(standard).unwrap();
        std::fs::write(&path, &text).unwrap();
        let model = crate::model::Model::load(&path).unwrap();
        assert_eq!(
            model.source_hash.as_deref(),
            Some(hash_file(&path).unwrap().as_str())
        );
        std::fs::write(&path, format!("{text}\n# edited during the run\n")).unwrap();
        let p = Provenance::new(
            &path,
            model.source_hash.as_deref(),
            None,
            serde_json::json!({}),
        )
        .unwrap();
        assert_eq!(p.model_hash, hash_bytes(text.as_bytes()));
        assert_ne!(p.model_hash, hash_file(&path).unwrap());
        // Without a loaded hash the file is hashed as it is now.
        let p = Provenance::new(&path, None, None, serde_json::json!({})).unwrap();
        assert_eq!(p.model_hash, hash_file(&path).unwrap());
    }

    /// Refusals that no command-line test reaches: an output file path that is a directory, a
    /// result directory path that is a file or names no directory, a recorded model that is
    /// gone. Each names the option and the path.
    #[test]
    fn refusals_name_the_option_and_the_path() {
        let dir = crate::test_scratch::Scratch::new("result-dir");
        let e = check_output_file(&dir, true, "--report").unwrap_err();
        assert!(matches!(e, ResultDirError::OutputIsDirectory { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "--report {} is a directory; give a file path",
                dir.display()
            )
        );
        let file = dir.join("a_file");
        std::fs::write(&file, "keep").unwrap();
        let e = check_output_file(&file, false, "--out").unwrap_err();
        assert!(matches!(e, ResultDirError::OutputExists { .. }), "{e}");
        assert!(check_output_file(&file, true, "--out").is_ok());
        let e = ResultDir::prepare(&file, true, "--out").unwrap_err();
        assert!(matches!(e, ResultDirError::NotADirectory { .. }), "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "--out {} exists and is not a directory; refusing to replace it",
                file.display()
            )
        );
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep");
        let e = ResultDir::prepare(Path::new(".."), true, "--out").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--out \"..\" does not name a directory to create (give e.g. out/run1)"
        );
        let gone = dir.join("gone.toml");
        let e = recorded_model(&file, None, gone.to_str().unwrap()).unwrap_err();
        assert!(matches!(e, ResultDirError::ModelMissing { .. }), "{e}");
        assert!(e.to_string().contains("gone.toml"), "{e}");
    }
}
