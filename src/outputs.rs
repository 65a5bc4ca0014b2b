//! Result directories: the SPEC §6 time series (CSV), a JSON summary and SVG figures of one
//! revolution, written the same way for collocation, simulation and annealing results.
//!
//! Files in a result directory:
//! - `summary.json` — the run's summary (format version, status, criterion, objective,
//!   cadence, power, metabolic power, the [`RevolutionSummary`], …);
//! - `timeseries.csv` — one row per sample of the final revolution (columns in
//!   [`crate::analysis::time_series`], listed column by column in `docs/TIMESERIES.md`);
//! - `kinematics.svg`, `kinetics.svg`, `muscles.svg`, `energetics.svg` — figures against crank
//!   angle, with the reference mean ± SD where the data have the channel.

use crate::analysis::{self, Derived, RevolutionSummary};
use crate::io::IoError;
use crate::io::csv::{Table, write_csv};
use crate::io::plot::{Band, Figure, Panel, Series, Style, write_svg};
use crate::reference::{Channel, ReferenceError, ReferenceSet};
use crate::simulate::Sample;
use crate::system::System;
use std::path::{Path, PathBuf};

/// The errors of writing a revolution's files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The directory to write into could not be created.
    #[error("cannot create {}: {source}", .dir.display())]
    CreateDir {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A table or figure could not be built or written (names the file, column or figure).
    #[error(transparent)]
    Io(#[from] IoError),
}

/// Format version of `summary.json`.
pub const SUMMARY_FORMAT_VERSION: u32 = 1;

/// The reference data compiled into the binary (raw file `data/reference/…`, unaltered).
pub const REFERENCE_CSV: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/data/reference/park_caldwell_TwoL_pedal_data.csv"
));
pub const REFERENCE_PATH: &str = "data/reference/park_caldwell_TwoL_pedal_data.csv";

/// Load the reference set: from `path`, or the compiled-in copy of the Park & Caldwell data.
pub fn load_reference(
    path: Option<&Path>,
    crank_length: f64,
) -> Result<ReferenceSet, ReferenceError> {
    let data = match path {
        Some(p) => crate::reference::ReferenceData::load(p)?,
        None => crate::reference::ReferenceData::from_csv_str(REFERENCE_CSV, REFERENCE_PATH)?,
    };
    ReferenceSet::new(data, crank_length)
}

/// RMSD in SD units of the model against each reference channel it can produce (seed
/// Table 6.2 form), averaged over both legs, each compared at its own crank angle.
pub fn rmsd_against_reference(
    reference: &ReferenceSet,
    samples: &[Sample],
    derived: &[Derived],
) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    // Drop the last sample when it repeats the first (periodic collocation output).
    let n = samples.len();
    let end = if n > 1
        && (samples[n - 1].q[0] - samples[0].q[0] - 2.0 * std::f64::consts::PI).abs() < 1e-9
    {
        n - 1
    } else {
        n
    };
    type Extract = Box<dyn Fn(&Derived, usize) -> f64>;
    let channels: Vec<(&str, Extract)> = vec![
        (
            "pedal_force_x",
            Box::new(|d: &Derived, l: usize| d.pedal_force[l][0]),
        ),
        (
            "pedal_force_y",
            Box::new(|d: &Derived, l: usize| d.pedal_force[l][1]),
        ),
        (
            "pedal_angle_deg",
            Box::new(|d: &Derived, l: usize| d.pedal_angle_deg[l]),
        ),
        (
            "crank_torque",
            Box::new(|d: &Derived, l: usize| d.crank_torque[l]),
        ),
        (
            "hip_moment",
            Box::new(|d: &Derived, l: usize| d.net_moment[l][0]),
        ),
        (
            "knee_moment",
            Box::new(|d: &Derived, l: usize| d.net_moment[l][1]),
        ),
        (
            "ankle_moment",
            Box::new(|d: &Derived, l: usize| d.net_moment[l][2]),
        ),
    ];
    for (name, f) in channels {
        let Some(curve) = reference.get(name) else {
            continue;
        };
        let mut sum = 0.0;
        let mut count = 0usize;
        for l in 0..2 {
            for i in 0..end {
                let th = samples[i].q[0] + l as f64 * std::f64::consts::PI;
                let e = (f(&derived[i], l) - curve.mean(th).value) / curve.sd(th).value;
                sum += e * e;
                count += 1;
            }
        }
        out.push((name.to_string(), (sum / count as f64).sqrt()));
    }
    out
}

