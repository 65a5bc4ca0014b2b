//! `pedalopt sensitivity`: post-optimal sensitivities of a converged collocation solution
//! ([`crate::sensitivity`]) written as a result directory:
//!
//! - `summary.json` — format version, provenance (model hash, criterion, settings, tool), the
//!   KKT system's size and checks, every derivative and elasticity, the validation table;
//! - `sensitivities.csv` — one row per (parameter, outcome);
//! - `sensitivities.md` — the ranked tables, the envelope check, the weakly active bounds;
//! - `elasticities.svg` — the largest elasticities per outcome;
//! - with `--validate`, `validation.csv` — predicted dm/dp against central differences of
//!   warm-started re-solves at p (1 ± step), with the forward and backward differences from a
//!   re-solve at p ([`ValidationRow`]).

use crate::commands::solve::{SolutionFile, default_ipopt};
use crate::criteria::CriterionConfig;
use crate::io::plot::bars::{BarPanel, render_bar_chart};
use crate::io::result_dir::{Provenance, ResultDir, check_model, recorded_model};
use crate::model::{Model, ModelParameter};
use crate::sensitivity::{Analysis, MultiplierSlices, Outcome, Validity, analyse};
use crate::solve::{GuessSource, MeshGuess, SolveSettings, build_nlp};
use crate::system::System;
use crate::transcription::Scheme;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Version of `summary.json` of a sensitivity result.
pub const SENSITIVITY_FORMAT_VERSION: u32 = 1;

/// Options of the command (the field docs are its `--help` text).
#[derive(clap::Args)]
pub struct SensitivityArgs {
    /// A converged `pedalopt solve` result directory (or its solution.json).
    pub solution: PathBuf,
    /// Parameters, comma-separated (e.g. GMAX.max_force,crank_length,cadence), or `all`.
    #[arg(long, default_value = "all", value_delimiter = ',')]
    pub params: Vec<String>,
    /// Outcomes, comma-separated: objective, metabolic, force_effectiveness_r,
    /// force_effectiveness_l, or `all` (the objective is always included: it carries the
    /// envelope consistency check).
    #[arg(long, default_value = "all", value_delimiter = ',')]
    pub outcomes: Vec<String>,
    /// The model file (default: the one the solution records; its hash must match).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Reference data CSV the solve used (default: the compiled-in Park & Caldwell data).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Also re-solve at p (1 ± step) for these parameters (comma-separated), and once at p,
    /// and compare the prediction with the central difference (the forward and backward
    /// differences are reported; a row where they disagree is flagged).
    #[arg(long, value_delimiter = ',')]
    pub validate: Vec<String>,
    /// Relative step of --validate.
    #[arg(long, default_value_t = 0.01)]
    pub step: f64,
    /// Which KKT system gives the derivatives: `active-set` (the active set's exact KKT point,
    /// Ipopt's iterate polished onto it), `barrier` (Ipopt's barrier problem at its final
    /// iterate, as sIPOPT), or `auto`: the active set's where its polish and envelope check
    /// pass, the barrier's otherwise, with the other's largest difference reported.
    #[arg(long, default_value = "auto")]
    pub method: String,
    /// With `--method auto`: compute both methods' derivatives and report their largest
    /// difference, and the barrier's first-order active-set radius, also where the active
    /// set's derivatives are trusted (about twice the time; implied by --validate).
    #[arg(long)]
    pub cross_check: bool,
    /// Bars per outcome in elasticities.svg.
    #[arg(long, default_value_t = 15)]
    pub top: usize,
    /// Other model files (comma-separated, e.g. Study Two's designs): predict each one's
    /// outcomes to first order from these sensitivities, Σ (dm/dp) Δp over the parameters the
    /// two models share by name, and list the differences no parameter describes (a muscle
    /// only one model has, a changed path, ...). Local: trustworthy for small changes of what
    /// it covers only.
    #[arg(long, value_delimiter = ',')]
    pub predict_for: Vec<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing result directory --out.
    #[arg(long)]
    pub force: bool,
    #[arg(long)]
    pub quiet: bool,
}

/// The stored solution, its model and criterion, rebuilt into the NLP it solved.
pub struct LoadedSolution {
    pub file: SolutionFile,
    pub path: PathBuf,
    pub model_path: PathBuf,
    pub model: Model,
    pub criterion: CriterionConfig,
    pub settings: SolveSettings,
    pub multipliers: crate::solver::Multipliers,
    pub x: Vec<f64>,
}

