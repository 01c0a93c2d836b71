//! Frequency response and stability margins of an open loop L(s).
//!
//! The crossovers are found as roots of polynomials, not read off a grid: the gain crossovers
//! |L(jω)| = 1 are the positive roots x = ω² of |N(jω)|² − |D(jω)|², a real polynomial in
//! ω² (both squares are even polynomials); the phase crossovers Im L(jω) = 0 are the positive
//! roots of Im N(jω)·D(−jω), ω times a real polynomial in ω². The polynomials are formed after
//! a frequency scaling s = α·z that makes L's coefficients O(1), and every root is then
//! polished on the exact frequency response.

use crate::C64;
use crate::error::{Error, NumericalError, Param, Result};
use crate::poly::Poly;
use crate::poly::exact::{self, CrossingCounts};
use crate::tf::Tf;

/// The stability margins of an open loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain margin, dB (+∞ when the phase never crosses −180°).
    pub gain_margin_db: f64,
    /// Phase-crossover frequency of the gain margin, rad/s.
    pub phase_crossover: Option<f64>,
    /// Phase margin, degrees (+∞ when |L| never crosses 1).
    pub phase_margin: f64,
    /// Gain-crossover frequency of the phase margin, rad/s.
    pub gain_crossover: Option<f64>,
    /// Delay margin, s: the smallest pure delay that destabilises the loop (+∞ without a gain
    /// crossover).
    pub delay_margin: f64,
}

/// One point of a frequency response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// ω, rad/s.
    pub w: f64,
    /// 20·log10|L(jω)|, dB.
    pub magnitude_db: f64,
    /// ∠L(jω), degrees, continuous in ω.
    pub phase_deg: f64,
}

/// p(s)·p(−s) evaluated on s = jω, as a polynomial in x = ω².
fn abs_squared_in_w2(p: &Poly) -> Poly {
    let c = p.coeffs();
    let neg: Vec<f64> = c
        .iter()
        .enumerate()
        .map(|(k, v)| if k % 2 == 1 { -v } else { *v })
        .collect();
    let q = p * &Poly::from_coeffs_unchecked(neg);
    // q is even: q(jω) = Σ q_2m·(−1)^m·ω^{2m}.
    let r: Vec<f64> = q
        .coeffs()
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(m, v)| if m % 2 == 1 { -v } else { *v })
        .collect();
    Poly::from_coeffs_unchecked(r)
}

/// Im(N(jω)·D(−jω))/ω as a polynomial in x = ω².
fn imag_over_w_in_w2(n: &Poly, d: &Poly) -> Poly {
    let dc = d.coeffs();
    let dneg: Vec<f64> = dc
        .iter()
        .enumerate()
        .map(|(k, v)| if k % 2 == 1 { -v } else { *v })
        .collect();
    let m = n * &Poly::from_coeffs_unchecked(dneg);
    // Odd terms m_k·j^k·ω^k have Im = m_k·(−1)^((k−1)/2)·ω^k.
    let r: Vec<f64> = m
        .coeffs()
        .iter()
        .enumerate()
        .skip(1)
        .step_by(2)
        .map(|(k, v)| if (k / 2) % 2 == 1 { -v } else { *v })
        .collect();
    Poly::from_coeffs_unchecked(r)
}

/// Positive real parts of the roots of p that are real or nearly so (|Im| ≤ 1e-3·|z|):
/// candidates only, every one is refined and verified on the exact response.
fn positive_root_candidates(p: &Poly) -> Vec<f64> {
    if p.degree().is_none_or(|d| d == 0) {
        return Vec::new();
    }
    p.roots()
        .unwrap_or_default()
        .into_iter()
        .filter(|z| z.re > 0.0 && z.im.abs() <= 1e-3 * z.norm())
        .map(|z| z.re)
        .collect()
}

/// A crossing is verified when |L(jω)| = 1 (gain) resp. Im L/|L| = 0 (phase) to this
/// relative accuracy at the reported frequency, or (`verified`) where no float is that
/// close, when the crossing lies between the reported frequency and an adjacent float.
pub const CROSSING_VERIFY_REL: f64 = 1e-9;

/// The largest |Im L/|L|| at a phase crossing verified by a sign change to an adjacent
/// float: a jump of the phase at a pole or zero on the axis changes that sign too, with
/// |Im L/|L|| far from 0.
const PHASE_JUMP_CAP: f64 = 1e-6;

/// Whether ω is a verified root of `f` (ln|L| or Im L/|L|): |f(ω)| ≤ [`CROSSING_VERIFY_REL`],
/// or |f(ω)| ≤ `cap` and f changes sign between ω and an adjacent float (f evaluated in
/// double-double, so the sign is that of the exact response at those floats). The second
/// case arises beside a pole on the imaginary axis, where |L| changes by more than 1e-9
/// from one float to the next: the crossing is then known to one ulp, the best a float
/// can hold (the adjacent float may be the axis pole or zero itself, ln|L| = ±∞ there: a
/// zero at 2j with a loop gain of 1e300 puts two crossings within 1e-300 of ω = 2). ln|L|
/// changes sign only at a crossing (it tends to +∞ either side of a pole and to −∞ either
/// side of a zero), so for it `cap` is ∞.
fn verified(f: &impl Fn(f64) -> f64, w: f64, cap: f64) -> bool {
    let v = f(w);
    if !(w.is_finite() && w > 0.0 && v.is_finite()) {
        return false;
    }
    if v.abs() <= CROSSING_VERIFY_REL {
        return true;
    }
    v.abs() <= cap
        && [w.next_down(), w.next_up()].into_iter().any(|u| {
            let fu = f(u);
            !fu.is_nan() && (fu == 0.0 || (fu > 0.0) != (v > 0.0))
        })
}

/// The open loop through its frequency-scaled, power-of-two normalised polynomials (`n`,
/// `d`, s = α·z: the source of the crossing polynomials), and through the unscaled ones
/// normalised the same way (`n0`, `d0`: the response at any ω, [`Scaled::at_ext`]).
struct Scaled {
    n: Poly,
    d: Poly,
    alpha: f64,
    /// log2 α.
    e: i64,
    /// The unscaled numerator and denominator, each normalised by its own power of two,
    /// and the exponent that restores their ratio: N/D = 2^e0·n0/d0.
    n0: Vec<f64>,
    d0: Vec<f64>,
    e0: i64,
    /// The unscaled coefficients as given.
    orig: (Vec<f64>, Vec<f64>),
    /// Whether the scaled coefficients span more than 2^[`LOSSY_SPREAD`] (or lost one to
    /// underflow): then products of two of them (the crossing polynomials) may underflow
    /// and the f64 crossing polynomials are candidates only, never counted on.
    lossy: bool,
}

/// See [`Scaled::lossy`]: products of two coefficients within 2^−1000 of the largest stay
/// normal floats.
const LOSSY_SPREAD: i64 = 500;

/// The ascending coefficients of n(2^e·z) and d(2^e·z), shifted by one common power of two
/// so that the largest is in [0.5, 1): exact, the ratio unchanged, computed from mantissa
/// and exponent apart so no coefficient overflows on the way (one far below the largest
/// may underflow: it is then below 2^−1074 of it).
fn scaled_pair(n: &Poly, d: &Poly, e: i64) -> (Vec<f64>, Vec<f64>) {
    let parts = |p: &Poly| -> Vec<(f64, i64)> {
        p.coeffs()
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                let (m, ec) = crate::poly::frexp(c);
                (m, (k as i64).saturating_mul(e).saturating_add(ec))
            })
            .collect()
    };
    let (pn, pd) = (parts(n), parts(d));
    let top = pn
        .iter()
        .chain(&pd)
        .filter(|(m, _)| *m != 0.0)
        .map(|(_, x)| *x)
        .max()
        .unwrap_or(0);
    let apply = |v: &[(f64, i64)]| -> Vec<f64> {
        v.iter()
            .map(|&(m, x)| crate::poly::ldexp(m, x.saturating_sub(top)))
            .collect()
    };
    (apply(&pn), apply(&pd))
}

