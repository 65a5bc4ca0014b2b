//! Result directories and the provenance of results, through the binary: an existing result
//! is never replaced without `--force` (or `--resume` for annealing), a result directory is
//! complete or absent, the output location is checked before any work, results record the
//! model's content hash and every reader refuses a result with another model, `compare`
//! re-simulates each side on its own model, and `split-model` never overwrites its input.
//! Solves are tiny (N = 4, a few iterations), anneals a few evaluations.

mod support;

use pedalopt::io::result_dir::{ResultDir, ResultDirError, hash_bytes};
use std::path::{Path, PathBuf};
use std::process::Command;
use support::scratch::Scratch;

const BIN: &str = env!("CARGO_BIN_EXE_pedalopt");

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Run {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Run {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(root())
        .output()
        .expect("binary runs");
    Run {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A copy of the standard model in `dir`.
fn model_copy(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::copy(root().join("models/standard.toml"), &p).unwrap();
    p
}

/// A tiny solve (N = 4, 3 iterations: finishes, unconverged, exit 1).
fn tiny_solve(model: &Path, out: &Path, extra: &[&str]) -> Run {
    let mut a = vec![
        "solve",
        s(model),
        "--criterion",
        "ACT",
        "--nodes",
        "4",
        "--max-iter",
        "3",
        "--quiet",
        "--out",
        s(out),
    ];
    a.extend_from_slice(extra);
    run(&a)
}

fn finished(r: &Run) -> bool {
    r.code == 0 || r.code == 1
}

#[test]
fn solve_refuses_an_existing_result_and_force_replaces_it() {
    let dir = Scratch::new("results-overwrite");
    let model = model_copy(&dir, "m.toml");
    let out = dir.join("s");
    let r = tiny_solve(&model, &out, &[]);
    assert!(finished(&r), "{}", r.stderr);
    let before = std::fs::read(out.join("summary.json")).unwrap();
    std::fs::write(out.join("marker"), "earlier result").unwrap();
    let r = tiny_solve(&model, &out, &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("exists") && r.stderr.contains("--force"));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    assert!(
        out.join("marker").is_file(),
        "the earlier result is untouched"
    );
    let r = tiny_solve(&model, &out, &["--force"]);
    assert!(finished(&r), "{}", r.stderr);
    assert!(
        !out.join("marker").exists(),
        "--force replaces the whole directory, nothing of the earlier result is left"
    );
    assert!(out.join("summary.json").is_file());
    // No temporary siblings are left behind.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial-") || n.contains(".old-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn result_dir_is_complete_or_absent() {
    let dir = Scratch::new("results-atomic");
    let target = dir.join("r");
    // A failure while the files are written (here: an error after the first file) leaves no
    // target directory and no temporary one.
    let write = |fail: bool| -> Result<PathBuf, String> {
        let rd = ResultDir::prepare(&target, true, "--out")?;
        std::fs::write(rd.path().join("solution.json"), "{}").unwrap();
        if fail {
            return Err("simulated failure mid-write".into());
        }
        std::fs::write(rd.path().join("summary.json"), "{}").unwrap();
        Ok(rd.commit()?)
    };
    assert!(write(true).is_err());
    assert!(!target.exists(), "no half-written result");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "no temporary left"
    );
    write(false).unwrap();
    assert!(target.join("summary.json").is_file() && target.join("solution.json").is_file());
    let count = || std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(count(), 1, "only the target");
    // A failed replacement keeps the earlier complete result as it was.
    std::fs::write(target.join("marker"), "1").unwrap();
    assert!(write(true).is_err());
    assert!(target.join("marker").is_file() && target.join("summary.json").is_file());
    // Without permission to replace, an existing result is refused before anything is created.
    let e = ResultDir::prepare(&target, false, "--out").unwrap_err();
    assert!(matches!(e, ResultDirError::Exists { .. }), "{e}");
    assert!(e.to_string().contains("exists"), "{e}");
    // A directory that is not a result is never deleted, even with --force.
    let other = dir.join("models");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("standard.toml"), "keep").unwrap();
    let e = ResultDir::prepare(&other, true, "--out").unwrap_err();
    assert!(matches!(e, ResultDirError::NotAResultDir { .. }), "{e}");
    assert!(
        e.to_string().contains("not a pedalopt result directory"),
        "{e}"
    );
    assert!(other.join("standard.toml").is_file());
    assert!(ResultDir::prepare(Path::new("."), true, "--out").is_err());
}

#[test]
fn output_location_is_checked_before_any_work() {
    let dir = Scratch::new("results-early");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a directory").unwrap();
    let bad = file.join("out");
    // solve at a size that would take many minutes: refused at once, nothing solved.
    let t = std::time::Instant::now();
    let r = run(&[
        "solve",
        "models/standard.toml",
        "--criterion",
        "ACT",
        "--nodes",
        "1500",
        "--out",
        s(&bad),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        r.stderr.contains("--out") && r.stderr.contains(s(&bad)),
        "{}",
        r.stderr
    );
    assert!(r.stdout.is_empty(), "no solve output: {}", r.stdout);
    // anneal with a budget of hours: refused at once.
    let r = run(&[
        "anneal",
        "models/standard.toml",
        "--criterion",
        "ACT",
        "--seed",
        "1",
        "--budget",
        "1000000",
        "--quiet",
        "--out",
        s(&bad),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--out"), "{}", r.stderr);
    let r = run(&[
        "simulate",
        "models/standard.toml",
        "--excitations",
        "examples/excitation_blocks.toml",
        "--revolutions",
        "150",
        "--out",
        s(&bad),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(
        t.elapsed().as_secs_f64() < 60.0,
        "the refusals came after work"
    );
}

#[test]
fn readers_refuse_a_result_of_another_model() {
    let dir = Scratch::new("results-hash");
    let model = model_copy(&dir, "m.toml");
    let out = dir.join("s");
    assert!(finished(&tiny_solve(&model, &out, &[])));
    let sol: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    let bytes = std::fs::read(&model).unwrap();
    assert_eq!(sol["provenance"]["model_hash"], hash_bytes(&bytes));
    assert!(Path::new(sol["model"].as_str().unwrap()).is_absolute());
    assert_eq!(sol["provenance"]["criterion"], "ACT10");
    // verify from another working directory finds the model by its absolute path.
    let o = Command::new(BIN)
        .args(["verify", s(&out)])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The model changes (power 250 W): every reader refuses, naming both files.
    let changed =
        String::from_utf8(bytes.clone())
            .unwrap()
            .replacen("power_w = 200", "power_w = 250", 1);
    assert_ne!(changed.as_bytes(), &bytes[..], "the edit applies");
    std::fs::write(&model, &changed).unwrap();
    let names_both = |r: &Run| {
        r.code == 2
            && r.stderr.contains("solution.json")
            && r.stderr.contains("m.toml")
            && r.stderr.contains("different contents")
    };
    let r = run(&["verify", s(&out)]);
    assert!(names_both(&r), "verify: {} {}", r.code, r.stderr);
    let other = model_copy(&dir, "other.toml");
    std::fs::write(&other, &changed).unwrap();
    let r = run(&["verify", s(&out), "--model", s(&other)]);
    assert!(
        r.code == 2 && r.stderr.contains("other.toml"),
        "{}",
        r.stderr
    );
    let r = tiny_solve(&model, &dir.join("g"), &["--guess", s(&out)]);
    assert!(names_both(&r), "guess: {} {}", r.code, r.stderr);
    assert!(!dir.join("g").exists());
    let r = run(&["compare", s(&out), s(&out), "--out", s(&dir.join("c.md"))]);
    assert!(names_both(&r), "compare: {} {}", r.code, r.stderr);
    assert!(!dir.join("c.md").exists());
    // Restored, all accept again.
    std::fs::write(&model, &bytes).unwrap();
    assert_eq!(run(&["verify", s(&out)]).code, 0);
}

#[test]
fn compare_resimulates_each_side_on_its_own_model() {
    let dir = Scratch::new("results-compare");
    let a_model = model_copy(&dir, "a.toml");
    let b_model = dir.join("b.toml");
    // b's model differs from a's in its text (so its hash), not in its dynamics: a 3-iteration
    // 4-node iterate is far from any optimum, and whether its re-simulation integrates on a
    // model with another task (e.g. 250 W) is a property of that iterate, not of `compare`.
    let text = std::fs::read_to_string(&a_model).unwrap();
    let b_text = text.replacen("description = \"", "description = \"copy b: ", 1);
    assert_ne!(b_text, text, "the edit applies");
    std::fs::write(&b_model, b_text).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    assert!(finished(&tiny_solve(&a_model, &a, &[])));
    assert!(finished(&tiny_solve(&b_model, &b, &[])));
    let md = dir.join("c.md");
    let r = run(&["compare", s(&a), s(&b), "--out", s(&md)]);
    assert!(finished(&r), "{}", r.stderr);
    assert!(r.stderr.contains("different models"), "{}", r.stderr);
    let text = std::fs::read_to_string(&md).unwrap();
    let row = text
        .lines()
        .find(|l| l.starts_with("| re-simulated on model |"))
        .expect("model row");
    assert!(
        row.contains("a.toml") && row.contains("b.toml"),
        "each side on its own model: {row}"
    );
    // --model must be the model of both sides.
    let r = run(&[
        "compare",
        s(&a),
        s(&b),
        "--model",
        s(&a_model),
        "--force",
        "--out",
        s(&md),
    ]);
    assert!(r.code == 2 && r.stderr.contains("b.toml"), "{}", r.stderr);
    // The output is not replaced without --force.
    let r = run(&["compare", s(&a), s(&a), "--out", s(&md)]);
    assert!(r.code == 2 && r.stderr.contains("exists"), "{}", r.stderr);
}

fn shooting_config(dir: &Path) -> PathBuf {
    let path = dir.join("shooting.toml");
    std::fs::write(
        &path,
        "format_version = 1\n[shooting]\nrevolutions = 2\nsamples_per_revolution = 90\n[shooting.multi_start]\nruns_per_start = 1\nrefine_runs = 1\n[shooting.starts]\ncount = 2\n[shooting.anneal]\ncheckpoint_interval = 2\n",
    )
    .unwrap();
    path
}

fn tiny_anneal(model: &Path, config: &Path, out: &Path, budget: &str, extra: &[&str]) -> Run {
    let mut a = vec![
        "anneal",
        s(model),
        "--criterion",
        "ACT",
        "--seed",
        "3",
        "--budget",
        budget,
        "--config",
        s(config),
        "--threads",
        "1",
        "--quiet",
        "--out",
        s(out),
    ];
    a.extend_from_slice(extra);
    run(&a)
}

#[test]
fn anneal_needs_resume_or_force_and_refine_checks_the_model() {
    let dir = Scratch::new("results-anneal");
    let model = model_copy(&dir, "m.toml");
    let config = shooting_config(&dir);
    let out = dir.join("a");
    let r = tiny_anneal(&model, &config, &out, "4", &[]);
    assert!(finished(&r), "{}", r.stderr);
    let checkpoint = std::fs::read(out.join("anneal.checkpoint.json")).unwrap();
    // A smaller budget into the same directory: refused, the checkpoint kept.
    let r = tiny_anneal(&model, &config, &out, "1", &[]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("--resume") && r.stderr.contains("--force"));
    assert_eq!(
        std::fs::read(out.join("anneal.checkpoint.json")).unwrap(),
        checkpoint
    );
    // --resume of the checkpoint in --out continues the run and replaces it.
    let cp = out.join("anneal.checkpoint.json");
    let r = tiny_anneal(&model, &config, &out, "6", &["--resume", s(&cp)]);
    assert!(finished(&r), "{}", r.stderr);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("anneal.json")).unwrap()).unwrap();
    let total = report["evaluations"].as_u64().unwrap();
    assert!(total > 4 * 3, "continued to the larger budget: {total}");
    // --force replaces.
    let r = tiny_anneal(&model, &config, &out, "1", &["--force"]);
    assert!(finished(&r), "{}", r.stderr);
    // --refine with a changed model is refused before the solve, naming both files.
    let text = std::fs::read_to_string(&model).unwrap();
    std::fs::write(&model, text.replacen("power_w = 200", "power_w = 250", 1)).unwrap();
    let r = run(&[
        "compare",
        s(&out),
        s(&out),
        "--refine",
        "--nodes",
        "4",
        "--out",
        s(&dir.join("c.md")),
    ]);
    assert!(
        r.code == 2 && r.stderr.contains("m.toml") && r.stderr.contains("different contents"),
        "{} {}",
        r.code,
        r.stderr
    );
    assert!(!out.join("refined").exists());
}

#[test]
fn guess_is_validated() {
    let dir = Scratch::new("results-guess");
    let model = root().join("models/standard.toml");
    let src = dir.join("s");
    assert!(finished(&tiny_solve(&model, &src, &[])));
    // From an unconverged solve: used, with a note.
    let r = tiny_solve(&model, &dir.join("g1"), &["--guess", s(&src)]);
    assert!(finished(&r), "{}", r.stderr);
    assert!(
        r.stderr.contains("guess from an unconverged solve"),
        "{}",
        r.stderr
    );
    let text = std::fs::read_to_string(src.join("solution.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let write_variant = |name: &str, v: &serde_json::Value| -> PathBuf {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("solution.json"), serde_json::to_string(v).unwrap()).unwrap();
        std::fs::copy(src.join("summary.json"), d.join("summary.json")).unwrap();
        d
    };
    // A renamed variable.
    let mut renamed = v.clone();
    renamed["variables"][5] = serde_json::json!("renamed");
    let d = write_variant("renamed", &renamed);
    let r = tiny_solve(&model, &dir.join("g2"), &["--guess", s(&d)]);
    assert!(
        r.code == 2 && r.stderr.contains("`renamed`"),
        "{}",
        r.stderr
    );
    // An absurd value.
    v["points"][1][3] = serde_json::json!(1e300);
    let d = write_variant("absurd", &v);
    let r = tiny_solve(&model, &dir.join("g3"), &["--guess", s(&d)]);
    assert!(
        r.code == 2 && r.stderr.contains("point 1") && r.stderr.contains("plausible"),
        "{}",
        r.stderr
    );
    // A directory without summary.json.
    let d = dir.join("nosummary");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::copy(src.join("solution.json"), d.join("solution.json")).unwrap();
    let r = tiny_solve(&model, &dir.join("g4"), &["--guess", s(&d)]);
    assert!(
        r.code == 2 && r.stderr.contains("summary.json"),
        "{}",
        r.stderr
    );
}

#[test]
fn old_results_without_a_hash_are_accepted_with_a_warning() {
    let dir = Scratch::new("results-legacy");
    let model = root().join("models/standard.toml");
    let out = dir.join("s");
    assert!(finished(&tiny_solve(&model, &out, &[])));
    let path = out.join("solution.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("provenance");
    std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
    let r = run(&["verify", s(&out)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stderr.contains("records no model hash"), "{}", r.stderr);
}

#[test]
fn split_model_never_overwrites_its_input() {
    let dir = Scratch::new("results-split");
    let model = model_copy(&dir, "m.toml");
    let before = std::fs::read(&model).unwrap();
    // The same file by another spelling of its path.
    let alias = dir.join("sub/../m.toml");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    for out in [&model, &alias] {
        let r = run(&[
            "split-model",
            s(&model),
            "--muscle",
            "RECT",
            "--out",
            s(out),
        ]);
        assert_eq!(r.code, 2, "{}", r.stderr);
        assert!(r.stderr.contains("input"), "{}", r.stderr);
    }
    assert_eq!(std::fs::read(&model).unwrap(), before);
    // An existing output is refused without --force, before the fit.
    let existing = dir.join("x.toml");
    std::fs::write(&existing, "keep").unwrap();
    let r = run(&[
        "split-model",
        s(&model),
        "--muscle",
        "RECT",
        "--out",
        s(&existing),
    ]);
    assert!(r.code == 2 && r.stderr.contains("--force"), "{}", r.stderr);
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep");
}

#[test]
fn every_result_writer_refuses_an_existing_result() {
    let dir = Scratch::new("results-writers");
    let out = dir.join("r");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.json"), "{\"earlier\": true}").unwrap();
    std::fs::write(out.join("report.md"), "earlier").unwrap();
    let o = s(&out);
    let commands: Vec<Vec<&str>> = vec![
        vec!["torque-angle", "models/standard.toml", "--out", o],
        vec!["reference", "models/standard.toml", "--out", o],
        vec![
            "simulate",
            "models/standard.toml",
            "--excitations",
            "examples/excitation_blocks.toml",
            "--out",
            o,
        ],
        vec![
            "study",
            "one",
            "--nodes",
            "4",
            "--anneal-evaluations",
            "0",
            "--out",
            o,
        ],
        vec!["study", "two", "--nodes", "4", "--out", o],
        vec![
            "anneal",
            "models/standard.toml",
            "--criterion",
            "ACT",
            "--seed",
            "1",
            "--budget",
            "1",
            "--out",
            o,
        ],
    ];
    for c in commands {
        let r = run(&c);
        assert!(
            r.code == 2 && r.stderr.contains("exists"),
            "{}: {} {}",
            c[0],
            r.code,
            r.stderr
        );
        assert_eq!(
            std::fs::read_to_string(out.join("summary.json")).unwrap(),
            "{\"earlier\": true}"
        );
    }
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 2);
}
