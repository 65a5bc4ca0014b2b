//! The pedaling optimal control problem as a [`Dae`] for the collocation transcription.
//!
//! # Point variables
//! The layout of [`crate::point`] (`n_v = 31 + 8n`; 103 for the standard model), with the
//! mesh's node and midpoint points as described there.
//!
//! # Differential states (defects), in order (`6 + 4n`)
//! θ, ψ_foot,R, ψ_foot,L (ḟ = their rates); their rates (ḟ = accelerations); `a` (ḟ =
//! `(u − a)(c1 u + c2)`); `l̃` (ḟ = `ṽ`). Thigh and shank angles are algebraic: the loop
//! closure fixes them (SPEC §9, "defects only on independent coordinates").
//!
//! # Path constraints at every point (`29 + 2n`)
//! | rows | constraint |
//! |---|---|
//! | 0–3   | loop closure, position: `S_leg(ψ) − P_leg(θ)` (R x, R y, L x, L y) = 0 |
//! | 4–7   | loop closure, velocity = 0 |
//! | 8–11  | loop closure, acceleration = 0 |
//! | 12    | crank equation of motion = 0 |
//! | 13–18 | leg equations of motion (R thigh, shank, foot, L …) = 0 |
//! | 19–24 | joint-moment definitions `τ_j − Σ_m r_mj F_m − M_pass,j` = 0 |
//! | 25…   | muscle force equilibrium (2n) = 0 |
//! | last 4 | knee flexion and ankle dorsiflexion within the path-fit range (R knee, R ankle, L knee, L ankle) |
//!
//! Hip flexion stays within the path-fit range through the bounds on ψ_thigh.
//!
//! # Integrands
//! The criterion's terms (objective), then the ergometer power `T_load(θ̇) θ̇` (mean within
//! `P (1 ± tolerance)`).
//!
//! # Controls
//! The excitations; with Hermite–Simpson their midpoint values are the mean of the nodes'
//! (linear control interpolation, see `crate::transcription`).
//!
//! With a periodic transcription (node N ≡ node 0, θ shifted by 2π) and θ(0) = 0, the cadence
//! constraint is exact (duration 60/cadence, one revolution) and all other states are periodic.

mod hessian;
mod parameter;

use crate::criteria::WeightedTerm;
use crate::muscle::activation::activation_rate;
use crate::point::{PointBlock, PointLayout, PointState, muscle_psi_dependencies, psi_column};
use crate::skeleton::dynamics::{crank_residual, leg_residual};
use crate::skeleton::kinematics::loop_closure;
use crate::skeleton::{JOINT_MAP, Leg, leg_angles};
use crate::system::System;
use crate::transcription::{Dae, DaeStructure, IntegrandRole, PointOutput};

/// Bounds on the point variables that are not physical limits but keep Ipopt in a sane region.
pub const VELOCITY_BOUND: f64 = 60.0;
pub const ACCELERATION_BOUND: f64 = 5000.0;
pub const PEDAL_FORCE_BOUND: f64 = 5000.0;
pub const JOINT_MOMENT_BOUND: f64 = 1000.0;
/// Normalised fibre length: a pennated muscle's lower bound is its own shortest length where
/// that is above 0.2 (`MuscleParams::min_fibre_length`, the maximum pennation angle).
pub const FIBRE_LENGTH_BOUNDS: [f64; 2] = [0.2, 2.5];
pub const FIBRE_VELOCITY_BOUND: f64 = 40.0;

/// Local path-constraint rows.
pub mod rows {
    pub const LOOP_POSITION: usize = 0;
    pub const LOOP_VELOCITY: usize = 4;
    pub const LOOP_ACCELERATION: usize = 8;
    pub const CRANK: usize = 12;
    pub const LEG_EOM: usize = 13;
    pub const TORQUE: usize = 19;
    pub const MUSCLE: usize = 25;
}

/// The pedaling DAE.
pub struct PedalingDae {
    pub system: System,
    pub layout: PointLayout,
    pub terms: Vec<WeightedTerm>,
    /// Mean power bounds [W].
    pub power_bounds: [f64; 2],
    /// The fixed structure handed to the transcription (`Dae::structure`); its point Hessian
    /// pattern is `None` if a criterion term has no second derivatives.
    structure: DaeStructure,
    /// Per muscle (per-leg index): ψ indices its length depends on.
    muscle_psi: Vec<Vec<usize>>,
    /// Per joint: muscles (per-leg index) crossing it.
    joint_muscles: [Vec<usize>; 3],
}

