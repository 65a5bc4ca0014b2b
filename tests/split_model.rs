//! Tests of `pedalopt split-model` (SPEC §4): the derivatives it relies on (against central
//! finite differences), the plan of each split, volume equality, the fit as reported, the
//! shipped variant models and the error for a model without the muscle.

mod support;

use pedalopt::finite_diff::{DerivativeStats, fd_reference};
use pedalopt::model::{Model, MuscleParams};
use pedalopt::muscle::contraction::{
    evaluate, isometric_fibre_length, isometric_solution, parameter_sensitivities,
};
use pedalopt::nlp::NlpProblem;
use pedalopt::split::{self, PostureGrid, PostureSet, SplitError, SplitOptions, TorqueFitProblem};
use std::path::PathBuf;
use std::sync::OnceLock;
use support::scratch::Scratch;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn standard_text() -> &'static str {
    static T: OnceLock<String> = OnceLock::new();
    T.get_or_init(|| {
        std::fs::read_to_string(root().join("models/standard.toml"))
            .expect("standard model readable")
    })
}

fn standard() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        Model::from_toml_str(standard_text(), "models/standard.toml").expect("standard model loads")
    })
}

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn with_params(m: &MuscleParams, p: [f64; 3]) -> MuscleParams {
    let mut m = m.clone();
    m.max_force = p[0];
    m.optimal_length = p[1];
    m.tendon_slack_length = p[2];
    m
}

/// ∂(residual, tendon force)/∂(F_max, L_opt, L_slack) of the contraction model at random
/// states, pennation 0 and 0.3, against central differences.
#[test]
fn parameter_sensitivities_match_finite_differences() {
    let mut st = 17u64;
    let mut stats = DerivativeStats::default();
    for base in &standard().muscles {
        for &pen in &[0.0, 0.3] {
            let mut m = base.clone();
            m.pennation = pen;
            for _ in 0..300 {
                let a = 0.01 + 0.99 * lcg(&mut st);
                let l = 0.4 + 1.2 * lcg(&mut st);
                let v = -6.0 + 9.0 * lcg(&mut st);
                // MTU lengths around the tendon's working range (slack to beyond F_max stretch).
                let lmtu = m.optimal_length * l * (1.0 - 0.5 * pen * pen)
                    + m.tendon_slack_length * (1.0 + 0.06 * lcg(&mut st) - 0.005);
                let s = parameter_sensitivities(&m, l, lmtu);
                let p0 = [m.max_force, m.optimal_length, m.tendon_slack_length];
                for q in 0..3 {
                    let h = 1e-6 * p0[q];
                    let f = |y: f64| {
                        let mut p = p0;
                        p[q] = y;
                        evaluate(&with_params(&m, p), a, l, v, lmtu)
                    };
                    let label = format!(
                        "{} pen {pen} d/dp{q} at a {a:.3} l {l:.3} v {v:.3} L {lmtu:.5}",
                        m.name
                    );
                    stats.record(
                        &label,
                        s.d_residual[q],
                        fd_reference(|y| f(y).residual, p0[q], h),
                    );
                    stats.record(
                        &label,
                        s.d_tendon_force[q],
                        fd_reference(|y| f(y).tendon_force, p0[q], h),
                    );
                }
            }
        }
    }
    stats.assert_ok("parameter sensitivities");
    eprintln!(
        "parameter sensitivities: {} checks, worst relative error {:.2e}",
        stats.cases, stats.worst_relative_error
    );
}

