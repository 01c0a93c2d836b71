//! The force figures through the contact (docs/model.md, "Contact"), beside the paper's Eq. 27
//! of the sections before: Fig. 9–10 without PID, Fig. 16–17 with the paper's gains referred
//! to the sensor, Fig. 19's average errors, and their rows of the paper-vs-pumpgrind table.

use pumpgrind::pneumatic::loops::{Contact, Loop};
use pumpgrind::sim::stepinfo::StepInfo;
use pumpgrind::study::compare::paper_vs_ours;
use pumpgrind::study::fig19::fig19;
use pumpgrind::study::force::force_loops;
use pumpgrind::study::steps::closed_responses;

use super::Report;
use super::common::{Plotted, Y_FORCE, figure, opt4, plotted};
use super::sections::{Ctx, FIG19_CASES, per_bore, table_csv};
use crate::app::fmt::pct_diff;

const THROUGH: Loop = Loop::Force(Contact::SpringDamper);

/// What the comparison table takes from this section: the settling times without PID and
/// Fig. 19's average errors, through the contact.
pub(super) struct ContactNumbers {
    /// Settling time of each plant's unit-gain loop (`None`: does not settle).
    pub settling: Vec<Option<f64>>,
    /// Fig. 19's three average errors, % (empty without D = 80/L = 100).
    pub fig19: Vec<Option<f64>>,
}

/// The section: Fig. 9–10 and 16–17 through the contact, and Fig. 19's errors.
pub(super) fn section(r: &mut Report, cx: &Ctx) -> anyhow::Result<ContactNumbers> {
    r.h(
        1,
        "The force loop through the contact (Fig. 9–10, 16–19 with the contact model)",
    );
    let c = cx.plants.first().map(|p| &p.plant.contact);
    r.p(format!(
        "The figures above use the paper's Eq. 27 (`--contact none`). Here the force loop runs through the contact spring-damper and the force sensor, K_s·F_c/U with F_c/U = b0·(Ce·s + Ke)/(V1·V2·s·(M·s² + (f + Ce)·s + K_p + Ke)) (docs/model.md, \"Contact\"; Ke = {} N/m, Ce = {} N·s/m, K_s = {} V/N, fitted to Fig. 9(a)). The paper's force PID, designed for 1 V/N, is referred to the sensor (its gains divided by K_s).",
        c.map_or("—".into(), |c| format!("{}", c.stiffness)),
        c.map_or("—".into(), |c| format!("{}", c.damping)),
        c.map_or("—".into(), |c| format!("{}", c.sensor_gain)),
    ));
    let settling = without_pid(r, cx)?;
    with_paper_pid(r, cx)?;
    let fig19 = disturbance(r, cx)?;
    Ok(ContactNumbers { settling, fig19 })
}

/// Fig. 9–10 through the contact: one panel per bore; a loop that does not settle (unstable)
/// is listed, not drawn.
fn without_pid(r: &mut Report, cx: &Ctx) -> anyhow::Result<Vec<Option<f64>>> {
    let twice_ts = |i: &StepInfo| Some(2.0 * i.settling_time().unwrap_or(1.0));
    let keep = |resp| plotted(resp, &twice_ts);
    let frc = closed_responses(cx.plants, THROUGH, &|_, _| None, &cx.opts, &keep)?;
    let drawn: Vec<Option<&Plotted>> = frc
        .iter()
        .map(|p| p.info.settling_time().map(|_| p))
        .collect();
    r.figure(
        "fig09_10_force_contact",
        "Fig. 9–10 through the contact: unity-gain force loops (K_s·F_c/U). D = 80 settles in ≈0.3 s as Fig. 9(a) reports; loops that do not settle (unstable with one Ke, Ce, K_s for every cylinder) are not drawn.",
        figure(
            "Force step responses without PID, through the contact".into(),
            per_bore(cx, &drawn, Y_FORCE, &|c| format!("L = {} mm", c.dims.stroke_mm), None),
            2,
        ),
    );
    let rows = cx
        .plants
        .iter()
        .zip(&frc)
        .map(|(c, f)| {
            let mut row = super::sections::dims(c);
            row.extend([
                opt4(f.info.settling_time()),
                opt4(f.info.overshoot()),
                if f.info.settling_time().is_some() {
                    "settles".into()
                } else {
                    "does not settle (unstable)".into()
                },
            ]);
            row
        })
        .collect();
    let head = ["D", "d", "L", "force t_s (s)", "overshoot (%)", "verdict"];
    table_csv(r, "steps_without_pid_contact.csv", &head, rows);
    Ok(frc.iter().map(|p| p.info.settling_time()).collect())
}