/// Emits local Jacobian entries either into a pattern or into a value buffer, in order.
struct Emit<'a> {
    pattern: Option<&'a mut Vec<(usize, usize)>>,
    values: &'a mut [f64],
    cursor: usize,
}

impl Emit<'_> {
    #[inline]
    fn e(&mut self, row: usize, col: usize, v: f64) {
        match &mut self.pattern {
            Some(p) => p.push((row, col)),
            None => self.values[self.cursor] = v,
        }
        self.cursor += 1;
    }
}

impl PedalingDae {
    pub fn new(system: System, terms: Vec<WeightedTerm>) -> Self {
        let n = system.n_muscles();
        let nt = 2 * n;
        let layout = PointLayout::new(nt);
        let l = layout;
        let mut states = vec![l.q, l.q + 3, l.q + 6, l.v, l.v + 3, l.v + 6];
        states.extend((0..nt).map(|i| l.activation + i));
        states.extend((0..nt).map(|i| l.fibre_length + i));
        let mut dp = vec![
            (0, l.v),
            (1, l.v + 3),
            (2, l.v + 6),
            (3, l.acc),
            (4, l.acc + 3),
            (5, l.acc + 6),
        ];
        for i in 0..nt {
            dp.push((6 + i, l.excitation + i));
            dp.push((6 + i, l.activation + i));
        }
        for i in 0..nt {
            dp.push((6 + nt + i, l.fibre_velocity + i));
        }
        let muscle_psi = system
            .model
            .muscles
            .iter()
            .map(|m| muscle_psi_dependencies(&m.path))
            .collect();
        let joint_muscles = [0, 1, 2].map(|j| {
            (0..n)
                .filter(|&m| {
                    system.model.muscles[m]
                        .path
                        .crosses(crate::model::Joint::ALL[j])
                })
                .collect()
        });
        let tmax = system.model.task.power_w * (1.0 + system.model.task.power_tolerance);
        let tmin = system.model.task.power_w * (1.0 - system.model.task.power_tolerance);
        let mut roles: Vec<IntegrandRole> = terms
            .iter()
            .map(|t| IntegrandRole::Objective { weight: t.weight })
            .collect();
        roles.push(IntegrandRole::Mean {
            lower: tmin,
            upper: tmax,
        });
        let mut ipats: Vec<Vec<usize>> = terms
            .iter()
            .map(|t| t.term.dependencies(&system, &layout))
            .collect();
        ipats.push(vec![l.v]);
        let mut dae = PedalingDae {
            system,
            layout,
            terms,
            power_bounds: [tmin, tmax],
            structure: DaeStructure {
                n_vars: layout.n_vars,
                states,
                controls: (0..nt).map(|i| l.excitation + i).collect(),
                derivative_pattern: dp,
                path_pattern: Vec::new(),
                path_bounds: (Vec::new(), Vec::new()),
                integrand_roles: roles,
                integrand_patterns: ipats,
                variable_bounds: (Vec::new(), Vec::new()),
                hessian_pattern: None,
            },
            muscle_psi,
            joint_muscles,
        };
        dae.structure.path_bounds = dae.path_bounds();
        dae.structure.variable_bounds = dae.variable_bounds();
        dae.structure.hessian_pattern = dae.build_hessian_pattern();
        // Record the path pattern by one emission pass at a nominal point.
        let mut x = vec![0.0; layout.n_vars];
        let sk = &dae.system.skeleton;
        for leg in Leg::BOTH {
            if let Some(psi) =
                crate::skeleton::kinematics::leg_inverse_kinematics(sk, leg, 0.0, -0.3)
            {
                x[psi_column(&layout, leg as usize, 0)..psi_column(&layout, leg as usize, 0) + 3]
                    .copy_from_slice(&psi);
            }
        }
        for i in 0..nt {
            x[l.activation + i] = 0.1;
            x[l.fibre_length + i] = 1.0;
            x[l.excitation + i] = 0.1;
        }
        let mut pattern = Vec::new();
        let mut scratch = vec![0.0; 0];
        let mut path = vec![0.0; dae.n_path()];
        dae.fill_path(
            &x,
            &mut path,
            &mut Emit {
                pattern: Some(&mut pattern),
                values: &mut scratch,
                cursor: 0,
            },
        );
        dae.structure.path_pattern = pattern;
        dae
    }

