//! Safe Ipopt adapter: typed settings, one [`solve`] call per NLP, and a [`SolveReport`] with the
//! solution, multipliers, status and timings.
//!
//! Control flow: [`solve`] gathers and validates the problem data (bounds, starting point,
//! Jacobian structure, scaling) and the settings. It then creates the Ipopt problem (freed by a
//! drop guard on every path), sets the options and calls `IpoptSolve`. Ipopt calls back into the
//! `extern "C"` trampolines at the bottom of this file. They receive a pointer to a `Context`
//! that holds the `&mut dyn NlpProblem`, check every slice length, time each evaluation with
//! [`Instant`], and run the user code inside [`std::panic::catch_unwind`], so a panic never
//! unwinds into C++.
//!
//! Ipopt reads an `ipopt.opt` options file from the working directory, if there is one, when a
//! solve starts. Options in that file can override these settings. That is Ipopt's behaviour, and
//! the adapter does not change it.

use std::cell::Cell;
use std::ffi::{CString, c_char};
use std::fmt;
use std::panic::{self, AssertUnwindSafe};
use std::path::PathBuf;
use std::ptr::{self, NonNull};
use std::sync::Mutex;
use std::time::Instant;

use super::ffi::{self, Bool, FALSE, Index, Number, TRUE, UserDataPtr};
use super::{NlpProblem, NlpScaling, SolverError};

/// Version of the Ipopt found at build time (from pkg-config), or `"unknown"`.
pub const IPOPT_VERSION: &str = env!("PEDALOPT_IPOPT_VERSION");

// ---------------------------------------------------------------------------------------------
// Settings
// ---------------------------------------------------------------------------------------------

/// Ipopt's barrier parameter update strategy (`mu_strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MuStrategy {
    /// Fiacco–McCormick monotone decrease (Ipopt's default).
    #[default]
    Monotone,
    /// Adaptive update. Often fewer iterations on well-scaled problems.
    Adaptive,
}

impl MuStrategy {
    fn as_ipopt(self) -> &'static str {
        match self {
            MuStrategy::Monotone => "monotone",
            MuStrategy::Adaptive => "adaptive",
        }
    }
}

/// Ipopt's NLP scaling (`nlp_scaling_method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NlpScalingMethod {
    /// No scaling.
    None,
    /// Scaling factors from [`NlpProblem::scaling`].
    UserScaling,
    /// Gradient-based scaling at the starting point (Ipopt's default).
    GradientBased,
    /// Equilibration-based scaling. Needs HSL's MC19, which Debian's build does not include.
    EquilibrationBased,
}

impl NlpScalingMethod {
    fn as_ipopt(self) -> &'static str {
        match self {
            NlpScalingMethod::None => "none",
            NlpScalingMethod::UserScaling => "user-scaling",
            NlpScalingMethod::GradientBased => "gradient-based",
            NlpScalingMethod::EquilibrationBased => "equilibration-based",
        }
    }
}

/// Ipopt's finite-difference derivative checker (`derivative_test`), run at the starting point.
///
/// Ipopt prints what it finds to its log: to the console at `print_level >= 4`, or to
/// `output_file`. Tolerance and verbosity are set with the extra options
/// `derivative_test_tol`, `derivative_test_perturbation` and `derivative_test_print_all`.
/// Only the first-order test is offered; the exact Hessians are checked by this crate's own
/// tests and `pedalopt check-derivatives` instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DerivativeTest {
    /// No derivative test (Ipopt's default).
    #[default]
    None,
    /// Check the objective gradient and the constraint Jacobian.
    FirstOrder,
}

impl DerivativeTest {
    fn as_ipopt(self) -> &'static str {
        match self {
            DerivativeTest::None => "none",
            DerivativeTest::FirstOrder => "first-order",
        }
    }
}

/// A value for a free-form Ipopt option. The variant must match the option's type in Ipopt.
/// For example `max_iter` is an integer, and `Num(3000.0)` is rejected for it.
#[derive(Debug, Clone, PartialEq)]
pub enum IpoptOption {
    Str(String),
    Int(i32),
    Num(f64),
}

impl fmt::Display for IpoptOption {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IpoptOption::Str(s) => write!(f, "\"{s}\""),
            IpoptOption::Int(i) => write!(f, "{i}"),
            IpoptOption::Num(x) => write!(f, "{x:e}"),
        }
    }
}

/// Typed Ipopt settings. `Default` gives Ipopt's own defaults, except `print_level = 0`, which
/// keeps Ipopt silent (the banner is suppressed too).
#[derive(Debug, Clone, PartialEq)]
pub struct IpoptSettings {
    /// Convergence tolerance on the scaled NLP error (`tol`, > 0). Ipopt default 1e-8.
    pub tol: f64,
    /// Absolute tolerance on the unscaled constraint violation (`constr_viol_tol`, > 0).
    /// Ipopt default 1e-4.
    pub constr_viol_tol: f64,
    /// "Acceptable" tolerance (`acceptable_tol`, > 0). Ipopt default 1e-6.
    pub acceptable_tol: f64,
    /// Iteration limit (`max_iter`, at most `i32::MAX`). Ipopt default 3000.
    pub max_iter: u32,
    /// CPU-time limit in seconds (`max_cpu_time`, > 0). Ipopt default 1e6.
    pub max_cpu_time: f64,
    /// Console verbosity (`print_level`, 0–12). Default 0 (silent). Ipopt's own default is 5.
    pub print_level: i32,
    /// Linear solver (`linear_solver`). Default `"mumps"`, the only one in Debian's build.
    pub linear_solver: String,
    /// Barrier parameter strategy (`mu_strategy`).
    pub mu_strategy: MuStrategy,
    /// NLP scaling (`nlp_scaling_method`). `None` means `user-scaling` if the problem provides
    /// [`NlpProblem::scaling`], and Ipopt's default (`gradient-based`) otherwise.
    pub nlp_scaling_method: Option<NlpScalingMethod>,
    /// Derivative checker (`derivative_test`).
    pub derivative_test: DerivativeTest,
    /// Also write Ipopt's log to this file, at `file_print_level`.
    pub output_file: Option<PathBuf>,
    /// Verbosity of `output_file` (0–12). Default 5.
    pub file_print_level: i32,
    /// Any other Ipopt options, set after the typed ones (so they take precedence), in order.
    /// `hessian_approximation` is reserved: use `limited_memory` instead.
    pub extra_options: Vec<(String, IpoptOption)>,
    /// Use the limited-memory (L-BFGS) Hessian approximation even when the problem provides
    /// an exact Hessian of the Lagrangian (default: false — exact when available).
    pub limited_memory: bool,
}

impl Default for IpoptSettings {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            constr_viol_tol: 1e-4,
            acceptable_tol: 1e-6,
            max_iter: 3000,
            max_cpu_time: 1e6,
            print_level: 0,
            linear_solver: "mumps".to_string(),
            mu_strategy: MuStrategy::Monotone,
            nlp_scaling_method: None,
            derivative_test: DerivativeTest::None,
            output_file: None,
            file_print_level: 5,
            extra_options: Vec::new(),
            limited_memory: false,
        }
    }
}

impl IpoptSettings {
    /// Adds a free-form option (builder style); an option of the same name set earlier is
    /// replaced, so `extra_options` holds each name once.
    pub fn with_option(mut self, name: impl Into<String>, value: IpoptOption) -> Self {
        let name = name.into();
        self.extra_options.retain(|(n, _)| *n != name);
        self.extra_options.push((name, value));
        self
    }

    /// Adds a free-form string option.
    pub fn with_str_option(self, name: impl Into<String>, value: impl Into<String>) -> Self {
        self.with_option(name, IpoptOption::Str(value.into()))
    }

    /// Adds a free-form integer option.
    pub fn with_int_option(self, name: impl Into<String>, value: i32) -> Self {
        self.with_option(name, IpoptOption::Int(value))
    }

