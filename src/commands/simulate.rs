//! `pedalopt simulate <model> --excitations <file> --revolutions 4 --out <dir>`.

use crate::analysis::RevolutionSummary;
use crate::reference::{Channel, ReferenceSet};
use crate::simulate::excitation::{BlockFile, blocks_from_file};
use crate::simulate::{
    Excitation, ForwardModel, InitialState, IntegratorSettings, Sample, SimulationOptions, simulate,
};
use crate::system::System;
use serde::Serialize;
use std::path::Path;

/// Read an excitation file: TOML block patterns or a CSV of sampled excitations
/// (`time_s` plus one column per global muscle label, e.g. `GMAX_r`).
pub fn load_excitation(path: &Path, sys: &System) -> Result<Excitation, String> {
    let names: Vec<String> = sys.model.muscles.iter().map(|m| m.name.clone()).collect();
    let period = sys.model.task.period();
    let umin = sys
        .model
        .muscles
        .iter()
        .map(|m| m.min_excitation)
        .fold(0.0, f64::max);
    let is_csv = path.extension().is_some_and(|e| e == "csv");
    if is_csv {
        let table = crate::io::csv::read_csv(path).map_err(|e| e.to_string())?;
        let times = table.column("time_s").map_err(|e| e.to_string())?.to_vec();
        if times.len() < 2 || times[0] != 0.0 || times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(format!(
                "{}: `time_s` must start at 0 and increase",
                path.display()
            ));
        }
        let mut cols = Vec::new();
        for id in 0..2 * sys.n_muscles() {
            let label = sys.muscle_label(id);
            let c = table
                .column(&label)
                .map_err(|e| format!("{e} (every muscle needs a column, e.g. {label})"))?;
            if let Some(bad) = c
                .iter()
                .position(|v| !(v.is_finite() && (0.0..=1.0).contains(v)))
            {
                return Err(format!(
                    "{}: column `{label}` row {bad} is not an excitation in [0, 1]",
                    path.display()
                ));
            }
            cols.push(c.to_vec());
        }
        let values = (0..times.len())
            .map(|k| cols.iter().map(|c| c[k].max(umin)).collect())
            .collect();
        let last = *times.last().unwrap();
        crate::simulate::excitation::check_period(last, period)
            .map_err(|e| format!("{}: last `time_s` (the period): {e}", path.display()))?;
        Ok(Excitation::Sampled {
            period: last,
            times,
            values,
        })
    } else {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read excitation file {}: {e}", path.display()))?;
        let file: BlockFile = toml::from_str(&text)
            .map_err(|e| format!("excitation file {}: {e}", path.display()))?;
        blocks_from_file(&file, &names, period, umin)
            .map_err(|e| format!("excitation file {}: {e}", path.display()))
    }
}

/// Foot angles of the reference profile at crank angle 0 (right pedal at TDC, left at BDC).
pub fn reference_start_feet(reference: &ReferenceSet) -> [f64; 2] {
    let foot = reference.channel(Channel::FootAngle);
    [
        -foot.mean(0.0).value.to_radians(),
        -foot.mean(std::f64::consts::PI).value.to_radians(),
    ]
}

/// Global integration error estimate: the same run with 10× tighter tolerances.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorEstimate {
    pub rtol: f64,
    pub atol: f64,
    /// Differences at the end of the run between the two runs.
    pub crank_angle_deg: f64,
    pub foot_angle_deg: f64,
    pub activation: f64,
    pub fibre_length: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct SimulationSummary {
    pub format_version: u32,
    pub tool: String,
    pub kind: &'static str,
    pub model: String,
    pub excitations: String,
    pub revolutions: usize,
    /// Over the last revolution:
    pub cadence_rpm: f64,
    pub power_w: f64,
    pub metabolic_power_w: f64,
    pub integrator: crate::simulate::IntegratorStats,
    pub error_estimate: ErrorEstimate,
    pub last_revolution: RevolutionSummary,
    pub rmsd_sd_units: std::collections::BTreeMap<String, f64>,
    pub provenance: Option<crate::io::result_dir::Provenance>,
}