    /// Number of path constraints (the row table in `rows`).
    fn n_path(&self) -> usize {
        rows::MUSCLE + 2 * self.system.n_muscles() + 4
    }

    pub fn n_muscles_total(&self) -> usize {
        2 * self.system.n_muscles()
    }

    /// Evaluate the skeleton and muscles at one point: everything the path constraints and
    /// the criteria need (see [`crate::point::point_state`]).
    fn point_state<'a>(&'a self, x: &'a [f64]) -> PointState<'a> {
        crate::point::point_state(&self.system, &self.layout, x)
    }

    /// Path constraint values and their Jacobian entries (emitted in the pattern's order).
    fn fill_path(&self, x: &[f64], c: &mut [f64], jac: &mut Emit) -> bool {
        let ps = self.point_state(x);
        self.fill_path_with(&ps, c, jac);
        c.iter().all(|v| v.is_finite())
    }

    fn fill_path_with(&self, ps: &PointState, c: &mut [f64], jac: &mut Emit) {
        let sys = &self.system;
        let sk = &sys.skeleton;
        let l = &self.layout;
        let x = ps.x;
        let n = sys.n_muscles();
        let (q, v, a) = (l.coordinates(x), l.velocities(x), l.accelerations(x));
        // 1. Loop closure.
        for leg in Leg::BOTH {
            let li = leg as usize;
            let lc = loop_closure(sk, leg, q, v, a);
            let cols = [
                0,
                leg.first_coordinate(),
                leg.first_coordinate() + 1,
                leg.first_coordinate() + 2,
            ];
            for comp in 0..2 {
                let r = rows::LOOP_POSITION + 2 * li + comp;
                c[r] = lc.position[comp];
                for (k, &cc) in cols.iter().enumerate() {
                    jac.e(r, l.q + cc, lc.d_position[comp][k]);
                }
                let r = rows::LOOP_VELOCITY + 2 * li + comp;
                c[r] = lc.velocity[comp];
                for (k, &cc) in cols.iter().enumerate() {
                    jac.e(r, l.q + cc, lc.d_velocity_q[comp][k]);
                    jac.e(r, l.v + cc, lc.d_position[comp][k]);
                }
                let r = rows::LOOP_ACCELERATION + 2 * li + comp;
                c[r] = lc.acceleration[comp];
                for (k, &cc) in cols.iter().enumerate() {
                    jac.e(r, l.q + cc, lc.d_acceleration_q[comp][k]);
                    jac.e(r, l.v + cc, lc.d_acceleration_v[comp][k]);
                    jac.e(r, l.acc + cc, lc.d_position[comp][k]);
                }
            }
        }
        // 2. Crank.
        let lam = l.reactions(x);
        let cr = crank_residual(sk, &sys.model.load, q[0], v[0], a[0], &lam);
        c[rows::CRANK] = cr.r;
        jac.e(rows::CRANK, l.q, cr.d_theta);
        jac.e(rows::CRANK, l.v, cr.d_dtheta);
        jac.e(rows::CRANK, l.acc, cr.d_ddtheta);
        for li in 0..2 {
            for comp in 0..2 {
                jac.e(rows::CRANK, l.lambda + 2 * li + comp, cr.d_lambda[li][comp]);
            }
        }
        // 3. Leg equations of motion and 4. joint-moment definitions.
        for leg in Leg::BOTH {
            let li = leg as usize;
            let i0 = leg.first_coordinate();
            let tau = [
                x[l.tau + 3 * li],
                x[l.tau + 3 * li + 1],
                x[l.tau + 3 * li + 2],
            ];
            let res = leg_residual(
                sk,
                &leg_angles(q, leg),
                &leg_angles(v, leg),
                &leg_angles(a, leg),
                lam[li],
                &tau,
            );
            for k in 0..3 {
                let r = rows::LEG_EOM + 3 * li + k;
                c[r] = res.r[k];
                for j in 0..3 {
                    jac.e(r, l.q + i0 + j, res.d_q[k][j]);
                    jac.e(r, l.v + i0 + j, res.d_v[k][j]);
                    jac.e(r, l.acc + i0 + j, res.d_a[k][j]);
                }
                jac.e(r, l.lambda + 2 * li, res.d_lambda[k][0]);
                jac.e(r, l.lambda + 2 * li + 1, res.d_lambda[k][1]);
                for j in 0..3 {
                    if JOINT_MAP[j][k] != 0.0 {
                        jac.e(r, l.tau + 3 * li + j, -JOINT_MAP[j][k]);
                    }
                }
            }
            let (mp, dmp) = &ps.passive[li];
            for j in 0..3 {
                let r = rows::TORQUE + 3 * li + j;
                let mut val = tau[j] - mp[j];
                let mut dpsi = [0.0; 3];
                for k in 0..3 {
                    for i in 0..3 {
                        dpsi[k] -= dmp[j][i] * JOINT_MAP[i][k];
                    }
                }
                for &m in &self.joint_muscles[j] {
                    let id = sys.muscle_id(leg, m);
                    let path = &ps.paths[li][m];
                    let ev = &ps.muscles[id];
                    val -= path.moment_arm[j] * ev.tendon_force;
                    for k in 0..3 {
                        // d(r_j F)/dψ_k = r_j' B[j][k] F + r_j dF/dL ∂L/∂ψ_k
                        let dl = crate::point::length_psi_derivative(path, k);
                        dpsi[k] -=
                            path.moment_arm_derivative[j] * JOINT_MAP[j][k] * ev.tendon_force
                                + path.moment_arm[j] * ev.d_tendon_force[1] * dl;
                    }
                }
                c[r] = val;
                jac.e(r, l.tau + 3 * li + j, 1.0);
                for (k, d) in dpsi.iter().enumerate() {
                    jac.e(r, l.q + i0 + k, *d);
                }
                for &m in &self.joint_muscles[j] {
                    let id = sys.muscle_id(leg, m);
                    jac.e(
                        r,
                        l.fibre_length + id,
                        -ps.paths[li][m].moment_arm[j] * ps.muscles[id].d_tendon_force[0],
                    );
                }
            }
        }
        // 5. Muscle equilibrium.
        for id in 0..2 * n {
            let (li, m) = (id / n, id % n);
            let r = rows::MUSCLE + id;
            let ev = &ps.muscles[id];
            c[r] = ev.residual;
            jac.e(r, l.activation + id, ev.d_residual[0]);
            jac.e(r, l.fibre_length + id, ev.d_residual[1]);
            jac.e(r, l.fibre_velocity + id, ev.d_residual[2]);
            for &k in &self.muscle_psi[m] {
                jac.e(
                    r,
                    psi_column(l, li, k),
                    ev.d_residual[3] * crate::point::length_psi_derivative(&ps.paths[li][m], k),
                );
            }
        }
        // 6. Joint ranges (knee, ankle) per leg.
        let r0 = rows::MUSCLE + 2 * n;
        for li in 0..2 {
            let base = psi_column(l, li, 0);
            c[r0 + 2 * li] = x[base] - x[base + 1];
            jac.e(r0 + 2 * li, base, 1.0);
            jac.e(r0 + 2 * li, base + 1, -1.0);
            c[r0 + 2 * li + 1] = x[base + 2] - x[base + 1];
            jac.e(r0 + 2 * li + 1, base + 2, 1.0);
            jac.e(r0 + 2 * li + 1, base + 1, -1.0);
        }
    }