/// Load a converged collocation solution with everything needed to rebuild its NLP; every
/// refusal names what is wrong.
pub fn load_solution(path: &Path, model: Option<&Path>) -> Result<LoadedSolution, String> {
    let file_path = SolutionFile::file_of(path);
    let s = SolutionFile::load(path)?;
    let what = file_path.display();
    if s.kind != "collocation" {
        return Err(format!(
            "{what} is a {} result; sensitivities need a collocation optimum (pedalopt solve)",
            s.kind
        ));
    }
    if s.converged != Some(true) {
        return Err(format!(
            "{what} did not converge (Ipopt stopped before meeting its tolerance): an unconverged point has no sensitivities; re-solve it first"
        ));
    }
    let multipliers = s.multipliers.clone().ok_or_else(|| {
        format!("{what} stores no multipliers (written by an older pedalopt); re-solve it")
    })?;
    let provenance = s.provenance.as_ref().ok_or_else(|| {
        format!("{what} records no provenance (model hash, criterion); re-solve it")
    })?;
    let model_path = match model {
        Some(m) => m.to_path_buf(),
        None => {
            recorded_model(&file_path, Some(provenance), &s.model).map_err(|e| e.to_string())?
        }
    };
    check_model(&file_path, Some(provenance), &model_path).map_err(|e| e.to_string())?;
    let criterion: CriterionConfig = provenance
        .settings
        .get("criterion")
        .cloned()
        .ok_or_else(|| format!("{what}: its provenance records no criterion"))
        .and_then(|v| {
            serde_json::from_value(v)
                .map_err(|e| format!("{what}: the recorded criterion does not parse: {e}"))
        })?;
    let scheme: Scheme = s
        .scheme
        .as_deref()
        .ok_or_else(|| format!("{what} records no scheme"))?
        .parse()
        .map_err(|e| format!("{what}: {e}"))?;
    let intervals = s
        .intervals
        .ok_or_else(|| format!("{what} records no mesh"))?;
    let tol = provenance
        .settings
        .get("tol")
        .and_then(|v| v.as_f64())
        .unwrap_or(crate::commands::solve::DEFAULT_TOL);
    let max_iter = provenance
        .settings
        .get("max_iter")
        .and_then(|v| v.as_u64())
        .unwrap_or(3000) as u32;
    let model = Model::load(&model_path).map_err(|e| e.to_string())?;
    let x: Vec<f64> = s.points.iter().flatten().copied().collect();
    let settings = SolveSettings {
        criterion: criterion.clone(),
        intervals,
        scheme,
        guess: GuessSource::Mesh(MeshGuess {
            scheme,
            intervals,
            points: s.points.clone(),
            multipliers: Some(multipliers.clone()),
            warm: true,
        }),
        ipopt: default_ipopt(tol, max_iter),
        mesh_sequence: Vec::new(),
    };
    Ok(LoadedSolution {
        file: s,
        path: file_path,
        model_path,
        model,
        criterion,
        settings,
        multipliers,
        x,
    })
}

fn parse_parameters(names: &[String], model: &Model) -> Result<Vec<ModelParameter>, String> {
    if names.iter().any(|n| n == "all") {
        return Ok(ModelParameter::all(model));
    }
    let mut out = Vec::new();
    for n in names {
        let p = ModelParameter::parse(n.trim(), model).map_err(|e| format!("--params: {e}"))?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    if out.is_empty() {
        return Err("--params names no parameter".into());
    }
    Ok(out)
}

fn parse_outcomes(names: &[String]) -> Result<Vec<Outcome>, String> {
    if names.iter().any(|n| n == "all") {
        return Ok(Outcome::ALL.to_vec());
    }
    let mut out = Vec::new();
    for n in names {
        let o = Outcome::parse(n.trim()).map_err(|e| format!("--outcomes: {e}"))?;
        if !out.contains(&o) {
            out.push(o);
        }
    }
    if !out.contains(&Outcome::Objective) {
        out.insert(0, Outcome::Objective);
    }
    Ok(out)
}

/// One row of the validation table.
///
/// Three warm-started re-solves, at p + δ, p − δ and p itself (m₊, m₋, m₀; the last shared
/// by every parameter), give the central difference (m₊ − m₋)/2δ, which the prediction is
/// compared with, and the forward and backward differences (m₊ − m₀)/δ and (m₀ − m₋)/δ,
/// which are reported. A one-sided difference carries the optimum's curvature, O(δ), which
/// near weakly active bounds is large even where the derivative is one-sided: on the ACT10
/// N = 50 optimum (`--tol 1e-11`, δ = 0.1 %, 2026-12-24) the metabolic derivative over the
/// seat-tube angle, flagged valid for p decreasing, is 0.61 % from the central difference and
/// 11.9 % from the backward one (the two one-sided differences differ by 22 %). Where the
/// forward and backward differences disagree by more than [`ONE_SIDED_DISAGREEMENT`] of the
/// larger, the row says so: the optimum is not smooth there, or a re-solve reached another
/// local optimum (try another `--step`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct ValidationRow {
    pub parameter: String,
    pub outcome: String,
    pub predicted: f64,
    /// The central difference.
    pub resolved: f64,
    pub relative_error: f64,
    pub validity: String,
    pub forward: f64,
    pub backward: f64,
    /// Empty, or what makes the row doubtful (module docs above).
    pub note: String,
    /// Iterations of the re-solves at p + δ and p − δ.
    pub iterations: [usize; 2],
}

/// Relative disagreement of the forward and backward differences above which a validation
/// row is flagged ([`ValidationRow`]): well above the 22 % curvature measured there, well
/// below the jump of a re-solve to another optimum (FDOT N = 50, RECT L_s at δ = 0.03 %: a
/// central difference 4 orders of magnitude above the prediction).
pub const ONE_SIDED_DISAGREEMENT: f64 = 0.5;

