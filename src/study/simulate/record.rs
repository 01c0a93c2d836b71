//! The nonlinear run folded as the solver computes it: what `simulate` writes — the trace on
//! the output grid and, for a step, the step metrics — taken from each output point (every
//! accepted step and event, [`ctrlkit::ode::Observer`]) and then dropped.
//!
//! Memory bound: a run keeps the [`GRID_POINTS`](super::GRID_POINTS) samples of y, u, P1 and
//! P2 on its grid (the times are the grid's), the last two points and the points at the
//! current instant (an event's before and after its reset), whatever its number of solver
//! steps; the step budget [`crate::pneumatic::closed_loop::MAX_STEPS`] bounds the time, not
//! the memory. The folds are those of the whole-trajectory definitions in the module docs of
//! [`super`], in the same order, so the numbers are the same as from stored steps.

use ctrlkit::ode::{EventRecord, Observer};

use super::{hermite, hermite_slope};
use crate::pneumatic::closed_loop::{ClosedLoop, Measured, P1, P2};

/// One output point of the joined run: time from the run's start (s), the output's change
/// from rest y (m or N), its rate v, the limited voltage u (V), the pressures (Pa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Point {
    pub t: f64,
    pub y: f64,
    pub v: f64,
    pub u: f64,
    pub p1: f64,
    pub p2: f64,
}

/// The grid samples of a run: y by the cubic Hermite interpolant of (y, v), u, P1 and P2
/// linearly, each grid time on the first output interval of positive length that ends at or
/// after it (the last interval past the end).
#[derive(Debug, Clone)]
pub(super) struct Samples {
    grid: Vec<f64>,
    /// y (m or N), u (V), P1 and P2 (Pa) at the grid times sampled so far (all of them
    /// once the run is finished).
    pub y: Vec<f64>,
    pub u: Vec<f64>,
    pub p1: Vec<f64>,
    pub p2: Vec<f64>,
}

impl Samples {
    fn new(grid: Vec<f64>) -> Samples {
        let n = grid.len();
        Samples {
            grid,
            y: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            p1: Vec::with_capacity(n),
            p2: Vec::with_capacity(n),
        }
    }

    /// The grid times not yet sampled up to b's time, sampled on [a, b] (of positive length:
    /// the first such interval that ends at or after them).
    fn interval(&mut self, a: &Point, b: &Point) {
        while let Some(&t) = self.grid.get(self.y.len()) {
            if t > b.t {
                break;
            }
            self.sample(a, b, t);
        }
    }

    fn sample(&mut self, a: &Point, b: &Point, t: f64) {
        if b.t <= a.t {
            self.y.push(b.y);
            self.u.push(b.u);
            self.p1.push(b.p1);
            self.p2.push(b.p2);
            return;
        }
        self.y.push(hermite(a.t, b.t, (a.y, b.y), (a.v, b.v), t));
        let s = ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0);
        let lin = |x: f64, y: f64| x + s * (y - x);
        self.u.push(lin(a.u, b.u));
        self.p1.push(lin(a.p1, b.p1));
        self.p2.push(lin(a.p2, b.p2));
    }

    /// The grid times past the last point, on the last interval [a, b].
    fn finish(&mut self, a: &Point, b: &Point) {
        while let Some(&t) = self.grid.get(self.y.len()) {
            self.sample(a, b, t);
        }
    }
}

/// The lowest and highest y of the interpolant over the points folded in: (y, t) each. Inside
/// an interval where v changes sign the interpolant's slope is solved for its root.
#[derive(Debug, Clone, Copy)]
pub(super) struct Extremes {
    pub lo: (f64, f64),
    pub hi: (f64, f64),
}

impl Extremes {
    fn from(p: &Point) -> Extremes {
        let mut e = Extremes {
            lo: (f64::INFINITY, 0.0),
            hi: (f64::NEG_INFINITY, 0.0),
        };
        e.see(p.y, p.t);
        e
    }

    fn see(&mut self, y: f64, t: f64) {
        if y < self.lo.0 {
            self.lo = (y, t);
        }
        if y > self.hi.0 {
            self.hi = (y, t);
        }
    }

    /// The interval [a, b], then the point b.
    fn next(&mut self, a: &Point, b: &Point) {
        if b.t > a.t && a.v * b.v < 0.0 {
            let (yy, vv) = ((a.y, b.y), (a.v, b.v));
            let (mut lo, mut hi) = (a.t, b.t);
            let sa = vv.0.signum();
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if hermite_slope(a.t, b.t, yy, vv, m).signum() == sa {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let tm = 0.5 * (lo + hi);
            self.see(hermite(a.t, b.t, yy, vv, tm), tm);
        }
        self.see(b.y, b.t);
    }
}

/// The metrics of a step of height `a` folded over the run: the first times the interpolant
/// reaches 10 % and 90 % of it, the extremes over the whole run and from the output interval
/// where 90 % is reached.
#[derive(Debug, Clone)]
pub(super) struct StepFold {
    a: f64,
    pub t10: Option<f64>,
    pub t90: Option<f64>,
    pub all: Option<Extremes>,
    pub after: Option<Extremes>,
}

impl StepFold {
    /// An empty fold of a step of height `a`.
    pub fn new(a: f64) -> StepFold {
        StepFold {
            a,
            t10: None,
            t90: None,
            all: None,
            after: None,
        }
    }

