//! Axes in "axis space" (log10 for a logarithmic axis): tick positions and
//! labels, range checks, automatic ranges, and [`TickCoord`], the plotters
//! coordinate type that uses our ticks.

use super::error::{Error, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;

/// One axis in "axis space": the data value itself for a linear axis,
/// `log10(value)` for a logarithmic one.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    log: bool,
    pub(super) major: Vec<f64>,
    pub(super) minor: Vec<f64>,
    /// Spacing of major ticks (linear axes; data units).
    step: f64,
    /// Use scientific notation for tick labels (linear axes).
    sci: bool,
}

impl Axis {
    pub(super) fn new(lo: f64, hi: f64, log: bool, max_ticks: usize) -> Axis {
        let mut axis = Axis {
            lo,
            hi,
            log,
            major: Vec::new(),
            minor: Vec::new(),
            step: 1.0,
            sci: false,
        };
        if log {
            axis.log_ticks(max_ticks);
        } else {
            axis.linear_ticks(max_ticks);
        }
        axis
    }

    fn linear_ticks(&mut self, max_ticks: usize) {
        let (lo, hi) = (self.lo, self.hi);
        let step = nice_step((hi - lo) / max_ticks.max(2) as f64);
        self.step = step;
        let eps = step * 1e-9;
        let k0 = (lo / step - 1e-9).ceil() as i64;
        let k1 = (hi / step + 1e-9).floor() as i64;
        for k in k0..=k1 {
            let v = k as f64 * step;
            if v >= lo - eps && v <= hi + eps {
                self.major.push(if v.abs() < eps { 0.0 } else { v });
            }
            let m = (k as f64 + 0.5) * step;
            if m >= lo && m <= hi {
                self.minor.push(m);
            }
        }
        let m = (k0 as f64 - 0.5) * step;
        if m >= lo {
            self.minor.insert(0, m);
        }
        let big = lo.abs().max(hi.abs());
        self.sci = big >= 1e5 || (big < 1e-3 && big > 0.0);
    }

    fn log_ticks(&mut self, max_ticks: usize) {
        let (lo, hi) = (self.lo, self.hi);
        let eps = 1e-9;
        let d0 = (lo - eps).floor() as i64;
        let d1 = (hi + eps).ceil() as i64;
        let decades: Vec<i64> = (d0..=d1)
            .filter(|&d| d as f64 >= lo - eps && d as f64 <= hi + eps)
            .collect();
        if decades.len() >= 2 {
            // Label every decade, or every 2nd, 3rd, 5th, ... aligned to 10^0.
            let max = max_ticks.max(2);
            let stride = [1i64, 2, 3, 5, 10, 20, 50, 100]
                .into_iter()
                .find(|&k| decades.iter().filter(|&&d| d.rem_euclid(k) == 0).count() <= max)
                .unwrap_or(100);
            for &d in &decades {
                if d.rem_euclid(stride) == 0 {
                    self.major.push(d as f64);
                } else {
                    self.minor.push(d as f64);
                }
            }
            if stride == 1 && decades.len() <= 12 {
                for d in d0..d1 {
                    for m in 2..=9 {
                        let v = d as f64 + f64::from(m).log10();
                        if v > lo && v < hi {
                            self.minor.push(v);
                        }
                    }
                }
            }
            return;
        }
        // Less than two whole decades: 1-2-5 or 1..9 multiples.
        for mults in [&[1u32, 2, 5][..], &[1, 2, 3, 4, 5, 6, 7, 8, 9][..]] {
            self.major.clear();
            for d in d0..=d1 {
                for &m in mults {
                    let v = d as f64 + f64::from(m).log10();
                    if v >= lo - eps && v <= hi + eps {
                        self.major.push(v);
                    }
                }
            }
            if self.major.len() >= 3 {
                break;
            }
        }
    }

    fn span(&self) -> f64 {
        self.hi - self.lo
    }

    /// Tick label for the axis-space value `v`.
    pub(super) fn label(&self, v: f64) -> String {
        if self.log {
            format_log_tick(v)
        } else {
            format_linear_tick(v, self.step, self.sci)
        }
    }

