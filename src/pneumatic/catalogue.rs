//! A catalogue of proportional valves described as datasheets describe them (a nominal flow,
//! ISO 6358's b and m), and the search for the smallest one that moves a cylinder fast
//! enough ([`smallest_for_speed`]).
//!
//! The catalogue is JSON (`data/valves.json` is the default; the app reads the file and
//! passes its text to [`parse`], nothing here touches a file):
//!
//! ```json
//! { "about": "…", "valves": [ { "name": "G-100", "nominal_flow_l_min": 100,
//!   "critical_pressure_ratio": 0.35, "subsonic_index": 0.5 }, … ] }
//! ```

use serde::Deserialize;

use super::Cylinder;
use super::iso6358::{IsoShape, anr_density, conductance_from_nominal_flow};
use super::params::{Accepted, ParamKey, Params};
use super::valve::{FlowLaw, Orifice};
use crate::error::{CatalogueField, Error, Param, Result};

/// The default catalogue (generic sizes, not a vendor's data), compiled in.
pub const DEFAULT_CATALOGUE: &str = include_str!("../../data/valves.json");

/// The default catalogue ([`DEFAULT_CATALOGUE`]) parsed: the valves every caller without a
/// catalogue of its own chooses from (`size`, the report, the tests). Its text is compiled
/// in and checked by the tests, so the error is only that of [`parse`] on a broken build.
pub fn default() -> Result<Vec<CatalogueValve>> {
    parse(DEFAULT_CATALOGUE)
}

/// Accepted nominal flow of a catalogue valve, l/min ANR.
pub const NOMINAL_FLOW_RANGE: (f64, f64) = (1e-3, 1e7);

/// The sonic conductance C (m³/(s·Pa) ANR) of a valve of nominal flow `q` (l/min ANR, 6 → 5
/// bar gauge) and ISO 6358 shape `shape`, checked as every nominal flow is (`valve
/// --nominal-flow`, a catalogue entry): `q` in [`NOMINAL_FLOW_RANGE`], and the C it gives in
/// the accepted range of `sonic_conductance_m3_per_s_pa` (C ∝ q for a shape, so a flow inside
/// its own range may still give a C outside C's: refused with the flows that fit, rounded
/// inwards to 4 digits). A refusal names `param`, the flow and the accepted range.
pub fn checked_conductance(q: f64, shape: IsoShape, param: Param) -> Result<f64> {
    let n = crate::error::number;
    let range = Accepted::Closed(NOMINAL_FLOW_RANGE.0, NOMINAL_FLOW_RANGE.1);
    if !range.check(q) {
        return Err(Error::invalid(
            param,
            n(q),
            format!("out of range: {}", range.describe_in("l/min ANR")),
        ));
    }
    let c = conductance_from_nominal_flow(q, shape);
    if let Accepted::Closed(c_lo, c_hi) = ParamKey::SonicConductance.spec().accepted
        && !(c_lo..=c_hi).contains(&c)
    {
        let round4 = |x: f64| format!("{x:.3e}").parse().unwrap_or(x);
        let lo = round4((q * c_lo / c).max(NOMINAL_FLOW_RANGE.0) * (1.0 + 1e-3));
        let hi = round4((q * c_hi / c).min(NOMINAL_FLOW_RANGE.1) * (1.0 - 1e-3));
        return Err(Error::invalid(
            param,
            n(q),
            format!(
                "gives C = {} m³/(s·Pa) ANR, outside C's range [{}, {}]; with b = {}, m = {} accepted: [{}, {}] l/min ANR",
                n(round4(c)),
                n(c_lo),
                n(c_hi),
                n(round4(shape.b)),
                n(round4(shape.m)),
                n(lo),
                n(hi)
            ),
        ));
    }
    Ok(c)
}

