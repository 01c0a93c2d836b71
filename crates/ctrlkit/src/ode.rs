//! Initial-value problems dx/dt = f(t, x) with error control, output at requested times,
//! state events (zero crossings of g(t, x), located and followed by a reset of the state) and
//! time events (instants known in advance, such as a controller's sample instants).
//!
//! The stepping is done by [`diffsol`] (variable-order BDF, ESDIRK3(4), TR-BDF2 or Tsitouras
//! 5(4), with the Jacobian and the linear solves in faer's dense LU; or [`Method::Auto`],
//! Tsitouras 5(4) and ESDIRK3(4) switched on stiffness); this module owns the contract:
//! validated tolerances, a step budget, output times, event directions and resets, and a
//! failure that says where it happened. See `docs/solver.md` for why this crate.
//!
//! # Tolerances and error control
//!
//! Every step keeps the local error estimate e of each state i within
//! `atol[i] + rtol·|x[i]|` (diffsol's weighted RMS norm ≤ 1). The global error is not
//! controlled; it typically scales like the tolerances (tested below on closed forms).
//!
//! # Events
//!
//! A state event i is a sign change of `g_i(t, x(t))` over an accepted step (a function that
//! is exactly 0 at the step's start, as after a reset onto its surface, counts with the sign
//! it takes just after). The crossing is located on the step's dense-output interpolant by
//! the Illinois-modified regula falsi (with bisection whenever the bracket fails to halve),
//! to `|Δt| ≤ 100·ε·(|t| + h)` (ε = 2.2e-16, h the step), and the event is put on the far
//! side of the crossing: the event time is exact to the accuracy of the interpolant, i.e. to
//! the integration tolerance. Two crossings of one function inside one step cancel and are
//! not seen; the step size (and [`Options::max_step`]) bounds how short an excursion is
//! found. A crossing in the direction the system does not ask for ([`Direction`]) is passed
//! over without stopping. When several functions cross in one step, the earliest wins.
//!
//! Time events are stops: the integrator lands on the instant exactly (no interpolation).
//!
//! At an event the system's [`System::on_event`] gets the state at the event (the left
//! limit) and may change it and its own mode (which `rhs` may read): the integrator restarts
//! from the changed state, as from a new initial condition, so a discontinuity of f at the
//! event is never stepped over.
//!
//! # Example
//!
//! A ball dropped from h = 1 m under g = 9.81 m/s², restitution e = 0.5: contact at
//! t₁ = √(2h/g), after which the rebound speed e·v lasts 2·e·v/g per flight.
//!
//! ```
//! use ctrlkit::ode::{Action, Direction, Event, Options, Output, System, integrate};
//!
//! struct Ball;
//! impl System for Ball {
//!     fn dim(&self) -> usize { 2 }
//!     fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
//!         dx[0] = x[1];
//!         dx[1] = -9.81;
//!     }
//!     fn event_count(&self) -> usize { 1 }
//!     fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) { g[0] = x[0]; }
//!     fn direction(&self, _i: usize) -> Direction { Direction::Falling }
//!     fn on_event(&mut self, _e: &Event, x: &mut [f64]) -> Action {
//!         x[0] = 0.0;
//!         x[1] *= -0.5;
//!         Action::Continue
//!     }
//! }
//!
//! let opts = Options { rtol: 1e-10, atol: vec![1e-12], ..Options::default() };
//! let sol = integrate(&mut Ball, 0.0, &[1.0, 0.0], 1.0, &Output::Steps, &opts)?;
//! let t1 = (2.0 / 9.81f64).sqrt();
//! let t2 = t1 + 2.0 * 0.5 * (9.81 * t1) / 9.81;
//! assert!((sol.events[0].event.t - t1).abs() < 1e-8);
//! assert!((sol.events[1].event.t - t2).abs() < 1e-8);
//! # Ok::<(), ctrlkit::Error>(())
//! ```

use std::cell::RefCell;

use diffsol::{FaerContext, FaerLU, FaerMat, FaerVec, OdeBuilder};

use crate::error::{NumericalError, OdeParam, Param};

mod stepper;
use crate::{Error, Result};
use stepper::{StageProbe, Stepper, Switching, single};

type M = FaerMat<f64>;
type LS = FaerLU<f64>;

/// A system dx/dt = f(t, x) with optional state events g(t, x) and time events.
///
/// `rhs` and `events` must not panic and should return finite values for finite input; a
/// non-finite derivative or event value makes the step fail and the integration end with an
/// error.
pub trait System {
    /// Number of states (≥ 1).
    fn dim(&self) -> usize;

