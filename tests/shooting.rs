//! Shooting + annealing: the penalties act, the same seed gives the same files, and a
//! resumed protocol equals an uninterrupted one. Simulations are kept short (fewer
//! revolutions and samples where the property does not need the full four) so the tests run
//! in seconds.

mod support;

use pedalopt::annealing::AnnealSettings;
use pedalopt::commands::anneal::{AnnealArgs, problem_identity};
use pedalopt::criteria::CriterionConfig;
use pedalopt::reference::ReferenceSet;
use pedalopt::shooting::{
    Outcome, Penalties, ProtocolCheckpoint, ProtocolOptions, RevolutionScore, ShootingConfig,
    ShootingProblem,
};
use pedalopt::simulate::IntegratorSettings;
use std::path::{Path, PathBuf};
use support::scratch::Scratch;

const MODEL: &str = "models/standard.toml";

fn reference(sys: &pedalopt::system::System) -> ReferenceSet {
    pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap()
}

fn problem(config: ShootingConfig) -> ShootingProblem {
    let sys = pedalopt::commands::load_system(Path::new(MODEL)).unwrap();
    let r = reference(&sys);
    ShootingProblem::new(
        sys,
        CriterionConfig::preset("ACT", None).unwrap(),
        &r,
        config,
    )
    .unwrap()
}

fn scored(p: &ShootingProblem, x: &[f64]) -> RevolutionScore {
    match p.evaluate(x).outcome {
        Outcome::Scored(s) => s,
        Outcome::Failed { time, message } => panic!("simulation failed at {time}: {message}"),
    }
}

#[test]
fn penalty_functions() {
    let task = pedalopt::model::Task {
        cadence_rpm: 80.0,
        power_w: 200.0,
        power_tolerance: 0.01,
    };
    let on = Penalties::of(&task, 80.0, 200.0, 8.0 * std::f64::consts::PI);
    assert_eq!((on.cadence, on.power), (0.0, 0.0));
    assert!(on.final_crank_angle < 1e-24);
    // Inside the ±1 % power band: no power penalty; outside: quadratic, 1 at twice the band.
    assert_eq!(Penalties::of(&task, 80.0, 201.9, 0.0).power, 0.0);
    assert_eq!(Penalties::of(&task, 80.0, 198.1, 0.0).power, 0.0);
    assert!((Penalties::of(&task, 80.0, 204.0, 0.0).power - 1.0).abs() < 1e-9);
    assert!((Penalties::of(&task, 80.0, 196.0, 0.0).power - 1.0).abs() < 1e-9);
    assert!((Penalties::of(&task, 88.0, 200.0, 0.0).cadence - 0.01).abs() < 1e-12);
    // The final angle is wrapped: 10° past or short of TDC after four turns cost the same.
    let past = Penalties::of(
        &task,
        80.0,
        200.0,
        8.0 * std::f64::consts::PI + 10f64.to_radians(),
    )
    .final_crank_angle;
    let short = Penalties::of(
        &task,
        80.0,
        200.0,
        8.0 * std::f64::consts::PI - 10f64.to_radians(),
    )
    .final_crank_angle;
    assert!((past - 10f64.to_radians().powi(2)).abs() < 1e-12 && (past - short).abs() < 1e-12);
}