/// Implicit differentiation of the isometric equilibrium against finite differences of the
/// re-solved equilibrium.
#[test]
fn isometric_solution_derivatives_match_finite_differences() {
    let mut st = 23u64;
    let mut stats = DerivativeStats::default();
    let mut checked = 0;
    for base in &standard().muscles {
        for _ in 0..60 {
            let l_target = 0.45 + 0.9 * lcg(&mut st);
            let lmtu = base.optimal_length * l_target
                + base.tendon_slack_length * (1.0 + 0.03 * lcg(&mut st));
            let a = if lcg(&mut st) < 0.5 {
                1.0
            } else {
                0.05 + 0.9 * lcg(&mut st)
            };
            let Some(sol) = isometric_solution(base, a, lmtu) else {
                continue;
            };
            checked += 1;
            // Consistency with the solver the strength module uses.
            let l = isometric_fibre_length(base, a, lmtu).unwrap();
            assert_eq!(l, sol.l_norm);
            assert_eq!(
                evaluate(base, a, l, 0.0, lmtu).tendon_force,
                sol.tendon_force
            );
            let x0 = [
                base.max_force,
                base.optimal_length,
                base.tendon_slack_length,
                lmtu,
            ];
            for q in 0..4 {
                let h = 1e-5 * x0[q];
                let f = |y: f64| {
                    let mut x = x0;
                    x[q] = y;
                    isometric_solution(&with_params(base, [x[0], x[1], x[2]]), a, x[3])
                        .expect("equilibrium nearby")
                };
                let label = format!(
                    "{} d/dx{q} at a {a:.3} L {lmtu:.5} (l {:.3})",
                    base.name, sol.l_norm
                );
                stats.record(
                    &label,
                    sol.d_l_norm[q],
                    fd_reference(|y| f(y).l_norm, x0[q], h),
                );
                stats.record(
                    &label,
                    sol.d_tendon_force[q],
                    fd_reference(|y| f(y).tendon_force, x0[q], h),
                );
            }
            assert_eq!(
                sol.d_l_norm[0], 0.0,
                "the equilibrium fibre length does not depend on F_max"
            );
        }
    }
    assert!(checked > 300, "only {checked} equilibria found");
    stats.assert_ok("isometric solution");
    eprintln!(
        "isometric solution: {} checks, worst relative error {:.2e}",
        stats.cases, stats.worst_relative_error
    );
}

fn coarse_problem(muscle: &str) -> (TorqueFitProblem, Vec<f64>) {
    let grid = PostureGrid::over_path_ranges(standard(), 15.0);
    let plan = split::plan(standard(), muscle, &grid).unwrap();
    let start = split::start_values(standard(), &plan, &grid);
    let text = split::variant_document(
        standard_text(),
        &plan,
        &start,
        &split::VariantTexts::start(&plan, "test", "models/standard.toml", "test"),
    )
    .unwrap();
    let variant = Model::from_toml_str(&text, "variant").unwrap();
    let limits = vec![[0.4, 1.5]; plan.fitted_names().len()];
    let p = TorqueFitProblem::new(
        standard(),
        &variant,
        &grid,
        &plan.fitted_names(),
        &split::replaced_group(&plan),
        &start,
        &Default::default(),
        &limits,
    )
    .unwrap();
    let n = p.num_variables();
    (p, vec![1.0; n])
}

/// Objective gradient and constraint Jacobian of the fit problem (in the NLP's variables, as
/// Ipopt sees them) against central differences, at the start and at perturbed points.
#[test]
fn fit_problem_derivatives_match_finite_differences() {
    let mut st = 31u64;
    for muscle in ["RECT", "HAMS", "GAST"] {
        let (p, x0) = coarse_problem(muscle);
        let n = p.num_variables();
        let m = p.num_constraints();
        let structure = p.jacobian_structure();
        let mut stats = DerivativeStats::default();
        for trial in 0..5 {
            let x: Vec<f64> = x0
                .iter()
                .map(|v| {
                    if trial == 0 {
                        *v
                    } else {
                        v * (1.0 + 0.2 * (lcg(&mut st) - 0.5))
                    }
                })
                .collect();
            let mut q = p.clone();
            let mut grad = vec![0.0; n];
            assert!(q.objective_gradient(&x, true, &mut grad));
            let mut jac = vec![0.0; structure.len()];
            assert!(q.jacobian_values(&x, false, &mut jac));
            let mut dense = vec![0.0; m * n];
            for (k, &(r, c)) in structure.iter().enumerate() {
                dense[r * n + c] += jac[k];
            }
            for j in 0..n {
                let at = |y: f64| {
                    let mut z = x.clone();
                    z[j] = y;
                    z
                };
                let r = fd_reference(|y| p.evaluate(&p.physical(&at(y))).objective, x[j], 1e-5);
                stats.record(&format!("{muscle} dJ/dx{j} trial {trial}"), grad[j], r);
                for i in 0..m {
                    let r = fd_reference(
                        |y| {
                            let mut g = vec![0.0; m];
                            assert!(p.clone().constraints(&at(y), true, &mut g));
                            g[i]
                        },
                        x[j],
                        1e-5,
                    );
                    stats.record(
                        &format!("{muscle} dg{i}/dx{j} trial {trial}"),
                        dense[i * n + j],
                        r,
                    );
                }
            }
        }
        stats.assert_ok(&format!("{muscle} fit problem"));
        eprintln!(
            "{muscle} fit problem: {} checks, worst relative error {:.2e}",
            stats.cases, stats.worst_relative_error
        );
    }
}

