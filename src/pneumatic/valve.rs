//! The servo valve: Sanville flow through the metering edge (Eq. 12–16) and its linearisation
//! at the balance point (Eq. 17–18).
//!
//! Errata applied (both variants): Φ is Eq. 12 with the square root over the whole bracket, so
//! it is continuous at the critical ratio (erratum 2); the critical ratio is computed from k,
//! not taken as 0.528; K1 and K3 use Eq. 12's √(k/(k−1)), not the √(k/RT) printed under Eq. 18
//! (erratum 3); the valve's area gradient uses the spool diameter, not the bore (erratum 4).

use serde::ser::{Serialize, SerializeStruct, Serializer};

use super::iso6358::IsoShape;
use super::params::Params;
use crate::num::Num;

/// Critical pressure ratio b = (2/(k+1))^(k/(k−1)): below it the flow is choked.
pub fn critical_ratio(k: f64) -> f64 {
    (2.0 / (k + 1.0)).powf(k / (k - 1.0))
}

/// Flow regime through the metering edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// P_d/P_u above the critical ratio: the flow depends on the downstream pressure.
    Subsonic,
    /// P_d/P_u at or below the critical ratio: sonic at the throat, Φ is constant.
    Choked,
    /// P_d/P_u above the laminar start ([`super::iso6358::LAMINAR_RATIO`] = 0.999, or an ISO
    /// 6358 valve's b above it): the flow is linear in the drop.
    Laminar,
}

impl Regime {
    /// The regime at pressure ratio `r` = P_d/P_u.
    pub fn at(r: f64, k: f64) -> Regime {
        if r <= critical_ratio(k) {
            Regime::Choked
        } else {
            Regime::Subsonic
        }
    }

    /// Lower-case name, as printed and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Regime::Subsonic => "subsonic",
            Regime::Choked => "choked",
            Regime::Laminar => "laminar",
        }
    }
}

/// Serialised as its [`Regime::name`].
impl Serialize for Regime {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Φ(r) of Eq. 12 for the pressure ratio r = P_d/P_u, clamped to [0, 1].
pub fn phi(r: f64, k: f64) -> f64 {
    let r = r.clamp(0.0, 1.0);
    if r <= critical_ratio(k) {
        (k / (k + 1.0) * (2.0 / (k + 1.0)).powf(2.0 / (k - 1.0))).sqrt()
    } else {
        (k / (k - 1.0) * (r.powf(2.0 / k) - r.powf((k + 1.0) / k)))
            .max(0.0)
            .sqrt()
    }
}

/// dΦ/dr: zero when choked; in the subsonic branch the derivative of the square root.
/// At r = 1 (no pressure difference) it is −∞; callers never linearise there because the
/// valve at balance always has a pressure drop (validated Pa < P20 < P10 < Ps).
pub fn dphi_dr(r: f64, k: f64) -> f64 {
    if r <= critical_ratio(k) || r >= 1.0 {
        if r >= 1.0 {
            return f64::NEG_INFINITY;
        }
        return 0.0;
    }
    let g = k / (k - 1.0) * (r.powf(2.0 / k) - r.powf((k + 1.0) / k));
    let dg = k / (k - 1.0) * (2.0 / k * r.powf(2.0 / k - 1.0) - (k + 1.0) / k * r.powf(1.0 / k));
    dg / (2.0 * g.sqrt())
}

/// Φ of the Sanville flow law as the plant uses it: Eq. 12 ([`phi`]) up to the laminar start
/// r_l = [`super::iso6358::LAMINAR_RATIO`] = 0.999, then the secant to zero at r = 1,
/// Φ(r_l)·(1 − r)/(1 − r_l), the same laminar end as the ISO 6358 law.
///
/// Why: Eq. 12 is an inviscid nozzle; as the drop vanishes Φ ≈ √(2·(1 − r)), so ∂q/∂P grows
/// as 1/√ΔP without bound. A valve held open against a chamber that has reached the supply
/// (or the atmosphere) — every force or position the cylinder cannot reach — sits exactly on
/// that singularity: the loop's Jacobian is unbounded, the explicit solver's step shrinks
/// with √ΔP and the implicit one's Newton iteration on ±√|ΔP| flips sign every iteration
/// (docs/model.md, "Valve near zero pressure drop"). A real edge at a drop of 0.1 % of P_u is
/// viscous, linear in the drop. The change is below 0.1 % of P_u: the balance (P10/Ps =
/// 0.971, Pa/P20 = 0.833) and every gain of Eq. 18 are untouched.
pub fn phi_flow(r: f64, k: f64) -> f64 {
    let rl = super::iso6358::LAMINAR_RATIO;
    let r = r.clamp(0.0, 1.0);
    if r <= rl {
        phi(r, k)
    } else {
        phi(rl, k) * (1.0 - r) / (1.0 - rl)
    }
}

/// dΦ/dr of [`phi_flow`]: [`dphi_dr`] up to r_l (its left slope there), the laminar slope
/// −Φ(r_l)/(1 − r_l) above it (finite up to and at r = 1).
pub fn dphi_flow_dr(r: f64, k: f64) -> f64 {
    let rl = super::iso6358::LAMINAR_RATIO;
    if r <= rl {
        dphi_dr(r, k)
    } else {
        -phi(rl, k) / (1.0 - rl)
    }
}

/// Which flow law the valve follows (`--valve-model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ValveModel {
    /// The paper's Eq. 12–16: Sanville's isentropic nozzle with coefficient μ·π·d_v·K_u.
    #[default]
    Sanville,
    /// ISO 6358: sonic conductance C, critical ratio b, subsonic index m
    /// ([`super::iso6358`]).
    Iso6358,
}

