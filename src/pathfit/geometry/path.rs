//! Muscle paths: path points (fixed, conditional, moving), the conditional points' switching
//! angles, and the MTU length and moment arms of a path without wraps (central differences
//! with the active set frozen) or with them ([`super::wrapping`]).

use super::chain::{CoordinateFunction, CoordinateRef};
use super::wrapping::PathWrap;
use super::{CONDITIONAL_RANGE_TOLERANCE, Geometry, Joint, JointAngles, MOMENT_ARM_STEP};
use nalgebra::{Point3, Vector3};
use std::collections::BTreeSet;

/// Kind of a muscle path point.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum PointKind {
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
    pub(super) name: String,
    pub(super) body: usize,
    pub(super) kind: PointKind,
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

    pub(super) fn location(&self, q: &JointAngles) -> Vector3<f64> {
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
    pub(super) fn location_derivative(&self, q: &JointAngles, joint: Joint) -> Vector3<f64> {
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
    pub(super) opensim_name: String,
    pub(super) points: Vec<PathPoint>,
    pub(super) wraps: Vec<PathWrap>,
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

impl Geometry {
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
}
