//! SISO transfer functions `G(s) = num(s) / den(s)` with real polynomial
//! numerator and denominator.
//!
//! Every [`Tf`] value is valid: its denominator is never the zero polynomial and
//! its coefficients are finite when built through [`Tf::new`].

use std::fmt;

use crate::error::{InputError, Param};
use crate::poly::Poly;
use crate::{C64, Error, Result};

/// Default relative tolerance of [`Tf::minreal`].
pub const MINREAL_REL_TOL: f64 = 1e-6;

/// A SISO transfer function `num(s) / den(s)` with a non-zero denominator.
///
/// ```
/// use ctrlkit::tf::DcGain;
/// use ctrlkit::{C64, Tf};
/// // G(s) = 1/(s + 1): G(j) = 1/(1 + j) = (1 − j)/2, G(0) = 1, one pole at −1.
/// let g = Tf::from_descending(&[1.0], &[1.0, 1.0])?;
/// assert!((g.eval(C64::new(0.0, 1.0)) - C64::new(0.5, -0.5)).norm() < 1e-15);
/// assert_eq!(g.dc_gain(), DcGain::Finite(1.0));
/// assert!((g.poles()?[0] - C64::new(-1.0, 0.0)).norm() < 1e-12);
/// // Unity feedback: G/(1 + G) = 1/(s + 2); in series with 1/s: 1/(s² + s).
/// assert_eq!(g.unity_feedback()?.den().descending(), [1.0, 2.0]);
/// assert_eq!(g.series(&Tf::integrator())?.den().descending(), [1.0, 1.0, 0.0]);
/// // A zero denominator or a NaN coefficient is refused.
/// assert!(Tf::from_descending(&[1.0], &[0.0]).is_err());
/// assert!(Tf::from_descending(&[f64::NAN], &[1.0]).is_err());
/// # Ok::<(), ctrlkit::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Tf {
    num: Poly,
    den: Poly,
}

/// Low-frequency behaviour of a transfer function, see [`Tf::dc_gain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DcGain {
    /// `G(0)` is finite (a zero numerator gives `Finite(0.0)`).
    Finite(f64),
    /// `order` poles at the origin remain after cancelling common `s` factors;
    /// `gain = lim_{s→0} s^order G(s)` (velocity constant for `order = 1`).
    Integrating {
        /// Number of uncancelled poles at `s = 0`.
        order: usize,
        /// `lim_{s→0} s^order G(s)`.
        gain: f64,
    },
    /// `order` zeros at the origin remain after cancelling common `s` factors,
    /// so `G(0) = 0` exactly.
    Differentiating {
        /// Number of uncancelled zeros at `s = 0`.
        order: usize,
    },
}

impl DcGain {
    /// `G(0)` when it is finite: the `Finite` value, or `0.0` for
    /// `Differentiating`; `None` for `Integrating`.
    pub fn value(&self) -> Option<f64> {
        match *self {
            DcGain::Finite(k) => Some(k),
            DcGain::Differentiating { .. } => Some(0.0),
            DcGain::Integrating { .. } => None,
        }
    }
}

/// Result of [`Tf::minreal`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minreal {
    /// The reduced transfer function.
    pub tf: Tf,
    /// The cancelled roots (each zero/pole pair reported once, as the average of
    /// the two; complex pairs reported as both conjugates), in root order.
    pub cancelled: Vec<C64>,
    /// The relative tolerance that was used.
    pub rel_tol: f64,
}

/// One factor of the normalised (time-constant) form, see [`Normalized`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Factor {
    /// The factor `(1 - s/root)` of a real, non-zero root.
    Real {
        /// The root.
        root: f64,
    },
    /// The factor `s^2/wn^2 + 2 zeta s/wn + 1` of a complex conjugate pair
    /// `-zeta wn ± j wn sqrt(1 - zeta^2)`.
    Pair {
        /// Natural frequency `|root|` (rad/s).
        wn: f64,
        /// Damping ratio `-re(root)/|root|`.
        zeta: f64,
    },
}

impl Factor {
    /// Time constant `-1/root` of a real factor (positive for a stable root);
    /// `None` for a pair or a root that is exactly 0.
    pub fn time_constant(&self) -> Option<f64> {
        match *self {
            Factor::Real { root } if root != 0.0 => Some(-1.0 / root),
            _ => None,
        }
    }

    /// Value of the factor at `s`.
    pub fn eval(&self, s: C64) -> C64 {
        match *self {
            Factor::Real { root } => C64::new(1.0, 0.0) - s / root,
            Factor::Pair { wn, zeta } => s * s / (wn * wn) + s * (2.0 * zeta / wn) + 1.0,
        }
    }

    fn from_root(r: C64) -> Factor {
        if r.im == 0.0 {
            Factor::Real { root: r.re }
        } else {
            let wn = r.norm();
            Factor::Pair {
                wn,
                zeta: -r.re / wn,
            }
        }
    }
}

impl fmt::Display for Factor {
    /// `(1 + s/2.000e0)` for a root at -2, `(1 - s/2.000e0)` for +2,
    /// `(s^2/1.956e2^2 + 2·1.023e-2·s/1.956e2 + 1)` for a pair (`- 2·…` if zeta < 0).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Factor::Real { root } if root < 0.0 => write!(f, "(1 + s/{:.3e})", -root),
            Factor::Real { root } => write!(f, "(1 - s/{root:.3e})"),
            Factor::Pair { wn, zeta } => {
                let sign = if zeta < 0.0 { '-' } else { '+' };
                write!(
                    f,
                    "(s^2/{wn:.3e}^2 {sign} 2·{:.3e}·s/{wn:.3e} + 1)",
                    zeta.abs()
                )
            }
        }
    }
}

