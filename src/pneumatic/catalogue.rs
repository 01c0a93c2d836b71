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
use super::params::{Accepted, Params};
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

/// Parse a catalogue from its JSON text, each entry checked (nominal flow in
/// [`NOMINAL_FLOW_RANGE`], b in (0, 1), m in (0, 10], a non-empty name) and its C derived;
/// the entries are returned by ascending nominal flow. A malformed text or an entry out of
/// range is refused naming it.
pub fn parse(text: &str) -> Result<Vec<CatalogueValve>> {
    let file: File = serde_json::from_str(text).map_err(|e| {
        Error::invalid(
            Param::Catalogue,
            "not a catalogue",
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
    let mut out = Vec::with_capacity(file.valves.len());
    for (i, e) in file.valves.into_iter().enumerate() {
        out.push(entry(i, e)?);
    }
    out.sort_by(|a, b| a.nominal_flow_l_min.total_cmp(&b.nominal_flow_l_min));
    Ok(out)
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
    if e.name.trim().is_empty() {
        return Err(Error::invalid(
            Param::CatalogueEntry(i, CatalogueField::Name),
            "\"\"",
            "give the valve a name",
        ));
    }
    let (lo, hi) = NOMINAL_FLOW_RANGE;
    check(
        CatalogueField::NominalFlow,
        e.nominal_flow_l_min,
        Accepted::Closed(lo, hi),
    )?;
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
    Ok(CatalogueValve {
        sonic_conductance_m3_per_s_pa: conductance_from_nominal_flow(e.nominal_flow_l_min, shape),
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
