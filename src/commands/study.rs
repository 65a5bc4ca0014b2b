//! `pedalopt study one|two`: Study One or Study Two of the seed (`crate::studies`), with the
//! shipped model files as defaults.

use crate::studies::report::Workers;
use crate::studies::{study_one, study_two};
use std::path::PathBuf;

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct StudyArgs {
    /// `one` or `two`.
    pub which: String,
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 50)]
    pub nodes: usize,
    /// Study one: the model (default: the shipped models/standard.toml).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Study one: annealing evaluations per run of the multi-start protocol (0 skips it).
    #[arg(long, default_value_t = 150)]
    pub anneal_evaluations: u64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Study two: folder with standard.toml, rect10.toml, hams10.toml, gast10.toml
    /// (default: the shipped models/).
    #[arg(long)]
    pub models_dir: Option<PathBuf>,
    /// Replace an existing study directory --out.
    #[arg(long)]
    pub force: bool,
    /// Collocation solves at once, each in its own worker process (default: the number of
    /// cores; 1 solves them one after the other in this process). The results are the same
    /// either way.
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// `pedalopt study-worker` (hidden): one collocation solve of a study, run by the study in a
/// process of its own (`studies::report::run_jobs`).
#[derive(clap::Args, Debug)]
pub struct StudyWorkerArgs {
    #[arg(long)]
    pub model: PathBuf,
    /// Preset criterion name.
    #[arg(long)]
    pub criterion: String,
    #[arg(long)]
    pub exponent: Option<f64>,
    #[arg(long)]
    pub nodes: usize,
    /// Result directory (inside the study's temporary directory).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run_worker(args: &StudyWorkerArgs) -> Result<i32, String> {
    crate::studies::report::solve_job(&crate::studies::report::SolveJob {
        label: args.criterion.clone(),
        model: args.model.clone(),
        criterion: args.criterion.clone(),
        exponent: args.exponent,
        intervals: args.nodes,
        dir: args.out.clone(),
    })?;
    Ok(0)
}

/// The worker set-up of `--jobs`: worker processes of this executable, or serial.
fn workers(jobs: Option<usize>) -> Result<Workers, String> {
    let jobs = match jobs {
        Some(0) => return Err("--jobs must be at least 1".into()),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    if jobs == 1 {
        return Ok(Workers::serial());
    }
    let program = std::env::current_exe()
        .map_err(|e| format!("--jobs {jobs}: cannot locate the pedalopt executable: {e}"))?;
    Ok(Workers {
        program: Some(program),
        jobs,
    })
}

pub fn run(args: &StudyArgs) -> Result<i32, String> {
    let workers = workers(args.jobs)?;
    match args.which.as_str() {
        "one" => {
            let model = match &args.model {
                Some(m) => m.clone(),
                None => crate::paths::shipped("models/standard.toml", "--model")?,
            };
            Ok(study_one::run(&study_one::StudyOneOptions {
                model,
                out: args.out.clone(),
                nodes: args.nodes,
                anneal_evaluations: args.anneal_evaluations,
                seed: args.seed,
                force: args.force,
                workers,
            })?)
        }
        "two" => {
            let models_dir = match &args.models_dir {
                Some(d) => d.clone(),
                None => crate::paths::shipped("models", "--models-dir")?,
            };
            Ok(study_two::run(&study_two::StudyTwoOptions {
                models: ["standard", "rect10", "hams10", "gast10"]
                    .iter()
                    .map(|n| (n.to_string(), models_dir.join(format!("{n}.toml"))))
                    .collect(),
                out: args.out.clone(),
                nodes: args.nodes,
                force: args.force,
                workers,
            })?)
        }
        other => Err(format!("unknown study {other:?} (one or two)")),
    }
}
