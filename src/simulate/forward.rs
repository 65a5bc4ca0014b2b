//! Forward simulation of the full model in minimal coordinates.
//!
//! Integrated state (length 6 + 4n for n muscles per leg):
//! `x = [θ, ψ3ᴿ, ψ3ᴸ, θ̇, ψ̇3ᴿ, ψ̇3ᴸ, a_0 … a_{2n−1}, l̃_0 … l̃_{2n−1}]`
//! (crank angle, foot angles, their rates, activations, normalised fibre lengths). At every
//! evaluation the thigh and shank angles follow from closed-form inverse kinematics and their
//! rates from the velocity-level loop closure, so the loop is closed to rounding error by
//! construction. Each muscle's fibre velocity solves its force equilibrium (unique root,
//! `muscle::contraction::solve_fibre_velocity`), the joint moments drive the skeleton through
//! `skeleton::dynamics::forward_dynamics`, and the accelerations of θ and the foot angles close
//! the ODE.

use super::excitation::Excitation;
use super::integrator::{Dopri5, IntegrationError, IntegratorSettings, IntegratorStats};
use crate::muscle::activation::activation_rate;
use crate::muscle::contraction::{isometric_fibre_length, solve_fibre_velocity};
use crate::skeleton::dynamics::forward_dynamics;
use crate::skeleton::kinematics::{dependent_velocities, leg_inverse_kinematics};
use crate::skeleton::{Leg, NC, NQ, leg_angles};
use crate::system::System;
use serde::{Deserialize, Serialize};

/// Which force elements act (all on by default; the energy-conservation test turns them off).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimulationOptions {
    pub muscles: bool,
    pub passive_moments: bool,
    pub load: bool,
    pub gravity: bool,
    /// Extra linear joint springs `(stiffness [N m/rad], rest angle [rad])` per joint (hip,
    /// knee, ankle) for verification runs: conservative, with potential ½ k (β − β0)².
    #[serde(default)]
    pub joint_springs: Option<[(f64, f64); 3]>,
    pub integrator: IntegratorSettings,
    /// Output samples per revolution (uniform in time).
    pub samples_per_revolution: usize,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            muscles: true,
            passive_moments: true,
            load: true,
            gravity: true,
            joint_springs: None,
            integrator: IntegratorSettings::default(),
            samples_per_revolution: 360,
        }
    }
}

/// The complete instantaneous state of the model: what every output is computed from, for
/// forward simulations and collocation solutions alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub time: f64,
    /// Generalised coordinates, velocities, accelerations (skeleton layout).
    pub q: [f64; NQ],
    pub v: [f64; NQ],
    pub acc: [f64; NQ],
    /// Force of each pedal on its foot (right x, y, left x, y) [N]; the pedal force is −λ.
    pub lambda: [f64; NC],
    pub excitation: Vec<f64>,
    pub activation: Vec<f64>,
    pub fibre_length: Vec<f64>,
    pub fibre_velocity: Vec<f64>,
}

/// Start state in minimal coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InitialState {
    pub crank_angle: f64,
    pub crank_speed: f64,
    /// Foot angles (right, left) [rad] and their rates.
    pub foot_angle: [f64; 2],
    pub foot_speed: [f64; 2],
    /// Per global muscle.
    pub activation: Vec<f64>,
    pub fibre_length: Vec<f64>,
}

/// Minimal-state layout helpers.
pub struct StateLayout {
    pub n_muscles_total: usize,
}

