//! PID tuning to a settling-time target under overshoot and robustness
//! limits.
//!
//! The method: the controller's shape is fixed by two ratios — the integral corner
//! ω_i = Ki/Kp and the derivative time T_d = Kd/Kp (filter T_f = T_d/10) — taken from a small
//! fixed set scaled to the target T; for each shape the proportional gain is found by
//! bisection (in log Kp) on the *exact* settling time of the closed loop, aiming at 0.995·T
//! (the slow end of the window [0.9·T, T], where the margins are largest) and, if that finds
//! nothing inside the window, at 0.95·T. Every candidate is checked on the exact
//! step metrics over [0, ∞) — the certified modal form of the closed loop, or the same
//! metrics' own grid where that form declines, so no metric is cut off by a horizon and each
//! is the one `step` reports for the loop — and the exact margins (`freq`);
//! among those that meet every limit the one with the largest phase margin wins. A plant of
//! negative gain is tuned with negative gains. When none meets the target, the settling time
//! is scanned away from T for the nearest one a design of the form meets with every other
//! limit; that design is returned with the limit that stops it ([`Infeasibility`]); if there
//! is none, the candidate of smallest summed relative violation. Everything is deterministic.
//!
//! Why not a coarse grid in Kp: the plant's air-spring resonance is barely damped, so the gain
//! margin of a P loop is K_crit/K and at a 2 s target the 6 dB limit leaves a window of a few
//! per cent in Kp; bisection on the exact settling time lands inside it.

use crate::control::{Form, Pid};
use crate::error::{Error, Param, Result, rounded};
use crate::freq::{Margins, margins};
use crate::sim::Modes;
use crate::sim::signal::Signal;
use crate::sim::simulate::{Grid, simulate};
use crate::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use crate::sim::stepinfo::{
    METRIC_BUDGET, NotSettled, StepInfo, StepWorkspace, step_metrics_modal, step_metrics_on_grid,
};
use crate::tf::Tf;

mod polish;

/// What the engineer asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Settling time T, s: the result must settle in [0.9·T, T].
    pub settling_time: f64,
    /// Largest overshoot, %.
    pub overshoot: f64,
    /// Smallest phase margin, degrees.
    pub phase_margin: f64,
    /// Smallest gain margin, dB.
    pub gain_margin_db: f64,
    /// Settling band (fraction).
    pub band: f64,
}

impl Default for Target {
    fn default() -> Self {
        Target {
            settling_time: 2.0,
            overshoot: 2.0,
            phase_margin: 45.0,
            gain_margin_db: 6.0,
            band: 0.02,
        }
    }
}

/// The shortest target settling time accepted, s.
pub const MIN_TARGET_SETTLE: f64 = 1e-9;

/// The longest target settling time accepted, s.
pub const MAX_TARGET_SETTLE: f64 = 1e9;

impl Target {
    /// Check the target.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |name: Param, v: f64, accepted: &str| Error::invalid(name, format!("{v}"), accepted);
        if !(self.settling_time.is_finite() && self.settling_time > 0.0) {
            return Err(bad(
                Param::TargetSettle,
                self.settling_time,
                "must be a finite duration > 0",
            ));
        }
        if !(self.overshoot.is_finite() && (0.0..100.0).contains(&self.overshoot)) {
            return Err(bad(
                Param::Overshoot,
                self.overshoot,
                "must be in [0, 100) %",
            ));
        }
        if !(self.phase_margin.is_finite() && (0.0..180.0).contains(&self.phase_margin)) {
            return Err(bad(
                Param::PhaseMargin,
                self.phase_margin,
                "must be in [0, 180) degrees",
            ));
        }
        if !(self.gain_margin_db.is_finite() && self.gain_margin_db >= 0.0) {
            return Err(bad(
                Param::GainMargin,
                self.gain_margin_db,
                "must be a finite number >= 0 dB",
            ));
        }
        if !(self.band.is_finite() && self.band >= crate::sim::MIN_BAND && self.band < 0.5) {
            return Err(bad(Param::SettleBand, self.band, "must be in [1e-12, 0.5)"));
        }
        Ok(())
    }
}

/// A limit of the [`Target`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limit {
    /// The closed loop is unstable.
    Stability,
    /// Settling slower than T.
    TooSlow,
    /// Settling faster than 0.9·T.
    TooFast,
    /// Overshoot above the limit.
    Overshoot,
    /// Phase margin below the limit.
    PhaseMargin,
    /// Gain margin below the limit.
    GainMargin,
}

impl Limit {
    /// Lower-case name, as printed and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Limit::Stability => "stability",
            Limit::TooSlow => "settling time above the target",
            Limit::TooFast => "settling time below 0.9 x target",
            Limit::Overshoot => "overshoot",
            Limit::PhaseMargin => "phase margin",
            Limit::GainMargin => "gain margin",
        }
    }
}

/// Why the tuner stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// A design meets every limit.
    Met,
    /// No design of this form meets every limit; the closest one is returned and `binding` is
    /// the limit it misses most.
    Infeasible {
        /// The limit the closest design misses most.
        binding: Limit,
    },
    /// The evaluation budget ([`MAX_EVALUATIONS`]) ran out before the search ended; the best
    /// design so far is returned.
    IterationLimit,
}

/// Designs the tuner evaluates at most for one plant, all its searches together: the search
/// at the target, the scan of the settling time of an infeasible one, the exact
/// re-evaluations and the search for the limit that binds.
pub const MAX_EVALUATIONS: usize = 5000;

/// Work ([`Tuned::work`]) after which the searches stop starting new evaluations. One
/// evaluation during a search costs at most [`SEARCH_GRID_POINTS`] grid points, so the
/// searches stay within this plus one evaluation; the exact re-evaluations (at most 25) add
/// at most [`METRIC_BUDGET`] points each.
pub const WORK_BUDGET: usize = 20_000_000;

/// Evaluations kept back from the searches for the exact re-evaluations (at most three) and
/// the search for the limit that binds ([`cause_at`]: at most 22).
const RESERVED: usize = 25;

impl StopReason {
    /// As printed and in JSON: the `Display` text.
    pub fn describe(self) -> String {
        self.to_string()
    }
}

/// `met`, `infeasible: <limit>`, `iteration limit (5000 designs or 2e7 work units)`.
impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::Met => f.write_str("met"),
            StopReason::Infeasible { binding } => write!(f, "infeasible: {}", binding.name()),
            StopReason::IterationLimit => write!(
                f,
                "iteration limit ({MAX_EVALUATIONS} designs or {WORK_BUDGET:.0e} work units)"
            ),
        }
    }
}

/// One controller evaluated on the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The controller.
    pub pid: Pid,
    /// Step metrics of the closed loop y/r.
    pub step: StepInfo,
    /// Margins of the open loop C·G.
    pub margins: Margins,
    /// `true` when the closed loop is stable.
    pub stable: bool,
    /// Relative violations of each limit (0 when met).
    pub violations: Vec<(Limit, f64)>,
}

impl Evaluation {
    /// `true` when every limit is met.
    pub fn meets(&self) -> bool {
        self.violations.iter().all(|&(_, v)| v == 0.0)
    }
    /// Summed relative violation.
    pub fn score(&self) -> f64 {
        self.violations.iter().map(|v| v.1).sum()
    }
    /// The limit violated most.
    pub fn binding(&self) -> Limit {
        self.violations
            .iter()
            .copied()
            .fold(
                (Limit::Stability, -1.0),
                |b, v| if v.1 > b.1 { v } else { b },
            )
            .0
    }
}

