//! `pedalopt plot`: two collocation solves and a simulation in one set of figures, each with
//! its legend entry in every panel and the reference band where the reference has the channel;
//! bad input is refused by name before anything is written.

mod support;

use std::path::Path;
use std::process::Output;
use support::scratch::Scratch;

fn pedalopt(args: &[&std::ffi::OsStr]) -> Output {
    support::cli::pedalopt(args)
}

fn ok(args: &[&std::ffi::OsStr]) {
    support::cli::pedalopt_ok(args);
}

fn os(s: &str) -> &std::ffi::OsStr {
    std::ffi::OsStr::new(s)
}

fn solve(criterion: &str, out: &Path) {
    ok(&[
        os("solve"),
        os("models/standard.toml"),
        os("--criterion"),
        os(criterion),
        os("--nodes"),
        os("6"),
        os("--quiet"),
        os("--out"),
        out.as_os_str(),
    ]);
}

#[test]
fn several_results_share_one_set_of_figures() {
    let work = Scratch::new("plot");
    let (act, stress, sim) = (work.join("act"), work.join("stress"), work.join("sim"));
    solve("ACT", &act);
    solve("STRESS", &stress);
    ok(&[
        os("simulate"),
        os("models/standard.toml"),
        os("--excitations"),
        os("examples/excitation_blocks.toml"),
        os("--revolutions"),
        os("1"),
        os("--out"),
        sim.as_os_str(),
    ]);
    let figures = work.join("figures");
    ok(&[
        os("plot"),
        act.as_os_str(),
        stress.as_os_str(),
        sim.as_os_str(),
        os("--labels"),
        os("ACT10 N6,STRESS10 N6,blocks"),
        os("--out"),
        figures.as_os_str(),
    ]);
    // Panels per figure, and how many of them have a reference channel (pedal angle; crank
    // torque per leg, four pedal forces, three joint moments).
    for (file, panels, banded) in [
        ("kinematics.svg", 4, 1),
        ("kinetics.svg", 9, 8),
        ("activations.svg", 9, 0),
    ] {
        let svg = std::fs::read_to_string(figures.join(file)).unwrap();
        for label in ["ACT10 N6", "STRESS10 N6", "blocks"] {
            assert_eq!(
                svg.matches(&format!(">\n{label}\n</text>")).count(),
                panels,
                "{file}: legend entries of {label}"
            );
        }
        assert_eq!(
            svg.matches(">\nreference mean ± SD\n</text>").count(),
            banded,
            "{file}: reference bands"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(figures.join("summary.json")).unwrap())
            .unwrap();
    let inputs = summary["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 3);
    assert!(
        inputs[2]["timeseries"]
            .as_str()
            .unwrap()
            .ends_with("last_revolution/timeseries.csv"),
        "a simulation's last revolution is drawn"
    );

    // Refusals, each before anything is written.
    let out = pedalopt(&[
        os("plot"),
        act.as_os_str(),
        os("--out"),
        figures.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("refusing to replace"));
    let not_a_result = work.join("not_a_result");
    std::fs::create_dir_all(&not_a_result).unwrap();
    let fresh = work.join("fresh");
    let out = pedalopt(&[
        os("plot"),
        act.as_os_str(),
        not_a_result.as_os_str(),
        os("--out"),
        fresh.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not_a_result") && err.contains("holds no timeseries.csv"),
        "{err}"
    );
    let out = pedalopt(&[
        os("plot"),
        act.as_os_str(),
        stress.as_os_str(),
        os("--labels"),
        os("only one"),
        os("--out"),
        fresh.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--labels gives 1 labels for 2 results"));
    assert!(!fresh.exists(), "a refused plot leaves no directory");
}
