//! `pumpgrind size` (issue 12, item 1): the Eq. 1 example of the issue by hand, the air use of
//! one cylinder by hand, the tuned loop against `tune --loop force --load`, the CSV against
//! the JSON, determinism, and bad input.

use assert_cmd::Command;
use serde_json::Value;
use std::f64::consts::PI;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

/// stdout and exit code of a run that completed (0, or 1 when no cylinder passes).
fn completed(args: &[&str]) -> (String, i32) {
    let out = pumpgrind().args(args).output().expect("runs");
    let code = out.status.code().expect("exited");
    assert!(
        code == 0 || code == 1,
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    (String::from_utf8(out.stdout).expect("UTF-8"), code)
}

fn json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    let (out, code) = completed(&a);
    assert_eq!(code, 0, "{args:?}");
    serde_json::from_str(&out).expect("stdout is JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn row(v: &Value, d: f64, l: f64) -> &Value {
    v["cylinders"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| f(&r["bore_mm"]) == d && f(&r["stroke_mm"]) == l)
        .unwrap_or_else(|| panic!("no D = {d}, L = {l}"))
}

/// Exit 2, one line on stderr naming every needle, nothing on stdout.
fn bad(args: &[&str], needles: &[&str]) {
    let out = pumpgrind().args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert_eq!(err.lines().count(), 1, "{err:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    assert!(out.get_output().stdout.is_empty());
}

const EQ1: [&str; 9] = [
    "size",
    "--depth-mm",
    "0.02",
    "--feed-m-min",
    "1.5",
    "--speed-m-min",
    "30",
    "--ratio",
    "2",
];

/// The issue's example. By hand: F_t = 169·0.02^0.62·1.5^0.44·30^0.69
/// = 169·0.088188·1.195514·10.45199 = 186.73 N; F_n = 2·F_t = 373.46 N. The default supply is
/// Ps = 0.7 MPa absolute (Pa = 0.1 MPa), so Ps − Pa = 0.6 MPa and F_th = 0.6e6·π·D²/4:
/// D = 25: 0.6e6·4.908739e-4 = 294.52 N < F (too small);
/// D = 32: 0.6e6·8.042477e-4 = 482.55 N, η = 373.46/482.55 = 0.774 > 0.5 (fails);
/// D = 50: 0.6e6·1.963495e-3 = 1178.10 N, η = 0.317 (passes);
/// D = 80: 0.6e6·5.026548e-3 = 3015.93 N, η = 0.124 (passes, but more air than D = 50).
/// The recommendation: D = 50 at the shortest stroke, 25 mm (the least air).
#[test]
fn the_eq1_example_recommends_d50() {
    let v = json(&EQ1);
    let ft = 169.0 * 0.02_f64.powf(0.62) * 1.5_f64.powf(0.44) * 30_f64.powf(0.69);
    assert!((ft - 186.73).abs() < 0.01, "{ft}");
    let force = f(&v["required_force_n"]);
    assert!((force - 2.0 * ft).abs() < 1e-9 && (force - 373.46).abs() < 0.01);
    assert_eq!(f(&v["supply_pressure_mpa"]), 0.7, "the issue's 0.7 MPa");
    assert_eq!(f(&v["load_factor_limit"]), 0.5);
    assert_eq!(v["cylinders"].as_array().unwrap().len(), 16);
    for (d, th, eta, ok, why) in [
        (25.0, 294.52, 1.268, false, "too small"),
        (
            32.0,
            482.55,
            0.774,
            false,
            "load factor 0.774 above the limit 0.5",
        ),
        (50.0, 1178.10, 0.317, true, ""),
        (80.0, 3015.93, 0.124, true, "passes, but uses"),
    ] {
        for l in [100.0, 80.0, 50.0, 25.0] {
            let r = row(&v, d, l);
            let by_hand = 0.6e6 * PI * (d / 1e3).powi(2) / 4.0;
            assert!((f(&r["theoretical_force_n"]) - by_hand).abs() < 1e-9);
            assert!((by_hand - th).abs() < 0.01, "{d}: {by_hand}");
            assert!((f(&r["load_factor"]) - force / by_hand).abs() < 1e-12);
            assert!((f(&r["load_factor"]) - eta).abs() < 1e-3, "{d}");
            assert_eq!(r["ok"], ok, "{d}/{l}");
            assert!(r["reason"].as_str().unwrap().contains(why), "{r}");
        }
    }
    // D = 25 cannot hold the force: no operating point, no loop, no air.
    for key in ["p1_mpa", "p2_mpa", "settling_time_s", "air_nl_per_cycle"] {
        assert!(row(&v, 25.0, 100.0)[key].is_null(), "{key}");
    }
    let rec = &v["recommended"];
    assert_eq!((f(&rec["bore_mm"]), f(&rec["stroke_mm"])), (50.0, 25.0));
    assert_eq!(rec, row(&v, 50.0, 25.0));
    assert!(rec["reason"].as_str().unwrap().starts_with("recommended"));
    let ts = f(&rec["settling_time_s"]);
    assert!(
        (1.8..=2.0).contains(&ts),
        "within the 2 s target's window: {ts}"
    );
    // The text says the same, and why each other cylinder fails.
    let (text, code) = completed(&EQ1);
    assert_eq!(code, 0);
    assert!(
        text.contains("Recommended: D = 50 mm, d = 20 mm, L = 25 mm"),
        "{text}"
    );
    assert!(text.contains("D = 25 mm, L = 100 mm: too small"), "{text}");
    assert!(
        text.contains("D = 32 mm, L = 25 mm: load factor 0.774"),
        "{text}"
    );
}

/// The air of D = 50/d = 20/L = 25 at F = 373.4643 N, by hand (dead length l0 = 3 mm):
/// A1 = π·0.05²/4 = 1.963495e-3 m², A2 = π·(0.05² − 0.02²)/4 = 1.649336e-3 m²;
/// Δp = (0.6e6·A1 − F)/(A1 + A2) = (1178.097 − 373.464)/3.612832e-3 = 222 716 Pa,
/// P1 = 0.7 MPa − Δp = 0.477284 MPa, P2 = 0.1 MPa + Δp = 0.322716 MPa;
/// V_N = [(P1 − Pa)·A1 + (P2 − Pa)·A2]·(L + l0)/100 kPa
///     = (377 284·1.963495e-3 + 222 716·1.649336e-3)·0.028/1e5 = 1108.13·0.028/1e5
///     = 3.1028e-4 m³ = 0.31028 NL per double stroke; at 6 double strokes/min, 1.8617 NL/min.
#[test]
fn air_use_by_hand() {
    let v = json(&[
        "size",
        "--force",
        "373.4643N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--cycles-per-min",
        "6",
    ]);
    let r = &v["cylinders"][0];
    assert_eq!(f(&r["rod_mm"]), 20.0);
    let (a1, a2) = (
        PI * 0.05 * 0.05 / 4.0,
        PI * (0.05 * 0.05 - 0.02 * 0.02) / 4.0,
    );
    let dp = (0.6e6 * a1 - 373.4643) / (a1 + a2);
    assert!((dp - 222_716.0).abs() < 1.0, "{dp}");
    assert!((f(&r["p1_mpa"]) - (0.7 - dp / 1e6)).abs() < 1e-12);
    assert!((f(&r["p2_mpa"]) - (0.1 + dp / 1e6)).abs() < 1e-12);
    let air = f(&r["air_nl_per_cycle"]);
    let by_hand = ((0.6e6 - dp) * a1 + dp * a2) * (0.025 + 0.003) / 1e5 * 1e3;
    assert!((air - by_hand).abs() < 1e-12, "{air} vs {by_hand}");
    assert!((air - 0.31028).abs() < 1e-4, "{air}");
    assert!((f(&r["air_nl_per_min"]) - 6.0 * air).abs() < 1e-12);
    assert!((f(&r["air_nl_per_min"]) - 1.8617).abs() < 1e-3);
    // A longer dead length, from a params file, adds A·Δl of the same pressures.
    let dir = std::env::temp_dir().join(format!("pumpgrind-size-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("dead.json");
    std::fs::write(&file, r#"{"dead_length_mm": 5}"#).unwrap();
    let w = json(&[
        "size",
        "--force",
        "373.4643N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--params",
        file.to_str().unwrap(),
    ]);
    let more = f(&w["cylinders"][0]["air_nl_per_cycle"]);
    assert!((more - by_hand * 30.0 / 28.0).abs() < 1e-12, "{more}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The loop figures are those of `tune --loop force --load F` on the same cylinder: the same
/// tuner on the same plant (force loop through the contact, paper variant, PI, 2 s).
#[test]
fn the_tuned_loop_is_tunes() {
    // η = 373/482.55 = 0.773: fails the default 0.5, so the limit is raised to 1 here.
    let v = json(&[
        "size",
        "--force",
        "373N",
        "--bore",
        "32",
        "--stroke",
        "50",
        "--load-factor",
        "1",
    ]);
    let t = json(&[
        "tune", "--loop", "force", "--load", "373N", "--bore", "32", "--stroke", "50",
    ]);
    let (r, t) = (&v["cylinders"][0], &t["results"][0]);
    assert_eq!(r["settling_time_s"], t["step_info"]["settling_time"]);
    assert_eq!(r["overshoot_pct"], t["step_info"]["overshoot"]);
    assert_eq!(r["gain_margin_db"], t["margins"]["gain_margin_db"]);
    assert_eq!(r["phase_margin_deg"], t["margins"]["phase_margin"]);
    // --variant reaches the plant: the corrected variant tunes another loop.
    let c = json(&[
        "size",
        "--force",
        "373N",
        "--bore",
        "32",
        "--stroke",
        "50",
        "--load-factor",
        "1",
        "--variant",
        "corrected",
    ]);
    assert_eq!(c["variant"], "corrected");
    assert_ne!(c["cylinders"][0]["phase_margin_deg"], r["phase_margin_deg"]);
}

/// A looser load factor lets D = 32 pass (η = 0.774 ≤ 0.8), and its shortest stroke uses the
/// least air; "80%" is the same limit as 0.8.
#[test]
fn a_looser_load_factor_recommends_d32() {
    let mut a = EQ1.to_vec();
    a.extend(["--load-factor", "80%"]);
    let v = json(&a);
    assert_eq!(f(&v["load_factor_limit"]), 0.8);
    let rec = &v["recommended"];
    assert_eq!((f(&rec["bore_mm"]), f(&rec["stroke_mm"])), (32.0, 25.0));
}

/// No cylinder meets a 1 ms settling target: the table is printed, `recommended` is null,
/// exit code 1 with one line on stderr.
#[test]
fn no_cylinder_passes_exit_1() {
    let args = [
        "size",
        "--force",
        "373N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--target-settle",
        "1ms",
        "--json",
    ];
    let out = pumpgrind().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["recommended"].is_null());
    assert_eq!(v["cylinders"][0]["ok"], false);
    // (25 mm in 1 ms is also beyond every valve: both reasons are given.)
    let why = v["cylinders"][0]["reason"].as_str().unwrap();
    assert!(why.contains("settling target missed"), "{why}");
    assert!(
        why.contains("no valve of the catalogue gives 25000.0 mm/s"),
        "{why}"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("not met: no cylinder"), "{err}");
}

#[test]
fn deterministic_json_and_csv_equal_to_it() {
    let a = pumpgrind().args(EQ1).arg("--json").output().unwrap();
    let b = pumpgrind().args(EQ1).arg("--json").output().unwrap();
    assert_eq!(a.stdout, b.stdout, "byte-identical JSON");
    let v: Value = serde_json::from_slice(&a.stdout).unwrap();
    let out = pumpgrind().args(EQ1).args(["--csv", "-"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let mut r = csv::Reader::from_reader(out.stdout.as_slice());
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let keys: Vec<String> = v["cylinders"][0]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect();
    assert_eq!(header, keys, "the JSON's keys, in order");
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 16);
    for (rec, j) in rows.iter().zip(v["cylinders"].as_array().unwrap()) {
        for (k, cell) in header.iter().zip(rec.iter()) {
            match &j[k] {
                Value::Null => assert_eq!(cell, "", "{k}"),
                // serde_json reads a float to within an ulp; the CSV cell is the same digits.
                Value::Number(n) => {
                    let (c, j) = (cell.parse::<f64>().unwrap(), n.as_f64().unwrap());
                    assert!((c - j).abs() <= 1e-15 * j.abs(), "{k}: {c} vs {j}");
                }
                Value::Bool(b) => assert_eq!(cell, b.to_string()),
                Value::String(s) => assert_eq!(cell, s),
                // The valve: its name in the CSV.
                Value::Object(o) => assert_eq!(cell, o["name"].as_str().unwrap(), "{k}"),
                other => panic!("{other}"),
            }
        }
    }
}

#[test]
fn bad_inputs_are_refused_in_one_line() {
    let range = "must be a finite force > 0 N";
    bad(&["size", "--force", "0"], &["--force = 0", range]);
    bad(&["size", "--force", "-3N"], &["--force = -3", range]);
    bad(&["size", "--force", "NaN"], &["--force", range]);
    bad(&["size", "--force", "inf"], &["--force", range]);
    bad(&["size", "--force", "5 lbf"], &["--force", range]);
    // Echoed as typed: 100.0001% was echoed as 1.0000010000000001.
    for lf in ["0", "1.5", "-0.2", "150%", "NaN", "100.0001%"] {
        let typed = format!("--load-factor = {lf}:");
        bad(
            &["size", "--force", "373N", "--load-factor", lf],
            &[typed.as_str(), "must be in (0, 1]"],
        );
    }
    for c in ["0", "-1", "1e5", "NaN"] {
        bad(
            &["size", "--force", "373N", "--cycles-per-min", c],
            &["--cycles-per-min =", "(0, 10000]"],
        );
    }
    // Above what any cylinder gives: the largest is named with its force.
    bad(
        &["size", "--force", "5kN"],
        &[
            "--force = 5000",
            "above what any cylinder of the set can give",
            "D = 80 mm",
            "3015.93 N",
            "accepted: (0, 3015.91] N",
        ],
    );
    // One cylinder: its own force is the largest.
    bad(
        &["size", "--force", "400N", "--bore", "25", "--stroke", "50"],
        &["--force = 400", "D = 25 mm", "294.52 N"],
    );
    // From Eq. 1: the derived force is named as such.
    bad(
        &[
            "size",
            "--depth-mm",
            "3",
            "--feed-m-min",
            "100",
            "--speed-m-min",
            "3000",
            "--ratio",
            "2",
        ],
        &["the Eq. 1 force F_n = ratio·F_t", "D = 80 mm"],
    );
    bad(
        &EQ1[..7]
            .iter()
            .copied()
            .chain(["--ratio", "5"])
            .collect::<Vec<_>>(),
        &["--ratio = 5"],
    );
    bad(&["size"], &["--force", "--depth-mm"]);
    bad(
        &["size", "--force", "373N", "--target-settle", "0s"],
        &["--target-settle"],
    );
    bad(
        &["size", "--force", "373N", "--depth-mm", "0.02"],
        &["--force", "cannot be used with"],
    );
}

/// Without `--ratio` the top of the paper's range, 3, sizes for the largest force:
/// F = 3·186.73 = 560.19 N; D = 32 (482.55 N) is then too small, D = 50 has η = 0.476.
#[test]
fn without_a_ratio_the_largest_force_of_the_range() {
    let v = json(&EQ1[..7]);
    let ft = 169.0 * 0.02_f64.powf(0.62) * 1.5_f64.powf(0.44) * 30_f64.powf(0.69);
    assert!((f(&v["required_force_n"]) - 3.0 * ft).abs() < 1e-9);
    assert!(
        row(&v, 32.0, 50.0)["reason"]
            .as_str()
            .unwrap()
            .starts_with("too small")
    );
    assert!((f(&row(&v, 50.0, 50.0)["load_factor"]) - 0.4755).abs() < 1e-3);
    let (text, _) = completed(&EQ1[..7]);
    assert!(
        text.contains("F_n = 3·F_t, the top of the paper's ratio range"),
        "{text}"
    );
}

/// The valve: the smallest of the generic catalogue whose steady speed at the operating
/// pressures reaches the required speed. By default L/t_s (25 mm in 2 s = 12.5 mm/s for the
/// recommended D50/L25): the smallest valve. Asked for more, a larger one, and every valve
/// smaller than the chosen one falls short (its speed grows with the nominal flow, checked
/// on the chosen ones); past what the largest gives, no valve, and the cylinder fails.
#[test]
fn the_valve_is_the_smallest_that_gives_the_speed() {
    let v = json(&["size", "--force", "373N"]);
    let rec = &v["recommended"];
    assert_eq!(rec["bore_mm"], 50.0);
    assert_eq!(rec["valve"]["name"], "generic-100");
    assert!((f(&rec["valve"]["required_speed_mm_s"]) - 12.5).abs() < 1e-9);
    let slowest = f(&rec["valve"]["speed_mm_s"]);
    assert!(slowest > 12.5);
    // Between the smallest valve's speed and the next, the next size; each chosen valve
    // reaches the speed asked and the order of choices follows the nominal flow.
    let mut last_flow = 0.0;
    for speed in [0.5 * slowest, 1.5 * slowest, 3.0 * slowest, 6.0 * slowest] {
        let s = format!("{speed}");
        let w = json(&[
            "size",
            "--force",
            "373N",
            "--bore",
            "50",
            "--stroke",
            "25",
            "--speed-mm-s",
            &s,
        ]);
        let c = &w["cylinders"][0]["valve"];
        assert!(f(&c["speed_mm_s"]) >= speed, "{c}");
        assert!((f(&c["required_speed_mm_s"]) - speed).abs() < 1e-9 * speed);
        let flow = f(&c["nominal_flow_l_min"]);
        assert!(flow >= last_flow, "{c}");
        last_flow = flow;
    }
    assert!(last_flow > 100.0, "a faster piston needs a larger valve");
    // 9 m/s: no generic valve, the cylinder fails and says what the largest gives.
    let (out, code) = completed(&[
        "size",
        "--force",
        "373N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--speed-mm-s",
        "9000",
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains(
            "no valve of the catalogue gives 9000.0 mm/s: the largest, generic-2000, gives"
        ),
        "{out}"
    );
}

/// A catalogue file: one valve that is enough, chosen by its name; a malformed or missing
/// file, or a speed outside (0, 10000] mm/s, is refused in one line (exit 2).
#[test]
fn a_catalogue_file_and_its_refusals() {
    let dir = std::env::temp_dir().join(format!("pumpgrind-size-cat-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("valves.json");
    std::fs::write(
        &good,
        r#"{"valves": [{"name": "mine-300", "nominal_flow_l_min": 300.0, "critical_pressure_ratio": 0.3, "subsonic_index": 0.5}]}"#,
    )
    .unwrap();
    let g = good.to_str().unwrap();
    let v = json(&[
        "size",
        "--force",
        "373N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--catalogue",
        g,
    ]);
    assert_eq!(v["cylinders"][0]["valve"]["name"], "mine-300");
    let broken = dir.join("broken.json");
    std::fs::write(&broken, "{\"valves\": [1]}").unwrap();
    let b = broken.to_str().unwrap();
    bad(
        &["size", "--force", "373N", "--catalogue", b],
        &["--catalogue", "broken.json"],
    );
    let missing = dir.join("missing.json");
    bad(
        &[
            "size",
            "--force",
            "373N",
            "--catalogue",
            missing.to_str().unwrap(),
        ],
        &["--catalogue", "cannot read it"],
    );
    for sp in ["0", "-5", "1e5", "NaN", "inf"] {
        bad(
            &["size", "--force", "373N", "--speed-mm-s", sp],
            &["--speed-mm-s", "must be in (0, 10000] mm/s"],
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// stdout, stderr and exit code of a run.
fn run(args: &[&str]) -> (String, String, i32) {
    let out = pumpgrind().args(args).output().expect("runs");
    (
        String::from_utf8(out.stdout).expect("UTF-8"),
        String::from_utf8(out.stderr).expect("UTF-8"),
        out.status.code().expect("exited"),
    )
}

/// The "Why not the others" reason of each cylinder in the text, in the table's order.
fn text_reasons(text: &str) -> Vec<String> {
    let (_, rest) = text
        .split_once("Why not the others:\n")
        .expect("the reasons");
    rest.lines()
        .map(|l| {
            l.split_once(" mm: ")
                .expect("D = …, L = … mm: why")
                .1
                .to_string()
        })
        .collect()
}

/// A force of 1 mN (and 1e-300 N, and Eq. 1's F_n of tiny conditions) printed as 0.00 N, its
/// η as 0.000, and the run ended "not met: … the load factor 0.5 and the settling target" —
/// while no cylinder can hold so small a force at all. By hand: η = F/F_th, for D = 80
/// F_th = 0.6e6·π·0.08²/4 = 3015.93 N, η = 1e-3/3015.93 = 3.3157e-7; for D = 25, F_th =
/// 294.52 N, η = 3.3953e-6. The equal-drop balance holds only F > (Ps − Pa)·(A1 − A2)/2 =
/// 0.6e6·π·d²/8: the lowest is D = 25/d = 10's 0.6e6·π·0.01²/8 = 23.562 N.
#[test]
fn a_tiny_force_reads_in_significant_digits_and_names_the_balance_limit() {
    let (text, err, code) = run(&["size", "--force", "0.001N"]);
    assert_eq!(code, 1);
    assert!(
        text.starts_with("Cylinder sizing for F = 1.0000e-3 N (--force)"),
        "{text}"
    );
    let eta = |d: f64| 1e-3 / (0.6e6 * PI * (d / 1e3).powi(2) / 4.0);
    assert_eq!(format!("{:.4e}", eta(80.0)), "3.3157e-7");
    assert_eq!(format!("{:.4e}", eta(25.0)), "3.3953e-6");
    assert!(
        text.contains("   80   25   100   3015.93 3.3157e-7 ")
            && text.contains("   25   10    25    294.52 3.3953e-6 "),
        "{text}"
    );
    let lowest = 0.6e6 * PI * 0.01_f64.powi(2) / 8.0;
    assert!((lowest - 23.562).abs() < 1e-3, "{lowest}");
    assert_eq!(err.lines().count(), 1, "{err}");
    for needle in [
        "not met: no cylinder of the 16 passes: all 16 are too large",
        "F = 1.0000e-3 N is not above the smallest force the equal-drop balance holds",
        "(Ps − Pa)·(A1 − A2)/2 = 23.56 N",
        "(the lowest, D = 25 mm, d = 10 mm, L = 100 mm)",
    ] {
        assert!(err.contains(needle), "{err} lacks {needle}");
    }
    assert!(
        !err.contains("load factor") && !err.contains("settling"),
        "{err}"
    );
    // The JSON says the same as the text, cylinder by cylinder.
    let (json_out, _, code) = run(&["size", "--force", "0.001N", "--json"]);
    assert_eq!(code, 1);
    let v: Value = serde_json::from_str(&json_out).unwrap();
    let reasons: Vec<String> = v["cylinders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["reason"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(reasons, text_reasons(&text));
    assert_eq!(
        f(&row(&v, 80.0, 100.0)["load_factor"]),
        1e-3 / f(&row(&v, 80.0, 100.0)["theoretical_force_n"])
    );
    // 1e-300 N: not 0.00 either.
    let (text, _, _) = run(&["size", "--force", "1e-300"]);
    assert!(
        text.starts_with("Cylinder sizing for F = 1.0000e-300 N"),
        "{text}"
    );
    // Eq. 1 at f_r = 1e-4 mm, f_av = 0.001 m/min, v_w = 0.01 m/min, ratio 2:
    // F_t = 169·10^(−4·0.62 − 3·0.44 − 2·0.69) = 169·10^−5.18 = 1.1166e-3 N, F_n = 2.2331e-3 N.
    let ft = 169.0 * 10f64.powf(-4.0 * 0.62 - 3.0 * 0.44 - 2.0 * 0.69);
    assert_eq!(format!("{ft:.4e}"), "1.1166e-3");
    assert_eq!(format!("{:.4e}", 2.0 * ft), "2.2331e-3");
    let (text, err, code) = run(&[
        "size",
        "--depth-mm",
        "1e-4",
        "--feed-m-min",
        "0.001",
        "--speed-m-min",
        "0.01",
        "--ratio",
        "2",
    ]);
    assert_eq!(code, 1);
    assert!(
        text.starts_with("Cylinder sizing for F = 2.2331e-3 N (Eq. 1:")
            && text.contains("F_t = 1.1166e-3 N"),
        "{text}"
    );
    assert!(
        err.contains("all 16 are too large: F = 2.2331e-3 N"),
        "{err}"
    );
}

/// The not-met line names the limit that excludes each group, with the nearest figure.
/// One D = 80/d = 25 at 100 N: its balance holds only F > 0.6e6·π·0.025²/8 = 147.26 N.
/// The set at 373 N with the load factor limit 0.1: D = 25 is too small (F_th = 294.52 N,
/// 4 strokes), every other has η = 373/F_th above 0.1, the lowest D = 80's
/// 373/3015.93 = 0.1237 (12 cylinders); none is excluded by the settling target.
#[test]
fn the_not_met_line_names_the_limit_that_excludes() {
    let by_hand = 0.6e6 * PI * 0.025_f64.powi(2) / 8.0;
    assert!((by_hand - 147.262).abs() < 1e-3);
    let (_, err, code) = run(&["size", "--force", "100N", "--bore", "80", "--stroke", "100"]);
    assert_eq!(code, 1);
    assert_eq!(
        err.trim_end(),
        "not met: no cylinder passes (D = 80 mm, d = 25 mm, L = 100 mm): it is too large: F = 100.00 N is not above the smallest force the equal-drop balance holds, (Ps − Pa)·(A1 − A2)/2 = 147.26 N (P1 = P2)"
    );
    let (_, err, code) = run(&["size", "--force", "373N", "--load-factor", "0.1"]);
    assert_eq!(code, 1);
    let eta = 373.0 / (0.6e6 * PI * 0.08_f64.powi(2) / 4.0);
    assert!((eta - 0.1237).abs() < 1e-4, "{eta}");
    assert_eq!(
        err.trim_end(),
        "not met: no cylinder of the 16 passes: 4 are too small: F = 373.00 N is above the theoretical force (Ps − Pa)·A1 = 294.52 N (the largest, D = 25 mm, d = 10 mm, L = 100 mm); 12 are above the load factor limit 0.1: η = 0.124 (the lowest, D = 80 mm, d = 25 mm, L = 100 mm)"
    );
}

/// A catalogue file in a fresh folder of this test's own.
fn catalogue_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pumpgrind-size-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn valve_json(name: &str, q: &str, b: &str, m: &str) -> String {
    format!(
        r#"{{"name": {}, "nominal_flow_l_min": {q}, "critical_pressure_ratio": {b}, "subsonic_index": {m}}}"#,
        serde_json::to_string(name).unwrap()
    )
}

/// A small speed printed as 0.0 mm/s: required 0.001 mm/s read "0.0 mm/s required", and a
/// valve too small for 1 mm/s "gives 0.0 mm/s". The steady speed is linear in the valve's
/// conductance C (both edges' flows are C·ρ0·P_u·ψ at fixed pressures), and C ∝ the nominal
/// flow for one b, m: a valve of 0.003 l/min gives 0.003/100 of what one of 100 l/min with
/// the same b = 0.3, m = 0.5 gives on the same cylinder.
#[test]
fn small_speeds_read_in_significant_digits() {
    let (text, _, code) = run(&[
        "size",
        "--force",
        "373N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--speed-mm-s",
        "0.001",
    ]);
    assert_eq!(code, 0);
    assert!(
        text.contains("mm/s at the operating pressures, 1.0000e-3 mm/s required)"),
        "{text}"
    );
    let dir = catalogue_dir("slow");
    let big = dir.join("big.json");
    let pin = dir.join("pin.json");
    std::fs::write(
        &big,
        format!(
            r#"{{"valves": [{}]}}"#,
            valve_json("big", "100", "0.3", "0.5")
        ),
    )
    .unwrap();
    std::fs::write(
        &pin,
        format!(
            r#"{{"valves": [{}]}}"#,
            valve_json("pin", "0.003", "0.3", "0.5")
        ),
    )
    .unwrap();
    let args = |cat: &std::path::Path| {
        [
            "size",
            "--force",
            "373N",
            "--bore",
            "50",
            "--stroke",
            "25",
            "--speed-mm-s",
            "1",
            "--catalogue",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([cat.to_str().unwrap().to_string()])
        .collect::<Vec<String>>()
    };
    let a = args(&big);
    let v = json(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let fast = f(&v["cylinders"][0]["valve"]["speed_mm_s"]);
    let slow = fast * 0.003 / 100.0;
    assert!(slow < 0.05, "{slow}: printed 0.0 mm/s in one decimal");
    let a = args(&pin);
    let (text, _, code) = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 1);
    let expected = format!(
        "no valve of the catalogue gives 1.0000e0 mm/s: the largest, pin, gives {slow:.4e} mm/s"
    );
    assert!(text.contains(&expected), "{text} lacks {expected}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A catalogue with a UTF-8 byte-order mark (as a --params file may have) reads as without;
/// a file that is not a catalogue says so in the file's words, not as "parameter `valve
/// catalogue` = not a catalogue".
#[test]
fn a_catalogue_with_a_bom_and_one_that_is_not_a_catalogue() {
    let dir = catalogue_dir("bom");
    let text = format!(
        r#"{{"valves": [{}]}}"#,
        valve_json("mine-300", "300", "0.3", "0.5")
    );
    let plain = dir.join("plain.json");
    let bom = dir.join("bom.json");
    std::fs::write(&plain, &text).unwrap();
    std::fs::write(&bom, format!("\u{feff}{text}")).unwrap();
    let base = [
        "size",
        "--force",
        "373N",
        "--bore",
        "50",
        "--stroke",
        "25",
        "--catalogue",
    ];
    let with = |p: &std::path::Path| {
        let mut a = base.to_vec();
        a.push(p.to_str().unwrap());
        json(&a)
    };
    let (a, b) = (with(&plain), with(&bom));
    assert_eq!(b["cylinders"][0]["valve"]["name"], "mine-300");
    assert_eq!(a, b);
    let c14 = dir.join("c14.json");
    std::fs::write(&c14, "valves: []").unwrap();
    let mut a = base.to_vec();
    a.push(c14.to_str().unwrap());
    bad(
        &a,
        &[&format!(
            "error: --catalogue {}: not a valve catalogue: expected value at line 1 column 1 (",
            c14.display()
        )],
    );
    let (_, err, _) = run(&a);
    assert!(
        !err.contains("parameter") && !err.contains("valve catalogue` ="),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A catalogue entry's nominal flow gets the check of `valve --nominal-flow`: its C within
/// C's range [1e-13, 1e-4]. By hand (ISO 6358, b = 0.3, m = 0.5, from 0.7 to 0.6 MPa abs.):
/// ψ = [1 − ((6/7 − 0.3)/0.7)²]^0.5 = (1 − 0.795918²)^0.5 = 0.605404, so
/// C = Q/(0.7e6·ψ) = (0.001/60000)/423 783 = 3.933e-14 < 1e-13 for 0.001 l/min, and
/// 3.933e-4 > 1e-4 for 1e7 l/min; the flows that fit: 0.001·1e-13/3.933e-14 = 0.002543 up.
/// The refusal names the file, the entry and its name, the key and the range, and reads as
/// `valve --nominal-flow`'s for the same b, m (the valve's set: b = 0.5283, m = 0.5).
#[test]
fn catalogue_nominal_flows_are_checked_as_the_valve_flag() {
    let psi = (1.0 - ((6.0 / 7.0 - 0.3) / 0.7_f64).powi(2)).sqrt();
    assert!((psi - 0.605404).abs() < 1e-6, "{psi}");
    let c = |q: f64| q / 60_000.0 / (0.7e6 * psi);
    assert_eq!(format!("{:.3e}", c(0.001)), "3.933e-14");
    assert_eq!(format!("{:.3e}", c(1e7)), "3.933e-4");
    assert!((0.001 * 1e-13 / c(0.001) - 0.002543).abs() < 1e-6);
    let dir = catalogue_dir("flow");
    let file = dir.join("cat.json");
    let path = file.to_str().unwrap();
    let args = ["size", "--force", "373N", "--catalogue", path];
    for (q, shown) in [("0.001", "3.933e-14"), ("1e7", "0.0003933")] {
        std::fs::write(
            &file,
            format!(
                r#"{{"valves": [{}, {}]}}"#,
                valve_json("ok", "100", "0.3", "0.5"),
                valve_json("tiny", q, "0.3", "0.5")
            ),
        )
        .unwrap();
        bad(
            &args,
            &[
                &format!(
                    "--catalogue {path}: valves[1] (\"tiny\"): nominal_flow_l_min = {q}: gives C = {shown} m³/(s·Pa) ANR"
                ),
                "outside C's range [1e-13, 0.0001]",
                "with b = 0.3, m = 0.5 accepted: [0.002545, 2.54e6] l/min ANR",
            ],
        );
        // The same check as the flag's, for the flag's b and m.
        std::fs::write(
            &file,
            format!(r#"{{"valves": [{}]}}"#, valve_json("x", q, "0.5283", "0.5")),
        )
        .unwrap();
        let (_, cat_err, _) = run(&args);
        let (_, flag_err, code) = run(&["valve", "--nominal-flow", q]);
        assert_eq!(code, 2);
        let tail = |e: &str, head: &str| e.split_once(head).unwrap().1.to_string();
        assert_eq!(
            tail(&cat_err, &format!("nominal_flow_l_min = {q}: ")),
            tail(&flag_err, &format!("--nominal-flow = {q}: ")),
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two valves of one name (the table and the CSV show only the name: which was chosen?), and
/// names with a control character (a newline or a tab breaks the text table), are refused
/// naming the entry; the name is shown escaped.
#[test]
fn duplicate_and_control_character_names_are_refused() {
    let dir = catalogue_dir("names");
    let file = dir.join("cat.json");
    let path = file.to_str().unwrap();
    let args = ["size", "--force", "373N", "--catalogue", path];
    std::fs::write(
        &file,
        format!(
            r#"{{"valves": [{}, {}, {}]}}"#,
            valve_json("a", "100", "0.3", "0.5"),
            valve_json("b", "200", "0.3", "0.5"),
            valve_json("a", "300", "0.3", "0.5")
        ),
    )
    .unwrap();
    bad(
        &args,
        &[&format!(
            "--catalogue {path}: valves[2]: name = \"a\": the name of valves[0] too"
        )],
    );
    for (name, escaped) in [
        ("a\nb", r#""a\nb""#),
        ("a\tb", r#""a\tb""#),
        ("x\u{7f}", r#""x\u{7f}""#),
    ] {
        std::fs::write(
            &file,
            format!(
                r#"{{"valves": [{}]}}"#,
                valve_json(name, "100", "0.3", "0.5")
            ),
        )
        .unwrap();
        bad(
            &args,
            &[
                &format!("--catalogue {path}: valves[0]: name = {escaped}"),
                "must not contain a control character",
            ],
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
