//! The pedaling DAE's derivatives with respect to the model parameters of
//! [`ModelParameter`] at fixed point variables (what [`crate::transcription::parameter`]
//! assembles into the NLP's ∂/∂p for the sensitivity analysis).
//!
//! Where each parameter enters (path rows as in the module docs of [`crate::ocp`]):
//! - `<MUSCLE>.max_force`: the joint-moment rows 19–24 through `r_mj F_SE` with
//!   `F_SE = F_max f̃_SE` (∂/∂F_max = the term / F_max, both legs); the force equilibrium is
//!   normalised by F_max and does not change; the criteria's terms say their own.
//! - `<MUSCLE>.activation_time`, `.deactivation_time`: the activation rate
//!   ([`crate::muscle::activation::activation_rate_time_derivatives`]).
//! - `<MUSCLE>.tendon_slack_length`, `.optimal_length`: the force equilibrium (rows 25…) and
//!   the joint-moment rows through the tendon's extension
//!   ([`crate::muscle::contraction::tendon_parameter_derivatives`]), both legs; the fibre
//!   state l̃, ṽ is normalised by L_opt, so nothing else in the DAE moves.
//! - `<MUSCLE>.moment_arm_scale.<joint>` s: the muscle's path (both legs) — its MTU length L
//!   by `∂L/∂s = P_joint/s` and its moment arm about the joint by `∂r/∂s = r/s`
//!   ([`ModelParameter::moment_arm_scale_path_derivative`]). L enters the force equilibrium
//!   (rows 25…) and the tendon force F_SE(l̃, L) of the joint-moment rows of every joint the
//!   muscle crosses; r enters the scaled joint's row; ∂L/∂ψ = −Σ_j r_j B_jk enters the
//!   Jacobian of all of them. With ∂L/∂s = δL, ∂r_j/∂s = δr_j, ∂r_j′/∂s = δr_j′,
//!   ∂(∂L/∂ψ_k)/∂s = δL_k = −Σ_j δr_j B_jk and R the equilibrium residual:
//!   - equilibrium: `R_L δL`; over (a, l̃, ṽ) `R_zL δL`; over ψ_k `R_LL δL L_k + R_L δL_k`
//!     (second derivatives from [`crate::muscle::contraction::contraction_hessian`]);
//!   - joint moment `−r_j F`: `−(δr_j F + r_j F_L δL)`; over ψ_k
//!     `−(δr_j′ B_jk F + r_j′ B_jk F_L δL + δr_j F_L L_k + r_j F_LL δL L_k + r_j F_L δL_k)`;
//!     over l̃ `−(δr_j F_l̃ + r_j F_l̃L δL)` (F's second derivatives from
//!     [`crate::muscle::contraction::tendon_force_hessian`]).
//! - `crank_length` r: the pedal `P = σ r (sin θ, cos θ)` and its θ-derivatives are linear in
//!   r, so the loop-closure rows' pedal parts and the crank row's `Σ P'·λ` change by
//!   (part)/r.
//! - `thigh_length`, `shank_length`: the segment vector (0, −L) moves the distal bodies' COMs
//!   and the spindle: the loop-closure rows and their Jacobian change by
//!   [`crate::skeleton::kinematics::loop_closure_segment_derivative`], the legs' equations of
//!   motion (value and Jacobian over ψ, ψ̇, ψ̈, λ) by
//!   [`crate::skeleton::dynamics::leg_residual_segment_derivative`]; the muscle paths, the
//!   joint-moment rows and the crank row do not depend on them.
//! - `hip_to_crank_distance`, `seat_tube_angle`: the hip, hence the spindle position
//!   `S(ψ)`, moves by ∂hip/∂p (loop-closure position rows; velocities and accelerations and
//!   every Jacobian entry are independent of the hip).
//! - `cadence`: the horizon T = 60/c and the load coefficient k (∝ c^−e, see
//!   [`crate::model::parameter`]): the crank row's `T_load` and the power integrand scale by
//!   d ln k/dp; criteria written per revolution say their own.
//! - `power`: k ∝ P (as for the cadence) and the mean-power band `P (1 ± tol)`.