    /// Names of the local variables.
    pub fn local_variable_name(&self, j: usize) -> String {
        let l = &self.layout;
        let q_names = [
            "theta",
            "psi_thigh_r",
            "psi_shank_r",
            "psi_foot_r",
            "psi_thigh_l",
            "psi_shank_l",
            "psi_foot_l",
        ];
        let sys = &self.system;
        let (block, k) = l.block_of(j);
        match block {
            PointBlock::Coordinate => format!("q[{}]", q_names[k]),
            PointBlock::Velocity => format!("v[{}]", q_names[k]),
            PointBlock::Acceleration => format!("acc[{}]", q_names[k]),
            PointBlock::Reaction => format!("lambda[{}]", ["r_x", "r_y", "l_x", "l_y"][k]),
            PointBlock::JointMoment => format!(
                "tau[{}]",
                ["hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"][k]
            ),
            PointBlock::Activation => format!("activation[{}]", sys.muscle_label(k)),
            PointBlock::FibreLength => format!("fibre_length[{}]", sys.muscle_label(k)),
            PointBlock::FibreVelocity => format!("fibre_velocity[{}]", sys.muscle_label(k)),
            PointBlock::Excitation => format!("excitation[{}]", sys.muscle_label(k)),
        }
    }
}

/// Names of the point variables of the pedaling DAE for a system (see [`PedalingDae`]).
pub fn variable_names(sys: &System) -> Vec<String> {
    let dae = PedalingDae::new(sys.clone(), Vec::new());
    (0..dae.layout.n_vars)
        .map(|j| dae.local_variable_name(j))
        .collect()
}