/// The physical gradient of the fit objective (F_max, L_opt, L_slack) against central
/// differences, on the one-joint curves as well (action masks).
#[test]
fn fit_objective_gradient_on_curves() {
    let grid = PostureGrid::new(standard(), 10.0, PostureSet::Curves);
    for muscle in ["RECT", "GAST"] {
        let plan = split::plan(standard(), muscle, &grid).unwrap();
        let start = split::start_values(standard(), &plan, &grid);
        let text = split::variant_document(
            standard_text(),
            &plan,
            &start,
            &split::VariantTexts::start(&plan, "t", "o", "c"),
        )
        .unwrap();
        let variant = Model::from_toml_str(&text, "variant").unwrap();
        let limits = vec![[0.4, 1.5]; plan.fitted_names().len()];
        let p = TorqueFitProblem::new(
            standard(),
            &variant,
            &grid,
            &plan.fitted_names(),
            &split::replaced_group(&plan),
            &start,
            &Default::default(),
            &limits,
        )
        .unwrap();
        let p0 = start.concat();
        let e = p.evaluate(&p0);
        let mut stats = DerivativeStats::default();
        for j in 0..p0.len() {
            let r = fd_reference(
                |y| {
                    let mut z = p0.clone();
                    z[j] = y;
                    p.evaluate(&z).objective
                },
                p0[j],
                1e-5 * p0[j],
            );
            stats.record(&format!("{muscle} dJ/dp{j}"), e.gradient[j], r);
        }
        stats.assert_ok(&format!("{muscle} curve objective"));
    }
}

#[test]
fn plans_of_the_three_splits() {
    let grid = PostureGrid::over_path_ranges(standard(), 5.0);
    let expect = [
        ("RECT", ["RECT_HIP", "RECT_KNEE"], ["PSOA", "VAST"]),
        ("HAMS", ["HAMS_HIP", "HAMS_KNEE"], ["GMAX", "BFSH"]),
        ("GAST", ["GAST_KNEE", "GAST_ANKLE"], ["BFSH", "SOLE"]),
    ];
    let mut st = 41u64;
    for (muscle, new, partners) in expect {
        let plan = split::plan(standard(), muscle, &grid).unwrap();
        assert_eq!(plan.new_names, new.map(String::from));
        assert_eq!(
            plan.partners
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>(),
            partners
        );
        assert!((plan.a0[0] + plan.a0[1] - plan.original_a0).abs() < 1e-15);
        let start = split::start_values(standard(), &plan, &grid);
        let text = split::variant_document(
            standard_text(),
            &plan,
            &start,
            &split::VariantTexts::start(&plan, "t", "o", "c"),
        )
        .unwrap();
        let variant =
            Model::from_toml_str(&text, "variant").expect("the unfitted variant validates");
        assert_eq!(variant.muscles.len(), 10);
        let orig = &standard().muscles[standard().muscle_index(muscle).unwrap()];
        let (p, d) = (
            &variant.muscles[plan.index],
            &variant.muscles[plan.index + 1],
        );
        assert_eq!((p.name.as_str(), d.name.as_str()), (new[0], new[1]));
        // Moment arms are the original's; the two MTU lengths add up to the original's.
        for _ in 0..50 {
            let beta = [0, 1, 2].map(|j| {
                let r = standard().path_ranges[j];
                r[0] + (r[1] - r[0]) * lcg(&mut st)
            });
            let (vo, vp, vd) = (
                orig.path.evaluate(&beta),
                p.path.evaluate(&beta),
                d.path.evaluate(&beta),
            );
            assert!((vp.length + vd.length - vo.length).abs() < 1e-12);
            for j in 0..3 {
                assert!((vp.moment_arm[j] + vd.moment_arm[j] - vo.moment_arm[j]).abs() < 1e-15);
            }
            assert!(
                vp.moment_arm[plan.joints[1] as usize] == 0.0
                    && vd.moment_arm[plan.joints[0] as usize] == 0.0
            );
        }
        // Least squares: the new lengths are half the original's on average over the grid.
        let mean_diff: f64 = (0..grid.len())
            .map(|i| p.path.length(&grid.posture(i)) - 0.5 * orig.path.length(&grid.posture(i)))
            .sum::<f64>()
            / grid.len() as f64;
        assert!(
            mean_diff.abs() < 1e-12,
            "{muscle}: mean(L_P − L/2) = {mean_diff}"
        );
        // The start keeps the volume.
        let vol: f64 = start.iter().map(|v| v[0] * v[1]).sum();
        let target: f64 = split::replaced_group(&plan)
            .iter()
            .map(|n| {
                let m = &standard().muscles[standard().muscle_index(n).unwrap()];
                m.max_force * m.optimal_length
            })
            .sum();
        assert!((vol / target - 1.0).abs() < 1e-12);
    }
    // HAMS's knee moment arm turns negative at deep flexion (geometry of the standard model).
    let plan = split::plan(standard(), "HAMS", &grid).unwrap();
    assert!(
        plan.notes
            .iter()
            .any(|n| n.starts_with("HAMS's knee moment arm changes sign")),
        "{:?}",
        plan.notes
    );
}

