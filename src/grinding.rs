//! The grinding-force setpoint (Eq. 1): the empirical tangential force of internal grinding and
//! the normal force the cylinder must hold, F_n = ratio·F_t.

use serde::Serialize;

use crate::error::{Error, GrindingField, Param, Result};
use crate::num::Num;

/// The paper's range of the grinding ratio F_n/F_t (§2).
pub const RATIO_RANGE: (f64, f64) = (1.5, 3.0);

/// Grinding conditions of Eq. 1, in the units the empirical formula is written in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Conditions {
    /// Grinding (radial) depth f_r, mm.
    #[serde(serialize_with = "crate::num::f64")]
    pub depth_mm: f64,
    /// Axial feed speed f_av, m/min.
    #[serde(serialize_with = "crate::num::f64")]
    pub feed_m_min: f64,
    /// Linear speed of workpiece rotation v_w, m/min.
    #[serde(serialize_with = "crate::num::f64")]
    pub speed_m_min: f64,
}

/// The force setpoint: F_t and F_n for one ratio or for the paper's ratio range. Serialised
/// as in `force --json` (docs/json.md), each (lo, hi) pair as `{"min", "max"}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Setpoint {
    /// Tangential grinding force F_t, N (Eq. 1).
    #[serde(serialize_with = "crate::num::f64")]
    pub tangential_n: f64,
    /// The grinding ratio(s) used: (lo, hi), equal when one ratio was given.
    #[serde(serialize_with = "min_max")]
    pub ratio: (f64, f64),
    /// Normal grinding force F_n = ratio·F_t, N, for (lo, hi).
    #[serde(serialize_with = "min_max")]
    pub normal_n: (f64, f64),
}

/// A (lo, hi) pair as `{"min": lo, "max": hi}`.
fn min_max<S: serde::Serializer>(
    &(lo, hi): &(f64, f64),
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    #[derive(Serialize)]
    struct MinMax {
        min: Num,
        max: Num,
    }
    MinMax {
        min: Num(lo),
        max: Num(hi),
    }
    .serialize(s)
}

/// Accepted grinding depth f_r, mm: from polishing passes to heavy roughing.
pub const DEPTH_RANGE_MM: (f64, f64) = (1e-4, 10.0);
/// Accepted axial feed speed f_av, m/min.
pub const FEED_RANGE_M_MIN: (f64, f64) = (1e-3, 100.0);
/// Accepted workpiece speed v_w, m/min.
pub const SPEED_RANGE_M_MIN: (f64, f64) = (1e-2, 1e4);

fn in_range(field: GrindingField, x: f64, (lo, hi): (f64, f64), unit: &str) -> Result<f64> {
    if x.is_finite() && x >= lo && x <= hi {
        Ok(x)
    } else {
        let n = crate::error::number;
        Err(Error::invalid(
            Param::Grinding(field),
            n(x),
            format!(
                "out of range: must be in [{}, {}] {unit} (the range of Eq. 1's inputs)",
                n(lo),
                n(hi)
            ),
        ))
    }
}

/// F_t = 169·f_r^0.62·f_av^0.44·v_w^0.69, N (Eq. 1). Each input must lie in its accepted
/// range ([`DEPTH_RANGE_MM`], [`FEED_RANGE_M_MIN`], [`SPEED_RANGE_M_MIN`]); inside them
/// F_t is at most ≈ 3.1e6 N, and the result is checked to be finite all the same.
pub fn tangential_force(c: &Conditions) -> Result<f64> {
    let fr = in_range(GrindingField::Depth, c.depth_mm, DEPTH_RANGE_MM, "mm")?;
    let fav = in_range(GrindingField::Feed, c.feed_m_min, FEED_RANGE_M_MIN, "m/min")?;
    let vw = in_range(
        GrindingField::Speed,
        c.speed_m_min,
        SPEED_RANGE_M_MIN,
        "m/min",
    )?;
    let ft = 169.0 * fr.powf(0.62) * fav.powf(0.44) * vw.powf(0.69);
    if !(ft.is_finite() && ft > 0.0) {
        return Err(Error::invalid(
            Param::Grinding(GrindingField::TangentialForce),
            crate::error::number(ft),
            "Eq. 1 gave no finite positive force for these conditions",
        ));
    }
    Ok(ft)
}