    /// The right-hand side: writes f(t, x) into `dx` (length [`System::dim`]).
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);

    /// The Jacobian-vector product J(t, x)·v, J = ∂f/∂x, into `out`. The default is the
    /// forward difference (f(x + σv) − f(x))/σ with σ = √ε·(1 + ‖x‖∞)/‖v‖∞, accurate to
    /// about √ε relative, which the implicit methods only use in their Newton iteration
    /// (it changes the cost, not the accepted solution's error control).
    fn jacobian_times(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]) {
        let vmax = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if vmax == 0.0 || !vmax.is_finite() {
            out.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        let xmax = x.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let sigma = f64::EPSILON.sqrt() * (1.0 + xmax) / vmax;
        let xp: Vec<f64> = x.iter().zip(v).map(|(a, b)| a + sigma * b).collect();
        let mut f0 = vec![0.0; x.len()];
        self.rhs(t, x, &mut f0);
        self.rhs(t, &xp, out);
        for (o, f) in out.iter_mut().zip(&f0) {
            *o = (*o - f) / sigma;
        }
    }

    /// Number of state-event functions.
    fn event_count(&self) -> usize {
        0
    }

    /// The event functions: writes g_i(t, x) into `g` (length [`System::event_count`]). An
    /// event is a sign change of one of them.
    fn events(&self, _t: f64, _x: &[f64], _g: &mut [f64]) {}

    /// Which sign changes of g_i are events (default: both).
    fn direction(&self, _index: usize) -> Direction {
        Direction::Either
    }

    /// Whether event `index` is only observed (default: no): its crossings are located
    /// and recorded exactly as other events' (on the interpolant, to the same accuracy) but
    /// the step is not cut there and [`System::on_event`] is not called — for a function on
    /// which the right-hand side does not depend (a threshold for a metric, such as a
    /// settling band), where a restart would only cost steps. An observed crossing in a
    /// step that an acting event cuts short is recorded only if it comes before the cut.
    fn observe_only(&self, _index: usize) -> bool {
        false
    }

    /// The first time event strictly after `t`, if any (e.g. the next sample instant). An
    /// instant at or before `t`, or not finite, is an error (it would never be reached).
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        None
    }

    /// Whether the system is stiff from (t, x) on, as far as it knows (default: no): a hint
    /// for [`Method::Auto`], asked at the start and after every event's reset, for a mode
    /// the system knows to be stiff (a mechanism pressed into a stiff stop). While it says
    /// so, the implicit method steps; otherwise the method follows its own stiffness test.
    fn stiff(&self, _t: f64, _x: &[f64]) -> bool {
        false
    }

    /// Called at every event with the state at the event (left limit) in `x`: the system may
    /// change `x` (a reset) and its own mode, and says whether the integration goes on.
    fn on_event(&mut self, _event: &Event, _x: &mut [f64]) -> Action {
        Action::Continue
    }
}

/// The sign changes of an event function that count as events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From negative to positive only.
    Rising,
    /// From positive to negative only.
    Falling,
    /// Both.
    Either,
}

impl Direction {
    fn accepts(self, rising: bool) -> bool {
        match self {
            Direction::Rising => rising,
            Direction::Falling => !rising,
            Direction::Either => true,
        }
    }
}

/// What caused an event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// Event function `index` changed sign, upwards if `rising`.
    State {
        /// Index of the event function.
        index: usize,
        /// True for a crossing from negative to positive.
        rising: bool,
    },
    /// A time event of [`System::next_time_event`].
    Time,
}

/// An event: when and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// The event time (located crossing, or the exact time event instant).
    pub t: f64,
    /// Its cause.
    pub kind: EventKind,
}

/// What the system wants after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Restart from the (possibly reset) state and go on.
    Continue,
    /// End the integration at the event.
    Stop,
}

/// The stepping method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Variable-order (1–5) BDF in Nordsieck form, implicit: for stiff systems with few events
    /// (it restarts at order 1 after each event).
    Bdf,
    /// ESDIRK3(4), implicit one-step (L-stable): stiff systems with frequent events, since a
    /// restart costs it nothing.
    Esdirk34,
    /// TR-BDF2, implicit one-step, order 2: stiff, low accuracy demands.
    TrBdf2,
    /// Tsitouras 5(4), explicit: non-stiff systems.
    Tsit45,
    /// Tsitouras 5(4) while the system is not stiff, ESDIRK3(4) while it is: stiffness
    /// detected on the explicit steps as in Hairer's DOPRI5 (h·ρ over the step's last two
    /// stages beyond the stability limit on 15 steps), and the explicit method taken back
    /// when the implicit step h satisfies h·ρ(J) < half that limit (ρ by power iteration on
    /// J·v, every 10 implicit steps). For systems stiff only part of the time, such as a
    /// mechanism that meets a stiff stop now and then.
    Auto,
}

