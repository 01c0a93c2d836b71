//! `pumpgrind linearize`: Φ, flow regimes, K1..K4 and the balance-point flows (Eq. 12–18).

use std::fmt::Write as _;

use pumpgrind::Params;
use pumpgrind::pneumatic::valve::{
    Linearization, OneSided, Regime, SideGains, ValveModel, linearize, one_sided_gains,
};
use serde::Serialize;

use pumpgrind::pneumatic::operating::{OperatingPoint, held_force};

use super::cli::LinearizeArgs;
use super::fmt::{mm, num, sci};
use super::{InputError, cylinder, operating, plant_params, render};

/// Runs `pumpgrind linearize`: the valve linearisation at the balance point, as JSON or text.
pub fn run(a: &LinearizeArgs) -> anyhow::Result<String> {
    let (set, p) = super::load_params(a.common.params.as_deref(), &a.valve)?;
    let op = operating(&a.operating)?;
    let c = cylinder(&a.cyl, &set)?;
    if c.is_none() && op != OperatingPoint::Balance {
        return Err(InputError(
            "--load sets the balance point of one cylinder: give it with --bore MM --stroke MM [--rod MM]"
                .into(),
        )
        .into());
    }
    let p = match &c {
        Some(c) => plant_params(&set, &p, c, op)?,
        None => p,
    };
    let l = linearize(&p);
    let g = one_sided_gains(&p);
    let held = c.map(|c| Held {
        bore_mm: mm(c.bore()),
        rod_mm: mm(c.rod()),
        stroke_mm: mm(c.stroke()),
        held_force_n: held_force(&p, &c),
        load_n: match op {
            OperatingPoint::Balance => None,
            OperatingPoint::Load(f) => Some(f),
        },
    });
    if a.common.json {
        return render::json(&shown(&p, &l, &g, held));
    }
    let mut o = String::new();
    writeln!(o, "Valve linearisation at the balance point (Eq. 12–18)")?;
    if let Some(h) = &held {
        writeln!(
            o,
            "  cylinder D = {} mm, d = {} mm, L = {} mm: the balance holds a static load F_L = P10·A1 − P20·A2 − Pa·(A1 − A2) = {:.3} N{}",
            num(h.bore_mm),
            num(h.rod_mm),
            num(h.stroke_mm),
            h.held_force_n,
            if h.load_n.is_some() {
                " (Δp set by --load, equal drops)"
            } else {
                ""
            }
        )?;
    }
    writeln!(
        o,
        "  balance: Ps = {} MPa, P10 = {} MPa{}, P20 = {} MPa{}, Pa = {} MPa",
        num(p.ps() / 1e6),
        num(derived_mpa(p.p10(), p.p10_derived())),
        if p.p10_derived() { " (Ps − Δp)" } else { "" },
        num(derived_mpa(p.p20(), p.p20_derived())),
        if p.p20_derived() { " (Pa + Δp)" } else { "" },
        num(p.pa() / 1e6)
    )?;
    law_text(&mut o, &p, &l)?;
    supply_text(&mut o, &p, &l)?;
    exhaust_text(&mut o, &p, &l)?;
    writeln!(
        o,
        "  At u = 0 both flows are zero: the balance point is the valve's null."
    )?;
    one_sided_text(&mut o, &g)?;
    Ok(o)
}

/// The flow law's critical ratio (and, for ISO 6358, its conductance and laminar start).
fn law_text(o: &mut String, p: &Params, l: &Linearization) -> anyhow::Result<()> {
    match l.model {
        ValveModel::Sanville => writeln!(
            o,
            "  critical ratio b = (2/(k+1))^(k/(k−1)) = {:.6}   (k = {})",
            l.critical_ratio,
            num(p.k())
        )?,
        ValveModel::Iso6358 => writeln!(
            o,
            "  ISO 6358 valve (--valve-model iso6358): C = {} m³/(s·Pa) ANR{}, critical ratio b = {:.6}{}, m = {}, laminar above r = {}",
            sci(p.sonic_conductance()),
            if p.conductance_derived() {
                " (Sanville equivalent)"
            } else {
                ""
            },
            l.critical_ratio,
            if p.critical_ratio_derived() {
                " (from k)"
            } else {
                ""
            },
            num(p.subsonic_index()),
            num(l.laminar_start.unwrap_or(1.0))
        )?,
    }
    Ok(())
}

