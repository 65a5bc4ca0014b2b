//! Integration tests of the muscle path fitting tool (SPEC §3, `pedalopt fit-paths`).
//!
//! - the geometry file is a faithful transcription of `data/geometry/gait10dof18musc_extract.txt`
//!   (the repository's copy of the source extract, provenance in `data/geometry/README.md`);
//! - exact lengths agree with hand computations, and the fitted polynomials reproduce them;
//! - moment-arm signs and magnitudes are anatomically plausible;
//! - fit errors are small;
//! - writing into a model file keeps everything else intact.

mod support;

use pedalopt::pathfit::{
    FitReport, Geometry, Joint, JointAngles, PathFitError, PathPolynomial, run_fit_paths,
    write_paths_into_model,
};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use support::scratch::Scratch;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn geometry_path() -> PathBuf {
    root().join("data/geometry/gait10dof18musc_paths.toml")
}

fn geometry() -> &'static Geometry {
    static G: OnceLock<Geometry> = OnceLock::new();
    G.get_or_init(|| Geometry::load(&geometry_path()).expect("geometry loads"))
}

/// The fit of the standard model (dry run: the committed model file is not touched).
fn report() -> &'static FitReport {
    static R: OnceLock<FitReport> = OnceLock::new();
    R.get_or_init(|| {
        run_fit_paths(
            &root().join("models/standard.toml"),
            &geometry_path(),
            false,
        )
        .expect("fit runs")
    })
}

// ------------------------------------------------------------------------------------------
// Transcription
// ------------------------------------------------------------------------------------------

fn floats(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

fn toml_floats(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        // The extract writes some zeros as `0`, kept verbatim (TOML integers).
        .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap())
        .collect()
}

fn between<'a>(s: &'a str, start: &str, end: &str) -> &'a str {
    let a = s.find(start).unwrap_or_else(|| panic!("{start} in {s}")) + start.len();
    let b = a + s[a..].find(end).unwrap();
    &s[a..b]
}

