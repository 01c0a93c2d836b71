//! The grinding-force setpoint (Eq. 1): the empirical tangential force of internal grinding and
//! the normal force the cylinder must hold, F_n = ratio·F_t.

use crate::error::{Error, Result};

/// The paper's range of the grinding ratio F_n/F_t (§2).
pub const RATIO_RANGE: (f64, f64) = (1.5, 3.0);

/// Grinding conditions of Eq. 1, in the units the empirical formula is written in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Grinding (radial) depth f_r, mm.
    pub depth_mm: f64,
    /// Axial feed speed f_av, m/min.
    pub feed_m_min: f64,
    /// Linear speed of workpiece rotation v_w, m/min.
    pub speed_m_min: f64,
}

/// The force setpoint: F_t and F_n for one ratio or for the paper's ratio range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Tangential grinding force F_t, N (Eq. 1).
    pub tangential_n: f64,
    /// The grinding ratio(s) used: (lo, hi), equal when one ratio was given.
    pub ratio: (f64, f64),
    /// Normal grinding force F_n = ratio·F_t, N, for (lo, hi).
    pub normal_n: (f64, f64),
}

fn positive(name: &str, x: f64) -> Result<f64> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Error::InvalidParameter {
            name: name.into(),
            value: format!("{x}"),
            accepted: "must be a finite number > 0".into(),
        })
    }
}

/// F_t = 169·f_r^0.62·f_av^0.44·v_w^0.69, N (Eq. 1).
pub fn tangential_force(c: &Conditions) -> Result<f64> {
    let fr = positive("depth_mm", c.depth_mm)?;
    let fav = positive("feed_m_min", c.feed_m_min)?;
    let vw = positive("speed_m_min", c.speed_m_min)?;
    Ok(169.0 * fr.powf(0.62) * fav.powf(0.44) * vw.powf(0.69))
}

/// The setpoint for one ratio (checked against [`RATIO_RANGE`]) or, with `None`, the range.
pub fn setpoint(c: &Conditions, ratio: Option<f64>) -> Result<Setpoint> {
    let ft = tangential_force(c)?;
    let (lo, hi) = match ratio {
        None => RATIO_RANGE,
        Some(r) if r.is_finite() && (RATIO_RANGE.0..=RATIO_RANGE.1).contains(&r) => (r, r),
        Some(r) => {
            return Err(Error::InvalidParameter {
                name: "ratio".into(),
                value: format!("{r}"),
                accepted: format!(
                    "must be in [{}, {}] (the grinding ratio F_n/F_t of §2)",
                    RATIO_RANGE.0, RATIO_RANGE.1
                ),
            });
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
}
