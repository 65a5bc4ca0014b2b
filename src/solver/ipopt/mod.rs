//! Safe Ipopt adapter: typed settings, one [`solve`] call per NLP, and a [`SolveReport`] with the
//! solution, multipliers, status and timings.
//!
//! Control flow: [`solve`] gathers and validates the problem data (bounds, starting point,
//! Jacobian structure, scaling) and the settings. It then creates the Ipopt problem (freed by a
//! drop guard on every path), sets the options and calls `IpoptSolve`. Ipopt calls back into the
//! `extern "C"` trampolines of `callbacks.rs`. They receive a pointer to a `Context`
//! that holds the `&mut dyn NlpProblem`, check every slice length, time each evaluation with
//! [`Instant`], and run the user code inside [`std::panic::catch_unwind`], so a panic never
//! unwinds into C++.
//!
//! Ipopt by default reads an `ipopt.opt` options file from the working directory when a solve
//! starts; the adapter switches that off (`option_file_name` set to empty in
//! `settings.rs`), so a stray file cannot change a result. An explicit `option_file_name` in
//! [`IpoptSettings::extra_options`] still reads one.
//!
//! The parts: this file (the solve itself: problem data, its validation, the Ipopt problem
//! handle), `settings.rs` ([`IpoptSettings`] and the options they become), `report.rs`
//! ([`SolveStatus`], [`SolveReport`], iteration information, timings), `callbacks.rs` (the
//! trampolines), `tests.rs`.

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

mod callbacks;
mod report;
mod settings;
#[cfg(test)]
mod tests;

use callbacks::*;
pub use report::*;
pub use settings::*;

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
