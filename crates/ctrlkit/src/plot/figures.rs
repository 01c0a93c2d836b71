//! Ready-made figures of a transfer function: its Bode plot ([`bode`]) and its step response
//! ([`step`]), each one call from a [`Tf`] to a [`Figure`].

use super::error::{Error, Result};
use super::{Figure, HLine, Panel, Series, VLine, decimate};
use crate::freq::{self, Margins};
use crate::sim::stepinfo::StepInfo;
use crate::sim::{self, StepOptions, ss::StateSpace};
use crate::tf::Tf;

/// Options of [`bode`].
#[derive(Debug, Clone, PartialEq)]
pub struct BodeOptions {
    /// Title of the figure; may be empty.
    pub title: String,
    /// Name of the plotted function in the labels: `"L"` gives the legend entry `L(jω)` and
    /// the axis labels `|L(jω)| (dB)` and `∠L(jω) (deg)`.
    pub name: String,
    /// Frequency range (ω_min, ω_max) in rad/s, 0 < ω_min < ω_max; `None`:
    /// [`freq::default_range`] (two decades beyond the poles and zeros, crossovers included).
    pub range: Option<(f64, f64)>,
    /// Number of log-spaced frequencies, in [2, 100 000] ([`freq::bode`] adds points across
    /// lightly damped resonances).
    pub points: usize,
    /// Mark the gain and phase crossovers ([`freq::margins`]) with vertical lines, labelled
    /// with the phase and gain margins on the magnitude panel.
    pub margins: bool,
    /// Width of each of the two panels (magnitude above phase), px.
    pub panel_width: u32,
    /// Height of each panel, px.
    pub panel_height: u32,
}

impl Default for BodeOptions {
    fn default() -> Self {
        BodeOptions {
            title: "Bode plot".into(),
            name: "L".into(),
            range: None,
            points: 400,
            margins: true,
            panel_width: 1100,
            panel_height: 380,
        }
    }
}

/// Options of [`step`].
#[derive(Debug, Clone, PartialEq)]
pub struct StepPlotOptions {
    /// Title of the figure; may be empty.
    pub title: String,
    /// Legend entry of the response; empty: no legend.
    pub label: String,
    /// Horizontal axis label.
    pub x_label: String,
    /// Vertical axis label.
    pub y_label: String,
    /// The simulation: amplitude, settling band, horizon, samples ([`StepOptions::resolve`]
    /// is not used: the marked settling time is the exact one).
    pub step: StepOptions,
    /// Most points drawn; a longer trajectory keeps each bucket's minimum and maximum
    /// ([`decimate`]). At least 2.
    pub max_points: usize,
    /// Draw the settling band around the steady state and mark the settling time.
    pub band: bool,
    /// Width of the panel, px.
    pub panel_width: u32,
    /// Height of the panel, px.
    pub panel_height: u32,
}

impl Default for StepPlotOptions {
    fn default() -> Self {
        StepPlotOptions {
            title: "Step response".into(),
            label: "y(t)".into(),
            x_label: "time t (s)".into(),
            y_label: "output y".into(),
            step: StepOptions::default(),
            max_points: 4000,
            band: true,
            panel_width: 1100,
            panel_height: 560,
        }
    }
}

fn invalid(name: &'static str, value: String, accepted: &'static str) -> Error {
    Error::InvalidOption {
        name,
        value,
        accepted,
    }
}