/// The split of the standard model with options `o`.
fn split_standard(o: &SplitOptions) -> split::SplitOutcome {
    split::split_model(
        standard(),
        standard_text(),
        "models/standard.toml",
        "test",
        o,
    )
    .unwrap()
}

/// A coarse fit of every split: converges, keeps the volume, writes a valid model, and the
/// RMS it reports is what `joint_strength` gives on the written model.
#[test]
fn coarse_fits_are_consistent() {
    for muscle in ["RECT", "HAMS", "GAST"] {
        let mut o = SplitOptions::new(muscle);
        o.postures = PostureSet::Grid;
        o.grid_step_deg = 10.0;
        o.starts = 2;
        let out = split_standard(&o);
        assert!(out.converged(), "{muscle}: {:?}", out.status);
        assert_eq!(out.model.name, format!("{}10", muscle.to_lowercase()));
        assert_eq!(out.model.muscles.len(), 10);
        // Volume equality (the constraint is linear in the NLP's variables).
        let dv = (out.volume[1] - out.volume[0]) / out.volume[0];
        assert!(
            dv.abs() < 1e-9,
            "{muscle}: relative volume difference {dv:e}"
        );
        assert!(
            (split::total_volume(&out.model) - split::total_volume(standard())).abs()
                < 1e-9 * out.volume[0]
        );
        // The text loads, validates and is the model reported.
        let reloaded = Model::from_toml_str(&out.model_text, "written").unwrap();
        assert_eq!(reloaded.file, out.model.file);
        // The fit's own RMS (written into the sources) equals joint_strength's on the model.
        let grid = PostureGrid::over_path_ranges(standard(), 10.0);
        let plan = &out.plan;
        let text = split::variant_document(
            standard_text(),
            plan,
            &out.fitted.iter().map(|f| f.fitted).collect::<Vec<_>>(),
            &split::VariantTexts::start(plan, "t", "o", "c"),
        )
        .unwrap();
        let variant = Model::from_toml_str(&text, "v").unwrap();
        let limits: Vec<[f64; 2]> = out.fitted.iter().map(|f| f.limits).collect();
        let problem = TorqueFitProblem::new(
            standard(),
            &variant,
            &grid,
            &plan.fitted_names(),
            &split::replaced_group(plan),
            &out.fitted.iter().map(|f| f.fitted).collect::<Vec<_>>(),
            &Default::default(),
            &limits,
        )
        .unwrap();
        let e = problem.evaluate(&out.fitted.iter().flat_map(|f| f.fitted).collect::<Vec<_>>());
        for (a, fit) in out.fit.iter().enumerate() {
            assert!(
                (fit.rms_nm - e.rms[a]).abs() < 1e-9 * (1.0 + fit.rms_nm),
                "{muscle} {}: joint_strength RMS {} vs fit RMS {}",
                fit.action,
                fit.rms_nm,
                e.rms[a]
            );
            // Never below the floor; the fit improves on its start.
            assert!(
                fit.rms_nm >= fit.floor_rms_nm - 1e-9,
                "{muscle} {}",
                fit.action
            );
            if !fit.affected {
                assert_eq!(
                    fit.rms_nm, 0.0,
                    "{muscle}: {} must be untouched",
                    fit.action
                );
            }
        }
        assert!(out.objective < out.start_objective);
        let sources: Vec<&str> = out
            .model
            .file
            .muscles
            .iter()
            .filter(|m| plan.fitted_names().contains(&m.name))
            .map(|m| m.source.as_str())
            .collect();
        assert_eq!(sources.len(), 4);
        assert!(
            sources
                .iter()
                .all(|s| s.starts_with("fitted by `test` from model models/standard.toml"))
        );
        // The fibre-length limits hold.
        for f in &out.fitted {
            assert!(
                f.fibre.limit_values[0] >= f.limits[0] - 1e-6
                    && f.fibre.limit_values[1] <= f.limits[1] + 1e-6,
                "{}: {:?} vs {:?}",
                f.name,
                f.fibre.limit_values,
                f.limits
            );
            if f.limits[0] >= 0.2 {
                // The lower limit then guarantees an equilibrium at every grid angle (a
                // partner may keep its standard values' slack-tendon postures).
                assert_eq!(f.fibre.no_equilibrium, 0, "{}", f.name);
            }
        }
    }
}

