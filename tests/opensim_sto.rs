//! A solve's OpenSim storage files (`solution.sto`, `states.sto`, `controls.sto`; layout in
//! docs/OPENSIM.md) read back: the header counts match the columns, and every column holds
//! the solve's own values (from `solution.json` and `timeseries.csv`) at the same times.

mod support;

use pedalopt::io::sto::read_sto;
use std::path::Path;
use support::cli::solve_standard;
use support::scratch::Scratch;

fn csv_column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("{name}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn sto_files_read_back_to_the_solution() {
    let out = Scratch::absent("sto");
    solve_standard("ACT", 8, &out);
    let sol: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    let vars: Vec<String> = sol["variables"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let points: Vec<Vec<f64>> = sol["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            p.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect();
    let var = |name: &str| -> Vec<f64> {
        let k = vars
            .iter()
            .position(|v| v == name)
            .unwrap_or_else(|| panic!("{name}"));
        points.iter().map(|p| p[k]).collect()
    };
    let times: Vec<f64> = sol["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();

    let traj = read_sto(&out.join("solution.sto")).unwrap();
    let states = read_sto(&out.join("states.sto")).unwrap();
    let controls = read_sto(&out.join("controls.sto")).unwrap();
    // Header counts: 1 + 2 × 3 joint coordinates with speeds + 18 muscles × (activation,
    // fibre length) states, 18 excitation controls.
    let ns: usize = traj.header_value("num_states").unwrap().parse().unwrap();
    let nc: usize = traj.header_value("num_controls").unwrap().parse().unwrap();
    assert_eq!((ns, nc), (2 + 12 + 36, 18));
    assert_eq!(traj.columns.len(), 1 + ns + nc);
    assert_eq!(traj.header_value("inDegrees"), Some("no"));
    assert_eq!(states.columns, traj.columns[..1 + ns].to_vec());
    assert_eq!(controls.columns[1..], traj.columns[1 + ns..]);
    // The solution's points, then the revolution closed at t = T (the periodic end point, as
    // timeseries.csv has it).
    let t = traj.column("time").unwrap();
    assert_eq!(t[..times.len()], times[..]);
    assert_eq!(t.len(), times.len() + 1);
    assert_eq!(t[times.len()], sol["period_s"].as_f64().unwrap());
    assert_eq!(states.rows.len(), t.len());
    let n = times.len();

    // States and controls are the solution's values.
    let first = |name: &str, table: &pedalopt::io::sto::StoTable| -> Vec<f64> {
        table.column(name).unwrap()[..n].to_vec()
    };
    assert_eq!(
        first("/jointset/ground_crank/crank_angle/value", &traj),
        var("q[theta]")
    );
    assert_eq!(
        first("/jointset/ground_crank/crank_angle/speed", &traj),
        var("v[theta]")
    );
    assert_eq!(
        first("/forceset/glut_max_r/activation", &traj),
        var("activation[GMAX_r]")
    );
    assert_eq!(
        first("/forceset/glut_max_l/activation", &states),
        var("activation[GMAX_l]")
    );
    assert_eq!(
        first("/forceset/tib_ant_r", &controls),
        var("excitation[TIBA_r]")
    );
    // The closing row is the first one a revolution later.
    let theta = traj
        .column("/jointset/ground_crank/crank_angle/value")
        .unwrap();
    assert!(
        (theta[n] - theta[0] - 2.0 * std::f64::consts::PI).abs() < 1e-9,
        "{}",
        theta[n]
    );
    // Fibre length in metres: l̃ × L_opt (GMAX: 0.147 m in the standard model).
    let lf = traj.column("/forceset/glut_max_r/fiber_length").unwrap();
    for (a, b) in lf[..n].iter().zip(var("fibre_length[GMAX_r]")) {
        assert!((a - b * 0.147).abs() <= 1e-15, "{a} {b}");
    }
    // Joint angles are the time series' (degrees there, radians here).
    let ts = out.join("timeseries.csv");
    for (col, sto) in [
        ("knee_angle_deg_r", "/jointset/knee_r/knee_angle_r/value"),
        ("hip_angle_deg_l", "/jointset/hip_l/hip_flexion_l/value"),
        ("ankle_angle_deg_r", "/jointset/ankle_r/ankle_angle_r/value"),
    ] {
        let a = csv_column(&ts, col);
        let b = traj.column(sto).unwrap();
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x.to_radians() - y).abs() < 1e-9,
                "{col}: {x} deg vs {y} rad"
            );
        }
    }
    let knee_speed = traj.column("/jointset/knee_r/knee_angle_r/speed").unwrap();
    for (x, y) in csv_column(&ts, "knee_velocity_rad_s_r")
        .iter()
        .zip(&knee_speed)
    {
        assert!((x - y).abs() < 1e-9, "{x} {y}");
    }
}
