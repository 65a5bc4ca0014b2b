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
    /// Study one: the model. Study two: the base model, whose three 10-muscle designs are
    /// the files `<stem>_rect10.toml`, `<stem>_hams10.toml` and `<stem>_gast10.toml` beside it
    /// (`pedalopt split-model` writes them; the shipped standard model's are `rect10.toml`,
    /// `hams10.toml`, `gast10.toml`). Default: the shipped models/standard.toml.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Annealing evaluations per run of the seed's multi-start protocol (0 skips it). Study
    /// one: the ACT10 cross-check (default 150). Study two: the annealing arm's starting
    /// budget on every model with two seeds, doubled until they agree within 1 % (default 0:
    /// not run).
    #[arg(long)]
    pub anneal_evaluations: Option<u64>,
    /// Study two: the largest annealing budget per run the arm may double to (default 4 ×
    /// --anneal-evaluations).
    #[arg(long)]
    pub anneal_max_evaluations: Option<u64>,
    /// Study two: the annealing arm's two seeds (default 1,2).
    #[arg(long, value_delimiter = ',')]
    pub anneal_seeds: Option<Vec<u64>>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Study two: folder with standard.toml, rect10.toml, hams10.toml, gast10.toml (instead
    /// of --model).
    #[arg(long, conflicts_with = "model")]
    pub models_dir: Option<PathBuf>,
    /// Replace an existing study directory --out.
    #[arg(long)]
    pub force: bool,
    /// Collocation solves at once, each in its own worker process (default: the number of
    /// cores; 1 solves them one after the other in this process). The results are the same
    /// either way.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Study one: a criterion TOML file (docs/CRITERIA.md) solved, scored and ranked beside
    /// the built-in criteria; repeatable.
    #[arg(long)]
    pub criterion: Vec<PathBuf>,
    /// Study one: solve only the --criterion files; copy the built-in criteria's results
    /// from the study in --reuse (default: --out itself, which is then updated), refused
    /// unless that study was made with the same model, mesh and settings.
    #[arg(long)]
    pub only: bool,
    /// Study one, with --only: the stored study to take the built-in criteria's results from.
    #[arg(long, requires = "only")]
    pub reuse: Option<PathBuf>,
    /// Starts per criterion (study one, default 1: the default guess; more: also other
    /// criteria's optima and perturbed default guesses, seeded by --seed; the report lists
    /// their spread and flags criteria with several local optima) or per model (study two,
    /// default 5: the default guess, the model's TRACKING optimum, perturbed default guesses;
    /// a difference between models smaller than twice their spreads is reported as not
    /// detectable).
    #[arg(long)]
    pub starts: Option<usize>,
    /// Study two: a finished Study Two (e.g. of another base model) whose ACT10 verdicts the
    /// report sets beside this study's, design by design.
    #[arg(long)]
    pub compare_with: Option<PathBuf>,
    /// Study two: criteria solved beside ACT10 on every model for their metabolic comparison,
    /// comma-separated built-in names (e.g. STRESS10,ENERGY, the default; ACT3, FDOT,
    /// SMOOTH-ENERGY, ...), or `none`.
    #[arg(long)]
    pub other_criteria: Option<String>,
    /// Study one: Ipopt's iteration limit of the --criterion solves (the built-in criteria
    /// always use 3000).
    #[arg(long, default_value_t = crate::studies::report::STUDY_MAX_ITER)]
    pub criterion_max_iter: u32,
    /// Study one: scan a parameter of a --criterion file's term, TERM.PARAM=V1,V2,... (TERM
    /// a term kind or its 1-based position; PARAM exponent, weight or reference_moment), e.g.
    /// stress.exponent=2,3,5,10; each point solved from its neighbour's optimum and reported
    /// as curves of RMSD and metabolic power (an exponent keeps the term's normalisation,
    /// weight × 0.3^(p0 − p)); repeatable.
    #[arg(long)]
    pub scan: Vec<crate::studies::scan::ScanSpec>,
    /// Study one: solve with the solver settings of pedalopt before 2026-12-15 (tolerance
    /// 1e-6, MUMPS AMF ordering, one cold solve per criterion on the final mesh, no mesh
    /// sequence), to measure today's speed-up side by side (with --jobs 1 for the serial
    /// study of then). The results differ from today's in the last digits or, where a
    /// criterion has several local optima, in the optimum found.
    #[arg(long)]
    pub legacy_solver: bool,
}

