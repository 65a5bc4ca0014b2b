//! # pedalopt
//!
//! Trajectory optimisation for a planar, two-legged, 18-muscle musculoskeletal model of seated
//! pedaling (Gidley 2016, Chapters 6–7), by direct collocation with hand-derived sparse
//! derivatives and Ipopt, with forward shooting + simulated annealing kept as an independent
//! cross-check.
//!
//! Dependencies run one way:
//! `model` → `muscle`, `skeleton` → `simulate`, `transcription` → `nlp` → `solver`.
//! `shooting` and `annealing` never depend on `transcription`, `nlp` or `solver`.

// Index loops mirror the equations (matrix entries, per-joint sums); iterator chains would obscure
// the correspondence with the derivations in the doc comments.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod annealing;
pub mod commands;
pub mod criteria;
pub mod error;
pub mod finite_diff;
pub mod guess;
pub mod hash;
pub mod io;
pub mod model;
pub mod muscle;
pub mod nlp;
pub mod ocp;
pub mod outputs;
pub mod pathfit;
pub mod paths;
pub mod point;
pub mod reference;
pub mod reference_moments;
pub mod sensitivity;
pub mod shooting;
pub mod simulate;
pub mod skeleton;
pub mod smooth;
pub mod solve;
pub mod solver;
pub mod split;
pub mod strength;
pub mod studies;
pub mod sweep;
pub mod system;
pub mod transcription;
pub mod validation;

/// The unit tests' scratch directories (removed when the test passes): the integration tests'
/// guard, one file for both.
#[cfg(test)]
#[allow(dead_code)]
#[path = "../tests/support/scratch.rs"]
mod test_scratch;
