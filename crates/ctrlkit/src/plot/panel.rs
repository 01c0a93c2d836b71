//! Drawing of one [`Panel`]: axis ranges and ticks, mesh, reference lines
//! and their labels, the clipped series and the legend.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::axis::{Axis, TickCoord, auto_linear, auto_log, axis_x, check_range};
use super::error::{Context, Result};
use super::legend::{Corner, Occupancy, RefLabel, base_occupancy, legend_size, place_ref_labels};
use super::series::{clip_polyline, prepare};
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

pub(super) fn draw_panel<DB>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<()>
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
