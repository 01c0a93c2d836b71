//! "Linear design vs physical system" (issue 11, item 7): the D = 80/L = 100 loops, tuned on
//! the corrected variant, simulated on the nonlinear plant beside their linearisation
//! (`study::simulate`), the amplitude sweep of the position loop as a figure, and Table 3's
//! tuned PIs (the report's variant) of a few cylinders on the nonlinear plant.

use ctrlkit::runtime::AntiWindup;
use pumpgrind::Params;
use pumpgrind::pneumatic::loops::{Contact, Loop};
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::metrics::StepMetrics;
use pumpgrind::study::simulate::{
    self as sim, HOLDS_WITHIN, Models, Outcome, Setpoint, Spec, simulate_loop,
};
use pumpgrind::study::tuning::{Table3, Table3Row};
use rayon::prelude::*;

use super::Report;
use super::common::{figure, opt4};
use super::sections::{Ctx, table_csv};
use crate::app::fmt::sci;
use crate::app::plot::{HLine, Panel, Series};

/// The cylinder of the section (the paper's Fig. 7–19 cylinder).
const BORE_MM: f64 = 80.0;
const STROKE_MM: f64 = 100.0;
/// The position step, m, and the force step, N.
const POSITION_STEP: f64 = 1e-3;
const FORCE_STEP: f64 = 10.0;
/// The cylinders whose Table 3 PI runs on the nonlinear plant: every bore at L = 100 mm.
const TABLE3_STROKE_MM: f64 = 100.0;

/// The section; nothing when the cylinder set has no D = 80/L = 100.
pub(super) fn section(
    r: &mut Report,
    cx: &Ctx,
    params: &Params,
    t3: &Table3,
) -> anyhow::Result<()> {
    let Some(p) = cx.plants.iter().find(|p| p.is(BORE_MM, STROKE_MM)) else {
        return Ok(());
    };
    r.h(1, "Linear design vs physical system (nonlinear plant)");
    r.p(format!(
        "The D = {BORE_MM}/L = {STROKE_MM} loops simulated on the nonlinear plant (Eq. 2–19 without linearising: volumes with dead volume, both flow regimes, end stops, the contact force never pulling) under the PID as it runs on hardware (±u_max, clamping anti-windup, derivative on the measurement), beside the corrected variant, the nonlinear plant's exact linearisation at the same operating point, with the same PID and no voltage limit (`pumpgrind simulate`, docs/cli.md). The PI of each loop is tuned on the corrected variant: the paper variant's Table 3 gains do not settle on the corrected or nonlinear plant. The position step is {} mm, the force step {FORCE_STEP} N from the preload the balance pressures hold.",
        POSITION_STEP * 1e3
    ));
    let position = run(params, p.cylinder, Loop::Position, POSITION_STEP, true)?;
    let force = run(
        params,
        p.cylinder,
        Loop::Force(Contact::SpringDamper),
        FORCE_STEP,
        false,
    )?;
    cases_table(r, &position, &force);
    sweep(r, &position);
    table3_on_nonlinear(r, cx, params, t3)?;
    Ok(())
}

