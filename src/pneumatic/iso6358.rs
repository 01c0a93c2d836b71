//! The valve as manufacturers describe it (ISO 6358): sonic conductance C, critical pressure
//! ratio b, subsonic index m, and the conversions to and from the paper's Sanville form
//! (Eq. 12–16) and a datasheet's nominal flow.
//!
//! The mass flow through one metering edge at full opening, upstream pressure P_u, upstream
//! temperature T, pressure ratio r = P_d/P_u:
//!
//! - choked, r ≤ b: q_m = C·ρ0·P_u·√(T_ANR/T);
//! - subsonic, b < r ≤ r_l: q_m = C·ρ0·P_u·√(T_ANR/T)·[1 − ((r − b)/(1 − b))²]^m;
//! - laminar, r_l < r ≤ 1: the subsonic value at r_l, falling linearly to zero at r = 1,
//!   ψ(r) = ψ(r_l)·(1 − r)/(1 − r_l), as ISO 6358-2:2013 does for small pressure drops, so
//!   that ∂q/∂P stays finite at r → 1. r_l = [`LAMINAR_RATIO`] = 0.999 (a drop of 0.1 % of
//!   P_u); a valve with b ≥ 0.999 has no subsonic branch and r_l = b.
//!
//! ρ0 is the density at the ANR reference atmosphere ([`ANR_PRESSURE`], [`ANR_TEMPERATURE`]),
//! computed from the gas constant of the parameter set: ρ0 = p_ANR/(R·T_ANR) = 1.18817 kg/m³
//! for R = 287.1 J/(kg·K). (Tables quote 1.185 kg/m³: air at 65 % relative humidity.)
//!
//! Smoothness: at r = b both sides have the value C·ρ0·P_u·√(T_ANR/T) and the slope 0 for
//! every m > 0 (the bracket's derivative carries the factor (r − b)), so the flow is C¹
//! there. At r = r_l the value is continuous but the slope is not: the laminar line is the
//! secant to zero at r = 1, not the tangent (for m = 0.5, b = 0.528 the linear slope is
//! about twice the subsonic one). The kink at r_l = 0.999 is the standard's, kept as it is.

use super::valve::Regime;

/// Reference pressure of the ANR atmosphere (ISO 8778), Pa.
pub const ANR_PRESSURE: f64 = 1e5;
/// Reference temperature of the ANR atmosphere (20 °C), K.
pub const ANR_TEMPERATURE: f64 = 293.15;
/// Pressure ratio above which the flow is taken as laminar (linear in the pressure drop).
pub const LAMINAR_RATIO: f64 = 0.999;
/// Upstream pressure of a datasheet's nominal flow: 6 bar gauge on a 0.1 MPa atmosphere, Pa.
pub const NOMINAL_UPSTREAM: f64 = 0.7e6;
/// Downstream pressure of a datasheet's nominal flow: 5 bar gauge on a 0.1 MPa atmosphere, Pa.
pub const NOMINAL_DOWNSTREAM: f64 = 0.6e6;

/// Density of the gas at the ANR reference, ρ0 = p_ANR/(R·T_ANR), kg/m³.
pub fn anr_density(gas_constant: f64) -> f64 {
    ANR_PRESSURE / (gas_constant * ANR_TEMPERATURE)
}

/// The shape of an ISO 6358 flow curve: critical ratio b and subsonic index m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoShape {
    /// Critical pressure ratio b, in (0, 1).
    pub b: f64,
    /// Subsonic index m, > 0 (0.5: the ellipse).
    pub m: f64,
}

impl IsoShape {
    /// Where the laminar region starts: [`LAMINAR_RATIO`], or b when b is above it.
    pub fn laminar_start(&self) -> f64 {
        LAMINAR_RATIO.max(self.b)
    }

    /// The subsonic bracket [1 − ((r − b)/(1 − b))²]^m (1 at r = b).
    fn subsonic(&self, r: f64) -> f64 {
        let x = (r - self.b) / (1.0 - self.b);
        (1.0 - x * x).max(0.0).powf(self.m)
    }

