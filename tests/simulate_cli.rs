//! `pumpgrind simulate`: bad inputs, the JSON keys, determinism, small steps against the
//! linear design, the amplitude sweep, the ± asymmetry of the valve, profiles, CSV and plots.
//!
//! The nonlinear loop is slow in the test profile (opt-level 1): horizons are kept short
//! (3 s: the corrected-variant PI settles in 1.84 s).

use assert_cmd::Command;
use serde_json::Value;

/// The PI the tuner gives the corrected variant of D = 80, L = 100
/// (`pumpgrind tune --bore 80 --stroke 100 --variant corrected`).
const PI: &str = "2.35687,0.0942748,0";

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("pumpgrind-simulate-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Vec<u8> {
    let out = pumpgrind()
        .arg("simulate")
        .args(args)
        .arg("--json")
        .assert()
        .success();
    out.get_output().stdout.clone()
}

fn json(args: &[&str]) -> Value {
    serde_json::from_slice(&run(args)).unwrap()
}

fn bad(args: &[&str], needles: &[&str]) {
    let out = pumpgrind().arg("simulate").args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// A number or `"inf"`.
fn f_inf(v: &Value) -> f64 {
    if v == "inf" { f64::INFINITY } else { f(v) }
}

/// A rate that is not a finite number (`inf`, `nan`, one that overflows to inf, with or
/// without a unit) is refused in the one line that every bad rate gets: the flag, the value
/// as typed and the accepted range, exit 2 (not a simulation at an infinite rate, not NaN).
#[test]
fn a_non_finite_rate_is_refused_naming_the_flag_its_value_and_the_range() {
    for rate in [
        "inf", "-inf", "nan", "NaN", "infinity", "1e400", "infkHz", "nan Hz",
    ] {
        let out = pumpgrind()
            .args(["simulate", "--pid", PI, "--rate", rate])
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert_eq!(
            err,
            format!("error: --rate = {rate}: accepted: (0, 1 MHz]\n"),
            "--rate {rate}"
        );
    }
}

#[test]
fn bad_inputs_are_refused_with_one_line() {
    let p = ["--pid", PI];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        p.iter().copied().chain(extra.iter().copied()).collect()
    };
    bad(&with(&["--rate", "0"]), &["--rate", "0", "(0, 1 MHz]"]);
    bad(
        &with(&["--rate", "-1kHz"]),
        &["--rate", "-1kHz", "(0, 1 MHz]"],
    );
    bad(
        &with(&["--rate", "2MHz"]),
        &["--rate", "2MHz", "(0, 1 MHz]"],
    );
    bad(&with(&["--rate", "fast"]), &["--rate", "fast"]);
    bad(&with(&["--rtol", "0"]), &["--rtol", "0", "(0, "]);
    bad(&with(&["--rtol", "-1e-6"]), &["--rtol", "(0, "]);
    bad(
        &with(&["--step", "60mm"]),
        &["--step", "60mm", "L/2 = 50 mm"],
    );
    bad(&with(&["--step", "abc"]), &["--step", "abc"]);
    bad(&with(&["--step", "0"]), &["--step", "non-zero"]);
    bad(
        &with(&["--step", "30mm", "--pulses"]),
        &["--step", "30mm", "60 mm"],
    );
    bad(&with(&["--t-final", "0s"]), &["--t-final", "> 0"]);
    let force = |extra: &[&'static str]| -> Vec<&'static str> {
        ["--loop", "force", "--pid", "0.1,0,0,0", "--t-final", "1s"]
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .collect()
    };
    bad(
        &force(&["--step", "1mm"]),
        &["--step", "1mm", "not a force"],
    );
    bad(&force(&["--step", "0N"]), &["--step", "0N", "non-zero"]);
    bad(&force(&["--step", "infN"]), &["--step", "finite"]);
    bad(
        &force(&["--step", "1mm", "--pulses"]),
        &["--step", "1mm", "not a force"],
    );
    bad(&["--pid", "1,2"], &["--pid", "three or four"]);
    bad(&["--pid", "1,x,0"], &["--pid", "KI"]);
    bad(
        &["--pid", "1,0,0", "--anti-windup", "back-calculation"],
        &["--anti-windup back-calculation", "KI"],
    );
    bad(&with(&["--bore", "-80"]), &["--bore"]);
}

#[test]
fn a_malformed_profile_is_refused_naming_the_line() {
    let d = dir();
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "garbage.csv",
            "t,r\n0,1\n0.5,x\n",
            &["line 3", "not two numbers"],
        ),
        ("fields.csv", "0,1,2\n", &["line 1", "two fields"]),
        (
            "order.csv",
            "0,1\n1,0.5\n0.5,0.2\n",
            &["line 3", "ascending"],
        ),
        ("negative.csv", "-1,1\n", &["line 1", ">= 0"]),
        (
            "stroke.csv",
            "0,1\n1,70\n",
            &["70 mm", "data row 2", "L/2 = 50 mm"],
        ),
    ];
    for (name, text, needles) in cases {
        let path = d.join(name);
        std::fs::write(&path, text).unwrap();
        let mut n = vec!["--profile"];
        if !name.starts_with("stroke") {
            n.push(name);
        }
        n.extend_from_slice(needles);
        bad(&["--pid", PI, "--profile", path.to_str().unwrap()], &n);
    }
    bad(
        &[
            "--pid",
            PI,
            "--profile",
            d.join("missing.csv").to_str().unwrap(),
        ],
        &["--profile", "missing.csv", "cannot read"],
    );
}

