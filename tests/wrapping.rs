//! Muscle wrapping over cylinders (`src/pathfit/wrap.rs`, `Geometry::wrapped_path`) against
//! analytic cases, the quadrant and range rules, and derivatives against finite differences.
//!
//! Closed forms used below (written from the geometry, not from the code): for end points at
//! distance `d` from the axis, the tangent length is `√(d² − r²)` and the tangent point lies
//! `β = acos(r/d)` from the end point's polar angle; the wrapped length in a cross-section is
//! `ℓ1 + r φ + ℓ2`; with an axial offset `Δz` the geodesic is the straight line of the developed
//! surface, `√((ℓ1 + r φ + ℓ2)² + Δz²)`.

use nalgebra::{Point3, Vector3};
use pedalopt::pathfit::{
    Geometry, Joint, JointAngles, PathFitError, Quadrant, WrapCylinder, WrapOutcome,
};
use std::f64::consts::PI;
use std::path::Path;

const R: f64 = 0.04;

fn cylinder(quadrant: Quadrant) -> WrapCylinder {
    WrapCylinder::new(R, 1.0, quadrant).unwrap()
}

/// Two points symmetric about the y axis at height `b`: `(-a, b, z1)` and `(a, b, z2)`.
fn symmetric(a: f64, b: f64, z1: f64, z2: f64) -> (Point3<f64>, Point3<f64>) {
    (Point3::new(-a, b, z1), Point3::new(a, b, z2))
}

/// Tangent length and arc angles over the near (`+y`, for `b > 0`) and the far side.
fn symmetric_closed_form(a: f64, b: f64) -> (f64, f64, f64) {
    let d = a.hypot(b);
    let gamma = b.atan2(a);
    let beta = (R / d).acos();
    let tangent = (d * d - R * R).sqrt();
    (
        tangent,
        PI - 2.0 * gamma - 2.0 * beta,
        PI + 2.0 * gamma - 2.0 * beta,
    )
}

fn wrapped(outcome: WrapOutcome) -> (bool, pedalopt::pathfit::CylinderPath) {
    match outcome {
        WrapOutcome::Wrapped { mandatory, path } => (mandatory, path),
        other => panic!("expected a wrap, got {other:?}"),
    }
}

#[test]
fn symmetric_path_over_a_cylinder_is_two_tangents_and_an_arc() {
    let (a, b) = (0.1, 0.01);
    let (p1, p2) = symmetric(a, b, 0.0, 0.0);
    let (tangent, near_arc, _) = symmetric_closed_form(a, b);
    assert!(near_arc > 0.3);
    let (mandatory, w) = wrapped(cylinder(Quadrant::All).wrap(&p1, &p2));
    assert!(mandatory);
    let expected = 2.0 * tangent + R * near_arc;
    assert!(
        (w.length - expected).abs() < 1e-12,
        "{} {expected}",
        w.length
    );
    assert!((w.surface_length - R * near_arc).abs() < 1e-12);
    assert!((w.arc_angle - near_arc).abs() < 1e-12);
    // Over the +y side (the line passes above the axis), symmetric tangent points.
    assert!(w.t1.y > 0.0 && w.t2.y > 0.0);
    assert!((w.t1.x + w.t2.x).abs() < 1e-15 && (w.t1.y - w.t2.y).abs() < 1e-15);
}

#[test]
fn a_path_that_misses_the_cylinder_stays_straight() {
    let (p1, p2) = symmetric(0.1, 1.5 * R, 0.0, 0.0);
    assert_eq!(cylinder(Quadrant::All).wrap(&p1, &p2), WrapOutcome::NoWrap);
    // A segment that would meet the cylinder only beyond its end points does not wrap either.
    let (p1, p2) = (Point3::new(0.1, 0.0, 0.0), Point3::new(0.2, 0.01, 0.0));
    assert_eq!(cylinder(Quadrant::All).wrap(&p1, &p2), WrapOutcome::NoWrap);
    // An end point inside the radius: no wrap (OpenSim's insideRadius).
    let (p1, p2) = (Point3::new(0.5 * R, 0.0, 0.0), Point3::new(-0.2, 0.0, 0.0));
    assert_eq!(
        cylinder(Quadrant::All).wrap(&p1, &p2),
        WrapOutcome::InsideRadius
    );
}

