//! `pumpgrind tune`: PID gains to a settling-time target (Table 3 regenerated), or with
//! `--paper` the paper's own controllers evaluated on our model.

use std::fmt::Write as _;
use std::io::IsTerminal as _;

use pumpgrind::control::{Form, Pid};
use pumpgrind::pneumatic::loops::Loop;
use pumpgrind::tune::{Evaluation, StopReason, Target, Tuned, tune};
use pumpgrind::{Cylinder, Params, Plant, Tf, Variant, pneumatic};
use rayon::prelude::*;
use serde_json::{Value, json};

use super::cli::{FormArg, TuneArgs};
use super::cmd_bode::margins_json;
use super::fmt::{mm, pid as pid_text, sci};
use super::plot::{Figure, Panel, Series};
use super::{InputError, Unmet, cylinder, json, loop_kind, output, params_file, units, variant};

use pumpgrind::paper::{self, ASSUMED_TF as PAPER_TF};

struct Row {
    cylinder: Cylinder,
    tuned: Tuned,
    peak_control: f64,
    paper: Option<PaperRef>,
}

/// What the paper reports for a controller (docs/paper.md).
#[derive(Clone, Copy)]
struct PaperRef {
    settling: Option<f64>,
    source: &'static str,
}

fn form(f: FormArg) -> Form {
    match f {
        FormArg::P => Form::P,
        FormArg::Pi => Form::Pi,
        FormArg::Pd => Form::Pd,
        FormArg::Pid => Form::Pid,
    }
}

pub fn run(a: &TuneArgs) -> anyhow::Result<String> {
    let settle = units::duration("--target-settle", &a.target_settle).map_err(InputError)?;
    let overshoot = 100.0 * units::fraction("--overshoot", &a.overshoot).map_err(InputError)?;
    let band = units::fraction("--settle-band", &a.settle_band).map_err(InputError)?;
    let gm_text = a.gain_margin.trim();
    let gain_margin_db: f64 = gm_text
        .strip_suffix("dB")
        .unwrap_or(gm_text)
        .trim()
        .parse()
        .map_err(|_| {
            InputError(format!(
                "--gain-margin = {gm_text:?}: not a number of dB (e.g. 6dB)"
            ))
        })?;
    if !(overshoot.is_finite() && (0.0..100.0).contains(&overshoot)) {
        return Err(InputError(format!(
            "--overshoot = {}: must be in [0, 100) %",
            a.overshoot
        ))
        .into());
    }
    if !(gain_margin_db.is_finite() && gain_margin_db >= 0.0) {
        return Err(InputError(format!("--gain-margin = {gm_text}: must be >= 0 dB")).into());
    }
    if !(a.phase_margin.is_finite() && (0.0..180.0).contains(&a.phase_margin)) {
        return Err(InputError(format!(
            "--phase-margin = {}: must be in [0, 180) degrees",
            a.phase_margin
        ))
        .into());
    }
    let target = Target {
        settling_time: settle,
        overshoot,
        phase_margin: a.phase_margin,
        gain_margin_db,
        band,
    };
    target.validate()?;
    let plot_out = a
        .plot
        .as_deref()
        .map(|p| output::OutputTarget::plot("--plot", p))
        .transpose()?;
    let (set, params) = params_file::load(a.common.params.as_deref())?;
    let v = variant(a.model.variant);
    let l = loop_kind(a.loop_);
    let amplitude = match a.step_amplitude {
        Some(x) if x.is_finite() && x != 0.0 => x,
        Some(x) => {
            return Err(InputError(format!(
                "--step-amplitude = {x}: must be finite and non-zero"
            ))
            .into());
        }
        None => match l {
            Loop::Position => 0.01,
            Loop::Force => {
                let c = pumpgrind::grinding::Conditions {
                    depth_mm: 0.02,
                    feed_m_min: 1.5,
                    speed_m_min: 30.0,
                };
                pumpgrind::grinding::setpoint(&c, Some(2.0))?.normal_n.0
            }
        },
    };
    let cylinders = match cylinder(&a.cyl, &set)? {
        Some(c) => vec![c],
        None => pneumatic::table2(&set)?,
    };
    let rows = if a.paper {
        paper_rows(&params, &cylinders, v, l, target, amplitude)?
    } else {
        let f = form(a.form);
        let bar = progress(cylinders.len());
        let rows: anyhow::Result<Vec<Row>> = cylinders
            .par_iter()
            .map(|&c| {
                let g = plant_tf(&params, c, v, l)?;
                let tuned = tune(&g, f, target)?;
                let peak = peak_control(&g, &tuned.best.pid, target, amplitude)?;
                if let Some(b) = &bar {
                    b.inc(1);
                }
                Ok(Row {
                    cylinder: c,
                    tuned,
                    peak_control: peak,
                    paper: None,
                })
            })
            .collect();
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        rows?
    };
    if let Some(t) = &plot_out {
        let fig = figure(&rows, &params, v, l, target)?;
        t.write(&super::plot::render(&fig, t.format())?)?;
    }
    let out = if a.common.json {
        json_out(&rows, target, l, v, a)?
    } else {
        text(
            &rows,
            target,
            l,
            v,
            a.paper,
            params.voltage_limit(),
            amplitude,
        )?
    };
    let unmet: Vec<String> = rows
        .iter()
        .filter(|r| r.tuned.stop != StopReason::Met)
        .map(|r| {
            format!(
                "D={} L={}: {}",
                mm(r.cylinder.bore()),
                mm(r.cylinder.stroke()),
                reason(&r.tuned, target)
            )
        })
        .collect();
    if !unmet.is_empty() {
        return Err(Unmet {
            output: out,
            summary: format!(
                "{} of {} designs: {}",
                unmet.len(),
                rows.len(),
                unmet.join("; ")
            ),
        }
        .into());
    }
    Ok(out)
}

