//! `pedalopt study one` at a small mesh: the report's acceptance column applies the seed's rule
//! (average RMSD within 2 SD, Ch. 6 Methods) to the numbers in the same row, and lists exactly
//! the channels above 2 SD; the stored seed values include the TRACKING pedal angle (0.73 SD,
//! the seed's Fig. 6.1); the ranked criteria are drawn in one set of overlay figures.

mod support;

use support::cli::pedalopt_ok;
use support::scratch::Scratch;

/// `pedalopt study one` at N = 6 without the annealing cross-check: its directory and
/// `report.md`.
fn study_one_report(scratch: &str, extra: &[&str]) -> (Scratch, String) {
    let out = Scratch::absent(scratch);
    let mut args = vec!["study", "one", "--nodes", "6", "--anneal-evaluations", "0"];
    args.extend_from_slice(extra);
    args.extend(["--out", out.to_str().unwrap()]);
    pedalopt_ok(args);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    (out, report)
}

#[test]
fn study_one_acceptance_column_follows_the_row() {
    let (out, report) = study_one_report("study-one", &[]);
    let lines: Vec<&str> = report.lines().collect();
    let head = lines
        .iter()
        .position(|l| l.starts_with("| criterion | crank torque"))
        .expect("the RMSD table");
    let names = ["crank torque", "pedal angle", "hip", "knee", "ankle"];
    let mut rows = 0;
    for line in lines[head + 2..].iter().take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let value = |c: &str| c.split(' ').next().unwrap().parse::<f64>().unwrap();
        let channels: Vec<f64> = (2..7).map(|i| value(cells[i])).collect();
        let average: f64 = cells[7].parse().unwrap();
        let (verdict, listed) = cells[8].split_once("; ").unwrap();
        assert_eq!(verdict == "yes", average <= 2.0, "{line}");
        let above: Vec<&str> = names
            .iter()
            .zip(&channels)
            .filter(|(_, v)| **v > 2.0)
            .map(|(n, _)| *n)
            .collect();
        let expected = if above.is_empty() {
            "none".to_string()
        } else {
            above.join(", ")
        };
        assert_eq!(listed, expected, "{line}");
        if cells[1] == "TRACKING" {
            assert!(cells[3].contains("(seed 0.73)"), "{line}");
        }
        rows += 1;
    }
    assert_eq!(rows, 10, "ten criteria in the table");
    // The six ranked criteria in one set of overlay figures, each with its legend entry in
    // every panel (kinematics: 4 panels, kinetics: 9), and the report names the files.
    for (file, panels) in [
        ("overlay_kinematics.svg", 4),
        ("overlay_kinetics.svg", 9),
        ("overlay_activations.svg", 9),
    ] {
        let svg = std::fs::read_to_string(out.join(file)).unwrap();
        for label in [
            "TRACKING",
            "STRESS10",
            "ACT10",
            "ENERGY",
            "SMOOTH-ENERGY",
            "FDOT",
        ] {
            assert_eq!(
                svg.matches(&format!(">\n{label}\n</text>")).count(),
                panels,
                "{file}: {label}"
            );
        }
        assert!(
            report.contains(&format!("`{file}`")),
            "the report names {file}"
        );
    }
}

/// The report names the model it was made with (it said "standard model" and listed the
/// standard model's sources whatever `--model` was).
#[test]
fn study_one_report_names_its_model() {
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/park2022.toml");
    let (_out, report) = study_one_report("study-one-park", &["--model", model.to_str().unwrap()]);
    let title = report.lines().next().unwrap();
    assert_eq!(
        title,
        "# Study One: criteria for submaximal pedaling (model `park2022`, 80 rpm, 200 W)"
    );
    assert!(!report.contains("standard model") && !report.contains("gait10dof18musc"));
    assert!(report.contains("- The model (`park2022`: Park 2022 pedaling model"));
}
