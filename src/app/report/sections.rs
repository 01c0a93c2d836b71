//! The report's sections, in the paper's order: each renders study results
//! ([`pumpgrind::study`]) as paragraphs, tables, CSV and figures.

use pumpgrind::disturbance::Outcome;
use pumpgrind::paper;
use pumpgrind::pneumatic::loops::{Contact, Loop};
use pumpgrind::pneumatic::operating::OperatingPoint;
use pumpgrind::pneumatic::params::Origin;
use pumpgrind::pneumatic::plant::Erratum;
use pumpgrind::sim::StepOptions;
use pumpgrind::sim::stepinfo::StepInfo;
use pumpgrind::study::compare::{Pair, paper_vs_ours};
use pumpgrind::study::fig19::{Fig19, fig19};
use pumpgrind::study::force::{ForceLoops, force_loops, table4};
use pumpgrind::study::frequency::{loop_margins, loop_response};
use pumpgrind::study::stability::stability;
use pumpgrind::study::steps::closed_responses;
use pumpgrind::study::tuning::{Table3, fig13_responses, table3};
use pumpgrind::study::{CylinderPlant, plants::bores, plants_at};
use pumpgrind::tune::Target;
use pumpgrind::{ParamKey, ParamSet, Params, Variant};

use super::Report;
use super::common::{Plotted, Y_FORCE, Y_POS, f4, figure, opt4, panel, plotted, series_of};
use crate::app::fmt::{num, pct_diff, pid as pid_text, sci};
use crate::app::plot::{Figure, HLine, Panel, Series, VLine, decimate};

/// The paper's force loop, Eq. 27 without the contact model.
const EQ27: Loop = Loop::Force(Contact::None);

/// Progress ticks `build` makes.
pub const STEPS: u64 = 10;

/// What every section reads: the plants and the layout of the cylinder set.
pub(super) struct Ctx<'a> {
    pub(super) plants: &'a [CylinderPlant],
    pub(super) bores: Vec<f64>,
    strokes: Vec<f64>,
    target_settle: f64,
    pub(super) opts: StepOptions,
}

impl Ctx<'_> {
    pub(super) fn target(&self) -> Target {
        Target {
            settling_time: self.target_settle,
            ..Target::default()
        }
    }

    /// Plotted up to twice the settling time, and at least twice the target.
    pub(super) fn pid_until(&self) -> impl Fn(&StepInfo) -> Option<f64> + Sync + '_ {
        |i: &StepInfo| {
            Some(
                2.0 * i
                    .settling_time()
                    .unwrap_or(self.target_settle)
                    .max(self.target_settle),
            )
        }
    }

    fn first_stroke(&self) -> f64 {
        self.strokes.first().copied().unwrap_or(100.0)
    }
}

/// A table and the same rows as CSV.
pub(super) fn table_csv(r: &mut Report, name: &str, head: &[&str], rows: Vec<Vec<String>>) {
    r.data(name, head, &rows);
    r.table(head, rows);
}

/// D, d and L of a cylinder as table cells.
pub(super) fn dims(c: &CylinderPlant) -> Vec<String> {
    vec![
        format!("{}", c.dims.bore_mm),
        format!("{}", c.dims.rod_mm),
        format!("{}", c.dims.stroke_mm),
    ]
}