#[test]
fn quadrant_suppresses_the_wrong_side_and_forces_the_right_one() {
    let (a, b) = (0.1, 0.01);
    let (tangent, near_arc, far_arc) = symmetric_closed_form(a, b);
    let (p1, p2) = symmetric(a, b, 0.0, 0.0);
    // +y allows the near side: the same wrap as unconstrained (mandatory: the line meets it).
    let (mandatory, w) = wrapped(cylinder(Quadrant::PlusY).wrap(&p1, &p2));
    assert!(mandatory);
    assert!((w.length - (2.0 * tangent + R * near_arc)).abs() < 1e-12);
    // -y: the near-side wrap is suppressed; both end points lie on the inactive side, so the
    // path is forced round the -y side (OpenSim's `wrapped`, not mandatory).
    let (mandatory, w) = wrapped(cylinder(Quadrant::MinusY).wrap(&p1, &p2));
    assert!(!mandatory);
    assert!((w.length - (2.0 * tangent + R * far_arc)).abs() < 1e-12);
    assert!(w.t1.y < 0.0 && w.t2.y < 0.0);

    // A line passing above the cylinder without touching it:
    let b = 1.5 * R;
    let (tangent, _, far_arc) = symmetric_closed_form(a, b);
    let (p1, p2) = symmetric(a, b, 0.0, 0.0);
    // with +y (end points on the active side) nothing happens, as unconstrained;
    assert_eq!(
        cylinder(Quadrant::PlusY).wrap(&p1, &p2),
        WrapOutcome::NoWrap
    );
    // with -y it is forced under the cylinder.
    let (mandatory, w) = wrapped(cylinder(Quadrant::MinusY).wrap(&p1, &p2));
    assert!(!mandatory);
    assert!((w.length - (2.0 * tangent + R * far_arc)).abs() < 1e-12);

    // End points on different sides of x = 0, line missing the cylinder above it (y ≈ 0.07):
    // the closest point of the line to the axis decides.
    let cyl = cylinder(Quadrant::PlusX);
    // closest point at x > 0 (the active side): no wrap;
    let (p1, p2) = (Point3::new(0.1, 0.06, 0.0), Point3::new(-0.1, 0.08, 0.0));
    assert_eq!(cyl.wrap(&p1, &p2), WrapOutcome::NoWrap);
    // closest point at x < 0: the line passes on the wrong side, the path is forced round +x.
    let (p1, p2) = (Point3::new(0.1, 0.08, 0.0), Point3::new(-0.1, 0.06, 0.0));
    let (mandatory, w) = wrapped(cyl.wrap(&p1, &p2));
    assert!(!mandatory);
    let mid = w.t1.y.atan2(w.t1.x) + w.direction * 0.5 * w.arc_angle;
    assert!(mid.cos() > 0.0, "arc mid point at {mid} rad");
    assert!(w.length > (p2 - p1).norm());
    // +x/-x on a line meeting the cylinder: each picks its own side.
    let (p1, p2) = (Point3::new(0.01, 0.1, 0.0), Point3::new(0.01, -0.1, 0.0));
    let (_, wp) = wrapped(cylinder(Quadrant::PlusX).wrap(&p1, &p2));
    let (_, wm) = wrapped(cylinder(Quadrant::MinusX).wrap(&p1, &p2));
    assert!(wp.t1.x > 0.0 && wm.t1.x < 0.0);
    assert!(wm.length > wp.length);
    let (_, wa) = wrapped(cylinder(Quadrant::All).wrap(&p1, &p2));
    assert_eq!(wa, wp);
}

