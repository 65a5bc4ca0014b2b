//! The Park 2022 pedaling-model path geometry (`data/geometry/park2022_paths.toml`):
//!
//! - it is the extract `data/geometry/park2022_pedaling_model_extract.txt` number by number
//!   (points, moving-point splines and scales, path wraps, wrap cylinders, knee transform), and
//!   its joint locations are `data/SOURCES.md` §4c's;
//! - it loads, maps pedalopt's 9 muscles, crosses the right joints, and its moment arms have
//!   anatomical signs;
//! - the polynomial fit over the Park model's `[path_fit]` ranges meets the acceptance target
//!   (length RMS ≤ 1 mm, moment-arm RMS ≤ 2 mm) for every muscle, and those ranges end before
//!   the posture where the rectus's wrap hops to the next path segment (the geometry is not
//!   smooth there, and the rectus turns knee flexor).

mod support;

use pedalopt::pathfit::{FitReport, Geometry, Joint, JointAngles, run_fit_paths};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::OnceLock;
use support::scratch::Scratch;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn geometry_path() -> PathBuf {
    root().join("data/geometry/park2022_paths.toml")
}

fn geometry() -> &'static Geometry {
    static G: OnceLock<Geometry> = OnceLock::new();
    G.get_or_init(|| Geometry::load(&geometry_path()).expect("geometry loads"))
}

fn report() -> &'static FitReport {
    static R: OnceLock<FitReport> = OnceLock::new();
    R.get_or_init(|| {
        run_fit_paths(
            &root().join("models/park2022.toml"),
            &geometry_path(),
            false,
        )
        .expect("fit runs")
    })
}

fn floats(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

fn num(v: &toml::Value) -> f64 {
    v.as_float()
        .or(v.as_integer().map(|i| i as f64))
        .unwrap_or_else(|| panic!("not a number: {v}"))
}

fn toml_floats(v: &toml::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(num).collect()
}

fn between<'a>(s: &'a str, start: &str, end: &str) -> &'a str {
    let a = s.find(start).unwrap_or_else(|| panic!("{start} in {s}")) + start.len();
    let b = a + s[a..].find(end).unwrap();
    &s[a..b]
}

