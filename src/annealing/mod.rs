//! Generic, model-independent simulated annealing with bounds: the Corana et al. (1987)
//! algorithm as modified by Goffe, Ferrier & Rogers (1994) — the optimiser Neptune & Hull
//! (1998) and the seed dissertation (Gidley 2016, Study One) used for forward-shooting
//! pedaling simulations. In pedalopt it is the independent cross-check of the collocation
//! results; it knows nothing about the musculoskeletal model.
//!
//! References: A. Corana, M. Marchesi, C. Martini, S. Ridella (1987), "Minimizing multimodal
//! functions of continuous variables with the 'simulated annealing' algorithm", ACM Trans.
//! Math. Software 13(3):262–280 — algorithm description pp. 264–269, parameters pp. 266–268.
//! W. L. Goffe, G. D. Ferrier, J. Rogers (1994), "Global optimization of statistical functions
//! with simulated annealing", J. Econometrics 60:65–99 — the algorithm pp. 68–70 and 94–95,
//! advice on rt and nt pp. 90–91. Page numbers are those cited by Goffe's SIMANN 3.2
//! (netlib `opt/simann.f`), whose loop structure is followed here; equation numbers are not
//! given because the papers' text was not at hand.
//!
//! # Algorithm
//!
//! Minimise f over the box lb ≤ x ≤ ub (n parameters). State: current point x with value f,
//! best point x* with f*, step vector vm, temperature T.
//!
//! ```text
//! evaluate f(x0); x* = x0                                  (evaluation 1)
//! loop over temperature stages:
//!   repeat nt times:                                       (step adjustments per stage)
//!     repeat ns times:                                     (sweeps per step adjustment)
//!       for h = 1..n:                                      (one coordinate at a time)
//!         x'   = x;  x'_h = x_h + (2u − 1)·vm_h            (u uniform in [0, 1))
//!         if x'_h ∉ [lb_h, ub_h]:  x'_h = lb_h + (ub_h − lb_h)·u'     (Goffe's redraw)
//!         f' = f(x')
//!         accept if f' ≤ f, or else with probability exp(−(f' − f)/T)  (Metropolis)
//!         if accepted: x = x', f = f'; if f' < f*: x* = x', f* = f'
//!     Corana step adjustment, with r_h = (accepted moves of coordinate h)/ns:
//!       r_h > 0.6:  vm_h ← vm_h·(1 + c_h (r_h − 0.6)/0.4)
//!       r_h < 0.4:  vm_h ← vm_h / (1 + c_h (0.4 − r_h)/0.4)
//!       vm_h ← min(vm_h, ub_h − lb_h)                      (Goffe, SIMANN 3.1)
//!   stop (Converged) if f − f* ≤ eps and |f − f_k| ≤ eps for the current values f_k at the
//!     ends of each of the previous neps − 1 stages
//!   else: T ← rt·T;  x = x*, f = f*                         (restart from the best point)
//! ```
//!
//! So the step vector is adjusted every ns·n evaluations and the temperature reduced every
//! nt·ns·n evaluations. Non-finite objective values are rejected trials (counted). The
//! budget is checked before every trial: the run stops with
//! [`Termination::MaxEvaluations`] once `max_evaluations` evaluations (start point
//! included) are done, or [`Termination::MaxWallTime`]. One deliberate difference from
//! SIMANN: SIMANN stops right after its last evaluation without using it; here the last
//! trial is processed (accepted or rejected) first.
//!
//! # Random numbers
//!
//! Trial number k (k = 2, 3, … is the evaluation index) takes its three uniforms (step,
//! redraw, Metropolis) from ChaCha8 stream k of a key expanded from the seed. Random numbers
//! therefore depend only on (seed, k), never on the order in which threads ran, and a
//! checkpoint needs no generator state.
//!
//! # Parallel evaluation that stays deterministic
//!
//! The chain is sequential: whether trial k+1 starts from x or from x' depends on the
//! outcome of trial k. With `batch_size = w > 1` the annealer *speculates* over that
//! outcome: from the current state it plans the w trials most likely to be needed — nodes
//! of the binary tree of accept/reject outcomes of the next trials, chosen best-first by
//! their probability under an acceptance probability p estimated from the last
//! step-adjustment period (clamped to [0.05, 0.95]; 0.5 initially) — builds each node's
//! trial point by replaying its branch (each trial's coordinate value depends only on the
//! random stream of its evaluation index and the current value of that coordinate), and
//! evaluates all w points in parallel with rayon. The trials are then processed **in serial
//! order with exactly the serial algorithm**: each decision uses the pre-computed value of
//! the node on the branch actually taken; nodes on the other branch are discarded
//! (`speculative_discarded`); when the branch taken leaves the planned tree, a new round is
//! planned from the new state.
//!
//! Why this is deterministic and equal to the serial algorithm: (1) a trial's point and
//! Metropolis number are functions of (seed, evaluation index, current state) only;
//! (2) a speculative value is used only for the node whose branch equals the actual
//! sequence of decisions, where its point equals the serial trial point, and the objective
//! is a pure function; (3) the tree's shape is a function of the serial state (p, loop
//! position) and of w only — never of the thread count or timing; rounds never cross a
//! step-adjustment boundary (vm changes there) and are never cut short by the budget.
//! Hence the sequence of states, and the whole result, is bit-identical for any number of
//! threads and any w; only `objective_calls` and `speculative_discarded` depend on w (not
//! on threads). At p ≈ 0.5 — what Corana's step control aims for — a round of 2^d − 1
//! evaluations advances the chain by ≈ d trials (a plain look-ahead chain would be capped at
//! ≈ 2), so speculation buys a logarithmic wall-clock speed-up at a large cost in objective
//! calls. Independent runs (the multi-start protocol) are the efficient way to use many
//! cores; `batch_size` defaults to 1.
//!
//! # Checkpoints
//!
//! A [`Checkpoint`] holds the settings, bounds, start point and full state (including the
//! speculative values already computed, so that even `objective_calls` continues as in an
//! uninterrupted run). It is emitted every `checkpoint_interval` evaluations and at the end;
//! [`Annealer::resume`] continues it, with a new budget, to the same final result as an
//! uninterrupted run.
//!
//! # Example
//!
//! ```
//! use pedalopt::annealing::{AnnealSettings, Annealer, Bounds};
//!
//! let sphere = |x: &[f64]| x.iter().map(|v| v * v).sum::<f64>();
//! let bounds = Bounds::uniform(2, -5.0, 5.0).unwrap();
//! let settings = AnnealSettings { nt: Some(5), seed: 7, ..Default::default() };
//! let mut annealer = Annealer::new(sphere, bounds, settings).unwrap();
//! let run = annealer.run(&[3.0, -2.0]).unwrap();
//! assert!(run.result.best_value < 1e-6);
//! ```

mod annealer;
mod checkpoint;
mod engine;
mod error;
mod multistart;
mod result;
mod rng;
mod settings;
mod state;

pub use annealer::{AnnealRun, Annealer, CheckpointSink, ProgressCallback, anneal};
pub use checkpoint::{CHECKPOINT_FORMAT, Checkpoint};
pub use error::AnnealError;
pub use multistart::{
    MultiStart, MultiStartResult, RunPhase, RunSummary, initial_run_seed, refine_run_seed,
};
pub use result::{
    AnnealResult, Counters, Improvement, Progress, ProgressEvent, StageCounts, StageSummary,
    Termination, Timing,
};
pub use rng::derive_seed;
pub use settings::{AnnealSettings, Bounds, MAX_BATCH_SIZE};
pub use state::AnnealState;
