//! Umberger, Gerritsen & Martin (2003) muscle energetics, exactly as in Umberger's Fortran
//! `musenergy` (S4), and a smoothed version for the optimiser.
//!
//! Per muscle of mass m [kg], with FT the fast-twitch fraction, ṽ the fibre velocity
//! [L_opt/s] (lengthening positive), h = F_iso if l̃ > 1 else 1:
//!
//! ```text
//! A      = u            if u > a,  else (u + a)/2                     recruitment
//! AM     = max(basal, (1.28·FT% + 25) A^0.6 (0.4 + 0.6 h))            [W/kg]
//! ṽ ≤ 0: SL = (1−FT) min(−α_ST ṽ h, α_ST v_ST) A² − FT α_FT ṽ h A²
//! ṽ > 0: SL = α_L ṽ h A
//! Ė      = S m (AM + SL) − F_CE v_CE                                  [W]
//! ```
//! with v_ST = v_max 0.05^0.3, α_ST = 100/v_ST, α_FT = 153/v_max, α_L = 4 α_ST, S = 1.5.
//! The smoothed version replaces `max(u, (u+a)/2)`, the ṽ-sign switch (by smooth positive
//! parts of ±ṽ), the ST cap `min` and the basal `max` with the primitives of
//! [`crate::smooth`], widths given by the constants below.

use super::curves::LongFibreFactor;
use crate::model::{EnergeticsParams, MuscleParams};
use crate::smooth::{smooth_max, smooth_min, smooth_pos, smooth_pos2};

/// Smoothing width of the recruitment switch `max(u, (u+a)/2)` (excitation units).
pub const RECRUITMENT_WIDTH: f64 = 0.002;
/// Smoothing width of the shortening/lengthening switch [L_opt/s].
pub const VELOCITY_SWITCH_WIDTH: f64 = 0.01;
/// Smoothing width of the slow-twitch shortening-heat cap [L_opt/s].
pub const CAP_WIDTH: f64 = 0.05;
/// Smoothing width of the basal floor [W/kg].
pub const BASAL_WIDTH: f64 = 0.1;

/// Heat-rate coefficients of one muscle (S4 `musenergy`).
#[derive(Debug, Clone, Copy)]
pub struct HeatCoefficients {
    /// Activation–maintenance heat at full activation [W/kg] = 1.28 FT% + 25.
    pub amh: f64,
    /// v_max of slow-twitch fibres [L_opt/s] = v_max 0.05^0.3.
    pub vmax_st: f64,
    /// Shortening heat coefficients [W/kg per L_opt/s].
    pub alpha_st: f64,
    pub alpha_ft: f64,
    /// Lengthening heat coefficient = 4 α_ST.
    pub alpha_l: f64,
    pub fast_twitch: f64,
}

impl HeatCoefficients {
    pub fn of(m: &MuscleParams) -> Self {
        let ft_percent = 100.0 * m.fast_twitch;
        let vmax_st = m.max_velocity * 0.05f64.powf(0.3);
        let alpha_st = 4.0 * 25.0 / vmax_st;
        HeatCoefficients {
            amh: 1.28 * ft_percent + 25.0,
            vmax_st,
            alpha_st,
            alpha_ft: 153.0 / m.max_velocity,
            alpha_l: 4.0 * alpha_st,
            fast_twitch: m.fast_twitch,
        }
    }
}

/// Inputs of the energetics model at one instant.
#[derive(Debug, Clone, Copy)]
pub struct EnergeticsInput {
    pub excitation: f64,
    pub activation: f64,
    /// Normalised fibre length l̃.
    pub l_norm: f64,
    /// Normalised fibre velocity ṽ [L_opt/s].
    pub v_norm: f64,
    /// CE force along the fibre [N].
    pub ce_force: f64,
    /// F_iso(l̃) and its derivative (as evaluated by the contraction model).
    pub fiso: f64,
    pub d_fiso: f64,
}

