//! `--load`: the operating point set from a static load (issue 11, item 2) on every command
//! that builds a plant. The balance drop is checked against the hand formula, and every
//! command's output at `--load F` is checked against the same command run from a params file
//! that sets that balance drop directly (an independent path through the parameter set).

use assert_cmd::Command;
use serde_json::Value;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn stdout(args: &[&str]) -> String {
    let out = pumpgrind().args(args).assert().success();
    String::from_utf8(out.get_output().stdout.clone()).expect("UTF-8")
}

/// stdout and the exit code of a run that completed (0, or 1 for a target not met).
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
    serde_json::from_str(&stdout(args)).expect("stdout is JSON")
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// Exit 2, one line, naming every needle.
fn bad(args: &[&str], needles: &[&str]) {
    let out = pumpgrind().args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert_eq!(err.lines().count(), 1, "{err:?}");
    for n in needles {
        assert!(err.contains(n), "{err:?} lacks {n:?}");
    }
    assert!(out.get_output().stdout.is_empty());
}

/// Areas of a cylinder, m², written out: A1 = π·D²/4, A2 = π·(D² − d²)/4.
fn areas(d_mm: f64, rod_mm: f64) -> (f64, f64) {
    let (d, r) = (d_mm / 1e3, rod_mm / 1e3);
    let pi = std::f64::consts::PI;
    (pi * d * d / 4.0, pi * (d * d - r * r) / 4.0)
}

#[test]
fn tf_prints_the_held_force_and_load_moves_the_balance_by_the_hand_formula() {
    // The paper's balance (Δp = 0.02 MPa): F_L = (Ps − Pa)·A1 − Δp·(A1 + A2) = 2824.685 N for
    // D = 80/25 (0.6e6·5.026548e-3 − 0.02e6·9.562222e-3 = 3015.929 − 191.244).
    let v = json(&["tf", "--bore", "80", "--stroke", "100", "--json"]);
    let op = &v["operating_point"];
    assert!((f(&op["held_force_n"]) - 2824.685).abs() < 1e-3, "{op}");
    assert!(op["load_n"].is_null());
    for (d, rod, load) in [
        (80.0, 25.0, 373.0),
        (50.0, 20.0, 373.0),
        (32.0, 12.0, 250.0),
    ] {
        let (a1, a2) = areas(d, rod);
        let dp = (0.6e6 * a1 - load) / (a1 + a2);
        let ds = format!("{d}");
        let ls = format!("{load}N");
        let v = json(&[
            "tf", "--bore", &ds, "--stroke", "80", "--load", &ls, "--json",
        ]);
        let op = &v["operating_point"];
        assert!((f(&op["dp_mpa"]) * 1e6 / dp - 1.0).abs() < 1e-12, "{op}");
        assert!(
            (f(&op["p10_mpa"]) * 1e6 - (0.7e6 - dp)).abs() < 1e-6,
            "{op}"
        );
        assert!(
            (f(&op["p20_mpa"]) * 1e6 - (0.1e6 + dp)).abs() < 1e-6,
            "{op}"
        );
        assert!((f(&op["held_force_n"]) - load).abs() < 1e-6, "{op}");
        assert_eq!(f(&op["load_n"]), load);
    }
    // The table lists the held force of every cylinder, the same for each stroke of a bore.
    let t = stdout(&["tf", "--all"]);
    assert!(t.contains("F_L held N"), "{t}");
    for (d, rod) in [(80.0, 25.0), (50.0, 20.0), (32.0, 12.0), (25.0, 10.0)] {
        let (a1, a2) = areas(d, rod);
        let held = format!("{:.3}", 0.6e6 * a1 - 0.02e6 * (a1 + a2));
        let rows: Vec<&str> = t
            .lines()
            .filter(|l| l.trim_start().starts_with(&format!("{d} ")))
            .collect();
        assert_eq!(rows.len(), 4, "{d}");
        assert!(
            rows.iter().all(|l| l.trim_end().ends_with(&held)),
            "{held} {rows:?}"
        );
    }
}

/// The params file that sets the balance drop `dp_mpa` directly.
fn drop_file(dp_mpa: f64) -> tempfile_path::Path {
    tempfile_path::Path::new(&format!(
        r#"{{"parameters": {{"balance_pressure_drop_mpa": {{"value": {dp_mpa}}}}}}}"#
    ))
}

