//! Exact step metrics from the modal form of a response: the fast path of
//! [`super::stepinfo::step_metrics`], taken when the form is trustworthy.
//!
//! A step response with simple stable poles p_i is y(t) = y_f + f(t), with
//! f(t) = Σ w_i·Re(r_i·e^{p_i·t}) (r_i = N(p_i)/(p_i·D'(p_i)), the partial fractions of the
//! channel N/D; a complex pair appears once with w = 2, a real pole with w = 1). Every metric
//! is a question about f on [0, ∞): the first time it reaches a level (the rise), the last
//! time |f| reaches the band (settling), its supremum and infimum over [0, ∞) and over
//! [t90, ∞). Each question is answered by bisecting [0, ∞) with certified bounds, never by
//! sampling: on an interval [a, b] the k-th derivative of a real pole's term lies between its
//! end values (it is monotone), and a complex pair's within both (v_a + v_b ± L·(b − a))/2
//! (L = w·|r·p^{k+1}|·e^{σ·a} bounds its slope there) and ±w·|r·p^k|·e^{σ·a}. An interval that
//! cannot hold the answer is dropped whole; one on which f is monotone (f' of one sign), or
//! has a single extremum (f'' of one sign), is solved by safeguarded Newton iteration on the
//! closed form; any other is halved. The cost is that of the structure of the response (its
//! turns near the answers), not of its length: a resonance that has died out, or a slow mode
//! that takes minutes, costs a few intervals.
//!
//! The form is used only when it can be trusted: every pole simple, stable and finite, the
//! channel carrying every pole of the realisation, the residues not cancelling each other
//! (Σ|r_i| at most [`CONDITION`]·|Δ|), and the form reproducing the realisation's first n
//! derivatives at t = 0 (its Markov parameters) to [`MOMENTS`] relative. Otherwise, or when a
//! search exceeds its budget, the grid path of `step_metrics` answers instead.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::C64;
use crate::poly::Poly;

/// Σ|r_i| may exceed |Δ| by at most this factor: beyond it the terms cancel and f loses
/// digits (and the bounds of the searches, which add the terms' sizes, lose their grip).
const CONDITION: f64 = 100.0;

/// Tolerance of the Markov-parameter check of the form, relative to the step.
const MOMENTS: f64 = 1e-12;

/// The most points one search may evaluate before the grid path takes over.
const POINT_BUDGET: usize = 20_000;

/// Derivatives of f kept at every point: f, f', …, f⁗ (the bounds of f^{(k)}, k ≤ 2, use
/// Taylor polynomials to f^{(k+2)}).
const KEPT: usize = 5;

/// Per point and term: e^{σt} and the term's derivatives 0..KEPT.
const STRIDE: usize = KEPT + 1;

/// One term w·Re(r·e^{p·t}) of f, with its derivatives' coefficients w·r·p^k (k = 0..5) and
/// their sizes.
#[derive(Debug, Clone, Copy)]
struct Term {
    sigma: f64,
    omega: f64,
    rk: [C64; 6],
    mk: [f64; 6],
}

/// The modal form of one step response, the metrics' searches over it, and their points.
#[derive(Debug, Clone, Default)]
pub(crate) struct ModalForm {
    terms: Vec<Term>,
    /// The time scale: the fastest |pole| P, rad/s. Inside, time is τ = t·P and every
    /// pole, rate and derivative is in that scale.
    rate: f64,
    /// The slowest decay rate (in τ).
    slowest: f64,
    /// f' has the sign of the first non-zero Markov parameter on (0, calm] (0: no such
    /// interval is known).
    calm: f64,
    /// Points: time, f and its derivatives, and per term e^{σt} and its derivatives.
    t: Vec<f64>,
    f: Vec<[f64; KEPT]>,
    v: Vec<f64>,
    /// The points [0, ∞) is first cut at: 0, t* of `calm` (if any), the horizon.
    cuts: Vec<usize>,
    /// Per point, M_j(t) = Σ w·|r·p^j|·e^{σt} (j = 0..5): |f^{(j)}| on [t, ∞) is below it.
    sizes: Vec<[f64; 6]>,
    /// What is known of each interval (a, b) visited: the searches share their points and
    /// bounds.
    nodes: HashMap<(usize, usize), Node, BuildHasherDefault<PairHasher>>,
    /// The polished poles (each pair conjugate), and Σ w·|r|.
    poles: Vec<C64>,
    size: f64,
}

