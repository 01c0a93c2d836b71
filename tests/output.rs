//! Output targets of the commands that write files (`step --plot/--csv`, `bode`, `tune`,
//! `disturb --plot`): a regular file is replaced atomically, a symlink is written through,
//! `-` is stdout, and everything else is refused with exit 2 before any work, naming the
//! user's path and leaving nothing behind.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumpgrind-output-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const STEP: [&str; 5] = ["step", "--bore", "80", "--stroke", "100"];

/// Run `args`, expect exit 2 with one line on stderr naming `flag path`; return the line.
fn refused(args: &[&str], flag: &str, path: &str) -> String {
    let o = pumpgrind().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(&format!("{flag} {path}")), "{args:?}: {err}");
    assert!(!err.contains(".tmp"), "names a temporary file: {err}");
    assert!(o.stdout.is_empty());
    err
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// Regression: `step --csv /dev/full` (as root) replaced the device node with a regular file;
/// a FIFO was replaced too. Devices, FIFOs, sockets and folders are refused before any work
/// (before the parameters file is read) and stay what they were.
#[test]
fn special_files_are_refused_before_any_work_and_left_intact() {
    use std::os::unix::fs::FileTypeExt as _;
    let d = scratch("special");
    let fifo = d.join("fifo");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let sock = d.join("sock");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let mut targets = vec![
        (fifo.clone(), "FIFO"),
        (sock.clone(), "socket"),
        (d.clone(), "folder"),
    ];
    // A character device of our own (root only), so a wrong answer cannot harm /dev.
    let dev = d.join("null");
    let made = std::process::Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success());
    if made {
        targets.push((dev.clone(), "character device"));
    }
    for (path, what) in &targets {
        let p = path.to_str().unwrap();
        for (args, flag) in [
            ([&STEP[..], &["--csv", p]].concat(), "--csv"),
            ([&STEP[..], &["--plot", p]].concat(), "--plot"),
            (
                vec!["bode", "--bore", "80", "--stroke", "100", "--plot", p],
                "--plot",
            ),
            (
                vec!["tune", "--bore", "80", "--stroke", "100", "--plot", p],
                "--plot",
            ),
            (
                vec!["disturb", "--bore", "80", "--stroke", "100", "--plot", p],
                "--plot",
            ),
        ] {
            let mut args = args.clone();
            args.extend(["--params", "/nonexistent/params.json"]);
            let err = refused(&args, flag, p);
            if flag == "--csv" || *what != "folder" {
                assert!(err.contains(what), "{err}");
            }
        }
    }
    let t = |p: &Path| std::fs::symlink_metadata(p).unwrap().file_type();
    assert!(t(&fifo).is_fifo());
    assert!(t(&sock).is_socket());
    if made {
        assert!(t(&dev).is_char_device());
    }
    let mut want = vec!["fifo".to_string(), "sock".to_string()];
    if made {
        want.insert(1, "null".into());
    }
    assert_eq!(names(&d), want, "nothing else created");
}

