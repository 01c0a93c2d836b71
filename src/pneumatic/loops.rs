//! The paper's two feedback loops around the plant (Fig. 6, 11): position (Y/U with
//! displacement feedback) and force (force feedback), both closed with unity feedback, and
//! how far each is from instability.
//!
//! This module is the one place that decides which transfer function a loop uses:
//!
//! | use | position loop | force loop, contact spring-damper (default) | force loop, `Contact::None` |
//! |---|---|---|---|
//! | simulation, frequency response, tuning ([`Loop::simulated`]) | Y/U (Eq. 24) | K_s·F_c/U (`super::contact`) | F/U after minreal, b0/(V1·V2·s) |
//! | stability: Hurwitz, Routh, critical gain ([`Loop::open_loop`]) | Y/U (Eq. 24) | K_s·F_c/U | F/U as composed (Eq. 27) |
//!
//! The modes minreal removes from Eq. 27 cannot be excited from the reference, so a
//! simulation need not carry them, but they remain modes of the physical loop, so stability
//! is judged with them. Through the contact nothing cancels but the chambers' common
//! integrator (as in Y/U), and the sensor K_s is part of the loop: the reference and the
//! output are both in N, the loop closed around K_s·F_c/U with the reference scaled by K_s,
//! which is the unity loop of K_s·F_c/U. The model variant (paper or corrected) is fixed when the [`Plant`] is built; a
//! controller C (P, PI, PID, or none: a unit gain) is put in series with the simulated
//! transfer function by [`open_with`] and closed with unity feedback by [`closed_with`].

pub use super::contact::Contact;
use super::plant::Plant;
use crate::control::Pid;
use crate::error::Result;
use crate::poly::Poly;
use crate::sim::ss::DisturbanceAt;
use crate::sim::{UnityLoop, unity_loop};
use crate::stability::{CriticalGain, critical_gain};
use crate::tf::Tf;

/// Which loop of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Loop {
    /// Displacement feedback around Y/U (Fig. 7–8, 12).
    #[default]
    Position,
    /// Force feedback (Fig. 9–10, 15) around K_s·F_c/U through the contact, or around the
    /// paper's F/U (Eq. 27) with [`Contact::None`].
    Force(Contact),
}

impl Loop {
    /// Lower-case name, as on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Loop::Position => "position",
            Loop::Force(_) => "force",
        }
    }

    /// The contact model of a force loop (`None` for the position loop).
    pub fn contact(self) -> Option<Contact> {
        match self {
            Loop::Position => None,
            Loop::Force(c) => Some(c),
        }
    }

    /// The transfer function G this loop simulates (steps, disturbances, frequency response,
    /// tuning): the reduced one, whose removed modes the reference cannot excite.
    pub fn simulated(self, plant: &Plant) -> &Tf {
        match self {
            Loop::Position => &plant.position.tf,
            Loop::Force(Contact::None) => &plant.force.tf,
            Loop::Force(Contact::SpringDamper) => &plant.contact.sensed,
        }
    }

    /// The open loop G this loop is judged stable with. For the force loop without contact
    /// it is Eq. 27 *as composed*, before minreal: the cancelled air-spring resonance is
    /// still a mode of the physical loop, so stability must be judged with it. Through the
    /// contact it is K_s·F_c/U, which keeps that resonance (shifted by Ke, Ce).
    pub fn open_loop(self, plant: &Plant) -> &Tf {
        match self {
            Loop::Position => &plant.position.tf,
            Loop::Force(Contact::None) => &plant.force.raw,
            Loop::Force(Contact::SpringDamper) => &plant.contact.sensed,
        }
    }
}

/// A force controller designed for the paper's Eq. 27 with 1 V/N force feedback (Fig. 16–17),
/// referred to loop `l`'s sensor: through the contact its gains are divided by K_s, so that
/// C·K_s, the controller's volts per newton of force error, is the paper's C. Unchanged for
/// the position loop and for [`Contact::None`].
pub fn refer_force_pid(pid: Pid, plant: &Plant, l: Loop) -> Pid {
    match l {
        Loop::Force(Contact::SpringDamper) => {
            let ks = plant.contact.sensor_gain;
            Pid {
                kp: pid.kp / ks,
                ki: pid.ki / ks,
                kd: pid.kd / ks,
                tf: pid.tf,
            }
        }
        Loop::Position | Loop::Force(Contact::None) => pid,
    }
}

