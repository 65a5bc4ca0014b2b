//! The state of one annealing run between two trials ([`AnnealState`]): what a checkpoint
//! stores and the engine advances. Its own module so that `checkpoint` and `engine` both
//! depend on it and not on each other.

use serde::{Deserialize, Serialize};

use super::error::AnnealError;
use super::result::{
    AnnealResult, Counters, Improvement, StageCounts, StageSummary, Termination, Timing,
};

/// A speculative evaluation waiting to be used: the objective value of the trial reached by
/// following `path` (accept = true / reject = false decisions of the trials before it) from
/// the current point. The empty path is the next trial itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct PendingNode {
    pub path: Vec<bool>,
    /// `None` for a non-finite value (JSON cannot hold NaN or infinities).
    pub value: Option<f64>,
}

/// The complete state of a run between two trials. Everything needed to continue exactly is
/// here: random numbers are derived from (seed, evaluation index), so there is no generator
/// state to save.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnnealState {
    /// Current point (`X`) and value (`F`).
    pub(crate) x: Vec<f64>,
    pub(crate) f: f64,
    /// Best point (`XOPT`) and value (`FOPT`).
    pub(crate) best_x: Vec<f64>,
    pub(crate) best_f: f64,
    /// Step vector (`VM`).
    pub(crate) step: Vec<f64>,
    /// Temperature (`T`).
    pub(crate) temperature: f64,
    /// Index of the current temperature stage.
    pub(crate) stage: u64,
    /// Trials done in the current stage (0 ..= nt·ns·n); gives the loop position (m, j, h).
    pub(crate) trial_in_stage: u64,
    /// Accepted trials per coordinate in the current step-adjustment period (`NACP`).
    pub(crate) period_acceptances: Vec<u64>,
    /// Acceptance ratio of the last completed step-adjustment period (0.5 before the first).
    pub(crate) last_period_acceptance: f64,
    pub(crate) stage_counts: StageCounts,
    /// Current values at the ends of the previous stages, newest first, at most neps − 1
    /// (`FSTAR(2..NEPS)`).
    pub(crate) previous_stage_values: Vec<f64>,
    pub(crate) counters: Counters,
    pub(crate) stages: Vec<StageSummary>,
    pub(crate) history: Vec<Improvement>,
    pub(crate) pending: Vec<PendingNode>,
    pub(crate) termination: Option<Termination>,
    pub(crate) timing: Timing,
}

impl AnnealState {
    /// Evaluations done so far (including the start point).
    pub fn evaluations(&self) -> u64 {
        self.counters.evaluations
    }
    /// Best value so far.
    pub fn best_value(&self) -> f64 {
        self.best_f
    }
    /// Best point so far.
    pub fn best_point(&self) -> &[f64] {
        &self.best_x
    }
    /// Current temperature.
    pub fn temperature(&self) -> f64 {
        self.temperature
    }
    /// Why the run that wrote this state stopped (`None` for an intermediate checkpoint).
    pub fn termination(&self) -> Option<Termination> {
        self.termination
    }

    pub(crate) fn to_result(&self) -> AnnealResult {
        let trials = self.counters.evaluations.saturating_sub(1);
        AnnealResult {
            best_point: self.best_x.clone(),
            best_value: self.best_f,
            final_point: self.x.clone(),
            final_value: self.f,
            termination: self.termination.unwrap_or(Termination::MaxEvaluations),
            temperature: self.temperature,
            step: self.step.clone(),
            stages_completed: self.stages.len() as u64,
            acceptance_ratio: if trials == 0 {
                0.0
            } else {
                self.counters.accepted as f64 / trials as f64
            },
            counters: self.counters.clone(),
            stages: self.stages.clone(),
            history: self.history.clone(),
            timing: self.timing.clone(),
        }
    }

    /// Structural checks of a deserialised state against the problem size.
    pub(crate) fn check_shape(
        &self,
        n: usize,
        neps: usize,
        stage_len: u64,
    ) -> Result<(), AnnealError> {
        let vectors = [
            ("state.x", self.x.len()),
            ("state.best_x", self.best_x.len()),
            ("state.step", self.step.len()),
            ("state.period_acceptances", self.period_acceptances.len()),
        ];
        for (field, len) in vectors {
            if len != n {
                return Err(AnnealError::mismatch(
                    field,
                    format!("has {len} entries, the problem has {n} parameters"),
                ));
            }
        }
        if self.previous_stage_values.len() > neps.saturating_sub(1) {
            return Err(AnnealError::mismatch(
                "state.previous_stage_values",
                "more entries than neps − 1",
            ));
        }
        if self.trial_in_stage > stage_len {
            return Err(AnnealError::mismatch(
                "state.trial_in_stage",
                "beyond the stage length nt·ns·n",
            ));
        }
        if self.timing.history_seconds.len() != self.history.len() {
            return Err(AnnealError::mismatch(
                "state.timing.history_seconds",
                "length differs from state.history",
            ));
        }
        Ok(())
    }
}
