//! Exact step metrics (issue 9, sections 3, 3b and 4b): stiff systems, extrema beyond any
//! horizon or inside the first grid interval, amplitudes near the f64 limit, tiny time
//! constants — each against a closed form written out here, and random systems against a
//! dense evaluation of their partial-fraction response (an independent path: the poles are
//! chosen by the test, the residues computed here, nothing shared with the library).

// The core's shared random-case helpers (one expansion of a polynomial from its roots).
#[path = "../crates/ctrlkit/tests/common/mod.rs"]
mod common;

use proptest::prelude::*;
use pumpgrind::sim::ss::StateSpace;
use pumpgrind::sim::stepinfo::{
    NotSettled, StepInfo, StepWorkspace, step_metrics, step_metrics_on_grid,
};
use pumpgrind::sim::{StepOptions, step_response};
use pumpgrind::{C64, Cylinder, Params, Plant, Tf, Variant};

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::from_descending(num, den).unwrap()
}

fn info(g: &Tf, opts: &StepOptions) -> StepInfo {
    step_response(&StateSpace::from_tf(g).unwrap(), 0, 0, g, opts)
        .unwrap()
        .info
}

fn default_info(g: &Tf) -> StepInfo {
    info(g, &StepOptions::default())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}

/// Bisection for f = 0 on a bracket [a, b] with a sign change.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a) > 0.0;
    for _ in 0..300 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == fa {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Two real poles p1 (slow), p2 (fast) of s² + b·s + 1 with b ≥ 2, without cancellation:
/// p2 = (−b − √(b² − 4))/2, p1 = 1/p2 (the product of the roots is 1).
fn overdamped_poles(b: f64) -> (f64, f64) {
    let p2 = -0.5 * (b + (b * b - 4.0).sqrt());
    (1.0 / p2, p2)
}

/// y(t) = 1 + (p2·e^{p1·t} − p1·e^{p2·t})/(p1 − p2): the step response of 1/((s − p1)(s − p2))
/// with p1·p2 = 1 (partial fractions of 1/(s·(s − p1)(s − p2))).
fn overdamped_y(p1: f64, p2: f64, t: f64) -> f64 {
    1.0 + (p2 * (p1 * t).exp() - p1 * (p2 * t).exp()) / (p1 - p2)
}

#[test]
fn a_slow_lightly_damped_pair_next_to_a_fast_pole_settles() {
    // Poles −ζ ± j·√(1 − ζ²) (ζ = 1e-3, ω_n = 1) and −1e7: the pair decays at 1e-3/s, a
    // rate 1e10 times below the fastest pole. A classification within 1e-9·ω_max = 1e-2 of
    // the axis called it undamped ("does not settle"). It settles: its overshoot is that of
    // the pair, 100·e^{−πζ/√(1−ζ²)} (the fast pole delays the response by 1e-7 s and moves
    // the peak by ~1e-7 relative), its peak at π/ω_d, and the band of 2 % is reached last
    // where the envelope e^{−ζt}/√(1−ζ²) is 0.02, within one period before.
    let zeta: f64 = 1e-3;
    let wd = (1.0 - zeta * zeta).sqrt();
    // (s² + 2ζs + 1)·(s + 1e7), numerator 1e7: unit DC gain.
    let g = tf(&[1e7], &[1.0, 1e7 + 2.0 * zeta, 1.0 + 2e7 * zeta, 1e7]);
    let i = default_info(&g);
    assert!(i.is_settled(), "{i:?}");
    let os = 100.0 * (-std::f64::consts::PI * zeta / wd).exp();
    assert!((i.overshoot().unwrap() - os).abs() < 1e-4, "{i:?} vs {os}");
    assert!(
        rel(i.peak_time().unwrap(), std::f64::consts::PI / wd) < 1e-5,
        "{i:?}"
    );
    let envelope = (0.02 * wd).ln() / -zeta;
    let ts = i.settling_time().unwrap();
    assert!(
        ts <= envelope && ts >= envelope - 2.0 * std::f64::consts::PI / wd,
        "{ts} vs envelope {envelope}"
    );
}

#[test]
fn stiff_overdamped_responses_settle_with_their_slow_mode() {
    // Issue 9: ζ = 500 was "too lightly damped", 1e6 picked an 8.2e-4 s horizon. Time-scale
    // separations (p2/p1 = b² roughly) of 1e6, 1e12 and 1e24.
    for b in [1e3, 1e6, 1e12] {
        let g = tf(&[1.0], &[1.0, b, 1.0]);
        let i = default_info(&g);
        assert!(i.is_settled(), "b = {b}: {i:?}");
        let (p1, p2) = overdamped_poles(b);
        let y = |t: f64| overdamped_y(p1, p2, t);
        // y rises monotonically: the levels are crossed once; y(t) = 1 − 0.02 once.
        let tau = -1.0 / p1;
        let t10 = bisect(|t| y(t) - 0.1, 0.0, 10.0 * tau);
        let t90 = bisect(|t| y(t) - 0.9, 0.0, 10.0 * tau);
        let ts = bisect(|t| y(t) - 0.98, 0.0, 10.0 * tau);
        assert!(
            rel(i.rise_time().unwrap(), t90 - t10) < 1e-9,
            "b = {b}: {i:?}"
        );
        assert!(rel(i.settling_time().unwrap(), ts) < 1e-9, "b = {b}: {i:?}");
        assert_eq!(i.overshoot(), Some(0.0));
        assert_eq!(i.undershoot(), Some(0.0));
        // Approached from below: sup over [t90, ∞) is the limit 1, reached only as t → ∞.
        assert_eq!(i.settling_max(), Some(1.0));
        assert_eq!(i.settling_min(), Some(0.9));
        assert_eq!((i.peak(), i.peak_time()), (Some(1.0), None));
    }
}

#[test]
fn settling_max_is_the_supremum_not_the_value_at_the_horizon() {
    // 1/(s + 1): y = 1 − e^{−t}; sup over [t90, ∞) = 1 whatever --t-final (was 0.99999717).
    let g = tf(&[1.0], &[1.0, 1.0]);
    let base = default_info(&g);
    assert_eq!(base.settling_max(), Some(1.0));
    assert!(rel(base.rise_time().unwrap(), 9f64.ln()) < 1e-12);
    assert!(rel(base.settling_time().unwrap(), 50f64.ln()) < 1e-12);
    for t_final in [1.0, 5.0, 13.0, 1500.0] {
        let opts = StepOptions {
            t_final: Some(t_final),
            ..StepOptions::default()
        };
        assert_eq!(info(&g, &opts), base, "t_final = {t_final}");
    }
    // (3 − 2s)/(s + 1)³: Y = 3/s − 3/(s+1) − 3/(s+1)² − 5/(s+1)³ (residues at −1 from the
    // derivatives of (3 − 2s)/s: −5, −3, −6/2), so y = 3 − e^{−t}·(3 + 3t + 2.5·t²), which
    // undershoots first (y'(0+) = 0, y''(0) = −2) and approaches 3 from below: settling_max is
    // the limit 3 (was 2.998729).
    let g = tf(&[-2.0, 3.0], &[1.0, 3.0, 3.0, 1.0]);
    let i = default_info(&g);
    assert_eq!(i.settling_max(), Some(3.0));
    assert_eq!(i.steady_state(), Some(3.0));
    let y = |t: f64| 3.0 - (-t).exp() * (3.0 + 3.0 * t + 2.5 * t * t);
    let dy = |t: f64| (-t).exp() * (3.0 + 3.0 * t + 2.5 * t * t) - (-t).exp() * (3.0 + 5.0 * t);
    // y' = e^{−t}·(2.5t² − 2t) = 0 at t = 0.8: the minimum of the undershoot.
    let tmin = bisect(dy, 0.1, 2.0);
    assert!((tmin - 0.8).abs() < 1e-12);
    assert!(
        rel(i.undershoot().unwrap(), -100.0 * y(0.8) / 3.0) < 1e-9,
        "{i:?}"
    );
    let ts = bisect(|t| y(t) - 0.98 * 3.0, 1.0, 30.0);
    assert!(rel(i.settling_time().unwrap(), ts) < 1e-9);
}

#[test]
fn an_undershoot_inside_the_first_grid_interval_is_found() {
    // (1 − 0.1s)/((100s + 1)(s + 1)): y = 1 − (1.001/0.99)·e^{−0.01t} + (1.1/99)·e^{−t}
    // (residues of G(s)/s at −0.01 and −1). y' = 0 where e^{0.99t} = (1.1/99)/(1.001/99),
    // t* = ln(1.1/1.001)/0.99 ≈ 0.095 s, inside the first interval at the slow scale.
    let g = tf(&[-0.1, 1.0], &[100.0, 101.0, 1.0]);
    let i = default_info(&g);
    let y = |t: f64| 1.0 - (1.001 / 0.99) * (-0.01 * t).exp() + (1.1 / 99.0) * (-t).exp();
    let t_star = (1.1f64 / 1.001).ln() / 0.99;
    let truth = -100.0 * y(t_star);
    assert!((truth - 0.00468683).abs() < 5e-8, "closed form {truth}");
    assert!(
        rel(i.undershoot().unwrap(), truth) < 1e-7,
        "{i:?} vs {truth}"
    );
}

#[test]
fn a_time_constant_of_1e_minus_200_s_is_answered() {
    // Hung for > 10 minutes (balancing looped on squared norms that overflowed).
    for tau in [1e-300, 1e-200, 1e-155, 1e150] {
        let g = tf(&[1.0], &[tau, 1.0]);
        let i = default_info(&g);
        assert!(
            rel(i.rise_time().unwrap(), 9f64.ln() * tau) < 1e-9,
            "τ = {tau}"
        );
        assert!(
            rel(i.settling_time().unwrap(), 50f64.ln() * tau) < 1e-9,
            "τ = {tau}"
        );
    }
    // Faster than 1e-300 s the times approach the subnormal numbers (a pole at 1e308 rad/s
    // was reported "too lightly damped to resolve"): refused as bad input, naming the limit.
    let g = tf(&[1.0], &[1.0, 1e308]);
    let e = step_response(
        &StateSpace::from_tf(&g).unwrap(),
        0,
        0,
        &g,
        &StepOptions::default(),
    )
    .unwrap_err();
    assert!(e.is_bad_input(), "{e}");
    assert!(e.to_string().contains("at most 1e300 rad/s"), "{e}");
}

#[test]
fn amplitude_scales_values_and_overflow_is_refused() {
    // ω_n = 1, ζ = 0.5: overshoot e^{−πζ/√(1−ζ²)} = 16.303 %, peak time π/ω_d.
    let g = tf(&[1.0], &[1.0, 1.0, 1.0]);
    let unit = default_info(&g);
    let os = 100.0 * (-std::f64::consts::PI * 0.5 / 0.75f64.sqrt()).exp();
    assert!(rel(unit.overshoot().unwrap(), os) < 1e-9);
    let big = info(
        &g,
        &StepOptions {
            amplitude: 1e307,
            ..StepOptions::default()
        },
    );
    // Truth: the same times and percentages (was overshoot inf, settling 3.7 s).
    assert_eq!(big.overshoot(), unit.overshoot());
    assert_eq!(big.settling_time(), unit.settling_time());
    assert!(rel(big.peak().unwrap(), 1e307 * unit.peak().unwrap()) < 1e-15);
    let neg = info(
        &g,
        &StepOptions {
            amplitude: -2.0,
            ..StepOptions::default()
        },
    );
    assert_eq!(neg.settling_min(), unit.settling_max().map(|v| -2.0 * v));
    assert_eq!(neg.overshoot(), unit.overshoot());
    // 1.6e308 × 1.163 overflows: refused, never printed.
    let err = step_response(
        &StateSpace::from_tf(&g).unwrap(),
        0,
        0,
        &g,
        &StepOptions {
            amplitude: 1.6e308,
            ..StepOptions::default()
        },
    )
    .unwrap_err();
    assert_eq!(
        err.param(),
        Some(pumpgrind::error::CoreParam::Amplitude),
        "{err}"
    );
    assert!(err.is_bad_input());
}

#[test]
fn large_slow_cylinder_settles_and_metrics_do_not_depend_on_the_horizon() {
    // D = 500, d = 50, L = 25: said "not settled", settles at ≈ 781 s (--t-final 1500s).
    let params = Params::defaults().unwrap();
    let c = Cylinder::from_mm(500.0, 50.0, 25.0).unwrap();
    let plant = Plant::build(&params, c, Variant::Paper).unwrap();
    let g = plant.position.tf.unity_feedback().unwrap();
    let i = default_info(&g);
    assert!(i.is_settled(), "{i:?}");
    let ts = i.settling_time().unwrap();
    assert!((ts - 781.0).abs() < 1.0, "{ts}");
    let long = info(
        &g,
        &StepOptions {
            t_final: Some(1500.0),
            samples: Some(100_000),
            ..StepOptions::default()
        },
    );
    assert_eq!(long, i);
}

#[test]
fn lightly_damped_is_answered_by_the_modal_form_and_refused_by_the_grid() {
    // ζ = 5e-7: the grid would need ≈ 4e8 points to follow it until it has decayed, so the
    // grid path refuses it (unresolved, no numbers rather than aliased ones) ...
    let zeta: f64 = 5e-7;
    let g = tf(&[1.0], &[1.0, 2.0 * zeta, 1.0]);
    let ss = StateSpace::from_tf(&g).unwrap();
    let grid = step_metrics_on_grid(&ss, 0, 0, &g, 0.02, &mut StepWorkspace::default()).unwrap();
    assert_eq!(grid.not_settled(), Some(NotSettled::Unresolved));
    assert_eq!((grid.settling_time(), grid.peak()), (None, None));
    // ... and the modal form answers it exactly: y − 1 = −e^{−ζt}·cos(ω_d·t − φ)/ω_d with
    // ω_d = √(1 − ζ²), tan φ = ζ/ω_d. Overshoot e^{−πζ/ω_d} at t = π/ω_d; the last time
    // |y − 1| = 0.02 lies within half a period before the envelope e^{−ζt}/ω_d falls to 0.02.
    let mut ws = StepWorkspace::default();
    let i = step_metrics(&ss, 0, 0, &g, 0.02, &mut ws).unwrap();
    assert!(ws.used_modal_form());
    let wd = (1.0 - zeta * zeta).sqrt();
    let pi = std::f64::consts::PI;
    assert!(
        rel(i.overshoot().unwrap(), 100.0 * (-pi * zeta / wd).exp()) < 1e-12,
        "{i:?}"
    );
    assert!(rel(i.peak_time().unwrap(), pi / wd) < 1e-12, "{i:?}");
    let envelope_end = (50.0 / wd).ln() / zeta;
    let ts = i.settling_time().unwrap();
    assert!(
        ts <= envelope_end && ts >= envelope_end - pi / wd,
        "{ts} vs {envelope_end}"
    );
    let phi = (zeta / wd).atan();
    let dev = (-zeta * ts).exp() * (wd * ts - phi).cos() / wd;
    assert!(
        (dev.abs() - 0.02).abs() < 1e-8,
        "|y(ts) − 1| = {}",
        dev.abs()
    );
    // ζ = 1e-4, within the grid's budget: both paths give overshoot e^{−πζ/√(1−ζ²)}.
    let zeta: f64 = 1e-4;
    let g = tf(&[1.0], &[1.0, 2.0 * zeta, 1.0]);
    let os = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    let ss = StateSpace::from_tf(&g).unwrap();
    let grid = step_metrics_on_grid(&ss, 0, 0, &g, 0.02, &mut StepWorkspace::default()).unwrap();
    assert!(rel(grid.overshoot().unwrap(), os) < 1e-9, "{grid:?}");
    assert!(rel(default_info(&g).overshoot().unwrap(), os) < 1e-12);
}

/// Where the modal form and the grid differ most on random systems (a seventh-order loop
/// with three lightly damped pairs, ζ ≈ 0.006), the modal form's rise time agrees with a
/// 50-digit evaluation of the partial fractions (mpmath: t10 = 57.456397310864194,
/// t90 = 101.06259912092187, rise 43.60620181005768) to 1e-14; the grid's is 1.3e-9 off.
#[test]
fn a_seventh_order_rise_matches_its_50_digit_reference() {
    let g = tf(
        &[
            1.304851517015836,
            -80.50845509143626,
            638.8758162208775,
            6216.699686541752,
            -4841.555919504921,
            -24256.455413243828,
            -2458.4979119302834,
        ],
        &[
            1.0,
            0.9116726487315837,
            0.02205768512499067,
            0.0060492817227449135,
            9.848335456898893e-5,
            6.531780837823432e-6,
            6.655446998711468e-8,
            1.7573423283306117e-9,
        ],
    );
    let ss = StateSpace::from_tf(&g).unwrap();
    let mut ws = StepWorkspace::default();
    let i = step_metrics(&ss, 0, 0, &g, 0.02, &mut ws).unwrap();
    assert!(ws.used_modal_form());
    assert!(
        rel(i.rise_time().unwrap(), 43.60620181005768) < 1e-14,
        "{i:?}"
    );
    let grid = step_metrics_on_grid(&ss, 0, 0, &g, 0.02, &mut StepWorkspace::default()).unwrap();
    assert!(
        rel(grid.rise_time().unwrap(), 43.60620181005768) < 1e-8,
        "{grid:?}"
    );
}

#[test]
fn workspace_reuse_gives_identical_metrics() {
    let mut ws = StepWorkspace::default();
    let systems = [
        tf(&[1.0, 5.0, 5.0], &[1.0, 1.65, 5.0, 6.5, 2.0]),
        tf(&[1.0], &[1.0, 1.0]),
        tf(&[8.0, 18.0, 32.0], &[1.0, 6.0, 14.0, 24.0]),
    ];
    for g in systems.iter().chain(systems.iter()) {
        let ss = StateSpace::from_tf(g).unwrap();
        let a = step_metrics(&ss, 0, 0, g, 0.02, &mut ws).unwrap();
        let b = step_metrics(&ss, 0, 0, g, 0.02, &mut StepWorkspace::default()).unwrap();
        assert_eq!(a, b);
        assert_eq!(a, default_info(g));
    }
}

/// The exact step response of N(s)/Π(s − p_i) (distinct poles, chosen by the caller) as
/// y(t) = N(0)/Π(−p_i) + Σ r_i·e^{p_i·t}, r_i = N(p_i)/(p_i·Π_{j≠i}(p_i − p_j)).
struct Modal {
    yf: f64,
    terms: Vec<(C64, C64)>,
}

impl Modal {
    fn new(num: &[f64], poles: &[C64]) -> Modal {
        let n_at = |s: C64| num.iter().fold(C64::new(0.0, 0.0), |acc, &c| acc * s + c);
        let d0: C64 = poles.iter().map(|p| -p).product();
        let terms = poles
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let others: C64 = poles
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, &q)| p - q)
                    .product();
                (p, n_at(p) / (p * others))
            })
            .collect();
        Modal {
            yf: (n_at(C64::new(0.0, 0.0)) / d0).re,
            terms,
        }
    }
    fn y(&self, t: f64) -> f64 {
        self.yf
            + self
                .terms
                .iter()
                .map(|(p, r)| (r * (p * t).exp()).re)
                .sum::<f64>()
    }
    fn dy(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|(p, r)| (r * p * (p * t).exp()).re)
            .sum::<f64>()
    }

    /// MATLAB's definitions (docs/conventions.md) by a dense scan to `t_end` (where every
    /// mode has decayed by e^{−40}) and bisection: (rise, settling, overshoot %, undershoot %,
    /// peak, settling min, settling max, the smallest margin of an extremum to the band).
    fn metrics(&self, t_end: f64, band: f64, n: usize) -> [f64; 8] {
        let dt = t_end / n as f64;
        let yf = self.yf;
        let ts: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
        let ys: Vec<f64> = ts.iter().map(|&t| self.y(t)).collect();
        let ds: Vec<f64> = ts.iter().map(|&t| self.dy(t)).collect();
        // Extrema: sign changes of y' between samples, refined by bisection.
        let mut ext: Vec<(f64, f64)> = Vec::new();
        for k in 0..n {
            if (ds[k] > 0.0) != (ds[k + 1] > 0.0) && ds[k] != 0.0 {
                let t = bisect(|t| self.dy(t), ts[k], ts[k + 1]);
                ext.push((t, self.y(t)));
            }
        }
        let dir = yf.signum();
        let first = |level: f64| -> f64 {
            let k = (1..=n).find(|&k| dir * (ys[k] - level) >= 0.0).unwrap();
            // An extremum between samples before that one may reach the level first.
            match ext
                .iter()
                .find(|e| e.0 < ts[k] && dir * (e.1 - level) >= 0.0)
            {
                Some(&(te, _)) => {
                    let j = ((te / dt).floor() as usize).min(n);
                    bisect(|t| dir * (self.y(t) - level), ts[j], te)
                }
                None => bisect(|t| dir * (self.y(t) - level), ts[k - 1], ts[k]),
            }
        };
        let (t10, t90) = (first(0.1 * yf), first(0.9 * yf));
        let limit = band * yf.abs();
        let last = (0..=n).rev().find(|&k| (ys[k] - yf).abs() > limit).unwrap();
        // The last exit: after the last sample outside, or after a later extremum outside.
        let mut a = ts[last];
        for &(t, v) in &ext {
            if t > a && (v - yf).abs() > limit {
                a = t;
            }
        }
        let s = if self.y(a) > yf { 1.0 } else { -1.0 };
        let b = ext
            .iter()
            .find(|e| e.0 > a)
            .map_or(a + dt, |e| e.0.min(a + dt));
        let settle = bisect(|t| s * (self.y(t) - yf) - limit, a, b);
        let all = ys
            .iter()
            .copied()
            .chain(ext.iter().map(|e| e.1))
            .chain([yf]);
        let (mx, mn) = all.fold((f64::MIN, f64::MAX), |(a, b), v| (a.max(v), b.min(v)));
        let after = ext
            .iter()
            .filter(|e| e.0 >= t90)
            .map(|e| e.1)
            .chain(
                ts.iter()
                    .zip(&ys)
                    .filter(|(t, _)| **t >= t90)
                    .map(|(_, &y)| y),
            )
            .chain([0.9 * yf, yf]);
        let (smx, smn) = after.fold((f64::MIN, f64::MAX), |(a, b), v| (a.max(v), b.min(v)));
        let (toward, away) = if dir > 0.0 { (mx, mn) } else { (mn, mx) };
        let margin = ext
            .iter()
            .map(|e| ((e.1 - yf).abs() - limit).abs() / yf.abs())
            .fold(f64::INFINITY, f64::min);
        [
            t90 - t10,
            settle,
            100.0 * (dir * (toward - yf) / yf.abs()).max(0.0),
            100.0 * (dir * (0.0 - away) / yf.abs()).max(0.0),
            mx.abs().max(mn.abs()),
            smn,
            smx,
            margin,
        ]
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// Random stable systems of order 1–4 (real poles and a complex pair, |p| in [0.3, 4],
    /// ζ ≥ 0.08, an optional real zero, left or right half-plane): StepInfo equals the metrics
    /// of the exact response to 1e-7 (times) and 1e-9 (values, relative to |y_final|).
    #[test]
    fn random_systems_match_their_partial_fractions(
        reals in prop::collection::vec(0.3f64..4.0, 0..=2),
        pair in prop::option::of((0.3f64..4.0, 0.08f64..0.95)),
        zero in prop::option::of((0.2f64..20.0, any::<bool>())),
        gain in 0.2f64..5.0,
    ) {
        let mut poles: Vec<C64> = Vec::new();
        for (k, &r) in reals.iter().enumerate() {
            // Keep real poles apart (distinct residues stay well conditioned).
            poles.push(C64::new(-r * (1.0 + 0.37 * k as f64), 0.0));
        }
        if let Some((w, z)) = pair {
            let wd = w * (1.0 - z * z).sqrt();
            poles.push(C64::new(-z * w, wd));
            poles.push(C64::new(-z * w, -wd));
        }
        prop_assume!(!poles.is_empty());
        let num: Vec<f64> = match zero {
            // Zero at ∓z: gain·(s/z ± 1), strictly proper while the order is ≥ 2.
            Some((z, lhp)) if poles.len() >= 2 => vec![gain / z, if lhp { gain } else { -gain }],
            _ => vec![gain],
        };
        let den = common::from_roots(&poles, 1.0);
        let g = Tf::from_descending(&num, &den).unwrap();
        let i = default_info(&g);
        let exact = Modal::new(&num, &poles);
        let sigma = poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
        let m = exact.metrics(40.0 / sigma, 0.02, 400_000);
        // A response whose extremum grazes the band edge has a discontinuous settling time.
        prop_assume!(m[7] > 1e-6);
        prop_assert!(i.is_settled(), "{i:?}");
        let yf = exact.yf;
        prop_assert!(rel(i.steady_state().unwrap(), yf) < 1e-12);
        let close_t = |got: Option<f64>, want: f64| (got.unwrap() - want).abs() <= 1e-7 * want.abs().max(1.0 / sigma * 1e-3);
        let close_v = |got: Option<f64>, want: f64| (got.unwrap() - want).abs() <= 1e-9 * yf.abs();
        let close_p = |got: Option<f64>, want: f64| (got.unwrap() - want).abs() <= 1e-7;
        prop_assert!(close_t(i.rise_time(), m[0]), "rise {:?} vs {}", i.rise_time(), m[0]);
        prop_assert!(close_t(i.settling_time(), m[1]), "settle {:?} vs {}", i.settling_time(), m[1]);
        prop_assert!(close_p(i.overshoot(), m[2]), "overshoot {:?} vs {}", i.overshoot(), m[2]);
        prop_assert!(close_p(i.undershoot(), m[3]), "undershoot {:?} vs {}", i.undershoot(), m[3]);
        prop_assert!(close_v(i.peak(), m[4]), "peak {:?} vs {}", i.peak(), m[4]);
        prop_assert!(close_v(i.settling_min(), m[5]), "smin {:?} vs {}", i.settling_min(), m[5]);
        prop_assert!(close_v(i.settling_max(), m[6]), "smax {:?} vs {}", i.settling_max(), m[6]);
    }
}

