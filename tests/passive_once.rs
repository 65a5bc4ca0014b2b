//! Passive tissue counted once, in every shipped model: the joint term holds ligaments only,
//! each joint's moment a function of that joint's own angle, so it is the gradient of an
//! elastic potential and does no net work over any periodic motion (issue: a credible rider;
//! docs/MODEL.md "Passive joint moments").

use pedalopt::commands::load_system;
use pedalopt::skeleton::passive::passive_moments;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every model file shipped in `models/` (the base models and their 10-muscle designs).
fn shipped_models() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("models"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into())
        })
        .collect();
    names.sort();
    assert!(names.len() >= 8, "{names:?}");
    names
}

/// ∮ M(β) · dβ over a closed loop in joint space that moves all three joints out of phase
/// (trapezoidal rule over 7,200 steps), J; `field` gives the moments at β.
fn loop_work(field: impl Fn(&[f64; 3]) -> [f64; 3]) -> f64 {
    let centre = [60f64, 70.0, 5.0];
    let amplitude = [25f64, 40.0, 12.0];
    let phase = [0.0, 1.2, 2.5];
    let beta = |t: f64| -> [f64; 3] {
        std::array::from_fn(|j| (centre[j] + amplitude[j] * (t + phase[j]).sin()).to_radians())
    };
    let n = 7200;
    let mut work = 0.0;
    for i in 0..n {
        let t0 = std::f64::consts::TAU * i as f64 / n as f64;
        let t1 = std::f64::consts::TAU * (i + 1) as f64 / n as f64;
        let (b0, b1) = (beta(t0), beta(t1));
        let (m0, m1) = (field(&b0), field(&b1));
        for j in 0..3 {
            work += 0.5 * (m0[j] + m1[j]) * (b1[j] - b0[j]);
        }
    }
    work
}

#[test]
fn every_shipped_models_joint_term_depends_on_its_own_joint_only() {
    for name in shipped_models() {
        let sys = load_system(&root().join(format!("models/{name}.toml"))).unwrap();
        for (j, moment) in sys.model.passive.iter().enumerate() {
            for term in &moment.terms {
                for k in (0..3).filter(|&k| k != j) {
                    assert_eq!(
                        term.2[k], 0.0,
                        "{name}: joint {j}'s passive term depends on joint {k}"
                    );
                }
            }
        }
    }
}

#[test]
fn every_shipped_models_joint_term_does_no_net_work_over_a_closed_loop() {
    // Not vacuous: the loop encloses area, so a field with ∂M_h/∂β_k ≠ ∂M_k/∂β_h (here
    // M_h = 10 β_k, N m per rad) does work on it.
    let curl = loop_work(|b| [10.0 * b[1], 0.0, 0.0]);
    assert!(curl.abs() > 1.0, "test loop encloses no area: {curl} J");
    for name in shipped_models() {
        let sys = load_system(&root().join(format!("models/{name}.toml"))).unwrap();
        let work = loop_work(|b| passive_moments(&sys.model.passive, b).0);
        assert!(work.abs() <= 0.1, "{name}: {work} J over the loop");
    }
}
