//! The nonlinear closed loops: the plant of [`super::nonlinear`] (Eq. 2–19) under the PID
//! as it runs on hardware ([`ctrlkit::runtime`]: output limited to ±u_max, anti-windup,
//! derivative on the measurement, optionally sampled with a zero-order hold), integrated by
//! [`ctrlkit::ode`]. One [`ClosedLoop`] serves every loop; what a loop measures, and the
//! force that puts on the piston, is its [`Measured`] output: the position y against a
//! static load ([`PositionLoop`], described here), or the contact force ([`force`]).
//!
//! States, in the solver's order ([`STATES`]):
//!
//! ```text
//! x = [y, v, P1, P2, m1, m2, m_s, I, z, u_h]
//! dm1/dt = q1, dm2/dt = q2          net mass flow into each chamber (mass balance)
//! dm_s/dt = q_supply                air drawn through the supply edge (air use)
//! [dI/dt, dz/dt] = Law::rhs(r, y)   the continuous controller (zero when sampled)
//! du_h/dt = 0                       the sampled controller's held output (reset at samples)
//! ```
//!
//! The voltage is u = clamp(Kp·(r − y) + I + D, ±u_max) (continuous) or u_h (sampled). The
//! piston starts at the balance point (mid-stroke, P10, P20, at rest) held by the static load
//! that balances it there, [`held_force`] (without it the balance pressures accelerate the
//! piston: see [`super::operating`]).
//!
//! Events (where the right-hand side is not smooth, so the solver restarts there instead of
//! stepping over a kink): the controller output reaching or leaving ±u_max (the clamp, and
//! the clamping anti-windup's switch), u changing sign (the valve switches metering edges,
//! and the flow is not differentiable at u = 0), the piston reaching ±L/2 (the end stops'
//! force starts), the output's own events ([`Measured::events`]), and the settling band
//! |y − r| = band·|r − y0| (located crossings give the settling time to the solver's
//! accuracy, not to an output grid). The sampled controller's instants k·h are time events.

use ctrlkit::ode::{
    self, Action, Event, EventKind, EventRecord, Method, Observer, Options, Output, Solution,
    Stats, System,
};
use ctrlkit::runtime::{Law, Sampled};

use super::Cylinder;
use super::nonlinear::{NonlinearPlant, State};
use super::operating::held_force;
use super::params::Params;
use crate::error::Result;

/// Number of states of the closed loop.
pub const STATES: usize = 10;
pub(crate) const Y: usize = 0;
pub(crate) const V: usize = 1;
pub(crate) const P1: usize = 2;
pub(crate) const P2: usize = 3;
pub(crate) const M1: usize = 4;
pub(crate) const M2: usize = 5;
pub(crate) const MS: usize = 6;
pub(crate) const I: usize = 7;
pub(crate) const Z: usize = 8;
pub(crate) const UH: usize = 9;

/// Event function indices common to every loop; a [`Measured`] output's own events follow
/// from [`OUTPUT_EVENTS`], the settling band's two after them.
const EV_UPPER: usize = 0;
const EV_LOWER: usize = 1;
const EV_SIGN: usize = 2;
const EV_STOP_OUT: usize = 3;
const EV_STOP_IN: usize = 4;
/// Index of a [`Measured`] output's first own event.
pub(crate) const OUTPUT_EVENTS: usize = 5;

/// Typical magnitude of each state, for the finite-difference Jacobian's step and the
/// default absolute tolerances: 1 mm, 10 mm/s, 0.1 MPa, 0.1 g, 1 V.
pub(crate) const SCALE: [f64; STATES] = [1e-3, 1e-2, 1e5, 1e5, 1e-4, 1e-4, 1e-4, 1.0, 1.0, 1.0];

/// What drives the valve.
#[derive(Debug, Clone)]
pub enum Drive {
    /// The continuous law on the measured output's error.
    Continuous(Law),
    /// The law sampled with a zero-order hold (first sample at t = 0).
    Sampled(Sampled),
    /// A fixed voltage profile u(t) (open loop; for the mass-balance check).
    Voltage(fn(f64) -> f64),
}