fn crank_axis(samples: &[Sample], derived: &[Derived]) -> Vec<f64> {
    // Unwrapped crank angle of the right pedal from the first sample's position in [0, 360).
    let start = derived[0].crank_deg;
    samples
        .iter()
        .map(|s| start + (s.q[0] - samples[0].q[0]).to_degrees())
        .collect()
}

/// Series against crank angle, wrapped into [0, 360) with a NaN break at the wrap.
fn wrapped(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut xs = Vec::with_capacity(x.len() + 2);
    let mut ys = Vec::with_capacity(x.len() + 2);
    let mut prev: Option<f64> = None;
    for (&xi, &yi) in x.iter().zip(y) {
        let w = if (xi - 360.0).abs() < 1e-9 {
            360.0
        } else {
            xi.rem_euclid(360.0)
        };
        if let Some(p) = prev
            && w < p
        {
            xs.push(f64::NAN);
            ys.push(f64::NAN);
        }
        xs.push(w);
        ys.push(yi);
        prev = Some(w);
    }
    (xs, ys)
}

/// A series over one crank cycle on a 0–360° axis: `value(i)` of point `i` at its crank angle
/// modulo 360° (the cycle's closing point at 360° rather than 0°), broken by a NaN point where
/// the angle wraps round and where `value` is `None`.
pub(crate) fn cycle_series(
    crank_deg: &[f64],
    value: impl Fn(usize) -> Option<f64>,
) -> (Vec<f64>, Vec<f64>) {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut last_angle: Option<f64> = None;
    for (i, &d) in crank_deg.iter().enumerate() {
        let mut w = d.rem_euclid(360.0);
        if i + 1 == crank_deg.len() && w < 1e-9 {
            w = 360.0;
        }
        match value(i) {
            Some(v) => {
                if last_angle.is_some_and(|last| w < last) {
                    xs.push(f64::NAN);
                    ys.push(f64::NAN);
                }
                xs.push(w);
                ys.push(v);
            }
            None => {
                xs.push(f64::NAN);
                ys.push(f64::NAN);
            }
        }
        last_angle = Some(w);
    }
    (xs, ys)
}

/// The reference's mean ± 1 SD of channel `name` over 0–360° of crank angle, if it has it.
pub(crate) fn reference_band(reference: Option<&ReferenceSet>, name: &str) -> Option<Band> {
    let curve = reference?.get(name)?;
    let x: Vec<f64> = (0..=360).map(|d| d as f64).collect();
    let mean: Vec<f64> = x.iter().map(|d| curve.mean(d.to_radians()).value).collect();
    let sd: Vec<f64> = x.iter().map(|d| curve.sd(d.to_radians()).value).collect();
    Some(Band::mean_sd("reference mean ± SD", x, &mean, &sd, 1.0))
}

fn leg_panel(
    title: &str,
    unit: &str,
    x: &[f64],
    right: &[f64],
    left: &[f64],
    band: Option<Band>,
    leg_axis_own: bool,
) -> Panel {
    let mut p = Panel::new(title, unit);
    if let Some(b) = band {
        p = p.with_band(b);
    }
    let (xr, yr) = wrapped(x, right);
    p = p.with_series(Series::new("right", xr, yr).with_colour(0));
    // The left leg is plotted at its own crank angle (θ + 180°) when comparing with the
    // reference, which is indexed by each pedal's own angle.
    let xl: Vec<f64> = if leg_axis_own {
        x.iter().map(|v| v + 180.0).collect()
    } else {
        x.to_vec()
    };
    let (xl, yl) = wrapped(&xl, left);
    p.with_series(
        Series::new(
            if leg_axis_own {
                "left (at its own crank angle)"
            } else {
                "left"
            },
            xl,
            yl,
        )
        .with_colour(1)
        .with_style(Style::Dashed),
    )
}