#[test]
fn geometry_file_is_the_extract_number_by_number() {
    let extract_path = root().join("data/geometry/gait10dof18musc_extract.txt");
    let extract = std::fs::read_to_string(&extract_path)
        .unwrap_or_else(|e| panic!("{}: {e}", extract_path.display()));
    let file: toml::Table = std::fs::read_to_string(geometry_path())
        .unwrap()
        .parse()
        .unwrap();
    let muscles = file["muscle"].as_array().unwrap();

    // Parse the extract's muscle blocks.
    let mut blocks: Vec<(String, Vec<Vec<&str>>)> = Vec::new();
    let lines: Vec<&str> = extract.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        if let Some(rest) = line.strip_prefix("MUSCLE ") {
            blocks.push((rest.split_whitespace().next().unwrap().to_string(), vec![]));
        } else if [
            "  PathPoint ",
            "  ConditionalPathPoint ",
            "  MovingPathPoint ",
        ]
        .iter()
        .any(|p| line.starts_with(p))
        {
            let mut point = vec![*line];
            if line.starts_with("  MovingPathPoint ") {
                point.extend(&lines[i + 1..i + 5]);
            }
            blocks.last_mut().unwrap().1.push(point);
        }
    }
    assert_eq!(blocks.len(), 9);
    assert_eq!(muscles.len(), blocks.len());
    let mut n_checked = 0;
    for (m, (name, points)) in muscles.iter().zip(&blocks) {
        assert_eq!(m["opensim_name"].as_str().unwrap(), name);
        let tpoints = m["point"].as_array().unwrap();
        assert_eq!(tpoints.len(), points.len(), "{name}");
        for (t, p) in tpoints.iter().zip(points) {
            let head: Vec<&str> = p[0].split_whitespace().collect();
            assert_eq!(t["type"].as_str().unwrap(), head[0], "{name}");
            assert_eq!(t["name"].as_str().unwrap(), head[1], "{name}");
            let body = head[2].strip_prefix("frame=/bodyset/").unwrap();
            assert_eq!(t["body"].as_str().unwrap(), body, "{name} {}", head[1]);
            match head[0] {
                "PathPoint" | "ConditionalPathPoint" => {
                    let loc = floats(&head[3..6].join(" ").replace("loc=", ""));
                    assert_eq!(toml_floats(&t["location"]), loc, "{}", head[1]);
                    if head[0] == "ConditionalPathPoint" {
                        let coord = head[6].rsplit('/').next().unwrap();
                        assert_eq!(t["coordinate"].as_str().unwrap(), coord);
                        let range = floats(&head[7..9].join(" ").replace("range=", ""));
                        assert_eq!(toml_floats(&t["range"]), range, "{}", head[1]);
                    }
                }
                "MovingPathPoint" => {
                    assert_eq!(head[3], "loc=None");
                    assert!(t.get("location").is_none());
                    let coords: Vec<&str> = p[4]
                        .trim()
                        .strip_prefix("coords:")
                        .unwrap()
                        .split_whitespace()
                        .map(|c| c.rsplit('/').next().unwrap())
                        .collect();
                    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                        let line = p[1 + k].trim();
                        assert!(line.starts_with(&format!("{axis} x=[")), "{line}");
                        let f = &t[*axis];
                        assert_eq!(f["function"].as_str().unwrap(), "SimmSpline");
                        assert_eq!(f["coordinate"].as_str().unwrap(), coords[k]);
                        assert_eq!(toml_floats(&f["x"]), floats(between(line, "x=[", "]")));
                        assert_eq!(toml_floats(&f["y"]), floats(between(line, "y=[", "]")));
                    }
                }
                other => panic!("unexpected point type {other}"),
            }
            n_checked += 1;
        }
    }
    assert_eq!(n_checked, 30);

    // Knee SpatialTransform.
    let knee = file["joint"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["name"].as_str() == Some("knee_r"))
        .unwrap();
    for line in lines.iter().filter(|l| l.starts_with("<TransformAxis")) {
        let name = between(line, "name=\"", "\"");
        let axis = floats(between(line, "<axis>", "</axis>"));
        let t = &knee[name];
        assert_eq!(toml_floats(&t["axis"]), axis, "{name}");
        if line.contains("<SimmSpline") {
            assert_eq!(t["function"].as_str().unwrap(), "SimmSpline");
            assert_eq!(
                t["coordinate"].as_str().unwrap(),
                between(line, "<coordinates>", "</coordinates>")
            );
            assert_eq!(
                toml_floats(&t["x"]),
                floats(between(line, "<x>", "</x>")),
                "{name}"
            );
            assert_eq!(
                toml_floats(&t["y"]),
                floats(between(line, "<y>", "</y>")),
                "{name}"
            );
        } else if line.contains("<LinearFunction") {
            assert_eq!(t["function"].as_str().unwrap(), "LinearFunction");
            let c = floats(between(line, "<coefficients>", "</coefficients>"));
            assert_eq!(toml_floats(&t["coefficients"]), c);
        } else {
            assert_eq!(t["function"].as_str().unwrap(), "Constant");
            let v: f64 = between(line, "<value>", "</value>").trim().parse().unwrap();
            assert_eq!(t["value"].as_float().unwrap(), v, "{name}");
        }
    }
}

// ------------------------------------------------------------------------------------------
// Hand computations
// ------------------------------------------------------------------------------------------

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn norm(a: V) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
/// Rotation about z by `t` (counter-clockwise seen from +z).
fn rz(t: f64, p: V) -> V {
    let (s, c) = t.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
}
fn polyline(points: &[V]) -> f64 {
    points.windows(2).map(|w| norm(sub(w[1], w[0]))).sum()
}

const HIP_IN_PELVIS: V = [-0.0707, -0.0661, 0.0835];
const ANKLE_IN_TIBIA: V = [0.0, -0.43, 0.0];
const CALCN_IN_TALUS: V = [-0.04877, -0.04195, 0.00792];
/// knee_angle_r = −0.349066 (20° flexion) is a knot of both knee translation splines and of the
/// moving points' splines, so every value there is read straight off the extract.
const KNEE_KNOT: f64 = 0.349066;
const TIBIA_AT_KNOT: V = [-0.001, -0.3976, 0.0];
const RECT_P3_AT_KNOT: V = [0.048391, 0.0234197, 0.0014];
const VAST_P4_AT_KNOT: V = [0.0412569, 0.0261187, 0.0018];

