//! Real polynomials in one variable `s`, with a root finder tuned for the badly
//! scaled coefficients of physical plant models (spans of 1e-10 .. 1e5 are normal).
//!
//! Coefficients are stored in ascending powers (index = power) and are always
//! trimmed: the highest stored coefficient is non-zero, and the zero polynomial
//! stores nothing.

use std::cmp::Ordering;
use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

use nalgebra::DMatrix;
use nalgebra::linalg::Schur;
use nalgebra::linalg::balancing::balance_parlett_reinsch;

use crate::error::{InputError, NumericalError};
use crate::{C64, Error, Result};

pub mod exact;

/// A real polynomial `c[0] + c[1] s + … + c[n] s^n`.
///
/// Arithmetic follows IEEE-754: coefficients beyond ~1e154 can overflow when
/// multiplied. Constructors that take user data ([`Poly::from_ascending`],
/// [`Poly::from_descending`]) refuse non-finite coefficients; [`Poly::roots`]
/// re-checks finiteness, so an overflowed product is reported, not mis-solved.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly {
    c: Vec<f64>,
}

/// Newton steps tried per root when polishing eigenvalue estimates.
const POLISH_STEPS: usize = 12;

/// An imaginary part at most this fraction of the root's modulus is treated as
/// rounding noise of a real root (after polishing).
const SNAP_IMAG_REL: f64 = 1e-14;

impl Poly {
    /// Builds a trimmed polynomial from ascending coefficients without validation.
    fn trimmed(mut c: Vec<f64>) -> Poly {
        while c.last() == Some(&0.0) {
            c.pop();
        }
        Poly { c }
    }

    /// Trimmed polynomial from ascending coefficients the caller knows to be
    /// finite (results of arithmetic on valid polynomials).
    pub(crate) fn from_coeffs_unchecked(c: Vec<f64>) -> Poly {
        Poly::trimmed(c)
    }

    /// Polynomial from coefficients in ascending powers (`c[i]` multiplies `s^i`).
    ///
    /// High zero coefficients are trimmed. A NaN or infinite coefficient is refused
    /// with [`InputError::NonFiniteCoefficient`], whose `index` is then the ASCENDING
    /// index (the power) of the offending coefficient.
    pub fn from_ascending(c: Vec<f64>) -> Result<Poly> {
        if let Some((index, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::Input(InputError::NonFiniteCoefficient {
                index,
                value,
            }));
        }
        Ok(Poly::trimmed(c))
    }