/// The open loop C·G of loop `l` with controller `c` (G alone without one): the transfer
/// function of its frequency response and margins.
pub fn open_with(plant: &Plant, l: Loop, c: Option<&Pid>) -> Result<Tf> {
    let g = l.simulated(plant);
    match c {
        Some(pid) => Ok(pid.tf()?.series(g)?),
        None => Ok(g.clone()),
    }
}

/// Loop `l` closed with unity feedback around C·G (C = 1 without a controller), the
/// disturbance entering `at`: what every step and disturbance simulation of a cylinder runs.
pub fn closed_with(
    plant: &Plant,
    l: Loop,
    c: Option<&Pid>,
    at: DisturbanceAt,
) -> Result<UnityLoop> {
    let c_tf = c.map(Pid::tf).transpose()?;
    Ok(unity_loop(l.simulated(plant), c_tf.as_ref(), at)?)
}

/// How far one loop of one cylinder is from instability.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Minimum viscous damping f for a stable unity-feedback loop, N·s/m (the loop needs
    /// f > f_min; +∞ when no damping helps).
    pub f_min: f64,
    /// Critical proportional gain K_crit of K·G under unity feedback (+∞: never unstable).
    pub k_crit: f64,
    /// Frequency at which the roots cross the imaginary axis at K_crit, rad/s.
    pub w_crit: Option<f64>,
}

/// Closed-form margins from the Routh conditions.
///
/// Position loop, characteristic polynomial a3·s³ + a2·s² + a1·s + K·b0 (Eq. 24 with gain K):
/// with a3, a1 > 0 the Routh array is stable iff K·b0 > 0 and a2·a1 > a3·K·b0, so
/// K_crit = a1·a2/(a3·b0) = f·K_p/(M·b0)·V1·V2, crossing at ω = √(a1/a3) = √(K_p/M), and at
/// K = 1, f_min = a3·b0/(a1·V1·V2) = M·b0/(K_p·V1·V2) (docs/paper.md, Table 2). With b0 ≤ 0 the constant
/// term is not positive and no gain or damping stabilises the loop.
///
/// Force loop without contact: den + K·num of Eq. 27 = (M·s² + f·s + K_p)·(V1·V2·s + K·b0),
/// stable for every K > 0 when b0 > 0 and f > 0: f_min = 0 and K_crit = +∞.
///
/// Force loop through the contact, see [`contact_margins`].
pub fn margins(plant: &Plant, l: Loop) -> Margins {
    let vv = plant.v1 * plant.v2;
    if plant.b0 <= 0.0 {
        return Margins {
            f_min: f64::INFINITY,
            k_crit: 0.0,
            w_crit: Some(0.0),
        };
    }
    match l {
        Loop::Position => Margins {
            f_min: plant.a3 * plant.b0 / (plant.a1 * vv),
            k_crit: plant.a1 * plant.a2 / (plant.a3 * plant.b0),
            w_crit: Some((plant.a1 / plant.a3).sqrt()),
        },
        Loop::Force(Contact::None) => Margins {
            f_min: 0.0,
            k_crit: f64::INFINITY,
            w_crit: None,
        },
        Loop::Force(Contact::SpringDamper) => contact_margins(plant),
    }
}

