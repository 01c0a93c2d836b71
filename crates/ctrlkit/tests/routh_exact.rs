//! Routh counts equal exact root counts: polynomials built from chosen
//! roots — exact imaginary pairs, roots at the origin, clustered roots, coefficients spread
//! over many decades — with the product formed exactly in integers, so the chosen roots are
//! the roots of the polynomial as stored (cases whose coefficients do not fit in an f64
//! exactly are kept only when no root lies on the axis, where rounding cannot move a root
//! across it).

use ctrlkit::Poly;
use ctrlkit::poly::exact;
use ctrlkit::stability::{CountMethod, Verdict, analyze, root_check};
use num_bigint::BigInt;
use num_traits::{FromPrimitive, ToPrimitive, Zero};
use proptest::prelude::*;

/// A factor with integer coefficients (ascending) and what it contributes.
#[derive(Debug, Clone)]
enum Factor {
    /// (k·s + a): root −a/k (a ≠ 0 any sign).
    Real { k: i64, a: i64 },
    /// k²·s² + 2·k·re·s + (re² + im²) · …: roots (−re ± j·im)/k, im > 0.
    Pair { k: i64, re: i64, im: i64 },
    /// s: a root at the origin.
    Origin,
}

impl Factor {
    fn coeffs(&self) -> Vec<BigInt> {
        match *self {
            Factor::Real { k, a } => vec![BigInt::from(a), BigInt::from(k)],
            Factor::Pair { k, re, im } => vec![
                BigInt::from(re * re + im * im),
                BigInt::from(2 * k * re),
                BigInt::from(k * k),
            ],
            Factor::Origin => vec![BigInt::zero(), BigInt::from(1)],
        }
    }
    /// (rhp, imag incl. origin) roots.
    fn counts(&self) -> (usize, usize) {
        match *self {
            Factor::Real { a, .. } => ((a < 0) as usize, 0),
            Factor::Pair { re: 0, .. } => (0, 2),
            Factor::Pair { re, .. } => (2 * (re < 0) as usize, 0),
            Factor::Origin => (0, 1),
        }
    }
    fn on_axis(&self) -> bool {
        matches!(self, Factor::Origin | Factor::Pair { re: 0, .. })
    }
}

fn mul(a: &[BigInt], b: &[BigInt]) -> Vec<BigInt> {
    let mut r = vec![BigInt::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn factor() -> impl Strategy<Value = Factor> {
    // k a power of two up to 2^12 spreads the root magnitudes over ~1e-4 … 1e2 (and, with
    // the frequency scaling below, the coefficients over many decades); small integers give
    // clusters (a, a+1 with a large k: roots 1/4096 apart).
    let k = (0u32..13).prop_map(|e| 1i64 << e);
    let nz = prop_oneof![-40i64..=-1, 1i64..=40];
    prop_oneof![
        4 => (k.clone(), nz.clone()).prop_map(|(k, a)| Factor::Real { k, a }),
        3 => (k.clone(), -20i64..=20, 1i64..=20).prop_map(|(k, re, im)| Factor::Pair { k, re, im }),
        2 => (k, 1i64..=30).prop_map(|(k, im)| Factor::Pair { k, re: 0, im }),
        1 => Just(Factor::Origin),
    ]
}

/// f64 coefficients p(2^e·z)·2^f, and whether they are exact.
fn to_f64(c: &[BigInt], e: i32, f: i32) -> (Vec<f64>, bool) {
    let mut exact_all = true;
    let out = c
        .iter()
        .enumerate()
        .map(|(k, x)| {
            let v = x.to_f64().unwrap();
            // v is integer-valued, so from_f64 converts it back exactly.
            exact_all &= BigInt::from_f64(v).as_ref() == Some(x);
            v * 2f64.powi(e * k as i32 + f)
        })
        .collect();
    (out, exact_all)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4000))]

    #[test]
    fn routh_counts_equal_root_counts(
        factors in prop::collection::vec(factor(), 1..7),
        e in -12i32..12,
        f in -40i32..40,
    ) {
        let mut c = vec![BigInt::from(1)];
        let (mut rhp, mut imag) = (0, 0);
        let mut repeated = false;
        let mut axis_pairs = Vec::new();
        let mut origins = 0;
        for fa in &factors {
            c = mul(&c, &fa.coeffs());
            let (r, i) = fa.counts();
            rhp += r;
            imag += i;
            match *fa {
                Factor::Pair { k, re: 0, im } => {
                    // Root j·im/k: compare as a reduced fraction.
                    let g = num_integer::gcd(k, im);
                    let key = (im / g, k / g);
                    repeated |= axis_pairs.contains(&key);
                    axis_pairs.push(key);
                }
                Factor::Origin => origins += 1,
                _ => {}
            }
        }
        repeated |= origins >= 2;
        let (coeffs, exact_f64) = to_f64(&c, e, f);
        // Rounded coefficients may move an axis root off the axis: such a case has no
        // known truth; off-axis roots are ≥ 1/40 of their modulus from it and stay put.
        prop_assume!(exact_f64 || !factors.iter().any(Factor::on_axis));
        let p = Poly::from_ascending(coeffs).unwrap();
        let s = analyze(&p).unwrap();
        prop_assert_ne!(s.method, CountMethod::Undecided);
        prop_assert_eq!(s.rhp_roots, Some(rhp), "{:?} {}", factors, p);
        prop_assert_eq!(s.imag_roots, Some(imag), "{:?} {}", factors, p);
        let want = if rhp > 0 || repeated {
            Verdict::Unstable
        } else if imag > 0 {
            Verdict::Marginal
        } else {
            Verdict::Stable
        };
        prop_assert_eq!(s.verdict, want);
        // The exact counter alone, on the polynomial without its origin roots.
        let (_, q) = p.deflate_zero_roots();
        let ex = exact::root_counts(q.coeffs()).unwrap();
        prop_assert_eq!(ex.rhp, rhp);
        prop_assert_eq!(ex.imag + origins, imag);
    }
}

