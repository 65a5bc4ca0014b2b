//! Muscle excitation time courses for forward simulation: block patterns (onset, offset,
//! magnitude per muscle, the parameterisation of Neptune & Hull 1998 and the seed's Study One)
//! and sampled signals (e.g. a collocation solution's controls).
//!
//! Excitation file (TOML, `format_version = 1`):
//! ```toml
//! format_version = 1
//! kind = "blocks"                 # or "sampled"
//! period_s = 0.75                 # optional; default: the model's revolution time
//! left_leg = "half-cycle-shift"   # left = right shifted half a cycle; or "explicit"
//! [[muscle]]                      # blocks: one entry per muscle (name, or name_r / name_l
//! name = "GMAX"                   #   when left_leg = "explicit")
//! onset_deg = 350.0               # cycle position in degrees of the revolution
//! offset_deg = 120.0              # (0 = right pedal at TDC); wraps around 360
//! magnitude = 0.4
//! ```
//! Sampled files are CSV (`time_s` column plus one column per global muscle label such as
//! `GMAX_r`), periodic over `period_s`, linearly interpolated.

use serde::{Deserialize, Serialize};

/// One excitation block of one muscle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    /// Onset, in degrees of the cycle [0, 360).
    pub onset_deg: f64,
    /// Offset, in degrees of the cycle [0, 360); a block may wrap through 0.
    pub offset_deg: f64,
    /// Excitation while on (the minimum excitation applies while off).
    pub magnitude: f64,
}

impl Block {
    /// Whether the block is on at cycle position `deg` ∈ [0, 360).
    pub fn is_on(&self, deg: f64) -> bool {
        let (on, off) = (self.onset_deg, self.offset_deg);
        if on <= off {
            deg >= on && deg < off
        } else {
            deg >= on || deg < off
        }
    }
}

/// How an excitation is given over time.
#[derive(Debug, Clone, PartialEq)]
pub enum Excitation {
    /// Periodic blocks, one per global muscle (right leg then left leg).
    Blocks {
        period: f64,
        blocks: Vec<Block>,
        minimum: f64,
    },
    /// Periodic samples, linearly interpolated; `values[k][i]` = muscle i at `times[k]`.
    /// `times` start at 0 and the last time equals the period.
    Sampled {
        period: f64,
        times: Vec<f64>,
        values: Vec<Vec<f64>>,
    },
}

impl Excitation {
    /// Excitation of every global muscle at time `t`.
    pub fn evaluate(&self, t: f64, out: &mut [f64]) {
        match self {
            Excitation::Blocks {
                period,
                blocks,
                minimum,
            } => {
                let deg = 360.0 * (t / period).rem_euclid(1.0);
                for (o, b) in out.iter_mut().zip(blocks) {
                    *o = if b.is_on(deg) {
                        b.magnitude.max(*minimum)
                    } else {
                        *minimum
                    };
                }
            }
            Excitation::Sampled {
                period,
                times,
                values,
            } => {
                let tt = t.rem_euclid(*period);
                interpolate(times, values, sample_interval(times, tt), tt, out);
            }
        }
    }

    /// Excitation of every global muscle at `t` as the limit from inside the segment
    /// `[lo, hi]` between two consecutive [`Excitation::breakpoints`] (`lo ≤ t ≤ hi`): the
    /// function the integrator sees while it steps through that segment, continuous up to its
    /// ends. [`Excitation::evaluate`] is right-continuous (a block is on from its onset), so
    /// at a segment's end it already gives the next segment's value; an explicit step whose
    /// last stages sit at the end would see a jump there and be rejected until its size
    /// shrinks to the error tolerance. Blocks are constant on a segment (evaluated at its
    /// midpoint); sampled signals are linear on it (the interval of its midpoint, evaluated at
    /// `t`).
    pub fn evaluate_within(&self, t: f64, lo: f64, hi: f64, out: &mut [f64]) {
        let mid = 0.5 * (lo + hi);
        match self {
            Excitation::Blocks { .. } => self.evaluate(mid, out),
            Excitation::Sampled {
                period,
                times,
                values,
            } => {
                let k = sample_interval(times, mid.rem_euclid(*period));
                // t in the same revolution as the segment's midpoint, so that a segment ending
                // at the period is not wrapped to its start.
                let tt = t - (mid / period).floor() * period;
                interpolate(times, values, k, tt, out);
            }
        }
    }

    /// Whether the excitation is continuous in time (sampled signals are; blocks jump).
    pub fn is_continuous(&self) -> bool {
        matches!(self, Excitation::Sampled { .. })
    }