    /// Polynomial from coefficients in descending powers (`c[0]` multiplies the
    /// highest power), the usual way plant models are written down.
    ///
    /// Leading zeros are trimmed. A NaN or infinite coefficient is refused with
    /// [`InputError::NonFiniteCoefficient`], whose `index` is the position in `c`
    /// (descending order, 0 = highest power).
    pub fn from_descending(c: &[f64]) -> Result<Poly> {
        if let Some((index, &value)) = c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::Input(InputError::NonFiniteCoefficient {
                index,
                value,
            }));
        }
        Ok(Poly::trimmed(c.iter().rev().copied().collect()))
    }

    /// The zero polynomial (no coefficients).
    pub fn zero() -> Poly {
        Poly { c: Vec::new() }
    }

    /// The constant polynomial `c` (the zero polynomial if `c == 0`).
    pub fn constant(c: f64) -> Poly {
        Poly::trimmed(vec![c])
    }

    /// The monomial `coef · s^power` (the zero polynomial if `coef == 0`).
    pub fn monomial(coef: f64, power: usize) -> Poly {
        if coef == 0.0 {
            return Poly::zero();
        }
        let mut c = vec![0.0; power + 1];
        c[power] = coef;
        Poly { c }
    }

    /// `leading · Π (s - r)` over the given real roots.
    pub fn from_real_roots(roots: &[f64], leading: f64) -> Poly {
        let mut p = Poly::constant(leading);
        for &r in roots {
            p = &p * &Poly::trimmed(vec![-r, 1.0]);
        }
        p
    }

    /// `leading · Π (s - r)` over complex roots that come in conjugate pairs.
    ///
    /// Roots with `im == 0` give linear factors; each root with `im > 0` gives the
    /// real quadratic `s^2 - 2 re s + |r|^2` (its conjugate included); roots with
    /// `im < 0` are ignored because they are taken to be those conjugates. An
    /// unpaired complex root is therefore silently completed by its conjugate,
    /// which keeps the result real.
    pub fn from_roots(roots: &[C64], leading: f64) -> Poly {
        let mut p = Poly::constant(leading);
        for r in roots {
            if r.im == 0.0 {
                p = &p * &Poly::trimmed(vec![-r.re, 1.0]);
            } else if r.im > 0.0 {
                p = &p * &Poly::trimmed(vec![r.norm_sqr(), -2.0 * r.re, 1.0]);
            }
        }
        p
    }

    /// Coefficients in ascending powers (empty for the zero polynomial).
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }

    /// Coefficients in descending powers (empty for the zero polynomial).
    pub fn descending(&self) -> Vec<f64> {
        self.c.iter().rev().copied().collect()
    }

    /// Degree, or `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.c.len().checked_sub(1)
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.c.is_empty()
    }

    /// Highest-power coefficient (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.c.last().copied().unwrap_or(0.0)
    }

    /// Coefficient of `s^i` (0 beyond the degree).
    pub fn coeff(&self, i: usize) -> f64 {
        self.c.get(i).copied().unwrap_or(0.0)
    }

    /// Value at a real point (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &a| acc * x + a)
    }

    /// Value at a complex point (Horner).
    pub fn eval_complex(&self, z: C64) -> C64 {
        self.c
            .iter()
            .rev()
            .fold(C64::new(0.0, 0.0), |acc, &a| acc * z + a)
    }

    /// `k · self`.
    pub fn scale(&self, k: f64) -> Poly {
        Poly::trimmed(self.c.iter().map(|a| a * k).collect())
    }

    /// First derivative with respect to `s`.
    pub fn derivative(&self) -> Poly {
        Poly::trimmed(
            self.c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, a)| a * i as f64)
                .collect(),
        )
    }

    /// Euclidean division: `(q, r)` with `self = q·d + r` and `deg r < deg d`.
    ///
    /// Refuses a zero divisor with [`InputError::ZeroPolynomial`].
    pub fn div_rem(&self, d: &Poly) -> Result<(Poly, Poly)> {
        let dd = d.degree().ok_or(Error::Input(InputError::ZeroPolynomial {
            what: "polynomial division",
        }))?;
        let lead = d.leading();
        let Some(ns) = self.degree() else {
            return Ok((Poly::zero(), Poly::zero()));
        };
        if ns < dd {
            return Ok((Poly::zero(), self.clone()));
        }
        let mut r = self.c.clone();
        let mut q = vec![0.0; ns - dd + 1];
        for k in (0..=ns - dd).rev() {
            let qk = r[k + dd] / lead;
            q[k] = qk;
            for (j, &dj) in d.c.iter().enumerate().take(dd) {
                r[k + j] -= qk * dj;
            }
            // Exactly zero by construction; rounding must not leave a spurious term.
            r[k + dd] = 0.0;
        }
        r.truncate(dd);
        Ok((Poly::trimmed(q), Poly::trimmed(r)))
    }

    /// Quotient of division by `d` computed from the LOW-order end
    /// (`self ≈ q·d + s^(deg q + 1)·r`), which is the numerically stable direction
    /// when the roots of `d` are small compared with the other roots of `self`.
    /// `d` must have a non-zero constant term and `deg self >= deg d`.
    fn div_low(&self, d: &Poly) -> Option<Poly> {
        let dd = d.degree()?;
        let ns = self.degree()?;
        let d0 = d.coeff(0);
        if ns < dd || d0 == 0.0 {
            return None;
        }
        let nq = ns - dd + 1;
        let mut r = self.c.clone();
        let mut q = vec![0.0; nq];
        for k in 0..nq {
            let qk = r[k] / d0;
            q[k] = qk;
            for (j, &dj) in d.c.iter().enumerate() {
                if k + j < r.len() {
                    r[k + j] -= qk * dj;
                }
            }
        }
        Some(Poly::trimmed(q))
    }

    /// Quotient of `self / d` when `d` is known to divide `self` up to rounding:
    /// the better (smaller residual `self - q·d`) of high-end and low-end division.
    pub(crate) fn exact_quotient(&self, d: &Poly) -> Result<Poly> {
        let (q_high, _) = self.div_rem(d)?;
        let Some(q_low) = self.div_low(d) else {
            return Ok(q_high);
        };
        let residual = |q: &Poly| {
            (self - &(q * d))
                .c
                .iter()
                .fold(0.0_f64, |m, a| m.max(a.abs()))
        };
        if residual(&q_low) < residual(&q_high) {
            Ok(q_low)
        } else {
            Ok(q_high)
        }
    }

    /// Number of exact roots at `s = 0`, i.e. of leading zero low-order
    /// coefficients. The zero polynomial reports 0.
    pub fn zero_roots(&self) -> usize {
        if self.is_zero() {
            return 0;
        }
        self.c.iter().take_while(|&&a| a == 0.0).count()
    }

    /// `(n, q)` with `self = s^n · q` and `q(0) != 0` (exact: coefficients shift).
    /// The zero polynomial gives `(0, zero)`.
    pub fn deflate_zero_roots(&self) -> (usize, Poly) {
        let n = self.zero_roots();
        (
            n,
            Poly {
                c: self.c[n..].to_vec(),
            },
        )
    }

    /// All complex roots, with multiplicity.
    ///
    /// Exact zero roots (zero low-order coefficients) are returned as exact zeros.
    /// The rest come from the eigenvalues of a balanced companion matrix of the
    /// polynomial after a power-of-two frequency scaling `s = α z` (exact in binary)
    /// that minimises the spread of the coefficient magnitudes, then each root is
    /// polished by Newton steps on the unscaled coefficients (a step is kept only if
    /// it lowers `|p|` and stays closer to its root than to any other estimate).
    /// Complex roots come out as exact conjugate pairs; an imaginary part at most
    /// 1e-14 of the modulus after polishing is snapped to zero.
    ///
    /// Order: ascending real part, then ascending `|im|`, then the member with
    /// `im < 0` before its conjugate; so conjugate pairs are adjacent.
    ///
    /// Errors: [`InputError::ZeroPolynomial`] for the zero polynomial,
    /// [`InputError::NonFiniteCoefficient`] (descending index) if a coefficient is not
    /// finite, [`NumericalError::RootsDidNotConverge`] if the Schur iteration fails or the
    /// scaled coefficients leave the f64 range. A constant has no roots.
    pub fn roots(&self) -> Result<Vec<C64>> {
        let n_total = self
            .degree()
            .ok_or(Error::Input(InputError::ZeroPolynomial {
                what: "polynomial roots",
            }))?;
        if let Some((i, &value)) = self.c.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::Input(InputError::NonFiniteCoefficient {
                index: n_total - i,
                value,
            }));
        }
        let (nz, q) = self.deflate_zero_roots();
        let mut out = vec![C64::new(0.0, 0.0); nz];
        let n = n_total - nz;
        let estimates = match n {
            0 => Vec::new(),
            1 => vec![Est::Real(-q.c[0] / q.c[1])],
            _ => companion_estimates(&q.c, n)?,
        };
        let polished = polish_all(&q.c, &estimates);
        for e in polished {
            match e {
                Est::Real(x) => out.push(C64::new(x, 0.0)),
                Est::Pair(z) => {
                    out.push(z.conj());
                    out.push(z);
                }
            }
        }
        out.sort_by(root_order);
        Ok(out)
    }

    /// Renders in descending powers with `var` as the variable, 4 significant
    /// digits (`{:.3e}`), e.g. `2.850e-7 s^3 - 1.000e0 s + 2.000e0`; zero is `0`.
    pub fn format_with(&self, var: &str) -> String {
        if self.is_zero() {
            return "0".to_string();
        }
        let mut out = String::new();
        for (power, &a) in self.c.iter().enumerate().rev() {
            if a == 0.0 {
                continue;
            }
            let mag = if out.is_empty() {
                format!("{a:.3e}")
            } else if a < 0.0 {
                out.push_str(" - ");
                format!("{:.3e}", -a)
            } else {
                out.push_str(" + ");
                format!("{a:.3e}")
            };
            out.push_str(&mag);
            match power {
                0 => {}
                1 => {
                    out.push(' ');
                    out.push_str(var);
                }
                _ => out.push_str(&format!(" {var}^{power}")),
            }
        }
        out
    }

    /// The power-of-two frequency scale α = 2^e that minimises the spread of the coefficient
    /// magnitudes of p(α·z) (the same choice the root finder makes), as the exponent `e`.
    /// 0 for a polynomial of degree < 1 or with a zero constant term removed to nothing.
    pub fn balancing_exponent(&self) -> i64 {
        let (_, q) = self.deflate_zero_roots();
        match q.degree() {
            Some(n) if n >= 1 => scale_exponent(&q.c, n),
            _ => 0,
        }
    }

    /// p(2^e·z) divided by its leading coefficient: monic in z, exact in binary.
    /// The zero polynomial stays zero.
    pub fn monic_scaled(&self, e: i64) -> Poly {
        let Some(n) = self.degree() else {
            return Poly::zero();
        };
        let (mn, en) = frexp(self.c[n]);
        // Mantissa ratio and exponent apart, so neither the division nor the scaling can
        // overflow or underflow on the way (1e-300 s² + s + 1e300 is fine).
        Poly::trimmed(
            (0..=n)
                .map(|k| {
                    let (m, ek) = frexp(self.c[k]);
                    // Saturating: an absurd e gives 0 or inf, never an overflow panic.
                    let shift = (k as i64 - n as i64).saturating_mul(e);
                    ldexp(m / mn, shift.saturating_add(ek - en))
                })
                .collect(),
        )
    }

    /// Number of non-zero coefficients.
    pub fn term_count(&self) -> usize {
        self.c.iter().filter(|a| **a != 0.0).count()
    }
}