    /// Adds a free-form numeric option.
    pub fn with_num_option(self, name: impl Into<String>, value: f64) -> Self {
        self.with_option(name, IpoptOption::Num(value))
    }

    /// Checks the settings without calling Ipopt. On failure the error names the option.
    /// Whether Ipopt knows an extra option's name is only found out when the solve sets it
    /// ([`SolverError::OptionRejected`]).
    pub fn validate(&self) -> Result<(), SolverError> {
        fn bad(name: &str, reason: impl Into<String>) -> SolverError {
            SolverError::InvalidOption {
                name: name.to_string(),
                reason: reason.into(),
            }
        }
        for (name, value) in [
            ("tol", self.tol),
            ("constr_viol_tol", self.constr_viol_tol),
            ("acceptable_tol", self.acceptable_tol),
            ("max_cpu_time", self.max_cpu_time),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(bad(name, format!("must be finite and > 0, got {value}")));
            }
        }
        if self.max_iter > i32::MAX as u32 {
            return Err(bad(
                "max_iter",
                format!("must be at most {}, got {}", i32::MAX, self.max_iter),
            ));
        }
        for (name, level) in [
            ("print_level", self.print_level),
            ("file_print_level", self.file_print_level),
        ] {
            if !(0..=12).contains(&level) {
                return Err(bad(name, format!("must be in 0..=12, got {level}")));
            }
        }
        check_c_string("linear_solver", &self.linear_solver)?;
        if self.linear_solver.is_empty() {
            return Err(bad("linear_solver", "must not be empty"));
        }
        if let Some(path) = &self.output_file {
            match path.to_str() {
                Some(s) if !s.is_empty() => check_c_string("output_file", s)?,
                _ => return Err(bad("output_file", "path must be non-empty valid UTF-8")),
            }
        }
        for (name, value) in &self.extra_options {
            if name.is_empty() {
                return Err(bad("<empty name>", "extra option with an empty name"));
            }
            check_c_string(name, name)?;
            match value {
                IpoptOption::Str(s) => check_c_string(name, s)?,
                IpoptOption::Num(x) if !x.is_finite() => {
                    return Err(bad(name, format!("value must be finite, got {x}")));
                }
                _ => {}
            }
            if name == "hessian_approximation" {
                return Err(bad(
                    name,
                    "set `IpoptSettings::limited_memory` instead (an exact Hessian is used when \
                     the problem provides one)",
                ));
            }
        }
        Ok(())
    }

    /// The full option list handed to Ipopt, in order.
    #[cfg(test)]
    fn ipopt_options(&self, problem_has_scaling: bool) -> Vec<(String, IpoptOption)> {
        self.ipopt_options_with(problem_has_scaling, false)
    }

    /// The option list, with an exact Hessian when `exact_hessian`.
    fn ipopt_options_with(
        &self,
        problem_has_scaling: bool,
        exact_hessian: bool,
    ) -> Vec<(String, IpoptOption)> {
        let s = |v: &str| IpoptOption::Str(v.to_string());
        let mut options = vec![
            (
                "print_level".to_string(),
                IpoptOption::Int(self.print_level),
            ),
            ("tol".to_string(), IpoptOption::Num(self.tol)),
            (
                "constr_viol_tol".to_string(),
                IpoptOption::Num(self.constr_viol_tol),
            ),
            (
                "acceptable_tol".to_string(),
                IpoptOption::Num(self.acceptable_tol),
            ),
            (
                "max_iter".to_string(),
                IpoptOption::Int(self.max_iter as i32),
            ),
            (
                "max_cpu_time".to_string(),
                IpoptOption::Num(self.max_cpu_time),
            ),
            ("linear_solver".to_string(), s(&self.linear_solver)),
            ("mu_strategy".to_string(), s(self.mu_strategy.as_ipopt())),
            (
                "derivative_test".to_string(),
                s(self.derivative_test.as_ipopt()),
            ),
            (
                "hessian_approximation".to_string(),
                s(if exact_hessian {
                    "exact"
                } else {
                    "limited-memory"
                }),
            ),
        ];
        // Ipopt reads an options file `ipopt.opt` from the working directory by default, which
        // would let a stray file change results without a trace. Only the settings given here
        // count: no options file (an explicit `option_file_name` in `extra_options` still
        // wins, as it is set later).
        options.push(("option_file_name".to_string(), s("")));
        if self.print_level == 0 {
            // `sb` ("skip banner") suppresses the copyright banner, which Ipopt prints even at
            // print_level 0.
            options.push(("sb".to_string(), s("yes")));
        }
        let scaling = match self.nlp_scaling_method {
            Some(method) => Some(method),
            None if problem_has_scaling => Some(NlpScalingMethod::UserScaling),
            None => None,
        };
        if let Some(method) = scaling {
            options.push(("nlp_scaling_method".to_string(), s(method.as_ipopt())));
        }
        options.extend(self.extra_options.iter().cloned());
        options
    }
}

