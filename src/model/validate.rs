//! Validation of a parsed model file (every problem named by its field path) and resolution of
//! derived quantities.

use super::file::*;
use super::*;
use crate::error::FieldProblem;

struct Checker {
    problems: Vec<FieldProblem>,
}

impl Checker {
    fn fail(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.problems.push(FieldProblem {
            field: field.into(),
            message: message.into(),
        });
    }
    fn finite(&mut self, field: &str, v: f64) -> bool {
        if !v.is_finite() {
            self.fail(field, format!("must be a finite number (got {v})"));
            false
        } else {
            true
        }
    }
    fn positive(&mut self, field: &str, v: f64) {
        if self.finite(field, v) && v <= 0.0 {
            self.fail(field, format!("must be > 0 (got {v})"));
        }
    }
    fn non_negative(&mut self, field: &str, v: f64) {
        if self.finite(field, v) && v < 0.0 {
            self.fail(field, format!("must be >= 0 (got {v})"));
        }
    }
    fn within(&mut self, field: &str, v: f64, lo: f64, hi: f64) {
        if self.finite(field, v) && !(lo..=hi).contains(&v) {
            self.fail(field, format!("must lie in [{lo}, {hi}] (got {v})"));
        }
    }
    fn source(&mut self, field: &str, s: &str) {
        if s.trim().is_empty() {
            self.fail(
                field,
                "must say where the section's numbers come from (provenance)",
            );
        }
    }
    fn range(&mut self, field: &str, r: [f64; 2], lo: f64, hi: f64) {
        if self.finite(field, r[0]) && self.finite(field, r[1]) {
            if r[0] >= r[1] {
                self.fail(
                    field,
                    format!("lower bound {} must be below upper bound {}", r[0], r[1]),
                );
            }
            if r[0] < lo || r[1] > hi {
                self.fail(
                    field,
                    format!("must lie within [{lo}, {hi}] (got [{}, {}])", r[0], r[1]),
                );
            }
        }
    }
}

