//! Collocation benchmark (SPEC §10): every built-in criterion on the standard model,
//! Hermite–Simpson, solved twice side by side in one run — with the **old defaults** (tol
//! 1e-6, MUMPS AMF ordering, one cold solve on the final mesh: pedalopt before 2026-12-15)
//! and with the **new defaults** (tol 1e-8, SCOTCH ordering single-threaded, the default
//! mesh sequence with warm starts: `pedalopt solve`'s path) — with CPU time of the solving thread, iterations, MUMPS
//! factorisations per iteration (counted by intercepting `dmumps_c`, see below) and the
//! objectives' relative difference; plus the cost of one constraint and one Jacobian
//! evaluation, and the hand-derived Jacobian against the column-coloured finite-difference
//! one at each initial point.
//!
//! Factorisations: this binary defines `dmumps_c` (exported to the dynamic symbol table by
//! `build.rs`), so Ipopt's calls reach it first; it counts the calls whose `job` includes a
//! numerical factorisation (2, 4, 5, 6) and forwards every call to MUMPS's own `dmumps_c`
//! (`dlsym(RTLD_NEXT)`). Nothing else in pedalopt does this.
//!
//! ```text
//! cargo bench --bench collocation                      # all criteria, N = 100, + TRACKING N = 31
//! PEDALOPT_BENCH_CRITERIA=ACT,STRESS PEDALOPT_BENCH_NODES=50 cargo bench --bench collocation
//! cargo bench --bench collocation -- --nodes 50 --criteria ACT
//! ```
//!
//! Environment / arguments:
//! - `PEDALOPT_BENCH_NODES` / `--nodes N`: mesh intervals (default 100).
//! - `PEDALOPT_BENCH_CRITERIA` / `--criteria A,B`: presets (default TRACKING, STRESS, ACT,
//!   ENERGY, SMOOTH-ENERGY, FDOT; STRESS and ACT with exponent 10). The 31-node TRACKING row
//!   is added whenever TRACKING is selected, and a 50-node ACT row whenever ACT is
//!   (`PEDALOPT_BENCH_TRACKING31=0` drops both).
//! - `PEDALOPT_BENCH_FD_REPS` (default 3): finite-difference Jacobians timed per criterion.
//! - `PEDALOPT_BENCH_EVAL_REPS` (default 50): analytic evaluations timed per measurement.
//! - `PEDALOPT_BENCH_MODEL` (default `models/standard.toml`).
//! - `PEDALOPT_BENCH_OLD=0`: skip the old-defaults solves.
//!
//! Times are wall-clock on whatever machine runs this; the solves are single-threaded (Ipopt
//! and MUMPS serial, evaluations serial).

// The finite-difference Jacobian is test code (tests/support/), shared through its path.
#[allow(dead_code)]
#[path = "../tests/support/fd_jacobian.rs"]
mod fd_jacobian;

use fd_jacobian::{FdJacobian, FdScheme};
use pedalopt::commands::load_system;
use pedalopt::commands::solve::default_ipopt;
use pedalopt::criteria::CriterionConfig;
use pedalopt::nlp::CollocationNlp;
use pedalopt::ocp::PedalingDae;
use pedalopt::reference::ReferenceSet;
use pedalopt::solve::{GuessSource, SolveSettings, build_nlp};
use pedalopt::solver::{IPOPT_VERSION, IpoptSettings, IterationInfo};
use pedalopt::system::System;
use pedalopt::transcription::Scheme;
use std::ffi::{c_char, c_void};
use std::path::Path;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};
use std::time::Instant;

const ALL: [&str; 6] = [
    "TRACKING",
    "STRESS",
    "ACT",
    "ENERGY",
    "SMOOTH-ENERGY",
    "FDOT",
];

struct Config {
    nodes: usize,
    criteria: Vec<String>,
    tracking31: bool,
    fd_reps: usize,
    eval_reps: usize,
    model: String,
    old: bool,
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v:?} is not valid")),
        Err(_) => default,
    }
}

