//! `pedalopt study one --legacy-solver` (the solver settings of before 2026-12-15, for
//! measuring the speed-up side by side) reaches every solve, worker processes included, and
//! the study records it; Study Two refuses the option by name.

mod support;

use std::path::Path;
use std::process::Command;
use support::scratch::Scratch;

fn pedalopt(args: &[&str], out: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pedalopt"))
        .args(args)
        .arg("--out")
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every solve's summary in the study directory: (label, summary).
fn summaries(dir: &Path) -> Vec<(String, serde_json::Value)> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path().join("summary.json");
        if path.exists() && path.parent().unwrap().join("solution.json").exists() {
            let label = path.parent().unwrap().file_name().unwrap();
            found.push((label.to_string_lossy().into_owned(), json(&path)));
        }
    }
    found.sort_by(|a, b| a.0.cmp(&b.0));
    found
}

#[test]
fn legacy_solver_reaches_every_solve_and_is_recorded() {
    let base = Scratch::absent("study-legacy");
    // N = 24: today's path solves a 12-interval mesh first (default_mesh_sequence(24) = [12]),
    // so the two settings differ in the mesh stages as well as in tolerance and ordering.
    let common = [
        "study",
        "one",
        "--nodes",
        "24",
        "--anneal-evaluations",
        "0",
        "--jobs",
        "2",
    ];
    let legacy_dir = base.join("legacy");
    let mut args = common.to_vec();
    args.push("--legacy-solver");
    let run = pedalopt(&args, &legacy_dir);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let today_dir = base.join("today");
    let run = pedalopt(&common, &today_dir);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );

    let legacy = summaries(&legacy_dir);
    let today = summaries(&today_dir);
    assert!(legacy.len() >= 6, "a solve per criterion: {legacy:?}");
    assert_eq!(
        legacy.iter().map(|s| &s.0).collect::<Vec<_>>(),
        today.iter().map(|s| &s.0).collect::<Vec<_>>()
    );
    for ((label, old), (_, new)) in legacy.iter().zip(&today) {
        // AMF is MUMPS ordering 2, SCOTCH 3.
        assert_eq!(old["mumps_pivot_order"], 2, "{label}");
        assert_eq!(new["mumps_pivot_order"], 3, "{label}");
        assert_eq!(old["provenance"]["settings"]["tol"], 1e-6, "{label}");
        assert_eq!(new["provenance"]["settings"]["tol"], 1e-8, "{label}");
        let stages = |s: &serde_json::Value| s["mesh_stages"].as_array().unwrap().len();
        assert_eq!(stages(old), 1, "{label}: one cold solve on the final mesh");
        assert_eq!(stages(new), 2, "{label}: 12 then 24 intervals");
    }
    let settings = |dir: &Path| json(&dir.join("study.json"))["settings"].clone();
    let (old, new) = (settings(&legacy_dir), settings(&today_dir));
    assert_eq!(old["ordering"], "amf");
    assert_eq!(old["tol"], 1e-6);
    assert_eq!(old["mesh_sequence"], serde_json::json!([]));
    assert_eq!(new["ordering"], "scotch");
    assert_eq!(new["mesh_sequence"], serde_json::json!([12]));

    // Study Two has no legacy mode: refused by name, nothing written.
    let refused = base.join("two");
    let run = pedalopt(&["study", "two", "--legacy-solver"], &refused);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("--legacy-solver apply to study one only"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(!refused.exists());
}
