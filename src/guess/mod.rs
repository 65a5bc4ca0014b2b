//! Initial guesses for the collocation problem.
//!
//! The default guess (SPEC §9): the crank turns at constant speed, each foot follows the
//! reference pedal-angle profile at its own crank angle (foot angle = −(pedal angle + 13°)),
//! the pedals carry the reference pedal forces scaled so that the mean crank torque drives the
//! target power, the joint moments follow by inverse dynamics, and muscle activations come
//! from a static optimisation at every point: the convex QP
//! `min Σ a_m² + w Σ s_j²  s.t.  Σ_m r_mj F_max,m f_L f_V a_m + s_j = τ_j − M_pass,j − Σ_m r_mj F_PE,m,
//! u_min ≤ a ≤ 1`, with rigid-tendon fibre kinematics (l̃ = (L_MTU − L_slack)/L_opt) and
//! slack "reserve" moments s_j (weight w) so it is always feasible; solved with Clarabel.
//! Fibre lengths then solve each muscle's equilibrium with its compliant tendon, fibre
//! velocities and activation rates follow by periodic central differences, and excitations
//! invert the activation dynamics.

use crate::muscle::activation::excitation_for_rate;
use crate::muscle::contraction;
use crate::muscle::curves::{ElasticElement, ForceLength, ForceVelocity, LongFibreFactor};
use crate::point::PointLayout;
use crate::reference::{Channel, ReferenceSet};
use crate::skeleton::dynamics::inverse_dynamics;
use crate::skeleton::kinematics::{
    dependent_velocities, leg_inverse_kinematics, loop_closure, rot_d,
};
use crate::skeleton::{Leg, NQ, leg_angles};
use crate::system::System;

/// Why a default guess (or one of its steps) cannot be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GuessError {
    /// The reference foot angle puts the foot out of reach at this (own) crank angle (rad).
    #[error(
        "the reference pedal angle puts the {} foot out of reach at crank angle {:.1} deg",
        .leg.name(),
        .crank_angle.to_degrees()
    )]
    FootOutOfReach { leg: Leg, crank_angle: f64 },
    /// Inputs of the static optimisation that are not finite: the muscles whose forces or
    /// moment arms are not (empty if all are), the joint moments and the passive moments.
    #[error(
        "static optimisation inputs not finite (muscles: {}; joint moments τ = {tau:?}, passive {passive:?})",
        muscle_list(.muscles)
    )]
    NonFiniteInputs {
        muscles: Vec<String>,
        tau: [f64; 3],
        passive: [f64; 3],
    },
    /// Clarabel refused the settings.
    #[error("{0:?}")]
    QpSettings(clarabel::solver::DefaultSettingsBuilderError),
    /// Clarabel refused the QP.
    #[error("static optimisation setup: {0:?}")]
    QpSetup(clarabel::solver::SolverError),
    /// The QP ended without a solution; `moments` are the hip, knee and ankle moments the
    /// muscles had to meet after the passive and muscle-passive parts [N m].
    #[error(
        "static optimisation QP did not solve: {status:?} (hip, knee, ankle moments to meet after passive and muscle-passive parts: {:.1}, {:.1}, {:.1} N m)",
        .moments[0],
        .moments[1],
        .moments[2]
    )]
    QpNotSolved {
        status: clarabel::solver::SolverStatus,
        moments: [f64; 3],
    },
    /// The static optimisation failed at one point of the default guess (joint angles in rad).
    #[error(
        "default guess, point {point} (t = {time:.4} s), {leg:?} leg at hip {:.0}°, knee {:.0}°, ankle {:.0}°: {source}",
        .joint_angles[0].to_degrees(),
        .joint_angles[1].to_degrees(),
        .joint_angles[2].to_degrees()
    )]
    AtPoint {
        point: usize,
        time: f64,
        leg: Leg,
        joint_angles: [f64; 3],
        source: Box<GuessError>,
    },
}

fn muscle_list(muscles: &[String]) -> String {
    if muscles.is_empty() {
        "all finite".to_string()
    } else {
        muscles.join(", ")
    }
}

/// Weight of the reserve moments in the static optimisation (per (N m)², relative to a² terms).
pub const RESERVE_WEIGHT: f64 = 1e-2;

/// Harmonics of the Fourier fit of the reference foot angle used for kinematics.
pub const FOOT_ANGLE_HARMONICS: usize = 12;

/// The reference foot-angle profile (pedal angle + 13°) as a 12-harmonic least-squares Fourier
/// series: smooth to differentiate twice. The raw data are not altered; the spline through every
/// sample would turn the 0/360° sample, which lies ≈ 0.15° off its neighbours' trend, into foot
/// accelerations of ±1300 rad/s² (measured), which inverse dynamics would turn into hip moments
/// of ±480 N m.
pub struct FootProfile(pub crate::reference::fourier::FourierSeries);

