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