    /// ψ(r) = q_m/q_m,choked at pressure ratio r, clamped to [0, 1]: 1 when choked, the
    /// bracket when subsonic, the laminar line above [`IsoShape::laminar_start`].
    pub fn psi(&self, r: f64) -> f64 {
        let r = r.clamp(0.0, 1.0);
        let rl = self.laminar_start();
        if r <= self.b {
            1.0
        } else if r <= rl {
            self.subsonic(r)
        } else {
            self.subsonic(rl) * (1.0 - r) / (1.0 - rl)
        }
    }

    /// dψ/dr: 0 when choked, the bracket's derivative when subsonic, the laminar slope
    /// −ψ(r_l)/(1 − r_l) above r_l (finite up to and at r = 1). At r_l itself the subsonic
    /// (left) slope.
    pub fn dpsi_dr(&self, r: f64) -> f64 {
        let rl = self.laminar_start();
        if r <= self.b {
            0.0
        } else if r <= rl {
            let w = 1.0 - self.b;
            let x = (r - self.b) / w;
            let g = (1.0 - x * x).max(0.0);
            // d/dr g^m = m·g^(m−1)·(−2x/w); g > 0 below r_l < 1.
            self.m * g.powf(self.m - 1.0) * (-2.0 * x / w)
        } else {
            -self.subsonic(rl) / (1.0 - rl)
        }
    }

    /// The regime at pressure ratio r.
    pub fn regime(&self, r: f64) -> Regime {
        if r <= self.b {
            Regime::Choked
        } else if r <= self.laminar_start() {
            Regime::Subsonic
        } else {
            Regime::Laminar
        }
    }
}

/// The sonic conductance C (m³/(s·Pa) ANR) of an edge of effective area A = μ·π·d_v·x_v
/// (m², the paper's Sanville coefficient of Eq. 12–16 at opening x_v) whose choked flow it
/// matches: A·P_u·√(2/(R·T))·Φ* = C·ρ0·P_u·√(T_ANR/T) gives C = A·Φ*·√(2·R·T_ANR)/p_ANR,
/// independent of T, with Φ* the choked Φ of Eq. 12 for index k.
pub fn conductance_from_area(area: f64, k: f64, gas_constant: f64) -> f64 {
    area * super::valve::phi(0.0, k) * (2.0 * gas_constant * ANR_TEMPERATURE).sqrt() / ANR_PRESSURE
}

/// The effective area A = μ·π·d_v·x_v (m²) of a Sanville edge with the choked flow of sonic
/// conductance C: the inverse of [`conductance_from_area`].
pub fn area_from_conductance(c: f64, k: f64, gas_constant: f64) -> f64 {
    c * ANR_PRESSURE / (super::valve::phi(0.0, k) * (2.0 * gas_constant * ANR_TEMPERATURE).sqrt())
}

/// The sonic conductance C (m³/(s·Pa) ANR) of a valve whose datasheet gives `nominal_l_min`
/// (l/min ANR) from [`NOMINAL_UPSTREAM`] to [`NOMINAL_DOWNSTREAM`] with air at T_ANR:
/// Q = q_m/ρ0 = C·P_u·ψ(P_d/P_u), so C = Q/(P_u·ψ(6/7)). Independent of R (both sides in ANR).
pub fn conductance_from_nominal_flow(nominal_l_min: f64, shape: IsoShape) -> f64 {
    let q = nominal_l_min / 60_000.0;
    q / (NOMINAL_UPSTREAM * shape.psi(NOMINAL_DOWNSTREAM / NOMINAL_UPSTREAM))
}

/// The datasheet nominal flow (l/min ANR, 6 → 5 bar gauge) of conductance C: the inverse of
/// [`conductance_from_nominal_flow`].
pub fn nominal_flow_from_conductance(c: f64, shape: IsoShape) -> f64 {
    c * NOMINAL_UPSTREAM * shape.psi(NOMINAL_DOWNSTREAM / NOMINAL_UPSTREAM) * 60_000.0
}

#[cfg(test)]
mod tests;
