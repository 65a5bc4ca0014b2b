//! Ten-muscle model variants (SPEC §4, seed Ch. 7): one biarticular muscle replaced by two
//! uniarticular ones whose parameters are fitted so that the model keeps the standard model's
//! isometric strength at equal total muscle volume (`pedalopt split-model`).
//!
//! # Method
//!
//! 1. **Path split** ([`plan`]). The biarticular muscle `M` crossing joints P (proximal) and D
//!    (distal), `L = A0 + p_P(θ_P) + p_D(θ_D)`, becomes `M_P` with `L = a_P + p_P(θ_P)` and `M_D`
//!    with `L = a_D + p_D(θ_D)`: the joint coefficients are copied unchanged (so the moment arms
//!    are the original ones) and only the constants are chosen anew. The seed "optimised A0"
//!    so that each new muscle is half as long as the original; here that is done exactly, as
//!    the least-squares problem `min Σ_grid (a_X + p_X(θ_X) − L(θ)/2)²`, whose solution is
//!    `a_P = ½ (A0 + mean p_D − mean p_P)`, `a_D = ½ (A0 + mean p_P − mean p_D)` (means over
//!    the grid's joint axes). Then `a_P + a_D = A0`, so the two new MTU lengths add up to the
//!    original's at every posture. (A0 cannot be fitted together with L_slack: for a
//!    uniarticular muscle only `L_MTU − L_slack` and the tendon's stiffness matter, so the two
//!    are nearly interchangeable.)
//! 2. **Fitted muscles.** F_max, L_opt and L_slack of the two new muscles and of the "old
//!    uniarticular muscles about the same joints" (seed): every other muscle that crosses only
//!    P or only D and whose mean moment arm there has the sign of `M`'s (RECT → PSOA, VAST;
//!    HAMS → GMAX, BFSH; GAST → BFSH, SOLE in the standard model). Start values
//!    ([`start_values`]): each new muscle carries half of `M`'s volume with L_opt large enough
//!    for its joint's excursion; the old ones start from their own values. (The naive split of
//!    Herzog & Binding 1994 and Prilutsky et al. 1996 — `M`'s F_max, half its L_opt and
//!    L_slack, [`halved_values`] — is reported for contrast: for RECT_KNEE and GAST_KNEE half
//!    the fibre cannot take up the joint's whole excursion, and the muscle goes slack.)
//! 3. **Objective.** The isometric joint strength at full activation
//!    ([`crate::strength::joint_strength`] semantics: per joint and direction the sum of
//!    `r·F` over the muscles acting in that direction; zero force where a muscle has no
//!    equilibrium) is compared with the standard model's at every posture of a regular grid
//!    over the model's path-fit ranges (default 5°, 7125 postures; [`PostureSet::Curves`]
//!    compares one-joint curves instead, for the like-for-like comparison with the seed).
//!    Objective: `Σ_actions mean (T_variant − T_standard)²` [N² m²] over the six joint actions
//!    (those the split does not touch contribute exactly zero).
//! 4. **Constraints** (all linear in the NLP's variables `F_max L_opt`, `L_opt`, `L_slack`;
//!    [`TorqueFitProblem`]). Total muscle volume `Σ F_max L_opt / σ` equals the standard
//!    model's; box bounds on F_max, L_opt, L_slack ([`ParameterBounds`]); fibre-length limits
//!    ([`SplitOptions::fibre_length_range`], [`fibre_length_with_stretch`]) that bracket each
//!    fitted muscle's isometric fibre length on the grid (a partner's limits are widened to
//!    include its own standard values).
//! 5. **Solver.** Ipopt (limited-memory Hessian, 30 pairs) via [`crate::solver::solve`], with
//!    analytic gradients: the isometric force depends on the parameters through the
//!    fibre-length equilibrium, differentiated implicitly
//!    ([`crate::muscle::contraction::isometric_solution`]). The problem is not convex, so it
//!    is solved from [`SplitOptions::starts`] starts and the best converged one is kept.
//!
//! The best any replacement by uniarticular muscles can do on the grid is limited: the
//! variant's torque of the fitted group about joint j depends on θ_j alone, while the
//! standard model's depends on the other joint the biarticular muscle crosses too. The report
//! gives that floor per action ([`ActionFit::floor_rms_nm`]: the RMS of the standard group's
//! torque about its mean over the other joints).

mod write;

use crate::error::ModelError;
use crate::model::{Joint, Model, MuscleParams};
use crate::muscle::contraction::{isometric_fibre_length, isometric_solution};
use crate::nlp::NlpProblem;
use crate::solver::{IpoptOption, IpoptSettings, SolveStatus, SolverError};
use crate::strength::{JointStrength, joint_strength};
use crate::system::System;
use rayon::prelude::*;
use std::fmt::Write as _;

pub use write::{VariantTexts, variant_document};

/// The six joint actions, indexed `2·joint + (0 positive direction, 1 negative)`.
pub const ACTION_NAMES: [&str; 6] = [
    "hip flexion",
    "hip extension",
    "knee flexion",
    "knee extension",
    "ankle dorsiflexion",
    "ankle plantarflexion",
];

/// The seed's fit RMS per split muscle and joint action [N m] (Gidley 2016, list of figures,
/// Figs B.1–B.3). The RECT knee-extension value is blank in the text we have.
pub const SEED_RMS_NM: [(&str, &str, Option<f64>); 6] = [
    ("RECT", "hip flexion", Some(0.54)),
    ("RECT", "knee extension", None),
    ("HAMS", "hip extension", Some(9.16)),
    ("HAMS", "knee flexion", Some(4.40)),
    ("GAST", "knee flexion", Some(4.36)),
    ("GAST", "ankle plantarflexion", Some(3.56)),
];

pub use crate::strength::HOLD_POSTURE_DEG;

/// Action index of a torque `t` about joint `j` (t > 0: positive direction).
#[inline]
pub fn action_index(joint: usize, torque: f64) -> usize {
    2 * joint + if torque > 0.0 { 0 } else { 1 }
}

/// Errors of `split-model`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SplitError {
    #[error(
        "model {model:?} has no muscle {muscle:?} to split (its muscles: {available}); was it split already?"
    )]
    MissingMuscle {
        model: String,
        muscle: String,
        available: String,
    },
    #[error(
        "muscle {muscle} crosses {crosses} joint(s) ({joints}); split-model splits a muscle that crosses exactly two joints"
    )]
    NotBiarticular {
        muscle: String,
        crosses: usize,
        joints: String,
    },
    #[error(
        "the mean moment arm of {muscle} about the {joint} over the path-fit range is zero, so its action there is not defined"
    )]
    NoAction { muscle: String, joint: String },
    #[error("the split model would have two muscles named {0}")]
    NameClash(String),
    #[error("invalid split-model setting: {0}")]
    Settings(String),
    #[error("the split model does not load: {0}")]
    Model(#[from] ModelError),
    #[error("cannot edit the model file text: {0}")]
    Toml(String),
    #[error("{muscle} has no isometric equilibrium at the start values (MTU length {length:.4} m)")]
    NoEquilibrium { muscle: String, length: f64 },
    #[error(transparent)]
    Solver(#[from] SolverError),
}

/// Box bounds of the fitted parameters (physical units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterBounds {
    /// F_max [N].
    pub max_force: [f64; 2],
    /// L_opt [m].
    pub optimal_length: [f64; 2],
    /// L_slack [m].
    pub tendon_slack_length: [f64; 2],
}

impl Default for ParameterBounds {
    fn default() -> Self {
        ParameterBounds {
            max_force: [100.0, 10000.0],
            optimal_length: [0.02, 0.4],
            tendon_slack_length: [0.01, 0.6],
        }
    }
}

