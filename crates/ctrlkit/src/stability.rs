//! Stability: Hurwitz matrix and minors, the Routh array with its
//! special cases, critical gains and minimum damping, and steady-state errors by the
//! final-value theorem.
//!
//! Physical plants often have tiny coefficients (a cubic with a3 ≈ 3e-7, say), and raw
//! determinants of their Hurwitz matrices underflow into meaninglessness, so every test runs on a *normalised* polynomial: divided by
//! its leading coefficient and frequency-scaled s = α·z with α a power of two (exact in
//! binary), chosen so the coefficients are O(1). Neither step moves a root across the
//! imaginary axis, so the verdict is that of the original polynomial.

use crate::C64;
use crate::error::{Error, InputError, Result};
use crate::poly::Poly;
use crate::tf::{DcGain, Tf};

/// A Hurwitz minor or Routh entry is treated as zero when its magnitude is at most this
/// fraction of the size of the terms it was computed from (for a minor: see
/// [`leading_minors`]; for a Routh entry: the larger of the two products it subtracts).
pub const ZERO_REL_TOL: f64 = 1e-9;

/// The ε of the Routh ε method, relative to the largest entry of the row above.
pub const ROUTH_EPSILON_REL: f64 = 1e-9;

/// The polynomial is frequency-scaled only if its monic coefficients span more than this
/// ratio; textbook polynomials with O(1) coefficients are analysed as given.
pub const SCALE_SPREAD_LIMIT: f64 = 1e3;

/// How a polynomial was normalised before analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalization {
    /// The normalised polynomial q(z) = p(α·z)/(a_n·α^n), monic.
    pub poly: Poly,
    /// α = 2^exponent.
    pub exponent: i64,
    /// α, the frequency unit of z: s = α·z.
    pub alpha: f64,
    /// The leading coefficient a_n that p was divided by.
    pub leading: f64,
}

/// Normalise `p`: monic, and frequency-scaled when its coefficients span more than
/// [`SCALE_SPREAD_LIMIT`]. The scale is the power of two nearest the geometric mean of the
/// root magnitudes, α ≈ |a_m/a_n|^(1/(n−m)) (a_m the lowest non-zero coefficient), which
/// makes the first and last coefficients O(1).
pub fn normalize(p: &Poly) -> Result<Normalization> {
    let Some(n) = p.degree() else {
        return Err(Error::Input(InputError::ZeroPolynomial {
            what: "stability analysis",
        }));
    };
    let leading = p.leading();
    let c = p.coeffs();
    let (mut max, mut min) = (0.0_f64, f64::INFINITY);
    for x in c.iter().filter(|x| **x != 0.0) {
        max = max.max(x.abs());
        min = min.min(x.abs());
    }
    let m = p.zero_roots();
    // max/min can overflow to +inf (1e-300 … 1e300): that too means "scale".
    let exponent = if max / min > SCALE_SPREAD_LIMIT && n > m {
        let log2_alpha = (c[m].abs().log2() - leading.abs().log2()) / (n - m) as f64;
        log2_alpha.round().clamp(-1020.0, 1020.0) as i64
    } else {
        0
    };
    let poly = p.monic_scaled(exponent);
    // The scaled coefficients are exact up to one rounding unless they leave the f64 range
    // (roots or coefficient ratios beyond 2^±1023 after the best power-of-two scale).
    let lost = c
        .iter()
        .zip(poly.coeffs())
        .position(|(a, b)| !b.is_finite() || (*a != 0.0 && *b == 0.0));
    if let Some(k) = lost {
        return Err(Error::Input(InputError::OutOfRange {
            what: format!("polynomial coefficient of s^{k} ({:e})", c[k]),
            reason: "its ratio to the leading coefficient leaves the f64 range even after the best power-of-two frequency scaling (roots or root ratios beyond about 1e±600): not analysable in f64".into(),
        }));
    }
    Ok(Normalization {
        poly,
        exponent,
        alpha: 2f64.powi(exponent as i32),
        leading,
    })
}