/// Bode / time-constant form
/// `G(s) = gain · s^(-integrators) · Π zeros[i] / Π poles[j]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalized {
    /// Low-frequency gain `lim s^integrators G(s)`.
    pub gain: f64,
    /// Net number of poles at the origin (`< 0`: zeros at the origin).
    pub integrators: i32,
    /// Numerator factors (one per real zero or conjugate pair), in root order.
    pub zeros: Vec<Factor>,
    /// Denominator factors (one per real pole or conjugate pair), in root order.
    pub poles: Vec<Factor>,
}

impl Normalized {
    /// Value of the normalised form at `s` (for checking it against the Tf).
    pub fn eval(&self, s: C64) -> C64 {
        let num = self
            .zeros
            .iter()
            .fold(C64::new(self.gain, 0.0), |acc, f| acc * f.eval(s));
        let den = self
            .poles
            .iter()
            .fold(C64::new(1.0, 0.0), |acc, f| acc * f.eval(s));
        num / den * s.powi(-self.integrators)
    }
}

fn s_power(k: u32) -> String {
    if k == 1 {
        "s".to_string()
    } else {
        format!("s^{k}")
    }
}

impl fmt::Display for Normalized {
    /// Format: the gain (`{:.3e}`), then ` · ` and each of `s^k` (zeros at the
    /// origin) and the zero factors; then, if anything is in the denominator,
    /// ` / ` and either the single item or `(item · item · …)`, the items being
    /// `s^k` (integrators) followed by the pole factors. `s^1` is written `s`.
    /// Examples: `3.744e4 / s`,
    /// `5.000e-1 · (1 + s/2.000e0) / (s · (s^2/1.956e2^2 + 2·1.023e-2·s/1.956e2 + 1))`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut num = vec![format!("{:.3e}", self.gain)];
        let mut den = Vec::new();
        if self.integrators < 0 {
            num.push(s_power(self.integrators.unsigned_abs()));
        } else if self.integrators > 0 {
            den.push(s_power(self.integrators.unsigned_abs()));
        }
        num.extend(self.zeros.iter().map(|z| z.to_string()));
        den.extend(self.poles.iter().map(|p| p.to_string()));
        write!(f, "{}", num.join(" · "))?;
        match den.len() {
            0 => Ok(()),
            1 => write!(f, " / {}", den[0]),
            _ => write!(f, " / ({})", den.join(" · ")),
        }
    }
}

fn check_finite(p: &Poly) -> Result<()> {
    let n = p.coeffs().len();
    match p.coeffs().iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((i, &value)) => Err(Error::Input(InputError::NonFiniteCoefficient {
            index: n - 1 - i,
            value,
        })),
        None => Ok(()),
    }
}

/// Factors of a polynomial from its (sorted) roots: one per real root, one per
/// conjugate pair (taken at its `im > 0` member).
fn factors(roots: &[C64]) -> Vec<Factor> {
    roots
        .iter()
        .filter(|r| r.im >= 0.0)
        .map(|&r| Factor::from_root(r))
        .collect()
}

impl Tf {
    /// `num / den`; refuses a zero denominator ([`InputError::ZeroDenominator`]) and
    /// non-finite coefficients ([`InputError::NonFiniteCoefficient`], descending index).
    pub fn new(num: Poly, den: Poly) -> Result<Tf> {
        if den.is_zero() {
            return Err(Error::Input(InputError::ZeroDenominator));
        }
        check_finite(&num)?;
        check_finite(&den)?;
        Ok(Tf { num, den })
    }

    /// From coefficient lists in descending powers.
    pub fn from_descending(num: &[f64], den: &[f64]) -> Result<Tf> {
        Tf::new(Poly::from_descending(num)?, Poly::from_descending(den)?)
    }

    /// The static gain `k / 1`; refuses a NaN or infinite `k`
    /// ([`InputError::NonFiniteCoefficient`]), like every other constructor.
    ///
    /// ```
    /// use ctrlkit::Tf;
    /// assert_eq!(Tf::gain(2.5).unwrap(), Tf::from_descending(&[2.5], &[1.0]).unwrap());
    /// assert!(Tf::gain(f64::NAN).is_err());
    /// assert!(Tf::gain(f64::INFINITY).is_err());
    /// ```
    pub fn gain(k: f64) -> Result<Tf> {
        Tf::new(Poly::constant(k), Poly::constant(1.0))
    }

    /// The unit gain `1 / 1` (unity feedback, a missing controller).
    pub fn one() -> Tf {
        Tf {
            num: Poly::constant(1.0),
            den: Poly::constant(1.0),
        }
    }

    /// The integrator `1 / s`.
    pub fn integrator() -> Tf {
        Tf {
            num: Poly::constant(1.0),
            den: Poly::monomial(1.0, 1),
        }
    }

