//! Kinematics: positions of the joints, COMs and spindles; loop closure at position, velocity
//! and acceleration level with analytic derivatives; closed-form leg inverse kinematics.

use super::{Leg, Skeleton, leg_angles};

/// `R(ψ) v`.
#[inline]
pub fn rot(psi: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = psi.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// `dR/dψ v = R(ψ) perp(v)`, perp(v) = (−v_y, v_x).
#[inline]
pub fn rot_d(psi: f64, v: [f64; 2]) -> [f64; 2] {
    rot(psi, [-v[1], v[0]])
}

#[inline]
pub fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Position of a leg's pedal spindle on the crank, and its first and second θ-derivatives:
/// `P = σ r (sin θ, cos θ)`, σ = +1 right, −1 left.
#[inline]
pub fn pedal(sk: &Skeleton, leg: Leg, theta: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let sg = leg.pedal_sign() * sk.crank_length;
    let (s, c) = theta.sin_cos();
    ([sg * s, sg * c], [sg * c, -sg * s], [-sg * s, -sg * c])
}

/// Joint positions of a leg: [hip, knee, ankle, spindle].
pub fn leg_points(sk: &Skeleton, psi: &[f64; 3]) -> [[f64; 2]; 4] {
    let mut p = [sk.hip; 4];
    for j in 0..3 {
        let d = rot(psi[j], sk.segment[j]);
        p[j + 1] = [p[j][0] + d[0], p[j][1] + d[1]];
    }
    p
}

/// COM positions of thigh, shank, foot.
pub fn com_positions(sk: &Skeleton, psi: &[f64; 3]) -> [[f64; 2]; 3] {
    let joints = leg_points(sk, psi);
    let mut g = [[0.0; 2]; 3];
    for i in 0..3 {
        let d = rot(psi[i], sk.com[i]);
        g[i] = [joints[i][0] + d[0], joints[i][1] + d[1]];
    }
    g
}

/// Loop-closure residuals of one leg at position, velocity and acceleration level, and their
/// derivatives. Index convention of the local variables: `[θ, ψ1, ψ2, ψ3]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoopClosure {
    /// Φ = S(ψ) − P(θ).
    pub position: [f64; 2],
    /// Φ̇.
    pub velocity: [f64; 2],
    /// Φ̈.
    pub acceleration: [f64; 2],
    /// ∂Φ/∂(θ, ψ) [component][local var]; equals ∂Φ̇/∂(θ̇, ψ̇) and ∂Φ̈/∂(θ̈, ψ̈).
    pub d_position: [[f64; 4]; 2],
    /// ∂Φ̇/∂(θ, ψ).
    pub d_velocity_q: [[f64; 4]; 2],
    /// ∂Φ̈/∂(θ, ψ).
    pub d_acceleration_q: [[f64; 4]; 2],
    /// ∂Φ̈/∂(θ̇, ψ̇).
    pub d_acceleration_v: [[f64; 4]; 2],
}

/// Evaluate the loop closure of `leg` from the full coordinate, velocity and acceleration
/// vectors (length 7 each).
pub fn loop_closure(sk: &Skeleton, leg: Leg, q: &[f64], v: &[f64], a: &[f64]) -> LoopClosure {
    let psi = leg_angles(q, leg);
    let dpsi = leg_angles(v, leg);
    let ddpsi = leg_angles(a, leg);
    let (th, dth, ddth) = (q[0], v[0], a[0]);
    let (p, pt, ptt) = pedal(sk, leg, th);
    let mut out = LoopClosure::default();
    let s = leg_points(sk, &psi)[3];
    for c in 0..2 {
        out.position[c] = s[c] - p[c];
        out.velocity[c] = -pt[c] * dth;
        out.acceleration[c] = -pt[c] * ddth - ptt[c] * dth * dth;
        // θ derivatives (P''' = −P').
        out.d_position[c][0] = -pt[c];
        out.d_velocity_q[c][0] = -ptt[c] * dth;
        out.d_acceleration_q[c][0] = -ptt[c] * ddth + pt[c] * dth * dth;
        out.d_acceleration_v[c][0] = -2.0 * ptt[c] * dth;
    }
    for j in 0..3 {
        let rs = rot(psi[j], sk.segment[j]); // R s
        let rps = rot_d(psi[j], sk.segment[j]); // R perp s = d(R s)/dψ
        for c in 0..2 {
            out.velocity[c] += rps[c] * dpsi[j];
            out.acceleration[c] += rps[c] * ddpsi[j] - rs[c] * dpsi[j] * dpsi[j];
            out.d_position[c][j + 1] = rps[c];
            out.d_velocity_q[c][j + 1] = -rs[c] * dpsi[j];
            out.d_acceleration_q[c][j + 1] = -rs[c] * ddpsi[j] - rps[c] * dpsi[j] * dpsi[j];
            out.d_acceleration_v[c][j + 1] = -2.0 * rs[c] * dpsi[j];
        }
    }
    out
}