pub(super) fn validate(file: &ModelFile, origin: &str) -> Result<(), ModelError> {
    if file.format_version != FORMAT_VERSION {
        return Err(ModelError::Version {
            path: origin.into(),
            found: file.format_version,
            expected: FORMAT_VERSION,
        });
    }
    let mut c = Checker {
        problems: Vec::new(),
    };
    if file.name.trim().is_empty() {
        c.fail("name", "must not be empty");
    }

    let r = &file.rider;
    c.source("rider.source", &r.source);
    c.within("rider.body_mass", r.body_mass, 20.0, 250.0);
    c.within("rider.height", r.height, 1.0, 2.5);
    c.within(
        "rider.rest_of_body_metabolic_rate_w_per_kg",
        r.rest_of_body_metabolic_rate_w_per_kg,
        0.0,
        20.0,
    );

    c.source("environment.source", &file.environment.source);
    c.within("environment.gravity", file.environment.gravity, 0.0, 30.0);

    let g = &file.geometry;
    c.source("geometry.source", &g.source);
    c.within(
        "geometry.seat_tube_angle_deg",
        g.seat_tube_angle_deg,
        30.0,
        120.0,
    );
    c.within(
        "geometry.hip_to_crank_distance",
        g.hip_to_crank_distance,
        0.3,
        1.5,
    );
    c.within("geometry.pelvis_angle", g.pelvis_angle, -1.5, 1.5);
    c.within("geometry.crank_length", g.crank_length, 0.05, 0.3);

    for (name, s) in [
        ("thigh", &file.segments.thigh),
        ("shank", &file.segments.shank),
    ] {
        c.source(&format!("segments.{name}.source"), &s.source);
        c.within(&format!("segments.{name}.length"), s.length, 0.1, 1.0);
        c.positive(&format!("segments.{name}.mass"), s.mass);
        c.positive(&format!("segments.{name}.inertia"), s.inertia);
        if c.finite(
            &format!("segments.{name}.com_from_proximal"),
            s.com_from_proximal,
        ) && !(0.0..=s.length).contains(&s.com_from_proximal)
        {
            c.fail(
                format!("segments.{name}.com_from_proximal"),
                format!("must lie between 0 and the segment length {}", s.length),
            );
        }
    }
    let f = &file.segments.foot;
    c.source("segments.foot.source", &f.source);
    c.positive("segments.foot.mass", f.mass);
    c.positive("segments.foot.inertia", f.inertia);
    for (i, v) in f.spindle.iter().enumerate() {
        c.within(&format!("segments.foot.spindle[{i}]"), *v, -0.4, 0.4);
    }
    for (i, v) in f.com.iter().enumerate() {
        c.within(&format!("segments.foot.com[{i}]"), *v, -0.4, 0.4);
    }

    let k = &file.crank;
    c.source("crank.source", &k.source);
    c.positive("crank.inertia", k.inertia);
    c.non_negative("crank.load_coefficient", k.load_coefficient);
    if !["quadratic", "linear", "constant"].contains(&k.load_law.as_str()) {
        c.fail(
            "crank.load_law",
            format!(
                "must be one of quadratic, linear, constant (got {:?})",
                k.load_law
            ),
        );
    }

    let t = &file.task;
    c.source("task.source", &t.source);
    c.within("task.cadence_rpm", t.cadence_rpm, 10.0, 250.0);
    c.within("task.power_w", t.power_w, 0.0, 2000.0);
    c.within("task.power_tolerance", t.power_tolerance, 0.0, 0.5);

    let m = &file.muscle_properties;
    c.source("muscle_properties.source", &m.source);
    check_muscle_shared(&mut c, "muscle_properties", m);

    let e = &file.energetics;
    c.source("energetics.source", &e.source);
    c.within("energetics.aerobic_scaling", e.aerobic_scaling, 1.0, 3.0);
    c.within(
        "energetics.basal_heat_rate_w_per_kg",
        e.basal_heat_rate_w_per_kg,
        0.0,
        10.0,
    );

    let p = &file.passive_moments;
    c.source("passive_moments.source", &p.source);
    for (name, entry) in [("hip", &p.hip), ("knee", &p.knee), ("ankle", &p.ankle)] {
        c.finite(&format!("passive_moments.{name}.constant"), entry.constant);
        for (i, term) in entry.terms.iter().enumerate() {
            let base = format!("passive_moments.{name}.terms[{i}]");
            if c.finite(&format!("{base}.sign"), term.sign) && term.sign != 1.0 && term.sign != -1.0
            {
                c.fail(
                    format!("{base}.sign"),
                    format!("must be 1 or -1 (got {})", term.sign),
                );
            }
            c.within(&format!("{base}.c0"), term.c0, -50.0, 50.0);
            c.within(&format!("{base}.hip"), term.hip, -1.0, 1.0);
            c.within(&format!("{base}.knee"), term.knee, -1.0, 1.0);
            c.within(&format!("{base}.ankle"), term.ankle, -1.0, 1.0);
        }
    }

    let pf = &file.path_fit;
    c.source("path_fit.source", &pf.source);
    c.range("path_fit.hip_flexion_deg", pf.hip_flexion_deg, -60.0, 150.0);
    c.range(
        "path_fit.knee_flexion_deg",
        pf.knee_flexion_deg,
        -20.0,
        170.0,
    );
    c.range(
        "path_fit.ankle_dorsiflexion_deg",
        pf.ankle_dorsiflexion_deg,
        -90.0,
        90.0,
    );

    if file.muscles.is_empty() {
        c.fail("muscle", "the model needs at least one muscle");
    }
    let mut names = std::collections::BTreeSet::new();
    for (i, mu) in file.muscles.iter().enumerate() {
        let label = if mu.name.trim().is_empty() {
            format!("muscle[{i}]")
        } else {
            format!("muscle[{}]", mu.name)
        };
        if mu.name.trim().is_empty() {
            c.fail(format!("{label}.name"), "must not be empty");
        } else if !names.insert(mu.name.clone()) {
            c.fail(format!("{label}.name"), "is used by more than one muscle");
        }
        c.source(&format!("{label}.source"), &mu.source);
        c.within(
            &format!("{label}.max_isometric_force"),
            mu.max_isometric_force,
            1.0,
            1e5,
        );
        c.within(
            &format!("{label}.optimal_fibre_length"),
            mu.optimal_fibre_length,
            0.005,
            1.0,
        );
        c.within(
            &format!("{label}.tendon_slack_length"),
            mu.tendon_slack_length,
            0.0,
            1.0,
        );
        if let Some(v) = mu.fast_twitch_fraction {
            c.within(&format!("{label}.fast_twitch_fraction"), v, 0.0, 1.0);
        }
        if let Some(v) = mu.pennation {
            c.within(&format!("{label}.pennation"), v, 0.0, 1.2);
        }
        if let Some(v) = mu.force_length_width {
            c.within(&format!("{label}.force_length_width"), v, 0.1, 2.0);
        }
        if let Some(v) = mu.parallel_strain_at_fmax {
            c.within(&format!("{label}.parallel_strain_at_fmax"), v, 0.05, 3.0);
        }
        if let Some(v) = mu.activation_time_constant {
            c.within(&format!("{label}.activation_time_constant"), v, 1e-3, 0.5);
        }
        if let Some(v) = mu.deactivation_time_constant {
            c.within(&format!("{label}.deactivation_time_constant"), v, 1e-3, 0.5);
        }
        match &mu.path {
            None => c.fail(
                format!("{label}.path"),
                "is missing (run `pedalopt fit-paths` to fit it from the via-point geometry)",
            ),
            Some(path) => {
                c.source(&format!("{label}.path.source"), &path.source);
                c.within(&format!("{label}.path.a0"), path.a0, 0.0, 2.0);
                let mut any = false;
                for (jn, coeffs) in [
                    ("hip", &path.hip),
                    ("knee", &path.knee),
                    ("ankle", &path.ankle),
                ] {
                    if let Some(cs) = coeffs {
                        any = true;
                        if cs.is_empty() || cs.len() > 6 {
                            c.fail(
                                format!("{label}.path.{jn}"),
                                format!("must hold 1 to 6 coefficients (got {})", cs.len()),
                            );
                        }
                        for (k, v) in cs.iter().enumerate() {
                            c.within(&format!("{label}.path.{jn}[{k}]"), *v, -10.0, 10.0);
                        }
                    }
                }
                if !any {
                    c.fail(
                        format!("{label}.path"),
                        "crosses no joint (give at least one of hip, knee, ankle)",
                    );
                }
            }
        }
    }

    if c.problems.is_empty() {
        check_reach(&mut c, file);
    }
    if c.problems.is_empty() {
        check_paths(&mut c, file);
    }
    if c.problems.is_empty() {
        Ok(())
    } else {
        Err(ModelError::Invalid {
            path: origin.into(),
            problems: c.problems,
        })
    }
}