    pub(super) fn to_px(&self, v: f64, len: f64, flip: bool) -> f64 {
        let t = (v - self.lo) / self.span();
        if flip { (1.0 - t) * len } else { t * len }
    }
}

fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let nice = if norm <= 1.0 + 1e-9 {
        1.0
    } else if norm <= 2.0 + 1e-9 {
        2.0
    } else if norm <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn decimals_for(step: f64) -> usize {
    (0..=15)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() < 1e-6 * s.max(1.0)
        })
        .unwrap_or(15)
}

fn format_linear_tick(v: f64, step: f64, sci: bool) -> String {
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    if v == 0.0 && sci {
        return "0".to_string();
    }
    if sci {
        // Fewest mantissa digits that still tell neighbouring ticks apart.
        for d in 0..=6 {
            let s = format!("{v:.d$e}");
            if s.parse::<f64>().is_ok_and(|p| (p - v).abs() <= step * 1e-3) {
                return s;
            }
        }
        format!("{v:.6e}")
    } else {
        let d = decimals_for(step);
        format!("{v:.d$}")
    }
}

fn format_log_tick(v: f64) -> String {
    let value = 10f64.powf(v);
    let d = v.round();
    if (v - d).abs() < 1e-9 {
        let d = d as i32;
        return if (-3..=4).contains(&d) {
            let dec = (-d).max(0) as usize;
            format!("{:.dec$}", 10f64.powi(d))
        } else {
            format!("1e{d}")
        };
    }
    if (1e-3..1e5).contains(&value) {
        for dec in 0..=6 {
            let s = format!("{value:.dec$}");
            if s.parse::<f64>()
                .is_ok_and(|p| (p - value).abs() <= value * 1e-6)
            {
                return s;
            }
        }
    }
    let s = format!("{value:.0e}");
    if s.parse::<f64>()
        .is_ok_and(|p| (p - value).abs() <= value * 1e-6)
    {
        s
    } else {
        format!("{value:.2e}")
    }
}

pub(super) fn check_range(r: (f64, f64), log: bool, axis: &'static str) -> Result<(f64, f64)> {
    let (lo, hi) = r;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(Error::InvalidRange { axis, lo, hi });
    }
    if log {
        if lo <= 0.0 {
            return Err(Error::NonPositiveLogRange { axis, lo, hi });
        }
        Ok((lo.log10(), hi.log10()))
    } else {
        Ok((lo, hi))
    }
}

/// Automatic linear range from the finite values (already in axis space).
pub(super) fn auto_linear(values: impl Iterator<Item = f64>) -> Result<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return Ok((0.0, 1.0));
    }
    let span = hi - lo;
    if !span.is_finite() {
        return Err(Error::DataRangeTooLarge { lo, hi });
    }
    let big = lo.abs().max(hi.abs());
    if span <= big * 1e-12 {
        let c = 0.5 * (lo + hi);
        let half = if c == 0.0 { 1.0 } else { c.abs() * 0.1 };
        return Ok((c - half, c + half));
    }
    Ok((lo - 0.05 * span, hi + 0.05 * span))
}

/// Automatic logarithmic range (axis space = log10) snapped to whole decades.
pub(super) fn auto_log(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let (a, b) = ((lo + 1e-9).floor(), (hi - 1e-9).ceil());
    if b > a { (a, b) } else { (a, a + 1.0) }
}

/// Converts the abscissa `x` of a reference line to axis space; `None` when
/// it cannot be shown (not finite, or `x <= 0` on a logarithmic axis).
pub(super) fn axis_x(x: f64, log: bool) -> Option<f64> {
    if !x.is_finite() {
        None
    } else if log {
        (x > 0.0).then(|| x.log10())
    } else {
        Some(x)
    }
}

/// A linear axis (in axis space) with our own major and minor tick
/// positions; tick labels come from the mesh's label formatter.
pub(super) struct TickCoord {
    inner: RangedCoordf64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickCoord {
    pub(super) fn new(a: &Axis) -> TickCoord {
        TickCoord {
            inner: (a.lo..a.hi).into(),
            major: a.major.clone(),
            minor: a.minor.clone(),
        }
    }
}

impl Ranged for TickCoord {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}