/// Table 3's tuned PI of each bore at L = [`TABLE3_STROKE_MM`] (tuned on the report's
/// variant to the report's target), a 1 mm step on the nonlinear plant beside the tuned
/// design's own settling time and the corrected variant's with the same PI.
fn table3_on_nonlinear(
    r: &mut Report,
    cx: &Ctx,
    params: &Params,
    t3: &Table3,
) -> anyhow::Result<()> {
    // Table 3 of the report (one row per plant, in order), its rows at L = 100 mm.
    let (rows3, chosen): (Vec<&Table3Row>, Vec<&CylinderPlant>) = t3
        .rows
        .iter()
        .zip(cx.plants)
        .filter(|(_, p)| p.dims.stroke_mm == TABLE3_STROKE_MM)
        .unzip();
    if chosen.is_empty() {
        return Ok(());
    }
    let runs: Vec<Outcome> = rows3
        .par_iter()
        .zip(&chosen)
        .map(|(row, p)| on_nonlinear(params, row, p))
        .collect::<anyhow::Result<_>>()?;
    let mut rows = Vec::new();
    for ((row, p), o) in rows3.iter().zip(&chosen).zip(&runs) {
        let ts = |model: &str| {
            o.cases
                .iter()
                .find(|c| c.model == model)
                .and_then(|c| c.step_info.as_ref())
                .and_then(|m| m.settling_time)
        };
        let (design, nl) = (row.tuned.step_info.settling_time, ts("nonlinear"));
        let diff = match (design, nl) {
            (Some(a), Some(b)) => format!("{:.2}", 100.0 * (b - a).abs() / a),
            _ => "—".into(),
        };
        let mut cells = super::sections::dims(p);
        cells.extend([
            format!("{}, {}", sci(row.tuned.pid.kp), sci(row.tuned.pid.ki)),
            opt4(design),
            opt4(ts("linear")),
            opt4(nl),
            diff,
            if nl.is_some() { "yes" } else { "no" }.into(),
        ]);
        rows.push(cells);
    }
    r.p(format!(
        "Table 3's tuned PIs ({} variant, tuned to the report's target) of each bore at L = {TABLE3_STROKE_MM} mm, a {} mm step on the nonlinear plant (continuous PID limited to ±u_max, clamping anti-windup, rtol 1e-9 (tightened for steps below 1 mm or 100 N), over four of the design's settling times): the design's own settling time, the same PI on the corrected variant (the nonlinear plant's linearisation), and on the nonlinear plant; \"difference\" is |nonlinear − design| / design, \"settled\" whether the nonlinear run ends inside the 2 % band.",
        rows3.first().map_or("", |r| r.tuned.variant),
        POSITION_STEP * 1e3
    ));
    table_csv(
        r,
        "table3_on_nonlinear.csv",
        &[
            "D (mm)",
            "d (mm)",
            "L (mm)",
            "PI Kp, Ki",
            "design settling (s)",
            "corrected settling (s)",
            "nonlinear settling (s)",
            "difference (%)",
            "settled",
        ],
        rows,
    );
    Ok(())
}

/// A 1 mm step of Table 3's tuned PI of plant `p` on the nonlinear plant and the corrected
/// variant, over four of the design's settling times (at least 2 s; 10 s if it does not
/// settle).
fn on_nonlinear(params: &Params, row: &Table3Row, p: &CylinderPlant) -> anyhow::Result<Outcome> {
    let t = row
        .tuned
        .step_info
        .settling_time
        .map_or(10.0, |t| (4.0 * t).max(2.0));
    let spec = Spec {
        cylinder: p.cylinder,
        loop_kind: Loop::Position,
        models: Models::Both,
        setpoint: Setpoint::Step(POSITION_STEP),
        pid: *row.tuned.controller(),
        anti_windup: AntiWindup::Clamping,
        rate_hz: None,
        rtol: 1e-9,
        t_final: t,
        sweep: false,
        sweep_t_final: t,
    };
    Ok(simulate_loop(params, &spec)?)
}

/// One loop, both models (and the sweep for the position loop).
fn run(
    params: &Params,
    c: pumpgrind::Cylinder,
    l: Loop,
    step: f64,
    sweep: bool,
) -> anyhow::Result<Outcome> {
    let pid = sim::tuned_pid_for(params, c, l)?;
    let t = sim::default_horizon(params, c, l, &pid)?;
    let spec = Spec {
        cylinder: c,
        loop_kind: l,
        models: Models::Both,
        setpoint: Setpoint::Step(step),
        pid,
        anti_windup: AntiWindup::Clamping,
        rate_hz: None,
        rtol: 1e-9,
        t_final: t,
        sweep,
        sweep_t_final: t,
    };
    Ok(simulate_loop(params, &spec)?)
}