fn check_muscle_shared(c: &mut Checker, base: &str, m: &MusclePropertiesSection) {
    c.within(&format!("{base}.pennation"), m.pennation, 0.0, 1.2);
    c.within(
        &format!("{base}.fast_twitch_fraction"),
        m.fast_twitch_fraction,
        0.0,
        1.0,
    );
    c.within(
        &format!("{base}.force_length_width"),
        m.force_length_width,
        0.1,
        2.0,
    );
    c.within(
        &format!("{base}.max_contraction_velocity"),
        m.max_contraction_velocity,
        1.0,
        50.0,
    );
    c.within(
        &format!("{base}.eccentric_force_asymptote"),
        m.eccentric_force_asymptote,
        1.01,
        3.0,
    );
    c.within(
        &format!("{base}.eccentric_slope_factor"),
        m.eccentric_slope_factor,
        0.5,
        10.0,
    );
    c.within(
        &format!("{base}.tendon_strain_at_fmax"),
        m.tendon_strain_at_fmax,
        0.005,
        0.3,
    );
    c.within(
        &format!("{base}.parallel_slack_length"),
        m.parallel_slack_length,
        0.5,
        2.0,
    );
    c.within(
        &format!("{base}.parallel_strain_at_fmax"),
        m.parallel_strain_at_fmax,
        0.05,
        3.0,
    );
    c.within(&format!("{base}.fibre_damping"), m.fibre_damping, 0.0, 1.0);
    c.within(
        &format!("{base}.specific_tension"),
        m.specific_tension,
        1e4,
        2e6,
    );
    c.within(&format!("{base}.density"), m.density, 500.0, 2000.0);
    c.within(
        &format!("{base}.minimum_excitation"),
        m.minimum_excitation,
        1e-4,
        0.2,
    );
}

/// Largest plausible moment arm of a leg muscle about a joint [m] (the largest in the leg are
/// 5–7 cm).
pub const MAX_MOMENT_ARM: f64 = 0.15;
/// A moment arm may change sign over the fitted range (the shipped fits of PSOA at the hip,
/// HAMS and BFSH at the knee do, by up to 3.6 cm near the range ends), but not by more than
/// this much [m] each way: a muscle that is a strong flexor and a strong extensor of the same
/// joint is a broken polynomial.
pub const MOMENT_ARM_SIGN_TOLERANCE: f64 = 0.05;

