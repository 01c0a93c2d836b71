//! The continuous-time response between two samples, for refining crossings and extrema
//! off the grid.
//!
//! With a constant input u on [t_k, t_k + h], x(t_k + τ) = x_k + Σ_{j≥1} τ^j/j!·A^{j−1}·z,
//! z = A·x_k + B·u, so y(t_k + τ) is a power series in τ with coefficients C·A^{j−1}·z/j!. It
//! converges quickly where τ·‖A‖ is small; longer intervals are cut into pieces of
//! ‖A‖·length ≤ 1/2, their start states propagated exactly with e^{A·L}.

use super::ss::StateSpace;
use crate::error::{Error, Param, Result};

/// Taylor terms kept at most. Pieces are cut so that ‖A‖·length ≤ 4, where the series has
/// converged to rounding after about 40 terms and its cancellation costs at most e⁴·ε.
const MAX_TERMS: usize = 60;

/// The longest piece, in units of 1/‖A‖.
const PIECE_NORM: f64 = 4.0;

/// The output of one system over one sampling interval, as a few power series.
#[derive(Debug, Clone)]
pub struct Interval {
    /// (start offset, length, range in `coef` of the coefficients y_0, y_1/1!, y_2/2!, … of
    /// the piece). One flat coefficient buffer: a stiff interval holds up to 1e5 pieces.
    pieces: Vec<(f64, f64, std::ops::Range<usize>)>,
    coef: Vec<f64>,
}

/// The parts of a system one output's series needs, laid out once for many intervals.
#[derive(Debug, Clone)]
pub struct Model {
    n: usize,
    /// A, row-major.
    a: Vec<f64>,
    /// B, row-major (n × m).
    b: Vec<f64>,
    m: usize,
    /// Row `out` of C.
    c: Vec<f64>,
    /// Row `out` of D.
    d: Vec<f64>,
    norm_a: f64,
}

impl Model {
    /// The model of output row `out` of `sys`; refuses an output the system does not have.
    pub fn new(sys: &StateSpace, out: usize) -> Result<Model> {
        sys.check_output(out)?;
        Ok(Model::new_unchecked(sys, out))
    }

    /// [`Model::new`] for an `out` the caller has checked.
    pub(crate) fn new_unchecked(sys: &StateSpace, out: usize) -> Model {
        let (n, m) = (sys.states(), sys.inputs());
        let mut a = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                a.push(sys.a()[(i, j)]);
            }
        }
        let mut b = Vec::with_capacity(n * m);
        for i in 0..n {
            for j in 0..m {
                b.push(sys.b()[(i, j)]);
            }
        }
        let norm_a = a
            .chunks_exact(n.max(1))
            .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        Model {
            n,
            a,
            b,
            m,
            c: (0..n).map(|j| sys.c()[(out, j)]).collect(),
            d: (0..m).map(|j| sys.d()[(out, j)]).collect(),
            norm_a,
        }
    }

    /// ‖A‖∞, the row-sum norm: the series converges to rounding for ‖A‖·length ≤ 4.
    pub fn norm(&self) -> f64 {
        self.norm_a
    }

    /// The interval [t_k, t_k + h] from state `x` with constant input `u`; refuses an `x`
    /// or `u` whose length is not the system's number of states or inputs.
    pub fn interval(&self, x: &[f64], u: &[f64], h: f64) -> Result<Interval> {
        for (name, len, want) in [
            (Param::State, x.len(), self.n),
            (Param::Inputs, u.len(), self.m),
        ] {
            if len != want {
                return Err(Error::invalid(
                    name,
                    format!("{len} value(s)"),
                    format!("the system has {want}"),
                ));
            }
        }
        Ok(self.interval_unchecked(x, u, h))
    }

    /// [`Model::interval`] for an `x` and `u` of the right lengths.
    pub(crate) fn interval_unchecked(&self, x: &[f64], u: &[f64], h: f64) -> Interval {
        let n = self.n;
        let count = ((self.norm_a * h / PIECE_NORM).ceil() as usize).clamp(1, 100_000);
        let len = h / count as f64;
        let dot = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(a, b)| a * b).sum::<f64>();
        let bu: Vec<f64> = if self.m == 0 {
            vec![0.0; n]
        } else {
            self.b.chunks_exact(self.m).map(|row| dot(row, u)).collect()
        };
        let du = dot(&self.d, u);
        let matvec = |v: &[f64], out: &mut [f64]| {
            for (o, row) in out.iter_mut().zip(self.a.chunks_exact(n)) {
                *o = dot(row, v);
            }
        };
        let mut xs = x.to_vec();
        let mut v = vec![0.0; n];
        let mut w = vec![0.0; n];
        let mut pieces = Vec::with_capacity(count);
        let mut coef: Vec<f64> = Vec::with_capacity(count.min(1024) * 24);
        let mut next_x = vec![0.0; n];
        for p in 0..count {
            // v_j = A^{j−1}·(A·x + B·u); the state series x(τ) = x + Σ τ^j/j!·v_j is summed
            // alongside when another piece follows.
            let first = coef.len();
            coef.push(dot(&self.c, &xs) + du);
            matvec(&xs, &mut v);
            for (vi, bi) in v.iter_mut().zip(&bu) {
                *vi += bi;
            }
            let mut term = 1.0; // len^j / j!
            let mut inv_fact = 1.0; // 1 / j!
            if count > 1 {
                next_x.copy_from_slice(&xs);
            }
            let x_scale = xs.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let scale = coef[first].abs().max(x_scale).max(f64::MIN_POSITIVE);
            for j in 1..=MAX_TERMS {
                term *= len / j as f64;
                inv_fact /= j as f64;
                coef.push(dot(&self.c, &v) * inv_fact);
                if count > 1 {
                    for (xi, vi) in next_x.iter_mut().zip(&v) {
                        *xi += term * vi;
                    }
                }
                let size = v.iter().fold(0.0_f64, |m, x| m.max(x.abs())) * term;
                if j > 3 && size <= 1e-17 * scale {
                    break;
                }
                matvec(&v, &mut w);
                std::mem::swap(&mut v, &mut w);
            }
            pieces.push((p as f64 * len, len, first..coef.len()));
            if count > 1 {
                std::mem::swap(&mut xs, &mut next_x);
            }
        }
        Interval { pieces, coef }
    }
}

