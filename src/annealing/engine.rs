//! The annealing loop (Goffe's SIMANN 3.2 structure) and the speculative parallel evaluation.

use std::time::Instant;

use rayon::prelude::*;

use super::checkpoint::Checkpoint;
use super::error::AnnealError;
use super::result::{
    Counters, Improvement, Progress, ProgressEvent, StageCounts, StageSummary, Termination, Timing,
};
use super::rng::{draw_trial, stream_key};
use super::settings::{AnnealSettings, Bounds, Resolved};
pub use super::state::AnnealState;
pub(crate) use super::state::PendingNode;

/// Clamp of the acceptance-probability estimate used to shape the speculation tree.
const P_MIN: f64 = 0.05;
const P_MAX: f64 = 0.95;

/// Chooses which trials to evaluate speculatively: the `width` nodes of the binary
/// accept/reject tree with the highest probability of being needed, assuming each trial is
/// accepted with probability `p`, and at most `max_depth` trials deep. Best-first expansion,
/// ties broken by creation order (reject child before accept child), so the result is a
/// deterministic function of its arguments. Every selected node's ancestors are selected
/// (a child is never more probable than its parent and is only created after its parent is
/// selected).
pub(crate) fn plan_tree(width: usize, max_depth: usize, p: f64) -> Vec<Vec<bool>> {
    let mut selected = Vec::with_capacity(width);
    // (probability, creation order, path)
    let mut frontier: Vec<(f64, u64, Vec<bool>)> = vec![(1.0, 0, Vec::new())];
    let mut created = 1u64;
    while selected.len() < width && !frontier.is_empty() {
        let mut best = 0;
        for (i, cand) in frontier.iter().enumerate().skip(1) {
            let b = &frontier[best];
            if cand.0 > b.0 || (cand.0 == b.0 && cand.1 < b.1) {
                best = i;
            }
        }
        let (prob, _, path) = frontier.swap_remove(best);
        if path.len() + 1 < max_depth {
            let mut reject = path.clone();
            reject.push(false);
            frontier.push((prob * (1.0 - p), created, reject));
            let mut accept = path.clone();
            accept.push(true);
            frontier.push((prob * p, created + 1, accept));
            created += 2;
        }
        selected.push(path);
    }
    selected
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// One run of the algorithm over borrowed configuration.
pub(crate) struct Engine<'e, F> {
    pub objective: &'e F,
    pub bounds: &'e Bounds,
    pub settings: &'e AnnealSettings,
    pub resolved: &'e Resolved,
    pub start: &'e [f64],
    pub run: usize,
    pub key: [u8; 32],
}

pub(crate) type ProgressFn<'p> = &'p mut dyn FnMut(&Progress);
pub(crate) type SinkFn<'p> = &'p mut dyn FnMut(&Checkpoint) -> Result<(), AnnealError>;

