//! The column-coloured finite-difference Jacobian (`tests/support/fd_jacobian.rs`, a
//! comparison mode): its colouring and values on small known problems, and against the
//! hand-derived sparse Jacobian of the pedaling problem.

mod support;

use pedalopt::commands::load_system;
use pedalopt::criteria::CriterionConfig;
use pedalopt::solve::{GuessSource, SolveSettings, build_nlp};
use pedalopt::solver::IpoptSettings;
use pedalopt::transcription::{Dae, Scheme};
use std::path::Path;
use support::fd_jacobian::{FdJacobian, FdScheme, colour_columns};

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

/// Tridiagonal pattern: 3 colours; a dense row: one colour per column.
#[test]
fn colouring_is_valid_and_small() {
    let n: usize = 10;
    let pattern: Vec<(usize, usize)> = (0..n)
        .flat_map(|r| [r.saturating_sub(1), r, (r + 1).min(n - 1)].map(|c| (r, c)))
        .collect();
    let mut pattern = pattern;
    pattern.dedup();
    let colour = colour_columns(n, n, &pattern);
    assert_eq!(colour.iter().max(), Some(&2));
    for r in 0..n {
        let cs: Vec<usize> = pattern
            .iter()
            .filter(|e| e.0 == r)
            .map(|e| colour[e.1])
            .collect();
        let mut u = cs.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), cs.len(), "row {r} has two columns of one colour");
    }
    let dense: Vec<(usize, usize)> = (0..4).map(|c| (0, c)).collect();
    assert_eq!(colour_columns(4, 1, &dense), vec![0, 1, 2, 3]);
}

#[test]
fn matches_a_known_sparse_jacobian() {
    // g0 = x0 x1, g1 = sin x2, g2 = x0² + exp x3.
    let pattern = vec![(0, 0), (0, 1), (1, 2), (2, 0), (2, 3)];
    let x = [0.3f64, -1.2, 0.7, 0.1];
    let exact = [x[1], x[0], x[2].cos(), 2.0 * x[0], x[3].exp()];
    for scheme in [FdScheme::Forward, FdScheme::Central] {
        let mut fd =
            FdJacobian::new(4, 3, &pattern, vec![scheme.relative_step(); 4], scheme).unwrap();
        assert!(fd.n_colours() <= 2);
        let mut vals = vec![0.0; 5];
        let mut g = |x: &[f64], out: &mut [f64]| {
            out[0] = x[0] * x[1];
            out[1] = x[2].sin();
            out[2] = x[0] * x[0] + x[3].exp();
            true
        };
        assert!(fd.values(&x, &mut g, &mut vals));
        let tol = if scheme == FdScheme::Central {
            1e-9
        } else {
            1e-7
        };
        for (a, b) in vals.iter().zip(exact) {
            assert!((a - b).abs() < tol, "{scheme:?}: {a} vs {b}");
        }
    }
}
