//! Stability margins (issue 9, sections 3 and 3b): published reference values, loops with
//! poles on the imaginary axis, high-order loops, and random loops whose poles and zeros
//! spread over 1e-4 … 1e4 rad/s against an independent refined dense search.

use ctrlkit::freq::{CROSSING_VERIFY_REL, margins};
use ctrlkit::{C64, Poly, Tf};
use proptest::prelude::*;

fn tf(n: &[f64], d: &[f64]) -> Tf {
    Tf::from_descending(n, d).unwrap()
}

fn at(l: &Tf, w: f64) -> C64 {
    l.eval(C64::new(0.0, w))
}

/// ln|p(jω)| and p(jω)/|p(jω)| for descending-or-ascending-agnostic coefficients `c`
/// (ascending here), every term c_k·(jω)^k formed as exp(ln|c_k| + k·ln ω − m) with m the
/// largest such exponent, so neither huge ω nor coefficients over the whole f64 range
/// overflow (relative error about m·ε ≤ 2e-13).
fn log_eval(c: &[f64], w: f64) -> (f64, C64) {
    let t: Vec<Option<f64>> = c
        .iter()
        .enumerate()
        .map(|(k, &a)| (a != 0.0).then(|| a.abs().ln() + k as f64 * w.ln()))
        .collect();
    let m = t.iter().flatten().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    let mut sum = C64::new(0.0, 0.0);
    for (k, (&a, tk)) in c.iter().zip(&t).enumerate() {
        if let Some(tk) = tk {
            let jk = [
                C64::new(1.0, 0.0),
                C64::new(0.0, 1.0),
                C64::new(-1.0, 0.0),
                C64::new(0.0, -1.0),
            ][k % 4];
            sum += jk * (a.signum() * (tk - m).exp());
        }
    }
    (m + sum.norm().ln(), sum / sum.norm())
}

/// ln|L(jω)| and L/|L|: from [`Tf::eval`] where that is finite and non-zero, else through
/// [`log_eval`] (its terms are not summed by Horner's scheme: less accurate under
/// cancellation, e.g. (s + 1)^60).
fn log_at(l: &Tf, w: f64) -> (f64, C64) {
    let v = at(l, w);
    if v.norm().is_normal() {
        return (v.norm().ln(), v / v.norm());
    }
    let (ln, un) = log_eval(l.num().coeffs(), w);
    let (ld, ud) = log_eval(l.den().coeffs(), w);
    (ln - ld, un / ud)
}

/// Every reported crossing is a true one: |L| = 1 at the gain crossover, Im L = 0 with
/// Re L < 0 at the phase crossover, to 1e-9 relative (evaluated in logs, [`log_at`]).
fn assert_verified(l: &Tf, m: &ctrlkit::freq::Margins) {
    if let Some(w) = m.gain_crossover {
        let (lm, _) = log_at(l, w);
        assert!(lm.abs() <= 2.0 * CROSSING_VERIFY_REL, "ln|L({w})| = {lm}");
    }
    if let Some(w) = m.phase_crossover {
        let (_, u) = log_at(l, w);
        assert!(
            u.re < 0.0 && u.im.abs() <= 2.0 * CROSSING_VERIFY_REL,
            "L({w})/|L| = {u}"
        );
    }
}

/// python-control's margin_test.py, sys4 = 8.75(4s² + 0.4s + 1)/((100s + 1)(s² + 0.22s + 1))
/// · 1/(s²/10² + 2·0.04·s/10 + 1): gm = 2.2716 at 10.0053 rad/s, pm = 97.5941° at 0.0850.
#[test]
fn python_control_margin_test_sys4() {
    let n = Poly::from_descending(&[35.0, 3.5, 8.75]).unwrap();
    let d = &(&Poly::from_descending(&[100.0, 1.0]).unwrap()
        * &Poly::from_descending(&[1.0, 0.22, 1.0]).unwrap())
        * &Poly::from_descending(&[0.01, 0.008, 1.0]).unwrap();
    let l = Tf::new(n, d).unwrap();
    let m = margins(&l).unwrap();
    assert!(
        (10f64.powf(m.gain_margin_db / 20.0) - 2.2716).abs() < 1e-3,
        "{m:?}"
    );
    assert!((m.phase_crossover.unwrap() - 10.0053).abs() < 1e-3);
    assert!((m.phase_margin - 97.5941).abs() < 1e-3, "{m:?}");
    assert!((m.gain_crossover.unwrap() - 0.0850).abs() < 1e-3);
    assert_verified(&l, &m);
}

