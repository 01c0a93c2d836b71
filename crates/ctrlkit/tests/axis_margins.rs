//! Stability margins of loops with poles on the imaginary axis (issue 9): the frequency of an
//! axis pole is a singularity (|L| = ∞), not a crossing; the crossings either side of it are
//! found however close they lie, each verified, and none missed. Every reference is a closed
//! form written out here; python-control 0.10.2's `stability_margins(L, returnall=True)`
//! agrees where quoted.

use ctrlkit::freq::{CROSSING_VERIFY_REL, Count, margins, margins_counted};
use ctrlkit::poly::exact::crossing_polys;
use ctrlkit::{C64, Tf};

fn tf(n: &[f64], d: &[f64]) -> Tf {
    Tf::from_descending(n, d).unwrap()
}

fn at(l: &Tf, w: f64) -> C64 {
    l.eval(C64::new(0.0, w))
}

/// The three real roots of t³ + p·t + q = 0 (4p³ + 27q² < 0), by the trigonometric form
/// t_k = 2·√(−p/3)·cos(⅓·acos((3q/2p)·√(−3/p)) − 2πk/3), descending.
fn cubic_roots(p: f64, q: f64) -> [f64; 3] {
    let r = 2.0 * (-p / 3.0).sqrt();
    let phi = ((3.0 * q / (2.0 * p)) * (-3.0 / p).sqrt()).acos() / 3.0;
    let t = |k: f64| r * (phi - 2.0 * std::f64::consts::PI * k / 3.0).cos();
    let mut v = [t(0.0), t(1.0), t(2.0)];
    v.sort_by(|a, b| b.total_cmp(a));
    v
}

/// PM = 180° + ∠L(jω), wrapped into (−180°, 180°].
fn pm_at(l: &Tf, w: f64) -> f64 {
    let mut pm = 180.0 + at(l, w).arg().to_degrees();
    while pm > 180.0 {
        pm -= 360.0;
    }
    while pm <= -180.0 {
        pm += 360.0;
    }
    pm
}

/// The reported gain crossover is a true one: |L| = 1 to 1e-9 relative, or, beside an axis
/// pole where no float is that close, |L| − 1 changes sign between it and an adjacent float.
fn assert_gain_crossing(l: &Tf, w: f64) {
    let g = |w: f64| at(l, w).norm() - 1.0;
    let ok = g(w).abs() <= 2.0 * CROSSING_VERIFY_REL
        || [w.next_down(), w.next_up()]
            .iter()
            .any(|&u| (g(u) > 0.0) != (g(w) > 0.0));
    assert!(ok, "|L({w})| = {}", g(w) + 1.0);
}

/// A plant with an integrator and an undamped pair (a mass on an air spring without
/// damping), coefficients as a caller stores them: b0/(a3·s³ + a1·s), ω_p = √(a1/a3) =
/// 122.29 rad/s. L(jω) = −j·b0/(ω·(a1 − a3·ω²)) is imaginary: ∠L = −90° below ω_p, +90° above,
/// never −180° (python-control reports a phase crossover of GM 8e-14 at ω_p: the pole itself).
/// |L| = 1 where ω·|a1 − a3·ω²| = b0: the cubic a3·ω³ − a1·ω ∓ b0 = 0, i.e. ω³ − ω_p²·ω ∓ b0/a3,
/// one root above ω_p (−b0) and two below (+b0). python-control: 0.5008084, 122.0388267,
/// 122.5396351 rad/s (for the rounded 0.5008/(s·(s²/122.29² + 1))), PMs 90°, 90°, −90°.
#[test]
fn undamped_pair_with_an_integrator() {
    let (b0, a3, a1): (f64, f64, f64) = (
        3.031330554636656e-4,
        4.048079930134309e-8,
        6.053491048755411e-4,
    );
    let l = tf(&[b0], &[a3, 0.0, a1, 0.0]);
    let (m, count) = margins_counted(&l).unwrap();
    assert_eq!(count, Count::Exact);
    let c = crossing_polys(l.num().coeffs(), l.den().coeffs())
        .unwrap()
        .counts();
    assert_eq!((c.gain, c.phase), (Some(3), Some(0)));
    let p = -a1 / a3;
    let above = cubic_roots(p, -b0 / a3)[0];
    let below = cubic_roots(p, b0 / a3);
    assert!(above > (a1 / a3).sqrt() && below[0] < (a1 / a3).sqrt());
    assert!((below[1] - 0.5008).abs() < 1e-3 && (below[0] - 122.04).abs() < 1e-2);
    // The margin nearest instability: −90° (the tie with +90° goes to the negative one) at
    // the crossing above the pole.
    assert!((m.phase_margin + 90.0).abs() < 1e-9, "{m:?}");
    let w = m.gain_crossover.unwrap();
    assert!((w / above - 1.0).abs() < 1e-12, "{w} vs {above}");
    assert_gain_crossing(&l, w);
    assert_eq!((m.phase_crossover, m.gain_margin_db), (None, f64::INFINITY));
    assert_eq!(m.delay_margin, 0.0);
}

