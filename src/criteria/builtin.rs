//! The built-in criterion terms (see the table in the module above) and their registry
//! entries ([`BUILT_IN`]): a new built-in term is its type, its `Criterion` impl and one
//! [`TermKind`] in the list below, all in this file, plus its test in `builtin_tests.rs`.
//!
//! (Longer than 800 lines on purpose: the terms and their registry entries stay in one file so
//! that adding a term touches one file; each term is a self-contained block.)

use super::error::CriterionError;
use super::registry::{BuildContext, TermKind};
use super::{Criterion, LocalHessian, all_pairs};
use crate::model::{ModelParameter, PathValues};
use crate::muscle::contraction::{
    contractile_force, tendon_force_hessian, tendon_force_rate, tendon_force_rate_hessian,
};
use crate::muscle::energetics::{self, EnergeticsInput};
use crate::point::{
    PointLayout, PointState, length_psi_derivative, muscle_psi_dependencies, psi_column,
};
use crate::skeleton::kinematics::pedal;
use crate::skeleton::passive::passive_moment_hessians;
use crate::skeleton::{JOINT_MAP, joint_to_segment_hessian};
use crate::system::System;
use std::sync::Arc;

/// Every built-in term kind, in documentation order (the table of `docs/CRITERIA.md`).
pub const BUILT_IN: &[TermKind] = &[
    TermKind {
        name: "activation",
        integrand: "(1/T) Σ_i a_i^p",
        exponent: true,
        reference_moment: false,
        channels: false,
        build: |c| {
            Ok(Box::new(Activation {
                exponent: required_exponent(c)?,
            }))
        },
    },
    TermKind {
        name: "stress",
        integrand: "Σ_i (F_i/F_max,i)^p",
        exponent: true,
        reference_moment: false,
        channels: false,
        build: |c| {
            Ok(Box::new(Stress {
                exponent: required_exponent(c)?,
            }))
        },
    },
    TermKind {
        name: "metabolic",
        integrand: "Σ_i Ė_i (smoothed Umberger 2003) [W]",
        exponent: false,
        reference_moment: false,
        channels: false,
        build: |_| Ok(Box::new(Metabolic)),
    },
    TermKind {
        name: "crank_speed_deviation",
        integrand: "(ω − ω_avg)²",
        exponent: false,
        reference_moment: false,
        channels: false,
        build: |_| Ok(Box::new(CrankSpeedDeviation)),
    },
    TermKind {
        name: "force_rate",
        integrand: "Σ_i (Ḟ_i/F_max,i)²",
        exponent: false,
        reference_moment: false,
        channels: false,
        build: |_| Ok(Box::new(ForceRate)),
    },
    TermKind {
        name: "passive_moments",
        integrand: "(1/T) Σ_legs,joints (M_pass/M_ref)², M_ref default 10 N m",
        exponent: false,
        reference_moment: true,
        channels: false,
        build: |c| {
            let r = c
                .config
                .reference_moment
                .unwrap_or(PASSIVE_REFERENCE_MOMENT);
            if !(r.is_finite() && r > 0.0) {
                return Err(CriterionError::ReferenceMoment {
                    field: c.field("reference_moment"),
                    value: r,
                });
            }
            Ok(Box::new(PassiveMoments { reference: r }))
        },
    },
    TermKind {
        name: "tracking",
        integrand: "(1/T) Σ_channels ½ Σ_legs ((sim − ref)/SD)²",
        exponent: false,
        reference_moment: false,
        channels: true,
        build: build_tracking,
    },
];

/// Reference passive moment M_ref of pen4 [N m] (the default of `reference_moment`).
pub const PASSIVE_REFERENCE_MOMENT: f64 = 10.0;

fn required_exponent(c: &BuildContext) -> Result<f64, CriterionError> {
    let field = c.field("exponent");
    let Some(e) = c.config.exponent else {
        return Err(CriterionError::MissingExponent {
            field,
            kind: c.config.kind.clone(),
        });
    };
    if !(e.is_finite() && e >= 1.0) {
        return Err(CriterionError::ExponentBelowOne { field, exponent: e });
    }
    super::config::check_exponent_cap(&field, e)?;
    Ok(e)
}

fn build_tracking(c: &BuildContext) -> Result<Box<dyn Criterion>, CriterionError> {
    let names = c
        .config
        .channels
        .as_ref()
        .ok_or_else(|| CriterionError::MissingChannels {
            field: c.field("channels"),
        })?;
    if names.is_empty() {
        return Err(CriterionError::NoChannels {
            field: c.field("channels"),
        });
    }
    let lookup = c.reference.ok_or(CriterionError::NoReference)?;
    let mut channels = Vec::new();
    for n in names {
        let (quantity, r) = lookup(n).map_err(|source| CriterionError::Channel {
            field: c.field("channels"),
            source,
        })?;
        channels.push(TrackedChannel {
            quantity,
            reference: r,
        });
    }
    Ok(Box::new(Tracking { channels }))
}

/// The muscle whose tendon force a parameter moves at fixed point variables (its L_s, L_opt
/// or a moment-arm scale), for the terms written in the tendon force (stress, force rate);
/// `None` for every other parameter, which such a term does not depend on.
fn tendon_force_muscle(param: ModelParameter) -> Option<usize> {
    match param {
        ModelParameter::TendonSlackLength(m)
        | ModelParameter::OptimalLength(m)
        | ModelParameter::MomentArmScale(m, _) => Some(m),
        _ => None,
    }
}

