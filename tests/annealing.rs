//! Integration tests of the simulated-annealing optimiser (`pedalopt::annealing`).

mod support;

use std::f64::consts::{E, PI};
use std::sync::atomic::{AtomicU64, Ordering};
use support::scratch::Scratch;

use pedalopt::annealing::{
    AnnealError, AnnealResult, AnnealSettings, Annealer, Bounds, Checkpoint, MultiStart, Progress,
    ProgressEvent, RunPhase, Termination, anneal,
};

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn ackley(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let sq = x.iter().map(|v| v * v).sum::<f64>() / n;
    let cs = x.iter().map(|v| (2.0 * PI * v).cos()).sum::<f64>() / n;
    -20.0 * (-0.2 * sq.sqrt()).exp() - cs.exp() + 20.0 + E
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (2.0 * PI * v).cos())
            .sum::<f64>()
}

fn max_abs_diff(x: &[f64], target: f64) -> f64 {
    x.iter().map(|v| (v - target).abs()).fold(0.0, f64::max)
}

/// Fast settings for tests that check mechanics rather than optimisation quality:
/// nt = 10 instead of max(100, 5n) (Goffe et al. pp. 90–91: a smaller nt trades robustness
/// for speed).
fn quick(seed: u64) -> AnnealSettings {
    AnnealSettings {
        nt: Some(10),
        seed,
        max_evaluations: 1_000_000,
        ..Default::default()
    }
}

/// Serialised result with the speculation-only counters zeroed, for comparing runs that
/// differ only in `batch_size`.
fn without_speculation_counters(r: &AnnealResult) -> String {
    let mut r = r.clone();
    r.counters.objective_calls = 0;
    r.counters.speculative_discarded = 0;
    r.counters.rounds = 0;
    r.to_reproducible_json()
}

// ---------------------------------------------------------------------------------------
// Finding known minima, with the Corana/Goffe default settings (only the budget raised).
//
// Tolerances: the run ends when the stage-end values agree within eps = 1e-6, so we ask
// for f − f_min < 1e-6. Near the Rosenbrock minimum f ≈ ½ dᵀHd with smallest Hessian
// eigenvalue 0.399 (n = 2) and 0.493 (n = 4), so f < 1e-6 implies |d| < 2.3e-3 and 2.1e-3;
// we check |d|∞ < 2.5e-3. (Over seeds 0..20 the worst observed values were f = 2e-10 and
// 7e-9, |d|∞ = 2e-5 and 1.3e-4.)
// ---------------------------------------------------------------------------------------

fn goffe_defaults(seed: u64) -> AnnealSettings {
    AnnealSettings {
        seed,
        max_evaluations: 3_000_000,
        ..Default::default()
    }
}

#[test]
fn rosenbrock_2d_global_minimum() {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let r = anneal(rosenbrock, &bounds, &[-3.0, -3.0], &goffe_defaults(11)).unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert!(r.best_value < 1e-6, "f = {:e}", r.best_value);
    assert!(
        max_abs_diff(&r.best_point, 1.0) < 2.5e-3,
        "{:?}",
        r.best_point
    );
    assert!(
        (0.3..0.7).contains(&r.acceptance_ratio),
        "Corana's step control keeps acceptance near 0.5: {}",
        r.acceptance_ratio
    );
}

#[test]
fn rosenbrock_4d_global_minimum() {
    // The 4-D Rosenbrock function also has a local minimum near (−1, 1, 1, 1); the start
    // (−3, …) is in its basin side of the valley.
    let bounds = Bounds::uniform(4, -5.0, 5.0).unwrap();
    let r = anneal(rosenbrock, &bounds, &[-3.0; 4], &goffe_defaults(5)).unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert!(r.best_value < 1e-6, "f = {:e}", r.best_value);
    assert!(
        max_abs_diff(&r.best_point, 1.0) < 2.5e-3,
        "{:?}",
        r.best_point
    );
    // nt = max(100, 5n) = 100, ns = 20: a stage is 8000 evaluations.
    assert_eq!(r.stages[0].evaluations, 1 + 8000);
}

