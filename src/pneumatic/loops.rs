//! The paper's two feedback loops around the plant (Fig. 6, 11): position (Y/U with
//! displacement feedback) and force (F/U with force feedback), both closed with unity
//! feedback, and how far each is from instability.
//!
//! This module is the one place that decides which transfer function a loop uses:
//!
//! | use | position loop | force loop |
//! |---|---|---|
//! | simulation, frequency response, tuning ([`Loop::simulated`]) | Y/U (Eq. 24) | F/U after minreal, b0/(V1·V2·s) |
//! | stability: Hurwitz, Routh, critical gain ([`Loop::open_loop`]) | Y/U (Eq. 24) | F/U as composed (Eq. 27) |
//!
//! The modes minreal removes from F/U cannot be excited from the reference, so a simulation
//! need not carry them, but they remain modes of the physical loop, so stability is judged
//! with them. The model variant (paper or corrected) is fixed when the [`Plant`] is built; a
//! controller C (P, PI, PID, or none: a unit gain) is put in series with the simulated
//! transfer function by [`open_with`] and closed with unity feedback by [`closed_with`].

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
    /// Force feedback around F/U (Fig. 9–10, 15).
    Force,
}

impl Loop {
    /// Lower-case name, as on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Loop::Position => "position",
            Loop::Force => "force",
        }
    }

    /// The transfer function G this loop simulates (steps, disturbances, frequency response,
    /// tuning): the reduced one, whose removed modes the reference cannot excite.
    pub fn simulated(self, plant: &Plant) -> &Tf {
        match self {
            Loop::Position => &plant.position.tf,
            Loop::Force => &plant.force.tf,
        }
    }

    /// The open loop G this loop is judged stable with. For the force loop it is Eq. 27 *as composed*, before
    /// minreal: the cancelled air-spring resonance is still a mode of the physical loop, so
    /// stability must be judged with it.
    pub fn open_loop(self, plant: &Plant) -> &Tf {
        match self {
            Loop::Position => &plant.position.tf,
            Loop::Force => &plant.force.raw,
        }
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
/// Force loop: den + K·num of Eq. 27 = (M·s² + f·s + K_p)·(V1·V2·s + K·b0), stable for every
/// K > 0 when b0 > 0 and f > 0: f_min = 0 and K_crit = +∞.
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
        Loop::Force => Margins {
            f_min: 0.0,
            k_crit: f64::INFINITY,
            w_crit: None,
        },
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
    fn force_loop_never_loses_stability() {
        for pl in plants(Variant::Paper) {
            let n = numeric_critical_gain(&pl, Loop::Force).unwrap();
            assert_eq!(n.gain, f64::INFINITY);
            assert_eq!(margins(&pl, Loop::Force).k_crit, f64::INFINITY);
            let s = analyze(&characteristic(&pl, Loop::Force, 1.0)).unwrap();
            assert_eq!(s.verdict, Verdict::Stable);
        }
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
