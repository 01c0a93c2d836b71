use super::*;
use crate::control::Pid;
use crate::pneumatic::loops::{Loop, closed_with};
use crate::pneumatic::plant::{Plant, Variant};
use crate::sim::ss::DisturbanceAt;
use crate::sim::{StepOptions, step_response};
use ctrlkit::runtime::{AntiWindup, DerivativeOn};

/// The PI `pumpgrind tune --bore 80 --stroke 100 --variant corrected` gives the D = 80
/// position loop (2 s, 2 % targets; the paper variant's PI, Kp = 9.08, leaves the corrected
/// loop unsettled and the nonlinear one in a 2 mm limit cycle).
const TUNED: Pid = Pid {
    kp: 2.356870432267965,
    ki: 0.09427481729071861,
    kd: 0.0,
    tf: 0.0,
};

fn setup() -> (Params, Cylinder) {
    let p = Params::defaults().unwrap();
    (p, Cylinder::from_mm(80.0, 25.0, 100.0).unwrap())
}

fn law(p: &Params, pid: Pid) -> Law {
    let u = p.voltage_limit();
    Law::new(pid, -u, u, AntiWindup::Clamping, DerivativeOn::Measurement).unwrap()
}

fn run(step: f64, drive: Drive, t_final: f64, rtol: f64) -> (PositionLoop, Response, Solution) {
    let (p, c) = setup();
    let mut sys = PositionLoop::new(&p, c, drive, step);
    let x0 = sys.initial_state(&p);
    let (r, sol) = simulate(&mut sys, &x0, t_final, &options(rtol)).unwrap();
    (sys, r, sol)
}

#[test]
fn at_rest_at_the_balance_point() {
    let (p, c) = setup();
    let mut sys = PositionLoop::new(&p, c, Drive::Continuous(law(&p, TUNED)), 0.0);
    let x0 = sys.initial_state(&p);
    let mut dx = [1.0; STATES];
    sys.rhs(0.0, &x0, &mut dx);
    // Zero error, zero integral: u = 0, no flow, the held load balances the pressures.
    assert_eq!(sys.voltage(0.0, &x0), (0.0, 0.0));
    for (i, d) in dx.iter().enumerate() {
        if i != V {
            assert_eq!(*d, 0.0, "state {i}");
        }
    }
    assert!(
        dx[V].abs() < 1e-12 * sys.measured.load / sys.plant.mass,
        "{}",
        dx[V]
    );
}

fn profile(t: f64) -> f64 {
    // Both valve directions (a 10 Hz sine off-centre). The piston drifts onto the inner stop
    // near t = 0.18 s, so the mass balance below is checked through a stop contact too.
    0.3 * (2.0 * std::f64::consts::PI * 10.0 * t).sin() - 0.05
}

#[test]
fn chamber_masses_are_the_integrals_of_their_flows() {
    let (p, c) = setup();
    let mut sys = PositionLoop::new(&p, c, Drive::Voltage(profile), 0.0);
    let x0 = sys.initial_state(&p);
    let t_end = 0.3;
    // Dense output on a fine grid, then the independent composite Simpson integral of the
    // flows recomputed from the states (the solver never sees this quadrature).
    let n = 30_000;
    let times: Vec<f64> = (0..=n).map(|k| t_end * k as f64 / n as f64).collect();
    let sol = ode::integrate(
        &mut sys,
        0.0,
        &x0,
        t_end,
        &Output::Times(times.clone()),
        &options(1e-9),
    )
    .unwrap();
    let mut q = [vec![], vec![], vec![]];
    for (t, x) in times.iter().zip(&sol.x) {
        let f = sys.plant.mass_flow(&plant_state(x), profile(*t)).unwrap();
        q[0].push(f.into_1);
        q[1].push(f.into_2);
        q[2].push(f.from_supply);
    }
    let h = t_end / n as f64;
    let simpson = |f: &[f64]| {
        let inner: f64 = f[1..n]
            .iter()
            .enumerate()
            .map(|(k, v)| if k % 2 == 0 { 4.0 } else { 2.0 } * v)
            .sum();
        (f[0] + f[n] + inner) * h / 3.0
    };
    for (j, state) in [M1, M2, MS].into_iter().enumerate() {
        let integral = simpson(&q[j]);
        let scale: f64 = q[j].iter().map(|v| v.abs()).sum::<f64>() * h;
        let m = sol.x_end[state];
        assert!(scale > 1e-5, "the flow {j} must be substantial: {scale}");
        assert!(
            (m - integral).abs() <= 1e-6 * scale,
            "state {state}: solver {m}, Simpson {integral}, scale {scale}"
        );
    }
    // Both directions were used: chamber 1 both filled and vented.
    assert!(q[0].iter().any(|v| *v > 0.0) && q[0].iter().any(|v| *v < 0.0));
}

