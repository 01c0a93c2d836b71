//! The report's sections, in the paper's order.

use pumpgrind::control::Form;
use pumpgrind::disturbance::{Scenario, simulate_scenario};
use pumpgrind::freq;
use pumpgrind::paper;
use pumpgrind::pneumatic::loops::{self, Loop};
use pumpgrind::pneumatic::params::Origin;
use pumpgrind::sim::StepOptions;
use pumpgrind::sim::stepinfo::StepInfo;
use pumpgrind::stability::analyze;
use pumpgrind::tune::{StopReason, Target, tune};
use pumpgrind::{Cylinder, ParamSet, Params, Plant, Variant, pneumatic};
use rayon::prelude::*;

use super::Report;
use super::common::{Plotted, Y_FORCE, Y_POS, closed, csv, f4, figure, opt4, panel, series_of};
use crate::app::fmt::{mm, pct_diff, pid as pid_text, sci};
use crate::app::plot::{Figure, HLine, Panel, Series, VLine, decimate};

/// Progress ticks `build` makes.
pub const STEPS: u64 = 9;

struct Cyl {
    c: Cylinder,
    plant: Plant,
    d: f64,
    rod: f64,
    l: f64,
}

/// Build every section.
pub fn build(
    set: &ParamSet,
    params: &Params,
    v: Variant,
    target_settle: f64,
    tick: &dyn Fn(),
) -> anyhow::Result<Report> {
    let mut r = Report::default();
    let cyls: Vec<Cyl> = pneumatic::table2(set)?
        .into_iter()
        .map(|c| -> anyhow::Result<Cyl> {
            Ok(Cyl {
                c,
                plant: Plant::build(params, c, v)?,
                d: mm(c.bore()),
                rod: mm(c.rod()),
                l: mm(c.stroke()),
            })
        })
        .collect::<anyhow::Result<_>>()?;
    let bores: Vec<f64> = {
        let mut b: Vec<f64> = cyls.iter().map(|c| c.d).collect();
        b.dedup();
        b
    };
    let strokes: Vec<f64> = set.strokes_mm.clone();

    r.p(format!(
        "Regenerated from the model of Su et al., Appl. Sci. 2022, 12(19), 9708, with the parameter set below (model variant `{}`). Every number traces to an equation of the paper and a parameter; the errata in force are listed in the last section. Reproduce with `pumpgrind report`.",
        v.name()
    ));

    // 1. Parameters (Table 1) and cylinders (Table 2).
    r.h(1, "Parameters (Table 1) and cylinders (Table 2)");
    let mut rows = Vec::new();
    for e in set.entries() {
        let value = match (e.value, e.key) {
            (Some(x), _) => format!("{x}"),
            (None, "rodless_pressure_mpa") => format!("{} (derived)", params.p10() / 1e6),
            (None, "rod_pressure_mpa") => format!("{} (derived)", params.p20() / 1e6),
            (None, _) => "derived".into(),
        };
        let source = match &e.origin {
            Origin::Default => e.source.to_string(),
            Origin::Override(f) => format!("overridden by {f}"),
        };
        rows.push(vec![
            e.symbol.to_string(),
            e.key.to_string(),
            value,
            e.unit.to_string(),
            source,
        ]);
    }
    r.table(
        &["symbol", "key", "value", "unit", "provenance"],
        rows.clone(),
    );
    r.data(
        "parameters.csv",
        csv(&["symbol", "key", "value", "unit", "provenance"], &rows),
    );
    let rows: Vec<Vec<String>> = cyls
        .iter()
        .map(|c| {
            vec![
                format!("{}", c.d),
                format!("{}", c.rod),
                format!("{}", c.l),
                sci(c.c.a1()),
                sci(c.c.a2()),
                sci(c.c.v1()),
                sci(c.c.v2()),
            ]
        })
        .collect();
    let head = [
        "D (mm)", "d (mm)", "L (mm)", "A1 (m²)", "A2 (m²)", "V1 (m³)", "V2 (m³)",
    ];
    r.p(format!(
        "Cylinders: {}; A1 = πD²/4, A2 = π(D²−d²)/4.",
        ParamSet::cylinders_source()
    ));
    r.table(&head, rows.clone());
    r.data("cylinders.csv", csv(&head, &rows));
    tick();

    // 2. Transfer functions (Eq. 24–27).
    r.h(1, "Transfer functions (Eq. 24–27)");
    r.p(format!(
        "Composed from the blocks of Eq. 20–23. Y/U = b0/(a3·s³ + a2·s² + a1·s) with {}, a3 = M·V1·V2, a2 = f·V1·V2, a1 = K_p·V1·V2, {}. In F/U (Eq. 27) the numerator M·s² + f·s + K_p cancels exactly against a3·s² + a2·s + a1 = V1·V2·(M·s² + f·s + K_p): F/U = b0/(V1·V2·s), a pure integrator (erratum 9); minreal finds and removes the pair in every cylinder.",
        v.b0_formula(),
        v.air_spring_formula()
    ));
    let mut rows = Vec::new();
    for c in &cyls {
        let p = &c.plant;
        let cancelled = p
            .force
            .cancelled
            .iter()
            .filter(|z| z.im >= 0.0)
            .map(|z| format!("{} ± {}j", sci(z.re), sci(z.im.abs())))
            .collect::<Vec<_>>()
            .join(", ");
        rows.push(vec![
            format!("{}", c.d),
            format!("{}", c.rod),
            format!("{}", c.l),
            sci(p.air_spring),
            sci(p.b0),
            sci(p.a3),
            sci(p.a2),
            sci(p.a1),
            format!("{}", p.force.tf),
            cancelled,
        ]);
    }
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
    r.table(&head, rows.clone());
    r.data("transfer_functions.csv", csv(&head, &rows));
    tick();

    // 3. Stability (Eq. 28–42).
    r.h(1, "Stability (Hurwitz, Eq. 28–30) and margins");
    r.p("Closed position loop (unity feedback) of every cylinder: minors of the normalised characteristic polynomial, the verdict, the minimum damping f_min = M·b0/(K_p·V1·V2) that keeps it stable and the critical proportional gain K_crit = a1·a2/(a3·b0) with its crossing frequency √(a1/a3).");
    let mut rows = Vec::new();
    for c in &cyls {
        let s = analyze(&loops::characteristic(&c.plant, Loop::Position, 1.0))?;
        let m = loops::margins(&c.plant, Loop::Position);
        let minor = |k: usize| s.minors.get(k).map_or("—".to_string(), |&x| sci(x));
        rows.push(vec![
            format!("{}", c.d),
            format!("{}", c.rod),
            format!("{}", c.l),
            minor(0),
            minor(1),
            minor(2),
            s.verdict.name().into(),
            f4(m.f_min),
            f4(m.k_crit),
            opt4(m.w_crit),
        ]);
    }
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
    r.table(&head, rows.clone());
    r.data("stability.csv", csv(&head, &rows));
    r.p(format!(
        "With f = {} N·s/m the force loop's characteristic polynomial (M·s² + f·s + K_p)·(V1·V2·s + K·b0) is stable for every K > 0: the cancelled air-spring mode remains a (stable) mode of the loop.",
        params.damping()
    ));
    tick();

    // 4. Responses without PID (Fig. 7–10).
    r.h(1, "Step responses without PID (Fig. 7–10)");
    let opts = StepOptions::default();
    // Plotted up to twice the settling time.
    let twice_ts = |i: &StepInfo| Some(2.0 * i.settling_time.unwrap_or(1.0));
    let pos: Vec<Plotted> = cyls
        .par_iter()
        .map(|c| closed(&c.plant.position.tf, None, &opts, &twice_ts))
        .collect::<anyhow::Result<_>>()?;
    let frc: Vec<Plotted> = cyls
        .par_iter()
        .map(|c| closed(&c.plant.force.tf, None, &opts, &twice_ts))
        .collect::<anyhow::Result<_>>()?;
    // The paper's layout: one panel per bore (its strokes), then one per stroke (its bores).
    let by_layout = |resps: &[Plotted], y_label: &str| -> Vec<Panel> {
        let group = |title: String, keep: &dyn Fn(&Cyl) -> bool, name: &dyn Fn(&Cyl) -> String| {
            let series = cyls
                .iter()
                .zip(resps)
                .filter(|(c, _)| keep(c))
                .map(|(c, s)| {
                    series_of(
                        s,
                        format!("{} (t_s = {})", name(c), opt4(s.info.settling_time)),
                    )
                })
                .collect();
            panel(title, y_label, series, Vec::new())
        };
        let mut panels: Vec<Panel> = bores
            .iter()
            .map(|&d| {
                group(format!("D = {d} mm"), &|c| c.d == d, &|c| {
                    format!("L = {} mm", c.l)
                })
            })
            .collect();
        panels.extend(strokes.iter().map(|&l| {
            group(format!("L = {l} mm"), &|c| c.l == l, &|c| {
                format!("D = {} mm", c.d)
            })
        }));
        panels
    };
    r.figure(
        "fig07_08_position",
        "Fig. 7–8: unity-feedback position loops; top row one panel per bore (its strokes), bottom row one per stroke (its bores). t_s: 2 % settling time, s.",
        figure("Position step responses without PID (Fig. 7–8)".into(), by_layout(&pos, Y_POS), bores.len().max(1)),
    );
    r.figure(
        "fig09_10_force",
        "Fig. 9–10: unity-feedback force loops. F/U is an integrator (erratum 9), so every loop is first order and settles in about 0.1 ms; the paper's ≈0.3 s transients with impact and oscillation cannot come from this transfer function.",
        figure("Force step responses without PID (Fig. 9–10)".into(), by_layout(&frc, Y_FORCE), bores.len().max(1)),
    );
    let rows: Vec<Vec<String>> = cyls
        .iter()
        .zip(pos.iter().zip(&frc))
        .map(|(c, (p, f))| {
            vec![
                format!("{}", c.d),
                format!("{}", c.rod),
                format!("{}", c.l),
                opt4(p.info.rise_time),
                opt4(p.info.settling_time),
                opt4(p.info.overshoot),
                opt4(f.info.settling_time),
            ]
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
    r.table(&head, rows.clone());
    r.data("steps_without_pid.csv", csv(&head, &rows));
    tick();

    // 5. Position PID (Fig. 13–14, Table 3).
    r.h(1, "Position PID (Fig. 13–14, Table 3)");
    let target = Target {
        settling_time: target_settle,
        ..Target::default()
    };
    let tuned_pos: Vec<_> = cyls
        .par_iter()
        .map(|c| tune(&c.plant.position.tf, Form::Pi, target))
        .collect::<Result<_, _>>()?;
    let fig13_kp = |d: f64| paper::FIG13.iter().find(|f| f.0 == d).map_or(1.0, |f| f.1);
    let table3_kp = paper::table3_kp;
    let paper_pid = paper::position_pid;
    // Plotted up to twice the settling time, and at least twice the target.
    let pid_until =
        |i: &StepInfo| Some(2.0 * i.settling_time.unwrap_or(target_settle).max(target_settle));
    let fig13: Vec<Plotted> = cyls
        .par_iter()
        .map(|c| {
            closed(
                &c.plant.position.tf,
                Some(&paper_pid(fig13_kp(c.d))),
                &opts,
                &pid_until,
            )
        })
        .collect::<anyhow::Result<_>>()?;
    let tuned_resp: Vec<Plotted> = cyls
        .par_iter()
        .zip(&tuned_pos)
        .map(|(c, t)| closed(&c.plant.position.tf, Some(&t.best.pid), &opts, &pid_until))
        .collect::<anyhow::Result<_>>()?;
    let per_bore = |resps: &[Plotted],
                    y_label: &str,
                    label: &dyn Fn(&Cyl) -> String,
                    vl: Option<f64>|
     -> Vec<Panel> {
        bores
            .iter()
            .map(|&d| {
                let series = cyls
                    .iter()
                    .zip(resps)
                    .filter(|(c, _)| c.d == d)
                    .map(|(c, s)| {
                        series_of(
                            s,
                            format!("{} (t_s = {})", label(c), opt4(s.info.settling_time)),
                        )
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
    };
    r.figure(
        "fig13_position_pid_paper",
        "Fig. 13: position loops with the paper's gains of Fig. 13's caption (Kp = 5 / 3 / 0.9 / 0.9, Ki = 1e-9, Kd = 1e-6; Tf = 0.01 s assumed).",
        figure("Position loops with the paper's PID gains (Fig. 13)".into(), per_bore(&fig13, Y_POS, &|c| format!("L = {} mm, Kp = {}", c.l, fig13_kp(c.d)), None), 2),
    );
    r.figure(
        "fig14_position_pid_tuned",
        format!("Fig. 14 regenerated with tuned PI controllers: settling target {target_settle} s (window [{:.3}, {target_settle}] s), overshoot ≤ 2 %, PM ≥ 45°, GM ≥ 6 dB.", 0.9 * target_settle),
        figure("Position loops with tuned PI controllers".into(), per_bore(&tuned_resp, Y_POS, &|c| format!("L = {} mm", c.l), Some(target_settle)), 2),
    );
    let paper_eval: Vec<Option<(f64, Option<f64>)>> = cyls
        .par_iter()
        .map(|c| -> anyhow::Result<_> {
            Ok(match table3_kp(c.d, c.l) {
                Some(kp) => Some((
                    kp,
                    closed(&c.plant.position.tf, Some(&paper_pid(kp)), &opts, &|_| {
                        Some(0.0)
                    })?
                    .info
                    .settling_time,
                )),
                None => None,
            })
        })
        .collect::<anyhow::Result<_>>()?;
    let mut rows = Vec::new();
    for ((c, t), pe) in cyls.iter().zip(&tuned_pos).zip(&paper_eval) {
        let e = &t.best;
        rows.push(vec![
            format!("{}", c.d),
            format!("{}", c.rod),
            format!("{}", c.l),
            pe.map_or("(lost)".into(), |(kp, _)| format!("{kp}")),
            pe.map_or("—".into(), |(_, ts)| opt4(ts)),
            pid_text(&e.pid),
            opt4(e.step.settling_time),
            opt4(e.step.overshoot),
            f4(e.margins.phase_margin),
            f4(e.margins.gain_margin_db),
            t.stop.describe(),
        ]);
    }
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
    r.table(&head, rows.clone());
    r.data("table3_position_pid.csv", csv(&head, &rows));
    tick();

    // 6. Force PID (Fig. 16–17).
    r.h(1, "Force PID (Fig. 16–17)");
    let paper_force = |c: &Cyl| paper::force_pid(c.d, c.l);
    let force_paper: Vec<Plotted> = cyls
        .par_iter()
        .map(|c| closed(&c.plant.force.tf, Some(&paper_force(c)), &opts, &pid_until))
        .collect::<anyhow::Result<_>>()?;
    let tuned_force: Vec<_> = cyls
        .par_iter()
        .map(|c| tune(&c.plant.force.tf, Form::Pi, target))
        .collect::<Result<_, _>>()?;
    r.figure(
        "fig16_17_force_pid_paper",
        "Fig. 16–17: force loops with the paper's gains (Kp = 1e-4, Ki = 1e-6, Kd = 1e-6; D = 80 at L = 50 and 25: Kp = 2e-4, Kd = 1e-5; Tf = 0.01 s assumed). F/U = b0/(V1·V2·s) does not depend on the bore, so the bores coincide, and the larger the stroke the slower the loop, as the paper observes.",
        figure("Force loops with the paper's PID gains (Fig. 16–17)".into(), per_bore(&force_paper, Y_FORCE, &|c| format!("L = {} mm", c.l), None), 2),
    );
    let rows: Vec<Vec<String>> = cyls
        .iter()
        .zip(force_paper.iter().zip(&tuned_force))
        .map(|(c, (p, t))| {
            vec![
                format!("{}", c.d),
                format!("{}", c.l),
                pid_text(&paper_force(c)),
                opt4(p.info.settling_time),
                opt4(p.info.overshoot),
                pid_text(&t.best.pid),
                opt4(t.best.step.settling_time),
                t.stop.describe(),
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
    r.table(&head, rows.clone());
    r.data("force_pid.csv", csv(&head, &rows));
    tick();

    // 7. Error curves and Table 4.
    r.h(1, "Force error before and after PID (Fig. 18, Table 4)");
    let pick = |d: f64, l: f64| cyls.iter().position(|c| c.d == d && c.l == l);
    let mut panels = Vec::new();
    let mut rows = Vec::new();
    for (d, l) in [(80.0, 100.0), (25.0, 25.0)] {
        let Some(i) = pick(d, l) else { continue };
        let c = &cyls[i];
        let g = &c.plant.force.tf;
        let scen = Scenario {
            t_final: 20.0,
            ..Scenario::default()
        };
        let before = simulate_scenario(g, None, &scen, false)?;
        let after = simulate_scenario(g, Some(&paper_force(c)), &scen, false)?;
        let err = |o: &pumpgrind::disturbance::Outcome, label: &str| {
            let e: Vec<f64> = o.y.iter().map(|y| 1.0 - y).collect();
            let end = o.t.partition_point(|&t| t <= 3.0);
            let (x, y) = decimate(&o.t[..end], &e[..end], 3000);
            Series {
                label: label.into(),
                x,
                y,
                dashed: false,
            }
        };
        panels.push(panel(
            format!("D = {d} mm, d = {} mm, L = {l} mm", c.rod),
            "force error r − F (N per N of setpoint)",
            vec![
                err(&before, "before PID (unit-gain loop)"),
                err(&after, "after PID (paper's gains)"),
            ],
            Vec::new(),
        ));
        rows.push(vec![
            format!("D = {d}, L = {l}"),
            format!("{:.4}", before.average_error_pct),
            format!("{:.4}", after.average_error_pct),
        ]);
    }
    r.figure("fig18_force_error", "Fig. 18: force error r − F for a unit setpoint, before PID (unity-gain loop) and after (the paper's gains).", figure("Force error before and after PID (Fig. 18)".into(), panels, 2));
    let head = [
        "cylinder",
        "average steady-state error before PID (%)",
        "after PID (%)",
    ];
    r.p("Table 4 regenerated: the mean of |r − F|/|r| from the settling time to 20 s (docs/conventions.md). The paper's Table 4 values are not in the surviving text; its Fig. 19 numbers are compared below.");
    r.table(&head, rows.clone());
    r.data("table4_average_error.csv", csv(&head, &rows));
    tick();

    // 8. Fig. 19.
    r.h(1, "Disturbance rejection (Fig. 19)");
    let mut dist_rows = Vec::new();
    if let Some(i) = pick(80.0, 100.0) {
        let c = &cyls[i];
        let g = &c.plant.force.tf;
        let scen = Scenario::default();
        let pid = paper_force(c);
        let specs = [
            ("without PID, with disturbance", None, true),
            ("with PID, with disturbance", Some(&pid), true),
            ("with PID, without disturbance", Some(&pid), false),
        ];
        // Each outcome is reduced to its plotted points and metrics at once.
        let mut series = Vec::new();
        let mut cases = Vec::new();
        for ((l, ctrl, disturbed), paper) in specs.into_iter().zip(paper::FIG19_AVERAGE_ERROR) {
            let o = simulate_scenario(g, ctrl, &scen, disturbed)?;
            let (x, y) = decimate(&o.t, &o.y, 8000);
            series.push(Series {
                label: l.into(),
                x,
                y,
                dashed: false,
            });
            cases.push((
                l,
                o.average_error_pct,
                o.peak_error_pct,
                o.recovery_times,
                paper,
            ));
        }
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
        for (l, average, peak, recovery, paper) in &cases {
            let rec: Vec<String> = recovery
                .iter()
                .map(|x| x.map_or("—".into(), |v| format!("{v:.3}")))
                .collect();
            dist_rows.push(vec![
                (*l).to_string(),
                format!("{average:.4}"),
                format!("{paper}"),
                format!("{peak:.2}"),
                rec.join(" / "),
            ]);
        }
        let head = [
            "case",
            "average error (%)",
            "paper (%)",
            "peak error (%)",
            "recovery after each pulse (s)",
        ];
        r.table(&head, dist_rows.clone());
        r.data("fig19_disturbance_metrics.csv", csv(&head, &dist_rows));
        r.p("The trend does not match the paper: here the loop without PID (a unit gain, closed-loop pole at K_F ≈ 3.7e4 rad/s) rejects the pulses within microseconds, while the paper's slow PID (loop gain ≈ 3.7 rad/s) needs about 2 s. The paper's 5.95 % → 0.785 % come from a Simulink model whose force loop shows impact and oscillation (Fig. 9–10), which the linear F/U of Eq. 27 cannot produce (erratum 9).");
    }
    tick();

    // 9. Bode plots of the tuned loops.
    r.h(1, "Frequency response and margins of the tuned loops");
    let mut mag = Vec::new();
    let mut phase = Vec::new();
    let mut marks = Vec::new();
    let mut rows = Vec::new();
    for (c, t) in cyls.iter().zip(&tuned_pos) {
        let l = t.best.pid.tf()?.series(&c.plant.position.tf);
        let m = freq::margins(&l)?;
        rows.push(vec![
            format!("{}", c.d),
            format!("{}", c.l),
            pid_text(&t.best.pid),
            f4(m.gain_margin_db),
            opt4(m.phase_crossover),
            f4(m.phase_margin),
            opt4(m.gain_crossover),
            f4(m.delay_margin),
        ]);
        if c.l == strokes.first().copied().unwrap_or(100.0) {
            let (w0, w1) = freq::default_range(&l, &m)?;
            let pts = freq::bode(&l, w0.max(1e-3), w1, 300)?;
            let w: Vec<f64> = pts.iter().map(|p| p.w).collect();
            let label = format!(
                "D = {} mm (PM {:.1}°, GM {:.2} dB)",
                c.d, m.phase_margin, m.gain_margin_db
            );
            mag.push(Series {
                label: label.clone(),
                x: w.clone(),
                y: pts.iter().map(|p| p.magnitude_db).collect(),
                dashed: false,
            });
            phase.push(Series {
                label,
                x: w,
                y: pts.iter().map(|p| p.phase_deg).collect(),
                dashed: false,
            });
            if let Some(x) = m.gain_crossover {
                marks.push(VLine { x, label: None });
            }
        }
    }
    let bode_panel = |title: &str, y: &str, s: Vec<Series>, line: f64, ll: &str| Panel {
        title: title.into(),
        x_label: "frequency ω (rad/s)".into(),
        y_label: y.into(),
        series: s,
        hlines: vec![HLine {
            y: line,
            label: Some(ll.into()),
        }],
        vlines: marks.clone(),
        log_x: true,
        x_range: None,
        y_range: None,
    };
    r.figure(
        "bode_tuned_position",
        format!("Bode plots of the tuned position loops C·G at L = {} mm; dotted lines: gain crossovers. The lightly damped air-spring resonance sets the gain margin.", strokes.first().copied().unwrap_or(100.0)),
        Figure {
            title: "Tuned position loops: open-loop frequency response".into(),
            panels: vec![
                bode_panel("magnitude", "|C·G(jω)| (dB)", mag, 0.0, "0 dB"),
                bode_panel("phase", "∠C·G(jω) (deg)", phase, -180.0, "−180°"),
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
    r.table(&head, rows.clone());
    r.data("margins_tuned_position.csv", csv(&head, &rows));
    tick();

    // 10. Paper vs pumpgrind.
    r.h(1, "Paper vs pumpgrind");
    let ts_of =
        |resps: &[Plotted], d: f64, l: f64| pick(d, l).and_then(|i| resps[i].info.settling_time);
    let mut rows = Vec::new();
    for (d, paper) in paper::POSITION_WITHOUT_PID {
        let ours = ts_of(&pos, d, 100.0);
        rows.push(vec![
            format!("position transition without PID, D = {d}, L = 100 (Fig. 7)"),
            format!("≈{paper} s"),
            opt4(ours),
            ours.map_or("—".into(), |o| pct_diff(o, paper)),
        ]);
    }
    for (d, paper) in paper::FORCE_WITHOUT_PID {
        let ours = ts_of(&frc, d, 100.0);
        rows.push(vec![
            format!("force transition without PID, D = {d} (Fig. 9–10)"),
            format!("≈{paper} s, with impact and oscillation"),
            opt4(ours),
            "not reproducible: F/U is an integrator (erratum 9)".into(),
        ]);
    }
    for &(d, _, paper) in &paper::FIG13 {
        let ours = ts_of(&fig13, d, 100.0);
        rows.push(vec![
            format!("position with Fig. 13's gains, D = {d}, L = 100"),
            format!("≈{paper} s"),
            opt4(ours),
            ours.map_or("—".into(), |o| pct_diff(o, paper)),
        ]);
    }
    for row in &dist_rows {
        rows.push(vec![
            format!("Fig. 19 average error, {}", row[0]),
            format!("{} %", row[2]),
            format!("{} %", row[1]),
            "trend differs (see Fig. 19)".into(),
        ]);
    }
    r.table(
        &[
            "figure the paper reports",
            "paper",
            "pumpgrind",
            "difference",
        ],
        rows.clone(),
    );
    r.data(
        "paper_vs_pumpgrind.csv",
        csv(&["figure", "paper", "pumpgrind", "difference"], &rows),
    );
    r.h(2, "Errata and the variant used");
    r.p(format!(
        "Variant `{}`. Deviations from the printed paper in force:",
        v.name()
    ));
    r.list(v.deviations().iter().map(|s| s.to_string()).collect());
    r.list(vec![
        "erratum 5: P_p = P_s, P_k = P_a, T = T0; the air-spring K_p and the proportional gain Kp are kept apart".into(),
        "erratum 9: Eq. 27 cancels exactly, F/U = b0/(V1·V2·s); the paper's force transients need a contact model the paper does not give".into(),
        "erratum 10: the final-value theorem is applied with its factor s (Eq. 37, 40)".into(),
        "erratum 11: Fig. 9(b)'s caption names D = 50, d = 25 for the 80/25 cylinder".into(),
        "erratum 12: with Ki = 1e-9 and Kd = 1e-6 the paper's controllers are proportional in effect".into(),
    ]);
    let unmet: usize = tuned_pos
        .iter()
        .chain(&tuned_force)
        .filter(|t| t.stop != StopReason::Met)
        .count();
    r.p(format!(
        "Tuning summary: {} of {} tuned designs meet every limit.",
        tuned_pos.len() + tuned_force.len() - unmet,
        tuned_pos.len() + tuned_force.len()
    ));
    tick();
    Ok(r)
}