impl Scaled {
    fn new(l: &Tf) -> Scaled {
        Scaled::with_exponent(l, l.den().balancing_exponent().clamp(-1000, 1000))
    }

    /// The loop scaled by α = 2^e.
    fn with_exponent(l: &Tf, e: i64) -> Scaled {
        let (n, d) = scaled_pair(l.num(), l.den(), e);
        let lossy = l
            .num()
            .coeffs()
            .iter()
            .zip(&n)
            .chain(l.den().coeffs().iter().zip(&d))
            .any(|(&c, &v)| {
                c != 0.0 && !(v.is_normal() && crate::poly::frexp(v).1 > -LOSSY_SPREAD)
            });
        let alone = |p: &Poly| -> (Vec<f64>, i64) {
            let top = p
                .coeffs()
                .iter()
                .filter(|c| **c != 0.0)
                .map(|c| crate::poly::frexp(*c).1)
                .max()
                .unwrap_or(0);
            let v = p
                .coeffs()
                .iter()
                .map(|&c| crate::poly::ldexp(c, -top))
                .collect();
            (v, top)
        };
        let ((n0, en), (d0, ed)) = (alone(l.num()), alone(l.den()));
        Scaled {
            n: Poly::from_coeffs_unchecked(n),
            d: Poly::from_coeffs_unchecked(d),
            alpha: crate::poly::ldexp(1.0, e),
            e,
            n0,
            d0,
            e0: en - ed,
            orig: (l.num().coeffs().to_vec(), l.den().coeffs().to_vec()),
            lossy,
        }
    }

    /// L(jω) = v·2^e with max(|Re v|, |Im v|) in [0.5, 1) (v = 0 at a zero, non-finite at a
    /// pole), in double-double arithmetic with a separate exponent: each part to about one
    /// rounding of its own size even where N(jω) or D(jω) is a cancellation of terms (beside
    /// a pole or zero on the axis, where the crossings |L| = 1 lie within 1e-7 relative of
    /// it), and neither huge nor tiny ω nor coefficients spread over the whole f64 range
    /// overflow (|L| itself may be far beyond it).
    fn at_ext(&self, w: f64) -> (C64, i64) {
        let (na, nb, ne) = dd::poly_on_axis(&self.n0, w);
        let (da, db, de) = dd::poly_on_axis(&self.d0, w);
        // L = N·conj(D)/|D|², both parts O(1).
        let re = dd::add(dd::mul(na, da), dd::mul(nb, db));
        let im = dd::add(dd::mul(nb, da), dd::neg(dd::mul(na, db)));
        let den = dd::add(dd::mul(da, da), dd::mul(db, db));
        if den.0 == 0.0 {
            // Exactly on a pole: |L| = ∞ (no phase); NaN on a common root.
            let inf = if na.0 == 0.0 && nb.0 == 0.0 {
                f64::NAN
            } else {
                f64::INFINITY
            };
            return (C64::new(inf, inf), 0);
        }
        let v = C64::new(dd::div(re, den), dd::div(im, den));
        let big = v.re.abs().max(v.im.abs());
        if !(big.is_finite() && big > 0.0) {
            return (v, 0);
        }
        let f = crate::poly::frexp(big).1;
        let v = C64::new(crate::poly::ldexp(v.re, -f), crate::poly::ldexp(v.im, -f));
        (v, (ne - de).saturating_add(f).saturating_add(self.e0))
    }

    /// ln|L(jω)|, finite wherever L(jω) is neither 0 nor ∞.
    fn ln_abs(&self, w: f64) -> f64 {
        let (v, e) = self.at_ext(w);
        v.norm().ln() + e as f64 * std::f64::consts::LN_2
    }
}

/// Double-double arithmetic (an unevaluated sum hi + lo, about 106 bits), by Dekker's
/// products and Knuth's sums: no fused multiply-add needed.
mod dd {
    /// hi + lo, |lo| ≤ ulp(hi)/2.
    #[derive(Debug, Clone, Copy)]
    pub struct Dd(pub f64, pub f64);

    impl From<f64> for Dd {
        fn from(x: f64) -> Dd {
            Dd(x, 0.0)
        }
    }

    fn two_sum(a: f64, b: f64) -> (f64, f64) {
        let s = a + b;
        let bb = s - a;
        (s, (a - (s - bb)) + (b - bb))
    }

    fn quick_two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        Dd(s, b - (s - a))
    }

    fn split(a: f64) -> (f64, f64) {
        let c = 134_217_729.0 * a; // 2^27 + 1
        let hi = c - (c - a);
        (hi, a - hi)
    }

    fn two_prod(a: f64, b: f64) -> (f64, f64) {
        let p = a * b;
        let ((ah, al), (bh, bl)) = (split(a), split(b));
        (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
    }

    pub fn add(x: Dd, y: Dd) -> Dd {
        let (s, e) = two_sum(x.0, y.0);
        quick_two_sum(s, e + x.1 + y.1)
    }

    pub fn neg(x: Dd) -> Dd {
        Dd(-x.0, -x.1)
    }

    pub fn mul(x: Dd, y: Dd) -> Dd {
        let (p, e) = two_prod(x.0, y.0);
        quick_two_sum(p, e + (x.0 * y.1 + x.1 * y.0))
    }

    /// x/y rounded to f64.
    pub fn div(x: Dd, y: Dd) -> f64 {
        let q = x.0 / y.0;
        // One correction step: r = x − q·y.
        let r = add(x, neg(mul(Dd::from(q), y)));
        q + (r.0 + r.1) / y.0
    }

    /// p(jy) = E + j·y·O for ascending coefficients c: E(t) = Σ c_2m·(−t)^m and
    /// O(t) = Σ c_2m+1·(−t)^m with t = y², by Horner's scheme.
    /// With `reversed`, of the reversed coefficients (c read from its end), without a copy.
    fn on_axis(c: &[f64], reversed: bool, y: Dd) -> (Dd, Dd) {
        let mt = neg(mul(y, y));
        let n = c.len();
        let at = |i: usize| if reversed { c[n - 1 - i] } else { c[i] };
        let horner = |start: usize| {
            (start..n)
                .step_by(2)
                .rev()
                .fold(Dd(0.0, 0.0), |acc, i| add(mul(acc, mt), Dd::from(at(i))))
        };
        (horner(0), horner(1))
    }

    /// 1/y to double-double accuracy (y > 0 finite), formed on y's mantissa in [0.5, 1) so
    /// Dekker's split (which overflows above ~1e300) never sees a huge operand.
    fn recip(y: f64) -> Dd {
        let (m, e) = crate::poly::frexp(y);
        let q = 1.0 / m;
        let r = add(Dd::from(1.0), neg(mul(Dd::from(q), Dd::from(m))));
        ldexp(quick_two_sum(q, (r.0 + r.1) / m), -e)
    }

    /// x·2^e, both parts.
    fn ldexp(x: Dd, e: i64) -> Dd {
        Dd(crate::poly::ldexp(x.0, e), crate::poly::ldexp(x.1, e))
    }

    /// p(jy) = (a + j·b)·2^e for ascending coefficients c (largest |c| ≤ 1) and any y > 0,
    /// max(|a|, |b|) in [0.5, 1) (a = b = 0 for the zero polynomial): p = (jy)^k·q(jy) with
    /// q(0) ≠ 0, q evaluated by Horner's scheme in y when y ≤ 1 and as (jy)^m·q̃(1/(jy)) (q̃
    /// the reversed q of degree m) when y > 1, so no power of y is ever formed in f64 and
    /// the terms dropped to underflow are below 2^−1074 of the constant one.
    pub fn poly_on_axis(c: &[f64], y: f64) -> (Dd, Dd, i64) {
        let zero = (Dd(0.0, 0.0), Dd(0.0, 0.0), 0);
        let (Some(k), Some(last)) = (
            c.iter().position(|&x| x != 0.0),
            c.iter().rposition(|&x| x != 0.0),
        ) else {
            return zero;
        };
        let q = &c[k..=last];
        let (a, b, kk) = if y <= 1.0 {
            let (e, o) = on_axis(q, false, Dd::from(y));
            (e, mul(Dd::from(y), o), k)
        } else {
            let v = recip(y);
            let (e, o) = on_axis(q, true, v);
            (e, neg(mul(v, o)), k + q.len() - 1)
        };
        // (jy)^kk = j^kk·my^kk·2^(ey·kk), my in [0.5, 1).
        let (my, ey) = crate::poly::frexp(y);
        let (mut m, mut me) = (Dd::from(1.0), 0i64);
        for _ in 0..kk {
            m = mul(m, Dd::from(my));
            if m.0 < 1e-100 {
                let f = crate::poly::frexp(m.0).1;
                m = ldexp(m, -f);
                me += f;
            }
        }
        let (a, b) = (mul(a, m), mul(b, m));
        let (a, b) = match kk % 4 {
            0 => (a, b),
            1 => (neg(b), a),
            2 => (neg(a), neg(b)),
            _ => (b, neg(a)),
        };
        let big = a.0.abs().max(b.0.abs());
        if !(big.is_finite() && big > 0.0) {
            return zero;
        }
        let f = crate::poly::frexp(big).1;
        let e = ey
            .saturating_mul(kk as i64)
            .saturating_add(me)
            .saturating_add(f);
        (ldexp(a, -f), ldexp(b, -f), e)
    }
}

