//! First-order prediction of the outcomes of *another model* from the sensitivities at this
//! model's optimum: `Δm ≈ Σ_p (dm/dp) (p_other − p_this)` over the analysed parameters whose
//! names exist in both models (the same muscle names, the frame, the task), and a list of
//! every difference between the models the parameters do not describe (a muscle only one
//! model has, a shared muscle's path or other properties, the skeleton, the energetics, the
//! passive joint moments). The prediction is *local*: it is the tangent of the optimum's
//! outcome at this model, valid for small parameter changes and only for the differences it
//! covers; [`Prediction::not_represented`] says what it leaves out.
//!
//! Use: how much of a design's change (e.g. Study Two's 10-muscle models, whose neighbouring
//! muscles are refitted) the refit of the shared muscles explains, and in which direction.

use super::{Analysis, Validity};
use crate::model::{Model, ModelParameter, MuscleParams};

/// One parameter's change between the two models and its first-order contribution.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ParameterChange {
    pub parameter: String,
    pub unit: &'static str,
    pub this: f64,
    pub other: f64,
    /// dm/dp · Δp per outcome (in the analysis's outcome order).
    pub contributions: Vec<f64>,
    /// The derivative's validity at this optimum (`two-sided`, or valid for one sign only).
    pub validity: &'static str,
}

/// The prediction for one other model.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Prediction {
    pub model: String,
    /// Σ contributions per outcome (the predicted change, in the outcome's unit).
    pub predicted_change: Vec<f64>,
    /// The parameters that differ, largest |contribution to the first outcome| first.
    pub changes: Vec<ParameterChange>,
    /// Largest |Δp / p| over the changes (how far from "small" the tangent is used).
    pub largest_relative_change: f64,
    /// Differences between the models that no analysed parameter describes.
    pub not_represented: Vec<String>,
    /// Some change goes in a direction for which its derivative is one-sided (a weakly active
    /// bound changes activity there): the prediction may miss a kink.
    pub one_sided: bool,
}

/// Predict `other`'s outcomes from `analysis` (made at `this`'s optimum); see the module
/// docs.
pub fn predict(analysis: &Analysis, this: &Model, other: &Model) -> Prediction {
    let n_out = analysis.outcomes.len();
    let mut changes = Vec::new();
    let mut not_represented = Vec::new();
    let mut one_sided = false;
    for s in &analysis.parameters {
        let Ok(q) = ModelParameter::parse(&s.name, other) else {
            // The muscle is not in the other model: listed below with the removed muscles.
            continue;
        };
        let (a, b) = (s.parameter.value(this), q.value(other));
        if a == b {
            continue;
        }
        let dp = b - a;
        let validity = match s.validity {
            Validity::Both => "two-sided",
            Validity::IncreaseOnly if dp > 0.0 => "valid for this increase",
            Validity::DecreaseOnly if dp < 0.0 => "valid for this decrease",
            Validity::Smoothed => {
                one_sided = true;
                "weakly active bounds move (a kink would be smoothed)"
            }
            _ => {
                one_sided = true;
                "one-sided the other way (kink possible)"
            }
        };
        changes.push(ParameterChange {
            parameter: s.name.clone(),
            unit: s.unit,
            this: a,
            other: b,
            contributions: s.derivatives.iter().map(|d| d * dp).collect(),
            validity,
        });
    }
    changes.sort_by(|x, y| {
        y.contributions[0]
            .abs()
            .total_cmp(&x.contributions[0].abs())
    });
    let predicted_change = (0..n_out)
        .map(|i| changes.iter().map(|c| c.contributions[i]).sum())
        .collect();
    let largest_relative_change = changes
        .iter()
        .map(|c| ((c.other - c.this) / c.this).abs())
        .fold(0.0, f64::max);

    // What the parameters do not describe.
    let analysed = |name: &str| analysis.parameters.iter().any(|s| s.name == name);
    for m in &this.muscles {
        match other.muscles.iter().find(|o| o.name == m.name) {
            None => not_represented.push(format!(
                "muscle {} is not in {} (removing a muscle is not a small parameter change)",
                m.name, other.name
            )),
            Some(o) => {
                for field in muscle_differences(m, o) {
                    not_represented.push(format!("{}: {field} differs", m.name));
                }
            }
        }
    }
    for o in &other.muscles {
        if !this.muscles.iter().any(|m| m.name == o.name) {
            not_represented.push(format!("muscle {} is new in {}", o.name, other.name));
        }
    }
    for p in ModelParameter::all(this) {
        let name = p.name(this);
        if !analysed(&name)
            && let Ok(q) = ModelParameter::parse(&name, other)
            && p.value(this) != q.value(other)
        {
            not_represented.push(format!("{name} differs but was not analysed"));
        }
    }
    for field in model_differences(this, other) {
        not_represented.push(format!("{field} differs"));
    }
    Prediction {
        model: other.name.clone(),
        predicted_change,
        changes,
        largest_relative_change,
        not_represented,
        one_sided,
    }
}

