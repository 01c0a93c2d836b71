//! Hurwitz, Routh and steady-state error against textbook cases written out by hand, and
//! the Routh verdict against the roots (property test).

use ctrlkit::stability::{RouthSpecial, Verdict, analyze, routh, steady_state};
use ctrlkit::{C64, Poly, Tf};
use proptest::prelude::*;

fn poly(desc: &[f64]) -> Poly {
    Poly::from_descending(desc).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

fn assert_rows(got: &[Vec<f64>], want: &[&[f64]]) {
    assert_eq!(got.len(), want.len(), "number of rows");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        for (j, &x) in w.iter().enumerate() {
            assert!(close(g[j], x), "row {i} col {j}: got {} want {x}", g[j]);
        }
        for &rest in &g[w.len()..] {
            assert_eq!(rest, 0.0, "row {i} padding");
        }
    }
}

#[test]
fn cubic_stable() {
    // s³ + 2s² + 3s + 4: a2·a1 − a3·a0 = 6 − 4 = 2 > 0.
    let p = poly(&[1.0, 2.0, 3.0, 4.0]);
    let s = analyze(&p).unwrap();
    assert_eq!(
        s.normalization.exponent, 0,
        "O(1) coefficients are not rescaled"
    );
    // Hurwitz matrix [[a2, a0, 0], [a3, a1, 0], [0, a2, a0]] = [[2,4,0],[1,3,0],[0,2,4]]
    assert_eq!(
        s.hurwitz_matrix,
        vec![
            vec![2.0, 4.0, 0.0],
            vec![1.0, 3.0, 0.0],
            vec![0.0, 2.0, 4.0]
        ]
    );
    // Δ1 = 2, Δ2 = 2·3 − 4·1 = 2, Δ3 = 4·Δ2 = 8
    assert!(close(s.minors[0], 2.0) && close(s.minors[1], 2.0) && close(s.minors[2], 8.0));
    // Routh: s³: 1 3 | s²: 2 4 | s¹: (2·3 − 1·4)/2 = 1 | s⁰: 4
    assert_rows(&s.routh.rows, &[&[1.0, 3.0], &[2.0, 4.0], &[1.0], &[4.0]]);
    assert_eq!(s.verdict, Verdict::Stable);
    assert_eq!((s.rhp_roots, s.imag_roots), (Some(0), Some(0)));
    assert!(s.routh.specials.is_empty());
}

#[test]
fn zero_in_first_column_two_rhp_roots() {
    // s⁵ + 2s⁴ + 2s³ + 4s² + 11s + 10
    // s⁵: 1 2 11 | s⁴: 2 4 10 | s³: (2·2 − 1·4)/2 = 0 → ε, (2·11 − 1·10)/2 = 6
    // s²: (ε·4 − 2·6)/ε = 4 − 12/ε, 10 | s¹: 6 − 10ε/(4 − 12/ε) | s⁰: 10
    // First column 1, 2, ε, 4 − 12/ε < 0, ≈6, 10: two sign changes.
    let p = poly(&[1.0, 2.0, 2.0, 4.0, 11.0, 10.0]);
    let s = analyze(&p).unwrap();
    let eps = match s.routh.specials.as_slice() {
        [RouthSpecial::Epsilon { power: 3, epsilon }] => *epsilon,
        other => panic!("expected one ε at s³, got {other:?}"),
    };
    assert!(eps > 0.0 && eps < 1e-6);
    let r2 = 4.0 - 12.0 / eps;
    let r1 = 6.0 - 10.0 * eps / r2;
    let rows = &s.routh.rows;
    assert_rows(&rows[..2], &[&[1.0, 2.0, 11.0], &[2.0, 4.0, 10.0]]);
    assert_eq!(rows[2][0], eps);
    assert!(close(rows[2][1], 6.0));
    assert!((rows[3][0] - r2).abs() <= 1e-9 * r2.abs() && close(rows[3][1], 10.0));
    assert!((rows[4][0] - r1).abs() <= 1e-9);
    assert!(close(rows[5][0], 10.0));
    assert_eq!(s.rhp_roots, Some(2));
    assert_eq!(s.verdict, Verdict::Unstable);
    // Δ2 = a4·a3 − a5·a2 = 2·2 − 1·4 = 0: the minors alone cannot decide; the reason says so.
    assert!(s.reason().to_string().contains("Δ2 ≈ 0"), "{}", s.reason());
    // The roots agree: two in the right half-plane.
    let rhp = p.roots().unwrap().iter().filter(|z| z.re > 0.0).count();
    assert_eq!(rhp, 2);
}

