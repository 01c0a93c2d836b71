//! The ODE integrator against closed forms of textbook systems: decay, the harmonic
//! oscillator, a stiff linear system (eigenvalues −1 and −1e6), Robertson's kinetics, a
//! bouncing ball (event times), a sampled (zero-order-hold) loop (time events), convergence
//! with the tolerance, bad arguments and failures.
#![cfg(feature = "ode")]

use ctrlkit::Error;
use ctrlkit::error::{InputError, NumericalError};
use ctrlkit::ode::{
    Action, Direction, Event, EventKind, EventRecord, Method, Observer, Options, Output, System,
    Termination, integrate, integrate_observed,
};
use proptest::prelude::*;

const METHODS: [Method; 5] = [
    Method::Bdf,
    Method::Esdirk34,
    Method::TrBdf2,
    Method::Tsit45,
    Method::Auto,
];

fn opts(rtol: f64, atol: f64, method: Method) -> Options {
    Options {
        rtol,
        atol: vec![atol],
        method,
        ..Options::default()
    }
}

/// dx/dt = −λx: x = x0·e^(−λt).
struct Decay(f64);
impl System for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -self.0 * x[0];
    }
}

/// x'' = −ω²x from (1, 0): x = cos ωt, v = −ω sin ωt.
struct Oscillator(f64);
impl System for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.0 * self.0 * x[0];
    }
}

/// A = [[a, b], [b, a]], a = −(1 + 1e6)/2, b = (1e6 − 1)/2: eigenvalues a + b = −1 (vector
/// [1, 1]) and a − b = −1e6 (vector [1, −1]). From x0 = [2, 0] = [1, 1] + [1, −1]:
/// x(t) = e^(−t)·[1, 1] + e^(−1e6·t)·[1, −1].
struct StiffLinear;
const A_STIFF: f64 = -(1.0 + 1e6) / 2.0;
const B_STIFF: f64 = (1e6 - 1.0) / 2.0;
impl System for StiffLinear {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = A_STIFF * x[0] + B_STIFF * x[1];
        dx[1] = B_STIFF * x[0] + A_STIFF * x[1];
    }
    fn jacobian_times(&self, _t: f64, _x: &[f64], v: &[f64], out: &mut [f64]) {
        out[0] = A_STIFF * v[0] + B_STIFF * v[1];
        out[1] = B_STIFF * v[0] + A_STIFF * v[1];
    }
}

fn stiff_exact(t: f64) -> [f64; 2] {
    let slow = (-t).exp();
    let fast = (-1e6 * t).exp();
    [slow + fast, slow - fast]
}

#[test]
fn decay_matches_the_exponential_with_every_method() {
    let ts: Vec<f64> = (0..=10).map(|k| 0.5 * k as f64).collect();
    for m in METHODS {
        let sol = integrate(
            &mut Decay(0.7),
            0.0,
            &[2.0],
            5.0,
            &Output::Times(ts.clone()),
            &opts(1e-9, 1e-12, m),
        )
        .unwrap();
        assert_eq!(sol.t, ts, "{m:?}");
        assert_eq!(sol.termination, Termination::Reached);
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let exact = 2.0 * (-0.7 * t).exp();
            // Global error ≲ 1000·rtol relative over 3.5 time constants.
            assert!(
                (x[0] - exact).abs() <= 1e-6 * exact,
                "{m:?} t={t}: {} vs {exact}",
                x[0]
            );
        }
        assert_eq!(sol.t_end, 5.0);
        assert!((sol.x_end[0] - 2.0 * (-3.5f64).exp()).abs() < 1e-6 * 2.0 * (-3.5f64).exp());
    }
}