/// The properties of a shared muscle that differ and are not sensitivity parameters (the
/// path compares the polynomials as they are, moment-arm scales included).
fn muscle_differences(a: &MuscleParams, b: &MuscleParams) -> Vec<&'static str> {
    let fields: [(&'static str, f64, f64); 13] = [
        ("pennation", a.pennation, b.pennation),
        ("fast-twitch fraction", a.fast_twitch, b.fast_twitch),
        ("force-length width", a.width, b.width),
        ("maximum velocity", a.max_velocity, b.max_velocity),
        ("Hill constant a_rel", a.arel, b.arel),
        ("Hill constant b_rel", a.brel, b.brel),
        (
            "eccentric asymptote",
            a.eccentric_asymptote,
            b.eccentric_asymptote,
        ),
        (
            "eccentric slope factor",
            a.eccentric_slope_factor,
            b.eccentric_slope_factor,
        ),
        ("tendon strain at F_max", a.tendon_strain, b.tendon_strain),
        ("parallel-element slack", a.parallel_slack, b.parallel_slack),
        (
            "parallel-element strain at F_max",
            a.parallel_strain,
            b.parallel_strain,
        ),
        ("damping", a.damping, b.damping),
        ("minimum excitation", a.min_excitation, b.min_excitation),
    ];
    let mut out: Vec<&'static str> = fields
        .iter()
        .filter(|(_, x, y)| x != y)
        .map(|(n, _, _)| *n)
        .collect();
    // A path that differs only by per-joint factors is a moment-arm-scale change, which the
    // parameters carry when the model records it (`moment_arm_scale`); any other difference
    // of the polynomials is not a parameter.
    let unscaled = |m: &MuscleParams| {
        let mut p = m.path.clone();
        for (j, s) in m.moment_arm_scale.iter().enumerate() {
            p.coefficients[j].iter_mut().for_each(|c| *c /= s);
        }
        p
    };
    if unscaled(a) != unscaled(b) {
        out.push("path (MTU length polynomial)");
    }
    // Anything else (a property not in the list above): `b` with a's parameters and the
    // quantities derived from them must then equal `a`.
    if out.is_empty() {
        let mut c = b.clone();
        c.name = a.name.clone();
        c.max_force = a.max_force;
        c.optimal_length = a.optimal_length;
        c.tendon_slack_length = a.tendon_slack_length;
        c.activation_time = a.activation_time;
        c.deactivation_time = a.deactivation_time;
        c.mass = a.mass;
        c.volume = a.volume;
        c.path = a.path.clone();
        c.moment_arm_scale = a.moment_arm_scale;
        if c != *a {
            out.push("another property");
        }
    }
    out
}