#[test]
fn helical_wrap_is_the_straight_line_of_the_developed_cylinder() {
    let (a, b, z1, z2) = (0.1, 0.01, -0.03, 0.05);
    let (tangent, near_arc, _) = symmetric_closed_form(a, b);
    let (p1, p2) = symmetric(a, b, z1, z2);
    let (_, w) = wrapped(cylinder(Quadrant::All).wrap(&p1, &p2));
    let developed = 2.0 * tangent + R * near_arc;
    let dz = z2 - z1;
    assert!((w.length - developed.hypot(dz)).abs() < 1e-12);
    // On-surface part: sqrt(arc² + Δz_arc²), Δz_arc the share of Δz along the arc.
    let arc = R * near_arc;
    let dz_arc = dz * arc / developed;
    assert!((w.surface_length - arc.hypot(dz_arc)).abs() < 1e-12);
    assert!(((w.t2.z - w.t1.z) - dz_arc).abs() < 1e-12);

    // It is the shortest such path: move either tangent point along the surface (angle or
    // height) and the path P1 -> T1 -> helix -> T2 -> P2 gets longer.
    let point = |psi: f64, z: f64| Point3::new(R * psi.cos(), R * psi.sin(), z);
    let (psi1, psi2) = (w.t1.y.atan2(w.t1.x), w.t2.y.atan2(w.t2.x));
    let length = |dpsi1: f64, dz1: f64, dpsi2: f64, dz2: f64| {
        let t1 = point(psi1 + dpsi1, w.t1.z + dz1);
        let t2 = point(psi2 + dpsi2, w.t2.z + dz2);
        let swept = (psi2 + dpsi2 - psi1 - dpsi1).abs();
        (t1 - p1).norm() + (R * swept).hypot(t2.z - t1.z) + (p2 - t2).norm()
    };
    assert!((length(0.0, 0.0, 0.0, 0.0) - w.length).abs() < 1e-12);
    for k in 0..4 {
        for h in [1e-4, -1e-4, 1e-3, -1e-3] {
            let mut d = [0.0; 4];
            d[k] = h;
            assert!(length(d[0], d[1], d[2], d[3]) > w.length, "{k} {h}");
        }
    }
}

#[test]
fn cylinder_length_only_matters_when_both_tangent_points_are_beyond_its_ends() {
    let short = WrapCylinder::new(R, 0.02, Quadrant::All).unwrap();
    let (p1, p2) = symmetric(0.1, 0.01, 0.005, 0.005);
    assert!(matches!(short.wrap(&p1, &p2), WrapOutcome::Wrapped { .. }));
    let (p1, p2) = symmetric(0.1, 0.01, 0.5, 0.5);
    assert_eq!(short.wrap(&p1, &p2), WrapOutcome::NoWrap);
    // One tangent point over the cylinder is enough.
    let (p1, p2) = symmetric(0.1, 0.01, -0.02, 0.04);
    let (_, w) = wrapped(short.wrap(&p1, &p2));
    assert!(w.t1.z.abs() < 0.01 && w.t2.z.abs() > 0.01, "{w:?}");
}

#[test]
fn gradient_with_respect_to_the_end_points_matches_central_differences() {
    let c = WrapCylinder::new(0.03, 1.0, Quadrant::All).unwrap();
    let (p1, p2) = (
        Point3::new(-0.09, 0.02, -0.04),
        Point3::new(0.07, -0.01, 0.06),
    );
    for s in [1.0, -1.0] {
        let w = c.geodesic(&p1, &p2, s).unwrap();
        let (g1, g2) = w.gradient(&p1, &p2);
        let h = 1e-6;
        for k in 0..3 {
            let e = Vector3::ith(k, h);
            let fd1 = (c.geodesic(&(p1 + e), &p2, s).unwrap().length
                - c.geodesic(&(p1 - e), &p2, s).unwrap().length)
                / (2.0 * h);
            let fd2 = (c.geodesic(&p1, &(p2 + e), s).unwrap().length
                - c.geodesic(&p1, &(p2 - e), s).unwrap().length)
                / (2.0 * h);
            assert!((fd1 - g1[k]).abs() < 1e-8, "{s} {k}: {fd1} {}", g1[k]);
            assert!((fd2 - g2[k]).abs() < 1e-8, "{s} {k}: {fd2} {}", g2[k]);
        }
    }
}

// ------------------------------------------------------------------------------------------
// Through the geometry file: frames, path wraps, ranges, moment arms
// ------------------------------------------------------------------------------------------

/// Hip at the pelvis origin, knee (CustomJoint about -z, flexion positive, with a sliding
/// tibia), ankle; `{WRAPS}` and `{MUSCLES}` are filled in by each test.
const BASE: &str = r#"
[provenance]
note = "test"

[[coordinate]]
name = "hip_flexion_r"
joint = "hip_r"
ours = "hip"
sign = 1.0
range = [-0.5, 2.1]

[[coordinate]]
name = "knee_angle_r"
joint = "knee_r"
ours = "knee"
sign = 1.0
range = [0.0, 2.0]

