//! Exact root counting for polynomials with f64 coefficients.
//!
//! Every finite f64 is a dyadic rational m·2^e, so a polynomial as stored is, after
//! multiplication by one power of two, a polynomial with integer coefficients. On those
//! integers the Routh–Hurwitz question is answered without rounding and without the ε of
//! the textbook Routh array:
//!
//! * p(jω) = A(ω) + j·B(ω); the generalised Sturm sequence of (A, B) (primitive pseudo-
//!   remainders, the signs kept) gives the Cauchy index of B/A (or A/B) over the real line,
//!   which is n_L − n_R of the part of p with no pair of roots r, −r;
//! * its last element is G(ω) = gcd(A, B), the factor g(s) = h(s²) of p holding every root
//!   whose negative is also a root (all roots on the imaginary axis among them); each root x
//!   of h gives one right-half-plane root ±√x, except a negative x, which gives the pair
//!   ±j√−x on the axis. Negative roots of h are counted with multiplicity by Sturm chains
//!   of h, gcd(h, h'), …
//!
//! The cost grows about as degree³ × (coefficient bits)^1.5 (measured: degree 60 with
//! coefficients spread over 1e±8 takes 0.3 s, over 1e±100 9.5 s), so it is refused above
//! [`EXACT_BUDGET`] of that measure (≈ 0.25 s on one core).

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};

/// The exact path is refused (counts "undecided") when degree³ × bits^1.5 exceeds this
/// (`bits` the largest coefficient's length after the common power of two is removed):
/// about 0.25 s on one core. Degree 60 with coefficients of 60 bits ((s+1)^60) costs 1e8,
/// degree 10 with coefficients over the whole f64 range (2150 bits) 1e8.
pub const EXACT_BUDGET: f64 = 2e8;

/// The cost measure of [`EXACT_BUDGET`] for a polynomial of degree `n` whose largest
/// coefficient has `bits` bits.
pub fn cost(n: usize, bits: u64) -> f64 {
    (n as f64).powi(3) * (bits.max(1) as f64).powf(1.5)
}

/// Integer polynomial, ascending powers, trimmed.
#[derive(Debug, Clone, PartialEq)]
pub struct IPoly(Vec<BigInt>);

impl IPoly {
    fn trimmed(mut c: Vec<BigInt>) -> IPoly {
        while c.last().is_some_and(|x| x.is_zero()) {
            c.pop();
        }
        IPoly(c)
    }

    /// Degree, `None` for zero.
    pub fn degree(&self) -> Option<usize> {
        self.0.len().checked_sub(1)
    }

    fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    fn lead(&self) -> &BigInt {
        self.0.last().expect("non-zero polynomial")
    }

    /// Coefficients, ascending.
    pub fn coeffs(&self) -> &[BigInt] {
        &self.0
    }

    fn derivative(&self) -> IPoly {
        IPoly::trimmed(
            self.0
                .iter()
                .enumerate()
                .skip(1)
                .map(|(k, c)| c * BigInt::from(k))
                .collect(),
        )
    }

    /// Divided by the (positive) gcd of its coefficients.
    fn primitive(mut self) -> IPoly {
        let mut g = BigInt::zero();
        for c in &self.0 {
            g = g.gcd(c);
            if g.is_one() {
                return self;
            }
        }
        if !g.is_zero() && !g.is_one() {
            for c in &mut self.0 {
                *c /= &g;
            }
        }
        self
    }

    /// Sign at +∞ (`true`) or −∞ (`false`): ±1, 0 for the zero polynomial.
    fn sign_at_infinity(&self, positive: bool) -> i8 {
        let Some(d) = self.degree() else { return 0 };
        let s = if self.lead().is_positive() { 1 } else { -1 };
        if positive || d % 2 == 0 { s } else { -s }
    }

    /// Sign at 0.
    fn sign_at_zero(&self) -> i8 {
        match self.0.first() {
            Some(c) if c.is_positive() => 1,
            Some(c) if c.is_negative() => -1,
            _ => 0,
        }
    }
}

/// The exact integer polynomial c·2^k (one k > 0-or-not for all coefficients, chosen so
/// every coefficient is an integer and at least one is odd) of ascending f64 coefficients.
/// `None` when a coefficient is not finite.
pub fn from_f64(c: &[f64]) -> Option<IPoly> {
    let mut parts = Vec::with_capacity(c.len());
    let mut emin = i64::MAX;
    for &x in c {
        if !x.is_finite() {
            return None;
        }
        if x == 0.0 {
            parts.push((0u64, 0i64, false));
            continue;
        }
        let bits = x.to_bits();
        let neg = bits >> 63 != 0;
        let exp = ((bits >> 52) & 0x7ff) as i64;
        let frac = bits & ((1u64 << 52) - 1);
        let (mut m, mut e) = if exp == 0 {
            (frac, -1074)
        } else {
            (frac | (1u64 << 52), exp - 1075)
        };
        let tz = m.trailing_zeros() as i64;
        m >>= tz;
        e += tz;
        emin = emin.min(e);
        parts.push((m, e, neg));
    }
    if emin == i64::MAX {
        return Some(IPoly(Vec::new()));
    }
    Some(IPoly::trimmed(
        parts
            .into_iter()
            .map(|(m, e, neg)| {
                if m == 0 {
                    return BigInt::zero();
                }
                let v = BigInt::from(m) << ((e - emin) as usize);
                if neg { -v } else { v }
            })
            .collect(),
    ))
}