fn check_c_string(option: &str, value: &str) -> Result<(), SolverError> {
    if value.contains('\0') {
        return Err(SolverError::InvalidOption {
            name: option.to_string(),
            reason: "contains a NUL byte".to_string(),
        });
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Results
// ---------------------------------------------------------------------------------------------

/// Outcome of a solve: one variant per Ipopt `ApplicationReturnStatus`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SolveStatus {
    /// `Solve_Succeeded` (0): converged to `tol`.
    Optimal,
    /// `Solved_To_Acceptable_Level` (1): converged to the "acceptable" tolerances.
    Acceptable,
    /// `Infeasible_Problem_Detected` (2): converged to a point of local infeasibility.
    InfeasibleProblemDetected,
    /// `Search_Direction_Becomes_Too_Small` (3).
    SearchDirectionTooSmall,
    /// `Diverging_Iterates` (4): iterates grew beyond `diverging_iterates_tol`.
    DivergingIterates,
    /// `User_Requested_Stop` (5): the progress callback returned false, or a callback failed.
    UserRequestedStop,
    /// `Feasible_Point_Found` (6): feasibility-only mode found a feasible point.
    FeasiblePointFound,
    /// `Maximum_Iterations_Exceeded` (-1).
    MaximumIterationsExceeded,
    /// `Restoration_Failed` (-2).
    RestorationFailed,
    /// `Error_In_Step_Computation` (-3).
    ErrorInStepComputation,
    /// `Maximum_CpuTime_Exceeded` (-4).
    MaximumCpuTimeExceeded,
    /// `Not_Enough_Degrees_Of_Freedom` (-10): more equality constraints than free variables.
    NotEnoughDegreesOfFreedom,
    /// `Invalid_Problem_Definition` (-11).
    InvalidProblemDefinition,
    /// `Invalid_Option` (-12): an option was accepted when set but rejected at solve time, for
    /// example a linear solver that is not available.
    InvalidOption,
    /// `Invalid_Number_Detected` (-13): NaN/Inf from an evaluation where Ipopt cannot recover,
    /// or an evaluation failure at the starting point.
    InvalidNumberDetected,
    /// `Unrecoverable_Exception` (-100).
    UnrecoverableException,
    /// `NonIpopt_Exception_Thrown` (-101).
    NonIpoptExceptionThrown,
    /// `Insufficient_Memory` (-102).
    InsufficientMemory,
    /// `Internal_Error` (-199).
    InternalError,
    /// A code that Ipopt 3.11 does not define.
    Unknown(i32),
}

impl SolveStatus {
    /// Maps an Ipopt `ApplicationReturnStatus` code.
    pub fn from_code(code: i32) -> Self {
        use ffi::status::*;
        match code {
            SOLVE_SUCCEEDED => Self::Optimal,
            SOLVED_TO_ACCEPTABLE_LEVEL => Self::Acceptable,
            INFEASIBLE_PROBLEM_DETECTED => Self::InfeasibleProblemDetected,
            SEARCH_DIRECTION_BECOMES_TOO_SMALL => Self::SearchDirectionTooSmall,
            DIVERGING_ITERATES => Self::DivergingIterates,
            USER_REQUESTED_STOP => Self::UserRequestedStop,
            FEASIBLE_POINT_FOUND => Self::FeasiblePointFound,
            MAXIMUM_ITERATIONS_EXCEEDED => Self::MaximumIterationsExceeded,
            RESTORATION_FAILED => Self::RestorationFailed,
            ERROR_IN_STEP_COMPUTATION => Self::ErrorInStepComputation,
            MAXIMUM_CPUTIME_EXCEEDED => Self::MaximumCpuTimeExceeded,
            NOT_ENOUGH_DEGREES_OF_FREEDOM => Self::NotEnoughDegreesOfFreedom,
            INVALID_PROBLEM_DEFINITION => Self::InvalidProblemDefinition,
            INVALID_OPTION => Self::InvalidOption,
            INVALID_NUMBER_DETECTED => Self::InvalidNumberDetected,
            UNRECOVERABLE_EXCEPTION => Self::UnrecoverableException,
            NONIPOPT_EXCEPTION_THROWN => Self::NonIpoptExceptionThrown,
            INSUFFICIENT_MEMORY => Self::InsufficientMemory,
            INTERNAL_ERROR => Self::InternalError,
            other => Self::Unknown(other),
        }
    }

    /// The Ipopt `ApplicationReturnStatus` code.
    pub fn code(self) -> i32 {
        use ffi::status::*;
        match self {
            Self::Optimal => SOLVE_SUCCEEDED,
            Self::Acceptable => SOLVED_TO_ACCEPTABLE_LEVEL,
            Self::InfeasibleProblemDetected => INFEASIBLE_PROBLEM_DETECTED,
            Self::SearchDirectionTooSmall => SEARCH_DIRECTION_BECOMES_TOO_SMALL,
            Self::DivergingIterates => DIVERGING_ITERATES,
            Self::UserRequestedStop => USER_REQUESTED_STOP,
            Self::FeasiblePointFound => FEASIBLE_POINT_FOUND,
            Self::MaximumIterationsExceeded => MAXIMUM_ITERATIONS_EXCEEDED,
            Self::RestorationFailed => RESTORATION_FAILED,
            Self::ErrorInStepComputation => ERROR_IN_STEP_COMPUTATION,
            Self::MaximumCpuTimeExceeded => MAXIMUM_CPUTIME_EXCEEDED,
            Self::NotEnoughDegreesOfFreedom => NOT_ENOUGH_DEGREES_OF_FREEDOM,
            Self::InvalidProblemDefinition => INVALID_PROBLEM_DEFINITION,
            Self::InvalidOption => INVALID_OPTION,
            Self::InvalidNumberDetected => INVALID_NUMBER_DETECTED,
            Self::UnrecoverableException => UNRECOVERABLE_EXCEPTION,
            Self::NonIpoptExceptionThrown => NONIPOPT_EXCEPTION_THROWN,
            Self::InsufficientMemory => INSUFFICIENT_MEMORY,
            Self::InternalError => INTERNAL_ERROR,
            Self::Unknown(code) => code,
        }
    }

    /// `Optimal` or `Acceptable`.
    pub fn is_success(self) -> bool {
        matches!(self, Self::Optimal | Self::Acceptable)
    }

    /// Ipopt's own name for the status (`Solve_Succeeded`, ...).
    pub fn ipopt_name(self) -> &'static str {
        match self {
            Self::Optimal => "Solve_Succeeded",
            Self::Acceptable => "Solved_To_Acceptable_Level",
            Self::InfeasibleProblemDetected => "Infeasible_Problem_Detected",
            Self::SearchDirectionTooSmall => "Search_Direction_Becomes_Too_Small",
            Self::DivergingIterates => "Diverging_Iterates",
            Self::UserRequestedStop => "User_Requested_Stop",
            Self::FeasiblePointFound => "Feasible_Point_Found",
            Self::MaximumIterationsExceeded => "Maximum_Iterations_Exceeded",
            Self::RestorationFailed => "Restoration_Failed",
            Self::ErrorInStepComputation => "Error_In_Step_Computation",
            Self::MaximumCpuTimeExceeded => "Maximum_CpuTime_Exceeded",
            Self::NotEnoughDegreesOfFreedom => "Not_Enough_Degrees_Of_Freedom",
            Self::InvalidProblemDefinition => "Invalid_Problem_Definition",
            Self::InvalidOption => "Invalid_Option",
            Self::InvalidNumberDetected => "Invalid_Number_Detected",
            Self::UnrecoverableException => "Unrecoverable_Exception",
            Self::NonIpoptExceptionThrown => "NonIpopt_Exception_Thrown",
            Self::InsufficientMemory => "Insufficient_Memory",
            Self::InternalError => "Internal_Error",
            Self::Unknown(_) => "Unknown",
        }
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Unknown(code) => write!(f, "unknown Ipopt status {code}"),
            other => write!(f, "{} ({})", other.ipopt_name(), other.code()),
        }
    }
}

/// Which phase the algorithm is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgorithmMode {
    Regular,
    /// Feasibility restoration phase.
    Restoration,
}

/// Per-iteration state, passed to the progress callback: the values Ipopt hands to its
/// intermediate callback, which correspond to the columns of its iteration log. In Ipopt 3.11
/// the infeasibilities refer to the scaled problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    /// Iteration number, 0 for the starting point.
    pub iteration: usize,
    pub mode: AlgorithmMode,
    pub objective: f64,
    /// Primal infeasibility (max-norm constraint violation), `inf_pr`.
    pub primal_infeasibility: f64,
    /// Dual infeasibility (max-norm of the Lagrangian gradient), `inf_du`.
    pub dual_infeasibility: f64,
    /// Barrier parameter, `mu`.
    pub mu: f64,
    /// Max-norm of the primal step, `||d||`.
    pub step_norm: f64,
    /// Hessian regularisation, `lg(rg)` (here not in log form).
    pub regularization: f64,
    /// Dual step size, `alpha_du`.
    pub alpha_dual: f64,
    /// Primal step size, `alpha_pr`.
    pub alpha_primal: f64,
    /// Number of backtracking line-search trials, `ls`.
    pub line_search_trials: usize,
    /// Wall time since the solve started.
    pub elapsed_seconds: f64,
    /// Wall time spent in problem evaluations so far (see [`EvalTimes::total`]).
    pub evaluation_seconds: f64,
}

/// Wall time spent in, and number of calls to, each evaluation method of the problem.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EvalTimes {
    pub objective: f64,
    pub gradient: f64,
    pub constraints: f64,
    pub jacobian: f64,
    pub objective_count: usize,
    pub gradient_count: usize,
    pub constraints_count: usize,
    pub jacobian_count: usize,
    /// Exact Hessian of the Lagrangian (zero with the limited-memory approximation).
    pub hessian: f64,
    pub hessian_count: usize,
}

impl EvalTimes {
    /// Add another solve's times and counts (e.g. a continuation stage) to these.
    pub fn accumulate(&mut self, other: &EvalTimes) {
        self.objective += other.objective;
        self.gradient += other.gradient;
        self.constraints += other.constraints;
        self.jacobian += other.jacobian;
        self.hessian += other.hessian;
        self.objective_count += other.objective_count;
        self.gradient_count += other.gradient_count;
        self.constraints_count += other.constraints_count;
        self.jacobian_count += other.jacobian_count;
        self.hessian_count += other.hessian_count;
    }

    /// Total seconds in function and derivative evaluations.
    pub fn total(&self) -> f64 {
        self.objective + self.gradient + self.constraints + self.jacobian + self.hessian
    }
}

