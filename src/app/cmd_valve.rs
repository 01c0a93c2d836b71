//! `pumpgrind valve`: the configured valve under Sanville's law and ISO 6358 — the flow
//! curve at full opening from the supply, the regimes, the gains at the operating point.

use std::fmt::Write as _;

use pumpgrind::pneumatic::catalogue::checked_conductance;
use pumpgrind::pneumatic::operating::OperatingPoint;
use pumpgrind::pneumatic::params::Origin;
use pumpgrind::study::valve::{Law, ValveStudy, valve_study};
use pumpgrind::{ParamKey, ParamSet, Params};

use super::cli::ValveCmdArgs;
use super::fmt::{num, sci};
use super::{InputError, cylinder, operating, output, plant_params, render, valve_figure};

/// Runs `pumpgrind valve`.
pub fn run(a: &ValveCmdArgs) -> anyhow::Result<String> {
    let (plot_out, csv_out) =
        output::OutputTarget::plot_and_csv(a.plot.as_deref(), a.csv.as_deref())?;
    let (mut set, _) = super::load_params(a.common.params.as_deref(), &a.valve)?;
    apply_flags(a, &mut set)?;
    let params = set.resolve()?;
    let op = operating(&a.operating)?;
    let c = cylinder(&a.cyl, &set)?;
    let params = match (&c, op) {
        (Some(c), _) => plant_params(&set, &params, c, op)?,
        (None, OperatingPoint::Balance) => params,
        (None, OperatingPoint::Load(_)) => {
            return Err(InputError(
                "--load sets the balance point of one cylinder: give it with --bore MM --stroke MM [--rod MM]"
                    .into(),
            )
            .into());
        }
    };
    let s = valve_study(&params, a.points)?;
    if let Some(t) = &plot_out {
        t.write(&super::plot::render(&valve_figure::figure(&s), t.format())?)?;
    }
    if let Some(t) = &csv_out {
        t.write(csv(&s)?.as_bytes())?;
    }
    if a.common.json {
        return render::json(&s);
    }
    text(&s, &params)
}

/// The checks of [`run`] without the study (for the input property tests).
#[cfg(test)]
pub(super) fn check(a: &ValveCmdArgs) -> anyhow::Result<()> {
    let mut set = ParamSet::defaults();
    apply_flags(a, &mut set)?;
    let params = set.resolve()?;
    let op = operating(&a.operating)?;
    if let Some(c) = cylinder(&a.cyl, &set)? {
        plant_params(&set, &params, &c, op)?;
    }
    pumpgrind::study::valve::check_points(a.points)?;
    Ok(())
}

/// `--conductance`, `--critical-ratio`, `--subsonic-index` and `--nominal-flow` into the set
/// (each refused by its flag with its range); the nominal flow gives C for the set's b, m.
fn apply_flags(a: &ValveCmdArgs, set: &mut ParamSet) -> anyhow::Result<()> {
    for (key, flag, v) in [
        (ParamKey::SonicConductance, "--conductance", a.conductance),
        (
            ParamKey::CriticalPressureRatio,
            "--critical-ratio",
            a.critical_ratio,
        ),
        (
            ParamKey::SubsonicIndex,
            "--subsonic-index",
            a.subsonic_index,
        ),
    ] {
        if let Some(v) = v {
            set.set(key.as_str(), Some(v), Origin::Override(flag.into()))?;
        }
    }
    if let Some(q) = a.nominal_flow {
        // The check every nominal flow gets (a catalogue entry's too), for the set's b and m.
        let c = checked_conductance(q, set.resolve()?.iso_shape(), pumpgrind::Param::NominalFlow)?;
        set.set(
            ParamKey::SonicConductance.as_str(),
            Some(c),
            Origin::Override("--nominal-flow".into()),
        )?;
    }
    Ok(())
}

fn law_line(o: &mut String, name: &str, l: &Law) -> anyhow::Result<()> {
    let g = &l.gains;
    writeln!(
        o,
        "  {name:<9} b = {}  laminar above {:<6}  choked q_m = {} kg/s  K1 = {} kg/(s·V) ({})  K3 = {} kg/(s·V) ({})  K2 = {}  K4 = {}",
        ratio_text(l.critical_ratio),
        l.laminar_start.map_or("-".to_string(), num),
        sci(l.choked_flow_kg_s),
        sci(g.k1),
        g.regime_supply.name(),
        sci(g.k3),
        g.regime_exhaust.name(),
        sci(g.k2),
        sci(g.k4)
    )?;
    Ok(())
}

