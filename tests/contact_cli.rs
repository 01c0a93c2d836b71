//! `--contact none|spring-damper` through the CLI (docs/model.md, "Contact"): the force loop
//! runs through the contact by default, `--contact none` is the paper's Eq. 27, and bad
//! contact parameters are refused by the params validation.

use assert_cmd::Command;
use serde_json::Value;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").unwrap()
}

fn stdout(args: &[&str]) -> String {
    let out = pumpgrind().args(args).assert().success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&stdout(args)).expect("stdout is JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| v.as_str().unwrap().parse().unwrap())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

const CYL: [&str; 4] = ["--bore", "80", "--stroke", "100"];

fn with(base: &[&str], extra: &[&str]) -> Vec<String> {
    base.iter()
        .chain(CYL.iter())
        .chain(extra.iter())
        .map(|s| s.to_string())
        .collect()
}

fn args(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// `tf --json` carries F_c/U = b0·(Ce·s + Ke)/(V1·V2·s·(M·s² + (f + Ce)·s + K_p + Ke)) with
/// the coefficients written out from the printed b0, a3 and K_p, and drops it under none.
#[test]
fn tf_prints_the_contact_force_and_none_drops_it() {
    let v = json(&args(&with(&["tf"], &["--json"])));
    let co = &v["coefficients"];
    let (b0, a3, kp) = (f(&co["b0"]), f(&co["a3"]), f(&co["air_spring_n_per_m"]));
    let c = &v["contact"];
    let (ke, ce, ks) = (
        f(&c["stiffness_n_per_m"]),
        f(&c["damping_n_s_per_m"]),
        f(&c["sensor_gain_v_per_n"]),
    );
    assert_eq!((ke, ce, ks), (1e5, 150.0, 1e-3));
    let num: Vec<f64> = c["force"]["num"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    let den: Vec<f64> = c["force"]["den"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    // Monic: F_c/U = (b0/(V1·V2·M))·(Ce·s + Ke)/(s³ + ((f + Ce)/M)·s² + ((K_p + Ke)/M)·s),
    // V1·V2·M = a3, f = 20 N·s/m, M = 5 kg (Table 1).
    let (m, fv) = (5.0, 20.0);
    let lead = den[0];
    assert!(rel(num[0] / lead, b0 * ce / a3) < 1e-9);
    assert!(rel(num[1] / lead, b0 * ke / a3) < 1e-9);
    assert!(rel(den[1] / lead, (fv + ce) / m) < 1e-9);
    assert!(rel(den[2] / lead, (kp + ke) / m) < 1e-9);
    assert_eq!(den[3], 0.0);
    let sn: Vec<f64> = c["sensed"]["num"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert!(rel(sn[1], ks * num[1]) < 1e-12);
    let none = json(&args(&with(&["tf"], &["--json", "--contact", "none"])));
    assert!(none.get("contact").is_none());
    let mut stripped = v.clone();
    stripped.as_object_mut().unwrap().remove("contact");
    assert_eq!(stripped, none);
    let text = stdout(&args(&with(&["tf"], &[])));
    assert!(text.contains("Force through the contact") && text.contains("K_s·F_c/U"));
    assert!(!stdout(&args(&with(&["tf"], &["--contact", "none"]))).contains("contact ("));
}

/// `hurwitz --loop force`: K_crit = (f + Ce)·(K_p + Ke)·V1·V2/(K_s·b0·(M·Ke − (f + Ce)·Ce))
/// through the contact, written out from the printed coefficients; none: every K is stable.
#[test]
fn hurwitz_force_loop_margins_follow_the_contact() {
    let t = json(&args(&with(&["tf"], &["--json"])));
    let co = &t["coefficients"];
    let (b0, a3, kp) = (f(&co["b0"]), f(&co["a3"]), f(&co["air_spring_n_per_m"]));
    let vv = a3 / 5.0;
    let want = (20.0 + 150.0) * (kp + 1e5) * vv / (1e-3 * b0 * (5.0 * 1e5 - 170.0 * 150.0));
    let h = json(&args(&with(&["hurwitz"], &["--loop", "force", "--json"])));
    let case = &h["cylinders"][0];
    assert!(
        rel(f(&case["k_crit"]), want) < 1e-9,
        "{} vs {want}",
        case["k_crit"]
    );
    assert!(rel(want, 2.7885) < 1e-4, "{want}");
    assert_eq!(case["verdict"], "stable");
    let none = json(&args(&with(
        &["hurwitz"],
        &["--loop", "force", "--contact", "none", "--json"],
    )));
    assert_eq!(none["cylinders"][0]["k_crit"], "inf");
    // The position loop does not depend on the contact model.
    assert_eq!(
        stdout(&args(&with(&["hurwitz"], &[]))),
        stdout(&args(&with(&["hurwitz"], &["--contact", "none"])))
    );
}

/// `step --loop force`: the fitted ≈0.3 s through the contact, ≈0.1 ms on Eq. 27 (ln 50 over
/// the integrator gain b0/(V1·V2)).
#[test]
fn step_force_loop_settles_as_the_fit_says() {
    let v = json(&args(&with(&["step"], &["--loop", "force", "--json"])));
    let ts = f(&v["cases"][0]["step_info"]["settling_time"]);
    assert!(rel(ts, 0.3154) < 1e-3, "{ts}");
    let none = json(&args(&with(
        &["step"],
        &["--loop", "force", "--contact", "none", "--json"],
    )));
    let t = json(&args(&with(&["tf"], &["--json"])));
    let co = &t["coefficients"];
    let p = f(&co["b0"]) / (f(&co["a3"]) / 5.0);
    let ts0 = f(&none["cases"][0]["step_info"]["settling_time"]);
    assert!(rel(ts0, 50f64.ln() / p) < 1e-6, "{ts0}");
}

/// `bode --loop force`: the gain margin is 20·log10(K_crit) = 8.907 dB through the contact;
/// Eq. 27's integrator has none.
#[test]
fn bode_force_loop_gain_margin() {
    let text = stdout(&args(&with(&["bode"], &["--loop", "force"])));
    assert!(text.contains("gain margin  8.9073 dB"), "{text}");
    let none = stdout(&args(&with(
        &["bode"],
        &["--loop", "force", "--contact", "none"],
    )));
    assert!(!none.contains("8.9073"));
}

/// `tune --loop force` runs on both models and finds different controllers.
#[test]
fn tune_force_loop_on_both_models() {
    let a = json(&args(&with(&["tune"], &["--loop", "force", "--json"])));
    let b = json(&args(&with(
        &["tune"],
        &["--loop", "force", "--contact", "none", "--json"],
    )));
    assert_ne!(a, b);
    assert_eq!(a["results"].as_array().map(Vec::len), Some(1));
    assert_eq!(b["results"].as_array().map(Vec::len), Some(1));
}

/// Negative stiffness or damping, a zero or negative sensor gain: refused by the params
/// validation with one line naming the key, the value and the range (exit 2).
#[test]
fn bad_contact_parameters_are_refused() {
    let dir = std::env::temp_dir().join(format!("pumpgrind-contact-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (key, value) in [
        ("contact_stiffness_n_per_m", "-1e5"),
        ("contact_stiffness_n_per_m", "0"),
        ("contact_damping_n_s_per_m", "-150"),
        ("force_sensor_gain_v_per_n", "0"),
        ("force_sensor_gain_v_per_n", "-1e-3"),
    ] {
        let p = dir.join(format!("{key}{value}.json"));
        std::fs::write(&p, format!("{{\"{key}\": {value}}}")).unwrap();
        for cmd in [&["tf"][..], &["step", "--loop", "force"][..]] {
            let mut a: Vec<&str> = cmd.to_vec();
            a.extend(CYL);
            a.extend(["--params", p.to_str().unwrap()]);
            let out = pumpgrind().args(&a).assert().code(2);
            let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
            assert_eq!(err.lines().count(), 1, "{err}");
            assert!(err.starts_with("error: ") && err.contains(key), "{err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
}
