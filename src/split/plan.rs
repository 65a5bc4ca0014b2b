//! The split itself (module documentation of [`crate::split`], step 1 and the start values
//! of step 2): which joints and actions the biarticular muscle has, the path constants of the
//! two new muscles, the partner muscles re-fitted with them ([`plan`], [`SplitPlan`]), the
//! values the fit starts from ([`start_values`]) and the naive split shown for contrast
//! ([`halved_values`]), and the fibre-length measure the fit limits
//! ([`fibre_length_with_stretch`]).

use super::{ACTION_NAMES, PostureGrid, SplitError, action_index};
use crate::model::{Joint, Model, MuscleParams};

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
