//! Step metrics read over a finite simulated horizon: the earlier, windowed definition, kept
//! for searches (the tuner) that compare many candidates on a fixed horizon and pass
//! [`super::StepOptions::resolve`]. Every crossing and extremum is refined between samples,
//! but extremes and the settling time are those of [0, t_final], not of [0, ∞): reported
//! metrics use [`super::stepinfo::step_metrics`].

use std::cell::RefCell;
use std::collections::HashMap;

use super::interval::{Interval, Model, bracketed_root};
use super::simulate::Trajectory;
use super::stepinfo::{NotSettled, Shape, StepInfo};
use crate::error::{Error, Param, Result};

/// A refined extremum (time, value), if the interval has one.
type Extremum = Option<(f64, f64)>;

/// What the caller knows about the system behind the trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nature {
    /// Steady-state value of the step response (amplitude × DC gain), if finite.
    pub y_final: Option<f64>,
    /// Sign of the growth of an integrating response (+1/−1), if integrating.
    pub integrating: Option<f64>,
    /// Largest real part among the poles (excluding exact integrators).
    pub max_real: f64,
    /// `true` if a non-zero pole lies on the imaginary axis.
    pub undamped: bool,
    /// Largest |pole|, rad/s: how fast the fastest mode moves between samples.
    pub omega_max: f64,
}

/// Step metrics of a step response from rest (input constant for t ≥ 0): `slot` is the
/// recorded output y, row `out` of the simulated system. Refuses a `slot` the trajectory
/// did not record or an `out` the system does not have (an input error).
pub fn windowed_step_info(
    traj: &Trajectory,
    slot: usize,
    out: usize,
    nature: Nature,
    band: f64,
) -> Result<StepInfo> {
    let recorded = traj.y().len();
    if slot >= recorded {
        return Err(Error::invalid(
            Param::RecordedOutput,
            slot,
            format!("the trajectory records {recorded} output(s)"),
        ));
    }
    traj.system().check_output(out)?;
    let empty = |reason, steady| Ok(StepInfo::unsettled(reason, steady, band));
    if nature.max_real > 0.0 {
        return empty(NotSettled::Unstable, None);
    }
    if let Some(sign) = nature.integrating {
        return empty(NotSettled::Integrating, Some(sign * f64::INFINITY));
    }
    if nature.undamped {
        return empty(NotSettled::Undamped, None);
    }
    let Some(yf) = nature.y_final else {
        return empty(NotSettled::Unstable, None);
    };
    let w = Window::new(traj, slot, out, yf, band);
    let (rise_time, rise_end) = w.rise();
    let shape = w.shape(rise_time, rise_end);
    Ok(match w.settling_time() {
        Some(settling_time) => StepInfo::Settled {
            settling_time,
            steady_state: yf,
            shape: w.settled_peak(shape),
            band,
        },
        None => StepInfo::Unsettled {
            reason: NotSettled::Horizon,
            steady_state: Some(yf),
            within_horizon: Some(shape),
            band,
        },
    })
}

/// A sampled step response with its levels, the turns of its samples and a memo of the
/// extrema refined between them.
struct Window<'t> {
    traj: &'t Trajectory,
    y: &'t [f64],
    model: Model,
    /// Grid step.
    h: f64,
    yf: f64,
    delta: f64,
    /// The sign of Δ (+1 for Δ = 0).
    dir: f64,
    /// Half-width of the band: band·|Δ|, or band × the largest excursion when Δ = 0.
    limit: f64,
    /// The 10 % and 90 % levels.
    l10: f64,
    l90: f64,
    /// The turns of the samples ([`turns`]).
    extrema: Vec<(usize, f64, bool)>,
    /// The refined extremum around a turn, memoised: the rise, settling and extreme searches
    /// often ask for the same one. A hash map: a flat tail can hold a turn (of rounding
    /// noise) every few samples, and a linear search over them made the cost quadratic in
    /// the samples.
    memo: RefCell<HashMap<usize, Extremum>>,
}

impl<'t> Window<'t> {
    fn new(traj: &'t Trajectory, slot: usize, out: usize, yf: f64, band: f64) -> Self {
        let y = &traj.y()[slot][..];
        let y0 = y[0];
        let delta = yf - y0;
        let scale = if delta != 0.0 {
            delta.abs()
        } else {
            y.iter().map(|v| (v - yf).abs()).fold(0.0, f64::max)
        };
        Window {
            traj,
            y,
            model: Model::new_unchecked(traj.system(), out),
            h: traj.grid().step(),
            yf,
            delta,
            dir: if delta < 0.0 { -1.0 } else { 1.0 },
            limit: band * scale,
            l10: y0 + 0.1 * delta,
            l90: y0 + 0.9 * delta,
            extrema: turns(y),
            memo: RefCell::default(),
        }
    }

    fn samples(&self) -> usize {
        self.y.len()
    }