impl StateLayout {
    pub fn len(&self) -> usize {
        6 + 2 * self.n_muscles_total
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    pub fn activation(&self, i: usize) -> usize {
        6 + i
    }
    pub fn fibre_length(&self, i: usize) -> usize {
        6 + self.n_muscles_total + i
    }
    pub fn pack(&self, s: &InitialState) -> Vec<f64> {
        let mut x = vec![
            s.crank_angle,
            s.foot_angle[0],
            s.foot_angle[1],
            s.crank_speed,
            s.foot_speed[0],
            s.foot_speed[1],
        ];
        x.extend_from_slice(&s.activation);
        x.extend_from_slice(&s.fibre_length);
        x
    }
    pub fn unpack(&self, x: &[f64]) -> InitialState {
        let n = self.n_muscles_total;
        InitialState {
            crank_angle: x[0],
            crank_speed: x[3],
            foot_angle: [x[1], x[2]],
            foot_speed: [x[4], x[5]],
            activation: x[6..6 + n].to_vec(),
            fibre_length: x[6 + n..6 + 2 * n].to_vec(),
        }
    }
}

/// Result of a forward simulation.
#[derive(Debug, Clone)]
pub struct SimulationResult {
    /// Samples at uniform times over the whole run (first at t = 0, last at the end).
    pub samples: Vec<Sample>,
    /// Final integrated state.
    pub final_state: InitialState,
    pub stats: IntegratorStats,
    pub duration: f64,
}

/// Why the forward model cannot be evaluated at a state (the right-hand side of the ODE), or
/// cannot build its start state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ForwardError {
    /// Inverse kinematics has no solution: the leg cannot reach its pedal at this crank angle
    /// and foot angle (rad).
    #[error(
        "the {} leg cannot reach its pedal (crank angle {:.1} deg, foot angle {:.1} deg)",
        .leg.name(),
        .crank_angle.to_degrees(),
        .foot_angle.to_degrees()
    )]
    PedalOutOfReach {
        leg: Leg,
        crank_angle: f64,
        foot_angle: f64,
    },
    /// A muscle's force equilibrium has no fibre velocity (at this normalised fibre length).
    #[error("muscle {muscle} equilibrium has no solution (l = {fibre_length:.3} L_opt)")]
    NoMuscleEquilibrium { muscle: String, fibre_length: f64 },
    /// The equations of motion cannot be solved for the accelerations.
    #[error("singular equations of motion")]
    SingularEquationsOfMotion,
    /// The start pose (crank at TDC, the given foot angle) cannot be reached.
    #[error("start pose out of reach")]
    StartPoseOutOfReach,
    /// A muscle has no isometric fibre length at the start state.
    #[error("no isometric equilibrium for {muscle}")]
    NoIsometricEquilibrium { muscle: String },
}

/// Errors of a forward simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum SimulationError {
    InvalidInput(String),
    Integration(IntegrationError<ForwardError>),
}

impl std::fmt::Display for SimulationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimulationError::InvalidInput(m) => write!(f, "invalid simulation input: {m}"),
            SimulationError::Integration(e) => write!(f, "integration failed: {e}"),
        }
    }
}

impl std::error::Error for SimulationError {}

/// The forward model of a [`System`] under an [`Excitation`].
pub struct ForwardModel<'a> {
    pub system: &'a System,
    pub excitation: &'a Excitation,
    pub options: SimulationOptions,
    layout: StateLayout,
    /// Each muscle's last equilibrium solve: the guess for the next one.
    last_solve: Vec<EquilibriumPoint>,
    /// The segment between two excitation breakpoints that the integrator is stepping
    /// through, if any: the excitation is then its limit from inside the segment
    /// ([`Excitation::evaluate_within`]), else the right-continuous [`Excitation::evaluate`].
    segment: Option<(f64, f64)>,
    /// Each muscle's shortest fibre length ([`crate::model::MuscleParams::min_fibre_length`]),
    /// per-leg order.
    min_fibre_length: Vec<f64>,
    /// Buffers reused by every evaluation.
    scratch: Scratch,
}

