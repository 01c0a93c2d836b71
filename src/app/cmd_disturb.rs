//! `pumpgrind disturb`: the force loop under a pulse-train disturbance (Fig. 19, Table 4),
//! without PID, with PID, and with PID but no disturbance, beside the paper's numbers.

use std::fmt::Write as _;

use pumpgrind::Plant;
use pumpgrind::disturbance::{Outcome, Scenario, simulate_scenario};
use pumpgrind::sim::ss::DisturbanceAt;
use serde_json::{Value, json};

use super::cli::{AtArg, DisturbArgs};
use super::fmt::{mm, pid as pid_text};
use super::{InputError, cylinder_mm, json, output, params_file, parse_pid, units, variant};
use ctrlkit::plot::{Figure, Panel, Series};

/// The paper's average steady-state errors (Fig. 19), %.
const PAPER: [f64; 3] = pumpgrind::paper::FIG19_AVERAGE_ERROR;

pub fn run(a: &DisturbArgs) -> anyhow::Result<String> {
    let dur = |flag: &str, v: &str| units::duration(flag, v).map_err(InputError);
    let scenario = Scenario {
        reference: a.reference,
        amplitude: a.amplitude,
        period: dur("--period", &a.period)?,
        width: units::fraction("--width", &a.width).map_err(InputError)?,
        delay: {
            let t = a.delay.trim();
            if t == "0" || t == "0s" {
                0.0
            } else {
                dur("--delay", t)?
            }
        },
        t_final: dur("--t-final", &a.t_final)?,
        at: match a.at {
            AtArg::Input => DisturbanceAt::Input,
            AtArg::Output => DisturbanceAt::Output,
        },
        ..Scenario::default()
    };
    scenario.validate()?;
    scenario.validate_pulses()?;
    let plot_out = a
        .plot
        .as_deref()
        .map(|p| output::OutputTarget::plot("--plot", p))
        .transpose()?;
    let (set, params) = params_file::load(a.common.params.as_deref())?;
    let c = cylinder_mm(Some(a.bore), Some(a.stroke), a.rod, &set)?
        .ok_or_else(|| InputError("give --bore and --stroke".into()))?;
    let v = variant(a.model.variant);
    let plant = Plant::build(&params, c, v)?;
    let g = plant.force.tf.clone();
    let pid = a
        .pid
        .as_deref()
        .map(parse_pid)
        .transpose()?
        .unwrap_or_else(|| pumpgrind::paper::force_pid(a.bore, a.stroke));
    let cases: Vec<(String, Outcome)> = vec![
        (
            "without PID (unit-gain loop), with disturbance".into(),
            simulate_scenario(&g, None, &scenario, true)?,
        ),
        (
            format!("with PID ({}), with disturbance", pid_text(&pid)),
            simulate_scenario(&g, Some(&pid), &scenario, true)?,
        ),
        (
            format!("with PID ({}), without disturbance", pid_text(&pid)),
            simulate_scenario(&g, Some(&pid), &scenario, false)?,
        ),
    ];
    let label = format!(
        "force loop, D = {} mm, d = {} mm, L = {} mm, variant {}; pulses {} every {} s, width {} %, from {} s, at the plant {}",
        mm(c.bore()),
        mm(c.rod()),
        mm(c.stroke()),
        v.name(),
        scenario.amplitude,
        scenario.period,
        scenario.width * 100.0,
        scenario.delay,
        match scenario.at {
            DisturbanceAt::Input => "input",
            DisturbanceAt::Output => "output",
        }
    );
    if let Some(t) = &plot_out {
        t.write(&super::plot::render(&figure(&label, &cases), t.format())?)?;
    }
    let unstable: Vec<&str> = cases
        .iter()
        .filter(|(_, o)| !o.stable)
        .map(|(l, _)| l.as_str())
        .collect();
    let paper_applies = a.pid.is_none()
        && scenario
            == Scenario {
                t_final: scenario.t_final,
                ..Scenario::default()
            };
    if a.common.json {
        let list: Vec<Value> = cases
            .iter()
            .zip(PAPER)
            .map(|((l, o), p)| {
                let num = |x: f64| if o.stable && x.is_finite() { json::num(x) } else { Value::Null };
                json!({
                    "label": l,
                    "stable": o.stable,
                    "average_error_pct": num(o.average_error_pct),
                    "peak_error_pct": num(o.peak_error_pct),
                    "recovery_times": o.recovery_times.iter().map(|r| r.map_or(Value::Null, json::num)).collect::<Vec<_>>(),
                    "averaged_from": json::num(o.settle_from),
                    "paper_average_error_pct": if paper_applies { json::num(p) } else { Value::Null },
                })
            })
            .collect();
        let out = json::to_string(&json!({"scenario": label, "cases": list}))?;
        return unstable_error(out, &unstable);
    }
    let mut o = String::new();
    writeln!(o, "Disturbance rejection (Fig. 19): {label}")?;
    writeln!(
        o,
        "  average error = mean |r − y|/|r| from the undisturbed settling time to {} s; recovery: back inside the {}% band for the rest of the period",
        scenario.t_final,
        scenario.band * 100.0
    )?;
    for ((l, out), p) in cases.iter().zip(PAPER) {
        writeln!(o, "  {l}")?;
        if !out.stable {
            writeln!(
                o,
                "    UNSTABLE closed loop: no steady state, so no average, peak or recovery figures"
            )?;
            continue;
        }
        let paper = if paper_applies {
            format!("   (paper: {p} %)")
        } else {
            String::new()
        };
        writeln!(
            o,
            "    average error {:.4} % (from t = {:.4} s){paper}",
            out.average_error_pct, out.settle_from
        )?;
        writeln!(o, "    peak error {:.3} %", out.peak_error_pct)?;
        if !out.recovery_times.is_empty() {
            let r: Vec<String> = out
                .recovery_times
                .iter()
                .map(|r| r.map_or("never left the band".into(), |x| format!("{x:.3} s")))
                .collect();
            writeln!(o, "    recovery after each pulse: {}", r.join(", "))?;
        }
    }
    if paper_applies {
        writeln!(
            o,
            "  Note: the paper's 5.95 % → 0.785 % come from its Simulink model, whose force loop shows impact and oscillation (Fig. 9–10); our linear F/U = b0/(V1·V2·s) (erratum 9) rejects the pulses differently, so only the trend is comparable."
        )?;
    }
    unstable_error(o, &unstable)
}

/// Exit 1 (after printing the output) when a loop of the scenario is unstable.
fn unstable_error(out: String, unstable: &[&str]) -> anyhow::Result<String> {
    if unstable.is_empty() {
        return Ok(out);
    }
    Err(super::Unmet {
        output: out,
        summary: format!("unstable closed loop: {}", unstable.join("; ")),
    }
    .into())
}

fn figure(label: &str, cases: &[(String, Outcome)]) -> Figure {
    let decimate = |o: &Outcome| super::plot::decimate(&o.t, &o.y, 8000);
    let series: Vec<Series> = cases
        .iter()
        .map(|(l, o)| {
            let (x, y) = decimate(o);
            Series {
                label: l.clone(),
                x,
                y,
                dashed: false,
            }
        })
        .collect();
    Figure {
        title: "Disturbance rejection of the force loop (Fig. 19)".into(),
        panels: vec![Panel {
            title: label.into(),
            x_label: "time t (s)".into(),
            y_label: "force F (N)".into(),
            series,
            hlines: Vec::new(),
            vlines: Vec::new(),
            log_x: false,
            x_range: None,
            y_range: None,
        }],
        columns: 1,
        panel_width: 1400,
        panel_height: 520,
    }
}