/// A pattern too weak for the task has a lower criterion (less activation) but scores worse
/// because it misses the cadence and the power; one too strong misses them the other way;
/// and the same revolution ending away from TDC scores worse by the final-angle penalty alone.
#[test]
fn penalties_act_on_simulated_patterns() {
    let p = problem(ShootingConfig::default());
    let good = p.parameters.default_pattern();
    let sg = scored(&p, &good);
    assert!(
        (sg.cadence_rpm - 80.0).abs() < 1.0 && (sg.power_w - 200.0).abs() < 6.0,
        "reasonable pattern: {} rpm, {} W",
        sg.cadence_rpm,
        sg.power_w
    );
    let scale = |k: f64| -> Vec<f64> {
        let mut x = good.clone();
        for b in 0..p.parameters.n_blocks() {
            x[3 * b + 2] = (x[3 * b + 2] * k).clamp(0.01, 1.0);
        }
        x
    };
    let weak = scored(&p, &scale(0.9));
    assert!(
        weak.cadence_rpm < sg.cadence_rpm - 1.0 && weak.power_w < 198.0,
        "{} rpm {} W",
        weak.cadence_rpm,
        weak.power_w
    );
    assert!(weak.criterion < sg.criterion, "less activation, lower ACT");
    assert!(weak.penalties.cadence > 10.0 * sg.penalties.cadence && weak.penalties.power > 0.0);
    assert!(
        weak.objective > sg.objective,
        "weak J {} vs {}",
        weak.objective,
        sg.objective
    );
    let strong = scored(&p, &scale(1.04));
    assert!(
        strong.cadence_rpm > sg.cadence_rpm + 0.3 && strong.power_w > 204.0,
        "{} rpm {} W",
        strong.cadence_rpm,
        strong.power_w
    );
    assert!(strong.penalties.power > 0.0 && strong.objective > sg.objective);
    // The same revolution, turned by 25°: identical cadence, power and ACT, worse J.
    let run = p.simulate(&good, IntegratorSettings::default()).unwrap();
    let mut turned = p.last_revolution(&run).to_vec();
    for s in &mut turned {
        s.q[0] += 25f64.to_radians();
    }
    let st = p.score(&turned);
    let s0 = p.score(p.last_revolution(&run));
    assert_eq!(
        s0, sg,
        "score() of the last revolution is the evaluation's score"
    );
    assert!(
        (st.cadence_rpm - s0.cadence_rpm).abs() < 1e-9
            && (st.power_w - s0.power_w).abs() < 1e-9
            && (st.criterion - s0.criterion).abs() < 1e-12
    );
    assert!(
        st.penalties.final_crank_angle > s0.penalties.final_crank_angle + 0.1
            && st.objective > s0.objective + 1.0
    );
}

/// A simulation that cannot run (all muscles off: the feet rotate about the pedals until a
/// leg cannot reach its pedal) scores the finite failure penalty, higher the earlier it fails.
#[test]
fn failures_score_a_finite_penalty() {
    let p = problem(ShootingConfig::default());
    let mut off = p.parameters.default_pattern();
    for b in 0..p.parameters.n_blocks() {
        off[3 * b + 2] = 0.01;
    }
    let e = p.evaluate(&off);
    let Outcome::Failed { time, message } = e.outcome else {
        panic!("expected a failed simulation, got {:?}", e.outcome)
    };
    assert!(time > 0.0 && time < p.duration());
    // The outcome records the simulation's error: its time and its message.
    let err = p.simulate(&off, p.annealing_integrator()).unwrap_err();
    assert_eq!((err.time(), err.to_string()), (time, message));
    assert!(
        e.objective.is_finite()
            && e.objective == p.failure_value(time)
            && e.objective > p.config.failure_penalty
    );
    assert!(
        p.failure_value(0.1) > p.failure_value(2.9),
        "later failures score better"
    );
}

fn fast_config() -> ShootingConfig {
    let mut c = ShootingConfig {
        revolutions: 1,
        samples_per_revolution: 60,
        ..Default::default()
    };
    c.starts.count = 1;
    c.multi_start.runs_per_start = 2;
    c.multi_start.refine_runs = 1;
    c.anneal.checkpoint_interval = Some(3);
    c
}

fn run_anneal(
    p: &ShootingProblem,
    budget: u64,
    resume: Option<ProtocolCheckpoint>,
    options: &ProtocolOptions,
) -> Result<pedalopt::shooting::ProtocolOutcome, String> {
    let settings = AnnealSettings {
        max_evaluations: budget,
        seed: 11,
        ..p.config.anneal.clone()
    };
    let starts = pedalopt::commands::anneal::initial_guesses(p, None, 11).unwrap();
    let id = problem_identity(p, MODEL, "built-in");
    pedalopt::commands::anneal::anneal(p, &settings, &starts, id, resume, options, None)
}