/// What a modal pass found, in y units and seconds: the rise crossings, the extremes over [0, ∞) and over
/// [t90, ∞) (value, time; the time is +∞ for the limit y_f itself), and the settling time.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Found {
    pub t10: f64,
    pub t90: f64,
    pub gmax: (f64, f64),
    pub gmin: (f64, f64),
    pub smax: (f64, f64),
    pub smin: (f64, f64),
    pub settling_time: f64,
}

/// The start of the response the form must reproduce: y(0), y_f and the Markov parameters
/// m_k = f^{(k)}(0+) (m_0 = y(0) − y_f, m_k = C·A^{k−1}·B·u).
pub(crate) struct Anchor<'a> {
    pub y0: f64,
    pub yf: f64,
    /// m_0, m_1, …: the first `checked` are compared with the form, all of them bound f'
    /// near t = 0.
    pub markov: &'a [f64],
    pub checked: usize,
}

/// Index of the point at t = +∞ (f and every term 0).
const INF: usize = 0;

impl ModalForm {
    /// The modal form of `num/den` at `poles` (the realisation's), polished on `den`; `false`
    /// when it cannot be trusted (see the module's documentation).
    pub(crate) fn build(&mut self, num: &Poly, den: &Poly, poles: &[C64], s: &Anchor<'_>) -> bool {
        self.terms.clear();
        let delta = s.yf - s.y0;
        if den.degree() != Some(poles.len()) || poles.is_empty() || delta == 0.0 {
            return false;
        }
        // Polished poles, each pair exactly conjugate.
        let dd = den.derivative();
        let mut all = std::mem::take(&mut self.poles);
        all.clear();
        for &p in poles.iter().filter(|p| p.im >= 0.0) {
            let q = polish(den, &dd, p);
            if p.im > 0.0 {
                all.extend([q, q.conj()]);
            } else {
                all.push(C64::new(q.re, 0.0));
            }
        }
        self.rate = all.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let ok = all.len() == poles.len()
            && self.rate > 0.0
            && self.rate.is_finite()
            && self.terms_from(num, den.leading(), &all, delta);
        self.poles = all;
        ok && self.reproduces(s, delta)
    }

    /// The terms at the (polished) poles `all`: r_i = N(p_i)/(p_i·lead·Π_{j≠i}(p_i − p_j)),
    /// the product form (no cancellation in D'(p_i)), in the time scale τ = t·P of the
    /// fastest pole (the terms' derivatives w.r.t. τ use p/P, of modulus ≤ 1, so none
    /// overflows or underflows whatever the time scale); `false` for an unstable, non-finite
    /// or ill-conditioned form.
    fn terms_from(&mut self, num: &Poly, lead: f64, all: &[C64], delta: f64) -> bool {
        let mut size = 0.0;
        self.slowest = f64::INFINITY;
        for (i, &p) in all.iter().enumerate() {
            if p.im < 0.0 {
                continue;
            }
            let w = if p.im > 0.0 { 2.0 } else { 1.0 };
            let mut d = p * lead;
            for (j, &q) in all.iter().enumerate() {
                if j != i {
                    d *= p - q;
                }
            }
            let r = num.eval_complex(p) / d * w;
            let p = p / self.rate;
            let mut rk = [r; 6];
            for k in 1..6 {
                rk[k] = rk[k - 1] * p;
            }
            let mk = rk.map(|z| z.norm());
            if !(p.re < 0.0
                && p.re.is_finite()
                && p.im.is_finite()
                && mk.iter().all(|m| m.is_finite()))
            {
                return false;
            }
            size += mk[0];
            self.slowest = self.slowest.min(-p.re);
            self.terms.push(Term {
                sigma: p.re,
                omega: p.im,
                rk,
                mk,
            });
        }
        self.size = size;
        size <= CONDITION * delta.abs()
    }

