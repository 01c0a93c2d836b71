//! The embedded DejaVu Sans font: registration with plotters, text
//! measurement, and [`CrispText`], the bitmap backend wrapper that draws
//! PNG text on a common baseline.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, ScaleFont, point};
use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use super::error::{Error, Result};

const FONT: &str = "sans-serif";
// The crate carries its font (one copy, in `fonts/` beside this crate's Cargo.toml), so it
// builds from the workspace and from a packaged crate alike.
static FONT_BYTES: &[u8] =
    include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/fonts/DejaVuSans.ttf"));
static FONT_STATE: OnceLock<bool> = OnceLock::new();

pub(super) fn ensure_font() -> Result<()> {
    let loaded = *FONT_STATE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if loaded {
        Ok(())
    } else {
        Err(Error::Font("loaded"))
    }
}

pub(super) fn font(size: u32) -> FontDesc<'static> {
    (FONT, size).into_font()
}

pub(super) fn text_size(text: &str, size: u32) -> Result<(u32, u32)> {
    font(size).box_size(text).map_err(|e| Error::Measure {
        what: format!("text {text:?}"),
        message: e.to_string(),
    })
}

/// The embedded font, parsed once.
fn embedded_font() -> Result<&'static FontRef<'static>> {
    static PARSED: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    PARSED
        .get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or(Error::Font("parsed"))
}

/// Bitmap backend whose text rendering places glyphs on a common baseline.
///
/// plotters 0.3.7's `ab_glyph` text drawing aligns every glyph by its own
/// bounding box, which lifts '.' and ',' to mid-height and drops the side
/// bearings; this wrapper rasterises text itself with `ab_glyph` and
/// delegates everything else to [`BitMapBackend`]. Text measurement is left
/// to plotters (same advance widths and box height), so layout matches.
pub(super) struct CrispText<'a> {
    inner: BitMapBackend<'a, RGBPixel>,
    font: &'static FontRef<'static>,
    /// Cap height of the font per pixel of font size.
    cap_per_px: f32,
}

impl<'a> CrispText<'a> {
    pub(super) fn new(inner: BitMapBackend<'a, RGBPixel>) -> Result<Self> {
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
