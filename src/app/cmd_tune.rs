//! `pumpgrind tune`: PID gains to a settling-time target (Table 3 regenerated), or with
//! `--paper` the paper's own controllers evaluated on our model.

use std::fmt::Write as _;
use std::io::IsTerminal as _;

use pumpgrind::control::Form;
use pumpgrind::paper::ASSUMED_TF as PAPER_TF;
use pumpgrind::pneumatic::loops::Loop;
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::metrics::TargetSummary;
use pumpgrind::study::steps::closed_step;
use pumpgrind::study::tuning::{TuningRow, paper_rows, tuned_rows};
use pumpgrind::tune::Target;
use pumpgrind::{Variant, pneumatic};
use serde::Serialize;

use super::cli::{FormArg, TuneArgs};
use super::fmt::{pid as pid_text, sci};
use super::plot::{Figure, Panel, Series};
use super::{InputError, Unmet, cylinder, loop_kind, operating, output, render, units, variant};

fn form(f: FormArg) -> Form {
    match f {
        FormArg::P => Form::P,
        FormArg::Pi => Form::Pi,
        FormArg::Pd => Form::Pd,
        FormArg::Pid => Form::Pid,
    }
}

/// A tuned gain refused as input (`ki = inf` for `--target-settle 5e-324`) comes from the
/// targets, not from a flag the user gave: the message names `--target-settle` and its value.
fn gain_from_target(e: anyhow::Error, a: &TuneArgs) -> anyhow::Error {
    let core = e.chain().find_map(|c| {
        c.downcast_ref::<ctrlkit::Error>()
            .or_else(|| match c.downcast_ref() {
                Some(pumpgrind::Error::Core(k)) => Some(k),
                _ => None,
            })
    });
    match core.and_then(ctrlkit::Error::param).and_then(super::pid_part) {
        Some(_) => InputError(format!(
            "--target-settle = {}: no controller of this form is representable for it ({}); give a longer settling time",
            a.target_settle.trim(),
            core.map(ToString::to_string).unwrap_or_default()
        ))
        .into(),
        None => e,
    }
}

/// The largest `--gain-margin` accepted, dB (a factor of 10^5 in gain).
const GM_MAX_DB: f64 = 100.0;
/// The largest `--phase-margin` accepted, degrees.
const PM_MAX_DEG: f64 = 90.0;