fn config() -> Config {
    let mut c = Config {
        nodes: env_or("PEDALOPT_BENCH_NODES", 100usize),
        criteria: std::env::var("PEDALOPT_BENCH_CRITERIA")
            .map(|v| {
                v.split(',')
                    .map(|s| s.trim().to_uppercase())
                    .filter(|s| !s.is_empty())
                    .collect()
            })
            .unwrap_or_else(|_| ALL.iter().map(|s| s.to_string()).collect()),
        tracking31: env_or("PEDALOPT_BENCH_TRACKING31", 1u32) != 0,
        fd_reps: env_or("PEDALOPT_BENCH_FD_REPS", 3usize).max(1),
        eval_reps: env_or("PEDALOPT_BENCH_EVAL_REPS", 50usize).max(1),
        model: std::env::var("PEDALOPT_BENCH_MODEL").unwrap_or_else(|_| {
            concat!(env!("CARGO_MANIFEST_DIR"), "/models/standard.toml").into()
        }),
        old: env_or("PEDALOPT_BENCH_OLD", 1u32) != 0,
    };
    // `cargo bench` passes `--bench`; accept `--nodes N` and `--criteria A,B` too.
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "--nodes" if i + 1 < args.len() => {
                c.nodes = args[i + 1].parse().expect("--nodes takes a number");
                i += 1;
            }
            "--criteria" if i + 1 < args.len() => {
                c.criteria = args[i + 1]
                    .split(',')
                    .map(|s| s.trim().to_uppercase())
                    .collect();
                i += 1;
            }
            _ => {}
        }
        i += 1;
    }
    c
}

/// The settings of one side of the comparison.
#[derive(Clone, Copy, PartialEq)]
enum Defaults {
    /// AMF ordering, one cold solve, tol 1e-6 (pedalopt's defaults before 2026-12-15).
    Old,
    /// `default_ipopt(DEFAULT_TOL)` (SCOTCH, tol 1e-8) and `default_mesh_sequence`
    /// (`pedalopt solve`'s path).
    New,
}

fn ipopt_settings(d: Defaults) -> IpoptSettings {
    match d {
        Defaults::Old => pedalopt::commands::solve::legacy_ipopt(3000),
        Defaults::New => default_ipopt(pedalopt::commands::solve::DEFAULT_TOL, 3000),
    }
}

static FACTORISATIONS: AtomicUsize = AtomicUsize::new(0);
static MUMPS_CALLS: AtomicUsize = AtomicUsize::new(0);

/// Counts MUMPS factorisations and forwards to MUMPS (see the module docs).
///
/// # Safety
/// Called by Ipopt with a valid `DMUMPS_STRUC_C` (whose fields begin `sym, par, job`, 32-bit
/// integers in Debian's build).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dmumps_c(id: *mut c_void) {
    unsafe extern "C" {
        fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    }
    static REAL: OnceLock<usize> = OnceLock::new();
    let real = *REAL.get_or_init(|| {
        // RTLD_NEXT is ((void *) -1) in glibc.
        let f = unsafe { dlsym(usize::MAX as *mut c_void, c"dmumps_c".as_ptr()) };
        assert!(!f.is_null(), "MUMPS's dmumps_c not found");
        f as usize
    });
    let job = unsafe { *(id as *const i32).add(2) };
    MUMPS_CALLS.fetch_add(1, AtomicOrdering::Relaxed);
    if matches!(job, 2 | 4 | 5 | 6) {
        FACTORISATIONS.fetch_add(1, AtomicOrdering::Relaxed);
    }
    let f: unsafe extern "C" fn(*mut c_void) = unsafe { std::mem::transmute(real) };
    unsafe { f(id) }
}

fn criterion(name: &str) -> CriterionConfig {
    let exponent = matches!(name, "STRESS" | "ACT").then_some(10.0);
    CriterionConfig::preset(name, exponent).unwrap_or_else(|e| panic!("{e}"))
}

fn build(
    sys: &System,
    reference: &ReferenceSet,
    name: &str,
    nodes: usize,
) -> (CollocationNlp<PedalingDae>, f64) {
    let settings = SolveSettings {
        criterion: criterion(name),
        intervals: nodes,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: ipopt_settings(Defaults::New),
        mesh_sequence: Vec::new(),
    };
    let start = Instant::now();
    let (nlp, _) =
        build_nlp(sys, &settings, reference).unwrap_or_else(|e| panic!("{name}, N = {nodes}: {e}"));
    (nlp, start.elapsed().as_secs_f64())
}