/// ∂/∂(cadence) of an integrand carrying the factor 1/T = cadence/60 and nothing else that
/// depends on the cadence: `g/c`, its gradient over c (the integrand is evaluated again).
/// [`Criterion::parameter_derivative`] of a term written per revolution (a factor 1/T) that
/// depends on no other parameter.
fn per_revolution_parameter_derivative(
    term: &dyn Criterion,
    point: &PointState,
    param: ModelParameter,
    grad: &mut [f64],
) -> Option<f64> {
    if param != ModelParameter::Cadence {
        return independent(grad);
    }
    let c = point.system.model.task.cadence_rpm;
    let g = term.integrand(point, grad);
    grad.iter_mut().for_each(|d| *d /= c);
    Some(g / c)
}

/// The energetics model's input for global muscle `id` at a point.
fn energetics_input(p: &PointState, id: usize) -> EnergeticsInput {
    let ev = &p.muscles[id];
    EnergeticsInput {
        excitation: p.excitation(id),
        activation: p.activation(id),
        l_norm: p.fibre_length(id),
        v_norm: p.fibre_velocity(id),
        ce_force: ev.ce_force,
        fiso: ev.fiso,
        d_fiso: ev.d_fiso,
    }
}

/// `Some(0)` with a zero gradient: the integrand does not depend on the parameter.
fn independent(grad: &mut [f64]) -> Option<f64> {
    grad.iter_mut().for_each(|d| *d = 0.0);
    Some(0.0)
}

/// ACT: `(1/T) Σ_i a_i^p` (Ackermann & van den Bogert 2010; seed eq. 6.7).
pub struct Activation {
    pub exponent: f64,
}

impl Criterion for Activation {
    fn name(&self) -> String {
        format!("activation^{}", self.exponent)
    }
    fn dependencies(&self, _s: &System, l: &PointLayout) -> Vec<usize> {
        (0..l.n_muscles).map(|i| l.activation + i).collect()
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        let e = self.exponent;
        let mut g = 0.0;
        for i in 0..p.layout.n_muscles {
            let a = p.activation(i);
            let ap1 = a.powf(e - 1.0);
            g += ap1 * a;
            grad[i] = e * ap1 / p.period;
        }
        g / p.period
    }
    fn hessian_pairs(&self, _s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        Some(
            (0..l.n_muscles)
                .map(|i| (l.activation + i, l.activation + i))
                .collect(),
        )
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        let e = self.exponent;
        for i in 0..p.layout.n_muscles {
            let a = p.activation(i);
            h.add(
                p.layout.activation + i,
                p.layout.activation + i,
                factor * e * (e - 1.0) * a.powf(e - 2.0) / p.period,
            );
        }
    }
    /// Depends on the cadence only (through 1/T); not on F_max, time constants or the frame.
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        per_revolution_parameter_derivative(self, p, param, grad)
    }
}

/// STRESS: `Σ_i (F_i / F_max,i)^p` (Crowninshield & Brand 1981; seed eq. 6.6), F = tendon force.
pub struct Stress {
    pub exponent: f64,
}

