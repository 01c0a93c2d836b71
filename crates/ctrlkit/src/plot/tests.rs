//! Unit tests of the plotting module: SVG and PNG output, edge-case data,
//! ranges and tick labels, error reporting and clipping.

use super::axis::{Axis, auto_linear, auto_log};
use super::series::clip_polyline;
use super::*;

fn step_data(zeta: f64, wn: f64, n: usize, t_end: f64) -> (Vec<f64>, Vec<f64>) {
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let t: Vec<f64> = (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect();
    let y = t
        .iter()
        .map(|&t| {
            1.0 - (-zeta * wn * t).exp()
                * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
        })
        .collect();
    (t, y)
}

fn bode_data(zeta: f64) -> (Vec<f64>, Vec<f64>) {
    let w: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 399.0))
        .collect();
    let m = w
        .iter()
        .map(|&w| {
            let re = 1.0 - w * w;
            let im = 2.0 * zeta * w;
            -10.0 * (re * re + im * im).log10()
        })
        .collect();
    (w, m)
}

fn series(label: &str, (x, y): (Vec<f64>, Vec<f64>), dashed: bool) -> Series {
    Series {
        label: label.to_string(),
        x,
        y,
        dashed,
    }
}

fn two_panel() -> Figure {
    let step_panel = Panel {
        title: "Closed-loop step response".into(),
        x_label: "time t (s)".into(),
        y_label: "output y (m)".into(),
        series: vec![
            series("PI, Kp = 2.0", step_data(0.3, 2.0, 2000, 10.0), false),
            series("PID, Kp = 3.5", step_data(0.7, 3.0, 2000, 10.0), false),
            series("reference", (vec![0.0, 10.0], vec![1.0, 1.0]), true),
        ],
        hlines: vec![
            HLine {
                y: 1.02,
                label: Some("+2 %".into()),
            },
            HLine {
                y: 0.98,
                label: Some("−2 %".into()),
            },
        ],
        vlines: vec![VLine {
            x: 6.1,
            label: Some("t_s = 6.10 s".into()),
        }],
        log_x: false,
        x_range: None,
        y_range: None,
    };
    let bode_panel = Panel {
        title: "Bode magnitude".into(),
        x_label: "angular frequency ω (rad/s)".into(),
        y_label: "magnitude |G| (dB)".into(),
        series: vec![
            series("ζ = 0.3", bode_data(0.3), false),
            series("ζ = 0.7", bode_data(0.7), false),
        ],
        hlines: vec![HLine {
            y: -3.0,
            label: Some("−3 dB".into()),
        }],
        vlines: vec![],
        log_x: true,
        x_range: None,
        y_range: None,
    };
    Figure {
        title: "controller comparison".into(),
        panels: vec![step_panel, bode_panel],
        columns: 2,
        panel_width: 640,
        panel_height: 420,
    }
}

fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = dec.read_info().expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn count_color(buf: &[u8], w: u32, rect: (u32, u32, u32, u32), c: RGBColor) -> usize {
    let (x0, y0, x1, y1) = rect;
    let mut n = 0;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = ((y * w + x) * 3) as usize;
            if buf[i..i + 3] == [c.0, c.1, c.2] {
                n += 1;
            }
        }
    }
    n
}

/// The error and its causes, joined as `anyhow`'s `{:#}` joins them.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text = format!("{text}: {c}");
        cause = c.source();
    }
    text
}

#[test]
fn svg_contains_text_and_is_deterministic() {
    let fig = two_panel();
    let a = render_svg(&fig).unwrap();
    let b = render_svg(&fig).unwrap();
    assert_eq!(a, b, "two renders must be byte-identical");
    let start = a.trim_start();
    assert!(start.starts_with("<svg"), "starts with {:?}", &start[..40]);
    assert!(a.trim_end().ends_with("</svg>"));
    assert!(a.contains("controller comparison"));
    for label in [
        "PI, Kp = 2.0",
        "PID, Kp = 3.5",
        "reference",
        "ζ = 0.3",
        "ζ = 0.7",
    ] {
        assert!(a.contains(label), "missing legend label {label}");
    }
    assert!(a.contains("time t (s)"));
    assert!(a.contains("angular frequency ω (rad/s)"));
    // Balanced tags, roughly.
    assert_eq!(a.matches("<text").count(), a.matches("</text>").count());
    assert_eq!(render(&fig, Format::Svg).unwrap(), a.into_bytes());
}