/// CPU time of this thread and its time spent waiting for a CPU (run queue), in seconds, from
/// `/proc/thread-self/schedstat` (Linux). The solve runs on this thread and the BLAS is serial,
/// so CPU time is the single-core cost of a solve even when other processes load the machine;
/// the wait time shows how much such contention stretched the wall time.
fn thread_times() -> Option<(f64, f64)> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let mut f = s.split_whitespace().map(|v| v.parse::<f64>().ok());
    Some((f.next()?? * 1e-9, f.next()?? * 1e-9))
}

/// Mean seconds of `reps` calls of `f`.
fn mean_seconds(reps: usize, mut f: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..reps {
        f();
    }
    start.elapsed().as_secs_f64() / reps as f64
}

struct JacobianTiming {
    analytic: f64,
    forward: f64,
    central: f64,
    colours: usize,
}

/// Analytic vs finite-difference Jacobian at the NLP's initial point (each a fresh evaluation:
/// point evaluations included).
fn time_jacobians(nlp: &mut CollocationNlp<PedalingDae>, cfg: &Config) -> JacobianTiming {
    let x = nlp.initial.clone();
    let t = &mut nlp.transcription;
    let mut values = vec![0.0; t.jacobian_nnz()];
    let analytic = mean_seconds(cfg.eval_reps, || {
        assert!(t.jacobian_values(&x, true, &mut values));
    });
    let mut fwd = FdJacobian::for_transcription(t, FdScheme::Forward);
    let forward = mean_seconds(cfg.fd_reps, || {
        assert!(fwd.transcription_values(t, &x, &mut values));
    });
    let mut ctr = FdJacobian::for_transcription(t, FdScheme::Central);
    let central = mean_seconds(cfg.fd_reps, || {
        assert!(ctr.transcription_values(t, &x, &mut values));
    });
    t.invalidate();
    JacobianTiming {
        analytic,
        forward,
        central,
        colours: ctr.n_colours(),
    }
}

/// One solve of one side of the comparison.
struct Side {
    status: String,
    success: bool,
    iterations: usize,
    wall: f64,
    cpu: f64,
    waited: f64,
    eval_share: f64,
    objective: f64,
    factorisations: usize,
    regularised: usize,
    stages: String,
    jacobian_count: usize,
    exact_hessian: bool,
}

struct Row {
    name: String,
    nodes: usize,
    variables: usize,
    setup: f64,
    jac: JacobianTiming,
    old: Option<Side>,
    new: Side,
}

