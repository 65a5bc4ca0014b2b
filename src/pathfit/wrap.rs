//! Muscle wrapping over a cylinder (OpenSim `WrapCylinder`), in closed form.
//!
//! All quantities here are in the **cylinder frame**: the axis is the local z axis through the
//! origin, the cylinder occupies `x² + y² ≤ r²`, `|z| ≤ length / 2`. (The frame is placed in its
//! body by `xyz_rot`, a body-fixed X-Y-Z Euler sequence as OpenSim's `xyz_body_rotation`, and
//! `translation`; see `geometry.rs`.)
//!
//! # The wrapped path (exact geodesic)
//!
//! For end points `P1`, `P2` outside the cylinder and a wrap direction (`+1`: anticlockwise
//! about `+z` from the first to the second tangent point, `−1`: clockwise), the shortest path
//! from `P1` to `P2` that goes round the cylinder that way is: a straight line from `P1` to a
//! tangent point `T1`, a helix on the surface from `T1` to `T2`, a straight line from `T2` to
//! `P2`. It is found in closed form by developing (unrolling) the cylinder and its two tangent
//! planes into a plane, where the path is one straight line:
//!
//! - in the cross-section (`xy`) plane, `d_i = |(x_i, y_i)|`, the tangent lengths are
//!   `ℓ_i = √(d_i² − r²)`, the tangent points lie at polar angles `ψ1 = atan2(y1, x1) + s·acos(r/d1)`
//!   and `ψ2 = atan2(y2, x2) − s·acos(r/d2)` (`s` the direction), and the arc angle is
//!   `φ = (s·(ψ2 − ψ1)) mod 2π`;
//! - the developed horizontal length is `S = ℓ1 + r φ + ℓ2`; with `Δz = z2 − z1` the path length
//!   is `√(S² + Δz²)`, the path climbs uniformly (`z(T1) = z1 + Δz ℓ1/S`,
//!   `z(T2) = z1 + Δz (ℓ1 + r φ)/S`), and the part on the surface has length
//!   `r φ √(1 + (Δz/S)²)` (`√(arc² + Δz_arc²)`).
//!
//! Its derivative with respect to the end points is, by the envelope theorem (the path is
//! stationary with respect to its tangent points), `∂L/∂P1 = (P1 − T1)/|P1 − T1|` and
//! `∂L/∂P2 = (P2 − T2)/|P2 − T2|` ([`CylinderPath::gradient`]).
//!
//! # When the path wraps (OpenSim's rules, `WrapCylinder::wrapLine`)
//!
//! - If either end point is inside the infinite cylinder (`d_i < r`), there is no wrap (OpenSim's
//!   `insideRadius`; the segment stays straight).
//! - `quadrant = "all"` (unconstrained): the path wraps iff the straight segment `P1P2` meets the
//!   cylinder: the point of the infinite line `P1P2` closest to the axis lies strictly between
//!   `P1` and `P2` and closer than `r` to the axis (OpenSim's `mandatoryWrap`). The direction is
//!   the one giving the shorter path (OpenSim takes the tangent-point pair with the most nearly
//!   parallel radial directions, the smaller arc; the tangent lengths are the same either way
//!   round, so it is the same choice).
//! - `quadrant = "+x" | "-x" | "+y" | "-y"` (constrained): the path may only wrap over the half
//!   `sign · x ≥ 0` (or `y`); a coordinate counts as positive when `≥ 0` (OpenSim's `DSIGN`).
//!   - if at least one end point is on the active side: wrap iff the segment meets the cylinder
//!     (`mandatoryWrap`), or, if it does not, iff the end points are on different sides and the
//!     point of the line closest to the axis is on the inactive side (the line passes the
//!     cylinder on the wrong side: `wrapped`); otherwise no wrap;
//!   - if neither end point is on the active side, the path always wraps (`wrapped`): it is
//!     forced round the active side even when the straight line misses the cylinder.
//!
//!   The direction is OpenSim's: of the four candidate tangent points in the cross-section
//!   (`r1a`, `r1b` at `atan2(y1, x1) ± acos(r/d1)`, `r2a`, `r2b` likewise), if both `r1` are
//!   active, clockwise when `r2a` is active, else anticlockwise; if one `r1` is active, its
//!   wrap (`r1a`: anticlockwise, `r1b`: clockwise); if neither, decided by `r2a` (clockwise) or
//!   `r2b` (anticlockwise); if none is active, the pair whose radial directions are further
//!   apart. The path is then the exact geodesic that way round (which may sweep more than π: a
//!   "long wrap").
//! - **Length**: OpenSim ignores the cylinder's length except for one test, which is kept: if
//!   both tangent points lie beyond the ends (`|z(T_i)| > length/2`), there is no wrap. The
//!   intersection test uses the infinite axis, as OpenSim's does.
//!
//! # Differences from OpenSim, on purpose
//!
//! - OpenSim finds the tangent points iteratively (`_make_spiral_path` / `_adjust_tangent_point`,
//!   tangency to within 0.1°) from a preliminary planar estimate; here they are exact. Where
//!   OpenSim's iteration has not converged its length differs from the geodesic (not
//!   measurable here: no OpenSim binary is run).
//! - The `method` of a `PathWrap` (`hybrid`, `midpoint`, `axial`) only matters for
//!   `WrapEllipsoid` in OpenSim; for a cylinder all three give this same geodesic.
//! - OpenSim's constrained case reuses the previous time step's wrap (`PathWrap::getPreviousWrap`)
//!   only as a starting guess; the closed form needs none, so the result depends only on the
//!   current configuration.
//! - `quadrant` `±z` (accepted by OpenSim's parser) is rejected for a cylinder by the loader.