/// The largest coefficient's bit length of `p`.
pub fn max_bits(p: &IPoly) -> u64 {
    p.0.iter().map(|c| c.bits()).max().unwrap_or(0)
}

/// −(positive multiple of f mod g), made primitive: the next element of a Sturm sequence.
fn neg_prem(f: &IPoly, g: &IPoly) -> IPoly {
    let dg = g.degree().expect("divisor is non-zero");
    let Some(df) = f.degree() else {
        return IPoly(Vec::new());
    };
    if df < dg {
        let r: Vec<BigInt> = f.0.iter().map(|c| -c).collect();
        return IPoly::trimmed(r).primitive();
    }
    let lg = g.lead().clone();
    let mut r = f.0.clone();
    let mut steps = 0u32;
    for k in (dg..=df).rev() {
        let top = r[k].clone();
        for x in r.iter_mut().take(k + 1) {
            *x *= &lg;
        }
        if !top.is_zero() {
            for (j, gj) in g.0.iter().enumerate() {
                r[k - dg + j] -= &top * gj;
            }
        }
        r[k] = BigInt::zero();
        steps += 1;
        r.truncate(k);
        // Keep the numbers small as we go: a positive content never changes a sign.
        if steps.is_multiple_of(4) {
            let t = IPoly::trimmed(r.clone()).primitive();
            r = t.0;
            r.resize(k, BigInt::zero());
        }
    }
    // r = lg^steps · f mod g (up to a positive factor); make the factor positive.
    let flip = lg.is_negative() && steps % 2 == 1;
    let r: Vec<BigInt> = if flip {
        r
    } else {
        r.into_iter().map(|c| -c).collect()
    };
    IPoly::trimmed(r).primitive()
}

/// The generalised Sturm sequence f0, f1, −rem(f0, f1), … up to the last non-zero element.
fn sturm_chain(f0: IPoly, f1: IPoly) -> Vec<IPoly> {
    let mut chain = vec![f0.primitive()];
    if f1.is_zero() {
        return chain;
    }
    chain.push(f1.primitive());
    loop {
        let n = chain.len();
        let next = neg_prem(&chain[n - 2], &chain[n - 1]);
        if next.is_zero() {
            return chain;
        }
        chain.push(next);
    }
}

fn variations(signs: impl Iterator<Item = i8>) -> i64 {
    let mut last = 0i8;
    let mut v = 0;
    for s in signs.filter(|s| *s != 0) {
        if last != 0 && s != last {
            v += 1;
        }
        last = s;
    }
    v
}

/// gcd of two integer polynomials (primitive, positive leading coefficient).
fn gcd(a: &IPoly, b: &IPoly) -> IPoly {
    if b.is_zero() {
        return a.clone().primitive();
    }
    let chain = sturm_chain(a.clone(), b.clone());
    let g = chain.last().expect("chain is non-empty").clone();
    if g.lead().is_negative() {
        IPoly(g.0.into_iter().map(|c| -c).collect())
    } else {
        g
    }
}

/// Distinct real roots of `h` in (−∞, 0) (h(0) ≠ 0).
fn distinct_negative_roots(h: &IPoly) -> usize {
    if h.degree().is_none_or(|d| d == 0) {
        return 0;
    }
    let chain = sturm_chain(h.clone(), h.derivative());
    let v_minf = variations(chain.iter().map(|f| f.sign_at_infinity(false)));
    let v_zero = variations(chain.iter().map(|f| f.sign_at_zero()));
    (v_minf - v_zero).max(0) as usize
}

/// Exact root counts of a polynomial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExactCounts {
    /// Roots in the open right half-plane.
    pub rhp: usize,
    /// Roots on the imaginary axis, the origin excluded.
    pub imag: usize,
    /// Some root on the imaginary axis (origin excluded) is repeated.
    pub repeated_imag: bool,
}

/// Why an exact count was not attempted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExactRefusal {
    /// The [`cost`] is above [`EXACT_BUDGET`].
    TooCostly {
        /// The [`cost`] of the polynomial.
        cost: f64,
    },
    /// A coefficient is not finite, or the constant coefficient is zero.
    NotApplicable,
}

