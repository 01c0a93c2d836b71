//! Drawing of one [`Panel`]: axis ranges and ticks, mesh, reference lines
//! and their labels, the clipped series and the legend.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::axis::{Axis, TickCoord, auto_linear, auto_log, axis_x, check_range};
use super::error::{Context, Result};
use super::legend::{Corner, Occupancy, RefLabel, base_occupancy, legend_size, place_ref_labels};
use super::series::{Prepared, clip_polyline, prepare};
use super::text::{font, text_size};
use super::{
    AXIS_COLOR, AXIS_LABEL_PX, BOLD_MESH, LEGEND_INSET, LEGEND_MARGIN, LEGEND_PX, LEGEND_SAMPLE,
    LIGHT_MESH, MARGIN_BOTTOM, MARGIN_LEFT, MARGIN_RIGHT, MARGIN_TOP, PALETTE, Panel, REF_COLOR,
    REF_LABEL_PX, TEXT_COLOR, TICK_PX, TITLE_PX, VLINE_COLOR, X_LABEL_AREA,
};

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

/// The horizontal range in axis space: the panel's own, or one from the data and the
/// vertical lines.
fn x_range(panel: &Panel, prepared: &[Prepared]) -> Result<(f64, f64)> {
    let log_x = panel.log_x;
    match panel.x_range {
        Some(r) => check_range(r, log_x, "x"),
        None => {
            let xs = prepared
                .iter()
                .flat_map(|p| p.runs.iter().flatten().map(|q| q.0))
                .chain(panel.vlines.iter().filter_map(|v| axis_x(v.x, log_x)));
            if log_x {
                Ok(auto_log(xs))
            } else {
                auto_linear(xs)
            }
        }
    }
}

/// The vertical data extent within the visible horizontal range `(x_lo, x_hi)`, with the
/// horizontal lines.
fn visible_y<'a>(
    panel: &'a Panel,
    prepared: &'a [Prepared],
    (x_lo, x_hi): (f64, f64),
) -> impl Iterator<Item = f64> + 'a {
    prepared
        .iter()
        .flat_map(|p| p.runs.iter().flatten())
        .filter(move |q| q.0 >= x_lo && q.0 <= x_hi)
        .map(|q| q.1)
        .chain(panel.hlines.iter().map(|h| h.y).filter(|y| y.is_finite()))
}

/// Width of the plot area in a panel `inner_w` px wide beside a vertical label area of
/// `yl_area` px.
fn plot_width(inner_w: u32, yl_area: u32) -> f64 {
    f64::from(inner_w.saturating_sub(MARGIN_LEFT + MARGIN_RIGHT + yl_area)).max(20.0)
}

/// What the vertical layout of a panel depends on once its horizontal axis and plot height
/// are known.
struct Frame<'a> {
    panel: &'a Panel,
    prepared: &'a [Prepared],
    xa: Axis,
    inner_w: u32,
    plot_h: f64,
    y_ticks: usize,
}

impl Frame<'_> {
    /// Width of the plot area beside a vertical label area of `yl_area` px.
    fn plot_w(&self, yl_area: u32) -> f64 {
        plot_width(self.inner_w, yl_area)
    }

    /// The reference-line labels, placed where they cover the fewest curves, and the
    /// occupancy of the plot area with them.
    fn occupancy(&self, ya: &Axis, plot_w: f64) -> Result<(Occupancy, Vec<RefLabel>)> {
        let (xa, plot_h) = (&self.xa, self.plot_h);
        let mut occ = base_occupancy(self.prepared, self.panel, xa, ya, plot_w, plot_h);
        let refs = place_ref_labels(self.panel, xa, ya, plot_w, plot_h, &occ)?;
        for l in &refs {
            let (x0, y0, x1, y1) = l.rect(xa, ya, plot_w, plot_h)?;
            occ.mark_rect(x0, y0, x1, y1);
        }
        Ok((occ, refs))
    }
}

/// The vertical axis, its label area, the reference-line labels and the legend's corner.
struct Layout {
    ya: Axis,
    yl_area: u32,
    refs: Vec<RefLabel>,
    corner: Corner,
}

