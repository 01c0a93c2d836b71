//! The tuner on a plant with a time-scale separation of 1e9: an integrator, a slow lag of
//! τ = 133.7 s and a fast one at ω_f = 2e6 rad/s, G = K/(s·(τs + 1)·(s/ω_f + 1)). A PI
//! controller's integral tail sits at the settling band for the default integral corners, so
//! the settling time jumps across the window as Kp varies; the search's candidates there
//! used to come back unresolved (a grid for 2e6 rad/s over hours), which the search read as
//! "too slow", so it climbed to gains of 93 % overshoot and reported that no PI design meets
//! the limits at any settling time from 2 s to 8.8e12 s, or that 3341 s was the slowest
//! reachable when 8192 s was asked. Every claim is checked here against designs re-measured
//! through the grid path of the step metrics (`step_metrics_on_grid`, which shares no code
//! with the tuner's evaluation or the modal form), and against the tuner itself: when it
//! says the fastest it found is X s, a target of 1.05·X must be met.

use ctrlkit::Tf;
use ctrlkit::control::{Form, Pid};
use ctrlkit::freq::margins;
use ctrlkit::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use ctrlkit::sim::stepinfo::{StepInfo, StepWorkspace, step_metrics_on_grid};
use ctrlkit::tune::{StopReason, Target, tune};

const K: f64 = 0.5008;
const TAU: f64 = 133.7;
const OMEGA_F: f64 = 2e6;

fn plant() -> Tf {
    // s·(τs + 1)·(s/ω_f + 1) = (τ/ω_f)·s³ + (τ + 1/ω_f)·s² + s.
    Tf::from_descending(&[K], &[TAU / OMEGA_F, TAU + 1.0 / OMEGA_F, 1.0, 0.0]).unwrap()
}

/// The unit step of the closed loop of `pid` around the plant, on the grid path.
fn on_grid(pid: &Pid) -> StepInfo {
    let g = plant();
    let c = pid.tf().unwrap();
    let cl = closed_loop(
        &StateSpace::from_tf(&g).unwrap(),
        Some(&StateSpace::from_tf(&c).unwrap()),
        None,
        DisturbanceAt::Output,
    )
    .unwrap();
    let channel = c.series(&g).unwrap().unity_feedback().unwrap();
    step_metrics_on_grid(&cl, 0, 0, &channel, 0.02, &mut StepWorkspace::default()).unwrap()
}

/// `pid` meets every limit of `target` but (perhaps) the window, re-measured on the grid;
/// returns its settling time.
fn meets_the_limits(pid: &Pid, target: &Target) -> f64 {
    let i = on_grid(pid);
    let ts = i
        .settling_time()
        .unwrap_or_else(|| panic!("{pid:?}: {i:?}"));
    assert!(i.overshoot().unwrap() <= target.overshoot, "{pid:?}: {i:?}");
    let l = pid.tf().unwrap().series(&plant()).unwrap();
    let m = margins(&l).unwrap();
    assert!(m.phase_margin >= target.phase_margin, "{pid:?}: {m:?}");
    assert!(m.gain_margin_db >= target.gain_margin_db, "{pid:?}: {m:?}");
    ts
}

#[test]
fn a_slow_target_is_met() {
    for t in [8192.0, 65536.0] {
        let target = Target {
            settling_time: t,
            ..Target::default()
        };
        let r = tune(&plant(), Form::Pi, target).unwrap();
        assert_eq!(r.stop, StopReason::Met, "T = {t}: {r:?}");
        let ts = meets_the_limits(&r.best.pid, &target);
        assert!((0.9 * t..=t).contains(&ts), "T = {t}: {ts}");
        let reported = r.best.step.settling_time().unwrap();
        assert!((reported - ts).abs() <= 1e-6 * ts, "{reported} vs {ts}");
    }
}

