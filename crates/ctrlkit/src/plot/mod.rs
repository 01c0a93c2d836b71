//! Line plots (step responses, Bode plots, any sampled curves) rendered to SVG or PNG,
//! entirely in memory (enabled by the `plot` feature).
//!
//! A [`Figure`] holds a title and a grid of [`Panel`]s; each panel has its own
//! axes, title, legend, data [`Series`] and reference lines ([`HLine`],
//! [`VLine`]). [`render_svg`], [`render_png`] and [`render`] turn a figure
//! into bytes; writing them to disk is left to the caller. [`bode()`] and [`step()`]
//! build the figure of a transfer function in one call.
//!
//! Two things plotters 0.3.7 does not do are done here: polylines are clipped to the plot
//! area before they are drawn (plotters draws them past the axes, its issues #429 and
//! #622), and PNG text is placed on a common baseline (plotters aligns each glyph by its
//! own bounding box, which lifts '.' and ',' to mid-height).
//!
//! Text is rasterised with the DejaVu Sans font embedded in the library (`fonts/` of this
//! crate, its licence beside it), so PNG output does not depend on any font installed on
//! the machine.
//!
//! ```
//! use ctrlkit::{Tf, freq, plot};
//!
//! // 1/(s + 1)³: its Bode plot in one call, then as SVG text.
//! let g = Tf::from_descending(&[1.0], &[1.0, 3.0, 3.0, 1.0])?;
//! let fig = plot::bode(&g, &plot::BodeOptions::default())?;
//! let svg = plot::render_svg(&fig)?;
//! assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod axis;
mod error;
mod figures;
mod legend;
mod panel;
mod series;
mod text;

use std::path::Path;

pub use error::{Error, Result};
pub use figures::{BodeOptions, StepPlotOptions, bode, bode_figure, step};

use error::Context;
use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use panel::draw_panel;
use text::{CrispText, ensure_font, font, text_size};

/// One data curve of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name shown in the panel's legend; an empty label leaves the series
    /// out of the legend.
    pub label: String,
    /// Abscissae; must have the same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates; must have the same length as `x`.
    pub y: Vec<f64>,
    /// Draw the curve dashed instead of solid.
    pub dashed: bool,
}

/// A horizontal reference line across the whole panel, drawn dashed grey
/// (e.g. an edge of the ±2 % settling band).
#[derive(Debug, Clone, PartialEq)]
pub struct HLine {
    /// Ordinate of the line, in data units.
    pub y: f64,
    /// Optional text drawn next to the left end of the line.
    pub label: Option<String>,
}

/// A vertical reference line across the whole panel, drawn dotted
/// (e.g. the settling time).
#[derive(Debug, Clone, PartialEq)]
pub struct VLine {
    /// Abscissa of the line, in data units.
    pub x: f64,
    /// Optional text drawn beside the line near the top of the plot area.
    pub label: Option<String>,
}

/// One set of axes inside a [`Figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title drawn above the plot area.
    pub title: String,
    /// Horizontal axis label, with quantity and unit, e.g. `"time t (s)"`.
    pub x_label: String,
    /// Vertical axis label, with quantity and unit, e.g. `"output y (m)"`.
    pub y_label: String,
    /// Curves, drawn in order with colours from a fixed palette.
    pub series: Vec<Series>,
    /// Horizontal reference lines.
    pub hlines: Vec<HLine>,
    /// Vertical reference lines.
    pub vlines: Vec<VLine>,
    /// Logarithmic (base 10) horizontal axis, e.g. for a frequency axis.
    /// Points with `x <= 0` cannot be shown on it and are skipped.
    pub log_x: bool,
    /// Horizontal axis range `(min, max)`; `None` chooses it from the data
    /// with about 5 % padding (whole decades on a logarithmic axis).
    pub x_range: Option<(f64, f64)>,
    /// Vertical axis range `(min, max)`; `None` chooses it from the data
    /// (restricted to the visible horizontal range) with about 5 % padding.
    pub y_range: Option<(f64, f64)>,
}