impl Criterion for Stress {
    fn name(&self) -> String {
        format!("stress^{}", self.exponent)
    }
    fn dependencies(&self, s: &System, l: &PointLayout) -> Vec<usize> {
        let n = s.n_muscles();
        let mut d = Vec::new();
        for id in 0..2 * n {
            d.push(l.fibre_length + id);
            for k in muscle_psi_dependencies(&s.model.muscles[id % n].path) {
                d.push(psi_column(l, id / n, k));
            }
        }
        d
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        let n = p.system.n_muscles();
        let e = self.exponent;
        let mut g = 0.0;
        let mut c = 0;
        for id in 0..2 * n {
            let mp = &p.system.model.muscles[id % n];
            let ev = &p.muscles[id];
            let s = ev.tendon_force / mp.max_force;
            let sp1 = s.powf(e - 1.0);
            g += sp1 * s;
            let k = e * sp1 / mp.max_force;
            grad[c] = k * ev.d_tendon_force[0];
            c += 1;
            for kk in muscle_psi_dependencies(&mp.path) {
                grad[c] =
                    k * ev.d_tendon_force[1] * length_psi_derivative(&p.paths[id / n][id % n], kk);
                c += 1;
            }
        }
        g
    }
    fn hessian_pairs(&self, s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        let n = s.n_muscles();
        let mut out = Vec::new();
        for id in 0..2 * n {
            let mut vars = vec![l.fibre_length + id];
            vars.extend(
                muscle_psi_dependencies(&s.model.muscles[id % n].path)
                    .into_iter()
                    .map(|k| psi_column(l, id / n, k)),
            );
            out.extend(all_pairs(&vars));
        }
        Some(out)
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        let n = p.system.n_muscles();
        let e = self.exponent;
        for id in 0..2 * n {
            let (leg, m) = (id / n, id % n);
            let mp = &p.system.model.muscles[m];
            let ev = &p.muscles[id];
            let path = &p.paths[leg][m];
            let s = ev.tendon_force / mp.max_force;
            let th = tendon_force_hessian(mp, p.fibre_length(id), path.length);
            let deps = muscle_psi_dependencies(&mp.path);
            // Variables: 0 = l̃, then ψ_k; first and second derivatives of F.
            let mut vars = vec![p.layout.fibre_length + id];
            let mut df = vec![ev.d_tendon_force[0]];
            for &k in &deps {
                vars.push(psi_column(p.layout, leg, k));
                df.push(ev.d_tendon_force[1] * length_psi_derivative(path, k));
            }
            let nvar = vars.len();
            let c1 = e * (e - 1.0) * s.powf(e - 2.0) / (mp.max_force * mp.max_force);
            let c2 = e * s.powf(e - 1.0) / mp.max_force;
            for a in 0..nvar {
                for b in a..nvar {
                    let d2f = match (a, b) {
                        (0, 0) => th[0][0],
                        (0, _) => th[0][1] * length_psi_derivative(path, deps[b - 1]),
                        _ => {
                            let (ka, kb) = (deps[a - 1], deps[b - 1]);
                            let lkk: f64 = (0..3)
                                .map(|j| {
                                    -path.moment_arm_derivative[j]
                                        * JOINT_MAP[j][ka]
                                        * JOINT_MAP[j][kb]
                                })
                                .sum();
                            th[1][1]
                                * length_psi_derivative(path, ka)
                                * length_psi_derivative(path, kb)
                                + ev.d_tendon_force[1] * lkk
                        }
                    };
                    h.add(vars[a], vars[b], factor * (c1 * df[a] * df[b] + c2 * d2f));
                }
            }
        }
    }
    /// F/F_max = f_SE(l̃, L_MTU) does not depend on F_max; of the parameters here only a
    /// tendon slack length, an optimal fibre length or a moment-arm scale q moves it: with
    /// s = F/F_max and k = e s^(e−1)/F_max, ∂g/∂q = k F_q and
    /// ∂(k ∂F/∂z)/∂q = e(e−1) s^(e−2) F_q/F_max² ∂F/∂z + k ∂²F/∂z∂q
    /// ([`crate::muscle::contraction::tendon_parameter_derivatives`]), for that muscle's legs.
    /// A moment-arm scale moves F through L only: F_q = F_L ∂L/∂q, ∂F_z/∂q = F_zL ∂L/∂q
    /// ([`crate::muscle::contraction::tendon_force_hessian`]), and the ψ entries
    /// `∂F/∂L ∂L/∂ψ_k` also through ∂(∂L/∂ψ_k)/∂q
    /// ([`ModelParameter::moment_arm_scale_path_derivative`]).
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        let Some(muscle) = tendon_force_muscle(param) else {
            return independent(grad);
        };
        grad.iter_mut().for_each(|d| *d = 0.0);
        let n = p.system.n_muscles();
        let e = self.exponent;
        let mut g = 0.0;
        let mut c = 0;
        for id in 0..2 * n {
            let mp = &p.system.model.muscles[id % n];
            let psi = muscle_psi_dependencies(&mp.path);
            if id % n != muscle {
                c += 1 + psi.len();
                continue;
            }
            let ev = &p.muscles[id];
            let path = &p.paths[id / n][id % n];
            // ∂F/∂q, ∂(∂F/∂(l̃, L))/∂q and, for a moment-arm scale, the path's derivative
            // (∂L/∂ψ_k moves with the moment arms).
            let (d_force, d_partials, dpath) = match param {
                ModelParameter::MomentArmScale(..) => {
                    let (_, dpath) = param
                        .moment_arm_scale_path_derivative(&p.system.model, &p.beta[id / n])
                        .expect("a moment-arm scale");
                    let (d_force, d_partials) =
                        crate::muscle::contraction::tendon_force_length_derivatives(
                            mp,
                            p.fibre_length(id),
                            path.length,
                            ev.d_tendon_force[1],
                            dpath.length,
                        );
                    (d_force, d_partials, Some(dpath))
                }
                _ => {
                    let which = crate::muscle::contraction::TendonLength::of(param)
                        .expect("a tendon slack or optimal fibre length");
                    let d = crate::muscle::contraction::tendon_parameter_derivatives(
                        mp,
                        which,
                        p.fibre_length(id),
                        path.length,
                    );
                    (d.tendon_force, d.d_tendon_force, None)
                }
            };
            let s = ev.tendon_force / mp.max_force;
            let k = e * s.powf(e - 1.0) / mp.max_force;
            let k_q = e * (e - 1.0) * s.powf(e - 2.0) * d_force / (mp.max_force * mp.max_force);
            g += k * d_force;
            grad[c] = k_q * ev.d_tendon_force[0] + k * d_partials[0];
            c += 1;
            for kk in psi {
                let dlk = dpath
                    .as_ref()
                    .map_or(0.0, |dp| length_psi_derivative(dp, kk));
                grad[c] = (k_q * ev.d_tendon_force[1] + k * d_partials[1])
                    * length_psi_derivative(path, kk)
                    + k * ev.d_tendon_force[1] * dlk;
                c += 1;
            }
        }
        Some(g)
    }
}

/// ENERGY: `Σ_i Ė_i` with the smoothed Umberger et al. (2003) model [W] (seed eq. 6.3).
pub struct Metabolic;

