//! `pumpgrind report`: the folder's contents (every file once, counted right), determinism and
//! replacement in place, the refusals (a folder that is not a report, the current folder and
//! its ancestors, unwritable places — all before any work), no working folder left behind
//! (errors, SIGINT/SIGTERM, a previous crash), Table 3's and Fig. 19's numbers against the
//! subcommands' JSON, the HTML checked in pure Rust (every image embedded and decoding) and in
//! headless Chromium where it is installed.
//!
//! The report is generated once per test binary ([`shared`]) and shared by the checks that
//! only read it.

use assert_cmd::Command;
use base64::Engine as _;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pumpgrind-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The default report, generated once: its folder and the `--json` summary.
struct Shared {
    dir: PathBuf,
    summary: Value,
}

fn shared() -> &'static Shared {
    static S: OnceLock<Shared> = OnceLock::new();
    S.get_or_init(|| {
        let dir = scratch("shared").join("report");
        let o = pumpgrind()
            .args(["report", "--json", "--out", dir.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        Shared {
            dir,
            summary: serde_json::from_slice(&o.stdout).unwrap(),
        }
    })
}

/// Every file under `dir`, hidden ones included, sorted.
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

/// The names in `dir` that start with `prefix` (working folders).
fn leftovers(dir: &Path, prefix: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(prefix))
        .collect()
}

/// Assert that `b` holds exactly the files of `a`, byte for byte.
fn assert_same_tree(a: &Path, b: &Path) {
    let fa: Vec<_> = files(a)
        .iter()
        .map(|p| p.strip_prefix(a).unwrap().to_path_buf())
        .collect();
    let fb: Vec<_> = files(b)
        .iter()
        .map(|p| p.strip_prefix(b).unwrap().to_path_buf())
        .collect();
    assert_eq!(fa, fb);
    for p in &fa {
        assert_eq!(
            std::fs::read(a.join(p)).unwrap(),
            std::fs::read(b.join(p)).unwrap(),
            "{}",
            p.display()
        );
    }
}

#[test]
fn writes_a_complete_report() {
    let a = &shared().dir;
    let fa = files(a);
    assert!(fa.iter().any(|p| p.ends_with("report.md")));
    assert!(fa.iter().any(|p| p.ends_with("report.html")));
    let count = |ext: &str| {
        fa.iter()
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .count()
    };
    let (pngs, svgs) = (count("png"), count("svg"));
    assert!(pngs >= 8 && pngs == svgs, "{pngs} PNG, {svgs} SVG");
    assert!(count("csv") >= 8);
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
}

/// Regression: data/fig19_disturbance.csv was written twice (the table, then the figure's
/// points over it) and the summary counted 38 files where 37 existed.
#[test]
fn report_writes_every_file_once_and_counts_the_files_on_disk() {
    let s = shared();
    let listed: Vec<String> = s.summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    let mut unique = listed.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(
        unique.len(),
        listed.len(),
        "a path written twice: {listed:?}"
    );
    let mut on_disk: Vec<String> = files(&s.dir)
        .iter()
        .map(|p| {
            p.strip_prefix(&s.dir)
                .unwrap()
                .to_string_lossy()
                .to_string()
        })
        .collect();
    on_disk.sort();
    assert_eq!(unique, on_disk);
    assert!(listed.iter().any(|f| f == "data/fig19_disturbance.csv"));
    assert!(
        listed
            .iter()
            .any(|f| f == "data/fig19_disturbance_metrics.csv")
    );
}

/// Regression: the header of data/table3_position_pid.csv had a cell with a comma
/// ("t_s, paper Kp (s)") written unquoted, so it read as 12 columns over rows of 11. Every
/// CSV of the report reads back (csv crate, RFC 4180) with as many header cells as cells in
/// each row.
#[test]
fn every_csv_reads_back_with_its_header_as_wide_as_its_rows() {
    let csvs: Vec<PathBuf> = files(&shared().dir)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "csv"))
        .collect();
    assert!(csvs.len() >= 8);
    // Every table and every figure's points under data/ is a .csv (a name without its
    // extension was written as a bare file once).
    for f in files(&shared().dir.join("data")) {
        assert!(
            f.extension().is_some_and(|e| e == "csv"),
            "{} is not a .csv",
            f.display()
        );
    }
    for p in csvs {
        let mut r = csv::ReaderBuilder::new()
            .flexible(true)
            .from_path(&p)
            .unwrap();
        let width = r.headers().unwrap().len();
        assert!(width >= 2, "{}", p.display());
        for (i, rec) in r.records().enumerate() {
            let rec = rec.unwrap();
            assert_eq!(rec.len(), width, "{} row {}: {rec:?}", p.display(), i + 1);
        }
    }
    let table3 =
        std::fs::read_to_string(shared().dir.join("data/table3_position_pid.csv")).unwrap();
    assert!(table3.starts_with("D,d,L,paper Kp (Table 3),\"t_s, paper Kp (s)\",tuned,"));
}

