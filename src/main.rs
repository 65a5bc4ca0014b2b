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
    /// Validation report of models against physiology (passive moments vs Riener & Edrich,
    /// fibre operating lengths), Markdown on standard output (docs/VALIDATION.md).
    Validate {
        #[arg(required = true)]
        models: Vec<PathBuf>,
    },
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
    Simulate(commands::simulate::SimulateArgs),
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
    Solve(commands::solve::SolveArgs),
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
    Anneal(commands::anneal::AnnealArgs),
    /// Evaluate two result directories with the same simulator and metrics, side by side.
    Compare(commands::compare::CompareArgs),
    /// Build a 10-muscle variant: split a biarticular muscle (RECT, HAMS or GAST) into two
    /// uniarticular ones and fit their and the neighbouring uniarticular muscles' F_max, L_opt
    /// and L_slack to the model's isometric torque-angle relations at equal muscle volume.
    SplitModel(commands::split_model::SplitModelArgs),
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
        Command::Validate { models } => commands::validate::run(&models),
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
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::TorqueAngle {
            model,
            out,
            step,
            force,
        } => commands::torque_angle::run(&model, &out, step, force),
        Command::Solve(args) => commands::solve::run(&args),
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
        Command::SplitModel(args) => commands::split_model::run(&args),
        Command::Anneal(args) => commands::anneal::run(&args),
        Command::Compare(args) => commands::compare::run(&args),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
