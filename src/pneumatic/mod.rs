//! The paper's physics: parameters (Tables 1–2), the valve (Eq. 12–18), the linear plant
//! (Eq. 19–27) and the nonlinear plant it linearises (Eq. 2–19); the valve as datasheets give
//! it (ISO 6358) and a catalogue of generic valves.

pub mod catalogue;
pub mod closed_loop;
pub mod contact;
pub mod iso6358;
pub mod loops;
pub mod nonlinear;
pub mod operating;
pub mod params;
pub mod params_text;
pub mod plant;
pub mod valve;

use crate::error::{Dimension, Error, InputError, Param, Result};

/// A cylinder of Table 2: bore D, piston-rod diameter d and stroke L, stored in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    bore: f64,
    rod: f64,
    stroke: f64,
}

/// Accepted bore D, mm: from miniature to the largest industrial pneumatic cylinders. The
/// bounds also keep every coefficient of the plant finite and non-zero in f64 for every
/// accepted parameter set (see `docs/paper.md`, "Accepted ranges").
pub const BORE_RANGE_MM: (f64, f64) = (1.0, 1000.0);
/// Accepted stroke L, mm.
pub const STROKE_RANGE_MM: (f64, f64) = (1.0, 10_000.0);
/// Smallest accepted piston-rod diameter d, mm.
pub const ROD_MIN_MM: f64 = 0.1;
/// The rod chamber must keep at least this fraction of the piston area: A2 ≥ 1 % of A1, so
/// d ≤ D·√0.99 (a rod as thick as the bore leaves no chamber and V2 = 0).
pub const MIN_ANNULUS_FRACTION: f64 = 0.01;

/// The largest accepted rod for a bore, mm: d ≤ D·√(1 − [`MIN_ANNULUS_FRACTION`]).
pub fn max_rod_mm(bore_mm: f64) -> f64 {
    bore_mm * (1.0 - MIN_ANNULUS_FRACTION).sqrt()
}

/// Check one cylinder dimension against its accepted range; `param` names it in the error
/// (a dimension of one cylinder, or an entry of the cylinder table).
pub fn check_dimension(param: Param, x: f64, (lo, hi): (f64, f64)) -> Result<()> {
    let range = params::Accepted::Closed(lo, hi);
    if range.check(x) {
        Ok(())
    } else {
        Err(Error::invalid(
            param,
            crate::error::number(x),
            format!("out of range: {}", range.describe_in("mm")),
        ))
    }
}

impl Cylinder {
    /// A cylinder from millimetres, validated: bore in [`BORE_RANGE_MM`], stroke in
    /// [`STROKE_RANGE_MM`], rod in [[`ROD_MIN_MM`], [`max_rod_mm`]].
    pub fn from_mm(bore_mm: f64, rod_mm: f64, stroke_mm: f64) -> Result<Cylinder> {
        Self::from_mm_named(
            bore_mm,
            rod_mm,
            stroke_mm,
            [Dimension::Bore, Dimension::Rod, Dimension::Stroke].map(Param::Cylinder),
        )
    }

    /// [`Cylinder::from_mm`] with the keys that name the three dimensions (bore, rod, stroke)
    /// in the error, e.g. an entry of the cylinder table ([`Param::TableBore`]).
    pub fn from_mm_named(
        bore_mm: f64,
        rod_mm: f64,
        stroke_mm: f64,
        names: [Param; 3],
    ) -> Result<Cylinder> {
        check_dimension(names[0], bore_mm, BORE_RANGE_MM)?;
        check_dimension(names[2], stroke_mm, STROKE_RANGE_MM)?;
        let max_rod = max_rod_mm(bore_mm);
        if !(rod_mm.is_finite() && rod_mm >= ROD_MIN_MM && rod_mm <= max_rod) {
            return Err(InputError::RodOutOfRange {
                rod: names[1],
                bore: names[0],
                rod_mm,
                bore_mm,
            }
            .into());
        }
        Ok(Cylinder {
            bore: bore_mm * 1e-3,
            rod: rod_mm * 1e-3,
            stroke: stroke_mm * 1e-3,
        })
    }

    /// Bore D, m.
    pub fn bore(&self) -> f64 {
        self.bore
    }
    /// Piston-rod diameter d, m.
    pub fn rod(&self) -> f64 {
        self.rod
    }
    /// Stroke L, m.
    pub fn stroke(&self) -> f64 {
        self.stroke
    }
    /// Piston area of the rodless chamber A1 = πD²/4, m².
    pub fn a1(&self) -> f64 {
        std::f64::consts::PI * self.bore * self.bore / 4.0
    }
    /// Annular piston area of the rod chamber A2 = π(D² − d²)/4, m².
    pub fn a2(&self) -> f64 {
        std::f64::consts::PI * (self.bore * self.bore - self.rod * self.rod) / 4.0
    }
    /// Rodless-chamber volume at mid-stroke V1 = A1·L/2, m³.
    pub fn v1(&self) -> f64 {
        self.a1() * self.stroke / 2.0
    }
    /// Rod-chamber volume at mid-stroke V2 = A2·L/2, m³.
    pub fn v2(&self) -> f64 {
        self.a2() * self.stroke / 2.0
    }
}

