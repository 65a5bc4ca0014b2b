//! The transcribed NLP: bounds, constraint values, sparse Jacobian, objective and gradient.

use super::{
    Boundary, Dae, IntegrandRole, PointOutput, Scheme, TranscriptionError, point_output_for,
};
use std::collections::HashMap;

/// A [`Dae`] transcribed on a uniform mesh (see the module docs for the layout).
pub struct Transcription<D: Dae> {
    pub dae: D,
    pub scheme: Scheme,
    pub boundary: Boundary,
    pub n_intervals: usize,
    pub duration: f64,
    /// Mesh nodes carrying variables (N periodic, N + 1 open).
    pub n_nodes: usize,
    pub n_points: usize,
    pub n_vars: usize,
    pub n_states: usize,
    pub n_path: usize,
    /// Quadrature weight of every point [s].
    pub weights: Vec<f64>,
    /// For each state: (index into the derivative pattern, local variable).
    pub(super) state_deps: Vec<Vec<(usize, usize)>>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    recipe: Vec<u32>,
    pub(super) outputs: Vec<PointOutput>,
    /// Hessian of the Lagrangian: global structure (lower triangle) and, per point, the slots of
    /// its pattern entries; empty when the DAE has no Hessian.
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    hess_slots: Vec<Vec<u32>>,
    hess_scratch: Vec<f64>,
    /// Points evaluated at the current x?
    fresh: bool,
    ok: bool,
    /// Number of point evaluations done (for benchmarks).
    pub point_evaluations: usize,
}

impl<D: Dae> Transcription<D> {
    pub fn new(
        dae: D,
        scheme: Scheme,
        boundary: Boundary,
        n_intervals: usize,
        duration: f64,
    ) -> Result<Self, TranscriptionError> {
        if n_intervals < 2 {
            return Err(TranscriptionError::TooFewIntervals(n_intervals));
        }
        if !(duration.is_finite() && duration > 0.0) {
            return Err(TranscriptionError::Duration(duration));
        }
        let n_states = dae.structure().states.len();
        match &boundary {
            Boundary::Periodic { state_offsets, .. } if state_offsets.len() != n_states => {
                return Err(TranscriptionError::StateOffsets {
                    expected: n_states,
                    got: state_offsets.len(),
                });
            }
            Boundary::Open {
                initial_lower,
                initial_upper,
                final_lower,
                final_upper,
            } if [initial_lower, initial_upper, final_lower, final_upper]
                .iter()
                .any(|v| v.len() != dae.structure().n_vars) =>
            {
                return Err(TranscriptionError::OpenBoundaryLength(
                    dae.structure().n_vars,
                ));
            }
            _ => {}
        }
        let periodic = matches!(boundary, Boundary::Periodic { .. });
        let n_nodes = if periodic {
            n_intervals
        } else {
            n_intervals + 1
        };
        let n_points = match scheme {
            Scheme::Trapezoidal => n_nodes,
            Scheme::HermiteSimpson => n_nodes + n_intervals,
        };
        let h = duration / n_intervals as f64;
        let mut weights = vec![0.0; n_points];
        for k in 0..n_intervals {
            match scheme {
                Scheme::Trapezoidal => {
                    let b = if periodic {
                        (k + 1) % n_intervals
                    } else {
                        k + 1
                    };
                    weights[k] += 0.5 * h;
                    weights[b] += 0.5 * h;
                }
                Scheme::HermiteSimpson => {
                    let (a, m, b) = Self::hs_points(k, n_intervals, periodic);
                    weights[a] += h / 6.0;
                    weights[m] += 4.0 * h / 6.0;
                    weights[b] += h / 6.0;
                }
            }
        }
        let mut state_deps = vec![Vec::new(); n_states];
        for (idx, &(i, j)) in dae.structure().derivative_pattern.iter().enumerate() {
            if i >= n_states || j >= dae.structure().n_vars {
                return Err(TranscriptionError::DerivativePattern(i, j));
            }
            state_deps[i].push((idx, j));
        }
        for &(r, j) in &dae.structure().path_pattern {
            if r >= dae.structure().n_path() || j >= dae.structure().n_vars {
                return Err(TranscriptionError::PathPattern(r, j));
            }
        }
        let outputs = (0..n_points).map(|_| point_output_for(&dae)).collect();
        let mut t = Transcription {
            n_vars: dae.structure().n_vars,
            n_path: dae.structure().n_path(),
            dae,
            scheme,
            boundary,
            n_intervals,
            duration,
            n_nodes,
            n_points,
            n_states,
            weights,
            state_deps,
            jac_rows: Vec::new(),
            jac_cols: Vec::new(),
            recipe: Vec::new(),
            outputs,
            hess_rows: Vec::new(),
            hess_cols: Vec::new(),
            hess_slots: Vec::new(),
            hess_scratch: Vec::new(),
            fresh: false,
            ok: false,
            point_evaluations: 0,
        };
        t.build_structure();
        t.build_hessian_structure();
        Ok(t)
    }

