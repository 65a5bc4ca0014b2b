//! `pedalopt sensitivity` end to end at a small mesh: the predicted derivatives against
//! central differences of warm-started re-solves (`--validate`), and the refusals of bad
//! input (an unconverged solution, another model, an unknown parameter or outcome).

mod support;

use std::path::{Path, PathBuf};
use support::cli::{pedalopt, pedalopt_ok, stderr};
use support::scratch::Scratch;

/// A tightly converged solve (the sensitivities need it: `CONSISTENCY_LIMIT`).
fn solve(dir: &Path, criterion: &str, nodes: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(criterion);
    let mut args = vec![
        "solve",
        "models/standard.toml",
        "--criterion",
        criterion,
        "--nodes",
        nodes,
        "--tol",
        "1e-11",
        "--quiet",
        "--out",
    ];
    let o = out.to_str().unwrap().to_string();
    args.push(&o);
    args.extend_from_slice(extra);
    let run = pedalopt(&args);
    // An unconverged solve exits with 1 and still writes its result.
    assert!(
        run.status.code() == Some(0) || run.status.code() == Some(1),
        "{}",
        stderr(&run)
    );
    out
}

/// (parameter, outcome, predicted, re-solved, relative error, validity) of validation.csv.
fn validation(dir: &Path) -> Vec<(String, String, f64, f64, f64, String)> {
    let text = std::fs::read_to_string(dir.join("validation.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            // The central difference is the mean of the forward and backward ones (re-solves at
            // p ± δ and at p), and a row whose two one-sided differences disagree says so.
            let (central, forward, backward): (f64, f64, f64) = (
                f[3].parse().unwrap(),
                f[8].parse().unwrap(),
                f[9].parse().unwrap(),
            );
            assert!(
                (0.5 * (forward + backward) - central).abs() <= 1e-9 * central.abs(),
                "{l}"
            );
            let disagree = (forward - backward).abs() > 0.5 * forward.abs().max(backward.abs());
            assert_eq!(disagree, f[10] != "\"\"", "{l}");
            (
                f[0].to_string(),
                f[1].to_string(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
                f[5].to_string(),
            )
        })
        .collect()
}

/// The predicted derivatives of the objective, the metabolic power and the force
/// effectiveness match re-solves at p (1 ± 0.1 %) within 5 % for two muscle parameters (an
/// F_max and a biarticular muscle's moment-arm scale), a segment length, a frame and a task
/// parameter where the
/// derivative is two-sided, for ACT10, ENERGY and TRACKING at N = 16 — both the active set's
/// (chosen by `--method auto` there, the polish succeeding) and the barrier's, which agree
/// with each other to 0.1 %.
#[test]
fn predictions_match_re_solves_at_small_n() {
    let dir = Scratch::new("sensitivity-validate");
    let params = "VAST.max_force,RECT.moment_arm_scale.hip,thigh_length,seat_tube_angle,cadence";
    let mut table = Vec::new();
    for criterion in ["ACT", "ENERGY", "TRACKING"] {
        let sol = solve(&dir, criterion, "16", &[]);
        let out = dir.join(format!("{criterion}-sens"));
        let run = pedalopt_ok([
            "sensitivity",
            sol.to_str().unwrap(),
            "--params",
            params,
            "--validate",
            params,
            "--step",
            "0.001",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            !stderr(&run).contains("warning"),
            "{criterion}: {}",
            stderr(&run)
        );
        // Ipopt's iterate is polished onto its active set (module docs, step 2a).
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let polish = &summary["kkt"]["polish"];
        println!("{criterion} polish {polish}");
        let after = polish["residual_after"].as_f64();
        assert!(
            after.is_some_and(|r| r <= pedalopt::sensitivity::POLISH_ROUNDOFF),
            "{criterion}: {polish}"
        );
        // The barrier derivatives (module docs, step 2b) of the same iterate, against the
        // same re-solves; and the active set's run compared itself with them.
        let method = summary["kkt"]["method"].as_str().unwrap_or_default();
        assert_eq!(method, "active-set", "{criterion}: polished, so chosen");
        let cross = summary["kkt"]["cross_check"]["largest_relative_difference"].as_f64();
        println!("{criterion} barrier vs active set {cross:?}");
        let barrier = dir.join(format!("{criterion}-barrier"));
        pedalopt_ok([
            "sensitivity",
            sol.to_str().unwrap(),
            "--params",
            params,
            "--method",
            "barrier",
            "--quiet",
            "--out",
            barrier.to_str().unwrap(),
        ]);
        let barrier_summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(barrier.join("summary.json")).unwrap())
                .unwrap();
        // With the bound multipliers' terms the envelope check holds for the barrier
        // derivatives too (module docs, step 4; measured 8.0e-10, 8.6e-7 and 3.8e-9).
        let envelope = barrier_summary["kkt"]["envelope_consistency"].as_f64();
        println!("{criterion} barrier envelope check {envelope:?}");
        assert!(
            envelope.is_some_and(|e| e <= 1e-5),
            "{criterion}: barrier envelope check {envelope:?}"
        );
        let barrier_csv = std::fs::read_to_string(barrier.join("sensitivities.csv")).unwrap();
        for row in validation(&out) {
            let (p, o, _, res, _, validity) = &row;
            let d: f64 = barrier_csv
                .lines()
                .map(|l| l.split(',').collect::<Vec<_>>())
                .find(|f| f[0] == p && f[3] == o)
                .map(|f| f[6].parse().unwrap())
                .unwrap_or_else(|| panic!("{criterion}: {p} {o} not in the barrier's table"));
            table.push((
                format!("{criterion} (barrier)"),
                (
                    p.clone(),
                    o.clone(),
                    d,
                    *res,
                    (d - res).abs() / res.abs(),
                    validity.clone(),
                ),
            ));
            table.push((criterion.to_string(), row));
        }
        assert!(
            cross.is_some_and(|c| c <= 1e-3),
            "{criterion}: the barrier's derivatives differ by {cross:?}"
        );
    }
    let mut failures = Vec::new();
    let mut checked = 0;
    for (criterion, (p, o, pred, res, err, validity)) in &table {
        println!(
            "{criterion} {p} {o}: predicted {pred:.6e}, re-solved {res:.6e}, {:.3} % ({validity})",
            100.0 * err
        );
        if validity == "two-sided" {
            checked += 1;
            if *err > 0.05 {
                failures.push(format!(
                    "{criterion} {p} {o}: predicted {pred:e}, re-solved {res:e}"
                ));
            }
        }
    }
    assert!(checked >= 24, "only {checked} two-sided rows were checked");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn bad_input_is_refused_with_named_errors() {
    let dir = Scratch::new("sensitivity-refusals");
    // An unconverged solve (three iterations).
    let sol = solve(&dir, "ACT", "8", &["--max-iter", "3", "--no-sequence"]);
    let o = pedalopt([
        "sensitivity",
        sol.to_str().unwrap(),
        "--out",
        dir.join("a").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("did not converge"), "{}", stderr(&o));
    assert!(
        !dir.join("a").exists(),
        "no result directory for a refused run"
    );
    // A converged one, then another model file (an edited copy: its hash differs).
    let sol = solve(&dir, "STRESS", "8", &[]);
    let model = dir.join("edited.toml");
    let text = std::fs::read_to_string("models/standard.toml").unwrap();
    std::fs::write(&model, format!("{text}\n# edited\n")).unwrap();
    let o = pedalopt([
        "sensitivity",
        sol.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--out",
        dir.join("b").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("different contents"), "{}", stderr(&o));
    // Unknown parameter and outcome names list what is available.
    let o = pedalopt([
        "sensitivity",
        sol.to_str().unwrap(),
        "--params",
        "GMAX.moment_arm",
        "--out",
        dir.join("c").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("GMAX.moment_arm") && stderr(&o).contains("crank_length"),
        "{}",
        stderr(&o)
    );
    // A moment-arm scale of a joint the muscle does not cross, or of no joint, likewise.
    for bad in ["VAST.moment_arm_scale.hip", "RECT.moment_arm_scale.elbow"] {
        let o = pedalopt([
            "sensitivity",
            sol.to_str().unwrap(),
            "--params",
            bad,
            "--out",
            dir.join("c").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(
            e.contains(bad)
                && e.contains("VAST.moment_arm_scale.knee")
                && e.contains("RECT.moment_arm_scale.hip"),
            "{e}"
        );
        assert!(!dir.join("c").exists(), "no result directory for {bad}");
    }
    let o = pedalopt([
        "sensitivity",
        sol.to_str().unwrap(),
        "--outcomes",
        "muscle_work",
        "--out",
        dir.join("d").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("muscle_work") && stderr(&o).contains("metabolic"),
        "{}",
        stderr(&o)
    );
    // The accepted run writes a complete directory and keeps the envelope check.
    let out = dir.join("e");
    pedalopt_ok([
        "sensitivity",
        sol.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    for f in [
        "summary.json",
        "sensitivities.csv",
        "sensitivities.md",
        "elasticities.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary["kkt"]["consistent"],
        serde_json::Value::Bool(true),
        "{}",
        summary["kkt"]
    );
    // Every parameter of the model (the moment-arm scales among them: the stress criterion
    // has their derivatives) appears in the CSV with every outcome.
    let csv = std::fs::read_to_string(out.join("sensitivities.csv")).unwrap();
    let model = pedalopt::model::Model::load(std::path::Path::new("models/standard.toml")).unwrap();
    let all = pedalopt::model::ModelParameter::all(&model);
    assert!(all.len() > 50, "{} parameters", all.len());
    assert_eq!(csv.lines().count(), 1 + all.len() * 4);
    for p in &all {
        let name = format!("{},", p.name(&model));
        assert_eq!(
            csv.lines().filter(|l| l.starts_with(&name)).count(),
            4,
            "{name}"
        );
    }
    // Not overwritten without --force.
    let o = pedalopt([
        "sensitivity",
        sol.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// `--predict-for`: the first-order prediction for another model is Σ (dm/dp) Δp over the
/// parameters both models share — recomputed here from sensitivities.csv and the two model
/// files — with the structural differences named; a model file that cannot be read is
/// refused before anything is written.
#[test]
fn predictions_for_another_model() {
    let dir = Scratch::new("sensitivity-predict");
    let sol = solve(&dir, "ACT", "8", &[]);
    let refused = dir.join("refused");
    let o = pedalopt([
        "sensitivity",
        sol.to_str().unwrap(),
        "--predict-for",
        "models/no_such_model.toml",
        "--out",
        refused.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--predict-for models/no_such_model.toml"),
        "{}",
        stderr(&o)
    );
    assert!(!refused.exists(), "no result directory for a refused run");

    let out = dir.join("out");
    pedalopt_ok([
        "sensitivity",
        sol.to_str().unwrap(),
        "--predict-for",
        "models/rect10.toml",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let prediction = &summary["predictions"][0];
    assert_eq!(prediction["model"], "rect10");
    let this = pedalopt::model::Model::load(Path::new("models/standard.toml")).unwrap();
    let other = pedalopt::model::Model::load(Path::new("models/rect10.toml")).unwrap();
    // dm/dp per (parameter, outcome) from the CSV: parameter,unit,value,outcome,derivative,...
    let csv = std::fs::read_to_string(out.join("sensitivities.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c_param, c_outcome, c_derivative) = (col("parameter"), col("outcome"), col("derivative"));
    let outcomes: Vec<String> = summary["outcomes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["name"].as_str().unwrap().to_string())
        .collect();
    let mut expected = vec![0.0; outcomes.len()];
    let mut changed = 0;
    for p in pedalopt::model::ModelParameter::all(&this) {
        let name = p.name(&this);
        let Ok(q) = pedalopt::model::ModelParameter::parse(&name, &other) else {
            continue;
        };
        let dp = q.value(&other) - p.value(&this);
        if dp == 0.0 {
            continue;
        }
        changed += 1;
        for line in csv.lines().skip(1) {
            let cells: Vec<&str> = line.split(',').collect();
            if cells[c_param] == name {
                let i = outcomes.iter().position(|o| o == cells[c_outcome]).unwrap();
                expected[i] += cells[c_derivative].parse::<f64>().unwrap() * dp;
            }
        }
    }
    assert!(
        changed >= 4,
        "rect10 refits RECT's neighbours: {changed} changes"
    );
    assert_eq!(prediction["changes"].as_array().unwrap().len(), changed);
    for (i, e) in expected.iter().enumerate() {
        let got = prediction["predicted_change"][i].as_f64().unwrap();
        assert!(
            (got - e).abs() <= 1e-6 * e.abs().max(1e-12),
            "{}: {got} against {e}",
            outcomes[i]
        );
    }
    let unrepresented = prediction["not_represented"].to_string();
    for want in [
        "muscle RECT is not in rect10",
        "muscle RECT_HIP is new in rect10",
        "muscle RECT_KNEE is new in rect10",
    ] {
        assert!(unrepresented.contains(want), "{want}: {unrepresented}");
    }
    let md = std::fs::read_to_string(out.join("sensitivities.md")).unwrap();
    assert!(md.contains("## First-order prediction for model `rect10`"));
    // This optimum passes the envelope check, so the prediction is not marked unreliable.
    assert_eq!(summary["kkt"]["consistent"], true, "{}", summary["kkt"]);
    assert_eq!(summary["predictions_reliable"], true);
    assert!(!md.contains("**Not reliable:**"));
}
