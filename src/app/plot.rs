//! Rendering of line plots (step responses, Bode plots, disturbance
//! responses) to SVG or PNG, entirely in memory.
//!
//! A [`Figure`] holds a title and a grid of [`Panel`]s; each panel has its own
//! axes, title, legend, data [`Series`] and reference lines ([`HLine`],
//! [`VLine`]). [`render_svg`], [`render_png`] and [`render`] turn a figure
//! into bytes; writing them to disk is left to the caller.
//!
//! Text is rasterised with the DejaVu Sans font embedded in the binary, so
//! PNG output does not depend on any font installed on the machine.

use std::path::Path;
use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, ScaleFont, point};
use anyhow::{Context, Result, anyhow, bail};
use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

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
            _ => bail!(
                "cannot tell the image format of {}: use .svg or .png",
                p.display()
            ),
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
// Fonts and style constants

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../data/fonts/DejaVuSans.ttf");
static FONT_STATE: OnceLock<Result<(), String>> = OnceLock::new();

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

fn ensure_font() -> Result<()> {
    FONT_STATE
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVu Sans font could not be loaded".to_string())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

fn font(size: u32) -> FontDesc<'static> {
    (FONT, size).into_font()
}

fn text_size(text: &str, size: u32) -> Result<(u32, u32)> {
    font(size)
        .box_size(text)
        .map_err(|e| anyhow!("measuring text {text:?}: {e}"))
}

// ---------------------------------------------------------------------------
// Bitmap text

/// The embedded font, parsed once.
fn embedded_font() -> Result<&'static FontRef<'static>> {
    static PARSED: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    PARSED
        .get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or_else(|| anyhow!("the embedded DejaVu Sans font could not be parsed"))
}

/// Bitmap backend whose text rendering places glyphs on a common baseline.
///
/// plotters 0.3.7's `ab_glyph` text drawing aligns every glyph by its own
/// bounding box, which lifts '.' and ',' to mid-height and drops the side
/// bearings; this wrapper rasterises text itself with `ab_glyph` and
/// delegates everything else to [`BitMapBackend`]. Text measurement is left
/// to plotters (same advance widths and box height), so layout matches.
struct CrispText<'a> {
    inner: BitMapBackend<'a, RGBPixel>,
    font: &'static FontRef<'static>,
    /// Cap height of the font per pixel of font size.
    cap_per_px: f32,
}

impl<'a> CrispText<'a> {
    fn new(inner: BitMapBackend<'a, RGBPixel>) -> Result<Self> {
        let font = embedded_font()?;
        let probe = 100.0;
        let cap = font
            .outline_glyph(font.glyph_id('H').with_scale(probe))
            .map_or(0.7 * probe, |g| g.px_bounds().height());
        Ok(CrispText {
            inner,
            font,
            cap_per_px: cap / probe,
        })
    }
}

type BackendResult<E> = std::result::Result<(), DrawingErrorKind<E>>;

impl DrawingBackend for CrispText<'_> {
    type ErrorType = <BitMapBackend<'static, RGBPixel> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> BackendResult<Self::ErrorType> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> BackendResult<Self::ErrorType> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> BackendResult<Self::ErrorType> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> BackendResult<Self::ErrorType> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> BackendResult<Self::ErrorType> {
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let size = style.size() as f32;
        let font = self.font;
        let scaled = font.as_scaled(size);
        // Same box as plotters' estimate: summed advances, height size/1.24.
        let mut glyphs = Vec::with_capacity(text.len());
        let mut x = 0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                x += scaled.kern(p, id);
            }
            glyphs.push((id, x));
            x += scaled.h_advance(id);
            prev = Some(id);
        }
        let width = x as i32;
        let height = (f64::from(size) / 1.24) as i32;
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        // Capital letters centred in the layout box.
        let baseline = (height as f32 + self.cap_per_px * size) / 2.0;
        let trans = style.transform();
        let (w, h) = self.get_size();
        let mut result = Ok(());
        for (id, gx) in glyphs {
            let glyph = id.with_scale_and_position(size, point(gx, baseline.round()));
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            let (bx, by) = (b.min.x as i32 + dx, b.min.y as i32 + dy);
            outline.draw(|px, py, cov| {
                if cov <= 0.0 || result.is_err() {
                    return;
                }
                let (tx, ty) = trans.transform(bx + px as i32, by + py as i32);
                let (x, y) = (pos.0 + tx, pos.1 + ty);
                if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                    let c = BackendColor {
                        alpha: color.alpha * f64::from(cov.min(1.0)),
                        rgb: color.rgb,
                    };
                    result = self.inner.draw_pixel((x, y), c);
                }
            });
            result
                .as_ref()
                .map_err(|_| DrawingErrorKind::FontError(Box::new(TextError)))?;
        }
        result
    }
}