/// A callback that could not complete: a panic in user code, or an internal inconsistency (a
/// size or pointer that Ipopt passed and that did not match the problem). After the first
/// one, all later callbacks report failure and the solve is stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CallbackError {
    /// `objective`, `gradient`, `constraints`, `jacobian` or `progress`.
    pub callback: &'static str,
    pub message: String,
    /// True if user code panicked.
    pub panicked: bool,
}

impl fmt::Display for CallbackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.panicked {
            write!(f, "{} callback panicked: {}", self.callback, self.message)
        } else {
            write!(f, "{} callback failed: {}", self.callback, self.message)
        }
    }
}

/// Result of a solve that ran. Check [`SolveReport::is_success`] before using `x`.
///
/// If Ipopt stopped before its first iterate (for example an evaluation failure at the
/// starting point, or `Invalid_Option` at solve time), `x` is the starting point. `g`,
/// `objective` and the multipliers are then whatever Ipopt left there: NaN or 0 (we fill them in
/// beforehand: g and objective with NaN, multipliers with 0). Ipopt 3.11 sometimes overwrites
/// the objective with 0.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    pub status: SolveStatus,
    /// Final primal point (length n).
    pub x: Vec<f64>,
    /// Constraint values at `x` (length m).
    pub g: Vec<f64>,
    /// Constraint multipliers λ (length m). Ipopt's convention: the Lagrangian is
    /// `f + gᵀλ − z_Lᵀ(x − x_L) + z_Uᵀ(x − x_U)`. So λ_i < 0 for an active lower bound of g_i
    /// in a minimisation, and λ_i > 0 for an active upper bound.
    pub multipliers_g: Vec<f64>,
    /// Lower-bound multipliers z_L ≥ 0 (length n).
    pub multipliers_x_lower: Vec<f64>,
    /// Upper-bound multipliers z_U ≥ 0 (length n).
    pub multipliers_x_upper: Vec<f64>,
    /// Objective at `x` (unscaled).
    pub objective: f64,
    /// Number of iterations (the last iteration number Ipopt reported).
    pub iterations: usize,
    /// Iterations whose step needed a Hessian regularisation (`lg(rg)` in Ipopt's log): an
    /// inertia correction, i.e. at least one factorisation more than the plain step.
    pub regularised_iterations: usize,
    /// Wall time of the whole `IpoptSolve` call.
    pub wall_seconds: f64,
    /// Wall time and call counts of the problem's evaluation methods.
    pub evaluation_seconds: EvalTimes,
    /// Evaluations that reported failure (`None`/`false`, or non-finite values).
    pub evaluation_failures: usize,
    /// Wall time spent in the caller's progress callback.
    pub progress_seconds: f64,
    /// The first callback error (panic or internal inconsistency), if any. When this is `Some`,
    /// the solve was stopped and is not a success.
    pub callback_error: Option<CallbackError>,
}

impl SolveReport {
    /// The status is `Optimal`/`Acceptable` and no callback failed.
    pub fn is_success(&self) -> bool {
        self.status.is_success() && self.callback_error.is_none()
    }

