//! The NLP layer: the solver-agnostic problem trait ([`NlpProblem`]), the transcribed
//! collocation problem as an [`NlpProblem`] with scaling and named diagnostics
//! ([`CollocationNlp`]) and whole-problem derivative checks ([`check`], behind
//! `pedalopt check-derivatives`). The column-coloured finite-difference Jacobian that the
//! tests and `benches/collocation.rs` compare against is test code and lives with the tests
//! (`tests/support/fd_jacobian.rs`).

pub mod check;
mod collocation;
pub use collocation::CollocationNlp;

/// A [`CollocationNlp`] that cannot be built from its parts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NlpError {
    /// The initial guess does not have one value per NLP variable.
    #[error("initial guess has {got} values; the NLP has {expected} variables")]
    InitialGuessLength { got: usize, expected: usize },
}

/// A smooth NLP  min f(x)  s.t.  g_l <= g(x) <= g_u,  x_l <= x <= x_u.
///
/// Dimensions: `n = num_variables()`, `m = num_constraints()`. Every slice passed to a method
/// has the matching length: `n` for `x`, `grad`, `x_lower`, `x_upper`; `m` for `g`, `g_lower`,
/// `g_upper`; and `jacobian_structure().len()` for the Jacobian `values`.
///
/// Infinite bounds are written as `f64::NEG_INFINITY` / `f64::INFINITY`. Ipopt also treats any
/// bound with `|b| >= 1e19` as infinite. Set `g_lower[i] == g_upper[i]` for an equality
/// constraint, and `x_lower[j] == x_upper[j]` to fix a variable.
///
/// An evaluation method reports failure by returning `None` / `false`, for example when the
/// model is undefined at `x`. Ipopt then cuts the line-search step back. A failure at the
/// starting point ends the solve with a failure status. Non-finite values (NaN, ±∞) in a result
/// are treated as failures too. Evaluation methods may panic: the adapter catches the panic,
/// records it in [`SolveReport::callback_error`] and stops the solve. The problem is not called
/// again after that.
pub trait NlpProblem {
    /// `n`, the number of variables (at least 1).
    fn num_variables(&self) -> usize;
    /// `m`, the number of constraints (may be 0).
    fn num_constraints(&self) -> usize;
    /// Fill the variable and constraint bounds. The slices come pre-filled with −∞ (lower) and
    /// +∞ (upper), so only finite bounds need writing. NaN is rejected, and so is
    /// `lower > upper`.
    fn bounds(
        &self,
        x_lower: &mut [f64],
        x_upper: &mut [f64],
        g_lower: &mut [f64],
        g_upper: &mut [f64],
    );
    /// Fill the starting point. `x` comes pre-filled with zeros. Every entry must be finite.
    /// Ipopt moves points that lie on or outside a bound slightly into the interior.
    fn initial_point(&self, x: &mut [f64]);
    /// Sparsity of the constraint Jacobian, fixed for the whole solve: (row, col) pairs, 0-based.
    ///
    /// `row < m`, `col < n`. Called once per solve. Avoid duplicate pairs: Ipopt's triplet format
    /// adds up duplicate entries, and nothing here relies on that.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// `new_x` is true when x differs from the previous call of any eval method (caching allowed).
    fn objective(&mut self, x: &[f64], new_x: bool) -> Option<f64>;
    /// Gradient of the objective, dense, length `n`.
    fn objective_gradient(&mut self, x: &[f64], new_x: bool, grad: &mut [f64]) -> bool;
    /// Constraint values `g(x)`, length `m`.
    fn constraints(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool;
    /// Values in the order of `jacobian_structure`.
    fn jacobian_values(&mut self, x: &[f64], new_x: bool, values: &mut [f64]) -> bool;
    /// Optional scaling: objective factor and per-variable / per-constraint factors (Ipopt user-scaling).
    ///
    /// When this returns `Some` and [`IpoptSettings::nlp_scaling_method`] is `None`, the adapter
    /// selects Ipopt's `user-scaling`. An explicit scaling method takes precedence, and then the
    /// variable and constraint factors returned here are unused.
    fn scaling(&self) -> Option<NlpScaling> {
        None
    }
    /// Sparsity of the Hessian of the Lagrangian `σ ∇²f + Σ λ_i ∇²g_i`, lower triangle
    /// (row ≥ col), fixed for the solve; `None` (default) = not available, and the solver uses
    /// a limited-memory quasi-Newton approximation.
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        None
    }
    /// Values of the Hessian of the Lagrangian with objective factor σ and constraint
    /// multipliers λ, in the order of `hessian_structure`.
    fn hessian_values(
        &mut self,
        _x: &[f64],
        _new_x: bool,
        _objective_factor: f64,
        _lambda: &[f64],
        _values: &mut [f64],
    ) -> bool {
        false
    }
}

/// User scaling in Ipopt's sense. The solver works with `objective * f(x)`, `variables[j] * x[j]`
/// and `constraints[i] * g_i(x)`.
#[derive(Debug, Clone, PartialEq)]
pub struct NlpScaling {
    /// Objective factor: finite and nonzero. A negative factor makes Ipopt maximise.
    pub objective: f64,
    /// Per-variable factors (length `n`, finite, > 0). `None` leaves the variables unscaled.
    pub variables: Option<Vec<f64>>,
    /// Per-constraint factors (length `m`, finite, > 0). `None` leaves the constraints unscaled.
    pub constraints: Option<Vec<f64>>,
}

impl Default for NlpScaling {
    fn default() -> Self {
        Self {
            objective: 1.0,
            variables: None,
            constraints: None,
        }
    }
}