/// The setpoint for one ratio (checked against [`RATIO_RANGE`]) or, with `None`, the range.
pub fn setpoint(c: &Conditions, ratio: Option<f64>) -> Result<Setpoint> {
    let ft = tangential_force(c)?;
    let (lo, hi) = match ratio {
        None => RATIO_RANGE,
        Some(r) if r.is_finite() && (RATIO_RANGE.0..=RATIO_RANGE.1).contains(&r) => (r, r),
        Some(r) => {
            return Err(Error::invalid(
                Param::Grinding(GrindingField::Ratio),
                crate::error::number(r),
                format!(
                    "must be in [{}, {}] (the grinding ratio F_n/F_t of §2)",
                    RATIO_RANGE.0, RATIO_RANGE.1
                ),
            ));
        }
    };
    Ok(Setpoint {
        tangential_n: ft,
        ratio: (lo, hi),
        normal_n: (lo * ft, hi * ft),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The setpoint serialises as `force --json` documents it, and a NaN cannot be printed.
    #[test]
    fn setpoint_serialises_as_documented_and_refuses_nan() {
        let s = Setpoint {
            tangential_n: 100.5,
            ratio: (1.5, 3.0),
            normal_n: (150.75, 301.5),
        };
        assert_eq!(
            serde_json::to_string(&s).unwrap(),
            r#"{"tangential_n":100.5,"ratio":{"min":1.5,"max":3.0},"normal_n":{"min":150.75,"max":301.5}}"#
        );
        let bad = Setpoint {
            normal_n: (f64::NAN, 301.5),
            ..s
        };
        let e = serde_json::to_string(&bad).unwrap_err().to_string();
        assert!(
            e.contains("NaN") && e.contains("nothing was printed"),
            "{e}"
        );
    }

    #[test]
    fn hand_calculation() {
        // 0.02^0.62 = exp(0.62·ln 0.02) = exp(−2.425460) = 0.0884379
        // 1.5^0.44 = exp(0.44·0.405465) = exp(0.178405) = 1.195309
        // 30^0.69 = exp(0.69·3.401197) = exp(2.346826) = 10.45234
        // F_t = 169 · 0.0884379 · 1.195309 · 10.45234 = 186.732 N
        let c = Conditions {
            depth_mm: 0.02,
            feed_m_min: 1.5,
            speed_m_min: 30.0,
        };
        let ft = tangential_force(&c).unwrap();
        assert!((ft - 186.732).abs() < 1e-3, "{ft}");
        let s = setpoint(&c, Some(2.0)).unwrap();
        assert_eq!(s.normal_n, (2.0 * ft, 2.0 * ft));
        let r = setpoint(&c, None).unwrap();
        assert_eq!(r.ratio, (1.5, 3.0));
        assert!(setpoint(&c, Some(3.5)).is_err());
        assert!(
            tangential_force(&Conditions {
                depth_mm: -1.0,
                ..c
            })
            .is_err()
        );
    }

    #[test]
    fn overflow_is_refused_with_the_range() {
        let c = Conditions {
            depth_mm: 1e308,
            feed_m_min: 1e308,
            speed_m_min: 1e308,
        };
        let e = tangential_force(&c).unwrap_err().to_string();
        assert!(
            e.contains("depth_mm") && e.contains("1e308") && e.contains("[0.0001, 10] mm"),
            "{e}"
        );
        // At the top of every range, F_t = 169·10^0.62·100^0.44·10000^0.69 by hand:
        // 10^0.62 = 4.168694, 100^0.44 = 7.585776, 10^(4·0.69) = 575.4399, so
        // 169 · 4.168694 · 7.585776 · 575.4399 = 3.07529e6 N, finite.
        let top = Conditions {
            depth_mm: DEPTH_RANGE_MM.1,
            feed_m_min: FEED_RANGE_M_MIN.1,
            speed_m_min: SPEED_RANGE_M_MIN.1,
        };
        let ft = tangential_force(&top).unwrap();
        assert!((ft / 3.07529e6 - 1.0).abs() < 1e-5, "{ft}");
        let bottom = Conditions {
            depth_mm: DEPTH_RANGE_MM.0,
            feed_m_min: FEED_RANGE_M_MIN.0,
            speed_m_min: SPEED_RANGE_M_MIN.0,
        };
        assert!(tangential_force(&bottom).unwrap() > 0.0);
    }
}