impl FootProfile {
    pub fn from_reference(reference: &ReferenceSet) -> FootProfile {
        let samples = reference
            .channel(Channel::FootAngle)
            .mean_spline()
            .samples()
            .to_vec();
        FootProfile(crate::reference::fourier::FourierSeries::fit(
            &samples,
            FOOT_ANGLE_HARMONICS,
        ))
    }
}

/// Kinematics and kinetics of the default guess at time t.
#[derive(Debug, Clone)]
pub struct GuessPoint {
    pub q: [f64; NQ],
    pub v: [f64; NQ],
    pub acc: [f64; NQ],
    pub lambda: [f64; 4],
    pub tau: [f64; 6],
    pub activation: Vec<f64>,
    /// Largest reserve moment needed at this point [N m].
    pub reserve: f64,
}

/// Reference-driven kinematics and kinetics at time `t` (constant crank speed).
pub fn reference_point(
    sys: &System,
    reference: &ReferenceSet,
    foot_profile: &FootProfile,
    t: f64,
    force_scale: f64,
) -> Result<GuessPoint, GuessError> {
    let sk = &sys.skeleton;
    let w = sys.model.task.mean_crank_speed();
    let th = w * t;
    let mut q = [0.0; NQ];
    let mut v = [0.0; NQ];
    let mut acc = [0.0; NQ];
    q[0] = th;
    v[0] = w;
    let fx = reference.channel(Channel::PedalForceX);
    let fy = reference.channel(Channel::PedalForceY);
    let mut lambda = [0.0; 4];
    let deg = std::f64::consts::PI / 180.0;
    for leg in Leg::BOTH {
        let l = leg as usize;
        let own = leg.own_crank_angle(th);
        let (fa, fa1, fa2) = foot_profile.0.eval(own);
        let psi3 = -fa * deg;
        let dpsi3 = -fa1 * deg * w;
        let ddpsi3 = -fa2 * deg * w * w;
        let psi = leg_inverse_kinematics(sk, leg, th, psi3).ok_or(GuessError::FootOutOfReach {
            leg,
            crank_angle: own,
        })?;
        let dv = dependent_velocities(sk, leg, &psi, th, w, dpsi3);
        let i0 = leg.first_coordinate();
        q[i0..i0 + 3].copy_from_slice(&psi);
        v[i0] = dv[0];
        v[i0 + 1] = dv[1];
        v[i0 + 2] = dpsi3;
        acc[i0 + 2] = ddpsi3;
        // Dependent accelerations from the acceleration-level loop closure (linear in them).
        let lc = loop_closure(sk, leg, &q, &v, &acc);
        let c1 = rot_d(psi[0], sk.segment[0]);
        let c2 = rot_d(psi[1], sk.segment[1]);
        let det = c1[0] * c2[1] - c2[0] * c1[1];
        let rhs = [-lc.acceleration[0], -lc.acceleration[1]];
        acc[i0] = (rhs[0] * c2[1] - c2[0] * rhs[1]) / det;
        acc[i0 + 1] = (c1[0] * rhs[1] - rhs[0] * c1[1]) / det;
        lambda[2 * l] = -force_scale * fx.mean(own).value;
        lambda[2 * l + 1] = -force_scale * fy.mean(own).value;
    }
    let mut tau = [0.0; 6];
    for leg in Leg::BOTH {
        let l = leg as usize;
        let t3 = inverse_dynamics(
            sk,
            &leg_angles(&q, leg),
            &leg_angles(&v, leg),
            &leg_angles(&acc, leg),
            [lambda[2 * l], lambda[2 * l + 1]],
        );
        tau[3 * l..3 * l + 3].copy_from_slice(&t3);
    }
    Ok(GuessPoint {
        q,
        v,
        acc,
        lambda,
        tau,
        activation: Vec::new(),
        reserve: 0.0,
    })
}

/// Scale of the reference pedal forces that makes their mean crank torque (both legs) drive
/// the target power at the target cadence.
pub fn reference_force_scale(sys: &System, reference: &ReferenceSet) -> f64 {
    let torque = reference.channel(Channel::CrankTorque).mean_spline().mean();
    let needed = sys.model.task.power_w / sys.model.task.mean_crank_speed();
    // crank_torque channel uses the reference set's crank length; rescale to the model's.
    let ratio = sys.model.crank_length / reference.crank_length();
    needed / (2.0 * torque * ratio)
}