    /// Numerator.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// Denominator (never zero).
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// Applies `op` to the operands; if the resulting denominator is zero, which
    /// for a product of non-zero denominators only happens by underflow of tiny
    /// coefficients, it retries on monic-denominator copies of the operands (same
    /// transfer functions). A product of monic denominators is monic, hence
    /// non-zero, so series and parallel connections always get a valid result.
    fn combine(&self, other: &Tf, op: impl Fn(&Tf, &Tf) -> (Poly, Poly)) -> (Poly, Poly) {
        let (num, den) = op(self, other);
        let finite = |p: &Poly| p.coeffs().iter().all(|c| c.is_finite());
        if !den.is_zero() && finite(&num) && finite(&den) {
            return (num, den);
        }
        // An underflow to zero or an overflow of the products: retried with monic
        // denominators, which keep the coefficients near their leading one.
        op(&self.normalize_monic_den(), &other.normalize_monic_den())
    }

    /// Series connection `self · other` (numerators and denominators multiplied). Refuses
    /// a product that leaves the f64 range ([`InputError::NonFiniteCoefficient`]), even with
    /// monic denominators.
    ///
    /// ```
    /// use ctrlkit::Tf;
    /// let big = Tf::from_descending(&[1e200], &[1.0, 1.0]).unwrap();
    /// assert!(big.series(&big).is_err());
    /// ```
    pub fn series(&self, other: &Tf) -> Result<Tf> {
        let (num, den) = self.combine(other, |a, b| (&a.num * &b.num, &a.den * &b.den));
        // A product of non-zero polynomials whose largest coefficient is not a normal float
        // has underflowed: its digits are gone (a gain of 1e-300 on a plant of 1e-10 is 0).
        let largest = |p: &Poly| p.coeffs().iter().fold(0.0f64, |m, c| m.max(c.abs()));
        for (p, a, b) in [(&num, &self.num, &other.num), (&den, &self.den, &other.den)] {
            if !a.is_zero() && !b.is_zero() && largest(p) < f64::MIN_POSITIVE {
                return Err(Error::invalid(
                    Param::TransferFunction,
                    format!("({self})·({other})"),
                    "a series connection whose product keeps its coefficients normal floats (this one underflows below 2.2e-308)",
                ));
            }
        }
        Tf::new(num, den)
    }

    /// Parallel connection `self + other`: `(n1 d2 + n2 d1) / (d1 d2)`, or
    /// `(n1 + n2) / d` when both denominators are exactly equal. Refuses a sum or product
    /// that leaves the f64 range ([`InputError::NonFiniteCoefficient`]).
    pub fn parallel(&self, other: &Tf) -> Result<Tf> {
        if self.den == other.den {
            return Tf::new(&self.num + &other.num, self.den.clone());
        }
        let op = |a: &Tf, b: &Tf| (&(&a.num * &b.den) + &(&b.num * &a.den), &a.den * &b.den);
        let (num, den) = self.combine(other, op);
        Tf::new(num, den)
    }

    /// Negative feedback `G / (1 + G H)` with `G = self`:
    /// `nG dH / (dG dH + nG nH)`. Refuses an ill-posed loop whose closed-loop
    /// denominator is identically zero ([`InputError::IllPosedFeedback`]).
    pub fn feedback(&self, h: &Tf) -> Result<Tf> {
        let op = |g: &Tf, h: &Tf| (&g.num * &h.den, &(&g.den * &h.den) + &(&g.num * &h.num));
        let (num, den) = self.combine(h, op);
        // 1 + G·H(∞) = 0: the leading terms of D_G·D_H and N_G·N_H cancel.
        if den.is_zero() || den.degree() < (&self.den * &h.den).degree() {
            return Err(Error::Input(InputError::IllPosedFeedback));
        }
        Tf::new(num, den)
    }

    /// Unity negative feedback `G / (1 + G)`.
    pub fn unity_feedback(&self) -> Result<Tf> {
        self.feedback(&Tf::one())
    }

    /// `1 / G`; refuses a zero numerator ([`InputError::ZeroDenominator`]).
    pub fn inverse(&self) -> Result<Tf> {
        if self.num.is_zero() {
            return Err(Error::Input(InputError::ZeroDenominator));
        }
        Ok(Tf {
            num: self.den.clone(),
            den: self.num.clone(),
        })
    }

    /// `k · G` (the numerator is scaled). Refuses a NaN or infinite `k`, and a product
    /// that leaves the f64 range ([`InputError::NonFiniteCoefficient`]), like [`Tf::gain`].
    ///
    /// ```
    /// use ctrlkit::Tf;
    /// let g = Tf::from_descending(&[1.0], &[1.0, 1.0]).unwrap();
    /// assert_eq!(g.scale(2.0).unwrap(), Tf::from_descending(&[2.0], &[1.0, 1.0]).unwrap());
    /// assert!(g.scale(f64::NAN).is_err());
    /// assert!(g.scale(f64::INFINITY).is_err());
    /// assert!(g.scale(1e200).unwrap().scale(1e200).is_err());
    /// ```
    pub fn scale(&self, k: f64) -> Result<Tf> {
        check_finite(&Poly::constant(k))?;
        Tf::new(self.num.scale(k), self.den.clone())
    }

    /// `-G`.
    pub fn neg(&self) -> Tf {
        Tf {
            num: -&self.num,
            den: self.den.clone(),
        }
    }

    /// The same transfer function with a monic denominator (coefficients divided
    /// by the leading denominator coefficient, so the new leading one is exactly 1).
    pub fn normalize_monic_den(&self) -> Tf {
        let l = self.den.leading();
        let div =
            |p: &Poly| Poly::from_coeffs_unchecked(p.coeffs().iter().map(|a| a / l).collect());
        Tf {
            num: div(&self.num),
            den: div(&self.den),
        }
    }

