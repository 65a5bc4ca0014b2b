//! `pedalopt sweep PLAN --out DIR` (local pool or `--slurm`), `pedalopt sweep run-one` (one
//! job: what each worker and each Slurm array task runs) and `pedalopt sweep collect DIR`.
//! The plan, the directory and the rules: [`crate::sweep`].

use crate::sweep::collect::collect;
use crate::sweep::plan::Plan;
use crate::sweep::run::{RunOne, SweepDir, run_local, run_one};
use crate::sweep::slurm::{SlurmOptions, jobs_to_submit, submit, write_script};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// The sweep plan (TOML; see docs/SWEEPS.md and examples/sweeps/).
    #[arg(required = true)]
    pub plan: Option<PathBuf>,
    /// The sweep directory. A rerun with the same plan resumes: finished jobs (verified by
    /// their hashes) are kept, the rest are solved.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Worker processes at once (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Discard a sweep of another plan in --out and start afresh.
    #[arg(long)]
    pub force: bool,
    /// Write a Slurm job-array script (DIR/slurm/sweep.sbatch) instead of solving here.
    #[arg(long, conflicts_with = "jobs")]
    pub slurm: bool,
    /// With --slurm: the partition.
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// With --slurm: the time limit per task (Slurm syntax, e.g. 00:30:00).
    #[arg(long, requires = "slurm")]
    pub time: Option<String>,
    /// With --slurm: cores per task (a solve uses one).
    #[arg(long, requires = "slurm", default_value_t = 1)]
    pub cpus_per_task: u32,
    /// With --slurm: submit the script with sbatch and print the job id.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// No line per finished job.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(clap::Subcommand, Debug)]
pub enum SweepAction {
    /// Solve one job of a planned sweep (what the local workers and each Slurm array task
    /// run); a job that is already done is skipped.
    RunOne(RunOneArgs),
    /// Write DIR/results.csv, DIR/summary.md and DIR/figures/ from the jobs finished so far,
    /// and print how many are pending, running, failed and done.
    Collect(CollectArgs),
}

#[derive(clap::Args, Debug)]
pub struct RunOneArgs {
    /// The plan the sweep was made with (DIR/plan.toml is its copy).
    pub plan: PathBuf,
    /// The job's index in the plan (0-based; Slurm's $SLURM_ARRAY_TASK_ID).
    #[arg(long)]
    pub job: usize,
    /// The sweep directory.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct CollectArgs {
    /// The sweep directory.
    pub dir: PathBuf,
}

pub fn run(args: &SweepArgs) -> Result<i32, String> {
    match &args.action {
        Some(SweepAction::RunOne(a)) => return run_one_command(a),
        Some(SweepAction::Collect(a)) => return collect_command(a),
        None => {}
    }
    let (Some(plan_path), Some(out)) = (&args.plan, &args.out) else {
        return Err("give the plan file and --out DIR".into());
    };
    if args.jobs == Some(0) {
        return Err("--jobs 0: give at least 1".into());
    }
    let plan = Plan::load(plan_path).map_err(|e| e.to_string())?;
    let sweep = SweepDir::prepare(&plan, out, args.force).map_err(|e| e.to_string())?;
    let program = std::env::current_exe()
        .map_err(|e| format!("cannot locate the pedalopt executable: {e}"))?;
    if args.slurm {
        let indices = jobs_to_submit(&sweep).map_err(|e| e.to_string())?;
        if indices.is_empty() {
            println!(
                "all {} jobs of {} are done; nothing to submit",
                sweep.record.jobs.len(),
                sweep.dir.display()
            );
            return Ok(0);
        }
        let options = SlurmOptions {
            partition: args.partition.clone(),
            time: args.time.clone(),
            cpus_per_task: args.cpus_per_task,
        };
        let script =
            write_script(&sweep, &program, &indices, &options).map_err(|e| e.to_string())?;
        println!(
            "wrote {} ({} of {} jobs in the array)",
            script.display(),
            indices.len(),
            sweep.record.jobs.len()
        );
        if args.submit {
            let id = submit(&sweep, &script, &indices).map_err(|e| e.to_string())?;
            println!("submitted job array {id}");
            println!("progress: pedalopt sweep collect {}", sweep.dir.display());
        } else {
            println!("submit it with: sbatch {}", script.display());
        }
        return Ok(0);
    }
    let at_once = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let started = std::time::Instant::now();
    let tally = run_local(&sweep, &program, at_once, args.quiet).map_err(|e| e.to_string())?;
    let wall = started.elapsed().as_secs_f64();
    let collected = collect(&sweep).map_err(|e| e.to_string())?;
    println!(
        "sweep {}: {} jobs; {} already done, {} solved now ({} converged, {} unconverged, {} failed) in {:.1} s wall with {} at once",
        sweep.record.plan.name,
        sweep.record.jobs.len(),
        tally.skipped,
        tally.converged + tally.unconverged + tally.failed,
        tally.converged,
        tally.unconverged,
        tally.failed,
        wall,
        at_once
    );
    for f in &collected.files {
        println!("wrote {}", f.display());
    }
    let all_converged = collected.rows.iter().all(|r| r.status == "converged");
    Ok(if all_converged { 0 } else { 1 })
}

fn run_one_command(a: &RunOneArgs) -> Result<i32, String> {
    // The plan is identified by its text (its hash); the job runs from the plan as resolved
    // when the sweep was planned (sweep.json), so the copy DIR/plan.toml, whose relative
    // paths do not resolve from DIR, is as good as the original.
    let sweep = SweepDir::open(&a.out).map_err(|e| e.to_string())?;
    sweep.check_plan_file(&a.plan).map_err(|e| e.to_string())?;
    let job = sweep.job(a.job).map_err(|e| e.to_string())?.id.clone();
    match run_one(&sweep, a.job).map_err(|e| e.to_string())? {
        RunOne::Skipped => {
            eprintln!("job {} ({job}) is done already; skipped", a.job);
            Ok(0)
        }
        RunOne::Solved { converged: true } => {
            eprintln!("job {} ({job}) converged", a.job);
            Ok(0)
        }
        RunOne::Solved { converged: false } => {
            eprintln!(
                "job {} ({job}) did not converge (its result is kept)",
                a.job
            );
            Ok(1)
        }
        RunOne::Failed(e) => {
            eprintln!("job {} ({job}) failed: {e}", a.job);
            Ok(1)
        }
    }
}

fn collect_command(a: &CollectArgs) -> Result<i32, String> {
    let sweep = SweepDir::open(&a.dir).map_err(|e| e.to_string())?;
    let collected = collect(&sweep).map_err(|e| e.to_string())?;
    let counts = crate::sweep::collect::counts(&collected.rows);
    println!(
        "sweep {}: {} jobs: {}",
        sweep.record.plan.name,
        collected.rows.len(),
        counts
            .iter()
            .map(|(s, n)| format!("{n} {s}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for f in &collected.files {
        println!("wrote {}", f.display());
    }
    Ok(0)
}
