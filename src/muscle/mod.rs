//! Hill-type muscle (Umberger, Gerritsen & Martin 2003): activation dynamics, contraction
//! dynamics, energetics. Every function the optimiser differentiates has its first and second
//! derivatives beside it, in the same file, and is tested there against central finite
//! differences: the curves one file each in [`curves`], the pennation geometry in
//! [`pennation`], the equilibrium residual, tendon force and force rate in [`contraction`],
//! the metabolic rate in [`energetics`]. The tests below exercise the contraction model and
//! the energetics as a whole.

pub mod activation;
pub mod contraction;
pub mod curves;
pub mod energetics;
pub mod pennation;

#[cfg(test)]
pub(crate) mod tests {
    use super::contraction::{evaluate, isometric_fibre_length, solve_fibre_velocity};
    use super::energetics::{EnergeticsInput, exact, smoothed};
    use crate::finite_diff::{DerivativeStats, fd_reference};
    use crate::model::{EnergeticsParams, MuscleParams, PathPolynomial};

    /// Deterministic pseudo-random numbers in [0, 1) for the muscle model's tests (no RNG
    /// dependency in unit tests).
    pub(crate) fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(crate) fn test_muscle(pennation: f64) -> MuscleParams {
        MuscleParams {
            name: "TEST".into(),
            max_force: 2500.0,
            optimal_length: 0.06,
            tendon_slack_length: 0.39,
            pennation,
            fast_twitch: 0.5,
            width: 0.8,
            max_velocity: 12.0,
            arel: 0.3,
            brel: 3.6,
            eccentric_asymptote: 1.5,
            eccentric_slope_factor: 2.0,
            tendon_strain: 0.049,
            parallel_slack: 1.0,
            parallel_strain: 0.7,
            damping: 0.01,
            activation_time: 0.0565,
            deactivation_time: 0.062,
            mass: 2500.0 / 0.25e6 * 1059.7 * 0.06,
            volume: 2500.0 * 0.06 / 0.25e6,
            min_excitation: 0.01,
            path: PathPolynomial {
                a0: 0.45,
                coefficients: [vec![], vec![0.01], vec![]],
            },
            moment_arm_scale: [1.0; 3],
        }
    }

    #[test]
    fn contraction_derivatives_random() {
        let mut st = 3u64;
        let mut stats = DerivativeStats::default();
        for &pen in &[0.0, 0.3] {
            let m = test_muscle(pen);
            for _ in 0..2000 {
                let a = 0.01 + 0.99 * lcg(&mut st);
                let l = 0.4 + 1.2 * lcg(&mut st);
                let v = -8.0 + 11.0 * lcg(&mut st);
                let lmtu = 0.39 + 0.06 * l + 0.03 * (lcg(&mut st) - 0.3);
                let e = evaluate(&m, a, l, v, lmtu);
                let x = [a, l, v, lmtu];
                for k in 0..4 {
                    let f = |y: f64| {
                        let mut z = x;
                        z[k] = y;
                        evaluate(&m, z[0], z[1], z[2], z[3])
                    };
                    // Natural scales: the tendon's smoothing corner spans ~2e-4 m of MTU length.
                    let h = if k == 3 { 1e-7 } else { 1e-5 };
                    let label = format!("d residual/d x{k} at {x:?} (pennation {pen})");
                    stats.record(
                        &label,
                        e.d_residual[k],
                        fd_reference(|y| f(y).residual, x[k], h),
                    );
                    if k == 1 || k == 3 {
                        let n = fd_reference(|y| f(y).tendon_force, x[k], h);
                        stats.record(&label, e.d_tendon_force[if k == 1 { 0 } else { 1 }], n);
                    }
                    if k < 3 {
                        stats.record(
                            &label,
                            e.d_ce_force[k],
                            fd_reference(|y| f(y).ce_force, x[k], h),
                        );
                    }
                }
            }
        }
        stats.assert_ok("contraction");
        eprintln!(
            "contraction: {} checks, worst relative error {:.2e}",
            stats.cases, stats.worst_relative_error
        );
    }

    #[test]
    fn tendon_force_rate_derivatives() {
        use super::contraction::tendon_force_rate;
        let mut st = 13u64;
        let mut stats = DerivativeStats::default();
        for &pen in &[0.0, 0.3] {
            let m = test_muscle(pen);
            for _ in 0..1000 {
                let l = 0.5 + 1.0 * lcg(&mut st);
                let v = -6.0 + 10.0 * lcg(&mut st);
                let lmtu = 0.39 + 0.06 * l + 0.03 * (lcg(&mut st) - 0.3);
                let ldot = -0.5 + lcg(&mut st);
                let x = [l, v, lmtu, ldot];
                let (fd, d) = tendon_force_rate(&m, l, v, lmtu, ldot);
                // Ḟ is the time derivative of F_SE along (l̃ + ṽ t, L + L̇ t).
                let along = fd_reference(
                    |t| evaluate(&m, 0.5, l + v * t, v, lmtu + ldot * t).tendon_force,
                    0.0,
                    1e-7,
                );
                stats.record("F_SE rate", fd, along);
                for k in 0..4 {
                    let h = if k == 2 { 1e-7 } else { 1e-5 };
                    let f = |y: f64| {
                        let mut z = x;
                        z[k] = y;
                        tendon_force_rate(&m, z[0], z[1], z[2], z[3]).0
                    };
                    stats.record(
                        &format!("dḞ/dx{k} at {x:?}"),
                        d[k],
                        fd_reference(f, x[k], h),
                    );
                }
            }
        }
        stats.assert_ok("tendon force rate");
    }

