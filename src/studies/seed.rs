//! The seed's numbers (Gidley 2016, Chapters 6–7) in one place: `data/seed/results.toml`,
//! compiled in, every value with its PDF and printed page and the figure, table or text it is
//! read from, plus the measured values from other literature the Study One report compares
//! with. Read by the two study reports and by nothing else.

use serde::Deserialize;
use std::sync::OnceLock;

/// The shipped file (compiled in, so every command works from any directory).
pub const RESULTS_TOML: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/seed/results.toml"
));

/// Its path in the repository, for messages.
pub const RESULTS_PATH: &str = "data/seed/results.toml";

/// The file format this build reads.
pub const FORMAT: u32 = 1;

/// The seed's printed page numbers run 13 behind the PDF's in Chapters 6–7.
const PRINTED_OFFSET: u32 = 13;

/// Why the seed file cannot be used: the message names the field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SeedError {
    /// Not valid TOML, or a field missing, of the wrong type or unknown (the parser's message
    /// names the field and its line).
    #[error("{RESULTS_PATH}: {0}")]
    Parse(String),
    #[error("{RESULTS_PATH}: format = {found}, this build reads format {FORMAT}")]
    Format { found: u32 },
    /// A value that parses but cannot be right (a page out of the chapters, a duplicate).
    #[error("{RESULTS_PATH}: {field}: {reason}")]
    Invalid { field: String, reason: String },
}

/// One number quoted from a document, with where it is.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quoted {
    pub value: f64,
    pub pdf_page: u32,
    pub printed_page: u32,
    /// The figure, table or text it is read from.
    #[serde(rename = "where")]
    pub location: String,
    /// How we read it, where the text leaves that open.
    #[serde(default)]
    pub note: Option<String>,
}

impl Quoted {
    /// "PDF p. 104, printed p. 91".
    pub fn page(&self) -> String {
        format!("PDF p. {}, printed p. {}", self.pdf_page, self.printed_page)
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Document {
    pub citation: String,
    pub url: String,
}

/// One criterion of Study One: the RMSD channels of Table 6.2 the text gives [SD units].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriterionSeed {
    pub criterion: String,
    pub crank_torque: Option<Quoted>,
    pub pedal_angle: Option<Quoted>,
    pub hip: Option<Quoted>,
    pub knee: Option<Quoted>,
    pub ankle: Option<Quoted>,
    pub average_rmsd: Quoted,
    pub metabolic_power_w: Option<Quoted>,
    pub oxygen_uptake_l_min: Option<Quoted>,
}

impl CriterionSeed {
    /// Crank torque, pedal angle, hip, knee, ankle (Table 6.2's order).
    pub fn channels(&self) -> [Option<&Quoted>; 5] {
        [
            self.crank_torque.as_ref(),
            self.pedal_angle.as_ref(),
            self.hip.as_ref(),
            self.knee.as_ref(),
            self.ankle.as_ref(),
        ]
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyOneSeed {
    /// The acceptance rule: average RMSD within this many SD.
    pub acceptance_sd: Quoted,
    pub criteria: Vec<CriterionSeed>,
}

/// One design of Study Two.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSeed {
    pub model: String,
    /// Metabolic power difference from the standard model [%].
    pub metabolic_change_pct: Quoted,
    /// Index of force effectiveness [%].
    pub force_effectiveness_pct: Quoted,
    /// Negative CE work per leg [J, given as a magnitude].
    pub negative_ce_work_per_leg_j: Option<Quoted>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatchingSeed {
    pub muscle: String,
    pub share_pct: Quoted,
}

/// What a per-muscle number measures (J per revolution, one leg).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    MetabolicEnergyJ,
    CeWorkPositiveJ,
    CeWorkNegativeJ,
    CeWorkNetJ,
}

impl Quantity {
    pub fn label(self) -> &'static str {
        match self {
            Quantity::MetabolicEnergyJ => "metabolic energy [J]",
            Quantity::CeWorkPositiveJ => "CE work + [J]",
            Quantity::CeWorkNegativeJ => "CE work − [J]",
            Quantity::CeWorkNetJ => "CE work net [J]",
        }
    }
}

/// How a per-muscle number relates to the muscles' values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// The group's value.
    Value,
    /// The group's value minus the standard model's value of `standard_muscles`.
    Difference,
    /// That difference in % of the standard model's value.
    PercentDifference,
}

/// A per-muscle or per-group number of the Ch. 7 text.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuscleSeed {
    pub model: String,
    /// The model's muscles whose values are summed.
    pub muscles: Vec<String>,
    /// The standard model's muscles a difference is taken against (default: `muscles`).
    #[serde(default)]
    pub standard_muscles: Option<Vec<String>>,
    pub quantity: Quantity,
    pub kind: Kind,
    pub seed: Quoted,
}

