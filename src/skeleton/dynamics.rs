//! Equations of motion in residual form with analytic derivatives, forward dynamics
//! (accelerations and pedal reactions from joint moments), inverse dynamics (joint moments
//! from motion and pedal reactions), and mechanical energy.

use super::kinematics::{dot, pedal, rot, rot_d};
use super::{Leg, NC, NQ, Skeleton, leg_angles};
use crate::model::LoadLaw;

/// Residual of one leg's three equations of motion and its derivatives (local indices: the
/// leg's thigh, shank, foot). The derivative with respect to the joint moments τ is the
/// constant `−Bᵀ` (see [`super::Skeleton::generalised_forces`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct LegResidual {
    pub r: [f64; 3],
    /// ∂r_k/∂ψ_l
    pub d_q: [[f64; 3]; 3],
    /// ∂r_k/∂ψ̇_l
    pub d_v: [[f64; 3]; 3],
    /// ∂r_k/∂ψ̈_l (the leg's mass matrix)
    pub d_a: [[f64; 3]; 3],
    /// ∂r_k/∂λ (λ = force of the pedal on the foot, ground frame)
    pub d_lambda: [[f64; 2]; 3],
}

/// Vector of body frame `k` that contributes to the position of COM `i` (s_k if k < i,
/// c_i if k = i, none if k > i).
#[inline]
fn contribution(sk: &Skeleton, i: usize, k: usize) -> Option<[f64; 2]> {
    match k.cmp(&i) {
        std::cmp::Ordering::Less => Some(sk.segment[k]),
        std::cmp::Ordering::Equal => Some(sk.com[i]),
        std::cmp::Ordering::Greater => None,
    }
}

/// Residual of a leg's equations of motion:
/// `r_k = Σ_i m_i (∂G_i/∂ψ_k)·(G̈_i + g ŷ) + I_k ψ̈_k − (Bᵀτ)_k − (∂S/∂ψ_k)·λ`.
pub fn leg_residual(
    sk: &Skeleton,
    psi: &[f64; 3],
    dpsi: &[f64; 3],
    ddpsi: &[f64; 3],
    lambda: [f64; 2],
    tau: &[f64; 3],
) -> LegResidual {
    // A[i][k] = ∂G_i/∂ψ_k = R_k perp(v_ik), Bv[i][k] = R_k v_ik.
    let mut a_ = [[[0.0; 2]; 3]; 3];
    let mut b_ = [[[0.0; 2]; 3]; 3];
    for i in 0..3 {
        for k in 0..3 {
            if let Some(v) = contribution(sk, i, k) {
                a_[i][k] = rot_d(psi[k], v);
                b_[i][k] = rot(psi[k], v);
            }
        }
    }
    // Accelerations of the COMs plus gravity.
    let mut acc = [[0.0, sk.gravity]; 3];
    for i in 0..3 {
        for j in 0..=i {
            for c in 0..2 {
                acc[i][c] += ddpsi[j] * a_[i][j][c] - dpsi[j] * dpsi[j] * b_[i][j][c];
            }
        }
    }
    let q_gen = Skeleton::generalised_forces(tau);
    let mut out = LegResidual::default();
    for k in 0..3 {
        let ask = rot_d(psi[k], sk.segment[k]); // ∂S/∂ψ_k
        let bsk = rot(psi[k], sk.segment[k]);
        let mut r = sk.inertia[k] * ddpsi[k] - q_gen[k] - dot(ask, lambda);
        out.d_a[k][k] += sk.inertia[k];
        for i in k..3 {
            let m = sk.mass[i];
            r += m * dot(a_[i][k], acc[i]);
            // ∂/∂ψ_k of A_ik: −B_ik.
            out.d_q[k][k] -= m * dot(b_[i][k], acc[i]);
            for l in 0..=i {
                out.d_a[k][l] += m * dot(a_[i][k], a_[i][l]);
                out.d_v[k][l] += m * dot(a_[i][k], b_[i][l]) * (-2.0 * dpsi[l]);
                // ∂G̈_i/∂ψ_l = −ψ̈_l B_il − ψ̇_l² A_il
                let dg = [
                    -ddpsi[l] * b_[i][l][0] - dpsi[l] * dpsi[l] * a_[i][l][0],
                    -ddpsi[l] * b_[i][l][1] - dpsi[l] * dpsi[l] * a_[i][l][1],
                ];
                out.d_q[k][l] += m * dot(a_[i][k], dg);
            }
        }
        out.d_q[k][k] += dot(bsk, lambda);
        out.d_lambda[k] = [-ask[0], -ask[1]];
        out.r[k] = r;
    }
    out
}

