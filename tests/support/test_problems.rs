//! Small optimal control problems with known answers, written as [`Dae`]s so that they go
//! through exactly the same [`Transcription`], `CollocationNlp` and Ipopt adapter as the
//! pedaling problem. Used by `tests/ocp_known_answers.rs` and by the finite-difference
//! Jacobian tests.
//!
//! | problem | boundary | what it exercises | answer |
//! |---|---|---|---|
//! | [`DoubleIntegrator`] | open | linear dynamics, fixed end points | `J* = 12` |
//! | [`MaxRangeBrachistochrone`] | open | bilinear dynamics, nonlinear equality path constraint, free end | `J* = −g T² / π` |
//! | [`PeriodicOscillator`] | periodic (state offset, anchors) | nonlinear mean constraint, periodic wrap | `J* = 2π m (ω₀² − 1)² + 2π α` |
//!
//! The derivations are in each type's documentation.
//!
//! Every problem provides its exact point Hessians ([`DaeStructure::hessian_pattern`]), so the solver
//! uses an exact Hessian of the Lagrangian unless told to use L-BFGS
//! (`IpoptSettings::limited_memory`). [`DoubleIntegrator`] and [`PeriodicOscillator`] can
//! declare their controls ([`DaeStructure::controls`]: Hermite–Simpson midpoint controls interpolated
//! linearly, as the pedaling problem does) or leave the midpoint controls free (separated
//! Hermite–Simpson, the default here).

use pedalopt::transcription::{
    Boundary, Dae, DaeStructure, IntegrandRole, PointOutput, Scheme, Transcription,
};
use std::f64::consts::PI;

const INF: f64 = f64::INFINITY;

/// Minimum-effort rest-to-rest transfer of a double integrator (the classic textbook example
/// of Bryson & Ho 1975, *Applied Optimal Control*, and Kirk 1970, *Optimal Control Theory*):
///
/// ```text
/// ẋ = v,  v̇ = u,   x(0) = 0, v(0) = 0, x(1) = 1, v(1) = 0,   minimise J = ∫₀¹ u² dt.
/// ```
///
/// Pontryagin: `H = u² + λ_x v + λ_v u`, `λ̇_x = 0`, `λ̇_v = −λ_x`, `u = −λ_v / 2`, so `u` is
/// affine in t; the four boundary conditions give `u = 6 − 12t`, `v = 6t − 6t²`,
/// `x = 3t² − 2t³` and `J* = ∫ (6 − 12t)² dt = 12`.
///
/// Point variables: `[x, v, u]`; states `x, v`; one objective integrand `u²`.
pub struct DoubleIntegrator {
    structure: DaeStructure,
}

impl Default for DoubleIntegrator {
    fn default() -> Self {
        DoubleIntegrator {
            structure: DaeStructure {
                n_vars: 3,
                states: vec![0, 1],
                controls: Vec::new(),
                derivative_pattern: vec![(0, 1), (1, 2)],
                integrand_roles: vec![IntegrandRole::Objective { weight: 1.0 }],
                integrand_patterns: vec![vec![2]],
                variable_bounds: (vec![-INF; 3], vec![INF; 3]),
                // Only the integrand u² is nonlinear.
                hessian_pattern: Some(vec![(2, 2)]),
                ..DaeStructure::default()
            },
        }
    }
}

impl DoubleIntegrator {
    /// Declare `u` a control (Hermite–Simpson midpoint value = mean of the nodes').
    pub fn with_interpolated_controls(mut self) -> Self {
        self.structure.controls = vec![2];
        self
    }

    pub const DURATION: f64 = 1.0;
    pub const OPTIMAL_COST: f64 = 12.0;

    /// The analytic optimum `[x, v, u]` at time t.
    pub fn exact(t: f64) -> [f64; 3] {
        [
            3.0 * t * t - 2.0 * t * t * t,
            6.0 * t - 6.0 * t * t,
            6.0 - 12.0 * t,
        ]
    }

    /// Fixed initial and final states, free control.
    pub fn boundary() -> Boundary {
        Boundary::Open {
            initial_lower: vec![0.0, 0.0, -INF],
            initial_upper: vec![0.0, 0.0, INF],
            final_lower: vec![1.0, 0.0, -INF],
            final_upper: vec![1.0, 0.0, INF],
        }
    }

