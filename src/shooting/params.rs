//! The excitation parameter vector of shooting: per muscle (onset [deg], offset [deg],
//! magnitude), right leg first; the left leg is the right shifted by 180° (default) or has its
//! own blocks ([`LegMode::Independent`]).
//!
//! Bounds: onset and offset in [0, 360] (360 ≡ 0; a block with onset = offset is off),
//! magnitude in [u_min, 1] with the muscle's minimum excitation.

use super::config::LegMode;
use crate::annealing::Bounds;
use crate::simulate::excitation::{BlockFile, LeftLeg, NamedBlock};
use crate::simulate::{Block, Excitation};
use crate::system::System;

/// Base excitation pattern for the standard model's muscles (right leg), by muscle name:
/// `(onset_deg, offset_deg, magnitude)` — the hand-tuned EMG-like pattern of
/// `examples/excitation_blocks.toml` (gluteus and vasti in the downstroke, hamstrings and
/// gastrocnemius in the second half of the downstroke, iliopsoas, rectus femoris and tibialis
/// anterior in the upstroke and over TDC; it pedals at about 78 rpm).
pub const DEFAULT_PATTERN: [(&str, f64, f64, f64); 9] = [
    ("GMAX", 350.0, 130.0, 0.36),
    ("PSOA", 200.0, 330.0, 0.18),
    ("HAMS", 20.0, 210.0, 0.30),
    ("RECT", 240.0, 80.0, 0.24),
    ("BFSH", 160.0, 300.0, 0.18),
    ("VAST", 300.0, 110.0, 0.36),
    ("GAST", 40.0, 240.0, 0.30),
    ("SOLE", 20.0, 180.0, 0.30),
    ("TIBA", 250.0, 20.0, 0.12),
];

/// Block of a muscle missing from [`DEFAULT_PATTERN`] (e.g. a split muscle of a model variant).
pub const FALLBACK_BLOCK: (f64, f64, f64) = (0.0, 180.0, 0.1);

/// Maps parameter vectors to block excitations of a system.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockParameters {
    pub mode: LegMode,
    /// Muscle names (per leg).
    pub names: Vec<String>,
    /// Minimum excitation per muscle (per leg).
    pub minimum: Vec<f64>,
    /// Revolution time [s].
    pub period: f64,
}

impl BlockParameters {
    pub fn new(system: &System, mode: LegMode) -> Self {
        BlockParameters {
            mode,
            names: system
                .model
                .muscles
                .iter()
                .map(|m| m.name.clone())
                .collect(),
            minimum: system
                .model
                .muscles
                .iter()
                .map(|m| m.min_excitation)
                .collect(),
            period: system.model.task.period(),
        }
    }

    /// Muscles with their own blocks: n (half-cycle shift) or 2n (independent).
    pub fn n_blocks(&self) -> usize {
        match self.mode {
            LegMode::HalfCycleShift => self.names.len(),
            LegMode::Independent => 2 * self.names.len(),
        }
    }

    /// Number of parameters (3 per block).
    pub fn dim(&self) -> usize {
        3 * self.n_blocks()
    }

    /// Name of the muscle of block `b` (`GMAX`, or `GMAX_r` / `GMAX_l` for independent legs).
    pub fn block_name(&self, b: usize) -> String {
        let n = self.names.len();
        match self.mode {
            LegMode::HalfCycleShift => self.names[b].clone(),
            LegMode::Independent => {
                format!("{}_{}", self.names[b % n], if b < n { "r" } else { "l" })
            }
        }
    }

    /// Parameter names, e.g. `GMAX.onset_deg`.
    pub fn parameter_names(&self) -> Vec<String> {
        (0..self.n_blocks())
            .flat_map(|b| {
                ["onset_deg", "offset_deg", "magnitude"]
                    .map(|f| format!("{}.{f}", self.block_name(b)))
            })
            .collect()
    }

    /// The box bounds of the parameters.
    pub fn bounds(&self) -> Bounds {
        let mut lo = Vec::with_capacity(self.dim());
        let mut hi = Vec::with_capacity(self.dim());
        for b in 0..self.n_blocks() {
            let umin = self.minimum[b % self.names.len()];
            lo.extend([0.0, 0.0, umin]);
            hi.extend([360.0, 360.0, 1.0]);
        }
        Bounds::new(lo, hi).expect("u_min < 1 is checked by model validation")
    }

    /// The block of parameter block `b` (angles wrapped into [0, 360)).
    pub fn block(&self, x: &[f64], b: usize) -> Block {
        Block {
            onset_deg: x[3 * b].rem_euclid(360.0),
            offset_deg: x[3 * b + 1].rem_euclid(360.0),
            magnitude: x[3 * b + 2],
        }
    }