/// Build every section.
///
/// `model`: the variant, and the contact model of the force loop: with [`Contact::None`] the
/// section through the contact and its comparison rows are left out.
pub fn build(
    set: &ParamSet,
    params: &Params,
    (v, contact): (Variant, Contact),
    op: OperatingPoint,
    target_settle: f64,
    tick: &dyn Fn(),
) -> anyhow::Result<Report> {
    let mut r = Report::default();
    let plants = plants_at(set, params, v, op, "--load")?;
    let cx = Ctx {
        bores: bores(&plants),
        plants: &plants,
        strokes: set.strokes_mm.clone(),
        target_settle,
        opts: StepOptions::default(),
    };
    r.p(format!(
        "Regenerated from the model of Su et al., Appl. Sci. 2022, 12(19), 9708, with the parameter set below (model variant `{}`). Every number traces to an equation of the paper and a parameter; the errata in force are listed in the last section. Reproduce with `pumpgrind report`.",
        v.name()
    ));
    parameters(&mut r, set, params);
    operating_point(&mut r, op);
    cylinders(&mut r, &cx);
    tick();
    transfer_functions(&mut r, &cx, v);
    tick();
    stability_section(&mut r, &cx, params)?;
    tick();
    let (pos, frc) = steps_without_pid(&mut r, &cx)?;
    tick();
    let fig13 = position_pid_figures(&mut r, &cx)?;
    let t3 = table3(cx.plants, cx.target())?;
    fig14(&mut r, &cx, &t3)?;
    table3_section(&mut r, &t3);
    tick();
    let force = force_pid(&mut r, &cx)?;
    tick();
    force_error(&mut r, &cx)?;
    tick();
    let f19 = disturbance(&mut r, &cx)?;
    tick();
    let through = match contact {
        Contact::SpringDamper => Some(super::contact::section(&mut r, &cx)?),
        Contact::None => None,
    };
    super::physical::section(&mut r, &cx, params, &t3)?;
    super::sizing::section(&mut r, &cx, (set, params), v)?;
    tick();
    bode(&mut r, &cx, &t3)?;
    tick();
    let ts = |p: &[Plotted]| p.iter().map(|p| p.info.settling_time()).collect::<Vec<_>>();
    let fig13_ts: Vec<_> = fig13
        .iter()
        .map(|p| p.as_ref().and_then(|p| p.info.settling_time()))
        .collect();
    let contact_rows = through
        .map(|n| super::contact::comparison_rows(&cx, &n))
        .unwrap_or_default();
    comparison(
        &mut r,
        &cx,
        &ts(&pos),
        &ts(&frc),
        &fig13_ts,
        f19.as_ref(),
        contact_rows,
    );
    errata(&mut r, v, &t3, &force);
    tick();
    Ok(r)
}

/// Where the plants are linearised, when `--load` moved it from the set's balance.
fn operating_point(r: &mut Report, op: OperatingPoint) {
    if let OperatingPoint::Load(f) = op {
        r.p(format!(
            "Operating point: every cylinder is linearised where its balance pressures hold a static load of {} N (--load), with the paper's equal drops, Δp = ((Ps − Pa)·A1 − F)/(A1 + A2), so Δp, P10 and P20 differ from the table above and between cylinders (`pumpgrind tf --all --load {} N` lists them).",
            num(f),
            num(f)
        ));
    }
}

/// 1. Parameters (Table 1).
fn parameters(r: &mut Report, set: &ParamSet, params: &Params) {
    r.h(1, "Parameters (Table 1) and cylinders (Table 2)");
    let rows = set
        .entries()
        .iter()
        .map(|e| {
            let derived = ParamKey::from_key(e.key).and_then(|k| params.derived(k));
            let value = match (e.value, derived) {
                (Some(x), _) => format!("{x}"),
                (None, Some(x)) => format!("{} (derived)", num(x)),
                (None, None) => "derived".into(),
            };
            let source = match &e.origin {
                Origin::Default => e.source.to_string(),
                Origin::Override(f) => format!("overridden by {f}"),
            };
            vec![
                e.symbol.to_string(),
                e.key.to_string(),
                value,
                e.unit.to_string(),
                source,
            ]
        })
        .collect();
    let head = ["symbol", "key", "value", "unit", "provenance"];
    table_csv(r, "parameters.csv", &head, rows);
}

/// 1. The cylinders (Table 2).
fn cylinders(r: &mut Report, cx: &Ctx) {
    let rows = cx
        .plants
        .iter()
        .map(|c| {
            let k = &c.cylinder;
            let mut row = dims(c);
            row.extend([sci(k.a1()), sci(k.a2()), sci(k.v1()), sci(k.v2())]);
            row
        })
        .collect();
    let head = [
        "D (mm)", "d (mm)", "L (mm)", "A1 (m²)", "A2 (m²)", "V1 (m³)", "V2 (m³)",
    ];
    r.p(format!(
        "Cylinders: {}; A1 = πD²/4, A2 = π(D²−d²)/4.",
        ParamSet::cylinders_source()
    ));
    table_csv(r, "cylinders.csv", &head, rows);
}

