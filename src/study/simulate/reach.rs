//! The reach of the force loop: the force changes from the preload F0 that the cylinder can
//! hold on the part at rest, and the steps `simulate` accepts (docs/model.md, "Reach of the
//! force loop").
//!
//! At rest the contact carries the piston's net force, F_c = P1·A1 − P2·A2 − Pa·(A1 − A2),
//! and the contact force is the spring's, Ke·δ (δ = F0/Ke at mid-stroke). So:
//!
//! - **push**: the most the cylinder presses with is P1 = Ps, P2 = Pa: F_c = (Ps − Pa)·A1, a
//!   change of (Ps − Pa)·A1 − F0; and the piston stops at +L/2, where F_c = F0 + Ke·L/2. The
//!   reach is the smaller, min((Ps − Pa)·A1 − F0, Ke·L/2).
//! - **release**: the contact never pulls, F_c ≥ 0, a change of −F0 (the head leaves the
//!   part); the cylinder can always get there (P1 = Pa, P2 = Ps retracts with (Ps − Pa)·A2)
//!   unless the piston meets the inner stop first, at F_c = F0 − Ke·L/2. The reach is
//!   min(F0, Ke·L/2).
//!
//! Beyond the reach the setpoint cannot be held: the valve runs open against a chamber at Ps
//! (or Pa), the piston rests on a stop, or the contact is open, and the run is that of the
//! limit — a larger step only changes how fast the controller gets there. Steps up to
//! [`super::FORCE_SWEEP_LARGEST`] (1.2) times the reach, the amplitude sweep's range, are
//! accepted and show that saturation; larger ones are refused before any work.

use serde::Serialize;

use super::FORCE_SWEEP_LARGEST;
use crate::error::{Error, Param, Result, ScenarioField};
use crate::pneumatic::Cylinder;
use crate::pneumatic::operating::held_force;
use crate::{Params, num};

/// The force changes from the preload the cylinder holds on the part, and the accepted steps,
/// N (docs/json.md, `simulate`: `force_reach`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ForceReach {
    /// The preload F0, the contact force at rest, N.
    #[serde(serialize_with = "num::f64")]
    pub preload_n: f64,
    /// The largest push, min((Ps − Pa)·A1 − F0, Ke·L/2), N.
    #[serde(serialize_with = "num::f64")]
    pub push_n: f64,
    /// Whether the push is bounded by the stroke (Ke·L/2 below the supply's headroom).
    pub push_by_stroke: bool,
    /// The largest release, min(F0, Ke·L/2), N (positive).
    #[serde(serialize_with = "num::f64")]
    pub release_n: f64,
    /// Whether the release is bounded by the stroke (Ke·L/2 below F0).
    pub release_by_stroke: bool,
    /// The smallest accepted step, −1.2·release, N.
    #[serde(serialize_with = "num::f64")]
    pub accepted_min_n: f64,
    /// The largest accepted step, 1.2·push, N.
    #[serde(serialize_with = "num::f64")]
    pub accepted_max_n: f64,
}

impl ForceReach {
    /// The reach of `c` under `params` (the preload of their balance, Ke, Ps, Pa).
    pub fn of(params: &Params, c: &Cylinder) -> ForceReach {
        let f0 = held_force(params, c);
        let headroom = (params.ps() - params.pa()) * c.a1() - f0;
        let stroke = params.contact_stiffness() * c.stroke() / 2.0;
        let (push, release) = (headroom.min(stroke), f0.min(stroke));
        ForceReach {
            preload_n: f0,
            push_n: push,
            push_by_stroke: stroke < headroom,
            release_n: release,
            release_by_stroke: stroke < f0,
            accepted_min_n: -FORCE_SWEEP_LARGEST * release,
            accepted_max_n: FORCE_SWEEP_LARGEST * push,
        }
    }

    /// Whether a force change `a` (N) is an accepted setpoint: inside the range, its ends
    /// included up to a relative 1e-12 (so −1.2·373 N typed as −447.6 N is accepted although
    /// the computed end is −447.59999999999985).
    pub fn accepts(&self, a: f64) -> bool {
        let slack = |x: f64| 1e-12 * x.abs();
        a.is_finite()
            && a >= self.accepted_min_n - slack(self.accepted_min_n)
            && a <= self.accepted_max_n + slack(self.accepted_max_n)
    }

    /// Whether a force change `a` (N) is beyond what the cylinder can hold.
    pub fn beyond(&self, a: f64) -> bool {
        a > self.push_n || a < -self.release_n
    }

    /// The accepted range and where it comes from, in words (for a refusal), to 1 mN: each
    /// bound to the nearest mN, or the next one inwards if that is not accepted (so a printed
    /// bound is itself accepted).
    pub fn range_text(&self) -> String {
        let mn = |x: f64| (x * 1e3).round() / 1e3;
        let n = |x: f64| crate::error::number(mn(x));
        let inside = |x: f64, inward: f64| {
            let r = mn(x);
            let r = if self.accepts(r) {
                r
            } else {
                ((x * 1e3).round() + inward) / 1e3
            };
            crate::error::number(r)
        };
        let lo = inside(self.accepted_min_n, 1.0);
        let hi = inside(self.accepted_max_n, -1.0);
        let push = if self.push_by_stroke {
            "Ke·L/2, the stroke left to the outer stop"
        } else {
            "(Ps − Pa)·A1 − F0, P1 at the supply"
        };
        let release = if self.release_by_stroke {
            "Ke·L/2, the stroke left to the inner stop"
        } else {
            "F0, where the contact opens"
        };
        format!(
            "accepted: {lo} N ≤ ΔF ≤ {hi} N ({FORCE_SWEEP_LARGEST} × the reach from the preload F0 = {} N: a push of {} N = {push}, a release of {} N = {release})",
            n(self.preload_n),
            n(self.push_n),
            n(self.release_n),
        )
    }