/// Settings of a split.
#[derive(Debug, Clone, PartialEq)]
pub struct SplitOptions {
    /// The biarticular muscle to split (e.g. `RECT`).
    pub muscle: String,
    /// `name` of the new model; default `<muscle>10` in lower case (e.g. `rect10`) when the
    /// input is the standard model, `<input>_<muscle>split` otherwise.
    pub name: Option<String>,
    /// Grid step over the path-fit ranges [deg].
    pub grid_step_deg: f64,
    /// Postures the relations are compared at (default: the whole grid, SPEC §4).
    pub postures: PostureSet,
    /// Fibre-length limits [lo, hi] in L_opt ([`fibre_length_with_stretch`]): at a fitted
    /// muscle's shortest MTU length on the grid, the fibre with the tendon at its F_max
    /// stretch is at least `lo`; at its longest, the fibre with a slack tendon at most `hi`.
    /// Default [0.4, 1.5]: the standard model's uniarticular GMAX, BFSH, VAST and TIBA lie
    /// within [0.46, 1.45] by these measures (the report lists every muscle), and the active
    /// force–length curve (width 0.8) vanishes at 0.2 and 1.8. A partner's limits are widened
    /// to include its own standard values.
    pub fibre_length_range: [f64; 2],
    pub bounds: ParameterBounds,
    /// Ipopt `tol`.
    pub tol: f64,
    pub max_iter: u32,
    /// Ipopt `print_level` (0 silent).
    pub print_level: i32,
    /// Number of starts of the fit (the first from [`start_values`], the others perturbed).
    pub starts: usize,
    /// Further Ipopt options, set after the built-in ones.
    pub ipopt_options: Vec<(String, IpoptOption)>,
}

impl SplitOptions {
    pub fn new(muscle: impl Into<String>) -> Self {
        SplitOptions {
            muscle: muscle.into(),
            name: None,
            grid_step_deg: 5.0,
            postures: PostureSet::Grid,
            fibre_length_range: [0.4, 1.5],
            bounds: ParameterBounds::default(),
            tol: 1e-9,
            max_iter: 3000,
            print_level: 0,
            starts: 8,
            ipopt_options: Vec::new(),
        }
    }

    fn validate(&self) -> Result<(), SplitError> {
        let bad = |s: String| Err(SplitError::Settings(s));
        if !(self.grid_step_deg.is_finite() && self.grid_step_deg >= 1.0) {
            return bad(format!(
                "the grid step must be at least 1 degree (got {})",
                self.grid_step_deg
            ));
        }
        let [lo, hi] = self.fibre_length_range;
        if !(lo.is_finite() && hi.is_finite() && 0.2 <= lo && lo < hi && hi <= 2.2) {
            return bad(format!(
                "the fibre-length range must satisfy 0.2 <= lo < hi <= 2.2 (got [{lo}, {hi}])"
            ));
        }
        let b = &self.bounds;
        for (what, r) in [
            ("F_max", b.max_force),
            ("L_opt", b.optimal_length),
            ("L_slack", b.tendon_slack_length),
        ] {
            if !(r[0].is_finite() && r[1].is_finite() && 0.0 < r[0] && r[0] < r[1]) {
                return bad(format!(
                    "bounds on {what} must satisfy 0 < lower < upper (got [{}, {}])",
                    r[0], r[1]
                ));
            }
        }
        if let Some(n) = &self.name
            && n.trim().is_empty()
        {
            return bad("the model name must not be empty".into());
        }
        Ok(())
    }
}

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