    pub fn transcription(scheme: Scheme, intervals: usize) -> Transcription<DoubleIntegrator> {
        Self::transcription_of(DoubleIntegrator::default(), scheme, intervals)
    }

    pub fn transcription_of(
        dae: DoubleIntegrator,
        scheme: Scheme,
        intervals: usize,
    ) -> Transcription<DoubleIntegrator> {
        Transcription::new(dae, scheme, Self::boundary(), intervals, Self::DURATION)
            .expect("valid double-integrator transcription")
    }

    /// A feasible-looking but non-optimal start: straight-line position, constant speed,
    /// zero control.
    pub fn initial_guess(t: &Transcription<DoubleIntegrator>) -> Vec<f64> {
        t.point_times()
            .iter()
            .flat_map(|&s| [s, 1.0, 0.0])
            .collect()
    }
}

impl Dae for DoubleIntegrator {
    fn structure(&self) -> &DaeStructure {
        &self.structure
    }
    fn evaluate(&self, x: &[f64], out: &mut PointOutput) -> bool {
        out.derivatives[0] = x[1];
        out.derivatives[1] = x[2];
        out.derivative_jacobian[0] = 1.0;
        out.derivative_jacobian[1] = 1.0;
        out.integrands[0] = x[2] * x[2];
        out.integrand_gradients[0][0] = 2.0 * x[2];
        x.iter().all(|v| v.is_finite())
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        _w_path: &[f64],
        _w_der: &[f64],
        w_int: &[f64],
        out: &mut [f64],
    ) -> bool {
        out[0] = 2.0 * w_int[0];
        true
    }
    fn variable_name(&self, j: usize) -> String {
        ["x", "v", "u"][j].into()
    }
}

/// Maximum-range brachistochrone: a bead released at rest slides without friction under
/// gravity `g` along a path of our choosing; in a fixed time T, how far can it travel
/// horizontally (vertical end position free)? This is the fixed-time counterpart of
/// Bernoulli's brachistochrone; the extremal is again a cycloid, here ending at its lowest
/// point. The answer is derived below (no outside source needed).
///
/// ```text
/// ẋ = v sin θ,  ẏ = v cos θ,  v̇ = g cos θ   (y downwards, θ from the vertical)
/// x(0) = y(0) = v(0) = 0, end free;   maximise x(T) = ∫₀ᵀ v sin θ dt.
/// ```
///
/// The control enters as the unit vector `(s, c) = (sin θ, cos θ)` with the **path
/// constraint** `s² + c² = 1`, so the derivatives are bilinear (`v s`, `v c`) and the path
/// constraint is nonlinear. The objective integrand is `−v s` (minimised).
///
/// Derivation (Pontryagin, maximising `x(T)`): `H = λ_x v sin θ + λ_y v cos θ + λ_v g cos θ`.
/// `y` does not enter the dynamics and `y(T)` is free, so `λ_y ≡ 0`; `λ_x ≡ 1`;
/// `λ̇_v = −sin θ` and `λ_v(T) = 0` (free end speed). `∂H/∂θ = 0` gives `tan θ = v / (g λ_v)`,
/// so `λ_v = v / (g tan θ)`; differentiating, `θ̇ = cos θ / λ_v = g sin θ / v`, and
/// `d/dt (g sin θ / v) = g (cos θ · θ̇ v − sin θ · g cos θ) / v² = 0`: θ̇ is constant. With
/// `θ(0) = 0` (v(0) = 0) and `θ(T) = π/2` (λ_v(T) = 0), `θ = ω t` with `ω = π / (2T)`:
///
/// ```text
/// v = (g/ω) sin ωt,  x = (g/ω)(t/2 − sin 2ωt / (4ω)),  y = (g/ω²) sin² ωt / 2,
/// x(T) = g T² / π   ⇒   J* = −g T² / π.
/// ```
///
/// Point variables: `[x, y, v, s, c]`; states `x, y, v`.
pub struct MaxRangeBrachistochrone {
    pub gravity: f64,
    structure: DaeStructure,
}