/// The output a closed loop measures and controls, and the external force it puts on the
/// piston: what separates the position loop ([`Position`]) from the force loop through the
/// contact ([`force::ContactForce`]); everything else — plant, controller, events of the
/// valve and the end stops, the settling band — is [`ClosedLoop`]'s.
pub trait Measured: Clone + std::fmt::Debug {
    /// Number of the output's own event functions (written by [`Self::events`]).
    const EVENTS: usize;
    /// The sensor's gain from the output to the controller's input (1 for the position
    /// loop, whose controller acts on metres; K_s in V/N for the force loop).
    fn gain(&self) -> f64;
    /// The measured output at state `x` (m, or N).
    fn output(&self, x: &[f64]) -> f64;
    /// Its time derivative at `x`, given the piston's acceleration `dv` (computed only if
    /// asked for).
    fn rate(&self, x: &[f64], dv: impl FnOnce() -> f64) -> f64;
    /// The external force on the piston at `x` (the load F_L of Eq. 19), N.
    fn load(&self, x: &[f64]) -> f64;
    /// The output's own event functions at `x` (`g` has [`Self::EVENTS`] entries).
    fn events(&self, x: &[f64], g: &mut [f64]);
}

/// The position loop's output: the piston position y, against a static load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    /// The static load F_L, N (positive opposing extension).
    pub load: f64,
}

impl Measured for Position {
    const EVENTS: usize = 0;
    fn gain(&self) -> f64 {
        1.0
    }
    fn output(&self, x: &[f64]) -> f64 {
        x[Y]
    }
    fn rate(&self, x: &[f64], _: impl FnOnce() -> f64) -> f64 {
        x[V]
    }
    fn load(&self, _: &[f64]) -> f64 {
        self.load
    }
    fn events(&self, _: &[f64], _: &mut [f64]) {}
}

/// A closed loop on the nonlinear plant measuring `M`, as an [`ode::System`].
#[derive(Debug, Clone)]
pub struct ClosedLoop<M: Measured> {
    /// The plant.
    pub plant: NonlinearPlant,
    /// The controller (or voltage profile).
    pub drive: Drive,
    /// The measured output (and the load it puts on the piston).
    pub measured: M,
    /// The setpoint r of the output (m from mid-stroke, or N).
    pub setpoint: f64,
    /// The settling band as a fraction of the step |r − start|.
    pub band: f64,
    /// The output at the start of the step (y0, or F0; set by [`Self::initial_state`]).
    pub start: f64,
}

/// The closed position loop on the nonlinear plant.
pub type PositionLoop = ClosedLoop<Position>;

impl ClosedLoop<Position> {
    /// The loop of `cylinder` under `params`, driven by `drive` towards `setpoint` (m), held
    /// by the balance load [`held_force`], with a 2 % settling band.
    pub fn new(params: &Params, cylinder: Cylinder, drive: Drive, setpoint: f64) -> PositionLoop {
        ClosedLoop {
            plant: NonlinearPlant::new(params, cylinder),
            drive,
            measured: Position {
                load: held_force(params, &cylinder),
            },
            setpoint,
            band: ctrlkit::sim::DEFAULT_BAND,
            start: 0.0,
        }
    }
}