/// The Hurwitz matrix for a polynomial of degree n: H_ij = a_{n−2j+i} (1-based,
/// a_k the coefficient of s^k, zero outside 0..=n). Rows are returned top to bottom.
pub fn hurwitz_matrix(p: &Poly) -> Vec<Vec<f64>> {
    let n = p.degree().unwrap_or(0);
    (1..=n)
        .map(|i| {
            (1..=n)
                .map(|j| {
                    let k = n as i64 - 2 * j as i64 + i as i64;
                    if (0..=n as i64).contains(&k) {
                        p.coeff(k as usize)
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect()
}

/// A number m·2^e kept apart so that a Hurwitz minor of a high-degree polynomial (a product
/// of many pivots) never overflows or underflows: 0.5 ≤ |m| < 1, or m = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Split {
    /// Mantissa.
    pub m: f64,
    /// Binary exponent.
    pub e: i64,
}

impl Split {
    /// A minor that floating point could not compute ([`leading_minors_split`]).
    pub const NOT_COMPUTABLE: Split = Split { m: f64::NAN, e: 0 };

    /// Whether this is a computed minor (not [`Split::NOT_COMPUTABLE`]).
    pub fn is_computed(self) -> bool {
        self.m.is_finite()
    }

    fn new(x: f64) -> Split {
        let (m, e) = crate::poly::frexp(x);
        Split { m, e }
    }
    fn mul(self, x: f64) -> Split {
        let (m, e) = crate::poly::frexp(self.m * x);
        Split { m, e: e + self.e }
    }
    /// The value as an f64 (±inf or 0 when out of range).
    pub fn value(self) -> f64 {
        crate::poly::ldexp(self.m, self.e)
    }
    /// Whether [`Split::value`] is exact in range (neither overflowed nor underflowed).
    pub fn in_range(self) -> bool {
        self.m == 0.0 || (-1021..=1024).contains(&self.e)
    }
    /// (d, k) with the value = d·10^k, 1 ≤ |d| < 10 (d = 0 for zero): for printing minors
    /// beyond the f64 range.
    pub fn decimal(self) -> (f64, i64) {
        if self.m == 0.0 {
            return (0.0, 0);
        }
        let l = self.m.abs().log10() + self.e as f64 * std::f64::consts::LOG10_2;
        let k = l.floor();
        let d = 10f64.powf(l - k).clamp(1.0, 9.999_999_999_999_998);
        (d.copysign(self.m), k as i64)
    }
}

/// The leading principal minors Δ1..Δn of `h`, each with the scale against which
/// [`ZERO_REL_TOL`] judges it to be zero (as f64: ±inf or 0 where a high-degree minor
/// leaves the range; [`leading_minors_split`] keeps them exact in range).
pub fn leading_minors(h: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let (minors, rel) = leading_minors_split(h);
    let values: Vec<f64> = minors.iter().map(|m| m.value()).collect();
    let scales = values
        .iter()
        .zip(&rel)
        .map(|(&v, &r)| if r != 0.0 { v / r } else { v.abs() })
        .collect();
    (values, scales)
}

/// The leading principal minors Δ1..Δn of `h` as [`Split`] numbers, and Δk/scale_k.
///
/// One Gaussian elimination without pivoting gives every leading minor at once,
/// Δk = Δ(k−1)·u_kk; its pivots u_kk = Δk/Δ(k−1) are the first column of the Routh array. A
/// pivot is computed as a_kk minus a sum of products; its scale S_k is the sum of the
/// magnitudes of those terms (the classical rounding-error bound of the elimination), and
/// the scale of Δk is |Δ(k−1)|·S_k, so Δk/scale = u_kk/S_k ∈ [−1, 1] measures how much
/// cancellation produced the minor. Where a pivot is zero within tolerance the remaining
/// minors are computed one by one with partial pivoting, and their scale is the Hadamard
/// bound Π‖row‖₂ of their block (loose, but only reached when the verdict is already not
/// "stable").
pub fn leading_minors_split(h: &[Vec<f64>]) -> (Vec<Split>, Vec<f64>) {
    let n = h.len();
    // Row-major n×n; a ragged row reads as padded with zeros (never out of bounds).
    let mut a: Vec<f64> = h
        .iter()
        .flat_map(|r| (0..n).map(|j| r.get(j).copied().unwrap_or(0.0)))
        .collect();
    let mut mag: Vec<f64> = a.iter().map(|x| x.abs()).collect();
    let mut minors = Vec::with_capacity(n);
    let mut rel = Vec::with_capacity(n);
    let mut det = Split { m: 0.5, e: 1 };
    for k in 0..n {
        let pivot = a[k * n + k];
        let s = mag[k * n + k];
        // Δk/(|Δ(k−1)|·S_k) = sign(Δ(k−1))·u_kk/S_k.
        let r = if s > 0.0 {
            pivot / s * det.m.signum()
        } else {
            0.0
        };
        if pivot == 0.0 || pivot.abs() <= ZERO_REL_TOL * s {
            minors.push(det.mul(pivot));
            rel.push(r);
            break;
        }
        det = det.mul(pivot);
        minors.push(det);
        rel.push(r);
        for r in k + 1..n {
            let f = a[r * n + k] / pivot;
            if f != 0.0 {
                for j in k + 1..n {
                    let t = f * a[k * n + j];
                    a[r * n + j] -= t;
                    mag[r * n + j] += t.abs();
                }
            }
        }
    }
    let mut block = Vec::new();
    for k in minors.len() + 1..=n {
        block.resize(k * k, 0.0);
        let mut bound = Split::new(1.0);
        for (i, row) in h.iter().take(k).enumerate() {
            for (j, v) in block[i * k..i * k + k].iter_mut().enumerate() {
                *v = row.get(j).copied().unwrap_or(0.0);
            }
            let norm = block[i * k..i * k + k].iter().map(|x| x * x).sum::<f64>();
            bound = bound.mul(norm.sqrt());
        }
        let d = det_in_place(&mut block[..k * k], k);
        rel.push(if bound.m == 0.0 {
            0.0
        } else {
            crate::poly::ldexp(d.m / bound.m, d.e - bound.e)
        });
        minors.push(d);
    }
    // An elimination whose entries left the floats (a pivot of 1e-316 beside 1e130: its
    // multipliers overflow, then inf − inf) gives NaN or ±inf: that minor and every later one
    // is not computable in floating point, marked [`Split::NOT_COMPUTABLE`] (the root counts
    // decide the verdict). They printed as NaN.
    if let Some(k) = (0..n).find(|&k| !minors[k].m.is_finite() || !rel[k].is_finite()) {
        for i in k..n {
            minors[i] = Split::NOT_COMPUTABLE;
            rel[i] = f64::NAN;
        }
    }
    (minors, rel)
}

/// Determinant by Gaussian elimination with partial pivoting (destroys `a`).
fn det_in_place(a: &mut [f64], n: usize) -> Split {
    let mut det = Split::new(1.0);
    for col in 0..n {
        let (piv, max) =
            (col..n)
                .map(|r| (r, a[r * n + col].abs()))
                .fold(
                    (col, -1.0),
                    |best, cur| if cur.1 > best.1 { cur } else { best },
                );
        if max == 0.0 {
            return Split { m: 0.0, e: 0 };
        }
        if piv != col {
            for j in 0..n {
                a.swap(col * n + j, piv * n + j);
            }
            det.m = -det.m;
        }
        let d = a[col * n + col];
        det = det.mul(d);
        for r in col + 1..n {
            let f = a[r * n + col] / d;
            if f != 0.0 {
                for j in col..n {
                    a[r * n + j] -= f * a[col * n + j];
                }
            }
        }
    }
    det
}

/// A special case met while building the Routh array.
#[derive(Debug, Clone, PartialEq)]
pub enum RouthSpecial {
    /// The first entry of the row of s^power was zero (the rest not): replaced by ε > 0.
    Epsilon {
        /// Power of s of the row.
        power: usize,
        /// The ε used.
        epsilon: f64,
    },
    /// The row of s^power was all zero: it was replaced by the derivative of the auxiliary
    /// polynomial formed from the row above (whose roots are symmetric about the origin).
    ZeroRow {
        /// Power of s of the zero row.
        power: usize,
        /// The auxiliary polynomial (from the row of s^(power+1)).
        auxiliary: Poly,
    },
}

/// The Routh array and what it says about the roots.
#[derive(Debug, Clone, PartialEq)]
pub struct Routh {
    /// Rows from s^n down to s^0, each padded to the same length.
    pub rows: Vec<Vec<f64>>,
    /// Special cases in the order they were met.
    pub specials: Vec<RouthSpecial>,
    /// Roots in the open right half-plane (sign changes of the first column).
    pub rhp_roots: usize,
    /// Roots on the imaginary axis (from the first all-zero row's auxiliary polynomial).
    pub imag_roots: usize,
    /// A second all-zero row appeared: imaginary-axis roots are repeated.
    pub repeated_imaginary: bool,
    /// Rows multiplied by a power of two to keep the array inside the floats: (power of s of
    /// the row, k) for a row scaled by 2^k. A Routh row may be multiplied by any positive
    /// number without changing a sign of the first column (the rows below scale with it or
    /// not at all); the row's error bounds are scaled alike, so certification is unaffected.
    pub scaled: Vec<(usize, i32)>,
    /// The power of s of the row where an entry left the floats (beyond 1.8e308 even after
    /// scaling, from entries spread over more than that within two rows): the array stops
    /// above it, `rows` holds the rows before it, and the counts are not the float array's.
    pub overflow: Option<usize>,
    /// No special case was met and every first-column entry exceeds
    /// [`CERTIFY_FACTOR`] times its first-order rounding-error bound: the signs, hence the
    /// counts, are those of the exact array of the polynomial as stored.
    pub certified: bool,
}

/// A first-column entry is trusted when it is larger than this multiple of its running
/// rounding-error bound (a first-order bound; the factor covers the neglected terms).
pub const CERTIFY_FACTOR: f64 = 64.0;

/// The Routh array of `p`, whose constant coefficient must be non-zero (strip roots at the
/// origin first, see [`analyze`]).
///
/// ```
/// use ctrlkit::Poly;
/// use ctrlkit::stability::routh;
/// let first_column = |d: &[f64]| -> ctrlkit::Result<(Vec<f64>, usize)> {
///     let r = routh(&Poly::from_descending(d)?)?;
///     Ok((r.rows.iter().map(|row| row[0]).collect(), r.rhp_roots))
/// };
/// // s³ + 2s² + 3s + 4: 1, 2, (2·3 − 1·4)/2 = 1, 4: no sign change, no root in the RHP.
/// assert_eq!(first_column(&[1.0, 2.0, 3.0, 4.0])?, (vec![1.0, 2.0, 1.0, 4.0], 0));
/// // s³ + s² + 2s + 8: 1, 1, (1·2 − 1·8)/1 = −6, 8: two sign changes, two roots in the RHP.
/// assert_eq!(first_column(&[1.0, 1.0, 2.0, 8.0])?, (vec![1.0, 1.0, -6.0, 8.0], 2));
/// # Ok::<(), ctrlkit::Error>(())
/// ```
pub fn routh(p: &Poly) -> Result<Routh> {
    let n = p.degree().ok_or(Error::Input(InputError::ZeroPolynomial {
        what: "Routh array",
    }))?;
    let width = n / 2 + 1;
    let (rows, errs, specials) = routh_array(p, n);
    let first: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let certified = specials.list.is_empty()
        && specials.overflow.is_none()
        && first
            .iter()
            .zip(errs.chunks(width))
            .all(|(x, e)| x.is_finite() && x.abs() > CERTIFY_FACTOR * e[0]);
    // An array cut short by an overflow counts only the sign changes it has (uncertified:
    // `analyze` counts exactly instead).
    let (rhp_roots, imag_roots) = if specials.overflow.is_some() {
        let changes = first
            .windows(2)
            .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
            .count();
        (changes, 0)
    } else {
        first_column_counts(&first, specials.first_zero_row)
    };
    Ok(Routh {
        rows,
        specials: specials.list,
        rhp_roots,
        imag_roots,
        repeated_imaginary: specials.repeated,
        scaled: specials.scaled,
        overflow: specials.overflow,
        certified,
    })
}

/// The unit roundoff of the error bounds.
const U: f64 = f64::EPSILON;

/// What the special cases met while building a Routh array leave behind.
#[derive(Default)]
struct Specials {
    /// The special cases in the order they were met.
    list: Vec<RouthSpecial>,
    /// The power of s of the first all-zero row.
    first_zero_row: Option<usize>,
    /// A second all-zero row was met.
    repeated: bool,
    /// Rows scaled by 2^k ([`Routh::scaled`]).
    scaled: Vec<(usize, i32)>,
    /// The row whose entries left the floats ([`Routh::overflow`]).
    overflow: Option<usize>,
}

/// The rows of the Routh array of `p` (degree `n`, n ≥ 0) from s^n down to s^0, the running
/// absolute error bounds of their entries (one flat buffer, row i at [i·width, (i+1)·width)),
/// and the special cases met.
fn routh_array(p: &Poly, n: usize) -> (Vec<Vec<f64>>, Vec<f64>, Specials) {
    let width = n / 2 + 1;
    let row_of = |start: usize| -> Vec<f64> {
        (0..width)
            .map(|j| {
                let k = n as i64 - start as i64 - 2 * j as i64;
                if k >= 0 { p.coeff(k as usize) } else { 0.0 }
            })
            .collect()
    };
    let mut rows = vec![row_of(0)];
    // The inputs carry one rounding each (normalisation), every Routh step adds its own
    // (see `next_row`).
    let mut errs: Vec<f64> = Vec::with_capacity((n + 1) * width);
    errs.extend(rows[0].iter().map(|x| U * x.abs()));
    let mut specials = Specials::default();
    if n >= 1 {
        let mut r1 = row_of(1);
        fix_row(&rows[0], &mut r1, None, n - 1, &mut specials);
        errs.extend(r1.iter().map(|x| U * x.abs()));
        rows.push(r1);
    }
    let mut scale = vec![0.0; width];
    for i in 2..=n {
        let mut new = next_row(&rows[i - 2], &rows[i - 1], &mut errs, &mut scale);
        fix_row(&rows[i - 1], &mut new, Some(&scale), n - i, &mut specials);
        let at = errs.len() - width;
        if let Some(k) = rescale(&mut new, &mut errs[at..]) {
            specials.scaled.push((n - i, k));
        }
        if new.iter().any(|x| !x.is_finite()) {
            // Beyond the floats even so: the rows below would be inf and NaN. The array ends
            // here, uncertified (the counts come from exact arithmetic).
            specials.overflow = Some(n - i);
            errs.truncate(at);
            break;
        }
        rows.push(new);
    }
    (rows, errs, specials)
}

/// The largest entry of a Routh row kept inside [2^−[`ROW_RANGE`], 2^[`ROW_RANGE`]], so the
/// products of the next rows stay finite: each ε of the ε method is 1e-9 of the row above and
/// the rows below grow by its inverse, so a polynomial with many special rows (1 + s + … +
/// s^100 has 42) overflowed to inf and NaN.
const ROW_RANGE: i32 = 400;

/// Multiply `row` and its error bounds `errs` by a power of two 2^k that brings its largest
/// entry near 1, when that entry lies outside [2^−ROW_RANGE, 2^ROW_RANGE]; `Some(k)` if it did
/// (exact: a power of two changes no digit).
fn rescale(row: &mut [f64], errs: &mut [f64]) -> Option<i32> {
    let big = row.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if big == 0.0 || !big.is_finite() {
        return None;
    }
    let e = big.log2().round() as i32;
    if e.abs() <= ROW_RANGE {
        return None;
    }
    let k = -e;
    // 2^k in two halves: |k| may exceed the exponent range of one float (2^1074).
    let (h1, h2) = (k / 2, k - k / 2);
    let (f1, f2) = (2f64.powi(h1), 2f64.powi(h2));
    for x in row.iter_mut().chain(errs.iter_mut()) {
        *x = *x * f1 * f2;
    }
    Some(k)
}

/// The Routh row below `prev2` and `prev1`, before its special cases are treated; the error
/// bounds of its entries are appended to `errs` (whose last 2·width entries are those of
/// `prev2` and `prev1`), and the magnitude of each entry's two cancelling products (over
/// `prev1[0]`) is written into `scale`.
fn next_row(prev2: &[f64], prev1: &[f64], errs: &mut Vec<f64>, scale: &mut [f64]) -> Vec<f64> {
    let width = prev1.len();
    let base2 = errs.len() - 2 * width;
    let base1 = errs.len() - width;
    let mut new = vec![0.0; width];
    // new = c − f·d with c = prev2[j+1], f = prev2[0]/prev1[0], d = prev1[j+1]:
    // δnew ≤ δc + |f|·δd + |d|·δf + rounding, δf/|f| ≤ δ(prev2[0])/|prev2[0]| +
    // δ(prev1[0])/|prev1[0]|.
    let f = (prev2[0] / prev1[0]).abs();
    let rel_f = errs[base2] / prev2[0].abs().max(f64::MIN_POSITIVE)
        + errs[base1] / prev1[0].abs().max(f64::MIN_POSITIVE);
    // new = c − (prev2[0]/prev1[0])·d, not (prev1[0]·c − prev2[0]·d)/prev1[0]: the same
    // number, but the products of two entries of rows that span 1e±150 overflowed (to inf,
    // then NaN) where the ratio form stays finite.
    let ratio = prev2[0] / prev1[0];
    for j in 0..width - 1 {
        let b = ratio * prev1[j + 1];
        new[j] = prev2[j + 1] - b;
        scale[j] = prev2[j + 1].abs().max(b.abs());
        let e = errs[base2 + j + 1]
            + f * errs[base1 + j + 1]
            + prev1[j + 1].abs() * f * rel_f
            + 4.0 * U * (scale[j] + new[j].abs());
        errs.push(e);
    }
    errs.push(0.0);
    new
}

/// The roots in the right half-plane and on the imaginary axis, from the sign changes of the
/// Routh array's first column `first` (rows s^n … s^0) and the power of s of its first
/// all-zero row.
fn first_column_counts(first: &[f64], first_zero_row: Option<usize>) -> (usize, usize) {
    let n = first.len() - 1;
    let changes = |from: usize| {
        first[from..]
            .windows(2)
            .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
            .count()
    };
    let imag_roots = match first_zero_row {
        // The auxiliary polynomial of degree m sits in row index n − m; its roots are
        // symmetric about the origin: r in the RHP, r mirrored in the LHP, the rest on the
        // imaginary axis. The sign changes from its row down count the r.
        Some(zero_power) => {
            let m = zero_power + 1;
            m.saturating_sub(2 * changes(n - m))
        }
        None => 0,
    };
    (changes(0), imag_roots)
}

/// Zero detection on a freshly computed row: an all-zero row becomes the derivative of the
/// auxiliary polynomial of `above`; a zero first entry becomes ε.
fn fix_row(
    above: &[f64],
    row: &mut [f64],
    scale: Option<&[f64]>,
    power: usize,
    specials: &mut Specials,
) {
    let is_zero = |j: usize, x: f64| match scale {
        Some(s) => x.abs() <= ZERO_REL_TOL * s[j],
        None => x == 0.0,
    };
    if row.iter().enumerate().all(|(j, &x)| is_zero(j, x)) {
        // Auxiliary polynomial A(s) = Σ above[j]·s^(power+1−2j); the row becomes A'(s).
        let ap = power + 1;
        let mut asc = vec![0.0; ap + 1];
        for (j, &c) in above.iter().enumerate() {
            if 2 * j <= ap {
                asc[ap - 2 * j] = c;
            }
        }
        for (j, x) in row.iter_mut().enumerate() {
            *x = if 2 * j < ap {
                above[j] * (ap - 2 * j) as f64
            } else {
                0.0
            };
        }
        specials.list.push(RouthSpecial::ZeroRow {
            power,
            auxiliary: Poly::from_coeffs_unchecked(asc),
        });
        if specials.first_zero_row.is_some() {
            specials.repeated = true;
        } else {
            specials.first_zero_row = Some(power);
        }
        return;
    }
    if is_zero(0, row[0]) {
        let big = above.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let epsilon = ROUTH_EPSILON_REL * big;
        row[0] = epsilon;
        specials.list.push(RouthSpecial::Epsilon { power, epsilon });
    }
}

/// The stability verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// All roots in the open left half-plane.
    Stable,
    /// No root in the right half-plane, simple roots on the imaginary axis.
    Marginal,
    /// A root in the right half-plane, or repeated roots on the imaginary axis.
    Unstable,
    /// Floating point could not decide the root counts and the exact count was over its
    /// cost bound ([`crate::poly::exact::EXACT_BUDGET`]).
    Undecided,
}

/// How the root counts were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountMethod {
    /// The floating-point Routh array, certified (see [`Routh::certified`]).
    Float,
    /// Exact integer arithmetic on the coefficients as stored
    /// ([`crate::poly::exact::root_counts`]).
    Exact,
    /// Neither: the counts are undecided.
    Undecided,
}

impl CountMethod {
    /// Lower-case name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            CountMethod::Float => "float",
            CountMethod::Exact => "exact",
            CountMethod::Undecided => "undecided",
        }
    }
}