impl MaxRangeBrachistochrone {
    pub fn new(gravity: f64) -> Self {
        MaxRangeBrachistochrone {
            gravity,
            structure: DaeStructure {
                n_vars: 5,
                states: vec![0, 1, 2],
                derivative_pattern: vec![(0, 2), (0, 3), (1, 2), (1, 4), (2, 4)],
                path_pattern: vec![(0, 3), (0, 4)],
                path_bounds: (vec![1.0], vec![1.0]),
                integrand_roles: vec![IntegrandRole::Objective { weight: 1.0 }],
                integrand_patterns: vec![vec![2, 3]],
                variable_bounds: (vec![-INF; 5], vec![INF; 5]),
                // ∂²(v s)/∂s∂v, ∂²(v c)/∂c∂v (and −v s in the integrand), ∂²(s² + c²)/∂s², ∂c².
                hessian_pattern: Some(vec![(3, 2), (4, 2), (3, 3), (4, 4)]),
                ..DaeStructure::default()
            },
        }
    }

    /// `J* = −g T² / π`.
    pub fn optimal_cost(&self, duration: f64) -> f64 {
        -self.gravity * duration * duration / PI
    }

    /// The analytic optimum `[x, y, v, sin θ, cos θ]` at time t.
    pub fn exact(&self, duration: f64, t: f64) -> [f64; 5] {
        let w = PI / (2.0 * duration);
        let g = self.gravity;
        let (s, c) = (w * t).sin_cos();
        [
            g / w * (0.5 * t - (2.0 * w * t).sin() / (4.0 * w)),
            0.5 * g / (w * w) * s * s,
            g / w * s,
            s,
            c,
        ]
    }

    /// Start at rest at the origin; everything free at the end.
    pub fn boundary() -> Boundary {
        Boundary::Open {
            initial_lower: vec![0.0, 0.0, 0.0, -INF, -INF],
            initial_upper: vec![0.0, 0.0, 0.0, INF, INF],
            final_lower: vec![-INF; 5],
            final_upper: vec![INF; 5],
        }
    }

    pub fn transcription(
        gravity: f64,
        scheme: Scheme,
        intervals: usize,
        duration: f64,
    ) -> Transcription<MaxRangeBrachistochrone> {
        Transcription::new(
            MaxRangeBrachistochrone::new(gravity),
            scheme,
            Self::boundary(),
            intervals,
            duration,
        )
        .expect("valid brachistochrone transcription")
    }

    /// Start: a straight 45° chute (θ = π/4 throughout), which is feasible but not optimal.
    pub fn initial_guess(t: &Transcription<MaxRangeBrachistochrone>) -> Vec<f64> {
        let g = t.dae.gravity;
        let r = 0.5f64.sqrt();
        t.point_times()
            .iter()
            .flat_map(|&s| {
                let v = g * r * s;
                let d = 0.5 * v * r * s;
                [d, d, v, r, r]
            })
            .collect()
    }
}

impl Dae for MaxRangeBrachistochrone {
    fn structure(&self) -> &DaeStructure {
        &self.structure
    }
    fn evaluate(&self, x: &[f64], out: &mut PointOutput) -> bool {
        let (v, s, c) = (x[2], x[3], x[4]);
        out.derivatives[0] = v * s;
        out.derivatives[1] = v * c;
        out.derivatives[2] = self.gravity * c;
        // Order of `derivative_pattern`: (0,v), (0,s), (1,v), (1,c), (2,c).
        out.derivative_jacobian
            .copy_from_slice(&[s, v, c, v, self.gravity]);
        out.path[0] = s * s + c * c;
        out.path_jacobian.copy_from_slice(&[2.0 * s, 2.0 * c]);
        out.integrands[0] = -v * s;
        out.integrand_gradients[0].copy_from_slice(&[-s, -v]);
        x.iter().all(|v| v.is_finite())
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        w_path: &[f64],
        w_der: &[f64],
        w_int: &[f64],
        out: &mut [f64],
    ) -> bool {
        out.copy_from_slice(&[
            w_der[0] - w_int[0],
            w_der[1],
            2.0 * w_path[0],
            2.0 * w_path[0],
        ]);
        true
    }
    fn variable_name(&self, j: usize) -> String {
        ["x", "y", "v", "sin_theta", "cos_theta"][j].into()
    }
    fn path_name(&self, _r: usize) -> String {
        "unit control vector".into()
    }
}

