//! CLI tests: every subcommand, its JSON contract, and the bad inputs of the foundation issue.

use assert_cmd::Command;
use serde_json::Value;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn run_json(args: &[&str]) -> Value {
    let out = pumpgrind().args(args).arg("--json").assert().success();
    serde_json::from_slice(&out.get_output().stdout).expect("stdout is JSON")
}

/// Runs and expects exit code 2 with one error line on stderr that contains every `needle`.
fn bad(args: &[&str], needles: &[&str]) {
    let out = pumpgrind().args(args).assert().code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    for n in needles {
        assert!(stderr.contains(n), "stderr {stderr:?} lacks {n:?}");
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line per error: {stderr:?}");
    assert!(stderr.starts_with("error: "), "{stderr:?}");
    assert!(
        out.get_output().stdout.is_empty(),
        "nothing on stdout on error"
    );
}

/// [`bad`] for a params file: the error starts with the file's name.
/// A fresh folder for one test's files: tests run in parallel threads and some use the same
/// file name (two wrote `unit.json` into one shared folder, and one read the other's).
fn scratch_dir() -> std::path::PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("pumpgrind-cli-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn bad_file(cmd: &[&str], name: &str, content: &[u8], needles: &[&str]) {
    let p = scratch_dir().join(name);
    std::fs::write(&p, content).unwrap();
    let path = p.to_str().unwrap();
    let mut args = cmd.to_vec();
    args.extend(["--params", path]);
    let out = pumpgrind().args(&args).assert().code(2);
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        stderr.starts_with(&format!("error: {path}")),
        "{stderr:?} does not start with the file name"
    );
    bad(&args, needles);
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs()
}

fn temp_file(name: &str, content: &str) -> std::path::PathBuf {
    let p = scratch_dir().join(name);
    std::fs::write(&p, content).unwrap();
    p
}

#[test]
fn tf_reference_cylinder_json_contract() {
    let v = run_json(&["tf", "--bore", "80", "--stroke", "100"]);
    assert_eq!(v["variant"], "paper");
    let c = &v["coefficients"];
    // The reference point of docs/paper.md (D = 80, d = 25, L = 100 mm), 4 significant digits.
    assert!(close(f(&c["b0"]), 2.1341e-3, 5e-5));
    assert!(close(f(&c["a3"]), 2.8498e-7, 5e-5));
    assert!(close(f(&c["a2"]), 1.1399e-6, 5e-5));
    assert!(close(f(&c["a1"]), 1.0910e-2, 5e-5));
    assert!(close(f(&c["air_spring_n_per_m"]), 1.9141e5, 5e-5));
    let cyl = &v["cylinder"];
    assert_eq!(f(&cyl["bore_mm"]), 80.0);
    assert_eq!(f(&cyl["rod_mm"]), 25.0);
    assert_eq!(f(&cyl["stroke_mm"]), 100.0);
    for key in ["a1_m2", "a2_m2", "v1_m3", "v2_m3"] {
        assert!(f(&cyl[key]) > 0.0);
    }
    for key in ["k1", "k3", "phi_supply", "phi_exhaust", "critical_ratio"] {
        assert!(f(&v["valve"][key]) > 0.0, "{key}");
    }
    // Y/U = b0/(a3 s^3 + a2 s^2 + a1 s), descending powers, as computed.
    let den = v["position"]["den"].as_array().unwrap();
    assert_eq!(den.len(), 4);
    assert!(close(f(&den[0]), f(&c["a3"]), 1e-12));
    assert!(close(f(&den[2]), f(&c["a1"]), 1e-12));
    assert_eq!(f(&den[3]), 0.0);
    assert_eq!(v["position"]["poles"].as_array().unwrap().len(), 3);
    let pole = &v["position"]["poles"][0];
    assert!(pole["re"].is_number() && pole["im"].is_number());
    assert_eq!(v["load"]["den"].as_array().unwrap().len(), 3);
    // F/U after minreal: b0/(V1·V2·s), the complex pair cancelled.
    assert_eq!(v["force"]["cancelled"].as_array().unwrap().len(), 2);
    let num = v["force"]["num"].as_array().unwrap();
    let den = v["force"]["den"].as_array().unwrap();
    assert_eq!((num.len(), den.len()), (1, 2));
    let vv = f(&cyl["v1_m3"]) * f(&cyl["v2_m3"]);
    assert!(close(f(&num[0]) / f(&den[0]), f(&c["b0"]) / vv, 1e-10));
    assert!(!v["deviations"].as_array().unwrap().is_empty());
}

#[test]
fn tf_text_shows_formulas_and_cancellation() {
    let out = pumpgrind()
        .args(["tf", "--bore", "50", "--stroke", "80"])
        .assert()
        .success();
    let s = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    for needle in [
        "D = 50 mm, d = 20 mm, L = 80 mm",
        "b0 = R·T0·k·(K1·A1·V2 − K3·A2·V1)",
        "a3 = M·V1·V2",
        "K_p = 4·k·P10·A1/L",
        "Y/U",
        "F/U",
        "cancelled",
        "erratum 9",
        "normalised",
        "poles",
    ] {
        assert!(s.contains(needle), "missing {needle:?} in\n{s}");
    }
}

#[test]
fn tf_corrected_variant() {
    let v = run_json(&[
        "tf",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--variant",
        "corrected",
    ]);
    assert_eq!(v["variant"], "corrected");
    // docs/paper.md, Table 2: with the 3 mm dead volume of the nonlinear model it linearises.
    assert!(close(f(&v["coefficients"]["b0"]), 5.0486e-3, 5e-5));
    assert!(close(
        f(&v["coefficients"]["air_spring_n_per_m"]),
        1.0467e5,
        5e-5
    ));
    let dev = v["deviations"].to_string();
    assert!(dev.contains("erratum 6") && dev.contains("erratum 7") && dev.contains("dead volume"));
}

#[test]
fn tf_all_has_sixteen_cylinders_and_is_deterministic() {
    let a = pumpgrind()
        .args(["tf", "--all", "--json"])
        .assert()
        .success();
    let b = pumpgrind()
        .args(["tf", "--all", "--json"])
        .assert()
        .success();
    assert_eq!(a.get_output().stdout, b.get_output().stdout);
    let v: Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let cyl = v["cylinders"].as_array().unwrap();
    assert_eq!(cyl.len(), 16);
    assert!(!String::from_utf8_lossy(&a.get_output().stdout).contains("NaN"));
    let text = pumpgrind().args(["tf", "--all"]).assert().success();
    let s = String::from_utf8_lossy(&text.get_output().stdout).to_string();
    assert_eq!(
        s.lines()
            .filter(|l| l.trim_start().starts_with("80 "))
            .count(),
        4
    );
}