fn progress(n: usize) -> Option<indicatif::ProgressBar> {
    if n < 4 || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(n as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    bar.set_message("tuning");
    Some(bar)
}

fn plant_tf(params: &Params, c: Cylinder, v: Variant, l: Loop) -> anyhow::Result<Tf> {
    let plant = Plant::build(params, c, v)?;
    Ok(match l {
        Loop::Position => plant.position.tf,
        Loop::Force => plant.force.tf,
    })
}

fn peak_control(g: &Tf, pid: &Pid, target: Target, amplitude: f64) -> anyhow::Result<f64> {
    let ev = pumpgrind::tune::Evaluator::new(g, target)?;
    Ok(ev.peak_control(pid, amplitude)?)
}

/// The paper's controllers (docs/paper.md): Table 3 and Fig. 13 for position, Fig. 16–17 for force.
fn paper_rows(
    params: &Params,
    cylinders: &[Cylinder],
    v: Variant,
    l: Loop,
    target: Target,
    amplitude: f64,
) -> anyhow::Result<Vec<Row>> {
    let mut rows = Vec::new();
    for &c in cylinders {
        let (d, stroke) = (mm(c.bore()), mm(c.stroke()));
        let (pid, paper) = match l {
            Loop::Position => {
                // Table 3 gives L = 100 and L = 80 (the rest of the table is lost).
                let Some(kp) = paper::table3_kp(d, stroke) else {
                    continue;
                };
                (
                    paper::position_pid(kp),
                    PaperRef {
                        settling: None,
                        source: "Table 3",
                    },
                )
            }
            Loop::Force => (
                paper::force_pid(d, stroke),
                PaperRef {
                    settling: None,
                    source: "Fig. 16–17",
                },
            ),
        };
        let g = plant_tf(params, c, v, l)?;
        let ev = pumpgrind::tune::Evaluator::new(&g, target)?;
        rows.push(paper_row(c, &ev, pid, paper, amplitude)?);
        if l == Loop::Position
            && stroke as i64 == 100
            && let Some(&(_, kp, ts)) = paper::FIG13.iter().find(|f| f.0 == d)
        {
            rows.push(paper_row(
                c,
                &ev,
                paper::position_pid(kp),
                PaperRef {
                    settling: Some(ts),
                    source: "Fig. 13",
                },
                amplitude,
            )?);
        }
    }
    Ok(rows)
}

fn paper_row(
    c: Cylinder,
    ev: &pumpgrind::tune::Evaluator,
    pid: Pid,
    paper: PaperRef,
    amplitude: f64,
) -> anyhow::Result<Row> {
    let e: Evaluation = ev.evaluate(&pid)?;
    let stop = if e.meets() {
        StopReason::Met
    } else {
        StopReason::Infeasible {
            binding: e.binding(),
        }
    };
    Ok(Row {
        cylinder: c,
        peak_control: ev.peak_control(&pid, amplitude)?,
        tuned: Tuned {
            best: e,
            stop,
            evaluations: 1,
            infeasibility: None,
        },
        paper: Some(paper),
    })
}

/// Why the tuner stopped, with the per-cylinder reason of an infeasible target.
fn reason(t: &Tuned, target: Target) -> String {
    match &t.infeasibility {
        Some(i) => format!("{} ({})", t.stop.describe(), i.describe(&target)),
        None => t.stop.describe(),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.4}"))
}

fn text(
    rows: &[Row],
    t: Target,
    l: Loop,
    v: Variant,
    paper: bool,
    u_max: f64,
    amplitude: f64,
) -> anyhow::Result<String> {
    let mut o = String::new();
    writeln!(
        o,
        "{} ({} loop, variant {}): target settling {} s (window {:.3}–{} s, {}% band), overshoot ≤ {}%, PM ≥ {}°, GM ≥ {} dB",
        if paper {
            "The paper's controllers on our model"
        } else {
            "Tuned controllers"
        },
        l.name(),
        v.name(),
        t.settling_time,
        0.9 * t.settling_time,
        t.settling_time,
        t.band * 100.0,
        t.overshoot,
        t.phase_margin,
        t.gain_margin_db
    )?;
    writeln!(
        o,
        "{:>5} {:>4} {:>5}  {:<44} {:>9} {:>9} {:>8} {:>8} {:>10}  {:<7}  result",
        "D mm",
        "d mm",
        "L mm",
        "controller",
        "t_s (s)",
        "OS (%)",
        "PM (°)",
        "GM (dB)",
        "peak u (V)",
        "verdict"
    )?;
    let unit = match l {
        Loop::Position => "m",
        Loop::Force => "N",
    };
    writeln!(
        o,
        "(peak u: the valve voltage for a step of {amplitude} {unit}; the valve range is ±{u_max} V)"
    )?;
    for r in rows {
        let c = r.cylinder;
        let e = &r.tuned.best;
        let sat = if r.peak_control > u_max {
            format!(" (exceeds ±{u_max} V)")
        } else {
            String::new()
        };
        let result = match r.paper {
            Some(p) => match (p.settling, e.step.settling_time) {
                (Some(s), Some(ours)) => format!(
                    "paper ({}): ≈{s} s; ours {:.2} s ({})",
                    p.source,
                    ours,
                    super::fmt::pct_diff(ours, s)
                ),
                (Some(s), None) => format!("paper ({}): ≈{s} s; ours does not settle", p.source),
                (None, _) => format!("paper ({}): no time reported", p.source),
            },
            None => reason(&r.tuned, t),
        };
        let verdict = if r.tuned.stop == StopReason::Met {
            "met"
        } else {
            "NOT MET"
        };
        writeln!(
            o,
            "{:>5} {:>4} {:>5}  {:<44} {:>9} {:>9} {:>8.2} {:>8.2} {:>10}  {:<7}  {}{}",
            mm(c.bore()),
            mm(c.rod()),
            mm(c.stroke()),
            pid_text(&e.pid),
            opt(e.step.settling_time),
            opt(e.step.overshoot),
            e.margins.phase_margin,
            e.margins.gain_margin_db,
            sci(r.peak_control),
            verdict,
            result,
            sat
        )?;
    }
    if paper {
        writeln!(
            o,
            "\nThe paper gives Kd without a filter; Tf = {PAPER_TF} s is assumed (Simulink's default N = 100). With Ki = 1e-9 and Kd = 1e-6 the controllers are proportional in effect (erratum 12, docs/paper.md)."
        )?;
    }
    Ok(o)
}

fn json_out(rows: &[Row], t: Target, l: Loop, v: Variant, a: &TuneArgs) -> anyhow::Result<String> {
    let results: Vec<Value> = rows
        .iter()
        .map(|r| {
            let c = r.cylinder;
            let e = &r.tuned.best;
            let mut v = json!({
                "bore_mm": json::num(mm(c.bore())),
                "rod_mm": json::num(mm(c.rod())),
                "stroke_mm": json::num(mm(c.stroke())),
                "loop": l.name(),
                "variant": v.name(),
                "form": e.pid.form().name(),
                "pid": {"kp": json::num(e.pid.kp), "ki": json::num(e.pid.ki), "kd": json::num(e.pid.kd), "tf": json::num(e.pid.tf)},
                "step_info": super::cmd_step::info_json(&e.step),
                "margins": margins_json(&e.margins),
                "peak_control": json::num(r.peak_control),
                "met": r.tuned.stop == StopReason::Met,
                "stop_reason": r.tuned.stop.describe(),
                "evaluations": r.tuned.evaluations,
                "infeasibility": r.tuned.infeasibility.as_ref().map_or(Value::Null, |i| infeasibility_json(i, t)),
            });
            if let Some(p) = r.paper {
                v["paper"] = json!({"source": p.source, "settling_time": p.settling.map_or(Value::Null, json::num)});
            }
            v
        })
        .collect();
    json::to_string(&json!({
        "target": {
            "settling_time": json::num(t.settling_time),
            "overshoot": json::num(t.overshoot),
            "phase_margin": json::num(t.phase_margin),
            "gain_margin_db": json::num(t.gain_margin_db),
            "band": json::num(t.band),
        },
        "mode": if a.paper { "paper" } else { "tune" },
        "results": results,
    }))
}

fn infeasibility_json(i: &pumpgrind::tune::Infeasibility, t: Target) -> Value {
    use pumpgrind::tune::Cause;
    let (cause, limit, value, kp_cap) = match i.cause {
        Some(Cause::Caps {
            limit,
            value,
            kp_cap,
        }) => (
            "caps_kp",
            Value::from(limit.name()),
            json::num(value),
            json::num(kp_cap),
        ),
        Some(Cause::Form) => ("form", Value::Null, Value::Null, Value::Null),
        Some(Cause::Slowest) => ("slowest", Value::Null, Value::Null, Value::Null),
        None => ("none_met", Value::Null, Value::Null, Value::Null),
    };
    json!({
        "missed": i.missed.name(),
        "cause": cause,
        "binding_limit": limit,
        "binding_value": value,
        "kp_cap": kp_cap,
        "achievable_settling_time": i.achievable_settling_time.map_or(Value::Null, json::num),
        "scanned_settling_times": [json::num(i.scanned.0), json::num(i.scanned.1)],
        "text": i.describe(&t),
    })
}

fn figure(rows: &[Row], params: &Params, v: Variant, l: Loop, t: Target) -> anyhow::Result<Figure> {
    let mut panels: Vec<Panel> = Vec::new();
    let mut bores: Vec<f64> = Vec::new();
    for r in rows {
        let d = mm(r.cylinder.bore());
        if !bores.contains(&d) {
            bores.push(d);
        }
    }
    for &d in &bores {
        let mut series = Vec::new();
        for r in rows.iter().filter(|r| mm(r.cylinder.bore()) == d) {
            let g = plant_tf(params, r.cylinder, v, l)?;
            let lp = pumpgrind::sim::unity_loop(
                &g,
                Some(&r.tuned.best.pid.tf()?),
                pumpgrind::sim::ss::DisturbanceAt::Output,
            )?;
            let opts = pumpgrind::sim::StepOptions {
                band: t.band,
                t_final: Some(2.0 * t.settling_time),
                samples: Some(4001),
                ..Default::default()
            };
            let resp = pumpgrind::sim::step_response(&lp.system, 0, 0, &lp.y_over_r, &opts)?;
            series.push(Series {
                label: format!(
                    "L = {} mm, {}",
                    mm(r.cylinder.stroke()),
                    pid_text(&r.tuned.best.pid)
                ),
                x: resp.trajectory.times(),
                y: resp.trajectory.y[0].clone(),
                dashed: r.paper.is_some_and(|p| p.settling.is_some()),
            });
        }
        panels.push(Panel {
            title: format!("D = {d} mm"),
            x_label: "time t (s)".into(),
            y_label: match l {
                Loop::Position => "displacement y (m per m of reference)".into(),
                Loop::Force => "force F (N per N of setpoint)".into(),
            },
            series,
            hlines: Vec::new(),
            vlines: vec![super::plot::VLine {
                x: t.settling_time,
                label: Some(format!("target {} s", t.settling_time)),
            }],
            log_x: false,
            x_range: None,
            y_range: None,
        });
    }
    Ok(Figure {
        title: format!(
            "{} loop, tuned controllers (variant {}, target {} s)",
            l.name(),
            v.name(),
            t.settling_time
        ),
        columns: panels.len().clamp(1, 2),
        panels,
        panel_width: 720,
        panel_height: 440,
    })
}
