//! `pedalopt study one|two`: Study One or Study Two of the seed (`crate::studies`), with the
//! shipped model files as defaults.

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
}

pub fn run(args: &StudyArgs) -> Result<i32, String> {
    match args.which.as_str() {
        "one" => {
            let model = match &args.model {
                Some(m) => m.clone(),
                None => crate::paths::shipped("models/standard.toml", "--model")?,
            };
            study_one::run(&study_one::StudyOneOptions {
                model,
                out: args.out.clone(),
                nodes: args.nodes,
                anneal_evaluations: args.anneal_evaluations,
                seed: args.seed,
                force: args.force,
            })
        }
        "two" => {
            let models_dir = match &args.models_dir {
                Some(d) => d.clone(),
                None => crate::paths::shipped("models", "--models-dir")?,
            };
            study_two::run(&study_two::StudyTwoOptions {
                models: ["standard", "rect10", "hams10", "gast10"]
                    .iter()
                    .map(|n| (n.to_string(), models_dir.join(format!("{n}.toml"))))
                    .collect(),
                out: args.out.clone(),
                nodes: args.nodes,
                force: args.force,
            })
        }
        other => Err(format!("unknown study {other:?} (one or two)")),
    }
}
