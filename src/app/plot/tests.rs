//! Unit tests of the plotting module: SVG and PNG output, edge-case data,
//! ranges and tick labels, error reporting and clipping.

use super::axis::{Axis, auto_linear, auto_log};
use super::series::clip_polyline;
use super::*;

fn step(zeta: f64, wn: f64, n: usize, t_end: f64) -> (Vec<f64>, Vec<f64>) {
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

fn bode(zeta: f64) -> (Vec<f64>, Vec<f64>) {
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
            series("PI, Kp = 2.0", step(0.3, 2.0, 2000, 10.0), false),
            series("PID, Kp = 3.5", step(0.7, 3.0, 2000, 10.0), false),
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
            series("ζ = 0.3", bode(0.3), false),
            series("ζ = 0.7", bode(0.7), false),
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
        title: "pumpgrind: controller comparison".into(),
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

#[test]
fn svg_contains_text_and_is_deterministic() {
    let fig = two_panel();
    let a = render_svg(&fig).unwrap();
    let b = render_svg(&fig).unwrap();
    assert_eq!(a, b, "two renders must be byte-identical");
    let start = a.trim_start();
    assert!(start.starts_with("<svg"), "starts with {:?}", &start[..40]);
    assert!(a.trim_end().ends_with("</svg>"));
    assert!(a.contains("pumpgrind: controller comparison"));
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
    let e = format!("{:#}", render_svg(&fig).unwrap_err());
    assert!(e.contains("PI, Kp = 2.0"), "{e}");

    let mut fig = two_panel();
    fig.panels[1].x_range = Some((0.0, 10.0));
    assert!(render_png(&fig).is_err());
    let mut fig = two_panel();
    fig.panels[0].y_range = Some((1.0, 1.0));
    assert!(render_png(&fig).is_err());
    let mut fig = two_panel();
    fig.columns = 0;
    assert!(render_svg(&fig).is_err());
    let mut fig = two_panel();
    fig.panels.clear();
    assert!(render_svg(&fig).is_err());
    let mut fig = two_panel();
    fig.panel_width = u32::MAX;
    assert!(render_png(&fig).is_err());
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