/// Deterministic root order: re, then |im|, then im (negative first).
pub(crate) fn root_order(a: &C64, b: &C64) -> Ordering {
    a.re.total_cmp(&b.re)
        .then(a.im.abs().total_cmp(&b.im.abs()))
        .then(a.im.total_cmp(&b.im))
}

/// A root estimate: real, or the `im > 0` member of a conjugate pair.
#[derive(Debug, Clone, Copy)]
enum Est {
    Real(f64),
    Pair(C64),
}

/// `(m, e)` with `x = m·2^e`, 0.5 ≤ |m| < 1 (`(0, 0)` for zero; x finite).
pub(crate) fn frexp(x: f64) -> (f64, i64) {
    if x == 0.0 || !x.is_finite() {
        return (x, 0);
    }
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64;
    if exp == 0 {
        // Subnormal: scale into the normal range first (exact).
        let (m, e) = frexp(x * 2f64.powi(64));
        return (m, e - 64);
    }
    let m = f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52));
    (m, exp - 1022)
}

/// `x · 2^e` without intermediate overflow for the exponents used here.
pub(crate) fn ldexp(mut x: f64, e: i64) -> f64 {
    // |x|·2^e of a finite x is 0 or ±inf beyond |e| = 2300 (2^1024 · 2^-2300 < 2^-1074): the
    // clamp changes no result and bounds the loops (e = i64::MAX would run 1.8e16 times).
    let mut e = e.clamp(-2300, 2300);
    // Chunks keep each factor a normal, exactly representable power of two.
    while e > 500 {
        x *= 2f64.powi(500);
        e -= 500;
    }
    while e < -500 {
        x *= 2f64.powi(-500);
        e += 500;
    }
    // 2^e for |e| ≤ 500 from its bits (a normal power of two: the same value as powi, without
    // its loop; the margins call this in every double-double evaluation).
    x * f64::from_bits(((e + 1023) as u64) << 52)
}

