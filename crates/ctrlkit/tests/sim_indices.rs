//! Every public function of `ctrlkit::sim` that takes an input, output or recorded-signal
//! index refuses an out-of-range one with an error (issue 10, item 4), tried with
//! `usize::MAX` and with the first index past the end; and the step metrics' two states
//! (settled / not settled) each answer consistently through the accessors.

use ctrlkit::Tf;
use ctrlkit::sim::interval::{Interval, Model};
use ctrlkit::sim::signal::Signal;
use ctrlkit::sim::simulate::{Grid, Trajectory, simulate};
use ctrlkit::sim::ss::StateSpace;
use ctrlkit::sim::stepinfo::{NotSettled, StepInfo, StepWorkspace, step_metrics};
use ctrlkit::sim::window::{Nature, windowed_step_info};
use ctrlkit::sim::{StepOptions, step_response, step_response_with};

/// 1/(s² + 2s + 1): one input, one output, two states.
fn plant() -> (Tf, StateSpace) {
    let g = Tf::from_descending(&[1.0], &[1.0, 2.0, 1.0]).unwrap();
    let ss = StateSpace::from_tf(&g).unwrap();
    (g, ss)
}

fn trajectory(ss: &StateSpace) -> Trajectory {
    simulate(
        ss,
        &[Signal::step(1.0)],
        Grid::new(10.0, 401).unwrap(),
        &[0],
    )
    .unwrap()
}

/// The double pole at −1, steady state 1.
fn nature() -> Nature {
    Nature {
        y_final: Some(1.0),
        integrating: None,
        max_real: -1.0,
        undamped: false,
        omega_max: 1.0,
    }
}

const BAD: [usize; 2] = [1, usize::MAX];

#[test]
fn check_channel_and_output_refuse_out_of_range() {
    let (_, ss) = plant();
    assert!(ss.check_channel(0, 0).is_ok());
    assert!(ss.check_output(0).is_ok());
    for bad in BAD {
        assert!(ss.check_channel(bad, 0).is_err());
        assert!(ss.check_channel(0, bad).is_err());
        assert!(ss.check_output(bad).is_err());
    }
}

#[test]
fn with_input_integrator_refuses_out_of_range() {
    let (_, ss) = plant();
    assert_eq!(ss.with_input_integrator(0).unwrap().states(), 3);
    for bad in BAD {
        assert!(ss.with_input_integrator(bad).is_err());
    }
}

#[test]
fn simulate_refuses_an_output_out_of_range() {
    let (_, ss) = plant();
    let grid = Grid::new(1.0, 11).unwrap();
    for bad in BAD {
        assert!(simulate(&ss, &[Signal::step(1.0)], grid, &[0, bad]).is_err());
    }
}

#[test]
fn trajectory_scale_refuses_an_input_out_of_range_and_changes_nothing() {
    let (_, ss) = plant();
    let mut tr = trajectory(&ss);
    let before = tr.clone();
    for bad in BAD {
        assert!(tr.scale(bad, 2.0).is_err());
        assert_eq!(tr, before);
    }
    tr.scale(0, 2.0).unwrap();
    // Linear from rest: y doubles, sample by sample.
    for (a, b) in tr.y()[0].iter().zip(&before.y()[0]) {
        assert_eq!(*a, 2.0 * b);
    }
}

#[test]
fn trajectory_input_values_refuses_out_of_range() {
    let (_, ss) = plant();
    let tr = trajectory(&ss);
    assert_eq!(tr.input_values(0).unwrap()[5], 1.0);
    for bad in BAD {
        assert!(tr.input_values(bad).is_err());
    }
}

#[test]
fn trajectory_state_and_time_past_the_grid_read_the_last_sample() {
    let (_, ss) = plant();
    let tr = trajectory(&ss);
    let last = tr.grid().samples() - 1;
    assert_eq!(tr.state(usize::MAX), tr.state(last));
    assert!(tr.time(usize::MAX).is_finite());
    assert_eq!(tr.time(last), 10.0);
}

