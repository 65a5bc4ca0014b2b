//! Derivatives of the transcribed NLP with respect to one parameter of its DAE, at fixed
//! variables: ∂f/∂p, ∂∇f/∂p, ∂g/∂p, ∂J/∂p and the bounds' ∂g_L/∂p, ∂g_U/∂p — what the
//! post-optimal sensitivity analysis needs ([`crate::sensitivity`]).
//!
//! A parameter enters in two ways:
//! - through the DAE's point functions (path constraints, state derivatives f_i, integrands),
//!   whose derivatives the DAE provides point by point ([`ParametricDae`]);
//! - through the horizon T (dT/dp, [`ParameterDependence::duration`]): the step h = T/N scales
//!   the defects' f-terms and the quadrature weights w_p ∝ T scale the objective; the mean
//!   constraints `(1/T) Σ w_p g_p` do not depend on T at fixed point values.
//!
//! With the module docs' layout, for interval k, state i, points (a, m, b):
//! - trapezoid `x_b − x_a − h/2 (f_a + f_b)`: ∂/∂p = −h/2 (∂f_a + ∂f_b) − (dh/dp)/2 (f_a + f_b);
//! - Simpson `x_b − x_a − h/6 (f_a + 4 f_m + f_b)` and interpolation
//!   `x_m − (x_a + x_b)/2 − h/8 (f_a − f_b)` likewise; the linear parts and the control
//!   interpolation rows do not depend on p;
//! - objective `Σ_r weight_r Σ_p w_p g_r,p`: ∂/∂p = Σ weight w_p ∂g + (dT/dp / T) f;
//! - mean row `(1/T) Σ_p w_p g_p`: ∂/∂p = Σ (w_p/T) ∂g_p.
//!
//! The Jacobian's derivative has the same form with the point Jacobians in place of the
//! values. Tested against central differences of transcriptions of the changed model in
//! `crate::ocp::parameter`.

use super::{Dae, IntegrandRole, Scheme, Transcription};

/// The derivative of a DAE's point functions with respect to one parameter at one point, at
/// fixed point variables; sparse (only nonzero entries need listing; repeated entries add).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointParameterDerivative {
    /// (path row r, ∂c_r/∂p).
    pub path: Vec<(usize, f64)>,
    /// (path row r, local variable j, ∂²c_r/∂x_j∂p).
    pub path_jacobian: Vec<(usize, usize, f64)>,
    /// (state i, ∂f_i/∂p).
    pub derivatives: Vec<(usize, f64)>,
    /// (state i, local variable j, ∂²f_i/∂x_j∂p).
    pub derivative_jacobian: Vec<(usize, usize, f64)>,
    /// (integrand r, ∂g_r/∂p).
    pub integrands: Vec<(usize, f64)>,
    /// (integrand r, local variable j, ∂²g_r/∂x_j∂p).
    pub integrand_gradients: Vec<(usize, usize, f64)>,
}

impl PointParameterDerivative {
    pub fn clear(&mut self) {
        self.path.clear();
        self.path_jacobian.clear();
        self.derivatives.clear();
        self.derivative_jacobian.clear();
        self.integrands.clear();
        self.integrand_gradients.clear();
    }
}

/// How a parameter enters the transcription beyond the point functions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParameterDependence {
    /// dT/dp [s per unit of p].
    pub duration: f64,
    /// (integrand r with a [`IntegrandRole::Mean`] role, ∂lower/∂p, ∂upper/∂p).
    pub mean_bounds: Vec<(usize, f64, f64)>,
}

/// A [`Dae`] whose point functions can be differentiated with respect to its parameters.
pub trait ParametricDae: Dae {
    type Parameter: Copy;
    /// How `p` enters beyond the point functions (horizon, constraint bounds).
    fn parameter_dependence(&self, p: Self::Parameter) -> ParameterDependence;
    /// The point functions' derivatives with respect to each of `params` at the point `x`
    /// (written into `out[k]` for `params[k]`, which arrive cleared; one evaluation of the
    /// point serves all). An error names what cannot be differentiated.
    fn point_parameter_derivatives(
        &self,
        params: &[Self::Parameter],
        x: &[f64],
        out: &mut [PointParameterDerivative],
    ) -> Result<(), String>;
}