/// Exact counts of the polynomial with ascending f64 coefficients `c`, whose constant
/// coefficient must be non-zero (remove roots at the origin first).
pub fn root_counts(c: &[f64]) -> Result<ExactCounts, ExactRefusal> {
    let p = from_f64(c).ok_or(ExactRefusal::NotApplicable)?;
    let Some(n) = p.degree() else {
        return Err(ExactRefusal::NotApplicable);
    };
    if p.0[0].is_zero() {
        return Err(ExactRefusal::NotApplicable);
    }
    let cost = cost(n, max_bits(&p));
    if cost > EXACT_BUDGET {
        return Err(ExactRefusal::TooCostly { cost });
    }
    if n == 0 {
        return Ok(ExactCounts {
            rhp: 0,
            imag: 0,
            repeated_imag: false,
        });
    }
    // p(jω) = A(ω) + j·B(ω): j^k = (−1)^(k/2) for even k, j·(−1)^((k−1)/2) for odd k.
    let mut a = vec![BigInt::zero(); n + 1];
    let mut b = vec![BigInt::zero(); n + 1];
    for (k, ck) in p.0.iter().enumerate() {
        let neg = (k / 2) % 2 == 1;
        let v = if neg { -ck } else { ck.clone() };
        if k % 2 == 0 { a[k] = v } else { b[k] = v }
    }
    let (a, b) = (IPoly::trimmed(a), IPoly::trimmed(b));
    // deg f0 = n > deg f1; the index of f1/f0 is V(−∞) − V(+∞).
    let even = n % 2 == 0;
    let (f0, f1) = if even { (a, b) } else { (b, a) };
    let chain = sturm_chain(f0, f1);
    let index = variations(chain.iter().map(|f| f.sign_at_infinity(false)))
        - variations(chain.iter().map(|f| f.sign_at_infinity(true)));
    // n_L − n_R of q = p/g: −I(B/A) for even n, I(A/B) for odd n.
    let diff = if even { -index } else { index };
    let g = chain.last().expect("chain is non-empty");
    let dg = g.degree().unwrap_or(0);
    let dq = (n - dg) as i64;
    let nr_q = (dq - diff) / 2;
    // G(ω) = g(jω) ∝ h(−ω²): h_m = (−1)^m G_2m.
    let mut h = Vec::with_capacity(dg / 2 + 1);
    for (k, c) in g.0.iter().enumerate() {
        if k % 2 == 1 {
            if !c.is_zero() {
                // Cannot happen for p(0) ≠ 0: g(s) is even.
                return Err(ExactRefusal::NotApplicable);
            }
            continue;
        }
        h.push(if (k / 2) % 2 == 1 { -c } else { c.clone() });
    }
    let h = IPoly::trimmed(h);
    let dh = h.degree().unwrap_or(0);
    let mut negative = 0;
    let mut repeated = false;
    let mut hk = h;
    let mut level = 0;
    while hk.degree().is_some_and(|d| d >= 1) {
        let k = distinct_negative_roots(&hk);
        if level >= 1 && k > 0 {
            repeated = true;
        }
        negative += k;
        let dk = hk.derivative();
        hk = gcd(&hk, &dk);
        level += 1;
    }
    Ok(ExactCounts {
        rhp: nr_q.max(0) as usize + (dh - negative),
        imag: 2 * negative,
        repeated_imag: repeated,
    })
}

