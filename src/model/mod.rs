//! The musculoskeletal model: the model file ([`file`]), its validation ([`validate`]) and the
//! resolved [`Model`] every other module works with (derived quantities computed once, each
//! with the formula it comes from).

pub mod file;
pub mod parameter;
mod validate;

use crate::error::ModelError;
pub use file::{FORMAT_VERSION, ModelFile};
pub use parameter::ModelParameter;
use std::path::Path;

/// Offset between the model's foot angle and the Park & Caldwell pedal angle:
/// `pedal angle = foot angle below horizontal (toe down positive) − 13°`, i.e.
/// `pedal_angle = −ψ_foot − 13°` (Park, Caldwell & Umberger 2022 code adds +13° to the data;
/// with this offset and sign the standard geometry reaches the pedal over the whole cycle —
/// established in docs/MODEL.md and tested in `tests/reference_conventions.rs`).
pub const PEDAL_ANGLE_OFFSET_DEG: f64 = 13.0;

/// A joint of one leg, in proximal-to-distal order.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Joint {
    Hip = 0,
    Knee = 1,
    Ankle = 2,
}

impl Joint {
    /// All joints, proximal first.
    pub const ALL: [Joint; 3] = [Joint::Hip, Joint::Knee, Joint::Ankle];
    /// The key used in model files (`hip`, `knee`, `ankle`).
    pub fn name(self) -> &'static str {
        match self {
            Joint::Hip => "hip",
            Joint::Knee => "knee",
            Joint::Ankle => "ankle",
        }
    }
    /// The joint whose model-file key is `name`.
    pub fn from_name(name: &str) -> Option<Joint> {
        Joint::ALL.into_iter().find(|j| j.name() == name)
    }
    /// Name of the positive direction of the joint angle and moment.
    pub fn angle_name(self) -> &'static str {
        match self {
            Joint::Hip => "hip flexion",
            Joint::Knee => "knee flexion",
            Joint::Ankle => "ankle dorsiflexion",
        }
    }
}

/// A rigid segment whose distal joint lies on its frame's −y axis (thigh, shank).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LongSegment {
    pub length: f64,
    pub mass: f64,
    pub com_from_proximal: f64,
    pub inertia: f64,
}

/// The foot, carrying the pedal spindle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foot {
    /// Spindle in the foot frame, from the ankle [m].
    pub spindle: [f64; 2],
    pub mass: f64,
    pub com: [f64; 2],
    pub inertia: f64,
}

/// Resistive torque of the ergometer as a function of crank speed ω (ω > 0 pedaling forward).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoadLaw {
    /// T = k ω²
    Quadratic(f64),
    /// T = k ω
    Linear(f64),
    /// T = k
    Constant(f64),
}

impl LoadLaw {
    /// Resistive torque and its derivative with respect to ω.
    #[inline]
    pub fn torque(&self, omega: f64) -> (f64, f64) {
        match *self {
            LoadLaw::Quadratic(k) => (k * omega * omega, 2.0 * k * omega),
            LoadLaw::Linear(k) => (k * omega, k),
            LoadLaw::Constant(k) => (k, 0.0),
        }
    }
    /// Power absorbed, T(ω) ω, and its derivative with respect to ω.
    #[inline]
    pub fn power(&self, omega: f64) -> (f64, f64) {
        let (t, dt) = self.torque(omega);
        (t * omega, dt * omega + t)
    }
    /// d²(T(ω) ω)/dω².
    #[inline]
    pub fn power_second_derivative(&self, omega: f64) -> f64 {
        match *self {
            LoadLaw::Quadratic(k) => 6.0 * k * omega,
            LoadLaw::Linear(k) => 2.0 * k,
            LoadLaw::Constant(_) => 0.0,
        }
    }
    /// The exponent e of the absorbed power T(ω) ω ∝ ω^e (3 quadratic, 2 linear, 1 constant).
    pub fn power_exponent(&self) -> f64 {
        match self {
            LoadLaw::Quadratic(_) => 3.0,
            LoadLaw::Linear(_) => 2.0,
            LoadLaw::Constant(_) => 1.0,
        }
    }
    /// The law with its coefficient multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> LoadLaw {
        match *self {
            LoadLaw::Quadratic(k) => LoadLaw::Quadratic(k * factor),
            LoadLaw::Linear(k) => LoadLaw::Linear(k * factor),
            LoadLaw::Constant(k) => LoadLaw::Constant(k * factor),
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            LoadLaw::Quadratic(_) => "quadratic",
            LoadLaw::Linear(_) => "linear",
            LoadLaw::Constant(_) => "constant",
        }
    }
}