/// ∂/∂t of every field of [`leg_residual`] (the residual and its derivatives with respect to
/// ψ, ψ̇, ψ̈ and λ) where the skeleton's segment vector `seg` (0 thigh, 1 shank, 2 foot →
/// spindle) is `s_seg + t dir` — the derivative with respect to a segment length (`dir` =
/// (0, −1) for the thigh and shank, `crate::model::ModelParameter::segment_derivative`).
///
/// The segment vector enters through the COM Jacobians of the distal bodies,
/// `A_ik = R'(ψ_k) s_k` and `B_ik = R(ψ_k) s_k` for k = seg < i (so `δA_i,seg = R'(ψ_seg) dir`,
/// `δB_i,seg = R(ψ_seg) dir`, zero elsewhere; the body's own COM offset c_i does not change),
/// and through the spindle's Jacobian `∂S/∂ψ_seg = R'(ψ_seg) s_seg`. Every product of
/// [`leg_residual`] then differentiates by the product rule, line by line:
/// `δr_k = Σ_{i≥k} m_i (δA_ik·a_i + A_ik·δa_i) − δ(∂S/∂ψ_k)·λ` with
/// `δa_i = Σ_j ψ̈_j δA_ij − ψ̇_j² δB_ij` the change of the COM accelerations, and likewise for
/// the mass matrix `Σ m_i A_ik·A_il`, the velocity terms `Σ m_i A_ik·B_il (−2ψ̇_l)`, the
/// position terms and `∂r/∂λ = −∂S/∂ψ`.
pub fn leg_residual_segment_derivative(
    sk: &Skeleton,
    psi: &[f64; 3],
    dpsi: &[f64; 3],
    ddpsi: &[f64; 3],
    lambda: [f64; 2],
    seg: usize,
    dir: [f64; 2],
) -> LegResidual {
    let mut a_ = [[[0.0; 2]; 3]; 3];
    let mut b_ = [[[0.0; 2]; 3]; 3];
    let mut da = [[[0.0; 2]; 3]; 3];
    let mut db = [[[0.0; 2]; 3]; 3];
    for i in 0..3 {
        for k in 0..3 {
            if let Some(v) = contribution(sk, i, k) {
                a_[i][k] = rot_d(psi[k], v);
                b_[i][k] = rot(psi[k], v);
                if k == seg && k < i {
                    da[i][k] = rot_d(psi[k], dir);
                    db[i][k] = rot(psi[k], dir);
                }
            }
        }
    }
    let mut acc = [[0.0, sk.gravity]; 3];
    let mut dacc = [[0.0; 2]; 3];
    for i in 0..3 {
        for j in 0..=i {
            for c in 0..2 {
                acc[i][c] += ddpsi[j] * a_[i][j][c] - dpsi[j] * dpsi[j] * b_[i][j][c];
                dacc[i][c] += ddpsi[j] * da[i][j][c] - dpsi[j] * dpsi[j] * db[i][j][c];
            }
        }
    }
    let mut out = LegResidual::default();
    for k in 0..3 {
        let (dask, dbsk) = if k == seg {
            (rot_d(psi[k], dir), rot(psi[k], dir))
        } else {
            ([0.0; 2], [0.0; 2])
        };
        let mut r = -dot(dask, lambda);
        for i in k..3 {
            let m = sk.mass[i];
            r += m * (dot(da[i][k], acc[i]) + dot(a_[i][k], dacc[i]));
            out.d_q[k][k] -= m * (dot(db[i][k], acc[i]) + dot(b_[i][k], dacc[i]));
            for l in 0..=i {
                out.d_a[k][l] += m * (dot(da[i][k], a_[i][l]) + dot(a_[i][k], da[i][l]));
                out.d_v[k][l] +=
                    m * (dot(da[i][k], b_[i][l]) + dot(a_[i][k], db[i][l])) * (-2.0 * dpsi[l]);
                let w = dpsi[l] * dpsi[l];
                let dg = [
                    -ddpsi[l] * b_[i][l][0] - w * a_[i][l][0],
                    -ddpsi[l] * b_[i][l][1] - w * a_[i][l][1],
                ];
                let ddg = [
                    -ddpsi[l] * db[i][l][0] - w * da[i][l][0],
                    -ddpsi[l] * db[i][l][1] - w * da[i][l][1],
                ];
                out.d_q[k][l] += m * (dot(da[i][k], dg) + dot(a_[i][k], ddg));
            }
        }
        out.d_q[k][k] += dot(dbsk, lambda);
        out.d_lambda[k] = [-dask[0], -dask[1]];
        out.r[k] = r;
    }
    out
}

