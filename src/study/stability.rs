//! The stability of every cylinder's loop (Eq. 28–42): the Hurwitz minors of the unity-feedback
//! loop and the closed-form margins of [`crate::pneumatic::loops::margins`].

use serde::Serialize;

use super::{CylinderPlant, Dimensions};
use crate::error::Result;
use crate::pneumatic::loops::{self, Loop};
use crate::stability::analyze;

/// The stability of one cylinder's unity-feedback loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StabilityRow {
    /// The cylinder's dimensions, mm (serialised as `bore_mm`, `rod_mm`, `stroke_mm`).
    #[serde(flatten)]
    pub dims: Dimensions,
    /// The Hurwitz minors Δ1, Δ2, … of the normalised characteristic polynomial (Eq. 29–30).
    #[serde(serialize_with = "crate::num::vec_f64")]
    pub minors: Vec<f64>,
    /// The verdict (`stable`, `unstable`, `marginal`).
    pub verdict: &'static str,
    /// Minimum viscous damping f_min = M·b0/(K_p·V1·V2), N·s/m.
    #[serde(serialize_with = "crate::num::f64")]
    pub f_min: f64,
    /// Critical proportional gain K_crit = a1·a2/(a3·b0).
    #[serde(serialize_with = "crate::num::f64")]
    pub k_crit: f64,
    /// Crossing frequency √(a1/a3) at K_crit, rad/s.
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub w_crit: Option<f64>,
}

/// The Hurwitz verdict (Eq. 28–30) and the closed-form margins (f_min and K_crit, derived
/// from the Routh conditions in docs/paper.md) of loop `l`, closed with unity feedback, for every plant. The characteristic
/// polynomial is that of [`Loop::open_loop`] (for the force loop, Eq. 27 as composed).
pub fn stability(plants: &[CylinderPlant], l: Loop) -> Result<Vec<StabilityRow>> {
    plants
        .iter()
        .map(|c| {
            let s = analyze(&loops::characteristic(&c.plant, l, 1.0))?;
            let m = loops::margins(&c.plant, l);
            Ok(StabilityRow {
                dims: c.dims,
                minors: s.minors.clone(),
                verdict: s.verdict.name(),
                f_min: m.f_min,
                k_crit: m.k_crit,
                w_crit: m.w_crit,
            })
        })
        .collect()
}
