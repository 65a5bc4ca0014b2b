//! The postures a split is compared at: a regular grid over the model's path-fit ranges, or
//! the one-joint curves through [`HOLD_POSTURE_DEG`] ([`PostureSet`], [`PostureGrid`]), and
//! the isometric torque of one muscle at full activation ([`muscle_torques`]).

use super::HOLD_POSTURE_DEG;
use crate::model::{Model, MuscleParams};
use crate::muscle::contraction::isometric_fibre_length;
use crate::strength::{JointStrength, joint_strength};
use crate::system::System;
use rayon::prelude::*;

/// Which postures the torque–angle relations are compared at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PostureSet {
    /// Every posture of the regular grid over the path-fit ranges; all six actions everywhere.
    #[default]
    Grid,
    /// The three one-joint curves through [`HOLD_POSTURE_DEG`] (each joint over its axis, the
    /// others held, as `pedalopt torque-angle` draws them); each action is compared only along
    /// its own joint's curve. A like-for-like measure for single torque–angle curves such as
    /// the seed's Figs B.1–B.3; not the method of SPEC §4.
    Curves,
}

impl PostureSet {
    pub fn name(self) -> &'static str {
        match self {
            PostureSet::Grid => "grid",
            PostureSet::Curves => "curves",
        }
    }
}

/// A posture-set name other than `grid` or `curves`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown posture set {0:?} (grid or curves)")]
pub struct UnknownPostureSet(pub String);

impl std::str::FromStr for PostureSet {
    type Err = UnknownPostureSet;
    fn from_str(s: &str) -> Result<Self, UnknownPostureSet> {
        match s {
            "grid" => Ok(PostureSet::Grid),
            "curves" => Ok(PostureSet::Curves),
            _ => Err(UnknownPostureSet(s.to_owned())),
        }
    }
}

/// Postures on a regular grid over the model's path-fit ranges (the axes of
/// [`crate::strength::StrengthGrid::compute`]): all of them ([`PostureSet::Grid`], row-major
/// over hip, knee, ankle) or the one-joint curves ([`PostureSet::Curves`]), with the joint
/// actions compared at each.
#[derive(Debug, Clone, PartialEq)]
pub struct PostureGrid {
    pub step_deg: f64,
    pub set: PostureSet,
    /// Axis values per joint [deg].
    pub axes_deg: [Vec<f64>; 3],
    /// Axis indices of each posture.
    pub members: Vec<[usize; 3]>,
    /// Per posture: the joint actions ([`ACTION_NAMES`] order) compared there.
    ///
    /// [`ACTION_NAMES`]: super::ACTION_NAMES
    pub mask: Vec<[bool; 6]>,
}

impl PostureGrid {
    /// The full grid.
    pub fn over_path_ranges(model: &Model, step_deg: f64) -> PostureGrid {
        Self::new(model, step_deg, PostureSet::Grid)
    }

    pub fn new(model: &Model, step_deg: f64, set: PostureSet) -> PostureGrid {
        let axis = |r: [f64; 2]| {
            let (lo, hi) = (r[0].to_degrees(), r[1].to_degrees());
            let n = (((hi - lo) / step_deg).round() as usize).max(1);
            (0..=n)
                .map(|i| lo + (hi - lo) * i as f64 / n as f64)
                .collect::<Vec<f64>>()
        };
        let r = model.path_ranges;
        let axes_deg = [axis(r[0]), axis(r[1]), axis(r[2])];
        let (mut members, mut mask) = (Vec::new(), Vec::new());
        match set {
            PostureSet::Grid => {
                for h in 0..axes_deg[0].len() {
                    for k in 0..axes_deg[1].len() {
                        for a in 0..axes_deg[2].len() {
                            members.push([h, k, a]);
                            mask.push([true; 6]);
                        }
                    }
                }
            }
            PostureSet::Curves => {
                // The axis value nearest to the hold posture, per joint.
                let hold: [usize; 3] = [0, 1, 2].map(|j| {
                    (0..axes_deg[j].len())
                        .min_by(|&a, &b| {
                            (axes_deg[j][a] - HOLD_POSTURE_DEG[j])
                                .abs()
                                .total_cmp(&(axes_deg[j][b] - HOLD_POSTURE_DEG[j]).abs())
                        })
                        .expect("axis not empty")
                });
                for j in 0..3 {
                    for k in 0..axes_deg[j].len() {
                        let mut idx = hold;
                        idx[j] = k;
                        let mut mk = [false; 6];
                        mk[2 * j] = true;
                        mk[2 * j + 1] = true;
                        match members.iter().position(|m| *m == idx) {
                            Some(p) => {
                                let old: &mut [bool; 6] = &mut mask[p];
                                for a in 0..6 {
                                    old[a] |= mk[a];
                                }
                            }
                            None => {
                                members.push(idx);
                                mask.push(mk);
                            }
                        }
                    }
                }
            }
        }
        PostureGrid {
            step_deg,
            set,
            axes_deg,
            members,
            mask,
        }
    }