/// `pedalopt study-worker` (hidden): one collocation solve of a study, run by the study in a
/// process of its own (`studies::report::run_jobs`).
#[derive(clap::Args, Debug)]
pub struct StudyWorkerArgs {
    #[arg(long)]
    pub model: PathBuf,
    /// Preset criterion name (the label, with --criterion-file).
    #[arg(long)]
    pub criterion: String,
    #[arg(long)]
    pub exponent: Option<f64>,
    /// A criterion TOML file solved instead of the preset.
    #[arg(long)]
    pub criterion_file: Option<PathBuf>,
    #[arg(long)]
    pub nodes: usize,
    #[arg(long, default_value_t = crate::studies::report::STUDY_MAX_ITER)]
    pub max_iter: u32,
    /// Start from the solution in this result directory (one cold solve on the final mesh).
    #[arg(long)]
    pub guess: Option<PathBuf>,
    /// Start from the default guess perturbed with this seed (with --perturb-scale).
    #[arg(long, requires = "perturb_scale", conflicts_with = "guess")]
    pub perturb_seed: Option<u64>,
    #[arg(long, requires = "perturb_seed")]
    pub perturb_scale: Option<f64>,
    /// Result directory (inside the study's temporary directory).
    #[arg(long)]
    pub out: PathBuf,
    /// The solver settings of before 2026-12-15 (`study one --legacy-solver`).
    #[arg(long)]
    pub legacy_solver: bool,
}

pub fn run_worker(args: &StudyWorkerArgs) -> Result<i32, String> {
    use crate::studies::report::{JobGuess, SolveJob};
    let guess = match (&args.guess, args.perturb_seed, args.perturb_scale) {
        (Some(dir), _, _) => JobGuess::Solution(dir.clone()),
        (None, Some(seed), Some(scale)) => JobGuess::Perturbed { seed, scale },
        _ => JobGuess::Default,
    };
    crate::studies::report::solve_job(&SolveJob {
        label: args.criterion.clone(),
        model: args.model.clone(),
        criterion: args.criterion.clone(),
        exponent: args.exponent,
        criterion_file: args.criterion_file.clone(),
        intervals: args.nodes,
        dir: args.out.clone(),
        guess,
        max_iter: args.max_iter,
        legacy_solver: args.legacy_solver,
    })?;
    Ok(0)
}

/// Study Two's annealing arm from `--anneal-evaluations` (0 or absent: none),
/// `--anneal-max-evaluations` (default 4 × the start, at least the start) and `--anneal-seeds`.
pub fn anneal_arm(args: &StudyArgs) -> Result<Option<study_two::AnnealArm>, String> {
    let evaluations = args.anneal_evaluations.unwrap_or(0);
    if evaluations == 0 {
        if args.anneal_max_evaluations.is_some() || args.anneal_seeds.is_some() {
            return Err(
                "--anneal-max-evaluations and --anneal-seeds need --anneal-evaluations N (N ≥ 1)"
                    .into(),
            );
        }
        return Ok(None);
    }
    let max_evaluations = args
        .anneal_max_evaluations
        .unwrap_or(evaluations.saturating_mul(4));
    if max_evaluations < evaluations {
        return Err(format!(
            "--anneal-max-evaluations {max_evaluations} is below --anneal-evaluations {evaluations}"
        ));
    }
    let seeds = match args.anneal_seeds.as_deref() {
        None => [1, 2],
        Some([a, b]) if a != b => [*a, *b],
        Some([a, _]) => {
            return Err(format!("--anneal-seeds {a},{a}: give two different seeds"));
        }
        Some(other) => {
            return Err(format!(
                "--anneal-seeds: give two seeds, not {}",
                other.len()
            ));
        }
    };
    Ok(Some(study_two::AnnealArm {
        evaluations,
        max_evaluations,
        seeds,
    }))
}

/// Study Two's other criteria from `--other-criteria` (default STRESS10 and ENERGY): each a
/// built-in name, STRESS and ACT with their exponent appended (`STRESS10`, `ACT3`); `none`
/// for none.
pub fn other_criteria(list: Option<&str>) -> Result<Vec<(String, Option<f64>, String)>, String> {
    let Some(list) = list else {
        return Ok(study_two::default_other_criteria());
    };
    if list.trim() == "none" {
        return Ok(Vec::new());
    }
    let mut out: Vec<(String, Option<f64>, String)> = Vec::new();
    for name in list.split(',').map(str::trim) {
        let parsed = super::compare::preset_from_label(name)
            // Names as the study labels them: upper case, STRESS and ACT with their exponent.
            .filter(|(preset, exponent)| {
                name == name.to_uppercase()
                    && (exponent.is_some() || !matches!(preset.as_str(), "STRESS" | "ACT"))
                    && crate::criteria::CriterionConfig::preset(preset, *exponent).is_ok()
            })
            .ok_or_else(|| {
                format!(
                    "--other-criteria: unknown criterion {name:?} (built-in names: STRESS<p>, ACT<p>, TRACKING, ENERGY, SMOOTH-ENERGY, FDOT; or none)"
                )
            })?;
        if name == "ACT10" {
            return Err("--other-criteria: ACT10 is the study's own criterion".into());
        }
        if out.iter().any(|c| c.2 == name) {
            return Err(format!("--other-criteria: {name} is listed twice"));
        }
        out.push((parsed.0, parsed.1, name.to_string()));
    }
    Ok(out)
}