#[test]
fn harmonic_oscillator_matches_cos_and_sin_over_ten_periods() {
    let w = 2.0 * std::f64::consts::PI; // period 1 s
    let ts: Vec<f64> = (0..=40).map(|k| 0.25 * k as f64).collect();
    for m in [Method::Bdf, Method::Esdirk34, Method::Tsit45] {
        let sol = integrate(
            &mut Oscillator(w),
            0.0,
            &[1.0, 0.0],
            10.0,
            &Output::Times(ts.clone()),
            &opts(1e-10, 1e-12, m),
        )
        .unwrap();
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let (s, c) = (w * t).sin_cos();
            assert!((x[0] - c).abs() < 1e-6, "{m:?} t={t}: x={} cos={c}", x[0]);
            assert!((x[1] + w * s).abs() < 1e-6 * w, "{m:?} t={t}: v={}", x[1]);
        }
    }
}

#[test]
fn stiff_linear_system_is_solved_in_few_steps_by_the_implicit_methods() {
    let ts = vec![1e-7, 1e-6, 1e-5, 1e-3, 0.1, 1.0, 5.0, 10.0];
    for m in [Method::Bdf, Method::Esdirk34, Method::TrBdf2, Method::Auto] {
        let sol = integrate(
            &mut StiffLinear,
            0.0,
            &[2.0, 0.0],
            10.0,
            &Output::Times(ts.clone()),
            &opts(1e-8, 1e-10, m),
        )
        .unwrap();
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let e = stiff_exact(*t);
            for i in 0..2 {
                assert!(
                    (x[i] - e[i]).abs() < 1e-6 * (1.0 + e[i].abs()),
                    "{m:?} t={t} x{i}: {} vs {}",
                    x[i],
                    e[i]
                );
            }
        }
        // An explicit method is held to h < 2.8e-6 s by stability: 10 s take > 3e6 steps.
        assert!(sol.stats.steps < 5_000, "{m:?}: {} steps", sol.stats.steps);
        if m == Method::Auto {
            // It starts explicit, finds its step held by stability and hands over.
            assert!(sol.stats.switches >= 1, "{:?}", sol.stats);
            assert!(sol.stats.implicit_steps > 0, "{:?}", sol.stats);
        } else {
            assert_eq!((sol.stats.switches, sol.stats.implicit_steps), (0, 0));
        }
    }
}

/// x' = −1 from x = 1 on the domain x ≥ 0 (f is NaN below it), stopped at the event
/// x = 1/4, i.e. t = 3/4. The error estimate is zero on a straight line, so the step doubles
/// until a stage point lands below x = 0: that attempt is rejected, and the next, shorter
/// one must succeed (diffsol's explicit stages used to keep the rejected attempt's NaN and
/// fail 40 times).
struct Domain;
impl System for Domain {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = if x[0] < 0.0 { f64::NAN } else { -1.0 };
    }
    fn event_count(&self) -> usize {
        1
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - 0.25;
    }
    fn on_event(&mut self, _e: &Event, _x: &mut [f64]) -> Action {
        Action::Stop
    }
}

#[test]
fn a_rejected_step_outside_the_domain_does_not_poison_the_next_one() {
    for m in METHODS {
        let sol = integrate(
            &mut Domain,
            0.0,
            &[1.0],
            10.0,
            &Output::Steps,
            &opts(1e-8, 1e-10, m),
        )
        .unwrap_or_else(|e| panic!("{m:?}: {e}"));
        assert_eq!(sol.termination, Termination::Stopped, "{m:?}");
        assert!((sol.t_end - 0.75).abs() < 1e-9, "{m:?}: {}", sol.t_end);
        assert!(sol.x.iter().all(|x| x[0] >= 0.0), "{m:?}");
    }
}

#[test]
fn stiff_system_with_an_explicit_method_hits_the_step_limit_instead_of_hanging() {
    let o = Options {
        max_steps: 2_000,
        ..opts(1e-8, 1e-10, Method::Tsit45)
    };
    let err = integrate(&mut StiffLinear, 0.0, &[2.0, 0.0], 10.0, &Output::Steps, &o).unwrap_err();
    let Error::Numerical(NumericalError::SolverFailed { .. }) = &err else {
        panic!("{err:?}")
    };
    let what = err.to_string();
    assert!(what.contains("step limit of 2000"), "{what}");
    assert!(what.contains("at t = "), "{what}");
    assert!(what.contains("x = ["), "{what}");
}