/// Both models with the sweep, twice: byte-identical (the sweep runs in parallel); the keys;
/// the sweep's difference grows with the amplitude and the first amplitude past 10 % is the
/// one reported.
#[test]
fn both_models_with_the_sweep_deterministic_keys_and_growth() {
    let args = ["--pid", PI, "--t-final", "3s"];
    let a = run(&args);
    let b = run(&args);
    assert!(a == b, "two runs differ");
    let v: Value = serde_json::from_slice(&a).unwrap();
    for key in [
        "input",
        "gains",
        "pid",
        "t_final",
        "cases",
        "amplitude_sweep",
    ] {
        assert!(v.get(key).is_some(), "no {key}");
    }
    assert_eq!(
        (v["input"].as_str(), v["gains"].as_str()),
        (Some("step"), Some("given"))
    );
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["model"], "linear");
    assert_eq!(cases[1]["model"], "nonlinear");
    for key in [
        "label",
        "model",
        "loop",
        "bore_mm",
        "rod_mm",
        "stroke_mm",
        "step_info",
        "saturated_s",
        "hit_end_stop",
        "contact_opened",
        "peak_pressure_mpa",
        "air_mass_kg",
        "max_abs_difference",
    ] {
        assert!(cases[1].get(key).is_some(), "case lacks {key}");
    }
    let nl = &cases[1];
    assert_eq!(nl["hit_end_stop"], false);
    assert!(nl["contact_opened"].is_null());
    // The piston starts at the balance pressures P10 = 0.68 MPa, P20 = 0.12 MPa; a 1 mm step
    // fills chamber 1 a little: its peak is at least P10 and at most Ps = 0.7 MPa.
    let p1 = f(&nl["peak_pressure_mpa"][0]);
    assert!((0.68..=0.7).contains(&p1), "{p1}");
    assert!(f(&nl["air_mass_kg"]) > 0.0);
    // 1 mm: the two models differ by far less than the step.
    let d = f(&nl["max_abs_difference"]);
    assert!(d > 0.0 && d < 0.05e-3, "{d}");

    let rows = v["amplitude_sweep"].as_array().unwrap();
    assert!(rows.len() >= 8);
    let amp: Vec<f64> = rows.iter().map(|r| f(&r["amplitude"])).collect();
    assert!((amp[0] - 1e-5).abs() < 1e-15);
    assert!((amp[amp.len() - 1] - 0.04).abs() < 1e-12, "0.8·L/2");
    assert!(amp.windows(2).all(|w| w[0] < w[1]));
    let diff: Vec<f64> = rows.iter().map(|r| f(&r["difference"])).collect();
    // Grows: the largest step differs at least 4× more than the smallest. At 0.01 mm the
    // models still differ by ≈ 2.1 %: the loop crosses u = 0, where the valve's gain differs
    // 4.2× between the flow directions and the one-sided linearisation holds for one of
    // them only (converged: 2.136 % at rtol 1e-10 and 1e-11; the untightened default
    // tolerance once printed 0.05–0.14 % here).
    assert!(diff[diff.len() - 1] > 4.0 * diff[0], "{diff:?}");
    assert!(diff[0] > 0.015 && diff[0] < 0.03, "{diff:?}");
    let first = diff.iter().position(|&x| x > 0.1);
    match first {
        Some(i) => assert_eq!(f(&v["linear_fails_from"]), amp[i]),
        None => assert!(v["linear_fails_from"].is_null()),
    }
    assert_eq!(f(&v["threshold"]), 0.1);
}

/// A small step: the nonlinear loop's settling time is the linear design's within 1 %
/// (the corrected variant is the nonlinear plant's linearisation at this operating point).
#[test]
fn a_small_step_settles_as_the_linear_design() {
    let v = json(&[
        "--pid",
        PI,
        "--step",
        "0.01mm",
        "--t-final",
        "3s",
        "--no-sweep",
    ]);
    let ts = |i: usize| f(&v["cases"][i]["step_info"]["settling_time"]);
    let (lin, nl) = (ts(0), ts(1));
    assert!(
        (nl / lin - 1.0).abs() < 0.01,
        "linear {lin} s, nonlinear {nl} s"
    );
    assert_eq!(v["cases"][1]["saturated_s"], 0.0);
}