impl<'e, F> Engine<'e, F>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    pub fn new(
        objective: &'e F,
        bounds: &'e Bounds,
        settings: &'e AnnealSettings,
        resolved: &'e Resolved,
        start: &'e [f64],
        run: usize,
    ) -> Self {
        Engine {
            objective,
            bounds,
            settings,
            resolved,
            start,
            run,
            key: stream_key(settings.seed),
        }
    }

    /// Evaluates the start point and sets up the state (SIMANN lines before label 100).
    pub fn initial_state(&self) -> Result<AnnealState, AnnealError> {
        let clock = Instant::now();
        let f0 = (self.objective)(self.start);
        if !f0.is_finite() {
            return Err(AnnealError::NonFiniteStart { value: f0 });
        }
        let n = self.resolved.n;
        Ok(AnnealState {
            x: self.start.to_vec(),
            f: f0,
            best_x: self.start.to_vec(),
            best_f: f0,
            step: self.resolved.vm.clone(),
            temperature: self.settings.initial_temperature,
            stage: 0,
            trial_in_stage: 0,
            period_acceptances: vec![0; n],
            last_period_acceptance: 0.5,
            stage_counts: StageCounts::default(),
            previous_stage_values: Vec::new(),
            counters: Counters {
                evaluations: 1,
                objective_calls: 1,
                ..Counters::default()
            },
            stages: Vec::new(),
            history: vec![Improvement {
                evaluation: 1,
                value: f0,
            }],
            pending: Vec::new(),
            termination: None,
            timing: Timing {
                elapsed_seconds: clock.elapsed().as_secs_f64(),
                history_seconds: vec![clock.elapsed().as_secs_f64()],
            },
        })
    }

    pub fn checkpoint(&self, state: &AnnealState) -> Checkpoint {
        Checkpoint::new(
            self.run,
            self.settings.clone(),
            self.bounds.clone(),
            self.start.to_vec(),
            state.clone(),
        )
    }

    fn report(&self, state: &AnnealState, event: ProgressEvent, progress: &mut ProgressFn<'_>) {
        progress(&Progress {
            run: self.run,
            event,
            evaluations: state.counters.evaluations,
            max_evaluations: self.settings.max_evaluations,
            stage: state.stage,
            temperature: state.temperature,
            current_value: state.f,
            best_value: state.best_f,
            acceptance_ratio: state.last_period_acceptance,
            elapsed_seconds: state.timing.elapsed_seconds,
        });
    }

    /// The point of the trial at the end of `path` (see [`PendingNode`]).
    fn node_point(&self, state: &AnnealState, path: &[bool]) -> Vec<f64> {
        let n = self.resolved.n as u64;
        let k0 = state.counters.evaluations + 1;
        let mut x = state.x.clone();
        for (depth, &accept) in path.iter().enumerate() {
            let d = depth as u64;
            let coord = ((state.trial_in_stage + d) % n) as usize;
            let t = draw_trial(&self.key, k0 + d, &x, coord, &state.step, self.bounds);
            if accept {
                x[coord] = t.value;
            }
        }
        let d = path.len() as u64;
        let coord = ((state.trial_in_stage + d) % n) as usize;
        let t = draw_trial(&self.key, k0 + d, &x, coord, &state.step, self.bounds);
        x[coord] = t.value;
        x
    }

    /// Plans and evaluates a round of speculative trials from the current state. Rounds never
    /// cross a step-adjustment boundary (the step vector changes there), and are not cut by
    /// the budget, so their shape depends only on the serial state.
    fn speculate(&self, state: &mut AnnealState) {
        let period = self.resolved.period();
        let remaining = period - state.trial_in_stage % period;
        let width = self.settings.batch_size;
        let max_depth = remaining.min(width as u64) as usize;
        let p = state.last_period_acceptance.clamp(P_MIN, P_MAX);
        let paths = plan_tree(width, max_depth, p);
        let points: Vec<Vec<f64>> = paths.iter().map(|p| self.node_point(state, p)).collect();
        let objective = self.objective;
        let values: Vec<Option<f64>> = if points.len() == 1 {
            vec![finite(objective(&points[0]))]
        } else {
            points.par_iter().map(|x| finite(objective(x))).collect()
        };
        state.counters.objective_calls += points.len() as u64;
        state.counters.rounds += 1;
        state.pending = paths
            .into_iter()
            .zip(values)
            .map(|(path, value)| PendingNode { path, value })
            .collect();
    }

    /// One trial of SIMANN loop 200 (trial generation, evaluation result `fp`, acceptance by
    /// the Metropolis criterion). Returns whether the trial was accepted.
    fn process_trial(
        &self,
        state: &mut AnnealState,
        fp: Option<f64>,
        clock: &SessionClock,
    ) -> bool {
        let n = self.resolved.n as u64;
        let k = state.counters.evaluations + 1;
        let coord = (state.trial_in_stage % n) as usize;
        let trial = draw_trial(&self.key, k, &state.x, coord, &state.step, self.bounds);
        state.counters.evaluations = k;
        state.trial_in_stage += 1;
        if trial.out_of_bounds {
            state.counters.out_of_bounds += 1;
            state.stage_counts.out_of_bounds += 1;
        }
        let accepted = match fp {
            None => {
                state.counters.nonfinite += 1;
                state.stage_counts.nonfinite += 1;
                None
            }
            Some(fp) if fp <= state.f => {
                state.counters.downhill += 1;
                state.stage_counts.downhill += 1;
                Some(fp)
            }
            Some(fp) => {
                // Metropolis: accept with probability exp(−(f' − f)/T).
                let p = (-(fp - state.f) / state.temperature).exp();
                if trial.metropolis < p {
                    state.counters.uphill += 1;
                    state.stage_counts.uphill += 1;
                    Some(fp)
                } else {
                    None
                }
            }
        };
        match accepted {
            Some(fp) => {
                state.x[coord] = trial.value;
                state.f = fp;
                state.counters.accepted += 1;
                state.period_acceptances[coord] += 1;
                if fp < state.best_f {
                    state.best_x.clone_from(&state.x);
                    state.best_f = fp;
                    state.counters.new_best += 1;
                    state.stage_counts.new_best += 1;
                    state.history.push(Improvement {
                        evaluation: k,
                        value: fp,
                    });
                    state.timing.history_seconds.push(clock.now());
                }
                true
            }
            None => {
                state.counters.rejected += 1;
                state.stage_counts.rejected += 1;
                false
            }
        }
    }

    /// Corana's step adjustment (SIMANN loop 310), after every ns·n trials.
    fn adjust_step(&self, state: &mut AnnealState) {
        let ns = self.resolved.ns as f64;
        let mut total = 0;
        for i in 0..self.resolved.n {
            let ratio = state.period_acceptances[i] as f64 / ns;
            let c = self.resolved.c[i];
            if ratio > 0.6 {
                state.step[i] *= 1.0 + c * (ratio - 0.6) / 0.4;
            } else if ratio < 0.4 {
                state.step[i] /= 1.0 + c * ((0.4 - ratio) / 0.4);
            }
            let width = self.bounds.width(i);
            if state.step[i] > width {
                state.step[i] = width;
            }
            total += state.period_acceptances[i];
            state.period_acceptances[i] = 0;
        }
        state.last_period_acceptance = total as f64 / self.resolved.period() as f64;
    }

    /// End of a temperature stage: termination test, else temperature reduction and restart
    /// from the best point (SIMANN lines after label 400).
    fn end_stage(&self, state: &mut AnnealState) {
        let counts = std::mem::take(&mut state.stage_counts);
        let trials = self.resolved.stage_len();
        state.stages.push(StageSummary {
            stage: state.stage,
            temperature: state.temperature,
            evaluations: state.counters.evaluations,
            current_value: state.f,
            best_value: state.best_f,
            acceptance_ratio: (counts.downhill + counts.uphill) as f64 / trials as f64,
            step: state.step.clone(),
            counts,
        });
        let eps = self.settings.eps;
        let neps = self.settings.neps;
        let quit = state.f - state.best_f <= eps
            && state.previous_stage_values.len() + 1 >= neps
            && state
                .previous_stage_values
                .iter()
                .all(|&v| (state.f - v).abs() <= eps);
        if quit {
            state.termination = Some(Termination::Converged);
            return;
        }
        state.temperature *= self.settings.temperature_reduction;
        state.previous_stage_values.insert(0, state.f);
        state.previous_stage_values.truncate(neps - 1);
        state.x.clone_from(&state.best_x);
        state.f = state.best_f;
        state.stage += 1;
        state.trial_in_stage = 0;
    }

    /// Runs from `state` until termination or a budget is exhausted. Emits checkpoints every
    /// `checkpoint_interval` evaluations through `sink`.
    pub fn drive(
        &self,
        state: &mut AnnealState,
        mut progress: ProgressFn<'_>,
        mut sink: Option<SinkFn<'_>>,
    ) -> Result<(), AnnealError> {
        let clock = SessionClock::new(state.timing.elapsed_seconds);
        let period = self.resolved.period();
        let stage_len = self.resolved.stage_len();
        let wall = self.settings.max_wall_seconds;
        self.report(state, ProgressEvent::Started, &mut progress);
        while state.termination.is_none() {
            if state.counters.evaluations >= self.settings.max_evaluations {
                state.termination = Some(Termination::MaxEvaluations);
                break;
            }
            if let Some(limit) = wall
                && clock.session_seconds() >= limit
            {
                state.termination = Some(Termination::MaxWallTime);
                break;
            }
            let root = match state.pending.iter().position(|p| p.path.is_empty()) {
                Some(i) => i,
                None => {
                    self.speculate(state);
                    0
                }
            };
            let fp = state.pending[root].value;
            let accepted = self.process_trial(state, fp, &clock);
            let before = state.pending.len() - 1;
            state.pending.retain_mut(|node| {
                if node.path.first() == Some(&accepted) {
                    node.path.remove(0);
                    true
                } else {
                    false
                }
            });
            state.counters.speculative_discarded += (before - state.pending.len()) as u64;

            if state.trial_in_stage.is_multiple_of(period) {
                debug_assert!(state.pending.is_empty());
                self.adjust_step(state);
                state.timing.elapsed_seconds = clock.now();
                self.report(state, ProgressEvent::StepAdjusted, &mut progress);
            }
            if state.trial_in_stage == stage_len {
                self.end_stage(state);
                state.timing.elapsed_seconds = clock.now();
                self.report(state, ProgressEvent::StageEnded, &mut progress);
            }
            if let (Some(every), Some(sink)) = (self.settings.checkpoint_interval, sink.as_mut())
                && state.counters.evaluations.is_multiple_of(every)
                && state.termination.is_none()
            {
                state.timing.elapsed_seconds = clock.now();
                sink(&self.checkpoint(state))?;
            }
        }
        state.timing.elapsed_seconds = clock.now();
        self.report(state, ProgressEvent::Finished, &mut progress);
        Ok(())
    }
}