/// A titled grid of panels.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title drawn on top of the whole figure; may be empty.
    pub title: String,
    /// Panels, laid out row by row.
    pub panels: Vec<Panel>,
    /// Number of panel columns in the grid (at least 1).
    pub columns: usize,
    /// Width of one panel in pixels (default choice: 640).
    pub panel_width: u32,
    /// Height of one panel in pixels (default choice: 420).
    pub panel_height: u32,
}

/// Output image format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (text stays text).
    Svg,
    /// Portable network graphics (RGB, 8 bit per channel).
    Png,
}

impl Format {
    /// Picks the format from the file extension of `p` (`.svg` or `.png`,
    /// case-insensitive).
    pub fn from_path(p: &Path) -> Result<Format> {
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(Error::UnknownFormat {
                path: p.to_path_buf(),
            }),
        }
    }
}

/// Renders `fig` as an SVG document. The output is deterministic: the same
/// figure always gives byte-identical text.
pub fn render_svg(fig: &Figure) -> Result<String> {
    let (w, h) = figure_size(fig)?;
    ensure_font()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present().context("finishing SVG output")?;
    }
    Ok(out)
}

/// Renders `fig` as an encoded PNG image.
pub fn render_png(fig: &Figure) -> Result<Vec<u8>> {
    let (w, h) = figure_size(fig)?;
    ensure_font()?;
    let len = (w as usize) * (h as usize) * 3;
    let mut buf = vec![255u8; len];
    {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut buf, (w, h))
            .context("creating bitmap")?;
        let root = CrispText::new(backend)?.into_drawing_area();
        draw_figure(&root, fig)?;
        root.present().context("finishing bitmap")?;
    }
    let mut out = Vec::with_capacity(len / 8);
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut writer = enc.write_header().context("encoding PNG")?;
        writer.write_image_data(&buf).context("encoding PNG")?;
        writer.finish().context("encoding PNG")?;
    }
    Ok(out)
}

/// Renders `fig` in the given format and returns the file contents.
pub fn render(fig: &Figure, format: Format) -> Result<Vec<u8>> {
    match format {
        Format::Svg => render_svg(fig).map(String::into_bytes),
        Format::Png => render_png(fig),
    }
}

// ---------------------------------------------------------------------------
// Style constants (shared by the submodules)

const FIG_TITLE_PX: u32 = 24;
const TITLE_PX: u32 = 20;
const AXIS_LABEL_PX: u32 = 16;
const TICK_PX: u32 = 13;
const LEGEND_PX: u32 = 13;
const REF_LABEL_PX: u32 = 12;

const LEGEND_MARGIN: u32 = 7;
const LEGEND_SAMPLE: u32 = 32;
const LEGEND_INSET: i32 = 5;

const MARGIN_TOP: u32 = 8;
const MARGIN_RIGHT: u32 = 20;
const MARGIN_BOTTOM: u32 = 6;
const MARGIN_LEFT: u32 = 8;
const X_LABEL_AREA: u32 = 50;

const MAX_SIDE: u32 = 16_384;
const MAX_PIXELS: u64 = 64_000_000;

/// Fixed, colour-blind-friendly-ish palette (Tableau 10 without grey, which
/// is reserved for reference lines).
const PALETTE: [RGBColor; 9] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const TEXT_COLOR: RGBColor = RGBColor(20, 20, 20);
const REF_COLOR: RGBColor = RGBColor(120, 120, 120);
const VLINE_COLOR: RGBColor = RGBColor(70, 70, 70);
const AXIS_COLOR: RGBColor = RGBColor(60, 60, 60);
const BOLD_MESH: RGBColor = RGBColor(222, 222, 222);
const LIGHT_MESH: RGBColor = RGBColor(242, 242, 242);

// ---------------------------------------------------------------------------
// Figure layout

