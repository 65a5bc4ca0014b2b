//! The force–velocity relation f(ṽ; F_iso, A) in forward form, with its gradient and Hessian.

use crate::model::MuscleParams;
use crate::smooth::smoothstep;

/// Half-width of the force–velocity join at v = 0, as a fraction of the eccentric hyperbola's
/// pole distance `c3` (so the join always stays inside both branches' domains).
pub const FORCE_VELOCITY_JOIN_FRACTION: f64 = 0.25;

/// Force–velocity relation in forward form `f(ṽ; F_iso, A)` (S4 `musmod` inverted), the active
/// force per unit activation `f = F_CE/(F_max a)`:
/// - concentric `f_c = (F_iso + A) B / (B − ṽ) − A`;
/// - eccentric `f_e = F_iso [f_e∞ − (f_e∞ − 1) c3/(ṽ + c3)]`, `c3 = B F_iso (f_e∞ − 1)/(s (F_iso + A))`
///   (Umberger's `c1/(f + c2) + c3` hyperbola; its slope at 0 is `s` times the concentric one);
/// - joined over `|ṽ| < κ c3` (κ = [`FORCE_VELOCITY_JOIN_FRACTION`]) by a quintic smoothstep,
///   which makes the curve C² (the original has a slope jump of factor `s` at v = 0).
///
/// `A` is the effective A_rel (A_rel times the long-fibre factor). The activation scaling
/// `A_rel a^-0.3` of S4's "newest version" is not used (docs/MODEL.md explains why), and the
/// eccentric linear asymptote is replaced by the fibre damping term of the contraction model.
#[derive(Debug, Clone, Copy)]
pub struct ForceVelocity {
    /// B_rel [1/s].
    pub brel: f64,
    /// Eccentric force asymptote f_e∞ (× F_iso).
    pub eccentric_asymptote: f64,
    /// Eccentric/concentric slope ratio s at v = 0.
    pub slope_factor: f64,
}

/// [`ForceVelocity::eval1`]: `f` and its partial derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceVelocityEval {
    pub f: f64,
    pub df_dv: f64,
    pub df_dfiso: f64,
    pub df_darel: f64,
}

impl ForceVelocity {
    /// The muscle's force–velocity relation (Umberger et al. 2003, S4 `musmod`).
    pub fn of(m: &MuscleParams) -> Self {
        ForceVelocity {
            brel: m.brel,
            eccentric_asymptote: m.eccentric_asymptote,
            slope_factor: m.eccentric_slope_factor,
        }
    }

    /// The concentric branch's value and gradient over (ṽ, F_iso, A) (both orders).
    #[inline]
    fn concentric(&self, v: f64, fiso: f64, arel: f64) -> (f64, [f64; 3]) {
        let b = self.brel;
        let q = b - v;
        let sum = fiso + arel;
        (sum * b / q - arel, [sum * b / (q * q), b / q, v / q])
    }

    /// The eccentric hyperbola's shape `g(ṽ, c3) = f_e∞ − (f_e∞ − 1) c3/(ṽ + c3)` (so that
    /// `f_e = F_iso g`): `(g, ∂g/∂ṽ, ∂g/∂c3, ṽ + c3)` (both orders).
    #[inline]
    fn eccentric_shape(&self, v: f64, c3: f64) -> (f64, f64, f64, f64) {
        let fe = self.eccentric_asymptote;
        let q = v + c3;
        let g = fe - (fe - 1.0) * c3 / q;
        let dg_dv = (fe - 1.0) * c3 / (q * q);
        let dg_dc3 = -(fe - 1.0) * v / (q * q);
        (g, dg_dv, dg_dc3, q)
    }

    /// `f(ṽ; F_iso, A)` and its first partial derivatives.
    pub fn eval1(&self, v: f64, fiso: f64, arel: f64) -> ForceVelocityEval {
        let b = self.brel;
        let fe = self.eccentric_asymptote;
        let s = self.slope_factor;
        // Eccentric pole distance c3 and its partials.
        let denom = s * (fiso + arel);
        let c3 = b * fiso * (fe - 1.0) / denom;
        let dc3_df = b * (fe - 1.0) * arel / (s * (fiso + arel) * (fiso + arel));
        let dc3_da = -b * fiso * (fe - 1.0) / (s * (fiso + arel) * (fiso + arel));
        let w = FORCE_VELOCITY_JOIN_FRACTION * c3;

        let concentric = || {
            let (f, [df_dv, df_dfiso, df_darel]) = self.concentric(v, fiso, arel);
            ForceVelocityEval {
                f,
                df_dv,
                df_dfiso,
                df_darel,
            }
        };
        let eccentric = || {
            let (g, dg_dv, dg_dc3, _) = self.eccentric_shape(v, c3);
            ForceVelocityEval {
                f: fiso * g,
                df_dv: fiso * dg_dv,
                df_dfiso: g + fiso * dg_dc3 * dc3_df,
                df_darel: fiso * dg_dc3 * dc3_da,
            }
        };
        if v <= -w {
            return concentric();
        }
        if v >= w {
            return eccentric();
        }
        let c = concentric();
        let e = eccentric();
        let t = (v + w) / (2.0 * w);
        let (sv, dsv) = smoothstep(t);
        let diff = e.f - c.f;
        // t depends on v and on w = κ c3(F_iso, A).
        let dt_dv = 1.0 / (2.0 * w);
        let dt_dw = -v / (2.0 * w * w);
        let dt_df = dt_dw * FORCE_VELOCITY_JOIN_FRACTION * dc3_df;
        let dt_da = dt_dw * FORCE_VELOCITY_JOIN_FRACTION * dc3_da;
        ForceVelocityEval {
            f: c.f + sv * diff,
            df_dv: c.df_dv + sv * (e.df_dv - c.df_dv) + dsv * dt_dv * diff,
            df_dfiso: c.df_dfiso + sv * (e.df_dfiso - c.df_dfiso) + dsv * dt_df * diff,
            df_darel: c.df_darel + sv * (e.df_darel - c.df_darel) + dsv * dt_da * diff,
        }
    }