    fn above(&self, v: f64, level: f64) -> bool {
        self.dir * (v - level) >= 0.0
    }

    fn dev(&self, v: f64) -> f64 {
        (v - self.yf).abs()
    }

    /// The continuous response over `steps` grid steps from sample k.
    fn interval(&self, k: usize, steps: usize) -> Interval {
        let (x, u) = self.traj.state(k);
        self.model.interval_unchecked(&x, &u, steps as f64 * self.h)
    }

    /// The refined extremum around sample k, in (t_{k−1}, t_{k+1}): (time, value).
    fn refine(&self, k: usize) -> Extremum {
        if let Some(&r) = self.memo.borrow().get(&k) {
            return r;
        }
        let r = self.refine_uncached(k);
        self.memo.borrow_mut().insert(k, r);
        r
    }

    fn refine_uncached(&self, k: usize) -> Extremum {
        let iv = self.interval(k - 1, 2);
        for (a, b) in iv.piece_bounds() {
            let (sa, sb) = (iv.slope(a), iv.slope(b));
            if (sa > 0.0) != (sb > 0.0) {
                let (lo, hi) = if sa > 0.0 { (a, b) } else { (b, a) };
                let tau = iv.newton_root(
                    |iv, t| iv.slope(t),
                    |iv, t| iv.curvature(t),
                    lo.min(hi),
                    lo.max(hi),
                );
                return Some((self.traj.time(k - 1) + tau, iv.value(tau)));
            }
        }
        None
    }

    /// First crossing of `level`: inside the interval before the first sample beyond it, or
    /// earlier inside an interval whose interior extremum reaches it.
    fn first_crossing(&self, level: f64) -> Option<f64> {
        let (y, dir, h) = (self.y, self.dir, self.h);
        let k_first = y.iter().position(|&v| self.above(v, level));
        let stop = k_first.unwrap_or(self.samples());
        for &(k, bound, is_max) in &self.extrema {
            if k + 1 >= stop {
                break;
            }
            // Only a turn back (a maximum of dir·y) can cross the level and return.
            if is_max != (dir > 0.0) {
                continue;
            }
            if dir * (y[k] - level) + bound >= 0.0
                && let Some((t, v)) = self.refine(k)
                && self.above(v, level)
            {
                let iv = self.interval(k - 1, 2);
                let t0 = self.traj.time(k - 1);
                let tau = bracketed_root(|x| dir * (iv.value(x) - level), 0.0, t - t0, h);
                return Some(t0 + tau);
            }
        }
        let k = k_first?;
        if k == 0 {
            return Some(0.0);
        }
        let iv = self.interval(k - 1, 1);
        let tau = bracketed_root(|x| dir * (iv.value(x) - level), 0.0, h, h);
        Some(self.traj.time(k - 1) + tau)
    }

    /// (10 → 90 % rise time, time of the 90 % crossing), when Δ ≠ 0 and both are reached.
    fn rise(&self) -> (Option<f64>, Option<f64>) {
        if self.delta == 0.0 {
            return (None, None);
        }
        match (self.first_crossing(self.l10), self.first_crossing(self.l90)) {
            (Some(a), Some(b)) => (Some(b - a), Some(b)),
            _ => (None, None),
        }
    }

    /// Settling: the last time |y − y_final| leaves the band, from the last sample outside it
    /// or a later interval whose interior excursion leaves it; `None` when the window ends
    /// outside the band.
    fn settling_time(&self) -> Option<f64> {
        let (y, samples, limit) = (self.y, self.samples(), self.limit);
        if self.dev(y[samples - 1]) > limit {
            return None;
        }
        // (sample the exit starts from, offset of the excursion, steps to the sample inside)
        let last_out = y.iter().rposition(|&v| self.dev(v) > limit);
        let mut found: Option<(usize, f64, usize)> = last_out.map(|k| (k, 0.0, 1));
        for &(k, bound, _) in self.extrema.iter().rev() {
            if found.is_some_and(|(kf, _, _)| k <= kf) {
                break;
            }
            if self.dev(y[k]) + bound > limit
                && let Some((t, v)) = self.refine(k)
                && self.dev(v) > limit
            {
                found = Some((k - 1, t - self.traj.time(k - 1), 2));
                break;
            }
        }
        match found {
            None => Some(0.0),
            Some((k, from, steps)) if k + steps < samples => {
                let iv = self.interval(k, steps);
                let yf = self.yf;
                let s = if iv.value(from) > yf { 1.0 } else { -1.0 };
                let end = steps as f64 * self.h;
                let tau = bracketed_root(|t| s * (iv.value(t) - yf) - limit, from, end, self.h);
                Some(self.traj.time(k) + tau)
            }
            Some(_) => None,
        }
    }