    /// Share of the solve's wall time spent in function and derivative evaluations (0–1).
    pub fn evaluation_share(&self) -> f64 {
        if self.wall_seconds > 0.0 {
            self.evaluation_seconds.total() / self.wall_seconds
        } else {
            0.0
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Solving
// ---------------------------------------------------------------------------------------------

/// Ipopt with validated settings.
#[derive(Debug, Clone, Default)]
pub struct IpoptSolver {
    settings: IpoptSettings,
}

impl IpoptSolver {
    /// Validates `settings` ([`IpoptSettings::validate`]).
    pub fn new(settings: IpoptSettings) -> Result<Self, SolverError> {
        settings.validate()?;
        Ok(Self { settings })
    }

    pub fn settings(&self) -> &IpoptSettings {
        &self.settings
    }

    /// See [`solve`].
    pub fn solve(
        &self,
        problem: &mut dyn NlpProblem,
        progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
    ) -> Result<SolveReport, SolverError> {
        solve(problem, &self.settings, progress)
    }
}

/// Solves `problem` with Ipopt.
///
/// `progress` is called once per iteration, and returning `false` stops the solve
/// ([`SolveStatus::UserRequestedStop`]).
///
/// Returns `Err` only for invalid input: bad settings or options, a malformed problem (sizes,
/// Jacobian structure, NaN or inverted bounds, non-finite starting point, bad scaling), or a
/// nested call. Every solve that runs gives `Ok`, failed ones included. Check
/// [`SolveReport::is_success`].
///
/// Solves in one process are serialised by a global lock (MUMPS is not thread-safe).
pub fn solve(
    problem: &mut dyn NlpProblem,
    settings: &IpoptSettings,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
) -> Result<SolveReport, SolverError> {
    solve_from(problem, settings, progress, None)
}

/// Multipliers of an NLP in Ipopt's convention (see [`SolveReport::multipliers_g`]): the
/// starting multipliers of a warm start (stored as such in a result's `solution.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Multipliers {
    /// Constraint multipliers λ (length m).
    pub g: Vec<f64>,
    /// Lower-bound multipliers z_L ≥ 0 (length n).
    pub x_lower: Vec<f64>,
    /// Upper-bound multipliers z_U ≥ 0 (length n).
    pub x_upper: Vec<f64>,
}

impl SolveReport {
    /// The final multipliers, for a later warm start.
    pub fn multipliers(&self) -> Multipliers {
        Multipliers {
            g: self.multipliers_g.clone(),
            x_lower: self.multipliers_x_lower.clone(),
            x_upper: self.multipliers_x_upper.clone(),
        }
    }

    /// Count an earlier stage of the same solve (an exponent-homotopy or coarser-mesh stage)
    /// into this report: its iterations, regularised iterations and evaluation times. Wall
    /// time is the caller's to set (stages may have set-up time between them).
    pub fn add_earlier_stage(&mut self, earlier: &SolveReport) {
        self.iterations += earlier.iterations;
        self.regularised_iterations += earlier.regularised_iterations;
        self.evaluation_seconds
            .accumulate(&earlier.evaluation_seconds);
    }
}

/// [`solve`] with starting multipliers. Ipopt uses them only with the option
/// `warm_start_init_point yes` (set it in `settings`; without it they are ignored, as Ipopt
/// does). Lengths must be m, n and n; non-finite or negative bound multipliers are refused.
pub fn solve_from(
    problem: &mut dyn NlpProblem,
    settings: &IpoptSettings,
    progress: Option<&mut dyn FnMut(&IterationInfo) -> bool>,
    initial_multipliers: Option<&Multipliers>,
) -> Result<SolveReport, SolverError> {
    settings.validate()?;
    if IN_SOLVE.with(Cell::get) {
        return Err(SolverError::NestedSolve);
    }
    let data = ProblemData::gather(problem, !settings.limited_memory)?;
    if let Some(w) = initial_multipliers {
        for (which, what, values, expected, nonnegative) in [
            ("g", "initial constraint multipliers", &w.g, data.m, false),
            (
                "x_lower",
                "initial lower-bound multipliers",
                &w.x_lower,
                data.n,
                true,
            ),
            (
                "x_upper",
                "initial upper-bound multipliers",
                &w.x_upper,
                data.n,
                true,
            ),
        ] {
            if values.len() != expected {
                return Err(SolverError::DimensionMismatch {
                    what,
                    expected,
                    found: values.len(),
                });
            }
            if let Some((index, &value)) = values
                .iter()
                .enumerate()
                .find(|(_, v)| !v.is_finite() || (nonnegative && **v < 0.0))
            {
                return Err(SolverError::InvalidInitialMultiplier {
                    which,
                    index,
                    value,
                });
            }
        }
    }
    let options = settings.ipopt_options_with(data.scaling.is_some(), !data.hess_rows.is_empty());

    // Poisoning is harmless here: the lock guards no data, only exclusive use of Ipopt/MUMPS.
    let _lock = SOLVE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    super::process::before_solve();
    IN_SOLVE.with(|flag| flag.set(true));
    let _in_solve = InSolveGuard;

    let n = data.n;
    let m = data.m;
    let mut x_lower = data.x_lower;
    let mut x_upper = data.x_upper;
    let mut g_lower = data.g_lower;
    let mut g_upper = data.g_upper;
    // SAFETY: the bound arrays have lengths n and m as passed (Ipopt copies them). The sizes
    // fit `Index` (checked in `gather`), and the callbacks match the C signatures.
    let raw = unsafe {
        ffi::CreateIpoptProblem(
            n as Index,
            x_lower.as_mut_ptr(),
            x_upper.as_mut_ptr(),
            m as Index,
            g_lower.as_mut_ptr(),
            g_upper.as_mut_ptr(),
            data.jac_rows.len() as Index,
            data.hess_rows.len() as Index,
            0,
            Some(eval_f),
            Some(eval_g),
            Some(eval_grad_f),
            Some(eval_jac_g),
            Some(eval_h),
        )
    };
    let handle = ProblemHandle(NonNull::new(raw).ok_or(SolverError::CreateFailed)?);

    for (name, value) in &options {
        handle.set_option(name, value)?;
    }
    if let Some(path) = &settings.output_file {
        handle.open_output_file(path, settings.file_print_level)?;
    }
    if let Some(scaling) = &data.scaling {
        handle.set_scaling(scaling)?;
    }
    // SAFETY: valid handle, and the callback matches the C signature.
    unsafe { ffi::SetIntermediateCallback(handle.as_ptr(), Some(intermediate)) };

    let mut x = data.x0;
    let mut g = vec![f64::NAN; m];
    let mut objective = f64::NAN;
    // Zero multipliers unless given: they are inputs only with `warm_start_init_point yes`.
    let (mut multipliers_g, mut multipliers_x_lower, mut multipliers_x_upper) =
        match initial_multipliers {
            None => (vec![0.0; m], vec![0.0; n], vec![0.0; n]),
            Some(w) => (w.g.clone(), w.x_lower.clone(), w.x_upper.clone()),
        };

    let start = Instant::now();
    let mut context = Context {
        problem,
        progress,
        n,
        m,
        jac_rows: data.jac_rows,
        jac_cols: data.jac_cols,
        hess_rows: data.hess_rows,
        hess_cols: data.hess_cols,
        start,
        times: EvalTimes::default(),
        evaluation_failures: 0,
        progress_seconds: 0.0,
        iterations: 0,
        regularised_iterations: 0,
        error: None,
    };
    let context_ptr: *mut Context<'_, '_> = &mut context;
    // SAFETY: all arrays have the lengths given at creation. `context` outlives the call and is
    // only reached through `context_ptr` (by the callbacks, one at a time on this thread) until
    // IpoptSolve returns.
    let code = unsafe {
        ffi::IpoptSolve(
            handle.as_ptr(),
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut objective,
            multipliers_g.as_mut_ptr(),
            multipliers_x_lower.as_mut_ptr(),
            multipliers_x_upper.as_mut_ptr(),
            context_ptr.cast(),
        )
    };
    let wall_seconds = start.elapsed().as_secs_f64();
    drop(handle);

    Ok(SolveReport {
        status: SolveStatus::from_code(code),
        x,
        g,
        multipliers_g,
        multipliers_x_lower,
        multipliers_x_upper,
        objective,
        iterations: context.iterations,
        regularised_iterations: context.regularised_iterations,
        wall_seconds,
        evaluation_seconds: context.times,
        evaluation_failures: context.evaluation_failures,
        progress_seconds: context.progress_seconds,
        callback_error: context.error,
    })
}

static SOLVE_LOCK: Mutex<()> = Mutex::new(());

thread_local! {
    static IN_SOLVE: Cell<bool> = const { Cell::new(false) };
}

struct InSolveGuard;

impl Drop for InSolveGuard {
    fn drop(&mut self) {
        IN_SOLVE.with(|flag| flag.set(false));
    }
}

/// Owns an `IpoptProblem` and frees it on drop, on every exit path.
struct ProblemHandle(NonNull<ffi::IpoptProblemInfo>);

impl ProblemHandle {
    fn as_ptr(&self) -> ffi::IpoptProblem {
        self.0.as_ptr()
    }

    fn set_option(&self, name: &str, value: &IpoptOption) -> Result<(), SolverError> {
        let c = |s: &str| {
            CString::new(s).map_err(|_| SolverError::InvalidOption {
                name: name.to_string(),
                reason: "contains a NUL byte".to_string(),
            })
        };
        let key = c(name)?;
        let key_ptr = key.as_ptr() as *mut c_char;
        // SAFETY: valid handle and NUL-terminated strings that outlive the call. Ipopt only
        // reads them.
        let accepted = unsafe {
            match value {
                IpoptOption::Str(v) => {
                    let val = c(v)?;
                    ffi::AddIpoptStrOption(self.as_ptr(), key_ptr, val.as_ptr() as *mut c_char)
                }
                IpoptOption::Int(v) => ffi::AddIpoptIntOption(self.as_ptr(), key_ptr, *v),
                IpoptOption::Num(v) => ffi::AddIpoptNumOption(self.as_ptr(), key_ptr, *v),
            }
        };
        if accepted == FALSE {
            return Err(SolverError::OptionRejected {
                name: name.to_string(),
                value: value.to_string(),
            });
        }
        Ok(())
    }

    fn open_output_file(&self, path: &std::path::Path, level: i32) -> Result<(), SolverError> {
        let error = || SolverError::OutputFile {
            path: path.to_path_buf(),
        };
        let name = CString::new(path.to_str().ok_or_else(error)?).map_err(|_| error())?;
        // SAFETY: valid handle and a NUL-terminated string. Ipopt copies it.
        let ok =
            unsafe { ffi::OpenIpoptOutputFile(self.as_ptr(), name.as_ptr() as *mut c_char, level) };
        if ok == FALSE {
            return Err(error());
        }
        Ok(())
    }

    fn set_scaling(&self, scaling: &NlpScaling) -> Result<(), SolverError> {
        // Ipopt copies the arrays. NULL means "no scaling" for that part.
        let mut x_scaling = scaling.variables.clone();
        let mut g_scaling = scaling.constraints.clone().filter(|v| !v.is_empty());
        let x_ptr = x_scaling
            .as_mut()
            .map_or(ptr::null_mut(), |v| v.as_mut_ptr());
        let g_ptr = g_scaling
            .as_mut()
            .map_or(ptr::null_mut(), |v| v.as_mut_ptr());
        // SAFETY: valid handle. The arrays have lengths n and m (checked in `gather`) or are NULL.
        let ok =
            unsafe { ffi::SetIpoptProblemScaling(self.as_ptr(), scaling.objective, x_ptr, g_ptr) };
        if ok == FALSE {
            return Err(SolverError::InvalidOption {
                name: "nlp_scaling".to_string(),
                reason: "Ipopt rejected the user scaling (SetIpoptProblemScaling)".to_string(),
            });
        }
        Ok(())
    }
}

impl Drop for ProblemHandle {
    fn drop(&mut self) {
        // SAFETY: the pointer came from CreateIpoptProblem and is freed exactly once.
        unsafe { ffi::FreeIpoptProblem(self.0.as_ptr()) }
    }
}

/// Validated problem data, gathered before Ipopt is involved.
struct ProblemData {
    n: usize,
    m: usize,
    x_lower: Vec<f64>,
    x_upper: Vec<f64>,
    g_lower: Vec<f64>,
    g_upper: Vec<f64>,
    x0: Vec<f64>,
    jac_rows: Vec<Index>,
    jac_cols: Vec<Index>,
    hess_rows: Vec<Index>,
    hess_cols: Vec<Index>,
    scaling: Option<NlpScaling>,
}

impl ProblemData {
    fn gather(problem: &dyn NlpProblem, want_hessian: bool) -> Result<Self, SolverError> {
        let n = problem.num_variables();
        let m = problem.num_constraints();
        if n == 0 {
            return Err(SolverError::NoVariables);
        }
        check_index("number of variables", n)?;
        check_index("number of constraints", m)?;

        let mut x_lower = vec![f64::NEG_INFINITY; n];
        let mut x_upper = vec![f64::INFINITY; n];
        let mut g_lower = vec![f64::NEG_INFINITY; m];
        let mut g_upper = vec![f64::INFINITY; m];
        problem.bounds(&mut x_lower, &mut x_upper, &mut g_lower, &mut g_upper);
        check_bounds("x_lower", "x_upper", &x_lower, &x_upper).map_err(|e| match e {
            BoundsIssue::Invalid(e) => e,
            BoundsIssue::Inverted {
                index,
                lower,
                upper,
            } => SolverError::InvertedVariableBounds {
                index,
                lower,
                upper,
            },
        })?;
        check_bounds("g_lower", "g_upper", &g_lower, &g_upper).map_err(|e| match e {
            BoundsIssue::Invalid(e) => e,
            BoundsIssue::Inverted {
                index,
                lower,
                upper,
            } => SolverError::InvertedConstraintBounds {
                index,
                lower,
                upper,
            },
        })?;

        let mut x0 = vec![0.0; n];
        problem.initial_point(&mut x0);
        if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SolverError::NonFiniteInitialPoint { index, value });
        }

        let structure = problem.jacobian_structure();
        check_index("number of Jacobian entries", structure.len())?;
        if m > 0 && structure.is_empty() {
            return Err(SolverError::EmptyJacobian { m });
        }
        let mut jac_rows = Vec::with_capacity(structure.len());
        let mut jac_cols = Vec::with_capacity(structure.len());
        for (entry, &(row, col)) in structure.iter().enumerate() {
            if row >= m || col >= n {
                return Err(SolverError::JacobianEntryOutOfRange {
                    entry,
                    row,
                    col,
                    m,
                    n,
                });
            }
            // Both fit: row < m <= i32::MAX and col < n <= i32::MAX.
            jac_rows.push(row as Index);
            jac_cols.push(col as Index);
        }

        let scaling = problem.scaling();
        if let Some(s) = &scaling {
            check_scaling(s, n, m)?;
        }

        let (mut hess_rows, mut hess_cols) = (Vec::new(), Vec::new());
        if want_hessian && let Some(h) = problem.hessian_structure() {
            check_index("number of Hessian entries", h.len())?;
            for (entry, &(row, col)) in h.iter().enumerate() {
                if row >= n || col > row {
                    return Err(SolverError::HessianEntryInvalid { entry, row, col, n });
                }
                hess_rows.push(row as Index);
                hess_cols.push(col as Index);
            }
        }

        Ok(Self {
            n,
            m,
            x_lower,
            x_upper,
            g_lower,
            g_upper,
            x0,
            jac_rows,
            jac_cols,
            hess_rows,
            hess_cols,
            scaling,
        })
    }
}