/// Robertson's kinetics (stiff, rate constants 0.04, 1e4, 3e7). Its reference values at
/// t = 40 (Hindmarsh's LSODE demonstration, Hairer & Wanner): y1 = 0.7158, y2 = 9.185e-6,
/// y3 = 0.2842. Mass is conserved: y1 + y2 + y3 = 1 (the right-hand side sums to zero).
struct Robertson;
impl System for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[2] = 3e7 * y[1] * y[1];
        dy[1] = -dy[0] - dy[2];
    }
}

#[test]
fn robertson_reaches_the_reference_values_and_conserves_mass() {
    for m in [Method::Bdf, Method::Esdirk34] {
        let o = Options {
            rtol: 1e-6,
            atol: vec![1e-8, 1e-14, 1e-8],
            method: m,
            ..Options::default()
        };
        let sol = integrate(
            &mut Robertson,
            0.0,
            &[1.0, 0.0, 0.0],
            40.0,
            &Output::Steps,
            &o,
        )
        .unwrap();
        let y = &sol.x_end;
        assert!((y[0] - 0.7158).abs() < 1e-4, "{m:?} {y:?}");
        assert!((y[1] - 9.185e-6).abs() < 1e-9, "{m:?} {y:?}");
        assert!((y[2] - 0.2842).abs() < 1e-4, "{m:?} {y:?}");
        for x in &sol.x {
            assert!((x.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{m:?} {x:?}");
        }
        assert!(sol.stats.steps < 2_000, "{m:?}: {}", sol.stats.steps);
    }
}

/// A ball dropped from h with restitution e. Contact k at t_k: t_1 = √(2h/g), the rebound
/// speed after contact k is e^k·v_1 (v_1 = g·t_1) and the flight lasts 2·e^k·v_1/g, so
/// t_(k+1) = t_k + 2·e^k·v_1/g.
struct Ball {
    g: f64,
    e: f64,
    stop_after: usize,
    contacts: usize,
}
impl System for Ball {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.g;
    }
    fn event_count(&self) -> usize {
        1
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0];
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Falling
    }
    fn on_event(&mut self, e: &Event, x: &mut [f64]) -> Action {
        assert_eq!(
            e.kind,
            EventKind::State {
                index: 0,
                rising: false
            }
        );
        self.contacts += 1;
        x[0] = 0.0;
        x[1] *= -self.e;
        if self.contacts >= self.stop_after {
            Action::Stop
        } else {
            Action::Continue
        }
    }
}

fn contact_times(h: f64, g: f64, e: f64, n: usize) -> Vec<f64> {
    let t1 = (2.0 * h / g).sqrt();
    let v1 = g * t1;
    let mut t = vec![t1];
    for k in 1..n {
        let prev = t[k - 1];
        t.push(prev + 2.0 * e.powi(k as i32) * v1 / g);
    }
    t
}

#[test]
fn bouncing_ball_contacts_match_the_closed_form() {
    let (h, g, e) = (2.0, 9.81, 0.8);
    let exact = contact_times(h, g, e, 8);
    for m in [Method::Bdf, Method::Esdirk34, Method::Tsit45] {
        let mut ball = Ball {
            g,
            e,
            stop_after: usize::MAX,
            contacts: 0,
        };
        let t_final = exact[7] + 0.01;
        let sol = integrate(
            &mut ball,
            0.0,
            &[h, 0.0],
            t_final,
            &Output::Steps,
            &opts(1e-10, 1e-12, m),
        )
        .unwrap();
        let found: Vec<f64> = sol.events.iter().map(|r| r.event.t).collect();
        assert_eq!(found.len(), 8, "{m:?}: {found:?}");
        for (k, (a, b)) in found.iter().zip(&exact).enumerate() {
            assert!((a - b).abs() < 1e-7, "{m:?} contact {k}: {a} vs {b}");
        }
        // Before each reset the ball is at the ground, falling at e^k·v_1.
        let v1 = g * exact[0];
        for (k, r) in sol.events.iter().enumerate() {
            assert!(r.before[0].abs() < 1e-7, "{m:?} {k}: {:?}", r.before);
            assert!(
                (r.before[1] + e.powi(k as i32) * v1).abs() < 1e-6,
                "{m:?} {k}"
            );
            assert_eq!(r.after[0], 0.0);
        }
        // The ball never goes below the ground.
        assert!(sol.x.iter().all(|x| x[0] > -1e-7), "{m:?}");
        assert_eq!(sol.stats.restarts, 8);
    }
}

