//! `pumpgrind size`: which cylinder for a grinding force (issue 12, item 1): the sizing
//! study (`study::sizing`) over the cylinder set or one cylinder, as a table with the
//! recommendation and why each other cylinder fails, as JSON, or as CSV.

use std::fmt::Write as _;

use pumpgrind::grinding::{Conditions, RATIO_RANGE, setpoint};
use pumpgrind::pneumatic;
use pumpgrind::pneumatic::catalogue::CatalogueValve;
use pumpgrind::study::sizing::{
    self, CylinderSizing, Sizing, Spec, figure, load_factor, mm_per_s, size,
};
use pumpgrind::tune::Target;

use super::cli::SizeArgs;
use super::fmt::{newtons, num};
use super::output::OutputTarget;
use super::{InputError, Unmet, cylinder, params_file, render, size_table, units, variant};

/// Where the required force came from.
enum Source {
    /// `--force`.
    Given,
    /// Eq. 1 from the grinding conditions: the conditions, F_t, the ratio and whether the
    /// ratio was given (else the top of the paper's range).
    Eq1(Conditions, f64, f64, bool),
}

/// The required force: `--force`, or Eq. 1's F_n = ratio·F_t (the ratio 3 of the top of the
/// paper's range when `--ratio` is not given: the largest force).
fn required_force(a: &SizeArgs) -> anyhow::Result<(f64, Source)> {
    if let Some(t) = &a.force {
        // A refused force names the range, whatever the parser objected to.
        let f = units::force("--force", t).map_err(|_| {
            InputError(format!(
                "--force = {t:?}: must be a finite force > 0 N (write e.g. 373N or 0.4kN)"
            ))
        })?;
        return Ok((f, Source::Given));
    }
    let (Some(depth_mm), Some(feed_m_min), Some(speed_m_min)) =
        (a.depth_mm, a.feed_m_min, a.speed_m_min)
    else {
        return Err(InputError(
            "give the required force with --force (e.g. 373N), or the grinding conditions of Eq. 1 with --depth-mm, --feed-m-min and --speed-m-min (and --ratio)".into(),
        )
        .into());
    };
    let c = Conditions {
        depth_mm,
        feed_m_min,
        speed_m_min,
    };
    let s = setpoint(&c, Some(a.ratio.unwrap_or(RATIO_RANGE.1)))?;
    Ok((
        s.normal_n.0,
        Source::Eq1(c, s.tangential_n, s.ratio.0, a.ratio.is_some()),
    ))
}

/// The validated inputs: the spec, where the force came from, the cylinders.
fn inputs(
    a: &SizeArgs,
    set: &pumpgrind::ParamSet,
) -> anyhow::Result<(Spec, Source, Vec<pumpgrind::Cylinder>)> {
    let (force_n, source) = required_force(a)?;
    let settle = units::duration("--target-settle", &a.target_settle).map_err(InputError)?;
    let refuse = || {
        InputError(format!(
            "--load-factor = {}: must be in (0, 1] (0.5 for a dynamic load, 0.7 for a static one; e.g. 0.5 or 50%)",
            a.load_factor.trim()
        ))
    };
    let load_factor = units::fraction("--load-factor", &a.load_factor).map_err(|_| refuse())?;
    // Checked here, so the value is echoed as typed (100.0001% read 1.0000010000000001).
    if !(load_factor > 0.0 && load_factor <= 1.0) {
        return Err(refuse().into());
    }
    let spec = Spec {
        force_n,
        load_factor,
        cycles_per_min: a.cycles_per_min,
        variant: variant(a.variant),
        target: Target {
            settling_time: settle,
            ..Target::default()
        },
        speed_m_s: a.speed_mm_s.map(|v| v / 1e3),
    };
    let cylinders = match cylinder(&a.cyl, set)? {
        Some(c) => vec![c],
        None => pneumatic::table2(set)?,
    };
    sizing::check(&set.resolve()?, &cylinders, &spec)?;
    Ok((spec, source, cylinders))
}

/// The checks of [`run`] without the tuner (for the input property tests).
#[cfg(test)]
pub(super) fn check(a: &SizeArgs, set: &pumpgrind::ParamSet) -> anyhow::Result<()> {
    inputs(a, set).map(|_| ())
}