    /// Second derivatives of `f(ṽ; F_iso, A)`, variables ordered (ṽ, F_iso, A): the symmetric
    /// 3×3 matrix.
    ///
    /// The branches' values and gradients are [`Self::eval1`]'s computation
    /// (`concentric`, `eccentric_shape`). The pole distance and the join's smoothstep are
    /// written here in the form their second derivatives come from (`c3 = β F/(F + A)`,
    /// `β = B (f_e∞ − 1)/s`; `S = 6t⁵ − 15t⁴ + 10t³`), algebraically equal to `eval1`'s but
    /// rounded differently; the two forms are kept because merging them changes the last
    /// bits of the exact Hessian, and with them the solver's iterates.
    pub fn hessian(&self, v: f64, fiso: f64, arel: f64) -> [[f64; 3]; 3] {
        let b = self.brel;
        let s = self.slope_factor;
        let k = self.eccentric_asymptote - 1.0;
        let beta = b * k / s;
        let sum = fiso + arel;
        let c3 = beta * fiso / sum;
        let c_f = beta * arel / (sum * sum);
        let c_a = -beta * fiso / (sum * sum);
        let c_ff = -2.0 * beta * arel / (sum * sum * sum);
        let c_aa = 2.0 * beta * fiso / (sum * sum * sum);
        let c_fa = beta * (fiso - arel) / (sum * sum * sum);
        let w = FORCE_VELOCITY_JOIN_FRACTION * c3;

        // Concentric branch: value, gradient (v, F, A), Hessian.
        let conc = || {
            let (f, g) = self.concentric(v, fiso, arel);
            let q = b - v;
            let h = [
                [2.0 * sum * b / (q * q * q), b / (q * q), b / (q * q)],
                [b / (q * q), 0.0, 0.0],
                [b / (q * q), 0.0, 0.0],
            ];
            (f, g, h)
        };
        // Eccentric branch.
        let ecc = || {
            let (g0, g_v, g_c, q) = self.eccentric_shape(v, c3);
            let g_vv = -2.0 * k * c3 / (q * q * q);
            let g_cc = 2.0 * k * v / (q * q * q);
            let g_vc = k * (v - c3) / (q * q * q);
            let f = fiso * g0;
            let grad = [fiso * g_v, g0 + fiso * g_c * c_f, fiso * g_c * c_a];
            let f_vv = fiso * g_vv;
            let f_vf = g_v + fiso * g_vc * c_f;
            let f_va = fiso * g_vc * c_a;
            let f_ff = 2.0 * g_c * c_f + fiso * (g_cc * c_f * c_f + g_c * c_ff);
            let f_fa = g_c * c_a + fiso * (g_cc * c_f * c_a + g_c * c_fa);
            let f_aa = fiso * (g_cc * c_a * c_a + g_c * c_aa);
            (
                f,
                grad,
                [[f_vv, f_vf, f_va], [f_vf, f_ff, f_fa], [f_va, f_fa, f_aa]],
            )
        };
        if v <= -w {
            return conc().2;
        }
        if v >= w {
            return ecc().2;
        }
        let (fc, gc, hc) = conc();
        let (fe_, ge, he) = ecc();
        let d = fe_ - fc;
        let dd = [ge[0] - gc[0], ge[1] - gc[1], ge[2] - gc[2]];
        let t = (v + w) / (2.0 * w);
        let sv = 6.0 * t.powi(5) - 15.0 * t.powi(4) + 10.0 * t.powi(3);
        let s1 = 30.0 * t * t * (1.0 - t) * (1.0 - t);
        let s2 = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t);
        // t(v, w(F, A)).
        let kap = FORCE_VELOCITY_JOIN_FRACTION;
        let (w_f, w_a) = (kap * c_f, kap * c_a);
        let (w_ff, w_fa, w_aa) = (kap * c_ff, kap * c_fa, kap * c_aa);
        let t_v = 1.0 / (2.0 * w);
        let t_w = -v / (2.0 * w * w);
        let t_vw = -1.0 / (2.0 * w * w);
        let t_ww = v / (w * w * w);
        let tg = [t_v, t_w * w_f, t_w * w_a];
        let th = [
            [0.0, t_vw * w_f, t_vw * w_a],
            [
                t_vw * w_f,
                t_ww * w_f * w_f + t_w * w_ff,
                t_ww * w_f * w_a + t_w * w_fa,
            ],
            [
                t_vw * w_a,
                t_ww * w_f * w_a + t_w * w_fa,
                t_ww * w_a * w_a + t_w * w_aa,
            ],
        ];
        let mut h = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] = hc[i][j]
                    + s2 * tg[i] * tg[j] * d
                    + s1 * th[i][j] * d
                    + s1 * (tg[i] * dd[j] + tg[j] * dd[i])
                    + sv * (he[i][j] - hc[i][j]);
            }
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::tests::lcg;

    fn curve() -> ForceVelocity {
        ForceVelocity {
            brel: 3.6,
            eccentric_asymptote: 1.5,
            slope_factor: 2.0,
        }
    }

    #[test]
    fn force_velocity_values() {
        let p = curve();
        // Isometric: f = F_iso.
        let fv = p.eval1(0.0, 0.8, 0.3);
        assert!((fv.f - 0.8).abs() < 1e-12);
        // Concentric zero force at v = -B F/A (v_max = 12 F_iso L_opt/s for A=0.3, B=3.6).
        let fv = p.eval1(-12.0 * 0.8, 0.8, 0.3);
        assert!(fv.f.abs() < 1e-12, "{}", fv.f);
        // Eccentric asymptote 1.5 F_iso.
        let fv = p.eval1(1e4, 0.8, 0.3);
        assert!((fv.f - 1.2).abs() < 1e-3);
        // Outside the join the slopes at 0 of both branches differ by the slope factor.
        let k_c = (0.8 + 0.3) / 3.6;
        let fv = p.eval1(-1e-9 - 0.25 * 0.9 * 0.8 / 1.1, 0.8, 0.3);
        assert!(fv.df_dv > k_c * 0.9);
    }

    #[test]
    fn force_velocity_derivatives_random() {
        let p = curve();
        let mut st = 11u64;
        let mut stats = DerivativeStats::default();
        for i in 0..3000 {
            let fiso = 0.02 + 1.0 * lcg(&mut st);
            let arel = 0.3 * (0.02 + lcg(&mut st));
            // Concentrate samples near the join, where the formula is most intricate.
            let v = if i % 2 == 0 {
                -0.3 + 0.6 * lcg(&mut st)
            } else {
                -10.0 + 13.0 * lcg(&mut st)
            };
            let fv = p.eval1(v, fiso, arel);
            let h = 1e-6;
            let dv = fd_reference(|x| p.eval1(x, fiso, arel).f, v, h);
            let df = fd_reference(|x| p.eval1(v, x, arel).f, fiso, h);
            let da = fd_reference(|x| p.eval1(v, fiso, x).f, arel, h);
            for (a, n) in [(fv.df_dv, dv), (fv.df_dfiso, df), (fv.df_darel, da)] {
                stats.record(&format!("force_velocity at v={v} F={fiso} A={arel}"), a, n);
            }
            assert!(
                fv.df_dv > 0.0,
                "force-velocity must increase with v (v={v}, F={fiso}, A={arel})"
            );
        }
        stats.assert_ok("force-velocity");
        eprintln!(
            "force-velocity: {} checks, worst relative error {:.2e}",
            stats.cases, stats.worst_relative_error
        );
    }

    #[test]
    fn force_velocity_hessian_matches_fd_of_gradient() {
        let p = curve();
        let mut st = 21u64;
        let mut stats = DerivativeStats::default();
        for i in 0..3000 {
            let fiso = 0.05 + 1.0 * lcg(&mut st);
            let arel = 0.3 * (0.05 + lcg(&mut st));
            let v = if i % 2 == 0 {
                -0.3 + 0.6 * lcg(&mut st)
            } else {
                -10.0 + 13.0 * lcg(&mut st)
            };
            let h = p.hessian(v, fiso, arel);
            let x = [v, fiso, arel];
            for j in 0..3 {
                let g = |y: f64, k: usize| {
                    let mut z = x;
                    z[j] = y;
                    let fv = p.eval1(z[0], z[1], z[2]);
                    [fv.df_dv, fv.df_dfiso, fv.df_darel][k]
                };
                for k in 0..3 {
                    stats.record(
                        &format!("fv H[{k}][{j}] at {x:?}"),
                        h[k][j],
                        fd_reference(|y| g(y, k), x[j], 1e-7),
                    );
                }
            }
        }
        stats.assert_ok("force-velocity Hessian");
    }
}