/// Settling time of the linear corrected variant's unity loop under `pid`.
fn linear_settling(pid: &Pid) -> f64 {
    let (p, c) = setup();
    let plant = Plant::build(&p, c, Variant::Corrected).unwrap();
    let lp = closed_with(&plant, Loop::Position, Some(pid), DisturbanceAt::Output).unwrap();
    step_response(&lp.system, 0, 0, &lp.y_over_r, &StepOptions::default())
        .unwrap()
        .info
        .settling_time()
        .unwrap()
}

#[test]
fn small_step_settles_as_the_linear_corrected_variant() {
    let (p, _) = setup();
    let step = 1e-4;
    let (_, r, _) = run(step, Drive::Continuous(law(&p, TUNED)), 6.0, 1e-9);
    let ts = r.settling_time.expect("settles");
    let tl = linear_settling(&TUNED);
    let rel = (ts - tl) / tl;
    assert!(r.saturated_s == 0.0 && !r.hit_end_stop);
    assert!(rel.abs() < 0.01, "nonlinear {ts} vs linear {tl}: {rel}");
}

#[test]
fn halving_the_tolerances_changes_the_results_by_less_than_1e_6() {
    let (p, _) = setup();
    let (_, a, _) = run(1e-4, Drive::Continuous(law(&p, TUNED)), 4.0, 1e-10);
    let (_, b, _) = run(1e-4, Drive::Continuous(law(&p, TUNED)), 4.0, 5e-11);
    let (ta, tb) = (a.settling_time.unwrap(), b.settling_time.unwrap());
    let (ya, yb) = (a.x_end[Y], b.x_end[Y]);
    assert!(((ta - tb) / tb).abs() < 1e-6, "settling {ta} vs {tb}");
    assert!(((ya - yb) / yb).abs() < 1e-6, "final y {ya} vs {yb}");
}

#[test]
fn saturating_step_stays_inside_the_stroke_and_reports_saturation() {
    let (p, c) = setup();
    let h = c.stroke() / 2.0;
    // 60 mm on a 100 mm stroke from mid-stroke: the setpoint 10 mm beyond the end.
    let (_, r, _) = run(0.06, Drive::Continuous(law(&p, TUNED)), 2.0, 1e-7);
    assert!(r.hit_end_stop, "a 60 mm setpoint must reach the stop");
    let reach = r.y.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    // Past ±L/2 only by the stop's compression (< 1 mm, nonlinear.rs's bound), never out.
    assert!(reach - h < 1e-3, "{reach}");
    assert!(r.y.iter().all(|y| y.abs() < h + c.stroke() * 0.01));
    // 2.36 V/m × 60 mm = 0.14 V < 5 V: the tuned PI does not saturate at first; the integral
    // keeps growing against the stop until the clamp holds it at 5 V.
    assert!(r.settling_time.is_none());
    // A large step with a high gain saturates at once: Kp·r = 1000·0.02 = 20 V > 5 V.
    let hot = Pid::p(1000.0);
    let (_, r, _) = run(0.02, Drive::Continuous(law(&p, hot)), 0.5, 1e-7);
    assert!(r.saturated_s > 0.0, "{}", r.saturated_s);
    assert!(r.u.iter().any(|u| (u.abs() - 5.0).abs() < 1e-12));
    assert!(r.u.iter().all(|u| u.abs() <= 5.0));
    assert!(r.air_mass_kg > 0.0);
    assert!(r.peak_pressure.0 > p.p10());
}

#[test]
fn sampled_controller_tracks_the_continuous_one() {
    let (p, _) = setup();
    let s = Sampled::new(law(&p, TUNED), 1e-3, [0.0, 0.0]).unwrap();
    let (_, a, _) = run(1e-4, Drive::Sampled(s), 4.0, 1e-8);
    let (_, b, _) = run(1e-4, Drive::Continuous(law(&p, TUNED)), 4.0, 1e-8);
    let (ta, tb) = (a.settling_time.unwrap(), b.settling_time.unwrap());
    // At 1 kHz against a ≈ 2 s response the hold's h/2 delay is a 1e-3 effect.
    assert!(((ta - tb) / tb).abs() < 1e-2, "{ta} vs {tb}");
    // One restart per sample instant k·h, k = 1 … 3999 (t = 4 s is t_final).
    assert!(a.stats.restarts >= 3999, "{}", a.stats.restarts);
}