/// The Bode plot of `g` (magnitude and phase over a logarithmic frequency axis, the
/// crossovers marked): [`freq::bode`] on the range of `opts`, drawn by [`bode_figure`].
///
/// ```
/// use ctrlkit::{Tf, freq, plot};
///
/// // 2/(s + 1)³: phase −180° at ω = √3, gain margin 20·log10(8/2) = 12.04 dB.
/// let g = Tf::from_descending(&[2.0], &[1.0, 3.0, 3.0, 1.0])?;
/// let fig = plot::bode(&g, &plot::BodeOptions::default())?;
///
/// // The figure's data are freq::bode's values on freq::default_range.
/// let m = freq::margins(&g)?;
/// let (w0, w1) = freq::default_range(&g, &m)?;
/// let points = freq::bode(&g, w0, w1, 400)?;
/// let magnitude: Vec<f64> = points.iter().map(|p| p.magnitude_db).collect();
/// assert_eq!(fig.panels[0].series[0].y, magnitude);
/// // The phase crossover is marked where it is, with the margin in its label.
/// let pc = &fig.panels[0].vlines[1];
/// assert!((pc.x - 3f64.sqrt()).abs() < 1e-9);
/// assert_eq!(pc.label.as_deref(), Some("ω_pc = 1.7321 rad/s, GM = 12.04 dB"));
///
/// // Rendered: one unclipped polyline per panel in the first palette colour, and one
/// // more for each legend sample.
/// let svg = plot::render_svg(&fig)?;
/// let curves = svg
///     .lines()
///     .filter(|l| l.contains("<polyline") && l.contains(r##"stroke="#1F77B4""##))
///     .count();
/// assert_eq!(curves, 4);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn bode(g: &Tf, opts: &BodeOptions) -> Result<Figure> {
    if !(2..=100_000).contains(&opts.points) {
        return Err(invalid(
            "points",
            opts.points.to_string(),
            "must be in [2, 100000]",
        ));
    }
    if let Some((lo, hi)) = opts.range
        && !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi)
    {
        return Err(invalid(
            "range",
            format!("({lo}, {hi})"),
            "must be finite with 0 < min < max",
        ));
    }
    let (w0, w1, margins) = match opts.range {
        Some((lo, hi)) => {
            let m = opts.margins.then(|| freq::margins(g)).transpose();
            (lo, hi, m.map_err(Error::Core)?)
        }
        None => {
            let m = freq::margins(g).map_err(Error::Core)?;
            let (lo, hi) = freq::default_range(g, &m).map_err(Error::Core)?;
            (lo, hi, opts.margins.then_some(m))
        }
    };
    let points = freq::bode(g, w0, w1, opts.points).map_err(Error::Core)?;
    Ok(bode_figure(&points, margins.as_ref(), opts))
}

/// The Bode figure of computed points: a magnitude panel (0 dB line) above a phase panel
/// (−180° line), with the crossovers of `margins` marked, if given. `opts.range` and
/// `opts.points` are not used (the points are given).
pub fn bode_figure(
    points: &[freq::Point],
    margins: Option<&Margins>,
    opts: &BodeOptions,
) -> Figure {
    let w: Vec<f64> = points.iter().map(|p| p.w).collect();
    let marks = |labelled: bool| -> Vec<VLine> {
        let Some(m) = margins else {
            return Vec::new();
        };
        let mut v = Vec::new();
        if let Some(x) = m.gain_crossover {
            v.push(VLine {
                x,
                label: labelled
                    .then(|| format!("ω_gc = {x:.4} rad/s, PM = {:.1}°", m.phase_margin)),
            });
        }
        if let Some(x) = m.phase_crossover {
            v.push(VLine {
                x,
                label: labelled
                    .then(|| format!("ω_pc = {x:.4} rad/s, GM = {:.2} dB", m.gain_margin_db)),
            });
        }
        v
    };
    let name = &opts.name;
    let panel = |title: &str,
                 y_label: String,
                 y: Vec<f64>,
                 (line, line_label): (f64, &str),
                 labelled: bool| Panel {
        title: title.into(),
        x_label: "frequency ω (rad/s)".into(),
        y_label,
        series: vec![Series {
            label: format!("{name}(jω)"),
            x: w.clone(),
            y,
            dashed: false,
        }],
        hlines: vec![HLine {
            y: line,
            label: Some(line_label.into()),
        }],
        vlines: marks(labelled),
        log_x: true,
        x_range: None,
        y_range: None,
    };
    Figure {
        title: opts.title.clone(),
        panels: vec![
            panel(
                "magnitude",
                format!("|{name}(jω)| (dB)"),
                points.iter().map(|p| p.magnitude_db).collect(),
                (0.0, "0 dB"),
                true,
            ),
            panel(
                "phase",
                format!("∠{name}(jω) (deg)"),
                points.iter().map(|p| p.phase_deg).collect(),
                (-180.0, "−180°"),
                false,
            ),
        ],
        columns: 1,
        panel_width: opts.panel_width,
        panel_height: opts.panel_height,
    }
}

