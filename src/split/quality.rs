//! How well a variant as written matches the standard model, independently of the fit's own
//! bookkeeping: its isometric strength per joint action against the standard's, with the
//! floor no uniarticular replacement can beat ([`compare_strength`], [`ActionFit`]), and the
//! fibre lengths of a muscle on the grid ([`fibre_stats`], [`FibreStats`]).

use super::{
    ACTION_NAMES, HOLD_POSTURE_DEG, PostureGrid, action_index, fibre_length_with_stretch,
    muscle_torques,
};
use crate::model::MuscleParams;
use crate::muscle::contraction::isometric_fibre_length;
use crate::strength::joint_strength;
use crate::system::System;
use rayon::prelude::*;

/// Fit quality of one joint action.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionFit {
    pub action: &'static str,
    /// Whether the removed or re-fitted muscles act in this direction anywhere on the grid.
    pub affected: bool,
    /// RMS of the standard model's strength in this action over the grid [N m] (its size).
    pub standard_rms_nm: f64,
    /// RMS of variant − standard over the grid [N m].
    pub rms_nm: f64,
    /// Largest |variant − standard| [N m] and where [deg].
    pub max_abs_nm: f64,
    pub max_at_deg: [f64; 3],
    /// Lowest RMS any replacement of the group by muscles acting about this action's joint
    /// alone can reach on this grid: RMS of the standard group's torque about its mean over
    /// the postures sharing this joint's angle [N m].
    pub floor_rms_nm: f64,
    /// RMS of variant − standard along this joint's axis with the other joints at
    /// [`HOLD_POSTURE_DEG`] (the one-joint curves of `pedalopt torque-angle`) [N m].
    pub hold_curve_rms_nm: f64,
}

/// Compare the variant's isometric strength with the standard's on the grid, with
/// [`joint_strength`] on both complete models (independent of the fit's own bookkeeping).
/// `group`: the standard muscles that were replaced or re-fitted (for the floor).
pub fn compare_strength(
    standard: &System,
    variant: &System,
    grid: &PostureGrid,
    group: &[String],
) -> Vec<ActionFit> {
    let s_std = grid.strength(standard);
    let s_var = grid.strength(variant);
    let group_muscles: Vec<&MuscleParams> = standard
        .model
        .muscles
        .iter()
        .filter(|m| group.contains(&m.name))
        .collect();
    let d: Vec<[f64; 6]> = (0..grid.len())
        .into_par_iter()
        .map(|i| {
            let beta = grid.posture(i);
            let mut e = [0.0; 6];
            for m in &group_muscles {
                for (j, &t) in muscle_torques(m, &beta).iter().enumerate() {
                    if t != 0.0 {
                        e[action_index(j, t)] += t;
                    }
                }
            }
            e
        })
        .collect();
    let mut out = Vec::new();
    for (a, name) in ACTION_NAMES.iter().enumerate() {
        let (j, dir) = (a / 2, a % 2);
        let members: Vec<usize> = (0..grid.len()).filter(|&i| grid.mask[i][a]).collect();
        let n = members.len().max(1) as f64;
        let (mut sq, mut sq_std, mut max, mut at) = (0.0, 0.0, 0.0f64, [f64::NAN; 3]);
        for &i in &members {
            let e = s_var[i][j][dir] - s_std[i][j][dir];
            sq += e * e;
            sq_std += s_std[i][j][dir] * s_std[i][j][dir];
            if e.abs() > max {
                max = e.abs();
                at = grid.posture_deg(i);
            }
        }
        // Floor: the group's torque D minus its mean over the compared postures sharing θ_j.
        let nj = grid.axes_deg[j].len();
        let mut mean = vec![0.0; nj];
        let mut count = vec![0usize; nj];
        for &i in &members {
            let k = grid.indices(i)[j];
            mean[k] += d[i][a];
            count[k] += 1;
        }
        for k in 0..nj {
            mean[k] /= count[k].max(1) as f64;
        }
        let floor_sq: f64 = members
            .iter()
            .map(|&i| (d[i][a] - mean[grid.indices(i)[j]]).powi(2))
            .sum();
        let affected = d.iter().any(|di| di[a] != 0.0);
        let mut hold_sq = 0.0;
        for &x in &grid.axes_deg[j] {
            let mut b = HOLD_POSTURE_DEG;
            b[j] = x;
            let beta = b.map(f64::to_radians);
            let e =
                joint_strength(variant, &beta)[j][dir] - joint_strength(standard, &beta)[j][dir];
            hold_sq += e * e;
        }
        out.push(ActionFit {
            action: name,
            affected,
            standard_rms_nm: (sq_std / n).sqrt(),
            rms_nm: (sq / n).sqrt(),
            max_abs_nm: max,
            max_at_deg: at,
            floor_rms_nm: (floor_sq / n).sqrt(),
            hold_curve_rms_nm: (hold_sq / nj as f64).sqrt(),
        });
    }
    out
}

/// Fibre lengths of a muscle over the grid angles of the joints it crosses, in L_opt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FibreStats {
    /// Range of the isometric fibre length at full activation (where there is an equilibrium).
    pub equilibrium: [f64; 2],
    /// Postures without an isometric equilibrium (tendon slack even at l̃ = 0.2: zero force).
    pub no_equilibrium: usize,
    /// The quantities the fit limits ([`fibre_length_with_stretch`]): the smallest with the
    /// tendon at its F_max stretch, the largest with a slack tendon.
    pub limit_values: [f64; 2],
}

/// [`FibreStats`] of `m` on the grid.
pub fn fibre_stats(m: &MuscleParams, grid: &PostureGrid) -> FibreStats {
    let crossed: Vec<usize> = (0..3)
        .filter(|&j| !m.path.coefficients[j].is_empty())
        .collect();
    let mut eq = [f64::INFINITY, f64::NEG_INFINITY];
    let mut lim = [f64::INFINITY, f64::NEG_INFINITY];
    let mut missing = 0;
    let n: usize = crossed.iter().map(|&j| grid.axes_deg[j].len()).product();
    for c in 0..n {
        let mut beta = [0.0; 3];
        let mut rest = c;
        for &j in &crossed {
            let len = grid.axes_deg[j].len();
            beta[j] = grid.axes_deg[j][rest % len].to_radians();
            rest /= len;
        }
        let l = m.path.length(&beta);
        lim[0] = lim[0].min(fibre_length_with_stretch(m, l, 1.0));
        lim[1] = lim[1].max(fibre_length_with_stretch(m, l, 0.0));
        match isometric_fibre_length(m, 1.0, l) {
            Some(f) => {
                eq[0] = eq[0].min(f);
                eq[1] = eq[1].max(f);
            }
            None => missing += 1,
        }
    }
    FibreStats {
        equilibrium: eq,
        no_equilibrium: missing,
        limit_values: lim,
    }
}
