//! `pedalopt study two` at a small mesh: the energy-transfer tables and figure exist, the
//! time courses written beside the report follow from each run's `timeseries.csv` (recomputed
//! here independently: a muscle crosses a joint where its moment column is not zero), and they
//! integrate to the values in the report's tables; the per-muscle comparison's pair rows and
//! differences add up; the seed's figures (Figs. 7.1, 7.6, 7.7, 7.9) are drawn and every per-muscle
//! number of `data/seed/results.toml` stands beside ours, recomputed from each `summary.json`.

mod support;

use std::collections::BTreeMap;
use std::path::Path;
use support::cli::pedalopt_ok;
use support::markdown::table;
use support::scratch::Scratch;

fn read_csv(path: &Path) -> BTreeMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: BTreeMap<String, Vec<f64>> = names.iter().map(|n| (n.clone(), vec![])).collect();
    for l in lines {
        for (n, v) in names.iter().zip(l.split(',')) {
            cols.get_mut(n).unwrap().push(v.parse().unwrap());
        }
    }
    cols
}

fn trapezoid(t: &[f64], y: &[f64]) -> f64 {
    (1..t.len())
        .map(|i| 0.5 * (t[i] - t[i - 1]) * (y[i] + y[i - 1]))
        .sum()
}

#[test]
fn energy_transfer_tables_figure_and_time_courses_agree() {
    let out = Scratch::absent("study-two");
    pedalopt_ok([
        "study",
        "two",
        "--nodes",
        "6",
        "--out",
        out.to_str().unwrap(),
    ]);
    let models = ["standard", "rect10", "hams10", "gast10"];
    for f in [
        "report.md",
        "energy_transfer.svg",
        "kinematics_kinetics.svg",
        "pedal_force_vectors.svg",
        "pedal_force_vectors_overlaid.svg",
        "excitation_timing.svg",
        "activations.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Energy transfer over the cycle"));
    assert!(report.contains("## Annealing arm\n\nNot run (`--anneal-evaluations 0`"));
    conclusion(&report);
    let joints_table = table(&report, "| model | joint | joint power net");
    let muscles_table = table(&report, "| model | muscle | a / b |");
    assert_eq!(joints_table.len(), 3 * models.len());
    let joints = ["hip", "knee", "ankle"];
    for model in models {
        let ts = read_csv(&best_start(&out, model).join("timeseries.csv"));
        let et = read_csv(&out.join(format!("energy_transfer_{model}.csv")));
        let t = &ts["time_s"];
        assert_eq!(&et["time_s"], t);
        let muscles: Vec<String> = ts
            .keys()
            .filter_map(|k| k.strip_suffix("_mtu_power_w"))
            .filter(|m| m.ends_with("_r"))
            .map(String::from)
            .collect();
        let crosses =
            |m: &str, j: &str| ts[&format!("{m}_{j}_moment_nm")].iter().any(|&v| v != 0.0);
        for j in joints.iter() {
            // Summed MTU power of the muscles about the joint; transferred = the muscles'
            // power at the joint minus that sum.
            let summed: Vec<f64> = (0..t.len())
                .map(|i| {
                    muscles
                        .iter()
                        .filter(|m| crosses(m, j))
                        .map(|m| ts[&format!("{m}_mtu_power_w")][i])
                        .sum()
                })
                .collect();
            let transferred: Vec<f64> = (0..t.len())
                .map(|i| ts[&format!("{j}_muscle_power_w_r")][i] - summed[i])
                .collect();
            for i in 0..t.len() {
                let scale = 1.0 + summed[i].abs();
                assert!(
                    (et[&format!("{j}_summed_mtu_power_w")][i] - summed[i]).abs() < 1e-9 * scale
                );
                assert!(
                    (et[&format!("{j}_transferred_power_w")][i] - transferred[i]).abs()
                        < 1e-9 * scale
                );
            }
            let row = joints_table
                .iter()
                .find(|r| r[0] == model && r[1] == *j)
                .unwrap_or_else(|| panic!("row {model} {j}"));
            let cell = |c: usize| row[c].parse::<f64>().unwrap();
            let joint_power = trapezoid(t, &ts[&format!("{j}_power_w_r")]);
            assert!(
                (cell(2) - joint_power).abs() <= 0.006,
                "{model} {j} joint power"
            );
            assert!((cell(3) - trapezoid(t, &summed)).abs() <= 0.006);
            let pos: Vec<f64> = transferred.iter().map(|v| v.max(0.0)).collect();
            let neg: Vec<f64> = transferred.iter().map(|v| v.min(0.0)).collect();
            assert!((cell(4) - trapezoid(t, &pos)).abs() <= 0.006);
            assert!((cell(5) - trapezoid(t, &neg)).abs() <= 0.006);
            assert!((cell(6) - trapezoid(t, &transferred)).abs() <= 0.006);
        }
        // Each biarticular muscle: its energy at both joints sums to its MTU work, and the
        // directional transfers integrate to the table.
        for m in muscles
            .iter()
            .filter(|m| joints.iter().filter(|j| crosses(m, j)).count() == 2)
        {
            let short = m.trim_end_matches("_r");
            let row = muscles_table
                .iter()
                .find(|r| r[0] == model && r[1] == short)
                .unwrap_or_else(|| panic!("row {model} {short}"));
            let crossed: Vec<&str> = joints.iter().copied().filter(|j| crosses(m, j)).collect();
            let (a, b) = (crossed[0], crossed[1]);
            let at = |j: &str| -> Vec<f64> {
                (0..t.len())
                    .map(|i| {
                        ts[&format!("{m}_{j}_moment_nm")][i]
                            * ts[&format!("{j}_velocity_rad_s_r")][i]
                    })
                    .collect()
            };
            let (pa, pb) = (at(a), at(b));
            let cell = |c: usize| row[c].parse::<f64>().unwrap();
            assert!(
                (cell(3) - trapezoid(t, &pa)).abs() <= 0.006,
                "{model} {short} at {a}"
            );
            assert!((cell(4) - trapezoid(t, &pb)).abs() <= 0.006);
            let mtu = trapezoid(t, &ts[&format!("{m}_mtu_power_w")]);
            assert!((cell(5) - mtu).abs() <= 0.011, "{model} {short}: MTU work");
            let a_to_b: Vec<f64> = (0..t.len())
                .map(|i| {
                    if pa[i] < 0.0 && pb[i] > 0.0 {
                        pa[i].abs().min(pb[i])
                    } else {
                        0.0
                    }
                })
                .collect();
            let b_to_a: Vec<f64> = (0..t.len())
                .map(|i| {
                    if pb[i] < 0.0 && pa[i] > 0.0 {
                        pb[i].abs().min(pa[i])
                    } else {
                        0.0
                    }
                })
                .collect();
            assert!((cell(8) - trapezoid(t, &a_to_b)).abs() <= 0.006);
            assert!((cell(9) - trapezoid(t, &b_to_a)).abs() <= 0.006);
        }
    }
    // Per-muscle comparison (metabolic energy, both legs): a split pair's row is the sum of
    // its parts, and every bracket is the difference from the standard model's value.
    let per_muscle = table(&report, "| muscle | standard | rect10 | hams10 | gast10 |");
    let value = |cell: &str| -> f64 { cell.split(' ').next().unwrap().parse().unwrap() };
    let mut pairs = 0;
    for (i, r) in per_muscle.iter().enumerate() {
        if r[0].contains('_') {
            continue;
        }
        let standard = value(&r[1]);
        for c in 2..=4 {
            let v = value(&r[c]);
            let delta: f64 = r[c]
                .split('(')
                .nth(1)
                .unwrap()
                .trim_end_matches(')')
                .parse()
                .unwrap();
            assert!(
                (delta - (v - standard)).abs() <= 0.011,
                "{} column {c}",
                r[0]
            );
            let parts: Vec<f64> = per_muscle[i + 1..]
                .iter()
                .take_while(|p| p[0].contains('_'))
                .filter(|p| !p[c].is_empty())
                .map(|p| value(&p[c]))
                .collect();
            if !parts.is_empty() {
                assert_eq!(parts.len(), 2, "{}: a pair", r[0]);
                assert!(
                    (v - parts.iter().sum::<f64>()).abs() <= 0.011,
                    "{} pair sum",
                    r[0]
                );
                pairs += 1;
            }
        }
    }
    assert_eq!(pairs, 3, "RECT, HAMS and GAST pairs");
    // The four designs' RMSDs against the reference, one row each.
    let rmsd = table(&report, "| model | ankle_moment | crank_torque");
    assert_eq!(
        rmsd.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        models
    );
    seed_items(&out, &report, &models);
    realism_gate(&out, &report, &models);
    starts(&out, &report, &models);
    matching_shares(&out, &report, &models);
    other_criteria(&out, &report, &models);
    side_by_side(&out, &report, &models);
    agreement(&out);
}