#[test]
fn zero_row_auxiliary_polynomial() {
    // s⁶ + 2s⁵ + 8s⁴ + 12s³ + 20s² + 16s + 16
    // s⁶: 1 8 20 16 | s⁵: 2 12 16 | s⁴: (2·8 − 12)/2 = 2, (2·20 − 16)/2 = 12, 16
    // s³: (2·12 − 2·12)/2 = 0, (2·16 − 2·16)/2 = 0 → zero row; A(s) = 2s⁴ + 12s² + 16,
    //     A'(s) = 8s³ + 24s → s³: 8 24
    // s²: (8·12 − 2·24)/8 = 6, 16 | s¹: (6·24 − 8·16)/6 = 8/3 | s⁰: 16
    let p = poly(&[1.0, 2.0, 8.0, 12.0, 20.0, 16.0, 16.0]);
    let s = analyze(&p).unwrap();
    assert_rows(
        &s.routh.rows,
        &[
            &[1.0, 8.0, 20.0, 16.0],
            &[2.0, 12.0, 16.0],
            &[2.0, 12.0, 16.0],
            &[8.0, 24.0],
            &[6.0, 16.0],
            &[8.0 / 3.0],
            &[16.0],
        ],
    );
    match s.routh.specials.as_slice() {
        [
            RouthSpecial::ZeroRow {
                power: 3,
                auxiliary,
            },
        ] => {
            assert_eq!(auxiliary, &poly(&[2.0, 0.0, 12.0, 0.0, 16.0]));
        }
        other => panic!("expected a zero row at s³, got {other:?}"),
    }
    // No sign change: no RHP root; the auxiliary polynomial's 4 roots ±j√2, ±2j are on the axis.
    assert_eq!((s.rhp_roots, s.imag_roots), (Some(0), Some(4)));
    assert_eq!(s.verdict, Verdict::Marginal);
}

#[test]
fn undamped_oscillator_is_marginal() {
    // s² + 1: s²: 1 1 | s¹: 0 → zero row, A = s² + 1, A' = 2s → s¹: 2 | s⁰: 1
    let s = analyze(&poly(&[1.0, 0.0, 1.0])).unwrap();
    assert_rows(&s.routh.rows, &[&[1.0, 1.0], &[2.0], &[1.0]]);
    assert_eq!((s.rhp_roots, s.imag_roots), (Some(0), Some(2)));
    assert_eq!(s.verdict, Verdict::Marginal);
    // Hurwitz: [[0, 0], [1, 1]]: Δ1 = 0, Δ2 = 0.
    assert_eq!(s.minors, vec![0.0, 0.0]);
}

#[test]
fn repeated_imaginary_roots_are_unstable() {
    // (s² + 1)² = s⁴ + 2s² + 1: two zero rows.
    let s = analyze(&poly(&[1.0, 0.0, 2.0, 0.0, 1.0])).unwrap();
    assert!(s.routh.repeated_imaginary);
    assert_eq!(s.verdict, Verdict::Unstable);
    // s²·(s + 1): double root at the origin.
    let s = analyze(&poly(&[1.0, 1.0, 0.0, 0.0])).unwrap();
    assert_eq!((s.zero_roots, s.verdict), (2, Verdict::Unstable));
    // s·(s + 1): simple root at the origin, marginal.
    let s = analyze(&poly(&[1.0, 1.0, 0.0])).unwrap();
    assert_eq!((s.imag_roots, s.verdict), (Some(1), Verdict::Marginal));
}

#[test]
fn constant_and_first_order() {
    assert_eq!(analyze(&poly(&[3.0])).unwrap().verdict, Verdict::Stable);
    assert_eq!(
        analyze(&poly(&[1.0, 2.0])).unwrap().verdict,
        Verdict::Stable
    );
    assert_eq!(
        analyze(&poly(&[1.0, -2.0])).unwrap().verdict,
        Verdict::Unstable
    );
    assert_eq!(
        analyze(&poly(&[-1.0, -2.0])).unwrap().verdict,
        Verdict::Stable
    );
    assert!(analyze(&Poly::zero()).is_err());
}

#[test]
fn badly_scaled_polynomial() {
    // A cubic a3 s³ + a2 s² + a1 s + b0 with coefficients spread over five decades.
    let p = poly(&[2.8498e-7, 1.1399e-6, 1.0910e-2, 2.1341e-3]);
    let s = analyze(&p).unwrap();
    assert_ne!(s.normalization.exponent, 0, "spread 1e4 is rescaled");
    assert_eq!(s.verdict, Verdict::Stable);
    for r in &s.relative_minors {
        assert!(*r > 1e-6, "{r}");
    }
}