#[test]
fn ackley_2d_global_minimum() {
    // Near the origin Ackley ≈ 2.83·|x|, so f < 1e-3 implies |x| < 3.6e-4; we check the
    // issue's 1e-3 on both. Many local minima on the standard domain ±32.768.
    let bounds = Bounds::uniform(2, -32.768, 32.768).unwrap();
    let r = anneal(ackley, &bounds, &[20.0, -25.0], &goffe_defaults(3)).unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert!(r.best_value < 1e-3, "f = {:e}", r.best_value);
    assert!(
        max_abs_diff(&r.best_point, 0.0) < 1e-3,
        "{:?}",
        r.best_point
    );
}

#[test]
fn minimum_on_the_boundary() {
    // min (x0 − 3)² + (x1 + 2)² on [−1, 2] × [−1, 1] is the corner (2, −1), f = 2. Near it
    // f ≈ 2 + 2·(distance along each axis), so f − 2 < 1e-5 implies both coordinates within
    // 5e-6 of the corner. Every trial must stay inside the bounds.
    let bounds = Bounds::new(vec![-1.0, -1.0], vec![2.0, 1.0]).unwrap();
    let b2 = bounds.clone();
    let f = move |x: &[f64]| {
        assert!(b2.contains(x), "trial outside the bounds: {x:?}");
        (x[0] - 3.0).powi(2) + (x[1] + 2.0).powi(2)
    };
    let r = anneal(f, &bounds, &[0.0, 0.0], &quick(2)).unwrap();
    assert_eq!(r.termination, Termination::Converged);
    assert!(r.best_value - 2.0 < 1e-5, "f = {}", r.best_value);
    assert!((r.best_point[0] - 2.0).abs() < 5e-6, "{:?}", r.best_point);
    assert!((r.best_point[1] + 1.0).abs() < 5e-6, "{:?}", r.best_point);
    assert!(
        r.counters.out_of_bounds > 0,
        "steps near the corner leave the box"
    );
}

// ---------------------------------------------------------------------------------------
// Reproducibility and parallel determinism
// ---------------------------------------------------------------------------------------

#[test]
fn same_seed_same_bytes_different_seed_different_path() {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let a = anneal(rosenbrock, &bounds, &[-3.0, 4.0], &quick(9)).unwrap();
    let b = anneal(rosenbrock, &bounds, &[-3.0, 4.0], &quick(9)).unwrap();
    let c = anneal(rosenbrock, &bounds, &[-3.0, 4.0], &quick(10)).unwrap();
    assert_eq!(a.to_reproducible_json(), b.to_reproducible_json());
    assert_ne!(a.best_point, c.best_point);
    assert_eq!(a.history.len(), a.timing.history_seconds.len());
}

#[test]
fn thread_count_and_batch_size_do_not_change_the_result() {
    let bounds = Bounds::uniform(3, -5.0, 5.0).unwrap();
    let run = |threads: usize, batch_size: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let settings = AnnealSettings {
            batch_size,
            ..quick(21)
        };
        pool.install(|| anneal(rosenbrock, &bounds, &[2.0, -1.0, 0.5], &settings).unwrap())
    };
    let serial = run(1, 1);
    let one = run(1, 7);
    let two = run(2, 7);
    let four = run(4, 7);
    // Same batch size: byte-identical, counters included.
    assert_eq!(one.to_reproducible_json(), two.to_reproducible_json());
    assert_eq!(one.to_reproducible_json(), four.to_reproducible_json());
    // Different batch size: identical apart from the cost counters.
    assert_eq!(
        without_speculation_counters(&serial),
        without_speculation_counters(&four)
    );
    let c = &four.counters;
    assert_eq!(serial.counters.objective_calls, serial.counters.evaluations);
    assert_eq!(c.objective_calls, c.evaluations + c.speculative_discarded);
    assert!(
        c.rounds < serial.counters.rounds,
        "speculation needs fewer rounds"
    );
    assert!(
        (c.evaluations - 1) as f64 / c.rounds as f64 > 2.0,
        "a 7-node tree advances ~3 trials per round at acceptance ≈ 0.5: {} / {}",
        c.evaluations - 1,
        c.rounds
    );
}