/// A pole or zero of L on the imaginary axis, or so near it that the coefficients as stored
/// do not tell it from one there: its real part is within the root's backward error
/// ([`AXIS_BACKWARD_ERROR`] relative in the coefficients). |L| is 0 or ∞ at its frequency and
/// the phase jumps there: a singularity of the response, not a crossing.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AxisRoot {
    /// Its frequency |r|, rad/s.
    w: f64,
    /// Relative half-width around `w` whose phase-polynomial roots are the singularity's:
    /// the root's real part, or its backward-error bound when larger, times
    /// [`AXIS_WINDOW_FACTOR`], at most [`AXIS_WINDOW_MAX`].
    window: f64,
    /// A zero of L (|L| = 0 there), not a pole.
    zero: bool,
}

/// The relative coefficient perturbation within which a root may sit on the imaginary axis:
/// 8·(n + 1)·ε for a polynomial of degree n (products and sums of a few roundings each).
const AXIS_BACKWARD_ERROR: f64 = 8.0 * f64::EPSILON;

/// How many times the distance of a near-axis root from the axis (or its uncertainty) the
/// window around its frequency spans: the phase of L turns by 180° across the root within a
/// few of those distances.
const AXIS_WINDOW_FACTOR: f64 = 256.0;

/// The widest window, relative: a near-axis root's window never reaches a crossing more than
/// 1e-6 relative away from it.
const AXIS_WINDOW_MAX: f64 = 1e-6;

/// The poles and zeros of the scaled loop `s` on (or within rounding of) the imaginary
/// axis, ω > 0, sorted by frequency. A polynomial whose roots cannot be computed gives none
/// (the exact count then decides alone).
fn axis_roots(s: &Scaled) -> Vec<AxisRoot> {
    let mut out = Vec::new();
    for (p, zero) in [(&s.n, true), (&s.d, false)] {
        let Some(n) = p.degree().filter(|&d| d >= 1) else {
            continue;
        };
        let dp = p.derivative();
        for r in p.roots().unwrap_or_default() {
            let norm = r.norm();
            if !(r.im > 0.0 && norm.is_finite()) {
                continue;
            }
            // First-order root perturbation of a relative η change in every coefficient:
            // η·Σ|p_k|·|r|^k / |p'(r)|.
            let size: f64 = p
                .coeffs()
                .iter()
                .rev()
                .fold(0.0, |acc, c| acc * norm + c.abs());
            let slope = dp.eval_complex(r).norm();
            let eta = AXIS_BACKWARD_ERROR * (n + 1) as f64;
            let tol = if slope > 0.0 {
                eta * size / slope
            } else {
                f64::INFINITY
            };
            if r.re.abs() <= tol {
                out.push(AxisRoot {
                    zero,
                    w: norm * s.alpha,
                    window: (AXIS_WINDOW_FACTOR * r.re.abs().max(tol.min(norm)) / norm)
                        .min(AXIS_WINDOW_MAX),
                });
            }
        }
    }
    out.sort_by(|a, b| a.w.total_cmp(&b.w));
    out
}

/// Whether some axis root lies strictly between a and b.
fn barrier_between(axis: &[AxisRoot], a: f64, b: f64) -> bool {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    axis.iter().any(|r| r.w > lo && r.w < hi)
}

/// Whether ω lies in the window of an axis root (its own frequency included).
fn in_axis_window(axis: &[AxisRoot], w: f64) -> bool {
    axis.iter().any(|r| (w - r.w).abs() <= r.window * r.w)
}

/// ln|L(jω)|: zero at a gain crossover.
fn gain_fn(s: &Scaled, w: f64) -> f64 {
    s.ln_abs(w)
}

/// Im L/|L| = sin∠L: zero at a phase crossover (and at ∠L = 0).
fn phase_fn(s: &Scaled, w: f64) -> f64 {
    let v = s.at_ext(w).0;
    v.im / v.norm()
}