    #[test]
    fn fibre_velocity_solution_satisfies_equilibrium() {
        let m = test_muscle(0.0);
        let mut st = 5u64;
        for _ in 0..500 {
            let a = 0.01 + 0.99 * lcg(&mut st);
            let l = 0.5 + 1.0 * lcg(&mut st);
            let lmtu = 0.39 + 0.06 * l + 0.04 * (lcg(&mut st) - 0.5);
            let (v, e) = solve_fibre_velocity(&m, a, l, lmtu, 0.0);
            assert!(e.residual.abs() < 1e-10, "residual {} at v {v}", e.residual);
            let check = evaluate(&m, a, l, v, lmtu);
            assert_eq!(check.residual, e.residual);
        }
    }

    /// Far-away warm starts (a forward simulation carries the last velocity over, which can be
    /// tens of L_opt/s after a rejected integrator step) must not make Newton cycle on the
    /// S-shaped residual.
    #[test]
    fn fibre_velocity_solution_from_far_guesses() {
        let m = test_muscle(0.0);
        let mut st = 9u64;
        for _ in 0..500 {
            let a = 0.01 + 0.2 * lcg(&mut st);
            let l = 0.6 + 0.7 * lcg(&mut st);
            // Tendon near slack (F_SE below ~0.1 F_max): the residual is S-shaped in ṽ.
            let lmtu = 0.39 * (1.0 + 0.049 * 0.3 * lcg(&mut st)) + 0.06 * l;
            let guess = 200.0 * (lcg(&mut st) - 0.5);
            let (v, e) = solve_fibre_velocity(&m, a, l, lmtu, guess);
            assert!(
                e.residual.abs() < 1e-10,
                "residual {} at v {v} from guess {guess}",
                e.residual
            );
        }
    }

    /// Guesses far out on the flat ends of the force–velocity curve (where the residual's
    /// slope can round to the wrong sign), at every activation: the solve never panics and
    /// finds the root. (An annealing run of Study One met such a guess after a rejected
    /// integrator step; the first version of the unbracketed Newton phase then built an
    /// inverted bracket.)
    #[test]
    fn fibre_velocity_solution_from_extreme_guesses() {
        for pennation in [0.0, 0.3] {
            let m = test_muscle(pennation);
            let mut st = 17u64;
            for _ in 0..400 {
                let a = 0.01 + 0.99 * lcg(&mut st);
                let l = 0.5 + 1.0 * lcg(&mut st);
                let lmtu = 0.39 * (1.0 + 0.049 * lcg(&mut st)) + 0.06 * l;
                let magnitude = 10f64.powf(1.0 + 5.0 * lcg(&mut st));
                let guess = if lcg(&mut st) < 0.5 {
                    -magnitude
                } else {
                    magnitude
                };
                let (v, e) = solve_fibre_velocity(&m, a, l, lmtu, guess);
                assert!(
                    v.is_finite() && e.residual.abs() < 1e-10,
                    "residual {} at v {v} from guess {guess} (a {a}, l {l}, L_MTU {lmtu})",
                    e.residual
                );
            }
        }
    }

    /// A state with no equilibrium at all — the fibre length an integrator's trial stage
    /// produced in a Study One annealing run (l̃ = −122.6, from a guess of −5.3e5 L_opt/s) —
    /// returns a result whose residual the simulator rejects, and does not panic. (The first
    /// version of the unbracketed Newton phase took a step of the wrong sign there and built
    /// an inverted bracket, which `f64::clamp` turned into a panic.)
    #[test]
    fn fibre_velocity_without_equilibrium_is_reported_not_a_panic() {
        for pennation in [0.0, 0.3] {
            let m = test_muscle(pennation);
            let (v, e) = solve_fibre_velocity(&m, 0.0328, -122.6, 0.267, -527403.5);
            assert!(
                !v.is_finite() || e.residual.abs() > 1e-8 || !e.residual.is_finite(),
                "a root at v {v} (residual {}) for a negative fibre length",
                e.residual
            );
        }
    }

