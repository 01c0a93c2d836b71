//! Contact with the housing, linear: the force the grinding head presses into the workpiece
//! through the contact spring-damper, composed from the plant's blocks (Eq. 20–23) with the
//! transfer function algebra (docs/model.md, "Contact").
//!
//! In contact the load on the piston is the contact force F_c = (Ke + Ce·s)·Y, Y measured
//! from the contact point. Closing Eq. 23's mechanics with it,
//!
//! ```text
//! Y/F_p = 1/(M·s² + f·s + K_p) fed back through (Ke + Ce·s)
//!       = 1/(M·s² + (f + Ce)·s + K_p + Ke),
//! F_c/U = F_p/U · Y/F_p · (Ke + Ce·s)
//!       = b0·(Ce·s + Ke) / (V1·V2·s·(M·s² + (f + Ce)·s + K_p + Ke)),
//! ```
//!
//! which no longer cancels to Eq. 27's integrator b0/(V1·V2·s) (erratum 9); it tends to it
//! as Ke → ∞ (a rigid housing takes the whole pneumatic force). The force loop feeds back
//! the sensor's K_s·F_c, so its open loop is C·K_s·F_c/U.

use serde::Serialize;

use super::params::Params;
use super::plant::{Reduced, reduce};
use crate::error::Result;
use crate::poly::Poly;
use crate::tf::Tf;

/// Which load the force loop sees: Eq. 27 as printed, or the contact spring-damper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Contact {
    /// No contact model: F/U is the paper's Eq. 27, b0/(V1·V2·s), with unit force feedback
    /// (1 V/N), exactly as the paper computes it.
    None,
    /// The contact spring-damper F_c = (Ke + Ce·s)·Y and the force sensor K_s (default).
    #[default]
    SpringDamper,
}

impl Contact {
    /// Name, as on the command line (`--contact`) and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Contact::None => "none",
            Contact::SpringDamper => "spring-damper",
        }
    }
}

/// Serialised as its [`Contact::name`].
impl Serialize for Contact {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// The contact force transfer functions of one plant.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactForce {
    /// Contact stiffness Ke, N/m.
    pub stiffness: f64,
    /// Contact damping Ce, N·s/m.
    pub damping: f64,
    /// Force-sensor gain K_s, V/N.
    pub sensor_gain: f64,
    /// F_c/U, N/V, with what minreal cancelled while composing it (the common integrator
    /// of the two chamber blocks, as in Y/U).
    pub force: Reduced,
    /// K_s·F_c/U, V/V: the open loop of the force loop without a controller.
    pub sensed: Tf,
}