impl ValveModel {
    /// Lower-case name, as the flag and JSON spell it.
    pub fn name(self) -> &'static str {
        match self {
            ValveModel::Sanville => "sanville",
            ValveModel::Iso6358 => "iso6358",
        }
    }
}

/// Serialised as its [`ValveModel::name`].
impl Serialize for ValveModel {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The shape of the flow in the pressure ratio: q_m = coefficient·u·P_u·shape(P_d/P_u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlowLaw {
    /// Φ(r) of Eq. 12 for isentropic index k, with its laminar end above r = 0.999
    /// ([`phi_flow`]).
    Sanville {
        /// Isentropic index k.
        k: f64,
    },
    /// ψ(r) of ISO 6358 (1 when choked).
    Iso6358(IsoShape),
}

impl FlowLaw {
    /// The shape at pressure ratio r: Φ(r) or ψ(r).
    pub fn shape(&self, r: f64) -> f64 {
        match self {
            FlowLaw::Sanville { k } => phi_flow(r, *k),
            FlowLaw::Iso6358(s) => s.psi(r),
        }
    }

    /// Its derivative in r: [`dphi_flow_dr`] or [`IsoShape::dpsi_dr`].
    pub fn dshape_dr(&self, r: f64) -> f64 {
        match self {
            FlowLaw::Sanville { k } => dphi_flow_dr(r, *k),
            FlowLaw::Iso6358(s) => s.dpsi_dr(r),
        }
    }

    /// The critical ratio: computed from k, or the valve's b.
    pub fn critical_ratio(&self) -> f64 {
        match self {
            FlowLaw::Sanville { k } => critical_ratio(*k),
            FlowLaw::Iso6358(s) => s.b,
        }
    }

    /// Where the laminar region starts: [`super::iso6358::LAMINAR_RATIO`] under Sanville's
    /// law ([`phi_flow`]), [`IsoShape::laminar_start`] under ISO 6358's.
    pub fn laminar_start(&self) -> Option<f64> {
        match self {
            FlowLaw::Sanville { .. } => Some(super::iso6358::LAMINAR_RATIO),
            FlowLaw::Iso6358(s) => Some(s.laminar_start()),
        }
    }

    /// The regime at pressure ratio r.
    pub fn regime(&self, r: f64) -> Regime {
        match self {
            FlowLaw::Sanville { .. } if r > super::iso6358::LAMINAR_RATIO => Regime::Laminar,
            FlowLaw::Sanville { k } => Regime::at(r, *k),
            FlowLaw::Iso6358(s) => s.regime(r),
        }
    }
}

/// One metering edge of the valve: q_m = coefficient·u·P_u·shape(P_d/P_u). Under Sanville's
/// law (Eq. 14–16) the coefficient is μ·ω·K_u·√(2/(R·T0)) and the shape Φ; under ISO 6358 it
/// is C·ρ0·√(T_ANR/T0)/u_max (the conductance C at full opening u_max, the opening
/// proportional to |u| as in Eq. 16) and the shape ψ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orifice {
    /// The flow per volt per pascal of upstream pressure per unit of shape, kg/(s·V·Pa).
    pub coefficient: f64,
    /// The flow law: its shape in the pressure ratio.
    pub law: FlowLaw,
}

/// Partial derivatives of the orifice mass flow at one operating point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowJacobian {
    /// ∂q/∂u, kg/(s·V).
    pub du: f64,
    /// ∂q/∂P_u, kg/(s·Pa).
    pub dp_up: f64,
    /// ∂q/∂P_d, kg/(s·Pa).
    pub dp_down: f64,
}