use nalgebra::{Point3, Vector2, Vector3};
use std::f64::consts::TAU;

/// A quadrant constraint (`quadrant` of an OpenSim wrap object).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quadrant {
    /// `all`: unconstrained.
    All,
    /// `+x`: wrap only over `x ≥ 0`.
    PlusX,
    /// `-x`: wrap only over `x < 0`.
    MinusX,
    /// `+y`: wrap only over `y ≥ 0`.
    PlusY,
    /// `-y`: wrap only over `y < 0`.
    MinusY,
}

impl Quadrant {
    /// Parse OpenSim's spellings (`WrapObject::extendFinalizeFromProperties`): `all`/`All`/`ALL`,
    /// `x`/`+x`/`X`/`+X`, `-x`/`-X` and the same for `y`. `None` for anything else (including
    /// the `z` quadrants, which this loader does not support for cylinders).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "all" | "All" | "ALL" => Some(Quadrant::All),
            "x" | "+x" | "X" | "+X" => Some(Quadrant::PlusX),
            "-x" | "-X" => Some(Quadrant::MinusX),
            "y" | "+y" | "Y" | "+Y" => Some(Quadrant::PlusY),
            "-y" | "-Y" => Some(Quadrant::MinusY),
            _ => None,
        }
    }

    /// `(axis index, sign)` of a constrained quadrant.
    fn constraint(self) -> Option<(usize, f64)> {
        match self {
            Quadrant::All => None,
            Quadrant::PlusX => Some((0, 1.0)),
            Quadrant::MinusX => Some((0, -1.0)),
            Quadrant::PlusY => Some((1, 1.0)),
            Quadrant::MinusY => Some((1, -1.0)),
        }
    }
}

/// OpenSim's `DSIGN`: `+1` for `v ≥ 0`, `−1` otherwise (also for NaN).
fn side(v: f64) -> f64 {
    if v >= 0.0 { 1.0 } else { -1.0 }
}

/// OpenSim's choice of wrap direction under a quadrant constraint (`WrapCylinder::wrapLine`),
/// from which of the four candidate tangent points of the cross-section lie on the active side
/// (coordinate `k` has sign `sign`): `r1a`, `r1b` at `atan2(P1) ± acos(r/d1)`, `r2a`, `r2b` at
/// `atan2(P2) ± acos(r/d2)`; the pair `(r1a, r2b)` is the anticlockwise wrap (`+1`),
/// `(r1b, r2a)` the clockwise one (`−1`).
fn opensim_direction(a: &Vector2<f64>, b: &Vector2<f64>, r: f64, k: usize, sign: f64) -> f64 {
    let (t1, t2) = (a.y.atan2(a.x), b.y.atan2(b.x));
    let (b1, b2) = ((r / a.norm()).acos(), (r / b.norm()).acos());
    let active = |psi: f64| side([psi.cos(), psi.sin()][k]) == sign;
    let (r1a, r1b, r2a, r2b) = (t1 + b1, t1 - b1, t2 + b2, t2 - b2);
    match (active(r1a), active(r1b)) {
        (true, true) => {
            if active(r2a) {
                -1.0
            } else {
                1.0
            }
        }
        (true, false) => 1.0,
        (false, true) => -1.0,
        (false, false) => {
            if active(r2a) {
                -1.0
            } else if active(r2b) {
                1.0
            } else {
                // No candidate on the active side: OpenSim takes the pair whose radial
                // directions are further apart (`alpha > beta`).
                let angle = |x: f64, y: f64| (x - y).sin().atan2((x - y).cos()).abs();
                if angle(r1a, r2b) > angle(r1b, r2a) {
                    1.0
                } else {
                    -1.0
                }
            }
        }
    }
}

/// A wrap cylinder's shape and constraint (its placement is the caller's business).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrapCylinder {
    radius: f64,
    length: f64,
    quadrant: Quadrant,
}

