//! `pedalopt study one --jobs 2` (each collocation solve in a worker process) writes the same
//! solutions and the same report as `--jobs 1` (every solve in the study's own process), apart
//! from the measured times.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use support::scratch::Scratch;

fn study(jobs: &str, out: &Path) {
    let _ = std::fs::remove_dir_all(out);
    let run = Command::new(env!("CARGO_BIN_EXE_pedalopt"))
        .args(["study", "one", "--nodes", "6", "--anneal-evaluations", "0"])
        .args(["--jobs", jobs, "--out"])
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "--jobs {jobs}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
}

/// The report without what is measured rather than computed: the study's wall time and the
/// seconds column of the convergence table.
fn report_without_times(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let name = dir.display().to_string();
    text.lines()
        .filter(|l| !l.starts_with("Produced by"))
        .map(|l| {
            let l = l.replace(&name, "OUT");
            if l.contains("| Solve_") {
                let mut cells: Vec<&str> = l.split('|').collect();
                assert!(cells.len() > 4, "convergence row {l}");
                cells[4] = " (time) ";
                cells.join("|")
            } else {
                l
            }
        })
        .collect()
}

#[test]
fn worker_processes_give_the_serial_study() {
    let base = Scratch::absent("study-jobs");
    let serial: PathBuf = base.join("serial");
    let parallel: PathBuf = base.join("parallel");
    study("1", &serial);
    study("2", &parallel);
    let mut solved = 0;
    for entry in std::fs::read_dir(&serial).unwrap() {
        let entry = entry.unwrap();
        let solution = entry.path().join("solution.json");
        if !solution.exists() {
            continue;
        }
        let other = parallel.join(entry.file_name()).join("solution.json");
        assert!(
            std::fs::read(&solution).unwrap() == std::fs::read(&other).unwrap(),
            "{} differs from {}",
            solution.display(),
            other.display()
        );
        solved += 1;
    }
    assert_eq!(solved, 10, "every criterion of Study One has a solution");
    assert_eq!(
        report_without_times(&serial),
        report_without_times(&parallel)
    );
    for chart in ["activations.svg", "excitation_timing.svg"] {
        assert!(
            std::fs::read(serial.join(chart)).unwrap()
                == std::fs::read(parallel.join(chart)).unwrap(),
            "{chart} differs"
        );
    }
    // A bad --jobs is refused by name.
    let bad = Command::new(env!("CARGO_BIN_EXE_pedalopt"))
        .args(["study", "one", "--jobs", "0", "--out"])
        .arg(base.join("bad"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--jobs"));
    assert!(!base.join("bad").exists());
}