/// python-control's sys2 = 1/(s³ + 2s² + 3s + 4): phase crossover at √3 with L = −1/2.
#[test]
fn python_control_margin_test_sys2() {
    let l = tf(&[1.0], &[1.0, 2.0, 3.0, 4.0]);
    let m = margins(&l).unwrap();
    assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-12);
    assert!((m.gain_margin_db - 20.0 * 2f64.log10()).abs() < 1e-9);
}

/// Issue 9: `bode --num 1 --den "1 0 1" --json` failed with NaN. L = 1/(s² + 1) is real
/// everywhere; |L| = 1 at ω = √2 where L = −1: PM = 0°, GM = 0 dB. The pole at ω = 1 is a
/// singularity, not a crossing.
#[test]
fn poles_on_the_imaginary_axis_have_margins() {
    let l = tf(&[1.0], &[1.0, 0.0, 1.0]);
    let m = margins(&l).unwrap();
    assert!((m.gain_crossover.unwrap() - 2f64.sqrt()).abs() < 1e-12);
    assert!(m.phase_margin.abs() < 1e-9);
    assert!(m.gain_margin_db.abs() < 1e-9);
    // Undamped loop K/(s(a·s² + b)) with tiny coefficients: L = −jK/(ω(b − aω²)) is imaginary: no
    // phase crossover (the root of the phase polynomial at √(b/a) is the pole). |L| = 1 at
    // three frequencies: ω³a − ωb = ±K; PM = −90° above the resonance.
    let (k, a, b) = (2.134e-3, 2.850e-7, 1.091e-2);
    let l = tf(&[k], &[a, 0.0, b, 0.0]);
    let m = margins(&l).unwrap();
    assert_eq!(m.phase_crossover, None);
    assert_eq!(m.gain_margin_db, f64::INFINITY);
    assert!((m.phase_margin + 90.0).abs() < 1e-6, "{m:?}");
    let w = m.gain_crossover.unwrap();
    assert!((a * w.powi(3) - b * w - k).abs() <= 1e-9 * k, "{w}");
    assert_verified(&l, &m);
}

/// Issue 9: a degree-60 denominator reported PM −70° where |L| ≈ −98 dB. L = 1e20/(s+1)^60:
/// |L| = 1 at ω = √(10^(2/3) − 1), PM = 180° − 60·atan ω wrapped.
#[test]
fn degree_60_loop_reports_true_crossings() {
    let l = Tf::new(
        Poly::constant(1e20),
        Poly::from_real_roots(&[-1.0; 60], 1.0),
    )
    .unwrap();
    let m = margins(&l).unwrap();
    let w = (10f64.powf(2.0 / 3.0) - 1.0).sqrt();
    assert!((m.gain_crossover.unwrap() / w - 1.0).abs() < 1e-6);
    let mut pm = 180.0 - 60.0 * w.atan().to_degrees();
    while pm <= -180.0 {
        pm += 360.0;
    }
    assert!(
        (m.phase_margin - pm).abs() < 1e-4,
        "{} vs {pm}",
        m.phase_margin
    );
    assert_verified(&l, &m);
}

/// The reference search's grid: 400 points a decade over [1e-10, 1e26] rad/s. The random loops
/// below (gain 1e±4, corners in 1e-4 … 1e4, at most two zeros, relative degree ≥ 1) cross
/// |L| = 1 below that top: the worst is 1e4·(ω/1e-4)²·(1e4/ω)³ = 1e24/ω, which is 1 at
/// 1e24 rad/s. (A [1e-7, 1e7] grid missed a real crossing at 2.6e7 rad/s, whose PM of 0.01°
/// the tool reports correctly; see margins.proptest-regressions.)
fn dense_grid() -> Vec<f64> {
    let n = 400 * 36;
    (0..=n)
        .map(|i| 10f64.powf(-10.0 + 36.0 * i as f64 / n as f64))
        .collect()
}