#[derive(Debug)]
struct TextError;

impl std::fmt::Display for TextError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("drawing text failed")
    }
}

impl std::error::Error for TextError {}

// ---------------------------------------------------------------------------
// Figure layout

fn grid(fig: &Figure) -> Result<(usize, usize)> {
    if fig.panels.is_empty() {
        bail!("figure {:?} has no panels", fig.title);
    }
    if fig.columns == 0 {
        bail!("figure {:?}: columns must be at least 1", fig.title);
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
        bail!(
            "panel size {}x{} px is too small (minimum 200x150)",
            fig.panel_width,
            fig.panel_height
        );
    }
    ensure_font()?;
    let w = cols as u64 * u64::from(fig.panel_width);
    let h = rows as u64 * u64::from(fig.panel_height) + u64::from(title_height(&fig.title)?);
    if w > u64::from(MAX_SIDE) || h > u64::from(MAX_SIDE) || w * h > MAX_PIXELS {
        bail!("figure of {w}x{h} px is too large");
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
        draw_panel(cell, panel).with_context(|| format!("panel {} ({:?})", i + 1, panel.title))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Axes: ranges, ticks and tick labels

/// One axis in "axis space": the data value itself for a linear axis,
/// `log10(value)` for a logarithmic one.
#[derive(Debug, Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
    major: Vec<f64>,
    minor: Vec<f64>,
    /// Spacing of major ticks (linear axes; data units).
    step: f64,
    /// Use scientific notation for tick labels (linear axes).
    sci: bool,
}

impl Axis {
    fn new(lo: f64, hi: f64, log: bool, max_ticks: usize) -> Axis {
        let mut axis = Axis {
            lo,
            hi,
            log,
            major: Vec::new(),
            minor: Vec::new(),
            step: 1.0,
            sci: false,
        };
        if log {
            axis.log_ticks(max_ticks);
        } else {
            axis.linear_ticks(max_ticks);
        }
        axis
    }

    fn linear_ticks(&mut self, max_ticks: usize) {
        let (lo, hi) = (self.lo, self.hi);
        let step = nice_step((hi - lo) / max_ticks.max(2) as f64);
        self.step = step;
        let eps = step * 1e-9;
        let k0 = (lo / step - 1e-9).ceil() as i64;
        let k1 = (hi / step + 1e-9).floor() as i64;
        for k in k0..=k1 {
            let v = k as f64 * step;
            if v >= lo - eps && v <= hi + eps {
                self.major.push(if v.abs() < eps { 0.0 } else { v });
            }
            let m = (k as f64 + 0.5) * step;
            if m >= lo && m <= hi {
                self.minor.push(m);
            }
        }
        let m = (k0 as f64 - 0.5) * step;
        if m >= lo {
            self.minor.insert(0, m);
        }
        let big = lo.abs().max(hi.abs());
        self.sci = big >= 1e5 || (big < 1e-3 && big > 0.0);
    }

    fn log_ticks(&mut self, max_ticks: usize) {
        let (lo, hi) = (self.lo, self.hi);
        let eps = 1e-9;
        let d0 = (lo - eps).floor() as i64;
        let d1 = (hi + eps).ceil() as i64;
        let decades: Vec<i64> = (d0..=d1)
            .filter(|&d| d as f64 >= lo - eps && d as f64 <= hi + eps)
            .collect();
        if decades.len() >= 2 {
            // Label every decade, or every 2nd, 3rd, 5th, ... aligned to 10^0.
            let max = max_ticks.max(2);
            let stride = [1i64, 2, 3, 5, 10, 20, 50, 100]
                .into_iter()
                .find(|&k| decades.iter().filter(|&&d| d.rem_euclid(k) == 0).count() <= max)
                .unwrap_or(100);
            for &d in &decades {
                if d.rem_euclid(stride) == 0 {
                    self.major.push(d as f64);
                } else {
                    self.minor.push(d as f64);
                }
            }
            if stride == 1 && decades.len() <= 12 {
                for d in d0..d1 {
                    for m in 2..=9 {
                        let v = d as f64 + f64::from(m).log10();
                        if v > lo && v < hi {
                            self.minor.push(v);
                        }
                    }
                }
            }
            return;
        }
        // Less than two whole decades: 1-2-5 or 1..9 multiples.
        for mults in [&[1u32, 2, 5][..], &[1, 2, 3, 4, 5, 6, 7, 8, 9][..]] {
            self.major.clear();
            for d in d0..=d1 {
                for &m in mults {
                    let v = d as f64 + f64::from(m).log10();
                    if v >= lo - eps && v <= hi + eps {
                        self.major.push(v);
                    }
                }
            }
            if self.major.len() >= 3 {
                break;
            }
        }
    }

    fn span(&self) -> f64 {
        self.hi - self.lo
    }

    /// Tick label for the axis-space value `v`.
    fn label(&self, v: f64) -> String {
        if self.log {
            format_log_tick(v)
        } else {
            format_linear_tick(v, self.step, self.sci)
        }
    }

    fn to_px(&self, v: f64, len: f64, flip: bool) -> f64 {
        let t = (v - self.lo) / self.span();
        if flip { (1.0 - t) * len } else { t * len }
    }
}

fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let nice = if norm <= 1.0 + 1e-9 {
        1.0
    } else if norm <= 2.0 + 1e-9 {
        2.0
    } else if norm <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn decimals_for(step: f64) -> usize {
    (0..=15)
        .find(|&d| {
            let s = step * 10f64.powi(d as i32);
            (s - s.round()).abs() < 1e-6 * s.max(1.0)
        })
        .unwrap_or(15)
}

fn format_linear_tick(v: f64, step: f64, sci: bool) -> String {
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    if v == 0.0 && sci {
        return "0".to_string();
    }
    if sci {
        // Fewest mantissa digits that still tell neighbouring ticks apart.
        for d in 0..=6 {
            let s = format!("{v:.d$e}");
            if s.parse::<f64>().is_ok_and(|p| (p - v).abs() <= step * 1e-3) {
                return s;
            }
        }
        format!("{v:.6e}")
    } else {
        let d = decimals_for(step);
        format!("{v:.d$}")
    }
}

fn format_log_tick(v: f64) -> String {
    let value = 10f64.powf(v);
    let d = v.round();
    if (v - d).abs() < 1e-9 {
        let d = d as i32;
        return if (-3..=4).contains(&d) {
            let dec = (-d).max(0) as usize;
            format!("{:.dec$}", 10f64.powi(d))
        } else {
            format!("1e{d}")
        };
    }
    if (1e-3..1e5).contains(&value) {
        for dec in 0..=6 {
            let s = format!("{value:.dec$}");
            if s.parse::<f64>()
                .is_ok_and(|p| (p - value).abs() <= value * 1e-6)
            {
                return s;
            }
        }
    }
    let s = format!("{value:.0e}");
    if s.parse::<f64>()
        .is_ok_and(|p| (p - value).abs() <= value * 1e-6)
    {
        s
    } else {
        format!("{value:.2e}")
    }
}

fn check_range(r: (f64, f64), log: bool, what: &str) -> Result<(f64, f64)> {
    let (lo, hi) = r;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        bail!("{what} range ({lo}, {hi}) must be finite with min < max");
    }
    if log {
        if lo <= 0.0 {
            bail!("{what} range ({lo}, {hi}) must be positive on a logarithmic axis");
        }
        Ok((lo.log10(), hi.log10()))
    } else {
        Ok((lo, hi))
    }
}