impl Verdict {
    /// Lower-case name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Stable => "stable",
            Verdict::Marginal => "marginal",
            Verdict::Unstable => "unstable",
            Verdict::Undecided => "undecided",
        }
    }
}

/// Everything the Hurwitz and Routh tests say about one polynomial.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// The polynomial as given.
    pub characteristic: Poly,
    /// How it was normalised; the matrix, minors and array are of `normalization.poly`.
    pub normalization: Normalization,
    /// Hurwitz matrix of the normalised polynomial.
    pub hurwitz_matrix: Vec<Vec<f64>>,
    /// Leading principal minors Δ1..Δn, as f64 (±inf or 0 beyond the f64 range:
    /// see `minors_split`).
    pub minors: Vec<f64>,
    /// The same minors as m·2^e, exact in range at any degree.
    pub minors_split: Vec<Split>,
    /// Δk divided by its scale (see [`leading_minors`]): |value| ≤ [`ZERO_REL_TOL`] counts as
    /// zero.
    pub relative_minors: Vec<f64>,
    /// Routh array of the normalised polynomial with its roots at the origin removed.
    pub routh: Routh,
    /// Roots exactly at the origin (zero low-order coefficients), removed before Routh.
    pub zero_roots: usize,
    /// Roots in the open right half-plane (`None`: undecided).
    pub rhp_roots: Option<usize>,
    /// Roots on the imaginary axis, the origin included (`None`: undecided).
    pub imag_roots: Option<usize>,
    /// How the counts were obtained: the Routh array's own counts are used only when
    /// certified, otherwise the exact count decides (it differs from `routh`'s counts
    /// when the float array was misled by rounding or by its ε).
    pub method: CountMethod,
    /// The verdict.
    pub verdict: Verdict,
    /// Imaginary-axis roots are repeated (the verdict is then "unstable").
    pub repeated_imaginary: bool,
}