fn solve_side(
    sys: &System,
    reference: &ReferenceSet,
    name: &str,
    nodes: usize,
    defaults: Defaults,
) -> Side {
    let label = format!(
        "{name} N={nodes} {}",
        if defaults == Defaults::Old {
            "old"
        } else {
            "new"
        }
    );
    println!("[{label}] solving (max 3000 iterations) …");
    let mut last = Instant::now();
    let mut progress = |it: &IterationInfo| {
        if last.elapsed().as_secs_f64() >= 5.0 {
            last = Instant::now();
            println!(
                "[{label}]   iteration {:>4}  {:>7.1} s  objective {:.6e}  inf_pr {:.2e}  inf_du {:.2e}",
                it.iteration,
                it.elapsed_seconds,
                it.objective,
                it.primal_infeasibility,
                it.dual_infeasibility
            );
        }
        true
    };
    // The same path as `pedalopt solve`: the criterion's Hessian choice, for p > 3 from the
    // default guess the exponent homotopy, and (new defaults) the mesh sequence; the report
    // sums iterations, times and evaluation times over all stages.
    let settings = SolveSettings {
        criterion: criterion(name),
        intervals: nodes,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: ipopt_settings(defaults),
        mesh_sequence: match defaults {
            Defaults::Old => Vec::new(),
            Defaults::New => pedalopt::solve::default_mesh_sequence(nodes),
        },
    };
    let before = thread_times();
    let f0 = FACTORISATIONS.load(AtomicOrdering::Relaxed);
    let outcome = pedalopt::solve::solve(sys, &settings, reference, Some(&mut progress))
        .unwrap_or_else(|e| panic!("{label}: solver input error: {e}"));
    let factorisations = FACTORISATIONS.load(AtomicOrdering::Relaxed) - f0;
    let (cpu, waited) = match (before, thread_times()) {
        (Some(a), Some(b)) => (b.0 - a.0, b.1 - a.1),
        _ => (f64::NAN, f64::NAN),
    };
    if let Some(c) = &outcome.continuation {
        println!(
            "[{label}] of which the exponent homotopy stage p = {}: {} after {} iterations in {:.2} s",
            c.exponent, c.status, c.iterations, c.seconds
        );
    }
    let stages = outcome
        .stages
        .iter()
        .map(|m| format!("{}:{}", m.intervals, m.iterations))
        .collect::<Vec<_>>()
        .join(" ");
    let report = &outcome.report;
    let e = &report.evaluation_seconds;
    println!(
        "[{label}] {} after {} iterations ({stages}) in {:.2} s (CPU {cpu:.2} s, waited for a CPU {waited:.2} s); {factorisations} factorisations; evaluations {:.2} s = {:.1} % (f {}×, ∇f {}×, g {}× {:.2} s, J {}× {:.2} s, H {}× {:.2} s); objective {:.9e}",
        report.status,
        report.iterations,
        report.wall_seconds,
        e.total(),
        100.0 * report.evaluation_share(),
        e.objective_count,
        e.gradient_count,
        e.constraints_count,
        e.constraints,
        e.jacobian_count,
        e.jacobian,
        e.hessian_count,
        e.hessian,
        outcome.objective
    );
    Side {
        status: report.status.to_string(),
        success: report.is_success(),
        iterations: report.iterations,
        wall: report.wall_seconds,
        cpu,
        waited,
        eval_share: report.evaluation_share(),
        objective: outcome.objective,
        factorisations,
        regularised: report.regularised_iterations,
        stages,
        jacobian_count: e.jacobian_count,
        exact_hessian: e.hessian_count > 0,
    }
}

fn run_one(sys: &System, reference: &ReferenceSet, name: &str, nodes: usize, cfg: &Config) -> Row {
    let label = format!("{name} N={nodes}");
    println!("[{label}] building NLP (reference kinematics + static-optimisation guess) …");
    let (mut nlp, setup) = build(sys, reference, name, nodes);
    let t = &nlp.transcription;
    let variables = t.n_x();
    println!(
        "[{label}] {} variables, {} constraints, {} Jacobian nonzeros; setup {setup:.2} s",
        t.n_x(),
        t.n_g(),
        t.jacobian_nnz()
    );
    println!(
        "[{label}] timing Jacobians at the initial point ({} analytic, {} forward-FD, {} central-FD evaluations) …",
        cfg.eval_reps, cfg.fd_reps, cfg.fd_reps
    );
    let jac = time_jacobians(&mut nlp, cfg);
    println!(
        "[{label}] Jacobian: analytic {:.3} ms; FD forward {:.1} ms ({:.0}x), central {:.1} ms ({:.0}x); {} colours",
        1e3 * jac.analytic,
        1e3 * jac.forward,
        jac.forward / jac.analytic,
        1e3 * jac.central,
        jac.central / jac.analytic,
        jac.colours
    );
    drop(nlp);
    let old = cfg
        .old
        .then(|| solve_side(sys, reference, name, nodes, Defaults::Old));
    let new = solve_side(sys, reference, name, nodes, Defaults::New);
    Row {
        name: name.to_string(),
        nodes,
        variables,
        setup,
        jac,
        old,
        new,
    }
}

