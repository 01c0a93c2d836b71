//! Snapshot tests: the text and JSON outputs of the foundation subcommands, byte for byte.
//! A change in any printed number or layout shows up here. After an intended change,
//! regenerate with `UPDATE_SNAPSHOTS=1 cargo test --test snapshots` and review the diff.

use assert_cmd::Command;

fn check(name: &str, args: &[&str]) {
    let out = Command::cargo_bin("pumpgrind")
        .expect("binary builds")
        .args(args)
        .assert()
        .success();
    let got = String::from_utf8(out.get_output().stdout.clone()).expect("UTF-8 output");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/snapshots")
        .join(name);
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&path, &got).expect("snapshot written");
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_SNAPSHOTS=1)", path.display()));
    if got != want {
        let line = got
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(got.lines().count().min(want.lines().count()));
        panic!(
            "{name} differs from its snapshot at line {}:\n got: {:?}\nwant: {:?}",
            line + 1,
            got.lines().nth(line),
            want.lines().nth(line)
        );
    }
}

#[test]
fn tf_reference_text() {
    check(
        "tf_80_25_100.txt",
        &["tf", "--bore", "80", "--stroke", "100"],
    );
}

#[test]
fn tf_reference_json() {
    check(
        "tf_80_25_100.json",
        &["tf", "--bore", "80", "--stroke", "100", "--json"],
    );
}

#[test]
fn tf_corrected_json() {
    check(
        "tf_25_10_25_corrected.json",
        &[
            "tf",
            "--bore",
            "25",
            "--stroke",
            "25",
            "--variant",
            "corrected",
            "--json",
        ],
    );
}

#[test]
fn tf_all_text() {
    check("tf_all.txt", &["tf", "--all"]);
}

#[test]
fn linearize_text() {
    check("linearize.txt", &["linearize"]);
}

#[test]
fn params_json() {
    check("params.json", &["params", "--json"]);
}

#[test]
fn hurwitz_all_text() {
    check("hurwitz_all.txt", &["hurwitz"]);
}

#[test]
fn hurwitz_reference_json() {
    check(
        "hurwitz_80_25_100.json",
        &["hurwitz", "--bore", "80", "--stroke", "100", "--json"],
    );
}

#[test]
fn step_all_text() {
    check("step_all.txt", &["step", "--all"]);
}

#[test]
fn step_force_json() {
    check(
        "step_force_80_100.json",
        &[
            "step", "--bore", "80", "--stroke", "100", "--loop", "force", "--json",
        ],
    );
}
