//! Wrap objects on a muscle path (OpenSim `GeometryPath::applyWrapObjects`): the wrap
//! cylinders placed in bodies, a muscle's path wraps, the wrapped path with its tangent points
//! at one configuration ([`Geometry::wrapped_path`]) and its analytic moment arm
//! ([`Geometry::moment_arm_analytic`]).

use super::path::MusclePath;
use super::{Geometry, Joint, JointAngles};
use crate::pathfit::wrap::{WrapCylinder, WrapOutcome};
use nalgebra::{Isometry3, Point3, Vector3};

/// A wrap cylinder placed in a body (OpenSim `WrapCylinder` in a body's `WrapObjectSet`).
#[derive(Debug, Clone, PartialEq)]
pub struct WrapObject {
    pub(super) name: String,
    pub(super) body: usize,
    /// Pose of the cylinder frame in the body frame (`xyz_rot`, `translation`).
    pub(super) pose: Isometry3<f64>,
    pub(super) cylinder: WrapCylinder,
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
    pub(super) object: usize,
    /// OpenSim `range`: 1-based first and last path point considered; a value < 1 means the
    /// first (last) point.
    pub(super) range: [i64; 2],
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

impl Geometry {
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
}
