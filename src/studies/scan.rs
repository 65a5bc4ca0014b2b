//! Criterion parameter scans of Study One (`pedalopt study one --criterion FILE --scan
//! TERM.PARAM=V1,V2,…`): one free weight, exponent or reference moment of a user's criterion
//! varied over the given values, each point a criterion of its own, solved warm-started from
//! its neighbour along the scan and reported as curves of the tracking RMSD and the metabolic
//! power against the parameter.
//!
//! # The scan specification
//! `TERM.PARAM=V1,V2,…` where
//! - `TERM` selects one `[[term]]` of the criterion file: its `kind` (e.g. `stress`; the file
//!   must have exactly one term of that kind) or its 1-based position (`2`);
//! - `PARAM` is `exponent`, `weight` or `reference_moment`;
//! - the values are finite numbers, at least two, all different; the scan runs through them
//!   in the order given (each point starts from the previous one's optimum).
//!
//! A scan applies to every `--criterion` file that has the selected term; one that no file
//! has is refused before any solve.
//!
//! # Exponent scans keep the term's normalisation
//! A power term's weight is normalised for its exponent (`weight = w0 · 0.3^(p0 − p)`,
//! [`crate::criteria::config::reweight_for_exponent`], as the presets' `1 / (18 · 0.3^p)`): without
//! it, raising the exponent of a term of typical size 0.3 from 2 to 10 would shrink it by
//! 0.3^8 ≈ 7e-5 against the criterion's other terms, and the scan would measure the change of
//! the terms' balance rather than of the exponent. Each point's criterion file, with the
//! weight it used, is written into the study (`scan/<label>.toml`).

use crate::criteria::{CriterionConfig, TermConfig};
use std::str::FromStr;

/// Which term of a criterion a scan varies.
#[derive(Debug, Clone, PartialEq)]
pub enum TermSelector {
    /// The only term of this kind.
    Kind(String),
    /// The term at this 1-based position.
    Position(usize),
}

/// The parameter a scan varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScanParameter {
    Exponent,
    Weight,
    ReferenceMoment,
}

impl ScanParameter {
    pub fn name(self) -> &'static str {
        match self {
            ScanParameter::Exponent => "exponent",
            ScanParameter::Weight => "weight",
            ScanParameter::ReferenceMoment => "reference_moment",
        }
    }
}

/// One `--scan` argument.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanSpec {
    pub term: TermSelector,
    pub parameter: ScanParameter,
    pub values: Vec<f64>,
    /// The argument as given.
    pub text: String,
}

/// A `--scan` argument that cannot be used, or a scan that does not fit the criteria.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScanError {
    #[error("--scan {0:?}: expected TERM.PARAM=V1,V2,... (e.g. stress.exponent=2,3,5,10)")]
    Syntax(String),
    #[error(
        "--scan {text:?}: unknown parameter {parameter:?} (use exponent, weight or reference_moment)"
    )]
    Parameter { text: String, parameter: String },
    #[error("--scan {text:?}: {value:?} is not a finite number")]
    Value { text: String, value: String },
    #[error("--scan {text:?}: give at least two values, all different")]
    TooFewValues { text: String },
    #[error("--scan {text:?}: term position must be at least 1")]
    Position { text: String },
    #[error("--scan {text:?}: no --criterion file has this term (give --criterion FILE with it)")]
    NoCriterion { text: String },
    #[error(
        "--scan {text:?}: criterion {criterion} has {count} terms of kind {kind}; select one by its position instead (e.g. 2.{parameter})"
    )]
    Ambiguous {
        text: String,
        criterion: String,
        kind: String,
        count: usize,
        parameter: &'static str,
    },
    #[error("--scan {text:?}: point {label} is also the name of another criterion of the study")]
    LabelTaken { text: String, label: String },
    #[error("--scan needs a criterion to vary: give --criterion FILE")]
    WithoutCriterion,
    #[error(
        "--scan {text:?}: term {term} ({kind}) of criterion {criterion} has no {parameter} to vary"
    )]
    NoParameter {
        text: String,
        criterion: String,
        term: usize,
        kind: String,
        parameter: &'static str,
    },
}

