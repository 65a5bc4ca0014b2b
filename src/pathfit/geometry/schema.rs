//! The on-disk schema of a geometry file, as parsed by serde (validated by [`super::build`]).

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFile {
    pub(super) provenance: toml::Table,
    /// `"clamped"` (default, OpenSim) or `"unclamped"`: whether a MovingPathPoint's functions
    /// see its coordinate clamped to the coordinate's range.
    pub(super) moving_point_coordinates: Option<String>,
    /// pedalopt muscle name -> path (`opensim_name`) in this file.
    #[serde(default)]
    pub(super) muscle_map: std::collections::BTreeMap<String, String>,
    pub(super) coordinate: Vec<RawCoordinate>,
    pub(super) joint: Vec<RawJoint>,
    #[serde(default)]
    pub(super) wrap: Vec<RawWrap>,
    pub(super) muscle: Vec<RawMuscle>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWrap {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) body: String,
    pub(super) xyz_rot: [f64; 3],
    pub(super) translation: [f64; 3],
    pub(super) radius: f64,
    pub(super) length: f64,
    pub(super) quadrant: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPathWrap {
    pub(super) object: String,
    pub(super) method: String,
    pub(super) range: [i64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCoordinate {
    pub(super) name: String,
    pub(super) joint: String,
    pub(super) ours: String,
    pub(super) sign: f64,
    pub(super) range: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawJoint {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) parent: String,
    pub(super) child: String,
    pub(super) coordinate: Option<String>,
    pub(super) location_in_parent: [f64; 3],
    pub(super) orientation_in_parent: [f64; 3],
    pub(super) location_in_child: [f64; 3],
    pub(super) orientation_in_child: [f64; 3],
    pub(super) rotation1: Option<RawFunction>,
    pub(super) rotation2: Option<RawFunction>,
    pub(super) rotation3: Option<RawFunction>,
    pub(super) translation1: Option<RawFunction>,
    pub(super) translation2: Option<RawFunction>,
    pub(super) translation3: Option<RawFunction>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFunction {
    pub(super) axis: Option<[f64; 3]>,
    pub(super) coordinate: Option<String>,
    pub(super) function: String,
    pub(super) coefficients: Option<Vec<f64>>,
    pub(super) value: Option<f64>,
    pub(super) x: Option<Vec<f64>>,
    pub(super) y: Option<Vec<f64>>,
    /// MultiplierFunction only: the factor and the kind of the function it multiplies.
    pub(super) scale: Option<f64>,
    pub(super) inner: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMuscle {
    pub(super) opensim_name: String,
    pub(super) point: Vec<RawPoint>,
    #[serde(default)]
    pub(super) wrap: Vec<RawPathWrap>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPoint {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) kind: String,
    pub(super) body: String,
    pub(super) location: Option<[f64; 3]>,
    pub(super) coordinate: Option<String>,
    pub(super) range: Option<[f64; 2]>,
    pub(super) x: Option<RawFunction>,
    pub(super) y: Option<RawFunction>,
    pub(super) z: Option<RawFunction>,
}