/// The task the model performs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Task {
    pub cadence_rpm: f64,
    pub power_w: f64,
    pub power_tolerance: f64,
}

impl Task {
    /// Duration of one revolution [s] = 60 / cadence.
    pub fn period(&self) -> f64 {
        60.0 / self.cadence_rpm
    }
    /// Mean crank angular velocity [rad/s] = 2π cadence / 60.
    pub fn mean_crank_speed(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.cadence_rpm / 60.0
    }
}

/// MTU length polynomial, separable by joint (SPEC §3; seed eq. 7.1):
/// `L = a0 + Σ_j Σ_k c_jk θ_j^k`, θ = (hip flexion, knee flexion, ankle dorsiflexion) [rad].
#[derive(Debug, Clone, PartialEq)]
pub struct PathPolynomial {
    pub a0: f64,
    /// Coefficients of θ_j^1, θ_j^2, … per joint; empty when the muscle does not cross it.
    pub coefficients: [Vec<f64>; 3],
}

impl PathPolynomial {
    /// Whether the muscle crosses `joint`.
    pub fn crosses(&self, joint: Joint) -> bool {
        !self.coefficients[joint as usize].is_empty()
    }

    /// Contribution of one joint: (p, p', p'', p''') at θ with p(θ) = Σ_k c_k θ^k, k = 1, 2, ….
    #[inline]
    fn joint_terms(c: &[f64], theta: f64) -> (f64, f64, f64, f64) {
        let (mut p, mut dp, mut ddp, mut dddp) = (0.0, 0.0, 0.0, 0.0);
        let mut pow_km3 = 0.0; // θ^(k-3)
        let mut pow_km2 = 0.0; // θ^(k-2)
        let mut pow_km1 = 1.0; // θ^(k-1)
        for (i, &ck) in c.iter().enumerate() {
            let k = (i + 1) as f64;
            let pow_k = pow_km1 * theta;
            p += ck * pow_k;
            dp += k * ck * pow_km1;
            if i >= 1 {
                ddp += k * (k - 1.0) * ck * pow_km2;
            }
            if i >= 2 {
                dddp += k * (k - 1.0) * (k - 2.0) * ck * pow_km3;
            }
            pow_km3 = pow_km2;
            pow_km2 = pow_km1;
            pow_km1 = pow_k;
        }
        (p, dp, ddp, dddp)
    }

    /// MTU length [m] at joint angles `theta` [rad].
    pub fn length(&self, theta: &[f64; 3]) -> f64 {
        let mut l = self.a0;
        for j in 0..3 {
            l += Self::joint_terms(&self.coefficients[j], theta[j]).0;
        }
        l
    }

    /// Length, moment arms `r_j = −∂L/∂θ_j` and their derivatives `∂r_j/∂θ_j`
    /// (the path is separable, so `∂r_j/∂θ_k = 0` for j ≠ k).
    pub fn evaluate(&self, theta: &[f64; 3]) -> PathValues {
        let mut out = PathValues {
            length: self.a0,
            moment_arm: [0.0; 3],
            moment_arm_derivative: [0.0; 3],
            moment_arm_second_derivative: [0.0; 3],
        };
        for j in 0..3 {
            if self.coefficients[j].is_empty() {
                continue;
            }
            let (p, dp, ddp, dddp) = Self::joint_terms(&self.coefficients[j], theta[j]);
            out.length += p;
            out.moment_arm[j] = -dp;
            out.moment_arm_derivative[j] = -ddp;
            out.moment_arm_second_derivative[j] = -dddp;
        }
        out
    }
}

impl PathPolynomial {
    /// `self` with every coefficient of `joint`'s terms multiplied by `factor` (the moment-arm
    /// scale of [`parameter`]: the moment arm about `joint` is multiplied by `factor` at every
    /// angle, the other joints' are unchanged because no monomial mixes joints).
    pub fn scaled(&self, joint: Joint, factor: f64) -> PathPolynomial {
        let mut out = self.clone();
        out.coefficients[joint as usize]
            .iter_mut()
            .for_each(|c| *c *= factor);
        out
    }