/// Where the solution is reported.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// At these times (ascending, within [t0, t_final]), by the solver's interpolant. A time
    /// equal to an event's reports the state before the event's reset.
    Times(Vec<f64>),
    /// At t0, at every accepted step, and at every event both before and after its reset (so
    /// t is non-decreasing and repeats at an event).
    Steps,
}

/// Accuracy and budget of an integration.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Relative tolerance, in (0, 1).
    pub rtol: f64,
    /// Absolute tolerances: one for every state, or one per state; each > 0.
    pub atol: Vec<f64>,
    /// The stepping method.
    pub method: Method,
    /// The largest number of steps (accepted ones, over the whole integration, restarts
    /// included) before the integration is refused with an error; ≥ 1.
    pub max_steps: usize,
    /// The largest step, > 0 (`None`: unbounded). Bounds how short an event excursion can be
    /// and still be seen; it is imposed as a stop time every `max_step` (no restart).
    pub max_step: Option<f64>,
}

impl Default for Options {
    /// rtol = 1e-6, atol = 1e-9 for every state, BDF, 100 000 steps, no step bound.
    fn default() -> Self {
        Options {
            rtol: 1e-6,
            atol: vec![1e-9],
            method: Method::Bdf,
            max_steps: 100_000,
            max_step: None,
        }
    }
}

/// An event that happened, with the state on both sides of its reset.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    /// When and why.
    pub event: Event,
    /// The state at the event, before the reset (left limit).
    pub before: Vec<f64>,
    /// The state after the reset (equal to `before` if the system changed nothing).
    pub after: Vec<f64>,
}

/// Why the integration ended (it ended without error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// t_final was reached.
    Reached,
    /// An event's [`System::on_event`] returned [`Action::Stop`].
    Stopped,
}

/// Work done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Accepted steps, summed over restarts.
    pub steps: usize,
    /// Rejected steps (local error test failures), summed over restarts.
    pub rejected: usize,
    /// Restarts after events (state events acted on plus time events).
    pub restarts: usize,
    /// Crossings of observe-only events recorded (no restart: [`System::observe_only`]).
    pub observed: usize,
    /// Newton-matrix setups (Jacobian evaluations and LU factorisations), summed.
    pub jacobians: usize,
    /// Newton iterations, summed.
    pub newton_iterations: usize,
    /// Hand-overs between the explicit and the implicit method ([`Method::Auto`]; else 0).
    pub switches: usize,
    /// Accepted steps taken by the implicit method under [`Method::Auto`] (else 0).
    pub implicit_steps: usize,
}

/// The solution of an integration.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The output times (see [`Output`]).
    pub t: Vec<f64>,
    /// The state at each output time.
    pub x: Vec<Vec<f64>>,
    /// Every event acted on or observed ([`System::observe_only`]: `before` = `after`), in
    /// time order (state events filtered by [`Direction`] and all
    /// time events).
    pub events: Vec<EventRecord>,
    /// Where the integration ended: t_final, or the time of the stopping event.
    pub t_end: f64,
    /// The state there (after the reset of a stopping event).
    pub x_end: Vec<f64>,
    /// Why it ended.
    pub termination: Termination,
    /// Work done.
    pub stats: Stats,
}

/// Receives the solution of [`integrate_observed`] as the integration computes it: every point
/// that [`Output::Steps`] would store (t0, each accepted step, each event before and after its
/// reset, in time order) and every event record, with the system as it is at that moment
/// (after an event, in the mode its [`System::on_event`] left). What it keeps is its own
/// choice: a fold of the points (a maximum, an integral, samples on a grid) keeps the
/// integration's memory independent of its number of steps.
pub trait Observer<S: ?Sized> {
    /// The state `x` at time `t`.
    fn point(&mut self, sys: &S, t: f64, x: &[f64]);

    /// An event acted on or observed (the default drops it).
    fn event(&mut self, _sys: &S, _record: EventRecord) {}
}

/// The observer behind [`integrate`]: it stores every point and event in the [`Solution`].
#[derive(Default)]
struct Store {
    t: Vec<f64>,
    x: Vec<Vec<f64>>,
    events: Vec<EventRecord>,
}

