//! Annealing vs collocation on the same model and criterion, measured side by side in one run
//! (SPEC §10: "collocation reaches a criterion value at least as low as simulated annealing,
//! at least 100× sooner").
//!
//! ```text
//! cargo bench --bench anneal_vs_collocation                 # modest budget (minutes)
//! PEDALOPT_BENCH_FULL=1 cargo bench --bench anneal_vs_collocation   # shooting defaults
//! PEDALOPT_BENCH_EVALS=300 cargo bench --bench anneal_vs_collocation
//! ```
//!
//! Standard model, ACT (p = 10). Annealing: the seed's multi-start protocol (4 guesses × 2
//! runs, then 2 runs from the best point) with the shooting defaults, budget per run
//! `PEDALOPT_BENCH_EVALS` (default 60; `PEDALOPT_BENCH_FULL` = the default 2000), seed 1, all
//! cores. Its figure is the wall-clock time until the protocol first found its best value,
//! and its value is the criterion on the best pattern's last simulated revolution.
//! Collocation: `solve` with the default guess, N = 50 Hermite–Simpson intervals (override
//! with `PEDALOPT_BENCH_NODES`), tol 1e-6; its figure is the wall-clock time (NLP setup with
//! the default guess included) to the first Ipopt iterate whose objective is at or below
//! annealing's value with a constraint violation ≤ 1e-4 (Ipopt's default `constr_viol_tol`),
//! or to convergence when no earlier iterate qualifies. Both solutions are then re-simulated
//! and compared with `compare`'s metrics; outputs go to `target/bench-anneal-vs-collocation/`.