    /// Poles (roots of the denominator), see [`Poly::roots`] for order and accuracy.
    pub fn poles(&self) -> Result<Vec<C64>> {
        self.den.roots()
    }

    /// Zeros (roots of the numerator); the zero transfer function has none.
    pub fn zeros(&self) -> Result<Vec<C64>> {
        if self.num.is_zero() {
            return Ok(Vec::new());
        }
        self.num.roots()
    }

    /// `G(s)`; infinite or NaN at a pole.
    pub fn eval(&self, s: C64) -> C64 {
        self.num.eval_complex(s) / self.den.eval_complex(s)
    }

    /// `deg den - deg num` (for a zero numerator: `deg den`).
    pub fn relative_degree(&self) -> i64 {
        let dd = self.den.degree().unwrap_or(0) as i64;
        match self.num.degree() {
            Some(dn) => dd - dn as i64,
            None => dd,
        }
    }

    /// `deg num <= deg den`.
    pub fn is_proper(&self) -> bool {
        self.relative_degree() >= 0
    }

    /// `deg num < deg den`; the zero transfer function counts as strictly proper.
    pub fn is_strictly_proper(&self) -> bool {
        self.num.is_zero() || self.relative_degree() > 0
    }

    /// Low-frequency behaviour after cancelling common exact `s` factors; never
    /// NaN and never divides by zero (it can overflow to ±inf for absurd ratios).
    pub fn dc_gain(&self) -> DcGain {
        if self.num.is_zero() {
            return DcGain::Finite(0.0);
        }
        let (zn, n) = self.num.deflate_zero_roots();
        let (zd, d) = self.den.deflate_zero_roots();
        // After deflation n(0) and d(0) are both non-zero.
        let ratio = n.coeff(0) / d.coeff(0);
        match zd.cmp(&zn) {
            std::cmp::Ordering::Greater => DcGain::Integrating {
                order: zd - zn,
                gain: ratio,
            },
            std::cmp::Ordering::Less => DcGain::Differentiating { order: zn - zd },
            std::cmp::Ordering::Equal => DcGain::Finite(ratio),
        }
    }