pub fn run(a: &SizeArgs) -> anyhow::Result<String> {
    let csv_out = a
        .csv
        .as_deref()
        .map(|p| OutputTarget::parse("--csv", p))
        .transpose()?;
    let (set, params) = params_file::load(a.common.params.as_deref())?;
    let (spec, source, cylinders) = inputs(a, &set)?;
    let valves = catalogue(a.catalogue.as_deref())?;
    let s = size(&set, &params, &cylinders, &spec, &valves)?;
    if let Some(t) = &csv_out {
        let csv = render::csv(size_table::HEADER, size_table::rows(&s))?;
        t.write(csv.as_bytes())?;
    }
    let out = if a.common.json {
        render::json(&s)?
    } else {
        text(&s, &source)?
    };
    if s.recommended.is_some() {
        return Ok(out);
    }
    Err(Unmet {
        output: out,
        summary: s.unmet().unwrap_or_default(),
    }
    .into())
}

/// The valve catalogue: `--catalogue FILE`, or the built-in generic one. A file that cannot be
/// read or parsed is refused naming it.
fn catalogue(path: Option<&std::path::Path>) -> anyhow::Result<Vec<CatalogueValve>> {
    let Some(path) = path else {
        return Ok(pumpgrind::pneumatic::catalogue::default()?);
    };
    let shown = path.display();
    let text = super::input::read_text(path)
        .map_err(|e| InputError(format!("--catalogue {shown}: {e}")))?;
    pumpgrind::pneumatic::catalogue::parse(&text).map_err(|e| {
        InputError(format!(
            "--catalogue {shown}: {}",
            catalogue_error(&e, &text)
        ))
        .into()
    })
}

/// A refused catalogue in the file's words: "not a valve catalogue: …", or the entry by its
/// index and name, then its key: "valves[1] (\"tiny\"): nominal_flow_l_min = 0.001: …".
fn catalogue_error(e: &pumpgrind::Error, text: &str) -> String {
    use pumpgrind::error::{CatalogueField, InputError as Refused};
    let pumpgrind::Error::Input(Refused::Invalid {
        param,
        value,
        accepted,
    }) = e
    else {
        return e.to_string();
    };
    match param {
        pumpgrind::Param::Catalogue => format!("{value}: {accepted}"),
        pumpgrind::Param::CatalogueEntry(i, field) => {
            let key = param.to_string();
            let key = key.split_once("].").map_or(key.as_str(), |(_, k)| k);
            // The name is the value of a refused name; else the entry's, from the text.
            let name = (*field != CatalogueField::Name)
                .then(|| entry_name(text, *i))
                .flatten()
                .map_or(String::new(), |n| format!(" ({n:?})"));
            format!("valves[{i}]{name}: {key} = {value}: {accepted}")
        }
        _ => e.to_string(),
    }
}

/// The name of entry `i` of a catalogue's text, if it has one.
fn entry_name(text: &str, i: usize) -> Option<String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    v["valves"][i]["name"].as_str().map(String::from)
}

/// The text: what was sized for, the table, the recommendation and every other reason.
fn text(s: &Sizing, source: &Source) -> anyhow::Result<String> {
    let mut o = String::new();
    write!(
        o,
        "Cylinder sizing for F = {} N",
        newtons(s.required_force_n)
    )?;
    match source {
        Source::Given => writeln!(o, " (--force)")?,
        Source::Eq1(c, ft, ratio, given) => writeln!(
            o,
            " (Eq. 1: f_r = {} mm, f_av = {} m/min, v_w = {} m/min, F_t = {} N, F_n = {}·F_t{})",
            num(c.depth_mm),
            num(c.feed_m_min),
            num(c.speed_m_min),
            newtons(*ft),
            num(*ratio),
            if *given {
                ""
            } else {
                ", the top of the paper's ratio range: give --ratio"
            }
        )?,
    }
    writeln!(
        o,
        "Supply Ps = {} MPa (absolute); load factor limit {}; force loop through the contact (variant {}), PI tuned to settle in {} s; air per double stroke and at {} double strokes/min, in normal litres (ANR: 20 °C, 100 kPa), dead volume included",
        num(s.supply_pressure_mpa),
        num(s.load_factor_limit),
        s.variant,
        num(s.settling_target_s),
        num(s.cycles_per_min)
    )?;
    writeln!(
        o,
        "{:>5} {:>4} {:>5} {:>9} {:>6} {:>8} {:>8} {:>8} {:>7} {:>7} {:>7} {:>9} {:>9} {:>13}  verdict",
        "D mm",
        "d mm",
        "L mm",
        "F_th (N)",
        "η",
        "P1 (MPa)",
        "P2 (MPa)",
        "t_s (s)",
        "OS (%)",
        "GM (dB)",
        "PM (°)",
        "NL/cycle",
        "NL/min",
        "valve"
    )?;
    for r in &s.cylinders {
        row_line(&mut o, r)?;
    }
    recommendation(&mut o, s)?;
    writeln!(o, "Why not the others:")?;
    for r in s.cylinders.iter().filter(|r| !is_recommended(s, r)) {
        let why: Vec<String> = r.reasons.iter().map(ToString::to_string).collect();
        writeln!(
            o,
            "  D = {} mm, L = {} mm: {}",
            r.dims.bore_mm,
            r.dims.stroke_mm,
            why.join("; ")
        )?;
    }
    Ok(o)
}

