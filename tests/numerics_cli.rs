//! Issue 9, section 3: numerical extremes through the CLI. Text and JSON agree on the
//! verdict and the numbers, neither prints NaN or inf as a number, exit codes match.

use assert_cmd::Command;
use serde_json::Value;

fn run(args: &[&str]) -> (i32, String) {
    let out = Command::cargo_bin("pumpgrind")
        .expect("binary builds")
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).expect("UTF-8") + &String::from_utf8_lossy(&out.stderr),
    )
}

fn no_nan_or_inf_number(text: &str) {
    for word in text.split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')') {
        let w = word.trim_matches(|c: char| c == '°' || c == ':');
        assert!(
            !matches!(w, "NaN" | "nan" | "inf" | "-inf"),
            "prints {w:?} as a number:\n{text}"
        );
    }
}

#[test]
fn hurwitz_tiny_and_huge_coefficients_text_and_json_agree() {
    let poly = "1e-300 1 1e300";
    let (code, text) = run(&["hurwitz", "--poly", poly]);
    assert_eq!(code, 0, "{text}");
    no_nan_or_inf_number(&text);
    assert!(text.contains("verdict: STABLE"), "{text}");
    let (code, json) = run(&["hurwitz", "--poly", poly, "--json"]);
    assert_eq!(code, 0, "{json}");
    let v: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["verdict"], "stable");
    assert_eq!(v["rhp_roots"], 0);
}

#[test]
fn hurwitz_degree_60_binomial_prints_finite_numbers() {
    // (s+1)^60 expanded: coefficients up to 1.18e17, Δ60 ≈ 4e532.
    let mut c = vec![1.0f64];
    for _ in 0..60 {
        let mut n = vec![0.0; c.len() + 1];
        for (i, x) in c.iter().enumerate() {
            n[i] += x;
            n[i + 1] += x;
        }
        c = n;
    }
    let poly: Vec<String> = c.iter().map(|x| format!("{x:e}")).collect();
    let poly = poly.join(" ");
    let (code, text) = run(&["hurwitz", "--poly", &poly]);
    assert_eq!(code, 0, "{text}");
    no_nan_or_inf_number(&text);
    assert!(text.contains("verdict: STABLE"));
    let (code, json) = run(&["hurwitz", "--poly", &poly, "--json"]);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["verdict"], "stable");
    let last = v["minors"][59].as_str().expect("Δ60 beyond f64 is text");
    assert!(last.contains("e53"), "{last}");
}

#[test]
fn hurwitz_out_of_range_is_refused_in_one_line() {
    let (code, text) = run(&["hurwitz", "--poly", "5e-324 1.7e308"]);
    assert_eq!(code, 2, "{text}");
    assert_eq!(text.trim().lines().count(), 1, "{text}");
}

#[test]
fn bode_tiny_time_constant_has_no_nan_rows() {
    let (code, text) = run(&["bode", "--num", "1", "--den", "1e-308 1"]);
    assert_eq!(code, 0, "{text}");
    no_nan_or_inf_number(&text);
    let (code, json) = run(&["bode", "--num", "1", "--den", "1e-308 1", "--json"]);
    assert_eq!(code, 0, "{json}");
    let v: Value = serde_json::from_str(&json).unwrap();
    assert!(v["frequency"].as_array().unwrap().len() > 10);
}

#[test]
fn bode_json_of_poles_on_the_imaginary_axis() {
    // 1/(s² + 1): PM 0° and GM 0 dB at √2 (was "internal error … NaN").
    let (code, json) = run(&["bode", "--num", "1", "--den", "1 0 1", "--json"]);
    assert_eq!(code, 0, "{json}");
    let v: Value = serde_json::from_str(&json).unwrap();
    let m = &v["margins"];
    assert!((m["gain_crossover"].as_f64().unwrap() - 2f64.sqrt()).abs() < 1e-9);
    assert!(m["phase_margin"].as_f64().unwrap().abs() < 1e-9);
    let (code, text) = run(&["bode", "--num", "1", "--den", "1 0 1"]);
    assert_eq!(code, 0);
    no_nan_or_inf_number(&text);
    assert!(
        text.contains("phase margin 0.0000° at the gain crossover ω = 1.4142e0"),
        "{text}"
    );
}

