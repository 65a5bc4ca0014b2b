//! Finite-difference constraint Jacobian by column colouring (Curtis–Powell–Reid): a
//! **comparison mode** for benchmarks and checks. The default solve path never uses it; it
//! exists to measure what hand-derived sparse Jacobians buy over the finite differences that
//! OpenSim-based collocation relies on (SPEC §10).
//!
//! Columns that share no row of the sparsity pattern are perturbed together, so one Jacobian
//! costs `n_colours` (forward) or `2 · n_colours` (central) evaluations of `g(x)` instead of
//! `n` or `2n`. Within a colour, every nonzero `(r, j)` is recovered from `g_r` alone because
//! no other column of that colour touches row r. The colouring is greedy in column order
//! (each column takes the smallest colour not used by a column it shares a row with).
//!
//! The values come out in the order of the given pattern (for a [`Transcription`], the order
//! of [`Transcription::jacobian_structure`]), so they compare and time directly against
//! [`Transcription::jacobian_values`].
//!
//! Steps: `h_j = c · s_j` with `s_j` the variable's typical magnitude ([`Dae::variable_scale`])
//! and `c = ∛ε ≈ 6e-6` (central, error O(h²) + O(ε/h)) or `√ε ≈ 1.5e-8` (forward, error
//! O(h) + O(ε/h)). The exactly representable difference `(x + h) − x` is used as the divisor.

use pedalopt::nlp::{CollocationNlp, NlpProblem, NlpScaling};
use pedalopt::transcription::{Dae, Transcription};

/// Forward or central differences.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FdScheme {
    /// `(g(x + h e_S) − g(x)) / h`: one evaluation per colour plus one at x.
    Forward,
    /// `(g(x + h e_S) − g(x − h e_S)) / 2h`: two evaluations per colour.
    Central,
}

impl FdScheme {
    /// Relative step `c` (multiplied by the variable scale).
    pub fn relative_step(self) -> f64 {
        match self {
            FdScheme::Forward => f64::EPSILON.sqrt(),
            FdScheme::Central => f64::EPSILON.cbrt(),
        }
    }
}

/// Greedy colouring of the columns of a sparsity pattern: `colour[j]` for every column, such
/// that two columns with a common row never share a colour.
pub fn colour_columns(n_cols: usize, n_rows: usize, pattern: &[(usize, usize)]) -> Vec<usize> {
    let mut row_cols: Vec<Vec<usize>> = vec![Vec::new(); n_rows];
    let mut col_rows: Vec<Vec<usize>> = vec![Vec::new(); n_cols];
    for &(r, c) in pattern {
        row_cols[r].push(c);
        col_rows[c].push(r);
    }
    const NONE: usize = usize::MAX;
    let mut colour = vec![NONE; n_cols];
    // forbidden[k] == j ⇔ colour k is taken by a neighbour of column j.
    let mut forbidden: Vec<usize> = Vec::new();
    for j in 0..n_cols {
        for &r in &col_rows[j] {
            for &k in &row_cols[r] {
                let ck = colour[k];
                if ck != NONE {
                    forbidden[ck] = j;
                }
            }
        }
        let c = (0..forbidden.len())
            .find(|&c| forbidden[c] != j)
            .unwrap_or_else(|| {
                forbidden.push(NONE);
                forbidden.len() - 1
            });
        colour[j] = c;
    }
    colour
}

/// One nonzero to recover within a colour group.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// Position in the pattern (= in the values array).
    slot: usize,
    row: usize,
    col: usize,
}

/// A coloured finite-difference Jacobian for a fixed pattern and fixed steps.
#[derive(Debug, Clone)]
pub struct FdJacobian {
    pub scheme: FdScheme,
    n: usize,
    m: usize,
    nnz: usize,
    /// Step of every column.
    steps: Vec<f64>,
    /// Columns of each colour.
    groups: Vec<Vec<usize>>,
    /// Nonzeros of each colour.
    entries: Vec<Vec<Entry>>,
    xp: Vec<f64>,
    gp: Vec<f64>,
    gm: Vec<f64>,
}

impl FdJacobian {
    /// For `g: Rⁿ → Rᵐ` with the given pattern; `steps[j]` is the step of column j.
    pub fn new(
        n: usize,
        m: usize,
        pattern: &[(usize, usize)],
        steps: Vec<f64>,
        scheme: FdScheme,
    ) -> Result<Self, String> {
        if steps.len() != n {
            return Err(format!("{} steps for {n} variables", steps.len()));
        }
        if let Some((j, h)) = steps
            .iter()
            .enumerate()
            .find(|(_, h)| !(h.is_finite() && **h > 0.0))
        {
            return Err(format!("step {j} = {h} is not positive"));
        }
        if let Some(&(r, c)) = pattern.iter().find(|&&(r, c)| r >= m || c >= n) {
            return Err(format!(
                "pattern entry ({r}, {c}) outside the {m} x {n} Jacobian"
            ));
        }
        let colour = colour_columns(n, m, pattern);
        let n_colours = colour.iter().map(|&c| c + 1).max().unwrap_or(0);
        let mut groups = vec![Vec::new(); n_colours];
        for (j, &c) in colour.iter().enumerate() {
            groups[c].push(j);
        }
        let mut entries = vec![Vec::new(); n_colours];
        for (slot, &(row, col)) in pattern.iter().enumerate() {
            entries[colour[col]].push(Entry { slot, row, col });
        }
        Ok(FdJacobian {
            scheme,
            n,
            m,
            nnz: pattern.len(),
            steps,
            groups,
            entries,
            xp: vec![0.0; n],
            gp: vec![0.0; m],
            gm: vec![0.0; m],
        })
    }