/// A solved muscle equilibrium r(a, l̃, ṽ, L_MTU) = 0 and the slopes of its solution
/// ṽ(a, l̃, L_MTU) there (implicit function theorem: ∂ṽ/∂x = −(∂r/∂x)/(∂r/∂ṽ)), from which the
/// next solve starts at the first-order prediction: one Newton step fewer than starting from
/// the last velocity itself (measured on the block-excitation example: 2.9 → 2.0 residual
/// evaluations per solve).
#[derive(Debug, Clone, Copy, Default)]
struct EquilibriumPoint {
    /// (a, l̃, L_MTU).
    at: [f64; 3],
    velocity: f64,
    slope: [f64; 3],
}

impl EquilibriumPoint {
    fn new(at: [f64; 3], velocity: f64, d_residual: &[f64; 4]) -> Self {
        let dv = d_residual[2];
        EquilibriumPoint {
            at,
            velocity,
            slope: [
                -d_residual[0] / dv,
                -d_residual[1] / dv,
                -d_residual[3] / dv,
            ],
        }
    }

    /// The guess for the equilibrium at `at`: the first-order prediction if finite, else the
    /// last velocity.
    fn predict(&self, at: [f64; 3]) -> f64 {
        let mut v = self.velocity;
        for k in 0..3 {
            v += self.slope[k] * (at[k] - self.at[k]);
        }
        if v.is_finite() { v } else { self.velocity }
    }
}

/// Per-evaluation buffers of a [`ForwardModel`].
struct Scratch {
    /// Excitations and fibre velocities per global muscle.
    excitation: Vec<f64>,
    fibre_velocity: Vec<f64>,
    /// One leg's paths and tendon forces (per-leg order).
    paths: Vec<crate::model::PathValues>,
    forces: Vec<f64>,
}

impl<'a> ForwardModel<'a> {
    pub fn new(system: &'a System, excitation: &'a Excitation, options: SimulationOptions) -> Self {
        let n = 2 * system.n_muscles();
        ForwardModel {
            system,
            excitation,
            options,
            layout: StateLayout { n_muscles_total: n },
            last_solve: vec![EquilibriumPoint::default(); n],
            segment: None,
            min_fibre_length: system
                .model
                .muscles
                .iter()
                .map(|m| m.min_fibre_length())
                .collect(),
            scratch: Scratch {
                excitation: vec![0.0; n],
                fibre_velocity: vec![0.0; n],
                paths: Vec::with_capacity(n / 2),
                forces: vec![0.0; n / 2],
            },
        }
    }

    pub fn layout(&self) -> &StateLayout {
        &self.layout
    }

    /// Evaluate the excitation as the limit from inside `[lo, hi]` (a segment between two
    /// consecutive breakpoints), or right-continuously with `None`.
    pub fn set_segment(&mut self, segment: Option<(f64, f64)>) {
        self.segment = segment;
    }

    /// Reconstruct the complete state (and its derivative) from the minimal state.
    pub fn evaluate(
        &mut self,
        t: f64,
        x: &[f64],
        dx: Option<&mut [f64]>,
    ) -> Result<Sample, ForwardError> {
        let (q, v, acc, lambda) = self.compute(t, x)?;
        if let Some(dx) = dx {
            self.write_derivative(x, &acc, dx);
        }
        let nt = 2 * self.system.n_muscles();
        Ok(Sample {
            time: t,
            q,
            v,
            acc,
            lambda,
            excitation: self.scratch.excitation.clone(),
            activation: x[6..6 + nt].to_vec(),
            fibre_length: x[6 + nt..6 + 2 * nt].to_vec(),
            fibre_velocity: self.scratch.fibre_velocity.clone(),
        })
    }

    /// The right-hand side `dx = f(t, x)` of the ODE alone: the same arithmetic as
    /// [`ForwardModel::evaluate`] without building a [`Sample`] (the integrator's inner loop
    /// allocates nothing).
    pub fn derivative(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), ForwardError> {
        let (_, _, acc, _) = self.compute(t, x)?;
        self.write_derivative(x, &acc, dx);
        Ok(())
    }

