//! `pumpgrind bode`: the frequency response and margins of an open loop, as a table, JSON
//! and a Bode plot with the crossovers marked.

use std::fmt::Write as _;

use pumpgrind::Plant;
use pumpgrind::freq::{self, Margins};
use pumpgrind::pneumatic::loops::Loop;
use serde_json::{Value, json};

use super::cli::BodeArgs;
use super::fmt::sci;
use super::plot::{Figure, HLine, Panel, Series, VLine};
use super::{
    InputError, cylinder, json, loop_kind, output, params_file, parse_pid, polyarg, variant,
};

pub fn run(a: &BodeArgs) -> anyhow::Result<String> {
    if !(2..=100_000).contains(&a.points) {
        return Err(InputError(format!("--points = {}: must be in [2, 100000]", a.points)).into());
    }
    let plot_out = a
        .plot
        .as_deref()
        .map(|p| output::OutputTarget::plot("--plot", p))
        .transpose()?;
    let (set, params) = params_file::load(a.common.params.as_deref())?;
    let controller = a.pid.as_deref().map(parse_pid).transpose()?;
    let (plant_tf, label) = if let (Some(n), Some(d)) = (&a.num, &a.den) {
        let g = polyarg::transfer_function(n, d)?;
        let label = format!("L(s) = {g}");
        (g, label)
    } else {
        let Some(c) = cylinder(&a.cyl, &set)? else {
            return Err(InputError(
                "give a cylinder with --bore MM --stroke MM, or an open loop with --num/--den"
                    .into(),
            )
            .into());
        };
        let v = variant(a.model.variant);
        let l = loop_kind(a.loop_);
        let plant = Plant::build(&params, c, v)?;
        let g = match l {
            Loop::Position => plant.position.tf.clone(),
            Loop::Force => plant.force.tf.clone(),
        };
        let label = format!(
            "{} loop, {}, variant {}",
            l.name(),
            super::fmt::cylinder(&c),
            v.name()
        );
        (g, label)
    };
    let (open_loop, label) = match controller {
        Some(pid) => (
            pid.tf()?.series(&plant_tf),
            format!("{label}, {}", super::fmt::pid(&pid)),
        ),
        None => (plant_tf, label),
    };
    let m = freq::margins(&open_loop)?;
    // Margins describe a loop that is stable when closed; say when it is not.
    let closed = pumpgrind::stability::analyze(&pumpgrind::stability::characteristic(
        &open_loop,
        &pumpgrind::Tf::one(),
    ))?;
    let (w0, w1) = freq::default_range(&open_loop, &m)?;
    let points = freq::bode(&open_loop, w0, w1, a.points)?;
    if let Some(t) = &plot_out {
        t.write(&super::plot::render(
            &figure(&label, &points, &m),
            t.format(),
        )?)?;
    }
    if a.common.json {
        let freq: Vec<Value> = points
            .iter()
            .map(|p| {
                json!({"w": json::num(p.w), "magnitude_db": json::num(p.magnitude_db), "phase_deg": json::num(p.phase_deg)})
            })
            .collect();
        return json::to_string(&json!({
            "label": label,
            "num": json::poly(open_loop.num()),
            "den": json::poly(open_loop.den()),
            "margins": margins_json(&m),
            "closed_loop": closed.verdict.name(),
            "frequency": freq,
        }));
    }
    let mut o = String::new();
    writeln!(o, "Open loop: {label}")?;
    writeln!(o, "  L(s) = {open_loop}")?;
    write_margins(&mut o, &m)?;
    writeln!(
        o,
        "  closed loop (unity feedback): {}{}",
        closed.verdict.name(),
        if closed.verdict == pumpgrind::stability::Verdict::Stable {
            ""
        } else {
            " — the margins above do not describe a stable loop"
        }
    )?;
    writeln!(
        o,
        "  {:>12} {:>12} {:>12}",
        "ω (rad/s)", "|L| (dB)", "∠L (deg)"
    )?;
    let stride = (points.len() / 24).max(1);
    for p in points.iter().step_by(stride) {
        writeln!(
            o,
            "  {:>12} {:>12.3} {:>12.3}",
            sci(p.w),
            p.magnitude_db,
            p.phase_deg
        )?;
    }
    Ok(o)
}