#[test]
fn objective_calls_are_counted() {
    let calls = AtomicU64::new(0);
    let f = |x: &[f64]| {
        calls.fetch_add(1, Ordering::Relaxed);
        rosenbrock(x)
    };
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let settings = AnnealSettings {
        batch_size: 5,
        max_evaluations: 5_000,
        ..quick(4)
    };
    let r = anneal(f, &bounds, &[0.0, 0.0], &settings).unwrap();
    assert_eq!(r.termination, Termination::MaxEvaluations);
    assert_eq!(r.counters.evaluations, 5_000);
    assert_eq!(calls.load(Ordering::Relaxed), r.counters.objective_calls);
}

// ---------------------------------------------------------------------------------------
// Checkpoint and resume
// ---------------------------------------------------------------------------------------

fn resume_matches_uninterrupted(batch_size: usize) {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let full = AnnealSettings {
        batch_size,
        ..quick(33)
    };
    let reference = Annealer::new(rosenbrock, bounds.clone(), full.clone())
        .unwrap()
        .run(&[-1.0, 3.0])
        .unwrap()
        .result;
    assert_eq!(reference.termination, Termination::Converged);

    // Stop in the middle of a stage and of a step-adjustment period (12 345 is not a
    // multiple of ns·n = 40), write the checkpoint as JSON, read it back, resume.
    let short = AnnealSettings {
        max_evaluations: 12_345,
        ..full.clone()
    };
    let first = Annealer::new(rosenbrock, bounds.clone(), short)
        .unwrap()
        .run(&[-1.0, 3.0])
        .unwrap();
    assert_eq!(first.result.termination, Termination::MaxEvaluations);
    assert_eq!(first.checkpoint.state.evaluations(), 12_345);
    let json = first.checkpoint.to_json().unwrap();
    let checkpoint = Checkpoint::from_json(&json).unwrap();
    assert_eq!(checkpoint, first.checkpoint);

    let resumed = Annealer::new(rosenbrock, bounds, full)
        .unwrap()
        .resume(checkpoint)
        .unwrap()
        .result;
    assert_eq!(
        resumed.to_reproducible_json(),
        reference.to_reproducible_json()
    );
}

#[test]
fn resume_equals_uninterrupted_serial() {
    resume_matches_uninterrupted(1);
}

#[test]
fn resume_equals_uninterrupted_speculative() {
    // With speculation the checkpoint carries the evaluated-but-unused trials, so even
    // objective_calls and speculative_discarded continue exactly.
    resume_matches_uninterrupted(6);
}

#[test]
fn periodic_checkpoints_resume_exactly_and_files_round_trip() {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let settings = AnnealSettings {
        checkpoint_interval: Some(5_000),
        batch_size: 3,
        ..quick(8)
    };
    let mut saved = Vec::new();
    let reference = Annealer::new(rosenbrock, bounds.clone(), settings.clone())
        .unwrap()
        .on_checkpoint(|c| {
            saved.push(c.clone());
            Ok(())
        })
        .run(&[4.0, 4.0])
        .unwrap()
        .result;
    let total = reference.counters.evaluations;
    // One checkpoint every 5000 evaluations plus the final one.
    assert_eq!(saved.len() as u64, total / 5_000 + 1);
    assert_eq!(saved[1].state.evaluations(), 10_000);
    assert_eq!(
        saved.last().unwrap().state.termination(),
        Some(Termination::Converged)
    );

    let dir = Scratch::new("anneal");
    let path = dir.join("ckpt.json");
    saved[1].save(&path).unwrap();
    let loaded = Checkpoint::load(&path).unwrap();
    assert_eq!(loaded, saved[1]);

    let resumed = Annealer::new(rosenbrock, bounds.clone(), settings.clone())
        .unwrap()
        .resume(loaded)
        .unwrap()
        .result;
    assert_eq!(
        resumed.to_reproducible_json(),
        reference.to_reproducible_json()
    );

    // A converged checkpoint resumes to the same result without evaluating anything.
    let never = |_: &[f64]| -> f64 { panic!("a converged run must not evaluate") };
    let again = Annealer::new(never, bounds, settings)
        .unwrap()
        .resume(saved.last().unwrap().clone())
        .unwrap()
        .result;
    assert_eq!(
        again.to_reproducible_json(),
        reference.to_reproducible_json()
    );
}