    /// Everything [`ForwardModel::evaluate`] and [`ForwardModel::derivative`] share: the full
    /// coordinates and velocities, the excitations and fibre velocities (left in the scratch
    /// buffers), the accelerations and the pedal reactions.
    #[allow(clippy::type_complexity)]
    fn compute(
        &mut self,
        t: f64,
        x: &[f64],
    ) -> Result<([f64; NQ], [f64; NQ], [f64; NQ], [f64; NC]), ForwardError> {
        let sys = self.system;
        let sk = &sys.skeleton;
        let n = sys.n_muscles();
        let nt = 2 * n;
        let mut q = [0.0; NQ];
        let mut v = [0.0; NQ];
        q[0] = x[0];
        v[0] = x[3];
        for leg in Leg::BOTH {
            let l = leg as usize;
            let psi = leg_inverse_kinematics(sk, leg, x[0], x[1 + l]).ok_or_else(|| {
                ForwardError::PedalOutOfReach {
                    leg,
                    crank_angle: x[0],
                    foot_angle: x[1 + l],
                }
            })?;
            let dv = dependent_velocities(sk, leg, &psi, x[0], x[3], x[4 + l]);
            let i = leg.first_coordinate();
            q[i..i + 3].copy_from_slice(&psi);
            v[i] = dv[0];
            v[i + 1] = dv[1];
            v[i + 2] = x[4 + l];
        }
        let scratch = &mut self.scratch;
        match self.segment {
            Some((lo, hi)) => self
                .excitation
                .evaluate_within(t, lo, hi, &mut scratch.excitation),
            None => self.excitation.evaluate(t, &mut scratch.excitation),
        }
        let act = &x[6..6 + nt];
        let lce = &x[6 + nt..6 + 2 * nt];
        scratch.fibre_velocity.iter_mut().for_each(|w| *w = 0.0);
        let mut tau = [[0.0; 3]; 2];
        for leg in Leg::BOTH {
            let l = leg as usize;
            let beta = sk.joint_angles(&leg_angles(&q, leg));
            sys.paths_into(&beta, &mut scratch.paths);
            scratch.forces.iter_mut().for_each(|f| *f = 0.0);
            if self.options.muscles {
                for m in 0..n {
                    let id = sys.muscle_id(leg, m);
                    let at = [act[id], lce[id], scratch.paths[m].length];
                    let (vel, eval) = solve_fibre_velocity(
                        &sys.model.muscles[m],
                        at[0],
                        at[1],
                        at[2],
                        self.last_solve[id].predict(at),
                    );
                    if !vel.is_finite() || eval.residual.abs() > 1e-8 {
                        return Err(ForwardError::NoMuscleEquilibrium {
                            muscle: sys.muscle_label(id),
                            fibre_length: lce[id],
                        });
                    }
                    self.last_solve[id] = EquilibriumPoint::new(at, vel, &eval.d_residual);
                    // The fibre stops at its shortest length (maximum pennation): held there
                    // while the equilibrium would shorten it further. The tendon force depends
                    // on the lengths alone, so it is unchanged; the stop takes up the difference
                    // between it and the fibre's force.
                    let vel = if lce[id] <= self.min_fibre_length[m] {
                        vel.max(0.0)
                    } else {
                        vel
                    };
                    scratch.fibre_velocity[id] = vel;
                    scratch.forces[m] = eval.tendon_force;
                }
            }
            tau[l] = sys
                .joint_moments(
                    &beta,
                    &scratch.paths,
                    &scratch.forces,
                    self.options.passive_moments,
                )
                .net;
            if let Some(springs) = self.options.joint_springs {
                for j in 0..3 {
                    tau[l][j] -= springs[j].0 * (beta[j] - springs[j].1);
                }
            }
        }
        let sk_eff = if self.options.gravity {
            std::borrow::Cow::Borrowed(sk)
        } else {
            let mut s = sk.clone();
            s.gravity = 0.0;
            std::borrow::Cow::Owned(s)
        };
        let load = if self.options.load {
            sys.model.load
        } else {
            crate::model::LoadLaw::Constant(0.0)
        };
        let (acc, lambda) = forward_dynamics(&sk_eff, &load, &q, &v, &tau)
            .ok_or(ForwardError::SingularEquationsOfMotion)?;
        Ok((q, v, acc, lambda))
    }

