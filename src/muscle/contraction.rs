//! Contraction dynamics of the two-component Hill muscle (CE ∥ PEE, in series with SEE) in
//! implicit form, as the collocation uses it, and its explicit solution for the forward
//! simulator.
//!
//! State: normalised fibre length `l̃ = L_CE / L_opt`; algebraic: normalised fibre velocity
//! `ṽ = L̇_CE / L_opt` [L_opt/s]. With constant-thickness pennation `sin φ = sin φ0 / l̃`:
//!
//! ```text
//! L_SE = L_MTU − L_opt √(l̃² − sin²φ0)                      (S4 musmod: lmus − lce cos φ)
//! F_SE/F_max = sp((L_SE − L_slack)/(ε_SE L_slack))²           quadratic SEE
//! F_PE/F_max = sp((l̃ − l̃_PE,slack)/ε_PE)²                    quadratic PEE
//! F_CE/F_max = a f(ṽ; F_iso(l̃), A_rel h(l̃)) + d ṽ / v_max    Hill CE + fibre damping
//! residual  r = F_SE/F_max − (F_CE + F_PE)/F_max · cos φ = 0
//! ```
//! `sp` = smooth positive part (`smooth::smooth_pos`), `h` = long-fibre factor.

use super::curves::{
    ForceVelocityParams, force_length, force_velocity, long_fibre_factor, quadratic_elastic,
    quadratic_elastic2,
};
use crate::model::MuscleParams;

/// Everything the optimiser and the simulator need from one muscle at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContractionEval {
    /// Force equilibrium residual (units of F_max).
    pub residual: f64,
    /// ∂residual/∂(a, l̃, ṽ, L_MTU).
    pub d_residual: [f64; 4],
    /// Tendon (= MTU) force [N].
    pub tendon_force: f64,
    /// ∂F_SE/∂l̃ and ∂F_SE/∂L_MTU [N, N/m].
    pub d_tendon_force: [f64; 2],
    /// Contractile-element force along the fibre [N] (active + damping).
    pub ce_force: f64,
    /// ∂F_CE/∂(a, l̃, ṽ) [N].
    pub d_ce_force: [f64; 3],
    /// Parallel element force [N].
    pub pe_force: f64,
    /// Isometric force–length factor F_iso(l̃).
    pub fiso: f64,
    /// dF_iso/dl̃.
    pub d_fiso: f64,
    /// Normalised active force per unit activation f (for diagnostics: negative beyond v_max).
    pub active_factor: f64,
    /// cos of the pennation angle.
    pub cos_pennation: f64,
}

/// Force–velocity parameters of a muscle.
pub fn fv_params(m: &MuscleParams) -> ForceVelocityParams {
    ForceVelocityParams {
        arel: m.arel,
        brel: m.brel,
        eccentric_asymptote: m.eccentric_asymptote,
        slope_factor: m.eccentric_slope_factor,
    }
}

/// The parts of the contraction model that do not depend on the fibre velocity, at one
/// (a, l̃, L_MTU): the forward simulator's equilibrium solve varies only ṽ, so it evaluates
/// these once and [`VelocityIndependent::residual`] per iterate. [`evaluate`] is built from
/// the same pieces, so both give bit-identical residuals.
struct VelocityIndependent {
    a: f64,
    cos_pen: f64,
    d_root: f64,
    d_cos: f64,
    /// F_SE/F_max and dF_SE/dL_SE [1/m].
    fse: f64,
    dfse_dlse: f64,
    fpe: f64,
    dfpe_dl: f64,
    fiso: f64,
    dfiso: f64,
    dh: f64,
    arel: f64,
    damp: f64,
    fv: ForceVelocityParams,
}

