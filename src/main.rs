//! The `pedalopt` command line. Exit codes: 0 success, 1 the run finished without meeting its
//! goal (unconverged solve, failed check), 2 invalid input.

use clap::{Parser, Subcommand};
use pedalopt::commands;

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
    CheckModel(commands::check_model::CheckModelArgs),
    /// Validation report of models against physiology (strength vs Anderson et al. 2007, passive
    /// moments vs Riener & Edrich, fibre operating lengths), Markdown on standard output
    /// (docs/VALIDATION.md).
    Validate(commands::validate::ValidateArgs),
    /// Fit the MTU-length polynomials from the via-point geometry and write them into the model.
    FitPaths(commands::fit_paths::FitPathsArgs),
    /// Forward-simulate the model under an excitation file.
    Simulate(commands::simulate::SimulateArgs),
    /// Isometric joint torque–angle relations at full activation.
    TorqueAngle(commands::torque_angle::TorqueAngleArgs),
    /// Solve one periodic revolution by direct collocation.
    Solve(commands::solve::SolveArgs),
    /// Check the whole problem's Jacobian and gradient against finite differences.
    CheckDerivatives(commands::check_derivatives::CheckDerivativesArgs),
    /// Study One or Study Two of the seed, end to end, with a Markdown + SVG report.
    Study(commands::study::StudyArgs),
    /// One collocation solve of a study in its own process (run by `study --jobs`).
    #[command(hide = true)]
    StudyWorker(commands::study::StudyWorkerArgs),
    /// Build the tracking reference (raw + derived channels incl. joint moments by inverse dynamics).
    Reference(commands::reference::ReferenceArgs),
    /// Re-simulate a solution's excitations with the forward simulator and report the drift.
    Verify(commands::verify::VerifyArgs),
    /// Forward shooting + simulated annealing of block excitations (cross-check of collocation).
    Anneal(commands::anneal::AnnealArgs),
    /// Evaluate two result directories with the same simulator and metrics, side by side.
    Compare(commands::compare::CompareArgs),
    /// Several results (solve, anneal, simulate) in one set of figures against the reference.
    Plot(commands::plot::PlotArgs),
    /// Build a 10-muscle variant: split a biarticular muscle (RECT, HAMS or GAST) into two
    /// uniarticular ones and fit their and the neighbouring uniarticular muscles' F_max, L_opt
    /// and L_slack to the model's isometric torque-angle relations at equal muscle volume.
    SplitModel(commands::split_model::SplitModelArgs),
    /// Post-optimal sensitivities of a converged solve: the derivative of the optimum's
    /// objective, metabolic power and force effectiveness with respect to model parameters
    /// (F_max, time constants, frame, task), ranked as elasticities, from one KKT
    /// factorisation; --validate compares with re-solves.
    Sensitivity(commands::sensitivity::SensitivityArgs),
    /// Parameter sweeps: a plan of criteria × model-field axes × starts, solved by worker
    /// processes here (--jobs) or as a Slurm job array (--slurm), resumable; `sweep collect
    /// DIR` tabulates and plots the results.
    Sweep(commands::sweep::SweepArgs),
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
        Command::CheckModel(args) => commands::check_model::run(&args),
        Command::Validate(args) => commands::validate::run(&args),
        Command::FitPaths(args) => commands::fit_paths::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::TorqueAngle(args) => commands::torque_angle::run(&args),
        Command::Solve(args) => commands::solve::run(&args),
        Command::CheckDerivatives(args) => commands::check_derivatives::run(&args),
        Command::Study(args) => commands::study::run(&args),
        Command::StudyWorker(args) => commands::study::run_worker(&args),
        Command::Reference(args) => commands::reference::run(&args),
        Command::Verify(args) => commands::verify::run(&args),
        Command::SplitModel(args) => commands::split_model::run(&args),
        Command::Anneal(args) => commands::anneal::run(&args),
        Command::Compare(args) => commands::compare::run(&args),
        Command::Plot(args) => commands::plot::run(&args),
        Command::Sensitivity(args) => commands::sensitivity::run(&args),
        Command::Sweep(args) => commands::sweep::run(&args),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
