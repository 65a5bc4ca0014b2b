//! Post-optimal sensitivities of a converged collocation optimum with respect to model
//! parameters ([`ModelParameter`]): how much the optimum's outcomes ([`Outcome`]: the
//! criterion's value, the metabolic power, the force effectiveness) change per unit change of
//! a parameter, *re-optimised*, from one factorisation of the KKT matrix at the optimum.
//!
//! # The computation
//!
//! Ipopt's optimum (x*, λ, z_L, z_U) of `min f(x; p)` s.t. `g_L(p) ≤ g(x; p) ≤ g_U(p)`,
//! `x_L ≤ x ≤ x_U` satisfies, in Ipopt's convention,
//! `∇f + Jᵀλ − z_L + z_U = 0` (checked on the stored multipliers: [`STATIONARITY_LIMIT`]).
//!
//! 1. *Active set* ([`ActiveSet`]). A variable bound or an inequality row's bound is active
//!    when its scaled multiplier exceeds its scaled slack (variables scaled by the DAE's
//!    `variable_scale` s_j: slack (x − x_L)/s_j, multiplier z s_j; rows by the constraint scale
//!    c_r: slack c_r (g − g_L), multiplier λ/c_r). At an interior-point optimum one of the two
//!    is O(μ/other) ≈ 0, so the rule is clear-cut except where both are small: a *weakly
//!    active* (degenerate) bound, max(slack, multiplier) < [`DEGENERACY_LIMIT`], is reported;
//!    there the optimum is differentiable only one-sidedly (below).
//! 2. *KKT matrix* over the free variables F and active rows A (equality rows and active
//!    inequality rows as equalities at their active bound b_A; active variable bounds fix their
//!    variables):
//!    `K = [[H_FF, J_AFᵀ], [J_AF, 0]]`, H = ∇²ₓₓ(f + λᵀg) (the transcription's exact Hessian).
//!    It is factorised once with faer's sparse symmetric-indefinite LBLᵀ (LU as the fallback,
//!    `kkt` module docs), all parameters' right-hand sides solved together with one step of
//!    iterative refinement; a relative residual above [`SOLVE_RESIDUAL_LIMIT`] is an error (K
//!    singular: constraints dependent on the active set or second-order conditions failing).
//!    2a. *Polish* ([`Polish`]). Ipopt's final iterate is a barrier point: held variables sit
//!    O(μ/z) off their bounds, free variables and inactive rows keep multipliers O(μ/slack),
//!    and (∇_F L, g_A − b_A) is O(μ) rather than 0. The derivatives are taken instead at the
//!    exact KKT point of the equality-constrained problem of this active set nearest the
//!    iterate: held variables moved onto their bounds, inactive rows' multipliers set to
//!    zero, then steps of Newton's method on `r = (∇_F L, g_A − b_A) = 0` (K of the iterate
//!    first, refactorised at the current point when a step halved [`POLISH_HALVINGS`] times
//!    does not reduce the scaled residual; at most [`POLISH_STEPS`]), the held bounds'
//!    multipliers then read off stationarity. The polish fails, and the analysis falls back to
//!    Ipopt's iterate with the reason reported, when no step reduces the residual or the
//!    result leaves the active set (a free variable beyond a bound, a held bound's multiplier
//!    of the wrong sign, each by more than [`DEGENERACY_LIMIT`]). Measured 2026-12-24 (ACT10
//!    N = 50, `--tol 1e-11`): residual 1.0e-7 → 1.6e-13 in one step, largest scaled change
//!    1.5e-6, envelope check (step 4) 9.6e-6 → 3.5e-8. It fails where the optimum is
//!    degenerate (TRACKING N = 50 with 558 weakly active bounds, the Park model's ACT10 N = 50
//!    with 80: the active sets that hold them make K singular, the one that releases them
//!    leaves near-flat directions in which the step is large) and from `--tol 1e-8` iterates.
//!    2b. *Barrier derivatives* ([`Method::Barrier`]). Ipopt's final iterate solves its
//!    barrier problem at the final μ, and the derivative of that solution with respect to p
//!    (as sIPOPT computes it: Pirnay, López-Negrete & Biegler 2012, *Math. Prog. Comp.* 4:
//!    307–331) needs no active set: every variable is free in K with the barrier curvature
//!    `Σ_j = z_L/(x − x_L) + z_U/(x_U − x)` on H's diagonal, every inequality row with a
//!    multiplier is a row of K with `−1/Σ_s` on the diagonal (`Σ_s` its slack's curvature,
//!    [`BarrierTerms`]), and steps 3–5 follow unchanged (step 5 with every weakly active
//!    bound free: one whose slack moves marks the derivative [`Validity::Smoothed`], the exact
//!    optimum may have a kink there that the barrier rounds). Where the active set is
//!    clear-cut it equals the active set's derivative up to O(μ/slack); where the optimum is
//!    degenerate it is what re-solves at the solve's tolerance give. Measured 2026-12-24 at
//!    N = 50, `--tol 1e-11`: ACT10, ENERGY and FDOT within 0.01 % of the polished active
//!    set's (largest over 5–7 parameters × 4 outcomes); TRACKING, whose polish fails (558
//!    weakly active bounds), cadence → metabolic power 1.998 W/rpm against 1.998 from
//!    re-solves at ±0.01 % and 2.358 from the active set at Ipopt's iterate. [`Method::Auto`]
//!    (the command's default) takes the active set's derivatives where the polish reached
//!    its KKT point and the envelope check passes, the barrier's otherwise, and reports the
//!    other's largest difference ([`CrossCheck`]).
//! 3. *Per parameter* p, the implicit function theorem on `r = (∇_F L, g_A − b_A) = 0`:
//!    `K (dx_F, dλ_A) = −r_p`, `r_p = (∂∇_F f/∂p + (∂J_F/∂p)ᵀ λ, ∂g_A/∂p − ∂b_A/∂p)`, with the
//!    NLP's parameter derivatives from [`Transcription::parameter_derivatives`]; each outcome's
//!    total derivative is `dm/dp = ∂m/∂p + ∇ₓm · dx*/dp`. It is computed in adjoint form,
//!    one solve per outcome, `K μ = (∇_F m, 0)`, `dm/dp = ∂m/∂p − μᵀ r_p`, and one per weakly
//!    active bound for the rates of step 5 (each a linear functional φᵀ(dx_F, dλ_A) plus a
//!    partial), when that is fewer columns than the parameters; otherwise one forward solve
//!    per parameter. Both give the same numbers (ACT10 N = 50, 50 parameters: largest
//!    relative difference 1e-8, identical validity flags; measured 2026-12-23).
//! 4. *Envelope check*: the criterion's value has `dJ*/dp = ∂f/∂p + λ_Aᵀ (∂g_A/∂p − ∂b_A/∂p)`
//!    without any solve; both are reported and must agree ([`Analysis::envelope`]). For the
//!    barrier derivatives the bound multipliers' terms `Σ (z_L − z_U)_j dx_j − Σ λ_r ds_r`
//!    (inequality rows) are added, which vanish at the active set's KKT point
//!    ([`barrier_envelope_term`]): on TRACKING N = 50 with all 62 parameters the check is
//!    4.6e-10 with them and 2.2e-3 without (2026-12-24).
//! 5. *One-sidedness*: for each weakly active bound the quantity that is ≈ 0 (the multiplier if
//!    it is held active, the slack if it is free) must not decrease; its rate from step 3 says
//!    for which sign of dp the derivative holds ([`Validity`]). With a strict active set the
//!    derivative is two-sided.
//!    5b. *Radius* ([`Radius`], barrier derivatives only, which solve for every variable's
//!    rate): per bound, the change of p at which its ≈ 0 quantity (slack or multiplier) would
//!    reach zero to first order; the nearest each way is reported, and `--validate` notes a
//!    step beyond it. It is an estimate, not a guarantee: on the Park model's ACT10 N = 50
//!    optimum (80 weakly active bounds, 2026-12-24) RECT's hip moment-arm scale has a
//!    first-order radius of −3.4 % / +2.4 %, yet at ±0.1 % the re-solved metabolic derivative
//!    is 6.8 % from the barrier's (forward and backward differences −2.75 and −3.97 W), and
//!    at ±0.01 % 0.06 %.
//!
//! Nothing here solves an NLP; `pedalopt sensitivity --validate` compares against re-solves.

mod kkt;
pub mod outcome;
pub mod predict;

pub use kkt::Factorisation;
pub use outcome::{Outcome, UnknownOutcome};

use crate::model::ModelParameter;
use crate::ocp::PedalingDae;
use crate::transcription::{Dae, Transcription};
use kkt::Kkt;

/// Largest scaled stationarity residual `max_j s_j |∇f + Jᵀλ − z_L + z_U|_j / max(1,
/// max_j s_j |∇f_j|)` accepted from the stored multipliers. Ipopt's converged iterates at the
/// default tolerance 1e-8 measure about 1e-9 (README, `pedalopt sensitivity` output); 1e-5
/// refuses multipliers of another problem or a truncated run without rejecting a converged
/// one.
pub const STATIONARITY_LIMIT: f64 = 1e-5;

/// Scaled slack and multiplier both below this mark a weakly active (degenerate) bound.
pub const DEGENERACY_LIMIT: f64 = 1e-5;