use pedalopt::commands;
use pedalopt::criteria::CriterionConfig;
use pedalopt::shooting::{Outcome, ProtocolOptions, ShootingConfig, ShootingProblem};
use pedalopt::solve::{GuessSource, SolveSettings};
use pedalopt::solver::IterationInfo;
use pedalopt::transcription::Scheme;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn env_usize(name: &str) -> Option<usize> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let model = Path::new("models/standard.toml");
    let out = PathBuf::from("target/bench-anneal-vs-collocation");
    let sys = commands::load_system(model).expect("standard model");
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let criterion = CriterionConfig::preset("ACT", Some(10.0)).unwrap();
    let full = std::env::var("PEDALOPT_BENCH_FULL").is_ok_and(|v| v != "0");
    let mut config = ShootingConfig::default();
    if !full {
        config.anneal.max_evaluations = env_usize("PEDALOPT_BENCH_EVALS").unwrap_or(60) as u64;
    }
    let seed = 1;
    config.anneal.seed = seed;
    let problem = ShootingProblem::new(sys.clone(), criterion.clone(), &reference, config).unwrap();
    let starts = commands::anneal::initial_guesses(&problem, None, seed).unwrap();
    let ms = &problem.config.multi_start;
    let n_runs = starts.len() * ms.runs_per_start + ms.refine_runs;
    println!(
        "annealing: ACT10, {} parameters, {} runs × {} evaluations, seed {seed}, {} threads",
        problem.parameters.dim(),
        n_runs,
        problem.config.anneal.max_evaluations,
        rayon::current_num_threads()
    );
    let pb = indicatif::ProgressBar::new(n_runs as u64 * problem.config.anneal.max_evaluations);
    let identity = commands::anneal::problem_identity(&problem, "models/standard.toml", "built-in");
    let outcome = commands::anneal::anneal(
        &problem,
        &problem.config.anneal,
        &starts,
        identity,
        None,
        &ProtocolOptions::default(),
        Some(&pb),
    )
    .expect("annealing");
    pb.finish_and_clear();
    let (final_eval, sim) =
        commands::anneal::final_evaluation(&problem, &outcome.result.best_point)
            .expect("final evaluation");
    let Outcome::Scored(score) = &final_eval.outcome else {
        unreachable!()
    };
    let evaluations: u64 = outcome
        .result
        .runs
        .iter()
        .map(|r| r.result.counters.evaluations)
        .sum();
    let sa_time = outcome.time_to_best();
    let sa_value = score.criterion;
    println!(
        "  {evaluations} evaluations in {:.1} s; best J {:.5} (criterion {:.5}, cadence {:.2} rpm, power {:.1} W, end {:+.1}° from TDC) first found after {:.1} s",
        outcome.wall_seconds,
        final_eval.objective,
        sa_value,
        score.cadence_rpm,
        score.power_w,
        score.final_crank_angle_deg,
        sa_time
    );
    let adir = out.join("anneal");
    commands::anneal::write_outputs(
        &adir,
        &problem,
        model,
        &reference,
        &outcome,
        &final_eval,
        &sim,
        seed,
    )
    .expect("annealing outputs");

    let nodes = env_usize("PEDALOPT_BENCH_NODES").unwrap_or(50);
    println!("collocation: ACT10, N = {nodes} Hermite–Simpson, default guess, tol 1e-6");
    let settings = SolveSettings {
        criterion: criterion.clone(),
        intervals: nodes,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: commands::solve::default_ipopt(1e-6, 3000),
        mesh_sequence: Vec::new(),
    };
    let mut reached: Option<(usize, f64)> = None;
    let mut last_objective = f64::NAN;
    let mut cb = |it: &IterationInfo| {
        if reached.is_none() && it.objective <= sa_value && it.primal_infeasibility <= 1e-4 {
            reached = Some((it.iteration, it.elapsed_seconds));
        }
        last_objective = it.objective;
        true
    };
    let t0 = Instant::now();
    let colloc =
        pedalopt::solve::solve(&sys, &settings, &reference, Some(&mut cb)).expect("collocation");
    let total = t0.elapsed().as_secs_f64();
    // The iterates' objective must be the unscaled criterion for the comparison to hold.
    if (last_objective - colloc.report.objective).abs() > 1e-6 * colloc.report.objective.abs() {
        println!(
            "  WARNING: the last iterate's objective {last_objective:e} differs from the solution's {:e} (scaled?)",
            colloc.report.objective
        );
    }
    let setup = colloc.setup_seconds;
    let converged = colloc.report.status.is_success();
    let time_to_value = match reached {
        Some((_, s)) => Some(setup + s),
        None if converged && colloc.objective <= sa_value => Some(total),
        None => None,
    };
    println!(
        "  {} after {} iterations; objective {:.5}; setup {:.2} s + Ipopt {:.2} s = {:.2} s",
        colloc.report.status,
        colloc.report.iterations,
        colloc.objective,
        setup,
        colloc.report.wall_seconds,
        total
    );
    match (reached, time_to_value) {
        (Some((it, _)), Some(t)) => println!(
            "  first iterate at or below annealing's {sa_value:.5} with violation ≤ 1e-4: iteration {it}, {t:.2} s"
        ),
        (None, Some(t)) => {
            println!("  reached annealing's value {sa_value:.5} only at convergence: {t:.2} s")
        }
        _ => println!("  did NOT reach annealing's value {sa_value:.5}"),
    }
    let cdir = out.join("collocation");
    commands::solve::write_outputs(
        &cdir,
        &sys,
        model,
        &settings,
        &colloc,
        &reference,
        "collocation",
    )
    .expect("collocation outputs");

    // The same re-simulation and metrics for both.
    let ma = commands::compare::measure(&problem, &cdir, &reference).expect("measure collocation");
    let mb = commands::compare::measure(&problem, &adir, &reference).expect("measure annealing");
    let table =
        commands::compare::markdown_table(&[("collocation", &ma), ("annealing", &mb)], &criterion);
    println!("\n{table}");
    println!(
        "annealing: criterion {sa_value:.5}, time to its best value {sa_time:.1} s ({evaluations} evaluations, {} threads)",
        rayon::current_num_threads()
    );
    match time_to_value {
        Some(t) => println!(
            "collocation: criterion {:.5} (re-simulated {:.5}), time to a value at least as good {t:.2} s\ntime ratio annealing / collocation = {:.0}",
            colloc.objective,
            ma.score.criterion,
            sa_time / t
        ),
        None => println!("collocation did not reach annealing's value: no time ratio"),
    }
    let record = serde_json::json!({
        "annealing": {"evaluations": evaluations, "runs": n_runs, "budget_per_run": problem.config.anneal.max_evaluations, "threads": rayon::current_num_threads(),
            "wall_seconds": outcome.wall_seconds, "time_to_best_seconds": sa_time, "best_objective": final_eval.objective, "criterion": sa_value},
        "collocation": {"nodes": nodes, "status": colloc.report.status.to_string(), "iterations": colloc.report.iterations, "objective": colloc.objective,
            "resimulated_criterion": ma.score.criterion, "setup_seconds": setup, "total_seconds": total, "time_to_value_seconds": time_to_value},
        "time_ratio": time_to_value.map(|t| sa_time / t),
    });
    std::fs::write(
        out.join("result.json"),
        serde_json::to_string_pretty(&record).unwrap() + "\n",
    )
    .unwrap();
    std::fs::write(out.join("compare.md"), &table).unwrap();
    println!("outputs in {}", out.display());
}