impl Interval {
    /// The interval [t_k, t_k + h] starting from state `x` with constant input `u`, for output
    /// row `out` of `sys` (a one-off [`Model`]).
    pub fn new(sys: &StateSpace, out: usize, x: &[f64], u: &[f64], h: f64) -> Result<Interval> {
        Model::new(sys, out)?.interval(x, u, h)
    }

    fn piece(&self, tau: f64) -> (&[f64], f64) {
        // The pieces are in increasing order of their start: a binary search, since a stiff
        // interval holds many pieces and root finders evaluate it many times (a linear scan
        // made `tune` with a 2e5 rad/s mode take minutes).
        let i = self
            .pieces
            .partition_point(|(s, _, _)| *s <= tau)
            .saturating_sub(1);
        let (s, _, c) = &self.pieces[i];
        (&self.coef[c.clone()], tau - s)
    }

    /// y(t_k + τ).
    pub fn value(&self, tau: f64) -> f64 {
        let (c, t) = self.piece(tau);
        c.iter().rev().fold(0.0, |acc, a| acc * t + a)
    }

    /// dy/dt at t_k + τ.
    pub fn slope(&self, tau: f64) -> f64 {
        let (c, t) = self.piece(tau);
        c.iter()
            .enumerate()
            .skip(1)
            .rev()
            .fold(0.0, |acc, (j, a)| acc * t + j as f64 * a)
    }

    /// d²y/dt² at t_k + τ.
    pub fn curvature(&self, tau: f64) -> f64 {
        let (c, t) = self.piece(tau);
        c.iter()
            .enumerate()
            .skip(2)
            .rev()
            .fold(0.0, |acc, (j, a)| acc * t + (j * (j - 1)) as f64 * a)
    }

    /// A root of `f` (with derivative `df`) in [a, b], given a sign change there: Newton steps
    /// kept inside a shrinking bracket, bisection when a step leaves it.
    pub fn newton_root(
        &self,
        f: impl Fn(&Interval, f64) -> f64,
        df: impl Fn(&Interval, f64) -> f64,
        mut a: f64,
        mut b: f64,
    ) -> f64 {
        let fa = f(self, a);
        if fa == 0.0 {
            return a;
        }
        let tol = 1e-15 * a.abs().max(b.abs()).max(b - a);
        let mut x = 0.5 * (a + b);
        for _ in 0..100 {
            let fx = f(self, x);
            if fx == 0.0 {
                return x;
            }
            if (fx > 0.0) == (fa > 0.0) {
                a = x;
            } else {
                b = x;
            }
            let d = df(self, x);
            let mut next = x - fx / d;
            if !next.is_finite() || next <= a || next >= b {
                next = 0.5 * (a + b);
            }
            if (next - x).abs() <= tol || b - a <= tol {
                return next;
            }
            x = next;
        }
        x
    }

    /// Breakpoints of the pieces (interior extrema are searched piece by piece).
    pub fn piece_bounds(&self) -> Vec<(f64, f64)> {
        self.pieces.iter().map(|(s, l, _)| (*s, s + l)).collect()
    }
}

/// A root of f in [a, b] given f(a)·f(b) ≤ 0, by the Illinois variant of regula falsi with
/// bisection safeguards, to |b − a| ≤ 1e-15·max(|a|, |b|, scale).
pub fn bracketed_root(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, scale: f64) -> f64 {
    let (mut fa, mut fb) = (f(a), f(b));
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut side = 0i8;
    let tol = 1e-15 * a.abs().max(b.abs()).max(scale);
    let mut last = f64::NAN;
    for _ in 0..200 {
        if (b - a).abs() <= tol {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        if !c.is_finite() || c <= a.min(b) || c >= a.max(b) {
            c = 0.5 * (a + b);
        }
        // Converged when the estimate stops moving (one side of the bracket may stay put).
        if (c - last).abs() <= tol {
            return c;
        }
        last = c;
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}
