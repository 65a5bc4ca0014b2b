//! Known-answer optimal control problems solved through the production path: a [`Dae`] from
//! `tests/support/test_problems.rs`, [`Transcription`] (trapezoidal or Hermite–Simpson),
//! [`CollocationNlp`] and the Ipopt adapter `solver::solve`, with nothing special-cased.
//!
//! The checks are convergence checks, not loose thresholds: for each problem and scheme the
//! error of the optimal cost `e(N) = |J_N − J*|` is measured on a sequence of meshes halving
//! h, and the observed order `log₂(e(N) / e(2N))` must match the scheme's order (trapezoidal
//! 2, Hermite–Simpson 4) within ±0.2 on the finer pairs (the coarsest pair is allowed to be
//! pre-asymptotic, within ±0.5). With the errors printed (`--nocapture`), a table of error
//! versus N results.
//!
//! Solver accuracy: tol = constr_viol_tol = 1e-10, well below the smallest discretisation
//! error used in a rate (≈ 7e-9, brachistochrone, Hermite–Simpson, N = 40).
//!
//! Every solve runs twice: with the problems' exact Hessian of the Lagrangian and with L-BFGS
//! (the pedaling problem's current mode); the exact Hessians themselves are checked against
//! finite differences of the Lagrangian's gradient. Hermite–Simpson is run with free midpoint
//! controls and, where the problem has true controls, with midpoint controls interpolated
//! linearly ([`DaeStructure::controls`], as the pedaling problem declares its excitations).
//!
//! The problems and their derivations are documented in `tests/support/test_problems.rs`.

mod support;

use pedalopt::nlp::CollocationNlp;
use pedalopt::nlp::check::check_derivatives;
use pedalopt::solver::{IpoptSettings, NlpProblem, SolveReport, solve};
use pedalopt::transcription::{Dae, Scheme, Transcription};
use support::fd_jacobian::{FdJacobianNlp, FdScheme};
use support::test_problems::{DoubleIntegrator, MaxRangeBrachistochrone, PeriodicOscillator};

/// Which Hessian of the Lagrangian Ipopt uses: every test problem provides an exact one; the
/// pedaling problem currently runs with L-BFGS.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hessian {
    Exact,
    LimitedMemory,
}

const BOTH: [Hessian; 2] = [Hessian::Exact, Hessian::LimitedMemory];

fn settings(hessian: Hessian) -> IpoptSettings {
    IpoptSettings {
        tol: 1e-10,
        constr_viol_tol: 1e-10,
        max_iter: 3000,
        limited_memory: hessian == Hessian::LimitedMemory,
        ..IpoptSettings::default()
    }
}

fn run(nlp: &mut dyn NlpProblem, hessian: Hessian, what: &str) -> SolveReport {
    let r = solve(nlp, &settings(hessian), None).expect("valid problem");
    assert!(
        r.is_success(),
        "{what} ({hessian:?} Hessian): {:?} after {} iterations",
        r.status,
        r.iterations
    );
    assert_eq!(
        r.evaluation_seconds.hessian_count > 0,
        hessian == Hessian::Exact,
        "{what}: Hessian mode {hessian:?} not honoured"
    );
    r
}

fn solve_transcription<D: Dae>(
    t: Transcription<D>,
    x0: Vec<f64>,
    hessian: Hessian,
    what: &str,
) -> (CollocationNlp<D>, SolveReport) {
    let mut nlp = CollocationNlp::new(t, x0).expect("initial guess has the right size");
    let r = run(&mut nlp, hessian, what);
    (nlp, r)
}

/// Largest deviation of the solution's point variables `vars` from the exact trajectory.
fn trajectory_error<D: Dae, const K: usize>(
    t: &Transcription<D>,
    x: &[f64],
    vars: &[usize],
    exact: impl Fn(f64) -> [f64; K],
) -> f64 {
    let mut worst = 0.0f64;
    for (p, &s) in t.point_times().iter().enumerate() {
        let e = exact(s);
        for &j in vars {
            worst = worst.max((x[t.var(p, j)] - e[j]).abs());
        }
    }
    worst
}