/// 2. Transfer functions (Eq. 24–27).
fn transfer_functions(r: &mut Report, cx: &Ctx, v: Variant) {
    r.h(1, "Transfer functions (Eq. 24–27)");
    r.p(format!(
        "Composed from the blocks of Eq. 20–23. Y/U = b0/(a3·s³ + a2·s² + a1·s) with {}, a3 = M·V1·V2, a2 = f·V1·V2, a1 = K_p·V1·V2, {}. In F/U (Eq. 27) the numerator M·s² + f·s + K_p cancels exactly against a3·s² + a2·s + a1 = V1·V2·(M·s² + f·s + K_p): F/U = b0/(V1·V2·s), a pure integrator (erratum 9); minreal finds and removes the pair in every cylinder.",
        v.b0_formula(),
        v.air_spring_formula()
    ));
    let rows = cx
        .plants
        .iter()
        .map(|c| {
            let p = &c.plant;
            let cancelled = p
                .force
                .cancelled
                .iter()
                .filter(|z| z.im >= 0.0)
                .map(|z| format!("{} ± {}j", sci(z.re), sci(z.im.abs())))
                .collect::<Vec<_>>()
                .join(", ");
            let mut row = dims(c);
            row.extend([
                sci(p.air_spring),
                sci(p.b0),
                sci(p.a3),
                sci(p.a2),
                sci(p.a1),
                format!("{}", p.force.tf),
                cancelled,
            ]);
            row
        })
        .collect();
    let head = [
        "D",
        "d",
        "L",
        "K_p (N/m)",
        "b0",
        "a3",
        "a2",
        "a1",
        "F/U after minreal",
        "cancelled pair",
    ];
    table_csv(r, "transfer_functions.csv", &head, rows);
}

/// 3. Stability (Eq. 28–42).
fn stability_section(r: &mut Report, cx: &Ctx, params: &Params) -> anyhow::Result<()> {
    r.h(1, "Stability (Hurwitz, Eq. 28–30) and margins");
    r.p("Closed position loop (unity feedback) of every cylinder: minors of the normalised characteristic polynomial, the verdict, the minimum damping f_min = M·b0/(K_p·V1·V2) that keeps it stable and the critical proportional gain K_crit = a1·a2/(a3·b0) with its crossing frequency √(a1/a3).");
    let rows = stability(cx.plants, Loop::Position)?
        .into_iter()
        .map(|s| {
            let minor = |k: usize| s.minors.get(k).map_or("—".to_string(), |&x| sci(x));
            vec![
                format!("{}", s.dims.bore_mm),
                format!("{}", s.dims.rod_mm),
                format!("{}", s.dims.stroke_mm),
                minor(0),
                minor(1),
                minor(2),
                s.verdict.into(),
                f4(s.f_min),
                f4(s.k_crit),
                opt4(s.w_crit),
            ]
        })
        .collect();
    let head = [
        "D",
        "d",
        "L",
        "Δ1",
        "Δ2",
        "Δ3",
        "verdict",
        "f_min (N·s/m)",
        "K_crit",
        "ω_crit (rad/s)",
    ];
    table_csv(r, "stability.csv", &head, rows);
    r.p(format!(
        "With f = {} N·s/m the force loop's characteristic polynomial (M·s² + f·s + K_p)·(V1·V2·s + K·b0) is stable for every K > 0: the cancelled air-spring mode remains a (stable) mode of the loop.",
        params.damping()
    ));
    Ok(())
}

/// The paper's layout: one panel per bore (its strokes), then one per stroke (its bores).
fn by_layout(cx: &Ctx, resps: &[Plotted], y_label: &str) -> Vec<Panel> {
    let group = |title: String,
                 keep: &dyn Fn(&CylinderPlant) -> bool,
                 name: &dyn Fn(&CylinderPlant) -> String| {
        let series = cx
            .plants
            .iter()
            .zip(resps)
            .filter(|(c, _)| keep(c))
            .map(|(c, s)| {
                series_of(
                    s,
                    format!("{} (t_s = {})", name(c), opt4(s.info.settling_time())),
                )
            })
            .collect();
        panel(title, y_label, series, Vec::new())
    };
    let mut panels: Vec<Panel> = cx
        .bores
        .iter()
        .map(|&d| {
            group(format!("D = {d} mm"), &|c| c.dims.bore_mm == d, &|c| {
                format!("L = {} mm", c.dims.stroke_mm)
            })
        })
        .collect();
    panels.extend(cx.strokes.iter().map(|&l| {
        group(format!("L = {l} mm"), &|c| c.dims.stroke_mm == l, &|c| {
            format!("D = {} mm", c.dims.bore_mm)
        })
    }));
    panels
}