impl VelocityIndependent {
    fn new(m: &MuscleParams, a: f64, l_norm: f64, mtu_length: f64) -> Self {
        // Pennation (constant thickness).
        let s0 = m.pennation.sin();
        let root = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt(); // = l̃ cos φ
        let cos_pen = root / l_norm;
        let d_root = l_norm / root; // d(l̃ cos φ)/dl̃
        let d_cos = s0 * s0 / (l_norm * l_norm * l_norm) / cos_pen; // dcosφ/dl̃

        // Series elastic element.
        let ext_at_fmax = m.tendon_strain * m.tendon_slack_length;
        let l_se = mtu_length - m.optimal_length * root;
        let (fse, dfse_dx) = quadratic_elastic((l_se - m.tendon_slack_length) / ext_at_fmax);
        let dfse_dlse = dfse_dx / ext_at_fmax;

        // Parallel elastic element.
        let (fpe, dfpe_dx) = quadratic_elastic((l_norm - m.parallel_slack) / m.parallel_strain);
        let dfpe_dl = dfpe_dx / m.parallel_strain;

        // Contractile element: the velocity-independent factors.
        let (fiso, dfiso) = force_length(l_norm, m.width);
        let (h, dh) = long_fibre_factor(l_norm, m.width);
        VelocityIndependent {
            a,
            cos_pen,
            d_root,
            d_cos,
            fse,
            dfse_dlse,
            fpe,
            dfpe_dl,
            fiso,
            dfiso,
            dh,
            arel: m.arel * h,
            damp: m.damping / m.max_velocity,
            fv: fv_params(m),
        }
    }

    /// The residual and ∂residual/∂ṽ at fibre velocity `v_norm` — the same arithmetic as
    /// [`evaluate`]'s `residual` and `d_residual[2]`.
    #[inline]
    fn residual(&self, v_norm: f64) -> (f64, f64) {
        let fv = force_velocity(v_norm, self.fiso, self.arel, &self.fv);
        let fce = self.a * fv.f + self.damp * v_norm;
        let fibre = fce + self.fpe;
        let dfce_dv = self.a * fv.df_dv + self.damp;
        (self.fse - fibre * self.cos_pen, -dfce_dv * self.cos_pen)
    }

    fn evaluate(&self, m: &MuscleParams, v_norm: f64) -> ContractionEval {
        let fmax = m.max_force;
        let dfse_dl = self.dfse_dlse * (-m.optimal_length * self.d_root);
        let fv = force_velocity(v_norm, self.fiso, self.arel, &self.fv);
        let df_dl = fv.df_dfiso * self.dfiso + fv.df_darel * m.arel * self.dh;
        let a = self.a;
        let fce = a * fv.f + self.damp * v_norm;
        let dfce = [fv.f, a * df_dl, a * fv.df_dv + self.damp];

        let cos_pen = self.cos_pen;
        let fibre = fce + self.fpe;
        let residual = self.fse - fibre * cos_pen;
        let d_residual = [
            -dfce[0] * cos_pen,
            dfse_dl - (dfce[1] + self.dfpe_dl) * cos_pen - fibre * self.d_cos,
            -dfce[2] * cos_pen,
            self.dfse_dlse,
        ];
        ContractionEval {
            residual,
            d_residual,
            tendon_force: self.fse * fmax,
            d_tendon_force: [dfse_dl * fmax, self.dfse_dlse * fmax],
            ce_force: fce * fmax,
            d_ce_force: [dfce[0] * fmax, dfce[1] * fmax, dfce[2] * fmax],
            pe_force: self.fpe * fmax,
            fiso: self.fiso,
            d_fiso: self.dfiso,
            active_factor: fv.f,
            cos_pennation: cos_pen,
        }
    }
}

/// Evaluate the contraction model at activation `a`, normalised fibre length `l_norm`,
/// normalised fibre velocity `v_norm` [L_opt/s] and MTU length `mtu_length` [m].
pub fn evaluate(
    m: &MuscleParams,
    a: f64,
    l_norm: f64,
    v_norm: f64,
    mtu_length: f64,
) -> ContractionEval {
    VelocityIndependent::new(m, a, l_norm, mtu_length).evaluate(m, v_norm)
}