    /// Derivatives of [`PathPolynomial::evaluate`]'s values with respect to a factor c
    /// multiplying every coefficient of `joint`'s terms ([`PathPolynomial::scaled`]), at
    /// c = 1. The path is linear in c, so with p_j(θ_j) = Σ_k c_jk θ_j^k the joint's part:
    /// `∂L/∂c = p_j(θ_j)`, `∂r_j/∂c = −p_j′ = r_j`, `∂(∂r_j/∂θ_j)/∂c = ∂r_j/∂θ_j`,
    /// `∂(∂²r_j/∂θ_j²)/∂c = ∂²r_j/∂θ_j²`, and every other joint's entries are 0 (the polynomial
    /// is separable: no cross-monomials, so the other moment arms do not move). Returned as
    /// [`PathValues`] whose fields are these derivatives (zero for a joint not crossed).
    pub fn joint_scale_derivative(&self, joint: Joint, theta: &[f64; 3]) -> PathValues {
        let j = joint as usize;
        let (p, dp, ddp, dddp) = Self::joint_terms(&self.coefficients[j], theta[j]);
        let mut out = PathValues {
            length: p,
            moment_arm: [0.0; 3],
            moment_arm_derivative: [0.0; 3],
            moment_arm_second_derivative: [0.0; 3],
        };
        out.moment_arm[j] = -dp;
        out.moment_arm_derivative[j] = -ddp;
        out.moment_arm_second_derivative[j] = -dddp;
        out
    }
}

/// Output of [`PathPolynomial::evaluate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathValues {
    pub length: f64,
    pub moment_arm: [f64; 3],
    pub moment_arm_derivative: [f64; 3],
    /// `∂²r_j/∂θ_j²` (for the exact Hessian).
    pub moment_arm_second_derivative: [f64; 3],
}

/// Fully resolved parameters of one muscle.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleParams {
    pub name: String,
    /// F_max [N]
    pub max_force: f64,
    /// L_ce,opt [m]
    pub optimal_length: f64,
    /// L_slack [m]
    pub tendon_slack_length: f64,
    /// Pennation at optimal length [rad].
    pub pennation: f64,
    /// Fast-twitch fraction (0–1).
    pub fast_twitch: f64,
    /// Force–length parabola half-width [L_opt].
    pub width: f64,
    /// v_max [L_opt/s] = B_rel / A_rel (Umberger's vmax_FT).
    pub max_velocity: f64,
    /// A_rel = 0.1 + 0.4 FT (Umberger et al. 2003 eq. 1).
    pub arel: f64,
    /// B_rel = A_rel v_max [1/s] (Umberger et al. 2003 eq. 2).
    pub brel: f64,
    pub eccentric_asymptote: f64,
    pub eccentric_slope_factor: f64,
    pub tendon_strain: f64,
    pub parallel_slack: f64,
    pub parallel_strain: f64,
    pub damping: f64,
    /// Activation time constant [s] (default 80 − 0.47·FT% ms, Umberger et al. 2003 eq. 4).
    pub activation_time: f64,
    /// Deactivation time constant [s] (default 90 − 0.56·FT% ms, Umberger et al. 2003 eq. 4).
    pub deactivation_time: f64,
    /// Muscle mass [kg] = F_max / σ · ρ · L_opt (Umberger et al. 2003).
    pub mass: f64,
    /// Physiological volume [m³] = F_max L_opt / σ.
    pub volume: f64,
    pub min_excitation: f64,
    /// The MTU length polynomial (with any moment-arm scale applied: `path` is the model
    /// file's polynomial with joint j's coefficients times `moment_arm_scale[j]`).
    pub path: PathPolynomial,
    /// Moment-arm scale per joint (hip, knee, ankle) that `path` carries relative to the model
    /// file's polynomial: 1 for a model as loaded; set by [`ModelParameter::with_value`] for
    /// the `moment_arm_scale` parameters ([`parameter`]).
    pub moment_arm_scale: [f64; 3],
}

/// cos of the largest pennation angle a fibre may reach, 0.1 (φ_max = acos 0.1 ≈ 84.3°): the
/// `maximum_pennation_angle` default of OpenSim's fixed-width pennation model, which the Park
/// 2022 model's `Millard2012EquilibriumMuscle`s use (data/SOURCES.md §1a; Millard et al. 2013).
/// With constant-thickness pennation `sin φ = sin φ0 / l̃` it sets the shortest fibre,
/// [`MuscleParams::min_fibre_length`]; without it the fibre's projection on the tendon,
/// `l̃ cos φ`, and with it the equilibrium's hold on the fibre velocity vanish as l̃ → sin φ0.
pub const MAX_PENNATION_COS: f64 = 0.1;

