//! A collocation solution evaluated at other times, consistently with its scheme — the
//! initial guess of a finer (or different) mesh.
//!
//! On mesh interval k = [t_k, t_k + h] with s = (t − t_k)/h ∈ [0, 1]:
//!
//! - **differential states**: the cubic Hermite interpolant through x_k, x_{k+1} with slopes
//!   f_k, f_{k+1} (the DAE's state derivatives at the two nodes),
//!   `x(s) = H00(s) x_k + H10(s) h f_k + H01(s) x_{k+1} + H11(s) h f_{k+1}` with
//!   H00 = 2s³ − 3s² + 1, H10 = s³ − 2s² + s, H01 = −2s³ + 3s², H11 = s³ − s². This is the
//!   interpolant both schemes imply: Hermite–Simpson's interpolation defect is exactly this
//!   cubic at s = 1/2, so a Hermite–Simpson solution resampled at its own midpoints returns
//!   its midpoint states (to the defects' tolerance);
//! - **controls** the DAE declares ([`super::DaeStructure::controls`]): linear between the nodes (the
//!   Hermite–Simpson midpoint-control constraint makes them piecewise linear);
//! - **other (algebraic) variables**: Hermite–Simpson — the quadratic through node, midpoint
//!   and node (the values the scheme collocates); trapezoidal — linear between the nodes.
//!
//! With a periodic boundary the end node of the last interval is node 0 with each state
//! shifted by its period offset (e.g. the crank angle by 2π), as in the transcription.

use super::{Dae, Scheme, point_output_for};

/// A solution on a uniform mesh: `points` in the transcription's point order (see the module
/// docs of `crate::transcription`), periodic with `state_offsets` (one per state) or open.
#[derive(Debug, Clone, Copy)]
pub struct MeshSolution<'a> {
    pub scheme: Scheme,
    pub n_intervals: usize,
    pub duration: f64,
    /// `Some(offsets)` for a periodic solution (node N = node 0 + offsets), `None` for open.
    pub state_offsets: Option<&'a [f64]>,
    pub points: &'a [Vec<f64>],
}

impl MeshSolution<'_> {
    fn n_nodes(&self) -> usize {
        self.n_intervals + usize::from(self.state_offsets.is_none())
    }

    /// Number of points the layout needs.
    pub fn expected_points(&self) -> usize {
        match self.scheme {
            Scheme::Trapezoidal => self.n_nodes(),
            Scheme::HermiteSimpson => self.n_nodes() + self.n_intervals,
        }
    }

    fn node(&self, k: usize) -> usize {
        let k = if self.state_offsets.is_some() {
            k % self.n_intervals
        } else {
            k
        };
        match self.scheme {
            Scheme::Trapezoidal => k,
            Scheme::HermiteSimpson => 2 * k,
        }
    }
}

/// Why a solution cannot be resampled: it does not fit its own mesh or the DAE, or a time
/// lies outside it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ResampleError {
    #[error("resample: the source mesh needs at least one interval and a positive duration")]
    EmptyMesh,
    #[error(
        "resample: a {scheme} solution on {intervals} intervals has {expected} points, got {got}"
    )]
    PointCount {
        scheme: &'static str,
        intervals: usize,
        expected: usize,
        got: usize,
    },
    #[error("resample: point {point} has {got} variables, the DAE has {expected}")]
    PointLength {
        point: usize,
        got: usize,
        expected: usize,
    },
    #[error("resample: {got} state offsets for {states} states")]
    StateOffsets { got: usize, states: usize },
    #[error("resample: the DAE cannot be evaluated at node {node} of the source solution")]
    NotEvaluable { node: usize },
    #[error("resample: time {0} is not finite")]
    TimeNotFinite(f64),
    #[error("resample: time {time} lies outside [0, {duration}] of an open-horizon solution")]
    TimeOutside { time: f64, duration: f64 },
}