/// Number of distinct real roots of the polynomial with ascending f64 coefficients `c` in
/// the open interval (0, ∞), exactly; `None` when over [`EXACT_BUDGET`] or not finite.
pub fn distinct_positive_roots(c: &[f64]) -> Option<usize> {
    let p = from_f64(c)?;
    let n = p.degree()?;
    if n == 0 {
        return Some(0);
    }
    if cost(n, max_bits(&p)) > EXACT_BUDGET {
        return None;
    }
    // Roots at 0 are not in (0, ∞): divide them out (exact shift).
    let z = p.0.iter().take_while(|c| c.is_zero()).count();
    let p = IPoly(p.0[z..].to_vec());
    if p.degree() == Some(0) {
        return Some(0);
    }
    let chain = sturm_chain(p.clone(), p.derivative());
    let v_zero = variations(chain.iter().map(|f| f.sign_at_zero()));
    let v_pinf = variations(chain.iter().map(|f| f.sign_at_infinity(true)));
    Some((v_zero - v_pinf).max(0) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(desc: &[f64]) -> ExactCounts {
        let asc: Vec<f64> = desc.iter().rev().copied().collect();
        root_counts(&asc).unwrap()
    }

    #[test]
    fn from_f64_is_exact() {
        let p = from_f64(&[0.5, 3.0, -0.125]).unwrap();
        // ×8: 4, 24, −1.
        assert_eq!(
            p.0,
            vec![BigInt::from(4), BigInt::from(24), BigInt::from(-1)]
        );
    }

    #[test]
    fn textbook_counts() {
        // (s+1)(s+2)(s+3): stable.
        assert_eq!(counts(&[1.0, 6.0, 11.0, 6.0]).rhp, 0);
        // (s−1)(s²+s+1) = s³ − 1: one RHP root.
        let c = counts(&[1.0, 0.0, 0.0, -1.0]);
        assert_eq!((c.rhp, c.imag), (1, 0));
        // s⁴ + 5s² + 4 = (s²+1)(s²+4): four axis roots.
        let c = counts(&[1.0, 0.0, 5.0, 0.0, 4.0]);
        assert_eq!((c.rhp, c.imag, c.repeated_imag), (0, 4, false));
        // (s²+1)²: repeated.
        let c = counts(&[1.0, 0.0, 2.0, 0.0, 1.0]);
        assert_eq!((c.rhp, c.imag, c.repeated_imag), (0, 4, true));
        // (s²−1)(s+2): real symmetric pair ±1 → 1 RHP.
        let c = counts(&[1.0, 2.0, -1.0, -2.0]);
        assert_eq!((c.rhp, c.imag), (1, 0));
        // s⁴ + 1: roots at 45°, 135°, …: 2 RHP.
        let c = counts(&[1.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!((c.rhp, c.imag), (2, 0));
        // Zero in the first column: s⁴ + s³ + 2s² + 2s + 3 has 2 RHP roots.
        let c = counts(&[1.0, 1.0, 2.0, 2.0, 3.0]);
        assert_eq!((c.rhp, c.imag), (2, 0));
    }

    #[test]
    fn positive_roots() {
        // (x−1)(x−2)(x+3) = x³ − 7x + 6.
        assert_eq!(distinct_positive_roots(&[6.0, -7.0, 0.0, 1.0]), Some(2));
        // (x−1)²: one distinct.
        assert_eq!(distinct_positive_roots(&[1.0, -2.0, 1.0]), Some(1));
        assert_eq!(distinct_positive_roots(&[1.0, 1.0]), Some(0));
    }

    /// The crossing counts of three loops worked by hand (N, D ascending; x = ω²).
    #[test]
    fn crossing_counts_by_hand() {
        let counts = |n: &[f64], d: &[f64]| crossing_polys(n, d).unwrap().counts();
        // 2/(s + 1)³: gain 4 − (1 + x)³, one positive root; phase Im(N·D̄)/ω = 2x − 6
        // (D(jω) = 1 − 3x + jω(3 − x)), one: the phase crossover ω = √3.
        let c = counts(&[2.0], &[1.0, 3.0, 3.0, 1.0]);
        assert_eq!((c.gain, c.phase), (Some(1), Some(1)));
        // 1/(s² + 1): D(jω) = 1 − x is real, the phase polynomial is identically zero;
        // gain 1 − (1 − x)² = x(2 − x): one positive root.
        let c = counts(&[1.0], &[1.0, 0.0, 1.0]);
        assert_eq!((c.gain, c.phase), (Some(1), None));
        // (s + 2)/(s² + 1): phase (1 − x), whose root x = 1 is the axis pole (a root of
        // |D|² = (1 − x)²), not a crossing; gain 3 + 3x − x², one positive root.
        let c = counts(&[2.0, 1.0], &[1.0, 0.0, 1.0]);
        assert_eq!((c.gain, c.phase), (Some(1), Some(0)));
        // The floating-point certification agrees where it answers (not at the axis pole).
        assert_eq!(
            float_crossing_counts(&[2.0], &[1.0, 3.0, 3.0, 1.0]),
            Some(counts(&[2.0], &[1.0, 3.0, 3.0, 1.0]))
        );
    }
}

/// Exact integer forms of the two crossing polynomials of an open loop N/D, in x = ω²:
/// `gain` = |N(jω)|² − |D(jω)|², `phase` = Im(N(jω)·D(−jω))/ω, and `singular` =
/// |N(jω)|²·|D(jω)|² (its positive roots are the axis poles and zeros, where the phase
/// polynomial vanishes without a crossing). N and D are scaled by one common power of two,
/// so the signs are those of the f64 loop as stored.
#[derive(Debug, Clone)]
pub struct CrossingPolys {
    /// |N|² − |D|² in x.
    pub gain: IPoly,
    /// Im(N·conj D)/ω in x.
    pub phase: IPoly,
    /// |N|²·|D|² in x.
    pub singular: IPoly,
}

impl CrossingPolys {
    /// The crossings they count, exactly (Sturm sequences on big integers): the distinct
    /// positive roots of `gain` ([`distinct_positive`]) and those of `phase` that are not
    /// roots of `singular` ([`distinct_positive_not_in`]); `None` for a polynomial that is
    /// identically zero.
    pub fn counts(&self) -> CrossingCounts {
        CrossingCounts {
            gain: (!self.gain.is_zero()).then(|| distinct_positive(&self.gain)),
            phase: (!self.phase.is_zero())
                .then(|| distinct_positive_not_in(&self.phase, &self.singular)),
        }
    }

    /// [`counts`](Self::counts), the phase roots inside `windows` (open intervals of x
    /// around the frequencies of poles and zeros within rounding of the imaginary axis)
    /// not counted either ([`distinct_positive_not_in_outside`]).
    pub fn counts_excluding(&self, windows: &[(f64, f64)]) -> CrossingCounts {
        CrossingCounts {
            gain: (!self.gain.is_zero()).then(|| distinct_positive(&self.gain)),
            phase: (!self.phase.is_zero())
                .then(|| distinct_positive_not_in_outside(&self.phase, &self.singular, windows)),
        }
    }
}

fn mul(a: &[BigInt], b: &[BigInt]) -> Vec<BigInt> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut r = vec![BigInt::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        if x.is_zero() {
            continue;
        }
        for (j, y) in b.iter().enumerate() {
            r[i + j] += x * y;
        }
    }
    r
}

fn mirror(p: &[BigInt]) -> Vec<BigInt> {
    p.iter()
        .enumerate()
        .map(|(k, c)| if k % 2 == 1 { -c } else { c.clone() })
        .collect()
}

/// p(s)·p(−s) on s = jω as a polynomial in x = ω².
fn abs2(p: &[BigInt]) -> Vec<BigInt> {
    mul(p, &mirror(p))
        .into_iter()
        .step_by(2)
        .enumerate()
        .map(|(m, c)| if m % 2 == 1 { -c } else { c })
        .collect()
}

fn sub(a: &[BigInt], b: &[BigInt]) -> Vec<BigInt> {
    (0..a.len().max(b.len()))
        .map(|k| {
            let x = a.get(k).cloned().unwrap_or_default();
            let y = b.get(k).cloned().unwrap_or_default();
            x - y
        })
        .collect()
}

/// The crossing polynomials of N/D (ascending f64 coefficients), or `None` when a
/// coefficient is not finite or the result is over [`EXACT_BUDGET`].
pub fn crossing_polys(n: &[f64], d: &[f64]) -> Option<CrossingPolys> {
    let mut all = n.to_vec();
    all.extend_from_slice(d);
    let joint = from_f64(&all)?;
    let mut c = joint.0;
    c.resize(n.len() + d.len(), BigInt::zero());
    let (ni, di) = c.split_at(n.len());
    let deg = n.len().max(d.len()).saturating_sub(1);
    let bits = ni.iter().chain(di).map(|x| x.bits()).max().unwrap_or(1);
    // The crossing polynomials have degree ≤ deg and coefficients of about 2·bits.
    if cost(deg, 2 * bits) > EXACT_BUDGET {
        return None;
    }
    let gain = IPoly::trimmed(sub(&abs2(ni), &abs2(di)));
    let m = mul(ni, &mirror(di));
    let phase: Vec<BigInt> = m
        .iter()
        .enumerate()
        .skip(1)
        .step_by(2)
        .map(|(k, v)| if (k / 2) % 2 == 1 { -v } else { v.clone() })
        .collect();
    let singular = IPoly::trimmed(mul(&abs2(ni), &abs2(di)));
    Some(CrossingPolys {
        gain,
        phase: IPoly::trimmed(phase),
        singular,
    })
}

/// Distinct roots of `p` in (0, ∞), exactly (`p` non-zero).
pub fn distinct_positive(p: &IPoly) -> usize {
    let z = p.0.iter().take_while(|c| c.is_zero()).count();
    let p = IPoly(p.0[z..].to_vec());
    if p.degree().is_none_or(|d| d == 0) {
        return 0;
    }
    let chain = sturm_chain(p.clone(), p.derivative());
    let v_zero = variations(chain.iter().map(|f| f.sign_at_zero()));
    let v_pinf = variations(chain.iter().map(|f| f.sign_at_infinity(true)));
    (v_zero - v_pinf).max(0) as usize
}

/// Distinct roots of `p` in (0, ∞) that are not roots of `q` (both non-zero).
pub fn distinct_positive_not_in(p: &IPoly, q: &IPoly) -> usize {
    let g = gcd(p, q);
    distinct_positive(p) - distinct_positive(&g).min(distinct_positive(p))
}

/// Distinct roots of `p` in (0, ∞) that are neither roots of `q` nor inside one of the
/// `windows` (open intervals (lo, hi) of positive f64 values, exact dyadic rationals):
/// [`distinct_positive_not_in`] less the roots of `p` in the windows that `q` does not
/// share.
pub fn distinct_positive_not_in_outside(p: &IPoly, q: &IPoly, windows: &[(f64, f64)]) -> usize {
    let g = gcd(p, q);
    let mut n = distinct_positive(p) - distinct_positive(&g).min(distinct_positive(p));
    for (lo, hi) in merged(windows) {
        let inside = distinct_in(p, lo, hi).saturating_sub(distinct_in(&g, lo, hi));
        n = n.saturating_sub(inside);
    }
    n
}

/// The valid windows (0 < lo < hi < ∞) of `w`, sorted and overlapping ones merged.
fn merged(w: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = w
        .iter()
        .copied()
        .filter(|(lo, hi)| lo.is_finite() && hi.is_finite() && *lo > 0.0 && lo < hi)
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(v.len());
    for (lo, hi) in v {
        match out.last_mut() {
            Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
            _ => out.push((lo, hi)),
        }
    }
    out
}

/// x = m·2^e exactly (x finite).
fn dyadic(x: f64) -> (BigInt, i64) {
    if x == 0.0 {
        return (BigInt::zero(), 0);
    }
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), exp - 1075)
    };
    let m = BigInt::from(m);
    (if x < 0.0 { -m } else { m }, e)
}

