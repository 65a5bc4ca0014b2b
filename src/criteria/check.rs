//! Derivative check of one criterion term at one point: its gradient against central finite
//! differences of its value, its Hessian against finite differences of its gradient, and its
//! Hessian pattern against what it reports — a term that fills a pair it did not report in
//! [`Criterion::hessian_pairs`] (the collocation Hessian would silently drop it) or reports a
//! pair it never writes at any checked point is flagged.

use super::{Criterion, LocalHessian};
use crate::finite_diff::{agrees_with_fd, fd_reference};
use crate::point::{PointLayout, point_state};
use crate::system::System;
use std::collections::BTreeSet;

/// Findings of [`check_term`] at one or more points.
#[derive(Debug, Default, Clone)]
pub struct TermCheck {
    /// Gradient entries compared.
    pub gradient_entries: usize,
    /// Hessian entries compared.
    pub hessian_entries: usize,
    /// Disagreements with finite differences, as text (`"∂g/∂x[j]: analytic vs fd"`).
    pub mismatches: Vec<String>,
    /// Pairs the term filled without reporting them.
    pub unreported_fills: BTreeSet<(usize, usize)>,
    /// Pairs the term reported and wrote (a value, possibly zero) at some checked point.
    pub filled: BTreeSet<(usize, usize)>,
    /// Pairs the term reported.
    pub reported: BTreeSet<(usize, usize)>,
}

impl TermCheck {
    /// Reported pairs the term never wrote at any checked point.
    pub fn unfilled_reports(&self) -> Vec<(usize, usize)> {
        self.reported.difference(&self.filled).copied().collect()
    }
}

/// Check `term` at point `x` (layout `layout`), perturbing local variable `j` by `step(j)`.
/// Findings are added to `out` (call it at several points to collect the pattern).
pub fn check_term(
    term: &dyn Criterion,
    system: &System,
    layout: &PointLayout,
    x: &[f64],
    step: &dyn Fn(usize) -> f64,
    out: &mut TermCheck,
) {
    // A term may list a variable more than once (one entry per contribution, summed by the
    // transcription): compare the summed gradient per distinct variable.
    let deps = term.dependencies(system, layout);
    let distinct: Vec<usize> = deps
        .iter()
        .copied()
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    let summed = |g: &[f64], j: usize| -> f64 {
        deps.iter()
            .zip(g)
            .filter(|(d, _)| **d == j)
            .map(|(_, v)| v)
            .sum()
    };
    let mut grad_raw = vec![0.0; deps.len()];
    let value_at =
        |x: &[f64], grad: &mut [f64]| term.integrand(&point_state(system, layout, x), grad);
    value_at(x, &mut grad_raw);
    let grad: Vec<f64> = distinct.iter().map(|&j| summed(&grad_raw, j)).collect();
    let name = term.name();
    // Gradient.
    for (a, &j) in distinct.iter().enumerate() {
        let fd = fd_reference(
            |v| {
                let mut xs = x.to_vec();
                xs[j] = v;
                value_at(&xs, &mut vec![0.0; deps.len()])
            },
            x[j],
            step(j),
        );
        out.gradient_entries += 1;
        if !agrees_with_fd(grad[a], fd) {
            out.mismatches.push(format!(
                "{name}: ∂g/∂x[{j}] analytic {:.9e} vs fd {:.9e}",
                grad[a], fd.value
            ));
        }
    }
    // Hessian: reported pattern and values.
    let Some(pairs) = term.hessian_pairs(system, layout) else {
        return;
    };
    let norm = |(j, k): (usize, usize)| if j >= k { (j, k) } else { (k, j) };
    let reported: BTreeSet<(usize, usize)> = pairs.into_iter().map(norm).collect();
    out.reported.extend(reported.iter().copied());
    let mut h = LocalHessian::tracking_writes(layout.n_vars);
    term.add_hessian(&point_state(system, layout, x), 1.0, &mut h);
    let dep_set: BTreeSet<usize> = deps.iter().copied().collect();
    for j in 0..layout.n_vars {
        for k in 0..=j {
            let v = h.get(j, k);
            if h.was_written(j, k) || v != 0.0 {
                if reported.contains(&(j, k)) {
                    out.filled.insert((j, k));
                } else {
                    out.unreported_fills.insert((j, k));
                }
                if !(dep_set.contains(&j) && dep_set.contains(&k)) {
                    out.mismatches.push(format!(
                        "{name}: Hessian ({j}, {k}) filled outside the term's dependencies"
                    ));
                }
            }
        }
    }
    for &k in &distinct {
        // Column k of the Hessian: finite differences of the gradient in x[k].
        for &j in &distinct {
            if j < k {
                continue;
            }
            let fd = fd_reference(
                |v| {
                    let mut xs = x.to_vec();
                    xs[k] = v;
                    let mut g = vec![0.0; deps.len()];
                    value_at(&xs, &mut g);
                    summed(&g, j)
                },
                x[k],
                step(k),
            );
            out.hessian_entries += 1;
            if !agrees_with_fd(h.get(j, k), fd) {
                out.mismatches.push(format!(
                    "{name}: ∂²g/∂x[{j}]∂x[{k}] analytic {:.9e} vs fd {:.9e}",
                    h.get(j, k),
                    fd.value
                ));
            }
        }
    }
}
