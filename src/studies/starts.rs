//! Several starts per criterion (`pedalopt study one --starts K`): which starting points a
//! criterion is solved from, the perturbed default guess, and what the starts' optima say
//! about the criterion (the best start, the spread, whether they found different local
//! optima).
//!
//! Start 1 is the default guess through the default mesh sequence (the study's single start
//! when K = 1). Starts 2…K alternate between the optimum of another criterion of the study
//! (even starts; the others that converged, in an order shuffled with the study's seed) and
//! the default guess with every muscle's activation and excitation scaled by its own random
//! factor (odd starts, and even ones when no other optimum is left). Each of those is one
//! cold solve on the final mesh, as `pedalopt solve --guess` is.

use super::report::{JobGuess, StudyError, StudyRun};
use crate::point::PointBlock;
use crate::reference::ReferenceSet;
use crate::solve::{GuessSource, MeshGuess, SolveSettings};
use crate::system::System;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Two converged starts whose objectives differ by more than this fraction of the best
/// objective found different local optima. Ipopt stops at tol 1e-8 (`DEFAULT_TOL`), so two
/// runs to the same optimum agree far more closely than 1e-3.
pub const LOCAL_OPTIMA_REL_TOL: f64 = 1e-3;

/// Converged starts whose objectives differ by less than this fraction are tied (rounding in
/// the last digits of the same optimum); the first of them is the best.
pub const TIE_REL_TOL: f64 = 1e-9;

/// Scale of the perturbed starts: each muscle's activation and excitation at every point is
/// multiplied by `exp(s · (2u − 1))`, `u` uniform in [0, 1) per muscle, so with s = ln 2 by
/// a factor between 0.5 and 2 (then clamped to the bounds).
pub const PERTURBATION_SCALE: f64 = std::f64::consts::LN_2;

/// File of a criterion's starts, in its result folder.
pub const STARTS_FILE: &str = "starts.json";

/// One start of a criterion, planned.
#[derive(Debug, Clone, PartialEq)]
pub struct StartPlan {
    /// 1-based.
    pub index: usize,
    /// `default`, `optimum of LABEL` or `perturbed (seed S)`.
    pub description: String,
    /// Folder of the start's result, relative to the criterion's folder (`.` for start 1).
    pub folder: String,
    pub guess: JobGuess,
}

/// The starts of criterion `label`: start 1 the default guess, then alternately another
/// criterion's optimum (`others`: label and result folder of the other criteria whose
/// default start converged) and a perturbed default guess.
pub fn plan_starts(
    label: &str,
    others: &[(String, PathBuf)],
    starts: usize,
    seed: u64,
) -> Vec<StartPlan> {
    let label_tag = crate::hash::fnv1a64(label.as_bytes());
    let mut order: Vec<&(String, PathBuf)> = others.iter().collect();
    // Fisher–Yates with a SplitMix64 stream of the study's seed and the criterion's label.
    let mut state = crate::annealing::derive_seed(seed, &[label_tag, 0]);
    for i in (1..order.len()).rev() {
        let j = (splitmix64(&mut state) % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let mut order = order.into_iter();
    let mut plans = vec![StartPlan {
        index: 1,
        description: "default".into(),
        folder: ".".into(),
        guess: JobGuess::Default,
    }];
    for k in 2..=starts {
        let other = if k % 2 == 0 { order.next() } else { None };
        plans.push(match other {
            Some((o, dir)) => StartPlan {
                index: k,
                description: format!("optimum of {o}"),
                folder: format!("starts/{k}-optimum-of-{o}"),
                guess: JobGuess::Solution(dir.clone()),
            },
            None => {
                let s = crate::annealing::derive_seed(seed, &[label_tag, k as u64]);
                StartPlan {
                    index: k,
                    description: format!("perturbed (seed {s})"),
                    folder: format!("starts/{k}-perturbed"),
                    guess: JobGuess::Perturbed {
                        seed: s,
                        scale: PERTURBATION_SCALE,
                    },
                }
            }
        });
    }
    plans
}

/// The default guess of `settings` (its guess source is ignored) with each muscle's
/// activation and excitation scaled by its own factor `exp(scale · (2u − 1))`, `u` drawn from
/// a SplitMix64 stream of `seed`; on the final mesh, as a cold start.
pub fn perturbed_guess(
    sys: &System,
    settings: &SolveSettings,
    reference: &ReferenceSet,
    seed: u64,
    scale: f64,
) -> Result<GuessSource, StudyError> {
    let mut base = settings.clone();
    base.guess = GuessSource::Default;
    let (nlp, _) = crate::solve::build_nlp(sys, &base, reference)?;
    let t = &nlp.transcription;
    let layout = t.dae.layout;
    let mut state = seed;
    let factors: Vec<f64> = (0..2 * sys.n_muscles())
        .map(|_| (scale * (2.0 * unit(splitmix64(&mut state)) - 1.0)).exp())
        .collect();
    let mut points = t.point_vectors(&nlp.initial);
    for p in &mut points {
        for (j, v) in p.iter_mut().enumerate() {
            if let (PointBlock::Activation | PointBlock::Excitation, m) = layout.block_of(j) {
                *v *= factors[m];
            }
        }
    }
    Ok(GuessSource::Mesh(MeshGuess {
        scheme: t.scheme,
        intervals: t.n_intervals,
        points,
        multipliers: None,
        warm: false,
    }))
}

/// One start's outcome, as `starts.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartRecord {
    pub index: usize,
    pub start: String,
    /// Relative to the criterion's folder.
    pub folder: String,
    pub status: String,
    pub converged: bool,
    pub objective: f64,
    /// Average of the Table 6.2 channels' RMSD [SD].
    pub average_rmsd: f64,
    pub metabolic_power_w: f64,
    pub iterations: usize,
}

/// `starts.json`: every start of a criterion and what they say together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartsFile {
    pub format_version: u32,
    pub criterion: String,
    pub starts: Vec<StartRecord>,
    /// Index of the start the study uses: the lowest objective among the converged starts
    /// (start 1 when none converged).
    pub best: usize,
    /// Converged starts whose objective is above the best by more than
    /// `local_optima_rel_tol` relative.
    pub other_optima: Vec<usize>,
    pub local_optima_rel_tol: f64,
}

