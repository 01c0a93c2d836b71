//! PID tuning to a settling-time target (Section 6, Table 3) under overshoot and robustness
//! limits.
//!
//! The method: the controller's shape is fixed by two ratios — the integral corner
//! ω_i = Ki/Kp and the derivative time T_d = Kd/Kp (filter T_f = T_d/10) — taken from a small
//! fixed set scaled to the target T; for each shape the proportional gain is found by
//! bisection (in log Kp) on the *exact* settling time of the closed loop, aiming at 0.995·T
//! (the slow end of the window [0.9·T, T], where the margins are largest) and, if that finds
//! nothing inside the window, at 0.95·T. Every candidate is checked on the exact
//! step metrics and the exact margins (`freq`); among those that meet every limit the one
//! with the largest phase margin wins. When none does, the closest candidate (smallest summed
//! relative violation) is returned with the limit that binds. Everything is deterministic.
//!
//! Why not a coarse grid in Kp: the plant's air-spring resonance is barely damped, so the gain
//! margin of a P loop is K_crit/K and at a 2 s target the 6 dB limit leaves a window of a few
//! per cent in Kp; bisection on the exact settling time lands inside it.

use crate::control::{Form, Pid};
use crate::error::{Error, Result};
use crate::freq::{Margins, margins};
use crate::sim::signal::Signal;
use crate::sim::simulate::{Grid, simulate};
use crate::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use crate::sim::stepinfo::StepInfo;
use crate::sim::{Modes, StepOptions, step_response};
use crate::stability::critical_gain;
use crate::tf::Tf;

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

