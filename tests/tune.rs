//! `pumpgrind tune`: every tuned loop re-checked by an independent path — the closed loop
//! C·G/(1 + C·G) multiplied out here from the reported gains and the plant of `tf --json`,
//! simulated with `step --num/--den` (transfer-function realisation, not the tuner's
//! state-space interconnection) and its margins taken with `bode`.

use assert_cmd::Command;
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

fn coeffs(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(f).collect()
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

fn join(p: &[f64]) -> String {
    p.iter()
        .map(|x| format!("{x:e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn check_all(loop_: &str, form: &str) {
    let (v, code) = json(&["tune", "--all", "--loop", loop_, "--form", form]);
    let (plants, _) = json(&["tf", "--all"]);
    let target = &v["target"];
    let ts_max = f(&target["settling_time"]);
    for (r, p) in v["results"]
        .as_array()
        .unwrap()
        .iter()
        .zip(plants["cylinders"].as_array().unwrap())
    {
        assert_eq!(r["bore_mm"], p["cylinder"]["bore_mm"]);
        let key = if loop_ == "force" {
            "force"
        } else {
            "position"
        };
        let (gn, gd) = (coeffs(&p[key]["num"]), coeffs(&p[key]["den"]));
        let g = &r["pid"];
        let (cn, cd) = pid(f(&g["kp"]), f(&g["ki"]), f(&g["kd"]), f(&g["tf"]));
        let (ln, ld) = (mul(&cn, &gn), mul(&cd, &gd));
        let cl_den = add(&ld, &ln);
        let (s, _) = json(&[
            "step",
            "--num",
            &join(&ln),
            "--den",
            &join(&cl_den),
            "--t-final",
            &format!("{}s", 4.0 * ts_max),
        ]);
        let i = &s["cases"][0]["step_info"];
        let (b, _) = json(&["bode", "--num", &join(&ln), "--den", &join(&ld)]);
        let m = &b["margins"];
        let met = r["met"].as_bool().unwrap();
        // The tuner's own numbers agree with the independent path …
        assert!((f(&m["phase_margin"]) - f(&r["margins"]["phase_margin"])).abs() < 1e-6);
        if met {
            let ts = f(&i["settling_time"]);
            let os = f(&i["overshoot"]);
            let own = f(&r["step_info"]["settling_time"]);
            assert!((ts - own).abs() <= 1e-6 * ts, "{ts} vs {own}");
            // … and the limits hold on it.
            assert!(ts <= ts_max && ts >= 0.9 * ts_max, "ts {ts}");
            assert!(os <= f(&target["overshoot"]) + 1e-9, "os {os}");
            assert!(f(&m["phase_margin"]) >= f(&target["phase_margin"]));
            let gm = &m["gain_margin_db"];
            assert!(gm == "inf" || f(gm) >= f(&target["gain_margin_db"]));
        } else {
            assert!(r["stop_reason"].as_str().unwrap().starts_with("infeasible"));
        }
    }
    let all_met = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r["met"] == true);
    assert_eq!(code, if all_met { 0 } else { 1 });
}

#[test]
fn tuned_position_loops_hold_on_an_independent_path() {
    check_all("position", "pi");
    check_all("position", "p");
}

#[test]
fn tuned_force_loops_hold_on_an_independent_path() {
    check_all("force", "pi");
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
    let (v, code) = json(&["tune", "--paper"]);
    assert_eq!(code, 0);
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