fn text(s: &ValveStudy, p: &Params) -> anyhow::Result<String> {
    let mut o = String::new();
    writeln!(
        o,
        "Valve under both flow laws (configured: {})",
        s.configured.name()
    )?;
    writeln!(
        o,
        "  Sanville: μ·π·d_v·K_u·u_max = {} m² (Eq. 12–16);  ISO 6358: C = {} m³/(s·Pa) ANR{}, b = {}, m = {}, nominal flow {} l/min ANR (6 → 5 bar gauge)",
        sci(s.sanville_area_m2),
        sci(s.sonic_conductance_m3_per_s_pa),
        if s.conductance_derived {
            " (Sanville equivalent)"
        } else {
            ""
        },
        ratio_text(s.iso6358.critical_ratio),
        num(s.subsonic_index),
        flow_text(s.nominal_flow_l_min)
    )?;
    writeln!(
        o,
        "  gains at P10 = {} MPa, P20 = {} MPa (Eq. 18):",
        num(p.p10() / 1e6),
        num(p.p20() / 1e6)
    )?;
    law_line(&mut o, "sanville", &s.sanville)?;
    law_line(&mut o, "iso6358", &s.iso6358)?;
    writeln!(
        o,
        "  flow at full opening (u = {} V) from Ps = {} MPa; largest difference outside the laminar end {:.4} % at r = {}",
        num(s.voltage_limit_v),
        num(s.upstream_mpa),
        s.largest_relative_difference * 100.0,
        num(s.largest_difference_at_ratio)
    )?;
    writeln!(
        o,
        "    {:>8}  {:>12} {:<9}  {:>12} {:<9}  {:>9}",
        "P_d/P_u", "Sanville", "", "ISO 6358", "", "ISO/S − 1"
    )?;
    // At most about 21 rows of the curve in text; --csv and --json carry every point.
    let step = (s.curve.len() - 1).div_ceil(20).max(1);
    for (i, c) in s.curve.iter().enumerate() {
        if i % step != 0 && i + 1 != s.curve.len() {
            continue;
        }
        writeln!(
            o,
            "    {:>8.4}  {:>12} {:<9}  {:>12} {:<9}  {:>8.4}%",
            c.ratio,
            sci(c.sanville_kg_s),
            c.sanville_regime.name(),
            sci(c.iso6358_kg_s),
            c.iso6358_regime.name(),
            // Rounding (1e-16) reads as 0, not −0.0000 %.
            if c.relative_difference.abs() < 5e-9 {
                0.0
            } else {
                c.relative_difference * 100.0
            }
        )?;
    }
    Ok(o)
}

fn csv(s: &ValveStudy) -> anyhow::Result<String> {
    let rows = s.curve.iter().map(|c| {
        [
            format!("{:e}", c.ratio),
            format!("{:e}", c.sanville_kg_s),
            c.sanville_regime.name().to_string(),
            format!("{:e}", c.iso6358_kg_s),
            c.iso6358_regime.name().to_string(),
            format!("{:e}", c.relative_difference),
        ]
    });
    render::csv(
        [
            "ratio",
            "sanville_kg_s",
            "sanville_regime",
            "iso6358_kg_s",
            "iso6358_regime",
            "relative_difference",
        ],
        rows,
    )
}

/// A critical ratio: six decimals as always from 1e-3 up; below, in [`num`]'s form (b = 1e-9
/// printed "b = 0.000000").
fn ratio_text(b: f64) -> String {
    if b >= 1e-3 { format!("{b:.6}") } else { num(b) }
}

/// A nominal flow, l/min: to 0.1 l/min as always from 1 l/min up; below, to 4 significant
/// digits (a pinhole's flow printed "0 l/min").
fn flow_text(q: f64) -> String {
    if q >= 1.0 || q == 0.0 {
        num((q * 10.0).round() / 10.0)
    } else {
        num(format!("{q:.3e}").parse().unwrap_or(q))
    }
}

#[cfg(test)]
mod probe_tests {
    #[test]
    fn small_ratios_and_flows_are_not_printed_as_zero() {
        assert_eq!(super::ratio_text(0.528282), "0.528282");
        assert_eq!(super::ratio_text(1e-9), "1e-9");
        assert_eq!(super::flow_text(13520.63), "13520.6");
        assert_eq!(super::flow_text(2.5e-6), "2.5e-6");
    }
}