    /// Whether Σ w·Re(r·(p/P)^k) equals each Markov parameter m_k/P^k (both in τ) within
    /// [`MOMENTS`] of its scale, |Δ|·M_k/M_0 (M_k = Σ w|r||p/P|^k): f^{(k)} is then known to
    /// that fraction of the step.
    fn reproduces(&self, s: &Anchor<'_>, delta: f64) -> bool {
        let mut pk: Vec<C64> = self.terms.iter().map(|t| t.rk[0]).collect();
        for (k, &m) in s.markov.iter().take(s.checked).enumerate() {
            if k > 0 {
                for (z, t) in pk.iter_mut().zip(&self.terms) {
                    *z *= C64::new(t.sigma, t.omega);
                }
            }
            let (sum, size) = pk
                .iter()
                .fold((0.0, 0.0), |(s, n), z| (s + z.re, n + z.norm()));
            let m = m / self.rate.powi(k as i32);
            let scale = (delta.abs() * size / self.size).max(m.abs());
            let agrees = (sum - m).abs() <= MOMENTS * scale + f64::MIN_POSITIVE;
            if !agrees {
                return false;
            }
        }
        true
    }

    /// Rounding of f as evaluated: a bound on the error of a sum of the terms.
    pub(crate) fn noise(&self) -> f64 {
        64.0 * f64::EPSILON * self.size
    }

    /// The metrics of the response with band `limit` (absolute, in y units) and rounding
    /// `eps`; `None` when a search exceeds its budget.
    pub(crate) fn metrics(&mut self, s: &Anchor<'_>, limit: f64, eps: f64) -> Option<Found> {
        let (y0, yf) = (s.y0, s.yf);
        let delta = yf - y0;
        let dir = delta.signum();
        self.t.clear();
        self.f.clear();
        self.v.clear();
        self.cuts.clear();
        self.sizes.clear();
        self.nodes.clear();
        let m = self.terms.len();
        // A typical response needs 100–300 points: allocate once for that.
        self.nodes.reserve(512);
        self.t.reserve(256);
        self.f.reserve(256);
        self.sizes.reserve(256);
        self.v.reserve(256 * STRIDE * m);
        self.t.push(f64::INFINITY);
        self.f.push([0.0; KEPT]);
        self.sizes.push([0.0; 6]);
        self.v.extend(std::iter::repeat_n(0.0, STRIDE * m));
        let zero = self.push(0.0);
        let horizon = self.horizon(limit);
        self.calm = self.calm(s.markov).min(horizon);
        self.cuts.push(zero);
        if self.calm > 0.0 && self.calm < horizon {
            let calm = self.push(self.calm);
            self.cuts.push(calm);
        }
        let end = self.push(horizon);
        self.cuts.push(end);
        let t10 = self.first_reach(y0 + 0.1 * delta - yf, dir)?;
        let t90 = self.first_reach(y0 + 0.9 * delta - yf, dir)?;
        if !(t10.is_finite() && t90.is_finite()) {
            return None;
        }
        let from = self.push(t90);
        let gmax = self.sup(1.0, zero, eps)?;
        let gmin = self.sup(-1.0, zero, eps)?;
        // A supremum over [0, ∞) reached after t90 (or the limit) is the one over [t90, ∞).
        let smax = if gmax.1 >= t90 {
            gmax
        } else {
            self.sup(1.0, from, eps)?
        };
        let smin = if gmin.1 >= t90 {
            gmin
        } else {
            self.sup(-1.0, from, eps)?
        };
        let settling_time = self.last_exit(limit)?;
        // Back from τ to seconds.
        let sec = |tau: f64| tau / self.rate;
        Some(Found {
            t10: sec(t10),
            t90: sec(t90),
            gmax: (yf + gmax.0, sec(gmax.1)),
            gmin: (yf - gmin.0, sec(gmin.1)),
            smax: (yf + smax.0, sec(smax.1)),
            smin: (yf - smin.0, sec(smin.1)),
            settling_time: sec(settling_time),
        })
    }