/// Hand-built chain: pedalopt angles (hip flexion, knee flexion, ankle dorsiflexion).
struct Hand {
    hip: f64,
    knee_flexion: f64,
    tibia_origin: V,
    ankle: f64,
}

impl Hand {
    fn femur(&self, p: V) -> V {
        add(HIP_IN_PELVIS, rz(self.hip, p))
    }
    fn tibia(&self, p: V) -> V {
        // OpenSim knee_angle_r = −knee flexion.
        self.femur(add(self.tibia_origin, rz(-self.knee_flexion, p)))
    }
    fn calcn(&self, p: V) -> V {
        self.tibia(add(ANKLE_IN_TIBIA, rz(self.ankle, add(CALCN_IN_TALUS, p))))
    }
}

fn assert_exact(name: &str, q: &JointAngles, hand: f64) {
    let m = geometry().muscle(name).unwrap();
    let exact = geometry().length(m, q);
    assert!(
        (exact - hand).abs() < 1e-12,
        "{name} at {q:?}: exact {exact} vs hand {hand}"
    );
}

#[test]
fn exact_lengths_at_zero_angles_match_hand_computation() {
    // Bodies' frames coincide up to the joint offsets; differences written out by hand.
    let q = JointAngles::default();
    // GMAX: P1, P2 (pelvis), P3, P4 (femur + hip offset (−0.0707, −0.0661, 0.0835)).
    let gmax = norm([-0.0027, -0.0696, 0.0351])
        + norm([0.0243, -0.0671, 0.0214])
        + norm([0.0270, -0.0486, 0.0126]);
    assert_exact("glut_max_r", &q, gmax);
    // PSOA: hip 0 is inside P3's range [−90°, 45°], so all five points are active.
    let psoa = norm([0.0409, -0.1457, 0.0470])
        + norm([-0.0050, -0.0235, 0.0057])
        + norm([-0.0403, -0.0363, 0.0057])
        + norm([-0.0204, -0.0090, 0.0066]);
    assert_exact("iliopsoas_r", &q, psoa);
    // SOLE: calcn point in tibia = (0, −0.43, 0) + (−0.04877, −0.04195, 0.00792)
    // + (0, 0.031, −0.0053) = (−0.04877, −0.44095, 0.00262).
    let sole = norm([-0.04637, -0.28765, -0.00448]);
    assert_exact("soleus_r", &q, sole);
    // TIBA: P3 in tibia = (0.06783, −0.45415, −0.02258).
    let tiba = norm([0.0150, -0.2327, -0.0292]) + norm([0.03493, -0.05905, -0.00488]);
    assert_exact("tib_ant_r", &q, tiba);
    // Values for the record: GMAX 0.2095, PSOA 0.2609, SOLE 0.2914, TIBA 0.3038 m.
    assert!((gmax - 0.2095).abs() < 1e-4 && (psoa - 0.2609).abs() < 1e-4);
    assert!((sole - 0.2914).abs() < 1e-4 && (tiba - 0.3038).abs() < 1e-4);
}

/// Configurations inside the fitted ranges where every quantity is hand-computable.
fn hand_configurations() -> Vec<(JointAngles, Hand)> {
    [(90.0f64, 0.0f64), (30.0, -30.0), (70.0, 23.0)]
        .into_iter()
        .map(|(hip, ankle)| (hip.to_radians(), ankle.to_radians()))
        .map(|(hip, ankle)| {
            (
                JointAngles {
                    hip,
                    knee: KNEE_KNOT,
                    ankle,
                },
                Hand {
                    hip,
                    knee_flexion: KNEE_KNOT,
                    tibia_origin: TIBIA_AT_KNOT,
                    ankle,
                },
            )
        })
        .collect()
}

