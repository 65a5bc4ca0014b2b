//! The transcribed pedaling NLP's derivatives with respect to every model parameter
//! (`Transcription::parameter_derivative`, assembled from `ParametricDae for PedalingDae`)
//! against central differences of transcriptions built for the changed model
//! (`ModelParameter::with_value`) at the same variables: objective, gradient, constraints,
//! constraint bounds and Jacobian.

use pedalopt::criteria::CriterionConfig;
use pedalopt::model::{Model, ModelParameter};
use pedalopt::ocp::PedalingDae;
use pedalopt::solve::{GuessSource, MeshGuess, SolveSettings, build_nlp};
use pedalopt::solver::IpoptSettings;
use pedalopt::system::System;
use pedalopt::transcription::{Dae, Scheme, Transcription};
use std::collections::HashMap;

fn settings(criterion: &str, guess: GuessSource) -> SolveSettings {
    SolveSettings {
        criterion: CriterionConfig::preset(criterion, None).unwrap(),
        intervals: 4,
        scheme: Scheme::HermiteSimpson,
        guess,
        ipopt: IpoptSettings::default(),
        mesh_sequence: Vec::new(),
    }
}

/// The NLP of `model` as a solve builds it, with the reference data resolved for the
/// model's crank length (the reference crank torque is the measured tangential pedal force
/// times the model's crank length, `outputs::load_reference`).
fn transcription(
    model: &Model,
    criterion: &str,
    guess: GuessSource,
) -> (Transcription<PedalingDae>, Vec<f64>) {
    let sys = System::new(model.clone());
    let reference = pedalopt::outputs::load_reference(None, model.crank_length).unwrap();
    let (nlp, _) = build_nlp(&sys, &settings(criterion, guess), &reference).unwrap();
    let x = nlp.initial.clone();
    (nlp.transcription, x)
}

/// Everything the derivative covers, evaluated at `x`.
struct Values {
    f: f64,
    grad: Vec<f64>,
    g: Vec<f64>,
    gl: Vec<f64>,
    gu: Vec<f64>,
    jac: HashMap<(usize, usize), f64>,
}

fn values(t: &mut Transcription<PedalingDae>, x: &[f64]) -> Values {
    let (n, m) = (t.n_x(), t.n_g());
    let f = t.objective(x, true).unwrap();
    let mut grad = vec![0.0; n];
    assert!(t.gradient(x, false, &mut grad));
    let mut g = vec![0.0; m];
    assert!(t.constraints(x, false, &mut g));
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    t.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let s = t.jacobian_structure();
    let mut jv = vec![0.0; s.len()];
    assert!(t.jacobian_values(x, false, &mut jv));
    let mut jac = HashMap::new();
    for (k, rc) in s.into_iter().enumerate() {
        *jac.entry(rc).or_insert(0.0) += jv[k];
    }
    Values {
        f,
        grad,
        g,
        gl,
        gu,
        jac,
    }
}

/// Worst |analytic − fd| / (|fd| + scale) over paired entries, with the entry's label.
fn worst<'a>(pairs: impl Iterator<Item = (String, f64, f64)> + 'a, scale: f64) -> (f64, String) {
    let mut w = (0.0, String::new());
    for (what, a, fd) in pairs {
        let e = (a - fd).abs() / (fd.abs() + scale);
        if e > w.0 || !e.is_finite() {
            w = (e, format!("{what}: analytic {a:.10e}, fd {fd:.10e}"));
        }
    }
    w
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300)
}

fn check(criterion: &str, params: &[ModelParameter]) {
    let model = Model::load(&pedalopt::paths::crate_root().join("models/standard.toml")).unwrap();
    let (mut t, x) = transcription(&model, criterion, GuessSource::Default);
    let points = t.point_vectors(&x);
    let guess = || {
        GuessSource::Mesh(MeshGuess {
            scheme: Scheme::HermiteSimpson,
            intervals: 4,
            points: points.clone(),
            multipliers: None,
            warm: false,
        })
    };
    let base = values(&mut t, &x);
    let mut failures = Vec::new();
    for &p in params {
        let d = t.parameter_derivative(&x, p).unwrap();
        let v = p.value(&model);
        let step = 1e-5 * v.abs();
        let at = |value: f64| {
            let m = p.with_value(&model, value).unwrap();
            let (mut tp, _) = transcription(&m, criterion, guess());
            values(&mut tp, &x)
        };
        let (plus, minus) = (at(v + step), at(v - step));
        let fd = |a: f64, b: f64| (a - b) / (2.0 * step);
        let name = p.name(&model);
        // Scales: the base values' magnitude per unit of p (an entry that does not move is
        // compared against the quantity's typical size relative to p).
        let rel = 1.0 / v.abs();
        let mut checks = Vec::new();
        checks.push((
            "objective",
            worst(
                std::iter::once(("f".to_string(), d.objective, fd(plus.f, minus.f))),
                base.f.abs() * rel,
            ),
        ));
        checks.push((
            "gradient",
            worst(
                (0..x.len()).map(|i| {
                    (
                        format!("grad {}", t.variable_name(i)),
                        d.gradient[i],
                        fd(plus.grad[i], minus.grad[i]),
                    )
                }),
                max_abs(base.grad.iter().copied()) * rel,
            ),
        ));
        // Constraint rows are compared within their own row scale.
        let mut gpairs = Vec::new();
        for r in 0..base.g.len() {
            let s = 1.0 / t.constraint_scale(r);
            gpairs.push((
                format!("g {}", t.constraint_name(r)),
                d.constraints[r] / s,
                fd(plus.g[r], minus.g[r]) / s,
            ));
        }
        checks.push(("constraints", worst(gpairs.into_iter(), rel)));
        let mut dl = vec![0.0; base.g.len()];
        let mut du = vec![0.0; base.g.len()];
        for &(r, lo, up) in &d.bounds {
            dl[r] += lo;
            du[r] += up;
        }
        checks.push((
            "bounds",
            worst(
                (0..base.g.len()).flat_map(|r| {
                    [
                        (format!("lower {r}"), dl[r], fd(plus.gl[r], minus.gl[r])),
                        (format!("upper {r}"), du[r], fd(plus.gu[r], minus.gu[r])),
                    ]
                }),
                1.0,
            ),
        ));
        let mut dj: HashMap<(usize, usize), f64> = HashMap::new();
        for &(r, c, val) in &d.jacobian {
            assert!(
                base.jac.contains_key(&(r, c)),
                "{name}: ∂J/∂p entry ({}, {}) outside the Jacobian's structure",
                t.constraint_name(r),
                t.variable_name(c)
            );
            *dj.entry((r, c)).or_insert(0.0) += val;
        }
        let nv = t.n_vars;
        checks.push((
            "jacobian",
            worst(
                base.jac.keys().map(|&(r, c)| {
                    // Ipopt's scaled entry: row scale × variable scale.
                    let w = t.constraint_scale(r) * t.dae.variable_scale(c % nv);
                    (
                        format!("J {} / {}", t.constraint_name(r), t.variable_name(c)),
                        w * dj.get(&(r, c)).copied().unwrap_or(0.0),
                        w * fd(plus.jac[&(r, c)], minus.jac[&(r, c)]),
                    )
                }),
                rel,
            ),
        ));
        for (what, (e, at)) in checks {
            if e > 1e-5 {
                failures.push(format!("{name} {what}: relative error {e:.2e} at {at}"));
            }
        }
    }
    assert!(failures.is_empty(), "{criterion}:\n{}", failures.join("\n"));
}

