//! The outcomes whose sensitivities are computed: functions m(x; p) of the transcribed
//! solution with their gradient ∇ₓm and their partial derivative ∂m/∂p at fixed x.
//!
//! | name | m | unit |
//! |---|---|---|
//! | `objective` | the NLP objective J = Σ weight ∫ g dt (the criterion's value) | criterion's |
//! | `metabolic` | mean muscle metabolic power over the revolution, (1/T) ∫ Σ_muscles Ė dt, with the smoothed energetics the ENERGY criterion minimises (`criteria::builtin::Metabolic`; the unsmoothed rate differs by `smoothing_difference_w` in `summary.json`) | W |
//! | `force_effectiveness_r`, `_l` | ∫ F_tan θ̇ dt / ∫ ‖F‖ θ̇ dt of one leg (seed eq. 7.5, as `analysis`), F = −λ the foot's force on the pedal, F_tan = F · P′/r | 1 |
//!
//! All use the transcription's quadrature weights w_p (Hermite–Simpson), so they equal the
//! values in `summary.json` (computed from the samples by the trapezoid rule) to quadrature
//! accuracy. With (1/T) Σ w_p and ratios of integrals, T cancels: the cadence enters the
//! metabolic outcome only through the integrand; the force effectiveness depends on no
//! parameter at fixed x (P′/r is the unit tangent whatever the crank length).

use crate::criteria::{Criterion, builtin::Metabolic};
use crate::model::ModelParameter;
use crate::ocp::PedalingDae;
use crate::skeleton::Leg;
use crate::skeleton::kinematics::pedal;
use crate::transcription::Transcription;

/// One outcome (table in the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Objective,
    MetabolicPower,
    ForceEffectiveness(Leg),
}

/// An outcome name that is not one of [`Outcome::ALL`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "unknown outcome {0:?}; available: objective, metabolic, force_effectiveness_r, force_effectiveness_l"
)]
pub struct UnknownOutcome(pub String);