/// Wall clock of one session, on top of the time recorded in earlier sessions.
struct SessionClock {
    start: Instant,
    before: f64,
}

impl SessionClock {
    fn new(before: f64) -> Self {
        SessionClock {
            start: Instant::now(),
            before,
        }
    }
    fn session_seconds(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    fn now(&self) -> f64 {
        self.before + self.session_seconds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plan_tree_width_one_is_serial() {
        assert_eq!(plan_tree(1, 10, 0.5), vec![Vec::<bool>::new()]);
    }

    #[test]
    fn plan_tree_balanced_at_half() {
        let t = plan_tree(7, 10, 0.5);
        assert_eq!(t.len(), 7);
        assert!(t.iter().all(|p| p.len() <= 2), "{t:?}");
    }

    #[test]
    fn plan_tree_chain_when_rarely_accepted() {
        let t = plan_tree(4, 10, 0.05);
        assert_eq!(
            t,
            vec![
                vec![],
                vec![false],
                vec![false, false],
                vec![false, false, false]
            ]
        );
    }

    #[test]
    fn plan_tree_respects_depth_and_ancestry() {
        let t = plan_tree(50, 3, 0.3);
        assert_eq!(t.len(), 7, "full tree of depth 3 has 7 nodes");
        for p in &t {
            for k in 0..p.len() {
                assert!(t.contains(&p[..k].to_vec()));
            }
        }
    }
}
