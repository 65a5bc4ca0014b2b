//! Loader for the via-point geometry files (`data/geometry/gait10dof18musc_paths.toml`,
//! `data/geometry/park2022_paths.toml`) and the exact muscle–tendon length of their paths.
//!
//! Kinematics follow OpenSim 4.0 (see the file's header): every body's pose in the root frame
//! (the pelvis) is built down the joint chain,
//! `X_root_child = X_root_parent · X_parent_F · X_FM(q) · X_child_M⁻¹`, where `F`, `M` are the
//! joint's parent and child offset frames and `X_FM` is
//! - PinJoint: rotation about the common z axis by the coordinate,
//! - CustomJoint: rotation(s) first, then translation along parent-frame axes,
//!   `p_F = R(q) p_M + t(q)`,
//! - WeldJoint: identity.
//!
//! The MTU length is the sum of the straight segments between consecutive *active* path points
//! (a `ConditionalPathPoint` is active while its coordinate lies in its range, widened by
//! OpenSim's 1e-5 tolerance), with wrap objects where the file defines them.
//!
//! - **Functions** of a coordinate: `Constant`, `LinearFunction`, `SimmSpline` (see
//!   [`super::spline`]) and `MultiplierFunction` (`scale · f`, OpenSim's
//!   `MultiplierFunction::calcValue`).
//! - **MovingPathPoint**: location `(x(q), y(q), z(q))` in its body, each a function of a
//!   coordinate; a function without a coordinate (a `Constant`) is evaluated as it is. By default
//!   the coordinate is first clamped to its `[[coordinate]]` range, as OpenSim does since 2013
//!   (`MovingPathPoint::getLocation`); a file may set `moving_point_coordinates = "unclamped"`
//!   (gait10dof18musc does, to keep the committed polynomials; data/geometry/README.md). OpenSim
//!   4 also requires x, y, z to share one coordinate; this loader does not.
//! - **Wrap objects** (`[[wrap]]`, `WrapCylinder` only; [`super::wrap`] for the cylinder itself)
//!   and each muscle's path wraps (`[[muscle.wrap]]`: object, `method`, OpenSim `range`):
//!   [`Geometry::wrapped_path`] follows `GeometryPath::applyWrapObjects`. Differences: passes
//!   over several wraps run until the length changes by less than [`WRAP_TOLERANCE`] (OpenSim:
//!   0.5 mm or 8 passes); a wrap whose range holds no active point is skipped (OpenSim then
//!   stops wrapping the whole path); tangent points are exact ([`super::wrap`]).
//! - **Moment arms**: paths without wraps, central differences with the active set frozen (the
//!   values behind the committed standard model); paths with wraps, analytic
//!   ([`Geometry::moment_arm_analytic`]), tested against central differences.
//!
//! All angles passed in are pedalopt's (docs/CONVENTIONS.md): hip flexion, knee flexion, ankle
//! dorsiflexion, radians. Each OpenSim coordinate is `sign · ours` (`[[coordinate]]` table).

use super::PathFitError;
use super::spline::SimmSpline;
use super::wrap::{Quadrant, WrapCylinder, WrapOutcome};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// OpenSim's tolerance on a ConditionalPathPoint's range (`ConditionalPathPoint::isActive`).
pub const CONDITIONAL_RANGE_TOLERANCE: f64 = 1e-5;

/// Step of the central differences that give the exact moment arms [rad].
pub const MOMENT_ARM_STEP: f64 = 1e-6;

/// A joint of pedalopt's planar leg, in proximal-to-distal order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Joint {
    /// Hip flexion (OpenSim `hip_flexion_r`).
    Hip,
    /// Knee flexion (OpenSim `−knee_angle_r`).
    Knee,
    /// Ankle dorsiflexion (OpenSim `ankle_angle_r`).
    Ankle,
}

impl Joint {
    /// All joints, proximal first.
    pub const ALL: [Joint; 3] = [Joint::Hip, Joint::Knee, Joint::Ankle];

    /// The key used in model files (`hip`, `knee`, `ankle`).
    pub fn name(self) -> &'static str {
        match self {
            Joint::Hip => "hip",
            Joint::Knee => "knee",
            Joint::Ankle => "ankle",
        }
    }

    fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.into_iter().find(|j| j.name() == name)
    }
}

/// Joint angles in pedalopt's conventions [rad]: hip flexion, knee flexion, ankle dorsiflexion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointAngles {
    /// Hip flexion = OpenSim `hip_flexion_r`.
    pub hip: f64,
    /// Knee flexion = OpenSim `−knee_angle_r`.
    pub knee: f64,
    /// Ankle dorsiflexion = OpenSim `ankle_angle_r`.
    pub ankle: f64,
}

impl JointAngles {
    /// Angles from degrees.
    pub fn from_degrees(hip: f64, knee: f64, ankle: f64) -> Self {
        Self {
            hip: hip.to_radians(),
            knee: knee.to_radians(),
            ankle: ankle.to_radians(),
        }
    }

    /// The angle of one joint.
    pub fn get(&self, joint: Joint) -> f64 {
        match joint {
            Joint::Hip => self.hip,
            Joint::Knee => self.knee,
            Joint::Ankle => self.ankle,
        }
    }

    /// Set the angle of one joint.
    pub fn set(&mut self, joint: Joint, value: f64) {
        match joint {
            Joint::Hip => self.hip = value,
            Joint::Knee => self.knee = value,
            Joint::Ankle => self.ankle = value,
        }
    }
}

/// An OpenSim coordinate expressed through a pedalopt joint angle: `value = sign · angle`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CoordinateRef {
    joint: Joint,
    sign: f64,
    /// The coordinate's `range` (OpenSim units).
    range: [f64; 2],
}

impl CoordinateRef {
    fn value(&self, q: &JointAngles) -> f64 {
        self.sign * q.get(self.joint)
    }

    /// The value clamped to the coordinate's range, and `d value / d angle` (0 where clamped).
    fn clamped_value(&self, q: &JointAngles) -> (f64, f64) {
        let v = self.value(q);
        if v < self.range[0] {
            (self.range[0], 0.0)
        } else if v > self.range[1] {
            (self.range[1], 0.0)
        } else {
            (v, self.sign)
        }
    }
}

/// A scalar function of (at most) one coordinate.
#[derive(Debug, Clone, PartialEq)]
enum CoordinateFunction {
    Constant(f64),
    Linear {
        coordinate: CoordinateRef,
        slope: f64,
        intercept: f64,
    },
    Spline {
        coordinate: CoordinateRef,
        spline: SimmSpline,
    },
    /// OpenSim's `MultiplierFunction`: `scale · f(coordinate)`.
    Multiplier {
        scale: f64,
        function: Box<CoordinateFunction>,
    },
}

impl CoordinateFunction {
    fn value(&self, q: &JointAngles) -> f64 {
        match self {
            CoordinateFunction::Constant(v) => *v,
            CoordinateFunction::Linear {
                coordinate,
                slope,
                intercept,
            } => slope * coordinate.value(q) + intercept,
            CoordinateFunction::Spline { coordinate, spline } => spline.value(coordinate.value(q)),
            CoordinateFunction::Multiplier { scale, function } => function.value(q) * scale,
        }
    }