fn check_index(what: &'static str, value: usize) -> Result<(), SolverError> {
    if value > i32::MAX as usize {
        return Err(SolverError::TooLarge { what, value });
    }
    Ok(())
}

enum BoundsIssue {
    Invalid(SolverError),
    Inverted {
        index: usize,
        lower: f64,
        upper: f64,
    },
}

fn check_bounds(
    lower_name: &'static str,
    upper_name: &'static str,
    lower: &[f64],
    upper: &[f64],
) -> Result<(), BoundsIssue> {
    for (index, (&lo, &up)) in lower.iter().zip(upper).enumerate() {
        if lo.is_nan() || lo == f64::INFINITY {
            return Err(BoundsIssue::Invalid(SolverError::InvalidBound {
                which: lower_name,
                index,
                value: lo,
            }));
        }
        if up.is_nan() || up == f64::NEG_INFINITY {
            return Err(BoundsIssue::Invalid(SolverError::InvalidBound {
                which: upper_name,
                index,
                value: up,
            }));
        }
        if lo > up {
            return Err(BoundsIssue::Inverted {
                index,
                lower: lo,
                upper: up,
            });
        }
    }
    Ok(())
}

fn check_scaling(scaling: &NlpScaling, n: usize, m: usize) -> Result<(), SolverError> {
    if !(scaling.objective.is_finite() && scaling.objective != 0.0) {
        return Err(SolverError::InvalidScaling {
            factor: "objective".to_string(),
            value: scaling.objective,
            requirement: "finite and nonzero",
        });
    }
    for (what, factors, expected) in [
        ("variables", &scaling.variables, n),
        ("constraints", &scaling.constraints, m),
    ] {
        let Some(factors) = factors else { continue };
        if factors.len() != expected {
            return Err(SolverError::DimensionMismatch {
                what: if what == "variables" {
                    "variable scaling"
                } else {
                    "constraint scaling"
                },
                expected,
                found: factors.len(),
            });
        }
        if let Some((index, &value)) = factors
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(SolverError::InvalidScaling {
                factor: format!("{what}[{index}]"),
                value,
                requirement: "finite and > 0",
            });
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Callbacks
// ---------------------------------------------------------------------------------------------

/// State shared with the trampolines through Ipopt's user-data pointer.
struct Context<'p, 'c> {
    problem: &'p mut dyn NlpProblem,
    progress: Option<&'c mut dyn FnMut(&IterationInfo) -> bool>,
    n: usize,
    m: usize,
    jac_rows: Vec<Index>,
    jac_cols: Vec<Index>,
    hess_rows: Vec<Index>,
    hess_cols: Vec<Index>,
    start: Instant,
    times: EvalTimes,
    evaluation_failures: usize,
    progress_seconds: f64,
    iterations: usize,
    regularised_iterations: usize,
    error: Option<CallbackError>,
}

impl Context<'_, '_> {
    /// Converts a problem method's outcome into Ipopt's Bool and counts failures.
    fn eval_result(&mut self, ok: bool) -> Bool {
        if ok {
            TRUE
        } else {
            self.evaluation_failures += 1;
            FALSE
        }
    }
}

/// Runs a callback body on the context behind `user_data`. A panic or an `Err` is recorded as
/// the solve's [`CallbackError`] and turned into FALSE. Once an error has been recorded, later
/// callbacks return FALSE at once, without calling the problem again.
///
/// # Safety
/// `user_data` must be the `*mut Context` passed to `IpoptSolve`, and no other reference to the
/// context may be live.
unsafe fn dispatch(
    user_data: UserDataPtr,
    callback: &'static str,
    body: impl FnOnce(&mut Context<'_, '_>) -> Result<Bool, String>,
) -> Bool {
    if user_data.is_null() {
        return FALSE;
    }
    // SAFETY: see the function contract. Ipopt runs callbacks one at a time on the solving thread.
    let ctx = unsafe { &mut *user_data.cast::<Context<'_, '_>>() };
    if ctx.error.is_some() {
        return FALSE;
    }
    match panic::catch_unwind(AssertUnwindSafe(|| body(&mut *ctx))) {
        Ok(Ok(result)) => result,
        Ok(Err(message)) => {
            ctx.error = Some(CallbackError {
                callback,
                message,
                panicked: false,
            });
            FALSE
        }
        Err(payload) => {
            let message = if let Some(s) = payload.downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = payload.downcast_ref::<String>() {
                s.clone()
            } else {
                "non-string panic payload".to_string()
            };
            ctx.error = Some(CallbackError {
                callback,
                message,
                panicked: true,
            });
            FALSE
        }
    }
}

/// Read-only view of an Ipopt array, after checking that Ipopt's length matches ours.
///
/// # Safety
/// If `ptr` is non-null, it must point to at least `len` valid values for `'s`.
unsafe fn input_slice<'s, T>(
    ptr: *const T,
    len: Index,
    expected: usize,
    what: &str,
) -> Result<&'s [T], String> {
    check_len(ptr.is_null(), len, expected, what)?;
    if expected == 0 {
        return Ok(&[]);
    }
    // SAFETY: non-null (checked) and valid for `expected == len` elements (function contract).
    Ok(unsafe { std::slice::from_raw_parts(ptr, expected) })
}

