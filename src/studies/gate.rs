//! Study Two's realism gate: before a 10-muscle design's metabolic cost is compared with the
//! standard model's, the study checks that the design can still pedal like the standard model.
//! A design passes when
//! 1. **tracking**: its TRACKING optimum's objective is within [`TRACKING_TOLERANCE`] (10 %)
//!    of the standard model's — it reproduces the measured pedaling about as well;
//! 2. **strength**: its mean isometric strength along the standard model's pedaling trajectory
//!    is within [`STRENGTH_TOLERANCE`] (±5 %) of the standard model's, for each of the six joint
//!    actions (hip flexion / extension, knee flexion / extension, ankle dorsiflexion /
//!    plantarflexion). The trajectory is the right leg's joint angles at the points of the
//!    standard model's TRACKING optimum (the model pedaling like the data); the strength at a
//!    posture is [`crate::strength::joint_strength`] (full activation, isometric, passive
//!    moments excluded).
//!
//! A design that fails either check is reported as failing in the study, with its numbers; the
//! study still compares its cost, marked so that the comparison is not read as one between
//! designs that pedal alike.

use crate::commands::solve::SolveSummary;
use crate::strength::{JointStrength, joint_strength};
use crate::system::System;

/// Largest relative difference of a design's TRACKING objective from the standard model's.
pub const TRACKING_TOLERANCE: f64 = 0.10;

/// Largest relative difference of a design's mean strength along the standard model's
/// pedaling trajectory from the standard model's, per joint action.
pub const STRENGTH_TOLERANCE: f64 = 0.05;

/// Joint actions in [`JointStrength`] order: per joint (positive direction, negative direction).
pub const ACTIONS: [[&str; 2]; 3] = [
    ["hip flexion", "hip extension"],
    ["knee flexion", "knee extension"],
    ["ankle dorsiflexion", "ankle plantarflexion"],
];

/// Mean strength over the postures `angles_deg` (hip, knee, ankle [deg]).
pub fn mean_strength(sys: &System, angles_deg: &[[f64; 3]]) -> JointStrength {
    let mut mean = [[0.0; 2]; 3];
    for a in angles_deg {
        let s = joint_strength(sys, &a.map(f64::to_radians));
        for j in 0..3 {
            for d in 0..2 {
                mean[j][d] += s[j][d] / angles_deg.len() as f64;
            }
        }
    }
    mean
}

/// A TRACKING solve's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingOutcome {
    pub objective: f64,
    pub converged: bool,
}

impl From<&SolveSummary> for TrackingOutcome {
    fn from(s: &SolveSummary) -> TrackingOutcome {
        TrackingOutcome {
            objective: s.objective,
            converged: s.converged,
        }
    }
}

/// The gate's verdict on one design.
#[derive(Debug, Clone, PartialEq)]
pub struct GateResult {
    pub label: String,
    /// Whether the design's and the standard model's TRACKING solves converged.
    pub converged: bool,
    /// TRACKING objective of the design.
    pub tracking_objective: f64,
    /// Design / standard − 1 of the TRACKING objective.
    pub tracking_change: f64,
    /// Mean strength along the trajectory [N m] (signed as [`JointStrength`]).
    pub strength: JointStrength,
    /// Design / standard − 1 of the mean strength's magnitude, per action.
    pub strength_change: [[f64; 2]; 3],
}

impl GateResult {
    /// The verdict from the TRACKING solves' outcomes and the mean strengths.
    pub fn new(
        label: &str,
        standard_tracking: TrackingOutcome,
        design_tracking: TrackingOutcome,
        standard_strength: &JointStrength,
        design_strength: &JointStrength,
    ) -> GateResult {
        let mut strength_change = [[f64::NAN; 2]; 3];
        for j in 0..3 {
            for d in 0..2 {
                strength_change[j][d] =
                    design_strength[j][d].abs() / standard_strength[j][d].abs() - 1.0;
            }
        }
        GateResult {
            label: label.to_string(),
            converged: standard_tracking.converged && design_tracking.converged,
            tracking_objective: design_tracking.objective,
            tracking_change: design_tracking.objective / standard_tracking.objective - 1.0,
            strength: *design_strength,
            strength_change,
        }
    }

    pub fn tracking_ok(&self) -> bool {
        self.converged && self.tracking_change.abs() <= TRACKING_TOLERANCE
    }

    /// Whether action (j, d) is within the strength tolerance (NaN, e.g. an action the standard
    /// model has no strength in, is not).
    pub fn strength_ok(&self, j: usize, d: usize) -> bool {
        self.strength_change[j][d].abs() <= STRENGTH_TOLERANCE
    }

