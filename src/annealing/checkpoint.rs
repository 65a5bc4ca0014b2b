//! Checkpoints: the full state of a run as JSON, for resuming exactly where it stopped.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::AnnealError;
use super::settings::{AnnealSettings, Bounds};
use super::state::AnnealState;

/// Version of the checkpoint layout; bumped on incompatible changes.
pub const CHECKPOINT_FORMAT: u32 = 1;

/// Everything needed to continue a run: its settings, bounds and start point, and the state
/// between two trials (current and best points, step vector, temperature, loop position,
/// counters, stage-end values, history, and speculative evaluations already computed).
/// There is no random-generator state: trial `k` always draws from stream `k` of the run's
/// seed.
///
/// Floats are written by `serde_json` in shortest round-trip form and read back exactly
/// (the crate graph enables `serde_json/float_roundtrip`; a unit test guards this), so a
/// resumed run is bit-identical to an uninterrupted one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// [`CHECKPOINT_FORMAT`] of the writer.
    pub format: u32,
    /// Run index (0 for a single run; the run's index in a multi-start).
    pub run: usize,
    /// Settings of the run (including its seed).
    pub settings: AnnealSettings,
    /// Bounds of the run.
    pub bounds: Bounds,
    /// Start point of the run.
    pub start: Vec<f64>,
    /// The run state.
    pub state: AnnealState,
}

impl Checkpoint {
    pub(crate) fn new(
        run: usize,
        settings: AnnealSettings,
        bounds: Bounds,
        start: Vec<f64>,
        state: AnnealState,
    ) -> Self {
        Checkpoint {
            format: CHECKPOINT_FORMAT,
            run,
            settings,
            bounds,
            start,
            state,
        }
    }

    /// Serialises to a JSON string.
    pub fn to_json(&self) -> Result<String, AnnealError> {
        Ok(serde_json::to_string(self)?)
    }

    /// Parses a JSON string written by [`Checkpoint::to_json`] or [`Checkpoint::save`].
    pub fn from_json(json: &str) -> Result<Self, AnnealError> {
        let c: Checkpoint = serde_json::from_str(json)?;
        if c.format != CHECKPOINT_FORMAT {
            return Err(AnnealError::mismatch(
                "format",
                format!(
                    "checkpoint format {} but this build reads {CHECKPOINT_FORMAT}",
                    c.format
                ),
            ));
        }
        Ok(c)
    }

    /// Writes the checkpoint to `path` atomically (a temporary file in the same directory,
    /// then a rename), so an interruption never leaves a half-written checkpoint.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), AnnealError> {
        let path = path.as_ref();
        let io = |source| AnnealError::CheckpointIo {
            path: path.to_path_buf(),
            source,
        };
        let json = self.to_json()?;
        let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
        tmp_name.push(".tmp");
        let tmp = path.with_file_name(tmp_name);
        {
            let mut file = std::fs::File::create(&tmp).map_err(io)?;
            file.write_all(json.as_bytes()).map_err(io)?;
            file.sync_all().map_err(io)?;
        }
        std::fs::rename(&tmp, path).map_err(io)
    }

    /// Reads a checkpoint file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, AnnealError> {
        let path = path.as_ref();
        let json = std::fs::read_to_string(path).map_err(|source| AnnealError::CheckpointIo {
            path: path.to_path_buf(),
            source,
        })?;
        Checkpoint::from_json(&json)
    }
}

#[cfg(test)]
mod tests {
    /// Resume exactness relies on `serde_json` reading back the floats it writes bit for bit,
    /// which needs its `float_roundtrip` feature (enabled in this crate graph via clarabel).
    /// If that ever changes, this test fails instead of resumes silently drifting.
    #[test]
    fn json_floats_round_trip_exactly() {
        let mut s = 0x1234_5678_9abc_def0u64;
        let mut values = vec![
            0.1,
            1.0 / 3.0,
            2.0f64.sqrt(),
            1e-300 / 7.0,
            f64::MIN_POSITIVE / 3.0,
            f64::MAX / 3.0,
            123_456_789.123_456_78,
        ];
        for _ in 0..10_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let v = f64::from_bits(s);
            if v.is_finite() {
                values.push(v);
            }
        }
        let json = serde_json::to_string(&values).unwrap();
        let back: Vec<f64> = serde_json::from_str(&json).unwrap();
        for (a, b) in values.iter().zip(&back) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a:e} read back as {b:e}");
        }
    }
}
