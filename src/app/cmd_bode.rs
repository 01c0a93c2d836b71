//! `pumpgrind bode`: the frequency response and margins of an open loop, as a table, JSON
//! and a Bode plot with the crossovers marked.

use std::fmt::Write as _;

use pumpgrind::freq::{self, Margins};
use pumpgrind::stability::Verdict;
use pumpgrind::study::CylinderPlant;
use pumpgrind::study::frequency::{FrequencyResponse, frequency_response, loop_response};
use serde::Serialize;

use super::cli::BodeArgs;
use super::fmt::sci;
use super::{
    InputError, cylinder, loop_kind, operating, output, parse_pid, polyarg, render, variant,
};
use ctrlkit::plot::{BodeOptions, Figure, bode_figure};

pub fn run(a: &BodeArgs) -> anyhow::Result<String> {
    if !(2..=100_000).contains(&a.points) {
        return Err(InputError(format!("--points = {}: must be in [2, 100000]", a.points)).into());
    }
    let plot_out = output::OutputTarget::plot_flag(a.plot.as_deref())?;
    let (set, params) = super::load_params(a.common.params.as_deref(), &a.model.valve)?;
    let controller = a.pid.as_deref().map(parse_pid).transpose()?;
    let (fr, label) = if let (Some(n), Some(d)) = (&a.num, &a.den) {
        // Without a controller the loop closed is G itself: its 1 + G must not vanish.
        let g = if controller.is_none() {
            polyarg::open_loop(n, d)?
        } else {
            polyarg::transfer_function(n, d)?
        };
        let label = format!("L(s) = {g}");
        let l = match &controller {
            Some(pid) => pid.tf()?.series(&g).map_err(|_| {
                InputError(format!(
                    "--pid {} with --num/--den: the loop C(s)·L(s) leaves the f64 range (a coefficient of the product overflows): give smaller gains or scale --num",
                    a.pid.as_deref().unwrap_or_default()
                ))
            })?,
            None => g,
        };
        (frequency_response(&l, a.points, None)?, label)
    } else {
        let Some(c) = cylinder(&a.cyl, &set)? else {
            return Err(InputError(
                "give a cylinder with --bore MM --stroke MM, or an open loop with --num/--den"
                    .into(),
            )
            .into());
        };
        let v = variant(a.model.variant);
        let l = loop_kind(a.loop_, &a.model);
        let op = operating(&a.model.operating)?;
        let plant = CylinderPlant::build_at(&set, &params, c, v, op, "--load")?;
        let label = format!(
            "{} loop, {}, variant {}",
            l.name(),
            super::fmt::cylinder(&c),
            v.name()
        );
        (
            loop_response(&plant, l, controller.as_ref(), a.points, None)?,
            label,
        )
    };
    let label = match controller {
        Some(pid) => format!("{label}, {}", super::fmt::pid(&pid)),
        None => label,
    };
    if let Some(t) = &plot_out {
        t.write(&super::plot::render(&figure(&label, &fr), t.format())?)?;
    }
    if a.common.json {
        return render::json(&BodeJson { label, fr: &fr });
    }
    text(&label, &fr)
}

/// The JSON of `bode` (docs/json.md).
#[derive(Serialize)]
struct BodeJson<'a> {
    label: String,
    #[serde(flatten)]
    fr: &'a FrequencyResponse,
}

fn text(label: &str, fr: &FrequencyResponse) -> anyhow::Result<String> {
    let mut o = String::new();
    writeln!(o, "Open loop: {label}")?;
    writeln!(o, "  L(s) = {}", fr.open_loop)?;
    write_margins(&mut o, &fr.raw_margins)?;
    writeln!(
        o,
        "  closed loop (unity feedback): {}{}",
        fr.closed_loop,
        if fr.closed_loop == Verdict::Stable.name() {
            ""
        } else {
            " — the margins above do not describe a stable loop"
        }
    )?;
    let points = &fr.frequency;
    if points.is_empty() {
        // L ≡ 0 (a zero controller): no magnitude in dB, no phase.
        writeln!(o, "  no frequency response to tabulate: L(s) ≡ 0")?;
        return Ok(o);
    }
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

fn write_margins(o: &mut String, m: &Margins) -> std::fmt::Result {
    let f = |x: f64| {
        // A margin below 1e-3 keeps its digits (1.1459e-98°, not 0.0000°).
        if x != 0.0 && x.abs() < 1e-3 {
            return sci(x);
        }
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

/// The Bode plot of the response: the library's figure of these points, the crossovers of
/// the raw margins marked.
fn figure(label: &str, fr: &FrequencyResponse) -> Figure {
    let points: Vec<freq::Point> = fr
        .frequency
        .iter()
        .map(|p| freq::Point {
            w: p.w,
            magnitude_db: p.magnitude_db,
            phase_deg: p.phase_deg,
        })
        .collect();
    let opts = BodeOptions {
        title: format!("Bode plot: {label}"),
        name: "L".into(),
        ..BodeOptions::default()
    };
    bode_figure(&points, Some(&fr.raw_margins), &opts)
}