[[coordinate]]
name = "ankle_angle_r"
joint = "ankle_r"
ours = "ankle"
sign = 1.0
range = [-0.7, 0.5]

[[joint]]
name = "hip_r"
type = "PinJoint"
parent = "pelvis"
child = "femur_r"
coordinate = "hip_flexion_r"
location_in_parent = [0.0, 0.0, 0.0]
orientation_in_parent = [0.0, 0.0, 0.0]
location_in_child = [0.0, 0.0, 0.0]
orientation_in_child = [0.0, 0.0, 0.0]

[[joint]]
name = "knee_r"
type = "CustomJoint"
parent = "femur_r"
child = "tibia_r"
location_in_parent = [0.0, -0.4, 0.0]
orientation_in_parent = [0.1, -0.05, 0.0]
location_in_child = [0.0, 0.0, 0.0]
orientation_in_child = [0.1, -0.05, 0.0]
rotation1 = { axis = [0.0, 0.0, -1.0], coordinate = "knee_angle_r", function = "LinearFunction", coefficients = [1.0, 0.0] }
rotation2 = { axis = [0.0, 1.0, 0.0], function = "Constant", value = 0.0 }
rotation3 = { axis = [1.0, 0.0, 0.0], function = "Constant", value = 0.0 }
translation1 = { axis = [1.0, 0.0, 0.0], coordinate = "knee_angle_r", function = "MultiplierFunction", scale = 1.1, inner = "SimmSpline", x = [0.0, 1.0, 2.0], y = [0.0, 0.004, 0.002] }
translation2 = { axis = [0.0, 1.0, 0.0], coordinate = "knee_angle_r", function = "SimmSpline", x = [0.0, 0.7, 1.4, 2.0], y = [0.0, -0.002, -0.005, -0.006] }
translation3 = { axis = [0.0, 0.0, 1.0], function = "Constant", value = 0.0 }

[[joint]]
name = "ankle_r"
type = "PinJoint"
parent = "tibia_r"
child = "talus_r"
coordinate = "ankle_angle_r"
location_in_parent = [0.0, -0.4, 0.0]
orientation_in_parent = [0.0, 0.0, 0.0]
location_in_child = [0.0, 0.0, 0.0]
orientation_in_child = [0.0, 0.0, 0.0]

{WRAPS}

{MUSCLES}
"#;

fn load(wraps: &str, muscles: &str) -> Result<Geometry, PathFitError> {
    let text = BASE.replace("{WRAPS}", wraps).replace("{MUSCLES}", muscles);
    Geometry::from_toml_str(&text, Path::new("test.toml"))
}

fn wrap_table(name: &str, body: &str, xyz_rot: &str, translation: &str, radius: f64) -> String {
    format!(
        "[[wrap]]\nname = \"{name}\"\ntype = \"WrapCylinder\"\nbody = \"{body}\"\n\
         xyz_rot = {xyz_rot}\ntranslation = {translation}\nradius = {radius}\n\
         length = 1.0\nquadrant = \"all\"\n"
    )
}

fn point(name: &str, body: &str, location: [f64; 3]) -> String {
    format!(
        "[[muscle.point]]\nname = \"{name}\"\ntype = \"PathPoint\"\nbody = \"{body}\"\n\
         location = [{}, {}, {}]\n",
        location[0], location[1], location[2]
    )
}

fn path_wrap(object: &str, range: [i64; 2]) -> String {
    format!(
        "[[muscle.wrap]]\nobject = \"{object}\"\nmethod = \"hybrid\"\nrange = [{}, {}]\n",
        range[0], range[1]
    )
}

fn length(g: &Geometry, name: &str, q: &JointAngles) -> f64 {
    g.length(g.muscle(name).unwrap(), q)
}

fn fd_moment_arm(g: &Geometry, name: &str, q: &JointAngles, joint: Joint) -> f64 {
    let h = 1e-6;
    let (mut plus, mut minus) = (*q, *q);
    plus.set(joint, q.get(joint) + h);
    minus.set(joint, q.get(joint) - h);
    -(length(g, name, &plus) - length(g, name, &minus)) / (2.0 * h)
}

