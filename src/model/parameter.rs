//! Named scalar parameters of a model and its task, as the post-optimal sensitivity analysis
//! (`pedalopt sensitivity`, [`crate::sensitivity`]) differentiates them.
//!
//! Each parameter is one number of the resolved [`Model`]; [`ModelParameter::with_value`]
//! returns the model with that number changed *and every quantity derived from it* changed
//! consistently (a muscle's mass and volume scale with its F_max, the hip position follows
//! the hip-to-crank distance and the seat-tube angle), which is the definition the analytic
//! parameter derivatives beside the functions they differentiate are written for.
//!
//! | name | meaning | unit |
//! |---|---|---|
//! | `<MUSCLE>.max_force` | F_max of a muscle (both legs); mass and volume ∝ F_max (Umberger et al. 2003) | N |
//! | `<MUSCLE>.activation_time` | activation time constant T_act (both legs) | s |
//! | `<MUSCLE>.deactivation_time` | deactivation time constant T_deact (both legs) | s |
//! | `<MUSCLE>.tendon_slack_length` | tendon slack length L_s (both legs) | m |
//! | `<MUSCLE>.optimal_length` | optimal fibre length L_opt (both legs); mass and volume ∝ L_opt | m |
//! | `<MUSCLE>.moment_arm_scale.<joint>` | moment-arm scale s of the muscle's path about `hip`, `knee` or `ankle`, for the joints it crosses (both legs); 1 as loaded (below) | 1 |
//! | `thigh_length`, `shank_length` | length of the thigh (hip to knee) or shank (knee to ankle) segment; its COM offset from the proximal joint, mass and inertia stay, and so do the muscle paths (below) | m |
//! | `crank_length` | crank length | m |
//! | `hip_to_crank_distance` | distance d from the crank axis to the hip; hip = d (−cos α, sin α) | m |
//! | `seat_tube_angle` | seat-tube angle α above horizontal | deg |
//! | `cadence` | the task's cadence (duration of the revolution T = 60 / cadence); the load coefficient k follows it (below) | rpm |
//! | `power` | the task's mean power target (the ±tolerance band moves with it); k follows it | W |
//!
//! The ergometer's load coefficient is a derived quantity of the task: the model files set it
//! so that the load absorbs the target power at constant crank speed (`k ω^e = P` with
//! ω = 2π cadence / 60 and e the law's [`super::LoadLaw::power_exponent`], e.g. k = 200 W /
//! (8.37758 rad/s)³ in `models/standard.toml`). Changing the cadence or the power therefore
//! changes k by `k' = k (P'/P) (c/c')^e`, so the task stays "P watts at c rpm"; with k held
//! fixed a 1 % change of cadence would move the load's power by 3 %, out of the ±1 % band.
//!
//! # Moment-arm scales
//!
//! A muscle's MTU length is the separable polynomial `L(β) = a0 + Σ_j P_j(β_j)`,
//! `P_j(β_j) = Σ_k c_jk β_j^k` ([`super::PathPolynomial`]), and its moment arm about joint j is
//! `r_j = −∂L/∂β_j = −P_j′(β_j)`. The parameter `<MUSCLE>.moment_arm_scale.<joint>` = s is the
//! path polynomial's coefficients expressed as a moment-arm scale per joint: every coefficient
//! of a monomial containing β_joint (the c_joint,k, k ≥ 1) is multiplied by s, a0 and the other
//! joints' coefficients stay. Hence, at every angle,
//! - the moment arm about that joint is s times the file's (`r_joint = −s P_joint′`), and
//!   `∂r_joint/∂β_joint` scales by s too;
//! - the MTU length changes by `(s − 1) P_joint(β_joint)`, so the tendon's extension (and
//!   force) at fixed fibre state changes with it: the path is not only rescaled in its moment
//!   arm but lengthened or shortened wherever `P_joint ≠ 0` (P_joint(0) = 0: the length at
//!   β_joint = 0 is kept);
//! - the moment arms about the muscle's other joints do not change: the polynomials of the
//!   model files have no cross-monomials (β_hip β_knee …), so a biarticular muscle's two
//!   scales are independent; for a path with cross-monomials a scale would move the other
//!   joint's moment arm by (s − 1) ∂(cross part)/∂β_other — not a case of this model.
//!
//! The derivatives at s: `∂L/∂s = P_joint(β)/s` with P_joint the model's (scaled) part, i.e. the
//! file's part, and `∂r_joint/∂s = r_joint/s`, `∂(∂r_joint/∂β)/∂s = (∂r_joint/∂β)/s`
//! ([`super::PathPolynomial::joint_scale_derivative`],
//! [`ModelParameter::moment_arm_scale_path_derivative`]).
//!
//! Representation: a model stores the scaled coefficients in `MuscleParams::path` and the
//! scale they carry relative to the file in `MuscleParams::moment_arm_scale` (1 as loaded);
//! [`ModelParameter::value`] is that recorded scale and [`ModelParameter::with_value`] sets it,
//! multiplying the coefficients by s_new/s_old. The elasticity (s/m) dm/ds at the loaded model
//! is dm/ds / m: the % change of the outcome per % change of the moment arm. Only positive
//! finite scales are accepted; a joint the muscle does not cross has no scale (an
//! [`UnknownParameter`] error listing the available names). The path-fit ranges and the
//! model file (`Model::file`) are not changed.
//!
//! # Segment lengths
//!
//! `thigh_length` and `shank_length` move the knee or the ankle along the segment's axis: the
//! segment vector (0, −L) of the body frame changes, and with it the positions of every point
//! distal to it (the distal segments' COMs, the spindle: the loop closure and the legs'
//! equations of motion). What the model file gives separately stays as it is: the segment's
//! COM offset from its proximal joint, its mass and inertia, and the muscles' MTU-length
//! polynomials, which are functions of the joint angles fitted once (`fit-paths`). The
//! derivative is therefore that of a rider whose segment is longer with the same mass
//! distribution near the proximal joint and the same muscle paths — a partial change of
//! anthropometry; a consistent one (COM, inertia and muscle attachments scaling with the
//! segment) would also need the paths refitted. The derivatives are in
//! [`crate::skeleton::kinematics::loop_closure_segment_derivative`] and
//! [`crate::skeleton::dynamics::leg_residual_segment_derivative`].