/// Observed orders `log₂(e_i / e_{i+1})` of errors on meshes that halve h each time.
fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Print the convergence table and check the orders against `expected`.
#[track_caller]
fn assert_order(what: &str, ns: &[usize], cost_errors: &[f64], traj_errors: &[f64], expected: f64) {
    let orders = observed_orders(cost_errors);
    let torders = observed_orders(traj_errors);
    println!("{what}: expected order {expected}");
    println!(
        "  {:>4}  {:>12}  {:>6}  {:>14}  {:>6}",
        "N", "|J_N - J*|", "order", "max traj. err", "order"
    );
    for (i, n) in ns.iter().enumerate() {
        let o = if i > 0 {
            format!("{:.2}", orders[i - 1])
        } else {
            String::new()
        };
        let to = if i > 0 {
            format!("{:.2}", torders[i - 1])
        } else {
            String::new()
        };
        println!(
            "  {n:>4}  {:>12.3e}  {o:>6}  {:>14.3e}  {to:>6}",
            cost_errors[i], traj_errors[i]
        );
    }
    for (i, o) in orders.iter().enumerate() {
        let window = if i == 0 { 0.5 } else { 0.2 };
        assert!(
            (o - expected).abs() <= window,
            "{what}: observed order {o:.3} between N = {} and N = {} (expected {expected} ± {window}); errors {cost_errors:?}",
            ns[i],
            ns[i + 1]
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 1. Double integrator
// ---------------------------------------------------------------------------------------------

/// Exact optimum of the *discrete* trapezoidal problem, computed independently of the
/// transcription: with x and v eliminated, the end conditions are two linear constraints
/// `v_N = Σ w_j u_j = 0` and `x_N = Σ c_j u_j = 1` on the node controls (w: trapezoid weights,
/// `c_j = ∂x_N/∂u_j`), and the cost is `Σ w_j u_j²`. The weighted minimum-norm solution has
/// cost `[G⁻¹]₂₂` with `G = C W⁻¹ Cᵀ` (2 × 2).
fn double_integrator_trapezoidal_discrete_optimum(n: usize) -> f64 {
    let h = 1.0 / n as f64;
    let w = |j: usize, last: usize| if j == 0 || j == last { 0.5 * h } else { h };
    let mut c = vec![0.0; n + 1];
    for i in 1..=n {
        // v_i = Σ_{j ≤ i} w^{(i)}_j u_j (trapezoid on [0, t_i]); x_N = Σ_i w_i v_i.
        for (j, cj) in c.iter_mut().enumerate().take(i + 1) {
            *cj += w(i, n) * w(j, i);
        }
    }
    let g11: f64 = (0..=n).map(|j| w(j, n)).sum();
    let g12: f64 = c.iter().sum();
    let g22: f64 = c.iter().enumerate().map(|(j, cj)| cj * cj / w(j, n)).sum();
    g11 / (g11 * g22 - g12 * g12)
}

/// Trapezoidal: the solution is the exact discrete optimum, and that converges as O(h²).
///
/// The discrete optimum has the closed form `J_N = 12 N³ / (N³ − 4N + 3)` (found from the 2 × 2
/// normal equations above and verified in exact rational arithmetic for 2 ≤ N ≤ 120), so
/// `J_N − 12 = 48 h² + O(h³)`: second order with leading constant 48.
///
/// The states converge as O(h²) too; the control at the two end nodes converges only as O(h)
/// (0.39, 0.24, 0.14, 0.071 at N = 10…80), a known property of trapezoidal collocation at
/// the ends of an open horizon; it is printed, not asserted.
#[test]
fn double_integrator_trapezoidal_is_second_order() {
    for hessian in BOTH {
        let ns = [5, 10, 20, 40, 80];
        let mut cost = Vec::new();
        let mut traj = Vec::new();
        for &n in &ns {
            let t = DoubleIntegrator::transcription(Scheme::Trapezoidal, n);
            let x0 = DoubleIntegrator::initial_guess(&t);
            let what = format!("double integrator, trapezoidal, N = {n}");
            let (nlp, r) = solve_transcription(t, x0, hessian, &what);
            let discrete = double_integrator_trapezoidal_discrete_optimum(n);
            let nf = n as f64;
            let closed = 12.0 * nf.powi(3) / (nf.powi(3) - 4.0 * nf + 3.0);
            assert!(
                (discrete - closed).abs() < 1e-10 * closed,
                "N = {n}: discrete optimum {discrete} vs closed form {closed}"
            );
            assert!(
                (r.objective - discrete).abs() < 1e-8 * discrete,
                "N = {n}: Ipopt {} vs exact discrete optimum {discrete}",
                r.objective
            );
            let e = r.objective - DoubleIntegrator::OPTIMAL_COST;
            assert!(e > 0.0);
            // J_N − 12 = 48h² − 36h³ + O(h⁴): the leading term is within 10 % from N = 20 on.
            if n >= 20 {
                let ratio = e / (48.0 / (nf * nf));
                assert!((ratio - 1.0).abs() < 0.1, "N = {n}: error / 48h² = {ratio}");
            }
            cost.push(e.abs());
            traj.push(trajectory_error(
                &nlp.transcription,
                &r.x,
                &[0, 1],
                DoubleIntegrator::exact,
            ));
            let u0 = r.x[nlp.transcription.var(0, 2)];
            println!(
                "N = {n}: control at t = 0: {u0:.6} (exact 6; error {:.3e})",
                (u0 - 6.0).abs()
            );
        }
        assert_order(
            &format!("double integrator, trapezoidal, {hessian:?} Hessian (trajectory: x, v)"),
            &ns,
            &cost,
            &traj,
            2.0,
        );
    }
}

/// Hermite–Simpson reproduces the analytic optimum to solver precision on every mesh, with free
/// or linearly interpolated midpoint controls: the exact solution (x cubic, v quadratic, u
/// linear) satisfies the Simpson and Hermite-interpolation defects exactly (and the midpoint
/// interpolation of a linear u), and Simpson's rule integrates u² (quadratic) exactly, so the
/// continuous optimum is feasible for the discrete problem with the same cost (J_N ≤ 12); that
/// it is also the discrete optimum is what the solves show. There is no O(h⁴) error to see
/// here — the rates are checked on the brachistochrone and the oscillator.
#[test]
fn double_integrator_hermite_simpson_is_exact() {
    for hessian in BOTH {
        for interpolated in [false, true] {
            for n in [2, 5, 10, 40] {
                let mut dae = DoubleIntegrator::default();
                if interpolated {
                    dae = dae.with_interpolated_controls();
                }
                let t = DoubleIntegrator::transcription_of(dae, Scheme::HermiteSimpson, n);
                let x0 = DoubleIntegrator::initial_guess(&t);
                let what = format!(
                    "double integrator, Hermite–Simpson{}, N = {n}",
                    if interpolated {
                        " (interpolated controls)"
                    } else {
                        ""
                    }
                );
                let (nlp, r) = solve_transcription(t, x0, hessian, &what);
                let e = (r.objective - DoubleIntegrator::OPTIMAL_COST).abs();
                let te = trajectory_error(
                    &nlp.transcription,
                    &r.x,
                    &[0, 1, 2],
                    DoubleIntegrator::exact,
                );
                println!(
                    "{what}, {hessian:?} Hessian: |J - 12| = {e:.2e}, max trajectory error {te:.2e}"
                );
                assert!(e < 1e-8, "{what}: J = {}", r.objective);
                assert!(te < 1e-6, "{what}: trajectory error {te}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Maximum-range brachistochrone (nonlinear dynamics, nonlinear path constraint)
// ---------------------------------------------------------------------------------------------

fn brachistochrone(scheme: Scheme, ns: &[usize], expected: f64) {
    const G: f64 = 9.81;
    const T: f64 = 1.0;
    for hessian in BOTH {
        let mut cost = Vec::new();
        let mut traj = Vec::new();
        for &n in ns {
            let t = MaxRangeBrachistochrone::transcription(G, scheme, n, T);
            let x0 = MaxRangeBrachistochrone::initial_guess(&t);
            let what = format!("brachistochrone, {}, N = {n}", scheme.name());
            let (nlp, r) = solve_transcription(t, x0, hessian, &what);
            let dae = &nlp.transcription.dae;
            cost.push((r.objective - dae.optimal_cost(T)).abs());
            // States only: the control direction at t = 0 multiplies v(0) = 0 and is weakly
            // determined there.
            traj.push(trajectory_error(
                &nlp.transcription,
                &r.x,
                &[0, 1, 2],
                |s| dae.exact(T, s),
            ));
            // The path constraint holds at every point.
            let tr = &nlp.transcription;
            for p in 0..tr.n_points {
                let (s, c) = (r.x[tr.var(p, 3)], r.x[tr.var(p, 4)]);
                assert!((s * s + c * c - 1.0).abs() < 1e-8);
            }
        }
        assert_order(
            &format!(
                "max-range brachistochrone, {}, {hessian:?} Hessian",
                scheme.name()
            ),
            ns,
            &cost,
            &traj,
            expected,
        );
    }
}

#[test]
fn brachistochrone_trapezoidal_is_second_order() {
    brachistochrone(Scheme::Trapezoidal, &[10, 20, 40, 80], 2.0);
}

#[test]
fn brachistochrone_hermite_simpson_is_fourth_order() {
    brachistochrone(Scheme::HermiteSimpson, &[5, 10, 20, 40], 4.0);
}

// ---------------------------------------------------------------------------------------------
// 3. Periodic oscillator + rotor (periodic boundary with offset and anchors, mean constraint)
// ---------------------------------------------------------------------------------------------

fn periodic(scheme: Scheme, interpolated: bool, ns: &[usize], expected: f64) {
    for hessian in BOTH {
        let mut cost = Vec::new();
        let mut traj = Vec::new();
        for &n in ns {
            let mut dae = PeriodicOscillator::new(1.5, 0.5, 1.0);
            if interpolated {
                dae = dae.with_interpolated_controls();
            }
            let t = PeriodicOscillator::transcription_of(dae, scheme, n);
            let x0 = PeriodicOscillator::initial_guess(&t);
            let what = format!("periodic oscillator, {}, N = {n}", scheme.name());
            let (nlp, r) = solve_transcription(t, x0, hessian, &what);
            let dae = &nlp.transcription.dae;
            cost.push((r.objective - dae.optimal_cost()).abs());
            traj.push(trajectory_error(
                &nlp.transcription,
                &r.x,
                &[0, 1, 3, 4],
                |s| dae.exact(s),
            ));
        }
        assert_order(
            &format!(
                "periodic oscillator + rotor, {}{}, {hessian:?} Hessian",
                scheme.name(),
                if interpolated {
                    " (interpolated midpoint controls)"
                } else {
                    ""
                }
            ),
            ns,
            &cost,
            &traj,
            expected,
        );
    }
}

#[test]
fn periodic_oscillator_trapezoidal_is_second_order() {
    periodic(Scheme::Trapezoidal, false, &[10, 20, 40, 80], 2.0);
}

#[test]
fn periodic_oscillator_hermite_simpson_is_fourth_order() {
    periodic(Scheme::HermiteSimpson, false, &[5, 10, 20, 40], 4.0);
}

/// With the midpoint controls tied to the mean of the node values (what the pedaling problem
/// does), Hermite–Simpson is still fourth order here.
#[test]
fn periodic_oscillator_hermite_simpson_interpolated_controls_order() {
    periodic(Scheme::HermiteSimpson, true, &[5, 10, 20, 40], 4.0);
}

// ---------------------------------------------------------------------------------------------
// Derivatives
// ---------------------------------------------------------------------------------------------

/// A deterministic, irregular point (no special values such as 0 or ±1).
fn wiggly_point(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 0.6 * (1.7 * i as f64 + 0.3).sin() + 0.4)
        .collect()
}

fn check<D: Dae>(mut t: Transcription<D>, what: &str) {
    let x = wiggly_point(t.n_x());
    let rep = check_derivatives(&mut t, &x, &|_| 1e-4);
    let worst = rep
        .blocks
        .values()
        .map(|b| b.worst_relative_error)
        .fold(rep.gradient.worst_relative_error, f64::max);
    assert!(rep.passed(), "{what}: derivative check failed: {rep:#?}");
    assert!(worst < 1e-6, "{what}: worst relative error {worst:.2e}");
}

#[test]
fn known_answer_daes_pass_the_whole_problem_derivative_check() {
    for scheme in [Scheme::Trapezoidal, Scheme::HermiteSimpson] {
        check(
            DoubleIntegrator::transcription(scheme, 4),
            "double integrator",
        );
        check(
            DoubleIntegrator::transcription_of(
                DoubleIntegrator::default().with_interpolated_controls(),
                scheme,
                4,
            ),
            "double integrator (interpolated controls)",
        );
        check(
            MaxRangeBrachistochrone::transcription(9.81, scheme, 4, 1.0),
            "brachistochrone",
        );
        check(
            PeriodicOscillator::transcription(1.5, 0.5, 1.0, scheme, 4),
            "periodic oscillator",
        );
        check(
            PeriodicOscillator::transcription_of(
                PeriodicOscillator::new(1.5, 0.5, 1.0).with_interpolated_controls(),
                scheme,
                4,
            ),
            "periodic oscillator (interpolated controls)",
        );
    }
}

/// Gradient of the Lagrangian `σ ∇f + Jᵀλ` from the transcription's own gradient and Jacobian.
fn lagrangian_gradient<D: Dae>(
    t: &mut Transcription<D>,
    x: &[f64],
    sigma: f64,
    lambda: &[f64],
) -> Vec<f64> {
    let mut grad = vec![0.0; t.n_x()];
    assert!(t.gradient(x, true, &mut grad));
    let mut jac = vec![0.0; t.jacobian_nnz()];
    assert!(t.jacobian_values(x, false, &mut jac));
    let mut out: Vec<f64> = grad.iter().map(|g| sigma * g).collect();
    for (k, &(r, c)) in t.jacobian_structure().iter().enumerate() {
        out[c] += lambda[r] * jac[k];
    }
    out
}

/// The exact Hessian of the Lagrangian (DAE point Hessians assembled by the transcription with
/// defect-, quadrature- and mean-weighted multipliers) against central differences of the
/// Lagrangian's gradient, entry by entry, including the entries outside the declared pattern.
fn check_hessian<D: Dae>(mut t: Transcription<D>, what: &str) {
    let n = t.n_x();
    let x = wiggly_point(n);
    let lambda: Vec<f64> = (0..t.n_g())
        .map(|i| 0.8 * (0.9 * i as f64 + 1.1).cos())
        .collect();
    let sigma = 0.7;
    let structure = t.hessian_structure();
    let mut values = vec![0.0; structure.len()];
    assert!(t.has_hessian(), "{what}: no Hessian");
    assert!(t.prepare(&x, true));
    assert!(
        t.hessian_values(&x, sigma, &lambda, &mut values),
        "{what}: Hessian evaluation failed"
    );
    let mut analytic = vec![0.0; n * n];
    for (k, &(r, c)) in structure.iter().enumerate() {
        assert!(
            r >= c,
            "{what}: Hessian entry ({r}, {c}) above the diagonal"
        );
        analytic[r * n + c] += values[k];
    }
    let h = 1e-5;
    let mut xp = x.clone();
    let mut worst = 0.0f64;
    for c in 0..n {
        xp[c] = x[c] + h;
        let gp = lagrangian_gradient(&mut t, &xp, sigma, &lambda);
        xp[c] = x[c] - h;
        let gm = lagrangian_gradient(&mut t, &xp, sigma, &lambda);
        xp[c] = x[c];
        for r in c..n {
            let fd = (gp[r] - gm[r]) / (2.0 * h);
            let a = analytic[r * n + c];
            let e = (a - fd).abs() / a.abs().max(1.0);
            assert!(
                e < 1e-6,
                "{what}: Hessian ({}, {}): analytic {a}, fd {fd}",
                t.variable_name(r),
                t.variable_name(c)
            );
            worst = worst.max(e);
        }
    }
    println!("{what}: Hessian worst relative error {worst:.1e} over {n} x {n}");
}

#[test]
fn known_answer_exact_hessians_match_finite_differences() {
    for scheme in [Scheme::Trapezoidal, Scheme::HermiteSimpson] {
        check_hessian(
            DoubleIntegrator::transcription(scheme, 4),
            "double integrator",
        );
        check_hessian(
            MaxRangeBrachistochrone::transcription(9.81, scheme, 4, 1.0),
            "brachistochrone",
        );
        check_hessian(
            PeriodicOscillator::transcription(1.5, 0.5, 1.0, scheme, 4),
            "periodic oscillator",
        );
    }
}

/// The finite-difference Jacobian comparison mode reaches the same optimum.
#[test]
fn finite_difference_jacobian_solve_reaches_the_same_optimum() {
    let n = 20;
    for hessian in BOTH {
        let t = MaxRangeBrachistochrone::transcription(9.81, Scheme::HermiteSimpson, n, 1.0);
        let x0 = MaxRangeBrachistochrone::initial_guess(&t);
        let (_, analytic) =
            solve_transcription(t, x0.clone(), hessian, "brachistochrone, analytic Jacobian");
        let t = MaxRangeBrachistochrone::transcription(9.81, Scheme::HermiteSimpson, n, 1.0);
        let mut fd = FdJacobianNlp::new(CollocationNlp::new(t, x0).unwrap(), FdScheme::Central);
        let r = run(
            &mut fd,
            hessian,
            "brachistochrone, finite-difference Jacobian",
        );
        assert!(
            (r.objective - analytic.objective).abs() < 1e-8,
            "{hessian:?}: fd {} vs analytic {}",
            r.objective,
            analytic.objective
        );
    }
}