/// A hip muscle wrapping over a cylinder centred on the hip axis has moment arm = radius.
#[test]
fn cylinder_on_the_joint_axis_gives_a_moment_arm_equal_to_its_radius() {
    let r = 0.03;
    let muscle = format!(
        "[[muscle]]\nopensim_name = \"hip_wrapper\"\n{}{}{}",
        point("P1", "pelvis", [0.01, 0.1, 0.0]),
        point("P2", "femur_r", [0.01, -0.2, 0.0]),
        path_wrap("hip_cylinder", [-1, -1])
    );
    // Quadrant +x keeps the wrap on the anterior side, also where the straight line passes
    // behind the axis (unconstrained, the path would then go round the back).
    let g = load(
        &wrap_table(
            "hip_cylinder",
            "pelvis",
            "[0.0, 0.0, 0.0]",
            "[0.0, 0.0, 0.0]",
            r,
        )
        .replace("\"all\"", "\"+x\""),
        &muscle,
    )
    .unwrap();
    let m = g.muscle("hip_wrapper").unwrap();
    assert_eq!(g.crossed_joints(m), vec![Joint::Hip]);
    // Closed form: P1 at polar angle α1, the femur point at α2 + θ; the path goes down the
    // +x side: φ = (α1 − β1) − (α2 + θ + β2).
    let (d1, d2) = (0.01f64.hypot(0.1), 0.01f64.hypot(0.2));
    let (a1, a2) = (0.1f64.atan2(0.01), (-0.2f64).atan2(0.01));
    let (b1, b2) = ((r / d1).acos(), (r / d2).acos());
    let tangents = (d1 * d1 - r * r).sqrt() + (d2 * d2 - r * r).sqrt();
    // (Beyond 17.4 deg of flexion the path leaves the cylinder.)
    for deg in [-20.0, -10.0, 0.0, 5.0, 10.0, 15.0] {
        let q = JointAngles::from_degrees(deg, 0.0, 0.0);
        let phi = (a1 - b1) - (a2 + q.hip + b2);
        assert!(phi > 0.0);
        let expected = tangents + r * phi;
        assert!((g.length(m, &q) - expected).abs() < 1e-12, "{deg}");
        // Flexion moves the femur point forward, shortening the anterior path: flexor, r.
        assert!((g.moment_arm(m, &q, Joint::Hip) - r).abs() < 1e-12, "{deg}");
        assert!((fd_moment_arm(&g, "hip_wrapper", &q, Joint::Hip) - r).abs() < 1e-8);
    }
}

#[test]
fn wrap_frame_rotation_and_translation_follow_opensim() {
    // A cylinder along the pelvis x axis (xyz_rot = [0, π/2, 0] turns its z axis onto x),
    // centred at (0, 0.05, 0.02): a path in the pelvis y-z plane at x = 0 wraps over it.
    let muscle = format!(
        "[[muscle]]\nopensim_name = \"m\"\n{}{}{}",
        point("P1", "pelvis", [0.0, 0.05 + 0.01, 0.02 - 0.1]),
        point("P2", "pelvis", [0.0, 0.05 + 0.01, 0.02 + 0.1]),
        path_wrap("c", [-1, -1])
    );
    let g = load(
        &wrap_table(
            "c",
            "pelvis",
            "[0.0, 1.5707963267948966, 0.0]",
            "[0.0, 0.05, 0.02]",
            R,
        ),
        &muscle,
    )
    .unwrap();
    let (tangent, near_arc, _) = symmetric_closed_form(0.1, 0.01);
    let l = length(&g, "m", &JointAngles::default());
    assert!((l - (2.0 * tangent + R * near_arc)).abs() < 1e-12, "{l}");
    // The tangent points are on the +y side of the axis (the path passes above it).
    let m = g.muscle("m").unwrap();
    let path = g.wrapped_path(m, &JointAngles::default(), &[true, true]);
    let (t1, t2) = path.tangent_points(0).unwrap();
    assert!(t1.y > 0.05 && t2.y > 0.05);
    assert!(t1.x.abs() < 1e-15 && t2.x.abs() < 1e-15);
}

