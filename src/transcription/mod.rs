//! Direct collocation of a DAE-constrained optimal control problem over a fixed duration:
//! trapezoidal or (separated) Hermite–Simpson transcription of any [`Dae`] into a sparse NLP.
//!
//! Nothing here knows about muscles or pedals: the pedaling problem (`crate::ocp`) and the
//! known-answer test problems implement [`Dae`]. This module owns the variable and constraint
//! layout, the defects, the quadrature and the assembly of the sparse Jacobian.
//!
//! # Layout
//!
//! The horizon `[0, T]` is split into `N` equal mesh intervals, `h = T / N`.
//!
//! *Points.* Every collocation point carries the complete vector of the DAE's point variables
//! (`n_v` of them: differential states, algebraic variables and controls alike).
//! - Trapezoidal: points are the mesh nodes.
//! - Hermite–Simpson: points alternate node, midpoint, node, … (`2k` = node k, `2k+1` = the
//!   midpoint of interval k).
//! - With [`Boundary::Periodic`] the last node is *identified* with the first: node N is node 0
//!   with each state shifted by its period offset (e.g. the crank angle by 2π), so there are
//!   `N` nodes (and `N` midpoints); with [`Boundary::Open`] there are `N + 1` nodes.
//!
//! *Variables* (point-major): `x[p · n_v + j]` = local variable `j` at point `p`;
//! `n_x = n_points · n_v`.
//!
//! *Constraints* (in this order):
//! 1. path constraints, point-major: `g[p · n_c + r]` = path constraint `r` at point `p`;
//! 2. defects, interval-major: for interval `k` and differential state `i`
//!    - trapezoidal: `x_i(k+1) − x_i(k) − h/2 (f_i(k) + f_i(k+1))`,
//!    - Hermite–Simpson, first the Simpson defect `x_i(k+1) − x_i(k) − h/6 (f_i(k) + 4 f_i(m) + f_i(k+1))`
//!      for all i, then the interpolation defect `x_i(m) − (x_i(k) + x_i(k+1))/2 − h/8 (f_i(k) − f_i(k+1))`
//!      for all i,
//!
//!    then (Hermite–Simpson only) one row per control `c` the DAE declares
//!    ([`DaeStructure::controls`]): `u_c(m) − (u_c(k) + u_c(k+1))/2` (piecewise-linear controls),
//!
//!    where `x_i(N) = x_i(0) + offset_i` when periodic;
//! 3. integral constraints: `(1/T) ∫ g_r dt` within bounds, one row each.
//!
//! *Objective*: `Σ_r weight_r ∫ g_r dt` over the objective integrands, with the scheme's
//! quadrature (trapezoid: node weights h; Hermite–Simpson: Simpson weights h/3 at nodes and
//! 2h/3 at midpoints, halved at the ends of an open horizon).
//!
//! *Hessian of the Lagrangian* (when the DAE provides point Hessians): block diagonal over the
//! points — every nonlinear term is local to one point (the defects are linear in the state
//! variables and in the derivative functions f_i, which are point functions). The weights of a
//! point's f_i are the defect multipliers times their quadrature coefficients.
//!
//! *Other meshes.* [`resample`] evaluates a solution at other times consistently with its
//! scheme (the initial guess of a finer mesh).
//!
//! The Jacobian is assembled by one routine that emits `(row, col, value)` contributions in a
//! fixed order; run once in structure mode it builds the (deduplicated) sparsity pattern and a
//! recipe of destination slots, and in value mode it accumulates into those slots.

mod assemble;
pub mod parameter;
pub mod resample;
pub use assemble::Transcription;
pub use parameter::{
    NlpParameterDerivative, ParameterDependence, ParametricDae, PointParameterDerivative,
};
pub use resample::{MeshSolution, ResampleError, resample};

/// The collocation scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    Trapezoidal,
    HermiteSimpson,
}

impl Scheme {
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Trapezoidal => "trapezoidal",
            Scheme::HermiteSimpson => "hermite-simpson",
        }
    }

    /// The scheme's name in prose (figure captions).
    pub fn description(self) -> &'static str {
        match self {
            Scheme::Trapezoidal => "trapezoidal",
            Scheme::HermiteSimpson => "Hermite–Simpson",
        }
    }
}

/// A scheme name other than `trapezoidal` or `hermite-simpson`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown scheme {0:?} (use trapezoidal or hermite-simpson)")]
pub struct UnknownScheme(pub String);

impl std::str::FromStr for Scheme {
    type Err = UnknownScheme;
    fn from_str(s: &str) -> Result<Self, UnknownScheme> {
        match s {
            "trapezoidal" => Ok(Scheme::Trapezoidal),
            "hermite-simpson" => Ok(Scheme::HermiteSimpson),
            _ => Err(UnknownScheme(s.to_owned())),
        }
    }
}

/// How the ends of the horizon are treated.
#[derive(Debug, Clone, PartialEq)]
pub enum Boundary {
    /// Node N ≡ node 0 with the given offsets added to the states (one per state).
    /// `anchors` fix local variables at node 0 to a value (e.g. the crank angle to 0, which
    /// removes the time-shift invariance of a periodic solution).
    Periodic {
        state_offsets: Vec<f64>,
        anchors: Vec<(usize, f64)>,
    },
    /// N + 1 nodes; the first and last nodes get their own variable bounds.
    Open {
        initial_lower: Vec<f64>,
        initial_upper: Vec<f64>,
        final_lower: Vec<f64>,
        final_upper: Vec<f64>,
    },
}

