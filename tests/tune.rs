//! `pumpgrind tune`: every tuned design re-checked by an independent path — the closed loop
//! C·G/(1 + C·G) multiplied out here from the reported gains and the plant's coefficients,
//! its poles found by this file's own Aberth iteration, the step response written as partial
//! fractions y(t) = y_f + Σ r_i·e^{p_i·t} and evaluated densely until every mode is below
//! 1e-12 (so the horizon provably covers the slowest mode). The tuner runs in-process (the
//! library), so the suite does not pay for the debug binary.

use assert_cmd::Command;
use pumpgrind::control::{Form, Pid};
use pumpgrind::tune::{Cause, Limit, StopReason, Target, tune};
use pumpgrind::{C64, Cylinder, ParamSet, Params, Plant, Variant, pneumatic};
use serde_json::Value;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn json(args: &[&str]) -> (Value, i32) {
    let out = pumpgrind().args(args).arg("--json").output().unwrap();
    let code = out.status.code().unwrap();
    (
        serde_json::from_slice(&out.stdout).unwrap_or(Value::Null),
        code,
    )
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} not a number"))
}

/// Product of polynomials in descending powers.
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = a.len().max(b.len());
    let pad = |p: &[f64]| {
        let mut v = vec![0.0; n - p.len()];
        v.extend_from_slice(p);
        v
    };
    pad(a).iter().zip(pad(b)).map(|(x, y)| x + y).collect()
}

/// C(s) = Kp + Ki/s + Kd·s/(Tf·s + 1) as (num, den), descending.
fn pid(kp: f64, ki: f64, kd: f64, tf: f64) -> (Vec<f64>, Vec<f64>) {
    let filt = if kd != 0.0 { vec![tf, 1.0] } else { vec![1.0] };
    let integ = if ki != 0.0 { vec![1.0, 0.0] } else { vec![1.0] };
    let mut num = mul(&mul(&[kp], &integ), &filt);
    if ki != 0.0 {
        num = add(&num, &mul(&[ki], &filt));
    }
    if kd != 0.0 {
        num = add(&num, &mul(&[kd], &mul(&integ, &[1.0, 0.0])));
    }
    (num, mul(&integ, &filt))
}

fn horner(p: &[f64], z: C64) -> C64 {
    p.iter().fold(C64::new(0.0, 0.0), |acc, &c| acc * z + c)
}

fn deriv(p: &[f64]) -> Vec<f64> {
    let n = p.len() - 1;
    p[..n]
        .iter()
        .enumerate()
        .map(|(i, c)| c * (n - i) as f64)
        .collect()
}

/// Roots of a polynomial (descending), by the Aberth–Ehrlich iteration.
fn roots(p: &[f64]) -> Vec<C64> {
    let p: Vec<f64> = p.iter().map(|c| c / p[0]).collect();
    let n = p.len() - 1;
    let dp = deriv(&p);
    // Start on a circle of the Cauchy bound's radius.
    let r = 1.0 + p[1..].iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    let mut z: Vec<C64> = (0..n)
        .map(|k| C64::from_polar(r, 0.4 + 2.0 * std::f64::consts::PI * k as f64 / n as f64))
        .collect();
    for _ in 0..2000 {
        let mut moved = 0.0_f64;
        for i in 0..n {
            let ratio = horner(&p, z[i]) / horner(&dp, z[i]);
            let s: C64 = (0..n)
                .filter(|&j| j != i)
                .map(|j| C64::new(1.0, 0.0) / (z[i] - z[j]))
                .sum();
            let w = ratio / (C64::new(1.0, 0.0) - ratio * s);
            if w.re.is_finite() && w.im.is_finite() {
                z[i] -= w;
                moved = moved.max(w.norm() / z[i].norm().max(1e-300));
            }
        }
        if moved < 1e-15 {
            break;
        }
    }
    z
}