/// Largest relative difference between the envelope dJ*/dp and the KKT solve's accepted as
/// consistent ([`Analysis::consistency`]). The two are equal at an exact optimum; at Ipopt's
/// final iterate they differ by the amplification of what is left of the barrier (the bound
/// multipliers of free variables, O(μ/slack)) through K⁻¹. Measured on ACT10 N = 50
/// (2026-12-23): 5.8e-2 at `--tol 1e-8`, where re-solves at ±0.1 % disagreed with the
/// predicted metabolic derivative by up to 85 %; 9.6e-6 at `--tol 1e-11`, where they agreed
/// to 1.4e-5 (two-sided) and 0.6 % (one-sided).
pub const CONSISTENCY_LIMIT: f64 = 1e-3;

/// Largest relative residual ‖K d − b‖ / ‖b‖ of a KKT solve after refinement.
pub const SOLVE_RESIDUAL_LIMIT: f64 = 1e-8;

/// Why the sensitivities cannot be computed at this point.
#[derive(Debug, thiserror::Error)]
pub enum SensitivityError {
    #[error("the multipliers have {got} {what}; the NLP has {expected}")]
    Length {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    #[error(
        "the criterion has a term without second derivatives: the KKT matrix needs the exact Hessian of the Lagrangian"
    )]
    NoHessian,
    #[error(
        "the stored multipliers do not make the solution stationary: scaled residual {residual:.2e} at {at} (limit {limit:.0e}); not a converged optimum of this problem"
    )]
    NotStationary {
        residual: f64,
        at: String,
        limit: f64,
    },
    #[error(
        "the KKT matrix at the optimum is singular or ill-conditioned ({0}); the optimum is not a regular point (dependent active constraints or a flat direction) and has no sensitivities"
    )]
    Singular(String),
    #[error("{0}")]
    Evaluation(String),
}

/// Multipliers in Ipopt's convention (module docs), in the transcription's order.
#[derive(Debug, Clone, Copy)]
pub struct MultiplierSlices<'a> {
    pub g: &'a [f64],
    pub x_lower: &'a [f64],
    pub x_upper: &'a [f64],
}

/// How a variable bound or a constraint row enters the KKT system.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activity {
    /// Variable free / inequality row inactive.
    Inactive,
    /// At its lower bound (variable fixed there / row an equality at g_L).
    Lower,
    Upper,
    /// Variable with x_L = x_U, or an equality row.
    Fixed,
}

/// A bound that is weakly active (module docs, step 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Degenerate {
    /// Variable or constraint name with its bound side.
    pub name: String,
    pub scaled_slack: f64,
    pub scaled_multiplier: f64,
    /// Held active (multiplier larger) or free.
    pub held_active: bool,
    target: Target,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Variable { j: usize, upper: bool },
    Row { r: usize, upper: bool },
}

/// The classification of every bound (module docs, step 1).
#[derive(Debug, Clone)]
pub struct ActiveSet {
    pub variables: Vec<Activity>,
    pub rows: Vec<Activity>,
    pub degenerate: Vec<Degenerate>,
    /// How the weakly active bounds entered K.
    pub policy: WeakPolicy,
    /// Ipopt's barrier terms where K is the barrier problem's ([`Method::Barrier`]).
    pub barrier: Option<BarrierTerms>,
}

/// The primal-dual barrier terms of Ipopt's final iterate (module docs, step 2b): per
/// variable `Σ_j = z_L/(x − x_L) + z_U/(x_U − x)`, per inequality row `−1/Σ_s` with
/// `Σ_s = v_L/(g − g_L) + v_U/(g_U − g)`, the slack's (0 for equality rows).
#[derive(Debug, Clone)]
pub struct BarrierTerms {
    pub variables: Vec<f64>,
    pub rows: Vec<f64>,
}

/// Which KKT system the derivatives come from (module docs, steps 2 and 2b).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The active set's exact KKT point (polished, step 2a) where its checks pass, else the
    /// barrier derivatives; the other method's largest difference is reported.
    Auto,
    ActiveSet,
    Barrier,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::ActiveSet => "active-set",
            Method::Barrier => "barrier",
        }
    }

    pub fn parse(s: &str) -> Result<Method, String> {
        match s {
            "auto" => Ok(Method::Auto),
            "active-set" => Ok(Method::ActiveSet),
            "barrier" => Ok(Method::Barrier),
            other => Err(format!(
                "--method {other}: expected auto, active-set or barrier"
            )),
        }
    }
}

impl ActiveSet {
    pub fn count_variables(&self, a: Activity) -> usize {
        self.variables.iter().filter(|v| **v == a).count()
    }
    pub fn count_rows(&self, a: Activity) -> usize {
        self.rows.iter().filter(|v| **v == a).count()
    }
}

/// For which signs of a parameter change the derivative holds (module docs, step 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Validity {
    Both,
    IncreaseOnly,
    DecreaseOnly,
    /// Weakly active bounds change activity for either sign of dp: the optimum may have a
    /// kink in p (how large depends on those bounds' multipliers, which are small; re-solve
    /// with `--validate` to see).
    Neither,
    /// Barrier derivatives ([`Method::Barrier`]) along which weakly active bounds move: the
    /// exact optimum may have a kink in p there, which the barrier smooths over a width of
    /// the order of the bounds' slacks.
    Smoothed,
}

impl Validity {
    pub fn name(self) -> &'static str {
        match self {
            Validity::Both => "two-sided",
            Validity::IncreaseOnly => "one-sided: valid for p increasing",
            Validity::DecreaseOnly => "one-sided: valid for p decreasing",
            Validity::Neither => "kink: weakly active bounds move either way",
            Validity::Smoothed => "barrier: weakly active bounds move (a kink would be smoothed)",
        }
    }
}

/// The derivatives of every outcome with respect to one parameter.
#[derive(Debug, Clone)]
pub struct ParameterSensitivity {
    pub parameter: ModelParameter,
    pub name: String,
    pub unit: &'static str,
    pub value: f64,
    /// dm/dp per outcome, in the order of [`Analysis::outcomes`].
    pub derivatives: Vec<f64>,
    pub validity: Validity,
    /// The weakly active bounds that restrict the validity.
    pub limited_by: Vec<String>,
    /// From the barrier derivatives ([`Method::Barrier`], and [`Method::Auto`] whichever it
    /// reports): how far p may move before a bound changes activity, to first order
    /// ([`Radius`]).
    pub radius: Option<Radius>,
}

/// The relative parameter change Δp/|p| (absolute where p = 0), each way, at which the first
/// bound changes activity to first order (module docs, step 5b): the first free bound's slack
/// or held bound's multiplier to reach zero, and which bound it is. Infinite where none moves
/// towards zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Radius {
    pub decrease: (f64, String),
    pub increase: (f64, String),
}

impl Radius {
    /// The smaller of the two ways.
    pub fn smallest(&self) -> f64 {
        self.decrease.0.min(self.increase.0)
    }
}

/// The result of [`analyse`].
#[derive(Debug, Clone)]
pub struct Analysis {
    pub outcomes: Vec<(Outcome, f64)>,
    pub parameters: Vec<ParameterSensitivity>,
    /// Per parameter: (envelope dJ*/dp, dJ*/dp from the KKT solve).
    pub envelope: Vec<(f64, f64)>,
    pub active: ActiveSet,
    /// Active rows left out of K because all their variables are at active bounds.
    pub pinned_rows: usize,
    pub kkt_order: usize,
    pub kkt_nonzeros: usize,
    pub factorisation: Factorisation,
    /// Adjoint solves (one per outcome and weakly active bound) or forward (one per parameter).
    pub adjoint: bool,
    pub stationarity_residual: f64,
    /// The polish of Ipopt's iterate onto the active set (step 2a), or why it failed (the
    /// analysis is then at Ipopt's iterate).
    pub polish: Result<Polish, String>,
    /// Largest relative residual of the KKT solves after refinement.
    pub solve_residual: f64,
    /// Wall times [s]: the checks, evaluations at the optimum (Jacobian, Hessian, outcomes,
    /// parameter derivatives), assembly and factorisation; then the solves and the per-parameter
    /// results.
    pub factorisation_seconds: f64,
    pub solve_seconds: f64,
    /// Which KKT system these derivatives come from (never [`Method::Auto`]; with `Auto` the
    /// barrier's are computed as well only with the cross-check or where the active set's
    /// are not trusted).
    pub method: Method,
    /// With [`Method::Auto`]: the other method's derivatives compared with these.
    pub cross_check: Option<CrossCheck>,
}

impl Analysis {
    /// Largest relative difference of the envelope and KKT-solve dJ*/dp over the parameters
    /// whose dJ*/dp is not negligible (elasticity above 1e-6), see [`CONSISTENCY_LIMIT`].
    pub fn consistency(&self) -> f64 {
        let j = self
            .outcomes
            .iter()
            .find(|(o, _)| *o == Outcome::Objective)
            .map(|(_, v)| *v);
        let Some(j) = j else { return 0.0 };
        self.parameters
            .iter()
            .zip(&self.envelope)
            .filter(|(p, (e, _))| (p.value * e / j).abs() > 1e-6)
            .map(|(_, (e, k))| (e - k).abs() / e.abs())
            .fold(0.0, f64::max)
    }

