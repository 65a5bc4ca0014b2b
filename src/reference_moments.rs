//! Net joint moments of the reference data by inverse dynamics through the model (SPEC §7):
//! derived channels `hip_moment`, `knee_moment`, `ankle_moment`.
//!
//! Method, at each data angle θ_k = k° (k = 0…359) of a pedal's own crank angle:
//! - kinematics: the crank turns at the task's constant mean speed ω (80 rpm; the data's cadence
//!   is not stated — documented assumption), the foot follows the reference foot angle
//!   (pedal angle + 13°) as a 12-harmonic Fourier fit (`guess::FootProfile`, which explains why)
//!   with its analytic derivatives (ψ̇ = −φ' ω, ψ̈ = −φ'' ω²), thigh and
//!   shank angles from the closed-form leg inverse kinematics, their rates and accelerations from
//!   the velocity- and acceleration-level loop closure;
//! - kinetics: the measured mean pedal forces (raw, unscaled) act on the pedal; the pedal's
//!   reaction on the foot is −F; the net joint moments solve the leg's equations of motion
//!   (`skeleton::dynamics::inverse_dynamics`).
//! - SD: first-order propagation of the between-subject SDs of F_x, F_y and the pedal angle,
//!   assuming the three are uncorrelated (their correlation is not in the data):
//!   `SD_M = √((∂M/∂F_x SD_x)² + (∂M/∂F_y SD_y)² + (∂M/∂φ SD_φ)²)`. ∂M/∂F is exact (the moments
//!   are linear in the force); ∂M/∂φ is a central difference of the inverse dynamics in the
//!   pedal-angle offset (step 0.01°), data preprocessing only — never used by an optimiser.
//!
//! A layer above [`crate::reference`] (the data alone) and [`crate::guess`] (the reference
//! foot profile and kinematics used here), below `commands` (`pedalopt reference`)
//! and `studies`, which both use it.

use crate::reference::{Channel, ReferenceError, ReferenceSet, SampledChannel};
use crate::skeleton::Leg;
use crate::system::System;

/// The errors of deriving the reference joint moments.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceMomentsError {
    /// The reference kinematics could not be built at a data angle
    /// ([`crate::guess::reference_point`]; the error names the leg and the angle).
    #[error(transparent)]
    Kinematics(crate::guess::GuessError),
    /// The leg cannot reach the pedal with the foot angle shifted by `dphi_deg` (the SD's
    /// central difference) at crank angle `theta` [rad].
    #[error("out of reach")]
    OutOfReach { theta: f64, dphi_deg: f64 },
    /// The reference data could not be loaded or the derived channels added to them.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
}

/// Joint moments (hip, knee, ankle) of the right leg at its own crank angle `theta` for pedal
/// forces `f` (foot on pedal) and a pedal-angle offset `dphi_deg` added to the reference.
fn moments(
    sys: &System,
    reference: &ReferenceSet,
    profile: &crate::guess::FootProfile,
    theta: f64,
    f: [f64; 2],
    dphi_deg: f64,
) -> Result<[f64; 3], ReferenceMomentsError> {
    let gp = crate::guess::reference_point(
        sys,
        reference,
        profile,
        theta / sys.model.task.mean_crank_speed(),
        1.0,
    )
    .map_err(ReferenceMomentsError::Kinematics)?;
    let mut q = gp.q;
    let mut v = gp.v;
    let mut a = gp.acc;
    if dphi_deg != 0.0 {
        // Re-solve the kinematics with the shifted foot angle (same rates).
        let psi3 = q[3] - dphi_deg.to_radians();
        let psi = crate::skeleton::kinematics::leg_inverse_kinematics(
            &sys.skeleton,
            Leg::Right,
            theta,
            psi3,
        )
        .ok_or(ReferenceMomentsError::OutOfReach { theta, dphi_deg })?;
        q[1..4].copy_from_slice(&psi);
        let dv = crate::skeleton::kinematics::dependent_velocities(
            &sys.skeleton,
            Leg::Right,
            &psi,
            theta,
            v[0],
            v[3],
        );
        v[1] = dv[0];
        v[2] = dv[1];
        let lc = crate::skeleton::kinematics::loop_closure(&sys.skeleton, Leg::Right, &q, &v, &{
            let mut z = a;
            z[1] = 0.0;
            z[2] = 0.0;
            z
        });
        let c1 = crate::skeleton::kinematics::rot_d(psi[0], sys.skeleton.segment[0]);
        let c2 = crate::skeleton::kinematics::rot_d(psi[1], sys.skeleton.segment[1]);
        let det = c1[0] * c2[1] - c2[0] * c1[1];
        let rhs = [-lc.acceleration[0], -lc.acceleration[1]];
        a[1] = (rhs[0] * c2[1] - c2[0] * rhs[1]) / det;
        a[2] = (c1[0] * rhs[1] - rhs[0] * c1[1]) / det;
    }
    let l = |x: &[f64; 7]| [x[1], x[2], x[3]];
    Ok(crate::skeleton::dynamics::inverse_dynamics(
        &sys.skeleton,
        &l(&q),
        &l(&v),
        &l(&a),
        [-f[0], -f[1]],
    ))
}