#[test]
fn tf_nonstandard_bore_needs_rod() {
    bad(&["tf", "--bore", "40", "--stroke", "50"], &["--rod", "40"]);
    let v = run_json(&["tf", "--bore", "40", "--rod", "16", "--stroke", "50"]);
    assert_eq!(f(&v["cylinder"]["rod_mm"]), 16.0);
}

#[test]
fn tf_bad_geometry() {
    bad(
        &["tf", "--bore", "50", "--rod", "50", "--stroke", "80"],
        &["--rod = 50", "smaller than the bore", "[0.1, 49.7493] mm"],
    );
    bad(
        &["tf", "--bore", "50", "--rod", "60", "--stroke", "80"],
        &["--rod = 60"],
    );
    bad(
        &["tf", "--bore", "50", "--stroke", "0"],
        &["--stroke = 0", "[1, 10000] mm"],
    );
    bad(
        &["tf", "--bore", "50", "--stroke", "-5"],
        &["--stroke = -5"],
    );
    bad(
        &["tf", "--bore", "50", "--stroke", "NaN"],
        &["--stroke = NaN"],
    );
    bad(
        &["tf", "--bore", "50", "--stroke", "abc"],
        &["--stroke", "abc"],
    );
    bad(&["tf"], &["--bore", "--all"]);
}

#[test]
fn params_file_overrides_a_subset() {
    let p = temp_file(
        "mass.json",
        r#"{"load_mass_kg": 10, "parameters": {"viscous_damping_n_s_per_m": {"value": 40, "unit": "N·s/m"}}}"#,
    );
    let v = run_json(&[
        "tf",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--params",
        p.to_str().unwrap(),
    ]);
    // a3 = M·V1·V2 doubles, a2 = f·V1·V2 doubles, a1 unchanged.
    assert!(close(f(&v["coefficients"]["a3"]), 2.0 * 2.8498e-7, 5e-5));
    assert!(close(f(&v["coefficients"]["a2"]), 2.0 * 1.1399e-6, 5e-5));
    assert!(close(f(&v["coefficients"]["a1"]), 1.0910e-2, 5e-5));
}

#[test]
fn params_json_round_trips() {
    let first = pumpgrind().args(["params", "--json"]).assert().success();
    let text = String::from_utf8_lossy(&first.get_output().stdout).to_string();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(f(&v["parameters"]["supply_pressure_mpa"]["value"]), 0.7);
    assert!(v["parameters"]["rodless_pressure_mpa"]["value"].is_null());
    assert!(close(
        f(&v["parameters"]["rodless_pressure_mpa"]["derived_value"]),
        0.68,
        1e-12
    ));
    assert_eq!(v["cylinders"]["bores"].as_array().unwrap().len(), 4);
    // The printed file is accepted back and changes nothing in the model.
    let p = temp_file("roundtrip.json", &text);
    let a = run_json(&["tf", "--all", "--params", p.to_str().unwrap()]);
    let b = run_json(&["tf", "--all"]);
    assert_eq!(a, b);
    // And an edited copy takes effect.
    let edited = text.replace("\"value\": 0.7,", "\"value\": 0.8,");
    assert_ne!(edited, text);
    let p = temp_file("edited.json", &edited);
    let v = run_json(&["params", "--params", p.to_str().unwrap()]);
    assert_eq!(f(&v["parameters"]["supply_pressure_mpa"]["value"]), 0.8);
    assert!(
        v["parameters"]["supply_pressure_mpa"]["origin"]
            .as_str()
            .unwrap()
            .starts_with("override")
    );
    let text = pumpgrind().arg("params").assert().success();
    let s = String::from_utf8_lossy(&text.get_output().stdout).to_string();
    assert!(s.contains("supply_pressure_mpa") && s.contains("MPa") && s.contains("80/25"));
}

#[test]
fn params_file_bad_inputs() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "nan.json",
            r#"{"supply_pressure_mpa": NaN}"#,
            &["nan.json:1:", "NaN", "invalid JSON"],
        ),
        (
            "string.json",
            r#"{"supply_pressure_mpa": "high"}"#,
            &["supply_pressure_mpa", "string"],
        ),
        (
            "unknown.json",
            r#"{"suply_pressure_mpa": 0.7}"#,
            &["suply_pressure_mpa", "supply_pressure_mpa"],
        ),
        (
            "below.json",
            r#"{"supply_pressure_mpa": 0.05}"#,
            &["supply_pressure_mpa", "0.05", "atmospheric"],
        ),
        (
            "mu.json",
            r#"{"flow_coefficient": 1.5}"#,
            &["mu.json: flow_coefficient = 1.5", "[0.001, 1]"],
        ),
        (
            "neg.json",
            r#"{"load_mass_kg": -5}"#,
            &["neg.json: load_mass_kg = -5", "[0.001, 10000] kg"],
        ),
        (
            "rod.json",
            r#"{"cylinders": {"bores": [{"bore_mm": 30, "rod_mm": 35}]}}"#,
            &["rod.json: cylinders.bores[0].rod_mm = 35"],
        ),
        (
            "stroke.json",
            r#"{"cylinders": {"strokes_mm": [100, 0]}}"#,
            &["stroke.json: cylinders.strokes_mm[1] = 0"],
        ),
        (
            "unit.json",
            r#"{"parameters": {"supply_pressure_mpa": {"value": 7, "unit": "bar"}}}"#,
            &["supply_pressure_mpa", "bar"],
        ),
        ("array.json", "[1, 2]", &["object"]),
    ];
    for (name, content, needles) in cases {
        let p = temp_file(name, content);
        for cmd in ["params", "tf --all", "linearize"] {
            let mut args: Vec<&str> = cmd.split(' ').collect();
            args.extend(["--params", p.to_str().unwrap()]);
            bad(&args, needles);
        }
    }
    bad(
        &["params", "--params", "/nonexistent/p.json"],
        &["/nonexistent/p.json"],
    );
}