/// Regression: a symlink target was replaced by a regular file. Now the file it points to is
/// replaced (atomically) and the link stays; a dangling link's target is created.
#[test]
fn a_symlink_target_is_written_through() {
    let d = scratch("link");
    std::fs::create_dir(d.join("real")).unwrap();
    std::fs::write(d.join("real/data.csv"), "old").unwrap();
    std::os::unix::fs::symlink("real/data.csv", d.join("link.csv")).unwrap();
    std::os::unix::fs::symlink("real/new.svg", d.join("dangling.svg")).unwrap();
    let link = d.join("link.csv");
    let dangling = d.join("dangling.svg");
    pumpgrind()
        .args(STEP)
        .args(["--csv", link.to_str().unwrap()])
        .args(["--plot", dangling.to_str().unwrap()])
        .assert()
        .success();
    for l in [&link, &dangling] {
        assert!(
            std::fs::symlink_metadata(l)
                .unwrap()
                .file_type()
                .is_symlink()
        );
    }
    let csv = std::fs::read_to_string(d.join("real/data.csv")).unwrap();
    assert!(csv.starts_with("t,"), "{csv:.40}");
    let svg = std::fs::read_to_string(d.join("real/new.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(names(&d), ["dangling.svg", "link.csv", "real"]);
    assert_eq!(names(&d.join("real")), ["data.csv", "new.svg"]);
}

/// Regression: `--csv -` wrote a file named `-`. Now `-` is stdout (CSV, or SVG for `--plot`),
/// and the command's summary goes to stderr so stdout holds only the file.
#[test]
fn dash_is_stdout_and_the_summary_moves_to_stderr() {
    let d = scratch("dash");
    let o = pumpgrind()
        .current_dir(&d)
        .args(STEP)
        .args(["--csv", "-"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    let mut lines = out.lines();
    let head = lines.next().unwrap();
    let cols = head.split(',').count();
    assert!(head.starts_with("t,") && cols >= 2, "{head}");
    let mut rows = 0;
    for l in lines {
        assert_eq!(l.split(',').count(), cols, "not CSV: {l}");
        for c in l.split(',') {
            c.parse::<f64>().unwrap();
        }
        rows += 1;
    }
    assert!(rows > 100);
    assert!(!o.stderr.is_empty(), "the summary is on stderr");
    assert!(names(&d).is_empty(), "no file named -");

    let o = pumpgrind()
        .current_dir(&d)
        .args(["bode", "--bore", "80", "--stroke", "100", "--plot", "-"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let svg = String::from_utf8(o.stdout).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(names(&d).is_empty());
}

/// Regression: `--plot X --csv X` wrote one file over the other. The same file under any
/// spelling (relative, `./`, `..`, a symlink), or stdout twice, is refused before any work.
#[test]
fn the_same_target_twice_is_refused_under_any_spelling() {
    let d = scratch("twice");
    std::fs::create_dir(d.join("sub")).unwrap();
    std::fs::write(d.join("x.svg"), "keep").unwrap();
    std::os::unix::fs::symlink("x.svg", d.join("alias.svg")).unwrap();
    for (plot, csv) in [
        ("x.svg", "x.svg"),
        ("x.svg", "./x.svg"),
        ("sub/../x.svg", "x.svg"),
        ("alias.svg", "x.svg"),
        ("new.svg", "./sub/../new.svg"),
        ("-", "-"),
    ] {
        let o = pumpgrind()
            .current_dir(&d)
            .args(STEP)
            .args(["--plot", plot, "--csv", csv])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{plot} {csv}: {err}");
        assert!(
            err.contains(&format!("--plot {plot}")) && err.contains(&format!("--csv {csv}")),
            "{err}"
        );
    }
    assert_eq!(std::fs::read_to_string(d.join("x.svg")).unwrap(), "keep");
    assert_eq!(names(&d), ["alias.svg", "sub", "x.svg"]);
}

/// Every output path is checked before the work: a missing folder, /proc, a read-only folder
/// (where the mode holds: root ignores it), a path ending in `/`, an unknown plot format.
#[test]
fn unwritable_targets_are_refused_before_any_work() {
    use std::os::unix::fs::PermissionsExt as _;
    let d = scratch("unwritable");
    let ro = d.join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let ro_holds = std::fs::write(ro.join("probe"), "").is_err();
    let _ = std::fs::remove_file(ro.join("probe"));
    let mut cases = vec![
        ("/proc/x.csv".to_string(), "cannot create"),
        ("/nonexistent/x.csv".to_string(), "does not exist"),
        (format!("{}/x.csv/", d.display()), "folder"),
        ("/proc/self/status".to_string(), "read-only"),
    ];
    if ro_holds {
        cases.push((ro.join("x.csv").display().to_string(), "cannot create"));
    }
    for (p, why) in &cases {
        let mut args = STEP.to_vec();
        args.extend(["--csv", p, "--params", "/nonexistent/params.json"]);
        let err = refused(&args, "--csv", p);
        assert!(err.contains(why), "{err}");
    }
    let err = refused(
        &[
            &STEP[..],
            &["--plot", "x.gif", "--params", "/nonexistent/p.json"],
        ]
        .concat(),
        "--plot",
        "x.gif",
    );
    assert!(err.contains(".svg or .png"), "{err}");
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    assert_eq!(names(&d), ["ro"]);
    assert!(names(&ro).is_empty());
}

/// A regular file is replaced whole, keeping its permissions; nothing else is left beside it.
#[test]
fn a_regular_file_is_replaced_atomically() {
    use std::os::unix::fs::PermissionsExt as _;
    let d = scratch("regular");
    let f = d.join("plot.png");
    std::fs::write(&f, "old").unwrap();
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o604)).unwrap();
    pumpgrind()
        .args(STEP)
        .args(["--plot", f.to_str().unwrap()])
        .assert()
        .success();
    let bytes = std::fs::read(&f).unwrap();
    assert!(bytes.starts_with(b"\x89PNG"));
    assert_eq!(
        std::fs::metadata(&f).unwrap().permissions().mode() & 0o777,
        0o604
    );
    assert_eq!(names(&d), ["plot.png"]);
}

/// A write that fails after the work (stdout is a full device) is not bad input: exit 1,
/// one line naming the target. Skipped, visibly, where /dev/full does not exist.
#[test]
fn a_failed_write_exits_1_in_one_line() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("SKIPPED a_failed_write_exits_1_in_one_line: no /dev/full on this system");
        return;
    };
    let o = std::process::Command::new(assert_cmd::cargo::cargo_bin("pumpgrind"))
        .args(STEP)
        .args(["--csv", "-"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: --csv -: cannot write to stdout"),
        "{err}"
    );
}

/// Regression: a command's own text written to a full stdout (`hurwitz ... >/dev/full`) was
/// dropped silently with exit 0. Every command's text is flushed and checked: one line naming
/// standard output, exit 1. Skipped, visibly, where /dev/full does not exist.
#[test]
fn text_to_a_full_stdout_exits_1_in_one_line() {
    if std::fs::metadata("/dev/full").is_err() {
        eprintln!("SKIPPED text_to_a_full_stdout_exits_1_in_one_line: no /dev/full on this system");
        return;
    }
    let cases: [&[&str]; 6] = [
        &["hurwitz", "--poly", "1 2 3"],
        &["params", "--json"],
        &["tf", "--all"],
        &["step", "--bore", "80", "--stroke", "100", "--json"],
        &["step", "--bore", "80", "--stroke", "100"],
        &["--help"],
    ];
    for args in cases {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = std::process::Command::new(assert_cmd::cargo::cargo_bin("pumpgrind"))
            .args(args)
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: writing to standard output: ") && err.contains("os error 28"),
            "{args:?}: {err}"
        );
    }
}

/// Regression: with h2.svg a hard link of h1.svg, `--plot h1.svg --csv h2.svg` was accepted
/// (only the paths were compared) and one output overwrote the other, breaking the link. An
/// existing file is identified by its (device, inode) too: refused, exit 2, both flags named,
/// nothing written.
#[test]
fn two_hard_links_to_one_file_are_refused() {
    use std::os::unix::fs::MetadataExt as _;
    let d = scratch("hardlink");
    std::fs::write(d.join("h1.svg"), "keep").unwrap();
    std::fs::hard_link(d.join("h1.svg"), d.join("h2.svg")).unwrap();
    let o = pumpgrind()
        .current_dir(&d)
        .args(STEP)
        .args(["--plot", "h1.svg", "--csv", "h2.svg"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--plot h1.svg") && err.contains("--csv h2.svg"),
        "{err}"
    );
    let (a, b) = (
        std::fs::metadata(d.join("h1.svg")).unwrap(),
        std::fs::metadata(d.join("h2.svg")).unwrap(),
    );
    assert_eq!(
        (a.dev(), a.ino()),
        (b.dev(), b.ino()),
        "the link was broken"
    );
    assert_eq!(std::fs::read_to_string(d.join("h1.svg")).unwrap(), "keep");
    assert_eq!(names(&d), ["h1.svg", "h2.svg"]);
    // Two different files are still accepted.
    let o = pumpgrind()
        .current_dir(&d)
        .args(STEP)
        .args(["--plot", "new.svg", "--csv", "new.csv"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// An append-only folder (`chattr +a`) lets files be created but not renamed or removed: the
/// step was computed, its rename over the target failed (exit 1), and the full 2.3 MB
/// temporary file stayed beside the probe's (`valve --plot` alike; `report --out` left its
/// working folder). Now refused before any work (exit 2); only the
/// probe's empty file remains, which such a folder keeps whatever is done. Skipped, saying
/// so, where chattr is missing or the file system has no such attribute.
#[test]
fn an_append_only_folder_is_refused_before_any_work() {
    let d = scratch("append-only");
    let made = std::process::Command::new("chattr")
        .arg("+a")
        .arg(&d)
        .status();
    if !made.is_ok_and(|s| s.success()) {
        println!("skipped: chattr +a is not available here (not root, or no such attribute)");
        return;
    }
    let (csv, svg, rep) = (d.join("n.csv"), d.join("v.svg"), d.join("rep"));
    let [csv, svg, rep] = [csv, svg, rep].map(|p| p.display().to_string());
    let mut step = STEP.to_vec();
    step.extend(["--csv", csv.as_str()]);
    let cases: [(Vec<&str>, &str, &str); 3] = [
        (step, "--csv", &csv),
        (vec!["valve", "--plot", &svg], "--plot", &svg),
        // The report's working folder would have stayed beside the target.
        (vec!["report", "--out", &rep], "--out", &rep),
    ];
    let errs: Vec<String> = cases
        .iter()
        .map(|(args, flag, path)| refused(args, flag, path))
        .collect();
    let left = names(&d);
    let _ = std::process::Command::new("chattr")
        .arg("-a")
        .arg(&d)
        .status();
    for err in &errs {
        assert!(err.contains("append-only"), "{err}");
    }
    assert!(
        left.iter().all(|n| n.starts_with(".pumpgrind-probe.")),
        "{left:?}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