/// The tuner's answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuned {
    /// The chosen design.
    pub best: Evaluation,
    /// Why the tuner stopped.
    pub stop: StopReason,
    /// Designs evaluated, at most [`MAX_EVALUATIONS`].
    pub evaluations: usize,
    /// Why the target is not met (when it is not and the tuner could tell).
    pub infeasibility: Option<Infeasibility>,
    /// Work done, in grid points: each simulated sample weighted by the series pieces its
    /// step costs, plus the samples of the modal tails; the searches stop starting new
    /// evaluations at [`WORK_BUDGET`].
    pub work: usize,
}

/// The evaluator of controllers on one plant: every candidate judged alike and exactly — the
/// step metrics over [0, ∞) (from the certified modal form, else the metrics' own grid:
/// those `step` reports for the loop) and the margins.
pub struct Evaluator<'a> {
    plant: &'a Tf,
    plant_ss: StateSpace,
    target: Target,
    count: std::cell::Cell<usize>,
    /// Work done so far ([`Tuned::work`]): grid points simulated (each weighted by the
    /// series pieces a step's continuous response costs) and modal tail samples.
    work: std::cell::Cell<usize>,
    /// The search's evaluator: a response the modal form declines is followed on a grid of
    /// at most [`SEARCH_GRID_POINTS`] (the chosen design is always judged on the whole one).
    search: bool,
    /// The buffers of the certified modal form ([`step_metrics_modal`]).
    ws: std::cell::RefCell<StepWorkspace>,
}

/// During the search, the grid points a response the certified modal form declines may cost
/// at most (about a millisecond); beyond, the candidate is unresolved and only steers the
/// search. The design returned is judged on the whole grid.
pub const SEARCH_GRID_POINTS: usize = 20_000;

/// The work one certified modal-form evaluation is counted as ([`Tuned::work`]): about the
/// cost of 1,000 grid points (tens of µs).
const MODAL_WORK: usize = 1_000;