/// 4. Responses without PID (Fig. 7–10); returns the position and force steps.
fn steps_without_pid(r: &mut Report, cx: &Ctx) -> anyhow::Result<(Vec<Plotted>, Vec<Plotted>)> {
    r.h(1, "Step responses without PID (Fig. 7–10)");
    // Plotted up to twice the settling time.
    let twice_ts = |i: &StepInfo| Some(2.0 * i.settling_time().unwrap_or(1.0));
    let keep = |resp| plotted(resp, &twice_ts);
    let pos = closed_responses(cx.plants, Loop::Position, &|_, _| None, &cx.opts, &keep)?;
    let frc = closed_responses(cx.plants, EQ27, &|_, _| None, &cx.opts, &keep)?;
    let columns = cx.bores.len().max(1);
    r.figure(
        "fig07_08_position",
        "Fig. 7–8: unity-feedback position loops; top row one panel per bore (its strokes), bottom row one per stroke (its bores). t_s: 2 % settling time, s.",
        figure("Position step responses without PID (Fig. 7–8)".into(), by_layout(cx, &pos, Y_POS), columns),
    );
    r.figure(
        "fig09_10_force",
        "Fig. 9–10: unity-feedback force loops. F/U is an integrator (erratum 9), so every loop is first order and settles in about 0.1 ms; the paper's ≈0.3 s transients with impact and oscillation cannot come from this transfer function.",
        figure("Force step responses without PID (Fig. 9–10)".into(), by_layout(cx, &frc, Y_FORCE), columns),
    );
    let rows = cx
        .plants
        .iter()
        .zip(pos.iter().zip(&frc))
        .map(|(c, (p, f))| {
            let mut row = dims(c);
            row.extend([
                opt4(p.info.rise_time()),
                opt4(p.info.settling_time()),
                opt4(p.info.overshoot()),
                opt4(f.info.settling_time()),
            ]);
            row
        })
        .collect();
    let head = [
        "D",
        "d",
        "L",
        "position rise (s)",
        "position t_s (s)",
        "position overshoot (%)",
        "force t_s (s)",
    ];
    table_csv(r, "steps_without_pid.csv", &head, rows);
    Ok((pos, frc))
}

/// One panel per bore of `resps` (`None`: no curve), with an optional target line.
pub(super) fn per_bore(
    cx: &Ctx,
    resps: &[Option<&Plotted>],
    y_label: &str,
    label: &dyn Fn(&CylinderPlant) -> String,
    vl: Option<f64>,
) -> Vec<Panel> {
    cx.bores
        .iter()
        .map(|&d| {
            let series = cx
                .plants
                .iter()
                .zip(resps)
                .filter(|(c, _)| c.dims.bore_mm == d)
                .filter_map(|(c, s)| {
                    s.map(|s| {
                        let ts = opt4(s.info.settling_time());
                        series_of(s, format!("{} (t_s = {ts})", label(c)))
                    })
                })
                .collect();
            let vlines = vl
                .map(|x| VLine {
                    x,
                    label: Some(format!("target {x} s")),
                })
                .into_iter()
                .collect();
            panel(format!("D = {d} mm"), y_label, series, vlines)
        })
        .collect()
}

