//! Second derivatives of the muscle model (for the exact Hessian of the collocation
//! Lagrangian), beside the first derivatives in `curves` and `contraction`; each is tested
//! against central differences of the analytic first derivatives.

use super::contraction::fv_params;
use super::curves::{
    ELASTIC_SLACK_WIDTH, FORCE_LENGTH_FLOOR_WIDTH, FORCE_VELOCITY_JOIN_FRACTION,
    ForceVelocityParams, force_velocity, quadratic_elastic2,
};
use crate::model::MuscleParams;
use crate::smooth::{smooth_pos, smooth_pos2};

/// F_iso and its first and second derivatives with respect to l̃.
pub fn force_length2(l_norm: f64, width: f64) -> (f64, f64, f64) {
    let x = (l_norm - 1.0) / width;
    let y = 1.0 - x * x;
    let dy = -2.0 * x / width;
    let ddy = -2.0 / (width * width);
    let (s, ds, dds) = smooth_pos2(y, FORCE_LENGTH_FLOOR_WIDTH);
    let s1 = smooth_pos(1.0, FORCE_LENGTH_FLOOR_WIDTH).0;
    (s / s1, ds * dy / s1, (dds * dy * dy + ds * ddy) / s1)
}

/// Long-fibre factor h(l̃) with first and second derivatives (second derivative jumps at l̃ = 1).
pub fn long_fibre_factor2(l_norm: f64, width: f64) -> (f64, f64, f64) {
    if l_norm > 1.0 {
        force_length2(l_norm, width)
    } else {
        (1.0, 0.0, 0.0)
    }
}