/// An observer that counts the points and keeps only the highest one and the events' times.
#[derive(Default)]
struct Highest {
    points: usize,
    top: f64,
    last: (f64, Vec<f64>),
    events: Vec<f64>,
}
impl Observer<Ball> for Highest {
    fn point(&mut self, _sys: &Ball, t: f64, x: &[f64]) {
        self.points += 1;
        self.top = self.top.max(x[0]);
        self.last = (t, x.to_vec());
    }
    fn event(&mut self, _sys: &Ball, record: EventRecord) {
        self.events.push(record.event.t);
    }
}

/// `integrate_observed` hands over exactly the points and events `integrate` stores with
/// `Output::Steps` (same steps, same values), and stores none itself.
#[test]
fn observed_integration_sees_the_stored_points() {
    let (h, g, e) = (2.0, 9.81, 0.8);
    let t_final = contact_times(h, g, e, 8)[7] + 0.01;
    for m in METHODS {
        let ball = || Ball {
            g,
            e,
            stop_after: usize::MAX,
            contacts: 0,
        };
        let o = opts(1e-10, 1e-12, m);
        let stored = integrate(&mut ball(), 0.0, &[h, 0.0], t_final, &Output::Steps, &o).unwrap();
        let mut obs = Highest::default();
        let live = integrate_observed(&mut ball(), 0.0, &[h, 0.0], t_final, &o, &mut obs).unwrap();
        assert!(live.t.is_empty() && live.x.is_empty() && live.events.is_empty());
        assert_eq!(obs.points, stored.t.len(), "{m:?}");
        assert!(obs.points > 8 * 2, "{m:?}: {} points", obs.points);
        let top = stored.x.iter().fold(0.0, |a: f64, x| a.max(x[0]));
        assert_eq!(obs.top, top, "{m:?}");
        assert_eq!(obs.top, h);
        assert_eq!(obs.last.0, *stored.t.last().unwrap());
        assert_eq!(&obs.last.1, stored.x.last().unwrap());
        let times: Vec<f64> = stored.events.iter().map(|r| r.event.t).collect();
        assert_eq!(obs.events, times, "{m:?}");
        assert_eq!(live.stats, stored.stats);
        assert_eq!(live.x_end, stored.x_end);
    }
}

#[test]
fn an_event_can_stop_the_integration() {
    let mut ball = Ball {
        g: 9.81,
        e: 0.5,
        stop_after: 1,
        contacts: 0,
    };
    let sol = integrate(
        &mut ball,
        0.0,
        &[1.0, 0.0],
        10.0,
        &Output::Steps,
        &opts(1e-10, 1e-12, Method::Bdf),
    )
    .unwrap();
    let t1 = (2.0 / 9.81f64).sqrt();
    assert_eq!(sol.termination, Termination::Stopped);
    assert!((sol.t_end - t1).abs() < 1e-8);
    assert_eq!(sol.x_end[0], 0.0);
    assert!((sol.x_end[1] - 0.5 * 9.81 * t1).abs() < 1e-7);
    assert_eq!(sol.events.len(), 1);
}