/// Write the figures of one revolution.
pub fn write_figures(
    dir: &Path,
    title: &str,
    caption: &str,
    sys: &System,
    samples: &[Sample],
    derived: &[Derived],
    reference: Option<&ReferenceSet>,
) -> Result<(), OutputError> {
    let x = crank_axis(samples, derived);
    let col = |f: &dyn Fn(&Derived) -> f64| -> Vec<f64> { derived.iter().map(f).collect() };
    // Kinematics.
    let mut fig = Figure::new(format!("Kinematics: {title}"))
        .with_caption(caption)
        .with_columns(2);
    for (j, name) in ["hip flexion", "knee flexion", "ankle dorsiflexion"]
        .iter()
        .enumerate()
    {
        fig = fig.with_panel(leg_panel(
            name,
            "angle [deg]",
            &x,
            &col(&|d| d.joint_deg[0][j]),
            &col(&|d| d.joint_deg[1][j]),
            None,
            false,
        ));
    }
    fig = fig.with_panel(leg_panel(
        "pedal angle",
        "angle [deg]",
        &x,
        &col(&|d| d.pedal_angle_deg[0]),
        &col(&|d| d.pedal_angle_deg[1]),
        reference_band(reference, "pedal_angle_deg"),
        true,
    ));
    write_svg(dir.join("kinematics.svg"), &fig)?;
    // Kinetics.
    let mut fig = Figure::new(format!("Kinetics: {title}"))
        .with_caption(caption)
        .with_columns(2);
    let (xt, yt) = wrapped(&x, &col(&|d| d.crank_torque[0] + d.crank_torque[1]));
    fig = fig.with_panel(
        Panel::new("crank torque, both legs", "torque [N m]")
            .with_series(Series::new("total", xt, yt)),
    );
    fig = fig.with_panel(leg_panel(
        "crank torque per leg",
        "torque [N m]",
        &x,
        &col(&|d| d.crank_torque[0]),
        &col(&|d| d.crank_torque[1]),
        reference_band(reference, "crank_torque"),
        true,
    ));
    for (k, (name, rname)) in [
        ("pedal force x (forward)", "pedal_force_x"),
        ("pedal force y (up)", "pedal_force_y"),
        ("tangential pedal force", "tangential_force"),
        ("radial pedal force", "radial_force"),
    ]
    .iter()
    .enumerate()
    {
        fig = fig.with_panel(leg_panel(
            name,
            "force [N]",
            &x,
            &col(&|d| d.pedal_force[0][k]),
            &col(&|d| d.pedal_force[1][k]),
            reference_band(reference, rname),
            true,
        ));
    }
    for (j, (name, rname)) in [
        ("net hip moment (flexion +)", "hip_moment"),
        ("net knee moment (flexion +)", "knee_moment"),
        ("net ankle moment (dorsiflexion +)", "ankle_moment"),
    ]
    .iter()
    .enumerate()
    {
        fig = fig.with_panel(leg_panel(
            name,
            "moment [N m]",
            &x,
            &col(&|d| d.net_moment[0][j]),
            &col(&|d| d.net_moment[1][j]),
            reference_band(reference, rname),
            true,
        ));
    }
    write_svg(dir.join("kinetics.svg"), &fig)?;
    // Muscles (right leg).
    let n = sys.n_muscles();
    let mut fig = Figure::new(format!("Right-leg excitations and activations: {title}"))
        .with_caption(caption)
        .with_columns(3);
    for m in 0..n {
        let id = sys.muscle_id(crate::skeleton::Leg::Right, m);
        let (xe, ye) = wrapped(
            &x,
            &samples.iter().map(|s| s.excitation[id]).collect::<Vec<_>>(),
        );
        let (xa, ya) = wrapped(
            &x,
            &samples.iter().map(|s| s.activation[id]).collect::<Vec<_>>(),
        );
        let mut p = Panel::new(
            sys.model.muscles[m].name.clone(),
            "excitation, activation [-]",
        );
        p.y_range = Some((0.0, 1.0));
        fig = fig.with_panel(
            p.with_series(
                Series::new("excitation", xe, ye)
                    .with_colour(2)
                    .with_style(Style::Dashed),
            )
            .with_series(Series::new("activation", xa, ya).with_colour(0)),
        );
    }
    write_svg(dir.join("muscles.svg"), &fig)?;
    // Forces (right leg), one quantity per axis: tendon force [N] here, powers [W] below.
    let mut fig = Figure::new(format!("Right-leg muscle forces: {title}"))
        .with_caption(caption)
        .with_columns(3);
    for m in 0..n {
        let id = sys.muscle_id(crate::skeleton::Leg::Right, m);
        let (xf, yf) = wrapped(&x, &col(&|d| d.tendon_force[id]));
        fig = fig.with_panel(
            Panel::new(sys.model.muscles[m].name.clone(), "force [N]")
                .with_series(Series::new("tendon force", xf, yf).with_colour(0)),
        );
    }
    write_svg(dir.join("muscle_forces.svg"), &fig)?;
    // Energetics (right leg): metabolic rate and CE power, both in W.
    let mut fig = Figure::new(format!("Right-leg muscle energetics: {title}"))
        .with_caption(caption)
        .with_columns(3);
    for m in 0..n {
        let id = sys.muscle_id(crate::skeleton::Leg::Right, m);
        let (xm, ym) = wrapped(&x, &col(&|d| d.metabolic_exact[id]));
        let (xp, yp) = wrapped(&x, &col(&|d| d.ce_power[id]));
        fig = fig.with_panel(
            Panel::new(sys.model.muscles[m].name.clone(), "power [W]")
                .with_series(Series::new("metabolic rate", xm, ym).with_colour(3))
                .with_series(
                    Series::new("CE power", xp, yp)
                        .with_colour(4)
                        .with_style(Style::Dashed),
                ),
        );
    }
    write_svg(dir.join("energetics.svg"), &fig)?;
    Ok(())
}