impl Target {
    /// Check the target.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &str, v: f64, accepted: &str| Error::InvalidParameter {
            name: name.into(),
            value: format!("{v}"),
            accepted: accepted.into(),
        };
        if !(self.settling_time.is_finite() && self.settling_time > 0.0) {
            return Err(bad(
                "target_settle",
                self.settling_time,
                "must be a finite duration > 0",
            ));
        }
        if !(self.overshoot.is_finite() && (0.0..100.0).contains(&self.overshoot)) {
            return Err(bad("overshoot", self.overshoot, "must be in [0, 100) %"));
        }
        if !(self.phase_margin.is_finite() && (0.0..180.0).contains(&self.phase_margin)) {
            return Err(bad(
                "phase_margin",
                self.phase_margin,
                "must be in [0, 180) degrees",
            ));
        }
        if !(self.gain_margin_db.is_finite() && self.gain_margin_db >= 0.0) {
            return Err(bad(
                "gain_margin",
                self.gain_margin_db,
                "must be a finite number >= 0 dB",
            ));
        }
        if !(self.band.is_finite() && self.band > 0.0 && self.band < 0.5) {
            return Err(bad("settle_band", self.band, "must be in (0, 0.5)"));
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

/// Designs the tuner evaluates at most for one plant.
pub const MAX_EVALUATIONS: usize = 5000;

impl StopReason {
    /// As printed and in JSON.
    pub fn describe(self) -> String {
        match self {
            StopReason::Met => "met".into(),
            StopReason::Infeasible { binding } => format!("infeasible: {}", binding.name()),
            StopReason::IterationLimit => format!("iteration limit ({MAX_EVALUATIONS} designs)"),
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
    /// Designs evaluated.
    pub evaluations: usize,
}

/// The evaluator of controllers on one plant: fixed horizon (4·T) and grid (fine enough for
/// the fastest plant or controller mode), so every candidate is judged alike.
pub struct Evaluator<'a> {
    plant: &'a Tf,
    plant_ss: StateSpace,
    target: Target,
    count: std::cell::Cell<usize>,
    /// Resolve only the oscillatory modes (and real ones up to 40/T): for the search, where
    /// a derivative filter's fast real pole would otherwise set the grid. The chosen design is
    /// always re-evaluated with every mode resolved.
    search: bool,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `plant` (proper) and `target`.
    pub fn new(plant: &'a Tf, target: Target) -> Result<Evaluator<'a>> {
        target.validate()?;
        Ok(Evaluator {
            plant,
            plant_ss: StateSpace::from_tf(plant)?,
            target,
            count: std::cell::Cell::new(0),
            search: false,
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

    /// Evaluate one controller.
    pub fn evaluate(&self, pid: &Pid) -> Result<Evaluation> {
        self.count.set(self.count.get() + 1);
        let t = &self.target;
        let cl = self.closed_loop(pid)?;
        let l = pid.tf()?.series(self.plant);
        let channel = l.unity_feedback()?;
        let poles = cl.poles()?;
        let modes = Modes::of(&poles);
        let stable = modes.max_real < 0.0 && !modes.undamped;
        let m = margins(&l)?;
        let horizon = 4.0 * t.settling_time;
        let omega = if self.search {
            poles
                .iter()
                .map(|p| {
                    if p.im.abs() > 1e-3 * p.norm() {
                        p.norm()
                    } else {
                        p.norm().min(40.0 / t.settling_time)
                    }
                })
                .fold(0.0, f64::max)
        } else {
            modes.omega_max
        };
        let samples = self.samples(omega);
        let opts = StepOptions {
            amplitude: 1.0,
            band: t.band,
            t_final: Some(horizon),
            samples: Some(samples),
            resolve: self.search.then_some(omega),
        };
        let step = if stable {
            step_response(&cl, 0, 0, &channel, &opts)?.info
        } else {
            step_response(
                &cl,
                0,
                0,
                &channel,
                &StepOptions {
                    t_final: Some(horizon),
                    samples: Some(2001),
                    ..opts
                },
            )?
            .info
        };
        let mut v = Vec::new();
        if !stable {
            v.push((Limit::Stability, 10.0));
        } else {
            let tset = t.settling_time;
            match step.settling_time {
                Some(ts) if ts > tset => v.push((Limit::TooSlow, (ts - tset) / tset)),
                Some(ts) if ts < 0.9 * tset => v.push((Limit::TooFast, (0.9 * tset - ts) / tset)),
                Some(_) => {}
                None => v.push((Limit::TooSlow, 3.0)),
            }
            let os = step.overshoot.unwrap_or(0.0);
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

    /// The peak |u| (valve voltage) of the closed loop's unit step, on the evaluation grid.
    pub fn peak_control(&self, pid: &Pid, amplitude: f64) -> Result<f64> {
        let cl = self.closed_loop(pid)?;
        let modes = Modes::of(&cl.poles()?);
        let horizon = 4.0 * self.target.settling_time;
        let samples = self.samples(modes.omega_max);
        let tr = simulate(
            &cl,
            &[Signal::step(amplitude), Signal::Zero],
            Grid::new(horizon, samples)?,
            &[2],
        )?;
        Ok(tr.y[0].iter().fold(0.0_f64, |m, v| m.max(v.abs())))
    }

    /// Samples over the 4·T horizon that resolve frequency `omega` (ω·h ≤ 0.25).
    fn samples(&self, omega: f64) -> usize {
        let horizon = 4.0 * self.target.settling_time;
        ((horizon * omega / 0.25).ceil() as usize + 1).clamp(2001, 400_001)
    }

    /// Designs evaluated so far.
    pub fn evaluations(&self) -> usize {
        self.count.get()
    }
}

/// The controller of a shape (ω_i = Ki/Kp, T_d = Kd/Kp) with gain kp.
fn shaped(kp: f64, wi: f64, td: f64) -> Pid {
    Pid {
        kp,
        ki: kp * wi,
        kd: kp * td,
        tf: if td > 0.0 { td / 10.0 } else { 0.0 },
    }
}

/// Tune a controller of `form` for `plant` to `target`.
pub fn tune(plant: &Tf, form: Form, target: Target) -> Result<Tuned> {
    let ev = Evaluator::new(plant, target)?.for_search();
    let t = target.settling_time;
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
    let mut best: Option<Evaluation> = None;
    let mut closest: Option<Evaluation> = None;
    let mut consider = |e: Evaluation| {
        if e.meets() {
            if best
                .as_ref()
                .is_none_or(|b| e.margins.phase_margin > b.margins.phase_margin)
            {
                best = Some(e);
            }
        } else if closest.as_ref().is_none_or(|c| e.score() < c.score()) {
            closest = Some(e);
        }
    };
    let mut exhausted = false;
    'shapes: for &wi_rel in wis {
        for &td_rel in tds {
            if ev.evaluations() >= MAX_EVALUATIONS {
                exhausted = true;
                break 'shapes;
            }
            let (wi, td) = (wi_rel * 4.0 / t, td_rel * t);
            let k_crit = critical_gain(&shaped(1.0, wi, td).tf()?.series(plant))?.gain;
            // An analytic start: a first-order closed loop of time constant T/4 from the plant's
            // velocity gain (integrating plants) or DC gain; the bracket spans 8 decades round
            // it, capped by the critical gain.
            let k0 = match plant.dc_gain() {
                crate::tf::DcGain::Integrating { gain, .. } if gain != 0.0 => {
                    4.0 / (t * gain.abs())
                }
                crate::tf::DcGain::Finite(g) if g != 0.0 => 1.0 / g.abs(),
                _ => 1.0,
            };
            let top = if k_crit.is_finite() {
                k_crit.min(k0 * 1e4)
            } else {
                k0 * 1e4
            };
            // Aim just inside the slow end of the window first (the slowest admissible design
            // has the largest margins), then nearer its middle.
            for aim in [0.995 * t, 0.95 * t] {
                let (mut lo, mut hi) = ((k0 * 1e-4).min(top * 1e-3), top);
                let mut in_window = false;
                for _ in 0..60 {
                    let kp = (lo * hi).sqrt();
                    let e = ev.evaluate(&shaped(kp, wi, td))?;
                    let faster = !e.stable || e.step.settling_time.is_some_and(|ts| ts < aim);
                    if faster {
                        hi = kp;
                    } else {
                        lo = kp;
                    }
                    in_window |= e
                        .step
                        .settling_time
                        .is_some_and(|ts| (0.9 * t..=t).contains(&ts));
                    consider(e);
                    if hi / lo < 1.0 + 2e-4 {
                        break;
                    }
                }
                consider(ev.evaluate(&shaped(lo, wi, td))?);
                if in_window {
                    break;
                }
            }
        }
    }
    let evaluations = ev.evaluations();
    // The chosen design, judged again with every mode resolved: what is reported.
    let exact = Evaluator::new(plant, target)?;
    let chosen = best.or(closest).ok_or_else(|| Error::InvalidParameter {
        name: "plant".into(),
        value: format!("{plant}"),
        accepted: "a plant the tuner can evaluate".into(),
    })?;
    let e = exact.evaluate(&chosen.pid)?;
    let stop = if exhausted {
        StopReason::IterationLimit
    } else if e.meets() {
        StopReason::Met
    } else {
        StopReason::Infeasible {
            binding: e.binding(),
        }
    };
    Ok(Tuned {
        best: e,
        stop,
        evaluations: evaluations + 1,
    })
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
        let ts = r.best.step.settling_time.unwrap();
        assert!((1.8..=2.0).contains(&ts), "{ts}");
        assert!((r.best.pid.kp * ts - 50f64.ln()).abs() < 1e-9 * 50f64.ln());
        assert!((r.best.margins.phase_margin - 90.0).abs() < 1e-9);
        assert!(r.evaluations < MAX_EVALUATIONS);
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
}