#[test]
fn range_limits_the_segments_a_wrap_may_take() {
    // Only P1-P2 meets the cylinder.
    let points = [
        [-0.1, 0.01, 0.0],
        [0.1, 0.01, 0.0],
        [0.1, 0.2, 0.0],
        [0.3, 0.2, 0.0],
    ];
    let straight: f64 = points
        .windows(2)
        .map(|p| (Point3::from(p[1]) - Point3::from(p[0])).norm())
        .sum();
    let (tangent, near_arc, _) = symmetric_closed_form(0.1, 0.01);
    let wrapped_length = straight - 0.2 + 2.0 * tangent + R * near_arc;
    for (range, expected) in [
        ([-1, -1], wrapped_length),
        ([1, 2], wrapped_length),
        ([-1, 3], wrapped_length),
        ([2, 3], straight),
        ([2, -1], straight),
    ] {
        let mut muscle = "[[muscle]]\nopensim_name = \"m\"\n".to_string();
        for (i, p) in points.iter().enumerate() {
            muscle += &point(&format!("P{}", i + 1), "pelvis", *p);
        }
        muscle += &path_wrap("c", range);
        let g = load(
            &wrap_table("c", "pelvis", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]", R),
            &muscle,
        )
        .unwrap();
        let l = length(&g, "m", &JointAngles::default());
        assert!((l - expected).abs() < 1e-12, "{range:?}: {l} {expected}");
    }
}

/// A knee muscle from the femur to the tibia wrapping over a tilted cylinder on the femur, with
/// a MultiplierFunction/spline knee, and a second, two-cylinder path; analytic moment arms
/// against central differences of the length, through wrapped configurations.
#[test]
fn moment_arms_match_central_differences_through_wrapped_configurations() {
    let wraps = wrap_table(
        "condyles",
        "femur_r",
        "[0.12, -0.2, 0.3]",
        "[0.0, -0.4, 0.0]",
        0.025,
    ) + &wrap_table(
        "big_condyles",
        "femur_r",
        "[0.12, -0.2, 0.3]",
        "[0.0, -0.4, 0.0]",
        0.04,
    ) + &wrap_table(
        "shank",
        "tibia_r",
        "[0.05, 0.1, 0.0]",
        "[-0.01, -0.08, 0.0]",
        0.05,
    );
    let muscles = format!(
        "[[muscle]]\nopensim_name = \"one\"\n{}{}{}{}\n\
         [[muscle]]\nopensim_name = \"two\"\n{}{}{}{}\n\
         [[muscle]]\nopensim_name = \"hip_knee\"\n{}{}{}",
        point("P1", "femur_r", [0.03, -0.25, 0.01]),
        point("P2", "tibia_r", [0.03, -0.06, -0.01]),
        point("P3", "tibia_r", [0.02, -0.3, -0.01]),
        path_wrap("condyles", [1, 2]),
        point("G1", "femur_r", [-0.005, -0.32, -0.02]),
        point("G2", "talus_r", [-0.05, -0.02, 0.0]),
        path_wrap("shank", [-1, -1]),
        path_wrap("big_condyles", [-1, -1]),
        point("H1", "pelvis", [0.03, -0.05, 0.05]),
        point("H2", "tibia_r", [0.03, -0.06, 0.0]),
        path_wrap("condyles", [-1, -1]),
    );
    let g = load(&wraps, &muscles).unwrap();
    let mut wrapped_configurations = [0usize; 3];
    let mut double_wraps_checked = 0;
    for (mi, name) in ["one", "two", "hip_knee"].into_iter().enumerate() {
        let m = g.muscle(name).unwrap();
        for hip in [10.0, 45.0, 90.0] {
            for knee in [0.0, 3.0, 40.0, 70.0, 100.0, 130.0] {
                for ankle in [-20.0, 0.0, 20.0] {
                    let q = JointAngles::from_degrees(hip, knee, ankle);
                    let active = g.active_set(m, &q);
                    let path = g.wrapped_path(m, &q, &active);
                    assert!(path.converged, "{name} {q:?}");
                    // Only where the wrap state is the same on both sides of the stencil.
                    let state = |q: &JointAngles| g.wrapped_path(m, q, &active).wrapping(2);
                    for joint in g.crossed_joints(m) {
                        let h = 1e-5;
                        let (mut a, mut b) = (q, q);
                        a.set(joint, q.get(joint) + h);
                        b.set(joint, q.get(joint) - h);
                        if state(&a) != state(&q) || state(&b) != state(&q) {
                            continue;
                        }
                        let exact = g.moment_arm(m, &q, joint);
                        let fd = fd_moment_arm(&g, name, &q, joint);
                        assert!(
                            (exact - fd).abs() < 2e-8,
                            "{name} {joint:?} at {hip} {knee} {ankle}: {exact} vs {fd}"
                        );
                        if path.wrapping(2) == [true, true] {
                            double_wraps_checked += 1;
                        }
                    }
                    if path.wrapping(2).iter().any(|&w| w) {
                        wrapped_configurations[mi] += 1;
                    }
                }
            }
        }
    }
    // The test is about wrapped paths: most configurations must wrap.
    println!("wrapped configurations (of 54): {wrapped_configurations:?}");
    assert!(
        wrapped_configurations.iter().all(|&n| n >= 10),
        "{wrapped_configurations:?}"
    );
    // The two-cylinder path was checked where it wraps over both.
    assert!(double_wraps_checked >= 3, "{double_wraps_checked}");
}

