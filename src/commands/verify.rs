//! `pedalopt verify <solution dir>`: re-simulate a solution's excitations with the forward
//! simulator from its first state for one revolution and report how far the simulation drifts
//! from the solution (crank angle, pedal angles, activations).

use super::solve::SolutionFile;
use crate::point::PointLayout;
use crate::simulate::{Excitation, InitialState, IntegratorSettings, SimulationOptions, simulate};
use serde::Serialize;
use std::path::PathBuf;

/// Deviations of the re-simulation from the solution at the solution's points.
#[derive(Debug, Clone, Serialize)]
pub struct VerifyReport {
    pub format_version: u32,
    pub tool: String,
    pub solution: String,
    pub scheme: Option<String>,
    pub intervals: Option<usize>,
    pub points: usize,
    pub crank_angle_rms_deg: f64,
    pub crank_angle_max_deg: f64,
    pub pedal_angle_rms_deg: f64,
    pub pedal_angle_max_deg: f64,
    pub activation_rms: f64,
    pub activation_max: f64,
    /// The model re-simulated on: absolute path and content hash.
    #[serde(default)]
    pub model: Option<String>,
    #[serde(default)]
    pub model_hash: Option<String>,
    /// Content hash of the solution file verified.
    #[serde(default)]
    pub solution_hash: Option<String>,
    /// Crank angle reached after one revolution minus 360°.
    pub final_crank_angle_error_deg: f64,
    pub integrator_steps: usize,
}

/// The forward-simulation inputs of a solution in point-variable form: its excitations,
/// piecewise linear through the points and periodic (the last segment returns to point 0),
/// and its first point as the start state.
pub fn excitation_and_start(
    sys: &crate::system::System,
    sol: &SolutionFile,
) -> Result<(Excitation, InitialState), String> {
    let n = 2 * sys.n_muscles();
    let layout = PointLayout::new(n);
    if sol.variables.len() != layout.n_vars {
        return Err(format!(
            "solution has {} variables per point; the model needs {}",
            sol.variables.len(),
            layout.n_vars
        ));
    }
    let period = sol.period_s;
    let mut times = sol.times.clone();
    let mut values: Vec<Vec<f64>> = sol
        .points
        .iter()
        .map(|p| p[layout.excitation..layout.excitation + n].to_vec())
        .collect();
    times.push(period);
    values.push(values[0].clone());
    let exc = Excitation::Sampled {
        period,
        times,
        values,
    };
    let p0 = &sol.points[0];
    let start = InitialState {
        crank_angle: p0[layout.q],
        crank_speed: p0[layout.v],
        foot_angle: [p0[layout.q + 3], p0[layout.q + 6]],
        foot_speed: [p0[layout.v + 3], p0[layout.v + 6]],
        activation: p0[layout.activation..layout.activation + n].to_vec(),
        fibre_length: p0[layout.fibre_length..layout.fibre_length + n].to_vec(),
    };
    Ok((exc, start))
}

