//! The shooting objective (seed eq. 6.1): simulate, then score the last revolution.

use super::config::ShootingConfig;
use super::params::BlockParameters;
use crate::annealing::Bounds;
use crate::criteria::builtin::PassiveMoments;
use crate::criteria::config::PASSIVE_REFERENCE_MOMENT;
use crate::criteria::{Criterion, CriterionConfig, WeightedTerm};
use crate::point::PointLayout;
use crate::reference::{Channel, ReferenceSet};
use crate::simulate::{
    Excitation, ForwardModel, IntegratorSettings, Sample, SimulationOptions, SimulationResult,
    simulate,
};
use crate::skeleton::{Leg, leg_angles};
use crate::system::System;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The dimensionless penalties of one revolution (unweighted).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Penalties {
    /// ((cadence − target)/target)².
    pub cadence: f64,
    /// (max(|P − target|/target − tolerance, 0) / tolerance)²: zero inside the ±tolerance
    /// band (±1 %), quadratic outside (C¹ at the band's edges), 1 at twice the tolerance.
    pub power: f64,
    /// (θ_end − TDC, wrapped into (−π, π], rad)² — θ_end the crank angle at the end of the
    /// scored revolution.
    pub final_crank_angle: f64,
    /// pen4, `(1/T) ∫ Σ_legs,joints (M_pass / 10 N m)² dt` (computed for every criterion;
    /// weighted only when the criterion has no passive term of its own).
    pub passive_moments: f64,
}

impl Penalties {
    /// The cadence, power and final-angle penalties for a task.
    pub fn of(
        task: &crate::model::Task,
        cadence_rpm: f64,
        power_w: f64,
        final_crank_angle: f64,
    ) -> Penalties {
        let c = (cadence_rpm - task.cadence_rpm) / task.cadence_rpm;
        let p = ((power_w - task.power_w).abs() / task.power_w - task.power_tolerance).max(0.0)
            / task.power_tolerance;
        let a = wrap_angle(final_crank_angle);
        Penalties {
            cadence: c * c,
            power: p * p,
            final_crank_angle: a * a,
            passive_moments: 0.0,
        }
    }
}

/// Wrap an angle into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}

/// One criterion term's value on a revolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TermScore {
    pub term: String,
    pub weight: f64,
    /// ∫ g dt over the revolution (trapezoid rule on the samples).
    pub value: f64,
    pub weighted: f64,
}

/// The score of one simulated revolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RevolutionScore {
    /// The criterion's value Σ weight·∫ g dt — the same quantity collocation minimises.
    pub criterion: f64,
    pub terms: Vec<TermScore>,
    pub cadence_rpm: f64,
    pub power_w: f64,
    /// Crank angle at the end of the revolution minus TDC, wrapped [deg].
    pub final_crank_angle_deg: f64,
    pub penalties: Penalties,
    /// Whether pen4 is part of the criterion (then γ5 is not applied).
    pub passive_in_criterion: bool,
    /// J = γ1·criterion + γ2·pen_cadence + γ3·pen_power + γ4·pen_angle (+ γ5·pen_passive).
    pub objective: f64,
}

/// Outcome of one shooting evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Scored(RevolutionScore),
    /// The simulation stopped at `time` [s]; the objective is the failure penalty.
    Failed {
        time: f64,
        message: String,
    },
}

/// One evaluation: its objective value (what the annealer minimises) and what produced it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub objective: f64,
    pub outcome: Outcome,
}

/// The point-variable vector (layout of [`PointLayout`]) of a simulated sample, with τ the net
/// joint moments (muscle + passive) the simulator applied.
pub fn point_vector(system: &System, layout: &PointLayout, s: &Sample) -> Vec<f64> {
    let n = system.n_muscles();
    let mut tau = [[0.0; 3]; 2];
    for leg in Leg::BOTH {
        let beta = system.skeleton.joint_angles(&leg_angles(&s.q, leg));
        let paths = system.paths(&beta);
        let forces: Vec<f64> = (0..n)
            .map(|m| {
                let id = system.muscle_id(leg, m);
                system
                    .contraction(
                        m,
                        s.activation[id],
                        s.fibre_length[id],
                        s.fibre_velocity[id],
                        paths[m].length,
                    )
                    .tendon_force
            })
            .collect();
        tau[leg as usize] = system.joint_moments(&beta, &paths, &forces, true).net;
    }
    layout.pack(s, &tau)
}