    /// Refuses a force change `a` (N) outside the accepted range, naming `what` it is.
    pub fn check(&self, a: f64, what: &str) -> Result<()> {
        if self.accepts(a) {
            return Ok(());
        }
        Err(Error::invalid(
            Param::Scenario(ScenarioField::Reference),
            format!("{} N ({what})", crate::error::number(a)),
            format!(
                "beyond what the cylinder can hold on the part; {}",
                self.range_text()
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ParamSet;

    fn d80() -> Cylinder {
        Cylinder::from_mm(80.0, 25.0, 100.0).unwrap()
    }

    /// The defaults by hand: Ps = 0.7, Pa = 0.1, Δp = 0.02 MPa, D = 80, d = 25, L = 100 mm,
    /// Ke = 1e5 N/m. A1 = π/4·0.08² = 5.02655e-3 m², A2 = A1 − π/4·0.025² = 4.53567e-3 m².
    /// F0 = P10·A1 − P20·A2 − Pa·(A1 − A2) = 0.68e6·A1 − 0.12e6·A2 − 0.1e6·4.90874e-4
    ///    = 3418.054 − 544.281 − 49.087 = 2824.684 N;
    /// push = (Ps − Pa)·A1 − F0 = 3015.929 − 2824.684 = 191.244 N (= Δp·(A1 + A2); the
    /// stroke's Ke·L/2 = 5000 N is far); release = F0; accepted [−1.2·2824.684,
    /// 1.2·191.244] = [−3389.621, 229.493] N.
    #[test]
    fn default_reach_by_hand() {
        let r = ForceReach::of(&Params::defaults().unwrap(), &d80());
        let pi4 = std::f64::consts::FRAC_PI_4;
        let a1 = pi4 * 0.08f64.powi(2);
        let a2 = a1 - pi4 * 0.025f64.powi(2);
        let f0 = 0.68e6 * a1 - 0.12e6 * a2 - 0.1e6 * (a1 - a2);
        assert!((f0 - 2824.684).abs() < 1e-3, "{f0}");
        assert!((r.preload_n - f0).abs() < 1e-9);
        assert!((r.push_n - (0.6e6 * a1 - f0)).abs() < 1e-9, "{r:?}");
        assert!((r.push_n - 191.244).abs() < 1e-3, "{r:?}");
        assert!((r.release_n - f0).abs() < 1e-9);
        assert!(!r.push_by_stroke && !r.release_by_stroke);
        assert!((r.accepted_min_n + 3389.621).abs() < 1e-3, "{r:?}");
        assert!((r.accepted_max_n - 229.493).abs() < 1e-3, "{r:?}");
        assert!(r.accepts(229.49) && !r.accepts(229.5) && r.accepts(-3389.62));
        assert!(!r.accepts(-3389.63) && !r.accepts(f64::NAN) && !r.accepts(1e4));
        assert!(!r.beyond(191.24) && r.beyond(191.25) && r.beyond(-2824.69));
        assert!(!r.beyond(-2824.68));
        let e = r.check(1e4, "the step").unwrap_err().to_string();
        // The printed bounds are to 1 mN, each itself accepted.
        let t = "accepted: -3389.621 N ≤ ΔF ≤ 229.493 N (1.2 × the reach from the preload F0 = 2824.684 N: a push of 191.244 N";
        assert!(e.contains("10000 N (the step)") && e.contains(t), "{e}");
        assert!(r.accepts(-3389.621) && r.accepts(229.493));
    }

    /// A soft contact, Ke = 2e3 N/m: the stroke bounds both sides at Ke·L/2 = 2e3·0.05 =
    /// 100 N (below the supply's 191.25 N and below F0), so the piston reaches a stop first.
    #[test]
    fn a_soft_contact_is_bounded_by_the_stroke() {
        let mut set = ParamSet::defaults();
        let origin = crate::pneumatic::params::Origin::Default;
        set.set("contact_stiffness_n_per_m", Some(2e3), origin)
            .unwrap();
        let r = ForceReach::of(&set.resolve().unwrap(), &d80());
        assert!((r.push_n - 100.0).abs() < 1e-9 && r.push_by_stroke, "{r:?}");
        assert!(
            (r.release_n - 100.0).abs() < 1e-9 && r.release_by_stroke,
            "{r:?}"
        );
        assert!((r.accepted_max_n - 120.0).abs() < 1e-9);
        assert!((r.accepted_min_n + 120.0).abs() < 1e-9);
        assert!(r.range_text().contains("stroke left to the outer stop"));
    }
}