#[test]
fn analytic_moment_arms_agree_with_differences_without_wraps_too() {
    // The joint-chain derivatives themselves (pin, CustomJoint rotation, spline and
    // MultiplierFunction translations) on a wrap-free path.
    let muscles = format!(
        "[[muscle]]\nopensim_name = \"m\"\n{}{}{}",
        point("P1", "pelvis", [-0.1, -0.1, 0.05]),
        point("P2", "femur_r", [0.03, -0.35, 0.01]),
        point("P3", "talus_r", [0.05, -0.02, -0.01]),
    );
    let g = load("", &muscles).unwrap();
    let m = g.muscle("m").unwrap();
    for knee in [5.0, 50.0, 95.0, 130.0] {
        let q = JointAngles::from_degrees(30.0, knee, 10.0);
        let active = g.active_set(m, &q);
        for joint in Joint::ALL {
            let analytic = g.moment_arm_analytic(m, &q, joint, &active);
            let fd = g.moment_arm(m, &q, joint);
            assert!(
                (analytic - fd).abs() < 1e-9,
                "{joint:?} {knee}: {analytic} {fd}"
            );
        }
    }
}

#[test]
fn moving_points_clamp_their_coordinate_and_multiply_by_the_scale() {
    let moving = |clamping: &str| {
        format!(
            "moving_point_coordinates = \"{clamping}\"\n{BASE}"
        )
        .replace("{WRAPS}", "")
        .replace(
            "{MUSCLES}",
            &format!(
                "[[muscle]]\nopensim_name = \"m\"\n{}\
                 [[muscle.point]]\nname = \"M\"\ntype = \"MovingPathPoint\"\nbody = \"tibia_r\"\n\
                 x = {{ coordinate = \"knee_angle_r\", function = \"MultiplierFunction\", scale = 2.0, inner = \"SimmSpline\", x = [0.0, 1.0], y = [0.01, 0.03] }}\n\
                 y = {{ coordinate = \"knee_angle_r\", function = \"SimmSpline\", x = [0.0, 1.0], y = [-0.02, -0.04] }}\n\
                 z = {{ function = \"Constant\", value = 0.005 }}\n",
                point("P1", "tibia_r", [0.0, -0.3, 0.0]),
            ),
        )
    };
    let clamped = Geometry::from_toml_str(&moving("clamped"), Path::new("c.toml")).unwrap();
    let unclamped = Geometry::from_toml_str(&moving("unclamped"), Path::new("u.toml")).unwrap();
    // Moving point in tibia, P1 fixed in tibia: L = |M(q) − P1|, knee range 0..2 rad.
    let hand = |k: f64| {
        let (x, y) = (2.0 * (0.01 + 0.02 * k), -0.02 - 0.02 * k);
        ((x - 0.0f64).powi(2) + (y + 0.3f64).powi(2) + 0.005f64.powi(2)).sqrt()
    };
    for (knee, clamp_to) in [(0.5, 0.5), (1.5, 1.5), (2.3, 2.0), (-0.2, 0.0)] {
        let q = JointAngles {
            knee,
            ..Default::default()
        };
        assert!(
            (length(&clamped, "m", &q) - hand(clamp_to)).abs() < 1e-15,
            "{knee}"
        );
        assert!(
            (length(&unclamped, "m", &q) - hand(knee)).abs() < 1e-15,
            "{knee}"
        );
        let m = clamped.muscle("m").unwrap();
        let analytic = clamped.moment_arm_analytic(m, &q, Joint::Knee, &[true, true]);
        let h = 1e-6;
        let fd = -(hand(clamp_to + if knee == clamp_to { h } else { 0.0 })
            - hand(clamp_to - if knee == clamp_to { h } else { 0.0 }))
            / (2.0 * h);
        assert!((analytic - fd).abs() < 1e-9, "{knee}: {analytic} {fd}");
    }
}