    /// The extreme of sign·y from `cur` (value, time) on: the sampled one improved by
    /// interior extrema whose bound can beat it, visited from the most promising candidate
    /// down until none can; only extrema at or after `from` when given.
    fn best(&self, sign: f64, mut cur: (f64, f64), from: Option<f64>) -> (f64, f64) {
        // Extrema around samples before `from` lie before it (one step of slack).
        let first = from.map_or(0, |f| ((f / self.h).floor() as usize).saturating_sub(1));
        let mut cands: Vec<(f64, usize)> = self
            .extrema
            .iter()
            .filter(|e| e.2 == (sign > 0.0) && e.0 >= first)
            .map(|&(k, bound, _)| (sign * self.y[k] + bound, k))
            .filter(|&(potential, _)| potential > sign * cur.0)
            .collect();
        cands.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (potential, k) in cands {
            if potential <= sign * cur.0 {
                break;
            }
            if let Some((t, v)) = self.refine(k)
                && from.is_none_or(|f| t >= f)
                && sign * v > sign * cur.0
            {
                cur = (v, t);
            }
        }
        cur
    }

    /// Rise, extremes, overshoot/undershoot and peak over the window (the peak always with
    /// its time: see [`Window::settled_peak`]).
    fn shape(&self, rise_time: Option<f64>, rise_end: Option<f64>) -> Shape {
        let (y, yf) = (self.y, self.yf);
        let (top, bottom) = min_max(y);
        let at = |v: f64| self.traj.time(y.iter().position(|&x| x == v).unwrap_or(0));
        let all_max = self.best(1.0, (top, at(top)), None);
        let all_min = self.best(-1.0, (bottom, at(bottom)), None);
        let (settling_min, settling_max) = match rise_end {
            Some(t90) => {
                let (smax, smin) = match y.iter().position(|&v| self.above(v, self.l90)) {
                    Some(k) => min_max(&y[k..]),
                    None => (f64::NEG_INFINITY, f64::INFINITY),
                };
                let mx = self.best(1.0, (smax.max(self.l90), t90), Some(t90));
                let mn = self.best(-1.0, (smin.min(self.l90), t90), Some(t90));
                (Some(mn.0), Some(mx.0))
            }
            None => (None, None),
        };
        Shape::from_extremes(
            rise_time,
            (settling_min, settling_max),
            (all_max, all_min),
            (y[0], yf),
            0.0,
        )
    }

    /// A peak on the last sample of a settled response is the approach to y_final: its
    /// supremum |y_final| is reached only as t → ∞, so it has no peak time.
    fn settled_peak(&self, shape: Shape) -> Shape {
        let t_end = self.traj.time(self.samples() - 1);
        match shape.peak_time {
            Some(t) if t >= t_end && self.yf.abs() >= shape.peak => Shape {
                peak: self.yf.abs(),
                peak_time: None,
                ..shape
            },
            _ => shape,
        }
    }
}

/// The turns of the samples: (k, bound, max?) for every sample k where the slope changes
/// sign. Between samples y can pass its sampled values only near an extremum, and an
/// extremum of y in (t_{k−1}, t_{k+1}) makes y_k an extremum of the samples (the grid keeps
/// ω_max·h small: one turn at most per two steps). The parabola through the three samples
/// estimates the excursion beyond y_k to within a few % at that resolution (for a sine
/// sampled 25 times a period, 0.3 %); 1.25 times it bounds it.
fn turns(y: &[f64]) -> Vec<(usize, f64, bool)> {
    let mut extrema = Vec::new();
    for (j, w) in y.windows(3).enumerate() {
        let (d0, d1) = (w[1] - w[0], w[2] - w[1]);
        // Branch-free test (a ripple flips the signs unpredictably): the slope turns at k.
        let turn = ((d0 > 0.0) & (d1 <= 0.0)) | ((d0 < 0.0) & (d1 >= 0.0));
        if turn {
            let a = 0.5 * (d1 - d0);
            let b = 0.5 * (d1 + d0);
            let bound = if a != 0.0 {
                1.25 * (b * b / (4.0 * a)).abs()
            } else {
                b.abs()
            };
            extrema.push((j + 1, bound + 4.0 * f64::EPSILON * w[1].abs(), d0 > 0.0));
        }
    }
    extrema
}

/// (max, min) of a non-empty slice of finite values, with four independent accumulators so
/// the loop is not bound by the latency of one compare chain.
fn min_max(v: &[f64]) -> (f64, f64) {
    let mut hi = [f64::NEG_INFINITY; 4];
    let mut lo = [f64::INFINITY; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..4 {
            hi[i] = if c[i] > hi[i] { c[i] } else { hi[i] };
            lo[i] = if c[i] < lo[i] { c[i] } else { lo[i] };
        }
    }
    let mut top = hi[0].max(hi[1]).max(hi[2].max(hi[3]));
    let mut bottom = lo[0].min(lo[1]).min(lo[2].min(lo[3]));
    for &x in rest {
        top = top.max(x);
        bottom = bottom.min(x);
    }
    (top, bottom)
}