/// Re-simulate `sol` (point layout of `model`) for one revolution.
pub fn verify(
    sys: &crate::system::System,
    sol: &SolutionFile,
    rtol: f64,
) -> Result<VerifyReport, String> {
    let n = 2 * sys.n_muscles();
    let layout = PointLayout::new(n);
    let period = sol.period_s;
    let (exc, start) = excitation_and_start(sys, sol)?;
    let p0 = &sol.points[0];
    let opts = SimulationOptions {
        integrator: IntegratorSettings {
            rtol,
            atol: rtol * 1e-2,
            ..Default::default()
        },
        samples_per_revolution: 360,
        ..Default::default()
    };
    // Simulate to each solution time exactly: use the sampled grid by running in pieces.
    let run = simulate(sys, &exc, &start, period, opts)
        .map_err(|e| format!("re-simulation failed: {e}"))?;
    // Compare at the solution's times by linear interpolation of the simulation samples.
    let interp = |t: f64, f: &dyn Fn(&crate::simulate::Sample) -> f64| {
        let s = &run.samples;
        let dt = s[1].time - s[0].time;
        let k = ((t / dt).floor() as usize).min(s.len() - 2);
        let w = (t - s[k].time) / (s[k + 1].time - s[k].time);
        f(&s[k]) + w * (f(&s[k + 1]) - f(&s[k]))
    };
    let (mut c2, mut cmax, mut p2, mut pmax, mut a2, mut amax) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut np, mut na) = (0usize, 0usize);
    for (t, p) in sol.times.iter().zip(&sol.points) {
        let dc = (interp(*t, &|s| s.q[0]) - p[layout.q]).to_degrees();
        c2 += dc * dc;
        cmax = cmax.max(dc.abs());
        for k in [3usize, 6] {
            let d = (interp(*t, &|s| s.q[k]) - p[layout.q + k]).to_degrees();
            p2 += d * d;
            pmax = pmax.max(d.abs());
            np += 1;
        }
        for i in 0..n {
            let d = interp(*t, &|s| s.activation[i]) - p[layout.activation + i];
            a2 += d * d;
            amax = amax.max(d.abs());
            na += 1;
        }
    }
    let m = sol.times.len() as f64;
    let last = run.samples.last().unwrap();
    Ok(VerifyReport {
        format_version: 1,
        tool: super::tool_version(),
        solution: String::new(),
        model: None,
        model_hash: None,
        solution_hash: None,
        scheme: sol.scheme.clone(),
        intervals: sol.intervals,
        points: sol.times.len(),
        crank_angle_rms_deg: (c2 / m).sqrt(),
        crank_angle_max_deg: cmax,
        pedal_angle_rms_deg: (p2 / np as f64).sqrt(),
        pedal_angle_max_deg: pmax,
        activation_rms: (a2 / na as f64).sqrt(),
        activation_max: amax,
        final_crank_angle_error_deg: (last.q[0] - p0[layout.q] - 2.0 * std::f64::consts::PI)
            .to_degrees(),
        integrator_steps: run.stats.accepted_steps,
    })
}

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct VerifyArgs {
    /// A result directory (or its solution.json).
    pub solution: PathBuf,
    /// Model file (default: the one recorded in the solution).
    #[arg(long)]
    pub model: Option<PathBuf>,
}

pub fn run(args: &VerifyArgs) -> Result<i32, String> {
    let (dir, model_override) = (args.solution.as_path(), args.model.as_deref());
    use crate::io::result_dir;
    let file = SolutionFile::file_of(dir);
    if dir.is_dir() && !dir.join("summary.json").is_file() {
        return Err(format!(
            "{} has no summary.json: not a complete result directory (an interrupted run?); give {} itself to verify it anyway",
            dir.display(),
            file.display()
        ));
    }
    let sol = SolutionFile::load(dir)?;
    let model_path = match model_override {
        Some(m) => m.to_path_buf(),
        None => result_dir::recorded_model(&file, sol.provenance.as_ref(), &sol.model)?,
    };
    result_dir::check_model(&file, sol.provenance.as_ref(), &model_path)?;
    let sys = super::load_system(&model_path)?;
    let mut rep = verify(&sys, &sol, 1e-8)?;
    rep.solution = dir.display().to_string();
    rep.model = Some(result_dir::absolute(&model_path).display().to_string());
    rep.model_hash = Some(result_dir::hash_file(&model_path)?);
    rep.solution_hash = Some(result_dir::hash_file(&file)?);
    let out = if dir.is_dir() {
        dir.join("verify.json")
    } else {
        dir.with_extension("verify.json")
    };
    let text = crate::io::json::to_json_pretty(&rep).map_err(|e| e.to_string())?;
    result_dir::write_file_atomic(&out, text.as_bytes())?;
    println!(
        "re-simulation of {} ({} points, {} N = {}):",
        dir.display(),
        rep.points,
        rep.scheme.as_deref().unwrap_or("?"),
        rep.intervals.map(|n| n.to_string()).unwrap_or("?".into())
    );
    println!(
        "  on model {} ({})",
        rep.model.as_deref().unwrap_or("?"),
        rep.model_hash.as_deref().unwrap_or("?")
    );
    println!(
        "  crank angle   RMS {:.4} deg, max {:.4} deg (after one revolution {:+.4} deg)",
        rep.crank_angle_rms_deg, rep.crank_angle_max_deg, rep.final_crank_angle_error_deg
    );
    println!(
        "  pedal angles  RMS {:.4} deg, max {:.4} deg",
        rep.pedal_angle_rms_deg, rep.pedal_angle_max_deg
    );
    println!(
        "  activations   RMS {:.2e}, max {:.2e}",
        rep.activation_rms, rep.activation_max
    );
    println!("written to {}", out.display());
    Ok(0)
}