#[test]
fn geometry_file_is_the_extract_number_by_number() {
    let extract =
        std::fs::read_to_string(root().join("data/geometry/park2022_pedaling_model_extract.txt"))
            .unwrap();
    let file: toml::Table = std::fs::read_to_string(geometry_path())
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(
        file["provenance"]["commit"].as_str(),
        Some("6c5e5d582738274545b612aa5ea5e238f95709a1")
    );
    assert!(extract.starts_with(
        "# Extract from sangsoopark1739/pedaling_DC_OpenSim @6c5e5d582738274545b612aa5ea5e238f95709a1 \
         MatlabCode/Model/Pedaling_Model.osim"
    ));

    // Muscles: points, moving-point splines, path wraps, in order.
    let muscles = file["muscle"].as_array().unwrap();
    let blocks: Vec<&str> = extract
        .split("\nMUSCLE ")
        .skip(1)
        .map(|b| b.split("\n\n").next().unwrap())
        .collect();
    assert_eq!(blocks.len(), 9);
    assert_eq!(muscles.len(), blocks.len());
    let mut checked_points = 0;
    let mut checked_splines = 0;
    for (m, block) in muscles.iter().zip(&blocks) {
        let mut lines = block.lines();
        let name = lines.next().unwrap().trim();
        assert_eq!(m["opensim_name"].as_str().unwrap(), name);
        let points = m["point"].as_array().unwrap();
        let mut pi = 0;
        let mut lines = lines.peekable();
        while let Some(line) = lines.next() {
            let line = line.trim();
            if let Some(rest) = line
                .strip_prefix("PathPoint ")
                .or(line.strip_prefix("MovingPathPoint "))
            {
                let t = &points[pi];
                pi += 1;
                let kind = line.split_whitespace().next().unwrap();
                let pname = rest.split_whitespace().next().unwrap();
                assert_eq!(t["type"].as_str().unwrap(), kind, "{name}");
                assert_eq!(t["name"].as_str().unwrap(), pname, "{name}");
                assert_eq!(
                    t["body"].as_str().unwrap(),
                    between(line, "body=", " "),
                    "{pname}"
                );
                if kind == "PathPoint" {
                    assert_eq!(
                        toml_floats(&t["location"]),
                        floats(line.split("loc=").nth(1).unwrap()),
                        "{pname}"
                    );
                } else {
                    // OpenSim's stored `location` of a moving point is not used (nor copied).
                    assert!(t.get("location").is_none());
                    for axis in ["x", "y", "z"] {
                        let s = lines.next().unwrap().trim();
                        assert!(s.starts_with(&format!("{axis}(")), "{s}");
                        let f = &t[axis];
                        assert_eq!(f["coordinate"].as_str(), Some(between(s, "(", ")")));
                        assert_eq!(f["function"].as_str(), Some("MultiplierFunction"));
                        assert_eq!(f["inner"].as_str(), Some("SimmSpline"));
                        assert_eq!(num(&f["scale"]), floats(between(s, "scale=", " "))[0]);
                        assert_eq!(toml_floats(&f["x"]), floats(between(s, "x=[", "]")));
                        assert_eq!(toml_floats(&f["y"]), floats(between(s, "y=[", "]")));
                        checked_splines += 1;
                    }
                }
                checked_points += 1;
            } else if let Some(w) = line.strip_prefix("wraps: ") {
                let wraps = m.get("wrap").and_then(|w| w.as_array());
                let expected: Vec<(String, String, Vec<i64>)> = w
                    .trim_matches(['[', ']'])
                    .split("), (")
                    .filter(|s| !s.is_empty())
                    .map(|s| {
                        let parts: Vec<&str> = s
                            .trim_matches(['(', ')'])
                            .split(", ")
                            .map(|p| p.trim_matches('\''))
                            .collect();
                        let range = parts[2]
                            .split_whitespace()
                            .map(|v| v.parse().unwrap())
                            .collect();
                        (parts[0].to_string(), parts[1].to_string(), range)
                    })
                    .collect();
                let got: Vec<(String, String, Vec<i64>)> = wraps
                    .map(|a| {
                        a.iter()
                            .map(|w| {
                                (
                                    w["object"].as_str().unwrap().to_string(),
                                    w["method"].as_str().unwrap().to_string(),
                                    w["range"]
                                        .as_array()
                                        .unwrap()
                                        .iter()
                                        .map(|v| v.as_integer().unwrap())
                                        .collect(),
                                )
                            })
                            .collect()
                    })
                    .unwrap_or_default();
                assert_eq!(got, expected, "{name}");
            }
        }
        assert_eq!(pi, points.len(), "{name}");
    }
    assert_eq!((checked_points, checked_splines), (30, 15));

    // Wrap cylinders.
    let wraps: BTreeMap<&str, &toml::Value> = file["wrap"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| (w["name"].as_str().unwrap(), w))
        .collect();
    let lines: Vec<&str> = extract
        .lines()
        .filter(|l| l.contains(" WrapCylinder "))
        .collect();
    assert_eq!(lines.len(), 22);
    assert_eq!(wraps.len(), lines.len());
    for l in lines {
        let f: Vec<&str> = l.split_whitespace().collect();
        let w = wraps[f[2]];
        assert_eq!(w["body"].as_str(), Some(f[0]));
        assert_eq!(w["type"].as_str(), Some("WrapCylinder"));
        assert_eq!(
            toml_floats(&w["xyz_rot"]),
            floats(between(l, "xyz_rot ", " transl"))
        );
        assert_eq!(
            toml_floats(&w["translation"]),
            floats(between(l, "transl ", " radius"))
        );
        assert_eq!(
            num(&w["radius"]),
            floats(between(l, "radius ", " length"))[0]
        );
        assert_eq!(
            num(&w["length"]),
            floats(between(l, "length ", " quadrant"))[0]
        );
        assert_eq!(w["quadrant"].as_str(), l.split("quadrant ").nth(1));
    }

    // Knee transform.
    let knee = file["joint"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"].as_str() == Some("walker_knee_r"))
        .unwrap();
    let axes: Vec<&str> = extract
        .lines()
        .filter(|l| l.starts_with("<TransformAxis name="))
        .collect();
    assert_eq!(axes.len(), 6);
    for l in axes {
        let name = between(l, "name=\"", "\"");
        let t = &knee[name];
        assert_eq!(
            toml_floats(&t["axis"]),
            floats(between(l, "<axis>", "</axis>"))
        );
        assert_eq!(
            t["coordinate"].as_str(),
            Some(between(l, "<coordinates>", "</coordinates>"))
        );
        let inner = if l.contains("<MultiplierFunction>") {
            assert_eq!(t["function"].as_str(), Some("MultiplierFunction"));
            assert_eq!(
                num(&t["scale"]),
                floats(between(l, "<scale>", "</scale>"))[0]
            );
            t["inner"].as_str().unwrap()
        } else {
            assert!(t.get("scale").is_none());
            t["function"].as_str().unwrap()
        };
        if l.contains("<SimmSpline>") {
            assert_eq!(inner, "SimmSpline");
            assert_eq!(toml_floats(&t["x"]), floats(between(l, "<x>", "</x>")));
            assert_eq!(toml_floats(&t["y"]), floats(between(l, "<y>", "</y>")));
        } else if l.contains("<LinearFunction>") {
            assert_eq!(inner, "LinearFunction");
            assert_eq!(
                toml_floats(&t["coefficients"]),
                floats(between(l, "<coefficients>", "</coefficients>"))
            );
        } else {
            assert_eq!(inner, "Constant");
            assert_eq!(
                num(&t["value"]),
                floats(between(l, "<value>", "</value>"))[0]
            );
        }
    }
}

#[test]
fn joint_locations_are_the_source_index_values() {
    let sources = std::fs::read_to_string(root().join("data/SOURCES.md")).unwrap();
    let section = between(&sources, "### 4c. Park model bodies", "\n\n");
    let file: toml::Table = std::fs::read_to_string(geometry_path())
        .unwrap()
        .parse()
        .unwrap();
    let joints = file["joint"].as_array().unwrap();
    let mut checked = 0;
    for row in section.lines().filter(|l| l.starts_with("| ")) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let Some(joint_name) = cells[5].split_whitespace().nth(1) else {
            continue;
        };
        if let Some(j) = joints
            .iter()
            .find(|j| j["name"].as_str() == Some(joint_name))
        {
            assert_eq!(j["child"].as_str(), Some(cells[1]), "{joint_name}");
            assert_eq!(
                j["type"].as_str(),
                cells[5].split_whitespace().next(),
                "{joint_name}"
            );
            assert_eq!(toml_floats(&j["location_in_parent"]), floats(cells[6]));
            checked += 1;
        }
    }
    assert_eq!(checked, 4, "hip_r, walker_knee_r, ankle_r, subtalar_r");
    // §2b: knee frames reoriented by (−π/2, π/2, π/2); knee range 0…2.443 rad.
    let knee = joints
        .iter()
        .find(|j| j["name"].as_str() == Some("walker_knee_r"))
        .unwrap();
    for side in ["orientation_in_parent", "orientation_in_child"] {
        let o = toml_floats(&knee[side]);
        let half_pi = std::f64::consts::FRAC_PI_2;
        for (v, e) in o.iter().zip([-half_pi, half_pi, half_pi]) {
            assert!((v - e).abs() < 1e-8, "{side}");
        }
    }
    let knee_range = file["coordinate"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"].as_str() == Some("knee_angle_r"))
        .map(|c| toml_floats(&c["range"]))
        .unwrap();
    assert_eq!(knee_range[0], 0.0);
    assert!((knee_range[1] - 2.443).abs() < 5e-4);
}

#[test]
fn nine_muscles_are_mapped_and_cross_the_right_joints() {
    let g = geometry();
    let expected = [
        ("GMAX", "glmax2_r", vec![Joint::Hip]),
        ("PSOA", "psoas_r", vec![Joint::Hip]),
        ("HAMS", "semimem_r", vec![Joint::Hip, Joint::Knee]),
        ("RECT", "recfem_r_NoPatella", vec![Joint::Hip, Joint::Knee]),
        ("BFSH", "bfsh140_r", vec![Joint::Knee]),
        ("VAST", "vaslat140_r_NoPatella", vec![Joint::Knee]),
        ("GAST", "gasmed_r", vec![Joint::Knee, Joint::Ankle]),
        ("SOLE", "soleus_r", vec![Joint::Ankle]),
        ("TIBA", "tibant_r", vec![Joint::Ankle]),
    ];
    assert_eq!(g.muscle_map().len(), 9);
    for (name, opensim, joints) in expected {
        let m = g.muscle_for(name, "unused").unwrap();
        assert_eq!(m.opensim_name(), opensim);
        assert_eq!(g.crossed_joints(m), joints, "{name}");
    }
    let wraps = |n: &str| -> Vec<&str> {
        g.path_wrap_objects(g.muscle(n).unwrap())
            .iter()
            .map(|w| w.name())
            .collect()
    };
    assert_eq!(
        wraps("gasmed_r"),
        ["GasMed_at_shank_r", "GasMed_at_condyles_r"]
    );
    assert!(wraps("soleus_r").is_empty());
}

#[test]
fn knee_flexion_swings_the_shank_backward_about_the_femoral_condyles() {
    // The soleus insertion on the calcaneus, at knee 0 and 90 deg (hip and ankle 0).
    let g = geometry();
    let m = g.muscle("soleus_r").unwrap();
    let at =
        |knee: f64| g.point_positions(m, &JointAngles::from_degrees(0.0, knee, 0.0))[1].unwrap();
    let (straight, flexed) = (at(0.0), at(90.0));
    // Straight leg: the heel is ~0.85 m below the hip's level, near the hip in x.
    assert!(straight.y < -0.8 && straight.y > -1.0, "{straight}");
    // Flexed 90 deg: the heel has moved back by about a shank length and up.
    assert!(straight.x - flexed.x > 0.35, "{straight} {flexed}");
    assert!(flexed.y > straight.y + 0.3, "{straight} {flexed}");
}

#[test]
fn moment_arm_signs_are_anatomical_over_the_pedaling_range() {
    // SPEC §7 reference kinematics: hip 35–88, knee 27–117, ankle −7…17 deg.
    let g = geometry();
    let sign = |name: &str, joint: Joint| -> f64 {
        match (name, joint) {
            ("GMAX", _) | ("HAMS", Joint::Hip) | ("RECT", Joint::Knee) | ("VAST", _) => -1.0,
            ("PSOA", _) | ("HAMS", Joint::Knee) | ("RECT", Joint::Hip) | ("BFSH", _) => 1.0,
            ("GAST", Joint::Knee) | ("TIBA", _) => 1.0,
            ("GAST", Joint::Ankle) | ("SOLE", _) => -1.0,
            _ => unreachable!(),
        }
    };
    let mut checked = 0;
    for (name, _) in g.muscle_map() {
        let m = g.muscle_for(name, "").unwrap();
        for hip in [35.0, 60.0, 88.0] {
            for knee in [27.0, 70.0, 117.0] {
                for ankle in [-7.0, 5.0, 17.0] {
                    let q = JointAngles::from_degrees(hip, knee, ankle);
                    for joint in g.crossed_joints(m) {
                        let r = g.moment_arm(m, &q, joint);
                        assert!(
                            r * sign(name, joint) > 0.005,
                            "{name} {joint:?} at {hip} {knee} {ankle}: {r}"
                        );
                        checked += 1;
                    }
                }
            }
        }
    }
    assert_eq!(checked, 27 * 12);
}

#[test]
fn multi_wrap_paths_converge_over_the_fit_range() {
    let g = geometry();
    let m = g.muscle("gasmed_r").unwrap();
    let mut both = 0;
    let mut max_passes = 0;
    for knee in (15..=135).step_by(10) {
        for ankle in (-40..=30).step_by(10) {
            let q = JointAngles::from_degrees(60.0, knee as f64, ankle as f64);
            let p = g.wrapped_path(m, &q, &g.active_set(m, &q));
            assert!(p.converged, "{knee} {ankle}: {} passes", p.passes);
            max_passes = max_passes.max(p.passes);
            if p.wrapping(2) == [true, true] {
                both += 1;
            }
        }
    }
    println!(
        "gasmed_r wraps over both cylinders at {both} of 104 configurations; at most {max_passes} passes"
    );
}

#[test]
fn fit_meets_the_acceptance_target_over_the_park_model_ranges() {
    let report = report();
    print!("{report}");
    assert_eq!(report.fits.len(), 9);
    for fit in &report.fits {
        assert!(
            fit.rms_length_mm <= 1.0,
            "{}: {}",
            fit.name,
            fit.rms_length_mm
        );
        for m in &fit.moment_arms {
            assert!(
                m.rms_mm <= 2.0,
                "{} {:?}: {} mm",
                fit.name,
                m.joint,
                m.rms_mm
            );
        }
    }
}

/// models/park2022.toml's knee range ends at 133°, before `KnExt_at_fem_r` hops from one
/// segment of the rectus path to the next (data/geometry/README.md): there the knee moment arm
/// jumps from extensor to flexor. Over the model's whole hip range the rectus is a knee
/// extensor up to the range's end, and one degree beyond it, with the hip flexed, it is not.
#[test]
fn the_park_knee_range_ends_before_the_rectus_wrap_hops() {
    let g = geometry();
    let text = std::fs::read_to_string(root().join("models/park2022.toml")).unwrap();
    let file: toml::Value = toml::from_str(&text).unwrap();
    let range = |key: &str| toml_floats(&file["path_fit"][key]);
    let (hip, knee) = (range("hip_flexion_deg"), range("knee_flexion_deg"));
    let rect = g.muscle("recfem_r_NoPatella").unwrap();
    let knee_arm =
        |h: f64, k: f64| g.moment_arm(rect, &JointAngles::from_degrees(h, k, 0.0), Joint::Knee);
    let mut h = hip[0];
    while h <= hip[1] {
        for k in [knee[1] - 10.0, knee[1] - 5.0, knee[1]] {
            assert!(
                knee_arm(h, k) < -0.015,
                "hip {h} knee {k}: {}",
                knee_arm(h, k)
            );
        }
        h += 1.0;
    }
    let beyond = knee_arm(hip[1], knee[1] + 1.0);
    assert!(
        beyond > 0.015,
        "hip {} knee {}: {beyond}",
        hip[1],
        knee[1] + 1.0
    );
}

#[test]
fn a_model_muscle_missing_from_the_muscle_map_is_named() {
    let dir = Scratch::new("park");
    let model = dir.join("model.toml");
    let text = std::fs::read_to_string(root().join("models/standard.toml"))
        .unwrap()
        .replacen("name = \"GMAX\"", "name = \"GMED\"", 1);
    std::fs::write(&model, text).unwrap();
    let msg = run_fit_paths(&model, &geometry_path(), false)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("model.toml")
            && msg.contains("`GMED`")
            && msg.contains("[muscle_map]")
            && msg.contains("park2022_paths.toml"),
        "{msg}"
    );
}