/// A crossing the system does not ask for is passed over: g = x − 0.5 on a decay from 1
/// falls through zero once at ln 2/λ; asked for rising crossings only, nothing happens.
struct Threshold(Direction);
impl System for Threshold {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = -x[0];
    }
    fn event_count(&self) -> usize {
        1
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - 0.5;
    }
    fn direction(&self, _i: usize) -> Direction {
        self.0
    }
}

#[test]
fn event_directions_filter_crossings() {
    let o = opts(1e-10, 1e-12, Method::Bdf);
    let sol = integrate(
        &mut Threshold(Direction::Falling),
        0.0,
        &[1.0],
        2.0,
        &Output::Steps,
        &o,
    )
    .unwrap();
    assert_eq!(sol.events.len(), 1);
    assert!((sol.events[0].event.t - 2f64.ln()).abs() < 1e-8);
    let sol = integrate(
        &mut Threshold(Direction::Either),
        0.0,
        &[1.0],
        2.0,
        &Output::Steps,
        &o,
    )
    .unwrap();
    assert_eq!(sol.events.len(), 1);
    let sol = integrate(
        &mut Threshold(Direction::Rising),
        0.0,
        &[1.0],
        2.0,
        &Output::Steps,
        &o,
    )
    .unwrap();
    assert!(sol.events.is_empty());
    assert!((sol.x_end[0] - (-2f64).exp()).abs() < 1e-8);
}

/// dx/dt = u with u held between samples (zero-order hold) at T, u_k = −K·x(kT): the exact
/// discrete-time solution is x((k+1)T) = (1 − K·T)·x(kT), so x(kT) = (1 − K·T)^k·x0, and
/// between samples x is linear. The sample instants are time events (the hold is a jump of f).
struct Sampled {
    k: f64,
    period: f64,
    u: f64,
}
impl System for Sampled {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = self.u;
    }
    fn next_time_event(&self, t: f64) -> Option<f64> {
        // The sample index strictly after t; the small guard keeps t = k·T itself from
        // counting as its own next instant when k·T is not exactly representable.
        let k = (t / self.period * (1.0 + 1e-12) + 1e-12).floor() + 1.0;
        Some(k * self.period)
    }
    fn on_event(&mut self, e: &Event, x: &mut [f64]) -> Action {
        assert_eq!(e.kind, EventKind::Time);
        self.u = -self.k * x[0];
        Action::Continue
    }
}

#[test]
fn time_events_land_on_the_sample_instants_of_a_held_input() {
    let (k, period) = (3.0, 0.1);
    let ts: Vec<f64> = (0..=20).map(|i| i as f64 * 0.05).collect();
    for m in [Method::Bdf, Method::Esdirk34, Method::Tsit45] {
        let mut sys = Sampled {
            k,
            period,
            u: -k * 1.0,
        };
        let sol = integrate(
            &mut sys,
            0.0,
            &[1.0],
            1.0,
            &Output::Times(ts.clone()),
            &opts(1e-10, 1e-12, m),
        )
        .unwrap();
        let instants: Vec<f64> = sol.events.iter().map(|r| r.event.t).collect();
        assert_eq!(instants.len(), 9, "{m:?}: {instants:?}"); // 0.1 … 0.9 (1.0 is t_final)
        for (i, t) in instants.iter().enumerate() {
            assert!((t - (i + 1) as f64 * period).abs() < 1e-12, "{m:?}: {t}");
        }
        let r = 1.0 - k * period;
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let n = (t / period + 1e-9).floor();
            let xk = r.powf(n);
            let exact = xk - k * xk * (t - n * period); // linear between samples
            assert!(
                (x[0] - exact).abs() < 1e-9,
                "{m:?} t={t}: {} vs {exact}",
                x[0]
            );
        }
        assert!((sol.x_end[0] - r.powi(10)).abs() < 1e-9, "{m:?}");
    }
}

