//! Helpers shared by the report's sections: number formatting, CSV, closed-loop step
//! responses and figure building blocks.

use pumpgrind::Tf;
use pumpgrind::control::Pid;
use pumpgrind::sim::ss::DisturbanceAt;
use pumpgrind::sim::{StepOptions, StepResponse, step_response, unity_loop};

use crate::app::plot::{Figure, Panel, Series, VLine, decimate};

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

pub(super) fn csv(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut o = header.join(",");
    o.push('\n');
    for r in rows {
        let cells: Vec<String> = r
            .iter()
            .map(|c| {
                if c.contains(',') || c.contains('"') {
                    format!("\"{}\"", c.replace('"', "\"\""))
                } else {
                    c.clone()
                }
            })
            .collect();
        o.push_str(&cells.join(","));
        o.push('\n');
    }
    o
}

/// The step response of C·G under unity feedback (C = 1 without a controller).
pub(super) fn closed(g: &Tf, c: Option<&Pid>, opts: &StepOptions) -> anyhow::Result<StepResponse> {
    let c_tf = c.map(Pid::tf).transpose()?;
    let lp = unity_loop(g, c_tf.as_ref(), DisturbanceAt::Output)?;
    Ok(step_response(&lp.system, 0, 0, &lp.y_over_r, opts)?)
}

pub(super) fn series_of(r: &StepResponse, label: String, until: Option<f64>) -> Series {
    let tr = &r.trajectory;
    let t = tr.times();
    let end = until.map_or(t.len(), |u| {
        t.partition_point(|&x| x <= u).max(2).min(t.len())
    });
    let (x, y) = decimate(&t[..end], &tr.y[0][..end], 1200);
    Series {
        label,
        x,
        y,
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
