//! `pumpgrind report`: the folder's contents, determinism, the refusal to overwrite a folder
//! that is not a report, and the HTML rendered in headless Chromium with every image loaded.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumpgrind-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn report(out: &Path) {
    pumpgrind()
        .args(["report", "--out", out.to_str().unwrap()])
        .assert()
        .success();
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn writes_a_complete_deterministic_report() {
    let base = scratch("det");
    let (a, b) = (base.join("a"), base.join("b"));
    report(&a);
    report(&b);
    let fa = files(&a);
    assert!(fa.iter().any(|p| p.ends_with("report.md")));
    assert!(fa.iter().any(|p| p.ends_with("report.html")));
    let pngs = fa
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .count();
    let svgs = fa
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .count();
    assert!(pngs >= 8 && pngs == svgs, "{pngs} PNG, {svgs} SVG");
    assert!(
        fa.iter()
            .filter(|p| p.extension().is_some_and(|e| e == "csv"))
            .count()
            >= 8
    );
    // Byte-identical reruns.
    for p in &fa {
        let q = b.join(p.strip_prefix(&a).unwrap());
        assert_eq!(
            std::fs::read(p).unwrap(),
            std::fs::read(&q).unwrap(),
            "{}",
            p.display()
        );
    }
    let md = std::fs::read_to_string(a.join("report.md")).unwrap();
    for needle in [
        "Table 1",
        "Table 2",
        "Eq. 27",
        "Hurwitz",
        "Fig. 7",
        "Fig. 13",
        "Table 3",
        "Fig. 16",
        "Fig. 18",
        "Table 4",
        "Fig. 19",
        "Paper vs pumpgrind",
        "erratum 9",
        "f_min",
        "K_crit",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle}");
    }
    let html = std::fs::read_to_string(a.join("report.html")).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "no network resources"
    );
    assert_eq!(html.matches("data:image/png;base64,").count(), pngs);
    // A rerun replaces the previous report in place.
    report(&a);
}

#[test]
fn refuses_a_folder_that_is_not_a_report() {
    let base = scratch("refuse");
    let out = base.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "keep me").unwrap();
    let o = pumpgrind()
        .args(["report", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "keep me"
    );
    pumpgrind()
        .args(["report", "--force", "--out", out.to_str().unwrap()])
        .assert()
        .success();
    assert!(out.join("report.html").exists() && !out.join("notes.txt").exists());
    // A missing parent: exit 2 and nothing written.
    let o = pumpgrind()
        .args(["report", "--out", "/nonexistent/dir/report"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    // Bad parameters: exit 2 and the previous report is left as it was.
    let before = std::fs::read(out.join("report.md")).unwrap();
    let bad = base.join("bad.json");
    std::fs::write(&bad, r#"{"load_mass_kg": -1}"#).unwrap();
    let o = pumpgrind()
        .args([
            "report",
            "--out",
            out.to_str().unwrap(),
            "--params",
            bad.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(out.join("report.md")).unwrap(), before);
    let leftovers: Vec<_> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(
        leftovers.is_empty(),
        "temporary folders left: {leftovers:?}"
    );
}

/// Chromium from Debian's package (`.ci/run` installs it).
fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

#[test]
fn html_renders_in_headless_chromium_with_every_image_loaded() {
    let Some(browser) = chromium() else {
        if std::env::var_os("PUMPGRIND_SKIP_BROWSER").is_some() {
            return;
        }
        panic!(
            "Chromium not found (install Debian's `chromium`, as .ci/run does, or set PUMPGRIND_SKIP_BROWSER=1)"
        );
    };
    let base = scratch("browser");
    let out = base.join("report");
    report(&out);
    // A copy of the page with a probe that records how many images decoded.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let probe = "<script>addEventListener('load',()=>{const i=[...document.images];\
        document.body.setAttribute('data-images',i.filter(x=>x.complete&&x.naturalWidth>0).length+'/'+i.length)})</script></body>";
    let page = base.join("probe.html");
    std::fs::write(&page, html.replace("</body>", probe)).unwrap();
    let profile = base.join("profile");
    let o = std::process::Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&o.stdout);
    let n = html.matches("<img ").count();
    assert!(n >= 8);
    let want = format!("data-images=\"{n}/{n}\"");
    assert!(
        dom.contains(&want),
        "expected {want}; chromium stderr: {}",
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .take(5)
            .collect::<Vec<_>>()
            .join(" | ")
    );
}