#[test]
fn png_decodes_with_curves_and_text() {
    let fig = two_panel();
    let bytes = render_png(&fig).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let (w, h, buf) = decode(&bytes);
    let th = title_height(&fig.title).unwrap();
    assert_eq!((w, h), (1280, 420 + th));
    // Plot areas: the middle of each panel.
    for p in 0..2u32 {
        let rect = (p * 640 + 100, th + 60, p * 640 + 600, th + 360);
        let colors = PALETTE[..2]
            .iter()
            .filter(|&&c| count_color(&buf, w, rect, c) > 50)
            .count();
        assert_eq!(colors, 2, "panel {p}: both series colours present");
    }
    // Title text: dark pixels in the title band, near the centre.
    let mut dark = 0;
    for y in 0..th {
        for x in 400..880 {
            let i = ((y * w + x) * 3) as usize;
            if buf[i] < 100 && buf[i + 1] < 100 && buf[i + 2] < 100 {
                dark += 1;
            }
        }
    }
    assert!(dark > 200, "title text rendered ({dark} dark pixels)");
    assert_eq!(render(&fig, Format::Png).unwrap(), bytes);
}

#[test]
fn non_finite_and_constant_data() {
    let fig = Figure {
        title: String::new(),
        panels: vec![
            Panel {
                title: "gaps".into(),
                x_label: "time t (s)".into(),
                y_label: "u (V)".into(),
                series: vec![
                    series(
                        "nan/inf",
                        (
                            vec![0.0, 1.0, f64::NAN, 3.0, 4.0, f64::INFINITY, 6.0],
                            vec![0.0, f64::INFINITY, 2.0, f64::NEG_INFINITY, 4.0, 5.0, 6.0],
                        ),
                        false,
                    ),
                    series("constant", (vec![0.0, 1.0, 2.0], vec![3.0; 3]), true),
                    series("empty", (vec![], vec![]), false),
                ],
                hlines: vec![HLine {
                    y: f64::NAN,
                    label: Some("ignored".into()),
                }],
                vlines: vec![VLine {
                    x: f64::INFINITY,
                    label: None,
                }],
                log_x: false,
                x_range: None,
                y_range: None,
            },
            Panel {
                title: "constant only".into(),
                x_label: "frequency f (Hz)".into(),
                y_label: "gain (dB)".into(),
                series: vec![series(
                    "flat",
                    (vec![-1.0, 0.0, 5.0, 5.0, f64::NAN], vec![0.0; 5]),
                    false,
                )],
                hlines: vec![],
                vlines: vec![],
                log_x: true,
                x_range: None,
                y_range: None,
            },
            Panel {
                title: "nothing at all".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![series("all nan", (vec![f64::NAN], vec![f64::NAN]), false)],
                hlines: vec![],
                vlines: vec![],
                log_x: false,
                x_range: None,
                y_range: None,
            },
        ],
        columns: 3,
        panel_width: 400,
        panel_height: 300,
    };
    let svg = render_svg(&fig).unwrap();
    assert!(svg.contains("constant"));
    let (w, h, _) = decode(&render_png(&fig).unwrap());
    assert_eq!((w, h), (1200, 300));
}

