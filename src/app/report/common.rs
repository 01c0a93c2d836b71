//! Helpers shared by the report's sections: number formatting, closed-loop step
//! responses and figure building blocks.

use pumpgrind::sim::StepResponse;
use pumpgrind::sim::stepinfo::StepInfo;

use ctrlkit::plot::{Figure, Panel, Series, VLine, decimate_by};

pub(super) fn f4(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x:.4}")
    }
}

pub(super) fn opt4(x: Option<f64>) -> String {
    x.map_or("—".into(), f4)
}

/// What the report keeps of a step response: its metrics and the points it plots, never the
/// full-length trajectory (which is dropped as soon as it has been reduced), so the report's
/// memory grows with the plotted points only.
pub(super) struct Plotted {
    pub info: StepInfo,
    x: Vec<f64>,
    y: Vec<f64>,
}

/// A step response reduced to its metrics and its points up to `until(metrics)` (the whole
/// horizon for `None`); the trajectory is dropped here.
pub(super) fn plotted(r: StepResponse, until: &dyn Fn(&StepInfo) -> Option<f64>) -> Plotted {
    let tr = &r.trajectory;
    let n = tr.grid().samples();
    let end = until(&r.info).map_or(n, |u| {
        // The first sample after `u` (samples are in time order).
        let (mut lo, mut hi) = (0, n);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if tr.time(mid) <= u {
                lo = mid + 1
            } else {
                hi = mid
            }
        }
        lo.max(2).min(n)
    });
    let (x, y) = decimate_by(&|k| tr.time(k), &tr.y()[0][..end], 1200);
    Plotted { info: r.info, x, y }
}

pub(super) fn series_of(p: &Plotted, label: String) -> Series {
    Series {
        label,
        x: p.x.clone(),
        y: p.y.clone(),
        dashed: false,
    }
}

pub(super) fn panel(
    title: String,
    y_label: &str,
    series: Vec<Series>,
    vlines: Vec<VLine>,
) -> Panel {
    Panel {
        title,
        x_label: "time t (s)".into(),
        y_label: y_label.into(),
        series,
        hlines: Vec::new(),
        vlines,
        log_x: false,
        x_range: None,
        y_range: None,
    }
}

pub(super) fn figure(title: String, panels: Vec<Panel>, columns: usize) -> Figure {
    Figure {
        title,
        columns,
        panels,
        panel_width: 640,
        panel_height: 420,
    }
}

pub(super) const Y_POS: &str = "displacement y (m per m of reference)";
pub(super) const Y_FORCE: &str = "force F (N per N of setpoint)";