    /// (p / m) dm/dp of parameter k and outcome i (NaN where m = 0).
    pub fn elasticity(&self, k: usize, i: usize) -> f64 {
        let p = &self.parameters[k];
        let m = self.outcomes[i].1;
        if m == 0.0 {
            f64::NAN
        } else {
            p.value / m * p.derivatives[i]
        }
    }
}

/// The NLP's variable and row bounds and the rows' values at x.
struct Bounds {
    xl: Vec<f64>,
    xu: Vec<f64>,
    gl: Vec<f64>,
    gu: Vec<f64>,
    g: Vec<f64>,
}

impl Bounds {
    fn at(t: &mut Transcription<PedalingDae>, x: &[f64]) -> Result<Bounds, SensitivityError> {
        let (n, m) = (t.n_x(), t.n_g());
        let (mut xl, mut xu, mut gl, mut gu) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
        t.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
        let mut g = vec![0.0; m];
        if !t.constraints(x, true, &mut g) {
            return Err(SensitivityError::Evaluation(
                "the constraints are not finite at the solution".into(),
            ));
        }
        Ok(Bounds { xl, xu, gl, gu, g })
    }
}

/// Classify every bound at (x, multipliers) (module docs, step 1).
pub fn active_set(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
) -> Result<ActiveSet, SensitivityError> {
    let (n, m) = (t.n_x(), t.n_g());
    let Bounds { xl, xu, gl, gu, g } = Bounds::at(t, x)?;
    let nv = t.n_vars;
    let mut degenerate = Vec::new();
    let mut classify = |lower: (f64, f64),
                        upper: (f64, f64),
                        name: &dyn Fn() -> String,
                        target: &dyn Fn(bool) -> Target|
     -> Activity {
        // (scaled slack, scaled multiplier) of each side; infinite bounds never bind.
        let (sl, zl) = lower;
        let (su, zu) = upper;
        let side = if zl > sl && zl >= zu {
            Some(false)
        } else if zu > su {
            Some(true)
        } else {
            None
        };
        for (up, s, z) in [(false, sl, zl), (true, su, zu)] {
            if s.max(z) < DEGENERACY_LIMIT {
                degenerate.push(Degenerate {
                    name: format!("{} ({} bound)", name(), if up { "upper" } else { "lower" }),
                    scaled_slack: s,
                    scaled_multiplier: z,
                    held_active: side == Some(up),
                    target: target(up),
                });
            }
        }
        match side {
            None => Activity::Inactive,
            Some(false) => Activity::Lower,
            Some(true) => Activity::Upper,
        }
    };
    let mut variables = Vec::with_capacity(n);
    for j in 0..n {
        if xl[j] == xu[j] {
            variables.push(Activity::Fixed);
            continue;
        }
        let s = t.dae.variable_scale(j % nv);
        let slack = |b: f64, d: f64| if b.is_finite() { d / s } else { f64::INFINITY };
        let lower = (slack(xl[j], x[j] - xl[j]), mult.x_lower[j] * s);
        let upper = (slack(xu[j], xu[j] - x[j]), mult.x_upper[j] * s);
        let a = classify(lower, upper, &|| t.variable_name(j), &|upper| {
            Target::Variable { j, upper }
        });
        variables.push(a);
    }
    let mut rows = Vec::with_capacity(m);
    for r in 0..m {
        if gl[r] == gu[r] {
            rows.push(Activity::Fixed);
            continue;
        }
        let c = t.constraint_scale(r);
        let slack = |b: f64, d: f64| if b.is_finite() { c * d } else { f64::INFINITY };
        let lower = (slack(gl[r], g[r] - gl[r]), (-mult.g[r] / c).max(0.0));
        let upper = (slack(gu[r], gu[r] - g[r]), (mult.g[r] / c).max(0.0));
        let a = classify(lower, upper, &|| t.constraint_name(r), &|upper| {
            Target::Row { r, upper }
        });
        rows.push(a);
    }
    Ok(ActiveSet {
        variables,
        rows,
        degenerate,
        policy: WeakPolicy::Ratio,
        barrier: None,
    })
}

/// Scaled stationarity residual of the stored multipliers over the variables that are not
/// fixed, and where it is largest.
pub fn stationarity(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
    jac: &[JacobianEntry],
) -> Result<(f64, String), SensitivityError> {
    let n = t.n_x();
    let mut grad = vec![0.0; n];
    if !t.gradient(x, true, &mut grad) {
        return Err(SensitivityError::Evaluation(
            "the objective gradient is not finite at the solution".into(),
        ));
    }
    let m = t.n_g();
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    t.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let mut res = grad.clone();
    for &((r, c), v) in jac {
        res[c] += v * mult.g[r];
    }
    let nv = t.n_vars;
    let scale = |j: usize| t.dae.variable_scale(j % nv);
    let norm = (0..n)
        .map(|j| (scale(j) * grad[j]).abs())
        .fold(1.0f64, f64::max);
    let mut worst = (0.0, 0usize);
    // Fixed variables (x_L = x_U, e.g. the crank-angle anchor) are parameters to Ipopt, which
    // reports no bound multipliers for them.
    for j in (0..n).filter(|&j| xl[j] != xu[j]) {
        let e = scale(j) * (res[j] - mult.x_lower[j] + mult.x_upper[j]).abs() / norm;
        if e > worst.0 || !e.is_finite() {
            worst = (e, j);
        }
    }
    Ok((worst.0, t.variable_name(worst.1)))
}

/// ((row, column), value) of one Jacobian entry.
type JacobianEntry = ((usize, usize), f64);

fn jacobian(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
) -> Result<Vec<JacobianEntry>, SensitivityError> {
    let s = t.jacobian_structure();
    let mut v = vec![0.0; s.len()];
    if !t.jacobian_values(x, true, &mut v) {
        return Err(SensitivityError::Evaluation(
            "the constraint Jacobian is not finite at the solution".into(),
        ));
    }
    Ok(s.into_iter().zip(v).collect())
}

/// The Jacobian and the Hessian of the Lagrangian at a point: what K is assembled from.
struct Curvature {
    jac: Vec<JacobianEntry>,
    /// Lower-triangle structure and values.
    hs: Vec<(usize, usize)>,
    hv: Vec<f64>,
}

impl Curvature {
    fn evaluate(
        t: &mut Transcription<PedalingDae>,
        x: &[f64],
        lambda: &[f64],
    ) -> Result<Curvature, SensitivityError> {
        let jac = jacobian(t, x)?;
        let hs = t.hessian_structure();
        let mut hv = vec![0.0; hs.len()];
        if !t.hessian_values(x, 1.0, lambda, &mut hv) {
            return Err(SensitivityError::Evaluation(
                "the Hessian of the Lagrangian is not finite at the solution".into(),
            ));
        }
        Ok(Curvature { jac, hs, hv })
    }
}

/// Everything evaluated at the optimum that does not depend on the active set: computed once
/// and shared by the active-set policies [`analyse`] tries.
struct AtOptimum {
    /// The point.
    x: Vec<f64>,
    jac: Vec<JacobianEntry>,
    /// Hessian of the Lagrangian: lower-triangle structure and values.
    hs: Vec<(usize, usize)>,
    hv: Vec<f64>,
    /// Outcome values and dense gradients.
    values: Vec<(Outcome, f64)>,
    grads: Vec<Vec<f64>>,
    /// The NLP's derivatives per parameter, the outcomes' partials [outcome][parameter] and
    /// ∂(∇ₓL)/∂p per parameter.
    derivs: Vec<crate::transcription::NlpParameterDerivative>,
    partials: Vec<Vec<f64>>,
    dgrad_ls: Vec<Vec<f64>>,
}

impl AtOptimum {
    fn evaluate(
        t: &mut Transcription<PedalingDae>,
        x: &[f64],
        mult: MultiplierSlices,
        parameters: &[ModelParameter],
        outcomes: &[Outcome],
    ) -> Result<AtOptimum, SensitivityError> {
        let Curvature { jac, hs, hv } = Curvature::evaluate(t, x, mult.g)?;
        let mut values = Vec::new();
        let mut grads = Vec::new();
        for o in outcomes {
            let (v, g) = o.evaluate(t, x).map_err(SensitivityError::Evaluation)?;
            values.push((*o, v));
            grads.push(g);
        }
        // All parameters at once (one point evaluation serves them all).
        let derivs = t
            .parameter_derivatives(x, true, parameters)
            .map_err(SensitivityError::Evaluation)?;
        let partials: Vec<Vec<f64>> = outcomes
            .iter()
            .map(|o| o.parameter_derivatives(t, x, parameters, &derivs))
            .collect::<Result<_, _>>()
            .map_err(SensitivityError::Evaluation)?;
        let dgrad_ls = derivs
            .iter()
            .map(|d| {
                let mut dgrad_l = d.gradient.clone();
                for &(r, c, v) in &d.jacobian {
                    dgrad_l[c] += mult.g[r] * v;
                }
                dgrad_l
            })
            .collect();
        Ok(AtOptimum {
            x: x.to_vec(),
            jac,
            hs,
            hv,
            values,
            grads,
            derivs,
            partials,
            dgrad_ls,
        })
    }
}