    pub fn passed(&self) -> bool {
        self.tracking_ok() && (0..3).all(|j| (0..2).all(|d| self.strength_ok(j, d)))
    }

    /// What failed, e.g. `tracking +12.0 %; knee extension −7.1 %`, empty when passed.
    pub fn failures(&self) -> String {
        let mut out = Vec::new();
        if !self.converged {
            out.push("TRACKING did not converge".to_string());
        } else if !self.tracking_ok() {
            out.push(format!("tracking {:+.1} %", 100.0 * self.tracking_change));
        }
        for j in 0..3 {
            for d in 0..2 {
                if !self.strength_ok(j, d) {
                    out.push(format!(
                        "{} {:+.1} %",
                        ACTIONS[j][d],
                        100.0 * self.strength_change[j][d]
                    ));
                }
            }
        }
        out.join("; ")
    }

    /// The metabolic table's cell: `passed` or `**failed** (…)`.
    pub fn verdict(&self) -> String {
        if self.passed() {
            "passed".to_string()
        } else {
            format!("**failed** ({})", self.failures())
        }
    }
}

/// The gate's Markdown section.
pub fn section(
    standard_label: &str,
    standard_tracking: &SolveSummary,
    standard_strength: &JointStrength,
    postures: usize,
    results: &[GateResult],
) -> String {
    use super::report::{header, row};
    use std::fmt::Write;
    let mut md = String::new();
    let _ = writeln!(md, "## Realism gate\n");
    let _ = writeln!(
        md,
        "Before its cost is compared, each design must pedal like the {standard_label} model: its TRACKING optimum within {:.0} % of the {standard_label} model's objective ({:.6e}), and its mean isometric strength (full activation, passive moments excluded) along the {standard_label} model's pedaling trajectory (the right leg's joint angles at the {postures} points of its TRACKING optimum, `gate/{standard_label}/`) within ±{:.0} % of the {standard_label} model's, per joint action (`src/studies/gate.rs`). A design that fails is marked in the metabolic table.\n",
        100.0 * TRACKING_TOLERANCE,
        standard_tracking.objective,
        100.0 * STRENGTH_TOLERANCE
    );
    let mut cells = vec!["design", "TRACKING objective", "Δ tracking"];
    for a in ACTIONS.iter().flatten() {
        cells.push(a);
    }
    cells.push("gate");
    let _ = writeln!(md, "{}", header(&cells));
    let mut standard = vec![
        standard_label.to_string(),
        format!("{:.6e}", standard_tracking.objective),
        "–".to_string(),
    ];
    for s in standard_strength.iter().flatten() {
        standard.push(format!("{:.1} N m", s.abs()));
    }
    standard.push("(reference)".to_string());
    let _ = writeln!(md, "{}", row(&standard));
    for r in results {
        let mut c = vec![
            r.label.clone(),
            if r.converged {
                format!("{:.6e}", r.tracking_objective)
            } else {
                "not converged".to_string()
            },
            format!("{:+.1} %", 100.0 * r.tracking_change),
        ];
        for j in 0..3 {
            for d in 0..2 {
                c.push(format!(
                    "{:.1} N m ({:+.1} %)",
                    r.strength[j][d].abs(),
                    100.0 * r.strength_change[j][d]
                ));
            }
        }
        c.push(if r.passed() {
            "passed".into()
        } else {
            "**failed**".into()
        });
        let _ = writeln!(md, "{}", row(&c));
    }
    let _ = writeln!(md);
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(objective: f64, converged: bool) -> TrackingOutcome {
        TrackingOutcome {
            objective,
            converged,
        }
    }

    #[test]
    fn the_gate_applies_both_tolerances() {
        let strength = [[100.0, -200.0], [80.0, -150.0], [40.0, -120.0]];
        let std = summary(0.2, true);
        let same = GateResult::new("A", std, summary(0.21, true), &strength, &strength);
        assert!(same.passed(), "{}", same.failures());
        assert_eq!(same.verdict(), "passed");
        let far = GateResult::new("B", std, summary(0.23, true), &strength, &strength);
        assert!(!far.passed());
        assert_eq!(far.failures(), "tracking +15.0 %");
        let mut weak = strength;
        weak[1][1] = -140.0;
        let w = GateResult::new("C", std, summary(0.2, true), &strength, &weak);
        assert!(!w.passed());
        assert_eq!(w.failures(), "knee extension -6.7 %");
        let nc = GateResult::new("D", std, summary(0.2, false), &strength, &strength);
        assert_eq!(nc.verdict(), "**failed** (TRACKING did not converge)");
    }
}
