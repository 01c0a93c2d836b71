//! Step responses and StepInfo against MATLAB's documented examples, the exact response by
//! partial fractions (an independent path, written out here), second-order closed forms and
//! the settling times of the default cylinders listed in docs/paper.md.

use pumpgrind::error::CoreInputError;
use pumpgrind::sim::signal::Signal;
use pumpgrind::sim::simulate::{Grid, simulate};
use pumpgrind::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use pumpgrind::sim::stepinfo::NotSettled;
use pumpgrind::sim::{StepOptions, StepResponse, step_response};
use pumpgrind::{C64, Cylinder, Params, Plant, Tf, Variant};

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::from_descending(num, den).unwrap()
}

fn step(g: &Tf) -> StepResponse {
    let ss = StateSpace::from_tf(g).unwrap();
    step_response(&ss, 0, 0, g, &StepOptions::default()).unwrap()
}

/// The exact step response y(t) = G(0) + Σ N(p)/(p·D'(p))·e^{p·t} over the (distinct) poles.
struct Exact {
    dc: f64,
    terms: Vec<(C64, C64)>,
}

impl Exact {
    fn new(g: &Tf) -> Exact {
        let dd = g.den().derivative();
        let terms = g
            .den()
            .roots()
            .unwrap()
            .into_iter()
            .map(|p| (p, g.num().eval_complex(p) / (p * dd.eval_complex(p))))
            .collect();
        Exact {
            dc: g.num().coeff(0) / g.den().coeff(0),
            terms,
        }
    }
    fn y(&self, t: f64) -> f64 {
        self.dc
            + self
                .terms
                .iter()
                .map(|(p, r)| (r * (p * t).exp()).re)
                .sum::<f64>()
    }
    fn dy(&self, t: f64) -> f64 {
        self.terms
            .iter()
            .map(|(p, r)| (r * p * (p * t).exp()).re)
            .sum::<f64>()
    }
    /// Bisection for f(t) = 0 on a bracket.
    fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        let fa = f(a);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (f(m) > 0.0) == (fa > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }
    /// Metrics by dense scanning of the exact response and bisection.
    fn metrics(&self, t_end: f64, band: f64) -> (f64, f64, f64, f64, f64) {
        let n = 400_000;
        let dt = t_end / n as f64;
        let yf = self.dc;
        let first = |level: f64| {
            let k = (0..n).find(|&k| self.y(k as f64 * dt) >= level).unwrap();
            Self::bisect(|t| self.y(t) - level, (k - 1) as f64 * dt, k as f64 * dt)
        };
        let rise = first(0.9 * yf) - first(0.1 * yf);
        let last = (0..n)
            .rev()
            .find(|&k| (self.y(k as f64 * dt) - yf).abs() > band * yf)
            .unwrap();
        let (a, b) = (last as f64 * dt, (last + 1) as f64 * dt);
        let s = if self.y(a) > yf { 1.0 } else { -1.0 };
        let settle = Self::bisect(|t| s * (self.y(t) - yf) - band * yf, a, b);
        let kmax = (0..n)
            .max_by(|&i, &j| self.y(i as f64 * dt).total_cmp(&self.y(j as f64 * dt)))
            .unwrap();
        let tp = Self::bisect(
            |t| self.dy(t),
            (kmax - 1) as f64 * dt,
            (kmax + 1) as f64 * dt,
        );
        let peak = self.y(tp);
        (rise, settle, peak, tp, 100.0 * (peak - yf) / yf)
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn matlab_stepinfo_example_1() {
    // MATLAB documentation, stepinfo: tf([1 5 5],[1 1.65 5 6.5 2]) prints RiseTime 3.8456,
    // SettlingTime 27.9762, SettlingMin 2.0689, SettlingMax 2.6873, Overshoot 7.4915,
    // Peak 2.6873, PeakTime 8.0530 (read off its sample grid), final value 2.5.
    let g = tf(&[1.0, 5.0, 5.0], &[1.0, 1.65, 5.0, 6.5, 2.0]);
    let i = step(&g).info;
    assert!(i.is_settled());
    let within = |got: Option<f64>, want: f64, tol: f64| {
        let got = got.unwrap();
        assert!(rel(got, want) <= tol, "got {got}, MATLAB {want}");
    };
    within(i.rise_time(), 3.8456, 0.02);
    within(i.settling_time(), 27.9762, 0.02);
    within(i.settling_min(), 2.0689, 0.02);
    within(i.settling_max(), 2.6873, 0.02);
    within(i.overshoot(), 7.4915, 0.02);
    within(i.peak(), 2.6873, 0.02);
    within(i.peak_time(), 8.0530, 0.02);
    assert_eq!(i.steady_state(), Some(2.5));
    // Continuous-time values by partial fractions, to 1e-6.
    let (rise, settle, peak, tp, os) = Exact::new(&g).metrics(40.0, 0.02);
    for (got, want) in [
        (i.rise_time(), rise),
        (i.settling_time(), settle),
        (i.peak(), peak),
        (i.peak_time(), tp),
        (i.overshoot(), os),
    ] {
        let got = got.unwrap();
        assert!(rel(got, want) < 1e-6, "got {got}, exact {want}");
    }
    // The continuous-time overshoot, by the partial fractions above: 7.5130 % (MATLAB's
    // 7.4915 % is read off its sample grid).
    assert!((i.overshoot().unwrap() - 7.5130).abs() < 5e-5);
}

#[test]
fn matlab_stepinfo_example_2() {
    // tf([8 18 32],[1 6 14 24]): RiseTime 0.2087, SettlingTime 3.4972, Overshoot 26.5302 %,
    // Peak 1.6871 at 0.5987.
    let g = tf(&[8.0, 18.0, 32.0], &[1.0, 6.0, 14.0, 24.0]);
    let i = step(&g).info;
    for (got, want) in [
        (i.rise_time(), 0.2087),
        (i.settling_time(), 3.4972),
        (i.overshoot(), 26.5302),
        (i.peak(), 1.6871),
        (i.peak_time(), 0.5987),
    ] {
        assert!(rel(got.unwrap(), want) <= 0.02, "{got:?} vs {want}");
    }
    let (rise, settle, peak, tp, os) = Exact::new(&g).metrics(6.0, 0.02);
    for (got, want) in [
        (i.rise_time().unwrap(), rise),
        (i.settling_time().unwrap(), settle),
        (i.peak().unwrap(), peak),
        (i.peak_time().unwrap(), tp),
        (i.overshoot().unwrap(), os),
    ] {
        assert!(rel(got, want) < 1e-6, "got {got}, exact {want}");
    }
}

#[test]
fn second_order_closed_forms() {
    for &(wn, zeta) in &[
        (1.0, 0.1),
        (3.0, 0.3),
        (50.0, 0.5),
        (0.2, 0.7),
        (196.0, 0.0102),
    ] {
        let g = tf(&[wn * wn], &[1.0, 2.0 * zeta * wn, wn * wn]);
        let i = step(&g).info;
        let wd = wn * (1.0f64 - zeta * zeta).sqrt();
        let os = 100.0 * (-std::f64::consts::PI * zeta / (1.0f64 - zeta * zeta).sqrt()).exp();
        let tp = std::f64::consts::PI / wd;
        assert!(
            rel(i.overshoot().unwrap(), os) < 1e-8,
            "ζ={zeta}: {:?} vs {os}",
            i.overshoot()
        );
        assert!(
            rel(i.peak_time().unwrap(), tp) < 1e-8,
            "ζ={zeta}: {:?} vs {tp}",
            i.peak_time()
        );
        assert!(rel(i.peak().unwrap(), 1.0 + os / 100.0) < 1e-8);
    }
}

#[test]
fn times_do_not_depend_on_the_grid() {
    let g = tf(&[1.0, 5.0, 5.0], &[1.0, 1.65, 5.0, 6.5, 2.0]);
    let ss = StateSpace::from_tf(&g).unwrap();
    let base = step(&g).info;
    // 41 samples over 40 s is coarse (ω_max·h ≈ 2.2): the metrics come from a fine grid then.
    for samples in [41, 3_001, 7_919, 20_000] {
        let opts = StepOptions {
            t_final: Some(40.0),
            samples: Some(samples),
            ..StepOptions::default()
        };
        let i = step_response(&ss, 0, 0, &g, &opts).unwrap().info;
        for (a, b) in [
            (i.rise_time(), base.rise_time()),
            (i.settling_time(), base.settling_time()),
            (i.peak_time(), base.peak_time()),
            (i.overshoot(), base.overshoot()),
        ] {
            assert!(
                rel(a.unwrap(), b.unwrap()) < 1e-9,
                "{samples}: {a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn simulation_matches_the_exact_response() {
    // The badly scaled plant loop, sampled finely: every sample within 1e-10 of the exact
    // partial-fraction response (relative to the final value).
    let params = Params::defaults().unwrap();
    let c = Cylinder::from_mm(25.0, 10.0, 25.0).unwrap();
    let plant = Plant::build(&params, c, Variant::Paper).unwrap();
    let cl = plant.position.tf.unity_feedback().unwrap();
    let exact = Exact::new(&cl);
    let ss = closed_loop(
        &StateSpace::from_tf(&plant.position.tf).unwrap(),
        None,
        None,
        DisturbanceAt::Output,
    )
    .unwrap();
    let grid = Grid::new(4.0, 40_001).unwrap();
    let tr = simulate(&ss, &[Signal::step(1.0), Signal::Zero], grid, &[0]).unwrap();
    let worst = (0..grid.samples())
        .map(|k| (tr.y()[0][k] - exact.y(grid.time(k))).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-10, "worst error {worst:e}");
}

#[test]
fn default_cylinders_settle_as_in_notes() {
    // docs/paper.md (cross-checks), paper variant, 2 % band, continuous time, strokes 100 / 80 / 50 / 25 mm.
    let notes = [
        (80.0, 25.0, [20.00, 20.00, 20.00, 20.00]),
        (50.0, 20.0, [7.811, 7.812, 7.812, 7.812]),
        (32.0, 12.0, [3.191, 3.198, 3.202, 3.197]),
        (25.0, 10.0, [1.998, 2.051, 1.993, 1.975]),
    ];
    let params = Params::defaults().unwrap();
    for (d, rod, times) in notes {
        for (l, want) in [100.0, 80.0, 50.0, 25.0].into_iter().zip(times) {
            let c = Cylinder::from_mm(d, rod, l).unwrap();
            let plant = Plant::build(&params, c, Variant::Paper).unwrap();
            let g = &plant.position.tf;
            let ss = closed_loop(
                &StateSpace::from_tf(g).unwrap(),
                None,
                None,
                DisturbanceAt::Output,
            )
            .unwrap();
            let i = step_response(
                &ss,
                0,
                0,
                &g.unity_feedback().unwrap(),
                &StepOptions::default(),
            )
            .unwrap()
            .info;
            let ts = i.settling_time().unwrap();
            // docs/paper.md gives 4 digits: within half a unit of the last one.
            assert!(
                (ts - want).abs() <= 0.0051 * want / want.max(10.0) * 10.0,
                "D={d} L={l}: {ts} vs {want}"
            );
        }
    }
}

#[test]
fn responses_that_do_not_settle() {
    // Integrator: steady state +inf, nothing else.
    let i = step(&tf(&[1.0], &[1.0, 1.0, 0.0])).info;
    assert_eq!(i.not_settled(), Some(NotSettled::Integrating));
    assert_eq!(i.steady_state(), Some(f64::INFINITY));
    assert_eq!(
        (i.settling_time(), i.rise_time(), i.peak()),
        (None, None, None)
    );
    // Unstable.
    let i = step(&tf(&[1.0], &[1.0, -1.0, 2.0])).info;
    assert_eq!(i.not_settled(), Some(NotSettled::Unstable));
    assert_eq!(i.steady_state(), None);
    // Undamped.
    let i = step(&tf(&[1.0], &[1.0, 0.0, 4.0])).info;
    assert_eq!(i.not_settled(), Some(NotSettled::Undamped));
    assert!(!i.is_settled());
    // So lightly damped (ζ = 5e-7) that a grid resolving it until it settles would need
    // ~1e8 samples: its modal form answers it exactly (overshoot e^{−πζ/√(1−ζ²)}), and
    // the trajectory is still plotted on its bounded grid.
    let i = step(&tf(&[1.0], &[1.0, 1e-6, 1.0])).info;
    assert!(i.is_settled());
    let os = 100.0 * (-std::f64::consts::PI * 5e-7 / (1.0 - 2.5e-13_f64).sqrt()).exp();
    assert!((i.overshoot().unwrap() - os).abs() < 1e-10, "{i:?}");
    assert_eq!(i.steady_state(), Some(1.0));
    // A user horizon shorter than the settling time sets the trajectory only: the metrics
    // are those of the continuous response (they used to be cut off at t_final).
    let g = tf(&[1.0], &[1.0, 0.1, 1.0]);
    let opts = StepOptions {
        t_final: Some(5.0),
        ..StepOptions::default()
    };
    let short = step_response(&StateSpace::from_tf(&g).unwrap(), 0, 0, &g, &opts).unwrap();
    assert_eq!(short.trajectory.grid().t_final(), 5.0);
    assert_eq!(short.info, step(&g).info);
    assert!(short.info.settling_time().unwrap() > 70.0);
}

#[test]
fn improper_transfer_functions_are_refused() {
    let g = tf(&[1.0, 0.0, 1.0], &[1.0, 1.0]);
    assert!(matches!(
        StateSpace::from_tf(&g),
        Err(ctrlkit::Error::Input(CoreInputError::Improper {
            num_degree: 2,
            den_degree: 1
        }))
    ));
}

#[test]
fn pulse_edges_between_samples_are_exact() {
    // First-order lag 1/(s + 1) driven by pulses of width 0.3 s every 1 s from 0.25 s: the
    // exact response is a sum of shifted steps; the grid (h = 0.1) puts every edge between
    // samples.
    let g = tf(&[1.0], &[1.0, 1.0]);
    let ss = StateSpace::from_tf(&g).unwrap();
    let pulse = Signal::Pulse {
        amplitude: 2.0,
        period: 1.0,
        width: 0.3,
        delay: 0.25,
    };
    let grid = Grid::new(5.0, 51).unwrap();
    let tr = simulate(&ss, std::slice::from_ref(&pulse), grid, &[0]).unwrap();
    let step_at = |t: f64, t0: f64| {
        if t >= t0 {
            1.0 - (-(t - t0)).exp()
        } else {
            0.0
        }
    };
    for k in 0..grid.samples() {
        let t = grid.time(k);
        let mut want = 0.0;
        for p in 0..5 {
            let on = 0.25 + p as f64;
            want += 2.0 * (step_at(t, on) - step_at(t, on + 0.3));
        }
        assert!(
            (tr.y()[0][k] - want).abs() < 1e-12,
            "t={t}: {} vs {want}",
            tr.y()[0][k]
        );
    }
    assert_eq!(tr.input_values(0).unwrap()[3], 2.0); // t = 0.3 lies inside the first pulse
}

#[test]
fn ramp_response_is_exact() {
    // 1/(s + 2) driven by the ramp 3·t: y = 3·(t/2 − 1/4 + e^{−2t}/4).
    let g = tf(&[1.0], &[1.0, 2.0]);
    let ss = StateSpace::from_tf(&g).unwrap();
    let grid = Grid::new(3.0, 31).unwrap();
    let ramp = Signal::Ramp {
        slope: 3.0,
        delay: 0.0,
    };
    let tr = simulate(&ss, &[ramp], grid, &[0]).unwrap();
    for k in 0..grid.samples() {
        let t = grid.time(k);
        let want = 3.0 * (t / 2.0 - 0.25 + (-2.0 * t).exp() / 4.0);
        assert!((tr.y()[0][k] - want).abs() < 1e-12);
    }
}

#[test]
fn loop_outputs_and_disturbances() {
    // G = 1/(s + 1), C = 4 (controller as a constant TF), unity feedback.
    // Closed loop Y/R = 4/(s + 5): y_ss = 0.8, e_ss = 0.2, u_ss = 0.8.
    let g = StateSpace::from_tf(&tf(&[1.0], &[1.0, 1.0])).unwrap();
    let c = StateSpace::from_tf(&tf(&[4.0], &[1.0])).unwrap();
    for at in [DisturbanceAt::Input, DisturbanceAt::Output] {
        let cl = closed_loop(&g, Some(&c), None, at).unwrap();
        let grid = Grid::new(10.0, 1001).unwrap();
        let tr = simulate(&cl, &[Signal::step(1.0), Signal::Zero], grid, &[0, 1, 2]).unwrap();
        let last = grid.samples() - 1;
        assert!((tr.y()[0][last] - 0.8).abs() < 1e-12);
        assert!((tr.y()[1][last] - 0.2).abs() < 1e-12);
        assert!((tr.y()[2][last] - 0.8).abs() < 1e-12);
        // A unit disturbance alone: at the output, Y/D = 1/(1 + L) → (s+1)/(s+5) → 0.2;
        // at the input, Y/D = G/(1 + L) → 1/(s + 5) → 0.2 as well, but starting from 0.
        let tr = simulate(&cl, &[Signal::Zero, Signal::step(1.0)], grid, &[0]).unwrap();
        assert!((tr.y()[0][last] - 0.2).abs() < 1e-12);
        let y0 = tr.y()[0][0];
        match at {
            DisturbanceAt::Output => assert!((y0 - 1.0).abs() < 1e-12),
            DisturbanceAt::Input => assert!(y0.abs() < 1e-12),
        }
    }
}