/// The root of `f` in the bracket [a, b], given f at both ends (of opposite signs), by
/// bisection in ln ω while the bracket spans more than a factor 2, then by the Illinois
/// variant of regula falsi in ω (the secant through the ends, the value kept at an end that
/// stays twice in a row halved), safeguarded: a bisection step whenever the bracket has not
/// halved over the last three steps, every trial point strictly inside. It stops, as
/// bisection does, at two adjacent floats with a sign change between them (so it ends on
/// the same pair as bisection wherever `f` changes sign once in the bracket), and returns the
/// one with the smaller |f|. Near a smooth root it needs a handful of evaluations where
/// bisection needs one per bit of the bracket: the margins evaluate `f` in double-double.
fn bracketed(
    f: &impl Fn(f64) -> f64,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
) -> f64 {
    // The values at the ends as evaluated (`fa`, `fb`) and as weighted by Illinois (`wa`, `wb`).
    let (mut wa, mut wb) = (fa, fb);
    // Which end the last step moved (−1: a, +1: b), and the widths of the last steps.
    let mut side = 0i8;
    let mut widths = [f64::INFINITY; 3];
    for _ in 0..400 {
        let width = b - a;
        let log_phase = b > 2.0 * a;
        let halving = widths[2] <= 0.5 * widths[0] || !widths[0].is_finite();
        let mid = if log_phase {
            (a.ln() * 0.5 + b.ln() * 0.5).exp()
        } else {
            a + 0.5 * width
        };
        let secant = b - wb * (width / (wb - wa));
        let mut m = if log_phase || !halving || !(wa.is_finite() && wb.is_finite()) {
            mid
        } else if secant.is_finite() {
            secant
        } else {
            mid
        };
        if !(m > a && m < b) {
            m = if m <= a { a.next_up() } else { b.next_down() };
        }
        if !(m > a && m < b) {
            break;
        }
        let fm = f(m);
        if fm.is_nan() {
            break;
        }
        if (fm > 0.0) == (fa > 0.0) {
            (a, fa, wa) = (m, fm, fm);
            if side == -1 {
                wb *= 0.5;
            }
            side = -1;
        } else {
            (b, fb, wb) = (m, fm, fm);
            if side == 1 {
                wa *= 0.5;
            }
            side = 1;
        }
        widths = [widths[1], widths[2], b - a];
        if !log_phase && !halving {
            // The bisection step just taken restarts the count.
            widths = [f64::INFINITY, f64::INFINITY, b - a];
        }
    }
    if fa.abs() <= fb.abs() { a } else { b }
}

/// Refine a candidate ω of f = 0: find a sign change in widening brackets around it, then
/// bisect; `None` when there is none and f(ω) itself is not zero to the verification
/// accuracy.
/// A bracket never reaches across an axis root (`axis`): L is singular there, and a sign
/// change across it may belong to a crossing on its other side.
fn refine(f: &impl Fn(f64) -> f64, w: f64, axis: &[AxisRoot], cap: f64) -> Option<f64> {
    let f0 = f(w);
    if !f0.is_finite() {
        return None;
    }
    let mut best = None;
    for k in [1e-12, 1e-9, 1e-6, 1e-4, 1e-2, 5e-2] {
        let (a, b) = (w * (1.0 - k), w * (1.0 + k));
        let (fa, fb) = (f(a), f(b));
        let (open_a, open_b) = (
            !barrier_between(axis, a, w) && !fa.is_nan(),
            !barrier_between(axis, w, b) && !fb.is_nan(),
        );
        if open_a && (fa > 0.0) != (f0 > 0.0) && fa != 0.0 {
            best = Some(bracketed(f, (a, fa), (w, f0)));
            break;
        }
        if open_b && (fb > 0.0) != (f0 > 0.0) && fb != 0.0 {
            best = Some(bracketed(f, (w, f0), (b, fb)));
            break;
        }
    }
    best.or(verified(f, w, cap).then_some(w))
}

/// Roots of `f` over ω > 0: candidates from the crossing polynomial plus a scan of the exact
/// response on a log grid (the pole and zero frequencies and their neighbours included),
/// each refined, [`verified`] (`cap` its bound on |f| for a sign change to an adjacent
/// float) and de-duplicated.
fn crossings(
    f: &impl Fn(f64) -> f64,
    candidates: &[f64],
    grid: &[f64],
    (axis, cap): (&[AxisRoot], f64),
) -> Vec<f64> {
    let mut found: Vec<f64> = candidates
        .iter()
        .filter_map(|&w| refine(f, w, axis, cap))
        .collect();
    let mut prev: Option<(f64, f64)> = None;
    for &w in grid {
        let v = f(w);
        // ln|L| = ±∞ exactly on an axis pole or zero still has its sign: a crossing beside
        // it lies between it and the float next to it.
        if v.is_nan() {
            prev = None;
            continue;
        }
        if v == 0.0 {
            found.push(w);
        } else if let Some((pw, pv)) = prev
            && pv != 0.0
            && (pv > 0.0) != (v > 0.0)
        {
            found.push(bracketed(f, (pw, pv), (w, v)));
        }
        prev = Some((w, v));
    }
    found.retain(|&w| verified(f, w, cap));
    found.sort_by(f64::total_cmp);
    // Two roots 1e-9 apart are one, unless an axis root separates them (the two crossings
    // either side of a pole of L on the axis).
    found.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs() && !barrier_between(axis, *a, *b));
    found
}

/// The scan grid: `per_decade` log-spaced points over two decades beyond the slowest and
/// fastest pole or zero, plus each pole and zero frequency's neighbours at ±1e-6 relative,
/// and, around each of a lightly damped one (|Re r| ≤ 1e-3·|r|, the axis roots among them),
/// a ladder ω_r·(1 ± 2^−k), k = 1 … 52, down to the adjacent floats: the two crossings
/// either side of an axis pole may lie any distance from it, each is then bracketed on its
/// own side.
fn scan_grid(s: &Scaled, per_decade: usize) -> Vec<f64> {
    let mut mags: Vec<f64> = Vec::new();
    let mut sharp: Vec<f64> = Vec::new();
    for p in [&s.n, &s.d] {
        if p.degree().is_some_and(|d| d >= 1) {
            for r in p.roots().unwrap_or_default() {
                let m = r.norm() * s.alpha;
                if m > 0.0 && m.is_finite() {
                    mags.push(m);
                    if r.im > 0.0 && r.re.abs() <= 1e-3 * r.norm() {
                        sharp.push(m);
                    }
                }
            }
        }
    }
    let (lo, hi) = mags
        .iter()
        .fold((s.alpha, s.alpha), |(a, b), &m| (a.min(m), b.max(m)));
    let (l0, l1) = ((lo / 100.0).log10(), (hi * 100.0).log10());
    let points = (((l1 - l0) * per_decade as f64).ceil() as usize).clamp(2, 200_000);
    let mut ws: Vec<f64> = (0..=points)
        .map(|i| 10f64.powf(l0 + (l1 - l0) * i as f64 / points as f64))
        .collect();
    for m in mags {
        ws.extend([m * (1.0 - 1e-6), m, m * (1.0 + 1e-6)]);
    }
    for m in sharp {
        for k in 1..=52 {
            let h = crate::poly::ldexp(1.0, -k);
            ws.extend([m * (1.0 - h), m * (1.0 + h)]);
        }
        ws.extend([m.next_down(), m.next_up()]);
    }
    ws.retain(|w| w.is_finite() && *w > 0.0);
    ws.sort_by(f64::total_cmp);
    ws.dedup();
    ws
}

/// L(jω).
pub fn response(l: &Tf, w: f64) -> C64 {
    l.eval(C64::new(0.0, w))
}