fn hand_lengths(h: &Hand) -> Vec<(&'static str, f64)> {
    let pelvis = |p: V| p;
    // psoas_r-P3's range ends at 0.785398 rad (the model's number, not π/4) plus 1e-5.
    #[allow(clippy::approx_constant)]
    let psoas_p3_active = h.hip <= 0.785398 + 1e-5;
    let mut psoa = vec![
        pelvis([-0.0647, 0.0887, 0.0289]),
        pelvis([-0.0238, -0.057, 0.0759]),
    ];
    if psoas_p3_active {
        psoa.push(pelvis([-0.0288, -0.0805, 0.0816]));
    }
    psoa.extend([
        h.femur([0.0016, -0.0507, 0.0038]),
        h.femur([-0.0188, -0.0597, 0.0104]),
    ]);
    vec![
        (
            "glut_max_r",
            polyline(&[
                [-0.1349, 0.0176, 0.0563],
                [-0.1376, -0.052, 0.0914],
                h.femur([-0.0426, -0.053, 0.0293]),
                h.femur([-0.0156, -0.1016, 0.0419]),
            ]),
        ),
        ("iliopsoas_r", polyline(&psoa)),
        (
            "hamstrings_r",
            polyline(&[
                [-0.12596, -0.10257, 0.06944],
                h.tibia([-0.0301, -0.036, 0.02943]),
                h.tibia([-0.0234, -0.0563, 0.0343]),
            ]),
        ),
        (
            // P2 inactive at 20° (active only beyond 83.65° of knee flexion).
            "rect_fem_r",
            polyline(&[[-0.0295, -0.0311, 0.0968], h.tibia(RECT_P3_AT_KNOT)]),
        ),
        (
            "bifemsh_r",
            polyline(&[
                h.femur([0.005, -0.2111, 0.0234]),
                h.tibia([-0.0301, -0.036, 0.02943]),
                h.tibia([-0.0234, -0.0563, 0.0343]),
            ]),
        ),
        (
            // P3 inactive at 20° (active only beyond 81.36°).
            "vasti_r",
            polyline(&[
                h.femur([0.029, -0.1924, 0.031]),
                h.femur([0.0335, -0.2084, 0.0285]),
                h.tibia(VAST_P4_AT_KNOT),
            ]),
        ),
        (
            // P2 active at 20° (active below 45° of knee flexion).
            "gastroc_r",
            polyline(&[
                h.femur([-0.019, -0.3929, -0.0235]),
                h.femur([-0.03, -0.4022, -0.0258]),
                h.calcn([0.0, 0.031, -0.0053]),
            ]),
        ),
        (
            "soleus_r",
            polyline(&[
                h.tibia([-0.0024, -0.1533, 0.0071]),
                h.calcn([0.0, 0.031, -0.0053]),
            ]),
        ),
        (
            "tib_ant_r",
            polyline(&[
                h.tibia([0.0179, -0.1624, 0.0115]),
                h.tibia([0.0329, -0.3951, -0.0177]),
                h.calcn([0.1166, 0.0178, -0.0305]),
            ]),
        ),
    ]
}

#[test]
fn exact_and_fitted_lengths_match_hand_computation_inside_the_range() {
    let report = report();
    for (q, hand) in hand_configurations() {
        for (name, length) in hand_lengths(&hand) {
            assert_exact(name, &q, length);
            let fit = report.fit(name).unwrap();
            let poly = fit.polynomial.length(&q);
            // The configurations are grid points (knee within 2e-5 deg): the polynomial is
            // within the fit's max grid error of the hand value.
            let err_mm = 1e3 * (poly - length).abs();
            assert!(
                err_mm <= fit.max_length_mm + 1e-3,
                "{name} at {q:?}: |poly - hand| = {err_mm:.4} mm > max grid error {:.4} mm",
                fit.max_length_mm
            );
        }
    }
}

#[test]
fn length_depends_only_on_the_crossed_joints() {
    let g = geometry();
    for m in g.muscles() {
        let crossed = g.crossed_joints(m);
        let q = JointAngles::from_degrees(60.0, 70.0, -5.0);
        let l = g.length(m, &q);
        for j in Joint::ALL.into_iter().filter(|j| !crossed.contains(j)) {
            let mut other = q;
            other.set(j, q.get(j) + 0.5);
            let d = (g.length(m, &other) - l).abs();
            assert!(d < 1e-14, "{} vs {j:?}: {d}", m.opensim_name());
        }
    }
}

// ------------------------------------------------------------------------------------------
// Crossing, signs, magnitudes, fit errors
// ------------------------------------------------------------------------------------------