/// Closed-form margins of the force loop through the contact. With g = K·K_s·b0 and
/// V = V1·V2 the characteristic polynomial of K·K_s·F_c/U under unity feedback is
///
/// c3·s³ + c2·s² + c1·s + c0 = M·V·s³ + (f + Ce)·V·s² + ((K_p + Ke)·V + g·Ce)·s + g·Ke,
///
/// stable (Routh, all c > 0) iff c2·c1 > c3·c0, i.e. g·(M·Ke − (f + Ce)·Ce) < (f + Ce)·(K_p + Ke)·V.
/// When M·Ke ≤ (f + Ce)·Ce no gain destabilises it (K_crit = +∞); otherwise
/// K_crit = (f + Ce)·(K_p + Ke)·V/(K_s·b0·(M·Ke − (f + Ce)·Ce)), crossing at
/// ω² = c1/c3 = (K_p + Ke)/M + g·Ce/(M·V). At K = 1 the damping must satisfy
/// (f + Ce)·((K_p + Ke)·V + g·Ce) > g·M·Ke: f_min = max(0, g·M·Ke/((K_p + Ke)·V + g·Ce) − Ce).
pub fn contact_margins(plant: &Plant) -> Margins {
    let vv = plant.v1 * plant.v2;
    let c = &plant.contact;
    let (ke, ce) = (c.stiffness, c.damping);
    let m = plant.a3 / vv;
    let f = plant.a2 / vv;
    let kk = (plant.air_spring + ke) * vv;
    let g1 = c.sensor_gain * plant.b0;
    let excess = m * ke - (f + ce) * ce;
    let (k_crit, w_crit) = if excess <= 0.0 {
        (f64::INFINITY, None)
    } else {
        let k = (f + ce) * kk / (g1 * excess);
        (k, Some(((kk + k * g1 * ce) / (m * vv)).sqrt()))
    };
    let x = g1 * m * ke / (kk + g1 * ce);
    Margins {
        f_min: (x - ce).max(0.0),
        k_crit,
        w_crit,
    }
}

/// The same margins found numerically (bisection on the Routh verdict), as a cross-check of
/// [`margins`] and for loops without a closed form.
pub fn numeric_critical_gain(plant: &Plant, l: Loop) -> Result<CriticalGain> {
    Ok(critical_gain(l.open_loop(plant))?)
}

