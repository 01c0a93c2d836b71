//! `simulate`: the linear design against the physical system. One loop of one cylinder under
//! one controller, simulated on the linear model (the corrected variant: the exact
//! linearisation of the nonlinear plant at mid-stroke, [`crate::pneumatic::nonlinear`]) and on
//! the nonlinear plant with the controller as it runs on hardware
//! ([`crate::pneumatic::closed_loop`]: output limit, anti-windup, derivative on the
//! measurement, optionally sampled), and an amplitude sweep that shows where the linear
//! design stops holding.
//!
//! - The linear case is the unity-feedback loop C·G of the corrected variant with the same
//!   PID and no voltage limit (the linear design); its step metrics are the core's exact ones
//!   ([`crate::sim::step_response`]).
//! - The nonlinear case's metrics come from its trajectory (`trajectory_metrics`): the
//!   settling time is the last located crossing of the band around the setpoint (an event of
//!   the solver, exact to its tolerance); rise, extremes and peak are read off the solver's
//!   steps with the cubic Hermite interpolant of (y, v = dy/dt), so an extremum between two
//!   steps is found at the root of the interpolant's slope. The nonlinear steady state is the
//!   setpoint (the band is around it): a controller without integral action leaves the
//!   nonlinear loop off the setpoint, reported as not settled.
//! - Any setpoint is a staircase (a step, Fig. 19's pulse train, a profile held row to row).
//!   The linear response to it is the sum of delayed steps, each simulated exactly; the
//!   nonlinear loop is integrated piece by piece, the state carried across each change.
//! - Both are compared on a common uniform grid of [`GRID_POINTS`] points; the nonlinear
//!   trajectory is evaluated there by the same Hermite interpolant.
//! - The nonlinear run is folded as the solver computes it (`record`): each output point
//!   (every accepted step and event) updates the grid samples and the metrics above and is
//!   dropped, so a run's memory is its grid's ([`MAX_T_FINAL`]), not its steps'.
//!
//! The force loop through the contact ([`Loop::Force`] with [`Contact::SpringDamper`]) runs
//! the same way on [`closed_loop::force`]: the nonlinear loop starts in contact at rest under
//! the preload F0 of the parameters' balance, and the setpoint is a force step of `a` N from
//! it (F_ref = F0 + a). The linear loop is the unity loop of K_s·F_c/U of the corrected
//! variant (its reference scaled by K_s), so both traces are the force change F_c − F0, N.
//! Its setpoint, too, is any staircase of force changes from F0: a step, Fig. 19's pulses as
//! a setpoint train (the step height held, doubled during each pulse), or a profile. Its
//! amplitude sweep ([`force_sweep_amplitudes`]) runs in the setpoint's direction from 0.1 N
//! to 1.2 times the limit there: a push past what the supply can press with, or a release
//! past F0, where the contact opens.

use ctrlkit::runtime::{AntiWindup, DerivativeOn, Law, Sampled};
use rayon::prelude::*;
use serde::Serialize;

use super::metrics::{Gains, StepMetrics};
use super::steps::closed_step;
use super::{CylinderPlant, Dimensions};
use crate::control::Pid;
use crate::error::{Error, Param, Result, ScenarioField};
use crate::pneumatic::Cylinder;
use crate::pneumatic::closed_loop::force::ForceLoop;
use crate::pneumatic::closed_loop::{
    self, ClosedLoop, Drive, Measured, PositionLoop, Response, STATES,
};
use crate::pneumatic::loops::{Contact, Loop, closed_with};
use crate::sim::signal::Signal;
use crate::sim::simulate::{Grid, simulate};
use crate::sim::ss::DisturbanceAt;
use crate::sim::{DEFAULT_BAND, StepOptions};
use crate::{Params, Variant};
use ctrlkit::ode::Options;

mod reach;
mod record;
pub use reach::ForceReach;
use record::{Record, StepFold};

/// The longest horizon of the nonlinear simulation, s: its time grows with the horizon (≈ 1 s
/// of CPU at 1000 s on the release build for the tuned 5 mm step), so a longer one is refused
/// before any work rather than run into the solver's step limit.
///
/// Memory bound: a nonlinear run keeps what is written — [`GRID_POINTS`] samples of y, u, P1
/// and P2 on the output grid and, for a step, its metrics, folded as the solver steps
/// (`record::Record`) — and no solver step beyond the current instant's, so its memory does
/// not grow with the horizon or the steps (≈ 8–9 MB peak RSS for the whole command, also for
/// a run that spends the whole step budget [`closed_loop::MAX_STEPS`]); the cases and sweep
/// rows each hold one such run.
pub const MAX_T_FINAL: f64 = 1000.0;

/// The shortest horizon of a nonlinear simulation, s.
pub const MIN_T_FINAL: f64 = 1e-6;
/// Points of the common time grid the models are compared (and plotted, and written) on.
pub const GRID_POINTS: usize = 2001;

/// Amplitudes of the sweep.
pub const SWEEP_AMPLITUDES: usize = 10;

/// Smallest amplitude of the sweep, m (0.01 mm).
pub const SWEEP_SMALLEST: f64 = 1e-5;

/// Largest amplitude of the sweep as a fraction of the half stroke L/2.
pub const SWEEP_LARGEST: f64 = 0.8;

/// Smallest step of the force loop's sweep, N.
pub const FORCE_SWEEP_SMALLEST: f64 = 0.1;

/// Largest step of the force loop's sweep as a fraction of its limit in the step's
/// direction ([`force_sweep_amplitudes`]): past 1 a push asks more than the supply can press
/// with, a release asks the part to pull (the contact opens).
pub const FORCE_SWEEP_LARGEST: f64 = 1.2;

/// The relative metric difference beyond which the linear design no longer holds.
pub const HOLDS_WITHIN: f64 = 0.1;

/// Which models to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Models {
    /// The linear loop only.
    Linear,
    /// The nonlinear loop only.
    Nonlinear,
    /// Both, compared (and the amplitude sweep).
    Both,
}

/// The setpoint r(t), m from mid-stroke (position loop).
#[derive(Debug, Clone, PartialEq)]
pub enum Setpoint {
    /// A step of this height at t = 0.
    Step(f64),
    /// A step of `amplitude` at t = 0 plus pulses of the same height with Fig. 19's timing.
    Pulses {
        /// Step and pulse height.
        amplitude: f64,
        /// Pulse period, s.
        period: f64,
        /// Pulse width, fraction of the period.
        width: f64,
        /// Start of the first pulse, s.
        delay: f64,
    },
    /// A profile: (time, setpoint) rows, times strictly ascending from ≥ 0, each value held
    /// until the next row's time (zero before the first).
    Profile(Vec<(f64, f64)>),
}

impl Setpoint {
    /// Fig. 19's pulse train ([`crate::disturbance::Scenario::default`]) with height `a`.
    pub fn fig19(a: f64) -> Setpoint {
        let s = crate::disturbance::Scenario::default();
        Setpoint::Pulses {
            amplitude: a,
            period: s.period,
            width: s.width,
            delay: s.delay,
        }
    }

    /// The setpoint as a staircase up to `t_final`: (time, value) from t = 0, value held to
    /// the next time; consecutive equal values merged.
    pub fn staircase(&self, t_final: f64) -> Vec<(f64, f64)> {
        let mut s: Vec<(f64, f64)> = match self {
            Setpoint::Step(a) => vec![(0.0, *a)],
            Setpoint::Pulses {
                amplitude,
                period,
                width,
                delay,
            } => {
                let mut v = vec![(0.0, *amplitude)];
                let mut k = 0.0;
                while delay + k * period < t_final && k < 1e5 {
                    let t = delay + k * period;
                    v.push((t, 2.0 * amplitude));
                    v.push((t + width * period, *amplitude));
                    k += 1.0;
                }
                v
            }
            Setpoint::Profile(rows) => {
                let mut v = vec![(0.0, 0.0)];
                v.extend(rows.iter().copied());
                v
            }
        };
        s.retain(|&(t, _)| t < t_final);
        let mut out: Vec<(f64, f64)> = Vec::with_capacity(s.len());
        for (t, r) in s {
            match out.last_mut() {
                Some(last) if last.0 == t => last.1 = r,
                Some(last) if last.1 == r => {}
                _ => out.push((t, r)),
            }
        }
        out
    }

