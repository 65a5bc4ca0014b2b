//! Integration tests of the Ipopt adapter: Hock–Schittkowski 71 plus the failure paths (bad
//! options, infeasible problems, NaN evaluations, panics, early stop, malformed problems).
//!
//! Solves run one at a time behind the adapter's global lock, so these tests are safe under the
//! default multi-threaded test runner.

mod support;

use pedalopt::solver::{
    IpoptOption, IpoptSettings, IterationInfo, NlpProblem, NlpScaling, NlpScalingMethod,
    SolveStatus, SolverError, solve, solve_from,
};
use support::scratch::Scratch;

// ---------------------------------------------------------------------------------------------
// HS071
// ---------------------------------------------------------------------------------------------

/// min x1 x4 (x1+x2+x3) + x3  s.t.  x1x2x3x4 >= 25,  Σx² = 40,  1 <= x <= 5,  start (1,5,5,1).
#[derive(Default)]
struct Hs071 {
    /// Per-variable and per-constraint user scaling to report (`None`: no scaling).
    scaling: Option<NlpScaling>,
    /// Panic in `constraints` on this call (1-based).
    panic_on_constraints_call: Option<usize>,
    constraints_calls: usize,
    /// Starting point (`None`: the standard (1, 5, 5, 1)).
    start: Option<[f64; 4]>,
}

const X_STAR: [f64; 4] = [1.00000000, 4.74299963, 3.82114998, 1.37940829];
const F_STAR: f64 = 17.0140173;

fn grad_f(x: &[f64]) -> [f64; 4] {
    [
        x[3] * (2.0 * x[0] + x[1] + x[2]),
        x[0] * x[3],
        x[0] * x[3] + 1.0,
        x[0] * (x[0] + x[1] + x[2]),
    ]
}

fn jac_g(x: &[f64]) -> [[f64; 4]; 2] {
    [
        [
            x[1] * x[2] * x[3],
            x[0] * x[2] * x[3],
            x[0] * x[1] * x[3],
            x[0] * x[1] * x[2],
        ],
        [2.0 * x[0], 2.0 * x[1], 2.0 * x[2], 2.0 * x[3]],
    ]
}