/// `--compare-with`: a second study (two starts, ACT10 only) sets its verdicts beside the
/// first study's, design by design; "same conclusion" follows from the two verdicts, and a
/// directory that is not a finished study is refused before any solve.
fn agreement(first: &Path) {
    let second = Scratch::absent("study-two-second");
    pedalopt_ok([
        "study",
        "two",
        "--nodes",
        "6",
        "--starts",
        "2",
        "--other-criteria",
        "ENERGY",
        "--anneal-evaluations",
        "1",
        "--anneal-max-evaluations",
        "2",
        "--compare-with",
        first.to_str().unwrap(),
        "--out",
        second.to_str().unwrap(),
    ]);
    let report = std::fs::read_to_string(second.join("report.md")).unwrap();
    assert!(report.contains("## The designs under other criteria: ENERGY"));
    annealing_arm(&second, &report);
    conclusion(&report);
    let rows = table(
        &report,
        "| criterion | design | this study | the other study | same conclusion |",
    );
    // ACT10 and ENERGY (both studies solved it), three designs each.
    assert_eq!(rows.len(), 6, "{rows:?}");
    assert_eq!(
        rows.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        ["ACT10", "ACT10", "ACT10", "ENERGY", "ENERGY", "ENERGY"]
    );
    let rows: Vec<Vec<String>> = rows.into_iter().map(|r| r[1..].to_vec()).collect();
    let class = |cell: &str| -> String {
        let verdict = cell.split_once(", ").unwrap().1;
        if verdict.starts_with("no detectable") {
            "none".into()
        } else {
            verdict.split(' ').next().unwrap().to_string()
        }
    };
    let mut same = 0;
    for r in &rows {
        let expected = class(&r[1]) == class(&r[2]);
        assert_eq!(r[3], if expected { "yes" } else { "no" }, "{r:?}");
        same += usize::from(expected);
    }
    assert!(
        report.contains(&format!(
            "reach the same conclusion for {same} of 6 comparisons"
        )),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&second);
    // Not a study: refused, nothing written.
    let bad = support::cli::pedalopt([
        "study",
        "two",
        "--nodes",
        "6",
        "--compare-with",
        "/nonexistent-study",
        "--out",
        second.to_str().unwrap(),
    ]);
    assert_eq!(bad.status.code(), Some(2), "{}", support::cli::stderr(&bad));
    assert!(support::cli::stderr(&bad).contains("--compare-with /nonexistent-study"));
    assert!(!second.exists());
}