/// Mutable view of an Ipopt output array. See [`input_slice`].
///
/// # Safety
/// If `ptr` is non-null, it must point to at least `len` writable values for `'s`, not aliased.
unsafe fn output_slice<'s, T>(
    ptr: *mut T,
    len: Index,
    expected: usize,
    what: &str,
) -> Result<&'s mut [T], String> {
    check_len(ptr.is_null(), len, expected, what)?;
    if expected == 0 {
        return Ok(&mut []);
    }
    // SAFETY: as in `input_slice`, plus exclusive access (function contract).
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, expected) })
}

fn check_len(is_null: bool, len: Index, expected: usize, what: &str) -> Result<(), String> {
    if usize::try_from(len).ok() != Some(expected) {
        return Err(format!(
            "Ipopt passed {what} of length {len}, expected {expected}"
        ));
    }
    if is_null && expected > 0 {
        return Err(format!("Ipopt passed a NULL {what}"));
    }
    Ok(())
}

fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

unsafe extern "C" fn eval_f(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    obj_value: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: Ipopt passes our context and valid arrays of the sizes it states.
    unsafe {
        dispatch(user_data, "objective", |ctx| {
            let x = input_slice(x, n, ctx.n, "x")?;
            let out = output_slice(obj_value, 1, 1, "objective value")?;
            let t = Instant::now();
            let value = ctx.problem.objective(x, new_x != FALSE);
            ctx.times.objective += t.elapsed().as_secs_f64();
            ctx.times.objective_count += 1;
            Ok(match value {
                Some(v) if v.is_finite() => {
                    out[0] = v;
                    TRUE
                }
                _ => ctx.eval_result(false),
            })
        })
    }
}

unsafe extern "C" fn eval_grad_f(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    grad_f: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: as in `eval_f`.
    unsafe {
        dispatch(user_data, "gradient", |ctx| {
            let x = input_slice(x, n, ctx.n, "x")?;
            let grad = output_slice(grad_f, n, ctx.n, "gradient")?;
            grad.fill(0.0);
            let t = Instant::now();
            let ok = ctx.problem.objective_gradient(x, new_x != FALSE, grad);
            ctx.times.gradient += t.elapsed().as_secs_f64();
            ctx.times.gradient_count += 1;
            Ok(ctx.eval_result(ok && all_finite(grad)))
        })
    }
}

unsafe extern "C" fn eval_g(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    m: Index,
    g: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: as in `eval_f`.
    unsafe {
        dispatch(user_data, "constraints", |ctx| {
            let x = input_slice(x, n, ctx.n, "x")?;
            let g = output_slice(g, m, ctx.m, "constraint values")?;
            g.fill(0.0);
            let t = Instant::now();
            let ok = ctx.problem.constraints(x, new_x != FALSE, g);
            ctx.times.constraints += t.elapsed().as_secs_f64();
            ctx.times.constraints_count += 1;
            Ok(ctx.eval_result(ok && all_finite(g)))
        })
    }
}

#[allow(clippy::too_many_arguments)] // fixed by the C signature
unsafe extern "C" fn eval_jac_g(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    m: Index,
    nele_jac: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: as in `eval_f`.
    unsafe {
        dispatch(user_data, "jacobian", |ctx| {
            let nnz = ctx.jac_rows.len();
            if usize::try_from(n).ok() != Some(ctx.n) || usize::try_from(m).ok() != Some(ctx.m) {
                return Err(format!(
                    "Ipopt passed n = {n}, m = {m}, expected {}, {}",
                    ctx.n, ctx.m
                ));
            }
            if values.is_null() {
                // Structure request: x may be NULL here.
                let rows = output_slice(i_row, nele_jac, nnz, "Jacobian row indices")?;
                let cols = output_slice(j_col, nele_jac, nnz, "Jacobian column indices")?;
                rows.copy_from_slice(&ctx.jac_rows);
                cols.copy_from_slice(&ctx.jac_cols);
                return Ok(TRUE);
            }
            let x = input_slice(x, n, ctx.n, "x")?;
            let values = output_slice(values, nele_jac, nnz, "Jacobian values")?;
            values.fill(0.0);
            let t = Instant::now();
            let ok = ctx.problem.jacobian_values(x, new_x != FALSE, values);
            ctx.times.jacobian += t.elapsed().as_secs_f64();
            ctx.times.jacobian_count += 1;
            Ok(ctx.eval_result(ok && all_finite(values)))
        })
    }
}

/// Hessian of the Lagrangian (only called when the problem provides a structure and Ipopt runs
/// with `hessian_approximation exact`).
#[allow(clippy::too_many_arguments)] // fixed by the C signature
unsafe extern "C" fn eval_h(
    n: Index,
    x: *mut Number,
    new_x: Bool,
    obj_factor: Number,
    m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    nele_hess: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: as in `eval_f`.
    unsafe {
        dispatch(user_data, "hessian", |ctx| {
            let nnz = ctx.hess_rows.len();
            if values.is_null() {
                let rows = output_slice(i_row, nele_hess, nnz, "Hessian row indices")?;
                let cols = output_slice(j_col, nele_hess, nnz, "Hessian column indices")?;
                rows.copy_from_slice(&ctx.hess_rows);
                cols.copy_from_slice(&ctx.hess_cols);
                return Ok(TRUE);
            }
            let x = input_slice(x, n, ctx.n, "x")?;
            let lambda = input_slice(lambda, m, ctx.m, "lambda")?;
            let values = output_slice(values, nele_hess, nnz, "Hessian values")?;
            values.fill(0.0);
            let t = Instant::now();
            let ok = ctx
                .problem
                .hessian_values(x, new_x != FALSE, obj_factor, lambda, values);
            ctx.times.hessian += t.elapsed().as_secs_f64();
            ctx.times.hessian_count += 1;
            Ok(ctx.eval_result(ok && all_finite(values)))
        })
    }
}

