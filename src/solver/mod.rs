//! NLP solver: the Ipopt adapter ([`IpoptSolver`], [`solve`]) for any [`NlpProblem`] (the
//! solver-agnostic trait lives in `crate::nlp`, re-exported here).
//!
//! # Why our own thin Ipopt FFI
//!
//! We bind Ipopt's C interface (`IpStdCInterface.h`, about ten functions) ourselves in `ffi`
//! (`src/solver/ffi.rs`), link the system's shared `libipopt` (`build.rs`, via `pkg-config`),
//! and wrap it safely in [`ipopt`]. The existing crates did not fit:
//!
//! - `ipopt-sys` 0.6 links Ipopt and its whole dependency chain statically. That fails on Debian,
//!   which ships a `libipopt.a` that cannot be linked statically together with MUMPS, BLAS and
//!   gfortran.
//! - The `ipopt` 0.6 crate builds on top of that. It also needs cmake, a C++ compiler and
//!   libclang at build time, and prints `dbg!` lines on every solve.
//!
//! The target is Debian's Ipopt 3.11.9 with MUMPS (`apt-get install coinor-libipopt-dev
//! pkg-config`).
//!
//! # Hessian
//!
//! Problems that return a structure from [`NlpProblem::hessian_structure`] (the lower triangle
//! of the Hessian of the Lagrangian) get Ipopt's exact-Hessian mode, with `eval_h` filled by
//! [`NlpProblem::hessian_values`]; the others, or any problem with
//! `IpoptSettings::limited_memory`, use the limited-memory (L-BFGS) approximation. The
//! option `hessian_approximation` itself is reserved (set through the settings).
//!
//! # Threads
//!
//! MUMPS is not thread-safe, and Ipopt 3.11 does not guard it (a mutex was only added in Ipopt
//! 3.14). So solves in one process run one after another behind a global lock; independent
//! solves run in parallel in separate processes (`pedalopt study --jobs`,
//! `crate::studies::report::run_jobs`). Calling `solve`
//! from inside a callback of a running solve returns [`SolverError::NestedSolve`] instead of
//! deadlocking.

mod ffi;
pub mod ipopt;
pub mod process;

pub use ipopt::{
    AlgorithmMode, CallbackError, DerivativeTest, EvalTimes, IPOPT_VERSION, IpoptOption,
    IpoptSettings, IpoptSolver, IterationInfo, MuStrategy, Multipliers, NlpScalingMethod,
    SolveReport, SolveStatus, solve, solve_from,
};

pub use crate::nlp::{NlpProblem, NlpScaling};

/// Invalid input to a solve: settings or problem definition. A solve that runs and fails
/// (infeasible, iteration limit, evaluation errors, ...) is **not** an error. It is an `Ok`
/// [`SolveReport`] whose [`SolveStatus`] tells what happened.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// A typed setting or an extra option failed our own validation.
    #[error("invalid solver option `{name}`: {reason}")]
    InvalidOption { name: String, reason: String },
    /// Ipopt refused the option: unknown name, wrong type (string/integer/number), or value out
    /// of range.
    #[error(
        "Ipopt rejected option `{name}` = {value} (unknown option name, wrong value type, or invalid value)"
    )]
    OptionRejected { name: String, value: String },
    /// The problem has no variables.
    #[error("the problem has no variables (Ipopt needs n >= 1)")]
    NoVariables,
    /// A size does not fit Ipopt's 32-bit `Index`.
    #[error("{what} = {value} exceeds Ipopt's index range ({})", i32::MAX)]
    TooLarge { what: &'static str, value: usize },
    /// A provided vector has the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    DimensionMismatch {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// There are constraints but no Jacobian entries. Ipopt rejects that problem definition.
    #[error("the problem has {m} constraints but an empty Jacobian structure")]
    EmptyJacobian { m: usize },
    /// A Jacobian structure entry lies outside the `m × n` matrix.
    #[error(
        "Jacobian structure entry {entry} = (row {row}, col {col}) is outside the {m} x {n} constraint Jacobian"
    )]
    JacobianEntryOutOfRange {
        entry: usize,
        row: usize,
        col: usize,
        m: usize,
        n: usize,
    },
    /// A bound is NaN, or lies on the wrong side of infinity (a lower bound of +∞ or an upper
    /// bound of −∞). `which` is `x_lower`, `x_upper`, `g_lower` or `g_upper`.
    #[error("{which}[{index}] = {value} is not a valid bound")]
    InvalidBound {
        which: &'static str,
        index: usize,
        value: f64,
    },
    /// `x_lower[index] > x_upper[index]`.
    #[error("variable {index}: lower bound {lower} > upper bound {upper}")]
    InvertedVariableBounds {
        index: usize,
        lower: f64,
        upper: f64,
    },
    /// `g_lower[index] > g_upper[index]`.
    #[error("constraint {index}: lower bound {lower} > upper bound {upper}")]
    InvertedConstraintBounds {
        index: usize,
        lower: f64,
        upper: f64,
    },
    /// A Hessian structure entry is outside the matrix or above the diagonal (the structure
    /// must list the lower triangle, row ≥ col).
    #[error(
        "Hessian structure entry {entry} = (row {row}, col {col}) is not in the lower triangle of the {n} x {n} Hessian"
    )]
    HessianEntryInvalid {
        entry: usize,
        row: usize,
        col: usize,
        n: usize,
    },
    /// A starting multiplier is non-finite (or a bound multiplier negative). `which` is
    /// `g`, `x_lower` or `x_upper`.
    #[error(
        "initial multiplier {which}[{index}] = {value} is invalid (finite, and >= 0 for bounds)"
    )]
    InvalidInitialMultiplier {
        which: &'static str,
        index: usize,
        value: f64,
    },
    /// The starting point has a non-finite entry.
    #[error("initial point x[{index}] = {value} is not finite")]
    NonFiniteInitialPoint { index: usize, value: f64 },
    /// A scaling factor is invalid. `factor` is `objective`, `variables[j]` or `constraints[i]`.
    #[error("scaling factor {factor} = {value} is invalid: it must be {requirement}")]
    InvalidScaling {
        factor: String,
        value: f64,
        requirement: &'static str,
    },
    /// Ipopt could not open the requested output file.
    #[error("Ipopt could not open output file `{path}`")]
    OutputFile { path: std::path::PathBuf },
    /// `CreateIpoptProblem` returned NULL despite our checks.
    #[error("Ipopt rejected the problem definition (CreateIpoptProblem returned NULL)")]
    CreateFailed,
    /// `solve` was called from inside a callback of a running solve on the same thread.
    #[error("solve() called from inside a solver callback; Ipopt/MUMPS solves cannot be nested")]
    NestedSolve,
}