/// One constraint and one Jacobian evaluation at N = 100 (ACT10, initial point), mean over
/// repetitions.
fn evaluation_timing(sys: &System, reference: &ReferenceSet, cfg: &Config) {
    let nodes = 100;
    println!("[evaluations N={nodes}] building ACT NLP …");
    let (mut nlp, _) = build(sys, reference, "ACT", nodes);
    let x = nlp.initial.clone();
    let t = &mut nlp.transcription;
    let reps = cfg.eval_reps;
    let (mut g, mut grad, mut jac) = (
        vec![0.0; t.n_g()],
        vec![0.0; t.n_x()],
        vec![0.0; t.jacobian_nnz()],
    );
    let points = mean_seconds(reps, || {
        t.invalidate();
        assert!(t.prepare(&x, true));
    });
    let cons = mean_seconds(reps, || assert!(t.constraints(&x, true, &mut g)));
    let jac_fresh = mean_seconds(reps, || assert!(t.jacobian_values(&x, true, &mut jac)));
    let jac_cached = mean_seconds(reps, || assert!(t.jacobian_values(&x, false, &mut jac)));
    let obj_grad = mean_seconds(reps, || {
        assert!(t.objective(&x, true).is_some());
        assert!(t.gradient(&x, false, &mut grad));
    });
    println!(
        "[evaluations N={nodes}] {} points, {} variables, {} constraints, {} Jacobian nonzeros; mean over {reps}:",
        t.n_points,
        t.n_x(),
        t.n_g(),
        t.jacobian_nnz()
    );
    println!(
        "    point evaluations only (values + local derivatives) {:>8.3} ms",
        1e3 * points
    );
    println!(
        "    constraints g(x), fresh x                            {:>8.3} ms",
        1e3 * cons
    );
    println!(
        "    Jacobian, fresh x (point evaluations + assembly)     {:>8.3} ms",
        1e3 * jac_fresh
    );
    println!(
        "    Jacobian, cached points (assembly only)              {:>8.3} ms",
        1e3 * jac_cached
    );
    println!(
        "    objective + gradient, fresh x                        {:>8.3} ms",
        1e3 * obj_grad
    );
}