/// Write `timeseries.csv` for one revolution.
pub fn write_time_series(
    path: &Path,
    sys: &System,
    samples: &[Sample],
    derived: &[Derived],
    comments: &[String],
) -> Result<(), OutputError> {
    let mut table = Table::new();
    for c in comments {
        table.push_comment(c.clone())?;
    }
    for (name, values) in analysis::time_series(sys, samples, derived) {
        table.push_column(name, values)?;
    }
    Ok(write_csv(path, &table)?)
}

/// Derive, summarise and write one revolution's CSV and figures; returns the summary and the
/// RMSD table.
pub fn write_revolution(
    dir: &Path,
    title: &str,
    caption: &str,
    sys: &System,
    samples: &[Sample],
    reference: Option<&ReferenceSet>,
    comments: &[String],
) -> Result<(RevolutionSummary, Vec<(String, f64)>), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateDir {
        dir: dir.to_path_buf(),
        source,
    })?;
    let derived: Vec<Derived> = samples.iter().map(|s| analysis::derive(sys, s)).collect();
    let summary = analysis::summarise(sys, samples, &derived);
    let rmsd = reference
        .map(|r| rmsd_against_reference(r, samples, &derived))
        .unwrap_or_default();
    write_time_series(
        &dir.join("timeseries.csv"),
        sys,
        samples,
        &derived,
        comments,
    )?;
    write_figures(dir, title, caption, sys, samples, &derived, reference)?;
    write_opensim(dir, sys, samples, &derived, &[("pedalopt_title", title)])?;
    Ok((summary, rmsd))
}