/// The sign of p(x), exactly (x finite): with x = m·2^e and e < 0, 2^(−e·n)·p(x) =
/// Σ c_i·m^i·2^(−e·(n − i)) is an integer of the same sign, by Horner's scheme.
fn sign_at(p: &IPoly, x: f64) -> i8 {
    let Some(n) = p.degree() else { return 0 };
    let (m, e) = dyadic(x);
    let (m, k) = if e >= 0 {
        (m << (e as usize), 0usize)
    } else {
        (m, (-e) as usize)
    };
    let mut acc = p.0[n].clone();
    for i in (0..n).rev() {
        acc = acc * &m + (&p.0[i] << (k * (n - i)));
    }
    if acc.is_positive() {
        1
    } else if acc.is_negative() {
        -1
    } else {
        0
    }
}

/// Distinct roots of `p` in the open interval (lo, hi), 0 < lo < hi finite: Sturm's
/// theorem, V(lo) − V(hi) counting the roots in (lo, hi], an end that is a root moved
/// outwards by one ulp (a root at hi is then inside; the windows are tiny, so a root of
/// `p` at an end is one the window is meant to hold).
fn distinct_in(p: &IPoly, mut lo: f64, mut hi: f64) -> usize {
    if p.degree().is_none_or(|d| d == 0) {
        return 0;
    }
    for _ in 0..4 {
        if sign_at(p, lo) == 0 {
            lo = lo.next_down();
        }
        if sign_at(p, hi) == 0 {
            hi = hi.next_up();
        }
    }
    let chain = sturm_chain(p.clone(), p.derivative());
    let v = |x: f64| variations(chain.iter().map(|f| sign_at(f, x)));
    (v(lo) - v(hi)).max(0) as usize
}

