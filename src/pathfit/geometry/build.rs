//! Building a validated [`Geometry`] from the parsed file, naming the file and field of every
//! problem ([`PathFitError`]).

use super::chain::{CoordinateFunction, CoordinateRef, JointDef, JointKind};
use super::path::{MusclePath, PathPoint, PointKind};
use super::schema::{RawFile, RawFunction};
use super::wrapping::{PathWrap, WrapObject};
use super::{Geometry, Joint};
use crate::pathfit::PathFitError;
use crate::pathfit::spline::SimmSpline;
use crate::pathfit::wrap::{Quadrant, WrapCylinder};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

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

pub(super) fn build(raw: RawFile, path: &Path) -> Result<Geometry, PathFitError> {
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