/// Samples of revolution `k` (0-based) of a run sampled `per_rev` times per revolution.
pub fn revolution(samples: &[Sample], k: usize, per_rev: usize) -> &[Sample] {
    &samples[k * per_rev..=((k + 1) * per_rev).min(samples.len() - 1)]
}

/// Simulate and report (library form of the command).
pub fn run_simulation(
    sys: &System,
    excitation: &Excitation,
    start: &InitialState,
    revolutions: usize,
    integrator: IntegratorSettings,
) -> Result<(crate::simulate::SimulationResult, ErrorEstimate), String> {
    let period = sys.model.task.period();
    let opts = SimulationOptions {
        integrator,
        ..Default::default()
    };
    let run = simulate(sys, excitation, start, revolutions as f64 * period, opts)
        .map_err(|e| e.to_string())?;
    let fine = IntegratorSettings {
        rtol: integrator.rtol / 10.0,
        atol: integrator.atol / 10.0,
        ..integrator
    };
    let check = simulate(
        sys,
        excitation,
        start,
        revolutions as f64 * period,
        SimulationOptions {
            integrator: fine,
            ..opts
        },
    )
    .map_err(|e| e.to_string())?;
    let (a, b) = (&run.final_state, &check.final_state);
    let maxdiff = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    let est = ErrorEstimate {
        rtol: integrator.rtol,
        atol: integrator.atol,
        crank_angle_deg: (a.crank_angle - b.crank_angle).abs().to_degrees(),
        foot_angle_deg: maxdiff(&a.foot_angle, &b.foot_angle).to_degrees(),
        activation: maxdiff(&a.activation, &b.activation),
        fibre_length: maxdiff(&a.fibre_length, &b.fibre_length),
    };
    Ok((run, est))
}

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct SimulateArgs {
    pub model: std::path::PathBuf,
    #[arg(long)]
    pub excitations: std::path::PathBuf,
    #[arg(long, default_value_t = 4)]
    pub revolutions: usize,
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Relative tolerance of the integrator (absolute = rtol / 100).
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Replace an existing result directory --out.
    #[arg(long)]
    pub force: bool,
    /// Allow more than 200 revolutions.
    // The limit is `MAX_REVOLUTIONS`.
    #[arg(long)]
    pub allow_large: bool,
}

/// Largest `--revolutions` accepted without `--allow-large`.
pub const MAX_REVOLUTIONS: usize = 200;

/// Rough memory per simulated revolution [bytes]: 360 samples of about 1 kB, twice (the run
/// and its error estimate).
pub const BYTES_PER_REVOLUTION: f64 = 2.0 * 360.0 * 1.0e3;

/// The `--revolutions` limit: at least 1, at most [`MAX_REVOLUTIONS`] unless `allow_large`.
pub fn check_revolutions(revolutions: usize, allow_large: bool) -> Result<(), String> {
    if revolutions == 0 {
        return Err("--revolutions must be at least 1".into());
    }
    if revolutions > MAX_REVOLUTIONS && !allow_large {
        return Err(format!(
            "--revolutions {revolutions} exceeds the limit of {MAX_REVOLUTIONS} (it would hold roughly {:.1} GB of samples in memory); add --allow-large to run it anyway",
            revolutions as f64 * BYTES_PER_REVOLUTION / 1e9
        ));
    }
    Ok(())
}

