//! The column-coloured finite-difference Jacobian (`nlp::fd_jacobian`, a comparison mode)
//! against the hand-derived sparse Jacobian of the pedaling problem.

use pedalopt::commands::load_system;
use pedalopt::criteria::CriterionConfig;
use pedalopt::nlp::fd_jacobian::{FdJacobian, FdScheme};
use pedalopt::solve::{GuessSource, SolveSettings, build_nlp};
use pedalopt::solver::IpoptSettings;
use pedalopt::transcription::{Dae, Scheme};
use std::path::Path;

/// Compare on the scaled problem Ipopt sees: `J̃_rj = c_r J_rj s_j` (c_r = 1/row scale,
/// s_j = variable scale). Returns (worst |ΔJ̃| / max(|J̃|, 1), description).
fn compare(scheme: FdScheme, nodes: usize) -> (f64, String, usize, usize) {
    let sys = load_system(Path::new("models/standard.toml")).expect("standard model");
    let reference =
        pedalopt::outputs::load_reference(None, sys.model.crank_length).expect("reference data");
    let settings = SolveSettings {
        criterion: CriterionConfig::preset("ACT", None).unwrap(),
        intervals: nodes,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: IpoptSettings::default(),
        mesh_sequence: Vec::new(),
    };
    let (mut nlp, _) = build_nlp(&sys, &settings, &reference).expect("pedaling NLP");
    let x = nlp.initial.clone();
    let t = &mut nlp.transcription;
    let structure = t.jacobian_structure();
    let mut analytic = vec![0.0; structure.len()];
    assert!(t.jacobian_values(&x, true, &mut analytic));
    let mut fd = FdJacobian::for_transcription(t, scheme);
    let mut numeric = vec![0.0; structure.len()];
    assert!(fd.transcription_values(t, &x, &mut numeric));
    let nv = t.n_vars;
    let mut worst = (0.0, String::new());
    for (k, &(r, c)) in structure.iter().enumerate() {
        let w = t.constraint_scale(r) * t.dae.variable_scale(c % nv);
        let (a, n) = (w * analytic[k], w * numeric[k]);
        let e = (a - n).abs() / a.abs().max(1.0);
        if e > worst.0 {
            worst = (
                e,
                format!(
                    "{} / {}: analytic {:.8e}, fd {:.8e} (scaled)",
                    t.constraint_name(r),
                    t.variable_name(c),
                    a,
                    n
                ),
            );
        }
    }
    (worst.0, worst.1, fd.n_colours(), t.n_x())
}

/// Central differences with steps ∛ε · (variable scale) agree with the analytic Jacobian to
/// better than 1e-6 on the scaled problem (N = 4, ACT, default initial guess; measured 1.5e-8).
#[test]
fn central_fd_jacobian_matches_analytic_on_pedaling_problem() {
    let (worst, what, colours, n) = compare(FdScheme::Central, 4);
    println!(
        "central: worst scaled error {worst:.2e} at {what}; {colours} colours for {n} columns"
    );
    assert!(worst < 1e-6, "worst scaled error {worst:.3e} at {what}");
    assert!(
        colours < n / 2,
        "colouring did not compress: {colours} colours for {n} columns"
    );
}

/// Forward differences (step √ε · scale) have error O(h) + O(ε/h), about √ε relative:
/// checked at 1e-4 (measured 3.5e-6).
#[test]
fn forward_fd_jacobian_matches_analytic_on_pedaling_problem() {
    let (worst, what, _, _) = compare(FdScheme::Forward, 4);
    println!("forward: worst scaled error {worst:.2e} at {what}");
    assert!(worst < 1e-4, "worst scaled error {worst:.3e} at {what}");
}