impl MuscleParams {
    /// Shortest normalised fibre length `l̃_min = sin φ0 / sin φ_max` (φ_max =
    /// acos [`MAX_PENNATION_COS`]): the fibre stops there (the forward simulator holds it at
    /// l̃_min while the equilibrium would shorten it further, as Millard et al. 2013's
    /// equilibrium muscle does) and collocation bounds l̃ below by it. 0 for a muscle without
    /// pennation.
    pub fn min_fibre_length(&self) -> f64 {
        let sin_max = (1.0 - MAX_PENNATION_COS * MAX_PENNATION_COS).sqrt();
        self.pennation.sin() / sin_max
    }
}

/// Umberger et al. 2003 energetics constants shared by all muscles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergeticsParams {
    pub aerobic_scaling: f64,
    pub basal_heat_rate: f64,
}

/// Passive moment of one joint: `constant + Σ sign · exp(c0 + c·φ)`, φ in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct PassiveMoment {
    pub constant: f64,
    /// (sign, c0, [c_hip, c_knee, c_ankle]) per exponential term.
    pub terms: Vec<(f64, f64, [f64; 3])>,
}

/// Fitted joint ranges [rad] (lower, upper) per joint.
pub type JointRanges = [[f64; 2]; 3];

/// The resolved model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    pub description: String,
    pub body_mass: f64,
    pub rest_of_body_rate: f64,
    pub gravity: f64,
    /// Hip joint centre in ground [m] = d (−cos α, sin α), α = seat-tube angle.
    pub hip: [f64; 2],
    pub pelvis_angle: f64,
    pub crank_length: f64,
    pub thigh: LongSegment,
    pub shank: LongSegment,
    pub foot: Foot,
    pub crank_inertia: f64,
    pub load: LoadLaw,
    pub task: Task,
    pub muscles: Vec<MuscleParams>,
    pub energetics: EnergeticsParams,
    pub passive: [PassiveMoment; 3],
    pub path_ranges: JointRanges,
    /// The file the model was built from (kept so that variants can be written back).
    pub file: ModelFile,
    /// [`crate::hash::hash_bytes`] of the text the model was parsed from (`None` for a model
    /// built from an in-memory [`ModelFile`]): what a result records as its model's hash.
    pub source_hash: Option<String>,
}

impl Model {
    /// Read, parse and validate a model file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse and validate model TOML text; `origin` names it in error messages.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Model, ModelError> {
        let file: ModelFile = toml::from_str(text).map_err(|e| ModelError::Parse {
            path: origin.to_string(),
            message: e.to_string(),
        })?;
        // Fixed-size arrays (`spindle = [x, y]`, ranges `[lo, hi]`) take as many values as
        // they hold and would drop the rest silently: compare the text's arrays with the
        // parsed file's.
        if let (Ok(given), Ok(parsed)) = (
            toml::from_str::<toml::Value>(text),
            toml::Value::try_from(&file),
        ) {
            let mut problems = Vec::new();
            extra_array_values(&given, &parsed, String::new(), &mut problems);
            if !problems.is_empty() {
                return Err(ModelError::Invalid {
                    path: origin.to_string(),
                    problems,
                });
            }
        }
        let mut model = Self::from_file(file, origin)?;
        model.source_hash = Some(crate::hash::hash_bytes(text.as_bytes()));
        Ok(model)
    }

    /// Validate a parsed model file and resolve derived quantities.
    pub fn from_file(file: ModelFile, origin: &str) -> Result<Model, ModelError> {
        validate::validate(&file, origin)?;
        Ok(validate::resolve(file))
    }

    /// Number of muscles per leg.
    pub fn muscles_per_leg(&self) -> usize {
        self.muscles.len()
    }

    /// Index of a muscle by name.
    pub fn muscle_index(&self, name: &str) -> Option<usize> {
        self.muscles.iter().position(|m| m.name == name)
    }

    /// Serialise the model file back to TOML (used by `split-model`).
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(&self.file).expect("model file serialises")
    }
}