#[test]
fn a_fast_target_is_explained_by_the_fastest_design_found() {
    let target = Target::default(); // 2 s
    let r = tune(&plant(), Form::Pi, target).unwrap();
    assert!(matches!(r.stop, StopReason::Infeasible { .. }), "{r:?}");
    let why = r.infeasibility.unwrap();
    assert!(why.cause.is_some(), "a computed reason: {why:?}");
    let fastest = why.achievable_settling_time.unwrap();
    // The design returned is that fastest one, with every other limit met.
    let ts = meets_the_limits(&r.best.pid, &target);
    assert!((ts - fastest).abs() <= 1e-6 * ts, "{ts} vs {fastest}");
    // The lag bounds what PI can do: PM ≥ 45° needs ∠L(jω_c) ≥ −135°, and ∠L ≤ −90° −
    // atan(ω_c·τ) (the integrator and the lag; PI and the fast lag only lower it), so the
    // crossover ω_c ≤ 1/τ, and a loop of that bandwidth takes longer than τ to settle.
    assert!(fastest > TAU, "{fastest}");
    // The tuner's own claim: a target just above what it found is met.
    let near = Target {
        settling_time: 1.05 * fastest,
        ..target
    };
    let r2 = tune(&plant(), Form::Pi, near).unwrap();
    assert_eq!(
        r2.stop,
        StopReason::Met,
        "T = {}: {r2:?}",
        near.settling_time
    );
    meets_the_limits(&r2.best.pid, &near);
}

/// The fastest PI design is the same from any infeasible target, and it is the P limit: on
/// K/(s·(τs + 1)) the integral only adds a slow tail (settling grows with ω_i = Ki/Kp), so
/// the infimum over PI is P control with the overshoot at its 2 % cap, a second-order loop
/// s² + s/τ + K·Kp/τ of ζ = −ln 0.02/√(π² + ln² 0.02) = 0.7797, ω_n = 1/(2ζτ). Its peak
/// touches 1.02, so it settles when it first reaches 0.98:
/// 1 − e^{−ζω_n t}·(cos ω_d t + ζ/√(1 − ζ²)·sin ω_d t) = 0.98 (t = 751.1 s for τ = 133.7 s;
/// the fast lag moves it by about 1/(ω_f·τ)). The searches alone found 1030 s from a 2-s
/// target and 835 s from a 300-s one.
#[test]
fn the_fastest_pi_design_is_the_p_limit_from_any_target() {
    let z = {
        let l = 0.02f64.ln();
        -l / (std::f64::consts::PI.powi(2) + l * l).sqrt()
    };
    let wn = 1.0 / (2.0 * z * TAU);
    let wd = wn * (1.0 - z * z).sqrt();
    let y = |t: f64| {
        1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
    };
    // y rises monotonically to its peak at π/ω_d: bisect y = 0.98 below it.
    let (mut lo, mut hi) = (0.0, std::f64::consts::PI / wd);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if y(m) < 0.98 {
            lo = m;
        } else {
            hi = m;
        }
    }
    let p_limit = lo;
    assert!((p_limit - 751.1).abs() < 0.1, "{p_limit}");
    let kp_limit = wn * wn * TAU / K;
    let mut found = Vec::new();
    for t in [2.0, 30.0, 300.0] {
        let target = Target {
            settling_time: t,
            ..Target::default()
        };
        let r = tune(&plant(), Form::Pi, target).unwrap();
        assert!(matches!(r.stop, StopReason::Infeasible { .. }), "{r:?}");
        let fastest = r.infeasibility.unwrap().achievable_settling_time.unwrap();
        let ts = meets_the_limits(&r.best.pid, &target);
        assert!((ts - fastest).abs() <= 1e-6 * ts, "{ts} vs {fastest}");
        assert!(
            (fastest / p_limit - 1.0).abs() < 2e-4,
            "T = {t}: {fastest} vs the P limit {p_limit}"
        );
        assert!(
            (r.best.pid.kp / kp_limit - 1.0).abs() < 2e-3,
            "{:?}",
            r.best.pid
        );
        found.push(fastest);
    }
    let spread = found.iter().cloned().fold(0.0, f64::max)
        / found.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread < 1.0 + 1e-4, "{found:?}");
}