/// Whether `p` is the zero polynomial.
pub fn is_zero(p: &IPoly) -> bool {
    p.is_zero()
}

// ---------------------------------------------------------------------------------------
// Certified floating-point counts: the fast path in front of the integer Sturm sequences.
//
// The crossing polynomials are formed in interval arithmetic (every operation rounded
// outwards by one ulp each way, an exact zero kept exact), so each interval holds the exact
// coefficient of the polynomial `crossing_polys` would form, up to the same positive power
// of two. Their positive roots are then isolated by Descartes' rule of signs with bisection
// (Vincent–Collins–Akritas): a sub-interval is decided only when every coefficient of its
// transformed polynomial has a certain sign and the sign variations are 0 (no root) or 1
// (exactly one, simple); a split point is used only where the sign of the polynomial is
// certain. A multiple root, a root too close to a split point or coefficients lost to
// rounding leave the count undecided (`None`), and the caller falls back to the exact path.
// ---------------------------------------------------------------------------------------

/// A closed interval [lo, hi] holding an exact real value; [−∞, ∞] when nothing is known.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Iv {
    lo: f64,
    hi: f64,
}

impl Iv {
    const ZERO: Iv = Iv { lo: 0.0, hi: 0.0 };

    fn point(x: f64) -> Iv {
        if x.is_finite() {
            Iv { lo: x, hi: x }
        } else {
            Iv::unknown()
        }
    }

    fn unknown() -> Iv {
        Iv {
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        }
    }

    /// [lo, hi] computed in round-to-nearest, widened by one ulp each way (the rounding
    /// error of one operation is at most half an ulp).
    fn widened(lo: f64, hi: f64) -> Iv {
        if lo.is_finite() && hi.is_finite() {
            Iv {
                lo: lo.next_down(),
                hi: hi.next_up(),
            }
        } else {
            Iv::unknown()
        }
    }

    fn is_exact_zero(self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }

    fn add(self, o: Iv) -> Iv {
        if o.is_exact_zero() {
            self
        } else if self.is_exact_zero() {
            o
        } else {
            Iv::widened(self.lo + o.lo, self.hi + o.hi)
        }
    }