/// Binary exponent `e` of the frequency scale `α = 2^e` minimising the spread of
/// `log|a_k α^k|` over the non-zero coefficients. The spread is convex and
/// piecewise linear in `log α`, so its minimum sits where two coefficient lines
/// cross; ties go to the candidate nearest the geometric-mean choice `|a0/an|^(1/n)`.
fn scale_exponent(a: &[f64], n: usize) -> i64 {
    let pts: Vec<(f64, f64)> = a
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(k, v)| (k as f64, v.abs().ln()))
        .collect();
    let spread = |t: f64| {
        let (lo, hi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (k, c)| {
                let v = c + k * t;
                (lo.min(v), hi.max(v))
            });
        hi - lo
    };
    let t0 = (a[0].abs().ln() - a[n].abs().ln()) / n as f64;
    let mut best = (spread(t0), t0);
    // The crossing search is O(m^3); beyond a few dozen terms keep the mean choice
    // and rely on balancing.
    let search = if pts.len() <= 64 { pts.len() } else { 0 };
    for (i, &(ki, ci)) in pts.iter().enumerate().take(search) {
        for &(kj, cj) in &pts[i + 1..] {
            let t = (ci - cj) / (kj - ki);
            let s = spread(t);
            let tie = (s - best.0).abs() <= 1e-12 * best.0.abs().max(1.0);
            if (s < best.0 && !tie) || (tie && (t - t0).abs() < (best.1 - t0).abs()) {
                best = (s, t);
            }
        }
    }
    (best.1 / std::f64::consts::LN_2)
        .round()
        .clamp(-2000.0, 2000.0) as i64
}

/// Root estimates of `a` (degree `n >= 2`, `a[0] != 0`) from the companion matrix.
///
/// nalgebra's Schur iteration has no exceptional shifts, so on the companion matrices of
/// polynomials such as s⁴ + 1 or (s² + 1)² (orthogonal-like: the Francis shifts stall) it
/// does not converge. The roots are then taken from the polynomial shifted by c, b(w + c)
/// (a Taylor shift in the scaled variable, where the roots are of order 1, which breaks the
/// symmetry), and shifted back; the Newton polish that follows works on the unshifted
/// coefficients, so the shift's rounding does not stay in the roots.
fn companion_estimates(a: &[f64], n: usize) -> Result<Vec<Est>> {
    let groups = magnitude_groups(a);
    if groups.len() <= 1 {
        return scaled_companion_estimates(a, n);
    }
    // Roots of magnitudes far apart (the Newton polygon of the coefficients has spans whose
    // radii differ by more than GROUP_SEPARATION): one companion matrix holds them all at
    // one scale, and the small ones are lost in the rounding of the large (s³ + 1e20·s² +
    // 1e20·s + 1e20 gave −7.9e-11 and +325.7 for −0.5 ± 0.866j). Near |s| ≈ r of a span
    // from s^lo to s^hi the other terms are negligible, so the span's own coefficients
    // a_lo..a_hi give its roots to about 1/GROUP_SEPARATION; the polish on the whole
    // polynomial then refines them.
    let mut est = Vec::with_capacity(n);
    for (lo, hi) in groups {
        let sub = &a[lo..=hi];
        let m = hi - lo;
        if m == 1 {
            est.push(Est::Real(-sub[0] / sub[1]));
        } else {
            est.extend(scaled_companion_estimates(sub, m)?);
        }
    }
    Ok(est)
}

/// Radii of neighbouring spans of the Newton polygon further apart than this are roots of
/// separate groups ([`magnitude_groups`]).
const GROUP_SEPARATION: f64 = 1e6;

/// The spans (lo, hi) of coefficient indices of the upper convex hull of (k, ln|a_k|) (the
/// Newton polygon; `a` ascending, `a[0]` and the last non-zero): each hull edge from k_i to
/// k_j holds k_j − k_i roots of magnitude about (|a_i|/|a_j|)^{1/(k_j − k_i)}, the radii
/// growing with k; neighbouring edges whose radii are within [`GROUP_SEPARATION`] are one
/// span.
fn magnitude_groups(a: &[f64]) -> Vec<(usize, usize)> {
    let pts: Vec<(usize, f64)> = a
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(k, v)| (k, v.abs().ln()))
        .collect();
    // Upper hull, left to right.
    let mut hull: Vec<(usize, f64)> = Vec::with_capacity(pts.len());
    for &p in &pts {
        while hull.len() >= 2 {
            let (o, q) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // q is below the segment o–p (or on it): not a vertex of the upper hull.
            let cross = (q.0 - o.0) as f64 * (p.1 - o.1) - (q.1 - o.1) * (p.0 - o.0) as f64;
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(p);
    }
    let ln_sep = GROUP_SEPARATION.ln();
    let mut groups: Vec<(usize, usize)> = Vec::new();
    let mut last_radius = f64::NEG_INFINITY;
    for w in hull.windows(2) {
        let ((ki, li), (kj, lj)) = (w[0], w[1]);
        let radius = (li - lj) / (kj - ki) as f64;
        match groups.last_mut() {
            Some(g) if radius - last_radius <= ln_sep => g.1 = kj,
            _ => groups.push((ki, kj)),
        }
        last_radius = radius;
    }
    groups
}