/// A wrapped path over one cylinder, in the cylinder frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderPath {
    /// First tangent point (the straight line from the first end point touches here).
    pub t1: Point3<f64>,
    /// Second tangent point.
    pub t2: Point3<f64>,
    /// Arc angle swept on the surface, `0 ≤ φ < 2π` [rad].
    pub arc_angle: f64,
    /// `+1`: anticlockwise about `+z` from `t1` to `t2`; `−1`: clockwise.
    pub direction: f64,
    /// Length of the helix on the surface from `t1` to `t2` [m].
    pub surface_length: f64,
    /// Length of the whole path, end point to end point [m].
    pub length: f64,
}

impl CylinderPath {
    /// `(∂L/∂P1, ∂L/∂P2)`: unit vectors from the tangent points to the end points.
    pub fn gradient(&self, p1: &Point3<f64>, p2: &Point3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        ((p1 - self.t1).normalize(), (p2 - self.t2).normalize())
    }
}

/// What a cylinder does to a straight segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WrapOutcome {
    /// No wrap: the segment stays straight.
    NoWrap,
    /// An end point is inside the cylinder's radius: no wrap (OpenSim's `insideRadius`).
    InsideRadius,
    /// The segment wraps. `mandatory`: the straight segment meets the cylinder (OpenSim's
    /// `mandatoryWrap`, which takes precedence when a path has several candidate segments);
    /// otherwise OpenSim's `wrapped` (a quadrant forces the wrap).
    Wrapped {
        /// The straight segment intersects the cylinder.
        mandatory: bool,
        /// The wrapped path.
        path: CylinderPath,
    },
}

impl WrapCylinder {
    /// A cylinder; `None` unless `radius > 0` and `length > 0` (both finite).
    pub fn new(radius: f64, length: f64, quadrant: Quadrant) -> Option<Self> {
        (radius.is_finite() && radius > 0.0 && length.is_finite() && length > 0.0).then_some(Self {
            radius,
            length,
            quadrant,
        })
    }

    /// Radius [m].
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Length along the axis [m].
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Quadrant constraint.
    pub fn quadrant(&self) -> Quadrant {
        self.quadrant
    }

    /// The shortest path from `p1` to `p2` round the cylinder in `direction` (`+1` or `−1`, see
    /// [`CylinderPath::direction`]), whatever the wrap rules say; `None` if an end point is not
    /// strictly outside the radius.
    pub fn geodesic(
        &self,
        p1: &Point3<f64>,
        p2: &Point3<f64>,
        direction: f64,
    ) -> Option<CylinderPath> {
        let r = self.radius;
        let (a, b) = (Vector2::new(p1.x, p1.y), Vector2::new(p2.x, p2.y));
        let (d1, d2) = (a.norm(), b.norm());
        if d1 <= r || d2 <= r {
            return None;
        }
        let l1 = ((d1 - r) * (d1 + r)).sqrt();
        let l2 = ((d2 - r) * (d2 + r)).sqrt();
        let psi1 = a.y.atan2(a.x) + direction * (r / d1).acos();
        let psi2 = b.y.atan2(b.x) - direction * (r / d2).acos();
        let mut phi = (direction * (psi2 - psi1)).rem_euclid(TAU);
        // A just-touching segment gives φ = 0 up to rounding, which the modulo may turn into 2π.
        if phi > TAU - 1e-12 {
            phi = 0.0;
        }
        let arc = r * phi;
        let s = l1 + arc + l2;
        let dz = p2.z - p1.z;
        let slope = dz / s;
        let t1 = Point3::new(r * psi1.cos(), r * psi1.sin(), p1.z + slope * l1);
        let t2 = Point3::new(r * psi2.cos(), r * psi2.sin(), p1.z + slope * (l1 + arc));
        Some(CylinderPath {
            t1,
            t2,
            arc_angle: phi,
            direction,
            surface_length: arc.hypot(slope * arc),
            length: s.hypot(dz),
        })
    }