    /// A t* such that f' has the sign of the first non-zero Markov parameter m_ρ on (0, t*]:
    /// f'(t) = Σ_{k=ρ}^{K} m_k·t^{k−1}/(k−1)! + R, |R| ≤ M_{K+1}·t^K/K! (Taylor at 0 over
    /// every Markov parameter known, M_j = Σ w|r||p|^j bounding |f^{(j)}|), so f' keeps the
    /// sign of m_ρ while |m_ρ|/(ρ−1)! exceeds the rest of the sum and R, over t^{ρ−1}. In
    /// the time scale τ = t·P of the fastest pole |p| = P; 0 when no t* is found.
    fn calm(&self, markov: &[f64]) -> f64 {
        let Some(rho) = (1..markov.len()).find(|&k| markov[k] != 0.0) else {
            return 0.0;
        };
        let kk = markov.len() - 1;
        // In τ: f^{(k)} at 0 is m_k/P^k, |f^{(j)}| ≤ M_j = Σ w|r||p/P|^j. s_k = |m_k|/(P^k·(k−1)!)
        // and the remainder's M_{K+1}·τ^{K−ρ+1}/K!.
        let mut scaled = Vec::with_capacity(kk + 1);
        let (mut fact, mut power) = (1.0, 1.0);
        for (k, &m) in markov.iter().enumerate().skip(1) {
            if k > 1 {
                fact *= (k - 1) as f64;
            }
            power *= self.rate;
            scaled.push(m.abs() / power / fact);
        }
        let remainder = self
            .terms
            .iter()
            .map(|t| t.mk[0] * t.sigma.hypot(t.omega).powi(kk as i32 + 1))
            .sum::<f64>()
            / (fact * kk as f64);
        let lead = scaled[rho - 1];
        // lead − Σ_{k>ρ} s_k·τ^{k−ρ} − B·τ^{K−ρ+1}/K!, the sum by Horner's rule.
        let margin = |tau: f64| {
            let mut acc = remainder;
            for k in (rho + 1..=kk).rev() {
                acc = acc * tau + scaled[k - 1];
            }
            lead - acc * tau
        };
        let mut hi = 1.0;
        for _ in 0..64 {
            let v = margin(hi);
            if v.is_nan() || v <= 0.0 {
                break;
            }
            hi *= 2.0;
        }
        let mut lo = 0.0;
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if margin(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let calm = 0.9 * lo;
        if calm.is_finite() && calm > 0.0 {
            calm
        } else {
            0.0
        }
    }

    /// The intervals [t_from, c_1], [c_1, c_2], …, [c_last, ∞) over the cuts after t_from.
    fn pieces(&self, from: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::with_capacity(self.cuts.len() + 1);
        let mut prev = from;
        for &c in &self.cuts {
            if self.t[c] > self.t[prev] {
                out.push((prev, c));
                prev = c;
            }
        }
        out.push((prev, INF));
        out
    }

    /// A time beyond which every term is below 1e-3 of the band: where [0, ∞) is first cut.
    fn horizon(&self, limit: f64) -> f64 {
        let n = self.terms.len() as f64;
        self.terms
            .iter()
            .map(|t| (1.0 + (t.mk[0] * n / (1e-3 * limit)).ln().max(0.0)) / -t.sigma)
            .fold(0.0, f64::max)
    }

    /// Evaluate f, its derivatives and every term at t; the new point's index.
    fn push(&mut self, t: f64) -> usize {
        let mut f = [0.0; KEPT];
        let mut sizes = [0.0; 6];
        for term in &self.terms {
            let e = (term.sigma * t).exp();
            for (j, m) in sizes.iter_mut().enumerate() {
                *m += term.mk[j] * e;
            }
            let mut vals = [0.0; KEPT];
            if term.omega == 0.0 {
                for (k, v) in vals.iter_mut().enumerate() {
                    *v = term.rk[k].re * e;
                }
            } else {
                let (sn, cs) = (term.omega * t).sin_cos();
                for (k, v) in vals.iter_mut().enumerate() {
                    *v = e * (term.rk[k].re * cs - term.rk[k].im * sn);
                }
            }
            for k in 0..KEPT {
                f[k] += vals[k];
            }
            self.v.push(e);
            self.v.extend_from_slice(&vals);
        }
        self.t.push(t);
        self.f.push(f);
        self.sizes.push(sizes);
        self.t.len() - 1
    }

    /// (f^{(k)}(t), f^{(k+1)}(t)) from the closed form, for the Newton iterations.
    fn at(&self, t: f64, k: usize) -> (f64, f64) {
        let (mut g, mut dg) = (0.0, 0.0);
        for term in &self.terms {
            let e = (term.sigma * t).exp();
            if term.omega == 0.0 {
                g += term.rk[k].re * e;
                dg += term.rk[k + 1].re * e;
            } else {
                let (sn, cs) = (term.omega * t).sin_cos();
                g += e * (term.rk[k].re * cs - term.rk[k].im * sn);
                dg += e * (term.rk[k + 1].re * cs - term.rk[k + 1].im * sn);
            }
        }
        (g, dg)
    }

    /// Certified bounds of f^{(k)} (k ≤ 2) over [t_a, t_b] (t_b may be +∞): the sum of the
    /// terms' bounds, intersected (b finite) with the Taylor polynomial of f^{(k)} at t_a to
    /// second order and its remainder M_{k+3}(t_a)·w³/6.
    fn range(&mut self, a: usize, b: usize, k: usize) -> (f64, f64) {
        if let Some(r) = self.nodes.get(&(a, b)).and_then(|n| n.bounds[k]) {
            return r;
        }
        let r = self.bounds(a, b, k);
        self.nodes.entry((a, b)).or_default().bounds[k] = Some(r);
        r
    }

    /// [`ModalForm::range`] computed.
    fn bounds(&self, a: usize, b: usize, k: usize) -> (f64, f64) {
        let m = self.terms.len();
        let w = self.t[b] - self.t[a];
        let va = &self.v[STRIDE * m * a..STRIDE * m * (a + 1)];
        let vb = &self.v[STRIDE * m * b..STRIDE * m * (b + 1)];
        let (mut lo, mut hi) = (0.0, 0.0);
        for ((term, ca), cb) in self
            .terms
            .iter()
            .zip(va.chunks_exact(STRIDE))
            .zip(vb.chunks_exact(STRIDE))
        {
            let (xa, xb) = (ca[1 + k], cb[1 + k]);
            if term.omega == 0.0 {
                let (l, h) = if xa < xb { (xa, xb) } else { (xb, xa) };
                lo += l;
                hi += h;
            } else {
                let amp = term.mk[k] * ca[0];
                let half = 0.5 * term.mk[k + 1] * ca[0] * w;
                let mid = 0.5 * (xa + xb);
                // w = ∞ (the last piece): half = ∞ and the amplitude bounds alone.
                let (l, h) = (mid - half, mid + half);
                lo += if l > -amp { l } else { -amp };
                hi += if h < amp { h } else { amp };
            }
        }
        let size = self.sizes[a][k];
        let margin = 64.0 * f64::EPSILON * size + f64::MIN_POSITIVE;
        let (mut lo, mut hi) = (lo - margin, hi + margin);
        if w.is_finite() {
            let [c0, c1, c2] = [self.f[a][k], self.f[a][k + 1], self.f[a][k + 2]];
            let end = c0 + c1 * w + 0.5 * c2 * w * w;
            let (mut qlo, mut qhi) = if c0 < end { (c0, end) } else { (end, c0) };
            let vertex = -c1 / c2;
            if vertex > 0.0 && vertex < w {
                let v = c0 - 0.5 * c1 * c1 / c2;
                qlo = qlo.min(v);
                qhi = qhi.max(v);
            }
            let r = self.sizes[a][k + 3] * w * w * w / 6.0
                + 64.0 * f64::EPSILON * (c0.abs() + (c1 * w).abs() + (c2 * w * w).abs() + size);
            lo = lo.max(qlo - r);
            hi = hi.min(qhi + r);
        }
        (lo, hi)
    }

    /// f' keeps one sign on (t_a, t_b) (b finite): its bounds exclude 0, or f'' keeps one
    /// sign (f' monotone) and f' does not change sign between the ends.
    fn monotone(&mut self, a: usize, b: usize) -> bool {
        if self.t[a] == 0.0 && self.t[b] <= self.calm {
            return true;
        }
        let (lo, hi) = self.range(a, b, 1);
        if lo > 0.0 || hi < 0.0 {
            return true;
        }
        if self.f[a][1] * self.f[b][1] < 0.0 {
            return false;
        }
        let (lo, hi) = self.range(a, b, 2);
        lo > 0.0 || hi < 0.0
    }

    /// [t_a, t_b] is too short to halve further.
    fn tiny(&self, a: usize, b: usize) -> bool {
        self.t[b] - self.t[a] <= 8.0 * f64::EPSILON * (self.t[b].abs() + 1.0)
    }

    /// Halve [t_a, t_b]: the new point (for [t, ∞), t·2, or the first cut beyond 0).
    fn split(&mut self, a: usize, b: usize) -> Option<usize> {
        if let Some(m) = self.nodes.get(&(a, b)).and_then(|n| n.mid) {
            return Some(m);
        }
        if self.t.len() >= POINT_BUDGET {
            return None;
        }
        let (ta, tb) = (self.t[a], self.t[b]);
        let mid = if tb.is_finite() {
            0.5 * (ta + tb)
        } else {
            ta.max(1.0 / self.slowest) * 2.0
        };
        let m = self.push(mid);
        self.nodes.entry((a, b)).or_default().mid = Some(m);
        Some(m)
    }

    /// The root of f^{(k)} − c in [t_a, t_b], where it changes sign and f^{(k)} is monotone:
    /// Newton steps kept inside a shrinking bracket, bisection when one leaves it.
    fn solve(&self, k: usize, c: f64, a: usize, b: usize) -> f64 {
        let (mut lo, mut hi) = (self.t[a], self.t[b]);
        let (ga, gb) = (self.f[a][k] - c, self.f[b][k] - c);
        if ga == 0.0 {
            return lo;
        }
        if gb == 0.0 {
            return hi;
        }
        let positive_at_lo = ga > 0.0;
        let mut t = lo - ga * (hi - lo) / (gb - ga);
        if !(t > lo && t < hi) {
            t = 0.5 * (lo + hi);
        }
        for _ in 0..200 {
            let (g, dg) = self.at(t, k);
            let g = g - c;
            if g == 0.0 {
                return t;
            }
            if (g > 0.0) == positive_at_lo {
                lo = t;
            } else {
                hi = t;
            }
            let mut next = t - g / dg;
            if !(next > lo && next < hi) {
                next = 0.5 * (lo + hi);
            }
            let close = (next - t).abs() <= 2.0 * f64::EPSILON * t.abs()
                || hi - lo <= 4.0 * f64::EPSILON * hi.abs();
            t = next;
            if close {
                break;
            }
        }
        t
    }

    /// The first t ≥ t_zero at which dir·(f − c) ≥ 0 (+∞ when it never is); `None` past the
    /// budget. Intervals are visited in time order; one that cannot reach c is dropped.
    fn first_reach(&mut self, c: f64, dir: f64) -> Option<f64> {
        let zero = self.cuts[0];
        if dir * (self.f[zero][0] - c) >= 0.0 {
            return Some(self.t[zero]);
        }
        let mut stack = self.pieces(zero);
        stack.reverse();
        while let Some((a, b)) = stack.pop() {
            let (lo, hi) = self.range(a, b, 0);
            if dir * ((if dir > 0.0 { hi } else { lo }) - c) < 0.0 {
                continue;
            }
            if b != INF {
                let reached = dir * (self.f[b][0] - c) >= 0.0;
                if self.monotone(a, b) {
                    if reached {
                        return Some(self.solve(0, c, a, b));
                    }
                    continue;
                }
                if self.tiny(a, b) {
                    if reached {
                        return Some(self.t[b]);
                    }
                    continue;
                }
            }
            let m = self.split(a, b)?;
            stack.push((m, b));
            stack.push((a, m));
        }
        Some(f64::INFINITY)
    }

    /// The last t at which |f| = `limit` (0 when |f| stays below it); `None` past the
    /// budget. Intervals are visited from the right; one where |f| < limit is dropped.
    fn last_exit(&mut self, limit: f64) -> Option<f64> {
        let mut stack = self.pieces(self.cuts[0]);
        while let Some((a, b)) = stack.pop() {
            let (lo, hi) = self.range(a, b, 0);
            if hi < limit && lo > -limit {
                continue;
            }
            if b != INF {
                let (fa, fb) = (self.f[a][0], self.f[b][0]);
                if fb.abs() >= limit {
                    // Everything to the right is inside the band: the exit is at t_b.
                    return Some(self.t[b]);
                }
                if self.monotone(a, b) {
                    if fa.abs() >= limit {
                        return Some(self.solve(0, limit * fa.signum(), a, b));
                    }
                    continue;
                }
                if self.tiny(a, b) {
                    if fa.abs() >= limit {
                        return Some(self.t[a]);
                    }
                    continue;
                }
            }
            let m = self.split(a, b)?;
            stack.push((a, m));
            stack.push((m, b));
        }
        Some(0.0)
    }

    /// The supremum of s·f over [t_from, ∞), the limit 0 included (its time +∞), with the
    /// time it is reached; `None` past the budget. Intervals whose bound cannot beat the best
    /// value found by more than `eps` are dropped.
    fn sup(&mut self, s: f64, from: usize, eps: f64) -> Option<(f64, f64)> {
        let mut best = (s * self.f[from][0], self.t[from]);
        if best.0 < 0.0 {
            best = (0.0, f64::INFINITY);
        }
        let mut stack = self.pieces(from);
        for &(_, b) in &stack {
            if b != INF {
                consider(&mut best, s * self.f[b][0], self.t[b]);
            }
        }
        stack.reverse();
        while let Some((a, b)) = stack.pop() {
            let (lo, hi) = self.range(a, b, 0);
            if (if s > 0.0 { hi } else { -lo }) <= best.0 + eps {
                continue;
            }
            if b != INF {
                if self.monotone(a, b) || self.tiny(a, b) {
                    continue;
                }
                let (da, db) = (s * self.f[a][1], s * self.f[b][1]);
                if da > 0.0 && db < 0.0 {
                    let (clo, chi) = self.range(a, b, 2);
                    if (if s > 0.0 { chi } else { -clo }) < 0.0 {
                        let t = self.solve(1, 0.0, a, b);
                        consider(&mut best, s * self.at(t, 0).0, t);
                        continue;
                    }
                }
            }
            let m = self.split(a, b)?;
            consider(&mut best, s * self.f[m][0], self.t[m]);
            stack.push((m, b));
            stack.push((a, m));
        }
        Some(best)
    }
}

/// Keep (v, t) if it beats the best so far.
fn consider(best: &mut (f64, f64), v: f64, t: f64) {
    if v > best.0 {
        *best = (v, t);
    }
}

/// Two Newton steps on `den` from the eigenvalue `p`, each kept only if it shrinks |den(p)|.
fn polish(den: &Poly, dd: &Poly, mut p: C64) -> C64 {
    let mut value = den.eval_complex(p).norm();
    for _ in 0..2 {
        let q = p - den.eval_complex(p) / dd.eval_complex(p);
        let vq = den.eval_complex(q).norm();
        if vq.is_nan() || vq >= value {
            break;
        }
        (p, value) = (q, vq);
    }
    p
}

/// What a search found of one interval: where it was halved, and the bounds of f, f', f''.
#[derive(Debug, Clone, Copy, Default)]
struct Node {
    mid: Option<usize>,
    bounds: [Option<(f64, f64)>; 3],
}

/// A multiply–rotate hash for the small integer pairs of [`ModalForm::split`]'s cache (the
/// standard SipHash costs more than the lookups it serves; no input here is adversarial).
#[derive(Debug, Clone, Copy, Default)]
struct PairHasher(u64);

impl Hasher for PairHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}