/// Gain and phase margins, their crossover frequencies and the delay margin of the open loop
/// `l` (closed with negative unity feedback). With several crossovers the margin nearest
/// instability is reported, the one smallest in magnitude (|PM| in degrees, |GM| in dB), as
/// python-control and MATLAB do; the delay margin is the smallest over all gain crossovers.
///
/// Every reported crossover is verified on the exact response: |L(jω)| = 1 resp.
/// Im L/|L| = 0 with Re L < 0 to [`CROSSING_VERIFY_REL`], or, where no float is that close
/// (beside a pole on the imaginary axis), with the sign change between it and an adjacent
/// float. None is missed: the number of
/// distinct positive roots of the crossing polynomials, counted without error (certified in
/// interval arithmetic by Descartes' rule of signs with bisection when that decides, else by
/// Sturm sequences in integer arithmetic on the coefficients as stored), must equal the
/// number found;
/// otherwise the search is repeated on a denser grid, and a remaining difference is an
/// [`NumericalError::Unresolved`] rather than a margin that may be wrong. A pole or zero on the
/// imaginary axis is a singularity, not a crossing: the phase polynomial's roots there are
/// not counted, nor, for one a rounding off the axis in the coefficients as stored (a
/// product with an undamped plant), those within a few such roundings of it; the gain
/// crossings either side of it are searched on a ladder that closes in on it to the
/// adjacent floats, no bracket reaching across it.
///
/// ```
/// use ctrlkit::Tf;
/// use ctrlkit::freq::margins;
/// // L = 1/(s·(s² + 1)) = j/(ω·(ω² − 1)): imaginary, ∠L = −90° below ω = 1 and +90° above,
/// // never −180° (the pole at ω = 1 is no phase crossover). |L| = 1 where
/// // ω·|1 − ω²| = 1; above the pole ω³ − ω − 1 = 0 (the plastic number), PM = −90° there.
/// let m = margins(&Tf::from_descending(&[1.0], &[1.0, 0.0, 1.0, 0.0])?)?;
/// let w = m.gain_crossover.unwrap();
/// assert!((w * w * w - w - 1.0).abs() < 1e-12);
/// assert!((m.phase_margin + 90.0).abs() < 1e-9);
/// assert_eq!(m.phase_crossover, None);
/// # Ok::<(), ctrlkit::Error>(())
/// ```
///
/// ```
/// use ctrlkit::Tf;
/// use ctrlkit::freq::margins;
/// // L = 2/(s + 1)³. Phase −180° at 3·atan ω = 180°: ω = √3, |L| = 2/4^(3/2) = 1/4, GM = 4.
/// // |L| = 1 at (1 + ω²)^(3/2) = 2: ω = √(2^(2/3) − 1), PM = 180° − 3·atan ω.
/// let m = margins(&Tf::from_descending(&[2.0], &[1.0, 3.0, 3.0, 1.0])?)?;
/// let wc = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
/// assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-9);
/// assert!((m.gain_margin_db - 20.0 * 4f64.log10()).abs() < 1e-9);
/// assert!((m.gain_crossover.unwrap() - wc).abs() < 1e-9);
/// assert!((m.phase_margin - (180.0 - 3.0 * wc.atan().to_degrees())).abs() < 1e-7);
/// // L = 1/s: |L| = 1 at ω = 1 with phase −90°: PM = 90°; the phase never reaches −180°.
/// let m = margins(&Tf::integrator())?;
/// assert!((m.gain_crossover.unwrap() - 1.0).abs() < 1e-12);
/// assert!((m.phase_margin - 90.0).abs() < 1e-9);
/// assert_eq!(m.gain_margin_db, f64::INFINITY);
/// # Ok::<(), ctrlkit::Error>(())
/// ```
pub fn margins(l: &Tf) -> Result<Margins> {
    margins_counted(l).map(|(m, _)| m)
}

/// How the crossings found by [`margins`] were counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Count {
    /// Certified in floating point (interval arithmetic and Descartes' rule of signs); also a
    /// zero loop, which has no crossing to count.
    Float,
    /// Exactly, Sturm sequences on big integers (the floating-point certification did not
    /// decide).
    Exact,
    /// Not counted: the exact path was over its cost bound.
    Unverified,
}

/// [`margins`] and how its crossings were counted.
pub fn margins_counted(l: &Tf) -> Result<(Margins, Count)> {
    if l.num().is_zero() {
        return Ok((no_margins(), Count::Float));
    }
    let s = Scaled::new(l);
    let (gain_eq, phase_eq) = crossing_eqs(&s);
    let axis = axis_roots(&s);
    let (want, count, scales) = crossing_counts(&s, &axis);
    let (gains, phases) = find_crossings(l, &s, (&gain_eq, &phase_eq), &axis, (want, &scales))?;
    let mut m = no_margins();
    (m.phase_margin, m.gain_crossover, m.delay_margin) = phase_and_delay_margins(l, &s, &gains)?;
    // Phase crossovers on the negative real axis. With L real at every ω (phase
    // polynomial identically zero) the locus lies on the real axis and meets −1 exactly at
    // a gain crossover where L < 0: GM = 0 dB there.
    let real_locus = match want {
        Some(c) => c.phase.is_none(),
        None => phase_eq.is_zero(),
    };
    if real_locus {
        // L = −1 there exactly (a real L of modulus 1), however closely the float holds it.
        if let Some(w) = m.gain_crossover
            && s.at_ext(w).0.re < 0.0
        {
            (m.gain_margin_db, m.phase_crossover) = (0.0, Some(w));
        }
    } else {
        (m.gain_margin_db, m.phase_crossover) = gain_margin(&s, &phases);
    }
    Ok((m, count))
}

/// The largest change of the phase margin across the float spacing that holds a gain
/// crossover (relative) for which the margin is interpolated ([`crossing_pm`]); the
/// interpolation's error is of its square order, 1e-8 relative at most.
const PM_SPREAD_MAX: f64 = 1e-4;

/// PM = 180° + ∠L(jω) wrapped into (−180°, 180°], formed as the angle of −L so that a
/// margin near 0 keeps its relative accuracy (180° + ∠L would cancel to 0).
fn pm_at(s: &Scaled, w: f64) -> f64 {
    let v = s.at_ext(w).0;
    let pm = (-v.im).atan2(-v.re).to_degrees();
    if pm <= -180.0 { pm + 360.0 } else { pm }
}

/// The phase margin at the gain crossover `w`. A crossover verified only by the sign change
/// to an adjacent float (beside a pole or zero on, or within rounding of, the imaginary
/// axis, |L| changes by more than 1e-9 from one float to the next) is known to one float
/// spacing: its margin is interpolated between the two floats, linearly in ln|L| (exact
/// where ∠L is the same at both: a pole exactly on the axis, ∠L constant either side of it;
/// beside a notch under a gain of 1e10 the margin changes by 2e-6 relative from one float to
/// the next). Refused, not a margin (and a delay margin) off by up to orders of magnitude,
/// when the neighbour is the pole or zero itself (L = ∞ or 0: a gain of 1e300 on a notch
/// puts the crossing 1e-300 from it, a gain of 1e-300 on 1/(s² + 1) as close to the pole),
/// or when the margin changes across the float spacing by more than [`PM_SPREAD_MAX`]
/// relative (a pole 1e-20 off the axis under a gain of 1e-15: PM 6.45e-4° at one float,
/// 4.30e-4° at the next, 5.73e-4° at the crossing).
fn crossing_pm(l: &Tf, s: &Scaled, w: f64) -> Result<f64> {
    let pw = pm_at(s, w);
    let v = gain_fn(s, w);
    if v.abs() <= CROSSING_VERIFY_REL {
        return Ok(pw);
    }
    let mut why = None;
    for u in [w.next_down(), w.next_up()] {
        let fu = gain_fn(s, u);
        if fu.is_nan() || (fu > 0.0) == (v > 0.0) {
            continue;
        }
        if fu.is_infinite() {
            let what = if fu < 0.0 { "zero" } else { "pole" };
            why = Some(format!(
                "it lies within one float spacing of the {what} at ω = {u:e} rad/s"
            ));
            continue;
        }
        let pu = pm_at(s, u);
        // The change across the spacing, unwrapped (±180° are one margin).
        let mut d = pu - pw;
        if d > 180.0 {
            d -= 360.0;
        } else if d <= -180.0 {
            d += 360.0;
        }
        if d.abs() <= PM_SPREAD_MAX * pw.abs().max(pu.abs()) {
            let pm = pw + d * (v / (v - fu));
            return Ok(if pm > 180.0 {
                pm - 360.0
            } else if pm <= -180.0 {
                pm + 360.0
            } else {
                pm
            });
        }
        why = Some(format!(
            "the phase margin changes from {pw:e}° to {pu:e}° across the float spacing at ω = {w:e} rad/s that holds the crossover"
        ));
    }
    let why = why.unwrap_or_else(|| format!("no sign change of |L| − 1 next to ω = {w:e} rad/s"));
    Err(Error::invalid(
        Param::TransferFunction,
        l,
        format!(
            "a loop whose gain crossovers lie far enough from its poles and zeros on (or within rounding of) the imaginary axis for f64 to fix the phase margin ({why})"
        ),
    ))
}