#[test]
fn wall_time_stop_then_resume_equals_uninterrupted() {
    let bounds = Bounds::uniform(4, -5.0, 5.0).unwrap();
    let full = quick(17);
    let reference = anneal(rosenbrock, &bounds, &[0.0; 4], &full).unwrap();
    let timed = AnnealSettings {
        max_wall_seconds: Some(1e-3),
        ..full.clone()
    };
    let first = Annealer::new(rosenbrock, bounds.clone(), timed)
        .unwrap()
        .run(&[0.0; 4])
        .unwrap();
    assert_eq!(first.result.termination, Termination::MaxWallTime);
    assert!(first.result.counters.evaluations < reference.counters.evaluations);
    let resumed = Annealer::new(rosenbrock, bounds, full)
        .unwrap()
        .resume(first.checkpoint)
        .unwrap()
        .result;
    assert_eq!(
        resumed.to_reproducible_json(),
        reference.to_reproducible_json()
    );
}

#[test]
fn resume_rejects_changed_algorithm_settings() {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let short = AnnealSettings {
        max_evaluations: 1_000,
        ..quick(1)
    };
    let first = Annealer::new(rosenbrock, bounds.clone(), short.clone())
        .unwrap()
        .run(&[0.0, 0.0])
        .unwrap();
    let changed = AnnealSettings {
        temperature_reduction: 0.5,
        ..short.clone()
    };
    let err = Annealer::new(rosenbrock, bounds.clone(), changed)
        .unwrap()
        .resume(first.checkpoint.clone())
        .unwrap_err();
    assert!(matches!(err, AnnealError::CheckpointMismatch { .. }));
    assert_eq!(err.field(), Some("temperature_reduction"));

    let other_bounds = Bounds::uniform(2, -4.0, 5.0).unwrap();
    let err = Annealer::new(rosenbrock, other_bounds, short)
        .unwrap()
        .resume(first.checkpoint)
        .unwrap_err();
    assert_eq!(err.field(), Some("bounds"));
}

// ---------------------------------------------------------------------------------------
// Settings validation
// ---------------------------------------------------------------------------------------