/// ∂/∂t of every field of [`loop_closure`] where the skeleton's segment vector `seg` is
/// `s_seg + t dir` (a segment length: `crate::model::ModelParameter::segment_derivative`).
/// Every field of the loop closure is linear in the hip position, the segment vectors and the
/// crank length jointly (S = hip + Σ_j R(ψ_j) s_j, its ψ-derivatives R'(ψ_j) s_j and −R(ψ_j)
/// s_j, and P ∝ r), so the derivative is the loop closure of a skeleton with that one segment
/// vector `dir` and no hip offset, other segments or crank: `δS = R(ψ_seg) dir`,
/// `δΦ̇ = R'(ψ_seg) dir ψ̇_seg`, `δΦ̈ = R'(ψ_seg) dir ψ̈_seg − R(ψ_seg) dir ψ̇_seg²`, and their
/// ψ, ψ̇, ψ̈-derivatives in the same way.
pub fn loop_closure_segment_derivative(
    sk: &Skeleton,
    leg: Leg,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    seg: usize,
    dir: [f64; 2],
) -> LoopClosure {
    let mut unit = sk.clone();
    unit.hip = [0.0, 0.0];
    unit.crank_length = 0.0;
    unit.segment = [[0.0; 2]; 3];
    unit.segment[seg] = dir;
    loop_closure(&unit, leg, q, v, a)
}

/// Closed-form inverse kinematics of a leg: thigh and shank angles that put the spindle at the
/// pedal for crank angle `theta` and foot angle `psi_foot`, with the knee in front of the
/// hip–ankle line (the pedaling branch). `None` if the ankle is out of reach.
pub fn leg_inverse_kinematics(
    sk: &Skeleton,
    leg: Leg,
    theta: f64,
    psi_foot: f64,
) -> Option<[f64; 3]> {
    let (p, _, _) = pedal(sk, leg, theta);
    let foot = rot(psi_foot, sk.segment[2]);
    let ankle = [p[0] - foot[0], p[1] - foot[1]];
    let d = [ankle[0] - sk.hip[0], ankle[1] - sk.hip[1]];
    let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let (l1, l2) = (-sk.segment[0][1], -sk.segment[1][1]);
    let cos_alpha = (l1 * l1 + dist * dist - l2 * l2) / (2.0 * l1 * dist);
    if !(-1.0..=1.0).contains(&cos_alpha) || dist >= l1 + l2 {
        return None;
    }
    // Direction of hip→ankle in the s(ψ) = (sin ψ, −cos ψ) parameterisation.
    let beta = d[0].atan2(-d[1]);
    let psi1 = beta + cos_alpha.acos();
    let knee = [sk.hip[0] + l1 * psi1.sin(), sk.hip[1] - l1 * psi1.cos()];
    let psi2 = (ankle[0] - knee[0]).atan2(-(ankle[1] - knee[1]));
    Some([psi1, psi2, psi_foot])
}