    fn neg(self) -> Iv {
        Iv {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    fn mul(self, o: Iv) -> Iv {
        if self.is_exact_zero() || o.is_exact_zero() {
            return Iv::ZERO;
        }
        let c = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if c.iter().any(|x| x.is_nan()) {
            return Iv::unknown();
        }
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Iv::widened(lo, hi)
    }

    /// The certain sign, `None` when the interval holds values of both signs.
    fn sign(self) -> Option<i8> {
        if self.lo > 0.0 {
            Some(1)
        } else if self.hi < 0.0 {
            Some(-1)
        } else if self.is_exact_zero() {
            Some(0)
        } else {
            None
        }
    }
}

fn iv_mul(a: &[Iv], b: &[Iv]) -> Vec<Iv> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut r = vec![Iv::ZERO; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            r[i + j] = r[i + j].add(x.mul(*y));
        }
    }
    r
}

fn iv_mirror(p: &[Iv]) -> Vec<Iv> {
    p.iter()
        .enumerate()
        .map(|(k, c)| if k % 2 == 1 { c.neg() } else { *c })
        .collect()
}

/// p(s)·p(−s) on s = jω as a polynomial in x = ω², in intervals.
fn iv_abs2(p: &[Iv]) -> Vec<Iv> {
    iv_mul(p, &iv_mirror(p))
        .into_iter()
        .step_by(2)
        .enumerate()
        .map(|(m, c)| if m % 2 == 1 { c.neg() } else { c })
        .collect()
}

/// The coefficients of p(1 + x) (in place, Horner-like Taylor shift).
fn iv_taylor_shift1(a: &mut [Iv]) {
    let n = a.len();
    for i in 0..n.saturating_sub(1) {
        for j in (i..n - 1).rev() {
            a[j] = a[j].add(a[j + 1]);
        }
    }
}

/// Multiplied by the power of two that brings the largest magnitude near 1 (exact, up to
/// the outward rounding of `mul`), so that repeated halving neither underflows nor overflows.
fn iv_normalise(a: &mut [Iv]) {
    let big = a
        .iter()
        .fold(0.0_f64, |m, c| m.max(c.lo.abs()).max(c.hi.abs()));
    if !(big.is_finite() && big > 0.0) {
        return;
    }
    let e = -crate::poly::frexp(big).1;
    if e == 0 {
        return;
    }
    let f = Iv::point(crate::poly::ldexp(1.0, e.clamp(-1000, 1000)));
    for c in a.iter_mut() {
        *c = c.mul(f);
    }
}

/// Sign variations of a sequence of interval coefficients; `None` if a sign is uncertain.
fn iv_variations(a: &[Iv]) -> Option<i64> {
    let mut signs = Vec::with_capacity(a.len());
    for c in a {
        signs.push(c.sign()?);
    }
    Some(variations(signs.into_iter()))
}

/// The Descartes bisection's limits: nodes per polynomial and bisection depth. Well-separated
/// roots of a well-conditioned polynomial are isolated in a few dozen nodes.
const VCA_NODES: usize = 2000;
const VCA_DEPTH: u32 = 80;

/// Distinct roots in (0, 1) of q (q(0) and q(1) of certain, non-zero sign); `None` when not
/// certified within the budget.
fn vca01(q: &[Iv], depth: u32, nodes: &mut usize) -> Option<usize> {
    *nodes += 1;
    if *nodes > VCA_NODES || depth > VCA_DEPTH {
        return None;
    }
    // Descartes' test: (1 + x)^n q(1/(1 + x)) maps (0, 1) onto (0, ∞).
    let mut t: Vec<Iv> = q.iter().rev().copied().collect();
    iv_taylor_shift1(&mut t);
    match iv_variations(&t) {
        Some(0) => return Some(0),
        Some(1) => return Some(1),
        _ => {}
    }
    // Halves: q(x/2) on (0, 1) and q((1 + x)/2) on (0, 1).
    let mut left: Vec<Iv> = q
        .iter()
        .enumerate()
        .map(|(k, c)| c.mul(Iv::point(crate::poly::ldexp(1.0, -(k as i64)))))
        .collect();
    iv_normalise(&mut left);
    let mut right = left.clone();
    iv_taylor_shift1(&mut right);
    // The midpoint q(1/2) is right's constant coefficient.
    let mid = right.first().copied().unwrap_or(Iv::ZERO).sign()?;
    if mid == 0 {
        // A root at the midpoint; it may be the only root a Descartes test could not
        // separate from its neighbours only exactly, so leave it to the exact path.
        return None;
    }
    let a = vca01(&left, depth + 1, nodes)?;
    let b = vca01(&right, depth + 1, nodes)?;
    Some(a + b)
}