    /// The step height, for a step.
    pub fn step(&self) -> Option<f64> {
        match self {
            Setpoint::Step(a) => Some(*a),
            _ => None,
        }
    }

    /// Whether the setpoint's largest value (the step, the pulse height, the profile row of
    /// largest |r|) is ≥ 0: the direction of the force loop's sweep.
    pub fn pushes(&self) -> bool {
        match self {
            Setpoint::Step(a) | Setpoint::Pulses { amplitude: a, .. } => *a >= 0.0,
            Setpoint::Profile(rows) => {
                rows.iter()
                    .fold((0.0, 0.0), |m: (f64, f64), r| {
                        if r.1.abs() > m.0 { (r.1.abs(), r.1) } else { m }
                    })
                    .1
                    >= 0.0
            }
        }
    }

    /// The largest |r|.
    fn largest(&self) -> f64 {
        match self {
            Setpoint::Step(a) => a.abs(),
            Setpoint::Pulses { amplitude, .. } => 2.0 * amplitude.abs(),
            Setpoint::Profile(rows) => rows.iter().fold(0.0, |m, r| m.max(r.1.abs())),
        }
    }
}

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// The cylinder.
    pub cylinder: Cylinder,
    /// The loop: [`Loop::Position`], or [`Loop::Force`] through the contact.
    pub loop_kind: Loop,
    /// Which models.
    pub models: Models,
    /// The setpoint.
    pub setpoint: Setpoint,
    /// The controller's gains.
    pub pid: Pid,
    /// The nonlinear loop's anti-windup.
    pub anti_windup: AntiWindup,
    /// Sample rate of the nonlinear loop's controller, Hz (`None`: continuous).
    pub rate_hz: Option<f64>,
    /// The nonlinear solver's relative tolerance.
    pub rtol: f64,
    /// The horizon, s.
    pub t_final: f64,
    /// Run the amplitude sweep (with [`Models::Both`]).
    pub sweep: bool,
    /// The horizon of each step of the sweep, s (a step's horizon, also when the setpoint
    /// is a pulse train or a profile).
    pub sweep_t_final: f64,
}

/// The largest sample rate accepted, Hz.
pub const MAX_RATE_HZ: f64 = 1e6;

impl Spec {
    /// Check the spec: setpoints of the position loop inside the stroke, a positive horizon, a
    /// rate in (0, 1 MHz] whose samples over the horizon fit the solver's step budget, a
    /// tolerance in (0, 1).
    /// For the force loop: through the contact, a finite non-zero step or pulse height, or a
    /// finite profile (a setpoint below −F0 is a result, the contact opening, not an error).
    pub fn validate(&self) -> Result<()> {
        let force = match self.loop_kind {
            Loop::Position => false,
            Loop::Force(Contact::SpringDamper) => true,
            Loop::Force(Contact::None) => {
                return Err(Error::invalid(
                    Param::Scenario(ScenarioField::Reference),
                    "force without contact",
                    "the nonlinear force loop acts through the contact spring-damper",
                ));
            }
        };
        let finite = match &self.setpoint {
            Setpoint::Step(a) | Setpoint::Pulses { amplitude: a, .. } => a.is_finite() && *a != 0.0,
            Setpoint::Profile(rows) => rows.iter().all(|r| r.0.is_finite() && r.1.is_finite()),
        };
        if force && !finite {
            return Err(Error::invalid(
                Param::Scenario(ScenarioField::Reference),
                crate::error::number(self.setpoint.largest()),
                "the force loop takes a finite, non-zero force step (N) or finite profile rows",
            ));
        }
        let h = self.cylinder.stroke() / 2.0;
        let r = self.setpoint.largest();
        let inside = r.is_finite() && r < h;
        if !force && !inside {
            return Err(Error::invalid(
                Param::Scenario(ScenarioField::Reference),
                crate::error::number(r),
                format!(
                    "the setpoint must stay inside the stroke: |r| < L/2 = {} mm",
                    crate::error::number(h * 1e3)
                ),
            ));
        }
        // Below a microsecond the horizon is shorter than anything the valve and the piston
        // do (5e-324 s reached the solver, which failed: "stop time is at the current state
        // time").
        let ok = |t: f64| t.is_finite() && (MIN_T_FINAL..=MAX_T_FINAL).contains(&t);
        if !(ok(self.t_final) && ok(self.sweep_t_final)) {
            let bad = if ok(self.t_final) {
                self.sweep_t_final
            } else {
                self.t_final
            };
            return Err(Error::invalid(
                Param::Scenario(ScenarioField::TFinal),
                format!("{} s", crate::error::rounded(bad)),
                format!(
                    "a duration in [{MIN_T_FINAL:e}, {MAX_T_FINAL}] s (the nonlinear solver's time grows with the horizon)"
                ),
            ));
        }
        self.check_samples()
    }
}

impl Spec {
    /// Refuses a sampled controller whose samples over the longest horizon that runs exceed
    /// the solver's step budget ([`closed_loop::MAX_STEPS`]): each sample instant is a
    /// solver step, so such a run can only fail, after spending the whole budget.
    fn check_samples(&self) -> Result<()> {
        let Some(f) = self.rate_hz else {
            return Ok(());
        };
        let sweep = self.sweep && self.models == Models::Both;
        let t = if sweep {
            self.t_final.max(self.sweep_t_final)
        } else {
            self.t_final
        };
        let budget = closed_loop::MAX_STEPS as f64;
        if f * t <= budget {
            return Ok(());
        }
        Err(Error::invalid(
            Param::Scenario(ScenarioField::TFinal),
            format!("{} s", crate::error::number(t)),
            format!(
                "with the controller sampled at {} Hz that is {} samples, each a solver step; accepted: rate·horizon ≤ {} (the solver's step budget), here a horizon ≤ {} s",
                crate::error::number(f),
                crate::error::number((f * t).round()),
                closed_loop::MAX_STEPS,
                crate::error::number(budget / f)
            ),
        ))
    }
}

/// A trajectory on the common grid (not serialised).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trace {
    /// Times, s.
    pub t: Vec<f64>,
    /// Setpoint r, m.
    pub r: Vec<f64>,
    /// Position y, m.
    pub y: Vec<f64>,
    /// Valve voltage u, V (unlimited for the linear loop).
    pub u: Vec<f64>,
    /// Chamber pressures P1, P2, Pa (nonlinear only).
    pub p: Option<(Vec<f64>, Vec<f64>)>,
}

/// One simulated case (docs/json.md, `simulate`).
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    /// What it is, in words.
    pub label: String,
    /// `linear` or `nonlinear`.
    pub model: &'static str,
    /// `position` (or `force`).
    #[serde(rename = "loop")]
    pub loop_name: &'static str,
    /// The cylinder, mm.
    #[serde(flatten)]
    pub dims: Dimensions,
    /// Step metrics (a step setpoint only).
    pub step_info: Option<StepMetrics>,
    /// Time the valve voltage was held at ±u_max, s (nonlinear; the linear design has no
    /// limit: `null`).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub saturated_s: Option<f64>,
    /// Time the linear design's voltage exceeds ±u_max, s (linear only).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub beyond_limit_s: Option<f64>,
    /// Largest |u|, V.
    #[serde(serialize_with = "crate::num::f64")]
    pub peak_voltage: f64,
    /// Whether the piston reached an end stop (nonlinear).
    pub hit_end_stop: Option<bool>,
    /// Whether the contact opened (force loop; `null` for the position loop): nonlinear, the
    /// located F_c = 0 after contact; linear, whether F0 + ΔF goes negative on the grid (the
    /// linear design would pull on the part).
    pub contact_opened: Option<bool>,
    /// Largest P1 and P2, MPa (nonlinear).
    #[serde(serialize_with = "opt_vec")]
    pub peak_pressure_mpa: Option<Vec<f64>>,
    /// Air drawn from the supply, kg (nonlinear).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub air_mass_kg: Option<f64>,
    /// Largest |y_nonlinear − y_linear| on the common grid, m (both models).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub max_abs_difference: Option<f64>,
    /// The solver's accepted steps (nonlinear).
    pub solver_steps: Option<usize>,
    /// The trajectory on the common grid.
    #[serde(skip)]
    pub trace: Trace,
}

