//! `timeseries.csv` has exactly the columns `docs/TIMESERIES.md` lists, in that order, and its
//! power columns balance: per muscle MTU = CE + PE + SEE power, and per leg the muscles'
//! joint powers sum to their MTU powers (a biarticular muscle's power split over its joints).

mod support;

use std::path::Path;
use support::cli::solve_standard;
use support::scratch::Scratch;

fn documented_patterns(doc: &str) -> Vec<String> {
    // The first cell of every table row: one or more `name` patterns.
    let mut out = Vec::new();
    for line in doc.lines() {
        let Some(rest) = line.strip_prefix("| `") else {
            continue;
        };
        let cell = rest.split(" |").next().unwrap();
        for part in format!("`{cell}").split(", ") {
            out.push(part.trim_matches('`').to_string());
        }
    }
    out
}

fn expand(pattern: &str, muscles: &[String]) -> Vec<String> {
    let mut names = vec![pattern.to_string()];
    let mut sub = |key: &str, values: &[String]| {
        names = names
            .iter()
            .flat_map(|n| {
                if n.contains(key) {
                    values.iter().map(|v| n.replace(key, v)).collect()
                } else {
                    vec![n.clone()]
                }
            })
            .collect();
    };
    sub("{muscle}", muscles);
    sub("{joint}", &["hip".into(), "knee".into(), "ankle".into()]);
    names
}

#[test]
fn columns_are_the_documented_ones_and_powers_balance() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Scratch::absent("timeseries");
    solve_standard("ACT", 8, &out);
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 16);

    // The documented columns, expanded: the crank, then per leg, then per muscle.
    let doc = std::fs::read_to_string(root.join("docs/TIMESERIES.md")).unwrap();
    let patterns = documented_patterns(&doc);
    let muscle_names: Vec<String> = header
        .iter()
        .filter_map(|h| h.strip_suffix("_excitation"))
        .map(String::from)
        .collect();
    assert_eq!(muscle_names.len(), 18, "9 muscles per leg");
    let mut expected: Vec<String> = Vec::new();
    let leg_start = patterns.iter().position(|p| p.contains("{s}")).unwrap();
    let muscle_start = patterns
        .iter()
        .position(|p| p.contains("{muscle}"))
        .unwrap();
    expected.extend(patterns[..leg_start].iter().cloned());
    for s in ["r", "l"] {
        // Per leg, each table row is expanded over the joints where it has {joint}; rows
        // with {joint} in a group of three (angles, moments) are written joint by joint.
        let leg: Vec<String> = patterns[leg_start..muscle_start]
            .iter()
            .map(|p| p.replace("{s}", s))
            .collect();
        let by_joint = |group: &[String]| -> Vec<String> {
            ["hip", "knee", "ankle"]
                .iter()
                .flat_map(|j| group.iter().map(move |p| p.replace("{joint}", j)))
                .collect()
        };
        // File order: angles; pedal angle; pedal forces; crank torque; (net, passive) per
        // joint; (velocity, muscle moment, power, muscle power) per joint.
        expected.extend(by_joint(&leg[0..1]));
        expected.extend(leg[1..7].iter().cloned());
        expected.extend(by_joint(&leg[7..9]));
        expected.extend(by_joint(&leg[9..13]));
    }
    for m in &muscle_names {
        for p in &patterns[muscle_start..] {
            expected.extend(expand(p, std::slice::from_ref(m)));
        }
    }
    assert_eq!(
        header, expected,
        "timeseries.csv columns against docs/TIMESERIES.md"
    );

    // Power balance at every point.
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for row in &rows {
        for m in &muscle_names {
            let mtu = row[col(&format!("{m}_mtu_power_w"))];
            let parts = row[col(&format!("{m}_ce_power_w"))]
                + row[col(&format!("{m}_pe_power_w"))]
                + row[col(&format!("{m}_see_power_w"))];
            let force = row[col(&format!("{m}_force_n"))].abs();
            assert!(
                (mtu - parts).abs() <= 1e-6 * (1.0 + force),
                "{m}: MTU power {mtu} vs CE + PE + SEE {parts}"
            );
        }
        for s in ["r", "l"] {
            let joints: f64 = ["hip", "knee", "ankle"]
                .iter()
                .map(|j| row[col(&format!("{j}_muscle_power_w_{s}"))])
                .sum();
            let mtus: f64 = muscle_names
                .iter()
                .filter(|m| m.ends_with(&format!("_{s}")))
                .map(|m| row[col(&format!("{m}_mtu_power_w"))])
                .sum();
            assert!(
                (joints - mtus).abs() <= 1e-6 * (1.0 + mtus.abs()),
                "leg {s}: joint muscle powers {joints} vs MTU powers {mtus}"
            );
            for j in ["hip", "knee", "ankle"] {
                let moment: f64 = muscle_names
                    .iter()
                    .filter(|m| m.ends_with(&format!("_{s}")))
                    .map(|m| row[col(&format!("{m}_{j}_moment_nm"))])
                    .sum();
                let total = row[col(&format!("{j}_muscle_moment_nm_{s}"))];
                assert!((moment - total).abs() <= 1e-9 * (1.0 + total.abs()));
            }
        }
    }
}
