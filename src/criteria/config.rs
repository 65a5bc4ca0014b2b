//! Criterion configuration: built-in presets (the seed's six criteria) and a TOML form that
//! combines built-in terms with weights and exponents without recompiling.
//!
//! ```toml
//! format_version = 1
//! name = "my-criterion"
//! hessian = "exact"        # optional: exact (default) | limited-memory (Ipopt's L-BFGS)
//! [[term]]
//! kind = "activation"      # activation | stress | metabolic | crank_speed_deviation |
//! weight = 1.0             # force_rate | passive_moments | tracking
//! exponent = 10            # activation, stress
//! [[term]]
//! kind = "passive_moments"
//! weight = 1e-4
//! reference_moment = 10.0  # passive_moments: M_ref [N m]
//! [[term]]
//! kind = "tracking"
//! weight = 1.0
//! channels = ["pedal_force_x", "pedal_force_y", "pedal_angle_deg", "crank_torque"]
//! ```

use super::WeightedTerm;
use super::builtin::*;
use super::error::{ChannelError, CriterionError};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Looks a tracked channel up by name: the model quantity and its reference curve.
pub type ChannelLookup<'a> =
    &'a dyn Fn(&str) -> Result<(TrackedQuantity, Arc<dyn PeriodicReference>), ChannelError>;

/// One term of a configured criterion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermConfig {
    pub kind: String,
    pub weight: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_moment: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<Vec<String>>,
}

/// A criterion as a weighted sum of terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriterionConfig {
    pub format_version: u32,
    pub name: String,
    /// Hessian of the Lagrangian Ipopt uses for this criterion: `"exact"` (the default, when
    /// every term provides second derivatives) or `"limited-memory"` (L-BFGS). The presets
    /// use the exact Hessian (measured at N = 50 from the default guess, tol 1e-6, monotone
    /// barrier, MUMPS without permuting scaling, automatic ordering: FDOT exact 268
    /// iterations, 23 s vs L-BFGS 455 iterations, 41 s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hessian: Option<HessianChoice>,
    #[serde(rename = "term")]
    pub terms: Vec<TermConfig>,
}

/// Which Hessian of the Lagrangian Ipopt uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum HessianChoice {
    /// The hand-derived second derivatives (falls back to L-BFGS when a term has none).
    Exact,
    /// Ipopt's limited-memory BFGS approximation.
    LimitedMemory,
}

/// The seed's criteria, by the names the CLI accepts.
pub const PRESET_NAMES: [&str; 6] = [
    "TRACKING",
    "STRESS",
    "ACT",
    "ENERGY",
    "SMOOTH-ENERGY",
    "FDOT",
];

/// Weight of the passive-moment penalty (pen4) in the non-tracking presets, relative to a
/// primary term normalised to be O(1) at a typical solution (see `docs/CRITERIA.md`, where the
/// term values measured at the solutions are recorded).
pub const PASSIVE_WEIGHT: f64 = 1e-2;
pub use super::builtin::PASSIVE_REFERENCE_MOMENT;
/// Weight of the activation² regularisation of TRACKING: the tracking term alone leaves the
/// muscle redundancy free (many force sharings track equally well), which made Ipopt crawl
/// (measured: 118 iterations, the objective changing in the fourth digit over the last 90);
/// 1e-3 · (1/T) Σ a² adds ≈ 0.3 % to the objective at the solution (see docs/CRITERIA.md).
pub const TRACKING_REGULARISATION: f64 = 1e-3;
/// Weight of the smoothness term in SMOOTH ENERGY relative to ENERGY (seed Table 6.1 note: 100).
pub const SMOOTH_WEIGHT: f64 = 100.0;

fn term(kind: &str, weight: f64, exponent: Option<f64>) -> TermConfig {
    TermConfig {
        kind: kind.into(),
        weight,
        exponent,
        reference_moment: None,
        channels: None,
    }
}

fn passive() -> TermConfig {
    TermConfig {
        reference_moment: Some(PASSIVE_REFERENCE_MOMENT),
        ..term("passive_moments", PASSIVE_WEIGHT, None)
    }
}