impl Criterion for Metabolic {
    fn name(&self) -> String {
        "metabolic rate".into()
    }
    fn dependencies(&self, _s: &System, l: &PointLayout) -> Vec<usize> {
        (0..l.n_muscles)
            .flat_map(|i| {
                [
                    l.excitation + i,
                    l.activation + i,
                    l.fibre_length + i,
                    l.fibre_velocity + i,
                ]
            })
            .collect()
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        let n = p.system.n_muscles();
        let mut g = 0.0;
        for id in 0..2 * n {
            let mp = &p.system.model.muscles[id % n];
            let ev = &p.muscles[id];
            let input = energetics_input(p, id);
            let (rate, d) = energetics::smoothed(mp, &p.system.model.energetics, &input);
            g += rate.total;
            let dfce = ev.d_ce_force;
            grad[4 * id] = d[0];
            grad[4 * id + 1] = d[1] + d[4] * dfce[0];
            grad[4 * id + 2] = d[2] + d[4] * dfce[1];
            grad[4 * id + 3] = d[3] + d[4] * dfce[2];
        }
        g
    }
    fn hessian_pairs(&self, _s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        Some(
            (0..l.n_muscles)
                .flat_map(|i| {
                    all_pairs(&[
                        l.excitation + i,
                        l.activation + i,
                        l.fibre_length + i,
                        l.fibre_velocity + i,
                    ])
                })
                .collect(),
        )
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        let n = p.system.n_muscles();
        let l = p.layout;
        for id in 0..2 * n {
            let mp = &p.system.model.muscles[id % n];
            let (u, a, lf, v) = (
                p.excitation(id),
                p.activation(id),
                p.fibre_length(id),
                p.fibre_velocity(id),
            );
            let (_, heat) =
                energetics::smoothed_heat_hessian(mp, &p.system.model.energetics, u, a, lf, v);
            // Work term −L_opt v F_CE(a, l̃, ṽ) [W], F_CE in newtons over (a, l̃, ṽ).
            let ce = contractile_force(mp, a, lf, v, mp.max_force);
            let (fg, fh) = (ce.gradient, ce.hessian);
            let lo = mp.optimal_length;
            let vars = [
                l.excitation + id,
                l.activation + id,
                l.fibre_length + id,
                l.fibre_velocity + id,
            ];
            for i in 0..4 {
                for j in i..4 {
                    let mut val = heat[i][j];
                    if i >= 1 {
                        let (x, y) = (i - 1, j - 1);
                        val += -lo
                            * (v * fh[x][y]
                                + if x == 2 { fg[y] } else { 0.0 }
                                + if y == 2 { fg[x] } else { 0.0 });
                    }
                    h.add(vars[i], vars[j], factor * val);
                }
            }
        }
    }
    /// F_max and L_opt: each muscle's Ė is homogeneous of degree 1 in its F_max (heat rates
    /// in W/kg times the mass ∝ F_max L_opt, work −F_CE v_CE with F_CE ∝ F_max) and in its
    /// L_opt (the mass, and v_CE = ṽ L_opt at fixed normalised ṽ), so ∂Ė_m/∂q = Ė_m/q and the
    /// same for its gradient; both legs' muscle m share the parameter. No other parameter
    /// enters (the integrand is a rate [W], with no 1/T; the tendon does not enter Ė).
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        let (m, q) = match param {
            ModelParameter::MaxForce(m) => (m, p.system.model.muscles[m].max_force),
            ModelParameter::OptimalLength(m) => (m, p.system.model.muscles[m].optimal_length),
            _ => return independent(grad),
        };
        let n = p.system.n_muscles();
        let mut full = vec![0.0; grad.len()];
        let mut g = 0.0;
        for id in [m, m + n] {
            let mp = &p.system.model.muscles[m];
            let input = energetics_input(p, id);
            let (rate, _) = energetics::smoothed(mp, &p.system.model.energetics, &input);
            g += rate.total / q;
        }
        // The gradient entries of muscle id are grad[4 id .. 4 id + 4] (`dependencies`).
        self.integrand(p, &mut full);
        grad.iter_mut().for_each(|d| *d = 0.0);
        for id in [m, m + n] {
            for k in 0..4 {
                grad[4 * id + k] = full[4 * id + k] / q;
            }
        }
        Some(g)
    }
}

/// The smoothness part of SMOOTH ENERGY: `(ω − ω_avg)²` (Raasch & Zajac 1999; seed eq. 6.4).
pub struct CrankSpeedDeviation;

impl Criterion for CrankSpeedDeviation {
    fn name(&self) -> String {
        "crank speed deviation".into()
    }
    fn dependencies(&self, _s: &System, l: &PointLayout) -> Vec<usize> {
        vec![l.v]
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        let d = p.x[p.layout.v] - p.mean_crank_speed;
        grad[0] = 2.0 * d;
        d * d
    }
    fn hessian_pairs(&self, _s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        Some(vec![(l.v, l.v)])
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        h.add(p.layout.v, p.layout.v, 2.0 * factor);
    }
    /// Cadence: ω_avg = 2π c/60, so ∂g/∂c = −2 (ω − ω_avg) 2π/60 and ∂(∂g/∂ω)/∂c = −2 · 2π/60.
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        if param != ModelParameter::Cadence {
            return independent(grad);
        }
        let k = 2.0 * std::f64::consts::PI / 60.0;
        let d = p.x[p.layout.v] - p.mean_crank_speed;
        grad[0] = -2.0 * k;
        Some(-2.0 * d * k)
    }
}

/// The MTU lengthening rate L̇ = −Σ_j r_j β̇_j of a path at joint rates `db` (FDOT).
fn mtu_velocity(path: &PathValues, db: &[f64; 3]) -> f64 {
    (0..3).map(|j| -path.moment_arm[j] * db[j]).sum()
}

/// ∂L̇/∂ψ_k = −Σ_j r_j′ β̇_j ∂β_j/∂ψ_k at joint rates `db` (FDOT).
fn mtu_velocity_psi_derivative(path: &PathValues, db: &[f64; 3], k: usize) -> f64 {
    (0..3)
        .map(|j| -path.moment_arm_derivative[j] * db[j] * JOINT_MAP[j][k])
        .sum()
}

/// FDOT: `Σ_i (Ḟ_i / F_max,i)²` (Pandy et al. 1995; seed eq. 6.5), Ḟ the tendon force rate.
pub struct ForceRate;