impl std::str::FromStr for PostureSet {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "grid" => Ok(PostureSet::Grid),
            "curves" => Ok(PostureSet::Curves),
            _ => Err(format!("unknown posture set {s:?} (grid or curves)")),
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

/// How a biarticular muscle is split.
#[derive(Debug, Clone, PartialEq)]
pub struct SplitPlan {
    /// The biarticular muscle removed.
    pub muscle: String,
    /// Its index in the input model's muscle list (the new muscles take its place).
    pub index: usize,
    /// Proximal and distal joint.
    pub joints: [Joint; 2],
    /// Its action about each joint ([`ACTION_NAMES`] index).
    pub actions: [usize; 2],
    /// Names of the new muscles (`<muscle>_<JOINT>`).
    pub new_names: [String; 2],
    /// Path constants a_P, a_D of the new muscles [m].
    pub a0: [f64; 2],
    /// The biarticular muscle's a0 [m].
    pub original_a0: f64,
    /// Old uniarticular muscles re-fitted, with the joint they cross (index into `joints`).
    pub partners: Vec<(String, usize)>,
    /// Remarks on the geometry (moment arms that change sign on the grid).
    pub notes: Vec<String>,
}

impl SplitPlan {
    /// Names of all fitted muscles: the two new ones, then the partners.
    pub fn fitted_names(&self) -> Vec<String> {
        let mut v = self.new_names.to_vec();
        v.extend(self.partners.iter().map(|(n, _)| n.clone()));
        v
    }
}

fn joint_polynomial_mean(coeffs: &[f64], axis: &[f64]) -> f64 {
    let p = crate::model::PathPolynomial {
        a0: 0.0,
        coefficients: [coeffs.to_vec(), vec![], vec![]],
    };
    axis.iter().map(|&t| p.length(&[t, 0.0, 0.0])).sum::<f64>() / axis.len() as f64
}

/// Moment arm of `m` about joint `j` at every axis value.
fn moment_arms_on_axis(m: &MuscleParams, j: usize, axis: &[f64]) -> Vec<f64> {
    axis.iter()
        .map(|&t| {
            let mut b = [0.0; 3];
            b[j] = t;
            m.path.evaluate(&b).moment_arm[j]
        })
        .collect()
}

/// Work out the split of `muscle` in `model` (see the module documentation).
pub fn plan(model: &Model, muscle: &str, grid: &PostureGrid) -> Result<SplitPlan, SplitError> {
    let index = model
        .muscle_index(muscle)
        .ok_or_else(|| SplitError::MissingMuscle {
            model: model.name.clone(),
            muscle: muscle.to_string(),
            available: model
                .muscles
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
    let mp = &model.muscles[index];
    let crossed: Vec<Joint> = Joint::ALL
        .iter()
        .copied()
        .filter(|j| mp.path.crosses(*j))
        .collect();
    if crossed.len() != 2 {
        return Err(SplitError::NotBiarticular {
            muscle: muscle.to_string(),
            crosses: crossed.len(),
            joints: crossed
                .iter()
                .map(|j| j.name())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let joints = [crossed[0], crossed[1]];
    let mut actions = [0; 2];
    let mut notes = Vec::new();
    for (s, j) in joints.iter().enumerate() {
        let axis = grid.axis(*j as usize);
        let arms = moment_arms_on_axis(mp, *j as usize, &axis);
        let mean = arms.iter().sum::<f64>() / arms.len() as f64;
        if mean == 0.0 {
            return Err(SplitError::NoAction {
                muscle: muscle.to_string(),
                joint: j.name().to_string(),
            });
        }
        actions[s] = action_index(*j as usize, mean);
        for k in 1..arms.len() {
            if (arms[k - 1] > 0.0) != (arms[k] > 0.0) {
                notes.push(format!(
                    "{muscle}'s {} moment arm changes sign between {:.0} and {:.0} deg ({:.4} to {:.4} m), so there it adds to {} (in the standard model and, through {}, in the variant)",
                    j.name(),
                    axis[k - 1].to_degrees(),
                    axis[k].to_degrees(),
                    arms[k - 1],
                    arms[k],
                    ACTION_NAMES[action_index(*j as usize, arms[k])],
                    format_args!("{}_{}", muscle, j.name().to_uppercase())
                ));
            }
        }
    }
    let new_names = joints.map(|j| format!("{}_{}", muscle, j.name().to_uppercase()));
    for n in &new_names {
        if model.muscle_index(n).is_some() {
            return Err(SplitError::NameClash(n.clone()));
        }
    }
    let means = joints
        .map(|j| joint_polynomial_mean(&mp.path.coefficients[j as usize], &grid.axis(j as usize)));
    let a_p = 0.5 * (mp.path.a0 + means[1] - means[0]);
    let a0 = [a_p, mp.path.a0 - a_p];
    let mut partners = Vec::new();
    for (i, other) in model.muscles.iter().enumerate() {
        if i == index {
            continue;
        }
        let crosses: Vec<Joint> = Joint::ALL
            .iter()
            .copied()
            .filter(|j| other.path.crosses(*j))
            .collect();
        if crosses.len() != 1 {
            continue;
        }
        if let Some(s) = joints.iter().position(|j| *j == crosses[0]) {
            let j = joints[s] as usize;
            let arms = moment_arms_on_axis(other, j, &grid.axis(j));
            let mean = arms.iter().sum::<f64>() / arms.len() as f64;
            if action_index(j, mean) == actions[s] {
                partners.push((other.name.clone(), s));
            }
        }
    }
    for (name, s) in &partners {
        let other = &model.muscles[model.muscle_index(name).expect("partner exists")];
        let j = joints[*s] as usize;
        let axis = grid.axis(j);
        let arms = moment_arms_on_axis(other, j, &axis);
        for k in 1..arms.len() {
            if (arms[k - 1] > 0.0) != (arms[k] > 0.0) {
                notes.push(format!(
                    "{name}'s {} moment arm changes sign between {:.0} and {:.0} deg ({:.4} to {:.4} m): it adds to {} there, which the fit therefore also matches",
                    joints[*s].name(),
                    axis[k - 1].to_degrees(),
                    axis[k].to_degrees(),
                    arms[k - 1],
                    arms[k],
                    ACTION_NAMES[action_index(j, arms[k])]
                ));
            }
        }
    }
    Ok(SplitPlan {
        muscle: muscle.to_string(),
        index,
        joints,
        actions,
        new_names,
        a0,
        original_a0: mp.path.a0,
        partners,
        notes,
    })
}

/// F_max [N], L_opt [m], L_slack [m] of one muscle.
pub type MuscleValues = [f64; 3];

/// The naive split of Herzog & Binding (1994) and Prilutsky et al. (1996), in
/// [`SplitPlan::fitted_names`] order: each new muscle gets the biarticular muscle's F_max and
/// half its L_opt and L_slack (this keeps the volume); the partners keep their values. Shown
/// in the report for contrast; it is not the fit's start (a new muscle sees its own joint's
/// whole excursion, which half the fibre may not be able to take up).
pub fn halved_values(model: &Model, plan: &SplitPlan) -> Vec<MuscleValues> {
    let m = &model.muscles[plan.index];
    let half = [
        m.max_force,
        0.5 * m.optimal_length,
        0.5 * m.tendon_slack_length,
    ];
    let mut v = vec![half, half];
    v.extend(partner_values(model, plan));
    v
}

fn partner_values(model: &Model, plan: &SplitPlan) -> Vec<MuscleValues> {
    plan.partners
        .iter()
        .map(|(name, _)| {
            let p = &model.muscles[model.muscle_index(name).expect("partner exists")];
            [p.max_force, p.optimal_length, p.tendon_slack_length]
        })
        .collect()
}

/// Largest fibre-length change the start values give a new muscle over its joint's range
/// (in L_opt, tendon stretch neglected).
pub const START_FIBRE_EXCURSION: f64 = 0.8;

/// Start values of the fit, in [`SplitPlan::fitted_names`] order. Each new muscle carries half
/// the biarticular muscle's volume; its L_opt is half the original's, or larger where its
/// joint's MTU excursion E on the grid needs it (`L_opt = max(L_opt,M / 2,
/// E / START_FIBRE_EXCURSION)`, F_max = half the volume / L_opt); L_slack puts the fibre at
/// optimal length, with the tendon at its F_max stretch, in the middle of the MTU length
/// range: `L_slack = (L_mid − L_opt)/(1 + ε_SE)`. The partners start from their own values.
pub fn start_values(model: &Model, plan: &SplitPlan, grid: &PostureGrid) -> Vec<MuscleValues> {
    let m = &model.muscles[plan.index];
    let mut v = Vec::new();
    for s in 0..2 {
        let j = plan.joints[s] as usize;
        let path = crate::model::PathPolynomial {
            a0: plan.a0[s],
            coefficients: [vec![], vec![], vec![]],
        };
        let mut path = path;
        path.coefficients[j] = m.path.coefficients[j].clone();
        let lengths: Vec<f64> = grid
            .axis(j)
            .iter()
            .map(|&t| {
                let mut b = [0.0; 3];
                b[j] = t;
                path.length(&b)
            })
            .collect();
        let (lo, hi) = lengths
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &l| {
                (a.min(l), b.max(l))
            });
        let l_opt = (0.5 * m.optimal_length).max((hi - lo) / START_FIBRE_EXCURSION);
        let f_max = 0.5 * m.max_force * m.optimal_length / l_opt;
        let l_slack = (0.5 * (lo + hi) - l_opt) / (1.0 + m.tendon_strain);
        v.push([f_max, l_opt, l_slack]);
    }
    v.extend(partner_values(model, plan));
    v
}

/// Fibre length along the tendon, in L_opt, of a muscle with MTU length `l` whose tendon is
/// stretched by `stretch` × its F_max stretch: `(L − L_slack (1 + stretch ε_SE)) / L_opt`
/// (= l̃ at zero pennation). With `stretch = 1` at the shortest MTU length it bounds the
/// isometric fibre length from below wherever F_SE ≤ F_max (l̃ ≤ 1); with `stretch = 0` at the
/// longest it bounds it from above (the tendon is never shorter than its slack length).
pub fn fibre_length_with_stretch(m: &MuscleParams, l: f64, stretch: f64) -> f64 {
    (l - m.tendon_slack_length * (1.0 + stretch * m.tendon_strain)) / m.optimal_length
}

/// The least-squares fit of the fitted muscles' (F_max, L_opt, L_slack) as an NLP.
///
/// Variables, 3 per fitted muscle and normalised by the start values: the volume-like
/// product `V = F_max L_opt` [N m], `L_opt` and `L_slack` (so F_max = V / L_opt). In these
/// variables every constraint is linear, which leaves the limited-memory Hessian only the
/// objective's curvature to learn:
///
/// - row 0: `Σ V / V_target − 1 = 0` (V_target: the standard model's Σ F_max L_opt over the
///   removed and the partner muscles, so the total volume is unchanged);
/// - per muscle, 4 rows: `F_min L_opt ≤ V ≤ F_max,hi L_opt` (the F_max bounds) and the
///   fibre-length limits `[lo, hi]` of [`fibre_length_with_stretch`]: at the muscle's
///   shortest MTU length on the grid with the tendon at its F_max stretch `≥ lo`, at the
///   longest with a slack tendon `≤ hi` (each linear in L_opt and L_slack).
///
/// Objective `Σ_actions (1/N) Σ_postures (T_variant − T_standard)²` [N² m²]; where a muscle has
/// no isometric equilibrium it contributes zero force, as in [`joint_strength`].
#[derive(Debug, Clone)]
pub struct TorqueFitProblem {
    templates: Vec<MuscleParams>,
    joints: Vec<usize>,
    lengths: Vec<Vec<f64>>,
    arms: Vec<Vec<f64>>,
    /// Shortest and longest MTU length of each fitted muscle on the grid [m].
    length_range: Vec<[f64; 2]>,
    posture_indices: Vec<[usize; 3]>,
    /// Per posture and action: −(standard torque of the removed + partner muscles), zero
    /// where the action is not compared.
    base: Vec<[f64; 6]>,
    mask: Vec<[bool; 6]>,
    /// Number of postures per action (0: not compared).
    action_counts: [usize; 6],
    start: Vec<MuscleValues>,
    bounds: ParameterBounds,
    /// Fibre-length limits [lo, hi] per fitted muscle.
    limits: Vec<[f64; 2]>,
    volume_target: f64,
    /// Initial point of the NLP (default: the start values, all ones).
    initial: Option<Vec<f64>>,
    cache: Option<(Vec<f64>, FitEvaluation)>,
}

/// Objective of the fit problem at physical parameters, with its gradient.
#[derive(Debug, Clone, PartialEq)]
pub struct FitEvaluation {
    pub objective: f64,
    /// ∂objective/∂(F_max, L_opt, L_slack) per muscle.
    pub gradient: Vec<f64>,
    /// Per action: RMS of the torque error over the grid [N m].
    pub rms: [f64; 6],
}

impl TorqueFitProblem {
    /// `variant`: the split model (the fitted muscles' geometry and shared properties are
    /// taken from it); `standard`: the model whose strength is matched; `fitted`: names of the
    /// fitted muscles in `variant` (all uniarticular); `replaced`: names of the standard
    /// muscles they replace; `start`: start values; `limits`: fibre-length limits per muscle.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        standard: &Model,
        variant: &Model,
        grid: &PostureGrid,
        fitted: &[String],
        replaced: &[String],
        start: &[MuscleValues],
        bounds: &ParameterBounds,
        limits: &[[f64; 2]],
    ) -> Result<TorqueFitProblem, SplitError> {
        let mut templates = Vec::new();
        let mut joints = Vec::new();
        let mut lengths = Vec::new();
        let mut arms = Vec::new();
        let mut length_range = Vec::new();
        for name in fitted {
            let m = variant.muscles[variant
                .muscle_index(name)
                .ok_or_else(|| SplitError::Settings(format!("no muscle {name} in the variant")))?]
            .clone();
            let crossed: Vec<Joint> = Joint::ALL
                .iter()
                .copied()
                .filter(|j| m.path.crosses(*j))
                .collect();
            if crossed.len() != 1 {
                return Err(SplitError::Settings(format!(
                    "fitted muscle {name} must be uniarticular"
                )));
            }
            let j = crossed[0] as usize;
            let mut ls = Vec::new();
            let mut rs = Vec::new();
            for &t in &grid.axis(j) {
                let mut b = [0.0; 3];
                b[j] = t;
                let pv = m.path.evaluate(&b);
                ls.push(pv.length);
                rs.push(pv.moment_arm[j]);
            }
            length_range.push(ls.iter().fold([f64::INFINITY, f64::NEG_INFINITY], |r, &l| {
                [r[0].min(l), r[1].max(l)]
            }));
            templates.push(m);
            joints.push(j);
            lengths.push(ls);
            arms.push(rs);
        }
        if start.len() != templates.len() || limits.len() != templates.len() {
            return Err(SplitError::Settings("one start value triple and one fibre-length limit pair per fitted muscle are needed".into()));
        }
        let group: Vec<MuscleParams> = replaced
            .iter()
            .map(|n| {
                standard
                    .muscle_index(n)
                    .map(|i| standard.muscles[i].clone())
                    .ok_or_else(|| {
                        SplitError::Settings(format!("no muscle {n} in the standard model"))
                    })
            })
            .collect::<Result<_, _>>()?;
        let posture_indices: Vec<[usize; 3]> = (0..grid.len()).map(|i| grid.indices(i)).collect();
        let base: Vec<[f64; 6]> = (0..grid.len())
            .into_par_iter()
            .map(|i| {
                let beta = grid.posture(i);
                let mut e = [0.0; 6];
                for m in &group {
                    for (j, &tj) in muscle_torques(m, &beta).iter().enumerate() {
                        if tj != 0.0 {
                            e[action_index(j, tj)] -= tj;
                        }
                    }
                }
                e
            })
            .collect();
        let volume_target: f64 = group.iter().map(|m| m.max_force * m.optimal_length).sum();
        for s in start {
            for (k, r) in [
                bounds.max_force,
                bounds.optimal_length,
                bounds.tendon_slack_length,
            ]
            .iter()
            .enumerate()
            {
                if !(r[0] <= s[k] && s[k] <= r[1]) {
                    return Err(SplitError::Settings(format!(
                        "start value {} outside its bounds [{}, {}]",
                        s[k], r[0], r[1]
                    )));
                }
            }
        }
        Ok(TorqueFitProblem {
            templates,
            joints,
            lengths,
            arms,
            length_range,
            posture_indices,
            base,
            mask: grid.mask.clone(),
            action_counts: [0, 1, 2, 3, 4, 5].map(|a| grid.action_count(a)),
            start: start.to_vec(),
            bounds: *bounds,
            limits: limits.to_vec(),
            volume_target,
            initial: None,
            cache: None,
        })
    }

    /// Number of fitted muscles.
    pub fn muscles(&self) -> usize {
        self.templates.len()
    }

    /// Target of Σ F_max L_opt over the fitted muscles [N m].
    pub fn volume_target(&self) -> f64 {
        self.volume_target
    }

    fn muscle_with(&self, m: usize, p: &[f64]) -> MuscleParams {
        let mut mp = self.templates[m].clone();
        mp.max_force = p[0];
        mp.optimal_length = p[1];
        mp.tendon_slack_length = p[2];
        mp
    }

    /// Physical parameters (F_max, L_opt, L_slack per muscle) from the NLP variables.
    pub fn physical(&self, x: &[f64]) -> Vec<f64> {
        let mut p = Vec::with_capacity(x.len());
        for (m, s) in self.start.iter().enumerate() {
            let v = x[3 * m] * s[0] * s[1];
            let l_opt = x[3 * m + 1] * s[1];
            p.extend_from_slice(&[v / l_opt, l_opt, x[3 * m + 2] * s[2]]);
        }
        p
    }

    /// NLP variables from physical parameters.
    pub fn variables(&self, p: &[f64]) -> Vec<f64> {
        let mut x = Vec::with_capacity(p.len());
        for (m, s) in self.start.iter().enumerate() {
            x.extend_from_slice(&[
                p[3 * m] * p[3 * m + 1] / (s[0] * s[1]),
                p[3 * m + 1] / s[1],
                p[3 * m + 2] / s[2],
            ]);
        }
        x
    }

    /// Fibre-length values the limits apply to, per muscle: (with F_max stretch at the
    /// shortest MTU length, slack at the longest).
    pub fn fibre_limit_values(&self, p: &[f64]) -> Vec<[f64; 2]> {
        (0..self.templates.len())
            .map(|m| {
                let mp = self.muscle_with(m, &p[3 * m..3 * m + 3]);
                [
                    fibre_length_with_stretch(&mp, self.length_range[m][0], 1.0),
                    fibre_length_with_stretch(&mp, self.length_range[m][1], 0.0),
                ]
            })
            .collect()
    }

    /// Set the NLP's initial point (normalised variables; `None`: the start values).
    pub fn set_initial_point(&mut self, x: Option<Vec<f64>>) {
        self.initial = x;
    }

    /// Fibre-length limits [lo, hi] per muscle.
    pub fn limits(&self) -> &[[f64; 2]] {
        &self.limits
    }

    /// Objective and its gradient at physical parameters `p` (F_max, L_opt, L_slack per muscle).
    pub fn evaluate(&self, p: &[f64]) -> FitEvaluation {
        let nm = self.templates.len();
        let mut torque = Vec::with_capacity(nm);
        let mut d_torque = Vec::with_capacity(nm);
        for m in 0..nm {
            let mp = self.muscle_with(m, &p[3 * m..3 * m + 3]);
            let (mut t, mut dt) = (Vec::new(), Vec::new());
            for (k, &len) in self.lengths[m].iter().enumerate() {
                let r = self.arms[m][k];
                match isometric_solution(&mp, 1.0, len) {
                    Some(s) => {
                        t.push(r * s.tendon_force);
                        dt.push([
                            r * s.d_tendon_force[0],
                            r * s.d_tendon_force[1],
                            r * s.d_tendon_force[2],
                        ]);
                    }
                    None => {
                        t.push(0.0);
                        dt.push([0.0; 3]);
                    }
                }
            }
            torque.push(t);
            d_torque.push(dt);
        }
        let mut sums: Vec<Vec<f64>> = self.lengths.iter().map(|l| vec![0.0; l.len()]).collect();
        let mut sq = [0.0; 6];
        for (i, idx) in self.posture_indices.iter().enumerate() {
            let mut e = self.base[i];
            let mask = &self.mask[i];
            for m in 0..nm {
                let k = idx[self.joints[m]];
                if self.arms[m][k] != 0.0 {
                    e[action_index(self.joints[m], self.arms[m][k])] += torque[m][k];
                }
            }
            for a in 0..6 {
                if mask[a] {
                    sq[a] += e[a] * e[a];
                }
            }
            for m in 0..nm {
                let k = idx[self.joints[m]];
                if self.arms[m][k] != 0.0 {
                    let a = action_index(self.joints[m], self.arms[m][k]);
                    if mask[a] {
                        sums[m][k] += e[a];
                    }
                }
            }
        }
        let weight = self
            .action_counts
            .map(|c| if c > 0 { 1.0 / c as f64 } else { 0.0 });
        let objective = (0..6).map(|a| sq[a] * weight[a]).sum::<f64>();
        let mut gradient = vec![0.0; 3 * nm];
        for m in 0..nm {
            for (k, s) in sums[m].iter().enumerate() {
                let r = self.arms[m][k];
                if r == 0.0 {
                    continue;
                }
                let w = weight[action_index(self.joints[m], r)];
                for q in 0..3 {
                    gradient[3 * m + q] += 2.0 * w * s * d_torque[m][k][q];
                }
            }
        }
        FitEvaluation {
            objective,
            gradient,
            rms: [0, 1, 2, 3, 4, 5].map(|a| (sq[a] * weight[a]).sqrt()),
        }
    }

    fn cached(&mut self, x: &[f64]) -> FitEvaluation {
        if let Some((cx, ev)) = &self.cache
            && cx.as_slice() == x
        {
            return ev.clone();
        }
        let ev = self.evaluate(&self.physical(x));
        self.cache = Some((x.to_vec(), ev.clone()));
        ev
    }

    /// The constant constraint Jacobian, in the order of the structure.
    fn jacobian_constant(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for s in &self.start {
            v.push(s[0] * s[1] / self.volume_target);
        }
        for (m, s) in self.start.iter().enumerate() {
            let eps = self.templates[m].tendon_strain;
            let [lo, hi] = self.limits[m];
            // (V − F_min L_opt)/V0, (V − F_hi L_opt)/V0 over (x_V, x_Lopt).
            v.extend_from_slice(&[1.0, -self.bounds.max_force[0] / s[0]]);
            v.extend_from_slice(&[1.0, -self.bounds.max_force[1] / s[0]]);
            // (L_min − L_slack (1 + ε) − lo L_opt)/L_opt0 and (L_max − L_slack − hi L_opt)/L_opt0.
            v.extend_from_slice(&[-lo, -(1.0 + eps) * s[2] / s[1]]);
            v.extend_from_slice(&[-hi, -s[2] / s[1]]);
        }
        v
    }
}

impl NlpProblem for TorqueFitProblem {
    fn num_variables(&self) -> usize {
        3 * self.templates.len()
    }

    fn num_constraints(&self) -> usize {
        1 + 4 * self.templates.len()
    }

    fn bounds(
        &self,
        x_lower: &mut [f64],
        x_upper: &mut [f64],
        g_lower: &mut [f64],
        g_upper: &mut [f64],
    ) {
        let b = &self.bounds;
        for (m, s) in self.start.iter().enumerate() {
            // V itself: the product of the F_max and L_opt bounds (the F_max bounds proper are
            // the linear rows below).
            x_lower[3 * m] = b.max_force[0] * b.optimal_length[0] / (s[0] * s[1]);
            x_upper[3 * m] = b.max_force[1] * b.optimal_length[1] / (s[0] * s[1]);
            x_lower[3 * m + 1] = b.optimal_length[0] / s[1];
            x_upper[3 * m + 1] = b.optimal_length[1] / s[1];
            x_lower[3 * m + 2] = b.tendon_slack_length[0] / s[2];
            x_upper[3 * m + 2] = b.tendon_slack_length[1] / s[2];
        }
        g_lower[0] = 0.0;
        g_upper[0] = 0.0;
        for m in 0..self.templates.len() {
            let r = 1 + 4 * m;
            g_lower[r] = 0.0;
            g_upper[r + 1] = 0.0;
            g_lower[r + 2] = 0.0;
            g_upper[r + 3] = 0.0;
        }
    }

    fn initial_point(&self, x: &mut [f64]) {
        match &self.initial {
            Some(x0) => x.copy_from_slice(x0),
            None => x.fill(1.0),
        }
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let nm = self.templates.len();
        let mut s: Vec<(usize, usize)> = (0..nm).map(|m| (0, 3 * m)).collect();
        for m in 0..nm {
            let r = 1 + 4 * m;
            s.extend_from_slice(&[
                (r, 3 * m),
                (r, 3 * m + 1),
                (r + 1, 3 * m),
                (r + 1, 3 * m + 1),
            ]);
            s.extend_from_slice(&[
                (r + 2, 3 * m + 1),
                (r + 2, 3 * m + 2),
                (r + 3, 3 * m + 1),
                (r + 3, 3 * m + 2),
            ]);
        }
        s
    }

    fn objective(&mut self, x: &[f64], _new_x: bool) -> Option<f64> {
        Some(self.cached(x).objective)
    }

    fn objective_gradient(&mut self, x: &[f64], _new_x: bool, grad: &mut [f64]) -> bool {
        let e = self.cached(x);
        let p = self.physical(x);
        for (m, s) in self.start.iter().enumerate() {
            let (g_f, g_l, g_s) = (
                e.gradient[3 * m],
                e.gradient[3 * m + 1],
                e.gradient[3 * m + 2],
            );
            let (f, l) = (p[3 * m], p[3 * m + 1]);
            // F_max = V / L_opt: ∂/∂V = ∂/∂F_max / L_opt; ∂/∂L_opt|_V = ∂/∂L_opt − ∂/∂F_max F_max / L_opt.
            grad[3 * m] = g_f / l * s[0] * s[1];
            grad[3 * m + 1] = (g_l - g_f * f / l) * s[1];
            grad[3 * m + 2] = g_s * s[2];
        }
        true
    }

    fn constraints(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        let p = self.physical(x);
        g[0] = (0..self.templates.len())
            .map(|m| p[3 * m] * p[3 * m + 1])
            .sum::<f64>()
            / self.volume_target
            - 1.0;
        for (m, s) in self.start.iter().enumerate() {
            let (v, l_opt, l_slack) = (p[3 * m] * p[3 * m + 1], p[3 * m + 1], p[3 * m + 2]);
            let v0 = s[0] * s[1];
            let eps = self.templates[m].tendon_strain;
            let [lo, hi] = self.limits[m];
            let r = 1 + 4 * m;
            g[r] = (v - self.bounds.max_force[0] * l_opt) / v0;
            g[r + 1] = (v - self.bounds.max_force[1] * l_opt) / v0;
            g[r + 2] = (self.length_range[m][0] - l_slack * (1.0 + eps) - lo * l_opt) / s[1];
            g[r + 3] = (self.length_range[m][1] - l_slack - hi * l_opt) / s[1];
        }
        true
    }

    fn jacobian_values(&mut self, _x: &[f64], _new_x: bool, values: &mut [f64]) -> bool {
        values.copy_from_slice(&self.jacobian_constant());
        true
    }
}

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

/// One fitted muscle: start and fitted values, and its fibre-length range on the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedMuscle {
    pub name: String,
    pub start: MuscleValues,
    pub fitted: MuscleValues,
    /// Which bounds are active at the solution, per parameter: -1 lower, 1 upper, 0 neither.
    pub at_bound: [i8; 3],
    /// Fibre-length limits [lo, hi] the fit imposed.
    pub limits: [f64; 2],
    /// Fibre lengths of the fitted muscle on the grid.
    pub fibre: FibreStats,
}

/// One start of the multi-start fit.
#[derive(Debug, Clone, PartialEq)]
pub struct StartRun {
    pub status: SolveStatus,
    pub iterations: usize,
    pub objective: f64,
    pub seconds: f64,
}

fn lcg_unit(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

/// Everything a split produced.
#[derive(Debug, Clone)]
pub struct SplitOutcome {
    pub plan: SplitPlan,
    pub options: SplitOptions,
    pub grid: PostureGrid,
    /// Name and origin of the input model.
    pub standard_name: String,
    pub standard_origin: String,
    /// The new model file's text (loads with [`Model::from_toml_str`]).
    pub model_text: String,
    /// The new model, loaded from `model_text`.
    pub model: Model,
    pub fitted: Vec<FittedMuscle>,
    /// Status and iterations of the best start's solve.
    pub status: SolveStatus,
    pub iterations: usize,
    /// Total solve time over all starts [s].
    pub solve_seconds: f64,
    /// Every start's solve, and which one was kept (the lowest objective among the converged).
    pub runs: Vec<StartRun>,
    pub best_start: usize,
    /// Objective at the start and at the solution [N² m²].
    pub start_objective: f64,
    pub objective: f64,
    /// Fit of the model as written, from [`compare_strength`].
    pub fit: Vec<ActionFit>,
    /// The same for the fit's start values ([`start_values`]).
    pub start_fit: Vec<ActionFit>,
    /// The same for the naive split ([`halved_values`]).
    pub halved_fit: Vec<ActionFit>,
    /// The naive split's values.
    pub halved: Vec<MuscleValues>,
    /// Total muscle volume per leg [m³]: standard, variant.
    pub volume: [f64; 2],
    /// Fibre lengths of the standard model's muscles on the grid.
    pub standard_fibre: Vec<(String, FibreStats)>,
}

impl SplitOutcome {
    pub fn converged(&self) -> bool {
        self.status.is_success()
    }
    /// Fit of an action by name.
    pub fn action(&self, name: &str) -> Option<&ActionFit> {
        self.fit.iter().find(|a| a.action == name)
    }
}

/// Total muscle volume per leg Σ F_max L_opt / σ [m³].
pub fn total_volume(model: &Model) -> f64 {
    model.muscles.iter().map(|m| m.volume).sum()
}

/// Default name of the variant.
pub fn default_name(standard: &Model, muscle: &str) -> String {
    if standard.name == "standard" {
        format!("{}10", muscle.to_lowercase())
    } else {
        format!("{}_{}split", standard.name, muscle.to_lowercase())
    }
}

/// Split `options.muscle` of `standard` (loaded from `standard_text`, named `origin` in the
/// provenance) and fit the new model. `command` is the command line recorded in the file.
pub fn split_model(
    standard: &Model,
    standard_text: &str,
    origin: &str,
    command: &str,
    options: &SplitOptions,
) -> Result<SplitOutcome, SplitError> {
    options.validate()?;
    let grid = PostureGrid::new(standard, options.grid_step_deg, options.postures);
    let plan = plan(standard, &options.muscle, &grid)?;
    let name = options
        .name
        .clone()
        .unwrap_or_else(|| default_name(standard, &options.muscle));
    let fitted_names = plan.fitted_names();
    let mut replaced = vec![plan.muscle.clone()];
    replaced.extend(plan.partners.iter().map(|(n, _)| n.clone()));
    let start = start_values(standard, &plan, &grid);
    let halved = halved_values(standard, &plan);

    // The unfitted variant: geometry of the split, start values.
    let texts = write::VariantTexts::start(&plan, &name, origin, command);
    let start_text = variant_document(standard_text, &plan, &start, &texts)?;
    let start_model = Model::from_toml_str(&start_text, "split-model start variant")?;

    // Fibre-length limits: the options' range for the new muscles; for a partner, widened to
    // include its own standard values (never stricter than the standard model is with it).
    let [lo, hi] = options.fibre_length_range;
    let limits: Vec<[f64; 2]> = fitted_names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            if i < 2 {
                [lo, hi]
            } else {
                let st = fibre_stats(
                    &standard.muscles[standard.muscle_index(n).expect("partner in the standard")],
                    &grid,
                );
                [lo.min(st.limit_values[0]), hi.max(st.limit_values[1])]
            }
        })
        .collect();
    let mut problem = TorqueFitProblem::new(
        standard,
        &start_model,
        &grid,
        &fitted_names,
        &replaced,
        &start,
        &options.bounds,
        &limits,
    )?;
    let start_eval = problem.evaluate(&start.concat());
    let settings = IpoptSettings {
        tol: options.tol,
        constr_viol_tol: 1e-10,
        max_iter: options.max_iter,
        print_level: options.print_level,
        // The default history of 6 pairs stalls on this problem (restoration failures near
        // the optimum); 30 converges in well under 100 iterations.
        extra_options: [
            vec![(
                "limited_memory_max_history".to_string(),
                IpoptOption::Int(30),
            )],
            options.ipopt_options.clone(),
        ]
        .concat(),
        ..IpoptSettings::default()
    };
    // Several starts (the problem is not convex): the start values, then deterministic
    // perturbations of every variable by a factor in [e^-0.3, e^0.3], kept inside the bounds.
    let n = problem.num_variables();
    let (mut xl, mut xu) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
    let (mut gl, mut gu) = (
        vec![f64::NEG_INFINITY; problem.num_constraints()],
        vec![f64::INFINITY; problem.num_constraints()],
    );
    problem.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let mut rng = 0x5eed_u64;
    let mut runs = Vec::new();
    let mut best: Option<(crate::solver::SolveReport, usize)> = None;
    for k in 0..options.starts.max(1) {
        let x0: Vec<f64> = (0..n)
            .map(|i| {
                if k == 0 {
                    1.0
                } else {
                    let u = lcg_unit(&mut rng);
                    (0.3 * (2.0 * u - 1.0))
                        .exp()
                        .clamp(xl[i] * 1.001, xu[i] / 1.001)
                }
            })
            .collect();
        problem.set_initial_point(Some(x0));
        let report = crate::solver::solve(&mut problem, &settings, None)?;
        runs.push(StartRun {
            status: report.status,
            iterations: report.iterations,
            objective: report.objective,
            seconds: report.wall_seconds,
        });
        let better = match &best {
            None => true,
            Some((b, _)) => {
                (report.is_success() && !b.is_success())
                    || (report.is_success() == b.is_success() && report.objective < b.objective)
            }
        };
        if better {
            best = Some((report, k));
        }
    }
    let (report, best_start) = best.expect("at least one start");
    let p = problem.physical(&report.x);
    let end_eval = problem.evaluate(&p);
    let values: Vec<MuscleValues> = p.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();

    // The model as written, with its provenance; everything reported below is computed from it.
    let fit_rms = end_eval.rms;
    let texts = write::VariantTexts::fitted(
        &plan,
        &name,
        origin,
        command,
        options.grid_step_deg,
        &grid.describe(),
        &fit_rms,
        report.status,
    );
    let model_text = variant_document(standard_text, &plan, &values, &texts)?;
    let model = Model::from_toml_str(&model_text, &format!("split-model output {name}"))?;

    let std_sys = System::new(standard.clone());
    let var_sys = System::new(model.clone());
    let fit = compare_strength(&std_sys, &var_sys, &grid, &replaced);
    let halved_text = variant_document(
        standard_text,
        &plan,
        &halved,
        &write::VariantTexts::start(&plan, &name, origin, command),
    )?;
    let halved_model = Model::from_toml_str(&halved_text, "split-model halved variant")?;
    let halved_fit = compare_strength(&std_sys, &System::new(halved_model), &grid, &replaced);
    let start_fit = compare_strength(
        &std_sys,
        &System::new(start_model.clone()),
        &grid,
        &replaced,
    );
    let bounds = [
        options.bounds.max_force,
        options.bounds.optimal_length,
        options.bounds.tendon_slack_length,
    ];
    let fitted = fitted_names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let mp = &model.muscles[model.muscle_index(n).expect("fitted muscle in the output")];
            let v = [mp.max_force, mp.optimal_length, mp.tendon_slack_length];
            let at_bound = [0, 1, 2].map(|q| {
                let tol = 1e-6 * bounds[q][1];
                if v[q] <= bounds[q][0] + tol {
                    -1
                } else if v[q] >= bounds[q][1] - tol {
                    1
                } else {
                    0
                }
            });
            FittedMuscle {
                name: n.clone(),
                start: start[i],
                fitted: v,
                at_bound,
                limits: limits[i],
                fibre: fibre_stats(mp, &grid),
            }
        })
        .collect();
    let standard_fibre = standard
        .muscles
        .iter()
        .map(|m| (m.name.clone(), fibre_stats(m, &grid)))
        .collect();
    Ok(SplitOutcome {
        plan,
        options: options.clone(),
        grid,
        standard_name: standard.name.clone(),
        standard_origin: origin.to_string(),
        model_text,
        volume: [total_volume(standard), total_volume(&model)],
        model,
        fitted,
        status: report.status,
        iterations: report.iterations,
        solve_seconds: runs.iter().map(|r| r.seconds).sum(),
        runs,
        best_start,
        start_objective: start_eval.objective,
        objective: end_eval.objective,
        fit,
        start_fit,
        halved_fit,
        halved,
        standard_fibre,
    })
}

