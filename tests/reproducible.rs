//! Repeated solves are bit-identical with the default solver settings (SCOTCH ordering,
//! single-threaded: `pedalopt::solver::process`), in one process and across processes.

use pedalopt::commands::solve::default_ipopt;
use pedalopt::criteria::CriterionConfig;
use pedalopt::solve::{GuessSource, SolveSettings, solve};
use pedalopt::system::System;
use pedalopt::transcription::Scheme;

mod common;

use common::scratch::Scratch;

fn system() -> System {
    common::standard_system()
}

fn solve_once(sys: &System, criterion: &str, intervals: usize) -> (Vec<f64>, usize) {
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let settings = SolveSettings {
        criterion: CriterionConfig::preset(criterion, None).unwrap(),
        intervals,
        scheme: Scheme::HermiteSimpson,
        guess: GuessSource::Default,
        ipopt: default_ipopt(1e-6, 3000),
        mesh_sequence: Vec::new(),
    };
    let out = solve(sys, &settings, &reference, None).unwrap();
    assert!(
        out.report.is_success(),
        "{criterion}: {}",
        out.report.status
    );
    (out.report.x, out.report.iterations)
}

#[test]
fn default_settings_use_scotch() {
    let s = default_ipopt(1e-6, 100);
    assert!(
        s.extra_options
            .iter()
            .any(|(n, v)| n == "mumps_pivot_order" && *v == pedalopt::solver::IpoptOption::Int(3)),
        "{:?}",
        s.extra_options
    );
}

#[test]
fn repeated_solves_are_bit_identical() {
    let sys = system();
    for (criterion, n) in [("ACT", 20), ("ENERGY", 16)] {
        let (x1, it1) = solve_once(&sys, criterion, n);
        let (x2, it2) = solve_once(&sys, criterion, n);
        assert_eq!(it1, it2, "{criterion}: iterations differ");
        let differing = x1
            .iter()
            .zip(&x2)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(
            differing,
            0,
            "{criterion}: {differing} of {} values differ",
            x1.len()
        );
    }
    assert_eq!(
        std::env::var(pedalopt::solver::process::SCOTCH_THREADS_VARIABLE).as_deref(),
        Ok("1")
    );
}

#[test]
fn solves_in_separate_processes_write_identical_solutions() {
    let exe = env!("CARGO_BIN_EXE_pedalopt");
    let dir = Scratch::absent("repro");
    let mut files = Vec::new();
    for run in 0..2 {
        let out = dir.join(format!("run{run}"));
        let status = std::process::Command::new(exe)
            .args([
                "solve",
                concat!(env!("CARGO_MANIFEST_DIR"), "/models/standard.toml"),
            ])
            .args(["--criterion", "ACT", "--nodes", "20", "--quiet", "--out"])
            .arg(&out)
            // A thread count the user might have exported: the tool must still be
            // reproducible (it sets SCOTCH to one thread itself).
            .env("SCOTCH_PTHREAD_NUMBER", "2")
            .stdout(std::process::Stdio::null())
            .status()
            .unwrap();
        assert!(status.success());
        files.push(std::fs::read(out.join("solution.json")).unwrap());
    }
    assert!(
        files[0] == files[1],
        "solution.json differs between two runs"
    );
}

#[test]
fn an_ipopt_options_file_in_the_working_directory_is_ignored() {
    // Ipopt reads `ipopt.opt` from the working directory unless told otherwise; a stray
    // file must not change a result (here it would stop the solve after one iteration).
    let exe = env!("CARGO_BIN_EXE_pedalopt");
    let dir = Scratch::new("optfile");
    std::fs::write(dir.join("ipopt.opt"), "max_iter 1\n").unwrap();
    let status = std::process::Command::new(exe)
        .current_dir(&dir)
        .args([
            "solve",
            concat!(env!("CARGO_MANIFEST_DIR"), "/models/standard.toml"),
        ])
        .args([
            "--criterion",
            "TRACKING",
            "--nodes",
            "10",
            "--no-sequence",
            "--quiet",
        ])
        .args(["--out", "result"])
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    assert!(
        status.success(),
        "the solve must converge: ipopt.opt was read"
    );
}