pub fn run(args: &SimulateArgs) -> Result<i32, String> {
    let (model, excitations, revolutions, rtol) = (
        args.model.as_path(),
        args.excitations.as_path(),
        args.revolutions,
        args.rtol,
    );
    check_revolutions(revolutions, args.allow_large)?;
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 0.1) {
        return Err(format!("--rtol must lie in (0, 0.1) (got {rtol})"));
    }
    let sys = super::load_system(model)?;
    let mut reference = crate::outputs::load_reference(None, sys.model.crank_length)?;
    crate::reference_moments::add_derived_moments(&sys, &mut reference)
        .map_err(|e| e.to_string())?;
    let exc = load_excitation(excitations, &sys)?;
    let fm = ForwardModel::new(&sys, &exc, SimulationOptions::default());
    let start = fm.start_state(reference_start_feet(&reference))?;
    let result_dir = crate::io::result_dir::ResultDir::prepare(&args.out, args.force, "--out")?;
    let out = result_dir.path();
    let integrator = IntegratorSettings {
        rtol,
        atol: rtol * 1e-2,
        ..Default::default()
    };
    if !std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        eprintln!(
            "simulating {revolutions} revolutions (and again at 10x tighter tolerances for the error estimate)"
        );
    }
    let (result, est) = run_simulation(&sys, &exc, &start, revolutions, integrator)?;
    let per_rev = SimulationOptions::default().samples_per_revolution;
    for k in 0..revolutions {
        let rev = revolution(&result.samples, k, per_rev);
        let derived: Vec<_> = rev
            .iter()
            .map(|s| crate::analysis::derive(&sys, s))
            .collect();
        crate::outputs::write_time_series(
            &out.join(format!("revolution_{}.csv", k + 1)),
            &sys,
            rev,
            &derived,
            &[format!(
                "revolution {} of {revolutions}; {}",
                k + 1,
                super::tool_version()
            )],
        )?;
    }
    let last = revolution(&result.samples, revolutions - 1, per_rev);
    let provenance = crate::io::result_dir::Provenance::new(
        model,
        sys.model.source_hash.as_deref(),
        None,
        serde_json::json!({
            "kind": "simulation",
            "excitations": crate::io::result_dir::absolute(excitations).display().to_string(),
            "excitations_hash": crate::io::result_dir::hash_file(excitations)?,
            "revolutions": revolutions,
            "rtol": rtol,
        }),
    )?;
    let mut sol =
        super::solve::SolutionFile::from_samples(&sys, last, "simulation", &provenance.model_path);
    sol.provenance = Some(provenance.clone());
    crate::io::json::write_json_pretty(out.join("solution.json"), &sol)
        .map_err(|e| e.to_string())?;
    let (summary, rmsd) = crate::outputs::write_revolution(
        &out.join("last_revolution"),
        &format!("Forward simulation, {} model", sys.model.name),
        &format!(
            "last of {revolutions} revolutions under {}; Dormand–Prince, rtol {rtol:e}",
            excitations.display()
        ),
        &sys,
        last,
        Some(&reference),
        &[super::tool_version()],
    )?;
    let s = SimulationSummary {
        format_version: crate::outputs::SUMMARY_FORMAT_VERSION,
        tool: super::tool_version(),
        kind: "simulation",
        model: provenance.model_path.clone(),
        excitations: excitations.display().to_string(),
        revolutions,
        cadence_rpm: summary.cadence_rpm,
        power_w: summary.power_w,
        metabolic_power_w: summary.metabolic_power_w,
        integrator: result.stats,
        error_estimate: est,
        last_revolution: summary,
        rmsd_sd_units: rmsd.into_iter().collect(),
        provenance: Some(provenance),
    };
    crate::io::json::write_json_pretty(out.join("summary.json"), &s).map_err(|e| e.to_string())?;
    let out = result_dir.commit()?;
    println!(
        "simulated {revolutions} revolutions ({} steps, {} rejected; estimated global error at the end: crank {:.2e} deg, feet {:.2e} deg, activation {:.2e})",
        s.integrator.accepted_steps,
        s.integrator.rejected_steps,
        s.error_estimate.crank_angle_deg,
        s.error_estimate.foot_angle_deg,
        s.error_estimate.activation
    );
    println!(
        "last revolution: cadence {:.2} rpm, power {:.1} W, metabolic power {:.1} W (muscles {:.1} W + rest of body {:.1} W), gross efficiency {:.1} %",
        s.cadence_rpm,
        s.power_w,
        s.metabolic_power_w,
        s.last_revolution.muscle_metabolic_power_w,
        sys.model.rest_of_body_rate * sys.model.body_mass,
        100.0 * s.last_revolution.gross_efficiency
    );
    println!("outputs in {}", out.display());
    Ok(0)
}