/// +1 mm and −1 mm: identical linear metrics, different nonlinear ones (u < 0 vents the
/// rodless chamber through a choked edge with ≈4× the small-signal gain of u > 0).
#[test]
fn plus_and_minus_steps_differ_on_the_nonlinear_plant() {
    let m = |step: &str| json(&["--pid", PI, "--step", step, "--t-final", "3s", "--no-sweep"]);
    let (p, n) = (m("1mm"), m("-1mm"));
    let get = |v: &Value, i: usize, k: &str| f(&v["cases"][i]["step_info"][k]);
    for k in ["rise_time", "settling_time", "overshoot"] {
        assert_eq!(get(&p, 0, k), get(&n, 0, k), "linear {k}");
    }
    let (op, on) = (get(&p, 1, "overshoot"), get(&n, 1, "overshoot"));
    assert!(on > op + 5.0, "overshoot +1 mm {op} %, −1 mm {on} %");
    let (rp, rn) = (get(&p, 1, "rise_time"), get(&n, 1, "rise_time"));
    assert!(rn < 0.5 * rp, "rise +1 mm {rp} s, −1 mm {rn} s");
}

/// A profile held row to row, sampled at 1 kHz, with CSV and plot: runs, and the columns.
#[test]
fn a_profile_sampled_with_csv_and_plot() {
    let d = dir();
    let prof = d.join("profile.csv");
    std::fs::write(&prof, "time_s,setpoint_mm\n0,0.5\n0.25,1\n").unwrap();
    let csv = d.join("sim.csv");
    let svg = d.join("sim.svg");
    let v = json(&[
        "--pid",
        PI,
        "--profile",
        prof.to_str().unwrap(),
        "--t-final",
        "0.5s",
        "--rate",
        "1kHz",
        "--no-sweep",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(v["input"], "profile");
    assert_eq!(f(&v["rate_hz"]), 1000.0);
    assert!(v["cases"][0]["step_info"].is_null());
    assert!(f(&v["cases"][1]["max_abs_difference"]) < 0.1e-3);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,r,y_linear,u_linear,y_nonlinear,u_nonlinear,p1_mpa_nonlinear,p2_mpa_nonlinear")
    );
    assert_eq!(lines.count(), 2001);
    // The setpoint column is the profile: 0.5 mm until 0.25 s, then 1 mm.
    let r_at = |t: f64| {
        text.lines()
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .find(|x| x[0] >= t)
            .unwrap()[1]
    };
    assert_eq!(r_at(0.1), 0.5e-3);
    assert_eq!(r_at(0.3), 1e-3);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
}

/// The force loop through the contact under the preload of `--load 373N` (δ0 = 3.73 mm):
/// a 1 N step under Kp = 0.1 (1e-4 V on the 1e-3 V/N sensor) is a small-signal step, so
/// the nonlinear loop settles as its linearisation, the corrected variant's K_s·F_c/U
/// (measured: 0.32079 s vs 0.32085 s, 0.02 %; rise 0.16636 vs 0.16629 s), and the contact
/// stays closed. A step of −400 N asks for a negative contact force: the head leaves the
/// part (the linear force F0 + ΔF goes negative too) and the nonlinear loop cannot settle.
#[test]
fn force_loop_small_step_matches_its_linearisation_and_a_big_release_opens_the_contact() {
    let base = [
        "--loop",
        "force",
        "--pid",
        "0.1,0,0,0",
        "--t-final",
        "1s",
        "--load",
        "373N",
    ];
    let with = |step: &'static str| -> Vec<&'static str> {
        base.iter().copied().chain(["--step", step]).collect()
    };
    let mut small = with("1N");
    small.push("--no-sweep");
    let v = json(&small);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["model"], "linear");
    assert_eq!(cases[1]["model"], "nonlinear");
    for c in cases {
        assert_eq!(c["loop"], "force");
        assert_eq!(c["contact_opened"], false);
        assert_eq!(c["step_info"]["settled"], true, "{c}");
    }
    let ts = |c: &Value| f(&c["step_info"]["settling_time"]);
    let (lin, nl) = (ts(&cases[0]), ts(&cases[1]));
    assert!((nl - lin).abs() < 0.02 * lin, "{nl} vs {lin}");
    assert!((lin - 0.321).abs() < 0.005, "{lin}");
    // Force change in N: the largest difference is a small part of the 1 N step.
    let d = f(&cases[1]["max_abs_difference"]);
    assert!(d > 0.0 && d < 0.02, "{d}");
    assert_eq!(v["amplitude_sweep"].as_array().unwrap().len(), 0);
    assert_eq!(v["gains"], "given");

    let mut release = with("-400N");
    release.push("--no-sweep");
    let v = json(&release);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases[0]["contact_opened"], true);
    assert_eq!(cases[1]["contact_opened"], true);
    assert_eq!(cases[1]["step_info"]["settled"], false);
    // The force cannot fall below zero: the change stops at −F0 = −373 N.
    let peak = f(&cases[1]["step_info"]["peak"]);
    assert!((peak - 373.0).abs() < 1.0, "{peak}");
}