    /// Minimal realisation by zero/pole cancellation.
    ///
    /// Rule: common exact roots at the origin are cancelled first (reported as
    /// `0+0j`). Then each remaining zero, in root order, is paired with the nearest
    /// unused pole of the same kind (real with real; a complex zero's `im > 0`
    /// member with a pole's `im > 0` member, so both conjugates cancel together),
    /// and the pair is cancelled if `|z - p| <= rel_tol · max(|z|, |p|)`. The
    /// cancelled factor is the real polynomial of the pair averages `(z + p)/2`;
    /// it is divided out of numerator and denominator (the better of high- and
    /// low-order division, the tiny remainder discarded). A zero numerator gives
    /// `0 / 1` with nothing reported cancelled.
    ///
    /// Refuses a negative or non-finite `rel_tol` ([`InputError::Invalid`]).
    pub fn minreal(&self, rel_tol: f64) -> Result<Minreal> {
        if !(rel_tol.is_finite() && rel_tol >= 0.0) {
            return Err(Error::invalid(Param::RelTol, rel_tol, "finite and >= 0"));
        }
        if self.num.is_zero() {
            return Ok(Minreal {
                tf: Tf::new(Poly::zero(), Poly::constant(1.0))?,
                cancelled: Vec::new(),
                rel_tol,
            });
        }
        let (zn, n) = self.num.deflate_zero_roots();
        let (zd, d) = self.den.deflate_zero_roots();
        let k = zn.min(zd);
        let num = Poly::from_ascending(self.num.coeffs()[k..].to_vec())?;
        let den = Poly::from_ascending(self.den.coeffs()[k..].to_vec())?;
        let mut cancelled = vec![C64::new(0.0, 0.0); k];

        let zeros: Vec<C64> = n.roots()?.into_iter().filter(|r| r.im >= 0.0).collect();
        let poles: Vec<C64> = d.roots()?.into_iter().filter(|r| r.im >= 0.0).collect();
        let mut used = vec![false; poles.len()];
        let mut common = Vec::new();
        for z in &zeros {
            let is_real = z.im == 0.0;
            let best = poles
                .iter()
                .enumerate()
                .filter(|(j, p)| !used[*j] && (p.im == 0.0) == is_real)
                .map(|(j, p)| (j, (z - p).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((j, dist)) = best {
                let p = poles[j];
                if dist <= rel_tol * z.norm().max(p.norm()) {
                    used[j] = true;
                    let avg = (z + p) * 0.5;
                    // Keep the kind exact so the factor is real linear or quadratic.
                    common.push(if is_real { C64::new(avg.re, 0.0) } else { avg });
                }
            }
        }
        let (mut num, mut den) = if common.is_empty() {
            (num, den)
        } else {
            let c = Poly::from_roots(&common, 1.0);
            (num.exact_quotient(&c)?, den.exact_quotient(&c)?)
        };
        // The division leaves rounding residue where a root at the origin belongs (F/U =
        // b0/(V1·V2·s) came out as b0/(V1·V2·s − 1.65e-24)): a root of a quotient within
        // the cancellation tolerance of the origin, rel_tol × the smallest cancelled root's
        // modulus, is the origin.
        let rho = common
            .iter()
            .map(|r| r.norm())
            .filter(|r| *r > 0.0)
            .fold(f64::INFINITY, f64::min);
        if rho.is_finite() {
            let thr = rel_tol * rho;
            num = snap_origin(num, thr)?;
            den = snap_origin(den, thr)?;
            let z = num.zero_roots().min(den.zero_roots());
            if z > 0 {
                num = Poly::from_ascending(num.coeffs()[z..].to_vec())?;
                den = Poly::from_ascending(den.coeffs()[z..].to_vec())?;
                cancelled.extend(std::iter::repeat_n(C64::new(0.0, 0.0), z));
            }
        }
        for r in &common {
            cancelled.push(*r);
            if r.im != 0.0 {
                cancelled.push(r.conj());
            }
        }
        cancelled.sort_by(crate::poly::root_order);
        Ok(Minreal {
            tf: Tf::new(num, den)?,
            cancelled,
            rel_tol,
        })
    }

    /// Bode / time-constant form, see [`Normalized`]. The gain is taken from the
    /// lowest non-zero coefficients (`num_m / den_k`), not from root products, so
    /// it is as accurate as the coefficients. A zero numerator gives gain 0 and
    /// no factors.
    pub fn normalized(&self) -> Result<Normalized> {
        if self.num.is_zero() {
            return Ok(Normalized {
                gain: 0.0,
                integrators: 0,
                zeros: Vec::new(),
                poles: Vec::new(),
            });
        }
        let (zn, n) = self.num.deflate_zero_roots();
        let (zd, d) = self.den.deflate_zero_roots();
        let too_many = |_| {
            Error::invalid(
                Param::Degree,
                zn.max(zd),
                "at most i32::MAX roots at the origin",
            )
        };
        let integrators =
            i32::try_from(zd).map_err(too_many)? - i32::try_from(zn).map_err(too_many)?;
        Ok(Normalized {
            gain: n.coeff(0) / d.coeff(0),
            integrators,
            zeros: factors(&n.roots()?),
            poles: factors(&d.roots()?),
        })
    }
}

/// `p` with its roots of modulus ≤ `thr` moved exactly to the origin: p = s^k·q with q the
/// quotient of p by the factor of those roots (the kind of each root kept: real linear
/// factors, conjugate pairs quadratic).
fn snap_origin(p: Poly, thr: f64) -> Result<Poly> {
    let (z, q) = p.deflate_zero_roots();
    if q.degree().is_none_or(|d| d == 0) {
        return Ok(p);
    }
    let tiny: Vec<C64> = q.roots()?.into_iter().filter(|r| r.norm() <= thr).collect();
    if tiny.is_empty() {
        return Ok(p);
    }
    let factor = Poly::from_roots(&tiny, 1.0);
    let rest = q.exact_quotient(&factor)?;
    Ok(&Poly::monomial(1.0, z + tiny.len()) * &rest)
}

impl fmt::Display for Tf {
    /// `num / (den)`, the numerator parenthesised when it has several terms, e.g.
    /// `2.134e-3 / (2.850e-7 s^3 + 1.140e-6 s^2 + 1.091e-2 s)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.num.term_count() > 1 {
            write!(f, "({}) / ({})", self.num, self.den)
        } else {
            write!(f, "{} / ({})", self.num, self.den)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn tf(num: &[f64], den: &[f64]) -> Tf {
        Tf::from_descending(num, den).unwrap()
    }

    /// A series product that underflows is refused, not returned as 0 (1e-300·1e-10); one
    /// that stays normal is exact (1e-300·1e-5 = 1e-305).
    #[test]
    fn series_products_that_underflow_are_refused() {
        let a = tf(&[1e-300], &[1.0, 1.0]);
        let err = a.series(&tf(&[1e-10], &[1.0, 2.0])).unwrap_err();
        assert!(matches!(err, Error::Input(_)), "{err}");
        assert!(err.to_string().contains("underflows"), "{err}");
        let ok = a.series(&tf(&[1e-5], &[1.0, 2.0])).unwrap();
        assert_eq!(ok.num().coeffs(), &[1e-300 * 1e-5]);
        assert!(ok.num().coeffs()[0].is_normal());
    }

    /// 1 + G·H(∞) = 0 is ill-posed: s/(1 − s) under unity feedback would be T = s (improper),
    /// and G = −1 with H = 1 has no closed loop at all. A loop whose leading terms do not
    /// cancel closes: s/(s + 1) gives s/(2s + 1).
    #[test]
    fn feedback_with_cancelling_leading_terms_is_ill_posed() {
        let ill = |g: Tf, h: Tf| {
            assert!(
                matches!(
                    g.feedback(&h),
                    Err(Error::Input(InputError::IllPosedFeedback))
                ),
                "{g} with {h}"
            );
        };
        ill(tf(&[1.0, 0.0], &[-1.0, 1.0]), Tf::one());
        ill(tf(&[-1.0], &[1.0]), Tf::one());
        ill(tf(&[2.0, 0.0], &[1.0, 1.0]), tf(&[-0.5], &[1.0]));
        let t = tf(&[1.0, 0.0], &[1.0, 1.0]).unity_feedback().unwrap();
        assert_eq!(t, tf(&[1.0, 0.0], &[2.0, 1.0]));
    }

    const M: f64 = 5.0;
    const F: f64 = 20.0;
    const KP: f64 = 1.9141e5;
    const V1V2: f64 = 5.6997e-8;
    const B0: f64 = 2.1341e-3;

    /// `b0 (M s^2 + f s + Kp) / (s V1V2 (M s^2 + f s + Kp))`.
    fn type1_third_order() -> Tf {
        let q = Poly::from_descending(&[M, F, KP]).unwrap();
        Tf::new(q.scale(B0), &Poly::monomial(V1V2, 1) * &q).unwrap()
    }

    #[test]
    fn construction() {
        assert_eq!(
            Tf::new(Poly::constant(1.0), Poly::zero()),
            Err(Error::Input(InputError::ZeroDenominator))
        );
        assert_eq!(
            Tf::from_descending(&[1.0], &[0.0, 0.0]),
            Err(Error::Input(InputError::ZeroDenominator))
        );
        assert!(matches!(
            Tf::from_descending(&[1.0], &[1.0, f64::NAN]),
            Err(Error::Input(InputError::NonFiniteCoefficient {
                index: 1,
                ..
            }))
        ));
        assert_eq!(Tf::integrator(), tf(&[1.0], &[1.0, 0.0]));
        assert_eq!(Tf::gain(3.0).unwrap(), tf(&[3.0], &[1.0]));
        let g = tf(&[1.0, 2.0], &[1.0, 3.0]);
        assert_eq!(g.num(), &Poly::from_descending(&[1.0, 2.0]).unwrap());
        assert_eq!(g.den(), &Poly::from_descending(&[1.0, 3.0]).unwrap());
    }

    #[test]
    fn interconnections_by_hand() {
        let a = tf(&[1.0], &[1.0, 1.0]);
        let b = tf(&[2.0], &[1.0, 2.0]);
        assert_eq!(a.series(&b).unwrap(), tf(&[2.0], &[1.0, 3.0, 2.0]));
        // 1/(s+1) + 2/(s+2) = (3s + 4)/(s^2 + 3s + 2)
        assert_eq!(a.parallel(&b).unwrap(), tf(&[3.0, 4.0], &[1.0, 3.0, 2.0]));
        // Shared denominator is kept, not squared.
        assert_eq!(
            a.parallel(&a.scale(2.0).unwrap()).unwrap(),
            tf(&[3.0], &[1.0, 1.0])
        );
        // 1/(s(s+1)) in unity feedback = 1/(s^2 + s + 1)
        let l = tf(&[1.0], &[1.0, 1.0, 0.0]);
        assert_eq!(l.unity_feedback().unwrap(), tf(&[1.0], &[1.0, 1.0, 1.0]));
        // (1/s) with H = 1/(s+2): (s+2)/(s^2 + 2s + 1)
        let fb = Tf::integrator().feedback(&tf(&[1.0], &[1.0, 2.0])).unwrap();
        assert_eq!(fb, tf(&[1.0, 2.0], &[1.0, 2.0, 1.0]));
        assert_eq!(
            Tf::gain(-1.0).unwrap().unity_feedback(),
            Err(Error::Input(InputError::IllPosedFeedback))
        );
        assert_eq!(a.inverse().unwrap(), tf(&[1.0, 1.0], &[1.0]));
        assert_eq!(
            Tf::gain(0.0).unwrap().inverse(),
            Err(Error::Input(InputError::ZeroDenominator))
        );
        assert_eq!(a.neg(), tf(&[-1.0], &[1.0, 1.0]));
        assert_eq!(a.scale(4.0).unwrap(), tf(&[4.0], &[1.0, 1.0]));
        assert_eq!(
            tf(&[2.0], &[2.0, 4.0]).normalize_monic_den(),
            tf(&[1.0], &[1.0, 2.0])
        );
    }

    #[test]
    fn scale_refuses_non_finite_gains_and_overflow() {
        let g = tf(&[1.0, 2.0], &[1.0, 3.0]);
        for k in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(
                g.scale(k),
                Err(Error::Input(InputError::NonFiniteCoefficient { .. }))
            ));
        }
        // 2·1e200·1e200 overflows; so does a zero numerator times NaN, refused by k itself.
        let big = g.scale(1e200).unwrap();
        assert!(matches!(
            big.scale(1e200),
            Err(Error::Input(InputError::NonFiniteCoefficient { .. }))
        ));
        assert!(tf(&[0.0], &[1.0]).scale(f64::NAN).is_err());
        assert_eq!(g.scale(-0.5).unwrap(), tf(&[-0.5, -1.0], &[1.0, 3.0]));
    }