/// Tendon force rate `Ḟ_SE = dF_SE/dL_SE · L̇_SE` [N/s], `L̇_SE = L̇_MTU − L_opt ρ'(l̃) ṽ` with
/// `ρ = √(l̃² − sin²φ0)`, and its partial derivatives with respect to
/// (l̃, ṽ, L_MTU, L̇_MTU) (needed by the FDOT criterion, Pandy et al. 1995).
pub fn tendon_force_rate(
    m: &MuscleParams,
    l_norm: f64,
    v_norm: f64,
    mtu_length: f64,
    mtu_velocity: f64,
) -> (f64, [f64; 4]) {
    let s0 = m.pennation.sin();
    let rho = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt();
    let drho = l_norm / rho;
    let ddrho = -s0 * s0 / (rho * rho * rho);
    let ext = m.tendon_strain * m.tendon_slack_length;
    let l_se = mtu_length - m.optimal_length * rho;
    let (_, e1, e2) = quadratic_elastic2((l_se - m.tendon_slack_length) / ext);
    let f1 = m.max_force * e1 / ext; // dF/dL_SE
    let f2 = m.max_force * e2 / (ext * ext); // d²F/dL_SE²
    let l_se_dot = mtu_velocity - m.optimal_length * drho * v_norm;
    let fdot = f1 * l_se_dot;
    let d = [
        f2 * (-m.optimal_length * drho) * l_se_dot + f1 * (-m.optimal_length * ddrho * v_norm),
        f1 * (-m.optimal_length * drho),
        f2 * l_se_dot,
        f1,
    ];
    (fdot, d)
}

/// Solve the equilibrium for the fibre velocity ṽ given (a, l̃, L_MTU) (forward simulation).
/// The residual is strictly decreasing in ṽ (the force–velocity curve increases and the
/// damping adds a positive slope), so the root is unique; a safeguarded Newton iteration
/// with a bracket finds it to `|r| < 1e-12 F_max`. The safeguard is that of `rtsafe`
/// (Press et al., *Numerical Recipes*, §9.4): bisect whenever the Newton step leaves the
/// bracket or would not halve the step before last — without it, Newton cycles on the
/// S-shaped residual (flat far from the root on both sides) when started far away.
pub fn solve_fibre_velocity(
    m: &MuscleParams,
    a: f64,
    l_norm: f64,
    mtu_length: f64,
    guess: f64,
) -> (f64, ContractionEval) {
    // Only ṽ varies: the velocity-independent parts are evaluated once.
    let fixed = VelocityIndependent::new(m, a, l_norm, mtu_length);
    let r = |v: f64| fixed.residual(v);
    // Bracket: r(lo) > 0 > r(hi).
    let mut lo = guess - 1.0;
    let mut hi = guess + 1.0;
    let mut step = 1.0;
    while r(lo).0 <= 0.0 {
        step *= 2.0;
        lo = guess - step;
        if step > 1e7 {
            break;
        }
    }
    step = 1.0;
    while r(hi).0 >= 0.0 {
        step *= 2.0;
        hi = guess + step;
        if step > 1e7 {
            break;
        }
    }
    let mut v = guess.clamp(lo, hi);
    let mut e = r(v);
    let mut step_before_last = hi - lo;
    let mut last_step = step_before_last;
    for _ in 0..200 {
        if e.0.abs() < 1e-12 {
            break;
        }
        if e.0 > 0.0 {
            lo = v;
        } else {
            hi = v;
        }
        let slope = e.1;
        let mut next = v - e.0 / slope;
        if !next.is_finite()
            || next <= lo
            || next >= hi
            || 2.0 * (next - v).abs() > step_before_last
        {
            next = 0.5 * (lo + hi);
        }
        step_before_last = last_step;
        last_step = (next - v).abs();
        v = next;
        e = r(v);
        if hi - lo < 1e-14 * (1.0 + v.abs()) {
            break;
        }
    }
    (v, fixed.evaluate(m, v))
}