impl<'a> Evaluator<'a> {
    /// An evaluator for `plant` (proper) and `target`.
    pub fn new(plant: &'a Tf, target: Target) -> Result<Evaluator<'a>> {
        target.validate()?;
        Ok(Evaluator {
            plant,
            plant_ss: StateSpace::from_tf(plant)?,
            target,
            count: std::cell::Cell::new(0),
            work: std::cell::Cell::new(0),
            search: false,
            ws: std::cell::RefCell::new(StepWorkspace::default()),
        })
    }

    /// The same evaluator for searching (see the `search` field).
    fn for_search(mut self) -> Self {
        self.search = true;
        self
    }

    /// The closed loop of `pid` around the plant, with inputs [r, d] and outputs [y, e, u].
    pub fn closed_loop(&self, pid: &Pid) -> Result<StateSpace> {
        let c = StateSpace::from_tf(&pid.tf()?)?;
        closed_loop(&self.plant_ss, Some(&c), None, DisturbanceAt::Output)
    }

    /// Exact step metrics of the closed loop `cl` (channel Y/R `channel`) over [0, ∞) — the
    /// metrics `step` reports for the same loop: from the certified modal form, else (a
    /// repeated pole, a response the form cannot certify) from the same metrics' own grid
    /// ([`step_metrics_on_grid`]). During the search that grid is followed only up to
    /// [`SEARCH_GRID_POINTS`]: a costlier response is unresolved, which only steers the search
    /// away (the returned design is always judged on the whole grid).
    fn step_metrics(&self, cl: &StateSpace, channel: &Tf) -> Result<StepInfo> {
        let band = self.target.band;
        let mut ws = self.ws.borrow_mut();
        // The modal form's cost is that of the response's turns, not of its time scales
        // (tune --all, PI: 390 k instructions per candidate against 530 k on a grid).
        self.spend(MODAL_WORK);
        if let Some(i) = step_metrics_modal(cl, 0, 0, channel, band, &mut ws)? {
            return Ok(i);
        }
        ws.set_grid_budget(if self.search {
            SEARCH_GRID_POINTS
        } else {
            METRIC_BUDGET
        });
        let info = step_metrics_on_grid(cl, 0, 0, channel, band, &mut ws)?;
        self.spend(ws.grid_points());
        Ok(info)
    }

    /// Count `units` of work.
    fn spend(&self, units: usize) {
        self.work.set(self.work.get().saturating_add(units));
    }

    /// Work done so far (see [`Tuned::work`]).
    pub fn work(&self) -> usize {
        self.work.get()
    }

    /// Evaluate one controller.
    pub fn evaluate(&self, pid: &Pid) -> Result<Evaluation> {
        self.count.set(self.count.get() + 1);
        let t = &self.target;
        let cl = self.closed_loop(pid)?;
        let l = pid.tf()?.series(self.plant)?;
        let channel = l.unity_feedback()?;
        let poles = cl.poles()?;
        let modes = Modes::of(&poles);
        let stable = modes.max_real < 0.0 && !modes.undamped;
        let m = margins(&l)?;
        let step = if stable {
            self.step_metrics(&cl, &channel)?
        } else {
            let reason = if modes.max_real > 0.0 {
                NotSettled::Unstable
            } else {
                NotSettled::Undamped
            };
            StepInfo::unsettled(reason, None, t.band)
        };
        let mut v = Vec::new();
        if !stable {
            v.push((Limit::Stability, 10.0));
        } else {
            let tset = t.settling_time;
            match step.settling_time() {
                Some(ts) if ts > tset => v.push((Limit::TooSlow, (ts - tset) / tset)),
                Some(ts) if ts < 0.9 * tset => v.push((Limit::TooFast, (0.9 * tset - ts) / tset)),
                Some(_) => {}
                None => v.push((Limit::TooSlow, 3.0)),
            }
            let os = step.overshoot().unwrap_or(0.0);
            if os > t.overshoot {
                v.push((Limit::Overshoot, (os - t.overshoot) / t.overshoot.max(1.0)));
            }
        }
        if m.phase_margin < t.phase_margin {
            v.push((
                Limit::PhaseMargin,
                (t.phase_margin - m.phase_margin) / t.phase_margin.max(1.0),
            ));
        }
        if m.gain_margin_db < t.gain_margin_db {
            v.push((
                Limit::GainMargin,
                (t.gain_margin_db - m.gain_margin_db) / t.gain_margin_db.max(1.0),
            ));
        }
        Ok(Evaluation {
            pid: *pid,
            step,
            margins: m,
            stable,
            violations: v,
        })
    }

    /// The peak |u| (the plant's input) of the closed loop's unit step, on the evaluation grid.
    pub fn peak_control(&self, pid: &Pid, amplitude: f64) -> Result<f64> {
        let cl = self.closed_loop(pid)?;
        let modes = Modes::of(&cl.poles()?);
        let horizon = 4.0 * self.target.settling_time;
        let samples = samples_for(horizon, modes.omega_max);
        let tr = simulate(
            &cl,
            &[Signal::step(amplitude), Signal::Zero],
            Grid::new(horizon, samples)?,
            &[2],
        )?;
        Ok(tr.y()[0].iter().fold(0.0_f64, |m, v| m.max(v.abs())))
    }

    /// Designs evaluated so far.
    pub fn evaluations(&self) -> usize {
        self.count.get()
    }
}

/// Samples over `horizon` that resolve frequency `omega` (ω·h ≤ 0.25), between 2001 and
/// 400,001 (a finer grid is chosen by the step metrics when needed).
fn samples_for(horizon: f64, omega: f64) -> usize {
    let n = (horizon * omega / 0.25).ceil();
    if n.is_finite() {
        // Clamped before the cast and the +1, so a huge finite product cannot overflow.
        (n.min(400_000.0) as usize + 1).clamp(2001, 400_001)
    } else {
        400_001
    }
}

/// The controller of a shape (ω_i = Ki/Kp, T_d = Kd/Kp) with gain kp (negative for a plant
/// of negative gain: then every gain is negative).
fn shaped(kp: f64, wi: f64, td: f64) -> Pid {
    Pid {
        kp,
        ki: kp * wi,
        kd: kp * td,
        tf: if td > 0.0 { td / 10.0 } else { 0.0 },
    }
}

/// The sign of the plant's low-frequency gain (its lowest-order coefficients after the
/// factors of s): a loop closed with gains of this sign has negative feedback at low
/// frequency.
fn plant_sign(plant: &Tf) -> Result<f64> {
    let (_, n) = plant.num().deflate_zero_roots();
    let (_, d) = plant.den().deflate_zero_roots();
    let g = n.coeff(0) / d.coeff(0);
    if g.is_finite() && g != 0.0 {
        Ok(g.signum())
    } else {
        Err(Error::invalid(
            Param::Plant,
            format!("{plant}"),
            "a plant with a non-zero, finite gain (the tuner needs its sign)",
        ))
    }
}

/// What one search at one settling time found.
struct Found {
    /// The design meeting every limit with the largest phase margin.
    best: Option<Evaluation>,
    /// The design closest to meeting them (smallest summed violation).
    closest: Option<Evaluation>,
    /// The evaluation budget ran out.
    exhausted: bool,
    /// The original target's settling time T (of `tune`, not of this search), s.
    goal: f64,
    /// The stable design meeting every limit but the settling window whose settling time is
    /// nearest the window of `goal` ([`window_distance`]).
    admissible: Option<Evaluation>,
    /// Every shape of the search failed a necessary condition of Hurwitz for every gain
    /// ([`never_stable`]): the first shape's reason; `None` when some shape may be stable.
    never_stable: Option<NeverStable>,
}

/// How far settling time `ts` lies from the window [0.9·T, T], as a log ratio (0 inside).
fn window_distance(ts: f64, t: f64) -> f64 {
    if ts > t {
        (ts / t).ln()
    } else if ts < 0.9 * t {
        (0.9 * t / ts).ln()
    } else {
        0.0
    }
}

/// The settling time of `e` when it is stable and meets every limit but the settling window.
fn admissible_settling(e: &Evaluation) -> Option<f64> {
    let only_window = e
        .violations
        .iter()
        .all(|v| matches!(v.0, Limit::TooSlow | Limit::TooFast));
    if e.stable && only_window {
        e.step.settling_time().filter(|ts| *ts > 0.0)
    } else {
        None
    }
}

/// Keep in `slot` whichever of it and `e` settles nearer the window of `goal` (admissible
/// designs only; the earlier on a tie).
fn keep_nearest(slot: &mut Option<Evaluation>, e: &Evaluation, goal: f64) {
    let Some(ts) = admissible_settling(e) else {
        return;
    };
    let nearer = slot.as_ref().is_none_or(|k| {
        admissible_settling(k)
            .is_none_or(|tk| window_distance(ts, goal) < window_distance(tk, goal))
    });
    if nearer {
        *slot = Some(e.clone());
    }
}

impl Found {
    /// Keep `e` if it is the best design meeting every limit, or the closest one so far.
    fn consider(&mut self, e: Evaluation) {
        keep_nearest(&mut self.admissible, &e, self.goal);
        if e.meets() {
            if self
                .best
                .as_ref()
                .is_none_or(|b| e.margins.phase_margin > b.margins.phase_margin)
            {
                self.best = Some(e);
            }
        } else if self.closest.as_ref().is_none_or(|c| e.score() < c.score()) {
            self.closest = Some(e);
        }
    }
}

/// The search at the target of `ev`, shapes and aims scaled to its settling time.
fn search(
    ev: &Evaluator,
    plant: &Tf,
    form: Form,
    sign: f64,
    (budget, goal): (Budget, f64),
) -> Result<Found> {
    let t = ev.target.settling_time;
    // Shapes, relative to the target: integral corner ω_i·T/4 and derivative time T_d/T.
    let wis: &[f64] = if form.has_integral() {
        &[0.02, 0.05, 0.15]
    } else {
        &[0.0]
    };
    let tds: &[f64] = if form.has_derivative() {
        &[0.0005, 0.002, 0.01]
    } else {
        &[0.0]
    };
    let mut found = Found {
        best: None,
        closest: None,
        exhausted: false,
        goal,
        admissible: None,
        never_stable: None,
    };
    let k0 = start_gain(plant, t);
    let mut all_unstable = true;
    for &wi_rel in wis {
        for &td_rel in tds {
            let (wi, td) = (wi_rel * 4.0 / t, td_rel * t);
            // A shape no gain of which can be stable is not searched: its gains would only
            // be bisected down towards zero. The first such shape's design at the start gain
            // stands for it when nothing else is found (the closest design returned).
            if let Some(why) = never_stable(plant, (sign, wi, td), k0)? {
                found.never_stable.get_or_insert(why);
                if found.closest.is_none() && found.best.is_none() && goal == t {
                    found.consider(ev.evaluate(&shaped(sign * k0, wi, td))?);
                }
                continue;
            }
            all_unstable = false;
            search_shape(ev, plant, (sign, wi, td), k0, budget, &mut found)?;
            if found.exhausted {
                found.never_stable = None;
                return Ok(found);
            }
        }
    }
    // When none of those shapes meets the target, a nearly proportional one: with a slow
    // plant pole (time constant far above T) the integral mode's tail, of relative size
    // about ω_i/ω_c (2–15 % for the corners above), sits at the settling band, so the
    // settling time jumps with Kp across the window; a corner 4 times lower keeps its tail
    // inside the band and the settling time continuous in Kp. (One such shape: with the
    // middle derivative time when the form has one.)
    if found.best.is_none() && form.has_integral() {
        let (wi, td) = (0.005 * 4.0 / t, tds[tds.len() / 2] * t);
        if never_stable(plant, (sign, wi, td), k0)?.is_none() {
            all_unstable = false;
            search_shape(ev, plant, (sign, wi, td), k0, budget, &mut found)?;
        }
    }
    if !all_unstable || found.exhausted {
        found.never_stable = None;
    }
    Ok(found)
}

/// Which necessary condition of Hurwitz no gain of a controller shape meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeverStable {
    /// The closed loop's characteristic polynomial has a zero coefficient of s^power for
    /// every gain (plant and controller both lack the term).
    ZeroCoefficient {
        /// The power of s.
        power: usize,
    },
    /// No gain gives every coefficient of the characteristic polynomial one sign.
    CoefficientSigns,
    /// Where every coefficient has one sign, the second Hurwitz determinant
    /// a_{n−1}·a_{n−2} − a_n·a_{n−3} of the characteristic polynomial a_n·s^n + … is ≤ 0
    /// (to 1e-12 of its terms, the rounding of the products).
    SecondDeterminant,
}