/// Spread of a quantity over the converged starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub min: f64,
    pub max: f64,
}

impl StartsFile {
    /// The summary of `runs` (in plan order, `plans[i]` started `runs[i]`).
    pub fn of(
        label: &str,
        plans: &[StartPlan],
        runs: &[StudyRun],
        average: impl Fn(&StudyRun) -> f64,
    ) -> StartsFile {
        let starts: Vec<StartRecord> = plans
            .iter()
            .zip(runs)
            .map(|(p, r)| StartRecord {
                index: p.index,
                start: p.description.clone(),
                folder: p.folder.clone(),
                status: r.summary.status.clone(),
                converged: r.summary.converged,
                objective: r.summary.objective,
                average_rmsd: average(r),
                metabolic_power_w: r.summary.metabolic_power_w,
                iterations: r.summary.iterations,
            })
            .collect();
        StartsFile::from_records(label, starts)
    }

    /// The best start and the other optima of `starts` (in start order). Converged starts
    /// within [`TIE_REL_TOL`] of the lowest objective are the same optimum: the first of them
    /// is the best, so that rounding does not pick a later start over an earlier one.
    pub fn from_records(label: &str, starts: Vec<StartRecord>) -> StartsFile {
        let lowest = starts
            .iter()
            .filter(|s| s.converged)
            .map(|s| s.objective)
            .min_by(f64::total_cmp);
        let best = lowest
            .and_then(|j| {
                starts
                    .iter()
                    .find(|s| s.converged && s.objective - j <= TIE_REL_TOL * j.abs().max(1e-12))
            })
            .map_or(1, |s| s.index);
        let j_best = starts[best - 1].objective;
        let other_optima = starts
            .iter()
            .filter(|s| {
                s.converged
                    && s.index != best
                    && s.objective - j_best > LOCAL_OPTIMA_REL_TOL * j_best.abs().max(1e-12)
            })
            .map(|s| s.index)
            .collect();
        StartsFile {
            format_version: 1,
            criterion: label.to_string(),
            starts,
            best,
            other_optima,
            local_optima_rel_tol: LOCAL_OPTIMA_REL_TOL,
        }
    }

    /// The start the study uses.
    pub fn best_start(&self) -> &StartRecord {
        &self.starts[self.best - 1]
    }

    /// Whether any start converged.
    pub fn any_converged(&self) -> bool {
        self.starts.iter().any(|s| s.converged)
    }

    pub fn converged(&self) -> usize {
        self.starts.iter().filter(|s| s.converged).count()
    }

    /// Spread of `value` over the converged starts (`None` when none converged).
    pub fn spread(&self, value: impl Fn(&StartRecord) -> f64) -> Option<Spread> {
        self.starts.iter().filter(|s| s.converged).map(value).fold(
            None,
            |acc: Option<Spread>, v| {
                Some(match acc {
                    None => Spread { min: v, max: v },
                    Some(s) => Spread {
                        min: s.min.min(v),
                        max: s.max.max(v),
                    },
                })
            },
        )
    }