impl Stability {
    /// Why the verdict is what it is, as a typed value whose `Display` is one sentence
    /// (formatted on demand: number formatting costs more than the analysis itself).
    pub fn reason(&self) -> Reason {
        let basis = reason(
            self.verdict,
            &self.relative_minors,
            self.rhp_roots.unwrap_or(0),
            self.imag_roots.unwrap_or(0),
            self.repeated_imaginary,
            self.normalization.poly.degree(),
        );
        let exact = match self.method {
            CountMethod::Exact => Some(if self.routh.specials.is_empty() {
                FloatRouth::NotCertified
            } else {
                FloatRouth::MetZero
            }),
            CountMethod::Float | CountMethod::Undecided => None,
        };
        Reason { basis, exact }
    }
}

/// Why a [`Stability`] verdict is what it is ([`Stability::reason`]). `Display` gives the
/// sentence printed and written in JSON (`reason`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reason {
    /// What decided the verdict.
    pub basis: Basis,
    /// `Some` when the counts come from exact integer arithmetic, with why the
    /// floating-point Routh array was not used.
    pub exact: Option<FloatRouth>,
}

/// What decided a verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Basis {
    /// A constant polynomial: no roots.
    Constant,
    /// Floating point cannot decide and the exact count is over its cost bound
    /// ([`EXACT_BUDGET`](crate::poly::exact::EXACT_BUDGET)).
    OverBudget,
    /// The Hurwitz minors and the Routh root counts.
    Decided {
        /// What the minors say.
        minors: Minors,
        /// Where the roots are.
        roots: Roots,
    },
}

