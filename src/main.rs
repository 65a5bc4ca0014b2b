//! The `pedalopt` command line. Exit codes: 0 success, 1 the run finished without meeting its
//! goal (unconverged solve, failed check), 2 invalid input.

use clap::{Parser, Subcommand};
use pedalopt::commands;
use pedalopt::transcription::Scheme;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "pedalopt",
    version,
    about = "Trajectory optimisation of a two-legged, 18-muscle pedaling model (direct collocation + Ipopt; shooting + simulated annealing as a cross-check)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a model file and print a summary (segments, muscles, joint ranges).
    CheckModel { model: PathBuf },
    /// Fit the MTU-length polynomials from the via-point geometry and write them into the model.
    FitPaths {
        model: PathBuf,
        /// Via-point geometry (default: the shipped data/geometry/gait10dof18musc_paths.toml).
        #[arg(long)]
        geometry: Option<PathBuf>,
        /// Report the fit without writing the model file.
        #[arg(long)]
        dry_run: bool,
    },
    /// Forward-simulate the model under an excitation file.
    Simulate {
        model: PathBuf,
        #[arg(long)]
        excitations: PathBuf,
        #[arg(long, default_value_t = 4)]
        revolutions: usize,
        #[arg(long)]
        out: PathBuf,
        /// Relative tolerance of the integrator (absolute = rtol / 100).
        #[arg(long, default_value_t = 1e-6)]
        rtol: f64,
        /// Replace an existing result directory --out.
        #[arg(long)]
        force: bool,
        /// Allow more than 200 revolutions.
        #[arg(long)]
        allow_large: bool,
    },
    /// Isometric joint torque–angle relations at full activation.
    TorqueAngle {
        model: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Grid step [deg].
        #[arg(long, default_value_t = 5.0)]
        step: f64,
        /// Replace an existing result directory --out.
        #[arg(long)]
        force: bool,
    },
    /// Solve one periodic revolution by direct collocation.
    Solve {
        model: PathBuf,
        /// TRACKING, STRESS, ACT, ENERGY, SMOOTH-ENERGY, FDOT, or a criterion TOML file.
        #[arg(long, long_help = criterion_long_help())]
        criterion: String,
        /// Exponent of STRESS / ACT (default 10).
        #[arg(long)]
        exponent: Option<f64>,
        /// Mesh intervals.
        #[arg(long, default_value_t = 100)]
        nodes: usize,
        #[arg(long, default_value = "hermite-simpson")]
        scheme: Scheme,
        /// Warm start: a result directory (or its solution.json).
        #[arg(long)]
        guess: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        /// Ipopt's convergence tolerance (see `DEFAULT_TOL` in the docs: 1e-6 leaves the
        /// optimum biased by the barrier).
        #[arg(long, default_value_t = pedalopt::commands::solve::DEFAULT_TOL)]
        tol: f64,
        #[arg(long, default_value_t = 3000)]
        max_iter: u32,
        /// Reference data CSV (default: the compiled-in Park & Caldwell data).
        #[arg(long)]
        reference: Option<PathBuf>,
        /// MUMPS ordering: scotch (default: nested dissection, single-threaded, about 2x
        /// faster here), amf or amd (the older choices). All three are bit-reproducible.
        #[arg(long, default_value = "scotch")]
        ordering: pedalopt::commands::solve::Ordering,
        /// Coarser meshes solved first, each warm-starting the next, e.g. 25,50 before
        /// --nodes 100 (default: 13,50 for 100, 13,25 for 50, 16 for 31; none with --guess).
        #[arg(long, value_delimiter = ',')]
        mesh_sequence: Option<Vec<usize>>,
        /// One cold solve on the final mesh (no mesh sequence).
        #[arg(long)]
        no_sequence: bool,
        #[arg(long)]
        quiet: bool,
        /// Replace an existing result directory --out.
        #[arg(long)]
        force: bool,
        /// Allow more than 2000 mesh intervals.
        #[arg(long)]
        allow_large: bool,
    },
    /// Check the whole problem's Jacobian and gradient against finite differences.
    CheckDerivatives {
        model: PathBuf,
        /// A preset, a criterion file, or `all`.
        #[arg(long)]
        criterion: String,
        #[arg(long)]
        exponent: Option<f64>,
        #[arg(long, default_value_t = 4)]
        nodes: usize,
        #[arg(long, default_value = "hermite-simpson")]
        scheme: Scheme,
    },
    /// Study One or Study Two of the seed, end to end, with a Markdown + SVG report.
    Study {
        /// `one` or `two`.
        which: String,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 50)]
        nodes: usize,
        /// Study one: the model (default: the shipped models/standard.toml).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Study one: annealing evaluations per run of the multi-start protocol (0 skips it).
        #[arg(long, default_value_t = 150)]
        anneal_evaluations: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Study two: folder with standard.toml, rect10.toml, hams10.toml, gast10.toml
        /// (default: the shipped models/).
        #[arg(long)]
        models_dir: Option<PathBuf>,
        /// Replace an existing study directory --out.
        #[arg(long)]
        force: bool,
    },
    /// Build the tracking reference (raw + derived channels incl. joint moments by inverse dynamics).
    Reference {
        model: PathBuf,
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing result directory --out.
        #[arg(long)]
        force: bool,
    },
    /// Re-simulate a solution's excitations with the forward simulator and report the drift.
    Verify {
        /// A result directory (or its solution.json).
        solution: PathBuf,
        /// Model file (default: the one recorded in the solution).
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Forward shooting + simulated annealing of block excitations (cross-check of collocation).
    Anneal {
        model: PathBuf,
        /// TRACKING, STRESS, ACT, ENERGY, SMOOTH-ENERGY, FDOT, or a criterion TOML file.
        #[arg(long)]
        criterion: String,
        /// Exponent of STRESS / ACT (default 10).
        #[arg(long)]
        exponent: Option<f64>,
        /// Seed of the random numbers (same seed + same evaluation budget = same files).
        #[arg(long)]
        seed: u64,
        /// Per run: evaluations (e.g. 500) or wall-clock time (90s, 5m, 1h; not reproducible).
        #[arg(long)]
        budget: Option<String>,
        /// Shooting configuration TOML (`[shooting]`: weights, annealing, multi-start).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Base pattern of the initial guesses (block excitation TOML; default: built-in).
        #[arg(long)]
        start: Option<PathBuf>,
        /// Continue from a protocol checkpoint (anneal.checkpoint.json); when it is the one in
        /// --out, that result is continued and replaced.
        #[arg(long)]
        resume: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        /// Reference data CSV (default: the compiled-in Park & Caldwell data).
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        #[arg(long)]
        quiet: bool,
        /// Replace an existing result directory --out.
        #[arg(long)]
        force: bool,
    },
    /// Evaluate two result directories with the same simulator and metrics, side by side.
    Compare {
        a: PathBuf,
        b: PathBuf,
        /// Criterion to score both with (default: the annealing run's, else from the summaries).
        #[arg(long)]
        criterion: Option<String>,
        #[arg(long)]
        exponent: Option<f64>,
        /// Model file (default: the one recorded in dir A).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Markdown output (default: <dir A>/compare.md).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Warm-start collocation from the annealing solution and compare.
        #[arg(long)]
        refine: bool,
        /// Mesh intervals of the --refine solve.
        #[arg(long, default_value_t = 50)]
        nodes: usize,
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Replace an existing --out file and --refine directory (<annealing dir>/refined).
        #[arg(long)]
        force: bool,
    },
    /// Build a 10-muscle variant: split a biarticular muscle (RECT, HAMS or GAST) into two
    /// uniarticular ones and fit their and the neighbouring uniarticular muscles' F_max, L_opt
    /// and L_slack to the model's isometric torque-angle relations at equal muscle volume.
    SplitModel {
        model: PathBuf,
        /// The biarticular muscle to split: RECT, HAMS or GAST (any two-joint muscle of the model).
        #[arg(long)]
        muscle: String,
        /// Output model file (the fit report goes next to it as <stem>.fit.md).
        #[arg(long)]
        out: PathBuf,
        /// Name of the new model (default: rect10, hams10, gast10).
        #[arg(long)]
        name: Option<String>,
        /// Grid step over the path-fit ranges [deg].
        #[arg(long, default_value_t = 5.0)]
        step: f64,
        /// Report file (default: <out stem>.fit.md).
        #[arg(long)]
        report: Option<PathBuf>,
        /// Ipopt print level (0 silent).
        #[arg(long, default_value_t = 0)]
        print_level: i32,
        /// Postures compared: `grid` (all postures of the grid, SPEC §4) or `curves` (the
        /// one-joint curves through hip 60, knee 75, ankle 0 deg, for comparison only).
        #[arg(long, default_value = "grid")]
        postures: pedalopt::split::PostureSet,
        /// Starts of the fit (the first from the heuristic start values, the others perturbed).
        #[arg(long, default_value_t = 8)]
        starts: usize,
        /// Fibre-length limits of the new muscles, `LO,HI` in L_opt (default 0.4,1.5).
        #[arg(long, value_parser = parse_range)]
        fibre_range: Option<[f64; 2]>,
        /// Skip the second fit to the one-joint curves (the like-for-like comparison with the
        /// seed in the report).
        #[arg(long)]
        no_curves_comparison: bool,
        /// Replace an existing --out model file and report.
        #[arg(long)]
        force: bool,
    },
}