/// Whether no gain K > 0 of the shape (the sign of the gains, ω_i, T_d; see [`shaped`])
/// can make the unity-feedback loop stable, by two necessary conditions of Hurwitz on its
/// characteristic polynomial c(K) = A + K·B (A = D·D_c, B = N·N_c of the unit-gain shape):
/// every coefficient of one sign, and Δ₂ = c_{n−1}·c_{n−2} − c_n·c_{n−3} > 0. The first
/// holds on an interval of K, computed exactly from the affine coefficients; Δ₂ is a
/// quadratic in K, tried at its vertex, near the ends of the interval and on a log grid of
/// 24 decades around `k0`. `None`: the shape may be stable (the search decides).
fn never_stable(
    plant: &Tf,
    (sign, wi, td): (f64, f64, f64),
    k0: f64,
) -> Result<Option<NeverStable>> {
    let c = shaped(sign, wi, td).tf()?;
    let a = plant.den() * c.den();
    let b = plant.num() * c.num();
    let n = a.coeffs().len().max(b.coeffs().len());
    let (ak, bk) = (|k: usize| a.coeff(k), |k: usize| b.coeff(k));
    if let Some(power) = (0..n).find(|&k| ak(k) == 0.0 && bk(k) == 0.0) {
        return Ok(Some(NeverStable::ZeroCoefficient { power }));
    }
    let mut best = Some(NeverStable::CoefficientSigns);
    for sigma in [1.0, -1.0] {
        // σ·(A_k + K·B_k) > 0 for every k: K in (lo, hi).
        let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
        for k in 0..n {
            let (x, y) = (sigma * ak(k), sigma * bk(k));
            if y == 0.0 {
                if x <= 0.0 {
                    hi = -1.0;
                }
            } else if y > 0.0 {
                lo = lo.max(-x / y);
            } else {
                hi = hi.min(-x / y);
            }
        }
        if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
            continue;
        }
        if n < 4 {
            return Ok(None);
        }
        let c = |k: usize, g: f64| ak(k) + g * bk(k);
        let m = n - 1;
        let delta2 = |g: f64| {
            let (p, q) = (c(m - 1, g) * c(m - 2, g), c(m, g) * c(m - 3, g));
            p - q > 1e-12 * (p.abs() + q.abs())
        };
        let (qa, qb) = {
            // Δ₂(K) = q0 + q1·K + q2·K²: its vertex.
            let f = |k: usize| (ak(k), bk(k));
            let ((a1, b1), (a2, b2), (a0, b0), (a3, b3)) = (f(m - 1), f(m - 2), f(m), f(m - 3));
            (a1 * b2 + b1 * a2 - a0 * b3 - b0 * a3, b1 * b2 - b0 * b3)
        };
        let mut tries: Vec<f64> = (-120..=120)
            .map(|i| k0 * 10f64.powf(i as f64 / 10.0))
            .collect();
        if qb != 0.0 {
            tries.push(-qa / (2.0 * qb));
        }
        tries.extend([
            lo * (1.0 + 1e-9),
            (lo + hi.min(lo * 2.0 + k0)) * 0.5,
            hi * (1.0 - 1e-9),
        ]);
        if tries
            .into_iter()
            .any(|g| g.is_finite() && g > lo && g < hi && delta2(g))
        {
            return Ok(None);
        }
        best = Some(NeverStable::SecondDeterminant);
    }
    Ok(best)
}

/// What one search may still spend: evaluations and work ([`Tuned::work`]) of its evaluator.
#[derive(Debug, Clone, Copy)]
struct Budget {
    evaluations: usize,
    work: usize,
}

impl Budget {
    /// `true` when `ev` has spent it.
    fn spent(&self, ev: &Evaluator) -> bool {
        ev.evaluations() >= self.evaluations || ev.work() >= self.work
    }
}

/// An analytic start: the |Kp| of a first-order closed loop of time constant T/4 (settling
/// time `t`) from the plant's velocity gain (integrating plants) or DC gain; 1 without one.
fn start_gain(plant: &Tf, t: f64) -> f64 {
    match plant.dc_gain() {
        crate::tf::DcGain::Integrating { gain, .. } if gain != 0.0 => 4.0 / (t * gain.abs()),
        crate::tf::DcGain::Finite(g) if g != 0.0 => 1.0 / g.abs(),
        _ => 1.0,
    }
}

/// The gains |Kp| of one controller shape (the sign of the gains, ω_i, T_d; see [`shaped`]),
/// bisected in log |Kp| (from `k0`) for a settling time just inside the slow end of the
/// window, then nearer its middle; every design evaluated is offered to `found`.
fn search_shape(
    ev: &Evaluator,
    plant: &Tf,
    (sign, wi, td): (f64, f64, f64),
    k0: f64,
    budget: Budget,
    found: &mut Found,
) -> Result<()> {
    let t = ev.target.settling_time;
    // The bracket spans 8 decades round k0, capped by the gain at which the loop
    // crosses −1 (the gain margin of the unit-gain shape: the loop is linear in Kp).
    let unit = shaped(sign, wi, td).tf()?.series(plant)?;
    let k_gm = 10f64.powf(margins(&unit)?.gain_margin_db / 20.0);
    let top = if k_gm.is_finite() && k_gm > 0.0 {
        k_gm.min(k0 * 1e4)
    } else {
        k0 * 1e4
    };
    // Aim just inside the slow end of the window first (the slowest admissible design
    // has the largest margins), then nearer its middle.
    for aim in [0.995 * t, 0.95 * t] {
        let (mut lo, mut hi) = ((k0 * 1e-4).min(top * 1e-3), top);
        let mut in_window = false;
        for _ in 0..60 {
            if budget.spent(ev) {
                found.exhausted = true;
                return Ok(());
            }
            let kp = (lo * hi).sqrt();
            let e = ev.evaluate(&shaped(sign * kp, wi, td))?;
            let faster = !e.stable || e.step.settling_time().is_some_and(|ts| ts < aim);
            if faster {
                hi = kp;
            } else {
                lo = kp;
            }
            in_window |= e
                .step
                .settling_time()
                .is_some_and(|ts| (0.9 * t..=t).contains(&ts));
            found.consider(e);
            if hi / lo < 1.0 + 2e-4 {
                break;
            }
        }
        if budget.spent(ev) {
            found.exhausted = true;
            return Ok(());
        }
        found.consider(ev.evaluate(&shaped(sign * lo, wi, td))?);
        if in_window {
            break;
        }
    }
    Ok(())
}

/// Why a target cannot be met for one plant: what the returned (closest) design misses and
/// which limit stops a design of the form from getting closer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Infeasibility {
    /// The limit the returned design misses most.
    pub missed: Limit,
    /// The limit that stops a faster (or slower) design, with the gain where it binds;
    /// `None` when no design of the form meets the other limits at any settling time tried.
    pub cause: Option<Cause>,
    /// The settling time closest to the target that a design of the form reaches with every
    /// other limit met, s (the returned design's); `None` when there is none.
    pub achievable_settling_time: Option<f64>,
    /// The settling times searched (the target and the farthest one the scan reached), s.
    pub scanned: (f64, f64),
    /// Every controller shape of every search failed a necessary condition of Hurwitz for
    /// every gain (the first one's reason): no design of the form tried can be stable.
    pub never_stable: Option<NeverStable>,
}

