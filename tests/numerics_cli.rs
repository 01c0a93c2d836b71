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
        assert!(
            text.contains("ill-posed") && text.contains("1 + L(∞)"),
            "{text}"
        );
    }
    let (code, text) = run(&["hurwitz", "--num", "1 0", "--den", "1 1"]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("STABLE"), "{text}");
}

/// An UNDECIDED verdict is a computation not completed on valid input: the whole output, and
/// exit 1 in text and JSON (it was exit 0). A degree-60 polynomial with 60 well-separated
/// real roots in [0.1, 10], 3 of them in the right half-plane (the probe's; the float Routh
/// array is not certified and the exact count is over its cost bound).
#[test]
fn an_undecided_verdict_exits_1_with_the_output() {
    let poly = "1.0 85.971096424216236 3646.51868250858 101713.25847772009 2096712.1071080522 34016887.991935223 451599343.14138382 5036289243.4596987 48079157808.248462 398584227140.65514 2902755648671.6195 18754568722072.422 108468256285842.04 566438255191983.21 2694202414641040.2 11774851598635457.0 47692162264290865.0 1.8037664183233432e+17 6.4050822470382054e+17 2.1406693301510679e+18 6.7283900697134189e+18 1.9819781446612739e+19 5.4440037074069515e+19 1.3867335903028265e+20 3.2592872455467855e+20 7.0381811916647696e+20 1.3917081656556794e+21 2.5134609650260637e+21 4.1379879200721664e+21 6.2008418133513539e+21 8.4476472380092268e+21 1.0451974392224002e+22 1.1733412105179728e+22 1.1939835357303439e+22 1.1002105570546089e+22 9.1697653275589735e+21 6.903492097644151e+21 4.6873360251529245e+21 2.8649120922822573e+21 1.5726257916074804e+21 7.730832153748567e+20 3.3910286850882818e+20 1.3208632867572166e+20 4.5387754780119375e+19 1.3626540568143358e+19 3.5200924886009912e+18 7.6131445534576878e+17 1.2991966508860736e+17 14505496034892847.0 -153501185505006.13 -575036303440444.66 -173277093165511.56 -34272470981315.729 -5150930677330.9183 -610195286288.39947 -57257166573.077948 -4204549609.8636047 -234782687.76215872 -9440499.5926573348 -245015.26949810529 -3097.4598074889767";
    let (code, text) = run(&["hurwitz", "--poly", poly]);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("verdict: UNDECIDED"), "{text}");
    assert!(text.contains("undecided for 1 of 1"), "{text}");
    let (code, json) = run(&["hurwitz", "--poly", poly, "--json"]);
    assert_eq!(code, 1);
    let json = &json[..json.rfind('}').unwrap() + 1];
    let v: Value = serde_json::from_str(json).unwrap();
    assert_eq!(v["verdict"], "undecided");
}

/// A subnormal PID gain (5e-324) made C·G = 0 and the loop was reported "marginal" (its
/// integrator); refused as the gain, one line, exit 2. The smallest normal gains are analysed:
/// Kp = 1e-300 on the integrating plant closes a stable loop.
#[test]
fn subnormal_pid_gains_are_refused() {
    let base = ["bode", "--bore", "80", "--stroke", "100", "--pid"];
    let mut args = base.to_vec();
    args.push("5e-324,0,0,0");
    let (code, text) = run(&args);
    assert_eq!(code, 2, "{text}");
    assert_eq!(text.trim_end().lines().count(), 1, "{text}");
    assert!(
        text.contains("--pid KP = 5e-324") && text.contains("normal float"),
        "{text}"
    );
    let mut args = base.to_vec();
    args.push("1e-300,0,0,0");
    let (code, text) = run(&args);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("closed loop (unity feedback): stable"),
        "{text}"
    );
}

/// Hurwitz minors that floating point cannot compute are said to be, never printed as NaN:
/// 1e130 s² + 2e-204 s − 1e93 normalises to z² + 4.6e-316 z − 0.53, whose elimination divides
/// by the subnormal pivot (Δ2 printed "NaNe0", the reason "Δ2 ≈ 0" was false: Δ2 = a1·a0 < 0);
/// 1e-114 s³ + 2e182 s² + 3e-188 s − 7e118 failed its JSON ("internal error … NaN") while the
/// text exited 0. Both have one root in the right half-plane (one sign change of their
/// coefficients, and the product of the roots' signs). A degree-30 polynomial whose Routh
/// array stops at an overflow labels the rows it shows with their own powers (they read z^2,
/// z^1, z^0 for z^30 … z^28).
#[test]
fn minors_beyond_floating_point_are_said_not_computable() {
    for poly in ["1e+130 2e-204 -1e+93", "1e-114 2e+182 3e-188 -7e+118"] {
        let (code, text) = run(&["hurwitz", "--poly", poly]);
        assert_eq!(code, 0, "{text}");
        assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
        assert!(text.contains("not computable in floating point"), "{text}");
        assert!(!text.contains("≈ 0"), "{text}");
        let (code, json) = run(&["hurwitz", "--poly", poly, "--json"]);
        assert_eq!(code, 0, "{json}");
        let v: Value = serde_json::from_str(&json).unwrap();
        let c = &v;
        assert_eq!(c["rhp_roots"], 1, "{c}");
        assert_eq!(c["verdict"], "unstable");
        let minors = c["minors"].as_array().unwrap();
        assert!(minors.iter().any(|m| m == "not computable"), "{c}");
        assert!(!json.contains("NaN"), "{json}");
    }
    let p30 = "50671.508949673975 2.69710162033623e+52 6.254697535355251e-190 13969582.44394353 8.504173854606198e+77 6.111157995867839e+175 2.979022185553279e-244 1.0983925402355637e-118 2.52535533561343e-246 6.119565961397172e+185 1.1563505858151875e+116 1.3433891052965996e-275 2.07039151560009e+289 7.155972704494744e+278 2.2569405542256278e+92 2.17581891131134e+69 3.136585165284457e-206 1.0010186519785976e-291 1.0684635284311354e+17 5.378523881637273e-265 1.3333914891486993e-186 1.4649007424945925e-155 1.120865585153597e-282 2.294440151450909e-22 2.0829075490891842e-36 2.859414473531515e+205 298173373182.8256 1.4963209326593444e+84 0.7309561493711004 2.9493012454668004e+97 2.499936398012461e-26";
    let (_, text) = run(&["hurwitz", "--poly", p30]);
    assert!(!text.contains("NaN"), "{text}");
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with("z^") && l.contains('|'))
        .collect();
    assert!(rows[0].trim_start().starts_with("z^30 "), "{rows:?}");
    assert!(
        !rows.iter().any(|r| r.trim_start().starts_with("z^0 ")),
        "{rows:?}"
    );
}