#[test]
fn validation_errors_name_the_field() {
    let bounds = Bounds::uniform(2, 0.0, 1.0).unwrap();
    let base = AnnealSettings::default();
    let cases: Vec<(&str, AnnealSettings)> = vec![
        (
            "initial_temperature",
            AnnealSettings {
                initial_temperature: 0.0,
                ..base.clone()
            },
        ),
        (
            "initial_temperature",
            AnnealSettings {
                initial_temperature: f64::NAN,
                ..base.clone()
            },
        ),
        (
            "temperature_reduction",
            AnnealSettings {
                temperature_reduction: -0.5,
                ..base.clone()
            },
        ),
        (
            "ns",
            AnnealSettings {
                ns: 0,
                ..base.clone()
            },
        ),
        (
            "nt",
            AnnealSettings {
                nt: Some(0),
                ..base.clone()
            },
        ),
        (
            "neps",
            AnnealSettings {
                neps: 0,
                ..base.clone()
            },
        ),
        (
            "eps",
            AnnealSettings {
                eps: -1.0,
                ..base.clone()
            },
        ),
        (
            "step_adjustment",
            AnnealSettings {
                step_adjustment: Some(vec![2.0]),
                ..base.clone()
            },
        ),
        (
            "step_adjustment[1]",
            AnnealSettings {
                step_adjustment: Some(vec![2.0, 0.0]),
                ..base.clone()
            },
        ),
        (
            "initial_step",
            AnnealSettings {
                initial_step: Some(vec![0.1; 3]),
                ..base.clone()
            },
        ),
        (
            "initial_step[0]",
            AnnealSettings {
                initial_step: Some(vec![f64::INFINITY, 0.1]),
                ..base.clone()
            },
        ),
        (
            "max_evaluations",
            AnnealSettings {
                max_evaluations: 0,
                ..base.clone()
            },
        ),
        (
            "max_wall_seconds",
            AnnealSettings {
                max_wall_seconds: Some(-1.0),
                ..base.clone()
            },
        ),
        (
            "batch_size",
            AnnealSettings {
                batch_size: 0,
                ..base.clone()
            },
        ),
        (
            "checkpoint_interval",
            AnnealSettings {
                checkpoint_interval: Some(0),
                ..base.clone()
            },
        ),
    ];
    for (field, settings) in cases {
        let err = Annealer::new(rosenbrock, bounds.clone(), settings)
            .err()
            .unwrap();
        assert_eq!(err.field(), Some(field), "{err}");
        assert!(err.to_string().contains(field), "{err}");
    }
    assert!(base.validate().is_ok());

    let err = Bounds::new(vec![0.0, 1.0], vec![1.0, 1.0]).unwrap_err();
    assert_eq!(err.field(), Some("bounds.upper[1]"));
    let err = Bounds::new(vec![f64::NEG_INFINITY], vec![1.0]).unwrap_err();
    assert_eq!(err.field(), Some("bounds.lower[0]"));

    let mut annealer = Annealer::new(rosenbrock, bounds, base).unwrap();
    assert_eq!(
        annealer.run(&[0.5, 1.5]).unwrap_err().field(),
        Some("start[1]")
    );
    assert_eq!(annealer.run(&[0.5]).unwrap_err().field(), Some("start"));
}