/// What stops the design from settling closer to the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cause {
    /// A limit caps |Kp| (of the returned design's shape) at `kp_cap`: a higher gain (a
    /// faster design) violates it.
    Caps {
        /// The capping limit (overshoot, phase margin, gain margin or stability).
        limit: Limit,
        /// Its value in the target (%, degrees or dB; 0 for stability).
        value: f64,
        /// The largest |Kp| of the shape that meets it.
        kp_cap: f64,
    },
    /// Raising |Kp| no longer shortens the settling (the response turns oscillatory) while
    /// every limit still holds: the form itself is not faster.
    Form,
    /// The target is slower than the slowest design found (gains down to the smallest tried).
    Slowest,
}

impl Infeasibility {
    /// Why `target` is not met, against the target: `Display` gives the one sentence printed
    /// (and written in JSON beside the typed fields).
    pub fn explain(&self, target: &Target) -> Explanation {
        Explanation {
            infeasibility: *self,
            target: *target,
        }
    }
}

/// An [`Infeasibility`] with the target it misses ([`Infeasibility::explain`]); `Display`
/// gives the sentence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Explanation {
    /// Why the target is not met.
    pub infeasibility: Infeasibility,
    /// The target.
    pub target: Target,
}

impl std::fmt::Display for Explanation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (target, i) = (&self.target, &self.infeasibility);
        let limits = format!(
            "overshoot ≤ {} %, PM ≥ {}°, GM ≥ {} dB",
            rounded(target.overshoot),
            rounded(target.phase_margin),
            rounded(target.gain_margin_db)
        );
        let ach = match i.achievable_settling_time {
            Some(ts) => sig(ts),
            None => "—".into(),
        };
        match i.cause {
            Some(Cause::Caps {
                limit,
                value,
                kp_cap,
            }) => {
                let v = rounded(value);
                let what = match limit {
                    Limit::GainMargin => format!("GM ≥ {v} dB"),
                    Limit::PhaseMargin => format!("PM ≥ {v}°"),
                    Limit::Overshoot => format!("overshoot ≤ {v} %"),
                    _ => "stability".to_string(),
                };
                write!(
                    f,
                    "{what} caps |Kp| at {}; the fastest settling the search found with {limits} is {ach} s (target {} s)",
                    sig(kp_cap),
                    plain(target.settling_time)
                )
            }
            Some(Cause::Form) => write!(
                f,
                "a higher |Kp| no longer settles faster; the fastest settling the search found for this form with {limits} is {ach} s (target {} s)",
                plain(target.settling_time)
            ),
            Some(Cause::Slowest) => write!(
                f,
                "the slowest settling found with {limits} is {ach} s (target {} s, window from {} s)",
                plain(target.settling_time),
                sig(0.9 * target.settling_time)
            ),
            None if i.never_stable.is_some() => {
                let why = match i.never_stable {
                    Some(NeverStable::ZeroCoefficient { power }) => format!(
                        "the closed loop's characteristic polynomial has no s^{power} term for any gain"
                    ),
                    Some(NeverStable::CoefficientSigns) => {
                        "no gain gives the characteristic polynomial's coefficients one sign"
                            .to_string()
                    }
                    _ => "the characteristic polynomial's second Hurwitz determinant a(n−1)·a(n−2) − a(n)·a(n−3) is ≤ 0 for every gain".to_string(),
                };
                write!(
                    f,
                    "no design of this form is stable: {why} (every shape tried, settling times {} to {} s)",
                    sig(i.scanned.0.min(i.scanned.1)),
                    sig(i.scanned.0.max(i.scanned.1))
                )
            }
            None => write!(
                f,
                "the search found no design of this form meeting {limits} together at any settling time it tried, from {} to {} s",
                sig(i.scanned.0.min(i.scanned.1)),
                sig(i.scanned.0.max(i.scanned.1))
            ),
        }
    }
}

/// `x` as written when that is short (2, 0.5, 120), else as [`sig`] (1.000e-6, not 0.000001).
fn plain(x: f64) -> String {
    let s = format!("{x}");
    if s.len() <= 8 && (1e-3..1e6).contains(&x.abs()) {
        s
    } else {
        sig(x)
    }
}

/// `x` to four significant digits, in exponent form beyond [1e-3, 1e6).
fn sig(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let e = x.abs().log10().floor();
    if (-3.0..6.0).contains(&e) {
        let d = (3.0 - e).max(0.0) as usize;
        format!("{x:.d$}")
    } else {
        format!("{x:.3e}")
    }
}

/// Designs the polish of an infeasible target's answer evaluates at most ([`Scan::polish`]).
const POLISH_EVALUATIONS: usize = 600;

/// Designs evaluated at most while scanning the settling time of an infeasible target.
pub const SCAN_BUDGET: usize = 4000;

/// The factor the settling time is scanned up (or down) by when a target is infeasible.
const SCAN_RANGE: f64 = 1e12;

/// Tune a controller of `form` for `plant` to `target`.
///
/// A plant of negative gain (a reversed actuator) is tuned with negative gains. When no design
/// meets the target, the closest design of the form is returned: the one settling nearest the
/// target with every other limit met (found by scanning the settling time), with the limit
/// that stops it ([`Infeasibility`]).
///
/// ```
/// use ctrlkit::control::Form;
/// use ctrlkit::tune::{Target, tune};
/// use ctrlkit::{Poly, Tf};
///
/// // P control of 1/s: y = 1 − e^(−Kp·t) settles (2 %) at ln 50/Kp, so the tuner's Kp for
/// // the default 2 s target is ln 50 over the settling time it reaches, just inside 2 s.
/// let g = Tf::new(Poly::constant(1.0), Poly::from_descending(&[1.0, 0.0])?)?;
/// let t = tune(&g, Form::P, Target::default())?;
/// assert!(t.best.meets());
/// let ts = t.best.step.settling_time().unwrap();
/// assert!((1.8..=2.0).contains(&ts));
/// assert!((t.best.pid.kp * ts - 50f64.ln()).abs() < 1e-9);
/// assert!((t.best.margins.phase_margin - 90.0).abs() < 1e-9);
/// # Ok::<(), ctrlkit::Error>(())
/// ```
pub fn tune(plant: &Tf, form: Form, target: Target) -> Result<Tuned> {
    target.validate()?;
    // The caller's target, not the scan's (which moves it by up to 1e12): gains scale about
    // as 1/T and 1/T² with it, and far outside this range they underflow to 0 or overflow
    // (1e300 s returned "P: Kp = 0", 5e-324 s an infinite Ki).
    if !(MIN_TARGET_SETTLE..=MAX_TARGET_SETTLE).contains(&target.settling_time) {
        return Err(Error::invalid(
            Param::TargetSettle,
            crate::error::number(target.settling_time),
            "must be in [1e-9, 1e9] s",
        ));
    }
    let sign = plant_sign(plant)?;
    let exact = Evaluator::new(plant, target)?;
    let ev = Evaluator::new(plant, target)?.for_search();
    let budget = Budget {
        evaluations: MAX_EVALUATIONS - RESERVED,
        work: WORK_BUDGET,
    };
    let found = search(&ev, plant, form, sign, (budget, target.settling_time))?;
    let (used, work) = (ev.evaluations(), ev.work());
    let spent = |used: usize, work: usize| (used + exact.evaluations(), work + exact.work());
    if let Some(b) = &found.best {
        let e = exact.evaluate(&b.pid)?;
        if e.meets() {
            let (evaluations, work) = spent(used, work);
            return Ok(Tuned {
                best: e,
                stop: StopReason::Met,
                evaluations,
                infeasibility: None,
                work,
            });
        }
    }
    let closest = found.best.or(found.closest).ok_or_else(|| {
        Error::invalid(
            Param::Plant,
            format!("{plant}"),
            "a plant the tuner can evaluate",
        )
    })?;
    if found.exhausted {
        let e = exact.evaluate(&closest.pid)?;
        let (evaluations, work) = spent(used, work);
        return Ok(Tuned {
            best: e,
            stop: StopReason::IterationLimit,
            evaluations,
            infeasibility: None,
            work,
        });
    }
    let scan = Scan {
        plant,
        form,
        sign,
        target,
        used: used + exact.evaluations(),
        work: work + exact.work(),
        exhausted: false,
        admissible: found.admissible,
        farthest: target.settling_time,
        never_stable: found.never_stable,
    };
    scan.nearest_met(&closest)
}