/// Compose F_c/U from the net pneumatic force per volt `fp_u` (Eq. 20–23, A1·P1/U − A2·P2/U)
/// and the piston mechanics `mech` = 1/(M·s² + f·s + K_p) (Eq. 23), closed through the
/// contact spring-damper of `p`.
pub fn compose(fp_u: &Tf, mech: &Tf, p: &Params) -> Result<ContactForce> {
    let (ke, ce, ks) = (
        p.contact_stiffness(),
        p.contact_damping(),
        p.force_sensor_gain(),
    );
    let spring = Tf::new(Poly::from_ascending(vec![ke, ce])?, Poly::constant(1.0))?;
    // Y/F_p with the contact pushing back on the piston, then F_c = (Ke + Ce·s)·Y.
    let held = mech.feedback(&spring)?;
    let force = reduce(fp_u.series(&held)?.series(&spring)?)?;
    let sensed = force.tf.scale(ks)?;
    Ok(ContactForce {
        stiffness: ke,
        damping: ce,
        sensor_gain: ks,
        force,
        sensed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pneumatic::Cylinder;
    use crate::pneumatic::params::{Origin, ParamSet};
    use crate::pneumatic::plant::{Plant, Variant};

    /// A small deterministic generator (xorshift), so the random cases are reproducible.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        /// Log-uniform in [lo, hi].
        fn log(&mut self, lo: f64, hi: f64) -> f64 {
            (lo.ln() + self.next() * (hi.ln() - lo.ln())).exp()
        }
    }

    fn params(ke: f64, ce: f64, ks: f64) -> Params {
        let mut set = ParamSet::defaults();
        for (k, v) in [
            ("contact_stiffness_n_per_m", ke),
            ("contact_damping_n_s_per_m", ce),
            ("force_sensor_gain_v_per_n", ks),
        ] {
            set.set(k, Some(v), Origin::Default).unwrap();
        }
        set.resolve().unwrap()
    }

    /// The closed form derived by hand (module doc), as descending coefficients of a monic
    /// denominator: F_c/U = (b0/(V1·V2·M))·(Ce·s + Ke) / (s³ + ((f + Ce)/M)·s² + ((K_p + Ke)/M)·s).
    fn closed_form(pl: &Plant, p: &Params) -> ([f64; 2], [f64; 4]) {
        let (m, f) = (p.mass(), p.damping());
        let (ke, ce) = (p.contact_stiffness(), p.contact_damping());
        let g = pl.b0 / (pl.v1 * pl.v2 * m);
        (
            [g * ce, g * ke],
            [1.0, (f + ce) / m, (pl.air_spring + ke) / m, 0.0],
        )
    }

    fn descending_monic(tf: &Tf) -> (Vec<f64>, Vec<f64>) {
        let t = tf.normalize_monic_den();
        let desc = |p: &Poly| p.coeffs().iter().rev().copied().collect::<Vec<f64>>();
        (desc(t.num()), desc(t.den()))
    }

    fn close(a: f64, b: f64, scale: f64) -> bool {
        (a - b).abs() <= 1e-12 * scale.max(b.abs())
    }

    #[test]
    fn matches_the_hand_derived_closed_form() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let cylinders = [
            (80.0, 25.0, 100.0),
            (50.0, 20.0, 80.0),
            (32.0, 12.0, 50.0),
            (25.0, 10.0, 25.0),
        ];
        for _ in 0..10 {
            let (ke, ce) = (rng.log(1e2, 1e9), rng.log(1e-1, 1e5));
            let p = params(ke, ce, rng.log(1e-6, 1.0));
            for (d, r, l) in cylinders {
                let c = Cylinder::from_mm(d, r, l).unwrap();
                for v in [Variant::Paper, Variant::Corrected] {
                    let pl = Plant::build(&p, c, v).unwrap();
                    let (num, den) = descending_monic(&pl.contact.force.tf);
                    let (want_num, want_den) = closed_form(&pl, &p);
                    assert_eq!((num.len(), den.len()), (2, 4), "{d}/{l} Ke {ke} Ce {ce}");
                    for (a, b) in num.iter().zip(want_num) {
                        assert!(close(*a, b, want_num[1]), "num {num:?} vs {want_num:?}");
                    }
                    for (a, b) in den.iter().zip(want_den) {
                        assert!(close(*a, b, want_den[2]), "den {den:?} vs {want_den:?}");
                    }
                    // The sensor scales the loop's open loop, nothing else.
                    let ks = p.force_sensor_gain();
                    let (sn, sd) = descending_monic(&pl.contact.sensed);
                    assert_eq!(sd, den);
                    assert!(close(sn[1], ks * num[1], ks * num[1]));
                    // Only the common integrator of the chamber blocks was cancelled.
                    assert_eq!(pl.contact.force.cancelled.len(), 1);
                    assert_eq!(pl.contact.force.cancelled[0].norm(), 0.0);
                }
            }
        }
    }

    /// A rigid housing (Ke → ∞) takes the whole pneumatic force: F_c/U tends to Eq. 27's
    /// b0/(V1·V2·s), the error shrinking like (K_p + |M·s² + f·s|)/Ke.
    #[test]
    fn stiff_contact_tends_to_eq27() {
        let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
        let s = crate::C64::new(0.0, 50.0);
        let mut last = f64::INFINITY;
        for ke in [1e6, 1e8, 1e10, 1e12] {
            let pl = Plant::build(&params(ke, 150.0, 1e-3), c, Variant::Paper).unwrap();
            let eq27 = pl.force.tf.eval(s);
            let err = ((pl.contact.force.tf.eval(s) - eq27) / eq27).norm();
            assert!(
                err < 2.0 * (pl.air_spring + 5.0 * 2500.0) / ke,
                "Ke {ke}: {err}"
            );
            assert!(err < last);
            last = err;
        }
        assert!(last < 1e-6);
    }

    /// A soft contact (Ke, Ce → 0) gives the piston nothing to push on: the force per volt
    /// vanishes in proportion. At low frequency the force builds up at the rate
    /// lim s·F_c/U = b0/(V1·V2)·Ke/(K_p + Ke): the air spring and the contact spring share
    /// the displacement, so Ke ≪ K_p passes a fraction Ke/K_p of Eq. 27's rate.
    #[test]
    fn soft_contact_passes_a_vanishing_force() {
        let c = Cylinder::from_mm(50.0, 20.0, 80.0).unwrap();
        for ke in [1.0, 10.0, 1e3] {
            let pl = Plant::build(&params(ke, 0.0, 1e-3), c, Variant::Corrected).unwrap();
            let rate = pl.b0 / (pl.v1 * pl.v2) * ke / (pl.air_spring + ke);
            let got = match pl.contact.force.tf.dc_gain() {
                crate::tf::DcGain::Integrating { order: 1, gain } => gain,
                g => panic!("{g:?}"),
            };
            assert!((got / rate - 1.0).abs() < 1e-12, "Ke {ke}: {got} vs {rate}");
            assert!(got < pl.b0 / (pl.v1 * pl.v2) * ke / pl.air_spring);
        }
        // With Ce = 0 the contact is a pure spring: no zero in F_c/U.
        let pl = Plant::build(&params(1e5, 0.0, 1e-3), c, Variant::Paper).unwrap();
        assert_eq!(pl.contact.force.tf.num().degree(), Some(0));
    }
}