/// The sensitivities of `outcomes` to `parameters` at the optimum (x, mult) of `t` (module
/// docs). `t` must be the NLP the multipliers belong to.
pub fn analyse(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
    parameters: &[ModelParameter],
    outcomes: &[Outcome],
    method: Method,
    cross_check: bool,
) -> Result<Analysis, SensitivityError> {
    let started = std::time::Instant::now();
    let (n, m) = (t.n_x(), t.n_g());
    for (what, got, expected) in [
        ("constraint multipliers", mult.g.len(), m),
        ("lower-bound multipliers", mult.x_lower.len(), n),
        ("upper-bound multipliers", mult.x_upper.len(), n),
        ("variables", x.len(), n),
    ] {
        if got != expected {
            return Err(SensitivityError::Length {
                what,
                got,
                expected,
            });
        }
    }
    if t.dae.structure().hessian_pattern.is_none() || !t.has_hessian() {
        return Err(SensitivityError::NoHessian);
    }
    let curvature = Curvature::evaluate(t, x, mult.g)?;
    // Everything else at Ipopt's iterate only where a polish fails (then computed once).
    let mut at_iterate = None;
    let (residual, at) = stationarity(t, x, mult, &curvature.jac)?;
    if residual.is_nan() || residual > STATIONARITY_LIMIT {
        return Err(SensitivityError::NotStationary {
            residual,
            at,
            limit: STATIONARITY_LIMIT,
        });
    }
    let active = active_set(t, x, mult)?;
    // The barrier's derivatives: always for `Barrier`, first for `Auto` with the cross-check,
    // and for `Auto` without it only where the active set's are not trusted (below).
    let barrier_analysis = |t: &mut Transcription<PedalingDae>,
                            at_iterate: &mut Option<AtOptimum>|
     -> Result<Analysis, SensitivityError> {
        let evaluated = match at_iterate.take() {
            Some(e) => e,
            None => AtOptimum::evaluate(t, x, mult, parameters, outcomes)?,
        };
        let set = barrier_set(t, x, mult, &active)?;
        let result = analyse_with(
            t,
            mult,
            parameters,
            outcomes,
            &evaluated,
            set,
            residual,
            Err("barrier derivatives are those of Ipopt's iterate".into()),
            started,
        );
        *at_iterate = Some(evaluated);
        result
    };
    let barrier = match method {
        Method::ActiveSet => None,
        Method::Auto if !cross_check => None,
        Method::Auto | Method::Barrier => Some(barrier_analysis(t, &mut at_iterate)),
    };
    if method == Method::Barrier {
        return barrier.expect("computed above");
    }
    let by_active_set = active_set_analysis(
        t,
        x,
        mult,
        parameters,
        outcomes,
        &curvature,
        &mut at_iterate,
        &active,
        residual,
        started,
    );
    // Auto: the active set's exact KKT point where it was reached and its envelope check
    // passes, the barrier derivatives otherwise; each compared with the other.
    let trusted = |r: &Result<Analysis, SensitivityError>| matches!(r, Ok(a) if a.polish.is_ok() && a.consistency() <= CONSISTENCY_LIMIT);
    let barrier = match barrier {
        Some(b) => b,
        None if method == Method::ActiveSet || trusted(&by_active_set) => return by_active_set,
        None => barrier_analysis(t, &mut at_iterate),
    };
    let (mut chosen, other) = if trusted(&by_active_set) || barrier.is_err() {
        (by_active_set, barrier)
    } else {
        (barrier, by_active_set)
    };
    if let Ok(a) = &mut chosen {
        let mut check = match &other {
            Ok(b) => CrossCheck::compare(a, b),
            Err(e) => CrossCheck {
                method: if a.method == Method::Barrier {
                    Method::ActiveSet
                } else {
                    Method::Barrier
                },
                outcome: Err(e.to_string()),
                passed_over: None,
            },
        };
        if a.method == Method::Barrier
            && let Ok(b) = &other
        {
            check.passed_over = Some(match &b.polish {
                Err(why) => format!("its polish failed ({why})"),
                Ok(_) => format!(
                    "its envelope check differs by {:.1e} (limit {CONSISTENCY_LIMIT:.0e})",
                    b.consistency()
                ),
            });
        }
        a.cross_check = Some(check);
        // The radius comes from the barrier's solves (step 5b); it describes the same optimum.
        if a.method == Method::ActiveSet
            && let Ok(b) = &other
        {
            for (pa, pb) in a.parameters.iter_mut().zip(&b.parameters) {
                pa.radius = pb.radius.clone();
            }
        }
    }
    chosen
}

/// The derivatives of the other method ([`Method::Auto`]): the largest relative difference
/// over the (parameter, outcome) pairs whose elasticity exceeds 1e-6 in either, and where.
#[derive(Debug, Clone)]
pub struct CrossCheck {
    pub method: Method,
    /// (largest relative difference, parameter, outcome), or why the other method failed.
    pub outcome: Result<(f64, String, &'static str), String>,
    /// Why the active set's derivatives were passed over for the barrier's.
    pub passed_over: Option<String>,
}

impl CrossCheck {
    fn compare(a: &Analysis, b: &Analysis) -> CrossCheck {
        let mut worst = (0.0f64, String::new(), "");
        for (k, (pa, pb)) in a.parameters.iter().zip(&b.parameters).enumerate() {
            for (i, (o, _)) in a.outcomes.iter().enumerate() {
                let (da, db) = (pa.derivatives[i], pb.derivatives[i]);
                let negligible = a.elasticity(k, i).abs().max(b.elasticity(k, i).abs()) <= 1e-6;
                if negligible {
                    continue;
                }
                let rel = (da - db).abs() / da.abs().max(db.abs());
                if rel > worst.0 || rel.is_nan() {
                    worst = (rel, pa.name.clone(), o.name());
                }
            }
        }
        CrossCheck {
            method: b.method,
            outcome: Ok(worst),
            passed_over: None,
        }
    }
}

/// The active-set analysis (steps 1–5): the ratio rule first, then every weakly active bound
/// held or every one released where the ratio rule's result is not consistent.
#[allow(clippy::too_many_arguments)]
fn active_set_analysis(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
    parameters: &[ModelParameter],
    outcomes: &[Outcome],
    curvature: &Curvature,
    at_iterate: &mut Option<AtOptimum>,
    active: &ActiveSet,
    residual: f64,
    started: std::time::Instant,
) -> Result<Analysis, SensitivityError> {
    let first = polished_analysis(
        t,
        x,
        mult,
        parameters,
        outcomes,
        curvature,
        at_iterate,
        active.clone(),
        residual,
        started,
    );
    let good = |r: &Result<Analysis, SensitivityError>| matches!(r, Ok(a) if a.consistency() <= CONSISTENCY_LIMIT);
    if active.degenerate.is_empty() || good(&first) {
        return first;
    }
    // The ratio rule can split a run of weakly active bounds into held and free ones that make
    // the active constraints dependent (an excitation free between two held ones is fixed
    // twice by the midpoint interpolation rows) or leave the result inconsistent: try holding
    // them all active, then releasing them all, and keep the most consistent result.
    let mut best = first;
    for policy in [WeakPolicy::HoldAll, WeakPolicy::ReleaseAll] {
        let other = polished_analysis(
            t,
            x,
            mult,
            parameters,
            outcomes,
            curvature,
            at_iterate,
            with_weak_policy(active, policy),
            residual,
            started,
        );
        let better = match (&best, &other) {
            (Err(_), Ok(_)) => true,
            (Ok(a), Ok(b)) => b.consistency() < a.consistency(),
            _ => false,
        };
        if better {
            best = other;
        }
        if good(&best) {
            break;
        }
    }
    best
}

/// Every variable free with Ipopt's barrier term, every inequality row with a multiplier in
/// K with its slack's (module docs, step 2b); the weakly active bounds are kept, as free,
/// for the validity of step 5.
fn barrier_set(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
    active: &ActiveSet,
) -> Result<ActiveSet, SensitivityError> {
    let (n, m) = (t.n_x(), t.n_g());
    let Bounds { xl, xu, gl, gu, g } = Bounds::at(t, x)?;
    let mut out = with_weak_policy(active, WeakPolicy::ReleaseAll);
    out.policy = WeakPolicy::Barrier;
    // Ipopt keeps every iterate strictly inside its bounds; a slack of zero would be a
    // multiplier without a barrier term.
    let term = |z: f64, slack: f64| {
        if z > 0.0 {
            z / slack.max(f64::MIN_POSITIVE)
        } else {
            0.0
        }
    };
    let mut vars = vec![0.0; n];
    for j in 0..n {
        if out.variables[j] == Activity::Fixed {
            continue;
        }
        out.variables[j] = Activity::Inactive;
        if xl[j].is_finite() {
            vars[j] += term(mult.x_lower[j], x[j] - xl[j]);
        }
        if xu[j].is_finite() {
            vars[j] += term(mult.x_upper[j], xu[j] - x[j]);
        }
    }
    let mut rows = vec![0.0; m];
    for r in 0..m {
        if out.rows[r] == Activity::Fixed {
            continue;
        }
        // λ = v_U − v_L (Ipopt's sign convention, as in `active_set`).
        let (vl, vu) = ((-mult.g[r]).max(0.0), mult.g[r].max(0.0));
        let mut sigma = 0.0;
        if gl[r].is_finite() {
            sigma += term(vl, g[r] - gl[r]);
        }
        if gu[r].is_finite() {
            sigma += term(vu, gu[r] - g[r]);
        }
        if sigma > 0.0 {
            out.rows[r] = if vu > vl {
                Activity::Upper
            } else {
                Activity::Lower
            };
            rows[r] = -1.0 / sigma;
        } else {
            out.rows[r] = Activity::Inactive;
        }
    }
    out.barrier = Some(BarrierTerms {
        variables: vars,
        rows,
    });
    Ok(out)
}

/// How the weakly active bounds enter K.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeakPolicy {
    /// Active iff the scaled multiplier exceeds the scaled slack.
    Ratio,
    HoldAll,
    ReleaseAll,
    /// No active set: every variable free with its barrier term ([`Method::Barrier`]).
    Barrier,
}

