//! Step metrics read over a finite simulated horizon: the earlier, windowed definition, kept
//! for searches (the tuner) that compare many candidates on a fixed horizon and pass
//! [`super::StepOptions::resolve`]. Every crossing and extremum is refined between samples,
//! but extremes and the settling time are those of [0, t_final], not of [0, ∞): reported
//! metrics use [`super::stepinfo::step_metrics`].

use std::collections::HashMap;

use super::interval::{Model, bracketed_root};
use super::simulate::Trajectory;
use super::stepinfo::{NotSettled, StepInfo};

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
/// recorded output y, row `out` of the simulated system.
pub fn windowed_step_info(
    traj: &Trajectory,
    slot: usize,
    out: usize,
    nature: Nature,
    band: f64,
) -> StepInfo {
    let empty = |reason, steady| StepInfo::unsettled(reason, steady, band);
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
    let y = &traj.y()[slot];
    let h = traj.grid().step();
    let samples = y.len();
    // The continuous response over `steps` grid steps from sample k.
    let model = Model::new(traj.system(), out);
    let interval_n = |k: usize, steps: usize| {
        let (x, u) = traj.state(k);
        model.interval(&x, &u, steps as f64 * h)
    };
    let interval = |k: usize| interval_n(k, 1);

    let y0 = y[0];
    let delta = yf - y0;
    let dir = if delta < 0.0 { -1.0 } else { 1.0 };
    let scale = if delta != 0.0 {
        delta.abs()
    } else {
        y.iter().map(|v| (v - yf).abs()).fold(0.0, f64::max)
    };
    let limit = band * scale;
    let (l10, l90) = (y0 + 0.1 * delta, y0 + 0.9 * delta);
    let above = |v: f64, level: f64| dir * (v - level) >= 0.0;

    // Sample-level facts, each from a simple loop over the samples.
    let k10 = y.iter().position(|&v| above(v, l10));
    let k90 = y.iter().position(|&v| above(v, l90));
    let last_out = y.iter().rposition(|&v| (v - yf).abs() > limit);
    // Extremes of the samples (overall and from the 90 % crossing on) and the intervals where
    // dy/dt changes sign.
    let (top, bottom) = min_max(y);
    let max = (top, y.iter().position(|&v| v == top).unwrap_or(0));
    let min = (bottom, y.iter().position(|&v| v == bottom).unwrap_or(0));
    let (smax, smin) = match k90 {
        Some(k) => min_max(&y[k..]),
        None => (f64::NEG_INFINITY, f64::INFINITY),
    };
    // Between samples y can pass its sampled values only near an extremum, and an extremum
    // of y in (t_{k−1}, t_{k+1}) makes y_k an extremum of the samples (the grid keeps
    // ω_max·h small: one turn at most per two steps). The parabola through the three samples
    // estimates the excursion beyond y_k to within a few % at that resolution (for a sine
    // sampled 25 times a period, 0.3 %); 1.25 times it bounds it. Entries: (k, bound, max?).
    let mut extrema: Vec<(usize, f64, bool)> = Vec::new();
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
    // The refined extremum around sample k, in (t_{k−1}, t_{k+1}): (time, value), memoised:
    // the rise, settling and extreme searches often ask for the same one.
    let refine_uncached = |k: usize| -> Option<(f64, f64)> {
        let iv = interval_n(k - 1, 2);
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
                return Some((traj.time(k - 1) + tau, iv.value(tau)));
            }
        }
        None
    };
    // A hash map: a flat tail can hold a turn (of rounding noise) every few samples, and a
    // linear search over them made the cost quadratic in the samples.
    let memo: std::cell::RefCell<HashMap<usize, Extremum>> = Default::default();
    let refine = |k: usize| -> Option<(f64, f64)> {
        if let Some(&r) = memo.borrow().get(&k) {
            return r;
        }
        let r = refine_uncached(k);
        memo.borrow_mut().insert(k, r);
        r
    };

    // First crossing of `level`: inside the interval before the first sample beyond it, or
    // earlier inside an interval whose interior extremum reaches it.
    let first_crossing = |level: f64, k_first: Option<usize>| -> Option<f64> {
        let stop = k_first.unwrap_or(samples);
        for &(k, bound, is_max) in &extrema {
            if k + 1 >= stop {
                break;
            }
            // Only a turn back (a maximum of dir·y) can cross the level and return.
            if is_max != (dir > 0.0) {
                continue;
            }
            if dir * (y[k] - level) + bound >= 0.0
                && let Some((t, v)) = refine(k)
                && above(v, level)
            {
                let iv = interval_n(k - 1, 2);
                let t0 = traj.time(k - 1);
                let tau = bracketed_root(|x| dir * (iv.value(x) - level), 0.0, t - t0, h);
                return Some(t0 + tau);
            }
        }
        let k = k_first?;
        if k == 0 {
            return Some(0.0);
        }
        let iv = interval(k - 1);
        let tau = bracketed_root(|x| dir * (iv.value(x) - level), 0.0, h, h);
        Some(traj.time(k - 1) + tau)
    };

    let (rise_time, rise_end) = if delta != 0.0 {
        match (first_crossing(l10, k10), first_crossing(l90, k90)) {
            (Some(a), Some(b)) => (Some(b - a), Some(b)),
            _ => (None, None),
        }
    } else {
        (None, None)
    };

    // Settling: the last time |y − y_final| leaves the band, from the last sample outside it
    // or a later interval whose interior excursion leaves it.
    let dev = |v: f64| (v - yf).abs();
    let settling_time = if dev(y[samples - 1]) > limit {
        None
    } else {
        // (sample the exit starts from, offset of the excursion, steps to the sample inside)
        let mut found: Option<(usize, f64, usize)> = last_out.map(|k| (k, 0.0, 1));
        for &(k, bound, _) in extrema.iter().rev() {
            if found.is_some_and(|(kf, _, _)| k <= kf) {
                break;
            }
            if dev(y[k]) + bound > limit
                && let Some((t, v)) = refine(k)
                && dev(v) > limit
            {
                found = Some((k - 1, t - traj.time(k - 1), 2));
                break;
            }
        }
        match found {
            None => Some(0.0),
            Some((k, from, steps)) if k + steps < samples => {
                let iv = interval_n(k, steps);
                let s = if iv.value(from) > yf { 1.0 } else { -1.0 };
                let end = steps as f64 * h;
                let tau = bracketed_root(|t| s * (iv.value(t) - yf) - limit, from, end, h);
                Some(traj.time(k) + tau)
            }
            Some(_) => None,
        }
    };
    let settled = settling_time.is_some();

    // Extremes: the sampled ones, improved by interior extrema whose bound can beat them,
    // visited from the most promising candidate down until none can.
    let improve = |from: Option<f64>, mx: (f64, f64), mn: (f64, f64)| {
        let best = |sign: f64, mut cur: (f64, f64)| {
            // Extrema around samples before `from` lie before it (one step of slack).
            let first = from.map_or(0, |f| ((f / h).floor() as usize).saturating_sub(1));
            let mut cands: Vec<(f64, usize)> = extrema
                .iter()
                .filter(|e| e.2 == (sign > 0.0) && e.0 >= first)
                .map(|&(k, bound, _)| (sign * y[k] + bound, k))
                .filter(|&(potential, _)| potential > sign * cur.0)
                .collect();
            cands.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (potential, k) in cands {
                if potential <= sign * cur.0 {
                    break;
                }
                if let Some((t, v)) = refine(k)
                    && from.is_none_or(|f| t >= f)
                    && sign * v > sign * cur.0
                {
                    cur = (v, t);
                }
            }
            cur
        };
        (best(1.0, mx), best(-1.0, mn))
    };
    let (all_max, all_min) = improve(None, (max.0, traj.time(max.1)), (min.0, traj.time(min.1)));
    let (settling_min, settling_max) = match rise_end {
        Some(t90) => {
            let (mx, mn) = improve(Some(t90), (smax.max(l90), t90), (smin.min(l90), t90));
            (Some(mn.0), Some(mx.0))
        }
        None => (None, None),
    };
    let (peak, peak_time) = if all_max.0.abs() >= all_min.0.abs() {
        all_max
    } else {
        (all_min.0.abs(), all_min.1)
    };
    // A peak on the last sample of a settled response is the approach to y_final: its
    // supremum |y_final| is reached only as t → ∞, so it has no peak time.
    let t_end = traj.time(samples - 1);
    let (peak, peak_time) = if settled && peak_time >= t_end && yf.abs() >= peak {
        (yf.abs(), None)
    } else {
        (peak, Some(peak_time))
    };
    let (toward, away) = if dir > 0.0 {
        (all_max.0, all_min.0)
    } else {
        (all_min.0, all_max.0)
    };
    let (overshoot, undershoot) = if delta != 0.0 {
        (
            Some(100.0 * (dir * (toward - yf) / delta.abs()).max(0.0)),
            Some(100.0 * (dir * (y0 - away) / delta.abs()).max(0.0)),
        )
    } else {
        (None, None)
    };
    StepInfo {
        rise_time,
        settling_time,
        settling_min,
        settling_max,
        overshoot,
        undershoot,
        peak: Some(peak),
        peak_time,
        steady_state: Some(yf),
        settled,
        not_settled: (!settled).then_some(NotSettled::Horizon),
        band,
    }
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
