//! The typed Ipopt settings ([`IpoptSettings`]) and their validation.

use super::*;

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
    pub(super) fn ipopt_options(&self, problem_has_scaling: bool) -> Vec<(String, IpoptOption)> {
        self.ipopt_options_with(problem_has_scaling, false)
    }

    /// The option list, with an exact Hessian when `exact_hessian`.
    pub(super) fn ipopt_options_with(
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

pub(super) fn check_c_string(option: &str, value: &str) -> Result<(), SolverError> {
    if value.contains('\0') {
        return Err(SolverError::InvalidOption {
            name: option.to_string(),
            reason: "contains a NUL byte".to_string(),
        });
    }
    Ok(())
}