/// The margins of a loop without crossings: every one infinite, no crossover.
fn no_margins() -> Margins {
    Margins {
        gain_margin_db: f64::INFINITY,
        phase_crossover: None,
        phase_margin: f64::INFINITY,
        gain_crossover: None,
        delay_margin: f64::INFINITY,
    }
}

/// The counts of distinct positive roots of the crossing polynomials of the loop: certified
/// in floating point when that decides them, else exactly with big integers (`None`: over
/// the exact cost bound; then the search stands unverified in count, every reported
/// crossing still verified in value).
///
/// A pole or zero within rounding of the imaginary axis (`axis`) but not on it in the
/// coefficients as stored (a loop multiplied out from a plant with an undamped pair) leaves
/// a root of the phase polynomial beside its frequency, where the phase turns through 180°
/// within a few ulps and |L| is 0 or astronomically large: the roots inside its window are
/// the singularity's, not counted (the windows in x = (ω/α)² are twice the relative
/// windows in ω). The floating-point certification does not know the windows: with axis
/// roots the count is exact.
///
/// When the scaled coefficients are [lossy](Scaled::lossy) the count is exact on the
/// coefficients as given (no scaling). Also returned: the log2 of the frequencies around
/// which the exact crossing polynomials' Newton polygons put their roots (empty on the
/// floating-point path), to search there too.
fn crossing_counts(s: &Scaled, axis: &[AxisRoot]) -> (Option<CrossingCounts>, Count, Vec<f64>) {
    let (n, d) = (s.n.coeffs(), s.d.coeffs());
    if axis.is_empty()
        && !s.lossy
        && let Some(f) = exact::float_crossing_counts(n, d)
    {
        return (Some(f), Count::Float, Vec::new());
    }
    // x = (ω/2^e)² for the polynomials counted.
    let (n, d, e) = if s.lossy {
        (&s.orig.0[..], &s.orig.1[..], 0)
    } else {
        (n, d, s.e)
    };
    let windows: Vec<(f64, f64)> = axis
        .iter()
        .map(|r| {
            let x = crate::poly::ldexp(r.w, -e).powi(2);
            (x * (1.0 - 2.0 * r.window), x * (1.0 + 2.0 * r.window))
        })
        .filter(|(a, b)| a.is_finite() && b.is_finite() && *a > 0.0)
        .collect();
    match exact::crossing_polys(n, d) {
        Some(c) => {
            let scales = [&c.gain, &c.phase]
                .into_iter()
                .flat_map(exact::newton_log2_scales)
                .map(|lx| 0.5 * lx + e as f64)
                .collect();
            (Some(c.counts_excluding(&windows)), Count::Exact, scales)
        }
        None => (None, Count::Unverified, Vec::new()),
    }
}

/// Whether the gain crossings beside an axis root at ω0 lie closer to it than the float
/// spacing. Beside a zero |L| grows linearly away from it, |L(ω0·(1 ± h))| ≈ |L'|·ω0·h, so
/// the crossings sit at δ ≈ ω0·h/|L(ω0(1 ± h))| from it: closer than ω0·ε on both sides when
/// |L| exceeds h/ε there (h = 2^−30, well outside the rounding of ω0 itself). Beside a
/// (simple) pole |L| falls as 1/δ, the crossings sit at δ ≈ ω0·h·|L(ω0(1 ± h))|: closer than
/// ω0·ε when |L| is below ε/h on both sides.
fn crossings_within_an_ulp(s: &Scaled, root: &AxisRoot) -> bool {
    let h = crate::poly::ldexp(1.0, -30);
    let bound = (h / f64::EPSILON).ln();
    [root.w * (1.0 - h), root.w * (1.0 + h)]
        .into_iter()
        .all(|w| {
            let g = gain_fn(s, w);
            if root.zero { g > bound } else { g < -bound }
        })
}

/// The gain and phase crossing polynomials of the scaled loop, in x = (ω/α)².
fn crossing_eqs(s: &Scaled) -> (Poly, Poly) {
    (
        &abs_squared_in_w2(&s.n) - &abs_squared_in_w2(&s.d),
        imag_over_w_in_w2(&s.n, &s.d),
    )
}

/// `per_decade` log-spaced points over three decades either side of each frequency 2^lw.
fn scale_grid(scales: &[f64], per_decade: usize) -> Vec<f64> {
    let k = 3 * per_decade as i64;
    scales
        .iter()
        .flat_map(|&lw| {
            let l10 = lw * std::f64::consts::LOG10_2;
            (-k..=k).map(move |i| 10f64.powf(l10 + i as f64 / per_decade as f64))
        })
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect()
}

/// Why the crossings the count demands cannot be found in f64, when that is the input's
/// doing: two beside an axis pole or zero closer to it than the float spacing, or one at a frequency
/// beyond the f64 range (`outside`: the Newton-polygon scales there, log2 ω).
fn unrepresentable(l: &Tf, s: &Scaled, axis: &[AxisRoot], outside: &[f64]) -> Option<Error> {
    if let Some(z) = axis.iter().find(|r| crossings_within_an_ulp(s, r)) {
        return Some(Error::invalid(
            Param::TransferFunction,
            l,
            format!(
                "a loop whose gain crossovers lie at least one float spacing from its poles and zeros on the imaginary axis (two lie within one of the {} at ω = {:e} rad/s, where no float tells them apart)",
                if z.zero { "zero" } else { "pole" },
                z.w
            ),
        ));
    }
    if let Some(&lw) = outside.first() {
        return Some(Error::invalid(
            Param::TransferFunction,
            l,
            format!(
                "a loop whose crossings lie within the f64 range of ω (one is near ω ≈ 1e{:.0} rad/s)",
                lw * std::f64::consts::LOG10_2
            ),
        ));
    }
    None
}

