//! Clipping lines and bands to a panel's ranges (non-finite points break a line).

use super::*;

/// Splits `points` into runs of consecutive finite points and clips each segment to the
/// rectangle `x × y` (Liang–Barsky). The runs that come back have at least two points.
pub(super) fn clipped_runs(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let clipped = if finite(&a) && finite(&b) {
            clip_segment(a, b, x, y)
        } else {
            None
        };
        match clipped {
            Some((ca, cb)) => {
                if current.last() != Some(&ca) {
                    if current.len() >= 2 {
                        runs.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(ca);
                }
                current.push(cb);
            }
            None => {
                if current.len() >= 2 {
                    runs.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() >= 2 {
        runs.push(current);
    }
    runs
}

pub(super) type Segment = ((f64, f64), (f64, f64));

pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<Segment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

/// A band split into drawable polygons: runs of samples whose x lies in the x range and whose
/// three values are finite; lower and upper are clamped to the y range.
pub(super) fn band_polygons(band: &Band, x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut polygons = Vec::new();
    let mut run: Vec<(f64, f64, f64)> = Vec::new();
    let flush = |run: &mut Vec<(f64, f64, f64)>, polygons: &mut Vec<Vec<(f64, f64)>>| {
        if run.len() >= 2 {
            let mut poly: Vec<(f64, f64)> = run.iter().map(|&(xv, _, u)| (xv, u)).collect();
            poly.extend(run.iter().rev().map(|&(xv, l, _)| (xv, l)));
            polygons.push(poly);
        }
        run.clear();
    };
    for ((&xv, &l), &u) in band.x.iter().zip(&band.lower).zip(&band.upper) {
        let ok = xv.is_finite() && l.is_finite() && u.is_finite() && xv >= x.0 && xv <= x.1;
        if ok {
            run.push((xv, l.clamp(y.0, y.1), u.clamp(y.0, y.1)));
        } else {
            flush(&mut run, &mut polygons);
        }
    }
    flush(&mut run, &mut polygons);
    polygons
}
