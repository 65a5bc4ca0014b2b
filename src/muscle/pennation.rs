//! Constant-thickness pennation: the fibre's projection on the tendon axis,
//! `ρ(l̃) = l̃ cos φ = √(l̃² − sin²φ0)` (from `sin φ = sin φ0 / l̃`), and `cos φ = ρ/l̃`, with their
//! derivatives — computed once here for the contraction model's residual, Jacobian and
//! Hessian, the tendon force rate and the parameter sensitivities.

use crate::model::MuscleParams;

/// ρ(l̃) and cos φ(l̃) with the derivatives with respect to l̃ that the model uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FibreProjection {
    /// ρ = √(l̃² − sin²φ0) (the radicand floored at 1e-12).
    pub rho: f64,
    /// dρ/dl̃ = l̃/ρ.
    pub d_rho: f64,
    /// d²ρ/dl̃² = −sin²φ0/ρ³.
    pub d2_rho: f64,
    /// d³ρ/dl̃³ = 3 sin²φ0 l̃/ρ⁵.
    pub d3_rho: f64,
    /// cos φ = ρ/l̃.
    pub cos: f64,
    /// d cos φ/dl̃ = sin²φ0/(l̃³ cos φ).
    pub d_cos: f64,
    /// d² cos φ/dl̃² = (ρ'' l̃² − 2 (ρ' l̃ − ρ))/l̃³.
    pub d2_cos: f64,
}

impl FibreProjection {
    /// At normalised fibre length `l_norm` of muscle `m` (pennation φ0 at optimal length).
    #[inline]
    pub fn at(m: &MuscleParams, l_norm: f64) -> Self {
        let s0 = m.pennation.sin();
        let rho = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt();
        let d_rho = l_norm / rho;
        let d2_rho = -s0 * s0 / (rho * rho * rho);
        let d3_rho = 3.0 * s0 * s0 * l_norm / (rho * rho * rho * rho * rho);
        let cos = rho / l_norm;
        let d_cos = s0 * s0 / (l_norm * l_norm * l_norm) / cos;
        let d2_cos =
            (d2_rho * l_norm * l_norm - 2.0 * (d_rho * l_norm - rho)) / (l_norm * l_norm * l_norm);
        FibreProjection {
            rho,
            d_rho,
            d2_rho,
            d3_rho,
            cos,
            d_cos,
            d2_cos,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::tests::test_muscle;

    #[test]
    fn derivatives_match_fd() {
        let mut stats = DerivativeStats::default();
        for pennation in [0.0, 0.3, 0.6] {
            let m = test_muscle(pennation);
            for i in 0..300 {
                let l = 0.7 + 1.0 * i as f64 / 300.0;
                let p = FibreProjection::at(&m, l);
                let at = |x: f64| FibreProjection::at(&m, x);
                stats.record("rho'", p.d_rho, fd_reference(|x| at(x).rho, l, 1e-5));
                stats.record("rho''", p.d2_rho, fd_reference(|x| at(x).d_rho, l, 1e-5));
                stats.record("rho'''", p.d3_rho, fd_reference(|x| at(x).d2_rho, l, 1e-5));
                stats.record("cos'", p.d_cos, fd_reference(|x| at(x).cos, l, 1e-5));
                stats.record("cos''", p.d2_cos, fd_reference(|x| at(x).d_cos, l, 1e-5));
                assert!((p.cos - (l * l - pennation.sin().powi(2)).sqrt() / l).abs() < 1e-15);
            }
        }
        stats.assert_ok("fibre projection");
    }
}