    /// The point `p` after `prev` (`None` for the first point); `instant` holds the last
    /// point before p's time and the points at it, p last.
    fn next(&mut self, prev: Option<&Point>, p: &Point, instant: &[Point]) {
        let Some(q) = prev else {
            self.all = Some(Extremes::from(p));
            return;
        };
        if let Some(e) = &mut self.all {
            e.next(q, p);
        }
        if let Some(e) = &mut self.after {
            e.next(q, p);
        }
        if self.t10.is_none() {
            self.t10 = self.crossing(q, p, 0.1);
        }
        if self.t90.is_none() {
            self.t90 = self.crossing(q, p, 0.9);
            if let Some(t90) = self.t90 {
                // From the last point before t90 (the start of its interval).
                let k = instant.iter().rposition(|s| s.t < t90).unwrap_or(0);
                let mut e = Extremes::from(&instant[k]);
                for w in instant[k..].windows(2) {
                    e.next(&w[0], &w[1]);
                }
                self.after = Some(e);
            }
        }
    }

    /// The step height a.
    pub fn a(&self) -> f64 {
        self.a
    }

    /// The time in [q, p] where y/a first reaches `level`, if p reaches it: bisection on the
    /// interpolant.
    fn crossing(&self, q: &Point, p: &Point, level: f64) -> Option<f64> {
        let a = self.a;
        if p.y / a < level {
            return None;
        }
        if p.t <= q.t {
            return Some(p.t);
        }
        let f = |t: f64| hermite(q.t, p.t, (q.y, p.y), (q.v, p.v), t) / a - level;
        let (mut lo, mut hi) = (q.t, p.t);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if f(m) >= 0.0 {
                hi = m;
            } else {
                lo = m;
            }
        }
        Some(hi)
    }
}

/// A nonlinear run, piece by piece, folded as it is integrated (module docs).
#[derive(Debug, Clone)]
pub(super) struct Record {
    /// The current piece's start in the run, s.
    start: f64,
    /// The output at rest, subtracted from the measured output.
    offset: f64,
    /// Whether the next point repeats the previous piece's last (a piece after the first).
    skip: bool,
    /// The last point before the current instant and the points at it (the current last).
    instant: Vec<Point>,
    /// The grid samples.
    pub samples: Samples,
    /// The step's metrics (a step setpoint).
    pub step: Option<StepFold>,
    /// The largest |u|, V.
    pub peak_voltage: f64,
    /// Output points folded in.
    pub points: usize,
}

impl Record {
    /// A record on the output grid `grid` (ascending, from 0), with the metrics of a step of
    /// `step` if given; `offset` is the output at rest.
    pub fn new(grid: Vec<f64>, step: Option<f64>, offset: f64) -> Record {
        Record {
            start: 0.0,
            offset,
            skip: false,
            instant: Vec::with_capacity(4),
            samples: Samples::new(grid),
            step: step.map(StepFold::new),
            peak_voltage: 0.0,
            points: 0,
        }
    }

    /// The next piece starts at `start` (s into the run).
    pub fn piece(&mut self, start: f64) {
        self.start = start;
        self.skip = self.points > 0;
    }

    /// Folds the point `p` of the joined run in.
    pub fn push(&mut self, p: Point) {
        let prev = self.instant.last().copied();
        match prev {
            Some(q) if p.t > q.t => {
                self.instant.clear();
                self.instant.push(q);
            }
            _ => {}
        }
        self.instant.push(p);
        if let Some(q) = &prev
            && p.t > q.t
        {
            self.samples.interval(q, &p);
        }
        if let Some(s) = &mut self.step {
            s.next(prev.as_ref(), &p, &self.instant);
        }
        self.peak_voltage = self.peak_voltage.max(p.u.abs());
        self.points += 1;
    }

    /// Samples the grid times past the last point (on the last interval).
    pub fn finish(&mut self) {
        if let [.., a, b] = self.instant[..] {
            self.samples.finish(&a, &b);
        }
    }

    /// Output points the record holds now (bounded: module docs).
    #[cfg(test)]
    pub fn held_points(&self) -> usize {
        self.instant.len()
    }
}

impl<M: Measured> Observer<ClosedLoop<M>> for Record {
    fn point(&mut self, sys: &ClosedLoop<M>, t: f64, x: &[f64]) {
        if std::mem::take(&mut self.skip) {
            return;
        }
        self.push(Point {
            t: t + self.start,
            y: sys.measured.output(x) - self.offset,
            v: sys.output_rate(t, x),
            u: sys.voltage(t, x).1,
            p1: x[P1],
            p2: x[P2],
        });
    }

    fn event(&mut self, _sys: &ClosedLoop<M>, _record: EventRecord) {}
}