impl FromStr for ScanSpec {
    type Err = ScanError;
    fn from_str(text: &str) -> Result<ScanSpec, ScanError> {
        let owned = || text.to_string();
        let (left, right) = text
            .split_once('=')
            .ok_or_else(|| ScanError::Syntax(owned()))?;
        let (term, parameter) = left
            .trim()
            .rsplit_once('.')
            .ok_or_else(|| ScanError::Syntax(owned()))?;
        let term = term.trim();
        if term.is_empty() {
            return Err(ScanError::Syntax(owned()));
        }
        let term = match term.parse::<usize>() {
            Ok(0) => return Err(ScanError::Position { text: owned() }),
            Ok(k) => TermSelector::Position(k),
            Err(_) => TermSelector::Kind(term.to_string()),
        };
        let parameter = match parameter.trim() {
            "exponent" => ScanParameter::Exponent,
            "weight" => ScanParameter::Weight,
            "reference_moment" => ScanParameter::ReferenceMoment,
            other => {
                return Err(ScanError::Parameter {
                    text: owned(),
                    parameter: other.to_string(),
                });
            }
        };
        let values = right
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| ScanError::Value {
                        text: owned(),
                        value: v.trim().to_string(),
                    })
            })
            .collect::<Result<Vec<f64>, ScanError>>()?;
        let distinct = values
            .iter()
            .enumerate()
            .all(|(i, a)| values[..i].iter().all(|b| b != a));
        if values.len() < 2 || !distinct {
            return Err(ScanError::TooFewValues { text: owned() });
        }
        Ok(ScanSpec {
            term,
            parameter,
            values,
            text: text.to_string(),
        })
    }
}

/// One point of a scan: the base criterion with the parameter set to `value`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanPoint {
    pub value: f64,
    /// `<base name>_<parameter><value>`: the point's row label and result folder.
    pub label: String,
    pub criterion: CriterionConfig,
}

/// A scan of one criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct Scan {
    /// The scanned criterion's name (its row in the study).
    pub base: String,
    pub spec: ScanSpec,
    /// Position (0-based) of the varied term in the criterion.
    pub term: usize,
    pub points: Vec<ScanPoint>,
}

impl ScanSpec {
    /// The varied term's index in `c`, `None` if `c` has no such term.
    fn term_index(&self, c: &CriterionConfig) -> Result<Option<usize>, ScanError> {
        match &self.term {
            TermSelector::Position(k) => Ok((*k <= c.terms.len()).then(|| k - 1)),
            TermSelector::Kind(kind) => {
                let hits: Vec<usize> = (0..c.terms.len())
                    .filter(|&i| c.terms[i].kind == *kind)
                    .collect();
                match hits.len() {
                    0 => Ok(None),
                    1 => Ok(Some(hits[0])),
                    count => Err(ScanError::Ambiguous {
                        text: self.text.clone(),
                        criterion: c.name.clone(),
                        kind: kind.clone(),
                        count,
                        parameter: self.parameter.name(),
                    }),
                }
            }
        }
    }

    /// The scan of `c`, or `None` if `c` has no selected term.
    pub fn scan_of(&self, c: &CriterionConfig) -> Result<Option<Scan>, ScanError> {
        let Some(term) = self.term_index(c)? else {
            return Ok(None);
        };
        let base = &c.terms[term];
        let no_parameter = || ScanError::NoParameter {
            text: self.text.clone(),
            criterion: c.name.clone(),
            term: term + 1,
            kind: base.kind.clone(),
            parameter: self.parameter.name(),
        };
        match self.parameter {
            ScanParameter::Exponent if base.exponent.is_none() => return Err(no_parameter()),
            ScanParameter::ReferenceMoment if base.reference_moment.is_none() => {
                return Err(no_parameter());
            }
            _ => {}
        }
        let points = self
            .values
            .iter()
            .map(|&value| {
                let mut criterion = c.clone();
                criterion.terms[term] = varied(base, self.parameter, value);
                let label = format!("{}_{}{}", c.name, self.parameter.name(), value);
                criterion.name = label.clone();
                ScanPoint {
                    value,
                    label,
                    criterion,
                }
            })
            .collect();
        Ok(Some(Scan {
            base: c.name.clone(),
            spec: self.clone(),
            term,
            points,
        }))
    }
}

/// `term` with `parameter` set to `value`; an exponent change keeps the term's normalisation
/// (module docs).
fn varied(term: &TermConfig, parameter: ScanParameter, value: f64) -> TermConfig {
    let mut t = term.clone();
    match parameter {
        ScanParameter::Weight => t.weight = value,
        ScanParameter::ReferenceMoment => t.reference_moment = Some(value),
        ScanParameter::Exponent => {
            if let Some(p0) = term.exponent {
                t.weight = crate::criteria::config::reweight_for_exponent(term.weight, p0, value);
            }
            t.exponent = Some(value);
        }
    }
    t
}

