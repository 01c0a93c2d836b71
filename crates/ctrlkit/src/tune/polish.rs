//! The polish of an infeasible target's answer: from the admissible design the searches
//! found nearest the target's window (every limit met but the window), the nearest one a
//! local search over the controller's gains reaches.
//!
//! Why: the searches try a few fixed shapes (ω_i = Ki/Kp, T_d = Kd/Kp) scaled to each
//! settling time the scan visits, so the nearest design they find depends on which settling
//! times those are. On a plant with damping 1e7 N·s/m the fastest PI design "found" was
//! 1030 s from a 2-s target and 835 s from a 300-s one, while the form reaches 754 s.
//!
//! The method is nested, because the limit that binds is usually a boundary in |Kp| (a
//! margin or the overshoot caps it) and a search moving the gains one at a time stalls on
//! it: for each shape, the best |Kp| ([`best_gain`]: up from the last best until the design
//! stops settling nearer or breaks a limit, that boundary bisected); over the shapes, a
//! compass search in log ω_i and log T_d (those of the form; T_f = T_d/10 kept) — each round
//! tries every direction of {−1, 0, 1}ⁿ by a factor and takes the first that settles nearer,
//! and a round without one halves the factor (in log), from 2 down to [`LAST_FACTOR`]. All
//! within an evaluation budget; deterministic.

use super::{Evaluation, Evaluator, admissible_settling, shaped, window_distance};
use crate::control::Form;
use crate::error::Result;

/// The compass search's last factor on a shape ratio.
const LAST_FACTOR: f64 = 1.01;

/// The factor |Kp| is raised by while the design settles nearer.
const GAIN_STEP: f64 = 1.25;

/// Bisections of a |Kp| boundary: 1.25^(2⁻¹²), a relative precision of 5e-5.
const GAIN_BISECTIONS: usize = 12;

/// What the polish works with: the evaluator (a search one, against the original target),
/// the form, the sign of the gains, the target's settling time and the evaluations it may
/// spend.
pub(super) struct Polish<'e, 'a> {
    pub ev: &'e Evaluator<'a>,
    pub form: Form,
    pub sign: f64,
    pub goal: f64,
    pub budget: usize,
}

/// A design with its distance from the target's window ([`window_distance`]).
#[derive(Clone)]
struct Point {
    distance: f64,
    gain: f64,
    e: Evaluation,
}

