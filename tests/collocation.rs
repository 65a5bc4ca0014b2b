//! Whole-problem checks of the pedaling collocation: derivatives of every criterion against
//! finite differences, and a small solve that converges, meets the task and re-simulates.

use pedalopt::commands::check_derivatives::check;
use pedalopt::commands::solve::{SolutionFile, default_ipopt};
use pedalopt::criteria::CriterionConfig;
use pedalopt::solve::{GuessSource, SolveSettings, solve};
use pedalopt::system::System;
use pedalopt::transcription::Scheme;

mod common;

fn system() -> System {
    common::standard_system()
}

#[test]
fn every_criterion_passes_the_whole_problem_derivative_check() {
    let sys = system();
    for scheme in [Scheme::HermiteSimpson, Scheme::Trapezoidal] {
        for name in pedalopt::criteria::config::PRESET_NAMES {
            let c = CriterionConfig::preset(name, None).unwrap();
            for (label, r) in check(&sys, c, 4, scheme).unwrap() {
                assert!(
                    r.missing_from_pattern.is_empty(),
                    "{name} {scheme:?} {label}: entries missing from the pattern: {:?}",
                    r.missing_from_pattern
                );
                for (block, b) in &r.blocks {
                    assert_eq!(
                        b.mismatches, 0,
                        "{name} {scheme:?} {label}: block {block}: {:?}",
                        b.mismatch_examples
                    );
                }
                assert_eq!(
                    r.gradient.mismatches, 0,
                    "{name} {scheme:?} {label}: gradient {:?}",
                    r.gradient.mismatch_examples
                );
            }
        }
    }
}

fn solve_act(sys: &System, intervals: usize) -> (pedalopt::solve::SolveOutcome, SolutionFile) {
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let settings = SolveSettings {
        criterion: CriterionConfig::preset("ACT", None).unwrap(),
        intervals,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: default_ipopt(1e-6, 2000),
        mesh_sequence: Vec::new(),
    };
    let out = solve(sys, &settings, &reference, None).unwrap();
    let t = &out.nlp.transcription;
    let sol = SolutionFile {
        format_version: 1,
        kind: "collocation".into(),
        model: "standard".into(),
        period_s: sys.model.task.period(),
        scheme: Some("hermite-simpson".into()),
        intervals: Some(intervals),
        variables: pedalopt::ocp::variable_names(sys),
        times: t.point_times(),
        points: t.point_vectors(&out.report.x),
        criterion: None,
        converged: None,
        multipliers: None,
        provenance: None,
    };
    (out, sol)
}

#[test]
fn small_act_solves_converge_meet_the_task_and_resimulate_better_on_finer_meshes() {
    let sys = system();
    let mut drift = Vec::new();
    let mut balance = Vec::new();
    for n in [10, 20] {
        let (out, sol) = solve_act(&sys, n);
        assert!(
            out.report.status.is_success(),
            "N={n}: status {:?}, violations {:?}",
            out.report.status,
            out.largest_violations
        );
        let derived: Vec<_> = out
            .samples
            .iter()
            .map(|s| pedalopt::analysis::derive(&sys, s))
            .collect();
        let s = pedalopt::analysis::summarise(&sys, &out.samples, &derived);
        assert!(
            (s.cadence_rpm - 80.0).abs() < 1e-9,
            "cadence {}",
            s.cadence_rpm
        );
        assert!(
            (s.power_w - 200.0).abs() <= 2.0 + 1e-6,
            "power {}",
            s.power_w
        );
        // Periodicity is built into the transcription (node N ≡ node 0): the wrap sample repeats
        // the first one with θ + 2π.
        let (first, last) = (&out.samples[0], out.samples.last().unwrap());
        assert!((last.q[0] - first.q[0] - 2.0 * std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(first.activation, last.activation);
        balance.push(s.energy_balance_error.abs());
        let v = pedalopt::commands::verify::verify(&sys, &sol, 1e-8).unwrap();
        drift.push((v.crank_angle_rms_deg, v.pedal_angle_rms_deg));
    }
    // Energy accounting: MTU + passive work = ergometer work + ΔE (ΔE = 0, periodic), to the
    // discretisation error of the mesh, which shrinks with N.
    assert!(
        balance[1] < 0.01 && balance[1] < balance[0],
        "energy balance errors N=10, 20: {balance:?}"
    );
    // The forward re-simulation of the solution's excitations drifts less on the finer mesh.
    eprintln!(
        "re-simulation drift (crank, pedal) RMS deg, N = 10, 20: {drift:?}; energy balance {balance:?}"
    );
    assert!(
        drift[1].0 < 0.7 * drift[0].0 && drift[1].1 < 0.7 * drift[0].1,
        "re-simulation drift (crank, pedal) RMS deg: N=10 {:?}, N=20 {:?}",
        drift[0],
        drift[1]
    );
}