impl WeakPolicy {
    pub fn name(self) -> &'static str {
        match self {
            WeakPolicy::Ratio => "held where the multiplier exceeds the slack",
            WeakPolicy::HoldAll => "all held active",
            WeakPolicy::ReleaseAll => "all released",
            WeakPolicy::Barrier => "no active set: barrier terms",
        }
    }
}

/// `active` with every weakly active bound held active at its side or released.
fn with_weak_policy(active: &ActiveSet, policy: WeakPolicy) -> ActiveSet {
    let mut out = active.clone();
    out.policy = policy;
    let hold = policy == WeakPolicy::HoldAll;
    for d in out.degenerate.iter_mut() {
        let side = |upper: bool| {
            if upper {
                Activity::Upper
            } else {
                Activity::Lower
            }
        };
        match d.target {
            Target::Variable { j, upper } => {
                out.variables[j] = if hold {
                    side(upper)
                } else {
                    Activity::Inactive
                };
            }
            Target::Row { r, upper } => {
                out.rows[r] = if hold {
                    side(upper)
                } else {
                    Activity::Inactive
                };
            }
        }
        d.held_active = hold;
    }
    out
}

/// K at an active set (module docs, step 2), symmetrically scaled, with its index maps.
struct Assembled {
    k: Kkt,
    /// Free variables in K's column order.
    free: Vec<usize>,
    /// Active rows with a free variable, in K's order after the free variables.
    rows: Vec<usize>,
    /// Active rows all of whose variables sit at active bounds (left out of K).
    pinned: Vec<usize>,
    /// Variable → K column (`usize::MAX` if not free), row → K row (`usize::MAX` if not in K).
    col_of: Vec<usize>,
    row_of: Vec<usize>,
    /// D of K̃ = D K D.
    dscale: Vec<f64>,
    nf: usize,
    order: usize,
}

impl Assembled {
    fn new(
        t: &Transcription<PedalingDae>,
        jac: &[JacobianEntry],
        hs: &[(usize, usize)],
        hv: &[f64],
        active: &ActiveSet,
    ) -> Result<Assembled, SensitivityError> {
        let (n, m) = (t.n_x(), t.n_g());
        // Index maps: free variable → KKT column, active row → KKT row (after the free ones).
        let free: Vec<usize> = (0..n)
            .filter(|&j| active.variables[j] == Activity::Inactive)
            .collect();
        // Active rows all of whose variables sit at active bounds (e.g. the midpoint
        // interpolation of an excitation held at its minimum at both nodes) hold trivially and
        // have no free column: they leave K (their multipliers are not unique) and must stay
        // satisfied without any variable moving, which they do unless p moves them (checked per
        // parameter below).
        let mut has_free = vec![false; m];
        for &((r, c), v) in jac {
            if v != 0.0 && active.variables[c] == Activity::Inactive {
                has_free[r] = true;
            }
        }
        let rows: Vec<usize> = (0..m)
            .filter(|&r| active.rows[r] != Activity::Inactive && has_free[r])
            .collect();
        let pinned: Vec<usize> = (0..m)
            .filter(|&r| active.rows[r] != Activity::Inactive && !has_free[r])
            .collect();
        let mut col_of = vec![usize::MAX; n];
        for (k, &j) in free.iter().enumerate() {
            col_of[j] = k;
        }
        let nf = free.len();
        let mut row_of = vec![usize::MAX; m];
        for (a, &r) in rows.iter().enumerate() {
            row_of[r] = nf + a;
        }
        let order = nf + rows.len();
        let mut triplets: Vec<(usize, usize, f64)> =
            Vec::with_capacity(2 * hs.len() + 2 * jac.len());
        for (&(r, c), &v) in hs.iter().zip(hv) {
            let (kr, kc) = (col_of[r], col_of[c]);
            if kr != usize::MAX && kc != usize::MAX {
                triplets.push((kr, kc, v));
                if kr != kc {
                    triplets.push((kc, kr, v));
                }
            }
        }
        for &((r, c), v) in jac {
            let (a, k) = (row_of[r], col_of[c]);
            if a != usize::MAX && k != usize::MAX {
                triplets.push((a, k, v));
                triplets.push((k, a, v));
            }
        }
        if let Some(b) = &active.barrier {
            for (kk, &j) in free.iter().enumerate() {
                if b.variables[j] != 0.0 {
                    triplets.push((kk, kk, b.variables[j]));
                }
            }
            for (a, &r) in rows.iter().enumerate() {
                if b.rows[r] != 0.0 {
                    triplets.push((nf + a, nf + a, b.rows[r]));
                }
            }
        }
        // Symmetric scaling K̃ = D K D with the NLP's scales (variables by s_j, multipliers by the
        // row scale c_r), so that K̃'s entries are O(1) as Ipopt's scaled problem is; solved as
        // K̃ y = D b, x = D y.
        let nv = t.n_vars;
        let dscale: Vec<f64> = free
            .iter()
            .map(|&j| t.dae.variable_scale(j % nv))
            .chain(rows.iter().map(|&r| t.constraint_scale(r)))
            .collect();
        for tr in triplets.iter_mut() {
            tr.2 *= dscale[tr.0] * dscale[tr.1];
        }
        // A column of K without any nonzero is a free variable the problem does not see at the
        // optimum (no Hessian entry, no active constraint) or an active row without free
        // variables: K is singular there; name it.
        let mut seen = vec![false; order];
        for tr in &triplets {
            if tr.2 != 0.0 {
                seen[tr.0] = true;
            }
        }
        if let Some(i) = seen.iter().position(|s| !s) {
            let count = seen.iter().filter(|s| !**s).count();
            let what = if i < nf {
                format!(
                    "free variable {} enters no active constraint and has no curvature",
                    t.variable_name(free[i])
                )
            } else {
                format!(
                    "active constraint {} has no free variable",
                    t.constraint_name(rows[i - nf])
                )
            };
            return Err(SensitivityError::Singular(format!(
                "{what} ({count} such rows of K)"
            )));
        }
        let k = Kkt::new(order, nf, triplets).map_err(SensitivityError::Singular)?;
        Ok(Assembled {
            k,
            free,
            rows,
            pinned,
            col_of,
            row_of,
            dscale,
            nf,
            order,
        })
    }
}

/// K z = b through the scaled K̃: K̃ (D⁻¹ z) = D b; a relative residual above
/// [`SOLVE_RESIDUAL_LIMIT`] is an error.
fn scaled_solve(
    k: &mut Kkt,
    dscale: &[f64],
    mut b: faer::Mat<f64>,
) -> Result<(faer::Mat<f64>, f64), SensitivityError> {
    let order = dscale.len();
    for col in 0..b.ncols() {
        for i in 0..order {
            b[(i, col)] *= dscale[i];
        }
    }
    let (mut z, res) = k
        .solve(&b, SOLVE_RESIDUAL_LIMIT)
        .map_err(SensitivityError::Singular)?;
    for col in 0..z.ncols() {
        for i in 0..order {
            z[(i, col)] *= dscale[i];
        }
    }
    if res.is_nan() || res > SOLVE_RESIDUAL_LIMIT {
        return Err(SensitivityError::Singular(format!(
            "relative residual {res:.1e} of the KKT solves"
        )));
    }
    Ok((z, res))
}

/// Steps of the polish at most (module docs, step 2a).
pub const POLISH_STEPS: usize = 10;

/// Halvings of a polish step that does not reduce the residual at most.
pub const POLISH_HALVINGS: usize = 5;

/// Scaled KKT residual at which the polish stops (module docs, step 2a). ACT10 N = 50
/// (2026-12-24): one step from 1.0e-7 to 1.6e-13; at 1e-13 the chord steps took five to reach
/// 1.0e-13 for an envelope check of 2.0e-13 against 5.1e-12.
pub const POLISH_RESIDUAL: f64 = 1e-12;

/// A residual below this that a Newton step no longer reduces is round-off: the polish stops
/// there. (ACT10 N = 50 at `--tol 1e-11`, 2026-12-24: 1.0e-7 → 1.6e-13 in one step, then
/// 1.2e-13 and 1.3e-13.)
pub const POLISH_ROUNDOFF: f64 = 1e-10;

/// What the polish of Ipopt's iterate onto its active set did (module docs, step 2a).
#[derive(Debug, Clone, PartialEq)]
pub struct Polish {
    /// Scaled residual of r = (∇_F L, g_A − b_A) with the held variables moved onto their
    /// bounds and the inactive rows' multipliers set to zero, before and after the steps.
    pub residual_before: f64,
    pub residual_after: f64,
    /// Steps taken, and how many times K was refactorised at the current point because K of
    /// an earlier point gave no step that reduced the residual.
    pub steps: usize,
    pub refactorisations: usize,
    /// Largest scaled change of a variable (moving onto a bound included).
    pub largest_change: f64,
}

