//! `pumpgrind disturb`: the force loop under a pulse-train disturbance (Fig. 19, Table 4),
//! without PID, with PID, and with PID but no disturbance, beside the paper's numbers.

use std::fmt::Write as _;

use pumpgrind::disturbance::{Outcome, Scenario};
use pumpgrind::num::Num;
use pumpgrind::sim::ss::DisturbanceAt;
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::fig19::{Fig19Case, fig19};
use serde::Serialize;

use super::cli::{AtArg, DisturbArgs};
use super::fmt::{mm, pid as pid_text};
use super::plot::{Figure, Panel, Series};
use super::{
    InputError, contact, cylinder_mm, operating, output, parse_pid, render, units, variant,
};
use pumpgrind::pneumatic::loops::Contact;

/// The scenario of the flags (Fig. 19's by default), checked.
fn scenario(a: &DisturbArgs) -> anyhow::Result<Scenario> {
    let dur = |flag: &str, v: &str| units::duration(flag, v).map_err(InputError);
    let scenario = Scenario {
        reference: a.reference,
        amplitude: a.amplitude,
        period: dur("--period", &a.period)?,
        width: units::fraction_in("--width", &a.width, "(0, 100) %, i.e. (0, 1)")
            .map_err(InputError)?,
        delay: units::start_time("--delay", &a.delay).map_err(InputError)?,
        t_final: match &a.t_final {
            Some(t) => dur("--t-final", t)?,
            None => DEFAULT_T_FINAL,
        },
        at: match a.at {
            AtArg::Input => DisturbanceAt::Input,
            AtArg::Output => DisturbanceAt::Output,
        },
        ..Scenario::default()
    };
    t_final_in_range(&scenario, a.t_final.as_deref(), &a.delay)?;
    scenario.validate()?;
    scenario.validate_pulses()?;
    Ok(scenario)
}

/// `--t-final` within (`--delay`, the longest horizon the grid holds]: named as the user's
/// flag with both ends (the domain's checks name `delay` and the grid's sample step).
fn t_final_in_range(s: &Scenario, t_final: Option<&str>, delay: &str) -> Result<(), InputError> {
    let longest = T_FINAL_MAX;
    if s.t_final.is_finite() && s.t_final > s.delay && s.t_final <= longest {
        return Ok(());
    }
    // The default horizon, when the user did not give one, is named as such.
    let (who, value) = match t_final {
        Some(t) => ("--t-final", t.trim().to_string()),
        None => (
            "the default --t-final",
            format!("{} s", super::fmt::num(DEFAULT_T_FINAL)),
        ),
    };
    Err(InputError(format!(
        "{who} = {value}: must be in (--delay = {}, {} s] (end after the first pulse starts; at most {} grid samples of {} s)",
        delay.trim(),
        super::fmt::num(longest),
        super::fmt::num(longest / s.step),
        super::fmt::num(s.step)
    )))
}

/// The horizon when `--t-final` is not given, s (Fig. 19's).
const DEFAULT_T_FINAL: f64 = 200.0;

/// The longest `--t-final`, s: 1e7 samples of the 1 ms grid, inside the simulator's 2e7 (a
/// longer horizon was refused as "parameter `samples`" or "the sample step", not as this flag).
const T_FINAL_MAX: f64 = 1e4;

pub fn run(a: &DisturbArgs) -> anyhow::Result<String> {
    let scenario = scenario(a)?;
    let plot_out = output::OutputTarget::plot_flag(a.plot.as_deref())?;
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.model.valve)?;
    let c = cylinder_mm(Some(a.bore), Some(a.stroke), a.rod, &set)?
        .ok_or_else(|| InputError("give --bore and --stroke".into()))?;
    let v = variant(a.model.variant);
    let op = operating(&a.model.operating)?;
    let plant = CylinderPlant::build_at(&set, &params, c, v, op, "--load")?;
    let pid = a.pid.as_deref().map(parse_pid).transpose()?;
    let study = fig19(&plant, contact(a.model.contact), pid.as_ref(), &scenario)?;
    let g = study.pid;
    let pid_label = pid_text(&pumpgrind::control::Pid {
        kp: g.kp,
        ki: g.ki,
        kd: g.kd,
        tf: g.tf,
    });
    let cases: Vec<(String, &Fig19Case)> = study
        .cases
        .iter()
        .map(|k| {
            let what = match k.controller {
                None => "without PID (unit-gain loop)".to_string(),
                Some(_) => format!("with PID ({pid_label})"),
            };
            let dist = if k.disturbed { "with" } else { "without" };
            (format!("{what}, {dist} disturbance"), k)
        })
        .collect();
    let k = contact(a.model.contact);
    let through = match k {
        Contact::None => String::new(),
        Contact::SpringDamper => " through the contact".to_string(),
    };
    let label = format!(
        "force loop{through}, D = {} mm, d = {} mm, L = {} mm, variant {}; pulses {} every {} s, width {} %, from {} s, at the plant {}",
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
        .filter(|(_, k)| !k.outcome.stable)
        .map(|(l, _)| l.as_str())
        .collect();
    if a.common.json {
        let out = render::json(&DisturbJson {
            scenario: &label,
            cases: cases.iter().map(|(l, k)| CaseJson::of(l, k)).collect(),
        })?;
        return unstable_error(out, &unstable);
    }
    let o = text(&label, &scenario, &cases, k)?;
    unstable_error(o, &unstable)
}

