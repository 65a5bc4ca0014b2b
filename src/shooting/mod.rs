//! Forward shooting with simulated annealing: the historical method (Neptune & Hull 1998; the
//! seed's Study One) kept as an independent cross-check of the collocation results.
//!
//! - [`params`]: the parameter vector — per muscle onset, offset [deg of the revolution] and
//!   magnitude, right leg; the left leg is the right shifted by half a cycle (or has its own
//!   blocks) — and its block excitation.
//! - [`objective`]: [`ShootingProblem`] — simulate `revolutions` (4) revolutions from the
//!   start state and score the last one (seed eq. 6.1):
//!   `J = γ1·OC + γ2·pen_cadence + γ3·pen_power + γ4·pen_final_crank_angle (+ γ5·pen_passive)`,
//!   where OC is the criterion with **the same term definitions as collocation**
//!   ([`crate::criteria`]), each integrand evaluated at every sample of the simulated
//!   revolution (point vector with τ = the net joint moments the simulator applied) and
//!   integrated by the trapezoid rule; pen4 (passive joint moments) is the criterion's own term
//!   where it has one (non-tracking presets) and is then not added again. A failed simulation
//!   scores a large finite penalty.
//! - [`config`]: weights and settings (`[shooting]` TOML), defaults documented there.
//! - [`protocol`]: the seed's multi-start protocol (4 guesses × 2 runs, then 2 runs from the
//!   best point), runs in parallel with rayon, with a resumable protocol checkpoint.
//!
//! Reproducibility: an evaluation is a pure function of the parameter vector, the annealer's
//! random numbers depend only on (seed, evaluation index), and the protocol's runs do not
//! depend on thread count or timing. The same seed with the same evaluation budget gives
//! identical results (a budget in seconds does not).
//!
//! Depends on `model`, `system`, `simulate`, `criteria`, `reference`, `annealing` — never on
//! `transcription`, `nlp`, `solver`, `ocp` or `solve`.

pub mod config;
pub mod objective;
pub mod params;
pub mod protocol;

pub use config::{
    LegMode, PenaltyWeights, ShootingConfig, StartSettings, shooting_anneal_defaults,
};
pub use objective::{
    Evaluation, Outcome, Penalties, RevolutionScore, ShootingProblem, ShootingProblemError,
    ShootingSimulationError, TermScore, point_vector, reference_start_feet, wrap_angle,
};
pub use params::BlockParameters;
pub use protocol::{
    ProtocolCheckpoint, ProtocolError, ProtocolOptions, ProtocolOutcome, RunSlot, RunTiming,
    run_protocol,
};