/// Independent reference: crossings of |L| = 1 found on a dense log grid (400 points per
/// decade over 1e-7 … 1e7) of the unscaled response, refined by bisection.
fn dense_gain_crossings(l: &Tf) -> Vec<f64> {
    let f = |w: f64| at(l, w).norm().ln();
    let ws = dense_grid();
    let mut out = Vec::new();
    for p in ws.windows(2) {
        let (mut a, mut b) = (p[0], p[1]);
        let fa = f(a);
        if (fa > 0.0) == (f(b) > 0.0) {
            continue;
        }
        for _ in 0..100 {
            let m = (a * b).sqrt();
            if (f(m) > 0.0) == (fa > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
        out.push(a);
    }
    out
}

/// The same for the phase crossings: sign changes of Im L with Re L < 0; their GM in dB.
fn dense_gain_margins(l: &Tf) -> Vec<f64> {
    let f = |w: f64| at(l, w).im;
    let ws = dense_grid();
    let mut out = Vec::new();
    for p in ws.windows(2) {
        let (mut a, mut b) = (p[0], p[1]);
        let fa = f(a);
        if (fa > 0.0) == (f(b) > 0.0) {
            continue;
        }
        for _ in 0..100 {
            let m = (a * b).sqrt();
            if (f(m) > 0.0) == (fa > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
        let v = at(l, a);
        if v.re < 0.0 {
            out.push(-20.0 * v.norm().log10());
        }
    }
    out
}

fn log_uniform() -> impl Strategy<Value = f64> {
    (-4.0..4.0f64).prop_map(|e| 10f64.powf(e))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Loops with real poles and zeros spread over 1e-4 … 1e4 rad/s and a gain over 1e±4:
    /// the reported phase margin is the smallest in magnitude over all the dense search's crossings, at
    /// a verified crossing; no dense crossing is missing from the exact count.
    #[test]
    fn margins_match_a_dense_search(
        zeros in prop::collection::vec(log_uniform(), 0..3),
        poles in prop::collection::vec(log_uniform(), 1..6),
        integrators in 0usize..2,
        gain_exp in -4.0..4.0f64,
    ) {
        prop_assume!(zeros.len() < poles.len() + integrators);
        let k = 10f64.powf(gain_exp);
        // Bode form: k·Π(1 + s/z)/(s^i·Π(1 + s/p)).
        let mut n = Poly::constant(k);
        for z in &zeros {
            n = &n * &Poly::from_ascending(vec![1.0, 1.0 / z]).unwrap();
        }
        let mut d = Poly::monomial(1.0, integrators);
        for p in &poles {
            d = &d * &Poly::from_ascending(vec![1.0, 1.0 / p]).unwrap();
        }
        let l = Tf::new(n, d).unwrap();
        let m = margins(&l).unwrap();
        assert_verified(&l, &m);
        let dense = dense_gain_crossings(&l);
        // Every dense crossing's PM ≥ the reported PM, and one of them is the reported one.
        let pm_of = |w: f64| {
            let mut pm = 180.0 + at(&l, w).arg().to_degrees();
            while pm > 180.0 { pm -= 360.0; }
            while pm <= -180.0 { pm += 360.0; }
            pm
        };
        if dense.is_empty() {
            prop_assert!(m.gain_crossover.is_some() || m.phase_margin == f64::INFINITY);
        } else {
            let best = dense
                .iter()
                .map(|&w| pm_of(w))
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                .unwrap();
            prop_assert!((m.phase_margin - best).abs() < 1e-5, "{} vs dense {best} ({dense:?})", m.phase_margin);
        }
        let gms = dense_gain_margins(&l);
        if let Some(best) = gms.iter().copied().min_by(|a, b| a.abs().total_cmp(&b.abs())) {
            prop_assert!((m.gain_margin_db - best).abs() < 1e-6, "GM {} vs dense {best} ({gms:?})", m.gain_margin_db);
        }
    }
}

/// Ill-conditioned counts fall back to the exact path: a gain polynomial with a double
/// root (|L| touches 1 without crossing: |N|² − |D|² = −(ω² − 3.75)² for
/// L = 2/(s² + s + 4.25)), and poles on the imaginary axis (|D(jω)|² has a double root
/// there, which the phase count must exclude).
#[test]
fn ill_conditioned_counts_fall_back_to_the_exact_path() {
    use ctrlkit::freq::{Count, margins_counted};
    use ctrlkit::poly::exact::{crossing_polys, float_crossing_counts};
    let tangent = tf(&[2.0], &[1.0, 1.0, 4.25]);
    assert_eq!(
        float_crossing_counts(tangent.num().coeffs(), tangent.den().coeffs()),
        None
    );
    let exact = crossing_polys(tangent.num().coeffs(), tangent.den().coeffs()).unwrap();
    assert_eq!(exact.counts().gain, Some(1));
    let (m, count) = margins_counted(&tangent).unwrap();
    assert_eq!(count, Count::Exact);
    assert!(
        (m.gain_crossover.unwrap() - 3.75f64.sqrt()).abs() < 1e-6,
        "{m:?}"
    );
    let axis = tf(&[2.134e-3], &[2.850e-7, 0.0, 1.091e-2, 0.0]);
    assert_eq!(
        float_crossing_counts(axis.num().coeffs(), axis.den().coeffs()),
        None
    );
    let (m, count) = margins_counted(&axis).unwrap();
    assert_eq!(count, Count::Exact);
    assert_eq!(m, margins(&axis).unwrap());
}

/// On a few thousand random well-conditioned loops (real poles and zeros and damped pairs
/// over 0.05 … 20 rad/s, an integrator or not, gains over 1e±2) the floating-point counts,
/// whenever they answer, equal the exact ones, and they answer on nearly all of them.
#[test]
fn fast_and_exact_counts_agree_on_well_conditioned_loops() {
    use ctrlkit::poly::exact::{crossing_polys, float_crossing_counts};
    use proptest::test_runner::{Config, TestRunner};
    use std::cell::Cell;
    let factor = (0.05..20.0f64, 0.3..1.5f64, any::<bool>()).prop_map(|(w, zeta, pair)| {
        if pair {
            // s²/w² + 2ζs/w + 1
            vec![1.0, 2.0 * zeta / w, 1.0 / (w * w)]
        } else {
            vec![1.0, 1.0 / w]
        }
    });
    let strategy = (
        prop::collection::vec(factor.clone(), 0..3),
        prop::collection::vec(factor, 1..5),
        0usize..2,
        -2.0..2.0f64,
    );
    let cases = 3000;
    let (decided, total) = (Cell::new(0usize), Cell::new(0usize));
    let mut runner = TestRunner::new(Config::with_cases(cases));
    runner
        .run(&strategy, |(zeros, poles, integrators, gain_exp)| {
            let mut n = Poly::constant(10f64.powf(gain_exp));
            for z in &zeros {
                n = &n * &Poly::from_ascending(z.clone()).unwrap();
            }
            let mut d = Poly::monomial(1.0, integrators);
            for p in &poles {
                d = &d * &Poly::from_ascending(p.clone()).unwrap();
            }
            total.set(total.get() + 1);
            if let Some(fast) = float_crossing_counts(n.coeffs(), d.coeffs()) {
                decided.set(decided.get() + 1);
                let exact = crossing_polys(n.coeffs(), d.coeffs()).unwrap().counts();
                prop_assert_eq!(fast, exact, "N {:?} D {:?}", n, d);
            }
            Ok(())
        })
        .unwrap();
    assert_eq!(total.get(), cases as usize);
    assert!(
        decided.get() * 100 >= total.get() * 95,
        "decided {} of {}",
        decided.get(),
        total.get()
    );
}

/// Extreme coefficient scales (issue 9): the crossings lie where no single frequency scaling
/// makes every coefficient O(1), or the squares of the coefficients leave the f64 range; the
/// margins are still found and verified. Closed forms:
/// - 1/(1e-300·s² + s): |L|² = 1/(ω²(1 + 1e-600·ω²)) = 1 at ω = 1 (to 1e-600), PM = 90° −
///   atan(1e-300) = 90°, no phase crossover.
/// - 1e200/(s + 1)²: 1 + ω² = 1e100, ω_c = 1e100 (to 1e-200); PM = 180° − 2·atan ω_c =
///   2·atan(1/ω_c) = 2e-100 rad (kept to full relative accuracy, not cancelled to 0), delay
///   margin 2e-200 s; the phase never reaches −180°.
/// - 1e300/(s + 1e-300): ω_c² + 1e-600 = 1e600, ω_c = 1e300, PM = 90°, delay margin
///   (π/2)·1e-300 s.
#[test]
fn extreme_scales_have_margins() {
    let l = tf(&[1.0], &[1e-300, 1.0, 0.0]);
    let m = margins(&l).unwrap();
    assert_verified(&l, &m);
    assert!((m.gain_crossover.unwrap() - 1.0).abs() < 1e-12);
    assert!((m.phase_margin - 90.0).abs() < 1e-12);
    assert_eq!(m.phase_crossover, None);

    let l = tf(&[1e200], &[1.0, 2.0, 1.0]);
    let m = margins(&l).unwrap();
    assert_verified(&l, &m);
    let wc = m.gain_crossover.unwrap();
    assert!((wc / 1e100 - 1.0).abs() < 1e-12, "{wc}");
    let pm = (2.0 / wc).to_degrees();
    assert!(
        (m.phase_margin / pm - 1.0).abs() < 1e-9,
        "{} vs {pm}",
        m.phase_margin
    );
    assert!((m.delay_margin / (2.0 / wc / wc) - 1.0).abs() < 1e-9);
    assert_eq!(m.phase_crossover, None);
    assert_eq!(m.gain_margin_db, f64::INFINITY);

    let l = tf(&[1e300], &[1.0, 1e-300]);
    let m = margins(&l).unwrap();
    assert_verified(&l, &m);
    let wc = m.gain_crossover.unwrap();
    assert!((wc / 1e300 - 1.0).abs() < 1e-12, "{wc}");
    assert!((m.phase_margin - 90.0).abs() < 1e-12);
    assert!((m.delay_margin / (std::f64::consts::FRAC_PI_2 / 1e300) - 1.0).abs() < 1e-12);

    // 1e305/(s + 1): ω_c = √(1e610 − 1) = 1e305 (the double-double reciprocal of ω formed on
    // its mantissa: Dekker's split of 1e305 itself overflows), PM = 180° − atan ω_c = 90°.
    let l = tf(&[1e305], &[1.0, 1.0]);
    let m = margins(&l).unwrap();
    assert_verified(&l, &m);
    assert!((m.gain_crossover.unwrap() / 1e305 - 1.0).abs() < 1e-12);
    assert!((m.phase_margin - 90.0).abs() < 1e-12);
}

/// A gain k over k = 1e-300 … 1e300 on L = k/(s(s + 1)(s + 2)): the phase crosses −180° at
/// ω = √2 where |L| = k/6 (GM = 20·log10(6/k) dB, 6000 dB apart at the ends); the gain
/// crossover solves ω²(1 + ω²)(4 + ω²) = k², i.e. ω ≈ k/2 for tiny k (PM → 90°) and
/// ω ≈ k^(1/3) for huge k (PM = 90° − atan ω − atan(ω/2) → −90° + 3/ω rad).
#[test]
fn loop_gains_over_the_whole_range_have_margins() {
    for e in [-300, -200, -100, -20, 0, 20, 100, 200, 300] {
        let k = 10f64.powi(e);
        let l = tf(&[k], &[1.0, 3.0, 2.0, 0.0]);
        let m = margins(&l).unwrap_or_else(|err| panic!("k = {k}: {err}"));
        assert_verified(&l, &m);
        assert!(
            (m.phase_crossover.unwrap() - 2f64.sqrt()).abs() < 1e-12,
            "k = {k}"
        );
        let gm = 20.0 * (6.0f64.log10() - e as f64);
        assert!(
            (m.gain_margin_db - gm).abs() < 1e-9 * gm.abs().max(1.0),
            "k = {k}"
        );
        let w = m.gain_crossover.unwrap();
        // The crossover equation, relative (the product in logs: no overflow).
        let lhs = 2.0 * w.ln() + (1.0 + w * w).ln() + (4.0 + w * w).ln();
        assert!(
            (lhs - 2.0 * k.ln()).abs() < 1e-9 * (2.0 * k.ln()).abs().max(1.0),
            "k = {k}"
        );
        let pm = 90.0 - w.atan().to_degrees() - (w / 2.0).atan().to_degrees();
        assert!(
            (m.phase_margin - pm).abs() < 1e-9,
            "k = {k}: {} vs {pm}",
            m.phase_margin
        );
    }
}

/// A crossing beyond the f64 range of ω: 1e300/(1e-300·s + 1) crosses |L| = 1 at ω ≈ 1e600
/// rad/s. Refused as an input naming the transfer function, never a margin of "none".
#[test]
fn crossing_beyond_the_f64_range_is_refused() {
    let l = tf(&[1e300], &[1e-300, 1.0]);
    let err = margins(&l).unwrap_err();
    assert!(matches!(err, ctrlkit::Error::Input(_)), "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("transfer function") && msg.contains("1e600"),
        "{msg}"
    );
    assert!(!msg.contains('\n'));
}