    /// The folder of the best start, under the criterion's folder `dir`.
    pub fn best_dir(&self, dir: &Path) -> PathBuf {
        folder_in(dir, &self.best_start().folder)
    }
}

/// A start's folder under the criterion's folder.
pub fn folder_in(dir: &Path, folder: &str) -> PathBuf {
    if folder == "." {
        dir.to_path_buf()
    } else {
        dir.join(folder)
    }
}

/// One step of SplitMix64 (Steele, Lea & Flood 2014).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// 53-bit uniform in [0, 1).
fn unit(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn others() -> Vec<(String, PathBuf)> {
        ["A", "B", "C"]
            .iter()
            .map(|o| (o.to_string(), PathBuf::from(format!("/s/{o}"))))
            .collect()
    }

    /// The plan alternates other optima and perturbed guesses, each other criterion at most
    /// once, the same for the same seed and different for another seed.
    #[test]
    fn starts_alternate_and_follow_the_seed() {
        let p = plan_starts("X", &others(), 7, 1);
        assert_eq!(p.len(), 7);
        assert_eq!(p[0].guess, JobGuess::Default);
        let used: Vec<&str> = p
            .iter()
            .filter_map(|s| s.description.strip_prefix("optimum of "))
            .collect();
        assert_eq!(p.iter().filter(|s| s.index % 2 == 0).count(), 3);
        let mut sorted = used.clone();
        sorted.sort();
        assert_eq!(sorted, ["A", "B", "C"], "{p:?}");
        for s in &p[1..] {
            assert_eq!(
                matches!(s.guess, JobGuess::Solution(_)),
                s.index % 2 == 0,
                "{s:?}"
            );
        }
        assert_eq!(p, plan_starts("X", &others(), 7, 1));
        let seeds = |p: &[StartPlan]| -> Vec<u64> {
            p.iter()
                .filter_map(|s| match s.guess {
                    JobGuess::Perturbed { seed, .. } => Some(seed),
                    _ => None,
                })
                .collect()
        };
        assert_ne!(seeds(&p), seeds(&plan_starts("X", &others(), 7, 2)));
        assert_ne!(seeds(&p), seeds(&plan_starts("Y", &others(), 7, 1)));
        // With no other optimum left, even starts are perturbed too.
        let p = plan_starts("X", &[], 3, 1);
        assert!(matches!(p[1].guess, JobGuess::Perturbed { .. }), "{p:?}");
        assert_ne!(p[1].folder, p[2].folder);
    }

    fn record(index: usize, converged: bool, objective: f64) -> StartRecord {
        StartRecord {
            index,
            start: String::new(),
            folder: String::new(),
            status: if converged {
                "Solve_Succeeded"
            } else {
                "Maximum_Iterations_Exceeded"
            }
            .into(),
            converged,
            objective,
            average_rmsd: objective,
            metabolic_power_w: 0.0,
            iterations: 1,
        }
    }

    fn file(starts: Vec<StartRecord>) -> StartsFile {
        StartsFile::from_records("X", starts)
    }

    /// The best start is the lowest converged objective, even when an unconverged start is
    /// lower; the spread covers converged starts only; converged starts beyond the tolerance
    /// are other optima.
    #[test]
    fn best_is_the_lowest_converged_objective() {
        let f = file(vec![
            record(1, true, 2.0),
            record(2, false, 0.5),
            record(3, true, 1.0),
        ]);
        assert_eq!(f.best, 3);
        assert_eq!(f.other_optima, [1]);
        assert_eq!(f.converged(), 2);
        assert_eq!(
            f.spread(|s| s.objective),
            Some(Spread { min: 1.0, max: 2.0 })
        );
        let none = file(vec![record(1, false, 1.0), record(2, false, 0.5)]);
        assert_eq!(none.best, 1);
        assert!(!none.any_converged());
        assert!(none.other_optima.is_empty());
        // Starts within the tolerance of the best are the same optimum.
        let same = file(vec![record(1, true, 1.0), record(2, true, 1.0 + 0.5e-3)]);
        assert_eq!((same.best, same.other_optima.len()), (1, 0));
        let two = file(vec![record(1, true, 1.0 + 2e-3), record(2, true, 1.0)]);
        assert_eq!((two.best, two.other_optima.clone()), (2, vec![1]));
        // A tie in the last digits goes to the earlier start.
        let tie = file(vec![record(1, true, 1.0 + 1e-13), record(2, true, 1.0)]);
        assert_eq!(tie.best, 1);
        assert_eq!(none.spread(|s| s.objective), None);
    }
}