/// Metabolic rate of one muscle split into its parts [W].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MetabolicRate {
    /// Activation + maintenance heat rate (after the basal floor, times S) [W].
    pub activation_maintenance: f64,
    /// Shortening/lengthening heat rate (times S) [W].
    pub shortening_lengthening: f64,
    /// CE mechanical power −F_CE v_CE [W] (negative when the CE lengthens).
    pub work: f64,
    /// Total Ė [W].
    pub total: f64,
}

/// Exact Umberger 2003 metabolic rate (for reporting and shooting).
pub fn exact(m: &MuscleParams, e: &EnergeticsParams, x: &EnergeticsInput) -> MetabolicRate {
    let c = HeatCoefficients::of(m);
    let (u, a) = (x.excitation, x.activation);
    let ea = if u > a { u } else { 0.5 * (u + a) };
    let h = if x.l_norm > 1.0 { x.fiso } else { 1.0 };
    let am = (c.amh * ea.powf(0.6) * (0.4 + 0.6 * h)).max(e.basal_heat_rate);
    let v = x.v_norm;
    let sl = if v <= 0.0 {
        let st =
            (-c.alpha_st * v * h).min(c.alpha_st * c.vmax_st) * ea * ea * (1.0 - c.fast_twitch);
        let ft = -c.alpha_ft * v * h * ea * ea * c.fast_twitch;
        st + ft
    } else {
        c.alpha_l * v * h * ea
    };
    let s = e.aerobic_scaling * m.mass;
    let work = -x.ce_force * v * m.optimal_length;
    MetabolicRate {
        activation_maintenance: s * am,
        shortening_lengthening: s * sl,
        work,
        total: s * (am + sl) + work,
    }
}

/// Smoothed metabolic rate and its partial derivatives with respect to
/// (u, a, l̃, ṽ, F_CE) — the CE force's own dependence on (a, l̃, ṽ) is left to the caller.
pub fn smoothed(
    m: &MuscleParams,
    e: &EnergeticsParams,
    x: &EnergeticsInput,
) -> (MetabolicRate, [f64; 5]) {
    let c = HeatCoefficients::of(m);
    let (u, a) = (x.excitation, x.activation);
    // Recruitment A = smax(u, (u+a)/2).
    let (ea, dea_dx, _) = smooth_max(u, 0.5 * (u + a), RECRUITMENT_WIDTH);
    // ∂/∂b of smax(x, b) = 1 − sp'(x − b) = sp'(b − x), evaluated without cancellation.
    let dea_dy = smooth_pos(0.5 * (a - u), RECRUITMENT_WIDTH).1;
    let dea_du = dea_dx + 0.5 * dea_dy;
    let dea_da = 0.5 * dea_dy;
    // Long-fibre factor h(l̃) (C¹; see curves::LongFibreFactor).
    let (h, dh) = if x.l_norm > 1.0 {
        (x.fiso, x.d_fiso)
    } else {
        (1.0, 0.0)
    };

    // Activation–maintenance with smooth basal floor.
    let ea06 = ea.powf(0.6);
    let am_raw = c.amh * ea06 * (0.4 + 0.6 * h);
    let dam_raw_dea = c.amh * 0.6 * ea06 / ea * (0.4 + 0.6 * h);
    let dam_raw_dl = c.amh * ea06 * 0.6 * dh;
    let (am, dam_draw, _) = smooth_max(am_raw, e.basal_heat_rate, BASAL_WIDTH);

    // Shortening / lengthening: smooth positive parts of −ṽ and ṽ (their difference is ṽ).
    let v = x.v_norm;
    let (neg, dneg) = smooth_pos(-v, VELOCITY_SWITCH_WIDTH); // d/d(−v)
    let (pos, dpos) = smooth_pos(v, VELOCITY_SWITCH_WIDTH);
    let ea2 = ea * ea;
    // ST shortening with smooth cap: α_ST A² min(neg·h, v_ST).
    let (capped, dcap_dx, _) = smooth_min(neg * h, c.vmax_st, CAP_WIDTH);
    let st = (1.0 - c.fast_twitch) * c.alpha_st * capped * ea2;
    let ft = c.fast_twitch * c.alpha_ft * neg * h * ea2;
    let le = c.alpha_l * pos * h * ea;
    let sl = st + ft + le;
    let dsl_dea = 2.0 * (st + ft) / ea + le / ea;
    let dsl_dv = (1.0 - c.fast_twitch) * c.alpha_st * ea2 * dcap_dx * h * (-dneg)
        + c.fast_twitch * c.alpha_ft * h * ea2 * (-dneg)
        + c.alpha_l * h * ea * dpos;
    let dsl_dl = ((1.0 - c.fast_twitch) * c.alpha_st * ea2 * dcap_dx * neg
        + c.fast_twitch * c.alpha_ft * neg * ea2
        + c.alpha_l * pos * ea)
        * dh;

    let s = e.aerobic_scaling * m.mass;
    let lopt = m.optimal_length;
    let work = -x.ce_force * v * lopt;
    let total = s * (am + sl) + work;
    let d_dea = s * (dam_draw * dam_raw_dea + dsl_dea);
    let grad = [
        d_dea * dea_du,
        d_dea * dea_da,
        s * (dam_draw * dam_raw_dl + dsl_dl),
        s * dsl_dv - x.ce_force * lopt,
        -v * lopt,
    ];
    (
        MetabolicRate {
            activation_maintenance: s * am,
            shortening_lengthening: s * sl,
            work,
            total,
        },
        grad,
    )
}