#[test]
fn output_at_steps_is_non_decreasing_and_spans_the_interval() {
    let mut ball = Ball {
        g: 9.81,
        e: 0.7,
        stop_after: usize::MAX,
        contacts: 0,
    };
    let sol = integrate(
        &mut ball,
        0.0,
        &[1.0, 0.0],
        2.0,
        &Output::Steps,
        &Options::default(),
    )
    .unwrap();
    assert_eq!(sol.t[0], 0.0);
    assert_eq!(*sol.t.last().unwrap(), 2.0);
    assert!(sol.t.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(sol.t.len(), sol.x.len());
}

#[test]
fn max_step_bounds_the_step() {
    let o = Options {
        max_step: Some(0.01),
        ..opts(1e-6, 1e-9, Method::Esdirk34)
    };
    let sol = integrate(&mut Decay(1.0), 0.0, &[1.0], 1.0, &Output::Steps, &o).unwrap();
    assert!(sol.t.windows(2).all(|w| w[1] - w[0] <= 0.01 + 1e-12));
    assert!(sol.t.len() >= 101);
}

/// x' = x² from 1 blows up at t = 1 (x = 1/(1 − t)): the failure names a time at 1 (an
/// implicit step may land a hair past the pole before its step size collapses).
struct BlowUp;
impl System for BlowUp {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
}

fn failure_time(what: &str) -> f64 {
    let rest = what
        .split("at t = ")
        .nth(1)
        .unwrap_or_else(|| panic!("{what}"));
    rest.split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{what}"))
}

#[test]
fn finite_time_blow_up_is_an_error_that_says_when_and_where() {
    for m in [Method::Bdf, Method::Esdirk34, Method::Tsit45] {
        let o = Options {
            max_steps: 20_000,
            ..opts(1e-8, 1e-10, m)
        };
        let err = integrate(&mut BlowUp, 0.0, &[1.0], 2.0, &Output::Steps, &o).unwrap_err();
        let Error::Numerical(NumericalError::SolverFailed { .. }) = &err else {
            panic!("{m:?} {err:?}")
        };
        let what = err.to_string();
        let t = failure_time(&what);
        assert!((t - 1.0).abs() < 1e-3, "{m:?}: {what}");
        assert!(what.contains("x = ["), "{what}");
    }
}

/// f turns NaN after t = 0.5: an error, not a hang and not a truncated answer.
struct NanAfterHalf;
impl System for NanAfterHalf {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = if t > 0.5 { f64::NAN } else { -x[0] };
    }
}

#[test]
fn a_non_finite_right_hand_side_is_an_error() {
    for m in METHODS {
        let err = integrate(
            &mut NanAfterHalf,
            0.0,
            &[1.0],
            1.0,
            &Output::Steps,
            &opts(1e-6, 1e-9, m),
        )
        .unwrap_err();
        let Error::Numerical(NumericalError::SolverFailed { .. }) = &err else {
            panic!("{m:?} {err:?}")
        };
        let what = err.to_string();
        let t = failure_time(&what);
        // Every step that evaluates f past 0.5 fails, so the last accepted time is ≤ 0.5.
        assert!(t > 0.0 && t <= 0.5, "{m:?}: {what}");
    }
}

fn refused(r: ctrlkit::Result<ctrlkit::ode::Solution>, key: &str) {
    match r {
        Err(Error::Input(InputError::Invalid { param, .. })) => assert_eq!(param.to_string(), key),
        other => panic!("expected {key} refused, got {other:?}"),
    }
}

