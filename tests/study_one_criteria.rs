//! `pedalopt study one --criterion FILE --starts K` at a small mesh (N = 6) and a small
//! annealing budget: the user's criterion is ranked among the seed's six headline criteria
//! (seven rows), with its spread over the starts and its annealing cross-check; `--only`
//! copies the built-in results of the stored study instead of solving them again, and is
//! refused when the settings differ; a criterion file that does not load is refused by file
//! and field before anything is solved or written; a criterion whose starts all fail is a
//! FAILED row with its Ipopt status and the study still completes.

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;
use support::cli::{pedalopt, stderr};
use support::markdown::table;
use support::scratch::Scratch;

const EXAMPLE: &str = "examples/criteria/stress3_smooth.toml";
const LABEL: &str = "STRESS3-SMOOTH";
const HEADLINE: [&str; 6] = [
    "TRACKING",
    "STRESS10",
    "ACT10",
    "SMOOTH-ENERGY",
    "ENERGY",
    "FDOT",
];
const BUILT_IN: [&str; 10] = [
    "TRACKING",
    "STRESS2",
    "STRESS3",
    "STRESS10",
    "ACT2",
    "ACT3",
    "ACT10",
    "ENERGY",
    "SMOOTH-ENERGY",
    "FDOT",
];

fn study(args: &[&str], out: &Path) -> Output {
    let fixed = ["study", "one", "--nodes", "6", "--anneal-evaluations", "1"];
    let fixed = fixed.iter().chain(&["--jobs", "2"]).chain(args);
    pedalopt(
        fixed
            .map(std::ffi::OsStr::new)
            .chain([std::ffi::OsStr::new("--out"), out.as_os_str()]),
    )
}

/// The example criterion with three starts, `--only` reusing the study in `stored`, with
/// `extra` arguments, into `out`.
fn only_reusing(stored: &Path, extra: &[&str], out: &Path) -> Output {
    let mut args = vec!["--criterion", EXAMPLE, "--starts", "3", "--only", "--reuse"];
    args.push(stored.to_str().unwrap());
    args.extend_from_slice(extra);
    study(&args, out)
}

fn ranking(report: &str) -> Vec<Vec<String>> {
    table(report, "| rank | criterion |")
}

/// The label of a row's criterion cell (`LABEL (file …)` for a user criterion).
fn label(cell: &str) -> &str {
    cell.split(" (file ").next().unwrap()
}