/// A polished point and its multipliers (Ipopt's convention).
struct PolishedPoint {
    x: Vec<f64>,
    g: Vec<f64>,
    x_lower: Vec<f64>,
    x_upper: Vec<f64>,
    report: Polish,
}

impl PolishedPoint {
    fn multipliers(&self) -> MultiplierSlices<'_> {
        MultiplierSlices {
            g: &self.g,
            x_lower: &self.x_lower,
            x_upper: &self.x_upper,
        }
    }
}

/// The KKT point of the equality-constrained problem at `active` nearest Ipopt's iterate
/// (module docs, step 2a): held variables on their bounds, inactive rows' multipliers zero,
/// then Newton steps on r = (∇_F L, g_A − b_A) = 0 with K at the iterate (a chord method: K
/// changes by O(step), which is O(μ)). Fails, naming why, where the result leaves the active
/// set: a free variable or inactive row beyond its bound, a held bound's multiplier or an
/// active row's multiplier of the wrong sign, a pinned row violated — each by more than
/// [`DEGENERACY_LIMIT`] in the classification's scaled units.
fn polish(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
    active: &ActiveSet,
    curvature: &Curvature,
) -> Result<PolishedPoint, String> {
    let Curvature { jac, hs, hv } = curvature;
    let (n, m) = (t.n_x(), t.n_g());
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    t.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let mut asm = Assembled::new(t, jac, hs, hv, active).map_err(|e| e.to_string())?;
    let nv = t.n_vars;
    let vscale: Vec<f64> = (0..n).map(|j| t.dae.variable_scale(j % nv)).collect();
    let cscale: Vec<f64> = (0..m).map(|r| t.constraint_scale(r)).collect();
    let mut xp = x.to_vec();
    let mut largest_change = 0.0f64;
    for j in 0..n {
        let b = match active.variables[j] {
            Activity::Lower => xl[j],
            Activity::Upper => xu[j],
            _ => continue,
        };
        largest_change = largest_change.max((b - xp[j]).abs() / vscale[j]);
        xp[j] = b;
    }
    let mut lambda = mult.g.to_vec();
    for r in 0..m {
        if active.rows[r] == Activity::Inactive {
            lambda[r] = 0.0;
        }
    }
    let target = |r: usize| match active.rows[r] {
        Activity::Upper => gu[r],
        _ => gl[r],
    };
    // (∇f + Jᵀλ, g) at xp, and the scaled residual over K's rows.
    let evaluate = |t: &mut Transcription<PedalingDae>,
                    xp: &[f64],
                    lambda: &[f64]|
     -> Result<(Vec<f64>, Vec<f64>, f64), String> {
        let mut grad = vec![0.0; n];
        let mut g = vec![0.0; m];
        if !t.gradient(xp, true, &mut grad) || !t.constraints(xp, false, &mut g) {
            return Err("the problem is not finite at the polished point".into());
        }
        let jac = jacobian(t, xp).map_err(|e| e.to_string())?;
        let norm = (0..n)
            .map(|j| (vscale[j] * grad[j]).abs())
            .fold(1.0f64, f64::max);
        let mut grad_l = grad;
        for &((r, c), v) in &jac {
            grad_l[c] += v * lambda[r];
        }
        let mut res = 0.0f64;
        for &j in &asm.free {
            res = res.max(vscale[j] * grad_l[j].abs() / norm);
        }
        for &r in &asm.rows {
            res = res.max(cscale[r] * (g[r] - target(r)).abs());
        }
        Ok((grad_l, g, res))
    };
    let (mut grad_l, mut g, residual_before) = evaluate(t, &xp, &lambda)?;
    let mut residual_after = residual_before;
    let mut steps = 0;
    let mut refactorisations = 0;
    // K of the current point? (At the start K is Ipopt's iterate's, which the held variables'
    // move onto their bounds changes by O(slack).)
    let mut k_current = true;
    while residual_after > POLISH_RESIDUAL && steps < POLISH_STEPS {
        let mut r = faer::Mat::<f64>::zeros(asm.order, 1);
        for (kk, &j) in asm.free.iter().enumerate() {
            r[(kk, 0)] = -grad_l[j];
        }
        for (a, &row) in asm.rows.iter().enumerate() {
            r[(asm.nf + a, 0)] = -(g[row] - target(row));
        }
        let (d, _) = scaled_solve(&mut asm.k, &asm.dscale, r).map_err(|e| e.to_string())?;
        // The step, halved until it reduces the residual.
        let mut accepted = None;
        let mut fraction = 1.0;
        for _ in 0..POLISH_HALVINGS {
            let (mut next_x, mut next_lambda) = (xp.clone(), lambda.clone());
            for (kk, &j) in asm.free.iter().enumerate() {
                next_x[j] += fraction * d[(kk, 0)];
            }
            for (a, &row) in asm.rows.iter().enumerate() {
                next_lambda[row] += fraction * d[(asm.nf + a, 0)];
            }
            if let Ok((next_grad_l, next_g, next_res)) = evaluate(t, &next_x, &next_lambda)
                && next_res < residual_after
            {
                accepted = Some((next_x, next_lambda, next_grad_l, next_g, next_res));
                break;
            }
            fraction *= 0.5;
        }
        match accepted {
            Some((next_x, next_lambda, next_grad_l, next_g, next_res)) => {
                steps += 1;
                for &j in &asm.free {
                    largest_change = largest_change.max((next_x[j] - x[j]).abs() / vscale[j]);
                }
                (xp, lambda, grad_l, g, residual_after) =
                    (next_x, next_lambda, next_grad_l, next_g, next_res);
                k_current = false;
            }
            // A residual at the level of the evaluations' round-off stops the polish.
            None if residual_after <= POLISH_ROUNDOFF => break,
            // The chord step failed: K again at the current point (a Newton step).
            None if !k_current => {
                let jac = jacobian(t, &xp).map_err(|e| e.to_string())?;
                let mut hv = vec![0.0; hs.len()];
                if !t.hessian_values(&xp, 1.0, &lambda, &mut hv) {
                    return Err("the Hessian is not finite at the polished point".into());
                }
                // Same active set, same index maps and scales: only K changes.
                asm.k = Assembled::new(t, &jac, hs, &hv, active)
                    .map_err(|e| e.to_string())?
                    .k;
                k_current = true;
                refactorisations += 1;
            }
            None => {
                return Err(format!(
                    "no Newton step reduces the KKT residual {residual_after:.1e} after {steps} step{}",
                    if steps == 1 { "" } else { "s" }
                ));
            }
        }
    }
    // The bound multipliers that make the held variables stationary, and the checks that the
    // point still belongs to the active set.
    let (mut x_lower, mut x_upper) = (vec![0.0; n], vec![0.0; n]);
    let mut violations: Vec<String> = Vec::new();
    for j in 0..n {
        let s = vscale[j];
        match active.variables[j] {
            Activity::Lower => {
                x_lower[j] = grad_l[j];
                if grad_l[j] * s < -DEGENERACY_LIMIT {
                    violations.push(format!(
                        "{} held at its lower bound has multiplier {:.1e}",
                        t.variable_name(j),
                        grad_l[j] * s
                    ));
                }
            }
            Activity::Upper => {
                x_upper[j] = -grad_l[j];
                if -grad_l[j] * s < -DEGENERACY_LIMIT {
                    violations.push(format!(
                        "{} held at its upper bound has multiplier {:.1e}",
                        t.variable_name(j),
                        -grad_l[j] * s
                    ));
                }
            }
            Activity::Fixed => {
                (x_lower[j], x_upper[j]) = (mult.x_lower[j], mult.x_upper[j]);
            }
            Activity::Inactive => {
                let slack = ((xp[j] - xl[j]) / s).min((xu[j] - xp[j]) / s);
                if slack < -DEGENERACY_LIMIT {
                    violations.push(format!(
                        "free {} leaves its bounds by {:.1e}",
                        t.variable_name(j),
                        -slack
                    ));
                }
            }
        }
    }
    for r in 0..m {
        let c = cscale[r];
        match active.rows[r] {
            Activity::Lower if -lambda[r] / c < -DEGENERACY_LIMIT => violations.push(format!(
                "{} active at its lower bound has multiplier {:.1e}",
                t.constraint_name(r),
                -lambda[r] / c
            )),
            Activity::Upper if lambda[r] / c < -DEGENERACY_LIMIT => violations.push(format!(
                "{} active at its upper bound has multiplier {:.1e}",
                t.constraint_name(r),
                lambda[r] / c
            )),
            Activity::Inactive => {
                let slack = (c * (g[r] - gl[r])).min(c * (gu[r] - g[r]));
                if slack < -DEGENERACY_LIMIT {
                    violations.push(format!(
                        "inactive {} leaves its bounds by {:.1e}",
                        t.constraint_name(r),
                        -slack
                    ));
                }
            }
            _ => {}
        }
    }
    for &r in &asm.pinned {
        let e = cscale[r] * (g[r] - target(r)).abs();
        if e > DEGENERACY_LIMIT {
            violations.push(format!(
                "pinned {} violated by {e:.1e}",
                t.constraint_name(r)
            ));
        }
    }
    if let Some(first) = violations.first() {
        return Err(format!(
            "the polished point leaves the active set: {first}{}",
            if violations.len() > 1 {
                format!(" (and {} more)", violations.len() - 1)
            } else {
                String::new()
            }
        ));
    }
    Ok(PolishedPoint {
        x: xp,
        g: lambda,
        x_lower,
        x_upper,
        report: Polish {
            residual_before,
            residual_after,
            steps,
            refactorisations,
            largest_change,
        },
    })
}

