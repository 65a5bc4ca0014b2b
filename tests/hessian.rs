//! The exact Hessian of the collocation Lagrangian against finite differences of the analytic
//! Lagrangian gradient, on the whole problem at N = 3 (both schemes), for every criterion that
//! provides second derivatives.

use pedalopt::criteria::CriterionConfig;
use pedalopt::model::Model;
use pedalopt::solve::{GuessSource, SolveSettings, build_nlp};
use pedalopt::system::System;
use pedalopt::transcription::{Dae, Scheme};

#[test]
fn lagrangian_hessian_matches_finite_differences() {
    let sys = System::new(
        Model::load(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/standard.toml"
        )))
        .unwrap(),
    );
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    for scheme in [Scheme::HermiteSimpson, Scheme::Trapezoidal] {
        for name in pedalopt::criteria::config::PRESET_NAMES {
            let settings = SolveSettings {
                criterion: CriterionConfig::preset(name, None).unwrap(),
                intervals: 3,
                scheme,
                guess: GuessSource::Default,
                ipopt: Default::default(),
                mesh_sequence: Vec::new(),
            };
            let (mut nlp, _) = build_nlp(&sys, &settings, &reference).unwrap();
            let t = &mut nlp.transcription;
            assert!(t.has_hessian(), "{name}: no Hessian");
            let nv = t.n_vars;
            let scales: Vec<f64> = (0..nv).map(|j| t.dae.variable_scale(j)).collect();
            // Deterministic pseudo-random multipliers of unit order (scaled like the constraints).
            let m = t.n_g();
            let mut st = 99u64;
            let lambda: Vec<f64> = (0..m)
                .map(|r| {
                    st = st
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((st >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * t.constraint_scale(r)
                })
                .collect();
            let x = nlp.initial.clone();
            let rep = pedalopt::nlp::check::check_hessian(t, &x, 0.7, &lambda, &|j| {
                1e-5 * scales[j % nv]
            });
            assert_eq!(
                rep.mismatches, 0,
                "{name} {scheme:?}: {:?} (worst {:.2e}: {})",
                rep.mismatch_examples, rep.worst_relative_error, rep.worst_entry
            );
            eprintln!(
                "{name} {scheme:?}: {} Hessian entries checked, worst relative error {:.2e}",
                rep.entries, rep.worst_relative_error
            );
        }
    }
}