use super::{PedalingDae, rows};
use crate::model::ModelParameter;
use crate::model::PathValues;
use crate::muscle::activation::activation_rate_time_derivatives;
use crate::muscle::contraction::{
    TendonLength, contraction_hessian, tendon_force_length_derivatives,
    tendon_parameter_derivatives,
};
use crate::point::PointState;
use crate::skeleton::dynamics::leg_residual_segment_derivative;
use crate::skeleton::kinematics::{loop_closure_segment_derivative, pedal};
use crate::skeleton::leg_angles;
use crate::skeleton::{JOINT_MAP, Leg};
use crate::transcription::{ParameterDependence, ParametricDae, PointParameterDerivative};

impl ParametricDae for PedalingDae {
    type Parameter = ModelParameter;

    fn parameter_dependence(&self, p: ModelParameter) -> ParameterDependence {
        let task = &self.system.model.task;
        match p {
            ModelParameter::Cadence => ParameterDependence {
                duration: -task.period() / task.cadence_rpm,
                mean_bounds: Vec::new(),
            },
            ModelParameter::PowerTarget => ParameterDependence {
                duration: 0.0,
                mean_bounds: vec![(
                    self.terms.len(),
                    1.0 - task.power_tolerance,
                    1.0 + task.power_tolerance,
                )],
            },
            _ => ParameterDependence::default(),
        }
    }

    fn point_parameter_derivatives(
        &self,
        params: &[ModelParameter],
        x: &[f64],
        out: &mut [PointParameterDerivative],
    ) -> Result<(), String> {
        let ps = self.point_state(x);
        for (p, o) in params.iter().zip(out.iter_mut()) {
            self.point_parameter_derivative(&ps, *p, o)?;
        }
        Ok(())
    }
}