impl<M: Measured> ClosedLoop<M> {
    /// The initial state: the balance point at rest, the controller's integral zero and its
    /// derivative filter settled on the measured output; a sampled controller takes its
    /// first sample here. Sets [`Self::start`] to the output there.
    pub fn initial_state(&mut self, params: &Params) -> [f64; STATES] {
        let b = NonlinearPlant::balance_state(params);
        let mut x = [b.y, b.v, b.p1, b.p2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        self.start = self.measured.output(&x);
        let k = self.measured.gain();
        let (r, m) = (k * self.setpoint, k * self.start);
        match &mut self.drive {
            Drive::Continuous(law) => {
                let s = law.initial_state(0.0, r, m);
                x[I] = s[0];
                x[Z] = s[1];
            }
            Drive::Sampled(s) => {
                x[UH] = s.update(r, m).u;
                x[I] = s.state()[0];
                x[Z] = s.state()[1];
            }
            Drive::Voltage(f) => x[UH] = f(0.0),
        }
        x
    }

    /// The controller's (reference, measurement) at `x`, in its input unit.
    fn signals(&self, x: &[f64]) -> (f64, f64) {
        let k = self.measured.gain();
        (k * self.setpoint, k * self.measured.output(x))
    }

    /// The controller's output at (t, x): (unlimited, limited) voltage.
    pub(crate) fn voltage(&self, t: f64, x: &[f64]) -> (f64, f64) {
        match &self.drive {
            Drive::Continuous(law) => {
                let (r, m) = self.signals(x);
                let o = law.output(&[x[I], x[Z]], r, m);
                (o.unlimited, o.u)
            }
            Drive::Sampled(_) => (x[UH], x[UH]),
            Drive::Voltage(f) => {
                let u = f(t);
                let lim = self.plant.voltage_limit;
                (u, u.clamp(-lim, lim))
            }
        }
    }

    /// The output's rate of change at (t, x) (the right-hand side gives the acceleration).
    pub fn output_rate(&self, t: f64, x: &[f64]) -> f64 {
        self.measured.rate(x, || {
            let mut dx = [0.0; STATES];
            self.rhs(t, x, &mut dx);
            dx[V]
        })
    }

    /// The half width of the settling band, in the output's unit.
    pub(crate) fn step_size(&self) -> f64 {
        self.band * (self.setpoint - self.start).abs()
    }

    /// Indices of the settling band's two events.
    pub(crate) fn band_events(&self) -> [usize; 2] {
        let hi = OUTPUT_EVENTS + M::EVENTS;
        [hi, hi + 1]
    }
}

pub(crate) fn plant_state(x: &[f64]) -> State {
    State {
        y: x[Y],
        v: x[V],
        p1: x[P1],
        p2: x[P2],
    }
}

impl<M: Measured> System for ClosedLoop<M> {
    fn dim(&self) -> usize {
        STATES
    }

    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let s = plant_state(x);
        let (_, u) = self.voltage(t, x);
        // A refused state (the solver stepped outside the physical range) gives NaN, which
        // makes the solver fail with an error that names the time and state.
        let Ok((d, q)) = self.plant.rhs_and_flows(&s, u, self.measured.load(x)) else {
            dx.iter_mut().for_each(|d| *d = f64::NAN);
            return;
        };
        dx[Y] = d.y;
        dx[V] = d.v;
        dx[P1] = d.p1;
        dx[P2] = d.p2;
        dx[M1] = q.into_1;
        dx[M2] = q.into_2;
        dx[MS] = q.from_supply;
        let [di, dz] = match &self.drive {
            Drive::Continuous(law) => {
                let (r, m) = self.signals(x);
                law.rhs(&[x[I], x[Z]], r, m)
            }
            _ => [0.0, 0.0],
        };
        dx[I] = di;
        dx[Z] = dz;
        dx[UH] = 0.0;
    }

    fn jacobian_times(&self, t: f64, x: &[f64], v: &[f64], out: &mut [f64]) {
        scaled_jacobian_times(self, t, x, v, out);
    }

    fn event_count(&self) -> usize {
        OUTPUT_EVENTS + M::EVENTS + 2
    }

    fn events(&self, t: f64, x: &[f64], g: &mut [f64]) {
        let (unlimited, u) = self.voltage(t, x);
        let umax = self.plant.voltage_limit;
        let h = self.plant.cylinder.stroke() / 2.0;
        g[EV_UPPER] = umax - unlimited;
        g[EV_LOWER] = unlimited + umax;
        g[EV_SIGN] = u;
        g[EV_STOP_OUT] = h - x[Y];
        g[EV_STOP_IN] = x[Y] + h;
        let [hi, lo] = self.band_events();
        self.measured.events(x, &mut g[OUTPUT_EVENTS..hi]);
        let b = self.step_size();
        let e = self.measured.output(x) - self.setpoint;
        g[hi] = b - e;
        g[lo] = e + b;
    }

    /// The settling band's crossings only give the settling time: f does not depend on them.
    fn observe_only(&self, index: usize) -> bool {
        self.band_events().contains(&index)
    }

    /// On an end stop (|y| ≥ L/2, located by its events): the stop's spring of 1e8 N/m
    /// on the moving mass and the chamber at its dead volume are stiff.
    fn stiff(&self, _t: f64, x: &[f64]) -> bool {
        x[Y].abs() >= self.plant.cylinder.stroke() / 2.0
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        let Drive::Sampled(s) = &self.drive else {
            return None;
        };
        next_sample(s.period(), t)
    }

    fn on_event(&mut self, event: &Event, x: &mut [f64]) -> Action {
        if matches!(event.kind, EventKind::Time) {
            let (r, m) = self.signals(x);
            if let Drive::Sampled(s) = &mut self.drive {
                x[UH] = s.update(r, m).u;
                x[I] = s.state()[0];
                x[Z] = s.state()[1];
            }
        }
        Action::Continue
    }
}