#[test]
fn missing_or_unsuitable_muscle_is_a_clear_error() {
    let grid = PostureGrid::over_path_ranges(standard(), 15.0);
    // A model without RECT (the shipped RECT-10 variant).
    let rect10 = Model::load(&root().join("models/rect10.toml")).unwrap();
    let err = split::plan(&rect10, "RECT", &grid).unwrap_err();
    assert!(matches!(err, SplitError::MissingMuscle { .. }));
    let msg = err.to_string();
    assert!(
        msg.contains("has no muscle \"RECT\"")
            && msg.contains("RECT_HIP")
            && msg.contains("split already"),
        "{msg}"
    );
    // A uniarticular muscle.
    let err = split::plan(standard(), "VAST", &grid).unwrap_err();
    assert!(matches!(err, SplitError::NotBiarticular { .. }), "{err}");
    assert!(
        err.to_string().contains("crosses 1 joint(s) (knee)"),
        "{err}"
    );
    // Through the CLI: exit code 2 and the message on stderr, nothing written.
    let dir = Scratch::new("split-test");
    let out_path = dir.join("out.toml");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_pedalopt"))
        .current_dir(root())
        .args([
            "split-model",
            "models/rect10.toml",
            "--muscle",
            "RECT",
            "--out",
        ])
        .arg(&out_path)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("has no muscle \"RECT\""), "{stderr}");
    assert!(!out_path.exists());
}

/// RMS per action as written in a shipped report's torque-fit table.
fn report_rms(report: &str) -> Vec<(String, f64)> {
    let table = report
        .split("## Torque fit")
        .nth(1)
        .expect("torque-fit section")
        .split("\n\n")
        .nth(1)
        .expect("table");
    table
        .lines()
        .skip(2)
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells[1].trim_end_matches(" (untouched)").to_string(),
                cells[2].parse::<f64>().expect("RMS number"),
            )
        })
        .collect()
}