#[test]
fn step_response_refuses_a_channel_out_of_range() {
    let (g, ss) = plant();
    let opts = StepOptions::default();
    let windowed = StepOptions {
        resolve: Some(1.0),
        ..opts
    };
    for o in [opts, windowed] {
        assert!(step_response(&ss, 0, 0, &g, &o).is_ok());
        for bad in BAD {
            assert!(step_response(&ss, bad, 0, &g, &o).is_err());
            assert!(step_response(&ss, 0, bad, &g, &o).is_err());
            let ws = &mut StepWorkspace::default();
            assert!(step_response_with(&ss, bad, 0, &g, &o, ws).is_err());
            assert!(step_response_with(&ss, 0, bad, &g, &o, ws).is_err());
        }
    }
}

#[test]
fn step_metrics_refuses_a_channel_out_of_range() {
    let (g, ss) = plant();
    let ws = &mut StepWorkspace::default();
    assert!(step_metrics(&ss, 0, 0, &g, 0.02, ws).is_ok());
    for bad in BAD {
        assert!(step_metrics(&ss, bad, 0, &g, 0.02, ws).is_err());
        assert!(step_metrics(&ss, 0, bad, &g, 0.02, ws).is_err());
    }
}

#[test]
fn windowed_step_info_refuses_a_slot_or_output_out_of_range() {
    let (_, ss) = plant();
    let tr = trajectory(&ss);
    assert!(windowed_step_info(&tr, 0, 0, nature(), 0.02).is_ok());
    for bad in BAD {
        assert!(windowed_step_info(&tr, bad, 0, nature(), 0.02).is_err());
        assert!(windowed_step_info(&tr, 0, bad, nature(), 0.02).is_err());
    }
}

#[test]
fn model_and_interval_refuse_an_output_out_of_range() {
    let (_, ss) = plant();
    let x = [0.0, 0.0];
    let u = [1.0];
    assert!(Model::new(&ss, 0).is_ok());
    // From rest with u = 1 the output starts at D·u = 0.
    assert_eq!(Interval::new(&ss, 0, &x, &u, 0.1).unwrap().value(0.0), 0.0);
    for bad in BAD {
        assert!(Model::new(&ss, bad).is_err());
        assert!(Interval::new(&ss, bad, &x, &u, 0.1).is_err());
    }
    // A state or input of the wrong length, over an interval long enough to be cut into
    // pieces (‖A‖·h > 4), is refused rather than indexed past.
    let m = Model::new(&ss, 0).unwrap();
    assert!(m.interval(&x, &u, 100.0).is_ok());
    for (xs, us) in [
        (&x[..1], &u[..]),
        (&x[..], &[][..]),
        (&[0.0; 3][..], &u[..]),
    ] {
        assert!(m.interval(xs, us, 100.0).is_err());
        assert!(Interval::new(&ss, 0, xs, us, 100.0).is_err());
    }
}

/// Settled ⇔ a settling time and no reason; not settled ⇔ a reason and no settling time.
fn consistent(i: &StepInfo) {
    assert_eq!(i.is_settled(), i.settling_time().is_some(), "{i:?}");
    assert_eq!(i.is_settled(), i.not_settled().is_none(), "{i:?}");
    if i.is_settled() {
        assert!(i.steady_state().is_some() && i.peak().is_some(), "{i:?}");
    }
}

#[test]
fn step_info_states_are_consistent() {
    let (g, ss) = plant();
    let settled = step_response(&ss, 0, 0, &g, &StepOptions::default()).unwrap();
    consistent(&settled.info);
    assert!(settled.info.is_settled());
    assert_eq!(settled.info.band(), 0.02);
    // (1 + t)·e^{−t} = 0.02 at t ≈ 5.834: the 2 % settling time of a critically damped pair.
    let ts = settled.info.settling_time().unwrap();
    assert!(((1.0 + ts) * (-ts).exp() - 0.02).abs() < 1e-9, "{ts}");

    let integ = Tf::from_descending(&[1.0], &[1.0, 0.0]).unwrap();
    let sys = StateSpace::from_tf(&integ).unwrap();
    let i = step_response(&sys, 0, 0, &integ, &StepOptions::default())
        .unwrap()
        .info;
    consistent(&i);
    assert_eq!(i.not_settled(), Some(NotSettled::Integrating));
    assert_eq!((i.peak(), i.rise_time()), (None, None));

    // A window too short to settle: not settled within the horizon, with what it saw.
    let tr = simulate(
        &ss,
        &[Signal::step(1.0)],
        Grid::new(2.0, 201).unwrap(),
        &[0],
    )
    .unwrap();
    let w = windowed_step_info(&tr, 0, 0, nature(), 0.02).unwrap();
    consistent(&w);
    assert_eq!(w.not_settled(), Some(NotSettled::Horizon));
    // Monotone: the window's peak is its last sample, y(2) = 1 − 3·e^{−2}.
    let y2 = 1.0 - 3.0 * (-2.0f64).exp();
    assert!((w.peak().unwrap() - y2).abs() < 1e-12, "{w:?}");
    assert_eq!(w.overshoot(), Some(0.0));
}