/// The annealing arm (two seeds per model from 1 evaluation per run, doubled once at most):
/// every row's numbers are its runs' `summary.json`, the agreement column follows from them,
/// a model gets a second budget exactly when the first disagreed, and designs are compared
/// only where both models' seeds agree.
fn annealing_arm(out: &Path, report: &str) {
    let rows = table(report, "| model | evaluations per run | seed A");
    let models = ["standard", "rect10", "hams10", "gast10"];
    let read = |m: &str, e: &str, seed: u64| -> (f64, f64) {
        let dir = out.join("anneal").join(m).join(format!("e{e}-s{seed}"));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        (
            s["metabolic_power_w"].as_f64().unwrap(),
            s["objective"].as_f64().unwrap(),
        )
    };
    let mut agreed = Vec::new();
    for m in models {
        let mine: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == m).collect();
        assert!(!mine.is_empty() && mine.len() <= 2, "{m}: {mine:?}");
        for (k, r) in mine.iter().enumerate() {
            assert_eq!(r[1], ["1", "2"][k], "{m}");
            let ((a, ja), (b, jb)) = (read(m, &r[1], 1), read(m, &r[1], 2));
            assert!(r[2].contains(&format!("{a:.1}")), "{m}: {} vs {a}", r[2]);
            assert!(r[3].contains(&format!("{b:.1}")), "{m}: {} vs {b}", r[3]);
            assert!(r[2].contains(&format!("{ja:.4}")), "{m}: {} vs {ja}", r[2]);
            let d = (a - b).abs() / a.min(b);
            let dj = (ja - jb).abs() / ja.min(jb);
            assert_eq!(r[4], format!("{:.2} %", 100.0 * d));
            assert_eq!(r[5], format!("{:.2} %", 100.0 * dj));
            let met = !r[2].ends_with("NOT met") && !r[3].ends_with("NOT met");
            let agree = met && d <= 0.01 && dj <= 0.01;
            assert_eq!(r[6], if agree { "yes" } else { "no" }, "{r:?}");
            // A second budget follows a disagreement, and only then.
            if k == 0 {
                assert_eq!(mine.len() == 2, !agree, "{m}");
            }
        }
        agreed.push(mine.last().unwrap()[6] == "yes");
    }
    let verdicts = table(
        report,
        "| model | mean metabolic power [W] | Δ vs standard | verdict |",
    );
    assert_eq!(verdicts.len(), 4);
    for (k, r) in verdicts.iter().enumerate().skip(1) {
        assert_eq!(
            r[3].starts_with("not compared"),
            !(agreed[0] && agreed[k]),
            "{r:?}"
        );
    }
}

