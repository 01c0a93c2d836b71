//! The figure of the valve study (`study::valve`): the flow curve of both laws at full
//! opening from the supply, with the critical ratios and the laminar end marked. Shared by
//! `pumpgrind valve --plot` and the report.

use pumpgrind::study::valve::ValveStudy;

use super::fmt::num;
use super::plot::{Figure, Panel, Series, VLine};

/// q_m(P_d/P_u) under Sanville's law and ISO 6358.
pub fn figure(s: &ValveStudy) -> Figure {
    let xs: Vec<f64> = s.curve.iter().map(|c| c.ratio).collect();
    let series = |label: &str, y: Vec<f64>, dashed| Series {
        label: label.into(),
        x: xs.clone(),
        y,
        dashed,
    };
    let mut vlines = vec![
        VLine {
            x: s.sanville.critical_ratio,
            label: Some(format!("b (Sanville) = {:.4}", s.sanville.critical_ratio)),
        },
        VLine {
            x: s.iso6358.critical_ratio,
            label: Some(format!("b (ISO 6358) = {:.4}", s.iso6358.critical_ratio)),
        },
    ];
    if let Some(l) = s.iso6358.laminar_start {
        vlines.push(VLine {
            x: l,
            label: Some(format!("laminar above {}", num(l))),
        });
    }
    Figure {
        title: format!(
            "Valve flow at full opening from Ps = {} MPa",
            num(s.upstream_mpa)
        ),
        panels: vec![Panel {
            title: "q_m(P_d/P_u)".into(),
            x_label: "pressure ratio P_d/P_u".into(),
            y_label: "mass flow q_m (kg/s)".into(),
            series: vec![
                series(
                    "Sanville (Eq. 12–16)",
                    s.curve.iter().map(|c| c.sanville_kg_s).collect(),
                    false,
                ),
                series(
                    "ISO 6358",
                    s.curve.iter().map(|c| c.iso6358_kg_s).collect(),
                    true,
                ),
            ],
            hlines: Vec::new(),
            vlines,
            log_x: false,
            x_range: Some((0.0, 1.0)),
            y_range: None,
        }],
        columns: 1,
        panel_width: 1000,
        panel_height: 560,
    }
}