impl Orifice {
    /// The orifice of the parameter set's valve under its flow law ([`Params::valve_model`]):
    /// Sanville's with area gradient ω = π·d_v, or ISO 6358's with C, b, m.
    pub fn of(p: &Params) -> Orifice {
        match p.valve_model() {
            ValveModel::Sanville => Orifice::sanville(p),
            ValveModel::Iso6358 => Orifice::iso6358(p),
        }
    }

    /// The Sanville orifice of Eq. 14–16 (area gradient ω = π·d_v).
    pub fn sanville(p: &Params) -> Orifice {
        let omega = std::f64::consts::PI * p.spool_diameter();
        Orifice {
            coefficient: p.flow_coefficient()
                * omega
                * p.valve_gain()
                * (2.0 / (p.gas_constant() * p.t0())).sqrt(),
            law: FlowLaw::Sanville { k: p.k() },
        }
    }

    /// The ISO 6358 orifice of the set's C, b, m (C at full opening u = u_max).
    pub fn iso6358(p: &Params) -> Orifice {
        let rho0 = super::iso6358::anr_density(p.gas_constant());
        let temp = (super::iso6358::ANR_TEMPERATURE / p.t0()).sqrt();
        Orifice {
            coefficient: p.sonic_conductance() * rho0 * temp / p.voltage_limit(),
            law: FlowLaw::Iso6358(p.iso_shape()),
        }
    }

    /// Mass flow from `p_up` to `p_down` at valve voltage `u`, kg/s. Linear in u as in Eq. 16;
    /// if `p_down > p_up` the flow runs the other way (negative), so q is continuous there.
    pub fn mass_flow(&self, u: f64, p_up: f64, p_down: f64) -> f64 {
        if p_down > p_up {
            return -self.mass_flow(u, p_down, p_up);
        }
        self.coefficient * u * p_up * self.law.shape(p_down / p_up)
    }

    /// Analytic partial derivatives of [`Orifice::mass_flow`] (for p_up > p_down > 0).
    pub fn jacobian(&self, u: f64, p_up: f64, p_down: f64) -> FlowJacobian {
        let r = p_down / p_up;
        let ph = self.law.shape(r);
        let dph = self.law.dshape_dr(r);
        let c = self.coefficient;
        FlowJacobian {
            du: c * p_up * ph,
            // q = c·u·P_u·Φ(P_d/P_u): ∂/∂P_u = c·u·(Φ − r·Φ'), ∂/∂P_d = c·u·Φ'.
            dp_up: c * u * (ph - r * dph),
            dp_down: c * u * dph,
        }
    }
}

