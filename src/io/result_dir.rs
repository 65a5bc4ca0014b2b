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

/// FNV-1a 64 of `bytes`, as `fnv1a64:<16 hex digits>`.
pub fn hash_bytes(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// [`hash_bytes`] of a file's contents.
pub fn hash_file(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("cannot read {} to hash it: {e}", path.display()))?;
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
    /// [`hash_file`] of the model file when the result was made.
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
    /// The provenance of a result made from `model` now.
    pub fn new(
        model: &Path,
        criterion: Option<&str>,
        settings: serde_json::Value,
    ) -> Result<Provenance, String> {
        Ok(Provenance {
            model_path: absolute(model).display().to_string(),
            model_hash: hash_file(model)?,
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
) -> Result<(), String> {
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
        return Err(format!(
            "{} was made with model {} ({}), but {} has different contents ({}); refusing to use a result with another model (give the model it was made with, e.g. --model {})",
            result.display(),
            p.model_path,
            p.model_hash,
            model.display(),
            hash,
            p.model_path
        ));
    }
    Ok(())
}

/// The model file a result names: its recorded absolute path (or, for older files, the path as
/// recorded), which must exist.
pub fn recorded_model(
    result: &Path,
    recorded: Option<&Provenance>,
    legacy: &str,
) -> Result<PathBuf, String> {
    let path = PathBuf::from(recorded.map(|p| p.model_path.as_str()).unwrap_or(legacy));
    if !path.is_file() {
        return Err(format!(
            "{} was made with model {}, which is not there any more; give the model with --model",
            result.display(),
            path.display()
        ));
    }
    Ok(path)
}

/// Refuse to write `out` over the input file `input` (compared as canonical paths).
pub fn refuse_overwrite_of_input(out: &Path, input: &Path, what: &str) -> Result<(), String> {
    if canonical_target(out) == canonical_target(input) {
        return Err(format!(
            "{what} {} is the input file {}; refusing to overwrite the input (choose another output path)",
            out.display(),
            input.display()
        ));
    }
    Ok(())
}

/// Refuse an existing output file unless `force`; create its parent directory.
pub fn check_output_file(out: &Path, force: bool, option: &str) -> Result<(), String> {
    if out.is_dir() {
        return Err(format!(
            "{option} {} is a directory; give a file path",
            out.display()
        ));
    }
    if out.exists() && !force {
        return Err(format!(
            "{option} {} exists; refusing to replace it (add --force to replace it)",
            out.display()
        ));
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            format!(
                "cannot create the directory of {} {}: {e}",
                option,
                out.display()
            )
        })?;
    }
    Ok(())
}

/// Write `contents` to `path` through a temporary sibling renamed into place.
pub fn write_file_atomic(path: &Path, contents: &[u8]) -> Result<(), String> {
    let tmp = sibling(path, "partial");
    std::fs::write(&tmp, contents).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot move {} into place: {e}", path.display())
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
/// reference).
pub const RESULT_MARKERS: [&str; 3] = ["summary.json", "report.md", "reference_channels.csv"];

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
    pub fn prepare(target: &Path, replace: bool, option: &str) -> Result<ResultDir, String> {
        if target.as_os_str().is_empty() || target.file_name().is_none() {
            return Err(format!(
                "{option} {:?} does not name a directory to create (give e.g. out/run1)",
                target.display().to_string()
            ));
        }
        if target.exists() {
            if !target.is_dir() {
                return Err(format!(
                    "{option} {} exists and is not a directory; refusing to replace it",
                    target.display()
                ));
            }
            if !replace {
                return Err(format!(
                    "{option} {} exists; refusing to replace an earlier result (add --force to replace it, or choose another directory)",
                    target.display()
                ));
            }
            if !is_result_dir(target) {
                return Err(format!(
                    "{option} {} exists and is not a pedalopt result directory (none of {} in it); refusing to delete it, even with --force",
                    target.display(),
                    RESULT_MARKERS.join(", ")
                ));
            }
        }
        if let Some(parent) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| {
                format!(
                    "{option} {}: cannot create its parent directory {}: {e}",
                    target.display(),
                    parent.display()
                )
            })?;
        }
        let partial = sibling(target, "partial");
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(|e| {
                format!(
                    "cannot remove the stale temporary {}: {e}",
                    partial.display()
                )
            })?;
        }
        std::fs::create_dir(&partial).map_err(|e| {
            format!(
                "{option} {}: cannot write there (creating {} failed: {e})",
                target.display(),
                partial.display()
            )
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
    pub fn commit(mut self) -> Result<PathBuf, String> {
        let mut old = None;
        if self.target.exists() {
            if !self.replace {
                return Err(format!(
                    "{} appeared while this result was written; the result stays in {}",
                    self.target.display(),
                    self.partial.display()
                ));
            }
            let o = sibling(&self.target, "old");
            std::fs::rename(&self.target, &o).map_err(|e| {
                format!(
                    "cannot move the earlier {} aside: {e}",
                    self.target.display()
                )
            })?;
            old = Some(o);
        }
        std::fs::rename(&self.partial, &self.target).map_err(|e| {
            if let Some(o) = &old {
                let _ = std::fs::rename(o, &self.target);
            }
            format!(
                "cannot move {} into place as {}: {e}",
                self.partial.display(),
                self.target.display()
            )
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

    #[test]
    fn fnv1a_known_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(hash_bytes(b""), "fnv1a64:cbf29ce484222325");
        assert_eq!(hash_bytes(b"a"), "fnv1a64:af63dc4c8601ec8c");
        assert_eq!(hash_bytes(b"foobar"), "fnv1a64:85944171f73967e8");
    }
}