/// Residual of the crank's equation of motion, `I_c θ̈ + T_load(θ̇) + Σ_leg P_θ,leg·λ_leg`,
/// and its derivatives with respect to (θ, θ̇, θ̈, λ_R, λ_L).
#[derive(Debug, Clone, Copy, Default)]
pub struct CrankResidual {
    pub r: f64,
    pub d_theta: f64,
    pub d_dtheta: f64,
    pub d_ddtheta: f64,
    pub d_lambda: [[f64; 2]; 2],
}

pub fn crank_residual(
    sk: &Skeleton,
    load: &LoadLaw,
    theta: f64,
    dtheta: f64,
    ddtheta: f64,
    lambda: &[[f64; 2]; 2],
) -> CrankResidual {
    let (t, dt) = load.torque(dtheta);
    let mut out = CrankResidual {
        r: sk.crank_inertia * ddtheta + t,
        d_dtheta: dt,
        d_ddtheta: sk.crank_inertia,
        ..Default::default()
    };
    for leg in Leg::BOTH {
        let l = leg as usize;
        let (_, pt, ptt) = pedal(sk, leg, theta);
        out.r += dot(pt, lambda[l]);
        out.d_theta += dot(ptt, lambda[l]);
        out.d_lambda[l] = pt;
    }
    out
}

/// Accelerations `q̈` and pedal reactions λ (force of each pedal on its foot) for the state
/// (q, q̇) consistent with the loop closure and joint moments τ per leg: solves
/// `[M  −Φ_qᵀ; Φ_q  0] [q̈; λ] = [−b; −γ]` where `b` = residual at q̈ = 0, λ = 0 and
/// γ = Φ̈ at q̈ = 0.
pub fn forward_dynamics(
    sk: &Skeleton,
    load: &LoadLaw,
    q: &[f64],
    v: &[f64],
    tau: &[[f64; 3]; 2],
) -> Option<([f64; NQ], [f64; NC])> {
    const N: usize = NQ + NC;
    let mut mat = nalgebra::SMatrix::<f64, N, N>::zeros();
    let mut rhs = nalgebra::SVector::<f64, N>::zeros();
    let zero = [0.0; NQ];
    let zero3 = [0.0; 3];
    // Crank row.
    let cr = crank_residual(sk, load, q[0], v[0], 0.0, &[[0.0; 2]; 2]);
    mat[(0, 0)] = cr.d_ddtheta;
    rhs[0] = -cr.r;
    for leg in Leg::BOTH {
        let l = leg as usize;
        let (_, pt, _) = pedal(sk, leg, q[0]);
        mat[(0, NQ + 2 * l)] = pt[0];
        mat[(0, NQ + 2 * l + 1)] = pt[1];
        let i0 = leg.first_coordinate();
        let res = leg_residual(
            sk,
            &leg_angles(q, leg),
            &leg_angles(v, leg),
            &zero3,
            [0.0; 2],
            &tau[l],
        );
        for k in 0..3 {
            rhs[i0 + k] = -res.r[k];
            for j in 0..3 {
                mat[(i0 + k, i0 + j)] = res.d_a[k][j];
            }
            mat[(i0 + k, NQ + 2 * l)] = res.d_lambda[k][0];
            mat[(i0 + k, NQ + 2 * l + 1)] = res.d_lambda[k][1];
        }
        // Acceleration-level loop closure rows.
        let lc = super::kinematics::loop_closure(sk, leg, q, v, &zero);
        for c in 0..2 {
            let row = NQ + 2 * l + c;
            rhs[row] = -lc.acceleration[c];
            mat[(row, 0)] = lc.d_position[c][0];
            for j in 0..3 {
                mat[(row, i0 + j)] = lc.d_position[c][j + 1];
            }
        }
    }
    let sol = mat.lu().solve(&rhs)?;
    let mut acc = [0.0; NQ];
    let mut lam = [0.0; NC];
    acc.copy_from_slice(&sol.as_slice()[..NQ]);
    lam.copy_from_slice(&sol.as_slice()[NQ..]);
    Some((acc, lam))
}

