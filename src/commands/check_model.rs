//! `pedalopt check-model <file>`: validate a model file and print a readable summary.

use crate::reference::ReferenceSet;
use crate::system::System;
use std::fmt::Write;
use std::path::PathBuf;

/// Joint-angle ranges [deg] over a revolution when the foot follows the reference pedal-angle
/// profile (SPEC §7), from [`crate::validation::reference_revolution`] at every degree; `None`
/// where the leg cannot reach the pedal.
pub fn reference_joint_ranges(sys: &System, reference: &ReferenceSet) -> Option<[[f64; 2]; 3]> {
    let revolution = crate::validation::reference_revolution(sys, reference, 1).ok()?;
    let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
    for p in &revolution {
        for j in 0..3 {
            r[j][0] = r[j][0].min(p.beta[j].to_degrees());
            r[j][1] = r[j][1].max(p.beta[j].to_degrees());
        }
    }
    Some(r)
}

/// Crank-angle step of the operating-length and passive-moment lines of the summary [deg]
/// (`pedalopt validate` takes every degree; 5 keeps `check-model` fast).
pub const CHECK_STEP_DEG: usize = 5;

/// The summary text of a validated model.
pub fn summary(sys: &System, reference: &ReferenceSet) -> String {
    let m = &sys.model;
    let mut s = String::new();
    let _ = writeln!(s, "model {:?}: {}", m.name, m.description);
    let _ = writeln!(
        s,
        "rider {:.1} kg; rest-of-body metabolic rate {:.1} W/kg ({:.0} W)",
        m.body_mass,
        m.rest_of_body_rate,
        m.rest_of_body_rate * m.body_mass
    );
    let _ = writeln!(
        s,
        "hip joint centre ({:.4}, {:.4}) m from the crank centre; pelvis angle {:.3} rad; crank {:.3} m",
        m.hip[0], m.hip[1], m.pelvis_angle, m.crank_length
    );
    let _ = writeln!(
        s,
        "\nsegment   length [m]  mass [kg]  COM            I_cm [kg m^2]"
    );
    let _ = writeln!(
        s,
        "thigh     {:>9.4}  {:>9.4}  {:.4} from hip  {:>9.5}",
        m.thigh.length, m.thigh.mass, m.thigh.com_from_proximal, m.thigh.inertia
    );
    let _ = writeln!(
        s,
        "shank     {:>9.4}  {:>9.4}  {:.4} from knee {:>9.5}",
        m.shank.length, m.shank.mass, m.shank.com_from_proximal, m.shank.inertia
    );
    let _ = writeln!(
        s,
        "foot      spindle ({:.4}, {:.4})  {:>6.4}  ({:.3}, {:.3})  {:>9.5}",
        m.foot.spindle[0],
        m.foot.spindle[1],
        m.foot.mass,
        m.foot.com[0],
        m.foot.com[1],
        m.foot.inertia
    );
    let _ = writeln!(
        s,
        "crank + ergometer: inertia {:.3} kg m^2, load {} k = {:.6}",
        m.crank_inertia,
        m.load.name(),
        match m.load {
            crate::model::LoadLaw::Quadratic(k)
            | crate::model::LoadLaw::Linear(k)
            | crate::model::LoadLaw::Constant(k) => k,
        }
    );
    let (t_ref, _) = m.load.torque(m.task.mean_crank_speed());
    let _ = writeln!(
        s,
        "task: {:.1} rpm ({:.4} s per revolution), {:.1} W ± {:.1} %; load torque at the mean speed {:.3} N m -> {:.2} W",
        m.task.cadence_rpm,
        m.task.period(),
        m.task.power_w,
        100.0 * m.task.power_tolerance,
        t_ref,
        t_ref * m.task.mean_crank_speed()
    );
    let _ = writeln!(
        s,
        "\nmuscle  Fmax [N]  L_opt [m]  L_slack [m]  volume [cm^3]  mass [kg]  FT   T_act/T_deact [ms]  joints"
    );
    let mut total_volume = 0.0;
    for mp in &m.muscles {
        let joints: Vec<&str> = crate::model::Joint::ALL
            .iter()
            .filter(|j| mp.path.crosses(**j))
            .map(|j| j.name())
            .collect();
        total_volume += mp.volume;
        let _ = writeln!(
            s,
            "{:<6} {:>9.1} {:>10.4} {:>12.4} {:>14.1} {:>10.3} {:>4.2} {:>8.1}/{:<8.1}  {}",
            mp.name,
            mp.max_force,
            mp.optimal_length,
            mp.tendon_slack_length,
            mp.volume * 1e6,
            mp.mass,
            mp.fast_twitch,
            mp.activation_time * 1e3,
            mp.deactivation_time * 1e3,
            joints.join("+")
        );
    }
    let _ = writeln!(
        s,
        "total muscle volume per leg {:.1} cm^3 (sum of F_max L_opt / sigma)",
        total_volume * 1e6
    );
    let fit = m
        .path_ranges
        .map(|r| [r[0].to_degrees(), r[1].to_degrees()]);
    match reference_joint_ranges(sys, reference) {
        Some(r) => {
            let _ = writeln!(
                s,
                "\njoint ranges over a revolution with the reference pedal angle (pedal angle + 13 deg = foot angle below horizontal):"
            );
            for (j, name) in ["hip flexion", "knee flexion", "ankle dorsiflexion"]
                .iter()
                .enumerate()
            {
                let inside = r[j][0] >= fit[j][0] && r[j][1] <= fit[j][1];
                let _ = writeln!(
                    s,
                    "  {name:<19} {:>6.1} .. {:>6.1} deg   (path fit range {:.0} .. {:.0}{})",
                    r[j][0],
                    r[j][1],
                    fit[j][0],
                    fit[j][1],
                    if inside {
                        ""
                    } else {
                        "; OUTSIDE the fitted range"
                    }
                );
            }
        }
        None => {
            let _ = writeln!(
                s,
                "\nWARNING: with the reference pedal-angle profile the leg cannot reach the pedal at some crank angle"
            );
        }
    }
    if let Ok(rev) = crate::validation::reference_revolution(sys, reference, CHECK_STEP_DEG) {
        let ranges = crate::validation::operating_ranges(sys, &rev);
        let _ = writeln!(
            s,
            "\nfibre operating lengths over that revolution, every {CHECK_STEP_DEG} deg of crank (L_CE/L_opt in static equilibrium, relaxed at the minimum excitation and fully active):"
        );
        for line in crate::validation::operating_range_lines(&ranges) {
            let _ = writeln!(s, "  {line}");
        }
        let c = crate::validation::passive_comparison(sys, &rev);
        let _ = writeln!(
            s,
            "\npassive moments (joint term + relaxed muscles) against Riener & Edrich 1999 over those postures: RMS difference hip {:.2}, knee {:.2}, ankle {:.2} N m; net work {:.4} J (joint term) + {:.4} J (muscles); `pedalopt validate` gives the table at every degree",
            c.rms_difference[0],
            c.rms_difference[1],
            c.rms_difference[2],
            c.net_work_joint,
            c.net_work_muscles
        );
    }
    s
}

/// Options of the command, parsed from the command line by `clap` (the field docs are its
/// `--help` text; the subcommand's own help is the doc comment of its variant in `main.rs`).
#[derive(clap::Args)]
pub struct CheckModelArgs {
    pub model: PathBuf,
}

/// Run the command: print the summary, exit 0; invalid files are errors (exit 2 in main).
pub fn run(args: &CheckModelArgs) -> Result<i32, String> {
    let sys = super::load_system(&args.model)?;
    let reference = crate::outputs::load_reference(None, sys.model.crank_length)?;
    print!("{}", summary(&sys, &reference));
    Ok(0)
}
