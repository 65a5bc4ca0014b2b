//! `models/park2022.toml`: the Park, Caldwell & Umberger (2022) pedaling model. Its muscle
//! parameters are checked number by number against the transcription in `data/SOURCES.md` §1a
//! (the repo's copy), its segment lengths against the joint locations of the shipped Park
//! geometry (`data/geometry/park2022_paths.toml`), and it passes `check-model` and the
//! validation report's passive-work bound.

use pedalopt::commands::load_system;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Rows of the §1a table: (Park muscle, [Fmax, l_opt, l_ts, pennation, vmax], tau_act,
/// tau_deact, PEE strain at 1 F0).
fn section_1a_rows() -> Vec<(String, [f64; 5], f64, f64, f64)> {
    let text = std::fs::read_to_string(root().join("data/SOURCES.md")).unwrap();
    let start = text.find("### 1a.").expect("§1a in data/SOURCES.md");
    let end = start + text[start..].find("### 1b.").unwrap();
    text[start..end]
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains("_r"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let num = |s: &str| s.parse::<f64>().unwrap_or_else(|_| panic!("{s:?} in {l}"));
            let (ta, td) = cells[7].split_once('/').unwrap();
            let pee = cells[8].split(',').next().unwrap().trim();
            (
                cells[1].to_string(),
                [
                    num(cells[2]),
                    num(cells[3]),
                    num(cells[4]),
                    num(cells[5]),
                    num(cells[6]),
                ],
                num(ta),
                num(td),
                num(pee),
            )
        })
        .collect()
}

#[test]
fn muscle_parameters_are_the_transcribed_park_values() {
    let sys = load_system(&root().join("models/park2022.toml")).unwrap();
    let rows = section_1a_rows();
    assert_eq!(rows.len(), 9, "nine Park muscles in §1a");
    let file = &sys.model.file;
    for (park, v, ta, td, pee) in rows {
        let entry = file
            .muscles
            .iter()
            .find(|m| m.opensim_name.as_deref() == Some(park.as_str()))
            .unwrap_or_else(|| panic!("no muscle maps to {park}"));
        let m = sys
            .model
            .muscles
            .iter()
            .find(|m| m.name == entry.name)
            .unwrap();
        assert_eq!(m.max_force, v[0], "{park} Fmax");
        assert_eq!(m.optimal_length, v[1], "{park} l_opt");
        assert_eq!(m.tendon_slack_length, v[2], "{park} l_ts");
        assert_eq!(m.pennation, v[3], "{park} pennation");
        assert_eq!(m.max_velocity, v[4], "{park} vmax");
        assert_eq!(m.activation_time, ta, "{park} tau_act");
        assert_eq!(m.deactivation_time, td, "{park} tau_deact");
        assert_eq!(m.parallel_strain, pee, "{park} PEE strain at 1 F0");
    }
}

/// Thigh and shank lengths are the distances between the joint centres of the shipped Park
/// geometry at knee angle 0 (the knee's location in the femur; the ankle's location in the
/// tibia minus the knee's location in the tibia).
#[test]
fn segment_lengths_follow_the_park_joint_locations() {
    let sys = load_system(&root().join("models/park2022.toml")).unwrap();
    let geometry: toml::Value = toml::from_str(
        &std::fs::read_to_string(root().join("data/geometry/park2022_paths.toml")).unwrap(),
    )
    .unwrap();
    let joint = |name: &str, key: &str| -> [f64; 2] {
        let j = geometry["joint"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["name"].as_str() == Some(name))
            .unwrap();
        let v = j[key].as_array().unwrap();
        let f = |x: &toml::Value| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap();
        [f(&v[0]), f(&v[1])]
    };
    let knee = joint("walker_knee_r", "location_in_parent");
    let knee_in_tibia = joint("walker_knee_r", "location_in_child");
    let ankle = joint("ankle_r", "location_in_parent");
    let thigh = knee[0].hypot(knee[1]);
    let shank = (ankle[0] - knee_in_tibia[0]).hypot(ankle[1] - knee_in_tibia[1]);
    assert!((sys.model.thigh.length - thigh).abs() < 1e-6, "{thigh}");
    assert!((sys.model.shank.length - shank).abs() < 1e-6, "{shank}");
}

