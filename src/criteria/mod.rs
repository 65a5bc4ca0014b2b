//! Performance criteria (seed Ch. 6, SPEC §5) as integrands over the revolution.
//!
//! A criterion is `J = Σ_terms weight · ∫ g_term dt`. Each term implements [`Criterion`]: its
//! integrand's value at one collocation point and the analytic gradient with respect to that
//! point's variables, in the order of the term's declared dependencies (its sparsity). The
//! built-in terms are combined by a [`CriterionConfig`] (TOML, no recompiling); a researcher's
//! own term is any type implementing the trait (see `examples/custom_criterion.rs`).
//!
//! The term kinds a TOML may name are registered in [`builtin::BUILT_IN`] (see [`registry`]);
//! their table is in `docs/CRITERIA.md`.

pub mod builtin;
pub mod channels;
pub mod check;
pub mod config;
pub mod error;
pub mod registry;

pub use channels::{CurveReference, tracked_channel};
pub use config::{CriterionConfig, HessianChoice, TermConfig};
pub use error::{ChannelError, CriterionError};

// The point model the terms are written against (its own module, below criteria and ocp).
use crate::model::ModelParameter;
pub use crate::point::{PointLayout, PointState};
use crate::system::System;

/// One term of a criterion.
pub trait Criterion: Send + Sync {
    /// Name used in reports.
    fn name(&self) -> String;
    /// Local point variables the integrand may depend on (its gradient's sparsity).
    fn dependencies(&self, system: &System, layout: &PointLayout) -> Vec<usize>;
    /// The integrand at one point; writes ∂g/∂x in the order of `dependencies`.
    fn integrand(&self, point: &PointState, grad: &mut [f64]) -> f64;
    /// Pairs (j, k) of local variables where ∇²g may be nonzero (for the exact Hessian of the
    /// collocation Lagrangian). `None` (default): no second derivatives — a criterion with such
    /// a term is solved with the limited-memory Hessian approximation.
    fn hessian_pairs(
        &self,
        _system: &System,
        _layout: &PointLayout,
    ) -> Option<Vec<(usize, usize)>> {
        None
    }
    /// Add `factor · ∇²g` at one point into `h` (only the pairs of `hessian_pairs`).
    fn add_hessian(&self, _point: &PointState, _factor: f64, _h: &mut LocalHessian) {}
    /// The integrand's derivative with respect to the model parameter `p` at one point, with
    /// the point's variables held fixed: ∂g/∂p is returned and ∂(∂g/∂x)/∂p (the mixed second
    /// derivative) written into `grad` in the order of `dependencies`. Used by the
    /// post-optimal sensitivity analysis ([`crate::sensitivity`]); `p` changes the model as
    /// [`ModelParameter::with_value`] defines. `None` (default): not provided, and
    /// `pedalopt sensitivity` refuses `p` for a criterion with this term.
    fn parameter_derivative(
        &self,
        _point: &PointState,
        _p: ModelParameter,
        _grad: &mut [f64],
    ) -> Option<f64> {
        None
    }
}

/// A dense symmetric matrix over one point's variables (lower triangle stored), into which
/// second derivatives are accumulated.
#[derive(Debug, Clone)]
pub struct LocalHessian {
    n: usize,
    data: Vec<f64>,
    /// With [`LocalHessian::tracking_writes`]: which entries a term wrote (even a zero), for
    /// the pattern check of `criteria::check`; `None` in the solve path.
    written: Option<Vec<bool>>,
}

impl LocalHessian {
    pub fn new(n: usize) -> Self {
        LocalHessian {
            n,
            data: vec![0.0; n * n],
            written: None,
        }
    }
    /// A matrix that also records which entries are written (for pattern checks).
    pub fn tracking_writes(n: usize) -> Self {
        LocalHessian {
            written: Some(vec![false; n * n]),
            ..LocalHessian::new(n)
        }
    }
    /// Whether (j, k) was written (always false unless made by [`LocalHessian::tracking_writes`]).
    pub fn was_written(&self, j: usize, k: usize) -> bool {
        let (r, c) = if j >= k { (j, k) } else { (k, j) };
        self.written.as_ref().is_some_and(|w| w[r * self.n + c])
    }
    pub fn size(&self) -> usize {
        self.n
    }
    pub fn clear(&mut self) {
        self.data.iter_mut().for_each(|v| *v = 0.0);
    }
    /// Add `v` to the (j, k) = (k, j) element.
    #[inline]
    pub fn add(&mut self, j: usize, k: usize, v: f64) {
        let (r, c) = if j >= k { (j, k) } else { (k, j) };
        self.data[r * self.n + c] += v;
        if let Some(w) = &mut self.written {
            w[r * self.n + c] = true;
        }
    }
    /// The (j, k) element.
    #[inline]
    pub fn get(&self, j: usize, k: usize) -> f64 {
        let (r, c) = if j >= k { (j, k) } else { (k, j) };
        self.data[r * self.n + c]
    }
    /// Add `factor · block` for a symmetric dense block over local variables `map`.
    pub fn add_block<const N: usize>(
        &mut self,
        map: &[usize; N],
        block: &[[f64; N]; N],
        factor: f64,
    ) {
        for a in 0..N {
            for b in a..N {
                let v = block[a][b];
                if let Some(w) = &mut self.written {
                    let (r, c) = if map[a] >= map[b] {
                        (map[a], map[b])
                    } else {
                        (map[b], map[a])
                    };
                    w[r * self.n + c] = true;
                }
                if v != 0.0 {
                    if map[a] == map[b] && a != b {
                        self.add(map[a], map[b], 2.0 * factor * v);
                    } else {
                        self.add(map[a], map[b], factor * v);
                    }
                }
            }
        }
    }
}

/// All pairs (j ≥ k) of a group of local variables.
pub fn all_pairs(vars: &[usize]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (a, &j) in vars.iter().enumerate() {
        for &k in &vars[..=a] {
            out.push(if j >= k { (j, k) } else { (k, j) });
        }
    }
    out
}

/// A weighted term of an assembled criterion.
pub struct WeightedTerm {
    pub weight: f64,
    pub term: Box<dyn Criterion>,
}