#[test]
fn plus_and_minus_steps_differ_on_the_nonlinear_plant() {
    // ±10 mm from mid-stroke under the same PI: +r fills chamber 1 from the supply
    // (subsonic at the balance point, the paper's K1, K3), −r vents it to atmosphere
    // (choked, ≈ 4.2× the gain), so the −r loop runs at a higher gain and rings. Measured
    // (rtol 1e-8, 4 s): +10 mm settles in 1.6812 s with 1.84 % overshoot; −10 mm overshoots
    // 25.2 % and is still crossing the 2 % band at 4 s (u changed sign 33 times).
    let (p, _) = setup();
    let (_, plus, _) = run(0.01, Drive::Continuous(law(&p, TUNED)), 4.0, 1e-8);
    let (_, minus, _) = run(-0.01, Drive::Continuous(law(&p, TUNED)), 4.0, 1e-8);
    let ts = plus.settling_time.expect("+10 mm settles");
    assert!((ts - 1.6812).abs() < 1e-3, "{ts}");
    assert!(minus.settling_time.is_none(), "{:?}", minus.settling_time);
    let (op, om) = (overshoot(&plus, 0.01, 0.0), overshoot(&minus, -0.01, 0.0));
    assert!((op - 0.0184).abs() < 1e-3, "+ overshoot {op}");
    assert!((om - 0.252).abs() < 5e-3, "− overshoot {om}");
    // The mirror images differ: the valve's gains are not symmetric.
    assert!(om > 10.0 * op);
}

#[test]
fn chamber_masses_match_a_gauss_quadrature_of_their_flows_to_1e_9() {
    // The flows recomputed from the states at 5-point Gauss–Legendre nodes of every step:
    // inside a step the flows are smooth (the valve's kinks at u = 0 are events, so step
    // ends), and the rule's error is far below the interpolant's, which is of the order of
    // the tolerance. A second run with the same options takes the same steps and reports
    // the states at the nodes.
    let (p, c) = setup();
    let t_end = 0.3;
    let opts = options(1e-11);
    let mut sys = PositionLoop::new(&p, c, Drive::Voltage(profile), 0.0);
    let x0 = sys.initial_state(&p);
    let steps = ode::integrate(&mut sys, 0.0, &x0, t_end, &Output::Steps, &opts).unwrap();
    let (xg, wg) = (
        [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683_1,
            0.0,
            0.538_469_310_105_683_1,
            0.906_179_845_938_664,
        ],
        [
            0.236_926_885_056_189_1,
            0.478_628_670_499_366_5,
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
        ],
    );
    let mut times = vec![];
    let mut weights = vec![];
    for w in steps.t.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b > a {
            for (x, wt) in xg.iter().zip(&wg) {
                times.push(0.5 * (a + b) + 0.5 * (b - a) * x);
                weights.push(0.5 * (b - a) * wt);
            }
        }
    }
    let sol = ode::integrate(
        &mut sys,
        0.0,
        &x0,
        t_end,
        &Output::Times(times.clone()),
        &opts,
    )
    .unwrap();
    assert_eq!(sol.stats.steps, steps.stats.steps);
    let mut integral = [0.0; 3];
    let mut scale = [0.0; 3];
    for ((t, x), w) in times.iter().zip(&sol.x).zip(&weights) {
        let f = sys.plant.mass_flow(&plant_state(x), profile(*t)).unwrap();
        for (j, q) in [f.into_1, f.into_2, f.from_supply].into_iter().enumerate() {
            integral[j] += w * q;
            scale[j] += w * q.abs();
        }
    }
    for (j, state) in [M1, M2, MS].into_iter().enumerate() {
        let m = sol.x_end[state];
        assert!(
            scale[j] > 1e-5,
            "the flow {j} must be substantial: {}",
            scale[j]
        );
        assert!(
            (m - integral[j]).abs() <= 1e-9 * scale[j],
            "state {state}: solver {m}, Gauss {}, scale {}, rel {:e}",
            integral[j],
            scale[j],
            (m - integral[j]).abs() / scale[j]
        );
    }
}
