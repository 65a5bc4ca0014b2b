//! Mesh sequencing and warm starts (`pedalopt::solve::solve` with a mesh sequence, and a
//! stored solution as `--guess`).

use pedalopt::commands::solve::default_ipopt;
use pedalopt::criteria::CriterionConfig;
use pedalopt::solve::{
    GuessSource, MeshGuess, SolveError, SolveSettings, check_mesh_sequence, default_mesh_sequence,
    solve,
};
use pedalopt::system::System;
use pedalopt::transcription::Scheme;

mod common;

fn system() -> System {
    common::standard_system()
}

fn settings(criterion: &str, intervals: usize, sequence: Vec<usize>) -> SolveSettings {
    SolveSettings {
        criterion: CriterionConfig::preset(criterion, None).unwrap(),
        intervals,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: default_ipopt(1e-6, 3000),
        mesh_sequence: sequence,
    }
}

#[test]
fn default_sequences_step_down_to_twelve_intervals() {
    assert_eq!(default_mesh_sequence(100), vec![13, 50]);
    assert_eq!(default_mesh_sequence(200), vec![13, 50, 100]);
    assert_eq!(default_mesh_sequence(400), vec![13, 50, 200]);
    assert_eq!(default_mesh_sequence(50), vec![13, 25]);
    assert_eq!(default_mesh_sequence(31), vec![16]);
    assert_eq!(default_mesh_sequence(23), vec![12]);
    assert!(default_mesh_sequence(20).is_empty());
    for n in 2..300 {
        assert!(
            check_mesh_sequence(&default_mesh_sequence(n), n).is_ok(),
            "{n}"
        );
    }
}

#[test]
fn bad_sequences_are_refused_by_name() {
    for bad in [vec![25, 13], vec![50], vec![60], vec![1, 10], vec![10, 10]] {
        let e = check_mesh_sequence(&bad, 50).unwrap_err();
        assert!(
            matches!(&e, SolveError::MeshSequence { sequence, intervals: 50 } if *sequence == bad),
            "{bad:?}: {e}"
        );
        assert!(e.to_string().contains("mesh sequence"), "{bad:?}: {e}");
    }
    let sys = system();
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let e = solve(&sys, &settings("TRACKING", 10, vec![12]), &reference, None)
        .err()
        .expect("a stage above the final mesh is refused");
    assert!(matches!(e, SolveError::MeshSequence { .. }), "{e}");
}

#[test]
fn a_sequenced_solve_reaches_the_cold_optimum_and_reports_its_stages() {
    let sys = system();
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let cold = solve(&sys, &settings("TRACKING", 24, vec![]), &reference, None).unwrap();
    let seq = solve(&sys, &settings("TRACKING", 24, vec![12]), &reference, None).unwrap();
    assert!(cold.report.is_success() && seq.report.is_success());
    assert_eq!(cold.stages.len(), 1);
    assert_eq!(
        seq.stages.iter().map(|s| s.intervals).collect::<Vec<_>>(),
        vec![12, 24]
    );
    assert_eq!(
        seq.stages.iter().map(|s| s.iterations).sum::<usize>(),
        seq.report.iterations
    );
    let rel = (seq.objective - cold.objective) / cold.objective;
    println!(
        "TRACKING N=24: cold {} iterations, objective {:.9e}; sequence 12 -> 24: {:?} iterations, objective {:.9e} ({rel:+.2e})",
        cold.report.iterations,
        cold.objective,
        seq.stages.iter().map(|s| s.iterations).collect::<Vec<_>>(),
        seq.objective
    );
    // The same optimum, or a lower one (a warm start may end closer to the barrier-free
    // optimum), within 1e-3 relative.
    assert!(
        rel < 1e-3,
        "sequenced objective {rel:+e} above the cold one"
    );
    // The final mesh starts near its optimum: fewer iterations there than cold (measured
    // 2026-12-15: 37 against 71).
    assert!(
        seq.stages[1].iterations < cold.report.iterations,
        "final stage {} vs cold {}",
        seq.stages[1].iterations,
        cold.report.iterations
    );
}

#[test]
fn a_converged_optimum_warm_starts_the_same_mesh_with_its_multipliers() {
    let sys = system();
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let first = solve(&sys, &settings("TRACKING", 16, vec![]), &reference, None).unwrap();
    assert!(first.report.is_success());
    let mut again = settings("TRACKING", 16, vec![]);
    again.guess = GuessSource::Mesh(MeshGuess::from_outcome(&first, true));
    let second = solve(&sys, &again, &reference, None).unwrap();
    assert!(second.report.is_success());
    println!(
        "TRACKING N=16: cold {} iterations, warm restart {} iterations",
        first.report.iterations, second.report.iterations
    );
    assert!(
        second.report.iterations <= 10,
        "{}",
        second.report.iterations
    );
    let rel = ((second.objective - first.objective) / first.objective).abs();
    assert!(rel < 1e-4, "{rel:e}");
}