    /// Apply OpenSim's wrap rules (module docs) to the segment `p1 → p2`.
    pub fn wrap(&self, p1: &Point3<f64>, p2: &Point3<f64>) -> WrapOutcome {
        let r2 = self.radius * self.radius;
        let (a, b) = (Vector2::new(p1.x, p1.y), Vector2::new(p2.x, p2.y));
        if a.norm_squared() < r2 || b.norm_squared() < r2 {
            return WrapOutcome::InsideRadius;
        }
        // Point of the infinite line p1p2 closest to the axis (NaN if the line is parallel to it,
        // which then never counts as meeting the cylinder, as in OpenSim's IntersectLines).
        let ab = b - a;
        let t = -a.dot(&ab) / ab.norm_squared();
        let near = a + t * ab;
        let meets = t > 0.0 && t < 1.0 && near.norm_squared() < r2;
        let candidates = || [1.0, -1.0].map(|s| self.geodesic(p1, p2, s));
        let shorter = |c: [Option<CylinderPath>; 2]| match c {
            [Some(x), Some(y)] => Some(if y.length < x.length { y } else { x }),
            [x, y] => x.or(y),
        };
        let (mandatory, path) = match self.quadrant.constraint() {
            None => {
                if !meets {
                    return WrapOutcome::NoWrap;
                }
                (true, shorter(candidates()))
            }
            Some((k, sign)) => {
                let (s1, s2) = (side(p1[k]), side(p2[k]));
                let mandatory = if s1 == sign || s2 == sign {
                    if meets {
                        true
                    } else if s1 != s2 && side(near[k]) != sign {
                        false
                    } else {
                        return WrapOutcome::NoWrap;
                    }
                } else {
                    false
                };
                let direction = opensim_direction(&a, &b, self.radius, k, sign);
                (mandatory, self.geodesic(p1, p2, direction))
            }
        };
        let Some(path) = path else {
            return WrapOutcome::InsideRadius;
        };
        let half = 0.5 * self.length;
        if path.t1.z.abs() > half && path.t2.z.abs() > half {
            return WrapOutcome::NoWrap;
        }
        WrapOutcome::Wrapped { mandatory, path }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn quadrant_names_follow_opensim() {
        assert_eq!(Quadrant::parse("all"), Some(Quadrant::All));
        assert_eq!(Quadrant::parse("x"), Some(Quadrant::PlusX));
        assert_eq!(Quadrant::parse("+X"), Some(Quadrant::PlusX));
        assert_eq!(Quadrant::parse("-y"), Some(Quadrant::MinusY));
        assert_eq!(Quadrant::parse("y"), Some(Quadrant::PlusY));
        assert_eq!(Quadrant::parse("-z"), None);
        assert_eq!(Quadrant::parse("none"), None);
    }

    #[test]
    fn bad_dimensions_are_rejected() {
        assert!(WrapCylinder::new(0.0, 1.0, Quadrant::All).is_none());
        assert!(WrapCylinder::new(-0.1, 1.0, Quadrant::All).is_none());
        assert!(WrapCylinder::new(0.1, 0.0, Quadrant::All).is_none());
        assert!(WrapCylinder::new(f64::NAN, 1.0, Quadrant::All).is_none());
    }

    #[test]
    fn constrained_direction_follows_the_candidate_tangent_points() {
        // -y active. P1 straight below: both of its candidate tangent points (270° ± β1) lie at
        // y < 0; P2's r2a lies at y > 0, so OpenSim takes (r1a, r2b): anticlockwise, up the
        // +x side, where the straight line passes (x ≈ 0.017 at y = 0).
        let c = WrapCylinder::new(0.04, 1.0, Quadrant::MinusY).unwrap();
        let (p1, p2) = (Point3::new(0.0, -0.2, 0.0), Point3::new(0.03, 0.15, 0.0));
        let WrapOutcome::Wrapped { mandatory, path } = c.wrap(&p1, &p2) else {
            panic!("wraps");
        };
        assert!(mandatory);
        assert_eq!(path.direction, 1.0);
        let (a1, b1) = (-FRAC_PI_2, (0.04f64 / 0.2).acos());
        let d2 = 0.03f64.hypot(0.15);
        let (a2, b2) = (0.15f64.atan2(0.03), (0.04 / d2).acos());
        let phi = (a2 - b2) - (a1 + b1);
        assert!(
            (path.arc_angle - phi).abs() < 1e-12,
            "{} {phi}",
            path.arc_angle
        );
        assert!(path.t1.x > 0.0 && path.t2.x > 0.0);
    }

    #[test]
    fn pieces_add_up_to_the_developed_length() {
        let c = WrapCylinder::new(0.03, 1.0, Quadrant::All).unwrap();
        let (p1, p2) = (
            Point3::new(-0.1, 0.01, -0.02),
            Point3::new(0.08, 0.02, 0.05),
        );
        for s in [1.0, -1.0] {
            let w = c.geodesic(&p1, &p2, s).unwrap();
            let sum = (w.t1 - p1).norm() + w.surface_length + (p2 - w.t2).norm();
            assert!((sum - w.length).abs() < 1e-15, "{sum} {}", w.length);
            // Tangent points on the surface; the straight pieces are tangent to the circle.
            for (t, p) in [(w.t1, p1), (w.t2, p2)] {
                assert!((t.x.hypot(t.y) - 0.03).abs() < 1e-15);
                let radial = Vector2::new(t.x, t.y);
                let chord = Vector2::new(p.x - t.x, p.y - t.y);
                assert!(radial.dot(&chord).abs() < 1e-15);
            }
        }
    }
}