/// STRESS10 and ENERGY (the default other criteria) on every model from five starts each: one
/// row per criterion and model with its best start's metabolic power and the difference from
/// the standard model's, read back from `<criterion>/<model>/starts.json` and the best start's
/// `summary.json`.
fn other_criteria(out: &Path, report: &str, models: &[&str]) {
    let rows = table(report, "| criterion | model | status |");
    assert_eq!(rows.len(), 2 * models.len(), "{rows:?}");
    for criterion in ["STRESS10", "ENERGY"] {
        let metabolic = |m: &str| -> f64 {
            let dir = best_start(&out.join(criterion), m);
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                    .unwrap();
            assert_eq!(s["criterion"], criterion, "{}", dir.display());
            s["metabolic_power_w"].as_f64().unwrap()
        };
        let base = metabolic(models[0]);
        for m in models {
            let starts: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(out.join(criterion).join(m).join("starts.json")).unwrap(),
            )
            .unwrap();
            assert_eq!(
                starts["starts"].as_array().unwrap().len(),
                5,
                "{criterion} {m}"
            );
            let row = rows
                .iter()
                .find(|r| r[0] == criterion && r[1] == *m)
                .unwrap_or_else(|| panic!("row {criterion} {m}"));
            let v = metabolic(m);
            assert_eq!(row[3], format!("{v:.1}"), "{criterion} {m}");
            assert_eq!(row[4], format!("{:+.1} %", 100.0 * (v - base) / base));
            if *m != models[0] {
                assert!(
                    ["cheaper", "costlier", "no detectable"]
                        .iter()
                        .any(|w| row[6].starts_with(w)),
                    "{criterion} {m}: {}",
                    row[6]
                );
            }
        }
    }
}

/// The side-by-side section: one row per criterion and model with the best start's metabolic
/// power; ACT10's transferred energies equal the energy-transfer section's; the per-muscle
/// metabolic differences add up to each design's difference in muscle metabolic power × the
/// revolution's duration.
fn side_by_side(out: &Path, report: &str, models: &[&str]) {
    let rows = table(
        report,
        "| criterion | model | metabolic power [W] | Δ vs standard |",
    );
    assert_eq!(rows.len(), 3 * models.len(), "{rows:?}");
    let summary = |criterion: &str, m: &str| -> serde_json::Value {
        let root = if criterion == "ACT10" {
            out.to_path_buf()
        } else {
            out.join(criterion)
        };
        serde_json::from_str(
            &std::fs::read_to_string(best_start(&root, m).join("summary.json")).unwrap(),
        )
        .unwrap()
    };
    let joints = table(report, "| model | joint | joint power net");
    for criterion in ["ACT10", "STRESS10", "ENERGY"] {
        for m in models {
            let row = rows
                .iter()
                .find(|r| r[0] == criterion && r[1] == *m)
                .unwrap_or_else(|| panic!("row {criterion} {m}"));
            let s = summary(criterion, m);
            assert_eq!(
                row[2],
                format!("{:.1}", s["metabolic_power_w"].as_f64().unwrap()),
                "{criterion} {m}"
            );
            if criterion == "ACT10" {
                // The same integrals, at 0.01 J there and 0.1 J here.
                let cells: Vec<f64> = row[6].split(" / ").map(|c| c.parse().unwrap()).collect();
                assert_eq!(cells.len(), 3, "{}", row[6]);
                for (j, got) in ["hip", "knee", "ankle"].iter().zip(cells) {
                    let r = joints
                        .iter()
                        .find(|r| r[0] == *m && r[1] == *j)
                        .unwrap_or_else(|| panic!("joint row {m} {j}"));
                    let v: f64 = r[6].parse().unwrap();
                    assert!((got - v).abs() <= 0.0501, "{m} {j}: {got} vs {v}");
                }
            }
        }
    }
    let diffs = table(report, "| muscle | rect10 ACT10 |");
    let head = report
        .lines()
        .find(|l| l.starts_with("| muscle | rect10 ACT10 |"))
        .unwrap();
    let columns: Vec<String> = head
        .split('|')
        .map(|c| c.trim().to_string())
        .filter(|c| !c.is_empty())
        .collect();
    let total = diffs
        .iter()
        .find(|r| r[0] == "**total**")
        .expect("total row");
    for (k, col) in columns.iter().enumerate().skip(1) {
        let (design, criterion) = col.split_once(' ').unwrap();
        let s = summary(criterion, design);
        let b = summary(criterion, models[0]);
        // The revolution lasts 60 / 80 rpm = 0.75 s (the mesh's fixed period).
        let period = s["revolution"]["duration_s"].as_f64().unwrap();
        assert!((period - 0.75).abs() < 1e-12, "{period}");
        let want = (s["revolution"]["muscle_metabolic_power_w"]
            .as_f64()
            .unwrap()
            - b["revolution"]["muscle_metabolic_power_w"]
                .as_f64()
                .unwrap())
            * period;
        let got: f64 = total[k].trim_matches('*').parse().unwrap();
        // The table rounds to 0.1 J.
        assert!(
            (got - want).abs() <= 0.051,
            "{col}: total {got} J against {want} J"
        );
        let sum: f64 = diffs
            .iter()
            .filter(|r| !r[0].starts_with("**") && r[0] != "largest two" && !r[0].starts_with("Σ"))
            .map(|r| r[k].parse::<f64>().unwrap_or(0.0))
            .sum();
        assert!(
            (sum - got).abs() <= 0.05 * diffs.len() as f64,
            "{col}: rows {sum} vs total {got}"
        );
    }
}

