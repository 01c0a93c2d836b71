//! Placement of the legend and of reference-line labels: a coarse occupancy
//! map of the plot area, the legend's candidate corners and size, and the
//! choice of label positions that cover the fewest curves.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::{Axis, axis_x};
use super::error::{Error, Result};
use super::series::{Prepared, clip_polyline};
use super::text::{font, text_size};
use super::{LEGEND_INSET, LEGEND_MARGIN, LEGEND_PX, LEGEND_SAMPLE, Panel, REF_LABEL_PX};

/// Coarse occupancy grid over the plot area, used to put the legend where it
/// covers nothing.
#[derive(Clone)]
pub(super) struct Occupancy {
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

    pub(super) fn mark_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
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
    pub(super) fn count(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> usize {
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
pub(super) enum Corner {
    UpperRight,
    LowerRight,
    UpperLeft,
    LowerLeft,
}

impl Corner {
    pub(super) const ALL: [Corner; 4] = [
        Corner::UpperRight,
        Corner::LowerRight,
        Corner::UpperLeft,
        Corner::LowerLeft,
    ];

    /// Legend box (x0, y0, x1, y1) in plot-area pixels, with a small halo.
    pub(super) fn rect(self, w: f64, h: f64, lw: f64, lh: f64) -> (f64, f64, f64, f64) {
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

    pub(super) fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

pub(super) fn legend_size(labels: &[&str]) -> Result<(f64, f64)> {
    let style = TextStyle::from(font(LEGEND_PX));
    let mut text = MultiLineText::<(i32, i32), &str>::new((0, 0), &style);
    for l in labels {
        text.push_line(*l);
    }
    let (w, h) = text.estimate_dimension().map_err(|e| Error::Measure {
        what: "legend".into(),
        message: e.to_string(),
    })?;
    let m = f64::from(LEGEND_MARGIN);
    Ok((
        f64::from(w) + f64::from(LEGEND_SAMPLE) + 2.0 * m,
        f64::from(h) + 2.0 * m,
    ))
}

pub(super) struct RefLabel {
    pub(super) text: String,
    /// Anchor in axis space.
    pub(super) at: (f64, f64),
    /// Pixel offset from the anchor.
    pub(super) offset: (i32, i32),
    pub(super) pos: Pos,
}

impl RefLabel {
    /// Pixel rectangle of the label inside the plot area.
    pub(super) fn rect(
        &self,
        xa: &Axis,
        ya: &Axis,
        w: f64,
        h: f64,
    ) -> Result<(f64, f64, f64, f64)> {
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
pub(super) fn base_occupancy(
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
pub(super) fn place_ref_labels(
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
