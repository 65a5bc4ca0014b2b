//! The on-disk model file (TOML, `format_version = 1`): serde types only.
//!
//! The schema is documented field by field here and in `docs/MODEL.md`; `models/standard.toml`
//! is the reference instance. Unknown fields are rejected (a typo must not silently fall back
//! to a default). Validation of values lives in [`super::validate`].

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The model file format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// A whole model file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Must equal [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Short identifier (e.g. `standard`, `rect10`).
    pub name: String,
    /// One line describing the model.
    pub description: String,
    pub rider: RiderSection,
    pub environment: EnvironmentSection,
    pub geometry: GeometrySection,
    pub segments: SegmentsSection,
    pub crank: CrankSection,
    pub task: TaskSection,
    pub muscle_properties: MusclePropertiesSection,
    pub energetics: EnergeticsSection,
    pub passive_moments: PassiveMomentsSection,
    pub path_fit: PathFitSection,
    /// The muscles of one leg (both legs are identical).
    #[serde(rename = "muscle")]
    pub muscles: Vec<MuscleEntry>,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RiderSection {
    pub source: String,
    /// Body mass [kg].
    pub body_mass: f64,
    /// Height [m].
    pub height: f64,
    /// Metabolic rate of the rest of the body [W/kg], added to the muscles' sum.
    pub rest_of_body_metabolic_rate_w_per_kg: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSection {
    pub source: String,
    /// Gravitational acceleration [m/s²], acting along −y.
    pub gravity: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometrySection {
    pub source: String,
    /// Angle of the crank→hip line above horizontal [deg]; the hip is behind the crank.
    pub seat_tube_angle_deg: f64,
    /// Distance crank centre → hip joint centre [m].
    pub hip_to_crank_distance: f64,
    /// Absolute angle of the (fixed) pelvis frame [rad].
    pub pelvis_angle: f64,
    /// Crank arm length [m].
    pub crank_length: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SegmentsSection {
    pub thigh: LongSegmentEntry,
    pub shank: LongSegmentEntry,
    pub foot: FootEntry,
}

/// Thigh or shank: a segment whose distal joint lies on its frame's −y axis.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LongSegmentEntry {
    pub source: String,
    /// Proximal → distal joint distance [m].
    pub length: f64,
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass distance from the proximal joint along the segment [m].
    pub com_from_proximal: f64,
    /// Moment of inertia about the centre of mass, about z [kg m²].
    pub inertia: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FootEntry {
    pub source: String,
    /// Pedal spindle in the foot frame, from the ankle [m].
    pub spindle: [f64; 2],
    /// Mass [kg].
    pub mass: f64,
    /// Centre of mass in the foot frame, from the ankle [m].
    pub com: [f64; 2],
    /// Moment of inertia about the centre of mass, about z [kg m²].
    pub inertia: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CrankSection {
    pub source: String,
    /// Equivalent rotational inertia of crank + ergometer at the crank [kg m²].
    pub inertia: f64,
    /// Resistive torque law: `quadratic` (T = k ω²), `linear` (T = k ω) or `constant` (T = k).
    pub load_law: String,
    /// Coefficient `k` of the load law (units follow the law).
    pub load_coefficient: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TaskSection {
    pub source: String,
    /// Target cadence [rpm]; one revolution lasts 60 / cadence seconds.
    pub cadence_rpm: f64,
    /// Target mean power delivered to the ergometer [W].
    pub power_w: f64,
    /// Allowed relative deviation of the mean power (0.01 = ±1 %).
    pub power_tolerance: f64,
}

/// Properties shared by all muscles unless a muscle overrides them.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MusclePropertiesSection {
    pub source: String,
    /// Pennation angle at optimal fibre length [rad].
    pub pennation: f64,
    /// Fraction of fast-twitch fibres (0–1).
    pub fast_twitch_fraction: f64,
    /// Half-width of the force–length parabola, relative to L_opt.
    pub force_length_width: f64,
    /// Maximum shortening velocity of fast-twitch fibres [L_opt/s] (Umberger's vmax_FT).
    pub max_contraction_velocity: f64,
    /// Eccentric force asymptote (× isometric force).
    pub eccentric_force_asymptote: f64,
    /// Ratio of eccentric to concentric slope of the force–velocity curve at v = 0.
    pub eccentric_slope_factor: f64,
    /// Tendon strain at F_max (quadratic series elastic element).
    pub tendon_strain_at_fmax: f64,
    /// Parallel element slack length [L_opt].
    pub parallel_slack_length: f64,
    /// Parallel element strain (beyond its slack length, relative to L_opt) at F_max.
    pub parallel_strain_at_fmax: f64,
    /// Fibre damping, F_damp = d · F_max · v / (v_max L_opt).
    pub fibre_damping: f64,
    /// Specific tension [Pa] (muscle mass = F_max / σ · ρ · L_opt).
    pub specific_tension: f64,
    /// Muscle density [kg/m³].
    pub density: f64,
    /// Lower bound on excitation (and so on activation).
    pub minimum_excitation: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EnergeticsSection {
    pub source: String,
    /// Aerobic scaling factor S of the heat rates (1.5 aerobic, 1.0 anaerobic).
    pub aerobic_scaling: f64,
    /// Floor on the activation–maintenance heat rate [W/kg] (basal rate).
    pub basal_heat_rate_w_per_kg: f64,
}

/// Passive joint moments: `M = constant + Σ sign · exp(c0 + hip·φh + knee·φk + ankle·φa)`,
/// angles in degrees (Riener & Edrich 1999 form).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PassiveMomentsSection {
    pub source: String,
    pub hip: PassiveMomentEntry,
    pub knee: PassiveMomentEntry,
    pub ankle: PassiveMomentEntry,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PassiveMomentEntry {
    pub constant: f64,
    pub terms: Vec<ExpTermEntry>,
}

impl PassiveMomentEntry {
    /// The moment function this entry describes.
    pub fn resolve(&self) -> super::PassiveMoment {
        super::PassiveMoment {
            constant: self.constant,
            terms: self
                .terms
                .iter()
                .map(|t| (t.sign, t.c0, [t.hip, t.knee, t.ankle]))
                .collect(),
        }
    }
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ExpTermEntry {
    pub sign: f64,
    pub c0: f64,
    pub hip: f64,
    pub knee: f64,
    pub ankle: f64,
}

/// Joint ranges over which the path polynomials were fitted (and are trusted) [deg].
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PathFitSection {
    pub source: String,
    pub hip_flexion_deg: [f64; 2],
    pub knee_flexion_deg: [f64; 2],
    pub ankle_dorsiflexion_deg: [f64; 2],
}

/// One muscle (of one leg).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MuscleEntry {
    /// Short name, unique in the model (e.g. `GMAX`).
    pub name: String,
    /// The gait10dof18musc muscle its path geometry comes from, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub opensim_name: Option<String>,
    pub source: String,
    /// Maximum isometric force [N].
    pub max_isometric_force: f64,
    /// Optimal contractile-element length [m].
    pub optimal_fibre_length: f64,
    /// Tendon (series elastic element) slack length [m].
    pub tendon_slack_length: f64,
    /// Overrides of `[muscle_properties]` for this muscle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fast_twitch_fraction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pennation: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_length_width: Option<f64>,
    /// Parallel element strain at F_max for this muscle (overrides
    /// `[muscle_properties].parallel_strain_at_fmax`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parallel_strain_at_fmax: Option<f64>,
    /// Activation / deactivation time constants [s]; default from Umberger 2003 eq. 4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation_time_constant: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deactivation_time_constant: Option<f64>,
    /// MTU length polynomial; required (written by `pedalopt fit-paths`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathEntry>,
}

/// `L = a0 + Σ_k hip[k-1] θ_hip^k + Σ_k knee[k-1] θ_knee^k + Σ_k ankle[k-1] θ_ankle^k` [m],
/// θ in radians (hip flexion, knee flexion, ankle dorsiflexion). A missing joint key means the
/// muscle does not cross that joint.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PathEntry {
    pub source: String,
    pub a0: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hip: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knee: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ankle: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_rms_length_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_max_length_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_rms_moment_arm_mm: Option<BTreeMap<String, f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit_max_moment_arm_mm: Option<BTreeMap<String, f64>>,
}