/// 5. Position PID with the paper's gains (Fig. 13); returns its steps.
fn position_pid_figures(r: &mut Report, cx: &Ctx) -> anyhow::Result<Vec<Option<Plotted>>> {
    r.h(1, "Position PID (Fig. 13–14, Table 3)");
    let until = cx.pid_until();
    let fig13 = fig13_responses(cx.plants, &cx.opts, &|resp| plotted(resp, &until))?;
    let kp =
        |c: &CylinderPlant| paper::fig13(c.dims.bore_mm).map_or("—".into(), |f| f.kp.to_string());
    let label = |c: &CylinderPlant| format!("L = {} mm, Kp = {}", c.dims.stroke_mm, kp(c));
    let resps: Vec<Option<&Plotted>> = fig13.iter().map(Option::as_ref).collect();
    r.figure(
        "fig13_position_pid_paper",
        "Fig. 13: position loops with the paper's gains of Fig. 13's caption (Kp = 5 / 3 / 0.9 / 0.9, Ki = 1e-9, Kd = 1e-6; Tf = 0.01 s assumed).",
        figure("Position loops with the paper's PID gains (Fig. 13)".into(), per_bore(cx, &resps, Y_POS, &label, None), 2),
    );
    Ok(fig13)
}

/// 5. Position loops with the tuned PI controllers of Table 3 (Fig. 14).
fn fig14(r: &mut Report, cx: &Ctx, t3: &Table3) -> anyhow::Result<()> {
    let until = cx.pid_until();
    let pid = |i: usize, _: &CylinderPlant| t3.rows.get(i).map(|t| *t.tuned.controller());
    let keep = |resp| plotted(resp, &until);
    let tuned = closed_responses(cx.plants, Loop::Position, &pid, &cx.opts, &keep)?;
    let resps: Vec<Option<&Plotted>> = tuned.iter().map(Some).collect();
    let ts = cx.target_settle;
    r.figure(
        "fig14_position_pid_tuned",
        format!("Fig. 14 regenerated with tuned PI controllers: settling target {ts} s (window [{:.3}, {ts}] s), overshoot ≤ 2 %, PM ≥ 45°, GM ≥ 6 dB.", 0.9 * ts),
        figure("Position loops with tuned PI controllers".into(), per_bore(cx, &resps, Y_POS, &|c| format!("L = {} mm", c.dims.stroke_mm), Some(ts)), 2),
    );
    Ok(())
}

/// 5. Table 3, paper vs tuned; a cylinder without a paper gain reads "(lost)".
fn table3_section(r: &mut Report, t3: &Table3) {
    let rows = t3
        .rows
        .iter()
        .map(|row| {
            let t = &row.tuned;
            let s = &t.step_info;
            vec![
                format!("{}", t.dims.bore_mm),
                format!("{}", t.dims.rod_mm),
                format!("{}", t.dims.stroke_mm),
                row.paper.map_or("(lost)".into(), |p| format!("{}", p.kp)),
                row.paper.map_or("—".into(), |p| opt4(p.settling_time)),
                pid_text(t.controller()),
                opt4(s.settling_time),
                opt4(s.overshoot),
                f4(t.margins.phase_margin),
                f4(t.margins.gain_margin_db),
                t.stop_reason.to_string(),
            ]
        })
        .collect();
    let head = [
        "D",
        "d",
        "L",
        "paper Kp (Table 3)",
        "t_s, paper Kp (s)",
        "tuned",
        "t_s (s)",
        "OS (%)",
        "PM (°)",
        "GM (dB)",
        "tuner",
    ];
    r.p("Table 3, paper vs tuned. The paper's Ki = 1e-9 and Kd = 1e-6 make its controllers proportional in effect (erratum 12); Table 3's rows for L = 50 and 25 mm are lost.");
    table_csv(r, "table3_position_pid.csv", &head, rows);
}

