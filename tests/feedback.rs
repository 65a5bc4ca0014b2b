//! Feedback on long work when stderr is not a terminal (as in batch jobs and logs): solve
//! prints a progress line every 10 iterations, anneal says that the budget is per run with
//! the total evaluations and an estimated time, split-model prints its stages and writes its
//! report to a file instead of stdout.

mod support;

use std::path::PathBuf;
use std::process::Command;
use support::scratch::Scratch;

const BIN: &str = env!("CARGO_BIN_EXE_pedalopt");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(args: &[&str]) -> (i32, String, String) {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn solve_prints_progress_lines_without_a_terminal() {
    let dir = Scratch::new("feedback-solve");
    let out = dir.join("s");
    let (code, _, err) = run(&[
        "solve",
        "models/standard.toml",
        "--criterion",
        "ACT",
        "--nodes",
        "4",
        "--max-iter",
        "12",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with('[') && l.contains("iteration"))
        .collect();
    assert!(!lines.is_empty(), "no progress lines in:\n{err}");
    // --quiet silences them.
    let (_, _, err) = run(&[
        "solve",
        "models/standard.toml",
        "--criterion",
        "ACT",
        "--nodes",
        "4",
        "--max-iter",
        "12",
        "--quiet",
        "--force",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!err.lines().any(|l| l.starts_with('[')), "{err}");
}

#[test]
fn anneal_states_the_budget_per_run_and_in_total() {
    let dir = Scratch::new("feedback-anneal");
    let config = dir.join("shooting.toml");
    std::fs::write(
        &config,
        "format_version = 1\n[shooting]\nrevolutions = 1\nsamples_per_revolution = 36\n[shooting.multi_start]\nruns_per_start = 1\nrefine_runs = 1\n[shooting.starts]\ncount = 2\n",
    )
    .unwrap();
    let (code, _, err) = run(&[
        "anneal",
        "models/standard.toml",
        "--criterion",
        "ACT",
        "--seed",
        "2",
        "--budget",
        "2",
        "--threads",
        "1",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.join("a").to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    // 2 starts × 1 run + 1 refine run = 3 runs of 2 evaluations.
    assert!(err.contains("= 3 runs") && err.contains("PER RUN"), "{err}");
    assert!(
        err.contains("in total 6 evaluations") && err.contains("estimated time"),
        "{err}"
    );
}

#[test]
fn split_model_prints_stages_and_writes_its_report_to_a_file() {
    let dir = Scratch::new("feedback-split");
    let out = dir.join("x.toml");
    let (code, stdout, err) = run(&[
        "split-model",
        "models/standard.toml",
        "--muscle",
        "RECT",
        "--starts",
        "1",
        "--step",
        "15",
        "--no-curves-comparison",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{err}");
    assert!(
        err.contains("split-model: fitting") && err.contains("split-model: done"),
        "{err}"
    );
    let report = std::fs::read_to_string(dir.join("x.fit.md")).unwrap();
    assert!(report.contains("check-model"), "the report is in the file");
    assert!(
        !stdout.contains("check-model") && stdout.lines().count() <= 2,
        "stdout is a short summary, not the report:\n{stdout}"
    );
    assert!(stdout.contains("x.fit.md"));
}