impl PedalingDae {
    /// [`ParametricDae::point_parameter_derivatives`] for one parameter at an evaluated point.
    fn point_parameter_derivative(
        &self,
        ps: &PointState,
        p: ModelParameter,
        out: &mut PointParameterDerivative,
    ) -> Result<(), String> {
        let sys = &self.system;
        let model = &sys.model;
        let l = &self.layout;
        let n = sys.n_muscles();
        let x = ps.x;
        match p {
            ModelParameter::MaxForce(m) => {
                // F_SE = F_max f̃_SE: its derivative is F_SE / F_max, and so are its partials.
                let fmax = model.muscles[m].max_force;
                for leg in Leg::BOTH {
                    let ev = &ps.muscles[sys.muscle_id(leg, m)];
                    self.push_joint_moment_derivative(
                        ps,
                        leg,
                        m,
                        ev.tendon_force / fmax,
                        ev.d_tendon_force.map(|v| v / fmax),
                        None,
                        out,
                    );
                }
            }
            ModelParameter::ActivationTime(m) | ModelParameter::DeactivationTime(m) => {
                let t = usize::from(matches!(p, ModelParameter::DeactivationTime(_)));
                let mp = &model.muscles[m];
                for id in [m, m + n] {
                    let (u, a) = (x[l.excitation + id], x[l.activation + id]);
                    let d = activation_rate_time_derivatives(
                        u,
                        a,
                        mp.activation_time,
                        mp.deactivation_time,
                    );
                    out.derivatives.push((6 + id, d[0][t]));
                    out.derivative_jacobian
                        .push((6 + id, l.excitation + id, d[1][t]));
                    out.derivative_jacobian
                        .push((6 + id, l.activation + id, d[2][t]));
                }
            }
            ModelParameter::TendonSlackLength(m) | ModelParameter::OptimalLength(m) => {
                let mp = &model.muscles[m];
                let which = TendonLength::of(p).expect("a tendon slack or optimal fibre length");
                for leg in Leg::BOTH {
                    let li = leg as usize;
                    let id = sys.muscle_id(leg, m);
                    let path = &ps.paths[li][m];
                    let d = tendon_parameter_derivatives(
                        mp,
                        which,
                        x[l.fibre_length + id],
                        path.length,
                    );
                    // Force equilibrium.
                    let r = rows::MUSCLE + id;
                    out.path.push((r, d.residual));
                    out.path_jacobian
                        .push((r, l.fibre_length + id, d.d_residual[0]));
                    for &k in &self.muscle_psi[m] {
                        out.path_jacobian.push((
                            r,
                            crate::point::psi_column(l, li, k),
                            d.d_residual[1] * crate::point::length_psi_derivative(path, k),
                        ));
                    }
                    self.push_joint_moment_derivative(
                        ps,
                        leg,
                        m,
                        d.tendon_force,
                        d.d_tendon_force,
                        None,
                        out,
                    );
                }
            }
            ModelParameter::MomentArmScale(..) => {
                for leg in Leg::BOTH {
                    let li = leg as usize;
                    let (m, dpath) = p
                        .moment_arm_scale_path_derivative(model, &ps.beta[li])
                        .expect("a moment-arm scale");
                    let mp = &model.muscles[m];
                    let id = sys.muscle_id(leg, m);
                    let path = &ps.paths[li][m];
                    let ev = &ps.muscles[id];
                    let (a, lf, vf) = (
                        x[l.activation + id],
                        x[l.fibre_length + id],
                        x[l.fibre_velocity + id],
                    );
                    let dl = dpath.length;
                    // Force equilibrium R(a, l̃, ṽ, L(ψ; s)).
                    let h = contraction_hessian(mp, a, lf, vf, path.length);
                    let r = rows::MUSCLE + id;
                    out.path.push((r, ev.d_residual[3] * dl));
                    let cols = [
                        l.activation + id,
                        l.fibre_length + id,
                        l.fibre_velocity + id,
                    ];
                    for (z, &c) in cols.iter().enumerate() {
                        if h[z][3] != 0.0 {
                            out.path_jacobian.push((r, c, h[z][3] * dl));
                        }
                    }
                    for &k in &self.muscle_psi[m] {
                        let lk = crate::point::length_psi_derivative(path, k);
                        let dlk = crate::point::length_psi_derivative(&dpath, k);
                        out.path_jacobian.push((
                            r,
                            crate::point::psi_column(l, li, k),
                            h[3][3] * dl * lk + ev.d_residual[3] * dlk,
                        ));
                    }
                    // Joint moments: F_SE(l̃, L(ψ; s)) and the moment arms' own change.
                    let (d_force, d_partials) = tendon_force_length_derivatives(
                        mp,
                        lf,
                        path.length,
                        ev.d_tendon_force[1],
                        dl,
                    );
                    self.push_joint_moment_derivative(
                        ps,
                        leg,
                        m,
                        d_force,
                        d_partials,
                        Some(&dpath),
                        out,
                    );
                }
            }
            ModelParameter::CrankLength => {
                let r_crank = model.crank_length;
                let (th, dth, ddth) = (x[l.q], x[l.v], x[l.acc]);
                let lam = l.reactions(x);
                let (mut crank, mut crank_theta) = (0.0, 0.0);
                for leg in Leg::BOTH {
                    let li = leg as usize;
                    // Pedal parts per unit crank length.
                    let (pp, pt, ptt) = pedal(&self.system.skeleton, leg, th);
                    let [pp, pt, ptt] = [pp, pt, ptt].map(|v| v.map(|c| c / r_crank));
                    for c in 0..2 {
                        let r = rows::LOOP_POSITION + 2 * li + c;
                        out.path.push((r, -pp[c]));
                        out.path_jacobian.push((r, l.q, -pt[c]));
                        let r = rows::LOOP_VELOCITY + 2 * li + c;
                        out.path.push((r, -pt[c] * dth));
                        out.path_jacobian.push((r, l.q, -ptt[c] * dth));
                        out.path_jacobian.push((r, l.v, -pt[c]));
                        let r = rows::LOOP_ACCELERATION + 2 * li + c;
                        out.path.push((r, -pt[c] * ddth - ptt[c] * dth * dth));
                        out.path_jacobian
                            .push((r, l.q, -ptt[c] * ddth + pt[c] * dth * dth));
                        out.path_jacobian.push((r, l.v, -2.0 * ptt[c] * dth));
                        out.path_jacobian.push((r, l.acc, -pt[c]));
                        crank += pt[c] * lam[li][c];
                        crank_theta += ptt[c] * lam[li][c];
                        out.path_jacobian
                            .push((rows::CRANK, l.lambda + 2 * li + c, pt[c]));
                    }
                }
                out.path.push((rows::CRANK, crank));
                out.path_jacobian.push((rows::CRANK, l.q, crank_theta));
            }
            ModelParameter::ThighLength | ModelParameter::ShankLength => {
                let (seg, dir) = p.segment_derivative().expect("a segment length");
                let sk = &self.system.skeleton;
                let (q, v, a) = (l.coordinates(x), l.velocities(x), l.accelerations(x));
                let lam = l.reactions(x);
                for leg in Leg::BOTH {
                    let li = leg as usize;
                    let i0 = leg.first_coordinate();
                    // Loop closure (rows and columns as `fill_path_with`).
                    let lc = loop_closure_segment_derivative(sk, leg, q, v, a, seg, dir);
                    let cols = [0, i0, i0 + 1, i0 + 2];
                    for comp in 0..2 {
                        let r = rows::LOOP_POSITION + 2 * li + comp;
                        out.path.push((r, lc.position[comp]));
                        for (k, &cc) in cols.iter().enumerate() {
                            out.path_jacobian
                                .push((r, l.q + cc, lc.d_position[comp][k]));
                        }
                        let r = rows::LOOP_VELOCITY + 2 * li + comp;
                        out.path.push((r, lc.velocity[comp]));
                        for (k, &cc) in cols.iter().enumerate() {
                            out.path_jacobian
                                .push((r, l.q + cc, lc.d_velocity_q[comp][k]));
                            out.path_jacobian
                                .push((r, l.v + cc, lc.d_position[comp][k]));
                        }
                        let r = rows::LOOP_ACCELERATION + 2 * li + comp;
                        out.path.push((r, lc.acceleration[comp]));
                        for (k, &cc) in cols.iter().enumerate() {
                            out.path_jacobian
                                .push((r, l.q + cc, lc.d_acceleration_q[comp][k]));
                            out.path_jacobian
                                .push((r, l.v + cc, lc.d_acceleration_v[comp][k]));
                            out.path_jacobian
                                .push((r, l.acc + cc, lc.d_position[comp][k]));
                        }
                    }
                    // The leg's equations of motion (∂/∂τ does not depend on the segments).
                    let res = leg_residual_segment_derivative(
                        sk,
                        &leg_angles(q, leg),
                        &leg_angles(v, leg),
                        &leg_angles(a, leg),
                        lam[li],
                        seg,
                        dir,
                    );
                    for k in 0..3 {
                        let r = rows::LEG_EOM + 3 * li + k;
                        out.path.push((r, res.r[k]));
                        for j in 0..3 {
                            out.path_jacobian.push((r, l.q + i0 + j, res.d_q[k][j]));
                            out.path_jacobian.push((r, l.v + i0 + j, res.d_v[k][j]));
                            out.path_jacobian.push((r, l.acc + i0 + j, res.d_a[k][j]));
                        }
                        for c in 0..2 {
                            out.path_jacobian
                                .push((r, l.lambda + 2 * li + c, res.d_lambda[k][c]));
                        }
                    }
                }
            }
            ModelParameter::HipToCrankDistance | ModelParameter::SeatTubeAngle => {
                let dh = p.hip_derivative(model);
                for li in 0..2 {
                    for (c, d) in dh.iter().enumerate() {
                        out.path.push((rows::LOOP_POSITION + 2 * li + c, *d));
                    }
                }
            }
            ModelParameter::Cadence | ModelParameter::PowerTarget => {
                let s = p.load_log_derivative(model);
                let (t, dt) = model.load.torque(x[l.v]);
                out.path.push((rows::CRANK, s * t));
                out.path_jacobian.push((rows::CRANK, l.v, s * dt));
                let (pw, dpw) = model.load.power(x[l.v]);
                out.integrands.push((self.terms.len(), s * pw));
                out.integrand_gradients
                    .push((self.terms.len(), l.v, s * dpw));
            }
        }
        // The criterion's terms.
        for (r, t) in self.terms.iter().enumerate() {
            let pattern = &self.structure.integrand_patterns[r];
            let mut grad = vec![0.0; pattern.len()];
            let v = t
                .term
                .parameter_derivative(ps, p, &mut grad)
                .ok_or_else(|| {
                    format!(
                        "criterion term {} has no derivative with respect to {}",
                        t.term.name(),
                        p.name(model)
                    )
                })?;
            out.integrands.push((r, v));
            for (idx, &j) in pattern.iter().enumerate() {
                if grad[idx] != 0.0 {
                    out.integrand_gradients.push((r, j, grad[idx]));
                }
            }
        }
        Ok(())
    }