/// The margins as JSON (shared with `tune`).
pub fn margins_json(m: &Margins) -> Value {
    let opt = |x: Option<f64>| x.map_or(Value::Null, json::num);
    json!({
        "gain_margin_db": json::num(m.gain_margin_db),
        "phase_crossover": opt(m.phase_crossover),
        "phase_margin": json::num(m.phase_margin),
        "gain_crossover": opt(m.gain_crossover),
        "delay_margin": json::num(m.delay_margin),
    })
}

fn write_margins(o: &mut String, m: &Margins) -> std::fmt::Result {
    let f = |x: f64| {
        // No "-0.0000": a margin that rounds to zero is zero.
        let t = format!("{x:.4}");
        if t.trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            t.trim_start_matches('-').to_string()
        } else {
            t
        }
    };
    match m.phase_crossover {
        Some(w) => writeln!(
            o,
            "  gain margin  {} dB at the phase crossover ω = {} rad/s",
            f(m.gain_margin_db),
            sci(w)
        )?,
        None => writeln!(
            o,
            "  gain margin  none: the phase never crosses −180° (JSON: \"inf\")"
        )?,
    }
    match m.gain_crossover {
        Some(w) => writeln!(
            o,
            "  phase margin {}° at the gain crossover ω = {} rad/s",
            f(m.phase_margin),
            sci(w)
        )?,
        None => writeln!(
            o,
            "  phase margin none: |L| never crosses 1 (JSON: \"inf\")"
        )?,
    }
    if m.delay_margin.is_finite() {
        writeln!(o, "  delay margin {} s", f(m.delay_margin))
    } else {
        writeln!(o, "  delay margin none: no gain crossover (JSON: \"inf\")")
    }
}

fn figure(label: &str, points: &[freq::Point], m: &Margins) -> Figure {
    let w: Vec<f64> = points.iter().map(|p| p.w).collect();
    let marks = |unit_label: bool| -> Vec<VLine> {
        let mut v = Vec::new();
        if let Some(x) = m.gain_crossover {
            v.push(VLine {
                x,
                label: unit_label
                    .then(|| format!("ω_gc = {x:.4} rad/s, PM = {:.1}°", m.phase_margin)),
            });
        }
        if let Some(x) = m.phase_crossover {
            v.push(VLine {
                x,
                label: unit_label
                    .then(|| format!("ω_pc = {x:.4} rad/s, GM = {:.2} dB", m.gain_margin_db)),
            });
        }
        v
    };
    let panel =
        |title: &str, y_label: &str, y: Vec<f64>, line: f64, line_label: &str, labels: bool| {
            Panel {
                title: title.into(),
                x_label: "frequency ω (rad/s)".into(),
                y_label: y_label.into(),
                series: vec![Series {
                    label: "L(jω)".into(),
                    x: w.clone(),
                    y,
                    dashed: false,
                }],
                hlines: vec![HLine {
                    y: line,
                    label: Some(line_label.into()),
                }],
                vlines: marks(labels),
                log_x: true,
                x_range: None,
                y_range: None,
            }
        };
    Figure {
        title: format!("Bode plot: {label}"),
        panels: vec![
            panel(
                "magnitude",
                "|L(jω)| (dB)",
                points.iter().map(|p| p.magnitude_db).collect(),
                0.0,
                "0 dB",
                true,
            ),
            panel(
                "phase",
                "∠L(jω) (deg)",
                points.iter().map(|p| p.phase_deg).collect(),
                -180.0,
                "−180°",
                false,
            ),
        ],
        columns: 1,
        panel_width: 1100,
        panel_height: 380,
    }
}