/// The outcomes of the optimum re-solved with parameter `p` at `value`, warm-started from
/// the stored solution.
pub fn resolve_outcomes(
    loaded: &LoadedSolution,
    reference_path: Option<&Path>,
    p: ModelParameter,
    value: f64,
    outcomes: &[Outcome],
) -> Result<(Vec<f64>, usize), String> {
    let model = p
        .with_value(&loaded.model, value)
        .map_err(|e| e.to_string())?;
    let sys = System::new(model);
    let reference = crate::outputs::load_reference(reference_path, sys.model.crank_length)?;
    let out =
        crate::solve::solve(&sys, &loaded.settings, &reference, None).map_err(|e| e.to_string())?;
    if !out.report.is_success() {
        return Err(format!(
            "the re-solve at {} = {value} did not converge ({})",
            p.name(&loaded.model),
            out.report.status
        ));
    }
    let x = out.report.x.clone();
    let mut t = out.nlp.transcription;
    let mut values = Vec::new();
    for o in outcomes {
        values.push(o.evaluate(&mut t, &x)?.0);
    }
    Ok((values, out.report.iterations))
}

pub fn run(args: &SensitivityArgs) -> Result<i32, String> {
    if !(args.step.is_finite() && args.step > 0.0 && args.step < 0.5) {
        return Err(format!("--step must lie in (0, 0.5) (got {})", args.step));
    }
    let loaded = load_solution(&args.solution, args.model.as_deref())?;
    let parameters = parse_parameters(&args.params, &loaded.model)?;
    let outcomes = parse_outcomes(&args.outcomes)?;
    let method = crate::sensitivity::Method::parse(&args.method)?;
    let cross_check = args.cross_check || !args.validate.is_empty();
    let validate = if args.validate.is_empty() {
        Vec::new()
    } else {
        parse_parameters(&args.validate, &loaded.model)
            .map_err(|e| e.replace("--params", "--validate"))?
    };
    let others = args
        .predict_for
        .iter()
        .map(|f| {
            crate::model::Model::load(f).map_err(|e| format!("--predict-for {}: {e}", f.display()))
        })
        .collect::<Result<Vec<_>, String>>()?;
    crate::io::result_dir::refuse_overwrite_of_input(&args.out, &loaded.path, "--out")
        .map_err(|e| e.to_string())?;
    let result_dir =
        ResultDir::prepare(&args.out, args.force, "--out").map_err(|e| e.to_string())?;
    let started = std::time::Instant::now();
    let sys = System::new(loaded.model.clone());
    let reference =
        crate::outputs::load_reference(args.reference.as_deref(), sys.model.crank_length)?;
    let (nlp, _) = build_nlp(&sys, &loaded.settings, &reference).map_err(|e| e.to_string())?;
    let mut t = nlp.transcription;
    // With `all`, leave out (and name) the parameters a criterion term cannot differentiate.
    let mut parameters = parameters;
    let mut skipped = Vec::new();
    if args.params.iter().any(|n| n == "all") {
        let x0 = &loaded.x[..t.n_vars];
        parameters.retain(|&p| {
            let mut out = vec![crate::transcription::PointParameterDerivative::default()];
            match crate::transcription::ParametricDae::point_parameter_derivatives(
                &t.dae,
                &[p],
                x0,
                &mut out,
            ) {
                Ok(()) => true,
                Err(why) => {
                    skipped.push(why);
                    false
                }
            }
        });
        if !skipped.is_empty() && !args.quiet {
            eprintln!("left out of `all`: {}", skipped.join("; "));
        }
    }
    let mult = MultiplierSlices {
        g: &loaded.multipliers.g,
        x_lower: &loaded.multipliers.x_lower,
        x_upper: &loaded.multipliers.x_upper,
    };
    let mut all = parameters.clone();
    for p in &validate {
        if !all.contains(p) {
            all.push(*p);
        }
    }
    let analysis = analyse(
        &mut t,
        &loaded.x,
        mult,
        &all,
        &outcomes,
        method,
        cross_check,
    )
    .map_err(|e| e.to_string())?;
    let analysis_seconds = started.elapsed().as_secs_f64();
    if let Some(p) = analysis
        .parameters
        .iter()
        .find(|p| p.derivatives.iter().any(|d| !d.is_finite()))
    {
        return Err(format!(
            "the derivatives with respect to {} are not finite; nothing written",
            p.name
        ));
    }
    let consistency = analysis.consistency();
    let consistent = consistency <= crate::sensitivity::CONSISTENCY_LIMIT;
    let consistency_note = format!(
        "envelope check: dJ*/dp from the envelope theorem and from the KKT solve differ by at most {consistency:.1e} (relative){}",
        if consistent {
            String::new()
        } else {
            format!(
                " — above {:.0e}: the derivatives of outcomes other than the objective are not reliable here (what is left of Ipopt's barrier is amplified through K⁻¹; {} weakly active bounds, solved at tol {:e}){}",
                crate::sensitivity::CONSISTENCY_LIMIT,
                analysis.active.degenerate.len(),
                loaded.settings.ipopt.tol,
                if loaded.settings.ipopt.tol > 1e-11 {
                    format!(
                        "; re-solve with pedalopt solve ... --tol 1e-11 --guess {}",
                        loaded.path.display()
                    )
                } else {
                    "; the optimum is degenerate (many bounds with near-zero multipliers)"
                        .to_string()
                }
            )
        }
    );
    let polish_note = polish_text(&analysis.polish);
    if !args.quiet {
        eprintln!("{}", method_text(&analysis));
        if analysis.method == crate::sensitivity::Method::ActiveSet {
            eprintln!("{polish_note}");
        }
    }
    if !args.quiet || !consistent {
        eprintln!(
            "{}{consistency_note}",
            if consistent { "" } else { "warning: " }
        );
    }
    if !args.quiet {
        eprintln!(
            "KKT matrix of order {} ({} nonzeros, {}) factorised in {:.2} s; {} parameters × {} outcomes in {:.2} s; {:.2} s in all",
            analysis.kkt_order,
            analysis.kkt_nonzeros,
            analysis.factorisation.name(),
            analysis.factorisation_seconds,
            all.len(),
            outcomes.len(),
            analysis.solve_seconds,
            analysis_seconds
        );
    }
    // Validation by re-solves.
    let mut validation = Vec::new();
    // m₀: the optimum re-solved at the stored parameters, as the ± re-solves are.
    let base = match validate.first() {
        Some(p) => {
            let value = p.value(&loaded.model);
            if !args.quiet {
                eprintln!("re-solving at the stored parameters");
            }
            resolve_outcomes(&loaded, args.reference.as_deref(), *p, value, &outcomes)?.0
        }
        None => Vec::new(),
    };
    for p in &validate {
        let k = analysis
            .parameters
            .iter()
            .position(|s| s.parameter == *p)
            .expect("validated parameters are analysed");
        let s = &analysis.parameters[k];
        let dp = args.step * s.value;
        if !args.quiet {
            eprintln!("re-solving at {} = {} ± {}", s.name, s.value, dp);
        }
        let (plus, it_plus) = resolve_outcomes(
            &loaded,
            args.reference.as_deref(),
            *p,
            s.value + dp,
            &outcomes,
        )?;
        let (minus, it_minus) = resolve_outcomes(
            &loaded,
            args.reference.as_deref(),
            *p,
            s.value - dp,
            &outcomes,
        )?;
        for (i, o) in outcomes.iter().enumerate() {
            let central = (plus[i] - minus[i]) / (2.0 * dp);
            let forward = (plus[i] - base[i]) / dp;
            let backward = (base[i] - minus[i]) / dp;
            let resolved = central;
            let disagree = (forward - backward).abs()
                > ONE_SIDED_DISAGREEMENT * forward.abs().max(backward.abs());
            let predicted = s.derivatives[i];
            let mut notes = Vec::new();
            if disagree {
                notes.push(format!(
                    "forward {forward:.3e} and backward {backward:.3e} differences disagree: not smooth here or a re-solve reached another local optimum"
                ));
            }
            if let Some(r) = &s.radius
                && r.smallest() < args.step
            {
                let (side, (at, bound)) = if r.decrease.0 <= r.increase.0 {
                    ("−", &r.decrease)
                } else {
                    ("+", &r.increase)
                };
                notes.push(format!(
                    "the step crosses an active-set change (first at {side}{:.3} %: {bound})",
                    100.0 * at
                ));
            }
            let note = notes.join("; ");
            validation.push(ValidationRow {
                parameter: s.name.clone(),
                outcome: o.name().to_string(),
                predicted,
                resolved,
                relative_error: (predicted - resolved).abs() / resolved.abs().max(1e-300),
                validity: s.validity.name().to_string(),
                forward,
                backward,
                note,
                iterations: [it_plus, it_minus],
            });
        }
    }
    let predictions: Vec<crate::sensitivity::predict::Prediction> = others
        .iter()
        .map(|other| crate::sensitivity::predict::predict(&analysis, &loaded.model, other))
        .collect();
    // Only the requested parameters are reported as results (validation extras are in the
    // validation table).
    let reported: Vec<usize> = (0..analysis.parameters.len())
        .filter(|&k| parameters.contains(&analysis.parameters[k].parameter))
        .collect();
    let dir = result_dir.path();
    let write = |name: &str, text: &str| {
        std::fs::write(dir.join(name), text)
            .map_err(|e| format!("cannot write {}: {e}", dir.join(name).display()))
    };
    write("sensitivities.csv", &csv(&analysis, &reported))?;
    write(
        "sensitivities.md",
        &markdown(
            &loaded,
            &analysis,
            &reported,
            &validation,
            &predictions,
            analysis_seconds,
            consistent,
            &consistency_note,
        ),
    )?;
    let panels: Vec<BarPanel> = (0..outcomes.len())
        .map(|i| BarPanel {
            title: format!(
                "elasticity of {} ({} = {:.6})",
                outcomes[i].name(),
                outcomes[i].name(),
                analysis.outcomes[i].1
            ),
            x_label: "(p / m) dm/dp".into(),
            bars: ranked(&analysis, &reported, i)
                .into_iter()
                .filter(|&k| analysis.elasticity(k, i).is_finite())
                .take(args.top)
                .map(|k| {
                    (
                        analysis.parameters[k].name.clone(),
                        analysis.elasticity(k, i),
                    )
                })
                .collect(),
        })
        .collect();
    let svg = render_bar_chart(
        &format!(
            "{} optimum, N = {}: largest elasticities",
            loaded.criterion.name, loaded.settings.intervals
        ),
        &panels,
    )
    .map_err(|e| e.to_string())?;
    write("elasticities.svg", &svg)?;
    if !validation.is_empty() {
        let mut v = String::from(
            "parameter,outcome,predicted,resolved,relative_error,validity,iterations_plus,iterations_minus,forward,backward,note\n",
        );
        for r in &validation {
            let _ = writeln!(
                v,
                "{},{},{:e},{:e},{:e},{},{},{},{:e},{:e},\"{}\"",
                r.parameter,
                r.outcome,
                r.predicted,
                r.resolved,
                r.relative_error,
                r.validity,
                r.iterations[0],
                r.iterations[1],
                r.forward,
                r.backward,
                r.note.replace('"', "'")
            );
        }
        write("validation.csv", &v)?;
    }
    let provenance = Provenance::new(
        &loaded.model_path,
        loaded.model.source_hash.as_deref(),
        Some(&loaded.criterion.name),
        serde_json::json!({
            "kind": "sensitivity",
            "solution": crate::io::result_dir::absolute(&loaded.path).display().to_string(),
            "criterion": loaded.criterion,
            "scheme": loaded.settings.scheme.name(),
            "intervals": loaded.settings.intervals,
            "validate_step": args.step,
            "method": method.name(),
            "cross_check": cross_check,
        }),
    )
    .map_err(|e| e.to_string())?;
    let summary = serde_json::json!({
        "format_version": SENSITIVITY_FORMAT_VERSION,
        "provenance": provenance,
        "kkt": {
            "order": analysis.kkt_order,
            "nonzeros": analysis.kkt_nonzeros,
            "stationarity_residual": analysis.stationarity_residual,
            "method": analysis.method.name(),
            "cross_check": analysis.cross_check.as_ref().map(|c| match &c.outcome {
                Ok((d, p, o)) => serde_json::json!({
                    "method": c.method.name(), "largest_relative_difference": d,
                    "parameter": p, "outcome": o,
                }),
                Err(why) => serde_json::json!({ "method": c.method.name(), "failed": why }),
            }),
            "polish": match &analysis.polish {
                Ok(p) => serde_json::json!({
                    "residual_before": p.residual_before, "residual_after": p.residual_after,
                    "steps": p.steps, "refactorisations": p.refactorisations,
                    "largest_scaled_change": p.largest_change,
                }),
                Err(why) => serde_json::json!({ "failed": why }),
            },
            "factorisation": analysis.factorisation.name(),
            "solves": if analysis.adjoint { "adjoint (one per outcome and per weakly active bound)" } else { "forward (one per parameter)" },
            "pinned_rows": analysis.pinned_rows,
            "envelope_consistency": consistency,
            "consistent": consistent,
            "solve_residual": analysis.solve_residual,
            "free_variables": analysis.active.count_variables(crate::sensitivity::Activity::Inactive),
            "variables_at_bounds": analysis.active.count_variables(crate::sensitivity::Activity::Lower)
                + analysis.active.count_variables(crate::sensitivity::Activity::Upper),
            "active_inequality_rows": analysis.active.count_rows(crate::sensitivity::Activity::Lower)
                + analysis.active.count_rows(crate::sensitivity::Activity::Upper),
            "weakly_active_policy": analysis.active.policy.name(),
            "weakly_active": analysis.active.degenerate.iter().map(|d| serde_json::json!({
                "bound": d.name, "scaled_slack": d.scaled_slack,
                "scaled_multiplier": d.scaled_multiplier, "held_active": d.held_active,
            })).collect::<Vec<_>>(),
        },
        "outcomes": analysis.outcomes.iter().map(|(o, v)| serde_json::json!({
            "name": o.name(), "unit": o.unit(), "value": v,
        })).collect::<Vec<_>>(),
        "parameters": reported.iter().map(|&k| {
            let p = &analysis.parameters[k];
            serde_json::json!({
                "name": p.name, "unit": p.unit, "value": p.value,
                "derivatives": p.derivatives,
                "elasticities": (0..outcomes.len()).map(|i| analysis.elasticity(k, i)).collect::<Vec<_>>(),
                "validity": p.validity.name(),
                "limited_by": p.limited_by,
            })
        }).collect::<Vec<_>>(),
        "envelope_check": reported.iter().filter_map(|&k| analysis.envelope.get(k).map(|(e, s)| serde_json::json!({
            "parameter": analysis.parameters[k].name, "envelope": e, "kkt_solve": s,
        }))).collect::<Vec<_>>(),
        "validation": validation,
        "predictions": predictions,
        "predictions_reliable": consistent,
        "left_out": skipped,
        "seconds": {
            "factorisation": analysis.factorisation_seconds,
            "solves": analysis.solve_seconds,
            "analysis_total": analysis_seconds,
        },
    });
    write(
        "summary.json",
        &serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?,
    )?;
    let target = result_dir.commit().map_err(|e| e.to_string())?;
    if !args.quiet {
        print_top(&analysis, &reported, 10);
        if !validation.is_empty() {
            println!(
                "\nvalidation (central difference of re-solves at ±{:.1} %; forward and backward differences from a re-solve at p):",
                100.0 * args.step
            );
            println!("{}", validation_table(&validation));
        }
        for p in &predictions {
            println!(
                "\nfirst-order prediction for {} ({} parameter changes, {} differences not represented{}):",
                p.model,
                p.changes.len(),
                p.not_represented.len(),
                if consistent {
                    ""
                } else {
                    "; NOT RELIABLE: the envelope check failed"
                }
            );
            for (i, (o, v)) in analysis.outcomes.iter().enumerate() {
                println!(
                    "  {:<24} {:.6} → {:.6} {} ({:+.2} %)",
                    o.name(),
                    v,
                    v + p.predicted_change[i],
                    o.unit(),
                    100.0 * p.predicted_change[i] / v
                );
            }
        }
        println!("written to {}", target.display());
    }
    Ok(0)
}