/// The shape symbol and the gain's formula of the law, for the edge from `up` with ratio
/// `ratio`: Φ and μ·π·d_v·K_u·P·√(2/(R·T0))·Φ (Eq. 18), or ψ and C·ρ0·√(T_ANR/T0)·P·ψ/u_max.
fn gain_formula(m: ValveModel, up: &str, ratio: &str) -> (&'static str, String) {
    match m {
        ValveModel::Sanville => ("Φ", format!("μ·π·d_v·K_u·{up}·√(2/(R·T0))·Φ({ratio})")),
        ValveModel::Iso6358 => ("ψ", format!("C·ρ0·√(T_ANR/T0)·{up}·ψ({ratio})/u_max")),
    }
}

/// Both directions' small-signal gains: the flow is not differentiable at u = 0.
fn one_sided_text(o: &mut String, g: &OneSided) -> anyhow::Result<()> {
    writeln!(
        o,
        "  One-sided gains (a different metering edge feeds each chamber for u > 0 and u < 0):"
    )?;
    let side = |s: &SideGains| {
        format!(
            "K1 = {} kg/(s·V) ({}), K3 = {} kg/(s·V) ({})",
            sci(s.k1),
            s.regime_1.name(),
            sci(s.k3),
            s.regime_2.name()
        )
    };
    writeln!(
        o,
        "    u → 0⁺ (Ps → 1, 2 → Pa; the paper's): {}",
        side(&g.positive)
    )?;
    writeln!(
        o,
        "    u → 0⁻ (1 → Pa, Ps → 2):              {}",
        side(&g.negative)
    )?;
    let (r1, r3, rs) = g.ratios();
    writeln!(
        o,
        "    u < 0 over u > 0: K1 ×{:.4}, K3 ×{:.4}, K1 + K3 ×{:.4} (the position gain b0 at mid-stroke)",
        r1, r3, rs
    )?;
    Ok(())
}

/// The `--json` layout of the linearisation (docs/json.md).
fn shown(p: &Params, l: &Linearization, g: &OneSided, held: Option<Held>) -> Shown {
    let side = |s: &SideGains| Side {
        k1: s.k1,
        k3: s.k3,
        ratio_1: s.ratio_1,
        ratio_2: s.ratio_2,
        regime_1: s.regime_1,
        regime_2: s.regime_2,
    };
    let (k1, k3, sum) = g.ratios();
    Shown {
        critical_ratio: l.critical_ratio,
        balance: Balance {
            supply_pressure_mpa: p.ps() / 1e6,
            rodless_pressure_mpa: p.p10() / 1e6,
            rod_pressure_mpa: p.p20() / 1e6,
            atmospheric_pressure_mpa: p.pa() / 1e6,
        },
        supply_edge: SupplyEdge {
            ratio: l.ratio_supply,
            phi: l.phi_supply,
            regime: l.regime_supply,
            k1: l.k1,
            k2: l.k2,
            flow_at_voltage_limit_kg_s: l.q1_at_limit,
        },
        exhaust_edge: ExhaustEdge {
            ratio: l.ratio_exhaust,
            phi: l.phi_exhaust,
            regime: l.regime_exhaust,
            k3: l.k3,
            k4: l.k4,
            flow_at_voltage_limit_kg_s: l.q2_at_limit,
        },
        voltage_limit_v: p.voltage_limit(),
        operating_point: held,
        one_sided: OneSidedShown {
            positive: side(&g.positive),
            negative: side(&g.negative),
            ratio: Ratios { k1, k3, sum },
        },
    }
}

/// The supply edge Ps → chamber 1: ratio, Φ, regime, K1, K2 and the flow at the voltage limit.
fn supply_text(o: &mut String, p: &Params, l: &Linearization) -> anyhow::Result<()> {
    writeln!(o, "  supply edge, Ps → chamber 1 (q_m1, Eq. 15):")?;
    let (shape, k1) = gain_formula(l.model, "Ps", "P10/Ps");
    writeln!(
        o,
        "    P10/Ps = {:.6}   {shape} = {:.6}   {}",
        l.ratio_supply,
        l.phi_supply,
        l.regime_supply.name()
    )?;
    writeln!(o, "    K1 = {k1} = {} kg/(s·V)", sci(l.k1))?;
    writeln!(
        o,
        "    K2 = −∂q_m1/∂p1 at u = 0 = {} kg/(s·Pa)   (erratum 8)",
        sci(l.k2)
    )?;
    writeln!(
        o,
        "    q_m1 at u = {} V: {} kg/s",
        num(p.voltage_limit()),
        sci(l.q1_at_limit)
    )?;
    Ok(())
}