#[test]
fn steady_state_types_0_1_2() {
    let one = Tf::one();
    // Type 0: G = 10/(s + 2): Kp = 5, e_step = 1/(1 + 5) = 1/6, ramp and parabola infinite.
    let g = Tf::from_descending(&[10.0], &[1.0, 2.0]).unwrap();
    let e = steady_state(&g, &one, 1.0).unwrap();
    assert_eq!(e.constants.system_type, 0);
    assert!(close(e.constants.kp, 5.0) && e.constants.kv == 0.0);
    assert!(close(e.step.unwrap(), 1.0 / 6.0));
    assert_eq!(e.ramp.unwrap(), f64::INFINITY);
    // Type 1: G = 4/(s(s + 2)): Kv = 2, e_ramp = A/Kv = 0.5·A.
    let g = Tf::from_descending(&[4.0], &[1.0, 2.0, 0.0]).unwrap();
    let e = steady_state(&g, &one, 3.0).unwrap();
    assert_eq!(e.constants.system_type, 1);
    assert_eq!(e.constants.kp, f64::INFINITY);
    assert!(close(e.constants.kv, 2.0));
    assert_eq!(e.step.unwrap(), 0.0);
    assert!(close(e.ramp.unwrap(), 1.5));
    assert_eq!(e.parabola.unwrap(), f64::INFINITY);
    // Type 2: G = (s + 1)/(s²(s + 4))·8: closed loop s³ + 4s² + 8s + 8 (stable: 32 > 8);
    // Ka = 8·1/4 = 2, e_parabola = 1/2.
    let g = Tf::from_descending(&[8.0, 8.0], &[1.0, 4.0, 0.0, 0.0]).unwrap();
    let e = steady_state(&g, &one, 1.0).unwrap();
    assert_eq!(e.constants.system_type, 2);
    assert!(close(e.constants.ka, 2.0));
    assert_eq!((e.step.unwrap(), e.ramp.unwrap()), (0.0, 0.0));
    assert!(close(e.parabola.unwrap(), 0.5));
    // An unstable closed loop: the final-value theorem does not apply.
    let g = Tf::from_descending(&[10.0], &[1.0, 1.0, 1.0, 0.0]).unwrap();
    let e = steady_state(&g, &one, 1.0).unwrap();
    assert_eq!(e.closed_loop, Verdict::Unstable);
    assert_eq!(e.step, None);
    // Non-unity feedback H = 2: e = U/H − Y (the reference U scaled by 1/H); G = 10/(s + 2):
    // Ge = 1/(H(1 + GH)) → e_step = 1/(2·(1 + 10)) = 1/22.
    let e = steady_state(
        &Tf::from_descending(&[10.0], &[1.0, 2.0]).unwrap(),
        &Tf::gain(2.0).unwrap(),
        1.0,
    )
    .unwrap();
    assert!(close(e.step.unwrap(), 1.0 / 22.0));
}

fn roots_strategy() -> impl Strategy<Value = (Vec<f64>, Vec<(f64, f64)>)> {
    // Real parts bounded away from the axis so that the verdict is well defined.
    let re = prop_oneof![-50.0..-0.05f64, 0.05..50.0f64];
    let real_roots = prop::collection::vec(re.clone(), 0..5);
    let pairs = prop::collection::vec((re, 0.1..40.0f64), 0..4);
    (real_roots, pairs).prop_filter("non-constant", |(r, p)| !r.is_empty() || !p.is_empty())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn routh_agrees_with_roots((reals, pairs) in roots_strategy(), lead in 0.01..100.0f64) {
        let mut roots: Vec<C64> = reals.iter().map(|&r| C64::new(r, 0.0)).collect();
        for &(re, im) in &pairs {
            roots.push(C64::new(re, im));
            roots.push(C64::new(re, -im));
        }
        let p = Poly::from_roots(&roots, lead);
        let want_rhp = roots.iter().filter(|z| z.re > 0.0).count();
        let s = analyze(&p).unwrap();
        prop_assert_eq!(s.rhp_roots, Some(want_rhp));
        prop_assert_eq!(s.imag_roots, Some(0));
        prop_assert_eq!(s.verdict == Verdict::Stable, want_rhp == 0);
        // And with the foundation's root finder.
        let found = p.roots().unwrap().iter().filter(|z| z.re > 0.0).count();
        prop_assert_eq!(found, want_rhp);
        // A direct Routh array of the unnormalised polynomial counts the same.
        prop_assert_eq!(routh(&p).unwrap().rhp_roots, want_rhp);
    }

    #[test]
    fn imaginary_axis_roots_are_counted(
        lhp in prop::collection::vec(1u8..6, 0..3),
        omegas in prop::collection::btree_set(1u8..6, 1..3),
    ) {
        // Integer roots keep the coefficients exact, so the zero rows are exact.
        let mut roots: Vec<C64> = lhp.iter().map(|&r| C64::new(-(r as f64), 0.0)).collect();
        for &w in &omegas {
            roots.push(C64::new(0.0, w as f64));
            roots.push(C64::new(0.0, -(w as f64)));
        }
        let s = analyze(&Poly::from_roots(&roots, 1.0)).unwrap();
        prop_assert_eq!(s.imag_roots, Some(2 * omegas.len()));
        prop_assert_eq!(s.rhp_roots, Some(0));
        prop_assert_eq!(s.verdict, Verdict::Marginal);
    }
}

