//! Forward simulation: excitation time courses, an adaptive Dormand–Prince integrator and the
//! forward model in minimal coordinates. Never depends on the collocation layers.

pub mod excitation;
pub mod forward;
pub mod integrator;

pub use excitation::{Block, Excitation};
pub use forward::{
    ForwardError, ForwardModel, InitialState, Sample, SimulationOptions, SimulationResult, simulate,
};
pub use integrator::{IntegratorSettings, IntegratorStats};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::skeleton::dynamics::{inverse_dynamics, mechanical_energy};
    use crate::skeleton::kinematics::loop_closure;
    use crate::skeleton::{Leg, leg_angles};
    use crate::system::System;

    fn system() -> System {
        System::new(
            Model::from_toml_str(&crate::skeleton::tests::standard_model_text(), "standard")
                .unwrap(),
        )
    }

    fn free_state(sys: &System) -> InitialState {
        let n = 2 * sys.n_muscles();
        InitialState {
            crank_angle: 0.3,
            crank_speed: 8.0,
            foot_angle: [-0.4, -0.2],
            foot_speed: [2.0, -1.0],
            activation: vec![0.01; n],
            fibre_length: vec![1.0; n],
        }
    }

    /// Every muscle at its minimum excitation over a 0.75 s period (no blocks).
    fn resting_excitation() -> Excitation {
        Excitation::Blocks {
            period: 0.75,
            blocks: vec![
                Block {
                    onset_deg: 0.0,
                    offset_deg: 0.0,
                    magnitude: 0.0
                };
                18
            ],
            minimum: 0.01,
        }
    }

    /// Linear joint springs (stiffness [N m/rad], rest angle [rad] per joint: hip, knee, ankle)
    /// that hold an unforced leg in a pedaling posture.
    fn posture_springs() -> [(f64, f64); 3] {
        [
            (60.0, 60f64.to_radians()),
            (60.0, 70f64.to_radians()),
            (20.0, 0.0),
        ]
    }

    /// With muscles, passive moments and load off, total mechanical energy is conserved. Linear
    /// joint springs (conservative, included in the energy) keep the legs in a pedaling
    /// posture; without them the unforced leg straightens into the knee singularity.
    #[test]
    fn energy_is_conserved_without_forces() {
        let sys = system();
        let exc = resting_excitation();
        let tol = 1e-9;
        let springs = posture_springs();
        let opts = SimulationOptions {
            muscles: false,
            passive_moments: false,
            load: false,
            joint_springs: Some(springs),
            integrator: IntegratorSettings {
                rtol: tol,
                atol: tol,
                ..Default::default()
            },
            ..Default::default()
        };
        let r = simulate(&sys, &exc, &free_state(&sys), 2.0, opts).unwrap();
        let energy = |s: &Sample| {
            let (k, u) = mechanical_energy(&sys.skeleton, &s.q, &s.v);
            let mut spring = 0.0;
            for leg in Leg::BOTH {
                let beta = sys.skeleton.joint_angles(&leg_angles(&s.q, leg));
                for j in 0..3 {
                    spring += 0.5 * springs[j].0 * (beta[j] - springs[j].1).powi(2);
                }
            }
            k + u + spring
        };
        let e0 = energy(&r.samples[0]);
        let mut worst: f64 = 0.0;
        for s in &r.samples {
            worst = worst.max((energy(s) - e0).abs());
        }
        // The motion is far from trivial: the crank turns and the feet swing.
        assert!((r.samples.last().unwrap().q[0] - 0.3).abs() > 1.0);
        eprintln!("energy drift over 2 s: {worst:.3e} J of {e0:.3} J");
        assert!(worst < 1e-6 * e0.abs().max(1.0), "energy drift {worst:e} J");
        // Loop closure along the trajectory.
        for s in &r.samples {
            for leg in Leg::BOTH {
                let lc = loop_closure(&sys.skeleton, leg, &s.q, &s.v, &s.acc);
                for c in 0..2 {
                    assert!(
                        lc.position[c].abs() < 1e-9
                            && lc.velocity[c].abs() < 1e-9
                            && lc.acceleration[c].abs() < 1e-9
                    );
                }
            }
        }
    }

    /// Inverse dynamics of a simulated trajectory returns the joint moments that drove it.
    #[test]
    fn inverse_dynamics_recovers_driving_moments() {
        let sys = system();
        let exc = resting_excitation();
        let springs = posture_springs();
        let opts = SimulationOptions {
            muscles: false,
            joint_springs: Some(springs),
            ..Default::default()
        };
        let r = simulate(&sys, &exc, &free_state(&sys), 0.5, opts).unwrap();
        for s in &r.samples {
            for leg in Leg::BOTH {
                let l = leg as usize;
                let psi = leg_angles(&s.q, leg);
                let beta = sys.skeleton.joint_angles(&psi);
                let passive =
                    crate::skeleton::passive::passive_moments(&sys.model.passive, &beta).0;
                let driving =
                    [0, 1, 2].map(|j| passive[j] - springs[j].0 * (beta[j] - springs[j].1));
                let id = inverse_dynamics(
                    &sys.skeleton,
                    &psi,
                    &leg_angles(&s.v, leg),
                    &leg_angles(&s.acc, leg),
                    [s.lambda[2 * l], s.lambda[2 * l + 1]],
                );
                for j in 0..3 {
                    assert!((id[j] - driving[j]).abs() < 1e-8, "{id:?} vs {driving:?}");
                }
            }
        }
    }

    /// Activation dynamics are decoupled from the mechanics, so the simulated activations under
    /// blocks must match the scalar ODE integrated alone, segment by segment, far below the
    /// integrator's tolerance: within a segment the excitation the integrator sees is constant
    /// up to the segment's ends. (When its last stages saw the next block's value at the
    /// breakpoint, the steps before each switch were rejected until they were short enough
    /// to pass the error test, and GMAX's activation was off by 1.0e-6 here.)
    #[test]
    fn activations_under_blocks_match_the_scalar_ode() {
        use crate::muscle::activation::activation_rate;
        use integrator::Dopri5;
        let sys = system();
        let (on, off) = (30.0, 120.0);
        let exc = Excitation::Blocks {
            period: 0.75,
            blocks: vec![
                Block {
                    onset_deg: on,
                    offset_deg: off,
                    magnitude: 0.5
                };
                18
            ],
            minimum: 0.01,
        };
        let duration = 0.3;
        let run = simulate(
            &sys,
            &exc,
            &free_state(&sys),
            duration,
            SimulationOptions::default(),
        )
        .unwrap();
        let (t_on, t_off) = (0.75 * on / 360.0, 0.75 * off / 360.0);
        let settings = IntegratorSettings {
            rtol: 1e-12,
            atol: 1e-14,
            ..IntegratorSettings::default()
        };
        for m in [0, 5, 8] {
            let mp = &sys.model.muscles[m];
            let mut a = [0.01];
            let mut scalar = Dopri5::new(settings, 1);
            for (t0, t1, u) in [
                (0.0, t_on, 0.01),
                (t_on, t_off, 0.5),
                (t_off, duration, 0.01),
            ] {
                let mut rhs = |_: f64, y: &[f64], dy: &mut [f64]| -> Result<(), ()> {
                    dy[0] = activation_rate(u, y[0], mp.activation_time, mp.deactivation_time).0;
                    Ok(())
                };
                scalar.forget_last_derivative();
                scalar.integrate(&mut rhs, t0, t1, &mut a).unwrap();
            }
            let simulated = run.final_state.activation[m];
            assert!(
                (simulated - a[0]).abs() < 1e-9,
                "{}: simulated {simulated} vs {}",
                mp.name,
                a[0]
            );
        }
    }

    /// A pose the leg cannot reach is refused by name, at the start state and in the
    /// right-hand side (the integrator reports it with the time).
    #[test]
    fn unreachable_poses_are_named() {
        let sys = system();
        let exc = Excitation::Blocks {
            period: 0.75,
            blocks: vec![
                Block {
                    onset_deg: 0.0,
                    offset_deg: 90.0,
                    magnitude: 0.5
                };
                18
            ],
            minimum: 0.01,
        };
        let fm = ForwardModel::new(&sys, &exc, SimulationOptions::default());
        let (quarter, half) = (std::f64::consts::FRAC_PI_2, std::f64::consts::PI);
        let e = fm.start_state([quarter, quarter]).unwrap_err();
        assert_eq!(e, ForwardError::StartPoseOutOfReach);
        assert_eq!(e.to_string(), "start pose out of reach");
        let e = fm.start_state([half, half]).unwrap_err();
        assert_eq!(e.to_string(), "no isometric equilibrium for GAST_r");
        let mut start = free_state(&sys);
        start.crank_angle = 0.0;
        start.foot_angle[1] = quarter;
        let mut fm = ForwardModel::new(&sys, &exc, SimulationOptions::default());
        let x = fm.layout().pack(&start);
        let mut dx = vec![0.0; x.len()];
        let e = fm.derivative(0.0, &x, &mut dx).unwrap_err();
        assert!(
            matches!(e, ForwardError::PedalOutOfReach { leg: Leg::Left, .. }),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "the left leg cannot reach its pedal (crank angle 0.0 deg, foot angle 90.0 deg)"
        );
        let e = simulate(&sys, &exc, &start, 0.1, SimulationOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "integration failed: right-hand side failed at t = 0.000000 s: the left leg cannot \
             reach its pedal (crank angle 0.0 deg, foot angle 90.0 deg)"
        );
    }
}