/// The step response of `g` ([`sim::step_response`] of its realisation, the exact metrics),
/// with the settling band around the steady state and the settling time marked. On the
/// automatic horizon the curve ends at twice the settling time.
///
/// ```
/// use ctrlkit::{Tf, plot};
///
/// // 1/(s + 1): y = 1 − e^(−t), settled into ±2 % at t = ln 50 = 3.912 s.
/// let g = Tf::from_descending(&[1.0], &[1.0, 1.0])?;
/// let fig = plot::step(&g, &plot::StepPlotOptions::default())?;
/// let panel = &fig.panels[0];
/// assert!((panel.vlines[0].x - 50f64.ln()).abs() < 1e-9);
/// assert_eq!(panel.hlines.len(), 2);
/// assert!((panel.hlines[0].y - 1.02).abs() < 1e-12 && (panel.hlines[1].y - 0.98).abs() < 1e-12);
/// let s = &panel.series[0];
/// for (t, y) in s.x.iter().zip(&s.y) {
///     assert!((y - (1.0 - (-t).exp())).abs() < 1e-9);
/// }
/// assert!(plot::render_png(&fig)?.starts_with(b"\x89PNG"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn step(g: &Tf, opts: &StepPlotOptions) -> Result<Figure> {
    if opts.max_points < 2 {
        return Err(invalid(
            "max_points",
            opts.max_points.to_string(),
            "must be at least 2",
        ));
    }
    let sim_opts = StepOptions {
        resolve: None,
        ..opts.step
    };
    let sys = StateSpace::from_tf(g).map_err(Error::Core)?;
    let response = sim::step_response(&sys, 0, 0, g, &sim_opts).map_err(Error::Core)?;
    let t = response.trajectory.times();
    let y = &response.trajectory.y()[0];
    let (hlines, vlines, t_s) = if opts.band {
        band_marks(&response.info, y.first().copied().unwrap_or(0.0))
    } else {
        (Vec::new(), Vec::new(), None)
    };
    // The automatic horizon runs past the settling time: show the response to twice it.
    let end = match (opts.step.t_final, t_s) {
        (None, Some(ts)) if ts > 0.0 => t.partition_point(|&x| x <= 2.0 * ts).clamp(2, t.len()),
        _ => t.len(),
    };
    let (xs, ys) = decimate(&t[..end], &y[..end], opts.max_points);
    Ok(Figure {
        title: opts.title.clone(),
        panels: vec![Panel {
            title: String::new(),
            x_label: opts.x_label.clone(),
            y_label: opts.y_label.clone(),
            series: vec![Series {
                label: opts.label.clone(),
                x: xs,
                y: ys,
                dashed: false,
            }],
            hlines,
            vlines,
            log_x: false,
            x_range: None,
            y_range: None,
        }],
        columns: 1,
        panel_width: opts.panel_width,
        panel_height: opts.panel_height,
    })
}

/// The settling band y_final ± band·|y_final − y(0)| (when the response settles to a finite
/// value) and the settling time, as reference lines; and the settling time itself.
fn band_marks(info: &StepInfo, y0: f64) -> (Vec<HLine>, Vec<VLine>, Option<f64>) {
    let hlines = match *info {
        StepInfo::Settled {
            steady_state: yf,
            band,
            ..
        } if yf.is_finite() => {
            let w = band * (yf - y0).abs();
            vec![
                HLine {
                    y: yf + w,
                    label: Some(format!("±{}% band", band * 100.0)),
                },
                HLine {
                    y: yf - w,
                    label: None,
                },
            ]
        }
        _ => Vec::new(),
    };
    let vlines = info
        .settling_time()
        .map(|ts| VLine {
            x: ts,
            label: Some(format!("t_s = {ts:.4} s")),
        })
        .into_iter()
        .collect();
    (hlines, vlines, info.settling_time())
}