impl Criterion for ForceRate {
    fn name(&self) -> String {
        "force rate".into()
    }
    fn dependencies(&self, s: &System, l: &PointLayout) -> Vec<usize> {
        let n = s.n_muscles();
        let mut d = Vec::new();
        for id in 0..2 * n {
            d.push(l.fibre_length + id);
            d.push(l.fibre_velocity + id);
            for k in muscle_psi_dependencies(&s.model.muscles[id % n].path) {
                d.push(psi_column(l, id / n, k));
                d.push(psi_column(l, id / n, k) - l.q + l.v);
            }
        }
        d
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        let n = p.system.n_muscles();
        let mut g = 0.0;
        let mut c = 0;
        for id in 0..2 * n {
            let leg = id / n;
            let mp = &p.system.model.muscles[id % n];
            let path = &p.paths[leg][id % n];
            let db = p.dbeta[leg];
            let ldot = mtu_velocity(path, &db);
            let (fdot, d) = tendon_force_rate(
                mp,
                p.fibre_length(id),
                p.fibre_velocity(id),
                path.length,
                ldot,
            );
            let s = fdot / mp.max_force;
            g += s * s;
            let k = 2.0 * s / mp.max_force;
            grad[c] = k * d[0];
            grad[c + 1] = k * d[1];
            c += 2;
            for kk in muscle_psi_dependencies(&mp.path) {
                let dl = length_psi_derivative(path, kk);
                let dldot: f64 = mtu_velocity_psi_derivative(path, &db, kk);
                grad[c] = k * (d[2] * dl + d[3] * dldot);
                grad[c + 1] = k * d[3] * dl;
                c += 2;
            }
        }
        g
    }
    fn hessian_pairs(&self, s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        let n = s.n_muscles();
        let mut out = Vec::new();
        for id in 0..2 * n {
            let mut vars = vec![l.fibre_length + id, l.fibre_velocity + id];
            for k in muscle_psi_dependencies(&s.model.muscles[id % n].path) {
                vars.push(psi_column(l, id / n, k));
                vars.push(psi_column(l, id / n, k) - l.q + l.v);
            }
            out.extend(all_pairs(&vars));
        }
        Some(out)
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        let n = p.system.n_muscles();
        let lay = p.layout;
        for id in 0..2 * n {
            let leg = id / n;
            let mp = &p.system.model.muscles[id % n];
            let path = &p.paths[leg][id % n];
            let db = p.dbeta[leg];
            let ldot = mtu_velocity(path, &db);
            let (lf, vf) = (p.fibre_length(id), p.fibre_velocity(id));
            let (fdot, d) = tendon_force_rate(mp, lf, vf, path.length, ldot);
            let h4 = tendon_force_rate_hessian(mp, lf, vf, path.length, ldot);
            let deps = muscle_psi_dependencies(&mp.path);
            // Variables z: l̃, ṽ, then (ψ_k, ψ̇_k) per dependency; J = ∂(l̃, ṽ, L, L̇)/∂z.
            let mut vars = vec![lay.fibre_length + id, lay.fibre_velocity + id];
            let mut jac: Vec<[f64; 4]> = vec![[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]];
            for &kk in &deps {
                let lk = length_psi_derivative(path, kk);
                let ldk: f64 = mtu_velocity_psi_derivative(path, &db, kk);
                vars.push(psi_column(lay, leg, kk));
                jac.push([0.0, 0.0, lk, ldk]);
                vars.push(psi_column(lay, leg, kk) - lay.q + lay.v);
                jac.push([0.0, 0.0, 0.0, lk]);
            }
            let nz = vars.len();
            let grad: Vec<f64> = jac
                .iter()
                .map(|jr| (0..4).map(|c| d[c] * jr[c]).sum())
                .collect();
            let fm2 = mp.max_force * mp.max_force;
            for a in 0..nz {
                for b in a..nz {
                    let mut d2 = 0.0;
                    for c1 in 0..4 {
                        for c2 in 0..4 {
                            d2 += jac[a][c1] * h4[c1][c2] * jac[b][c2];
                        }
                    }
                    // Second derivatives of L and L̇ with respect to ψ, ψ̇.
                    if a >= 2 && b >= 2 {
                        let (ka, kb) = (deps[(a - 2) / 2], deps[(b - 2) / 2]);
                        let (va, vb) = ((a - 2) % 2 == 1, (b - 2) % 2 == 1);
                        let lkk: f64 = (0..3)
                            .map(|j| {
                                -path.moment_arm_derivative[j] * JOINT_MAP[j][ka] * JOINT_MAP[j][kb]
                            })
                            .sum();
                        let ldkk: f64 = (0..3)
                            .map(|j| {
                                -path.moment_arm_second_derivative[j]
                                    * db[j]
                                    * JOINT_MAP[j][ka]
                                    * JOINT_MAP[j][kb]
                            })
                            .sum();
                        match (va, vb) {
                            (false, false) => d2 += d[2] * lkk + d[3] * ldkk,
                            (false, true) | (true, false) => d2 += d[3] * lkk,
                            (true, true) => {}
                        }
                    }
                    let v = 2.0 / fm2 * (grad[a] * grad[b] + fdot * d2);
                    h.add(vars[a], vars[b], factor * v);
                }
            }
        }
    }
    /// Ḟ/F_max does not depend on F_max, time constants, the frame or the task. A tendon
    /// slack length or an optimal fibre length q moves Ḟ at fixed (l̃, ṽ, L, L̇)
    /// ([`crate::muscle::contraction::tendon_force_rate_parameter_derivatives`]: Ḟ_q and
    /// ∂Ḟ_w/∂q); a moment-arm scale moves it through the MTU length and velocity only,
    /// w_q = (0, 0, ∂L/∂q, ∂L̇/∂q) from the path's derivative
    /// ([`ModelParameter::moment_arm_scale_path_derivative`], L̇ = −Σ_j r_j β̇_j), so
    /// Ḟ_q = Ḟ_w · w_q and ∂Ḟ_w/∂q = (∂²Ḟ/∂w²) w_q ([`tendon_force_rate_hessian`]), and the
    /// chain rows ∂(L, L̇)/∂(ψ_k, ψ̇_k) move with the moment arms. With s = Ḟ/F_max the
    /// integrand s² has ∂/∂q = 2 s Ḟ_q/F_max and, per dependency z with chain row J_z,
    /// ∂(2 s Ḟ_w J_z/F_max)/∂q = 2/F_max² (Ḟ_q Ḟ_w J_z + Ḟ (∂Ḟ_w/∂q J_z + Ḟ_w ∂J_z/∂q)).
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        let Some(muscle) = tendon_force_muscle(param) else {
            return independent(grad);
        };
        grad.iter_mut().for_each(|d| *d = 0.0);
        let n = p.system.n_muscles();
        let mut g = 0.0;
        let mut c = 0;
        for id in 0..2 * n {
            let leg = id / n;
            let mp = &p.system.model.muscles[id % n];
            let deps = muscle_psi_dependencies(&mp.path);
            if id % n != muscle {
                c += 2 + 2 * deps.len();
                continue;
            }
            let path = &p.paths[leg][id % n];
            let db = p.dbeta[leg];
            let ldot = mtu_velocity(path, &db);
            let (lf, vf) = (p.fibre_length(id), p.fibre_velocity(id));
            let (fdot, d) = tendon_force_rate(mp, lf, vf, path.length, ldot);
            // Ḟ_q, ∂Ḟ_w/∂q and the moment-arm scale's path derivative.
            let (fdot_q, d_q, dpath) = match param {
                ModelParameter::MomentArmScale(..) => {
                    let (_, dpath) = param
                        .moment_arm_scale_path_derivative(&p.system.model, &p.beta[leg])
                        .expect("a moment-arm scale");
                    let w_q = [0.0, 0.0, dpath.length, mtu_velocity(&dpath, &db)];
                    let h4 = tendon_force_rate_hessian(mp, lf, vf, path.length, ldot);
                    let fdot_q: f64 = (0..4).map(|k| d[k] * w_q[k]).sum();
                    let d_q = [0, 1, 2, 3].map(|r| (0..4).map(|k| h4[r][k] * w_q[k]).sum::<f64>());
                    (fdot_q, d_q, Some(dpath))
                }
                _ => {
                    let which = crate::muscle::contraction::TendonLength::of(param)
                        .expect("a tendon slack or optimal fibre length");
                    let (fdot_q, d_q) =
                        crate::muscle::contraction::tendon_force_rate_parameter_derivatives(
                            mp,
                            which,
                            lf,
                            vf,
                            path.length,
                            ldot,
                        );
                    (fdot_q, d_q, None)
                }
            };
            let fm2 = mp.max_force * mp.max_force;
            g += 2.0 * fdot * fdot_q / fm2;
            // Entry of the gradient for chain row J (and its q-derivative dJ).
            let entry = |j: [f64; 4], dj: [f64; 4]| -> f64 {
                let fw: f64 = (0..4).map(|k| d[k] * j[k]).sum();
                let fwq: f64 = (0..4).map(|k| d_q[k] * j[k] + d[k] * dj[k]).sum();
                2.0 / fm2 * (fdot_q * fw + fdot * fwq)
            };
            grad[c] = entry([1.0, 0.0, 0.0, 0.0], [0.0; 4]);
            grad[c + 1] = entry([0.0, 1.0, 0.0, 0.0], [0.0; 4]);
            c += 2;
            for kk in deps {
                let lk = length_psi_derivative(path, kk);
                let ldk: f64 = mtu_velocity_psi_derivative(path, &db, kk);
                let (lk_q, ldk_q) = dpath.as_ref().map_or((0.0, 0.0), |dp| {
                    (
                        length_psi_derivative(dp, kk),
                        mtu_velocity_psi_derivative(dp, &db, kk),
                    )
                });
                grad[c] = entry([0.0, 0.0, lk, ldk], [0.0, 0.0, lk_q, ldk_q]);
                grad[c + 1] = entry([0.0, 0.0, 0.0, lk], [0.0, 0.0, 0.0, lk_q]);
                c += 2;
            }
        }
        Some(g)
    }
}