    /// Value with the coordinate clamped to its range (OpenSim's `MovingPathPoint`), and its
    /// derivative with respect to pedalopt's angle `joint` (0 where clamped).
    fn clamped_value_and_derivative(&self, q: &JointAngles, joint: Joint) -> (f64, f64) {
        let of = |c: &CoordinateRef| {
            let (v, dv) = c.clamped_value(q);
            (v, if c.joint == joint { dv } else { 0.0 })
        };
        match self {
            CoordinateFunction::Constant(v) => (*v, 0.0),
            CoordinateFunction::Linear {
                coordinate,
                slope,
                intercept,
            } => {
                let (v, dv) = of(coordinate);
                (slope * v + intercept, slope * dv)
            }
            CoordinateFunction::Spline { coordinate, spline } => {
                let (v, dv) = of(coordinate);
                (spline.value(v), spline.derivative(v) * dv)
            }
            CoordinateFunction::Multiplier { scale, function } => {
                let (v, dv) = function.clamped_value_and_derivative(q, joint);
                (v * scale, dv * scale)
            }
        }
    }

    /// Derivative with respect to pedalopt's angle `joint` (coordinate not clamped).
    fn derivative(&self, q: &JointAngles, joint: Joint) -> f64 {
        let d = |c: &CoordinateRef| if c.joint == joint { c.sign } else { 0.0 };
        match self {
            CoordinateFunction::Constant(_) => 0.0,
            CoordinateFunction::Linear {
                coordinate, slope, ..
            } => slope * d(coordinate),
            CoordinateFunction::Spline { coordinate, spline } => {
                spline.derivative(coordinate.value(q)) * d(coordinate)
            }
            CoordinateFunction::Multiplier { scale, function } => {
                function.derivative(q, joint) * scale
            }
        }
    }

    fn coordinate(&self) -> Option<Joint> {
        match self {
            CoordinateFunction::Constant(_) => None,
            CoordinateFunction::Linear { coordinate, .. }
            | CoordinateFunction::Spline { coordinate, .. } => Some(coordinate.joint),
            CoordinateFunction::Multiplier { function, .. } => function.coordinate(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum JointKind {
    Pin {
        coordinate: CoordinateRef,
    },
    Custom {
        rotation_axis: Vector3<f64>,
        rotation: CoordinateFunction,
        translations: Box<[(Vector3<f64>, CoordinateFunction); 3]>,
    },
    Weld,
}

#[derive(Debug, Clone, PartialEq)]
struct JointDef {
    name: String,
    kind: JointKind,
    parent: usize,
    child: usize,
    parent_offset: Isometry3<f64>,
    child_offset_inverse: Isometry3<f64>,
}

impl JointDef {
    /// `X_FM(q)`: pose of the child offset frame in the parent offset frame.
    fn mobilizer(&self, q: &JointAngles) -> Isometry3<f64> {
        match &self.kind {
            JointKind::Weld => Isometry3::identity(),
            JointKind::Pin { coordinate } => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), coordinate.value(q)),
            ),
            JointKind::Custom {
                rotation_axis,
                rotation,
                translations,
            } => {
                let axis = nalgebra::Unit::new_normalize(*rotation_axis);
                let r = UnitQuaternion::from_axis_angle(&axis, rotation.value(q));
                let t: Vector3<f64> = translations.iter().map(|(axis, f)| axis * f.value(q)).sum();
                Isometry3::from_parts(Translation3::from(t), r)
            }
        }
    }
}

impl JointDef {
    /// `X_FM(q)` and its derivative with respect to pedalopt's angle `joint`.
    fn mobilizer_derivative(&self, q: &JointAngles, joint: Joint) -> PoseDerivative {
        let mut x = PoseDerivative::from_isometry(&self.mobilizer(q));
        match &self.kind {
            JointKind::Weld => {}
            JointKind::Pin { coordinate } => {
                if coordinate.joint == joint {
                    x.dr = Vector3::<f64>::z().cross_matrix() * x.r * coordinate.sign;
                }
            }
            JointKind::Custom {
                rotation_axis,
                rotation,
                translations,
            } => {
                let axis = rotation_axis.normalize();
                x.dr = axis.cross_matrix() * x.r * rotation.derivative(q, joint);
                x.dt = translations
                    .iter()
                    .map(|(axis, f)| axis * f.derivative(q, joint))
                    .sum();
            }
        }
        x
    }
}

/// Kind of a muscle path point.
#[derive(Debug, Clone, PartialEq)]
enum PointKind {
    Fixed(Vector3<f64>),
    Conditional {
        location: Vector3<f64>,
        coordinate: CoordinateRef,
        range: [f64; 2],
    },
    /// `MovingPathPoint`: x, y, z each a function of a coordinate; `clamped`: the coordinate is
    /// clamped to its range first (OpenSim since 2013), else the functions see it unclamped.
    Moving {
        functions: Box<[CoordinateFunction; 3]>,
        clamped: bool,
    },
}

/// One path point of a muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct PathPoint {
    name: String,
    body: usize,
    kind: PointKind,
}

impl PathPoint {
    /// The point's OpenSim name (e.g. `psoas_r-P3`).
    pub fn name(&self) -> &str {
        &self.name
    }

    fn is_active(&self, q: &JointAngles) -> bool {
        match &self.kind {
            PointKind::Conditional {
                coordinate, range, ..
            } => {
                let v = coordinate.value(q);
                v >= range[0] - CONDITIONAL_RANGE_TOLERANCE
                    && v <= range[1] + CONDITIONAL_RANGE_TOLERANCE
            }
            _ => true,
        }
    }

    fn location(&self, q: &JointAngles) -> Vector3<f64> {
        match &self.kind {
            PointKind::Fixed(p) => *p,
            PointKind::Conditional { location, .. } => *location,
            PointKind::Moving {
                functions: f,
                clamped: false,
            } => Vector3::new(f[0].value(q), f[1].value(q), f[2].value(q)),
            PointKind::Moving {
                functions: f,
                clamped: true,
            } => Vector3::from_fn(|i, _| f[i].clamped_value_and_derivative(q, Joint::Hip).0),
        }
    }

    /// `∂(location in its body)/∂θ_joint`.
    fn location_derivative(&self, q: &JointAngles, joint: Joint) -> Vector3<f64> {
        match &self.kind {
            PointKind::Fixed(_) | PointKind::Conditional { .. } => Vector3::zeros(),
            PointKind::Moving { functions, clamped } => Vector3::from_fn(|i, _| {
                if *clamped {
                    functions[i].clamped_value_and_derivative(q, joint).1
                } else {
                    functions[i].derivative(q, joint)
                }
            }),
        }
    }

    /// Joints whose angle moves the point within its body or switches it on or off.
    fn coordinates(&self) -> Vec<Joint> {
        match &self.kind {
            PointKind::Fixed(_) => vec![],
            PointKind::Conditional { coordinate, .. } => vec![coordinate.joint],
            PointKind::Moving { functions, .. } => {
                functions.iter().filter_map(|f| f.coordinate()).collect()
            }
        }
    }
}

