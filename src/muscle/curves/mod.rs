//! Normalised muscle curves of the Umberger et al. (2003) Hill model, made smooth. Forces are
//! in units of F_max, lengths in L_opt (fibre) or in the element's strain at F_max (elastic
//! elements), velocities in L_opt/s (lengthening positive).
//!
//! One file per curve. Each curve is one type whose value, first and second derivative sit side
//! by side and share one primal computation, and each file tests its derivatives against
//! central finite differences (`crate::finite_diff::fd_reference`):
//!
//! | curve | type | file |
//! |---|---|---|
//! | isometric force–length F_iso(l̃), long-fibre factor h(l̃) | [`ForceLength`], [`LongFibreFactor`] | `force_length.rs` |
//! | force–velocity f(ṽ; F_iso, A) | [`ForceVelocity`] | `force_velocity.rs` |
//! | tendon (SEE) and parallel element (PEE): E(x) = sp(x)² over the normalised extension x | [`ElasticElement`], [`QuadraticElastic`] | `elastic.rs` |
//!
//! A new curve is a new file here (its type with value, first and second derivative, and its
//! test), its `mod` line and re-export below, and its use in the contraction model
//! (`super::contraction`: `VelocityIndependent::new` for the residual and its Jacobian,
//! `contraction_hessian` for the exact Hessian).

mod elastic;
mod force_length;
mod force_velocity;

pub use elastic::{ELASTIC_SLACK_WIDTH, ElasticElement, QuadraticElastic};
pub use force_length::{FORCE_LENGTH_FLOOR_WIDTH, ForceLength, LongFibreFactor};
pub use force_velocity::{FORCE_VELOCITY_JOIN_FRACTION, ForceVelocity, ForceVelocityEval};