    #[test]
    fn series_and_parallel_refuse_overflow() {
        // Numerators 1e200: their product 1e400 is beyond f64 whatever the denominators.
        let a = tf(&[1e200], &[1.0, 1.0]);
        let b = tf(&[1e200], &[1.0, 2.0]);
        assert!(matches!(
            a.series(&b),
            Err(Error::Input(InputError::NonFiniteCoefficient { .. }))
        ));
        // n1·d2 + n2·d1 with 1e200·1e200 denominators: (s + 1e200)(s + 1e200) has
        // 1e400 in its constant term even when monic.
        let c = tf(&[1.0], &[1.0, 1e200]);
        let d = tf(&[2.0], &[1.0, -1e200]);
        assert!(matches!(
            c.parallel(&d),
            Err(Error::Input(InputError::NonFiniteCoefficient { .. }))
        ));
        // Same denominator: the numerators' sum 2·f64::MAX overflows.
        let m = tf(&[f64::MAX], &[1.0, 1.0]);
        assert!(m.parallel(&m).is_err());
        // Overflow rescued by monic denominators: 1e200/(1e200·s + 1e200) is 1/(s + 1), and
        // its square 1/(s + 1)², though the raw products are 1e400-sized.
        let e = tf(&[1e200], &[1e200, 1e200]);
        let ee = e.series(&e).unwrap();
        assert_relative_eq!(ee.eval(C64::new(0.0, 0.0)).re, 1.0, max_relative = 1e-15);
        assert_relative_eq!(ee.eval(C64::new(1.0, 0.0)).re, 0.25, max_relative = 1e-15);
        let sum = e.parallel(&tf(&[1.0], &[1e200, 2e200])).unwrap();
        // 1/(s + 1) + 1e-200/(s + 2) at s = 0: 1 + 0.5e-200.
        assert_relative_eq!(sum.eval(C64::new(0.0, 0.0)).re, 1.0, max_relative = 1e-15);
    }