/// The sample instant k·h after t; a t that is an instant up to rounding (the solver lands
/// on k·h as computed, which may differ from t/h·h by an ulp) counts as that instant, so the
/// next one is never within rounding of t.
pub(crate) fn next_sample(h: f64, t: f64) -> Option<f64> {
    let k = (t / h).round();
    let k = if (t - k * h).abs() <= 1e-9 * h {
        k
    } else {
        (t / h).floor()
    };
    Some((k + 1.0) * h)
}

/// J·v by a forward difference with a step scaled per state (`SCALE`): the states span
/// eleven orders of magnitude (m and Pa), so the solver's default of one σ for all would
/// perturb y by millimetres.
pub(crate) fn scaled_jacobian_times<S: System>(
    sys: &S,
    t: f64,
    x: &[f64],
    v: &[f64],
    out: &mut [f64],
) {
    let mut sigma = f64::INFINITY;
    for i in 0..STATES {
        if v[i] != 0.0 {
            sigma = sigma.min((x[i].abs() + SCALE[i]) / v[i].abs());
        }
    }
    if !sigma.is_finite() {
        out.iter_mut().for_each(|o| *o = 0.0);
        return;
    }
    sigma *= f64::EPSILON.sqrt();
    let mut xp = [0.0; STATES];
    for i in 0..STATES {
        xp[i] = x[i] + sigma * v[i];
    }
    let mut f0 = [0.0; STATES];
    sys.rhs(t, x, &mut f0);
    sys.rhs(t, &xp, out);
    for (o, f) in out.iter_mut().zip(&f0) {
        *o = (*o - f) / sigma;
    }
}

/// The solver's step budget of a closed-loop run (`simulate` shares it between the pieces
/// of a staircase setpoint): at ≈ 1–3 µs a step (release build), 2e6 steps bound a run to
/// seconds. A run through [`simulate`] stores every step (≈ 0.3 GB at the budget); one
/// through [`simulate_observed`], as `pumpgrind simulate` runs, stores none.
pub const MAX_STEPS: usize = 2_000_000;

/// The options of a closed-loop run: rtol and per-state absolute tolerances scaled by
/// `SCALE` times `rtol`, [`Method::Auto`]: Tsitouras 5(4) (explicit) while the loop is not
/// stiff, ESDIRK3(4) (implicit, L-stable, one-step, so the frequent event restarts cost
/// nothing) on an end stop ([`System::stiff`]: the stop's 1e8 N/m and the chamber at its
/// dead volume) and wherever the explicit method's own stiffness test finds its step held
/// by stability.
///
/// What costs time is following the loop's oscillation: the tuned PI leaves the D = 80 loop
/// in a small limit cycle (≈ 13 Hz, u crossing zero ≈ 26 times a second) because the valve's
/// gain differs 4.2× between the two flow directions. The explicit method follows it with 4×
/// fewer steps than ESDIRK3(4) and no Newton iterations (docs/benchmarks.md), and more
/// accurately (the 0.1 mm step's settling time at rtol 1e-8 is within 1.1e-6 of its
/// converged value, ESDIRK3(4)'s within 1.6e-5).
pub fn options(rtol: f64) -> Options {
    Options {
        rtol,
        atol: SCALE.iter().map(|s| s * rtol).collect(),
        method: Method::Auto,
        max_steps: MAX_STEPS,
        max_step: None,
    }
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Output times, s (every accepted step; repeated at events).
    pub t: Vec<f64>,
    /// Position y, m.
    pub y: Vec<f64>,
    /// Voltage u (after the limit), V.
    pub u: Vec<f64>,
    /// Rodless-chamber pressure P1, Pa.
    pub p1: Vec<f64>,
    /// Rod-chamber pressure P2, Pa.
    pub p2: Vec<f64>,
    /// Settling time to the band (the last located band crossing), s; `None` if the final
    /// state is outside the band.
    pub settling_time: Option<f64>,
    /// Time the controller output was held at ±u_max, s.
    pub saturated_s: f64,
    /// Whether the piston reached an end stop (|y| ≥ L/2).
    pub hit_end_stop: bool,
    /// Largest P1 and P2 seen, Pa.
    pub peak_pressure: (f64, f64),
    /// Air drawn from the supply, ∫ q_supply dt, kg.
    pub air_mass_kg: f64,
    /// The final state.
    pub x_end: Vec<f64>,
    /// The solver's work.
    pub stats: Stats,
}

