//! A panel's axes: data ranges, tick steps and labels, and the tick axis handed to plotters.

use super::*;

/// The axes of one panel, worked out before anything is drawn.
#[derive(Debug)]
pub(super) struct PanelLayout {
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
    pub(super) x_ticks: Vec<f64>,
    pub(super) y_ticks: Vec<f64>,
    pub(super) x_format: TickFormat,
    pub(super) y_format: TickFormat,
}

impl PanelLayout {
    pub(super) fn new(panel: &Panel) -> Result<Self, IoError> {
        let name = &panel.title;
        for s in &panel.series {
            if s.x.len() != s.y.len() {
                return Err(IoError::Plot(format!(
                    "panel `{name}`, series `{}`: x has {} points, y has {}",
                    s.name,
                    s.x.len(),
                    s.y.len()
                )));
            }
        }
        for b in &panel.bands {
            if b.x.len() != b.lower.len() || b.x.len() != b.upper.len() {
                return Err(IoError::Plot(format!(
                    "panel `{name}`, band `{}`: x, lower and upper have {}, {} and {} points",
                    b.name,
                    b.x.len(),
                    b.lower.len(),
                    b.upper.len()
                )));
            }
        }
        let check = |r: Option<(f64, f64)>, axis: &str| -> Result<(), IoError> {
            match r {
                Some((lo, hi)) if !(lo.is_finite() && hi.is_finite() && lo < hi) => {
                    Err(IoError::Plot(format!(
                        "panel `{name}`: {axis} range ({lo}, {hi}) is not a finite increasing \
                         interval"
                    )))
                }
                _ => Ok(()),
            }
        };
        check(panel.x_range, "x")?;
        check(panel.y_range, "y")?;

        let xs = panel
            .series
            .iter()
            .flat_map(|s| s.x.iter().zip(&s.y).filter(|(_, y)| y.is_finite()))
            .map(|(x, _)| *x)
            .chain(panel.bands.iter().flat_map(|b| b.x.iter().copied()));
        let x = panel.x_range.unwrap_or_else(|| fit_range(xs, 0.0));

        let in_x = |v: &f64| v.is_finite() && *v >= x.0 && *v <= x.1;
        let ys = panel
            .series
            .iter()
            .flat_map(|s| s.x.iter().zip(&s.y))
            .filter(|(xv, _)| in_x(xv))
            .map(|(_, y)| *y)
            .chain(panel.bands.iter().flat_map(|b| {
                b.x.iter()
                    .zip(b.lower.iter().zip(&b.upper))
                    .filter(|(xv, _)| in_x(xv))
                    .flat_map(|(_, (l, u))| [*l, *u])
            }));
        let y = panel.y_range.unwrap_or_else(|| fit_range(ys, 0.05));

        let (x_ticks, x_step) = ticks(x, panel.x_tick_step);
        let (y_ticks, y_step) = ticks(y, panel.y_tick_step);
        Ok(Self {
            x,
            y,
            x_ticks,
            y_ticks,
            x_format: TickFormat::for_axis(x, x_step),
            y_format: TickFormat::for_axis(y, y_step),
        })
    }
}

/// The finite min and max of `values`, padded by `pad` × span on each side. No finite values
/// gives 0..1. A zero span is widened by 10 % of the value (or ±1 around zero).
pub(super) fn fit_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= 1e-12 * scale || span == 0.0 {
        let half = if scale > 0.0 { 0.1 * scale } else { 1.0 };
        return (lo - half, hi + half);
    }
    let (lo, hi) = (lo - pad * span, hi + pad * span);
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (f64::MIN / 2.0, f64::MAX / 2.0)
    }
}

/// A round tick step (1, 2, 2.5 or 5 × 10^k) of at least `span / 6`, giving 3 to 6 intervals.
pub(super) fn nice_step(span: f64) -> f64 {
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 2.5 {
        2.5
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Tick positions: the multiples of the step inside `range`. A requested step is used unless
/// it is not positive and finite, or would give more than 200 ticks.
pub(super) fn ticks((lo, hi): (f64, f64), step: Option<f64>) -> (Vec<f64>, f64) {
    let span = hi - lo;
    let step = match step {
        Some(s) if s.is_finite() && s > 0.0 && span / s <= 200.0 => s,
        _ => nice_step(span),
    };
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks = (first..=last)
        .map(|k| {
            let v = k as f64 * step;
            if v == 0.0 { 0.0 } else { v }
        })
        .collect();
    (ticks, step)
}

/// The number of decimals needed to print multiples of `step` (0 for 90, 1 for 2.5, ...).
pub(super) fn decimals_for(step: f64) -> usize {
    (0..=12)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() <= 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(12)
}

/// How tick labels are printed: fixed decimals, or 4 significant digits in exponent form for
/// very small steps or very large values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum TickFormat {
    Fixed(usize),
    Exponent,
}

impl TickFormat {
    pub(super) fn for_axis((lo, hi): (f64, f64), step: f64) -> Self {
        if step < 1e-4 || lo.abs().max(hi.abs()) >= 1e7 {
            Self::Exponent
        } else {
            Self::Fixed(decimals_for(step))
        }
    }
}

pub(super) fn tick_label(v: f64, format: TickFormat) -> String {
    let text = match format {
        TickFormat::Exponent => format!("{v:.3e}"),
        TickFormat::Fixed(decimals) => format!("{v:.decimals$}"),
    };
    // Avoid "-0" and "-0.0" labels from tiny negative rounding.
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_owned()
    } else {
        text
    }
}

/// A linear `f64` axis whose tick marks (and grid lines) are exactly the given values.
/// (plotters' own `with_key_points` on an `f64` range loses the value formatter that the mesh
/// needs, so the axis is written out here.)
pub(super) struct TickAxis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
}

impl TickAxis {
    pub(super) fn new((lo, hi): (f64, f64), ticks: Vec<f64>) -> Self {
        Self { lo, hi, ticks }
    }
}

impl Ranged for TickAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        let pixel = f64::from(limit.0) + t * f64::from(limit.1 - limit.0);
        // Clipping keeps drawn points inside; the clamp only guards the integer conversion.
        pixel.round().clamp(-1e6, 1e6) as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            // plotters asks once for bold points (labels, grid) and once for light points.
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}