/// Second derivatives of the force–velocity relation f(ṽ; F_iso, A), variables ordered
/// (ṽ, F_iso, A): the symmetric 3×3 matrix.
pub fn force_velocity_hessian(
    v: f64,
    fiso: f64,
    arel: f64,
    p: &ForceVelocityParams,
) -> [[f64; 3]; 3] {
    let b = p.brel;
    let fe = p.eccentric_asymptote;
    let s = p.slope_factor;
    let k = fe - 1.0;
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
        let q = b - v;
        let f = sum * b / q - arel;
        let g = [sum * b / (q * q), b / q, v / q];
        let h = [
            [2.0 * sum * b / (q * q * q), b / (q * q), b / (q * q)],
            [b / (q * q), 0.0, 0.0],
            [b / (q * q), 0.0, 0.0],
        ];
        (f, g, h)
    };
    // Eccentric branch.
    let ecc = || {
        let q = v + c3;
        let g0 = fe - k * c3 / q;
        let g_v = k * c3 / (q * q);
        let g_vv = -2.0 * k * c3 / (q * q * q);
        let g_c = -k * v / (q * q);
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

/// Tendon force F_SE [N] and its second derivatives with respect to (l̃, L_MTU):
/// `[[F_ll, F_lL], [F_lL, F_LL]]`.
pub fn tendon_force_hessian(m: &MuscleParams, l_norm: f64, mtu_length: f64) -> [[f64; 2]; 2] {
    let s0 = m.pennation.sin();
    let rho = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt();
    let drho = l_norm / rho;
    let ddrho = -s0 * s0 / (rho * rho * rho);
    let ext = m.tendon_strain * m.tendon_slack_length;
    let l_se = mtu_length - m.optimal_length * rho;
    let (_, e1, e2) = quadratic_elastic2((l_se - m.tendon_slack_length) / ext);
    let f1 = m.max_force * e1 / ext;
    let f2 = m.max_force * e2 / (ext * ext);
    let xl = -m.optimal_length * drho;
    [
        [f2 * xl * xl + f1 * (-m.optimal_length * ddrho), f2 * xl],
        [f2 * xl, f2],
    ]
}

/// Second derivatives of the force-equilibrium residual (units of F_max) with respect to
/// (a, l̃, ṽ, L_MTU): the symmetric 4×4 matrix.
pub fn contraction_hessian(
    m: &MuscleParams,
    a: f64,
    l_norm: f64,
    v_norm: f64,
    mtu_length: f64,
) -> [[f64; 4]; 4] {
    // Pennation: cos φ(l̃) = ρ/l̃, ρ = √(l̃² − s0²).
    let s0 = m.pennation.sin();
    let rho = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt();
    let drho = l_norm / rho;
    let ddrho = -s0 * s0 / (rho * rho * rho);
    let cos = rho / l_norm;
    let dcos = (drho * l_norm - rho) / (l_norm * l_norm);
    let ddcos =
        (ddrho * l_norm * l_norm - 2.0 * (drho * l_norm - rho)) / (l_norm * l_norm * l_norm);
    // SEE in units of F_max, as a function of x = (L − L_opt ρ − L_s)/ext.
    let ext = m.tendon_strain * m.tendon_slack_length;
    let x = (mtu_length - m.optimal_length * rho - m.tendon_slack_length) / ext;
    let (_, e1, e2) = quadratic_elastic2(x);
    let x_l = -m.optimal_length * drho / ext;
    let x_ll = -m.optimal_length * ddrho / ext;
    let x_lcap = 1.0 / ext;
    // PEE.
    let (fpe, fpe1, fpe2) = quadratic_elastic2((l_norm - m.parallel_slack) / m.parallel_strain);
    let (pe1, pe2) = (
        fpe1 / m.parallel_strain,
        fpe2 / (m.parallel_strain * m.parallel_strain),
    );
    // CE: f(ṽ, F_iso(l̃), A(l̃)).
    let (fiso, fiso1, fiso2) = force_length2(l_norm, m.width);
    let (h, h1, h2) = long_fibre_factor2(l_norm, m.width);
    let arel = m.arel * h;
    let (a1, a2) = (m.arel * h1, m.arel * h2);
    let p = fv_params(m);
    let fv = force_velocity(v_norm, fiso, arel, &p);
    let fh = force_velocity_hessian(v_norm, fiso, arel, &p);
    let f = fv.f;
    let f_l = fv.df_dfiso * fiso1 + fv.df_darel * a1;
    let f_v = fv.df_dv;
    let f_ll = fh[1][1] * fiso1 * fiso1
        + 2.0 * fh[1][2] * fiso1 * a1
        + fh[2][2] * a1 * a1
        + fv.df_dfiso * fiso2
        + fv.df_darel * a2;
    let f_lv = fh[0][1] * fiso1 + fh[0][2] * a1;
    let f_vv = fh[0][0];
    let damp = m.damping / m.max_velocity;
    let fibre = a * f + damp * v_norm + fpe; // CE + PE
    let fibre_l = a * f_l + pe1;
    let fibre_v = a * f_v + damp;
    // r = E(x) − fibre · cos.
    let r_aa = 0.0;
    let r_al = -f_l * cos - f * dcos;
    let r_av = -f_v * cos;
    let r_ll =
        e2 * x_l * x_l + e1 * x_ll - (a * f_ll + pe2) * cos - 2.0 * fibre_l * dcos - fibre * ddcos;
    let r_lv = -a * f_lv * cos - fibre_v * dcos;
    let r_vv = -a * f_vv * cos;
    let r_lcap = e2 * x_l * x_lcap;
    let r_capcap = e2 * x_lcap * x_lcap;
    [
        [r_aa, r_al, r_av, 0.0],
        [r_al, r_ll, r_lv, r_lcap],
        [r_av, r_lv, r_vv, 0.0],
        [0.0, r_lcap, 0.0, r_capcap],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::contraction::evaluate;
    use crate::muscle::curves::force_length;
    use crate::muscle::tests::test_muscle;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn force_length_and_factor_second_derivatives() {
        let mut stats = DerivativeStats::default();
        for i in 0..400 {
            let l = 0.3 + 1.6 * i as f64 / 400.0;
            stats.record(
                "F_iso''",
                force_length2(l, 0.8).2,
                fd_reference(|x| force_length(x, 0.8).1, l, 1e-5),
            );
            assert!((force_length2(l, 0.8).1 - force_length(l, 0.8).1).abs() < 1e-15);
        }
        stats.assert_ok("force-length second derivative");
    }

    #[test]
    fn force_velocity_hessian_matches_fd_of_gradient() {
        let p = ForceVelocityParams {
            arel: 0.3,
            brel: 3.6,
            eccentric_asymptote: 1.5,
            slope_factor: 2.0,
        };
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
            let h = force_velocity_hessian(v, fiso, arel, &p);
            let x = [v, fiso, arel];
            for j in 0..3 {
                let g = |y: f64, k: usize| {
                    let mut z = x;
                    z[j] = y;
                    let fv = force_velocity(z[0], z[1], z[2], &p);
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

    #[test]
    fn contraction_and_tendon_hessians_match_fd_of_gradients() {
        let mut st = 33u64;
        let mut stats = DerivativeStats::default();
        for &pen in &[0.0, 0.3] {
            let m = test_muscle(pen);
            for _ in 0..1500 {
                let a = 0.01 + 0.99 * lcg(&mut st);
                let l = 0.4 + 1.2 * lcg(&mut st);
                let v = -8.0 + 11.0 * lcg(&mut st);
                let lmtu = 0.39 + 0.06 * l + 0.03 * (lcg(&mut st) - 0.3);
                if (l - 1.0).abs() < 1e-3 {
                    continue; // h'' jumps at l̃ = 1
                }
                let x = [a, l, v, lmtu];
                let h = contraction_hessian(&m, a, l, v, lmtu);
                for j in 0..4 {
                    let step = if j == 3 { 1e-7 } else { 1e-6 };
                    for k in 0..4 {
                        let g = |y: f64| {
                            let mut z = x;
                            z[j] = y;
                            evaluate(&m, z[0], z[1], z[2], z[3]).d_residual[k]
                        };
                        stats.record(
                            &format!("contraction H[{k}][{j}] at {x:?} pen {pen}"),
                            h[k][j],
                            fd_reference(g, x[j], step),
                        );
                    }
                }
                let th = tendon_force_hessian(&m, l, lmtu);
                for (jj, j) in [1usize, 3].iter().enumerate() {
                    let step = if *j == 3 { 1e-7 } else { 1e-6 };
                    for kk in 0..2 {
                        let g = |y: f64| {
                            let mut z = x;
                            z[*j] = y;
                            evaluate(&m, z[0], z[1], z[2], z[3]).d_tendon_force[kk]
                        };
                        stats.record(
                            &format!("tendon H[{kk}][{jj}]"),
                            th[kk][jj],
                            fd_reference(g, x[*j], step),
                        );
                    }
                }
            }
        }
        stats.assert_ok("contraction Hessian");
    }
}

/// The active force factor f(ṽ; F_iso(l̃), A_rel h(l̃)) and its derivatives with respect to
/// (l̃, ṽ): `(f, f_l, f_v, f_ll, f_lv, f_vv)`.
pub fn active_force_derivatives(
    m: &MuscleParams,
    l_norm: f64,
    v_norm: f64,
) -> (f64, f64, f64, f64, f64, f64) {
    let (fiso, fiso1, fiso2) = force_length2(l_norm, m.width);
    let (h, h1, h2) = long_fibre_factor2(l_norm, m.width);
    let arel = m.arel * h;
    let (a1, a2) = (m.arel * h1, m.arel * h2);
    let p = fv_params(m);
    let fv = force_velocity(v_norm, fiso, arel, &p);
    let fh = force_velocity_hessian(v_norm, fiso, arel, &p);
    let f_l = fv.df_dfiso * fiso1 + fv.df_darel * a1;
    let f_ll = fh[1][1] * fiso1 * fiso1
        + 2.0 * fh[1][2] * fiso1 * a1
        + fh[2][2] * a1 * a1
        + fv.df_dfiso * fiso2
        + fv.df_darel * a2;
    let f_lv = fh[0][1] * fiso1 + fh[0][2] * a1;
    (fv.f, f_l, fv.df_dv, f_ll, f_lv, fh[0][0])
}

/// Gradient and Hessian of the smoothed Umberger heat rate `S m (AM + SL)` [W] (without the CE
/// work term) with respect to (u, a, l̃, ṽ) — the second derivatives of
/// `energetics::smoothed`'s heat part, same smoothing widths.
pub fn smoothed_heat_hessian(
    m: &MuscleParams,
    e: &crate::model::EnergeticsParams,
    u: f64,
    a: f64,
    l_norm: f64,
    v_norm: f64,
) -> ([f64; 4], [[f64; 4]; 4]) {
    use super::energetics::{
        BASAL_WIDTH, CAP_WIDTH, HeatCoefficients, RECRUITMENT_WIDTH, VELOCITY_SWITCH_WIDTH,
    };
    let c = HeatCoefficients::of(m);
    // Recruitment A = (u+a)/2 + sp((u−a)/2).
    let (sp, sp1, sp2) = smooth_pos2(0.5 * (u - a), RECRUITMENT_WIDTH);
    let ea = 0.5 * (u + a) + sp;
    let ea_u = 0.5 + 0.5 * sp1;
    // ½ (1 − sp'(x)) = ½ sp'(−x), without the cancellation of 1 − sp' for x ≫ δ.
    let ea_a = 0.5 * smooth_pos(-0.5 * (u - a), RECRUITMENT_WIDTH).1;
    let (ea_uu, ea_ua, ea_aa) = (0.25 * sp2, -0.25 * sp2, 0.25 * sp2);
    // Long-fibre factor h(l̃): F_iso above optimal length.
    let (fiso, fiso1, fiso2) = force_length2(l_norm, m.width);
    let (h, h1, h2) = if l_norm > 1.0 {
        (fiso, fiso1, fiso2)
    } else {
        (1.0, 0.0, 0.0)
    };
    // Heat as a function of w = (e, l, v): gradient g and Hessian hh (3×3).
    let mut g = [0.0; 3];
    let mut hh = [[0.0; 3]; 3];
    // Activation–maintenance z = amh e^0.6 (0.4 + 0.6 h), floored smoothly at the basal rate.
    let e06 = ea.powf(0.6);
    let k = 0.4 + 0.6 * h;
    let z = c.amh * e06 * k;
    let z_e = 0.6 * c.amh * e06 / ea * k;
    let z_ee = -0.24 * c.amh * e06 / (ea * ea) * k;
    let z_l = c.amh * e06 * 0.6 * h1;
    let z_ll = c.amh * e06 * 0.6 * h2;
    let z_el = 0.36 * c.amh * e06 / ea * h1;
    let (_, bp1, bp2) = smooth_pos2(z - e.basal_heat_rate, BASAL_WIDTH);
    let zg = [z_e, z_l, 0.0];
    let zh = [[z_ee, z_el, 0.0], [z_el, z_ll, 0.0], [0.0, 0.0, 0.0]];
    for i in 0..3 {
        g[i] += bp1 * zg[i];
        for j in 0..3 {
            hh[i][j] += bp2 * zg[i] * zg[j] + bp1 * zh[i][j];
        }
    }
    // Shortening / lengthening.
    let (n, n1, n2) = {
        let (s, s1, s2) = smooth_pos2(-v_norm, VELOCITY_SWITCH_WIDTH);
        (s, -s1, s2)
    };
    let (p, p1, p2) = smooth_pos2(v_norm, VELOCITY_SWITCH_WIDTH);
    // y = n h over (l, v).
    let y = n * h;
    let yg = [h1 * n, h * n1]; // (l, v)
    let yh = [[h2 * n, h1 * n1], [h1 * n1, h * n2]];
    // ST with cap: (1−FT) α_ST cap(y) e², cap = y − sp(y − v_ST).
    let (_, cp1, cp2) = smooth_pos2(y - c.vmax_st, CAP_WIDTH);
    let cap = y - smooth_pos(y - c.vmax_st, CAP_WIDTH).0;
    let (cap_y, cap_yy) = (1.0 - cp1, -cp2);
    let kst = (1.0 - c.fast_twitch) * c.alpha_st;
    let kft = c.fast_twitch * c.alpha_ft;
    // st = kst cap e², ft = kft y e²: both = K(y) e² with K = kst cap + kft y.
    let kk = kst * cap + kft * y;
    let kk_y = kst * cap_y + kft;
    let kk_yy = kst * cap_yy;
    g[0] += 2.0 * kk * ea;
    hh[0][0] += 2.0 * kk;
    for i in 0..2 {
        g[1 + i] += kk_y * yg[i] * ea * ea;
        hh[0][1 + i] += 2.0 * kk_y * yg[i] * ea;
        hh[1 + i][0] += 2.0 * kk_y * yg[i] * ea;
        for j in 0..2 {
            hh[1 + i][1 + j] += ea * ea * (kk_yy * yg[i] * yg[j] + kk_y * yh[i][j]);
        }
    }
    // Lengthening α_L p h e.
    let al = c.alpha_l;
    g[0] += al * p * h;
    g[1] += al * p * h1 * ea;
    g[2] += al * p1 * h * ea;
    hh[0][1] += al * p * h1;
    hh[1][0] += al * p * h1;
    hh[0][2] += al * p1 * h;
    hh[2][0] += al * p1 * h;
    hh[1][1] += al * p * h2 * ea;
    hh[1][2] += al * p1 * h1 * ea;
    hh[2][1] += al * p1 * h1 * ea;
    hh[2][2] += al * p2 * h * ea;
    // Scale by S m and chain e(u, a).
    let s = e.aerobic_scaling * m.mass;
    let eg = [[ea_u, ea_a]];
    let _ = eg;
    let de = [ea_u, ea_a, 0.0, 0.0];
    let mut grad = [0.0; 4];
    let mut hess = [[0.0; 4]; 4];
    // w-index of x-index: x = (u, a, l, v) → e for 0,1; l → 1; v → 2.
    let dw = |xi: usize| -> [f64; 3] {
        match xi {
            0 => [ea_u, 0.0, 0.0],
            1 => [ea_a, 0.0, 0.0],
            2 => [0.0, 1.0, 0.0],
            _ => [0.0, 0.0, 1.0],
        }
    };
    for i in 0..4 {
        let wi = dw(i);
        grad[i] = s * (0..3).map(|a_| g[a_] * wi[a_]).sum::<f64>();
        for j in 0..4 {
            let wj = dw(j);
            let mut v = 0.0;
            for a_ in 0..3 {
                for b_ in 0..3 {
                    v += wi[a_] * hh[a_][b_] * wj[b_];
                }
            }
            let e2 = match (i, j) {
                (0, 0) => ea_uu,
                (0, 1) | (1, 0) => ea_ua,
                (1, 1) => ea_aa,
                _ => 0.0,
            };
            v += g[0] * e2;
            hess[i][j] = s * v;
        }
    }
    let _ = de;
    (grad, hess)
}

/// Third derivative helper: `(E, E', E'', E''')` of the quadratic elastic `sp(x)²`.
pub fn quadratic_elastic3(x: f64) -> (f64, f64, f64, f64) {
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

/// Hessian of the tendon force rate Ḟ(l̃, ṽ, L, L̇) (see `contraction::tendon_force_rate`) over
/// (l̃, ṽ, L, L̇).
pub fn tendon_force_rate_hessian(
    m: &MuscleParams,
    l_norm: f64,
    v_norm: f64,
    mtu_length: f64,
    mtu_velocity: f64,
) -> [[f64; 4]; 4] {
    let s0 = m.pennation.sin();
    let rho = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt();
    let r1 = l_norm / rho;
    let r2 = -s0 * s0 / (rho * rho * rho);
    let r3 = 3.0 * s0 * s0 * l_norm / (rho * rho * rho * rho * rho);
    let ext = m.tendon_strain * m.tendon_slack_length;
    let lo = m.optimal_length;
    let l_se = mtu_length - lo * rho;
    let (_, e1, e2, e3) = quadratic_elastic3((l_se - m.tendon_slack_length) / ext);
    let (f1, f2, f3) = (
        m.max_force * e1 / ext,
        m.max_force * e2 / (ext * ext),
        m.max_force * e3 / (ext * ext * ext),
    );
    let d = mtu_velocity - lo * r1 * v_norm;
    let h_ll = f3 * (lo * r1) * (lo * r1) * d - f2 * lo * r2 * d
        + 2.0 * f2 * lo * lo * r1 * r2 * v_norm
        - f1 * lo * r3 * v_norm;
    let h_lv = f2 * lo * lo * r1 * r1 - f1 * lo * r2;
    let h_lcap = f3 * (-lo * r1) * d + f2 * (-lo * r2 * v_norm);
    let h_lld = f2 * (-lo * r1);
    let h_vcap = f2 * (-lo * r1);
    let h_capcap = f3 * d;
    let h_capld = f2;
    [
        [h_ll, h_lv, h_lcap, h_lld],
        [h_lv, 0.0, h_vcap, 0.0],
        [h_lcap, h_vcap, h_capcap, h_capld],
        [h_lld, 0.0, h_capld, 0.0],
    ]
}

#[cfg(test)]
mod energy_tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::contraction::tendon_force_rate;
    use crate::muscle::tests::test_muscle;

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn heat_and_force_rate_hessians_match_fd() {
        let m = test_muscle(0.0);
        let en = crate::model::EnergeticsParams {
            aerobic_scaling: 1.5,
            basal_heat_rate: 1.0,
        };
        let mut st = 77u64;
        let mut stats = DerivativeStats::default();
        for _ in 0..1500 {
            let u = 0.01 + 0.99 * lcg(&mut st);
            let a = 0.01 + 0.99 * lcg(&mut st);
            let l = 0.5 + 1.0 * lcg(&mut st);
            let v = -8.0 + 11.0 * lcg(&mut st);
            if (l - 1.0).abs() < 1e-3 {
                continue;
            }
            let x = [u, a, l, v];
            let (g, h) = smoothed_heat_hessian(&m, &en, u, a, l, v);
            for j in 0..4 {
                // Value check of the gradient against FD of the heat part.
                let heat = |y: f64| {
                    let mut z = x;
                    z[j] = y;
                    let (fiso, dfiso) = crate::muscle::curves::force_length(z[2], m.width);
                    let inp = crate::muscle::energetics::EnergeticsInput {
                        excitation: z[0],
                        activation: z[1],
                        l_norm: z[2],
                        v_norm: z[3],
                        ce_force: 0.0,
                        fiso,
                        d_fiso: dfiso,
                    };
                    let r = crate::muscle::energetics::smoothed(&m, &en, &inp).0;
                    r.activation_maintenance + r.shortening_lengthening
                };
                stats.record("heat gradient", g[j], fd_reference(heat, x[j], 1e-6));
                for k in 0..4 {
                    let gk = |y: f64| {
                        let mut z = x;
                        z[j] = y;
                        smoothed_heat_hessian(&m, &en, z[0], z[1], z[2], z[3]).0[k]
                    };
                    stats.record(
                        &format!("heat H[{k}][{j}] at {x:?}"),
                        h[k][j],
                        fd_reference(gk, x[j], 1e-6),
                    );
                }
            }
            let lmtu = 0.39 + 0.06 * l + 0.03 * (lcg(&mut st) - 0.3);
            let ldot = -0.5 + lcg(&mut st);
            let y = [l, v, lmtu, ldot];
            let hr = tendon_force_rate_hessian(&m, l, v, lmtu, ldot);
            for j in 0..4 {
                let step = if j == 2 { 1e-7 } else { 1e-6 };
                for k in 0..4 {
                    let gk = |t: f64| {
                        let mut z = y;
                        z[j] = t;
                        tendon_force_rate(&m, z[0], z[1], z[2], z[3]).1[k]
                    };
                    stats.record(
                        &format!("Fdot H[{k}][{j}] at {y:?}"),
                        hr[k][j],
                        fd_reference(gk, y[j], step),
                    );
                }
            }
        }
        stats.assert_ok("heat and force-rate Hessians");
    }
}