/// Without `--pid` the force loop's PI is tuned on the corrected variant's K_s·F_c/U for the
/// default target (2 s settling): measured at `--load 373N` Kp = 0.01418, Ki = 5.672e-4,
/// linear 1.8305 s, nonlinear 1.8329 s for a 10 N step.
#[test]
fn force_loop_tuned_pi_settles_on_both_models() {
    let v = json(&[
        "--loop",
        "force",
        "--step",
        "10N",
        "--t-final",
        "3s",
        "--load",
        "373N",
        "--no-sweep",
    ]);
    assert_eq!(v["gains"], "tuned");
    assert!((f(&v["pid"]["kp"]) - 0.01418).abs() < 1e-4, "{}", v["pid"]);
    let cases = v["cases"].as_array().unwrap();
    let ts = |c: &Value| f(&c["step_info"]["settling_time"]);
    let (lin, nl) = (ts(&cases[0]), ts(&cases[1]));
    assert!(lin < 2.0 && (nl - lin).abs() < 0.02 * lin, "{nl} vs {lin}");
    assert_eq!(cases[1]["contact_opened"], false);
}

/// The force loop's flags shared by its sweep, profile and pulse tests: the P controller
/// of `force_loop_small_step…` at the 373 N preload (settles a small step in 0.32 s).
const FORCE: [&str; 6] = ["--loop", "force", "--pid", "0.1,0,0,0", "--load", "373N"];

fn force_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    FORCE.iter().copied().chain(extra.iter().copied()).collect()
}

/// The supply's headroom over the 373 N preload, N: the most a D = 80 cylinder presses
/// with, (Ps − Pa)·A1 = 0.6 MPa · π·(40 mm)², less F0.
fn headroom() -> f64 {
    0.6e6 * std::f64::consts::PI * 0.04f64.powi(2) - 373.0
}

/// The force loop's amplitude sweep follows the step's sign. Pushes: 0.1 N to 1.2 × the
/// supply's headroom, ascending; the smallest settles as the linear design (within 1 %),
/// the difference grows, and the largest asks more than the cylinder can press with: the
/// nonlinear loop cannot settle (difference ∞), so the linear design stops holding there
/// at the latest; the contact never opens.
#[test]
fn force_loop_push_sweep_from_small_to_beyond_the_supply() {
    let v = json(&force_args(&["--step", "1N", "--t-final", "1s"]));
    let rows = v["amplitude_sweep"].as_array().unwrap();
    assert!(rows.len() >= 8, "{}", rows.len());
    let amp: Vec<f64> = rows.iter().map(|r| f(&r["amplitude"])).collect();
    assert!((amp[0] - 0.1).abs() < 1e-12, "{amp:?}");
    let last = amp[amp.len() - 1];
    assert!((last / (1.2 * headroom()) - 1.0).abs() < 1e-6, "{amp:?}");
    assert!(amp.windows(2).all(|w| 0.0 < w[0] && w[0] < w[1]), "{amp:?}");
    assert!(rows.iter().all(|r| r["amplitude_mm"].is_null()));
    assert!(rows.iter().all(|r| r["contact_opened"] == false));
    assert!(v["linear_fails_from_mm"].is_null());
    let ts = |r: &Value, m: &str| f(&r[m]["settling_time"]);
    let (lin, nl) = (ts(&rows[0], "linear"), ts(&rows[0], "nonlinear"));
    assert!(
        (nl / lin - 1.0).abs() < 0.01,
        "0.1 N: linear {lin} s, nonlinear {nl} s"
    );
    let diff: Vec<f64> = rows.iter().map(|r| f_inf(&r["difference"])).collect();
    assert!(diff[0] < 0.01, "{diff:?}");
    let n = rows.len();
    assert!(diff[n - 2] > 10.0 * diff[0], "{diff:?}");
    assert_eq!(rows[n - 1]["nonlinear"]["settled"], false);
    assert_eq!(rows[n - 1]["difference"], "inf");
    let first = diff.iter().position(|&x| x > 0.1).unwrap();
    assert_eq!(f(&v["linear_fails_from"]), amp[first]);
}