/// What the Hurwitz minors Δk (relative to their scale) say.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Minors {
    /// Every Δk/scale > [`ZERO_REL_TOL`]; the smallest ratio.
    AllPositive {
        /// The smallest Δk/scale.
        smallest: f64,
    },
    /// |Δk|/scale ≤ [`ZERO_REL_TOL`] for this k (1-based), the first one.
    Zero {
        /// k, 1-based.
        k: usize,
        /// |Δk|/scale.
        relative: f64,
    },
    /// Δk < 0 for this k (1-based), the first one.
    Negative {
        /// k, 1-based.
        k: usize,
        /// Δk/scale.
        relative: f64,
    },
    /// Δk (1-based) and the later minors are not computable in floating point (their
    /// elimination left the f64 range); the minors before are positive.
    NotComputable {
        /// k, 1-based.
        k: usize,
    },
}

/// Where the roots are, by the Routh counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Roots {
    /// All in the open left half-plane.
    LeftHalfPlane,
    /// None in the right half-plane, `imaginary` simple ones on the imaginary axis.
    Marginal {
        /// Roots on the imaginary axis.
        imaginary: usize,
    },
    /// Repeated roots on the imaginary axis (and none in the right half-plane).
    RepeatedImaginary {
        /// Roots on the imaginary axis.
        imaginary: usize,
    },
    /// Some in the right half-plane.
    RightHalfPlane {
        /// Roots in the right half-plane.
        rhp: usize,
        /// Roots on the imaginary axis.
        imaginary: usize,
    },
    /// The verdict is undecided: the minors alone are reported.
    Undecided,
}