/// Largest exponent of the activation and stress terms. Beyond it the terms underflow at
/// small activations (0.01^100 = 1e-200, 0.3^1000 = 0): the criterion becomes 0 with zero
/// derivatives almost everywhere and a solve "succeeds" without optimising anything.
pub const MAX_EXPONENT: f64 = 100.0;

/// Typical activation or stress the presets normalise their power terms with.
pub const TYPICAL_LEVEL: f64 = 0.3;

/// Weight that makes an activation or stress term of exponent `p` O(1) at a typical pedaling
/// solution: `1 / (18 · 0.3^p)` (18 muscles near 30 % activation or stress).
pub fn power_term_normalisation(p: f64) -> f64 {
    1.0 / (18.0 * TYPICAL_LEVEL.powf(p))
}

/// The weight of a power term moved from exponent `from` to exponent `to` with the same
/// normalisation: `weight · 0.3^(from − to)` (the ratio of [`power_term_normalisation`]s).
pub fn reweight_for_exponent(weight: f64, from: f64, to: f64) -> f64 {
    weight * TYPICAL_LEVEL.powf(from - to)
}

pub(crate) fn check_exponent_cap(field: &str, e: f64) -> Result<(), CriterionError> {
    if e > MAX_EXPONENT {
        return Err(CriterionError::ExponentTooLarge {
            field: field.to_string(),
            exponent: e,
        });
    }
    Ok(())
}

impl CriterionConfig {
    /// A preset by name (case-insensitive; `SMOOTH_ENERGY` and `SMOOTH-ENERGY` both work), with
    /// an optional exponent for STRESS and ACT (default 10, seed Ch. 6).
    ///
    /// Primary-term weights normalise each criterion to O(1) at a typical pedaling solution:
    /// ACT and STRESS use weight 1 / (18 · 0.3^p) (18 muscles near 30 % activation or stress),
    /// ENERGY 1 / 600 J (≈ the muscles' metabolic energy per revolution), FDOT 1 / (18 · 25 s⁻²)
    /// — so that pen4 (weight [`PASSIVE_WEIGHT`]) is of the same order. TRACKING has no pen4
    /// (seed Ch. 6).
    pub fn preset(name: &str, exponent: Option<f64>) -> Result<CriterionConfig, CriterionError> {
        let upper = name.to_uppercase().replace('_', "-");
        let p = exponent.unwrap_or(10.0);
        if exponent.is_some() && !matches!(upper.as_str(), "STRESS" | "ACT") {
            return Err(CriterionError::ExponentNotApplicable {
                criterion: name.to_string(),
            });
        }
        if !(p.is_finite() && p >= 1.0) {
            return Err(CriterionError::ExponentBelowOne {
                field: "exponent".into(),
                exponent: p,
            });
        }
        check_exponent_cap("--exponent", p)?;
        let norm = power_term_normalisation(p);
        let terms = match upper.as_str() {
            "TRACKING" => vec![
                TermConfig {
                    channels: Some(
                        crate::outputs::default_tracked_names()
                            .map(String::from)
                            .to_vec(),
                    ),
                    ..term("tracking", 1.0, None)
                },
                term("activation", TRACKING_REGULARISATION, Some(2.0)),
            ],
            "STRESS" => vec![term("stress", norm, Some(p)), passive()],
            "ACT" => vec![term("activation", norm, Some(p)), passive()],
            "ENERGY" => vec![term("metabolic", 1.0 / 600.0, None), passive()],
            "SMOOTH-ENERGY" => vec![
                term("metabolic", 1.0 / 600.0, None),
                term("crank_speed_deviation", SMOOTH_WEIGHT / 600.0, None),
                passive(),
            ],
            "FDOT" => vec![term("force_rate", 1.0 / (18.0 * 25.0), None), passive()],
            _ => {
                return Err(CriterionError::UnknownPreset {
                    name: name.to_string(),
                });
            }
        };
        let label = if matches!(upper.as_str(), "STRESS" | "ACT") {
            format!("{upper}{p}")
        } else {
            upper
        };
        Ok(CriterionConfig {
            format_version: 1,
            name: label,
            hessian: None,
            terms,
        })
    }