/// Releases: 0.1 N to 1.2·F0 = 447.6 N; the contact opens exactly for those past F0. Even
/// the smallest differs by more than 5 % (measured 7.7 %): a release vents chamber 1 through
/// the other metering edge, whose gain the one-sided linearisation (u → 0⁺) does not hold.
#[test]
fn force_loop_release_sweep_opens_the_contact_past_the_preload() {
    let v = json(&force_args(&["--step", "-1N", "--t-final", "1s"]));
    let rows = v["amplitude_sweep"].as_array().unwrap();
    let amp: Vec<f64> = rows.iter().map(|r| f(&r["amplitude"])).collect();
    assert!((amp[0] + 0.1).abs() < 1e-12, "{amp:?}");
    assert!((amp[amp.len() - 1] + 1.2 * 373.0).abs() < 1e-6, "{amp:?}");
    assert!(amp.windows(2).all(|w| w[1] < w[0] && w[0] < 0.0), "{amp:?}");
    for (r, a) in rows.iter().zip(&amp) {
        assert_eq!(r["contact_opened"], -a > 373.0, "{a} N: {r}");
    }
    let diff: Vec<f64> = rows.iter().map(|r| f_inf(&r["difference"])).collect();
    assert!(diff[0] > 0.05 && diff[0] < 0.1, "{diff:?}");
    assert_eq!(rows[rows.len() - 1]["difference"], "inf");
}