/// Why the floating-point Routh array was not used for the counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FloatRouth {
    /// It could not be certified against rounding.
    NotCertified,
    /// It met a zero.
    MetZero,
}

impl std::fmt::Display for Minors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Minors::AllPositive { smallest } => write!(
                f,
                "all Hurwitz minors are positive (smallest Δk/scale = {smallest:.3e})"
            ),
            Minors::Zero { k, relative } => {
                write!(
                    f,
                    "Δ{k} ≈ 0 (|Δ{k}|/scale = {relative:.1e} ≤ {ZERO_REL_TOL:e})"
                )
            }
            Minors::Negative { k, relative } => write!(f, "Δ{k} < 0 (Δ{k}/scale = {relative:.3e})"),
            Minors::NotComputable { k } => write!(
                f,
                "Δ{k} is not computable in floating point (its elimination leaves the f64 range)"
            ),
        }
    }
}

impl std::fmt::Display for Basis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (minors, roots) = match self {
            Basis::Constant => return f.write_str("a constant polynomial has no roots"),
            Basis::OverBudget => {
                return write!(
                    f,
                    "floating point cannot decide the signs of the Routh array and the exact count is over its cost bound (degree³ × coefficient bits^1.5 > {:e})",
                    crate::poly::exact::EXACT_BUDGET
                );
            }
            Basis::Decided { minors, roots } => (minors, roots),
        };
        match *roots {
            Roots::Undecided => write!(f, "{minors}"),
            Roots::LeftHalfPlane => write!(f, "{minors}: all roots in the open left half-plane"),
            Roots::Marginal { imaginary } => write!(
                f,
                "{minors}; Routh: no root in the right half-plane, {imaginary} simple root(s) on the imaginary axis"
            ),
            Roots::RepeatedImaginary { imaginary } => write!(
                f,
                "{minors}; Routh: repeated roots on the imaginary axis ({imaginary} in all): the response grows"
            ),
            Roots::RightHalfPlane { rhp, imaginary } => {
                write!(f, "{minors}; Routh: {rhp} root(s) in the right half-plane")?;
                if imaginary > 0 {
                    write!(f, ", {imaginary} on the imaginary axis")?;
                }
                Ok(())
            }
        }
    }
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.basis)?;
        if let Some(why) = self.exact {
            write!(
                f,
                " (counts by exact integer arithmetic on the coefficients: the floating-point Routh array {})",
                match why {
                    FloatRouth::NotCertified => "could not be certified against rounding",
                    FloatRouth::MetZero => "met a zero",
                }
            )?;
        }
        Ok(())
    }
}

