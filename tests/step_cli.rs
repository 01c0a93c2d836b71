//! `pumpgrind step`: JSON contract, plots (PNG decodes and is not blank, SVG deterministic),
//! CSV, and the bad inputs.

use assert_cmd::Command;
use serde_json::Value;

fn pumpgrind() -> Command {
    Command::cargo_bin("pumpgrind").expect("binary builds")
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("pumpgrind-step-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(args: &[&str]) -> Value {
    let out = pumpgrind().args(args).arg("--json").assert().success();
    serde_json::from_slice(&out.get_output().stdout).unwrap()
}

fn bad(args: &[&str], needles: &[&str]) {
    let out = pumpgrind().args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    for n in needles {
        assert!(err.contains(n), "{err:?} lacks {n:?}");
    }
}

#[test]
fn cylinder_json_contract() {
    let v = json(&["step", "--bore", "32", "--stroke", "100"]);
    let c = &v["cases"][0];
    for key in [
        "label",
        "num",
        "den",
        "step_info",
        "bore_mm",
        "rod_mm",
        "stroke_mm",
        "loop",
    ] {
        assert!(c.get(key).is_some(), "{key}");
    }
    let i = &c["step_info"];
    for key in [
        "rise_time",
        "settling_time",
        "settling_min",
        "settling_max",
        "overshoot",
        "undershoot",
        "peak",
        "peak_time",
        "steady_state",
        "settled",
    ] {
        assert!(i.get(key).is_some(), "{key}");
    }
    assert_eq!(c["loop"], "position");
    assert_eq!(i["settled"], true);
    // docs/paper.md, cross-checks: 3.191 s.
    assert!((i["settling_time"].as_f64().unwrap() - 3.191).abs() < 1e-3);
    let v = json(&["step", "--all"]);
    assert_eq!(v["cases"].as_array().unwrap().len(), 16);
}

#[test]
fn open_loop_integrates_and_says_so() {
    let v = json(&["step", "--bore", "80", "--stroke", "100", "--open"]);
    let i = &v["cases"][0]["step_info"];
    assert_eq!(i["settled"], false);
    assert_eq!(i["not_settled"], "integrating");
    assert_eq!(i["steady_state"], "inf");
    assert!(i["settling_time"].is_null() && i["rise_time"].is_null());
    let out = pumpgrind()
        .args(["step", "--num", "1", "--den", "1 -1"])
        .assert()
        .success();
    assert!(String::from_utf8_lossy(&out.get_output().stdout).contains("unstable"));
}

#[test]
fn png_plot_decodes_and_is_not_blank() {
    let p = dir().join("one.png");
    pumpgrind()
        .args([
            "step",
            "--bore",
            "80",
            "--stroke",
            "100",
            "--plot",
            p.to_str().unwrap(),
        ])
        .assert()
        .success();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&p).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let (w, h) = (info.width as usize, info.height as usize);
    let bpp = info.line_size / w;
    assert!(w >= 600 && h >= 400);
    // In the middle of the plot area there must be coloured (curve) pixels and dark (text or
    // axis) pixels somewhere: not blank, and fonts rendered.
    let px =
        |x: usize, y: usize| &buf[y * info.line_size + x * bpp..y * info.line_size + x * bpp + 3];
    let mut coloured = 0;
    let mut dark = 0;
    for y in 0..h {
        for x in 0..w {
            let p = px(x, y);
            let (r, g, b) = (p[0] as i32, p[1] as i32, p[2] as i32);
            if (r - g).abs() > 60 || (g - b).abs() > 60 || (r - b).abs() > 60 {
                if x > w / 10 && x < w * 9 / 10 && y > h / 10 && y < h * 9 / 10 {
                    coloured += 1;
                }
            } else if r < 80 && g < 80 && b < 80 {
                dark += 1;
            }
        }
    }
    assert!(coloured > 500, "curve pixels: {coloured}");
    assert!(dark > 500, "text/axis pixels: {dark}");
}

#[test]
fn svg_plot_is_deterministic_and_labelled() {
    let d = dir();
    let (a, b) = (d.join("a.svg"), d.join("b.svg"));
    for p in [&a, &b] {
        pumpgrind()
            .args(["step", "--all", "--plot", p.to_str().unwrap()])
            .assert()
            .success();
    }
    let sa = std::fs::read_to_string(&a).unwrap();
    assert_eq!(sa, std::fs::read_to_string(&b).unwrap());
    assert!(sa.starts_with("<svg") || sa.starts_with("<?xml"));
    assert!(sa.trim_end().ends_with("</svg>"));
    for needle in ["D = 80 mm", "L = 25 mm", "time t (s)", "band"] {
        assert!(sa.contains(needle), "{needle}");
    }
}