/// Independent plausibility of the whole chain (transcription, joint frames, wraps): at a
/// mid-pedaling posture each path is close to `l_opt cos(pennation) + l_ts` of the same model
/// (data/SOURCES.md §1a), the length of a muscle–tendon unit at optimal fibre length with a slack
/// tendon. A wrong knee frame or body would put a path far off.
#[test]
fn lengths_at_mid_pedaling_are_near_optimal_fibre_plus_slack_tendon() {
    let sources = std::fs::read_to_string(root().join("data/SOURCES.md")).unwrap();
    let section = between(&sources, "### 1a. Park, Caldwell", "Curves shared");
    let g = geometry();
    let q = JointAngles::from_degrees(60.0, 70.0, 5.0);
    let mut checked = 0;
    for row in section
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains("_r"))
    {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let (name, l_opt, l_ts, alpha) = (
            cells[1],
            cells[3].parse::<f64>().unwrap(),
            cells[4].parse::<f64>().unwrap(),
            cells[5].parse::<f64>().unwrap(),
        );
        let reference = l_opt * alpha.cos() + l_ts;
        let l = g.length(g.muscle(name).unwrap(), &q);
        println!(
            "{name}: {l:.4} m vs {reference:.4} m ({:+.1} %)",
            100.0 * (l / reference - 1.0)
        );
        // bfsh140_r (+19 % here) reaches l_opt cos α + l_ts only near 135° of knee flexion
        // (0.178 m): S1's "140" variant; its points and wrap are checked number by number above.
        let tolerance = if name == "bfsh140_r" { 0.25 } else { 0.10 };
        assert!(
            (l / reference - 1.0).abs() < tolerance,
            "{name}: {l} vs {reference}"
        );
        checked += 1;
    }
    assert_eq!(checked, 9);
}
