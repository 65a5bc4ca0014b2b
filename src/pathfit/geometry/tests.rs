//! Tests of the geometry loader and its kinematics.

use super::*;
use nalgebra::Point3;

const MINIMAL: &str = r#"
[provenance]
note = "test"

[[coordinate]]
name = "hip_flexion_r"
joint = "hip_r"
ours = "hip"
sign = 1.0
range = [-2.0, 2.0]

[[coordinate]]
name = "knee_angle_r"
joint = "knee_r"
ours = "knee"
sign = -1.0
range = [-2.0, 0.2]

[[coordinate]]
name = "ankle_angle_r"
joint = "ankle_r"
ours = "ankle"
sign = 1.0
range = [-1.5, 1.5]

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
location_in_parent = [0.0, 0.0, 0.0]
orientation_in_parent = [0.0, 0.0, 0.0]
location_in_child = [0.0, 0.0, 0.0]
orientation_in_child = [0.0, 0.0, 0.0]
rotation1 = { axis = [0.0, 0.0, 1.0], coordinate = "knee_angle_r", function = "LinearFunction", coefficients = [1.0, 0.0] }
rotation2 = { axis = [0.0, 1.0, 0.0], function = "Constant", value = 0.0 }
rotation3 = { axis = [1.0, 0.0, 0.0], function = "Constant", value = 0.0 }
translation1 = { axis = [1.0, 0.0, 0.0], function = "Constant", value = 0.0 }
translation2 = { axis = [0.0, 1.0, 0.0], coordinate = "knee_angle_r", function = "SimmSpline", x = [-2.0, 0.2], y = [-0.4, -0.4] }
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

[[muscle]]
opensim_name = "thigh_muscle"

[[muscle.point]]
name = "P1"
type = "PathPoint"
body = "pelvis"
location = [0.1, 0.0, 0.0]

[[muscle.point]]
name = "P2"
type = "PathPoint"
body = "femur_r"
location = [0.1, -0.2, 0.0]
"#;

fn load(text: &str) -> Result<Geometry, PathFitError> {
    Geometry::from_toml_str(text, Path::new("test.toml"))
}

#[test]
fn pin_rotation_sign_and_crossing() {
    let g = load(MINIMAL).unwrap();
    let m = g.muscle("thigh_muscle").unwrap();
    // Femur point (0.1, -0.2) rotated by +90 deg about z: (0.2, 0.1); origin at (0.1, 0).
    let q = JointAngles {
        hip: std::f64::consts::FRAC_PI_2,
        ..Default::default()
    };
    let x = g.point_positions(m, &q)[1].unwrap();
    assert!((x - Point3::new(0.2, 0.1, 0.0)).norm() < 1e-15);
    assert!((g.length(m, &q) - 0.02f64.sqrt()).abs() < 1e-15);
    assert_eq!(g.crossed_joints(m), vec![Joint::Hip]);
    // Flexion brings the femur point forward-up past the origin: the muscle shortens at
    // first, so a flexor near 0; check the FD moment arm against the analytic one:
    // L(θ) = |(0.1 cosθ + 0.2 sinθ − 0.1, 0.1 sinθ − 0.2 cosθ)|.
    let len = |t: f64| {
        let (s, c) = t.sin_cos();
        ((0.1 * c + 0.2 * s - 0.1).powi(2) + (0.1 * s - 0.2 * c).powi(2)).sqrt()
    };
    let t: f64 = 0.7;
    let (s, c) = t.sin_cos();
    let (dx, dy) = (0.1 * c + 0.2 * s - 0.1, 0.1 * s - 0.2 * c);
    let dlen = (dx * (-0.1 * s + 0.2 * c) + dy * (0.1 * c + 0.2 * s)) / len(t);
    let q = JointAngles {
        hip: t,
        ..Default::default()
    };
    assert!((g.moment_arm(m, &q, Joint::Hip) + dlen).abs() < 1e-9);
}

#[test]
fn orientation_offset_is_a_body_fixed_xyz_sequence() {
    // Parent offset frame rotated +90 deg about z: at zero hip angle the femur is already
    // turned as in the previous test.
    let text = MINIMAL.replacen(
        "orientation_in_parent = [0.0, 0.0, 0.0]",
        "orientation_in_parent = [0.0, 0.0, 1.5707963267948966]",
        1,
    );
    let g = load(&text).unwrap();
    let m = g.muscle("thigh_muscle").unwrap();
    let x = g.point_positions(m, &JointAngles::default())[1].unwrap();
    assert!((x - Point3::new(0.2, 0.1, 0.0)).norm() < 1e-15);
}

#[test]
fn errors_name_the_file_and_field() {
    let unknown_body = MINIMAL.replace("body = \"femur_r\"", "body = \"femur_x\"");
    let e = load(&unknown_body).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, PathFitError::UnknownBody { .. }), "{msg}");
    assert!(
        msg.contains("test.toml") && msg.contains("femur_x"),
        "{msg}"
    );
    assert!(
        msg.contains("muscle[0] (thigh_muscle).point[1] (P2).body"),
        "{msg}"
    );

    let bad_spline = MINIMAL.replace("x = [-2.0, 0.2]", "x = [0.2, -2.0]");
    let e = load(&bad_spline).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, PathFitError::MalformedSpline { .. }), "{msg}");
    assert!(msg.contains("joint[1] (knee_r).translation2"), "{msg}");

    let short_spline = MINIMAL.replace("y = [-0.4, -0.4]", "y = [-0.4]");
    let msg = load(&short_spline).unwrap_err().to_string();
    assert!(msg.contains("x has 2 values but y has 1"), "{msg}");

    let unknown_coordinate = MINIMAL.replace(
        "coordinate = \"ankle_angle_r\"\nlocation",
        "coordinate = \"ankle_angle_l\"\nlocation",
    );
    let msg = load(&unknown_coordinate).unwrap_err().to_string();
    assert!(msg.contains("unknown coordinate `ankle_angle_l`"), "{msg}");

    let typo = MINIMAL.replace("location = [0.1, 0.0, 0.0]", "locaton = [0.1, 0.0, 0.0]");
    let msg = load(&typo).unwrap_err().to_string();
    assert!(
        msg.contains("test.toml") && msg.contains("locaton"),
        "{msg}"
    );
}