impl PedalingDae {
    /// Bounds of the path constraints: equalities, except the knee and ankle angles' ranges.
    fn path_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let np = self.n_path();
        let mut lo = vec![0.0; np];
        let mut hi = vec![0.0; np];
        let r = self.system.model.path_ranges;
        for li in 0..2 {
            lo[np - 4 + 2 * li] = r[1][0];
            hi[np - 4 + 2 * li] = r[1][1];
            lo[np - 3 + 2 * li] = r[2][0];
            hi[np - 3 + 2 * li] = r[2][1];
        }
        (lo, hi)
    }

    /// Bounds on every point's variables.
    fn variable_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let l = &self.layout;
        let nv = l.n_vars;
        let mut lo = vec![f64::NEG_INFINITY; nv];
        let mut hi = vec![f64::INFINITY; nv];
        let pi = std::f64::consts::PI;
        let sys = &self.system;
        lo[l.q] = -1.0;
        hi[l.q] = 2.0 * pi + 1.0;
        let hip = sys.model.path_ranges[0];
        for li in 0..2 {
            let c = psi_column(l, li, 0);
            lo[c] = hip[0] + sys.model.pelvis_angle;
            hi[c] = hip[1] + sys.model.pelvis_angle;
            for k in 1..3 {
                lo[c + k] = -pi;
                hi[c + k] = pi;
            }
        }
        for j in 0..7 {
            lo[l.v + j] = -VELOCITY_BOUND;
            hi[l.v + j] = VELOCITY_BOUND;
            lo[l.acc + j] = -ACCELERATION_BOUND;
            hi[l.acc + j] = ACCELERATION_BOUND;
        }
        for j in 0..4 {
            lo[l.lambda + j] = -PEDAL_FORCE_BOUND;
            hi[l.lambda + j] = PEDAL_FORCE_BOUND;
        }
        for j in 0..6 {
            lo[l.tau + j] = -JOINT_MOMENT_BOUND;
            hi[l.tau + j] = JOINT_MOMENT_BOUND;
        }
        for id in 0..l.n_muscles {
            let umin = sys.model.muscles[id % sys.n_muscles()].min_excitation;
            lo[l.activation + id] = umin;
            hi[l.activation + id] = 1.0;
            // The fibre's own limit where it is tighter (pennated fibres: the maximum
            // pennation angle, `MuscleParams::min_fibre_length`).
            lo[l.fibre_length + id] = FIBRE_LENGTH_BOUNDS[0]
                .max(sys.model.muscles[id % sys.n_muscles()].min_fibre_length());
            hi[l.fibre_length + id] = FIBRE_LENGTH_BOUNDS[1];
            lo[l.fibre_velocity + id] = -FIBRE_VELOCITY_BOUND;
            hi[l.fibre_velocity + id] = FIBRE_VELOCITY_BOUND;
            lo[l.excitation + id] = umin;
            hi[l.excitation + id] = 1.0;
        }
        (lo, hi)
    }
}