/// Reported parameters ranked by |elasticity| of outcome i (largest first; NaN last).
fn ranked(a: &Analysis, reported: &[usize], i: usize) -> Vec<usize> {
    let mut r = reported.to_vec();
    r.sort_by(|&x, &y| {
        let (ex, ey) = (a.elasticity(x, i).abs(), a.elasticity(y, i).abs());
        ey.partial_cmp(&ex)
            .unwrap_or_else(|| ex.is_nan().cmp(&ey.is_nan()))
    });
    r
}

fn csv(a: &Analysis, reported: &[usize]) -> String {
    let mut s = String::from(
        "parameter,unit,value,outcome,outcome_unit,outcome_value,derivative,elasticity,validity,radius_decrease,radius_increase,limited_by\n",
    );
    for &k in reported {
        let p = &a.parameters[k];
        for (i, (o, v)) in a.outcomes.iter().enumerate() {
            let _ = writeln!(
                s,
                "{},{},{:e},{},{},{:e},{:e},{:e},{},{},{},\"{}\"",
                p.name,
                p.unit,
                p.value,
                o.name(),
                o.unit(),
                v,
                p.derivatives[i],
                a.elasticity(k, i),
                p.validity.name(),
                p.radius
                    .as_ref()
                    .map_or(String::new(), |r| format!("{:e}", r.decrease.0)),
                p.radius
                    .as_ref()
                    .map_or(String::new(), |r| format!("{:e}", r.increase.0)),
                p.limited_by.join("; ")
            );
        }
    }
    s
}