/// The scan of the settling time of an infeasible target, and what it has spent so far
/// (evaluations and work of every evaluator, the first search's included).
struct Scan<'a> {
    plant: &'a Tf,
    form: Form,
    sign: f64,
    target: Target,
    used: usize,
    work: usize,
    /// A search ran out of the budget: the scan ends.
    exhausted: bool,
    /// The design of any search so far settling nearest the target's window with every
    /// other limit met ([`Found::admissible`]).
    admissible: Option<Evaluation>,
    /// The scanned settling time farthest from the target's, s.
    farthest: f64,
    /// Every search so far found no shape that can be stable ([`Found::never_stable`]).
    never_stable: Option<NeverStable>,
}

impl Scan<'_> {
    /// Infeasible at T: scan the settling time away from T (up when the `closest` design is
    /// too slow or breaks a limit, down when it is too fast) for the nearest T' that is met;
    /// the design met there, re-evaluated exactly, and why T itself is not.
    fn nearest_met(mut self, closest: &Evaluation) -> Result<Tuned> {
        let target = self.target;
        let down = closest.binding() == Limit::TooFast;
        let factor: f64 = if down { 1.0 / 8.0 } else { 8.0 };
        let steps = (SCAN_RANGE.ln() / factor.abs().ln().abs()).ceil() as usize;
        let mut near = target.settling_time; // not met
        let mut far: Option<(f64, Evaluation)> = None;
        let mut ts = target.settling_time;
        for _ in 0..steps {
            if self.used >= SCAN_BUDGET || self.exhausted {
                break;
            }
            ts *= factor;
            if let Some(e) = self.met_at(ts)? {
                far = Some((ts, e));
                break;
            }
            near = ts;
        }
        let far = match far {
            Some(f) => Some(self.bisect(near, f)?),
            None => None,
        };
        // The searches at different settling times try different shapes, so a design of an
        // earlier search may settle nearer the target's window, with every other limit met,
        // than the one met at the nearest scanned settling time: the nearer one is polished
        // ([`Scan::polish`]) and returned.
        let goal = target.settling_time;
        let far_distance = far
            .as_ref()
            .and_then(|(_, e)| admissible_settling(e))
            .map(|ts| window_distance(ts, goal));
        let admissible = self.admissible.take().filter(|a| {
            admissible_settling(a)
                .is_some_and(|ts| far_distance.is_none_or(|d| window_distance(ts, goal) < d))
        });
        let start = admissible.or_else(|| far.as_ref().map(|(_, e)| e.clone()));
        if let Some(start) = start {
            let polished = self.polish(&start)?;
            let e = self.exact(target, &polished.pid)?;
            if e.meets() {
                return Ok(self.met(e));
            }
            if let Some(ts) = admissible_settling(&e) {
                return self.finish(e, ts, ts < goal);
            }
            if polished.pid != start.pid {
                let e = self.exact(target, &start.pid)?;
                if e.meets() {
                    return Ok(self.met(e));
                }
                if let Some(ts) = admissible_settling(&e) {
                    return self.finish(e, ts, ts < goal);
                }
            }
        }
        let (e, near) = match far {
            // Met at `far_t` in its search, yet not admissible when judged exactly.
            Some((far_t, far_e)) => (self.exact(target, &far_e.pid)?, far_t),
            None => (self.exact(target, &closest.pid)?, near),
        };
        if e.meets() {
            return Ok(self.met(e));
        }
        let missed = e.binding();
        let stop = if self.exhausted {
            StopReason::IterationLimit
        } else {
            StopReason::Infeasible { binding: missed }
        };
        Ok(Tuned {
            best: e,
            stop,
            evaluations: self.used,
            infeasibility: Some(Infeasibility {
                missed,
                cause: None,
                achievable_settling_time: None,
                scanned: (target.settling_time, near),
                never_stable: self.never_stable,
            }),
            work: self.work,
        })
    }

    /// The admissible design `d` (every limit met but the settling window) polished
    /// ([`polish`]): the nearest design to the window a local search of the gains reaches.
    fn polish(&mut self, d: &Evaluation) -> Result<Evaluation> {
        let ev = Evaluator::new(self.plant, self.target)?.for_search();
        let budget = POLISH_EVALUATIONS.min((MAX_EVALUATIONS - RESERVED).saturating_sub(self.used));
        let p = polish::Polish {
            ev: &ev,
            form: self.form,
            sign: self.sign,
            goal: self.target.settling_time,
            budget,
        }
        .run(d)?;
        self.count(&ev);
        Ok(p)
    }

    /// The answer with design `e` (exact, against the target), which meets every limit but
    /// the window at settling time `t_met`, faster than the window when `down`: why no
    /// design gets closer ([`cause_at`]).
    fn finish(mut self, e: Evaluation, t_met: f64, down: bool) -> Result<Tuned> {
        let target = self.target;
        let missed = e.binding();
        let cause = cause_at(self.plant, &e, t_met, target, down, &mut self)?;
        Ok(Tuned {
            infeasibility: Some(Infeasibility {
                missed,
                cause: Some(cause),
                achievable_settling_time: e.step.settling_time(),
                scanned: (target.settling_time, self.farthest),
                never_stable: None,
            }),
            best: e,
            stop: StopReason::Infeasible { binding: missed },
            evaluations: self.used,
            work: self.work,
        })
    }

    /// The answer with design `e`, which meets the target (evaluated exactly): a design of
    /// another search of the scan may settle inside the target's window after all.
    fn met(self, e: Evaluation) -> Tuned {
        Tuned {
            best: e,
            stop: StopReason::Met,
            evaluations: self.used,
            infeasibility: None,
            work: self.work,
        }
    }

    /// `pid` evaluated exactly against `target`, counted.
    fn exact(&mut self, target: Target, pid: &Pid) -> Result<Evaluation> {
        let ev = Evaluator::new(self.plant, target)?;
        let e = ev.evaluate(pid)?;
        self.count(&ev);
        Ok(e)
    }

    /// Add what `ev` has spent.
    fn count(&mut self, ev: &Evaluator) {
        self.used += ev.evaluations();
        self.work = self.work.saturating_add(ev.work());
    }

    /// The best design of a search at settling time `ts`, if one meets every limit.
    fn met_at(&mut self, ts: f64) -> Result<Option<Evaluation>> {
        let budget = Budget {
            evaluations: (MAX_EVALUATIONS - RESERVED).saturating_sub(self.used),
            work: WORK_BUDGET.saturating_sub(self.work),
        };
        let t2 = Target {
            settling_time: ts,
            ..self.target
        };
        let goal = self.target.settling_time;
        if (ts / goal).ln().abs() > (self.farthest / goal).ln().abs() {
            self.farthest = ts;
        }
        let ev = Evaluator::new(self.plant, t2)?.for_search();
        let f = search(
            &ev,
            self.plant,
            self.form,
            self.sign,
            (budget, self.target.settling_time),
        )?;
        self.count(&ev);
        self.exhausted |= f.exhausted;
        if f.never_stable.is_none() {
            self.never_stable = None;
        }
        if let Some(a) = &f.admissible {
            keep_nearest(&mut self.admissible, a, self.target.settling_time);
        }
        Ok(f.best)
    }

    /// Bisect (in log T') between the last failing settling time `near` and the first met
    /// one, `far` (with its design): the met settling time nearest `near` found and its
    /// design.
    fn bisect(
        &mut self,
        mut near: f64,
        (mut far_t, mut far_e): (f64, Evaluation),
    ) -> Result<(f64, Evaluation)> {
        for _ in 0..10 {
            if self.used >= SCAN_BUDGET || self.exhausted {
                break;
            }
            let mid = (near * far_t).sqrt();
            match self.met_at(mid)? {
                Some(e) => (far_t, far_e) = (mid, e),
                None => near = mid,
            }
        }
        Ok((far_t, far_e))
    }
}