/// Study Two's four models for the base model `base` = `<dir>/<stem>.toml`, labelled by their
/// role (`standard` for the base, then `rect10`, `hams10`, `gast10`): the designs
/// `<dir>/<stem>_<design>.toml`, or, for a base whose stem is `standard` (the shipped model),
/// `<dir>/<design>.toml`. A missing design is an error that names the file and the command
/// that makes it.
pub fn study_two_models(base: &std::path::Path) -> Result<Vec<(String, PathBuf)>, String> {
    let dir = base.parent().unwrap_or(std::path::Path::new(""));
    let stem = base
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or_else(|| format!("--model {}: not a model file name", base.display()))?;
    if !base.is_file() {
        return Err(format!("--model {}: no such file", base.display()));
    }
    let mut models = vec![("standard".to_string(), base.to_path_buf())];
    for (design, muscle) in [("rect10", "RECT"), ("hams10", "HAMS"), ("gast10", "GAST")] {
        let own = dir.join(format!("{stem}_{design}.toml"));
        let path = if own.is_file() {
            own
        } else if stem == "standard" && dir.join(format!("{design}.toml")).is_file() {
            dir.join(format!("{design}.toml"))
        } else {
            return Err(format!(
                "--model {}: its {design} design {} does not exist; make it with `pedalopt \
                 split-model {} --muscle {muscle} --out {} --name {stem}_{design}`",
                base.display(),
                own.display(),
                base.display(),
                own.display()
            ));
        };
        models.push((design.to_string(), path));
    }
    Ok(models)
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
    if args.criterion_max_iter == 0 {
        return Err("--criterion-max-iter must be at least 1".into());
    }
    match args.which.as_str() {
        "one" => {
            if args.other_criteria.is_some()
                || args.models_dir.is_some()
                || args.compare_with.is_some()
                || args.anneal_max_evaluations.is_some()
                || args.anneal_seeds.is_some()
            {
                return Err(
                    "--other-criteria, --models-dir, --compare-with, --anneal-max-evaluations and --anneal-seeds apply to study two only"
                        .into(),
                );
            }
            let model = match &args.model {
                Some(m) => m.clone(),
                None => crate::paths::shipped("models/standard.toml", "--model")?,
            };
            Ok(study_one::run(&study_one::StudyOneOptions {
                model,
                out: args.out.clone(),
                nodes: args.nodes,
                anneal_evaluations: args.anneal_evaluations.unwrap_or(150),
                seed: args.seed,
                force: args.force,
                workers,
                criteria: args.criterion.clone(),
                only: args.only,
                reuse: args.reuse.clone(),
                starts: args.starts.unwrap_or(1),
                criterion_max_iter: args.criterion_max_iter,
                scans: args.scan.clone(),
                legacy_solver: args.legacy_solver,
            })?)
        }
        "two" => {
            if !args.criterion.is_empty()
                || !args.scan.is_empty()
                || args.only
                || args.criterion_max_iter != crate::studies::report::STUDY_MAX_ITER
                || args.legacy_solver
            {
                return Err("--criterion, --scan, --only, --reuse, --criterion-max-iter and --legacy-solver apply to study one only".into());
            }
            let models = match (&args.models_dir, &args.model) {
                (Some(dir), _) => ["standard", "rect10", "hams10", "gast10"]
                    .iter()
                    .map(|n| (n.to_string(), dir.join(format!("{n}.toml"))))
                    .collect(),
                (None, Some(base)) => study_two_models(base)?,
                (None, None) => {
                    study_two_models(&crate::paths::shipped("models/standard.toml", "--model")?)?
                }
            };
            Ok(study_two::run(&study_two::StudyTwoOptions {
                models,
                out: args.out.clone(),
                nodes: args.nodes,
                force: args.force,
                workers,
                starts: args.starts.unwrap_or(study_two::DEFAULT_STARTS),
                seed: args.seed,
                other_criteria: other_criteria(args.other_criteria.as_deref())?,
                compare_with: args.compare_with.clone(),
                anneal: anneal_arm(args)?,
            })?)
        }
        other => Err(format!("unknown study {other:?} (one or two)")),
    }
}

