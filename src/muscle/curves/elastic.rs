//! The quadratic elastic elements: tendon (series elastic element, SEE) and parallel elastic
//! element (PEE), `F/F_max = E(x) = sp(x)²` over the element's normalised extension
//! `x = (length − slack)/(extension at F_max)` (Umberger's `k·max(ext, 0)²` with `k` set by the
//! strain at F_max, S4 `SetMuscleGeometry`).

use crate::model::MuscleParams;
use crate::smooth::{smooth_pos, smooth_pos2};

/// Width of the smooth slack corner of the elastic elements (in units of √F_max, i.e. of the
/// normalised extension `x` in `F = x²`): the force at slack is `(δ/2)² = 2.5e-5 F_max`.
pub const ELASTIC_SLACK_WIDTH: f64 = 0.01;

/// The shape both elastic elements share: `E(x) = sp(x)²`, `sp = smooth_pos(·,`
/// [`ELASTIC_SLACK_WIDTH`]`)`, in units of F_max over the normalised extension x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadraticElastic;

impl QuadraticElastic {
    /// `(E, E')`.
    #[inline]
    pub fn eval1(x: f64) -> (f64, f64) {
        let (s, ds) = smooth_pos(x, ELASTIC_SLACK_WIDTH);
        (s * s, 2.0 * s * ds)
    }

    /// `(E, E', E'')`; the first two are [`Self::eval1`]'s, bit for bit.
    #[inline]
    pub fn eval2(x: f64) -> (f64, f64, f64) {
        let (s, ds, dds) = smooth_pos2(x, ELASTIC_SLACK_WIDTH);
        (s * s, 2.0 * s * ds, 2.0 * (ds * ds + s * dds))
    }

    /// `(E, E', E'', E''')` (the tendon force rate's Hessian needs the third).
    pub fn eval3(x: f64) -> (f64, f64, f64, f64) {
        let (s, s1, s2) = smooth_pos2(x, ELASTIC_SLACK_WIDTH);
        let d = ELASTIC_SLACK_WIDTH;
        let r = (x * x + d * d).sqrt();
        let s3 = -1.5 * d * d * x / (r * r * r * r * r);
        (
            s * s,
            2.0 * s * s1,
            2.0 * (s1 * s1 + s * s2),
            2.0 * (3.0 * s1 * s2 + s * s3),
        )
    }
}

/// One elastic element: its slack length and its extension at F_max, in the units of the
/// length it is evaluated at (metres of L_SE for the tendon, L_opt of l̃ for the parallel
/// element).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticElement {
    /// Slack length (L_slack [m], or l̃_PE,slack [L_opt]).
    pub slack: f64,
    /// Extension beyond slack at which the force is F_max (ε_SE L_slack [m], or ε_PE [L_opt]).
    pub extension_at_fmax: f64,
}

impl ElasticElement {
    /// The series elastic element over the tendon length L_SE [m].
    pub fn tendon(m: &MuscleParams) -> Self {
        ElasticElement {
            slack: m.tendon_slack_length,
            extension_at_fmax: m.tendon_strain * m.tendon_slack_length,
        }
    }

    /// The parallel elastic element over the normalised fibre length l̃.
    pub fn parallel(m: &MuscleParams) -> Self {
        ElasticElement {
            slack: m.parallel_slack,
            extension_at_fmax: m.parallel_strain,
        }
    }

    /// Normalised extension `x = (length − slack)/extension_at_fmax`.
    #[inline]
    pub fn extension(&self, length: f64) -> f64 {
        (length - self.slack) / self.extension_at_fmax
    }

    /// `(F/F_max, d(F/F_max)/d length)`.
    #[inline]
    pub fn eval1(&self, length: f64) -> (f64, f64) {
        let (e, e1) = QuadraticElastic::eval1(self.extension(length));
        (e, e1 / self.extension_at_fmax)
    }

    /// `(F/F_max, d/d length, d²/d length²)`; the first two are [`Self::eval1`]'s, bit for bit.
    #[inline]
    pub fn eval2(&self, length: f64) -> (f64, f64, f64) {
        let (e, e1, e2) = QuadraticElastic::eval2(self.extension(length));
        let k = self.extension_at_fmax;
        (e, e1 / k, e2 / (k * k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::tests::lcg;

    #[test]
    fn derivatives_match_fd() {
        let mut st = 17u64;
        let mut stats = DerivativeStats::default();
        let element = ElasticElement {
            slack: 0.39,
            extension_at_fmax: 0.049 * 0.39,
        };
        for _ in 0..500 {
            let x = -0.5 + 2.0 * lcg(&mut st);
            let (e, e1, e2, e3) = QuadraticElastic::eval3(x);
            assert_eq!((e, e1), QuadraticElastic::eval1(x));
            assert_eq!((e, e1, e2), QuadraticElastic::eval2(x));
            stats.record(
                "E'",
                e1,
                fd_reference(|y| QuadraticElastic::eval1(y).0, x, 1e-5),
            );
            stats.record(
                "E''",
                e2,
                fd_reference(|y| QuadraticElastic::eval1(y).1, x, 1e-5),
            );
            stats.record(
                "E'''",
                e3,
                fd_reference(|y| QuadraticElastic::eval2(y).2, x, 1e-5),
            );
            // Over a length: the tendon between 5 % short of slack and 5 % strain.
            let l = 0.39 * (0.95 + 0.1 * lcg(&mut st));
            let (f, f1, f2) = element.eval2(l);
            assert_eq!((f, f1), element.eval1(l));
            stats.record("F'", f1, fd_reference(|y| element.eval1(y).0, l, 1e-7));
            stats.record("F''", f2, fd_reference(|y| element.eval1(y).1, l, 1e-7));
        }
        stats.assert_ok("elastic elements");
    }
}
