//! The operating point from the load (issue 11, item 2): the static force the paper's balance
//! pressures hold, and the balance pressure drop that holds a given load.
//!
//! The paper (§4.5) sets P10 = Ps − Δp and P20 = Pa + Δp, equal drops across both metering
//! edges (docs/paper.md, Table 1). At rest at mid-stroke with u = 0, Eq. 19 then balances one
//! static load only.

use super::Cylinder;
use super::params::{Origin, ParamKey, ParamSet, Params};
use crate::error::{Error, Param, Result};

/// Where a cylinder's linear models are linearised (issue 11, item 2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum OperatingPoint {
    /// The parameter set's own balance point (its Δp, or P10 and P20 as given): §4.5.
    #[default]
    Balance,
    /// The balance point whose pressures hold this static load, N (positive opposing
    /// extension), with the paper's equal drops: [`params_for_load`].
    Load(f64),
}

impl OperatingPoint {
    /// The parameters cylinder `c`'s plant is built with at this operating point: `base`
    /// itself at [`OperatingPoint::Balance`], else the set `set` (whose resolution `base` is)
    /// moved by [`params_for_load`]. `origin` names where the load came from, for the
    /// provenance of the moved Δp.
    pub fn params(
        self,
        set: &ParamSet,
        base: &Params,
        c: &Cylinder,
        origin: &str,
    ) -> Result<Params> {
        match self {
            OperatingPoint::Balance => Ok(base.clone()),
            OperatingPoint::Load(f) => params_for_load(set, c, f, origin),
        }
    }
}

/// The static force the balance pressures hold (§4.5's operating point): at rest at
/// mid-stroke with u = 0, Eq. 19 balances F_L = P10·A1 − P20·A2 − Pa·(A1 − A2), N. With the
/// paper's P10 = Ps − Δp and P20 = Pa + Δp this is (Ps − Pa)·A1 − Δp·(A1 + A2).
pub fn held_force(params: &Params, c: &Cylinder) -> f64 {
    params.p10() * c.a1() - params.p20() * c.a2() - params.pa() * (c.a1() - c.a2())
}

/// The forces a cylinder can hold at balance with the paper's equal drops (P10 = Ps − Δp,
/// P20 = Pa + Δp), N: (smallest, largest). The largest has the drop at its smallest accepted
/// value (1 ppm of Ps, at least 1 Pa); the smallest has P10 = P20 (Δp = (Ps − Pa)/2),
/// (Ps − Pa)·(A1 − A2)/2, which is not itself accepted (P20 < P10 is required).
pub fn load_range(params: &Params, c: &Cylinder) -> (f64, f64) {
    let (ps, pa) = (params.ps(), params.pa());
    let dp_min = min_drop(ps);
    (
        (ps - pa) * (c.a1() - c.a2()) / 2.0,
        (ps - pa) * c.a1() - dp_min * (c.a1() + c.a2()),
    )
}

/// The smallest balance drop accepted: 1 ppm of the supply (the edges' resolution,
/// `MIN_EDGE_DROP`) and at least 1 Pa (the smallest `balance_pressure_drop_mpa`).
fn min_drop(ps: f64) -> f64 {
    (super::params::MIN_EDGE_DROP * ps).max(1.0)
}