    #[test]
    fn series_survives_underflow() {
        let tiny = tf(&[2e-200], &[1e-200]);
        let g = tiny.series(&tiny).unwrap();
        assert!(!g.den().is_zero());
        assert_relative_eq!(g.eval(C64::new(0.0, 0.0)).re, 4.0, max_relative = 1e-15);
    }

    #[test]
    fn poles_zeros_eval_degree() {
        let g = tf(&[1.0, 2.0], &[1.0, 3.0, 2.0, 0.0]);
        let p = g.poles().unwrap();
        assert_eq!(p.len(), 3);
        assert_relative_eq!(p[0].re, -2.0, max_relative = 1e-14);
        assert_relative_eq!(p[1].re, -1.0, max_relative = 1e-14);
        assert_eq!(p[2], C64::new(0.0, 0.0));
        assert_eq!(g.zeros().unwrap(), vec![C64::new(-2.0, 0.0)]);
        assert!(Tf::gain(0.0).unwrap().zeros().unwrap().is_empty());
        assert_eq!(g.eval(C64::new(1.0, 0.0)), C64::new(0.5, 0.0));
        assert_eq!(g.relative_degree(), 2);
        assert!(g.is_proper() && g.is_strictly_proper());
        let h = tf(&[1.0, 0.0, 0.0], &[1.0, 1.0]);
        assert_eq!(h.relative_degree(), -1);
        assert!(!h.is_proper());
        assert!(tf(&[1.0, 0.0], &[1.0, 1.0]).is_proper());
        assert!(!tf(&[1.0, 0.0], &[1.0, 1.0]).is_strictly_proper());
        assert_eq!(tf(&[0.0], &[1.0, 1.0]).relative_degree(), 1);
        assert!(Tf::gain(0.0).unwrap().is_strictly_proper());
    }

    #[test]
    fn dc_gains() {
        assert_eq!(
            Tf::integrator().dc_gain(),
            DcGain::Integrating {
                order: 1,
                gain: 1.0
            }
        );
        assert_eq!(
            tf(&[1.0, 2.0], &[1.0, 1.0, 0.0]).dc_gain(),
            DcGain::Integrating {
                order: 1,
                gain: 2.0
            }
        );
        let d = tf(&[1.0, 0.0], &[1.0, 1.0]).dc_gain();
        assert_eq!(d, DcGain::Differentiating { order: 1 });
        assert_eq!(d.value(), Some(0.0));
        assert_eq!(tf(&[2.0], &[1.0, 4.0]).dc_gain(), DcGain::Finite(0.5));
        assert_eq!(Tf::gain(0.0).unwrap().dc_gain(), DcGain::Finite(0.0));
        // Common s cancels: s/(s(s+2)) = 1/(s+2).
        assert_eq!(
            tf(&[1.0, 0.0], &[1.0, 2.0, 0.0]).dc_gain(),
            DcGain::Finite(0.5)
        );
        assert_eq!(
            tf(&[3.0, 0.0], &[1.0, 0.0, 0.0, 0.0]).dc_gain(),
            DcGain::Integrating {
                order: 2,
                gain: 3.0
            }
        );
        assert_eq!(Tf::integrator().dc_gain().value(), None);
    }

    #[test]
    fn minreal_simple() {
        // (s+1)(s+2) / ((s+1)(s+3))
        let g = tf(&[1.0, 3.0, 2.0], &[1.0, 4.0, 3.0]);
        let m = g.minreal(MINREAL_REL_TOL).unwrap();
        assert_eq!(m.cancelled.len(), 1);
        assert_relative_eq!(m.cancelled[0].re, -1.0, max_relative = 1e-14);
        assert_eq!(m.cancelled[0].im, 0.0);
        let (n, d) = (m.tf.num().coeffs(), m.tf.den().coeffs());
        assert_eq!((n.len(), d.len()), (2, 2));
        assert_relative_eq!(n[0], 2.0, max_relative = 1e-14);
        assert_relative_eq!(n[1], 1.0, max_relative = 1e-14);
        assert_relative_eq!(d[0], 3.0, max_relative = 1e-14);
        assert_relative_eq!(d[1], 1.0, max_relative = 1e-14);
        assert_eq!(m.rel_tol, MINREAL_REL_TOL);
        // Nothing in common: unchanged.
        let h = tf(&[1.0, 2.0], &[1.0, 3.0]);
        let m = h.minreal(MINREAL_REL_TOL).unwrap();
        assert!(m.cancelled.is_empty());
        assert_eq!(m.tf, h);
        // Exact origin cancellation: s(s+1)/(s^2 (s+2)).
        let m = tf(&[1.0, 1.0, 0.0], &[1.0, 2.0, 0.0, 0.0])
            .minreal(1e-9)
            .unwrap();
        assert_eq!(m.cancelled, vec![C64::new(0.0, 0.0)]);
        assert_eq!(m.tf, tf(&[1.0, 1.0], &[1.0, 2.0, 0.0]));
        for tol in [-1.0, f64::NAN] {
            let e = g.minreal(tol).unwrap_err();
            assert_eq!(e.param(), Some(Param::RelTol), "{e}");
            assert!(e.is_bad_input());
        }
        let z = Tf::from_descending(&[0.0], &[1.0, 5.0])
            .unwrap()
            .minreal(1e-6)
            .unwrap();
        assert_eq!(z.tf, Tf::gain(0.0).unwrap());
    }