/// Automatic linear range from the finite values (already in axis space).
fn auto_linear(values: impl Iterator<Item = f64>) -> Result<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return Ok((0.0, 1.0));
    }
    let span = hi - lo;
    if !span.is_finite() {
        bail!("data range ({lo}, {hi}) is too large to plot");
    }
    let big = lo.abs().max(hi.abs());
    if span <= big * 1e-12 {
        let c = 0.5 * (lo + hi);
        let half = if c == 0.0 { 1.0 } else { c.abs() * 0.1 };
        return Ok((c - half, c + half));
    }
    Ok((lo - 0.05 * span, hi + 0.05 * span))
}

/// Automatic logarithmic range (axis space = log10) snapped to whole decades.
fn auto_log(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let (a, b) = ((lo + 1e-9).floor(), (hi - 1e-9).ceil());
    if b > a { (a, b) } else { (a, a + 1.0) }
}

// ---------------------------------------------------------------------------
// Data preparation

/// A series converted to axis space and split into runs of consecutive
/// drawable points.
struct Prepared {
    runs: Vec<Vec<(f64, f64)>>,
}

fn prepare(s: &Series, log_x: bool) -> Result<Prepared> {
    if s.x.len() != s.y.len() {
        bail!(
            "series {:?} has {} x values but {} y values",
            s.label,
            s.x.len(),
            s.y.len()
        );
    }
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&x, &y) in s.x.iter().zip(&s.y) {
        let xa = if log_x && x > 0.0 { x.log10() } else { x };
        let ok = xa.is_finite() && y.is_finite() && (!log_x || x > 0.0);
        if ok {
            cur.push((xa, y));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    Ok(Prepared { runs })
}

/// Clips a polyline to the rectangle; returns the visible pieces.
fn clip_polyline(run: &[(f64, f64)], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |p: (f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    if run.len() == 1 {
        if inside(run[0]) {
            out.push(vec![run[0]]);
        }
        return out;
    }
    for w in run.windows(2) {
        let (a, b) = (w[0], w[1]);
        match clip_segment(a, b, x, y) {
            Some((p, q, clipped_start, clipped_end)) => {
                if cur.is_empty() || clipped_start {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                    cur.push(p);
                }
                cur.push(q);
                if clipped_end {
                    out.push(std::mem::take(&mut cur));
                }
            }
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Clipped segment: end points, and whether the start / end was moved.
type ClippedSegment = ((f64, f64), (f64, f64), bool, bool);

/// Liang–Barsky clipping. Returns the clipped end points and whether each
/// end was moved.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<ClippedSegment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    let p = (a.0 + t0 * dx, a.1 + t0 * dy);
    let q = (a.0 + t1 * dx, a.1 + t1 * dy);
    Some((p, q, t0 > 0.0, t1 < 1.0))
}

// ---------------------------------------------------------------------------
// Legend placement

/// Coarse occupancy grid over the plot area, used to put the legend where it
/// covers nothing.
#[derive(Clone)]
struct Occupancy {
    cols: usize,
    rows: usize,
    cell: f64,
    cells: Vec<bool>,
}

impl Occupancy {
    const CELL: f64 = 5.0;

    fn new(w: f64, h: f64) -> Occupancy {
        let cols = (w / Self::CELL).ceil().max(1.0) as usize;
        let rows = (h / Self::CELL).ceil().max(1.0) as usize;
        Occupancy {
            cols,
            rows,
            cell: Self::CELL,
            cells: vec![false; cols * rows],
        }
    }

    fn mark(&mut self, px: f64, py: f64) {
        if !(px.is_finite() && py.is_finite()) {
            return;
        }
        let c = (px / self.cell).floor();
        let r = (py / self.cell).floor();
        if c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows {
            self.cells[r as usize * self.cols + c as usize] = true;
        }
    }

    fn mark_segment(&mut self, a: (f64, f64), b: (f64, f64)) {
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let n = (len / (self.cell * 0.5)).ceil().min(1e5) as usize;
        for i in 0..=n {
            let t = if n == 0 { 0.0 } else { i as f64 / n as f64 };
            self.mark(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        }
    }

    fn mark_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let mut y = y0;
        while y <= y1 {
            let mut x = x0;
            while x <= x1 {
                self.mark(x, y);
                x += self.cell * 0.5;
            }
            y += self.cell * 0.5;
        }
    }

    /// Number of occupied cells overlapping the pixel rectangle.
    fn count(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> usize {
        let c0 = (x0 / self.cell).floor().max(0.0) as usize;
        let r0 = (y0 / self.cell).floor().max(0.0) as usize;
        let c1 = ((x1 / self.cell).floor().max(0.0) as usize).min(self.cols - 1);
        let r1 = ((y1 / self.cell).floor().max(0.0) as usize).min(self.rows - 1);
        let mut n = 0;
        for r in r0..=r1 {
            for c in c0..=c1 {
                n += usize::from(self.cells[r * self.cols + c]);
            }
        }
        n
    }
}

#[derive(Debug, Clone, Copy)]
enum Corner {
    UpperRight,
    LowerRight,
    UpperLeft,
    LowerLeft,
}

impl Corner {
    const ALL: [Corner; 4] = [
        Corner::UpperRight,
        Corner::LowerRight,
        Corner::UpperLeft,
        Corner::LowerLeft,
    ];

    /// Legend box (x0, y0, x1, y1) in plot-area pixels, with a small halo.
    fn rect(self, w: f64, h: f64, lw: f64, lh: f64) -> (f64, f64, f64, f64) {
        let inset = f64::from(LEGEND_INSET);
        let halo = 3.0;
        let (x0, y0) = match self {
            Corner::UpperRight => (w - lw - inset, inset),
            Corner::LowerRight => (w - lw - inset, h - lh - inset),
            Corner::UpperLeft => (inset, inset),
            Corner::LowerLeft => (inset, h - lh - inset),
        };
        (x0 - halo, y0 - halo, x0 + lw + halo, y0 + lh + halo)
    }

    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

fn legend_size(labels: &[&str]) -> Result<(f64, f64)> {
    let style = TextStyle::from(font(LEGEND_PX));
    let mut text = MultiLineText::<(i32, i32), &str>::new((0, 0), &style);
    for l in labels {
        text.push_line(*l);
    }
    let (w, h) = text
        .estimate_dimension()
        .map_err(|e| anyhow!("measuring legend: {e}"))?;
    let m = f64::from(LEGEND_MARGIN);
    Ok((
        f64::from(w) + f64::from(LEGEND_SAMPLE) + 2.0 * m,
        f64::from(h) + 2.0 * m,
    ))
}

// ---------------------------------------------------------------------------
// Panel drawing

struct RefLabel {
    text: String,
    /// Anchor in axis space.
    at: (f64, f64),
    /// Pixel offset from the anchor.
    offset: (i32, i32),
    pos: Pos,
}

impl RefLabel {
    /// Pixel rectangle of the label inside the plot area.
    fn rect(&self, xa: &Axis, ya: &Axis, w: f64, h: f64) -> Result<(f64, f64, f64, f64)> {
        let (tw, th) = text_size(&self.text, REF_LABEL_PX)?;
        let (tw, th) = (f64::from(tw), f64::from(th));
        let px = xa.to_px(self.at.0, w, false) + f64::from(self.offset.0);
        let py = ya.to_px(self.at.1, h, true) + f64::from(self.offset.1);
        let x0 = match self.pos.h_pos {
            HPos::Left => px,
            HPos::Center => px - tw / 2.0,
            HPos::Right => px - tw,
        };
        let y0 = match self.pos.v_pos {
            VPos::Top => py,
            VPos::Center => py - th / 2.0,
            VPos::Bottom => py - th,
        };
        Ok((x0, y0, x0 + tw, y0 + th))
    }
}

/// Marks the series and reference lines of a panel in an occupancy grid.
fn base_occupancy(
    prepared: &[Prepared],
    panel: &Panel,
    xa: &Axis,
    ya: &Axis,
    plot_w: f64,
    plot_h: f64,
) -> Occupancy {
    let mut occ = Occupancy::new(plot_w, plot_h);
    let to_px = |p: (f64, f64)| (xa.to_px(p.0, plot_w, false), ya.to_px(p.1, plot_h, true));
    for p in prepared {
        for run in &p.runs {
            for piece in clip_polyline(run, (xa.lo, xa.hi), (ya.lo, ya.hi)) {
                if piece.len() == 1 {
                    let (px, py) = to_px(piece[0]);
                    occ.mark(px, py);
                }
                for w in piece.windows(2) {
                    occ.mark_segment(to_px(w[0]), to_px(w[1]));
                }
            }
        }
    }
    for h in &panel.hlines {
        if h.y >= ya.lo && h.y <= ya.hi {
            let py = ya.to_px(h.y, plot_h, true);
            occ.mark_segment((0.0, py), (plot_w, py));
        }
    }
    for v in &panel.vlines {
        if let Some(x) = axis_x(v.x, panel.log_x).filter(|x| *x >= xa.lo && *x <= xa.hi) {
            let px = xa.to_px(x, plot_w, false);
            occ.mark_segment((px, 0.0), (px, plot_h));
        }
    }
    occ
}

/// Places the labels of reference lines where they cover the fewest curves:
/// horizontal-line labels at either end, above or below the line (above is
/// preferred for the topmost line, below for the others); vertical-line
/// labels near the top, right or left of the line.
fn place_ref_labels(
    panel: &Panel,
    xa: &Axis,
    ya: &Axis,
    plot_w: f64,
    plot_h: f64,
    occ: &Occupancy,
) -> Result<Vec<RefLabel>> {
    let mut occ = occ.clone();
    let mut out = Vec::new();
    let mut place = |candidates: Vec<RefLabel>, occ: &mut Occupancy| -> Result<()> {
        let mut best: Option<(usize, RefLabel)> = None;
        for c in candidates {
            let (x0, y0, x1, y1) = c.rect(xa, ya, plot_w, plot_h)?;
            let outside = x0 < 0.0 || y0 < 0.0 || x1 > plot_w || y1 > plot_h;
            let score = occ.count(x0, y0, x1, y1) + if outside { 1_000_000 } else { 0 };
            if best.as_ref().is_none_or(|(b, _)| score < *b) {
                best = Some((score, c));
            }
        }
        if let Some((_, l)) = best {
            let (x0, y0, x1, y1) = l.rect(xa, ya, plot_w, plot_h)?;
            occ.mark_rect(x0, y0, x1, y1);
            out.push(l);
        }
        Ok(())
    };

    let mut hl: Vec<(f64, &str)> = panel
        .hlines
        .iter()
        .filter_map(|h| h.label.as_deref().map(|l| (h.y, l)))
        .filter(|(y, l)| !l.is_empty() && y.is_finite() && *y >= ya.lo && *y <= ya.hi)
        .collect();
    hl.sort_by(|a, b| a.0.total_cmp(&b.0));
    let top = hl.len().saturating_sub(1);
    for (i, (y, l)) in hl.into_iter().enumerate() {
        let sides = if i == top {
            [true, false]
        } else {
            [false, true]
        };
        let mut candidates = Vec::new();
        for above in sides {
            for left in [true, false] {
                candidates.push(RefLabel {
                    text: l.to_string(),
                    at: (if left { xa.lo } else { xa.hi }, y),
                    offset: (if left { 5 } else { -5 }, if above { -3 } else { 3 }),
                    pos: Pos::new(
                        if left { HPos::Left } else { HPos::Right },
                        if above { VPos::Bottom } else { VPos::Top },
                    ),
                });
            }
        }
        place(candidates, &mut occ)?;
    }
    for v in &panel.vlines {
        let Some(l) = v.label.as_deref().filter(|l| !l.is_empty()) else {
            continue;
        };
        let Some(x) = axis_x(v.x, panel.log_x).filter(|x| *x >= xa.lo && *x <= xa.hi) else {
            continue;
        };
        let candidates = [true, false]
            .into_iter()
            .map(|right| RefLabel {
                text: l.to_string(),
                at: (x, ya.hi),
                offset: (if right { 5 } else { -5 }, 5),
                pos: Pos::new(if right { HPos::Left } else { HPos::Right }, VPos::Top),
            })
            .collect();
        place(candidates, &mut occ)?;
    }
    Ok(out)
}

fn axis_x(x: f64, log: bool) -> Option<f64> {
    if !x.is_finite() {
        None
    } else if log {
        (x > 0.0).then(|| x.log10())
    } else {
        Some(x)
    }
}

fn y_label_area(ya: &Axis, panel: &Panel) -> Result<u32> {
    let mut tick_w = 0;
    for &v in &ya.major {
        tick_w = tick_w.max(text_size(&ya.label(v), TICK_PX)?.0);
    }
    let desc = if panel.y_label.is_empty() {
        0
    } else {
        AXIS_LABEL_PX + 10
    };
    Ok(tick_w + desc + 16)
}

fn draw_panel<DB>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let log_x = panel.log_x;
    let prepared = panel
        .series
        .iter()
        .map(|s| prepare(s, log_x))
        .collect::<Result<Vec<_>>>()?;

    // Horizontal range.
    let (x_lo, x_hi) = match panel.x_range {
        Some(r) => check_range(r, log_x, "x")?,
        None => {
            let xs = prepared
                .iter()
                .flat_map(|p| p.runs.iter().flatten().map(|q| q.0))
                .chain(panel.vlines.iter().filter_map(|v| axis_x(v.x, log_x)));
            if log_x {
                auto_log(xs)
            } else {
                auto_linear(xs)?
            }
        }
    };
    // Vertical data extent within the visible horizontal range.
    let visible_y = || {
        prepared
            .iter()
            .flat_map(|p| p.runs.iter().flatten())
            .filter(move |q| q.0 >= x_lo && q.0 <= x_hi)
            .map(|q| q.1)
            .chain(panel.hlines.iter().map(|h| h.y).filter(|y| y.is_finite()))
    };
    let (y_lo, mut y_hi) = match panel.y_range {
        Some(r) => check_range(r, false, "y")?,
        None => auto_linear(visible_y())?,
    };

    // Panel title.
    let inner = if panel.title.is_empty() {
        area.clone()
    } else {
        let style = TextStyle::from(font(TITLE_PX)).color(&TEXT_COLOR);
        area.titled(&panel.title, style)
            .context("drawing panel title")?
    };
    let (iw, ih) = inner.dim_in_pixel();
    let plot_h = f64::from(ih.saturating_sub(MARGIN_TOP + MARGIN_BOTTOM + X_LABEL_AREA)).max(20.0);
    let y_ticks = ((plot_h / 45.0) as usize).clamp(3, 10);

    let mut ya = Axis::new(y_lo, y_hi, false, y_ticks);
    let mut yl_area = y_label_area(&ya, panel)?;
    let plot_w_of =
        |yl: u32| f64::from(iw.saturating_sub(MARGIN_LEFT + MARGIN_RIGHT + yl)).max(20.0);
    let plot_w = plot_w_of(yl_area);
    let x_ticks = ((plot_w / 90.0) as usize).clamp(2, 10);
    let xa = Axis::new(x_lo, x_hi, log_x, x_ticks);

    // Reference-line labels, then the legend, where they cover nothing.
    let labels: Vec<&str> = panel
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let layout = |ya: &Axis, plot_w: f64| -> Result<(Occupancy, Vec<RefLabel>)> {
        let mut occ = base_occupancy(&prepared, panel, &xa, ya, plot_w, plot_h);
        let refs = place_ref_labels(panel, &xa, ya, plot_w, plot_h, &occ)?;
        for l in &refs {
            let (x0, y0, x1, y1) = l.rect(&xa, ya, plot_w, plot_h)?;
            occ.mark_rect(x0, y0, x1, y1);
        }
        Ok((occ, refs))
    };
    let (occ, mut refs) = layout(&ya, plot_w)?;
    let mut corner = Corner::UpperRight;
    if !labels.is_empty() {
        let (lw, lh) = legend_size(&labels)?;
        let best = |occ: &Occupancy, plot_w: f64| {
            Corner::ALL
                .iter()
                .map(|&c| {
                    let (x0, y0, x1, y1) = c.rect(plot_w, plot_h, lw, lh);
                    (occ.count(x0, y0, x1, y1), c)
                })
                .min_by_key(|(n, _)| *n)
                .unwrap_or((0, Corner::UpperRight))
        };
        let (n, c) = best(&occ, plot_w);
        corner = c;
        // No free corner: make head room above the data when the range is
        // ours to choose.
        let frac = (lh + 2.0 * f64::from(LEGEND_INSET) + 4.0) / plot_h;
        if n > 0 && panel.y_range.is_none() && frac < 0.6 {
            let data_hi = visible_y().filter(|v| v.is_finite()).fold(y_lo, f64::max);
            let new_hi = (data_hi - frac * y_lo) / (1.0 - frac);
            if new_hi.is_finite() && new_hi > y_hi {
                y_hi = new_hi;
                ya = Axis::new(y_lo, y_hi, false, y_ticks);
                yl_area = y_label_area(&ya, panel)?;
                let plot_w = plot_w_of(yl_area);
                let (occ, r) = layout(&ya, plot_w)?;
                refs = r;
                corner = best(&occ, plot_w).1;
            }
        }
    }

    let x_spec = TickCoord::new(&xa);
    let y_spec = TickCoord::new(&ya);
    let mut chart = ChartBuilder::on(&inner)
        .margin_top(MARGIN_TOP)
        .margin_right(MARGIN_RIGHT)
        .margin_bottom(MARGIN_BOTTOM)
        .margin_left(MARGIN_LEFT)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(yl_area)
        .build_cartesian_2d::<_, _>(x_spec, y_spec)
        .context("building chart")?;

    let x_fmt = |v: &f64| xa.label(*v);
    let y_fmt = |v: &f64| ya.label(*v);
    let tick_style = TextStyle::from(font(TICK_PX)).color(&TEXT_COLOR);
    let desc_style = TextStyle::from(font(AXIS_LABEL_PX)).color(&TEXT_COLOR);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .axis_desc_style(desc_style)
        .label_style(tick_style)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(BOLD_MESH)
        .light_line_style(LIGHT_MESH)
        .axis_style(AXIS_COLOR)
        .draw()
        .context("drawing axes")?;

    draw_reference_lines(&mut chart, panel, &xa, &ya, refs)?;

    // Series, each clipped to the plot area.
    for (i, (s, p)) in panel.series.iter().zip(&prepared).enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        for run in &p.runs {
            for piece in clip_polyline(run, (xa.lo, xa.hi), (ya.lo, ya.hi)) {
                if piece.len() == 1 {
                    chart
                        .draw_series(std::iter::once(Circle::new(piece[0], 2, style.filled())))
                        .context("drawing series")?;
                } else if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(piece.iter().copied(), 9, 6, style))
                        .context("drawing series")?;
                } else {
                    chart
                        .draw_series(LineSeries::new(piece.iter().copied(), style))
                        .context("drawing series")?;
                }
            }
        }
        if !s.label.is_empty() {
            let anno = chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .context("drawing legend entry")?;
            anno.label(s.label.as_str());
            let len = LEGEND_SAMPLE as i32 - 8;
            if s.dashed {
                anno.legend(move |(x, y)| {
                    DashedPathElement::new(vec![(x, y), (x + len, y)], 7, 4, style)
                });
            } else {
                anno.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + len, y)], style));
            }
        }
    }

    if !labels.is_empty() {
        chart
            .configure_series_labels()
            .position(corner.position())
            .margin(LEGEND_MARGIN)
            .legend_area_size(LEGEND_SAMPLE)
            .label_font(TextStyle::from(font(LEGEND_PX)).color(&TEXT_COLOR))
            .background_style(WHITE)
            .border_style(RGBColor(170, 170, 170))
            .draw()
            .context("drawing legend")?;
    }
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickCoord, TickCoord>>;