/// The linearised valve at the balance point (Eq. 18).
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// The flow law the gains were computed under.
    pub model: ValveModel,
    /// Where the law's laminar region starts (ISO 6358), `None` under Sanville's.
    pub laminar_start: Option<f64>,
    /// Critical pressure ratio: computed from k (Sanville), the valve's b (ISO 6358).
    pub critical_ratio: f64,
    /// Supply edge pressure ratio P10/Ps.
    pub ratio_supply: f64,
    /// Exhaust edge pressure ratio Pa/P20.
    pub ratio_exhaust: f64,
    /// The law's shape at P10/Ps: Φ of Eq. 12 (Sanville) or ψ of ISO 6358.
    pub phi_supply: f64,
    /// The law's shape at Pa/P20.
    pub phi_exhaust: f64,
    /// Regime of the supply edge.
    pub regime_supply: Regime,
    /// Regime of the exhaust edge.
    pub regime_exhaust: Regime,
    /// K1 = ∂q_m1/∂u, kg/(s·V).
    pub k1: f64,
    /// K2 = −∂q_m1/∂p1 (sign as in Eq. 18), kg/(s·Pa); zero at u = 0 (erratum 8).
    pub k2: f64,
    /// K3 = ∂q_m2/∂u, kg/(s·V).
    pub k3: f64,
    /// K4 = ∂q_m2/∂p2, kg/(s·Pa); zero at u = 0 (erratum 8).
    pub k4: f64,
    /// q_m1 at full valve opening (u = u_max) at the balance pressures, kg/s.
    pub q1_at_limit: f64,
    /// q_m2 at full valve opening (u = u_max) at the balance pressures, kg/s.
    pub q2_at_limit: f64,
}

/// Serialised as the valve gains of `tf --json` (docs/json.md, `valve`): K1..K4, Φ and the
/// regime of each edge, the critical ratio. The edge pressure ratios and the flows at the
/// voltage limit belong to `linearize --json`, which lays the edges out with the balance point.
impl Serialize for Linearization {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_struct("Linearization", 9)?;
        m.serialize_field("k1", &Num(self.k1))?;
        m.serialize_field("k2", &Num(self.k2))?;
        m.serialize_field("k3", &Num(self.k3))?;
        m.serialize_field("k4", &Num(self.k4))?;
        m.serialize_field("phi_supply", &Num(self.phi_supply))?;
        m.serialize_field("phi_exhaust", &Num(self.phi_exhaust))?;
        m.serialize_field("regime_supply", &self.regime_supply)?;
        m.serialize_field("regime_exhaust", &self.regime_exhaust)?;
        m.serialize_field("critical_ratio", &Num(self.critical_ratio))?;
        m.end()
    }
}

/// Linearise both metering edges about u = 0, P1 = P10, P2 = P20 (Eq. 18).
/// q_m1 flows from the supply into the rodless chamber, q_m2 from the rod chamber to
/// atmosphere (Eq. 15).
pub fn linearize(p: &Params) -> Linearization {
    let o = Orifice::of(p);
    let j1 = o.jacobian(0.0, p.ps(), p.p10());
    let j2 = o.jacobian(0.0, p.p20(), p.pa());
    let ratio_supply = p.p10() / p.ps();
    let ratio_exhaust = p.pa() / p.p20();
    Linearization {
        model: p.valve_model(),
        laminar_start: o.law.laminar_start(),
        critical_ratio: o.law.critical_ratio(),
        ratio_supply,
        ratio_exhaust,
        phi_supply: o.law.shape(ratio_supply),
        phi_exhaust: o.law.shape(ratio_exhaust),
        regime_supply: o.law.regime(ratio_supply),
        regime_exhaust: o.law.regime(ratio_exhaust),
        k1: j1.du,
        // Eq. 18 writes q_m1 = K1·Δu − K2·Δp1, so K2 is minus the partial derivative;
        // `+ 0.0` keeps an exact zero from printing as −0.
        k2: -j1.dp_down + 0.0,
        k3: j2.du,
        k4: j2.dp_up + 0.0,
        q1_at_limit: o.mass_flow(p.voltage_limit(), p.ps(), p.p10()),
        q2_at_limit: o.mass_flow(p.voltage_limit(), p.p20(), p.pa()),
    }
}

/// The small-signal valve gains on one side of the null u = 0 (see [`one_sided_gains`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideGains {
    /// ∂q1/∂u, the flow into the rodless chamber per volt, kg/(s·V).
    pub k1: f64,
    /// −∂q2/∂u, the flow out of the rod chamber per volt (Eq. 15's sign of q_m2), kg/(s·V).
    pub k3: f64,
    /// Pressure ratio P_d/P_u of the edge that chamber 1 flows through.
    pub ratio_1: f64,
    /// Pressure ratio P_d/P_u of the edge that chamber 2 flows through.
    pub ratio_2: f64,
    /// Regime of chamber 1's edge.
    pub regime_1: Regime,
    /// Regime of chamber 2's edge.
    pub regime_2: Regime,
}