impl<S: ?Sized> Observer<S> for Store {
    fn point(&mut self, _sys: &S, t: f64, x: &[f64]) {
        self.t.push(t);
        self.x.push(x.to_vec());
    }

    fn event(&mut self, _sys: &S, record: EventRecord) {
        self.events.push(record);
    }
}

fn check_finite_positive(name: OdeParam, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            Param::Ode(name),
            v,
            "must be finite and > 0",
        ))
    }
}

fn validate(
    dim: usize,
    t0: f64,
    x0: &[f64],
    t_final: f64,
    output: &Output,
    opts: &Options,
) -> Result<()> {
    if dim == 0 {
        return Err(Error::invalid(
            Param::Ode(OdeParam::Dim),
            dim,
            "a system needs at least one state",
        ));
    }
    if x0.len() != dim {
        return Err(Error::invalid(
            Param::Ode(OdeParam::X0(None)),
            format!("{} values", x0.len()),
            format!("one per state ({dim})"),
        ));
    }
    if let Some((i, v)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::invalid(
            Param::Ode(OdeParam::X0(Some(i))),
            v,
            "must be finite",
        ));
    }
    if !t0.is_finite() {
        return Err(Error::invalid(
            Param::Ode(OdeParam::T0),
            t0,
            "must be finite",
        ));
    }
    if !(t_final.is_finite() && t_final > t0) {
        return Err(Error::invalid(
            Param::Ode(OdeParam::TFinal),
            t_final,
            format!("must be finite and > t0 = {t0}"),
        ));
    }
    if !(opts.rtol.is_finite() && opts.rtol > 0.0 && opts.rtol < 1.0) {
        return Err(Error::invalid(
            Param::Ode(OdeParam::Rtol),
            opts.rtol,
            "must be finite, in (0, 1)",
        ));
    }
    if opts.atol.len() != 1 && opts.atol.len() != dim {
        return Err(Error::invalid(
            Param::Ode(OdeParam::Atol(None)),
            format!("{} values", opts.atol.len()),
            format!("one for all states or one per state ({dim})"),
        ));
    }
    for (i, &a) in opts.atol.iter().enumerate() {
        check_finite_positive(OdeParam::Atol(Some(i)), a)?;
    }
    if opts.max_steps == 0 {
        return Err(Error::invalid(
            Param::Ode(OdeParam::MaxSteps),
            0,
            "must be ≥ 1",
        ));
    }
    if let Some(h) = opts.max_step {
        check_finite_positive(OdeParam::MaxStep, h)?;
    }
    if let Output::Times(ts) = output {
        validate_times(ts, t0, t_final)?;
    }
    Ok(())
}

/// Output times: finite, inside [t0, t_final], non-decreasing.
fn validate_times(ts: &[f64], t0: f64, t_final: f64) -> Result<()> {
    for (i, &t) in ts.iter().enumerate() {
        if !(t.is_finite() && t >= t0 && t <= t_final) {
            return Err(Error::invalid(
                Param::Ode(OdeParam::OutputTime(i)),
                t,
                format!("must be finite, in [t0, t_final] = [{t0}, {t_final}]"),
            ));
        }
        if i > 0 && t < ts[i - 1] {
            return Err(Error::invalid(
                Param::Ode(OdeParam::OutputTime(i)),
                t,
                format!("must not precede the previous one ({})", ts[i - 1]),
            ));
        }
    }
    Ok(())
}

fn fmt_state(x: &[f64]) -> String {
    let parts: Vec<String> = x.iter().map(|v| format!("{v:e}")).collect();
    format!("[{}]", parts.join(", "))
}

fn failure(t: f64, x: &[f64], why: impl std::fmt::Display) -> Error {
    Error::Numerical(NumericalError::SolverFailed {
        t,
        state: x.to_vec(),
        why: why.to_string(),
    })
}

/// The finite value an explicit method is given for a non-finite derivative
/// ([`stand_in_for_non_finite`]).
const NON_FINITE_STAND_IN: f64 = 1e100;