#[cfg(test)]
mod tests {
    use super::study_two_models;

    #[test]
    fn the_annealing_arm_options_are_checked() {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            study: super::StudyArgs,
        }
        let arm = |line: &str| {
            let cli = Cli::try_parse_from(format!("study two --out x {line}").split_whitespace())
                .unwrap();
            super::anneal_arm(&cli.study)
        };
        assert_eq!(arm("").unwrap(), None);
        assert_eq!(arm("--anneal-evaluations 0").unwrap(), None);
        let a = arm("--anneal-evaluations 100").unwrap().unwrap();
        assert_eq!(
            (a.evaluations, a.max_evaluations, a.seeds),
            (100, 400, [1, 2])
        );
        let a = arm("--anneal-evaluations 50 --anneal-max-evaluations 50 --anneal-seeds 7,9")
            .unwrap()
            .unwrap();
        assert_eq!((a.max_evaluations, a.seeds), (50, [7, 9]));
        let e = arm("--anneal-evaluations 50 --anneal-seeds 3,3").unwrap_err();
        assert!(e.contains("two different seeds"), "{e}");
        let e = arm("--anneal-evaluations 50 --anneal-max-evaluations 10").unwrap_err();
        assert!(e.contains("below"), "{e}");
        let e = arm("--anneal-evaluations 5 --anneal-seeds 1,2,3").unwrap_err();
        assert!(e.contains("give two seeds, not 3"), "{e}");
        let e = arm("--anneal-seeds 1,2").unwrap_err();
        assert!(e.contains("need --anneal-evaluations"), "{e}");
    }

    #[test]
    fn other_criteria_are_parsed_and_bad_names_refused() {
        use super::other_criteria;
        let d = other_criteria(None).unwrap();
        assert_eq!(
            d.iter().map(|c| c.2.as_str()).collect::<Vec<_>>(),
            ["STRESS10", "ENERGY"]
        );
        assert_eq!(d[0].0, "STRESS");
        assert_eq!(d[0].1, Some(10.0));
        assert!(other_criteria(Some("none")).unwrap().is_empty());
        let c = other_criteria(Some("ACT3, FDOT")).unwrap();
        assert_eq!(c[0], ("ACT".to_string(), Some(3.0), "ACT3".to_string()));
        assert_eq!(c[1], ("FDOT".to_string(), None, "FDOT".to_string()));
        for bad in ["MAGIC", "STRESSx", "ACT-1", "ACT10", "ENERGY,ENERGY", ""] {
            let e = other_criteria(Some(bad)).unwrap_err();
            assert!(e.starts_with("--other-criteria"), "{bad}: {e}");
        }
    }

    #[test]
    fn study_two_finds_each_base_models_designs_beside_it() {
        let root = crate::paths::crate_root();
        let names = |base: &str| -> Vec<(String, String)> {
            study_two_models(&root.join(base))
                .unwrap()
                .into_iter()
                .map(|(l, p)| (l, p.file_name().unwrap().to_string_lossy().into()))
                .collect()
        };
        let pair = |l: &str, f: &str| (l.to_string(), f.to_string());
        assert_eq!(
            names("models/standard.toml"),
            [
                pair("standard", "standard.toml"),
                pair("rect10", "rect10.toml"),
                pair("hams10", "hams10.toml"),
                pair("gast10", "gast10.toml")
            ]
        );
        assert_eq!(
            names("models/park2022.toml"),
            [
                pair("standard", "park2022.toml"),
                pair("rect10", "park2022_rect10.toml"),
                pair("hams10", "park2022_hams10.toml"),
                pair("gast10", "park2022_gast10.toml")
            ]
        );
        // A base without designs: the error names the missing file and the command.
        let dir = crate::test_scratch::Scratch::new("study-two-models");
        let base = dir.join("mine.toml");
        std::fs::copy(root.join("models/standard.toml"), &base).unwrap();
        let e = study_two_models(&base).unwrap_err();
        assert!(
            e.contains("mine_rect10.toml")
                && e.contains("pedalopt split-model")
                && e.contains("--muscle RECT"),
            "{e}"
        );
        let e = study_two_models(&dir.join("absent.toml")).unwrap_err();
        assert!(e.contains("no such file"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