/// A linear axis (in axis space) with our own major and minor tick
/// positions; tick labels come from the mesh's label formatter.
struct TickCoord {
    inner: RangedCoordf64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl TickCoord {
    fn new(a: &Axis) -> TickCoord {
        TickCoord {
            inner: (a.lo..a.hi).into(),
            major: a.major.clone(),
            minor: a.minor.clone(),
        }
    }
}

impl Ranged for TickCoord {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

fn draw_reference_lines<DB>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    xa: &Axis,
    ya: &Axis,
    refs: Vec<RefLabel>,
) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let h_style = ShapeStyle {
        color: REF_COLOR.to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    for h in &panel.hlines {
        if h.y.is_finite() && h.y >= ya.lo && h.y <= ya.hi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(xa.lo, h.y), (xa.hi, h.y)],
                    6,
                    4,
                    h_style,
                ))
                .context("drawing horizontal line")?;
        }
    }
    let v_style = ShapeStyle {
        color: VLINE_COLOR.to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    for v in &panel.vlines {
        if let Some(x) = axis_x(v.x, panel.log_x).filter(|x| *x >= xa.lo && *x <= xa.hi) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x, ya.lo), (x, ya.hi)],
                    2,
                    3,
                    v_style,
                ))
                .context("drawing vertical line")?;
        }
    }
    for l in refs {
        let style = TextStyle::from(font(REF_LABEL_PX))
            .color(&RGBColor(60, 60, 60))
            .pos(l.pos);
        chart
            .plotting_area()
            .draw(&(EmptyElement::at(l.at) + Text::new(l.text, l.offset, style)))
            .context("drawing reference line label")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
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
}