/// 6. Force PID (Fig. 16–17).
fn force_pid(r: &mut Report, cx: &Ctx) -> anyhow::Result<ForceLoops<Plotted>> {
    r.h(1, "Force PID (Fig. 16–17)");
    let until = cx.pid_until();
    let f = force_loops(cx.plants, Contact::None, cx.target(), &cx.opts, &|resp| {
        plotted(resp, &until)
    })?;
    let resps: Vec<Option<&Plotted>> = f.paper.iter().map(Some).collect();
    r.figure(
        "fig16_17_force_pid_paper",
        "Fig. 16–17: force loops with the paper's gains (Kp = 1e-4, Ki = 1e-6, Kd = 1e-6; D = 80 at L = 50 and 25: Kp = 2e-4, Kd = 1e-5; Tf = 0.01 s assumed). F/U = b0/(V1·V2·s) does not depend on the bore, so the bores coincide, and the larger the stroke the slower the loop, as the paper observes.",
        figure("Force loops with the paper's PID gains (Fig. 16–17)".into(), per_bore(cx, &resps, Y_FORCE, &|c| format!("L = {} mm", c.dims.stroke_mm), None), 2),
    );
    let rows = cx
        .plants
        .iter()
        .zip(f.paper.iter().zip(&f.tuned).zip(&f.paper_pid))
        .map(|(c, ((p, t), pid))| {
            vec![
                format!("{}", c.dims.bore_mm),
                format!("{}", c.dims.stroke_mm),
                pid_text(&pid.pid()),
                opt4(p.info.settling_time()),
                opt4(p.info.overshoot()),
                pid_text(t.controller()),
                opt4(t.step_info.settling_time),
                t.stop_reason.to_string(),
            ]
        })
        .collect();
    let head = [
        "D",
        "L",
        "paper controller",
        "t_s (s)",
        "OS (%)",
        "tuned PI",
        "t_s (s)",
        "tuner",
    ];
    table_csv(r, "force_pid.csv", &head, rows);
    Ok(f)
}

/// The force error r − F of an outcome over its first 3 s, decimated.
fn error_series(o: &Outcome, label: &str) -> Series {
    let e: Vec<f64> = o.y.iter().map(|y| 1.0 - y).collect();
    let end = o.t.partition_point(|&t| t <= 3.0);
    let (x, y) = decimate(&o.t[..end], &e[..end], 3000);
    Series {
        label: label.into(),
        x,
        y,
        dashed: false,
    }
}

/// 7. Error curves (Fig. 18) and Table 4.
fn force_error(r: &mut Report, cx: &Ctx) -> anyhow::Result<()> {
    r.h(1, "Force error before and after PID (Fig. 18, Table 4)");
    let cases = table4(cx.plants, Contact::None)?;
    let panels = cases
        .iter()
        .map(|c| {
            panel(
                format!(
                    "D = {} mm, d = {} mm, L = {} mm",
                    c.dims.bore_mm, c.dims.rod_mm, c.dims.stroke_mm
                ),
                "force error r − F (N per N of setpoint)",
                vec![
                    error_series(&c.before, "before PID (unit-gain loop)"),
                    error_series(&c.after, "after PID (paper's gains)"),
                ],
                Vec::new(),
            )
        })
        .collect();
    let rows = cases
        .iter()
        .map(|c| {
            vec![
                format!("D = {}, L = {}", c.dims.bore_mm, c.dims.stroke_mm),
                format!("{:.4}", c.before.average_error_pct),
                format!("{:.4}", c.after.average_error_pct),
            ]
        })
        .collect();
    r.figure("fig18_force_error", "Fig. 18: force error r − F for a unit setpoint, before PID (unity-gain loop) and after (the paper's gains).", figure("Force error before and after PID (Fig. 18)".into(), panels, 2));
    let head = [
        "cylinder",
        "average steady-state error before PID (%)",
        "after PID (%)",
    ];
    r.p("Table 4 regenerated: the mean of |r − F|/|r| from the settling time to 20 s (docs/conventions.md). The paper's Table 4 values are not in the surviving text; its Fig. 19 numbers are compared below.");
    table_csv(r, "table4_average_error.csv", &head, rows);
    Ok(())
}

/// The report's names of Fig. 19's cases, in its order.
pub(super) const FIG19_CASES: [&str; 3] = [
    "without PID, with disturbance",
    "with PID, with disturbance",
    "with PID, without disturbance",
];

