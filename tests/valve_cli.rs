//! `pumpgrind valve` and `--valve-model` (issue 12, items 2 and 3): the flow curves of both
//! laws, the gains under each, the datasheet flags, the refusals; and every plant-building
//! command accepting `--valve-model`, unchanged under `sanville`.

use assert_cmd::Command;
use serde_json::Value;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn stdout(args: &[&str]) -> String {
    let out = pumpgrind().args(args).assert().success();
    String::from_utf8(out.get_output().stdout.clone()).expect("UTF-8")
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&stdout(args)).expect("stdout is JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// Exit 2, one line on stderr, naming every needle.
fn bad(args: &[&str], needles: &[&str]) {
    let out = pumpgrind().args(args).assert().code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).expect("UTF-8");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err} lacks {n}");
    }
}

#[test]
fn default_valve_curves_agree_when_choked_and_differ_subsonic() {
    let v = json(&["valve", "--json", "--points", "101"]);
    assert_eq!(v["configured"], "sanville");
    let curve = v["curve"].as_array().unwrap();
    assert_eq!(curve.len(), 101);
    for c in curve {
        let (r, d) = (f(&c["ratio"]), f(&c["relative_difference"]));
        if r <= 0.528 {
            assert!(d.abs() < 1e-9, "r = {r}: {d}");
        }
    }
    // r = 0.8 (index 80): ISO's ellipse 0.1670 % below Eq. 12 (iso6358's unit test by hand).
    assert!((f(&curve[80]["relative_difference"]) + 0.001_670).abs() < 2e-6);
    assert_eq!(curve[100]["iso6358_regime"], "laminar");
    assert!((f(&v["largest_relative_difference"]) - 0.002_979).abs() < 2e-6);
    // The gains: Sanville's are linearize's; ISO's by hand 0.0256001, 0.00976676.
    let l = json(&["linearize", "--json"]);
    assert_eq!(v["sanville"]["gains"]["k1"], l["supply_edge"]["k1"]);
    assert!((f(&v["iso6358"]["gains"]["k1"]) / 0.025_600_08 - 1.0).abs() < 1e-5);
    assert!((f(&v["iso6358"]["gains"]["k3"]) / 0.009_766_76 - 1.0).abs() < 1e-5);
    let li = json(&["linearize", "--json", "--valve-model", "iso6358"]);
    assert_eq!(v["iso6358"]["gains"]["k1"], li["supply_edge"]["k1"]);
}

/// 700 l/min ANR with b = 0.3, m = 0.5: C = 2.75298e-8 m³/(s·Pa) (hand calculation in
/// src/pneumatic/iso6358/tests.rs); the same valve given by --conductance is the same.
#[test]
fn nominal_flow_gives_the_conductance() {
    let v = json(&[
        "valve",
        "--json",
        "--nominal-flow",
        "700",
        "--critical-ratio",
        "0.3",
    ]);
    let c = f(&v["sonic_conductance_m3_per_s_pa"]);
    assert!((c / 2.752_98e-8 - 1.0).abs() < 1e-5, "{c}");
    assert_eq!(v["conductance_derived"], false);
    assert!((f(&v["nominal_flow_l_min"]) - 700.0).abs() < 1e-9);
    let w = json(&[
        "valve",
        "--json",
        "--conductance",
        &format!("{c:e}"),
        "--critical-ratio",
        "0.3",
    ]);
    assert_eq!(v["iso6358"], w["iso6358"]);
    // Choked flow C·ρ0·Ps: 2.75298e-8·1.188165·0.7e6 = 2.28970e-2 kg/s.
    assert!((f(&v["iso6358"]["choked_flow_kg_s"]) / 2.289_70e-2 - 1.0).abs() < 1e-5);
}

#[test]
fn load_moves_the_gains() {
    let a = json(&["valve", "--json"]);
    let b = json(&[
        "valve", "--json", "--bore", "80", "--stroke", "100", "--load", "1000N",
    ]);
    assert!(f(&b["rodless_pressure_mpa"]) < f(&a["rodless_pressure_mpa"]));
    assert_ne!(a["iso6358"]["gains"]["k1"], b["iso6358"]["gains"]["k1"]);
    let l = json(&[
        "linearize",
        "--json",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--load",
        "1000N",
    ]);
    assert_eq!(b["sanville"]["gains"]["k1"], l["supply_edge"]["k1"]);
}