/// The neighbour rules hold: by default each refitted neighbour's volume stays within ±20 % of
/// its standard value (a fit without the bound moves HAMS-10's GMAX and BFSH by −41 % and
/// −63 %), and frozen neighbours keep their standard parameters exactly; the total volume is
/// kept either way.
#[test]
fn neighbour_rules_hold() {
    for rule in [split::NeighbourRule::DEFAULT, split::NeighbourRule::Frozen] {
        let mut o = SplitOptions::new("HAMS");
        o.grid_step_deg = 10.0;
        o.starts = 2;
        o.neighbours = rule;
        let out = split_standard(&o);
        assert!(out.converged(), "{rule:?}: {:?}", out.status);
        let dv = (out.volume[1] - out.volume[0]) / out.volume[0];
        assert!(dv.abs() < 1e-9, "{rule:?}: total volume {dv:e}");
        for name in ["GMAX", "BFSH"] {
            let st = &standard().muscles[standard().muscle_index(name).unwrap()];
            let m = &out.model.muscles[out.model.muscle_index(name).unwrap()];
            let change = m.volume / st.volume - 1.0;
            match rule {
                split::NeighbourRule::VolumeWithin(f) => {
                    assert!(
                        change.abs() <= f + 1e-6,
                        "{name}: volume change {change:+.4}"
                    )
                }
                split::NeighbourRule::Frozen => {
                    for (a, b) in [
                        (m.max_force, st.max_force),
                        (m.optimal_length, st.optimal_length),
                        (m.tendon_slack_length, st.tendon_slack_length),
                    ] {
                        assert!((a - b).abs() <= 1e-9 * b, "{name}: {a} vs standard {b}");
                    }
                }
            }
        }
    }
    let mut o = SplitOptions::new("HAMS");
    o.neighbours = split::NeighbourRule::VolumeWithin(1.5);
    let e = split::split_model(standard(), standard_text(), "m", "t", &o).unwrap_err();
    assert!(
        e.to_string().contains("volume change must lie in (0, 1)"),
        "{e}"
    );
}

/// The shipped variants of both base models: they load, keep the volume, keep each refitted
/// neighbour's volume within the default ±20 %, and their torque–angle relations fit their
/// base model's on the one-joint curves (the default fit) within the RMS their reports state
/// (recomputed here with joint_strength).
#[test]
fn shipped_variants_fit_as_reported() {
    check_shipped_variants("standard", standard(), "");
    let park = Model::load(&root().join("models/park2022.toml")).unwrap();
    check_shipped_variants("park2022", &park, "park2022_");
}

fn check_shipped_variants(base_name: &str, base: &Model, prefix: &str) {
    let grid = PostureGrid::new(base, 5.0, PostureSet::Curves);
    let base_sys = pedalopt::system::System::new(base.clone());
    for (design, muscle) in [("rect10", "RECT"), ("hams10", "HAMS"), ("gast10", "GAST")] {
        let name = format!("{prefix}{design}");
        let model = Model::load(&root().join(format!("models/{name}.toml"))).unwrap();
        assert_eq!(model.name, name);
        assert_eq!(model.muscles.len(), 10);
        assert!(model.muscle_index(muscle).is_none());
        let dv = split::total_volume(&model) / split::total_volume(base) - 1.0;
        assert!(dv.abs() < 1e-9, "{name}: relative volume difference {dv:e}");
        let plan = split::plan(base, muscle, &grid).unwrap();
        for (partner, _) in &plan.partners {
            let st = &base.muscles[base.muscle_index(partner).unwrap()];
            let m = &model.muscles[model.muscle_index(partner).unwrap()];
            let change = m.volume / st.volume - 1.0;
            assert!(
                change.abs() <= 0.2 + 1e-6,
                "{name} {partner}: volume change {change:+.4}"
            );
        }
        let report = std::fs::read_to_string(root().join(format!("models/{name}.fit.md"))).unwrap();
        let reported = report_rms(&report);
        assert_eq!(reported.len(), 6);
        let fit = split::compare_strength(
            &base_sys,
            &pedalopt::system::System::new(model.clone()),
            &grid,
            &split::replaced_group(&plan),
        );
        for (a, (action, rms)) in fit.iter().zip(&reported) {
            assert_eq!(a.action, action);
            // The report rounds to 3 decimals.
            assert!(
                (a.rms_nm - rms).abs() <= 0.0005 + 1e-9,
                "{name} {action}: recomputed {} vs reported {rms}",
                a.rms_nm
            );
            assert!(a.rms_nm >= a.floor_rms_nm - 1e-9);
        }
        let command = format!("pedalopt split-model models/{base_name}.toml --muscle");
        for m in &model.file.muscles {
            if plan.fitted_names().contains(&m.name) {
                assert!(m.source.contains(&command), "{}: {}", m.name, m.source);
            }
        }
    }
}