/// The balance drop Δp (Pa) that holds a static load `load_n` (N, positive opposing
/// extension) with the paper's equal-drop convention: from (Ps − Pa)·A1 − Δp·(A1 + A2) = F,
/// Δp = ((Ps − Pa)·A1 − F)/(A1 + A2). Refuses a force outside [`load_range`], naming the
/// largest (and smallest) force the cylinder can hold.
pub fn balance_drop_for_load(params: &Params, c: &Cylinder, load_n: f64) -> Result<f64> {
    let (ps, pa) = (params.ps(), params.pa());
    let (lo, hi) = load_range(params, c);
    let n = crate::error::number;
    let bounds = || {
        format!(
            "the cylinder D = {} mm, d = {} mm holds at balance (equal drops Ps − P10 = P20 − Pa) only a load above {} N and at most {} N",
            n(super::mm(c.bore())),
            n(super::mm(c.rod())),
            n((lo * 1e3).ceil() / 1e3),
            n((hi * 1e3).floor() / 1e3)
        )
    };
    if !load_n.is_finite() || load_n > hi || load_n <= lo {
        return Err(Error::invalid(Param::Load, n(load_n), bounds()));
    }
    let dp = ((ps - pa) * c.a1() - load_n) / (c.a1() + c.a2());
    // The bounds above are exactly dp ≥ min_drop and dp < (Ps − Pa)/2, up to rounding.
    if !(dp >= min_drop(ps) * (1.0 - 1e-12) && pa + dp < ps - dp) {
        return Err(Error::invalid(Param::Load, n(load_n), bounds()));
    }
    Ok(dp.max(min_drop(ps)))
}