/// The relative differences of one sweep amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Differences {
    /// |t_s,nl − t_s,lin| / t_s,lin (+∞ when one does not settle).
    #[serde(serialize_with = "crate::num::f64")]
    pub settling_time: f64,
    /// |t_r,nl − t_r,lin| / t_r,lin.
    #[serde(serialize_with = "crate::num::f64")]
    pub rise_time: f64,
    /// |overshoot_nl − overshoot_lin| in percentage points / 100.
    #[serde(serialize_with = "crate::num::f64")]
    pub overshoot: f64,
    /// max |y_nl − y_lin| / |A| on the common grid.
    #[serde(serialize_with = "crate::num::f64")]
    pub trajectory: f64,
}

/// One amplitude of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepRow {
    /// Step amplitude, m (position loop) or N (force loop, a release: negative).
    #[serde(serialize_with = "crate::num::f64")]
    pub amplitude: f64,
    /// Step amplitude, mm (position loop; `None` for the force loop).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub amplitude_mm: Option<f64>,
    /// Linear step metrics.
    pub linear: StepMetrics,
    /// Nonlinear step metrics.
    pub nonlinear: StepMetrics,
    /// The largest of [`Differences`].
    #[serde(serialize_with = "crate::num::f64")]
    pub difference: f64,
    /// Each difference.
    pub differences: Differences,
    /// Saturated time of the nonlinear run, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub saturated_s: f64,
    /// Whether the nonlinear run hit an end stop.
    pub hit_end_stop: bool,
    /// Whether the nonlinear run's contact opened (force loop; left out for the position
    /// loop).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_opened: Option<bool>,
}

/// The outcome of [`simulate_loop`].
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// The gains used.
    pub pid: Gains,
    /// The horizon, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub t_final: f64,
    /// Controller sample rate, Hz (`null`: continuous).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub rate_hz: Option<f64>,
    /// The valve voltage limit u_max, V.
    #[serde(serialize_with = "crate::num::f64")]
    pub voltage_limit: f64,
    /// The horizon of each step of the sweep, s.
    #[serde(serialize_with = "crate::num::f64")]
    pub sweep_t_final: f64,
    /// The cases, linear first.
    pub cases: Vec<Case>,
    /// The sweep, ascending amplitude (empty unless both models and the sweep ran).
    pub amplitude_sweep: Vec<SweepRow>,
    /// The first sweep amplitude whose difference exceeds [`HOLDS_WITHIN`], m (or N).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub linear_fails_from: Option<f64>,
    /// The same, mm (position loop; `None` for the force loop).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub linear_fails_from_mm: Option<f64>,
    /// The threshold, [`HOLDS_WITHIN`].
    #[serde(serialize_with = "crate::num::f64")]
    pub threshold: f64,
    /// The force loop's reach and accepted steps ([`ForceReach`]; `None` for the position
    /// loop).
    pub force_reach: Option<ForceReach>,
    /// Whether some value of the force setpoint is beyond the reach (the cylinder cannot
    /// hold it: the run shows the saturation; `None` for the position loop).
    pub beyond_reach: Option<bool>,
}

/// The common grid of a horizon: the times of the linear simulation's grid.
fn grid_times(t_final: f64) -> Result<Vec<f64>> {
    let g = Grid::new(t_final, GRID_POINTS)?;
    Ok((0..GRID_POINTS).map(|k| g.time(k)).collect())
}

/// Simulate the spec: the cases it asks for and, for both models, the amplitude sweep.
pub fn simulate_loop(params: &Params, spec: &Spec) -> Result<Outcome> {
    spec.validate()?;
    let reach = match spec.loop_kind {
        Loop::Force(_) => Some(ForceReach::of(params, &spec.cylinder)),
        Loop::Position => None,
    };
    if let Some(r) = &reach {
        check_reach(r, &spec.setpoint)?;
    }
    let plant = CylinderPlant::build(params, spec.cylinder, Variant::Corrected)?;
    let want_lin = spec.models != Models::Nonlinear;
    let want_nl = spec.models != Models::Linear;
    let sweep = spec.sweep && spec.models == Models::Both;
    let ((lin, nl), rows) = rayon::join(
        || {
            rayon::join(
                || {
                    want_lin
                        .then(|| linear_case(params, &plant, spec))
                        .transpose()
                },
                || {
                    want_nl
                        .then(|| nonlinear_case(params, &plant, spec))
                        .transpose()
                },
            )
        },
        || -> Result<Vec<SweepRow>> {
            if sweep {
                amplitude_sweep(params, &plant, spec)
            } else {
                Ok(Vec::new())
            }
        },
    );
    let (lin, mut nl, rows) = (lin?, nl?, rows?);
    if let (Some(l), Some(n)) = (&lin, &mut nl) {
        n.max_abs_difference = Some(max_diff(&l.trace.y, &n.trace.y));
    }
    let first = rows
        .iter()
        .find(|r| r.difference > HOLDS_WITHIN)
        .map(|r| r.amplitude);
    Ok(Outcome {
        pid: Gains::from(&spec.pid),
        t_final: spec.t_final,
        rate_hz: spec.rate_hz,
        voltage_limit: params.voltage_limit(),
        sweep_t_final: spec.sweep_t_final,
        cases: lin.into_iter().chain(nl).collect(),
        amplitude_sweep: rows,
        linear_fails_from: first,
        linear_fails_from_mm: first
            .filter(|_| spec.loop_kind == Loop::Position)
            .map(super::mm),
        threshold: HOLDS_WITHIN,
        force_reach: reach,
        beyond_reach: reach.map(|r| setpoint_values(&spec.setpoint).any(|a| r.beyond(a))),
    })
}

/// Every value the setpoint takes (the step; the step and the pulses' 2 × it; each profile
/// row).
fn setpoint_values(s: &Setpoint) -> Box<dyn Iterator<Item = f64> + '_> {
    match s {
        Setpoint::Step(a) => Box::new(std::iter::once(*a)),
        Setpoint::Pulses { amplitude, .. } => Box::new([*amplitude, 2.0 * amplitude].into_iter()),
        Setpoint::Profile(rows) => Box::new(rows.iter().map(|r| r.1)),
    }
}