/// The same plant at a tiny gain K: the two crossings beside the pole close in on it,
/// ω = ω_p·(1 ± u) with (1 ± u)·u·(2 ± u) = K/(a1·ω_p) (from a3·ω³ − a1·ω = ±K with
/// ω_p² = a1/a3), solved here by fixed-point iteration. At u ≈ 1e-8 |L| changes by 1e-8 from
/// one float to the next: the crossing is reported to one ulp. Reported: the one above the
/// pole (PM −90°), within about 2 ulps of the closed form (5e-16 relative).
#[test]
fn crossings_a_few_ulps_wide_beside_the_pole() {
    let (a3, a1): (f64, f64) = (4.048079930134309e-8, 6.053491048755411e-4);
    let wp = (a1 / a3).sqrt();
    for rel in [1e-3, 1e-6, 1e-8, 1e-10, 1e-13] {
        let k = 2.0 * rel * a1 * wp;
        let l = tf(&[k], &[a3, 0.0, a1, 0.0]);
        let m = margins(&l).unwrap();
        let c = k / (a1 * wp);
        let mut u = c / 2.0;
        for _ in 0..60 {
            u = c / ((1.0 + u) * (2.0 + u));
        }
        let above = wp * (1.0 + u);
        let w = m.gain_crossover.unwrap();
        assert!((w / above - 1.0).abs() < 5e-16, "rel {rel}: {w} vs {above}");
        assert!((m.phase_margin + 90.0).abs() < 1e-6, "rel {rel}: {m:?}");
        assert_gain_crossing(&l, w);
        assert_eq!(m.phase_crossover, None);
    }
    // At u = 1e-17, a tenth of an ulp, the two crossings and the pole share one float: the
    // three crossings cannot all be found, and the loop is refused as an input f64 cannot
    // answer (exit 2 in the CLI), naming the pole, not guessed.
    let k = 2.0 * 1e-17 * a1 * wp;
    let l = tf(&[k], &[a3, 0.0, a1, 0.0]);
    let err = margins(&l).unwrap_err();
    assert!(matches!(err, ctrlkit::Error::Input(_)), "{err}");
    assert!(err.to_string().contains("the pole at ω = 1.22"), "{err}");
}

