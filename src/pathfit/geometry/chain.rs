//! The joint chain of a geometry: OpenSim coordinates as functions of pedalopt's joint
//! angles, the joints' mobilisers (PinJoint, CustomJoint, WeldJoint) and every body's pose in
//! the root frame, with its derivative with respect to one joint angle.

use super::{Geometry, Joint, JointAngles};
use crate::pathfit::spline::SimmSpline;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::collections::BTreeSet;

/// An OpenSim coordinate expressed through a pedalopt joint angle: `value = sign · angle`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CoordinateRef {
    pub(super) joint: Joint,
    pub(super) sign: f64,
    /// The coordinate's `range` (OpenSim units).
    pub(super) range: [f64; 2],
}

impl CoordinateRef {
    pub(super) fn value(&self, q: &JointAngles) -> f64 {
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
pub(super) enum CoordinateFunction {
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
    pub(super) fn value(&self, q: &JointAngles) -> f64 {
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
    pub(super) fn clamped_value_and_derivative(&self, q: &JointAngles, joint: Joint) -> (f64, f64) {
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
    pub(super) fn derivative(&self, q: &JointAngles, joint: Joint) -> f64 {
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

    pub(super) fn coordinate(&self) -> Option<Joint> {
        match self {
            CoordinateFunction::Constant(_) => None,
            CoordinateFunction::Linear { coordinate, .. }
            | CoordinateFunction::Spline { coordinate, .. } => Some(coordinate.joint),
            CoordinateFunction::Multiplier { function, .. } => function.coordinate(),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum JointKind {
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
pub(super) struct JointDef {
    pub(super) name: String,
    pub(super) kind: JointKind,
    pub(super) parent: usize,
    pub(super) child: usize,
    pub(super) parent_offset: Isometry3<f64>,
    pub(super) child_offset_inverse: Isometry3<f64>,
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

/// Pose `(R, t)` and its derivative with respect to one joint angle.
#[derive(Debug, Clone, Copy)]
pub(super) struct PoseDerivative {
    pub(super) r: Matrix3<f64>,
    pub(super) t: Vector3<f64>,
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
    pub(super) fn point_velocity(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.dr * p + self.dt
    }
}

impl Geometry {
    /// Pose of every body in the root (pelvis) frame.
    pub(super) fn body_poses(&self, q: &JointAngles) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); self.bodies.len()];
        for j in &self.joints {
            poses[j.child] =
                poses[j.parent] * j.parent_offset * j.mobilizer(q) * j.child_offset_inverse;
        }
        poses
    }

    /// Poses of every body and their derivatives with respect to pedalopt's angle `joint`.
    pub(super) fn body_pose_derivatives(
        &self,
        q: &JointAngles,
        joint: Joint,
    ) -> Vec<PoseDerivative> {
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

    /// `body` and every body distal to it.
    pub(super) fn descendants(&self, body: usize) -> BTreeSet<usize> {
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