/// Thigh and shank angular velocities that satisfy the velocity-level loop closure, given θ̇
/// and the foot's angular velocity: solves `[R1 s1⊥, R2 s2⊥] (ψ̇1, ψ̇2) = P_θ θ̇ − R3 s3⊥ ψ̇3`.
pub fn dependent_velocities(
    sk: &Skeleton,
    leg: Leg,
    psi: &[f64; 3],
    theta: f64,
    dtheta: f64,
    dpsi_foot: f64,
) -> [f64; 2] {
    let (_, pt, _) = pedal(sk, leg, theta);
    let c1 = rot_d(psi[0], sk.segment[0]);
    let c2 = rot_d(psi[1], sk.segment[1]);
    let c3 = rot_d(psi[2], sk.segment[2]);
    let rhs = [
        pt[0] * dtheta - c3[0] * dpsi_foot,
        pt[1] * dtheta - c3[1] * dpsi_foot,
    ];
    let det = c1[0] * c2[1] - c2[0] * c1[1];
    [
        (rhs[0] * c2[1] - c2[0] * rhs[1]) / det,
        (c1[0] * rhs[1] - rhs[0] * c1[1]) / det,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::skeleton::tests::test_skeleton;

    /// [`loop_closure_segment_derivative`] against central differences of every field of
    /// [`loop_closure`] over each segment vector's components, both legs.
    #[test]
    fn loop_closure_segment_derivatives_match_fd() {
        let sk = test_skeleton();
        let mut stats = DerivativeStats::default();
        let q = [0.7, 0.9, -0.3, -0.2, 1.3, 0.4, -0.5];
        let v = [8.3, 2.0, -3.5, 4.0, -1.0, 6.0, -2.5];
        let a = [0.4, 10.0, -25.0, 30.0, -40.0, 12.0, 5.0];
        for leg in Leg::BOTH {
            for seg in 0..3 {
                for dir in [[0.0, -1.0], [1.0, 0.0]] {
                    let d = loop_closure_segment_derivative(&sk, leg, &q, &v, &a, seg, dir);
                    let at = |t: f64| {
                        let mut s2 = sk.clone();
                        s2.segment[seg] = [
                            sk.segment[seg][0] + t * dir[0],
                            sk.segment[seg][1] + t * dir[1],
                        ];
                        loop_closure(&s2, leg, &q, &v, &a)
                    };
                    for c in 0..2 {
                        let f = |get: &dyn Fn(&LoopClosure) -> f64| {
                            fd_reference(|t| get(&at(t)), 0.0, 1e-3)
                        };
                        stats.record("δΦ", d.position[c], f(&|l| l.position[c]));
                        stats.record("δΦ̇", d.velocity[c], f(&|l| l.velocity[c]));
                        stats.record("δΦ̈", d.acceleration[c], f(&|l| l.acceleration[c]));
                        for k in 0..4 {
                            stats.record("δ∂Φ/∂q", d.d_position[c][k], f(&|l| l.d_position[c][k]));
                            stats.record(
                                "δ∂Φ̇/∂q",
                                d.d_velocity_q[c][k],
                                f(&|l| l.d_velocity_q[c][k]),
                            );
                            stats.record(
                                "δ∂Φ̈/∂q",
                                d.d_acceleration_q[c][k],
                                f(&|l| l.d_acceleration_q[c][k]),
                            );
                            stats.record(
                                "δ∂Φ̈/∂v",
                                d.d_acceleration_v[c][k],
                                f(&|l| l.d_acceleration_v[c][k]),
                            );
                        }
                    }
                }
            }
        }
        stats.assert_ok("segment derivatives of the loop closure");
        assert!(stats.cases > 300, "{} cases", stats.cases);
    }

    #[test]
    fn inverse_kinematics_closes_the_loop() {
        let sk = test_skeleton();
        for deg in (0..360).step_by(15) {
            let th = (deg as f64).to_radians();
            for leg in Leg::BOTH {
                let psi = leg_inverse_kinematics(&sk, leg, th, -0.3).expect("reachable");
                let mut q = [0.0; 7];
                q[0] = th;
                q[leg.first_coordinate()..leg.first_coordinate() + 3].copy_from_slice(&psi);
                let lc = loop_closure(&sk, leg, &q, &[0.0; 7], &[0.0; 7]);
                assert!(lc.position[0].abs() < 1e-12 && lc.position[1].abs() < 1e-12);
                // Knee flexed forward.
                assert!(psi[0] - psi[1] > 0.1);
            }
        }
    }

    #[test]
    fn loop_closure_derivatives() {
        let sk = test_skeleton();
        let mut stats = DerivativeStats::default();
        let q = [0.7, 0.9, -0.2, -0.1, 0.4, -0.9, 0.2];
        let v = [8.4, -2.0, 3.0, 1.0, 2.5, -1.0, -4.0];
        let a = [0.3, 10.0, -20.0, 5.0, 3.0, -2.0, 40.0];
        for leg in Leg::BOTH {
            let lc = loop_closure(&sk, leg, &q, &v, &a);
            let idx = [
                0,
                leg.first_coordinate(),
                leg.first_coordinate() + 1,
                leg.first_coordinate() + 2,
            ];
            // (name, analytic derivative, which of q / v / a is perturbed, the level it moves).
            type Level = fn(&LoopClosure) -> [f64; 2];
            let checks: [(&str, [[f64; 4]; 2], usize, Level); 6] = [
                ("dΦ/dq", lc.d_position, 0, |r| r.position),
                ("dΦ̇/dq", lc.d_velocity_q, 0, |r| r.velocity),
                ("dΦ̇/dv", lc.d_position, 1, |r| r.velocity),
                ("dΦ̈/dq", lc.d_acceleration_q, 0, |r| r.acceleration),
                ("dΦ̈/dv", lc.d_acceleration_v, 1, |r| r.acceleration),
                ("dΦ̈/da", lc.d_position, 2, |r| r.acceleration),
            ];
            for (local, &gi) in idx.iter().enumerate() {
                for c in 0..2 {
                    for &(name, analytic, arg, level) in &checks {
                        let f = |x: f64| {
                            let mut qva = [q, v, a];
                            qva[arg][gi] = x;
                            level(&loop_closure(&sk, leg, &qva[0], &qva[1], &qva[2]))[c]
                        };
                        let at = [q, v, a][arg][gi];
                        stats.record(name, analytic[c][local], fd_reference(f, at, 1e-4));
                    }
                }
            }
            // Velocity and acceleration levels are the time derivatives of the position level.
        }
        stats.assert_ok("loop closure");
    }

    #[test]
    fn dependent_velocities_satisfy_velocity_constraint() {
        let sk = test_skeleton();
        let th = 1.1;
        for leg in Leg::BOTH {
            let psi = leg_inverse_kinematics(&sk, leg, th, -0.2).unwrap();
            let dv = dependent_velocities(&sk, leg, &psi, th, 8.4, 1.5);
            let mut q = [0.0; 7];
            let mut v = [0.0; 7];
            q[0] = th;
            v[0] = 8.4;
            let i = leg.first_coordinate();
            q[i..i + 3].copy_from_slice(&psi);
            v[i] = dv[0];
            v[i + 1] = dv[1];
            v[i + 2] = 1.5;
            let lc = loop_closure(&sk, leg, &q, &v, &[0.0; 7]);
            assert!(lc.velocity[0].abs() < 1e-12 && lc.velocity[1].abs() < 1e-12);
        }
    }
}