/// Names of the standard muscles a split replaces or re-fits (the removed one and the partners).
pub fn replaced_group(plan: &SplitPlan) -> Vec<String> {
    let mut v = vec![plan.muscle.clone()];
    v.extend(plan.partners.iter().map(|(n, _)| n.clone()));
    v
}

/// Report section comparing with the seed like for like: `curves` is the same split fitted to
/// the one-joint curves only ([`PostureSet::Curves`]), `curves_on_grid` that fit evaluated on
/// `grid`'s postures.
pub fn render_curves_comparison(
    grid: &SplitOutcome,
    curves: &SplitOutcome,
    curves_on_grid: &[ActionFit],
) -> String {
    let mut s = String::new();
    let p = &grid.plan;
    let _ = writeln!(
        s,
        "\n## Like for like with the seed: a fit to single torque–angle curves\n"
    );
    let _ = writeln!(
        s,
        "The seed gives one RMS per torque–angle curve (Figs B.1–B.3); its grid and held postures are not in the text we have. On the grid above no replacement of {} by uniarticular muscles can get below the floor column, because the standard model's torque depends on the other joint {} crosses. For a like-for-like number the same split was fitted again (same constraints and starts; not written as a model) to {}. Its status: {} (objective {:.6} N² m²).\n",
        p.muscle,
        p.muscle,
        curves.grid.describe(),
        curves.status.ipopt_name(),
        curves.objective
    );
    let _ = writeln!(
        s,
        "| joint action | curve fit: RMS on its curve [N m] | seed RMS [N m] | grid fit (this model): RMS on the same curve [N m] | curve fit: RMS on the grid [N m] | grid fit: RMS on the grid [N m] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for ((c, g), cg) in curves.fit.iter().zip(&grid.fit).zip(curves_on_grid) {
        if !(c.affected || g.affected) {
            continue;
        }
        let seed = SEED_RMS_NM
            .iter()
            .find(|(m, act, _)| *m == p.muscle && *act == c.action)
            .map(|(_, _, v)| match v {
                Some(v) => format!("{v:.2}"),
                None => "not stated".into(),
            });
        let _ = writeln!(
            s,
            "| {} | {:.3} | {} | {:.3} | {:.3} | {:.3} |",
            c.action,
            c.rms_nm,
            seed.unwrap_or_else(|| "–".into()),
            g.hold_curve_rms_nm,
            cg.rms_nm,
            g.rms_nm
        );
    }
    let _ = writeln!(s, "\nCurve-fit parameters (not used):\n");
    for f in &curves.fitted {
        let _ = writeln!(
            s,
            "- {}: F_max {:.1} N, L_opt {:.4} m, L_slack {:.4} m",
            f.name, f.fitted[0], f.fitted[1], f.fitted[2]
        );
    }
    s
}