/// Normalised fibre length at which the muscle is in static equilibrium (ṽ = 0) for
/// activation `a` and MTU length `mtu_length` — used for initial states and isometric
/// torque–angle relations. A short fibre stretches the tendon (r > 0), a long one slackens it
/// (r < 0); the first sign change of r on a scan of [0.2, 2.2] is refined by bisection.
/// `None` if the residual does not change sign there.
pub fn isometric_fibre_length(m: &MuscleParams, a: f64, mtu_length: f64) -> Option<f64> {
    let r = |l: f64| evaluate(m, a, l, 0.0, mtu_length).residual;
    let n = 200;
    let (l_min, l_max) = (0.2, 2.2);
    let mut prev_l = l_min;
    let mut prev = r(prev_l);
    for i in 1..=n {
        let l = l_min + (l_max - l_min) * i as f64 / n as f64;
        let cur = r(l);
        if prev > 0.0 && cur <= 0.0 {
            let (mut a_, mut b_) = (prev_l, l);
            for _ in 0..80 {
                let mid = 0.5 * (a_ + b_);
                if r(mid) > 0.0 {
                    a_ = mid;
                } else {
                    b_ = mid;
                }
            }
            return Some(0.5 * (a_ + b_));
        }
        prev = cur;
        prev_l = l;
    }
    None
}

/// Partial derivatives of [`evaluate`]'s residual and tendon force with respect to the
/// muscle's own parameters (F_max, L_opt, L_slack), at fixed (a, l̃, ṽ, L_MTU).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ParameterSensitivities {
    /// ∂residual/∂(F_max, L_opt, L_slack) [1/N, 1/m, 1/m] (residual in units of F_max).
    pub d_residual: [f64; 3],
    /// ∂F_SE/∂(F_max, L_opt, L_slack) [1, N/m, N/m].
    pub d_tendon_force: [f64; 3],
}

/// Sensitivities of the contraction model to (F_max, L_opt, L_slack) — used to fit muscle
/// parameters (`pedalopt split-model`).
///
/// All curves are normalised (forces by F_max, fibre length and velocity by L_opt, tendon
/// extension by ε_SE L_slack), so at fixed (a, l̃, ṽ, L_MTU) the parameters enter only through
/// the tendon's normalised extension
///
/// ```text
/// x = (L_MTU − L_opt ρ − L_slack) / (ε_SE L_slack),   ρ = √(l̃² − sin²φ0)
/// ∂x/∂L_opt   = −ρ / (ε_SE L_slack)
/// ∂x/∂L_slack = −(L_MTU − L_opt ρ) / (ε_SE L_slack²)
/// ```
///
/// and through the force scale of F_SE = F_max f_SE(x):
/// `∂r/∂F_max = 0`, `∂r/∂q = f_SE'(x) ∂x/∂q`, `∂F_SE/∂F_max = f_SE(x)`,
/// `∂F_SE/∂q = F_max f_SE'(x) ∂x/∂q` for q ∈ {L_opt, L_slack}.
pub fn parameter_sensitivities(
    m: &MuscleParams,
    l_norm: f64,
    mtu_length: f64,
) -> ParameterSensitivities {
    let s0 = m.pennation.sin();
    let rho = (l_norm * l_norm - s0 * s0).max(1e-12).sqrt();
    let ext_at_fmax = m.tendon_strain * m.tendon_slack_length;
    let fibre_along_tendon = m.optimal_length * rho;
    let x = (mtu_length - fibre_along_tendon - m.tendon_slack_length) / ext_at_fmax;
    let (fse, dfse_dx) = quadratic_elastic(x);
    let dx_dlopt = -rho / ext_at_fmax;
    let dx_dslack = -(mtu_length - fibre_along_tendon) / (ext_at_fmax * m.tendon_slack_length);
    ParameterSensitivities {
        d_residual: [0.0, dfse_dx * dx_dlopt, dfse_dx * dx_dslack],
        d_tendon_force: [
            fse,
            m.max_force * dfse_dx * dx_dlopt,
            m.max_force * dfse_dx * dx_dslack,
        ],
    }
}