impl NlpProblem for Hs071 {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_constraints(&self) -> usize {
        2
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(1.0);
        xu.fill(5.0);
        gl[0] = 25.0;
        gl[1] = 40.0;
        gu[1] = 40.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start.unwrap_or([1.0, 5.0, 5.0, 1.0]));
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..2).flat_map(|i| (0..4).map(move |j| (i, j))).collect()
    }
    fn objective(&mut self, x: &[f64], _new_x: bool) -> Option<f64> {
        Some(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn objective_gradient(&mut self, x: &[f64], _new_x: bool, grad: &mut [f64]) -> bool {
        grad.copy_from_slice(&grad_f(x));
        true
    }
    fn constraints(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        self.constraints_calls += 1;
        if Some(self.constraints_calls) == self.panic_on_constraints_call {
            panic!("deliberate test panic in constraints");
        }
        g[0] = x.iter().product();
        g[1] = x.iter().map(|v| v * v).sum();
        true
    }
    fn jacobian_values(&mut self, x: &[f64], _new_x: bool, values: &mut [f64]) -> bool {
        let j = jac_g(x);
        values[..4].copy_from_slice(&j[0]);
        values[4..].copy_from_slice(&j[1]);
        true
    }
    fn scaling(&self) -> Option<NlpScaling> {
        self.scaling.clone()
    }
}

fn tight() -> IpoptSettings {
    IpoptSettings {
        tol: 1e-10,
        ..IpoptSettings::default()
    }
}

fn assert_hs071_solution(x: &[f64], f: f64) {
    for (j, (&got, &want)) in x.iter().zip(&X_STAR).enumerate() {
        assert!(
            (got - want).abs() < 1e-6,
            "x[{j}] = {got:.10}, expected {want}"
        );
    }
    assert!((f - F_STAR).abs() < 1e-6, "f = {f:.10}, expected {F_STAR}");
}

#[test]
fn hs071_converges_to_known_solution() {
    let report = solve(&mut Hs071::default(), &tight(), None).unwrap();
    assert_eq!(report.status, SolveStatus::Optimal);
    assert!(report.is_success());
    assert!(report.callback_error.is_none());
    assert_hs071_solution(&report.x, report.objective);

    // Constraint values at the solution: both active (the ≥ 25 one up to Ipopt's default
    // bound_relax_factor of 1e-8, relative).
    assert!((report.g[0] - 25.0).abs() < 1e-6, "g0 = {}", report.g[0]);
    assert!((report.g[1] - 40.0).abs() < 1e-6, "g1 = {}", report.g[1]);

    assert!(report.iterations > 0 && report.iterations < 100);
    let t = &report.evaluation_seconds;
    assert!(t.objective_count > 0 && t.gradient_count > 0);
    assert!(t.constraints_count > 0 && t.jacobian_count > 0);
    assert!(t.total() >= 0.0 && t.total() <= report.wall_seconds);
    assert!((0.0..=1.0).contains(&report.evaluation_share()));
    assert_eq!(report.evaluation_failures, 0);
}

/// Known multipliers of HS071, derived from the KKT conditions at x*.
///
/// Ipopt's Lagrangian is `f + gᵀλ − z_Lᵀ(x − x_L) + z_Uᵀ(x − x_U)`. At x* only x1 sits on a
/// bound (its lower bound of 1). So for j = 2, 3, 4 stationarity reads
/// `∂f/∂x_j + λ1 ∂g1/∂x_j + λ2 ∂g2/∂x_j = 0`: three equations in (λ1, λ2). Their least-squares
/// solution at the 8-digit x* above is λ = (−0.55229366, 0.16146857), with residuals of about 2e-9
/// (the rounding of x*). Then `z_L1 = ∂f/∂x1 + λᵀ ∂g/∂x1 = 1.08787123`, and all other bound
/// multipliers are 0. These are also the values Ipopt's own HS071 example prints
/// (λ = −5.522937e-01, 1.614686e-01; z_L1 = 1.087871e+00).
///
/// Tolerance 1e-6: with tol = 1e-10, the dual infeasibility at termination is below ~1e-10, and
/// the constraint gradients at x* are well conditioned (λ changes by O(1) per unit of residual).
/// So Ipopt's λ is accurate to far better than 1e-6. The 8-digit rounding of x* moves the
/// reference λ by about 1e-8. Ipopt's bound relaxation (1e-8, relative) and the barrier
/// parameter at the end (mu ~ 1e-11) move z and λ by about 1e-8 as well. So 1e-6 leaves two
/// orders of margin and would still catch a sign or ordering bug.
#[test]
fn hs071_multipliers_match_kkt() {
    let report = solve(&mut Hs071::default(), &tight(), None).unwrap();
    assert!(report.is_success());
    let tol = 1e-6;

    let lambda_ref = [-0.55229366, 0.16146857];
    for (i, (&got, &want)) in report.multipliers_g.iter().zip(&lambda_ref).enumerate() {
        assert!(
            (got - want).abs() < tol,
            "lambda[{i}] = {got:.10}, expected {want}"
        );
    }
    let z_l_ref = [1.08787123, 0.0, 0.0, 0.0];
    for (j, &want) in z_l_ref.iter().enumerate() {
        let (zl, zu) = (report.multipliers_x_lower[j], report.multipliers_x_upper[j]);
        assert!(
            (zl - want).abs() < tol,
            "z_L[{j}] = {zl:e}, expected {want}"
        );
        assert!(zu.abs() < tol, "z_U[{j}] = {zu:e}");
        assert!(zl >= 0.0 && zu >= 0.0, "bound multipliers are non-negative");
    }

    // Stationarity at Ipopt's own solution, with Ipopt's own multipliers.
    let x = &report.x;
    let (gf, jg) = (grad_f(x), jac_g(x));
    for j in 0..4 {
        let r = gf[j] + report.multipliers_g[0] * jg[0][j] + report.multipliers_g[1] * jg[1][j]
            - report.multipliers_x_lower[j]
            + report.multipliers_x_upper[j];
        assert!(r.abs() < 1e-7, "Lagrangian gradient [{j}] = {r:e}");
    }
}

#[test]
fn hs071_with_user_scaling_reaches_same_solution() {
    let mut problem = Hs071 {
        scaling: Some(NlpScaling {
            objective: 0.5,
            variables: Some(vec![1.0, 0.5, 0.5, 2.0]),
            constraints: Some(vec![0.04, 0.025]),
        }),
        ..Hs071::default()
    };
    let report = solve(&mut problem, &tight(), None).unwrap();
    assert!(report.is_success(), "{}", report.status);
    // The objective is reported unscaled.
    assert_hs071_solution(&report.x, report.objective);
}

#[test]
fn hs071_with_typed_settings() {
    let settings = IpoptSettings {
        tol: 1e-10,
        mu_strategy: pedalopt::solver::MuStrategy::Adaptive,
        nlp_scaling_method: Some(NlpScalingMethod::None),
        max_cpu_time: 60.0,
        ..IpoptSettings::default()
    }
    .with_num_option("bound_push", 1e-3)
    .with_int_option("limited_memory_max_history", 8);
    let report = solve(&mut Hs071::default(), &settings, None).unwrap();
    assert!(report.is_success(), "{}", report.status);
    assert_hs071_solution(&report.x, report.objective);
}

#[test]
fn output_file_receives_ipopt_log() {
    let dir = Scratch::new("ipopt");
    let path = dir.join("ipopt.log");
    let settings = IpoptSettings {
        output_file: Some(path.clone()),
        file_print_level: 5,
        ..IpoptSettings::default()
    };
    let report = solve(&mut Hs071::default(), &settings, None).unwrap();
    assert!(report.is_success());
    let log = std::fs::read_to_string(&path).unwrap();
    assert!(
        log.contains("EXIT: Optimal Solution Found"),
        "log was:\n{log}"
    );
}

#[test]
fn unwritable_output_file_is_an_error() {
    let path = std::path::PathBuf::from("/nonexistent-dir-pedalopt/ipopt.log");
    let settings = IpoptSettings {
        output_file: Some(path.clone()),
        ..IpoptSettings::default()
    };
    let err = solve(&mut Hs071::default(), &settings, None).unwrap_err();
    assert_eq!(err, SolverError::OutputFile { path });
}

// ---------------------------------------------------------------------------------------------
// Options
// ---------------------------------------------------------------------------------------------

#[test]
fn unknown_option_name_is_an_error_naming_it() {
    let settings = IpoptSettings::default().with_num_option("no_such_option_xyz", 1.0);
    let err = solve(&mut Hs071::default(), &settings, None).unwrap_err();
    match &err {
        SolverError::OptionRejected { name, .. } => assert_eq!(name, "no_such_option_xyz"),
        other => panic!("expected OptionRejected, got {other:?}"),
    }
    assert!(err.to_string().contains("no_such_option_xyz"), "{err}");
}

#[test]
fn wrongly_typed_or_invalid_option_values_are_rejected() {
    // max_iter is an integer option in Ipopt.
    let settings = IpoptSettings::default().with_option("max_iter", IpoptOption::Num(10.0));
    let err = solve(&mut Hs071::default(), &settings, None).unwrap_err();
    assert!(matches!(&err, SolverError::OptionRejected { name, .. } if name == "max_iter"));

    // Not one of mu_strategy's allowed values.
    let settings = IpoptSettings::default().with_str_option("mu_strategy", "sideways");
    let err = solve(&mut Hs071::default(), &settings, None).unwrap_err();
    assert!(matches!(&err, SolverError::OptionRejected { name, .. } if name == "mu_strategy"));
}

#[test]
fn invalid_typed_setting_is_an_error_naming_it() {
    let settings = IpoptSettings {
        acceptable_tol: -1.0,
        ..IpoptSettings::default()
    };
    let err = solve(&mut Hs071::default(), &settings, None).unwrap_err();
    assert!(matches!(&err, SolverError::InvalidOption { name, .. } if name == "acceptable_tol"));
    assert!(err.to_string().contains("acceptable_tol"));
}

// ---------------------------------------------------------------------------------------------
// Failed solves are Ok(report) with a failure status
// ---------------------------------------------------------------------------------------------

/// One variable with a configurable objective. `x >= x_lower`, and optionally the constraint
/// `g(x) = x <= g_upper`.
struct Scalar {
    x_lower: f64,
    x0: f64,
    g_upper: Option<f64>,
    /// Objective: `None` marks the point as outside the domain.
    f: fn(f64) -> Option<f64>,
    df: fn(f64) -> f64,
}

impl NlpProblem for Scalar {
    fn num_variables(&self) -> usize {
        1
    }
    fn num_constraints(&self) -> usize {
        usize::from(self.g_upper.is_some())
    }
    fn bounds(&self, xl: &mut [f64], _xu: &mut [f64], _gl: &mut [f64], gu: &mut [f64]) {
        xl[0] = self.x_lower;
        if let Some(u) = self.g_upper {
            gu[0] = u;
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = self.x0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        if self.g_upper.is_some() {
            vec![(0, 0)]
        } else {
            vec![]
        }
    }
    fn objective(&mut self, x: &[f64], _new_x: bool) -> Option<f64> {
        (self.f)(x[0])
    }
    fn objective_gradient(&mut self, x: &[f64], _new_x: bool, grad: &mut [f64]) -> bool {
        grad[0] = (self.df)(x[0]);
        true
    }
    fn constraints(&mut self, x: &[f64], _new_x: bool, g: &mut [f64]) -> bool {
        g[0] = x[0];
        true
    }
    fn jacobian_values(&mut self, _x: &[f64], _new_x: bool, values: &mut [f64]) -> bool {
        values[0] = 1.0;
        true
    }
}

#[test]
fn infeasible_problem_returns_failure_status() {
    // x >= 1 as a bound and x <= 0 as a constraint.
    let mut problem = Scalar {
        x_lower: 1.0,
        x0: 2.0,
        g_upper: Some(0.0),
        f: |x| Some(x * x),
        df: |x| 2.0 * x,
    };
    let report = solve(&mut problem, &IpoptSettings::default(), None).unwrap();
    assert!(!report.is_success());
    assert!(
        matches!(
            report.status,
            SolveStatus::InfeasibleProblemDetected | SolveStatus::RestorationFailed
        ),
        "status {}",
        report.status
    );
}

#[test]
fn nan_objective_at_start_is_a_failure_status_not_a_panic() {
    let mut problem = Scalar {
        x_lower: f64::NEG_INFINITY,
        x0: 1.0,
        g_upper: None,
        f: |_| Some(f64::NAN),
        df: |_| 0.0,
    };
    let report = solve(&mut problem, &IpoptSettings::default(), None).unwrap();
    assert!(!report.is_success(), "status {}", report.status);
    assert!(report.evaluation_failures >= 1);
    assert!(report.callback_error.is_none());
}

#[test]
fn nan_objective_in_trial_region_is_recovered_by_backtracking() {
    // (x − 1)² is NaN for x < 0.5. From x0 = 10, the first L-BFGS step (initial Hessian
    // approximation = identity) is −∇f = −18 and lands at x = −8, inside the NaN region. Ipopt
    // must cut the step back and still converge.
    let mut problem = Scalar {
        x_lower: f64::NEG_INFINITY,
        x0: 10.0,
        g_upper: None,
        f: |x| {
            Some(if x < 0.5 {
                f64::NAN
            } else {
                (x - 1.0) * (x - 1.0)
            })
        },
        df: |x| 2.0 * (x - 1.0),
    };
    let report = solve(&mut problem, &tight(), None).unwrap();
    assert!(report.is_success(), "status {}", report.status);
    assert!((report.x[0] - 1.0).abs() < 1e-6, "x = {}", report.x[0]);
    assert!(
        report.evaluation_failures >= 1,
        "expected the NaN region to be hit"
    );
}

#[test]
fn nan_gradient_is_an_evaluation_failure() {
    let mut problem = Scalar {
        x_lower: f64::NEG_INFINITY,
        x0: 1.0,
        g_upper: None,
        f: |x| Some(x * x),
        df: |_| f64::NAN,
    };
    let report = solve(&mut problem, &IpoptSettings::default(), None).unwrap();
    assert!(!report.is_success(), "status {}", report.status);
    assert!(report.evaluation_failures >= 1);
}

#[test]
fn panic_in_callback_is_caught_and_recorded() {
    let mut problem = Hs071 {
        panic_on_constraints_call: Some(3),
        ..Hs071::default()
    };
    let report = solve(&mut problem, &IpoptSettings::default(), None).unwrap();
    assert!(!report.is_success());
    let error = report.callback_error.as_ref().expect("panic recorded");
    assert_eq!(error.callback, "constraints");
    assert!(error.panicked);
    assert!(error.message.contains("deliberate test panic"), "{error}");
    // The problem is not called again after the panic.
    assert_eq!(problem.constraints_calls, 3);

    // The adapter is still usable afterwards.
    let report = solve(&mut Hs071::default(), &tight(), None).unwrap();
    assert!(report.is_success());
}

#[test]
fn progress_callback_sees_iterations_and_can_stop() {
    let mut seen = Vec::new();
    let mut progress = |info: &IterationInfo| {
        seen.push(*info);
        info.iteration < 3
    };
    let report = solve(&mut Hs071::default(), &tight(), Some(&mut progress)).unwrap();
    assert_eq!(report.status, SolveStatus::UserRequestedStop);
    assert!(!report.is_success());
    assert_eq!(report.iterations, 3);
    let iterations: Vec<usize> = seen.iter().map(|i| i.iteration).collect();
    assert_eq!(iterations, [0, 1, 2, 3]);
    let first = &seen[0];
    assert!(
        (first.objective - 16.0 - 0.10969292).abs() < 1e-6,
        "f(x0) = {}",
        first.objective
    );
    assert!(first.primal_infeasibility > 0.0 && first.mu > 0.0);
    assert!(
        seen.iter()
            .all(|i| i.elapsed_seconds >= i.evaluation_seconds)
    );
    assert!(report.progress_seconds >= 0.0);
}

#[test]
fn panic_in_progress_callback_stops_the_solve() {
    let mut progress = |info: &IterationInfo| -> bool {
        if info.iteration == 2 {
            panic!("progress bar exploded");
        }
        true
    };
    let report = solve(&mut Hs071::default(), &tight(), Some(&mut progress)).unwrap();
    assert_eq!(report.status, SolveStatus::UserRequestedStop);
    let error = report.callback_error.expect("panic recorded");
    assert_eq!(error.callback, "progress");
    assert!(error.message.contains("exploded"));
}

#[test]
fn iteration_limit_is_a_status() {
    let settings = IpoptSettings {
        max_iter: 2,
        ..IpoptSettings::default()
    };
    let report = solve(&mut Hs071::default(), &settings, None).unwrap();
    assert_eq!(report.status, SolveStatus::MaximumIterationsExceeded);
    assert_eq!(report.iterations, 2);
}

// ---------------------------------------------------------------------------------------------
// Malformed problems are errors naming the culprit
// ---------------------------------------------------------------------------------------------

/// HS071 with hooks to corrupt its definition.
struct Broken {
    x_bounds: Option<(usize, f64, f64)>,
    g_bounds: Option<(usize, f64, f64)>,
    x0: Option<(usize, f64)>,
    extra_jacobian_entry: Option<(usize, usize)>,
    scaling: Option<NlpScaling>,
    inner: Hs071,
}

impl Broken {
    fn new() -> Self {
        Self {
            x_bounds: None,
            g_bounds: None,
            x0: None,
            extra_jacobian_entry: None,
            scaling: None,
            inner: Hs071::default(),
        }
    }
}

impl NlpProblem for Broken {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_constraints(&self) -> usize {
        2
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        self.inner.bounds(xl, xu, gl, gu);
        if let Some((i, l, u)) = self.x_bounds {
            (xl[i], xu[i]) = (l, u);
        }
        if let Some((i, l, u)) = self.g_bounds {
            (gl[i], gu[i]) = (l, u);
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x);
        if let Some((i, v)) = self.x0 {
            x[i] = v;
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = self.inner.jacobian_structure();
        s.extend(self.extra_jacobian_entry);
        s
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
    fn jacobian_values(&mut self, x: &[f64], new_x: bool, values: &mut [f64]) -> bool {
        self.inner.jacobian_values(x, new_x, &mut values[..8])
    }
    fn scaling(&self) -> Option<NlpScaling> {
        self.scaling.clone()
    }
}

fn solve_err(problem: &mut Broken) -> SolverError {
    solve(problem, &IpoptSettings::default(), None).unwrap_err()
}

#[test]
fn inverted_variable_bounds_name_the_index() {
    let mut p = Broken::new();
    p.x_bounds = Some((2, 3.0, 2.0));
    let err = solve_err(&mut p);
    assert_eq!(
        err,
        SolverError::InvertedVariableBounds {
            index: 2,
            lower: 3.0,
            upper: 2.0
        }
    );
    assert!(err.to_string().contains("variable 2"), "{err}");
}

#[test]
fn inverted_constraint_bounds_name_the_index() {
    let mut p = Broken::new();
    p.g_bounds = Some((1, 41.0, 40.0));
    let err = solve_err(&mut p);
    assert!(
        matches!(err, SolverError::InvertedConstraintBounds { index: 1, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("constraint 1"), "{err}");
}

#[test]
fn nan_or_wrong_infinite_bounds_name_the_index() {
    let mut p = Broken::new();
    p.x_bounds = Some((3, f64::NAN, 5.0));
    let err = solve_err(&mut p);
    assert!(
        matches!(
            err,
            SolverError::InvalidBound {
                which: "x_lower",
                index: 3,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("x_lower[3]"), "{err}");

    let mut p = Broken::new();
    p.g_bounds = Some((0, 25.0, f64::NEG_INFINITY));
    let err = solve_err(&mut p);
    assert!(
        matches!(
            err,
            SolverError::InvalidBound {
                which: "g_upper",
                index: 0,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn nan_initial_point_names_the_index() {
    let mut p = Broken::new();
    p.x0 = Some((1, f64::NAN));
    let err = solve_err(&mut p);
    assert!(
        matches!(err, SolverError::NonFiniteInitialPoint { index: 1, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("x[1]"), "{err}");
}

#[test]
fn jacobian_entry_out_of_range_names_the_entry() {
    let mut p = Broken::new();
    p.extra_jacobian_entry = Some((2, 0)); // row 2 of a 2-row Jacobian
    let err = solve_err(&mut p);
    assert_eq!(
        err,
        SolverError::JacobianEntryOutOfRange {
            entry: 8,
            row: 2,
            col: 0,
            m: 2,
            n: 4
        }
    );
}

#[test]
fn bad_scaling_is_an_error() {
    let mut p = Broken::new();
    p.scaling = Some(NlpScaling {
        objective: 1.0,
        variables: Some(vec![1.0; 3]),
        constraints: None,
    });
    assert!(matches!(
        solve_err(&mut p),
        SolverError::DimensionMismatch {
            expected: 4,
            found: 3,
            ..
        }
    ));

    let mut p = Broken::new();
    p.scaling = Some(NlpScaling {
        objective: 1.0,
        variables: None,
        constraints: Some(vec![1.0, -2.0]),
    });
    let err = solve_err(&mut p);
    assert!(err.to_string().contains("constraints[1]"), "{err}");
}

#[test]
fn structural_errors() {
    struct Empty;
    impl NlpProblem for Empty {
        fn num_variables(&self) -> usize {
            0
        }
        fn num_constraints(&self) -> usize {
            0
        }
        fn bounds(&self, _: &mut [f64], _: &mut [f64], _: &mut [f64], _: &mut [f64]) {}
        fn initial_point(&self, _: &mut [f64]) {}
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![]
        }
        fn objective(&mut self, _: &[f64], _: bool) -> Option<f64> {
            Some(0.0)
        }
        fn objective_gradient(&mut self, _: &[f64], _: bool, _: &mut [f64]) -> bool {
            true
        }
        fn constraints(&mut self, _: &[f64], _: bool, _: &mut [f64]) -> bool {
            true
        }
        fn jacobian_values(&mut self, _: &[f64], _: bool, _: &mut [f64]) -> bool {
            true
        }
    }
    assert_eq!(
        solve(&mut Empty, &IpoptSettings::default(), None).unwrap_err(),
        SolverError::NoVariables
    );

    // A constraint with no Jacobian entries.
    struct NoJacobian(Scalar);
    impl NlpProblem for NoJacobian {
        fn num_variables(&self) -> usize {
            1
        }
        fn num_constraints(&self) -> usize {
            1
        }
        fn bounds(&self, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) {
            self.0.bounds(a, b, c, d)
        }
        fn initial_point(&self, x: &mut [f64]) {
            self.0.initial_point(x)
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![]
        }
        fn objective(&mut self, x: &[f64], n: bool) -> Option<f64> {
            self.0.objective(x, n)
        }
        fn objective_gradient(&mut self, x: &[f64], n: bool, g: &mut [f64]) -> bool {
            self.0.objective_gradient(x, n, g)
        }
        fn constraints(&mut self, x: &[f64], n: bool, g: &mut [f64]) -> bool {
            self.0.constraints(x, n, g)
        }
        fn jacobian_values(&mut self, _: &[f64], _: bool, _: &mut [f64]) -> bool {
            true
        }
    }
    let mut p = NoJacobian(Scalar {
        x_lower: 0.0,
        x0: 1.0,
        g_upper: Some(2.0),
        f: |x| Some(x),
        df: |_| 1.0,
    });
    assert_eq!(
        solve(&mut p, &IpoptSettings::default(), None).unwrap_err(),
        SolverError::EmptyJacobian { m: 1 }
    );
}

#[test]
fn nested_solve_is_an_error_not_a_deadlock() {
    let mut nested_result = None;
    let mut progress = |_: &IterationInfo| {
        if nested_result.is_none() {
            nested_result = Some(solve(
                &mut Hs071::default(),
                &IpoptSettings::default(),
                None,
            ));
        }
        true
    };
    let report = solve(&mut Hs071::default(), &tight(), Some(&mut progress)).unwrap();
    assert!(report.is_success());
    assert_eq!(
        nested_result.unwrap().unwrap_err(),
        SolverError::NestedSolve
    );
}

// ---------------------------------------------------------------------------------------------
// Warm start with multipliers (`solve_from`)
// ---------------------------------------------------------------------------------------------

#[test]
fn warm_start_from_the_optimum_with_its_multipliers_stays_there() {
    let cold = solve(&mut Hs071::default(), &tight(), None).unwrap();
    assert!(cold.is_success());
    let warm_settings = tight()
        .with_str_option("warm_start_init_point", "yes")
        .with_num_option("mu_init", 1e-9)
        .with_num_option("warm_start_bound_push", 1e-9)
        .with_num_option("warm_start_mult_bound_push", 1e-9);
    let mut at_optimum = Hs071 {
        start: Some([cold.x[0], cold.x[1], cold.x[2], cold.x[3]]),
        ..Hs071::default()
    };
    let warm = solve_from(
        &mut at_optimum,
        &warm_settings,
        None,
        Some(&cold.multipliers()),
    )
    .unwrap();
    assert!(warm.is_success(), "{}", warm.status);
    assert_hs071_solution(&warm.x, warm.objective);
    // (On HS071 a primal-only start at the optimum with the same barrier also takes 4
    // iterations, measured; the pedaling problem's same-mesh warm start is checked in
    // tests/mesh_sequence.rs.)
    assert!(
        warm.iterations < cold.iterations,
        "warm {} vs cold {} iterations",
        warm.iterations,
        cold.iterations
    );
    for (a, b) in warm.multipliers_g.iter().zip(&cold.multipliers_g) {
        assert!((a - b).abs() < 1e-6, "multipliers moved: {a} vs {b}");
    }
}

#[test]
fn starting_multipliers_of_the_wrong_size_or_sign_are_refused() {
    let good = solve(&mut Hs071::default(), &tight(), None)
        .unwrap()
        .multipliers();
    let mut short = good.clone();
    short.g.pop();
    let e = solve_from(&mut Hs071::default(), &tight(), None, Some(&short)).unwrap_err();
    assert!(
        matches!(
            e,
            SolverError::DimensionMismatch {
                expected: 2,
                found: 1,
                ..
            }
        ),
        "{e}"
    );
    let mut negative = good.clone();
    negative.x_lower[2] = -1.0;
    let e = solve_from(&mut Hs071::default(), &tight(), None, Some(&negative)).unwrap_err();
    assert!(e.to_string().contains("x_lower[2]"), "{e}");
    let mut nan = good;
    nan.g[0] = f64::NAN;
    let e = solve_from(&mut Hs071::default(), &tight(), None, Some(&nan)).unwrap_err();
    assert!(e.to_string().contains("g[0]"), "{e}");
}