    fn build_hessian_structure(&mut self) {
        let Some(pattern) = self
            .dae
            .structure()
            .hessian_pattern
            .as_deref()
            .map(|p| p.to_vec())
        else {
            return;
        };
        let nv = self.n_vars;
        let mut index: HashMap<(usize, usize), u32> = HashMap::new();
        for p in 0..self.n_points {
            let mut slots = Vec::with_capacity(pattern.len());
            for &(j, k) in &pattern {
                let (r, c) = if j >= k {
                    (p * nv + j, p * nv + k)
                } else {
                    (p * nv + k, p * nv + j)
                };
                let next = self.hess_rows.len() as u32;
                let slot = *index.entry((r, c)).or_insert_with(|| {
                    self.hess_rows.push(r);
                    self.hess_cols.push(c);
                    next
                });
                slots.push(slot);
            }
            self.hess_slots.push(slots);
        }
        self.hess_scratch = vec![0.0; pattern.len()];
    }

    /// Whether an exact Hessian of the Lagrangian is available.
    pub fn has_hessian(&self) -> bool {
        !self.hess_rows.is_empty()
    }

    /// Lower-triangular structure of the Hessian of the Lagrangian.
    pub fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.hess_rows
            .iter()
            .copied()
            .zip(self.hess_cols.iter().copied())
            .collect()
    }

    /// Hessian of `σ f + λᵀ g` in the order of `hessian_structure`.
    pub fn hessian_values(
        &mut self,
        x: &[f64],
        objective_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> bool {
        if !self.has_hessian() {
            return false;
        }
        values.fill(0.0);
        let nv = self.n_vars;
        let h = self.step();
        let nd = self.n_states;
        let roles = self.dae.structure().integrand_roles.to_vec();
        // Multipliers of the mean constraints, by integrand.
        let mut mean_lambda = vec![0.0; roles.len()];
        let mut row =
            self.n_points * self.n_path + self.n_intervals * self.defect_rows_per_interval();
        for (r, role) in roles.iter().enumerate() {
            if matches!(role, IntegrandRole::Mean { .. }) {
                mean_lambda[r] = lambda[row];
                row += 1;
            }
        }
        // Derivative-function weights per point from the defect multipliers.
        let mut w_der = vec![vec![0.0; nd]; self.n_points];
        for k in 0..self.n_intervals {
            let (a, m, b) = self.interval_points(k);
            for i in 0..nd {
                match m {
                    None => {
                        let l = lambda[self.defect_row(k, i, false)];
                        w_der[a][i] += -0.5 * h * l;
                        w_der[b][i] += -0.5 * h * l;
                    }
                    Some(m) => {
                        let ls = lambda[self.defect_row(k, i, false)];
                        let li = lambda[self.defect_row(k, i, true)];
                        w_der[a][i] += -h / 6.0 * ls - h / 8.0 * li;
                        w_der[m][i] += -4.0 * h / 6.0 * ls;
                        w_der[b][i] += -h / 6.0 * ls + h / 8.0 * li;
                    }
                }
            }
        }
        let mut w_int = vec![0.0; roles.len()];
        for p in 0..self.n_points {
            for (r, role) in roles.iter().enumerate() {
                w_int[r] = match role {
                    IntegrandRole::Objective { weight } => {
                        objective_factor * weight * self.weights[p]
                    }
                    IntegrandRole::Mean { .. } => mean_lambda[r] * self.weights[p] / self.duration,
                };
            }
            let w_path = &lambda[p * self.n_path..(p + 1) * self.n_path];
            if !self.dae.hessian_values(
                &x[p * nv..(p + 1) * nv],
                w_path,
                &w_der[p],
                &w_int,
                &mut self.hess_scratch,
            ) {
                return false;
            }
            for (idx, &slot) in self.hess_slots[p].iter().enumerate() {
                values[slot as usize] += self.hess_scratch[idx];
            }
        }
        values.iter().all(|v| v.is_finite())
    }

    /// Points of Hermite–Simpson interval k: (node k, midpoint k, node k+1).
    fn hs_points(k: usize, n: usize, periodic: bool) -> (usize, usize, usize) {
        let a = 2 * k;
        let b = if periodic && k + 1 == n {
            0
        } else {
            2 * (k + 1)
        };
        (a, 2 * k + 1, b)
    }

    pub fn is_periodic(&self) -> bool {
        matches!(self.boundary, Boundary::Periodic { .. })
    }

    /// Mesh interval length.
    pub fn step(&self) -> f64 {
        self.duration / self.n_intervals as f64
    }

    /// Point index of mesh node k (k = N maps to 0 when periodic).
    pub fn node_point(&self, k: usize) -> usize {
        let k = if self.is_periodic() {
            k % self.n_nodes
        } else {
            k
        };
        match self.scheme {
            Scheme::Trapezoidal => k,
            Scheme::HermiteSimpson => 2 * k,
        }
    }

    /// (start point, midpoint if any, end point) of interval k.
    pub(super) fn interval_points(&self, k: usize) -> (usize, Option<usize>, usize) {
        match self.scheme {
            Scheme::Trapezoidal => (self.node_point(k), None, self.node_point(k + 1)),
            Scheme::HermiteSimpson => {
                let (a, m, b) = Self::hs_points(k, self.n_intervals, self.is_periodic());
                (a, Some(m), b)
            }
        }
    }

    /// Time of every point.
    pub fn point_times(&self) -> Vec<f64> {
        let h = self.step();
        (0..self.n_points)
            .map(|p| match self.scheme {
                Scheme::Trapezoidal => p as f64 * h,
                Scheme::HermiteSimpson => p as f64 * 0.5 * h,
            })
            .collect()
    }

    /// Does the end point of interval k wrap to point 0 (so state offsets apply)?
    fn wraps(&self, k: usize) -> bool {
        self.is_periodic() && k + 1 == self.n_intervals
    }

    /// The point vectors of `x` (one per point, in point order).
    pub fn point_vectors(&self, x: &[f64]) -> Vec<Vec<f64>> {
        x.chunks_exact(self.n_vars)
            .take(self.n_points)
            .map(<[f64]>::to_vec)
            .collect()
    }

    pub fn n_x(&self) -> usize {
        self.n_points * self.n_vars
    }

    pub(super) fn defect_rows_per_interval(&self) -> usize {
        match self.scheme {
            Scheme::Trapezoidal => self.n_states,
            Scheme::HermiteSimpson => 2 * self.n_states + self.dae.structure().controls.len(),
        }
    }

    /// Row of the control-interpolation constraint of control `c` in interval k (HS only).
    fn control_row(&self, k: usize, c: usize) -> usize {
        self.n_points * self.n_path + k * self.defect_rows_per_interval() + 2 * self.n_states + c
    }

    fn n_mean_constraints(&self) -> usize {
        self.dae
            .structure()
            .integrand_roles
            .iter()
            .filter(|r| matches!(r, IntegrandRole::Mean { .. }))
            .count()
    }

    pub fn n_g(&self) -> usize {
        self.n_points * self.n_path
            + self.n_intervals * self.defect_rows_per_interval()
            + self.n_mean_constraints()
    }

    #[inline]
    pub fn var(&self, p: usize, j: usize) -> usize {
        p * self.n_vars + j
    }

    pub(super) fn defect_row(&self, k: usize, i: usize, interpolation: bool) -> usize {
        self.n_points * self.n_path
            + k * self.defect_rows_per_interval()
            + i
            + if interpolation { self.n_states } else { 0 }
    }

    /// Variable and constraint bounds.
    pub fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        let (vl, vu) = self.dae.structure().variable_bounds.clone();
        for p in 0..self.n_points {
            xl[p * self.n_vars..(p + 1) * self.n_vars].copy_from_slice(&vl);
            xu[p * self.n_vars..(p + 1) * self.n_vars].copy_from_slice(&vu);
        }
        if let Boundary::Periodic { anchors, .. } = &self.boundary {
            for &(j, v) in anchors {
                xl[self.var(0, j)] = v;
                xu[self.var(0, j)] = v;
            }
        }
        if let Boundary::Open {
            initial_lower,
            initial_upper,
            final_lower,
            final_upper,
        } = &self.boundary
        {
            let first = self.node_point(0);
            let last = self.node_point(self.n_intervals);
            for j in 0..self.n_vars {
                xl[self.var(first, j)] = initial_lower[j].max(vl[j]);
                xu[self.var(first, j)] = initial_upper[j].min(vu[j]);
                xl[self.var(last, j)] = final_lower[j].max(vl[j]);
                xu[self.var(last, j)] = final_upper[j].min(vu[j]);
            }
        }
        let (pl, pu) = self.dae.structure().path_bounds.clone();
        for p in 0..self.n_points {
            gl[p * self.n_path..(p + 1) * self.n_path].copy_from_slice(&pl);
            gu[p * self.n_path..(p + 1) * self.n_path].copy_from_slice(&pu);
        }
        let d0 = self.n_points * self.n_path;
        let nd = self.n_intervals * self.defect_rows_per_interval();
        gl[d0..d0 + nd].fill(0.0);
        gu[d0..d0 + nd].fill(0.0);
        let mut row = d0 + nd;
        for role in &self.dae.structure().integrand_roles {
            if let IntegrandRole::Mean { lower, upper } = role {
                gl[row] = *lower;
                gu[row] = *upper;
                row += 1;
            }
        }
    }

    /// Evaluate every point at `x` unless already done for this x (`new_x = false`).
    pub fn prepare(&mut self, x: &[f64], new_x: bool) -> bool {
        if new_x || !self.fresh {
            let nv = self.n_vars;
            let mut ok = true;
            for (p, out) in self.outputs.iter_mut().enumerate() {
                ok &= self.dae.evaluate(&x[p * nv..(p + 1) * nv], out);
            }
            self.point_evaluations += self.n_points;
            self.ok = ok;
            self.fresh = true;
        }
        self.ok
    }

    /// Mark the cached point evaluations stale (next call re-evaluates).
    pub fn invalidate(&mut self) {
        self.fresh = false;
    }

    /// Access the point outputs of the last evaluation.
    pub fn outputs(&self) -> &[PointOutput] {
        &self.outputs
    }

    pub fn objective(&mut self, x: &[f64], new_x: bool) -> Option<f64> {
        if !self.prepare(x, new_x) {
            return None;
        }
        let mut f = 0.0;
        for (r, role) in self.dae.structure().integrand_roles.iter().enumerate() {
            if let IntegrandRole::Objective { weight } = role {
                for p in 0..self.n_points {
                    f += weight * self.weights[p] * self.outputs[p].integrands[r];
                }
            }
        }
        f.is_finite().then_some(f)
    }

    /// Value of each integrand's integral ∫ g dt (objective terms and constraints alike).
    pub fn integrals(&mut self, x: &[f64]) -> Option<Vec<f64>> {
        if !self.prepare(x, false) {
            return None;
        }
        Some(
            (0..self.dae.structure().integrand_roles.len())
                .map(|r| {
                    (0..self.n_points)
                        .map(|p| self.weights[p] * self.outputs[p].integrands[r])
                        .sum()
                })
                .collect(),
        )
    }

    pub fn gradient(&mut self, x: &[f64], new_x: bool, grad: &mut [f64]) -> bool {
        if !self.prepare(x, new_x) {
            return false;
        }
        grad.fill(0.0);
        let patterns = &self.dae.structure().integrand_patterns;
        for (r, role) in self.dae.structure().integrand_roles.iter().enumerate() {
            if let IntegrandRole::Objective { weight } = role {
                for p in 0..self.n_points {
                    let w = weight * self.weights[p];
                    for (idx, &j) in patterns[r].iter().enumerate() {
                        grad[p * self.n_vars + j] +=
                            w * self.outputs[p].integrand_gradients[r][idx];
                    }
                }
            }
        }
        grad.iter().all(|g| g.is_finite())
    }

    pub fn constraints(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool {
        if !self.prepare(x, new_x) {
            return false;
        }
        let nc = self.n_path;
        for p in 0..self.n_points {
            g[p * nc..(p + 1) * nc].copy_from_slice(&self.outputs[p].path);
        }
        let h = self.step();
        let states = &self.dae.structure().states;
        let offsets: Vec<f64> = match &self.boundary {
            Boundary::Periodic { state_offsets, .. } => state_offsets.clone(),
            Boundary::Open { .. } => vec![0.0; self.n_states],
        };
        for k in 0..self.n_intervals {
            let (a, m, b) = self.interval_points(k);
            let wrap = self.wraps(k);
            for (i, &si) in states.iter().enumerate() {
                let xa = x[self.var(a, si)];
                let xb = x[self.var(b, si)] + if wrap { offsets[i] } else { 0.0 };
                let fa = self.outputs[a].derivatives[i];
                let fb = self.outputs[b].derivatives[i];
                match m {
                    None => g[self.defect_row(k, i, false)] = xb - xa - 0.5 * h * (fa + fb),
                    Some(m) => {
                        let xm = x[self.var(m, si)];
                        let fm = self.outputs[m].derivatives[i];
                        g[self.defect_row(k, i, false)] = xb - xa - h / 6.0 * (fa + 4.0 * fm + fb);
                        g[self.defect_row(k, i, true)] = xm - 0.5 * (xa + xb) - h / 8.0 * (fa - fb);
                    }
                }
            }
            if let Some(m) = m {
                for (c, &uc) in self.dae.structure().controls.iter().enumerate() {
                    g[self.control_row(k, c)] =
                        x[self.var(m, uc)] - 0.5 * (x[self.var(a, uc)] + x[self.var(b, uc)]);
                }
            }
        }
        let mut row = self.n_points * nc + self.n_intervals * self.defect_rows_per_interval();
        for (r, role) in self.dae.structure().integrand_roles.iter().enumerate() {
            if matches!(role, IntegrandRole::Mean { .. }) {
                g[row] = (0..self.n_points)
                    .map(|p| self.weights[p] * self.outputs[p].integrands[r])
                    .sum::<f64>()
                    / self.duration;
                row += 1;
            }
        }
        g.iter().all(|v| v.is_finite())
    }

    /// Emit every Jacobian contribution (row, col, value) in a fixed order.
    fn emit_jacobian(&self, emit: &mut dyn FnMut(usize, usize, f64)) {
        let nc = self.n_path;
        let nv = self.n_vars;
        let pattern = &self.dae.structure().path_pattern;
        for p in 0..self.n_points {
            let vals = &self.outputs[p].path_jacobian;
            for (idx, &(r, j)) in pattern.iter().enumerate() {
                emit(p * nc + r, p * nv + j, vals[idx]);
            }
        }
        let h = self.step();
        let states = &self.dae.structure().states;
        for k in 0..self.n_intervals {
            let (a, m, b) = self.interval_points(k);
            for (i, &si) in states.iter().enumerate() {
                let row = self.defect_row(k, i, false);
                emit(row, b * nv + si, 1.0);
                emit(row, a * nv + si, -1.0);
                let (ca, cm, cb) = match m {
                    None => (-0.5 * h, 0.0, -0.5 * h),
                    Some(_) => (-h / 6.0, -4.0 * h / 6.0, -h / 6.0),
                };
                for &(idx, j) in &self.state_deps[i] {
                    emit(
                        row,
                        a * nv + j,
                        ca * self.outputs[a].derivative_jacobian[idx],
                    );
                    if let Some(m) = m {
                        emit(
                            row,
                            m * nv + j,
                            cm * self.outputs[m].derivative_jacobian[idx],
                        );
                    }
                    emit(
                        row,
                        b * nv + j,
                        cb * self.outputs[b].derivative_jacobian[idx],
                    );
                }
                if let Some(m) = m {
                    let row = self.defect_row(k, i, true);
                    emit(row, m * nv + si, 1.0);
                    emit(row, a * nv + si, -0.5);
                    emit(row, b * nv + si, -0.5);
                    for &(idx, j) in &self.state_deps[i] {
                        emit(
                            row,
                            a * nv + j,
                            -h / 8.0 * self.outputs[a].derivative_jacobian[idx],
                        );
                        emit(
                            row,
                            b * nv + j,
                            h / 8.0 * self.outputs[b].derivative_jacobian[idx],
                        );
                    }
                }
            }
            if let Some(m) = m {
                for (c, &uc) in self.dae.structure().controls.iter().enumerate() {
                    let row = self.control_row(k, c);
                    emit(row, m * nv + uc, 1.0);
                    emit(row, a * nv + uc, -0.5);
                    emit(row, b * nv + uc, -0.5);
                }
            }
        }
        let mut row = self.n_points * nc + self.n_intervals * self.defect_rows_per_interval();
        let patterns = &self.dae.structure().integrand_patterns;
        for (r, role) in self.dae.structure().integrand_roles.iter().enumerate() {
            if matches!(role, IntegrandRole::Mean { .. }) {
                for p in 0..self.n_points {
                    let w = self.weights[p] / self.duration;
                    for (idx, &j) in patterns[r].iter().enumerate() {
                        emit(
                            row,
                            p * nv + j,
                            w * self.outputs[p].integrand_gradients[r][idx],
                        );
                    }
                }
                row += 1;
            }
        }
    }

    fn build_structure(&mut self) {
        let mut index: HashMap<(usize, usize), u32> = HashMap::new();
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        let mut recipe = Vec::new();
        self.emit_jacobian(&mut |r, c, _| {
            let next = rows.len() as u32;
            let slot = *index.entry((r, c)).or_insert_with(|| {
                rows.push(r);
                cols.push(c);
                next
            });
            recipe.push(slot);
        });
        self.jac_rows = rows;
        self.jac_cols = cols;
        self.recipe = recipe;
    }

    /// Sparsity pattern (row, col) of the constraint Jacobian, deduplicated.
    pub fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac_rows
            .iter()
            .copied()
            .zip(self.jac_cols.iter().copied())
            .collect()
    }

    pub fn jacobian_nnz(&self) -> usize {
        self.jac_rows.len()
    }

    pub fn jacobian_values(&mut self, x: &[f64], new_x: bool, values: &mut [f64]) -> bool {
        if !self.prepare(x, new_x) {
            return false;
        }
        values.fill(0.0);
        let mut cursor = 0usize;
        let recipe = &self.recipe;
        self.emit_jacobian(&mut |_, _, v| {
            values[recipe[cursor] as usize] += v;
            cursor += 1;
        });
        values.iter().all(|v| v.is_finite())
    }

    /// Human-readable name of a constraint row.
    pub fn constraint_name(&self, row: usize) -> String {
        let np = self.n_points * self.n_path;
        let times = self.point_times();
        if row < np {
            let p = row / self.n_path;
            return format!(
                "{} at point {p} (t = {:.4} s)",
                self.dae.path_name(row % self.n_path),
                times[p]
            );
        }
        let per = self.defect_rows_per_interval();
        let nd = self.n_intervals * per;
        if row < np + nd {
            let k = (row - np) / per;
            let r = (row - np) % per;
            if r >= 2 * self.n_states {
                let c = r - 2 * self.n_states;
                return format!(
                    "midpoint control interpolation of {} in interval {k}",
                    self.dae.variable_name(self.dae.structure().controls[c])
                );
            }
            let (i, kind) = if r < self.n_states {
                (
                    r,
                    if self.scheme == Scheme::Trapezoidal {
                        "trapezoidal"
                    } else {
                        "Simpson"
                    },
                )
            } else {
                (r - self.n_states, "interpolation")
            };
            return format!(
                "{kind} defect of {} in interval {k}",
                self.dae.variable_name(self.dae.structure().states[i])
            );
        }
        let which = row - np - nd;
        let mut count = 0;
        for (r, role) in self.dae.structure().integrand_roles.iter().enumerate() {
            if matches!(role, IntegrandRole::Mean { .. }) {
                if count == which {
                    return format!("mean of {}", self.dae.integrand_name(r));
                }
                count += 1;
            }
        }
        format!("constraint {row}")
    }

    /// Human-readable name of a variable.
    pub fn variable_name(&self, col: usize) -> String {
        let p = col / self.n_vars;
        format!("{} at point {p}", self.dae.variable_name(col % self.n_vars))
    }

    /// Scale factor of a constraint row for Ipopt user scaling (1 / typical magnitude).
    pub fn constraint_scale(&self, row: usize) -> f64 {
        let np = self.n_points * self.n_path;
        if row < np {
            return 1.0 / self.dae.path_scale(row % self.n_path);
        }
        let per = self.defect_rows_per_interval();
        let nd = self.n_intervals * per;
        if row < np + nd {
            let r = (row - np) % per;
            if r >= 2 * self.n_states {
                return 1.0
                    / self
                        .dae
                        .variable_scale(self.dae.structure().controls[r - 2 * self.n_states]);
            }
            return 1.0
                / self
                    .dae
                    .variable_scale(self.dae.structure().states[r % self.n_states]);
        }
        1.0
    }
}