/// Refuses a force setpoint with a value outside the reach's accepted range, naming it.
pub fn check_reach(reach: &ForceReach, s: &Setpoint) -> Result<()> {
    match s {
        Setpoint::Step(a) => reach.check(*a, "the step"),
        Setpoint::Pulses { amplitude, .. } => {
            reach.check(*amplitude, "the step")?;
            reach.check(2.0 * amplitude, "the pulses, 2 × the step")
        }
        Setpoint::Profile(rows) => rows
            .iter()
            .enumerate()
            .try_for_each(|(i, r)| reach.check(r.1, &format!("profile row {}", i + 1))),
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

fn label(spec: &Spec, model: &str, p: &CylinderPlant) -> String {
    let d = p.dims;
    let ctrl = match (model, spec.rate_hz) {
        ("linear", _) => "continuous PID, no voltage limit".to_string(),
        (_, None) => "continuous PID limited to ±u_max".to_string(),
        (_, Some(f)) => format!(
            "PID sampled at {} Hz limited to ±u_max",
            crate::error::number(f)
        ),
    };
    format!(
        "{model} {} loop, D = {} mm, d = {} mm, L = {} mm, {} ({ctrl})",
        spec.loop_kind.name(),
        d.bore_mm,
        d.rod_mm,
        d.stroke_mm,
        if model == "linear" {
            "corrected variant (the nonlinear model linearised at mid-stroke)"
        } else {
            "nonlinear plant (Eq. 2–19)"
        }
    )
}

/// The reference scale of loop `l`: 1 for the position loop, K_s (V/N) for the force loop
/// through the contact, whose unity loop runs on K_s·F (module docs).
fn reference_scale(plant: &CylinderPlant, l: Loop) -> f64 {
    match l {
        Loop::Force(Contact::SpringDamper) => plant.plant.contact.sensor_gain,
        _ => 1.0,
    }
}

/// The linear loop `l`'s response to the staircase on the common grid: outputs y (m, or N
/// for the force loop) and u.
fn linear_trace(
    plant: &CylinderPlant,
    l: Loop,
    pid: &Pid,
    stairs: &[(f64, f64)],
    t_final: f64,
) -> Result<Trace> {
    let lp = closed_with(&plant.plant, l, Some(pid), DisturbanceAt::Output)?;
    let ks = reference_scale(plant, l);
    let grid = Grid::new(t_final, GRID_POINTS)?;
    let t = grid_times(t_final)?;
    let mut y = vec![0.0; GRID_POINTS];
    let mut u = vec![0.0; GRID_POINTS];
    let mut prev = 0.0;
    for &(t0, r) in stairs {
        let step = Signal::Step {
            amplitude: ks * (r - prev),
            delay: t0,
        };
        prev = r;
        let tr = simulate(&lp.system, &[step, Signal::Zero], grid, &[0, 2])?;
        for (acc, v) in y.iter_mut().zip(&tr.y()[0]) {
            *acc += v / ks;
        }
        for (acc, v) in u.iter_mut().zip(&tr.y()[1]) {
            *acc += v;
        }
    }
    Ok(Trace {
        r: t.iter().map(|&x| stair_value(stairs, x)).collect(),
        t,
        y,
        u,
        p: None,
    })
}

/// The staircase's value at `t` (zero before its first time).
fn stair_value(stairs: &[(f64, f64)], t: f64) -> f64 {
    let k = stairs.partition_point(|s| s.0 <= t);
    if k == 0 { 0.0 } else { stairs[k - 1].1 }
}

fn linear_case(params: &Params, plant: &CylinderPlant, spec: &Spec) -> Result<Case> {
    let stairs = spec.setpoint.staircase(spec.t_final);
    let trace = linear_trace(plant, spec.loop_kind, &spec.pid, &stairs, spec.t_final)?;
    let step_info = match spec.setpoint.step() {
        Some(a) => Some(linear_metrics(plant, spec.loop_kind, &spec.pid, a)?),
        None => None,
    };
    let umax = params.voltage_limit();
    // The linear force is F0 + ΔF: a real contact opens where it would go negative.
    let contact_opened = match spec.loop_kind {
        Loop::Force(_) => {
            let f0 = crate::pneumatic::operating::held_force(params, &spec.cylinder);
            Some(trace.y.iter().any(|df| f0 + df < 0.0))
        }
        Loop::Position => None,
    };
    let dt = spec.t_final / (GRID_POINTS - 1) as f64;
    let beyond = trace.u.iter().filter(|u| u.abs() > umax).count() as f64 * dt;
    Ok(Case {
        label: label(spec, "linear", plant),
        model: "linear",
        loop_name: spec.loop_kind.name(),
        dims: plant.dims,
        step_info,
        saturated_s: None,
        beyond_limit_s: Some(beyond),
        peak_voltage: trace.u.iter().fold(0.0, |m, u| m.max(u.abs())),
        hit_end_stop: None,
        contact_opened,
        peak_pressure_mpa: None,
        air_mass_kg: None,
        max_abs_difference: None,
        solver_steps: None,
        trace,
    })
}

/// The exact step metrics of the linear loop `l` for a step of `a` (m, or N for the force
/// loop: the unity loop's output per reference is the same in N as in V).
fn linear_metrics(plant: &CylinderPlant, l: Loop, pid: &Pid, a: f64) -> Result<StepMetrics> {
    let opts = StepOptions {
        amplitude: a,
        samples: Some(2),
        t_final: Some(1.0),
        ..StepOptions::default()
    };
    let r = closed_step(plant, l, Some(pid), &opts)?;
    Ok(StepMetrics::from(&r.info))
}

/// A nonlinear run, pieces joined: its grid samples and step metrics folded step by step
/// ([`Record`]: the memory is the grid's, not the solver steps'), and its facts.
#[derive(Debug, Clone)]
struct NlRun {
    record: Record,
    saturated_s: f64,
    hit_end_stop: bool,
    peak: (f64, f64),
    air_mass_kg: f64,
    settling_time: Option<f64>,
    steps: usize,
}

fn drive(params: &Params, spec: &Spec) -> Result<Drive> {
    let u = params.voltage_limit();
    let law = Law::new(spec.pid, -u, u, spec.anti_windup, DerivativeOn::Measurement)?;
    Ok(match spec.rate_hz {
        None => Drive::Continuous(law),
        Some(f) => Drive::Sampled(Sampled::new(law, 1.0 / f, [0.0, 0.0])?),
    })
}

/// The nonlinear loop of the spec on the staircase (values relative to the output at
/// rest: the position from mid-stroke, the force from the preload F0): the run and, for the
/// force loop, whether the contact opened.
fn nonlinear_run(
    params: &Params,
    spec: &Spec,
    stairs: &[(f64, f64)],
) -> Result<(NlRun, Option<bool>)> {
    let drive = drive(params, spec)?;
    let opts = closed_loop::options(scaled_rtol(spec, stairs));
    match spec.loop_kind {
        Loop::Position => {
            let sys = PositionLoop::new(params, spec.cylinder, drive, 0.0);
            let piece =
                |s: &mut PositionLoop, x: &[f64; STATES], t: f64, o: &Options, rec: &mut Record| {
                    Ok((closed_loop::simulate_observed(s, x, t, o, rec)?, false))
                };
            let (run, _) = piecewise(params, sys, spec, stairs, &opts, piece)?;
            Ok((run, None))
        }
        Loop::Force(_) => {
            let sys = ForceLoop::new(params, spec.cylinder, drive, 0.0);
            let piece =
                |s: &mut ForceLoop, x: &[f64; STATES], t: f64, o: &Options, rec: &mut Record| {
                    closed_loop::force::simulate_observed(s, x, t, o, rec)
                };
            let (run, opened) = piecewise(params, sys, spec, stairs, &opts, piece)?;
            Ok((run, Some(opened)))
        }
    }
}

/// The size of step at which the requested tolerance holds the metrics to ≈ 1e-6: 1 mm for
/// the position loop, 100 N for the force loop.
const TOLERANCE_STEP: (f64, f64) = (1e-3, 100.0);

/// The solver's relative tolerance for a staircase: `spec.rtol` for steps of
/// [`TOLERANCE_STEP`] and above, tightened in proportion below (at most 1e4×, not below
/// 1e-13). The states are absolute (pressures ≈ 5e5 Pa, positions from mid-stroke), so a
/// step 100× smaller is a response 100× smaller against the same tolerance: the 0.01 mm
/// step's settling time moved by 1e-4 between rtol 1e-7 and 1e-10.
fn scaled_rtol(spec: &Spec, stairs: &[(f64, f64)]) -> f64 {
    let size = stairs.iter().fold(0.0_f64, |m, s| m.max(s.1.abs()));
    let reference = match spec.loop_kind {
        Loop::Position => TOLERANCE_STEP.0,
        Loop::Force(_) => TOLERANCE_STEP.1,
    };
    let factor = (size / reference).clamp(1.0 / TIGHTEN_MAX, 1.0);
    (spec.rtol * factor).max(1e-13)
}

/// How far [`scaled_rtol`] tightens the tolerance at most.
const TIGHTEN_MAX: f64 = 1e4;

/// The smallest step (the pulses' height, a profile's largest row) accepted, m for the
/// position loop and N for the force loop: the smallest whose tolerance the solver (`scaled_rtol`) still
/// tightens in proportion, 1e-4 mm and 0.01 N. Below it the tolerance stays put while the
/// response shrinks, and the metrics degrade into rounding noise (at the default --rtol: 4e-4
/// relative at 1e-7 mm, 0.7 % at 1e-8 mm, a 1e-12 mm step "overshooting" 317 %; 1 % at
/// 1e-7 N); at it they equal the linear model's (a small step is linear) to 1e-5 (position)
/// and 2e-5 (force, the loop's own nonlinearity: 1.7e-3 at 1 N).
pub const SMALLEST_STEP: (f64, f64) = (
    TOLERANCE_STEP.0 / TIGHTEN_MAX,
    TOLERANCE_STEP.1 / TIGHTEN_MAX,
);

/// The loop `sys` on the staircase, piece by piece, the state carried across each change.
/// The setpoint of each piece is the output at rest before [`ClosedLoop::initial_state`]
/// (y = 0; the held force) plus the stair; the run's y is the output's change from its
/// initial value and v its rate (dy/dt, or dF_c/dt). `piece` integrates the loop from a
/// state over a duration with options: its response, solution and whether the contact
/// opened. The solver's step limit `opts.max_steps` is the whole run's budget, shared by its
/// pieces (a profile of many rows gets no more steps than a step), so the run's cost is
/// bounded whatever the setpoint.
fn piecewise<M: Measured>(
    params: &Params,
    mut sys: ClosedLoop<M>,
    spec: &Spec,
    stairs: &[(f64, f64)],
    opts: &Options,
    piece: impl Fn(
        &mut ClosedLoop<M>,
        &[f64; STATES],
        f64,
        &Options,
        &mut Record,
    ) -> Result<(Response, bool)>,
) -> Result<(NlRun, bool)> {
    let first = stairs
        .first()
        .map_or(0.0, |s| if s.0 == 0.0 { s.1 } else { 0.0 });
    let base = sys.start;
    sys.setpoint = base + first;
    let mut x = sys.initial_state(params);
    let offset = sys.start;
    let mut run = NlRun {
        record: Record::new(grid_times(spec.t_final)?, spec.setpoint.step(), offset),
        saturated_s: 0.0,
        hit_end_stop: false,
        peak: (0.0, 0.0),
        air_mass_kg: 0.0,
        settling_time: None,
        steps: 0,
    };
    let mut opened = false;
    let mut ends: Vec<f64> = stairs.iter().map(|s| s.0).filter(|&t| t > 0.0).collect();
    ends.push(spec.t_final);
    let mut start = 0.0;
    let mut prev_r = 0.0;
    for end in ends {
        let r = stair_value(stairs, start);
        sys.setpoint = base + r;
        if start > 0.0 {
            sys.start = base + prev_r;
        }
        prev_r = r;
        if run.steps >= opts.max_steps {
            return Err(budget_spent(
                start,
                x.to_vec(),
                opts.max_steps,
                spec.t_final,
            ));
        }
        let left = Options {
            max_steps: opts.max_steps - run.steps,
            ..opts.clone()
        };
        run.record.piece(start);
        let (resp, o) = piece(&mut sys, &x, end - start, &left, &mut run.record)
            .map_err(|e| in_run(e, start, opts.max_steps, spec.t_final))?;
        run.saturated_s += resp.saturated_s;
        run.hit_end_stop |= resp.hit_end_stop;
        run.peak.0 = run.peak.0.max(resp.peak_pressure.0);
        run.peak.1 = run.peak.1.max(resp.peak_pressure.1);
        run.air_mass_kg = resp.air_mass_kg;
        run.settling_time = resp.settling_time.map(|t| t + start);
        run.steps += resp.stats.steps;
        opened |= o;
        x.copy_from_slice(&resp.x_end);
        start = end;
    }
    run.record.finish();
    Ok((run, opened))
}

/// The run's step budget `max` spent at `t` (s, in `state`) before `t_final`.
fn budget_spent(t: f64, state: Vec<f64>, max: usize, t_final: f64) -> Error {
    ctrlkit::Error::Numerical(ctrlkit::error::NumericalError::SolverFailed {
        t,
        state,
        why: format!(
            "step limit of {max} for the whole run reached before t_final = {} s",
            crate::error::number(t_final)
        ),
    })
    .into()
}

/// A piece's solver failure as the run's: its time from the run's start (the piece began at
/// `start`), a spent step limit as the run's budget `max`.
fn in_run(e: Error, start: f64, max: usize, t_final: f64) -> Error {
    use ctrlkit::error::NumericalError;
    match e {
        Error::Core(ctrlkit::Error::Numerical(NumericalError::SolverFailed { t, state, why })) => {
            if why.starts_with("step limit") {
                budget_spent(start + t, state, max, t_final)
            } else {
                ctrlkit::Error::Numerical(NumericalError::SolverFailed {
                    t: start + t,
                    state,
                    why,
                })
                .into()
            }
        }
        other => other,
    }
}

fn nonlinear_case(params: &Params, plant: &CylinderPlant, spec: &Spec) -> Result<Case> {
    let stairs = spec.setpoint.staircase(spec.t_final);
    let (run, contact_opened) = nonlinear_run(params, spec, &stairs)?;
    let t = grid_times(spec.t_final)?;
    let step_info = run
        .record
        .step
        .as_ref()
        .map(|s| trajectory_metrics(s, run.settling_time, DEFAULT_BAND));
    let peak_voltage = run.record.peak_voltage;
    let samples = run.record.samples;
    Ok(Case {
        label: label(spec, "nonlinear", plant),
        model: "nonlinear",
        loop_name: spec.loop_kind.name(),
        dims: plant.dims,
        step_info,
        saturated_s: Some(run.saturated_s),
        beyond_limit_s: None,
        peak_voltage,
        hit_end_stop: Some(run.hit_end_stop),
        contact_opened,
        peak_pressure_mpa: Some(vec![run.peak.0 / 1e6, run.peak.1 / 1e6]),
        air_mass_kg: Some(run.air_mass_kg),
        max_abs_difference: None,
        solver_steps: Some(run.steps),
        trace: Trace {
            r: t.iter().map(|&x| stair_value(&stairs, x)).collect(),
            t,
            y: samples.y,
            u: samples.u,
            p: Some((samples.p1, samples.p2)),
        },
    })
}

/// The cubic Hermite interpolant of (y, v) on [t0, t1] at `t`.
fn hermite(t0: f64, t1: f64, y: (f64, f64), v: (f64, f64), t: f64) -> f64 {
    let h = t1 - t0;
    let s = (t - t0) / h;
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * y.0
        + (s3 - 2.0 * s2 + s) * h * v.0
        + (-2.0 * s3 + 3.0 * s2) * y.1
        + (s3 - s2) * h * v.1
}

/// The slope of [`hermite`] at `t`.
fn hermite_slope(t0: f64, t1: f64, y: (f64, f64), v: (f64, f64), t: f64) -> f64 {
    let h = t1 - t0;
    let s = (t - t0) / h;
    let s2 = s * s;
    ((6.0 * s2 - 6.0 * s) * (y.0 - y.1)) / h
        + (3.0 * s2 - 4.0 * s + 1.0) * v.0
        + (3.0 * s2 - 2.0 * s) * v.1
}

/// Step metrics of a nonlinear step from its trajectory (module docs), folded over the run
/// ([`StepFold`], of the step height a) with its settling time: the definitions of
/// [`crate::sim::stepinfo`] with y_final = the setpoint a, y(0) = 0.
fn trajectory_metrics(fold: &StepFold, settling_time: Option<f64>, band: f64) -> StepMetrics {
    let a = fold.a();
    let (t10, t90) = (fold.t10, fold.t90);
    let rise = t10.zip(t90).map(|(x, y)| y - x);
    let settled = settling_time.is_some();
    let (smin, smax) = match &fold.after {
        Some(e) => (Some(e.lo.0), Some(e.hi.0)),
        None => (None, None),
    };
    let none = (f64::INFINITY, 0.0);
    let ((lo, tlo), (hi, thi)) = fold
        .all
        .map_or((none, (f64::NEG_INFINITY, 0.0)), |e| (e.lo, e.hi));
    let (zmax, zmin) = if a > 0.0 {
        (hi / a, lo / a)
    } else {
        (lo / a, hi / a)
    };
    let (peak, peak_time) = if hi.abs() >= lo.abs() {
        (hi.abs(), thi)
    } else {
        (lo.abs(), tlo)
    };
    StepMetrics {
        rise_time: rise,
        settling_time,
        settling_min: smin,
        settling_max: smax,
        overshoot: t90.map(|_| 100.0 * (zmax - 1.0).max(0.0)),
        undershoot: t90.map(|_| 100.0 * (-zmin).max(0.0)),
        peak: Some(peak),
        peak_time: Some(peak_time),
        steady_state: settled.then_some(a),
        settled,
        not_settled: (!settled).then_some("not settled within the simulated horizon"),
        band,
    }
}

/// The amplitudes of the sweep: [`SWEEP_AMPLITUDES`] geometrically spaced from
/// [`SWEEP_SMALLEST`] to [`SWEEP_LARGEST`]·L/2.
pub fn sweep_amplitudes(c: &Cylinder) -> Vec<f64> {
    let (a, b) = (SWEEP_SMALLEST, SWEEP_LARGEST * c.stroke() / 2.0);
    let n = SWEEP_AMPLITUDES;
    (0..n)
        .map(|k| a * (b / a).powf(k as f64 / (n - 1) as f64))
        .collect()
}

/// |b − a|/|a|: 0 when both are absent or both zero, +∞ when only one exists (or a = 0 ≠ b).
fn rel(a: Option<f64>, b: Option<f64>) -> f64 {
    let (Some(x), Some(y)) = (a, b) else {
        return if a.is_none() && b.is_none() {
            0.0
        } else {
            f64::INFINITY
        };
    };
    if x != 0.0 {
        (y - x).abs() / x.abs()
    } else if y == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// The force loop's sweep: [`SWEEP_AMPLITUDES`] steps geometrically spaced in size from
/// [`FORCE_SWEEP_SMALLEST`] to [`FORCE_SWEEP_LARGEST`] times the limit in their direction
/// (N), the [`ForceReach`]: pushes (`push`) up to the supply's headroom (Ps − Pa)·A1 − F0
/// (P1 = Ps, P2 = Pa at rest), releases (negative) down to the contact opening at −F0, each
/// or the stroke's Ke·L/2 if smaller. Both ends are the
/// physical limits of the force a pneumatic cylinder can put on the part; the valve's
/// voltage limit is far: a P controller of Kp on the K_s sensor asks Kp·K_s·ΔF volts.
pub fn force_sweep_amplitudes(params: &Params, c: &Cylinder, push: bool) -> Vec<f64> {
    let reach = ForceReach::of(params, c);
    let (limit, sign) = if push {
        (reach.push_n, 1.0)
    } else {
        (reach.release_n, -1.0)
    };
    let (a, b) = (FORCE_SWEEP_SMALLEST, FORCE_SWEEP_LARGEST * limit);
    let n = SWEEP_AMPLITUDES;
    (0..n)
        .map(|k| sign * a * (b / a).powf(k as f64 / (n - 1) as f64))
        .collect()
}

/// The amplitudes of the spec's loop: [`sweep_amplitudes`], or [`force_sweep_amplitudes`]
/// in the direction of the setpoint ([`Setpoint::pushes`]).
fn amplitudes(params: &Params, spec: &Spec) -> Vec<f64> {
    match spec.loop_kind {
        Loop::Position => sweep_amplitudes(&spec.cylinder),
        Loop::Force(_) => force_sweep_amplitudes(params, &spec.cylinder, spec.setpoint.pushes()),
    }
}

fn amplitude_sweep(params: &Params, plant: &CylinderPlant, spec: &Spec) -> Result<Vec<SweepRow>> {
    amplitudes(params, spec)
        .par_iter()
        .map(|&a| sweep_row(params, plant, spec, a))
        .collect()
}

/// One amplitude `a` of the sweep: a step of `a` on both models over the sweep's horizon.
fn sweep_row(params: &Params, plant: &CylinderPlant, spec: &Spec, a: f64) -> Result<SweepRow> {
    let s = Spec {
        setpoint: Setpoint::Step(a),
        t_final: spec.sweep_t_final,
        ..spec.clone()
    };
    let l = s.loop_kind;
    let stairs = s.setpoint.staircase(s.t_final);
    let lin = linear_metrics(plant, l, &s.pid, a)?;
    let lt = linear_trace(plant, l, &s.pid, &stairs, s.t_final)?;
    let (run, opened) = nonlinear_run(params, &s, &stairs)?;
    // A step setpoint always folds its metrics; an empty fold stands in otherwise.
    let empty = StepFold::new(a);
    let fold = run.record.step.as_ref().unwrap_or(&empty);
    let nl = trajectory_metrics(fold, run.settling_time, DEFAULT_BAND);
    let traj = max_diff(&lt.y, &run.record.samples.y) / a.abs();
    let d = Differences {
        settling_time: rel(lin.settling_time, nl.settling_time),
        rise_time: rel(lin.rise_time, nl.rise_time),
        overshoot: match (lin.overshoot, nl.overshoot) {
            (Some(x), Some(y)) => (x - y).abs() / 100.0,
            (None, None) => 0.0,
            _ => f64::INFINITY,
        },
        trajectory: traj,
    };
    Ok(SweepRow {
        amplitude: a,
        amplitude_mm: (l == Loop::Position).then(|| super::mm(a)),
        linear: lin,
        nonlinear: nl,
        difference: d
            .settling_time
            .max(d.rise_time)
            .max(d.overshoot)
            .max(d.trajectory),
        differences: d,
        saturated_s: run.saturated_s,
        hit_end_stop: run.hit_end_stop,
        contact_opened: opened,
    })
}

/// An optional list of numbers by [`crate::num::Num`] (`null` when absent).
fn opt_vec<S: serde::Serializer>(
    x: &Option<Vec<f64>>,
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    match x {
        Some(v) => crate::num::vec_f64(v, s),
        None => s.serialize_none(),
    }
}

/// The PI the tuner gives the corrected variant's linear position loop of `c` for the
/// default target ([`crate::tune::Target::default`]): what `simulate --tuned` runs.
pub fn tuned_pid(params: &Params, c: Cylinder) -> Result<Pid> {
    tuned_pid_for(params, c, Loop::Position)
}

/// The PI the tuner gives the corrected variant's linear loop `l` of `c` for the default
/// target (for the force loop: the unity loop of K_s·F_c/U).
pub fn tuned_pid_for(params: &Params, c: Cylinder, l: Loop) -> Result<Pid> {
    let plant = CylinderPlant::build(params, c, Variant::Corrected)?;
    let g = l.simulated(&plant.plant);
    let t = crate::tune::tune(g, crate::control::Form::Pi, crate::tune::Target::default())?;
    Ok(t.best.pid)
}

/// The default horizon of a step: four settling times of the linear loop `l` of `c` under `pid`
/// (the corrected variant), at least 2 s and at most [`MAX_T_FINAL`]; 10 s when the linear
/// loop does not settle.
pub fn default_horizon(params: &Params, c: Cylinder, l: Loop, pid: &Pid) -> Result<f64> {
    let plant = CylinderPlant::build(params, c, Variant::Corrected)?;
    let m = linear_metrics(&plant, l, pid, 1.0)?;
    Ok(m.settling_time
        .map_or(10.0, |t| (4.0 * t).clamp(2.0, MAX_T_FINAL)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_for_cubics() {
        // y = t³ − 2t² + 0.5t + 1, y' = 3t² − 4t + 0.5, on [0.3, 1.1].
        let y = |t: f64| t * t * t - 2.0 * t * t + 0.5 * t + 1.0;
        let v = |t: f64| 3.0 * t * t - 4.0 * t + 0.5;
        let (a, b) = (0.3, 1.1);
        for k in 0..=10 {
            let t = a + (b - a) * k as f64 / 10.0;
            let h = hermite(a, b, (y(a), y(b)), (v(a), v(b)), t);
            let s = hermite_slope(a, b, (y(a), y(b)), (v(a), v(b)), t);
            assert!((h - y(t)).abs() < 1e-14, "{t}: {h} vs {}", y(t));
            assert!((s - v(t)).abs() < 1e-13, "{t}: {s} vs {}", v(t));
        }
    }

    #[test]
    fn staircases() {
        assert_eq!(Setpoint::Step(2.0).staircase(5.0), vec![(0.0, 2.0)]);
        let p = Setpoint::Pulses {
            amplitude: 1.0,
            period: 20.0,
            width: 0.05,
            delay: 100.0,
        };
        // 1 from 0; 2 during [100, 101), [120, 121), ...; up to 150 s: two pulses.
        assert_eq!(
            p.staircase(150.0),
            vec![
                (0.0, 1.0),
                (100.0, 2.0),
                (101.0, 1.0),
                (120.0, 2.0),
                (121.0, 1.0),
                (140.0, 2.0),
                (141.0, 1.0)
            ]
        );
        // A profile: zero before its first row, equal rows merged, rows past the end dropped.
        let pr = Setpoint::Profile(vec![(0.5, 1.0), (1.0, 1.0), (2.0, 3.0), (9.0, 4.0)]);
        assert_eq!(pr.staircase(5.0), vec![(0.0, 0.0), (0.5, 1.0), (2.0, 3.0)]);
        let at0 = Setpoint::Profile(vec![(0.0, 1.0)]);
        assert_eq!(at0.staircase(5.0), vec![(0.0, 1.0)]);
        assert_eq!(stair_value(&pr.staircase(5.0), 1.9), 1.0);
        assert_eq!(stair_value(&pr.staircase(5.0), 2.0), 3.0);
    }

    /// The metrics folded over a run given as points (t, y, v), on an output grid `grid`.
    fn folded(a: f64, t: &[f64], y: impl Fn(f64) -> f64, v: impl Fn(f64) -> f64) -> Record {
        let mut r = Record::new(vec![0.0], Some(a), 0.0);
        for &t in t {
            r.push(record::Point {
                t,
                y: y(t),
                v: v(t),
                u: 0.0,
                p1: 0.0,
                p2: 0.0,
            });
        }
        r.finish();
        r
    }

    /// A first-order step a·(1 − e^(−t)) on a coarse, uneven grid: 10 → 90 % in ln 9 s, no
    /// overshoot; a damped oscillation's overshoot e^(−ζπ/√(1−ζ²)) found between steps.
    #[test]
    fn trajectory_metrics_match_closed_forms() {
        let a = -2e-3;
        let t: Vec<f64> = (0..=60).map(|k| (k as f64 * 0.1).powf(1.3)).collect();
        let run = folded(a, &t, |t| a * (1.0 - (-t).exp()), |t| a * (-t).exp());
        let m = trajectory_metrics(run.step.as_ref().unwrap(), Some(50f64.ln()), 0.02);
        let rise = m.rise_time.unwrap();
        assert!((rise - 9f64.ln()).abs() < 2e-4, "{rise}");
        assert!(m.overshoot.unwrap() < 1e-9);
        assert_eq!(m.steady_state, Some(a));
        assert!(m.settled);

        // y = 1 − e^(−ζωt)·(cos ωd·t + ζω/ωd·sin ωd·t), ω = 1, ζ = 0.3: overshoot 37.23 %
        // at t = π/ωd.
        let (z, w) = (0.3_f64, 1.0_f64);
        let wd = w * (1.0 - z * z).sqrt();
        let y = |t: f64| 1.0 - (-z * w * t).exp() * ((wd * t).cos() + z * w / wd * (wd * t).sin());
        let v = |t: f64| (-z * w * t).exp() * (w * w / wd) * (wd * t).sin();
        let t: Vec<f64> = (0..=200).map(|k| k as f64 * 0.13).collect();
        let run = folded(1.0, &t, y, v);
        let m = trajectory_metrics(run.step.as_ref().unwrap(), None, 0.02);
        let os = 100.0 * (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        assert!(
            (m.overshoot.unwrap() - os).abs() < 1e-3,
            "{:?} vs {os}",
            m.overshoot
        );
        let tp = std::f64::consts::PI / wd;
        assert!(
            (m.peak_time.unwrap() - tp).abs() < 1e-4,
            "{:?} vs {tp}",
            m.peak_time
        );
        assert!(!m.settled);
        assert_eq!(
            m.not_settled,
            Some("not settled within the simulated horizon")
        );
        // From the interval where 90 % is reached on, the lowest y is the lower of that
        // interval's start and the first trough, at 2π/ωd: 1 − e^(−2ζπ/√(1−ζ²)); the highest
        // is the first peak.
        let t90 = run.step.as_ref().unwrap().t90.unwrap();
        let before = t.iter().rev().find(|&&s| s < t90).copied().unwrap();
        let trough = 1.0 - (-2.0 * z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
        let low = y(before).min(trough);
        assert!(y(before) < 0.9 && y(before) < trough, "{}", y(before));
        assert!(
            (m.settling_min.unwrap() - low).abs() < 1e-12,
            "{:?}",
            m.settling_min
        );
        assert!((m.settling_max.unwrap() - (1.0 + os / 100.0)).abs() < 1e-5);
    }

    /// The grid samples: a cubic y (exact under the Hermite interpolant) and a linear u on
    /// uneven points with a repeated instant (an event), sampled on a grid that falls between
    /// points, on them and past the last (the last interval extrapolated).
    #[test]
    fn grid_samples_interpolate_each_interval() {
        let y = |t: f64| t * t * t - t;
        let v = |t: f64| 3.0 * t * t - 1.0;
        let grid: Vec<f64> = (0..=12).map(|k| k as f64 * 0.25).collect();
        let mut r = Record::new(grid.clone(), None, 0.0);
        for t in [0.0, 0.3, 0.3, 1.0, 1.7, 2.0, 2.9] {
            r.push(record::Point {
                t,
                y: y(t),
                v: v(t),
                u: 2.0 * t,
                p1: 1.0,
                p2: t,
            });
        }
        r.finish();
        assert_eq!(r.samples.y.len(), grid.len());
        for (k, &t) in grid.iter().enumerate() {
            assert!(
                (r.samples.y[k] - y(t)).abs() < 1e-12,
                "{t}: {}",
                r.samples.y[k]
            );
            // u is linear inside the points; past the last one it is held (s clamped to 1).
            let u = 2.0 * t.min(2.9);
            assert!(
                (r.samples.u[k] - u).abs() < 1e-12,
                "{t}: {}",
                r.samples.u[k]
            );
        }
        assert_eq!(r.points, 7);
        assert!(r.held_points() <= 3);
    }

    /// Memory (the hardening issue): a run of many more solver steps than output samples holds the
    /// grid's samples and a few points, not its steps — the record of a 100 s run of the
    /// tuned loop (its limit cycle makes thousands of steps) keeps [`GRID_POINTS`] samples
    /// per trace and at most the current instant's points, while its fold saw every point.
    #[test]
    fn a_run_holds_its_grid_not_its_steps() {
        let params = Params::defaults().unwrap();
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let pid = tuned_pid_for(&params, c, Loop::Position).unwrap();
        let spec = Spec {
            cylinder: c,
            loop_kind: Loop::Position,
            models: Models::Nonlinear,
            setpoint: Setpoint::Step(1e-3),
            pid,
            anti_windup: AntiWindup::Clamping,
            rate_hz: None,
            rtol: 1e-7,
            t_final: 100.0,
            sweep: false,
            sweep_t_final: 100.0,
        };
        let stairs = spec.setpoint.staircase(spec.t_final);
        let (run, _) = nonlinear_run(&params, &spec, &stairs).unwrap();
        assert!(run.steps > 10 * GRID_POINTS, "{} steps", run.steps);
        assert!(
            run.record.points > run.steps,
            "{} points",
            run.record.points
        );
        let s = &run.record.samples;
        for len in [s.y.len(), s.u.len(), s.p1.len(), s.p2.len()] {
            assert_eq!(len, GRID_POINTS);
        }
        assert!(
            run.record.held_points() <= 3,
            "{}",
            run.record.held_points()
        );
        // The streamed samples are the stored run's: the same loop integrated with every
        // step kept gives the same final position at t_final.
        let mut sys = PositionLoop::new(&params, c, drive(&params, &spec).unwrap(), 1e-3);
        let x0 = sys.initial_state(&params);
        let opts = closed_loop::options(scaled_rtol(&spec, &stairs));
        let (resp, _) = closed_loop::simulate(&mut sys, &x0, spec.t_final, &opts).unwrap();
        assert_eq!(resp.stats.steps, run.steps);
        assert_eq!(resp.y.len(), run.record.points);
        let end = *resp.y.last().unwrap();
        assert!(
            (s.y[GRID_POINTS - 1] - end).abs() < 1e-12,
            "{} vs {end}",
            s.y[GRID_POINTS - 1]
        );
        let peak = resp.u.iter().fold(0.0, |m: f64, u| m.max(u.abs()));
        assert_eq!(run.record.peak_voltage, peak);
        assert_eq!(run.saturated_s, resp.saturated_s);
    }

    /// The force loop takes a finite non-zero force step or pulse height, or a finite profile
    /// (not bound by the stroke: 400 N is no length) through the contact; a zero step, an
    /// infinite row and no contact are refused.
    #[test]
    fn force_spec_validation() {
        let spec = |l: Loop, s: Setpoint| Spec {
            cylinder: Cylinder::from_mm(80.0, 25.0, 100.0).unwrap(),
            loop_kind: l,
            models: Models::Both,
            setpoint: s,
            pid: Pid {
                kp: 0.1,
                ki: 0.0,
                kd: 0.0,
                tf: 0.0,
            },
            anti_windup: AntiWindup::Clamping,
            rate_hz: None,
            rtol: 1e-7,
            t_final: 1.0,
            sweep: true,
            sweep_t_final: 1.0,
        };
        let f = Loop::Force(Contact::SpringDamper);
        assert!(spec(f, Setpoint::Step(-400.0)).validate().is_ok());
        assert!(spec(f, Setpoint::Step(0.0)).validate().is_err());
        assert!(spec(f, Setpoint::Step(f64::NAN)).validate().is_err());
        assert!(spec(f, Setpoint::fig19(1.0)).validate().is_ok());
        assert!(spec(f, Setpoint::fig19(0.0)).validate().is_err());
        assert!(
            spec(f, Setpoint::Profile(vec![(0.0, -5e3)]))
                .validate()
                .is_ok()
        );
        let inf = Setpoint::Profile(vec![(0.0, 1.0), (1.0, f64::INFINITY)]);
        assert!(spec(f, inf).validate().is_err());
        let none = Loop::Force(Contact::None);
        assert!(spec(none, Setpoint::Step(1.0)).validate().is_err());
        // The same 400 leaves the stroke as a position.
        assert!(
            spec(Loop::Position, Setpoint::Step(400.0))
                .validate()
                .is_err()
        );
    }

    /// D = 80 at the defaults (Ps = 0.7, Pa = 0.1 MPa, Δp = 0.02 MPa): the push headroom is
    /// Δp·(A1 + A2) = 2e4 · π/4 · (0.08² + 0.08² − 0.025²) = 191.25 N, the preload
    /// (Ps − Pa)·A1 − 191.25 = 2824.68 N; each sweep ends at 1.2 × its limit, from 0.1 N.
    #[test]
    fn force_sweep_spans_small_to_past_each_limit() {
        let p = Params::defaults().unwrap();
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let pi4 = std::f64::consts::FRAC_PI_4;
        let headroom = 2e4 * pi4 * (2.0 * 0.08f64.powi(2) - 0.025f64.powi(2));
        let preload = 0.6e6 * pi4 * 0.08f64.powi(2) - headroom;
        assert!((preload - 2824.68).abs() < 0.01, "{preload}");
        for (push, limit, sign) in [(true, headroom, 1.0), (false, preload, -1.0)] {
            let a = force_sweep_amplitudes(&p, &c, push);
            assert_eq!(a.len(), SWEEP_AMPLITUDES);
            assert!((a[0] - sign * 0.1).abs() < 1e-15, "{a:?}");
            let last = a[a.len() - 1];
            assert!((last / (sign * 1.2 * limit) - 1.0).abs() < 1e-9, "{a:?}");
            assert!(
                a.windows(2)
                    .all(|w| w[1].abs() > w[0].abs() && w[0] * sign > 0.0)
            );
        }
        assert!(Setpoint::Step(1.0).pushes() && !Setpoint::Step(-1.0).pushes());
        assert!(!Setpoint::Profile(vec![(0.0, 5.0), (1.0, -8.0)]).pushes());
        assert!(Setpoint::Profile(vec![(0.0, 0.0)]).pushes());
    }

    /// Issue 11's convergence at the tolerance the tool uses: halving the default rtol moves
    /// the settling time and overshoot of a small and a default step by less than 1e-6
    /// relative, for both loops (the tolerance is tightened below 1 mm or 100 N; before that,
    /// the 0.01 mm step's settling time moved by 1e-4 between rtol 1e-7 and 1e-10).
    #[test]
    fn small_and_default_steps_converge_at_the_default_tolerance() {
        let params = Params::defaults().unwrap();
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let force = Loop::Force(Contact::SpringDamper);
        for (l, step) in [
            (Loop::Position, 1e-5),
            (Loop::Position, 1e-3),
            (force, 0.1),
            (force, 10.0),
        ] {
            let pid = tuned_pid_for(&params, c, l).unwrap();
            let run = |rtol: f64| {
                let spec = Spec {
                    cylinder: c,
                    loop_kind: l,
                    models: Models::Nonlinear,
                    setpoint: Setpoint::Step(step),
                    pid,
                    anti_windup: AntiWindup::Clamping,
                    rate_hz: None,
                    rtol,
                    t_final: 4.0,
                    sweep: false,
                    sweep_t_final: 4.0,
                };
                let out = simulate_loop(&params, &spec).unwrap();
                let m = out.cases[0].step_info.clone().unwrap();
                (m.settling_time.unwrap(), m.overshoot.unwrap())
            };
            let (a, b) = (run(1e-9), run(5e-10));
            let rel = |x: f64, y: f64| ((x - y) / y).abs();
            assert!(
                rel(a.0, b.0) < 1e-6,
                "{l:?} {step}: settling {} vs {}",
                a.0,
                b.0
            );
            assert!(
                rel(a.1, b.1) < 1e-6,
                "{l:?} {step}: overshoot {} vs {}",
                a.1,
                b.1
            );
        }
    }

    #[test]
    fn sweep_spans_small_to_most_of_the_half_stroke() {
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let a = sweep_amplitudes(&c);
        assert!(a.len() >= 8);
        assert!((a[0] - 1e-5).abs() < 1e-18);
        assert!((a[a.len() - 1] - 0.04).abs() < 1e-15);
        assert!(
            a.windows(2)
                .all(|w| (w[1] / w[0] - (a[1] / a[0])).abs() < 1e-9)
        );
    }
}