    /// `dx` from the computed accelerations and the excitations and fibre velocities in the
    /// scratch buffers.
    fn write_derivative(&self, x: &[f64], acc: &[f64; NQ], dx: &mut [f64]) {
        let sys = self.system;
        let n = sys.n_muscles();
        let nt = 2 * n;
        let act = &x[6..6 + nt];
        dx[0] = x[3];
        dx[1] = x[4];
        dx[2] = x[5];
        dx[3] = acc[0];
        dx[4] = acc[Leg::Right.first_coordinate() + 2];
        dx[5] = acc[Leg::Left.first_coordinate() + 2];
        for id in 0..nt {
            let mp = &sys.model.muscles[id % n];
            dx[6 + id] = if self.options.muscles {
                activation_rate(
                    self.scratch.excitation[id],
                    act[id],
                    mp.activation_time,
                    mp.deactivation_time,
                )
                .0
            } else {
                0.0
            };
            dx[6 + nt + id] = if self.options.muscles {
                self.scratch.fibre_velocity[id]
            } else {
                0.0
            };
        }
    }

    /// Default start state: crank at TDC at the task's mean speed, feet at the given angles
    /// (rates zero), activations at the excitation's value at t = 0, and fibres in isometric
    /// equilibrium at those activations.
    pub fn start_state(&self, foot_angle: [f64; 2]) -> Result<InitialState, ForwardError> {
        let sys = self.system;
        let sk = &sys.skeleton;
        let n = sys.n_muscles();
        let mut u = vec![0.0; 2 * n];
        self.excitation.evaluate(0.0, &mut u);
        let mut lce = vec![1.0; 2 * n];
        for leg in Leg::BOTH {
            let psi = leg_inverse_kinematics(sk, leg, 0.0, foot_angle[leg as usize])
                .ok_or(ForwardError::StartPoseOutOfReach)?;
            let beta = sk.joint_angles(&psi);
            for m in 0..n {
                let id = sys.muscle_id(leg, m);
                let len = sys.model.muscles[m].path.length(&beta);
                lce[id] =
                    isometric_fibre_length(&sys.model.muscles[m], u[id], len).ok_or_else(|| {
                        ForwardError::NoIsometricEquilibrium {
                            muscle: sys.muscle_label(id),
                        }
                    })?;
            }
        }
        Ok(InitialState {
            crank_angle: 0.0,
            crank_speed: sys.model.task.mean_crank_speed(),
            foot_angle,
            foot_speed: [0.0; 2],
            activation: u,
            fibre_length: lce,
        })
    }
}