/// [`companion_estimates`] at one frequency scale (for roots of comparable magnitudes).
fn scaled_companion_estimates(a: &[f64], n: usize) -> Result<Vec<Est>> {
    let fail = Error::Numerical(NumericalError::RootsDidNotConverge { degree: n });
    let e = scale_exponent(a, n);
    let an = a[n];
    // b_k = a_k α^k / (a_n α^n): monic and O(1) in the scaled variable z = s/α.
    let b: Vec<f64> = (0..n)
        .map(|k| ldexp(a[k] / an, (k as i64 - n as i64) * e))
        .collect();
    if b.iter().any(|v| !v.is_finite()) {
        return Err(fail);
    }
    let alpha = ldexp(1.0, e);
    for shift in [0.0, 0.375, -0.8125] {
        let shifted = if shift == 0.0 {
            b.clone()
        } else {
            taylor_shift(&b, shift)
        };
        if let Some(est) = schur_estimates(&shifted, shift, alpha)
            && est.iter().all(|e| match e {
                Est::Real(x) => x.is_finite(),
                Est::Pair(z) => z.re.is_finite() && z.im.is_finite(),
            })
        {
            return Ok(est);
        }
    }
    Err(fail)
}

/// The ascending coefficients (leading 1 implied) of b(w + c), b monic ascending with its
/// leading 1 implied: repeated synthetic division, O(n²).
fn taylor_shift(b: &[f64], c: f64) -> Vec<f64> {
    let n = b.len();
    // Descending, leading 1 first.
    let mut d: Vec<f64> = std::iter::once(1.0)
        .chain(b.iter().rev().copied())
        .collect();
    for i in 0..n {
        for j in 1..=n - i {
            d[j] += c * d[j - 1];
        }
    }
    d[1..].iter().rev().copied().collect()
}

/// The eigenvalues of the companion matrix of the monic `b` (ascending, leading 1 implied),
/// each plus `shift`, times `alpha`; `None` when the Schur iteration does not converge.
fn schur_estimates(b: &[f64], shift: f64, alpha: f64) -> Option<Vec<Est>> {
    let n = b.len();
    let mut m = DMatrix::<f64>::zeros(n, n);
    for i in 0..n - 1 {
        m[(i + 1, i)] = 1.0;
    }
    for (i, bi) in b.iter().enumerate() {
        m[(i, n - 1)] = -bi;
    }
    // nalgebra's balancing squares the norms: with entries beyond ~1e150 they overflow and
    // it never stops. Such matrices take the bounded, unsquared balancing of the
    // realisations; every other keeps nalgebra's (and its digits).
    if b.iter().any(|v| v.abs() > 1e100) {
        crate::sim::ss::balance(&mut m);
    } else {
        balance_parlett_reinsch(&mut m);
    }
    let schur = Schur::try_new(m, f64::EPSILON, 100 * n + 100)?;
    let (_, t) = schur.unpack();
    let mut est = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            let (p, q) = (t[(i, i)], t[(i, i + 1)]);
            let (r, s) = (t[(i + 1, i)], t[(i + 1, i + 1)]);
            let half_tr = 0.5 * (p + s);
            let half_diff = 0.5 * (p - s);
            let disc = half_diff * half_diff + q * r;
            if disc >= 0.0 {
                // Stable pair of real eigenvalues: the larger by the formula, the
                // smaller from the determinant to avoid cancellation.
                let big = half_tr + disc.sqrt().copysign(half_tr);
                let det = p * s - q * r;
                let small = if big != 0.0 { det / big } else { 0.0 };
                est.push(Est::Real((big + shift) * alpha));
                est.push(Est::Real((small + shift) * alpha));
            } else {
                est.push(Est::Pair(C64::new(half_tr + shift, (-disc).sqrt()) * alpha));
            }
            i += 2;
        } else {
            est.push(Est::Real((t[(i, i)] + shift) * alpha));
            i += 1;
        }
    }
    Some(est)
}

/// `(p(z), p'(z))` by Horner.
fn horner_c(a: &[f64], z: C64) -> (C64, C64) {
    let zero = C64::new(0.0, 0.0);
    a.iter()
        .rev()
        .fold((zero, zero), |(p, dp), &c| (p * z + c, dp * z + p))
}

/// `(p(x), p'(x))` by Horner.
fn horner_r(a: &[f64], x: f64) -> (f64, f64) {
    a.iter()
        .rev()
        .fold((0.0, 0.0), |(p, dp), &c| (p * x + c, dp * x + p))
}