/// Integrates `sys` from `x0` to `t_final` with `opts` and reduces the solution to a
/// [`Response`], its settling time the last located crossing of the band around the
/// setpoint (`None` if the final output is outside it). A solver failure is an error naming
/// the time and state.
pub fn simulate<M: Measured>(
    sys: &mut ClosedLoop<M>,
    x0: &[f64; STATES],
    t_final: f64,
    opts: &Options,
) -> Result<(Response, Solution)> {
    let sol = ode::integrate(sys, 0.0, x0, t_final, &Output::Steps, opts)?;
    let h = sys.plant.cylinder.stroke() / 2.0;
    let mut r = reduce(&sol, |t, x| sys.voltage(t, x), sys.plant.voltage_limit, h);
    if (sys.measured.output(&sol.x_end) - sys.setpoint).abs() < sys.step_size() {
        r.settling_time = Some(last_crossing(&sol, &sys.band_events()));
    }
    Ok((r, sol))
}

/// [`simulate`] without keeping the solution: every output point (each accepted step and
/// event, as [`Output::Steps`]) and event goes to `observer` as it is computed, and the
/// [`Response`] comes back with its traces (`t`, `y`, `u`, `p1`, `p2`) empty and every other
/// fact folded point by point (by a `Tally`), equal to [`simulate`]'s. The run's memory is then
/// the observer's, whatever its number of steps.
pub fn simulate_observed<M: Measured, O: Observer<ClosedLoop<M>>>(
    sys: &mut ClosedLoop<M>,
    x0: &[f64; STATES],
    t_final: f64,
    opts: &Options,
    observer: &mut O,
) -> Result<Response> {
    let h = sys.plant.cylinder.stroke() / 2.0;
    let mut live = Live {
        tally: Tally::new(sys.plant.voltage_limit, h),
        band: sys.band_events(),
        last_band: 0.0,
        inner: observer,
    };
    let sol = ode::integrate_observed(sys, 0.0, x0, t_final, opts, &mut live)?;
    let mut r = live.tally.response(&sol);
    if (sys.measured.output(&sol.x_end) - sys.setpoint).abs() < sys.step_size() {
        r.settling_time = Some(live.last_band);
    }
    Ok(r)
}

/// The observer of [`simulate_observed`]: the run's facts, the last band crossing, and the
/// caller's observer.
struct Live<'o, O> {
    tally: Tally,
    band: [usize; 2],
    last_band: f64,
    inner: &'o mut O,
}

impl<M: Measured, O: Observer<ClosedLoop<M>>> Observer<ClosedLoop<M>> for Live<'_, O> {
    fn point(&mut self, sys: &ClosedLoop<M>, t: f64, x: &[f64]) {
        self.tally.point(t, x, |t, x| sys.voltage(t, x));
        self.inner.point(sys, t, x);
    }

    fn event(&mut self, sys: &ClosedLoop<M>, record: EventRecord) {
        // As `last_crossing`: the latest crossing of either band event.
        if matches!(record.event.kind, EventKind::State { index, .. } if self.band.contains(&index))
        {
            self.last_band = self.last_band.max(record.event.t);
        }
        self.inner.event(sys, record);
    }
}

/// The overshoot of a step response from `y0` to `setpoint`, as a fraction of the step:
/// the largest (y − r)·sign(r − y0)/|r − y0| over the output times (every accepted step and
/// event), 0 if y never passes r. Read on the steps, not located: a peak between two steps
/// is missed by the interpolation error of the step, within the tolerance.
pub fn overshoot(response: &Response, setpoint: f64, y0: f64) -> f64 {
    let step = setpoint - y0;
    if step == 0.0 {
        return 0.0;
    }
    response
        .y
        .iter()
        .map(|y| (y - setpoint) * step.signum() / step.abs())
        .fold(0.0, f64::max)
}

/// The time of the last recorded crossing of the events `indices` (0 if none).
pub(crate) fn last_crossing(sol: &Solution, indices: &[usize]) -> f64 {
    sol.events
        .iter()
        .filter(
            |e| matches!(e.event.kind, EventKind::State { index, .. } if indices.contains(&index)),
        )
        .map(|e| e.event.t)
        .fold(0.0, f64::max)
}