/// pen4: `(1/T) Σ_legs Σ_joints (M_pass / M_ref)²` — keeps joints away from their passive
/// limits (seed eq. 6.1, after Miller et al. 2012).
pub struct PassiveMoments {
    /// Reference moment M_ref [N m].
    pub reference: f64,
}

impl Criterion for PassiveMoments {
    fn name(&self) -> String {
        "passive moments".into()
    }
    fn dependencies(&self, _s: &System, l: &PointLayout) -> Vec<usize> {
        (0..2)
            .flat_map(|leg| (0..3).map(move |k| psi_column(l, leg, k)))
            .collect()
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        let r2 = self.reference * self.reference;
        let mut g = 0.0;
        for leg in 0..2 {
            let (m, dm) = &p.passive[leg];
            for k in 0..3 {
                grad[3 * leg + k] = 0.0;
            }
            for j in 0..3 {
                g += m[j] * m[j] / r2;
                for k in 0..3 {
                    let dbeta: f64 = (0..3).map(|i| dm[j][i] * JOINT_MAP[i][k]).sum();
                    grad[3 * leg + k] += 2.0 * m[j] / r2 * dbeta / p.period;
                }
            }
        }
        g / p.period
    }
    fn hessian_pairs(&self, _s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        Some(
            (0..2)
                .flat_map(|leg| {
                    all_pairs(&[
                        psi_column(l, leg, 0),
                        psi_column(l, leg, 1),
                        psi_column(l, leg, 2),
                    ])
                })
                .collect(),
        )
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        let r2 = self.reference * self.reference;
        for leg in 0..2 {
            let (m, dm) = &p.passive[leg];
            let d2m = passive_moment_hessians(&p.system.model.passive, &p.beta[leg]);
            // ∇_ψ M_j and ∇²_ψ M_j.
            for j in 0..3 {
                let mut dpsi = [0.0; 3];
                for k in 0..3 {
                    dpsi[k] = (0..3).map(|i| dm[j][i] * JOINT_MAP[i][k]).sum();
                }
                for k1 in 0..3 {
                    for k2 in k1..3 {
                        let d2 = joint_to_segment_hessian(&d2m[j], k1, k2);
                        let v = 2.0 / (r2 * p.period) * (dpsi[k1] * dpsi[k2] + m[j] * d2);
                        h.add(
                            psi_column(p.layout, leg, k1),
                            psi_column(p.layout, leg, k2),
                            factor * v,
                        );
                    }
                }
            }
        }
    }
    /// Depends on the cadence only (through 1/T).
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        per_revolution_parameter_derivative(self, p, param, grad)
    }
}