/// The solution `from` at `times` (each in [0, duration]; periodic solutions accept any time
/// and wrap it), one point vector per time. The state derivatives at the nodes come from
/// `dae` (the same DAE the solution was computed with).
pub fn resample<D: Dae>(
    dae: &D,
    from: &MeshSolution<'_>,
    times: &[f64],
) -> Result<Vec<Vec<f64>>, ResampleError> {
    let nv = dae.structure().n_vars;
    if from.n_intervals < 1 || !(from.duration.is_finite() && from.duration > 0.0) {
        return Err(ResampleError::EmptyMesh);
    }
    if from.points.len() != from.expected_points() {
        return Err(ResampleError::PointCount {
            scheme: from.scheme.name(),
            intervals: from.n_intervals,
            expected: from.expected_points(),
            got: from.points.len(),
        });
    }
    if let Some(p) = from.points.iter().position(|p| p.len() != nv) {
        return Err(ResampleError::PointLength {
            point: p,
            got: from.points[p].len(),
            expected: nv,
        });
    }
    let states = &dae.structure().states;
    if let Some(o) = from.state_offsets
        && o.len() != states.len()
    {
        return Err(ResampleError::StateOffsets {
            got: o.len(),
            states: states.len(),
        });
    }
    // State derivatives at every node.
    let mut out = point_output_for(dae);
    let n_nodes = from.n_nodes();
    let mut f = Vec::with_capacity(n_nodes);
    for k in 0..n_nodes {
        let p = from.node(k);
        if !dae.evaluate(&from.points[p], &mut out) {
            return Err(ResampleError::NotEvaluable { node: k });
        }
        f.push(out.derivatives.clone());
    }
    let is_state: Vec<Option<usize>> = {
        let mut v = vec![None; nv];
        for (i, &j) in states.iter().enumerate() {
            v[j] = Some(i);
        }
        v
    };
    let mut is_control = vec![false; nv];
    for &c in &dae.structure().controls {
        is_control[c] = true;
    }
    let h = from.duration / from.n_intervals as f64;
    let periodic = from.state_offsets.is_some();
    let mut result = Vec::with_capacity(times.len());
    for &t in times {
        if !t.is_finite() {
            return Err(ResampleError::TimeNotFinite(t));
        }
        let tt = if periodic {
            t.rem_euclid(from.duration)
        } else if (0.0..=from.duration * (1.0 + 1e-12)).contains(&t) {
            t.min(from.duration)
        } else {
            return Err(ResampleError::TimeOutside {
                time: t,
                duration: from.duration,
            });
        };
        let k = ((tt / h).floor() as usize).min(from.n_intervals - 1);
        let s = ((tt - k as f64 * h) / h).clamp(0.0, 1.0);
        let (a, b) = (from.node(k), from.node(k + 1));
        let wrap = periodic && k + 1 == from.n_intervals;
        let (fa, fb) = (&f[k % n_nodes], &f[(k + 1) % n_nodes]);
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        let mut x = vec![0.0; nv];
        for j in 0..nv {
            let xa = from.points[a][j];
            let mut xb = from.points[b][j];
            x[j] = if let Some(i) = is_state[j] {
                if wrap {
                    xb += from.state_offsets.map_or(0.0, |o| o[i]);
                }
                h00 * xa + h10 * h * fa[i] + h01 * xb + h11 * h * fb[i]
            } else if is_control[j] || from.scheme == Scheme::Trapezoidal {
                xa + s * (xb - xa)
            } else {
                // Quadratic through (0, xa), (1/2, xm), (1, xb).
                let xm = from.points[2 * k + 1][j];
                xa * (2.0 * s - 1.0) * (s - 1.0)
                    + xm * 4.0 * s * (1.0 - s)
                    + xb * s * (2.0 * s - 1.0)
            };
        }
        result.push(x);
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transcription::{DaeStructure, PointOutput};

    /// x' = v, v' = −ω² x, with an algebraic variable z = x² (a path constraint would tie it)
    /// and a control u; 4 variables: x, v, z, u.
    struct Oscillator {
        omega: f64,
        structure: DaeStructure,
    }

    impl Oscillator {
        fn new(omega: f64) -> Self {
            Oscillator {
                omega,
                structure: DaeStructure {
                    n_vars: 4,
                    states: vec![0, 1],
                    controls: vec![3],
                    derivative_pattern: vec![(0, 1), (1, 0)],
                    variable_bounds: (vec![f64::NEG_INFINITY; 4], vec![f64::INFINITY; 4]),
                    ..DaeStructure::default()
                },
            }
        }
    }

    impl Dae for Oscillator {
        fn structure(&self) -> &DaeStructure {
            &self.structure
        }
        fn evaluate(&self, x: &[f64], out: &mut PointOutput) -> bool {
            out.derivatives[0] = x[1];
            out.derivatives[1] = -self.omega * self.omega * x[0];
            true
        }
    }

    fn exact(omega: f64, t: f64) -> Vec<f64> {
        let x = (omega * t).sin();
        vec![x, omega * (omega * t).cos(), x * x, (2.0 * t).cos()]
    }

    fn sampled(scheme: Scheme, n: usize, duration: f64, omega: f64) -> Vec<Vec<f64>> {
        let h = duration / n as f64;
        let times: Vec<f64> = match scheme {
            Scheme::Trapezoidal => (0..=n).map(|k| k as f64 * h).collect(),
            Scheme::HermiteSimpson => (0..=2 * n).map(|p| p as f64 * 0.5 * h).collect(),
        };
        times.iter().map(|&t| exact(omega, t)).collect()
    }

    fn max_error(scheme: Scheme, n: usize, var: usize) -> f64 {
        let (omega, duration) = (1.3, 2.0);
        let dae = Oscillator::new(omega);
        let points = sampled(scheme, n, duration, omega);
        let from = MeshSolution {
            scheme,
            n_intervals: n,
            duration,
            state_offsets: None,
            points: &points,
        };
        let times: Vec<f64> = (0..=97).map(|i| i as f64 * duration / 97.0).collect();
        let r = resample(&dae, &from, &times).unwrap();
        times
            .iter()
            .zip(&r)
            .map(|(&t, x)| (x[var] - exact(omega, t)[var]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn states_converge_at_fourth_order_and_algebraics_by_the_scheme() {
        for scheme in [Scheme::Trapezoidal, Scheme::HermiteSimpson] {
            let (e1, e2) = (max_error(scheme, 8, 0), max_error(scheme, 16, 0));
            assert!(
                e1 / e2 > 12.0,
                "{scheme:?}: Hermite states {e1:e} -> {e2:e}"
            );
        }
        // Algebraic variable: quadratic (HS, order 3) vs linear (trapezoidal, order 2).
        let (q1, q2) = (
            max_error(Scheme::HermiteSimpson, 8, 2),
            max_error(Scheme::HermiteSimpson, 16, 2),
        );
        assert!(q1 / q2 > 6.0, "HS algebraic {q1:e} -> {q2:e}");
        let (l1, l2) = (
            max_error(Scheme::Trapezoidal, 8, 2),
            max_error(Scheme::Trapezoidal, 16, 2),
        );
        assert!(
            l1 / l2 > 3.5 && l1 / l2 < 4.5,
            "trapezoidal algebraic {l1:e} -> {l2:e}"
        );
        // Controls are linear between nodes under both schemes.
        let (c1, c2) = (
            max_error(Scheme::HermiteSimpson, 8, 3),
            max_error(Scheme::HermiteSimpson, 16, 3),
        );
        assert!(c1 / c2 > 3.5 && c1 / c2 < 4.5, "controls {c1:e} -> {c2:e}");
    }

    #[test]
    fn own_points_are_reproduced_and_periodic_offsets_apply() {
        // A periodic "rotor": θ' = 1 over one period with θ(T) = θ(0) + 2π.
        struct Rotor(DaeStructure);
        impl Dae for Rotor {
            fn structure(&self) -> &DaeStructure {
                &self.0
            }
            fn evaluate(&self, _x: &[f64], out: &mut PointOutput) -> bool {
                out.derivatives[0] = 2.0 * std::f64::consts::PI;
                true
            }
        }
        let rotor = Rotor(DaeStructure {
            n_vars: 1,
            states: vec![0],
            variable_bounds: (vec![f64::NEG_INFINITY], vec![f64::INFINITY]),
            ..DaeStructure::default()
        });
        let n = 5;
        let tau = std::f64::consts::TAU;
        let points: Vec<Vec<f64>> = (0..2 * n)
            .map(|p| vec![p as f64 * 0.5 / n as f64 * tau])
            .collect();
        let from = MeshSolution {
            scheme: Scheme::HermiteSimpson,
            n_intervals: n,
            duration: 1.0,
            state_offsets: Some(&[tau]),
            points: &points,
        };
        let own: Vec<f64> = (0..2 * n).map(|p| p as f64 * 0.5 / n as f64).collect();
        let r = resample(&rotor, &from, &own).unwrap();
        for (a, b) in r.iter().zip(&points) {
            assert!((a[0] - b[0]).abs() < 1e-12, "{a:?} vs {b:?}");
        }
        // Inside the last interval the angle keeps rising towards 2π (the offset applies).
        let last = resample(&rotor, &from, &[0.95]).unwrap();
        assert!((last[0][0] - 0.95 * tau).abs() < 1e-12, "{last:?}");
        // A point count that does not fit the layout is refused.
        let short = &points[..3];
        let bad = MeshSolution {
            points: short,
            ..from
        };
        let e = resample(&rotor, &bad, &[0.1]).unwrap_err();
        assert!(
            matches!(e, ResampleError::PointCount { got: 3, .. })
                && e.to_string().contains("points"),
            "{e}"
        );
    }

    /// Every refusal names what does not fit (each is the only guard on that input).
    #[test]
    fn misfit_inputs_are_refused_by_name() {
        struct Nowhere(DaeStructure);
        impl Dae for Nowhere {
            fn structure(&self) -> &DaeStructure {
                &self.0
            }
            fn evaluate(&self, _x: &[f64], _out: &mut PointOutput) -> bool {
                false
            }
        }
        let (omega, duration, n) = (1.3, 2.0, 4);
        let dae = Oscillator::new(omega);
        let points = sampled(Scheme::Trapezoidal, n, duration, omega);
        let from = MeshSolution {
            scheme: Scheme::Trapezoidal,
            n_intervals: n,
            duration,
            state_offsets: None,
            points: &points,
        };
        let err = |from: &MeshSolution<'_>, times: &[f64]| resample(&dae, from, times).unwrap_err();
        let empty = MeshSolution {
            n_intervals: 0,
            ..from
        };
        assert_eq!(err(&empty, &[0.0]), ResampleError::EmptyMesh);
        let mut narrow = points.clone();
        narrow[2].pop();
        let e = err(
            &MeshSolution {
                points: &narrow,
                ..from
            },
            &[0.0],
        );
        assert_eq!(
            e.to_string(),
            "resample: point 2 has 3 variables, the DAE has 4"
        );
        let e = err(
            &MeshSolution {
                state_offsets: Some(&[1.0]),
                points: &points[..n],
                ..from
            },
            &[0.0],
        );
        assert_eq!(e.to_string(), "resample: 1 state offsets for 2 states");
        let e = err(&from, &[f64::NAN]);
        assert_eq!(e.to_string(), "resample: time NaN is not finite");
        let e = err(&from, &[2.5]);
        assert_eq!(
            e.to_string(),
            "resample: time 2.5 lies outside [0, 2] of an open-horizon solution"
        );
        let nowhere = Nowhere(dae.structure.clone());
        let e = resample(&nowhere, &from, &[0.0]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "resample: the DAE cannot be evaluated at node 0 of the source solution"
        );
    }
}