/// python-control: (s + 1)/(s³ + 4s) has gain crossings 0.26305589, 1.68435096, 2.25693674
/// rad/s with PMs 104.738°, 149.302°, −23.897° and no phase crossover. By hand: L(jω) =
/// (ω − j)/(ω·(4 − ω²)) never real (Im = −1/(ω·(4 − ω²))); |L| = 1 where 1 + x = x·(4 − x)²,
/// x = ω²: x³ − 8x² + 15x − 1 = 0, i.e. with x = t + 8/3: t³ − (19/3)·t + 29/27 = 0. The
/// nearest instability is the crossing above ω = 2, PM = 180° + (atan ω − 90° − 180°).
#[test]
fn integrator_zero_and_undamped_pair() {
    let l = tf(&[1.0, 1.0], &[1.0, 0.0, 4.0, 0.0]);
    let m = margins(&l).unwrap();
    // x³ + b·x² + c·x + d with b = −8, c = 15, d = −1: x = t − b/3,
    // p = c − b²/3, q = 2b³/27 − b·c/3 + d.
    let (b, c, d) = (-8.0, 15.0, -1.0);
    let (p, q) = (c - b * b / 3.0, 2.0 * b * b * b / 27.0 - b * c / 3.0 + d);
    let xs = cubic_roots(p, q).map(|t| t - b / 3.0);
    let ws = xs.map(f64::sqrt);
    for (w, want) in ws.iter().zip([2.25693674, 1.68435096, 0.26305589]) {
        assert!((w - want).abs() < 1e-7, "{ws:?}");
    }
    let w = m.gain_crossover.unwrap();
    assert!((w / ws[0] - 1.0).abs() < 1e-12, "{w} vs {}", ws[0]);
    let pm = w.atan().to_degrees() - 90.0;
    assert!((m.phase_margin - pm).abs() < 1e-9, "{m:?}");
    assert!((pm + 23.897_099_24).abs() < 1e-6);
    assert!((pm_at(&l, w) - pm).abs() < 1e-9);
    assert_eq!((m.phase_crossover, m.gain_margin_db), (None, f64::INFINITY));
}

/// A double pair on the axis, L = 1/(s² + 1)²: real and ≥ 0 at every ω, so never on the
/// negative real axis (GM = ∞, as python-control); |L| = 1 where (1 − ω²)² = 1, ω = √2, with
/// L = +1: PM = ±180°, reported +180° (wrapped into (−180°, 180°]; python-control, which
/// unwraps the phase to −360°, says −180°).
#[test]
fn double_pair_on_the_axis() {
    let l = tf(&[1.0], &[1.0, 0.0, 2.0, 0.0, 1.0]);
    let m = margins(&l).unwrap();
    assert!(
        (m.gain_crossover.unwrap() - 2f64.sqrt()).abs() < 1e-12,
        "{m:?}"
    );
    assert!((m.phase_margin - 180.0).abs() < 1e-9, "{m:?}");
    assert_eq!((m.phase_crossover, m.gain_margin_db), (None, f64::INFINITY));
}

/// A PID with its filter on the undamped plant, multiplied out in floating point: the
/// product's denominator s²·(a3·s² + a1)·(Tf·s + 1) is rounded, so its pair lies a rounding
/// off the axis and the exact phase polynomial has a root beside ω_p that the pole's own
/// (the phase turns through 180° within ulps there, |L| ~ 1e16). It is not a crossing: with
/// positive gains Re C(jω) = Kp + Kd·Tf·ω²/(1 + Tf²ω²) > 0 and the plant is imaginary, so
/// Im L ≠ 0 at every other ω: no phase crossover. The reported PM is 180° + ∠C(jω) ∓ 90°
/// at a verified gain crossover.
#[test]
fn rounded_product_with_a_near_axis_pair() {
    let (b0, a3, a1): (f64, f64, f64) = (
        3.031330554636656e-4,
        4.048079930134309e-8,
        6.053491048755411e-4,
    );
    let plant = tf(&[b0], &[a3, 0.0, a1, 0.0]);
    for (kp, ki, kd, tff) in [
        (
            3.99394981157441,
            0.1597579924629764,
            0.00399394981157441,
            1e-4,
        ),
        (1e-6, 1e-7, 1e-9, 1e-4),
        (40.0, 2.0, 0.04, 1e-3),
    ] {
        let c = ctrlkit::control::Pid {
            kp,
            ki,
            kd,
            tf: tff,
        }
        .tf()
        .unwrap();
        let l = c.series(&plant).unwrap();
        let m = margins(&l).unwrap();
        assert_eq!(m.phase_crossover, None, "{kp}: {m:?}");
        assert_eq!(m.gain_margin_db, f64::INFINITY);
        let w = m.gain_crossover.unwrap();
        assert_gain_crossing(&l, w);
        let cw = c.eval(C64::new(0.0, w)).arg().to_degrees();
        let side = if w < (a1 / a3).sqrt() { -90.0 } else { 90.0 };
        let mut pm = 180.0 + cw + side;
        while pm > 180.0 {
            pm -= 360.0;
        }
        assert!((m.phase_margin - pm).abs() < 1e-6, "{kp}: {m:?} vs {pm}");
    }
}

