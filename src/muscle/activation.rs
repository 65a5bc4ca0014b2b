//! First-order activation dynamics (Umberger et al. 2003 eq. 3; Nagano & Gerritsen 2001 A2;
//! S4 `musmod`): `ȧ = (u − a)(c1 u + c2)`, `c2 = 1/T_deact`, `c1 = 1/T_act − c2`.
//! Polynomial in (u, a), hence C∞.

/// `(ȧ, ∂ȧ/∂u, ∂ȧ/∂a)`.
#[inline]
pub fn activation_rate(u: f64, a: f64, t_act: f64, t_deact: f64) -> (f64, f64, f64) {
    let c2 = 1.0 / t_deact;
    let c1 = 1.0 / t_act - c2;
    let k = c1 * u + c2;
    ((u - a) * k, k + (u - a) * c1, -k)
}

/// Derivatives of [`activation_rate`]'s three outputs `(ȧ, ∂ȧ/∂u, ∂ȧ/∂a)` with respect to
/// `(T_act, T_deact)`: `out[k] = [∂/∂T_act, ∂/∂T_deact]` of output k. With
/// `∂c1/∂T_act = −1/T_act²`, `∂c2/∂T_deact = −1/T_deact²`, `∂c1/∂T_deact = +1/T_deact²` and
/// `ȧ = (u − a)(c1 u + c2)`, `∂ȧ/∂u = c1 (2u − a) + c2`, `∂ȧ/∂a = −(c1 u + c2)` (linear in c).
pub fn activation_rate_time_derivatives(u: f64, a: f64, t_act: f64, t_deact: f64) -> [[f64; 2]; 3] {
    let dc1 = [-1.0 / (t_act * t_act), 1.0 / (t_deact * t_deact)];
    let dc2 = [0.0, -1.0 / (t_deact * t_deact)];
    // ∂(output)/∂(c1, c2).
    let by_c = [[(u - a) * u, u - a], [2.0 * u - a, 1.0], [-u, -1.0]];
    by_c.map(|[d1, d2]| [0, 1].map(|t| d1 * dc1[t] + d2 * dc2[t]))
}

/// Excitation that produces the activation rate `adot` at activation `a`: the root in [0, 1]
/// of `c1 u² + (c2 − c1 a) u − (c2 a + ȧ) = 0` (used for initial guesses). `None` if no root
/// lies in [0, 1].
pub fn excitation_for_rate(adot: f64, a: f64, t_act: f64, t_deact: f64) -> Option<f64> {
    let c2 = 1.0 / t_deact;
    let c1 = 1.0 / t_act - c2;
    let (qa, qb, qc) = (c1, c2 - c1 * a, -(c2 * a + adot));
    let u = if qa.abs() < 1e-12 {
        -qc / qb
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        // The root with the larger value is the physical one when c1 > 0 (k = c1 u + c2 > 0).
        (-qb + disc.sqrt()) / (2.0 * qa)
    };
    (0.0..=1.0).contains(&u).then_some(u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{assert_derivative, central_difference};

    #[test]
    fn derivatives_and_inverse() {
        let (ta, td) = (0.0565, 0.062);
        for &(u, a) in &[
            (0.01, 0.01),
            (0.9, 0.1),
            (0.05, 0.7),
            (1.0, 1.0),
            (0.4, 0.41),
        ] {
            let (r, du, da) = activation_rate(u, a, ta, td);
            assert_derivative(
                "da/du",
                du,
                central_difference(|x| activation_rate(x, a, ta, td).0, u),
                1e-8,
            );
            assert_derivative(
                "da/da",
                da,
                central_difference(|x| activation_rate(u, x, ta, td).0, a),
                1e-8,
            );
            let back = excitation_for_rate(r, a, ta, td).unwrap();
            assert!((back - u).abs() < 1e-9, "{back} vs {u}");
        }
        // Steady state: a = u.
        assert_eq!(activation_rate(0.3, 0.3, ta, td).0, 0.0);
        // Rising faster than falling for these constants' structure: time constants at full excitation.
        let (rise, _, _) = activation_rate(1.0, 0.0, ta, td);
        assert!((rise - 1.0 / ta).abs() < 1e-12);
    }

    #[test]
    fn time_constant_derivatives_match_central_differences() {
        for &(u, a) in &[(0.7, 0.2), (0.05, 0.6), (0.3, 0.3)] {
            let (ta, td) = (0.0565, 0.062);
            let d = activation_rate_time_derivatives(u, a, ta, td);
            for t in 0..2 {
                let h = 1e-7;
                let f = |s: f64| {
                    let (ta, td) = if t == 0 { (ta + s, td) } else { (ta, td + s) };
                    let (r, du, da) = activation_rate(u, a, ta, td);
                    [r, du, da]
                };
                let (p, m) = (f(h), f(-h));
                for k in 0..3 {
                    let fd = (p[k] - m[k]) / (2.0 * h);
                    assert!(
                        (fd - d[k][t]).abs() < 1e-6 * (1.0 + fd.abs()),
                        "{k} {t}: {fd} vs {}",
                        d[k][t]
                    );
                }
            }
        }
    }
}