/// A conditional point's switching angle inside pedalopt's convention.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionalSwitch {
    /// Point name.
    pub point: String,
    /// Index of the point in the path.
    pub index: usize,
    /// Joint whose angle switches it.
    pub joint: Joint,
    /// The point is active for `joint` angles in `[active_from, active_to]` [rad, ours].
    pub active_from: f64,
    /// See `active_from`.
    pub active_to: f64,
}

/// The path of one muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct MusclePath {
    opensim_name: String,
    points: Vec<PathPoint>,
    wraps: Vec<PathWrap>,
}

/// A wrap cylinder placed in a body (OpenSim `WrapCylinder` in a body's `WrapObjectSet`).
#[derive(Debug, Clone, PartialEq)]
pub struct WrapObject {
    name: String,
    body: usize,
    /// Pose of the cylinder frame in the body frame (`xyz_rot`, `translation`).
    pose: Isometry3<f64>,
    cylinder: WrapCylinder,
}

impl WrapObject {
    /// OpenSim name (e.g. `KnExt_at_fem_r`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Shape and quadrant.
    pub fn cylinder(&self) -> &WrapCylinder {
        &self.cylinder
    }
}

/// A muscle's use of a wrap object (OpenSim `PathWrap`).
#[derive(Debug, Clone, PartialEq)]
pub struct PathWrap {
    /// Index into [`Geometry::wrap_objects`].
    object: usize,
    /// OpenSim `range`: 1-based first and last path point considered; a value < 1 means the
    /// first (last) point.
    range: [i64; 2],
}

impl MusclePath {
    /// OpenSim muscle name (e.g. `glut_max_r`).
    pub fn opensim_name(&self) -> &str {
        &self.opensim_name
    }

    /// Whether the path has wrap objects.
    pub fn has_wraps(&self) -> bool {
        !self.wraps.is_empty()
    }

    /// Path points in path order.
    pub fn points(&self) -> &[PathPoint] {
        &self.points
    }

    /// The conditional points and the angle interval (ours) where each is active.
    pub fn conditional_switches(&self) -> Vec<ConditionalSwitch> {
        self.points
            .iter()
            .enumerate()
            .filter_map(|(index, p)| match &p.kind {
                PointKind::Conditional {
                    coordinate, range, ..
                } => {
                    let a = range[0] / coordinate.sign;
                    let b = range[1] / coordinate.sign;
                    Some(ConditionalSwitch {
                        point: p.name.clone(),
                        index,
                        joint: coordinate.joint,
                        active_from: a.min(b),
                        active_to: a.max(b),
                    })
                }
                _ => None,
            })
            .collect()
    }
}

/// The loaded geometry: bodies, joint chain and muscle paths.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    source: PathBuf,
    bodies: Vec<String>,
    joints: Vec<JointDef>,
    /// For each pedalopt joint, the index of the body just distal to it.
    distal_body: [usize; 3],
    wrap_objects: Vec<WrapObject>,
    muscles: Vec<MusclePath>,
    muscle_map: Vec<(String, String)>,
    label: Option<String>,
}

/// Maximum number of passes over a muscle's wrap objects (OpenSim: 8, see [`WRAP_TOLERANCE`]).
pub const WRAP_MAX_PASSES: usize = 200;

/// The passes over a path with several wrap objects stop when the length changes by less than
/// this [m]. OpenSim stops at 0.5 mm (and after 8 passes); the passes converge to the path that
/// is tangent to every cylinder, and a tight tolerance keeps the length a smooth function of the
/// angles (needed for moment arms).
pub const WRAP_TOLERANCE: f64 = 1e-13;

/// One node of a wrapped path.
#[derive(Debug, Clone, Copy, PartialEq)]
enum NodeKind {
    /// Path point (index in the muscle's points).
    Point(usize),
    /// Tangent point of the muscle's `wrap`-th path wrap; `second`: the later one.
    Tangent { wrap: usize, second: bool },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    x: Point3<f64>,
    kind: NodeKind,
    /// Length on the cylinder surface from the previous node (second tangent points only).
    surface: f64,
}

impl Node {
    fn same_wrap(&self, other: &Node) -> bool {
        matches!((self.kind, other.kind),
            (NodeKind::Tangent { wrap: a, .. }, NodeKind::Tangent { wrap: b, .. }) if a == b)
    }
}

/// A muscle path as evaluated at one configuration, with its wrap tangent points.
#[derive(Debug, Clone, PartialEq)]
pub struct WrappedPath {
    nodes: Vec<Node>,
    /// Length [m].
    pub length: f64,
    /// Passes over the wrap objects.
    pub passes: usize,
    /// Whether the passes converged to [`WRAP_TOLERANCE`] (always for fewer than 2 wraps).
    pub converged: bool,
}

impl WrappedPath {
    /// For each of the muscle's path wraps (in file order), whether it wraps at this
    /// configuration.
    pub fn wrapping(&self, wraps: usize) -> Vec<bool> {
        (0..wraps)
            .map(|w| {
                self.nodes
                    .iter()
                    .any(|n| matches!(n.kind, NodeKind::Tangent { wrap, .. } if wrap == w))
            })
            .collect()
    }

    /// Tangent points of the `w`-th path wrap in the root frame, if it wraps.
    pub fn tangent_points(&self, w: usize) -> Option<(Point3<f64>, Point3<f64>)> {
        let mut it = self
            .nodes
            .iter()
            .filter(|n| matches!(n.kind, NodeKind::Tangent { wrap, .. } if wrap == w));
        Some((it.next()?.x, it.next()?.x))
    }
}

fn nodes_length(nodes: &[Node]) -> f64 {
    nodes
        .windows(2)
        .map(|p| {
            if p[0].same_wrap(&p[1]) {
                p[1].surface
            } else {
                (p[1].x - p[0].x).norm()
            }
        })
        .sum()
}

/// Pose `(R, t)` and its derivative with respect to one joint angle.
#[derive(Debug, Clone, Copy)]
struct PoseDerivative {
    r: Matrix3<f64>,
    t: Vector3<f64>,
    dr: Matrix3<f64>,
    dt: Vector3<f64>,
}

impl PoseDerivative {
    fn from_isometry(x: &Isometry3<f64>) -> Self {
        Self {
            r: x.rotation.to_rotation_matrix().into_inner(),
            t: x.translation.vector,
            dr: Matrix3::zeros(),
            dt: Vector3::zeros(),
        }
    }

    /// `self · other`, product rule.
    fn compose(&self, other: &PoseDerivative) -> PoseDerivative {
        PoseDerivative {
            r: self.r * other.r,
            t: self.r * other.t + self.t,
            dr: self.dr * other.r + self.r * other.dr,
            dt: self.dr * other.t + self.r * other.dt + self.dt,
        }
    }

    /// Velocity (per unit angle) of the body-fixed point with body coordinates `p`.
    fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.dr * p + self.dt
    }
}