/// A periodic reference signal of one channel as a function of a pedal's own crank angle.
pub trait PeriodicReference: Send + Sync {
    /// `[mean, d mean/dθ, SD, d SD/dθ]` at crank angle θ [rad] (any real θ).
    fn at(&self, theta: f64) -> [f64; 4];
    /// `[d² mean/dθ², d² SD/dθ²]`, if available (needed for the exact Hessian).
    fn second_derivatives(&self, _theta: f64) -> Option<[f64; 2]> {
        None
    }
}

/// What a tracked channel measures in the model (per leg, at that leg's own crank angle).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackedQuantity {
    /// Pedal force of the foot, ground x (forward) [N].
    PedalForceX,
    /// Pedal force of the foot, ground y (up) [N].
    PedalForceY,
    /// Pedal angle in the data convention [deg] = −ψ_foot − 13°.
    PedalAngle,
    /// One leg's crank torque r·F_tan [N m].
    CrankTorque,
    /// Net joint moment (0 hip, 1 knee, 2 ankle) [N m].
    JointMoment(usize),
}

impl TrackedQuantity {
    pub fn name(&self) -> String {
        match self {
            TrackedQuantity::PedalForceX => "pedal force x".into(),
            TrackedQuantity::PedalForceY => "pedal force y".into(),
            TrackedQuantity::PedalAngle => "pedal angle".into(),
            TrackedQuantity::CrankTorque => "crank torque".into(),
            TrackedQuantity::JointMoment(j) => {
                format!("{} moment", crate::model::Joint::ALL[*j].name())
            }
        }
    }
}

/// One tracked channel.
pub struct TrackedChannel {
    pub quantity: TrackedQuantity,
    pub reference: Arc<dyn PeriodicReference>,
}

/// TRACKING: `(1/T) Σ_channels ½ Σ_legs ((sim − ref(θ_leg))/SD(θ_leg))²` (seed eq. 6.2),
/// with the reference evaluated at each pedal's own crank angle.
pub struct Tracking {
    pub channels: Vec<TrackedChannel>,
}

/// Simulated value of a tracked quantity for a leg and its gradient with respect to
/// (θ, λ_x, λ_y, ψ_foot, τ_j): `(value, [d/dθ, d/dλx, d/dλy, d/dψ3, d/dτ])`.
pub fn tracked_value(q: TrackedQuantity, p: &PointState, leg: usize) -> (f64, [f64; 5]) {
    let l = p.layout;
    let lam = [p.x[l.lambda + 2 * leg], p.x[l.lambda + 2 * leg + 1]];
    match q {
        TrackedQuantity::PedalForceX => (-lam[0], [0.0, -1.0, 0.0, 0.0, 0.0]),
        TrackedQuantity::PedalForceY => (-lam[1], [0.0, 0.0, -1.0, 0.0, 0.0]),
        TrackedQuantity::PedalAngle => {
            let deg = 180.0 / std::f64::consts::PI;
            (
                -p.x[psi_column(l, leg, 2)] * deg - crate::model::PEDAL_ANGLE_OFFSET_DEG,
                [0.0, 0.0, 0.0, -deg, 0.0],
            )
        }
        TrackedQuantity::CrankTorque => {
            let sk = &p.system.skeleton;
            let legv = crate::skeleton::Leg::BOTH[leg];
            let (pos, pt, _) = pedal(sk, legv, p.x[l.q]);
            // torque = P_θ·F = −P_θ·λ; d/dθ = −P_θθ·λ = P·λ.
            (
                -(pt[0] * lam[0] + pt[1] * lam[1]),
                [pos[0] * lam[0] + pos[1] * lam[1], -pt[0], -pt[1], 0.0, 0.0],
            )
        }
        TrackedQuantity::JointMoment(j) => (p.x[l.tau + 3 * leg + j], [0.0, 0.0, 0.0, 0.0, 1.0]),
    }
}