/// A slow real mode approaching y_f from above after a late peak: the grid stops where the
/// modal envelope shows the rest cannot pass the peak (the slow mode outweighs the fast one,
/// so y − y_f keeps its sign), and every metric still equals the closed form of
/// y(t) = 1 − 1.01·e^{−t} + 0.01·e^{−0.01·t}, G = (1.0099 s + 0.01)/(s² + 1.01 s + 0.01)
/// (G = s·Y: 1 − 1.01·s/(s + 1) + 0.01·s/(s + 0.01) over the common denominator).
#[test]
fn a_slow_mode_approaching_from_above_after_a_late_peak_matches_its_closed_form() {
    let g = tf(&[1.0099, 0.01], &[1.0, 1.01, 0.01]);
    let y = |t: f64| 1.0 - 1.01 * (-t).exp() + 0.01 * (-0.01 * t).exp();
    // y' = 1.01·e^{−t} − 1e-4·e^{−0.01·t} = 0 at e^{−0.99·t} = 1e-4/1.01.
    let t_peak = (1.01e4_f64).ln() / 0.99;
    let peak = y(t_peak);
    let t10 = bisect(|t| y(t) - 0.1, 0.0, 5.0);
    let t90 = bisect(|t| y(t) - 0.9, 0.0, 5.0);
    // After the rise y stays below 1 + 0.01 < 1.02: the last band crossing is y = 0.98.
    let ts = bisect(|t| y(t) - 0.98, 0.0, t_peak);
    let i = default_info(&g);
    assert!(i.is_settled(), "{i:?}");
    assert!(rel(i.rise_time().unwrap(), t90 - t10) < 1e-9, "{i:?}");
    assert!(rel(i.settling_time().unwrap(), ts) < 1e-9, "{i:?} vs {ts}");
    assert!(rel(i.peak().unwrap(), peak) < 1e-12, "{i:?} vs {peak}");
    assert!(
        rel(i.peak_time().unwrap(), t_peak) < 1e-6,
        "{i:?} vs {t_peak}"
    );
    assert!(rel(i.settling_max().unwrap(), peak) < 1e-12, "{i:?}");
    assert!(rel(i.settling_min().unwrap(), 0.9) < 1e-12, "{i:?}");
    assert!(
        rel(i.overshoot().unwrap(), 100.0 * (peak - 1.0)) < 1e-9,
        "{i:?}"
    );
    assert_eq!(i.undershoot(), Some(0.0));
}