/// A params file in the temp folder, removed on drop.
mod tempfile_path {
    pub struct Path(std::path::PathBuf);
    impl Path {
        pub fn new(content: &str) -> Path {
            use std::sync::atomic::{AtomicUsize, Ordering};
            static N: AtomicUsize = AtomicUsize::new(0);
            let p = std::env::temp_dir().join(format!(
                "pumpgrind-load-{}-{}.json",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            std::fs::write(&p, content).unwrap();
            Path(p)
        }
        pub fn as_str(&self) -> &str {
            self.0.to_str().unwrap()
        }
    }
    impl Drop for Path {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }
}

#[test]
fn every_plant_command_at_a_load_equals_the_same_balance_drop_given_directly() {
    let cyl = ["--bore", "80", "--stroke", "100"];
    let op = json(&[
        "tf", "--bore", "80", "--stroke", "100", "--load", "373N", "--json",
    ]);
    let dp = f(&op["operating_point"]["dp_mpa"]);
    let file = drop_file(dp);
    let commands: Vec<Vec<&str>> = vec![
        vec!["step", "--variant", "corrected"],
        vec!["step", "--loop", "force"],
        vec!["bode"],
        vec!["hurwitz"],
        vec!["tune", "--variant", "corrected"],
        vec!["disturb", "--t-final", "150s"],
    ];
    for cmd in commands {
        let mut with_load: Vec<&str> = cmd.clone();
        with_load.extend(cyl);
        with_load.extend(["--load", "373N", "--json"]);
        let mut with_file: Vec<&str> = cmd.clone();
        with_file.extend(cyl);
        with_file.extend(["--params", file.as_str(), "--json"]);
        let mut plain: Vec<&str> = cmd.clone();
        plain.extend(cyl);
        plain.push("--json");
        // (At 373 N the unit-gain force loop through the contact is unstable: `disturb` says
        // so and exits 1, the same way on both paths.)
        let a = completed(&with_load);
        assert_eq!(a, completed(&with_file), "{cmd:?}");
        // And the load changed the answer (373 N is far from the paper's 2.8 kN balance).
        assert_ne!(a.0, completed(&plain).0, "{cmd:?}");
    }
    // linearize too: the valve gains at the moved balance.
    let a = json(&[
        "linearize",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--load",
        "373N",
        "--json",
    ]);
    let b = json(&["linearize", "--params", file.as_str(), "--json"]);
    assert_eq!(a["supply_edge"], b["supply_edge"]);
    assert_eq!(a["exhaust_edge"], b["exhaust_edge"]);
    assert!((f(&a["operating_point"]["held_force_n"]) - 373.0).abs() < 1e-6);
    assert!(b["operating_point"].is_null());
    // The text prints the derived balance to 6 decimals, as tf does: Δp = ((Ps − Pa)·A1 −
    // F)/(A1 + A2) = 0.276393 MPa for D = 80/d = 25 at 373 N, P10 = 0.7 − Δp, P20 = 0.1 + Δp.
    let text = stdout(&[
        "linearize",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--load",
        "373N",
    ]);
    assert!(
        text.contains("P10 = 0.423607 MPa (Ps − Δp), P20 = 0.376393 MPa (Pa + Δp)"),
        "{text}"
    );
}

#[test]
fn a_load_the_cylinder_cannot_hold_is_refused_with_its_range() {
    // Largest: (Ps − Pa)·A1 less the smallest drop's share, 3015.919 N for D = 80; smallest:
    // (Ps − Pa)·(A1 − A2)/2 = 147.263 N.
    for load in ["5000N", "3.1kN", "100N", "-5N", "0"] {
        bad(
            &["tf", "--bore", "80", "--stroke", "100", "--load", load],
            &["--load", "at most 3015.919 N", "above 147.263 N"],
        );
    }
    bad(
        &["step", "--bore", "80", "--stroke", "100", "--load", "5 lbf"],
        &["--load", "not a force"],
    );
    bad(
        &[
            "hurwitz", "--bore", "80", "--stroke", "100", "--load", "1e400",
        ],
        &["--load", "1e400", "beyond the largest f64"],
    );
    // Table 2 as a whole: the D = 25 cylinder holds at most 294.523 N.
    bad(
        &["tf", "--all", "--load", "373N"],
        &["D = 25 mm", "at most 294.523 N"],
    );
    bad(&["linearize", "--load", "373N"], &["--load", "--bore"]);
    // The load decides P10 and P20: a file that fixes them is refused, naming the key.
    let file =
        tempfile_path::Path::new(r#"{"parameters": {"rodless_pressure_mpa": {"value": 0.6}}}"#);
    bad(
        &[
            "tf",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--load",
            "373N",
            "--params",
            file.as_str(),
        ],
        &["rodless_pressure_mpa", "null"],
    );
}
