//! Each built-in term kind on its own: value, gradient and Hessian against finite differences
//! (`criteria::check::check_term`) at several points of the default guess of the standard
//! model, and its reported Hessian pattern against what it fills.

use super::BUILT_IN;
use crate::criteria::check::{TermCheck, check_term};
use crate::criteria::registry::{self, BuildContext};
use crate::criteria::{CriterionConfig, TermConfig, tracked_channel};
use crate::solve::{GuessSource, SolveSettings, build_nlp};
use crate::transcription::{Dae, Scheme};

/// The kind's term with typical settings (exponent 3 or 10 for power terms, the presets'
/// tracked channels for tracking).
fn config(kind: &str, exponent: f64) -> TermConfig {
    let k = registry::find(kind).unwrap();
    TermConfig {
        kind: kind.into(),
        weight: 1.0,
        exponent: k.exponent.then_some(exponent),
        reference_moment: None,
        channels: k.channels.then(|| {
            crate::outputs::default_tracked_names()
                .map(String::from)
                .to_vec()
        }),
    }
}

/// The standard model, its reference and a 3-interval ACT3 NLP at the default guess (the
/// points the term checks evaluate at).
fn small_nlp() -> (
    crate::system::System,
    crate::reference::ReferenceSet,
    crate::nlp::CollocationNlp<crate::ocp::PedalingDae>,
) {
    let sys =
        crate::commands::load_system(&crate::paths::crate_root().join("models/standard.toml"))
            .unwrap();
    let reference = crate::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let settings = SolveSettings {
        criterion: CriterionConfig::preset("ACT", Some(3.0)).unwrap(),
        intervals: 3,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: Default::default(),
        mesh_sequence: Vec::new(),
    };
    let (nlp, _) = build_nlp(&sys, &settings, &reference).unwrap();
    (sys, reference, nlp)
}

fn check_kind(kind: &str, exponent: f64) -> TermCheck {
    let (sys, reference, nlp) = small_nlp();
    let layout = nlp.transcription.dae.layout;
    let lookup = |name: &str| tracked_channel(&reference, name);
    let cfg = config(kind, exponent);
    let term = registry::build(&BuildContext {
        config: &cfg,
        index: 0,
        reference: Some(&lookup),
    })
    .unwrap();
    let dae = &nlp.transcription.dae;
    let step = |j: usize| 1e-4 * dae.variable_scale(j);
    let mut out = TermCheck::default();
    for p in 0..4 {
        let x = layout.point(&nlp.initial, p);
        check_term(term.as_ref(), &sys, &layout, x, &step, &mut out);
    }
    out
}

fn assert_clean(kind: &str, exponent: f64) {
    let c = check_kind(kind, exponent);
    assert!(c.gradient_entries > 0, "{kind}: no gradient entries");
    assert!(
        c.mismatches.is_empty(),
        "{kind}: {} mismatches, e.g. {:?}",
        c.mismatches.len(),
        &c.mismatches[..c.mismatches.len().min(5)]
    );
    assert!(
        c.unreported_fills.is_empty(),
        "{kind}: fills Hessian pairs it does not report: {:?}",
        c.unreported_fills
    );
    let unfilled = c.unfilled_reports();
    assert!(
        unfilled.is_empty(),
        "{kind}: reports Hessian pairs it never writes: {unfilled:?}"
    );
    assert!(c.hessian_entries > 0, "{kind}: no Hessian checked");
}

/// Every registered kind has a test below (a new kind without one fails here).
#[test]
fn every_kind_is_tested() {
    let tested = [
        "activation",
        "stress",
        "metabolic",
        "crank_speed_deviation",
        "force_rate",
        "passive_moments",
        "tracking",
    ];
    for k in BUILT_IN {
        assert!(
            tested.contains(&k.name),
            "no derivative test for kind {}",
            k.name
        );
    }
}

#[test]
fn activation_derivatives() {
    assert_clean("activation", 3.0);
    assert_clean("activation", 10.0);
}

#[test]
fn stress_derivatives() {
    assert_clean("stress", 3.0);
    assert_clean("stress", 10.0);
}

#[test]
fn metabolic_derivatives() {
    assert_clean("metabolic", 1.0);
}

#[test]
fn crank_speed_deviation_derivatives() {
    assert_clean("crank_speed_deviation", 1.0);
}

#[test]
fn force_rate_derivatives() {
    assert_clean("force_rate", 1.0);
}

#[test]
fn passive_moments_derivatives() {
    assert_clean("passive_moments", 1.0);
}

#[test]
fn tracking_derivatives() {
    assert_clean("tracking", 1.0);
}

/// Every built-in kind's `parameter_derivative` against central differences of its integrand
/// and gradient over the parameter (the model changed by `ModelParameter::with_value`, the
/// term rebuilt for it, e.g. the tracking reference for the new crank length), at points of
/// the default guess, for every parameter of the standard model.
#[test]
fn parameter_derivatives_match_central_differences() {
    use crate::model::ModelParameter;
    let (sys, _, nlp) = small_nlp();
    let layout = nlp.transcription.dae.layout;
    let term_for = |sys: &crate::system::System, kind: &str| {
        let reference = crate::outputs::load_reference(None, sys.model.crank_length).unwrap();
        let lookup = |name: &str| tracked_channel(&reference, name);
        let cfg = config(kind, 3.0);
        registry::build(&BuildContext {
            config: &cfg,
            index: 0,
            reference: Some(&lookup),
        })
        .unwrap()
    };
    let mut checked = 0;
    for kind in BUILT_IN.iter().map(|k| k.name) {
        let term = term_for(&sys, kind);
        let deps = term.dependencies(&sys, &layout);
        for param in ModelParameter::all(&sys.model) {
            let v = param.value(&sys.model);
            let h = 1e-6 * v.abs();
            let at = |value: f64| {
                let s = crate::system::System::new(param.with_value(&sys.model, value).unwrap());
                let t = term_for(&s, kind);
                let pts: Vec<(f64, Vec<f64>)> = (0..3)
                    .map(|p| {
                        let x = layout.point(&nlp.initial, p);
                        let ps = crate::point::point_state(&s, &layout, x);
                        let mut g = vec![0.0; deps.len()];
                        (t.integrand(&ps, &mut g), g)
                    })
                    .collect();
                pts
            };
            let (plus, minus) = (at(v + h), at(v - h));
            for p in 0..3 {
                let x = layout.point(&nlp.initial, p);
                let ps = crate::point::point_state(&sys, &layout, x);
                let mut dgrad = vec![f64::NAN; deps.len()];
                let Some(dg) = term.parameter_derivative(&ps, param, &mut dgrad) else {
                    panic!("{kind}: no derivative for {param:?}");
                };
                let fd = (plus[p].0 - minus[p].0) / (2.0 * h);
                let scale = plus[p].0.abs().max(1e-12) / v.abs();
                assert!(
                    (fd - dg).abs() <= 1e-5 * (fd.abs() + scale) + 1e-9,
                    "{kind} {}: point {p}: dg/dp {dg} vs fd {fd}",
                    param.name(&sys.model)
                );
                for k in 0..deps.len() {
                    let fdk = (plus[p].1[k] - minus[p].1[k]) / (2.0 * h);
                    let sk = plus[p].1[k].abs().max(1e-12) / v.abs();
                    assert!(
                        (fdk - dgrad[k]).abs() <= 1e-5 * (fdk.abs() + sk) + 1e-9,
                        "{kind} {}: point {p} gradient entry {k}: {} vs fd {fdk}",
                        param.name(&sys.model),
                        dgrad[k]
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 1000, "{checked} entries checked");
}
