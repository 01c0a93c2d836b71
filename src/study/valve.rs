//! The configured valve under both flow laws (issue 12, item 3): the flow curve q_m(P_d/P_u)
//! at full opening from the supply, the regimes of each law, and the linearised gains K1..K4
//! at the operating point under each.

use serde::Serialize;

use crate::error::{Error, Result};
use crate::pneumatic::iso6358::nominal_flow_from_conductance;
use crate::pneumatic::params::Params;
use crate::pneumatic::valve::{Linearization, Orifice, Regime, ValveModel, linearize};

/// The accepted number of curve points.
pub const POINTS_RANGE: (usize, usize) = (2, 100_001);

/// One point of the flow curve: upstream Ps, downstream r·Ps, full opening u = u_max.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Pressure ratio r = P_d/P_u.
    #[serde(serialize_with = "crate::num::f64")]
    pub ratio: f64,
    /// Mass flow under Sanville's law (Eq. 12–16), kg/s.
    #[serde(serialize_with = "crate::num::f64")]
    pub sanville_kg_s: f64,
    /// Mass flow under ISO 6358, kg/s.
    #[serde(serialize_with = "crate::num::f64")]
    pub iso6358_kg_s: f64,
    /// The regime under Sanville's law.
    pub sanville_regime: Regime,
    /// The regime under ISO 6358.
    pub iso6358_regime: Regime,
    /// ISO 6358 over Sanville, minus 1 (0 where Sanville's flow is 0, at r = 1).
    #[serde(serialize_with = "crate::num::f64")]
    pub relative_difference: f64,
}

/// One law's description of the valve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Law {
    /// Its name (`sanville`, `iso6358`).
    pub model: ValveModel,
    /// Critical pressure ratio: from k (Sanville), b (ISO 6358).
    #[serde(serialize_with = "crate::num::f64")]
    pub critical_ratio: f64,
    /// Where the laminar region starts (ISO 6358), `null` under Sanville's law.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub laminar_start: Option<f64>,
    /// The choked flow at full opening from Ps, kg/s.
    #[serde(serialize_with = "crate::num::f64")]
    pub choked_flow_kg_s: f64,
    /// The linearised gains at the operating point (Eq. 18 under this law).
    pub gains: Gains,
}

/// K1..K4 and the regimes of the two edges at the operating point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Gains {
    /// K1, kg/(s·V).
    #[serde(serialize_with = "crate::num::f64")]
    pub k1: f64,
    /// K2, kg/(s·Pa).
    #[serde(serialize_with = "crate::num::f64")]
    pub k2: f64,
    /// K3, kg/(s·V).
    #[serde(serialize_with = "crate::num::f64")]
    pub k3: f64,
    /// K4, kg/(s·Pa).
    #[serde(serialize_with = "crate::num::f64")]
    pub k4: f64,
    /// The law's shape at P10/Ps (Φ or ψ).
    #[serde(serialize_with = "crate::num::f64")]
    pub shape_supply: f64,
    /// The law's shape at Pa/P20.
    #[serde(serialize_with = "crate::num::f64")]
    pub shape_exhaust: f64,
    /// Regime of the supply edge.
    pub regime_supply: Regime,
    /// Regime of the exhaust edge.
    pub regime_exhaust: Regime,
}

impl Gains {
    fn of(l: &Linearization) -> Gains {
        Gains {
            k1: l.k1,
            k2: l.k2,
            k3: l.k3,
            k4: l.k4,
            shape_supply: l.phi_supply,
            shape_exhaust: l.phi_exhaust,
            regime_supply: l.regime_supply,
            regime_exhaust: l.regime_exhaust,
        }
    }
}

/// The valve study's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValveStudy {
    /// The law the plant-building commands would use (`--valve-model`).
    pub configured: ValveModel,
    /// Upstream pressure of the curve (Ps), MPa absolute.
    #[serde(serialize_with = "crate::num::f64")]
    pub upstream_mpa: f64,
    /// Full opening u_max, V.
    #[serde(serialize_with = "crate::num::f64")]
    pub voltage_limit_v: f64,
    /// The Sanville edge's effective area μ·π·d_v·K_u·u_max, m².
    #[serde(serialize_with = "crate::num::f64")]
    pub sanville_area_m2: f64,
    /// ISO 6358 sonic conductance C at full opening, m³/(s·Pa) ANR.
    #[serde(serialize_with = "crate::num::f64")]
    pub sonic_conductance_m3_per_s_pa: f64,
    /// `true` when C is the Sanville valve's equivalent (not given).
    pub conductance_derived: bool,
    /// ISO 6358 subsonic index m.
    #[serde(serialize_with = "crate::num::f64")]
    pub subsonic_index: f64,
    /// The datasheet nominal flow of C, b, m (6 → 5 bar gauge), l/min ANR.
    #[serde(serialize_with = "crate::num::f64")]
    pub nominal_flow_l_min: f64,
    /// The rodless-chamber pressure P10 the gains are taken at, MPa absolute.
    #[serde(serialize_with = "crate::num::f64")]
    pub rodless_pressure_mpa: f64,
    /// The rod-chamber pressure P20 the gains are taken at, MPa absolute.
    #[serde(serialize_with = "crate::num::f64")]
    pub rod_pressure_mpa: f64,
    /// Sanville's law.
    pub sanville: Law,
    /// ISO 6358.
    pub iso6358: Law,
    /// The largest |relative difference| of the curve outside ISO 6358's laminar region (where
    /// its line and Eq. 12's √(1 − r) part ways by construction).
    #[serde(serialize_with = "crate::num::f64")]
    pub largest_relative_difference: f64,
    /// Where it is.
    #[serde(serialize_with = "crate::num::f64")]
    pub largest_difference_at_ratio: f64,
    /// The curve, r from 0 to 1 in equal steps.
    pub curve: Vec<CurvePoint>,
}