impl Geometry {
    /// Load a geometry file.
    pub fn load(path: &Path) -> Result<Self, PathFitError> {
        let text = std::fs::read_to_string(path).map_err(|source| PathFitError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parse a geometry file's text; `path` is only used in error messages.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, PathFitError> {
        let raw: RawFile = toml::from_str(text).map_err(|e| PathFitError::Toml {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        build(raw, path)
    }

    /// The file this geometry was read from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// All muscle paths, in file order.
    pub fn muscles(&self) -> &[MusclePath] {
        &self.muscles
    }

    /// A muscle path by OpenSim name.
    pub fn muscle(&self, opensim_name: &str) -> Option<&MusclePath> {
        self.muscles.iter().find(|m| m.opensim_name == opensim_name)
    }

    /// Pose of every body in the root (pelvis) frame.
    fn body_poses(&self, q: &JointAngles) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); self.bodies.len()];
        for j in &self.joints {
            poses[j.child] =
                poses[j.parent] * j.parent_offset * j.mobilizer(q) * j.child_offset_inverse;
        }
        poses
    }

    /// Poses of every body and their derivatives with respect to pedalopt's angle `joint`.
    fn body_pose_derivatives(&self, q: &JointAngles, joint: Joint) -> Vec<PoseDerivative> {
        let identity = PoseDerivative::from_isometry(&Isometry3::identity());
        let mut poses = vec![identity; self.bodies.len()];
        for j in &self.joints {
            poses[j.child] = poses[j.parent]
                .compose(&PoseDerivative::from_isometry(&j.parent_offset))
                .compose(&j.mobilizer_derivative(q, joint))
                .compose(&PoseDerivative::from_isometry(&j.child_offset_inverse));
        }
        poses
    }

    /// The wrap objects, in file order.
    pub fn wrap_objects(&self) -> &[WrapObject] {
        &self.wrap_objects
    }

    /// The wrap objects a muscle's path wraps over, in its order.
    pub fn path_wrap_objects(&self, muscle: &MusclePath) -> Vec<&WrapObject> {
        muscle
            .wraps
            .iter()
            .map(|w| &self.wrap_objects[w.object])
            .collect()
    }

    /// The path for pedalopt muscle `name` (`GMAX`, ...) by the file's `[muscle_map]`, if it has
    /// one; else the path with OpenSim name `opensim_name`.
    pub fn muscle_for(&self, name: &str, opensim_name: &str) -> Option<&MusclePath> {
        if self.muscle_map.is_empty() {
            return self.muscle(opensim_name);
        }
        let (_, path) = self.muscle_map.iter().find(|(n, _)| n == name)?;
        self.muscle(path)
    }

    /// The file's `[muscle_map]` (pedalopt name, OpenSim path name), in file order.
    pub fn muscle_map(&self) -> &[(String, String)] {
        &self.muscle_map
    }

    /// The file's `provenance.label` (a short name of the source, used in `[muscle.path]`
    /// `source` strings).
    pub fn label(&self) -> Option<&str> {
        self.label.as_deref()
    }

    /// The path at `q` with a given active set, with OpenSim's `GeometryPath::applyWrapObjects`
    /// logic: for each path wrap in order, its old tangent points are removed; of the segments
    /// of the current path (which holds the other wraps' tangent points) between the first and
    /// last active points of its `range`, the first that meets the cylinder is wrapped
    /// (mandatory), else the one whose wrap lengthens the path least (a quadrant-forced wrap),
    /// skipping segments whose two ends are tangent points of one wrap; the two tangent points
    /// are inserted. With several wraps this is repeated until the length changes by less than
    /// [`WRAP_TOLERANCE`] (at most [`WRAP_MAX_PASSES`] passes); after the first pass, if the
    /// first wrap did not wrap and the second had a point inside its radius, the first two swap
    /// order (as OpenSim does).
    pub fn wrapped_path(
        &self,
        muscle: &MusclePath,
        q: &JointAngles,
        active: &[bool],
    ) -> WrappedPath {
        let poses = self.body_poses(q);
        let mut nodes: Vec<Node> = muscle
            .points
            .iter()
            .enumerate()
            .filter(|&(i, _)| active[i])
            .map(|(i, p)| Node {
                x: poses[p.body] * Point3::from(p.location(q)),
                kind: NodeKind::Point(i),
                surface: 0.0,
            })
            .collect();
        let n = muscle.wraps.len();
        if n == 0 {
            let length = nodes_length(&nodes);
            return WrappedPath {
                nodes,
                length,
                passes: 0,
                converged: true,
            };
        }
        let frames: Vec<Isometry3<f64>> = muscle
            .wraps
            .iter()
            .map(|w| {
                let o = &self.wrap_objects[w.object];
                poses[o.body] * o.pose
            })
            .collect();
        let mut order: Vec<usize> = (0..n).collect();
        let mut results = vec![WrapOutcome::NoWrap; n];
        let max_passes = if n < 2 { 1 } else { WRAP_MAX_PASSES };
        let mut last = f64::INFINITY;
        let mut length = f64::NAN;
        let mut converged = n < 2;
        let mut passes = 0;
        let np = muscle.points.len();
        for pass in 0..max_passes {
            passes = pass + 1;
            for i in 0..n {
                results[i] = WrapOutcome::NoWrap;
                let w = order[i];
                nodes.retain(|nd| !matches!(nd.kind, NodeKind::Tangent { wrap, .. } if wrap == w));
                let range = muscle.wraps[w].range;
                let first = if range[0] < 1 {
                    0
                } else {
                    range[0] as usize - 1
                };
                let last_point = if range[1] < 1 {
                    np - 1
                } else {
                    range[1] as usize - 1
                };
                let Some(smp) = (first..=last_point).find(|&j| active[j]) else {
                    continue;
                };
                let emp = (first..=last_point)
                    .rev()
                    .find(|&j| active[j])
                    .expect("smp exists");
                let find = |j: usize| nodes.iter().position(|nd| nd.kind == NodeKind::Point(j));
                let (Some(start), Some(end)) = (find(smp), find(emp)) else {
                    continue;
                };
                let frame = frames[w];
                let inverse = frame.inverse();
                let mut best = None;
                let mut min_change = f64::INFINITY;
                for p in start..end {
                    if nodes[p].same_wrap(&nodes[p + 1]) {
                        continue;
                    }
                    let (x1, x2) = (inverse * nodes[p].x, inverse * nodes[p + 1].x);
                    let outcome = self.wrap_objects[muscle.wraps[w].object]
                        .cylinder
                        .wrap(&x1, &x2);
                    results[i] = outcome;
                    if let WrapOutcome::Wrapped { mandatory, path } = outcome {
                        if mandatory {
                            best = Some((p, path));
                            break;
                        }
                        let change = path.length - (x2 - x1).norm();
                        if change < min_change {
                            min_change = change;
                            best = Some((p, path));
                        }
                    }
                }
                if let Some((p, path)) = best {
                    nodes.insert(
                        p + 1,
                        Node {
                            x: frame * path.t1,
                            kind: NodeKind::Tangent {
                                wrap: w,
                                second: false,
                            },
                            surface: 0.0,
                        },
                    );
                    nodes.insert(
                        p + 2,
                        Node {
                            x: frame * path.t2,
                            kind: NodeKind::Tangent {
                                wrap: w,
                                second: true,
                            },
                            surface: path.surface_length,
                        },
                    );
                }
            }
            length = nodes_length(&nodes);
            if (length - last).abs() < WRAP_TOLERANCE {
                converged = true;
                break;
            }
            last = length;
            if pass == 0
                && n > 1
                && results[0] == WrapOutcome::NoWrap
                && results[1] == WrapOutcome::InsideRadius
            {
                order.swap(0, 1);
                nodes.retain(|nd| !matches!(nd.kind, NodeKind::Tangent { wrap: 0, .. }));
            }
        }
        WrappedPath {
            nodes,
            length,
            passes,
            converged,
        }
    }

