//! `cargo run --release --example path_profile -- <geometry.toml> <opensim_name> <joint> <from_deg>
//! <to_deg> <step_deg> [hip knee ankle]`
//!
//! Prints the exact MTU length, moment arm about `joint`, which wrap objects wrap and their
//! tangent points (pelvis frame) along a
//! sweep of one joint angle, the other angles fixed (default hip 45, knee 60, ankle 0 deg): a
//! diagnostic for path geometry files.

use pedalopt::pathfit::{Geometry, Joint, JointAngles};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() != 6 && args.len() != 9 {
        eprintln!(
            "usage: path_profile <geometry.toml> <opensim_name> <hip|knee|ankle> <from_deg> <to_deg> <step_deg> [hip knee ankle]"
        );
        return ExitCode::FAILURE;
    }
    let geometry = match Geometry::load(Path::new(&args[0])) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let Some(muscle) = geometry.muscle(&args[1]) else {
        eprintln!("error: no muscle `{}`", args[1]);
        return ExitCode::FAILURE;
    };
    let Some(joint) = Joint::ALL.into_iter().find(|j| j.name() == args[2]) else {
        eprintln!("error: joint must be hip, knee or ankle");
        return ExitCode::FAILURE;
    };
    let num = |s: &str| s.parse::<f64>().map_err(|e| format!("`{s}`: {e}"));
    let parsed: Result<Vec<f64>, String> = args[3..].iter().map(|s| num(s)).collect();
    let Ok(v) = parsed else {
        eprintln!("error: {}", parsed.unwrap_err());
        return ExitCode::FAILURE;
    };
    let mut q = if v.len() == 6 {
        JointAngles::from_degrees(v[3], v[4], v[5])
    } else {
        JointAngles::from_degrees(45.0, 60.0, 0.0)
    };
    let names: Vec<&str> = geometry
        .path_wrap_objects(muscle)
        .iter()
        .map(|w| w.name())
        .collect();
    println!(
        "{} deg   length m        moment arm mm   wrapping {names:?}",
        joint.name()
    );
    let mut deg = v[0];
    while deg <= v[1] + 1e-9 {
        q.set(joint, deg.to_radians());
        let active = geometry.active_set(muscle, &q);
        let path = geometry.wrapped_path(muscle, &q, &active);
        let tangents: Vec<String> = (0..names.len())
            .filter_map(|w| path.tangent_points(w))
            .map(|(a, b)| {
                format!(
                    "T1 ({:.4} {:.4} {:.4}) T2 ({:.4} {:.4} {:.4})",
                    a.x, a.y, a.z, b.x, b.y, b.z
                )
            })
            .collect();
        println!(
            "{deg:8.2}  {:.9}  {:+10.4}  {:?}{}  {}",
            path.length,
            1e3 * geometry.moment_arm(muscle, &q, joint),
            path.wrapping(names.len()),
            if path.converged {
                ""
            } else {
                " (not converged)"
            },
            tangents.join("; ")
        );
        deg += v[2];
    }
    ExitCode::SUCCESS
}