#[test]
fn a_45_fold_pole_does_not_overshoot() {
    // (3/(s + 3))^45, expanded: its step is the Erlang CDF y(t) = 1 − e^{−3t}·Σ_{j<45}
    // (3t)^j/j!, increasing, so no overshoot and the peak is the limit (it printed an
    // overshoot of 2.15e-12 % at "39 s", the rounding of the 45-state propagation). The rise
    // and settling times are the CDF's crossings, by bisection on that sum here.
    let n = 45;
    let binom = |k: u64| (0..k).fold(1.0, |c, i| c * (n - i) as f64 / (i + 1) as f64);
    let den: Vec<f64> = (0..=n).map(|k| binom(k) * 3f64.powi(k as i32)).collect();
    let g = tf(&[3f64.powi(n as i32)], &den);
    let i = default_info(&g);
    assert_eq!(i.overshoot(), Some(0.0), "{i:?}");
    assert_eq!(i.undershoot(), Some(0.0), "{i:?}");
    assert_eq!((i.peak(), i.peak_time()), (Some(1.0), None), "{i:?}");
    let y = |t: f64| {
        let x = 3.0 * t;
        let (mut term, mut sum) = (1.0, 1.0);
        for j in 1..n {
            term *= x / j as f64;
            sum += term;
        }
        1.0 - (-x).exp() * sum
    };
    let t10 = bisect(|t| y(t) - 0.1, 0.0, 60.0);
    let t90 = bisect(|t| y(t) - 0.9, 0.0, 60.0);
    let ts = bisect(|t| y(t) - 0.98, 0.0, 60.0);
    // The grid path's accuracy at this order (a 45-fold pole's realisation is ill-conditioned).
    assert!(
        rel(i.rise_time().unwrap(), t90 - t10) < 1e-6,
        "{i:?} vs {}",
        t90 - t10
    );
    assert!(rel(i.settling_time().unwrap(), ts) < 1e-6, "{i:?} vs {ts}");
}

