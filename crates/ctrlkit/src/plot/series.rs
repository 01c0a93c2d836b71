//! Data preparation: converting a [`Series`] to axis space, splitting it at
//! non-finite (and, on a logarithmic axis, non-positive) points, and clipping
//! polylines to the plot rectangle.

use super::Series;
use super::error::{Error, Result};

/// A series converted to axis space and split into runs of consecutive
/// drawable points.
pub(super) struct Prepared {
    pub(super) runs: Vec<Vec<(f64, f64)>>,
}

pub(super) fn prepare(s: &Series, log_x: bool) -> Result<Prepared> {
    if s.x.len() != s.y.len() {
        return Err(Error::SeriesLength {
            label: s.label.clone(),
            x: s.x.len(),
            y: s.y.len(),
        });
    }
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&x, &y) in s.x.iter().zip(&s.y) {
        let xa = if log_x && x > 0.0 { x.log10() } else { x };
        let ok = xa.is_finite() && y.is_finite() && (!log_x || x > 0.0);
        if ok {
            cur.push((xa, y));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    Ok(Prepared { runs })
}

/// Clips a polyline to the rectangle; returns the visible pieces.
pub(super) fn clip_polyline(
    run: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    if run.len() == 1 {
        if inside(run[0]) {
            out.push(vec![run[0]]);
        }
        return out;
    }
    for w in run.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, x, y) {
            Some((p, q, clipped_start, clipped_end)) => {
                if cur.is_empty() || clipped_start {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.push(p);
                }
                cur.push(q);
                if clipped_end {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Clipped segment: end points, and whether the start / end was moved.
type ClippedSegment = ((f64, f64), (f64, f64), bool, bool);

/// Liang–Barsky clipping. Returns the clipped end points and whether each
/// end was moved.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<ClippedSegment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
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
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    let p = (a.0 + t0 * dx, a.1 + t0 * dy);
    let q = (a.0 + t1 * dx, a.1 + t1 * dy);
    Some((p, q, t0 > 0.0, t1 < 1.0))
}