    /// Times in (t0, t1) where the excitation is not smooth (block switches, sample times):
    /// the simulator stops there so that the adaptive integrator never steps across a jump.
    pub fn breakpoints(&self, t0: f64, t1: f64) -> Vec<f64> {
        let mut out = Vec::new();
        match self {
            Excitation::Blocks { period, blocks, .. } => {
                let first = (t0 / period).floor() as i64;
                let last = (t1 / period).ceil() as i64;
                for c in first..=last {
                    for b in blocks {
                        for deg in [b.onset_deg, b.offset_deg] {
                            let t = (c as f64 + deg / 360.0) * period;
                            if t > t0 && t < t1 {
                                out.push(t);
                            }
                        }
                    }
                }
            }
            Excitation::Sampled { period, times, .. } => {
                let first = (t0 / period).floor() as i64;
                let last = (t1 / period).ceil() as i64;
                for c in first..=last {
                    for &s in times {
                        let t = c as f64 * period + s;
                        if t > t0 && t < t1 {
                            out.push(t);
                        }
                    }
                }
            }
        }
        out.sort_by(|a, b| a.partial_cmp(b).unwrap());
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        out
    }
}

/// Index `k` of the sample interval `[times[k], times[k+1]]` that holds `tt` ∈ [0, period].
fn sample_interval(times: &[f64], tt: f64) -> usize {
    match times.binary_search_by(|x| x.partial_cmp(&tt).unwrap()) {
        Ok(i) => i.min(times.len() - 2),
        Err(i) => i.saturating_sub(1).min(times.len() - 2),
    }
}

/// Every muscle's sampled excitation at `tt` on the line through samples `k` and `k + 1`.
fn interpolate(times: &[f64], values: &[Vec<f64>], k: usize, tt: f64, out: &mut [f64]) {
    let w = (tt - times[k]) / (times[k + 1] - times[k]);
    for (i, o) in out.iter_mut().enumerate() {
        *o = values[k][i] + w * (values[k + 1][i] - values[k][i]);
    }
}

/// Left-leg convention of a block file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LeftLeg {
    HalfCycleShift,
    Explicit,
}

/// Block excitation file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockFile {
    pub format_version: u32,
    pub kind: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    pub left_leg: LeftLeg,
    #[serde(rename = "muscle")]
    pub muscles: Vec<NamedBlock>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedBlock {
    pub name: String,
    pub onset_deg: f64,
    pub offset_deg: f64,
    pub magnitude: f64,
}

/// A block excitation file (or an excitation period) the simulator cannot use; each message
/// names the field or muscle at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExcitationError {
    #[error(
        "`period_s` = {period} s is not a pedaling period: it must lie within a factor {limit} of the task's revolution time {revolution} s, in [{lo}, {hi}] s",
        limit = PERIOD_RATIO_LIMIT
    )]
    PeriodOutOfRange {
        period: f64,
        revolution: f64,
        lo: f64,
        hi: f64,
    },
    #[error("excitation file format_version {0} is not supported (expected 1)")]
    FormatVersion(u32),
    #[error(
        "excitation file kind {0:?}: only \"blocks\" files are TOML (sampled excitations are CSV)"
    )]
    Kind(String),
    #[error("`period_s` must be a positive number (got {0})")]
    Period(f64),
    #[error("muscle {muscle:?}: `{field}` must lie in [{lo}, {hi}] (got {value})")]
    BlockField {
        muscle: String,
        field: &'static str,
        lo: f64,
        hi: f64,
        value: f64,
    },
    #[error("excitation file has no entry for muscle {0:?}")]
    MissingMuscle(String),
    #[error("excitation file lists muscle {0:?} more than once")]
    DuplicateMuscle(String),
    #[error("excitation file names unknown muscle {name:?} (model muscles: {})", .known.join(", "))]
    UnknownMuscle { name: String, known: Vec<String> },
}

/// Ratio by which an excitation's period may differ from the model's revolution time (a
/// period of 1e-9 s would make the integrator stop at a block edge every nanosecond).
pub const PERIOD_RATIO_LIMIT: f64 = 10.0;

/// Refuse an excitation period more than [`PERIOD_RATIO_LIMIT`] times shorter or longer than
/// the revolution time `revolution` of the model's task.
pub fn check_period(period: f64, revolution: f64) -> Result<(), ExcitationError> {
    let (lo, hi) = (
        revolution / PERIOD_RATIO_LIMIT,
        revolution * PERIOD_RATIO_LIMIT,
    );
    if !(period >= lo && period <= hi) {
        return Err(ExcitationError::PeriodOutOfRange {
            period,
            revolution,
            lo,
            hi,
        });
    }
    Ok(())
}