/// Issue 9: a false zero row invented an imaginary pair (4 RHP + 2 imaginary; truth 4 + 0,
/// as the computed roots confirm: 4 right, 6 left, none near the axis).
#[test]
fn false_zero_row_invents_no_imaginary_roots() {
    let p =
        Poly::from_descending(&[3.0, 2.0, 0.0, 0.0, 3.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]).unwrap();
    let s = analyze(&p).unwrap();
    assert_eq!((s.rhp_roots, s.imag_roots), (Some(4), Some(0)));
    assert_eq!(s.verdict, Verdict::Unstable);
    assert_eq!(s.method, CountMethod::Exact);
    let check = root_check(&s).unwrap();
    assert_eq!((check.rhp, check.lhp, check.near_axis), (4, 6, 0));
    assert!(check.agrees);
}

/// Issue 9: 1e-300 s² + s + 1e300 is stable (roots ≈ −1e300 ± …): it was MARGINAL with NaN.
#[test]
fn coefficients_spanning_the_f64_range_are_scaled_without_overflow() {
    let p = Poly::from_descending(&[1e-300, 1.0, 1e300]).unwrap();
    let s = analyze(&p).unwrap();
    assert_eq!(s.verdict, Verdict::Stable);
    assert!(
        s.normalization
            .poly
            .coeffs()
            .iter()
            .all(|c| c.is_finite() && *c != 0.0)
    );
    assert!(
        s.minors
            .iter()
            .chain(&s.relative_minors)
            .all(|x| x.is_finite())
    );
    // 1e-300 s + 1e300 (root −1e600) still fits after scaling by 2^1020: answered.
    let p = Poly::from_descending(&[1e-300, 1e300]).unwrap();
    assert_eq!(analyze(&p).unwrap().verdict, Verdict::Stable);
    // 5e-324 s + 1.7e308: a ratio of 2^2098, beyond any scaling: refused, not inf.
    let p = Poly::from_descending(&[5e-324, 1.7e308]).unwrap();
    assert!(matches!(
        analyze(&p),
        Err(ctrlkit::Error::Input(
            ctrlkit::error::InputError::OutOfRange { .. }
        ))
    ));
}

/// Issue 9: (s+1)^60 expanded (coefficients up to 1.2e17) is stable and every printed number
/// is finite.
#[test]
fn binomial_degree_60_is_stable() {
    let p = Poly::from_real_roots(&[-1.0; 60], 1.0);
    let s = analyze(&p).unwrap();
    assert_eq!(s.verdict, Verdict::Stable);
    assert_eq!(s.rhp_roots, Some(0));
    assert!(s.relative_minors.iter().all(|x| x.is_finite() && *x > 0.0));
    // Δ60 overflows an f64; its split form is exact: every minor positive.
    assert!(s.minors_split.iter().all(|m| m.m > 0.0));
    assert!(s.routh.rows.iter().flatten().all(|x| x.is_finite()));
}
