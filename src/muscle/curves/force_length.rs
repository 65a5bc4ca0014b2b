//! The isometric force–length relation F_iso(l̃) and the long-fibre factor h(l̃) built on it.

use crate::model::MuscleParams;
use crate::smooth::{smooth_pos, smooth_pos2};

/// Width of the smooth floor of the force–length parabola (in units of F_max).
pub const FORCE_LENGTH_FLOOR_WIDTH: f64 = 0.01;

/// Isometric force–length relation: the Umberger (2003) parabola `y = 1 − ((l̃ − 1)/W)²`
/// (S4 `musmod`, with `c0 = −1/W²`) with its hard floor `max(y, 1e-5)` replaced by the smooth
/// floor `sp(y)/sp(1)`, `sp = smooth_pos(·, 0.01)`; normalised so that `F_iso(1) = 1` exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLength {
    /// Width W of the parabola [L_opt].
    pub width: f64,
}

impl ForceLength {
    /// The muscle's force–length relation.
    pub fn of(m: &MuscleParams) -> Self {
        ForceLength { width: m.width }
    }

    /// The primal computation both orders share: the parabola `y(l̃)` and `dy/dl̃`.
    #[inline]
    fn parabola(&self, l_norm: f64) -> (f64, f64) {
        let x = (l_norm - 1.0) / self.width;
        (1.0 - x * x, -2.0 * x / self.width)
    }

    /// `(F_iso, dF_iso/dl̃)`.
    #[inline]
    pub fn eval1(&self, l_norm: f64) -> (f64, f64) {
        let (y, dy) = self.parabola(l_norm);
        let (s, ds) = smooth_pos(y, FORCE_LENGTH_FLOOR_WIDTH);
        let s1 = smooth_pos(1.0, FORCE_LENGTH_FLOOR_WIDTH).0;
        (s / s1, ds * dy / s1)
    }

    /// `(F_iso, dF_iso/dl̃, d²F_iso/dl̃²)`; the first two are [`Self::eval1`]'s, bit for bit.
    #[inline]
    pub fn eval2(&self, l_norm: f64) -> (f64, f64, f64) {
        let (y, dy) = self.parabola(l_norm);
        let ddy = -2.0 / (self.width * self.width);
        let (s, ds, dds) = smooth_pos2(y, FORCE_LENGTH_FLOOR_WIDTH);
        let s1 = smooth_pos(1.0, FORCE_LENGTH_FLOOR_WIDTH).0;
        (s / s1, ds * dy / s1, (dds * dy * dy + ds * ddy) / s1)
    }
}

/// Factor applied by Umberger (2003) above optimal length (to A_rel in `musmod` and to the heat
/// rates in `musenergy`): `h(l̃) = F_iso(l̃)` when `l̃ > 1`, else 1. C¹ because `F_iso'(1) = 0`;
/// its second derivative jumps at `l̃ = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongFibreFactor(pub ForceLength);

impl LongFibreFactor {
    /// The muscle's long-fibre factor.
    pub fn of(m: &MuscleParams) -> Self {
        LongFibreFactor(ForceLength::of(m))
    }

    /// `(h, dh/dl̃)`.
    #[inline]
    pub fn eval1(&self, l_norm: f64) -> (f64, f64) {
        if l_norm > 1.0 {
            self.0.eval1(l_norm)
        } else {
            (1.0, 0.0)
        }
    }

    /// `(h, dh/dl̃, d²h/dl̃²)`.
    #[inline]
    pub fn eval2(&self, l_norm: f64) -> (f64, f64, f64) {
        if l_norm > 1.0 {
            self.0.eval2(l_norm)
        } else {
            (1.0, 0.0, 0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::tests::lcg;

    #[test]
    fn force_length_shape() {
        let fl = ForceLength { width: 0.8 };
        assert!((fl.eval1(1.0).0 - 1.0).abs() < 1e-15);
        let (f, _) = fl.eval1(1.4);
        assert!((f - 0.75).abs() < 1e-3, "{f}");
        assert!(fl.eval1(2.5).0 > 0.0);
        assert!(fl.eval1(2.5).0 < 1e-3);
    }

    #[test]
    fn first_and_second_derivatives_match_fd() {
        let mut st = 7u64;
        let mut stats = DerivativeStats::default();
        for _ in 0..500 {
            let l = 0.3 + 1.5 * lcg(&mut st);
            let fl = ForceLength {
                width: 0.5 + 0.5 * lcg(&mut st),
            };
            let (f, d1, d2) = fl.eval2(l);
            assert_eq!((f, d1), fl.eval1(l), "eval2 repeats eval1 at {l}");
            stats.record("F_iso'", d1, fd_reference(|x| fl.eval1(x).0, l, 1e-5));
            stats.record("F_iso''", d2, fd_reference(|x| fl.eval1(x).1, l, 1e-5));
            let h = LongFibreFactor(fl);
            let (v, h1, h2) = h.eval2(l);
            assert_eq!((v, h1), h.eval1(l));
            if (l - 1.0).abs() > 1e-4 {
                stats.record("h'", h1, fd_reference(|x| h.eval1(x).0, l, 1e-5));
                stats.record("h''", h2, fd_reference(|x| h.eval1(x).1, l, 1e-5));
            }
        }
        stats.assert_ok("force-length and long-fibre factor");
    }
}