/// `LO,HI` → [LO, HI].
fn parse_range(s: &str) -> Result<[f64; 2], String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected LO,HI (got {s:?})"))?;
    let lo: f64 = a.trim().parse().map_err(|e| format!("{a:?}: {e}"))?;
    let hi: f64 = b.trim().parse().map_err(|e| format!("{b:?}: {e}"))?;
    Ok([lo, hi])
}

/// Restore the default SIGPIPE action, as command-line tools do: `pedalopt … | head` then ends
/// quietly when `head` closes the pipe instead of panicking in `println!` (Rust ignores
/// SIGPIPE by default).
#[cfg(unix)]
fn default_sigpipe() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: installs the default disposition for SIGPIPE before any thread is started.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

fn main() {
    #[cfg(unix)]
    default_sigpipe();
    // Before any thread exists: single-threaded SCOTCH and allocator settings (see the
    // module docs of `pedalopt::solver::process`).
    pedalopt::solver::process::prepare();
    // A panic is a bug: report it as one line (exit code 101), without a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!("error: internal error (a bug in pedalopt, please report it): {msg}{at}");
    }));
    let cli = Cli::parse();
    let result = match cli.command {
        Command::CheckModel { model } => commands::check_model::run(&model),
        Command::FitPaths {
            model,
            geometry,
            dry_run,
        } => match geometry.map(Ok).unwrap_or_else(|| {
            pedalopt::paths::shipped("data/geometry/gait10dof18musc_paths.toml", "--geometry")
        }) {
            Err(e) => Err(e),
            Ok(geometry) => pedalopt::pathfit::run_fit_paths(&model, &geometry, !dry_run)
                .map(|r| {
                    print!("{r}");
                    if dry_run {
                        println!("(dry run: {} not changed)", model.display());
                    } else {
                        println!("paths written into {}", model.display());
                    }
                    0
                })
                .map_err(|e| e.to_string()),
        },
        Command::Simulate {
            model,
            excitations,
            revolutions,
            out,
            rtol,
            force,
            allow_large,
        } => commands::simulate::run(&commands::simulate::SimulateArgs {
            model,
            excitations,
            revolutions,
            out,
            rtol,
            force,
            allow_large,
        }),
        Command::TorqueAngle {
            model,
            out,
            step,
            force,
        } => commands::torque_angle::run(&model, &out, step, force),
        Command::Solve {
            model,
            criterion,
            exponent,
            nodes,
            scheme,
            guess,
            out,
            tol,
            max_iter,
            reference,
            ordering,
            mesh_sequence,
            no_sequence,
            quiet,
            force,
            allow_large,
        } => commands::solve::run(&commands::solve::SolveArgs {
            model,
            criterion,
            exponent,
            nodes,
            scheme,
            guess,
            out,
            tol,
            max_iter,
            quiet,
            reference,
            ordering,
            mesh_sequence,
            no_sequence,
            force,
            allow_large,
        }),
        Command::CheckDerivatives {
            model,
            criterion,
            exponent,
            nodes,
            scheme,
        } => commands::check_derivatives::run(&model, &criterion, exponent, nodes, scheme),
        Command::Reference { model, out, force } => commands::reference::run(&model, &out, force),
        Command::Study {
            which,
            out,
            nodes,
            model,
            anneal_evaluations,
            seed,
            models_dir,
            force,
        } => match which.as_str() {
            "one" => match model
                .map(Ok)
                .unwrap_or_else(|| pedalopt::paths::shipped("models/standard.toml", "--model"))
            {
                Err(e) => Err(e),
                Ok(model) => pedalopt::studies::study_one::run(
                    &pedalopt::studies::study_one::StudyOneOptions {
                        model,
                        out,
                        nodes,
                        anneal_evaluations,
                        seed,
                        force,
                    },
                ),
            },
            "two" => match models_dir
                .map(Ok)
                .unwrap_or_else(|| pedalopt::paths::shipped("models", "--models-dir"))
            {
                Err(e) => Err(e),
                Ok(models_dir) => pedalopt::studies::study_two::run(
                    &pedalopt::studies::study_two::StudyTwoOptions {
                        models: ["standard", "rect10", "hams10", "gast10"]
                            .iter()
                            .map(|n| (n.to_string(), models_dir.join(format!("{n}.toml"))))
                            .collect(),
                        out,
                        nodes,
                        force,
                    },
                ),
            },
            other => Err(format!("unknown study {other:?} (one or two)")),
        },
        Command::Verify { solution, model } => commands::verify::run(&solution, model.as_deref()),
        Command::SplitModel {
            model,
            muscle,
            out,
            name,
            step,
            report,
            print_level,
            postures,
            starts,
            fibre_range,
            no_curves_comparison,
            force,
        } => commands::split_model::run(&commands::split_model::SplitModelArgs {
            model,
            muscle,
            out,
            name,
            step,
            report,
            print_level,
            postures,
            starts,
            fibre_range,
            curves_comparison: !no_curves_comparison,
            force,
        }),
        Command::Anneal {
            model,
            criterion,
            exponent,
            seed,
            budget,
            config,
            start,
            resume,
            out,
            reference,
            threads,
            quiet,
            force,
        } => commands::anneal::run(&commands::anneal::AnnealArgs {
            model,
            criterion,
            exponent,
            seed,
            budget,
            config,
            start,
            resume,
            out,
            reference,
            threads,
            quiet,
            force,
        }),
        Command::Compare {
            a,
            b,
            criterion,
            exponent,
            model,
            out,
            refine,
            nodes,
            reference,
            force,
        } => commands::compare::run(&commands::compare::CompareArgs {
            a,
            b,
            criterion,
            exponent,
            model,
            out,
            refine,
            nodes,
            reference,
            force,
        }),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}

/// `solve --help` for `--criterion`: the presets and the registered term kinds.
fn criterion_long_help() -> String {
    format!(
        "TRACKING, STRESS, ACT, ENERGY, SMOOTH-ENERGY, FDOT, or a criterion TOML file (docs/CRITERIA.md).\n\n{}",
        pedalopt::criteria::registry::help()
    )
}