#[test]
fn text_csv_and_plot() {
    let t = stdout(&["valve"]);
    assert!(
        t.contains("Valve under both flow laws") && t.contains("laminar above 0.999"),
        "{t}"
    );
    let dir = std::env::temp_dir().join(format!("pumpgrind-valve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (svg, csv) = (dir.join("v.svg"), dir.join("v.csv"));
    stdout(&[
        "valve",
        "--points",
        "21",
        "--plot",
        svg.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with(
        "ratio,sanville_kg_s,sanville_regime,iso6358_kg_s,iso6358_regime,relative_difference\n"
    ));
    assert_eq!(text.lines().count(), 22);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    std::fs::remove_dir_all(&dir).unwrap();
    // Deterministic.
    assert_eq!(stdout(&["valve", "--json"]), stdout(&["valve", "--json"]));
}

#[test]
fn bad_input_is_refused_in_one_line() {
    bad(
        &["valve", "--conductance", "0"],
        &["--conductance", "= 0", "[1e-13, 0.0001]"],
    );
    bad(
        &["valve", "--conductance", "-1e-8"],
        &["--conductance", "-1e-8"],
    );
    bad(
        &["valve", "--critical-ratio", "1"],
        &["--critical-ratio", "= 1", "(0, 1)"],
    );
    bad(
        &["valve", "--critical-ratio", "0"],
        &["--critical-ratio", "(0, 1)"],
    );
    bad(
        &["valve", "--subsonic-index", "0"],
        &["--subsonic-index", "(0, 10]"],
    );
    bad(
        &["valve", "--nominal-flow", "-700"],
        &["--nominal-flow", "-700", "l/min"],
    );
    bad(&["valve", "--nominal-flow", "nan"], &["--nominal-flow"]);
    bad(&["valve", "--points", "1"], &["--points", "[2, 100001]"]);
    bad(&["valve", "--load", "100N"], &["--bore"]);
    bad(
        &["tf", "--valve-model", "iso"],
        &["--valve-model", "sanville", "iso6358"],
    );
    // From a params file: the key, its value and its range.
    let dir = std::env::temp_dir().join(format!("pumpgrind-valve-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("p.json");
    std::fs::write(&p, r#"{"subsonic_index": -0.5}"#).unwrap();
    bad(
        &[
            "tf",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--valve-model",
            "iso6358",
            "--params",
            p.to_str().unwrap(),
        ],
        &["subsonic_index", "-0.5", "(0, 10]"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Every plant-building command takes --valve-model; `sanville` is byte-identical to the
/// default, `iso6358` changes the numbers (the gains are 0.3 % lower).
#[test]
fn every_plant_command_takes_the_flag() {
    let runs: &[&[&str]] = &[
        &["tf", "--bore", "80", "--stroke", "100", "--json"],
        &["linearize", "--json"],
        &["hurwitz", "--bore", "80", "--stroke", "100", "--json"],
        &["step", "--bore", "80", "--stroke", "100", "--json"],
        &["bode", "--bore", "80", "--stroke", "100", "--json"],
        &[
            "tune",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--json",
            "--target-settle",
            "20s",
        ],
        &["disturb", "--json", "--t-final", "120s"],
        &["simulate", "--json", "--no-sweep", "--t-final", "0.5s"],
    ];
    for args in runs {
        let with = |m: &str| {
            let mut a: Vec<&str> = args.to_vec();
            a.extend(["--valve-model", m]);
            let out = pumpgrind().args(&a).output().unwrap();
            assert!(
                out.status.code() == Some(0) || out.status.code() == Some(1),
                "{a:?}"
            );
            String::from_utf8(out.stdout).unwrap()
        };
        let plain = String::from_utf8(pumpgrind().args(*args).output().unwrap().stdout).unwrap();
        assert_eq!(with("sanville"), plain, "{args:?}");
        assert_ne!(with("iso6358"), plain, "{args:?}");
    }
}