/// Static equilibrium (ṽ = 0) of a muscle at activation `a` and MTU length `L_MTU`, with the
/// sensitivities of its fibre length and tendon force to (F_max, L_opt, L_slack, L_MTU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsometricSolution {
    /// Normalised fibre length l̃ (from [`isometric_fibre_length`]).
    pub l_norm: f64,
    /// Tendon (= MTU) force [N].
    pub tendon_force: f64,
    /// dl̃/d(F_max, L_opt, L_slack, L_MTU) along the equilibrium.
    pub d_l_norm: [f64; 4],
    /// dF_SE/d(F_max, L_opt, L_slack, L_MTU) along the equilibrium.
    pub d_tendon_force: [f64; 4],
}

/// [`isometric_fibre_length`] and the tendon force there, differentiated implicitly: the
/// equilibrium `r(l̃; q) = 0` gives `dl̃/dq = −(∂r/∂q)/(∂r/∂l̃)` and
/// `dF_SE/dq = ∂F_SE/∂q + ∂F_SE/∂l̃ · dl̃/dq` (partials from [`evaluate`] and
/// [`parameter_sensitivities`]). `None` where there is no equilibrium on the scanned range or
/// the residual's slope there vanishes (`|∂r/∂l̃| < 1e-12`).
pub fn isometric_solution(m: &MuscleParams, a: f64, mtu_length: f64) -> Option<IsometricSolution> {
    let l = isometric_fibre_length(m, a, mtu_length)?;
    let e = evaluate(m, a, l, 0.0, mtu_length);
    let p = parameter_sensitivities(m, l, mtu_length);
    let r_l = e.d_residual[1];
    if !r_l.is_finite() || r_l.abs() < 1e-12 {
        return None;
    }
    let r_q = [
        p.d_residual[0],
        p.d_residual[1],
        p.d_residual[2],
        e.d_residual[3],
    ];
    let f_q = [
        p.d_tendon_force[0],
        p.d_tendon_force[1],
        p.d_tendon_force[2],
        e.d_tendon_force[1],
    ];
    let f_l = e.d_tendon_force[0];
    let mut d_l_norm = [0.0; 4];
    let mut d_tendon_force = [0.0; 4];
    for k in 0..4 {
        d_l_norm[k] = -r_q[k] / r_l;
        d_tendon_force[k] = f_q[k] + f_l * d_l_norm[k];
    }
    Some(IsometricSolution {
        l_norm: l,
        tendon_force: e.tendon_force,
        d_l_norm,
        d_tendon_force,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The equilibrium solve's residual (velocity-independent parts evaluated once) is the
    /// same arithmetic as [`evaluate`]: bit-identical values and ∂r/∂ṽ, pennated or not.
    #[test]
    fn velocity_residual_is_bitwise_evaluate() {
        for pennation in [0.0, 0.3] {
            let m = crate::muscle::tests::test_muscle(pennation);
            for (a, l, lmtu) in [(0.01, 0.7, 0.43), (0.5, 1.0, 0.45), (1.0, 1.4, 0.49)] {
                let fixed = VelocityIndependent::new(&m, a, l, lmtu);
                for v in [-12.0, -3.0, -0.01, 0.0, 0.02, 0.5, 4.0, 30.0] {
                    let full = evaluate(&m, a, l, v, lmtu);
                    let (r, dr) = fixed.residual(v);
                    assert_eq!(r.to_bits(), full.residual.to_bits(), "r at v = {v}");
                    assert_eq!(dr.to_bits(), full.d_residual[2].to_bits(), "dr at v = {v}");
                }
            }
        }
    }
}