/// The three derived joint-moment channels.
pub fn derived_joint_moments(
    sys: &System,
    reference: &ReferenceSet,
) -> Result<Vec<SampledChannel>, ReferenceMomentsError> {
    let fx = reference.channel(Channel::PedalForceX);
    let fy = reference.channel(Channel::PedalForceY);
    let pa = reference.channel(Channel::PedalAngle);
    let mut mean = [vec![], vec![], vec![]];
    let mut sd = [vec![], vec![], vec![]];
    let h = 0.01;
    let profile = crate::guess::FootProfile::from_reference(reference);
    for k in 0..360 {
        let th = (k as f64).to_radians();
        let f = [fx.mean(th).value, fy.mean(th).value];
        let m0 = moments(sys, reference, &profile, th, f, 0.0)?;
        let mx = moments(sys, reference, &profile, th, [f[0] + 1.0, f[1]], 0.0)?;
        let my = moments(sys, reference, &profile, th, [f[0], f[1] + 1.0], 0.0)?;
        let mp = moments(sys, reference, &profile, th, f, h)?;
        let mm = moments(sys, reference, &profile, th, f, -h)?;
        let (sx, sy, sp) = (fx.sd(th).value, fy.sd(th).value, pa.sd(th).value);
        for j in 0..3 {
            let dfx = mx[j] - m0[j];
            let dfy = my[j] - m0[j];
            let dphi = (mp[j] - mm[j]) / (2.0 * h);
            mean[j].push(m0[j]);
            sd[j].push(
                ((dfx * sx).powi(2) + (dfy * sy).powi(2) + (dphi * sp).powi(2))
                    .sqrt()
                    .max(1e-6),
            );
        }
    }
    // `src/studies/reference_moments.rs` below is this file's path before it moved out of
    // `studies`; the text is kept so that the move leaves every output byte-identical (it
    // goes into `pedalopt reference` and the study reports). Update it with a change that may
    // alter those outputs.
    let desc = format!(
        "derived: net joint moment by inverse dynamics through model {:?} from the mean pedal forces and the mean pedal angle (+13 deg), crank at a constant {} rpm (the data's cadence is not stated); SD by first-order propagation of the F_x, F_y and pedal-angle SDs assumed uncorrelated (src/studies/reference_moments.rs)",
        sys.model.name, sys.model.task.cadence_rpm
    );
    Ok(["hip_moment", "knee_moment", "ankle_moment"]
        .iter()
        .enumerate()
        .map(|(j, n)| SampledChannel {
            name: n.to_string(),
            unit: "N m".into(),
            mean: mean[j].clone(),
            sd: sd[j].clone(),
            derived: desc.clone(),
        })
        .collect())
}

/// The reference set with the derived joint moments added.
pub fn reference_with_moments(sys: &System) -> Result<ReferenceSet, ReferenceMomentsError> {
    let mut r = crate::outputs::load_reference(None, sys.model.crank_length)?;
    add_derived_moments(sys, &mut r)?;
    Ok(r)
}

/// Add the derived joint moments to `reference`, except channels it already has (a
/// reference file may carry its own moments).
pub fn add_derived_moments(
    sys: &System,
    reference: &mut ReferenceSet,
) -> Result<(), ReferenceMomentsError> {
    for c in derived_joint_moments(sys, reference)? {
        if reference.get(&c.name).is_none() {
            reference.add_sampled(c)?;
        }
    }
    Ok(())
}