/// Static optimisation of one leg's activations at one instant (rigid tendon), Clarabel QP.
/// Returns (activations, largest reserve moment).
pub fn static_optimisation(
    sys: &System,
    beta: &[f64; 3],
    dbeta: &[f64; 3],
    tau: &[f64; 3],
) -> Result<(Vec<f64>, f64), GuessError> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
    };
    let n = sys.n_muscles();
    let paths = sys.paths(beta);
    let passive = crate::skeleton::passive::passive_moments(&sys.model.passive, beta).0;
    // Per muscle: active force per unit activation and passive force along the tendon.
    let mut fa = vec![0.0; n];
    let mut fp = vec![0.0; n];
    for m in 0..n {
        let mp = &sys.model.muscles[m];
        let l_norm = ((paths[m].length - mp.tendon_slack_length) / mp.optimal_length).max(0.3);
        let ldot: f64 = (0..3).map(|j| -paths[m].moment_arm[j] * dbeta[j]).sum();
        let v_norm = ldot / mp.optimal_length;
        let (fiso, _) = ForceLength::of(mp).eval1(l_norm);
        let (h, _) = LongFibreFactor::of(mp).eval1(l_norm);
        let fv = ForceVelocity::of(mp).eval1(v_norm, fiso, mp.arel * h);
        fa[m] = mp.max_force * fv.f.max(0.0);
        fp[m] = mp.max_force * ElasticElement::parallel(mp).eval1(l_norm).0;
    }
    // Inputs the QP cannot use, by muscle (a broken path polynomial or muscle parameters).
    let bad: Vec<String> = (0..n)
        .filter(|&m| {
            !(fa[m].is_finite()
                && fp[m].is_finite()
                && paths[m].moment_arm.iter().all(|r| r.is_finite()))
        })
        .map(|m| sys.model.muscles[m].name.clone())
        .collect();
    if !bad.is_empty() || !tau.iter().chain(&passive).all(|v| v.is_finite()) {
        return Err(GuessError::NonFiniteInputs {
            muscles: bad,
            tau: *tau,
            passive,
        });
    }
    let nx = n + 3;
    // Equality rows (3): Σ r F_a a + s = τ − M_pass − Σ r F_p.
    let mut dense_a = vec![vec![0.0; nx]; 3 + 2 * n];
    let mut b = vec![0.0; 3 + 2 * n];
    for j in 0..3 {
        for m in 0..n {
            dense_a[j][m] = paths[m].moment_arm[j] * fa[m];
        }
        dense_a[j][n + j] = 1.0;
        b[j] = tau[j] - passive[j] - (0..n).map(|m| paths[m].moment_arm[j] * fp[m]).sum::<f64>();
    }
    // a ≤ 1 and −a ≤ −u_min.
    for m in 0..n {
        dense_a[3 + m][m] = 1.0;
        b[3 + m] = 1.0;
        dense_a[3 + n + m][m] = -1.0;
        b[3 + n + m] = -sys.model.muscles[m].min_excitation;
    }
    let p_diag: Vec<f64> = (0..nx)
        .map(|i| if i < n { 2.0 } else { 2.0 * RESERVE_WEIGHT })
        .collect();
    let p = CscMatrix::new(nx, nx, (0..=nx).collect(), (0..nx).collect(), p_diag);
    let a_mat = {
        let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
        for c in 0..nx {
            for (r, row) in dense_a.iter().enumerate() {
                if row[c] != 0.0 {
                    rowval.push(r);
                    nzval.push(row[c]);
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(3 + 2 * n, nx, colptr, rowval, nzval)
    };
    let qv = vec![0.0; nx];
    let cones = [ZeroConeT(3), NonnegativeConeT(2 * n)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(GuessError::QpSettings)?;
    let mut solver =
        DefaultSolver::new(&p, &qv, &a_mat, &b, &cones, settings).map_err(GuessError::QpSetup)?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        s => {
            return Err(GuessError::QpNotSolved {
                status: s,
                moments: [b[0], b[1], b[2]],
            });
        }
    }
    let x = &solver.solution.x;
    let acts = (0..n)
        .map(|m| x[m].clamp(sys.model.muscles[m].min_excitation, 1.0))
        .collect();
    let reserve = (0..3).map(|j| x[n + j].abs()).fold(0.0, f64::max);
    Ok((acts, reserve))
}

/// Fill a point-variable vector for the pedaling DAE from reference-driven points at the given
/// times (one period, uniform spacing, periodic) — the default initial guess.
pub fn default_guess(
    sys: &System,
    reference: &ReferenceSet,
    times: &[f64],
    period: f64,
) -> Result<(Vec<Vec<f64>>, GuessReport), GuessError> {
    let n = sys.n_muscles();
    let nt = 2 * n;
    let layout = PointLayout::new(nt);
    let scale = reference_force_scale(sys, reference);
    let mut points = Vec::with_capacity(times.len());
    let mut worst_reserve: f64 = 0.0;
    let profile = FootProfile::from_reference(reference);
    for (p, &t) in times.iter().enumerate() {
        let mut gp = reference_point(sys, reference, &profile, t, scale)?;
        let mut acts = vec![0.0; nt];
        for leg in Leg::BOTH {
            let l = leg as usize;
            let beta = sys.skeleton.joint_angles(&leg_angles(&gp.q, leg));
            let dbeta = crate::skeleton::Skeleton::joint_velocities(&leg_angles(&gp.v, leg));
            let (a, reserve) = static_optimisation(
                sys,
                &beta,
                &dbeta,
                &[gp.tau[3 * l], gp.tau[3 * l + 1], gp.tau[3 * l + 2]],
            )
            .map_err(|e| GuessError::AtPoint {
                point: p,
                time: t,
                leg,
                joint_angles: beta,
                source: Box::new(e),
            })?;
            worst_reserve = worst_reserve.max(reserve);
            acts[l * n..(l + 1) * n].copy_from_slice(&a);
        }
        gp.activation = acts;
        points.push(gp);
    }
    // Fibre lengths from the compliant-tendon equilibrium at a rigid-tendon fibre velocity.
    let np = points.len();
    let mut x = vec![vec![0.0; layout.n_vars]; np];
    for (p, gp) in points.iter().enumerate() {
        let xp = &mut x[p];
        xp[layout.q..layout.q + 7].copy_from_slice(&gp.q);
        xp[layout.v..layout.v + 7].copy_from_slice(&gp.v);
        xp[layout.acc..layout.acc + 7].copy_from_slice(&gp.acc);
        xp[layout.lambda..layout.lambda + 4].copy_from_slice(&gp.lambda);
        xp[layout.tau..layout.tau + 6].copy_from_slice(&gp.tau);
        for leg in Leg::BOTH {
            let beta = sys.skeleton.joint_angles(&leg_angles(&gp.q, leg));
            let paths = sys.paths(&beta);
            for m in 0..n {
                let id = sys.muscle_id(leg, m);
                let a = gp.activation[id];
                xp[layout.activation + id] = a;
                let mp = &sys.model.muscles[m];
                let l = contraction::isometric_fibre_length(mp, a, paths[m].length).unwrap_or(
                    ((paths[m].length - mp.tendon_slack_length) / mp.optimal_length)
                        .clamp(0.3, 2.0),
                );
                xp[layout.fibre_length + id] = l;
            }
        }
    }
    // Fibre velocities and activation rates by periodic central differences.
    let dt = period / np as f64;
    for p in 0..np {
        let (prev, next) = ((p + np - 1) % np, (p + 1) % np);
        for id in 0..nt {
            let dl = (x[next][layout.fibre_length + id] - x[prev][layout.fibre_length + id])
                / (2.0 * dt);
            x[p][layout.fibre_velocity + id] = dl;
            let da =
                (x[next][layout.activation + id] - x[prev][layout.activation + id]) / (2.0 * dt);
            let a = x[p][layout.activation + id];
            let mp = &sys.model.muscles[id % n];
            let u = excitation_for_rate(da, a, mp.activation_time, mp.deactivation_time)
                .unwrap_or(a)
                .clamp(mp.min_excitation, 1.0);
            x[p][layout.excitation + id] = u;
        }
    }
    Ok((
        x,
        GuessReport {
            force_scale: scale,
            worst_reserve_moment: worst_reserve,
        },
    ))
}

/// Facts about a default guess, for the solve log.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GuessReport {
    /// Factor applied to the reference pedal forces.
    pub force_scale: f64,
    /// Largest reserve moment the static optimisation needed [N m] (0 = muscles sufficed).
    pub worst_reserve_moment: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A leg too short for the reference pedal angle is refused by name, and the default
    /// guess passes the refusal on unchanged.
    #[test]
    fn a_leg_that_cannot_follow_the_reference_is_named() {
        let text = crate::skeleton::tests::standard_model_text();
        let mut sys = System::new(crate::model::Model::from_toml_str(&text, "standard").unwrap());
        // Shorter than a model file may say (the model check would refuse it).
        sys.skeleton.segment[0] = sys.skeleton.segment[0].map(|c| 0.5 * c);
        let reference = crate::outputs::load_reference(None, sys.model.crank_length).unwrap();
        let profile = FootProfile::from_reference(&reference);
        let e = reference_point(&sys, &reference, &profile, 0.0, 1.0).unwrap_err();
        assert!(
            matches!(e, GuessError::FootOutOfReach { leg: Leg::Left, .. }),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "the reference pedal angle puts the left foot out of reach at crank angle 180.0 deg"
        );
        let period = sys.model.task.period();
        let whole = default_guess(&sys, &reference, &[0.0], period).unwrap_err();
        assert_eq!(whole.to_string(), e.to_string());
    }
}