    #[test]
    fn minreal_cancels_a_common_quadratic() {
        let m = type1_third_order().minreal(MINREAL_REL_TOL).unwrap();
        assert_eq!(m.cancelled.len(), 2);
        let want = C64::new(-F / (2.0 * M), (KP / M - (F / (2.0 * M)).powi(2)).sqrt());
        assert!((m.cancelled[1] - want).norm() <= 1e-12 * want.norm());
        assert_eq!(m.cancelled[0], m.cancelled[1].conj());
        let (n, d) = (m.tf.num(), m.tf.den());
        assert_eq!((n.degree(), d.degree()), (Some(0), Some(1)));
        assert_eq!(d.coeff(0), 0.0);
        assert_relative_eq!(n.coeff(0) / d.coeff(1), B0 / V1V2, max_relative = 1e-12);
        match m.tf.dc_gain() {
            DcGain::Integrating { order: 1, gain } => {
                assert_relative_eq!(gain, B0 / V1V2, max_relative = 1e-12)
            }
            other => panic!("{other:?}"),
        }
        let nf = m.tf.normalized().unwrap();
        assert_eq!(nf.to_string(), "3.744e4 / s");
        assert_eq!(nf.integrators, 1);
    }

    #[test]
    fn normalized_forms() {
        let g = type1_third_order();
        let nf = g.normalized().unwrap();
        assert_eq!(nf.integrators, 1);
        assert_relative_eq!(nf.gain, B0 / V1V2, max_relative = 1e-14);
        let wn = (KP / M).sqrt();
        let zeta = F / (2.0 * (KP * M).sqrt());
        for f in nf.zeros.iter().chain(&nf.poles) {
            match *f {
                Factor::Pair { wn: w, zeta: z } => {
                    assert_relative_eq!(w, wn, max_relative = 1e-12);
                    assert_relative_eq!(z, zeta, max_relative = 1e-10);
                }
                Factor::Real { .. } => panic!("expected a pair"),
            }
        }
        assert_eq!(
            nf.to_string(),
            "3.744e4 · (s^2/1.957e2^2 + 2·1.022e-2·s/1.957e2 + 1) \
             / (s · (s^2/1.957e2^2 + 2·1.022e-2·s/1.957e2 + 1))"
        );
        let s = C64::new(0.3, 40.0);
        assert!((nf.eval(s) - g.eval(s)).norm() <= 1e-12 * g.eval(s).norm());

        // (s+2)/(s(s+1)) = 2 (1 + s/2) / (s (1 + s/1))
        let h = tf(&[1.0, 2.0], &[1.0, 1.0, 0.0]).normalized().unwrap();
        assert_eq!(h.gain, 2.0);
        assert_eq!(h.zeros, vec![Factor::Real { root: -2.0 }]);
        assert_eq!(h.poles, vec![Factor::Real { root: -1.0 }]);
        assert_eq!(h.poles[0].time_constant(), Some(1.0));
        assert_eq!(
            h.to_string(),
            "2.000e0 · (1 + s/2.000e0) / (s · (1 + s/1.000e0))"
        );
        // s^2 / (s - 3): zeros at the origin and an unstable real pole.
        let k = tf(&[1.0, 0.0, 0.0], &[1.0, -3.0]).normalized().unwrap();
        assert_eq!(k.integrators, -2);
        assert_eq!(k.to_string(), "-3.333e-1 · s^2 / (1 - s/3.000e0)");
        assert_eq!(
            Tf::gain(2.0).unwrap().normalized().unwrap().to_string(),
            "2.000e0"
        );
        let neg = Factor::Pair {
            wn: 2.0,
            zeta: -0.5,
        };
        assert_eq!(
            neg.to_string(),
            "(s^2/2.000e0^2 - 2·5.000e-1·s/2.000e0 + 1)"
        );
        assert_eq!(neg.time_constant(), None);
    }

    #[test]
    fn display() {
        let g = tf(&[2.1341e-3], &[2.8498e-7, 1.1399e-6, 1.0910e-2, 0.0]);
        assert_eq!(
            g.to_string(),
            "2.134e-3 / (2.850e-7 s^3 + 1.140e-6 s^2 + 1.091e-2 s)"
        );
        let h = tf(&[1.0, 2.0], &[1.0, 3.0, 2.0]);
        assert_eq!(
            h.to_string(),
            "(1.000e0 s + 2.000e0) / (1.000e0 s^2 + 3.000e0 s + 2.000e0)"
        );
        assert_eq!(Tf::gain(0.0).unwrap().to_string(), "0 / (1.000e0)");
    }
}