/// Metres to millimetres, rounded to 12 significant digits so that 0.08 m reads as 80 mm,
/// not 80.00000000000001, while a rod of 1e-10 mm stays 1e-10 mm (not 0).
pub fn mm(x: f64) -> f64 {
    let v = x * 1e3;
    if !v.is_finite() || v == 0.0 {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// Serialised as in `tf --json` (docs/json.md, `cylinder`): the dimensions in mm ([`mm`]), the
/// areas and mid-stroke volumes in SI.
impl serde::Serialize for Cylinder {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use crate::num::Num;
        use serde::ser::SerializeStruct;
        let mut m = s.serialize_struct("Cylinder", 7)?;
        m.serialize_field("bore_mm", &Num(mm(self.bore)))?;
        m.serialize_field("rod_mm", &Num(mm(self.rod)))?;
        m.serialize_field("stroke_mm", &Num(mm(self.stroke)))?;
        m.serialize_field("a1_m2", &Num(self.a1()))?;
        m.serialize_field("a2_m2", &Num(self.a2()))?;
        m.serialize_field("v1_m3", &Num(self.v1()))?;
        m.serialize_field("v2_m3", &Num(self.v2()))?;
        m.end()
    }
}

/// The cylinders of a parameter set's table (Table 2 by default: 16), bores outermost (paper
/// order), each once. [`params::ParamSet::set_cylinders`] already keeps each bore and stroke
/// once; since the table's fields are public, a repeated bore or stroke is skipped here too,
/// so no caller computes or plots a cylinder twice.
pub fn table2(set: &params::ParamSet) -> Result<Vec<Cylinder>> {
    let mut out: Vec<Cylinder> = Vec::with_capacity(set.bores.len() * set.strokes_mm.len());
    for (i, b) in set.bores.iter().enumerate() {
        if set.bores[..i].iter().any(|p| p.bore_mm == b.bore_mm) {
            continue;
        }
        for (j, &l) in set.strokes_mm.iter().enumerate() {
            if set.strokes_mm[..j].contains(&l) {
                continue;
            }
            out.push(Cylinder::from_mm(b.bore_mm, b.rod_mm, l)?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_geometry() {
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        assert!((c.a1() / 5.0265e-3 - 1.0).abs() < 5e-5);
        assert!((c.a2() / 4.5357e-3 - 1.0).abs() < 5e-5);
        assert!((c.v1() / 2.5133e-4 - 1.0).abs() < 5e-5);
        assert!((c.v2() / 2.2678e-4 - 1.0).abs() < 5e-5);
    }

    #[test]
    fn table_lists_each_cylinder_once() {
        let mut set = params::ParamSet::defaults();
        assert_eq!(table2(&set).unwrap().len(), 16);
        // Written directly into the public fields, bypassing set_cylinders' de-duplication.
        set.bores.push(set.bores[0]);
        set.strokes_mm.push(100.0);
        let t = table2(&set).unwrap();
        assert_eq!(t.len(), 16);
        for (i, a) in t.iter().enumerate() {
            assert!(!t[..i].contains(a), "{a:?} twice");
        }
    }

    #[test]
    fn bad_geometry() {
        assert!(Cylinder::from_mm(50.0, 50.0, 80.0).is_err());
        assert!(Cylinder::from_mm(50.0, 20.0, 0.0).is_err());
        assert!(Cylinder::from_mm(50.0, 20.0, -5.0).is_err());
        assert!(Cylinder::from_mm(f64::NAN, 20.0, 5.0).is_err());
        // Every dimension has a physical range, named in the error.
        let e = Cylinder::from_mm(1e308, 25.0, 100.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bore_mm") && e.contains("1e308") && e.contains("[1, 1000] mm"),
            "{e}"
        );
        let e = Cylinder::from_mm(80.0, 25.0, 1e300)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("stroke_mm") && e.contains("[1, 10000] mm"),
            "{e}"
        );
        let e = Cylinder::from_mm(80.0, 1e-10, 100.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("rod_mm") && e.contains("1e-10"), "{e}");
        // The largest rod leaves 1 % of the piston area: A2 = 0.01·A1 exactly at the bound.
        let c = Cylinder::from_mm(50.0, max_rod_mm(50.0), 80.0).unwrap();
        assert!((c.a2() / c.a1() - 0.01).abs() < 1e-12);
        assert!(Cylinder::from_mm(50.0, max_rod_mm(50.0) * (1.0 + 1e-12), 80.0).is_err());
    }
}