/// Regression: every step response of Fig. 13 was drawn as two points, (0, 0) and
/// (63,879 s, 1): a slow closed-loop mode of negligible amplitude set the trajectory's
/// horizon. Each time-domain series of the figures' data must show its step: hundreds of
/// points, the last within 20 settling times of 4 s (the figures clip at twice the settling).
#[test]
fn time_series_of_the_figures_show_their_steps() {
    for name in [
        "fig13_position_pid_paper",
        "fig14_position_pid_tuned",
        "fig16_17_force_pid_paper",
    ] {
        let p = shared().dir.join(format!("data/{name}.csv"));
        let mut r = csv::Reader::from_path(&p).unwrap();
        let mut series: std::collections::BTreeMap<(String, String), (usize, f64)> =
            Default::default();
        for rec in r.records() {
            let rec = rec.unwrap();
            let x: f64 = rec[2].parse().unwrap();
            let e = series
                .entry((rec[0].to_string(), rec[1].to_string()))
                .or_default();
            e.0 += 1;
            e.1 = e.1.max(x);
        }
        assert!(series.len() >= 4, "{name}");
        for (k, (n, last)) in series {
            assert!(n >= 200, "{name} {k:?}: {n} points");
            assert!(last > 0.5 && last < 80.0, "{name} {k:?}: ends at {last} s");
        }
    }
}