fn law(p: &Params, model: ValveModel) -> Law {
    let q = p.with_valve_model(model);
    let o = Orifice::of(&q);
    let l = linearize(&q);
    Law {
        model,
        critical_ratio: o.law.critical_ratio(),
        laminar_start: o.law.laminar_start(),
        choked_flow_kg_s: o.mass_flow(p.voltage_limit(), p.ps(), 0.0),
        gains: Gains::of(&l),
    }
}

/// Refuse a number of curve points outside [`POINTS_RANGE`].
pub fn check_points(points: usize) -> Result<()> {
    let (lo, hi) = POINTS_RANGE;
    if (lo..=hi).contains(&points) {
        return Ok(());
    }
    Err(Error::from(ctrlkit::Error::invalid(
        crate::error::CoreParam::Points,
        points,
        format!("must be in [{lo}, {hi}] (curve points)"),
    )))
}

/// The configured valve of `params` (at its operating point) under both laws, the curve on
/// `points` equal steps of r in [0, 1] ([`POINTS_RANGE`]).
pub fn valve_study(params: &Params, points: usize) -> Result<ValveStudy> {
    check_points(points)?;
    let (sv, iso) = (Orifice::sanville(params), Orifice::iso6358(params));
    let (u, ps) = (params.voltage_limit(), params.ps());
    let mut curve = Vec::with_capacity(points);
    let (mut worst, mut at) = (0.0_f64, 0.0);
    for i in 0..points {
        let r = i as f64 / (points - 1) as f64;
        let (a, b) = (sv.mass_flow(u, ps, r * ps), iso.mass_flow(u, ps, r * ps));
        let d = if a > 0.0 { b / a - 1.0 } else { 0.0 };
        if d.abs() > worst && iso.law.regime(r) != Regime::Laminar {
            (worst, at) = (d.abs(), r);
        }
        curve.push(CurvePoint {
            ratio: r,
            sanville_kg_s: a,
            iso6358_kg_s: b,
            sanville_regime: sv.law.regime(r),
            iso6358_regime: iso.law.regime(r),
            relative_difference: d,
        });
    }
    Ok(ValveStudy {
        configured: params.valve_model(),
        upstream_mpa: ps / 1e6,
        voltage_limit_v: u,
        sanville_area_m2: params.sanville_area(),
        sonic_conductance_m3_per_s_pa: params.sonic_conductance(),
        conductance_derived: params.conductance_derived(),
        subsonic_index: params.subsonic_index(),
        nominal_flow_l_min: nominal_flow_from_conductance(
            params.sonic_conductance(),
            params.iso_shape(),
        ),
        rodless_pressure_mpa: params.p10() / 1e6,
        rod_pressure_mpa: params.p20() / 1e6,
        sanville: law(params, ValveModel::Sanville),
        iso6358: law(params, ValveModel::Iso6358),
        largest_relative_difference: worst,
        largest_difference_at_ratio: at,
        curve,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_of_the_default_valve() {
        let p = Params::defaults().unwrap();
        let s = valve_study(&p, 1001).unwrap();
        assert_eq!(s.curve.len(), 1001);
        // Choked below b = 0.528: equal to 1e-9 (the equivalent conductance).
        for c in s.curve.iter().filter(|c| c.ratio <= 0.528) {
            assert!(c.relative_difference.abs() < 1e-9, "{c:?}");
            assert_eq!(c.iso6358_regime, Regime::Choked);
        }
        // Choked flow by hand: A·Ps·√(2/(R·T0))·Φ* = 2.26044e-4·0.7e6·4.87476e-3·0.484178
        // = 0.373465 kg/s, under both laws.
        assert!((s.sanville.choked_flow_kg_s / 0.373_465 - 1.0).abs() < 1e-5);
        assert!((s.iso6358.choked_flow_kg_s / s.sanville.choked_flow_kg_s - 1.0).abs() < 1e-9);
        // On this grid the largest difference is at r = 0.999 (0.303 %, the laminar start);
        // above it both laws follow their laminar lines, in the same ratio (at r = 1 both 0).
        assert!(s.largest_relative_difference > 0.003);
        assert_eq!(s.curve[1000].relative_difference, 0.0);
        assert_eq!(s.iso6358.laminar_start, Some(0.999));
        assert_eq!(s.sanville.laminar_start, Some(0.999));
        // The gains of each law are linearize's.
        assert_eq!(s.sanville.gains.k1, linearize(&p).k1);
        assert!((s.iso6358.gains.k1 / 0.025_600_08 - 1.0).abs() < 1e-5);
        // The default conductance's nominal flow: 4.49029e-7·0.7e6·ψ(6/7)·60000 with
        // ψ(0.857143) = √(1 − (0.328861/0.471718)²) = 0.716920: 13520.6 l/min.
        assert!(
            (s.nominal_flow_l_min / 13_520.55 - 1.0).abs() < 1e-5,
            "{}",
            s.nominal_flow_l_min
        );
        assert!(valve_study(&p, 1).is_err());
    }
}