impl Criterion for Tracking {
    fn name(&self) -> String {
        format!(
            "tracking ({})",
            self.channels
                .iter()
                .map(|c| c.quantity.name())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
    fn dependencies(&self, _s: &System, l: &PointLayout) -> Vec<usize> {
        let mut d = vec![l.q];
        d.extend(l.lambda..l.lambda + 4);
        d.push(psi_column(l, 0, 2));
        d.push(psi_column(l, 1, 2));
        d.extend(l.tau..l.tau + 6);
        d
    }
    fn integrand(&self, p: &PointState, grad: &mut [f64]) -> f64 {
        grad.iter_mut().for_each(|g| *g = 0.0);
        let theta = p.x[p.layout.q];
        let mut g = 0.0;
        let w = 0.5 / p.period;
        for ch in &self.channels {
            for leg in 0..2 {
                let th = theta + leg as f64 * std::f64::consts::PI;
                let [mean, dmean, sd, dsd] = ch.reference.at(th);
                let (sim, ds) = tracked_value(ch.quantity, p, leg);
                let e = (sim - mean) / sd;
                g += w * e * e;
                let de_dtheta = (ds[0] - dmean) / sd - e * dsd / sd;
                let k = 2.0 * w * e;
                grad[0] += k * de_dtheta;
                grad[1 + 2 * leg] += k * ds[1] / sd;
                grad[2 + 2 * leg] += k * ds[2] / sd;
                grad[5 + leg] += k * ds[3] / sd;
                if let TrackedQuantity::JointMoment(j) = ch.quantity {
                    grad[7 + 3 * leg + j] += k * ds[4] / sd;
                }
            }
        }
        g
    }
    fn hessian_pairs(&self, _s: &System, l: &PointLayout) -> Option<Vec<(usize, usize)>> {
        // Every channel must provide second derivatives of its reference.
        if self
            .channels
            .iter()
            .any(|c| c.reference.second_derivatives(0.0).is_none())
        {
            return None;
        }
        // Exactly the pairs `add_hessian` writes: per channel and leg, all pairs of
        // (θ, λx, λy, ψ3 of that leg, and τ_j of that leg for a joint-moment channel) — the
        // legs are not coupled, and τ enters only through moment channels.
        let mut pairs = std::collections::BTreeSet::new();
        for ch in &self.channels {
            for leg in 0..2 {
                let mut vars = vec![
                    l.q,
                    l.lambda + 2 * leg,
                    l.lambda + 2 * leg + 1,
                    psi_column(l, leg, 2),
                ];
                if let TrackedQuantity::JointMoment(j) = ch.quantity {
                    vars.push(l.tau + 3 * leg + j);
                }
                pairs.extend(all_pairs(&vars));
            }
        }
        Some(pairs.into_iter().collect())
    }
    fn add_hessian(&self, p: &PointState, factor: f64, h: &mut LocalHessian) {
        let l = p.layout;
        let theta = p.x[l.q];
        let w = 0.5 / p.period;
        for ch in &self.channels {
            for leg in 0..2 {
                let th = theta + leg as f64 * std::f64::consts::PI;
                let [mean, dmean, sd, dsd] = ch.reference.at(th);
                let [ddmean, ddsd] = ch.reference.second_derivatives(th).unwrap_or([0.0; 2]);
                let (sim, ds) = tracked_value(ch.quantity, p, leg);
                let nres = sim - mean;
                let e = nres / sd;
                // Variables: θ, λx, λy, ψ3, τ_j of this leg.
                let jm = if let TrackedQuantity::JointMoment(j) = ch.quantity {
                    Some(j)
                } else {
                    None
                };
                let vars = [
                    l.q,
                    l.lambda + 2 * leg,
                    l.lambda + 2 * leg + 1,
                    psi_column(l, leg, 2),
                    jm.map(|j| l.tau + 3 * leg + j).unwrap_or(usize::MAX),
                ];
                let n_theta = ds[0] - dmean;
                let mut de = [
                    n_theta / sd - nres * dsd / (sd * sd),
                    ds[1] / sd,
                    ds[2] / sd,
                    ds[3] / sd,
                    ds[4] / sd,
                ];
                if jm.is_none() {
                    de[4] = 0.0;
                }
                // Second derivatives of sim: only the crank torque has θθ and θλ terms.
                let (mut sim_tt, mut sim_tl) = (0.0, [0.0; 2]);
                if ch.quantity == TrackedQuantity::CrankTorque {
                    let legv = crate::skeleton::Leg::BOTH[leg];
                    let (pos, pt, _) = pedal(&p.system.skeleton, legv, theta);
                    let lam = [p.x[l.lambda + 2 * leg], p.x[l.lambda + 2 * leg + 1]];
                    sim_tt = pt[0] * lam[0] + pt[1] * lam[1];
                    sim_tl = pos;
                }
                let n_tt = sim_tt - ddmean;
                let e_tt = n_tt / sd - 2.0 * n_theta * dsd / (sd * sd) - nres * ddsd / (sd * sd)
                    + 2.0 * nres * dsd * dsd / (sd * sd * sd);
                let mut d2e = [[0.0; 5]; 5];
                d2e[0][0] = e_tt;
                for y in 1..5 {
                    let sim_ty = if y <= 2 { sim_tl[y - 1] } else { 0.0 };
                    d2e[0][y] = sim_ty / sd - ds[y] * dsd / (sd * sd);
                    if y == 4 && jm.is_none() {
                        d2e[0][y] = 0.0;
                    }
                }
                for a in 0..5 {
                    for b in a..5 {
                        if vars[a] == usize::MAX || vars[b] == usize::MAX {
                            continue;
                        }
                        let v = 2.0 * w * (de[a] * de[b] + e * d2e[a][b]);
                        h.add(vars[a], vars[b], factor * v);
                    }
                }
            }
        }
    }
    /// Cadence: through 1/T. Nothing else: the crank-torque channel's simulated value, its
    /// reference mean and SD are all ∝ the crank length r (the reference is r F_tan of the
    /// measured forces, built for the model's crank length: `ReferenceSet::new`), so its
    /// normalised error does not depend on r.
    fn parameter_derivative(
        &self,
        p: &PointState,
        param: ModelParameter,
        grad: &mut [f64],
    ) -> Option<f64> {
        per_revolution_parameter_derivative(self, p, param, grad)
    }
}

#[cfg(test)]
#[path = "builtin_tests.rs"]
mod tests;