/// Reference-line labels, then the legend, where they cover nothing. With no free corner,
/// head room is made above the data when the vertical range is ours to choose.
fn layout(f: &Frame, labels: &[&str], ya: Axis, yl_area: u32) -> Result<Layout> {
    let plot_w = f.plot_w(yl_area);
    let (occ, refs) = f.occupancy(&ya, plot_w)?;
    let (y_lo, y_hi) = (ya.lo, ya.hi);
    let mut out = Layout {
        ya,
        yl_area,
        refs,
        corner: Corner::UpperRight,
    };
    if labels.is_empty() {
        return Ok(out);
    }
    let plot_h = f.plot_h;
    let (lw, lh) = legend_size(labels)?;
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
    out.corner = c;
    let frac = (lh + 2.0 * f64::from(LEGEND_INSET) + 4.0) / plot_h;
    if n > 0 && f.panel.y_range.is_none() && frac < 0.6 {
        let data_hi = visible_y(f.panel, f.prepared, (f.xa.lo, f.xa.hi))
            .filter(|v| v.is_finite())
            .fold(y_lo, f64::max);
        let new_hi = (data_hi - frac * y_lo) / (1.0 - frac);
        if new_hi.is_finite() && new_hi > y_hi {
            let ya = Axis::new(y_lo, new_hi, false, f.y_ticks);
            let yl_area = y_label_area(&ya, f.panel)?;
            let plot_w = f.plot_w(yl_area);
            let (occ, refs) = f.occupancy(&ya, plot_w)?;
            out = Layout {
                corner: best(&occ, plot_w).1,
                ya,
                yl_area,
                refs,
            };
        }
    }
    Ok(out)
}

pub(super) fn draw_panel<DB>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let prepared = panel
        .series
        .iter()
        .map(|s| prepare(s, panel.log_x))
        .collect::<Result<Vec<_>>>()?;
    let (x_lo, x_hi) = x_range(panel, &prepared)?;
    let (y_lo, y_hi) = match panel.y_range {
        Some(r) => check_range(r, false, "y")?,
        None => auto_linear(visible_y(panel, &prepared, (x_lo, x_hi)))?,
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

    // The horizontal ticks follow the plot width beside the first vertical axis.
    let ya = Axis::new(y_lo, y_hi, false, y_ticks);
    let yl_area = y_label_area(&ya, panel)?;
    let x_ticks = ((plot_width(iw, yl_area) / 90.0) as usize).clamp(2, 10);
    let frame = Frame {
        panel,
        prepared: &prepared,
        xa: Axis::new(x_lo, x_hi, panel.log_x, x_ticks),
        inner_w: iw,
        plot_h,
        y_ticks,
    };
    let labels: Vec<&str> = panel
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let Layout {
        ya,
        yl_area,
        refs,
        corner,
    } = layout(&frame, &labels, ya, yl_area)?;
    let xa = frame.xa;

    let mut chart = axes(&inner, panel, &xa, &ya, yl_area)?;

    draw_reference_lines(&mut chart, panel, &xa, &ya, refs)?;
    draw_series(&mut chart, panel, &prepared, &xa, &ya)?;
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

/// The chart of a panel with its axes, ticks, tick labels, axis labels and mesh drawn.
fn axes<'a, DB>(
    inner: &'a DrawingArea<DB, Shift>,
    panel: &Panel,
    xa: &Axis,
    ya: &Axis,
    yl_area: u32,
) -> Result<Chart<'a, DB>>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let x_spec = TickCoord::new(xa);
    let y_spec = TickCoord::new(ya);
    let mut chart = ChartBuilder::on(inner)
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

    Ok(chart)
}

/// The series, each clipped to the plot area, with their legend entries.
fn draw_series<DB>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    prepared: &[Prepared],
    xa: &Axis,
    ya: &Axis,
) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    for (i, (s, p)) in panel.series.iter().zip(prepared).enumerate() {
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

    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickCoord, TickCoord>>;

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