/// The characteristic polynomial of the unity-feedback loop with gain K: den(G) + K·num(G).
pub fn characteristic(plant: &Plant, l: Loop, k: f64) -> Poly {
    let g = l.open_loop(plant);
    g.den() + &g.num().scale(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pneumatic::{Cylinder, params::Params, plant::Variant};
    use crate::stability::{Verdict, analyze};

    fn plants(variant: Variant) -> Vec<Plant> {
        let p = Params::defaults().unwrap();
        let set = crate::ParamSet::defaults();
        crate::pneumatic::table2(&set)
            .unwrap()
            .into_iter()
            .map(|c| Plant::build(&p, c, variant).unwrap())
            .collect()
    }

    #[test]
    fn closed_form_k_crit_matches_bisection_and_roots() {
        for v in [Variant::Paper, Variant::Corrected] {
            for pl in plants(v) {
                let m = margins(&pl, Loop::Position);
                let n = numeric_critical_gain(&pl, Loop::Position).unwrap();
                // The bisection stops where Δ2 comes within ZERO_REL_TOL (1e-9) of zero.
                assert!(
                    (n.gain / m.k_crit - 1.0).abs() < 1e-8,
                    "{} vs {}",
                    n.gain,
                    m.k_crit
                );
                let w = m.w_crit.unwrap();
                assert!((n.frequency.unwrap() / w - 1.0).abs() < 1e-4);
                // Roots just below and above K_crit: all left, then a pair crosses at ±jω.
                let below = characteristic(&pl, Loop::Position, m.k_crit * (1.0 - 1e-6));
                let above = characteristic(&pl, Loop::Position, m.k_crit * (1.0 + 1e-6));
                assert!(below.roots().unwrap().iter().all(|z| z.re < 0.0));
                let r = above.roots().unwrap();
                let crossing = r.iter().find(|z| z.re > 0.0).expect("a root crosses");
                assert!((crossing.im.abs() / w - 1.0).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn force_loop_without_contact_never_loses_stability() {
        let l = Loop::Force(Contact::None);
        for pl in plants(Variant::Paper) {
            let n = numeric_critical_gain(&pl, l).unwrap();
            assert_eq!(n.gain, f64::INFINITY);
            assert_eq!(margins(&pl, l).k_crit, f64::INFINITY);
            let s = analyze(&characteristic(&pl, l, 1.0)).unwrap();
            assert_eq!(s.verdict, Verdict::Stable);
            // `None` is exactly today's Eq. 27.
            assert_eq!(l.simulated(&pl), &pl.force.tf);
            assert_eq!(l.open_loop(&pl), &pl.force.raw);
        }
    }

    fn contact_params(ke: f64, ce: f64, ks: f64) -> Params {
        let mut set = crate::ParamSet::defaults();
        for (k, v) in [
            ("contact_stiffness_n_per_m", ke),
            ("contact_damping_n_s_per_m", ce),
            ("force_sensor_gain_v_per_n", ks),
        ] {
            set.set(k, Some(v), crate::pneumatic::params::Origin::Default)
                .unwrap();
        }
        set.resolve().unwrap()
    }

    /// The Routh verdict on the contact loop agrees with its roots, and the closed-form
    /// K_crit and f_min sit where the roots cross the imaginary axis, for random Ke, Ce, K_s.
    #[test]
    fn contact_loop_routh_verdict_matches_roots() {
        let l = Loop::Force(Contact::SpringDamper);
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let cylinders = [(80.0, 25.0, 100.0), (50.0, 20.0, 50.0), (25.0, 10.0, 25.0)];
        let mut finite = 0;
        for case in 0..60 {
            let ke = 10f64.powf(3.0 + 5.0 * uniform());
            let ce = 10f64.powf(-1.0 + 4.0 * uniform());
            let ks = 10f64.powf(-5.0 + 4.0 * uniform());
            let p = contact_params(ke, ce, ks);
            let (d, r, len) = cylinders[case % 3];
            let v = [Variant::Paper, Variant::Corrected][case % 2];
            let pl = Plant::build(&p, Cylinder::from_mm(d, r, len).unwrap(), v).unwrap();
            let stable_by_roots = |k: f64| {
                characteristic(&pl, l, k)
                    .roots()
                    .unwrap()
                    .iter()
                    .all(|z| z.re < 0.0)
            };
            for k in [0.1, 1.0, 10.0] {
                let s = analyze(&characteristic(&pl, l, k)).unwrap();
                assert_eq!(
                    s.verdict == Verdict::Stable,
                    stable_by_roots(k),
                    "{case} K={k}"
                );
            }
            let m = margins(&pl, l);
            if m.k_crit.is_finite() {
                finite += 1;
                assert!(stable_by_roots(m.k_crit * (1.0 - 1e-6)), "{case}");
                assert!(!stable_by_roots(m.k_crit * (1.0 + 1e-6)), "{case}");
                let n = numeric_critical_gain(&pl, l).unwrap();
                assert!((n.gain / m.k_crit - 1.0).abs() < 1e-6, "{case}");
                let w = m.w_crit.unwrap();
                let r = characteristic(&pl, l, m.k_crit * (1.0 + 1e-6))
                    .roots()
                    .unwrap();
                let cross = r.iter().find(|z| z.re > 0.0).unwrap();
                assert!((cross.im.abs() / w - 1.0).abs() < 1e-4, "{case}");
            } else {
                assert!(stable_by_roots(1e6), "{case}");
            }
            if m.f_min > 0.0 {
                for (factor, want) in [(0.99, false), (1.01, true)] {
                    let pf = p.with_damping(m.f_min * factor).unwrap();
                    let c = pl.cylinder;
                    let plf = Plant::build(&pf, c, v).unwrap();
                    let s = analyze(&characteristic(&plf, l, 1.0)).unwrap();
                    assert_eq!(s.verdict == Verdict::Stable, want, "{case} f={}", m.f_min);
                }
            }
        }
        assert!(finite > 10, "too few cases with a finite K_crit: {finite}");
    }

    #[test]
    fn damping_on_both_sides_of_f_min_flips_the_verdict() {
        let base = Params::defaults().unwrap();
        for v in [Variant::Paper, Variant::Corrected] {
            for (d, rod) in [(80.0, 25.0), (50.0, 20.0), (32.0, 12.0), (25.0, 10.0)] {
                let c = Cylinder::from_mm(d, rod, 50.0).unwrap();
                let fmin = margins(&Plant::build(&base, c, v).unwrap(), Loop::Position).f_min;
                for (factor, want) in [(0.99, Verdict::Unstable), (1.01, Verdict::Stable)] {
                    let p = base.with_damping(fmin * factor).unwrap();
                    let pl = Plant::build(&p, c, v).unwrap();
                    let s = analyze(&characteristic(&pl, Loop::Position, 1.0)).unwrap();
                    assert_eq!(s.verdict, want, "{v:?} D={d} f={}", fmin * factor);
                }
            }
        }
    }
}