/// Trapezoidal time integrals of each term's integrand over the samples.
pub fn criterion_integrals(
    system: &System,
    terms: &[&dyn Criterion],
    samples: &[Sample],
) -> Vec<f64> {
    let layout = PointLayout::new(2 * system.n_muscles());
    let mut grads: Vec<Vec<f64>> = terms
        .iter()
        .map(|t| vec![0.0; t.dependencies(system, &layout).len()])
        .collect();
    let values: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| {
            let x = point_vector(system, &layout, s);
            let ps = crate::point::point_state(system, &layout, &x);
            terms
                .iter()
                .zip(grads.iter_mut())
                .map(|(t, g)| t.integrand(&ps, g))
                .collect()
        })
        .collect();
    (0..terms.len())
        .map(|k| {
            (1..samples.len())
                .map(|i| {
                    0.5 * (samples[i].time - samples[i - 1].time)
                        * (values[i][k] + values[i - 1][k])
                })
                .sum()
        })
        .collect()
}

/// Foot angles of the reference profile at crank angle 0 (right pedal at TDC, left at BDC):
/// the feet of the start state.
pub fn reference_start_feet(reference: &ReferenceSet) -> [f64; 2] {
    let foot = reference.channel(Channel::FootAngle);
    [
        -foot.mean(0.0).value.to_radians(),
        -foot.mean(PI).value.to_radians(),
    ]
}

/// Why a shooting problem cannot be built: its configuration or its criterion is invalid.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShootingProblemError {
    #[error(transparent)]
    Config(#[from] super::config::ShootingConfigError),
    #[error(transparent)]
    Criterion(#[from] crate::criteria::CriterionError),
}

/// Why a parameter vector does not simulate: its start state cannot be built, or the
/// simulation stops early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShootingSimulationError {
    #[error(transparent)]
    Start(crate::simulate::ForwardError),
    #[error(transparent)]
    Simulation(crate::simulate::forward::SimulationError),
}

impl ShootingSimulationError {
    /// Simulated time of the failure in seconds (0 for the start state and invalid input).
    pub fn time(&self) -> f64 {
        use crate::simulate::forward::SimulationError;
        use crate::simulate::integrator::IntegrationError;
        match self {
            ShootingSimulationError::Start(_) => 0.0,
            ShootingSimulationError::Simulation(e) => match e {
                SimulationError::Integration(ie) => match ie {
                    IntegrationError::Rhs { t, .. }
                    | IntegrationError::StepTooSmall { t, .. }
                    | IntegrationError::TooManySteps { t } => *t,
                },
                SimulationError::InvalidInput(_) => 0.0,
            },
        }
    }
}

/// A shooting problem: a system, a criterion and the shooting configuration.
///
/// Evaluation of a parameter vector x: the block excitation of x; the start state
/// ([`ForwardModel::start_state`]: crank at TDC at the target mean speed, feet at the
/// reference pedal angles with zero rates, activations at the excitation at t = 0, fibres in
/// isometric equilibrium); a forward simulation of `revolutions` task periods; and the score
/// of the last period ([`ShootingProblem::score`]). The evaluation is a pure function of x.
pub struct ShootingProblem {
    pub system: System,
    pub criterion: CriterionConfig,
    pub config: ShootingConfig,
    pub parameters: BlockParameters,
    terms: Vec<WeightedTerm>,
    passive: PassiveMoments,
    passive_in_criterion: bool,
    start_feet: [f64; 2],
}

impl ShootingProblem {
    pub fn new(
        system: System,
        criterion: CriterionConfig,
        reference: &ReferenceSet,
        config: ShootingConfig,
    ) -> Result<ShootingProblem, ShootingProblemError> {
        config.validate()?;
        let lookup = |name: &str| crate::criteria::tracked_channel(reference, name);
        let terms = criterion.build(Some(&lookup))?;
        let passive_in_criterion = criterion.terms.iter().any(|t| t.kind == "passive_moments");
        let parameters = BlockParameters::new(&system, config.left_leg);
        Ok(ShootingProblem {
            system,
            criterion,
            config,
            parameters,
            terms,
            passive: PassiveMoments {
                reference: PASSIVE_REFERENCE_MOMENT,
            },
            passive_in_criterion,
            start_feet: reference_start_feet(reference),
        })
    }

    /// The parameter bounds.
    pub fn bounds(&self) -> Bounds {
        self.parameters.bounds()
    }

    /// The excitation of a parameter vector.
    pub fn excitation(&self, x: &[f64]) -> Excitation {
        self.parameters.excitation(x)
    }

    /// Simulated time [s].
    pub fn duration(&self) -> f64 {
        self.config.revolutions as f64 * self.system.model.task.period()
    }

    /// Integrator settings of annealing evaluations (`rtol`, atol = rtol/100).
    pub fn annealing_integrator(&self) -> IntegratorSettings {
        IntegratorSettings {
            rtol: self.config.rtol,
            atol: self.config.rtol * 1e-2,
            ..Default::default()
        }
    }