/// Fig. 16–17 through the contact with the paper's gains referred to the sensor.
fn with_paper_pid(r: &mut Report, cx: &Ctx) -> anyhow::Result<()> {
    let until = cx.pid_until();
    let f = force_loops(
        cx.plants,
        Contact::SpringDamper,
        cx.target(),
        &cx.opts,
        &|resp| plotted(resp, &until),
    )?;
    let drawn: Vec<Option<&Plotted>> = f
        .paper
        .iter()
        .map(|p| p.info.settling_time().map(|_| p))
        .collect();
    r.figure(
        "fig16_17_force_pid_contact",
        "Fig. 16–17 through the contact: the paper's force gains divided by K_s (D = 80/L = 100: Kp = 0.1, Ki = 1e-3, Kd = 1e-3). Loops that do not settle are not drawn.",
        figure(
            "Force loops with the paper's PID gains, through the contact".into(),
            per_bore(cx, &drawn, Y_FORCE, &|c| format!("L = {} mm", c.dims.stroke_mm), None),
            2,
        ),
    );
    Ok(())
}

/// Fig. 19's three cases through the contact, D = 80/L = 100 when the set has it.
fn disturbance(r: &mut Report, cx: &Ctx) -> anyhow::Result<Vec<Option<f64>>> {
    let Some(c) = cx.plants.iter().find(|c| c.is(80.0, 100.0)) else {
        return Ok(Vec::new());
    };
    let f = fig19(c, Contact::SpringDamper, None, &Default::default())?;
    let rows = f
        .cases
        .iter()
        .zip(FIG19_CASES)
        .map(|(k, label)| {
            vec![
                label.to_string(),
                if k.outcome.stable {
                    format!("{:.4}", k.outcome.average_error_pct)
                } else {
                    "unstable".into()
                },
                k.paper_average_error_pct
                    .map_or("—".into(), |p| format!("{p}")),
            ]
        })
        .collect();
    let head = ["case", "average error through the contact (%)", "paper (%)"];
    table_csv(r, "fig19_contact.csv", &head, rows);
    Ok(f.cases
        .iter()
        .map(|k| k.outcome.stable.then_some(k.outcome.average_error_pct))
        .collect())
}

/// The force rows of the paper-vs-pumpgrind table through the contact.
pub(super) fn comparison_rows(cx: &Ctx, n: &ContactNumbers) -> Vec<Vec<String>> {
    let cmp = paper_vs_ours(cx.plants, &[], &n.settling, &[], None);
    let mut rows: Vec<Vec<String>> = cmp
        .force_without_pid
        .iter()
        .map(|p| {
            vec![
                format!(
                    "force transition without PID, D = {}, L = 100, through the contact (Fig. 9–10)",
                    p.bore_mm.unwrap_or(f64::NAN)
                ),
                format!("≈{} s, with impact and oscillation", p.paper),
                opt4(p.ours),
                p.ours.map_or("does not settle".into(), |o| pct_diff(o, p.paper)),
            ]
        })
        .collect();
    for ((ours, label), paper) in n
        .fig19
        .iter()
        .zip(FIG19_CASES)
        .zip(pumpgrind::paper::FIG19_AVERAGE_ERROR)
    {
        rows.push(vec![
            format!("Fig. 19 average error, {label}, through the contact"),
            format!("{paper} %"),
            ours.map_or("—".into(), |o| format!("{o:.4} %")),
            ours.map_or("unstable".into(), |o| pct_diff(o, paper)),
        ]);
    }
    rows
}