    #[test]
    fn isometric_length_is_equilibrium() {
        let m = test_muscle(0.0);
        let l = isometric_fibre_length(&m, 1.0, 0.455).unwrap();
        assert!(evaluate(&m, 1.0, l, 0.0, 0.455).residual.abs() < 1e-9);
        // Tendon stretch at F ≈ F_max·F_iso is near 4.9 % of slack.
        let e = evaluate(&m, 1.0, l, 0.0, 0.455);
        assert!(e.tendon_force > 0.0);
    }

    #[test]
    fn smoothed_energetics_derivatives_and_closeness() {
        let m = test_muscle(0.0);
        let en = EnergeticsParams {
            aerobic_scaling: 1.5,
            basal_heat_rate: 1.0,
        };
        let mut st = 9u64;
        let mut stats = DerivativeStats::default();
        let mut max_diff: f64 = 0.0;
        for _ in 0..3000 {
            let u = 0.01 + 0.99 * lcg(&mut st);
            let a = 0.01 + 0.99 * lcg(&mut st);
            let l = 0.5 + 1.0 * lcg(&mut st);
            let v = -8.0 + 11.0 * lcg(&mut st);
            let c = evaluate(&m, a, l, v, 0.45);
            let input = EnergeticsInput {
                excitation: u,
                activation: a,
                l_norm: l,
                v_norm: v,
                ce_force: c.ce_force,
                fiso: c.fiso,
                d_fiso: c.d_fiso,
            };
            let (rate, grad) = smoothed(&m, &en, &input);
            let x = [u, a, l, v, c.ce_force];
            for k in 0..5 {
                let f = |y: f64| {
                    let mut z = x;
                    z[k] = y;
                    // Keep F_iso consistent with l̃ when l̃ is perturbed.
                    let (fiso, dfiso) = super::curves::ForceLength::of(&m).eval1(z[2]);
                    let inp = EnergeticsInput {
                        excitation: z[0],
                        activation: z[1],
                        l_norm: z[2],
                        v_norm: z[3],
                        ce_force: z[4],
                        fiso,
                        d_fiso: dfiso,
                    };
                    smoothed(&m, &en, &inp).0.total
                };
                if k == 2 && (l - 1.0).abs() < 1e-4 {
                    continue; // h(l̃) is C¹ only at l̃ = 1
                }
                let h = if k == 4 { 1e-3 } else { 1e-5 };
                stats.record(
                    &format!("dE/dx{k} at {x:?}"),
                    grad[k],
                    fd_reference(f, x[k], h),
                );
            }
            let ex = exact(&m, &en, &input);
            let scale = ex.activation_maintenance + ex.shortening_lengthening.abs() + ex.work.abs();
            let d = (ex.total - rate.total).abs() / scale;
            max_diff = max_diff.max(d);
        }
        stats.assert_ok("smoothed energetics");
        eprintln!(
            "energetics: {} checks, worst relative error {:.2e}",
            stats.cases, stats.worst_relative_error
        );
        // Pointwise, the smoothed rate stays within 2 % of the exact one relative to the size of
        // its parts (heat + |work|); the largest gaps are at u ≈ a and low activation, where the
        // recruitment smoothing (width 0.002) shifts A by up to 0.001.
        eprintln!(
            "energetics: max pointwise difference smoothed vs exact {:.2} %",
            100.0 * max_diff
        );
        assert!(
            max_diff < 0.02,
            "max relative difference smoothed vs exact {max_diff:.3}"
        );
    }

    #[test]
    fn energetics_known_values() {
        // Isometric, full excitation and activation at optimal length: AM = 1.5 m (1.28·50+25).
        let m = test_muscle(0.0);
        let en = EnergeticsParams {
            aerobic_scaling: 1.5,
            basal_heat_rate: 1.0,
        };
        let inp = EnergeticsInput {
            excitation: 1.0,
            activation: 1.0,
            l_norm: 1.0,
            v_norm: 0.0,
            ce_force: 2500.0,
            fiso: 1.0,
            d_fiso: 0.0,
        };
        let r = exact(&m, &en, &inp);
        assert!((r.activation_maintenance - 1.5 * m.mass * 89.0).abs() < 1e-9);
        assert_eq!(r.shortening_lengthening, 0.0);
        assert_eq!(r.work, 0.0);
        // Shortening at 2 L_opt/s: ST heat 0.5·(100/v_ST)·2 + FT heat 0.5·(153/12)·2, times S m.
        let inp = EnergeticsInput {
            v_norm: -2.0,
            ..inp
        };
        let r = exact(&m, &en, &inp);
        let vst = 12.0 * 0.05f64.powf(0.3);
        let expect = 1.5 * m.mass * (0.5 * 100.0 / vst * 2.0 + 0.5 * 153.0 / 12.0 * 2.0);
        assert!((r.shortening_lengthening - expect).abs() < 1e-9);
        assert!((r.work - 2500.0 * 2.0 * 0.06).abs() < 1e-9);
    }
}
