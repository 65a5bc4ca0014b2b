//! A transcribed DAE as an [`NlpProblem`], with an initial point and Ipopt user scaling.

use super::{NlpError, NlpProblem, NlpScaling};
use crate::transcription::{Dae, Transcription};

/// The collocation NLP handed to the solver.
pub struct CollocationNlp<D: Dae> {
    pub transcription: Transcription<D>,
    pub initial: Vec<f64>,
    /// Objective scale factor (the solver minimises `objective_scale · J`).
    pub objective_scale: f64,
    /// Whether to pass variable/constraint scaling from the DAE's typical magnitudes.
    pub use_scaling: bool,
}

impl<D: Dae> CollocationNlp<D> {
    pub fn new(transcription: Transcription<D>, initial: Vec<f64>) -> Result<Self, NlpError> {
        if initial.len() != transcription.n_x() {
            return Err(NlpError::InitialGuessLength {
                got: initial.len(),
                expected: transcription.n_x(),
            });
        }
        Ok(CollocationNlp {
            transcription,
            initial,
            objective_scale: 1.0,
            use_scaling: true,
        })
    }

    /// The `count` largest constraint violations at `x` (by absolute violation of the bounds,
    /// in unscaled units), with their names.
    pub fn largest_violations(&mut self, x: &[f64], count: usize) -> Vec<(String, f64)> {
        let m = self.transcription.n_g();
        let n = self.transcription.n_x();
        let mut g = vec![0.0; m];
        let (mut xl, mut xu, mut gl, mut gu) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
        self.transcription
            .bounds(&mut xl, &mut xu, &mut gl, &mut gu);
        if !self.transcription.constraints(x, true, &mut g) {
            return vec![(
                "constraints could not be evaluated (non-finite values)".into(),
                f64::NAN,
            )];
        }
        let mut v: Vec<(usize, f64)> = (0..m)
            .map(|i| {
                let viol = if g[i] < gl[i] {
                    gl[i] - g[i]
                } else if g[i] > gu[i] {
                    g[i] - gu[i]
                } else {
                    0.0
                };
                (i, viol)
            })
            .filter(|(_, v)| *v > 0.0 || v.is_nan())
            .collect();
        v.sort_by(|a, b| b.1.partial_cmp(&a.1).unwrap_or(std::cmp::Ordering::Equal));
        v.into_iter()
            .take(count)
            .map(|(i, viol)| (self.transcription.constraint_name(i), viol))
            .collect()
    }
}

impl<D: Dae> NlpProblem for CollocationNlp<D> {
    fn num_variables(&self) -> usize {
        self.transcription.n_x()
    }
    fn num_constraints(&self) -> usize {
        self.transcription.n_g()
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        self.transcription.bounds(xl, xu, gl, gu);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.initial);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.transcription.jacobian_structure()
    }
    fn objective(&mut self, x: &[f64], new_x: bool) -> Option<f64> {
        self.transcription.objective(x, new_x)
    }
    fn objective_gradient(&mut self, x: &[f64], new_x: bool, grad: &mut [f64]) -> bool {
        self.transcription.gradient(x, new_x, grad)
    }
    fn constraints(&mut self, x: &[f64], new_x: bool, g: &mut [f64]) -> bool {
        self.transcription.constraints(x, new_x, g)
    }
    fn jacobian_values(&mut self, x: &[f64], new_x: bool, values: &mut [f64]) -> bool {
        self.transcription.jacobian_values(x, new_x, values)
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.transcription
            .has_hessian()
            .then(|| self.transcription.hessian_structure())
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        _new_x: bool,
        objective_factor: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> bool {
        self.transcription
            .hessian_values(x, objective_factor, lambda, values)
    }
    fn scaling(&self) -> Option<NlpScaling> {
        let t = &self.transcription;
        if !self.use_scaling {
            return Some(NlpScaling {
                objective: self.objective_scale,
                variables: None,
                constraints: None,
            });
        }
        let nv = t.n_vars;
        let vars = (0..t.n_x())
            .map(|c| 1.0 / t.dae.variable_scale(c % nv))
            .collect();
        let cons = (0..t.n_g()).map(|r| t.constraint_scale(r)).collect();
        Some(NlpScaling {
            objective: self.objective_scale,
            variables: Some(vars),
            constraints: Some(cons),
        })
    }
}