fn grid(fig: &Figure) -> Result<(usize, usize)> {
    if fig.panels.is_empty() {
        return Err(Error::NoPanels {
            title: fig.title.clone(),
        });
    }
    if fig.columns == 0 {
        return Err(Error::NoColumns {
            title: fig.title.clone(),
        });
    }
    let cols = fig.columns.min(fig.panels.len());
    let rows = fig.panels.len().div_ceil(cols);
    Ok((rows, cols))
}

fn title_height(title: &str) -> Result<u32> {
    if title.is_empty() {
        return Ok(0);
    }
    let (_, h) = text_size(title, FIG_TITLE_PX)?;
    Ok(h.max(FIG_TITLE_PX) + 16)
}

fn figure_size(fig: &Figure) -> Result<(u32, u32)> {
    let (rows, cols) = grid(fig)?;
    if fig.panel_width < 200 || fig.panel_height < 150 {
        return Err(Error::PanelTooSmall {
            width: fig.panel_width,
            height: fig.panel_height,
        });
    }
    ensure_font()?;
    let w = cols as u64 * u64::from(fig.panel_width);
    let h = rows as u64 * u64::from(fig.panel_height) + u64::from(title_height(&fig.title)?);
    if w > u64::from(MAX_SIDE) || h > u64::from(MAX_SIDE) || w * h > MAX_PIXELS {
        return Err(Error::FigureTooLarge {
            width: w,
            height: h,
        });
    }
    // Both fit in u32 thanks to the MAX_SIDE check.
    Ok((w as u32, h as u32))
}

fn draw_figure<DB>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).context("clearing canvas")?;
    let (rows, cols) = grid(fig)?;
    let th = title_height(&fig.title)?;
    let body = if th > 0 {
        let (top, body) = root.split_vertically(th);
        let (w, h) = top.dim_in_pixel();
        let style = TextStyle::from(font(FIG_TITLE_PX))
            .color(&TEXT_COLOR)
            .pos(Pos::new(HPos::Center, VPos::Center));
        top.draw(&Text::new(
            fig.title.clone(),
            ((w / 2) as i32, (h / 2) as i32 + 2),
            style,
        ))
        .context("drawing figure title")?;
        body
    } else {
        root.clone()
    };
    let cells = body.split_evenly((rows, cols));
    for (i, (panel, cell)) in fig.panels.iter().zip(cells.iter()).enumerate() {
        draw_panel(cell, panel).map_err(|e| Error::Panel {
            index: i + 1,
            title: panel.title.clone(),
            source: Box::new(e),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;

/// At most `max_points` points of (x, y) that keep the envelope: the minimum and maximum of
/// each bucket of consecutive samples, in order.
pub fn decimate(x: &[f64], y: &[f64], max_points: usize) -> (Vec<f64>, Vec<f64>) {
    let n = x.len().min(y.len());
    decimate_by(&|k| x[k], &y[..n], max_points)
}

/// [`decimate`] with the abscissa computed per sample, so that a full-length time vector need
/// not be built.
pub fn decimate_by(x: &dyn Fn(usize) -> f64, y: &[f64], max_points: usize) -> (Vec<f64>, Vec<f64>) {
    let n = y.len();
    // A series that fits is kept whole; a longer one in buckets of two points each, rounded
    // up so that the count stays within the budget.
    let bucket = if n <= max_points {
        1
    } else {
        n.div_ceil((max_points / 2).max(1))
    };
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    for start in (0..n).step_by(bucket) {
        let stop = (start + bucket).min(n);
        let (mut lo, mut hi) = (start, start);
        for k in start..stop {
            if y[k] < y[lo] {
                lo = k;
            }
            if y[k] > y[hi] {
                hi = k;
            }
        }
        for k in if lo <= hi { [lo, hi] } else { [hi, lo] } {
            let xk = x(k);
            if xs.last() != Some(&xk) {
                xs.push(xk);
                ys.push(y[k]);
            }
        }
    }
    (xs, ys)
}
