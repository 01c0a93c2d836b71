//! `pumpgrind linearize`: Φ, flow regimes, K1..K4 and the balance-point flows (Eq. 12–18).

use std::fmt::Write as _;

use serde_json::json;

use pumpgrind::pneumatic::valve::linearize;

use super::cli::LinearizeArgs;
use super::fmt::{num, sci};
use super::{json, params_file};

pub fn run(a: &LinearizeArgs) -> anyhow::Result<String> {
    let (_, p) = params_file::load(a.common.params.as_deref())?;
    let l = linearize(&p);
    if a.common.json {
        return json::to_string(&json!({
            "critical_ratio": json::num(l.critical_ratio),
            "balance": {
                "supply_pressure_mpa": json::num(p.ps / 1e6),
                "rodless_pressure_mpa": json::num(p.p10 / 1e6),
                "rod_pressure_mpa": json::num(p.p20 / 1e6),
                "atmospheric_pressure_mpa": json::num(p.pa / 1e6),
            },
            "supply_edge": {
                "ratio": json::num(l.ratio_supply),
                "phi": json::num(l.phi_supply),
                "regime": l.regime_supply.name(),
                "k1": json::num(l.k1),
                "k2": json::num(l.k2),
                "flow_at_voltage_limit_kg_s": json::num(l.q1_at_limit),
            },
            "exhaust_edge": {
                "ratio": json::num(l.ratio_exhaust),
                "phi": json::num(l.phi_exhaust),
                "regime": l.regime_exhaust.name(),
                "k3": json::num(l.k3),
                "k4": json::num(l.k4),
                "flow_at_voltage_limit_kg_s": json::num(l.q2_at_limit),
            },
            "voltage_limit_v": json::num(p.voltage_limit),
        }));
    }
    let mut o = String::new();
    writeln!(o, "Valve linearisation at the balance point (Eq. 12–18)")?;
    writeln!(
        o,
        "  balance: Ps = {} MPa, P10 = {} MPa{}, P20 = {} MPa{}, Pa = {} MPa",
        num(p.ps / 1e6),
        num(p.p10 / 1e6),
        if p.p10_derived { " (Ps − Δp)" } else { "" },
        num(p.p20 / 1e6),
        if p.p20_derived { " (Pa + Δp)" } else { "" },
        num(p.pa / 1e6)
    )?;
    writeln!(
        o,
        "  critical ratio b = (2/(k+1))^(k/(k−1)) = {:.6}   (k = {})",
        l.critical_ratio,
        num(p.k)
    )?;
    writeln!(o, "  supply edge, Ps → chamber 1 (q_m1, Eq. 15):")?;
    writeln!(
        o,
        "    P10/Ps = {:.6}   Φ = {:.6}   {}",
        l.ratio_supply,
        l.phi_supply,
        l.regime_supply.name()
    )?;
    writeln!(
        o,
        "    K1 = μ·π·d_v·K_u·Ps·√(2/(R·T0))·Φ(P10/Ps) = {} kg/(s·V)",
        sci(l.k1)
    )?;
    writeln!(
        o,
        "    K2 = −∂q_m1/∂p1 at u = 0 = {} kg/(s·Pa)   (erratum 8)",
        sci(l.k2)
    )?;
    writeln!(
        o,
        "    q_m1 at u = {} V: {} kg/s",
        num(p.voltage_limit),
        sci(l.q1_at_limit)
    )?;
    writeln!(o, "  exhaust edge, chamber 2 → atmosphere (q_m2, Eq. 15):")?;
    writeln!(
        o,
        "    Pa/P20 = {:.6}   Φ = {:.6}   {}",
        l.ratio_exhaust,
        l.phi_exhaust,
        l.regime_exhaust.name()
    )?;
    writeln!(
        o,
        "    K3 = μ·π·d_v·K_u·P20·√(2/(R·T0))·Φ(Pa/P20) = {} kg/(s·V)",
        sci(l.k3)
    )?;
    writeln!(
        o,
        "    K4 = ∂q_m2/∂p2 at u = 0 = {} kg/(s·Pa)   (erratum 8)",
        sci(l.k4)
    )?;
    writeln!(
        o,
        "    q_m2 at u = {} V: {} kg/s",
        num(p.voltage_limit),
        sci(l.q2_at_limit)
    )?;
    writeln!(
        o,
        "  At u = 0 both flows are zero: the balance point is the valve's null."
    )?;
    Ok(o)
}