/// A transcription that cannot be built: its mesh, duration or boundary do not fit the DAE, or
/// the DAE's declared patterns name rows or variables it does not have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TranscriptionError {
    #[error("need at least 2 mesh intervals (got {0})")]
    TooFewIntervals(usize),
    #[error("duration must be positive (got {0})")]
    Duration(f64),
    #[error("periodic boundary needs {expected} state offsets (got {got})")]
    StateOffsets { expected: usize, got: usize },
    #[error("open boundary bounds must have {0} entries each")]
    OpenBoundaryLength(usize),
    /// A derivative-pattern entry (state i, variable j) out of range.
    #[error("derivative pattern entry ({0}, {1}) out of range")]
    DerivativePattern(usize, usize),
    /// A path-pattern entry (row r, variable j) out of range.
    #[error("path pattern entry ({0}, {1}) out of range")]
    PathPattern(usize, usize),
}

/// How an integrand enters the NLP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IntegrandRole {
    /// Adds `weight · ∫ g dt` to the objective.
    Objective { weight: f64 },
    /// Constrains the mean `(1/T) ∫ g dt` to `[lower, upper]`.
    Mean { lower: f64, upper: f64 },
}

/// Everything a DAE computes at one collocation point (values and derivatives in the order of
/// its declared patterns).
#[derive(Debug, Clone, Default)]
pub struct PointOutput {
    pub derivatives: Vec<f64>,
    pub derivative_jacobian: Vec<f64>,
    pub path: Vec<f64>,
    pub path_jacobian: Vec<f64>,
    pub integrands: Vec<f64>,
    pub integrand_gradients: Vec<Vec<f64>>,
}

/// The fixed structure of a [`Dae`]: its sizes, sparsity patterns, bounds and integrand roles —
/// everything that does not depend on a point's values, built once by the DAE and returned by
/// [`Dae::structure`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DaeStructure {
    /// Variables per collocation point.
    pub n_vars: usize,
    /// Local indices of the differential states (their defects follow this order).
    pub states: Vec<usize>,
    /// Local indices of the controls, whose Hermite–Simpson midpoint values are constrained to
    /// the mean of the neighbouring nodes' values (may be empty).
    pub controls: Vec<usize>,
    /// Sparsity of `∂f_i/∂x_j` as (state i, local variable j).
    pub derivative_pattern: Vec<(usize, usize)>,
    /// Sparsity of the path constraints' Jacobian (row r, local variable j).
    pub path_pattern: Vec<(usize, usize)>,
    /// Bounds (lower, upper) of the path constraints (equal for equalities); their length is
    /// the number of path constraints.
    pub path_bounds: (Vec<f64>, Vec<f64>),
    /// The integrands' roles and their gradient sparsity (local variables).
    pub integrand_roles: Vec<IntegrandRole>,
    pub integrand_patterns: Vec<Vec<usize>>,
    /// Bounds (lower, upper) on every point's variables.
    pub variable_bounds: (Vec<f64>, Vec<f64>),
    /// Sparsity of the Hessian of a weighted sum of the point's path constraints, state
    /// derivatives and integrands: (j, k) pairs of local variables with j ≥ k (duplicates
    /// allowed). `None`: no exact Hessian (the solver falls back to L-BFGS).
    pub hessian_pattern: Option<Vec<(usize, usize)>>,
}

impl DaeStructure {
    /// Number of path constraints.
    pub fn n_path(&self) -> usize {
        self.path_bounds.0.len()
    }
}

/// A DAE with path constraints and integrands, described point by point.
pub trait Dae: Sync {
    /// The fixed structure: sizes, patterns, bounds, integrand roles.
    fn structure(&self) -> &DaeStructure;
    /// Evaluate values and derivatives at one point. `false` = cannot evaluate (NaN etc.).
    fn evaluate(&self, x: &[f64], out: &mut PointOutput) -> bool;

    /// `Σ_r w_path[r] ∇²c_r + Σ_i w_der[i] ∇²f_i + Σ_q w_int[q] ∇²g_q` at one point, in the
    /// order of [`DaeStructure::hessian_pattern`] (overwrite `out`).
    fn hessian_values(
        &self,
        _x: &[f64],
        _w_path: &[f64],
        _w_der: &[f64],
        _w_int: &[f64],
        _out: &mut [f64],
    ) -> bool {
        false
    }

    /// Names for diagnostics.
    fn variable_name(&self, j: usize) -> String {
        format!("x{j}")
    }
    fn path_name(&self, r: usize) -> String {
        format!("path{r}")
    }
    fn integrand_name(&self, r: usize) -> String {
        format!("integral{r}")
    }
    /// Typical magnitudes used for scaling (variables, path constraints); default 1.
    fn variable_scale(&self, _j: usize) -> f64 {
        1.0
    }
    fn path_scale(&self, _r: usize) -> f64 {
        1.0
    }
}

/// Allocate a [`PointOutput`] sized for a DAE.
pub fn point_output_for(dae: &dyn Dae) -> PointOutput {
    PointOutput {
        derivatives: vec![0.0; dae.structure().states.len()],
        derivative_jacobian: vec![0.0; dae.structure().derivative_pattern.len()],
        path: vec![0.0; dae.structure().n_path()],
        path_jacobian: vec![0.0; dae.structure().path_pattern.len()],
        integrands: vec![0.0; dae.structure().integrand_roles.len()],
        integrand_gradients: dae
            .structure()
            .integrand_patterns
            .iter()
            .map(|p| vec![0.0; p.len()])
            .collect(),
    }
}