/// Exact counting at dyadic points: roots of p = (x − 1)(x − 2)(x − 3) inside windows,
/// shared roots with q, and an end of a window that is itself a root.
#[test]
fn windows_of_the_exact_count() {
    use ctrlkit::poly::exact::{distinct_positive_not_in_outside, from_f64};
    let p = from_f64(&[-6.0, 11.0, -6.0, 1.0]).unwrap();
    let one = from_f64(&[1.0]).unwrap();
    assert_eq!(distinct_positive_not_in_outside(&p, &one, &[]), 3);
    assert_eq!(distinct_positive_not_in_outside(&p, &one, &[(1.9, 2.1)]), 2);
    // Overlapping windows are merged: 1 and 2 excluded once each.
    assert_eq!(
        distinct_positive_not_in_outside(&p, &one, &[(0.5, 1.5), (1.4, 2.5), (1.45, 1.6)]),
        1
    );
    // A window ending on a root holds it.
    assert_eq!(distinct_positive_not_in_outside(&p, &one, &[(2.5, 3.0)]), 2);
    // q = x − 3 shares the root 3; a window around it removes nothing more.
    let q = from_f64(&[-3.0, 1.0]).unwrap();
    assert_eq!(distinct_positive_not_in_outside(&p, &q, &[]), 2);
    assert_eq!(distinct_positive_not_in_outside(&p, &q, &[(2.9, 3.1)]), 2);
    // Exactness: x − 0.1 (the f64 nearest 0.1) vanishes at that f64 and no other.
    let r = from_f64(&[-0.1, 1.0]).unwrap();
    let x = 0.1f64;
    assert_eq!(
        distinct_positive_not_in_outside(&r, &one, &[(x.next_up(), 1.0)]),
        1
    );
    assert_eq!(
        distinct_positive_not_in_outside(&r, &one, &[(x.next_down(), x.next_up())]),
        0
    );
}

/// The real root of x³ + a·x² + b·x + c = 0 with one real root (Cardano).
fn cubic_one_real_root(a: f64, b: f64, c: f64) -> f64 {
    let p = b - a * a / 3.0;
    let q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
    let disc = (q / 2.0).powi(2) + (p / 3.0).powi(3);
    assert!(disc > 0.0);
    (-q / 2.0 + disc.sqrt()).cbrt() + (-q / 2.0 - disc.sqrt()).cbrt() - a / 3.0
}

/// A notch: L = (s² + 4)/(s·(s² + s + 4)), a zero pair on the axis at ±2j where |L| = 0 and
/// the phase jumps by 180°. L(jω) = (4 − ω²)/(−ω² + jω(4 − ω²)), so Im L = −ω(4 − ω²)²/|·|²
/// ≤ 0 vanishes only at the notch (no phase crossover: ∠L reaches −180° only where |L| = 0,
/// GM = ∞). |L|² = (4 − ω²)²/(ω²((4 − ω²)² + ω²)) = 1 ⇔ (4 − x)²(1 − x) = x² (x = ω² < 1)
/// ⇔ x³ − 8x² + 24x − 16 = 0, one real root; there PM = atan((4 − ω²)/ω).
/// python-control 0.10.2: pm 72.80661592° at 0.9553125 rad/s, no gm.
#[test]
fn notch_on_the_axis_is_no_crossing() {
    let l = tf(&[1.0, 0.0, 4.0], &[1.0, 1.0, 4.0, 0.0]);
    let x = cubic_one_real_root(-8.0, 24.0, -16.0);
    let w = x.sqrt();
    let (m, count) = margins_counted(&l).unwrap();
    assert_eq!(count, Count::Exact);
    assert_eq!(m.phase_crossover, None);
    assert_eq!(m.gain_margin_db, f64::INFINITY);
    let wc = m.gain_crossover.unwrap();
    assert!((wc - w).abs() <= 1e-12 * w, "{wc} vs {w}");
    assert_gain_crossing(&l, wc);
    let pm = ((4.0 - x) / w).atan().to_degrees();
    assert!(
        (m.phase_margin - pm).abs() < 1e-9,
        "{} vs {pm}",
        m.phase_margin
    );
    assert!((m.phase_margin - 72.80661592).abs() < 1e-7);
    assert!((pm_at(&l, wc) - m.phase_margin).abs() < 1e-9);
    assert!((m.delay_margin - pm.to_radians() / w).abs() < 1e-12);
}