/// The text of `disturb`: each case's metrics beside the paper's.
fn text(
    label: &str,
    scenario: &Scenario,
    cases: &[(String, &Fig19Case)],
    k: Contact,
) -> anyhow::Result<String> {
    let mut o = String::new();
    writeln!(o, "Disturbance rejection (Fig. 19): {label}")?;
    writeln!(
        o,
        "  average error = mean |r − y|/|r| from the undisturbed settling time to {} s; recovery: back inside the {}% band for the rest of the period",
        scenario.t_final,
        scenario.band * 100.0
    )?;
    let paper_applies = cases
        .iter()
        .any(|(_, k)| k.paper_average_error_pct.is_some());
    for (l, k) in cases {
        let out = &k.outcome;
        writeln!(o, "  {l}")?;
        if !out.stable {
            writeln!(
                o,
                "    UNSTABLE closed loop: no steady state, so no average, peak or recovery figures"
            )?;
            continue;
        }
        let paper = k
            .paper_average_error_pct
            .map_or(String::new(), |p| format!("   (paper: {p} %)"));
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
                .enumerate()
                .map(|(i, r)| match r {
                    None => "never left the band".into(),
                    Some(x) if unrecovered(scenario, i, *x) => {
                        format!("not back in the band before the next pulse (> {x:.3} s)")
                    }
                    Some(x) => format!("{x:.3} s"),
                })
                .collect();
            writeln!(o, "    recovery after each pulse: {}", r.join(", "))?;
        }
    }
    if paper_applies && k == Contact::SpringDamper {
        writeln!(
            o,
            "  Note: the paper's 5.95 % → 0.785 % come from its Simulink model; here the loop runs through the contact spring-damper and the force sensor K_s (docs/model.md, Contact), and the paper's PID, designed for 1 V/N feedback, is referred to the sensor (gains divided by K_s), so only the trend is comparable."
        )?;
    } else if paper_applies {
        writeln!(
            o,
            "  Note: the paper's 5.95 % → 0.785 % come from its Simulink model, whose force loop shows impact and oscillation (Fig. 9–10); our linear F/U = b0/(V1·V2·s) (erratum 9) rejects the pulses differently, so only the trend is comparable."
        )?;
    }
    Ok(o)
}

/// The JSON of `disturb` (docs/json.md).
#[derive(Serialize)]
struct DisturbJson<'a> {
    scenario: &'a str,
    cases: Vec<CaseJson<'a>>,
}

/// One case; the error metrics are `null` for an unstable loop (no steady state).
#[derive(Serialize)]
struct CaseJson<'a> {
    label: &'a str,
    stable: bool,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    average_error_pct: Option<f64>,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    peak_error_pct: Option<f64>,
    recovery_times: Vec<Option<Num>>,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    averaged_from: f64,
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    paper_average_error_pct: Option<f64>,
}

impl<'a> CaseJson<'a> {
    fn of(label: &'a str, k: &Fig19Case) -> Self {
        let o = &k.outcome;
        let num = |x: f64| (o.stable && x.is_finite()).then_some(x);
        CaseJson {
            label,
            stable: o.stable,
            average_error_pct: num(o.average_error_pct),
            peak_error_pct: num(o.peak_error_pct),
            recovery_times: o.recovery_times.iter().map(|r| r.map(Num)).collect(),
            averaged_from: o.settle_from,
            paper_average_error_pct: k.paper_average_error_pct,
        }
    }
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

fn figure(label: &str, cases: &[(String, &Fig19Case)]) -> Figure {
    let decimate = |o: &Outcome| super::plot::decimate(&o.t, &o.y, 8000);
    let series: Vec<Series> = cases
        .iter()
        .map(|(l, k)| {
            let (x, y) = decimate(&k.outcome);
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

/// `true` when pulse `i`'s recovery time `x` is its whole period (up to the horizon): the
/// error was still outside the band at the period's last sample, so the loop did not recover
/// before the next pulse (a bare "19.999 s" read as a recovery).
fn unrecovered(s: &Scenario, i: usize, x: f64) -> bool {
    let start = s.delay + i as f64 * s.period;
    let len = s.period.min(s.t_final - start);
    x >= len - 1.5 * s.step
}