/// The matching-torque shares of each biarticular muscle (right leg), recomputed from the
/// time series by the trapezoidal rule: of the active time (activation ≥ 0.05), of the seed's
/// window (excitation or activation ≥ 0.05) and of the whole cycle (the net moments alone),
/// equal to the summary's and to the report's cells.
fn matching_shares(out: &Path, report: &str, models: &[&str]) {
    let rows = table(report, "| model | muscle | joint | + [J]");
    let mut checked = 0;
    for model in models {
        let dir = best_start(out, model);
        let ts = read_csv(&dir.join("timeseries.csv"));
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let t = &ts["time_s"];
        for (muscle, joints) in [
            ("RECT", ["hip", "knee"]),
            ("HAMS", ["hip", "knee"]),
            ("GAST", ["knee", "ankle"]),
        ] {
            let m = format!("{muscle}_r");
            if !ts.contains_key(&format!("{m}_activation")) {
                continue;
            }
            let matching: Vec<f64> = (0..t.len())
                .map(|i| {
                    let all = joints.iter().all(|j| {
                        ts[&format!("{m}_{j}_moment_nm")][i] * ts[&format!("{j}_moment_nm_r")][i]
                            > 0.0
                    });
                    f64::from(u8::from(all))
                })
                .collect();
            let a = &ts[&format!("{m}_activation")];
            let u = &ts[&format!("{m}_excitation")];
            let active: Vec<f64> = a.iter().map(|&x| f64::from(u8::from(x >= 0.05))).collect();
            let window: Vec<f64> = a
                .iter()
                .zip(u)
                .map(|(&x, &e)| f64::from(u8::from(x >= 0.05 || e >= 0.05)))
                .collect();
            let both =
                |w: &[f64]| -> Vec<f64> { w.iter().zip(&matching).map(|(a, b)| a * b).collect() };
            let share_active = trapezoid(t, &both(&active)) / trapezoid(t, &active);
            let share_window = trapezoid(t, &both(&window)) / trapezoid(t, &window);
            let share_cycle = trapezoid(t, &matching) / (t[t.len() - 1] - t[0]);
            let stored = &summary["revolution"]["muscles"][&m];
            for (field, ours) in [
                ("matching_torque_share", share_active),
                ("matching_torque_share_excitation_window", share_window),
                ("matching_net_moments_cycle_share", share_cycle),
            ] {
                let v = stored[field]
                    .as_f64()
                    .unwrap_or_else(|| panic!("{model} {m} {field}"));
                assert!(
                    (v - ours).abs() < 1e-9,
                    "{model} {m} {field}: {v} vs {ours}"
                );
            }
            let row = rows
                .iter()
                .find(|r| r[0] == *model && r[1] == muscle && !r[6].is_empty())
                .unwrap_or_else(|| panic!("row {model} {muscle}"));
            for (c, v) in [(6, share_active), (7, share_window), (9, share_cycle)] {
                assert_eq!(
                    row[c],
                    format!("{:.1} %", 100.0 * v),
                    "{model} {muscle} column {c}"
                );
            }
            checked += 1;
        }
    }
    // Three biarticular muscles in the standard model, two in each design.
    assert_eq!(checked, 3 + 2 * (models.len() - 1));
}