#[allow(clippy::too_many_arguments)] // fixed by the C signature
unsafe extern "C" fn intermediate(
    alg_mod: Index,
    iter_count: Index,
    obj_value: Number,
    inf_pr: Number,
    inf_du: Number,
    mu: Number,
    d_norm: Number,
    regularization_size: Number,
    alpha_du: Number,
    alpha_pr: Number,
    ls_trials: Index,
    user_data: UserDataPtr,
) -> Bool {
    // SAFETY: Ipopt passes our context.
    unsafe {
        dispatch(user_data, "progress", |ctx| {
            ctx.iterations = usize::try_from(iter_count).unwrap_or(0);
            if regularization_size > 0.0 {
                ctx.regularised_iterations += 1;
            }
            let Some(callback) = ctx.progress.as_mut() else {
                return Ok(TRUE);
            };
            let info = IterationInfo {
                iteration: ctx.iterations,
                mode: match alg_mod {
                    ffi::algorithm_mode::RESTORATION_PHASE_MODE => AlgorithmMode::Restoration,
                    // REGULAR_MODE. Ipopt 3.11 defines no other mode.
                    _ => AlgorithmMode::Regular,
                },
                objective: obj_value,
                primal_infeasibility: inf_pr,
                dual_infeasibility: inf_du,
                mu,
                step_norm: d_norm,
                regularization: regularization_size,
                alpha_dual: alpha_du,
                alpha_primal: alpha_pr,
                line_search_trials: usize::try_from(ls_trials).unwrap_or(0),
                elapsed_seconds: ctx.start.elapsed().as_secs_f64(),
                evaluation_seconds: ctx.times.total(),
            };
            let t = Instant::now();
            let go_on = callback(&info);
            ctx.progress_seconds += t.elapsed().as_secs_f64();
            Ok(if go_on { TRUE } else { FALSE })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL_CODES: [i32; 19] = [
        0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199,
    ];

    #[test]
    fn every_ipopt_code_maps_to_a_distinct_known_status() {
        let statuses: Vec<SolveStatus> = ALL_CODES
            .iter()
            .map(|&c| SolveStatus::from_code(c))
            .collect();
        for (status, &code) in statuses.iter().zip(&ALL_CODES) {
            assert!(
                !matches!(status, SolveStatus::Unknown(_)),
                "code {code} unmapped"
            );
            assert_eq!(status.code(), code, "{status:?} round trip");
        }
        for (i, a) in statuses.iter().enumerate() {
            for b in &statuses[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }

    #[test]
    fn status_mapping_matches_ipopt_names() {
        use SolveStatus::*;
        let expected = [
            (0, Optimal, "Solve_Succeeded"),
            (1, Acceptable, "Solved_To_Acceptable_Level"),
            (2, InfeasibleProblemDetected, "Infeasible_Problem_Detected"),
            (
                3,
                SearchDirectionTooSmall,
                "Search_Direction_Becomes_Too_Small",
            ),
            (4, DivergingIterates, "Diverging_Iterates"),
            (5, UserRequestedStop, "User_Requested_Stop"),
            (6, FeasiblePointFound, "Feasible_Point_Found"),
            (-1, MaximumIterationsExceeded, "Maximum_Iterations_Exceeded"),
            (-2, RestorationFailed, "Restoration_Failed"),
            (-3, ErrorInStepComputation, "Error_In_Step_Computation"),
            (-4, MaximumCpuTimeExceeded, "Maximum_CpuTime_Exceeded"),
            (
                -10,
                NotEnoughDegreesOfFreedom,
                "Not_Enough_Degrees_Of_Freedom",
            ),
            (-11, InvalidProblemDefinition, "Invalid_Problem_Definition"),
            (-12, InvalidOption, "Invalid_Option"),
            (-13, InvalidNumberDetected, "Invalid_Number_Detected"),
            (-100, UnrecoverableException, "Unrecoverable_Exception"),
            (-101, NonIpoptExceptionThrown, "NonIpopt_Exception_Thrown"),
            (-102, InsufficientMemory, "Insufficient_Memory"),
            (-199, InternalError, "Internal_Error"),
        ];
        for (code, status, name) in expected {
            assert_eq!(SolveStatus::from_code(code), status);
            assert_eq!(status.ipopt_name(), name);
        }
    }

    #[test]
    fn only_optimal_and_acceptable_are_success() {
        for code in ALL_CODES {
            let status = SolveStatus::from_code(code);
            assert_eq!(status.is_success(), code == 0 || code == 1, "{status:?}");
        }
        assert!(!SolveStatus::from_code(42).is_success());
    }

    #[test]
    fn unknown_code_round_trips() {
        assert_eq!(SolveStatus::from_code(42), SolveStatus::Unknown(42));
        assert_eq!(SolveStatus::Unknown(42).code(), 42);
        assert_eq!(
            SolveStatus::from_code(-7).to_string(),
            "unknown Ipopt status -7"
        );
        assert_eq!(SolveStatus::Optimal.to_string(), "Solve_Succeeded (0)");
    }

    #[test]
    fn default_settings_are_valid_and_quiet() {
        let settings = IpoptSettings::default();
        settings.validate().unwrap();
        let options = settings.ipopt_options(false);
        assert!(options.contains(&("print_level".to_string(), IpoptOption::Int(0))));
        assert!(options.contains(&("sb".to_string(), IpoptOption::Str("yes".to_string()))));
        assert!(options.contains(&(
            "hessian_approximation".to_string(),
            IpoptOption::Str("limited-memory".to_string())
        )));
        assert!(!options.iter().any(|(k, _)| k == "nlp_scaling_method"));
    }

    #[test]
    fn problem_scaling_selects_user_scaling_unless_overridden() {
        let mut settings = IpoptSettings::default();
        let user = (
            "nlp_scaling_method".to_string(),
            IpoptOption::Str("user-scaling".to_string()),
        );
        assert!(settings.ipopt_options(true).contains(&user));
        settings.nlp_scaling_method = Some(NlpScalingMethod::None);
        let options = settings.ipopt_options(true);
        assert!(!options.contains(&user));
        assert!(options.contains(&(
            "nlp_scaling_method".to_string(),
            IpoptOption::Str("none".to_string())
        )));
    }

    #[test]
    fn setting_an_option_again_replaces_it() {
        let s = IpoptSettings::default()
            .with_int_option("mumps_pivot_order", 2)
            .with_str_option("mu_oracle", "loqo")
            .with_int_option("mumps_pivot_order", 3);
        assert_eq!(
            s.extra_options,
            vec![
                ("mu_oracle".to_string(), IpoptOption::Str("loqo".into())),
                ("mumps_pivot_order".to_string(), IpoptOption::Int(3)),
            ]
        );
    }

    #[test]
    fn extra_options_come_last() {
        let settings = IpoptSettings::default().with_num_option("tol", 1e-3);
        let options = settings.ipopt_options(false);
        assert_eq!(
            options.last().unwrap(),
            &("tol".to_string(), IpoptOption::Num(1e-3))
        );
    }

    fn invalid_name(settings: &IpoptSettings) -> String {
        match settings.validate() {
            Err(SolverError::InvalidOption { name, .. }) => name,
            other => panic!("expected InvalidOption, got {other:?}"),
        }
    }

    #[test]
    fn validation_names_the_bad_setting() {
        let base = IpoptSettings::default;
        assert_eq!(
            invalid_name(&IpoptSettings {
                tol: -1.0,
                ..base()
            }),
            "tol"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                tol: f64::NAN,
                ..base()
            }),
            "tol"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                constr_viol_tol: 0.0,
                ..base()
            }),
            "constr_viol_tol"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                acceptable_tol: f64::INFINITY,
                ..base()
            }),
            "acceptable_tol"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                max_cpu_time: -5.0,
                ..base()
            }),
            "max_cpu_time"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                max_iter: u32::MAX,
                ..base()
            }),
            "max_iter"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                print_level: 13,
                ..base()
            }),
            "print_level"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                file_print_level: -1,
                ..base()
            }),
            "file_print_level"
        );
        assert_eq!(
            invalid_name(&IpoptSettings {
                linear_solver: String::new(),
                ..base()
            }),
            "linear_solver"
        );
        assert_eq!(
            invalid_name(&base().with_num_option("bound_push", f64::NAN)),
            "bound_push"
        );
        assert_eq!(
            invalid_name(&base().with_str_option("hessian_approximation", "exact")),
            "hessian_approximation"
        );
        assert_eq!(invalid_name(&base().with_str_option("a\0b", "x")), "a\0b");
        // The Hessian mode is a typed setting, not a free-form option.
        assert_eq!(
            invalid_name(&base().with_str_option("hessian_approximation", "limited-memory")),
            "hessian_approximation"
        );
        IpoptSettings {
            limited_memory: true,
            ..base()
        }
        .validate()
        .unwrap();
    }

    #[test]
    fn error_messages_name_the_culprit() {
        let e = SolverError::OptionRejected {
            name: "no_such_option".into(),
            value: "1".into(),
        };
        assert!(e.to_string().contains("`no_such_option`"));
        let e = SolverError::InvertedVariableBounds {
            index: 3,
            lower: 2.0,
            upper: 1.0,
        };
        assert!(e.to_string().contains("variable 3"));
    }
}
