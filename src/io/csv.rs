//! CSV time series: a header row of named columns followed by rows of `f64`.
//!
//! # Format
//!
//! ```text
//! # optional comment lines, each starting with '#'
//! crank_deg,hip_flexion_deg,crank_torque
//! 0,35.25,1.0000000000000002
//! 1,35.5,NaN
//! ```
//!
//! - Lines end with `\n`. The reader also accepts `\r\n`.
//! - Comment lines start with `#`. The writer puts them before the header. The reader skips
//!   them anywhere, keeps the ones before the header in [`Table::comments`], and skips blank
//!   lines too.
//! - Column names are non-empty and unique. They contain no `,`, `"`, line break or leading or
//!   trailing white space, and they do not start with `#`.
//! - **Numbers are written in shortest round-trip form** ([`format_value`]). This is Rust's
//!   own `f64` formatting (`{}` or `{:e}`), implemented in `core` without the platform's C
//!   library, so the same value gives the same text on every platform. Reading the text back
//!   gives the identical `f64`, bit for bit. No digits are lost, which matters for warm starts
//!   from a previous solution.
//! - Non-finite values are written as `NaN`, `inf` and `-inf`, and the reader reads them back.
//!   Writing does not reject them. Call [`Table::check_finite`] to get an error that names the
//!   first offending column and row.

use std::fmt::Write as _;
use std::path::Path;

use super::{IoError, file_error};

/// A table of named `f64` columns of equal length, stored column by column.
#[derive(Debug, Clone, Default)]
pub struct Table {
    origin: String,
    comments: Vec<String>,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table. Add columns with [`Table::push_column`].
    pub fn new() -> Self {
        Self {
            origin: "table".to_owned(),
            ..Self::default()
        }
    }

    /// Adds a comment line, written as `# text` before the header. The text must not contain a
    /// line break.
    pub fn push_comment(&mut self, text: impl Into<String>) -> Result<(), IoError> {
        let text = text.into();
        if text.contains(['\n', '\r']) {
            return Err(IoError::InvalidTable(format!(
                "comment {text:?} contains a line break"
            )));
        }
        self.comments.push(text);
        Ok(())
    }

    /// Appends a column. The name must be valid (see the module docs) and not already present.
    /// All columns must have the same length.
    pub fn push_column(
        &mut self,
        name: impl Into<String>,
        values: Vec<f64>,
    ) -> Result<(), IoError> {
        let name = name.into();
        validate_name(&name).map_err(|e| IoError::InvalidTable(e.to_string()))?;
        if self.names.contains(&name) {
            return Err(IoError::InvalidTable(format!("duplicate column `{name}`")));
        }
        if let Some(first) = self.columns.first()
            && first.len() != values.len()
        {
            return Err(IoError::InvalidTable(format!(
                "column `{name}` has {} rows, but column `{}` has {}",
                values.len(),
                self.names[0],
                first.len()
            )));
        }
        self.names.push(name);
        self.columns.push(values);
        Ok(())
    }

    /// Where the table came from: the file path for tables that were read, or `"table"`.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The comment lines, without the leading `#` and one following space.
    pub fn comments(&self) -> &[String] {
        &self.comments
    }

    /// The column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of columns.
    pub fn n_columns(&self) -> usize {
        self.names.len()
    }

    /// The number of data rows (0 if the table has no columns).
    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether the table has a column of this name.
    pub fn has_column(&self, name: &str) -> bool {
        self.names.iter().any(|n| n == name)
    }

    /// The column of this name, or an error that names it and lists the columns present.
    pub fn column(&self, name: &str) -> Result<&[f64], IoError> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
            .ok_or_else(|| IoError::MissingColumn {
                origin: self.origin.clone(),
                name: name.to_owned(),
                available: self.names.clone(),
            })
    }

    /// All columns, in file order, paired with their names.
    pub fn columns(&self) -> impl Iterator<Item = (&str, &[f64])> {
        self.names
            .iter()
            .map(String::as_str)
            .zip(self.columns.iter().map(Vec::as_slice))
    }

    /// `Ok` if every value is finite. Otherwise the error names the first offending value,
    /// scanning row by row and, within a row, column by column. Rows are 0-based data rows.
    pub fn check_finite(&self) -> Result<(), IoError> {
        for row in 0..self.n_rows() {
            for (name, col) in self.columns() {
                if !col[row].is_finite() {
                    return Err(IoError::NonFinite {
                        column: name.to_owned(),
                        row,
                        value: col[row],
                    });
                }
            }
        }
        Ok(())
    }

    /// The table as CSV text, in the format of the module docs. A table without columns is an
    /// error, because its file could not be read back.
    pub fn to_csv_string(&self) -> Result<String, IoError> {
        if self.names.is_empty() {
            return Err(IoError::InvalidTable(
                "a table needs at least one column".into(),
            ));
        }
        let mut out = String::new();
        for c in &self.comments {
            if c.is_empty() {
                out.push_str("#\n");
            } else {
                let _ = writeln!(out, "# {c}");
            }
        }
        out.push_str(&self.names.join(","));
        out.push('\n');
        for row in 0..self.n_rows() {
            for (j, col) in self.columns.iter().enumerate() {
                if j > 0 {
                    out.push(',');
                }
                out.push_str(&format_value(col[row]));
            }
            out.push('\n');
        }
        Ok(out)
    }
}

