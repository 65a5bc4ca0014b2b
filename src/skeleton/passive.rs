//! Passive joint moments in the exponential form of Riener & Edrich 1999 as coded in S7 (SPEC §3;
//! the shipped models fill it with ligament-only moments, Andersen 1999 and S8, docs/MODEL.md):
//! `M_j = constant_j + Σ_terms sign · exp(c0 + c_hip φ_h + c_knee φ_k + c_ankle φ_a)`, with the
//! joint angles φ in **degrees** (hip flexion, knee flexion, ankle dorsiflexion positive) and
//! M_j positive in the positive joint-angle direction.

use crate::model::PassiveMoment;

/// Degrees per radian (the fitted exponents take φ in degrees).
const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The primal computation the moments and both derivatives share: every exponential term
/// `sign · exp(c0 + c · φ)` at `beta`, with its joint j and its coefficients c.
fn exponential_terms<'a>(
    p: &'a [PassiveMoment; 3],
    beta: &[f64; 3],
) -> impl Iterator<Item = (usize, f64, &'a [f64; 3])> + 'a {
    let phi = [beta[0] * DEG, beta[1] * DEG, beta[2] * DEG];
    (0..3).flat_map(move |j| {
        p[j].terms.iter().map(move |(sign, c0, c)| {
            let e = sign * (c0 + c[0] * phi[0] + c[1] * phi[1] + c[2] * phi[2]).exp();
            (j, e, c)
        })
    })
}

/// Passive moments (hip, knee, ankle) [N m] at joint angles `beta` [rad], and the Jacobian
/// `∂M_j/∂β_k` [N m/rad].
pub fn passive_moments(p: &[PassiveMoment; 3], beta: &[f64; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut m = [p[0].constant, p[1].constant, p[2].constant];
    let mut dm = [[0.0; 3]; 3];
    for (j, e, c) in exponential_terms(p, beta) {
        m[j] += e;
        for k in 0..3 {
            dm[j][k] += e * c[k] * DEG;
        }
    }
    (m, dm)
}

/// The second derivatives of [`passive_moments`]: `∂²M_j/∂β_a∂β_b` [N m/rad²], indexed
/// `[j][a][b]`.
pub fn passive_moment_hessians(p: &[PassiveMoment; 3], beta: &[f64; 3]) -> [[[f64; 3]; 3]; 3] {
    let mut d2m = [[[0.0; 3]; 3]; 3];
    for (j, e, c) in exponential_terms(p, beta) {
        for a in 0..3 {
            for b in 0..3 {
                d2m[j][a][b] += e * c[a] * c[b] * DEG * DEG;
            }
        }
    }
    d2m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::model::Model;

    #[test]
    fn passive_moment_derivatives_and_shape() {
        let model =
            Model::from_toml_str(&crate::skeleton::tests::standard_model_text(), "standard")
                .unwrap();
        let mut stats = DerivativeStats::default();
        let mut st = 1u64;
        let mut rnd = || {
            st = st
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (st >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..500 {
            let beta = [
                (20.0 + 90.0 * rnd()).to_radians(),
                (15.0 + 120.0 * rnd()).to_radians(),
                (-40.0 + 70.0 * rnd()).to_radians(),
            ];
            let (_, dm) = passive_moments(&model.passive, &beta);
            let d2m = passive_moment_hessians(&model.passive, &beta);
            for j in 0..3 {
                for k in 0..3 {
                    let at = |x: f64| {
                        let mut b = beta;
                        b[k] = x;
                        passive_moments(&model.passive, &b)
                    };
                    stats.record(
                        "passive",
                        dm[j][k],
                        fd_reference(|x| at(x).0[j], beta[k], 1e-4),
                    );
                    for a in 0..3 {
                        stats.record(
                            "passive second derivative",
                            d2m[j][a][k],
                            fd_reference(|x| at(x).1[j][a], beta[k], 1e-4),
                        );
                    }
                }
            }
        }
        stats.assert_ok("passive moments");
        // Plausibility of the ligament-only term (Andersen 1999, S8's ankle): close to zero in
        // the middle of the joints' ranges, where the muscles' parallel elements carry the
        // passive moment, and limiting near the ends: strongly flexed hip → extending
        // (negative); hyperextended knee → flexing (positive); strongly dorsiflexed ankle →
        // plantarflexing (negative).
        let deg = |a: f64, b: f64, c: f64| [a.to_radians(), b.to_radians(), c.to_radians()];
        let (m, _) = passive_moments(&model.passive, &deg(60.0, 60.0, 0.0));
        assert!(m.iter().all(|x| x.abs() < 1.0), "mid-range {m:?}");
        let (m, _) = passive_moments(&model.passive, &deg(120.0, 60.0, 0.0));
        assert!(m[0] < -5.0, "hip {}", m[0]);
        let (m, _) = passive_moments(&model.passive, &deg(30.0, -10.0, 0.0));
        assert!(m[1] > 5.0, "knee {}", m[1]);
        let (m, _) = passive_moments(&model.passive, &deg(30.0, 30.0, 35.0));
        assert!(m[2] < -5.0, "ankle {}", m[2]);
    }
}