#[test]
fn csv_has_a_header_and_the_samples() {
    let p = dir().join("r.csv");
    pumpgrind()
        .args([
            "step",
            "--num",
            "1",
            "--den",
            "1 1",
            "--samples",
            "101",
            "--t-final",
            "5s",
        ])
        .args(["--csv", p.to_str().unwrap()])
        .assert()
        .success();
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,y,u"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101);
    let last = &rows[100];
    assert!((last[0] - 5.0).abs() < 1e-12);
    assert!((last[1] - (1.0 - (-5.0f64).exp())).abs() < 1e-12);
    assert_eq!(last[2], 1.0);
}

/// Several cases: a quoted `case` column first (names quoted, numbers not: the csv crate's
/// NonNumeric style), 11 rows for each of the 16 cylinders of Table 2, each from rest at
/// t = 0 under the unit step; the file reads back as RFC 4180 CSV.
#[test]
fn csv_of_several_cases_quotes_the_case_names() {
    let p = dir().join("all.csv");
    pumpgrind()
        .args(["step", "--all", "--samples", "11", "--t-final", "1s"])
        .args(["--csv", p.to_str().unwrap()])
        .assert()
        .success();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.starts_with("case,t,y,u\n\"D=80 L=100\",0e0,0e0,1e0\n"));
    let mut r = csv::Reader::from_path(&p).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 16 * 11);
    for (i, row) in rows.iter().enumerate() {
        assert!(
            row[0].starts_with("D=") && row[0].contains(" L="),
            "{row:?}"
        );
        let t: f64 = row[1].parse().unwrap();
        assert!((t - (i % 11) as f64 * 0.1).abs() < 1e-12, "{row:?}");
        assert_eq!(&row[3], "1e0");
        if i % 11 == 0 {
            assert_eq!(&row[2], "0e0");
        }
    }
    for line in text.lines().skip(1) {
        assert!(line.starts_with("\"D="), "{line}");
    }
}

