//! Property tests of the polynomial core.

use ctrlkit::C64;
use ctrlkit::poly::Poly;
use proptest::prelude::*;

/// Minimum pairwise distance between chosen roots, relative to the larger modulus.
const MIN_REL_SEP: f64 = 0.05;

/// A chosen root set: real roots and `im > 0` members of conjugate pairs.
#[derive(Debug, Clone)]
struct RootSet {
    all: Vec<C64>,
}

/// One root spec: (complex?, log10 |r|, sign or angle fraction).
fn root_set() -> impl Strategy<Value = RootSet> {
    prop::collection::vec((any::<bool>(), -3.0f64..4.0, 0.0f64..1.0), 1..=8)
        .prop_map(|specs| {
            let mut all = Vec::new();
            for (cplx, lm, u) in specs {
                let m = 10f64.powf(lm);
                if cplx && all.len() + 2 <= 8 {
                    let th = u * std::f64::consts::PI;
                    let z = C64::from_polar(m, th);
                    if z.im > 0.0 {
                        all.push(z);
                        all.push(z.conj());
                        continue;
                    }
                }
                if all.len() < 8 {
                    all.push(C64::new(if u < 0.5 { -m } else { m }, 0.0));
                }
            }
            RootSet { all }
        })
        .prop_filter("roots too close", |rs| min_rel_sep(&rs.all) >= MIN_REL_SEP)
}

fn min_rel_sep(r: &[C64]) -> f64 {
    let mut best = f64::INFINITY;
    for (i, a) in r.iter().enumerate() {
        for b in &r[i + 1..] {
            best = best.min((a - b).norm() / a.norm().max(b.norm()));
        }
    }
    best
}

/// Condition number of root `r` of `p` under relative coefficient perturbations.
fn condition(p: &Poly, r: C64) -> f64 {
    let num: f64 = p
        .coeffs()
        .iter()
        .enumerate()
        .map(|(k, a)| a.abs() * r.norm().powi(k as i32))
        .sum();
    num / (r.norm() * p.derivative().eval_complex(r).norm())
}