/// Replaces each non-finite derivative by [`NON_FINITE_STAND_IN`], for the explicit method.
///
/// diffsol 0.20.3's explicit Runge–Kutta stores each stage's increment as
/// k_i = h·f_i + 0·k_i (an axpy with β = 0 over the previous attempt's k_i), so a NaN that a
/// rejected attempt put into a stage (a stage point outside the system's domain, e.g. a
/// body driven through a wall by a too-long step) survives into every later
/// attempt: the step then fails its error test whatever its size, 40 times, and the
/// integration ends there. A large finite stand-in fails that attempt's error test just as
/// surely (the estimate is ~h·1e100) and shrinks the step as any rejection does, without
/// poisoning the next attempt. A system that is non-finite on both sides of a time still
/// ends in an error there (the step size collapses), and the accepted steps never see the
/// stand-in (their error test passes only with the true, finite f).
fn stand_in_for_non_finite(y: &mut [f64]) {
    for v in y.iter_mut() {
        if !v.is_finite() {
            *v = NON_FINITE_STAND_IN;
        }
    }
}

/// Integrates `sys` from (t0, x0) to t_final, reporting the solution at `output`, acting on
/// events as the system says.
///
/// # Errors
///
/// [`InputError::Invalid`](crate::error::InputError::Invalid) for a bad argument (see [`Options`] and [`Output`] for the
/// accepted ranges; x0 and times must be finite, t_final > t0); [`NumericalError::SolverFailed`] when the
/// solver cannot continue (the step budget is spent, the step size collapses, the Newton
/// iteration fails, f or an event function is not finite, a time event is not in the future), saying at what time
/// and in what state.
pub fn integrate<S: System>(
    sys: &mut S,
    t0: f64,
    x0: &[f64],
    t_final: f64,
    output: &Output,
    opts: &Options,
) -> Result<Solution> {
    let mut store = Store::default();
    let mut sol = integrate_into(sys, t0, x0, t_final, output, opts, &mut store)?;
    sol.t = store.t;
    sol.x = store.x;
    sol.events = store.events;
    Ok(sol)
}

/// Integrates `sys` as [`integrate`] does with [`Output::Steps`], handing each point and
/// event to `observer` instead of storing them: the returned [`Solution`] has empty `t`, `x`
/// and `events` (its end, termination and statistics are filled), so the memory the
/// integration holds does not grow with its steps. The steps, events and points are exactly
/// those of [`integrate`] with [`Output::Steps`].
///
/// # Errors
///
/// As [`integrate`].
pub fn integrate_observed<S: System, O: Observer<S>>(
    sys: &mut S,
    t0: f64,
    x0: &[f64],
    t_final: f64,
    opts: &Options,
    observer: &mut O,
) -> Result<Solution> {
    integrate_into(sys, t0, x0, t_final, &Output::Steps, opts, observer)
}

/// [`integrate`] with its output handed to `observer`.
fn integrate_into<S: System, O: Observer<S>>(
    sys: &mut S,
    t0: f64,
    x0: &[f64],
    t_final: f64,
    output: &Output,
    opts: &Options,
    observer: &mut O,
) -> Result<Solution> {
    let n = sys.dim();
    validate(n, t0, x0, t_final, output, opts)?;
    let mut f0 = vec![0.0; n];
    sys.rhs(t0, x0, &mut f0);
    if f0.iter().any(|v| !v.is_finite()) {
        return Err(failure(
            t0,
            x0,
            format!("f(t0, x0) = {} is not finite", fmt_state(&f0)),
        ));
    }
    let nroots = sys.event_count();
    let cell = RefCell::new(sys);
    let atol: Vec<f64> = if opts.atol.len() == 1 {
        vec![opts.atol[0]; n]
    } else {
        opts.atol.clone()
    };
    let x_init = x0.to_vec();
    let explicit = matches!(opts.method, Method::Tsit45 | Method::Auto);
    let auto = opts.method == Method::Auto;
    let probe = RefCell::new(StageProbe::new(n));
    let builder = OdeBuilder::<M>::new()
        .t0(t0)
        .rtol(opts.rtol)
        .atol(atol)
        .rhs_implicit(
            |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
                cell.borrow().rhs(t, x, y);
                if explicit {
                    stand_in_for_non_finite(y);
                }
                if auto {
                    probe.borrow_mut().record(x, y);
                }
            },
            |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
                cell.borrow().jacobian_times(t, x, v, y)
            },
        )
        .init(
            |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&x_init),
            n,
        );
    let mut sol = Solution {
        t: Vec::new(),
        x: Vec::new(),
        events: Vec::new(),
        t_end: t0,
        x_end: x0.to_vec(),
        termination: Termination::Reached,
        stats: Stats::default(),
    };
    let mut problem = builder
        .build()
        .map_err(|e| failure(t0, x0, format!("setting up the problem: {e}")))?;
    drive_method(
        &mut problem,
        &cell,
        &probe,
        nroots,
        t0,
        x0,
        t_final,
        output,
        opts,
        &mut sol,
        observer,
    )?;
    Ok(sol)
}