/// The scans of every spec over the user's criteria; a spec no criterion has is refused.
pub fn plan_scans(
    specs: &[ScanSpec],
    criteria: &[&CriterionConfig],
) -> Result<Vec<Scan>, ScanError> {
    let mut scans = Vec::new();
    for spec in specs {
        let before = scans.len();
        for c in criteria {
            if let Some(s) = spec.scan_of(c)? {
                scans.push(s);
            }
        }
        if scans.len() == before {
            return Err(ScanError::NoCriterion {
                text: spec.text.clone(),
            });
        }
    }
    Ok(scans)
}

/// One solved point of a scan, for the report.
pub struct ScannedPoint<'a> {
    pub value: f64,
    pub label: &'a str,
    pub summary: &'a crate::commands::solve::SolveSummary,
    /// Where its solve started (`default guess` or the neighbour it was warm-started from).
    pub start: String,
}

/// The Markdown section of one scan: what was varied, a table per point (status, iterations,
/// objective, the Table 6.2 RMSD average, the tracked channels' RMSD, metabolic power) and
/// the chart `chart` (a file name in the study directory).
pub fn section(scan: &Scan, points: &[ScannedPoint<'_>], chart: &str) -> String {
    use std::fmt::Write;
    let mut md = String::new();
    let p = scan.spec.parameter.name();
    let _ = writeln!(
        md,
        "### {} — term {} ({}), {p} over {}\n",
        scan.base,
        scan.term + 1,
        scan.points
            .first()
            .map_or("", |pt| pt.criterion.terms[scan.term].kind.as_str()),
        scan.spec
            .values
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    if scan.spec.parameter == ScanParameter::Exponent {
        let _ = writeln!(
            md,
            "The term's weight follows its exponent as `w0 · 0.3^(p0 − p)` so that its size at 30 % stays that of the file's term (`src/studies/scan.rs`); each point's criterion is in `scan/<label>.toml`.\n"
        );
    } else {
        let _ = writeln!(md, "Each point's criterion is in `scan/<label>.toml`.\n");
    }
    let _ = writeln!(
        md,
        "{}",
        super::report::header(&[
            p,
            "label",
            "started from",
            "status",
            "iterations",
            "objective",
            "Table 6.2 RMSD average [SD]",
            "tracked-channel RMSD [SD]",
            "metabolic [W]",
        ])
    );
    for pt in points {
        let s = pt.summary;
        let _ = writeln!(
            md,
            "{}",
            super::report::row(&[
                pt.value.to_string(),
                pt.label.to_string(),
                pt.start.clone(),
                if s.converged {
                    "optimal".to_string()
                } else {
                    format!("FAILED ({})", s.status)
                },
                s.iterations.to_string(),
                format!("{:.6e}", s.objective),
                format!("{:.3}", super::study_one::table_average(s)),
                format!("{:.3}", s.rmsd_average),
                format!("{:.1}", s.metabolic_power_w),
            ])
        );
    }
    let _ = writeln!(
        md,
        "\n`{chart}`: the Table 6.2 RMSD average and the whole-body metabolic power against the {p} (converged points only).\n"
    );
    md
}

/// The scan's chart: RMSD and metabolic power against the parameter, converged points only.
pub fn chart(
    path: &std::path::Path,
    scan: &Scan,
    points: &[ScannedPoint<'_>],
) -> Result<(), crate::io::IoError> {
    use crate::io::plot::{Figure, Panel, Series, Style, write_svg};
    let p = scan.spec.parameter.name();
    let ok: Vec<&ScannedPoint<'_>> = points.iter().filter(|pt| pt.summary.converged).collect();
    let xs: Vec<f64> = ok.iter().map(|pt| pt.value).collect();
    let panel = |title: &str, unit: &str, y: Vec<f64>| {
        let panel = Panel::new(title, unit);
        panel
            .with_x_axis(p, None, None)
            .with_series(Series::new(scan.base.clone(), xs.clone(), y.clone()))
            .with_series(
                Series::new(format!("{} (points)", scan.base), xs.clone(), y)
                    .with_style(Style::Points),
            )
    };
    let figure = Figure::new(format!("Study One: {} scan of {}", p, scan.base))
        .with_columns(2)
        .with_panel(panel(
            "tracking RMSD, Table 6.2 average",
            "RMSD [SD]",
            ok.iter()
                .map(|pt| super::study_one::table_average(pt.summary))
                .collect(),
        ))
        .with_panel(panel(
            "whole-body metabolic power",
            "power [W]",
            ok.iter().map(|pt| pt.summary.metabolic_power_w).collect(),
        ));
    write_svg(path, &figure)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn criterion() -> CriterionConfig {
        toml::from_str(
            r#"
format_version = 1
name = "MINE"
[[term]]
kind = "stress"
weight = 2.0
exponent = 3
[[term]]
kind = "passive_moments"
weight = 1e-2
reference_moment = 10.0
"#,
        )
        .unwrap()
    }

    #[test]
    fn specs_parse_and_bad_ones_are_named() {
        let s: ScanSpec = "stress.exponent=2, 3,5,10".parse().unwrap();
        assert_eq!(s.term, TermSelector::Kind("stress".into()));
        assert_eq!(s.parameter, ScanParameter::Exponent);
        assert_eq!(s.values, vec![2.0, 3.0, 5.0, 10.0]);
        let s: ScanSpec = "2.weight=0.1,1".parse().unwrap();
        assert_eq!(s.term, TermSelector::Position(2));
        for (bad, needle) in [
            ("stress.exponent", "expected TERM.PARAM"),
            ("exponent=2,3", "expected TERM.PARAM"),
            ("stress.power=2,3", "unknown parameter \"power\""),
            ("stress.exponent=2,x", "\"x\" is not a finite number"),
            ("stress.exponent=2,inf", "\"inf\" is not a finite number"),
            ("stress.exponent=2", "at least two values"),
            ("stress.exponent=2,2", "at least two values"),
            ("0.weight=1,2", "position must be at least 1"),
        ] {
            let e = bad.parse::<ScanSpec>().unwrap_err().to_string();
            assert!(e.contains(needle), "{bad}: {e}");
        }
    }

    #[test]
    fn an_exponent_scan_keeps_the_normalisation_and_names_its_points() {
        let c = criterion();
        let spec: ScanSpec = "stress.exponent=2,10".parse().unwrap();
        let scan = spec.scan_of(&c).unwrap().unwrap();
        assert_eq!(scan.term, 0);
        let labels: Vec<&str> = scan.points.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["MINE_exponent2", "MINE_exponent10"]);
        for p in &scan.points {
            let t = &p.criterion.terms[0];
            assert_eq!(t.exponent, Some(p.value));
            // weight · 0.3^p is the same at every point (the term's size at 30 % stress).
            let size = t.weight * 0.3f64.powf(p.value);
            assert!((size - 2.0 * 0.3f64.powi(3)).abs() < 1e-15, "{size}");
            assert_eq!(p.criterion.terms[1], c.terms[1]);
            assert_eq!(p.criterion.name, p.label);
        }
    }

    #[test]
    fn weight_and_reference_moment_scans_set_only_that_field() {
        let c = criterion();
        let w = "passive_moments.weight=0.1,1".parse::<ScanSpec>().unwrap();
        let scan = w.scan_of(&c).unwrap().unwrap();
        assert_eq!(scan.points[1].criterion.terms[1].weight, 1.0);
        assert_eq!(
            scan.points[1].criterion.terms[1].reference_moment,
            Some(10.0)
        );
        let m = "2.reference_moment=5,20".parse::<ScanSpec>().unwrap();
        let scan = m.scan_of(&c).unwrap().unwrap();
        assert_eq!(
            scan.points[0].criterion.terms[1].reference_moment,
            Some(5.0)
        );
        assert_eq!(scan.points[0].criterion.terms[1].weight, 1e-2);
    }

    #[test]
    fn scans_that_do_not_fit_are_refused() {
        let c = criterion();
        let no_exp = "passive_moments.exponent=2,3".parse::<ScanSpec>().unwrap();
        let e = no_exp.scan_of(&c).unwrap_err().to_string();
        assert!(
            e.contains("term 2 (passive_moments) of criterion MINE has no exponent"),
            "{e}"
        );
        let none = "activation.exponent=2,3".parse::<ScanSpec>().unwrap();
        assert_eq!(none.scan_of(&c).unwrap(), None);
        let e = plan_scans(&[none], &[&c]).unwrap_err().to_string();
        assert!(e.contains("no --criterion file has this term"), "{e}");
        let far = "3.weight=1,2".parse::<ScanSpec>().unwrap();
        assert_eq!(far.scan_of(&c).unwrap(), None);
        let mut two = c.clone();
        two.terms.push(c.terms[0].clone());
        let e = "stress.exponent=2,3"
            .parse::<ScanSpec>()
            .unwrap()
            .scan_of(&two)
            .unwrap_err()
            .to_string();
        assert!(e.contains("has 2 terms of kind stress"), "{e}");
    }
}