/// Gradient and Hessian of the smoothed Umberger heat rate `S m (AM + SL)` [W] (without the CE
/// work term) with respect to (u, a, l̃, ṽ) — the second derivatives of
/// [`smoothed`]'s heat part, same smoothing widths.
pub fn smoothed_heat_hessian(
    m: &MuscleParams,
    e: &EnergeticsParams,
    u: f64,
    a: f64,
    l_norm: f64,
    v_norm: f64,
) -> ([f64; 4], [[f64; 4]; 4]) {
    let c = HeatCoefficients::of(m);
    // Recruitment A = (u+a)/2 + sp((u−a)/2).
    let (sp, sp1, sp2) = smooth_pos2(0.5 * (u - a), RECRUITMENT_WIDTH);
    let ea = 0.5 * (u + a) + sp;
    let ea_u = 0.5 + 0.5 * sp1;
    // ½ (1 − sp'(x)) = ½ sp'(−x), without the cancellation of 1 − sp' for x ≫ δ.
    let ea_a = 0.5 * smooth_pos(-0.5 * (u - a), RECRUITMENT_WIDTH).1;
    let (ea_uu, ea_ua, ea_aa) = (0.25 * sp2, -0.25 * sp2, 0.25 * sp2);
    // Long-fibre factor h(l̃): F_iso above optimal length.
    let (h, h1, h2) = LongFibreFactor::of(m).eval2(l_norm);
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
    (grad, hess)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::muscle::curves::ForceLength;
    use crate::muscle::tests::{lcg, test_muscle};

    #[test]
    fn heat_hessian_matches_fd() {
        let m = test_muscle(0.0);
        let en = EnergeticsParams {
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
                    let (fiso, dfiso) = ForceLength::of(&m).eval1(z[2]);
                    let inp = EnergeticsInput {
                        excitation: z[0],
                        activation: z[1],
                        l_norm: z[2],
                        v_norm: z[3],
                        ce_force: 0.0,
                        fiso,
                        d_fiso: dfiso,
                    };
                    let r = smoothed(&m, &en, &inp).0;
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
        }
        stats.assert_ok("heat Hessian");
    }
}