/// The CSV rows of a run, as numbers.
fn csv_rows(path: &std::path::Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// A force profile (s, N: the change from the preload) that is constant from t = 0 is the
/// step: the same trajectories on both models, to the bit; a second row moves the setpoint
/// and the force follows it (the CSV's `r` and `y` in N).
#[test]
fn force_loop_profile_constant_is_the_step_and_is_followed() {
    let d = dir();
    let prof = d.join("force_profile.csv");
    std::fs::write(&prof, "time_s,setpoint_n\n0,10\n").unwrap();
    let (a, b) = (d.join("force_step.csv"), d.join("force_prof.csv"));
    let common = ["--t-final", "1s", "--no-sweep", "--csv"];
    let step = json(&force_args(
        &[&common[..], &[a.to_str().unwrap(), "--step", "10N"]].concat(),
    ));
    let p = prof.to_str().unwrap();
    let pr = json(&force_args(
        &[&common[..], &[b.to_str().unwrap(), "--profile", p]].concat(),
    ));
    assert_eq!(pr["input"], "profile");
    assert!(pr["cases"][1]["step_info"].is_null());
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let d_of = |v: &Value| f(&v["cases"][1]["max_abs_difference"]);
    assert_eq!(d_of(&step), d_of(&pr));
    // 10 N, then 30 N from 0.5 s: the force reaches each level within 2 % of its step.
    std::fs::write(&prof, "0,10\n0.5,30\n").unwrap();
    json(&force_args(
        &[&common[..], &[b.to_str().unwrap(), "--profile", p]].concat(),
    ));
    let rows = csv_rows(&b);
    let at = |t: f64| rows.iter().find(|x| x[0] >= t).unwrap().clone();
    let (before, after) = (at(0.49), at(0.999));
    assert_eq!((before[1], after[1]), (10.0, 30.0));
    // Columns t, r, y_linear, u_linear, y_nonlinear, …
    for x in [&before, &after] {
        for y in [x[2], x[4]] {
            assert!(
                (y - x[1]).abs() < 0.02 * 20.0,
                "t = {}: {y} N vs {} N",
                x[0],
                x[1]
            );
        }
    }
    std::fs::write(&prof, "0,10\n0.5,x\n").unwrap();
    bad(
        &force_args(&["--profile", p]),
        &["--profile", "line 2", "(s, N)"],
    );
}

/// `--pulses` on the force loop: Fig. 19's timing as a force setpoint train from the
/// preload (10 N from t = 0, 20 N during [100, 101) s, [120, 121) s): the force follows
/// each level on both models, within 2 % of the pulse height before the level changes.
#[test]
fn force_loop_pulses_are_followed() {
    let csv = dir().join("force_pulses.csv");
    let v = json(&force_args(&[
        "--pulses",
        "--step",
        "10N",
        "--t-final",
        "125s",
        "--no-sweep",
        "--csv",
        csv.to_str().unwrap(),
    ]));
    assert_eq!(v["input"], "pulses");
    assert!(v["cases"][1]["step_info"].is_null());
    assert_eq!(v["cases"][1]["contact_opened"], false);
    let rows = csv_rows(&csv);
    // The last grid point before each level ends (grid step 125/2000 s = 62.5 ms).
    let before = |t: f64| rows.iter().rev().find(|x| x[0] < t).unwrap().clone();
    for (end, level) in [
        (100.0, 10.0),
        (101.0, 20.0),
        (120.0, 10.0),
        (121.0, 20.0),
        (125.0, 10.0),
    ] {
        let x = before(end);
        assert_eq!(x[1], level, "setpoint at {} s", x[0]);
        for y in [x[2], x[4]] {
            assert!(
                (y - level).abs() < 0.2,
                "t = {} s: {y} N vs {level} N",
                x[0]
            );
        }
    }
}

/// The force loop's reach at the defaults (D = 80, d = 25, L = 100 mm; Ps = 0.7, Pa = 0.1,
/// Δp = 0.02 MPa; Ke = 1e5 N/m), by hand:
/// A1 = π/4·0.08² = 5.026548e-3 m², A2 = A1 − π/4·0.025² = 4.535674e-3 m²,
/// F0 = P10·A1 − P20·A2 − Pa·(A1 − A2) = 0.68e6·A1 − 0.12e6·A2 − 0.1e6·(A1 − A2) = 2824.684 N,
/// push = (Ps − Pa)·A1 − F0 = 3015.929 − 2824.684 = 191.244 N (Ke·L/2 = 5000 N is not the
/// bound), release = F0; accepted: [−1.2·2824.684, 1.2·191.244] = [−3389.621, 229.493] N.
/// Returns (F0, push, accepted min, accepted max).
fn default_reach() -> (f64, f64, f64, f64) {
    let pi4 = std::f64::consts::FRAC_PI_4;
    let a1 = pi4 * 0.08f64.powi(2);
    let a2 = a1 - pi4 * 0.025f64.powi(2);
    let f0 = 0.68e6 * a1 - 0.12e6 * a2 - 0.1e6 * (a1 - a2);
    let push = 0.6e6 * a1 - f0;
    assert!((f0 - 2824.684).abs() < 1e-3 && (push - 191.244).abs() < 1e-3);
    (f0, push, -1.2 * f0, 1.2 * push)
}

/// A force step the cylinder cannot hold on the part, and far beyond (past 1.2 × the reach),
/// is refused before any work — one line naming the flag, its value and the range computed
/// from the parameters, exit 2 — instead of the solver chattering at P1 → Ps for 4–24 s and
/// failing with a 10-number state dump (the code before: `--step 1e4N` exited 1 after the
/// step limit of 2,000,000). The same for the pulses (2 × the step) and a profile row, and
/// under `--load 373N` (F0 = 373 N: [−447.6, 1.2·(3015.929 − 373)] = [−447.6, 3171.514] N).
#[test]
fn a_force_step_beyond_the_reach_is_refused_with_the_computed_range() {
    let (_, _, lo, hi) = default_reach();
    // The message's bounds are rounded inwards to 1 mN.
    let (lo_text, hi_text) = ("-3389.621 N", "229.493 N");
    assert!(
        (lo - -3389.621).abs() < 1e-3 && (hi - 229.493).abs() < 1e-3,
        "{lo} {hi}"
    );
    let start = std::time::Instant::now();
    for step in [
        "1e4N",
        "-1e4N",
        "1e5N",
        "1e6N",
        "1e9N",
        "229.5N",
        "-3389.63N",
        "5kN",
    ] {
        for extra in [&[][..], &["--no-sweep"][..]] {
            let mut args = vec!["--loop", "force", "--step", step];
            args.extend_from_slice(extra);
            bad(
                &args,
                &[
                    "--step",
                    step,
                    lo_text,
                    hi_text,
                    "beyond what the cylinder can hold",
                ],
            );
        }
    }
    bad(
        &["--loop", "force", "--step", "115N", "--pulses"],
        &["--step", "115N", "--pulses", "230 N", hi_text],
    );
    let prof = dir().join("force_profile_beyond.csv");
    std::fs::write(&prof, "time,force\n0,10\n1,5000\n").unwrap();
    let p = prof.to_str().unwrap();
    bad(
        &["--loop", "force", "--profile", p],
        &["--profile", "data row 2", "5000 N", lo_text, hi_text],
    );
    let push_373 = 0.6e6 * std::f64::consts::PI * 0.04f64.powi(2) - 373.0;
    assert!((1.2 * push_373 - 3171.5147).abs() < 1e-3, "{push_373}");
    bad(
        &["--loop", "force", "--load", "373N", "--step", "3172N"],
        &["--step", "3172N", "-447.6 N", "3171.514 N", "F0 = 373 N"],
    );
    // Refused before any work: 21 refusals, no tuner, no solver.
    assert!(
        start.elapsed().as_secs_f64() < 20.0,
        "{:?}",
        start.elapsed()
    );
}

/// Steps inside the accepted range answer with the physics. Inside the reach (172 N = 0.9 ×
/// 191.244 N) the tuned PI settles on the setpoint (measured 16.45 s; the valve's gain falls
/// as P1 nears Ps). Beyond it (210 N) the result says so and the force ends at the reach,
/// P1 = Ps, P2 = Pa: ΔF = (Ps − Pa)·A1 − F0 = 191.244 N (measured to 1e-9). A release past
/// F0 (−3389 N, the edge of the range) opens the contact and the force ends at −F0. On the
/// code before, the Sanville flow's infinite slope at zero drop made the last one chatter to
/// the step limit (35 s in release, exit 1).
#[test]
fn force_steps_inside_the_range_answer_with_the_physics() {
    let (f0, push, _, _) = default_reach();
    let csv = dir().join("force_reach.csv");
    let c = csv.to_str().unwrap();
    let nl = |step: &'static str, t: &'static str| -> (Value, Vec<Vec<f64>>) {
        let v = json(&[
            "--loop",
            "force",
            "--step",
            step,
            "--t-final",
            t,
            "--model",
            "nonlinear",
            "--no-sweep",
            "--csv",
            c,
        ]);
        (v, csv_rows(&csv))
    };
    let (v, rows) = nl("172N", "30s");
    let reach = &v["force_reach"];
    assert!((f(&reach["push_n"]) - push).abs() < 1e-9 && reach["push_by_stroke"] == false);
    assert!((f(&reach["release_n"]) - f0).abs() < 1e-9);
    assert_eq!(v["beyond_reach"], false);
    let case = &v["cases"][0];
    assert_eq!(case["step_info"]["settled"], true, "{case}");
    let last = rows.last().unwrap();
    assert!((last[2] - 172.0).abs() < 0.02 * 172.0, "{last:?}");

    let (v, rows) = nl("210N", "30s");
    assert_eq!(v["beyond_reach"], true);
    assert_eq!(v["cases"][0]["step_info"]["settled"], false);
    let last = rows.last().unwrap();
    assert!((last[2] - push).abs() < 1e-3 * push, "{last:?} vs {push}");
    // The chambers at the supply and the atmosphere (MPa).
    assert!(
        (last[4] - 0.7).abs() < 1e-4 && (last[5] - 0.1).abs() < 1e-4,
        "{last:?}"
    );
    let text = pumpgrind()
        .args([
            "simulate",
            "--loop",
            "force",
            "--step",
            "210N",
            "--model",
            "nonlinear",
        ])
        .args(["--no-sweep", "--t-final", "2s"])
        .assert()
        .success();
    let t = String::from_utf8_lossy(&text.get_output().stdout).to_string();
    assert!(t.contains("BEYOND what the cylinder can produce"), "{t}");
    assert!(t.contains("to +1.9124e2 N (limited by the supply)"), "{t}");

    let (v, rows) = nl("-3389N", "7s");
    assert_eq!(v["beyond_reach"], true);
    assert_eq!(v["cases"][0]["contact_opened"], true);
    let last = rows.last().unwrap();
    assert!((last[2] + f0).abs() < 1e-6 * f0, "{last:?}");
}

/// The default force command with a release, its sweep down to 1.2·F0 included, answers:
/// before the laminar end of the flow law the sweep's −3389.6 N row chattered to the step
/// limit (33 s in release, exit 1).
#[test]
fn the_release_sweep_of_the_default_preload_answers() {
    let v = json(&["--loop", "force", "--step", "-10N"]);
    let rows = v["amplitude_sweep"].as_array().unwrap();
    assert_eq!(rows.len(), 10);
    let last = &rows[9];
    assert!(
        (f(&last["amplitude"]) - default_reach().2).abs() < 1e-6,
        "{last}"
    );
    assert_eq!(last["contact_opened"], true);
}

/// A sampled controller whose samples over the horizon exceed the solver's step budget
/// (2e6: each sample instant is a step) is refused before any work, naming the horizon, the
/// sample count and the longest horizon at that rate (1 MHz × 1000 s = 1e9 samples; at most
/// 2e6/1e6 = 2 s). It used to run into the step limit after ≈ 20 s and 1.9 GB.
#[test]
fn a_sampled_controller_beyond_the_step_budget_is_refused() {
    bad(
        &[
            "--loop",
            "force",
            "--step",
            "10N",
            "--rate",
            "1MHz",
            "--t-final",
            "1000s",
        ],
        &[
            "--t-final",
            "1000 s",
            "1e9 samples",
            "≤ 2000000",
            "horizon ≤ 2 s",
        ],
    );
    bad(
        &[
            "--step",
            "1mm",
            "--rate",
            "1MHz",
            "--t-final",
            "2.5s",
            "--no-sweep",
        ],
        &["--t-final", "2.5 s", "2.5e6 samples", "horizon ≤ 2 s"],
    );
}

/// `simulate` parses its own `--pid` (three or four numbers); a part that is not a number is
/// refused in the one line every `--pid` gets (`disturb --pid`'s, word for word): the flag,
/// the part and its text, and what each part accepts — exit 2, before any simulation.
#[test]
fn a_pid_part_that_is_not_a_number_names_the_part_and_the_accepted_range() {
    let stderr = |cmd: &str, pid: &str| {
        let out = pumpgrind().args([cmd, "--pid", pid]).assert().code(2);
        String::from_utf8_lossy(&out.get_output().stderr).to_string()
    };
    let range = "KP, KI, KD are finite numbers, TF a finite time constant >= 0 s";
    for (pid, part) in [
        ("abc,0,0,0", "KP = \"abc\""),
        ("1,x,0,0", "KI = \"x\""),
        ("1,0,0,y", "TF = \"y\""),
    ] {
        let err = stderr("simulate", pid);
        assert_eq!(err, stderr("disturb", pid), "{pid}");
        bad(&["--pid", pid], &["--pid", part, "is not a number", range]);
    }
    // The three-number form (TF = 0) names the same part and range.
    bad(&["--pid", "1,0,z"], &["--pid", "KD = \"z\"", range]);
    bad(&["--pid", "abc,0,0"], &["--pid", "KP = \"abc\"", range]);
}

/// Steps below what the nonlinear solver resolves are refused: below 1e-4 mm (0.01 N) its
/// tolerance, tightened in proportion to the step down to 1e-4 × that of a 1-mm (100-N) step,
/// stays put while the response shrinks. A 1e-12 mm step reported 317 % overshoot, 1e-9 mm
/// settled at 7.07 s against the linear 1.84 s. At the bound the nonlinear metrics equal the
/// linear ones (a small step is linear) to 1e-5 (force: 1e-4); a profile row at a time the solver cannot
/// start from (1e-20 s) is refused, and a FIFO as the profile.
#[test]
fn steps_below_the_solvers_resolution_are_refused() {
    bad(
        &["--step", "1e-9mm", "--no-sweep"],
        &["--step = 1e-9mm", "at least 0.0001 mm"],
    );
    bad(
        &["--step", "0.99e-4mm", "--pulses"],
        &["--step = 0.99e-4mm with --pulses", "at least 0.0001 mm"],
    );
    bad(
        &["--loop", "force", "--step", "1e-7N", "--no-sweep"],
        &["--step = 1e-7N", "at least 0.01 N"],
    );
    for (args, tol) in [
        (vec!["--step", "1e-4mm", "--no-sweep"], 1e-5),
        // 2e-5 apart here: the loop's own nonlinearity (1.7e-3 at a 1-N step), not noise.
        (
            vec!["--loop", "force", "--step", "0.01N", "--no-sweep"],
            1e-4,
        ),
    ] {
        let v = json(&args);
        let cases = v["cases"].as_array().unwrap();
        let (lin, nl) = (&cases[0]["step_info"], &cases[1]["step_info"]);
        for key in ["settling_time", "overshoot", "rise_time"] {
            let (a, b) = (f(&lin[key]), f(&nl[key]));
            assert!((a - b).abs() <= tol * a.abs(), "{args:?} {key}: {a} vs {b}");
        }
    }
    let d = dir();
    let p = d.join("tiny-time.csv");
    std::fs::write(&p, "0,1\n1e-20,2\n").unwrap();
    let ps = p.display().to_string();
    bad(
        &["--profile", &ps, "--no-sweep"],
        &["line 2", "time must be 0 or at least 1e-12 s"],
    );
    std::fs::write(&p, "0,1\n1e-12,2\n").unwrap();
    json(&["--profile", &ps, "--no-sweep"]);
    // Two rows one ulp apart: a piece the solver cannot run either (it failed, exit 1).
    std::fs::write(&p, "0,1\n0.1,2\n0.10000000000000002,3\n").unwrap();
    bad(
        &["--profile", &ps, "--no-sweep"],
        &["line 3", "at least 1e-12 s apart"],
    );
    // A tolerance too loose for any metric (at 1e-2 a 1-mm step "overshot" 115 %).
    bad(&["--rtol", "1e-5"], &["--rtol = 1e-5", "(0, 1e-6]"]);
    let fifo = d.join("profile.fifo");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let fs = fifo.display().to_string();
        bad(&["--profile", &fs, "--no-sweep"], &["(a FIFO)"]);
    }
}

/// The sweep's text table says "unsettled" where one model does not settle (its difference is
/// infinite: JSON "inf"); it printed inf.
#[test]
fn the_sweep_table_says_unsettled_not_inf() {
    let args = [
        "simulate", "--loop", "force", "--pulses", "--step", "100N", "--rate", "10Hz",
    ];
    let out = pumpgrind().args(args).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    let rows: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("Amplitude sweep"))
        .collect();
    assert!(rows.iter().any(|l| l.contains("unsettled")), "{text}");
    assert!(
        !rows
            .iter()
            .any(|l| l.split_whitespace().any(|w| w == "inf")),
        "{text}"
    );
    let v = json(&args[1..]);
    let d = &v["amplitude_sweep"];
    assert!(
        d.as_array()
            .unwrap()
            .iter()
            .any(|r| r["difference"] == "inf"),
        "{d}"
    );
}