    /// The joint-moment rows' `−r_j F_SE` derivative for muscle `m` of `leg`, given ∂F_SE/∂p
    /// (`d_force`) and ∂/∂p of F_SE's partials with respect to (l̃, L_MTU) (`d_partials`), with
    /// the Jacobian entries of `fill_path_with`'s rows 19–24 (r_j′ B F + r_j ∂F/∂L ∂L/∂ψ over
    /// ψ, r_j ∂F/∂l̃ over l̃) in terms of them. With `dpath` (∂/∂p of the path's moment
    /// arms, their θ-derivatives and hence of ∂L/∂ψ, for a moment-arm scale) also the moment
    /// arms' own change at fixed tendon force: `−δr_j F`, over ψ_k
    /// `−(δr_j′ B_jk F + δr_j F_L L_k + r_j F_L δL_k)`, over l̃ `−δr_j F_l̃`.
    #[allow(clippy::too_many_arguments)]
    fn push_joint_moment_derivative(
        &self,
        ps: &PointState,
        leg: Leg,
        m: usize,
        d_force: f64,
        d_partials: [f64; 2],
        dpath: Option<&PathValues>,
        out: &mut PointParameterDerivative,
    ) {
        let l = &self.layout;
        let li = leg as usize;
        let i0 = leg.first_coordinate();
        let id = self.system.muscle_id(leg, m);
        let path = &ps.paths[li][m];
        let ev = &ps.muscles[id];
        let (f, [f_l, f_cap]) = (ev.tendon_force, ev.d_tendon_force);
        for j in 0..3 {
            if !self.joint_muscles[j].contains(&m) {
                continue;
            }
            let r = rows::TORQUE + 3 * li + j;
            out.path.push((r, -path.moment_arm[j] * d_force));
            for k in 0..3 {
                let dl = crate::point::length_psi_derivative(path, k);
                let v = -(path.moment_arm_derivative[j] * JOINT_MAP[j][k] * d_force
                    + path.moment_arm[j] * d_partials[1] * dl);
                if v != 0.0 {
                    out.path_jacobian.push((r, l.q + i0 + k, v));
                }
            }
            out.path_jacobian
                .push((r, l.fibre_length + id, -path.moment_arm[j] * d_partials[0]));
            let Some(dpath) = dpath else {
                continue;
            };
            if dpath.moment_arm[j] != 0.0 {
                out.path.push((r, -dpath.moment_arm[j] * f));
                out.path_jacobian
                    .push((r, l.fibre_length + id, -dpath.moment_arm[j] * f_l));
            }
            for k in 0..3 {
                let lk = crate::point::length_psi_derivative(path, k);
                let dlk = crate::point::length_psi_derivative(dpath, k);
                let v = -(dpath.moment_arm_derivative[j] * JOINT_MAP[j][k] * f
                    + dpath.moment_arm[j] * f_cap * lk
                    + path.moment_arm[j] * f_cap * dlk);
                if v != 0.0 {
                    out.path_jacobian.push((r, l.q + i0 + k, v));
                }
            }
        }
    }
}