/// The gain crossings (|L| = 1) and phase crossings (Im L = 0) of the loop, searched until
/// as many are found as `want` counts (`None`: one scan, unverified in count); an
/// [`Error::Unresolved`] when the densest scan still finds a different number.
fn find_crossings(
    l: &Tf,
    s: &Scaled,
    (gain_eq, phase_eq): (&Poly, &Poly),
    axis: &[AxisRoot],
    (want, scales): (Option<CrossingCounts>, &[f64]),
) -> Result<(Vec<f64>, Vec<f64>)> {
    let candidates = |t: &Scaled, eq: &Poly| -> Vec<f64> {
        positive_root_candidates(eq)
            .into_iter()
            .map(|x| t.alpha * x.sqrt())
            .collect()
    };
    let (mut gain_cand, mut phase_cand) = (candidates(s, gain_eq), candidates(s, phase_eq));
    // Frequencies where the Newton polygons put crossings: representable ones (a margin of
    // 2^8 either side for the grid) searched on the loop scaled there too, whose f64
    // crossing polynomials are accurate for the roots of that size.
    let (inside, outside): (Vec<f64>, Vec<f64>) =
        scales.iter().partition(|&&lw| lw > -1060.0 && lw < 1015.0);
    for &lw in &inside {
        let t = Scaled::with_exponent(l, lw.round() as i64);
        let (g, p) = crossing_eqs(&t);
        gain_cand.extend(candidates(&t, &g));
        phase_cand.extend(candidates(&t, &p));
    }
    let gf = |w: f64| gain_fn(s, w);
    let pf = |w: f64| phase_fn(s, w);
    // With the counts known, the roots of the crossing polynomials alone are tried first:
    // when they give every crossing the scan of the response is not needed.
    let passes: &[usize] = if want.is_some() {
        &[0, 40, 400, 4000]
    } else {
        &[40]
    };
    let mut found = (Vec::new(), Vec::new());
    for &per_decade in passes {
        let grid = if per_decade == 0 {
            Vec::new()
        } else {
            let mut g = scan_grid(s, per_decade);
            g.extend(scale_grid(&inside, per_decade));
            g.sort_by(f64::total_cmp);
            g.dedup();
            g
        };
        let gains = crossings(&gf, &gain_cand, &grid, (axis, f64::INFINITY));
        let mut phases = crossings(&pf, &phase_cand, &grid, (axis, PHASE_JUMP_CAP));
        // As in the count: a phase root in an axis root's window is the singularity's.
        phases.retain(|&w| !in_axis_window(axis, w));
        let complete = want.is_none_or(|c| {
            c.gain.is_none_or(|g| g == gains.len()) && c.phase.is_none_or(|p| p == phases.len())
        });
        found = (gains, phases);
        if complete {
            return Ok(found);
        }
    }
    if let Some(err) = unrepresentable(l, s, axis, &outside) {
        return Err(err);
    }
    // Incomplete only with counts to compare with.
    let (gains, phases) = found;
    let (g, p) = want.map_or((None, None), |c| (c.gain, c.phase));
    Err(Error::Numerical(NumericalError::Unresolved {
        what: format!(
            "stability margins: {} gain and {} phase crossing(s) found, the exact count is {} and {}: the crossings are too close to be separated in floating point",
            gains.len(),
            phases.len(),
            g.map_or("any".into(), |g| g.to_string()),
            p.map_or("any".into(), |p| p.to_string()),
        ),
    }))
}

/// The phase margin nearest instability over the gain crossovers `gains`, its crossover
/// frequency, and the smallest delay margin PM/ω_gc (0 for a crossover with PM ≤ 0);
/// (∞, None, ∞) without a crossover; an error where a margin is not determined in f64
/// ([`crossing_pm`]).
fn phase_and_delay_margins(l: &Tf, s: &Scaled, gains: &[f64]) -> Result<(f64, Option<f64>, f64)> {
    let (mut best_pm, mut crossover, mut delay) = (f64::INFINITY, None, f64::INFINITY);
    for &w in gains {
        let pm = crossing_pm(l, s, w)?;
        // Ties (±90° of an undamped loop) go to the negative margin.
        let nearer = |a: f64, b: f64| {
            a.abs() < b.abs() - 1e-9 * b.abs() || (a.abs() <= b.abs() + 1e-9 * b.abs() && a < b)
        };
        if nearer(pm, best_pm) {
            best_pm = pm;
            crossover = Some(w);
        }
        let dm = if pm > 0.0 { pm.to_radians() / w } else { 0.0 };
        delay = delay.min(dm);
    }
    Ok((best_pm, crossover, delay))
}

/// The gain margin nearest instability, −20·log10|L(jω)| dB, over the frequencies `on_axis`
/// where L(jω) lies on the negative real axis (Re L < 0), and its phase crossover frequency;
/// (∞, None) without one.
fn gain_margin(s: &Scaled, on_axis: &[f64]) -> (f64, Option<f64>) {
    let (mut best_gm, mut crossover) = (f64::INFINITY, None);
    for &w in on_axis {
        let v = s.at_ext(w).0;
        if v.re < 0.0 {
            let gm_db = -20.0 * s.ln_abs(w) / std::f64::consts::LN_10;
            if gm_db.abs() < best_gm.abs() {
                best_gm = gm_db;
                crossover = Some(w);
            }
        }
    }
    (best_gm, crossover)
}

/// The most frequencies [`bode`] evaluates (each costs a response and a phase sum).
pub const MAX_BODE_POINTS: usize = 10_000_000;