/// The facts of a run that every loop reports (all but the settling time, left `None`):
/// traces, time at the voltage limit, end stops (half stroke `h`), peak pressures, air use.
/// `voltage(t, x)` gives the (unlimited, limited) controller output.
pub(crate) fn reduce(
    sol: &Solution,
    voltage: impl Fn(f64, &[f64]) -> (f64, f64),
    umax: f64,
    h: f64,
) -> Response {
    let n = sol.t.len();
    let mut tally = Tally::new(umax, h);
    let (mut y, mut u, mut p1, mut p2) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for (t, x) in sol.t.iter().zip(&sol.x) {
        y.push(x[Y]);
        u.push(tally.point(*t, x, &voltage));
        p1.push(x[P1]);
        p2.push(x[P2]);
    }
    Response {
        t: sol.t.clone(),
        y,
        u,
        p1,
        p2,
        ..tally.response(sol)
    }
}

/// The facts of a run that every loop reports, folded over its output points in time order
/// (each step and event): the time at the voltage limit, end stops (half stroke `h`), peak
/// pressures. It keeps only the previous point, so [`simulate`] (a stored solution replayed)
/// and [`simulate_observed`] (live) fold the same points the same way.
#[derive(Debug, Clone)]
pub(crate) struct Tally {
    umax: f64,
    h: f64,
    saturated_s: f64,
    hit_end_stop: bool,
    peak_pressure: (f64, f64),
    prev: Option<(f64, [f64; STATES])>,
}

impl Tally {
    pub(crate) fn new(umax: f64, h: f64) -> Tally {
        Tally {
            umax,
            h,
            saturated_s: 0.0,
            hit_end_stop: false,
            peak_pressure: (0.0, 0.0),
            prev: None,
        }
    }

    /// Folds the point (t, x) in; `voltage(t, x)` gives the (unlimited, limited) controller
    /// output. Returns the limited voltage at the point. Between two points no limit is
    /// crossed (crossings are events), so the state at the interval's midpoint tells whether
    /// the whole interval was saturated (as [`time_where`]).
    pub(crate) fn point(
        &mut self,
        t: f64,
        x: &[f64],
        voltage: impl Fn(f64, &[f64]) -> (f64, f64),
    ) -> f64 {
        self.peak_pressure.0 = self.peak_pressure.0.max(x[P1]);
        self.peak_pressure.1 = self.peak_pressure.1.max(x[P2]);
        self.hit_end_stop |= x[Y].abs() >= self.h;
        if let Some((t0, x0)) = &self.prev {
            let dt = t - t0;
            if dt > 0.0 {
                let mut mid = [0.0; STATES];
                for (m, (a, b)) in mid.iter_mut().zip(x0.iter().zip(x)) {
                    *m = 0.5 * (a + b);
                }
                if voltage(0.5 * (t + t0), &mid).0.abs() >= self.umax {
                    self.saturated_s += dt;
                }
            }
        }
        let mut keep = [0.0; STATES];
        keep.copy_from_slice(x);
        self.prev = Some((t, keep));
        voltage(t, x).1
    }

    /// The facts as a [`Response`] of the run that ended in `sol` (its traces empty, its
    /// settling time `None`).
    pub(crate) fn response(&self, sol: &Solution) -> Response {
        Response {
            t: Vec::new(),
            y: Vec::new(),
            u: Vec::new(),
            p1: Vec::new(),
            p2: Vec::new(),
            settling_time: None,
            saturated_s: self.saturated_s,
            hit_end_stop: self.hit_end_stop,
            peak_pressure: self.peak_pressure,
            air_mass_kg: sol.x_end[MS],
            x_end: sol.x_end.clone(),
            stats: sol.stats,
        }
    }
}

/// The time over which `holds(t, x)` is true, judged at each output interval's midpoint
/// (for a condition that changes only at events, which cut the intervals).
pub(crate) fn time_where(sol: &Solution, holds: impl Fn(f64, &[f64]) -> bool) -> f64 {
    let mut total = 0.0;
    for k in 1..sol.t.len() {
        let dt = sol.t[k] - sol.t[k - 1];
        if dt > 0.0 {
            let mid: Vec<f64> = sol.x[k - 1]
                .iter()
                .zip(&sol.x[k])
                .map(|(a, b)| 0.5 * (a + b))
                .collect();
            if holds(0.5 * (sol.t[k] + sol.t[k - 1]), &mid) {
                total += dt;
            }
        }
    }
    total
}

pub mod force;

#[cfg(test)]
mod tests;