/// Average RMSD of the report's five Table 6.2 channels, from a summary.json.
fn table_average(summary: &Path) -> f64 {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    let channels = [
        "crank_torque",
        "pedal_angle_deg",
        "hip_moment",
        "knee_moment",
        "ankle_moment",
    ];
    channels
        .iter()
        .map(|c| s["rmsd_sd_units"][c].as_f64().unwrap())
        .sum::<f64>()
        / channels.len() as f64
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Bytes of every file under `dir`, by relative path.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// A criterion file that fails to load is refused by file and field before any solve, and
/// leaves no result directory; so are a tracking channel that does not exist, a name that is
/// a built-in label, and `--only` without a stored study.
#[test]
fn bad_criterion_files_are_refused_before_any_work() {
    let base = Scratch::new("s1-bad");
    let out = base.join("study");
    let cases = [
        (
            "no_exponent.toml",
            "[[term]]\nkind = \"stress\"\nweight = 1.0\n",
            "term[0].exponent is required",
        ),
        (
            "channel.toml",
            "[[term]]\nkind = \"tracking\"\nweight = 1.0\nchannels = [\"torque\"]\n",
            "term[0].channels: unknown tracking channel \"torque\"",
        ),
        (
            "typo.toml",
            "[[term]]\nkind = \"metabolic\"\nwieght = 1.0\n",
            "wieght",
        ),
    ];
    for (file, terms, field) in cases {
        let path = base.join(file);
        std::fs::write(&path, format!("format_version = 1\nname = \"X\"\n{terms}")).unwrap();
        let run = study(&["--criterion", path.to_str().unwrap()], &out);
        let err = stderr(&run);
        assert!(!run.status.success(), "{file}: {err}");
        assert!(err.contains(path.to_str().unwrap()), "{file}: {err}");
        assert!(err.contains(field), "{file}: {err}");
        assert!(
            !err.contains("solving"),
            "{file}: solved before refusing: {err}"
        );
        assert!(!out.exists(), "{file}: {} was created", out.display());
    }
    let clash = base.join("clash.toml");
    std::fs::write(
        &clash,
        "format_version = 1\nname = \"act10\"\n[[term]]\nkind = \"metabolic\"\nweight = 1.0\n",
    )
    .unwrap();
    let run = study(&["--criterion", clash.to_str().unwrap()], &out);
    let err = stderr(&run);
    assert!(
        err.contains("name \"act10\" is the built-in criterion ACT10's label"),
        "{err}"
    );
    assert!(!out.exists());
    let run = study(&["--only", "--criterion", EXAMPLE], &out);
    assert!(
        stderr(&run).contains("has no study.json"),
        "{}",
        stderr(&run)
    );
    assert!(!out.exists());
    // Parameter scans that cannot run are refused before any work, naming the argument.
    for (scan, needle) in [
        ("stress.power=2,3", "unknown parameter \"power\""),
        ("stress.exponent=2", "at least two values"),
        (
            "activation.exponent=2,3",
            "no --criterion file has this term",
        ),
        (
            "passive_moments.exponent=2,3",
            "term 3 (passive_moments) of criterion STRESS3-SMOOTH has no exponent",
        ),
        ("stress.exponent=2,1000", "exponent"),
    ] {
        let run = study(&["--criterion", EXAMPLE, "--scan", scan], &out);
        let err = stderr(&run);
        assert!(!run.status.success(), "{scan}: {err}");
        assert!(err.contains(needle), "{scan}: {err}");
        assert!(
            !err.contains("solving"),
            "{scan}: solved before refusing: {err}"
        );
        assert!(!out.exists(), "{scan}: {} was created", out.display());
    }
    let run = study(&["--scan", "stress.exponent=2,3"], &out);
    assert!(
        stderr(&run).contains("give --criterion FILE"),
        "{}",
        stderr(&run)
    );
    assert!(!out.exists());
}

#[test]
fn a_user_criterion_is_ranked_among_the_six_and_only_reuses_the_stored_ones() {
    let base = Scratch::absent("s1-user");
    let out = base.join("study");
    let run = study(&["--criterion", EXAMPLE, "--starts", "3"], &out);
    assert!(run.status.success(), "{}", stderr(&run));
    let report = read(&out.join("report.md"));

    // Seven ranked rows: the six headline criteria and the user's, best average RMSD first.
    let rows = ranking(&report);
    assert_eq!(rows.len(), 7, "{rows:?}");
    let mut labels: Vec<&str> = rows.iter().map(|r| label(&r[1])).collect();
    labels.sort();
    let mut expected: Vec<&str> = HEADLINE.iter().copied().chain([LABEL]).collect();
    expected.sort();
    assert_eq!(labels, expected);
    let mut previous = f64::NEG_INFINITY;
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], (k + 1).to_string(), "{r:?}");
        let avg: f64 = r[2].parse().unwrap();
        assert!(avg >= previous, "not ranked by average RMSD: {rows:?}");
        previous = avg;
        // The row is its best start's result, and its spread covers it.
        let folder = out.join(&r[9]);
        let from_files = table_average(&folder.join("summary.json"));
        assert!((from_files - avg).abs() < 1e-3, "{r:?}: {from_files}");
        let (converged, of) = r[5].split_once(" of ").unwrap();
        assert_eq!(of, "3", "{r:?}");
        assert!(converged.parse::<usize>().unwrap() >= 1, "{r:?}");
        let (lo, hi) = r[7].split_once(" – ").unwrap();
        let (lo, hi): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
        assert!(lo <= avg + 5e-4 && avg <= hi + 5e-4, "{r:?}");
        let (jlo, jhi) = r[6].split_once(" – ").unwrap();
        assert!(
            jlo.parse::<f64>().unwrap() <= jhi.parse::<f64>().unwrap(),
            "{r:?}"
        );
        assert!(
            r[8] == "no" || r[8].starts_with("**yes**") || r[8].starts_with("– (one"),
            "{r:?}"
        );
    }
    let user_row = rows.iter().find(|r| label(&r[1]) == LABEL).unwrap();
    assert!(user_row[1].contains(EXAMPLE), "{user_row:?}");

    // The spread over starts: three starts of every criterion, from the default guess,
    // another criterion's optimum and a perturbed guess, each in its own folder.
    let starts = table(&report, "| criterion | start | from |");
    assert_eq!(starts.len(), 3 * 11, "{starts:?}");
    for c in BUILT_IN.iter().chain([&LABEL]) {
        let mine: Vec<&Vec<String>> = starts.iter().filter(|r| r[0] == *c).collect();
        assert_eq!(mine.len(), 3, "{c}");
        assert_eq!(mine[0][2], "default");
        assert!(mine[1][2].starts_with("optimum of "), "{:?}", mine[1]);
        assert!(mine[2][2].starts_with("perturbed (seed "), "{:?}", mine[2]);
        for r in &mine {
            assert!(out.join(&r[9]).join("solution.json").is_file(), "{r:?}");
        }
        let other = mine[1][2].trim_start_matches("optimum of ");
        assert_ne!(other, *c);
        if *c != LABEL {
            assert!(BUILT_IN.contains(&other), "{c} started from {other}");
        }
        assert!(out.join(c).join("starts.json").is_file());
    }

    // The annealing cross-check of the user's criterion, beside ACT10's.
    let cross = table(&report, "| criterion | collocation objective |");
    let cross_labels: Vec<&str> = cross.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(cross_labels, ["ACT10", LABEL]);
    let annealed = out.join(format!("anneal_{LABEL}"));
    let anneal: serde_json::Value =
        serde_json::from_str(&read(&annealed.join("summary.json"))).unwrap();
    assert_eq!(anneal["criterion"], LABEL);
    assert_eq!(anneal["kind"], "annealing");
    let objective = anneal["objective"].as_f64().unwrap();
    assert_eq!(cross[1][2], format!("{objective:.5e}"));
    let compare = read(&out.join(format!("compare_{LABEL}.md")));
    assert!(
        compare.contains(LABEL) && !compare.contains(".partial-"),
        "{compare}"
    );

    // --only, in place: the built-in results are copied, not solved again. A marker file put
    // into a built-in folder survives (a recomputation writes a fresh folder), and every
    // built-in file is byte-identical, summary.json's measured solve time included.
    std::fs::write(out.join("TRACKING").join("marker.txt"), "kept").unwrap();
    let before: Vec<_> = BUILT_IN.iter().map(|c| tree(&out.join(c))).collect();
    let only = study(&["--criterion", EXAMPLE, "--starts", "3", "--only"], &out);
    let err = stderr(&only);
    assert!(only.status.success(), "{err}");
    assert!(
        err.contains("reusing the built-in criteria's results"),
        "{err}"
    );
    assert!(!err.contains("solving TRACKING"), "{err}");
    assert!(!err.contains("annealing cross-check for ACT10"), "{err}");
    for (c, b) in BUILT_IN.iter().zip(&before) {
        assert!(tree(&out.join(c)) == *b, "{c} changed by --only");
    }
    let again = read(&out.join("report.md"));
    assert!(
        again.contains("copied unchanged from the study in"),
        "{again}"
    );
    let rows_again = ranking(&again);
    assert_eq!(rows_again.len(), 7);
    // The user's criterion is solved again to the same rows (deterministic solves).
    assert_eq!(rows_again, rows);

    // --only with another setting is refused, naming it, and leaves the study as it was.
    let stored = read(&out.join("report.md"));
    let other = pedalopt([
        "study",
        "one",
        "--nodes",
        "7",
        "--anneal-evaluations",
        "1",
        "--criterion",
        EXAMPLE,
        "--starts",
        "3",
        "--only",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&other);
    assert!(!other.status.success());
    assert!(err.contains("nodes: stored 6, this run 7"), "{err}");
    assert_eq!(read(&out.join("report.md")), stored);
    // An in-place --only that would drop the stored user criterion is refused.
    let renamed = base.join("other.toml");
    std::fs::write(
        &renamed,
        read(&Path::new(env!("CARGO_MANIFEST_DIR")).join(EXAMPLE))
            .replace("name = \"STRESS3-SMOOTH\"", "name = \"OTHER\""),
    )
    .unwrap();
    let drop = study(
        &[
            "--criterion",
            renamed.to_str().unwrap(),
            "--starts",
            "3",
            "--only",
        ],
        &out,
    );
    assert!(!drop.status.success());
    assert!(
        stderr(&drop).contains("STRESS3-SMOOTH"),
        "{}",
        stderr(&drop)
    );
    assert!(stderr(&drop).contains("would drop"), "{}", stderr(&drop));
    assert_eq!(read(&out.join("report.md")), stored);

    // A criterion whose solves all fail (an iteration limit of 1) is a FAILED row with its
    // Ipopt status, ranked last; the study completes (exit code 1: finished, goal not met).
    let failed = base.join("failed");
    let run = only_reusing(&out, &["--criterion-max-iter", "1"], &failed);
    assert_eq!(run.status.code(), Some(1), "{}", stderr(&run));
    let report = read(&failed.join("report.md"));
    let rows = ranking(&report);
    assert_eq!(rows.len(), 7);
    let last = &rows[6];
    assert_eq!(label(&last[1]), LABEL, "{rows:?}");
    assert_eq!(last[0], "–");
    assert!(
        last[2].contains("**FAILED**") && last[2].contains("Maximum_Iterations_Exceeded"),
        "{last:?}"
    );
    assert_eq!(last[5], "0 of 3");
    let table62 = table(&report, "| criterion | crank torque");
    let row62 = table62.iter().find(|r| label(&r[0]) == LABEL).unwrap();
    assert!(
        row62[1].contains("Maximum_Iterations_Exceeded"),
        "{row62:?}"
    );
    // The built-in rows are those of the stored study.
    let stored_rows = ranking(&stored);
    for r in &rows[..6] {
        assert!(stored_rows.iter().any(|s| s[1..] == r[1..]), "{r:?}");
    }

    // A parameter scan of the user's criterion's stress exponent: one row per value, each
    // point started from its neighbour's optimum (the first from the criterion's own), its
    // criterion file written into the study with the normalised weight, a chart, and the
    // points in study.json. The exponent-3 point is the file's own criterion, so, started
    // from a neighbour's optimum, it reaches the criterion's objective.
    let scanned = base.join("scanned");
    let run = only_reusing(&out, &["--scan", "stress.exponent=2,3,5"], &scanned);
    assert!(run.status.success(), "{}", stderr(&run));
    let report = read(&scanned.join("report.md"));
    assert!(report.contains("## Criterion parameter scans"), "{report}");
    assert!(report.contains("--scan stress.exponent=2,3,5"), "{report}");
    let scan = table(&report, "| exponent | label | started from |");
    let labels: Vec<&str> = scan.iter().map(|r| r[1].as_str()).collect();
    let expected: Vec<String> = ["2", "3", "5"]
        .iter()
        .map(|v| format!("{LABEL}_exponent{v}"))
        .collect();
    assert_eq!(labels, expected);
    assert_eq!(scan[0][2], LABEL);
    assert_eq!(scan[1][2], expected[0]);
    assert_eq!(scan[2][2], expected[1]);
    let base_summary: serde_json::Value =
        serde_json::from_str(&read(&scanned.join(LABEL).join("summary.json"))).unwrap();
    let example: toml::Value =
        toml::from_str(&read(&Path::new(env!("CARGO_MANIFEST_DIR")).join(EXAMPLE))).unwrap();
    let base_weight = example["term"][0]["weight"].as_float().unwrap();
    assert_eq!(example["term"][0]["exponent"].as_integer(), Some(3));
    for (r, p) in scan.iter().zip([2.0, 3.0, 5.0]) {
        assert_eq!(r[3], "optimal", "{r:?}");
        let summary: serde_json::Value =
            serde_json::from_str(&read(&scanned.join(&r[1]).join("summary.json"))).unwrap();
        assert_eq!(summary["criterion"], r[1].as_str());
        let objective = summary["objective"].as_f64().unwrap();
        assert_eq!(r[5], format!("{objective:.6e}"));
        let avg = table_average(&scanned.join(&r[1]).join("summary.json"));
        assert_eq!(r[6], format!("{avg:.3}"));
        let file: toml::Value =
            toml::from_str(&read(&scanned.join("scan").join(format!("{}.toml", r[1])))).unwrap();
        let term = &file["term"][0];
        assert_eq!(term["exponent"].as_float(), Some(p));
        let w = term["weight"].as_float().unwrap();
        let want = base_weight * 0.3f64.powf(3.0 - p);
        assert!(
            (w - want).abs() <= 1e-12 * want,
            "{p}: weight {w}, want {want}"
        );
        if p == 3.0 {
            let own = base_summary["objective"].as_f64().unwrap();
            assert!(
                (objective - own).abs() <= 1e-6 * own,
                "exponent 3 point {objective} vs the criterion's optimum {own}"
            );
        }
    }
    let svg = read(&scanned.join(format!("scan_{LABEL}_exponent.svg")));
    assert!(svg.contains("<svg") && svg.contains("metabolic power"));
    let manifest: serde_json::Value =
        serde_json::from_str(&read(&scanned.join("study.json"))).unwrap();
    let listed: Vec<&str> = manifest["criteria"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["label"].as_str().unwrap())
        .collect();
    for l in &expected {
        assert!(listed.contains(&l.as_str()), "{listed:?}");
    }
}