/// The recommendation line (or that none passes).
fn recommendation(o: &mut String, s: &Sizing) -> std::fmt::Result {
    match &s.recommended {
        Some(r) => writeln!(
            o,
            "\nRecommended: D = {} mm, d = {} mm, L = {} mm: load factor {}, settles in {} s, {} NL per double stroke, {} NL/min, valve {}.",
            r.dims.bore_mm,
            r.dims.rod_mm,
            r.dims.stroke_mm,
            load_factor(r.load_factor),
            sig(r.settling_time_s, 3, 0.1),
            sig(r.air_nl_per_cycle, 4, 0.01),
            sig(r.air_nl_per_min, 3, 0.1),
            r.valve.as_ref().map_or("—".into(), |v| format!(
                "{} ({} l/min: {} mm/s at the operating pressures, {} mm/s required)",
                v.name,
                num(v.nominal_flow_l_min),
                mm_per_s(v.speed_mm_s),
                mm_per_s(v.required_speed_mm_s)
            ))
        ),
        None => writeln!(o, "\nNo cylinder passes."),
    }
}

fn is_recommended(s: &Sizing, r: &CylinderSizing) -> bool {
    s.recommended.as_ref().is_some_and(|b| b.dims == r.dims)
}

/// A number to `digits` decimals, `—` for none, `inf` for ∞ (the overshoot and the margins:
/// their last decimal is already below any meaning).
fn opt(x: Option<f64>, digits: usize) -> String {
    match x {
        None => "—".into(),
        Some(v) if v.is_infinite() => "inf".into(),
        Some(v) => format!("{v:.digits$}"),
    }
}

/// A figure that a fixed decimal could lose (a time, a pressure, an air volume):
/// `decimals` decimals from `plain_from` up, else five significant digits ([`figure`]), `—`
/// for none.
fn sig(x: Option<f64>, decimals: usize, plain_from: f64) -> String {
    x.map_or("—".into(), |v| figure(v, decimals, plain_from))
}

fn row_line(o: &mut String, r: &CylinderSizing) -> std::fmt::Result {
    writeln!(
        o,
        "{:>5} {:>4} {:>5} {:>9} {:>6} {:>8} {:>8} {:>8} {:>7} {:>7} {:>7} {:>9} {:>9} {:>13}  {}",
        r.dims.bore_mm,
        r.dims.rod_mm,
        r.dims.stroke_mm,
        newtons(r.theoretical_force_n),
        load_factor(r.load_factor),
        sig(r.p1_mpa, 4, 0.01),
        sig(r.p2_mpa, 4, 0.01),
        sig(r.settling_time_s, 4, 0.01),
        opt(r.overshoot_pct, 3),
        opt(r.gain_margin_db, 2),
        opt(r.phase_margin_deg, 2),
        sig(r.air_nl_per_cycle, 4, 0.01),
        sig(r.air_nl_per_min, 3, 0.1),
        r.valve.as_ref().map_or("—", |v| v.name.as_str()),
        if r.ok { "ok" } else { "fails" }
    )
}