fn main() {
    let cfg = config();
    let sys = load_system(Path::new(&cfg.model)).unwrap_or_else(|e| panic!("{}: {e}", cfg.model));
    let reference =
        pedalopt::outputs::load_reference(None, sys.model.crank_length).expect("reference data");
    println!(
        "pedalopt collocation benchmark — model {}, Hermite–Simpson, Ipopt {IPOPT_VERSION}, default_ipopt (exact Hessian if the problem provides one, else L-BFGS; mumps_permuting_scaling 0); old = tol 1e-6, AMF ordering, one cold solve; new = tol 1e-8, SCOTCH (1 thread), mesh sequence",
        cfg.model,
    );
    println!(
        "criteria {:?} at N = {}{}; {} logical CPUs",
        cfg.criteria,
        cfg.nodes,
        if cfg.tracking31 && cfg.criteria.iter().any(|c| c == "TRACKING") {
            " (+ TRACKING at N = 31)"
        } else {
            ""
        },
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(0)
    );
    let total = Instant::now();

    evaluation_timing(&sys, &reference, &cfg);

    let mut runs: Vec<(String, usize)> = Vec::new();
    for c in &cfg.criteria {
        if c == "TRACKING" && cfg.tracking31 && cfg.nodes != 31 {
            runs.push((c.clone(), 31));
        }
        if c == "ACT" && cfg.tracking31 && cfg.nodes != 50 {
            runs.push((c.clone(), 50));
        }
        runs.push((c.clone(), cfg.nodes));
    }
    let mut rows = Vec::new();
    for (k, (name, nodes)) in runs.iter().enumerate() {
        println!(
            "\n=== {}/{}: {name}, N = {nodes} (elapsed {:.0} s) ===",
            k + 1,
            runs.len(),
            total.elapsed().as_secs_f64()
        );
        rows.push(run_one(&sys, &reference, name, *nodes, &cfg));
    }

    println!(
        "\n=== Summary (Hermite–Simpson; CPU = the solving thread's CPU time; fact/it = MUMPS factorisations per iteration; Jacobian times at the initial point, fresh x) ==="
    );
    println!(
        "{:<14} {:>4} {:>6} {:<4} {:<6} {:>5} {:>8} {:>7} {:>7} {:>6} {:>7} {:>13} {:>10} {:<18} {:>7} {:>9} {:>6}",
        "criterion",
        "N",
        "vars",
        "side",
        "hess",
        "iter",
        "wall s",
        "cpu s",
        "wait s",
        "eval %",
        "fact/it",
        "objective",
        "rel. diff",
        "stages N:iter",
        "jac ms",
        "FDctr ms",
        "ctr/a"
    );
    for r in &rows {
        let reference_objective = r.old.as_ref().map(|o| o.objective);
        for (side, x) in [("old", r.old.as_ref()), ("new", Some(&r.new))] {
            let Some(x) = x else { continue };
            println!(
                "{:<14} {:>4} {:>6} {:<4} {:<6} {:>5} {:>8.2} {:>7.2} {:>7.2} {:>6.1} {:>7.2} {:>13.6e} {:>10} {:<18} {:>7.2} {:>9.1} {:>6.0}{}",
                r.name,
                r.nodes,
                r.variables,
                side,
                if x.exact_hessian { "exact" } else { "L-BFGS" },
                x.iterations,
                x.wall,
                x.cpu,
                x.waited,
                100.0 * x.eval_share,
                x.factorisations as f64 / x.iterations.max(1) as f64,
                x.objective,
                match (side, reference_objective) {
                    ("new", Some(o)) => format!("{:+.1e}", (x.objective - o) / o.abs()),
                    _ => "-".into(),
                },
                x.stages,
                1e3 * r.jac.analytic,
                1e3 * r.jac.central,
                r.jac.central / r.jac.analytic,
                if x.success {
                    String::new()
                } else {
                    format!("  {}", x.status)
                }
            );
        }
    }
    println!("\n=== Ratios old / new (same run, side by side) ===");
    for r in &rows {
        if let Some(o) = &r.old {
            println!(
                "  {:<14} N={:<3}: CPU {:>7.2} / {:>6.2} s = {:>5.1}x; iterations {:>4} / {:>4}; factorisations per iteration {:.2} / {:.2}; iterations with inertia correction {} / {}",
                r.name,
                r.nodes,
                o.cpu,
                r.new.cpu,
                o.cpu / r.new.cpu,
                o.iterations,
                r.new.iterations,
                o.factorisations as f64 / o.iterations.max(1) as f64,
                r.new.factorisations as f64 / r.new.iterations.max(1) as f64,
                o.regularised,
                r.new.regularised
            );
        }
    }

    println!(
        "\n=== Goals (issue: every criterion at N = 100 under 10 s CPU on one core; TRACKING N = 31 under 2 s; ACT10 N = 50 under 5 s) ==="
    );
    let yes = |b: bool| if b { "met" } else { "NOT met" };
    for r in &rows {
        let limit = match (r.name.as_str(), r.nodes) {
            (_, 100) => Some(10.0),
            ("TRACKING", 31) => Some(2.0),
            ("ACT", 50) => Some(5.0),
            _ => None,
        };
        if let Some(limit) = limit {
            println!(
                "  {:<14} N={:<3}: converged {:<3}  CPU {:>6.2} s (wall {:>6.2} s) < {limit} s: {:<7}  evaluations {:>5.1} % < 10 %: {}",
                r.name,
                r.nodes,
                if r.new.success { "yes" } else { "no" },
                r.new.cpu,
                r.new.wall,
                yes(r.new.success && r.new.cpu < limit),
                100.0 * r.new.eval_share,
                yes(r.new.eval_share < 0.10)
            );
        }
    }
    println!(
        "  (setup — reference kinematics and static-optimisation guess — is outside the solve time: {})",
        rows.iter()
            .map(|r| format!("{} N={} {:.1} s", r.name, r.nodes, r.setup))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "\nProjection, not measured: the new solves with central-FD Jacobians would add (FDctr − jac) × Jacobian evaluations:"
    );
    for r in &rows {
        let extra = (r.jac.central - r.jac.analytic) * r.new.jacobian_count as f64;
        println!(
            "  {:<14} N={:<3}: {} Jacobians × {:.3} s ≈ +{:.0} s",
            r.name,
            r.nodes,
            r.new.jacobian_count,
            r.jac.central - r.jac.analytic,
            extra
        );
    }
    println!(
        "\nbenchmark finished in {:.0} s",
        total.elapsed().as_secs_f64()
    );
}