/// Newton-polishes every estimate on the coefficients `a`.
fn polish_all(a: &[f64], est: &[Est]) -> Vec<Est> {
    // Every estimate as points in the plane, conjugates included, to bound steps.
    let pts: Vec<C64> = est
        .iter()
        .flat_map(|e| match *e {
            Est::Real(x) => vec![C64::new(x, 0.0)],
            Est::Pair(z) => vec![z, z.conj()],
        })
        .collect();
    let sep = |z: C64| {
        pts.iter()
            .map(|p| (p - z).norm())
            .filter(|d| *d > 0.0)
            .fold(f64::INFINITY, f64::min)
    };
    let mut out = Vec::with_capacity(pts.len());
    for e in est {
        match *e {
            Est::Real(x) => out.push(Est::Real(polish_real(a, x, 0.5 * sep(C64::new(x, 0.0))))),
            Est::Pair(z) => {
                let z = polish_complex(a, z, 0.5 * sep(z));
                if z.im.abs() <= SNAP_IMAG_REL * z.norm() {
                    // A snapped pair stays two roots: a real double root.
                    out.push(Est::Real(z.re));
                    out.push(Est::Real(z.re));
                } else {
                    out.push(Est::Pair(z));
                }
            }
        }
    }
    out
}

fn polish_real(a: &[f64], mut x: f64, max_step: f64) -> f64 {
    let (mut p, mut dp) = horner_r(a, x);
    for _ in 0..POLISH_STEPS {
        if p == 0.0 || dp == 0.0 {
            break;
        }
        let step = p / dp;
        // NaN steps are rejected too.
        if step.is_nan() || step.abs() > max_step {
            break;
        }
        let xn = x - step;
        let (pn, dpn) = horner_r(a, xn);
        if pn.is_nan() || pn.abs() >= p.abs() {
            break;
        }
        (x, p, dp) = (xn, pn, dpn);
    }
    x
}

fn polish_complex(a: &[f64], mut z: C64, max_step: f64) -> C64 {
    let (mut p, mut dp) = horner_c(a, z);
    for _ in 0..POLISH_STEPS {
        // |p| and |p'| may be far below 1e-154 (roots near 1e-50 of a polynomial whose
        // constant term is 1e-277): their squares underflow, and so would the quotient's
        // denominator, so p/p' is taken with both scaled by a power of two near 1/|p'|.
        if p.norm() == 0.0 || dp.norm() == 0.0 {
            break;
        }
        let k = ldexp(1.0, -frexp(dp.norm()).1);
        let step = (p * k) / (dp * k);
        if step.norm().is_nan() || step.norm() > max_step {
            break;
        }
        let zn = z - step;
        let (pn, dpn) = horner_c(a, zn);
        // Crossing the real axis would swap the pair with its conjugate.
        if pn.norm().is_nan() || pn.norm() >= p.norm() || zn.im <= 0.0 {
            break;
        }
        (z, p, dp) = (zn, pn, dpn);
    }
    z
}

impl fmt::Display for Poly {
    /// Same as [`Poly::format_with`] with the variable `s`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.format_with("s"))
    }
}

fn add_coeffs(a: &[f64], b: &[f64], sign: f64) -> Poly {
    let n = a.len().max(b.len());
    Poly::trimmed(
        (0..n)
            .map(|i| a.get(i).copied().unwrap_or(0.0) + sign * b.get(i).copied().unwrap_or(0.0))
            .collect(),
    )
}

fn mul_coeffs(a: &[f64], b: &[f64]) -> Poly {
    if a.is_empty() || b.is_empty() {
        return Poly::zero();
    }
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, &ai) in a.iter().enumerate() {
        for (j, &bj) in b.iter().enumerate() {
            c[i + j] += ai * bj;
        }
    }
    Poly::trimmed(c)
}

impl Add for &Poly {
    type Output = Poly;
    fn add(self, rhs: &Poly) -> Poly {
        add_coeffs(&self.c, &rhs.c, 1.0)
    }
}

impl Sub for &Poly {
    type Output = Poly;
    fn sub(self, rhs: &Poly) -> Poly {
        add_coeffs(&self.c, &rhs.c, -1.0)
    }
}

impl Mul for &Poly {
    type Output = Poly;
    fn mul(self, rhs: &Poly) -> Poly {
        mul_coeffs(&self.c, &rhs.c)
    }
}

impl Add for Poly {
    type Output = Poly;
    fn add(self, rhs: Poly) -> Poly {
        &self + &rhs
    }
}

impl Sub for Poly {
    type Output = Poly;
    fn sub(self, rhs: Poly) -> Poly {
        &self - &rhs
    }
}

impl Mul for Poly {
    type Output = Poly;
    fn mul(self, rhs: Poly) -> Poly {
        &self * &rhs
    }
}

impl Neg for &Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        Poly {
            c: self.c.iter().map(|a| -a).collect(),
        }
    }
}

impl Neg for Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        -&self
    }
}

#[cfg(test)]
mod tests {