impl Dae for PedalingDae {
    fn structure(&self) -> &DaeStructure {
        &self.structure
    }
    fn evaluate(&self, x: &[f64], out: &mut PointOutput) -> bool {
        if x.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let l = &self.layout;
        let sys = &self.system;
        let n = sys.n_muscles();
        let ps = self.point_state(x);
        self.fill_path_with(
            &ps,
            &mut out.path,
            &mut Emit {
                pattern: None,
                values: &mut out.path_jacobian,
                cursor: 0,
            },
        );
        // Derivatives of the states.
        let f = &mut out.derivatives;
        let dj = &mut out.derivative_jacobian;
        f[0] = x[l.v];
        f[1] = x[l.v + 3];
        f[2] = x[l.v + 6];
        f[3] = x[l.acc];
        f[4] = x[l.acc + 3];
        f[5] = x[l.acc + 6];
        dj[..6].fill(1.0);
        let nt = 2 * n;
        for i in 0..nt {
            let mp = &sys.model.muscles[i % n];
            let (r, du, da) = activation_rate(
                x[l.excitation + i],
                x[l.activation + i],
                mp.activation_time,
                mp.deactivation_time,
            );
            f[6 + i] = r;
            dj[6 + 2 * i] = du;
            dj[6 + 2 * i + 1] = da;
            f[6 + nt + i] = x[l.fibre_velocity + i];
            dj[6 + 2 * nt + i] = 1.0;
        }
        // Integrands.
        for (k, t) in self.terms.iter().enumerate() {
            out.integrands[k] = t.term.integrand(&ps, &mut out.integrand_gradients[k]);
        }
        let k = self.terms.len();
        let (p, dp) = sys.model.load.power(x[l.v]);
        out.integrands[k] = p;
        out.integrand_gradients[k][0] = dp;
        out.path.iter().all(|v| v.is_finite()) && out.integrands.iter().all(|v| v.is_finite())
    }
    fn hessian_values(
        &self,
        x: &[f64],
        w_path: &[f64],
        w_der: &[f64],
        w_int: &[f64],
        out: &mut [f64],
    ) -> bool {
        self.hessian_at(x, w_path, w_der, w_int, out)
    }
    fn variable_name(&self, j: usize) -> String {
        self.local_variable_name(j)
    }
    fn path_name(&self, r: usize) -> String {
        let n = self.system.n_muscles();
        let side = |i: usize| if i == 0 { "right" } else { "left" };
        match r {
            0..=3 => format!(
                "loop closure position {} {}",
                side(r / 2),
                ["x", "y"][r % 2]
            ),
            4..=7 => format!(
                "loop closure velocity {} {}",
                side((r - 4) / 2),
                ["x", "y"][r % 2]
            ),
            8..=11 => format!(
                "loop closure acceleration {} {}",
                side((r - 8) / 2),
                ["x", "y"][r % 2]
            ),
            12 => "crank equation of motion".into(),
            13..=18 => format!(
                "equation of motion {} {}",
                side((r - 13) / 3),
                ["thigh", "shank", "foot"][(r - 13) % 3]
            ),
            19..=24 => format!(
                "joint moment definition {} {}",
                side((r - 19) / 3),
                ["hip", "knee", "ankle"][(r - 19) % 3]
            ),
            _ if r < rows::MUSCLE + 2 * n => format!(
                "force equilibrium {}",
                self.system.muscle_label(r - rows::MUSCLE)
            ),
            _ => {
                let k = r - rows::MUSCLE - 2 * n;
                format!(
                    "{} range {}",
                    ["knee flexion", "ankle dorsiflexion"][k % 2],
                    side(k / 2)
                )
            }
        }
    }
    fn integrand_name(&self, r: usize) -> String {
        if r < self.terms.len() {
            self.terms[r].term.name()
        } else {
            "ergometer power".into()
        }
    }
    fn variable_scale(&self, j: usize) -> f64 {
        match self.layout.block_of(j).0 {
            PointBlock::Coordinate => 1.0,
            PointBlock::Velocity => 10.0,
            PointBlock::Acceleration => 100.0,
            PointBlock::Reaction => 300.0,
            PointBlock::JointMoment => 50.0,
            PointBlock::Activation | PointBlock::FibreLength => 1.0,
            PointBlock::FibreVelocity => 5.0,
            PointBlock::Excitation => 1.0,
        }
    }
    fn path_scale(&self, r: usize) -> f64 {
        let n = self.system.n_muscles();
        match r {
            0..=3 => 0.1,
            4..=7 => 1.0,
            8..=11 => 10.0,
            12..=24 => 10.0,
            _ if r < rows::MUSCLE + 2 * n => 1.0,
            _ => 1.0,
        }
    }
}