/// Every path polynomial over the fitted ranges (`path_fit`, 61 angles per joint): the MTU
/// length positive and below 2 m, each moment arm `−∂L/∂θ` at most [`MAX_MOMENT_ARM`] in size
/// and not both above [`MOMENT_ARM_SIGN_TOLERANCE`] in one direction and below its negative.
fn check_paths(c: &mut Checker, file: &ModelFile) {
    let pf = &file.path_fit;
    let ranges = [
        pf.hip_flexion_deg,
        pf.knee_flexion_deg,
        pf.ankle_dorsiflexion_deg,
    ];
    for mu in &file.muscles {
        let Some(path) = &mu.path else { continue };
        let label = format!("muscle[{}].path", mu.name);
        let mut min_length = path.a0;
        let mut max_length = path.a0;
        for (j, (jn, coeffs)) in [
            ("hip", &path.hip),
            ("knee", &path.knee),
            ("ankle", &path.ankle),
        ]
        .into_iter()
        .enumerate()
        {
            let Some(cs) = coeffs else { continue };
            let (lo, hi) = (ranges[j][0].to_radians(), ranges[j][1].to_radians());
            let (mut pmin, mut pmax) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut rmin, mut rmax) = (f64::INFINITY, f64::NEG_INFINITY);
            let (mut rmin_at, mut rmax_at) = (0.0, 0.0);
            for i in 0..=60 {
                let th = lo + (hi - lo) * i as f64 / 60.0;
                let (mut p, mut dp, mut pow) = (0.0, 0.0, 1.0);
                for (k, ck) in cs.iter().enumerate() {
                    dp += (k + 1) as f64 * ck * pow;
                    pow *= th;
                    p += ck * pow;
                }
                let r = -dp;
                pmin = pmin.min(p);
                pmax = pmax.max(p);
                if r < rmin {
                    (rmin, rmin_at) = (r, th.to_degrees());
                }
                if r > rmax {
                    (rmax, rmax_at) = (r, th.to_degrees());
                }
            }
            min_length += pmin;
            max_length += pmax;
            let worst = if rmax.abs() > rmin.abs() {
                (rmax, rmax_at)
            } else {
                (rmin, rmin_at)
            };
            if worst.0.abs() > MAX_MOMENT_ARM {
                c.fail(
                    format!("{label}.{jn}"),
                    format!(
                        "gives a {jn} moment arm of {:.3} m at {jn} {:.0}°, beyond the plausible {MAX_MOMENT_ARM} m",
                        worst.0, worst.1
                    ),
                );
            } else if rmin < -MOMENT_ARM_SIGN_TOLERANCE && rmax > MOMENT_ARM_SIGN_TOLERANCE {
                c.fail(
                    format!("{label}.{jn}"),
                    format!(
                        "gives a {jn} moment arm that changes sign over the fitted range ({:+.3} m at {:.0}°, {:+.3} m at {:.0}°)",
                        rmin, rmin_at, rmax, rmax_at
                    ),
                );
            }
        }
        if min_length.is_nan() || min_length <= 0.0 {
            c.fail(
                label.clone(),
                format!(
                    "gives an MTU length down to {min_length:.3} m over the fitted range (must stay positive)"
                ),
            );
        } else if max_length > 2.0 {
            c.fail(
                label,
                format!("gives an MTU length up to {max_length:.3} m over the fitted range (more than 2 m)"),
            );
        }
    }
}

/// The leg must be able to reach the pedal: for every crank angle some foot orientation puts
/// the ankle within reach of the hip (|L1 − L2| < |hip − ankle| < L1 + L2).
fn check_reach(c: &mut Checker, file: &ModelFile) {
    let hip = hip_position(&file.geometry);
    let (l1, l2) = (file.segments.thigh.length, file.segments.shank.length);
    let d = file.segments.foot.spindle;
    let r = file.geometry.crank_length;
    for deg in (0..360).step_by(5) {
        let th = (deg as f64).to_radians();
        let pedal = [r * th.sin(), r * th.cos()];
        let reachable = (-90..=45).any(|foot_deg| {
            let psi = (foot_deg as f64).to_radians();
            let (s, co) = psi.sin_cos();
            let ankle = [
                pedal[0] - (co * d[0] - s * d[1]),
                pedal[1] - (s * d[0] + co * d[1]),
            ];
            let dist = ((ankle[0] - hip[0]).powi(2) + (ankle[1] - hip[1]).powi(2)).sqrt();
            dist < l1 + l2 - 1e-3 && dist > (l1 - l2).abs() + 1e-3
        });
        if !reachable {
            c.fail(
                "geometry",
                format!("the leg cannot reach the pedal at crank angle {deg} deg for any foot angle between -90 and 45 deg (check hip_to_crank_distance, seat_tube_angle_deg and segment lengths)"),
            );
            return;
        }
    }
}

fn hip_position(g: &GeometrySection) -> [f64; 2] {
    let a = g.seat_tube_angle_deg.to_radians();
    [
        -g.hip_to_crank_distance * a.cos(),
        g.hip_to_crank_distance * a.sin(),
    ]
}