    /// `ldexp` builds its last power of two from the bits: the same values as scaling by
    /// `powi` in chunks of 2^±500 (the reference), over every exponent that can matter,
    /// results subnormal, zero or infinite included.
    #[test]
    fn ldexp_matches_scaling_by_powi() {
        let reference = |mut x: f64, e: i64| {
            let mut e = e.clamp(-2300, 2300);
            while e > 500 {
                x *= 2f64.powi(500);
                e -= 500;
            }
            while e < -500 {
                x *= 2f64.powi(-500);
                e += 500;
            }
            x * 2f64.powi(e as i32)
        };
        let xs = [
            1.0,
            -0.75,
            0.5000000000000001,
            1.9999999999999998,
            3e-310,
            -7e300,
            0.0,
        ];
        for x in xs {
            for e in (-2400..=2400).chain([i64::MIN, i64::MAX]) {
                let (a, b) = (ldexp(x, e), reference(x, e));
                assert!(a.to_bits() == b.to_bits(), "{x:e}·2^{e}: {a:e} vs {b:e}");
            }
        }
    }
    use super::*;
    use approx::assert_relative_eq;

    fn p(desc: &[f64]) -> Poly {
        Poly::from_descending(desc).unwrap()
    }

    #[test]
    fn construction_trims_and_validates() {
        assert_eq!(p(&[0.0, 0.0, 1.0, 2.0]).coeffs(), &[2.0, 1.0]);
        assert_eq!(
            Poly::from_ascending(vec![1.0, 0.0, 0.0]).unwrap().coeffs(),
            &[1.0]
        );
        assert!(p(&[0.0, 0.0]).is_zero());
        assert_eq!(p(&[0.0]).degree(), None);
        assert_eq!(
            Poly::from_descending(&[1.0, f64::NAN, 2.0])
                .unwrap_err()
                .to_string(),
            Error::Input(InputError::NonFiniteCoefficient {
                index: 1,
                value: f64::NAN
            })
            .to_string()
        );
        assert_eq!(
            Poly::from_ascending(vec![1.0, 2.0, f64::INFINITY]),
            Err(Error::Input(InputError::NonFiniteCoefficient {
                index: 2,
                value: f64::INFINITY
            }))
        );
        assert_eq!(
            Poly::from_descending(&[f64::NEG_INFINITY, 1.0, 1.0]),
            Err(Error::Input(InputError::NonFiniteCoefficient {
                index: 0,
                value: f64::NEG_INFINITY
            }))
        );
        assert!(Poly::constant(0.0).is_zero());
        assert_eq!(Poly::monomial(3.0, 2).coeffs(), &[0.0, 0.0, 3.0]);
        assert!(Poly::monomial(0.0, 4).is_zero());
        let q = p(&[2.0, 0.0, -1.0]);
        assert_eq!(q.descending(), vec![2.0, 0.0, -1.0]);
        assert_eq!(q.leading(), 2.0);
        assert_eq!(q.coeff(1), 0.0);
        assert_eq!(q.coeff(9), 0.0);
        assert_eq!(Poly::zero().leading(), 0.0);
    }

    #[test]
    fn hand_algebra() {
        let a = p(&[1.0, 1.0]);
        let b = p(&[1.0, 2.0]);
        assert_eq!(&a * &b, p(&[1.0, 3.0, 2.0]));
        assert_eq!(a.clone() + b.clone(), p(&[2.0, 3.0]));
        assert_eq!(&a - &b, p(&[-1.0]));
        assert!((&a - &a).is_zero());
        assert!((&a * &Poly::zero()).is_zero());
        assert_eq!(-a.clone(), p(&[-1.0, -1.0]));
        assert_eq!(b.scale(2.0), p(&[2.0, 4.0]));
        assert!(b.scale(0.0).is_zero());
        // d/ds (s^3 - 2s^2 + 5) = 3s^2 - 4s
        assert_eq!(p(&[1.0, -2.0, 0.0, 5.0]).derivative(), p(&[3.0, -4.0, 0.0]));
        assert!(Poly::constant(7.0).derivative().is_zero());
        assert_eq!(
            Poly::from_real_roots(&[-1.0, -2.0], 1.0),
            p(&[1.0, 3.0, 2.0])
        );
        // (s - (-1+2j))(s - (-1-2j)) (s - 3) = (s^2 + 2s + 5)(s - 3)
        let roots = [
            C64::new(-1.0, 2.0),
            C64::new(-1.0, -2.0),
            C64::new(3.0, 0.0),
        ];
        assert_eq!(Poly::from_roots(&roots, 2.0), p(&[2.0, -2.0, -2.0, -30.0]));
    }

    #[test]
    fn div_rem_by_hand() {
        // s^3 + 2s^2 + 3s + 4 = (s + 1)(s^2 + s + 2) + 2
        let (q, r) = p(&[1.0, 2.0, 3.0, 4.0]).div_rem(&p(&[1.0, 1.0])).unwrap();
        assert_eq!(q, p(&[1.0, 1.0, 2.0]));
        assert_eq!(r, p(&[2.0]));
        // 2s^2 + 3 = (2s + 0)/... by s^2: quotient 2, remainder 3
        let (q, r) = p(&[2.0, 0.0, 3.0]).div_rem(&p(&[1.0, 0.0, 0.0])).unwrap();
        assert_eq!((q, r), (p(&[2.0]), p(&[3.0])));
        let (q, r) = p(&[1.0, 1.0]).div_rem(&p(&[1.0, 0.0, 0.0])).unwrap();
        assert!(q.is_zero());
        assert_eq!(r, p(&[1.0, 1.0]));
        assert_eq!(
            p(&[1.0]).div_rem(&Poly::zero()),
            Err(Error::Input(InputError::ZeroPolynomial {
                what: "polynomial division"
            }))
        );
        let exact = p(&[1.0, 3.0, 2.0]).exact_quotient(&p(&[1.0, 1.0])).unwrap();
        assert_eq!(exact, p(&[1.0, 2.0]));
    }