/// Net joint moments (hip, knee, ankle) of a leg that produce the given motion with the given
/// pedal reaction λ on the foot: solves `Bᵀ τ = r(τ = 0)`.
pub fn inverse_dynamics(
    sk: &Skeleton,
    psi: &[f64; 3],
    dpsi: &[f64; 3],
    ddpsi: &[f64; 3],
    lambda: [f64; 2],
) -> [f64; 3] {
    let r0 = leg_residual(sk, psi, dpsi, ddpsi, lambda, &[0.0; 3]).r;
    // Q1 = τh + τk, Q2 = −τk − τa, Q3 = τa.
    let ta = r0[2];
    let tk = -r0[1] - ta;
    let th = r0[0] - tk;
    [th, tk, ta]
}

/// Kinetic and potential energy of the whole system (legs + crank) [J].
pub fn mechanical_energy(sk: &Skeleton, q: &[f64], v: &[f64]) -> (f64, f64) {
    let mut kinetic = 0.5 * sk.crank_inertia * v[0] * v[0];
    let mut potential = 0.0;
    for leg in Leg::BOTH {
        let psi = leg_angles(q, leg);
        let dpsi = leg_angles(v, leg);
        let g = super::kinematics::com_positions(sk, &psi);
        for i in 0..3 {
            let mut vel = [0.0; 2];
            for k in 0..=i {
                if let Some(c) = contribution(sk, i, k) {
                    let d = rot_d(psi[k], c);
                    vel[0] += d[0] * dpsi[k];
                    vel[1] += d[1] * dpsi[k];
                }
            }
            kinetic += 0.5 * sk.mass[i] * dot(vel, vel) + 0.5 * sk.inertia[i] * dpsi[i] * dpsi[i];
            potential += sk.mass[i] * sk.gravity * g[i][1];
        }
    }
    (kinetic, potential)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::skeleton::kinematics::{dependent_velocities, leg_inverse_kinematics, loop_closure};
    use crate::skeleton::tests::test_skeleton;

    #[test]
    fn leg_residual_derivatives() {
        let sk = test_skeleton();
        let mut stats = DerivativeStats::default();
        let psi = [0.9, -0.3, -0.2];
        let dpsi = [2.0, -3.5, 4.0];
        let ddpsi = [10.0, -25.0, 30.0];
        let lam = [30.0, 200.0];
        let tau = [20.0, -10.0, 5.0];
        let r = leg_residual(&sk, &psi, &dpsi, &ddpsi, lam, &tau);
        for k in 0..3 {
            for l in 0..3 {
                let p = |base: [f64; 3], x: f64| {
                    let mut z = base;
                    z[l] = x;
                    z
                };
                stats.record(
                    "dr/dq",
                    r.d_q[k][l],
                    fd_reference(
                        |x| leg_residual(&sk, &p(psi, x), &dpsi, &ddpsi, lam, &tau).r[k],
                        psi[l],
                        1e-4,
                    ),
                );
                stats.record(
                    "dr/dv",
                    r.d_v[k][l],
                    fd_reference(
                        |x| leg_residual(&sk, &psi, &p(dpsi, x), &ddpsi, lam, &tau).r[k],
                        dpsi[l],
                        1e-4,
                    ),
                );
                stats.record(
                    "dr/da",
                    r.d_a[k][l],
                    fd_reference(
                        |x| leg_residual(&sk, &psi, &dpsi, &p(ddpsi, x), lam, &tau).r[k],
                        ddpsi[l],
                        1e-4,
                    ),
                );
            }
            for c in 0..2 {
                let f = |x: f64| {
                    let mut lp = lam;
                    lp[c] = x;
                    leg_residual(&sk, &psi, &dpsi, &ddpsi, lp, &tau).r[k]
                };
                stats.record("dr/dλ", r.d_lambda[k][c], fd_reference(f, lam[c], 1e-2));
            }
            // ∂r/∂τ = −Bᵀ
            for j in 0..3 {
                let f = |x: f64| {
                    let mut t = tau;
                    t[j] = x;
                    leg_residual(&sk, &psi, &dpsi, &ddpsi, lam, &t).r[k]
                };
                let expect = -crate::skeleton::JOINT_MAP[j][k];
                stats.record("dr/dτ", expect, fd_reference(f, tau[j], 1e-2));
            }
        }
        let load = LoadLaw::Quadratic(0.34);
        let lams = [[30.0, 200.0], [-10.0, -50.0]];
        let c = crank_residual(&sk, &load, 0.8, 8.3, 0.5, &lams);
        stats.record(
            "crank dθ",
            c.d_theta,
            fd_reference(
                |x| crank_residual(&sk, &load, x, 8.3, 0.5, &lams).r,
                0.8,
                1e-4,
            ),
        );
        stats.record(
            "crank dθ̇",
            c.d_dtheta,
            fd_reference(
                |x| crank_residual(&sk, &load, 0.8, x, 0.5, &lams).r,
                8.3,
                1e-4,
            ),
        );
        stats.record(
            "crank dθ̈",
            c.d_ddtheta,
            fd_reference(
                |x| crank_residual(&sk, &load, 0.8, 8.3, x, &lams).r,
                0.5,
                1e-4,
            ),
        );
        for l in 0..2 {
            for comp in 0..2 {
                let f = |x: f64| {
                    let mut ll = lams;
                    ll[l][comp] = x;
                    crank_residual(&sk, &load, 0.8, 8.3, 0.5, &ll).r
                };
                stats.record(
                    "crank dλ",
                    c.d_lambda[l][comp],
                    fd_reference(f, lams[l][comp], 1e-2),
                );
            }
        }
        stats.assert_ok("equations of motion");
    }

    /// [`leg_residual_segment_derivative`] against central differences of every field of
    /// [`leg_residual`] over each segment vector's components, at several states.
    #[test]
    fn leg_residual_segment_derivatives_match_fd() {
        let sk = test_skeleton();
        let mut stats = DerivativeStats::default();
        let states = [
            (
                [0.9, -0.3, -0.2],
                [2.0, -3.5, 4.0],
                [10.0, -25.0, 30.0],
                [30.0, 200.0],
            ),
            (
                [1.4, 0.2, -0.6],
                [-1.0, 6.0, -2.5],
                [-40.0, 12.0, 5.0],
                [-80.0, 150.0],
            ),
        ];
        let tau = [20.0, -10.0, 5.0];
        for (psi, dpsi, ddpsi, lam) in states {
            for seg in 0..3 {
                for dir in [[0.0, -1.0], [1.0, 0.0]] {
                    let d =
                        leg_residual_segment_derivative(&sk, &psi, &dpsi, &ddpsi, lam, seg, dir);
                    let at = |t: f64| {
                        let mut s2 = sk.clone();
                        s2.segment[seg] = [
                            sk.segment[seg][0] + t * dir[0],
                            sk.segment[seg][1] + t * dir[1],
                        ];
                        leg_residual(&s2, &psi, &dpsi, &ddpsi, lam, &tau)
                    };
                    for k in 0..3 {
                        stats.record("δr", d.r[k], fd_reference(|t| at(t).r[k], 0.0, 1e-3));
                        for l in 0..3 {
                            stats.record(
                                "δ∂r/∂q",
                                d.d_q[k][l],
                                fd_reference(|t| at(t).d_q[k][l], 0.0, 1e-3),
                            );
                            stats.record(
                                "δ∂r/∂v",
                                d.d_v[k][l],
                                fd_reference(|t| at(t).d_v[k][l], 0.0, 1e-3),
                            );
                            stats.record(
                                "δ∂r/∂a",
                                d.d_a[k][l],
                                fd_reference(|t| at(t).d_a[k][l], 0.0, 1e-3),
                            );
                        }
                        for c in 0..2 {
                            stats.record(
                                "δ∂r/∂λ",
                                d.d_lambda[k][c],
                                fd_reference(|t| at(t).d_lambda[k][c], 0.0, 1e-3),
                            );
                        }
                    }
                }
            }
        }
        stats.assert_ok("segment derivatives of the equations of motion");
        assert!(stats.cases >= 432, "{} cases", stats.cases);
    }

    /// The residual is the virtual-power form of Lagrange's equations: check it against the
    /// energy rate, dE/dt = Σ Q ψ̇ + λ·Ṡ for an unconstrained leg.
    #[test]
    fn residual_matches_energy_rate() {
        let sk = test_skeleton();
        let psi = [0.9, -0.3, -0.2];
        let dpsi = [2.0, -3.5, 4.0];
        let tau = [20.0, -10.0, 5.0];
        let lam = [30.0, 200.0];
        // Choose accelerations satisfying the residual = 0 for these forces: residual is linear.
        let r0 = leg_residual(&sk, &psi, &dpsi, &[0.0; 3], lam, &tau);
        let m = nalgebra::Matrix3::from_fn(|i, j| r0.d_a[i][j]);
        let acc = m
            .lu()
            .solve(&nalgebra::Vector3::new(-r0.r[0], -r0.r[1], -r0.r[2]))
            .unwrap();
        let acc = [acc[0], acc[1], acc[2]];
        // Energy of the leg alone (q layout: put it in the right leg, crank still).
        let energy = |p: [f64; 3], dp: [f64; 3]| {
            let mut q = [0.0; 7];
            let mut v = [0.0; 7];
            q[1..4].copy_from_slice(&p);
            v[1..4].copy_from_slice(&dp);
            let (k, u) = mechanical_energy(&sk, &q, &v);
            k + u
        };
        let h = 1e-5;
        let adv = |s: f64| {
            let p = [0, 1, 2].map(|i| psi[i] + dpsi[i] * s + 0.5 * acc[i] * s * s);
            let dp = [0, 1, 2].map(|i| dpsi[i] + acc[i] * s);
            energy(p, dp)
        };
        let de_dt = (adv(h) - adv(-h)) / (2.0 * h);
        let q_gen = Skeleton::generalised_forces(&tau);
        let power_joints: f64 = (0..3).map(|i| q_gen[i] * dpsi[i]).sum();
        let mut sdot = [0.0; 2];
        for k in 0..3 {
            let d = rot_d(psi[k], sk.segment[k]);
            sdot[0] += d[0] * dpsi[k];
            sdot[1] += d[1] * dpsi[k];
        }
        let power = power_joints + dot(lam, sdot);
        assert!(
            (de_dt - power).abs() < 1e-5 * power.abs().max(1.0),
            "dE/dt {de_dt} vs power {power}"
        );
    }

    #[test]
    fn forward_then_inverse_dynamics_round_trip() {
        let sk = test_skeleton();
        let load = LoadLaw::Quadratic(0.340153);
        let th = 0.6;
        let mut q = [0.0; 7];
        let mut v = [0.0; 7];
        q[0] = th;
        v[0] = 8.3;
        for (leg, foot, dfoot) in [(Leg::Right, -0.3, 1.0), (Leg::Left, -0.1, -2.0)] {
            let psi = leg_inverse_kinematics(&sk, leg, th, foot).unwrap();
            let dv = dependent_velocities(&sk, leg, &psi, th, v[0], dfoot);
            let i = leg.first_coordinate();
            q[i..i + 3].copy_from_slice(&psi);
            v[i] = dv[0];
            v[i + 1] = dv[1];
            v[i + 2] = dfoot;
        }
        let tau = [[40.0, -30.0, 10.0], [-20.0, 15.0, -5.0]];
        let (acc, lam) = forward_dynamics(&sk, &load, &q, &v, &tau).unwrap();
        for leg in Leg::BOTH {
            let l = leg as usize;
            let back = inverse_dynamics(
                &sk,
                &leg_angles(&q, leg),
                &leg_angles(&v, leg),
                &leg_angles(&acc, leg),
                [lam[2 * l], lam[2 * l + 1]],
            );
            for j in 0..3 {
                assert!(
                    (back[j] - tau[l][j]).abs() < 1e-9,
                    "{back:?} vs {:?}",
                    tau[l]
                );
            }
            let lc = loop_closure(&sk, leg, &q, &v, &acc);
            assert!(lc.acceleration[0].abs() < 1e-9 && lc.acceleration[1].abs() < 1e-9);
        }
        let c = crank_residual(
            &sk,
            &load,
            q[0],
            v[0],
            acc[0],
            &[[lam[0], lam[1]], [lam[2], lam[3]]],
        );
        assert!(c.r.abs() < 1e-9);
    }
}