/// The frequency response on `points` log-spaced frequencies over [w_min, w_max], plus 41
/// points across each lightly damped pole or zero pair (ζ < 0.2: ω_n·(1 ± 5ζ)) so that sharp
/// resonances are drawn with their true height; the phase continuous in ω (summed over the
/// poles and zeros, each angle continuous).
pub fn bode(l: &Tf, w_min: f64, w_max: f64, points: usize) -> Result<Vec<Point>> {
    if points > MAX_BODE_POINTS {
        return Err(Error::invalid(
            Param::Points,
            points,
            format!("must be at most {MAX_BODE_POINTS}"),
        ));
    }
    let zeros = l.zeros()?;
    let poles = l.poles()?;
    let gain_sign = {
        let lead = l.num().leading() / l.den().leading();
        if lead < 0.0 { 180.0 } else { 0.0 }
    };
    let angle = |r: &C64, w: f64| -> f64 {
        // arg(jω − r), continuous for ω > 0: in (−90°, 270°).
        let v = C64::new(-r.re, w - r.im);
        let a = v.im.atan2(v.re).to_degrees();
        if a < -90.0 { a + 360.0 } else { a }
    };
    let n = points.max(2);
    let (l0, l1) = (w_min.ln(), w_max.ln());
    let mut ws: Vec<f64> = (0..n)
        .map(|i| (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp())
        .collect();
    for r in zeros.iter().chain(poles.iter()).filter(|r| r.im > 0.0) {
        let wn = r.norm();
        let zeta = -r.re / wn;
        if zeta.abs() < 0.2 {
            let span = 5.0 * zeta.abs().max(1e-4);
            for i in 0..41 {
                let w = wn * (1.0 + span * (i as f64 / 20.0 - 1.0));
                if w > w_min && w < w_max {
                    ws.push(w);
                }
            }
        }
    }
    ws.retain(|w| w.is_finite() && *w > 0.0);
    ws.sort_by(f64::total_cmp);
    ws.dedup();
    let scaled = Scaled::new(l);
    // A point exactly on a pole or zero of the imaginary axis has no finite magnitude (nor
    // a phase): it is left out, its neighbours show the peak.
    Ok(ws
        .into_iter()
        .filter_map(|w| {
            let ln_mag = scaled.ln_abs(w);
            if !ln_mag.is_finite() {
                return None;
            }
            let phase = gain_sign + zeros.iter().map(|z| angle(z, w)).sum::<f64>()
                - poles.iter().map(|p| angle(p, w)).sum::<f64>();
            phase.is_finite().then_some(Point {
                w,
                magnitude_db: 20.0 * ln_mag / std::f64::consts::LN_10,
                phase_deg: phase,
            })
        })
        .collect())
}

/// A frequency range covering the dynamics of `l`: two decades below its slowest and above
/// its fastest non-zero pole or zero, widened to include the crossovers.
pub fn default_range(l: &Tf, m: &Margins) -> Result<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi: f64 = 0.0;
    for z in l.zeros()?.iter().chain(l.poles()?.iter()) {
        let r = z.norm();
        if r > 0.0 {
            lo = lo.min(r);
            hi = hi.max(r);
        }
    }
    for w in [m.gain_crossover, m.phase_crossover].into_iter().flatten() {
        lo = lo.min(w);
        hi = hi.max(w);
    }
    if !lo.is_finite() || hi <= 0.0 {
        return Ok((1e-2, 1e2));
    }
    // Two decades either side, within the range where ω and its powers stay finite.
    let hi = (hi * 100.0).min(1e307);
    let mut lo = (lo / 100.0).max(1e-300);
    if hi <= lo * 10.0 {
        lo = hi / 1e4;
    }
    Ok((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(n: &[f64], d: &[f64]) -> Tf {
        Tf::from_descending(n, d).unwrap()
    }

    /// Plain bisection to adjacent floats, the reference `bracketed` must agree with.
    /// Also returned: its number of evaluations.
    fn bisection(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64, usize) {
        let fa = f(a);
        let mut n = 1;
        loop {
            let m = a + 0.5 * (b - a);
            if !(m > a && m < b) {
                return (a, b, n);
            }
            n += 1;
            if (f(m) > 0.0) == (fa > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
    }

    /// `bracketed` with a counter of evaluations.
    fn counted(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, usize) {
        let n = std::cell::Cell::new(0usize);
        let g = |x: f64| {
            n.set(n.get() + 1);
            f(x)
        };
        let r = bracketed(&g, (a, f(a)), (b, f(b)));
        (r, n.get())
    }

    #[test]
    fn bracketed_ends_where_bisection_does_in_a_few_evaluations() {
        // Smooth roots: ln ω − ln r (a gain crossover's shape), sin(ω − r) (a phase
        // crossover's), a cubic with the root near one end, and one bracket spanning decades
        // (the log phase). Bisection needs one evaluation per bit (≈ 52 in the linear phase);
        // the nearly linear ones (`smooth`) must take a handful, the others at most 60 % of
        // bisection's count (the cubic is far from linear over its bracket: 29 against 53).
        type Case<'a> = (&'a dyn Fn(f64) -> f64, f64, f64, bool);
        let cases: [Case; 5] = [
            (&|w: f64| w.ln() - 1.2345f64.ln(), 1.0, 2.0, true),
            (&|w: f64| (w - 0.987_654_321).sin(), 0.9, 1.05, true),
            (
                &|w: f64| (w - 1.000_000_1).powi(3) + 1e-3 * (w - 1.000_000_1),
                1.0,
                1.9,
                false,
            ),
            (&|w: f64| w.ln() - 3e4f64.ln(), 1e-3, 1e8, false),
            (&|w: f64| 1.0 - w * w / 7.0, 2.0, 3.0, true),
        ];
        for (i, (f, a, b, smooth)) in cases.into_iter().enumerate() {
            let (lo, hi, bisections) = bisection(&f, a, b);
            let (r, n) = counted(f, a, b);
            let best = if f(lo).abs() <= f(hi).abs() { lo } else { hi };
            assert_eq!(r, best, "case {i}: {r:e} vs bisection's [{lo:e}, {hi:e}]");
            assert!(bisections >= 50, "case {i}: bisection took {bisections}");
            assert!(
                n as f64 <= 0.6 * bisections as f64 && (!smooth || n <= 10),
                "case {i}: {n} evaluations, bisection {bisections}"
            );
        }
    }

    #[test]
    fn bracketed_survives_steps_and_infinite_ends() {
        // A sign change that is a jump (no root to interpolate), an end at −∞ (ln|L| on an
        // axis zero) and one at +∞ (on an axis pole): still adjacent floats, at most about
        // three evaluations per bit.
        let r = 1.234_567_89;
        let step = |w: f64| if w < r { -1.0 } else { 1.0 };
        let (x, n) = counted(step, 1.0, 2.0);
        assert!(x == r || x == r.next_down(), "{x:e}");
        assert!(n <= 3 * 53, "{n} evaluations");
        let log = |w: f64| (w - 1.0).abs().ln() - (0.25f64).ln();
        let (x, n) = counted(log, 1.0, 1.5);
        assert!((x - 1.25).abs() <= 4.0 * f64::EPSILON, "{x:e}");
        assert!(n <= 3 * 53, "{n} evaluations");
        let pole = |w: f64| -(2.0 - w).abs().ln() - 2f64.ln();
        let (x, n) = counted(pole, 1.0, 2.0);
        assert!((x - 1.5).abs() <= 4.0 * f64::EPSILON, "{x:e}");
        assert!(n <= 3 * 53, "{n} evaluations");
    }

    #[test]
    fn third_order_lag() {
        // 2/(s+1)³: phase −180° at ω = √3 where |L| = 2/8 → GM = 4 (12.0412 dB);
        // |L| = 1 at ω = √(2^(2/3) − 1) = 0.766421, PM = 180° − 3·atan ω = 67.5981°.
        let m = margins(&tf(&[2.0], &[1.0, 3.0, 3.0, 1.0])).unwrap();
        assert!((m.gain_margin_db - 20.0 * 4f64.log10()).abs() < 1e-9);
        assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-10);
        let wc = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
        assert!((m.gain_crossover.unwrap() - wc).abs() < 1e-10);
        let pm = 180.0 - 3.0 * wc.atan().to_degrees();
        assert!((m.phase_margin - pm).abs() < 1e-8);
        assert!((pm - 67.5981).abs() < 1e-4);
        assert!((m.delay_margin - pm.to_radians() / wc).abs() < 1e-10);
    }

    #[test]
    fn cubic_from_the_stability_tests() {
        // 1/(s³ + 2s² + 3s + 4): Im = 0 at ω = √3, L = 1/(4 − 2·3) = −1/2 → GM = 2.
        let m = margins(&tf(&[1.0], &[1.0, 2.0, 3.0, 4.0])).unwrap();
        assert!((m.gain_margin_db - 20.0 * 2f64.log10()).abs() < 1e-9);
        assert!((m.phase_crossover.unwrap() - 3f64.sqrt()).abs() < 1e-10);
        // |L| < 1 everywhere (|D(j0)| = 4): no gain crossover.
        assert_eq!(m.phase_margin, f64::INFINITY);
        assert_eq!(m.gain_crossover, None);
    }

    #[test]
    fn integrator_loop() {
        // 1/(s(s+1)): |L| = 1 at ω⁴ + ω² − 1 = 0 → ω² = (√5 − 1)/2; PM = 90° − atan ω.
        let m = margins(&tf(&[1.0], &[1.0, 1.0, 0.0])).unwrap();
        let w = ((5f64.sqrt() - 1.0) / 2.0).sqrt();
        assert!((m.gain_crossover.unwrap() - w).abs() < 1e-10);
        assert!((m.phase_margin - (90.0 - w.atan().to_degrees())).abs() < 1e-8);
        assert_eq!(m.gain_margin_db, f64::INFINITY);
    }

    #[test]
    fn bode_phase_is_continuous() {
        let l = tf(&[2.0], &[1.0, 3.0, 3.0, 1.0]);
        let pts = bode(&l, 1e-3, 1e3, 200).unwrap();
        assert!((pts[0].phase_deg).abs() < 1.0);
        assert!((pts[199].phase_deg + 270.0).abs() < 1.0);
        for w in pts.windows(2) {
            assert!((w[1].phase_deg - w[0].phase_deg).abs() < 10.0);
        }
        assert!((pts[0].magnitude_db - 20.0 * 2f64.log10()).abs() < 1e-3);
    }
}