#[test]
fn linearize_json_and_text() {
    let v = run_json(&["linearize"]);
    assert!(close(f(&v["supply_edge"]["k1"]), 2.5674e-2, 5e-5));
    assert!(close(f(&v["exhaust_edge"]["k3"]), 9.7856e-3, 5e-5));
    assert!(close(f(&v["supply_edge"]["phi"]), 0.166424, 5e-6));
    assert!(close(f(&v["exhaust_edge"]["phi"]), 0.370024, 5e-6));
    assert!(close(f(&v["critical_ratio"]), 0.528282, 1e-6));
    assert_eq!(v["supply_edge"]["regime"], "subsonic");
    assert_eq!(f(&v["supply_edge"]["k2"]), 0.0);
    let out = pumpgrind().arg("linearize").assert().success();
    let s = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(s.contains("K1 = ") && s.contains("subsonic") && s.contains("0.528282"));
    // A supply so high that the supply edge chokes.
    let p = temp_file("choke.json", r#"{"rodless_pressure_mpa": 0.3}"#);
    let v = run_json(&["linearize", "--params", p.to_str().unwrap()]);
    assert_eq!(v["supply_edge"]["regime"], "choked");
}

#[test]
fn force_setpoint() {
    let v = run_json(&[
        "force",
        "--depth-mm",
        "0.02",
        "--feed-m-min",
        "1.5",
        "--speed-m-min",
        "30",
        "--ratio",
        "2",
    ]);
    // 169 · 0.02^0.62 · 1.5^0.44 · 30^0.69 = 186.732 N (hand calculation in src/grinding.rs)
    assert!(close(f(&v["tangential_n"]), 186.732, 1e-5));
    assert!(close(f(&v["normal_n"]["min"]), 373.464, 1e-5));
    let v = run_json(&[
        "force",
        "--depth-mm",
        "0.02",
        "--feed-m-min",
        "1.5",
        "--speed-m-min",
        "30",
    ]);
    assert_eq!(f(&v["ratio"]["min"]), 1.5);
    assert_eq!(f(&v["ratio"]["max"]), 3.0);
    let out = pumpgrind()
        .args([
            "force",
            "--depth-mm",
            "0.02",
            "--feed-m-min",
            "1.5",
            "--speed-m-min",
            "30",
        ])
        .assert()
        .success();
    let s = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(
        s.contains("186.73 N") && s.contains("280.10") && s.contains("560.20"),
        "{s}"
    );
    bad(
        &[
            "force",
            "--depth-mm",
            "0.02",
            "--feed-m-min",
            "1.5",
            "--speed-m-min",
            "30",
            "--ratio",
            "4",
        ],
        &["ratio", "4", "[1.5, 3]"],
    );
    bad(
        &[
            "force",
            "--depth-mm",
            "-1",
            "--feed-m-min",
            "1.5",
            "--speed-m-min",
            "30",
        ],
        &["--depth-mm = -1", "[0.0001, 10] mm"],
    );
    bad(
        &[
            "force",
            "--depth-mm",
            "0.02",
            "--feed-m-min",
            "0",
            "--speed-m-min",
            "30",
        ],
        &["--feed-m-min = 0", "[0.001, 100] m/min"],
    );
}

#[test]
fn hurwitz_all_cylinders_json_contract() {
    let v = run_json(&["hurwitz"]);
    let cyl = v["cylinders"].as_array().unwrap();
    assert_eq!(cyl.len(), 16);
    // docs/paper.md: f_min = 0.98 / 2.50 / 6.11 / 10.02 N·s/m (paper variant), all 16 stable at f = 20.
    let want = [0.98, 2.50, 6.11, 10.02];
    for (i, c) in cyl.iter().enumerate() {
        for key in [
            "characteristic",
            "normalized",
            "scaling",
            "hurwitz_matrix",
            "minors",
            "stable",
            "marginal",
            "rhp_roots",
            "imag_roots",
            "routh",
            "routh_special",
            "steady_state",
            "bore_mm",
            "rod_mm",
            "stroke_mm",
            "f_min",
            "k_crit",
            "w_crit",
        ] {
            assert!(c.get(key).is_some(), "missing {key}");
        }
        assert_eq!(c["stable"], true, "{}", c["label"]);
        assert!((f(&c["f_min"]) - want[i / 4]).abs() < 0.006);
        assert_eq!(c["minors"].as_array().unwrap().len(), 3);
        assert_eq!(c["steady_state"]["type"], 1);
        assert_eq!(c["steady_state"]["kp"], "inf");
        assert_eq!(f(&c["steady_state"]["step"]), 0.0);
        assert_eq!(c["steady_state"]["parabola"], "inf");
        // K_crit = a1·a2/(a3·b0), w_crit = √(a1/a3) from the characteristic polynomial.
        let ch: Vec<f64> = c["characteristic"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect();
        assert!(close(
            f(&c["k_crit"]),
            ch[2] * ch[1] / (ch[0] * ch[3]),
            1e-12
        ));
        assert!(close(f(&c["w_crit"]), (ch[2] / ch[0]).sqrt(), 1e-12));
    }
}

#[test]
fn hurwitz_corrected_small_bores_are_unstable() {
    let v = run_json(&["hurwitz", "--variant", "corrected"]);
    for c in v["cylinders"].as_array().unwrap() {
        let unstable_expected = f(&c["bore_mm"]) <= 32.0;
        assert_eq!(c["stable"], !unstable_expected, "{}", c["label"]);
        if unstable_expected {
            assert_eq!(c["rhp_roots"], 2);
            assert!(c["steady_state"]["step"].is_null());
            assert!(
                c["steady_state"]["final_value_theorem"]
                    .as_str()
                    .unwrap()
                    .contains("does not apply")
            );
        }
    }
}

#[test]
fn hurwitz_damping_override_flips_the_verdict() {
    // f_min of D=50 is 2.5038 N·s/m: 2.4 is unstable, 2.6 stable.
    for (f_val, stable) in [(2.4, false), (2.6, true)] {
        let p = temp_file(
            &format!("damp{f_val}.json"),
            &format!(r#"{{"viscous_damping_n_s_per_m": {f_val}}}"#),
        );
        let v = run_json(&[
            "hurwitz",
            "--bore",
            "50",
            "--stroke",
            "80",
            "--params",
            p.to_str().unwrap(),
        ]);
        assert_eq!(v["cylinders"][0]["stable"], stable, "f = {f_val}");
    }
}

#[test]
fn hurwitz_polynomials_and_open_loops() {
    let v = run_json(&["hurwitz", "--poly", "1 2 8 12 20 16 16"]);
    assert_eq!(v["marginal"], true);
    assert_eq!(
        (v["rhp_roots"].as_u64(), v["imag_roots"].as_u64()),
        (Some(0), Some(4))
    );
    assert_eq!(v["routh_special"][0]["kind"], "zero_row");
    assert_eq!(
        v["routh_special"][0]["auxiliary"],
        serde_json::json!([2.0, 0.0, 12.0, 0.0, 16.0])
    );
    assert!(v["steady_state"].is_null());
    let v = run_json(&["hurwitz", "--poly", "1,2,2,4,11,10"]);
    assert_eq!(v["rhp_roots"], 2);
    assert_eq!(v["routh_special"][0]["kind"], "epsilon");
    let v = run_json(&["hurwitz", "--poly", "1 0 1"]);
    assert_eq!(v["marginal"], true);
    // Type 1 loop 4/(s(s+2)): e_ramp = 1/Kv = 0.5.
    let v = run_json(&["hurwitz", "--num", "4", "--den", "1 2 0"]);
    assert_eq!(v["stable"], true);
    assert!(close(f(&v["steady_state"]["ramp"]), 0.5, 1e-12));
    assert_eq!(v["steady_state"]["kp"], "inf");
    let out = pumpgrind()
        .args(["hurwitz", "--poly", "1 2 3 4"])
        .assert()
        .success();
    let s = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(s.contains("STABLE") && s.contains("Routh") && s.contains("Δ3"));
}

#[test]
fn hurwitz_bad_input() {
    bad(&["hurwitz", "--poly", ""], &["--poly", "empty"]);
    bad(&["hurwitz", "--poly", "0 1 2"], &["leading coefficient"]);
    bad(&["hurwitz", "--poly", "1 abc 2"], &["coefficient 2", "abc"]);
    bad(&["hurwitz", "--poly", "1 NaN"], &["coefficient 2", "NaN"]);
    bad(&["hurwitz", "--poly", "1 inf"], &["coefficient 2", "inf"]);
    bad(
        &["hurwitz", "--num", "1", "--den", "0 1"],
        &["--den", "leading"],
    );
    bad(
        &["hurwitz", "--bore", "50", "--rod", "55", "--stroke", "80"],
        &["--rod = 55"],
    );
    bad(&["hurwitz", "--amplitude", "NaN"], &["amplitude"]);
}

#[test]
fn bode_margins_and_contract() {
    // 2/(s+1)³: GM 12.0412 dB at √3, PM 67.5981° at 0.76642 rad/s.
    let v = run_json(&["bode", "--num", "2", "--den", "1 3 3 1"]);
    let m = &v["margins"];
    assert!((f(&m["gain_margin_db"]) - 12.0412).abs() < 1e-4);
    assert!((f(&m["phase_crossover"]) - 1.7321).abs() < 1e-4);
    assert!((f(&m["phase_margin"]) - 67.5981).abs() < 1e-4);
    assert!((f(&m["gain_crossover"]) - 0.76642).abs() < 1e-5);
    assert!(f(&m["delay_margin"]) > 0.0);
    let pts = v["frequency"].as_array().unwrap();
    assert!(pts.len() >= 400);
    for key in ["w", "magnitude_db", "phase_deg"] {
        assert!(pts[0][key].is_number());
    }
    // 1/(s³+2s²+3s+4): GM 2 at √3, no gain crossover.
    let v = run_json(&["bode", "--num", "1", "--den", "1 2 3 4"]);
    assert!((f(&v["margins"]["gain_margin_db"]) - 20.0 * 2f64.log10()).abs() < 1e-6);
    assert_eq!(v["margins"]["phase_margin"], "inf");
    assert!(v["margins"]["gain_crossover"].is_null());
    // A P-controlled cylinder: GM = K_crit/K (hurwitz), here 20.449/10.
    let v = run_json(&[
        "bode", "--bore", "80", "--stroke", "100", "--pid", "10,0,0,0",
    ]);
    assert!((f(&v["margins"]["gain_margin_db"]) - 20.0 * (20.449 / 10.0f64).log10()).abs() < 1e-3);
    let p = temp_file("bode.svg", "");
    pumpgrind()
        .args([
            "bode",
            "--num",
            "2",
            "--den",
            "1 3 3 1",
            "--plot",
            p.to_str().unwrap(),
        ])
        .assert()
        .success();
    let svg = std::fs::read_to_string(&p).unwrap();
    assert!(svg.contains("phase margin") || svg.contains("PM ="));
    bad(
        &["bode", "--num", "1", "--den", "1 1", "--pid", "1,2"],
        &["--pid", "four"],
    );
    bad(
        &["bode", "--num", "1", "--den", "1 1", "--pid", "1,0,0.1,0"],
        &["--pid TF = 0", "> 0"],
    );
    bad(
        &["bode", "--num", "1", "--den", "1 1", "--points", "1"],
        &["--points"],
    );
    bad(&["bode"], &["--bore", "--num"]);
}

#[test]
fn clap_errors_are_one_line_with_exit_2() {
    // Each of clap's multi-line errors, wrapped into one line (checked by `bad`).
    bad(&["step", "--bogus"], &["unexpected argument '--bogus'"]);
    bad(&["tune", "--strok", "100"], &["--strok", "tip", "--stroke"]);
    bad(
        &["force"],
        &["required", "--depth-mm", "--feed-m-min", "--speed-m-min"],
    );
    bad(&["tf", "--bore"], &["value is required", "--bore"]);
    bad(
        &["tf", "--bore", "--stroke", "100"],
        &["value is required", "--bore", "--stroke"],
    );
    bad(
        &["step", "--loop", "sideways"],
        &["sideways", "position, force"],
    );
    bad(
        &["tf", "--bore", "abc", "--stroke", "1"],
        &["abc", "--bore"],
    );
    bad(
        &["tf", "--all", "--bore", "80", "--stroke", "100"],
        &["--all", "--bore"],
    );
    bad(&["frobnicate"], &["frobnicate"]);
    bad(&[], &["subcommand is required", "params", "report"]);
    // Help and version still print normally, on stdout, exit 0.
    let out = pumpgrind().args(["tf", "--help"]).assert().success();
    let help = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(
        help.lines().count() > 5 && help.contains("Usage:"),
        "{help}"
    );
    let out = pumpgrind().arg("--version").assert().success();
    assert!(String::from_utf8_lossy(&out.get_output().stdout).starts_with("pumpgrind "));
}

#[test]
fn values_that_look_like_flags_reach_the_validator() {
    bad(
        &["step", "--num", "1", "--den", "1 1", "--amplitude", "-inf"],
        &["--amplitude = -inf", "finite"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--amplitude", "-nan"],
        &["--amplitude", "NaN"],
    );
    bad(
        &["bode", "--num", "1", "--den", "1 1", "--points", "-1"],
        &["--points", "-1", "whole number"],
    );
    bad(
        &["tf", "--bore", "-80", "--stroke", "100"],
        &["--bore = -80", "[1, 1000] mm"],
    );
    bad(
        &["tf", "--bore", "80", "--stroke", "-1e-3"],
        &["--stroke = -0.001"],
    );
    bad(
        &[
            "force",
            "--depth-mm",
            "-0.02",
            "--feed-m-min",
            "1.5",
            "--speed-m-min",
            "30",
        ],
        &["--depth-mm = -0.02"],
    );
    bad(
        &[
            "force",
            "--depth-mm",
            "0.02",
            "--feed-m-min",
            "1.5",
            "--speed-m-min",
            "30",
            "--ratio",
            "-2",
        ],
        &["--ratio = -2", "[1.5, 3]"],
    );
    bad(
        &[
            "tune",
            "--phase-margin",
            "-5",
            "--bore",
            "80",
            "--stroke",
            "100",
        ],
        &["--phase-margin", "-5"],
    );
    // A negative gain is a valid (if unstable) controller for bode: it is parsed, not refused
    // by the parser.
    let out = pumpgrind()
        .args(["bode", "--num", "1", "--den", "1 1", "--pid", "-1,0,0,0"])
        .assert();
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(!stderr.contains("unexpected argument"), "{stderr}");
}

#[test]
fn cylinder_dimensions_out_of_range_are_named() {
    for (args, needles) in [
        (
            vec!["tf", "--bore", "1e308", "--rod", "1", "--stroke", "1"],
            vec!["--bore = 1e308", "out of range", "[1, 1000] mm"],
        ),
        (
            vec!["tf", "--bore", "40", "--rod", "10", "--stroke", "1e300"],
            vec!["--stroke = 1e300", "[1, 10000] mm"],
        ),
        (
            vec!["tf", "--bore", "80", "--rod", "1e-10", "--stroke", "100"],
            vec!["--rod = 1e-10", "[0.1, 79.5989] mm"],
        ),
        (
            vec!["hurwitz", "--bore", "0.5", "--rod", "0.2", "--stroke", "10"],
            vec!["--bore = 0.5", "[1, 1000] mm"],
        ),
        (
            vec!["step", "--bore", "1e-300", "--rod", "1", "--stroke", "10"],
            vec!["--bore = 1e-300"],
        ),
    ] {
        bad(&args, &needles);
        let out = pumpgrind().args(&args).assert().code(2);
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(!stderr.contains("coefficient"), "{stderr}");
        assert!(stderr.len() < 300, "{stderr}");
    }
}

#[test]
fn force_overflow_is_refused_not_printed() {
    for big in ["1e308", "1e200", "1e30"] {
        bad(
            &[
                "force",
                "--depth-mm",
                big,
                "--feed-m-min",
                big,
                "--speed-m-min",
                big,
            ],
            &["--depth-mm", big, "out of range"],
        );
        bad(
            &[
                "force",
                "--depth-mm",
                "0.02",
                "--feed-m-min",
                big,
                "--speed-m-min",
                "30",
            ],
            &["--feed-m-min", big, "[0.001, 100] m/min"],
        );
        bad(
            &[
                "force",
                "--depth-mm",
                "0.02",
                "--feed-m-min",
                "1.5",
                "--speed-m-min",
                big,
                "--json",
            ],
            &["--speed-m-min", big, "[0.01, 10000] m/min"],
        );
    }
    // At the top of every range the force is finite: 169·10^0.62·100^0.44·10000^0.69.
    let v = run_json(&[
        "force",
        "--depth-mm",
        "10",
        "--feed-m-min",
        "100",
        "--speed-m-min",
        "10000",
        "--ratio",
        "3",
    ]);
    let by_hand = 169.0 * 10f64.powf(0.62) * 100f64.powf(0.44) * 10000f64.powf(0.69);
    assert!(close(f(&v["tangential_n"]), by_hand, 1e-12));
    assert!(close(f(&v["normal_n"]["max"]), 3.0 * by_hand, 1e-12));
}

#[test]
fn numbers_are_echoed_readably() {
    // A tiny rod inside the range prints as itself, not "d = 0 mm".
    let out = pumpgrind()
        .args(["tf", "--bore", "40", "--rod", "0.125", "--stroke", "50"])
        .assert()
        .success();
    let s = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(s.contains("d = 0.125 mm"), "{s}");
    let v = run_json(&["tf", "--bore", "40", "--rod", "0.1", "--stroke", "50"]);
    assert_eq!(f(&v["cylinder"]["rod_mm"]), 0.1);
    // No output or error line carries a run of 20+ digits.
    let long = |t: &str| {
        let mut run = 0;
        t.chars().any(|c| {
            run = if c.is_ascii_digit() { run + 1 } else { 0 };
            run > 20
        })
    };
    for args in [
        vec![
            "force",
            "--depth-mm",
            "1e308",
            "--feed-m-min",
            "1",
            "--speed-m-min",
            "1",
        ],
        vec!["tf", "--bore", "1e300", "--stroke", "1"],
        vec![
            "tune",
            "--step-amplitude",
            "1e308",
            "--bore",
            "80",
            "--stroke",
            "100",
        ],
        vec!["step", "--num", "1", "--den", "1 1", "--amplitude", "1e300"],
    ] {
        let out = pumpgrind().args(&args).output().unwrap();
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!long(&all), "{args:?}: {all}");
    }
}

#[test]
fn table2_label_only_for_table2_cylinders() {
    let text = |args: &[&str]| {
        let out = pumpgrind().args(args).assert().success();
        String::from_utf8_lossy(&out.get_output().stdout).to_string()
    };
    let s = text(&["tf", "--bore", "80", "--stroke", "100"]);
    assert!(s.contains("a Table 2 cylinder"), "{s}");
    for args in [
        &["tf", "--bore", "40", "--rod", "16", "--stroke", "50"][..],
        &["tf", "--bore", "80", "--rod", "20", "--stroke", "100"][..],
        &["tf", "--bore", "80", "--stroke", "60"][..],
    ] {
        let s = text(args);
        assert!(
            !s.contains("Table 2") && s.contains("outside the cylinder table"),
            "{args:?}\n{s}"
        );
    }
    let p = temp_file(
        "own_table.json",
        r#"{"cylinders": {"bores": [{"bore_mm": 40, "rod_mm": 16}]}}"#,
    );
    let s = text(&["tf", "--all", "--params", p.to_str().unwrap()]);
    assert!(
        s.starts_with("Cylinders of ") && !s.starts_with("Table 2"),
        "{s}"
    );
}

#[test]
fn params_file_messages_name_the_file_and_the_users_words() {
    // Every error starts with the file name (checked by `bad_file`).
    let cmd = &["params"][..];
    bad_file(
        cmd,
        "syntax.json",
        b"{\"load_mass_kg\": 5,}",
        &["syntax.json:1:", "invalid JSON"],
    );
    bad_file(cmd, "empty.json", b"", &["empty.json", "invalid JSON"]);
    bad_file(
        cmd,
        "hex.json",
        b"{\"load_mass_kg\": 0x10}",
        &["invalid JSON"],
    );
    bad_file(cmd, "nonutf8.json", &[0x7b, 0xff, 0x7d], &["UTF-8"]);
    bad_file(
        cmd,
        "dup.json",
        br#"{"load_mass_kg": 5, "load_mass_kg": 6}"#,
        &["load_mass_kg", "twice"],
    );
    bad_file(
        cmd,
        "range.json",
        br#"{"load_mass_kg": 1e308}"#,
        &["load_mass_kg = 1e308", "[0.001, 10000] kg"],
    );
    bad_file(
        cmd,
        "rel.json",
        br#"{"supply_pressure_mpa": 0.05}"#,
        &["supply_pressure_mpa = 0.05", "atmospheric"],
    );
    bad_file(
        cmd,
        "unknown.json",
        br#"{"bore": 80}"#,
        &["unknown parameter", "bore"],
    );
    bad_file(
        cmd,
        "quoted.json",
        br#"{"load_mass_kg": "5"}"#,
        &["load_mass_kg", "without quotes"],
    );
    bad_file(
        cmd,
        "huge.json",
        br#"{"load_mass_kg": 1e999}"#,
        &["64-bit float"],
    );
    bad_file(
        cmd,
        "unit.json",
        br#"{"temperature_k": {"value": 20, "unit": "degC"}}"#,
        &["temperature_k", "degC", "\"K\""],
    );
    bad_file(
        cmd,
        "bores.json",
        br#"{"cylinders": {"bores": [{"bore_mm": 1e308, "rod_mm": 20}]}}"#,
        &["cylinders.bores[0].bore_mm = 1e308", "[1, 1000] mm"],
    );
    // NaN / Infinity are mentioned only when the file has them.
    bad_file(
        cmd,
        "inf.json",
        br#"{"load_mass_kg": Infinity}"#,
        &["NaN or Infinity"],
    );
    for (name, content) in [("trailing.json", &b"{\"a\": 1,}"[..]), ("brace.json", b"{")] {
        let p = temp_file(name, std::str::from_utf8(content).unwrap());
        let out = pumpgrind()
            .args(["params", "--params", p.to_str().unwrap()])
            .assert()
            .code(2);
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(
            !stderr.contains("NaN") && !stderr.contains("Infinity"),
            "{stderr}"
        );
    }
}

#[test]
fn params_file_bom_and_units_by_meaning_are_accepted() {
    let p = temp_file(
        "bom.json",
        "\u{feff}{\"parameters\": {\"supply_pressure_mpa\": {\"value\": 0.8, \"unit\": \"MPa\"}, \"gas_constant_j_per_kg_k\": {\"value\": 287.1, \"unit\": \"J/(kg*K)\"}, \"viscous_damping_n_s_per_m\": {\"value\": 30, \"unit\": \"N s/m\"}}}",
    );
    let v = run_json(&["params", "--params", p.to_str().unwrap()]);
    assert_eq!(f(&v["parameters"]["supply_pressure_mpa"]["value"]), 0.8);
    assert_eq!(
        f(&v["parameters"]["viscous_damping_n_s_per_m"]["value"]),
        30.0
    );
}

#[test]
fn duplicate_cylinders_in_a_params_file_are_computed_once() {
    let p = temp_file(
        "dups.json",
        r#"{"cylinders": {"bores": [{"bore_mm": 80, "rod_mm": 25}, {"bore_mm": 80, "rod_mm": 25}, {"bore_mm": 50, "rod_mm": 20}], "strokes_mm": [100, 100, 50]}}"#,
    );
    let v = run_json(&["tf", "--all", "--params", p.to_str().unwrap()]);
    let cyl = v["cylinders"].as_array().unwrap();
    assert_eq!(cyl.len(), 4, "2 unique bores × 2 unique strokes");
    let v = run_json(&["params", "--params", p.to_str().unwrap()]);
    assert_eq!(v["cylinders"]["bores"].as_array().unwrap().len(), 2);
    assert_eq!(
        v["cylinders"]["strokes_mm"],
        serde_json::json!([100.0, 50.0])
    );
}

#[test]
fn core_errors_name_the_users_flags() {
    // Not "parameter `disturbance.amplitude`" nor "parameter `step`": the flag the user typed.
    bad(&["disturb", "--amplitude", "-inf"], &["--amplitude = -inf"]);
    bad(&["disturb", "--width", "0%"], &["--width = 0"]);
    bad(&["disturb", "--t-final", "1e9s"], &["--t-final"]);
    bad(
        &["step", "--num", "1", "--den", "1 1", "--amplitude", "0"],
        &["--amplitude = 0"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--settle-band=0.9"],
        &["--settle-band = 0.9", "[1e-12, 0.5)"],
    );
    bad(
        &["bode", "--num", "1", "--den", "1 1", "--pid", "1,0,1,-1"],
        &["--pid TF"],
    );
    for args in [
        &["disturb", "--amplitude", "-inf"][..],
        &["disturb", "--t-final", "1e9s"][..],
        &["step", "--num", "1", "--den", "1 1", "--amplitude", "0"][..],
    ] {
        let out = pumpgrind().args(args).assert().code(2);
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(!stderr.contains("parameter `"), "{stderr}");
    }
}

/// `disturb --period 1e-300s` looped forever: a pulse train too dense to simulate (or with
/// pulses shorter than the rounding of their start) is refused at once, naming the flag.
#[test]
fn disturb_pulse_trains_that_cannot_be_simulated_are_refused() {
    bad(
        &["disturb", "--period", "1e-300s"],
        &["--period", "1e-300", "pulses"],
    );
    // 200 s − 100 s at 5e-5 s per period is 2e6 + 1 pulses: over the bound of 1e6.
    bad(
        &["disturb", "--period", "5e-5s"],
        &["--period", "at most 1e6 pulses"],
    );
    // 1e-3 s period, 1e-12 width: a pulse of 1e-15 s at t ≈ 200 s is below its rounding.
    bad(
        &["disturb", "--period", "1e-3s", "--width", "1e-12"],
        &["--width", "rounding"],
    );
}

/// A horizon shorter than the loop's own settling time left no window to average the error
/// over: the average was printed as "inf %" and the peak as "0.000 %" (no sample), both
/// untrue. A pulse or a reference that drives the relative error past the f64 range printed
/// 1e300-sized percentages or inf. Both are refused, naming what to change.
#[test]
fn disturb_without_an_error_window_or_beyond_f64_is_refused() {
    // The paper's PID loop on D = 80/L = 100 (Eq. 27) settles at ≈ 1.04 s without
    // disturbance; through the contact, with the gains referred to K_s, at ≈ 2.85 s.
    bad(
        &[
            "disturb",
            "--t-final",
            "1s",
            "--delay",
            "0.5s",
            "--contact",
            "none",
        ],
        &["--t-final = 1 s", "settling time, 1.04"],
    );
    bad(
        &["disturb", "--t-final", "1s", "--delay", "0.5s"],
        &["--t-final = 1 s", "settling time, 2.84"],
    );
    bad(
        &["disturb", "--amplitude", "1e308"],
        &["f64 range", "amplitude 1e308"],
    );
    bad(
        &["disturb", "--reference", "1e-307"],
        &["f64 range", "reference 1e-307"],
    );
}

/// `pumpgrind params | head -0` panicked (exit 101) on the closed pipe: a reader that went
/// away is not an error.
#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_pumpgrind"))
        .args(["tf", "--all"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read end before the child writes.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
}

/// `hurwitz` with a reversed valve gain (b0 < 0: P10 = 0.699 MPa leaves 1 kPa across the
/// supply edge, so the K3 term outweighs the K1 term in the paper's b0) printed
/// `f_min = … = inf` beside formula lines that contradicted the verdict. Now the text says the
/// gain is reversed, prints no f_min/K_crit formula, and agrees with the JSON; the normal
/// cylinder's formula lines match hand values from the reference plant.
#[test]
fn hurwitz_formula_lines_agree_with_the_verdict_for_a_reversed_valve_gain() {
    let text = |args: &[&str]| {
        let out = pumpgrind().args(args).assert().success();
        String::from_utf8_lossy(&out.get_output().stdout).to_string()
    };
    let p = temp_file("reversed.json", r#"{"rodless_pressure_mpa": 0.699}"#);
    let args = [
        "hurwitz",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--params",
        p.to_str().unwrap(),
    ];
    let s = text(&args);
    assert!(s.contains("valve gain is reversed"), "{s}");
    assert!(s.contains("UNSTABLE"), "{s}");
    assert!(!s.contains("f_min  ="), "no f_min formula for b0 < 0:\n{s}");
    assert!(!s.contains("= inf"), "{s}");
    let v = run_json(&args);
    let c = &v["cylinders"][0];
    assert_eq!(c["verdict"], "unstable");
    assert_eq!(c["rhp_roots"], 1);
    assert_eq!(c["f_min"], "inf", "no damping stabilises a reversed gain");
    // The normal cylinder: f_min = M·b0/(K_p·V1·V2) and K_crit = a1·a2/(a3·b0) with the
    // reference plant (paper variant, D = 80, L = 100): M = 5 kg, b0 = 2.1341e-3,
    // K_p = 1.9141e5 N/m, V1 = 2.5133e-4, V2 = 2.2678e-4 m³ → 0.978 N·s/m;
    // a1 = 1.0910e-2, a2 = 1.1399e-6, a3 = 2.8498e-7 → K_crit = 20.45.
    let v = run_json(&["hurwitz", "--bore", "80", "--stroke", "100"]);
    let c = &v["cylinders"][0];
    let f_min = 5.0 * 2.1341e-3 / (1.9141e5 * 2.5133e-4 * 2.2678e-4);
    let k_crit = 1.0910e-2 * 1.1399e-6 / (2.8498e-7 * 2.1341e-3);
    assert!(
        close(f(&c["f_min"]), f_min, 2e-4),
        "{} vs {f_min}",
        c["f_min"]
    );
    assert!(
        close(f(&c["k_crit"]), k_crit, 2e-4),
        "{} vs {k_crit}",
        c["k_crit"]
    );
    assert_eq!(c["verdict"], "stable");
    let s = text(&["hurwitz", "--bore", "80", "--stroke", "100"]);
    assert!(s.contains("> f_min: stable by the closed form"), "{s}");
}

/// Regressions of a CLI probe: refusals that named an internal key (`delay`, `ki`, "the
/// polynomial"), no flag at all, or no accepted range. Each names the user's flag, its value
/// and what is accepted, in one line, exit 2.
#[test]
fn probe_refusals_name_the_flag_and_the_range() {
    // Degrees of --num/--den: the numerator's must not exceed the denominator's.
    bad(
        &["step", "--num", "1 0 0", "--den", "1 1"],
        &[
            "--num \"1 0 0\"",
            "degree 2",
            "--den \"1 1\"",
            "degree 1",
            "<=",
        ],
    );
    // den + num = 0: the closed loop has no characteristic polynomial.
    for cmd in ["hurwitz", "bode"] {
        bad(
            &[cmd, "--num", "-1", "--den", "1"],
            &["--num \"-1\"", "--den \"1\"", "--den + --num is zero"],
        );
    }
    // Not a number: the flag's range and units.
    for v in ["1,5", "0x10", "80mm"] {
        bad(
            &["step", "--bore", v, "--stroke", "100"],
            &["--bore", v, "not a number", "[1, 1000] mm"],
        );
    }
    bad(
        &["tune", "--gain-margin", "1,5"],
        &["--gain-margin", "1,5", "[0, 100] dB"],
    );
    bad(
        &["tune", "--overshoot", "1,5"],
        &["--overshoot", "1,5", "[0, 100) %"],
    );
    bad(
        &[
            "step",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--settle-band",
            "x",
        ],
        &["--settle-band", "\"x\"", "[1e-10, 50) %"],
    );
    bad(
        &["disturb", "--width", "5pc"],
        &["--width", "5pc", "(0, 100) %"],
    );
    bad(
        &["disturb", "--t-final", "1,5"],
        &["--t-final", "1,5", "a finite time > 0"],
    );
    // --t-final: after --delay and at most 1e4 s, named as the user's flag.
    for v in ["1e-300", "1e300", "20000"] {
        bad(
            &["disturb", "--t-final", v],
            &["--t-final = ", v, "(--delay = 100s, 10000 s]"],
        );
    }
    // A path value that starts with '-' reaches the validator (clap took it for a flag).
    bad(
        &["bode", "--bore", "80", "--stroke", "100", "--plot", "-.pdf"],
        &["--plot -.pdf", ".svg or .png"],
    );
    // A settling target no controller can be represented for names --target-settle.
    bad(
        &[
            "tune",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--target-settle",
            "5e-324",
        ],
        &["--target-settle = 5e-324"],
    );
}

/// Regression: `tune --gain-margin 1e300` was accepted and printed a 300-digit "GM ≥ 1000…";
/// the margins have ranges (GM [0, 100] dB, PM [0, 90]°, overshoot [0, 100) %), and a tiny
/// overshoot target is printed readably on stdout and stderr.
#[test]
fn tune_targets_have_ranges_and_readable_numbers() {
    bad(
        &["tune", "--gain-margin", "1e300"],
        &["--gain-margin = 1e300", "[0, 100] dB"],
    );
    bad(
        &["tune", "--gain-margin", "101dB"],
        &["--gain-margin = 101dB", "[0, 100] dB"],
    );
    bad(
        &["tune", "--phase-margin", "91"],
        &["--phase-margin = 91", "[0, 90] degrees"],
    );
    bad(
        &["tune", "--overshoot", "100%"],
        &["--overshoot = 100%", "[0, 100) %"],
    );
    // A bare 2 is the fraction 2 (200 %): said so, since "2" alone reads as inside the range.
    bad(
        &["tune", "--overshoot", "2"],
        &[
            "--overshoot = 2 (a bare number is a fraction: 200 %",
            "[0, 100) %",
        ],
    );
    let o = pumpgrind()
        .args([
            "tune",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--overshoot",
            "1e-300",
        ])
        .output()
        .unwrap();
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        // 1e-300 as a fraction is 1e-298 %, read rounded (not 1.0000000000000001e-298).
        out.contains("overshoot ≤ 1e-298%") && out.contains("overshoot ≤ 1e-298 %, PM"),
        "{out}"
    );
    // No number longer than a shortest round-trip float (17 significant digits).
    for text in [&out, &err] {
        let longest = text
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest <= 17, "a {longest}-digit run: {text}");
    }
}

/// Input files must be regular: `--params FIFO` blocked until a writer came (forever), and
/// `--params /dev/zero` read without end (2.5 GB in 5 s). Both are refused at once, in one
/// line naming the file and what it is (the 20-s timeout only keeps a regression from hanging
/// the suite; a refusal takes milliseconds).
#[test]
fn input_files_that_are_not_regular_are_refused_at_once() {
    let d = scratch_dir();
    let fifo = d.join("in.fifo");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    let mut cases: Vec<(Vec<String>, &str)> = Vec::new();
    let f = fifo.display().to_string();
    if made.is_ok_and(|s| s.success()) {
        cases.push((
            vec!["params".into(), "--params".into(), f.clone()],
            "(a FIFO)",
        ));
        cases.push((
            vec![
                "size".into(),
                "--force".into(),
                "300".into(),
                "--catalogue".into(),
                f,
            ],
            "(a FIFO)",
        ));
    } else {
        println!("skipped the FIFO cases: mkfifo is not available");
    }
    if std::path::Path::new("/dev/zero").exists() {
        for args in [
            vec!["params", "--params", "/dev/zero"],
            vec!["size", "--force", "300", "--catalogue", "/dev/zero"],
        ] {
            cases.push((
                args.into_iter().map(String::from).collect(),
                "(a character device)",
            ));
        }
    }
    assert!(!cases.is_empty());
    for (args, kind) in cases {
        let out = pumpgrind()
            .args(&args)
            .timeout(std::time::Duration::from_secs(20))
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(kind) && err.contains(args.last().unwrap().as_str()),
            "{args:?}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Small grinding forces read in significant digits, as the JSON has them: f_r = 1e-4 mm,
/// f_av = 1e-3 m/min, v_w = 1e-2 m/min give F_t = 169·1e-4^0.62·1e-3^0.44·1e-2^0.69 =
/// 169·10^(−2.48 − 1.32 − 1.38) = 169·10^−5.18 = 1.1166e-3 N, and F_n = 1.5·F_t … 3·F_t; the
/// text printed 0.00 N for all three.
#[test]
fn small_grinding_forces_are_not_printed_as_zero() {
    let by_hand = 169.0 * 10f64.powf(-5.18);
    assert!((by_hand - 1.1166e-3).abs() < 1e-7);
    let args = [
        "force",
        "--depth-mm",
        "1e-4",
        "--feed-m-min",
        "0.001",
        "--speed-m-min",
        "0.01",
    ];
    let out = pumpgrind().args(args).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(text.contains("= 1.1166e-3 N"), "{text}");
    assert!(text.contains("1.6749e-3 – 3.3497e-3 N"), "{text}");
    assert!(!text.contains("0.00 N"), "{text}");
    let v = run_json(&args);
    let ft = v["tangential_n"].as_f64().unwrap();
    assert!((ft / by_hand - 1.0).abs() < 1e-12, "{ft}");
}

/// disturb's horizon and delay messages offer only what would be accepted: for the first
/// pulse (at `--delay` = 100 s) "a horizon of at most 100 s (before it)" was offered and then
/// refused, since the horizon must end after the first pulse starts; the default horizon was
/// named as if typed; `--delay 0s` is accepted, so the bound is ≥ 0, not > 0.
#[test]
fn disturb_messages_offer_only_accepted_values() {
    let err = |args: &[&str]| {
        let out = pumpgrind().args(args).assert().code(2);
        let e = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert_eq!(e.lines().count(), 1, "{e}");
        e
    };
    let e = err(&["disturb", "--t-final", "100.5s"]);
    assert!(e.contains("at least 120 s (its whole period)"), "{e}");
    assert!(!e.contains("before it"), "{e}");
    // The second pulse (at 120 s): ending before it is a real alternative.
    let e = err(&["disturb", "--t-final", "120.5s"]);
    assert!(
        e.contains("at least 140 s (its whole period) or at most 120 s (before it)"),
        "{e}"
    );
    pumpgrind()
        .args(["disturb", "--t-final", "120s"])
        .assert()
        .success();
    let e = err(&["disturb", "--delay", "200s"]);
    assert!(
        e.starts_with("error: the default --t-final = 200 s:"),
        "{e}"
    );
    let e = err(&["disturb", "--delay", "-1s"]);
    assert!(
        e.contains("--delay = \"-1s\": must be a finite time ≥ 0"),
        "{e}"
    );
    pumpgrind()
        .args(["disturb", "--delay", "0s", "--t-final", "30s"])
        .assert()
        .success();
}

/// Values are echoed as typed and tables say what they cannot show: `--points 1e308` was
/// echoed as 1000000000000000 (a saturated cast), `--samples 1` gave no upper bound,
/// `--target-settle 1e-10s` read 0.0000000001, `--pid -0,…` printed "Kp = -0.0000e0", and a
/// zero controller's bode printed an empty table without saying why.
#[test]
fn values_echo_as_typed_and_empty_tables_say_why() {
    bad(&["valve", "--points", "1e308"], &["'1e308'", "[2, 100001]"]);
    bad(&["bode", "--points", "1e308"], &["'1e308'", "[2, 100000]"]);
    bad(&["step", "--samples", "1"], &["--samples = 1", "[2, 2e7]"]);
    bad(
        &["tune", "--target-settle", "1e-10s"],
        &["--target-settle = 1e-10:", "[1e-9, 1e9] s"],
    );
    let out = pumpgrind()
        .args([
            "bode", "--bore", "80", "--stroke", "100", "--pid", "-0,0,0,0",
        ])
        .assert();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    assert!(
        text.contains("Kp = 0.0000e0") && !text.contains("-0.0"),
        "{text}"
    );
    assert!(
        text.contains("no frequency response to tabulate: L(s) ≡ 0"),
        "{text}"
    );
    assert!(!text.contains("ω (rad/s)"), "{text}");
}