#[test]
fn wrap_errors_name_the_field() {
    let muscle = format!(
        "[[muscle]]\nopensim_name = \"m\"\n{}{}{}",
        point("P1", "pelvis", [0.01, 0.1, 0.0]),
        point("P2", "femur_r", [0.01, -0.2, 0.0]),
        path_wrap("c", [-1, -1])
    );
    let good = wrap_table("c", "pelvis", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]", 0.03);
    assert!(load(&good, &muscle).is_ok());
    let cases = [
        (
            good.replace("quadrant = \"all\"", "quadrant = \"+w\""),
            muscle.clone(),
            "wrap[0] (c).quadrant",
            "unknown quadrant `+w`",
        ),
        (
            good.replace("quadrant = \"all\"", "quadrant = \"-z\""),
            muscle.clone(),
            "wrap[0] (c).quadrant",
            "unknown quadrant `-z`",
        ),
        (
            good.replace("radius = 0.03", "radius = 0.0"),
            muscle.clone(),
            "wrap[0] (c).radius",
            "must be > 0",
        ),
        (
            good.replace("radius = 0.03", "radius = -0.01"),
            muscle.clone(),
            "wrap[0] (c).radius",
            "must be > 0",
        ),
        (
            good.replace("length = 1.0", "length = 0.0"),
            muscle.clone(),
            "wrap[0] (c).length",
            "must be > 0",
        ),
        (
            good.replace("WrapCylinder", "WrapEllipsoid"),
            muscle.clone(),
            "wrap[0] (c).type",
            "unsupported wrap object type",
        ),
        (
            good.clone(),
            muscle.replace("object = \"c\"", "object = \"d\""),
            "muscle[0] (m).wrap[0].object",
            "no [[wrap]] named `d`",
        ),
        (
            good.clone(),
            muscle.replace("method = \"hybrid\"", "method = \"shortest\""),
            "muscle[0] (m).wrap[0].method",
            "unknown method `shortest`",
        ),
        (
            good.clone(),
            muscle.replace("range = [-1, -1]", "range = [1, 3]"),
            "muscle[0] (m).wrap[0].range",
            "the path has 2 points",
        ),
        (
            good.clone(),
            muscle.replace("range = [-1, -1]", "range = [2, 1]"),
            "muscle[0] (m).wrap[0].range",
            "range[0] > range[1]",
        ),
        (
            good.replace("body = \"pelvis\"", "body = \"femur_x\""),
            muscle.clone(),
            "wrap[0] (c).body",
            "femur_x",
        ),
        (
            good.clone() + &good,
            muscle.clone(),
            "wrap[1] (c).name",
            "duplicate wrap object",
        ),
    ];
    for (wraps, muscles, field, message) in cases {
        let msg = load(&wraps, &muscles).unwrap_err().to_string();
        assert!(
            msg.contains("test.toml") && msg.contains(field) && msg.contains(message),
            "{field}: {msg}"
        );
    }
    // MultiplierFunction without its scale; clamping option misspelt.
    let no_scale = BASE.replace(
        "function = \"MultiplierFunction\", scale = 1.1,",
        "function = \"MultiplierFunction\",",
    );
    let text = no_scale
        .replace("{WRAPS}", "")
        .replace("{MUSCLES}", &muscle.replace(&path_wrap("c", [-1, -1]), ""));
    let msg = Geometry::from_toml_str(&text, Path::new("test.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("joint[1] (knee_r).translation1") && msg.contains("needs `scale`"),
        "{msg}"
    );
    let text = format!("moving_point_coordinates = \"clamp\"\n{BASE}")
        .replace("{WRAPS}", "")
        .replace("{MUSCLES}", &muscle.replace(&path_wrap("c", [-1, -1]), ""));
    let msg = Geometry::from_toml_str(&text, Path::new("test.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("moving_point_coordinates") && msg.contains("`clamp`"),
        "{msg}"
    );
}