#[test]
fn crossed_joints_are_decided_from_the_geometry() {
    use Joint::*;
    let expected = [
        ("GMAX", vec![Hip]),
        ("PSOA", vec![Hip]),
        ("HAMS", vec![Hip, Knee]),
        ("RECT", vec![Hip, Knee]),
        ("BFSH", vec![Knee]),
        ("VAST", vec![Knee]),
        ("GAST", vec![Knee, Ankle]),
        ("SOLE", vec![Ankle]),
        ("TIBA", vec![Ankle]),
    ];
    let report = report();
    assert_eq!(report.fits.len(), 9);
    for (name, joints) in expected {
        assert_eq!(report.fit(name).unwrap().joints(), joints, "{name}");
    }
}

/// Exact and fitted moment arms [m] of `name` about `joint` over a box of angles [deg].
fn moment_arms(
    name: &str,
    joint: Joint,
    hip: [f64; 2],
    knee: [f64; 2],
    ankle: [f64; 2],
) -> Vec<(f64, f64)> {
    let g = geometry();
    let m = g.muscle(&report().fit(name).unwrap().opensim_name).unwrap();
    let fit = report().fit(name).unwrap();
    let steps = |r: [f64; 2]| (0..=10).map(move |i| r[0] + (r[1] - r[0]) * i as f64 / 10.0);
    let mut out = vec![];
    for h in steps(hip) {
        for k in steps(knee) {
            for a in steps(ankle) {
                let q = JointAngles::from_degrees(h, k, a);
                out.push((
                    g.moment_arm(m, &q, joint),
                    fit.polynomial.moment_arm(&q, joint),
                ));
            }
        }
    }
    out
}

#[test]
fn moment_arm_signs_are_anatomical() {
    use Joint::*;
    let (hip, knee, ankle) = ([20.0, 110.0], [15.0, 135.0], [-40.0, 30.0]);
    // (muscle, joint, expected sign, knee range used): + = flexor / dorsiflexor.
    // HAMS and BFSH are knee flexors up to 110° only: beyond ~115–125° the tibia's downward
    // slide of the knee_r ty spline (extrapolated linearly past OpenSim's 120° limit) outweighs
    // the rotation and the exact moment arm turns negative (see data/geometry/README.md).
    // PSOA is a hip flexor up to ~98° only: with psoas_r-P3 switched off above 45° the straight
    // line from the pelvic brim passes behind the hip centre in deep flexion.
    let cases = [
        ("GMAX", Hip, -1.0, hip, knee),
        ("PSOA", Hip, 1.0, [20.0, 90.0], knee),
        ("HAMS", Hip, -1.0, hip, knee),
        ("HAMS", Knee, 1.0, hip, [15.0, 110.0]),
        ("RECT", Hip, 1.0, hip, knee),
        ("RECT", Knee, -1.0, hip, knee),
        ("BFSH", Knee, 1.0, hip, [15.0, 110.0]),
        ("VAST", Knee, -1.0, hip, knee),
        ("GAST", Knee, 1.0, hip, knee),
        ("GAST", Ankle, -1.0, hip, knee),
        ("SOLE", Ankle, -1.0, hip, knee),
        ("TIBA", Ankle, 1.0, hip, knee),
    ];
    for (name, joint, sign, h, k) in cases {
        for (exact, poly) in moment_arms(name, joint, h, k, ankle) {
            assert!(sign * exact > 0.0, "{name} {joint:?}: exact {exact}");
            assert!(sign * poly > 0.0, "{name} {joint:?}: polynomial {poly}");
        }
    }
}

#[test]
fn peak_moment_arms_are_plausible() {
    // Peak |moment arm| over the fitted grid [cm]: Delp-model values are 2–7 cm for these
    // muscles; anything outside 2–8 cm would point at a frame or unit error.
    for fit in &report().fits {
        for m in &fit.moment_arms {
            let peak_cm = m.exact_min_mm.abs().max(m.exact_max_mm.abs()) / 10.0;
            assert!(
                (2.0..=8.0).contains(&peak_cm),
                "{} {:?}: peak {peak_cm:.2} cm",
                fit.name,
                m.joint
            );
        }
    }
    let peak = |name: &str, joint| {
        let m = report()
            .fit(name)
            .unwrap()
            .moment_arm(joint)
            .unwrap()
            .clone();
        m.exact_min_mm.abs().max(m.exact_max_mm.abs()) / 10.0
    };
    assert!((4.0..6.0).contains(&peak("GMAX", Joint::Hip)));
    assert!((4.0..6.0).contains(&peak("VAST", Joint::Knee)));
    assert!((4.0..6.0).contains(&peak("SOLE", Joint::Ankle)));
}