/// The one-sided small-signal gains of both directions at the balance pressures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneSided {
    /// u → 0⁺ (the paper's direction, Eq. 18): supply → chamber 1 (K1 = c·Ps·Φ(P10/Ps)) and
    /// chamber 2 → exhaust (K3 = c·P20·Φ(Pa/P20)): the paper's K1, K3.
    pub positive: SideGains,
    /// u → 0⁻: chamber 1 → exhaust (K1 = c·P10·Φ(Pa/P10)) and supply → chamber 2
    /// (K3 = c·Ps·Φ(P20/Ps)).
    pub negative: SideGains,
}

impl OneSided {
    /// (K1⁻/K1⁺, K3⁻/K3⁺, (K1⁻ + K3⁻)/(K1⁺ + K3⁺)). The last is the ratio of b0 (Eq. 24) of the
    /// two directions when V1/A1 = V2/A2 (mid-stroke, equal dead lengths), b0 ∝ K1·A1·V2 +
    /// K3·A2·V1: the asymmetry of the position loop's gain.
    pub fn ratios(&self) -> (f64, f64, f64) {
        let (p, n) = (self.positive, self.negative);
        (n.k1 / p.k1, n.k3 / p.k3, (n.k1 + n.k3) / (p.k1 + p.k3))
    }
}

