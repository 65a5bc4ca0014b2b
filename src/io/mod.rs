//! Output (and warm-start input) file formats: CSV time series, JSON documents and SVG plots.
//!
//! - [`csv`]: a table of named `f64` columns. Numbers are written in shortest round-trip form,
//!   and the module can read its own files back (for warm starts).
//! - [`json`]: pretty JSON with a deterministic key order and a trailing newline.
//! - [`plot`]: SVG figures with a grid of panels, legends, axis labels and shaded ±SD bands.
//!
//! Every error says which file, column or row it is about ([`IoError`]).

pub mod csv;
pub mod json;
pub mod plot;
pub mod result_dir;
pub mod sto;

use std::path::{Path, PathBuf};

pub use self::csv::{Table, read_csv, read_csv_str, write_csv};
pub use self::json::{read_json, write_json_pretty};
pub use self::plot::{Band, Figure, Panel, Series, Style, render_svg, write_svg};

/// The errors of the `io` module.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused to read or write a file.
    #[error("{path}: {source}")]
    File {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A CSV text does not follow the format. `line` is 1-based and counts every line of the
    /// text, comment lines included.
    #[error("{origin}, line {line}{}: {message}", column.as_ref().map(|c| format!(", column `{c}`")).unwrap_or_default())]
    CsvParse {
        origin: String,
        line: usize,
        column: Option<String>,
        message: String,
    },
    /// A column asked for by name is not in the table.
    #[error("{origin}: no column `{name}` (columns present: {})", available.join(", "))]
    MissingColumn {
        origin: String,
        name: String,
        available: Vec<String>,
    },
    /// A table holds a NaN or an infinity. `row` is the 0-based data row (the header does not
    /// count).
    #[error("column `{column}`, row {row}: value {value} is not finite")]
    NonFinite {
        column: String,
        row: usize,
        value: f64,
    },
    /// A table cannot be built as asked (bad column name, columns of unequal length, ...).
    #[error("invalid table: {0}")]
    InvalidTable(String),
    /// JSON could not be serialised, or a file could not be parsed as the expected type.
    #[error("{path}: JSON: {source}")]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// A figure could not be drawn as described.
    #[error("plot: {0}")]
    Plot(String),
}

pub(crate) fn file_error(path: &Path, source: std::io::Error) -> IoError {
    IoError::File {
        path: path.to_path_buf(),
        source,
    }
}