#[test]
fn fit_errors_are_small() {
    for fit in &report().fits {
        assert!(
            fit.rms_length_mm < 1.0,
            "{}: RMS {} mm",
            fit.name,
            fit.rms_length_mm
        );
        assert!(
            fit.max_length_mm < 2.0,
            "{}: max {} mm",
            fit.name,
            fit.max_length_mm
        );
        // 3 mm is 5-10 % of a 3-6 cm moment arm.
        for m in &fit.moment_arms {
            assert!(
                m.rms_mm < 3.0,
                "{} {:?}: RMS r {} mm",
                fit.name,
                m.joint,
                m.rms_mm
            );
        }
        // Well-posed least squares.
        assert!(
            fit.condition_number < 1e4,
            "{}: cond {}",
            fit.name,
            fit.condition_number
        );
    }
    // Uniarticular muscles without a conditional point are fitted far better than 0.1 mm.
    for name in ["GMAX", "BFSH", "SOLE", "TIBA"] {
        assert!(report().fit(name).unwrap().max_length_mm < 0.1, "{name}");
    }
}

#[test]
fn conditional_switches_inside_the_range_are_reported() {
    let names: Vec<(&str, &str)> = report()
        .fits
        .iter()
        .flat_map(|f| {
            f.switches_in_range
                .iter()
                .map(|s| (f.name.as_str(), s.switch.point.as_str()))
        })
        .collect();
    assert_eq!(
        names,
        [
            ("PSOA", "psoas_r-P3"),
            ("RECT", "rect_fem_r-P2"),
            ("VAST", "vas_int_r-P3"),
            ("GAST", "med_gas_r-P2")
        ]
    );
    // Delp placed the conditional points nearly on their neighbours' segment: the length is
    // continuous to well under a millimetre at every switch.
    for f in &report().fits {
        for s in &f.switches_in_range {
            assert!(
                s.length_jump_mm < 0.5,
                "{} {}: {}",
                f.name,
                s.switch.point,
                s.length_jump_mm
            );
        }
    }
}

// ------------------------------------------------------------------------------------------
// Model file
// ------------------------------------------------------------------------------------------

#[test]
fn writing_paths_keeps_the_rest_of_the_model_file() {
    let dir = Scratch::new("pathfit-write");
    let model = dir.join("standard.toml");
    let original = std::fs::read_to_string(root().join("models/standard.toml")).unwrap();
    std::fs::write(&model, &original).unwrap();

    let report = run_fit_paths(&model, &geometry_path(), true).unwrap();
    assert!(report.written);
    let once = std::fs::read_to_string(&model).unwrap();
    write_paths_into_model(&model, &report).unwrap();
    let twice = std::fs::read_to_string(&model).unwrap();
    assert_eq!(once, twice, "writing is idempotent");

    // Every line of the original outside [muscle.path] blocks survives, in order.
    let strip_paths = |text: &str| -> Vec<String> {
        let mut out = vec![];
        let mut in_path = false;
        for line in text.lines() {
            if line.starts_with('[') {
                in_path = line.trim() == "[muscle.path]";
            }
            if !in_path && !line.trim().is_empty() {
                out.push(line.to_string());
            }
        }
        out
    };
    assert_eq!(strip_paths(&original), strip_paths(&once));
    assert!(once.contains("# Muscles (per leg; both legs identical)"));

    // Schema and values.
    let doc: toml::Table = once.parse().unwrap();
    let muscles = doc["muscle"].as_array().unwrap();
    assert_eq!(muscles.len(), 9);
    for m in muscles {
        let fit = report.fit(m["opensim_name"].as_str().unwrap()).unwrap();
        let p = m["path"].as_table().unwrap();
        let mut keys: Vec<&str> = p.keys().map(String::as_str).collect();
        keys.sort();
        let mut expected = vec![
            "source",
            "a0",
            "fit_rms_length_mm",
            "fit_max_length_mm",
            "fit_rms_moment_arm_mm",
            "fit_max_moment_arm_mm",
        ];
        expected.extend(fit.joints().iter().map(|j| j.name()));
        expected.sort();
        assert_eq!(keys, expected, "{}", fit.name);
        assert_eq!(
            p["a0"].as_float().unwrap(),
            fit.polynomial.a0,
            "full precision"
        );
        for (j, c) in &fit.polynomial.terms {
            assert_eq!(toml_floats(&p[j.name()]), c.to_vec());
        }
        let source = p["source"].as_str().unwrap();
        assert!(source.contains("ranges hip 20..110, knee 15..135, ankle -40..30 deg"));
        // cargo runs tests in the crate root: the geometry path is written relative to it.
        assert!(
            source.contains("(data/geometry/gait10dof18musc_paths.toml)"),
            "{source}"
        );
        let rms = p["fit_rms_moment_arm_mm"].as_table().unwrap();
        assert_eq!(rms.len(), fit.joints().len());
    }
    // Each [muscle.path] directly follows its own [[muscle]] block.
    let headers: Vec<&str> = once.lines().filter(|l| l.starts_with('[')).collect();
    let first = headers.iter().position(|h| *h == "[[muscle]]").unwrap();
    for pair in headers[first..].chunks(2) {
        assert_eq!(pair, ["[[muscle]]", "[muscle.path]"]);
    }
}

