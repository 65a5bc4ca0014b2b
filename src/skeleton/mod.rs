//! Planar two-legged rider on a crank: kinematics of every point, loop closure, equations of
//! motion in residual form, pedal reaction forces, inverse dynamics, passive joint moments.
//!
//! ## Coordinates
//! `q = [θ, ψ1ᴿ, ψ2ᴿ, ψ3ᴿ, ψ1ᴸ, ψ2ᴸ, ψ3ᴸ]`: crank angle θ (clockwise from TDC, so the right
//! spindle is at `r (sin θ, cos θ)`, the left at `−r (sin θ, cos θ)`) and the absolute angles of
//! thigh, shank and foot of each leg (docs/CONVENTIONS.md). Each leg closes a loop through its
//! pedal: `Φ_leg(q) = S_leg(ψ) − P_leg(θ) = 0` (2 equations per leg, 4 in all), leaving three
//! degrees of freedom (θ and the two foot angles, seed Ch. 6).
//!
//! ## Equations of motion (residual form)
//! With λ_leg the force the pedal exerts on the foot (so the pedal force = −λ):
//! ```text
//! legs:  M_leg(ψ) ψ̈ + c_leg(ψ, ψ̇) + ∂V/∂ψ − Bᵀ τ − J_Sᵀ λ = 0      (3 per leg)
//! crank: I_c θ̈ + T_load(θ̇) + Σ_leg P_θ,legᵀ λ_leg = 0
//! ```
//! derived by virtual power over the COMs `G_i = H + Σ_{j<i} R(ψ_j) s_j + R(ψ_i) c_i`
//! (`s_j` the segment vectors, `c_i` the COM offsets), with τ = (hip, knee, ankle) net joint
//! moments acting between the fixed pelvis, thigh, shank and foot (joint angles
//! `β = B ψ + b`, so the generalised forces are `Bᵀ τ`).

pub mod dynamics;
pub mod hessian;
pub mod kinematics;
pub mod passive;

use crate::model::Model;

/// Number of generalised coordinates.
pub const NQ: usize = 7;
/// Number of loop-closure equations (2 per leg).
pub const NC: usize = 4;
/// Index of the crank angle in `q`.
pub const CRANK: usize = 0;

/// A leg: 0 = right, 1 = left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leg {
    Right = 0,
    Left = 1,
}

impl Leg {
    pub const BOTH: [Leg; 2] = [Leg::Right, Leg::Left];
    /// Index of this leg's thigh angle in `q`; shank and foot follow.
    #[inline]
    pub fn first_coordinate(self) -> usize {
        1 + 3 * self as usize
    }
    /// +1 for the right leg, −1 for the left (its pedal is half a revolution ahead).
    #[inline]
    pub fn pedal_sign(self) -> f64 {
        match self {
            Leg::Right => 1.0,
            Leg::Left => -1.0,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Leg::Right => "right",
            Leg::Left => "left",
        }
    }
    /// Crank angle of this leg's own pedal (0 = its pedal at TDC).
    pub fn own_crank_angle(self, theta: f64) -> f64 {
        match self {
            Leg::Right => theta,
            Leg::Left => theta + std::f64::consts::PI,
        }
    }
}

/// Rigid-body constants of one leg (both legs are identical).
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    /// Hip joint centre in ground.
    pub hip: [f64; 2],
    /// Absolute angle of the pelvis frame.
    pub pelvis_angle: f64,
    /// Segment vectors in the body frames: thigh (0, −L1), shank (0, −L2), foot → spindle.
    pub segment: [[f64; 2]; 3],
    /// COM offsets in the body frames from each body's proximal joint.
    pub com: [[f64; 2]; 3],
    pub mass: [f64; 3],
    pub inertia: [f64; 3],
    pub crank_length: f64,
    pub crank_inertia: f64,
    pub gravity: f64,
}

impl Skeleton {
    pub fn new(model: &Model) -> Self {
        Skeleton {
            hip: model.hip,
            pelvis_angle: model.pelvis_angle,
            segment: [
                [0.0, -model.thigh.length],
                [0.0, -model.shank.length],
                model.foot.spindle,
            ],
            com: [
                [0.0, -model.thigh.com_from_proximal],
                [0.0, -model.shank.com_from_proximal],
                model.foot.com,
            ],
            mass: [model.thigh.mass, model.shank.mass, model.foot.mass],
            inertia: [model.thigh.inertia, model.shank.inertia, model.foot.inertia],
            crank_length: model.crank_length,
            crank_inertia: model.crank_inertia,
            gravity: model.gravity,
        }
    }

    /// Joint angles (hip flexion, knee flexion, ankle dorsiflexion) of a leg from its absolute
    /// segment angles: `β = B ψ + b`, B = [[1,0,0],[1,−1,0],[0,−1,1]], b = (−pelvis, 0, 0).
    #[inline]
    pub fn joint_angles(&self, psi: &[f64; 3]) -> [f64; 3] {
        [psi[0] - self.pelvis_angle, psi[0] - psi[1], psi[2] - psi[1]]
    }

    /// Joint angular velocities `β̇ = B ψ̇`.
    #[inline]
    pub fn joint_velocities(psi_dot: &[f64; 3]) -> [f64; 3] {
        [psi_dot[0], psi_dot[0] - psi_dot[1], psi_dot[2] - psi_dot[1]]
    }

    /// Generalised forces `Q = Bᵀ τ` of joint moments τ = (hip, knee, ankle).
    #[inline]
    pub fn generalised_forces(tau: &[f64; 3]) -> [f64; 3] {
        [tau[0] + tau[1], -tau[1] - tau[2], tau[2]]
    }

    /// Absolute segment angles of a leg from joint angles (inverse of [`Self::joint_angles`]).
    pub fn segment_angles(&self, beta: &[f64; 3]) -> [f64; 3] {
        let psi1 = beta[0] + self.pelvis_angle;
        let psi2 = psi1 - beta[1];
        [psi1, psi2, psi2 + beta[2]]
    }
}

/// `B` of `β = B ψ + b` as a matrix (row = joint, column = segment of the leg).
pub const JOINT_MAP: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [1.0, -1.0, 0.0], [0.0, -1.0, 1.0]];

/// Entry (k1, k2) of `Bᵀ H B` ([`JOINT_MAP`] = B): a second derivative over the joint angles β
/// (the upper-left 3×3 block of `h`) taken over the leg's segment angles ψ (β is linear in ψ).
#[inline]
pub fn joint_to_segment_hessian<const N: usize>(h: &[[f64; N]; N], k1: usize, k2: usize) -> f64 {
    let mut s = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            s += JOINT_MAP[a][k1] * h[a][b] * JOINT_MAP[b][k2];
        }
    }
    s
}

/// Split `q` into a leg's three angles.
#[inline]
pub fn leg_angles(q: &[f64], leg: Leg) -> [f64; 3] {
    let i = leg.first_coordinate();
    [q[i], q[i + 1], q[i + 2]]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The standard model's text with placeholder paths (so skeleton tests do not depend on the
    /// path fit): every muscle gets a one-term knee path.
    pub(crate) fn standard_model_text() -> String {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/standard.toml"))
                .unwrap();
        if text.contains("[muscle.path]") {
            return text;
        }
        text.replace(
            "tendon_slack_length = ",
            "path = { source = \"test placeholder\", a0 = 0.4, knee = [0.01] }\ntendon_slack_length = ",
        )
    }

    pub(crate) fn test_skeleton() -> Skeleton {
        let model = Model::from_toml_str(&standard_model_text(), "standard").unwrap();
        Skeleton::new(&model)
    }
}