/// The OpenSim name of every global muscle (right leg first): the model file's `opensim_name`
/// (of the right leg's muscle; `_r` becomes `_l` for the left), or pedalopt's label
/// (`GMAX_r`). Two muscles with one OpenSim name (a hand-made model) would give two columns
/// of one name: then every muscle keeps pedalopt's label.
fn opensim_muscle_names(sys: &System) -> Vec<String> {
    let names: Vec<Option<&String>> = sys
        .model
        .file
        .muscles
        .iter()
        .map(|m| m.opensim_name.as_ref())
        .collect();
    let repeated = names
        .iter()
        .enumerate()
        .any(|(i, n)| n.is_some() && names[..i].contains(n));
    let n = sys.n_muscles();
    (0..2 * n)
        .map(|id| match names.get(id % n).copied().flatten() {
            Some(name) if !repeated && id >= n => match name.strip_suffix("_r") {
                Some(stem) => format!("{stem}_l"),
                None => format!("{name}_l"),
            },
            Some(name) if !repeated => name.clone(),
            _ => sys.muscle_label(id),
        })
        .collect()
}

/// The OpenSim (Moco) state columns of a revolution and their values per sample: crank angle
/// and speed, each leg's hip flexion, knee angle (flexion positive) and ankle angle
/// (dorsiflexion positive) and their speeds [rad, rad/s], then per muscle (right leg first)
/// activation and fibre length [m] (docs/OPENSIM.md).
fn opensim_states(
    sys: &System,
    muscle_names: &[String],
    samples: &[Sample],
    derived: &[Derived],
) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut names = vec![
        "/jointset/ground_crank/crank_angle/value".to_string(),
        "/jointset/ground_crank/crank_angle/speed".to_string(),
    ];
    for side in ["r", "l"] {
        for (joint, coord) in [
            ("hip", "hip_flexion"),
            ("knee", "knee_angle"),
            ("ankle", "ankle_angle"),
        ] {
            names.push(format!("/jointset/{joint}_{side}/{coord}_{side}/value"));
            names.push(format!("/jointset/{joint}_{side}/{coord}_{side}/speed"));
        }
    }
    let nm = 2 * sys.n_muscles();
    for m in muscle_names {
        names.push(format!("/forceset/{m}/activation"));
        names.push(format!("/forceset/{m}/fiber_length"));
    }
    let rows = samples
        .iter()
        .zip(derived)
        .map(|(s, d)| {
            let mut r = vec![s.q[0], s.v[0]];
            for l in 0..2 {
                for j in 0..3 {
                    r.push(d.joint_deg[l][j].to_radians());
                    r.push(d.joint_velocity[l][j]);
                }
            }
            for id in 0..nm {
                let l_opt = sys.model.muscles[id % sys.n_muscles()].optimal_length;
                r.push(s.activation[id]);
                r.push(s.fibre_length[id] * l_opt);
            }
            r
        })
        .collect();
    (names, rows)
}

