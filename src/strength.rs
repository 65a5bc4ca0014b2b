//! Isometric joint strength: the joint torque–angle relations at full activation (needed to
//! build the 10-muscle variants, SPEC §4).
//!
//! At joint angles β, every muscle whose moment arm about joint j is positive (negative) is
//! fully activated, its fibre length solves the isometric equilibrium with its compliant
//! tendon (`muscle::contraction::isometric_fibre_length`, a = 1, ṽ = 0), and the joint's
//! flexion (extension) strength is `Σ r_mj F_m` over those muscles. Passive joint moments are
//! not included (they are not muscle strength).

use crate::muscle::contraction;
use crate::system::System;
use serde::Serialize;

/// Strength at one posture: per joint, (positive-direction torque ≥ 0, negative-direction
/// torque ≤ 0) [N m] — hip flexion/extension, knee flexion/extension, ankle
/// dorsiflexion/plantarflexion.
pub type JointStrength = [[f64; 2]; 3];

/// Posture at which the one-joint torque–angle curves are taken, the other joints held there
/// (hip, knee, ankle) [deg]: `pedalopt torque-angle` draws them, and `split-model` compares
/// them (`crate::split::PostureSet::Curves`).
pub const HOLD_POSTURE_DEG: [f64; 3] = [60.0, 75.0, 0.0];

/// Isometric tendon force of every muscle at full activation and joint angles β [N].
pub fn isometric_forces(sys: &System, beta: &[f64; 3], activation: f64) -> Vec<f64> {
    sys.model
        .muscles
        .iter()
        .map(|m| {
            let l = m.path.length(beta);
            match contraction::isometric_fibre_length(m, activation, l) {
                Some(ln) => contraction::evaluate(m, activation, ln, 0.0, l).tendon_force,
                None => 0.0,
            }
        })
        .collect()
}

/// Joint strength at joint angles β.
pub fn joint_strength(sys: &System, beta: &[f64; 3]) -> JointStrength {
    let forces = isometric_forces(sys, beta, 1.0);
    let paths = sys.paths(beta);
    let mut s = [[0.0; 2]; 3];
    for (m, f) in forces.iter().enumerate() {
        for j in 0..3 {
            let t = paths[m].moment_arm[j] * f;
            if t > 0.0 {
                s[j][0] += t;
            } else {
                s[j][1] += t;
            }
        }
    }
    s
}

/// A grid of postures [deg] and the strength at each.
#[derive(Debug, Clone, Serialize)]
pub struct StrengthGrid {
    pub hip_deg: Vec<f64>,
    pub knee_deg: Vec<f64>,
    pub ankle_deg: Vec<f64>,
    /// Row-major over (hip, knee, ankle).
    pub strength: Vec<JointStrength>,
}

impl StrengthGrid {
    /// Grid with the given step over the model's path-fit ranges.
    pub fn compute(sys: &System, step_deg: f64) -> StrengthGrid {
        let axis = |r: [f64; 2]| {
            let (lo, hi) = (r[0].to_degrees(), r[1].to_degrees());
            let n = ((hi - lo) / step_deg).round() as usize;
            (0..=n)
                .map(|i| lo + (hi - lo) * i as f64 / n as f64)
                .collect::<Vec<f64>>()
        };
        let r = sys.model.path_ranges;
        let (h, k, a) = (axis(r[0]), axis(r[1]), axis(r[2]));
        let mut strength = Vec::with_capacity(h.len() * k.len() * a.len());
        for &hh in &h {
            for &kk in &k {
                for &aa in &a {
                    strength.push(joint_strength(
                        sys,
                        &[hh.to_radians(), kk.to_radians(), aa.to_radians()],
                    ));
                }
            }
        }
        StrengthGrid {
            hip_deg: h,
            knee_deg: k,
            ankle_deg: a,
            strength,
        }
    }

    pub fn len(&self) -> usize {
        self.strength.len()
    }

    pub fn is_empty(&self) -> bool {
        self.strength.is_empty()
    }

    /// Posture of grid entry i [deg].
    pub fn posture(&self, i: usize) -> [f64; 3] {
        let (nk, na) = (self.knee_deg.len(), self.ankle_deg.len());
        [
            self.hip_deg[i / (nk * na)],
            self.knee_deg[(i / na) % nk],
            self.ankle_deg[i % na],
        ]
    }

    /// Peak magnitude per joint and direction, with the posture where it occurs.
    pub fn peaks(&self) -> [[(f64, [f64; 3]); 2]; 3] {
        let mut p = [[(0.0f64, [0.0f64; 3]); 2]; 3];
        for (i, s) in self.strength.iter().enumerate() {
            for j in 0..3 {
                for d in 0..2 {
                    if s[j][d].abs() > p[j][d].0.abs() {
                        p[j][d] = (s[j][d], self.posture(i));
                    }
                }
            }
        }
        p
    }
}