/// The notch with a gain: L = k·(s² + 4)/(s·(s² + s + 4)). |L| = 1 ⇔ k²(4 − x)² =
/// x(4 − x)² + x² ⇔ x³ − (7 + k²)·x² + (16 + 8k²)·x − 16k² = 0 (x = ω²), one real root for
/// each k below (x < 4, so PM = atan((4 − x)/ω)); no phase crossover away from the notch.
/// python-control 0.10.2: k = 3: pm 34.24842196° at 1.68834648; k = 0.5: 82.47844367° at
/// 0.49569784; k = 2: 48.90586491° at 1.50726136.
#[test]
fn notch_with_gain_has_one_crossing_below_the_notch() {
    for (k, pc_pm) in [(3.0, 34.24842196), (0.5, 82.47844367), (2.0, 48.90586491)] {
        let l = tf(&[k, 0.0, 4.0 * k], &[1.0, 1.0, 4.0, 0.0]);
        let x = cubic_one_real_root(-(7.0 + k * k), 16.0 + 8.0 * k * k, -16.0 * k * k);
        let w = x.sqrt();
        let m = margins(&l).unwrap();
        let wc = m.gain_crossover.unwrap();
        assert!((wc - w).abs() < 1e-12 * w, "k = {k}: {wc} vs {w}");
        assert_gain_crossing(&l, wc);
        let pm = ((4.0 - x) / w).atan().to_degrees();
        assert!((m.phase_margin - pm).abs() < 1e-9, "k = {k}");
        assert!((m.phase_margin - pc_pm).abs() < 1e-7, "k = {k}");
        assert_eq!(m.phase_crossover, None);
        assert_eq!(m.gain_margin_db, f64::INFINITY);
    }
}

/// A notch under a gain k: beside the zero at ω0 the crossings lie at |ω0² − ω²| ≈ c/k
/// (c = 4 above: 4 − x = x/√(k² − x)). For k = 1e10 that is 4e-10, resolvable: PM =
/// atan((4 − x)/ω) ≈ 2/k rad = 1.1459156e-8°, delay margin PM/ω ≈ 1e-10 s. For k = 1e300
/// the crossings lie within 1e-300 of the zero, inside one float spacing: refused (exit 2),
/// never a phase margin read off the float beside the zero (which would be 2.5e-14°, not
/// 1.1e-298°) — whether the zero is exactly a float (ω0 = 2) or not (ω0 = √2).
#[test]
fn notch_under_huge_gain_is_resolved_or_refused() {
    let k = 1e10;
    let l = tf(&[k, 0.0, 4.0 * k], &[1.0, 1.0, 4.0, 0.0]);
    let m = margins(&l).unwrap();
    let wc = m.gain_crossover.unwrap();
    assert_gain_crossing(&l, wc);
    // 4 − ω² as (2 − ω)(2 + ω): 2 − ω exact (Sterbenz), no cancellation.
    let (x, gap) = (wc * wc, (2.0 - wc) * (2.0 + wc));
    // The crossing to one float spacing of ω = 2 (|L| changes by 5e-7 relative from one
    // float to the next there: verified by the sign change, assert_gain_crossing).
    let exact_gap = x / (k * k - x).sqrt();
    assert!(
        (gap - exact_gap).abs() <= 4.0 * 2.0 * f64::EPSILON,
        "{wc:e} {gap:e} {exact_gap:e}"
    );
    // The margin of the crossing itself, not of the float that holds it (the margin changes
    // by 2.2e-6 relative from one float to the next there): 4 − x = x/√(k² − x) by
    // fixed-point iteration, the gap computed from x directly (no cancellation), PM =
    // atan(gap/ω).
    let mut x = 4.0;
    for _ in 0..50 {
        x = 4.0 - x / (k * k - x).sqrt();
    }
    let exact_gap = x / (k * k - x).sqrt();
    let pm = (exact_gap / (4.0 - exact_gap).sqrt()).atan().to_degrees();
    assert!(
        (m.phase_margin / pm - 1.0).abs() < 1e-9,
        "{} vs {pm}",
        m.phase_margin
    );
    // Read at the float (0.04 of a spacing from the crossing) it would be 8.3e-8 off.
    let at_float = (gap / wc).atan().to_degrees();
    assert!((at_float / pm - 1.0).abs() > 1e-8, "{at_float} vs {pm}");
    // … about 2/k rad.
    assert!((pm / (2.0 / k).to_degrees() - 1.0).abs() < 1e-5);
    for num in [[1e300, 0.0, 4e300], [1e300, 0.0, 2e300]] {
        let l = tf(&num, &[1.0, 1.0, 4.0, 0.0]);
        let err = margins(&l).unwrap_err();
        assert!(matches!(err, ctrlkit::Error::Input(_)), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains("transfer function") && msg.contains("zero at ω"),
            "{msg}"
        );
    }
}