fn cases_table(r: &mut Report, position: &Outcome, force: &Outcome) {
    let mut rows = Vec::new();
    for (name, o) in [("position", position), ("force", force)] {
        let g = &o.pid;
        for c in &o.cases {
            let m = c.step_info.as_ref();
            let get = |f: fn(&StepMetrics) -> Option<f64>| opt4(m.and_then(f));
            rows.push(vec![
                name.to_string(),
                c.model.to_string(),
                format!("{}, {}", sci(g.kp), sci(g.ki)),
                get(|m| m.rise_time),
                get(|m| m.settling_time),
                get(|m| m.overshoot),
                c.saturated_s.map_or("—".into(), sci),
                c.max_abs_difference.map_or("—".into(), sci),
                c.contact_opened
                    .map_or("—".into(), |b| if b { "yes" } else { "no" }.into()),
            ]);
        }
    }
    table_csv(
        r,
        "linear_vs_nonlinear.csv",
        &[
            "loop",
            "model",
            "PI Kp, Ki",
            "rise (s)",
            "settling (s)",
            "overshoot (%)",
            "saturated (s)",
            "largest |difference| (m or N)",
            "contact opened",
        ],
        rows,
    );
}

/// The position loop's amplitude sweep: the table and the largest metric difference against
/// the amplitude.
fn sweep(r: &mut Report, o: &Outcome) {
    let rows: Vec<Vec<String>> = o
        .amplitude_sweep
        .iter()
        .map(|s| {
            vec![
                opt4(s.amplitude_mm),
                opt4(s.linear.settling_time),
                opt4(s.nonlinear.settling_time),
                format!("{:.3}", 100.0 * s.difference),
                sci(s.saturated_s),
            ]
        })
        .collect();
    r.p(match o.linear_fails_from_mm {
        Some(a) => format!(
            "Amplitude sweep of the position loop: the linear design stops holding (a metric differs by more than {} %) from a {a} mm step on.",
            100.0 * HOLDS_WITHIN
        ),
        None => format!(
            "Amplitude sweep of the position loop: no step up to {} mm makes a metric differ by more than {} % over the horizon of {} s. The horizon matters: over longer runs the nonlinear loop ends in a small limit cycle that the linear one does not have (the valve's gains differ between flow directions; docs/model.md).",
            o.amplitude_sweep
                .last()
                .and_then(|s| s.amplitude_mm)
                .unwrap_or(0.0),
            100.0 * HOLDS_WITHIN,
            sci(o.sweep_t_final)
        ),
    });
    table_csv(
        r,
        "amplitude_sweep_table.csv",
        &[
            "step (mm)",
            "linear settling (s)",
            "nonlinear settling (s)",
            "largest difference (%)",
            "saturated (s)",
        ],
        rows,
    );
    // The position loop's sweep: every amplitude has its mm.
    let x: Vec<f64> = o
        .amplitude_sweep
        .iter()
        .filter_map(|s| s.amplitude_mm)
        .collect();
    let y: Vec<f64> = o
        .amplitude_sweep
        .iter()
        .map(|s| 100.0 * s.difference)
        .collect();
    let panel = Panel {
        title: format!("D = {BORE_MM} mm, L = {STROKE_MM} mm, position loop"),
        x_label: "step amplitude (mm)".into(),
        y_label: "largest metric difference, nonlinear vs linear (%)".into(),
        series: vec![Series {
            label: "nonlinear vs linear".into(),
            x,
            y,
            dashed: false,
        }],
        hlines: vec![HLine {
            y: 100.0 * HOLDS_WITHIN,
            label: Some(format!("{} %", 100.0 * HOLDS_WITHIN)),
        }],
        vlines: Vec::new(),
        log_x: true,
        x_range: None,
        y_range: None,
    };
    r.figure(
        "amplitude_sweep",
        "Amplitude sweep: where the linear design stops holding (largest relative difference of settling time, rise time, overshoot and trajectory between the nonlinear plant and its linearisation).",
        figure("Linear design vs physical system".into(), vec![panel], 1),
    );
}