    #[test]
    fn zero_roots_and_eval() {
        let q = p(&[3.0, 2.0, 0.0, 0.0]);
        assert_eq!(q.zero_roots(), 2);
        assert_eq!(q.deflate_zero_roots(), (2, p(&[3.0, 2.0])));
        assert_eq!(Poly::zero().zero_roots(), 0);
        assert_eq!(q.eval(2.0), 3.0 * 8.0 + 2.0 * 4.0);
        let z = q.eval_complex(C64::new(0.0, 1.0));
        assert_eq!(z, C64::new(-2.0, -3.0));
    }

    #[test]
    fn roots_simple() {
        assert_eq!(
            Poly::zero().roots(),
            Err(Error::Input(InputError::ZeroPolynomial {
                what: "polynomial roots"
            }))
        );
        assert!(Poly::constant(3.0).roots().unwrap().is_empty());
        assert_eq!(p(&[2.0, 4.0]).roots().unwrap(), vec![C64::new(-2.0, 0.0)]);
        let r = p(&[1.0, 3.0, 2.0]).roots().unwrap();
        assert_relative_eq!(r[0].re, -2.0, max_relative = 1e-15);
        assert_relative_eq!(r[1].re, -1.0, max_relative = 1e-15);
        assert!(r.iter().all(|z| z.im == 0.0));
        // s^2 (s^2 + 1): two exact zeros, then -j before +j.
        let r = p(&[1.0, 0.0, 1.0, 0.0, 0.0]).roots().unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(r[0], C64::new(0.0, 0.0));
        assert_eq!(r[1], C64::new(0.0, 0.0));
        assert_relative_eq!(r[2].im, -1.0, max_relative = 1e-15);
        assert_eq!(r[3], r[2].conj());
    }

    #[test]
    fn roots_order_keeps_pairs_adjacent() {
        let want = [
            C64::new(-1.0, -2.0),
            C64::new(-1.0, 2.0),
            C64::new(-1.0, -1.0),
            C64::new(-1.0, 1.0),
        ];
        let r = Poly::from_roots(&want, 1.0).roots().unwrap();
        assert!(r[0].im < 0.0 && r[1] == r[0].conj());
        assert!(r[2].im < 0.0 && r[3] == r[2].conj());
        assert!(r[0].im.abs() < r[2].im.abs());
    }

    #[test]
    fn roots_of_a_lightly_damped_type1_cubic() {
        // 2.8498e-7 s^3 + 1.1399e-6 s^2 + 1.0910e-2 s
        let q = p(&[2.8498e-7, 1.1399e-6, 1.0910e-2, 0.0]);
        let r = q.roots().unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(r[2], C64::new(0.0, 0.0));
        // Exact quadratic roots of a s^2 + b s + c.
        let (a, b, c) = (2.8498e-7_f64, 1.1399e-6_f64, 1.0910e-2_f64);
        let re = -b / (2.0 * a);
        let im = (4.0 * a * c - b * b).sqrt() / (2.0 * a);
        let want = C64::new(re, -im);
        assert!((r[0] - want).norm() <= 1e-12 * want.norm(), "{r:?}");
        assert_eq!(r[1], r[0].conj());
        assert!((re + 2.0).abs() < 0.01 && (im - 195.6).abs() < 0.1);
    }

    #[test]
    fn roots_wilkinson_like_spread() {
        let want: Vec<f64> = (0..8).map(|k| -(10f64.powi(k - 3))).collect();
        let r = Poly::from_real_roots(&want, 1.0).roots().unwrap();
        let mut got: Vec<f64> = r.iter().map(|z| z.re).collect();
        got.sort_by(|a, b| b.total_cmp(a));
        for (g, w) in got.iter().zip(&want) {
            assert!(((g - w) / w).abs() < 1e-12, "{g} vs {w}");
        }
    }

    #[test]
    fn roots_refuse_non_finite() {
        let q = &Poly::monomial(1e200, 2) * &Poly::monomial(1e200, 1);
        assert!(matches!(
            q.roots(),
            Err(Error::Input(InputError::NonFiniteCoefficient {
                index: 0,
                ..
            }))
        ));
    }

    #[test]
    fn display() {
        assert_eq!(
            p(&[2.8498e-7, 1.1399e-6, 1.0910e-2, 0.0]).to_string(),
            "2.850e-7 s^3 + 1.140e-6 s^2 + 1.091e-2 s"
        );
        assert_eq!(p(&[-1.0, 2.0]).to_string(), "-1.000e0 s + 2.000e0");
        assert_eq!(p(&[1.0, -1.0, 0.0]).to_string(), "1.000e0 s^2 - 1.000e0 s");
        assert_eq!(Poly::zero().to_string(), "0");
        assert_eq!(p(&[3.0, 0.0]).format_with("z"), "3.000e0 z");
    }
}