#[test]
fn symmetric_realisations_have_poles_and_repeated_axis_pairs_grow() {
    // nalgebra's Schur stalls on the companion of s⁴ + 1 (orthogonal); the similar matrix
    // answers. Its poles e^{±jπ/4}, e^{±j3π/4}: two in the right half-plane.
    let g = Tf::from_descending(&[1.0], &[1.0, 0.0, 0.0, 0.0, 1.0]).unwrap();
    let sys = StateSpace::from_tf(&g).unwrap();
    let p = sys.poles().unwrap();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (re, im) in [(h, h), (h, -h), (-h, h), (-h, -h)] {
        assert!(
            p.iter()
                .any(|z| (z.re - re).abs() < 1e-12 && (z.im - im).abs() < 1e-12),
            "{p:?}"
        );
    }
    let i = step_response(&sys, 0, 0, &g, &StepOptions::default())
        .unwrap()
        .info;
    assert_eq!(i.not_settled(), Some(NotSettled::Unstable));
    // (s² + 1)²: y = 1 − cos t − (t/2)·sin t grows without bound: unstable, not undamped
    // (which is kept for a simple pair, whose response stays bounded).
    let g = Tf::from_descending(&[1.0], &[1.0, 0.0, 2.0, 0.0, 1.0]).unwrap();
    let sys = StateSpace::from_tf(&g).unwrap();
    let i = step_response(&sys, 0, 0, &g, &StepOptions::default())
        .unwrap()
        .info;
    assert_eq!(i.not_settled(), Some(NotSettled::Unstable));
    let g = Tf::from_descending(&[1.0], &[1.0, 0.0, 1.0]).unwrap();
    let sys = StateSpace::from_tf(&g).unwrap();
    let i = step_response(&sys, 0, 0, &g, &StepOptions::default())
        .unwrap()
        .info;
    assert_eq!(i.not_settled(), Some(NotSettled::Undamped));
}

#[test]
fn a_negligible_slow_mode_does_not_stretch_the_trajectory() {
    // T(s) = (s + a)/((s + 1.001·a)·(s + 1)), a = 1e-5: a slow pole beside its zero, its
    // step residue (p + a)/(p·(p + 1)) ≈ 1e-3 inside the band, so the step settles with the
    // fast mode: 1 − e^{−t} + 1e-3 within 2 % at t = −ln(0.021) = 3.86 s. The pole-based horizon,
    // 1.5·ln(5000)/1e-5 = 1.3e6 s, drew the response in a plot as two points;
    // the trajectory now spans 10 times the settling or peak time.
    let a = 1e-5;
    let g = Tf::from_descending(&[1.0, a], &[1.0, 1.0 + 1.001 * a, 1.001 * a]).unwrap();
    let sys = StateSpace::from_tf(&g).unwrap();
    let r = step_response(&sys, 0, 0, &g, &StepOptions::default()).unwrap();
    let ts = r.info.settling_time().unwrap();
    // e^{−ts}·1.00000001 = 0.02 + 9.99e-4·e^{−1.001e-5·ts}, solved by fixed point here.
    let mut want = 4.0f64;
    for _ in 0..50 {
        want = -((0.02 + 9.99e-4 * (-1.001e-5 * want).exp()) / 1.000_000_01).ln();
    }
    assert!((ts - want).abs() < 1e-3, "{ts} vs {want}");
    let grid = r.trajectory.grid();
    let t_end = grid.time(grid.samples() - 1);
    // Ten times what there is to see: the settling time or the peak (the 1e-3 tail peaks
    // after the fast mode has gone, near 18 s).
    let seen = ts.max(r.info.peak_time().unwrap_or(0.0));
    assert!(
        (t_end - 10.0 * seen).abs() <= 1e-9 * t_end,
        "{t_end} vs {seen}"
    );
    assert!(t_end < 1e3, "{t_end}");
    assert!(grid.samples() >= 1001);
}