#[test]
fn park_model_passes_check_model_and_its_passive_terms_do_no_net_work() {
    let sys = load_system(&root().join("models/park2022.toml")).unwrap();
    let reference = pedalopt::outputs::load_reference(None, sys.model.crank_length).unwrap();
    let summary = pedalopt::commands::check_model::summary(&sys, &reference);
    assert!(summary.contains("model \"park2022\""), "{summary}");
    assert!(!summary.contains("OUTSIDE the fitted range"), "{summary}");
    let rev = pedalopt::validation::reference_revolution(&sys, &reference, 1).unwrap();
    let c = pedalopt::validation::passive_comparison(&sys, &rev);
    assert!(
        c.net_work_joint.abs() <= 0.1,
        "joint term {} J",
        c.net_work_joint
    );
    assert!(
        c.net_work_muscles.abs() <= 0.1,
        "muscles {} J",
        c.net_work_muscles
    );
}

/// The soleus (φ0 = 0.381 rad) stops at its maximum pennation angle: at l̃_min its fibre is at
/// cos φ = 0.1, and where the equilibrium velocity there is shortening (a plantarflexed foot,
/// slack tendon) the forward model holds the fibre (ṽ = 0) instead of letting it reach
/// l̃ = sin φ0, where the projection and the equilibrium's hold on ṽ vanish. Collocation
/// bounds l̃ below by l̃_min.
#[test]
fn soleus_fibre_stops_at_its_maximum_pennation() {
    use pedalopt::muscle::contraction::solve_fibre_velocity;
    use pedalopt::muscle::pennation::FibreProjection;
    use pedalopt::simulate::{Block, Excitation, ForwardModel, InitialState, SimulationOptions};
    use pedalopt::skeleton::Leg;
    use pedalopt::skeleton::kinematics::leg_inverse_kinematics;

    let sys = load_system(&root().join("models/park2022.toml")).unwrap();
    let sole = sys
        .model
        .muscles
        .iter()
        .position(|m| m.name == "SOLE")
        .unwrap();
    let m = &sys.model.muscles[sole];
    let l_min = m.min_fibre_length();
    assert!((FibreProjection::at(m, l_min).cos - 0.1).abs() < 1e-12);
    assert!(l_min > m.pennation.sin() && l_min < 0.38, "{l_min}");
    let exc = Excitation::Blocks {
        period: sys.model.task.period(),
        blocks: vec![
            Block {
                onset_deg: 0.0,
                offset_deg: 0.0,
                magnitude: 0.0
            };
            2 * sys.n_muscles()
        ],
        minimum: 0.01,
    };
    let (crank, foot) = (std::f64::consts::FRAC_PI_2, -1.2);
    let n = 2 * sys.n_muscles();
    let id = sys.muscle_id(Leg::Right, sole);
    let mut state = InitialState {
        crank_angle: crank,
        crank_speed: 8.0,
        foot_angle: [foot, 0.0],
        foot_speed: [0.0, 0.0],
        activation: vec![0.01; n],
        fibre_length: vec![1.0; n],
    };
    state.activation[id] = 1.0;
    state.fibre_length[id] = l_min;
    let mut fm = ForwardModel::new(&sys, &exc, SimulationOptions::default());
    let x = fm.layout().pack(&state);
    let mut dx = vec![0.0; x.len()];
    fm.derivative(0.0, &x, &mut dx).unwrap();
    // The equilibrium alone would shorten the fibre at this state ...
    let psi = leg_inverse_kinematics(&sys.skeleton, Leg::Right, crank, foot).unwrap();
    let mtu = m.path.length(&sys.skeleton.joint_angles(&psi));
    let (free, eval) = solve_fibre_velocity(m, 1.0, l_min, mtu, 0.0);
    assert!(eval.residual.abs() < 1e-8 && free < -1.0, "{free}");
    // ... the fibre is held at its shortest length instead.
    assert_eq!(dx[fm.layout().fibre_length(id)], 0.0);
    // Just above l̃_min it moves freely.
    state.fibre_length[id] = l_min + 1e-3;
    let x = fm.layout().pack(&state);
    fm.derivative(0.0, &x, &mut dx).unwrap();
    assert!(dx[fm.layout().fibre_length(id)] < -1.0);
}