/// Interrupted after a few checkpoints (as a crash would) and resumed from the file, the
/// protocol ends exactly as an uninterrupted one; so does one finished with a smaller budget
/// and resumed with the larger budget (its refine run is restarted from the new best point).
#[test]
fn resume_equals_uninterrupted() {
    let p = problem(fast_config());
    let dir = Scratch::new("shooting-resume");
    let full = run_anneal(&p, 8, None, &ProtocolOptions::default()).unwrap();
    let path = dir.join("ck.json");
    let interrupted = run_anneal(
        &p,
        8,
        None,
        &ProtocolOptions {
            checkpoint_path: Some(path.clone()),
            interrupt_after_checkpoints: Some(3),
        },
    );
    assert!(interrupted.is_err(), "the hook interrupts the protocol");
    let ck = ProtocolCheckpoint::load(&path).unwrap();
    assert!(
        ck.evaluations() > 0 && ck.evaluations() < 24,
        "{} evaluations in the checkpoint",
        ck.evaluations()
    );
    let resumed = run_anneal(
        &p,
        8,
        Some(ck),
        &ProtocolOptions {
            checkpoint_path: Some(path.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        resumed.result.to_reproducible_json(),
        full.result.to_reproducible_json()
    );
    assert_eq!(resumed.checkpoint, full.checkpoint);
    // Smaller budget first, then resumed with the full one.
    let small_path = dir.join("small.json");
    let small = run_anneal(
        &p,
        4,
        None,
        &ProtocolOptions {
            checkpoint_path: Some(small_path.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_ne!(
        small.result.to_reproducible_json(),
        full.result.to_reproducible_json()
    );
    let grown = run_anneal(
        &p,
        8,
        Some(ProtocolCheckpoint::load(&small_path).unwrap()),
        &ProtocolOptions::default(),
    )
    .unwrap();
    assert_eq!(
        grown.result.to_reproducible_json(),
        full.result.to_reproducible_json()
    );
    // A different problem does not resume.
    let mut other_cfg = fast_config();
    other_cfg.weights.cadence = 1.0;
    let other = problem(other_cfg);
    assert!(
        run_anneal(
            &other,
            8,
            Some(ProtocolCheckpoint::load(&path).unwrap()),
            &ProtocolOptions::default()
        )
        .unwrap_err()
        .contains("different problem")
    );
}

fn write_config(dir: &Path) -> PathBuf {
    let path = dir.join("shooting.toml");
    std::fs::write(
        &path,
        "format_version = 1\n[shooting]\nrevolutions = 2\nsamples_per_revolution = 90\n[shooting.multi_start]\nruns_per_start = 1\nrefine_runs = 1\n[shooting.starts]\ncount = 2\n[shooting.anneal]\ncheckpoint_interval = 2\n",
    )
    .unwrap();
    path
}

fn args(dir: &Path, out: &str, config: &Path, resume: Option<PathBuf>) -> AnnealArgs {
    AnnealArgs {
        model: PathBuf::from(MODEL),
        criterion: "ACT".into(),
        exponent: None,
        seed: 5,
        budget: Some("3".into()),
        config: Some(config.to_path_buf()),
        start: None,
        resume,
        out: dir.join(out),
        reference: None,
        threads: None,
        quiet: true,
        force: false,
    }
}

/// Same seed and evaluation budget: every output file but timing.json is byte-identical, and
/// the files are the ones `solve` writes plus the annealing ones.
#[test]
fn same_seed_same_files() {
    let dir = Scratch::new("shooting-files");
    let config = write_config(&dir);
    for out in ["a", "b"] {
        let code = pedalopt::commands::anneal::run(&args(&dir, out, &config, None)).unwrap();
        assert!(code == 0 || code == 1);
    }
    let mut names: Vec<String> = std::fs::read_dir(dir.join("a"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for f in [
        "summary.json",
        "timeseries.csv",
        "solution.json",
        "excitation.toml",
        "anneal.json",
        "timing.json",
        "anneal.checkpoint.json",
        "kinematics.svg",
        "kinetics.svg",
        "muscles.svg",
        "energetics.svg",
        "muscle_forces.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
    }
    for n in &names {
        let (a, b) = (
            std::fs::read(dir.join("a").join(n)).unwrap(),
            std::fs::read(dir.join("b").join(n)).unwrap(),
        );
        if n == "timing.json" {
            continue;
        }
        assert!(a == b, "{n} differs between two runs with the same seed");
    }
    // summary.json has solve's keys with the wall-clock fields null.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("a/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["kind"], "annealing");
    assert!(s["solve_seconds"].is_null() && s["objective"].as_f64().unwrap() > 0.0);
    // The solution is a valid warm start and the pattern a valid excitation file.
    let sys = pedalopt::commands::load_system(Path::new(MODEL)).unwrap();
    assert!(matches!(
        pedalopt::commands::solve::guess_from(Some(&dir.join("a")), &sys).unwrap(),
        pedalopt::solve::GuessSource::Points { .. }
    ));
    pedalopt::commands::simulate::load_excitation(&dir.join("a/excitation.toml"), &sys).unwrap();
    // Another seed gives another result.
    let mut other = args(&dir, "c", &config, None);
    other.seed = 6;
    pedalopt::commands::anneal::run(&other).unwrap();
    assert_ne!(
        std::fs::read(dir.join("a/anneal.json")).unwrap(),
        std::fs::read(dir.join("c/anneal.json")).unwrap()
    );
}

/// The protocol refuses, by name, what it cannot run or resume (each refusal is the only
/// guard on that input): no initial guesses, no runs per start, and a checkpoint of another
/// format, seed, multi-start protocol or set of initial guesses; a checkpoint file that is
/// missing, not a checkpoint or of another format.
#[test]
fn protocol_refusals_are_named() {
    use pedalopt::annealing::{Bounds, MultiStart};
    use pedalopt::shooting::{ProtocolError, run_protocol};
    let objective = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
    let bounds = Bounds::new(vec![-1.0; 2], vec![1.0; 2]).unwrap();
    let settings = AnnealSettings {
        max_evaluations: 50,
        seed: 3,
        ..Default::default()
    };
    let ms = MultiStart {
        runs_per_start: 1,
        refine_runs: 0,
        parallel_runs: false,
    };
    let starts = vec![vec![0.5, -0.5]];
    let id = serde_json::json!({"problem": "sphere"});
    let opts = ProtocolOptions::default();
    let run = |settings: &AnnealSettings,
               ms: &MultiStart,
               starts: &[Vec<f64>],
               resume: Option<ProtocolCheckpoint>| {
        run_protocol(
            &objective,
            &bounds,
            settings,
            ms,
            starts,
            id.clone(),
            resume,
            &opts,
        )
    };
    let done = run(&settings, &ms, &starts, None).unwrap().checkpoint;
    let msg = |e: ProtocolError| e.to_string();
    assert_eq!(
        msg(run(&settings, &ms, &[], None).unwrap_err()),
        "the protocol needs at least one initial guess"
    );
    let none = MultiStart {
        runs_per_start: 0,
        ..ms.clone()
    };
    assert_eq!(
        msg(run(&settings, &none, &starts, None).unwrap_err()),
        "runs_per_start must be at least 1"
    );
    let mut other_format = done.clone();
    other_format.format = 99;
    assert_eq!(
        msg(run(&settings, &ms, &starts, Some(other_format.clone())).unwrap_err()),
        "checkpoint format 99 not supported (expected 1)"
    );
    let reseeded = AnnealSettings {
        seed: 4,
        ..settings.clone()
    };
    assert_eq!(
        msg(run(&reseeded, &ms, &starts, Some(done.clone())).unwrap_err()),
        "the checkpoint was written with seed 3, not 4"
    );
    let refined = MultiStart {
        refine_runs: 1,
        ..ms.clone()
    };
    assert!(matches!(
        run(&settings, &refined, &starts, Some(done.clone())).unwrap_err(),
        ProtocolError::OtherMultiStart
    ));
    let moved = vec![vec![0.25, -0.5]];
    assert!(
        msg(run(&settings, &ms, &moved, Some(done.clone())).unwrap_err())
            .starts_with("the checkpoint's initial guesses differ")
    );
    let dir = Scratch::new("shooting-refusals");
    let missing = dir.join("missing.json");
    assert!(
        msg(ProtocolCheckpoint::load(&missing).unwrap_err())
            .starts_with(&format!("cannot read checkpoint {}: ", missing.display()))
    );
    let garbage = dir.join("garbage.json");
    std::fs::write(&garbage, "{\"format\": 1}").unwrap();
    assert!(matches!(
        ProtocolCheckpoint::load(&garbage).unwrap_err(),
        ProtocolError::Parse { .. }
    ));
    let old = dir.join("old.json");
    other_format.save(&old).unwrap();
    assert_eq!(
        msg(ProtocolCheckpoint::load(&old).unwrap_err()),
        format!(
            "checkpoint {}: format 99 not supported (expected 1)",
            old.display()
        )
    );
}
