//! A researcher's own criterion, added without touching solver code: minimise the mean squared
//! excitation `(1/T) Σ_i u_i²` plus the built-in passive-moment penalty.
//!
//! The criterion implements `pedalopt::criteria::Criterion`: its integrand at one collocation
//! point, the analytic gradient, and the point variables it depends on (its sparsity). The
//! transcription integrates it over the revolution with the scheme's quadrature.
//!
//! Run: `cargo run --release --example custom_criterion -- [intervals]` (default 30).

use pedalopt::commands::solve::default_ipopt;
use pedalopt::criteria::builtin::PassiveMoments;
use pedalopt::criteria::{Criterion, CriterionConfig, WeightedTerm};
use pedalopt::point::{PointLayout, PointState};
use pedalopt::solve::{GuessSource, SolveSettings, solve_with_terms};
use pedalopt::system::System;
use pedalopt::transcription::Scheme;

/// (1/T) Σ_i u_i² over all excitations.
struct SquaredExcitation;

impl Criterion for SquaredExcitation {
    fn name(&self) -> String {
        "squared excitation".into()
    }
    fn dependencies(&self, _system: &System, layout: &PointLayout) -> Vec<usize> {
        (0..layout.n_muscles)
            .map(|i| layout.excitation + i)
            .collect()
    }
    fn integrand(&self, point: &PointState, grad: &mut [f64]) -> f64 {
        let mut g = 0.0;
        for (i, gi) in grad.iter_mut().enumerate().take(point.layout.n_muscles) {
            let u = point.excitation(i);
            g += u * u;
            *gi = 2.0 * u / point.period;
        }
        g / point.period
    }
}

fn main() -> Result<(), String> {
    let intervals: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().map_err(|e| format!("intervals: {e}")))
        .transpose()?
        .unwrap_or(30);
    let model = pedalopt::model::Model::load(std::path::Path::new("models/standard.toml"))
        .map_err(|e| e.to_string())?;
    let sys = System::new(model);
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length)?;
    let terms = vec![
        WeightedTerm {
            weight: 1.0,
            term: Box::new(SquaredExcitation),
        },
        WeightedTerm {
            weight: 1e-2,
            term: Box::new(PassiveMoments { reference: 10.0 }),
        },
    ];
    let settings = SolveSettings {
        // Only used for its name in reports; the terms above define the criterion.
        criterion: CriterionConfig {
            format_version: 1,
            name: "SQUARED-EXCITATION".into(),
            hessian: None,
            terms: vec![],
        },
        intervals,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: default_ipopt(1e-6, 3000),
        mesh_sequence: Vec::new(),
    };
    let out = solve_with_terms(&sys, terms, &settings, &reference, None)?;
    println!("status: {}", out.report.status);
    println!(
        "iterations: {}, solve time {:.2} s",
        out.report.iterations, out.report.wall_seconds
    );
    for (name, value, weighted) in &out.term_values {
        println!("  {name}: integral {value:.6e}, weighted {weighted:.6e}");
    }
    let derived: Vec<_> = out
        .samples
        .iter()
        .map(|s| pedalopt::analysis::derive(&sys, s))
        .collect();
    let summary = pedalopt::analysis::summarise(&sys, &out.samples, &derived);
    println!(
        "cadence {:.3} rpm, power {:.2} W, whole-body metabolic power {:.1} W",
        summary.cadence_rpm, summary.power_w, summary.metabolic_power_w
    );
    if !out.report.status.is_success() {
        return Err(format!("the solve did not converge: {}", out.report.status));
    }
    Ok(())
}