impl MuscleSeed {
    pub fn standard_muscles(&self) -> &[String] {
        self.standard_muscles.as_deref().unwrap_or(&self.muscles)
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyTwoSeed {
    /// Net CE work per leg per revolution dictated by the task [J].
    pub net_ce_work_per_leg_j: Quoted,
    /// The measured force effectiveness the seed cites [%].
    pub experimental_force_effectiveness_pct: Quoted,
    /// The seed's upper bound on the share of the pedal cycle in which both net joint moments
    /// have the directions of a biarticular muscle's own moments [%] (every muscle).
    pub matching_net_moments_cycle_max_pct: Quoted,
    pub designs: Vec<DesignSeed>,
    pub matching_torque: Vec<MatchingSeed>,
    pub muscles: Vec<MuscleSeed>,
}

impl StudyTwoSeed {
    pub fn design(&self, model: &str) -> Option<&DesignSeed> {
        self.designs.iter().find(|d| d.model == model)
    }
}

/// Measured gross efficiency of cycling near the task (not the seed's).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrossEfficiency {
    pub citation: String,
    pub url: String,
    pub access: String,
    pub subjects: u32,
    pub cadence_rpm: f64,
    /// The mechanical power the metabolic range is evaluated at: the seed's task [W].
    pub evaluated_at_w: f64,
    pub mean_pct: f64,
    pub sd_pct: f64,
    pub note: String,
}

impl GrossEfficiency {
    /// Metabolic power [W] at `evaluated_at_w` for a gross efficiency of the mean plus `k` SD
    /// (a higher efficiency, a lower metabolic power).
    pub fn metabolic_power_w(&self, k: f64) -> f64 {
        self.evaluated_at_w / (0.01 * (self.mean_pct + k * self.sd_pct))
    }
}

/// The energy equivalent of oxygen used to convert an oxygen uptake to a power.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnergyEquivalent {
    pub citation: String,
    pub url: String,
    pub kcal_per_litre_at_rer_0: f64,
    pub kcal_per_litre_per_rer: f64,
    pub rer: f64,
    pub rer_note: String,
    pub kj_per_kcal: f64,
    pub single_value_kj_per_litre: f64,
    pub single_value_citation: String,
    pub single_value_url: String,
}

impl EnergyEquivalent {
    /// kJ per litre of O2 at the stated RER.
    pub fn kj_per_litre(&self) -> f64 {
        (self.kcal_per_litre_at_rer_0 + self.kcal_per_litre_per_rer * self.rer) * self.kj_per_kcal
    }