#[test]
fn ranges_and_ticks() {
    assert_eq!(auto_linear([3.0, 3.0].into_iter()).unwrap(), (2.7, 3.3));
    assert_eq!(auto_linear([0.0].into_iter()).unwrap(), (-1.0, 1.0));
    assert_eq!(auto_linear(std::iter::empty()).unwrap(), (0.0, 1.0));
    assert_eq!(
        auto_log([0.3f64.log10(), 20f64.log10()].into_iter()),
        (-1.0, 2.0)
    );
    let small = Axis::new(-5e-6, 1.05e-4, false, 6);
    let labels: Vec<String> = small.major.iter().map(|&v| small.label(v)).collect();
    assert_eq!(labels, ["0", "2e-5", "4e-5", "6e-5", "8e-5", "1e-4"]);
    let big = Axis::new(-5.0, 105.0, false, 6);
    let labels: Vec<String> = big.major.iter().map(|&v| big.label(v)).collect();
    assert_eq!(labels, ["0", "20", "40", "60", "80", "100"]);
    let frac = Axis::new(-0.05, 1.15, false, 6);
    let labels: Vec<String> = frac.major.iter().map(|&v| frac.label(v)).collect();
    assert_eq!(labels, ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    let log = Axis::new(-2.0, 2.0, true, 8);
    let labels: Vec<String> = log.major.iter().map(|&v| log.label(v)).collect();
    assert_eq!(labels, ["0.01", "0.1", "1", "10", "100"]);
    let wide = Axis::new(-9.0, 9.0, true, 6);
    let labels: Vec<String> = wide.major.iter().map(|&v| wide.label(v)).collect();
    assert_eq!(labels, ["1e-5", "1", "1e5"]);
    let six = Axis::new(-3.0, 3.0, true, 4);
    let labels: Vec<String> = six.major.iter().map(|&v| six.label(v)).collect();
    assert_eq!(labels, ["0.01", "1", "100"]);
    let narrow = Axis::new(2f64.log10(), 8f64.log10(), true, 6);
    let labels: Vec<String> = narrow.major.iter().map(|&v| narrow.label(v)).collect();
    assert_eq!(labels, ["2", "3", "4", "5", "6", "7", "8"]);
}

#[test]
fn errors_instead_of_panics() {
    assert_eq!(
        Format::from_path(Path::new("out/Plot.SVG")).unwrap(),
        Format::Svg
    );
    assert_eq!(
        Format::from_path(Path::new("a.b.png")).unwrap(),
        Format::Png
    );
    let e = Format::from_path(Path::new("plot.jpg"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plot.jpg") && e.contains("use .svg or .png"),
        "{e}"
    );
    assert!(Format::from_path(Path::new("plot")).is_err());

    let mut fig = two_panel();
    fig.panels[0].series[0].y.pop();
    let e = render_svg(&fig).unwrap_err();
    assert!(e.is_bad_input());
    let e = chain(&e);
    assert_eq!(
        e,
        "panel 1 (\"Closed-loop step response\"): series \"PI, Kp = 2.0\" has 2000 x values but 1999 y values"
    );

    let inner = |e: Error| match e {
        Error::Panel { index, source, .. } => (index, *source),
        e => panic!("not a panel error: {e}"),
    };
    let mut fig = two_panel();
    fig.panels[1].x_range = Some((0.0, 10.0));
    let (index, e) = inner(render_png(&fig).unwrap_err());
    assert_eq!(index, 2);
    assert!(
        matches!(e, Error::NonPositiveLogRange { axis: "x", .. }),
        "{e}"
    );
    let mut fig = two_panel();
    fig.panels[0].y_range = Some((1.0, 1.0));
    let (index, e) = inner(render_png(&fig).unwrap_err());
    assert_eq!(index, 1);
    assert_eq!(
        e.to_string(),
        "y range (1, 1) must be finite with min < max"
    );
    let mut fig = two_panel();
    fig.columns = 0;
    assert!(matches!(render_svg(&fig), Err(Error::NoColumns { .. })));
    let mut fig = two_panel();
    fig.panels.clear();
    assert!(matches!(render_svg(&fig), Err(Error::NoPanels { .. })));
    let mut fig = two_panel();
    fig.panel_width = u32::MAX;
    let e = render_png(&fig).unwrap_err();
    assert!(
        matches!(e, Error::FigureTooLarge { .. }) && e.is_bad_input(),
        "{e}"
    );
    let mut fig = two_panel();
    fig.panel_height = 100;
    assert!(matches!(
        render_svg(&fig),
        Err(Error::PanelTooSmall {
            width: 640,
            height: 100
        })
    ));
}

#[test]
fn explicit_ranges_clip() {
    let mut fig = two_panel();
    fig.panels[0].x_range = Some((1.0, 4.0));
    fig.panels[0].y_range = Some((0.5, 1.2));
    fig.panels[1].x_range = Some((0.5, 5.0));
    let (w, h, _) = decode(&render_png(&fig).unwrap());
    assert_eq!(w, 1280);
    assert!(h > 420);
    assert!(render_svg(&fig).is_ok());
}

#[test]
fn clipping_segments() {
    let r = clip_polyline(
        &[(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5)],
        (0.0, 1.0),
        (0.0, 1.0),
    );
    assert_eq!(r, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
    let r = clip_polyline(
        &[(0.5, 0.5), (0.5, 2.0), (0.6, 2.0), (0.6, 0.5)],
        (0.0, 1.0),
        (0.0, 1.0),
    );
    assert_eq!(
        r,
        vec![vec![(0.5, 0.5), (0.5, 1.0)], vec![(0.6, 1.0), (0.6, 0.5)]]
    );
}

/// The decimation keeps the envelope: every point is an input sample, in order, the count
/// stays within the budget, and each bucket's minimum and maximum survive (so the global
/// extremes are plotted), with the computed abscissa the same as the stored one.
#[test]
fn decimate_keeps_each_buckets_extremes_within_the_budget() {
    for n in [0usize, 1, 2, 7, 1199, 1200, 1201, 5000, 123_457] {
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.37).collect();
        let y: Vec<f64> = (0..n).map(|k| ((k * 7919) % 1013) as f64).collect();
        let (xs, ys) = super::decimate(&t, &y, 1200);
        assert_eq!(
            (xs.clone(), ys.clone()),
            super::decimate_by(&|k| t[k], &y, 1200)
        );
        assert!(xs.len() <= 1200, "n = {n}: {} points", xs.len());
        assert!(xs.windows(2).all(|w| w[0] < w[1]), "n = {n}: not in order");
        for (x, v) in xs.iter().zip(&ys) {
            let k = (x / 0.37).round() as usize;
            assert_eq!(y[k], *v, "n = {n}: ({x}, {v}) is not a sample");
        }
        if n > 0 {
            let top = y.iter().cloned().fold(f64::MIN, f64::max);
            let bottom = y.iter().cloned().fold(f64::MAX, f64::min);
            assert!(ys.contains(&top) && ys.contains(&bottom), "n = {n}");
        }
        if n <= 1200 {
            assert_eq!(xs.len(), n, "short series are kept whole");
        }
    }
}

fn tf(num: &[f64], den: &[f64]) -> crate::Tf {
    crate::Tf::from_descending(num, den).unwrap()
}

/// The one-call Bode plot of 2/(s + 1)³ carries freq::bode's values, and its marks sit at
/// the crossovers known in closed form: phase −180° at ω = √3 where |L| = 2/8 (GM =
/// 20·log10 4 = 12.0412 dB); |L| = 1 at ω = √(2^(2/3) − 1) = 0.766421 (PM = 180° − 3·atan ω
/// = 67.5981°).
#[test]
fn bode_figure_of_a_third_order_lag() {
    let g = tf(&[2.0], &[1.0, 3.0, 3.0, 1.0]);
    let fig = bode(&g, &BodeOptions::default()).unwrap();
    assert_eq!(fig.title, "Bode plot");
    assert_eq!(fig.panels.len(), 2);
    let m = crate::freq::margins(&g).unwrap();
    let (w0, w1) = crate::freq::default_range(&g, &m).unwrap();
    let points = crate::freq::bode(&g, w0, w1, 400).unwrap();
    let (mag, phase) = (&fig.panels[0], &fig.panels[1]);
    assert_eq!(
        mag.series[0].x,
        points.iter().map(|p| p.w).collect::<Vec<_>>()
    );
    assert_eq!(
        phase.series[0].y,
        points.iter().map(|p| p.phase_deg).collect::<Vec<_>>()
    );
    assert_eq!(mag.series[0].label, "L(jω)");
    assert_eq!(mag.y_label, "|L(jω)| (dB)");
    assert_eq!(phase.y_label, "∠L(jω) (deg)");
    // The curve itself against the closed form |L| = 2/(1 + ω²)^(3/2).
    for (w, db) in mag.series[0].x.iter().zip(&mag.series[0].y) {
        let exact = 20.0 * (2.0 / (1.0 + w * w).powf(1.5)).log10();
        assert!((db - exact).abs() < 1e-9, "ω = {w}: {db} vs {exact}");
    }
    let wgc = (2f64.powf(2.0 / 3.0) - 1.0).sqrt();
    let marks: Vec<f64> = mag.vlines.iter().map(|v| v.x).collect();
    assert!((marks[0] - wgc).abs() < 1e-9 && (marks[1] - 3f64.sqrt()).abs() < 1e-9);
    assert_eq!(
        mag.vlines[0].label.as_deref(),
        Some("ω_gc = 0.7664 rad/s, PM = 67.6°")
    );
    assert_eq!(
        mag.vlines[1].label.as_deref(),
        Some("ω_pc = 1.7321 rad/s, GM = 12.04 dB")
    );
    // The phase panel marks the same frequencies, unlabelled.
    assert_eq!(phase.vlines.iter().map(|v| v.x).collect::<Vec<_>>(), marks);
    assert!(phase.vlines.iter().all(|v| v.label.is_none()));
    assert_eq!((mag.hlines[0].y, phase.hlines[0].y), (0.0, -180.0));

    // An explicit range without marks, another name.
    let opts = BodeOptions {
        title: String::new(),
        name: "G".into(),
        range: Some((0.1, 10.0)),
        points: 50,
        margins: false,
        ..BodeOptions::default()
    };
    let fig = bode(&g, &opts).unwrap();
    let x = &fig.panels[0].series[0].x;
    assert_eq!(x.len(), 50);
    assert!((x[0] - 0.1).abs() < 1e-12 && (x[49] - 10.0).abs() < 1e-12);
    assert!(fig.panels.iter().all(|p| p.vlines.is_empty()));
    assert_eq!(fig.panels[1].series[0].label, "G(jω)");
    let svg = render_svg(&fig).unwrap();
    assert!(svg.contains("|G(jω)| (dB)") && !svg.contains("Bode plot"));
}

/// Options out of range are refused by name; no transfer function makes the one-call
/// plots panic, and what they cannot compute comes back as the core's error.
#[test]
fn bode_and_step_refuse_bad_options_and_odd_systems() {
    let g = tf(&[1.0], &[1.0, 1.0]);
    for (points, range) in [
        (1, None),
        (100_001, None),
        (400, Some((0.0, 1.0))),
        (400, Some((2.0, 1.0))),
        (400, Some((f64::NAN, 1.0))),
        (400, Some((1.0, f64::INFINITY))),
    ] {
        let opts = BodeOptions {
            points,
            range,
            ..BodeOptions::default()
        };
        let e = bode(&g, &opts).unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidOption {
                    name: "points" | "range",
                    ..
                }
            ) && e.is_bad_input(),
            "{points} {range:?}: {e}"
        );
    }
    let opts = StepPlotOptions {
        max_points: 1,
        ..StepPlotOptions::default()
    };
    assert!(matches!(
        step(&g, &opts),
        Err(Error::InvalidOption {
            name: "max_points",
            ..
        })
    ));
    // A settling band outside (0, 0.5) is the core's refusal, kept as the source.
    let opts = StepPlotOptions {
        step: crate::sim::StepOptions {
            band: 0.7,
            ..crate::sim::StepOptions::default()
        },
        ..StepPlotOptions::default()
    };
    let e = step(&g, &opts).unwrap_err();
    assert!(matches!(e, Error::Core(_)) && e.is_bad_input(), "{e}");
    // An improper system has a Bode plot but no step response.
    let improper = tf(&[1.0, 0.0, 1.0], &[1.0]);
    assert!(render_svg(&bode(&improper, &BodeOptions::default()).unwrap()).is_ok());
    assert!(matches!(
        step(&improper, &StepPlotOptions::default()),
        Err(Error::Core(crate::Error::Input(
            crate::error::InputError::Improper { .. }
        )))
    ));
    // Zero, integrating, undamped and unstable systems: a figure or an error, never a panic,
    // and every figure renders.
    for (num, den) in [
        (&[0.0][..], &[1.0, 1.0][..]),
        (&[1.0], &[1.0, 0.0]),
        (&[1.0], &[1.0, 0.0, 1.0]),
        (&[1.0], &[1.0, -1.0]),
        (&[1.0, 0.0], &[1.0, 2.0, 1.0]),
        (&[5.0], &[1.0]),
    ] {
        let g = tf(num, den);
        if let Ok(fig) = bode(&g, &BodeOptions::default()) {
            render_svg(&fig).unwrap();
        }
        if let Ok(fig) = step(&g, &StepPlotOptions::default()) {
            render_svg(&fig).unwrap();
        }
    }
}