fn fibre_text(f: &FibreStats) -> String {
    let mut t = format!("{:.3} .. {:.3}", f.equilibrium[0], f.equilibrium[1]);
    if f.no_equilibrium > 0 {
        t.push_str(&format!(
            " (no equilibrium, zero force, at {} grid postures)",
            f.no_equilibrium
        ));
    }
    t
}

/// The fit report (Markdown). `check_model`: the output of `pedalopt check-model` on the new
/// file, appended when given.
pub fn render_report(o: &SplitOutcome, command: &str, check_model: Option<&str>) -> String {
    let mut s = String::new();
    let p = &o.plan;
    let _ = writeln!(
        s,
        "# {}: {} split into {} + {}\n",
        o.model.name, p.muscle, p.new_names[0], p.new_names[1]
    );
    let _ = writeln!(
        s,
        "Generated by `{command}` ({}). Input model `{}` ({}).\n",
        crate::io::result_dir::tool_version(),
        o.standard_name,
        o.standard_origin
    );
    let _ = writeln!(s, "## Method\n");
    let _ = writeln!(
        s,
        "- Path: {} keeps {}'s {} coefficients and {} its {} coefficients; their constants a0 = {:.6} m and {:.6} m (sum = {}'s a0 = {:.6} m) are the least-squares choice making each new MTU length half of {}'s over the grid, so the two lengths add up to {}'s at every posture.",
        p.new_names[0],
        p.muscle,
        p.joints[0].name(),
        p.new_names[1],
        p.joints[1].name(),
        p.a0[0],
        p.a0[1],
        p.muscle,
        p.original_a0,
        p.muscle,
        p.muscle
    );
    let partners: Vec<String> = p
        .partners
        .iter()
        .map(|(n, s)| format!("{n} ({})", ACTION_NAMES[p.actions[*s]]))
        .collect();
    let _ = writeln!(
        s,
        "- Fitted: F_max, L_opt, L_slack of {}, {} and of the old uniarticular muscles acting like {} about the same joints: {}.",
        p.new_names[0],
        p.new_names[1],
        p.muscle,
        if partners.is_empty() {
            "none".to_string()
        } else {
            partners.join(", ")
        }
    );
    let _ = writeln!(
        s,
        "- Objective: Σ over the six joint actions of the mean squared difference between this model's and `{}`'s isometric strength at full activation (`strength::joint_strength`: per joint and direction the sum of r·F over the muscles acting in that direction), over {}.",
        o.standard_name,
        o.grid.describe()
    );
    for n in &p.notes {
        let _ = writeln!(s, "- Geometry note: {n}.");
    }
    let b = &o.options.bounds;
    let _ = writeln!(
        s,
        "- Constraints: total muscle volume Σ F_max L_opt / σ equal to `{}`'s; F_max ∈ [{}, {}] N, L_opt ∈ [{}, {}] m, L_slack ∈ [{}, {}] m; fibre-length limits [lo, hi] (table below; [{}, {}] for the new muscles, widened to a partner's own standard values where those lie outside): at a muscle's shortest MTU length on the grid the fibre with the tendon at its F_max stretch, (L − L_slack (1 + ε)) / L_opt ≥ lo; at its longest the fibre with a slack tendon, (L − L_slack) / L_opt ≤ hi. They bracket the isometric fibre length (l̃ ≥ lo wherever F ≤ F_max, l̃ ≤ hi always) and are linear in the parameters.",
        o.standard_name,
        b.max_force[0],
        b.max_force[1],
        b.optimal_length[0],
        b.optimal_length[1],
        b.tendon_slack_length[0],
        b.tendon_slack_length[1],
        o.options.fibre_length_range[0],
        o.options.fibre_length_range[1]
    );
    let _ = writeln!(
        s,
        "- Solver: Ipopt (limited-memory Hessian with 30 pairs, tol {:e}), analytic gradients (implicit differentiation of the isometric equilibrium), {} starts (the start values of `split::start_values`, then perturbations by factors within e^±0.3). Kept: start {} with status **{}** after {} iterations; objective {:.4} N² m² at the start values → {:.6} N² m². All starts ({:.1} s in total):\n",
        o.options.tol,
        o.runs.len(),
        o.best_start,
        o.status.ipopt_name(),
        o.iterations,
        o.start_objective,
        o.objective,
        o.solve_seconds
    );
    for (k, r) in o.runs.iter().enumerate() {
        let _ = writeln!(
            s,
            "  - start {k}: {} after {} iterations, objective {:.6} N² m²",
            r.status.ipopt_name(),
            r.iterations,
            r.objective
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "## Torque fit (model as written, re-evaluated with `joint_strength` on both models)\n"
    );
    let _ = writeln!(
        s,
        "| joint action | RMS [N m] | seed RMS [N m] | max abs [N m] (at hip, knee, ankle deg) | floor RMS [N m] | start RMS [N m] | naive halving RMS [N m] | one-joint curve RMS [N m] | standard RMS size [N m] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for ((a, st), hv) in o.fit.iter().zip(&o.start_fit).zip(&o.halved_fit) {
        let seed = SEED_RMS_NM
            .iter()
            .find(|(m, act, _)| *m == p.muscle && *act == a.action)
            .map(|(_, _, v)| match v {
                Some(v) => format!("{v:.2}"),
                None => "not stated".into(),
            });
        let _ = writeln!(
            s,
            "| {}{} | {:.3} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} |",
            a.action,
            if a.affected { "" } else { " (untouched)" },
            a.rms_nm,
            seed.unwrap_or_else(|| "–".into()),
            if a.max_abs_nm > 0.0 {
                format!(
                    "{:.2} ({:.0}, {:.0}, {:.0})",
                    a.max_abs_nm, a.max_at_deg[0], a.max_at_deg[1], a.max_at_deg[2]
                )
            } else {
                "0".into()
            },
            a.floor_rms_nm,
            st.rms_nm,
            hv.rms_nm,
            a.hold_curve_rms_nm,
            a.standard_rms_nm
        );
    }
    let _ = writeln!(
        s,
        "\nfloor = the lowest RMS any replacement of {} by muscles crossing one joint can reach on these postures (the standard group's torque minus its mean over the postures with the same angle of the action's joint); start = the fit's start values; naive halving = {}'s F_max with half its L_opt and L_slack in both new muscles, partners unchanged (zero force where the fibre cannot reach equilibrium); one-joint curve = along the action's joint with the others at hip {}, knee {}, ankle {} deg (as `pedalopt torque-angle` draws them); standard RMS size = RMS of the standard model's strength in that action.\n",
        p.muscle, p.muscle, HOLD_POSTURE_DEG[0], HOLD_POSTURE_DEG[1], HOLD_POSTURE_DEG[2]
    );
    let dv = o.volume[1] - o.volume[0];
    let _ = writeln!(
        s,
        "Total muscle volume per leg: `{}` {:.3} cm³, `{}` {:.3} cm³, difference {:+.2e} cm³ ({:+.1e} relative).\n",
        o.standard_name,
        o.volume[0] * 1e6,
        o.model.name,
        o.volume[1] * 1e6,
        dv * 1e6,
        dv / o.volume[0]
    );
    let _ = writeln!(s, "## Fitted parameters\n");
    let _ = writeln!(
        s,
        "| muscle | F_max [N] start → fitted | L_opt [m] start → fitted | L_slack [m] start → fitted | volume [cm³] start → fitted | fibre limits [lo, hi] | fibre (F_max stretch, shortest) / (slack, longest) | isometric fibre length on grid [L_opt] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let sigma = o.model.file.muscle_properties.specific_tension;
    for f in &o.fitted {
        let mark = |q: usize| match f.at_bound[q] {
            -1 => " (lower bound)",
            1 => " (upper bound)",
            _ => "",
        };
        let active = |v: f64, b: f64| {
            if (v - b).abs() < 1e-6 {
                " (active)"
            } else {
                ""
            }
        };
        let _ = writeln!(
            s,
            "| {} | {:.1} → {:.1}{} | {:.4} → {:.4}{} | {:.4} → {:.4}{} | {:.1} → {:.1} | [{:.3}, {:.3}] | {:.3}{} / {:.3}{} | {} |",
            f.name,
            f.start[0],
            f.fitted[0],
            mark(0),
            f.start[1],
            f.fitted[1],
            mark(1),
            f.start[2],
            f.fitted[2],
            mark(2),
            f.start[0] * f.start[1] / sigma * 1e6,
            f.fitted[0] * f.fitted[1] / sigma * 1e6,
            f.limits[0],
            f.limits[1],
            f.fibre.limit_values[0],
            active(f.fibre.limit_values[0], f.limits[0]),
            f.fibre.limit_values[1],
            active(f.fibre.limit_values[1], f.limits[1]),
            fibre_text(&f.fibre)
        );
    }
    let _ = writeln!(
        s,
        "\nThe standard model's muscles on the same grid, for comparison (fibre with F_max stretch at the shortest / slack at the longest MTU length; isometric fibre length at full activation):\n"
    );
    for (n, f) in &o.standard_fibre {
        let _ = writeln!(
            s,
            "- {n}: {:.3} / {:.3}; {}",
            f.limit_values[0],
            f.limit_values[1],
            fibre_text(f)
        );
    }
    if let Some(c) = check_model {
        let _ = writeln!(
            s,
            "\n## `pedalopt check-model` on the new file\n\n```\n{}```\n",
            c
        );
    }
    s
}
