//! `pedalopt check-derivatives <model> --criterion <name> --nodes 4`: the whole problem's
//! hand-derived sparse Jacobian and objective gradient against Richardson-extrapolated central
//! differences, worst error per named constraint block, at the default initial guess and at a
//! deterministically perturbed point; exit 1 on any mismatch or missing pattern entry.

use crate::nlp::check::{CheckReport, check_derivatives};
use crate::solve::{GuessSource, SolveSettings, build_nlp};
use crate::transcription::{Dae, Scheme};
use std::path::PathBuf;

/// Finite-difference step of local variable j: 1e-5 of its typical magnitude.
pub fn fd_step(scale: f64) -> f64 {
    1e-5 * scale
}

/// Run the check on one criterion; returns the reports at the two points.
pub fn check(
    sys: &crate::system::System,
    criterion: crate::criteria::CriterionConfig,
    nodes: usize,
    scheme: Scheme,
) -> Result<Vec<(String, CheckReport)>, String> {
    let reference = crate::outputs::load_reference(None, sys.model.crank_length)?;
    let settings = SolveSettings {
        criterion,
        intervals: nodes,
        scheme,
        guess: GuessSource::Default,
        ipopt: Default::default(),
        mesh_sequence: Vec::new(),
    };
    let (mut nlp, _) = build_nlp(sys, &settings, &reference)?;
    let t = &mut nlp.transcription;
    let nv = t.n_vars;
    let scales: Vec<f64> = (0..nv).map(|j| t.dae.variable_scale(j)).collect();
    let x0 = nlp.initial.clone();
    let mut out = vec![(
        "initial guess".to_string(),
        check_derivatives(t, &x0, &|j| fd_step(scales[j % nv])),
    )];
    // A perturbed point (deterministic), kept inside the bounds.
    let n = t.n_x();
    let m = t.n_g();
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    t.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let mut state = 12345u64;
    let x1: Vec<f64> = x0
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            (v + 0.02 * r * scales[i % nv]).clamp(xl[i], xu[i])
        })
        .collect();
    out.push((
        "perturbed point".to_string(),
        check_derivatives(t, &x1, &|j| fd_step(scales[j % nv])),
    ));
    Ok(out)
}

/// Print a report; returns whether it passed.
pub fn print_report(label: &str, r: &CheckReport) -> bool {
    println!(
        "{label}: {} variables, {} constraints, {} Jacobian non-zeros",
        r.variables, r.constraints, r.jacobian_nonzeros
    );
    println!(
        "  {:<52} {:>8} {:>12} {:>10}",
        "constraint block", "entries", "worst error", "mismatches"
    );
    for (name, b) in &r.blocks {
        println!(
            "  {:<52} {:>8} {:>12.2e} {:>10}",
            name, b.entries, b.worst_relative_error, b.mismatches
        );
        for ex in &b.mismatch_examples {
            println!("      mismatch: {ex}");
        }
    }
    println!(
        "  {:<52} {:>8} {:>12.2e} {:>10}",
        "objective gradient",
        r.gradient.entries,
        r.gradient.worst_relative_error,
        r.gradient.mismatches
    );
    for e in &r.missing_from_pattern {
        println!("  missing from the sparsity pattern: {e}");
    }
    let worst = r
        .blocks
        .values()
        .map(|b| b.worst_relative_error)
        .fold(r.gradient.worst_relative_error, f64::max);
    println!(
        "  worst relative error {worst:.2e} (relative to max(|analytic|, |fd|, 100 x fd error estimate)); {}",
        if r.passed() { "PASSED" } else { "FAILED" }
    );
    r.passed()
}

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct CheckDerivativesArgs {
    pub model: PathBuf,
    /// A preset, a criterion file, or `all`.
    #[arg(long)]
    pub criterion: String,
    #[arg(long)]
    pub exponent: Option<f64>,
    #[arg(long, default_value_t = 4)]
    pub nodes: usize,
    #[arg(long, default_value = "hermite-simpson")]
    pub scheme: Scheme,
}

pub fn run(args: &CheckDerivativesArgs) -> Result<i32, String> {
    let (model, criterion, exponent, nodes, scheme) = (
        args.model.as_path(),
        args.criterion.as_str(),
        args.exponent,
        args.nodes,
        args.scheme,
    );
    if nodes < 2 {
        return Err("--nodes must be at least 2".into());
    }
    let sys = super::load_system(model)?;
    let names: Vec<String> = if criterion.eq_ignore_ascii_case("all") {
        crate::criteria::config::PRESET_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        vec![criterion.to_string()]
    };
    let mut ok = true;
    for name in names {
        let c = super::solve::criterion_from_arg(&name, exponent)?;
        println!("== {} ({} , N = {nodes})", c.name, scheme.name());
        for (label, r) in check(&sys, c, nodes, scheme)? {
            ok &= print_report(&label, &r);
        }
    }
    Ok(if ok { 0 } else { 1 })
}