/// One valve of a catalogue.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CatalogueValve {
    /// Its name in the catalogue.
    pub name: String,
    /// Nominal flow, l/min ANR from 6 to 5 bar gauge.
    #[serde(serialize_with = "crate::num::f64")]
    pub nominal_flow_l_min: f64,
    /// ISO 6358 critical pressure ratio b.
    #[serde(serialize_with = "crate::num::f64")]
    pub critical_pressure_ratio: f64,
    /// ISO 6358 subsonic index m.
    #[serde(serialize_with = "crate::num::f64")]
    pub subsonic_index: f64,
    /// Sonic conductance C from the nominal flow, b and m, m³/(s·Pa) ANR.
    #[serde(serialize_with = "crate::num::f64")]
    pub sonic_conductance_m3_per_s_pa: f64,
}

impl CatalogueValve {
    /// Its ISO 6358 shape (b, m).
    pub fn shape(&self) -> IsoShape {
        IsoShape {
            b: self.critical_pressure_ratio,
            m: self.subsonic_index,
        }
    }

    /// Its metering edge fully open (u = u_max of `params`) under ISO 6358, at the gas and
    /// temperature of `params`.
    pub fn orifice(&self, params: &Params) -> Orifice {
        let temp = (super::iso6358::ANR_TEMPERATURE / params.t0()).sqrt();
        Orifice {
            coefficient: self.sonic_conductance_m3_per_s_pa
                * anr_density(params.gas_constant())
                * temp
                / params.voltage_limit(),
            law: FlowLaw::Iso6358(self.shape()),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    #[allow(dead_code)]
    about: Option<String>,
    valves: Vec<Entry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    name: String,
    nominal_flow_l_min: f64,
    critical_pressure_ratio: f64,
    subsonic_index: f64,
}

/// Parse a catalogue from its JSON text (a leading UTF-8 byte-order mark is skipped, as in a
/// parameter file), each entry checked (a non-empty name without control characters and
/// unlike every other entry's, the nominal flow by [`checked_conductance`] for its own b and
/// m, b in (0, 1), m in (0, 10]) and its C derived; the entries are returned by ascending
/// nominal flow. A malformed text is refused as `not a valve catalogue`, an entry naming its
/// index (in the file's order) and field.
pub fn parse(text: &str) -> Result<Vec<CatalogueValve>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let file: File = serde_json::from_str(text).map_err(|e| {
        Error::invalid(
            Param::Catalogue,
            "not a valve catalogue",
            format!("{e} (expected {{\"valves\": [{{\"name\", \"nominal_flow_l_min\", \"critical_pressure_ratio\", \"subsonic_index\"}}]}})"),
        )
    })?;
    if file.valves.is_empty() {
        return Err(Error::invalid(
            Param::Catalogue,
            "no valves",
            "list at least one valve",
        ));
    }
    let mut out: Vec<CatalogueValve> = Vec::with_capacity(file.valves.len());
    for (i, e) in file.valves.into_iter().enumerate() {
        let v = entry(i, e)?;
        // The table and the CSV show only the name: two alike could not be told apart.
        if let Some(j) = out.iter().position(|o| o.name.trim() == v.name.trim()) {
            return Err(Error::invalid(
                Param::CatalogueEntry(i, CatalogueField::Name),
                format!("{:?}", v.name),
                format!("the name of valves[{j}] too: give each valve its own name"),
            ));
        }
        out.push(v);
    }
    out.sort_by(|a, b| a.nominal_flow_l_min.total_cmp(&b.nominal_flow_l_min));
    Ok(out)
}

/// A character that would break a line of the text table: a control character (newline,
/// tab, …) or a Unicode line or paragraph separator.
fn breaks_a_line(c: char) -> bool {
    c.is_control() || matches!(c, '\u{2028}' | '\u{2029}')
}

/// One entry, checked.
fn entry(i: usize, e: Entry) -> Result<CatalogueValve> {
    let check = |field, x: f64, a: Accepted| {
        if a.check(x) {
            Ok(())
        } else {
            Err(Error::invalid(
                Param::CatalogueEntry(i, field),
                crate::error::number(x),
                format!("out of range: {}", a.describe()),
            ))
        }
    };
    let name = |accepted: &str| {
        Err(Error::invalid(
            Param::CatalogueEntry(i, CatalogueField::Name),
            format!("{:?}", e.name),
            accepted,
        ))
    };
    if e.name.trim().is_empty() {
        return name("give the valve a name");
    }
    if e.name.chars().any(breaks_a_line) {
        return name(
            "must not contain a control character (newline, tab, …): it would break the table",
        );
    }
    check(
        CatalogueField::CriticalRatio,
        e.critical_pressure_ratio,
        Accepted::Open(0.0, 1.0),
    )?;
    check(
        CatalogueField::SubsonicIndex,
        e.subsonic_index,
        Accepted::LeftOpen(0.0, 10.0),
    )?;
    let shape = IsoShape {
        b: e.critical_pressure_ratio,
        m: e.subsonic_index,
    };
    let c = checked_conductance(
        e.nominal_flow_l_min,
        shape,
        Param::CatalogueEntry(i, CatalogueField::NominalFlow),
    )?;
    Ok(CatalogueValve {
        sonic_conductance_m3_per_s_pa: c,
        name: e.name,
        nominal_flow_l_min: e.nominal_flow_l_min,
        critical_pressure_ratio: e.critical_pressure_ratio,
        subsonic_index: e.subsonic_index,
    })
}

/// The steady piston speed (m/s, extending) that `valve`, fully open, gives `cylinder` with
/// the chambers held at `p1` and `p2` (Pa absolute), supply Ps and exhaust Pa of `params`.
///
/// At constant chamber pressure the nonlinear plant's pressure equation (docs/model.md),
/// dP/dt = (k·R·T0/V)·q − (n·P/V)·dV/dt = 0, gives dV/dt = (k/n)·q·R·T0/P: chamber 1 grows
/// at v·A1 from the supply edge's flow q_1 = q_m(Ps → p1), chamber 2 shrinks at v·A2 into
/// the exhaust edge's q_2 = q_m(p2 → Pa), so each edge allows v_i = (k/n)·q_i·R·T0/(p_i·A_i)
/// (k/n = 1 by default) and the piston goes at the smaller. Zero or negative when an edge
/// has no pressure drop the right way (p1 ≥ Ps or p2 ≤ Pa); never NaN for finite positive
/// pressures.
pub fn steady_speed(
    valve: &CatalogueValve,
    params: &Params,
    cylinder: &Cylinder,
    p1: f64,
    p2: f64,
) -> f64 {
    let o = valve.orifice(params);
    let u = params.voltage_limit();
    let q1 = o.mass_flow(u, params.ps(), p1);
    let q2 = o.mass_flow(u, p2, params.pa());
    let scale = params.k() / params.polytropic_index() * params.gas_constant() * params.t0();
    let v1 = scale * q1 / (p1 * cylinder.a1());
    let v2 = scale * q2 / (p2 * cylinder.a2());
    v1.min(v2)
}

/// The smallest valve of `catalogue` (by nominal flow) whose [`steady_speed`] at the chamber
/// pressures `p1`, `p2` (Pa absolute) reaches `speed_m_s`, with the speed it reaches (m/s);
/// `None` when none does (or an argument is NaN).
pub fn smallest_for_speed<'a>(
    catalogue: &'a [CatalogueValve],
    params: &Params,
    cylinder: &Cylinder,
    p1: f64,
    p2: f64,
    speed_m_s: f64,
) -> Option<(&'a CatalogueValve, f64)> {
    catalogue
        .iter()
        .map(|v| (v, steady_speed(v, params, cylinder, p1, p2)))
        .filter(|&(_, s)| s >= speed_m_s)
        .min_by(|a, b| a.0.nominal_flow_l_min.total_cmp(&b.0.nominal_flow_l_min))
}

#[cfg(test)]
mod tests;