/// Distinct roots in (0, ∞) of the interval polynomial `p` (ascending), certified, or `None`.
/// `Some(None)`: p is exactly the zero polynomial.
fn certified_distinct_positive(p: &[Iv]) -> Option<Option<usize>> {
    let mut p: Vec<Iv> = p.to_vec();
    while p.last().is_some_and(|c| c.is_exact_zero()) {
        p.pop();
    }
    if p.is_empty() {
        return Some(None);
    }
    // Roots at x = 0 are not positive.
    let z = p.iter().take_while(|c| c.is_exact_zero()).count();
    let mut p = p.split_off(z);
    if p.len() == 1 {
        return p[0].sign().map(|_| Some(0));
    }
    iv_normalise(&mut p);
    if p[0].sign()? == 0 || p.last().copied()?.sign()? == 0 {
        return None;
    }
    // (0, ∞) = (0, 1) ∪ {1} ∪ (1, ∞); x ↦ 1/x maps (1, ∞) onto (0, 1).
    let at_one = p.iter().fold(Iv::ZERO, |s, c| s.add(*c)).sign()?;
    if at_one == 0 {
        return None;
    }
    let mut nodes = 0;
    let low = vca01(&p, 0, &mut nodes)?;
    let rev: Vec<Iv> = p.iter().rev().copied().collect();
    let high = vca01(&rev, 0, &mut nodes)?;
    Some(Some(low + high))
}

/// The counts of distinct positive roots of the crossing polynomials: exactly
/// ([`CrossingPolys::counts`]) or certified in floating point ([`float_crossing_counts`]),
/// which agree wherever the latter answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CrossingCounts {
    /// Distinct positive roots of the gain polynomial; `None` when it is identically zero.
    pub gain: Option<usize>,
    /// Distinct positive roots of the phase polynomial that are not roots of the singular
    /// one; `None` when the phase polynomial is identically zero.
    pub phase: Option<usize>,
}

/// The counts [`distinct_positive`] (gain) and [`distinct_positive_not_in`] (phase, singular)
/// give on [`crossing_polys`] of N/D, certified in interval arithmetic without big integers;
/// `None` when the floating-point certification does not decide them (a multiple or nearly
/// multiple root, a pole or zero on the imaginary axis, coefficients lost to rounding), and
/// the exact path must be taken. Whenever it answers, it agrees with the exact counts.
pub fn float_crossing_counts(n: &[f64], d: &[f64]) -> Option<CrossingCounts> {
    if n.iter().chain(d).any(|c| !c.is_finite()) {
        return None;
    }
    let ni: Vec<Iv> = n.iter().map(|&c| Iv::point(c)).collect();
    let di: Vec<Iv> = d.iter().map(|&c| Iv::point(c)).collect();
    let (an, ad) = (iv_abs2(&ni), iv_abs2(&di));
    let len = an.len().max(ad.len());
    let gain: Vec<Iv> = (0..len)
        .map(|k| {
            let x = an.get(k).copied().unwrap_or(Iv::ZERO);
            let y = ad.get(k).copied().unwrap_or(Iv::ZERO);
            x.add(y.neg())
        })
        .collect();
    let phase: Vec<Iv> = iv_mul(&ni, &iv_mirror(&di))
        .into_iter()
        .enumerate()
        .skip(1)
        .step_by(2)
        .map(|(k, v)| if (k / 2) % 2 == 1 { v.neg() } else { v })
        .collect();
    let gain = certified_distinct_positive(&gain)?;
    let phase = certified_distinct_positive(&phase)?;
    if phase.is_some_and(|p| p > 0) {
        // The singular roots (axis poles and zeros) would have to be excluded: certify
        // there are none, i.e. neither |N|² nor |D|² has a positive root.
        for a in [&an, &ad] {
            if certified_distinct_positive(a)? != Some(0) {
                return None;
            }
        }
    }
    Some(CrossingCounts { gain, phase })
}

/// The magnitudes of the roots of `p` as its Newton polygon estimates them, as log2|x|: one
/// per edge of the upper convex hull of the points (k, log2|p_k|), the slope of the edge
/// (the roots of a polynomial lie in annuli around these, within a factor of about twice
/// the degree). Empty for a polynomial with fewer than two non-zero coefficients.
pub fn newton_log2_scales(p: &IPoly) -> Vec<f64> {
    // log2|p_k| to within a bit: the bit length (a root scale estimate needs no more).
    let pts: Vec<(f64, f64)> =
        p.0.iter()
            .enumerate()
            .filter(|(_, c)| !c.is_zero())
            .map(|(k, c)| (k as f64, c.bits() as f64))
            .collect();
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for &q in &pts {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // Drop b when it lies on or below the segment a–q.
            if (b.1 - a.1) * (q.0 - a.0) <= (q.1 - a.1) * (b.0 - a.0) {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(q);
    }
    hull.windows(2)
        .map(|w| (w[0].1 - w[1].1) / (w[1].0 - w[0].0))
        .collect()
}
