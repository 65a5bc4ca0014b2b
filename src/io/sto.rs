//! OpenSim storage (`.sto`) files: a header of `key=value` lines ended by `endheader`, then a
//! tab-separated table whose first column is `time`.
//!
//! The layout written is the one Moco's `MocoTrajectory::write` produces (header keys
//! `inDegrees`, `num_states`, `num_controls`, `num_multipliers`, `num_derivatives`,
//! `num_parameters`, `num_slacks`, `DataType`, `version`; columns `time`, the states, then the
//! controls), so that a file opens as a `MocoTrajectory` and, through its states, in the
//! OpenSim GUI. Numbers are written with Rust's shortest round-trip representation, so
//! [`read_sto`] gives back exactly the values written. The column names pedalopt uses and
//! their meaning are documented in `docs/OPENSIM.md`.

use super::{IoError, file_error};
use std::collections::BTreeMap;
use std::path::Path;

/// A `.sto` table: header keys, column names (the first is `time`) and rows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StoTable {
    /// `key=value` header lines, in the order written.
    pub header: Vec<(String, String)>,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl StoTable {
    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// A header value.
    pub fn header_value(&self, key: &str) -> Option<&str> {
        self.header
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The text of the file.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for (k, v) in &self.header {
            s += &format!("{k}={v}\n");
        }
        s += "endheader\n";
        s += &self.columns.join("\t");
        s.push('\n');
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(|x| format!("{x:?}")).collect();
            s += &cells.join("\t");
            s.push('\n');
        }
        s
    }
}

/// Write `table` to `path`.
pub fn write_sto(path: &Path, table: &StoTable) -> Result<(), IoError> {
    std::fs::write(path, table.to_text()).map_err(|e| file_error(path, e))
}

/// Read a `.sto` file (header, column names, numeric rows); errors name the line.
pub fn read_sto(path: &Path) -> Result<StoTable, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| file_error(path, e))?;
    parse_sto(&text)
        .map_err(|message| IoError::InvalidTable(format!("{}: {message}", path.display())))
}

/// Parse `.sto` text.
pub fn parse_sto(text: &str) -> Result<StoTable, String> {
    let mut lines = text.lines().enumerate();
    let mut header = Vec::new();
    let mut ended = false;
    for (_, line) in lines.by_ref() {
        let line = line.trim_end();
        if line == "endheader" {
            ended = true;
            break;
        }
        // A line without `=` is the table's name (older OpenSim files start with one).
        if let Some((k, v)) = line.split_once('=') {
            header.push((k.trim().to_string(), v.trim().to_string()));
        }
    }
    if !ended {
        return Err("no `endheader` line".into());
    }
    let (_, names) = lines.next().ok_or("no column names after `endheader`")?;
    let columns: Vec<String> = names.trim_end().split('\t').map(String::from).collect();
    if columns.first().map(String::as_str) != Some("time") {
        return Err(format!(
            "the first column is {:?}, not \"time\"",
            columns[0]
        ));
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .trim_end()
            .split('\t')
            .map(|c| {
                c.trim()
                    .parse::<f64>()
                    .map_err(|e| format!("line {}: {c:?}: {e}", i + 1))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        if row.len() != columns.len() {
            return Err(format!(
                "line {}: {} values for {} columns",
                i + 1,
                row.len(),
                columns.len()
            ));
        }
        rows.push(row);
    }
    let declared: BTreeMap<&str, &str> = header
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();
    if let Some(n) = declared.get("nRows").and_then(|n| n.parse::<usize>().ok())
        && n != rows.len()
    {
        return Err(format!("nRows={n} but {} rows", rows.len()));
    }
    Ok(StoTable {
        header,
        columns,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact_and_errors_name_the_line() {
        let t = StoTable {
            header: vec![
                ("inDegrees".into(), "no".into()),
                ("num_states".into(), "1".into()),
            ],
            columns: vec!["time".into(), "/jointset/a/b/value".into()],
            rows: vec![vec![0.0, 0.1], vec![0.5, -1.0 / 3.0]],
        };
        let back = parse_sto(&t.to_text()).unwrap();
        assert_eq!(back, t);
        assert_eq!(back.header_value("num_states"), Some("1"));
        assert_eq!(back.column("/jointset/a/b/value").unwrap()[1], -1.0 / 3.0);
        let bad = t.to_text().replace("-0.3333333333333333", "x");
        assert!(parse_sto(&bad).unwrap_err().contains("line 6"));
        assert!(parse_sto("a=b\n").unwrap_err().contains("endheader"));
        let short = t.to_text().replace("\t-0.3333333333333333", "");
        assert!(
            parse_sto(&short)
                .unwrap_err()
                .contains("1 values for 2 columns")
        );
    }
}
