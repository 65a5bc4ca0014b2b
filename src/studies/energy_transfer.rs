//! Energy transfer by the biarticular muscles over the pedal cycle (seed Ch. 7, Analysis,
//! PDF p. 87, and Fig. 7.4), from a run's `timeseries.csv` (right leg).
//!
//! The seed's two measures, in its words:
//! - "Total energy transferred to or from a joint can be determined by comparing the total
//!   joint power to the summed muscle tendon unit power produced by the muscles about that
//!   joint." Here, per joint j: the **joint power** τ_j β̇_j (net moment, passive included),
//!   the **summed MTU power** Σ_{m crosses j} (−F_T,m L̇_MTU,m), and the **transferred power**
//!   = the muscles' power at the joint Σ_m r_mj F_T,m β̇_j minus the summed MTU power (the
//!   passive joint moment's power is left out of the comparison, so that the difference is
//!   the biarticular muscles' alone): positive when energy arrives at the joint from another.
//! - Per biarticular muscle, after Bobbert et al. (1986), its power at a joint is its moment
//!   there times the joint's angular velocity, P_mj = r_mj F_T,m β̇_j; these sum over its
//!   joints to its MTU power. The **power it transfers to joint j** is P_mj minus its MTU
//!   power, i.e. −P_mk at its other joint k: a muscle absorbing at the knee (P_m,knee < 0)
//!   while its MTU is isometric delivers that energy at the hip. Summed over the biarticular
//!   muscles crossing j this is the joint's transferred power above.
//!
//! The time courses are written to `energy_transfer_<model>.csv` beside the report, the
//! integrals (trapezoidal rule over the rows, in J per revolution) are the report's table,
//! and the standard model's courses are drawn in `energy_transfer.svg` (the seed's Fig. 7.4
//! layout: a–c per joint, d–f per muscle).

use super::report::{StudyError, header, row};
use crate::io::csv::{Table, read_csv, write_csv};
use crate::io::plot::{Figure, Panel, Series, Style, write_svg};
use crate::model::Joint;
use crate::system::System;
use std::fmt::Write;
use std::path::Path;

/// The joints' names in `timeseries.csv` columns ([`Joint::name`], in [`Joint::ALL`] order).
const JOINTS: [&str; 3] = ["hip", "knee", "ankle"];

/// One model's energy-transfer time courses (right leg).
pub struct Transfer {
    pub label: String,
    pub time: Vec<f64>,
    pub crank_deg: Vec<f64>,
    /// Named columns: `{joint}_joint_power_w`, `{joint}_summed_mtu_power_w`,
    /// `{joint}_transferred_power_w`; per biarticular muscle `{muscle}_at_{joint}_w` (its
    /// power at the joint), `{muscle}_to_{joint}_w` (what it transfers to the joint) and, for
    /// a two-joint muscle, `{muscle}_{a}_to_{b}_w`: what one end absorbs while the other
    /// generates, min(|P_a|, |P_b|), when P_a < 0 < P_b.
    pub columns: Vec<(String, Vec<f64>)>,
    /// The biarticular muscles (names without the leg suffix) and the joints they cross.
    pub biarticular: Vec<(String, Vec<usize>)>,
}