    /// Moment arm `−∂L/∂θ_joint` [m] from hand-derived derivatives (no differencing): the path is
    /// locally shortest with respect to its tangent points, so (envelope theorem)
    /// `∂L/∂θ = Σ_straight pieces AB  û_AB · (v_B − v_A)`, where `v` is the velocity per unit angle
    /// of a node: of the path point (body motion plus a moving point's own motion) or, for a
    /// tangent point, of the material point of the cylinder's body it lies on; the pieces on a
    /// cylinder's surface move rigidly with it and contribute nothing. Body velocities come
    /// from the joint chain's analytic derivatives (pin rotations, the CustomJoint's rotation
    /// and translation functions, spline derivatives).
    pub fn moment_arm_analytic(
        &self,
        muscle: &MusclePath,
        q: &JointAngles,
        joint: Joint,
        active: &[bool],
    ) -> f64 {
        let path = self.wrapped_path(muscle, q, active);
        let d = self.body_pose_derivatives(q, joint);
        let velocity = |node: &Node| -> Vector3<f64> {
            match node.kind {
                NodeKind::Point(i) => {
                    let p = &muscle.points[i];
                    let b = &d[p.body];
                    b.point_velocity(&p.location(q)) + b.r * p.location_derivative(q, joint)
                }
                NodeKind::Tangent { wrap, .. } => {
                    let body = self.wrap_objects[muscle.wraps[wrap].object].body;
                    let b = &d[body];
                    let local = b.r.transpose() * (node.x.coords - b.t);
                    b.point_velocity(&local)
                }
            }
        };
        let mut dl = 0.0;
        for pair in path.nodes.windows(2) {
            if pair[0].same_wrap(&pair[1]) {
                continue;
            }
            let chord = pair[1].x - pair[0].x;
            let norm = chord.norm();
            // Coincident consecutive points (recfem_r-P3/P4 of the Park model are one moving
            // point listed twice) move together: their piece stays of zero length.
            if norm == 0.0 {
                continue;
            }
            dl += (chord / norm).dot(&(velocity(&pair[1]) - velocity(&pair[0])));
        }
        -dl
    }

    /// Positions in the pelvis frame of the path's points (`None` for inactive points).
    pub fn point_positions(
        &self,
        muscle: &MusclePath,
        q: &JointAngles,
    ) -> Vec<Option<Point3<f64>>> {
        let poses = self.body_poses(q);
        muscle
            .points
            .iter()
            .map(|p| {
                p.is_active(q)
                    .then(|| poses[p.body] * Point3::from(p.location(q)))
            })
            .collect()
    }

    /// Which points are active at `q`.
    pub fn active_set(&self, muscle: &MusclePath, q: &JointAngles) -> Vec<bool> {
        muscle.points.iter().map(|p| p.is_active(q)).collect()
    }

    /// Path length at `q` with a given active set (one flag per point).
    pub fn length_with_active_set(
        &self,
        muscle: &MusclePath,
        q: &JointAngles,
        active: &[bool],
    ) -> f64 {
        if muscle.has_wraps() {
            return self.wrapped_path(muscle, q, active).length;
        }
        let poses = self.body_poses(q);
        let mut length = 0.0;
        let mut previous: Option<Point3<f64>> = None;
        for (p, &on) in muscle.points.iter().zip(active) {
            if !on {
                continue;
            }
            let x = poses[p.body] * Point3::from(p.location(q));
            if let Some(prev) = previous {
                length += (x - prev).norm();
            }
            previous = Some(x);
        }
        length
    }

    /// Exact MTU length [m] at `q` (pedalopt angles, rad).
    pub fn length(&self, muscle: &MusclePath, q: &JointAngles) -> f64 {
        self.length_with_active_set(muscle, q, &self.active_set(muscle, q))
    }

    /// Exact moment arm `−∂L/∂θ_joint` [m] at `q`. Paths without wrap objects: central
    /// difference (step [`MOMENT_ARM_STEP`]) of the length with the active set frozen at `q`, so
    /// that the stencil never straddles a conditional-point switch (it is the moment arm of the
    /// path as it is at `q`). Paths with wrap objects: [`Geometry::moment_arm_analytic`] (no
    /// stencil, so none straddles a wrap switching on or off).
    pub fn moment_arm(&self, muscle: &MusclePath, q: &JointAngles, joint: Joint) -> f64 {
        self.moment_arm_with_active_set(muscle, q, joint, &self.active_set(muscle, q))
    }

    /// Moment arm `−∂L/∂θ_joint` [m] of the path with a given active set.
    pub fn moment_arm_with_active_set(
        &self,
        muscle: &MusclePath,
        q: &JointAngles,
        joint: Joint,
        active: &[bool],
    ) -> f64 {
        if muscle.has_wraps() {
            return self.moment_arm_analytic(muscle, q, joint, active);
        }
        let h = MOMENT_ARM_STEP;
        let mut plus = *q;
        plus.set(joint, q.get(joint) + h);
        let mut minus = *q;
        minus.set(joint, q.get(joint) - h);
        let dl = self.length_with_active_set(muscle, &plus, active)
            - self.length_with_active_set(muscle, &minus, active);
        -dl / (2.0 * h)
    }

    /// The joints the muscle crosses, proximal first: a joint is crossed when the path has
    /// points (or wrap objects) on bodies on both sides of it. Joints whose angle moves a point within its body
    /// or switches a conditional point are added too (none that is not also crossed exists in
    /// gait10dof18musc; the rule only keeps the length a function of the listed joints).
    pub fn crossed_joints(&self, muscle: &MusclePath) -> Vec<Joint> {
        let mut crossed = BTreeSet::new();
        for joint in Joint::ALL {
            let distal = self.descendants(self.distal_body[joint as usize]);
            let bodies: Vec<usize> = muscle
                .points
                .iter()
                .map(|p| p.body)
                .chain(
                    muscle
                        .wraps
                        .iter()
                        .map(|w| self.wrap_objects[w.object].body),
                )
                .collect();
            let on_distal = bodies.iter().any(|b| distal.contains(b));
            let on_proximal = bodies.iter().any(|b| !distal.contains(b));
            if on_distal && on_proximal {
                crossed.insert(joint);
            }
        }
        for p in &muscle.points {
            crossed.extend(p.coordinates());
        }
        crossed.into_iter().collect()
    }

