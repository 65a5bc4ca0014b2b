//! `pedalopt fit-paths <model>`: fit the MTU-length polynomials from the via-point geometry
//! (`crate::pathfit`) and write them into the model file.

use std::path::PathBuf;

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct FitPathsArgs {
    pub model: PathBuf,
    /// Via-point geometry (default: the shipped data/geometry/gait10dof18musc_paths.toml).
    #[arg(long)]
    pub geometry: Option<PathBuf>,
    /// Report the fit without writing the model file.
    #[arg(long)]
    pub dry_run: bool,
}

pub fn run(args: &FitPathsArgs) -> Result<i32, String> {
    let geometry = match &args.geometry {
        Some(g) => g.clone(),
        None => crate::paths::shipped("data/geometry/gait10dof18musc_paths.toml", "--geometry")?,
    };
    let model = &args.model;
    crate::pathfit::run_fit_paths(model, &geometry, !args.dry_run)
        .map(|r| {
            print!("{r}");
            if args.dry_run {
                println!("(dry run: {} not changed)", model.display());
            } else {
                println!("paths written into {}", model.display());
            }
            0
        })
        .map_err(|e| e.to_string())
}