/// The seed's figures and tables drawn or listed by the report: the experimental band on the
/// four-model kinematics/kinetics figure (Fig. 7.1), the designs over the standard model's
/// pedal-force vectors (Fig. 7.9), the split muscles' parts in the timing and activation
/// charts (Figs. 7.6, 7.7) and the peak-activation table, and every per-muscle number of the
/// seed file beside ours, recomputed here from each model's `summary.json`.
/// The realism gate: each design's TRACKING change and its mean strength along the standard
/// model's TRACKING trajectory, recomputed here from the gate's result files and the model
/// files, and its verdict following from the tolerances (10 %, ±5 %), in the gate's table and
/// in the metabolic table.
fn realism_gate(out: &Path, report: &str, models: &[&str]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gate = table(report, "| design | TRACKING objective |");
    assert_eq!(gate.len(), models.len(), "{gate:?}");
    let objective = |m: &str| {
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join("gate").join(m).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(s["criterion"], "TRACKING");
        s["objective"].as_f64().unwrap()
    };
    let ts = read_csv(&out.join("gate").join(models[0]).join("timeseries.csv"));
    // Every point of the solution once: the last row closes the revolution (crank at 360°).
    let rows = ts["hip_angle_deg_r"].len();
    assert_eq!(
        ts["crank_angle_deg"][rows - 1] - ts["crank_angle_deg"][0],
        360.0
    );
    let postures: Vec<[f64; 3]> = (0..rows - 1)
        .map(|i| {
            [
                ts["hip_angle_deg_r"][i].to_radians(),
                ts["knee_angle_deg_r"][i].to_radians(),
                ts["ankle_angle_deg_r"][i].to_radians(),
            ]
        })
        .collect();
    let strength = |m: &str| {
        let model =
            pedalopt::model::Model::load(&root.join("models").join(format!("{m}.toml"))).unwrap();
        let sys = pedalopt::system::System::new(model);
        let mut sum = [0.0; 6];
        for b in &postures {
            let s = pedalopt::strength::joint_strength(&sys, b);
            for k in 0..6 {
                sum[k] += s[k / 2][k % 2].abs();
            }
        }
        sum.map(|x| x / postures.len() as f64)
    };
    let standard = strength(models[0]);
    let metabolic = table(report, "| model | whole-body metabolic power [W] |");
    for (row, m) in gate.iter().zip(models).skip(1) {
        assert_eq!(row[0], *m);
        let change = objective(m) / objective(models[0]) - 1.0;
        assert_eq!(row[2], format!("{:+.1} %", 100.0 * change), "{row:?}");
        let mine = strength(m);
        let mut ok = change.abs() <= 0.10;
        for k in 0..6 {
            let d = mine[k] / standard[k] - 1.0;
            assert_eq!(
                row[3 + k],
                format!("{:.1} N m ({:+.1} %)", mine[k], 100.0 * d),
                "{m}: {row:?}"
            );
            ok &= d.abs() <= 0.05;
        }
        assert_eq!(row[9], if ok { "passed" } else { "**failed**" }, "{row:?}");
        let verdict = &metabolic.iter().find(|r| r[0] == *m).unwrap()[9];
        assert_eq!(verdict.starts_with("passed"), ok, "{m}: {verdict}");
        if !ok {
            assert!(verdict.starts_with("**failed** ("), "{m}: {verdict}");
        }
    }
}

/// The folder of a model's best ACT10 start (its `starts.json`), whose run the report uses.
fn best_start(out: &Path, model: &str) -> std::path::PathBuf {
    let starts: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join(model).join("starts.json")).unwrap(),
    )
    .unwrap();
    let best = starts["best"].as_u64().unwrap() as usize;
    let folder = starts["starts"][best - 1]["folder"].as_str().unwrap();
    out.join(model).join(folder)
}