    /// Simulate a parameter vector from the start state; the error says why the start state
    /// cannot be built or the simulation failed, and when
    /// ([`ShootingSimulationError::time`]).
    pub fn simulate(
        &self,
        x: &[f64],
        integrator: IntegratorSettings,
    ) -> Result<SimulationResult, ShootingSimulationError> {
        let exc = self.excitation(x);
        let opts = SimulationOptions {
            integrator,
            samples_per_revolution: self.config.samples_per_revolution,
            ..Default::default()
        };
        let start = ForwardModel::new(&self.system, &exc, opts)
            .start_state(self.start_feet)
            .map_err(ShootingSimulationError::Start)?;
        simulate(&self.system, &exc, &start, self.duration(), opts)
            .map_err(ShootingSimulationError::Simulation)
    }

    /// The samples of the last revolution of a simulation of this problem.
    pub fn last_revolution<'r>(&self, run: &'r SimulationResult) -> &'r [Sample] {
        let per = self.config.samples_per_revolution;
        let k = self.config.revolutions - 1;
        &run.samples[k * per..=((k + 1) * per).min(run.samples.len() - 1)]
    }

    /// Objective of a failed simulation.
    pub fn failure_value(&self, time: f64) -> f64 {
        let frac = (time / self.duration()).clamp(0.0, 1.0);
        self.config.failure_penalty * (2.0 - frac)
    }

    /// Evaluate with the annealing integrator settings.
    pub fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.evaluate_with(x, self.annealing_integrator()).0
    }

    /// Evaluate with given integrator settings; also returns the simulation when it ran.
    pub fn evaluate_with(
        &self,
        x: &[f64],
        integrator: IntegratorSettings,
    ) -> (Evaluation, Option<SimulationResult>) {
        match self.simulate(x, integrator) {
            Ok(run) => {
                let score = self.score(self.last_revolution(&run));
                if score.objective.is_finite() {
                    (
                        Evaluation {
                            objective: score.objective,
                            outcome: Outcome::Scored(score),
                        },
                        Some(run),
                    )
                } else {
                    let t = self.duration();
                    (
                        Evaluation {
                            objective: self.failure_value(t),
                            outcome: Outcome::Failed {
                                time: t,
                                message: "the score is not finite".into(),
                            },
                        },
                        Some(run),
                    )
                }
            }
            Err(e) => {
                let time = e.time();
                (
                    Evaluation {
                        objective: self.failure_value(time),
                        outcome: Outcome::Failed {
                            time,
                            message: e.to_string(),
                        },
                    },
                    None,
                )
            }
        }
    }

    /// The objective the annealer minimises (always finite).
    pub fn objective(&self, x: &[f64]) -> f64 {
        self.evaluate(x).objective
    }

    /// Score one revolution given by its samples (first and last one period apart): the
    /// criterion with the same term definitions as collocation, integrated by the trapezoid
    /// rule; mean cadence and ergometer power; the crank angle at its end relative to TDC; and
    /// the penalties and J. Used for annealing evaluations and, by `compare`, for any
    /// re-simulated solution.
    pub fn score(&self, samples: &[Sample]) -> RevolutionScore {
        let sys = &self.system;
        let task = &sys.model.task;
        let first = &samples[0];
        let last = &samples[samples.len() - 1];
        let duration = last.time - first.time;
        let mut terms: Vec<&dyn Criterion> = self.terms.iter().map(|t| t.term.as_ref()).collect();
        terms.push(&self.passive);
        let integrals = criterion_integrals(sys, &terms, samples);
        let term_scores: Vec<TermScore> = self
            .terms
            .iter()
            .zip(&integrals)
            .map(|(t, &v)| TermScore {
                term: t.term.name(),
                weight: t.weight,
                value: v,
                weighted: t.weight * v,
            })
            .collect();
        let criterion: f64 = term_scores.iter().map(|t| t.weighted).sum();
        let cadence_rpm = 60.0 * (last.q[0] - first.q[0]) / (2.0 * PI * duration);
        let power_w = (1..samples.len())
            .map(|i| {
                0.5 * (samples[i].time - samples[i - 1].time)
                    * (sys.model.load.power(samples[i].v[0]).0
                        + sys.model.load.power(samples[i - 1].v[0]).0)
            })
            .sum::<f64>()
            / duration;
        let mut penalties = Penalties::of(task, cadence_rpm, power_w, last.q[0]);
        penalties.passive_moments = integrals[integrals.len() - 1];
        let w = &self.config.weights;
        let mut objective = w.criterion * criterion
            + w.cadence * penalties.cadence
            + w.power * penalties.power
            + w.final_crank_angle * penalties.final_crank_angle;
        if !self.passive_in_criterion {
            objective += w.passive_moments * penalties.passive_moments;
        }
        RevolutionScore {
            criterion,
            terms: term_scores,
            cadence_rpm,
            power_w,
            final_crank_angle_deg: wrap_angle(last.q[0]).to_degrees(),
            penalties,
            passive_in_criterion: self.passive_in_criterion,
            objective,
        }
    }
}
