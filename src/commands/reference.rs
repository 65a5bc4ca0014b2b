//! `pedalopt reference <model> --out <dir>`: build the tracking reference — the raw Park &
//! Caldwell channels (unaltered), the derived channels (foot angle, tangential and radial force,
//! crank torque) and the net joint moments by inverse dynamics through the model — as a CSV
//! with a provenance note per channel, and a figure.

use crate::io::csv::{Table, write_csv};
use crate::io::plot::{Band, Figure, Panel, write_svg};
use std::fmt::Write;
use std::path::PathBuf;

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct ReferenceArgs {
    pub model: PathBuf,
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing result directory --out.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: &ReferenceArgs) -> Result<i32, String> {
    let (model, out, force) = (args.model.as_path(), args.out.as_path(), args.force);
    let sys = super::load_system(model)?;
    let result_dir = crate::io::result_dir::ResultDir::prepare(out, force, "--out")?;
    let target = out;
    let out = result_dir.path();
    let reference = crate::reference_moments::reference_with_moments(&sys)?;
    let mut table = Table::new();
    table
        .push_comment(format!(
            "tracking reference for model {} ({}); raw data {}",
            sys.model.name,
            super::tool_version(),
            crate::outputs::REFERENCE_PATH
        ))
        .map_err(|e| e.to_string())?;
    let deg: Vec<f64> = (0..=360).map(|d| d as f64).collect();
    table
        .push_column("crank_deg", deg.clone())
        .map_err(|e| e.to_string())?;
    let mut md = String::new();
    let _ = writeln!(md, "# Tracking reference for model `{}`\n", sys.model.name);
    let _ = writeln!(
        md,
        "Built by `pedalopt reference {} --out {}` ({}).",
        model.display(),
        target.display(),
        super::tool_version()
    );
    let _ = writeln!(
        md,
        "Model: `{}`, content hash `{}`.",
        crate::io::result_dir::absolute(model).display(),
        crate::io::result_dir::hash_file(model)?
    );
    let _ = writeln!(
        md,
        "Raw data: `{}` (Park & Caldwell; provenance in `data/reference/README.md`), used unaltered.\n",
        crate::outputs::REFERENCE_PATH
    );
    let _ = writeln!(md, "| channel | unit | raw or derived |\n|---|---|---|");
    let mut fig = Figure::new(format!(
        "tracking reference (mean ± SD) for model {}",
        sys.model.name
    ))
    .with_columns(3);
    for c in reference.curves() {
        let mean: Vec<f64> = deg.iter().map(|d| c.mean(d.to_radians()).value).collect();
        let sd: Vec<f64> = deg.iter().map(|d| c.sd(d.to_radians()).value).collect();
        table
            .push_column(format!("{}_mean", c.name()), mean.clone())
            .map_err(|e| e.to_string())?;
        table
            .push_column(format!("{}_sd", c.name()), sd.clone())
            .map_err(|e| e.to_string())?;
        let _ = writeln!(
            md,
            "| `{}` | {} | {} |",
            c.name(),
            c.unit(),
            c.derived().unwrap_or("raw")
        );
        fig = fig.with_panel(
            Panel::new(c.name().to_string(), c.unit().to_string()).with_band(Band::mean_sd(
                "mean ± SD",
                deg.clone(),
                &mean,
                &sd,
                1.0,
            )),
        );
    }
    write_csv(out.join("reference_channels.csv"), &table).map_err(|e| e.to_string())?;
    std::fs::write(out.join("reference_channels.md"), md)
        .map_err(|e| format!("cannot write: {e}"))?;
    write_svg(out.join("reference_channels.svg"), &fig).map_err(|e| e.to_string())?;
    let out = result_dir.commit()?;
    println!(
        "reference channels written to {} (CSV, Markdown provenance, SVG)",
        out.display()
    );
    Ok(0)
}