#[test]
fn bad_tolerances_and_arguments_are_refused() {
    let run = |o: Options, t0: f64, x0: &[f64], tf: f64, out: Output| {
        integrate(&mut Decay(1.0), t0, x0, tf, &out, &o)
    };
    let d = Options::default;
    for rtol in [0.0, -1e-6, f64::NAN, f64::INFINITY, 1.0] {
        refused(
            run(Options { rtol, ..d() }, 0.0, &[1.0], 1.0, Output::Steps),
            "rtol",
        );
    }
    for a in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        refused(
            run(
                Options {
                    atol: vec![a],
                    ..d()
                },
                0.0,
                &[1.0],
                1.0,
                Output::Steps,
            ),
            "atol[0]",
        );
    }
    refused(
        run(
            Options {
                atol: vec![1e-9, 1e-9],
                ..d()
            },
            0.0,
            &[1.0],
            1.0,
            Output::Steps,
        ),
        "atol",
    );
    refused(
        run(
            Options {
                atol: vec![],
                ..d()
            },
            0.0,
            &[1.0],
            1.0,
            Output::Steps,
        ),
        "atol",
    );
    refused(
        run(
            Options {
                max_steps: 0,
                ..d()
            },
            0.0,
            &[1.0],
            1.0,
            Output::Steps,
        ),
        "max_steps",
    );
    refused(
        run(
            Options {
                max_step: Some(0.0),
                ..d()
            },
            0.0,
            &[1.0],
            1.0,
            Output::Steps,
        ),
        "max_step",
    );
    refused(run(d(), 0.0, &[1.0], 0.0, Output::Steps), "t_final");
    refused(run(d(), 0.0, &[1.0], f64::NAN, Output::Steps), "t_final");
    refused(run(d(), f64::NAN, &[1.0], 1.0, Output::Steps), "t0");
    refused(run(d(), 0.0, &[f64::NAN], 1.0, Output::Steps), "x0[0]");
    refused(run(d(), 0.0, &[1.0, 2.0], 1.0, Output::Steps), "x0");
    refused(
        run(d(), 0.0, &[1.0], 1.0, Output::Times(vec![0.5, 1.5])),
        "output time 1",
    );
    refused(
        run(d(), 0.0, &[1.0], 1.0, Output::Times(vec![0.5, 0.2])),
        "output time 1",
    );
    refused(
        run(d(), 0.0, &[1.0], 1.0, Output::Times(vec![-0.1])),
        "output time 0",
    );
}

/// A time event that is not in the future would never be reached: refused, not looped on.
struct StuckClock;
impl System for StuckClock {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = 1.0;
    }
    fn next_time_event(&self, _t: f64) -> Option<f64> {
        Some(0.0)
    }
}

#[test]
fn a_time_event_in_the_past_is_an_error() {
    let err = integrate(
        &mut StuckClock,
        0.0,
        &[0.0],
        1.0,
        &Output::Steps,
        &Options::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::Numerical(NumericalError::SolverFailed { .. })),
        "{err:?}"
    );
}