/// The fast path stays the common path: the benchmark's well-conditioned degree-10
/// polynomial and a badly scaled cubic are certified in floating point (no exact arithmetic).
#[test]
fn well_conditioned_polynomials_take_the_float_path() {
    let roots: Vec<C64> = [
        (-0.5, 0.0),
        (-1.0, 3.0),
        (-1.0, -3.0),
        (-2.0, 0.0),
        (-0.3, 7.0),
        (-0.3, -7.0),
        (-5.0, 0.0),
        (-4.0, 12.0),
        (-4.0, -12.0),
        (-20.0, 0.0),
    ]
    .iter()
    .map(|&(re, im)| C64::new(re, im))
    .collect();
    let s = analyze(&Poly::from_roots(&roots, 1.0)).unwrap();
    assert_eq!(s.method, ctrlkit::stability::CountMethod::Float);
    let s = analyze(&poly(&[2.8498e-7, 1.1399e-6, 1.0910e-2, 2.1341e-3])).unwrap();
    assert_eq!(s.method, ctrlkit::stability::CountMethod::Float);
}

/// 1 + s + … + s^n has the (n+1)-th roots of unity but 1 as its roots, e^{2πjk/(n+1)},
/// k = ±1 … ±⌊n/2⌋: in the right half-plane where |k| < (n+1)/4, on the axis where
/// |k| = (n+1)/4 (never for the degrees below: n+1 is odd). Its Routh array meets a zero
/// first entry on most rows, and each ε (1e-9 of the row above) made the rows below grow by
/// 1e9: the float array overflowed to inf and NaN from degree 88 on. Rows are now kept in
/// range by powers of two, and every entry is finite.
#[test]
fn many_epsilon_rows_stay_finite() {
    for n in [88usize, 94, 100, 120, 150, 200] {
        let p = poly(&vec![1.0; n + 1]);
        let r = routh(&p).unwrap();
        assert!(
            r.rows.iter().flatten().all(|x| x.is_finite()),
            "degree {n}: {:?}",
            r.rows
        );
        assert!(!r.scaled.is_empty(), "degree {n}: no row needed scaling?");
        let expected = 2 * (1..=n / 2).filter(|&k| 4 * k < n + 1).count();
        let s = analyze(&p).unwrap();
        assert_eq!(s.rhp_roots, Some(expected), "degree {n}");
        assert_eq!(s.imag_roots, Some(0), "degree {n}");
    }
}

/// Coefficients spread over 1e±150 (the probe's 1e-50 s⁵ + 1e108 s⁴ + 1e-23 s³ + 1e148 s² +
/// 1e144 s + 1e-13 among them): the products of two Routh entries overflowed, the text printed
/// inf and NaN and the JSON failed. Every array is now finite (or says where it stopped), and
/// the counts equal the exact Sturm counts of the coefficients (an independent algorithm:
/// integer arithmetic, no Routh array).
#[test]
fn coefficients_spread_over_the_floats_give_finite_arrays_and_exact_counts() {
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut cases: Vec<Vec<f64>> = vec![vec![1e-50, 1e108, 1e-23, 1e148, 1e144, 1e-13]];
    for _ in 0..300 {
        let n = 3 + (next() * 10.0) as usize;
        cases.push(
            (0..=n)
                .map(|_| {
                    let sign = if next() < 0.15 { -1.0 } else { 1.0 };
                    sign * 10f64.powf(300.0 * next() - 150.0)
                })
                .collect(),
        );
    }
    let mut compared = 0;
    for desc in &cases {
        let p = poly(desc);
        let r = routh(&p).unwrap();
        assert!(r.rows.iter().flatten().all(|x| x.is_finite()), "{desc:?}");
        let s = analyze(&p).unwrap();
        let asc: Vec<f64> = desc.iter().rev().copied().collect();
        if let Ok(c) = ctrlkit::poly::exact::root_counts(&asc) {
            assert_eq!(s.rhp_roots, Some(c.rhp), "{desc:?}");
            assert_eq!(s.imag_roots, Some(c.imag), "{desc:?}");
            compared += 1;
        }
    }
    assert!(compared >= 250, "{compared}");
    // The probe's case: 2 roots in the right half-plane (mpmath), from a certified array.
    let s = analyze(&poly(&cases[0])).unwrap();
    assert_eq!(s.rhp_roots, Some(2));
    assert!(s.routh.certified);
}