/// The moment-arm scales of uniarticular (VAST knee, SOLE ankle) and biarticular muscles
/// (RECT hip and knee, GAST knee and ankle) are among `params`.
fn assert_moment_arm_scales_included(model: &Model, params: &[ModelParameter]) {
    for name in [
        "VAST.moment_arm_scale.knee",
        "SOLE.moment_arm_scale.ankle",
        "RECT.moment_arm_scale.hip",
        "RECT.moment_arm_scale.knee",
        "GAST.moment_arm_scale.knee",
        "GAST.moment_arm_scale.ankle",
    ] {
        let p = ModelParameter::parse(name, model).unwrap();
        assert!(params.contains(&p), "{name} is not checked");
    }
}

/// Every parameter of the standard model (the moment-arm scales of every muscle and joint it
/// crosses among them), with a criterion whose terms depend on F_max (metabolic energy) and on
/// the cadence (crank-speed deviation).
#[test]
fn smooth_energy_nlp_parameter_derivatives_match_central_differences() {
    let model = Model::load(&pedalopt::paths::crate_root().join("models/standard.toml")).unwrap();
    let params = ModelParameter::all(&model);
    assert_moment_arm_scales_included(&model, &params);
    check("SMOOTH-ENERGY", &params);
}

/// The tracking criterion (normalised per revolution, so cadence enters) and the
/// activation criterion, on the frame and task parameters, one muscle's F_max and time
/// constants, and every muscle's L_s, L_opt and moment-arm scales.
#[test]
fn tracking_and_activation_nlp_parameter_derivatives_match_central_differences() {
    let model = Model::load(&pedalopt::paths::crate_root().join("models/standard.toml")).unwrap();
    let mut params = vec![
        ModelParameter::MaxForce(0),
        ModelParameter::ActivationTime(3),
        ModelParameter::DeactivationTime(3),
    ];
    params.extend(ModelParameter::all(&model).into_iter().filter(|p| {
        !matches!(
            p,
            ModelParameter::MaxForce(_)
                | ModelParameter::ActivationTime(_)
                | ModelParameter::DeactivationTime(_)
        )
    }));
    assert_moment_arm_scales_included(&model, &params);
    check("TRACKING", &params);
    check("ACT", &params);
}

/// Every muscle's L_s and L_opt, one F_max and the cadence, and every moment-arm scale: the
/// parameters a tendon-force term (stress, force rate) depends on, and two it does not.
fn lengths_and_scales(model: &Model) -> Vec<ModelParameter> {
    (0..model.muscles.len())
        .flat_map(|m| {
            [
                ModelParameter::TendonSlackLength(m),
                ModelParameter::OptimalLength(m),
            ]
        })
        .chain([ModelParameter::MaxForce(2), ModelParameter::Cadence])
        .chain(
            ModelParameter::all(model)
                .into_iter()
                .filter(|p| matches!(p, ModelParameter::MomentArmScale(..))),
        )
        .collect()
}

/// The stress criterion, whose term depends on the tendon slack and optimal fibre lengths and
/// (through the MTU length) on the moment-arm scales.
#[test]
fn stress_nlp_parameter_derivatives_match_central_differences() {
    let model = Model::load(&pedalopt::paths::crate_root().join("models/standard.toml")).unwrap();
    let params = lengths_and_scales(&model);
    check("STRESS", &params);
}

/// The force-rate criterion, whose term depends on the tendon slack and optimal fibre lengths
/// and (through the MTU length and velocity) on the moment-arm scales, and on one F_max and
/// the cadence (neither moves Ḟ/F_max: their rows check the zero).
#[test]
fn force_rate_nlp_parameter_derivatives_match_central_differences() {
    let model = Model::load(&pedalopt::paths::crate_root().join("models/standard.toml")).unwrap();
    let params = lengths_and_scales(&model);
    assert_moment_arm_scales_included(&model, &params);
    check("FDOT", &params);
}