/// Write a revolution as OpenSim storage files (`crate::io::sto`): `solution.sto` (Moco's
/// trajectory layout: states, then the controls, i.e. each muscle's excitation as
/// `/forceset/<muscle>`), `states.sto` and `controls.sto`. `extra` header lines follow
/// Moco's.
pub fn write_opensim(
    dir: &Path,
    sys: &System,
    samples: &[Sample],
    derived: &[Derived],
    extra: &[(&str, &str)],
) -> Result<(), OutputError> {
    use crate::io::sto::{StoTable, write_sto};
    let muscle_names = opensim_muscle_names(sys);
    let (state_names, state_rows) = opensim_states(sys, &muscle_names, samples, derived);
    let nm = muscle_names.len();
    let control_names: Vec<String> = muscle_names
        .iter()
        .map(|m| format!("/forceset/{m}"))
        .collect();
    let header = |states: usize, controls: usize| {
        let mut h: Vec<(String, String)> = vec![
            ("inDegrees".into(), "no".into()),
            ("num_controls".into(), controls.to_string()),
            ("num_derivatives".into(), "0".into()),
            ("num_multipliers".into(), "0".into()),
            ("num_parameters".into(), "0".into()),
            ("num_slacks".into(), "0".into()),
            ("num_states".into(), states.to_string()),
            ("DataType".into(), "double".into()),
            ("version".into(), "3".into()),
            ("pedalopt_version".into(), crate::commands::tool_version()),
            ("pedalopt_model".into(), sys.model.name.clone()),
        ];
        h.extend(extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
        h
    };
    let time = |i: usize| samples[i].time;
    let table = |names: Vec<String>, rows: Vec<Vec<f64>>, states: usize, controls: usize| {
        let mut columns = vec!["time".to_string()];
        columns.extend(names);
        StoTable {
            header: header(states, controls),
            columns,
            rows: rows
                .into_iter()
                .enumerate()
                .map(|(i, r)| std::iter::once(time(i)).chain(r).collect())
                .collect(),
        }
    };
    let controls: Vec<Vec<f64>> = samples.iter().map(|s| s.excitation.clone()).collect();
    let ns = state_names.len();
    let mut both_names = state_names.clone();
    both_names.extend(control_names.clone());
    let both_rows: Vec<Vec<f64>> = state_rows
        .iter()
        .zip(&controls)
        .map(|(a, b)| a.iter().chain(b).copied().collect())
        .collect();
    write_sto(
        &dir.join("solution.sto"),
        &table(both_names, both_rows, ns, nm),
    )?;
    write_sto(
        &dir.join("states.sto"),
        &table(state_names, state_rows, ns, 0),
    )?;
    write_sto(
        &dir.join("controls.sto"),
        &table(control_names, controls, 0, nm),
    )?;
    Ok(())
}

/// A criterion's name in a reader's words, for figure titles: the presets spelled out (with
/// their exponent), any other name as it is.
pub fn criterion_in_words(name: &str) -> String {
    let upper = name.to_uppercase();
    let words = match upper.as_str() {
        "TRACKING" => Some("tracking of measured pedaling".to_string()),
        "ENERGY" => Some("minimum metabolic energy".to_string()),
        "SMOOTH-ENERGY" => Some("smooth pedaling + minimum metabolic energy".to_string()),
        "FDOT" => Some("minimum muscle force rate".to_string()),
        _ => [("STRESS", "stress"), ("ACT", "activation")]
            .iter()
            .find_map(|(prefix, word)| {
                let p = upper.strip_prefix(prefix)?;
                p.parse::<f64>().ok()?;
                Some(format!("minimum {word}^{p}"))
            }),
    };
    match words {
        Some(w) => format!("{w} ({name})"),
        None => name.to_string(),
    }
}

/// Which reference channels are raw and which derived (for reports).
pub fn reference_provenance(reference: &ReferenceSet) -> Vec<(String, Option<String>)> {
    reference
        .curves()
        .map(|c| (c.name().to_string(), c.derived().map(String::from)))
        .collect()
}

/// The built-in channels the model tracks by default (TRACKING, and the "average of the
/// tracked channels" of every report).
pub const DEFAULT_TRACKED: [Channel; 4] = [
    Channel::PedalForceX,
    Channel::PedalForceY,
    Channel::PedalAngle,
    Channel::CrankTorque,
];

/// The names of [`DEFAULT_TRACKED`] (`pedal_force_x`, `pedal_force_y`, `pedal_angle_deg`,
/// `crank_torque`).
pub fn default_tracked_names() -> [&'static str; 4] {
    DEFAULT_TRACKED.map(Channel::name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cycle's closing point sits at 360°, a wrap inside the data breaks the line, and so
    /// does a point without a value.
    #[test]
    fn the_cycle_is_drawn_from_0_to_360_and_broken_at_a_wrap() {
        let (x, y) = cycle_series(&[0.0, 120.0, 240.0, 360.0], |i| {
            Some([1.0, 2.0, 3.0, 4.0][i])
        });
        assert_eq!(x, vec![0.0, 120.0, 240.0, 360.0]);
        assert_eq!(y, vec![1.0, 2.0, 3.0, 4.0]);
        let (x, y) = cycle_series(&[300.0, 350.0, 400.0], |i| Some([1.0, 2.0, 3.0][i]));
        assert_eq!(x.len(), 4);
        assert!(x[2].is_nan() && y[2].is_nan());
        assert_eq!((x[3], y[3]), (40.0, 3.0));
        let (x, y) = cycle_series(&[0.0, 10.0, 20.0], |i| (i != 1).then_some(1.0));
        assert!(x[1].is_nan() && y[1].is_nan());
        assert_eq!((x[2], y[2]), (20.0, 1.0));
    }
}