use super::{Joint, Model, PathValues};

/// One scalar parameter of a model (table in the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelParameter {
    /// F_max of muscle `m` (per-leg index) [N].
    MaxForce(usize),
    /// Activation time constant of muscle `m` [s].
    ActivationTime(usize),
    /// Deactivation time constant of muscle `m` [s].
    DeactivationTime(usize),
    /// Tendon slack length of muscle `m` [m].
    TendonSlackLength(usize),
    /// Optimal fibre length of muscle `m` [m].
    OptimalLength(usize),
    /// Moment-arm scale of muscle `m`'s path about a joint it crosses [1] (module docs).
    MomentArmScale(usize, Joint),
    /// Length of the thigh segment [m] (module docs).
    ThighLength,
    /// Length of the shank segment [m].
    ShankLength,
    CrankLength,
    HipToCrankDistance,
    SeatTubeAngle,
    Cadence,
    PowerTarget,
}

/// A parameter name that is not one of the model's (the message lists the valid names).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown parameter {name:?}; available: {available}")]
pub struct UnknownParameter {
    pub name: String,
    pub available: String,
}

/// A parameter value the model cannot take (non-finite or outside its physical range).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value} is invalid: {reason}")]
pub struct InvalidParameterValue {
    pub name: String,
    pub value: f64,
    pub reason: String,
}

const MUSCLE_FIELDS: [&str; 5] = [
    "max_force",
    "activation_time",
    "deactivation_time",
    "tendon_slack_length",
    "optimal_length",
];
const GLOBAL: [(&str, ModelParameter); 7] = [
    ("thigh_length", ModelParameter::ThighLength),
    ("shank_length", ModelParameter::ShankLength),
    ("crank_length", ModelParameter::CrankLength),
    ("hip_to_crank_distance", ModelParameter::HipToCrankDistance),
    ("seat_tube_angle", ModelParameter::SeatTubeAngle),
    ("cadence", ModelParameter::Cadence),
    ("power", ModelParameter::PowerTarget),
];