impl Transfer {
    /// The time courses of a run from its `timeseries.csv`; `sys` is the run's model.
    pub fn from_run(sys: &System, label: &str, run_dir: &Path) -> Result<Transfer, StudyError> {
        let t = read_csv(run_dir.join("timeseries.csv"))?;
        let col = |name: &str| -> Result<Vec<f64>, StudyError> { Ok(t.column(name)?.to_vec()) };
        let time = col("time_s")?;
        let crank_deg = col("crank_angle_deg")?;
        let rows = time.len();
        let mut columns = Vec::new();
        let mut summed_mtu = vec![vec![0.0; rows]; 3];
        let mut muscle_power = vec![vec![0.0; rows]; 3];
        let mut biarticular = Vec::new();
        let mut per_muscle = Vec::new();
        for mp in &sys.model.muscles {
            let name = format!("{}_r", mp.name);
            let crossed: Vec<usize> = (0..3).filter(|&j| mp.path.crosses(Joint::ALL[j])).collect();
            let mtu = col(&format!("{name}_mtu_power_w"))?;
            let mut at_joint = Vec::new();
            for &j in &crossed {
                let moment = col(&format!("{name}_{}_moment_nm", JOINTS[j]))?;
                let velocity = col(&format!("{}_velocity_rad_s_r", JOINTS[j]))?;
                let p: Vec<f64> = moment.iter().zip(&velocity).map(|(m, w)| m * w).collect();
                for i in 0..rows {
                    summed_mtu[j][i] += mtu[i];
                    muscle_power[j][i] += p[i];
                }
                at_joint.push((j, p));
            }
            if crossed.len() >= 2 {
                for (j, p) in &at_joint {
                    let to_j: Vec<f64> = p.iter().zip(&mtu).map(|(p, m)| p - m).collect();
                    per_muscle.push((format!("{}_at_{}_w", mp.name, JOINTS[*j]), p.clone()));
                    per_muscle.push((format!("{}_to_{}_w", mp.name, JOINTS[*j]), to_j));
                }
                if let [(a, pa), (b, pb)] = &at_joint[..] {
                    // Instantaneous transfer between the two ends: what one end absorbs while
                    // the other generates, min(|P_a|, |P_b|), by direction.
                    let (mut a_to_b, mut b_to_a) = (vec![0.0; rows], vec![0.0; rows]);
                    for i in 0..rows {
                        let moved = pa[i].abs().min(pb[i].abs());
                        if pa[i] < 0.0 && pb[i] > 0.0 {
                            a_to_b[i] = moved;
                        } else if pb[i] < 0.0 && pa[i] > 0.0 {
                            b_to_a[i] = moved;
                        }
                    }
                    let (na, nb) = (JOINTS[*a], JOINTS[*b]);
                    per_muscle.push((format!("{}_{na}_to_{nb}_w", mp.name), a_to_b));
                    per_muscle.push((format!("{}_{nb}_to_{na}_w", mp.name), b_to_a));
                }
                biarticular.push((mp.name.clone(), crossed));
            }
        }
        for j in 0..3 {
            let joint_power = col(&format!("{}_power_w_r", JOINTS[j]))?;
            let transferred: Vec<f64> = (0..rows)
                .map(|i| muscle_power[j][i] - summed_mtu[j][i])
                .collect();
            columns.push((format!("{}_joint_power_w", JOINTS[j]), joint_power));
            columns.push((
                format!("{}_summed_mtu_power_w", JOINTS[j]),
                summed_mtu[j].clone(),
            ));
            columns.push((format!("{}_transferred_power_w", JOINTS[j]), transferred));
        }
        columns.extend(per_muscle);
        Ok(Transfer {
            label: label.to_string(),
            time,
            crank_deg,
            columns,
            biarticular,
        })
    }

    fn column(&self, name: &str) -> &[f64] {
        &self
            .columns
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("energy-transfer column {name}"))
            .1
    }

    /// Trapezoidal integrals over the revolution [J]: (positive part, negative part, net).
    pub fn integral(&self, name: &str) -> (f64, f64, f64) {
        let y = self.column(name);
        let mut out = (0.0, 0.0, 0.0);
        for i in 1..self.time.len() {
            let dt = self.time[i] - self.time[i - 1];
            out.0 += 0.5 * dt * (y[i - 1].max(0.0) + y[i].max(0.0));
            out.1 += 0.5 * dt * (y[i - 1].min(0.0) + y[i].min(0.0));
            out.2 += 0.5 * dt * (y[i - 1] + y[i]);
        }
        out
    }

    /// Write the time courses as CSV.
    pub fn write_csv(&self, path: &Path) -> Result<(), StudyError> {
        let mut table = Table::new();
        table.push_comment(format!(
            "pedalopt {} energy transfer of {} (right leg), see studies::energy_transfer",
            env!("CARGO_PKG_VERSION"),
            self.label
        ))?;
        table.push_column("time_s", self.time.clone())?;
        table.push_column("crank_angle_deg", self.crank_deg.clone())?;
        for (n, v) in &self.columns {
            table.push_column(n.clone(), v.clone())?;
        }
        Ok(write_csv(path, &table)?)
    }
}