pub(super) fn resolve(file: ModelFile) -> Model {
    let mp = &file.muscle_properties;
    let muscles = file
        .muscles
        .iter()
        .map(|mu| {
            let ft = mu.fast_twitch_fraction.unwrap_or(mp.fast_twitch_fraction);
            let ft_percent = 100.0 * ft;
            let arel = 0.1 + 0.4 * ft; // Umberger et al. 2003 eq. 1
            let vmax = mp.max_contraction_velocity;
            let path = mu.path.as_ref().expect("validated");
            let coeff = |c: &Option<Vec<f64>>| c.clone().unwrap_or_default();
            MuscleParams {
                name: mu.name.clone(),
                max_force: mu.max_isometric_force,
                optimal_length: mu.optimal_fibre_length,
                tendon_slack_length: mu.tendon_slack_length,
                pennation: mu.pennation.unwrap_or(mp.pennation),
                fast_twitch: ft,
                width: mu.force_length_width.unwrap_or(mp.force_length_width),
                max_velocity: vmax,
                arel,
                brel: arel * vmax, // Umberger et al. 2003 eq. 2
                eccentric_asymptote: mp.eccentric_force_asymptote,
                eccentric_slope_factor: mp.eccentric_slope_factor,
                tendon_strain: mp.tendon_strain_at_fmax,
                parallel_slack: mp.parallel_slack_length,
                parallel_strain: mu
                    .parallel_strain_at_fmax
                    .unwrap_or(mp.parallel_strain_at_fmax),
                damping: mp.fibre_damping,
                // Umberger et al. 2003 eq. 4, FT in percent.
                activation_time: mu
                    .activation_time_constant
                    .unwrap_or((80.0 - 0.47 * ft_percent) * 1e-3),
                deactivation_time: mu
                    .deactivation_time_constant
                    .unwrap_or((90.0 - 0.56 * ft_percent) * 1e-3),
                mass: mu.max_isometric_force / mp.specific_tension
                    * mp.density
                    * mu.optimal_fibre_length,
                volume: mu.max_isometric_force * mu.optimal_fibre_length / mp.specific_tension,
                min_excitation: mp.minimum_excitation,
                path: PathPolynomial {
                    a0: path.a0,
                    coefficients: [coeff(&path.hip), coeff(&path.knee), coeff(&path.ankle)],
                },
                moment_arm_scale: [1.0; 3],
            }
        })
        .collect();
    let passive = |e: &PassiveMomentEntry| e.resolve();
    let deg = |r: [f64; 2]| [r[0].to_radians(), r[1].to_radians()];
    let load = match file.crank.load_law.as_str() {
        "quadratic" => LoadLaw::Quadratic(file.crank.load_coefficient),
        "linear" => LoadLaw::Linear(file.crank.load_coefficient),
        _ => LoadLaw::Constant(file.crank.load_coefficient),
    };
    let seg = |s: &LongSegmentEntry| LongSegment {
        length: s.length,
        mass: s.mass,
        com_from_proximal: s.com_from_proximal,
        inertia: s.inertia,
    };
    Model {
        name: file.name.clone(),
        description: file.description.clone(),
        body_mass: file.rider.body_mass,
        rest_of_body_rate: file.rider.rest_of_body_metabolic_rate_w_per_kg,
        gravity: file.environment.gravity,
        hip: hip_position(&file.geometry),
        pelvis_angle: file.geometry.pelvis_angle,
        crank_length: file.geometry.crank_length,
        thigh: seg(&file.segments.thigh),
        shank: seg(&file.segments.shank),
        foot: Foot {
            spindle: file.segments.foot.spindle,
            mass: file.segments.foot.mass,
            com: file.segments.foot.com,
            inertia: file.segments.foot.inertia,
        },
        crank_inertia: file.crank.inertia,
        load,
        task: Task {
            cadence_rpm: file.task.cadence_rpm,
            power_w: file.task.power_w,
            power_tolerance: file.task.power_tolerance,
        },
        muscles,
        energetics: EnergeticsParams {
            aerobic_scaling: file.energetics.aerobic_scaling,
            basal_heat_rate: file.energetics.basal_heat_rate_w_per_kg,
        },
        passive: [
            passive(&file.passive_moments.hip),
            passive(&file.passive_moments.knee),
            passive(&file.passive_moments.ankle),
        ],
        path_ranges: [
            deg(file.path_fit.hip_flexion_deg),
            deg(file.path_fit.knee_flexion_deg),
            deg(file.path_fit.ankle_dorsiflexion_deg),
        ],
        file,
        source_hash: None,
    }
}