    /// Read a criterion file (TOML).
    pub fn load(path: &std::path::Path) -> Result<CriterionConfig, CriterionError> {
        let text = std::fs::read_to_string(path).map_err(|source| CriterionError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse and check a criterion file's text; `origin` names it in errors. The terms are
    /// checked as [`CriterionConfig::build`] does (except the tracked channels, which need the
    /// reference data), so that a bad term is reported before any work.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<CriterionConfig, CriterionError> {
        let c: CriterionConfig = toml::from_str(text).map_err(|source| CriterionError::Parse {
            origin: origin.to_string(),
            source,
        })?;
        if c.format_version != 1 {
            return Err(CriterionError::Version {
                origin: origin.to_string(),
                found: c.format_version,
            });
        }
        if !c.needs_reference() {
            c.build(None).map_err(|e| CriterionError::InFile {
                origin: origin.to_string(),
                source: Box::new(e),
            })?;
        }
        Ok(c)
    }

    /// Whether any term tracks reference data.
    pub fn needs_reference(&self) -> bool {
        self.terms
            .iter()
            .any(|t| super::registry::needs_reference(&t.kind))
    }

    /// Build the terms. `reference` supplies tracked channels by name (required for tracking).
    pub fn build(
        &self,
        reference: Option<ChannelLookup<'_>>,
    ) -> Result<Vec<WeightedTerm>, CriterionError> {
        if self.terms.is_empty() {
            return Err(CriterionError::NoTerms {
                name: self.name.clone(),
            });
        }
        let mut out = Vec::new();
        for (i, t) in self.terms.iter().enumerate() {
            if !t.weight.is_finite() || t.weight < 0.0 {
                return Err(CriterionError::Weight {
                    field: format!("term[{i}].weight"),
                    weight: t.weight,
                });
            }
            let built = super::registry::build(&super::registry::BuildContext {
                config: t,
                index: i,
                reference,
            })?;
            out.push(WeightedTerm {
                weight: t.weight,
                term: built,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<CriterionConfig, CriterionError> {
        // A directory per call: the tests calling this run in parallel threads.
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = crate::test_scratch::Scratch::new(&format!("criterion-{call}"));
        let path = dir.join(format!("c{}.toml", text.len()));
        std::fs::write(&path, text).unwrap();
        CriterionConfig::load(&path)
    }

    #[test]
    fn presets_choose_their_hessian() {
        for name in PRESET_NAMES {
            let c = CriterionConfig::preset(name, None).unwrap();
            assert_eq!(c.hessian, None, "{name}");
        }
        assert!(CriterionConfig::preset("NOPE", None).is_err());
    }

    #[test]
    fn criterion_files_parse_the_hessian_choice_and_name_bad_fields() {
        let base = "format_version = 1\nname = \"X\"\n";
        let term = "[[term]]\nkind = \"activation\"\nweight = 1.0\nexponent = 2.0\n";
        let c = parse(&format!("{base}hessian = \"limited-memory\"\n{term}")).unwrap();
        assert_eq!(c.hessian, Some(HessianChoice::LimitedMemory));
        let c = parse(&format!("{base}{term}")).unwrap();
        assert_eq!(c.hessian, None);
        let e = parse(&format!("{base}hessian = \"newton\"\n{term}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("newton") && e.contains("exact"), "{e}");
        let e = parse(&format!("{base}hesian = \"exact\"\n{term}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("hesian"), "{e}");
        let e = parse(&format!("format_version = 2\nname = \"X\"\n{term}")).unwrap_err();
        assert!(matches!(e, CriterionError::Version { found: 2, .. }), "{e}");
        assert!(e.to_string().contains("format_version"), "{e}");
    }

    /// Each bad term field is refused by its own variant, named as the file spells it. No
    /// other test reaches these (the presets never trip them).
    #[test]
    fn bad_terms_are_named_by_their_field() {
        let file = |terms: &str| {
            CriterionConfig::from_toml_str(
                &format!("format_version = 1\nname = \"x\"\n{terms}"),
                "c.toml",
            )
            .unwrap_err()
        };
        let inner = |e: CriterionError| match e {
            CriterionError::InFile { origin, source } => {
                assert_eq!(origin, "c.toml");
                *source
            }
            other => panic!("not an error in c.toml: {other}"),
        };
        let t = |kind: &str, rest: &str| format!("[[term]]\nkind = \"{kind}\"\n{rest}\n");
        let e = inner(file("term = []\n"));
        assert!(matches!(e, CriterionError::NoTerms { .. }), "{e}");
        let e = inner(file(&t("metabolic", "weight = -1.0")));
        assert_eq!(
            e.to_string(),
            "term[0].weight must be a finite non-negative number (got -1)"
        );
        let e = inner(file(
            &(t("metabolic", "weight = 1.0") + &t("nope", "weight = 1.0")),
        ));
        assert!(
            matches!(&e, CriterionError::UnknownKind { field, .. } if field == "term[1].kind"),
            "{e}"
        );
        assert!(e.to_string().contains("activation, stress"), "{e}");
        let e = inner(file(&t("stress", "weight = 1.0")));
        assert_eq!(
            e.to_string(),
            "term[0].exponent is required for kind \"stress\""
        );
        let e = inner(file(&t("activation", "weight = 1.0\nexponent = 0.5")));
        assert_eq!(e.to_string(), "term[0].exponent must be ≥ 1 (got 0.5)");
        let e = inner(file(&t(
            "passive_moments",
            "weight = 1.0\nreference_moment = 0.0",
        )));
        assert_eq!(
            e.to_string(),
            "term[0].reference_moment must be positive (got 0)"
        );
        // Tracking terms are checked when built with the reference data.
        let tracking = |channels: Option<Vec<String>>| CriterionConfig {
            format_version: 1,
            name: "x".into(),
            hessian: None,
            terms: vec![TermConfig {
                channels,
                ..term("tracking", 1.0, None)
            }],
        };
        let build_err = |c: CriterionConfig, reference: Option<ChannelLookup<'_>>| {
            c.build(reference).err().expect("the criterion is refused")
        };
        let e = build_err(tracking(None), None);
        assert!(matches!(e, CriterionError::MissingChannels { .. }), "{e}");
        let e = build_err(tracking(Some(vec![])), None);
        assert!(matches!(e, CriterionError::NoChannels { .. }), "{e}");
        let e = build_err(tracking(Some(vec!["crank_torque".into()])), None);
        assert!(matches!(e, CriterionError::NoReference), "{e}");
        let lookup = |name: &str| -> Result<(TrackedQuantity, Arc<dyn PeriodicReference>), _> {
            Err(ChannelError::Unknown { name: name.into() })
        };
        let e = build_err(tracking(Some(vec!["torque".into()])), Some(&lookup));
        assert!(
            e.to_string().starts_with(
                "term[0].channels: unknown tracking channel \"torque\" (pedal_force_x"
            ),
            "{e}"
        );
    }

    #[test]
    fn preset_refusals_name_the_option() {
        let e = CriterionConfig::preset("ENERGY", Some(3.0)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--exponent applies to STRESS and ACT only (criterion ENERGY)"
        );
        let e = CriterionConfig::preset("ACT", Some(0.5)).unwrap_err();
        assert_eq!(e.to_string(), "exponent must be ≥ 1 (got 0.5)");
        let e = CriterionConfig::preset("NOPE", None).unwrap_err();
        assert!(matches!(e, CriterionError::UnknownPreset { .. }), "{e}");
        assert!(e.to_string().contains("TRACKING, STRESS"), "{e}");
        let e = CriterionConfig::load(std::path::Path::new("/nonexistent/c.toml")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("cannot read criterion file /nonexistent/c.toml: "),
            "{e}"
        );
    }
}