/// The parameter set with its balance point moved to hold the static load `load_n` (N):
/// `balance_pressure_drop_mpa` set to [`balance_drop_for_load`] for cylinder `c`, P10 and P20
/// derived from it (equal drops). Refuses a set that gives P10 or P20 explicitly (the load
/// decides them) and a load the cylinder cannot hold. `origin` says where the load came from
/// (e.g. "--load"). The linear models built from the result are linearised at that point.
pub fn params_for_load(set: &ParamSet, c: &Cylinder, load_n: f64, origin: &str) -> Result<Params> {
    for key in [ParamKey::RodlessPressure, ParamKey::RodPressure] {
        if let Some(v) = set.get(key.as_str())? {
            return Err(Error::invalid(
                Param::Scalar(key),
                crate::error::number(v),
                "must be null (derived) when the operating point is set from a load: the load decides P10 and P20",
            ));
        }
    }
    let p = set.resolve()?;
    let dp = balance_drop_for_load(&p, c, load_n)?;
    let mut moved = set.clone();
    moved.set(
        "balance_pressure_drop_mpa",
        Some(dp / 1e6),
        Origin::Override(origin.to_string()),
    )?;
    moved.resolve()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plant(bore: f64, rod: f64, stroke: f64) -> (Params, Cylinder) {
        let p = Params::defaults().unwrap();
        (p, Cylinder::from_mm(bore, rod, stroke).unwrap())
    }

    #[test]
    fn held_force_of_the_paper_balance_d80() {
        let (p, c) = plant(80.0, 25.0, 100.0);
        // By hand: A1 = π·0.08²/4 = 5.026548e-3 m², A2 = π·(0.08² − 0.025²)/4 = 4.535674e-3 m²;
        // 0.68e6·A1 − 0.12e6·A2 − 0.1e6·(A1 − A2) = 3418.053 − 544.281 − 49.087 = 2824.685 N.
        let a1 = std::f64::consts::PI * 0.08 * 0.08 / 4.0;
        let a2 = std::f64::consts::PI * (0.08 * 0.08 - 0.025 * 0.025) / 4.0;
        let by_hand = 0.68e6 * a1 - 0.12e6 * a2 - 0.1e6 * (a1 - a2);
        let f = held_force(&p, &c);
        assert!((f - by_hand).abs() < 1e-9, "{f} vs {by_hand}");
        assert!((f - 2824.685).abs() < 1e-3, "{f}");
        // The same by the equal-drop form (Ps − Pa)·A1 − Δp·(A1 + A2).
        assert!((f - (0.6e6 * a1 - 0.02e6 * (a1 + a2))).abs() < 1e-9);
    }

    #[test]
    fn balance_drop_inverts_the_held_force() {
        let (p, c) = plant(80.0, 25.0, 100.0);
        // The paper's own point: 2824.685 N gives back Δp = 0.02 MPa.
        let dp = balance_drop_for_load(&p, &c, held_force(&p, &c)).unwrap();
        assert!((dp - 0.02e6).abs() < 1e-6, "{dp}");
        // 373 N: Δp = (0.6e6·A1 − 373)/(A1 + A2) = (3015.929 − 373)/9.562222e-3 = 276 393 Pa.
        let dp = balance_drop_for_load(&p, &c, 373.0).unwrap();
        let by_hand = (0.6e6 * c.a1() - 373.0) / (c.a1() + c.a2());
        assert!(
            (dp - by_hand).abs() < 1e-6 && (dp / 276_393.0 - 1.0).abs() < 1e-5,
            "{dp}"
        );
        // The largest force is just below (Ps − Pa)·A1 = 3015.93 N; beyond it, refused by name.
        let (lo, hi) = load_range(&p, &c);
        assert!((hi - 3015.92).abs() < 0.01, "{hi}");
        // The smallest: (Ps − Pa)·(A1 − A2)/2 = 0.6e6·4.90874e-4/2 = 147.262 N.
        assert!((lo - 147.262).abs() < 1e-3, "{lo}");
        for bad in [3100.0, 100.0, -5.0, f64::NAN, f64::INFINITY] {
            let e = balance_drop_for_load(&p, &c, bad).unwrap_err().to_string();
            assert!(
                e.contains("at most 3015.919 N") && e.contains("above 147.263 N"),
                "{e}"
            );
        }
    }

    #[test]
    fn operating_point_balance_is_the_set_and_a_load_moves_it() {
        let c = Cylinder::from_mm(50.0, 20.0, 80.0).unwrap();
        let set = ParamSet::defaults();
        let base = set.resolve().unwrap();
        let same = OperatingPoint::Balance
            .params(&set, &base, &c, "--load")
            .unwrap();
        assert_eq!(same, base);
        // The paper's balance for this cylinder, asked for by its own held force, gives back
        // Δp = 0.02 MPa; a grinding load of 373 N gives Δp = (0.6e6·A1 − 373)/(A1 + A2).
        let held = held_force(&base, &c);
        let back = OperatingPoint::Load(held)
            .params(&set, &base, &c, "--load")
            .unwrap();
        assert!((back.dp() - 0.02e6).abs() < 1e-6, "{}", back.dp());
        let a1 = std::f64::consts::PI * 0.05 * 0.05 / 4.0;
        let a2 = std::f64::consts::PI * (0.05 * 0.05 - 0.02 * 0.02) / 4.0;
        let p = OperatingPoint::Load(373.0)
            .params(&set, &base, &c, "--load")
            .unwrap();
        let by_hand = (0.6e6 * a1 - 373.0) / (a1 + a2);
        assert!((p.dp() - by_hand).abs() < 1e-6, "{} vs {by_hand}", p.dp());
    }

    #[test]
    fn params_for_a_grinding_load() {
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let set = ParamSet::defaults();
        let p = params_for_load(&set, &c, 373.0, "--load").unwrap();
        // Δp = (0.6e6·A1 − 373)/(A1 + A2) = 276 393 Pa: P10 = 0.423607 MPa, P20 = 0.376393 MPa.
        assert!((p.dp() / 276_393.0 - 1.0).abs() < 1e-5, "{}", p.dp());
        assert!(
            (p.p10() - (0.7e6 - p.dp())).abs() < 1e-6 && (p.p20() - (0.1e6 + p.dp())).abs() < 1e-6
        );
        assert!(
            (held_force(&p, &c) - 373.0).abs() < 1e-6,
            "{}",
            held_force(&p, &c)
        );
        // A load it cannot hold, and explicit balance pressures, are refused.
        assert!(params_for_load(&set, &c, 5000.0, "--load").is_err());
        let mut explicit = ParamSet::defaults();
        explicit
            .set("rodless_pressure_mpa", Some(0.6), Origin::Default)
            .unwrap();
        let e = params_for_load(&explicit, &c, 373.0, "--load")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("rodless_pressure_mpa") && e.contains("null"),
            "{e}"
        );
    }
}