/// The one-call step plot of 4/(s² + 2·0.3·2·s + 4) follows the closed form
/// y = 1 − e^(−ζω t)(cos ω_d t + ζ/√(1−ζ²) sin ω_d t); its band is 1 ± 0.02 and its settling
/// time the last entry into it (checked against the closed form on the plotted samples).
#[test]
fn step_figure_of_an_underdamped_second_order() {
    let (zeta, wn) = (0.3, 2.0);
    let g = tf(&[wn * wn], &[1.0, 2.0 * zeta * wn, wn * wn]);
    let fig = step(&g, &StepPlotOptions::default()).unwrap();
    let p = &fig.panels[0];
    let s = &p.series[0];
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let exact = |t: f64| {
        1.0 - (-zeta * wn * t).exp()
            * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
    };
    for (t, y) in s.x.iter().zip(&s.y) {
        assert!((y - exact(*t)).abs() < 1e-9, "t = {t}: {y}");
    }
    assert_eq!(s.label, "y(t)");
    assert_eq!(
        (p.x_label.as_str(), p.y_label.as_str()),
        ("time t (s)", "output y")
    );
    let band: Vec<f64> = p.hlines.iter().map(|h| h.y).collect();
    assert!((band[0] - 1.02).abs() < 1e-12 && (band[1] - 0.98).abs() < 1e-12);
    assert_eq!(p.hlines[0].label.as_deref(), Some("±2% band"));
    let ts = p.vlines[0].x;
    // Past t_s the closed form stays in the band; just before it, it is outside.
    let outside = |t: f64| (exact(t) - 1.0).abs() > 0.02;
    assert!(outside(ts - 1e-6) && !outside(ts + 1e-6), "t_s = {ts}");
    assert!((0..2000).all(|k| !outside(ts + 1e-6 + k as f64 * 0.01)));
    // The automatic horizon is cut at twice the settling time.
    let last = *s.x.last().unwrap();
    assert!(last <= 2.0 * ts && last > 1.9 * ts, "{last} vs {ts}");

    // Without the band, on a given horizon, amplitude 2: the whole horizon, twice the curve.
    let opts = StepPlotOptions {
        step: crate::sim::StepOptions {
            amplitude: 2.0,
            t_final: Some(20.0),
            ..crate::sim::StepOptions::default()
        },
        band: false,
        label: String::new(),
        ..StepPlotOptions::default()
    };
    let fig = step(&g, &opts).unwrap();
    let p = &fig.panels[0];
    assert!(p.hlines.is_empty() && p.vlines.is_empty());
    let s = &p.series[0];
    assert!((s.x.last().unwrap() - 20.0).abs() < 1e-12);
    for (t, y) in s.x.iter().zip(&s.y) {
        assert!((y - 2.0 * exact(*t)).abs() < 1e-9);
    }
    let (w, h, _) = decode(&render_png(&fig).unwrap());
    assert_eq!((w, h), (1100, 560 + title_height("Step response").unwrap()));
}

/// An unstable response has no band and no settling time, and still plots.
#[test]
fn step_figure_of_an_unstable_system_has_no_band() {
    let g = tf(&[1.0], &[1.0, -1.0]);
    let fig = step(&g, &StepPlotOptions::default()).unwrap();
    let p = &fig.panels[0];
    assert!(p.hlines.is_empty() && p.vlines.is_empty());
    let s = &p.series[0];
    for (t, y) in s.x.iter().zip(&s.y) {
        // y = e^t − 1.
        assert!((y - t.exp_m1()).abs() <= 1e-9 * t.exp(), "t = {t}");
    }
    assert!(render_svg(&fig).unwrap().contains("Step response"));
}