    /// For a transcription: its pattern, steps `relative_step · variable_scale`.
    pub fn for_transcription<D: Dae>(t: &Transcription<D>, scheme: FdScheme) -> Self {
        let nv = t.n_vars;
        let c = scheme.relative_step();
        let steps = (0..t.n_x())
            .map(|j| c * t.dae.variable_scale(j % nv))
            .collect();
        FdJacobian::new(t.n_x(), t.n_g(), &t.jacobian_structure(), steps, scheme)
            .expect("a transcription's own pattern is valid")
    }

    /// Dimensions `(m, n)` of the Jacobian.
    pub fn shape(&self) -> (usize, usize) {
        (self.m, self.n)
    }

    pub fn n_colours(&self) -> usize {
        self.groups.len()
    }

    /// Evaluations of g per Jacobian.
    pub fn evaluations_per_jacobian(&self) -> usize {
        match self.scheme {
            FdScheme::Forward => self.n_colours() + 1,
            FdScheme::Central => 2 * self.n_colours(),
        }
    }

    /// Jacobian values (pattern order) of `g` at `x`. `g(x, out)` returns false when it cannot
    /// evaluate; then this returns false too.
    pub fn values(
        &mut self,
        x: &[f64],
        g: &mut dyn FnMut(&[f64], &mut [f64]) -> bool,
        values: &mut [f64],
    ) -> bool {
        assert_eq!(x.len(), self.n, "x has the wrong length");
        assert_eq!(values.len(), self.nnz, "values has the wrong length");
        self.xp.copy_from_slice(x);
        if self.scheme == FdScheme::Forward && !g(x, &mut self.gm) {
            return false;
        }
        let mut ok = true;
        for (cols, entries) in self.groups.iter().zip(&self.entries) {
            for &j in cols {
                self.xp[j] = x[j] + self.steps[j];
            }
            ok &= g(&self.xp, &mut self.gp);
            if self.scheme == FdScheme::Central {
                for &j in cols {
                    self.xp[j] = x[j] - self.steps[j];
                }
                ok &= g(&self.xp, &mut self.gm);
            }
            for e in entries {
                let d = match self.scheme {
                    FdScheme::Forward => (x[e.col] + self.steps[e.col]) - x[e.col],
                    FdScheme::Central => {
                        (x[e.col] + self.steps[e.col]) - (x[e.col] - self.steps[e.col])
                    }
                };
                values[e.slot] = (self.gp[e.row] - self.gm[e.row]) / d;
            }
            for &j in cols {
                self.xp[j] = x[j];
            }
            if !ok {
                return false;
            }
        }
        values.iter().all(|v| v.is_finite())
    }

    /// Jacobian values of a transcription's constraints at `x`. Leaves the transcription's
    /// point cache invalidated (it last saw a perturbed point).
    pub fn transcription_values<D: Dae>(
        &mut self,
        t: &mut Transcription<D>,
        x: &[f64],
        values: &mut [f64],
    ) -> bool {
        let ok = self.values(x, &mut |xx, gg| t.constraints(xx, true, gg), values);
        t.invalidate();
        ok
    }
}

/// A [`CollocationNlp`] whose constraint Jacobian comes from [`FdJacobian`] instead of the
/// hand-derived one; everything else (bounds, objective, gradient, Hessian, scaling) is
/// delegated. For comparisons only.
pub struct FdJacobianNlp<D: Dae> {
    pub inner: CollocationNlp<D>,
    pub fd: FdJacobian,
}

impl<D: Dae> FdJacobianNlp<D> {
    pub fn new(inner: CollocationNlp<D>, scheme: FdScheme) -> Self {
        let fd = FdJacobian::for_transcription(&inner.transcription, scheme);
        FdJacobianNlp { inner, fd }
    }
}

impl<D: Dae> NlpProblem for FdJacobianNlp<D> {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        self.inner.bounds(xl, xu, gl, gu);
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn objective(&mut self, x: &[f64], new_x: bool) -> Option<f64> {
        self.inner.objective(x, new_x)
    }
    fn objective_gradient(&mut self, x: &[f64], new_x: bool, grad: &mut [f64]) -> bool {
        self.inner.objective_gradient(x, new_x, grad)
    }
    fn constraints(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool {
        self.inner.constraints(x, new_x, g)
    }
    fn jacobian_values(&mut self, x: &[f64], _new_x: bool, values: &mut [f64]) -> bool {
        self.fd
            .transcription_values(&mut self.inner.transcription, x, values)
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.inner.hessian_structure()
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        new_x: bool,
        objective_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> bool {
        self.inner
            .hessian_values(x, new_x, objective_factor, lambda, values)
    }
    fn scaling(&self) -> Option<NlpScaling> {
        self.inner.scaling()
    }
}