/// Step metrics from the partial fractions of Y/R = n/d: (settling time, overshoot %).
fn exact_metrics(n: &[f64], d: &[f64], band: f64) -> (f64, f64) {
    let poles = roots(d);
    assert!(poles.iter().all(|p| p.re < 0.0), "unstable: {poles:?}");
    let dd = deriv(d);
    let yf = n[n.len() - 1] / d[d.len() - 1];
    let res: Vec<(C64, C64)> = poles
        .iter()
        .map(|&p| (p, horner(n, p) / (p * horner(&dd, p))))
        .collect();
    let dev = |t: f64| -> f64 { res.iter().map(|&(p, r)| (r * (p * t).exp()).re).sum() };
    let y0 = yf + dev(0.0);
    let delta = yf - y0;
    // Horizon: every mode below 1e-12·|Δ|.
    let t_end = res
        .iter()
        .map(|&(p, r)| (r.norm() / (1e-12 * delta.abs())).ln().max(0.0) / -p.re)
        .fold(0.0, f64::max);
    let w = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    // Dense: steps of at most 0.02/ω_max (an excursion between samples is below 2e-4 of
    // its amplitude), at most 4e6 of them; beyond 40 s coarser (only slow modes are left).
    let limit = band * delta.abs();
    let mut last_out = None;
    let mut top = f64::NEG_INFINITY;
    let mut scan = |a: f64, b: f64, h: f64| {
        let n_pts = ((b - a) / h).ceil() as usize;
        let h = (b - a) / n_pts.max(1) as f64;
        // y(t_k) − y_f = Σ z_i with z_i ← z_i·e^{p_i·h}, re-anchored every 1000 steps.
        let q: Vec<C64> = res.iter().map(|&(p, _)| (p * h).exp()).collect();
        let mut z: Vec<C64> = Vec::new();
        for k in 0..=n_pts {
            let t = a + k as f64 * h;
            if k % 1000 == 0 {
                z = res.iter().map(|&(p, r)| r * (p * t).exp()).collect();
            }
            let e: f64 = z.iter().map(|v| v.re).sum();
            for (zi, qi) in z.iter_mut().zip(&q) {
                *zi *= qi;
            }
            if e.abs() > limit {
                last_out = Some((t, h));
            }
            top = top.max(e * delta.signum());
        }
    };
    let dense_end = t_end.min(40.0);
    scan(0.0, dense_end, (0.02 / w).max(dense_end / 4e6));
    // Beyond, in segments [a, 2a]: steps of 0.02/ω for the fastest mode still above
    // 1e-12·|Δ| at a (a lightly damped mode may outlive the first 40 s by hours: a mass of
    // 1e4 kg rings at 4.4 rad/s for 1e4 s), at most 4e6 steps per segment.
    let mut a = dense_end;
    while a < t_end {
        let b = (2.0 * a).min(t_end);
        let alive = res
            .iter()
            .filter(|&&(p, r)| r.norm() * (p.re * a).exp() > 1e-12 * delta.abs())
            .map(|&(p, _)| p.norm())
            .fold(0.0, f64::max);
        let h = if alive > 0.0 { 0.02 / alive } else { b - a };
        scan(a, b, h.max((b - a) / 4e6));
        a = b;
    }
    // Refine the last exit by bisection on the exact expression.
    let ts = match last_out {
        None => 0.0,
        Some((a, h)) => {
            let s = dev(a).signum();
            let (mut lo, mut hi) = (a, a + h);
            for _ in 0..100 {
                let m = 0.5 * (lo + hi);
                if s * dev(m) > limit {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            0.5 * (lo + hi)
        }
    };
    (ts, 100.0 * (top / delta.abs()).max(0.0))
}

/// The closed loop of `c` around `g` (descending coefficients): (num, den) of Y/R.
fn closed(g: &pumpgrind::Tf, c: &Pid) -> (Vec<f64>, Vec<f64>) {
    let (gn, gd) = (g.num().descending(), g.den().descending());
    let (cn, cd) = pid(c.kp, c.ki, c.kd, c.tf);
    let (ln, ld) = (mul(&cn, &gn), mul(&cd, &gd));
    let den = add(&ld, &ln);
    // Trim leading zeros.
    let k = den.iter().position(|&x| x != 0.0).unwrap();
    (ln, den[k..].to_vec())
}

/// The reported settling time and overshoot equal the independent ones.
fn recheck(g: &pumpgrind::Tf, t: &pumpgrind::tune::Tuned, band: f64, what: &str) {
    let (n, d) = closed(g, &t.best.pid);
    let (ts, os) = exact_metrics(&n, &d, band);
    let own_ts = t.best.step.settling_time().expect("settles");
    let own_os = t.best.step.overshoot().unwrap();
    assert!(
        (ts - own_ts).abs() <= 2e-4 * ts.max(1e-3),
        "{what}: settling {own_ts} vs independent {ts}"
    );
    assert!(
        (os - own_os).abs() <= 1e-4 * os.max(1.0),
        "{what}: overshoot {own_os} vs independent {os}"
    );
}

#[test]
fn pi_meets_every_cylinder_both_loops_both_variants_at_2s() {
    // The README's claim, re-checked through the partial fractions (one thread per variant).
    let params = Params::defaults().unwrap();
    let target = Target::default();
    let designs: usize = std::thread::scope(|sc| {
        let handles: Vec<_> = [Variant::Paper, Variant::Corrected]
            .into_iter()
            .map(|v| {
                let params = &params;
                sc.spawn(move || {
                    let mut designs = 0;
                    for c in pneumatic::table2(&ParamSet::defaults()).unwrap() {
                        let plant = Plant::build(params, c, v).unwrap();
                        for (name, g) in
                            [("position", &plant.position.tf), ("force", &plant.force.tf)]
                        {
                            let t = tune(g, Form::Pi, target).unwrap();
                            let what = format!("{name} {c:?} {v:?}");
                            assert_eq!(t.stop, StopReason::Met, "{what}");
                            assert_eq!(t.best.pid.form(), Form::Pi, "{what}");
                            let ts = t.best.step.settling_time().unwrap();
                            assert!((1.8..=2.0).contains(&ts), "{what}: {ts}");
                            recheck(g, &t, target.band, &what);
                            designs += 1;
                        }
                    }
                    designs
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).sum()
    });
    assert_eq!(designs, 64);
}

#[test]
fn pid_and_p_designs_hold_on_the_independent_path() {
    let params = Params::defaults().unwrap();
    let set = ParamSet::defaults();
    let cyl = pneumatic::table2(&set).unwrap();
    for c in [cyl[0], cyl[7], cyl[15]] {
        let plant = Plant::build(&params, c, Variant::Paper).unwrap();
        for form in [Form::Pid, Form::P] {
            let g = &plant.position.tf;
            let t = tune(g, form, Target::default()).unwrap();
            assert_eq!(t.best.pid.form(), form);
            recheck(g, &t, 0.02, &format!("{form:?} {c:?}"));
        }
    }
}

#[test]
fn metrics_beyond_the_4t_horizon_are_exact() {
    // Issue 9: at a 0.5 s target the design's metrics were cut off by the 4·T horizon
    // (1.71 s, 1.75 %, where the loop settles at 11.98 s with 7.8 %).
    let params = Params::defaults().unwrap();
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    let g = Plant::build(&params, c, Variant::Paper)
        .unwrap()
        .position
        .tf;
    let target = Target {
        settling_time: 0.5,
        ..Target::default()
    };
    let ev = pumpgrind::tune::Evaluator::new(&g, target).unwrap();
    let p = Pid {
        kp: 7.0517183925648865,
        ki: 1.1282749428103818,
        kd: 0.0,
        tf: 0.0,
    };
    let e = ev.evaluate(&p).unwrap();
    let (n, d) = closed(&g, &p);
    let (ts, os) = exact_metrics(&n, &d, 0.02);
    assert!(
        (ts - 11.98).abs() < 0.01 && (os - 7.8).abs() < 0.05,
        "{ts} {os}"
    );
    assert!((e.step.settling_time().unwrap() - ts).abs() < 1e-4 * ts);
    assert!((e.step.overshoot().unwrap() - os).abs() < 1e-4 * os);
    // The tuner's unmet design at 0.5 s is exact too, and says why.
    let t = tune(&g, Form::Pi, target).unwrap();
    assert!(matches!(t.stop, StopReason::Infeasible { .. }));
    recheck(&g, &t, 0.02, "0.5 s");
    let i = t.infeasibility.expect("a reason");
    assert_eq!(i.missed, Limit::TooSlow);
    match i.cause {
        Some(Cause::Caps { limit, kp_cap, .. }) => {
            assert_eq!(limit, Limit::GainMargin);
            // The cap is where GM = 6 dB: |L| = 1/2 at the phase crossover.
            let kp = t.best.pid.kp;
            let gm_at_cap = t.best.margins.gain_margin_db - 20.0 * (kp_cap / kp).log10();
            assert!((gm_at_cap - 6.0).abs() < 1e-9, "{gm_at_cap}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(i.achievable_settling_time, t.best.step.settling_time());
}

#[test]
fn impossible_or_reversed_plants_keep_the_requested_form() {
    // Issue 9: "P: Kp = 0" for a 1e-9 s target and for a reversed valve gain.
    let params = Params::defaults().unwrap();
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    let g = Plant::build(&params, c, Variant::Paper)
        .unwrap()
        .position
        .tf;
    let t = tune(
        &g,
        Form::Pi,
        Target {
            settling_time: 1e-9,
            ..Target::default()
        },
    )
    .unwrap();
    assert_eq!(t.best.pid.form(), Form::Pi);
    assert!(t.best.pid.kp > 0.0);
    assert!(t.infeasibility.is_some());
    recheck(&g, &t, 0.02, "1e-9 s");
    // A reversed plant is tuned with negative gains: the loop is the same.
    let neg = g.neg();
    let r = tune(&neg, Form::Pi, Target::default()).unwrap();
    assert_eq!(r.stop, StopReason::Met);
    assert!(r.best.pid.kp < 0.0 && r.best.pid.ki < 0.0);
    recheck(&neg, &r, 0.02, "reversed");
}

#[test]
fn tuning_is_deterministic() {
    let a = pumpgrind()
        .args(["tune", "--all", "--json"])
        .output()
        .unwrap();
    let b = pumpgrind()
        .args(["tune", "--all", "--json"])
        .output()
        .unwrap();
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn infeasible_target_reports_the_binding_limit() {
    let (v, code) = json(&[
        "tune",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--target-settle",
        "1ms",
    ]);
    assert_eq!(code, 1);
    let r = &v["results"][0];
    assert_eq!(r["met"], false);
    let reason = r["stop_reason"].as_str().unwrap();
    assert!(reason.starts_with("infeasible:"), "{reason}");
    assert!(
        r["pid"]["kp"].as_f64().unwrap() > 0.0,
        "the closest design is returned"
    );
}

#[test]
fn paper_controllers_match_notes() {
    // docs/paper.md (cross-checks): with Fig. 13's gains 5 / 3 / 0.9 / 0.9 at L = 100 our model settles in
    // 4.00 / 2.60 / 3.56 / 2.20 s.
    // The paper's controllers miss the 2 s target: exit 1, as for any unmet target.
    let (v, code) = json(&["tune", "--paper"]);
    assert_eq!(code, 1);
    assert!(
        v["results"]
            .as_array()
            .unwrap()
            .iter()
            .all(|r| r["met"] == false)
    );
    let want = [(80.0, 4.00), (50.0, 2.60), (32.0, 3.56), (25.0, 2.20)];
    for (d, ts) in want {
        let r = v["results"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| f(&r["bore_mm"]) == d && r["paper"]["source"] == "Fig. 13")
            .unwrap();
        assert!(
            (f(&r["step_info"]["settling_time"]) - ts).abs() < 0.006,
            "D={d}"
        );
    }
}

#[test]
fn bad_input() {
    for (args, needle) in [
        (vec!["--target-settle", "0s"], "--target-settle"),
        (vec!["--target-settle", "-1s"], "--target-settle"),
        (vec!["--overshoot", "120%"], "--overshoot"),
        (vec!["--phase-margin", "-5"], "--phase-margin"),
        (vec!["--gain-margin", "-3dB"], "--gain-margin"),
        (vec!["--form", "pidd"], "pidd"),
    ] {
        let out = pumpgrind().arg("tune").args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(needle),
            "{args:?}"
        );
    }
}

#[test]
fn disturbance_scenario_of_fig_19() {
    let (v, code) = json(&["disturb"]);
    assert_eq!(code, 0);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 3);
    for c in cases {
        for key in [
            "label",
            "average_error_pct",
            "peak_error_pct",
            "recovery_times",
        ] {
            assert!(c.get(key).is_some(), "{key}");
        }
    }
    // Five pulses start in [100, 200) s; the undisturbed loop has none.
    assert_eq!(cases[1]["recovery_times"].as_array().unwrap().len(), 5);
    assert!(cases[2]["recovery_times"].as_array().unwrap().is_empty());
    assert_eq!(f(&cases[1]["paper_average_error_pct"]), 0.785);
    // The PID rejects the unit pulse on a unit setpoint: it never exceeds 100 % + the
    // derivative kick, and it recovers within the pulse period.
    assert!(f(&cases[1]["peak_error_pct"]) >= 100.0);
    for r in cases[1]["recovery_times"].as_array().unwrap() {
        assert!(f(r) < 20.0);
    }
    // Without disturbance the error only falls after settling.
    assert!(f(&cases[2]["average_error_pct"]) < f(&cases[1]["average_error_pct"]));
    // Inputs at the plant input work too, and bad values are refused.
    let (v, _) = json(&["disturb", "--at", "input"]);
    assert_eq!(v["cases"].as_array().unwrap().len(), 3);
    for (args, needle) in [
        (vec!["--period", "0s"], "--period"),
        (vec!["--width", "150%"], "width"),
        (vec!["--reference", "0"], "reference"),
    ] {
        let out = pumpgrind().arg("disturb").args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(needle),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn disturbance_errors_match_an_independent_quadrature() {
    use pumpgrind::disturbance::{Scenario, simulate_scenario};
    let params = Params::defaults().unwrap();
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    let g = Plant::build(&params, c, Variant::Paper).unwrap().force.tf;
    let p = pumpgrind::paper::force_pid(80.0, 100.0);
    let s = Scenario::default();
    let (n, d) = closed(&g, &p);
    let poles = roots(&d);
    let dd = deriv(&d);
    let yf = n[n.len() - 1] / d[d.len() - 1];
    let res: Vec<(C64, C64)> = poles
        .iter()
        .map(|&q| (q, horner(&n, q) / (q * horner(&dd, q))))
        .collect();
    let y = |t: f64| {
        yf + res
            .iter()
            .map(|&(q, r)| (r * (q * t).exp()).re)
            .sum::<f64>()
    };
    // Without pulses: mean |r − y|/|r| over [t_s, t_final] by Simpson's rule on 2e6 panels.
    let o = simulate_scenario(&g, Some(&p), &s, false).unwrap();
    assert!(o.stable);
    let (a, b) = (o.settle_from, s.t_final);
    let m = 2_000_000;
    let h = (b - a) / m as f64;
    let mut sum = 0.0;
    for k in 0..=m {
        let w = if k == 0 || k == m {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += w * (1.0 - y(a + k as f64 * h)).abs();
    }
    let avg = 100.0 * sum * h / 3.0 / (b - a);
    assert!(
        (o.average_error_pct - avg).abs() <= 1e-3 * avg + 1e-9,
        "{} vs {avg}",
        o.average_error_pct
    );
    // With pulses at the output: y = T·r + S·d, the pulse response a superposition of shifted
    // steps of S = 1 − T; its peak error over the pulses' span, densely.
    let od = simulate_scenario(&g, Some(&p), &s, true).unwrap();
    let step_s = |t: f64| if t < 0.0 { 0.0 } else { 1.0 - y(t) };
    let width = s.width * s.period;
    let mut peak = 0.0_f64;
    let mut t = s.delay;
    while t < s.t_final {
        let mut e = 1.0 - y(t);
        let mut k0 = s.delay;
        while k0 <= t {
            e -= s.amplitude * (step_s(t - k0) - step_s(t - k0 - width));
            k0 += s.period;
        }
        peak = peak.max(100.0 * e.abs());
        t += 1e-4;
    }
    assert!(
        (od.peak_error_pct - peak).abs() <= 1e-3 * peak,
        "{} vs {peak}",
        od.peak_error_pct
    );
}

#[test]
fn unstable_or_past_the_horizon_scenarios_are_flagged() {
    // Issue 9: an unstable loop printed "average error inf %" with exit 0; a delay past the
    // horizon reported 0 % peak error.
    let out = pumpgrind()
        .args(["disturb", "--pid", "-1,0,0,0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("UNSTABLE") && !text.contains("inf %"),
        "{text}"
    );
    let (v, code) = json(&["disturb", "--pid", "-1,0,0,0"]);
    assert_eq!(code, 1);
    assert_eq!(v["cases"][1]["stable"], false);
    assert!(v["cases"][1]["average_error_pct"].is_null());
    let out = pumpgrind()
        .args(["disturb", "--delay", "300s"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("300") && err.contains("200") && err.lines().count() == 1,
        "{err}"
    );
}

/// The position loop's plant of cylinder `bore`/`rod`/`stroke` (mm) with the parameters
/// `over` set, variant paper.
fn plant_with(over: &[(&str, f64)], (bore, rod, stroke): (f64, f64, f64)) -> pumpgrind::Tf {
    use pumpgrind::pneumatic::params::Origin;
    let mut set = ParamSet::defaults();
    for &(k, v) in over {
        set.set(k, Some(v), Origin::Override("test".into()))
            .unwrap();
    }
    let params = set.resolve().unwrap();
    let c = Cylinder::from_mm(bore, rod, stroke).unwrap();
    Plant::build(&params, c, Variant::Paper)
        .unwrap()
        .position
        .tf
}

/// The reported metrics are those of the reported controller: the closed loop multiplied out
/// here, realised afresh and measured by the core's exact step metrics
/// (`sim::stepinfo::step_metrics`, not the tuner's modal tail); where every pole is stable
/// and the poles span less than six decades also against this file's partial fractions.
fn recheck_any(g: &pumpgrind::Tf, t: &pumpgrind::tune::Tuned, band: f64, what: &str) {
    use pumpgrind::sim::ss::StateSpace;
    use pumpgrind::sim::stepinfo::{StepWorkspace, step_metrics};
    let (n, d) = closed(g, &t.best.pid);
    let cl = pumpgrind::Tf::from_descending(&n, &d).unwrap();
    let ss = StateSpace::from_tf(&cl).unwrap();
    let m = step_metrics(&ss, 0, 0, &cl, band, &mut StepWorkspace::default()).unwrap();
    let own = &t.best.step;
    assert_eq!(m.is_settled(), own.is_settled(), "{what}: {m:?} vs {own:?}");
    if let (Some(a), Some(b)) = (m.settling_time(), own.settling_time()) {
        assert!(
            (a - b).abs() <= 1e-4 * a.max(1e-12),
            "{what}: settling {b} vs {a}"
        );
    }
    if let (Some(a), Some(b)) = (m.overshoot(), own.overshoot()) {
        assert!(
            (a - b).abs() <= 1e-4 * a.max(1.0),
            "{what}: overshoot {b} vs {a}"
        );
    }
    // The partial fractions' reference samples densely up to 40 s only: used where the poles
    // span less than six decades (beyond, e.g. an integral pole at 5e-8 rad/s beside a lag of
    // 52 s, its coarse tail steps miss the overshoot; `step_metrics` covers those).
    let poles = roots(&d);
    let size = |f: fn(f64, f64) -> f64, init| poles.iter().map(|p| p.norm()).fold(init, f);
    let spread = size(f64::max, 0.0) / size(f64::min, f64::INFINITY);
    if t.best.stable && own.is_settled() && poles.iter().all(|p| p.re < 0.0) && spread < 1e6 {
        recheck(g, t, band, what);
    }
}

/// (name, parameters set, cylinder D/d/L in mm, form, target settling time in s).
type Case<'a> = (&'a str, &'a [(&'a str, f64)], (f64, f64, f64), Form, f64);

#[test]
fn tuning_cost_is_bounded_on_extreme_plants() {
    // Issue 9: with viscous damping 1e6 N·s/m `tune --all` ran for more than 10 minutes:
    // the air-spring pole at 2e5 rad/s made every step of the search's coarse grid cost up
    // to 1e5 series pieces, more the further the scan of the settling time went. Each case
    // must stay within the stated budget of evaluations AND of work (grid points weighted by
    // their pieces, tail samples) — far within it, so removing the bound on the cost of one
    // evaluation fails here — and answer with the form asked for and its exact metrics.
    use pumpgrind::tune::{MAX_EVALUATIONS, WORK_BUDGET};
    let std = (80.0, 25.0, 100.0);
    let cases: &[Case] = &[
        (
            "damping 1e6",
            &[("viscous_damping_n_s_per_m", 1e6)],
            std,
            Form::Pi,
            2.0,
        ),
        (
            "damping 1e6 pid",
            &[("viscous_damping_n_s_per_m", 1e6)],
            std,
            Form::Pid,
            2.0,
        ),
        (
            "damping 1e7",
            &[("viscous_damping_n_s_per_m", 1e7)],
            std,
            Form::Pi,
            2.0,
        ),
        (
            "reversed",
            &[("rodless_pressure_mpa", 0.699)],
            std,
            Form::Pi,
            2.0,
        ),
        (
            "reversed pid",
            &[("rodless_pressure_mpa", 0.699)],
            std,
            Form::Pid,
            2.0,
        ),
        ("1e-9 s pid", &[], std, Form::Pid, 1e-9),
        ("mass 1e-3", &[("load_mass_kg", 1e-3)], std, Form::Pi, 2.0),
        ("mass 1e4", &[("load_mass_kg", 1e4)], std, Form::Pi, 2.0),
        ("bore 1000", &[], (1000.0, 50.0, 25.0), Form::Pi, 2.0),
    ];
    for &(what, over, dims, form, ts) in cases {
        let g = plant_with(over, dims);
        let target = Target {
            settling_time: ts,
            ..Target::default()
        };
        let t = tune(&g, form, target).unwrap();
        assert!(
            t.evaluations <= MAX_EVALUATIONS,
            "{what}: {}",
            t.evaluations
        );
        // The searches stop at the budget; one evaluation and the exact re-evaluations may pass it.
        assert!(t.work <= 2 * WORK_BUDGET, "{what}: work {}", t.work);
        println!(
            "{what}: {} evaluations, work {}, {}",
            t.evaluations, t.work, t.stop
        );
        assert_ne!(t.stop, StopReason::IterationLimit, "{what}");
        assert_eq!(t.best.pid.form(), form, "{what}");
        if t.stop != StopReason::Met {
            assert!(t.infeasibility.is_some(), "{what}: no reason");
        }
        recheck_any(&g, &t, target.band, what);
    }
}

/// Issue 9: with viscous damping 0 the position plant is b0/(s·(a3·s² + a1)), an integrator and
/// an undamped pair, and `tune` failed with an unresolved margin. No controller of the tuner's
/// forms can stabilise it, shown here by Routh on the closed loop multiplied out by hand, with
/// C = Kp + Ki/s + Kd·s/(Tf·s + 1) and the plant's own a3, a1, b0 (a2 = f·V1·V2 = 0):
/// * P: a3·s³ + 0·s² + a1·s + Kp·b0 — no s² term: never Hurwitz;
/// * PI: s·(a3·s³ + a1·s) + b0·(Kp·s + Ki) = a3·s⁴ + 0·s³ + a1·s² + … — no s³ term;
/// * PID: a3·Tf·s⁵ + a3·s⁴ + a1·Tf·s³ + (a1 + b0·(Kp·Tf + Kd))·s² + …, whose second Hurwitz
///   determinant a4·a3 − a5·a2 = a3·a1·Tf − a3·Tf·(a1 + b0·(Kp·Tf + Kd)) = −a3·Tf·b0·(Kp·Tf + Kd)
///   is negative for gains of one sign (the tuner's: Kd = Kp·T_d ≥ 0).
///
/// For every Table 2 cylinder and each form the tuner must answer (no error) "infeasible:
/// stability" with that reason, its design of the requested form, which is unstable on this
/// file's own root finder.
#[test]
fn undamped_plant_is_infeasible_by_stability_with_the_routh_reason() {
    use pumpgrind::tune::NeverStable;
    let set = {
        use pumpgrind::pneumatic::params::Origin;
        let mut s = ParamSet::defaults();
        s.set(
            "viscous_damping_n_s_per_m",
            Some(0.0),
            Origin::Override("test".into()),
        )
        .unwrap();
        s
    };
    let params = set.resolve().unwrap();
    let mut cylinders = 0;
    for c in pneumatic::table2(&set).unwrap() {
        let g = Plant::build(&params, c, Variant::Paper)
            .unwrap()
            .position
            .tf;
        // b0/(a3·s³ + 0·s² + a1·s + 0), descending.
        let (gn, gd) = (g.num().descending(), g.den().descending());
        assert_eq!((gn.len(), gd.len()), (1, 4), "{c:?}: {g}");
        assert_eq!((gd[1], gd[3]), (0.0, 0.0), "{c:?}: {g}");
        let (a3, a1, b0) = (gd[0], gd[2], gn[0]);
        for form in [Form::P, Form::Pi, Form::Pid] {
            let what = format!("{c:?} {form:?}");
            let t = tune(&g, form, Target::default()).unwrap();
            assert_eq!(
                t.stop,
                StopReason::Infeasible {
                    binding: Limit::Stability
                },
                "{what}"
            );
            assert_eq!(t.best.pid.form(), form, "{what}");
            assert!(!t.best.stable, "{what}");
            let p = t.best.pid;
            let (_, d) = closed(&g, &p);
            // The design's own characteristic polynomial, by hand (descending).
            let want: Vec<f64> = match form {
                Form::P => vec![a3, 0.0, a1, p.kp * b0],
                Form::Pi => vec![a3, 0.0, a1, p.kp * b0, p.ki * b0],
                _ => vec![
                    a3 * p.tf,
                    a3,
                    a1 * p.tf,
                    a1 + b0 * (p.kp * p.tf + p.kd),
                    b0 * (p.kp + p.ki * p.tf),
                    b0 * p.ki,
                ],
            };
            assert_eq!(d.len(), want.len(), "{what}: {d:?}");
            for (x, y) in d.iter().zip(&want) {
                assert!(
                    (x - y).abs() <= 1e-12 * y.abs().max(a1),
                    "{what}: {d:?} vs {want:?}"
                );
            }
            let inf = t.infeasibility.unwrap();
            // The JSON names the cause too, not only the text.
            let summary =
                pumpgrind::study::metrics::InfeasibilitySummary::new(&inf, &Target::default());
            assert_eq!(summary.cause, "never_stable", "{what}");
            let reason = inf.never_stable;
            match form {
                Form::P => assert_eq!(reason, Some(NeverStable::ZeroCoefficient { power: 2 })),
                Form::Pi => assert_eq!(reason, Some(NeverStable::ZeroCoefficient { power: 3 })),
                _ => {
                    assert!(-a3 * p.tf * b0 * (p.kp * p.tf + p.kd) < 0.0, "{what}");
                    assert_eq!(reason, Some(NeverStable::SecondDeterminant), "{what}");
                }
            }
            // Unstable (or on the axis) on the independent root finder.
            let worst = roots(&d).iter().map(|r| r.re).fold(f64::MIN, f64::max);
            assert!(worst >= -1e-9 * (a1 / a3).sqrt(), "{what}: {worst}");
            // Its margins are those of an undamped loop: no phase crossover (Im L ≠ 0
            // away from the pole: C(jω) has Re C > 0 and the plant is imaginary).
            assert_eq!(t.best.margins.phase_crossover, None, "{what}");
        }
        cylinders += 1;
    }
    assert_eq!(cylinders, 16);
}

/// The fastest design "found" for an infeasible target no longer depends on the target asked
/// (the searches' shapes are scaled to each settling time scanned; the polish then moves the
/// gains to a local optimum): force loop, D80/L100, PID. The probe saw 0.2269 s from a 1e-9-s
/// target, 0.1880 s from 1e-7 s, 0.2356 s from 1e-6 s, and a 0.2-s target reported NOT MET
/// (fastest 0.2094 s) though its 1e-7-s design settles at 0.188 s with every limit met. Now
/// every claim agrees to 0.5 %, and a target just above the claim is met.
#[test]
fn the_fastest_design_claimed_does_not_depend_on_the_target() {
    let base = [
        "tune", "--bore", "80", "--stroke", "100", "--form", "pid", "--loop", "force",
    ];
    let claim = |t: &str| {
        let mut args = base.to_vec();
        args.extend(["--target-settle", t]);
        let (v, code) = json(&args);
        assert_eq!(code, 1, "{t}: {v}");
        f(&v["results"][0]["infeasibility"]["achievable_settling_time"])
    };
    let claims: Vec<f64> = ["1e-9s", "1e-7s", "1e-6s", "1e-3s", "0.1s"]
        .iter()
        .map(|t| claim(t))
        .collect();
    let (lo, hi) = claims
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &c| (a.min(c), b.max(c)));
    assert!(hi / lo < 1.005, "{claims:?}");
    // The 0.2-s target (window [0.18, 0.2] s) lies above every claim: met.
    assert!(hi < 0.2, "{claims:?}");
    let mut args = base.to_vec();
    args.extend(["--target-settle", "0.2s"]);
    let (v, code) = json(&args);
    assert_eq!(code, 0, "{v}");
    let ts = f(&v["results"][0]["step_info"]["settling_time"]);
    assert!((0.18..=0.2).contains(&ts), "{ts}");
}