/// Beside a pole on (or within rounding of) the axis under a tiny gain the crossings close in
/// on the pole: for L = K/(s² + 1), |L| = 1 where |1 − ω²| = K, ω = √(1 ± K) ≈ 1 ± K/2. With
/// K ≤ 1e-17 they lie within one float spacing of ω = 1 (2.2e-16 above, 1.1e-16 below): the
/// float beside them is the pole itself, and the loop is refused as one f64 cannot answer
/// (an input error, exit 2 in the CLI), never a margin read off that float (it was a gain
/// margin of 5693 dB for K = 1e-300). A pole 1e-20 off the axis (s² + 1e-20·s + 1) with
/// K = 1e-20 has its peak |L| = K/1e-20 = 1 at the pole: two crossings 5e-41 apart, refused
/// too ("two lie within one"). With K = 1e-15 the crossings lie 2.25 spacings above 1, but
/// the phase turns by 1e-20/δ there: PM 6.45e-4° at one float, 4.30e-4° at the next
/// (5.73e-4° at the crossing), refused rather than read at either.
#[test]
fn crossings_within_a_float_spacing_of_a_pole_are_refused() {
    let refused = |n: f64, d: &[f64], says: &str| {
        let err = margins(&tf(&[n], d)).unwrap_err();
        assert!(matches!(err, ctrlkit::Error::Input(_)), "{n:e}: {err}");
        let msg = err.to_string();
        assert!(msg.contains(says) && !msg.contains('\n'), "{n:e}: {msg}");
    };
    for k in [1e-300, 1e-20, 1e-17] {
        refused(
            k,
            &[1.0, 0.0, 1.0],
            "within one float spacing of the pole at ω = 1e0",
        );
    }
    refused(
        1e-20,
        &[1.0, 1e-20, 1.0],
        "two lie within one of the pole at ω = 1e0",
    );
    refused(1e-15, &[1.0, 1e-20, 1.0], "the phase margin changes from");
}

/// L = K/(s² + 1) is real at every ω: it meets −1 exactly where it crosses |L| = 1 with
/// L < 0 (ω = √(1 + K)), so GM = 0 dB and PM = 0° there however closely a float holds the
/// crossing. K = 1e-15: ω = 1 + 5e-16, 2.25 float spacings above the pole; the float there
/// has |L| = 1.126 (1.03 dB), which the gain margin used to be read from (−1.03 dB).
#[test]
fn a_real_locus_beside_a_pole_meets_minus_one_exactly() {
    for k in [1e-15, 1e-12, 1.0] {
        let m = margins(&tf(&[k], &[1.0, 0.0, 1.0])).unwrap();
        let w = (1.0 + k).sqrt();
        let wc = m.gain_crossover.unwrap();
        assert!(
            (wc - w).abs() <= 2.0 * f64::EPSILON * w,
            "{k:e}: {wc:e} vs {w:e}"
        );
        assert_eq!(m.phase_crossover, Some(wc), "{k:e}");
        assert_eq!(m.gain_margin_db, 0.0, "{k:e}");
        assert_eq!(m.phase_margin, 0.0, "{k:e}");
        assert_eq!(m.delay_margin, 0.0, "{k:e}");
    }
}