/// 8. Disturbance rejection (Fig. 19), for D = 80, L = 100 when the set has it.
fn disturbance(r: &mut Report, cx: &Ctx) -> anyhow::Result<Option<Fig19>> {
    r.h(1, "Disturbance rejection (Fig. 19)");
    let Some(c) = cx.plants.iter().find(|c| c.is(80.0, 100.0)) else {
        return Ok(None);
    };
    let f = fig19(c, Contact::None, None, &Default::default())?;
    let series = f
        .cases
        .iter()
        .zip(FIG19_CASES)
        .map(|(k, label)| {
            let (x, y) = decimate(&k.outcome.t, &k.outcome.y, 8000);
            Series {
                label: label.into(),
                x,
                y,
                dashed: false,
            }
        })
        .collect();
    r.figure(
        "fig19_disturbance",
        "Fig. 19: D = 80 / d = 25 / L = 100 force loop, unit setpoint, pulses of amplitude 1 every 20 s, width 5 % of the period, from 100 s, at the plant output; the paper's force PID.",
        Figure {
            title: "Disturbance rejection of the force loop (Fig. 19)".into(),
            panels: vec![panel("force response".into(), "force F (N)", series, Vec::new())],
            columns: 1,
            panel_width: 1300,
            panel_height: 460,
        },
    );
    let rows = f
        .cases
        .iter()
        .zip(FIG19_CASES)
        .map(|(k, label)| {
            let o = &k.outcome;
            let rec: Vec<String> = o
                .recovery_times
                .iter()
                .map(|x| x.map_or("—".into(), |v| format!("{v:.3}")))
                .collect();
            vec![
                label.to_string(),
                format!("{:.4}", o.average_error_pct),
                k.paper_average_error_pct
                    .map_or("—".into(), |p| format!("{p}")),
                format!("{:.2}", o.peak_error_pct),
                rec.join(" / "),
            ]
        })
        .collect();
    let head = [
        "case",
        "average error (%)",
        "paper (%)",
        "peak error (%)",
        "recovery after each pulse (s)",
    ];
    table_csv(r, "fig19_disturbance_metrics.csv", &head, rows);
    r.p("The trend does not match the paper: here the loop without PID (a unit gain, closed-loop pole at K_F ≈ 3.7e4 rad/s) rejects the pulses within microseconds, while the paper's slow PID (loop gain ≈ 3.7 rad/s) needs about 2 s. The paper's 5.95 % → 0.785 % come from a Simulink model whose force loop shows impact and oscillation (Fig. 9–10), which the linear F/U of Eq. 27 cannot produce (erratum 9).");
    Ok(Some(f))
}

/// A Bode panel of the tuned loops with its reference line and the gain crossovers.
fn bode_panel(title: &str, y: &str, s: Vec<Series>, line: f64, ll: &str, marks: &[VLine]) -> Panel {
    Panel {
        title: title.into(),
        x_label: "frequency ω (rad/s)".into(),
        y_label: y.into(),
        series: s,
        hlines: vec![HLine {
            y: line,
            label: Some(ll.into()),
        }],
        vlines: marks.to_vec(),
        log_x: true,
        x_range: None,
        y_range: None,
    }
}

/// 9. Bode plots (at the first stroke) and margins of the tuned position loops.
fn bode(r: &mut Report, cx: &Ctx, t3: &Table3) -> anyhow::Result<()> {
    r.h(1, "Frequency response and margins of the tuned loops");
    let (mut mag, mut phase, mut marks, mut rows) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let first = cx.first_stroke();
    for (c, t) in cx.plants.iter().zip(&t3.rows) {
        let pid = t.tuned.controller();
        let m = if c.dims.stroke_mm == first {
            let fr = loop_response(c, Loop::Position, Some(pid), 300, Some(1e-3))?;
            let m = fr.raw_margins;
            let w: Vec<f64> = fr.frequency.iter().map(|p| p.w).collect();
            let label = format!(
                "D = {} mm (PM {:.1}°, GM {:.2} dB)",
                c.dims.bore_mm, m.phase_margin, m.gain_margin_db
            );
            let line = |y: Vec<f64>, label: String| Series {
                label,
                x: w.clone(),
                y,
                dashed: false,
            };
            mag.push(line(
                fr.frequency.iter().map(|p| p.magnitude_db).collect(),
                label.clone(),
            ));
            phase.push(line(
                fr.frequency.iter().map(|p| p.phase_deg).collect(),
                label,
            ));
            marks.extend(m.gain_crossover.map(|x| VLine { x, label: None }));
            m
        } else {
            loop_margins(c, Loop::Position, Some(pid))?
        };
        rows.push(vec![
            format!("{}", c.dims.bore_mm),
            format!("{}", c.dims.stroke_mm),
            pid_text(pid),
            f4(m.gain_margin_db),
            opt4(m.phase_crossover),
            f4(m.phase_margin),
            opt4(m.gain_crossover),
            f4(m.delay_margin),
        ]);
    }
    r.figure(
        "bode_tuned_position",
        format!("Bode plots of the tuned position loops C·G at L = {first} mm; dotted lines: gain crossovers. The lightly damped air-spring resonance sets the gain margin."),
        Figure {
            title: "Tuned position loops: open-loop frequency response".into(),
            panels: vec![
                bode_panel("magnitude", "|C·G(jω)| (dB)", mag, 0.0, "0 dB", &marks),
                bode_panel("phase", "∠C·G(jω) (deg)", phase, -180.0, "−180°", &marks),
            ],
            columns: 1,
            panel_width: 1100,
            panel_height: 380,
        },
    );
    let head = [
        "D",
        "L",
        "controller",
        "GM (dB)",
        "ω_pc (rad/s)",
        "PM (°)",
        "ω_gc (rad/s)",
        "delay margin (s)",
    ];
    table_csv(r, "margins_tuned_position.csv", &head, rows);
    Ok(())
}

