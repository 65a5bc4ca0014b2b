//! `docs/VALIDATION.md`'s predictive section of the standard model is what `pedalopt validate
//! --predictions` writes today: it re-solves Study One's six criteria at N = 50 (about 30 s)
//! and compares the section: its text, the reference's numbers and the ACT10 and STRESS10
//! rows and profile columns exactly; the other four criteria (ENERGY and FDOT have local
//! optima within 0.5 % that round-off on another machine's BLAS can choose between) by their
//! rows' presence and status. (The park2022 section is written by the same code; its ACT10 has
//! local optima too, docs/MODEL.md, so it is not re-solved here.) The rest of the document is
//! checked without solves in `commands::validate`'s unit test.

mod support;

use pedalopt::commands::validate_predictions::PREDICTION_CRITERIA;
use support::cli::pedalopt_ok;

fn section<'a>(text: &'a str, model: &str) -> Vec<&'a str> {
    let start = format!("<!-- predictions: {model} -->");
    let end = format!("<!-- end predictions: {model} -->");
    let lines: Vec<&str> = text.lines().collect();
    let a = lines
        .iter()
        .position(|l| *l == start)
        .unwrap_or_else(|| panic!("no `{start}`"));
    let b = lines
        .iter()
        .position(|l| *l == end)
        .unwrap_or_else(|| panic!("no `{end}`"));
    lines[a..=b].to_vec()
}

/// The cells of a Markdown table row (without the outer pipes), or None for other lines.
fn cells(line: &str) -> Option<Vec<&str>> {
    let inner = line.strip_prefix('|')?.strip_suffix('|')?;
    Some(inner.split('|').map(str::trim).collect())
}

/// Criteria compared to the digit.
const EXACT: [&str; 2] = ["ACT10", "STRESS10"];

#[test]
fn the_standard_models_predictive_section_is_the_commands_output() {
    let out = pedalopt_ok(["validate", "models/standard.toml", "--predictions"]);
    let fresh = String::from_utf8(out.stdout).unwrap();
    let shipped = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/VALIDATION.md"),
    )
    .unwrap();
    let (now, doc) = (
        section(&fresh, "models/standard.toml"),
        section(&shipped, "models/standard.toml"),
    );
    let stale = "regenerate it with `pedalopt validate models/standard.toml models/park2022.toml \
                 --predictions > docs/VALIDATION.md`";
    assert!(now.len() > 20, "{now:?}");
    assert_eq!(now.len(), doc.len(), "{stale}");
    // The profile table's columns: its header names the criteria.
    let mut profile_columns: Vec<usize> = Vec::new();
    let mut rows_seen = 0;
    for (k, (a, b)) in now.iter().zip(&doc).enumerate() {
        let where_ =
            format!("docs/VALIDATION.md line {k} of the standard model's predictive section");
        match (cells(a), cells(b)) {
            (Some(ca), Some(cb)) if ca.first() == Some(&"crank [deg]") => {
                assert_eq!(ca, cb, "{where_}: {stale}");
                profile_columns = (0..ca.len())
                    .filter(|&i| i < 2 || EXACT.contains(&ca[i]))
                    .collect();
            }
            (Some(ca), Some(cb)) if !profile_columns.is_empty() && ca[0].parse::<u32>().is_ok() => {
                for &i in &profile_columns {
                    assert_eq!(ca[i], cb[i], "{where_}, column {i}: {stale}");
                }
            }
            (Some(ca), Some(cb))
                if ca.len() > 2 && is_study_one_criterion(ca[0]) && !EXACT.contains(&ca[0]) =>
            {
                assert_eq!(ca[0], cb[0], "{where_}: {stale}");
                assert_eq!(ca[1], "optimal", "{where_}: {a}");
                rows_seen += 1;
            }
            _ => {
                assert_eq!(a, b, "{where_} is stale: {stale}");
                if EXACT.iter().any(|c| a.starts_with(&format!("| {c} |"))) {
                    rows_seen += 1;
                }
            }
        }
    }
    assert_eq!(
        rows_seen,
        PREDICTION_CRITERIA.len(),
        "one row per criterion"
    );
    assert_eq!(profile_columns.len(), 2 + EXACT.len());
}

/// Is this the label of one of the criteria the command solves?
fn is_study_one_criterion(label: &str) -> bool {
    PREDICTION_CRITERIA.iter().any(|(_, _, l)| *l == label)
}