    pub fn len(&self) -> usize {
        self.members.len()
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Number of postures at which action `a` is compared.
    pub fn action_count(&self, a: usize) -> usize {
        self.mask.iter().filter(|m| m[a]).count()
    }

    /// Axis indices of posture `i`.
    pub fn indices(&self, i: usize) -> [usize; 3] {
        self.members[i]
    }

    /// Posture `i` [deg].
    pub fn posture_deg(&self, i: usize) -> [f64; 3] {
        let k = self.indices(i);
        [
            self.axes_deg[0][k[0]],
            self.axes_deg[1][k[1]],
            self.axes_deg[2][k[2]],
        ]
    }

    /// Posture `i` [rad].
    pub fn posture(&self, i: usize) -> [f64; 3] {
        self.posture_deg(i).map(f64::to_radians)
    }

    /// Axis values of joint `j` [rad].
    pub fn axis(&self, j: usize) -> Vec<f64> {
        self.axes_deg[j].iter().map(|d| d.to_radians()).collect()
    }

    /// Joint strength of a system at every posture.
    pub fn strength(&self, sys: &System) -> Vec<JointStrength> {
        (0..self.len())
            .into_par_iter()
            .map(|i| joint_strength(sys, &self.posture(i)))
            .collect()
    }

    /// One line describing the set.
    pub fn describe(&self) -> String {
        let r = |j: usize| {
            format!(
                "{:.0}..{:.0}",
                self.axes_deg[j][0],
                self.axes_deg[j].last().copied().unwrap_or(f64::NAN)
            )
        };
        match self.set {
            PostureSet::Grid => format!(
                "a {}° grid of the path-fit ranges (hip {}, knee {}, ankle {} deg; {} postures)",
                self.step_deg,
                r(0),
                r(1),
                r(2),
                self.len()
            ),
            PostureSet::Curves => format!(
                "the one-joint curves through hip {}, knee {}, ankle {} deg at {}° steps over the path-fit ranges (hip {}, knee {}, ankle {} deg; {} postures), each action along its own joint's curve only",
                HOLD_POSTURE_DEG[0],
                HOLD_POSTURE_DEG[1],
                HOLD_POSTURE_DEG[2],
                self.step_deg,
                r(0),
                r(1),
                r(2),
                self.len()
            ),
        }
    }
}

/// Isometric torque of one muscle about each joint at full activation and joint angles β
/// [N m] (zero force where there is no equilibrium, as [`crate::strength::isometric_forces`]).
pub fn muscle_torques(m: &MuscleParams, beta: &[f64; 3]) -> [f64; 3] {
    let pv = m.path.evaluate(beta);
    let force = match isometric_fibre_length(m, 1.0, pv.length) {
        Some(l) => crate::muscle::contraction::evaluate(m, 1.0, l, 0.0, pv.length).tendon_force,
        None => 0.0,
    };
    pv.moment_arm.map(|r| r * force)
}