#[allow(clippy::too_many_arguments)]
fn drive_method<Eqn, S, O>(
    problem: &mut diffsol::OdeSolverProblem<Eqn>,
    cell: &RefCell<&mut S>,
    probe: &RefCell<StageProbe>,
    nroots: usize,
    t0: f64,
    x0: &[f64],
    t_final: f64,
    output: &Output,
    opts: &Options,
    sol: &mut Solution,
    observer: &mut O,
) -> Result<()>
where
    Eqn: diffsol::OdeEquationsImplicit<M = M, V = FaerVec<f64>, T = f64, C = FaerContext>,
    S: System,
    O: Observer<S>,
{
    // Our own budget is the one that counts (with a clear message); diffsol's is set above it.
    problem.ode_options.max_number_timesteps = opts.max_steps.saturating_add(1);
    let problem = &*problem;
    let setup = |e: diffsol::DiffsolError| failure(t0, x0, format!("starting the solver: {e}"));
    let d = Driver {
        cell,
        nroots,
        t_final,
        output,
        opts,
    };
    match opts.method {
        Method::Bdf => d.run(single(problem.bdf::<LS>().map_err(setup)?), sol, observer),
        Method::Esdirk34 => d.run(
            single(problem.esdirk34::<LS>().map_err(setup)?),
            sol,
            observer,
        ),
        Method::TrBdf2 => d.run(
            single(problem.tr_bdf2::<LS>().map_err(setup)?),
            sol,
            observer,
        ),
        Method::Tsit45 => d.run(single(problem.tsit45().map_err(setup)?), sol, observer),
        Method::Auto => {
            let atol = if opts.atol.len() == 1 {
                vec![opts.atol[0]; x0.len()]
            } else {
                opts.atol.clone()
            };
            let stepper = Switching::new(
                problem.tsit45().map_err(setup)?,
                problem.esdirk34::<LS>().map_err(setup)?,
                cell,
                probe,
                atol,
                opts.rtol,
            );
            d.run(stepper, sol, observer)
        }
    }
}

/// The sign of an event function value: −1, 0 or 1.
fn sign(v: f64) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

struct Driver<'c, 's, S: System> {
    cell: &'c RefCell<&'s mut S>,
    nroots: usize,
    t_final: f64,
    output: &'c Output,
    opts: &'c Options,
}

impl<S: System> Driver<'_, '_, S> {
    fn g_at<St: Stepper>(&self, solver: &St, t: f64, g: &mut [f64]) -> Result<()> {
        let y = solver
            .interpolate(t)
            .map_err(|e| failure(t, &solver.y(), e))?;
        events_at(&**self.cell.borrow(), t, &y, g)
    }

    /// The first accepted event crossing in the step (ta, tb] just taken, if any: its time
    /// (on the far side of the crossing, to 100·ε·(|t| + h)), index and direction; the
    /// observe-only crossings before it (or in the whole step) go into `observed`.
    /// `g_a` holds g at ta (zeros are looked at just after ta: a function that starts at 0,
    /// as after a reset onto the surface, is watched from the sign it leaves 0 with).
    fn find_event<St: Stepper>(
        &self,
        solver: &St,
        ta: f64,
        g_a: &[f64],
        tb: f64,
        g_b: &[f64],
        observed: &mut Vec<(f64, usize, bool)>,
    ) -> Result<Option<(f64, usize, bool)>> {
        observed.clear();
        let h = tb - ta;
        if self.nroots == 0 || h <= 0.0 {
            return Ok(None);
        }
        let tol = 100.0 * f64::EPSILON * (tb.abs() + h);
        let mut g_mid = vec![0.0; self.nroots];
        let mut start = g_a.to_vec();
        if start.contains(&0.0) {
            let probe = ta + (1e3 * tol).min(0.5 * h);
            self.g_at(solver, probe, &mut g_mid)?;
            for (s, m) in start.iter_mut().zip(&g_mid) {
                if *s == 0.0 {
                    *s = *m;
                }
            }
        }
        let mut best: Option<(f64, usize, bool)> = None;
        for i in 0..self.nroots {
            let sa = sign(start[i]);
            let sb = sign(g_b[i]);
            if sa == 0 || sa == sb || !g_b[i].is_finite() {
                continue;
            }
            let rising = sa < 0;
            if !self.cell.borrow().direction(i).accepts(rising) {
                continue;
            }
            let t_cross =
                self.crossing(solver, i, (ta, start[i]), (tb, g_b[i]), tol, &mut g_mid)?;
            if self.cell.borrow().observe_only(i) {
                observed.push((t_cross, i, rising));
            } else if best.is_none_or(|(tb_, _, _)| t_cross < tb_) {
                best = Some((t_cross, i, rising));
            }
        }
        // Observed crossings up to the acting event (if any), in time order.
        if let Some((t_act, _, _)) = best {
            observed.retain(|(t, _, _)| *t <= t_act);
        }
        observed.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(best)
    }