/// Hurwitz minors and Routh array of `p`, with a verdict and its reason.
///
/// ```
/// use ctrlkit::Poly;
/// use ctrlkit::stability::{Verdict, analyze, hurwitz_matrix, leading_minors};
/// // s³ + 2s² + 3s + 4: Δ1 = 2, Δ2 = 2·3 − 1·4 = 2, Δ3 = 4·Δ2 = 8, all > 0: stable.
/// let p = Poly::from_descending(&[1.0, 2.0, 3.0, 4.0])?;
/// assert_eq!(leading_minors(&hurwitz_matrix(&p)).0, [2.0, 2.0, 8.0]);
/// let s = analyze(&p)?;
/// assert_eq!((s.verdict, s.rhp_roots), (Verdict::Stable, Some(0)));
/// // s³ + s² + 2s + 8: Δ2 = 1·2 − 1·8 = −6 < 0: unstable, two roots in the RHP.
/// let s = analyze(&Poly::from_descending(&[1.0, 1.0, 2.0, 8.0])?)?;
/// assert_eq!((s.verdict, s.rhp_roots), (Verdict::Unstable, Some(2)));
/// // s² + 1 (roots ±j): marginal.
/// let s = analyze(&Poly::from_descending(&[1.0, 0.0, 1.0])?)?;
/// assert_eq!(s.verdict, Verdict::Marginal);
/// # Ok::<(), ctrlkit::Error>(())
/// ```
pub fn analyze(p: &Poly) -> Result<Stability> {
    let normalization = normalize(p)?;
    let q = &normalization.poly;
    let hurwitz_matrix = hurwitz_matrix(q);
    let (minors_split, relative_minors) = leading_minors_split(&hurwitz_matrix);
    let minors: Vec<f64> = minors_split.iter().map(|m| m.value()).collect();
    let (zero_roots, stripped) = q.deflate_zero_roots();
    let routh = routh(&stripped)?;
    // Counts: the float array where it is certified (the common, fast case), else exact
    // integer arithmetic on the polynomial as given (scaling by powers of two and the
    // division by the leading coefficient change no count; the original coefficients are
    // used so that no rounding of the normalisation enters).
    let (counts, method) = if routh.certified {
        (
            Some((routh.rhp_roots, routh.imag_roots, routh.repeated_imaginary)),
            CountMethod::Float,
        )
    } else {
        // s = 2^E·z is exact and changes no count; it shortens the integers a lot when the
        // spread of the coefficients comes from the frequency scale.
        let (_, orig) = p.deflate_zero_roots();
        let e = normalization.exponent;
        let scaled: Vec<f64> = orig
            .coeffs()
            .iter()
            .enumerate()
            .map(|(k, &c)| crate::poly::ldexp(c, k as i64 * e))
            .collect();
        // The round trip is exact unless a coefficient left the range (then: unscaled).
        let exact_in_range = scaled
            .iter()
            .zip(orig.coeffs())
            .enumerate()
            .all(|(k, (a, b))| crate::poly::ldexp(*a, -(k as i64) * e) == *b);
        let input = if exact_in_range {
            &scaled[..]
        } else {
            orig.coeffs()
        };
        match crate::poly::exact::root_counts(input) {
            Ok(c) => (Some((c.rhp, c.imag, c.repeated_imag)), CountMethod::Exact),
            Err(_) => (None, CountMethod::Undecided),
        }
    };
    // The stripped polynomial has no root at the origin, so the two sources never overlap.
    let (rhp_roots, imag_roots, repeated, verdict) = match counts {
        Some((rhp, imag, rep)) => {
            let imag = imag + zero_roots;
            let repeated = rep || zero_roots >= 2;
            let verdict = if rhp > 0 || repeated {
                Verdict::Unstable
            } else if imag > 0 {
                Verdict::Marginal
            } else {
                Verdict::Stable
            };
            (Some(rhp), Some(imag), repeated, verdict)
        }
        None => (None, None, false, Verdict::Undecided),
    };
    Ok(Stability {
        characteristic: p.clone(),
        normalization,
        hurwitz_matrix,
        minors,
        minors_split,
        relative_minors,
        routh,
        zero_roots,
        rhp_roots,
        imag_roots,
        method,
        verdict,
        repeated_imaginary: repeated,
    })
}

fn reason(
    verdict: Verdict,
    rel: &[f64],
    rhp: usize,
    imag: usize,
    repeated: bool,
    degree: Option<usize>,
) -> Basis {
    if degree == Some(0) {
        return Basis::Constant;
    }
    if verdict == Verdict::Undecided {
        return Basis::OverBudget;
    }
    let first_bad = rel.iter().position(|&r| r <= ZERO_REL_TOL || r.is_nan());
    let minors = match first_bad {
        Some(k) if rel[k].is_nan() => Minors::NotComputable { k: k + 1 },
        None => Minors::AllPositive {
            smallest: rel.iter().copied().fold(f64::INFINITY, f64::min),
        },
        Some(k) if rel[k].abs() <= ZERO_REL_TOL => Minors::Zero {
            k: k + 1,
            relative: rel[k].abs(),
        },
        Some(k) => Minors::Negative {
            k: k + 1,
            relative: rel[k],
        },
    };
    let roots = match verdict {
        Verdict::Undecided => Roots::Undecided,
        Verdict::Stable => Roots::LeftHalfPlane,
        Verdict::Marginal => Roots::Marginal { imaginary: imag },
        Verdict::Unstable if repeated && rhp == 0 => Roots::RepeatedImaginary { imaginary: imag },
        Verdict::Unstable => Roots::RightHalfPlane {
            rhp,
            imaginary: imag,
        },
    };
    Basis::Decided { minors, roots }
}

/// The characteristic polynomial of the negative-feedback loop G/(1 + G·H):
/// den(G)·den(H) + num(G)·num(H).
pub fn characteristic(g: &Tf, h: &Tf) -> Poly {
    &(g.den() * h.den()) + &(g.num() * h.num())
}

/// The largest proportional gain before the loop K·G closed with unity feedback loses
/// stability, and the frequency of the crossing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalGain {
    /// K_crit: the loop is stable for 0 < K < K_crit; +∞ if it never loses stability,
    /// 0 if it is not stable for any small K.
    pub gain: f64,
    /// |ω| where the closed-loop roots cross the imaginary axis at K_crit (rad/s);
    /// `None` when K_crit is infinite.
    pub frequency: Option<f64>,
}