#[test]
fn settings_deserialise_with_defaults_and_reject_typos() {
    let s: AnnealSettings =
        serde_json::from_str(r#"{"rt": 0.5, "initial_temperature": 2.0, "seed": 3}"#).unwrap();
    assert_eq!(s.temperature_reduction, 0.5);
    assert_eq!(s.ns, 20);
    assert_eq!(s.neps, 4);
    assert!(serde_json::from_str::<AnnealSettings>(r#"{"temprature": 1.0}"#).is_err());
    let back: AnnealSettings = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(back, s);
}

// ---------------------------------------------------------------------------------------
// Non-finite objective values
// ---------------------------------------------------------------------------------------

#[test]
fn nan_and_infinite_trials_are_rejected_and_counted() {
    // (x0 − 2)² + (x1 − 2)², undefined (NaN) where x0 + x1 > 1 and +∞ where x0 < −2:
    // the minimum over the defined region is (0.5, 0.5), f = 4.5.
    let f = |x: &[f64]| {
        if x[0] + x[1] > 1.0 {
            f64::NAN
        } else if x[0] < -2.0 {
            f64::INFINITY
        } else {
            (x[0] - 2.0).powi(2) + (x[1] - 2.0).powi(2)
        }
    };
    let bounds = Bounds::uniform(2, -3.0, 3.0).unwrap();
    let r = anneal(f, &bounds, &[-1.0, -1.0], &quick(6)).unwrap();
    assert!(r.counters.nonfinite > 0);
    assert!(r.best_value.is_finite());
    assert!((r.best_value - 4.5).abs() < 1e-3, "f = {}", r.best_value);
    assert!(
        max_abs_diff(&r.best_point, 0.5) < 1e-3,
        "{:?}",
        r.best_point
    );
    assert_eq!(
        r.counters.accepted + r.counters.rejected,
        r.counters.evaluations - 1
    );

    let err = anneal(f, &bounds, &[1.0, 1.0], &quick(6)).unwrap_err();
    assert!(matches!(err, AnnealError::NonFiniteStart { .. }));
}

#[test]
fn nan_values_in_a_speculative_checkpoint_resume_exactly() {
    let f = |x: &[f64]| {
        if x[0] > 0.5 { f64::NAN } else { rosenbrock(x) }
    };
    let bounds = Bounds::uniform(2, -2.0, 2.0).unwrap();
    let full = AnnealSettings {
        batch_size: 7,
        ..quick(12)
    };
    let reference = anneal(f, &bounds, &[-1.0, -1.0], &full).unwrap();
    // With this seed, the run stopped at 3021 evaluations holds four unused speculative
    // values, three of them NaN (written as JSON null).
    let first = Annealer::new(
        f,
        bounds.clone(),
        AnnealSettings {
            max_evaluations: 3_021,
            ..full.clone()
        },
    )
    .unwrap()
    .run(&[-1.0, -1.0])
    .unwrap();
    let json = first.checkpoint.to_json().unwrap();
    assert!(json.contains(r#"{"path":[true],"value":null}"#), "{json}");
    let checkpoint = Checkpoint::from_json(&json).unwrap();
    let resumed = Annealer::new(f, bounds, full)
        .unwrap()
        .resume(checkpoint)
        .unwrap()
        .result;
    assert_eq!(
        resumed.to_reproducible_json(),
        reference.to_reproducible_json()
    );
}

// ---------------------------------------------------------------------------------------
// Progress, history, algorithm structure
// ---------------------------------------------------------------------------------------

#[test]
fn progress_reports_and_loop_structure() {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let mut reports: Vec<Progress> = Vec::new();
    let result = {
        let mut annealer = Annealer::new(rosenbrock, bounds, quick(3))
            .unwrap()
            .on_progress(|p| reports.push(p.clone()));
        annealer.run(&[-2.0, 2.0]).unwrap().result
    };
    assert_eq!(reports.first().unwrap().event, ProgressEvent::Started);
    assert_eq!(reports.last().unwrap().event, ProgressEvent::Finished);
    assert!(
        reports
            .windows(2)
            .all(|w| w[0].evaluations <= w[1].evaluations)
    );
    let steps = reports
        .iter()
        .filter(|p| p.event == ProgressEvent::StepAdjusted)
        .collect::<Vec<_>>();
    // Step adjustment every ns·n = 40 evaluations (after the start point).
    assert!(steps.iter().all(|p| (p.evaluations - 1) % 40 == 0));
    let stage_ends = reports
        .iter()
        .filter(|p| p.event == ProgressEvent::StageEnded)
        .count() as u64;
    assert_eq!(stage_ends, result.stages_completed);
    // Temperature reduction every nt·ns·n = 400 evaluations by the factor rt = 0.85.
    for (i, s) in result.stages.iter().enumerate() {
        assert_eq!(s.evaluations, 1 + 400 * (i as u64 + 1));
        assert!((s.temperature - 5.0 * 0.85f64.powi(i as i32)).abs() < 1e-12);
    }
    // Convergence test: the last neps = 4 stage-end values agree within eps, and the last
    // equals the best.
    let last = &result.stages[result.stages.len() - 4..];
    assert!(
        last.iter()
            .all(|s| (s.current_value - last[3].current_value).abs() <= 1e-6)
    );
    assert!(last[3].current_value - result.best_value <= 1e-6);
    // History: strictly decreasing best values, ending at the best.
    assert!(result.history.windows(2).all(|w| w[1].value < w[0].value));
    assert_eq!(result.history.last().unwrap().value, result.best_value);
    let (eval, secs) = result.time_to_value(result.best_value).unwrap();
    assert_eq!(eval, result.history.last().unwrap().evaluation);
    assert!(secs <= result.timing.elapsed_seconds);
}

// ---------------------------------------------------------------------------------------
// Multi-start protocol
// ---------------------------------------------------------------------------------------

#[test]
fn multi_start_protocol() {
    let bounds = Bounds::uniform(2, -5.12, 5.12).unwrap();
    let starts = vec![vec![4.0, 4.0], vec![-3.0, 2.0], vec![1.0, -4.5]];
    let settings = AnnealSettings {
        nt: Some(5),
        ..quick(2024)
    };
    let run = |parallel_runs: bool| {
        Annealer::new(rastrigin, bounds.clone(), settings.clone())
            .unwrap()
            .multi_start(
                &starts,
                &MultiStart {
                    parallel_runs,
                    ..MultiStart::default()
                },
            )
            .unwrap()
    };
    let m = run(true);
    assert_eq!(m.runs.len(), 3 * 2 + 2);
    for (i, r) in m.runs.iter().enumerate() {
        assert_eq!(r.index, i);
    }
    let initial: Vec<_> = m
        .runs
        .iter()
        .filter(|r| r.phase == RunPhase::Initial)
        .collect();
    let refine: Vec<_> = m
        .runs
        .iter()
        .filter(|r| r.phase == RunPhase::Refine)
        .collect();
    assert_eq!((initial.len(), refine.len()), (6, 2));
    // Initial runs start from the guesses; refine runs from the best initial run's best point.
    for r in &initial {
        assert_eq!(r.start, starts[r.start_index.unwrap()]);
    }
    let best_initial = initial
        .iter()
        .min_by(|a, b| a.result.best_value.total_cmp(&b.result.best_value))
        .unwrap();
    for r in &refine {
        assert_eq!(r.refined_from, Some(best_initial.index));
        assert_eq!(r.start, best_initial.result.best_point);
    }
    // Distinct seeds; the reported best is the best of all runs.
    let mut seeds: Vec<u64> = m.runs.iter().map(|r| r.seed).collect();
    seeds.sort_unstable();
    seeds.dedup();
    assert_eq!(seeds.len(), m.runs.len());
    assert!(m.runs.iter().all(|r| r.result.best_value >= m.best_value));
    assert_eq!(m.best_value, m.runs[m.best_run].result.best_value);
    assert!(
        m.best_value < 1e-6,
        "Rastrigin global minimum 0: {}",
        m.best_value
    );
    // Parallel and sequential execution give the same bytes.
    assert_eq!(m.to_reproducible_json(), run(false).to_reproducible_json());
}

#[test]
fn multi_start_progress_and_checkpoints_carry_the_run() {
    let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
    let settings = AnnealSettings {
        max_evaluations: 2_000,
        ..quick(1)
    };
    let mut finished = Vec::new();
    let mut checkpoints = Vec::new();
    let m = {
        let mut annealer = Annealer::new(rosenbrock, bounds.clone(), settings.clone())
            .unwrap()
            .on_progress(|p| {
                if p.event == ProgressEvent::Finished {
                    finished.push(p.run);
                }
            })
            .on_checkpoint(|c| {
                checkpoints.push(c.clone());
                Ok(())
            });
        annealer
            .multi_start(
                &[vec![0.0, 0.0]],
                &MultiStart {
                    runs_per_start: 3,
                    refine_runs: 1,
                    parallel_runs: true,
                },
            )
            .unwrap()
    };
    finished.sort_unstable();
    assert_eq!(finished, vec![0, 1, 2, 3]);
    assert_eq!(checkpoints.len(), 4);
    // Any run of a multi-start can be continued on its own from its checkpoint.
    let c = checkpoints.iter().find(|c| c.run == 2).unwrap().clone();
    let longer = AnnealSettings {
        max_evaluations: 4_000,
        ..settings
    };
    let resumed = Annealer::new(rosenbrock, bounds, longer)
        .unwrap()
        .resume(c)
        .unwrap();
    assert_eq!(resumed.result.counters.evaluations, 4_000);
    assert!(resumed.result.best_value <= m.runs[2].result.best_value);

    let err = Annealer::new(rosenbrock, Bounds::uniform(2, -1.0, 1.0).unwrap(), quick(1))
        .unwrap()
        .multi_start(&[vec![0.0, 0.0], vec![0.0, 3.0]], &MultiStart::default())
        .unwrap_err();
    assert_eq!(err.field(), Some("starts[1][1]"));
}