/// A rerun over a previous report replaces it in place with byte-identical files (nothing of
/// the previous folder survives), and removes the working folders a crashed run left.
#[test]
fn rerun_replaces_the_previous_report_byte_identical_and_removes_stale_working_folders() {
    let a = &shared().dir;
    let base = scratch("rerun");
    let b = base.join("report");
    std::fs::create_dir_all(b.join("data")).unwrap();
    // A previous report: the marker, a stale extra file and an edited one.
    std::fs::copy(a.join(".pumpgrind-report"), b.join(".pumpgrind-report")).unwrap();
    std::fs::write(b.join("data/old.csv"), "stale").unwrap();
    std::fs::write(b.join("report.md"), "old").unwrap();
    // Working folders of a crashed run (a process that no longer exists).
    // Above any pid_max Linux allows (2^22).
    let dead = 2_000_000_000u32;
    for what in ["tmp", "old"] {
        let w = base.join(format!(".report.{what}-{dead}"));
        std::fs::create_dir_all(&w).unwrap();
        std::fs::write(w.join("x"), "partial").unwrap();
    }
    let o = pumpgrind()
        .args(["report", "--out", b.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_same_tree(a, &b);
    // The text summary counts the files on disk.
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(&format!("({} files:", files(&b).len())),
        "{text}"
    );
    assert_eq!(leftovers(&base, "."), Vec::<String>::new());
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
    assert_eq!(leftovers(&base, "."), Vec::<String>::new());
}

/// Regression: `report --out .` left `.report.tmp-PID` (≈ 15 MB) behind after the work; the
/// current folder, its ancestors, `/`, unwritable places and files are refused before any
/// work (the output is checked before the parameters file is even read), leaving nothing.
#[test]
fn out_refusals_come_before_any_work_and_leave_nothing() {
    let base = scratch("out");
    let cwd = base.join("a/b");
    std::fs::create_dir_all(&cwd).unwrap();
    std::fs::write(base.join("file"), "x").unwrap();
    let ro = base.join("ro");
    std::fs::create_dir(&ro).unwrap();
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    // Root writes into a read-only folder anyway; test it only where the mode holds.
    let ro_holds = std::fs::write(ro.join("probe"), "").is_err();
    let _ = std::fs::remove_file(ro.join("probe"));
    let mut cases = vec![
        (".".to_string(), "current folder"),
        ("./".to_string(), "current folder"),
        ("..".to_string(), "current folder"),
        (base.join("a").display().to_string(), "current folder"),
        ("../b".to_string(), "current folder"),
        ("/".to_string(), "root folder"),
        ("/proc/rep".to_string(), "cannot create"),
        ("/nonexistent/dir/report".to_string(), "does not exist"),
        (base.join("file").display().to_string(), "not a folder"),
    ];
    if ro_holds {
        cases.push((ro.join("rep").display().to_string(), "cannot create"));
    }
    for (out, why) in &cases {
        let o = pumpgrind()
            .current_dir(&cwd)
            .args([
                "report",
                "--out",
                out,
                "--params",
                "/nonexistent/params.json",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--out {out}: {err}");
        assert!(
            err.lines().count() == 1 && err.contains(&format!("--out {out}:")) && err.contains(why),
            "--out {out}: {err}"
        );
        assert!(!err.contains(".tmp-"), "names the working folder: {err}");
    }
    for d in [&base, &base.join("a"), &cwd] {
        assert_eq!(leftovers(d, "."), Vec::<String>::new(), "{}", d.display());
    }
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// SIGTERM and SIGINT in the middle of a run: the working folder is removed and the exit code
/// is 128 + the signal (143, 130); no report appears.
#[test]
fn signal_mid_run_removes_the_working_folder_and_exits_128_plus_signal() {
    for (sig, code) in [("TERM", 143), ("INT", 130)] {
        let base = scratch(&format!("signal-{sig}"));
        let out = base.join("rep");
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pumpgrind"))
            .args(["report", "--out", out.to_str().unwrap()])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let tmp = base.join(format!(".rep.tmp-{}", child.id()));
        // The working folder exists from the start of the run (it proves the parent
        // writable), long before the report is done.
        let mut seen = false;
        for _ in 0..20_000 {
            if tmp.exists() {
                seen = true;
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(500));
        }
        assert!(seen, "the working folder never appeared");
        let killed = std::process::Command::new("kill")
            .args([&format!("-{sig}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "SIG{sig}: {status:?}");
        assert_eq!(leftovers(&base, "."), Vec::<String>::new(), "SIG{sig}");
        assert!(!out.exists());
    }
}

/// Regression: a params file listing a bore (or a stroke) twice duplicated every cylinder
/// built from it, so the report simulated and plotted each series twice.
#[test]
fn a_bore_or_stroke_listed_twice_builds_each_cylinder_once() {
    let base = scratch("dup");
    let dup = base.join("dup.json");
    std::fs::write(
        &dup,
        r#"{"cylinders": {"bores": [{"bore_mm": 50, "rod_mm": 20}, {"bore_mm": 32, "rod_mm": 12}, {"bore_mm": 50, "rod_mm": 20}],
            "strokes_mm": [100, 80, 100.0]}}"#,
    )
    .unwrap();
    let o = pumpgrind()
        .args(["tf", "--all", "--json", "--params", dup.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    let v: Value = serde_json::from_str(&text).unwrap();
    let list = v["cylinders"].as_array().expect("a list of cylinders");
    assert_eq!(list.len(), 4, "2 bores × 2 strokes: {text}");
    // Two rods for one bore cannot both be Table 2's: refused.
    std::fs::write(
        &dup,
        r#"{"cylinders": {"bores": [{"bore_mm": 50, "rod_mm": 20}, {"bore_mm": 50, "rod_mm": 16}], "strokes_mm": [100]}}"#,
    )
    .unwrap();
    let o = pumpgrind()
        .args(["tf", "--all", "--params", dup.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rod"));
}

/// The rows of the Markdown table whose header starts with `head`.
fn md_table(md: &str, head: &str) -> Vec<Vec<String>> {
    let mut lines = md.lines().skip_while(|l| !l.starts_with(head));
    assert!(lines.next().is_some(), "no table {head}");
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn json_of(args: &[&str]) -> Value {
    let o = pumpgrind().args(args).output().unwrap();
    // `tune --paper` exits 1 when the paper's gains miss a target: the JSON is still complete.
    assert!(
        matches!(o.status.code(), Some(0 | 1)),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn num(cell: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|_| panic!("{cell:?} is not a number"))
}

/// Whether `cell` is `x` printed with `decimals` decimals.
fn close(cell: &str, x: f64, decimals: i32) -> bool {
    (num(cell) - x).abs() <= 0.51 * 10f64.powi(-decimals)
}

/// The gain after `name = ` in a controller cell such as `PI: Kp = 9.075, Ki = 0.3630`.
fn gain(cell: &str, name: &str) -> f64 {
    let rest = cell
        .split(&format!("{name} = "))
        .nth(1)
        .unwrap_or_else(|| panic!("{cell:?} has no {name}"));
    num(rest.split([',', ' ']).next().unwrap())
}

/// Table 3 in the report holds the numbers `tune --json` (tuned PI) and `tune --paper --json`
/// (the paper's Table 3 gains) compute for every cylinder.
#[test]
fn table3_numbers_match_tune_json() {
    let md = std::fs::read_to_string(shared().dir.join("report.md")).unwrap();
    let rows = md_table(&md, "| D | d | L | paper Kp (Table 3)");
    assert_eq!(rows.len(), 16);
    let tuned = json_of(&["tune", "--json"]);
    let paper = json_of(&["tune", "--paper", "--json"]);
    let find = |v: &Value, d: f64, l: f64, source: Option<&str>| -> Option<Value> {
        v["results"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| {
                r["bore_mm"] == d
                    && r["stroke_mm"] == l
                    && source.is_none_or(|s| r["paper"]["source"] == s)
            })
            .cloned()
    };
    let mut paper_rows = 0;
    for row in &rows {
        let (d, l) = (num(&row[0]), num(&row[2]));
        let t = find(&tuned, d, l, None).unwrap_or_else(|| panic!("tune has no D={d} L={l}"));
        assert_eq!(row[1], format!("{}", t["rod_mm"].as_f64().unwrap()));
        let si = &t["step_info"];
        assert!(
            close(&row[6], si["settling_time"].as_f64().unwrap(), 4),
            "{row:?}"
        );
        assert!(
            close(&row[7], si["overshoot"].as_f64().unwrap(), 4),
            "{row:?}"
        );
        assert!(
            close(&row[8], t["margins"]["phase_margin"].as_f64().unwrap(), 4),
            "{row:?}"
        );
        assert!(
            close(&row[9], t["margins"]["gain_margin_db"].as_f64().unwrap(), 4),
            "{row:?}"
        );
        for (name, key) in [("Kp", "kp"), ("Ki", "ki")] {
            let want = t["pid"][key].as_f64().unwrap();
            assert!(
                (gain(&row[5], name) - want).abs() <= 5e-4 * want.abs(),
                "{name}: {row:?} vs {want}"
            );
        }
        assert_eq!(row[10] == "met", t["met"] == true, "{row:?}");
        match find(&paper, d, l, Some("Table 3")) {
            Some(p) => {
                paper_rows += 1;
                assert_eq!(num(&row[3]), p["pid"]["kp"].as_f64().unwrap(), "{row:?}");
                assert!(
                    close(
                        &row[4],
                        p["step_info"]["settling_time"].as_f64().unwrap(),
                        4
                    ),
                    "{row:?}"
                );
            }
            None => assert_eq!((row[3].as_str(), row[4].as_str()), ("(lost)", "—")),
        }
    }
    assert_eq!(
        paper_rows, 8,
        "Table 3 keeps the rows for L = 100 and 80 mm"
    );
}

/// Fig. 19's table in the report holds the numbers `disturb --json` computes for the same
/// scenario (D = 80, L = 100, the paper's force PID, Eq. 27: `--contact none`).
#[test]
fn fig19_numbers_match_disturb_json() {
    let md = std::fs::read_to_string(shared().dir.join("report.md")).unwrap();
    let rows = md_table(&md, "| case | average error (%)");
    let v = json_of(&[
        "disturb",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--contact",
        "none",
        "--json",
    ]);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(cases.len(), 3);
    for (row, c) in rows.iter().zip(cases) {
        let label = c["label"].as_str().unwrap();
        assert_eq!(
            label.starts_with("without PID"),
            row[0].starts_with("without PID"),
            "{row:?} vs {label}"
        );
        assert_eq!(
            label.ends_with("without disturbance"),
            row[0].ends_with("without disturbance")
        );
        assert!(
            close(&row[1], c["average_error_pct"].as_f64().unwrap(), 4),
            "{row:?}"
        );
        assert_eq!(num(&row[2]), c["paper_average_error_pct"].as_f64().unwrap());
        assert!(
            close(&row[3], c["peak_error_pct"].as_f64().unwrap(), 2),
            "{row:?}"
        );
        let rec: Vec<f64> = c["recovery_times"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let cells: Vec<&str> = row
            .get(4)
            .map(|s| s.split(" / ").filter(|s| !s.is_empty()).collect())
            .unwrap_or_default();
        assert_eq!(cells.len(), rec.len(), "{row:?}");
        for (cell, r) in cells.iter().zip(&rec) {
            assert!(close(cell, *r, 3), "{row:?}");
        }
    }
}

/// The pure-Rust check of the HTML, which always runs: parsed with an HTML5 tokenizer, every
/// `<img>` is embedded as a data URI whose bytes are figures/STEM.png (the figure's id), and
/// decode as PNG; its SVG twin parses as XML with the same size; no figure is missing.
#[test]
fn html_embeds_every_figure_and_each_image_decodes() {
    use html5gum::{Token, Tokenizer};
    let dir = &shared().dir;
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let mut figure_id: Option<String> = None;
    let mut seen = Vec::new();
    for token in Tokenizer::new(html.as_str()) {
        let Ok(Token::StartTag(tag)) = token else {
            continue;
        };
        let name = String::from_utf8_lossy(&tag.name).to_string();
        let attr = |k: &str| {
            tag.attributes
                .get(k.as_bytes())
                .map(|v| String::from_utf8_lossy(v).to_string())
        };
        assert!(
            !(matches!(name.as_str(), "link" | "iframe" | "object" | "embed")
                || (name == "script" && attr("src").is_some())),
            "external resource <{name}>"
        );
        if name == "figure" {
            figure_id = attr("id");
        }
        if name != "img" {
            continue;
        }
        let stem = figure_id
            .take()
            .expect("every <img> sits in a <figure id=STEM>");
        let src = attr("src").expect("an <img> has a src");
        let b64 = src
            .strip_prefix("data:image/png;base64,")
            .unwrap_or_else(|| panic!("{stem}: not an embedded PNG: {:.40}", src));
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
        let file = std::fs::read(dir.join(format!("figures/{stem}.png"))).unwrap();
        assert_eq!(bytes.len(), file.len(), "{stem}: size");
        assert_eq!(bytes, file, "{stem}: bytes");
        let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
            .read_info()
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let frame = reader
            .next_frame(&mut buf)
            .unwrap_or_else(|e| panic!("{stem}: {e}"));
        assert!(frame.width > 100 && frame.height > 100);
        assert!(buf.iter().any(|&p| p != buf[0]), "{stem}: a blank image");
        let svg = std::fs::read_to_string(dir.join(format!("figures/{stem}.svg"))).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg");
        assert_eq!(
            root.attribute("width"),
            Some(frame.width.to_string().as_str())
        );
        assert_eq!(
            root.attribute("height"),
            Some(frame.height.to_string().as_str())
        );
        assert!(root.descendants().filter(|n| n.is_element()).count() > 20);
        seen.push(stem);
    }
    let mut pngs: Vec<String> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter_map(|n| n.strip_suffix(".png").map(str::to_string))
        .collect();
    pngs.sort();
    seen.sort();
    assert!(seen.len() >= 8);
    assert_eq!(seen, pngs, "every figure appears once in the HTML");
}

/// Chromium from Debian's package (`.ci/run` installs it).
fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

/// Headless Chromium loads the page and decodes every image. Without Chromium the test says
/// so and passes, except under CI=true (`.ci/run` installs Chromium): there its absence fails.
#[test]
fn html_renders_in_headless_chromium_with_every_image_loaded() {
    let Some(browser) = chromium() else {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("Chromium not found under CI=true: .ci/run installs Debian's `chromium`");
        }
        let line = "SKIPPED html_renders_in_headless_chromium_with_every_image_loaded: Chromium not found (/usr/bin/chromium); install Debian's `chromium` to run it (the pure-Rust HTML check ran)";
        // libtest captures `eprintln!` of a passing test; the handle itself is not captured,
        // so the line shows in the normal `cargo test` output.
        eprintln!("{line}");
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), "{line}");
        return;
    };
    let dir = &shared().dir;
    let base = scratch("browser");
    // A copy of the page with a probe that records how many images decoded.
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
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

/// The section through the contact holds the settling times `step --loop force --json`
/// computes (default contact) and Fig. 19's errors of `disturb --json`; the comparison table
/// carries the force rows through the contact beside Eq. 27's.
#[test]
fn contact_section_matches_step_and_disturb() {
    let md = std::fs::read_to_string(shared().dir.join("report.md")).unwrap();
    let rows = md_table(
        &md,
        "| D | d | L | force t_s (s) | overshoot (%) | verdict |",
    );
    assert_eq!(rows.len(), 16);
    for row in rows.iter().filter(|r| r[0] == "80" || r[0] == "50") {
        let v = json_of(&[
            "step", "--bore", &row[0], "--stroke", &row[2], "--loop", "force", "--json",
        ]);
        let ts = &v["cases"][0]["step_info"]["settling_time"];
        match ts.as_f64() {
            Some(t) => assert!(close(&row[3], t, 4), "{row:?} vs {t}"),
            None => assert_eq!(row[5], "does not settle (unstable)", "{row:?}"),
        }
    }
    let f19 = md_table(&md, "| case | average error through the contact (%)");
    let v = json_of(&["disturb", "--bore", "80", "--stroke", "100", "--json"]);
    for (row, c) in f19.iter().zip(v["cases"].as_array().unwrap()) {
        assert!(
            close(&row[1], c["average_error_pct"].as_f64().unwrap(), 4),
            "{row:?}"
        );
    }
    assert_eq!(f19.len(), 3);
    assert!(md.contains("| force transition without PID, D = 80, L = 100, through the contact (Fig. 9–10) | ≈0.3 s, with impact and oscillation | 0.3154 |"));
}

/// The "linear design vs physical system" section holds what `simulate --json` computes for
/// the same runs (D = 80/L = 100, tuned PI; position 1 mm with the sweep, force 10 N), and
/// its sweep table lists the command's amplitudes and differences.
#[test]
fn physical_section_matches_simulate_json() {
    let md = std::fs::read_to_string(shared().dir.join("report.md")).unwrap();
    let rows = md_table(&md, "| loop | model | PI Kp, Ki |");
    assert_eq!(rows.len(), 4, "{rows:?}");
    let pos = json_of(&[
        "simulate", "--bore", "80", "--stroke", "100", "--step", "1mm", "--json",
    ]);
    let frc = json_of(&[
        "simulate",
        "--bore",
        "80",
        "--stroke",
        "100",
        "--loop",
        "force",
        "--step",
        "10N",
        "--no-sweep",
        "--json",
    ]);
    for (loop_, v, rows) in [
        ("position", &pos, &rows[0..2]),
        ("force", &frc, &rows[2..4]),
    ] {
        for (row, c) in rows.iter().zip(v["cases"].as_array().unwrap()) {
            assert_eq!(
                (row[0].as_str(), row[1].as_str()),
                (loop_, c["model"].as_str().unwrap())
            );
            let m = &c["step_info"];
            for (cell, key) in [(3, "rise_time"), (4, "settling_time"), (5, "overshoot")] {
                let x = m[key].as_f64().unwrap();
                assert!(close(&row[cell], x, 4), "{loop_} {key}: {row:?} vs {x}");
            }
        }
    }
    let sweep = md_table(&md, "| step (mm) | linear settling (s) |");
    let want = pos["amplitude_sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), want.len());
    assert!(sweep.len() >= 8);
    for (row, w) in sweep.iter().zip(want) {
        assert!(
            close(&row[0], w["amplitude_mm"].as_f64().unwrap(), 4),
            "{row:?}"
        );
        assert!(
            close(&row[3], 100.0 * w["difference"].as_f64().unwrap(), 3),
            "{row:?}"
        );
    }
    assert!(shared().dir.join("figures/amplitude_sweep.svg").is_file());
}

/// Table 3's tuned PIs on the nonlinear plant (the report's "physical" section): one row per
/// bore at L = 100 mm; the design's settling time is `tune`'s for that cylinder, and the
/// nonlinear settling time the one `simulate` gives with `tune`'s gains (full precision)
/// over four design settling times (at least 2 s).
#[test]
fn table3_rows_on_the_nonlinear_plant_match_tune_and_simulate() {
    let md = std::fs::read_to_string(shared().dir.join("report.md")).unwrap();
    let rows = md_table(
        &md,
        "| D (mm) | d (mm) | L (mm) | PI Kp, Ki | design settling (s) |",
    );
    assert_eq!(rows.len(), 4, "{rows:?}");
    for row in &rows {
        assert_eq!(row[2], "100");
        let (d, l) = (row[0].as_str(), "100");
        let t = json_of(&["tune", "--bore", d, "--stroke", l, "--json"]);
        let r = &t["results"][0];
        let ts = r["step_info"]["settling_time"].as_f64().unwrap();
        assert!(close(&row[4], ts, 4), "{row:?} vs {ts}");
        let pid = format!(
            "{},{},0",
            r["pid"]["kp"].as_f64().unwrap(),
            r["pid"]["ki"].as_f64().unwrap()
        );
        let horizon = format!("{}s", (4.0 * ts).max(2.0));
        let s = json_of(&[
            "simulate",
            "--bore",
            d,
            "--stroke",
            l,
            "--pid",
            &pid,
            "--t-final",
            &horizon,
            "--no-sweep",
            "--json",
        ]);
        let nl = &s["cases"][1]["step_info"];
        match nl["settling_time"].as_f64() {
            Some(x) => {
                assert!(close(&row[6], x, 4), "{row:?} vs {x}");
                assert_eq!(row[8], "yes");
                assert!(close(&row[7], 100.0 * (x - ts).abs() / ts, 2), "{row:?}");
            }
            None => assert_eq!((row[6].as_str(), row[8].as_str()), ("—", "no")),
        }
        let lin = s["cases"][0]["step_info"]["settling_time"].as_f64();
        assert_eq!(row[5], lin.map_or("—".into(), |x| format!("{x:.4}")));
    }
}

/// The sizing section holds what `size` computes for the Eq. 1 example (ratio 2) over the
/// report's cylinders — load factor, verdict and the chosen valve of each — and the valve
/// table the gains of `valve --json` under both laws.
#[test]
fn sizing_and_valve_sections_match_size_and_valve_json() {
    let md = std::fs::read_to_string(shared().dir.join("report.md")).unwrap();
    let rows = md_table(&md, "| D (mm) | d (mm) | L (mm) | F_th (N) | η |");
    let size = json_of(&[
        "size",
        "--depth-mm",
        "0.02",
        "--feed-m-min",
        "1.5",
        "--speed-m-min",
        "30",
        "--ratio",
        "2",
        "--json",
    ]);
    let cyl = size["cylinders"].as_array().unwrap();
    assert_eq!(rows.len(), cyl.len());
    assert_eq!(rows.len(), 16);
    for (row, c) in rows.iter().zip(cyl) {
        assert_eq!(num(&row[0]), c["bore_mm"].as_f64().unwrap());
        assert_eq!(num(&row[2]), c["stroke_mm"].as_f64().unwrap());
        assert!(
            close(&row[4], c["load_factor"].as_f64().unwrap(), 3),
            "{row:?}"
        );
        let valve = c["valve"]["name"].as_str().unwrap_or("—");
        assert_eq!(row[13], valve, "{row:?}");
        assert_eq!(row[14], if c["ok"] == true { "ok" } else { "fails" });
    }
    let rec = &size["recommended"];
    assert!(md.contains(&format!(
        "Recommended: D = {} mm, d = {} mm, L = {} mm",
        rec["bore_mm"].as_f64().unwrap(),
        rec["rod_mm"].as_f64().unwrap(),
        rec["stroke_mm"].as_f64().unwrap()
    )));
    let valve = json_of(&["valve", "--json"]);
    let laws = md_table(&md, "| law | b | laminar above |");
    assert_eq!(laws.len(), 2);
    for (row, law) in laws.iter().zip(["sanville", "iso6358"]) {
        assert_eq!(row[0], law);
        let g = &valve[law]["gains"];
        for (cell, key) in [(&row[4], "k1"), (&row[6], "k3")] {
            let printed = num(cell.split(' ').next().unwrap());
            let x = g[key].as_f64().unwrap();
            assert!(
                (printed - x).abs() <= 6e-5 * x.abs(),
                "{law} {key}: {cell} vs {x}"
            );
        }
    }
    assert!(shared().dir.join("figures/valve_flow.svg").is_file());
}
