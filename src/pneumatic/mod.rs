//! The paper's physics: parameters (Tables 1–2), the valve (Eq. 12–18) and the linear plant
//! (Eq. 19–27).

pub mod loops;
pub mod params;
pub mod plant;
pub mod valve;

use crate::error::{Error, Result};

/// A cylinder of Table 2: bore D, piston-rod diameter d and stroke L, stored in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    bore: f64,
    rod: f64,
    stroke: f64,
}

impl Cylinder {
    /// A cylinder from millimetres, validated: all finite and > 0, rod < bore.
    pub fn from_mm(bore_mm: f64, rod_mm: f64, stroke_mm: f64) -> Result<Cylinder> {
        let positive = |name: &str, x: f64| -> Result<()> {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name: name.into(),
                    value: format!("{x}"),
                    accepted: "must be a finite number > 0 (mm)".into(),
                })
            }
        };
        positive("bore_mm", bore_mm)?;
        positive("rod_mm", rod_mm)?;
        positive("stroke_mm", stroke_mm)?;
        if rod_mm >= bore_mm {
            return Err(Error::InvalidParameter {
                name: "rod_mm".into(),
                value: format!("{rod_mm}"),
                accepted: format!("must be smaller than bore_mm = {bore_mm}"),
            });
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

/// The 16 cylinders of a parameter set's Table 2, bores outermost (paper order).
pub fn table2(set: &params::ParamSet) -> Result<Vec<Cylinder>> {
    let mut out = Vec::with_capacity(set.bores.len() * set.strokes_mm.len());
    for b in &set.bores {
        for &l in &set.strokes_mm {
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
    fn bad_geometry() {
        assert!(Cylinder::from_mm(50.0, 50.0, 80.0).is_err());
        assert!(Cylinder::from_mm(50.0, 20.0, 0.0).is_err());
        assert!(Cylinder::from_mm(50.0, 20.0, -5.0).is_err());
        assert!(Cylinder::from_mm(f64::NAN, 20.0, 5.0).is_err());
    }
}
