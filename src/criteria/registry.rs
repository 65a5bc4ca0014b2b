//! The registry of criterion term kinds: one [`TermKind`] per `kind` a criterion TOML may name,
//! with its constructor, the optional fields it takes and its documentation line. It serves
//! the TOML loader ([`crate::criteria::CriterionConfig::build`]), the homotopy's choice of
//! power terms (`crate::solve`), the CLI's help, the error that lists the valid kinds, and the
//! table in `docs/CRITERIA.md` (a test checks that the table names every kind).
//!
//! The built-in kinds are listed in [`crate::criteria::builtin::BUILT_IN`], each defined beside
//! its term: adding a built-in term is one entry in that file (plus its test).

use super::config::ChannelLookup;
use super::error::CriterionError;
use super::{Criterion, TermConfig};

/// What a term constructor receives.
pub struct BuildContext<'a> {
    /// The configured term (weight already validated).
    pub config: &'a TermConfig,
    /// The term's position in the criterion (for messages: `term[i].field`).
    pub index: usize,
    /// Tracked channels by name (`None` when the criterion is built without reference data).
    pub reference: Option<ChannelLookup<'a>>,
}

impl BuildContext<'_> {
    /// `term[i].name`, the way messages name a field.
    pub fn field(&self, name: &str) -> String {
        format!("term[{}].{name}", self.index)
    }
}

/// One kind of criterion term.
pub struct TermKind {
    /// The `kind` string of the TOML file.
    pub name: &'static str,
    /// The integrand, for the docs and the help.
    pub integrand: &'static str,
    /// Takes `exponent` (required): a power term, lowered by the exponent homotopy.
    pub exponent: bool,
    /// Takes `reference_moment` (optional).
    pub reference_moment: bool,
    /// Takes `channels` (required) and needs reference data.
    pub channels: bool,
    /// Builds the term from its configuration.
    pub build: fn(&BuildContext) -> Result<Box<dyn Criterion>, CriterionError>,
}

/// Every registered kind, in documentation order.
pub fn kinds() -> &'static [TermKind] {
    super::builtin::BUILT_IN
}

/// The kind named `name`.
pub fn find(name: &str) -> Option<&'static TermKind> {
    kinds().iter().find(|k| k.name == name)
}

/// The registered names, comma-separated (for messages).
pub fn names() -> String {
    kinds()
        .iter()
        .map(|k| k.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Whether `name` is a power term (takes an exponent).
pub fn is_power_term(name: &str) -> bool {
    find(name).is_some_and(|k| k.exponent)
}

/// Whether `name` tracks reference data.
pub fn needs_reference(name: &str) -> bool {
    find(name).is_some_and(|k| k.channels)
}

/// One line per kind, for the CLI's help.
pub fn help() -> String {
    let mut s = String::from("Term kinds of a criterion TOML ([[term]] kind = ...):\n");
    for k in kinds() {
        let mut fields = vec!["weight"];
        if k.exponent {
            fields.push("exponent");
        }
        if k.reference_moment {
            fields.push("reference_moment");
        }
        if k.channels {
            fields.push("channels");
        }
        s.push_str(&format!(
            "  {:<22} {}  [{}]\n",
            k.name,
            k.integrand,
            fields.join(", ")
        ));
    }
    s
}

/// Build one configured term: reject fields its kind does not take, then construct it.
pub fn build(ctx: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    let t = ctx.config;
    let kind = find(&t.kind).ok_or_else(|| CriterionError::UnknownKind {
        field: ctx.field("kind"),
        kind: t.kind.clone(),
        known: names(),
    })?;
    type Takes = fn(&TermKind) -> bool;
    let optional: [(&str, bool, Takes); 3] = [
        ("exponent", t.exponent.is_some(), |k| k.exponent),
        ("reference_moment", t.reference_moment.is_some(), |k| {
            k.reference_moment
        }),
        ("channels", t.channels.is_some(), |k| k.channels),
    ];
    for (field, set, takes) in optional {
        if set && !takes(kind) {
            return Err(CriterionError::FieldNotTaken {
                field: ctx.field(field),
                kind: t.kind.clone(),
                takers: kinds()
                    .iter()
                    .filter(|k| takes(k))
                    .map(|k| k.name.to_string())
                    .collect(),
            });
        }
    }
    (kind.build)(ctx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique() {
        let mut seen = std::collections::BTreeSet::new();
        for k in kinds() {
            assert!(seen.insert(k.name), "{} registered twice", k.name);
        }
    }

    /// docs/CRITERIA.md's table of term kinds names every registered kind.
    #[test]
    fn docs_table_lists_every_kind() {
        let docs = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/CRITERIA.md"));
        for k in kinds() {
            assert!(
                docs.contains(&format!("`{}`", k.name)),
                "docs/CRITERIA.md does not list term kind `{}`",
                k.name
            );
        }
    }
}