/// The report section: per model the integrated joint, summed-MTU and transferred energy per
/// joint, and each biarticular muscle's transfer with its direction; the figure of the first
/// (standard) model. Writes the CSV files and the figure into `dir`.
pub fn section(dir: &Path, transfers: &[Transfer]) -> Result<String, StudyError> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Energy transfer over the cycle (seed Fig. 7.4; right leg, J per revolution)\n"
    );
    let _ = writeln!(
        md,
        "The seed's measures (Ch. 7, Analysis, PDF p. 87): per joint, the joint power (net moment × angular velocity) against the summed MTU power of the muscles about the joint; the difference between the muscles' power at the joint and that sum is the energy the biarticular muscles transferred to it (+) or away from it (−). Per biarticular muscle, its power at a joint (its moment there × the joint's angular velocity) minus its MTU power is what it transfers to that joint. Definitions and signs: `src/studies/energy_transfer.rs`; time courses: `energy_transfer_<model>.csv`; the standard model's in `energy_transfer.svg`. Integrals by the trapezoidal rule over the points.\n"
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "joint",
            "joint power net",
            "summed MTU power net",
            "transferred +",
            "transferred −",
            "transferred net"
        ])
    );
    for t in transfers {
        for jn in JOINTS {
            let jp = t.integral(&format!("{jn}_joint_power_w"));
            let mtu = t.integral(&format!("{jn}_summed_mtu_power_w"));
            let tr = t.integral(&format!("{jn}_transferred_power_w"));
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    t.label.clone(),
                    jn.to_string(),
                    format!("{:.2}", jp.2),
                    format!("{:.2}", mtu.2),
                    format!("{:.2}", tr.0),
                    format!("{:.2}", tr.1),
                    format!("{:.2}", tr.2),
                ])
            );
        }
    }
    let _ = writeln!(
        md,
        "\nPer biarticular muscle (joints a, b): its energy at each joint (+ generated there, − absorbed), its MTU work, what it transfers to each joint (its energy at the joint minus its MTU work; + arrives), and the energy moved between its ends by direction (what one end absorbs while the other generates, min(|P_a|, |P_b|) integrated). The seed's reading of its standard model (PDF pp. 93, 111): HAMS transferred the most, from the knee to the hip in the downstroke; RECT from the hip to the knee in the downstroke and a little from the knee to the hip in the upstroke; GAST the least, from the ankle to the knee in the upstroke. The seed gives no integrated values.\n"
    );
    let _ = writeln!(
        md,
        "{}",
        header(&[
            "model",
            "muscle",
            "a / b",
            "at a net [J]",
            "at b net [J]",
            "MTU net [J]",
            "to a net [J]",
            "to b net [J]",
            "a → b [J]",
            "b → a [J]"
        ])
    );
    for t in transfers {
        for (m, crossed) in &t.biarticular {
            let [a, b] = crossed[..] else {
                continue;
            };
            let (na, nb) = (JOINTS[a], JOINTS[b]);
            let net = |name: String| format!("{:.2}", t.integral(&name).2);
            let at_a = t.integral(&format!("{m}_at_{na}_w")).2;
            let at_b = t.integral(&format!("{m}_at_{nb}_w")).2;
            let _ = writeln!(
                md,
                "{}",
                row(&[
                    t.label.clone(),
                    m.clone(),
                    format!("{na} / {nb}"),
                    format!("{at_a:.2}"),
                    format!("{at_b:.2}"),
                    format!("{:.2}", at_a + at_b),
                    net(format!("{m}_to_{na}_w")),
                    net(format!("{m}_to_{nb}_w")),
                    net(format!("{m}_{na}_to_{nb}_w")),
                    net(format!("{m}_{nb}_to_{na}_w")),
                ])
            );
        }
    }
    let _ = writeln!(md);
    for t in transfers {
        t.write_csv(&dir.join(format!("energy_transfer_{}.csv", t.label)))?;
    }
    if let Some(t) = transfers.first() {
        let mut fig = Figure::new(format!(
            "Energy transfer by the biarticular muscles, {} model (right leg)",
            t.label
        ))
        .with_columns(3);
        for jn in JOINTS {
            let series = [
                ("joint power", format!("{jn}_joint_power_w"), Style::Solid),
                (
                    "summed MTU power",
                    format!("{jn}_summed_mtu_power_w"),
                    Style::Dashed,
                ),
                (
                    "transferred power",
                    format!("{jn}_transferred_power_w"),
                    Style::Solid,
                ),
            ];
            let mut p = Panel::new(format!("{jn}: power"), "power [W]");
            for (k, (name, col, style)) in series.into_iter().enumerate() {
                p = p.with_series(
                    Series::new(name, t.crank_deg.clone(), t.column(&col).to_vec())
                        .with_colour(k)
                        .with_style(style),
                );
            }
            fig = fig.with_panel(p);
        }
        for (j, jn) in JOINTS.iter().enumerate() {
            let mut p = Panel::new(format!("transferred to the {jn}, by muscle"), "power [W]");
            for (k, (m, crossed)) in t.biarticular.iter().enumerate() {
                if crossed.contains(&j) {
                    p = p.with_series(
                        Series::new(
                            m.clone(),
                            t.crank_deg.clone(),
                            t.column(&format!("{m}_to_{jn}_w")).to_vec(),
                        )
                        .with_colour(k + 3),
                    );
                }
            }
            fig = fig.with_panel(p);
        }
        write_svg(dir.join("energy_transfer.svg"), &fig)?;
    }
    Ok(md)
}