impl ModelParameter {
    /// Every parameter of `model`: per muscle F_max, T_act, T_deact, L_s, L_opt, the
    /// moment-arm scales of the joints each muscle crosses, then the frame and task.
    pub fn all(model: &Model) -> Vec<ModelParameter> {
        let mut out = Vec::new();
        for m in 0..model.muscles.len() {
            out.push(ModelParameter::MaxForce(m));
        }
        for m in 0..model.muscles.len() {
            out.push(ModelParameter::ActivationTime(m));
            out.push(ModelParameter::DeactivationTime(m));
        }
        for m in 0..model.muscles.len() {
            out.push(ModelParameter::TendonSlackLength(m));
        }
        for m in 0..model.muscles.len() {
            out.push(ModelParameter::OptimalLength(m));
        }
        out.extend(moment_arm_scales(model));
        out.extend(GLOBAL.iter().map(|(_, p)| *p));
        out
    }

    /// The parameter called `name` in `model` (e.g. `GMAX.max_force`, `crank_length`).
    pub fn parse(name: &str, model: &Model) -> Result<ModelParameter, UnknownParameter> {
        let unknown = || UnknownParameter {
            name: name.to_string(),
            available: format!(
                "<MUSCLE>.{{{}}} with MUSCLE one of {}; {}",
                MUSCLE_FIELDS.join(","),
                model
                    .muscles
                    .iter()
                    .map(|m| m.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                GLOBAL.map(|(n, _)| n).join(", ")
            ) + &format!(
                "; moment-arm scales of the joints each muscle crosses: {}",
                moment_arm_scales(model)
                    .map(|p| p.name(model))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        if let Some((_, p)) = GLOBAL.iter().find(|(n, _)| *n == name) {
            return Ok(*p);
        }
        let (muscle, field) = name.split_once('.').ok_or_else(unknown)?;
        let m = model
            .muscles
            .iter()
            .position(|x| x.name == muscle)
            .ok_or_else(unknown)?;
        match field {
            "max_force" => Ok(ModelParameter::MaxForce(m)),
            "activation_time" => Ok(ModelParameter::ActivationTime(m)),
            "deactivation_time" => Ok(ModelParameter::DeactivationTime(m)),
            "tendon_slack_length" => Ok(ModelParameter::TendonSlackLength(m)),
            "optimal_length" => Ok(ModelParameter::OptimalLength(m)),
            _ => {
                let joint = field
                    .strip_prefix("moment_arm_scale.")
                    .and_then(Joint::from_name)
                    .filter(|&j| model.muscles[m].path.crosses(j))
                    .ok_or_else(unknown)?;
                Ok(ModelParameter::MomentArmScale(m, joint))
            }
        }
    }

    /// The parameter's name in `model` (what [`ModelParameter::parse`] reads).
    pub fn name(&self, model: &Model) -> String {
        let muscle = |m: usize| model.muscles[m].name.clone();
        match *self {
            ModelParameter::MaxForce(m) => format!("{}.max_force", muscle(m)),
            ModelParameter::ActivationTime(m) => format!("{}.activation_time", muscle(m)),
            ModelParameter::DeactivationTime(m) => format!("{}.deactivation_time", muscle(m)),
            ModelParameter::TendonSlackLength(m) => format!("{}.tendon_slack_length", muscle(m)),
            ModelParameter::OptimalLength(m) => format!("{}.optimal_length", muscle(m)),
            ModelParameter::MomentArmScale(m, j) => {
                format!("{}.moment_arm_scale.{}", muscle(m), j.name())
            }
            p => GLOBAL
                .iter()
                .find(|(_, q)| *q == p)
                .map(|(n, _)| n.to_string())
                .expect("every global parameter is in GLOBAL"),
        }
    }

    pub fn unit(&self) -> &'static str {
        match self {
            ModelParameter::MaxForce(_) => "N",
            ModelParameter::ActivationTime(_) | ModelParameter::DeactivationTime(_) => "s",
            ModelParameter::CrankLength
            | ModelParameter::ThighLength
            | ModelParameter::ShankLength
            | ModelParameter::HipToCrankDistance
            | ModelParameter::TendonSlackLength(_)
            | ModelParameter::OptimalLength(_) => "m",
            ModelParameter::SeatTubeAngle => "deg",
            ModelParameter::Cadence => "rpm",
            ModelParameter::PowerTarget => "W",
            ModelParameter::MomentArmScale(..) => "1",
        }
    }

    /// The parameter's value in `model`.
    pub fn value(&self, model: &Model) -> f64 {
        match *self {
            ModelParameter::MaxForce(m) => model.muscles[m].max_force,
            ModelParameter::ActivationTime(m) => model.muscles[m].activation_time,
            ModelParameter::DeactivationTime(m) => model.muscles[m].deactivation_time,
            ModelParameter::TendonSlackLength(m) => model.muscles[m].tendon_slack_length,
            ModelParameter::OptimalLength(m) => model.muscles[m].optimal_length,
            ModelParameter::MomentArmScale(m, j) => model.muscles[m].moment_arm_scale[j as usize],
            ModelParameter::CrankLength => model.crank_length,
            ModelParameter::ThighLength => model.thigh.length,
            ModelParameter::ShankLength => model.shank.length,
            ModelParameter::HipToCrankDistance => hip_polar(model).0,
            ModelParameter::SeatTubeAngle => hip_polar(model).1.to_degrees(),
            ModelParameter::Cadence => model.task.cadence_rpm,
            ModelParameter::PowerTarget => model.task.power_w,
        }
    }

    /// `model` with this parameter set to `value` and the quantities derived from it updated.
    /// The result's `source_hash` is cleared: it is no longer the file's model.
    pub fn with_value(&self, model: &Model, value: f64) -> Result<Model, InvalidParameterValue> {
        let invalid = |reason: &str| InvalidParameterValue {
            name: self.name(model),
            value,
            reason: reason.to_string(),
        };
        let positive = value.is_finite() && value > 0.0;
        let mut out = model.clone();
        out.source_hash = None;
        match *self {
            ModelParameter::MaxForce(m) => {
                if !positive {
                    return Err(invalid("F_max must be positive and finite"));
                }
                let mp = &mut out.muscles[m];
                // Mass and volume are F_max L_opt / σ (· ρ): they scale with F_max.
                let ratio = value / mp.max_force;
                mp.max_force = value;
                mp.mass *= ratio;
                mp.volume *= ratio;
            }
            ModelParameter::ActivationTime(m) => {
                if !positive {
                    return Err(invalid("time constants must be positive and finite"));
                }
                out.muscles[m].activation_time = value;
            }
            ModelParameter::DeactivationTime(m) => {
                if !positive {
                    return Err(invalid("time constants must be positive and finite"));
                }
                out.muscles[m].deactivation_time = value;
            }
            ModelParameter::TendonSlackLength(m) => {
                if !positive {
                    return Err(invalid(
                        "the tendon slack length must be positive and finite",
                    ));
                }
                out.muscles[m].tendon_slack_length = value;
            }
            ModelParameter::OptimalLength(m) => {
                if !positive {
                    return Err(invalid(
                        "the optimal fibre length must be positive and finite",
                    ));
                }
                let mp = &mut out.muscles[m];
                // Mass and volume are F_max L_opt / σ (· ρ): they scale with L_opt.
                let ratio = value / mp.optimal_length;
                mp.optimal_length = value;
                mp.mass *= ratio;
                mp.volume *= ratio;
            }
            ModelParameter::MomentArmScale(m, j) => {
                if !positive {
                    return Err(invalid("a moment-arm scale must be positive and finite"));
                }
                let mp = &mut out.muscles[m];
                if !mp.path.crosses(j) {
                    return Err(invalid("the muscle does not cross this joint"));
                }
                // The coefficients carry the recorded scale: multiply by s_new / s_old.
                let ratio = value / mp.moment_arm_scale[j as usize];
                mp.path = mp.path.scaled(j, ratio);
                mp.moment_arm_scale[j as usize] = value;
            }
            ModelParameter::CrankLength => {
                if !positive {
                    return Err(invalid("the crank length must be positive and finite"));
                }
                out.crank_length = value;
            }
            ModelParameter::ThighLength | ModelParameter::ShankLength => {
                if !positive {
                    return Err(invalid("a segment length must be positive and finite"));
                }
                if *self == ModelParameter::ThighLength {
                    out.thigh.length = value;
                } else {
                    out.shank.length = value;
                }
            }
            ModelParameter::HipToCrankDistance => {
                if !positive {
                    return Err(invalid("the distance must be positive and finite"));
                }
                let (_, alpha) = hip_polar(model);
                out.hip = hip_position(value, alpha);
            }
            ModelParameter::SeatTubeAngle => {
                if !(value.is_finite() && value > 0.0 && value < 180.0) {
                    return Err(invalid("the seat-tube angle must lie in (0, 180) deg"));
                }
                let (d, _) = hip_polar(model);
                out.hip = hip_position(d, value.to_radians());
            }
            ModelParameter::Cadence => {
                if !positive {
                    return Err(invalid("the cadence must be positive and finite"));
                }
                out.task.cadence_rpm = value;
                let e = model.load.power_exponent();
                out.load = model.load.scaled((model.task.cadence_rpm / value).powf(e));
            }
            ModelParameter::PowerTarget => {
                if !positive {
                    return Err(invalid("the power target must be positive and finite"));
                }
                out.task.power_w = value;
                out.load = model.load.scaled(value / model.task.power_w);
            }
        }
        Ok(out)
    }

    /// d ln k / dp of the load coefficient k (module docs): −e/cadence for the cadence,
    /// 1/P for the power, 0 otherwise [per unit of p].
    pub fn load_log_derivative(&self, model: &Model) -> f64 {
        match self {
            ModelParameter::Cadence => -model.load.power_exponent() / model.task.cadence_rpm,
            ModelParameter::PowerTarget => 1.0 / model.task.power_w,
            _ => 0.0,
        }
    }

    /// For a moment-arm scale of muscle m: (m, ∂/∂s of its path values at joint angles `beta`)
    /// in `model` (module docs): the model's path is linear in s, so the derivative is
    /// [`super::PathPolynomial::joint_scale_derivative`] (∂/∂ of a factor on the model's
    /// coefficients) divided by the scale s they already carry. `None` for other parameters.
    pub fn moment_arm_scale_path_derivative(
        &self,
        model: &Model,
        beta: &[f64; 3],
    ) -> Option<(usize, PathValues)> {
        let ModelParameter::MomentArmScale(m, j) = *self else {
            return None;
        };
        let mp = &model.muscles[m];
        let s = mp.moment_arm_scale[j as usize];
        let d = mp.path.joint_scale_derivative(j, beta);
        Some((
            m,
            PathValues {
                length: d.length / s,
                moment_arm: d.moment_arm.map(|v| v / s),
                moment_arm_derivative: d.moment_arm_derivative.map(|v| v / s),
                moment_arm_second_derivative: d.moment_arm_second_derivative.map(|v| v / s),
            },
        ))
    }

    /// For a segment length: (the segment's index in the leg, ∂(segment vector)/∂L in its body
    /// frame) — the skeleton's segment vector is (0, −L) (`crate::skeleton::Skeleton`).
    pub fn segment_derivative(&self) -> Option<(usize, [f64; 2])> {
        match self {
            ModelParameter::ThighLength => Some((0, [0.0, -1.0])),
            ModelParameter::ShankLength => Some((1, [0.0, -1.0])),
            _ => None,
        }
    }

    /// ∂hip/∂p for the frame parameters (zero for the others) [m per unit of p].
    pub fn hip_derivative(&self, model: &Model) -> [f64; 2] {
        let (d, alpha) = hip_polar(model);
        match self {
            ModelParameter::HipToCrankDistance => [-alpha.cos(), alpha.sin()],
            ModelParameter::SeatTubeAngle => {
                let k = d * std::f64::consts::PI / 180.0;
                [k * alpha.sin(), k * alpha.cos()]
            }
            _ => [0.0, 0.0],
        }
    }
}

/// The moment-arm scales of `model`: per muscle, the joints it crosses (proximal first).
fn moment_arm_scales(model: &Model) -> impl Iterator<Item = ModelParameter> + '_ {
    model.muscles.iter().enumerate().flat_map(|(m, mp)| {
        Joint::ALL
            .into_iter()
            .filter(|&j| mp.path.crosses(j))
            .map(move |j| ModelParameter::MomentArmScale(m, j))
    })
}

/// Hip position d (−cos α, sin α) (the model file's `geometry`, see `Model::hip`).
fn hip_position(d: f64, alpha: f64) -> [f64; 2] {
    [-d * alpha.cos(), d * alpha.sin()]
}

/// (d, α [rad]) of the hip position.
fn hip_polar(model: &Model) -> (f64, f64) {
    let [x, y] = model.hip;
    (x.hypot(y), y.atan2(-x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LoadLaw;

    fn model() -> Model {
        Model::load(&crate::paths::crate_root().join("models/standard.toml")).unwrap()
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        let m = model();
        for p in ModelParameter::all(&m) {
            assert_eq!(ModelParameter::parse(&p.name(&m), &m), Ok(p));
        }
        let e = ModelParameter::parse("GMAX.moment_arm", &m).unwrap_err();
        assert!(e.to_string().contains("tendon_slack_length"), "{e}");
        assert!(e.to_string().contains("GMAX.moment_arm"), "{e}");
        assert!(e.to_string().contains("crank_length"), "{e}");
        assert!(ModelParameter::parse("NOPE.max_force", &m).is_err());
        assert!(ModelParameter::parse("seat", &m).is_err());
        // Moment-arm scales: only for the joints a muscle crosses, the others named.
        let rect = m.muscle_index("RECT").unwrap();
        assert_eq!(
            ModelParameter::parse("RECT.moment_arm_scale.hip", &m),
            Ok(ModelParameter::MomentArmScale(rect, Joint::Hip))
        );
        assert!(
            ModelParameter::all(&m).contains(&ModelParameter::MomentArmScale(rect, Joint::Knee))
        );
        for bad in [
            "VAST.moment_arm_scale.hip",
            "RECT.moment_arm_scale.ankle",
            "RECT.moment_arm_scale.elbow",
            "RECT.moment_arm_scale",
        ] {
            let e = ModelParameter::parse(bad, &m).unwrap_err();
            let text = e.to_string();
            assert!(text.contains(bad), "{text}");
            assert!(text.contains("RECT.moment_arm_scale.hip"), "{text}");
            assert!(text.contains("VAST.moment_arm_scale.knee"), "{text}");
            assert!(!e.available.contains("VAST.moment_arm_scale.hip"), "{text}");
        }
        let n_scales = m
            .muscles
            .iter()
            .map(|mp| Joint::ALL.iter().filter(|&&j| mp.path.crosses(j)).count())
            .sum::<usize>();
        let listed = ModelParameter::all(&m)
            .into_iter()
            .filter(|p| matches!(p, ModelParameter::MomentArmScale(..)))
            .count();
        assert_eq!(listed, n_scales);
    }

    /// A moment-arm scale multiplies the moment arm about its joint (not the others) and is
    /// recorded; `moment_arm_scale_path_derivative` against central differences of the
    /// changed model's path values, at the loaded scale 1 and at a scaled model.
    #[test]
    fn moment_arm_scales_scale_the_path_and_their_derivatives_match_central_differences() {
        use crate::finite_diff::{assert_derivative, central_difference_step};
        let m = model();
        let rect = m.muscle_index("RECT").unwrap();
        let p = ModelParameter::MomentArmScale(rect, Joint::Hip);
        assert_eq!(p.value(&m), 1.0);
        let beta = [0.9, 1.1, 0.05];
        let base = m.muscles[rect].path.evaluate(&beta);
        let m2 = p.with_value(&m, 1.25).unwrap();
        assert_eq!(p.value(&m2), 1.25);
        let v2 = m2.muscles[rect].path.evaluate(&beta);
        assert!((v2.moment_arm[0] - 1.25 * base.moment_arm[0]).abs() < 1e-15);
        assert_eq!(v2.moment_arm[1], base.moment_arm[1]);
        // Setting the scale back restores the file's polynomial.
        let m3 = p.with_value(&m2, 1.0).unwrap();
        let v3 = m3.muscles[rect].path.evaluate(&beta);
        assert!((v3.length - base.length).abs() < 1e-15);
        for bad in [0.0, -1.0, f64::INFINITY] {
            assert!(p.with_value(&m, bad).is_err());
        }
        for (mi, name, model) in [(rect, "RECT hip at 1", &m), (rect, "RECT hip at 1.25", &m2)] {
            let (got, d) = p.moment_arm_scale_path_derivative(model, &beta).unwrap();
            assert_eq!(got, mi);
            let s = p.value(model);
            let at = |v: f64| {
                p.with_value(model, v).unwrap().muscles[mi]
                    .path
                    .evaluate(&beta)
            };
            let fd = |f: &dyn Fn(&PathValues) -> f64| {
                central_difference_step(|v| f(&at(v)), s, 1e-4 * s)
            };
            assert_derivative(name, d.length, fd(&|v| v.length), 1e-8);
            for j in 0..3 {
                assert_derivative(name, d.moment_arm[j], fd(&|v| v.moment_arm[j]), 1e-8);
                assert_derivative(
                    name,
                    d.moment_arm_derivative[j],
                    fd(&|v| v.moment_arm_derivative[j]),
                    1e-8,
                );
            }
        }
        assert!(
            ModelParameter::MaxForce(0)
                .moment_arm_scale_path_derivative(&m, &beta)
                .is_none()
        );
    }

    #[test]
    fn values_are_set_with_their_derived_quantities() {
        let m = model();
        let p = ModelParameter::MaxForce(0);
        let f = p.value(&m);
        let m2 = p.with_value(&m, 2.0 * f).unwrap();
        assert_eq!(m2.muscles[0].max_force, 2.0 * f);
        assert!((m2.muscles[0].mass - 2.0 * m.muscles[0].mass).abs() < 1e-12);
        assert_eq!(m2.muscles[1], m.muscles[1]);
        // The frame parameters reproduce the file's geometry and move the hip.
        let g = &m.file.geometry;
        let d = ModelParameter::HipToCrankDistance;
        let a = ModelParameter::SeatTubeAngle;
        assert!((d.value(&m) - g.hip_to_crank_distance).abs() < 1e-12);
        assert!((a.value(&m) - g.seat_tube_angle_deg).abs() < 1e-9);
        let m3 = d.with_value(&m, 0.75).unwrap();
        assert!((d.value(&m3) - 0.75).abs() < 1e-12);
        assert!((a.value(&m3) - g.seat_tube_angle_deg).abs() < 1e-9);
        // ∂hip/∂p against central differences.
        for p in [d, a] {
            let v = p.value(&m);
            let step = 1e-6 * v;
            let hp = p.with_value(&m, v + step).unwrap().hip;
            let hm = p.with_value(&m, v - step).unwrap().hip;
            let dh = p.hip_derivative(&m);
            for c in 0..2 {
                let fd = (hp[c] - hm[c]) / (2.0 * step);
                assert!((fd - dh[c]).abs() < 1e-7 * (1.0 + dh[c].abs()), "{p:?} {c}");
            }
        }
        // The load coefficient follows cadence and power: k ω^e = P before and after.
        let absorbed = |m: &Model| {
            let w = 2.0 * std::f64::consts::PI * m.task.cadence_rpm / 60.0;
            m.load.power(w).0
        };
        for (p, v) in [
            (ModelParameter::Cadence, 90.0),
            (ModelParameter::PowerTarget, 250.0),
        ] {
            let m4 = p.with_value(&m, v).unwrap();
            let ratio = absorbed(&m4) / m4.task.power_w;
            assert!(
                (ratio - absorbed(&m) / m.task.power_w).abs() < 1e-12,
                "{p:?}"
            );
            let [kp, km] = [1.0 + 1e-6, 1.0 - 1e-6].map(|f| {
                let mm = p.with_value(&m, f * p.value(&m)).unwrap();
                let LoadLaw::Quadratic(k) = mm.load else {
                    panic!("quadratic")
                };
                k.ln()
            });
            let fd = (kp - km) / (2e-6 * p.value(&m));
            let d = p.load_log_derivative(&m);
            assert!((fd - d).abs() < 1e-7 * d.abs(), "{p:?}: {fd} vs {d}");
        }
        for bad in [0.0, -1.0, f64::NAN] {
            assert!(ModelParameter::CrankLength.with_value(&m, bad).is_err());
        }
        assert!(a.with_value(&m, 190.0).is_err());
    }
}