    /// Blocks of every global muscle (right leg, then left).
    pub fn blocks(&self, x: &[f64]) -> Vec<Block> {
        let n = self.names.len();
        match self.mode {
            LegMode::HalfCycleShift => {
                let right: Vec<Block> = (0..n).map(|b| self.block(x, b)).collect();
                let left = right.iter().map(|b| Block {
                    onset_deg: (b.onset_deg + 180.0).rem_euclid(360.0),
                    offset_deg: (b.offset_deg + 180.0).rem_euclid(360.0),
                    magnitude: b.magnitude,
                });
                right.iter().copied().chain(left).collect()
            }
            LegMode::Independent => (0..2 * n).map(|b| self.block(x, b)).collect(),
        }
    }

    /// The excitation of a parameter vector. While a block is off the excitation is the
    /// largest muscle minimum (as `pedalopt simulate` reads block files).
    pub fn excitation(&self, x: &[f64]) -> Excitation {
        let minimum = self.minimum.iter().cloned().fold(0.0, f64::max);
        Excitation::Blocks {
            period: self.period,
            blocks: self.blocks(x),
            minimum,
        }
    }

    /// The block file of a parameter vector (the format `pedalopt simulate --excitations`
    /// reads).
    pub fn block_file(&self, x: &[f64]) -> BlockFile {
        BlockFile {
            format_version: 1,
            kind: "blocks".into(),
            period_s: Some(self.period),
            left_leg: match self.mode {
                LegMode::HalfCycleShift => LeftLeg::HalfCycleShift,
                LegMode::Independent => LeftLeg::Explicit,
            },
            muscles: (0..self.n_blocks())
                .map(|b| {
                    let bl = self.block(x, b);
                    NamedBlock {
                        name: self.block_name(b),
                        onset_deg: bl.onset_deg,
                        offset_deg: bl.offset_deg,
                        magnitude: bl.magnitude,
                    }
                })
                .collect(),
        }
    }

    /// The parameter vector of a block file (which must match this mode's muscles; for
    /// independent legs a half-cycle-shift file gives the left leg the shifted blocks).
    pub fn from_block_file(
        &self,
        file: &BlockFile,
    ) -> Result<Vec<f64>, crate::simulate::excitation::ExcitationError> {
        let exc =
            crate::simulate::excitation::blocks_from_file(file, &self.names, self.period, 0.0)?;
        let Excitation::Blocks { blocks, .. } = exc else {
            unreachable!("blocks_from_file returns blocks")
        };
        let take = self.n_blocks();
        let bounds = self.bounds();
        let mut x = Vec::with_capacity(self.dim());
        for b in &blocks[..take] {
            x.extend([
                b.onset_deg.rem_euclid(360.0),
                b.offset_deg.rem_euclid(360.0),
                b.magnitude,
            ]);
        }
        for (i, v) in x.iter_mut().enumerate() {
            *v = v.clamp(bounds.lower()[i], bounds.upper()[i]);
        }
        Ok(x)
    }

    /// The default base pattern ([`DEFAULT_PATTERN`], [`FALLBACK_BLOCK`] for other muscles).
    pub fn default_pattern(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.dim());
        for b in 0..self.n_blocks() {
            let name = &self.names[b % self.names.len()];
            let (on, off, mag) = DEFAULT_PATTERN
                .iter()
                .find(|p| p.0 == name)
                .map(|p| (p.1, p.2, p.3))
                .unwrap_or(FALLBACK_BLOCK);
            let (on, off) = if b >= self.names.len() {
                ((on + 180.0) % 360.0, (off + 180.0) % 360.0)
            } else {
                (on, off)
            };
            x.extend([on, off, mag.max(self.minimum[b % self.names.len()])]);
        }
        x
    }

    /// The initial guesses: `base`, then `count − 1` perturbations of it — timings moved by a
    /// uniform amount in ±`timing_deg` (wrapped), magnitudes scaled by a uniform factor in
    /// 1 ± `magnitude_rel` (kept within bounds) — from a random stream derived from `seed`.
    pub fn starts(
        &self,
        base: &[f64],
        count: usize,
        timing_deg: f64,
        magnitude_rel: f64,
        seed: u64,
    ) -> Vec<Vec<f64>> {
        let bounds = self.bounds();
        let mut out = vec![base.to_vec()];
        for k in 1..count {
            let mut rng = SplitMix(crate::annealing::derive_seed(seed, &[2, k as u64]));
            let mut x = base.to_vec();
            for b in 0..self.n_blocks() {
                for j in 0..2 {
                    x[3 * b + j] =
                        (x[3 * b + j] + timing_deg * (2.0 * rng.uniform() - 1.0)).rem_euclid(360.0);
                }
                let i = 3 * b + 2;
                x[i] = (x[i] * (1.0 + magnitude_rel * (2.0 * rng.uniform() - 1.0)))
                    .clamp(bounds.lower()[i], bounds.upper()[i]);
            }
            out.push(x);
        }
        out
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014) for the perturbed initial guesses: fixed and
/// documented, so the guesses do not depend on a library's generator.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) from the top 53 bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}