/// The exhaust edge chamber 2 → atmosphere: ratio, Φ, regime, K3, K4 and the flow at the
/// voltage limit.
fn exhaust_text(o: &mut String, p: &Params, l: &Linearization) -> anyhow::Result<()> {
    writeln!(o, "  exhaust edge, chamber 2 → atmosphere (q_m2, Eq. 15):")?;
    let (shape, k3) = gain_formula(l.model, "P20", "Pa/P20");
    writeln!(
        o,
        "    Pa/P20 = {:.6}   {shape} = {:.6}   {}",
        l.ratio_exhaust,
        l.phi_exhaust,
        l.regime_exhaust.name()
    )?;
    writeln!(o, "    K3 = {k3} = {} kg/(s·V)", sci(l.k3))?;
    writeln!(
        o,
        "    K4 = ∂q_m2/∂p2 at u = 0 = {} kg/(s·Pa)   (erratum 8)",
        sci(l.k4)
    )?;
    writeln!(
        o,
        "    q_m2 at u = {} V: {} kg/s",
        num(p.voltage_limit()),
        sci(l.q2_at_limit)
    )?;
    Ok(())
}

/// `linearize --json` (docs/json.md): the linearisation laid out by metering edge, with the
/// balance point it is taken at.
#[derive(Serialize)]
struct Shown {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    critical_ratio: f64,
    balance: Balance,
    supply_edge: SupplyEdge,
    exhaust_edge: ExhaustEdge,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    voltage_limit_v: f64,
    one_sided: OneSidedShown,
    /// The cylinder's held load, when a cylinder was given; `null` without one.
    operating_point: Option<Held>,
}

/// The static load the balance pressures hold for the cylinder given (issue 11, item 2).
#[derive(Serialize)]
struct Held {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    bore_mm: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    rod_mm: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    stroke_mm: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    held_force_n: f64,
    /// The `--load` that set the balance drop, N; `null` at the set's own Δp.
    #[serde(serialize_with = "pumpgrind::num::opt_f64")]
    load_n: Option<f64>,
}

/// Both directions' gains at u = 0 (`valve::one_sided_gains`).
#[derive(Serialize)]
struct OneSidedShown {
    positive: Side,
    negative: Side,
    ratio: Ratios,
}

/// One direction: K1, K3 and the edges chamber 1 and chamber 2 flow through.
#[derive(Serialize)]
struct Side {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k1: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k3: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    ratio_1: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    ratio_2: f64,
    regime_1: Regime,
    regime_2: Regime,
}

/// negative over positive.
#[derive(Serialize)]
struct Ratios {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k1: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k3: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    sum: f64,
}

/// The balance pressures, MPa absolute.
#[derive(Serialize)]
struct Balance {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    supply_pressure_mpa: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    rodless_pressure_mpa: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    rod_pressure_mpa: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    atmospheric_pressure_mpa: f64,
}

/// Ps → chamber 1 (q_m1, Eq. 15).
#[derive(Serialize)]
struct SupplyEdge {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    ratio: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    phi: f64,
    regime: Regime,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k1: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k2: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    flow_at_voltage_limit_kg_s: f64,
}

/// Chamber 2 → atmosphere (q_m2, Eq. 15).
#[derive(Serialize)]
struct ExhaustEdge {
    #[serde(serialize_with = "pumpgrind::num::f64")]
    ratio: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    phi: f64,
    regime: Regime,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k3: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    k4: f64,
    #[serde(serialize_with = "pumpgrind::num::f64")]
    flow_at_voltage_limit_kg_s: f64,
}

/// A balance pressure in MPa as printed: a given one as it was given, a derived one (Ps − Δp,
/// Pa + Δp, also after `--load`) to the Pa, 6 decimals, as `tf` prints it.
fn derived_mpa(pa: f64, derived: bool) -> f64 {
    let mpa = pa / 1e6;
    if derived {
        (mpa * 1e6).round() / 1e6
    } else {
        mpa
    }
}