#[test]
fn committed_model_file_holds_the_current_fit() {
    let text = std::fs::read_to_string(root().join("models/standard.toml")).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    for m in doc["muscle"].as_array().unwrap() {
        let name = m["opensim_name"].as_str().unwrap();
        let fit = report().fit(name).unwrap();
        let p = m
            .get("path")
            .and_then(|p| p.as_table())
            .unwrap_or_else(|| panic!("{name}: no [muscle.path]; run the fit_paths example"));
        // Compare lengths, not bits: libm and SVD rounding may differ between machines.
        let committed = PathPolynomial {
            a0: p["a0"].as_float().unwrap(),
            terms: Joint::ALL
                .into_iter()
                .filter_map(|j| {
                    p.get(j.name())
                        .map(|c| (j, toml_floats(c).try_into().expect("4 coefficients")))
                })
                .collect(),
        };
        assert_eq!(committed.terms.len(), fit.polynomial.terms.len(), "{name}");
        for (q, _) in hand_configurations() {
            let d = (committed.length(&q) - fit.polynomial.length(&q)).abs();
            assert!(
                d < 1e-9,
                "{name}: committed fit is stale by {d} m; rerun fit_paths"
            );
        }
    }
}

#[test]
fn errors_name_the_missing_muscle_and_files() {
    let dir = Scratch::new("pathfit-missing");
    let model = dir.join("model.toml");
    let text = std::fs::read_to_string(root().join("models/standard.toml"))
        .unwrap()
        .replace("opensim_name = \"soleus_r\"", "opensim_name = \"soleus_l\"");
    std::fs::write(&model, text).unwrap();
    let e = run_fit_paths(&model, &geometry_path(), false).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, PathFitError::MissingMuscle { .. }), "{msg}");
    assert!(msg.contains("SOLE") && msg.contains("soleus_l"), "{msg}");
    assert!(
        msg.contains("model.toml") && msg.contains("gait10dof18musc_paths.toml"),
        "{msg}"
    );

    // A fit for a muscle the model lacks is refused and nothing is written.
    let before = std::fs::read_to_string(&model).unwrap();
    let e = write_paths_into_model(&model, report()).unwrap_err();
    assert!(matches!(e, PathFitError::MuscleNotInModel { .. }), "{e}");
    assert_eq!(std::fs::read_to_string(&model).unwrap(), before);

    let e = run_fit_paths(&model, Path::new("no/such/geometry.toml"), false).unwrap_err();
    assert!(matches!(e, PathFitError::Read { .. }), "{e}");
    assert!(e.to_string().contains("no/such/geometry.toml"), "{e}");

    // Missing [path_fit] range.
    let no_range = before.replace("ankle_dorsiflexion_deg = [-40.0, 30.0]", "");
    std::fs::write(&model, no_range).unwrap();
    let msg = run_fit_paths(&model, &geometry_path(), false)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("model.toml") && msg.contains("path_fit.ankle_dorsiflexion_deg"),
        "{msg}"
    );
}