/// What stops the design `d` (met at settling time `t_met`) from going faster (`down`:
/// slower): the limit a slightly higher (lower) |Kp| of its shape breaks, and where.
fn cause_at(
    plant: &Tf,
    d: &Evaluation,
    t_met: f64,
    target: Target,
    down: bool,
    spent: &mut Scan,
) -> Result<Cause> {
    if down {
        return Ok(Cause::Slowest);
    }
    let t2 = Target {
        settling_time: t_met,
        ..target
    };
    let ev = Evaluator::new(plant, t2)?;
    let at = |k: f64| {
        let p = d.pid;
        ev.evaluate(&Pid {
            kp: p.kp * k,
            ki: p.ki * k,
            kd: p.kd * k,
            tf: p.tf,
        })
    };
    let robust = |e: &Evaluation| {
        e.violations
            .iter()
            .find(|v| !matches!(v.0, Limit::TooSlow | Limit::TooFast))
            .map(|v| v.0)
    };
    let kp = d.pid.kp.abs();
    let up = at(1.02)?;
    let result = match robust(&up) {
        Some(Limit::GainMargin) => Cause::Caps {
            limit: Limit::GainMargin,
            value: target.gain_margin_db,
            // The loop is linear in Kp: GM(k·Kp) = GM(Kp) − 20·log10(k).
            kp_cap: kp * 10f64.powf((d.margins.gain_margin_db - target.gain_margin_db) / 20.0),
        },
        Some(limit) => {
            // Bisect the factor where the limit starts to fail.
            let (mut lo, mut hi) = (1.0, 1.02);
            for _ in 0..20 {
                let mid = 0.5 * (lo + hi);
                if robust(&at(mid)?).is_some() {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            Cause::Caps {
                limit,
                value: match limit {
                    Limit::Overshoot => target.overshoot,
                    Limit::PhaseMargin => target.phase_margin,
                    _ => 0.0,
                },
                kp_cap: kp * lo,
            }
        }
        None => Cause::Form,
    };
    spent.count(&ev);
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_control_of_an_integrator_has_a_closed_form() {
        // K/s under unity feedback: y = 1 − e^{−K·t} settles (2 %) at ln(50)/K.
        let g = Tf::from_descending(&[1.0], &[1.0, 0.0]).unwrap();
        let r = tune(&g, Form::P, Target::default()).unwrap();
        assert_eq!(r.stop, StopReason::Met);
        let ts = r.best.step.settling_time().unwrap();
        assert!((1.8..=2.0).contains(&ts), "{ts}");
        assert!((r.best.pid.kp * ts - 50f64.ln()).abs() < 1e-9 * 50f64.ln());
        assert!((r.best.margins.phase_margin - 90.0).abs() < 1e-9);
        assert!(r.evaluations < MAX_EVALUATIONS);
    }

    /// A closed loop the certified modal form declines (a double pole) is judged on the step
    /// metrics' own grid, over [0, ∞), in the search and in the judgement alike: 1/(s(s + 2))
    /// under P control with Kp = 1 closes to 1/(s + 1)², y = 1 − (1 + t)·e^{−t}, monotone:
    /// settling where (1 + t)·e^{−t} = 0.02 (t = 5.83392), 90 % at (1 + t)·e^{−t} = 0.1
    /// (t = 3.88972), 10 % at 0.9 (t = 0.53181), so settling_min = 0.9, settling_max → 1, no
    /// overshoot. (The sampled
    /// fallback this replaced read settling_min at the end of a 4·T grid.)
    #[test]
    fn a_double_pole_is_judged_on_the_exact_grid() {
        let g = Tf::from_descending(&[1.0], &[1.0, 2.0, 0.0]).unwrap();
        let pid = Pid {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            tf: 0.0,
        };
        // (1 + t)·e^{−t} = c, by bisection: it falls from 1 at t = 0.
        let at = |c: f64| {
            let (mut lo, mut hi) = (0.0_f64, 50.0_f64);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (1.0 + mid) * (-mid).exp() > c {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        };
        let (ts, t90, t10) = (at(0.02), at(0.1), at(0.9));
        assert!((ts - 5.83392).abs() < 1e-5 && (t90 - 3.88972).abs() < 1e-5);
        assert!((t10 - 0.53181).abs() < 1e-5);
        let target = Target {
            settling_time: 1.0,
            ..Target::default()
        };
        for ev in [
            Evaluator::new(&g, target).unwrap(),
            Evaluator::new(&g, target).unwrap().for_search(),
        ] {
            let e = ev.evaluate(&pid).unwrap();
            assert!(!ev.ws.borrow().used_modal_form());
            assert!(ev.ws.borrow().grid_points() > 0);
            let s = e.step.shape().unwrap();
            assert!((e.step.settling_time().unwrap() - ts).abs() < 1e-6, "{e:?}");
            assert!((s.rise_time.unwrap() - (t90 - t10)).abs() < 1e-6, "{s:?}");
            assert!((s.settling_min.unwrap() - 0.9).abs() < 1e-9, "{s:?}");
            assert!((s.settling_max.unwrap() - 1.0).abs() < 1e-12, "{s:?}");
            assert_eq!(s.overshoot, Some(0.0));
            assert_eq!(e.binding(), Limit::TooSlow);
        }
    }

    /// Targets at the ends of the accepted range are tuned (K/s: the closed form
    /// Kp = ln 50/t_s holds at both), just outside they are refused as input (at 1e300 s the
    /// tuner returned a P controller of Kp = 0 for a PI request).
    #[test]
    fn target_settling_times_outside_the_range_are_refused() {
        let g = Tf::from_descending(&[1.0], &[1.0, 0.0]).unwrap();
        for t in [MIN_TARGET_SETTLE, MAX_TARGET_SETTLE] {
            let target = Target {
                settling_time: t,
                ..Target::default()
            };
            let r = tune(&g, Form::P, target).unwrap();
            assert_eq!(r.stop, StopReason::Met, "{t:e}");
            let ts = r.best.step.settling_time().unwrap();
            assert!(
                (r.best.pid.kp * ts / 50f64.ln() - 1.0).abs() < 1e-9,
                "{t:e}"
            );
        }
        for t in [5e-324, 0.999e-9, 1.001e9, 1e300] {
            let target = Target {
                settling_time: t,
                ..Target::default()
            };
            let err = tune(&g, Form::Pi, target).unwrap_err();
            assert!(matches!(err, Error::Input(_)), "{t:e}: {err}");
            assert!(err.to_string().contains("[1e-9, 1e9] s"), "{err}");
        }
    }

    /// The sentence of each cause, written out by hand for the default target
    /// (2 s, 2 %, 45°, 6 dB; four significant digits).
    #[test]
    fn explanations_read_as_written() {
        let t = Target::default();
        let lim = "overshoot ≤ 2 %, PM ≥ 45°, GM ≥ 6 dB";
        let text = |cause, ach, scanned| {
            Infeasibility {
                missed: Limit::TooSlow,
                cause,
                achievable_settling_time: ach,
                scanned,
                never_stable: None,
            }
            .explain(&t)
            .to_string()
        };
        let caps = Cause::Caps {
            limit: Limit::GainMargin,
            value: 6.0,
            kp_cap: 12.5,
        };
        assert_eq!(
            text(Some(caps), Some(0.75), (2.0, 0.5)),
            format!(
                "GM ≥ 6 dB caps |Kp| at 12.50; the fastest settling the search found with {lim} is 0.7500 s (target 2 s)"
            )
        );
        assert_eq!(
            text(Some(Cause::Form), None, (2.0, 0.5)),
            format!(
                "a higher |Kp| no longer settles faster; the fastest settling the search found for this form with {lim} is — s (target 2 s)"
            )
        );
        assert_eq!(
            text(Some(Cause::Slowest), Some(3.0), (2.0, 20.0)),
            format!(
                "the slowest settling found with {lim} is 3.000 s (target 2 s, window from 1.800 s)"
            )
        );
        assert_eq!(
            text(None, None, (20.0, 2.0)),
            format!(
                "the search found no design of this form meeting {lim} together at any settling time it tried, from 2.000 to 20.00 s"
            )
        );
        // Targets far from seconds read in exponent form, not as 0.000001 or 1000000000.
        for (ts, shown) in [(1e-6, "1.000e-6"), (1e9, "1.000e9"), (0.5, "0.5")] {
            let tt = Target {
                settling_time: ts,
                ..t
            };
            let e = Infeasibility {
                missed: Limit::TooSlow,
                cause: Some(Cause::Form),
                achievable_settling_time: None,
                scanned: (ts, ts),
                never_stable: None,
            }
            .explain(&tt)
            .to_string();
            assert!(e.ends_with(&format!("(target {shown} s)")), "{e}");
        }
        // Limits converted from fractions read rounded: `--overshoot 1e-300` is 1e-298 %
        // (1e-300 × 100 = 1.0000000000000001e-298), 3e-7 is 3e-5 %.
        for (os, shown) in [(1e-300 * 100.0, "1e-298"), (3e-7 * 100.0, "3e-5")] {
            let tt = Target { overshoot: os, ..t };
            let caps = Cause::Caps {
                limit: Limit::Overshoot,
                value: os,
                kp_cap: 1.0,
            };
            let e = Infeasibility {
                missed: Limit::TooSlow,
                cause: Some(caps),
                achievable_settling_time: None,
                scanned: (2.0, 2.0),
                never_stable: None,
            }
            .explain(&tt)
            .to_string();
            let once = format!("overshoot ≤ {shown} % caps");
            let twice = format!("with overshoot ≤ {shown} %, PM");
            assert!(e.starts_with(&once) && e.contains(&twice), "{e}");
        }
    }

    #[test]
    fn an_impossible_target_names_its_binding_limit() {
        // A lightly damped plant that cannot settle in 1 ms with 6 dB of gain margin.
        let g = Tf::from_descending(&[1.0], &[1.0, 0.2, 100.0, 0.0]).unwrap();
        let t = Target {
            settling_time: 1e-3,
            ..Target::default()
        };
        let r = tune(&g, Form::P, t).unwrap();
        assert!(
            matches!(r.stop, StopReason::Infeasible { .. }),
            "{:?}",
            r.stop
        );
        assert!(!r.best.meets());
        assert!(
            Target {
                settling_time: 0.0,
                ..t
            }
            .validate()
            .is_err()
        );
        assert!(
            Target {
                overshoot: 100.0,
                ..t
            }
            .validate()
            .is_err()
        );
        assert!(
            Target {
                phase_margin: -1.0,
                ..t
            }
            .validate()
            .is_err()
        );
    }

    /// The Hurwitz pre-check against Routh by hand. 1/(s·(s² + 1)): P gives s³ + s + K (no s²
    /// term), PI s⁴ + s² + K·s + K·ω_i (no s³), PID with Tf: Tf·s⁵ + s⁴ + Tf·s³ + (1 + K·(Tf +
    /// T_d))·s² + … with Δ₂ = 1·Tf − Tf·(1 + K·(Tf + T_d)) = −K·Tf·(Tf + T_d) < 0. With damping,
    /// 1/(s·(s² + 0.1·s + 1)) under PI: s⁴ + 0.1·s³ + s² + K·s + K·ω_i, Δ₂ = 0.1·1 − 1·K > 0 for
    /// K < 0.1: may be stable.
    #[test]
    fn shapes_that_can_never_be_stable() {
        let undamped = Tf::from_descending(&[1.0], &[1.0, 0.0, 1.0, 0.0]).unwrap();
        let damped = Tf::from_descending(&[1.0], &[1.0, 0.1, 1.0, 0.0]).unwrap();
        let ns = |g: &Tf, wi: f64, td: f64| never_stable(g, (1.0, wi, td), 1.0).unwrap();
        assert_eq!(
            ns(&undamped, 0.0, 0.0),
            Some(NeverStable::ZeroCoefficient { power: 2 })
        );
        assert_eq!(
            ns(&undamped, 0.1, 0.0),
            Some(NeverStable::ZeroCoefficient { power: 3 })
        );
        assert_eq!(
            ns(&undamped, 0.1, 0.02),
            Some(NeverStable::SecondDeterminant)
        );
        assert_eq!(ns(&damped, 0.1, 0.0), None);
        assert_eq!(ns(&damped, 0.0, 0.0), None);
        // −1/(s + 1)² under a positive P gain: (s + 1)² − K, stable for K < 1 (degree 2: the
        // coefficients' signs decide); with the constant −K·ω_i of a PI added and no s²
        // term gained, s³ + 2s² + (1 − K)·s − K·ω_i never has one sign.
        let reversed = Tf::from_descending(&[-1.0], &[1.0, 2.0, 1.0]).unwrap();
        assert_eq!(never_stable(&reversed, (1.0, 0.0, 0.0), 1.0).unwrap(), None);
        assert_eq!(
            never_stable(&reversed, (1.0, 0.5, 0.0), 1.0).unwrap(),
            Some(NeverStable::CoefficientSigns)
        );
    }
}