    /// An oxygen uptake [L/min] as a power [W] at `kj_per_litre`.
    pub fn watts(l_per_min: f64, kj_per_litre: f64) -> f64 {
        l_per_min * kj_per_litre * 1000.0 / 60.0
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Literature {
    pub gross_efficiency: GrossEfficiency,
    pub energy_equivalent: EnergyEquivalent,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedResults {
    pub format: u32,
    pub document: Document,
    pub study_one: StudyOneSeed,
    pub study_two: StudyTwoSeed,
    pub literature: Literature,
}

/// Parse and check a seed file's text.
pub fn parse(text: &str) -> Result<SeedResults, SeedError> {
    // The format first, so an old or new file is named as such rather than by a field.
    #[derive(Deserialize)]
    struct FormatOnly {
        format: u32,
    }
    let f: FormatOnly = toml::from_str(text).map_err(|e| SeedError::Parse(e.to_string()))?;
    if f.format != FORMAT {
        return Err(SeedError::Format { found: f.format });
    }
    let r: SeedResults = toml::from_str(text).map_err(|e| SeedError::Parse(e.to_string()))?;
    check(&r)?;
    Ok(r)
}

/// Every quoted value's pages are in Chapters 6–7 and agree with each other; criteria,
/// designs and matching muscles are not repeated; per-muscle groups are not empty.
fn check(r: &SeedResults) -> Result<(), SeedError> {
    let invalid = |field: String, reason: String| Err(SeedError::Invalid { field, reason });
    let mut quoted: Vec<(String, &Quoted)> = vec![
        ("study_one.acceptance_sd".into(), &r.study_one.acceptance_sd),
        (
            "study_two.net_ce_work_per_leg_j".into(),
            &r.study_two.net_ce_work_per_leg_j,
        ),
        (
            "study_two.experimental_force_effectiveness_pct".into(),
            &r.study_two.experimental_force_effectiveness_pct,
        ),
        (
            "study_two.matching_net_moments_cycle_max_pct".into(),
            &r.study_two.matching_net_moments_cycle_max_pct,
        ),
    ];
    let names = ["crank_torque", "pedal_angle", "hip", "knee", "ankle"];
    for c in &r.study_one.criteria {
        let at = format!("study_one.criteria[{}]", c.criterion);
        for (n, q) in names.iter().zip(c.channels()) {
            if let Some(q) = q {
                quoted.push((format!("{at}.{n}"), q));
            }
        }
        quoted.push((format!("{at}.average_rmsd"), &c.average_rmsd));
        for (n, q) in [
            ("metabolic_power_w", &c.metabolic_power_w),
            ("oxygen_uptake_l_min", &c.oxygen_uptake_l_min),
        ] {
            if let Some(q) = q {
                quoted.push((format!("{at}.{n}"), q));
            }
        }
    }
    for d in &r.study_two.designs {
        let at = format!("study_two.designs[{}]", d.model);
        quoted.push((
            format!("{at}.metabolic_change_pct"),
            &d.metabolic_change_pct,
        ));
        quoted.push((
            format!("{at}.force_effectiveness_pct"),
            &d.force_effectiveness_pct,
        ));
        if let Some(q) = &d.negative_ce_work_per_leg_j {
            quoted.push((format!("{at}.negative_ce_work_per_leg_j"), q));
        }
    }
    for m in &r.study_two.matching_torque {
        quoted.push((
            format!("study_two.matching_torque[{}].share_pct", m.muscle),
            &m.share_pct,
        ));
    }
    for (i, m) in r.study_two.muscles.iter().enumerate() {
        let at = format!("study_two.muscles[{i}] ({} {:?})", m.model, m.muscles);
        if m.muscles.is_empty() || m.standard_muscles().is_empty() {
            return invalid(at, "no muscles".into());
        }
        quoted.push((format!("{at}.seed"), &m.seed));
    }
    for (field, q) in quoted {
        if !(70..=140).contains(&q.pdf_page) {
            return invalid(
                format!("{field}.pdf_page"),
                format!("{} is outside Chapters 6–7 (PDF pp. 70–140)", q.pdf_page),
            );
        }
        if q.printed_page + PRINTED_OFFSET != q.pdf_page {
            return invalid(
                format!("{field}.printed_page"),
                format!(
                    "{} does not match PDF page {} (printed = PDF − {PRINTED_OFFSET})",
                    q.printed_page, q.pdf_page
                ),
            );
        }
        if !q.value.is_finite() || q.location.trim().is_empty() {
            return invalid(field, "needs a finite value and a `where`".into());
        }
    }
    let unique = |field: &str, keys: Vec<&str>| -> Result<(), SeedError> {
        for (i, k) in keys.iter().enumerate() {
            if keys[..i].contains(k) {
                return invalid(field.to_string(), format!("{k} appears twice"));
            }
        }
        Ok(())
    };
    unique(
        "study_one.criteria",
        r.study_one
            .criteria
            .iter()
            .map(|c| c.criterion.as_str())
            .collect(),
    )?;
    unique(
        "study_two.designs",
        r.study_two
            .designs
            .iter()
            .map(|d| d.model.as_str())
            .collect(),
    )?;
    unique(
        "study_two.matching_torque",
        r.study_two
            .matching_torque
            .iter()
            .map(|m| m.muscle.as_str())
            .collect(),
    )?;
    Ok(())
}

/// The shipped seed file, parsed once.
pub fn results() -> Result<&'static SeedResults, SeedError> {
    static CELL: OnceLock<Result<SeedResults, SeedError>> = OnceLock::new();
    CELL.get_or_init(|| parse(RESULTS_TOML))
        .as_ref()
        .map_err(Clone::clone)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_parses_and_checks() {
        let r = results().unwrap();
        assert_eq!(r.format, FORMAT);
        assert!(r.study_one.criteria.iter().any(|c| c.criterion == "ACT10"));
        for d in ["standard", "rect10", "hams10", "gast10"] {
            assert!(r.study_two.design(d).is_some(), "{d}");
        }
    }

    #[test]
    fn a_malformed_field_is_named() {
        let bad = RESULTS_TOML.replacen("value = 0.43", "value = \"0.43\"", 1);
        let e = parse(&bad).unwrap_err().to_string();
        assert!(
            e.contains(RESULTS_PATH) && e.contains("crank_torque"),
            "{e}"
        );
        let missing = RESULTS_TOML.replacen("criterion = \"FDOT\"", "", 1);
        let e = parse(&missing).unwrap_err().to_string();
        assert!(e.contains("criterion"), "{e}");
        let page = RESULTS_TOML.replacen(
            "pdf_page = 79, printed_page = 66",
            "pdf_page = 79, printed_page = 67",
            1,
        );
        let e = parse(&page).unwrap_err().to_string();
        assert!(
            e.contains("study_one.criteria[TRACKING]") && e.contains("printed_page"),
            "{e}"
        );
        let format = RESULTS_TOML.replacen("format = 1", "format = 2", 1);
        assert_eq!(parse(&format), Err(SeedError::Format { found: 2 }));
    }

    #[test]
    fn the_energy_equivalent_is_weirs_at_the_stated_rer() {
        let e = &results().unwrap().literature.energy_equivalent;
        // (3.9 + 1.1 × 0.9) kcal × 4.184 kJ/kcal.
        assert!((e.kj_per_litre() - 4.89 * 4.184).abs() < 1e-9);
        assert!((EnergyEquivalent::watts(3.0, 20.0) - 1000.0).abs() < 1e-9);
    }
}