    /// `body` and every body distal to it.
    fn descendants(&self, body: usize) -> BTreeSet<usize> {
        let mut set = BTreeSet::from([body]);
        // Joints are stored root first, so one pass suffices.
        for j in &self.joints {
            if set.contains(&j.parent) {
                set.insert(j.child);
            }
        }
        set
    }
}

// ------------------------------------------------------------------------------------------
// On-disk schema
// ------------------------------------------------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    provenance: toml::Table,
    /// `"clamped"` (default, OpenSim) or `"unclamped"`: whether a MovingPathPoint's functions
    /// see its coordinate clamped to the coordinate's range.
    moving_point_coordinates: Option<String>,
    /// pedalopt muscle name -> path (`opensim_name`) in this file.
    #[serde(default)]
    muscle_map: std::collections::BTreeMap<String, String>,
    coordinate: Vec<RawCoordinate>,
    joint: Vec<RawJoint>,
    #[serde(default)]
    wrap: Vec<RawWrap>,
    muscle: Vec<RawMuscle>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWrap {
    name: String,
    #[serde(rename = "type")]
    kind: String,
    body: String,
    xyz_rot: [f64; 3],
    translation: [f64; 3],
    radius: f64,
    length: f64,
    quadrant: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPathWrap {
    object: String,
    method: String,
    range: [i64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCoordinate {
    name: String,
    joint: String,
    ours: String,
    sign: f64,
    range: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    name: String,
    #[serde(rename = "type")]
    kind: String,
    parent: String,
    child: String,
    coordinate: Option<String>,
    location_in_parent: [f64; 3],
    orientation_in_parent: [f64; 3],
    location_in_child: [f64; 3],
    orientation_in_child: [f64; 3],
    rotation1: Option<RawFunction>,
    rotation2: Option<RawFunction>,
    rotation3: Option<RawFunction>,
    translation1: Option<RawFunction>,
    translation2: Option<RawFunction>,
    translation3: Option<RawFunction>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFunction {
    axis: Option<[f64; 3]>,
    coordinate: Option<String>,
    function: String,
    coefficients: Option<Vec<f64>>,
    value: Option<f64>,
    x: Option<Vec<f64>>,
    y: Option<Vec<f64>>,
    /// MultiplierFunction only: the factor and the kind of the function it multiplies.
    scale: Option<f64>,
    inner: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMuscle {
    opensim_name: String,
    point: Vec<RawPoint>,
    #[serde(default)]
    wrap: Vec<RawPathWrap>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPoint {
    name: String,
    #[serde(rename = "type")]
    kind: String,
    body: String,
    location: Option<[f64; 3]>,
    coordinate: Option<String>,
    range: Option<[f64; 2]>,
    x: Option<RawFunction>,
    y: Option<RawFunction>,
    z: Option<RawFunction>,
}

/// Builds validated geometry, naming the file and field of every problem.
struct Builder<'a> {
    path: &'a Path,
    coordinates: Vec<(String, CoordinateRef)>,
    bodies: Vec<String>,
}

impl Builder<'_> {
    fn field_error(&self, field: &str, message: impl Into<String>) -> PathFitError {
        PathFitError::Field {
            path: self.path.to_path_buf(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn coordinate(&self, field: &str, name: &str) -> Result<CoordinateRef, PathFitError> {
        self.coordinates
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, c)| *c)
            .ok_or_else(|| self.field_error(field, format!("unknown coordinate `{name}`")))
    }

    fn body(&self, field: &str, name: &str) -> Result<usize, PathFitError> {
        self.bodies
            .iter()
            .position(|b| b == name)
            .ok_or_else(|| PathFitError::UnknownBody {
                path: self.path.to_path_buf(),
                field: field.to_string(),
                body: name.to_string(),
            })
    }

    fn function(&self, field: &str, raw: &RawFunction) -> Result<CoordinateFunction, PathFitError> {
        if raw.function == "MultiplierFunction" {
            let scale = raw
                .scale
                .ok_or_else(|| self.field_error(field, "MultiplierFunction needs `scale`"))?;
            if !scale.is_finite() {
                return Err(self.field_error(&format!("{field}.scale"), "not finite"));
            }
            let inner = raw.inner.clone().ok_or_else(|| {
                self.field_error(
                    field,
                    "MultiplierFunction needs `inner` (Constant, LinearFunction, SimmSpline)",
                )
            })?;
            if inner == "MultiplierFunction" {
                return Err(self.field_error(
                    &format!("{field}.inner"),
                    "a MultiplierFunction of a MultiplierFunction is not supported",
                ));
            }
            let inner_raw = RawFunction {
                axis: raw.axis,
                coordinate: raw.coordinate.clone(),
                function: inner,
                coefficients: raw.coefficients.clone(),
                value: raw.value,
                x: raw.x.clone(),
                y: raw.y.clone(),
                scale: None,
                inner: None,
            };
            let function = self.function(&format!("{field}.inner"), &inner_raw)?;
            return Ok(CoordinateFunction::Multiplier {
                scale,
                function: Box::new(function),
            });
        }
        if raw.scale.is_some() || raw.inner.is_some() {
            return Err(
                self.field_error(field, "`scale`/`inner` belong to a MultiplierFunction only")
            );
        }
        let needs_coordinate = || -> Result<CoordinateRef, PathFitError> {
            let name = raw
                .coordinate
                .as_deref()
                .ok_or_else(|| self.field_error(field, "missing `coordinate`"))?;
            self.coordinate(&format!("{field}.coordinate"), name)
        };
        match raw.function.as_str() {
            "Constant" => {
                let v = raw
                    .value
                    .ok_or_else(|| self.field_error(field, "Constant needs `value`"))?;
                Ok(CoordinateFunction::Constant(v))
            }
            "LinearFunction" => {
                let c = raw.coefficients.as_deref().ok_or_else(|| {
                    self.field_error(field, "LinearFunction needs `coefficients`")
                })?;
                let [slope, intercept] = c else {
                    return Err(self.field_error(
                        &format!("{field}.coefficients"),
                        format!("needs 2 values (slope, intercept), has {}", c.len()),
                    ));
                };
                Ok(CoordinateFunction::Linear {
                    coordinate: needs_coordinate()?,
                    slope: *slope,
                    intercept: *intercept,
                })
            }
            "SimmSpline" => {
                let (Some(x), Some(y)) = (&raw.x, &raw.y) else {
                    return Err(self.field_error(field, "SimmSpline needs `x` and `y`"));
                };
                let spline = SimmSpline::new(x.clone(), y.clone()).map_err(|source| {
                    PathFitError::MalformedSpline {
                        path: self.path.to_path_buf(),
                        field: field.to_string(),
                        source,
                    }
                })?;
                Ok(CoordinateFunction::Spline {
                    coordinate: needs_coordinate()?,
                    spline,
                })
            }
            other => Err(self.field_error(
                &format!("{field}.function"),
                format!(
                    "unsupported function `{other}` (Constant, LinearFunction, SimmSpline, MultiplierFunction)"
                ),
            )),
        }
    }

    fn axis(&self, field: &str, raw: &RawFunction) -> Result<Vector3<f64>, PathFitError> {
        let a = raw
            .axis
            .ok_or_else(|| self.field_error(field, "missing `axis`"))?;
        let v = Vector3::from(a);
        if v.norm() < 1e-12 {
            return Err(self.field_error(&format!("{field}.axis"), "zero axis"));
        }
        Ok(v.normalize())
    }
}

/// Body-fixed x-y-z rotation sequence, as OpenSim's `orientation` properties.
fn offset_frame(location: [f64; 3], orientation: [f64; 3]) -> Isometry3<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::x_axis(), orientation[0])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), orientation[1])
        * Rotation3::from_axis_angle(&Vector3::z_axis(), orientation[2]);
    Isometry3::from_parts(
        Translation3::from(Vector3::from(location)),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn build(raw: RawFile, path: &Path) -> Result<Geometry, PathFitError> {
    let mut b = Builder {
        path,
        coordinates: Vec::new(),
        bodies: Vec::new(),
    };
    let mut coordinate_joints: Vec<(String, Joint)> = Vec::new();
    for (i, c) in raw.coordinate.iter().enumerate() {
        let field = format!("coordinate[{i}] ({})", c.name);
        let joint = Joint::from_name(&c.ours).ok_or_else(|| {
            b.field_error(
                &format!("{field}.ours"),
                format!("`{}` is not one of hip, knee, ankle", c.ours),
            )
        })?;
        if c.sign != 1.0 && c.sign != -1.0 {
            return Err(b.field_error(&format!("{field}.sign"), "must be 1.0 or -1.0"));
        }
        if coordinate_joints.iter().any(|(_, j)| *j == joint) {
            return Err(b.field_error(&field, format!("second coordinate for `{}`", c.ours)));
        }
        if c.range[0]
            .partial_cmp(&c.range[1])
            .is_none_or(|o| o.is_gt())
        {
            return Err(b.field_error(&format!("{field}.range"), "range[0] > range[1]"));
        }
        b.coordinates.push((
            c.name.clone(),
            CoordinateRef {
                joint,
                sign: c.sign,
                range: c.range,
            },
        ));
        coordinate_joints.push((c.joint.clone(), joint));
    }

    // Joint chain, root first.
    let root = raw
        .joint
        .first()
        .map(|j| j.parent.clone())
        .ok_or_else(|| b.field_error("joint", "no joints"))?;
    b.bodies.push(root);
    let mut joints = Vec::new();
    let mut distal_body: [Option<usize>; 3] = [None; 3];
    for (i, j) in raw.joint.iter().enumerate() {
        let field = format!("joint[{i}] ({})", j.name);
        let parent = b.body(&format!("{field}.parent"), &j.parent).map_err(|_| {
            b.field_error(
                &format!("{field}.parent"),
                format!(
                    "body `{}` is not the root or the child of an earlier joint (list joints root first)",
                    j.parent
                ),
            )
        })?;
        if b.bodies.contains(&j.child) {
            return Err(b.field_error(
                &format!("{field}.child"),
                format!("body `{}` already has a parent joint", j.child),
            ));
        }
        b.bodies.push(j.child.clone());
        let child = b.bodies.len() - 1;

        let function_fields = [
            ("rotation1", &j.rotation1),
            ("rotation2", &j.rotation2),
            ("rotation3", &j.rotation3),
            ("translation1", &j.translation1),
            ("translation2", &j.translation2),
            ("translation3", &j.translation3),
        ];
        let kind = match j.kind.as_str() {
            "PinJoint" | "WeldJoint" => {
                if let Some((name, _)) = function_fields.iter().find(|(_, f)| f.is_some()) {
                    return Err(b.field_error(
                        &format!("{field}.{name}"),
                        format!("only a CustomJoint has `{name}`"),
                    ));
                }
                if j.kind == "PinJoint" {
                    let name = j
                        .coordinate
                        .as_deref()
                        .ok_or_else(|| b.field_error(&field, "PinJoint needs `coordinate`"))?;
                    JointKind::Pin {
                        coordinate: b.coordinate(&format!("{field}.coordinate"), name)?,
                    }
                } else {
                    if j.coordinate.is_some() {
                        return Err(b.field_error(
                            &format!("{field}.coordinate"),
                            "a WeldJoint has no coordinate",
                        ));
                    }
                    JointKind::Weld
                }
            }
            "CustomJoint" => {
                let mut functions = Vec::new();
                for (name, f) in function_fields {
                    let f = f.as_ref().ok_or_else(|| {
                        b.field_error(&field, format!("CustomJoint needs `{name}`"))
                    })?;
                    let sub = format!("{field}.{name}");
                    functions.push((b.axis(&sub, f)?, b.function(&sub, f)?));
                }
                let mut functions = functions.into_iter();
                let (rotation_axis, rotation) = functions.next().expect("6 functions");
                // Only rotation1 may move: the order in which several rotations compose is
                // not needed for the Delp knee and is not implemented.
                for name in ["rotation2", "rotation3"] {
                    let (_, f) = functions.next().expect("6 functions");
                    if f != CoordinateFunction::Constant(0.0) {
                        return Err(b.field_error(
                            &format!("{field}.{name}"),
                            "only rotation1 may be non-zero (Constant 0 expected)",
                        ));
                    }
                }
                let translations: Vec<_> = functions.collect();
                let translations: [(Vector3<f64>, CoordinateFunction); 3] =
                    translations.try_into().expect("3 translations");
                JointKind::Custom {
                    rotation_axis,
                    rotation,
                    translations: Box::new(translations),
                }
            }
            other => {
                return Err(b.field_error(
                    &format!("{field}.type"),
                    format!("unsupported joint type `{other}` (PinJoint, CustomJoint, WeldJoint)"),
                ));
            }
        };
        if let Some((_, joint)) = coordinate_joints.iter().find(|(n, _)| *n == j.name) {
            distal_body[*joint as usize] = Some(child);
        }
        joints.push(JointDef {
            name: j.name.clone(),
            kind,
            parent,
            child,
            parent_offset: offset_frame(j.location_in_parent, j.orientation_in_parent),
            child_offset_inverse: offset_frame(j.location_in_child, j.orientation_in_child)
                .inverse(),
        });
    }
    let mut distal = [0usize; 3];
    for joint in Joint::ALL {
        distal[joint as usize] = distal_body[joint as usize].ok_or_else(|| {
            b.field_error(
                "coordinate",
                format!("no joint listed for pedalopt's `{}`", joint.name()),
            )
        })?;
    }
    // Joint names in the coordinate table must exist.
    for (name, _) in &coordinate_joints {
        if !joints.iter().any(|j: &JointDef| &j.name == name) {
            return Err(b.field_error("coordinate", format!("unknown joint `{name}`")));
        }
    }

    let clamped = match raw.moving_point_coordinates.as_deref() {
        None | Some("clamped") => true,
        Some("unclamped") => false,
        Some(other) => {
            return Err(b.field_error(
                "moving_point_coordinates",
                format!("`{other}` is not `clamped` or `unclamped`"),
            ));
        }
    };

    let mut wrap_objects: Vec<WrapObject> = Vec::new();
    for (wi, w) in raw.wrap.iter().enumerate() {
        let field = format!("wrap[{wi}] ({})", w.name);
        if wrap_objects.iter().any(|o| o.name == w.name) {
            return Err(b.field_error(&format!("{field}.name"), "duplicate wrap object"));
        }
        if w.kind != "WrapCylinder" {
            return Err(b.field_error(
                &format!("{field}.type"),
                format!("unsupported wrap object type `{}` (WrapCylinder)", w.kind),
            ));
        }
        let body = b.body(&format!("{field}.body"), &w.body)?;
        if !(w.radius.is_finite() && w.radius > 0.0) {
            return Err(b.field_error(
                &format!("{field}.radius"),
                format!("must be > 0, is {}", w.radius),
            ));
        }
        if !(w.length.is_finite() && w.length > 0.0) {
            return Err(b.field_error(
                &format!("{field}.length"),
                format!("must be > 0, is {}", w.length),
            ));
        }
        let quadrant = Quadrant::parse(&w.quadrant).ok_or_else(|| {
            b.field_error(
                &format!("{field}.quadrant"),
                format!(
                    "unknown quadrant `{}` (all, +x, -x, +y, -y; OpenSim also spells x, X, +X, ...)",
                    w.quadrant
                ),
            )
        })?;
        if w.xyz_rot
            .iter()
            .chain(&w.translation)
            .any(|v| !v.is_finite())
        {
            return Err(b.field_error(&field, "xyz_rot/translation not finite"));
        }
        wrap_objects.push(WrapObject {
            name: w.name.clone(),
            body,
            pose: offset_frame(w.translation, w.xyz_rot),
            cylinder: WrapCylinder::new(w.radius, w.length, quadrant).expect("checked above"),
        });
    }

    let mut muscles = Vec::new();
    for (mi, m) in raw.muscle.iter().enumerate() {
        let mfield = format!("muscle[{mi}] ({})", m.opensim_name);
        if muscles
            .iter()
            .any(|x: &MusclePath| x.opensim_name == m.opensim_name)
        {
            return Err(b.field_error(&mfield, "duplicate muscle"));
        }
        if m.point.len() < 2 {
            return Err(b.field_error(&mfield, "a path needs at least 2 points"));
        }
        let mut points = Vec::new();
        for (pi, p) in m.point.iter().enumerate() {
            let field = format!("{mfield}.point[{pi}] ({})", p.name);
            let body = b.body(&format!("{field}.body"), &p.body)?;
            let location = || {
                p.location
                    .map(Vector3::from)
                    .ok_or_else(|| b.field_error(&field, format!("{} needs `location`", p.kind)))
            };
            let kind = match p.kind.as_str() {
                "PathPoint" => PointKind::Fixed(location()?),
                "ConditionalPathPoint" => {
                    let name = p.coordinate.as_deref().ok_or_else(|| {
                        b.field_error(&field, "ConditionalPathPoint needs `coordinate`")
                    })?;
                    let range = p.range.ok_or_else(|| {
                        b.field_error(&field, "ConditionalPathPoint needs `range`")
                    })?;
                    if range[0].partial_cmp(&range[1]).is_none_or(|o| o.is_gt()) {
                        return Err(b.field_error(&format!("{field}.range"), "range[0] > range[1]"));
                    }
                    PointKind::Conditional {
                        location: location()?,
                        coordinate: b.coordinate(&format!("{field}.coordinate"), name)?,
                        range,
                    }
                }
                "MovingPathPoint" => {
                    if p.location.is_some() {
                        return Err(b.field_error(
                            &format!("{field}.location"),
                            "a MovingPathPoint's location is given by x, y, z",
                        ));
                    }
                    let f = |axis: &str, raw: &Option<RawFunction>| {
                        let sub = format!("{field}.{axis}");
                        let raw = raw
                            .as_ref()
                            .ok_or_else(|| b.field_error(&field, format!("missing `{axis}`")))?;
                        b.function(&sub, raw)
                    };
                    PointKind::Moving {
                        functions: Box::new([f("x", &p.x)?, f("y", &p.y)?, f("z", &p.z)?]),
                        clamped,
                    }
                }
                other => {
                    return Err(b.field_error(
                        &format!("{field}.type"),
                        format!(
                            "unsupported point type `{other}` (PathPoint, ConditionalPathPoint, MovingPathPoint)"
                        ),
                    ));
                }
            };
            if p.kind != "ConditionalPathPoint" && (p.range.is_some() || p.coordinate.is_some()) {
                return Err(b.field_error(
                    &field,
                    "`coordinate`/`range` belong to a ConditionalPathPoint only",
                ));
            }
            if p.kind != "MovingPathPoint" && (p.x.is_some() || p.y.is_some() || p.z.is_some()) {
                return Err(b.field_error(&field, "`x`/`y`/`z` belong to a MovingPathPoint only"));
            }
            points.push(PathPoint {
                name: p.name.clone(),
                body,
                kind,
            });
        }
        let np = points.len() as i64;
        let mut wraps = Vec::new();
        for (wi, w) in m.wrap.iter().enumerate() {
            let field = format!("{mfield}.wrap[{wi}]");
            let object = wrap_objects
                .iter()
                .position(|o| o.name == w.object)
                .ok_or_else(|| {
                    b.field_error(
                        &format!("{field}.object"),
                        format!("no [[wrap]] named `{}`", w.object),
                    )
                })?;
            if !matches!(w.method.as_str(), "hybrid" | "midpoint" | "axial") {
                return Err(b.field_error(
                    &format!("{field}.method"),
                    format!("unknown method `{}` (hybrid, midpoint, axial)", w.method),
                ));
            }
            for v in w.range {
                if v > np {
                    return Err(b.field_error(
                        &format!("{field}.range"),
                        format!("point {v} (1-based) but the path has {np} points"),
                    ));
                }
            }
            if w.range[0] >= 1 && w.range[1] >= 1 && w.range[0] > w.range[1] {
                return Err(b.field_error(&format!("{field}.range"), "range[0] > range[1]"));
            }
            if wraps.iter().any(|x: &PathWrap| x.object == object) {
                return Err(b.field_error(
                    &format!("{field}.object"),
                    format!("`{}` listed twice", w.object),
                ));
            }
            wraps.push(PathWrap {
                object,
                range: w.range,
            });
        }
        muscles.push(MusclePath {
            opensim_name: m.opensim_name.clone(),
            points,
            wraps,
        });
    }
    let mut muscle_map = Vec::new();
    for (name, path_name) in &raw.muscle_map {
        if !muscles.iter().any(|m| &m.opensim_name == path_name) {
            return Err(b.field_error(
                &format!("muscle_map.{name}"),
                format!("no [[muscle]] has opensim_name `{path_name}`"),
            ));
        }
        muscle_map.push((name.clone(), path_name.clone()));
    }
    let label = match raw.provenance.get("label") {
        None => None,
        Some(toml::Value::String(s)) => Some(s.clone()),
        Some(_) => return Err(b.field_error("provenance.label", "must be a string")),
    };

    Ok(Geometry {
        source: path.to_path_buf(),
        bodies: b.bodies,
        joints,
        distal_body: distal,
        wrap_objects,
        muscles,
        muscle_map,
        label,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