/// The tuning target of the flags.
fn target(a: &TuneArgs) -> anyhow::Result<Target> {
    let settle = units::duration("--target-settle", &a.target_settle).map_err(InputError)?;
    let overshoot = 100.0
        * units::fraction_in("--overshoot", &a.overshoot, "[0, 100) %").map_err(InputError)?;
    let band = units::fraction_in(
        "--settle-band",
        &a.settle_band,
        "[1e-10, 50) %, i.e. [1e-12, 0.5)",
    )
    .map_err(InputError)?;
    let gm_text = a.gain_margin.trim();
    let gain_margin_db: f64 = gm_text
        .strip_suffix("dB")
        .unwrap_or(gm_text)
        .trim()
        .parse()
        .map_err(|_| {
            InputError(format!(
                "--gain-margin = {gm_text:?}: not a number of dB (e.g. 6dB); accepted: [0, {GM_MAX_DB}] dB"
            ))
        })?;
    // The accepted ranges (docs/cli.md): a specification outside them is no design target
    // (a gain margin of 1e300 dB, a phase margin above 90° that no loop of this kind reaches).
    if !(overshoot.is_finite() && (0.0..100.0).contains(&overshoot)) {
        // A bare number is a fraction: "2" is 200 %, which reads as inside [0, 100) unless
        // the message says what it was taken for.
        let taken = if a.overshoot.trim().ends_with('%') {
            String::new()
        } else {
            format!(
                " (a bare number is a fraction: {} %; write e.g. 2% or 0.02)",
                super::fmt::rounded(overshoot)
            )
        };
        return Err(InputError(format!(
            "--overshoot = {}{taken}: must be in [0, 100) %",
            a.overshoot.trim()
        ))
        .into());
    }
    if !(gain_margin_db.is_finite() && (0.0..=GM_MAX_DB).contains(&gain_margin_db)) {
        return Err(InputError(format!(
            "--gain-margin = {gm_text}: must be in [0, {GM_MAX_DB}] dB"
        ))
        .into());
    }
    if !(a.phase_margin.is_finite() && (0.0..=PM_MAX_DEG).contains(&a.phase_margin)) {
        return Err(InputError(format!(
            "--phase-margin = {}: must be in [0, {PM_MAX_DEG}] degrees",
            super::fmt::num(a.phase_margin)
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
    Ok(target)
}

/// The step of the peak-voltage check: `--step-amplitude`, or 10 mm for position and the
/// grinding force of Eq. 1 (a_p = 0.02 mm, v_w = 1.5 m/min, v_s = 30 m/min) for force. A
/// position step must stay inside every tuned cylinder's stroke, |step| < L/2 (a step of
/// 1e300 m printed a peak voltage of 9e300 V).
fn amplitude(a: &TuneArgs, l: Loop, cylinders: &[pumpgrind::Cylinder]) -> anyhow::Result<f64> {
    let Some(text) = a.step_amplitude.as_deref() else {
        return match l {
            Loop::Position => Ok(0.01),
            Loop::Force(_) => {
                let c = pumpgrind::grinding::Conditions {
                    depth_mm: 0.02,
                    feed_m_min: 1.5,
                    speed_m_min: 30.0,
                };
                Ok(pumpgrind::grinding::setpoint(&c, Some(2.0))?.normal_n.0)
            }
        };
    };
    let flag = "--step-amplitude";
    let x = match l {
        Loop::Position => step_length(text)?,
        Loop::Force(_) => units::force(flag, text).map_err(InputError)?,
    };
    if x == 0.0 {
        return Err(InputError(format!("{flag} = {text}: must be finite and non-zero")).into());
    }
    if let Loop::Position = l
        && let Some(c) = cylinders
            .iter()
            .min_by(|p, q| p.stroke().total_cmp(&q.stroke()))
        && x.abs() >= c.stroke() / 2.0
    {
        return Err(InputError(format!(
            "{flag} = {text}: the step must stay inside the stroke: |step| < L/2 = {} mm (D = {} mm, L = {} mm)",
            super::fmt::num(super::fmt::mm(c.stroke() / 2.0)),
            super::fmt::num(super::fmt::mm(c.bore())),
            super::fmt::num(super::fmt::mm(c.stroke()))
        ))
        .into());
    }
    Ok(x)
}

/// A position step in m from `10mm`, `1cm`, `500um`, `0.01m` (a bare number is m, as the
/// flag always took it).
fn step_length(text: &str) -> Result<f64, InputError> {
    units::length("--step-amplitude", text, 1.0).map_err(InputError)
}

pub fn run(a: &TuneArgs) -> anyhow::Result<String> {
    let target = target(a)?;
    let plot_out = output::OutputTarget::plot_flag(a.plot.as_deref())?;
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.model.valve)?;
    let v = variant(a.model.variant);
    let op = operating(&a.model.operating)?;
    let l = loop_kind(a.loop_, &a.model);
    let cylinders = match cylinder(&a.cyl, &set)? {
        Some(c) => vec![c],
        None => pneumatic::table2(&set)?,
    };
    let amplitude = amplitude(a, l, &cylinders)?;
    let plants = cylinders
        .iter()
        .map(|&c| CylinderPlant::build_at(&set, &params, c, v, op, "--load"))
        .collect::<Result<Vec<_>, _>>()?;
    let rows = if a.paper {
        paper_rows(&plants, l, target, Some(amplitude))?
    } else {
        let bar = progress(plants.len());
        let inc = || {
            if let Some(b) = &bar {
                b.inc(1);
            }
        };
        let rows = tuned_rows(&plants, l, form(a.form), target, Some(amplitude), &inc);
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        rows.map_err(|e| gain_from_target(e.into(), a))?
    };
    if let Some(t) = &plot_out {
        let fig = figure(&rows, &plants, v, l, target)?;
        t.write(&super::plot::render(&fig, t.format())?)?;
    }
    let out = if a.common.json {
        render::json(&TuneJson {
            target: TargetSummary::from(&target),
            mode: if a.paper { "paper" } else { "tune" },
            results: &rows,
        })?
    } else {
        let mut o = String::new();
        header(
            &mut o,
            target,
            l,
            v,
            a.paper,
            params.voltage_limit(),
            amplitude,
        )?;
        for r in &rows {
            row_line(&mut o, r, params.voltage_limit())?;
        }
        if a.paper {
            writeln!(
                o,
                "\nThe paper gives Kd without a filter; Tf = {PAPER_TF} s is assumed (Simulink's default N = 100). With Ki = 1e-9 and Kd = 1e-6 the controllers are proportional in effect (erratum 12, docs/paper.md)."
            )?;
        }
        o
    };
    unmet(out, &rows)
}

/// The JSON of `tune` (docs/json.md).
#[derive(Serialize)]
struct TuneJson<'a> {
    target: TargetSummary,
    mode: &'static str,
    results: &'a [TuningRow],
}

/// Exit 1 (after printing the output) when a design misses its target.
fn unmet(out: String, rows: &[TuningRow]) -> anyhow::Result<String> {
    let unmet: Vec<String> = rows
        .iter()
        .filter(|r| !r.met)
        .map(|r| {
            format!(
                "D={} L={}: {}",
                r.dims.bore_mm,
                r.dims.stroke_mm,
                r.reason()
            )
        })
        .collect();
    if unmet.is_empty() {
        return Ok(out);
    }
    Err(Unmet {
        output: out,
        summary: format!(
            "{} of {} designs: {}",
            unmet.len(),
            rows.len(),
            unmet.join("; ")
        ),
    }
    .into())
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

fn opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.4}"))
}

fn header(
    o: &mut String,
    t: Target,
    l: Loop,
    v: Variant,
    paper: bool,
    u_max: f64,
    amplitude: f64,
) -> std::fmt::Result {
    writeln!(
        o,
        "{} ({} loop, variant {}): target settling {} s (window {}–{} s, {}% band), overshoot ≤ {}%, PM ≥ {}°, GM ≥ {} dB",
        if paper {
            "The paper's controllers on our model"
        } else {
            "Tuned controllers"
        },
        l.name(),
        v.name(),
        super::fmt::num(t.settling_time),
        window_low(0.9 * t.settling_time),
        super::fmt::num(t.settling_time),
        super::fmt::rounded(t.band * 100.0),
        super::fmt::rounded(t.overshoot),
        super::fmt::rounded(t.phase_margin),
        super::fmt::rounded(t.gain_margin_db)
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
        Loop::Force(_) => "N",
    };
    writeln!(
        o,
        "(peak u: the valve voltage for a step of {amplitude} {unit}; the valve range is ±{u_max} V)"
    )
}

fn row_line(o: &mut String, r: &TuningRow, u_max: f64) -> std::fmt::Result {
    let sat = match r.peak_control {
        Some(p) if p > u_max => format!(" (exceeds ±{u_max} V)"),
        _ => String::new(),
    };
    let result = match r.paper {
        Some(p) => match (p.settling_time, r.step_info.settling_time) {
            (Some(s), Some(ours)) => format!(
                "paper ({}): ≈{s} s; ours {:.2} s ({})",
                p.source,
                ours,
                super::fmt::pct_diff(ours, s)
            ),
            (Some(s), None) => format!("paper ({}): ≈{s} s; ours does not settle", p.source),
            (None, _) => format!("paper ({}): no time reported", p.source),
        },
        None => r.reason(),
    };
    let verdict = if r.met { "met" } else { "NOT MET" };
    writeln!(
        o,
        "{:>5} {:>4} {:>5}  {:<44} {:>9} {:>9} {:>8.2} {:>8.2} {:>10}  {:<7}  {}{}",
        r.dims.bore_mm,
        r.dims.rod_mm,
        r.dims.stroke_mm,
        pid_text(r.controller()),
        opt(r.step_info.settling_time),
        opt(r.step_info.overshoot),
        r.margins.phase_margin,
        r.margins.gain_margin_db,
        r.peak_control.map_or("—".into(), sci),
        verdict,
        result,
        sat
    )
}

fn figure(
    rows: &[TuningRow],
    plants: &[CylinderPlant],
    v: Variant,
    l: Loop,
    t: Target,
) -> anyhow::Result<Figure> {
    let mut bores: Vec<f64> = Vec::new();
    for r in rows {
        if !bores.contains(&r.dims.bore_mm) {
            bores.push(r.dims.bore_mm);
        }
    }
    let opts = pumpgrind::sim::StepOptions {
        band: t.band,
        t_final: Some(2.0 * t.settling_time),
        samples: Some(4001),
        ..Default::default()
    };
    let mut panels: Vec<Panel> = Vec::new();
    for &d in &bores {
        let mut series = Vec::new();
        for r in rows.iter().filter(|r| r.dims.bore_mm == d) {
            let Some(p) = plants
                .iter()
                .find(|p| p.is(r.dims.bore_mm, r.dims.stroke_mm))
            else {
                continue;
            };
            let resp = closed_step(p, l, Some(r.controller()), &opts)?;
            series.push(Series {
                label: format!("L = {} mm, {}", r.dims.stroke_mm, pid_text(r.controller())),
                x: resp.trajectory.times(),
                y: resp.trajectory.y()[0].clone(),
                dashed: r.paper.is_some_and(|p| p.settling_time.is_some()),
            });
        }
        panels.push(Panel {
            title: format!("D = {d} mm"),
            x_label: "time t (s)".into(),
            y_label: match l {
                Loop::Position => "displacement y (m per m of reference)".into(),
                Loop::Force(_) => "force F (N per N of setpoint)".into(),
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

/// The window's lower end: three decimals as always from 0.1 s up; below, in [`super::fmt::num`]'s
/// form (a target of 1e-6 s has the window 9e-7–1e-6 s, not "0.000–0.000001 s").
fn window_low(x: f64) -> String {
    if (0.1..1e6).contains(&x) {
        format!("{x:.3}")
    } else {
        super::fmt::rounded(x)
    }
}

#[cfg(test)]
mod probe_tests {
    /// `tune --target-settle 1e-6s` printed "window 0.000–0.000001 s".
    #[test]
    fn window_low_is_readable_below_a_tenth_of_a_second() {
        assert_eq!(super::window_low(1.8), "1.800");
        assert_eq!(super::window_low(0.9e-6), "9e-7");
        // `--target-settle 1e9s` printed "window 900000000.000–1e9 s".
        assert_eq!(super::window_low(0.9 * 1e9), "9e8");
        assert_eq!(super::window_low(0.9 * 0.5), "0.450");
    }
}