/// What the barrier's bound multipliers add to the envelope theorem's dJ*/dp (module docs,
/// step 4): at a barrier point the objective's total derivative is
/// `∂f/∂p + λᵀ ∂(g − b)/∂p + Σ_j (z_L − z_U)_j dx_j − Σ_r λ_r ds_r` over the inequality rows
/// in K (ds_r = J_r dx + ∂(g − b)_r/∂p), from stationarity `∇f + Jᵀλ − z_L + z_U = 0`; at the
/// active set's exact KKT point the last two sums vanish (held variables do not move, free
/// ones have no multiplier), at a barrier point they are O(μ) times the rates of the slacks.
fn barrier_envelope_term(
    inequality: &[bool],
    mult: MultiplierSlices,
    rows: &[usize],
    dx: &[f64],
    jdx: &[f64],
    dres: &[f64],
) -> f64 {
    let bounds: f64 = dx
        .iter()
        .enumerate()
        .map(|(j, v)| (mult.x_lower[j] - mult.x_upper[j]) * v)
        .sum();
    let rows_term: f64 = rows
        .iter()
        .filter(|&&r| inequality[r])
        .map(|&r| mult.g[r] * (jdx[r] + dres[r]))
        .sum();
    bounds - rows_term
}

/// The barrier derivative's validity radius for parameter column `col` (module docs, step
/// 5b) from the forward solution `z` over K's columns: per bound, its ≈ 0 quantity (the
/// multiplier where it exceeds the slack in the classification's scaled units, else the
/// slack) and that quantity's rate — for a variable bound the slack's dx and the
/// multiplier's `−(z/s) dx` (the linearised complementarity s z = μ), for an inequality row
/// its slack's `J dx + ∂(g − b)/∂p` and its multiplier's dλ — give the change of p at which
/// it reaches zero.
#[allow(clippy::too_many_arguments)]
fn radius(
    t: &Transcription<PedalingDae>,
    bounds: Option<&Bounds>,
    x: &[f64],
    mult: MultiplierSlices,
    active: &ActiveSet,
    nf: usize,
    rows: &[usize],
    z: &faer::Mat<f64>,
    col: usize,
    dx: &[f64],
    jdx: &[f64],
    dres: &[f64],
    pv: f64,
) -> Radius {
    let Some(Bounds { xl, xu, gl, gu, g }) = bounds else {
        let none = (f64::INFINITY, String::new());
        return Radius {
            decrease: none.clone(),
            increase: none,
        };
    };
    let nv = t.n_vars;
    // (Δp, bound) closest each way; the bound is named only when it is kept.
    let mut down = (f64::INFINITY, usize::MAX, false);
    let mut up = (f64::INFINITY, usize::MAX, false);
    let mut consider = |dp: f64, index: usize, is_row: bool| {
        if !dp.is_finite() || dp == 0.0 {
            return;
        }
        let slot = if dp > 0.0 { &mut up } else { &mut down };
        if dp.abs() < slot.0 {
            *slot = (dp.abs(), index, is_row);
        }
    };
    // Δp at which the ≈ 0 one of (slack, multiplier) of a variable bound reaches zero: the
    // slack's −s/ṡ, or the multiplier's −z/ż with ż = −(z/s) ṡ, i.e. +s/ṡ.
    let crossing = |slack: f64, rate: f64, scaled_slack: f64, scaled_mult: f64| {
        if scaled_mult > scaled_slack {
            slack / rate
        } else {
            -slack / rate
        }
    };
    for j in 0..x.len() {
        if active.variables[j] == Activity::Fixed || dx[j] == 0.0 {
            continue;
        }
        let sc = t.dae.variable_scale(j % nv);
        if xl[j].is_finite() && mult.x_lower[j] > 0.0 {
            let s = x[j] - xl[j];
            consider(crossing(s, dx[j], s / sc, mult.x_lower[j] * sc), j, false);
        }
        if xu[j].is_finite() && mult.x_upper[j] > 0.0 {
            let s = xu[j] - x[j];
            consider(crossing(s, -dx[j], s / sc, mult.x_upper[j] * sc), j, false);
        }
    }
    for (a, &r) in rows.iter().enumerate() {
        let upper = match active.rows[r] {
            Activity::Lower => false,
            Activity::Upper => true,
            _ => continue,
        };
        let c = t.constraint_scale(r);
        let dlambda = z[(nf + a, col)];
        let (s, v, ds, dv) = if upper {
            (gu[r] - g[r], mult.g[r], -(jdx[r] + dres[r]), dlambda)
        } else {
            (g[r] - gl[r], -mult.g[r], jdx[r] + dres[r], -dlambda)
        };
        let dp = if v / c > c * s { -v / dv } else { -s / ds };
        consider(dp, r, true);
    }
    let pv = if pv == 0.0 { 1.0 } else { pv.abs() };
    let named = |slot: (f64, usize, bool)| -> (f64, String) {
        if slot.1 == usize::MAX {
            return (f64::INFINITY, String::new());
        }
        let name = if slot.2 {
            t.constraint_name(slot.1)
        } else {
            t.variable_name(slot.1)
        };
        (slot.0 / pv, name)
    };
    Radius {
        decrease: named(down),
        increase: named(up),
    }
}

/// [`analyse_with`] at the polished point of `active` (step 2a), or at Ipopt's iterate
/// `evaluated` where the polish fails (the reason goes into [`Analysis::polish`]).
#[allow(clippy::too_many_arguments)]
fn polished_analysis(
    t: &mut Transcription<PedalingDae>,
    x: &[f64],
    mult: MultiplierSlices,
    parameters: &[ModelParameter],
    outcomes: &[Outcome],
    curvature: &Curvature,
    at_iterate: &mut Option<AtOptimum>,
    active: ActiveSet,
    residual: f64,
    started: std::time::Instant,
) -> Result<Analysis, SensitivityError> {
    match polish(t, x, mult, &active, curvature) {
        Ok(p) => {
            let at = AtOptimum::evaluate(t, &p.x, p.multipliers(), parameters, outcomes)?;
            analyse_with(
                t,
                p.multipliers(),
                parameters,
                outcomes,
                &at,
                active,
                residual,
                Ok(p.report.clone()),
                started,
            )
        }
        Err(why) => {
            if at_iterate.is_none() {
                *at_iterate = Some(AtOptimum::evaluate(t, x, mult, parameters, outcomes)?);
            }
            let evaluated = at_iterate.as_ref().expect("evaluated just now");
            analyse_with(
                t,
                mult,
                parameters,
                outcomes,
                evaluated,
                active,
                residual,
                Err(why),
                started,
            )
        }
    }
}