/// The model-level properties that differ and are not sensitivity parameters (the hip
/// position, crank length, load and task are: their parameters carry them).
fn model_differences(a: &Model, b: &Model) -> Vec<&'static str> {
    let mut out = Vec::new();
    let mut check = |name: &'static str, same: bool| {
        if !same {
            out.push(name);
        }
    };
    check("body mass", a.body_mass == b.body_mass);
    check(
        "rest-of-body metabolic rate",
        a.rest_of_body_rate == b.rest_of_body_rate,
    );
    check("gravity", a.gravity == b.gravity);
    check("pelvis angle", a.pelvis_angle == b.pelvis_angle);
    // Their lengths are parameters (`thigh_length`, `shank_length`).
    let other_than_length = |x: &crate::model::LongSegment, y: &crate::model::LongSegment| {
        let mut y = *y;
        y.length = x.length;
        *x == y
    };
    check(
        "thigh segment (mass, COM offset or inertia)",
        other_than_length(&a.thigh, &b.thigh),
    );
    check(
        "shank segment (mass, COM offset or inertia)",
        other_than_length(&a.shank, &b.shank),
    );
    check("foot segment", a.foot == b.foot);
    check("crank inertia", a.crank_inertia == b.crank_inertia);
    check("energetics constants", a.energetics == b.energetics);
    check("passive joint moments", a.passive == b.passive);
    check("path-fit ranges", a.path_ranges == b.path_ranges);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensitivity::{ActiveSet, Factorisation, ParameterSensitivity, WeakPolicy};

    fn standard() -> Model {
        Model::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/standard.toml"))
            .unwrap()
    }

    /// An analysis with made-up derivatives (2 outcomes) for every parameter of `model`.
    fn analysis(model: &Model) -> Analysis {
        let parameters = ModelParameter::all(model)
            .into_iter()
            .enumerate()
            .map(|(k, p)| ParameterSensitivity {
                parameter: p,
                name: p.name(model),
                unit: p.unit(),
                value: p.value(model),
                derivatives: vec![k as f64 + 1.0, -0.5 * (k as f64 + 1.0)],
                validity: if k % 2 == 0 {
                    Validity::Both
                } else {
                    Validity::IncreaseOnly
                },
                limited_by: Vec::new(),
                radius: None,
            })
            .collect();
        Analysis {
            outcomes: vec![
                (super::super::Outcome::Objective, 1.0),
                (super::super::Outcome::MetabolicPower, 800.0),
            ],
            parameters,
            envelope: Vec::new(),
            active: ActiveSet {
                variables: Vec::new(),
                rows: Vec::new(),
                degenerate: Vec::new(),
                policy: WeakPolicy::Ratio,
                barrier: None,
            },
            pinned_rows: 0,
            kkt_order: 0,
            kkt_nonzeros: 0,
            factorisation: Factorisation::Lblt(1e-7),
            adjoint: true,
            stationarity_residual: 0.0,
            polish: Err("not used by the prediction".into()),
            solve_residual: 0.0,
            factorisation_seconds: 0.0,
            solve_seconds: 0.0,
            method: super::super::Method::ActiveSet,
            cross_check: None,
        }
    }

    /// The prediction is Σ dm/dp Δp over the changed parameters, with the one-sided flag
    /// where a change goes against an increase-only derivative; a model equal to this one
    /// predicts no change and has nothing unrepresented.
    #[test]
    fn first_order_sum_over_changed_parameters() {
        let this = standard();
        let a = analysis(&this);
        let same = predict(&a, &this, &this);
        assert!(same.changes.is_empty() && same.not_represented.is_empty());
        assert_eq!(same.predicted_change, vec![0.0, 0.0]);

        let vast = this.muscles.iter().position(|m| m.name == "VAST").unwrap();
        let p_f = ModelParameter::MaxForce(vast);
        let p_c = ModelParameter::CrankLength;
        let other = p_f.with_value(&this, p_f.value(&this) * 1.1).unwrap();
        let other = p_c.with_value(&other, p_c.value(&this) - 0.005).unwrap();
        let got = predict(&a, &this, &other);
        let d = |p: ModelParameter| {
            a.parameters
                .iter()
                .find(|s| s.parameter == p)
                .unwrap()
                .derivatives
                .clone()
        };
        let dp_f = 0.1 * p_f.value(&this);
        let expect: Vec<f64> = (0..2)
            .map(|i| d(p_f)[i] * dp_f + d(p_c)[i] * -0.005)
            .collect();
        assert_eq!(got.changes.len(), 2, "{:?}", got.changes);
        for i in 0..2 {
            assert!((got.predicted_change[i] - expect[i]).abs() <= 1e-9 * expect[i].abs());
        }
        assert!((got.largest_relative_change - 0.1).abs() < 1e-12);
        // Mass and volume follow F_max in with_value, so nothing is unrepresented.
        assert!(got.not_represented.is_empty(), "{:?}", got.not_represented);
        let flagged = |p: ModelParameter| {
            let k = a.parameters.iter().position(|s| s.parameter == p).unwrap();
            a.parameters[k].validity == Validity::IncreaseOnly
        };
        // crank_length decreases: one-sided exactly when its derivative is increase-only.
        assert_eq!(got.one_sided, flagged(p_c));
    }

    /// Structural differences are listed, not predicted: a removed muscle, a new one, a
    /// shared muscle's changed pennation and path, another thigh.
    #[test]
    fn structural_differences_are_named() {
        let this = standard();
        let a = analysis(&this);
        let mut other = this.clone();
        other.name = "variant".into();
        let rect = other.muscles.iter().position(|m| m.name == "RECT").unwrap();
        let mut new = other.muscles.remove(rect);
        new.name = "RECT_HIP".into();
        other.muscles.push(new);
        let gmax = other.muscles.iter().position(|m| m.name == "GMAX").unwrap();
        other.muscles[gmax].pennation += 0.1;
        other.muscles[gmax].path.a0 += 0.01;
        other.thigh.mass += 0.1;
        let got = predict(&a, &this, &other);
        let text = got.not_represented.join("\n");
        for want in [
            "muscle RECT is not in variant",
            "muscle RECT_HIP is new in variant",
            "GMAX: pennation differs",
            "GMAX: path (MTU length polynomial) differs",
            "thigh segment (mass, COM offset or inertia) differs",
        ] {
            assert!(text.contains(want), "missing {want:?} in\n{text}");
        }
        assert!(got.changes.is_empty(), "no shared parameter changed");
    }
}
