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
        &force(&["--step", "1N", "--pulses"]),
        &["--loop force", "--pulses"],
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
    // Grows: the largest step differs at least 10× more than the smallest (at 0.01 mm the
    // models agree to the valve's one-sided linearisation, a few 1e-3).
    assert!(diff[diff.len() - 1] > 10.0 * diff[0], "{diff:?}");
    assert!(diff[0] < 0.01, "{diff:?}");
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
    let v = json(&with("1N"));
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

    let v = json(&with("-400N"));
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
    ]);
    assert_eq!(v["gains"], "tuned");
    assert!((f(&v["pid"]["kp"]) - 0.01418).abs() < 1e-4, "{}", v["pid"]);
    let cases = v["cases"].as_array().unwrap();
    let ts = |c: &Value| f(&c["step_info"]["settling_time"]);
    let (lin, nl) = (ts(&cases[0]), ts(&cases[1]));
    assert!(lin < 2.0 && (nl - lin).abs() < 0.02 * lin, "{nl} vs {lin}");
    assert_eq!(cases[1]["contact_opened"], false);
}