/// Simulate `duration` seconds from `initial`, sampling `samples_per_revolution` times per
/// revolution of the task period (by the integrator's dense output; the last sample is the
/// final state). The integrator stops at every excitation breakpoint.
pub fn simulate(
    system: &System,
    excitation: &Excitation,
    initial: &InitialState,
    duration: f64,
    options: SimulationOptions,
) -> Result<SimulationResult, SimulationError> {
    let n = 2 * system.n_muscles();
    if initial.activation.len() != n || initial.fibre_length.len() != n {
        return Err(SimulationError::InvalidInput(format!(
            "initial state must give {n} activations and fibre lengths"
        )));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(SimulationError::InvalidInput(format!(
            "duration must be positive (got {duration})"
        )));
    }
    let mut fm = ForwardModel::new(system, excitation, options);
    let layout = StateLayout { n_muscles_total: n };
    let mut x = layout.pack(initial);
    if let Some(bad) = x.iter().position(|v| !v.is_finite()) {
        return Err(SimulationError::InvalidInput(format!(
            "initial state component {bad} is not finite"
        )));
    }
    let period = system.model.task.period();
    let dt = period / options.samples_per_revolution as f64;
    let n_samples = (duration / dt).round() as usize;
    let mut integ = Dopri5::new(options.integrator, x.len());
    let mut stats = IntegratorStats::default();
    let mut samples = Vec::with_capacity(n_samples + 1);
    samples.push(
        fm.evaluate(0.0, &x, None).map_err(|error| {
            SimulationError::Integration(IntegrationError::Rhs { t: 0.0, error })
        })?,
    );
    let times: Vec<f64> = (1..=n_samples)
        .map(|k| {
            if k == n_samples {
                duration
            } else {
                k as f64 * dt
            }
        })
        .collect();
    // The integrator stops at every excitation breakpoint (never stepping across a jump) and
    // at the end; the samples in between come from its dense output.
    let mut stops = excitation.breakpoints(0.0, duration);
    stops.push(duration);
    let mut t = 0.0;
    let mut next = 0;
    let mut states = Vec::new();
    for &ts in &stops {
        let end = next + times[next..].iter().take_while(|&&to| to <= ts).count();
        states.clear();
        // Within the segment the excitation is smooth up to its ends; across a jump the last
        // derivative of the previous segment is not the first of this one.
        fm.set_segment(Some((t, ts)));
        if !excitation.is_continuous() {
            integ.forget_last_derivative();
        }
        let mut rhs = |tt: f64, y: &[f64], dy: &mut [f64]| fm.derivative(tt, y, dy);
        let s = integ
            .integrate_dense(&mut rhs, t, ts, &mut x, &times[next..end], &mut states)
            .map_err(SimulationError::Integration)?;
        stats.merge(&s);
        t = ts;
        // Samples report the excitation as defined (right-continuous: a block is on from its
        // onset); it enters no state they are computed from.
        fm.set_segment(None);
        for (&to, xs) in times[next..end].iter().zip(&states) {
            samples.push(fm.evaluate(to, xs, None).map_err(|error| {
                SimulationError::Integration(IntegrationError::Rhs { t: to, error })
            })?);
        }
        next = end;
    }
    Ok(SimulationResult {
        samples,
        final_state: layout.unpack(&x),
        stats,
        duration,
    })
}

#[cfg(test)]
mod tests {
    use super::EquilibriumPoint;
    use crate::muscle::contraction::solve_fibre_velocity;
    use crate::muscle::tests::test_muscle;

    /// The first-order prediction of the next equilibrium is second-order accurate: halving the
    /// change of (a, l̃, L_MTU) quarters its error, and it is several times closer than the last
    /// velocity itself (a slope of the wrong sign or size fails both).
    #[test]
    fn predicted_fibre_velocity_is_second_order() {
        let m = test_muscle(0.2);
        let at = [0.3, 0.95, 0.44];
        let (v0, eval) = solve_fibre_velocity(&m, at[0], at[1], at[2], 0.0);
        let last = EquilibriumPoint::new(at, v0, &eval.d_residual);
        let error = |scale: f64| {
            let to = [
                at[0] + 0.02 * scale,
                at[1] - 0.01 * scale,
                at[2] + 0.0005 * scale,
            ];
            let (v, _) = solve_fibre_velocity(&m, to[0], to[1], to[2], v0);
            ((last.predict(to) - v).abs(), (v0 - v).abs())
        };
        let (e1, change1) = error(1.0);
        let (e2, _) = error(0.5);
        // (measured: 5.6e-3 against a change of 5.4e-2; a slope of the wrong sign gives about
        // twice the change)
        assert!(
            e1 < 0.25 * change1,
            "prediction error {e1:.3e} vs change {change1:.3e}"
        );
        let ratio = e1 / e2;
        assert!(
            (3.0..5.0).contains(&ratio),
            "errors {e1:.3e}, {e2:.3e}: ratio {ratio:.2}"
        );
    }
}