fn validation_table(rows: &[ValidationRow]) -> String {
    let mut s = String::from(
        "| parameter | outcome | predicted dm/dp | re-solved (central difference) | relative error | forward / backward difference | validity | note |\n|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.6e} | {:.6e} | {:.2} % | {:.4e} / {:.4e} | {} | {} |",
            r.parameter,
            r.outcome,
            r.predicted,
            r.resolved,
            100.0 * r.relative_error,
            r.forward,
            r.backward,
            r.validity,
            r.note
        );
    }
    s
}

/// Bound names `"<variable> at point <k> (<side> bound)"` grouped per variable and side with
/// their points as ranges (`excitation[RECT_r] (lower bound) at 17 points: 13–29`), in order of
/// first appearance; other names are listed as they are.
fn group_by_point<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for name in names {
        let parsed = name.split_once(" at point ").and_then(|(var, rest)| {
            let (point, side) = rest.split_once(' ').unwrap_or((rest, ""));
            point
                .parse::<usize>()
                .ok()
                .map(|k| (format!("{var} {side}").trim().to_string(), Some(k)))
        });
        let (key, point) = parsed.unwrap_or((name.to_string(), None));
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.extend(point),
            None => groups.push((key, point.into_iter().collect())),
        }
    }
    groups
        .into_iter()
        .map(|(key, mut points)| {
            if points.is_empty() {
                return key;
            }
            points.sort_unstable();
            points.dedup();
            let mut ranges: Vec<String> = Vec::new();
            let mut start = points[0];
            for w in 0..points.len() {
                let end_of_run = w + 1 == points.len() || points[w + 1] != points[w] + 1;
                if end_of_run {
                    ranges.push(if start == points[w] {
                        start.to_string()
                    } else {
                        format!("{start}–{}", points[w])
                    });
                    if w + 1 < points.len() {
                        start = points[w + 1];
                    }
                }
            }
            let n = points.len();
            format!(
                "{key} at {n} point{}: {}",
                if n == 1 { "" } else { "s" },
                ranges.join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

#[allow(clippy::too_many_arguments)] // the pieces of one report, each computed once in `run`
fn markdown(
    loaded: &LoadedSolution,
    a: &Analysis,
    reported: &[usize],
    validation: &[ValidationRow],
    predictions: &[crate::sensitivity::predict::Prediction],
    seconds: f64,
    consistent: bool,
    consistency_note: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Sensitivities of the {} optimum (N = {}, {})\n",
        loaded.criterion.name,
        loaded.settings.intervals,
        loaded.settings.scheme.name()
    );
    let _ = writeln!(
        s,
        "Solution `{}`, model `{}`. Derivatives of the re-optimised outcomes with respect to each parameter at the optimum (implicit function theorem on the KKT conditions; `pedalopt sensitivity`, module docs of `pedalopt::sensitivity`). Elasticity = (p / m) dm/dp: the % change of the outcome per % change of the parameter.\n",
        loaded.path.display(),
        loaded.model_path.display()
    );
    let _ = writeln!(
        s,
        "KKT matrix: order {}, {} nonzeros; stationarity residual of the stored multipliers {:.1e}; largest relative solve residual {:.1e}; {} variables at active bounds, {} active inequality rows; {:.2} s (factorisation {:.2} s).\n",
        a.kkt_order,
        a.kkt_nonzeros,
        a.stationarity_residual,
        a.solve_residual,
        a.active
            .count_variables(crate::sensitivity::Activity::Lower)
            + a.active
                .count_variables(crate::sensitivity::Activity::Upper),
        a.active.count_rows(crate::sensitivity::Activity::Lower)
            + a.active.count_rows(crate::sensitivity::Activity::Upper),
        seconds,
        a.factorisation_seconds
    );
    let _ = writeln!(s, "{}.\n", capitalise(&method_text(a)));
    if a.method == crate::sensitivity::Method::ActiveSet {
        let _ = writeln!(s, "{}.\n", capitalise(&polish_text(&a.polish)));
    }
    let _ = writeln!(s, "{}.\n", capitalise(consistency_note));
    if a.active.degenerate.is_empty() {
        let _ = writeln!(
            s,
            "No weakly active bound: every derivative is two-sided.\n"
        );
    } else {
        let _ = writeln!(
            s,
            "Weakly active bounds (slack and multiplier both below {:.0e}; the optimum may be differentiable one-sidedly only, see the validity column): {}\n",
            crate::sensitivity::DEGENERACY_LIMIT,
            group_by_point(a.active.degenerate.iter().map(|d| d.name.as_str()))
        );
    }
    let with_radius = a.parameters.iter().any(|p| p.radius.is_some());
    for (i, (o, v)) in a.outcomes.iter().enumerate() {
        let _ = writeln!(s, "## {} = {:.6} {}\n", o.name(), v, o.unit());
        let _ = writeln!(
            s,
            "| rank | parameter | value | dm/dp | elasticity | validity |{}\n|---|---|---|---|---|---|{}",
            if with_radius {
                " first-order active-set radius Δp/p |"
            } else {
                ""
            },
            if with_radius { "---|" } else { "" }
        );
        for (rank, k) in ranked(a, reported, i).into_iter().enumerate() {
            let p = &a.parameters[k];
            let _ = writeln!(
                s,
                "| {} | {} | {:.6} {} | {:.4e} {}/{} | {:.4} | {} |{}",
                rank + 1,
                p.name,
                p.value,
                p.unit,
                p.derivatives[i],
                o.unit(),
                p.unit,
                a.elasticity(k, i),
                p.validity.name(),
                match &p.radius {
                    Some(r) => format!(" {} |", radius_text(r)),
                    None if with_radius => " |".to_string(),
                    None => String::new(),
                }
            );
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "## Envelope check of dJ*/dp\n\nThe criterion's derivative from the envelope theorem (no solve) and from the KKT solve; they agree when the multipliers and the derivatives are right.\n\n| parameter | envelope | KKT solve | relative difference |\n|---|---|---|---|"
    );
    for &k in reported {
        if let Some((e, kk)) = a.envelope.get(k) {
            let _ = writeln!(
                s,
                "| {} | {:.6e} | {:.6e} | {:.1e} |",
                a.parameters[k].name,
                e,
                kk,
                (e - kk).abs() / e.abs().max(kk.abs()).max(1e-300)
            );
        }
    }
    if !validation.is_empty() {
        let _ = writeln!(
            s,
            "\n## Validation against re-solves\n\n{}",
            validation_table(validation)
        );
    }
    for p in predictions {
        s.push_str(&prediction_section(a, p, consistent, consistency_note));
    }
    s
}

/// The Markdown section of a `--predict-for` model.
/// The Markdown section of a `--predict-for` model; when the envelope check failed
/// (`consistent` false, `consistency_note` says how) the section says that its numbers are
/// not reliable either.
fn prediction_section(
    a: &Analysis,
    p: &crate::sensitivity::predict::Prediction,
    consistent: bool,
    consistency_note: &str,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n## First-order prediction for model `{}`\n\nΣ (dm/dp) Δp over the {} parameters that differ (largest relative change {:.1} %){}.\n",
        p.model,
        p.changes.len(),
        100.0 * p.largest_relative_change,
        if p.one_sided {
            "; some change goes the way its derivative is one-sided (a kink is possible)"
        } else {
            ""
        }
    );
    if !consistent {
        let _ = writeln!(
            s,
            "**Not reliable:** the derivatives behind this prediction failed the envelope check ({consistency_note}).\n"
        );
    }
    let _ = writeln!(
        s,
        "| outcome | at this optimum | predicted change | predicted |\n|---|---|---|---|"
    );
    for (i, (o, v)) in a.outcomes.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {:.6} {u} | {:+.6} {u} ({:+.2} %) | {:.6} {u} |",
            o.name(),
            v,
            p.predicted_change[i],
            100.0 * p.predicted_change[i] / v,
            v + p.predicted_change[i],
            u = o.unit()
        );
    }
    if !p.changes.is_empty() {
        let _ = writeln!(
            s,
            "\nThe changes, largest contribution to {} first:\n\n| parameter | this model | {} | contribution to {} | validity |\n|---|---|---|---|---|",
            a.outcomes[0].0.name(),
            p.model,
            a.outcomes[0].0.name()
        );
        for c in &p.changes {
            let _ = writeln!(
                s,
                "| {} | {:.6} {u} | {:.6} {u} | {:+.4e} | {} |",
                c.parameter,
                c.this,
                c.other,
                c.contributions[0],
                c.validity,
                u = c.unit
            );
        }
    }
    if p.not_represented.is_empty() {
        let _ = writeln!(
            s,
            "\nEvery difference between the two models is a parameter change above."
        );
    } else {
        let _ = writeln!(
            s,
            "\n**Not represented** (the prediction leaves these differences out):\n"
        );
        for n in &p.not_represented {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn print_top(a: &Analysis, reported: &[usize], n: usize) {
    for (i, (o, v)) in a.outcomes.iter().enumerate() {
        println!("{} = {:.6} {}: largest elasticities", o.name(), v, o.unit());
        for k in ranked(a, reported, i).into_iter().take(n) {
            let p = &a.parameters[k];
            let mut note = if p.validity == Validity::Both {
                String::new()
            } else {
                format!("  ({})", p.validity.name())
            };
            if let Some(r) = &p.radius {
                note.push_str(&format!(
                    "  [first-order active-set radius {}]",
                    radius_text(r)
                ));
            }
            println!(
                "  {:<28} {:>+10.4}   dm/dp = {:+.4e} {}/{}{}",
                p.name,
                a.elasticity(k, i),
                p.derivatives[i],
                o.unit(),
                p.unit,
                note
            );
        }
    }
}

/// `−a % / +b %`: the relative change of p each way before a bound changes activity.
fn radius_text(r: &crate::sensitivity::Radius) -> String {
    let pct = |v: f64| {
        if v.is_finite() {
            format!("{:.3} %", 100.0 * v)
        } else {
            "∞".to_string()
        }
    };
    format!("−{} / +{}", pct(r.decrease.0), pct(r.increase.0))
}

/// One sentence on which KKT system gave the derivatives and how the other compares
/// (module docs of `pedalopt::sensitivity`, steps 2 and 2b).
fn method_text(a: &Analysis) -> String {
    use crate::sensitivity::Method;
    let what = match a.method {
        Method::Barrier => {
            "derivatives of Ipopt's barrier problem at its final iterate (every bound with its barrier term, no active set)"
        }
        _ => "derivatives at the active set's KKT point",
    };
    let check = match &a.cross_check {
        None => String::new(),
        Some(c) => match &c.outcome {
            Ok((_, p, _)) if p.is_empty() => format!(
                "; the {} method's derivatives: no pair with an elasticity above 1e-6 to compare",
                c.method.name()
            ),
            Ok((d, p, o)) => format!(
                "; the {} method's derivatives differ from these by at most {:.2} % ({p}, {o})",
                c.method.name(),
                100.0 * d
            ),
            Err(why) => format!("; the {} method failed: {why}", c.method.name()),
        },
    };
    let why = match a.cross_check.as_ref().and_then(|c| c.passed_over.as_ref()) {
        Some(reason) => format!(", chosen over the active set's because {reason}"),
        None => String::new(),
    };
    format!("{what}{why}{check}")
}

/// One sentence on the polish of Ipopt's iterate (module docs of `pedalopt::sensitivity`,
/// step 2a).
fn polish_text(p: &Result<crate::sensitivity::Polish, String>) -> String {
    match p {
        Ok(p) => format!(
            "polished onto the active set: KKT residual {:.1e} → {:.1e} in {} step{} ({} refactorisation{} of K), largest scaled change of a variable {:.1e}",
            p.residual_before,
            p.residual_after,
            p.steps,
            if p.steps == 1 { "" } else { "s" },
            p.refactorisations,
            if p.refactorisations == 1 { "" } else { "s" },
            p.largest_change
        ),
        Err(why) => format!("not polished ({why}): the derivatives are taken at Ipopt's iterate"),
    }
}

#[cfg(test)]
mod tests {
    use super::group_by_point;

    #[test]
    fn bound_names_group_into_point_ranges() {
        let names = [
            "excitation[RECT_r] at point 3 (lower bound)",
            "excitation[RECT_r] at point 1 (lower bound)",
            "excitation[GAST_l] at point 7 (lower bound)",
            "excitation[RECT_r] at point 2 (lower bound)",
            "excitation[RECT_r] at point 9 (lower bound)",
            "mean power (upper bound)",
        ];
        assert_eq!(
            group_by_point(names.into_iter()),
            "excitation[RECT_r] (lower bound) at 4 points: 1–3, 9; excitation[GAST_l] (lower bound) at 1 point: 7; mean power (upper bound)"
        );
    }
}