/// Gain crossovers closer to an axis pole than one float spacing (1e-300/(s² + 1): at
/// ω = 1 ± 5e-301) cannot be answered in f64: refused in one line, exit 2, in text and JSON
/// alike (it printed a gain margin of 5693 dB with exit 0).
#[test]
fn bode_crossover_within_a_float_of_an_axis_pole_is_refused() {
    for json in [false, true] {
        let mut args = vec!["bode", "--num", "1e-300", "--den", "1 0 1"];
        if json {
            args.push("--json");
        }
        let (code, text) = run(&args);
        assert_eq!(code, 2, "{text}");
        assert_eq!(text.trim_end().lines().count(), 1, "{text}");
        assert!(
            text.contains("transfer function") && text.contains("pole at ω = 1e0"),
            "{text}"
        );
    }
}

/// Horizons and bands a sampled step cannot honour are refused before any work, in one line
/// naming the flag and the range computed for this loop (1/(s + 1): ‖A‖ = 1, so with 1001
/// samples at most 1000·1e30 = 1e33 s): `--t-final 1e45` ran for minutes, `1e100` wrote NaN
/// samples, `5e-324` wrote every row at t = 0, `--settle-band 1e-307` said "not settled"
/// (ln(1e307) = 706.9 s is the truth), a loop with poles 1e400 apart said "not settled".
/// Just inside the ranges the step answers: the settling time of 1/(s + 1) is −ln 0.02.
#[test]
fn step_horizons_and_bands_out_of_reach_are_refused() {
    let tau = ["step", "--num", "1", "--den", "1 1"];
    for (extra, says) in [
        (
            ["--t-final", "1e45"],
            "--t-final = 1e45 s: at most 1e33 s with 1001 samples",
        ),
        (
            ["--t-final", "1e100"],
            "--t-final = 1e100 s: at most 1e33 s",
        ),
        (["--t-final", "5e-324"], "--t-final = 5e-324 s: at least"),
        (
            ["--settle-band", "1e-307"],
            "--settle-band = 1e-307: must be in [1e-12, 0.5)",
        ),
    ] {
        let mut args = tau.to_vec();
        args.extend(extra);
        let (code, text) = run(&args);
        assert_eq!(code, 2, "{extra:?}: {text}");
        assert_eq!(text.trim_end().lines().count(), 1, "{text}");
        assert!(text.contains(says), "{extra:?}: {text}");
    }
    let (code, text) = run(&["step", "--num", "1", "--den", "1e-200 1 1e-200"]);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("transfer function") && text.contains("too far apart"),
        "{text}"
    );
    for extra in [["--t-final", "1e33"], ["--settle-band", "1e-12"]] {
        let mut args = tau.to_vec();
        args.extend(extra);
        args.push("--json");
        let (code, json) = run(&args);
        assert_eq!(code, 0, "{extra:?}: {json}");
        let v: Value = serde_json::from_str(&json).unwrap();
        let ts = v["cases"][0]["step_info"]["settling_time"]
            .as_f64()
            .unwrap();
        let band: f64 = if extra[0] == "--settle-band" {
            1e-12
        } else {
            0.02
        };
        assert!((ts / -band.ln() - 1.0).abs() < 1e-6, "{extra:?}: {ts}");
    }
}

/// A loop with 1 + L(∞) = 0 (the leading coefficients of N and D cancel) has an improper or
/// no closed loop: s/(1 − s) closes to T = s, yet den + num = 1 was reported "STABLE — a
/// constant polynomial has no roots"; −s/(s + 1) was called a stable closed loop by `bode`.
/// Refused, one line, exit 2; a well-posed neighbour (s/(s + 1)) is analysed.
#[test]
fn ill_posed_loops_are_refused() {
    for args in [
        ["hurwitz", "--num", "1 0", "--den", "-1 1"],
        ["hurwitz", "--num", "-1 0 0", "--den", "1 1 1"],
        ["bode", "--num", "-1 0", "--den", "1 1"],
    ] {
        let (code, text) = run(&args);
        assert_eq!(code, 2, "{args:?}: {text}");
        assert_eq!(text.trim_end().lines().count(), 1, "{text}");
        assert!(text.contains("ill-posed") && text.contains("1 + L(∞)"), "{text}");
    }
    let (code, text) = run(&["hurwitz", "--num", "1 0", "--den", "1 1"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("STABLE"), "{text}");
}
