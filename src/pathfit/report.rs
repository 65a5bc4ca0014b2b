//! The fit report: what `pedalopt fit-paths` prints.

use super::fit::{FitOptions, MuscleFit};
use super::geometry::Joint;
use std::fmt;
use std::path::PathBuf;

/// Result of `run_fit_paths`: one fit per model muscle, in model order.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// Model file the muscles and ranges were read from.
    pub model_path: PathBuf,
    /// Geometry file the paths were read from.
    pub geometry_path: PathBuf,
    /// Fit settings used.
    pub options: FitOptions,
    /// One fit per `[[muscle]]` of the model file, in file order.
    pub fits: Vec<MuscleFit>,
    /// Whether the `path` tables were written into the model file.
    pub written: bool,
    /// Short name of the geometry's source (`provenance.label`); `None`: gait10dof18musc (S2).
    pub geometry_label: Option<String>,
    /// Whether the geometry has paths with wrap objects (their exact moment arms are analytic).
    pub wrapped: bool,
}

impl FitReport {
    /// The fit of a muscle by pedalopt name (`GMAX`) or OpenSim name (`glut_max_r`).
    pub fn fit(&self, name: &str) -> Option<&MuscleFit> {
        self.fits
            .iter()
            .find(|f| f.name == name || f.opensim_name == name)
    }

    /// `source` string written into each `[muscle.path]`. The geometry path is given relative
    /// to the repository root when it lies below it (whatever the working directory), so that
    /// model files carry no machine-specific paths.
    pub fn path_source(&self) -> String {
        let geometry = crate::paths::display_relative_to_crate(&self.geometry_path);
        format!(
            "fitted by `pedalopt fit-paths` to {} via points ({}); ranges {}; \
             separable 4th-order polynomial (SPEC §3)",
            self.geometry_label
                .as_deref()
                .unwrap_or("S2 gait10dof18musc"),
            geometry.display(),
            self.options.ranges.describe()
        )
    }
}

fn joint_list(fit: &MuscleFit) -> String {
    fit.joints()
        .iter()
        .map(|j| j.name())
        .collect::<Vec<_>>()
        .join("+")
}

fn per_joint(fit: &MuscleFit, value: impl Fn(&super::fit::MomentArmFit) -> String) -> String {
    fit.moment_arms
        .iter()
        .map(|m| format!("{} {}", m.joint.name(), value(m)))
        .collect::<Vec<_>>()
        .join(", ")
}

impl fmt::Display for FitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.options;
        writeln!(
            f,
            "MTU path fit: {} <- {}",
            self.model_path.display(),
            self.geometry_path.display()
        )?;
        writeln!(
            f,
            "grid: {}, step {} deg; weights: length {} /m, moment arm {} /(m/rad); \
             exact moment arms by central differences, conditional active set frozen{}; \
             cond = 2-norm condition number of the column-equilibrated (raw) LSQ matrix, \
             solved by SVD",
            o.ranges.describe(),
            o.grid_step_deg,
            o.length_weight,
            o.moment_arm_weight,
            if self.wrapped {
                " (paths with wrap objects: analytic, envelope theorem)"
            } else {
                ""
            }
        )?;
        // OpenSim names up to 13 characters (gait10dof18musc) keep the original layout.
        let name_width = self
            .fits
            .iter()
            .map(|fit| fit.opensim_name.chars().count())
            .max()
            .unwrap_or(0)
            .max(13);
        writeln!(f)?;
        writeln!(
            f,
            "{:<6} {:<w$} {:<11} {:>6} {:>9} {:>9}  {:<24} {:<24} {:>8} {:>8}",
            "muscle",
            "opensim",
            "joints",
            "grid",
            "L rms mm",
            "L max mm",
            "r rms mm",
            "r max mm",
            "cond",
            "cond raw",
            w = name_width
        )?;
        for fit in &self.fits {
            writeln!(
                f,
                "{:<6} {:<w$} {:<11} {:>6} {:>9.4} {:>9.4}  {:<24} {:<24} {:>8.1e} {:>8.1e}",
                fit.name,
                fit.opensim_name,
                joint_list(fit),
                fit.grid_points,
                fit.rms_length_mm,
                fit.max_length_mm,
                per_joint(fit, |m| format!("{:.3}", m.rms_mm)),
                per_joint(fit, |m| format!("{:.3}", m.max_mm)),
                fit.condition_number,
                fit.condition_number_unscaled,
                w = name_width
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "exact moment arms over the grid [cm] (-dL/dθ; + = flexor / dorsiflexor), \
             exact MTU length range [m], worst length-error configuration [deg]:"
        )?;
        writeln!(
            f,
            "{:<6} {:<16} {:<16} {:<16} {:<15} {:<22}",
            "muscle", "hip", "knee", "ankle", "length", "max |ΔL| at"
        )?;
        for fit in &self.fits {
            let cell = |j: Joint| {
                fit.moment_arm(j).map_or("-".to_string(), |m| {
                    format!(
                        "{:+.2}..{:+.2}",
                        m.exact_min_mm / 10.0,
                        m.exact_max_mm / 10.0
                    )
                })
            };
            let at = fit.max_length_error_at;
            let at = fit
                .joints()
                .iter()
                .map(|&j| format!("{} {:.0}", j.name(), at.get(j).to_degrees()))
                .collect::<Vec<_>>()
                .join(", ");
            writeln!(
                f,
                "{:<6} {:<16} {:<16} {:<16} {:<15} {:<22}",
                fit.name,
                cell(Joint::Hip),
                cell(Joint::Knee),
                cell(Joint::Ankle),
                format!(
                    "{:.4}..{:.4}",
                    fit.exact_length_range[0], fit.exact_length_range[1]
                ),
                at
            )?;
        }
        let switches: Vec<_> = self
            .fits
            .iter()
            .flat_map(|fit| fit.switches_in_range.iter().map(move |s| (fit, s)))
            .collect();
        if !switches.is_empty() {
            writeln!(f)?;
            writeln!(
                f,
                "conditional path points switching inside the fitted range (max over the grid \
                 of the other joint):"
            )?;
            for (fit, s) in switches {
                writeln!(
                    f,
                    "  {:<6} {:<13} active for {} {:.2}..{:.2} deg: switch at {:.2} deg, \
                     length jump {:.3} mm, moment-arm jump {:.2} mm",
                    fit.name,
                    s.switch.point,
                    s.switch.joint.name(),
                    s.switch.active_from.to_degrees(),
                    s.switch.active_to.to_degrees(),
                    s.angle.to_degrees(),
                    s.length_jump_mm,
                    s.moment_arm_jump_mm
                )?;
            }
        }
        if self.written {
            writeln!(f)?;
            writeln!(
                f,
                "wrote {} [muscle.path] tables into {}",
                self.fits.len(),
                self.model_path.display()
            )?;
        }
        Ok(())
    }
}