#[test]
fn halving_the_tolerances_changes_the_oscillator_little() {
    // At rtol = 1e-9 the result at t_final = 10 periods moves by less than 1e-6 when the
    // tolerances are halved (the global error is a small multiple of the tolerance).
    let w = 2.0 * std::f64::consts::PI;
    for m in [Method::Bdf, Method::Esdirk34] {
        let run = |tol: f64| {
            integrate(
                &mut Oscillator(w),
                0.0,
                &[1.0, 0.0],
                10.0,
                &Output::Steps,
                &opts(tol, tol * 1e-2, m),
            )
            .unwrap()
            .x_end
        };
        let a = run(1e-9);
        let b = run(5e-10);
        assert!((a[0] - b[0]).abs() < 1e-6, "{m:?}: {a:?} {b:?}");
        assert!((a[1] - b[1]).abs() < 1e-6 * w, "{m:?}: {a:?} {b:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// For dx/dt = −λx over 3 time constants: halving the tolerance changes x(t_final) by
    /// less than 100·rtol relative, and the error at rtol = 1e-10 is smaller than at 1e-5.
    #[test]
    fn decay_converges_with_the_tolerance(lambda in 0.1f64..10.0, method in 0usize..3) {
        let m = [Method::Bdf, Method::Esdirk34, Method::Tsit45][method];
        let tf = 3.0 / lambda;
        let exact = (-3.0f64).exp();
        let run = |rtol: f64| {
            integrate(&mut Decay(lambda), 0.0, &[1.0], tf, &Output::Steps, &opts(rtol, rtol * 1e-3, m))
                .unwrap()
                .x_end[0]
        };
        let (a, b) = (run(1e-8), run(5e-9));
        prop_assert!((a - b).abs() < 100.0 * 1e-8 * exact, "{} {}", a, b);
        let coarse = (run(1e-5) - exact).abs();
        let fine = (run(1e-10) - exact).abs();
        prop_assert!(fine < coarse, "fine {} coarse {}", fine, coarse);
        prop_assert!(fine < 1e-7 * exact, "fine {}", fine);
    }
}

/// A ball falling from 1 m under g with an observed threshold at 0.5 m and a bounce at 0
/// (acting, restitution 1/2).
struct Watched;
impl System for Watched {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -9.81;
    }
    fn event_count(&self) -> usize {
        2
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] - 0.5;
        g[1] = x[0];
    }
    fn direction(&self, index: usize) -> Direction {
        if index == 1 {
            Direction::Falling
        } else {
            Direction::Either
        }
    }
    fn observe_only(&self, index: usize) -> bool {
        index == 0
    }
    fn on_event(&mut self, e: &Event, x: &mut [f64]) -> Action {
        assert!(
            matches!(e.kind, EventKind::State { index: 1, .. }),
            "an observed event must not reach on_event: {e:?}"
        );
        x[0] = 0.0;
        x[1] *= -0.5;
        Action::Continue
    }
}

#[test]
fn observed_events_are_located_without_a_restart() {
    let g = 9.81f64;
    let o = opts(1e-10, 1e-12, Method::Esdirk34);
    let sol = integrate(&mut Watched, 0.0, &[1.0, 0.0], 1.0, &Output::Steps, &o).unwrap();
    // Down through 0.5 m at √(2·0.5/g); the bounce at t1 = √(2/g) with rebound speed
    // v1 = g·t1/2 peaks at v1²/(2g) = 0.25 m < 0.5 m (the threshold is crossed once) and
    // lands after 2·v1/g = t1, at 2·t1 = 0.903 s < 1 s.
    let t_half = (1.0 / g).sqrt();
    let t1 = (2.0 / g).sqrt();
    let kinds: Vec<(usize, f64)> = sol
        .events
        .iter()
        .map(|e| match e.event.kind {
            EventKind::State { index, .. } => (index, e.event.t),
            EventKind::Time => (99, e.event.t),
        })
        .collect();
    assert_eq!(kinds.len(), 3, "{kinds:?}");
    assert_eq!(kinds[0].0, 0);
    assert!((kinds[0].1 - t_half).abs() < 1e-8, "{kinds:?}");
    assert_eq!((kinds[1].0, kinds[2].0), (1, 1));
    assert!((kinds[1].1 - t1).abs() < 1e-8, "{kinds:?}");
    assert!((kinds[2].1 - 2.0 * t1).abs() < 1e-8, "{kinds:?}");
    assert_eq!(sol.events[0].before, sol.events[0].after);
    assert!((sol.events[0].before[0] - 0.5).abs() < 1e-9);
    assert_eq!((sol.stats.restarts, sol.stats.observed), (2, 1));
    // The same run without the observer takes the same steps.
    let plain = integrate(&mut Ball1, 0.0, &[1.0, 0.0], 1.0, &Output::Steps, &o).unwrap();
    assert_eq!(plain.stats.steps, sol.stats.steps);
}

/// [`Watched`] without its observed event.
struct Ball1;
impl System for Ball1 {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -9.81;
    }
    fn event_count(&self) -> usize {
        1
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = x[0];
    }
    fn direction(&self, _index: usize) -> Direction {
        Direction::Falling
    }
    fn on_event(&mut self, _e: &Event, x: &mut [f64]) -> Action {
        x[0] = 0.0;
        x[1] *= -0.5;
        Action::Continue
    }
}