impl Outcome {
    pub const ALL: [Outcome; 4] = [
        Outcome::Objective,
        Outcome::MetabolicPower,
        Outcome::ForceEffectiveness(Leg::Right),
        Outcome::ForceEffectiveness(Leg::Left),
    ];

    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Objective => "objective",
            Outcome::MetabolicPower => "metabolic",
            Outcome::ForceEffectiveness(Leg::Right) => "force_effectiveness_r",
            Outcome::ForceEffectiveness(Leg::Left) => "force_effectiveness_l",
        }
    }

    pub fn unit(&self) -> &'static str {
        match self {
            Outcome::Objective => "criterion",
            Outcome::MetabolicPower => "W",
            Outcome::ForceEffectiveness(_) => "1",
        }
    }

    pub fn parse(name: &str) -> Result<Outcome, UnknownOutcome> {
        Outcome::ALL
            .into_iter()
            .find(|o| o.name() == name)
            .ok_or_else(|| UnknownOutcome(name.to_string()))
    }

    /// m(x) and the dense gradient ∇ₓm. An error says where m is not differentiable.
    pub fn evaluate(
        &self,
        t: &mut Transcription<PedalingDae>,
        x: &[f64],
    ) -> Result<(f64, Vec<f64>), String> {
        let n = t.n_x();
        let nv = t.n_vars;
        let mut grad = vec![0.0; n];
        match *self {
            Outcome::Objective => {
                let f = t.objective(x, true).ok_or("objective not finite")?;
                if !t.gradient(x, false, &mut grad) {
                    return Err("objective gradient not finite".into());
                }
                Ok((f, grad))
            }
            Outcome::MetabolicPower => {
                let dae = &t.dae;
                let pattern = Metabolic.dependencies(&dae.system, &dae.layout);
                let mut g = vec![0.0; pattern.len()];
                let mut m = 0.0;
                for p in 0..t.n_points {
                    let xp = &x[p * nv..(p + 1) * nv];
                    let ps = crate::point::point_state(&dae.system, &dae.layout, xp);
                    let w = t.weights[p] / t.duration;
                    m += w * Metabolic.integrand(&ps, &mut g);
                    for (k, &j) in pattern.iter().enumerate() {
                        grad[p * nv + j] += w * g[k];
                    }
                }
                Ok((m, grad))
            }
            Outcome::ForceEffectiveness(leg) => {
                let l = t.dae.layout;
                let sk = &t.dae.system.skeleton;
                let r = sk.crank_length;
                let li = leg as usize;
                let (mut a, mut b) = (0.0, 0.0);
                let mut ga = vec![0.0; n];
                let mut gb = vec![0.0; n];
                for p in 0..t.n_points {
                    let xp = &x[p * nv..(p + 1) * nv];
                    let w = t.weights[p];
                    let (th, dth) = (xp[l.q], xp[l.v]);
                    let lam = [xp[l.lambda + 2 * li], xp[l.lambda + 2 * li + 1]];
                    let (_, pt, ptt) = pedal(sk, leg, th);
                    let tan = [pt[0] / r, pt[1] / r];
                    let ftan = -(lam[0] * tan[0] + lam[1] * tan[1]);
                    let norm = lam[0].hypot(lam[1]);
                    if norm < 1e-9 {
                        return Err(format!(
                            "the {} pedal force vanishes at point {p}: the force effectiveness is not differentiable there",
                            leg.name()
                        ));
                    }
                    a += w * ftan * dth;
                    b += w * norm * dth;
                    let c = |j: usize| p * nv + j;
                    ga[c(l.v)] += w * ftan;
                    gb[c(l.v)] += w * norm;
                    ga[c(l.q)] += -w * dth * (lam[0] * ptt[0] + lam[1] * ptt[1]) / r;
                    for k in 0..2 {
                        ga[c(l.lambda + 2 * li + k)] += -w * dth * tan[k];
                        gb[c(l.lambda + 2 * li + k)] += w * dth * lam[k] / norm;
                    }
                }
                let m = a / b;
                for j in 0..n {
                    grad[j] = (ga[j] - m * gb[j]) / b;
                }
                Ok((m, grad))
            }
        }
    }

    /// ∂m/∂p at fixed x for each of `params` (module docs); `nlp` = the NLP's derivatives
    /// for the same parameters (the objective's are taken from there).
    pub fn parameter_derivatives(
        &self,
        t: &Transcription<PedalingDae>,
        x: &[f64],
        params: &[ModelParameter],
        nlp: &[crate::transcription::NlpParameterDerivative],
    ) -> Result<Vec<f64>, String> {
        match self {
            Outcome::Objective => Ok(nlp.iter().map(|d| d.objective).collect()),
            Outcome::MetabolicPower => {
                let dae = &t.dae;
                let nv = t.n_vars;
                let n = Metabolic.dependencies(&dae.system, &dae.layout).len();
                let mut g = vec![0.0; n];
                let mut d = vec![0.0; params.len()];
                for pt in 0..t.n_points {
                    let xp = &x[pt * nv..(pt + 1) * nv];
                    let ps = crate::point::point_state(&dae.system, &dae.layout, xp);
                    for (k, &p) in params.iter().enumerate() {
                        let v = Metabolic
                            .parameter_derivative(&ps, p, &mut g)
                            .ok_or("the metabolic rate has no parameter derivative")?;
                        d[k] += t.weights[pt] / t.duration * v;
                    }
                }
                Ok(d)
            }
            Outcome::ForceEffectiveness(_) => Ok(vec![0.0; params.len()]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::criteria::CriterionConfig;
    use crate::model::Model;
    use crate::solve::{GuessSource, MeshGuess, SolveSettings, build_nlp};
    use crate::transcription::{Dae, Scheme};

    fn transcription(model: &Model, guess: GuessSource) -> (Transcription<PedalingDae>, Vec<f64>) {
        let sys = crate::system::System::new(model.clone());
        let reference = crate::outputs::load_reference(None, sys.model.crank_length).unwrap();
        let settings = SolveSettings {
            criterion: CriterionConfig::preset("ENERGY", None).unwrap(),
            intervals: 3,
            scheme: Scheme::HermiteSimpson,
            guess,
            ipopt: Default::default(),
            mesh_sequence: Vec::new(),
        };
        let (nlp, _) = build_nlp(&sys, &settings, &reference).unwrap();
        let x = nlp.initial.clone();
        (nlp.transcription, x)
    }

    /// Every outcome's gradient and parameter derivative against central differences (of
    /// the outcome at moved variables, and of the outcome of the changed model's
    /// transcription at the same variables), at the default guess of a 3-interval NLP.
    #[test]
    fn gradients_and_parameter_derivatives_match_central_differences() {
        let model = Model::load(&crate::paths::crate_root().join("models/standard.toml")).unwrap();
        let (mut t, x) = transcription(&model, GuessSource::Default);
        let params = ModelParameter::all(&model);
        let nlp = t.parameter_derivatives(&x, true, &params).unwrap();
        let points = t.point_vectors(&x);
        for o in Outcome::ALL {
            let (_, grad) = o.evaluate(&mut t, &x).unwrap();
            let scale = grad.iter().fold(0.0f64, |a, g| a.max(g.abs()));
            for j in 0..x.len() {
                let h = 1e-6 * t.dae.variable_scale(j % t.n_vars);
                let mut xp = x.clone();
                xp[j] += h;
                let mut xm = x.clone();
                xm[j] -= h;
                let fd = (o.evaluate(&mut t, &xp).unwrap().0 - o.evaluate(&mut t, &xm).unwrap().0)
                    / (2.0 * h);
                assert!(
                    (fd - grad[j]).abs() <= 1e-6 * (scale + fd.abs()),
                    "{} / {}: analytic {:e}, fd {fd:e}",
                    o.name(),
                    t.variable_name(j),
                    grad[j]
                );
            }
            let partials = o.parameter_derivatives(&t, &x, &params, &nlp).unwrap();
            let (m0, _) = o.evaluate(&mut t, &x).unwrap();
            for (k, p) in params.iter().enumerate() {
                let v = p.value(&model);
                let h = 1e-5 * v;
                let at = |value: f64| {
                    let changed = p.with_value(&model, value).unwrap();
                    let guess = GuessSource::Mesh(MeshGuess {
                        scheme: Scheme::HermiteSimpson,
                        intervals: 3,
                        points: points.clone(),
                        multipliers: None,
                        warm: false,
                    });
                    let (mut tp, _) = transcription(&changed, guess);
                    o.evaluate(&mut tp, &x).unwrap().0
                };
                let fd = (at(v + h) - at(v - h)) / (2.0 * h);
                assert!(
                    (fd - partials[k]).abs() <= 1e-6 * (fd.abs() + m0.abs() / v),
                    "{} / {}: analytic {:e}, fd {fd:e}",
                    o.name(),
                    p.name(&model),
                    partials[k]
                );
            }
        }
    }
}