/// The transcribed NLP's derivative with respect to one parameter at fixed variables.
#[derive(Debug, Clone, PartialEq)]
pub struct NlpParameterDerivative {
    /// ∂f/∂p.
    pub objective: f64,
    /// ∂∇f/∂p, dense (length n).
    pub gradient: Vec<f64>,
    /// ∂g/∂p, dense (length m).
    pub constraints: Vec<f64>,
    /// (row, ∂g_L/∂p, ∂g_U/∂p) of the rows whose bounds move.
    pub bounds: Vec<(usize, f64, f64)>,
    /// (row, column, ∂J_rc/∂p); repeated entries add.
    pub jacobian: Vec<(usize, usize, f64)>,
}

impl<D: ParametricDae> Transcription<D> {
    /// Row of the mean constraint of integrand `r` (which must have a Mean role).
    fn mean_row(&self, r: usize) -> usize {
        let first =
            self.n_points * self.n_path + self.n_intervals * self.defect_rows_per_interval();
        first
            + self.dae.structure().integrand_roles[..r]
                .iter()
                .filter(|role| matches!(role, IntegrandRole::Mean { .. }))
                .count()
    }

    /// The NLP's derivative with respect to `p` at `x` (module docs for the formulas).
    pub fn parameter_derivative(
        &mut self,
        x: &[f64],
        p: D::Parameter,
    ) -> Result<NlpParameterDerivative, String> {
        Ok(self
            .parameter_derivatives(x, true, &[p])?
            .pop()
            .expect("one parameter, one derivative"))
    }

    /// The NLP's derivatives with respect to each of `params` at `x`; `new_x = false` reuses
    /// the point evaluations of the last call at this x (as the other evaluation methods).
    pub fn parameter_derivatives(
        &mut self,
        x: &[f64],
        new_x: bool,
        params: &[D::Parameter],
    ) -> Result<Vec<NlpParameterDerivative>, String> {
        if !self.prepare(x, new_x) {
            return Err("the NLP cannot be evaluated at this point (non-finite values)".into());
        }
        let nv = self.n_vars;
        // Point functions, all parameters per point.
        let mut points =
            vec![vec![PointParameterDerivative::default(); params.len()]; self.n_points];
        for (pt, pd) in points.iter_mut().enumerate() {
            self.dae
                .point_parameter_derivatives(params, &x[pt * nv..(pt + 1) * nv], pd)?;
        }
        let mut objective_and_gradient = None;
        let mut out = Vec::with_capacity(params.len());
        for (k, &p) in params.iter().enumerate() {
            let dep = self.dae.parameter_dependence(p);
            let at_points: Vec<&PointParameterDerivative> =
                points.iter().map(|pd| &pd[k]).collect();
            if dep.duration != 0.0 && objective_and_gradient.is_none() {
                let f = self.objective(x, false).ok_or("objective not finite")?;
                let mut grad = vec![0.0; self.n_x()];
                if !self.gradient(x, false, &mut grad) {
                    return Err("objective gradient not finite".into());
                }
                objective_and_gradient = Some((f, grad));
            }
            out.push(self.assemble_parameter_derivative(
                &dep,
                &at_points,
                objective_and_gradient.as_ref(),
            ));
        }
        Ok(out)
    }