/// [`analyse`] at a given active set.
#[allow(clippy::too_many_arguments)]
fn analyse_with(
    t: &mut Transcription<PedalingDae>,
    mult: MultiplierSlices,
    parameters: &[ModelParameter],
    outcomes: &[Outcome],
    evaluated: &AtOptimum,
    active: ActiveSet,
    residual: f64,
    polish: Result<Polish, String>,
    started: std::time::Instant,
) -> Result<Analysis, SensitivityError> {
    let n = t.n_x();
    let barrier = active.policy == WeakPolicy::Barrier;
    let AtOptimum {
        x,
        jac,
        hs,
        hv,
        values,
        grads,
        derivs,
        partials,
        dgrad_ls,
    } = evaluated;
    let Assembled {
        mut k,
        free,
        rows,
        pinned,
        col_of,
        row_of,
        dscale,
        nf,
        order,
    } = Assembled::new(t, jac, hs, hv, &active)?;
    let kkt_nonzeros = k.nonzeros();
    let factorisation_seconds = started.elapsed().as_secs_f64();
    let solve_started = std::time::Instant::now();
    let bound_of = |r: usize, lo: f64, up: f64| match active.rows[r] {
        Activity::Upper => up,
        _ => lo,
    };
    // r_p = (∂(∇ₓL)_F/∂p, ∂(g − b)_A/∂p), one column per parameter.
    let mut dress = Vec::with_capacity(parameters.len());
    let mut r_p = faer::Mat::<f64>::zeros(order, parameters.len());
    for (col, (d, dgrad_l)) in derivs.iter().zip(dgrad_ls).enumerate() {
        let mut dres = d.constraints.clone();
        for &(r, lo, up) in &d.bounds {
            if active.rows[r] != Activity::Inactive {
                dres[r] -= bound_of(r, lo, up);
            }
        }
        for (kk, &j) in free.iter().enumerate() {
            r_p[(kk, col)] = dgrad_l[j];
        }
        for (a, &r) in rows.iter().enumerate() {
            r_p[(nf + a, col)] = dres[r];
        }
        dress.push(dres);
    }
    let mut solve_scaled = |b: faer::Mat<f64>| scaled_solve(&mut k, &dscale, b);
    // The weakly active bounds' ≈ 0 quantities q (scaled multiplier if held, scaled slack if
    // free) change at the rate dq/dp = c_p + φᵀ (dx_F, dλ_A) (step 5): φ sparse over K's
    // rows, c_p from the parameter derivatives (below, per parameter).
    let nv = t.n_vars;
    let phis: Vec<Vec<(usize, f64)>> = active
        .degenerate
        .iter()
        .map(|dg| {
            let mut phi = Vec::new();
            match (dg.target, dg.held_active) {
                (Target::Variable { j, upper }, true) => {
                    // z = ±(∇ₓL)_j: H row j over F, J column j over A.
                    let w = t.dae.variable_scale(j % nv) * if upper { -1.0 } else { 1.0 };
                    for (&(r, c), &h) in hs.iter().zip(hv) {
                        if r == j && col_of[c] != usize::MAX {
                            phi.push((col_of[c], w * h));
                        }
                        if c == j && r != c && col_of[r] != usize::MAX {
                            phi.push((col_of[r], w * h));
                        }
                    }
                    for &((r, c), v) in jac {
                        if c == j && row_of[r] != usize::MAX {
                            phi.push((row_of[r], w * v));
                        }
                    }
                }
                (Target::Variable { j, upper }, false) => {
                    let sgn = if upper { -1.0 } else { 1.0 };
                    phi.push((col_of[j], sgn / t.dae.variable_scale(j % nv)));
                }
                (Target::Row { r, upper }, true) => {
                    if row_of[r] != usize::MAX {
                        let sgn = if upper { 1.0 } else { -1.0 };
                        phi.push((row_of[r], sgn / t.constraint_scale(r)));
                    }
                }
                (Target::Row { r, upper }, false) => {
                    let w = t.constraint_scale(r) * if upper { -1.0 } else { 1.0 };
                    for &((rr, c), v) in jac {
                        if rr == r && col_of[c] != usize::MAX {
                            phi.push((col_of[c], w * v));
                        }
                    }
                }
            }
            phi
        })
        .collect();
    // Adjoint solves (one column per outcome and per weakly active bound) when they are fewer
    // than the parameters, forward solves (one column per parameter) otherwise.
    // The barrier's validity radius (step 5b) needs every variable's rate: forward solves.
    let adjoint = !barrier && outcomes.len() + phis.len() < parameters.len();
    let (sol, adjoint_sol, solve_residual) = if adjoint {
        let mut g = faer::Mat::<f64>::zeros(order, outcomes.len() + phis.len());
        for (i, grad) in grads.iter().enumerate() {
            for (kk, &j) in free.iter().enumerate() {
                g[(kk, i)] = grad[j];
            }
        }
        for (i, phi) in phis.iter().enumerate() {
            for &(q, v) in phi {
                g[(q, outcomes.len() + i)] += v;
            }
        }
        let (mu, res) = solve_scaled(g)?;
        (None, Some(mu), res)
    } else {
        let (z, res) = solve_scaled(-&r_p)?;
        (Some(z), None, res)
    };
    let factorisation = k.factorisation();
    // φ_iᵀ (dx_F, dλ_A) for parameter column `col`: from the forward solution, or −ψ_iᵀ r_p
    // with K ψ_i = φ_i (K is symmetric).
    let phi_dot = |i: usize, col: usize| -> f64 {
        match (&sol, &adjoint_sol) {
            (Some(z), _) => phis[i].iter().map(|&(q, v)| v * z[(q, col)]).sum(),
            (None, Some(mu)) => -(0..order)
                .map(|q| mu[(q, outcomes.len() + i)] * r_p[(q, col)])
                .sum::<f64>(),
            (None, None) => unreachable!("one of the two solves ran"),
        }
    };
    let mut parameters_out = Vec::new();
    let mut envelope = Vec::new();
    // The barrier's bounds, row values and inequality rows, for the envelope term and the
    // radius (once, not per parameter).
    let barrier_point = if barrier {
        let inequality: Vec<bool> = active.barrier.as_ref().map_or(vec![false; t.n_g()], |b| {
            b.rows.iter().map(|v| *v != 0.0).collect()
        });
        Some((Bounds::at(t, x).ok(), inequality))
    } else {
        None
    };
    let mut jdx = vec![0.0; if barrier { t.n_g() } else { 0 }];
    for (col, &p) in parameters.iter().enumerate() {
        let (d, dgrad_l, dres) = (&derivs[col], &dgrad_ls[col], &dress[col]);
        let mut dx = vec![0.0; n];
        if let Some(sol) = &sol {
            for (kk, &j) in free.iter().enumerate() {
                dx[j] = sol[(kk, col)];
            }
        }
        // J dx over every row (barrier only).
        if barrier {
            jdx.fill(0.0);
            for &((r, c), v) in jac {
                jdx[r] += v * dx[c];
            }
        }
        let mut derivatives = Vec::new();
        for (i, o) in outcomes.iter().enumerate() {
            let total = match &adjoint_sol {
                // dm/dp = ∂m/∂p − μᵀ r_p with K μ = (∇_F m, 0).
                Some(mu) => {
                    partials[i][col] - (0..order).map(|q| mu[(q, i)] * r_p[(q, col)]).sum::<f64>()
                }
                None => {
                    partials[i][col] + grads[i].iter().zip(&dx).map(|(g, v)| g * v).sum::<f64>()
                }
            };
            derivatives.push(total);
            if *o == Outcome::Objective {
                let mut env = d.objective + rows.iter().map(|&r| mult.g[r] * dres[r]).sum::<f64>();
                if let Some((_, inequality)) = &barrier_point {
                    env += barrier_envelope_term(inequality, mult, &rows, &dx, &jdx, dres);
                }
                envelope.push((env, total));
            }
        }
        // A pinned row the parameter moves cannot stay satisfied at this active set.
        let moved_pinned: Vec<String> = pinned
            .iter()
            .filter(|&&r| {
                (dres[r] * t.constraint_scale(r) * 0.01 * p.value(&t.dae.system.model)).abs()
                    > DEGENERACY_LIMIT
            })
            .map(|&r| format!("{} (all its variables at bounds)", t.constraint_name(r)))
            .collect();
        // One-sidedness (module docs, step 5).
        let (validity, limited_by) = if !moved_pinned.is_empty() {
            (Validity::Neither, moved_pinned)
        } else if active.degenerate.is_empty() {
            (Validity::Both, Vec::new())
        } else {
            let (mut plus, mut minus) = (true, true);
            let mut limited = Vec::new();
            let pv = p.value(&t.dae.system.model).abs();
            for (i, dg) in active.degenerate.iter().enumerate() {
                // Rate of the ≈ 0 quantity (in the same scaled units as its classification).
                let constant = match (dg.target, dg.held_active) {
                    (Target::Variable { j, upper }, true) => {
                        let s = t.dae.variable_scale(j % nv);
                        s * if upper { -dgrad_l[j] } else { dgrad_l[j] }
                    }
                    (Target::Row { r, upper }, false) => {
                        let c = t.constraint_scale(r);
                        let (dlo, dup) = d
                            .bounds
                            .iter()
                            .filter(|b| b.0 == r)
                            .fold((0.0, 0.0), |acc, b| (acc.0 + b.1, acc.1 + b.2));
                        let dg_r = d.constraints[r];
                        c * if upper { dup - dg_r } else { dg_r - dlo }
                    }
                    _ => 0.0,
                };
                let rate = constant + phi_dot(i, col);
                // Relative to a 1 % change of p, a rate below the classification's own
                // resolution does not move the bound.
                let moved = rate * 0.01 * pv;
                if moved.abs() > DEGENERACY_LIMIT {
                    if moved > 0.0 {
                        minus = false;
                    } else {
                        plus = false;
                    }
                    limited.push(dg.name.clone());
                }
            }
            let v = match (plus, minus) {
                _ if barrier && limited.is_empty() => Validity::Both,
                _ if barrier => Validity::Smoothed,
                (true, true) => Validity::Both,
                (true, false) => Validity::IncreaseOnly,
                (false, true) => Validity::DecreaseOnly,
                (false, false) => Validity::Neither,
            };
            (v, limited)
        };
        parameters_out.push(ParameterSensitivity {
            parameter: p,
            name: p.name(&t.dae.system.model),
            unit: p.unit(),
            value: p.value(&t.dae.system.model),
            derivatives,
            validity,
            limited_by,
            radius: match (&sol, &barrier_point) {
                (Some(z), Some((bounds, _))) => Some(radius(
                    t,
                    bounds.as_ref(),
                    x,
                    mult,
                    &active,
                    nf,
                    &rows,
                    z,
                    col,
                    &dx,
                    &jdx,
                    dres,
                    p.value(&t.dae.system.model),
                )),
                _ => None,
            },
        });
    }
    Ok(Analysis {
        outcomes: values.clone(),
        parameters: parameters_out,
        envelope,
        active,
        pinned_rows: pinned.len(),
        kkt_order: order,
        kkt_nonzeros,
        factorisation,
        adjoint,
        stationarity_residual: residual,
        polish,
        solve_residual,
        factorisation_seconds,
        solve_seconds: solve_started.elapsed().as_secs_f64(),
        method: if barrier {
            Method::Barrier
        } else {
            Method::ActiveSet
        },
        cross_check: None,
    })
}