/// The flow of Eq. 12–16 is not differentiable at u = 0: a different metering edge feeds
/// each chamber for u > 0 and for u < 0. The one-sided derivatives at u = 0, P1 = P10,
/// P2 = P20, with the nonlinear model's valve (`super::nonlinear`): for u > 0 the paper's
/// K1, K3 (both edges subsonic at the default 0.02 MPa drop); for u < 0 chamber 1 vents to
/// atmosphere and the supply fills chamber 2, both across a large pressure ratio (choked at
/// the defaults), so the gains are larger (K1 ×2.83, K3 ×7.63, their sum ×4.15).
pub fn one_sided_gains(p: &Params) -> OneSided {
    let o = Orifice::of(p);
    let (ps, pa, p10, p20) = (p.ps(), p.pa(), p.p10(), p.p20());
    let side = |(up1, down1): (f64, f64), (up2, down2): (f64, f64)| SideGains {
        k1: o.jacobian(0.0, up1, down1).du,
        k3: o.jacobian(0.0, up2, down2).du,
        ratio_1: down1 / up1,
        ratio_2: down2 / up2,
        regime_1: o.law.regime(down1 / up1),
        regime_2: o.law.regime(down2 / up2),
    };
    OneSided {
        positive: side((ps, p10), (p20, pa)),
        negative: side((p10, pa), (ps, p20)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const K: f64 = 1.4;

    #[test]
    fn critical_ratio_of_air() {
        // (2/2.4)^(3.5) = 0.528281788...
        assert!((critical_ratio(K) - 0.528_281_787_717_174).abs() < 1e-14);
    }

    #[test]
    fn phi_is_continuous_at_the_critical_ratio() {
        let b = critical_ratio(K);
        let below = phi(b * (1.0 - 1e-12), K);
        let above = phi(b * (1.0 + 1e-12), K);
        assert!((below - above).abs() < 1e-10, "{below} vs {above}");
        // Choked value sqrt(k/(k+1)·(2/(k+1))^(2/(k−1))) = sqrt(0.583333·0.401878) = 0.484178:
        let choked = (1.4_f64 / 2.4 * (2.0_f64 / 2.4).powi(5)).sqrt();
        assert!((below - choked).abs() < 1e-15);
        assert!((choked - 0.484_178_3).abs() < 1e-6);
    }

    #[test]
    fn notes_values_of_phi_and_gains() {
        let p = Params::defaults().unwrap();
        let l = linearize(&p);
        assert!((l.phi_supply - 0.166_424).abs() < 5e-7, "{}", l.phi_supply);
        assert!(
            (l.phi_exhaust - 0.370_024).abs() < 5e-7,
            "{}",
            l.phi_exhaust
        );
        assert!((l.k1 / 2.5674e-2 - 1.0).abs() < 5e-5, "{}", l.k1);
        assert!((l.k3 / 9.7856e-3 - 1.0).abs() < 5e-5, "{}", l.k3);
        assert_eq!(l.regime_supply, Regime::Subsonic);
        assert_eq!(l.regime_exhaust, Regime::Subsonic);
        assert_eq!((l.k2, l.k4), (0.0, 0.0));
        // K1 by hand: μ·π·d_v·K_u·Ps·√(2/(R·T0))·Φ(0.68/0.7)
        let by_hand = 0.8
            * std::f64::consts::PI
            * 0.006
            * 2.998e-3
            * 0.7e6
            * (2.0_f64 / (287.1 * 293.15)).sqrt()
            * l.phi_supply;
        assert!((l.k1 - by_hand).abs() < 1e-15);
    }

    #[test]
    fn one_sided_gains_by_hand() {
        let p = Params::defaults().unwrap();
        let g = one_sided_gains(&p);
        let l = linearize(&p);
        // u → 0⁺ is the paper's linearisation.
        assert_eq!((g.positive.k1, g.positive.k3), (l.k1, l.k3));
        // By hand, c = μ·π·d_v·K_u·√(2/(R·T0)) and Φ of Eq. 12:
        // u > 0: K1 = c·0.7e6·Φ(0.971429) = c·0.7e6·0.166424, K3 = c·0.12e6·Φ(0.833333)
        //        = c·0.12e6·0.370024 (both subsonic);
        // u < 0: K1 = c·0.68e6·Φ(0.1/0.68 = 0.147) and K3 = c·0.7e6·Φ(0.12/0.7 = 0.171), both
        //        below b = 0.528 so choked: Φ = 0.484178.
        // K1⁻/K1⁺ = 0.68·0.484178/(0.7·0.166424) = 0.329241/0.116497 = 2.82619,
        // K3⁻/K3⁺ = 0.7·0.484178/(0.12·0.370024) = 0.338925/0.044403 = 7.63295,
        // (K1⁻ + K3⁻)/(K1⁺ + K3⁺) = 0.668166/0.160900 = 4.15270: the ≈4.2× of issue 11.
        let choked = (1.4_f64 / 2.4 * (2.0_f64 / 2.4).powi(5)).sqrt();
        let (s1, s3) = (0.7 * 0.166_424, 0.12 * 0.370_024);
        let (n1, n3) = (0.68 * choked, 0.7 * choked);
        let (r1, r3, rs) = g.ratios();
        assert!(
            (r1 - n1 / s1).abs() < 1e-5 && (r1 - 2.826_19).abs() < 1e-5,
            "{r1}"
        );
        assert!(
            (r3 - n3 / s3).abs() < 1e-4 && (r3 - 7.632_95).abs() < 1e-4,
            "{r3}"
        );
        let by_hand = (n1 + n3) / (s1 + s3);
        assert!(
            (rs - by_hand).abs() < 1e-5 && (rs - 4.152_70).abs() < 1e-5,
            "{rs}"
        );
        assert_eq!(g.negative.regime_1, Regime::Choked);
        assert_eq!(g.negative.regime_2, Regime::Choked);
        assert_eq!(g.positive.regime_1, Regime::Subsonic);
        // Absolute: K1⁻ = 2.82619·2.5674e-2 = 7.2559e-2 kg/(s·V).
        assert!(
            (g.negative.k1 / 7.2559e-2 - 1.0).abs() < 5e-5,
            "{}",
            g.negative.k1
        );
        assert!(
            (g.negative.k3 / 7.4693e-2 - 1.0).abs() < 5e-5,
            "{}",
            g.negative.k3
        );
    }

    /// Sanville's law as the plant uses it (`phi_flow`): Eq. 12 up to r_l = 0.999, then the
    /// secant to 0 at r = 1. By hand, k = 1.4: Φ(0.999) = √(3.5·(0.999^(1/0.7) −
    /// 0.999^(2.4/1.4))) = 0.0316058; the secant's slope −Φ(r_l)/0.001 = −31.6058; halfway,
    /// Φ(0.9995) = 0.0158029 (Eq. 12 gives 0.0223547). Eq. 12's own slope grows without bound
    /// (−15.786 at r_l, −15811 at 1 − 1e-9: ≈ −1/(2·√(1 − r))); the laminar one is finite up to
    /// and at r = 1, which is what keeps the loop's Jacobian bounded at a chamber filled to Ps.
    #[test]
    fn sanville_laminar_end_keeps_the_slope_finite() {
        for r in [0.0, 0.3, 0.528, 0.8, 0.971, 0.99, 0.999] {
            assert_eq!(phi_flow(r, K), phi(r, K), "{r}");
            assert_eq!(dphi_flow_dr(r, K), dphi_dr(r, K), "{r}");
        }
        assert!((phi(0.999, K) - 0.031_605_8).abs() < 1e-7);
        assert!((phi_flow(0.9995, K) - 0.015_802_9).abs() < 1e-7);
        assert!((phi(0.9995, K) - 0.022_354_7).abs() < 1e-7);
        assert_eq!(phi_flow(1.0, K), 0.0);
        for r in [0.9991, 0.9995, 1.0 - 1e-9, 1.0] {
            assert!((dphi_flow_dr(r, K) + 31.605_8).abs() < 1e-3, "{r}");
        }
        assert!((dphi_dr(0.999, K) + 15.786).abs() < 1e-3);
        assert!((dphi_dr(1.0 - 1e-9, K) + 15_811.4).abs() < 0.5);
        // Continuous at r_l, and the flow's derivative there is finite on both sides.
        let below = phi_flow(0.999 * (1.0 - 1e-12), K);
        let above = phi_flow(0.999 * (1.0 + 1e-12), K);
        assert!((below - above).abs() < 1e-10);
        let law = FlowLaw::Sanville { k: K };
        assert_eq!(law.laminar_start(), Some(0.999));
        assert_eq!(law.regime(0.9995), Regime::Laminar);
        assert_eq!(law.regime(0.99), Regime::Subsonic);
        // The orifice: the flow into a chamber 0.05 % below the supply follows the line.
        let o = Orifice::of(&Params::defaults().unwrap());
        let q = o.mass_flow(1.0, 0.7e6, 0.7e6 * 0.9995);
        assert!((q / (o.coefficient * 0.7e6 * 0.015_802_9) - 1.0).abs() < 1e-5);
    }

    #[test]
    fn regimes() {
        assert_eq!(Regime::at(0.3, K), Regime::Choked);
        assert_eq!(Regime::at(0.9, K), Regime::Subsonic);
    }

    fn central(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let p = Params::defaults().unwrap();
        let o = Orifice::of(&p);
        // Points in both regimes, at several openings, away from the kink at the critical ratio.
        for &(u, pu, pd) in &[
            (0.0, 0.7e6, 0.68e6),
            (1.3, 0.7e6, 0.68e6),
            (-2.0, 0.7e6, 0.5e6),
            (2.5, 0.7e6, 0.2e6),
            (4.0, 0.12e6, 0.1e6),
            (0.7, 0.5e6, 0.45e6),
        ] {
            let j = o.jacobian(u, pu, pd);
            let du = central(|x| o.mass_flow(x, pu, pd), u, 1e-4);
            let dup = central(|x| o.mass_flow(u, x, pd), pu, 1.0);
            let dpd = central(|x| o.mass_flow(u, pu, x), pd, 1.0);
            let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-6 * scale + 1e-18;
            assert!(
                close(j.du, du, du.abs()),
                "du {} vs {du} at {u},{pu},{pd}",
                j.du
            );
            let scale = j.du / pu; // typical size of a pressure derivative at this point
            assert!(close(j.dp_up, dup, scale.abs()), "dpu {} vs {dup}", j.dp_up);
            assert!(
                close(j.dp_down, dpd, scale.abs()),
                "dpd {} vs {dpd}",
                j.dp_down
            );
        }
    }

    #[test]
    fn reverse_flow_is_negative_and_continuous() {
        let p = Params::defaults().unwrap();
        let o = Orifice::of(&p);
        assert!(o.mass_flow(1.0, 0.5e6, 0.6e6) < 0.0);
        assert_eq!(o.mass_flow(1.0, 0.5e6, 0.5e6), 0.0);
    }
}