/// K_crit of K·G under unity feedback, by bracketing and bisection on the Routh verdict of
/// den + K·num; the crossing frequency from the roots at K_crit.
pub fn critical_gain(g: &Tf) -> Result<CriticalGain> {
    let stable = |k: f64| -> Result<bool> {
        let p = g.den() + &g.num().scale(k);
        Ok(analyze(&p)?.verdict == Verdict::Stable)
    };
    let inf_norm = |p: &Poly| p.coeffs().iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let num_norm = inf_norm(g.num());
    if num_norm == 0.0 {
        return Ok(CriticalGain {
            gain: f64::INFINITY,
            frequency: None,
        });
    }
    let k_ref = inf_norm(g.den()) / num_norm;
    let mut lo = k_ref * 1e-9;
    if !stable(lo)? {
        return Ok(CriticalGain {
            gain: 0.0,
            frequency: crossing(g, 0.0)?,
        });
    }
    let mut hi = lo * 2.0;
    while stable(hi)? {
        lo = hi;
        hi *= 2.0;
        if hi > k_ref * 1e15 {
            return Ok(CriticalGain {
                gain: f64::INFINITY,
                frequency: None,
            });
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || (hi - lo) <= 1e-14 * hi {
            break;
        }
        if stable(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let k = 0.5 * (lo + hi);
    Ok(CriticalGain {
        gain: k,
        frequency: crossing(g, k)?,
    })
}

/// |Im| of the closed-loop root nearest the imaginary axis at gain k.
fn crossing(g: &Tf, k: f64) -> Result<Option<f64>> {
    let p = g.den() + &g.num().scale(k);
    let roots = p.roots()?;
    Ok(roots
        .iter()
        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
        .map(|z: &C64| z.im.abs()))
}

/// Static error constants of the open loop L = G·H.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorConstants {
    /// System type: the number of poles of L at the origin.
    pub system_type: usize,
    /// Position constant K_p = lim L(s), s → 0 (may be ±∞).
    pub kp: f64,
    /// Velocity constant K_v = lim s·L(s).
    pub kv: f64,
    /// Acceleration constant K_a = lim s²·L(s).
    pub ka: f64,
}

/// Steady-state errors for inputs A/s, A/s², A/s³ (step, ramp, parabola).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// The error constants of L = G·H.
    pub constants: ErrorConstants,
    /// The closed loop's stability (the final-value theorem needs `Stable`).
    pub closed_loop: Verdict,
    /// e_ss for a step of amplitude A; `None` when the theorem does not apply.
    pub step: Option<f64>,
    /// e_ss for a ramp A·t.
    pub ramp: Option<f64>,
    /// e_ss for a parabola A·t²/2.
    pub parabola: Option<f64>,
}

/// lim_{s→0} s^extra·G(s): ±∞ for leftover poles, 0 for leftover zeros.
fn limit(dc: DcGain) -> f64 {
    match dc {
        DcGain::Finite(v) => v,
        DcGain::Integrating { gain, .. } => {
            if gain < 0.0 {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        }
        DcGain::Differentiating { .. } => 0.0,
    }
}

/// Steady-state error of the loop with G forward and H in the feedback path: e_ss = lim s·U(s)/(H(s)·(1 + G(s)·H(s)))
/// (the final-value theorem, with its factor s), for U = A/s^(k+1).
/// Only when the closed loop is stable; otherwise the theorem does not apply.
pub fn steady_state(g: &Tf, h: &Tf, amplitude: f64) -> Result<SteadyState> {
    let l = g.series(h)?;
    let (system_type, gain) = match l.dc_gain() {
        DcGain::Integrating { order, gain } => (order, gain),
        DcGain::Finite(v) => (0, v),
        DcGain::Differentiating { .. } => (0, 0.0),
    };
    let inf = if gain < 0.0 {
        f64::NEG_INFINITY
    } else {
        f64::INFINITY
    };
    let constant = |order: usize| -> f64 {
        match system_type.cmp(&order) {
            std::cmp::Ordering::Equal => gain,
            std::cmp::Ordering::Greater => inf,
            std::cmp::Ordering::Less => 0.0,
        }
    };
    let constants = ErrorConstants {
        system_type,
        kp: constant(0),
        kv: constant(1),
        ka: constant(2),
    };
    let closed_loop = analyze(&characteristic(g, h))?.verdict;
    if closed_loop != Verdict::Stable {
        return Ok(SteadyState {
            constants,
            closed_loop,
            step: None,
            ramp: None,
            parabola: None,
        });
    }
    // Ge = 1/(H·(1 + G·H)).
    let ge = h.series(&Tf::one().parallel(&l)?)?.inverse()?;
    let mut e = [0.0; 3];
    let mut shaped = ge;
    for slot in &mut e {
        *slot = amplitude * limit(shaped.dc_gain());
        shaped = shaped.series(&Tf::integrator())?;
    }
    Ok(SteadyState {
        constants,
        closed_loop,
        step: Some(e[0]),
        ramp: Some(e[1]),
        parabola: Some(e[2]),
    })
}

/// A root closer to the imaginary axis than this fraction of its modulus is counted as
/// "near the axis" by [`root_check`]: floating-point roots cannot tell its side.
pub const ROOT_AXIS_REL: f64 = 1e-9;

/// The root counts read off the computed roots, as a cross-check of the Routh counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RootCheck {
    /// Roots with Re > [`ROOT_AXIS_REL`]·|s|.
    pub rhp: usize,
    /// Roots with Re < −[`ROOT_AXIS_REL`]·|s|.
    pub lhp: usize,
    /// The rest (the origin included): their side is not decided by the roots.
    pub near_axis: usize,
    /// The Routh counts are consistent with these (each near-axis root may be on either
    /// side or on the axis); `false` is a disagreement to report, not to hide.
    pub agrees: bool,
}

/// Cross-check of `s`'s counts against the roots of its polynomial (companion matrix,
/// Newton-polished), computed on the normalised polynomial (s = α·z with α > 0 keeps every
/// root's side and makes the coefficients O(1)). Costs a root computation, so [`analyze`]
/// does not call it.
pub fn root_check(s: &Stability) -> Result<RootCheck> {
    let p = &s.normalization.poly;
    let n = p.degree().unwrap_or(0);
    let roots = if n == 0 { Vec::new() } else { p.roots()? };
    let (mut rhp, mut lhp) = (0, 0);
    for z in &roots {
        let tol = ROOT_AXIS_REL * z.norm();
        if z.re > tol {
            rhp += 1;
        } else if z.re < -tol {
            lhp += 1;
        }
    }
    let near_axis = n - rhp - lhp;
    let agrees = match (s.rhp_roots, s.imag_roots) {
        (Some(r), Some(i)) => rhp <= r && lhp + r + i <= n && i <= near_axis,
        _ => true,
    };
    Ok(RootCheck {
        rhp,
        lhp,
        near_axis,
        agrees,
    })
}