    /// The crossing of event function `i` in (ta, tb], where it changes sign from `fa` to
    /// `fb`: Illinois-modified regula falsi on the interpolant, with a bisection whenever
    /// the bracket fails to halve, to `tol` (converges in ≤ ~2·log2(h/tol) ≈ 110
    /// evaluations); the far side of the bracket. `g_mid` is scratch for all functions.
    fn crossing<St: Stepper>(
        &self,
        solver: &St,
        i: usize,
        (ta, fa): (f64, f64),
        (tb, fb): (f64, f64),
        tol: f64,
        g_mid: &mut [f64],
    ) -> Result<f64> {
        let (mut a, mut fa, mut b, mut fb) = (ta, fa, tb, fb);
        let mut side = 0i8;
        let mut width = f64::INFINITY;
        for _ in 0..200 {
            if b - a <= tol {
                break;
            }
            let mut m = b - fb * (b - a) / (fb - fa);
            if !(m > a && m < b) || b - a > 0.5 * width {
                m = 0.5 * (a + b);
            }
            width = b - a;
            self.g_at(solver, m, g_mid)?;
            let fm = g_mid[i];
            if fm == 0.0 {
                b = m;
                break;
            }
            if sign(fm) == sign(fa) {
                a = m;
                fa = fm;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                b = m;
                fb = fm;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        Ok(b)
    }

    /// The next stop after `t`: t_final, the system's next time event, or the step bound
    /// `max_step` ahead, whichever comes first; `true` when it is the time event.
    fn next_stop(&self, t: f64, x: &[f64]) -> Result<(f64, bool)> {
        let mut target = self.t_final;
        let mut is_time_event = false;
        if let Some(te) = self.cell.borrow().next_time_event(t) {
            if !(te.is_finite() && te > t) {
                return Err(failure(
                    t,
                    x,
                    format!("the next time event ({te}) is not after the current time"),
                ));
            }
            if te < target {
                target = te;
                is_time_event = true;
            }
        }
        if let Some(h) = self.opts.max_step
            && t + h < target
        {
            target = t + h;
            is_time_event = false;
        }
        Ok((target, is_time_event))
    }

    /// The stepping loop. It stays one function (≈130 lines, over the ~80 the project
    /// aims for): every branch reads and advances the same loop state — t, x, the event
    /// functions before and after the step, the solver's stop time, the output cursor —
    /// and splitting it would thread five `&mut` through each piece; the parts that need
    /// no loop state are [`Self::next_stop`] and [`Self::find_event`].
    #[allow(clippy::too_many_lines)]
    fn run<St: Stepper, O: Observer<S>>(
        &self,
        mut solver: St,
        sol: &mut Solution,
        obs: &mut O,
    ) -> Result<()> {
        let cell = self.cell;
        let times: &[f64] = match self.output {
            Output::Times(ts) => ts,
            Output::Steps => &[],
        };
        let steps_out = matches!(self.output, Output::Steps);
        let push = |obs: &mut O, t: f64, x: &[f64]| {
            if steps_out {
                obs.point(&**cell.borrow(), t, x);
            }
        };
        let mut next_out = 0usize;
        let mut t = solver.t();
        let mut x = solver.y();
        // Output times at t0 are the initial state.
        while next_out < times.len() && times[next_out] <= t {
            obs.point(&**cell.borrow(), times[next_out], &x);
            next_out += 1;
        }
        push(obs, t, &x);
        let mut g_prev = vec![0.0; self.nroots];
        events_at(&**cell.borrow(), t, &x, &mut g_prev)?;
        let mut g_step = vec![0.0; self.nroots];
        let mut observed = Vec::new();
        let mut stop: Option<f64> = None;
        let mut steps = 0usize;
        loop {
            let (target, is_time_event) = self.next_stop(t, &x)?;
            if stop != Some(target) {
                solver
                    .set_stop_time(target)
                    .map_err(|e| failure(t, &x, format!("setting the stop time {target}: {e}")))?;
                stop = Some(target);
            }
            if steps >= self.opts.max_steps {
                return Err(failure(
                    t,
                    &x,
                    format!(
                        "step limit of {} reached before t_final = {}",
                        self.opts.max_steps, self.t_final
                    ),
                ));
            }
            let tstop = solver
                .step()
                .map_err(|e| failure(solver.t(), &solver.y(), e))?;
            steps += 1;
            let t_step = solver.t();
            let x_step = solver.y();
            check_state(t_step, &x_step)?;
            events_at(&**cell.borrow(), t_step, &x_step, &mut g_step)?;
            let found = self.find_event(&solver, t, &g_prev, t_step, &g_step, &mut observed)?;
            for &(to, index, rising) in &observed {
                let xo = solver
                    .interpolate(to)
                    .map_err(|e| failure(to, &x_step, e))?;
                sol.stats.observed += 1;
                let record = EventRecord {
                    event: Event {
                        t: to,
                        kind: EventKind::State { index, rising },
                    },
                    before: xo.clone(),
                    after: xo,
                };
                obs.event(&**cell.borrow(), record);
            }
            // Output times inside the step, up to the event if there is one.
            let t_upto = found.map_or(t_step, |(tr, _, _)| tr);
            while next_out < times.len() && times[next_out] <= t_upto {
                let y = solver
                    .interpolate(times[next_out])
                    .map_err(|e| failure(t_step, &x_step, e))?;
                obs.point(&**cell.borrow(), times[next_out], &y);
                next_out += 1;
            }
            let event = if let Some((tr, index, rising)) = found {
                x = solver
                    .interpolate(tr)
                    .map_err(|e| failure(tr, &x_step, e))?;
                solver
                    .move_back(tr)
                    .map_err(|e| failure(tr, &x, format!("moving back to the event: {e}")))?;
                t = tr;
                stop = None;
                Some(Event {
                    t,
                    kind: EventKind::State { index, rising },
                })
            } else {
                t = t_step;
                x = x_step;
                if tstop {
                    stop = None;
                }
                if tstop && t >= self.t_final {
                    t = self.t_final;
                    push(obs, t, &x);
                    break;
                }
                (tstop && is_time_event).then_some(Event {
                    t,
                    kind: EventKind::Time,
                })
            };
            push(obs, t, &x);
            let Some(event) = event else {
                std::mem::swap(&mut g_prev, &mut g_step);
                continue;
            };
            let (after, action) = act(&mut solver, cell, event, &x)?;
            sol.stats.restarts += 1;
            let record = EventRecord {
                event,
                before: x.clone(),
                after: after.clone(),
            };
            obs.event(&**cell.borrow(), record);
            x = after;
            push(obs, t, &x);
            if action == Action::Stop {
                sol.termination = Termination::Stopped;
                break;
            }
            events_at(&**cell.borrow(), t, &x, &mut g_prev)?;
        }
        sol.stats = Stats {
            restarts: sol.stats.restarts,
            observed: sol.stats.observed,
            ..solver.stats()
        };
        sol.t_end = t;
        sol.x_end = x;
        Ok(())
    }
}

/// g(t, x) into `g`; an error when a value is not finite (a NaN would hide its crossings).
fn events_at<S: System>(sys: &S, t: f64, x: &[f64], g: &mut [f64]) -> Result<()> {
    sys.events(t, x, g);
    match g.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(failure(
            t,
            x,
            format!("event function {i} = {} is not finite", g[i]),
        )),
    }
}

fn check_state(t: f64, x: &[f64]) -> Result<()> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(failure(t, x, "the state is not finite"))
    }
}

/// Hands the event to the system, writes its reset into the solver and restarts it there.
fn act<St: Stepper, S: System>(
    solver: &mut St,
    cell: &RefCell<&mut S>,
    event: Event,
    x: &[f64],
) -> Result<(Vec<f64>, Action)> {
    let mut after = x.to_vec();
    let action = cell.borrow_mut().on_event(&event, &mut after);
    if after.iter().any(|v| !v.is_finite()) {
        return Err(failure(
            event.t,
            &after,
            "the state after the event's reset is not finite",
        ));
    }
    let mut dy = vec![0.0; x.len()];
    cell.borrow().rhs(event.t, &after, &mut dy);
    if dy.iter().any(|v| !v.is_finite()) {
        return Err(failure(
            event.t,
            &after,
            format!(
                "f after the event's reset = {} is not finite",
                fmt_state(&dy)
            ),
        ));
    }
    solver.restart(event.t, &after, &dy);
    Ok((after, action))
}