/// A periodic minimum-effort oscillation of prescribed mean square, plus a rotor turning once
/// per period. The two parts are decoupled, so the answer is the sum of theirs; the rotor is
/// there to exercise the state offset of [`Boundary::Periodic`], the oscillator exercises a
/// nonlinear mean ([`IntegrandRole::Mean`]) constraint and an anchor.
///
/// ```text
/// oscillator:  ẋ = v,  v̇ = −ω₀² x + u,      x, v periodic, v(0) = 0,  (1/T) ∫ x² dt = m
/// rotor:       θ̇ = ω,  ω̇ = w,               θ(T) = θ(0) + 2π, ω periodic, θ(0) = 0
/// T = 2π,  minimise J = ∫₀ᵀ [ u² + w² + α ω² ] dt.
/// ```
///
/// Oscillator (derivation): every smooth 2π-periodic x is feasible with `u = ẍ + ω₀² x`. In
/// the Fourier series `x = a₀ + Σₙ (aₙ cos nt + bₙ sin nt)`, `∫u² = 2π ω₀⁴ a₀² + π Σₙ
/// (ω₀² − n²)² (aₙ² + bₙ²)` and the mean square is `a₀² + Σₙ (aₙ² + bₙ²)/2`. Per unit of
/// mean square, mode n costs `2π (ω₀² − n²)²` (n = 0 included), so the optimum puts all of
/// `m` into the mode with the smallest `|ω₀² − n²|` (n = 1 for ω₀ ∈ (0, √(5/2)), ω₀ ≠ 1).
/// The anchor `v(0) = 0` removes the time-shift invariance, leaving `x = ±√(2m) cos t`,
/// `u = (ω₀² − 1) x`, and `J_osc = 2π m (ω₀² − 1)²`.
///
/// Rotor: `θ(T) − θ(0) = ∫ω dt = 2π` with `ω` periodic; `∫ (w² + α ω²) ≥ α ∫ω² ≥ α (∫ω)² / T`
/// (Cauchy–Schwarz), with equality for `ω ≡ 2π/T = 1`, `w ≡ 0`: `J_rot = 4π² α / T = 2π α`.
///
/// (A time-dependent reference carried by a clock state `τ̇ = 1` with offset T would make
/// the τ defects linearly dependent: their sum is `offset − T`, independent of every
/// variable. Ipopt then meets a singular KKT matrix, so that formulation is avoided.)
///
/// Point variables: `[x, v, u, θ, ω, w]`; states `x, v, θ, ω`.
pub struct PeriodicOscillator {
    pub omega0: f64,
    pub mean_square: f64,
    pub alpha: f64,
    structure: DaeStructure,
}

impl PeriodicOscillator {
    pub const PERIOD: f64 = 2.0 * PI;

    pub fn new(omega0: f64, mean_square: f64, alpha: f64) -> Self {
        PeriodicOscillator {
            omega0,
            mean_square,
            alpha,
            structure: DaeStructure {
                n_vars: 6,
                states: vec![0, 1, 3, 4],
                controls: Vec::new(),
                derivative_pattern: vec![(0, 1), (1, 0), (1, 2), (2, 4), (3, 5)],
                integrand_roles: vec![
                    IntegrandRole::Objective { weight: 1.0 },
                    IntegrandRole::Mean {
                        lower: mean_square,
                        upper: mean_square,
                    },
                ],
                integrand_patterns: vec![vec![2, 4, 5], vec![0]],
                variable_bounds: (vec![-INF; 6], vec![INF; 6]),
                // Dynamics are linear; effort u² + w² + α ω² and the mean square x².
                hessian_pattern: Some(vec![(2, 2), (4, 4), (5, 5), (0, 0)]),
                ..DaeStructure::default()
            },
        }
    }

    /// Declare `u` and `w` controls (Hermite–Simpson midpoint values = mean of the nodes').
    pub fn with_interpolated_controls(mut self) -> Self {
        self.structure.controls = vec![2, 5];
        self
    }