impl Polish<'_, '_> {
    /// The admissible design nearest the window that the polish reaches from `d` (admissible);
    /// `d` itself when none is nearer.
    pub fn run(&self, d: &Evaluation) -> Result<Evaluation> {
        let Some(distance) = self.distance(d) else {
            return Ok(d.clone());
        };
        let p = d.pid;
        let (has_i, has_d) = (self.form.has_integral(), self.form.has_derivative());
        let ratio = |g: f64, on: bool| if on && g != 0.0 { (g / p.kp).ln() } else { 0.0 };
        let mut shape = [ratio(p.ki, has_i), ratio(p.kd, has_d)];
        let start = Point {
            distance,
            gain: p.kp.abs(),
            e: d.clone(),
        };
        let mut best = self.best_gain(shape, start.clone())?.unwrap_or(start);
        let on = [has_i, has_d];
        let dirs: Vec<[f64; 2]> = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
            .into_iter()
            .chain([[1.0, 1.0], [-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0]])
            .filter(|d| (0..2).all(|k| on[k] || d[k] == 0.0))
            .collect();
        let mut step = 2f64.ln();
        while !dirs.is_empty() && step >= LAST_FACTOR.ln() && !self.done(&best) {
            let mut moved = false;
            for d in &dirs {
                if self.spent() {
                    break;
                }
                let s = [shape[0] + d[0] * step, shape[1] + d[1] * step];
                let Some(e) = self.at(s, best.gain)? else {
                    continue;
                };
                if let Some(q) = self.best_gain(s, e)?
                    && q.distance < best.distance
                {
                    (shape, best, moved) = (s, q, true);
                    break;
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        Ok(best.e)
    }

    /// The best |Kp| of shape `s` from the design `p` of that shape: raised by [`GAIN_STEP`]
    /// while the design settles nearer with every limit met; where a raise breaks a limit,
    /// the boundary bisected. Started from an inadmissible design, |Kp| is lowered until one
    /// is admissible. `None` when none is.
    fn best_gain(&self, s: [f64; 2], p: Point) -> Result<Option<Point>> {
        let mut best = p;
        let mut lo = best.gain;
        let mut hi = None;
        if !best.distance.is_finite() {
            // Lower |Kp| until admissible.
            let mut k = best.gain;
            let mut found = None;
            for _ in 0..8 {
                if self.spent() {
                    return Ok(None);
                }
                k /= GAIN_STEP;
                if let Some(q) = self.at(s, k)?
                    && q.distance.is_finite()
                {
                    found = Some(q);
                    break;
                }
            }
            let Some(q) = found else { return Ok(None) };
            (hi, lo, best) = (Some(k * GAIN_STEP), k, q);
        } else {
            for _ in 0..40 {
                if self.spent() || self.done(&best) {
                    return Ok(Some(best));
                }
                let k = lo * GAIN_STEP;
                let Some(q) = self.at(s, k)? else {
                    return Ok(Some(best));
                };
                if !q.distance.is_finite() {
                    hi = Some(k);
                    break;
                }
                if q.distance >= best.distance {
                    // Settles no nearer while admissible: the best gain lies round lo.
                    return self
                        .golden(s, (lo / GAIN_STEP, lo * GAIN_STEP), best)
                        .map(Some);
                }
                (lo, best) = (k, q);
            }
        }
        if let Some(mut hi) = hi {
            for _ in 0..GAIN_BISECTIONS {
                if self.spent() || self.done(&best) {
                    break;
                }
                let k = (lo * hi).sqrt();
                let Some(q) = self.at(s, k)? else { break };
                if q.distance.is_finite() {
                    lo = k;
                    if q.distance < best.distance {
                        best = q;
                    }
                } else {
                    hi = k;
                }
            }
        }
        Ok(Some(best))
    }

    /// A golden-ratio search of |Kp| (in log) over `(a, b)` for the design of shape `s`
    /// settling nearest (inadmissible designs count as infinitely far), from `best`.
    fn golden(&self, s: [f64; 2], (a, b): (f64, f64), mut best: Point) -> Result<Point> {
        let r = (5f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (a.ln(), b.ln());
        for _ in 0..GAIN_BISECTIONS {
            let (x1, x2) = (b - r * (b - a), a + r * (b - a));
            let (Some(p1), Some(p2)) = (self.at(s, x1.exp())?, self.at(s, x2.exp())?) else {
                break;
            };
            if p1.distance <= p2.distance {
                b = x2;
            } else {
                a = x1;
            }
            for q in [p1, p2] {
                if q.distance < best.distance {
                    best = q;
                }
            }
            if self.done(&best) {
                break;
            }
        }
        Ok(best)
    }

    /// The design of shape `s` (log ω_i, log T_d) and gain |Kp| = `k`, with its distance
    /// (infinite when not admissible); `None` when the budget is spent.
    fn at(&self, s: [f64; 2], k: f64) -> Result<Option<Point>> {
        if self.spent() {
            return Ok(None);
        }
        let on = |v: f64, o: bool| if o { v.exp() } else { 0.0 };
        let pid = shaped(
            self.sign * k,
            on(s[0], self.form.has_integral()),
            on(s[1], self.form.has_derivative()),
        );
        let e = self.ev.evaluate(&pid)?;
        Ok(Some(Point {
            distance: self.distance(&e).unwrap_or(f64::INFINITY),
            gain: k,
            e,
        }))
    }

    /// The distance of an admissible design from the window; `None` when not admissible.
    fn distance(&self, e: &Evaluation) -> Option<f64> {
        admissible_settling(e).map(|ts| window_distance(ts, self.goal))
    }

    /// Inside the window: nothing nearer to find.
    fn done(&self, p: &Point) -> bool {
        p.distance == 0.0
    }

    /// The evaluation budget is spent.
    fn spent(&self) -> bool {
        self.ev.evaluations() >= self.budget || self.ev.work() >= super::WORK_BUDGET
    }
}