/// A growing pair beside a very fast pole is unstable, whatever the spread:
/// F/((s + F)(s² − 2σs + 1)) = F/(s³ + (F − 2σ)s² + (1 − 2σF)s + F) has poles −F and
/// σ ± j√(1 − σ²). With σ = 1e-3 and F = 1e12 the eigenvalues of the realisation put the pair
/// on the stable side (their rounding, about 64·n·ε·F = 0.04, exceeds σ) and `step` said "not
/// settled within the simulated horizon" with a steady state of 1. The certified count of the
/// denominator decides such near-axis poles; the mirrored pair (σ = −1e-3) is not unstable.
#[test]
fn a_growing_pair_beside_a_fast_pole_is_unstable() {
    for f in [1e6, 1e10, 1e12, 1e13] {
        for sigma in [1e-3, -1e-3] {
            let g = tf(&[f], &[1.0, f - 2.0 * sigma, 1.0 - 2.0 * sigma * f, f]);
            let i = default_info(&g);
            let unstable = i.not_settled() == Some(NotSettled::Unstable);
            assert_eq!(unstable, sigma > 0.0, "F = {f:e}, σ = {sigma}: {i:?}");
            if unstable {
                assert_eq!(i.steady_state(), None, "F = {f:e}");
            }
        }
    }
}