/// Five ACT10 starts per model (default, the model's TRACKING optimum, three perturbed), each
/// in its folder; the best is the converged start of lowest objective and is the model's run
/// in the report; the verdict follows from the metabolic spreads over the starts.
fn starts(out: &Path, report: &str, models: &[&str]) {
    let rows = table(report, "| model | start | from |");
    assert_eq!(rows.len(), 5 * models.len(), "{rows:?}");
    let metabolic = table(report, "| model | whole-body metabolic power [W] |");
    let mut spread = Vec::new();
    let mut best_power = Vec::new();
    for m in models {
        let mine: Vec<&Vec<String>> = rows.iter().filter(|r| r[0] == *m).collect();
        assert_eq!(mine.len(), 5, "{m}");
        assert_eq!(mine[0][2], "default");
        assert_eq!(mine[1][2], "optimum of TRACKING");
        assert!(
            mine[2..]
                .iter()
                .all(|r| r[2].starts_with("perturbed (seed "))
        );
        let starts: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(m).join("starts.json")).unwrap(),
        )
        .unwrap();
        let records = starts["starts"].as_array().unwrap();
        assert_eq!(records.len(), 5);
        let converged: Vec<&serde_json::Value> = records
            .iter()
            .filter(|r| r["converged"].as_bool().unwrap())
            .collect();
        let lowest = converged
            .iter()
            .map(|r| r["objective"].as_f64().unwrap())
            .fold(f64::INFINITY, f64::min);
        let best = starts["best"].as_u64().unwrap() as usize;
        let best_record = &records[best - 1];
        assert!(best_record["objective"].as_f64().unwrap() <= lowest * (1.0 + 1e-9));
        assert_eq!(mine[best - 1][7], "yes", "{m}");
        let folder = out.join(m).join(best_record["folder"].as_str().unwrap());
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap())
                .unwrap();
        let power = summary["metabolic_power_w"].as_f64().unwrap();
        let row = metabolic.iter().find(|r| r[0] == *m).unwrap();
        assert_eq!(
            row[1],
            format!("{power:.1}"),
            "{m}: the report's run is not the best start"
        );
        let powers: Vec<f64> = converged
            .iter()
            .map(|r| r["metabolic_power_w"].as_f64().unwrap())
            .collect();
        let max = powers.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = powers.iter().copied().fold(f64::INFINITY, f64::min);
        spread.push(max - min);
        best_power.push(power);
    }
    for (k, m) in models.iter().enumerate().skip(1) {
        let verdict = &metabolic.iter().find(|r| r[0] == *m).unwrap()[10];
        let delta = best_power[k] - best_power[0];
        let detectable = delta.abs() > 2.0 * (spread[0] + spread[k]);
        let word = if !detectable {
            "no detectable difference"
        } else if delta > 0.0 {
            "costlier"
        } else {
            "cheaper"
        };
        assert!(
            verdict.starts_with(word),
            "{m}: {verdict} (Δ {delta}, spreads {spread:?})"
        );
    }
}