#[test]
fn bad_inputs() {
    bad(
        &["step", "--num", "1", "--den", "1 1", "--t-final", "0s"],
        &["--t-final", "> 0"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--t-final", "-2s"],
        &["--t-final"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--t-final", "soon"],
        &["--t-final", "duration"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--settle-band", "60%"],
        &["--settle-band", "[1e-12, 0.5)"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--settle-band", "0"],
        &["--settle-band"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--samples", "1"],
        &["--samples", "[2, 2e7]"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--samples", "1e9"],
        &["--samples", "memory"],
    );
    bad(&["step", "--num", "1 0 0", "--den", "1 1"], &["improper"]);
    bad(
        &[
            "step",
            "--num",
            "1",
            "--den",
            "1 1",
            "--plot",
            "/nonexistent/dir/x.png",
        ],
        &["--plot", "does not exist"],
    );
    bad(
        &["step", "--num", "1", "--den", "1 1", "--plot", "x.jpg"],
        &["--plot", ".svg or .png"],
    );
    bad(
        &[
            "step",
            "--num",
            "1",
            "--den",
            "1 1",
            "--csv",
            "/nonexistent/r.csv",
        ],
        &["--csv", "does not exist"],
    );
    bad(&["step"], &["--bore", "--all"]);
    assert!(!std::path::Path::new("x.jpg").exists());
}

#[test]
fn loop_signals_error_and_valve_voltage() {
    // With the unit controller of the paper's loop, u = e: both start at the step (1) and
    // settle to 0 exactly when y settles to 1 (type-1 loop).
    let y = json(&["step", "--bore", "50", "--stroke", "80"]);
    for out in ["e", "u"] {
        let v = json(&["step", "--bore", "50", "--stroke", "80", "--output", out]);
        let i = &v["cases"][0]["step_info"];
        assert_eq!(i["steady_state"].as_f64(), Some(0.0), "{out}");
        assert_eq!(i["peak"].as_f64(), Some(1.0), "{out}");
        let ts = i["settling_time"].as_f64().unwrap();
        let ts_y = y["cases"][0]["step_info"]["settling_time"]
            .as_f64()
            .unwrap();
        assert!((ts - ts_y).abs() < 1e-9 * ts_y, "{out}: {ts} vs {ts_y}");
    }
    bad(
        &[
            "step", "--bore", "50", "--stroke", "80", "--open", "--output", "u",
        ],
        &["--output"],
    );
}

#[test]
fn extreme_inputs_answer_or_refuse_in_one_line() {
    // Issue 9 §3: sample budgets, refused before anything is allocated.
    bad(
        &["step", "--all", "--samples", "1e8"],
        &["--samples = 1e8", "accepted: [2, 2e7]"],
    );
    bad(
        &["step", "--all", "--samples", "2e6"],
        &["16 cases", "budget of 20000000", "[2, 1250000]"],
    );
    // amplitude × response overflows: refused with the range.
    bad(
        &["step", "--num", "2", "--den", "1 1", "--amplitude", "1e308"],
        &["amplitude", "8.988e307"],
    );
    let cases: [&[&str]; 2] = [
        &["step", "--all", "--samples", "1e8"],
        &["step", "--num", "2", "--den", "1 1"],
    ];
    for args in cases {
        let out = pumpgrind()
            .args(args)
            .args(["--amplitude", "1e308"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    }
    // A time constant of 1e-200 s (hung > 10 min) and a stiff ζ = 5e5 loop both answer.
    let v = json(&["step", "--num", "1", "--den", "1e-200 1"]);
    let i = &v["cases"][0]["step_info"];
    let rise = i["rise_time"].as_f64().unwrap();
    assert!((rise / (9f64.ln() * 1e-200) - 1.0).abs() < 1e-9, "{i}");
    let v = json(&["step", "--num", "1", "--den", "1 1e6 1"]);
    let i = &v["cases"][0]["step_info"];
    assert_eq!(i["settled"], true, "{i}");
    assert_eq!(i["settling_max"].as_f64(), Some(1.0));
}

#[test]
fn heavy_viscous_damping_settles_in_every_loop() {
    // viscous_damping_n_s_per_m = 1e6: all 16 position loops said "too lightly damped".
    let dir = dir();
    let p = dir.join("visc.json");
    std::fs::write(
        &p,
        r#"{"parameters": {"viscous_damping_n_s_per_m": {"value": 1e6}}}"#,
    )
    .unwrap();
    let v = json(&["step", "--all", "--params", p.to_str().unwrap()]);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 16);
    for c in cases {
        assert_eq!(c["step_info"]["settled"], true, "{c}");
        assert!(c["step_info"]["settling_time"].as_f64().unwrap() > 0.0);
    }
}

/// The time axis of `step --plot` is the horizon asked for: with `--t-final` the plot showed
/// its own window (twice the settling time, 5.83 s for 1/(s + 1)²): a 3-s horizon on an axis
/// to 6 s, 100 s on one to 12 s (118 of 1001 samples drawn), 1e10 s with no curve at all. The
/// axis's tick labels (after the y ticks 0.0 … 1.0) now end at the horizon, and the curve has
/// every sample; the settling-time marker is drawn only inside it.
#[test]
fn the_plot_shows_the_horizon_asked_for() {
    let d = dir();
    for (t, last, marker) in [
        ("3s", "3.0", false),
        ("100s", "100", true),
        ("1e10s", "1e10", true),
    ] {
        let p = d.join(format!("horizon-{t}.svg"));
        pumpgrind()
            .args(["step", "--num", "1", "--den", "1 2 1", "--t-final", t])
            .args(["--plot", p.to_str().unwrap()])
            .assert()
            .success();
        let svg = std::fs::read_to_string(&p).unwrap().replace('\n', "");
        let texts: Vec<&str> = svg
            .split("</text>")
            .filter_map(|s| s.rsplit('>').next())
            .collect();
        let band = texts.iter().position(|s| s.contains("band")).unwrap();
        assert_eq!(texts[band - 1], last, "{t}: {texts:?}");
        assert_eq!(texts.iter().any(|s| s.starts_with("t_s = ")), marker, "{t}");
        // The curve (the first series colour) reaches the last tick: its rightmost point is
        // at that label's x (the old plot stopped at twice the settling time).
        let chunk = svg.split("</text>").nth(band - 1).unwrap();
        let tick_x: f64 = attr(chunk.rsplit("<text").next().unwrap(), "x");
        let curve = svg.split("stroke=\"#1F77B4\"").nth(1).unwrap();
        let points = curve
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let right = points
            .split_whitespace()
            .map(|p| p.split(',').next().unwrap().parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        assert!(
            (right - tick_x).abs() <= 2.0,
            "{t}: curve ends at {right}, axis at {tick_x}"
        );
    }
}

/// The number of attribute `name` in an SVG tag's text.
fn attr(tag: &str, name: &str) -> f64 {
    let key = format!(" {name}=\"");
    let v = tag.split(&key).nth(1).unwrap().split('"').next().unwrap();
    v.parse().unwrap()
}