    /// One parameter's NLP derivative from its point derivatives and its [`ParameterDependence`]
    /// (`objective_and_gradient` = f and ∇f at x, needed when T depends on p).
    fn assemble_parameter_derivative(
        &self,
        dep: &ParameterDependence,
        points: &[&PointParameterDerivative],
        objective_and_gradient: Option<&(f64, Vec<f64>)>,
    ) -> NlpParameterDerivative {
        let (n, m) = (self.n_x(), self.n_g());
        let (nv, nc) = (self.n_vars, self.n_path);
        let h = self.step();
        let dh = dep.duration / self.n_intervals as f64;
        let roles = &self.dae.structure().integrand_roles;
        // Row of each integrand's mean constraint (used only for Mean roles).
        let mean_rows: Vec<usize> = (0..roles.len()).map(|r| self.mean_row(r)).collect();
        let mut out = NlpParameterDerivative {
            objective: 0.0,
            gradient: vec![0.0; n],
            constraints: vec![0.0; m],
            bounds: dep
                .mean_bounds
                .iter()
                .map(|&(r, lo, up)| (mean_rows[r], lo, up))
                .collect(),
            jacobian: Vec::new(),
        };
        for (pt, pd) in points.iter().enumerate() {
            for &(r, v) in &pd.path {
                out.constraints[pt * nc + r] += v;
            }
            for &(r, j, v) in &pd.path_jacobian {
                out.jacobian.push((pt * nc + r, pt * nv + j, v));
            }
            let w = self.weights[pt];
            for &(r, v) in &pd.integrands {
                match roles[r] {
                    IntegrandRole::Objective { weight } => out.objective += weight * w * v,
                    IntegrandRole::Mean { .. } => {
                        out.constraints[mean_rows[r]] += w / self.duration * v
                    }
                }
            }
            for &(r, j, v) in &pd.integrand_gradients {
                match roles[r] {
                    IntegrandRole::Objective { weight } => {
                        out.gradient[pt * nv + j] += weight * w * v
                    }
                    IntegrandRole::Mean { .. } => {
                        out.jacobian
                            .push((mean_rows[r], pt * nv + j, w / self.duration * v))
                    }
                }
            }
        }
        // The quadrature weights' dependence on T (objective only).
        if let (true, Some((f, grad))) = (dep.duration != 0.0, objective_and_gradient) {
            let k = dep.duration / self.duration;
            out.objective += k * f;
            for (o, g) in out.gradient.iter_mut().zip(grad.iter()) {
                *o += k * g;
            }
        }
        // Defects: per interval, the f-terms' coefficients (per h) at (a, m, b).
        let states = self.dae.structure().states.len();
        for kk in 0..self.n_intervals {
            let (a, mid, b) = self.interval_points(kk);
            // (point, coefficient per h) of the collocation defect, then of the interpolation.
            let colloc: Vec<(usize, f64)> = match (self.scheme, mid) {
                (Scheme::Trapezoidal, _) | (_, None) => vec![(a, -0.5), (b, -0.5)],
                (Scheme::HermiteSimpson, Some(mm)) => {
                    vec![(a, -1.0 / 6.0), (mm, -4.0 / 6.0), (b, -1.0 / 6.0)]
                }
            };
            let interp: Vec<(usize, f64)> = match mid {
                Some(_) => vec![(a, -1.0 / 8.0), (b, 1.0 / 8.0)],
                None => Vec::new(),
            };
            for (rows_interp, coefs) in [(false, &colloc), (true, &interp)] {
                for &(pt, c) in coefs.iter() {
                    for &(i, v) in &points[pt].derivatives {
                        out.constraints[self.defect_row(kk, i, rows_interp)] += c * h * v;
                    }
                    for &(i, j, v) in &points[pt].derivative_jacobian {
                        out.jacobian.push((
                            self.defect_row(kk, i, rows_interp),
                            pt * nv + j,
                            c * h * v,
                        ));
                    }
                    if dh != 0.0 {
                        let o = &self.outputs[pt];
                        for i in 0..states {
                            out.constraints[self.defect_row(kk, i, rows_interp)] +=
                                c * dh * o.derivatives[i];
                            for &(idx, j) in &self.state_deps[i] {
                                out.jacobian.push((
                                    self.defect_row(kk, i, rows_interp),
                                    pt * nv + j,
                                    c * dh * o.derivative_jacobian[idx],
                                ));
                            }
                        }
                    }
                }
            }
        }
        out
    }
}