/// Arrays of `given` (the file's text) longer than the same arrays of `parsed` (what was
/// read from it), as field problems.
fn extra_array_values(
    given: &toml::Value,
    parsed: &toml::Value,
    path: String,
    out: &mut Vec<crate::error::FieldProblem>,
) {
    match (given, parsed) {
        (toml::Value::Table(g), toml::Value::Table(p)) => {
            for (k, gv) in g {
                if let Some(pv) = p.get(k) {
                    let sub = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    extra_array_values(gv, pv, sub, out);
                }
            }
        }
        (toml::Value::Array(g), toml::Value::Array(p)) => {
            if g.len() > p.len() {
                out.push(crate::error::FieldProblem {
                    field: path,
                    message: format!(
                        "has {} values; it takes {} (the rest would be ignored)",
                        g.len(),
                        p.len()
                    ),
                });
            } else {
                for (i, (gv, pv)) in g.iter().zip(p).enumerate() {
                    extra_array_values(gv, pv, format!("{path}[{i}]"), out);
                }
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::finite_diff::{assert_derivative, central_difference};

    /// A hip–knee path polynomial (no ankle terms) for the derivative tests.
    fn biarticular_path() -> PathPolynomial {
        PathPolynomial {
            a0: 0.3,
            coefficients: [
                vec![0.01, -0.02, 0.003, 0.0004],
                vec![-0.03, 0.004, 0.0, -0.0002],
                vec![],
            ],
        }
    }

    #[test]
    fn path_polynomial_derivatives() {
        let p = biarticular_path();
        let th = [0.7, 1.3, 0.1];
        let v = p.evaluate(&th);
        assert!((v.length - p.length(&th)).abs() < 1e-15);
        for j in 0..2 {
            let along = |x: f64| {
                let mut t = th;
                t[j] = x;
                p.evaluate(&t)
            };
            // Moment arm = −∂L/∂θ_j, and its first and second derivatives along θ_j.
            let checks: [(&str, f64, f64); 3] = [
                (
                    "moment arm",
                    v.moment_arm[j],
                    -central_difference(|x| along(x).length, th[j]),
                ),
                (
                    "moment arm derivative",
                    v.moment_arm_derivative[j],
                    central_difference(|x| along(x).moment_arm[j], th[j]),
                ),
                (
                    "moment arm second derivative",
                    v.moment_arm_second_derivative[j],
                    central_difference(|x| along(x).moment_arm_derivative[j], th[j]),
                ),
            ];
            for (name, analytic, fd) in checks {
                assert_derivative(name, analytic, fd, 1e-8);
            }
        }
        assert_eq!(v.moment_arm[2], 0.0);
        // Explicit value: 0.3 + 0.01*0.7 - 0.02*0.49 + 0.003*0.343 + 0.0004*0.2401 + ...
        let knee = -0.03 * 1.3 + 0.004 * 1.69 - 0.0002 * 1.3f64.powi(4);
        let hip = 0.01 * 0.7 - 0.02 * 0.49 + 0.003 * 0.343 + 0.0004 * 0.2401;
        assert!((v.length - (0.3 + hip + knee)).abs() < 1e-14);
    }

    /// [`PathPolynomial::joint_scale_derivative`] against central differences of
    /// [`PathPolynomial::evaluate`] of [`PathPolynomial::scaled`] over the factor, for every
    /// joint of a biarticular path (and a joint it does not cross).
    #[test]
    fn path_joint_scale_derivative_matches_central_differences() {
        let p = biarticular_path();
        let th = [0.7, 1.3, 0.1];
        for joint in Joint::ALL {
            let d = p.joint_scale_derivative(joint, &th);
            let at = |c: f64| p.scaled(joint, c).evaluate(&th);
            let fd = |f: &dyn Fn(&PathValues) -> f64| central_difference(|c| f(&at(c)), 1.0);
            assert_derivative("length", d.length, fd(&|v| v.length), 1e-8);
            for j in 0..3 {
                assert_derivative(
                    "moment arm",
                    d.moment_arm[j],
                    fd(&|v| v.moment_arm[j]),
                    1e-8,
                );
                assert_derivative(
                    "moment arm derivative",
                    d.moment_arm_derivative[j],
                    fd(&|v| v.moment_arm_derivative[j]),
                    1e-8,
                );
                assert_derivative(
                    "moment arm second derivative",
                    d.moment_arm_second_derivative[j],
                    fd(&|v| v.moment_arm_second_derivative[j]),
                    1e-8,
                );
            }
            // The moment arm about the scaled joint scales exactly; the others do not move.
            let v = p.evaluate(&th);
            let v2 = p.scaled(joint, 1.7).evaluate(&th);
            for j in 0..3 {
                let expect = if j == joint as usize { 1.7 } else { 1.0 } * v.moment_arm[j];
                assert!((v2.moment_arm[j] - expect).abs() < 1e-15, "{joint:?} {j}");
            }
        }
    }

    #[test]
    fn load_law_power() {
        let law = LoadLaw::Quadratic(0.340153);
        let w = 80.0 * 2.0 * std::f64::consts::PI / 60.0;
        assert!((law.power(w).0 - 200.0).abs() < 1e-3);
    }
}