/// 10. Paper vs pumpgrind.
fn comparison(
    r: &mut Report,
    cx: &Ctx,
    pos: &[Option<f64>],
    frc: &[Option<f64>],
    fig13: &[Option<f64>],
    f19: Option<&Fig19>,
    contact_rows: Vec<Vec<String>>,
) {
    r.h(1, "Paper vs pumpgrind");
    let cmp = paper_vs_ours(cx.plants, pos, frc, fig13, f19);
    let timed = |what: String, p: &Pair| {
        vec![
            what,
            format!("≈{} s", p.paper),
            opt4(p.ours),
            p.ours.map_or("—".into(), |o| pct_diff(o, p.paper)),
        ]
    };
    let d = |p: &Pair| p.bore_mm.unwrap_or(f64::NAN);
    let mut rows = Vec::new();
    for p in &cmp.position_without_pid {
        let what = format!(
            "position transition without PID, D = {}, L = 100 (Fig. 7)",
            d(p)
        );
        rows.push(timed(what, p));
    }
    let see = if contact_rows.is_empty() {
        ""
    } else {
        "; see the rows through the contact"
    };
    for p in &cmp.force_without_pid {
        rows.push(vec![
            format!("force transition without PID, D = {} (Fig. 9–10)", d(p)),
            format!("≈{} s, with impact and oscillation", p.paper),
            opt4(p.ours),
            format!("not reproducible: F/U is an integrator (erratum 9){see}"),
        ]);
    }
    for p in &cmp.fig13 {
        rows.push(timed(
            format!("position with Fig. 13's gains, D = {}, L = 100", d(p)),
            p,
        ));
    }
    for (p, label) in cmp.fig19.iter().zip(FIG19_CASES) {
        rows.push(vec![
            format!("Fig. 19 average error, {label}"),
            format!("{} %", p.paper),
            p.ours.map_or("—".into(), |o| format!("{o:.4} %")),
            "trend differs (see Fig. 19)".into(),
        ]);
    }
    rows.extend(contact_rows);
    r.data(
        "paper_vs_pumpgrind.csv",
        &["figure", "paper", "pumpgrind", "difference"],
        &rows,
    );
    let head = [
        "figure the paper reports",
        "paper",
        "pumpgrind",
        "difference",
    ];
    r.table(&head, rows);
}

/// The errata in force and the tuning summary.
fn errata(r: &mut Report, v: Variant, t3: &Table3, force: &ForceLoops<Plotted>) {
    r.h(2, "Errata and the variant used");
    r.p(format!(
        "Variant `{}`. Deviations from the printed paper in force:",
        v.name()
    ));
    r.list(v.deviations().iter().map(ToString::to_string).collect());
    r.list(Erratum::READINGS.iter().map(ToString::to_string).collect());
    let designs: Vec<bool> = t3
        .rows
        .iter()
        .map(|t| t.tuned.met)
        .chain(force.tuned.iter().map(|t| t.met))
        .collect();
    r.p(format!(
        "Tuning summary: {} of {} tuned designs meet every limit.",
        designs.iter().filter(|&&m| m).count(),
        designs.len()
    ));
}