/// Build block excitations for the model's muscles from a block file, checking every muscle is
/// given exactly once, angles lie in [0, 360] and magnitudes in [0, 1].
pub fn blocks_from_file(
    file: &BlockFile,
    muscle_names: &[String],
    default_period: f64,
    minimum: f64,
) -> Result<Excitation, ExcitationError> {
    if file.format_version != 1 {
        return Err(ExcitationError::FormatVersion(file.format_version));
    }
    if file.kind != "blocks" {
        return Err(ExcitationError::Kind(file.kind.clone()));
    }
    let period = file.period_s.unwrap_or(default_period);
    if !(period.is_finite() && period > 0.0) {
        return Err(ExcitationError::Period(period));
    }
    check_period(period, default_period)?;
    for nb in &file.muscles {
        for (field, v, lo, hi) in [
            ("onset_deg", nb.onset_deg, 0.0, 360.0),
            ("offset_deg", nb.offset_deg, 0.0, 360.0),
            ("magnitude", nb.magnitude, 0.0, 1.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(ExcitationError::BlockField {
                    muscle: nb.name.clone(),
                    field,
                    lo,
                    hi,
                    value: v,
                });
            }
        }
    }
    let find = |name: &str| -> Result<Block, ExcitationError> {
        let hits: Vec<&NamedBlock> = file.muscles.iter().filter(|b| b.name == name).collect();
        match hits.len() {
            0 => Err(ExcitationError::MissingMuscle(name.to_string())),
            1 => Ok(Block {
                onset_deg: hits[0].onset_deg,
                offset_deg: hits[0].offset_deg,
                magnitude: hits[0].magnitude,
            }),
            _ => Err(ExcitationError::DuplicateMuscle(name.to_string())),
        }
    };
    let mut blocks = Vec::new();
    match file.left_leg {
        LeftLeg::HalfCycleShift => {
            for n in muscle_names {
                blocks.push(find(n)?);
            }
            let right = blocks.clone();
            for b in right {
                blocks.push(Block {
                    onset_deg: (b.onset_deg + 180.0) % 360.0,
                    offset_deg: (b.offset_deg + 180.0) % 360.0,
                    magnitude: b.magnitude,
                });
            }
        }
        LeftLeg::Explicit => {
            for side in ["r", "l"] {
                for n in muscle_names {
                    blocks.push(find(&format!("{n}_{side}"))?);
                }
            }
        }
    }
    let known: Vec<String> = match file.left_leg {
        LeftLeg::HalfCycleShift => muscle_names.to_vec(),
        LeftLeg::Explicit => ["r", "l"]
            .iter()
            .flat_map(|s| muscle_names.iter().map(move |n| format!("{n}_{s}")))
            .collect(),
    };
    for nb in &file.muscles {
        if !known.contains(&nb.name) {
            return Err(ExcitationError::UnknownMuscle {
                name: nb.name.clone(),
                known,
            });
        }
    }
    Ok(Excitation::Blocks {
        period,
        blocks,
        minimum,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_wraps_and_breakpoints() {
        let b = Block {
            onset_deg: 300.0,
            offset_deg: 60.0,
            magnitude: 0.5,
        };
        assert!(b.is_on(330.0) && b.is_on(10.0) && !b.is_on(100.0));
        let e = Excitation::Blocks {
            period: 0.75,
            blocks: vec![b],
            minimum: 0.01,
        };
        let mut u = [0.0];
        e.evaluate(0.75 * 2.0 + 0.75 * 10.0 / 360.0, &mut u);
        assert_eq!(u[0], 0.5);
        e.evaluate(0.75 * 100.0 / 360.0, &mut u);
        assert_eq!(u[0], 0.01);
        let bp = e.breakpoints(0.0, 0.75);
        assert_eq!(bp.len(), 2);
        assert!((bp[0] - 0.75 * 60.0 / 360.0).abs() < 1e-12);
    }

    /// Within a segment between breakpoints the excitation is its limit from inside, at both
    /// ends; the right-continuous value at a switch belongs to the next segment.
    #[test]
    fn evaluation_within_a_segment_is_its_inside_limit() {
        let (period, on, off) = (0.75, 0.75 * 90.0 / 360.0, 0.75 * 200.0 / 360.0);
        let e = Excitation::Blocks {
            period,
            blocks: vec![Block {
                onset_deg: 90.0,
                offset_deg: 200.0,
                magnitude: 0.5,
            }],
            minimum: 0.01,
        };
        let mut u = [0.0];
        e.evaluate(on, &mut u);
        assert_eq!(u[0], 0.5);
        e.evaluate_within(on, 0.0, on, &mut u);
        assert_eq!(u[0], 0.01);
        e.evaluate_within(on, on, off, &mut u);
        assert_eq!(u[0], 0.5);
        e.evaluate_within(off, on, off, &mut u);
        assert_eq!(u[0], 0.5);
        e.evaluate_within(period + on, period, period + on, &mut u);
        assert_eq!(u[0], 0.01);
        assert!(!e.is_continuous());
        let s = Excitation::Sampled {
            period: 1.0,
            times: vec![0.0, 0.5, 1.0],
            values: vec![vec![0.0], vec![1.0], vec![0.2]],
        };
        // At the period's end the last interval's value (0.2), not the first sample's (0.0).
        s.evaluate_within(1.0, 0.5, 1.0, &mut u);
        assert!((u[0] - 0.2).abs() < 1e-15);
        s.evaluate_within(1.0, 1.0, 1.5, &mut u);
        assert!(u[0].abs() < 1e-15);
        s.evaluate_within(1.25, 1.0, 1.5, &mut u);
        assert!((u[0] - 0.5).abs() < 1e-15);
        assert!(s.is_continuous());
    }

    #[test]
    fn sampled_interpolates_periodically() {
        let e = Excitation::Sampled {
            period: 1.0,
            times: vec![0.0, 0.5, 1.0],
            values: vec![vec![0.0], vec![1.0], vec![0.0]],
        };
        let mut u = [0.0];
        e.evaluate(1.25, &mut u);
        assert!((u[0] - 0.5).abs() < 1e-12);
    }
}