/// Formats one value the way the CSV writer does: shortest round-trip decimal.
///
/// Zero and magnitudes in `[1e-4, 1e15)` are written positionally (`{}`: `32.6544`, `-0.001`,
/// `1e15` would be `1000000000000000`). Smaller and larger magnitudes use exponent notation
/// (`{:e}`: `1.5e-7`, `2.25e20`), so no field runs to hundreds of digits. Non-finite values
/// are written as `NaN`, `inf` and `-inf`. Both forms are the shortest digit strings that
/// parse back to the same `f64`.
pub fn format_value(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Writes `table` to `path`, replacing the file if it exists. The parent directory must exist.
pub fn write_csv(path: impl AsRef<Path>, table: &Table) -> Result<(), IoError> {
    let path = path.as_ref();
    let text = table.to_csv_string()?;
    std::fs::write(path, text).map_err(|e| file_error(path, e))
}

/// Reads a CSV file written by [`write_csv`] (or any file in the same format).
pub fn read_csv(path: impl AsRef<Path>) -> Result<Table, IoError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| file_error(path, e))?;
    read_csv_str(&text, &path.display().to_string())
}

/// Parses CSV text. `origin` names the source in error messages (e.g. the file path).
pub fn read_csv_str(text: &str, origin: &str) -> Result<Table, IoError> {
    let parse_err = |line: usize, column: Option<&str>, message: String| IoError::CsvParse {
        origin: origin.to_owned(),
        line,
        column: column.map(str::to_owned),
        message,
    };
    let mut table = Table {
        origin: origin.to_owned(),
        ..Table::default()
    };
    let mut header_seen = false;
    for (index, raw_line) in text.split('\n').enumerate() {
        let line_no = index + 1;
        let line = raw_line.strip_suffix('\r').unwrap_or(raw_line);
        if line.trim().is_empty() {
            continue;
        }
        if let Some(comment) = line.trim_start().strip_prefix('#') {
            if !header_seen {
                let comment = comment.strip_prefix(' ').unwrap_or(comment);
                table.comments.push(comment.to_owned());
            }
            continue;
        }
        if !header_seen {
            for name in line.split(',').map(str::trim) {
                validate_name(name).map_err(|e| parse_err(line_no, None, e.to_string()))?;
                if table.names.iter().any(|n| n == name) {
                    return Err(parse_err(
                        line_no,
                        Some(name),
                        "duplicate column name in header".into(),
                    ));
                }
                table.names.push(name.to_owned());
            }
            table.columns = vec![Vec::new(); table.names.len()];
            header_seen = true;
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != table.names.len() {
            return Err(parse_err(
                line_no,
                None,
                format!(
                    "row has {} fields, the header has {} columns",
                    fields.len(),
                    table.names.len()
                ),
            ));
        }
        for (j, field) in fields.iter().enumerate() {
            let field = field.trim();
            let value: f64 = field.parse().map_err(|_| {
                parse_err(
                    line_no,
                    Some(&table.names[j]),
                    format!("cannot parse {field:?} as a number"),
                )
            })?;
            table.columns[j].push(value);
        }
    }
    if !header_seen {
        return Err(parse_err(
            text.split('\n').count(),
            None,
            "no header row".into(),
        ));
    }
    Ok(table)
}

/// Why a column name is not valid (its text becomes the message of an [`IoError`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum ColumnNameError {
    #[error("empty column name")]
    Empty,
    #[error("column name {0:?} has leading or trailing white space")]
    WhiteSpace(String),
    #[error("column name {0:?} starts with '#'")]
    Hash(String),
    #[error("column name {0:?} contains a comma, quote or line break")]
    Separator(String),
}

fn validate_name(name: &str) -> Result<(), ColumnNameError> {
    if name.is_empty() {
        return Err(ColumnNameError::Empty);
    }
    if name.trim() != name {
        return Err(ColumnNameError::WhiteSpace(name.to_owned()));
    }
    if name.starts_with('#') {
        return Err(ColumnNameError::Hash(name.to_owned()));
    }
    if name.contains([',', '"', '\n', '\r']) {
        return Err(ColumnNameError::Separator(name.to_owned()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_column_names_are_refused_by_name() {
        let refused = |name: &str| {
            let mut t = Table::default();
            t.push_column(name, vec![1.0]).unwrap_err().to_string()
        };
        assert_eq!(refused(""), "invalid table: empty column name");
        assert_eq!(
            refused(" t"),
            "invalid table: column name \" t\" has leading or trailing white space"
        );
        assert_eq!(
            refused("#t"),
            "invalid table: column name \"#t\" starts with '#'"
        );
        assert_eq!(
            refused("a\"b"),
            "invalid table: column name \"a\\\"b\" contains a comma, quote or line break"
        );
        let e = read_csv_str("time,,x\n1,2,3\n", "t.csv").unwrap_err();
        assert_eq!(e.to_string(), "t.csv, line 1: empty column name");
    }

    #[test]
    fn values_round_trip_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1 + 0.2,
            -32.6544,
            1e-4,
            9.99e-5,
            1e15,
            123_456_789.123_456_78,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -1.0 / 3.0,
            std::f64::consts::PI,
        ];
        for &v in &values {
            let text = format_value(v);
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} -> {text}");
            assert!(text.len() < 30, "{text}");
        }
        assert_eq!(format_value(32.6544), "32.6544");
        assert_eq!(format_value(1.5e-7), "1.5e-7");
        assert_eq!(format_value(2.25e20), "2.25e20");
        assert_eq!(format_value(f64::NAN), "NaN");
        assert_eq!(format_value(f64::NEG_INFINITY), "-inf");
    }
}