fn seed_items(out: &Path, report: &str, models: &[&str]) {
    let svg = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
    assert!(svg("kinematics_kinetics.svg").contains("reference mean ± SD"));
    let overlaid = svg("pedal_force_vectors_overlaid.svg");
    for m in &models[1..] {
        assert!(overlaid.contains(&format!("{m} over standard")), "{m}");
    }
    for f in ["excitation_timing.svg", "activations.svg"] {
        let chart = svg(f);
        for part in ["rect10 RECT_KNEE", "hams10 HAMS_KNEE", "gast10 GAST_ANKLE"] {
            assert!(chart.contains(part), "{f}: {part}");
        }
    }
    let peaks_at = report
        .find("## Activation magnitudes")
        .expect("peak activation section");
    let peaks = table(
        &report[peaks_at..],
        "| muscle | standard | rect10 | hams10 | gast10 |",
    );
    assert_eq!(peaks.len(), 9, "one row per muscle of the standard model");
    // The seed file's per-muscle numbers, each with ours for both legs.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let seed: toml::Value =
        toml::from_str(&std::fs::read_to_string(root.join("data/seed/results.toml")).unwrap())
            .unwrap();
    let entries = seed["study_two"]["muscles"].as_array().unwrap();
    let rows = table(
        report,
        "| model | muscles | quantity | seed | ours, right leg |",
    );
    assert_eq!(rows.len(), entries.len());
    let summaries: BTreeMap<&str, serde_json::Value> = models
        .iter()
        .map(|m| {
            let text = std::fs::read_to_string(best_start(out, m).join("summary.json")).unwrap();
            (*m, serde_json::from_str(&text).unwrap())
        })
        .collect();
    let sum = |model: &str, muscles: &[toml::Value], leg: &str, quantity: &str| -> f64 {
        muscles
            .iter()
            .map(|n| {
                let m = &summaries[model]["revolution"]["muscles"]
                    [format!("{}{leg}", n.as_str().unwrap())];
                match quantity {
                    "metabolic_energy_j" => m["metabolic_energy_j"].as_f64().unwrap(),
                    "ce_work_positive_j" => m["ce_work_j"]["positive"].as_f64().unwrap(),
                    "ce_work_negative_j" => m["ce_work_j"]["negative"].as_f64().unwrap(),
                    "ce_work_net_j" => m["ce_work_j"]["net"].as_f64().unwrap(),
                    q => panic!("quantity {q}"),
                }
            })
            .sum()
    };
    for (e, r) in entries.iter().zip(&rows) {
        let model = e["model"].as_str().unwrap();
        let muscles = e["muscles"].as_array().unwrap();
        let standard = e
            .get("standard_muscles")
            .and_then(|v| v.as_array())
            .unwrap_or(muscles);
        let quantity = e["quantity"].as_str().unwrap();
        let kind = e["kind"].as_str().unwrap();
        assert_eq!(r[0], model);
        let value = e["seed"]["value"].as_float().unwrap();
        let cell = |c: &str| -> f64 { c.trim_end_matches(" %").parse().unwrap() };
        assert!((cell(&r[3]) - value).abs() < 1e-9, "{r:?}: seed value");
        assert!(r[6].contains(&format!(
            "PDF p. {}",
            e["seed"]["pdf_page"].as_integer().unwrap()
        )));
        for (leg, c) in [("_r", 4), ("_l", 5)] {
            let v = sum(model, muscles, leg, quantity);
            let b = || sum("standard", standard, leg, quantity);
            let (expected, tolerance) = match kind {
                "value" => (v, 0.006),
                "difference" => (v - b(), 0.006),
                "percent_difference" => (100.0 * (v - b()) / b().abs(), 0.06),
                k => panic!("kind {k}"),
            };
            assert!((cell(&r[c]) - expected).abs() <= tolerance, "{r:?} {leg}");
        }
    }
}

/// The conclusion restates the tables' verdicts: the counts and each design's ACT10 verdict
/// (from the metabolic table), each other criterion's, the annealing arm's outcome.
fn conclusion(report: &str) {
    let start = report
        .find("## Conclusion\n\n")
        .expect("a conclusion section");
    let end = start + report[start..].find("\n## Metabolic cost").unwrap();
    let text = &report[start..end];
    let metabolic = table(report, "| model | whole-body metabolic power [W] |");
    let class = |v: &str| {
        if v.starts_with("no detectable") {
            "no detectable difference".to_string()
        } else {
            v.split(' ').next().unwrap().to_string()
        }
    };
    let count = |word: &str| {
        metabolic[1..]
            .iter()
            .filter(|r| class(&r[10]) == word)
            .count()
    };
    assert!(
        text.contains(&format!(
            "{} of 3 designs are cheaper, {} costlier and {} not detectably different",
            count("cheaper"),
            count("costlier"),
            count("no detectable difference")
        )),
        "{text}"
    );
    let act = text.lines().find(|l| l.contains("under ACT10")).unwrap();
    for r in &metabolic[1..] {
        assert!(
            act.contains(&format!("{} {}, {}", r[0], r[3], r[10])),
            "{} not in {act}",
            r[0]
        );
    }
    if report.contains("## The designs under other criteria") {
        let rows = table(report, "| criterion | model | status |");
        for r in rows.iter().filter(|r| r[1] != "standard") {
            let line = text
                .lines()
                .find(|l| l.starts_with(&format!("Under {}:", r[0])))
                .unwrap_or_else(|| panic!("no sentence for {}", r[0]));
            assert!(
                line.contains(&format!("{} {}, {}", r[1], r[4], r[6])),
                "{line}"
            );
        }
    }
    if report.contains("## Annealing arm\n\nNot run") {
        assert!(text.contains("was not run"));
    } else {
        let rows = table(report, "| model | evaluations per run | seed A");
        let all_agree = ["standard", "rect10", "hams10", "gast10"]
            .iter()
            .all(|m| rows.iter().rfind(|r| &r[0] == m).unwrap()[6] == "yes");
        assert_eq!(
            text.contains("converged on every model"),
            all_agree,
            "{text}"
        );
        assert_eq!(text.contains("gives no verdict"), !all_agree, "{text}");
    }
}