    /// `J* = 2π m (ω₀² − 1)² + 2π α` (valid for ω₀ ∈ (0, √(5/2)), ω₀ ≠ 1).
    pub fn optimal_cost(&self) -> f64 {
        let w2 = self.omega0 * self.omega0;
        2.0 * PI * self.mean_square * (w2 - 1.0).powi(2) + 2.0 * PI * self.alpha
    }

    /// The analytic optimum `[x, v, u, θ, ω, w]` at time t (the branch with x(0) > 0).
    pub fn exact(&self, t: f64) -> [f64; 6] {
        let a = (2.0 * self.mean_square).sqrt();
        let w2 = self.omega0 * self.omega0;
        [
            a * t.cos(),
            -a * t.sin(),
            (w2 - 1.0) * a * t.cos(),
            t,
            1.0,
            0.0,
        ]
    }

    pub fn boundary() -> Boundary {
        Boundary::Periodic {
            state_offsets: vec![0.0, 0.0, Self::PERIOD, 0.0],
            anchors: vec![(1, 0.0), (3, 0.0)],
        }
    }

    pub fn transcription(
        omega0: f64,
        mean_square: f64,
        alpha: f64,
        scheme: Scheme,
        intervals: usize,
    ) -> Transcription<PeriodicOscillator> {
        Self::transcription_of(
            PeriodicOscillator::new(omega0, mean_square, alpha),
            scheme,
            intervals,
        )
    }

    pub fn transcription_of(
        dae: PeriodicOscillator,
        scheme: Scheme,
        intervals: usize,
    ) -> Transcription<PeriodicOscillator> {
        Transcription::new(dae, scheme, Self::boundary(), intervals, Self::PERIOD)
            .expect("valid periodic-oscillator transcription")
    }

    /// Start: a distorted oscillation (a second harmonic, wrong amplitude), no control, and a
    /// rotor at the wrong constant speed (infeasible everywhere).
    pub fn initial_guess(t: &Transcription<PeriodicOscillator>) -> Vec<f64> {
        t.point_times()
            .iter()
            .flat_map(|&s| {
                [
                    0.8 * s.cos() + 0.2 * (2.0 * s).cos(),
                    -0.8 * s.sin() - 0.4 * (2.0 * s).sin(),
                    0.0,
                    0.7 * s,
                    0.7,
                    0.0,
                ]
            })
            .collect()
    }
}

impl Dae for PeriodicOscillator {
    fn structure(&self) -> &DaeStructure {
        &self.structure
    }
    fn evaluate(&self, x: &[f64], out: &mut PointOutput) -> bool {
        let (p, v, u, omega, w) = (x[0], x[1], x[2], x[4], x[5]);
        let w2 = self.omega0 * self.omega0;
        out.derivatives.copy_from_slice(&[v, -w2 * p + u, omega, w]);
        // Order of `derivative_pattern`: (x̄,v), (v̄,x), (v̄,u), (θ̄,ω), (ω̄,w).
        out.derivative_jacobian
            .copy_from_slice(&[1.0, -w2, 1.0, 1.0, 1.0]);
        out.integrands[0] = u * u + w * w + self.alpha * omega * omega;
        out.integrand_gradients[0].copy_from_slice(&[2.0 * u, 2.0 * self.alpha * omega, 2.0 * w]);
        out.integrands[1] = p * p;
        out.integrand_gradients[1][0] = 2.0 * p;
        x.iter().all(|v| v.is_finite())
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        _w_path: &[f64],
        _w_der: &[f64],
        w_int: &[f64],
        out: &mut [f64],
    ) -> bool {
        out.copy_from_slice(&[
            2.0 * w_int[0],
            2.0 * self.alpha * w_int[0],
            2.0 * w_int[0],
            2.0 * w_int[1],
        ]);
        true
    }
    fn variable_name(&self, j: usize) -> String {
        ["x", "v", "u", "theta", "omega", "w"][j].into()
    }
    fn integrand_name(&self, r: usize) -> String {
        ["effort", "mean square of x"][r].into()
    }
}
