//! The plants of a cylinder set: Table 2's cylinders, each with its transfer functions
//! (Eq. 20–27) for one model variant.

use serde::Serialize;

use super::mm;
use crate::error::Result;
use crate::pneumatic::operating::OperatingPoint;
use crate::pneumatic::{self, Cylinder};
use crate::{ParamSet, Params, Plant, Variant};

/// A cylinder's dimensions as the paper writes them (Table 2), mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Dimensions {
    /// Bore D, mm.
    #[serde(serialize_with = "crate::num::f64")]
    pub bore_mm: f64,
    /// Rod diameter d, mm.
    #[serde(serialize_with = "crate::num::f64")]
    pub rod_mm: f64,
    /// Stroke L, mm.
    #[serde(serialize_with = "crate::num::f64")]
    pub stroke_mm: f64,
}

impl Dimensions {
    /// The dimensions of `c` in mm ([`mm`]: 25 mm, not 25.000000000000004).
    pub fn of(c: &Cylinder) -> Dimensions {
        Dimensions {
            bore_mm: mm(c.bore()),
            rod_mm: mm(c.rod()),
            stroke_mm: mm(c.stroke()),
        }
    }
}

/// One cylinder and its plant.
#[derive(Debug, Clone, Serialize)]
pub struct CylinderPlant {
    /// The cylinder's dimensions, mm (serialised as `bore_mm`, `rod_mm`, `stroke_mm`).
    #[serde(flatten)]
    pub dims: Dimensions,
    /// The cylinder (SI).
    #[serde(skip)]
    pub cylinder: Cylinder,
    /// Its plant (Eq. 20–27).
    #[serde(skip)]
    pub plant: Plant,
}

impl CylinderPlant {
    /// The plant of one cylinder (Eq. 20–27 for variant `v`).
    pub fn build(params: &Params, c: Cylinder, v: Variant) -> Result<CylinderPlant> {
        Ok(CylinderPlant {
            dims: Dimensions::of(&c),
            cylinder: c,
            plant: Plant::build(params, c, v)?,
        })
    }

    /// The plant of one cylinder linearised at operating point `op` (issue 11, item 2):
    /// `params` (the resolution of `set`) moved to the balance that holds `op`'s load.
    /// `origin` names where the load came from, for its provenance.
    pub fn build_at(
        set: &ParamSet,
        params: &Params,
        c: Cylinder,
        v: Variant,
        op: OperatingPoint,
        origin: &str,
    ) -> Result<CylinderPlant> {
        CylinderPlant::build(&op.params(set, params, &c, origin)?, c, v)
    }

    /// `true` for the cylinder of bore `d` and stroke `l`, mm.
    pub fn is(&self, d: f64, l: f64) -> bool {
        self.dims.bore_mm == d && self.dims.stroke_mm == l
    }
}

/// The plants of every cylinder of Table 2 (each bore with each stroke, each built once).
///
/// ```
/// use pumpgrind::{ParamSet, Params, Variant};
/// let set = ParamSet::defaults();
/// let plants = pumpgrind::study::plants(&set, &Params::defaults()?, Variant::Paper)?;
/// // Table 2: four bores by four strokes.
/// assert_eq!(plants.len(), 16);
/// assert_eq!((plants[0].dims.bore_mm, plants[0].dims.rod_mm), (80.0, 25.0));
/// # Ok::<(), pumpgrind::Error>(())
/// ```
pub fn plants(set: &ParamSet, params: &Params, v: Variant) -> Result<Vec<CylinderPlant>> {
    plants_at(set, params, v, OperatingPoint::Balance, "")
}

/// [`plants`] linearised at operating point `op` ([`CylinderPlant::build_at`]): with a load,
/// each cylinder at its own balance drop.
pub fn plants_at(
    set: &ParamSet,
    params: &Params,
    v: Variant,
    op: OperatingPoint,
    origin: &str,
) -> Result<Vec<CylinderPlant>> {
    pneumatic::table2(set)?
        .into_iter()
        .map(|c| CylinderPlant::build_at(set, params, c, v, op, origin))
        .collect()
}

/// The distinct bores of `plants`, in order of first appearance, mm.
pub fn bores(plants: &[CylinderPlant]) -> Vec<f64> {
    let mut b: Vec<f64> = Vec::new();
    for p in plants {
        if !b.contains(&p.dims.bore_mm) {
            b.push(p.dims.bore_mm);
        }
    }
    b
}