/// Greedy nearest matching; returns per-root relative errors and conditions.
fn match_errors(p: &Poly, want: &[C64], got: &[C64]) -> Vec<(f64, f64)> {
    assert_eq!(want.len(), got.len());
    let mut used = vec![false; got.len()];
    want.iter()
        .map(|w| {
            let (j, d) = got
                .iter()
                .enumerate()
                .filter(|(j, _)| !used[*j])
                .map(|(j, g)| (j, (g - w).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            used[j] = true;
            (d / w.norm(), condition(p, *w))
        })
        .collect()
}

/// Tolerance: 1e-10 relative, widened for roots whose condition number makes that
/// unreachable in f64 (the coefficients themselves are rounded, so no method can
/// beat about eps·κ).
fn tol(kappa: f64) -> f64 {
    1e-10_f64.max(64.0 * f64::EPSILON * kappa)
}

fn poly_strategy() -> impl Strategy<Value = Poly> {
    prop::collection::vec(-10.0f64..10.0, 0..7).prop_map(|c| Poly::from_ascending(c).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, max_global_rejects: 100_000, ..ProptestConfig::default() })]

    #[test]
    fn roots_recovered(rs in root_set(), lead_exp in -8.0f64..6.0) {
        let p = Poly::from_roots(&rs.all, 10f64.powf(lead_exp));
        let got = p.roots().unwrap();
        for (err, kappa) in match_errors(&p, &rs.all, &got) {
            prop_assert!(err <= tol(kappa), "err {err:e} kappa {kappa:e} roots {:?} got {got:?}", rs.all);
        }
        // Conjugate pairs are exact and adjacent.
        let mut i = 0;
        while i < got.len() {
            if got[i].im != 0.0 {
                prop_assert!(got[i].im < 0.0 && got[i + 1] == got[i].conj());
                i += 2;
            } else {
                i += 1;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn eval_of_product(p in poly_strategy(), q in poly_strategy(), x in -3.0f64..3.0) {
        let pq = &p * &q;
        let want = p.eval(x) * q.eval(x);
        // Rounding scale: the same products evaluated on absolute values.
        let abs = |r: &Poly| r.coeffs().iter().rev().fold(0.0, |acc, a| acc * x.abs() + a.abs());
        let scale = abs(&p) * abs(&q);
        prop_assert!((pq.eval(x) - want).abs() <= 1e-13 * scale.max(1e-300));
    }

    #[test]
    fn div_rem_reconstructs(p in poly_strategy(), d in poly_strategy()) {
        prop_assume!(!d.is_zero() && d.leading().abs() > 1e-3);
        let (q, r) = p.div_rem(&d).unwrap();
        prop_assert!(r.degree().is_none_or(|dr| dr < d.degree().unwrap()));
        let back = &(&q * &d) + &r;
        let scale = p.coeffs().iter().fold(1.0f64, |m, a| m.max(a.abs()))
            * (1.0 + q.coeffs().iter().fold(0.0f64, |m, a| m.max(a.abs())))
            * d.coeffs().iter().fold(1.0f64, |m, a| m.max(a.abs()));
        let diff = &back - &p;
        for c in diff.coeffs() {
            prop_assert!(c.abs() <= 1e-12 * scale, "{c} vs scale {scale}");
        }
    }

    #[test]
    fn derivative_matches_central_difference(p in poly_strategy(), x in -2.0f64..2.0) {
        let h = 1e-5;
        let fd = (p.eval(x + h) - p.eval(x - h)) / (2.0 * h);
        let abs = |r: &Poly, x: f64| r.coeffs().iter().rev().fold(0.0, |acc, a| acc * x.abs() + a.abs());
        // Truncation ~h^2 |p'''|, rounding ~eps |p| / h.
        let scale = abs(&p, x.abs() + h) + abs(&p.derivative().derivative().derivative(), x.abs() + h);
        prop_assert!((p.derivative().eval(x) - fd).abs() <= 1e-7 * scale.max(1.0));
    }
}

/// Deterministic sweep reporting the accuracy actually reached (run with
/// `--nocapture` to see the numbers). Asserts the same bound as the proptest.
#[test]
fn roots_accuracy_sweep() {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut worst, mut worst_kappa_free, mut n_roots, mut n_over) = (0.0f64, 0.0f64, 0, 0);
    let mut trials = 0;
    while trials < 2000 {
        let deg = 1 + (next() * 8.0) as usize;
        let mut all = Vec::new();
        while all.len() < deg {
            let m = 10f64.powf(-3.0 + 7.0 * next());
            if next() < 0.5 && all.len() + 2 <= deg {
                let z = C64::from_polar(m, next() * std::f64::consts::PI);
                if z.im > 0.0 {
                    all.push(z);
                    all.push(z.conj());
                }
            } else {
                all.push(C64::new(if next() < 0.5 { -m } else { m }, 0.0));
            }
        }
        if min_rel_sep(&all) < MIN_REL_SEP {
            continue;
        }
        trials += 1;
        let p = Poly::from_roots(&all, 1.0);
        let got = p.roots().unwrap();
        for (err, kappa) in match_errors(&p, &all, &got) {
            assert!(err <= tol(kappa), "err {err:e} kappa {kappa:e} {all:?}");
            worst = worst.max(err);
            n_roots += 1;
            if err > 1e-10 {
                n_over += 1;
            }
            worst_kappa_free = worst_kappa_free.max(err / (f64::EPSILON * kappa.max(1.0)));
        }
    }
    println!(
        "roots sweep: {trials} polys, {n_roots} roots, max rel err {worst:.2e}, \
         {n_over} roots above 1e-10, max err/(eps·κ) {worst_kappa_free:.1}"
    );
}

#[test]
fn symmetric_companions_converge() {
    // nalgebra's Schur stalls on the companion matrices of s^n + 1 and of repeated pairs on
    // the axis (orthogonal-like); the shifted polynomial answers them.
    for n in [4usize, 8, 12] {
        let mut c = vec![0.0; n + 1];
        c[0] = 1.0;
        c[n] = 1.0;
        let r = Poly::from_descending(&c).unwrap().roots().unwrap();
        assert_eq!(r.len(), n);
        // The roots of s^n = −1: e^{jπ(2k+1)/n}, each found once.
        for k in 0..n {
            let th = std::f64::consts::PI * (2 * k + 1) as f64 / n as f64;
            let want = ctrlkit::C64::new(th.cos(), th.sin());
            let near = r.iter().filter(|z| (**z - want).norm() < 1e-13).count();
            assert_eq!(near, 1, "s^{n} + 1: {want} in {r:?}");
        }
    }
    // (s² + ω²)^k and s·(s² + ω²)²: k roots within the rounding spread ε^{1/k}·ω (times a
    // margin of 8) of each of ±jω.
    for w in [1.0, 2.0f64.sqrt(), 1e3] {
        let pair = Poly::from_descending(&[1.0, 0.0, w * w]).unwrap();
        for k in [2usize, 3] {
            let mut p = pair.clone();
            for _ in 1..k {
                p = &p * &pair;
            }
            for with_integrator in [false, true] {
                let q = if with_integrator {
                    &p * &Poly::from_descending(&[1.0, 0.0]).unwrap()
                } else {
                    p.clone()
                };
                let r = q.roots().unwrap();
                let spread = 8.0 * f64::EPSILON.powf(1.0 / k as f64) * w;
                for sign in [1.0, -1.0] {
                    let at = ctrlkit::C64::new(0.0, sign * w);
                    let near = r.iter().filter(|z| (**z - at).norm() < spread).count();
                    assert_eq!(near, k, "(s² + {w}²)^{k}: {r:?}");
                }
                assert_eq!(
                    r.iter().filter(|z| z.norm() == 0.0).count(),
                    usize::from(with_integrator)
                );
            }
        }
    }
}

#[test]
fn roots_in_groups_of_far_apart_magnitudes_are_each_accurate() {
    // s³ + 1e20·s² + 1e20·s + 1e20 came out as −1e20, −7.9e-11 and +325.7 (the pair
    // −0.5 ± 0.866j lost in the rounding of the large root): now each root of 400+ random
    // polynomials with 2–4 groups of roots, the groups 1e8 to 1e20 apart in magnitude
    // (up to 1e±60), within 1e-9 relative of a root the polynomial was built from.
    let mut state: u64 = 0x6A09_E667_F3BC_C909;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tried = 0;
    for case in 0..600 {
        let groups = 2 + (next() * 3.0) as usize;
        let mut e = -60.0 + next() * 20.0;
        let mut roots: Vec<C64> = Vec::new();
        for _ in 0..groups {
            let r = 10f64.powf(e);
            let count = 1 + (next() * 3.0) as usize;
            let mut k = 0;
            while k < count {
                let m = r * (0.5 + 1.5 * next());
                if count - k >= 2 && next() < 0.5 {
                    let th = 0.2 + 2.7 * next();
                    roots.push(C64::new(m * th.cos(), m * th.sin()));
                    roots.push(C64::new(m * th.cos(), -m * th.sin()));
                    k += 2;
                } else {
                    roots.push(C64::new(if next() < 0.8 { -m } else { m }, 0.0));
                    k += 1;
                }
            }
            e += 8.0 + next() * 12.0;
        }
        // Descending coefficients of Π(s − p).
        let mut c = vec![C64::new(1.0, 0.0)];
        for &p in &roots {
            let mut nx = vec![C64::new(0.0, 0.0); c.len() + 1];
            for (i, &a) in c.iter().enumerate() {
                nx[i] += a;
                nx[i + 1] -= a * p;
            }
            c = nx;
        }
        let desc: Vec<f64> = c.iter().map(|z| z.re).collect();
        // A coefficient beyond the normal f64 range (a product of many tiny roots) is not
        // the polynomial the roots were built into: such cases are not counted.
        if desc.iter().any(|v| !(v.abs() > 1e-290 && v.abs() < 1e290)) {
            continue;
        }
        tried += 1;
        let got = Poly::from_descending(&desc).unwrap().roots().unwrap();
        assert_eq!(got.len(), roots.len(), "case {case}");
        for p in &roots {
            let best = got
                .iter()
                .map(|z| (*z - p).norm() / p.norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-9,
                "case {case}: {p} not found in {got:?} (built {roots:?})"
            );
        }
    }
    assert!(tried >= 400, "{tried}");
}
